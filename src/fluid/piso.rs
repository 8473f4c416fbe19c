//! Native incompressible PISO for CFD-DEM model A (thesis Eq. 3.14, Zhou et al. 2010), on the
//! polyMesh, in the manner of CFDEM's `cfdemSolverPiso` (model "A"):
//!
//! ```text
//! UEqn:  ρ [ddt(ε, U) + div(φ, U)] - laplacian(ε μ, U) + Sp(K_sl, U)
//!            == -ε grad(p_rgh) + K_sl U_s + f_explicit
//! rAU   = V / A(UEqn)                       (K_sl is in A, so rAU = rAU0 / (1 + rAU0 K_sl))
//! HbyA  = H(UEqn) / A
//! φHbyA = flux(ε HbyA) + interpolate(ε) interpolate(ρ rAU) ddtCorr
//! pEqn:  laplacian(D_p, p_rgh) == div(φHbyA) + ddt(ε),   D_p = ε² rAU on the faces
//! φ     = φHbyA - pEqn.flux();   U = reconstruct(φ) / ε
//! ```
//!
//! The face values of ε² rAU and ε HbyA, the face pressures of grad(p_rgh) and the cell
//! velocity from the fluxes are those of [`super::eps_step`]: linear interpolation where the
//! porous factor is even, exact for plug flow through the void-fraction steps of a bed
//! (where CFDEM's U = HbyA - rAU ε grad(p_rgh) sees half a cell's pressure step).
//!
//! φ is the superficial (ε-weighted) volumetric face flux, so continuity reads
//! ∂ε/∂t + ∇·φ = 0 (Eq. 3.14a). Gravity enters through p_rgh = p - ρ g·x, exact for constant
//! ρ: -ε∇p + ερg = -ε∇p_rgh. The accessors return the full pressure p and its gradient.
//! The stress term is written ∇·(ε μ ∇U) (CFDEM's form of ε∇·τ, conservative); the
//! viscous force on particles uses the fluid stress τ = μ(∇U + ∇Uᵀ), see [`NativeFluid::div_tau`].
//!
//! Time: implicit Euler; convection: Gauss linear (default) or upwind; Laplacian: Gauss linear
//! corrected (explicit non-orthogonal correction with the over-relaxed vectors of
//! [`PolyMesh`]); gradients: Gauss linear (of p_rgh: with the face pressures of
//! [`super::eps_step`]).
use super::backend::{CouplingFields, FluidBackend, StepReport};
use super::eps_step;
use super::fvc;
use super::fvm::{MomentumEqn, MomentumTerms, VelocityPatch};
use super::matrix::SolverControls;
use super::p_eqn::{self, Coupling, PatchPressure};
use super::solid_flux::{self, SolidBoundary};
use crate::error::{GritError, Result};
use crate::mesh::PolyMesh;
use crate::vec3::Vec3;
use crate::vec3::*;

/// Fluid properties. The thesis gives kinematic viscosity; μ = ρ ν.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluidProps {
    /// Density ρ [kg/m³].
    pub rho: f64,
    /// Kinematic viscosity ν [m²/s].
    pub nu: f64,
}

impl FluidProps {
    /// Water, thesis Ch. 5.3: ρ = 1000 kg/m³, ν = 1e-6 m²/s.
    pub const WATER: FluidProps = FluidProps {
        rho: 1000.0,
        nu: 1e-6,
    };
    /// Heavy oil, thesis Table 6-2 (Kenkiyak): ρ = 927.09 kg/m³, ν = 1.62e-4 m²/s.
    pub const HEAVY_OIL: FluidProps = FluidProps {
        rho: 927.09,
        nu: 1.62e-4,
    };
    /// Light oil, thesis Table 6-2 (Uzen): ρ = 849.16 kg/m³, ν = 4.12e-6 m²/s.
    pub const LIGHT_OIL: FluidProps = FluidProps {
        rho: 849.16,
        nu: 4.12e-6,
    };
    /// Dynamic viscosity μ = ρ ν [Pa s].
    pub fn mu(&self) -> f64 {
        self.rho * self.nu
    }
}

/// Convection scheme of div(φ, U) (the case's `fluid.convection`, fvSchemes' div(phi,U)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Convection {
    /// Gauss linear (central): second order; fine at the cell Reynolds numbers of the sample.
    #[default]
    Linear,
    /// Gauss upwind: first order, bounded.
    Upwind,
    /// Gauss linearUpwind grad(U): upwind in the matrix plus the explicit correction
    /// (x_f - x_C)·∇U_C of the upwind cell C (second order; interFoam's damBreak).
    LinearUpwind,
    /// Gauss vanLeer: TVD, the limiter on |U|² (OpenFOAM's vanLeer for vectors).
    VanLeer,
}

impl Convection {
    /// The scheme of a case's `fluid.convection` name, if it is one.
    pub fn from_name(name: &str) -> Option<Convection> {
        match name {
            "linear" => Some(Convection::Linear),
            "upwind" => Some(Convection::Upwind),
            "linearUpwind" => Some(Convection::LinearUpwind),
            "vanLeer" => Some(Convection::VanLeer),
            _ => None,
        }
    }

