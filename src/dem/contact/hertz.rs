//! Hertz normal contact, thesis Eq. (3.8).

/// Contact radius a = sqrt(R* delta) [m] for overlap `delta` >= 0.
#[inline]
pub fn contact_radius(delta: f64, r_eff: f64) -> f64 {
    (r_eff * delta).sqrt()
}

/// Elastic normal force [N] at contact radius `a` (1/R* given), positive = repulsive.
// Thesis (3.8): F = 4/3 Y* sqrt(R*) delta^1.5 = 4/3 Y* a^3 / R*
#[inline(always)]
pub fn force(a: f64, inv_r_eff: f64, y_eff: f64) -> f64 {
    4.0 / 3.0 * y_eff * a * a * a * inv_r_eff
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn hertz_force_matches_eq_3_8() {
        let (r, y, d) = (1e-4, 3.8e10, 2e-7);
        let f = force(contact_radius(d, r), 1.0 / r, y);
        let expect = 4.0 / 3.0 * y * r.sqrt() * d.powf(1.5);
        assert!(((f - expect) / expect).abs() < 1e-12);
    }
}
