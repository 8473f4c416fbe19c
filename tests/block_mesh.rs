//! grit's blockMesh against Debian's (OpenFOAM v1912, /usr/bin/blockMesh): the stock damBreak
//! tutorial and a graded case of a sheared and a turned block, each meshed by both and compared
//! cell by cell, face by face and patch by patch. Feature `openfoam`; needs Debian's openfoam and
//! openfoam-examples packages.
#![cfg(feature = "openfoam")]
use grit::mesh::{
    block_mesh, read_poly_mesh, BlockMeshSpec, BlockPatch, HexBlock, PatchKind, PolyMesh,
};
use grit::vec3::*;
use std::path::Path;
use std::process::Command;

const BLOCK_MESH: &str = "/usr/bin/blockMesh";
const DAM_BREAK: &str =
    "/usr/share/doc/openfoam-examples/examples/multiphase/interFoam/laminar/damBreak/damBreak";
const INSTALL: &str = "install Debian's OpenFOAM and its tutorials: apt-get install openfoam \
                       openfoam-examples";

/// Debian's blockMesh run on `case`, its polyMesh read back.
fn run_block_mesh(case: &Path) -> PolyMesh {
    assert!(
        Path::new(BLOCK_MESH).exists(),
        "{BLOCK_MESH} is missing: {INSTALL}"
    );
    let out = Command::new(BLOCK_MESH)
        .arg("-case")
        .arg(case)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .env("FOAM_SIGFPE", "false")
        .output()
        .unwrap_or_else(|e| panic!("cannot run {BLOCK_MESH}: {e}; {INSTALL}"));
    assert!(
        out.status.success(),
        "blockMesh -case {} failed:\n{}\n{}",
        case.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    read_poly_mesh(&case.join("constant/polyMesh")).unwrap()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dest = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dest);
        } else {
            std::fs::copy(e.path(), dest).unwrap();
        }
    }
}

/// blockMesh writes points with max(10, writePrecision) digits: 17 make them exact.
fn exact_points(control_dict: &Path) {
    let text = std::fs::read_to_string(control_dict).unwrap();
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("writePrecision") {
                "writePrecision  17;"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(control_dict, text).unwrap();
}

/// Compare grit's mesh with blockMesh's; prints the measured deviations.
fn compare(case: &str, grit: &PolyMesh, foam: &PolyMesh) {
    assert_eq!(grit.n_cells(), foam.n_cells(), "{case}: cell count");
    assert_eq!(grit.points.len(), foam.points.len(), "{case}: point count");
    assert_eq!(
        grit.n_internal_faces(),
        foam.n_internal_faces(),
        "{case}: internal face count"
    );
    let summary = |m: &PolyMesh| -> Vec<(String, String, usize)> {
        m.patches
            .iter()
            .map(|p| (p.name.clone(), p.kind.as_str().to_string(), p.size))
            .collect()
    };
    assert_eq!(
        summary(grit),
        summary(foam),
        "{case}: patches (name, type, size)"
    );
    let (lo, hi) = foam.bounds();
    let size = (0..3).map(|d| hi[d] - lo[d]).fold(0.0, f64::max);
    let max_dev = |a: &[Vec3], b: &[Vec3]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| norm(sub(*x, *y)))
            .fold(0.0, f64::max)
            / size
    };
    let centres = max_dev(&grit.cell_centres, &foam.cell_centres);
    let points = max_dev(&grit.points, &foam.points);
    let volumes = grit
        .cell_volumes
        .iter()
        .zip(&foam.cell_volumes)
        .map(|(a, b)| (a - b).abs() / b)
        .fold(0.0, f64::max);
    let mut patch_area = 0.0f64;
    let mut patch_centroid = 0.0f64;
    for (pg, pf) in grit.patches.iter().zip(&foam.patches) {
        let sums = |m: &PolyMesh, p: &grit::mesh::Patch| {
            p.faces().fold((0.0, ZERO), |(a, mut c), f| {
                axpy(&mut c, m.mag_sf[f], m.face_centres[f]);
                (a + m.mag_sf[f], c)
            })
        };
        let ((ag, cg), (af, cf)) = (sums(grit, pg), sums(foam, pf));
        patch_area = patch_area.max((ag - af).abs() / af);
        patch_centroid = patch_centroid.max(norm(sub(cg, cf)) / (af * size));
    }
    let same_faces = grit.faces == foam.faces;
    let same_owner = grit.owner == foam.owner && grit.neighbour == foam.neighbour;
    eprintln!(
        "{case}: {} cells, {} points, {} faces; max |Δ cell centre| / size {centres:.2e}, \
         |Δ point| / size {points:.2e}, |ΔV|/V {volumes:.2e}, patch |ΔA|/A {patch_area:.2e}, \
         |Δ Σ A c| / (A size) {patch_centroid:.2e}; faces identical {same_faces}, owner and \
         neighbour identical {same_owner}",
        foam.n_cells(),
        foam.points.len(),
        foam.n_faces()
    );
    assert!(
        centres < 1e-12,
        "{case}: cell centres differ by {centres:e} of the domain"
    );
    assert!(
        volumes < 1e-12,
        "{case}: cell volumes differ by {volumes:e}"
    );
    assert!(
        points < 1e-12,
        "{case}: points differ by {points:e} of the domain"
    );
    assert!(
        patch_area < 1e-12,
        "{case}: patch areas differ by {patch_area:e}"
    );
    assert!(
        patch_centroid < 1e-12,
        "{case}: patch face-centre sums differ by {patch_centroid:e}"
    );
    let first_diff = (0..foam.n_faces()).find(|&f| {
        grit.faces[f] != foam.faces[f]
            || grit.owner[f] != foam.owner[f]
            || grit.neighbour.get(f) != foam.neighbour.get(f)
    });
    assert!(
        same_faces && same_owner,
        "{case}: face, owner or neighbour lists differ, first at face {first_diff:?}: grit {:?}, \
         blockMesh {:?}",
        first_diff.map(|f| (&grit.faces[f], grit.owner[f], grit.neighbour.get(f))),
        first_diff.map(|f| (&foam.faces[f], foam.owner[f], foam.neighbour.get(f)))
    );
}

