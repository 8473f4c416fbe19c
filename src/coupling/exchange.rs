//! Model-A exchange (Zhou et al. 2010; thesis Eqs. 3.1-3.4, 3.14-3.21), written once for every
//! pair of backends.
//!
//! From the particles (x, v, r) and the fluid (U, ∇p, ∇·τ per cell) it computes
//! - per cell: ε (centre or divided void fraction), K_sl, f_explicit and U_s (the
//!   [`CouplingFields`] the fluid solver takes), and
//! - per particle: Di Felice drag (3.18), pressure-gradient force -V_p ∇p (3.3) and viscous
//!   force V_p ∇·τ (3.4).
//!
//! Sign of the viscous force: thesis (3.4) writes F = -(∇·τ) V_p following CFDEM, whose
//! `divTau` field is -∇·τ (CFDEM `viscForce`: `-Vp * divTau`, divTau = -laplacian(μ, U) - ...).
//! With τ = μ(∇U + ∇Uᵀ) the force on the particle is +V_p ∇·τ, which is what is applied here.
//!
//! Fluid side of the drag (model A: the fluid receives the drag only; pressure-gradient and
//! viscous forces act on the particles alone, the fluid has -ε∇p and ε∇·τ): with implicit
//! treatment the fluid gets -K_sl U + K_sl U_s + f_explicit with
//! K_sl = Σ_p w β_p / V and f_explicit = Σ_p w β_p (v_p + U_c - U_centre(p)) / V - K_sl U_s,
//! so that at the fluid velocity used for the particle forces the reaction is exactly
//! -Σ_p w f_d,p / V (momentum conserved for polydisperse cells and for divided weights too).
//!
//! Particles outside the mesh: no force, no void-fraction contribution, counted in
//! [`ExchangeStats::n_outside`]. Void fraction below `eps_min` is clipped (as CFDEM's
//! `alphaMin`) and counted in [`ExchangeStats::n_eps_clipped`].
use super::di_felice;
use super::locate::CellLocator;
use crate::fluid::vof_setup::VofBackend;
use crate::fluid::{CouplingFields, FluidBackend};
use crate::mesh::PolyMesh;
use crate::vec3::Vec3;
use crate::vec3::*;
use rayon::prelude::*;

/// Void fraction model (CFDEM `voidFractionModel`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum VoidFractionModel {
    /// The whole particle volume goes to the cell of its centre.
    #[default]
    Centre,
    /// The sphere is split into 29 equal-volume parts: its centre and 2 × 14 satellite points at
    /// radii 0.623926 r and 0.917902 r (8 diagonal + 6 axial directions), each part deposited in
    /// the cell holding its point (CFDEM `divided`); parts outside the mesh go to the centre cell.
    Divided,
}

/// How the drag reaction enters the fluid momentum equation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DragTreatment {
    /// K_sl in the matrix (semi-implicit; CFDEM `implicit`).
    #[default]
    Implicit,
    /// Whole reaction as an explicit source.
    Explicit,
}

/// Coupling switches and limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CouplingParams {
    pub void_fraction: VoidFractionModel,
    /// Di Felice drag on (thesis 3.18-3.21).
    pub drag: bool,
    pub drag_treatment: DragTreatment,
    /// Pressure-gradient force on (thesis 3.3).
    pub pressure_force: bool,
    /// Viscous force on (thesis 3.4).
    pub viscous_force: bool,
    /// Lower bound of ε (CFDEM alphaMin).
    pub eps_min: f64,
}

impl Default for CouplingParams {
    fn default() -> Self {
        CouplingParams {
            void_fraction: VoidFractionModel::Centre,
            drag: true,
            drag_treatment: DragTreatment::Implicit,
            pressure_force: true,
            viscous_force: true,
            eps_min: 0.1,
        }
    }
}

/// Particle state for the exchange.
#[derive(Clone, Copy)]
pub struct Particles<'a> {
    /// Positions [m].
    pub x: &'a [Vec3],
    /// Velocities [m/s].
    pub v: &'a [Vec3],
    /// Radii [m].
    pub r: &'a [f64],
}

/// Fluid fields the exchange reads.
#[derive(Clone, Copy)]
pub struct FluidState<'a> {
    pub u: &'a [Vec3],
    pub grad_p: &'a [Vec3],
    pub div_tau: &'a [Vec3],
    pub rho: f64,
    pub mu: f64,
    /// Two phases: the mixture density and dynamic viscosity per cell (Eqs. 3.41-3.42),
    /// which the drag of a particle takes from its cell instead of `rho` and `mu`.
    pub mixture: Option<(&'a [f64], &'a [f64])>,
}

