//! One coupling step (CFDEM's order): the model-A exchange from the particles and the fluid of
//! the last step, its forces to the DEM (constant for the next N DEM steps), one fluid step,
//! and the state that coupling.csv records.
use super::Production;
use crate::coupling::oscillation::{Oscillation, GROWTH, WINDOW};
use crate::coupling::{Exchange, FluidState, Particles};
use crate::dem::{DemBackend, Vec3};
use crate::error::{GritError, Result};
use crate::fluid::StepReport;
use crate::vec3::{norm, sub, ZERO};
use serde::Serialize;
use std::f64::consts::PI;
use std::time::{Duration, Instant};

/// One row of coupling.csv: the state at a coupling step (thesis Figs. 6.5, 6.10-6.12).
#[derive(Clone, Copy, Debug, Default, Serialize, serde::Deserialize)]
pub struct CouplingSample {
    pub time: f64,
    pub dem_step: u64,
    /// Mean velocity over the meshed outlet patch, Q_out / A_outlet(mesh) [m/s].
    pub outlet_velocity: f64,
    /// Q_out / (π r_hole²): the jet through the DEM hole [m/s].
    pub jet_velocity: f64,
    /// Largest |U| over the cells [m/s].
    pub u_max: f64,
    /// Superficial volume flux in through the inlet and out through the outlet [m^3/s].
    pub inlet_flux: f64,
    pub outlet_flux: f64,
    /// Mean |v_p| over all particles [m/s].
    pub mean_particle_velocity: f64,
    /// Mean |F| per particle over all particles [N].
    pub mean_drag: f64,
    pub mean_pressure: f64,
    pub mean_viscous: f64,
    /// Eq. 6.3 Courant number, mean and max over cells.
    pub courant_mean: f64,
    pub courant_max: f64,
    /// Particles below the top surface that lie in no cell.
    pub n_outside: usize,
    /// Particles above the top surface (in the outlet jet or on the top plate).
    pub n_above: usize,
    /// |fluid reaction + Σ particle drag| / Σ |particle drag| for the particles in the mesh,
    /// with the reaction Σ_c V_c (K_sl (U_s - U) + f_explicit) at the U of the exchange.
    pub drag_balance: f64,
    /// Fluid continuity error of the step.
    pub continuity: f64,
    /// Top wall height [m] and the vertical stress of the grains on it [Pa].
    pub top_wall_z: f64,
    pub top_stress: f64,
    /// Mean over the grains of |drag| / weight, and the largest upward fluid force (drag,
    /// -V∇p with its buoyancy, V∇·τ) over weight: a grain rises where the latter exceeds 1.
    pub mean_drag_over_weight: f64,
    pub max_uplift_over_weight: f64,
    /// Pressure-solver iterations of the step.
    pub p_iterations: usize,
    /// The oscillation watch's growth of the fluid velocity's change over the last 8
    /// coupling steps and the mean cosine between successive changes
    /// (src/coupling/oscillation.rs; 0 without the watch or before 24 steps).
    pub swing_growth: f64,
    pub swing_cosine: f64,
}

/// Wall time per part of the coupled stage.
#[derive(Clone, Copy, Debug, Default, Serialize, serde::Deserialize)]
pub struct StageTimers {
    pub exchange: Duration,
    pub fluid: Duration,
    /// CPU seconds of the calling thread in the exchange and the fluid step (all of their
    /// CPU time on a one-thread pool, as `grit bench` runs).
    pub coupling_cpu_s: f64,
}

impl Production {
    /// A growing oscillation of the exchange (src/coupling/oscillation.rs): with the adaptive
    /// rule, N halves from the next period on and stays at most that; with a fixed N, or at
    /// N = 1, the run stops.
    fn oscillating(&mut self, o: Oscillation, dem: &dyn DemBackend) -> Result<()> {
        let sign = format!(
            "the fluid velocity's change per coupling step, reversing (mean cosine between successive changes {:.2}), grew more than {GROWTH} x per {WINDOW} coupling steps in two windows in a row, at {} coupling steps in a row (the last window {:.1} x)",
            o.mean_cosine, o.held, o.growth
        );
        let period = self.interval as f64 * dem.dt();
        match &mut self.adaptive {
            Some(a) if self.interval > 1 => {
                let n = self.interval / 2;
                a.max = n;
                a.stats.oscillation_cuts += 1;
                self.interval = n;
                self.fluid.set_dt(n as f64 * dem.dt());
                eprintln!(
                    "warning: produce at t = {:.6e} s: {sign}; the adaptive coupling interval is now at most {n} (was {})",
                    dem.time(),
                    2 * n
                );
                Ok(())
            }
            _ => Err(GritError::Unstable {
                stage: "produce".into(),
                step: dem.step(),
                sign,
                cause: format!(
                    "the exchange oscillates with the coupling period ({period:.3e} s, N = {}): the grains' fluid forces, held for N DEM steps, lag the fluid their motion displaces, as in a viscous fluid through a dense bed",
                    self.interval
                ),
                fix: if self.interval > 1 {
                    format!(
                        "lower fluid.coupling_interval to {} or less, or set it to \"adaptive\" (which halves N when this happens)",
                        self.interval / 2
                    )
                } else {
                    "lower the produce stage's dem_dt (the coupling period is one DEM step)".into()
                },
            }),
        }
    }

