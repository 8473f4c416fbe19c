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
/// `s_guess` (the last step's value, 0 if none) warm-starts the iteration.
///
/// With s = sqrt(a) the overlap relation is the quartic f(s) = s^4 - R* c s - R* delta = 0.
/// f is convex, so Newton from any point right of the root decreases monotonically onto it,
/// and one step from a point left of it (with f' > 0) lands right of it.
///
/// Warm start: the slope at the last step's root, 1 / f'(s_guess), does not depend on this
/// step's overlap, so its division runs beside the contact's kinematics instead of after
/// them. A Newton step with it, then a chord step with the same slope (together third order)
/// nearly always converge, and the result is kept when the error Newton estimates from the
/// residual, f / f', is below 1e-13 s. Otherwise Newton goes on from the Newton step (right of
/// the root whatever the overlap did since the last step), and from a cold start
/// s0 = max((2 R* c)^(1/3), (2 R* delta)^(1/4)) (right of the root), Newton runs until the
/// error left after a step, f''/(2 f') ds^2 = 6 s^2 ds^2 / f', is below 1e-13 s (this also
/// holds near D, where f' -> 0).
#[inline(always)]
pub fn solve_sqrt_a(delta: f64, r_eff: f64, c: f64, s_guess: f64) -> f64 {
    let (rc, rd, s) = (r_eff * c, r_eff * delta, s_guess);
    if s > 0.0 && 4.0 * s * s * s >= 1.5 * rc {
        let inv_slope = 1.0 / quartic_slope(s, rc);
        let s1 = s - quartic(s, rc, rd) * inv_slope;
        let s2 = s1 - quartic(s1, rc, rd) * inv_slope;
        if s2 > 0.0 && quartic(s2, rc, rd).abs() <= 1e-13 * s2 * quartic_slope(s2, rc) {
            return s2;
        }
        // The chord step may overshoot far when the overlap jumped (violent motion, a stale
        // history); the Newton step s1 is right of the root (f convex, f'(s_guess) > 0).
        newton(s1, rc, rd)
    } else {
        let cold = (2.0 * rc).cbrt().max((2.0 * rd.max(0.0)).sqrt().sqrt());
        newton(cold, rc, rd)
    }
}

/// f(s) = s^4 - R* c s - R* delta.
#[inline(always)]
fn quartic(s: f64, rc: f64, rd: f64) -> f64 {
    s * s * s * s - rc * s - rd
}

/// f'(s) = 4 s^3 - R* c.
#[inline(always)]
fn quartic_slope(s: f64, rc: f64) -> f64 {
    4.0 * s * s * s - rc
}

/// Newton from `s` (right of the root, or left with f' > 0) to the root; kept out of the
/// pair pass, which rarely needs it.
#[cold]
#[inline(never)]
fn newton(mut s: f64, rc: f64, rd: f64) -> f64 {
    for _ in 0..60 {
        let fp = quartic_slope(s, rc);
        let ds = quartic(s, rc, rd) / fp;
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

    /// The warm path (two steps from the last step's root, kept when the residual says so)
    /// against the parametric curve, for the overlap changes of a step (relative 1e-9 to
    /// 1e-3) and for jumps (0.5 to 1e3, as in a violent or unstable run) on both sides of the
    /// root, from near C to deep compression; and against the Newton iteration from a cold
    /// start.
    #[test]
    fn warm_start_converges_to_the_curve() {
        let (c, ac) = (overlap_constant(Y, W), a_c(R, Y, W));
        for k in 0..120 {
            let a = ac * (1.0 + 0.1 * k as f64);
            let d = overlap(a, R, Y, W);
            for step in [1e-9, 1e-6, 1e-4, 1e-3] {
                for sign in [-1.0, 1.0] {
                    // last step's root, at the overlap a step earlier
                    let d_last = d - sign * step * d.abs();
                    let s_last = solve_sqrt_a(d_last, R, c, 0.0);
                    let s = solve_sqrt_a(d, R, c, s_last);
                    assert!(((s * s - a) / a).abs() < 1e-12, "a={a} step={step}");
                    // each within 1e-13 s of the root
                    let cold = solve_sqrt_a(d, R, c, 0.0);
                    assert!(((s - cold) / cold).abs() < 2e-13, "a={a} step={step}");
                }
            }
            if d > 0.0 {
                for jump in [2.0, 10.0, 1e3] {
                    for d_last in [d / jump, d * jump] {
                        let s = solve_sqrt_a(d, R, c, solve_sqrt_a(d_last, R, c, 0.0));
                        assert!(((s * s - a) / a).abs() < 1e-12, "a={a} jump from {d_last}");
                    }
                }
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
