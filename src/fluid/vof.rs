//! Native two-phase model-A fluid: VOF with void fraction (thesis Eqs. 3.40-3.45), the same
//! algorithm as the OpenFOAM plugin's two-phase path (openfoam-ext/gritFoam.C), term by term,
//! so that both backends agree on one mesh to solver tolerance.
//!
//! ```text
//! alpha: (ε α₁ - ε⁰ α₁⁰)/Δt V + Σ_f αφ_f = Sp α₁ V            (MULES, explicit, bounded)
//!        αφ = φ α₁,f(vanLeer) + φ_r α₁,f α₂,f,  φ_r = C_α |φ|/|S| n̂_f·S   (Eqs. 3.43-3.45)
//!        Sp = (ε - ε⁰)/Δt + Σφ/V (the flux's continuity defect; 0 for a static bed)
//! ρ = α₁ρ₁ + α₂ρ₂,  μ = α₁μ₁ + α₂μ₂                             (Eqs. 3.41-3.42)
//! UEqn:  ddt(ερ, U) + div(ρφ, U) - laplacian(εμ, U) - div(εμ dev2(∇Uᵀ)) + Sp(K_sl, U)
//!            == K_sl U_s + f_explicit  [+ ε reconstruct((f_σ - gh_f snGrad ρ - snGrad p_rgh)|S|)]
//! f_σ = interp(σK) snGrad(α₁), K = -div(n̂_f·S)    (Eq. 3.36's F^σ, CSF as interFoam)
//! rAU = V/A, HbyA = H/A (fixed-velocity patches: HbyA_b = U_b), D_p = ε² rAU on the faces
//! φHbyA = flux(ε HbyA) + interp(ε) interp(ρ rAU) ddtCorr + φ_g,  φ_g = D_p (f_σ - gh_f snGrad ρ) |S|
//! pEqn:  laplacian(D_p, p_rgh) == div(φHbyA) + ddt(ε)
//! φ = φHbyA - pEqn.flux();  U = HbyA + rAU ε reconstruct((φ_g - pEqn.flux())/D_p)
//! ```
//!
//! D_p and flux(ε HbyA) are those of [`super::eps_step`] (linear interpolation where the porous
//! factor is even, so a clear fluid is interFoam's), and next to void-fraction steps the cell
//! velocity is the flux's, reconstruct(φ)/ε ([`super::eps_step::velocity_near_steps`]).
//!
//! φ is the superficial volumetric flux, U the interstitial velocity, p = p_rgh + ρ g·(x - x₀)
//! \+ p_ref with x₀ the outlet centroid ([`FluidSetup::h_ref_point`]). With ε = 1 this is
//! interFoam's algorithm (explicit MULES, one alpha corrector).
//! Each phase's volume Σ ε α V changes only through boundary fluxes (to round-off, the flux
//! being made consistent with each step's ε first, see [`TwoPhaseProps::correct_phi`]) and
//! MULES keeps 0 ≤ α ≤ 1.
//!
//! A one-phase [`NativeVof`] is the native one-phase PISO ([`NativeFluid`]): no alpha.
use super::backend::{CouplingFields, FluidBackend, StepReport};
use super::fvm::{MomentumEqn, MomentumTerms, VelocityPatch};
use super::matrix::{bicgstab, pcg, LduAddr, LduMatrix};
use super::piso::{FluidBc, NativeFluid, PisoControls, VoidFractionRate};
use super::solid_flux::{self, SolidBoundary};
use super::vof_setup::{FluidSetup, Phases, TwoPhaseProps, VofBackend};
use crate::error::{GritError, Result};
use crate::mesh::PolyMesh;
use crate::vec3::Vec3;
use crate::vec3::*;

const SMALL: f64 = 1e-15;
const ROOTVSMALL: f64 = 1e-150;

/// Boundary face kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BKind {
    Inlet,
    Wall,
    Outlet,
    /// FluidBc::Open: fixed (total) pressure, the velocity and α₁ inflow-outflow.
    Open,
    Empty,
}

impl BKind {
    /// Velocity fixed on this face (inlet, wall).
    fn fixes_u(self) -> bool {
        matches!(self, BKind::Inlet | BKind::Wall)
    }
    /// U's snGrad is (U_b - U_c) Δ on this face (fixed and inflow-outflow velocity).
    fn sn_grad_u(self) -> bool {
        matches!(self, BKind::Inlet | BKind::Wall | BKind::Open)
    }
    /// Pressure fixed on this face (outlet, open).
    fn fixes_p(self) -> bool {
        matches!(self, BKind::Outlet | BKind::Open)
    }
}

use super::fvc::{self, Tensor};
use super::p_eqn::{self, Coupling, PatchPressure};

/// The native two-phase solver.
pub struct VofSolver {
    mesh: PolyMesh,
    phases: Phases,
    tp: TwoPhaseProps,
    ctl: PisoControls,
    bk: Vec<BKind>,
    /// What each boundary face imposes on the pressure equation.
    p_patch: Vec<PatchPressure>,
    u_in: Vec<Vec3>,
    p_out: Vec<f64>,
    p_ref: f64,
    gh: Vec<f64>,
    ghf: Vec<f64>,
    delta_n: f64,
    time: f64,
    step: u64,
    first: bool,
    eps_changed_last: bool,
    u: Vec<Vec3>,
    u_b: Vec<Vec3>,
    u_old: Vec<Vec3>,
    u_b_old: Vec<Vec3>,
    p_rgh: Vec<f64>,
    p_rgh_b: Vec<f64>,
    /// fixedGradient value of p_rgh on inlet/wall faces.
    p_grad_b: Vec<f64>,
    alpha: Vec<f64>,
    alpha_b: Vec<f64>,
    eps: Vec<f64>,
    eps_old: Vec<f64>,
    rho: Vec<f64>,
    rho_b: Vec<f64>,
    mu: Vec<f64>,
    mu_b: Vec<f64>,
    eps_rho: Vec<f64>,
    eps_rho_old: Vec<f64>,
    phi: Vec<f64>,
    phi_old: Vec<f64>,
    alpha_phi: Vec<f64>,
    phi_alpha: Vec<f64>,
    rho_phi: Vec<f64>,
    nhatf: Vec<f64>,
    /// σ K per cell: surface tension times the interface curvature (zero without σ).
    sigma_k: Vec<f64>,
    ksl: Vec<f64>,
    us: Vec<Vec3>,
    f_explicit: Vec<Vec3>,
    p_full: Vec<f64>,
    grad_p: Vec<Vec3>,
    div_tau: Vec<Vec3>,
    ueqn: Option<MomentumEqn>,
    report: StepReport,
}

super::state::solver_state!(VofSolver, "native VOF", VofState {
    time: f64,
    step: u64,
    first: bool,
    eps_changed_last: bool,
    u: Vec<Vec3>,
    u_b: Vec<Vec3>,
    u_old: Vec<Vec3>,
    u_b_old: Vec<Vec3>,
    p_rgh: Vec<f64>,
    p_rgh_b: Vec<f64>,
    p_grad_b: Vec<f64>,
    alpha: Vec<f64>,
    alpha_b: Vec<f64>,
    eps: Vec<f64>,
    eps_old: Vec<f64>,
    rho: Vec<f64>,
    rho_b: Vec<f64>,
    mu: Vec<f64>,
    mu_b: Vec<f64>,
    eps_rho: Vec<f64>,
    eps_rho_old: Vec<f64>,
    phi: Vec<f64>,
    phi_old: Vec<f64>,
    alpha_phi: Vec<f64>,
    phi_alpha: Vec<f64>,
    rho_phi: Vec<f64>,
    nhatf: Vec<f64>,
    sigma_k: Vec<f64>,
    ksl: Vec<f64>,
    us: Vec<Vec3>,
    f_explicit: Vec<Vec3>,
    p_full: Vec<f64>,
    grad_p: Vec<Vec3>,
    div_tau: Vec<Vec3>,
    report: StepReport,
});

