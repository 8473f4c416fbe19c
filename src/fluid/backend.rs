//! The fluid backend trait: OpenFOAM-style solver stages (`preSolve`, `momentumPredictor`,
//! `pressureCorrector`, `postSolve`) and the fields the model-A coupling reads. Implemented by
//! [`super::NativeFluid`]; the OpenFOAM plugin implements it on the same polyMesh.
use super::matrix::SolveStats;
use crate::error::{GritError, Result};
use crate::mesh::PolyMesh;
use crate::vec3::Vec3;

/// The fluid's only coupling input, one value per cell (thesis Eq. 3.14-3.16, model A).
#[derive(Clone, Debug, PartialEq)]
pub struct CouplingFields {
    /// Void (fluid volume) fraction ε_f [-].
    pub eps: Vec<f64>,
    /// Implicit drag coefficient K_sl [kg/(m³ s)]: the momentum equation gets -K_sl (U - u_p_avg).
    pub ksl: Vec<f64>,
    /// Explicit momentum source on the fluid [N/m³] (drag reaction not covered by K_sl).
    pub f_explicit: Vec<Vec3>,
    /// Cell-averaged particle velocity U_s [m/s] (particle-volume weighted).
    pub u_p_avg: Vec<Vec3>,
}

impl CouplingFields {
    /// Clear fluid: ε = 1, no drag.
    pub fn clear(n_cells: usize) -> Self {
        CouplingFields {
            eps: vec![1.0; n_cells],
            ksl: vec![0.0; n_cells],
            f_explicit: vec![[0.0; 3]; n_cells],
            u_p_avg: vec![[0.0; 3]; n_cells],
        }
    }
    /// A uniform porous medium: constant ε and K_sl, particles at rest.
    pub fn uniform(n_cells: usize, eps: f64, ksl: f64) -> Self {
        CouplingFields {
            eps: vec![eps; n_cells],
            ksl: vec![ksl; n_cells],
            ..Self::clear(n_cells)
        }
    }
    pub fn check(&self, n_cells: usize) -> Result<()> {
        for (k, n) in [
            ("eps", self.eps.len()),
            ("ksl", self.ksl.len()),
            ("f_explicit", self.f_explicit.len()),
            ("u_p_avg", self.u_p_avg.len()),
        ] {
            if n != n_cells {
                return Err(GritError::invalid(
                    format!("coupling.{k}"),
                    n,
                    format!("one value per cell needed ({n_cells})"),
                ));
            }
        }
        if let Some(c) = self
            .eps
            .iter()
            .position(|&e| !(e > 0.0 && e <= 1.0 + 1e-12))
        {
            return Err(GritError::invalid(
                format!("coupling.eps[{c}]"),
                self.eps[c],
                "void fraction must lie in (0, 1]",
            ));
        }
        if let Some(c) = self.ksl.iter().position(|&k| !(k >= 0.0 && k.is_finite())) {
            return Err(GritError::invalid(
                format!("coupling.ksl[{c}]"),
                self.ksl[c],
                "K_sl must be finite and >= 0",
            ));
        }
        Ok(())
    }
}

/// What one fluid step did.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepReport {
    pub time: f64,
    pub step: u64,
    pub dt: f64,
    /// Thesis Eq. 6.3, C = |U| Δt / Δx with Δx = V^(1/3): mean and maximum over cells.
    pub courant_mean: f64,
    pub courant_max: f64,
    /// OpenFOAM's Courant number 0.5 Δt Σ|φ| / V (superficial flux), maximum.
    pub courant_flux_max: f64,
    pub u_solve: SolveStats,
    pub p_solve_first: SolveStats,
    pub p_solve_last: SolveStats,
    pub p_iterations: usize,
    /// max over cells of |Σφ + V ∂ε/∂t| Δt / V.
    pub continuity_error: f64,
}

impl std::fmt::Display for StepReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "t = {:.6e} s  Courant (Eq. 6.3) mean {:.3e} max {:.3e}  U res {:.2e}  p res {:.2e} -> {:.2e} ({} it)  continuity {:.2e}",
            self.time, self.courant_mean, self.courant_max, self.u_solve.initial_residual, self.p_solve_first.initial_residual, self.p_solve_last.final_residual, self.p_iterations, self.continuity_error
        )
    }
}

/// A one-phase incompressible fluid solver for model-A CFD-DEM.
pub trait FluidBackend {
    fn mesh(&self) -> &PolyMesh;
    fn time(&self) -> f64;
    fn dt(&self) -> f64;
    fn set_dt(&mut self, dt: f64);
    /// Compute ∇·τ after each step (`on`) or not (∇·τ then reads zero): the skip of a
    /// negligible viscous force (src/coupling/viscous_skip.rs). Returns whether the backend
    /// honours it; one that always computes ∇·τ returns false.
    fn set_viscous_stress(&mut self, _on: bool) -> bool {
        false
    }
    /// Wall time spent computing ∇·τ so far (zero for a backend that does not time it).
    fn viscous_stress_time(&self) -> std::time::Duration {
        std::time::Duration::ZERO
    }
    /// Density ρ [kg/m³].
    fn rho(&self) -> f64;
    /// Dynamic viscosity μ = ρ ν [Pa s].
    fn mu(&self) -> f64;
    /// Start a time step with this step's coupling fields (ε, K_sl, f_explicit, U_s).
    fn pre_solve(&mut self, coupling: &CouplingFields) -> Result<()>;
    fn momentum_predictor(&mut self) -> Result<()>;
    /// The PISO loop (pressure equation and flux/velocity correction).
    fn pressure_corrector(&mut self) -> Result<()>;
    /// Derived fields (p, ∇p, ∇·τ), Courant number and continuity error.
    fn post_solve(&mut self) -> Result<StepReport>;
    /// One full time step: the four stages in order.
    fn step(&mut self, coupling: &CouplingFields) -> Result<StepReport> {
        self.pre_solve(coupling)?;
        self.momentum_predictor()?;
        self.pressure_corrector()?;
        self.post_solve()
    }
    /// Fluid (interstitial) velocity per cell [m/s].
    fn u(&self) -> &[Vec3];
    /// Pressure per cell [Pa] (gravity included).
    fn p(&self) -> &[f64];
    /// ∇p per cell [Pa/m] (gravity included: ρ g in a fluid at rest).
    fn grad_p(&self) -> &[Vec3];
    /// ∇·τ per cell [N/m³], τ = μ(∇U + ∇Uᵀ).
    fn div_tau(&self) -> &[Vec3];
    fn cell_centres(&self) -> &[Vec3] {
        &self.mesh().cell_centres
    }
    fn cell_volumes(&self) -> &[f64] {
        &self.mesh().cell_volumes
    }
    fn last_report(&self) -> StepReport;
}
