//! What `grit bench coupling` and `grit bench tradeoff` share: the prepared sample (run once or
//! read from a snapshot), a coupled produce run on a copy of it sampled at fixed physical
//! times, and the errors of its series against a reference run.
//!
//! A run is sampled at t_k = k T_s (T_s the sampling period, a multiple of every coupling
//! period benchmarked, so that each sample follows a coupling step of every run): the mean
//! particle speed and the mean drag, pressure and viscous force magnitudes of the last
//! coupling step. The relative error of a series q against the reference r is
//! Σ_k |q(t_k) - r(t_k)| / Σ_k |r(t_k)| (L1 difference over the reference's L1 norm); the error
//! of the time means is reported beside it.
use crate::case::{Case, Container, Fluid as FluidCase, ProduceStage, Stage};
use crate::coupling::adaptive::AdaptiveStats;
use crate::coupling::viscous_skip::ViscousSkip;
use crate::dem::sleep::SleepStats;
use crate::dem::{snapshot, NativeDem, NativeStage};
use crate::error::{GritError, Result};
use crate::post::{ring_stats, ring_width, RingGeometry, RingRow};
use crate::run::production::{prepare, Production, SandRow};
use crate::run::RunOptions;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// The case the benches run by default.
pub const MINI_WATER: &str = include_str!("../../cases/mini/water.toml");

/// The four sampled quantities (Table 7-3's columns).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Quantities {
    pub particle_velocity: f64,
    pub drag: f64,
    pub pressure: f64,
    pub viscous: f64,
}

impl Quantities {
    pub fn get(&self, k: usize) -> f64 {
        [
            self.particle_velocity,
            self.drag,
            self.pressure,
            self.viscous,
        ][k]
    }
    fn from_fn(f: impl Fn(usize) -> f64) -> Self {
        Quantities {
            particle_velocity: f(0),
            drag: f(1),
            pressure: f(2),
            viscous: f(3),
        }
    }
    /// The largest of the four.
    pub fn max(&self) -> f64 {
        (0..4).map(|k| self.get(k)).fold(0.0, f64::max)
    }
}

/// Errors of a sampled run against the reference.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct SeriesErrors {
    /// L1 relative error of the time series [%].
    pub series_percent: Quantities,
    /// Relative error of the time means [%].
    pub mean_percent: Quantities,
    /// The run's time means.
    pub mean: Quantities,
}

/// The time means of a sampled series.
pub fn time_means(v: &[Quantities]) -> Quantities {
    Quantities::from_fn(|k| v.iter().map(|q| q.get(k)).sum::<f64>() / v.len().max(1) as f64)
}

/// `SeriesErrors` of `s` against `reference` over their common samples.
pub fn series_errors(s: &[Quantities], reference: &[Quantities]) -> SeriesErrors {
    let m = s.len().min(reference.len());
    let (ms, mr) = (time_means(&s[..m]), time_means(&reference[..m]));
    let rel = |num: f64, den: f64| if den > 0.0 { 100.0 * num / den } else { 0.0 };
    SeriesErrors {
        series_percent: Quantities::from_fn(|k| {
            let num: f64 = (0..m)
                .map(|i| (s[i].get(k) - reference[i].get(k)).abs())
                .sum();
            let den: f64 = (0..m).map(|i| reference[i].get(k).abs()).sum();
            rel(num, den)
        }),
        mean_percent: Quantities::from_fn(|k| rel((ms.get(k) - mr.get(k)).abs(), mr.get(k).abs())),
        mean: ms,
    }
}

/// `--duration` must be a physical time > 0 [s].
pub fn check_duration(duration: f64) -> Result<()> {
    if duration.is_finite() && duration > 0.0 {
        Ok(())
    } else {
        Err(GritError::invalid(
            "--duration",
            duration,
            "must be a physical time > 0 in seconds",
        ))
    }
}

/// Run `f` on a pool of one thread (the benches time CPU seconds of one thread).
pub fn on_one_thread<T: Send>(f: impl FnOnce() -> Result<T> + Send) -> Result<T> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| GritError::Backend {
            backend: "native".into(),
            message: format!("cannot start a thread: {e}"),
        })?
        .install(f)
}

