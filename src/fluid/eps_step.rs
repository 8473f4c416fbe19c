//! The pressure-velocity coupling across void-fraction steps.
//!
//! Model A's pressure equation has the diffusivity D = ε² rAU, rAU = V / A, A carrying
//! ρεV/Δt (ddt(ε, U)) and the implicit drag K_sl V. Written D = π rAU₀ with the fluid's own
//! rAU₀ = εV / A₀ (A₀ = A - K_sl V: its inertia and stresses, ε times a clear fluid's; Δt/ρ
//! for a fixed bed, interFoam's rAU for ε = 1) and the porous factor π = ε A₀ / A, the factor
//! π jumps where a packed bed meets clear fluid: by ε ≈ 0.4 with negligible drag per step, by
//! orders of magnitude with strong drag. OpenFOAM's linear interpolation of D, of HbyA and of
//! p on such a face lets the clear side set the face flux and the face pressure, and the cell
//! velocity HbyA - rAU ε ∇p (or interFoam's reconstruct of the pressure flux) then sees half
//! a cell's pressure step: the first bed layer carries half its drag and the clear cells next
//! to the bed an alternating velocity (the decoupling of issue 13, measured by `grit validate
//! fluid`'s fixed bed).
//!
//! Here a face is two half-cells in series, each with its own π, as Darcy flow through two
//! layers (rAU₀ is interpolated linearly as OpenFOAM does, so a density jump between two
//! fluids is treated as interFoam treats it):
//! - the face diffusivity is the weighted harmonic mean of π,
//! - the HbyA flux is weighted by each side's share of the face's resistance,
//! - the face pressure (for the cell gradients) by each side's conductance,
//! - and a cell's velocity is the one its face fluxes carry, ε U = reconstruct(φ).
//!
//! The first three are OpenFOAM's linear interpolation with the weight w where π is the same
//! on both sides of a face; with the fourth they make plug flow through a bed exact at its
//! ends. The fourth departs from OpenFOAM's HbyA - rAU ε ∇p (CFDEM) and HbyA + rAU
//! reconstruct(pressure flux / rAU_f) (interFoam) also in a clear fluid, where it smooths
//! the cell velocity at second order: with the cell's own HbyA a checkerboard in U is
//! invisible to the face fluxes and survives next to any bed (measured: 0.93 to 1.02 U_s
//! downstream of the fixed bed when interFoam's form is kept in the clear cells).
use super::fvc;
use crate::mesh::PolyMesh;
use crate::vec3::*;

/// Porous factor π = ε A₀ / A and rAU₀ = εV / A₀ of a cell whose momentum diagonal is `a`
/// (implicit drag `ksl` per volume included) and volume `v`.
pub fn porous_factor(eps: f64, ksl: f64, v: f64, a: f64) -> (f64, f64) {
    let a0 = a - ksl * v;
    (eps * a0 / a, eps * v / a0)
}

/// The face interpolation of one pressure corrector: π and rAU₀ per cell.
pub struct Faces<'a> {
    pub mesh: &'a PolyMesh,
    pub pi: &'a [f64],
    pub rau0: &'a [f64],
}

