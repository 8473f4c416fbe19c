//! The stage loop: generate → settle → consolidate → cement → perforate (→ produce, later),
//! each stage ending on its criterion or on its max-steps guard, with the watchdogs that stop
//! an unstable run and the outputs written as the run goes.
use super::output::{OutputDir, RunSummary, StageSummary};
use super::progress::Progress;
use super::setup::{native_from_case, Sample};
use crate::case::{Case, Stage};
use crate::dem::contact::ContactState;
use crate::dem::walls::Penetrometer;
use crate::dem::{DemBackend, NativeDem};
use crate::error::{GritError, Result};
use crate::post::{class_bonds, coordination_number, ring_stats, RingGeometry};
use std::f64::consts::PI;
use std::path::PathBuf;
use std::time::Instant;

/// The produce stage (sand production, fluid coupling): src/run/produce.rs.
#[path = "produce.rs"]
pub mod produce;

#[derive(Clone, Debug)]
pub struct RunOptions {
    pub out: PathBuf,
    /// Worker threads (0: the case's dem.threads, or all cores).
    pub threads: usize,
    /// Draw a progress bar (on a terminal).
    pub progress: bool,
    /// No progress lines at all.
    pub quiet: bool,
}

/// Steps between two watchdog checks.
const WATCH_EVERY: u64 = 50;
/// Overlap over the smaller radius beyond which a run is called unstable.
const MAX_OVERLAP_RATIO: f64 = 0.1;

/// What a stage's control says after a step.
enum Control {
    Continue,
    Done(String),
}

/// Run a case with the native DEM backend.
pub fn run(case: &Case, origin: &str, opts: &RunOptions) -> Result<RunSummary> {
    if case.backend.dem != "native" {
        return Err(GritError::Backend {
            backend: case.backend.dem.clone(),
            message: "this build runs backend.dem = \"native\" only; the LIGGGHTS backend needs `cargo build --release --features liggghts` (and apt-get install liggghts libliggghts-dev libopenmpi-dev)".into(),
        });
    }
    let threads = if opts.threads > 0 {
        opts.threads
    } else {
        case.dem.threads
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| GritError::Backend {
            backend: "native".into(),
            message: format!("cannot start {threads} threads: {e}"),
        })?;
    pool.install(|| {
        Driver::new(case, origin, opts, pool.current_num_threads())?
            .run_all(case.stages.len())
            .map(|(s, _)| s)
    })
}

/// Run the first `stages` stages of a case (outputs to `opts.out`) and hand back the native
/// DEM in its final state (benchmarks start from a prepared sample this way).
pub fn prepare(
    case: &Case,
    origin: &str,
    opts: &RunOptions,
    stages: usize,
) -> Result<(RunSummary, NativeDem)> {
    Driver::new(case, origin, opts, rayon::current_num_threads())?.run_all(stages)
}

struct Driver<'a> {
    case: &'a Case,
    dem: NativeDem,
    out: OutputDir,
    summary: RunSummary,
    geo_radius: f64,
    area: f64,
    z_bottom: f64,
    ring_width: f64,
    n_classes: usize,
    progress: bool,
    quiet: bool,
    start: Instant,
    particle_steps: f64,
}

impl<'a> Driver<'a> {
    fn new(case: &'a Case, origin: &str, opts: &RunOptions, threads: usize) -> Result<Self> {
        let (dem, ts, sample) = native_from_case(case)?;
        let mut warnings = Vec::new();
        if let Some(w) = &ts.warning {
            eprintln!("warning: {w}");
            warnings.push(w.clone());
        }
        let Sample {
            radius: geo_radius,
            area,
            z_bottom,
        } = sample;
        let ring_width = match (&case.penetrometer, case.output.ring_width) {
            (_, Some(w)) => w,
            (Some(p), None) => case.output.ring_width_r * p.inradius,
            (None, None) => (geo_radius / 10.0).max(f64::MIN_POSITIVE),
        };
        let h = &case.output.history;
        let out = OutputDir::create(
            &opts.out,
            h.every > 0 && !h.particles.is_empty(),
            h.every > 0 && !h.contacts.is_empty(),
        )?;
        let summary = RunSummary {
            case: format!("{} ({origin})", case.case.name),
            backend: "native".into(),
            threads,
            dt: ts.dt,
            rayleigh_time: ts.rayleigh,
            dt_over_rayleigh: ts.dt / ts.rayleigh,
            particles: dem.particles.len(),
            warnings,
            status: "running".into(),
            ..Default::default()
        };
        eprintln!(
            "grit: case '{}' from {origin}: {} particles, dt = {:.3e} s ({:.3} x Rayleigh time {:.3e} s), {threads} thread(s), output in {}",
            case.case.name,
            dem.particles.len(),
            ts.dt,
            ts.dt / ts.rayleigh,
            ts.rayleigh,
            opts.out.display()
        );
        Ok(Driver {
            case,
            dem,
            out,
            summary,
            geo_radius,
            area,
            z_bottom,
            ring_width,
            n_classes: case.particles.classes.len(),
            progress: opts.progress,
            quiet: opts.quiet,
            start: Instant::now(),
            particle_steps: 0.0,
        })
    }

