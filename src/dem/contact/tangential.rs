//! Tangential spring with Coulomb limit (thesis Eq. 3.7), LIGGGHTS `tangential history`
//! conventions: the spring xi is the integral of the tangential slip velocity, turned into
//! the current tangent plane every step with its length kept; stiffness k_t = 8 G* a.
use crate::vec3::Vec3;
use crate::vec3::{dot, scale, sub};

/// Advance the spring `xi` by one step and return the tangential force on particle i.
/// `f_max` is the Coulomb limit mu * F_lim; above it the spring is cut back to the limit and
/// the dashpot drops out (sliding).
#[inline(always)]
pub fn force(
    xi: &mut Vec3,
    n: Vec3,
    v_t: Vec3,
    k_t: f64,
    gamma_t: f64,
    f_max: f64,
    dt: f64,
) -> Vec3 {
    let len0_sq = dot(*xi, *xi);
    if len0_sq > 0.0 {
        // Its reciprocal does not wait on n: the division runs beside the kinematics.
        let inv_len0_sq = 1.0 / len0_sq;
        let along = dot(*xi, n);
        let rotated = sub(*xi, scale(n, along));
        // |rotated|^2 = |xi|^2 (1 - x) with x = (xi.n)^2 / |xi|^2, so the length is kept by
        // 1 / sqrt(1 - x) = 1 + x/2 + 3x^2/8 + 5x^3/16 + ...: for x < 1e-5 (the normal turns
        // by less than 3e-3 rad in a step) the series' first three terms are exact to 4e-16.
        let x = along * along * inv_len0_sq;
        *xi = if x < 1e-5 {
            scale(rotated, 1.0 + x * (0.5 + 0.375 * x))
        } else {
            keep_length(rotated, len0_sq)
        };
    }
    for k in 0..3 {
        xi[k] += v_t[k] * dt;
    }
    let xi_sq = dot(*xi, *xi);
    if k_t * k_t * xi_sq > f_max * f_max {
        let spring = k_t * xi_sq.sqrt();
        *xi = scale(*xi, f_max / spring);
        scale(*xi, -k_t)
    } else {
        [
            -k_t * xi[0] - gamma_t * v_t[0],
            -k_t * xi[1] - gamma_t * v_t[1],
            -k_t * xi[2] - gamma_t * v_t[2],
        ]
    }
}

/// `rotated` scaled to the length sqrt(`len0_sq`) (zero if it has none), for a normal that
/// turned too far for the series; kept out of the pair pass, which rarely needs it.
#[cold]
#[inline(never)]
fn keep_length(rotated: Vec3, len0_sq: f64) -> Vec3 {
    let len1_sq = dot(rotated, rotated);
    if len1_sq > 0.0 {
        scale(rotated, (len0_sq / len1_sq).sqrt())
    } else {
        [0.0; 3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    /// Turning the spring into the new tangent plane keeps its length and leaves it normal to
    /// n, for normals that turned by 1e-8 to 0.5 rad (across the series' bound at x = 1e-5,
    /// here at 1e-2 rad).
    #[test]
    fn rotation_keeps_the_length() {
        let xi0 = [3e-7, -1e-7, 0.0];
        for angle in [1e-8f64, 1e-5, 1e-3, 9.9e-3, 1.01e-2, 3e-2, 0.5] {
            // n turned by `angle` out of the plane the spring lies in
            let n = [0.0, angle.sin(), angle.cos()];
            let mut xi = xi0;
            force(&mut xi, n, [0.0; 3], 1.0, 0.0, 1e9, 1e-8);
            let (len0, len1) = (dot(xi0, xi0).sqrt(), dot(xi, xi).sqrt());
            assert!(
                ((len1 - len0) / len0).abs() < 1e-15,
                "angle {angle}: {len1} {len0}"
            );
            assert!(dot(xi, n).abs() < 1e-15 * len0, "angle {angle}");
        }
    }

    #[test]
    fn spring_then_coulomb_limit() {
        let mut xi = [0.0; 3];
        let n = [0.0, 0.0, 1.0];
        let f = force(&mut xi, n, [1.0, 0.0, 0.0], 100.0, 0.0, 1e9, 0.01);
        assert!((f[0] + 1.0).abs() < 1e-12);
        let f = force(&mut xi, n, [1.0, 0.0, 0.0], 100.0, 0.0, 1.5, 0.01);
        assert!((f[0] + 1.5).abs() < 1e-12 && (xi[0] - 0.015).abs() < 1e-12);
    }
}
