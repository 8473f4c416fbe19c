//! Watch for an exchange that oscillates with the coupling period and grows.
//!
//! The forces a coupling step gives the grains (Di Felice drag, -V_p ∇p) come from the fluid
//! of the last fluid step, which the grains' velocities of the step before drove (CFDEM's
//! order), and they stay constant for N DEM steps. Where the grains' drag relaxation time is
//! short against the period, as for heavy oil in a packed bed (with ∂ε/∂t the pressure of the
//! fluid the grains displace acts back on them), this lagged feedback over-corrects: the fluid
//! velocity swings back and forth with a period of a few coupling steps and grows until the
//! contacts fail. Measured on the mini heavy-oil sample (docs/measurements.md): at 2e-8 s DEM
//! steps N = 30 decays, N = 40 and 50 grow; without ∂ε/∂t N = 50 decays and N = 100 grows. A
//! one-cell stability bound (a closed column of the cell's ε and K_sl) lands in that range for
//! the bed's lower void fractions but is 15 x too strict for its most compact cell, so grit
//! watches the oscillation itself instead of predicting it.
//!
//! At every coupling step the change of the fluid velocity over the step, ΔU (all cells), is
//! compared with the last one. Over the last three windows of [`WINDOW`] coupling steps each:
//! the RMS of |ΔU| per window, and the mean cosine between successive changes over the last
//! two (a smooth acceleration has cosines near 1, a swing near 0 or -1). The exchange
//! oscillates and grows when, at [`HOLD`] coupling steps in a row, its changes reverse (mean
//! cosine below [`MAX_COSINE`]), the last window's RMS change is above [`FLOOR`] of the RMS
//! velocity, and each window's RMS change exceeds [`GROWTH`] x the one before it. An event (a
//! grain leaving, the packing giving way under the servo) raises one window against the one
//! before; it does not raise two in a row unless it grows for longer than a window.
//! Thresholds from the mini heavy-oil runs (docs/measurements.md): the oscillation at N = 25
//! that grew from 0.06 to 6 m/s grew 1.44 x per window; a stable run at N = 10 never held
//! 1.2 x per window for more than 4 steps, even with one window; the servo test's packing
//! giving way (tests/produce.rs) raised one window 3.9 x, which with one window held 9 steps
//! stopped it, and with two windows in a row does not (with [`FLOOR`] at 1e-4 either). The
//! floor, 1 % of the RMS velocity, is a choice: a swing smaller than that harms nothing yet.
use crate::vec3::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Coupling steps per window (two periods of the slowest oscillation measured).
pub const WINDOW: usize = 8;
/// Growth per window that counts.
pub const GROWTH: f64 = 1.2;
/// Coupling steps in a row at which two windows in a row grew.
pub const HOLD: usize = 4;
/// Largest mean cosine between successive changes of an oscillation.
pub const MAX_COSINE: f64 = 0.5;
/// Smallest RMS change, relative to the RMS velocity, that counts.
pub const FLOOR: f64 = 1e-2;

/// A growing oscillation, as found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Oscillation {
    /// Growth of the RMS change over the last [`WINDOW`] coupling steps against the
    /// [`WINDOW`] before.
    pub growth: f64,
    /// Mean cosine between successive changes over the last 2 x [`WINDOW`] steps.
    pub mean_cosine: f64,
    /// Coupling steps in a row at which the growth counted ([`HOLD`]).
    pub held: usize,
}

/// One coupling step's change: |ΔU|², |U|² and the cosine with the change before.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct Change {
    size2: f64,
    u2: f64,
    cosine: f64,
}

/// The watch's state between coupling steps (a checkpoint keeps it).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct OscillationWatch {
    last_u: Vec<Vec3>,
    last_change: Vec<Vec3>,
    /// The last 3 x [`WINDOW`] changes, oldest first.
    changes: VecDeque<Change>,
    /// Coupling steps in a row at which two windows in a row grew.
    held: usize,
    /// The last step's growth and mean cosine (0 until three windows are in): coupling.csv's
    /// `swing_growth` and `swing_cosine`.
    pub growth: f64,
    pub cosine: f64,
}

fn dot(a: &[Vec3], b: &[Vec3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| x[0] * y[0] + x[1] * y[1] + x[2] * y[2])
        .sum()
}

impl OscillationWatch {
    /// The fluid velocity `u` (per cell) after a coupling step's fluid step; Some when the
    /// exchange oscillates and grows (the watch then starts over).
    pub fn observe(&mut self, u: &[Vec3]) -> Option<Oscillation> {
        if self.last_u.len() != u.len() {
            *self = OscillationWatch {
                last_u: u.to_vec(),
                ..Default::default()
            };
            return None;
        }
        let change: Vec<Vec3> = u
            .iter()
            .zip(&self.last_u)
            .map(|(a, b)| [a[0] - b[0], a[1] - b[1], a[2] - b[2]])
            .collect();
        let size2 = dot(&change, &change);
        let before = dot(&self.last_change, &self.last_change);
        let cosine = if self.last_change.len() == change.len() && size2 > 0.0 && before > 0.0 {
            dot(&change, &self.last_change) / (size2 * before).sqrt()
        } else {
            1.0
        };
        self.last_u.copy_from_slice(u);
        self.last_change = change;
        if self.changes.len() == 3 * WINDOW {
            self.changes.pop_front();
        }
        self.changes.push_back(Change {
            size2,
            u2: dot(u, u),
            cosine,
        });
        if self.changes.len() < 3 * WINDOW {
            return None;
        }
        let all: Vec<Change> = self.changes.iter().copied().collect();
        let mean =
            |w: &[Change], f: fn(&Change) -> f64| w.iter().map(f).sum::<f64>() / w.len() as f64;
        let rms: Vec<f64> = all
            .chunks(WINDOW)
            .map(|w| mean(w, |c| c.size2).sqrt())
            .collect();
        let last = &all[2 * WINDOW..];
        let growth = rms[2] / rms[1];
        let mean_cosine = mean(&all[WINDOW..], |c| c.cosine);
        (self.growth, self.cosine) = (growth, mean_cosine);
        let grows = growth > GROWTH
            && rms[1] > GROWTH * rms[0]
            && mean_cosine < MAX_COSINE
            && rms[2] > FLOOR * mean(last, |c| c.u2).sqrt();
        self.held = if grows { self.held + 1 } else { 0 };
        if self.held < HOLD {
            return None;
        }
        let found = Oscillation {
            growth,
            mean_cosine,
            held: self.held,
        };
        self.restart();
        Some(found)
    }