    fn run_all(mut self, stages: usize) -> Result<(RunSummary, NativeDem)> {
        self.dem.advance(0)?;
        let result = (|| {
            for (index, stage) in self.case.stages.iter().enumerate().take(stages) {
                self.run_stage(index, stage)?;
            }
            Ok(())
        })();
        self.summary.seconds_per_particle_step =
            self.start.elapsed().as_secs_f64() / self.particle_steps.max(1.0);
        match result {
            Ok(()) => {
                self.summary.status = "done".into();
                self.out.summary(&self.summary)?;
                self.out.flush()?;
                Ok((self.summary, self.dem))
            }
            Err(e) => {
                // Keep what was computed: final state in VTK, the summary with the reason.
                self.summary.status = format!("failed: {e}");
                let _ = self.write_vtk("failed");
                let _ = self.out.flush();
                let _ = self.out.summary(&self.summary);
                Err(e)
            }
        }
    }

    fn sample_height(&self) -> f64 {
        self.dem
            .walls
            .top
            .as_ref()
            .map(|t| t.z)
            .unwrap_or(f64::INFINITY)
            - self.z_bottom
    }

    fn stress(&self) -> f64 {
        if self.area > 0.0 {
            self.dem.top_force / self.area
        } else {
            0.0
        }
    }

    fn ring_geometry(&self) -> RingGeometry {
        let z_top = self
            .dem
            .walls
            .top
            .as_ref()
            .map(|t| t.z)
            .unwrap_or(f64::INFINITY);
        RingGeometry {
            width: self.ring_width,
            radius: self.geo_radius,
            z_bottom: self.z_bottom,
            z_top,
        }
    }

    fn write_rings(&mut self, stage: &str, label: &str) -> Result<()> {
        if self.geo_radius <= 0.0 {
            return Ok(());
        }
        let counts = self.dem.counts();
        let p = &self.dem.particles;
        let rows = ring_stats(&self.ring_geometry(), &p.x, &p.r, &counts);
        self.out.rings(self.dem.time, stage, label, &rows)
    }

    fn write_vtk(&mut self, label: &str) -> Result<()> {
        let counts = self.dem.counts();
        let geo = self.ring_geometry();
        let p = &self.dem.particles;
        let ring: Vec<u32> =
            p.x.iter()
                .map(|x| geo.ring_of(*x).map(|k| k as u32 + 1).unwrap_or(0))
                .collect();
        let path = self
            .out
            .dir
            .join("vtk")
            .join(format!("particles_{:09}_{label}.vtk", self.dem.step));
        crate::post::vtk::write_particles(
            &path,
            &format!("grit {} t={:.6e}", self.case.case.name, self.dem.time),
            &crate::post::vtk::ParticleFields {
                id: &p.id,
                x: &p.x,
                v: &p.v,
                r: &p.r,
                class: &p.class,
                counts: &counts,
                ring: &ring,
            },
        )
    }

    fn write_histories(&mut self) -> Result<()> {
        let h = &self.case.output.history;
        let t = self.dem.time;
        let p = &self.dem.particles;
        for &id in &h.particles {
            if let Some(i) = p.id.iter().position(|&q| q == id) {
                self.out.particle_row(t, id, p.x[i], p.v[i], p.f[i])?;
            }
        }
        for &[a, b] in &h.contacts {
            let (overlap, state, force) = match self.dem.pair_state(a, b) {
                Some((delta, hist)) => {
                    let (ia, ib) = (
                        p.id.iter().position(|&q| q == a),
                        p.id.iter().position(|&q| q == b),
                    );
                    let r_eff = match (ia, ib) {
                        (Some(i), Some(j)) => p.r[i] * p.r[j] / (p.r[i] + p.r[j]),
                        _ => 0.0,
                    };
                    let mut copy = hist;
                    let f = if hist.state == ContactState::Open {
                        0.0
                    } else {
                        self.dem
                            .law
                            .normal(&mut copy, delta, r_eff, 1.0 / r_eff)
                            .map(|n| n.0)
                            .unwrap_or(0.0)
                    };
                    (delta, format!("{:?}", hist.state), f)
                }
                None => (f64::NAN, "far".to_string(), 0.0),
            };
            self.out.contact_row(t, a, b, overlap, force, &state)?;
        }
        Ok(())
    }