impl Faces<'_> {
    /// D of the owner's and the neighbour's side of internal face `f`: π_o rAU₀_f, π_n rAU₀_f.
    fn sides(&self, f: usize) -> (f64, f64) {
        let m = self.mesh;
        let (o, n, w) = (m.owner[f], m.neighbour[f], m.weights[f]);
        let r = w * self.rau0[o] + (1.0 - w) * self.rau0[n];
        (self.pi[o] * r, self.pi[n] * r)
    }

    /// Face diffusivity D_f: 1 / D_f = w / D_o + (1 - w) / D_n inside, the owner's D on the
    /// boundary.
    pub fn diffusivity(&self, f: usize) -> f64 {
        let m = self.mesh;
        if f >= m.n_internal_faces() {
            let c = m.owner[f];
            return self.pi[c] * self.rau0[c];
        }
        let w = m.weights[f];
        let (d_o, d_n) = self.sides(f);
        let den = w * d_n + (1.0 - w) * d_o;
        if den > 0.0 {
            d_o * d_n / den
        } else {
            0.0
        }
    }

    /// Owner weight of the cells' HbyA flux on internal face `f`: w D_f / D_o.
    pub fn flux_weight(&self, f: usize) -> f64 {
        let w = self.mesh.weights[f];
        let (d_o, d_n) = self.sides(f);
        let den = w * d_n + (1.0 - w) * d_o;
        if den > 0.0 {
            w * d_n / den
        } else {
            w
        }
    }

    /// Face pressure of internal face `f` between the owner's p_o and the neighbour's p_n:
    /// each side weighted by its conductance, plus the step the two half-cells' pressure fluxes
    /// need to agree on the face, w (1 - w) |d| (D_o g_o - D_n g_n) / (w D_o + (1 - w) D_n),
    /// where g = ∇p·n̂ of each cell's momentum equation and 1 / |d| is OpenFOAM's
    /// nonOrthDeltaCoeffs. Exact for a linear p and for the interface of two layers in series;
    /// the step vanishes where D ∇p is continuous and is second order where it is smooth.
    pub fn pressure(&self, f: usize, p_o: f64, p_n: f64, g_o: f64, g_n: f64) -> f64 {
        let m = self.mesh;
        let w = m.weights[f];
        let (d_o, d_n) = self.sides(f);
        let den = w * d_o + (1.0 - w) * d_n;
        if !(den > 0.0) {
            return w * p_o + (1.0 - w) * p_n;
        }
        let wp = w * d_o / den;
        wp * p_o
            + (1.0 - wp) * p_n
            + w * (1.0 - w) * (d_o * g_o - d_n * g_n) / (m.delta_coeffs[f] * den)
    }

    /// Gauss gradient of a pressure with these face values; `pb` per boundary face, `g` the
    /// cells' ∇p of their momentum equations, `live(b)`: boundary face b counts.
    pub fn grad(
        &self,
        p: &[f64],
        pb: &[f64],
        g: &[Vec3],
        live: impl Fn(usize) -> bool,
    ) -> Vec<Vec3> {
        let m = self.mesh;
        let face = |f: usize| {
            let (o, n) = (m.owner[f], m.neighbour[f]);
            let nf = scale(m.face_areas[f], 1.0 / m.mag_sf[f]);
            self.pressure(f, p[o], p[n], dot(g[o], nf), dot(g[n], nf))
        };
        fvc::grad_of_faces(m, face, pb, live)
    }
}

/// The cell velocity its face fluxes carry: ε U = reconstruct(φ) (exact for plug flow
/// through the ε steps of a bed, where HbyA - rAU ε ∇p and interFoam's HbyA + rAU
/// reconstruct(pressure flux / rAU_f) see half a cell's pressure step).
pub fn velocity(
    mesh: &PolyMesh,
    eps: &[f64],
    phi: &[f64],
    live: impl Fn(usize) -> bool,
) -> Vec<Vec3> {
    fvc::reconstruct(mesh, phi, live)
        .into_iter()
        .zip(eps)
        .map(|(r, e)| scale(r, 1.0 / e))
        .collect()
}

/// Relative contrast of π across a face, 1 - π_min / π_max, from which a cell next to it takes
/// its velocity from the fluxes alone in [`velocity_near_steps`]; below it the two velocities
/// blend linearly. A grain in a cell of a hundred grain volumes changes ε by 1 %, ten times
/// more; a clear fluid (ε = 1, no drag) has π = 1 exactly.
const STEP_CONTRAST: f64 = 1e-3;

/// Rings of cells beyond a π step that take the flux's velocity too. interFoam's velocity
/// carries a cell-to-cell mode that the faces' fluxes do not see; a step excites it and it
/// decays in the flux-velocity zone (clear cells downstream of the fixed bed, one cell
/// across: 7e-2 U_s with no ring, 9.5e-3 with one, 1.2e-5 with two, 1.1e-7 with four).
const STEP_RINGS: usize = 2;

/// The share λ of each cell's velocity that two phases take from the fluxes: 1 in cells with a
/// face across a π step and STEP_RINGS rings around them, 0 where π is even, linear over the
/// first STEP_CONTRAST of contrast.
pub fn flux_velocity_share(faces: &Faces) -> Vec<f64> {
    let m = faces.mesh;
    let mut lambda = vec![0.0f64; m.n_cells()];
    for f in 0..m.n_internal_faces() {
        let (o, n) = (m.owner[f], m.neighbour[f]);
        let (a, b) = (faces.pi[o], faces.pi[n]);
        let l = ((1.0 - a.min(b) / a.max(b)) / STEP_CONTRAST).min(1.0);
        lambda[o] = lambda[o].max(l);
        lambda[n] = lambda[n].max(l);
    }
    if lambda.iter().all(|&l| l == 0.0) {
        return lambda;
    }
    for _ in 0..STEP_RINGS {
        let prev = lambda.clone();
        for f in 0..m.n_internal_faces() {
            let (o, n) = (m.owner[f], m.neighbour[f]);
            lambda[o] = lambda[o].max(prev[n]);
            lambda[n] = lambda[n].max(prev[o]);
        }
    }
    lambda
}

