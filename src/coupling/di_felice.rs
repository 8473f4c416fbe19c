//! Di Felice (1994) drag, thesis Eqs. (3.18)-(3.21), with the voidage exponent χ.
//!
//! Re_p = ρ_f d ε |u_f - u_p| / μ_f                         (3.21)
//! C_d0 = (0.63 + 4.8 / sqrt(Re_p))²                          (3.20)
//! χ    = 3.7 - 0.65 exp(-(1.5 - log10 Re_p)² / 2)            (3.19)
//! f_d  = 1/8 C_d0 ρ_f π d² ε² |u_f - u_p| (u_f - u_p) ε^(-χ)  (3.18)
//!
//! Written as f_d = β (u_f - u_p) with β = 1/8 π ρ d² ε^(2-χ) C_d0 |u_r|, and
//! C_d0 |u_r| = (0.63 sqrt|u_r| + 4.8 sqrt(μ / (ρ d ε)))², which is the same product but stays
//! finite at u_r = 0 (β → 2.88 π μ d ε^(1-χ), χ → 3.7: the Stokes-like limit).
use crate::vec3::Vec3;

/// Particle Reynolds number, Eq. (3.21).
pub fn reynolds(rho: f64, mu: f64, d: f64, eps: f64, ur: f64) -> f64 {
    rho * d * eps * ur / mu
}

/// Single-particle drag coefficient, Eq. (3.20).
pub fn cd0(re: f64) -> f64 {
    let a = 0.63 + 4.8 / re.sqrt();
    a * a
}

/// Voidage exponent, Eq. (3.19). Re → 0 gives 3.7.
pub fn chi(re: f64) -> f64 {
    if re <= 0.0 {
        return 3.7;
    }
    let l = 1.5 - re.log10();
    3.7 - 0.65 * (-0.5 * l * l).exp()
}

/// Drag coefficient β [kg/s] of one particle: f_d = β (u_f - u_p).
pub fn beta(rho: f64, mu: f64, d: f64, eps: f64, ur: f64) -> f64 {
    let re = reynolds(rho, mu, d, eps, ur);
    let x = chi(re);
    let s = 0.63 * ur.sqrt() + 4.8 * (mu / (rho * d * eps)).sqrt();
    0.125 * std::f64::consts::PI * rho * d * d * eps.powf(2.0 - x) * s * s
}

/// Drag force on a particle [N], Eq. (3.18).
pub fn force(rho: f64, mu: f64, d: f64, eps: f64, u_f: Vec3, u_p: Vec3) -> Vec3 {
    let r = [u_f[0] - u_p[0], u_f[1] - u_p[1], u_f[2] - u_p[2]];
    let ur = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let b = beta(rho, mu, d, eps, ur);
    [b * r[0], b * r[1], b * r[2]]
}

#[cfg(test)]
mod tests {
    use super::*;
    /// β (u_f - u_p) equals Eq. (3.18) written literally with C_d0 from (3.20).
    #[test]
    fn beta_form_matches_eq_3_18() {
        let (rho, mu, d) = (1000.0, 1e-3, 2.27e-4);
        for &eps in &[0.35, 0.45, 0.9, 1.0] {
            for &ur in &[1e-7, 1e-4, 1e-2, 0.3, 3.0] {
                let re = reynolds(rho, mu, d, eps, ur);
                let lit = 0.125
                    * cd0(re)
                    * rho
                    * std::f64::consts::PI
                    * d
                    * d
                    * eps
                    * eps
                    * ur
                    * ur
                    * eps.powf(-chi(re));
                let f = force(rho, mu, d, eps, [ur, 0.0, 0.0], [0.0; 3])[0];
                assert!(
                    (f - lit).abs() <= 1e-12 * lit,
                    "eps {eps} ur {ur}: {f} vs {lit}"
                );
            }
        }
        // Zero slip: finite β, zero force.
        let b0 = beta(rho, mu, d, 0.4, 0.0);
        let lim = 2.88 * std::f64::consts::PI * mu * d * 0.4f64.powf(1.0 - 3.7);
        assert!((b0 - lim).abs() < 1e-12 * lim);
    }
}
