//! `grit bench coupling`: run time against error for the coupling interval N (thesis Table
//! 7-3's method) on the mini water case.
//!
//! The dry stages of the case (generate ... perforate) run once; each N then starts from a copy
//! of the same perforated sample and runs the produce stage for the same physical time with
//! CFD Δt = N DEM Δt. Every 100 DEM steps (a common multiple of 1, 10, 50 and 100, where
//! every run has just coupled) the mean particle speed and the mean drag, pressure and viscous
//! force magnitudes are sampled. The relative error of N against N = 1 is
//! Σ_k |q_N(t_k) - q_1(t_k)| / Σ_k |q_1(t_k)| (the L1 difference of the two time series over
//! the L1 norm of the reference); the error of the time means is reported beside it.
use super::coupled::{load_or_prepare, produce_stage, run_coupled, series_errors, write_report};
pub use super::coupled::{Quantities, MINI_WATER};
use crate::case::{Case, CouplingInterval};
use crate::dem::NativeStage;
use crate::error::{GritError, Result};
use crate::post::plot::{line_plot, Series};
use crate::run::production::{CouplingSample, Prepared, Production, SandRow};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// DEM steps between two samples: a multiple of every N benchmarked.
pub const SAMPLE_EVERY: u64 = 100;

#[derive(Clone, Debug)]
pub struct Options {
    /// Case text (TOML) and its name in messages; its first produce stage is benchmarked.
    pub case_text: String,
    pub origin: String,
    /// Coupling intervals; the first is the reference (Table 7-3: 1, 10, 50, 100).
    pub intervals: Vec<u64>,
    /// Physical time of each coupled run [s] (Table 7-3: 2e-4 s).
    pub duration: f64,
    pub threads: usize,
    /// Where the prepared sample's run, the table, CSV, JSON and plot go.
    pub out: PathBuf,
    /// Snapshot of the prepared sample: read if it exists, written otherwise.
    pub sample: Option<PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            case_text: MINI_WATER.to_string(),
            origin: "cases/mini/water.toml (embedded)".into(),
            intervals: vec![1, 10, 50, 100],
            duration: 2e-4,
            threads: 0,
            out: PathBuf::from("runs/bench-coupling"),
            sample: None,
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub n: u64,
    pub cfd_dt: f64,
    pub wall_s: f64,
    /// Wall time of the reference over this one's, minus 1 (Table 7-3's "speed up").
    pub speed_up: f64,
    pub share_dem: f64,
    pub share_exchange: f64,
    pub share_fluid: f64,
    /// L1 relative error of the time series against the reference [%].
    pub error_percent: Quantities,
    /// Relative error of the time means against the reference [%].
    pub mean_error_percent: Quantities,
    /// Time means.
    pub mean: Quantities,
    pub produced: usize,
    pub samples: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub case: String,
    pub particles: usize,
    pub cells: usize,
    pub dem_dt: f64,
    pub duration: f64,
    pub threads: usize,
    pub prepare_wall_s: f64,
    pub rows: Vec<Row>,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "grit bench coupling: {} ({} particles, {} cells), DEM dt {:.1e} s, {:.1e} s of coupled flow per run, {} thread(s)",
            self.case, self.particles, self.cells, self.dem_dt, self.duration, self.threads
        )?;
        writeln!(
            f,
            "relative error = L1 difference of the series sampled every {SAMPLE_EVERY} DEM steps over the L1 norm of N = {}'s",
            self.rows.first().map(|r| r.n).unwrap_or(1)
        )?;
        writeln!(
            f,
            "{:>5} {:>9} {:>9} {:>8} | {:>9} {:>9} {:>9} {:>9} | {:>6} {:>6} {:>6}",
            "N",
            "CFD dt",
            "wall [s]",
            "speedup",
            "v_p [%]",
            "drag [%]",
            "press [%]",
            "visc [%]",
            "DEM",
            "exch",
            "fluid"
        )?;
        for r in &self.rows {
            let e = &r.error_percent;
            writeln!(
                f,
                "{:>5} {:>9.1e} {:>9.2} {:>7.0}% | {:>9.3} {:>9.3} {:>9.3} {:>9.3} | {:>5.1}% {:>5.1}% {:>5.1}%",
                r.n,
                r.cfd_dt,
                r.wall_s,
                100.0 * r.speed_up,
                e.particle_velocity,
                e.drag,
                e.pressure,
                e.viscous,
                100.0 * r.share_dem,
                100.0 * r.share_exchange,
                100.0 * r.share_fluid
            )?;
        }
        Ok(())
    }
}