/// The two-phase cell velocity: `foam` (interFoam's HbyA + rAU ε reconstruct((φ_g - pflux) /
/// D_p), whose balance of pressure and gravity at faces keeps an interface between two
/// fluids sharp; U from the fluxes moves the dam break's front 8 mm in 0.1 s) blended with
/// the flux's ([`velocity`]) by the share `lambda` of [`flux_velocity_share`].
pub fn velocity_near_steps(
    m: &PolyMesh,
    lambda: &[f64],
    eps: &[f64],
    phi: &[f64],
    foam: Vec<Vec3>,
    live: impl Fn(usize) -> bool,
) -> Vec<Vec3> {
    if lambda.iter().all(|&l| l == 0.0) {
        return foam;
    }
    let own = velocity(m, eps, phi, live);
    foam.into_iter()
        .zip(own)
        .zip(lambda)
        .map(|((u_f, u_o), l)| add(scale(u_f, 1.0 - l), scale(u_o, *l)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::box_mesh;

    /// A row of cells along x whose π is `pi`, rAU₀ = 1.
    fn row(pi: &[f64]) -> (PolyMesh, Vec<f64>, Vec<f64>) {
        let n = pi.len();
        let m = box_mesh([0.0; 3], [n as f64, 1.0, 1.0], [n, 1, 1]).unwrap();
        let mut p = vec![0.0; n];
        for c in 0..n {
            p[c] = pi[(m.cell_centres[c][0]) as usize];
        }
        (m, p, vec![1.0; n])
    }

    /// Equal factors give OpenFOAM's linear interpolation.
    #[test]
    fn even_factor_is_linear_interpolation() {
        let (m, pi, rau0) = row(&[3.0, 3.0, 3.0]);
        let faces = Faces {
            mesh: &m,
            pi: &pi,
            rau0: &rau0,
        };
        for f in 0..m.n_internal_faces() {
            let w = m.weights[f];
            assert!((faces.diffusivity(f) - 3.0).abs() < 1e-15);
            assert!((faces.flux_weight(f) - w).abs() < 1e-15);
            let lin = w + 2.0 * (1.0 - w);
            assert!((faces.pressure(f, 1.0, 2.0, 0.5, 0.5) - lin).abs() < 1e-15);
        }
    }

    /// Two half-cells in series (unit spacing, w = 1/2): a flux φ through both drops the
    /// pressure by φ/(2 D_o) and φ/(2 D_n); D_f over the full distance gives the same total,
    /// and the face pressure is the one at the interface, also when the neighbour's HbyA
    /// carries part q of the flux (the pressure parts of the fluxes: D_o ∇p_o = -φ, D_n ∇p_n =
    /// q - φ).
    #[test]
    fn series_half_cells_are_exact() {
        let (m, pi, rau0) = row(&[1.0, 0.01]);
        let faces = Faces {
            mesh: &m,
            pi: &pi,
            rau0: &rau0,
        };
        let f = 0;
        let (o, n) = (m.owner[f], m.neighbour[f]);
        let (d_o, d_n, phi) = (pi[o], pi[n], 2.0);
        let p_o = 10.0;
        let p_f = p_o - phi * 0.5 / d_o;
        let p_n = p_f - phi * 0.5 / d_n;
        assert!((faces.diffusivity(f) * (p_o - p_n) - phi).abs() < 1e-12);
        let g = |part: f64, d: f64| part / d;
        let face_p = |p_n, g_n| faces.pressure(f, p_o, p_n, g(-phi, d_o), g_n);
        assert!((face_p(p_n, g(-phi, d_n)) - p_f).abs() < 1e-12);
        let q = 0.5;
        let p_n = p_f - (phi - q) * 0.5 / d_n;
        assert!((face_p(p_n, g(q - phi, d_n)) - p_f).abs() < 1e-12);
        // Conductance weights alone miss the interface by the neighbour's share of the drive.
        assert!((faces.pressure(f, p_o, p_n, 0.0, 0.0) - p_f).abs() > 1e-3);
    }
}
