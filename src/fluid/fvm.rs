//! The momentum equation as a matrix, shared by the one-phase PISO (src/fluid/piso.rs) and
//! the VOF (src/fluid/vof.rs), as OpenFOAM's fvVectorMatrix: one LDU matrix for the three
//! components, the source, and per boundary face an implicit (diagonal) and an explicit
//! (source) coefficient per component. A and H are OpenFOAM's `UEqn.A()` (the component
//! average of the diagonal, cmptAv) and `UEqn.H()`.
use super::matrix::{bicgstab, LduAddr, LduMatrix, SolveStats, SolverControls};
use crate::mesh::PolyMesh;
use crate::vec3::{add, axpy, Vec3, ZERO};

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
