//! Annular rings around the sample axis (Fig. 5.3): per ring the particle count, porosity
//! (Eqs. 5.5-5.6) and the mean bond, contact and total contact numbers (Eqs. 5.1-5.3).
use crate::dem::{ContactCounts, Vec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Rings of equal width from the axis out to the sample radius, between two heights.
#[derive(Clone, Copy, Debug)]
pub struct RingGeometry {
    pub width: f64,
    pub radius: f64,
    pub z_bottom: f64,
    pub z_top: f64,
}

impl RingGeometry {
    pub fn count(&self) -> usize {
        (self.radius / self.width - 1e-9).ceil().max(1.0) as usize
    }
    /// Volume of ring i [m^3] (the outermost ring stops at the sample radius).
    pub fn volume(&self, i: usize) -> f64 {
        let r0 = i as f64 * self.width;
        let r1 = ((i + 1) as f64 * self.width).min(self.radius);
        PI * (r1 * r1 - r0 * r0) * (self.z_top - self.z_bottom)
    }
    /// Ring index of a centre, if inside the sample.
    pub fn ring_of(&self, x: Vec3) -> Option<usize> {
        let rho = (x[0] * x[0] + x[1] * x[1]).sqrt();
        if rho >= self.radius || x[2] < self.z_bottom || x[2] > self.z_top {
            return None;
        }
        Some(((rho / self.width) as usize).min(self.count() - 1))
    }
}

/// Ring width of a case: `output.ring_width`, else `output.ring_width_r` penetrometer radii,
/// else a tenth of the sample radius.
pub fn ring_width(case: &crate::case::Case, radius: f64) -> f64 {
    match (&case.penetrometer, case.output.ring_width) {
        (_, Some(w)) => w,
        (Some(p), None) => case.output.ring_width_r * p.inradius,
        (None, None) => (radius / 10.0).max(f64::MIN_POSITIVE),
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RingRow {
    pub ring: usize,
    pub r_inner: f64,
    pub r_outer: f64,
    pub count: usize,
    /// phi_i = (V_i - V_p^i) / V_i, Eq. (5.6).
    pub porosity: f64,
    /// Eq. (5.1).
    pub n_b: f64,
    /// Eq. (5.2).
    pub n_c: f64,
    /// Eq. (5.3).
    pub n_t: f64,
}

/// Statistics per ring. A particle belongs to the ring that holds its centre (Eq. 5.5).
pub fn ring_stats(
    geo: &RingGeometry,
    x: &[Vec3],
    r: &[f64],
    counts: &ContactCounts,
) -> Vec<RingRow> {
    let nr = geo.count();
    let mut n = vec![0usize; nr];
    let mut vp = vec![0.0; nr];
    let mut nb = vec![0u64; nr];
    let mut nc = vec![0u64; nr];
    for i in 0..x.len() {
        if let Some(k) = geo.ring_of(x[i]) {
            n[k] += 1;
            vp[k] += 4.0 / 3.0 * PI * r[i].powi(3);
            nb[k] += counts.n_b[i] as u64;
            nc[k] += counts.n_c[i] as u64;
        }
    }
    (0..nr)
        .map(|k| {
            let mean = |s: u64| {
                if n[k] > 0 {
                    s as f64 / n[k] as f64
                } else {
                    0.0
                }
            };
            let v = geo.volume(k);
            RingRow {
                ring: k + 1,
                r_inner: k as f64 * geo.width,
                r_outer: ((k + 1) as f64 * geo.width).min(geo.radius),
                count: n[k],
                porosity: (v - vp[k]) / v,
                n_b: mean(nb[k]),
                n_c: mean(nc[k]),
                n_t: mean(nb[k] + nc[k]),
            }
        })
        .collect()
}

/// Mean N_b per size class (Table 5-3); classes without particles give NaN.
pub fn class_bonds(class: &[u16], n_classes: usize, counts: &ContactCounts) -> Vec<f64> {
    let mut sum = vec![0u64; n_classes];
    let mut n = vec![0u64; n_classes];
    for (i, &c) in class.iter().enumerate() {
        if (c as usize) < n_classes {
            sum[c as usize] += counts.n_b[i] as u64;
            n[c as usize] += 1;
        }
    }
    sum.iter()
        .zip(&n)
        .map(|(&s, &k)| if k > 0 { s as f64 / k as f64 } else { f64::NAN })
        .collect()
}

/// Coordination number: mean N_t = N_b + N_c over all particles (thesis 6.5).
pub fn coordination_number(counts: &ContactCounts) -> f64 {
    let n = counts.n_b.len();
    if n == 0 {
        return 0.0;
    }
    counts
        .n_b
        .iter()
        .zip(&counts.n_c)
        .map(|(&b, &c)| (b + c) as f64)
        .sum::<f64>()
        / n as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn porosity_of_one_particle_per_ring_is_exact() {
        let geo = RingGeometry {
            width: 1.0,
            radius: 2.5,
            z_bottom: 0.0,
            z_top: 1.0,
        };
        assert_eq!(geo.count(), 3);
        let x = vec![
            [0.5, 0.0, 0.5],
            [0.0, 1.5, 0.5],
            [2.2, 0.0, 0.5],
            [3.0, 0.0, 0.5],
        ];
        let r = vec![0.1; 4];
        let c = ContactCounts {
            n_b: vec![2, 4, 0, 9],
            n_c: vec![1, 0, 3, 9],
        };
        let rows = ring_stats(&geo, &x, &r, &c);
        let vp = 4.0 / 3.0 * PI * 1e-3;
        assert!((rows[0].porosity - (1.0 - vp / PI)).abs() < 1e-12);
        assert!((rows[2].porosity - (1.0 - vp / (PI * (6.25 - 4.0)))).abs() < 1e-12);
        assert_eq!((rows[0].n_b, rows[0].n_c, rows[2].n_t), (2.0, 1.0, 3.0));
    }
}