fn hex(vertices: [usize; 8], cells: [usize; 3], grading: [f64; 3]) -> HexBlock {
    HexBlock {
        vertices,
        cells,
        grading,
    }
}

fn patch(name: &str, kind: PatchKind, faces: &[[usize; 4]]) -> BlockPatch {
    BlockPatch {
        name: name.into(),
        kind,
        faces: faces.to_vec(),
    }
}

/// damBreak's system/blockMeshDict, typed from the file.
fn dam_break_spec() -> BlockMeshSpec {
    let (a, b, c) = (2.16438, 0.32876, 0.1);
    let mut vertices = Vec::new();
    for z in [0.0, c] {
        for y in [0.0, b, 4.0] {
            for x in [0.0, 2.0, a, 4.0] {
                vertices.push([x, y, z]);
            }
        }
    }
    let one = [1.0; 3];
    BlockMeshSpec {
        scale: 0.146,
        vertices,
        blocks: vec![
            hex([0, 1, 5, 4, 12, 13, 17, 16], [23, 8, 1], one),
            hex([2, 3, 7, 6, 14, 15, 19, 18], [19, 8, 1], one),
            hex([4, 5, 9, 8, 16, 17, 21, 20], [23, 42, 1], one),
            hex([5, 6, 10, 9, 17, 18, 22, 21], [4, 42, 1], one),
            hex([6, 7, 11, 10, 18, 19, 23, 22], [19, 42, 1], one),
        ],
        patches: vec![
            patch(
                "leftWall",
                PatchKind::Wall,
                &[[0, 12, 16, 4], [4, 16, 20, 8]],
            ),
            patch(
                "rightWall",
                PatchKind::Wall,
                &[[7, 19, 15, 3], [11, 23, 19, 7]],
            ),
            patch(
                "lowerWall",
                PatchKind::Wall,
                &[
                    [0, 1, 13, 12],
                    [1, 5, 17, 13],
                    [5, 6, 18, 17],
                    [2, 14, 18, 6],
                    [2, 3, 15, 14],
                ],
            ),
            patch(
                "atmosphere",
                PatchKind::Patch,
                &[[8, 20, 21, 9], [9, 21, 22, 10], [10, 22, 23, 11]],
            ),
        ],
        default_patch: ("defaultFaces".into(), PatchKind::Empty),
    }
}

#[test]
fn dam_break_tutorial_meshes_as_debians_block_mesh() {
    assert!(
        Path::new(DAM_BREAK).join("system/blockMeshDict").exists(),
        "the damBreak tutorial {DAM_BREAK} is missing: {INSTALL}"
    );
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("damBreak");
    copy_dir(Path::new(DAM_BREAK), &case);
    exact_points(&case.join("system/controlDict"));
    let foam = run_block_mesh(&case);
    let grit = block_mesh(&dam_break_spec()).unwrap();
    compare("damBreak", &grit, &foam);
}

