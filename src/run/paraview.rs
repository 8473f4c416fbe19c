//! ParaView's view of a run: one `.pvd` collection per series of VTK files (particles, walls,
//! fluid), each entry the file's simulated time and its path relative to the collection, and
//! the walls as they stand at each output (container side, bottom and top walls, the
//! penetrometer when in) as VTK polydata.
//!
//! A collection is rewritten (written aside, then renamed) each time a file joins it, so a
//! run killed at any moment leaves a complete one. A resumed run reads its collections back,
//! drops the entries after its checkpoint (it writes those files again) and goes on adding.
use crate::case::Case;
use crate::dem::walls::{Penetrometer, Side, TopWall, Walls, BOTTOM, PENETROMETER, SIDE0, TOP};
use crate::dem::{DemBackend, Vec3};
use crate::error::{GritError, Result};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use vtkio::model::*;

/// One series of VTK files and its `.pvd` collection.
pub struct Collection {
    pvd: PathBuf,
    /// (simulated time, file relative to the collection's folder), in the order written.
    entries: Vec<(f64, String)>,
}

fn io<'a>(what: &'a str, path: &'a Path) -> impl Fn(std::io::Error) -> GritError + 'a {
    move |e| GritError::io(format!("When {what} {}", path.display()), e)
}

/// XML attribute text.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn unescape(s: &str) -> String {
    s.replace("&quot;", "\"")
        .replace("&gt;", ">")
        .replace("&lt;", "<")
        .replace("&amp;", "&")
}

/// The value of attribute `name` in one line of a collection, as [`Collection::write`] puts it.
fn attribute<'a>(line: &'a str, name: &str) -> Option<&'a str> {
    let start = line.find(&format!(" {name}=\""))? + name.len() + 3;
    let len = line[start..].find('"')?;
    Some(&line[start..start + len])
}

impl Collection {
    /// A new, empty collection at `pvd`; one left there by an earlier run into the same
    /// folder is removed (its files are not this run's).
    pub fn fresh(pvd: PathBuf) -> Result<Collection> {
        match std::fs::remove_file(&pvd) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io("removing", &pvd)(e)),
        }
        Ok(Collection {
            pvd,
            entries: Vec::new(),
        })
    }

    /// The collection of a resumed run: the one at `pvd` (none yet: empty) less its entries
    /// after `time`, which the resumed run writes again.
    pub fn resumed(pvd: PathBuf, time: f64) -> Result<Collection> {
        let text = match std::fs::read_to_string(&pvd) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
            Err(e) => return Err(io("reading", &pvd)(e)),
        };
        let mut entries = Vec::new();
        for (n, line) in text.lines().enumerate() {
            if !line.trim_start().starts_with("<DataSet ") {
                continue;
            }
            let entry = attribute(line, "timestep")
                .and_then(|t| t.parse::<f64>().ok())
                .zip(attribute(line, "file"));
            let Some((t, file)) = entry else {
                return Err(GritError::io(
                    format!("When reading {}", pvd.display()),
                    std::io::Error::other(format!(
                        "line {}: a DataSet without a numeric timestep and a file",
                        n + 1
                    )),
                ));
            };
            if t <= time {
                entries.push((t, unescape(file)));
            }
        }
        Ok(Collection { pvd, entries })
    }

    /// Add `file` (a path in or under the collection's folder) at simulated time `time` and
    /// rewrite the collection. A file written again (same name) replaces its entry.
    pub fn add(&mut self, time: f64, file: &Path) -> Result<()> {
        let dir = self.pvd.parent().unwrap_or(Path::new(""));
        let rel = file.strip_prefix(dir).unwrap_or(file);
        let rel = rel.to_string_lossy().replace('\\', "/");
        self.entries.retain(|(_, f)| *f != rel);
        self.entries.push((time, rel));
        self.write()
    }

    fn write(&self) -> Result<()> {
        let mut text = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n",
        );
        for (t, f) in &self.entries {
            // `{t:e}`: the shortest text that reads back as the same f64 (a resumed run compares).
            text.push_str(&format!(
                "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{}\"/>\n",
                escape(f)
            ));
        }
        text.push_str("  </Collection>\n</VTKFile>\n");
        let mut tmp = self.pvd.clone().into_os_string();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        std::fs::write(&tmp, text).map_err(io("writing", &tmp))?;
        std::fs::rename(&tmp, &self.pvd).map_err(io("writing", &self.pvd))
    }
}