    /// The owner's weight on each internal face in the matrix of div(φ, U), φ the mass flux
    /// per face, U with boundary values `u_b` on the faces where `live(b)`.
    pub fn weights(
        self,
        m: &PolyMesh,
        phi: &[f64],
        u: &[Vec3],
        u_b: &[Vec3],
        live: impl Fn(usize) -> bool,
    ) -> Vec<f64> {
        let pos0 = |f: usize| if phi[f] >= 0.0 { 1.0 } else { 0.0 };
        let nif = m.n_internal_faces();
        match self {
            Convection::Linear => m.weights[..nif].to_vec(),
            Convection::Upwind | Convection::LinearUpwind => (0..nif).map(pos0).collect(),
            Convection::VanLeer => {
                let mag2: Vec<f64> = u.iter().map(|v| dot(*v, *v)).collect();
                let mag2_b: Vec<f64> = u_b.iter().map(|v| dot(*v, *v)).collect();
                fvc::van_leer_weights(m, phi, &mag2, &mag2_b, live)
            }
        }
    }

    /// The explicit part of the face's convection flux, φ (x_f - x_C)·∇U_C for linearUpwind
    /// (C the owner where φ > 0, else the neighbour, as OpenFOAM's linearUpwind<vector>;
    /// `g[c][i][j]` = ∂U_j/∂x_i), moved from the owner's source to the neighbour's.
    pub fn add_correction(self, m: &PolyMesh, f: usize, phi: f64, g: &[[Vec3; 3]], b: &mut [Vec3]) {
        if self != Convection::LinearUpwind {
            return;
        }
        let (o, n) = (m.owner[f], m.neighbour[f]);
        let c = if phi > 0.0 { o } else { n };
        let d = sub(m.face_centres[f], m.cell_centres[c]);
        let mut corr = ZERO;
        for i in 0..3 {
            axpy(&mut corr, d[i], g[c][i]);
        }
        let flux = scale(corr, phi);
        b[o] = sub(b[o], flux);
        b[n] = add(b[n], flux);
    }
}

/// PISO controls (OpenFOAM `PISO` dictionary and `fvSolution` solvers).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PisoControls {
    /// CFD time step Δt [s] (thesis: 1e-6 s).
    pub dt: f64,
    /// Pressure correctors per step (OpenFOAM nCorrectors, default 2).
    pub n_correctors: usize,
    /// Non-orthogonal correctors per pressure corrector (0 on orthogonal meshes).
    pub n_non_orth: usize,
    /// Solve the momentum predictor (OpenFOAM momentumPredictor).
    pub momentum_predictor: bool,
    pub convection: Convection,
    /// Rhie-Chow time-derivative consistency (OpenFOAM fvc::ddtCorr).
    pub ddt_corr: bool,
    /// Keep ∂ε/∂t in continuity and in ddt(ε, U) (model A, Eq. 3.13-3.14). false: the void
    /// fraction is frozen over each step (ε_old = ε): grains moving between cells displace no
    /// fluid.
    pub ddt_void_fraction: bool,
    /// How ∂ε/∂t is evaluated when `ddt_void_fraction` is on.
    pub void_fraction_rate: VoidFractionRate,
    /// Gravity g [m/s²].
    pub gravity: Vec3,
    pub p_solver: SolverControls,
    /// The last pressure solve of a step (OpenFOAM's `p_rghFinal` / `pFinal`: the last
    /// non-orthogonal corrector of the last corrector).
    pub p_final_solver: SolverControls,
    pub u_solver: SolverControls,
    /// The pressure corrector's fixed-flux faces and cell velocity ([`p_eqn::Coupling`]; None:
    /// the solver's own, MODEL_A for one phase, INTERFOAM for two).
    pub pressure_coupling: Option<Coupling>,
}

/// The rate ∂ε/∂t of model A's continuity equation, as ε_old = ε - Δt ∂ε/∂t.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VoidFractionRate {
    /// (ε - ε_prev) / Δt from the void fractions of two exchanges. The centre void fraction
    /// jumps by V_p / V_cell in one step when a grain's centre crosses a face, although the grain
    /// needs d / |v_p| (thousands of fluid steps) to cross: on cells of a few grain diameters
    /// the jump drives face velocities V_p / (A_f Δt) of m/s.
    Positions,
    /// From the solid phase's continuity ∂(1-ε)/∂t + ∇·((1-ε) U_s) = 0 (Eq. 3.13's partner):
    /// V_c ∂ε/∂t = Σ_f ((1-ε) U_s)_f · S_f, with (1-ε) U_s of the cells (the exchange's
    /// particle-volume-weighted U_s) interpolated to the internal faces and the owner's at the
    /// outlet (grains leave through it), none through walls and the inlet. Smooth in time: it
    /// follows the grains' velocities, not the instants their centres cross faces; the fluid
    /// volume it removes from the domain equals the solid volume flux through the outlet.
    SolidFlux,
}

impl Default for PisoControls {
    fn default() -> Self {
        PisoControls {
            dt: 1e-6,
            n_correctors: 2,
            n_non_orth: 1,
            momentum_predictor: true,
            convection: Convection::Linear,
            ddt_corr: true,
            ddt_void_fraction: true,
            void_fraction_rate: VoidFractionRate::SolidFlux,
            gravity: [0.0, 0.0, -9.81],
            p_solver: SolverControls::new(1e-10, 0.0, 2000),
            p_final_solver: SolverControls::new(1e-10, 0.0, 2000),
            u_solver: SolverControls::new(1e-10, 0.0, 1000),
            pressure_coupling: None,
        }
    }
}