impl VofSolver {
    pub fn new(setup: &FluidSetup) -> Result<Self> {
        setup.check()?;
        let tp = match &setup.phases {
            Phases::Two(t) => t.clone(),
            Phases::One(_) => {
                return Err(GritError::invalid(
                    "fluid.phases",
                    "one",
                    "VofSolver needs two phases",
                ))
            }
        };
        let mesh = setup.mesh.clone();
        let nc = mesh.n_cells();
        let nf = mesh.n_faces();
        let nif = mesh.n_internal_faces();
        let nb = mesh.n_boundary_faces();
        let (p_ref, p_out_by_patch) = setup.outlet_p_rgh();
        let mut bk = vec![BKind::Wall; nb];
        let mut u_in = vec![ZERO; nb];
        let mut p_out = vec![0.0; nb];
        for (pi, p) in mesh.patches.iter().enumerate() {
            for (k, f) in p.faces().enumerate() {
                let b = f - nif;
                bk[b] = if setup.is_empty_patch(pi) {
                    BKind::Empty
                } else {
                    match &setup.bcs[pi] {
                        FluidBc::Inlet(v) => {
                            u_in[b] = v[k];
                            BKind::Inlet
                        }
                        FluidBc::Wall => BKind::Wall,
                        FluidBc::Outlet(_) | FluidBc::Open(_) => {
                            p_out[b] = p_out_by_patch[pi].as_ref().expect("outlet values")[k];
                            if let FluidBc::Open(_) = setup.bcs[pi] {
                                BKind::Open
                            } else {
                                BKind::Outlet
                            }
                        }
                        FluidBc::Slip => {
                            return Err(GritError::invalid(
                                format!("fluid.boundary.{}", p.name),
                                "slip",
                                "the two-phase solver supports inlet, wall, outlet and open conditions (and empty patches)",
                            ))
                        }
                    }
                };
            }
        }
        let x0 = setup.h_ref_point();
        let g = setup.ctl.gravity;
        let gh = (0..nc)
            .map(|c| dot(g, sub(mesh.cell_centres[c], x0)))
            .collect();
        let ghf = (0..nf)
            .map(|f| dot(g, sub(mesh.face_centres[f], x0)))
            .collect();
        let delta_n = 1e-8 / (mesh.cell_volumes.iter().sum::<f64>() / nc as f64).cbrt();
        let alpha = setup.alpha0.clone().unwrap_or_else(|| vec![0.0; nc]);
        let u = setup.u0.clone().unwrap_or_else(|| vec![ZERO; nc]);
        let mut s = VofSolver {
            mesh,
            phases: setup.phases.clone(),
            tp,
            ctl: setup.ctl,
            p_patch: bk
                .iter()
                .map(|k| match k {
                    BKind::Inlet | BKind::Wall => PatchPressure::FixedFlux,
                    BKind::Outlet => PatchPressure::FixedValue,
                    BKind::Open => PatchPressure::Open,
                    BKind::Empty => PatchPressure::Empty,
                })
                .collect(),
            bk,
            u_in,
            p_out,
            p_ref,
            gh,
            ghf,
            delta_n,
            time: 0.0,
            step: 0,
            first: true,
            eps_changed_last: false,
            u,
            u_b: vec![ZERO; nb],
            u_old: vec![ZERO; nc],
            u_b_old: vec![ZERO; nb],
            p_rgh: vec![0.0; nc],
            p_rgh_b: vec![0.0; nb],
            p_grad_b: vec![0.0; nb],
            alpha,
            alpha_b: vec![0.0; nb],
            eps: vec![1.0; nc],
            eps_old: vec![1.0; nc],
            rho: vec![0.0; nc],
            rho_b: vec![0.0; nb],
            mu: vec![0.0; nc],
            mu_b: vec![0.0; nb],
            eps_rho: vec![0.0; nc],
            eps_rho_old: vec![0.0; nc],
            phi: vec![0.0; nf],
            phi_old: vec![0.0; nf],
            alpha_phi: vec![0.0; nf],
            phi_alpha: vec![0.0; nf],
            rho_phi: vec![0.0; nf],
            nhatf: vec![0.0; nf],
            sigma_k: vec![0.0; nc],
            ksl: vec![0.0; nc],
            us: vec![ZERO; nc],
            f_explicit: vec![ZERO; nc],
            p_full: vec![0.0; nc],
            grad_p: vec![ZERO; nc],
            div_tau: vec![ZERO; nc],
            ueqn: None,
            report: StepReport::default(),
        };
        s.correct_u_boundary();
        s.correct_p_boundary();
        s.correct_alpha_boundary();
        s.update_mixture();
        // φ = interp(ε) U_f·S (ε = 1 before the first step), boundary ε_b U_b·S.
        s.phi = s.flux_of_u();
        s.set_boundary_flux();
        s.alpha_phi = s.alpha_flux_vanleer();
        s.phi_alpha = s.phi.clone();
        s.rho_phi = (0..nf)
            .map(|f| s.interp_or_b(&s.rho, &s.rho_b, f) * s.phi[f])
            .collect();
        s.eps_rho = s.rho.clone();
        s.update_outputs();
        Ok(s)
    }

    fn nif(&self) -> usize {
        self.mesh.n_internal_faces()
    }

