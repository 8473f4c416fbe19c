//! LDU matrices on the polyMesh face addressing (OpenFOAM `lduMatrix` layout) and the linear
//! solvers written for grit: PCG with a DIC (or diagonal) preconditioner for the symmetric
//! pressure equation, BiCGStab with a diagonal preconditioner for the momentum components.
//!
//! Row c reads: diag[c] x[c] + Σ_{f: owner(f)=c} upper[f] x[nbr(f)] + Σ_{f: nbr(f)=c} lower[f] x[own(f)] = b[c].
//! Residuals are normalised as in OpenFOAM (`lduMatrix::solverPerformance`):
//! |b - A x|_1 / (|A x - A x̄|_1 + |b - A x̄|_1 + 1e-20), x̄ the mean of x.

#[derive(Clone, Debug)]
pub struct LduMatrix {
    pub diag: Vec<f64>,
    pub upper: Vec<f64>,
    pub lower: Vec<f64>,
}

/// Owner / neighbour lists of the internal faces.
#[derive(Clone, Copy)]
pub struct LduAddr<'a> {
    pub l: &'a [usize],
    pub u: &'a [usize],
}

impl LduMatrix {
    pub fn new(n_cells: usize, n_internal_faces: usize) -> Self {
        LduMatrix {
            diag: vec![0.0; n_cells],
            upper: vec![0.0; n_internal_faces],
            lower: vec![0.0; n_internal_faces],
        }
    }
    /// y = A x
    pub fn amul(&self, a: LduAddr, x: &[f64], y: &mut [f64]) {
        for c in 0..self.diag.len() {
            y[c] = self.diag[c] * x[c];
        }
        for f in 0..self.upper.len() {
            let (o, n) = (a.l[f], a.u[f]);
            y[o] += self.upper[f] * x[n];
            y[n] += self.lower[f] * x[o];
        }
    }
    fn row_sums(&self, a: LduAddr) -> Vec<f64> {
        let mut s = self.diag.clone();
        for f in 0..self.upper.len() {
            s[a.l[f]] += self.upper[f];
            s[a.u[f]] += self.lower[f];
        }
        s
    }
    fn norm_factor(&self, a: LduAddr, x: &[f64], ax: &[f64], b: &[f64]) -> f64 {
        let n = x.len().max(1);
        let xbar = x.iter().sum::<f64>() / n as f64;
        let rs = self.row_sums(a);
        let mut s = 1e-20;
        for c in 0..x.len() {
            let pa = rs[c] * xbar;
            s += (ax[c] - pa).abs() + (b[c] - pa).abs();
        }
        s
    }
}

/// Tolerances of one linear solve (OpenFOAM `tolerance`, `relTol`, `maxIter`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverControls {
    pub tolerance: f64,
    pub rel_tol: f64,
    pub max_iter: usize,
}

impl SolverControls {
    pub const fn new(tolerance: f64, rel_tol: f64, max_iter: usize) -> Self {
        SolverControls {
            tolerance,
            rel_tol,
            max_iter,
        }
    }
}

/// What a linear solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SolveStats {
    pub initial_residual: f64,
    pub final_residual: f64,
    pub iterations: usize,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn converged(res: f64, res0: f64, c: &SolverControls) -> bool {
    res < c.tolerance || (c.rel_tol > 0.0 && res < c.rel_tol * res0)
}

/// Preconditioned conjugate gradients for a symmetric positive definite LDU matrix
/// (`upper == lower`). Uses DIC (OpenFOAM's diagonal incomplete Cholesky) when the faces are
/// in upper-triangular order, otherwise the diagonal.
pub fn pcg(
    m: &LduMatrix,
    a: LduAddr,
    b: &[f64],
    x: &mut [f64],
    ctl: &SolverControls,
    dic: bool,
) -> SolveStats {
    let n = x.len();
    let mut w = vec![0.0; n];
    m.amul(a, x, &mut w);
    let mut r: Vec<f64> = b.iter().zip(&w).map(|(b, w)| b - w).collect();
    let nf = m.norm_factor(a, x, &w, b);
    let res0 = r.iter().map(|v| v.abs()).sum::<f64>() / nf;
    let mut stats = SolveStats {
        initial_residual: res0,
        final_residual: res0,
        iterations: 0,
    };
    if converged(
        res0,
        res0,
        &SolverControls {
            rel_tol: 0.0,
            ..*ctl
        },
    ) {
        return stats;
    }
    // DIC reciprocal diagonal.
    let mut rd = m.diag.clone();
    if dic {
        for f in 0..m.upper.len() {
            rd[a.u[f]] -= m.upper[f] * m.upper[f] / rd[a.l[f]];
        }
    }
    for v in rd.iter_mut() {
        *v = 1.0 / *v;
    }
    let precond = |r: &[f64], w: &mut [f64]| {
        for c in 0..n {
            w[c] = rd[c] * r[c];
        }
        if dic {
            for f in 0..m.upper.len() {
                let (o, nb) = (a.l[f], a.u[f]);
                w[nb] -= rd[nb] * m.upper[f] * w[o];
            }
            for f in (0..m.upper.len()).rev() {
                let (o, nb) = (a.l[f], a.u[f]);
                w[o] -= rd[o] * m.upper[f] * w[nb];
            }
        }
    };
    let mut p = vec![0.0; n];
    let mut q = vec![0.0; n];
    let mut rho_old = 1.0;
    for it in 0..ctl.max_iter {
        precond(&r, &mut w);
        let rho = dot(&r, &w);
        if it == 0 {
            p.copy_from_slice(&w);
        } else {
            let beta = rho / rho_old;
            for c in 0..n {
                p[c] = w[c] + beta * p[c];
            }
        }
        m.amul(a, &p, &mut q);
        let pq = dot(&p, &q);
        if pq == 0.0 || !pq.is_finite() {
            break;
        }
        let alpha = rho / pq;
        for c in 0..n {
            x[c] += alpha * p[c];
            r[c] -= alpha * q[c];
        }
        rho_old = rho;
        stats.iterations = it + 1;
        stats.final_residual = r.iter().map(|v| v.abs()).sum::<f64>() / nf;
        if converged(stats.final_residual, res0, ctl) {
            break;
        }
    }
    stats
}

