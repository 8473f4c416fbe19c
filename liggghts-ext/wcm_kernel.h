// grit liggghts-ext: pure contact-law kernels of the weak cement model (WCM).
//
// No LIGGGHTS types here: plain functions of (R*, Y*, w, delta) so the LIGGGHTS
// contact models and any test can share them. The law is the one of grit's
// native kernel (DESIGN.md section 2, thesis eqs. 3.8 and 3.10 in standard JKR form):
//   Hertz: a = sqrt(R* delta), F = 4/3 Y* a^3 / R*
//   JKR:   delta(a) = a^2/R* - sqrt(2 pi w a / Y*),
//          F(a)     = 4 Y* a^3 / (3 R*) - sqrt(8 pi w Y* a^3)
//   point D (original JKR breaks): a_D^3 = pi w R*^2 / (8 Y*), delta_D = -3 a_D^2 / R*
//   point C (a bond breaks):       a_C^3 = 9 pi w R*^2 / (8 Y*), delta_C = -a_C^2 / (3 R*)
#ifndef GRIT_WCM_KERNEL_H
#define GRIT_WCM_KERNEL_H

#include <cmath>

namespace grit_wcm {

// Contact states kept in LIGGGHTS's contact history (value "wcm_state").
enum State { NONE = 0, JKR = 1, BOND = 2, HERTZ = 3 };

static const double PI = 3.14159265358979323846;
static const double SQRT_FIVE_OVER_SIX = 0.91287092917527685576161630466800355658790782499663875;

// JKR point D contact radius: a_D^3 = pi w R^2 / (8 Y).
inline double a_D(double reff, double yeff, double w) {
    return std::cbrt(PI * w * reff * reff / (8.0 * yeff));
}
// Overlap at point D: delta_D = -3 a_D^2 / R.
inline double delta_D(double reff, double yeff, double w) {
    const double a = a_D(reff, yeff, w);
    return -3.0 * a * a / reff;
}
// JKR point C contact radius: a_C^3 = 9 pi w R^2 / (8 Y).
inline double a_C(double reff, double yeff, double w) {
    return std::cbrt(9.0 * PI * w * reff * reff / (8.0 * yeff));
}
// Overlap at point C: delta_C = -a_C^2 / (3 R).
inline double delta_C(double reff, double yeff, double w) {
    const double a = a_C(reff, yeff, w);
    return -a * a / (3.0 * reff);
}

// Contact radius on the stable JKR branch (a >= a_D) for overlap delta >= delta_D.
// With s = sqrt(a): f(s) = s^4/R - c s - delta, c = sqrt(2 pi w / Y), is convex and
// increasing for s >= s_D, so Newton started right of the root converges monotonically.
// `a_guess` (the last contact radius, 0 if none) is used when it lies right of the root.
inline double jkr_contact_radius(double delta, double reff, double yeff, double w, double a_guess) {
    const double c = std::sqrt(2.0 * PI * w / yeff);
    const double s_d = std::sqrt(a_D(reff, yeff, w));
    double s;
    const double sg = std::sqrt(a_guess > 0.0 ? a_guess : 0.0);
    if (sg >= s_d && sg * sg * sg * sg / reff - c * sg - delta >= 0.0) {
        s = sg;
    } else {
        // s0 = (R max(delta,0))^(1/4) + (R c)^(1/3) satisfies f(s0) >= 0.
        s = std::sqrt(std::sqrt(reff * (delta > 0.0 ? delta : 0.0))) + std::cbrt(reff * c);
        if (s < s_d) s = s_d;
    }
    for (int it = 0; it < 100; ++it) {
        const double s3 = s * s * s;
        const double f = s3 * s / reff - c * s - delta;
        const double df = 4.0 * s3 / reff - c;
        if (!(df > 0.0)) break;  // at s_D exactly: root is s_D
        const double step = f / df;
        const double s_new = s - step;
        if (!(s_new < s) || s_new < s_d) {  // monotone from the right: stop when it stalls
            if (s_new < s_d) s = s_d;
            break;
        }
        s = s_new;
        if (step <= 1e-16 * s) break;
    }
    return s * s;
}

// Elastic JKR force (positive = repulsive) at contact radius a.
inline double jkr_force(double a, double reff, double yeff, double w) {
    const double a3 = a * a * a;
    return 4.0 * yeff * a3 / (3.0 * reff) - std::sqrt(8.0 * PI * w * yeff * a3);
}

// Elastic Hertz force at overlap delta >= 0; also returns a = sqrt(R delta).
inline double hertz_force(double delta, double reff, double yeff, double &a) {
    a = std::sqrt(reff * delta);
    return 4.0 / 3.0 * yeff * a * a * a / reff;
}

// Damping coefficient from restitution: beta = ln(e) / sqrt(ln(e)^2 + pi^2) (LIGGGHTS hertz).
inline double beta_from_restitution(double e) {
    const double l = std::log(e);
    return l / std::sqrt(l * l + PI * PI);
}

}  // namespace grit_wcm

#endif