/// Boundary condition of one patch (U and p together).
#[derive(Clone, Debug, PartialEq)]
pub enum FluidBc {
    /// Fixed velocity per patch face [m/s]; zero-gradient pressure.
    Inlet(Vec<Vec3>),
    /// No-slip wall: U = 0; zero-gradient pressure.
    Wall,
    /// Slip (symmetry) wall: zero normal velocity and zero shear; zero-gradient pressure.
    Slip,
    /// Fixed pressure p [Pa] (full pressure, gravity included); zero-gradient velocity.
    Outlet(f64),
    /// Open to the surroundings at p [Pa] (two phases; interFoam's atmosphere): the total
    /// pressure p - ½ρ|U|² where fluid enters (totalPressure on p_rgh), the velocity
    /// zero-gradient where it leaves and normal to the patch where it enters
    /// (pressureInletOutletVelocity), and the second phase entering (inletOutlet, α₁ = 0).
    Open(f64),
}

impl FluidBc {
    /// The pressure a fixed-pressure patch (outlet or open) holds.
    pub fn pressure(&self) -> Option<f64> {
        match self {
            FluidBc::Outlet(p) | FluidBc::Open(p) => Some(*p),
            _ => None,
        }
    }
    /// Radially inward velocity of magnitude `u_in` at each face of `patch`, about the z axis
    /// through the origin (thesis Ch. 4: injection from the side wall at constant velocity).
    pub fn radial_inlet(mesh: &PolyMesh, patch: &str, u_in: f64) -> Result<FluidBc> {
        let p = mesh
            .patch(patch)
            .ok_or_else(|| GritError::invalid("fluid.inlet", patch, "no such patch in the mesh"))?;
        Ok(FluidBc::Inlet(
            p.faces()
                .map(|f| {
                    let c = mesh.face_centres[f];
                    let r = (c[0] * c[0] + c[1] * c[1]).sqrt();
                    [-u_in * c[0] / r, -u_in * c[1] / r, 0.0]
                })
                .collect(),
        ))
    }
    /// Uniform fixed velocity on every face of `patch`.
    pub fn uniform_inlet(mesh: &PolyMesh, patch: &str, u: Vec3) -> Result<FluidBc> {
        let p = mesh
            .patch(patch)
            .ok_or_else(|| GritError::invalid("fluid.inlet", patch, "no such patch in the mesh"))?;
        Ok(FluidBc::Inlet(vec![u; p.size]))
    }
}

/// Boundary conditions of the sand-production sample (thesis Table 4-1, Fig. 4.2 and 6.2):
/// `inlet` radially inward at `u_in`, `outlet` at fixed pressure `p_out`, every other patch a
/// no-slip wall.
pub fn sample_bcs(mesh: &PolyMesh, u_in: f64, p_out: f64) -> Result<Vec<FluidBc>> {
    mesh.patches
        .iter()
        .map(|p| match p.name.as_str() {
            "inlet" => FluidBc::radial_inlet(mesh, "inlet", u_in),
            "outlet" => Ok(FluidBc::Outlet(p_out)),
            _ => Ok(FluidBc::Wall),
        })
        .collect()
}

/// The native fluid solver.
pub struct NativeFluid {
    mesh: PolyMesh,
    props: FluidProps,
    ctl: PisoControls,
    bcs: Vec<FluidBc>,
    /// Patch index of each boundary face.
    bpatch: Vec<usize>,
    /// Index of each boundary face within its patch.
    bidx: Vec<usize>,
    time: f64,
    step: u64,
    u: Vec<Vec3>,
    u_b: Vec<Vec3>,
    /// p_rgh relative to `p_ref` (the mean outlet value), so that the solver works on the
    /// dynamic part only and never on 1e6 Pa ± 1 Pa.
    p_rgh: Vec<f64>,
    p_rgh_b: Vec<f64>,
    p_ref: f64,
    /// Normal gradient of p_rgh on flux-specified boundary faces (inlet, walls), set so that the
    /// pressure flux closes the boundary flux: snGrad p = (ε HbyA_c·S - φ_b) / (ε² rAU |S|).
    /// The pressure equation sees the boundary flux only; this value is used for gradients.
    p_sngrad_b: Vec<f64>,
    /// The porous factor π and rAU₀ per cell of the last pressure corrector (1 before the
    /// first): the face interpolation across ε steps ([`eps_step`]).
    p_factor: Vec<f64>,
    rau0: Vec<f64>,
    /// ∇p_rgh of each cell's momentum equation in the last pressure corrector, (HbyA - U) /
    /// (rAU ε): the steps of the face pressures ([`eps_step`]).
    p_drive: Vec<Vec3>,
    phi: Vec<f64>,
    eps: Vec<f64>,
    eps_old: Vec<f64>,
    u_old: Vec<Vec3>,
    phi_old: Vec<f64>,
    ksl: Vec<f64>,
    f_explicit: Vec<Vec3>,
    u_p_avg: Vec<Vec3>,
    /// Over the coming step ([`NativeFluid::move_mesh`]; zero on a mesh at rest): how far each
    /// patch's physical wall moves [m] (the servo's top wall, and the outlet in it), the volume
    /// each face sweeps, (x_f' - x_f)·S' [m³], and the cells' volumes at the step's start.
    wall_shift: Vec<Vec3>,
    mesh_swept: Vec<f64>,
    v_old: Vec<f64>,
    // Derived outputs.
    p_full: Vec<f64>,
    grad_p: Vec<Vec3>,
    div_tau: Vec<Vec3>,
    /// Compute ∇·τ in `update_outputs` (off: the viscous force is skipped) and its time.
    viscous_stress: bool,
    div_tau_time: std::time::Duration,
    // Scratch between stages.
    ueqn: Option<MomentumEqn>,
    report: StepReport,
    first_step: bool,
}