    fn stage_summary(
        &self,
        index: usize,
        name: &str,
        steps: u64,
        wall: f64,
        notes: Vec<String>,
    ) -> StageSummary {
        let counts = self.dem.counts();
        let p = &self.dem.particles;
        let h = self.sample_height();
        let inside: f64 =
            p.x.iter()
                .zip(&p.r)
                .filter(|(x, _)| x[2] <= self.z_bottom + h)
                .map(|(_, r)| 4.0 / 3.0 * PI * r.powi(3))
                .sum();
        let porosity = if self.area > 0.0 && h.is_finite() {
            1.0 - inside / (self.area * h)
        } else {
            f64::NAN
        };
        StageSummary {
            stage: name.into(),
            index,
            status: "done".into(),
            end_time: self.dem.time,
            steps,
            wall_clock_s: wall,
            stress: self.stress(),
            top_wall_z: self.dem.walls.top.as_ref().map(|t| t.z).unwrap_or(f64::NAN),
            porosity,
            particles: p.len(),
            bonds: counts.n_b.iter().map(|&b| b as u64).sum::<u64>() / 2,
            contacts: counts.n_c.iter().map(|&b| b as u64).sum::<u64>() / 2,
            coordination_number: coordination_number(&counts),
            class_n_b: class_bonds(&p.class, self.n_classes, &counts),
            rms_speed: self.dem.rms_speed(),
            max_overlap_ratio: self.dem.max_overlap_ratio,
            notes,
        }
    }

    /// The watchdogs: NaN or Inf, too deep an overlap, a particle through a wall.
    fn watch(&self, stage: &str) -> Result<()> {
        let p = &self.dem.particles;
        let unstable = |sign: String, cause: &str, fix: String| GritError::Unstable {
            stage: stage.into(),
            step: self.dem.step,
            sign,
            cause: cause.into(),
            fix,
        };
        let dt_fix = format!(
            "lower dem.dt (now {:.3e} s = {:.3} x the Rayleigh time)",
            self.dem.dt, self.summary.dt_over_rayleigh
        );
        if let Some(i) = p.x.iter().position(|x| !x.iter().all(|c| c.is_finite())) {
            return Err(unstable(
                format!("particle {} has a NaN or infinite position", p.id[i]),
                "the time step is above the stable limit of the contact stiffness",
                dt_fix,
            ));
        }
        if self.dem.max_overlap_ratio > MAX_OVERLAP_RATIO {
            return Err(unstable(
                format!("an overlap reached {:.3} of the particle radius (limit {MAX_OVERLAP_RATIO})", self.dem.max_overlap_ratio),
                "contacts are not resolved: the time step is too large for the impact speed, or a wall moves too fast",
                format!("{dt_fix}, or lower the wall or penetrometer speed"),
            ));
        }
        if let Some(i) = p.x.iter().position(|x| self.dem.walls.outside(*x)) {
            return Err(unstable(
                format!("particle {} crossed a wall (at {:?})", p.id[i], p.x[i]),
                "a contact with the wall was too deep for the step",
                format!("{dt_fix}, or lower the wall or penetrometer speed"),
            ));
        }
        Ok(())
    }