    /// The RMS fluid velocity at the oldest and the newest of the last 3 x [`WINDOW`]
    /// coupling steps, and the steps between them (None before two steps).
    pub fn recent_speeds(&self) -> Option<(f64, f64, usize)> {
        let (first, last) = (self.changes.front()?, self.changes.back()?);
        let n = self.last_u.len().max(1) as f64;
        let rms = |c: &Change| (c.u2 / n).sqrt();
        (self.changes.len() > 1).then(|| (rms(first), rms(last), self.changes.len() - 1))
    }

    /// Start over from the next fluid step (after the coupling period changed).
    pub fn restart(&mut self) {
        *self = OscillationWatch {
            last_u: std::mem::take(&mut self.last_u),
            ..Default::default()
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feed the watch U_k = base (0.1 + 1e-3 trend^k) + 1e-3 ρ^k cos(k θ) · shape over
    /// `steps` steps; the coupling step at which it reports, if any.
    fn first_report(rho: f64, theta: f64, trend: f64, steps: u32) -> Option<(u32, Oscillation)> {
        let mut w = OscillationWatch::default();
        let shape = [[1.0, -0.5, 0.2], [0.3, 0.8, -1.0], [-0.7, 0.1, 0.4]];
        for k in 0..steps {
            let a = 1e-3 * rho.powi(k as i32) * (k as f64 * theta).cos();
            let base = 0.1 + 1e-3 * trend.powi(k as i32);
            let u: Vec<Vec3> = shape
                .iter()
                .map(|s| [base + a * s[0], a * s[1], base * 0.5 + a * s[2]])
                .collect();
            if let Some(o) = w.observe(&u) {
                return Some((k, o));
            }
        }
        None
    }

    /// A swing with a period of 2 or 4 coupling steps growing 10 % per step (2.1 x per
    /// window) or 40 % (15 x) is found once two windows in a row have grown for [`HOLD`]
    /// steps; decaying or steady swings are not, nor one growing 2 % per step (1.17 x per
    /// window, below [`GROWTH`]), nor a jump or a burst of a few steps in a steady swing, nor
    /// a flow accelerating as fast, nor round-off.
    #[test]
    fn finds_growing_swings_and_nothing_else() {
        let w = WINDOW as u32;
        for theta in [std::f64::consts::PI, std::f64::consts::FRAC_PI_2] {
            for rho in [1.1, 1.4] {
                // Step 0 has no change; three windows are in at step 3 W.
                let (k, o) = first_report(rho, theta, 1.0, 200).expect("growing swing");
                assert_eq!((k, o.held), (3 * w + HOLD as u32 - 1, HOLD), "found at {k}");
                let per_window = rho.powi(w as i32);
                assert!(
                    (o.growth / per_window - 1.0).abs() < 0.1,
                    "growth {}",
                    o.growth
                );
                assert!(o.mean_cosine < MAX_COSINE);
            }
            for rho in [0.95, 1.0, 1.02] {
                assert_eq!(first_report(rho, theta, 1.0, 400), None, "rho {rho}");
            }
        }
        // A burst of 5 steps, 20 x the swing, reversing, at step 50 of a steady swing.
        let mut w = OscillationWatch::default();
        for k in 0..200 {
            let s = if k % 2 == 0 { 1.0 } else { -1.0 };
            let a = 1e-3 * s * if (50..55).contains(&k) { 20.0 } else { 1.0 };
            assert_eq!(w.observe(&[[0.1 + a, -a, 0.0]]), None, "step {k}");
        }
        // One jump of 20 x the swing, at step 50, in a steady swing.
        let mut w = OscillationWatch::default();
        for k in 0..200 {
            let a = 1e-3 * if k % 2 == 0 { 1.0 } else { -1.0 };
            let jump = if k >= 50 { 2e-2 } else { 0.0 };
            assert_eq!(w.observe(&[[0.1 + a + jump, -a, 0.0]]), None, "step {k}");
        }
        // The flow accelerating 40 % per step with a steady swing on it: the changes grow as
        // fast as the fast swing's, but they point one way (cosine near 1).
        let accelerating = first_report(1.0, std::f64::consts::PI, 1.4, 60);
        assert_eq!(accelerating, None);
        // Round-off: a swing of 1e-12 of U that grows does not count.
        let mut w = OscillationWatch::default();
        for k in 0..64 {
            let a = 1e-16 * 1.1f64.powi(k) * if k % 2 == 0 { 1.0 } else { -1.0 };
            assert_eq!(w.observe(&[[0.1 + a, 0.0, 0.0]]), None);
        }
    }
}