super::state::solver_state!(NativeFluid, "native fluid", PisoState {
    time: f64,
    step: u64,
    u: Vec<Vec3>,
    u_b: Vec<Vec3>,
    p_rgh: Vec<f64>,
    p_rgh_b: Vec<f64>,
    p_ref: f64,
    p_sngrad_b: Vec<f64>,
    p_factor: Vec<f64>,
    rau0: Vec<f64>,
    p_drive: Vec<Vec3>,
    phi: Vec<f64>,
    eps: Vec<f64>,
    eps_old: Vec<f64>,
    u_old: Vec<Vec3>,
    phi_old: Vec<f64>,
    ksl: Vec<f64>,
    f_explicit: Vec<Vec3>,
    u_p_avg: Vec<Vec3>,
    wall_shift: Vec<Vec3>,
    mesh_swept: Vec<f64>,
    v_old: Vec<f64>,
    p_full: Vec<f64>,
    grad_p: Vec<Vec3>,
    div_tau: Vec<Vec3>,
    viscous_stress: bool,
    report: StepReport,
    first_step: bool,
});

impl NativeFluid {
    /// A fluid at rest (hydrostatic pressure referred to the outlet value), ε = 1.
    /// `bcs[i]` is the condition of `mesh.patches[i]`.
    pub fn new(
        mesh: PolyMesh,
        props: FluidProps,
        bcs: Vec<FluidBc>,
        ctl: PisoControls,
    ) -> Result<Self> {
        if bcs.len() != mesh.patches.len() {
            return Err(GritError::invalid(
                "fluid.boundary",
                bcs.len(),
                format!(
                    "one condition per patch needed ({} patches)",
                    mesh.patches.len()
                ),
            ));
        }
        for (i, bc) in bcs.iter().enumerate() {
            if let FluidBc::Open(_) = bc {
                return Err(GritError::invalid(
                    format!("fluid.boundary.{}", mesh.patches[i].name),
                    "open",
                    "an open boundary lets the second phase in: it needs two phases",
                ));
            }
            if let FluidBc::Inlet(v) = bc {
                if v.len() != mesh.patches[i].size {
                    return Err(GritError::invalid(
                        format!("fluid.boundary.{}", mesh.patches[i].name),
                        v.len(),
                        "inlet needs one velocity per face",
                    ));
                }
            }
        }
        if !(props.rho > 0.0 && props.nu > 0.0) {
            return Err(GritError::invalid(
                "fluid.rho/nu",
                format!("{} / {}", props.rho, props.nu),
                "must be > 0",
            ));
        }
        if !(ctl.dt > 0.0) {
            return Err(GritError::invalid("fluid.dt", ctl.dt, "must be > 0"));
        }
        let nc = mesh.n_cells();
        let nf = mesh.n_faces();
        let nb = mesh.n_boundary_faces();
        let nif = mesh.n_internal_faces();
        let mut bpatch = vec![0; nb];
        let mut bidx = vec![0; nb];
        for (pi, p) in mesh.patches.iter().enumerate() {
            for (k, f) in p.faces().enumerate() {
                bpatch[f - nif] = pi;
                bidx[f - nif] = k;
            }
        }
        let bcs_len = bcs.len();
        let mut s = NativeFluid {
            v_old: mesh.cell_volumes.clone(),
            mesh,
            props,
            ctl,
            bcs,
            bpatch,
            bidx,
            time: 0.0,
            step: 0,
            u: vec![ZERO; nc],
            u_b: vec![ZERO; nb],
            p_rgh: vec![0.0; nc],
            p_rgh_b: vec![0.0; nb],
            p_ref: 0.0,
            p_sngrad_b: vec![0.0; nb],
            p_factor: vec![1.0; nc],
            rau0: vec![1.0; nc],
            p_drive: vec![ZERO; nc],
            phi: vec![0.0; nf],
            eps: vec![1.0; nc],
            eps_old: vec![1.0; nc],
            u_old: vec![ZERO; nc],
            phi_old: vec![0.0; nf],
            ksl: vec![0.0; nc],
            f_explicit: vec![ZERO; nc],
            u_p_avg: vec![ZERO; nc],
            wall_shift: vec![ZERO; bcs_len],
            mesh_swept: vec![0.0; nf],
            p_full: vec![0.0; nc],
            grad_p: vec![ZERO; nc],
            div_tau: vec![ZERO; nc],
            viscous_stress: true,
            div_tau_time: std::time::Duration::ZERO,
            ueqn: None,
            report: StepReport::default(),
            first_step: true,
        };
        // Initial p_rgh: the mean fixed outlet value (hydrostatic state).
        let p0 = {
            let fixed: Vec<f64> = s
                .bcs
                .iter()
                .enumerate()
                .filter_map(|(i, b)| {
                    if let FluidBc::Outlet(p) = b {
                        Some(p - s.rho_gh_face_mean(i))
                    } else {
                        None
                    }
                })
                .collect();
            if fixed.is_empty() {
                0.0
            } else {
                fixed.iter().sum::<f64>() / fixed.len() as f64
            }
        };
        s.p_ref = p0;
        s.correct_u_boundary();
        s.correct_p_boundary();
        s.set_boundary_flux();
        s.update_outputs();
        Ok(s)
    }

