//! Finite-volume calculus shared by the native fluid solvers (OpenFOAM's fvc namespace).
use crate::mesh::PolyMesh;
use crate::vec3::*;

const SMALL: f64 = 1e-15;

pub type Tensor = [Vec3; 3];

fn det3(m: &Tensor) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// OpenFOAM's inv(tensor): cofactor transpose over the determinant.
fn inv3(m: &Tensor) -> Tensor {
    let d = det3(m);
    let c = |a: usize, b: usize, cc: usize, dd: usize| m[a][b] * m[cc][dd] - m[a][dd] * m[cc][b];
    [
        [c(1, 1, 2, 2) / d, -c(0, 1, 2, 2) / d, c(0, 1, 1, 2) / d],
        [-c(1, 0, 2, 2) / d, c(0, 0, 2, 2) / d, -c(0, 0, 1, 2) / d],
        [c(1, 0, 2, 1) / d, -c(0, 0, 2, 1) / d, c(0, 0, 1, 1) / d],
    ]
}

/// OpenFOAM's fvc::reconstruct of a face field `ssf` (a flux-like value per face): per cell
/// (Σ_f S_f S_f / |S_f|)⁻¹ Σ_f S_f ssf_f / |S_f|, over internal faces and the boundary faces
/// for which `live(b)` (b counted from the first boundary face; empty patches are not).
pub fn reconstruct(m: &PolyMesh, ssf: &[f64], live: impl Fn(usize) -> bool) -> Vec<Vec3> {
    let nc = m.n_cells();
    let nif = m.n_internal_faces();
    let mut t = vec![[ZERO; 3]; nc];
    let mut v = vec![ZERO; nc];
    let mut add_face = |c: usize, f: usize| {
        let s = m.face_areas[f];
        let ms = m.mag_sf[f];
        for i in 0..3 {
            for j in 0..3 {
                t[c][i][j] += s[i] * s[j] / ms;
            }
        }
        axpy(&mut v[c], ssf[f] / ms, s);
    };
    for f in 0..nif {
        add_face(m.owner[f], f);
        add_face(m.neighbour[f], f);
    }
    for b in 0..m.n_boundary_faces() {
        if live(b) {
            add_face(m.owner[nif + b], nif + b);
        }
    }
    // OpenFOAM's inv(tensorField): components missing in the first cell (2-D) are
    // regularised with 1 and removed again.
    let t0 = t[0];
    let scale0: f64 = t0.iter().flat_map(|r| r.iter()).map(|x| x * x).sum();
    let remove: [bool; 3] = [0, 1, 2].map(|i| t0[i][i] * t0[i][i] / scale0 < SMALL);
    (0..nc)
        .map(|c| {
            let mut tc = t[c];
            for i in 0..3 {
                if remove[i] {
                    tc[i][i] += 1.0;
                }
            }
            let mut ti = inv3(&tc);
            for i in 0..3 {
                if remove[i] {
                    ti[i][i] -= 1.0;
                }
            }
            [dot(ti[0], v[c]), dot(ti[1], v[c]), dot(ti[2], v[c])]
        })
        .collect()
}

/// Gauss linear gradient of a cell field `v` with boundary values `vb` (per boundary face;
/// those with `live(b)` false, empty patches, are skipped).
pub fn grad(m: &PolyMesh, v: &[f64], vb: &[f64], live: impl Fn(usize) -> bool) -> Vec<Vec3> {
    grad_of_faces(
        m,
        |f| {
            let w = m.weights[f];
            w * v[m.owner[f]] + (1.0 - w) * v[m.neighbour[f]]
        },
        vb,
        live,
    )
}

/// Gauss gradient from the face values `face(f)` of the internal faces and `vb` of the
/// boundary faces with `live(b)`.
pub fn grad_of_faces(
    m: &PolyMesh,
    face: impl Fn(usize) -> f64,
    vb: &[f64],
    live: impl Fn(usize) -> bool,
) -> Vec<Vec3> {
    let nif = m.n_internal_faces();
    let mut g = vec![ZERO; m.n_cells()];
    for f in 0..nif {
        let vf = face(f);
        axpy(&mut g[m.owner[f]], vf, m.face_areas[f]);
        axpy(&mut g[m.neighbour[f]], -vf, m.face_areas[f]);
    }
    for (b, &x) in vb.iter().enumerate() {
        if live(b) {
            axpy(&mut g[m.owner[nif + b]], x, m.face_areas[nif + b]);
        }
    }
    for c in 0..m.n_cells() {
        g[c] = scale(g[c], 1.0 / m.cell_volumes[c]);
    }
    g
}