    /// Step until `control` says done, with outputs, watchdogs and progress.
    fn run_steps(
        &mut self,
        index: usize,
        name: &str,
        max_steps: u64,
        expected: u64,
        mut control: impl FnMut(&mut Driver, u64) -> Control,
    ) -> Result<(u64, String)> {
        let bar = Progress::new(self.progress, self.quiet, name, expected.max(1));
        let o = &self.case.output;
        let (rings_every, vtk_every, hist_every) = (o.rings_every, o.vtk_every, o.history.every);
        let n = self.dem.particles.len() as f64;
        let mut step = 0u64;
        loop {
            if let Control::Done(note) = control(self, step) {
                bar.finish();
                return Ok((step, note));
            }
            if step >= max_steps {
                bar.finish();
                return Err(GritError::StageGuard {
                    stage: name.into(),
                    index,
                    steps: step,
                    detail: format!(
                        "stress {:.4e} Pa, RMS speed {:.3e} m/s, top wall at {:.6e} m",
                        self.stress(),
                        self.dem.rms_speed(),
                        self.dem.walls.top.as_ref().map(|t| t.z).unwrap_or(f64::NAN)
                    ),
                });
            }
            self.dem.advance_one();
            step += 1;
            self.particle_steps += n;
            if step.is_multiple_of(WATCH_EVERY) {
                self.watch(name)?;
            }
            let s = self.dem.step;
            if rings_every > 0 && s.is_multiple_of(rings_every) {
                self.write_rings(name, "periodic")?;
            }
            if vtk_every > 0 && s.is_multiple_of(vtk_every) {
                self.write_vtk(name)?;
            }
            if hist_every > 0 && s.is_multiple_of(hist_every) {
                self.write_histories()?;
            }
            if step.is_multiple_of(200) {
                bar.update(
                    step,
                    &format!(
                        "t={:.4e} s stress={:.3e} Pa rms={:.2e} m/s",
                        self.dem.time,
                        self.stress(),
                        self.dem.rms_speed()
                    ),
                );
            }
        }
    }

    fn run_stage(&mut self, index: usize, stage: &Stage) -> Result<()> {
        let name = stage.name();
        let t0 = Instant::now();
        let mut notes = Vec::new();
        let steps = match stage {
            Stage::Generate { .. } => {
                notes.push(format!(
                    "{} particles placed without overlap",
                    self.dem.particles.len()
                ));
                0
            }
            Stage::Settle {
                rest_speed,
                min_steps,
                max_steps,
            } => {
                let (rest, min) = (*rest_speed, *min_steps);
                let (s, note) =
                    self.run_steps(index, name, *max_steps, *max_steps, move |d, step| {
                        let v = d.dem.rms_speed();
                        if step >= min && v < rest {
                            Control::Done(format!(
                                "RMS speed {v:.3e} m/s < {rest:.1e} m/s after {step} steps"
                            ))
                        } else {
                            Control::Continue
                        }
                    })?;
                notes.push(note);
                s
            }
            Stage::Consolidate {
                target_stress,
                tolerance,
                max_wall_speed,
                gain,
                approach_fraction,
                rest_speed,
                hold_steps,
                max_steps,
            } => {
                let approach = *approach_fraction;
                let (st, tol, vmax, k, rest, hold) = (
                    *target_stress,
                    *tolerance,
                    *max_wall_speed,
                    *gain,
                    *rest_speed,
                    *hold_steps,
                );
                let mut held = 0u64;
                let (s, note) = self.run_steps(index, name, *max_steps, *max_steps, move |d, _| {
                    let sigma = d.stress();
                    let err = (st - sigma) / st;
                    if let Some(t) = &mut d.dem.walls.top {
                        t.v = if sigma < approach * st { -vmax } else { -(k * err).clamp(-vmax, vmax) };
                    }
                    if err.abs() < tol && d.dem.rms_speed() < rest {
                        held += 1;
                    } else {
                        held = 0;
                    }
                    if held >= hold {
                        Control::Done(format!("stress {sigma:.4e} Pa within {:.1} % of {st:.3e} Pa for {hold} steps", tol * 100.0))
                    } else {
                        Control::Continue
                    }
                })?;
                if let Some(t) = &mut self.dem.walls.top {
                    t.v = 0.0;
                }
                notes.push(note);
                s
            }
            Stage::Cement { relax_steps } => {
                self.dem.cement()?;
                let c = self.dem.counts();
                notes.push(format!(
                    "{} contacts became bonds",
                    c.n_b.iter().map(|&b| b as u64).sum::<u64>() / 2
                ));
                let relax = *relax_steps;
                let (s, _) = self.run_steps(index, name, relax, relax, move |_, step| {
                    if step >= relax {
                        Control::Done(String::new())
                    } else {
                        Control::Continue
                    }
                })?;
                let c = self.dem.counts();
                notes.push(format!(
                    "{} bonds after {relax} relaxation steps at a fixed top wall",
                    c.n_b.iter().map(|&b| b as u64).sum::<u64>() / 2
                ));
                s
            }
            Stage::Perforate {
                depth,
                relax_steps,
                max_steps,
            } => self.perforate(index, *depth, *relax_steps, *max_steps, &mut notes)?,
            Stage::Produce(p) => self.produce(index, p, &mut notes)?,
            Stage::Run { steps } => {
                let n = *steps;
                self.run_steps(index, name, n, n, move |_, step| {
                    if step >= n {
                        Control::Done(String::new())
                    } else {
                        Control::Continue
                    }
                })?
                .0
            }
        };
        self.write_rings(name, "end")?;
        self.write_vtk(name)?;
        let s = self.stage_summary(index, name, steps, t0.elapsed().as_secs_f64(), notes);
        eprintln!(
            "  {name}: {steps} steps, t = {:.4e} s, {:.1} s wall, stress {:.4e} Pa, porosity {:.4}, {} bonds, {} contacts, coordination {:.3}",
            s.end_time, s.wall_clock_s, s.stress, s.porosity, s.bonds, s.contacts, s.coordination_number
        );
        self.summary.stages.push(s);
        self.out.summary(&self.summary)
    }

