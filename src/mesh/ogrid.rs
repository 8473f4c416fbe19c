//! O-grid generator for the cylindrical sample (thesis Ch. 4, Fig. 4.2; Ch. 5.3 and 6.2.1).
//!
//! Cross-section: a square core of half-width `a` (cells `n_core` × `n_core`) and four outer
//! blocks. Each outer block has `n_transition` cells blending from the square edge to a circle of
//! radius `r_transition`, then `n_outer` cells on concentric circles out to the sample radius R,
//! graded by `radial_grading` (last/first cell). The cross-section is extruded over the height in
//! `n_z` layers. Cells per layer: n_core² + 4 n_core (n_transition + n_outer).
//!
//! Patches (in this order): `inlet` (side wall), `outlet` (top faces whose centre lies within
//! `outlet_radius` of the axis), `top` (the rest of the top wall), `bottom`. The outlet is the
//! set of whole top faces within r_out, so its area differs from π r_out²;
//! [`OGridMesh::outlet_area`] reports the meshed area next to the nominal one.
//!
//! [`AnnulusParams`] generates the perforated (hollow) variant: only the concentric-circle ring,
//! from the perforation radius to R, with the tunnel wall as the `outlet` patch.
use super::hex_builder::{build_hex_mesh, graded_nodes};
use super::poly_mesh::{PatchKind, PolyMesh};
use crate::error::{GritError, Result};
use crate::vec3::Vec3;
use rustc_hash::FxHashMap;
use std::f64::consts::PI;

/// Parameters of the full-cylinder O-grid. Lengths in metres.
#[derive(Clone, Debug, PartialEq)]
pub struct OGridParams {
    /// Sample diameter D [m] (thesis: 15.12e-3).
    pub diameter: f64,
    /// Sample height H [m] (thesis: 6.471e-3 Ch. 5, 6.008e-3 Ch. 6).
    pub height: f64,
    /// Outlet (perforation) radius on the top wall [m] (penetrometer inradius 0.7e-3).
    pub outlet_radius: f64,
    /// Cells along a side of the core square (= cells per quarter circumference).
    pub n_core: usize,
    /// Radial cells from the square edge to the transition circle.
    pub n_transition: usize,
    /// Radial cells from the transition circle to the side wall.
    pub n_outer: usize,
    /// Axial layers.
    pub n_z: usize,
    /// Core half-width a / R.
    pub core_fraction: f64,
    /// Transition circle radius r_t / R (must exceed sqrt(2) a / R).
    pub transition_fraction: f64,
    /// Outer ring expansion ratio (last cell at R / first cell at r_t).
    pub radial_grading: f64,
}

impl Default for OGridParams {
    /// A 3920-cell mesh of the Ch. 5 sample (n_core 14, 4 + 10 radial, 4 layers).
    fn default() -> Self {
        OGridParams {
            diameter: 15.12e-3,
            height: 6.471e-3,
            outlet_radius: 0.7e-3,
            n_core: 14,
            n_transition: 4,
            n_outer: 10,
            n_z: 4,
            core_fraction: 0.3,
            transition_fraction: 0.55,
            radial_grading: 1.0,
        }
    }
}

