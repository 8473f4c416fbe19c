//! One pressure corrector of the PISO loop (OpenFOAM's pEqn.H with model A's ε), shared by
//! the one-phase solver (src/fluid/piso.rs) and the VOF (src/fluid/vof.rs):
//! HbyA from the momentum matrix, the face flux φHbyA with ddtCorr and the gravity and
//! surface-tension flux φ_g (two phases), the pressure equation
//! ∇·(D_p ∇p_rgh) = ∇·φHbyA + V ∂ε/∂t (Eqs. 3.14 and 3.39, D_p = ε² rAU, [`eps_step`]),
//! φ = φHbyA - pEqn.flux() and the cell velocity.
use super::backend::StepReport;
use super::eps_step;
use super::fvc;
use super::fvm::MomentumEqn;
use super::matrix::{pcg, LduAddr, LduMatrix, SolveStats};
use super::piso::PisoControls;
use crate::mesh::PolyMesh;
use crate::vec3::*;

const SMALL: f64 = 1e-15;

/// What a boundary face imposes on the pressure equation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PatchPressure {
    /// p_rgh fixed (outlets): the flux follows from the pressure.
    FixedValue,
    /// The flux fixed by the face's velocity, φ_b = ε_c U_b·S (inlets, walls, slip walls).
    FixedFlux,
    /// p_rgh fixed where the velocity is inflow-outflow (FluidBc::Open, OpenFOAM's
    /// directionMixed pressureInletOutletVelocity): as FixedValue, but U counts as fixed for
    /// ddtCorr (none on these faces) while HbyA is the cell's (the field is assignable).
    Open,
    /// No flux and no face (empty patches of 1-D and 2-D meshes).
    Empty,
}

/// The normal gradient of p_rgh on fixed-flux faces, which the pressure equation does not see
/// (only the flux enters it) but the cell gradients do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FluxPressure {
    /// OpenFOAM's fixedFluxPressure: HbyA on the face is the face's velocity (constrainHbyA),
    /// so the gradient carries φ_g only (interFoam's walls and inlets).
    Constrained,
    /// OpenFOAM's fixedFluxExtrapolatedPressure: HbyA extrapolated from the cell, so that the
    /// gradient balances the cell's momentum equation (Darcy flow through a bed at its inlet).
    Extrapolated,
}

/// The cell velocity after the flux correction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellVelocity {
    /// ε U = reconstruct(φ) in every cell ([`eps_step::velocity`]).
    FromFluxes,
    /// interFoam's HbyA + rAU ε reconstruct((φ_g - pflux) / D_p), the fluxes' velocity near
    /// π steps ([`eps_step::velocity_near_steps`]).
    InterFoam,
}

/// How a solver closes its fixed-flux faces and recovers its cell velocity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Coupling {
    pub flux_pressure: FluxPressure,
    pub velocity: CellVelocity,
    /// ddtCorr also on the fixed-pressure faces, as OpenFOAM's on every patch whose U is
    /// not fixed (false: internal faces only). With the velocity from the fluxes it drives
    /// the outlet's flux back toward the old step's against the reconstructed cell velocity:
    /// measured 10 % of U in `grit validate vof`'s one-phase box and the inlet duct's core
    /// 2.2 % from plug flow instead of 0.7 %.
    pub outlet_ddt_corr: bool,
}

impl Coupling {
    /// The one-phase solver's: model A's Darcy flow through a bed at its inlet and its ε steps.
    pub const MODEL_A: Coupling = Coupling {
        flux_pressure: FluxPressure::Extrapolated,
        velocity: CellVelocity::FromFluxes,
        outlet_ddt_corr: false,
    };
    /// The two-phase solver's: interFoam's.
    pub const INTERFOAM: Coupling = Coupling {
        flux_pressure: FluxPressure::Constrained,
        velocity: CellVelocity::InterFoam,
        outlet_ddt_corr: true,
    };
}

