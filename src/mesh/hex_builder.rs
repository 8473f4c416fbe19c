//! Build a polyMesh from hexahedral cells given by their 8 vertices (OpenFOAM `hex` model
//! ordering: 0-3 the bottom quad counter-clockwise seen from the top, 4-7 above them).
//! Faces are matched by their vertex sets, internal faces are put in upper-triangular order and
//! boundary faces are assigned to patches by a classifier on (face centre, unit normal, vertices).
use super::poly_mesh::{face_centre_area, Patch, PatchKind, PolyMesh};
use crate::error::{GritError, Result};
use crate::vec3::Vec3;
use crate::vec3::*;
use rustc_hash::FxHashMap;

/// Outward faces of the OpenFOAM hex model (`cellModels`), local vertex numbers.
pub const HEX_FACES: [[usize; 4]; 6] = [
    [0, 4, 7, 3],
    [1, 2, 6, 5],
    [0, 1, 5, 4],
    [3, 7, 6, 2],
    [0, 3, 2, 1],
    [4, 5, 6, 7],
];

/// Assemble the mesh. `patches` lists (name, kind); `classify(centre, unit_normal, vertices)`
/// returns (patch index, rank) of a boundary face. A patch's faces are ordered by rank, faces of
/// equal rank by cell, then by the cell's face in [`HEX_FACES`] order.
pub fn build_hex_mesh(
    points: Vec<Vec3>,
    cells: &[[usize; 8]],
    patches: &[(&str, PatchKind)],
    classify: impl Fn(Vec3, Vec3, &[usize; 4]) -> (usize, usize),
) -> Result<PolyMesh> {
    let mut lookup: FxHashMap<[usize; 4], usize> = FxHashMap::default();
    // (vertices as seen from the first cell, first cell, second cell)
    let mut found: Vec<([usize; 4], usize, Option<usize>)> = Vec::with_capacity(cells.len() * 3);
    for (c, hex) in cells.iter().enumerate() {
        for lf in HEX_FACES {
            let verts = [hex[lf[0]], hex[lf[1]], hex[lf[2]], hex[lf[3]]];
            let mut key = verts;
            key.sort_unstable();
            match lookup.get(&key) {
                Some(&i) => found[i].2 = Some(c),
                None => {
                    lookup.insert(key, found.len());
                    found.push((verts, c, None));
                }
            }
        }
    }
    let mut internal: Vec<(usize, usize, [usize; 4])> = Vec::new();
    // Per patch: (rank, vertices, owner).
    let mut boundary: Vec<Vec<(usize, [usize; 4], usize)>> = vec![Vec::new(); patches.len()];
    for (verts, c1, c2) in found {
        match c2 {
            Some(c2) => internal.push((c1, c2, verts)),
            None => {
                let (ctr, s) = face_centre_area(&points, &verts);
                let n = scale(s, 1.0 / norm(s));
                let (p, rank) = classify(ctr, n, &verts);
                let Some(faces) = boundary.get_mut(p) else {
                    return Err(GritError::invalid(
                        format!("hex mesh boundary face {verts:?}"),
                        p,
                        format!(
                            "the classifier must return a patch index below {}",
                            patches.len()
                        ),
                    ));
                };
                faces.push((rank, verts, c1));
            }
        }
    }
    // c1 < c2 always (cells visited in order), so owner = c1 keeps the face orientation.
    internal.sort_by_key(|&(o, n, _)| (o, n));
    let mut faces: Vec<Vec<usize>> = Vec::new();
    let mut owner = Vec::new();
    let mut neighbour = Vec::new();
    for (o, n, v) in internal {
        faces.push(v.to_vec());
        owner.push(o);
        neighbour.push(n);
    }
    let mut plist = Vec::new();
    for ((name, kind), mut pfaces) in patches.iter().zip(boundary) {
        let start = faces.len();
        // Stable: faces of equal rank stay in cell order.
        pfaces.sort_by_key(|&(rank, _, _)| rank);
        for &(_, v, o) in &pfaces {
            faces.push(v.to_vec());
            owner.push(o);
        }
        plist.push(Patch {
            name: name.to_string(),
            kind: kind.clone(),
            start,
            size: pfaces.len(),
        });
    }
    PolyMesh::new(points, faces, owner, neighbour, plist)
}

/// Nodes of a 1-D graded distribution on [0, 1]: `n` cells, `ratio` = last cell / first cell
/// (OpenFOAM blockMesh `simpleGrading` expansion ratio).
pub fn graded_nodes(n: usize, ratio: f64) -> Vec<f64> {
    assert!(n >= 1);
    if n == 1 || (ratio - 1.0).abs() < 1e-12 {
        return (0..=n).map(|i| i as f64 / n as f64).collect();
    }
    let q = ratio.powf(1.0 / (n as f64 - 1.0));
    let total: f64 = (0..n).map(|i| q.powi(i as i32)).sum();
    let mut out = vec![0.0];
    let mut acc = 0.0;
    for i in 0..n {
        acc += q.powi(i as i32);
        out.push(acc / total);
    }
    out[n] = 1.0;
    out
}

/// The six sides of [`box_mesh`], in order.
pub const BOX_PATCHES: [(&str, PatchKind); 6] = [
    ("xmin", PatchKind::Patch),
    ("xmax", PatchKind::Patch),
    ("ymin", PatchKind::Wall),
    ("ymax", PatchKind::Wall),
    ("zmin", PatchKind::Wall),
    ("zmax", PatchKind::Wall),
];

/// Axis-aligned box [lo, hi] of nx × ny × nz hexes, with the six sides as patches named
/// `xmin, xmax, ymin, ymax, zmin, zmax` (in that order).
pub fn box_mesh(lo: Vec3, hi: Vec3, n: [usize; 3]) -> Result<PolyMesh> {
    let idx = |i: usize, j: usize, k: usize| (k * (n[1] + 1) + j) * (n[0] + 1) + i;
    let mut pts = Vec::new();
    for k in 0..=n[2] {
        for j in 0..=n[1] {
            for i in 0..=n[0] {
                pts.push([
                    lo[0] + (hi[0] - lo[0]) * i as f64 / n[0] as f64,
                    lo[1] + (hi[1] - lo[1]) * j as f64 / n[1] as f64,
                    lo[2] + (hi[2] - lo[2]) * k as f64 / n[2] as f64,
                ]);
            }
        }
    }
    let mut cells = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                cells.push([
                    idx(i, j, k),
                    idx(i + 1, j, k),
                    idx(i + 1, j + 1, k),
                    idx(i, j + 1, k),
                    idx(i, j, k + 1),
                    idx(i + 1, j, k + 1),
                    idx(i + 1, j + 1, k + 1),
                    idx(i, j + 1, k + 1),
                ]);
            }
        }
    }
    build_hex_mesh(pts, &cells, &BOX_PATCHES, |_, nrm, _| {
        let k = (0..3)
            .max_by(|&a, &b| nrm[a].abs().total_cmp(&nrm[b].abs()))
            .unwrap();
        (2 * k + usize::from(nrm[k] > 0.0), 0)
    })
}