/// Write a bench report into `out` as `<stem>.txt` (its table), `<stem>.json` and
/// `<stem>.csv` (`csv`: header and rows).
pub fn write_report<R: Serialize + std::fmt::Display>(
    out: &Path,
    stem: &str,
    r: &R,
    csv: &str,
) -> Result<()> {
    let json = serde_json::to_string_pretty(r).expect("serialises");
    for (ext, text) in [
        ("txt", r.to_string().as_str()),
        ("json", &json),
        ("csv", csv),
    ] {
        let p = out.join(format!("{stem}.{ext}"));
        std::fs::write(&p, text)
            .map_err(|e| GritError::io(format!("When writing {}", p.display()), e))?;
    }
    Ok(())
}

/// A sampled coupled run.
#[derive(Clone, Debug)]
pub struct CoupledRun {
    pub samples: Vec<Quantities>,
    pub steps: u64,
    pub wall_s: f64,
    /// User + system CPU seconds of the process over the run (single-threaded: the run's).
    pub cpu_s: f64,
    pub dem_s: f64,
    pub exchange_s: f64,
    pub fluid_s: f64,
    /// CPU seconds in the exchange and the fluid step (the bench's one thread).
    pub coupling_cpu_s: f64,
    pub coupling_steps: u64,
    /// CFD dt of the last fluid step.
    pub cfd_dt: f64,
    pub cells: usize,
    pub sand: SandRow,
    /// Rings at the end of the run.
    pub rings: Vec<RingRow>,
    pub adaptive: Option<AdaptiveStats>,
    pub viscous: ViscousSkip,
    /// The sleeping set's counts over the run (zero when sleeping is off).
    pub sleep: SleepStats,
}

/// The first produce stage of `case`.
pub fn produce_stage(case: &Case, origin: &str) -> Result<ProduceStage> {
    case.stages
        .iter()
        .find_map(|s| match s {
            Stage::Produce(p) => Some(p.clone()),
            _ => None,
        })
        .ok_or_else(|| {
            GritError::invalid(
                "stages",
                origin,
                "the bench needs a case with a produce stage",
            )
        })
}

/// The rings of the sample as the driver draws them (Fig. 5.3).
pub fn ring_geometry(case: &Case, dem: &NativeDem) -> RingGeometry {
    let radius = match case.container {
        Container::Cylinder { diameter, .. } => 0.5 * diameter,
        Container::Box { min, max } => 0.5 * (max[0] - min[0]).min(max[1] - min[1]),
        Container::None => 0.0,
    };
    RingGeometry {
        width: ring_width(case, radius),
        radius,
        z_bottom: dem.walls.bottom.unwrap_or(0.0),
        z_top: dem.walls.top.as_ref().map(|t| t.z).unwrap_or(f64::INFINITY),
    }
}

/// Identity of a prepared sample: a snapshot is refused for another case.
#[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct SnapshotTag {
    case: String,
    particles: usize,
    youngs_modulus: f64,
}

/// The sample as the stages before the first produce stage leave it: read from `snapshot` if
/// that file exists (refused when it was written for another case), else prepared (its run
/// files under `out/prepare`) and written there. The seconds spent preparing (0 when read).
pub fn load_or_prepare(
    case: &Case,
    origin: &str,
    snapshot_path: Option<&Path>,
    out: &Path,
    what: &str,
) -> Result<(NativeDem, f64)> {
    let want = SnapshotTag {
        case: case.case.name.clone(),
        particles: case.class_counts().iter().sum::<u64>() as usize + case.particles.list.len(),
        youngs_modulus: case.material.youngs_modulus,
    };
    let tag_path = |p: &Path| p.with_extension("tag.json");
    if let Some(p) = snapshot_path.filter(|p| p.exists()) {
        let tp = tag_path(p);
        let tag: SnapshotTag = std::fs::read_to_string(&tp)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .ok_or_else(|| {
                GritError::invalid(
                    "--sample",
                    p.display(),
                    format!("has no readable {} naming its case: delete the snapshot to prepare it again", tp.display()),
                )
            })?;
        if tag != want {
            return Err(GritError::invalid(
                "--sample",
                p.display(),
                format!(
                    "is the prepared sample of case '{}' ({} particles, Y = {:e} Pa), not of '{}' ({} particles, Y = {:e} Pa): give another file or delete it",
                    tag.case, tag.particles, tag.youngs_modulus, want.case, want.particles, want.youngs_modulus
                ),
            ));
        }
        eprintln!("{what}: reading the prepared sample {}", p.display());
        return Ok((snapshot::load(p)?, 0.0));
    }
    eprintln!("{what}: preparing the perforated sample of {origin} (once)");
    let t0 = Instant::now();
    let opts = RunOptions {
        out: out.join("prepare"),
        threads: rayon::current_num_threads(),
        progress: false,
        quiet: true,
    };
    let dem = prepare(case, origin, &opts)?.dem;
    let seconds = t0.elapsed().as_secs_f64();
    if let Some(p) = snapshot_path {
        snapshot::save(&dem, p)?;
        let tp = tag_path(p);
        std::fs::write(&tp, serde_json::to_string(&want).expect("serialises"))
            .map_err(|e| GritError::io(format!("When writing {}", tp.display()), e))?;
    }
    Ok((dem, seconds))
}