/// Run the bench; writes bench_coupling.{txt,csv,json,png} into `opts.out`.
pub fn run(opts: &Options) -> Result<Report> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| GritError::Backend {
            backend: "native".into(),
            message: format!("cannot start {} threads: {e}", opts.threads),
        })?;
    pool.install(|| run_in_pool(opts))
}

fn run_in_pool(opts: &Options) -> Result<Report> {
    if opts.intervals.is_empty() || opts.intervals.contains(&0) {
        return Err(GritError::invalid(
            "bench coupling intervals",
            format!("{:?}", opts.intervals),
            "give intervals >= 1",
        ));
    }
    if let Some(&n) = opts
        .intervals
        .iter()
        .find(|&&n| !SAMPLE_EVERY.is_multiple_of(n))
    {
        return Err(GritError::invalid(
            "bench coupling interval",
            n,
            format!("must divide {SAMPLE_EVERY} (the sampling period in DEM steps)"),
        ));
    }
    let case = Case::from_toml(&opts.case_text, &opts.origin)?;
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| GritError::io(format!("When creating {}", opts.out.display()), e))?;
    let (dem, prepare_wall_s) = load_or_prepare(
        &case,
        &opts.origin,
        opts.sample.as_deref(),
        &opts.out,
        "bench coupling",
    )?;
    let prepared = Prepared {
        dem,
        summary: Default::default(),
    };
    sweep(opts, &case, &prepared, prepare_wall_s)
}

/// The N sweep from a prepared sample (`prepare` of the same case).
pub fn sweep(
    opts: &Options,
    case: &Case,
    prepared: &Prepared,
    prepare_wall_s: f64,
) -> Result<Report> {
    let stage = produce_stage(case, &opts.origin)?;
    let fluid0 = case.fluid.clone().expect("validated: produce has [fluid]");
    let dem_dt = stage.dem_dt.unwrap_or(prepared.dem.dt);
    let steps = (opts.duration / dem_dt).round() as u64;
    let mut runs = Vec::new();
    for &n in &opts.intervals {
        let mut fc = fluid0.clone();
        fc.coupling_interval = CouplingInterval::Fixed(n);
        fc.dt = None;
        let run = run_coupled(
            case,
            &fc,
            &stage,
            &mut prepared.dem.clone(),
            dem_dt,
            opts.duration,
            SAMPLE_EVERY as f64 * dem_dt,
        )?;
        eprintln!(
            "bench coupling: N = {n:>3}: {:.2} s for {steps} DEM steps ({} fluid steps)",
            run.wall_s, run.coupling_steps
        );
        runs.push((n, run));
    }
    let cells = runs.first().map(|r| r.1.cells).unwrap_or(0);
    let (reference, ref_wall) = (runs[0].1.samples.clone(), runs[0].1.wall_s);
    let rows = runs
        .into_iter()
        .map(|(n, r)| {
            let e = series_errors(&r.samples, &reference);
            Row {
                n,
                cfd_dt: r.cfd_dt,
                wall_s: r.wall_s,
                speed_up: ref_wall / r.wall_s - 1.0,
                share_dem: r.dem_s / r.wall_s,
                share_exchange: r.exchange_s / r.wall_s,
                share_fluid: r.fluid_s / r.wall_s,
                error_percent: e.series_percent,
                mean_error_percent: e.mean_percent,
                mean: e.mean,
                produced: r.sand.produced,
                samples: r.samples.len(),
            }
        })
        .collect();
    let report = Report {
        case: case.case.name.clone(),
        particles: prepared.dem.particles.len(),
        cells,
        dem_dt,
        duration: steps as f64 * dem_dt,
        threads: rayon::current_num_threads(),
        prepare_wall_s,
        rows,
    };
    write_outputs(opts, &report)?;
    Ok(report)
}