/// The walls of a run as they stand, for drawing.
pub struct WallScene {
    pub walls: Walls,
    /// Height the side wall is drawn to: the container's, or the top wall's where higher.
    pub side_top: f64,
    /// Length of the penetrometer's prismatic body, drawn above its tip.
    pub body_length: f64,
}

impl WallScene {
    /// The container of `case` with the top wall and the penetrometer where `dem` has them.
    pub fn of(case: &Case, dem: &dyn DemBackend) -> WallScene {
        let (mut walls, _) = crate::setup::walls_from_case(case);
        let container_top = walls.top.as_ref().map(|t| t.z);
        walls.top = dem.top_z().map(|z| TopWall {
            z,
            v: 0.0,
            hole_radius: dem.top_hole_radius(),
        });
        let pen = case.penetrometer.as_ref();
        walls.penetrometer = dem
            .penetrometer_apex()
            .zip(pen)
            .map(|(apex_z, p)| Penetrometer {
                inradius: p.inradius,
                tip_length: p.tip_length,
                apex_z,
                v: 0.0,
            });
        let top = walls.top.as_ref().map(|t| t.z);
        WallScene {
            side_top: container_top
                .into_iter()
                .chain(top)
                .fold(f64::NEG_INFINITY, f64::max),
            walls,
            body_length: pen.map_or(0.0, |p| p.length),
        }
    }
}

/// Segments of the circles that draw the cylinder and the hole.
const SEGMENTS: usize = 64;

/// Polygons with their own points, each tagged with its wall slot.
#[derive(Default)]
struct Polygons {
    points: Vec<Vec3>,
    vertices: Vec<u32>,
    cells: u32,
    slot: Vec<i32>,
}

impl Polygons {
    fn add(&mut self, slot: usize, pts: &[Vec3]) {
        let base = self.points.len() as u32;
        self.points.extend_from_slice(pts);
        self.vertices.push(pts.len() as u32);
        self.vertices.extend(base..base + pts.len() as u32);
        self.cells += 1;
        self.slot.push(slot as i32);
    }
}

fn circle(r: f64, z: f64) -> Vec<Vec3> {
    (0..SEGMENTS)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / SEGMENTS as f64;
            [r * a.cos(), r * a.sin(), z]
        })
        .collect()
}

/// A horizontal wall at `z` over the container's cross-section, with a central hole of
/// `hole` (a cylinder's top after the perforation: the case rules allow a penetrometer in a
/// cylinder only).
fn plate(g: &mut Polygons, slot: usize, side: &Side, z: f64, hole: f64) {
    match side {
        Side::None => {}
        Side::Box { min, max } => g.add(
            slot,
            &[
                [min[0], min[1], z],
                [max[0], min[1], z],
                [max[0], max[1], z],
                [min[0], max[1], z],
            ],
        ),
        Side::Cylinder { radius } if hole > 0.0 => {
            let (outer, inner) = (circle(*radius, z), circle(hole, z));
            for k in 0..SEGMENTS {
                let j = (k + 1) % SEGMENTS;
                g.add(slot, &[inner[k], outer[k], outer[j], inner[j]]);
            }
        }
        Side::Cylinder { radius } => g.add(slot, &circle(*radius, z)),
    }
}

/// The side wall between `z0` and `z1`.
fn side_wall(g: &mut Polygons, side: &Side, z0: f64, z1: f64) {
    match side {
        Side::None => {}
        Side::Cylinder { radius } => {
            let (low, high) = (circle(*radius, z0), circle(*radius, z1));
            for k in 0..SEGMENTS {
                let j = (k + 1) % SEGMENTS;
                g.add(SIDE0, &[low[k], low[j], high[j], high[k]]);
            }
        }
        Side::Box { min, max } => {
            let c = [
                [min[0], min[1]],
                [max[0], min[1]],
                [max[0], max[1]],
                [min[0], max[1]],
            ];
            for k in 0..4 {
                let (a, b) = (c[k], c[(k + 1) % 4]);
                g.add(
                    SIDE0 + k,
                    &[
                        [a[0], a[1], z0],
                        [b[0], b[1], z0],
                        [b[0], b[1], z1],
                        [a[0], a[1], z1],
                    ],
                );
            }
        }
    }
}