    /// Move the mesh's points to `points` (same cells and faces) over the coming step, each
    /// patch's wall moving by `wall_shift` [m] (the servo's top wall, and the outlet in it,
    /// when the fluid domain follows that wall). The fields stay per cell; the step then
    /// convects momentum with the flux relative to the mesh (φ - ε φ_mesh, φ_mesh = (x_f' -
    /// x_f)·S' / Δt, exact for the affine motion of a follow-the-wall mesh) and takes ddt(ε U)
    /// from the old cell volumes. Continuity needs nothing more: in absolute fluxes the mixture
    /// flux ε φ + (1-ε) φ_s stays divergence-free on any mesh, and a moving wall carries
    /// ε U_w·S of fluid and (1-ε) U_w·S of grains (Eqs. 3.10-3.11 on a moving control volume).
    pub fn move_mesh(&mut self, points: Vec<Vec3>, wall_shift: &[Vec3]) -> Result<()> {
        if wall_shift.len() != self.mesh.patches.len() {
            return Err(GritError::invalid(
                "fluid mesh motion",
                wall_shift.len(),
                format!("one wall shift per patch ({})", self.mesh.patches.len()),
            ));
        }
        let moved = self.mesh.with_points(points)?;
        for f in 0..moved.n_faces() {
            self.mesh_swept[f] = dot(
                sub(moved.face_centres[f], self.mesh.face_centres[f]),
                moved.face_areas[f],
            );
        }
        self.v_old.copy_from_slice(&self.mesh.cell_volumes);
        self.mesh = moved;
        self.wall_shift.copy_from_slice(wall_shift);
        Ok(())
    }

    /// The velocity of patch `p`'s wall over the coming step [m/s].
    fn wall_velocity(&self, p: usize) -> Vec3 {
        scale(self.wall_shift[p], 1.0 / self.ctl.dt)
    }