    // ------------------------------------------------------------ boundary values
    fn correct_u_boundary(&mut self) {
        let nif = self.nif();
        for b in 0..self.u_b.len() {
            let c = self.mesh.owner[nif + b];
            self.u_b[b] = match self.bk[b] {
                BKind::Inlet => self.u_in[b],
                BKind::Wall => ZERO,
                BKind::Outlet => self.u[c],
                // pressureInletOutletVelocity: entering, the normal component only.
                BKind::Open if self.phi[nif + b] < 0.0 => {
                    let n = scale(
                        self.mesh.face_areas[nif + b],
                        1.0 / self.mesh.mag_sf[nif + b],
                    );
                    scale(n, dot(n, self.u[c]))
                }
                BKind::Open => self.u[c],
                BKind::Empty => ZERO,
            };
        }
    }
    fn correct_p_boundary(&mut self) {
        self.p_rgh_b = p_eqn::p_boundary(
            &self.mesh,
            &self.p_patch,
            &self.total_pressure(),
            &self.p_grad_b,
            &self.p_rgh,
        );
    }
    /// α₁ fixed on boundary face `b` at the current flux: the inlet's, 0 where fluid enters an
    /// open face (inletOutlet: the second phase enters); None where α₁ is the cell's.
    fn alpha_fixed(&self, b: usize) -> Option<f64> {
        match self.bk[b] {
            BKind::Inlet => Some(self.tp.inlet_alpha),
            BKind::Open if self.phi[self.nif() + b] < 0.0 => Some(0.0),
            _ => None,
        }
    }
    fn correct_alpha_boundary(&mut self) {
        let nif = self.nif();
        for b in 0..self.alpha_b.len() {
            let c = self.mesh.owner[nif + b];
            self.alpha_b[b] = self.alpha_fixed(b).unwrap_or(self.alpha[c]);
        }
    }
    /// ρ, μ per cell and boundary face, the interface normal flux n̂_f·S and σ K
    /// (OpenFOAM's mixture.correct()).
    fn update_mixture(&mut self) {
        for c in 0..self.alpha.len() {
            self.rho[c] = self.tp.rho(self.alpha[c]);
            self.mu[c] = self.tp.mu(self.alpha[c]);
        }
        for b in 0..self.alpha_b.len() {
            self.rho_b[b] = self.tp.rho(self.alpha_b[b]);
            self.mu_b[b] = self.tp.mu(self.alpha_b[b]);
        }
        let ga = self.grad_scalar(&self.alpha, &self.alpha_b);
        let m = &self.mesh;
        let nif = m.n_internal_faces();
        let unit = |g: Vec3| scale(g, 1.0 / (norm(g) + self.delta_n));
        for f in 0..nif {
            self.nhatf[f] = dot(unit(self.interp_vec(&ga, f)), m.face_areas[f]);
        }
        let sigma = self.tp.sigma;
        if sigma == 0.0 {
            return;
        }
        // Boundary faces (the curvature's; the compression flux has none): the gradient's
        // patch value g_c + n (snGrad_b - n·g_c), as OpenFOAM's Gauss gradient sets it.
        for b in 0..m.n_boundary_faces() {
            let f = nif + b;
            let c = m.owner[f];
            self.nhatf[f] = if self.live(b) {
                let n = scale(m.face_areas[f], 1.0 / m.mag_sf[f]);
                let sn = m.delta_coeffs[f] * (self.alpha_b[b] - self.alpha[c]);
                let gb = add(ga[c], scale(n, sn - dot(n, ga[c])));
                dot(unit(gb), m.face_areas[f])
            } else {
                0.0
            };
        }
        // Thesis Eq. 3.36's F^σ by CSF (Brackbill et al. 1992, interFoam's interfaceProperties):
        // K = -div(n̂_f·S), σK per cell.
        let div = fvc::surface_integrate(m, &self.nhatf, |b| self.live(b));
        for (k, d) in self.sigma_k.iter_mut().zip(div) {
            *k = sigma * -d;
        }
    }
    /// The surface-tension force per volume normal to each face, interp(σK) snGrad(α₁)
    /// (interFoam's surfaceTensionForce; σK on a boundary face is its cell's); zero without σ.
    fn surface_tension_face(&self) -> Vec<f64> {
        let m = &self.mesh;
        if self.tp.sigma == 0.0 {
            return vec![0.0; m.n_faces()];
        }
        let sn = self.sn_grad(&self.alpha, &self.alpha_b);
        let nif = m.n_internal_faces();
        (0..m.n_faces())
            .map(|f| {
                let sk = if f < nif {
                    self.interp(&self.sigma_k, f)
                } else {
                    self.sigma_k[m.owner[f]]
                };
                sk * sn[f]
            })
            .collect()
    }
    /// Fixed-velocity patches: φ_b = ε_b U_b·S.
    fn set_boundary_flux(&mut self) {
        let nif = self.nif();
        for b in 0..self.u_b.len() {
            if self.bk[b].fixes_u() {
                let f = nif + b;
                let c = self.mesh.owner[f];
                self.phi[f] = self.eps[c] * dot(self.u_b[b], self.mesh.face_areas[f]);
            }
        }
    }
    fn flux_of_u(&self) -> Vec<f64> {
        let m = &self.mesh;
        let nif = m.n_internal_faces();
        (0..m.n_faces())
            .map(|f| {
                if f < nif {
                    let w = m.weights[f];
                    let ef = w * self.eps[m.owner[f]] + (1.0 - w) * self.eps[m.neighbour[f]];
                    ef * dot(self.interp_vec(&self.u, f), m.face_areas[f])
                } else if self.bk[f - nif] == BKind::Empty {
                    0.0
                } else {
                    self.eps[m.owner[f]] * dot(self.u_b[f - nif], m.face_areas[f])
                }
            })
            .collect()
    }

    // ------------------------------------------------------------ fvc operators
    #[inline]
    fn interp(&self, v: &[f64], f: usize) -> f64 {
        let w = self.mesh.weights[f];
        w * v[self.mesh.owner[f]] + (1.0 - w) * v[self.mesh.neighbour[f]]
    }
    #[inline]
    fn interp_vec(&self, v: &[Vec3], f: usize) -> Vec3 {
        let w = self.mesh.weights[f];
        add(
            scale(v[self.mesh.owner[f]], w),
            scale(v[self.mesh.neighbour[f]], 1.0 - w),
        )
    }
    /// Face value: linear interpolation inside, the boundary value on boundary faces.
    #[inline]
    fn interp_or_b(&self, v: &[f64], vb: &[f64], f: usize) -> f64 {
        let nif = self.nif();
        if f < nif {
            self.interp(v, f)
        } else {
            vb[f - nif]
        }
    }
    fn live(&self, b: usize) -> bool {
        self.bk[b] != BKind::Empty
    }
    /// Gauss linear gradient of a scalar with boundary values `vb` (empty faces skipped).
    fn grad_scalar(&self, v: &[f64], vb: &[f64]) -> Vec<Vec3> {
        fvc::grad(&self.mesh, v, vb, |b| self.live(b))
    }
    /// Gauss linear gradient of a vector: g[c][i][j] = ∂U_j/∂x_i.
    fn grad_vec(&self, u: &[Vec3], ub: &[Vec3]) -> Vec<Tensor> {
        fvc::grad_vector(&self.mesh, u, ub, |b| self.live(b))
    }
    /// Boundary values of grad(U) (snGrad of the fixed and inflow-outflow velocity faces,
    /// zero elsewhere).
    fn grad_u_boundary(&self, g: &[Tensor]) -> Vec<Tensor> {
        fvc::grad_vector_boundary(&self.mesh, g, &self.u, &self.u_b, |b| {
            self.bk[b].sn_grad_u()
        })
    }
    fn div_dev2_grad_ut(&self, g: &[Tensor], gb: &[Tensor], k_c: &[f64], k_b: &[f64]) -> Vec<Vec3> {
        fvc::div_dev2_grad_t(&self.mesh, g, gb, k_c, k_b, |b| self.live(b))
    }
    /// fvc::reconstruct of a face field (given on every face; empty faces ignored).
    fn reconstruct(&self, ssf: &[f64]) -> Vec<Vec3> {
        fvc::reconstruct(&self.mesh, ssf, |b| self.live(b))
    }
    fn corrected(&self) -> bool {
        self.ctl.n_non_orth > 0
    }
    /// snGrad of a cell field on internal faces (OpenFOAM `corrected` when the mesh needs it)
    /// and on boundary faces from the boundary values (calculated / fixedValue patches).
    fn sn_grad(&self, v: &[f64], vb: &[f64]) -> Vec<f64> {
        let m = &self.mesh;
        let nif = m.n_internal_faces();
        let g = if self.corrected() {
            Some(self.grad_scalar(v, vb))
        } else {
            None
        };
        (0..m.n_faces())
            .map(|f| {
                if f < nif {
                    let mut s = m.delta_coeffs[f] * (v[m.neighbour[f]] - v[m.owner[f]]);
                    if let Some(g) = &g {
                        s += dot(m.non_orth_corr[f], self.interp_vec(g, f));
                    }
                    s
                } else {
                    let b = f - nif;
                    if self.live(b) {
                        m.delta_coeffs[f] * (vb[b] - v[m.owner[f]])
                    } else {
                        0.0
                    }
                }
            })
            .collect()
    }
    /// p_rgh on the fixed-pressure faces: the outlets' value; on open faces OpenFOAM's
    /// totalPressure, p₀ - ½ρ_b|U_b|² where fluid enters (φ_b < 0), p₀ where it leaves.
    fn total_pressure(&self) -> Vec<f64> {
        let nif = self.nif();
        (0..self.bk.len())
            .map(|b| {
                if self.bk[b] == BKind::Open && self.phi[nif + b] < 0.0 {
                    let u = self.u_b[b];
                    self.p_out[b] - 0.5 * self.rho_b[b] * dot(u, u)
                } else {
                    self.p_out[b]
                }
            })
            .collect()
    }
    /// snGrad of p_rgh: fixedGradient faces give their gradient.
    fn sn_grad_p(&self) -> Vec<f64> {
        let mut s = self.sn_grad(&self.p_rgh, &self.p_rgh_b);
        let nif = self.nif();
        for b in 0..self.bk.len() {
            if self.bk[b].fixes_u() {
                s[nif + b] = self.p_grad_b[b];
            }
        }
        s
    }

