//! What a (one- or two-phase) model-A fluid run is made of, shared by the native VOF
//! ([`super::vof::NativeVof`]) and the OpenFOAM plugin (`crate::openfoam::OpenFoamFluid`), so
//! that both backends are built from the same description and write the same case.
use super::piso::{FluidBc, FluidProps, PisoControls};
use super::SolverControls;
use crate::error::{GritError, Result};
use crate::mesh::{PatchKind, PolyMesh};
use crate::vec3::Vec3;
use crate::vec3::*;

/// Two immiscible incompressible phases (thesis Eq. 3.40-3.42). `alpha` is the volume fraction
/// of phase 1 within the fluid; mixture ρ and μ are volume weighted.
#[derive(Clone, Debug, PartialEq)]
pub struct TwoPhaseProps {
    /// OpenFOAM phase names (field `alpha.<name1>`), e.g. `["water", "oil"]`.
    pub names: [String; 2],
    pub phase1: FluidProps,
    pub phase2: FluidProps,
    /// Interface compression coefficient C_α (Eq. 3.44; the thesis uses 1).
    pub c_alpha: f64,
    /// Surface tension σ of the fluid pair [N/m] (Eq. 3.36's F^σ; 0: none).
    pub sigma: f64,
    /// MULES limiter iterations (OpenFOAM nLimiterIter; OpenFOAM's default is 3, grit's 5 as
    /// in the damBreak tutorial: with 3, a porosity jump of the W-HO flood overshot α = 1 by
    /// 2.7e-8, with 5 it stays within round-off).
    pub n_limiter_iter: usize,
    /// Alpha correctors per step (interFoam's nAlphaCorr): with `mules_corr` off the explicit
    /// MULES solve repeated from the step's old α with the flux of the last α, with it the
    /// limited correction of the implicit upwind predictor (the second and later
    /// under-relaxed by 1/2); >= 1.
    pub n_alpha_corr: usize,
    /// interFoam's MULESCorr: an implicit upwind predictor for α₁ (ddt(ε, α₁) + div(φ, α₁)
    /// upwind = Sp α₁, solved), then the high-order flux's difference from it limited by
    /// MULES::correct (limiterCorr), `n_alpha_corr` times.
    pub mules_corr: bool,
    /// Sub-steps of the alpha equation per fluid step (interFoam's nAlphaSubCycles), each
    /// Δt / n with ε linear in time between the step's two levels; ρφ (and the α flux) is
    /// their time mean; >= 1.
    pub n_alpha_sub_cycles: usize,
    /// The MULESCorr predictor's linear solve (OpenFOAM's `"alpha.<name1>.*"` solver).
    pub alpha_solver: SolverControls,
    /// α₁ of the fluid entering through every inlet patch.
    pub inlet_alpha: f64,
    /// Before the alpha equation, make the flux consistent with this step's void fraction
    /// (div φ = -∂ε/∂t; OpenFOAM's correctPhi: `laplacian(pcorr) == div(φ) + ddt(ε)`,
    /// φ -= pcorrEqn.flux(), pcorr = 0 on outlets) on the first step (an initial flux that
    /// need not satisfy continuity, e.g. an inflow into fluid at rest) and on every step whose
    /// ε differs from the last or followed one that did (moving particles); then both phases are conserved exactly
    /// and α stays bounded. Without it the alpha equation carries the continuity defect as a
    /// source (bounded, not conservative).
    pub correct_phi: bool,
}

impl TwoPhaseProps {
    pub fn new(name1: &str, phase1: FluidProps, name2: &str, phase2: FluidProps) -> Self {
        TwoPhaseProps {
            names: [name1.to_string(), name2.to_string()],
            phase1,
            phase2,
            c_alpha: 1.0,
            sigma: 0.0,
            n_limiter_iter: 5,
            n_alpha_corr: 1,
            mules_corr: false,
            n_alpha_sub_cycles: 1,
            alpha_solver: SolverControls::new(1e-10, 0.0, 1000),
            inlet_alpha: 1.0,
            correct_phi: true,
        }
    }
    /// Mixture density (Eq. 3.41) at α₁ = a.
    pub fn rho(&self, a: f64) -> f64 {
        a * self.phase1.rho + (1.0 - a) * self.phase2.rho
    }
    /// Mixture dynamic viscosity (Eq. 3.42) at α₁ = a, α clipped to [0, 1] as OpenFOAM does.
    pub fn mu(&self, a: f64) -> f64 {
        let a = a.clamp(0.0, 1.0);
        a * self.phase1.mu() + (1.0 - a) * self.phase2.mu()
    }
}

