//! The momentum equation as a matrix, shared by the one-phase PISO (src/fluid/piso.rs) and
//! the VOF (src/fluid/vof.rs), as OpenFOAM's fvVectorMatrix: one LDU matrix for the three
//! components, the source, and per boundary face an implicit (diagonal) and an explicit
//! (source) coefficient per component. A and H are OpenFOAM's `UEqn.A()` (the component
//! average of the diagonal, cmptAv) and `UEqn.H()`.
use super::fvc::{self, Tensor};
use super::matrix::{bicgstab, LduAddr, LduMatrix, SolveStats, SolverControls};
use super::piso::Convection;
use crate::mesh::PolyMesh;
use crate::vec3::{add, axpy, scale, sub, Vec3, ZERO};

/// A boundary face's velocity condition in the momentum matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum VelocityPatch {
    /// U_b given (inlets, walls, moving walls).
    FixedValue,
    /// U_b = U_c (outlets).
    ZeroGradient,
    /// Zero normal velocity and zero shear (OpenFOAM's slip).
    Slip,
    /// Zero-gradient where fluid leaves, the normal component zero-gradient and the
    /// tangential zero where it enters (OpenFOAM's pressureInletOutletVelocity, a
    /// directionMixed condition with valueFraction (φ < 0) (I - n n)).
    PressureInletOutlet,
    /// No face (empty patches).
    Empty,
}

/// The terms of Eq. 3.11 (3.36 for two phases) in model A's form,
/// ddt(ερ, U) + div(ρφ, U) - laplacian(εμ, U) - div(εμ dev2(∇Uᵀ)) + Sp(K_sl, U)
/// == K_sl U_s + f_explicit, with ρ and μ as cell fields. Boundary arrays are per boundary
/// face.
pub(crate) struct MomentumTerms<'a> {
    /// ρφ relative to the mesh on every face.
    pub mass_flux: &'a [f64],
    /// εμ per cell and boundary face.
    pub eps_mu: &'a [f64],
    pub eps_mu_b: &'a [f64],
    pub patch: &'a [VelocityPatch],
    pub u: &'a [Vec3],
    pub u_b: &'a [Vec3],
    /// ∇U of the cells (for linearUpwind, the non-orthogonal correction and dev2) and its
    /// boundary values (dev2).
    pub grad_u: &'a [Tensor],
    pub grad_u_b: &'a [Tensor],
    pub convection: Convection,
    pub non_orthogonal: bool,
    /// ddt(ερ, U): the coefficients ερV/Δt of U and ε₀ρ₀V₀/Δt of U_old per cell.
    pub ddt: &'a [f64],
    pub ddt_old: &'a [f64],
    pub u_old: &'a [Vec3],
    pub ksl: &'a [f64],
    pub u_s: &'a [Vec3],
    pub f_explicit: &'a [Vec3],
}

/// Eq. 3.36's a_c U = H(U) + ... in matrix form.
pub(crate) struct MomentumEqn {
    pub m: LduMatrix,
    pub source: Vec<Vec3>,
    /// Per boundary face: implicit coefficient per component (added to the diagonal).
    pub int_coeffs: Vec<Vec3>,
    /// Per boundary face: explicit coefficient per component (added to the source).
    pub bnd_coeffs: Vec<Vec3>,
}

impl MomentumEqn {
    /// All coefficients zero on `mesh`.
    pub fn new(mesh: &PolyMesh) -> Self {
        let (nc, nb) = (mesh.n_cells(), mesh.n_boundary_faces());
        MomentumEqn {
            m: LduMatrix::new(nc, mesh.n_internal_faces()),
            source: vec![ZERO; nc],
            int_coeffs: vec![ZERO; nb],
            bnd_coeffs: vec![ZERO; nb],
        }
    }