impl<'a> FluidState<'a> {
    pub fn of(f: &'a dyn FluidBackend) -> Self {
        FluidState {
            u: f.u(),
            grad_p: f.grad_p(),
            div_tau: f.div_tau(),
            rho: f.rho(),
            mu: f.mu(),
            mixture: None,
        }
    }
    /// A one- or two-phase fluid; two phases carry their per-cell mixture properties.
    pub fn of_vof(f: &'a dyn VofBackend) -> Self {
        FluidState {
            mixture: f
                .phases()
                .is_two_phase()
                .then(|| (f.rho_cells(), f.mu_cells())),
            ..Self::of(f)
        }
    }
    /// Density and dynamic viscosity in cell `c`.
    fn rho_mu(&self, c: usize) -> (f64, f64) {
        match self.mixture {
            Some((rho, mu)) => (rho[c], mu[c]),
            None => (self.rho, self.mu),
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExchangeStats {
    pub n_particles: usize,
    /// Particles whose centre lies in no cell (no force, no volume deposited).
    pub n_outside: usize,
    /// Cells where ε was clipped at eps_min.
    pub n_eps_clipped: usize,
    /// Particle volume not deposited because it lies outside the mesh [m³].
    pub volume_outside: f64,
}

/// Result of one exchange.
#[derive(Clone, Debug)]
pub struct Exchange {
    pub fields: CouplingFields,
    /// Drag per particle [N], β (U - v_p).
    pub drag: Vec<Vec3>,
    /// Its coefficient β per particle [N s/m] (3.18; 0 outside the mesh or with the drag
    /// off).
    pub beta: Vec<f64>,
    /// Pressure-gradient force per particle [N].
    pub pressure: Vec<Vec3>,
    /// Viscous force per particle [N].
    pub viscous: Vec<Vec3>,
    /// Cell of each particle centre.
    pub cell: Vec<Option<usize>>,
    pub stats: ExchangeStats,
}

impl Exchange {
    /// Total fluid force on each particle [N].
    pub fn total(&self) -> Vec<Vec3> {
        (0..self.drag.len())
            .map(|i| add(add(self.drag[i], self.pressure[i]), self.viscous[i]))
            .collect()
    }
}

/// Sub-point offsets of the divided model, unit radius (CFDEM `dividedVoidFraction`).
fn divided_offsets() -> Vec<Vec3> {
    use std::f64::consts::PI;
    let mut v = Vec::with_capacity(28);
    for &rr in &[0.623926, 0.623926 + 0.293976] {
        for iz in 0..4 {
            let zeta = PI / 4.0 + iz as f64 * PI / 2.0;
            for it in 0..2 {
                let theta = PI / 4.0 + it as f64 * PI / 2.0;
                v.push([
                    rr * theta.sin() * zeta.cos(),
                    rr * theta.sin() * zeta.sin(),
                    rr * theta.cos(),
                ]);
            }
        }
        for j in [-1.0, 1.0] {
            v.push([rr * j, 0.0, 0.0]);
            v.push([0.0, rr * j, 0.0]);
            v.push([0.0, 0.0, rr * j]);
        }
    }
    v
}

/// Holds the locator and the per-particle warm-start cells between exchanges.
pub struct Coupler {
    locator: CellLocator,
    cells: Vec<Option<usize>>,
    pub params: CouplingParams,
    offsets: Vec<Vec3>,
}

impl Coupler {
    pub fn new(mesh: &PolyMesh, params: CouplingParams) -> Self {
        Coupler {
            locator: CellLocator::new(mesh),
            cells: Vec::new(),
            params,
            offsets: divided_offsets(),
        }
    }
    pub fn locator(&self) -> &CellLocator {
        &self.locator
    }
    /// The cell of each particle at the last exchange (where the next search starts): a
    /// checkpoint keeps them.
    /// Locate in `mesh` from now on (the same cells, moved: the fluid domain follows the top
    /// wall).
    pub fn set_mesh(&mut self, mesh: &PolyMesh) {
        self.locator = CellLocator::new(mesh);
    }
    pub fn last_cells(&self) -> &[Option<usize>] {
        &self.cells
    }
    pub fn set_last_cells(&mut self, cells: Vec<Option<usize>>) {
        self.cells = cells;
    }

    /// Deposit weights (cell, fraction of the particle volume) of one particle.
    fn weights(&self, mesh: &PolyMesh, x: Vec3, r: f64, centre: usize) -> Vec<(usize, f64)> {
        match self.params.void_fraction {
            VoidFractionModel::Centre => vec![(centre, 1.0)],
            VoidFractionModel::Divided => {
                if mesh.point_cell_violation(x, centre) <= -r {
                    return vec![(centre, 1.0)];
                }
                let w = 1.0 / 29.0;
                let mut out: Vec<(usize, f64)> = vec![(centre, w)];
                for o in &self.offsets {
                    let p = add(x, scale(*o, r));
                    let c = self.locator.locate(mesh, p, Some(centre)).unwrap_or(centre);
                    match out.iter_mut().find(|e| e.0 == c) {
                        Some(e) => e.1 += w,
                        None => out.push((c, w)),
                    }
                }
                out
            }
        }
    }

    /// The model-A exchange: coupling fields for the fluid and fluid forces on the particles.
    pub fn exchange(&mut self, mesh: &PolyMesh, p: Particles, fluid: FluidState) -> Exchange {
        let np = p.x.len();
        assert!(
            p.v.len() == np && p.r.len() == np,
            "particle arrays must have equal lengths"
        );
        let nc = mesh.n_cells();
        assert!(
            fluid.u.len() == nc,
            "fluid fields must have one value per cell"
        );
        if self.cells.len() != np {
            self.cells = vec![None; np];
        }
        let mut cells = std::mem::take(&mut self.cells);
        self.locator.locate_all(mesh, p.x, &mut cells);
        let weights: Vec<Vec<(usize, f64)>> = if np >= 2048 {
            (0..np)
                .into_par_iter()
                .map(|i| {
                    cells[i]
                        .map(|c| self.weights(mesh, p.x[i], p.r[i], c))
                        .unwrap_or_default()
                })
                .collect()
        } else {
            (0..np)
                .map(|i| {
                    cells[i]
                        .map(|c| self.weights(mesh, p.x[i], p.r[i], c))
                        .unwrap_or_default()
                })
                .collect()
        };
        let mut stats = ExchangeStats {
            n_particles: np,
            ..Default::default()
        };
        let vol = |i: usize| 4.0 / 3.0 * std::f64::consts::PI * p.r[i].powi(3);
        // Void fraction and U_s.
        let mut solid = vec![0.0; nc];
        let mut vsum = vec![ZERO; nc];
        for i in 0..np {
            if cells[i].is_none() {
                stats.n_outside += 1;
                stats.volume_outside += vol(i);
                continue;
            }
            for &(c, w) in &weights[i] {
                solid[c] += w * vol(i);
                axpy(&mut vsum[c], w * vol(i), p.v[i]);
            }
        }
        let mut f = CouplingFields::clear(nc);
        for c in 0..nc {
            let e = 1.0 - solid[c] / mesh.cell_volumes[c];
            if e < self.params.eps_min {
                stats.n_eps_clipped += 1;
                f.eps[c] = self.params.eps_min;
            } else {
                f.eps[c] = e.min(1.0);
            }
            if solid[c] > 0.0 {
                f.u_p_avg[c] = scale(vsum[c], 1.0 / solid[c]);
            }
        }
        // Forces.
        let mut drag = vec![ZERO; np];
        let mut beta = vec![0.0; np];
        let mut pressure = vec![ZERO; np];
        let mut viscous = vec![ZERO; np];
        let mut ksl = vec![0.0; nc];
        let mut impl_src = vec![ZERO; nc];
        for i in 0..np {
            let Some(c0) = cells[i] else { continue };
            let vp = vol(i);
            if self.params.pressure_force {
                pressure[i] = scale(fluid.grad_p[c0], -vp);
            }
            if self.params.viscous_force {
                viscous[i] = scale(fluid.div_tau[c0], vp);
            }
            if self.params.drag {
                let ur = sub(fluid.u[c0], p.v[i]);
                let (rho, mu) = fluid.rho_mu(c0);
                let b = di_felice::beta(rho, mu, 2.0 * p.r[i], f.eps[c0], norm(ur));
                drag[i] = scale(ur, b);
                beta[i] = b;
                for &(c, w) in &weights[i] {
                    match self.params.drag_treatment {
                        DragTreatment::Implicit => {
                            ksl[c] += w * b;
                            let target = add(p.v[i], sub(fluid.u[c], fluid.u[c0]));
                            axpy(&mut impl_src[c], w * b, target);
                        }
                        DragTreatment::Explicit => axpy(&mut f.f_explicit[c], -w, drag[i]),
                    }
                }
            }
        }
        for c in 0..nc {
            let iv = 1.0 / mesh.cell_volumes[c];
            f.ksl[c] = ksl[c] * iv;
            match self.params.drag_treatment {
                DragTreatment::Implicit => {
                    f.f_explicit[c] = sub(scale(impl_src[c], iv), scale(f.u_p_avg[c], f.ksl[c]))
                }
                DragTreatment::Explicit => f.f_explicit[c] = scale(f.f_explicit[c], iv),
            }
        }
        self.cells = cells.clone();
        Exchange {
            fields: f,
            drag,
            beta,
            pressure,
            viscous,
            cell: cells,
            stats,
        }
    }
}

/// One-shot exchange (builds a locator each call; keep a [`Coupler`] in a time loop).
pub fn exchange(
    mesh: &PolyMesh,
    particles: Particles,
    fluid: FluidState,
    params: CouplingParams,
) -> Exchange {
    Coupler::new(mesh, params).exchange(mesh, particles, fluid)
}