const CONTROL_DICT: &str = r#"FoamFile
{
    version     2.0;
    format      ascii;
    class       dictionary;
    object      controlDict;
}
application     blockMesh;
startFrom       startTime;
startTime       0;
stopAt          endTime;
endTime         1;
deltaT          1;
writeControl    timeStep;
writeInterval   1;
writeFormat     ascii;
writePrecision  17;
"#;

/// A trapezoidal block (x1, x2, x3 along x, y, z) and, sharing its x-max face, a block turned
/// so that its x1 runs along y, x2 along x and x3 down, with a raised corner; graded in all
/// directions. `all_listed`: the faces that otherwise default listed in a patch `sides`.
fn graded_case(all_listed: bool) -> (String, BlockMeshSpec) {
    let vertices: Vec<Vec3> = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.2, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 0.8],
        [1.0, 0.0, 0.8],
        [1.2, 1.0, 0.8],
        [0.0, 1.0, 0.8],
        [2.5, 0.2, 0.0],
        [2.3, 1.3, 0.0],
        [2.5, 0.2, 0.8],
        [2.3, 1.3, 0.95],
    ];
    let blocks = vec![
        hex([0, 1, 2, 3, 4, 5, 6, 7], [4, 3, 5], [2.0, 0.5, 3.0]),
        hex([5, 6, 11, 10, 1, 2, 9, 8], [3, 6, 5], [0.5, 2.0, 1.0 / 3.0]),
    ];
    let mut patches = vec![
        patch(
            "lowerWall",
            PatchKind::Wall,
            &[[0, 3, 2, 1], [0, 4, 7, 3], [2, 1, 8, 9]],
        ),
        patch("outlet", PatchKind::Patch, &[[8, 9, 11, 10]]),
    ];
    if all_listed {
        patches.push(patch(
            "sides",
            PatchKind::Wall,
            &[
                [0, 1, 5, 4],
                [3, 7, 6, 2],
                [4, 5, 6, 7],
                [5, 1, 8, 10],
                [6, 11, 9, 2],
                [5, 10, 11, 6],
            ],
        ));
    }
    let v_text: Vec<String> = vertices
        .iter()
        .map(|v| format!("    ({:?} {:?} {:?})", v[0], v[1], v[2]))
        .collect();
    let b_text: Vec<String> = blocks
        .iter()
        .map(|b: &HexBlock| {
            let v: Vec<String> = b.vertices.iter().map(|v| v.to_string()).collect();
            format!(
                "    hex ({}) ({} {} {}) simpleGrading ({:?} {:?} {:?})",
                v.join(" "),
                b.cells[0],
                b.cells[1],
                b.cells[2],
                b.grading[0],
                b.grading[1],
                b.grading[2]
            )
        })
        .collect();
    let p_text: Vec<String> = patches
        .iter()
        .map(|p| {
            let f: Vec<String> = p
                .faces
                .iter()
                .map(|f| format!("            ({} {} {} {})", f[0], f[1], f[2], f[3]))
                .collect();
            format!(
                "    {}\n    {{\n        type {};\n        faces\n        (\n{}\n        );\n    }}",
                p.name,
                p.kind.as_str(),
                f.join("\n")
            )
        })
        .collect();
    let dict = format!(
        "FoamFile\n{{\n    version 2.0;\n    format ascii;\n    class dictionary;\n    object \
         blockMeshDict;\n}}\nscale 0.01;\nvertices\n(\n{}\n);\nblocks\n(\n{}\n);\nedges\n(\n);\n\
         boundary\n(\n{}\n);\ndefaultPatch\n{{\n    name sides;\n    type wall;\n}}\n\
         mergePatchPairs\n(\n);\n",
        v_text.join("\n"),
        b_text.join("\n"),
        p_text.join("\n")
    );
    let spec = BlockMeshSpec {
        scale: 0.01,
        vertices,
        blocks,
        patches,
        default_patch: ("sides".into(), PatchKind::Wall),
    };
    (dict, spec)
}

#[test]
fn graded_sheared_turned_blocks_mesh_as_debians_block_mesh() {
    for all_listed in [false, true] {
        let (dict, spec) = graded_case(all_listed);
        let dir = tempfile::tempdir().unwrap();
        let case = dir.path();
        std::fs::create_dir_all(case.join("system")).unwrap();
        std::fs::write(case.join("system/controlDict"), CONTROL_DICT).unwrap();
        std::fs::write(case.join("system/blockMeshDict"), dict).unwrap();
        let foam = run_block_mesh(case);
        let grit = block_mesh(&spec).unwrap();
        let name = if all_listed {
            "graded, every face listed"
        } else {
            "graded, default patch"
        };
        compare(name, &grit, &foam);
    }
}
