//! Skip the viscous force V_p ∇·τ (thesis Eq. 3.4) where it is measured to be negligible (the
//! thesis found it under 1.5 % of the total fluid force).
//!
//! With `fluid.viscous_force` left out, the first [`WINDOW`] coupling steps compute it; at
//! each, the share Σ_i |F_visc,i| / Σ_i |F_drag,i + F_press,i + F_visc,i| over the particles in
//! the mesh is measured. When the largest share of the window stays below
//! `fluid.viscous_threshold`, the force is dropped for the rest of the stage and the fluid
//! stops computing ∇·τ. The decision is taken once: a flow whose viscous share grows later is
//! not re-checked (force the term with `viscous_force = true`). The time saved is the measured
//! cost of ∇·τ per fluid step in the window times the fluid steps without it.
use crate::vec3::Vec3;
use serde::Serialize;

/// Coupling steps measured before deciding.
pub const WINDOW: u64 = 10;

/// The decision and its measured figures (summary.json `skips`).
#[derive(Clone, Debug, Default, Serialize, serde::Deserialize)]
pub struct ViscousSkip {
    /// The case's `fluid.viscous_force` (None: decide by measurement).
    pub forced: Option<bool>,
    pub threshold: f64,
    /// Coupling steps measured and the largest share seen in them.
    pub measured_steps: u64,
    pub max_share: f64,
    /// Whether the term was dropped, and at which coupling step.
    pub skipped: bool,
    pub skipped_after_step: Option<u64>,
    /// Fluid steps that ran without ∇·τ.
    pub steps_without: u64,
    /// Measured seconds of ∇·τ per fluid step in the window, times `steps_without`.
    pub saved_s: f64,
    /// Measured seconds of ∇·τ over the window.
    pub window_s: f64,
}

impl ViscousSkip {
    pub fn new(forced: Option<bool>, threshold: f64) -> Self {
        ViscousSkip {
            forced,
            threshold,
            ..Default::default()
        }
    }

    /// Whether the viscous force is computed at the start of the stage.
    pub fn initially_on(&self) -> bool {
        self.forced.unwrap_or(true)
    }

    /// Record one coupling step's forces (`cell[i]` None: outside the mesh) and the fluid's
    /// total ∇·τ time so far. Returns true when the term is to be dropped from now on.
    pub fn observe(
        &mut self,
        drag: &[Vec3],
        pressure: &[Vec3],
        viscous: &[Vec3],
        cell: &[Option<usize>],
        div_tau_s: f64,
    ) -> bool {
        if self.skipped {
            self.steps_without += 1;
            self.saved_s = self.steps_without as f64 * self.window_s / WINDOW as f64;
            return false;
        }
        if self.forced.is_some() || self.measured_steps >= WINDOW {
            return false;
        }
        let norm = |a: Vec3| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        let (mut visc, mut total) = (0.0, 0.0);
        for i in 0..viscous.len() {
            if cell[i].is_none() {
                continue;
            }
            visc += norm(viscous[i]);
            total += norm([
                drag[i][0] + pressure[i][0] + viscous[i][0],
                drag[i][1] + pressure[i][1] + viscous[i][1],
                drag[i][2] + pressure[i][2] + viscous[i][2],
            ]);
        }
        let share = if total > 0.0 { visc / total } else { 0.0 };
        self.max_share = self.max_share.max(share);
        self.measured_steps += 1;
        if self.measured_steps == WINDOW && self.max_share < self.threshold {
            self.skipped = true;
            self.skipped_after_step = Some(self.measured_steps);
            self.window_s = div_tau_s;
            return true;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The share is Σ|F_visc| / Σ|F_total|, computed by hand here for two particles.
    #[test]
    fn drops_a_small_share_after_the_window_and_keeps_a_large_one() {
        let drag = [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        let pres = [[0.0; 3], [0.0; 3]];
        let cell = [Some(0), Some(0)];
        // |visc| = 0.005 and 0.01: share = 0.015 / (1.005 + 2.01) = 0.004975.
        let visc = [[0.005, 0.0, 0.0], [0.0, 0.01, 0.0]];
        let mut s = ViscousSkip::new(None, 0.01);
        for k in 1..WINDOW {
            assert!(!s.observe(&drag, &pres, &visc, &cell, 0.0), "step {k}");
        }
        assert!(s.observe(&drag, &pres, &visc, &cell, 1.0));
        assert!(
            (s.max_share - 0.015 / 3.015).abs() < 1e-12,
            "{}",
            s.max_share
        );
        // Two more fluid steps without: 2 x 1.0 s / WINDOW.
        s.observe(&drag, &pres, &visc, &cell, 1.0);
        s.observe(&drag, &pres, &visc, &cell, 1.0);
        assert_eq!(s.steps_without, 2);
        assert!((s.saved_s - 2.0 / WINDOW as f64).abs() < 1e-12);
        // A share of 0.1 / 1.1 = 9 %: kept. A forced term is never measured.
        let big = [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0]];
        for forced in [None, Some(true)] {
            let mut s = ViscousSkip::new(forced, 0.01);
            for _ in 0..2 * WINDOW {
                assert!(!s.observe(&drag, &pres, &big, &cell, 0.0));
            }
            assert!(!s.skipped);
        }
    }
}
