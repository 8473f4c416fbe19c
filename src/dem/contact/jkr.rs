//! JKR adhesive normal contact (Johnson, Kendall & Roberts 1971) in contact radius a.
//! Thesis (3.10) is garbled; the standard form is used (DESIGN.md §2), with w = gamma the
//! surface ("cohesion") energy of Table 5-2 so that the pull-off force is 1.5 pi w R*:
//!   F(a)     = 4 Y* a^3 / (3 R*) - sqrt(8 pi w Y* a^3)
//!   delta(a) = a^2 / R* - sqrt(2 pi w a / Y*)
use super::hertz;
use std::f64::consts::PI;

/// Overlap [m] at contact radius `a`.
#[inline]
pub fn overlap(a: f64, r_eff: f64, y_eff: f64, w: f64) -> f64 {
    a * a / r_eff - (2.0 * PI * w * a / y_eff).sqrt()
}

/// Elastic normal force [N] at contact radius `a`, positive = repulsive.
pub fn force(a: f64, r_eff: f64, y_eff: f64, w: f64) -> f64 {
    force_of_sqrt_a(a.sqrt(), 1.0 / r_eff, y_eff, adhesion_constant(y_eff, w))
}

/// The force at contact radius s^2 with 1/R* and k = `adhesion_constant` given (the kernel's
/// form: no square root): the Hertz force less k a^(3/2).
#[inline(always)]
pub fn force_of_sqrt_a(s: f64, inv_r_eff: f64, y_eff: f64, k: f64) -> f64 {
    let a = s * s;
    hertz::force(a, inv_r_eff, y_eff) - k * a * s
}

/// sqrt(8 pi w Y*): the adhesive part of the JKR force is this times a^(3/2).
pub fn adhesion_constant(y_eff: f64, w: f64) -> f64 {
    (8.0 * PI * w * y_eff).sqrt()
}

/// Point C (maximum tensile force, where a WCM bond breaks): contact radius [m].
// a_C^3 = 9 pi w R*^2 / (8 Y*)
pub fn a_c(r_eff: f64, y_eff: f64, w: f64) -> f64 {
    (9.0 * PI * w * r_eff * r_eff / (8.0 * y_eff)).cbrt()
}
/// Point D (minimum overlap, where original JKR breaks): contact radius [m].
// d delta / d a = 0: a_D^3 = pi w R*^2 / (8 Y*)
pub fn a_d(r_eff: f64, y_eff: f64, w: f64) -> f64 {
    (PI * w * r_eff * r_eff / (8.0 * y_eff)).cbrt()
}
/// Pull-off force magnitude |F_C| = 1.5 pi w R* [N].
#[inline]
pub fn pull_off(r_eff: f64, w: f64) -> f64 {
    1.5 * PI * w * r_eff
}

/// c = sqrt(2 pi w / Y*), the constant of the overlap relation in s = sqrt(a).
pub fn overlap_constant(y_eff: f64, w: f64) -> f64 {
    (2.0 * PI * w / y_eff).sqrt()
}

/// sqrt of the contact radius on the stable branch (a >= a_D) for overlap `delta` >= delta_D.
/// `s_guess` (the last step's value, 0 if none) warm-starts the Newton iteration.
///
/// With s = sqrt(a) the overlap relation is the quartic f(s) = s^4 - R* c s - R* delta = 0.
/// f is convex, so Newton from any point right of the root decreases monotonically onto it,
/// and one step from a point left of it (with f' > 0) lands right of it.
/// s0 = max((2 R* c)^(1/3), (2 R* delta)^(1/4)) is right of the root. The iteration stops when
/// Newton's estimate of the error left after the step, f''/(2 f') ds^2 = 6 s^2 ds^2 / f',
/// is below 1e-13 s (this also holds near D, where f' -> 0).
#[inline]
pub fn solve_sqrt_a(delta: f64, r_eff: f64, c: f64, s_guess: f64) -> f64 {
    let rc = r_eff * c;
    let rd = r_eff * delta;
    let mut s = s_guess;
    if !(s > 0.0 && 4.0 * s * s * s >= 1.5 * rc) {
        s = (2.0 * rc).cbrt().max((2.0 * rd.max(0.0)).sqrt().sqrt());
    }
    for _ in 0..60 {
        let s3 = s * s * s;
        let fp = 4.0 * s3 - rc;
        let ds = (s3 * s - rc * s - rd) / fp;
        s -= ds;
        if 6.0 * s * ds * ds <= 1e-13 * fp {
            break;
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    const R: f64 = 5.75e-5;
    const Y: f64 = 3.846e10;
    const W: f64 = 40.0;

    #[test]
    fn inversion_matches_parametric_curve() {
        let ad = a_d(R, Y, W);
        // At D itself d(delta)/da = 0: a rounding error e in delta moves a by about
        // sqrt(2 e R*), i.e. ~1e-8 relative; one step away the inversion is well conditioned.
        let s = solve_sqrt_a(overlap(ad, R, Y, W), R, overlap_constant(Y, W), 0.0);
        assert!(((s * s - ad) / ad).abs() < 1e-7);
        for k in 1..200 {
            let a = ad * (1.0 + 0.05 * k as f64);
            let d = overlap(a, R, Y, W);
            for guess in [0.0, a * 1.3, a * 0.9] {
                let s = solve_sqrt_a(d, R, overlap_constant(Y, W), guess.sqrt());
                let got = s * s;
                assert!(
                    ((got - a) / a).abs() < 1e-9,
                    "a={a} got={got} guess={guess}"
                );
            }
        }
    }

    #[test]
    fn point_c_is_the_force_minimum_and_point_a_is_eight_ninths() {
        let ac = a_c(R, Y, W);
        let fc = force(ac, R, Y, W);
        assert!(((fc + pull_off(R, W)) / fc).abs() < 1e-12);
        // delta_C = -a_C^2 / (3 R*)
        let dc = overlap(ac, R, Y, W);
        assert!(((dc + ac * ac / (3.0 * R)) / dc).abs() < 1e-12);
        let s0 = solve_sqrt_a(0.0, R, overlap_constant(Y, W), 0.0);
        let a0 = s0 * s0;
        let fa = force(a0, R, Y, W);
        assert!(((fa + 8.0 / 9.0 * pull_off(R, W)) / fa).abs() < 1e-9);
    }
}