    fn perforate(
        &mut self,
        index: usize,
        depth: Option<f64>,
        relax: u64,
        max_steps: u64,
        notes: &mut Vec<String>,
    ) -> Result<u64> {
        let case = self.case;
        let pen = case
            .penetrometer
            .as_ref()
            .expect("validated: perforate needs a penetrometer");
        let top = self
            .dem
            .walls
            .top
            .as_ref()
            .map(|t| t.z)
            .unwrap_or(self.z_bottom);
        let height = top - self.z_bottom;
        let r_max = self.dem.particles.r.iter().cloned().fold(0.0, f64::max);
        // Default: the tip stops one largest diameter above the bottom wall (a grain caught
        // between the tip and the rigid bottom would be crushed).
        let depth = depth
            .unwrap_or(height - 2.0 * r_max)
            .min(height - 2.0 * r_max);
        let start_z = top + r_max;
        let end_z = top - depth;
        let geometry = Penetrometer {
            inradius: pen.inradius,
            tip_length: pen.tip_length,
            apex_z: start_z,
            v: -pen.speed,
        };
        if let Some(t) = &mut self.dem.walls.top {
            t.hole_radius = geometry.circumradius();
            t.v = 0.0;
        }
        self.dem.walls.penetrometer = Some(geometry);
        let counts0 = self.dem.counts();
        let nb0 = class_bonds(&self.dem.particles.class, self.n_classes, &counts0);
        self.write_rings("perforate", "start")?;
        let travel = (start_z - end_z) / (pen.speed * self.dem.dt);
        let expected = (2.0 * travel) as u64 + relax;
        #[derive(PartialEq)]
        enum Phase {
            In,
            Out,
            Relax(u64),
        }
        let mut phase = Phase::In;
        let speed = pen.speed;
        let mut full_at = None;
        let (steps, _) = self.run_steps(index, "perforate", max_steps, expected, |d, step| {
            match phase {
                Phase::In => {
                    let p = d.dem.walls.penetrometer.as_mut().expect("set above");
                    if p.apex_z <= end_z {
                        p.v = speed;
                        phase = Phase::Out;
                        full_at = Some(step);
                    }
                }
                Phase::Out => {
                    let p = d.dem.walls.penetrometer.as_ref().expect("set above");
                    if p.apex_z >= start_z {
                        d.dem.remove_penetrometer();
                        phase = Phase::Relax(step);
                    }
                }
                Phase::Relax(s0) => {
                    if step >= s0 + relax {
                        return Control::Done(String::new());
                    }
                }
            }
            if full_at == Some(step) {
                let _ = d.write_rings("perforate", "full_penetration");
                let _ = d.write_vtk("full_penetration");
            }
            Control::Continue
        })?;
        let nb1 = class_bonds(
            &self.dem.particles.class,
            self.n_classes,
            &self.dem.counts(),
        );
        // Eq. (5.4): Delta N_b = (N_b(t) - N_b(t0)) / N_b(t0) * 100 %
        self.summary.perforation_delta_n_b_percent = nb0
            .iter()
            .zip(&nb1)
            .map(|(a, b)| (b - a) / a * 100.0)
            .collect();
        notes.push(format!("penetrometer in to {:.4e} m below the top wall and out at {speed} m/s; full penetration at step {}", depth, full_at.unwrap_or(0)));
        Ok(steps)
    }
}
