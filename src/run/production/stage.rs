//! The produce stage as `grit run` drives it: the coupling loop with the stage's files, the
//! driver's watchdogs, periodic outputs and progress around the DEM steps, then the final files
//! and the stage's part of summary.json. And the stages before it, for the benchmarks.
use super::outputs::{KeptSeries, StageSeries};
use super::{CouplingHooks, Production, ProductionSummary, StepEvents};
use crate::case::{Case, ProduceStage, Stage};
use crate::dem::{DemBackend, DemSeconds, NativeDem};
use crate::error::{decode_state, encode_state, GritError, Result};
use crate::run::driver::{Driver, Duties};
use crate::run::{RunOptions, RunSummary};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::time::Instant;

const WHO: &str = "produce stage";

/// Largest Courant number, drag balance, fluid speed and mean particle speed over the
/// coupling steps so far.
#[derive(Clone, Copy, Default, Serialize, Deserialize)]
struct Maxima {
    courant: f64,
    balance: f64,
    u: f64,
    vp: f64,
}

/// Wall-clock, DEM and transfer seconds of the stage [s].
#[derive(Clone, Copy, Default, Serialize, Deserialize)]
struct Spent {
    wall: f64,
    dem: f64,
    transfer: f64,
}

/// The stage's clock: what it spent before a resume, and since.
struct Clock {
    before: Spent,
    wall0: Instant,
    dem0: DemSeconds,
}

impl Clock {
    fn start(before: Spent, dem: &dyn DemBackend) -> Self {
        Clock {
            before,
            wall0: Instant::now(),
            dem0: dem.seconds(),
        }
    }
    fn spent(&self, dem: &dyn DemBackend) -> Spent {
        let s = dem.seconds();
        Spent {
            wall: self.before.wall + self.wall0.elapsed().as_secs_f64(),
            dem: self.before.dem + (s.total - self.dem0.total).max(0.0),
            transfer: self.before.transfer + (s.transfer - self.dem0.transfer).max(0.0),
        }
    }
}

/// `grit run`'s side of the coupling loop: the stage's series and fluid VTK files as the loop
/// goes, and the driver's duties between the DEM steps.
struct StageHooks<'d, 'a> {
    driver: &'d mut Driver<'a>,
    duties: Duties,
    series: StageSeries,
    dir: PathBuf,
    /// Coupling steps between two rows of coupling.csv (`series_every`) and between two fluid
    /// VTK files (`fluid_vtk_every`, 0: the first and the last only).
    series_every: u64,
    vtk_every: u64,
    /// DEM steps between two points of the ring series (rings_time.csv, the ring plots).
    rings_every: u64,
    max: Maxima,
    clock: Clock,
}

impl CouplingHooks for StageHooks<'_, '_> {
    fn dem(&mut self) -> &mut dyn DemBackend {
        self.driver.dem.as_mut()
    }

    fn before_steps(&mut self, step: u64, ev: &StepEvents, prod: &Production) -> Result<u64> {
        let d = &mut *self.driver;
        let coupled = ev.sample.is_some();
        if let Some(s) = &ev.sample {
            let m = &mut self.max;
            m.courant = m.courant.max(s.courant_max);
            m.balance = m.balance.max(s.drag_balance);
            m.u = m.u.max(s.u_max);
            m.vp = m.vp.max(s.mean_particle_velocity);
        }
        let k = prod.coupling_steps;
        let every = self.series_every;
        if ev.sand_changed || (coupled && (k - 1).is_multiple_of(every)) {
            self.series.sand_row(&prod.sand_row(d.dem.as_ref()))?;
        }
        if let Some(s) = ev.sample.as_ref().filter(|_| (k - 1).is_multiple_of(every)) {
            self.series.coupling_row(s, prod)?;
        }
        if coupled && (k == 1 || (self.vtk_every > 0 && k.is_multiple_of(self.vtk_every))) {
            let path = self
                .dir
                .join("vtk")
                .join(format!("fluid_{:09}_produce.vtk", d.dem.step()));
            prod.write_fluid_vtk(&path, &format!("grit fluid t={:.6e}", d.dem.time()))?;
            d.out.fluid_written(d.dem.time(), &path)?;
        }
        let rings_every = self.rings_every;
        if step.is_multiple_of(rings_every) {
            if let Some(rows) = prod.fluid_ring_rows(&d.ring_geometry()) {
                self.series.fluid_rings(d.dem.time(), &rows)?;
            }
            self.series.rings(d.dem.time(), d.rings_now()?);
        }
        Ok((rings_every - step % rings_every).min(d.steps_to_duty(&self.duties, step)))
    }