impl OGridParams {
    pub fn cells_per_layer(&self) -> usize {
        self.n_core * self.n_core + 4 * self.n_core * (self.n_transition + self.n_outer)
    }
    pub fn n_cells(&self) -> usize {
        self.cells_per_layer() * self.n_z
    }
    /// Nominal cell lengths (core, radial outer, tangential at R, axial) [m].
    pub fn nominal_spacing(&self) -> [f64; 4] {
        let r = 0.5 * self.diameter;
        let a = self.core_fraction * r;
        let rt = self.transition_fraction * r;
        [
            2.0 * a / self.n_core as f64,
            (r - rt) / self.n_outer as f64,
            2.0 * PI * r / (4 * self.n_core) as f64,
            self.height / self.n_z as f64,
        ]
    }
    /// Choose counts so that the in-plane and axial nominal cell length is about `dx`.
    pub fn with_spacing(diameter: f64, height: f64, outlet_radius: f64, dx: f64) -> Self {
        let base = OGridParams {
            diameter,
            height,
            outlet_radius,
            ..Default::default()
        };
        let r = 0.5 * diameter;
        let a = base.core_fraction * r;
        let rt = base.transition_fraction * r;
        let n_core = ((2.0 * a / dx).round() as usize).max(2);
        let n_transition = (((rt - a) / dx).round() as usize).max(1);
        let n_outer = (((r - rt) / dx).round() as usize).max(1);
        let n_z = ((height / dx).round() as usize).max(1);
        OGridParams {
            n_core,
            n_transition,
            n_outer,
            n_z,
            ..base
        }
    }
    /// Choose counts whose total is as close as possible to `target` cells, keeping the
    /// core, radial and axial cell lengths within a factor ~3 of each other.
    pub fn with_target_cells(
        diameter: f64,
        height: f64,
        outlet_radius: f64,
        target: usize,
    ) -> Self {
        let base = OGridParams {
            diameter,
            height,
            outlet_radius,
            ..Default::default()
        };
        let mut best: Option<(usize, f64, OGridParams)> = None;
        for n_core in 2..60 {
            for n_rad in 2..60 {
                for n_z in 1..60 {
                    let n_transition = ((n_rad as f64 * 0.3).round() as usize).max(1);
                    let n_outer = n_rad - n_transition.min(n_rad - 1);
                    let p = OGridParams {
                        n_core,
                        n_transition,
                        n_outer,
                        n_z,
                        ..base.clone()
                    };
                    let s = p.nominal_spacing();
                    let (lo, hi) = s
                        .iter()
                        .fold((f64::MAX, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
                    let aspect = hi / lo;
                    if aspect > 3.0 {
                        continue;
                    }
                    let miss = p.n_cells().abs_diff(target);
                    let better = match &best {
                        None => true,
                        Some((m, asp, _)) => miss < *m || (miss == *m && aspect < *asp),
                    };
                    if better {
                        best = Some((miss, aspect, p));
                    }
                }
            }
        }
        best.map(|b| b.2).unwrap_or(base)
    }
    pub fn validate(&self) -> Result<()> {
        let pos = |k: &str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(GritError::invalid(k, v, "must be > 0"))
            }
        };
        pos("mesh.diameter", self.diameter)?;
        pos("mesh.height", self.height)?;
        pos("mesh.outlet_radius", self.outlet_radius)?;
        if self.outlet_radius >= 0.5 * self.diameter {
            return Err(GritError::invalid(
                "mesh.outlet_radius",
                self.outlet_radius,
                "must be < diameter / 2",
            ));
        }
        for (k, v) in [
            ("mesh.n_core", self.n_core),
            ("mesh.n_transition", self.n_transition),
            ("mesh.n_outer", self.n_outer),
            ("mesh.n_z", self.n_z),
        ] {
            if v == 0 {
                return Err(GritError::invalid(k, v, "must be >= 1"));
            }
        }
        if !(self.core_fraction > 0.0
            && self.core_fraction * 2f64.sqrt() < self.transition_fraction
            && self.transition_fraction < 1.0)
        {
            return Err(GritError::invalid(
                "mesh.transition_fraction",
                self.transition_fraction,
                format!(
                    "must lie in (sqrt(2) * core_fraction, 1) = ({:.3}, 1)",
                    self.core_fraction * 2f64.sqrt()
                ),
            ));
        }
        pos("mesh.radial_grading", self.radial_grading)
    }

