//! The stage loop: generate → settle → consolidate → cement → perforate → produce (the coupled
//! stage: src/run/production/), each stage ending on its criterion or on its max-steps guard, with
//! the watchdogs that stop an unstable run and the outputs written as the run goes.
use super::checkpoint::{self, Checkpoint, ControlState, Cursor, Perforation, PerforationPhase};
use super::output::{OutputDir, RunSummary, StageSummary};
use super::progress::Progress;
use crate::case::{Case, DemEngine, Stage};
use crate::dem::params::TimeStep;
use crate::dem::walls::{Penetrometer, Servo};
use crate::dem::{DemBackend, NativeDem, NativeStage};
use crate::error::{GritError, Result};
use crate::post::{class_bonds, coordination_number, ring_stats, RingGeometry, RingRow};
use crate::setup::{native_from_case, Sample};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::time::Instant;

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

/// What a stage's control says before the next steps.
enum Control {
    Continue,
    /// Continue, but call the control again after at most this many steps (an event is due).
    Within(u64),
    Done(String),
}

/// The driver's duties between a stage's DEM steps: the watchdogs, the periodic outputs (rings,
/// particle VTK files, histories), the checkpoints and the progress bar.
pub(super) struct Duties {
    name: &'static str,
    bar: Progress,
    /// Particles at the start of the stage (for the particle-step count).
    particles: f64,
    rings_every: u64,
    vtk_every: u64,
    hist_every: u64,
    checkpoint_every: u64,
}

impl Duties {
    /// The stage's steps are over: the progress bar ends.
    pub(super) fn finish(&self) {
        self.bar.finish();
    }
    /// No checkpoints in this stage (its state cannot be saved: a run killed in it resumes
    /// from the checkpoint at its start).
    pub(super) fn without_checkpoints(&mut self) {
        self.checkpoint_every = 0;
    }
}

/// Run a case with the DEM backend it names (`backend.dem`).
pub fn run(case: &Case, origin: &str, opts: &RunOptions) -> Result<RunSummary> {
    super::production::check_fluid_backend(case)?;
    match case.backend.dem {
        DemEngine::Native => run_native(case, origin, opts),
        DemEngine::Liggghts => run_liggghts(case, origin, opts),
    }
}

/// Run a case on LIGGGHTS; LIGGGHTS's files and log go to `<out>/liggghts/`.
#[cfg(feature = "liggghts")]
fn run_liggghts(case: &Case, origin: &str, opts: &RunOptions) -> Result<RunSummary> {
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| GritError::io(format!("When creating {}", opts.out.display()), e))?;
    let out = std::path::absolute(&opts.out)
        .map_err(|e| GritError::io(format!("When resolving {}", opts.out.display()), e))?;
    let stage = crate::liggghts::LiggghtsStage::start(case, &out.join("liggghts"))?;
    let t = &stage.tr.ts;
    let ts = TimeStep {
        dt: t.dt,
        rayleigh: t.rayleigh,
        warning: t.warning.clone(),
    };
    let sample = stage.tr.sample;
    Driver::new(case, origin, opts, 1, Box::new(stage), ts, sample)?
        .run_all(case.stages.len())
        .map(|(s, _)| s)
}

#[cfg(not(feature = "liggghts"))]
fn run_liggghts(_: &Case, _: &str, _: &RunOptions) -> Result<RunSummary> {
    Err(GritError::Backend {
        backend: "liggghts".into(),
        message: "this build runs backend.dem = \"native\" only; the LIGGGHTS backend needs `cargo build --release --features liggghts` (and apt-get install liggghts libliggghts-dev libopenmpi-dev libclang-dev)".into(),
    })
}