    /// OpenFOAM's correctPhi: laplacian(pcorr) == div(φ) + ddt(ε), φ -= pcorrEqn.flux(),
    /// pcorr = 0 on outlets, zero-gradient on the fixed-flux patches.
    fn correct_phi(&mut self) {
        let m = &self.mesh;
        if !self.bk.iter().any(|k| k.fixes_p()) {
            return;
        }
        let nc = m.n_cells();
        let nif = m.n_internal_faces();
        let dt = self.ctl.dt;
        let mut pm = LduMatrix::new(nc, nif);
        for f in 0..nif {
            let c = m.mag_sf[f] * m.delta_coeffs[f];
            pm.diag[m.owner[f]] += c;
            pm.diag[m.neighbour[f]] += c;
            pm.upper[f] = -c;
            pm.lower[f] = -c;
        }
        let mut src: Vec<f64> = (0..nc)
            .map(|c| -m.cell_volumes[c] * (self.eps[c] - self.eps_old[c]) / dt)
            .collect();
        for f in 0..m.n_faces() {
            if f < nif {
                src[m.owner[f]] -= self.phi[f];
                src[m.neighbour[f]] += self.phi[f];
            } else if self.live(f - nif) {
                src[m.owner[f]] -= self.phi[f];
            }
        }
        for b in 0..self.bk.len() {
            if self.bk[b].fixes_p() {
                let f = nif + b;
                pm.diag[m.owner[f]] += m.mag_sf[f] * m.delta_coeffs[f];
            }
        }
        let addr = LduAddr {
            l: &m.owner[..nif],
            u: &m.neighbour,
        };
        let mut pc = vec![0.0; nc];
        pcg(
            &pm,
            addr,
            &src,
            &mut pc,
            &self.ctl.p_solver,
            m.upper_triangular,
        );
        for f in 0..nif {
            self.phi[f] -= m.mag_sf[f] * m.delta_coeffs[f] * (pc[m.neighbour[f]] - pc[m.owner[f]]);
        }
        for b in 0..self.bk.len() {
            if self.bk[b].fixes_p() {
                let f = nif + b;
                self.phi[f] -= m.mag_sf[f] * m.delta_coeffs[f] * (0.0 - pc[m.owner[f]]);
            }
        }
    }