    /// Generate the mesh.
    pub fn build(&self) -> Result<PolyMesh> {
        self.validate()?;
        let r = 0.5 * self.diameter;
        let a = self.core_fraction * r;
        let rt = self.transition_fraction * r;
        let n = self.n_core;
        let mut nodes = NodeSet::new(r);
        let mut quads: Vec<[usize; 4]> = Vec::new();
        // Core.
        let cx = |i: usize| -a + 2.0 * a * i as f64 / n as f64;
        let mut core = vec![vec![0usize; n + 1]; n + 1];
        for (i, row) in core.iter_mut().enumerate() {
            for (j, id) in row.iter_mut().enumerate() {
                *id = nodes.get([cx(i), cx(j)]);
            }
        }
        for i in 0..n {
            for j in 0..n {
                quads.push([
                    core[i][j],
                    core[i + 1][j],
                    core[i + 1][j + 1],
                    core[i][j + 1],
                ]);
            }
        }
        // Outer blocks.
        let outer = graded_nodes(self.n_outer, self.radial_grading);
        let nrad = self.n_transition + self.n_outer;
        for side in 0..4 {
            let (cs, sn) = ((side as f64) * PI / 2.0).cos_sin();
            let rot = |p: [f64; 2]| [cs * p[0] - sn * p[1], sn * p[0] + cs * p[1]];
            let mut ids = vec![vec![0usize; nrad + 1]; n + 1];
            for (i, col) in ids.iter_mut().enumerate() {
                let t = -1.0 + 2.0 * i as f64 / n as f64;
                let sq = [a, a * t];
                let th = t * PI / 4.0;
                for (j, id) in col.iter_mut().enumerate() {
                    let p = if j <= self.n_transition {
                        let s = j as f64 / self.n_transition as f64;
                        [
                            (1.0 - s) * sq[0] + s * rt * th.cos(),
                            (1.0 - s) * sq[1] + s * rt * th.sin(),
                        ]
                    } else {
                        let rr = rt + (r - rt) * outer[j - self.n_transition];
                        [rr * th.cos(), rr * th.sin()]
                    };
                    // Snap the core edge to the exact core coordinates so nodes are shared.
                    let p = if j == 0 { sq } else { p };
                    *id = nodes.get(rot(p));
                }
            }
            for i in 0..n {
                for j in 0..nrad {
                    quads.push([ids[i][j], ids[i + 1][j], ids[i + 1][j + 1], ids[i][j + 1]]);
                }
            }
        }
        let ro = self.outlet_radius;
        let mesh = extrude(&nodes.xy, &quads, self.height, self.n_z, r, |x, nz| {
            if nz > 0.5 {
                if (x[0] * x[0] + x[1] * x[1]).sqrt() < ro {
                    1
                } else {
                    2
                }
            } else if nz < -0.5 {
                3
            } else {
                0
            }
        })?;
        Ok(mesh)
    }
}

/// Parameters of the hollow (perforated) sample: concentric-circle ring from the tunnel wall
/// (radius `r_inner`, patch `outlet`) to the side wall (`inlet`), `top` and `bottom` walls.
#[derive(Clone, Debug, PartialEq)]
pub struct AnnulusParams {
    pub diameter: f64,
    pub height: f64,
    /// Tunnel (perforation) radius [m].
    pub r_inner: f64,
    /// Cells around the circumference.
    pub n_theta: usize,
    /// Radial cells (ignored when `radial_nodes` is given).
    pub n_radial: usize,
    pub n_z: usize,
    /// Expansion ratio of the radial cells (outermost / innermost).
    pub radial_grading: f64,
    /// Explicit radii of the radial nodes, from r_inner to R inclusive (overrides the grading).
    pub radial_nodes: Option<Vec<f64>>,
}

impl Default for AnnulusParams {
    fn default() -> Self {
        AnnulusParams {
            diameter: 15.12e-3,
            height: 6.008e-3,
            r_inner: 0.7e-3,
            n_theta: 48,
            n_radial: 24,
            n_z: 4,
            radial_grading: 8.0,
            radial_nodes: None,
        }
    }
}

impl AnnulusParams {
    pub fn radii(&self) -> Vec<f64> {
        match &self.radial_nodes {
            Some(v) => v.clone(),
            None => {
                let r = 0.5 * self.diameter;
                graded_nodes(self.n_radial, self.radial_grading)
                    .iter()
                    .map(|s| self.r_inner + (r - self.r_inner) * s)
                    .collect()
            }
        }
    }
    pub fn build(&self) -> Result<PolyMesh> {
        let r = 0.5 * self.diameter;
        let radii = self.radii();
        if radii.len() < 2
            || (radii[0] - self.r_inner).abs() > 1e-12 * r
            || (radii[radii.len() - 1] - r).abs() > 1e-12 * r
            || radii.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(GritError::invalid(
                "mesh.radial_nodes",
                format!("{radii:?}"),
                "must increase strictly from r_inner to diameter / 2",
            ));
        }
        if self.n_theta < 3 || self.n_z == 0 {
            return Err(GritError::invalid(
                "mesh.n_theta",
                self.n_theta,
                "must be >= 3 (and n_z >= 1)",
            ));
        }
        let mut nodes = NodeSet::new(r);
        let nt = self.n_theta;
        let mut ids = vec![vec![0usize; radii.len()]; nt];
        for (i, row) in ids.iter_mut().enumerate() {
            let th = 2.0 * PI * i as f64 / nt as f64;
            for (j, id) in row.iter_mut().enumerate() {
                *id = nodes.get([radii[j] * th.cos(), radii[j] * th.sin()]);
            }
        }
        let mut quads = Vec::new();
        for i in 0..nt {
            for j in 0..radii.len() - 1 {
                let i1 = (i + 1) % nt;
                quads.push([ids[i][j], ids[i][j + 1], ids[i1][j + 1], ids[i1][j]]);
            }
        }
        let rmid = 0.5 * (self.r_inner + r);
        extrude(&nodes.xy, &quads, self.height, self.n_z, r, |x, nz| {
            if nz > 0.5 {
                2
            } else if nz < -0.5 {
                3
            } else if (x[0] * x[0] + x[1] * x[1]).sqrt() > rmid {
                0
            } else {
                1
            }
        })
    }
}