/// Run `f` on a pool of `threads` worker threads (0: the case's dem.threads, or all cores);
/// `f` gets the pool's size.
fn in_pool<T: Send>(
    threads: usize,
    case: &Case,
    f: impl FnOnce(usize) -> Result<T> + Send,
) -> Result<T> {
    let threads = if threads > 0 {
        threads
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
    pool.install(|| f(pool.current_num_threads()))
}

/// Run a case with the native DEM backend.
fn run_native(case: &Case, origin: &str, opts: &RunOptions) -> Result<RunSummary> {
    in_pool(opts.threads, case, |threads| {
        native_driver(case, origin, opts, threads, None)?
            .run_all(case.stages.len())
            .map(|(s, _)| s)
    })
}

/// Continue the native run whose checkpoint is in `dir` (`grit run --resume DIR`); `threads`
/// as in [`RunOptions`]. Its output is bit-identical to an uninterrupted run's.
pub fn resume(dir: &Path, threads: usize, progress: bool, quiet: bool) -> Result<RunSummary> {
    let c = checkpoint::load(dir)?;
    let case = Case::from_toml(&c.case_toml, &c.origin)?;
    let opts = RunOptions {
        out: dir.to_path_buf(),
        threads,
        progress,
        quiet,
    };
    in_pool(threads, &case, |_| {
        let (_, ts, sample) = native_from_case(&case)?;
        let dem = NativeStage::from_state(&c.backend)?;
        let stages = case.stages.len();
        Driver::resumed(&case, &opts, Box::new(dem), ts, sample, c)?
            .run_all(stages)
            .map(|(s, _)| s)
    })
}

/// Run `case` from the end state that a finished native run of another case kept in `from`
/// (`grit run CASE --from DIR`, `sample.bin`): the stages that case ran are taken as done
/// (their summaries are copied), provided this case begins with them on the same sample
/// ([`Case::continues`]); the remaining stages run into `opts.out`.
pub fn run_from_sample(
    case: &Case,
    origin: &str,
    opts: &RunOptions,
    from: &Path,
) -> Result<RunSummary> {
    if case.backend.dem != DemEngine::Native {
        return Err(refuse_sample(
            origin,
            from,
            "a sample is a native DEM state; set backend.dem = \"native\" (LIGGGHTS starts from its own generated sample)",
        ));
    }
    let (c, prepared) = prepared_sample(case, origin, from)?;
    let before = c.summary()?;
    in_pool(opts.threads, case, |threads| {
        let ts = case.time_step()?;
        let sample = crate::setup::walls_from_case(case).1;
        let dem = NativeStage::from_state(&c.backend)?;
        let mut d = Driver::new(case, origin, opts, threads, Box::new(dem), ts, sample)?;
        d.summary.stages = before.stages;
        d.summary.perforation_delta_n_b_percent = before.perforation_delta_n_b_percent;
        d.summary.sample_from = Some(
            std::path::absolute(from)
                .unwrap_or_else(|_| from.to_path_buf())
                .display()
                .to_string(),
        );
        d.cursor.stage = c.cursor.stage;
        eprintln!(
            "grit: stages 1-{} from the sample of case '{}' in {}, t = {:.6e} s",
            c.cursor.stage,
            prepared.case.name,
            from.display(),
            d.dem.time()
        );
        d.run_all(case.stages.len()).map(|(s, _)| s)
    })
}

/// The sample a finished native run kept in `from` and the case that run ran, provided `case`
/// begins with that case's stages on the same sample ([`Case::continues`]).
pub fn prepared_sample(
    case: &Case,
    origin: &str,
    from: &Path,
) -> Result<(checkpoint::Checkpoint, Case)> {
    let c = checkpoint::load_sample(from)?;
    let prepared = Case::from_toml(&c.case_toml, &c.origin)?;
    case.continues(&prepared)
        .map_err(|m| refuse_sample(origin, from, &m))?;
    Ok((c, prepared))
}

/// The error of a case that cannot go on from the sample in `from`.
pub fn refuse_sample(origin: &str, from: &Path, why: &str) -> GritError {
    GritError::CaseFile {
        path: origin.to_string(),
        message: format!("cannot go on from the sample in {}: {why}", from.display()),
    }
}

/// Run the stages of `case` from a native DEM state that earlier stages prepared ([`prepare`];
/// `grit stress` runs one stage so, again and again). The DEM step is the case's.
pub fn run_from(
    case: &Case,
    origin: &str,
    opts: &RunOptions,
    dem: NativeDem,
) -> Result<RunSummary> {
    native_driver(case, origin, opts, rayon::current_num_threads(), Some(dem))?
        .run_all(case.stages.len())
        .map(|(s, _)| s)
}

/// The native driver of a case: from its generated sample, or from a `prepared` DEM state.
fn native_driver<'a>(
    case: &'a Case,
    origin: &str,
    opts: &RunOptions,
    threads: usize,
    prepared: Option<NativeDem>,
) -> Result<Driver<'a>> {
    let (dem, ts, sample) = match prepared {
        None => {
            let (mut dem, ts, sample) = native_from_case(case)?;
            dem.advance(0)?;
            (dem, ts, sample)
        }
        Some(mut dem) => {
            let ts = case.time_step()?;
            dem.dt = ts.dt;
            (dem, ts, crate::setup::walls_from_case(case).1)
        }
    };
    Driver::new(
        case,
        origin,
        opts,
        threads,
        Box::new(NativeStage::new(dem)),
        ts,
        sample,
    )
}

/// Run the first `stages` stages of a case (outputs to `opts.out`) and hand back the native
/// DEM in its final state (benchmarks start from a prepared sample this way).
pub fn prepare(
    case: &Case,
    origin: &str,
    opts: &RunOptions,
    stages: usize,
) -> Result<(RunSummary, NativeDem)> {
    native_driver(case, origin, opts, rayon::current_num_threads(), None)?
        .run_all(stages)
        .map(|(s, d)| {
            (
                s,
                d.into_native().expect("the native driver runs NativeStage"),
            )
        })
}

/// The case as a run resolved it, in its output directory.
pub const RESOLVED_CASE: &str = "resolved_case.toml";