/// Diagonally preconditioned BiCGStab for a general LDU matrix.
pub fn bicgstab(
    m: &LduMatrix,
    a: LduAddr,
    b: &[f64],
    x: &mut [f64],
    ctl: &SolverControls,
) -> SolveStats {
    let n = x.len();
    let mut t = vec![0.0; n];
    m.amul(a, x, &mut t);
    let mut r: Vec<f64> = b.iter().zip(&t).map(|(b, w)| b - w).collect();
    let nf = m.norm_factor(a, x, &t, b);
    let res0 = r.iter().map(|v| v.abs()).sum::<f64>() / nf;
    let mut stats = SolveStats {
        initial_residual: res0,
        final_residual: res0,
        iterations: 0,
    };
    if converged(
        res0,
        res0,
        &SolverControls {
            rel_tol: 0.0,
            ..*ctl
        },
    ) {
        return stats;
    }
    let rd: Vec<f64> = m.diag.iter().map(|d| 1.0 / d).collect();
    let r0 = r.clone();
    let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
    let mut v = vec![0.0; n];
    let mut p = vec![0.0; n];
    let mut y = vec![0.0; n];
    let mut z = vec![0.0; n];
    let mut s = vec![0.0; n];
    for it in 0..ctl.max_iter {
        let rho_new = dot(&r0, &r);
        if rho_new == 0.0 || !rho_new.is_finite() {
            break;
        }
        let beta = (rho_new / rho) * (alpha / omega);
        for c in 0..n {
            p[c] = r[c] + beta * (p[c] - omega * v[c]);
            y[c] = rd[c] * p[c];
        }
        m.amul(a, &y, &mut v);
        let r0v = dot(&r0, &v);
        if r0v == 0.0 {
            break;
        }
        alpha = rho_new / r0v;
        for c in 0..n {
            s[c] = r[c] - alpha * v[c];
        }
        stats.iterations = it + 1;
        let sres = s.iter().map(|v| v.abs()).sum::<f64>() / nf;
        if converged(sres, res0, ctl) {
            for c in 0..n {
                x[c] += alpha * y[c];
            }
            r.copy_from_slice(&s);
            stats.final_residual = sres;
            break;
        }
        for c in 0..n {
            z[c] = rd[c] * s[c];
        }
        m.amul(a, &z, &mut t);
        let tt = dot(&t, &t);
        omega = if tt > 0.0 { dot(&t, &s) / tt } else { 0.0 };
        for c in 0..n {
            x[c] += alpha * y[c] + omega * z[c];
            r[c] = s[c] - omega * t[c];
        }
        rho = rho_new;
        stats.final_residual = r.iter().map(|v| v.abs()).sum::<f64>() / nf;
        if converged(stats.final_residual, res0, ctl) || omega == 0.0 {
            break;
        }
    }
    stats
}

#[cfg(test)]
mod tests {
    use super::*;
    /// 1-D Laplacian with Dirichlet ends: PCG (DIC and diagonal) and BiCGStab reach the
    /// exact solution of the tridiagonal system.
    #[test]
    fn solvers_reach_exact_tridiagonal_solution() {
        let n = 50;
        let l: Vec<usize> = (0..n - 1).collect();
        let u: Vec<usize> = (1..n).collect();
        let mut m = LduMatrix::new(n, n - 1);
        for f in 0..n - 1 {
            m.upper[f] = -1.0;
            m.lower[f] = -1.0;
            m.diag[f] += 1.0;
            m.diag[f + 1] += 1.0;
        }
        m.diag[0] += 2.0;
        m.diag[n - 1] += 2.0;
        let mut b = vec![0.0; n];
        b[0] = 2.0 * 1.0; // x(0-) = 1
        b[n - 1] = 2.0 * 3.0; // x(L+) = 3
        let exact: Vec<f64> = (0..n)
            .map(|i| 1.0 + 2.0 * (i as f64 + 0.5) / n as f64)
            .collect();
        let a = LduAddr { l: &l, u: &u };
        let ctl = SolverControls::new(1e-14, 0.0, 1000);
        for dic in [true, false] {
            let mut x = vec![0.0; n];
            let s = pcg(&m, a, &b, &mut x, &ctl, dic);
            assert!(s.final_residual < 1e-14);
            for i in 0..n {
                assert!(
                    (x[i] - exact[i]).abs() < 1e-10,
                    "dic {dic} i {i} {} {}",
                    x[i],
                    exact[i]
                );
            }
        }
        let mut x = vec![0.0; n];
        bicgstab(&m, a, &b, &mut x, &ctl);
        for i in 0..n {
            assert!((x[i] - exact[i]).abs() < 1e-9);
        }
    }
}