/// One fluid, or two with VOF interface capturing.
#[derive(Clone, Debug, PartialEq)]
pub enum Phases {
    One(FluidProps),
    Two(TwoPhaseProps),
}

impl Phases {
    pub fn is_two_phase(&self) -> bool {
        matches!(self, Phases::Two(_))
    }
}

/// A fluid run: mesh, phases, one boundary condition per patch (patches of kind `empty` are
/// empty whatever their condition says), controls and initial fields.
#[derive(Clone, Debug)]
pub struct FluidSetup {
    pub mesh: PolyMesh,
    pub phases: Phases,
    pub bcs: Vec<FluidBc>,
    pub ctl: PisoControls,
    /// Initial α₁ per cell (two-phase only; default 0: filled with phase 2).
    pub alpha0: Option<Vec<f64>>,
    /// Initial velocity per cell (default at rest).
    pub u0: Option<Vec<Vec3>>,
    /// The reference point x₀ of p = p_rgh + ρ g·(x - x₀) + p_ref (interFoam's hRef: x₀ =
    /// hRef cmptMag(g)/|g|); None: grit's own, [`FluidSetup::h_ref_point`].
    pub h_ref: Option<Vec3>,
}

impl FluidSetup {
    pub fn new(mesh: PolyMesh, phases: Phases, bcs: Vec<FluidBc>, ctl: PisoControls) -> Self {
        FluidSetup {
            mesh,
            phases,
            bcs,
            ctl,
            alpha0: None,
            u0: None,
            h_ref: None,
        }
    }