    /// The momentum matrix of `t`'s terms.
    pub fn assemble(m: &PolyMesh, t: &MomentumTerms) -> Self {
        let nif = m.n_internal_faces();
        let mut eq = MomentumEqn::new(m);
        let conv = t.convection;
        let live = |b: usize| t.patch[b] != VelocityPatch::Empty;
        let wcs = conv.weights(m, t.mass_flux, t.u, t.u_b, live);
        for f in 0..nif {
            let (o, n) = (m.owner[f], m.neighbour[f]);
            let w = m.weights[f];
            let phi = t.mass_flux[f];
            let wc = wcs[f];
            eq.m.diag[o] += phi * wc;
            eq.m.upper[f] += phi * (1.0 - wc);
            eq.m.lower[f] -= phi * wc;
            eq.m.diag[n] -= phi * (1.0 - wc);
            conv.add_correction(m, f, phi, t.grad_u, &mut eq.source);
            let gamma = w * t.eps_mu[o] + (1.0 - w) * t.eps_mu[n];
            let c = gamma * m.mag_sf[f] * m.delta_coeffs[f];
            eq.m.diag[o] += c;
            eq.m.diag[n] += c;
            eq.m.upper[f] -= c;
            eq.m.lower[f] -= c;
            if t.non_orthogonal {
                let k = m.non_orth_corr[f];
                let mut corr = ZERO;
                for i in 0..3 {
                    let gf = add(scale(t.grad_u[o][i], w), scale(t.grad_u[n][i], 1.0 - w));
                    axpy(&mut corr, k[i], gf);
                }
                let corr = scale(corr, gamma * m.mag_sf[f]);
                eq.source[o] = add(eq.source[o], corr);
                eq.source[n] = sub(eq.source[n], corr);
            }
        }
        for b in 0..t.patch.len() {
            let f = nif + b;
            let cb = t.eps_mu_b[b] * m.mag_sf[f] * m.delta_coeffs[f];
            let phi = t.mass_flux[f];
            match t.patch[b] {
                VelocityPatch::Empty => {}
                VelocityPatch::FixedValue => {
                    let ub = t.u_b[b];
                    eq.int_coeffs[b] = [cb; 3];
                    eq.bnd_coeffs[b] = sub(scale(ub, cb), scale(ub, phi));
                }
                VelocityPatch::ZeroGradient => eq.int_coeffs[b] = [phi; 3],
                VelocityPatch::PressureInletOutlet => {
                    // directionMixed's coefficients: the diagonal d_i = √|vf_ii| implicit,
                    // the rest through the face value U_b (transformFvPatchField).
                    let nrm = scale(m.face_areas[f], 1.0 / m.mag_sf[f]);
                    let (uc, ub) = (t.u[m.owner[f]], t.u_b[b]);
                    for i in 0..3 {
                        let d = if phi < 0.0 {
                            (1.0 - nrm[i] * nrm[i]).abs().sqrt()
                        } else {
                            0.0
                        };
                        eq.int_coeffs[b][i] = phi * (1.0 - d) + cb * d;
                        eq.bnd_coeffs[b][i] =
                            -phi * (ub[i] - (1.0 - d) * uc[i]) + cb * ((ub[i] - uc[i]) + d * uc[i]);
                    }
                }
                VelocityPatch::Slip => {
                    let nrm = scale(m.face_areas[f], 1.0 / m.mag_sf[f]);
                    let uc = t.u[m.owner[f]];
                    for i in 0..3 {
                        eq.int_coeffs[b][i] = cb * nrm[i] * nrm[i];
                        let off: f64 = (0..3).filter(|&j| j != i).map(|j| nrm[j] * uc[j]).sum();
                        eq.bnd_coeffs[b][i] = -cb * nrm[i] * off;
                    }
                }
            }
        }
        // -div(εμ dev2(∇Uᵀ)) on the left: its integral goes to the source.
        let d = fvc::div_dev2_grad_t(m, t.grad_u, t.grad_u_b, t.eps_mu, t.eps_mu_b, live);
        for c in 0..m.n_cells() {
            let v = m.cell_volumes[c];
            eq.source[c] = add(eq.source[c], d[c]);
            eq.m.diag[c] += t.ddt[c];
            axpy(&mut eq.source[c], t.ddt_old[c], t.u_old[c]);
            // Implicit drag Sp(K_sl) and its explicit partner K_sl U_s + f_explicit.
            eq.m.diag[c] += t.ksl[c] * v;
            axpy(&mut eq.source[c], t.ksl[c] * v, t.u_s[c]);
            axpy(&mut eq.source[c], v, t.f_explicit[c]);
        }
        eq
    }

