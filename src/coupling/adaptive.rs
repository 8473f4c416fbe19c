//! Adaptive coupling interval: at every coupling step, the largest N (CFD Δt = N DEM Δt) that
//! keeps both
//! - the Climent criterion (thesis Eq. 7.2), Δx_cfd / (|u_p| t_c) ≥ `climent_ratio` (3), with
//!   t_c = N Δt_DEM, for every particle in the mesh, Δx_cfd = V^(1/3) of its cell, and
//! - the CFL condition (Eq. 6.3), C = |U| Δt_CFD / Δx_cfd ≤ `courant_bound`, in every cell,
//!
//! within [1, `coupling_interval_max`].
//!
//! |u_p| is each particle's own speed, so the bound is set by the fastest particle relative to
//! its cell (the maximum, not a percentile): the error Eq. 7.2 bounds is per particle (a grain
//! that crosses a good part of its cell between two exchanges feels the fluid of a cell it has
//! left), and the fastest grains in the mesh are the ones being produced, the output of the
//! stage. A percentile would let exactly those grains run on stale forces. Particles above the
//! top surface (in the outlet jet, outside the mesh) have no cell and do not enter.
use crate::mesh::PolyMesh;
use crate::vec3::Vec3;
use serde::{Deserialize, Serialize};

/// Which bound set N.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Limit {
    Climent,
    Courant,
    Max,
}

/// The rule and what it picked over a run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AdaptiveInterval {
    pub max: u64,
    pub climent_ratio: f64,
    pub courant_bound: f64,
    pub stats: AdaptiveStats,
}

/// What summary.json gets (production.adaptive).
#[derive(Clone, Debug, Default, Serialize, serde::Deserialize)]
pub struct AdaptiveStats {
    pub coupling_steps: u64,
    /// Mean, smallest and largest N picked.
    pub mean_n: f64,
    pub min_n: u64,
    pub max_n: u64,
    /// Coupling steps at which each bound set N.
    pub by_climent: u64,
    pub by_courant: u64,
    pub by_max: u64,
    /// Times a growing oscillation of the exchange halved N and the largest N allowed
    /// (src/coupling/oscillation.rs).
    #[serde(default)]
    pub oscillation_cuts: u64,
    /// Coupling steps at which even N = 1 broke a bound (the DEM step is too large for it).
    pub violated_at_one: u64,
    /// Sum of the N picked (mean_n's numerator).
    pub sum_n: u64,
}

impl AdaptiveInterval {
    pub fn new(max: u64, climent_ratio: f64, courant_bound: f64) -> Self {
        AdaptiveInterval {
            max,
            climent_ratio,
            courant_bound,
            stats: AdaptiveStats::default(),
        }
    }

    /// N for the coming coupling period from the particles' velocities `v` and cells `cell`
    /// (None: outside the mesh) and the fluid velocity `u` per cell.
    pub fn pick(
        &mut self,
        mesh: &PolyMesh,
        dem_dt: f64,
        v: &[Vec3],
        cell: &[Option<usize>],
        u: &[Vec3],
    ) -> u64 {
        let norm = |a: &Vec3| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        // Eq. 7.2: t_c <= Δx / (ratio |u_p|).
        let mut t_climent = f64::INFINITY;
        for (vi, c) in v.iter().zip(cell) {
            if let Some(c) = *c {
                let s = norm(vi);
                if s > 0.0 {
                    t_climent = t_climent.min(mesh.cell_length(c) / (self.climent_ratio * s));
                }
            }
        }
        // Eq. 6.3: Δt_CFD <= bound Δx / |U|.
        let mut t_courant = f64::INFINITY;
        for (c, uc) in u.iter().enumerate() {
            let s = norm(uc);
            if s > 0.0 {
                t_courant = t_courant.min(self.courant_bound * mesh.cell_length(c) / s);
            }
        }
        let steps = |t: f64| (t / dem_dt).floor().min(u64::MAX as f64) as u64;
        let (n_cl, n_co) = (steps(t_climent), steps(t_courant));
        let (raw, limit) = if n_cl <= n_co && n_cl < self.max {
            (n_cl, Limit::Climent)
        } else if n_co < self.max {
            (n_co, Limit::Courant)
        } else {
            (self.max, Limit::Max)
        };
        let n = raw.clamp(1, self.max);
        let s = &mut self.stats;
        s.coupling_steps += 1;
        s.sum_n += n;
        s.mean_n = s.sum_n as f64 / s.coupling_steps as f64;
        s.min_n = if s.coupling_steps == 1 {
            n
        } else {
            s.min_n.min(n)
        };
        s.max_n = s.max_n.max(n);
        match limit {
            Limit::Climent => s.by_climent += 1,
            Limit::Courant => s.by_courant += 1,
            Limit::Max => s.by_max += 1,
        }
        if raw == 0 {
            s.violated_at_one += 1;
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::OGridParams;

    fn mesh() -> PolyMesh {
        OGridParams {
            diameter: 4e-3,
            height: 2e-3,
            outlet_radius: 0.35e-3,
            n_core: 3,
            n_transition: 1,
            n_outer: 2,
            n_z: 2,
            ..Default::default()
        }
        .build()
        .unwrap()
    }

    /// N against the bounds worked out by hand from Eq. 7.2 and Eq. 6.3 for one particle and
    /// one moving cell.
    #[test]
    fn picks_the_largest_n_within_the_climent_and_courant_bounds() {
        let m = mesh();
        let nc = m.n_cells();
        let dt = 1e-8;
        let c = 5;
        let dx = m.cell_length(c);
        // A particle whose Eq. 7.2 bound is t_c <= 37.5 dt: N = 37.
        let v_p = dx / (3.0 * 37.5 * dt);
        let mut u = vec![[0.0; 3]; nc];
        let mut a = AdaptiveInterval::new(100, 3.0, 1.0);
        let v = [[0.0, v_p, 0.0], [1e9, 0.0, 0.0]];
        // The second, fast particle is outside the mesh: it does not count.
        let cells = [Some(c), None];
        assert_eq!(a.pick(&m, dt, &v, &cells, &u), 37);
        // A cell with C = 1 at 12.2 dt: N = 12, the Courant bound now the tighter.
        let c2 = nc - 1;
        u[c2] = [0.0, 0.0, m.cell_length(c2) / (12.2 * dt)];
        assert_eq!(a.pick(&m, dt, &v, &cells, &u), 12);
        // At rest: the maximum. Too fast for N = 1: 1, counted as a violation.
        let rest = [[0.0; 3]; 2];
        assert_eq!(a.pick(&m, dt, &rest, &cells, &vec![[0.0; 3]; nc]), 100);
        let fast = [[dx / dt, 0.0, 0.0], [0.0; 3]];
        assert_eq!(a.pick(&m, dt, &fast, &cells, &vec![[0.0; 3]; nc]), 1);
        let s = &a.stats;
        assert_eq!(
            (
                s.coupling_steps,
                s.by_climent,
                s.by_courant,
                s.by_max,
                s.violated_at_one
            ),
            (4, 2, 1, 1, 1)
        );
        assert_eq!((s.min_n, s.max_n), (1, 100));
        assert!((s.mean_n - 150.0 / 4.0).abs() < 1e-12);
    }
}