    /// Checks shared by both backends.
    pub fn check(&self) -> Result<()> {
        let m = &self.mesh;
        if self.bcs.len() != m.patches.len() {
            return Err(GritError::invalid(
                "fluid.boundary",
                self.bcs.len(),
                format!(
                    "one condition per patch needed ({} patches)",
                    m.patches.len()
                ),
            ));
        }
        for (i, bc) in self.bcs.iter().enumerate() {
            if let FluidBc::Inlet(v) = bc {
                if v.len() != m.patches[i].size {
                    return Err(GritError::invalid(
                        format!("fluid.boundary.{}", m.patches[i].name),
                        v.len(),
                        "inlet needs one velocity per face",
                    ));
                }
            }
        }
        let check_props = |k: &str, p: &FluidProps| {
            if !(p.rho > 0.0 && p.nu > 0.0) {
                Err(GritError::invalid(
                    format!("fluid.{k}.rho/nu"),
                    format!("{} / {}", p.rho, p.nu),
                    "must be > 0",
                ))
            } else {
                Ok(())
            }
        };
        match &self.phases {
            Phases::One(p) => check_props("phase", p)?,
            Phases::Two(t) => {
                check_props(&t.names[0], &t.phase1)?;
                check_props(&t.names[1], &t.phase2)?;
                if !(t.c_alpha >= 0.0) {
                    return Err(GritError::invalid(
                        "fluid.c_alpha",
                        t.c_alpha,
                        "must be >= 0",
                    ));
                }
                if t.n_alpha_sub_cycles == 0 {
                    return Err(GritError::invalid(
                        "fluid.n_alpha_sub_cycles",
                        0,
                        "must be >= 1",
                    ));
                }
                if !(0.0..=1.0).contains(&t.inlet_alpha) {
                    return Err(GritError::invalid(
                        "fluid.inlet_alpha",
                        t.inlet_alpha,
                        "must lie in [0, 1]",
                    ));
                }
                for n in &t.names {
                    if n.is_empty() || !n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                        return Err(GritError::invalid(
                            "fluid.phase name",
                            n,
                            "a non-empty word of letters, digits and _",
                        ));
                    }
                }
            }
        }
        if let Some(a) = &self.alpha0 {
            if a.len() != m.n_cells() {
                return Err(GritError::invalid(
                    "fluid.alpha0",
                    a.len(),
                    "one value per cell",
                ));
            }
            if let Some(c) = a.iter().position(|&v| !(0.0..=1.0).contains(&v)) {
                return Err(GritError::invalid(
                    format!("fluid.alpha0[{c}]"),
                    a[c],
                    "must lie in [0, 1]",
                ));
            }
        }
        if let Some(u) = &self.u0 {
            if u.len() != m.n_cells() {
                return Err(GritError::invalid(
                    "fluid.u0",
                    u.len(),
                    "one value per cell",
                ));
            }
        }
        if !(self.ctl.dt > 0.0) {
            return Err(GritError::invalid("fluid.dt", self.ctl.dt, "must be > 0"));
        }
        Ok(())
    }

    /// Whether patch `i` is empty (2-D meshes).
    pub fn is_empty_patch(&self, i: usize) -> bool {
        self.mesh.patches[i].kind == PatchKind::Empty
    }

    /// Reference point of the hydrostatic split p = p_rgh + ρ g·(x - x_ref) + p_ref.
    /// One phase: the origin (as the native PISO). Two phases: the centroid of the outlet
    /// faces, so that p_rgh on a level outlet does not depend on the mixture density there.
    pub fn h_ref_point(&self) -> Vec3 {
        if let Some(x) = self.h_ref {
            return x;
        }
        if !self.phases.is_two_phase() {
            return ZERO;
        }
        let mut s = ZERO;
        let mut a = 0.0;
        for (i, bc) in self.bcs.iter().enumerate() {
            if bc.pressure().is_some() {
                for f in self.mesh.patches[i].faces() {
                    let w = self.mesh.mag_sf[f];
                    s = add(s, scale(self.mesh.face_centres[f], w));
                    a += w;
                }
            }
        }
        if a > 0.0 {
            scale(s, 1.0 / a)
        } else {
            ZERO
        }
    }

    /// Density used for the fixed-pressure boundary values of p_rgh: the phase's (one phase)
    /// or the mixture's at the initial α of the outlet cells (two phases; on a level outlet
    /// g·(x - x_ref) = 0 and it does not matter).
    fn rho_outlet(&self) -> f64 {
        match &self.phases {
            Phases::One(p) => p.rho,
            Phases::Two(t) => {
                let mut s = 0.0;
                let mut n = 0.0;
                for (i, bc) in self.bcs.iter().enumerate() {
                    if bc.pressure().is_some() {
                        for f in self.mesh.patches[i].faces() {
                            let c = self.mesh.owner[f];
                            s += self.alpha0.as_ref().map(|a| a[c]).unwrap_or(0.0);
                            n += 1.0;
                        }
                    }
                }
                t.rho(if n > 0.0 { s / n } else { 0.0 })
            }
        }
    }

    /// p_ref and the p_rgh value of every face of every fixed-pressure patch (by patch index):
    /// p_rgh_b = p_out - ρ g·(x_f - x_ref) - p_ref with p_ref the mean over outlet faces of
    /// p_out - ρ g·(x_f - x_ref) (the native PISO's convention).
    pub fn outlet_p_rgh(&self) -> (f64, Vec<Option<Vec<f64>>>) {
        let g = self.ctl.gravity;
        let x0 = self.h_ref_point();
        let rho = self.rho_outlet();
        let mut vals: Vec<Option<Vec<f64>>> = vec![None; self.bcs.len()];
        let mut means = Vec::new();
        for (i, bc) in self.bcs.iter().enumerate() {
            if let Some(p) = bc.pressure() {
                let v: Vec<f64> = self.mesh.patches[i]
                    .faces()
                    .map(|f| p - rho * dot(g, sub(self.mesh.face_centres[f], x0)))
                    .collect();
                if !v.is_empty() {
                    means.push(v.iter().sum::<f64>() / v.len() as f64);
                }
                vals[i] = Some(v);
            }
        }
        let p_ref = if means.is_empty() {
            0.0
        } else {
            means.iter().sum::<f64>() / means.len() as f64
        };
        for v in vals.iter_mut().flatten() {
            for x in v.iter_mut() {
                *x -= p_ref;
            }
        }
        (p_ref, vals)
    }
}