/// The fields one corrector reads. Boundary arrays are per boundary face.
pub(crate) struct Inputs<'a> {
    pub mesh: &'a PolyMesh,
    pub eq: &'a MomentumEqn,
    pub ctl: &'a PisoControls,
    pub patch: &'a [PatchPressure],
    pub coupling: Coupling,
    /// The step's last corrector: its last pressure solve uses `ctl.p_final_solver`.
    pub final_corrector: bool,
    pub u: &'a [Vec3],
    pub u_b: &'a [Vec3],
    pub u_old: &'a [Vec3],
    pub u_b_old: &'a [Vec3],
    pub phi_old: &'a [f64],
    pub eps: &'a [f64],
    pub eps_old: &'a [f64],
    pub ksl: &'a [f64],
    /// ρ per cell and boundary face (ddtCorr's ρ rAU).
    pub rho: &'a [f64],
    pub rho_b: &'a [f64],
    /// φ_g / (D_p |S|) per face: f_σ - g·x_f snGrad ρ (None: one phase, ρ uniform).
    pub g_flux: Option<&'a [f64]>,
    /// p_rgh on fixed-value and open faces.
    pub p_fixed: &'a [f64],
}

/// What one corrector gives back.
pub struct Corrected {
    pub phi: Vec<f64>,
    pub u: Vec<Vec3>,
    pub p_rgh: Vec<f64>,
    pub p_rgh_b: Vec<f64>,
    /// Normal gradient of p_rgh on fixed-flux faces.
    pub p_grad_b: Vec<f64>,
    /// HbyA and rAU of the cells, π and rAU₀ ([`eps_step::porous_factor`]).
    pub hbya: Vec<Vec3>,
    pub rau: Vec<f64>,
    pub pi: Vec<f64>,
    pub rau0: Vec<f64>,
    /// The first and last pressure solves and the iterations of all.
    pub first: SolveStats,
    pub last: SolveStats,
    pub iterations: usize,
}

impl Corrected {
    /// Its pressure solves into a step's report; `corr` counts the step's correctors.
    pub fn add_to(&self, report: &mut StepReport, corr: usize) {
        if corr == 0 {
            report.p_solve_first = self.first;
        }
        report.p_solve_last = self.last;
        report.p_iterations += self.iterations;
    }
}

/// Boundary values of p_rgh: fixed, or the cell's plus the normal gradient over δ.
pub fn p_boundary(
    m: &PolyMesh,
    patch: &[PatchPressure],
    p_fixed: &[f64],
    grad: &[f64],
    p: &[f64],
) -> Vec<f64> {
    let nif = m.n_internal_faces();
    (0..patch.len())
        .map(|b| match patch[b] {
            PatchPressure::FixedValue | PatchPressure::Open => p_fixed[b],
            PatchPressure::FixedFlux => p[m.owner[nif + b]] + grad[b] / m.delta_coeffs[nif + b],
            PatchPressure::Empty => 0.0,
        })
        .collect()
}

