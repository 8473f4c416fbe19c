//! ParaView files of a run (tests/cases/good/coupled.toml: every dry stage, the perforation
//! and a produce stage with fluid VTK): particles.pvd, walls.pvd and fluid.pvd parse as XML
//! with one entry per VTK file of their series, in increasing simulated time, each naming a
//! file that exists; the wall geometry lies on the case's container radius and heights, with
//! the top wall where summary.json has it and the penetrometer only while it is in.
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;
use vtkio::model::{Attribute, DataSet, Piece, VertexNumbers};

const CASE: &str = "tests/cases/good/coupled.toml";

/// The (timestep, file) entries of a collection, checked against the VTK files on disk.
fn collection(run: &Path, series: &str) -> Vec<(f64, String)> {
    let text = std::fs::read_to_string(run.join(format!("{series}.pvd"))).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("the .pvd is XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "VTKFile");
    assert_eq!(root.attribute("type"), Some("Collection"));
    let entries: Vec<(f64, String)> = root
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .map(|n| {
            let t: f64 = n.attribute("timestep").unwrap().parse().unwrap();
            (t, n.attribute("file").unwrap().to_string())
        })
        .collect();
    let mut on_disk: Vec<String> = std::fs::read_dir(run.join("vtk"))
        .unwrap()
        .map(|e| format!("vtk/{}", e.unwrap().file_name().to_string_lossy()))
        .filter(|f| f.starts_with(&format!("vtk/{series}_")) && f.ends_with(".vtk"))
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = entries.iter().map(|e| e.1.clone()).collect();
    listed.sort();
    assert_eq!(listed, on_disk, "{series}.pvd: one entry per VTK file");
    assert!(
        entries.windows(2).all(|w| w[0].0 < w[1].0),
        "{series}.pvd: timesteps increase: {entries:?}"
    );
    entries
}

/// Points of each wall slot in a walls VTK file.
fn walls(path: &Path) -> BTreeMap<i32, Vec<[f64; 3]>> {
    let vtk = vtkio::Vtk::import(path).unwrap();
    let DataSet::PolyData { pieces, .. } = vtk.data else {
        panic!("{}: not polydata", path.display())
    };
    let Piece::Inline(p) = &pieces[0] else {
        panic!("inline piece")
    };
    let pts: Vec<f64> = p.points.clone().cast_into().unwrap();
    let Some(VertexNumbers::Legacy { vertices, .. }) = &p.polys else {
        panic!("legacy polygons")
    };
    let Attribute::DataArray(a) = &p.data.cell[0] else {
        panic!("the wall cell scalar")
    };
    assert_eq!(a.name, "wall");
    let slots: Vec<i32> = a.data.clone().cast_into().unwrap();
    let mut out: BTreeMap<i32, Vec<[f64; 3]>> = BTreeMap::new();
    let mut i = 0;
    for slot in slots {
        let n = vertices[i] as usize;
        for &v in &vertices[i + 1..i + 1 + n] {
            let v = v as usize;
            out.entry(slot)
                .or_default()
                .push([pts[3 * v], pts[3 * v + 1], pts[3 * v + 2]]);
        }
        i += n + 1;
    }
    assert_eq!(i, vertices.len());
    out
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1e-3)
}

#[test]
fn a_run_writes_paraview_collections_and_wall_geometry() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let case: toml::Table = std::fs::read_to_string(root.join(CASE))
        .unwrap()
        .parse()
        .unwrap();
    let f = |t: &str, k: &str| case[t][k].as_float().unwrap();
    let (radius, height) = (0.5 * f("container", "diameter"), f("container", "height"));
    let (inradius, tip, length) = (
        f("penetrometer", "inradius"),
        f("penetrometer", "tip_length"),
        f("penetrometer", "length"),
    );

    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let status = Command::new(env!("CARGO_BIN_EXE_grit"))
        .args(["run", CASE, "--quiet", "--threads", "1", "--out"])
        .arg(&run)
        .current_dir(root)
        .status()
        .unwrap();
    assert!(status.success());
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run.join("summary.json")).unwrap()).unwrap();
    let stages = summary["stages"].as_array().unwrap();

    let particles = collection(&run, "particles");
    let wall_files = collection(&run, "walls");
    let fluid = collection(&run, "fluid");
    assert!(particles.len() >= stages.len() && fluid.len() >= 2);
    // The walls at the particles' output times, one file each.
    assert_eq!(particles.len(), wall_files.len());
    for ((tp, p), (tw, w)) in particles.iter().zip(&wall_files) {
        assert_eq!(tp, tw);
        assert_eq!(p.replace("particles_", "walls_"), *w);
    }
    // The last fluid file is the produce stage's end.
    let t_end = stages.last().unwrap()["end_time"].as_f64().unwrap();
    assert!(close(fluid.last().unwrap().0, t_end));

    let mut penetrometer_seen = false;
    for (t, file) in &wall_files {
        let label = file
            .trim_end_matches(".vtk")
            .splitn(3, '_')
            .nth(2)
            .unwrap()
            .to_string();
        let w = walls(&run.join(file));
        // The side wall: on the container radius, from the bottom to the container height.
        let side = &w[&2];
        assert!(
            side.iter().all(|p| close(p[0].hypot(p[1]), radius)),
            "{file}"
        );
        let zs = side.iter().map(|p| p[2]);
        assert_eq!(zs.clone().fold(f64::INFINITY, f64::min), 0.0);
        assert!(close(zs.fold(0.0, f64::max), height), "{file}");
        assert!(w[&0]
            .iter()
            .all(|p| p[2] == 0.0 && p[0].hypot(p[1]) <= radius * (1.0 + 1e-12)));
        // The top wall where the stage left it (at its start: the container height).
        let top = &w[&1];
        assert!(top
            .iter()
            .all(|p| p[2] == top[0][2] && p[0].hypot(p[1]) <= radius * (1.0 + 1e-12)));
        let stage = stages.iter().find(|s| s["stage"] == label.as_str());
        if let Some(s) = stage {
            assert!(close(*t, s["end_time"].as_f64().unwrap()), "{file}");
            assert!(
                close(top[0][2], s["top_wall_z"].as_f64().unwrap()),
                "{file}"
            );
        }
        if label == "generate" {
            assert!(close(top[0][2], height));
        }
        // The penetrometer at full penetration only: the octagon's circumradius, tip + body.
        match w.get(&6) {
            Some(pen) => {
                assert_eq!(label, "full_penetration");
                penetrometer_seen = true;
                let rc = inradius / (PI / 8.0).cos();
                assert!(pen.iter().all(|p| p[0].hypot(p[1]) <= rc * (1.0 + 1e-12)));
                let z0 = pen.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
                let z1 = pen.iter().map(|p| p[2]).fold(0.0, f64::max);
                assert!(close(z1 - z0, tip + length), "{file}");
                assert!(z0 > 0.0 && z0 < top[0][2], "the tip is in the sample");
            }
            None => assert_ne!(label, "full_penetration"),
        }
    }
    assert!(penetrometer_seen);
}