/// Why a fluid backend keeps its mesh where it was built.
pub const MESH_FIXED: &str = "this fluid solver keeps its mesh fixed (only the native one-phase PISO follows the top wall): set fluid.mesh_follows_wall = false";

/// What a two-phase-capable backend hands out beyond [`super::FluidBackend`]: the phase
/// fraction, the face fluxes (for cuts at the outlet), mixture properties per cell.
pub trait VofBackend: super::FluidBackend {
    fn phases(&self) -> &Phases;
    /// α₁ per cell; None for a one-phase run.
    fn alpha(&self) -> Option<&[f64]>;
    /// Superficial volumetric flux φ per face [m³/s] (polyMesh face order).
    fn phi(&self) -> &[f64];
    /// Phase-1 flux per face [m³/s]; None for a one-phase run.
    fn alpha_phi(&self) -> Option<&[f64]>;
    /// The volumetric flux the alpha equation of the last step used (phase 2 moved
    /// `alpha_step_phi - alpha_phi`); None for a one-phase run.
    fn alpha_step_phi(&self) -> Option<&[f64]>;
    /// Mixture density per cell [kg/m³].
    fn rho_cells(&self) -> &[f64];
    /// Mixture dynamic viscosity per cell [Pa s].
    fn mu_cells(&self) -> &[f64];
    /// Void fraction of the last step per cell.
    fn eps(&self) -> &[f64];
    /// The fluid's state for a checkpoint inside the produce stage (src/fluid/state.rs);
    /// None: this backend does not checkpoint, and a run killed in the stage resumes at its
    /// start.
    fn save_state(&self) -> Option<Result<Vec<u8>>> {
        None
    }
    /// Continue from the state [`VofBackend::save_state`] wrote.
    fn load_state(&mut self, _state: &[u8]) -> Result<()> {
        Err(GritError::Backend {
            backend: "fluid".into(),
            message: "this fluid backend does not continue from a checkpoint".into(),
        })
    }
    /// Move the mesh's points over the coming step, each patch's wall by its shift
    /// ([`super::NativeFluid::move_mesh`]: the fluid domain follows the servo's top wall).
    fn move_mesh(&mut self, _points: Vec<Vec3>, _wall_shift: &[Vec3]) -> Result<()> {
        Err(GritError::Backend {
            backend: "fluid".into(),
            message: MESH_FIXED.into(),
        })
    }
    /// Volume of each phase in the domain, [Σ ε α V, Σ ε (1-α) V] [m³] (one phase: [Σ ε V, 0]).
    fn phase_volumes(&self) -> [f64; 2] {
        let m = self.mesh();
        let eps = self.eps();
        let mut v = [0.0; 2];
        for c in 0..m.n_cells() {
            let a = self.alpha().map(|a| a[c]).unwrap_or(1.0);
            v[0] += eps[c] * a * m.cell_volumes[c];
            v[1] += eps[c] * (1.0 - a) * m.cell_volumes[c];
        }
        v
    }
    /// Net flux out through a patch [m³/s]: (total, phase 1).
    fn patch_outflow(&self, patch: &str) -> (f64, f64) {
        let m = self.mesh();
        match m.patch(patch) {
            None => (0.0, 0.0),
            Some(p) => {
                let phi = self.phi();
                let total: f64 = p.faces().map(|f| phi[f]).sum();
                let p1 = match self.alpha_phi() {
                    Some(ap) => p.faces().map(|f| ap[f]).sum(),
                    None => total,
                };
                (total, p1)
            }
        }
    }
}