/// The octagonal penetrometer (Fig. 5.2b): the pyramid from the apex up to the prism, the
/// prism `length` high, its top face. Face 0 faces +x, so the edges are at 22.5 + k 45 deg.
fn penetrometer(g: &mut Polygons, p: &Penetrometer, length: f64) {
    let rc = p.circumradius();
    let ring = |z: f64| -> Vec<Vec3> {
        (0..8)
            .map(|k| {
                let a = PI / 8.0 + k as f64 * PI / 4.0;
                [rc * a.cos(), rc * a.sin(), z]
            })
            .collect()
    };
    let zb = p.apex_z + p.tip_length;
    let (base, top) = (ring(zb), ring(zb + length));
    let apex = [0.0, 0.0, p.apex_z];
    for k in 0..8 {
        let j = (k + 1) % 8;
        g.add(PENETROMETER, &[apex, base[j], base[k]]);
        g.add(PENETROMETER, &[base[k], base[j], top[j], top[k]]);
    }
    g.add(PENETROMETER, &top);
}

/// The walls of `scene` to a legacy VTK polydata file; cell scalar `wall`: the wall slot
/// (0 bottom, 1 top, 2 cylinder or 2-5 box sides, 6 penetrometer).
pub fn write_walls(path: &Path, title: &str, scene: &WallScene) -> Result<()> {
    let w = &scene.walls;
    let mut g = Polygons::default();
    if let Some(z) = w.bottom {
        plate(&mut g, BOTTOM, &w.side, z, 0.0);
        side_wall(&mut g, &w.side, z, scene.side_top);
    }
    if let Some(t) = &w.top {
        plate(&mut g, TOP, &w.side, t.z, t.hole_radius);
    }
    if let Some(p) = &w.penetrometer {
        penetrometer(&mut g, p, scene.body_length);
    }
    let points: Vec<f64> = g.points.iter().flatten().copied().collect();
    let vtk = Vtk {
        version: Version::new((4, 2)),
        title: title.to_string(),
        byte_order: ByteOrder::BigEndian,
        file_path: None,
        data: DataSet::inline(PolyDataPiece {
            points: points.into(),
            verts: None,
            lines: None,
            polys: Some(VertexNumbers::Legacy {
                num_cells: g.cells,
                vertices: g.vertices,
            }),
            strips: None,
            data: Attributes {
                point: vec![],
                cell: vec![Attribute::scalars("wall", 1).with_data(g.slot)],
            },
        }),
    };
    vtk.export(path).map_err(|e| {
        GritError::io(
            format!("When writing {}", path.display()),
            std::io::Error::other(format!("{e:?}")),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_resumed_collection_keeps_the_entries_up_to_its_time_and_replaces_rewritten_files() {
        let dir = tempfile::tempdir().unwrap();
        let pvd = dir.path().join("particles.pvd");
        let mut c = Collection::fresh(pvd.clone()).unwrap();
        for (t, f) in [(0.0, "a & b.vtk"), (1.5e-8, "b.vtk"), (3e-8, "c.vtk")] {
            c.add(t, &dir.path().join("vtk").join(f)).unwrap();
        }
        let mut r = Collection::resumed(pvd.clone(), 1.5e-8).unwrap();
        assert_eq!(
            r.entries,
            vec![(0.0, "vtk/a & b.vtk".into()), (1.5e-8, "vtk/b.vtk".into())]
        );
        r.add(1.5e-8, &dir.path().join("vtk/b.vtk")).unwrap();
        r.add(3e-8, &dir.path().join("vtk/c.vtk")).unwrap();
        assert_eq!(
            std::fs::read_to_string(&pvd)
                .unwrap()
                .matches("<DataSet")
                .count(),
            3
        );
        std::fs::write(&pvd, "<DataSet timestep=\"x\" file=\"a\"/>\n").unwrap();
        let e = Collection::resumed(pvd, 1.0).err().unwrap().to_string();
        assert!(e.contains("line 1"), "{e}");
        assert!(Collection::resumed(dir.path().join("none.pvd"), 1.0)
            .unwrap()
            .entries
            .is_empty());
    }
}
