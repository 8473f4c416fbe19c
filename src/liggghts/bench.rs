//! LIGGGHTS's speed on a given sample, for `grit bench dem` (native vs LIGGGHTS side by side):
//! the sample is written as a deck (same material, walls and contact law as a grit run, top
//! wall at rest) and run by Debian's stock `liggghts` with liggghts-ext preloaded, on 1 rank
//! or under `mpirun -np N`; the time is LIGGGHTS's own "Loop time" of the measured run, so no
//! grit overhead (pipes, gathers) is in it.
use super::export::CEMENT_COMMAND;
use super::library::extension_path;
use super::translate::Translation;
use crate::case::Case;
use crate::dem::particles::ParticleSet;
use crate::dem::{NativeDem, Vec3};
use crate::error::{GritError, Result};
use std::path::Path;
use std::process::Command;

/// The state to time: a case (material, container, time step) and the particles.
pub struct BenchSample<'a> {
    pub case: &'a Case,
    pub particles: ParticleSet,
    /// Top wall height [m] (None: the container height).
    pub top_z: Option<f64>,
    /// Cement before timing (every contact a bond, as in a cemented sample).
    pub cemented: bool,
}

impl<'a> BenchSample<'a> {
    /// The native kernel's current state (e.g. the consolidated sample the native bench uses).
    pub fn from_native(case: &'a Case, dem: &NativeDem, cemented: bool) -> BenchSample<'a> {
        BenchSample {
            case,
            particles: dem.particles.clone(),
            top_z: dem.walls.top.as_ref().map(|t| t.z),
            cemented,
        }
    }

    /// Explicit arrays (ids 0..n in this order).
    pub fn from_arrays(
        case: &'a Case,
        x: &[Vec3],
        v: &[Vec3],
        r: &[f64],
        top_z: Option<f64>,
        cemented: bool,
    ) -> BenchSample<'a> {
        let mut p = ParticleSet::default();
        for i in 0..x.len() {
            p.push(
                i as u64,
                0,
                x[i],
                v[i],
                [0.0; 3],
                r[i],
                case.material.density,
                false,
            );
        }
        BenchSample {
            case,
            particles: p,
            top_z,
            cemented,
        }
    }
}

/// One measurement.
#[derive(Clone, Debug)]
pub struct BenchResult {
    pub seconds_per_particle_step: f64,
    /// LIGGGHTS's loop time of the measured run [s].
    pub loop_seconds: f64,
    pub particles: usize,
    pub steps: u64,
    pub ranks: usize,
}

/// Seconds per particle-step of LIGGGHTS on `sample`: `warmup` steps (contacts form, then
/// cementation if asked), then `steps` timed, on `ranks` MPI ranks (1: no mpirun). The deck
/// and log stay in `dir`.
pub fn liggghts_seconds_per_particle_step(
    sample: &BenchSample,
    steps: u64,
    ranks: usize,
    dir: &Path,
) -> Result<BenchResult> {
    let mut case = sample.case.clone();
    case.backend.dem_ranks = ranks;
    let tr = Translation::with_particles(&case, "", sample.particles.clone(), sample.top_z)?;
    tr.write_files(dir)?;
    let mut deck = String::new();
    for c in &tr.setup {
        if c.starts_with("fix grit_ext ") {
            continue;
        }
        deck += c;
        deck.push('\n');
    }
    deck += "thermo_style custom step atoms ke\nthermo 1000000\nrun 10\n";
    if sample.cemented {
        deck += CEMENT_COMMAND;
        deck += "\nrun 1\n";
    }
    deck += &format!("run {steps}\n");
    let input = dir.join("in.bench");
    std::fs::write(&input, deck)
        .map_err(|e| GritError::io(format!("When writing {}", input.display()), e))?;
    let ext = extension_path();
    let mut cmd = if ranks > 1 {
        let mut c = Command::new("mpirun");
        c.arg("-np")
            .arg(ranks.to_string())
            .arg("--oversubscribe")
            .arg("-x")
            .arg(format!("LD_PRELOAD={}", ext.display()));
        if unsafe { libc::geteuid() } == 0 {
            c.arg("--allow-run-as-root");
        }
        c.arg("liggghts");
        c
    } else {
        let mut c = Command::new("liggghts");
        c.env("LD_PRELOAD", &ext);
        c
    };
    cmd.current_dir(dir)
        .arg("-in")
        .arg("in.bench")
        .arg("-echo")
        .arg("none")
        .arg("-log")
        .arg("log.bench");
    let out = cmd.output().map_err(|e| GritError::Backend {
        backend: "liggghts".into(),
        message: format!("cannot run liggghts: {e} (apt-get install liggghts openmpi-bin)"),
    })?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.status.success() {
        let tail: Vec<&str> = text.lines().rev().take(20).collect();
        return Err(GritError::Backend {
            backend: "liggghts".into(),
            message: format!(
                "the bench run failed ({}):\n{}\n{}",
                out.status,
                tail.into_iter().rev().collect::<Vec<_>>().join("\n"),
                String::from_utf8_lossy(&out.stderr)
            ),
        });
    }
    // "Loop time of T on P procs for N steps with A atoms" of the last run
    let line = text
        .lines()
        .rfind(|l| l.starts_with("Loop time of"))
        .ok_or_else(|| GritError::Backend {
            backend: "liggghts".into(),
            message: format!(
                "no 'Loop time' in the LIGGGHTS output (log in {})",
                dir.join("log.bench").display()
            ),
        })?;
    let w: Vec<&str> = line.split_whitespace().collect();
    let num = |i: usize| w.get(i).and_then(|s| s.parse::<f64>().ok());
    let (t, n, a) = (num(3), num(8), num(11));
    match (t, n, a) {
        (Some(t), Some(n), Some(a)) if n > 0.0 && a > 0.0 => Ok(BenchResult {
            seconds_per_particle_step: t / (n * a),
            loop_seconds: t,
            particles: a as usize,
            steps: n as u64,
            ranks,
        }),
        _ => Err(GritError::Backend {
            backend: "liggghts".into(),
            message: format!("cannot read '{line}'"),
        }),
    }
}