/// Thesis Eq. 6.3's Courant number C = |U| Δt / Δx_cfd with Δx_cfd = V^(1/3): its mean and its
/// largest value over the cells.
pub fn courant(m: &PolyMesh, u: &[Vec3], dt: f64) -> (f64, f64) {
    let (mut max, mut sum) = (0.0f64, 0.0);
    for c in 0..m.n_cells() {
        let co = norm(u[c]) * dt / m.cell_length(c);
        max = max.max(co);
        sum += co;
    }
    (sum / m.n_cells() as f64, max)
}

/// OpenFOAM's fvc::surfaceIntegrate: per cell, the sum of the face field over its faces
/// (outward: + on the owner, - on the neighbour; boundary faces with `live(b)`) over its volume.
pub fn surface_integrate(m: &PolyMesh, ssf: &[f64], live: impl Fn(usize) -> bool) -> Vec<f64> {
    let nif = m.n_internal_faces();
    let mut sum = vec![0.0; m.n_cells()];
    for f in 0..m.n_faces() {
        if f < nif {
            sum[m.owner[f]] += ssf[f];
            sum[m.neighbour[f]] -= ssf[f];
        } else if live(f - nif) {
            sum[m.owner[f]] += ssf[f];
        }
    }
    for (s, v) in sum.iter_mut().zip(&m.cell_volumes) {
        *s /= v;
    }
    sum
}

/// OpenFOAM's flux Courant number, max over cells of 0.5 Σ_f |φ_f| Δt / V (boundary faces
/// with `live(b)`).
pub fn flux_courant(m: &PolyMesh, phi: &[f64], dt: f64, live: impl Fn(usize) -> bool) -> f64 {
    flux_courant_in(m, phi, dt, live, |_| true)
}

/// [`flux_courant`] over the cells `c` with `keep(c)` (0 if none).
pub fn flux_courant_in(
    m: &PolyMesh,
    phi: &[f64],
    dt: f64,
    live: impl Fn(usize) -> bool,
    keep: impl Fn(usize) -> bool,
) -> f64 {
    let nif = m.n_internal_faces();
    let mut sum = vec![0.0; m.n_cells()];
    for f in 0..m.n_faces() {
        if f < nif {
            sum[m.owner[f]] += phi[f].abs();
            sum[m.neighbour[f]] += phi[f].abs();
        } else if live(f - nif) {
            sum[m.owner[f]] += phi[f].abs();
        }
    }
    (0..m.n_cells())
        .filter(|&c| keep(c))
        .map(|c| 0.5 * sum[c] / m.cell_volumes[c] * dt)
        .fold(0.0, f64::max)
}

/// The boundary value of a Gauss gradient G (G[i][j] = ∂U_j/∂x_i) of the owner cell `gc`
/// as OpenFOAM's gaussGrad::correctBoundaryConditions sets it on a face of unit normal `n`
/// whose snGrad(U) is `sn`: G_b = G_c + n ⊗ (sn - n·G_c).
pub fn corrected_boundary_grad(gc: [Vec3; 3], n: Vec3, sn: Vec3) -> [Vec3; 3] {
    // n·G: component j = Σ_i n_i G_ij.
    let ng = [
        n[0] * gc[0][0] + n[1] * gc[1][0] + n[2] * gc[2][0],
        n[0] * gc[0][1] + n[1] * gc[1][1] + n[2] * gc[2][1],
        n[0] * gc[0][2] + n[1] * gc[1][2] + n[2] * gc[2][2],
    ];
    let d = sub(sn, ng);
    let mut gb = gc;
    for i in 0..3 {
        axpy(&mut gb[i], n[i], d);
    }
    gb
}

/// Gauss linear gradient of a vector field, g[c][i][j] = ∂U_j/∂x_i, with boundary values
/// `ub` on the boundary faces for which `live(b)`.
pub fn grad_vector(
    m: &PolyMesh,
    u: &[Vec3],
    ub: &[Vec3],
    live: impl Fn(usize) -> bool,
) -> Vec<Tensor> {
    let nif = m.n_internal_faces();
    let mut g = vec![[ZERO; 3]; m.n_cells()];
    let add_outer = |g: &mut Tensor, s: Vec3, v: Vec3, sign: f64| {
        for i in 0..3 {
            axpy(&mut g[i], sign * s[i], v);
        }
    };
    for f in 0..nif {
        let w = m.weights[f];
        let uf = add(scale(u[m.owner[f]], w), scale(u[m.neighbour[f]], 1.0 - w));
        add_outer(&mut g[m.owner[f]], m.face_areas[f], uf, 1.0);
        add_outer(&mut g[m.neighbour[f]], m.face_areas[f], uf, -1.0);
    }
    for b in 0..ub.len() {
        if live(b) {
            add_outer(&mut g[m.owner[nif + b]], m.face_areas[nif + b], ub[b], 1.0);
        }
    }
    for c in 0..m.n_cells() {
        let iv = 1.0 / m.cell_volumes[c];
        for i in 0..3 {
            g[c][i] = scale(g[c][i], iv);
        }
    }
    g
}