    /// A watchdog's stop (an overlap, a NaN, a grain through a wall) after the RMS fluid
    /// velocity grew 5-fold or more within the last 16 coupling steps: a growth too fast for
    /// the oscillation watch to confirm, which its remedy names.
    pub(super) fn explain(&self, e: GritError) -> GritError {
        let grew = self
            .oscillation
            .as_ref()
            .and_then(|w| w.recent_speeds())
            .filter(|&(a, b, _)| b >= 5.0 * a && a > 0.0);
        match (e, grew) {
            (
                GritError::Unstable {
                    stage,
                    step,
                    sign,
                    cause,
                    fix,
                },
                Some((a, b, k)),
            ) => GritError::Unstable {
                stage,
                step,
                sign: format!(
                    "{sign}, after the RMS fluid velocity grew from {a:.3e} to {b:.3e} m/s over {k} coupling steps"
                ),
                cause: format!(
                    "{cause}; or the exchange is unstable at this coupling period ({:.3e} s, N = {})",
                    self.fluid.dt(),
                    self.interval
                ),
                fix: format!(
                    "{fix}; or lower fluid.coupling_interval (to {} or less)",
                    (self.interval / 4).max(1)
                ),
            },
            (e, _) => e,
        }
    }

    /// One coupling step: exchange, forces to the DEM, one fluid step.
    pub(super) fn couple(&mut self, dem: &mut dyn DemBackend) -> Result<CouplingSample> {
        let t0 = Instant::now();
        let cpu0 = crate::cpu::thread_seconds();
        self.follow_wall(dem)?;
        let ex: Exchange = {
            let mesh = self.fluid.mesh();
            self.coupler.exchange(
                mesh,
                Particles {
                    x: dem.positions(),
                    v: dem.velocities(),
                    r: dem.radii(),
                },
                FluidState::of_vof(self.fluid.as_ref()),
            )
        };
        // Momentum balance of the drag at the U of the exchange.
        let drag_balance = {
            let mesh = self.fluid.mesh();
            let u = self.fluid.u();
            let f = &ex.fields;
            let mut reaction = [0.0; 3];
            for c in 0..mesh.n_cells() {
                let v = mesh.cell_volumes[c];
                for k in 0..3 {
                    reaction[k] +=
                        v * (f.ksl[c] * (f.u_p_avg[c][k] - u[c][k]) + f.f_explicit[c][k]);
                }
            }
            let mut sum = [0.0; 3];
            let mut mag = 0.0;
            for (i, d) in ex.drag.iter().enumerate() {
                if ex.cell[i].is_some() {
                    for k in 0..3 {
                        sum[k] += d[k];
                    }
                    mag += (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                }
            }
            let res = ((reaction[0] + sum[0]).powi(2)
                + (reaction[1] + sum[1]).powi(2)
                + (reaction[2] + sum[2]).powi(2))
            .sqrt();
            if mag > 0.0 {
                res / mag
            } else {
                0.0
            }
        };
        let mut forces = ex.total();
        let mut drag = ex.drag.clone();
        let mut pres = ex.pressure.clone();
        let n_above = self.outlet_jet_forces(dem, &ex.cell, &mut forces, &mut drag, &mut pres);
        let n_outside = ex.stats.n_outside.saturating_sub(n_above);
        if self.drag_per_dem_step {
            // The DEM evaluates the drag of the grains in the mesh at every step (the jet's
            // grains, outside it, keep theirs in the held force).
            let u = self.fluid.u();
            let u_at: Vec<Vec3> = ex.cell.iter().map(|c| c.map_or(ZERO, |c| u[c])).collect();
            for (f, d) in forces.iter_mut().zip(&ex.drag) {
                *f = sub(*f, *d);
            }
            dem.set_grain_drag(&ex.beta, &u_at)?;
        }
        dem.set_external_forces(&forces)?;
        if let Some(a) = &mut self.adaptive {
            // The next period's N, and the fluid steps over it.
            self.interval = a.pick(
                self.fluid.mesh(),
                dem.dt(),
                dem.velocities(),
                &ex.cell,
                self.fluid.u(),
            );
            self.fluid.set_dt(self.interval as f64 * dem.dt());
        }
        let div_tau_s = self.fluid.viscous_stress_time().as_secs_f64();
        if self
            .viscous_skip
            .observe(&ex.drag, &ex.pressure, &ex.viscous, &ex.cell, div_tau_s)
        {
            self.params.viscous_force = false;
            self.coupler.params.viscous_force = false;
            self.fluid.set_viscous_stress(false);
        }
        let t1 = Instant::now();
        self.timers.exchange += t1 - t0;
        if self.coupling_steps == 0 {
            if let Some(tp) = &mut self.two_phase {
                // Σ ε α V and Σ ε (1 - α) V with the first exchange's void fraction.
                let m = self.fluid.mesh();
                let a = self.fluid.alpha().unwrap_or(&[]);
                for c in 0..m.n_cells() {
                    let v = ex.fields.eps[c] * m.cell_volumes[c];
                    let a = a.get(c).copied().unwrap_or(1.0);
                    tp.volumes_start[0] += v * a;
                    tp.volumes_start[1] += v * (1.0 - a);
                }
            }
        }
        let rep: StepReport = self.fluid.step(&ex.fields)?;
        if let Some(o) = self
            .oscillation
            .as_mut()
            .and_then(|w| w.observe(self.fluid.u()))
        {
            self.oscillating(o, dem)?;
        }
        self.timers.fluid += t1.elapsed();
        self.timers.coupling_cpu_s += crate::cpu::thread_seconds() - cpu0;
        if let Some(tp) = &mut self.two_phase {
            self.last_cut = Some(tp.cuts.sample(self.fluid.as_ref())?);
            if let Some(a) = self.fluid.alpha() {
                let (lo, hi) = a.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |r, &x| {
                    (r.0.min(x), r.1.max(x))
                });
                tp.alpha_range = if self.coupling_steps == 0 {
                    (lo, hi)
                } else {
                    (tp.alpha_range.0.min(lo), tp.alpha_range.1.max(hi))
                };
            }
        }
        self.coupling_steps += 1;
        self.last_eps.clone_from(&ex.fields.eps);
        self.last_us.clone_from(&ex.fields.u_p_avg);
        let np = dem.ids().len().max(1) as f64;
        let mean = |v: &[Vec3]| {
            v.iter()
                .map(|f| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt())
                .sum::<f64>()
                / np
        };
        let g = norm(self.gravity);
        let (mut drag_w, mut uplift_w) = (0.0, f64::NEG_INFINITY);
        if g > 0.0 {
            for (i, m) in dem.masses().iter().enumerate() {
                let w = m * g;
                drag_w += norm(drag[i]) / w;
                let f = forces[i];
                uplift_w = uplift_w.max(
                    -(f[0] * self.gravity[0] + f[1] * self.gravity[1] + f[2] * self.gravity[2])
                        / (g * w),
                );
            }
        }
        let top_wall_z = Self::z_wall(dem);
        let q = self.fluid.patch_outflow("outlet").0;
        let q_in = -self.fluid.patch_outflow("inlet").0;
        self.flow_volumes[0] += q_in * self.fluid.dt();
        self.flow_volumes[1] += q * self.fluid.dt();
        let u_max = self
            .fluid
            .u()
            .iter()
            .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
            .fold(0.0, f64::max);
        if !u_max.is_finite() {
            return Err(GritError::Unstable {
                stage: "produce".into(),
                step: dem.step(),
                sign: "the fluid velocity is NaN or infinite".into(),
                cause: "the fluid step diverged".into(),
                fix: format!(
                    "lower fluid.coupling_interval (CFD dt now {:.3e} s, Courant max {:.3e})",
                    self.fluid.dt(),
                    rep.courant_max
                ),
            });
        }
        let s = CouplingSample {
            time: dem.time(),
            dem_step: dem.step(),
            outlet_velocity: q / self.outlet_area_mesh,
            jet_velocity: q / (PI * self.opening.hole_radius * self.opening.hole_radius),
            u_max,
            inlet_flux: q_in,
            outlet_flux: q,
            mean_particle_velocity: mean(dem.velocities()),
            mean_drag: mean(&drag),
            mean_pressure: mean(&pres),
            mean_viscous: mean(&ex.viscous),
            courant_mean: rep.courant_mean,
            courant_max: rep.courant_max,
            n_outside,
            n_above,
            drag_balance,
            continuity: rep.continuity_error,
            p_iterations: rep.p_iterations,
            top_wall_z,
            top_stress: dem.top_force() / self.loaded_area,
            mean_drag_over_weight: drag_w / np,
            max_uplift_over_weight: uplift_w.max(0.0),
            swing_growth: self.oscillation.as_ref().map_or(0.0, |w| w.growth),
            swing_cosine: self.oscillation.as_ref().map_or(0.0, |w| w.cosine),
        };
        self.last_sample = s;
        self.last_drag = drag;
        self.last_pressure = pres;
        Ok(s)
    }
}