/// The stage loop over any [`DemBackend`]: the native kernel, or LIGGGHTS (feature
/// `liggghts`), with the same criteria, guards, watchdogs and outputs.
pub struct Driver<'a> {
    pub(super) case: &'a Case,
    pub(super) dem: Box<dyn DemBackend>,
    pub(super) out: OutputDir,
    pub(super) summary: RunSummary,
    geo_radius: f64,
    area: f64,
    z_bottom: f64,
    ring_width: f64,
    n_classes: usize,
    progress: bool,
    quiet: bool,
    start: Instant,
    /// Wall-clock seconds of the run before it was resumed.
    elapsed_before: f64,
    particle_steps: f64,
    origin: String,
    pub(super) cursor: Cursor,
    stage_start: Instant,
    /// grit's process CPU seconds when the stage (or its resumed part) began.
    stage_cpu0: f64,
    /// The produce stage's own state from the checkpoint a resumed run started from.
    pub(super) stage_state: Option<Vec<u8>>,
    /// Prescribed velocity changes of the case's motion schedules, in step order.
    motion: Vec<crate::case::MotionChange>,
}

impl<'a> Driver<'a> {
    pub(crate) fn new(
        case: &'a Case,
        origin: &str,
        opts: &RunOptions,
        threads: usize,
        dem: Box<dyn DemBackend>,
        ts: TimeStep,
        sample: Sample,
    ) -> Result<Self> {
        let h = &case.output.history;
        let out = OutputDir::create(
            &opts.out,
            h.every > 0 && !h.particles.is_empty(),
            h.every > 0 && !h.contacts.is_empty(),
        )?;
        // The case as resolved (defaults and --set applied), for the reader and `grit report`
        // (beside, not over, a case.toml the run may have been started from: grit sweep's).
        let path = out.dir.join(RESOLVED_CASE);
        std::fs::write(&path, toml::to_string(case).expect("a case serialises"))
            .map_err(|e| GritError::io(format!("When writing {}", path.display()), e))?;
        Self::with_output(case, origin, opts, threads, dem, ts, sample, out)
    }

