//! Tangential spring with Coulomb limit (thesis Eq. 3.7), LIGGGHTS `tangential history`
//! conventions: the spring xi is the integral of the tangential slip velocity, turned into
//! the current tangent plane every step with its length kept; stiffness k_t = 8 G* a.
use crate::vec3::Vec3;
use crate::vec3::{dot, scale, sub};

/// Advance the spring `xi` by one step and return the tangential force on particle i.
/// `f_max` is the Coulomb limit mu * F_lim; above it the spring is cut back to the limit and
/// the dashpot drops out (sliding).
#[inline]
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
        let rotated = sub(*xi, scale(n, dot(*xi, n)));
        let len1_sq = dot(rotated, rotated);
        *xi = if len1_sq > 0.0 {
            scale(rotated, (len0_sq / len1_sq).sqrt())
        } else {
            [0.0; 3]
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

#[cfg(test)]
mod tests {
    use super::*;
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