    fn rho_gh(&self, x: Vec3) -> f64 {
        self.props.rho * dot(self.ctl.gravity, x)
    }
    fn rho_gh_face_mean(&self, patch: usize) -> f64 {
        let p = &self.mesh.patches[patch];
        if p.size == 0 {
            return 0.0;
        }
        p.faces()
            .map(|f| self.rho_gh(self.mesh.face_centres[f]))
            .sum::<f64>()
            / p.size as f64
    }
    pub fn controls(&self) -> &PisoControls {
        &self.ctl
    }
    pub fn controls_mut(&mut self) -> &mut PisoControls {
        &mut self.ctl
    }
    pub fn props(&self) -> FluidProps {
        self.props
    }
    /// Superficial face flux φ [m³/s].
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }
    /// Void fraction used in the last step.
    pub fn eps(&self) -> &[f64] {
        &self.eps
    }
    /// Set the velocity field (e.g. an initial condition); boundary values and fluxes follow.
    pub fn set_u(&mut self, u: &[Vec3]) {
        self.u.copy_from_slice(u);
        self.correct_u_boundary();
        self.set_flux_from_u();
        self.update_outputs();
    }
    /// Net flux through a patch [m³/s], positive out of the domain.
    pub fn patch_flux(&self, name: &str) -> f64 {
        self.mesh
            .patch(name)
            .map(|p| p.faces().map(|f| self.phi[f]).sum())
            .unwrap_or(0.0)
    }
    /// Boundary value of U on boundary face `f`.
    pub fn boundary_u(&self, f: usize) -> Vec3 {
        self.u_b[f - self.mesh.n_internal_faces()]
    }
    /// Boundary value of the full pressure on a face of a patch.
    pub fn boundary_p(&self, f: usize) -> f64 {
        let b = f - self.mesh.n_internal_faces();
        self.p_rgh_b[b] + self.rho_gh(self.mesh.face_centres[f]) + self.p_ref
    }

    // ---------------------------------------------------------------- boundary values
    fn correct_u_boundary(&mut self) {
        let nif = self.mesh.n_internal_faces();
        for b in 0..self.u_b.len() {
            let f = nif + b;
            let c = self.mesh.owner[f];
            self.u_b[b] = match &self.bcs[self.bpatch[b]] {
                FluidBc::Inlet(v) => v[self.bidx[b]],
                FluidBc::Wall => self.wall_velocity(self.bpatch[b]),
                FluidBc::Slip => {
                    let n = scale(self.mesh.face_areas[f], 1.0 / self.mesh.mag_sf[f]);
                    sub(self.u[c], scale(n, dot(self.u[c], n)))
                }
                FluidBc::Outlet(_) | FluidBc::Open(_) => self.u[c],
            };
        }
    }
    fn correct_p_boundary(&mut self) {
        let nif = self.mesh.n_internal_faces();
        for b in 0..self.p_rgh_b.len() {
            let f = nif + b;
            self.p_rgh_b[b] = match &self.bcs[self.bpatch[b]] {
                FluidBc::Outlet(p) => p - self.rho_gh(self.mesh.face_centres[f]) - self.p_ref,
                _ => {
                    self.p_rgh[self.mesh.owner[f]] + self.p_sngrad_b[b] / self.mesh.delta_coeffs[f]
                }
            };
        }
    }
    fn fixed_p(&self, b: usize) -> bool {
        matches!(self.bcs[self.bpatch[b]], FluidBc::Outlet(_))
    }
    /// Boundary fluxes of fixed-velocity and wall patches: φ_b = ε_b U_b · S (ε zero-gradient;
    /// a moving wall carries its fluid with it).
    fn set_boundary_flux(&mut self) {
        let nif = self.mesh.n_internal_faces();
        for b in 0..self.u_b.len() {
            let f = nif + b;
            let c = self.mesh.owner[f];
            self.phi[f] = match &self.bcs[self.bpatch[b]] {
                FluidBc::Inlet(_) | FluidBc::Wall => {
                    self.eps[c] * dot(self.u_b[b], self.mesh.face_areas[f])
                }
                FluidBc::Slip => 0.0,
                FluidBc::Outlet(_) | FluidBc::Open(_) => self.phi[f],
            };
        }
    }
    fn set_flux_from_u(&mut self) {
        let m = &self.mesh;
        for f in 0..m.n_internal_faces() {
            let (o, n) = (m.owner[f], m.neighbour[f]);
            let w = m.weights[f];
            let ef = w * self.eps[o] + (1.0 - w) * self.eps[n];
            let uf = add(scale(self.u[o], w), scale(self.u[n], 1.0 - w));
            self.phi[f] = ef * dot(uf, m.face_areas[f]);
        }
        let nif = m.n_internal_faces();
        for b in 0..self.u_b.len() {
            let f = nif + b;
            self.phi[f] = self.eps[m.owner[f]] * dot(self.u_b[b], m.face_areas[f]);
        }
        self.set_boundary_flux();
    }

    // ---------------------------------------------------------------- fvc operators
    /// The face interpolation of the last pressure corrector ([`eps_step`]).
    fn faces(&self) -> eps_step::Faces<'_> {
        eps_step::Faces {
            mesh: &self.mesh,
            pi: &self.p_factor,
            rau0: &self.rau0,
        }
    }
    /// Gauss gradient of p_rgh with boundary values `vb`, the face values those of two
    /// half-cells in series ([`eps_step::Faces::pressure`]; linear where π is even).
    fn grad_pressure(&self, v: &[f64], vb: &[f64]) -> Vec<Vec3> {
        self.faces().grad(v, vb, &self.p_drive, |_| true)
    }
    /// Gauss linear gradient of U: g[c][i][j] = ∂U_j/∂x_i.
    fn grad_u(&self) -> Vec<[Vec3; 3]> {
        fvc::grad_vector(&self.mesh, &self.u, &self.u_b, |_| true)
    }
    // ---------------------------------------------------------------- momentum
    fn assemble_momentum(&self) -> MomentumEqn {
        let m = &self.mesh;
        let (nc, nif, nb) = (m.n_cells(), m.n_internal_faces(), m.n_boundary_faces());
        let (rho, mu, dt) = (self.props.rho, self.props.mu(), self.ctl.dt);
        // Convection ρ div(φ - ε φ_mesh, U): the flux relative to the (moving) mesh.
        let mass_flux: Vec<f64> = (0..m.n_faces())
            .map(|f| {
                let ef = if f < nif {
                    let w = m.weights[f];
                    w * self.eps[m.owner[f]] + (1.0 - w) * self.eps[m.neighbour[f]]
                } else {
                    self.eps[m.owner[f]]
                };
                rho * (self.phi[f] - ef * self.mesh_swept[f] / dt)
            })
            .collect();
        let eps_mu: Vec<f64> = self.eps.iter().map(|e| e * mu).collect();
        let eps_mu_b: Vec<f64> = (0..nb).map(|b| self.eps[m.owner[nif + b]] * mu).collect();
        let patch: Vec<VelocityPatch> = (0..nb)
            .map(|b| match &self.bcs[self.bpatch[b]] {
                FluidBc::Inlet(_) | FluidBc::Wall => VelocityPatch::FixedValue,
                FluidBc::Outlet(_) | FluidBc::Open(_) => VelocityPatch::ZeroGradient,
                FluidBc::Slip => VelocityPatch::Slip,
            })
            .collect();
        let grad_u = self.grad_u();
        let grad_u_b =
            fvc::grad_vector_boundary(m, &grad_u, &self.u, &self.u_b, |b| !self.fixed_p(b));
        // ddt(ε, U), implicit Euler; the old level in the cell's volume at the step's start
        // (moving mesh).
        let ddt: Vec<f64> = (0..nc)
            .map(|c| rho * self.eps[c] * m.cell_volumes[c] / dt)
            .collect();
        let ddt_old: Vec<f64> = (0..nc)
            .map(|c| rho * self.eps_old[c] * self.v_old[c] / dt)
            .collect();
        MomentumEqn::assemble(
            m,
            &MomentumTerms {
                mass_flux: &mass_flux,
                eps_mu: &eps_mu,
                eps_mu_b: &eps_mu_b,
                patch: &patch,
                u: &self.u,
                u_b: &self.u_b,
                grad_u: &grad_u,
                grad_u_b: &grad_u_b,
                convection: self.ctl.convection,
                non_orthogonal: self.ctl.n_non_orth > 0,
                ddt: &ddt,
                ddt_old: &ddt_old,
                u_old: &self.u_old,
                ksl: &self.ksl,
                u_s: &self.u_p_avg,
                f_explicit: &self.f_explicit,
            },
        )
    }

    fn check_finite(&self, what: &str) -> Result<()> {
        let bad_u = self
            .u
            .iter()
            .position(|u| !(u[0].is_finite() && u[1].is_finite() && u[2].is_finite()));
        let bad_p = self.p_rgh.iter().position(|p| !p.is_finite());
        if let Some(c) = bad_u.or(bad_p) {
            return Err(GritError::Unstable {
                stage: "fluid".into(),
                step: self.step,
                sign: format!(
                    "non-finite {} in cell {c} after {what}",
                    if bad_u.is_some() {
                        "velocity"
                    } else {
                        "pressure"
                    }
                ),
                cause:
                    "CFD time step too large for the drag coupling, or inconsistent coupling fields"
                        .into(),
                fix: "reduce fluid dt or check eps/ksl from the coupling".into(),
            });
        }
        Ok(())
    }

    /// The derived outputs: ∇p, the full pressure, ∇·τ.
    fn update_outputs(&mut self) {
        let m = &self.mesh;
        let gp = self.grad_pressure(&self.p_rgh, &self.p_rgh_b);
        let rhog = scale(self.ctl.gravity, self.props.rho);
        self.grad_p = gp.iter().map(|&g| add(g, rhog)).collect();
        self.p_full = (0..m.n_cells())
            .map(|c| self.p_rgh[c] + self.rho_gh(m.cell_centres[c]) + self.p_ref)
            .collect();
        if self.viscous_stress {
            let t0 = std::time::Instant::now();
            self.div_tau = self.compute_div_tau();
            self.div_tau_time += t0.elapsed();
        }
    }

    /// ∇·τ with τ = μ(∇U + ∇Uᵀ): laplacian(μ, U) + div(μ (∇U)ᵀ), Gauss linear corrected.
    fn compute_div_tau(&self) -> Vec<Vec3> {
        let m = &self.mesh;
        let mu = self.props.mu();
        let nif = m.n_internal_faces();
        let g = self.grad_u();
        let mut d = vec![ZERO; m.n_cells()];
        for f in 0..nif {
            let (o, n) = (m.owner[f], m.neighbour[f]);
            let w = m.weights[f];
            let s = m.face_areas[f];
            let mut gf = [ZERO; 3];
            for i in 0..3 {
                gf[i] = add(scale(g[o][i], w), scale(g[n][i], 1.0 - w));
            }
            // snGrad(U) |S| with non-orthogonal correction.
            let mut flux = scale(sub(self.u[n], self.u[o]), m.delta_coeffs[f] * m.mag_sf[f]);
            let k = m.non_orth_corr[f];
            for i in 0..3 {
                axpy(&mut flux, k[i] * m.mag_sf[f], gf[i]);
            }
            // S · (∇U)ᵀ : component j = Σ_i S_i ∂U_i/∂x_j = Σ_i S_i gf[j][i].
            let tr = [dot(s, gf[0]), dot(s, gf[1]), dot(s, gf[2])];
            let total = scale(add(flux, tr), mu);
            d[o] = add(d[o], total);
            d[n] = sub(d[n], total);
        }
        for b in 0..m.n_boundary_faces() {
            let f = nif + b;
            let c = m.owner[f];
            let s = m.face_areas[f];
            // snGrad(U) on the face: zero gradient on outlets, (U_b - U_c) Δ elsewhere (on a
            // slip wall this is the one-sided difference, not OpenFOAM's symmetry snGrad).
            let sn = match &self.bcs[self.bpatch[b]] {
                FluidBc::Outlet(_) => ZERO,
                _ => scale(sub(self.u_b[b], self.u[c]), m.delta_coeffs[f]),
            };
            let flux = scale(sn, m.mag_sf[f]);
            let gb = fvc::corrected_boundary_grad(g[c], scale(s, 1.0 / m.mag_sf[f]), sn);
            let tr = [dot(s, gb[0]), dot(s, gb[1]), dot(s, gb[2])];
            d[c] = add(d[c], scale(add(flux, tr), mu));
        }
        for c in 0..m.n_cells() {
            d[c] = scale(d[c], 1.0 / m.cell_volumes[c]);
        }
        d
    }

    fn courant(&mut self) {
        let m = &self.mesh;
        (self.report.courant_mean, self.report.courant_max) = fvc::courant(m, &self.u, self.ctl.dt);
        self.report.courant_flux_max = fvc::flux_courant(m, &self.phi, self.ctl.dt, |_| true);
    }

    /// ε_old from the solid flux ([`VoidFractionRate::SolidFlux`]): grains move with a wall
    /// (the servo's top wall when the mesh follows it) and leave through the outlet (the hole
    /// in that wall) only outwards of it.
    fn eps_old_from_solid_flux(&mut self, c: &CouplingFields) {
        self.eps_old = solid_flux::eps_old(&self.mesh, c, self.ctl.dt, |b| {
            let uw = self.wall_velocity(self.bpatch[b]);
            match self.bcs[self.bpatch[b]] {
                FluidBc::Outlet(_) | FluidBc::Open(_) => SolidBoundary::Outlet(uw),
                FluidBc::Wall => SolidBoundary::Wall(uw),
                FluidBc::Inlet(_) | FluidBc::Slip => SolidBoundary::Closed,
            }
        });
    }

    fn continuity_error(&self) -> f64 {
        let m = &self.mesh;
        let mut div = vec![0.0; m.n_cells()];
        for f in 0..m.n_faces() {
            div[m.owner[f]] += self.phi[f];
            if f < m.n_internal_faces() {
                div[m.neighbour[f]] -= self.phi[f];
            }
        }
        let mut e: f64 = 0.0;
        for c in 0..m.n_cells() {
            let v = m.cell_volumes[c];
            e = e.max(
                ((div[c] + v * (self.eps[c] - self.eps_old[c]) / self.ctl.dt) * self.ctl.dt / v)
                    .abs(),
            );
        }
        e
    }
}