/// One pressure corrector from `p_rgh` (cells) and `p_rgh_b` (boundary faces, as the last
/// corrector left them: the first non-orthogonal correction's gradient reads them).
pub(crate) fn correct(inp: &Inputs, p_rgh: &[f64], p_rgh_b: &[f64]) -> Corrected {
    let m = inp.mesh;
    let (nc, nif, nb, nf) = (
        m.n_cells(),
        m.n_internal_faces(),
        m.n_boundary_faces(),
        m.n_faces(),
    );
    let live = |b: usize| inp.patch[b] != PatchPressure::Empty;
    let dt = inp.ctl.dt;
    let (a, h) = inp.eq.a_and_h(m, inp.u);
    let rau: Vec<f64> = (0..nc).map(|c| m.cell_volumes[c] / a[c]).collect();
    let hbya: Vec<Vec3> = (0..nc).map(|c| scale(h[c], 1.0 / a[c])).collect();
    let (mut pi, mut rau0) = (vec![0.0; nc], vec![0.0; nc]);
    for c in 0..nc {
        (pi[c], rau0[c]) = eps_step::porous_factor(inp.eps[c], inp.ksl[c], m.cell_volumes[c], a[c]);
    }
    let faces = eps_step::Faces {
        mesh: m,
        pi: &pi,
        rau0: &rau0,
    };
    let dp: Vec<f64> = (0..nf).map(|f| faces.diffusivity(f)).collect();
    // The share of each cell's velocity taken from the fluxes; ddtCorr acts on the rest.
    let share = match inp.coupling.velocity {
        CellVelocity::FromFluxes => vec![1.0; nc],
        CellVelocity::InterFoam => eps_step::flux_velocity_share(&faces),
    };
    let rho_rau: Vec<f64> = (0..nc).map(|c| inp.rho[c] * rau[c]).collect();
    let interp = |v: &[f64], f: usize| {
        let w = m.weights[f];
        w * v[m.owner[f]] + (1.0 - w) * v[m.neighbour[f]]
    };
    // φHbyA and φ_g; the fixed flux on fixed-flux faces.
    let mut phi_hbya = vec![0.0; nf];
    let mut phig = vec![0.0; nf];
    let mut phi_fixed = vec![0.0; nb];
    for f in 0..nf {
        let b = f.checked_sub(nif);
        if b.is_some_and(|b| !live(b)) {
            continue;
        }
        let s = m.face_areas[f];
        let epsf = if f < nif {
            interp(inp.eps, f)
        } else {
            inp.eps[m.owner[f]]
        };
        let fixed_flux = b.is_some_and(|b| inp.patch[b] == PatchPressure::FixedFlux);
        let mut ph = match b {
            None => {
                let (o, n) = (m.owner[f], m.neighbour[f]);
                let wq = faces.flux_weight(f);
                dot(
                    add(
                        scale(hbya[o], wq * inp.eps[o]),
                        scale(hbya[n], (1.0 - wq) * inp.eps[n]),
                    ),
                    s,
                )
            }
            Some(b) => {
                let c = m.owner[f];
                if fixed_flux {
                    phi_fixed[b] = epsf * dot(inp.u_b[b], s);
                }
                let hb = match (fixed_flux, inp.coupling.flux_pressure) {
                    (true, FluxPressure::Constrained) => inp.u_b[b],
                    _ => hbya[c],
                };
                epsf * dot(hb, s)
            }
        };
        let open = b.is_some_and(|b| inp.patch[b] == PatchPressure::Open);
        if inp.ctl.ddt_corr && !fixed_flux && !open && (b.is_none() || inp.coupling.outlet_ddt_corr)
        {
            let (eu0, rr) = match b {
                None => {
                    let w = m.weights[f];
                    let (o, n) = (m.owner[f], m.neighbour[f]);
                    (
                        add(
                            scale(inp.u_old[o], w * inp.eps_old[o]),
                            scale(inp.u_old[n], (1.0 - w) * inp.eps_old[n]),
                        ),
                        interp(&rho_rau, f),
                    )
                }
                Some(b) => {
                    let c = m.owner[f];
                    (scale(inp.u_b_old[b], inp.eps_old[c]), inp.rho_b[b] * rau[c])
                }
            };
            let dphi = inp.phi_old[f] - dot(eu0, s);
            let coeff = 1.0 - (dphi.abs() / (inp.phi_old[f].abs() + SMALL)).min(1.0);
            // Where the cell velocity is the fluxes' own, φ_old - flux(ε_old U_old) is the
            // part of the old flux the cells cannot carry: fed back each step it grows
            // (measured: a swirl of 0.08 m/s from round-off, ×1.5 per step, on the mini
            // O-grid with a 0.0139 m/s inflow). ddtCorr acts on interFoam's velocity only.
            let keep = 1.0
                - match b {
                    None => share[m.owner[f]].max(share[m.neighbour[f]]),
                    Some(_) => share[m.owner[f]],
                };
            ph += keep * epsf * rr * coeff * dphi / dt;
        }
        if let Some(g) = inp.g_flux {
            phig[f] = dp[f] * g[f] * m.mag_sf[f];
        }
        phi_hbya[f] = ph + phig[f];
    }
    // The gradient that closes each fixed-flux face's flux.
    let mut p_grad_b = vec![0.0; nb];
    for b in 0..nb {
        let f = nif + b;
        if inp.patch[b] == PatchPressure::FixedFlux {
            let k = dp[f] * m.mag_sf[f];
            p_grad_b[b] = if k > 0.0 {
                (phi_hbya[f] - phi_fixed[b]) / k
            } else {
                0.0
            };
        }
    }
    // Eq. 3.39: the Laplacian of D_p, the divergence of φHbyA and V ∂ε/∂t.
    let mut pm = LduMatrix::new(nc, nif);
    for f in 0..nif {
        let c = dp[f] * m.mag_sf[f] * m.delta_coeffs[f];
        pm.diag[m.owner[f]] += c;
        pm.diag[m.neighbour[f]] += c;
        pm.upper[f] = -c;
        pm.lower[f] = -c;
    }
    let mut src0: Vec<f64> = (0..nc)
        .map(|c| -m.cell_volumes[c] * (inp.eps[c] - inp.eps_old[c]) / dt)
        .collect();
    for f in 0..nf {
        src0[m.owner[f]] -= phi_hbya[f];
        if f < nif {
            src0[m.neighbour[f]] += phi_hbya[f];
        }
    }
    for b in 0..nb {
        let f = nif + b;
        let c = m.owner[f];
        match inp.patch[b] {
            PatchPressure::FixedValue | PatchPressure::Open => {
                let cb = dp[f] * m.mag_sf[f] * m.delta_coeffs[f];
                pm.diag[c] += cb;
                src0[c] += cb * inp.p_fixed[b];
            }
            PatchPressure::FixedFlux => src0[c] += dp[f] * m.mag_sf[f] * p_grad_b[b],
            PatchPressure::Empty => {}
        }
    }
    let addr = LduAddr {
        l: &m.owner[..nif],
        u: &m.neighbour,
    };
    let mut p = p_rgh.to_vec();
    let mut pb = p_rgh_b.to_vec();
    let mut corr_flux = vec![0.0; nif];
    let (mut first, mut last, mut iterations) = (None, SolveStats::default(), 0);
    for non_orth in 0..=inp.ctl.n_non_orth {
        let mut src = src0.clone();
        if inp.ctl.n_non_orth > 0 {
            let g = fvc::grad(m, &p, &pb, live);
            for f in 0..nif {
                let w = m.weights[f];
                let gf = add(scale(g[m.owner[f]], w), scale(g[m.neighbour[f]], 1.0 - w));
                let cf = dp[f] * m.mag_sf[f] * dot(m.non_orth_corr[f], gf);
                corr_flux[f] = cf;
                src[m.owner[f]] += cf;
                src[m.neighbour[f]] -= cf;
            }
        }
        let s = pcg(
            &pm,
            addr,
            &src,
            &mut p,
            if inp.final_corrector && non_orth == inp.ctl.n_non_orth {
                &inp.ctl.p_final_solver
            } else {
                &inp.ctl.p_solver
            },
            m.upper_triangular,
        );
        first.get_or_insert(s);
        last = s;
        iterations += s.iterations;
        pb = p_boundary(m, inp.patch, inp.p_fixed, &p_grad_b, &p);
    }
    // pEqn.flux() and φ.
    let mut pflux = vec![0.0; nf];
    for f in 0..nif {
        let (o, n) = (m.owner[f], m.neighbour[f]);
        pflux[f] = dp[f] * m.mag_sf[f] * m.delta_coeffs[f] * (p[n] - p[o]) + corr_flux[f];
    }
    for b in 0..nb {
        let f = nif + b;
        pflux[f] = match inp.patch[b] {
            PatchPressure::FixedValue | PatchPressure::Open => {
                dp[f] * m.mag_sf[f] * m.delta_coeffs[f] * (pb[b] - p[m.owner[f]])
            }
            PatchPressure::FixedFlux => dp[f] * m.mag_sf[f] * p_grad_b[b],
            PatchPressure::Empty => 0.0,
        };
    }
    let phi: Vec<f64> = (0..nf).map(|f| phi_hbya[f] - pflux[f]).collect();
    let u = match inp.coupling.velocity {
        CellVelocity::FromFluxes => eps_step::velocity(m, inp.eps, &phi, live),
        CellVelocity::InterFoam => {
            let corr_face: Vec<f64> = (0..nf)
                .map(|f| {
                    if dp[f] > 0.0 {
                        (phig[f] - pflux[f]) / dp[f]
                    } else {
                        0.0
                    }
                })
                .collect();
            let rec = fvc::reconstruct(m, &corr_face, live);
            let foam = (0..nc)
                .map(|c| add(hbya[c], scale(rec[c], rau[c] * inp.eps[c])))
                .collect();
            eps_step::velocity_near_steps(m, &share, inp.eps, &phi, foam, live)
        }
    };
    Corrected {
        phi,
        u,
        p_rgh: p,
        p_rgh_b: pb,
        p_grad_b,
        hbya,
        rau,
        pi,
        rau0,
        first: first.unwrap_or_default(),
        last,
        iterations,
    }
}
