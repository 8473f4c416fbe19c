//! Particle-to-cell location on any polyMesh.
//!
//! A uniform bin grid over the mesh bounding box lists, per bin, the cells whose bounding box
//! overlaps it. A point is tested first against its last cell and that cell's face neighbours
//! (warm start), then against the cells of its bin, with the exact face-plane test
//! (x - C_f)·S_f,out <= 0 for every face (OpenFOAM `pointInCell` with face centres). A point
//! no cell contains (outside the mesh, or in a sliver that warped faces leave uncovered)
//! falls back to the candidate with the smallest violation when that is below
//! `1e-9 × cell length`, else it is reported outside (`None`).
use crate::mesh::PolyMesh;
use crate::vec3::Vec3;
use rayon::prelude::*;

pub struct CellLocator {
    lo: Vec3,
    inv_h: Vec3,
    n: [usize; 3],
    start: Vec<u32>,
    cells: Vec<u32>,
}

impl CellLocator {
    /// Bins of about the mean cell size (at most ~4 bins per cell).
    pub fn new(mesh: &PolyMesh) -> Self {
        let (mut lo, mut hi) = mesh.bounds();
        let ext: Vec<f64> = (0..3).map(|k| hi[k] - lo[k]).collect();
        let l = ext.iter().cloned().fold(0.0, f64::max);
        for k in 0..3 {
            lo[k] -= 1e-9 * l;
            hi[k] += 1e-9 * l;
        }
        let h = (mesh.total_volume() / mesh.n_cells().max(1) as f64)
            .cbrt()
            .max(1e-12 * l);
        let mut n = [1usize; 3];
        for k in 0..3 {
            n[k] = (((hi[k] - lo[k]) / h).ceil() as usize).clamp(1, 1024);
        }
        let inv_h = [
            n[0] as f64 / (hi[0] - lo[0]),
            n[1] as f64 / (hi[1] - lo[1]),
            n[2] as f64 / (hi[2] - lo[2]),
        ];
        let nbins = n[0] * n[1] * n[2];
        let range = |c: usize, k: usize, inv: &Vec3| -> (usize, usize) {
            let (a, b) = mesh.cell_bbox[c];
            let i0 = ((a[k] - lo[k]) * inv[k]).floor().max(0.0) as usize;
            let i1 = ((b[k] - lo[k]) * inv[k]).floor().max(0.0) as usize;
            (i0.min(n[k] - 1), i1.min(n[k] - 1))
        };
        let mut count = vec![0u32; nbins + 1];
        for c in 0..mesh.n_cells() {
            let (x0, x1) = range(c, 0, &inv_h);
            let (y0, y1) = range(c, 1, &inv_h);
            let (z0, z1) = range(c, 2, &inv_h);
            for z in z0..=z1 {
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        count[(z * n[1] + y) * n[0] + x] += 1;
                    }
                }
            }
        }
        let mut start = vec![0u32; nbins + 1];
        for b in 0..nbins {
            start[b + 1] = start[b] + count[b];
        }
        let mut fill: Vec<u32> = start.clone();
        let mut cells = vec![0u32; start[nbins] as usize];
        for c in 0..mesh.n_cells() {
            let (x0, x1) = range(c, 0, &inv_h);
            let (y0, y1) = range(c, 1, &inv_h);
            let (z0, z1) = range(c, 2, &inv_h);
            for z in z0..=z1 {
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        let b = (z * n[1] + y) * n[0] + x;
                        cells[fill[b] as usize] = c as u32;
                        fill[b] += 1;
                    }
                }
            }
        }
        CellLocator {
            lo,
            inv_h,
            n,
            start,
            cells,
        }
    }

    fn bin(&self, x: Vec3) -> Option<usize> {
        let mut idx = [0usize; 3];
        for k in 0..3 {
            let s = (x[k] - self.lo[k]) * self.inv_h[k];
            if !(s >= 0.0) || s >= self.n[k] as f64 {
                return None;
            }
            idx[k] = s as usize;
        }
        Some((idx[2] * self.n[1] + idx[1]) * self.n[0] + idx[0])
    }

    /// Cell containing `x`, trying `hint` (a previous cell) and its neighbours first.
    pub fn locate(&self, mesh: &PolyMesh, x: Vec3, hint: Option<usize>) -> Option<usize> {
        if let Some(h) = hint.filter(|&h| h < mesh.n_cells()) {
            if mesh.point_cell_violation(x, h) <= 0.0 {
                return Some(h);
            }
            for &f in mesh.cell_faces_of(h) {
                if f < mesh.n_internal_faces() {
                    let nb = mesh.across(f, h);
                    if mesh.point_cell_violation(x, nb) <= 0.0 {
                        return Some(nb);
                    }
                }
            }
        }
        let b = self.bin(x)?;
        let cand = &self.cells[self.start[b] as usize..self.start[b + 1] as usize];
        let mut best: Option<(f64, usize)> = None;
        for &c in cand {
            let c = c as usize;
            let (lo, hi) = mesh.cell_bbox[c];
            if (0..3).any(|k| x[k] < lo[k] || x[k] > hi[k]) {
                continue;
            }
            let v = mesh.point_cell_violation(x, c);
            if v <= 0.0 {
                return Some(c);
            }
            if best.map(|(bv, _)| v < bv).unwrap_or(true) {
                best = Some((v, c));
            }
        }
        best.filter(|&(v, c)| v < 1e-9 * mesh.cell_length(c))
            .map(|(_, c)| c)
    }

    /// Locate many points in parallel, updating `cells` (used as hints, then overwritten).
    pub fn locate_all(&self, mesh: &PolyMesh, x: &[Vec3], cells: &mut Vec<Option<usize>>) {
        cells.resize(x.len(), None);
        if x.len() < 4096 {
            for (xi, ci) in x.iter().zip(cells.iter_mut()) {
                *ci = self.locate(mesh, *xi, *ci);
            }
        } else {
            x.par_iter()
                .zip(cells.par_iter_mut())
                .for_each(|(xi, ci)| *ci = self.locate(mesh, *xi, *ci));
        }
    }
}