    /// The diagonal of component `i` with the boundary faces' implicit coefficients.
    pub fn component_diag(&self, mesh: &PolyMesh, i: usize) -> Vec<f64> {
        let nif = mesh.n_internal_faces();
        let mut d = self.m.diag.clone();
        for b in 0..self.int_coeffs.len() {
            d[mesh.owner[nif + b]] += self.int_coeffs[b][i];
        }
        d
    }

    /// A (component average, OpenFOAM cmptAv) and H of the matrix at velocity `u`.
    pub fn a_and_h(&self, mesh: &PolyMesh, u: &[Vec3]) -> (Vec<f64>, Vec<Vec3>) {
        let nc = mesh.n_cells();
        let nif = mesh.n_internal_faces();
        let diags: Vec<Vec<f64>> = (0..3).map(|i| self.component_diag(mesh, i)).collect();
        let a: Vec<f64> = (0..nc)
            .map(|c| (diags[0][c] + diags[1][c] + diags[2][c]) / 3.0)
            .collect();
        let mut h = self.source.clone();
        for b in 0..self.bnd_coeffs.len() {
            let c = mesh.owner[nif + b];
            h[c] = add(h[c], self.bnd_coeffs[b]);
        }
        for f in 0..nif {
            let (o, n) = (mesh.owner[f], mesh.neighbour[f]);
            axpy(&mut h[o], -self.m.upper[f], u[n]);
            axpy(&mut h[n], -self.m.lower[f], u[o]);
        }
        for c in 0..nc {
            for i in 0..3 {
                h[c][i] -= (diags[i][c] - a[c]) * u[c][i];
            }
        }
        (a, h)
    }

    /// Solve `UEqn == extra` component by component from `u` (the momentum predictor);
    /// `extra[c]` is the cell's added source, already times its volume. Returns the new
    /// velocity and the worst residuals and iteration count of the three solves.
    pub fn solve(
        &self,
        mesh: &PolyMesh,
        u: &[Vec3],
        extra: &[Vec3],
        ctl: &SolverControls,
    ) -> (Vec<Vec3>, SolveStats) {
        let nif = mesh.n_internal_faces();
        let addr = LduAddr {
            l: &mesh.owner[..nif],
            u: &mesh.neighbour,
        };
        let mut worst = SolveStats::default();
        let mut unew = u.to_vec();
        for i in 0..3 {
            let mut mat = self.m.clone();
            mat.diag = self.component_diag(mesh, i);
            let mut b: Vec<f64> = (0..mesh.n_cells())
                .map(|c| self.source[c][i] + extra[c][i])
                .collect();
            for bf in 0..self.bnd_coeffs.len() {
                b[mesh.owner[nif + bf]] += self.bnd_coeffs[bf][i];
            }
            let mut x: Vec<f64> = u.iter().map(|u| u[i]).collect();
            let s = bicgstab(&mat, addr, &b, &mut x, ctl);
            worst.initial_residual = worst.initial_residual.max(s.initial_residual);
            worst.final_residual = worst.final_residual.max(s.final_residual);
            worst.iterations = worst.iterations.max(s.iterations);
            for (un, xc) in unew.iter_mut().zip(&x) {
                un[i] = *xc;
            }
        }
        (unew, worst)
    }
}
