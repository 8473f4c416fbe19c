//! Unstructured finite-volume mesh with OpenFOAM polyMesh addressing.
//!
//! Faces `0..n_internal_faces` are internal (owner < neighbour, normal pointing from owner to
//! neighbour); the rest are boundary faces grouped by patch (`start`, `size`), normal pointing
//! out of the domain. Geometry is computed the way OpenFOAM's `primitiveMesh` does it:
//! face centre and area vector by triangle decomposition about the face's point average
//! (`primitiveMeshFaceCentresAndAreas.C`), cell centre and volume by pyramid decomposition about
//! the average of the cell's face centres (`primitiveMeshCellCentresAndVols.C`). Interpolation
//! weights and delta coefficients follow `surfaceInterpolation.C`.
use crate::error::{GritError, Result};
use crate::vec3::Vec3;
use crate::vec3::*;

/// OpenFOAM patch type, as written in `constant/polyMesh/boundary`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PatchKind {
    Patch,
    Wall,
    SymmetryPlane,
    Empty,
    /// Any other OpenFOAM type, kept verbatim.
    Other(String),
}

impl PatchKind {
    pub fn as_str(&self) -> &str {
        match self {
            PatchKind::Patch => "patch",
            PatchKind::Wall => "wall",
            PatchKind::SymmetryPlane => "symmetryPlane",
            PatchKind::Empty => "empty",
            PatchKind::Other(s) => s,
        }
    }
    pub fn parse(s: &str) -> Self {
        match s {
            "patch" => PatchKind::Patch,
            "wall" => PatchKind::Wall,
            "symmetryPlane" => PatchKind::SymmetryPlane,
            "empty" => PatchKind::Empty,
            o => PatchKind::Other(o.to_string()),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Patch {
    pub name: String,
    pub kind: PatchKind,
    /// First face (global face index).
    pub start: usize,
    /// Number of faces.
    pub size: usize,
}

impl Patch {
    pub fn faces(&self) -> std::ops::Range<usize> {
        self.start..self.start + self.size
    }
}

/// A polyMesh with its derived geometry.
#[derive(Clone, Debug)]
pub struct PolyMesh {
    pub points: Vec<Vec3>,
    pub faces: Vec<Vec<usize>>,
    pub owner: Vec<usize>,
    /// Neighbour of each internal face (`len == n_internal_faces`).
    pub neighbour: Vec<usize>,
    pub patches: Vec<Patch>,
    n_cells: usize,
    /// Face centres [m].
    pub face_centres: Vec<Vec3>,
    /// Face area vectors S_f [m^2] (owner → neighbour, or outward on the boundary).
    pub face_areas: Vec<Vec3>,
    /// |S_f| [m^2].
    pub mag_sf: Vec<f64>,
    /// Cell centres [m].
    pub cell_centres: Vec<Vec3>,
    /// Cell volumes [m^3].
    pub cell_volumes: Vec<f64>,
    /// Faces of each cell, CSR layout: `cell_faces[cell_face_start[c]..cell_face_start[c+1]]`.
    pub cell_face_start: Vec<usize>,
    pub cell_faces: Vec<usize>,
    /// Owner interpolation weight w_f of each internal face: phi_f = w phi_O + (1 - w) phi_N.
    pub weights: Vec<f64>,
    /// Non-orthogonal delta coefficient 1 / max(n·d, 0.05 |d|) per face (boundary: 1/(n·(C_f - C_c))).
    pub delta_coeffs: Vec<f64>,
    /// Non-orthogonal correction vector k_f = n - d · delta per internal face (zero on boundary).
    pub non_orth_corr: Vec<Vec3>,
    /// Axis-aligned bounding box of each cell (min, max).
    pub cell_bbox: Vec<(Vec3, Vec3)>,
    /// True when internal faces are in upper-triangular order (sorted by owner, then neighbour),
    /// which the DIC preconditioner relies on.
    pub upper_triangular: bool,
}

impl PolyMesh {
    /// Build a mesh from raw polyMesh lists and compute its geometry. Checks the addressing.
    /// The same cells and faces on moved points (the geometry computed anew).
    pub fn with_points(&self, points: Vec<Vec3>) -> Result<Self> {
        if points.len() != self.points.len() {
            return Err(GritError::invalid(
                "moved mesh points",
                points.len(),
                format!("the mesh has {} points", self.points.len()),
            ));
        }
        PolyMesh::new(
            points,
            self.faces.clone(),
            self.owner.clone(),
            self.neighbour.clone(),
            self.patches.clone(),
        )
    }

    pub fn new(
        points: Vec<Vec3>,
        faces: Vec<Vec<usize>>,
        owner: Vec<usize>,
        neighbour: Vec<usize>,
        patches: Vec<Patch>,
    ) -> Result<Self> {
        let nf = faces.len();
        let nif = neighbour.len();
        if owner.len() != nf {
            return Err(GritError::invalid(
                "polyMesh/owner",
                owner.len(),
                format!("must have one entry per face ({nf})"),
            ));
        }
        let mut next = nif;
        for p in &patches {
            if p.start != next {
                return Err(GritError::invalid(
                    format!("polyMesh/boundary/{}/startFace", p.name),
                    p.start,
                    format!(
                        "patches must follow the internal faces contiguously (expected {next})"
                    ),
                ));
            }
            next += p.size;
        }
        if next != nf {
            return Err(GritError::invalid(
                "polyMesh/boundary",
                next,
                format!("patches must cover all {nf} faces"),
            ));
        }
        let n_cells = owner
            .iter()
            .chain(neighbour.iter())
            .copied()
            .max()
            .map(|m| m + 1)
            .unwrap_or(0);
        for (f, face) in faces.iter().enumerate() {
            if face.len() < 3 {
                return Err(GritError::invalid(
                    format!("polyMesh/faces[{f}]"),
                    face.len(),
                    "a face needs at least 3 points",
                ));
            }
            if let Some(&bad) = face.iter().find(|&&i| i >= points.len()) {
                return Err(GritError::invalid(
                    format!("polyMesh/faces[{f}]"),
                    bad,
                    "point index out of range",
                ));
            }
        }
        let mut m = PolyMesh {
            points,
            faces,
            owner,
            neighbour,
            patches,
            n_cells,
            face_centres: vec![],
            face_areas: vec![],
            mag_sf: vec![],
            cell_centres: vec![],
            cell_volumes: vec![],
            cell_face_start: vec![],
            cell_faces: vec![],
            weights: vec![],
            delta_coeffs: vec![],
            non_orth_corr: vec![],
            cell_bbox: vec![],
            upper_triangular: false,
        };
        m.compute_geometry();
        if let Some(c) = m.cell_volumes.iter().position(|&v| !(v > 0.0)) {
            return Err(GritError::invalid(
                format!("polyMesh cell {c}"),
                m.cell_volumes[c],
                "cell volume must be > 0 (check face orientation)",
            ));
        }
        Ok(m)
    }

    pub fn n_cells(&self) -> usize {
        self.n_cells
    }
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }
    pub fn n_internal_faces(&self) -> usize {
        self.neighbour.len()
    }
    pub fn n_boundary_faces(&self) -> usize {
        self.faces.len() - self.neighbour.len()
    }
    pub fn cell_faces_of(&self, c: usize) -> &[usize] {
        &self.cell_faces[self.cell_face_start[c]..self.cell_face_start[c + 1]]
    }
    pub fn patch(&self, name: &str) -> Option<&Patch> {
        self.patches.iter().find(|p| p.name == name)
    }
    pub fn patch_index(&self, name: &str) -> Option<usize> {
        self.patches.iter().position(|p| p.name == name)
    }
    /// Patch index of a boundary face.
    pub fn patch_of_face(&self, f: usize) -> Option<usize> {
        self.patches.iter().position(|p| p.faces().contains(&f))
    }
    /// Sum of |S_f| over a patch [m^2].
    pub fn patch_area(&self, name: &str) -> f64 {
        self.patch(name)
            .map(|p| p.faces().map(|f| self.mag_sf[f]).sum())
            .unwrap_or(0.0)
    }
    /// Total volume [m^3].
    pub fn total_volume(&self) -> f64 {
        self.cell_volumes.iter().sum()
    }
    /// Bounding box of all points.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &self.points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    }
    /// Characteristic cell length dx_c = V_c^(1/3) [m].
    pub fn cell_length(&self, c: usize) -> f64 {
        self.cell_volumes[c].cbrt()
    }
    /// The other cell of internal face `f` seen from cell `c`.
    #[inline]
    pub fn across(&self, f: usize, c: usize) -> usize {
        if self.owner[f] == c {
            self.neighbour[f]
        } else {
            self.owner[f]
        }
    }

    fn compute_geometry(&mut self) {
        let nf = self.faces.len();
        let nif = self.neighbour.len();
        let nc = self.n_cells;
        // Faces: OpenFOAM primitiveMeshFaceCentresAndAreas.
        self.face_centres = Vec::with_capacity(nf);
        self.face_areas = Vec::with_capacity(nf);
        for face in &self.faces {
            let (c, s) = face_centre_area(&self.points, face);
            self.face_centres.push(c);
            self.face_areas.push(s);
        }
        self.mag_sf = self.face_areas.iter().map(|&s| norm(s)).collect();
        // Cell → faces (CSR).
        let mut count = vec![0usize; nc + 1];
        for f in 0..nf {
            count[self.owner[f]] += 1;
            if f < nif {
                count[self.neighbour[f]] += 1;
            }
        }
        let mut start = vec![0usize; nc + 1];
        for c in 0..nc {
            start[c + 1] = start[c] + count[c];
        }
        let mut fill = start.clone();
        let mut cf = vec![0usize; start[nc]];
        for f in 0..nf {
            let o = self.owner[f];
            cf[fill[o]] = f;
            fill[o] += 1;
            if f < nif {
                let n = self.neighbour[f];
                cf[fill[n]] = f;
                fill[n] += 1;
            }
        }
        self.cell_face_start = start;
        self.cell_faces = cf;
        // Cells: OpenFOAM primitiveMeshCellCentresAndVols.
        let mut c_est = vec![ZERO; nc];
        let mut n_cf = vec![0usize; nc];
        for f in 0..nf {
            let o = self.owner[f];
            c_est[o] = add(c_est[o], self.face_centres[f]);
            n_cf[o] += 1;
            if f < nif {
                let n = self.neighbour[f];
                c_est[n] = add(c_est[n], self.face_centres[f]);
                n_cf[n] += 1;
            }
        }
        for c in 0..nc {
            c_est[c] = scale(c_est[c], 1.0 / n_cf[c].max(1) as f64);
        }
        let mut ctrs = vec![ZERO; nc];
        let mut vols = vec![0.0; nc];
        for f in 0..nf {
            let cf_ = self.face_centres[f];
            let sf = self.face_areas[f];
            let o = self.owner[f];
            let pyr3 = dot(sf, sub(cf_, c_est[o]));
            let pc = add(scale(cf_, 0.75), scale(c_est[o], 0.25));
            axpy(&mut ctrs[o], pyr3, pc);
            vols[o] += pyr3;
            if f < nif {
                let n = self.neighbour[f];
                let pyr3 = dot(sf, sub(c_est[n], cf_));
                let pc = add(scale(cf_, 0.75), scale(c_est[n], 0.25));
                axpy(&mut ctrs[n], pyr3, pc);
                vols[n] += pyr3;
            }
        }
        for c in 0..nc {
            if vols[c].abs() > 1e-300 {
                ctrs[c] = scale(ctrs[c], 1.0 / vols[c]);
            } else {
                ctrs[c] = c_est[c];
            }
            vols[c] /= 3.0;
        }
        self.cell_centres = ctrs;
        self.cell_volumes = vols;
        // Interpolation (OpenFOAM surfaceInterpolation::makeWeights / makeNonOrthDeltaCoeffs).
        self.weights = vec![1.0; nif];
        self.delta_coeffs = vec![0.0; nf];
        self.non_orth_corr = vec![ZERO; nf];
        for f in 0..nif {
            let o = self.owner[f];
            let n = self.neighbour[f];
            let sf = self.face_areas[f];
            let cf_ = self.face_centres[f];
            let d_own = dot(sf, sub(cf_, self.cell_centres[o]));
            let d_nei = dot(sf, sub(self.cell_centres[n], cf_));
            self.weights[f] = if (d_own + d_nei).abs() > 0.0 {
                d_nei / (d_own + d_nei)
            } else {
                0.5
            };
            let d = sub(self.cell_centres[n], self.cell_centres[o]);
            let nhat = scale(sf, 1.0 / self.mag_sf[f]);
            let delta = 1.0 / dot(nhat, d).max(0.05 * norm(d));
            self.delta_coeffs[f] = delta;
            self.non_orth_corr[f] = sub(nhat, scale(d, delta));
        }
        for f in nif..nf {
            let o = self.owner[f];
            let nhat = scale(self.face_areas[f], 1.0 / self.mag_sf[f]);
            let d = sub(self.face_centres[f], self.cell_centres[o]);
            self.delta_coeffs[f] = 1.0 / dot(nhat, d).max(0.05 * norm(d));
        }
        // Bounding boxes.
        self.cell_bbox = vec![([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]); nc];
        for f in 0..nf {
            let cells: &[usize] = if f < nif {
                &[self.owner[f], self.neighbour[f]]
            } else {
                std::slice::from_ref(&self.owner[f])
            };
            for &c in cells {
                let bb = &mut self.cell_bbox[c];
                for &p in &self.faces[f] {
                    let x = self.points[p];
                    for k in 0..3 {
                        bb.0[k] = bb.0[k].min(x[k]);
                        bb.1[k] = bb.1[k].max(x[k]);
                    }
                }
            }
        }
        self.upper_triangular = (0..nif).all(|f| self.owner[f] < self.neighbour[f])
            && (1..nif).all(|f| {
                (self.owner[f - 1], self.neighbour[f - 1]) < (self.owner[f], self.neighbour[f])
            });
    }

    /// Maximum non-orthogonality angle [deg] over internal faces (OpenFOAM checkMesh's measure).
    pub fn max_non_orthogonality(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for f in 0..self.n_internal_faces() {
            let d = sub(
                self.cell_centres[self.neighbour[f]],
                self.cell_centres[self.owner[f]],
            );
            let c = dot(d, self.face_areas[f]) / (norm(d) * self.mag_sf[f]);
            worst = worst.max(c.clamp(-1.0, 1.0).acos().to_degrees());
        }
        worst
    }

    /// Sum over each cell of its outward face area vectors; zero (to round-off) for a closed mesh.
    pub fn max_open_cell(&self) -> f64 {
        let nif = self.n_internal_faces();
        let mut s = vec![ZERO; self.n_cells];
        let mut a = vec![0.0; self.n_cells];
        for f in 0..self.n_faces() {
            let o = self.owner[f];
            s[o] = add(s[o], self.face_areas[f]);
            a[o] += self.mag_sf[f];
            if f < nif {
                let n = self.neighbour[f];
                s[n] = sub(s[n], self.face_areas[f]);
                a[n] += self.mag_sf[f];
            }
        }
        (0..self.n_cells)
            .map(|c| norm(s[c]) / a[c])
            .fold(0.0, f64::max)
    }

    /// Is point `x` inside cell `c`? Face-plane test: (x - C_f)·S_f,out <= tol for every face
    /// (OpenFOAM's `pointInCell` with face centres). Returns the largest signed distance
    /// outside any face plane (negative inside).
    pub fn point_cell_violation(&self, x: Vec3, c: usize) -> f64 {
        let mut worst = f64::NEG_INFINITY;
        for &f in self.cell_faces_of(c) {
            let mut s = self.face_areas[f];
            if self.owner[f] != c {
                s = scale(s, -1.0);
            }
            let dist = dot(sub(x, self.face_centres[f]), s) / self.mag_sf[f];
            if dist > worst {
                worst = dist;
            }
        }
        worst
    }
}

/// Face centre and area vector, as OpenFOAM computes them.
pub fn face_centre_area(points: &[Vec3], face: &[usize]) -> (Vec3, Vec3) {
    let np = face.len();
    if np == 3 {
        let (a, b, c) = (points[face[0]], points[face[1]], points[face[2]]);
        let ctr = scale(add(add(a, b), c), 1.0 / 3.0);
        return (ctr, scale(cross(sub(b, a), sub(c, a)), 0.5));
    }
    let mut f_centre = ZERO;
    for &p in face {
        f_centre = add(f_centre, points[p]);
    }
    f_centre = scale(f_centre, 1.0 / np as f64);
    let mut sum_n = ZERO;
    let mut sum_a = 0.0;
    let mut sum_ac = ZERO;
    for i in 0..np {
        let this = points[face[i]];
        let next = points[face[(i + 1) % np]];
        let c = add(add(this, next), f_centre);
        let n = cross(sub(next, this), sub(f_centre, this));
        let a = norm(n);
        sum_n = add(sum_n, n);
        sum_a += a;
        axpy(&mut sum_ac, a, c);
    }
    if sum_a < 1e-300 {
        (f_centre, ZERO)
    } else {
        (scale(sum_ac, 1.0 / (3.0 * sum_a)), scale(sum_n, 0.5))
    }
}