fn write_outputs(opts: &Options, r: &Report) -> Result<()> {
    let mut s = String::from("n,cfd_dt,wall_s,speed_up,err_particle_velocity,err_drag,err_pressure,err_viscous,mean_err_particle_velocity,mean_err_drag,mean_err_pressure,mean_err_viscous,share_dem,share_exchange,share_fluid\n");
    for x in &r.rows {
        let (e, m) = (&x.error_percent, &x.mean_error_percent);
        s.push_str(&format!(
            "{},{:e},{:.4},{:.4},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.4},{:.4},{:.4}\n",
            x.n, x.cfd_dt, x.wall_s, x.speed_up, e.particle_velocity, e.drag, e.pressure, e.viscous,
            m.particle_velocity, m.drag, m.pressure, m.viscous, x.share_dem, x.share_exchange, x.share_fluid
        ));
    }
    write_report(&opts.out, "bench_coupling", r, &s)?;
    let names = [
        "particle velocity",
        "drag",
        "pressure force",
        "viscous force",
    ];
    let series: Vec<Series> = (0..4)
        .map(|k| {
            Series::line(
                names[k],
                r.rows
                    .iter()
                    .map(|x| (x.wall_s, x.error_percent.get(k)))
                    .collect(),
            )
            .with_markers()
        })
        .collect();
    line_plot(
        &opts.out.join("bench_coupling.png"),
        "Run time vs relative error, N = 1, 10, 50, 100",
        "wall-clock time of the coupled run [s]",
        "relative error vs N = 1 [%]",
        &series,
    )
}

/// What `produce_from` returns.
#[derive(Clone, Debug, Serialize)]
pub struct ProduceResult {
    pub case: String,
    pub steps: u64,
    pub wall_s: f64,
    pub sand: SandRow,
    pub class_diameters: Vec<f64>,
    pub last: CouplingSample,
    pub max_courant: f64,
}

/// Run the produce stage of `case` on a copy of `prepared` (the same loop as `grit run`'s
/// produce stage without its files): several fluids from one prepared sample.
pub fn produce_from(case: &Case, prepared: &Prepared) -> Result<ProduceResult> {
    let stage = produce_stage(case, &case.case.name)?;
    let fc = case.fluid.clone().expect("validated");
    let mut dem = prepared.dem.clone();
    if let Some(dt) = stage.dem_dt {
        dem.dt = dt;
    }
    let steps = match (stage.duration, stage.steps) {
        (_, Some(s)) => s,
        (Some(d), None) => (d / dem.dt).round().max(1.0) as u64,
        _ => unreachable!("validated"),
    };
    let mut st = NativeStage::new(dem);
    let (mut prod, _) = Production::new(case, &fc, &stage, &mut st)?;
    let t0 = Instant::now();
    let mut max_courant = 0.0f64;
    prod.run(&mut st, steps, |_, ev, _, _| {
        if let Some(s) = &ev.sample {
            max_courant = max_courant.max(s.courant_max);
        }
    })?;
    Ok(ProduceResult {
        case: case.case.name.clone(),
        steps,
        wall_s: t0.elapsed().as_secs_f64(),
        sand: prod.sand_row(&st),
        class_diameters: case.particles.classes.iter().map(|c| c.diameter).collect(),
        last: prod.last_sample,
        max_courant,
    })
}