/// Boundary values of a vector's Gauss gradient `g` as OpenFOAM's gaussGrad corrects them,
/// G_b = G_c + n ⊗ (snGrad(U)_b - n·G_c), snGrad(U)_b = (U_b - U_c) Δ on the faces where
/// `fixed(b)` and zero elsewhere.
pub fn grad_vector_boundary(
    m: &PolyMesh,
    g: &[Tensor],
    u: &[Vec3],
    ub: &[Vec3],
    fixed: impl Fn(usize) -> bool,
) -> Vec<Tensor> {
    let nif = m.n_internal_faces();
    (0..ub.len())
        .map(|b| {
            let f = nif + b;
            let c = m.owner[f];
            let n = scale(m.face_areas[f], 1.0 / m.mag_sf[f]);
            let sn = if fixed(b) {
                scale(sub(ub[b], u[c]), m.delta_coeffs[f])
            } else {
                ZERO
            };
            corrected_boundary_grad(g[c], n, sn)
        })
        .collect()
}

/// S·(k dev2(Gᵀ)) = k (Σ_i S_i G_ji - 2/3 tr(G) S_j), component j.
fn s_dot_dev2_gt(s: Vec3, g: &Tensor, k: f64) -> Vec3 {
    let tr = g[0][0] + g[1][1] + g[2][2];
    let mut out = ZERO;
    for j in 0..3 {
        let mut v = 0.0;
        for i in 0..3 {
            v += s[i] * g[j][i];
        }
        out[j] = k * (v - 2.0 / 3.0 * tr * s[j]);
    }
    out
}

/// fvc::div(k dev2(∇Uᵀ)) times V: Σ_f S_f · interp(k dev2(∇Uᵀ)) per cell, from the gradient
/// `g` (cells) and `gb` (boundary faces, counted where `live(b)`), with the coefficient `k_c`,
/// `k_b` (εμ or μ) per cell and boundary face.
pub fn div_dev2_grad_t(
    m: &PolyMesh,
    g: &[Tensor],
    gb: &[Tensor],
    k_c: &[f64],
    k_b: &[f64],
    live: impl Fn(usize) -> bool,
) -> Vec<Vec3> {
    let nif = m.n_internal_faces();
    let mut d = vec![ZERO; m.n_cells()];
    for f in 0..nif {
        let (o, n) = (m.owner[f], m.neighbour[f]);
        let w = m.weights[f];
        let s = m.face_areas[f];
        // Linear interpolation of X = k dev2(Gᵀ): w X_o + (1-w) X_n.
        let x = add(
            s_dot_dev2_gt(s, &g[o], w * k_c[o]),
            s_dot_dev2_gt(s, &g[n], (1.0 - w) * k_c[n]),
        );
        d[o] = add(d[o], x);
        d[n] = sub(d[n], x);
    }
    for b in 0..gb.len() {
        if live(b) {
            let f = nif + b;
            let c = m.owner[f];
            d[c] = add(d[c], s_dot_dev2_gt(m.face_areas[f], &gb[b], k_b[b]));
        }
    }
    d
}

/// OpenFOAM's Gauss vanLeer (limitedLinear TVD, NVDTVD's r) face weights of the owner on the
/// internal faces, limiter ψ(r) = (r + |r|) / (1 + |r|) on the scalar `v` (boundary values
/// `vb`; vectors limit on |U|², limitFuncs::magSqr): ψ w + (1 - ψ) pos0(φ).
pub fn van_leer_weights(
    m: &PolyMesh,
    phi: &[f64],
    v: &[f64],
    vb: &[f64],
    live: impl Fn(usize) -> bool,
) -> Vec<f64> {
    let g = grad(m, v, vb, live);
    (0..m.n_internal_faces())
        .map(|f| {
            let (o, n) = (m.owner[f], m.neighbour[f]);
            let d = sub(m.cell_centres[n], m.cell_centres[o]);
            let gradf = v[n] - v[o];
            let gradcf = if phi[f] > 0.0 {
                dot(d, g[o])
            } else {
                dot(d, g[n])
            };
            let sign = |x: f64| if x >= 0.0 { 1.0 } else { -1.0 };
            let r = if gradcf.abs() >= 1000.0 * gradf.abs() {
                2.0 * 1000.0 * sign(gradcf) * sign(gradf) - 1.0
            } else {
                2.0 * (gradcf / gradf) - 1.0
            };
            let lim = (r + r.abs()) / (1.0 + r.abs());
            let pos0 = if phi[f] >= 0.0 { 1.0 } else { 0.0 };
            lim * m.weights[f] + (1.0 - lim) * pos0
        })
        .collect()
}