    #[allow(clippy::too_many_arguments)]
    fn with_output(
        case: &'a Case,
        origin: &str,
        opts: &RunOptions,
        threads: usize,
        dem: Box<dyn DemBackend>,
        ts: TimeStep,
        sample: Sample,
        out: OutputDir,
    ) -> Result<Self> {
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
        let ring_width = crate::post::ring_width(case, geo_radius);
        let summary = RunSummary {
            case: format!("{} ({origin})", case.case.name),
            backend: dem.name().into(),
            threads,
            dt: ts.dt,
            rayleigh_time: ts.rayleigh,
            dt_over_rayleigh: ts.dt / ts.rayleigh,
            particles: dem.ids().len(),
            warnings,
            status: "running".into(),
            ..Default::default()
        };
        eprintln!(
            "grit: case '{}' from {origin}: {} particles, dt = {:.3e} s ({} x Rayleigh time {:.3e} s), {} backend, {threads} thread(s), output in {}",
            case.case.name,
            dem.ids().len(),
            ts.dt,
            crate::dem::params::ratio_text(ts.dt / ts.rayleigh),
            ts.rayleigh,
            dem.name(),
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
            elapsed_before: 0.0,
            particle_steps: 0.0,
            origin: origin.to_string(),
            cursor: Cursor::default(),
            stage_start: Instant::now(),
            stage_cpu0: crate::cpu::process_seconds(),
            stage_state: None,
            motion: case.motion_changes(ts.dt),
        })
    }

    /// The driver of a checkpoint: the output directory's CSV files cut back to it.
    fn resumed(
        case: &'a Case,
        opts: &RunOptions,
        dem: Box<dyn DemBackend>,
        ts: TimeStep,
        sample: Sample,
        c: Checkpoint,
    ) -> Result<Self> {
        checkpoint::truncate_files(&opts.out, &c.files)?;
        let summary = c.summary()?;
        let h = &case.output.history;
        let out = OutputDir::reopen(
            &opts.out,
            h.every > 0 && !h.particles.is_empty(),
            h.every > 0 && !h.contacts.is_empty(),
            dem.time(),
        )?;
        let threads = summary.threads;
        let mut d = Driver::with_output(case, &c.origin, opts, threads, dem, ts, sample, out)?;
        d.summary = summary;
        d.particle_steps = c.particle_steps;
        d.elapsed_before = c.elapsed_s;
        eprintln!(
            "grit: resumed at stage {} ({}), step {} of the stage, t = {:.6e} s",
            c.cursor.stage + 1,
            case.stages[c.cursor.stage].name(),
            c.cursor.step,
            d.dem.time()
        );
        d.cursor = c.cursor;
        d.stage_state = c.stage_state;
        Ok(d)
    }

    /// Write a checkpoint of the run as it stands, with the state of the stage under way if
    /// it keeps one of its own (nothing for a backend that cannot).
    fn checkpoint(&mut self, stage_state: Option<Vec<u8>>) -> Result<()> {
        let mut cursor = self.cursor.clone();
        (cursor.stage_wall_s, cursor.stage_cpu_s) = self.stage_times();
        match self.state_at(cursor, stage_state) {
            Some(c) => checkpoint::save(&self.out.dir, &c?),
            None => Ok(()),
        }
    }

    /// The run's state as a checkpoint with the given cursor (None: the backend keeps none).
    fn state_at(
        &mut self,
        cursor: Cursor,
        stage_state: Option<Vec<u8>>,
    ) -> Option<Result<Checkpoint>> {
        let state = self.dem.save_state()?;
        Some((|| {
            self.out.flush()?;
            Ok(Checkpoint {
                case_toml: toml::to_string(self.case).expect("a case serialises"),
                origin: self.origin.clone(),
                cursor,
                summary_json: serde_json::to_string(&self.summary).expect("a summary serialises"),
                particle_steps: self.particle_steps,
                elapsed_s: self.elapsed_s(),
                files: checkpoint::csv_lengths(&self.out.dir)?,
                backend: state?,
                stage_state,
            })
        })())
    }

    /// A finished run keeps its end state (`output.keep_sample`) for cases that go on from it.
    fn keep_sample(&mut self) -> Result<()> {
        if !self.case.output.keep_sample {
            return Ok(());
        }
        let cursor = Cursor {
            stage: self.case.stages.len(),
            ..Default::default()
        };
        match self.state_at(cursor, None) {
            Some(c) => checkpoint::save_sample(&self.out.dir, &c?),
            None => Ok(()),
        }
    }

    fn elapsed_s(&self) -> f64 {
        self.elapsed_before + self.start.elapsed().as_secs_f64()
    }

    /// Run the first `stages` stages; the summary and the backend in its final state.
    pub(crate) fn run_all(mut self, stages: usize) -> Result<(RunSummary, Box<dyn DemBackend>)> {
        let result = (|| {
            let case = self.case;
            for (index, stage) in case.stages.iter().enumerate().take(stages) {
                if index >= self.cursor.stage {
                    self.run_stage(index, stage)?;
                }
            }
            Ok(())
        })();
        self.summary.seconds_per_particle_step = self.elapsed_s() / self.particle_steps.max(1.0);
        match result {
            Ok(()) => {
                self.summary.status = "done".into();
                self.out.summary(&self.summary)?;
                self.out.flush()?;
                if stages == self.case.stages.len() {
                    self.keep_sample()?;
                }
                checkpoint::remove(&self.out.dir);
                Ok((self.summary, self.dem))
            }
            Err(e) => {
                // Keep what was computed: final state in VTK, the summary with the reason and
                // the failed stage's state.
                self.summary.status = format!("failed: {e}");
                let (index, notes) = (self.cursor.stage, std::mem::take(&mut self.cursor.notes));
                if let Some(stage) = self.case.stages.get(index) {
                    let times = self.stage_times();
                    if let Ok(mut s) =
                        self.stage_summary(index, stage.name(), self.cursor.step, times, notes)
                    {
                        s.status = self.summary.status.clone();
                        self.summary.stages.push(s);
                    }
                }
                let _ = self.write_vtk("failed");
                let _ = self.out.flush();
                let _ = self.out.summary(&self.summary);
                Err(e)
            }
        }
    }

    fn sample_height(&self) -> f64 {
        self.dem.top_z().unwrap_or(f64::INFINITY) - self.z_bottom
    }

    fn stress(&self) -> f64 {
        if self.area > 0.0 {
            self.dem.top_force() / self.area
        } else {
            0.0
        }
    }

    pub(super) fn ring_geometry(&self) -> RingGeometry {
        let z_top = self.dem.top_z().unwrap_or(f64::INFINITY);
        RingGeometry {
            width: self.ring_width,
            radius: self.geo_radius,
            z_bottom: self.z_bottom,
            z_top,
        }
    }

    /// The ring statistics of the sample now.
    pub(super) fn rings_now(&mut self) -> Result<Vec<RingRow>> {
        let counts = self.dem.counts()?;
        Ok(ring_stats(
            &self.ring_geometry(),
            self.dem.positions(),
            self.dem.radii(),
            &counts,
        ))
    }

    fn write_rings(&mut self, stage: &str, label: &str) -> Result<()> {
        if self.geo_radius <= 0.0 {
            return Ok(());
        }
        let rows = self.rings_now()?;
        self.out.rings(self.dem.time(), stage, label, &rows)
    }

    fn write_vtk(&mut self, label: &str) -> Result<()> {
        let counts = match self.dem.counts() {
            Ok(c) => c,
            // after a backend failure: the last state we have, without counts
            Err(_) if label == "failed" => crate::dem::ContactCounts {
                n_b: vec![0; self.dem.ids().len()],
                n_c: vec![0; self.dem.ids().len()],
            },
            Err(e) => return Err(e),
        };
        let geo = self.ring_geometry();
        let d = &self.dem;
        let ring: Vec<u32> = d
            .positions()
            .iter()
            .map(|x| geo.ring_of(*x).map(|k| k as u32 + 1).unwrap_or(0))
            .collect();
        let path = self
            .out
            .dir
            .join("vtk")
            .join(format!("particles_{:09}_{label}.vtk", d.step()));
        crate::post::vtk::write_particles(
            &path,
            &format!("grit {} t={:.6e}", self.case.case.name, d.time()),
            &crate::post::vtk::ParticleFields {
                id: d.ids(),
                x: d.positions(),
                v: d.velocities(),
                r: d.radii(),
                class: d.classes(),
                counts: &counts,
                ring: &ring,
            },
        )?;
        let walls = super::paraview::WallScene::of(self.case, d.as_ref());
        self.out.particles_written(d.time(), &path, &walls)
    }

    fn write_histories(&mut self) -> Result<()> {
        let h = &self.case.output.history;
        let t = self.dem.time();
        for &id in &h.particles {
            let d = &self.dem;
            if let Some(i) = d.ids().iter().position(|&q| q == id) {
                let (x, v, f) = (d.positions()[i], d.velocities()[i], d.forces()[i]);
                self.out.particle_row(t, id, x, v, f)?;
            }
        }
        for &[a, b] in &h.contacts {
            let (overlap, state, force) =
                self.dem
                    .contact(a, b)?
                    .unwrap_or((f64::NAN, "far".to_string(), 0.0));
            self.out.contact_row(t, a, b, overlap, force, &state)?;
        }
        Ok(())
    }

    /// Wall-clock and CPU seconds spent in the stage under way, resumed parts included.
    fn stage_times(&self) -> (f64, f64) {
        (
            self.cursor.stage_wall_s + self.stage_start.elapsed().as_secs_f64(),
            self.cursor.stage_cpu_s + crate::cpu::process_seconds() - self.stage_cpu0,
        )
    }

    fn stage_summary(
        &mut self,
        index: usize,
        name: &str,
        steps: u64,
        (wall, cpu): (f64, f64),
        notes: Vec<String>,
    ) -> Result<StageSummary> {
        let counts = self.dem.counts()?;
        let max_overlap_ratio = self
            .dem
            .max_overlap_ratio()
            .max(self.cursor.max_overlap_ratio);
        let d = &self.dem;
        let (x, r) = (d.positions(), d.radii());
        let h = self.sample_height();
        let inside: f64 = x
            .iter()
            .zip(r)
            .filter(|(x, _)| x[2] <= self.z_bottom + h)
            .map(|(_, r)| 4.0 / 3.0 * PI * r.powi(3))
            .sum();
        let porosity = if self.area > 0.0 && h.is_finite() {
            1.0 - inside / (self.area * h)
        } else {
            f64::NAN
        };
        Ok(StageSummary {
            stage: name.into(),
            index,
            status: "done".into(),
            end_time: d.time(),
            steps,
            wall_clock_s: wall,
            cpu_s: cpu,
            stress: self.stress(),
            top_wall_z: d.top_z().unwrap_or(f64::NAN),
            porosity,
            particles: x.len(),
            bonds: counts.n_b.iter().map(|&b| b as u64).sum::<u64>() / 2,
            contacts: counts.n_c.iter().map(|&b| b as u64).sum::<u64>() / 2,
            coordination_number: coordination_number(&counts),
            class_n_b: class_bonds(d.classes(), self.n_classes, &counts),
            rms_speed: d.rms_speed(),
            max_overlap_ratio,
            max_kinetic_energy: self.cursor.max_kinetic_energy,
            notes,
        })
    }

    /// Translational kinetic energy of the particles [J].
    fn kinetic_energy(&self) -> f64 {
        let rho = self.case.material.density;
        let d = &self.dem;
        d.velocities()
            .iter()
            .zip(d.radii())
            .map(|(v, r)| {
                0.5 * rho * 4.0 / 3.0 * PI * r.powi(3) * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            })
            .sum()
    }

    /// The watchdogs: NaN or Inf, too deep an overlap, a particle through a wall.
    fn watch(&mut self, stage: &str) -> Result<()> {
        let max_overlap_ratio = self.dem.max_overlap_ratio();
        self.cursor.max_kinetic_energy = self.cursor.max_kinetic_energy.max(self.kinetic_energy());
        self.cursor.max_overlap_ratio = self.cursor.max_overlap_ratio.max(max_overlap_ratio);
        let d = &self.dem;
        let (ids, x) = (d.ids(), d.positions());
        let unstable = |sign: String, cause: &str, fix: String| GritError::Unstable {
            stage: stage.into(),
            step: d.step(),
            sign,
            cause: cause.into(),
            fix,
        };
        // The step in use: dem.dt, or a produce stage's own dem_dt.
        let dt_fix = format!(
            "lower the time step (now {:.3e} s = {} x the Rayleigh time; dem.dt, or the produce stage's dem_dt)",
            d.dt(),
            crate::dem::params::ratio_text(d.dt() / self.summary.rayleigh_time)
        );
        if let Some(i) = x.iter().position(|x| !x.iter().all(|c| c.is_finite())) {
            return Err(unstable(
                format!("particle {} has a NaN or infinite position", ids[i]),
                "the time step is above the stable limit of the contact stiffness",
                dt_fix,
            ));
        }
        if max_overlap_ratio > MAX_OVERLAP_RATIO {
            return Err(unstable(
                format!("an overlap reached {:.3} of the particle radius (limit {MAX_OVERLAP_RATIO})", max_overlap_ratio),
                "contacts are not resolved: the time step is too large for the impact speed, or a wall moves too fast",
                format!("{dt_fix}, or lower the wall or penetrometer speed"),
            ));
        }
        if let Some(i) = d.outside() {
            return Err(unstable(
                format!("particle {} crossed a wall (at {:?})", ids[i], x[i]),
                "a contact with the wall was too deep for the step",
                format!("{dt_fix}, or lower the wall or penetrometer speed"),
            ));
        }
        Ok(())
    }

    /// The duties of stage `name` (about `expected` steps long).
    pub(super) fn duties(&self, name: &'static str, expected: u64) -> Duties {
        let o = &self.case.output;
        Duties {
            name,
            bar: Progress::new(self.progress, self.quiet, name, expected.max(1)),
            particles: self.dem.ids().len() as f64,
            rings_every: o.rings_every,
            vtk_every: o.vtk_every,
            hist_every: o.history.every,
            checkpoint_every: o.checkpoint_every,
        }
    }

    /// DEM steps from stage step `step` to the next watchdog check, periodic output or
    /// checkpoint (at least 1).
    pub(super) fn steps_to_duty(&self, duties: &Duties, step: u64) -> u64 {
        let s0 = self.dem.step();
        let to_next = |every: u64, at: u64| {
            if every > 0 {
                every - at % every
            } else {
                u64::MAX
            }
        };
        to_next(WATCH_EVERY, step)
            .min(to_next(duties.rings_every, s0))
            .min(to_next(duties.vtk_every, s0))
            .min(to_next(duties.hist_every, s0))
            .min(to_next(duties.checkpoint_every, s0))
            .min(self.steps_to_motion_change(s0))
    }

    /// DEM steps from global step `s0` to the next prescribed velocity change.
    fn steps_to_motion_change(&self, s0: u64) -> u64 {
        let next = self.motion.partition_point(|c| c.step <= s0);
        self.motion.get(next).map_or(u64::MAX, |c| c.step - s0)
    }

    /// The prescribed velocity changes at global step `s`, handed to the DEM.
    fn change_motion(&mut self, s: u64) -> Result<()> {
        let from = self.motion.partition_point(|c| c.step < s);
        let to = self.motion.partition_point(|c| c.step <= s);
        if from == to {
            return Ok(());
        }
        let changes: Vec<(u64, crate::dem::Vec3)> = self.motion[from..to]
            .iter()
            .map(|c| (c.id, c.velocity))
            .collect();
        self.dem.set_prescribed_velocities(&changes)
    }

    /// The duties after the DEM steps from stage step `from` to stage step `to`;
    /// `stage_state`: the state the stage keeps of its own for a checkpoint, if any.
    pub(super) fn after_steps(
        &mut self,
        duties: &Duties,
        from: u64,
        to: u64,
        stage_state: &mut dyn FnMut() -> Result<Option<Vec<u8>>>,
    ) -> Result<()> {
        let name = duties.name;
        self.particle_steps += duties.particles * (to - from) as f64;
        if to.is_multiple_of(WATCH_EVERY) {
            self.watch(name)?;
        }
        let s = self.dem.step();
        if duties.rings_every > 0 && s.is_multiple_of(duties.rings_every) {
            self.write_rings(name, "periodic")?;
        }
        if duties.vtk_every > 0 && s.is_multiple_of(duties.vtk_every) {
            self.write_vtk(name)?;
        }
        if duties.hist_every > 0 && s.is_multiple_of(duties.hist_every) {
            self.write_histories()?;
        }
        self.cursor.step = to;
        // A new motion piece after the outputs of the step (which moved at the old velocity)
        // and before its checkpoint (a run resumed from it goes on with the new one).
        self.change_motion(s)?;
        if duties.checkpoint_every > 0 && s.is_multiple_of(duties.checkpoint_every) {
            let state = stage_state()?;
            self.checkpoint(state)?;
        }
        if to / 200 != from / 200 {
            duties.bar.update(
                to,
                &format!(
                    "t={:.4e} s stress={:.3e} Pa rms={:.2e} m/s",
                    self.dem.time(),
                    self.stress(),
                    self.dem.rms_speed()
                ),
            );
        }
        Ok(())
    }

    /// Step until `control` says done, with the duties between the steps.
    fn run_steps(
        &mut self,
        index: usize,
        name: &'static str,
        max_steps: u64,
        expected: u64,
        mut control: impl FnMut(&mut Self, u64) -> Result<Control>,
    ) -> Result<(u64, String)> {
        let duties = self.duties(name, expected);
        let mut step = self.cursor.step;
        loop {
            let hint = match control(self, step)? {
                Control::Done(note) => {
                    duties.finish();
                    return Ok((step, note));
                }
                Control::Continue => u64::MAX,
                Control::Within(k) => k.max(1),
            };
            if step >= max_steps {
                duties.finish();
                return Err(GritError::StageGuard {
                    stage: name.into(),
                    index,
                    steps: step,
                    detail: format!(
                        "stress {:.4e} Pa, RMS speed {:.3e} m/s, top wall at {:.6e} m",
                        self.stress(),
                        self.dem.rms_speed(),
                        self.dem.top_z().unwrap_or(f64::NAN)
                    ),
                });
            }
            // As many steps as the backend likes, up to the next event, output or watchdog.
            let k = self
                .dem
                .chunk()
                .min(hint)
                .min(max_steps - step)
                .min(self.steps_to_duty(&duties, step))
                .max(1);
            self.dem.run(k)?;
            self.after_steps(&duties, step, step + k, &mut || Ok(None))?;
            step += k;
        }
    }

    /// Run one stage, or finish it where a resumed run stands in it.
    fn run_stage(&mut self, index: usize, stage: &Stage) -> Result<()> {
        let name = stage.name();
        self.stage_start = Instant::now();
        self.stage_cpu0 = crate::cpu::process_seconds();
        if self.cursor.stage != index {
            self.cursor = Cursor {
                stage: index,
                ..Cursor::default()
            };
        }
        // A checkpoint before each stage (a run killed in a stage that writes none, produce
        // on the OpenFOAM fluid, resumes from its start).
        if !self.cursor.started && index > 0 && self.case.output.checkpoint_every > 0 {
            self.checkpoint(None)?;
        }
        // The stage's opening actions, once (a resumed run has them in its checkpoint).
        let opening = !self.cursor.started;
        self.cursor.started = true;
        let mut notes = Vec::new();
        let steps = match stage {
            Stage::Generate { .. } => {
                notes.push(format!(
                    "{} particles placed without overlap",
                    self.dem.ids().len()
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
                        Ok(if step >= min && v < rest {
                            Control::Done(format!(
                                "RMS speed {v:.3e} m/s < {rest:.1e} m/s after {step} steps"
                            ))
                        } else {
                            Control::Continue
                        })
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
                let (st, tol, rest, hold) = (*target_stress, *tolerance, *rest_speed, *hold_steps);
                // The wall follows the servo every step (inside the backend); the criterion is
                // checked at every control call, counting the steps since the last one.
                if opening {
                    let servo = Servo {
                        target_stress: st,
                        max_wall_speed: *max_wall_speed,
                        gain: *gain,
                        approach_fraction: *approach_fraction,
                    };
                    self.dem.set_servo(Some(servo), self.area)?;
                    self.cursor.control = ControlState::Consolidate { held: 0, last: 0 };
                }
                let (s, note) = self.run_steps(index, name, *max_steps, *max_steps, move |d, step| {
                    let sigma = d.stress();
                    let steady = ((st - sigma) / st).abs() < tol && d.dem.rms_speed() < rest;
                    let ControlState::Consolidate { held, last } = &mut d.cursor.control else {
                        unreachable!("set when the stage opened");
                    };
                    *held = if steady { *held + (step - *last).max(1) } else { 0 };
                    *last = step;
                    Ok(if *held >= hold {
                        Control::Done(format!("stress {sigma:.4e} Pa within {:.1} % of {st:.3e} Pa for {hold} steps", tol * 100.0))
                    } else {
                        Control::Continue
                    })
                })?;
                self.dem.set_servo(None, self.area)?;
                notes.push(note);
                s
            }
            Stage::Cement { relax_steps } => {
                if opening {
                    self.dem.cement()?;
                    let c = self.dem.counts()?;
                    self.cursor.notes.push(format!(
                        "{} contacts became bonds",
                        c.n_b.iter().map(|&b| b as u64).sum::<u64>() / 2
                    ));
                }
                let relax = *relax_steps;
                let (s, _) = self.run_steps(index, name, relax, relax, move |_, step| {
                    Ok(if step >= relax {
                        Control::Done(String::new())
                    } else {
                        Control::Within(relax - step)
                    })
                })?;
                let c = self.dem.counts()?;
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
            } => self.perforate(index, opening, *depth, *relax_steps, *max_steps, &mut notes)?,
            Stage::Produce(p) => self.produce(p, &mut notes)?,
            Stage::Run { steps, top_wall } => {
                let n = *steps;
                // The schedule's pieces end at these stage steps; the wall rests after them.
                let dt = self.dem.dt();
                let ends: Vec<(u64, f64)> = top_wall
                    .iter()
                    .scan(0, |at, p| {
                        *at += crate::case::motion_steps(p.duration, dt);
                        Some((*at, p.speed))
                    })
                    .collect();
                self.run_steps(index, name, n, n, move |d, step| {
                    let piece = ends.partition_point(|e| e.0 <= step);
                    if !ends.is_empty() && (step == 0 || ends.iter().any(|e| e.0 == step)) {
                        d.dem
                            .set_top_wall_speed(ends.get(piece).map_or(0.0, |e| e.1))?;
                    }
                    Ok(if step >= n {
                        Control::Done(String::new())
                    } else {
                        let next = ends.get(piece).map_or(u64::MAX, |e| e.0);
                        Control::Within((n - step).min(next - step))
                    })
                })?
                .0
            }
        };
        self.write_rings(name, "end")?;
        self.write_vtk(name)?;
        let mut all_notes = std::mem::take(&mut self.cursor.notes);
        all_notes.append(&mut notes);
        let times = self.stage_times();
        let s = self.stage_summary(index, name, steps, times, all_notes)?;
        eprintln!(
            "  {name}: {steps} steps, t = {:.4e} s, {:.1} s wall, {:.1} s CPU, stress {:.4e} Pa, porosity {:.4}, {} bonds, {} contacts, coordination {:.3}",
            s.end_time, s.wall_clock_s, s.cpu_s, s.stress, s.porosity, s.bonds, s.contacts, s.coordination_number
        );
        self.summary.stages.push(s);
        self.cursor = Cursor {
            stage: index + 1,
            ..Cursor::default()
        };
        self.out.summary(&self.summary)
    }

    fn perforate(
        &mut self,
        index: usize,
        opening: bool,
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
        if opening {
            let top = self.dem.top_z().unwrap_or(self.z_bottom);
            let height = top - self.z_bottom;
            let r_max = self.dem.radii().iter().cloned().fold(0.0, f64::max);
            // Default: the tip stops one largest diameter above the bottom wall (a grain caught
            // between the tip and the rigid bottom would be crushed).
            let depth = depth
                .unwrap_or(height - 2.0 * r_max)
                .min(height - 2.0 * r_max);
            let start_z = top + r_max;
            let geometry = Penetrometer {
                inradius: pen.inradius,
                tip_length: pen.tip_length,
                apex_z: start_z,
                v: -pen.speed,
            };
            self.dem
                .insert_penetrometer(&geometry, geometry.circumradius())?;
            let counts0 = self.dem.counts()?;
            self.cursor.control = ControlState::Perforate(Perforation {
                phase: PerforationPhase::In,
                full_at: None,
                n_b_before: class_bonds(self.dem.classes(), self.n_classes, &counts0),
                start_z,
                end_z: top - depth,
                depth,
            });
            self.write_rings("perforate", "start")?;
        }
        let ControlState::Perforate(p) = &self.cursor.control else {
            unreachable!("set when the stage opened");
        };
        let (start_z, end_z, depth) = (p.start_z, p.end_z, p.depth);
        let dt = self.dem.dt();
        let travel = (start_z - end_z) / (pen.speed * dt);
        let expected = (2.0 * travel) as u64 + relax;
        let speed = pen.speed;
        // Steps (at most `cap`) until the apex, moving as the kernel moves it, satisfies `done`.
        let steps_until = |z0: f64, v: f64, cap: u64, done: &dyn Fn(f64) -> bool| {
            let mut z = z0;
            for k in 1..=cap {
                z += v * dt;
                if done(z) {
                    return k;
                }
            }
            cap
        };
        let (steps, _) = self.run_steps(index, "perforate", max_steps, expected, |d, step| {
            let cap = d.dem.chunk();
            let apex = d.dem.penetrometer_apex();
            let ControlState::Perforate(p) = &mut d.cursor.control else {
                unreachable!("set when the stage opened");
            };
            let hint;
            match p.phase {
                PerforationPhase::In => {
                    let apex = apex.expect("inserted above");
                    if apex <= end_z {
                        p.phase = PerforationPhase::Out;
                        p.full_at = Some(step);
                        hint = steps_until(apex, speed, cap, &|z| z >= start_z);
                        d.dem.set_penetrometer_speed(speed)?;
                    } else {
                        hint = steps_until(apex, -speed, cap, &|z| z <= end_z);
                    }
                }
                PerforationPhase::Out => {
                    let apex = apex.expect("inserted above");
                    if apex >= start_z {
                        p.phase = PerforationPhase::Relax(step);
                        hint = relax.max(1);
                        d.dem.remove_penetrometer()?;
                    } else {
                        hint = steps_until(apex, speed, cap, &|z| z >= start_z);
                    }
                }
                PerforationPhase::Relax(s0) => {
                    if step >= s0 + relax {
                        return Ok(Control::Done(String::new()));
                    }
                    hint = s0 + relax - step;
                }
            }
            if p.full_at == Some(step) {
                let _ = d.write_rings("perforate", "full_penetration");
                let _ = d.write_vtk("full_penetration");
            }
            Ok(Control::Within(hint))
        })?;
        let ControlState::Perforate(p) = &self.cursor.control else {
            unreachable!("set when the stage opened");
        };
        let (nb0, full_at) = (p.n_b_before.clone(), p.full_at);
        let counts1 = self.dem.counts()?;
        let nb1 = class_bonds(self.dem.classes(), self.n_classes, &counts1);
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