/// Wall seconds of the parts of a coupled step that LIGGGHTS and grit's worker take, on
/// `ranks` MPI ranks: one DEM step, one gather of every atom to grit, one scatter of the
/// external forces.
#[derive(Clone, Copy, Debug)]
pub struct WorkerTimes {
    pub ranks: usize,
    pub particles: usize,
    /// Per DEM step of a `run` (no gather in it).
    pub step_s: f64,
    /// Per gather of every atom's state into grit (median of 3).
    pub gather_s: f64,
    /// Per scatter of every atom's external force from grit (median of 3).
    pub scatter_s: f64,
}

fn median3(mut f: impl FnMut() -> Result<f64>) -> Result<f64> {
    let mut t = [f()?, f()?, f()?];
    t.sort_by(f64::total_cmp);
    Ok(t[1])
}

/// [`WorkerTimes`] of `sample` through grit's worker (as `grit run` drives it): started on
/// `ranks` ranks from the sample, warmed up (and cemented if asked), then `steps` steps timed.
/// The deck and logs stay in `dir`.
pub fn worker_times(
    sample: &BenchSample,
    steps: u64,
    ranks: usize,
    dir: &Path,
) -> Result<WorkerTimes> {
    use super::LiggghtsDem;
    use std::time::Instant;
    let mut case = sample.case.clone();
    case.backend.dem_ranks = ranks;
    let tr = Translation::with_particles(
        &case,
        &dir.display().to_string(),
        sample.particles.clone(),
        sample.top_z,
    )?;
    tr.write_files(dir)?;
    let mut dem = LiggghtsDem::start(&dir.join("log.worker"), &tr.setup, ranks)?;
    dem.auto_counts = false;
    dem.advance(10)?;
    if sample.cemented {
        dem.cement()?;
        dem.advance(1)?;
    }
    let t0 = Instant::now();
    dem.worker()
        .command(&format!("run {steps} pre no post no"))?;
    let step_s = t0.elapsed().as_secs_f64() / steps as f64;
    let gather_s = median3(|| {
        let t0 = Instant::now();
        dem.gather()?;
        Ok(t0.elapsed().as_secs_f64())
    })?;
    let forces = vec![[0.0; 3]; dem.ids().len()];
    let scatter_s = median3(|| {
        let t0 = Instant::now();
        dem.set_external_forces(&forces)?;
        Ok(t0.elapsed().as_secs_f64())
    })?;
    let particles = dem.ids().len();
    dem.close()?;
    Ok(WorkerTimes {
        ranks,
        particles,
        step_s,
        gather_s,
        scatter_s,
    })
}