    // ------------------------------------------------------------ alpha (MULES)
    /// OpenFOAM's Gauss vanLeer face value of α₁ times φ (boundary: φ_b α_b).
    fn alpha_flux_vanleer(&self) -> Vec<f64> {
        let m = &self.mesh;
        let nif = m.n_internal_faces();
        let wl = fvc::van_leer_weights(m, &self.phi, &self.alpha, &self.alpha_b, |b| self.live(b));
        (0..m.n_faces())
            .map(|f| {
                if f < nif {
                    let (pp, pn) = (self.alpha[m.owner[f]], self.alpha[m.neighbour[f]]);
                    self.phi[f] * (wl[f] * pp + (1.0 - wl[f]) * pn)
                } else if self.live(f - nif) {
                    self.phi[f] * self.alpha_b[f - nif]
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// The alpha equation: explicit MULES with ε as the "density" (OpenFOAM's
    /// MULES::explicitSolve(rho, psi, phi, phiPsi, Sp, Su = 0, psiMax = 1, psiMin = 0)), or
    /// interFoam's MULESCorr (implicit upwind predictor, MULES::correct), in
    /// `n_alpha_sub_cycles` sub-steps (interFoam's alphaEqnSubCycle.H, whose ρφ is the sub-steps'
    /// time mean; here the α flux is too, so that it carries the step's whole transport).
    fn solve_alpha(&mut self) {
        let n_sub = self.tp.n_alpha_sub_cycles;
        let nf = self.mesh.n_faces();
        let mut alpha_phi_mean = vec![0.0; nf];
        for k in 0..n_sub {
            let sub = AlphaSubStep::new(&self.eps_old, &self.eps, self.ctl.dt, k, n_sub);
            if self.tp.mules_corr {
                self.alpha_mules_corr(&sub);
            } else {
                // interFoam's nAlphaCorr (MULESCorr off): each corrector solves from the
                // sub-step's old α with the fluxes (and interface normal) of the last.
                let psi0 = self.alpha.clone();
                for _ in 0..self.tp.n_alpha_corr {
                    self.alpha_corrector(&sub, &psi0);
                }
            }
            if n_sub > 1 {
                for (m, a) in alpha_phi_mean.iter_mut().zip(&self.alpha_phi) {
                    *m += a / n_sub as f64;
                }
            }
        }
        if n_sub > 1 {
            self.alpha_phi = alpha_phi_mean;
        }
        let (r1, r2) = (self.tp.phase1.rho, self.tp.phase2.rho);
        for f in 0..nf {
            self.rho_phi[f] = self.alpha_phi[f] * (r1 - r2) + self.phi[f] * r2;
        }
        self.phi_alpha.copy_from_slice(&self.phi);
    }

    /// The high-order flux of α₁: vanLeer plus the compression flux φ_r α₁,f α₂,f (linear;
    /// none on boundary faces).
    fn alpha_flux(&self) -> Vec<f64> {
        let m = &self.mesh;
        let mut phi_psi = self.alpha_flux_vanleer();
        for f in 0..m.n_internal_faces() {
            let phic = self.tp.c_alpha * (self.phi[f] / m.mag_sf[f]).abs();
            let phir = phic * self.nhatf[f];
            let a1 = self.interp(&self.alpha, f);
            let a2f = {
                let w = m.weights[f];
                w * (1.0 - self.alpha[m.owner[f]]) + (1.0 - w) * (1.0 - self.alpha[m.neighbour[f]])
            };
            phi_psi[f] += phir * a2f * a1;
        }
        phi_psi
    }

    /// Continuity defect Sp = ddt(ε) + div(φ) per cell over sub-step `sub`.
    fn alpha_sp(&self, sub: &AlphaSubStep) -> Vec<f64> {
        let div_phi = fvc::surface_integrate(&self.mesh, &self.phi, |b| self.live(b));
        (0..self.mesh.n_cells())
            .map(|c| (sub.eps[c] - sub.eps_old[c]) * sub.rdt + div_phi[c])
            .collect()
    }

    /// MULES's local extrema of ψ = α₁ (neighbours and fixed-value faces, within [0, 1]) and
    /// the sums of the correction flux into (Σφ⁺) and out of (-Σφ⁻) each cell.
    fn mules_extrema(&self, phi_corr: &[f64]) -> [Vec<f64>; 4] {
        let m = &self.mesh;
        let (nc, nif) = (m.n_cells(), m.n_internal_faces());
        let psi = &self.alpha;
        let mut psi_maxn = vec![0.0f64; nc];
        let mut psi_minn = vec![1.0f64; nc];
        let mut sum_phip = vec![0.0; nc];
        let mut m_sum_phim = vec![0.0; nc];
        for f in 0..nif {
            let (o, n) = (m.owner[f], m.neighbour[f]);
            psi_maxn[o] = psi_maxn[o].max(psi[n]);
            psi_minn[o] = psi_minn[o].min(psi[n]);
            psi_maxn[n] = psi_maxn[n].max(psi[o]);
            psi_minn[n] = psi_minn[n].min(psi[o]);
            let pc = phi_corr[f];
            if pc > 0.0 {
                sum_phip[o] += pc;
                m_sum_phim[n] += pc;
            } else {
                m_sum_phim[o] -= pc;
                sum_phip[n] -= pc;
            }
        }
        for b in 0..m.n_boundary_faces() {
            if !self.live(b) {
                continue;
            }
            let f = nif + b;
            let c = m.owner[f];
            if matches!(self.bk[b], BKind::Inlet | BKind::Open) {
                // fixesValue patch (fixedValue, inletOutlet)
                psi_maxn[c] = psi_maxn[c].max(self.alpha_b[b]);
                psi_minn[c] = psi_minn[c].min(self.alpha_b[b]);
            }
            let pc = phi_corr[f];
            if pc > 0.0 {
                sum_phip[c] += pc;
            } else {
                m_sum_phim[c] -= pc;
            }
        }
        for c in 0..nc {
            psi_maxn[c] = psi_maxn[c].min(1.0);
            psi_minn[c] = psi_minn[c].max(0.0);
        }
        [psi_maxn, psi_minn, sum_phip, m_sum_phim]
    }

    /// MULES's limiter iterations: the face limiter λ of `phi_corr` from the cells' allowed
    /// in- and outflow `q_max`, `q_min` and the sums of `mules_extrema`. `outlet_phi`: limit
    /// the boundary faces with φ + φ_corr > SMALL² too (limiterCorr), with this φ.
    fn mules_lambda(
        &self,
        phi_corr: &[f64],
        q_max: &[f64],
        q_min: &[f64],
        sum_phip: &[f64],
        m_sum_phim: &[f64],
        outlet_phi: Option<&[f64]>,
    ) -> Vec<f64> {
        let m = &self.mesh;
        let (nc, nif, nf) = (m.n_cells(), m.n_internal_faces(), m.n_faces());
        let mut lambda = vec![1.0; nf];
        let mut suml_phip = vec![0.0; nc];
        let mut m_suml_phim = vec![0.0; nc];
        for _ in 0..self.tp.n_limiter_iter {
            suml_phip.iter_mut().for_each(|x| *x = 0.0);
            m_suml_phim.iter_mut().for_each(|x| *x = 0.0);
            for f in 0..nif {
                let (o, n) = (m.owner[f], m.neighbour[f]);
                let lp = lambda[f] * phi_corr[f];
                if lp > 0.0 {
                    suml_phip[o] += lp;
                    m_suml_phim[n] += lp;
                } else {
                    m_suml_phim[o] -= lp;
                    suml_phip[n] -= lp;
                }
            }
            for b in 0..m.n_boundary_faces() {
                if !self.live(b) {
                    continue;
                }
                let f = nif + b;
                let c = m.owner[f];
                let lp = lambda[f] * phi_corr[f];
                if lp > 0.0 {
                    suml_phip[c] += lp;
                } else {
                    m_suml_phim[c] -= lp;
                }
            }
            for c in 0..nc {
                // max(min(x, 1), 0) as OpenFOAM writes it (also maps NaN to 0, unlike clamp).
                #[allow(clippy::manual_clamp)]
                {
                    suml_phip[c] = ((suml_phip[c] + q_max[c]) / (m_sum_phim[c] + ROOTVSMALL))
                        .min(1.0)
                        .max(0.0);
                    m_suml_phim[c] = ((m_suml_phim[c] + q_min[c]) / (sum_phip[c] + ROOTVSMALL))
                        .min(1.0)
                        .max(0.0);
                }
            }
            let lambdam = &suml_phip;
            let lambdap = &m_suml_phim;
            for f in 0..nif {
                let (o, n) = (m.owner[f], m.neighbour[f]);
                lambda[f] = if phi_corr[f] > 0.0 {
                    lambda[f].min(lambdap[o].min(lambdam[n]))
                } else {
                    lambda[f].min(lambdam[o].min(lambdap[n]))
                };
            }
            if let Some(phi) = outlet_phi {
                for b in 0..m.n_boundary_faces() {
                    let f = nif + b;
                    if self.live(b) && phi[f] + phi_corr[f] > SMALL * SMALL {
                        let c = m.owner[f];
                        lambda[f] = if phi_corr[f] > 0.0 {
                            lambda[f].min(lambdap[c])
                        } else {
                            lambda[f].min(lambdam[c])
                        };
                    }
                }
            }
        }
        lambda
    }

    /// One explicit MULES solve of α₁ over `sub` from the old level `psi0` with the fluxes of
    /// the current α₁; ρ, μ and the interface follow.
    fn alpha_corrector(&mut self, sub: &AlphaSubStep, psi0: &[f64]) {
        let m = &self.mesh;
        let nc = m.n_cells();
        let nif = m.n_internal_faces();
        let nf = m.n_faces();
        let (rdt, eps, eps_old) = (sub.rdt, &sub.eps, &sub.eps_old);
        let mut phi_psi = self.alpha_flux();
        let sp = self.alpha_sp(sub);
        let psi = &self.alpha;
        // ---- MULES::limit: the upwind flux and the correction to it.
        let mut phi_bd = vec![0.0; nf];
        for f in 0..nif {
            let phi = self.phi[f];
            phi_bd[f] = phi
                * if phi >= 0.0 {
                    psi[m.owner[f]]
                } else {
                    psi[m.neighbour[f]]
                };
        }
        phi_bd[nif..nf].copy_from_slice(&phi_psi[nif..nf]);
        let phi_corr: Vec<f64> = (0..nf).map(|f| phi_psi[f] - phi_bd[f]).collect();
        // ---- MULES::limiter
        let [psi_maxn, psi_minn, sum_phip, m_sum_phim] = self.mules_extrema(&phi_corr);
        let mut sum_phi_bd = vec![0.0; nc];
        for f in 0..nif {
            sum_phi_bd[m.owner[f]] += phi_bd[f];
            sum_phi_bd[m.neighbour[f]] -= phi_bd[f];
        }
        for b in 0..m.n_boundary_faces() {
            if self.live(b) {
                sum_phi_bd[m.owner[nif + b]] += phi_bd[nif + b];
            }
        }
        let mut q_max = vec![0.0; nc];
        let mut q_min = vec![0.0; nc];
        for c in 0..nc {
            let v = m.cell_volumes[c];
            let a = eps[c] * rdt - sp[c];
            let r0 = eps_old[c] * rdt * psi0[c];
            q_max[c] = v * (a * psi_maxn[c] - r0) + sum_phi_bd[c];
            q_min[c] = v * (-a * psi_minn[c] + r0) - sum_phi_bd[c];
        }
        let lambda = self.mules_lambda(&phi_corr, &q_max, &q_min, &sum_phip, &m_sum_phim, None);
        for f in 0..nf {
            phi_psi[f] = phi_bd[f] + lambda[f] * phi_corr[f];
        }
        // ---- explicitSolve
        let psi_if = fvc::surface_integrate(m, &phi_psi, |b| self.live(b));
        for c in 0..nc {
            let div = psi_if[c];
            self.alpha[c] = (eps_old[c] * psi0[c] * rdt - div) / (eps[c] * rdt - sp[c]);
        }
        self.alpha_phi = phi_psi;
        self.correct_alpha_boundary();
        self.update_mixture();
    }

    /// interFoam's MULESCorr: the implicit upwind predictor of α₁ and its flux, then
    /// `n_alpha_corr` limited corrections by the high-order flux (MULES::correct), over `sub`.
    fn alpha_mules_corr(&mut self, sub: &AlphaSubStep) {
        let m = &self.mesh;
        let (nc, nif, nf) = (m.n_cells(), m.n_internal_faces(), m.n_faces());
        let (rdt, eps, eps_old) = (sub.rdt, &sub.eps, &sub.eps_old);
        let sp = self.alpha_sp(sub);
        // ddt(ε, α₁) + div(φ, α₁) upwind == Sp α₁ (fvm).
        let mut am = LduMatrix::new(nc, nif);
        let mut src = vec![0.0; nc];
        for f in 0..nif {
            let phi = self.phi[f];
            let w = if phi >= 0.0 { 1.0 } else { 0.0 };
            am.lower[f] = -w * phi;
            am.upper[f] = am.lower[f] + phi;
            am.diag[m.owner[f]] -= am.lower[f];
            am.diag[m.neighbour[f]] -= am.upper[f];
        }
        // Boundary faces: φ_b α_b, implicit where α_b is the cell's.
        let inflow_fixed: Vec<Option<f64>> = (0..m.n_boundary_faces())
            .map(|b| self.alpha_fixed(b))
            .collect();
        for b in 0..m.n_boundary_faces() {
            if !self.live(b) {
                continue;
            }
            let f = nif + b;
            let c = m.owner[f];
            match inflow_fixed[b] {
                Some(a) => src[c] -= self.phi[f] * a,
                None => am.diag[c] += self.phi[f],
            }
        }
        for c in 0..nc {
            let v = m.cell_volumes[c];
            am.diag[c] += rdt * eps[c] * v;
            src[c] += rdt * eps_old[c] * self.alpha[c] * v;
            am.diag[c] -= v * sp[c];
        }
        let addr = LduAddr {
            l: &m.owner[..nif],
            u: &m.neighbour,
        };
        let mut x = self.alpha.clone();
        bicgstab(&am, addr, &src, &mut x, &self.tp.alpha_solver);
        self.alpha = x;
        // alpha1Eqn.flux(): the upwind flux of the solved α₁.
        let mut phi10 = vec![0.0; nf];
        for f in 0..nif {
            phi10[f] =
                am.upper[f] * self.alpha[m.neighbour[f]] - am.lower[f] * self.alpha[m.owner[f]];
        }
        for b in 0..m.n_boundary_faces() {
            if self.live(b) {
                let f = nif + b;
                phi10[f] = self.phi[f] * inflow_fixed[b].unwrap_or(self.alpha[m.owner[f]]);
            }
        }
        self.correct_alpha_boundary();
        self.update_mixture();
        for a_corr in 0..self.tp.n_alpha_corr {
            let m = &self.mesh;
            let phi_un = self.alpha_flux();
            let mut phi_corr: Vec<f64> = (0..nf).map(|f| phi_un[f] - phi10[f]).collect();
            let alpha10 = self.alpha.clone();
            // MULES::correct(ε, α₁, φ_un, φ_corr, Sp, Su = -Sp α₁, 1, 0): limiterCorr.
            let su: Vec<f64> = (0..nc).map(|c| -sp[c] * self.alpha[c]).collect();
            let [psi_maxn, psi_minn, sum_phip, m_sum_phim] = self.mules_extrema(&phi_corr);
            let mut q_max = vec![0.0; nc];
            let mut q_min = vec![0.0; nc];
            for c in 0..nc {
                let v = m.cell_volumes[c];
                let a = eps[c] * rdt - sp[c];
                let r = eps[c] * self.alpha[c] * rdt;
                q_max[c] = v * (a * psi_maxn[c] - su[c] - r);
                q_min[c] = v * (su[c] - a * psi_minn[c] + r);
            }
            let lambda = self.mules_lambda(
                &phi_corr,
                &q_max,
                &q_min,
                &sum_phip,
                &m_sum_phim,
                Some(&phi_un),
            );
            for f in 0..nf {
                phi_corr[f] *= lambda[f];
            }
            let psi_if = fvc::surface_integrate(m, &phi_corr, |b| self.live(b));
            for c in 0..nc {
                self.alpha[c] =
                    (eps[c] * self.alpha[c] * rdt + su[c] - psi_if[c]) / (eps[c] * rdt - sp[c]);
            }
            // Under-relax the correction for all but the first corrector.
            if a_corr == 0 {
                for f in 0..nf {
                    phi10[f] += phi_corr[f];
                }
            } else {
                for c in 0..nc {
                    self.alpha[c] = 0.5 * self.alpha[c] + 0.5 * alpha10[c];
                }
                for f in 0..nf {
                    phi10[f] += 0.5 * phi_corr[f];
                }
            }
            self.correct_alpha_boundary();
            self.update_mixture();
        }
        self.alpha_phi = phi10;
    }

    // ------------------------------------------------------------ momentum
    fn assemble_momentum(&self) -> MomentumEqn {
        let m = &self.mesh;
        let nif = m.n_internal_faces();
        let (nc, nb) = (m.n_cells(), m.n_boundary_faces());
        let dt = self.ctl.dt;
        let eps_mu: Vec<f64> = (0..nc).map(|c| self.eps[c] * self.mu[c]).collect();
        let eps_mu_b: Vec<f64> = (0..nb)
            .map(|b| self.eps[m.owner[nif + b]] * self.mu_b[b])
            .collect();
        let grad_u = self.grad_vec(&self.u, &self.u_b);
        let grad_u_b = self.grad_u_boundary(&grad_u);
        let patch: Vec<VelocityPatch> = self
            .bk
            .iter()
            .map(|k| match k {
                BKind::Inlet | BKind::Wall => VelocityPatch::FixedValue,
                BKind::Outlet => VelocityPatch::ZeroGradient,
                BKind::Open => VelocityPatch::PressureInletOutlet,
                BKind::Empty => VelocityPatch::Empty,
            })
            .collect();
        let v = &m.cell_volumes;
        let ddt: Vec<f64> = (0..nc).map(|c| self.eps_rho[c] * v[c] / dt).collect();
        let ddt_old: Vec<f64> = (0..nc).map(|c| self.eps_rho_old[c] * v[c] / dt).collect();
        MomentumEqn::assemble(
            m,
            &MomentumTerms {
                mass_flux: &self.rho_phi,
                eps_mu: &eps_mu,
                eps_mu_b: &eps_mu_b,
                patch: &patch,
                u: &self.u,
                u_b: &self.u_b,
                grad_u: &grad_u,
                grad_u_b: &grad_u_b,
                convection: self.ctl.convection,
                non_orthogonal: self.corrected(),
                ddt: &ddt,
                ddt_old: &ddt_old,
                u_old: &self.u_old,
                ksl: &self.ksl,
                u_s: &self.us,
                f_explicit: &self.f_explicit,
            },
        )
    }

    /// (f_σ - gh_f snGrad ρ - snGrad p_rgh) |S| on every face.
    fn gravity_pressure_face(&self) -> Vec<f64> {
        let m = &self.mesh;
        let sr = self.sn_grad(&self.rho, &self.rho_b);
        let sp = self.sn_grad_p();
        let st = self.surface_tension_face();
        (0..m.n_faces())
            .map(|f| (st[f] - self.ghf[f] * sr[f] - sp[f]) * m.mag_sf[f])
            .collect()
    }

    fn check_finite(&self, what: &str) -> Result<()> {
        let bad_u = self
            .u
            .iter()
            .position(|u| !(u[0].is_finite() && u[1].is_finite() && u[2].is_finite()));
        let bad_p = self.p_rgh.iter().position(|p| !p.is_finite());
        let bad_a = self.alpha.iter().position(|a| !a.is_finite());
        if let Some(c) = bad_u.or(bad_p).or(bad_a) {
            return Err(GritError::Unstable {
                stage: "fluid (native VOF)".into(),
                step: self.step,
                sign: format!("non-finite velocity, pressure or alpha in cell {c} after {what}"),
                cause: "CFD time step too large (alpha Courant number > 1?), or inconsistent coupling fields"
                    .into(),
                fix: "reduce fluid dt or check eps/ksl from the coupling".into(),
            });
        }
        Ok(())
    }

    fn update_outputs(&mut self) {
        let m = &self.mesh;
        let nc = m.n_cells();
        let nif = m.n_internal_faces();
        let nb = m.n_boundary_faces();
        self.p_full = (0..nc)
            .map(|c| self.p_rgh[c] + self.rho[c] * self.gh[c] + self.p_ref)
            .collect();
        let p_b: Vec<f64> = (0..nb)
            .map(|b| self.p_rgh_b[b] + self.rho_b[b] * self.ghf[nif + b] + self.p_ref)
            .collect();
        self.grad_p = self.grad_scalar(&self.p_full, &p_b);
        // ∇·τ = laplacian(μ, U) + div(μ dev2(∇Uᵀ)).
        let g = self.grad_vec(&self.u, &self.u_b);
        let gb = self.grad_u_boundary(&g);
        let mut d = self.div_dev2_grad_ut(&g, &gb, &self.mu, &self.mu_b);
        let corrected = self.corrected();
        for f in 0..nif {
            let (o, n) = (m.owner[f], m.neighbour[f]);
            let w = m.weights[f];
            let gamma = w * self.mu[o] + (1.0 - w) * self.mu[n];
            let mut flux = scale(sub(self.u[n], self.u[o]), m.delta_coeffs[f]);
            if corrected {
                let k = m.non_orth_corr[f];
                for i in 0..3 {
                    let gf = add(scale(g[o][i], w), scale(g[n][i], 1.0 - w));
                    axpy(&mut flux, k[i], gf);
                }
            }
            let flux = scale(flux, gamma * m.mag_sf[f]);
            d[o] = add(d[o], flux);
            d[n] = sub(d[n], flux);
        }
        for b in 0..nb {
            if self.bk[b].sn_grad_u() {
                let f = nif + b;
                let c = m.owner[f];
                let flux = scale(
                    sub(self.u_b[b], self.u[c]),
                    self.mu_b[b] * m.delta_coeffs[f] * m.mag_sf[f],
                );
                d[c] = add(d[c], flux);
            }
        }
        for c in 0..nc {
            d[c] = scale(d[c], 1.0 / m.cell_volumes[c]);
        }
        self.div_tau = d;
    }

    pub fn alpha(&self) -> &[f64] {
        &self.alpha
    }
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }
    pub fn alpha_phi(&self) -> &[f64] {
        &self.alpha_phi
    }
    pub fn p_ref(&self) -> f64 {
        self.p_ref
    }
    pub fn props(&self) -> &TwoPhaseProps {
        &self.tp
    }
}

impl FluidBackend for VofSolver {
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
    fn rho(&self) -> f64 {
        volume_mean(&self.mesh, &self.rho)
    }
    fn mu(&self) -> f64 {
        volume_mean(&self.mesh, &self.mu)
    }

    fn pre_solve(&mut self, c: &CouplingFields) -> Result<()> {
        let nc = self.mesh.n_cells();
        c.check(nc)?;
        self.time += self.ctl.dt;
        self.step += 1;
        self.report = StepReport {
            time: self.time,
            step: self.step,
            dt: self.ctl.dt,
            ..Default::default()
        };
        // ε_old: ddt(ε) off (PisoControls::ddt_void_fraction), ε is frozen over the step;
        // from the solid flux (VoidFractionRate::SolidFlux), grains leave through outlets only;
        // from the previous exchange (Positions), frozen on the first step (no ddt(ε) kick from
        // the initial void fraction).
        let solid = self.ctl.ddt_void_fraction
            && self.ctl.void_fraction_rate == VoidFractionRate::SolidFlux;
        let frozen = !self.ctl.ddt_void_fraction || (self.first && !solid);
        self.eps_old.copy_from_slice(&self.eps);
        self.eps.copy_from_slice(&c.eps);
        if frozen {
            self.eps_old.copy_from_slice(&c.eps);
        } else if solid {
            self.eps_old = solid_flux::eps_old(&self.mesh, c, self.ctl.dt, |b| match self.bk[b] {
                BKind::Outlet | BKind::Open => SolidBoundary::Outlet(ZERO),
                BKind::Wall => SolidBoundary::Wall(ZERO),
                BKind::Inlet | BKind::Empty => SolidBoundary::Closed,
            });
        }
        self.ksl.copy_from_slice(&c.ksl);
        self.f_explicit.copy_from_slice(&c.f_explicit);
        self.us.copy_from_slice(&c.u_p_avg);
        self.u_old.copy_from_slice(&self.u);
        self.u_b_old.copy_from_slice(&self.u_b);
        self.phi_old.copy_from_slice(&self.phi);
        self.set_boundary_flux();
        if frozen || solid {
            // ddt(ερ, U)'s old level follows ε_old (ρ is the step start's).
            self.eps_rho_old = (0..nc).map(|i| self.eps_old[i] * self.rho[i]).collect();
        } else {
            self.eps_rho_old.copy_from_slice(&self.eps_rho);
        }
        // First step (the initial flux need not satisfy continuity) and whenever the void
        // fraction changed in this step or the last (the last step's flux satisfied its own
        // ddt(ε)): an exact, input-only decision, the same in both backends.
        let changed = self.eps != self.eps_old;
        if self.tp.correct_phi && (self.first || changed || self.eps_changed_last) {
            self.correct_phi();
        }
        self.eps_changed_last = changed;
        self.solve_alpha();
        self.eps_rho = (0..nc).map(|i| self.eps[i] * self.rho[i]).collect();
        self.first = false;
        self.check_finite("the alpha equation")
    }

    fn momentum_predictor(&mut self) -> Result<()> {
        let eq = self.assemble_momentum();
        if self.ctl.momentum_predictor {
            let m = &self.mesh;
            let rhs = self.reconstruct(&self.gravity_pressure_face());
            // solve(UEqn == ε reconstruct((f_σ - gh_f snGrad ρ - snGrad p_rgh)|S|))
            let extra: Vec<Vec3> = (0..m.n_cells())
                .map(|c| rhs[c].map(|r| self.eps[c] * r * m.cell_volumes[c]))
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
            backend: "native VOF".into(),
            message: "pressure_corrector called before momentum_predictor".into(),
        })?;
        let sr = self.sn_grad(&self.rho, &self.rho_b);
        let st = self.surface_tension_face();
        let g_flux: Vec<f64> = (0..self.mesh.n_faces())
            .map(|f| st[f] - self.ghf[f] * sr[f])
            .collect();
        for corr in 0..self.ctl.n_correctors {
            let p_fixed = self.total_pressure();
            let c = p_eqn::correct(
                &p_eqn::Inputs {
                    mesh: &self.mesh,
                    eq: &eq,
                    ctl: &self.ctl,
                    patch: &self.p_patch,
                    coupling: self.ctl.pressure_coupling.unwrap_or(Coupling::INTERFOAM),
                    final_corrector: corr + 1 == self.ctl.n_correctors,
                    u: &self.u,
                    u_b: &self.u_b,
                    u_old: &self.u_old,
                    u_b_old: &self.u_b_old,
                    phi_old: &self.phi_old,
                    eps: &self.eps,
                    eps_old: &self.eps_old,
                    ksl: &self.ksl,
                    rho: &self.rho,
                    rho_b: &self.rho_b,
                    g_flux: Some(&g_flux),
                    p_fixed: &p_fixed,
                },
                &self.p_rgh,
                &self.p_rgh_b,
            );
            c.add_to(&mut self.report, corr);
            self.phi = c.phi;
            self.p_rgh = c.p_rgh;
            self.p_rgh_b = c.p_rgh_b;
            self.p_grad_b = c.p_grad_b;
            self.u = c.u;
            self.correct_u_boundary();
            self.check_finite("the pressure corrector")?;
        }
        Ok(())
    }

    fn post_solve(&mut self) -> Result<StepReport> {
        self.update_outputs();
        let m = &self.mesh;
        let dt = self.ctl.dt;
        let nc = m.n_cells();
        let div = fvc::surface_integrate(m, &self.phi, |b| self.live(b));
        let mut cont = 0.0f64;
        for c in 0..nc {
            cont = cont.max(((div[c] + (self.eps[c] - self.eps_old[c]) / dt) * dt).abs());
        }
        self.report.continuity_error = cont;
        self.report.courant_flux_max = fvc::flux_courant(m, &self.phi, dt, |b| self.live(b));
        (self.report.courant_mean, self.report.courant_max) = fvc::courant(m, &self.u, dt);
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

/// One sub-step k of n of the alpha equation over a fluid step Δt: ε at its start and end,
/// linear in time between the step's old and new levels (the ε of the exchanges at both ends
/// of the step), and 1 / (Δt / n). With n = 1 the step's own two levels.
struct AlphaSubStep {
    eps_old: Vec<f64>,
    eps: Vec<f64>,
    rdt: f64,
}

impl AlphaSubStep {
    fn new(eps_old: &[f64], eps: &[f64], dt: f64, k: usize, n: usize) -> Self {
        let at = |j: usize| -> Vec<f64> {
            match j {
                0 => eps_old.to_vec(),
                j if j == n => eps.to_vec(),
                j => {
                    let s = j as f64 / n as f64;
                    eps_old
                        .iter()
                        .zip(eps)
                        .map(|(a, b)| a + s * (b - a))
                        .collect()
                }
            }
        };
        AlphaSubStep {
            eps_old: at(k),
            eps: at(k + 1),
            rdt: n as f64 / dt,
        }
    }
}

fn volume_mean(m: &PolyMesh, v: &[f64]) -> f64 {
    let mut s = 0.0;
    let mut w = 0.0;
    for c in 0..m.n_cells() {
        s += v[c] * m.cell_volumes[c];
        w += m.cell_volumes[c];
    }
    s / w
}

/// The native fluid for one or two phases behind one type.
pub enum NativeVof {
    /// One phase: the native one-phase PISO (no alpha equation).
    One {
        fluid: Box<NativeFluid>,
        phases: Box<Phases>,
        rho: Vec<f64>,
        mu: Vec<f64>,
    },
    Two(Box<VofSolver>),
}

impl NativeVof {
    /// Build from a setup. One phase: patches of kind `empty` become slip walls, which is
    /// the same thing on a mesh one cell thick.
    pub fn new(setup: &FluidSetup) -> Result<Self> {
        setup.check()?;
        match &setup.phases {
            Phases::Two(_) => Ok(NativeVof::Two(Box::new(VofSolver::new(setup)?))),
            Phases::One(p) => {
                let bcs = setup
                    .bcs
                    .iter()
                    .enumerate()
                    .map(|(i, b)| {
                        if setup.is_empty_patch(i) {
                            FluidBc::Slip
                        } else {
                            b.clone()
                        }
                    })
                    .collect();
                let mut f = NativeFluid::new(setup.mesh.clone(), *p, bcs, setup.ctl)?;
                if let Some(u0) = &setup.u0 {
                    f.set_u(u0);
                }
                let n = setup.mesh.n_cells();
                Ok(NativeVof::One {
                    fluid: Box::new(f),
                    phases: Box::new(setup.phases.clone()),
                    rho: vec![p.rho; n],
                    mu: vec![p.mu(); n],
                })
            }
        }
    }
    fn inner(&self) -> &dyn FluidBackend {
        match self {
            NativeVof::One { fluid, .. } => fluid.as_ref(),
            NativeVof::Two(s) => s.as_ref(),
        }
    }
    fn inner_mut(&mut self) -> &mut dyn FluidBackend {
        match self {
            NativeVof::One { fluid, .. } => fluid.as_mut(),
            NativeVof::Two(s) => s.as_mut(),
        }
    }
}

impl FluidBackend for NativeVof {
    fn mesh(&self) -> &PolyMesh {
        self.inner().mesh()
    }
    fn time(&self) -> f64 {
        self.inner().time()
    }
    fn dt(&self) -> f64 {
        self.inner().dt()
    }
    fn set_dt(&mut self, dt: f64) {
        self.inner_mut().set_dt(dt)
    }
    fn rho(&self) -> f64 {
        self.inner().rho()
    }
    fn mu(&self) -> f64 {
        self.inner().mu()
    }
    fn pre_solve(&mut self, c: &CouplingFields) -> Result<()> {
        self.inner_mut().pre_solve(c)
    }
    fn momentum_predictor(&mut self) -> Result<()> {
        self.inner_mut().momentum_predictor()
    }
    fn pressure_corrector(&mut self) -> Result<()> {
        self.inner_mut().pressure_corrector()
    }
    fn post_solve(&mut self) -> Result<StepReport> {
        self.inner_mut().post_solve()
    }
    fn u(&self) -> &[Vec3] {
        self.inner().u()
    }
    fn p(&self) -> &[f64] {
        self.inner().p()
    }
    fn grad_p(&self) -> &[Vec3] {
        self.inner().grad_p()
    }
    fn div_tau(&self) -> &[Vec3] {
        self.inner().div_tau()
    }
    fn last_report(&self) -> StepReport {
        self.inner().last_report()
    }
    fn set_viscous_stress(&mut self, on: bool) -> bool {
        self.inner_mut().set_viscous_stress(on)
    }
    fn viscous_stress_time(&self) -> std::time::Duration {
        self.inner().viscous_stress_time()
    }
}

impl VofBackend for NativeVof {
    fn phases(&self) -> &Phases {
        match self {
            NativeVof::One { phases, .. } => phases,
            NativeVof::Two(s) => &s.phases,
        }
    }
    fn alpha(&self) -> Option<&[f64]> {
        match self {
            NativeVof::One { .. } => None,
            NativeVof::Two(s) => Some(&s.alpha),
        }
    }
    fn phi(&self) -> &[f64] {
        match self {
            NativeVof::One { fluid, .. } => fluid.phi(),
            NativeVof::Two(s) => &s.phi,
        }
    }
    fn alpha_phi(&self) -> Option<&[f64]> {
        match self {
            NativeVof::One { .. } => None,
            NativeVof::Two(s) => Some(&s.alpha_phi),
        }
    }
    fn alpha_step_phi(&self) -> Option<&[f64]> {
        match self {
            NativeVof::One { .. } => None,
            NativeVof::Two(s) => Some(&s.phi_alpha),
        }
    }
    fn rho_cells(&self) -> &[f64] {
        match self {
            NativeVof::One { rho, .. } => rho,
            NativeVof::Two(s) => &s.rho,
        }
    }
    fn mu_cells(&self) -> &[f64] {
        match self {
            NativeVof::One { mu, .. } => mu,
            NativeVof::Two(s) => &s.mu,
        }
    }
    fn eps(&self) -> &[f64] {
        match self {
            NativeVof::One { fluid, .. } => fluid.eps(),
            NativeVof::Two(s) => &s.eps,
        }
    }
    fn save_state(&self) -> Option<Result<Vec<u8>>> {
        let (two, state) = match self {
            NativeVof::One { fluid, .. } => (false, fluid.save_state()),
            NativeVof::Two(s) => (true, s.save_state()),
        };
        Some(state.and_then(|b| crate::error::encode_state("native fluid", &(two, b))))
    }
    fn move_mesh(&mut self, points: Vec<Vec3>, wall_shift: &[Vec3]) -> Result<()> {
        match self {
            NativeVof::One { fluid, .. } => fluid.move_mesh(points, wall_shift),
            NativeVof::Two(_) => Err(GritError::Backend {
                backend: "native fluid".into(),
                message: super::vof_setup::MESH_FIXED.into(),
            }),
        }
    }
    fn load_state(&mut self, state: &[u8]) -> Result<()> {
        let (two, b): (bool, Vec<u8>) = crate::error::decode_state("native fluid", state)?;
        match self {
            NativeVof::One { fluid, .. } if !two => fluid.load_state(&b),
            NativeVof::Two(s) if two => s.load_state(&b),
            _ => Err(GritError::Backend {
                backend: "native fluid".into(),
                message: format!(
                    "the checkpoint is of a {}-phase fluid, the case has {}",
                    if two { "two" } else { "one" },
                    if two { "one" } else { "two" }
                ),
            }),
        }
    }
}