/// 2-D node set with exact sharing of coincident nodes.
struct NodeSet {
    xy: Vec<[f64; 2]>,
    map: FxHashMap<(i64, i64), usize>,
    q: f64,
}

impl NodeSet {
    fn new(r: f64) -> Self {
        NodeSet {
            xy: Vec::new(),
            map: FxHashMap::default(),
            q: 1e-9 * r,
        }
    }
    fn get(&mut self, p: [f64; 2]) -> usize {
        let key = (
            (p[0] / self.q).round() as i64,
            (p[1] / self.q).round() as i64,
        );
        // Look in the neighbouring bins too, so that round-off never splits a shared node.
        for dx in -1..=1 {
            for dy in -1..=1 {
                if let Some(&i) = self.map.get(&(key.0 + dx, key.1 + dy)) {
                    return i;
                }
            }
        }
        self.xy.push(p);
        self.map.insert(key, self.xy.len() - 1);
        self.xy.len() - 1
    }
}

/// Extrude 2-D quads over [0, height] in `n_z` layers and assemble the mesh with patches
/// inlet, outlet, top, bottom; `classify(face_centre, n_z)` picks the patch index.
fn extrude(
    xy: &[[f64; 2]],
    quads: &[[usize; 4]],
    height: f64,
    n_z: usize,
    _r: f64,
    classify: impl Fn(Vec3, f64) -> usize,
) -> Result<PolyMesh> {
    let np = xy.len();
    let mut points = Vec::with_capacity(np * (n_z + 1));
    for k in 0..=n_z {
        let z = height * k as f64 / n_z as f64;
        for p in xy {
            points.push([p[0], p[1], z]);
        }
    }
    let mut cells = Vec::with_capacity(quads.len() * n_z);
    for k in 0..n_z {
        for q in quads {
            // Counter-clockwise seen from +z, so that the hex has positive volume.
            let area2: f64 = (0..4)
                .map(|i| {
                    let a = xy[q[i]];
                    let b = xy[q[(i + 1) % 4]];
                    a[0] * b[1] - a[1] * b[0]
                })
                .sum();
            let q = if area2 > 0.0 {
                *q
            } else {
                [q[0], q[3], q[2], q[1]]
            };
            let lo = k * np;
            let hi = (k + 1) * np;
            cells.push([
                q[0] + lo,
                q[1] + lo,
                q[2] + lo,
                q[3] + lo,
                q[0] + hi,
                q[1] + hi,
                q[2] + hi,
                q[3] + hi,
            ]);
        }
    }
    let patches = [
        ("inlet", PatchKind::Patch),
        ("outlet", PatchKind::Patch),
        ("top", PatchKind::Wall),
        ("bottom", PatchKind::Wall),
    ];
    build_hex_mesh(points, &cells, &patches, |c, n, _| (classify(c, n[2]), 0))
}

/// Outlet area of a generated mesh next to the nominal π r_out² [m²].
pub struct OGridMesh;
impl OGridMesh {
    pub fn outlet_area(mesh: &PolyMesh, outlet_radius: f64) -> (f64, f64) {
        (
            mesh.patch_area("outlet"),
            PI * outlet_radius * outlet_radius,
        )
    }
}

trait CosSin {
    fn cos_sin(self) -> (f64, f64);
}
impl CosSin for f64 {
    fn cos_sin(self) -> (f64, f64) {
        (self.cos(), self.sin())
    }
}