impl FluidBackend for NativeFluid {
    fn mesh(&self) -> &PolyMesh {
        &self.mesh
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn dt(&self) -> f64 {
        self.ctl.dt
    }
    fn set_dt(&mut self, dt: f64) {
        self.ctl.dt = dt;
    }
    fn set_viscous_stress(&mut self, on: bool) -> bool {
        self.viscous_stress = on;
        if !on {
            self.div_tau.iter_mut().for_each(|d| *d = ZERO);
        }
        true
    }
    fn viscous_stress_time(&self) -> std::time::Duration {
        self.div_tau_time
    }
    fn rho(&self) -> f64 {
        self.props.rho
    }
    fn mu(&self) -> f64 {
        self.props.mu()
    }

    fn pre_solve(&mut self, c: &CouplingFields) -> Result<()> {
        let nc = self.mesh.n_cells();
        c.check(nc)?;
        if self.first_step {
            // Start from the first void fraction: no spurious ddt(ε) on step one.
            self.eps.copy_from_slice(&c.eps);
            self.first_step = false;
        }
        match (self.ctl.ddt_void_fraction, self.ctl.void_fraction_rate) {
            (false, _) => self.eps_old.copy_from_slice(&c.eps),
            (true, VoidFractionRate::Positions) => self.eps_old.copy_from_slice(&self.eps),
            (true, VoidFractionRate::SolidFlux) => self.eps_old_from_solid_flux(c),
        }
        self.eps.copy_from_slice(&c.eps);
        self.ksl.copy_from_slice(&c.ksl);
        self.f_explicit.copy_from_slice(&c.f_explicit);
        self.u_p_avg.copy_from_slice(&c.u_p_avg);
        self.u_old.copy_from_slice(&self.u);
        self.phi_old.copy_from_slice(&self.phi);
        self.time += self.ctl.dt;
        self.step += 1;
        self.report = StepReport {
            time: self.time,
            step: self.step,
            dt: self.ctl.dt,
            ..Default::default()
        };
        // Boundary fluxes follow the new boundary void fraction.
        self.correct_u_boundary();
        self.set_boundary_flux();
        Ok(())
    }

    fn momentum_predictor(&mut self) -> Result<()> {
        let eq = self.assemble_momentum();
        if self.ctl.momentum_predictor {
            let m = &self.mesh;
            let gp = self.grad_pressure(&self.p_rgh, &self.p_rgh_b);
            // solve(UEqn == -ε ∇p_rgh)
            let extra: Vec<Vec3> = (0..m.n_cells())
                .map(|c| gp[c].map(|g| -(self.eps[c] * g * m.cell_volumes[c])))
                .collect();
            let (unew, worst) = eq.solve(m, &self.u, &extra, &self.ctl.u_solver);
            self.u = unew;
            self.correct_u_boundary();
            self.report.u_solve = worst;
            self.check_finite("the momentum predictor")?;
        }
        self.ueqn = Some(eq);
        Ok(())
    }

    fn pressure_corrector(&mut self) -> Result<()> {
        let eq = self.ueqn.take().ok_or_else(|| GritError::Backend {
            backend: "native fluid".into(),
            message: "pressure_corrector called before momentum_predictor".into(),
        })?;
        let m = &self.mesh;
        let nif = m.n_internal_faces();
        let patch: Vec<PatchPressure> = (0..m.n_boundary_faces())
            .map(|b| {
                if self.fixed_p(b) {
                    PatchPressure::FixedValue
                } else {
                    PatchPressure::FixedFlux
                }
            })
            .collect();
        // Outlets are zero-gradient in U.
        let u_b_old: Vec<Vec3> = (0..patch.len())
            .map(|b| self.u_old[m.owner[nif + b]])
            .collect();
        let rho = vec![self.props.rho; m.n_cells()];
        let rho_b = vec![self.props.rho; patch.len()];
        for corr in 0..self.ctl.n_correctors {
            let c = p_eqn::correct(
                &p_eqn::Inputs {
                    mesh: &self.mesh,
                    eq: &eq,
                    ctl: &self.ctl,
                    patch: &patch,
                    coupling: self.ctl.pressure_coupling.unwrap_or(Coupling::MODEL_A),
                    final_corrector: corr + 1 == self.ctl.n_correctors,
                    u: &self.u,
                    u_b: &self.u_b,
                    u_old: &self.u_old,
                    u_b_old: &u_b_old,
                    phi_old: &self.phi_old,
                    eps: &self.eps,
                    eps_old: &self.eps_old,
                    ksl: &self.ksl,
                    rho: &rho,
                    rho_b: &rho_b,
                    g_flux: None,
                    p_fixed: &self.p_rgh_b,
                },
                &self.p_rgh,
                &self.p_rgh_b,
            );
            c.add_to(&mut self.report, corr);
            self.p_drive = (0..c.hbya.len())
                .map(|i| scale(sub(c.hbya[i], self.u[i]), 1.0 / (c.rau[i] * self.eps[i])))
                .collect();
            self.p_factor = c.pi;
            self.rau0 = c.rau0;
            self.p_sngrad_b = c.p_grad_b;
            self.phi = c.phi;
            self.p_rgh = c.p_rgh;
            self.correct_p_boundary();
            self.u = c.u;
            self.correct_u_boundary();
            self.check_finite("the pressure corrector")?;
        }
        Ok(())
    }

    fn post_solve(&mut self) -> Result<StepReport> {
        // The mesh rests until it is moved again.
        self.mesh_swept.iter_mut().for_each(|v| *v = 0.0);
        self.wall_shift.iter_mut().for_each(|v| *v = ZERO);
        self.v_old.copy_from_slice(&self.mesh.cell_volumes);
        self.update_outputs();
        self.courant();
        self.report.continuity_error = self.continuity_error();
        Ok(self.report)
    }

    fn u(&self) -> &[Vec3] {
        &self.u
    }
    fn p(&self) -> &[f64] {
        &self.p_full
    }
    fn grad_p(&self) -> &[Vec3] {
        &self.grad_p
    }
    fn div_tau(&self) -> &[Vec3] {
        &self.div_tau
    }
    fn last_report(&self) -> StepReport {
        self.report
    }
}