/// Run the produce stage with fluid `fc` and DEM step `dem_dt` on `dem` (a copy of the
/// prepared sample, left as the run ends) for `duration` seconds, sampled every `period`
/// seconds.
pub fn run_coupled(
    case: &Case,
    fc: &FluidCase,
    stage: &ProduceStage,
    dem: &mut NativeDem,
    dem_dt: f64,
    duration: f64,
    period: f64,
) -> Result<CoupledRun> {
    dem.dt = dem_dt;
    let steps = (duration / dem_dt).round() as u64;
    let mut st = NativeStage::new(dem.clone());
    let (mut prod, _warnings) = Production::new(case, fc, stage, &mut st)?;
    let cells = prod.mesh().n_cells();
    let dem0 = dem.timers;
    let sleep0 = dem.sleep.stats;
    let cpu0 = crate::cpu::process_seconds();
    let wall0 = Instant::now();
    let mut samples = Vec::new();
    let mut next_t = 0.0;
    prod.run(&mut st, steps, |step, _, prod, dem| {
        if step as f64 * dem_dt >= next_t * (1.0 - 1e-9) {
            next_t += period;
            let s = prod.last_sample;
            let v = dem.velocities();
            let vp = v
                .iter()
                .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                .sum::<f64>()
                / v.len().max(1) as f64;
            samples.push(Quantities {
                particle_velocity: vp,
                drag: s.mean_drag,
                pressure: s.mean_pressure,
                viscous: s.mean_viscous,
            });
        }
    })?;
    let sand = prod.sand_row(&st);
    *dem = st.dem;
    let wall_s = wall0.elapsed().as_secs_f64();
    let cpu_s = crate::cpu::process_seconds() - cpu0;
    if dem
        .particles
        .x
        .iter()
        .any(|x| !x.iter().all(|c| c.is_finite()))
    {
        return Err(GritError::Unstable {
            stage: "bench".into(),
            step: dem.step,
            sign: "a particle position is NaN".into(),
            cause: "the coupled run diverged".into(),
            fix: "lower the coupling interval or the DEM time step".into(),
        });
    }
    let t = dem.timers;
    let dem_s = (t.neighbor + t.contacts + t.integrate)
        .saturating_sub(dem0.neighbor + dem0.contacts + dem0.integrate)
        .as_secs_f64();
    let counts = dem.counts();
    let p = &dem.particles;
    let rings = ring_stats(&ring_geometry(case, dem), &p.x, &p.r, &counts);
    Ok(CoupledRun {
        samples,
        steps,
        wall_s,
        cpu_s,
        dem_s,
        exchange_s: prod.timers.exchange.as_secs_f64(),
        fluid_s: prod.timers.fluid.as_secs_f64(),
        coupling_cpu_s: prod.timers.coupling_cpu_s,
        coupling_steps: prod.coupling_steps,
        cfd_dt: prod.fluid.dt(),
        cells,
        sand,
        rings,
        adaptive: prod.adaptive.as_ref().map(|a| a.stats.clone()),
        viscous: prod.viscous_skip.clone(),
        sleep: dem.sleep.stats.since(&sleep0),
    })
}