    fn after_steps(&mut self, from: u64, to: u64, prod: &Production) -> Result<()> {
        let StageHooks {
            driver,
            duties,
            series,
            max,
            clock,
            ..
        } = self;
        let spent = clock.spent(driver.dem.as_ref());
        driver.after_steps(duties, from, to, &mut || {
            let kept = series.flush()?;
            let Some(state) = prod.save_state() else {
                return Err(GritError::Backend {
                    backend: WHO.into(),
                    message: "the fluid backend keeps no checkpoint state".into(),
                });
            };
            encode_state(WHO, &(state?, kept, *max, spent)).map(Some)
        })
    }
}

impl<'a> Driver<'a> {
    /// The produce stage (thesis Ch. 5.3 and 6.2).
    pub(in crate::run) fn produce(
        &mut self,
        stage: &ProduceStage,
        notes: &mut Vec<String>,
    ) -> Result<u64> {
        let case = self.case;
        let fc = case
            .fluid
            .as_ref()
            .expect("validated: produce needs [fluid]");
        // A resumed run continues from the stage's state in its checkpoint; the DEM has its
        // step size, open outlet and servo, and the summary and notes their opening entries.
        let resumed = self.stage_state.take();
        let opening = resumed.is_none();
        if let (Some(dt), true) = (stage.dem_dt, opening) {
            self.dem.set_dt(dt)?;
        }
        let dem_dt = self.dem.dt();
        if opening && dem_dt > 0.2 * self.summary.rayleigh_time {
            let w = format!(
                "produce: DEM dt {dem_dt:.3e} s is {:.3} x the Rayleigh time (> 0.2)",
                dem_dt / self.summary.rayleigh_time
            );
            eprintln!("warning: {w}");
            self.summary.warnings.push(w);
        }
        let total = match (stage.duration, stage.steps) {
            (_, Some(s)) => s,
            (Some(d), None) => (d / dem_dt).round().max(1.0) as u64,
            _ => unreachable!("validated"),
        };
        let (mut prod, kept) = match resumed {
            Some(bytes) => {
                let (state, kept, max, spent): (Vec<u8>, KeptSeries, Maxima, Spent) =
                    decode_state(WHO, &bytes)?;
                let prod = Production::resume(case, fc, stage, self.dem.as_ref(), &state)?;
                (prod, Some((kept, max, spent)))
            }
            None if self.cursor.step == 0 => {
                let (prod, warnings) = Production::new(case, fc, stage, self.dem.as_mut())?;
                for w in warnings {
                    eprintln!("warning: {w}");
                    self.summary.warnings.push(w.clone());
                    self.cursor.notes.push(w);
                }
                self.cursor.notes.push(prod.cell_check.to_string());
                (prod, None)
            }
            None => {
                return Err(GritError::Backend {
                    backend: WHO.into(),
                    message: format!(
                        "the checkpoint stands at step {} of the stage but holds no state of it: resume it with the grit that wrote it",
                        self.cursor.step
                    ),
                })
            }
        };
        let props = fc.props()?;
        eprintln!(
            "  produce: {} fluid, {}{} ({} kg/m^3, nu {:.3e} m^2/s), inlet {:.3e} m/s, outlet {:.3e} Pa; O-grid {} cells {:?}, outlet r {:.3e} m; DEM dt {dem_dt:.3e} s, CFD dt {:.3e} s (N = {}); {total} DEM steps",
            case.backend.fluid, fc.phase, fc.reservoir.as_ref().map_or(String::new(), |r| format!(" into {r}")), props.rho, props.nu, fc.inlet_velocity, fc.outlet_pressure,
            prod.mesh().n_cells(), prod.mesh_counts, prod.hole_radius(), prod.fluid.dt(), prod.interval
        );
        let dir = self.out.dir.clone();
        let diam: Vec<f64> = case.particles.classes.iter().map(|c| c.diameter).collect();
        let (series, max, spent) = match kept {
            Some((kept, max, spent)) => (StageSeries::reopen(&dir, kept, &prod)?, max, spent),
            None => (
                StageSeries::create(&dir, self.dem.time(), &diam, &prod)?,
                Maxima::default(),
                Spent::default(),
            ),
        };
        let t_start = series.t_start();
        let clock = Clock::start(spent, self.dem.as_ref());
        let mut duties = self.duties("produce", total);
        if prod.fluid.save_state().is_none() {
            duties.without_checkpoints();
        }
        let from = self.cursor.step;
        let mut hooks = StageHooks {
            series,
            duties,
            dir: dir.clone(),
            series_every: stage.series_every,
            vtk_every: stage.fluid_vtk_every,
            rings_every: if case.output.rings_every > 0 {
                case.output.rings_every
            } else {
                (total / 20).max(1)
            },
            max,
            clock,
            driver: self,
        };
        let looped = prod.advance(from, total, &mut hooks);
        hooks.duties.finish();
        looped.map_err(|e| prod.explain(e))?;
        let spent = hooks.clock.spent(hooks.driver.dem.as_ref());
        let StageHooks {
            mut series, max, ..
        } = hooks;
        let (wall, dt_dem, transfer) = (spent.wall, spent.dem, spent.transfer);
        let steps = total;
        // Final rows and files.
        let last = prod.sand_row(self.dem.as_ref());
        series.sand_row(&last)?;
        if let Some(rows) = prod.fluid_ring_rows(&self.ring_geometry()) {
            series.fluid_rings(self.dem.time(), &rows)?;
        }
        series.rings(self.dem.time(), self.rings_now()?);
        let path = dir
            .join("vtk")
            .join(format!("fluid_{:09}_produce_end.vtk", self.dem.step()));
        prod.write_fluid_vtk(&path, &format!("grit fluid t={:.6e}", self.dem.time()))?;
        self.out.fluid_written(self.dem.time(), &path)?;
        let t_end = series.finish(&dir)?;
        let ex_s = prod.timers.exchange.as_secs_f64();
        let fl_s = prod.timers.fluid.as_secs_f64();
        let other = (wall - dt_dem - ex_s - fl_s).max(0.0);
        let remaining_mass: f64 = self.dem.masses().iter().sum();
        let two_phase = prod.two_phase_summary(fc)?;
        if let Some(t) = &two_phase {
            notes.push(format!(
                "two-phase {} -> {}: M = {:.4} (nu ratio; mu ratio {:.4}); breakthrough {}; final water cut {:.4}, oil cut {:.4} (cumulative {:.4}, {:.4}); alpha in [{:.3e}, {:.6}]",
                t.injected, t.reservoir, t.mobility_ratio, t.mobility_ratio_dynamic,
                t.breakthrough_time.map_or("none".to_string(), |b| format!("at {b:.5} s")),
                t.final_water_cut, t.final_oil_cut, t.cumulative_water_cut, t.cumulative_oil_cut,
                t.alpha_min, t.alpha_max
            ));
            eprintln!("  produce: {}", notes[notes.len() - 1]);
        }
        let compaction = prod.compaction_volume(self.dem.as_ref());
        let [v_in, v_out] = prod.flow_volumes;
        notes.push(format!(
            "volumes: the top wall's motion took {compaction:.4e} m^3 off the sample; fluid in through the inlet {v_in:.4e} m^3, out through the outlet {v_out:.4e} m^3 ({})",
            if fc.mesh_follows_wall {
                "the mesh followed the wall"
            } else {
                "the mesh stayed at the stage's start: the fluid the compaction squeezes out stays under the mesh top; fluid.mesh_follows_wall = true sends it through the outlet"
            }
        ));
        eprintln!("  produce: {}", notes[notes.len() - 1]);
        let ps = ProductionSummary {
            fluid_backend: case.backend.fluid.to_string(),
            fluid: fc.phase.clone(),
            rho_f: props.rho,
            nu_f: props.nu,
            inlet_velocity: fc.inlet_velocity,
            outlet_pressure: fc.outlet_pressure,
            mesh_cells: prod.mesh().n_cells(),
            mesh_counts: prod.mesh_counts,
            outlet_radius: prod.hole_radius(),
            outlet_area_mesh: prod.outlet_area_mesh(),
            cell_check: prod.cell_check.to_string(),
            dem_dt,
            cfd_dt: prod.fluid.dt(),
            coupling_interval: prod.interval,
            coupling_steps: prod.coupling_steps,
            adaptive: prod.adaptive.as_ref().map(|a| a.stats.clone()),
            duration: self.dem.time() - t_start,
            overburden_stress: stage.overburden_stress,
            max_wall_shift: prod.max_wall_shift,
            mesh_follows_wall: fc.mesh_follows_wall,
            compaction_volume: compaction,
            inlet_volume: v_in,
            outlet_volume: v_out,
            initial_particles: prod.initial_particles,
            initial_mass: prod.initial_mass,
            remaining_particles: self.dem.ids().len(),
            remaining_mass,
            final_sand: last.clone(),
            class_diameters: diam.clone(),
            t_end: t_end.map(|t| t + t_start),
            max_courant: max.courant,
            max_drag_balance: max.balance,
            max_u: max.u,
            max_mean_particle_velocity: max.vp,
            wall_s: wall,
            dem_s: dt_dem,
            exchange_s: ex_s,
            fluid_s: fl_s,
            other_s: other,
            transfer_s: transfer,
            share_dem: dt_dem / wall,
            share_exchange: ex_s / wall,
            share_fluid: fl_s / wall,
            share_other: other / wall,
            two_phase,
        };
        notes.push(format!(
            "produced {} particles, {:.4e} kg ({:.4} mg; {} deleted, {} ever produced) of {:.4e} kg; per class {:?}",
            last.produced, last.produced_mass, last.produced_mass * 1e6, last.deleted, last.ever_produced,
            prod.initial_mass, last.class_count
        ));
        notes.push(format!(
            "time shares: DEM {:.1} %, exchange {:.1} %, fluid {:.1} %, other {:.1} % of {wall:.1} s{}",
            100.0 * ps.share_dem, 100.0 * ps.share_exchange, 100.0 * ps.share_fluid, 100.0 * ps.share_other,
            if transfer > 0.0 {
                format!(" (moving grains and forces between grit and the DEM process {:.1} %)", 100.0 * transfer / wall)
            } else {
                String::new()
            }
        ));
        eprintln!("  produce: {}", notes[notes.len() - 2]);
        eprintln!("  produce: {}", notes[notes.len() - 1]);
        let stages: Vec<(&str, u64)> = self
            .summary
            .stages
            .iter()
            .map(|s| (s.stage.as_str(), s.steps))
            .collect();
        self.summary.skips = Some(crate::run::skips::Skips::of(
            &stages,
            ex_s + fl_s,
            steps,
            &prod.viscous_skip,
            match self.dem.sleep() {
                Some(sleep) => {
                    crate::run::skips::ParticlesAtRest::of(sleep, self.dem.seconds().contacts)
                }
                None => crate::run::skips::ParticlesAtRest::none(self.dem.name()),
            },
        ));
        self.summary.production = Some(ps);
        Ok(steps)
    }
}

/// A sample prepared by the stages before the first produce stage.
pub struct Prepared {
    pub dem: NativeDem,
    pub summary: RunSummary,
}

/// Run the stages of `case` before its first produce stage (for `grit bench coupling`).
pub fn prepare(case: &Case, origin: &str, opts: &RunOptions) -> Result<Prepared> {
    let first = case
        .stages
        .iter()
        .position(|s| matches!(s, Stage::Produce(_)))
        .unwrap_or(case.stages.len());
    let (summary, dem) = crate::run::prepare(case, origin, opts, first)?;
    Ok(Prepared { dem, summary })
}
