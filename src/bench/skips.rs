//! `grit bench skips`: each skip of issue 7 item 4 measured against the same produce window
//! run without it, side by side in one run on one thread (CPU seconds by getrusage).
//!
//! From the prepared sample (module [`super::coupled`]) every run covers the same physical
//! window. The baseline is the case with every skip off: sleeping off, the one-phase PISO
//! (src/fluid/piso.rs), the viscous force forced on. Rows, each a pair of runs (without the
//! skip, with it), the error that of the run with the skip against the run without:
//! - particles at rest: the baseline vs the baseline with the sleeping set on
//!   (src/dem/sleep.rs), at the case's `sleep_speed` and at 10 times it;
//! - alpha equation: the same one-phase flow through the two-phase VOF (src/fluid/vof.rs) as
//!   a tracer run of two identical phases (the fluid as reservoir and as injected fluid), vs
//!   the one-phase PISO, which has no alpha equation, both with ε frozen over each fluid step
//!   (the VOF has no solid-flux ∂ε/∂t);
//! - viscous force: the baseline vs the baseline with `viscous_force = false`;
//! - dry stages: the baseline's measured CPU seconds of the exchange and the fluid per DEM
//!   step times the DEM steps of the stages before the produce stage (their physics has no
//!   fluid, so leaving it out is exact: error zero by construction, not measured).
use super::coupled::{
    check_duration, load_or_prepare, on_one_thread, produce_stage, run_coupled, series_errors,
    time_means, write_report, CoupledRun, Quantities, SeriesErrors, MINI_WATER,
};
use crate::case::{Case, Fluid as FluidCase};
use crate::dem::sleep::SleepParams;
use crate::dem::{snapshot, NativeDem};
use crate::error::{GritError, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug)]
pub struct Options {
    pub case_text: String,
    pub origin: String,
    /// Physical time of each run [s].
    pub duration: f64,
    /// Seconds of the produce stage (every skip off) run before the window: the window then
    /// starts from the sample as that leaves it, with the fluid restarted at rest.
    pub warmup: f64,
    pub out: PathBuf,
    /// Snapshot of the prepared sample: read if it exists, written otherwise.
    pub sample: Option<PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            case_text: MINI_WATER.to_string(),
            origin: "cases/mini/water.toml (embedded)".into(),
            duration: 2e-4,
            warmup: 0.0,
            out: PathBuf::from("runs/bench-skips"),
            sample: None,
        }
    }
}

/// One skip: the run without it and the run with it.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub skip: String,
    /// CPU seconds without and with the skip (None: not a pair of runs), and the saving.
    pub cpu_without_s: Option<f64>,
    pub cpu_with_s: Option<f64>,
    pub saved_s: f64,
    pub saved_percent: Option<f64>,
    /// CPU seconds of the exchange and the fluid steps alone, without and with the skip.
    pub coupling_cpu_without_s: Option<f64>,
    pub coupling_cpu_with_s: Option<f64>,
    /// None: not measured (the dry stages, exact by construction).
    pub errors: Option<SeriesErrors>,
    /// Time means of the run without the skip (those with it are in `errors`).
    pub mean_without: Option<Quantities>,
    /// The sampled series of the runs without and with the skip (skips.json only).
    pub series_without: Vec<Quantities>,
    pub series_with: Vec<Quantities>,
    /// Largest |porosity difference| and |N_b difference| over the rings at the end.
    pub ring_porosity_diff: Option<f64>,
    pub ring_nb_diff: Option<f64>,
    /// Particles at rest: share of particle-steps slept through and of pair evaluations
    /// skipped in the run with the skip.
    pub asleep_share: Option<f64>,
    pub pairs_skipped_share: Option<f64>,
    pub note: String,
}

#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub case: String,
    pub particles: usize,
    pub duration: f64,
    pub warmup: f64,
    pub sample_period: f64,
    pub dem_dt: f64,
    /// DEM steps of the stages before the produce stage.
    pub dry_steps: u64,
    pub prepare_s: f64,
    pub rows: Vec<Row>,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "grit bench skips: {} ({} particles), {:.1e} s of the produce stage per run after {:.1e} s of it (DEM dt {:.1e} s), sampled every {:.1e} s; CPU seconds, one thread; errors: L1 relative series error of the run with the skip against the run without [%]",
            self.case, self.particles, self.duration, self.warmup, self.dem_dt, self.sample_period
        )?;
        writeln!(
            f,
            "{:<28} {:>9} {:>9} {:>8} {:>7} | {:>7} {:>7} {:>7} {:>7} | {:>7} {:>7} | {:>6} {:>6}",
            "skip",
            "without",
            "with",
            "saved",
            "saved%",
            "v_p",
            "drag",
            "press",
            "visc",
            "d_phi",
            "d_N_b",
            "asleep",
            "pairs"
        )?;
        let opt = |v: Option<f64>, w: usize, p: usize| match v {
            Some(v) => format!("{v:>w$.p$}"),
            None => format!("{:>w$}", "-"),
        };
        for r in &self.rows {
            let e = r.errors.map(|e| e.series_percent);
            writeln!(
                f,
                "{:<28} {} {} {:>8.2} {} | {} {} {} {} | {} {} | {} {}",
                r.skip,
                opt(r.cpu_without_s, 9, 2),
                opt(r.cpu_with_s, 9, 2),
                r.saved_s,
                opt(r.saved_percent, 7, 1),
                opt(e.map(|e| e.particle_velocity), 7, 3),
                opt(e.map(|e| e.drag), 7, 3),
                opt(e.map(|e| e.pressure), 7, 3),
                opt(e.map(|e| e.viscous), 7, 3),
                opt(r.ring_porosity_diff, 7, 4),
                opt(r.ring_nb_diff, 7, 3),
                opt(r.asleep_share, 6, 3),
                opt(r.pairs_skipped_share, 6, 3),
            )?;
        }
        for r in &self.rows {
            let fluid = match (r.coupling_cpu_without_s, r.coupling_cpu_with_s) {
                (Some(a), Some(b)) => {
                    format!(" (exchange + fluid CPU {a:.3} s without, {b:.3} s with)")
                }
                _ => String::new(),
            };
            writeln!(f, "{}: {}{fluid}", r.skip, r.note)?;
        }
        Ok(())
    }
}

/// Run the bench on one thread; writes skips.{txt,csv,json} into `opts.out`.
pub fn run(opts: &Options) -> Result<Report> {
    check_duration(opts.duration)?;
    if !(opts.warmup.is_finite() && opts.warmup >= 0.0) {
        return Err(GritError::invalid(
            "--warmup",
            opts.warmup,
            "must be a physical time >= 0 in seconds",
        ));
    }
    on_one_thread(|| run_in_pool(opts))
}

/// The pair (without, with) of one skip as a row.
fn row(skip: &str, without: &CoupledRun, with: &CoupledRun, note: String) -> Row {
    let (mut d_phi, mut d_nb) = (0.0f64, 0.0f64);
    for (a, b) in with.rings.iter().zip(&without.rings) {
        d_phi = d_phi.max((a.porosity - b.porosity).abs());
        d_nb = d_nb.max((a.n_b - b.n_b).abs());
    }
    let s = with.sleep;
    let share = |a: u64, b: u64| (b > 0).then(|| a as f64 / b as f64);
    Row {
        skip: skip.into(),
        cpu_without_s: Some(without.cpu_s),
        cpu_with_s: Some(with.cpu_s),
        saved_s: without.cpu_s - with.cpu_s,
        saved_percent: Some(100.0 * (without.cpu_s - with.cpu_s) / without.cpu_s),
        coupling_cpu_without_s: Some(without.coupling_cpu_s),
        coupling_cpu_with_s: Some(with.coupling_cpu_s),
        errors: Some(series_errors(&with.samples, &without.samples)),
        mean_without: Some(time_means(&without.samples)),
        series_without: without.samples.clone(),
        series_with: with.samples.clone(),
        ring_porosity_diff: Some(d_phi),
        ring_nb_diff: Some(d_nb),
        asleep_share: share(s.asleep_steps, s.particle_steps),
        pairs_skipped_share: share(s.pairs_skipped, s.pair_evaluations),
        note,
    }
}

fn run_in_pool(opts: &Options) -> Result<Report> {
    let case = Case::from_toml(&opts.case_text, &opts.origin)?;
    let stage = produce_stage(&case, &opts.origin)?;
    let mut base = case.fluid.clone().expect("validated: produce has [fluid]");
    if base.reservoir.is_some() {
        return Err(GritError::invalid(
            "fluid.reservoir",
            &opts.origin,
            "grit bench skips measures the skips of a one-phase produce stage: give a case without a reservoir fluid",
        ));
    }
    base.viscous_force = Some(true);
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| GritError::io(format!("When creating {}", opts.out.display()), e))?;
    let what = "bench skips";
    let (mut dem, prepare_s) =
        load_or_prepare(&case, &opts.origin, opts.sample.as_deref(), &opts.out, what)?;
    let dry_steps = dem.step;
    dem.set_sleep(None);
    let dem_dt = stage.dem_dt.unwrap_or(dem.dt);
    let period = opts.duration / 50.0;
    let run = |name: &str, fc: &FluidCase, mut d: NativeDem, t: f64| -> Result<CoupledRun> {
        eprintln!("{what}: {name} ...");
        let r = run_coupled(&case, fc, &stage, &mut d, dem_dt, t, period)?;
        eprintln!("{what}: {name}: {:.2} s CPU", r.cpu_s);
        Ok(r)
    };
    if opts.warmup > 0.0 {
        dem = warmed(opts, &case, &base, &stage, dem, dem_dt)?;
    }
    let run = |name: &str, fc: &FluidCase, d: NativeDem| run(name, fc, d, opts.duration);
    let baseline = run("baseline (no skip)", &base, dem.clone())?;
    let mut rows = Vec::new();

    let d = &case.dem;
    for k in [1.0, 10.0] {
        let p = SleepParams {
            speed: k * d.sleep_speed,
            steps: d.sleep_steps,
            balance: d.sleep_balance,
        };
        let name = format!("particles at rest v_s={:.0e}", p.speed);
        let mut sleepy = dem.clone();
        sleepy.set_sleep(Some(p));
        let r = run(&name, &base, sleepy)?;
        rows.push(row(
            &name,
            &baseline,
            &r,
            format!(
                "sleeping set (src/dem/sleep.rs), v_s = {:.1e} m/s, K = {} steps, balance {:.0e}; {} fell asleep, {} woken",
                p.speed, p.steps, p.balance, r.sleep.fell_asleep, r.sleep.woken
            ),
        ));
    }

    // The VOF has no solid-flux ∂ε/∂t (the case rules refuse it with two phases), so both runs
    // of this row freeze ε over each fluid step: they differ by the alpha equation only.
    let mut piso = base.clone();
    piso.ddt_void_fraction = false;
    let mut vof = piso.clone();
    vof.reservoir = Some(base.phase.clone());
    vof.reservoir_density = base.density;
    vof.reservoir_viscosity = base.viscosity;
    let with_alpha = run("alpha equation (VOF tracer, ε frozen)", &vof, dem.clone())?;
    let without_alpha = run(
        "alpha equation skipped (PISO, ε frozen)",
        &piso,
        dem.clone(),
    )?;
    rows.push(row(
        "alpha equation",
        &with_alpha,
        &without_alpha,
        "without: the two-phase VOF (src/fluid/vof.rs) with the fluid as both phases (a tracer front entering at the inlet); with the skip: the one-phase PISO (src/fluid/piso.rs); both with ddt_void_fraction = false, which the VOF needs".into(),
    ));

    let mut dry = base.clone();
    dry.viscous_force = Some(false);
    let no_visc = run("viscous force dropped", &dry, dem.clone())?;
    rows.push(row(
        "viscous force",
        &baseline,
        &no_visc,
        "without: V div tau computed (viscous_force = true); with: dropped (false); its own column is 100 % by definition".into(),
    ));

    let per_step = baseline.coupling_cpu_s / baseline.steps.max(1) as f64;
    let saved = per_step * dry_steps as f64;
    rows.push(Row {
        skip: "dry stages".into(),
        cpu_without_s: None,
        cpu_with_s: None,
        saved_s: saved,
        saved_percent: None,
        coupling_cpu_without_s: None,
        coupling_cpu_with_s: None,
        errors: None,
        mean_without: None,
        series_without: Vec::new(),
        series_with: Vec::new(),
        ring_porosity_diff: None,
        ring_nb_diff: None,
        asleep_share: None,
        pairs_skipped_share: None,
        note: format!(
            "the baseline's measured exchange + fluid CPU, {per_step:.3e} s per DEM step ({:.3} s over {} steps), times the {dry_steps} DEM steps of the stages before the produce stage (saved, not measured as a run: a mesh over the unconsolidated fill would be another run); error zero by construction, their physics has no fluid",
            baseline.coupling_cpu_s, baseline.steps
        ),
    });
    let report = Report {
        case: case.case.name.clone(),
        particles: dem.particles.len(),
        duration: opts.duration,
        warmup: opts.warmup,
        sample_period: period,
        dem_dt,
        dry_steps,
        prepare_s,
        rows,
    };
    write_outputs(&opts.out, &report)?;
    Ok(report)
}

/// The sample after `opts.warmup` seconds of the produce stage with every skip off: read from
/// `<sample stem>.after<warmup>s.<hash of the stage and fluid>.snap` beside `--sample` if that
/// exists, else run and written there (delete it with the sample it was made from).
fn warmed(
    opts: &Options,
    case: &Case,
    fc: &FluidCase,
    stage: &crate::case::ProduceStage,
    mut dem: NativeDem,
    dem_dt: f64,
) -> Result<NativeDem> {
    // Keyed by the produce stage and fluid as well: a case changed since (a servo switched
    // on, another inlet velocity) must not start from a sample warmed up under the old one.
    let key = {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        format!("{stage:?}{fc:?}").hash(&mut h);
        h.finish()
    };
    let path = opts.sample.as_deref().map(|p| {
        let stem = p.file_stem().and_then(|x| x.to_str()).unwrap_or("sample");
        p.with_file_name(format!("{stem}.after{}s.{key:016x}.snap", opts.warmup))
    });
    if let Some(p) = path.as_deref().filter(|p| p.exists()) {
        eprintln!("bench skips: reading the warmed-up sample {}", p.display());
        return snapshot::load(p);
    }
    eprintln!(
        "bench skips: {:.1e} s of the produce stage before the window (once)",
        opts.warmup
    );
    run_coupled(case, fc, stage, &mut dem, dem_dt, opts.warmup, opts.warmup)?;
    if let Some(p) = &path {
        snapshot::save(&dem, p)?;
    }
    Ok(dem)
}

fn write_outputs(out: &Path, r: &Report) -> Result<()> {
    let mut s = String::from("skip,cpu_without_s,cpu_with_s,saved_s,saved_percent,coupling_cpu_without_s,coupling_cpu_with_s,err_particle_velocity,err_drag,err_pressure,err_viscous,mean_err_particle_velocity,mean_err_drag,mean_err_pressure,mean_err_viscous,ring_porosity_diff,ring_nb_diff,asleep_share,pairs_skipped_share\n");
    let opt = |v: Option<f64>| v.map(|v| format!("{v:.6}")).unwrap_or_default();
    for x in &r.rows {
        let e = x.errors.map(|e| e.series_percent);
        let m = x.errors.map(|e| e.mean_percent);
        s.push_str(&format!(
            "\"{}\",{},{},{:.4},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            x.skip,
            opt(x.cpu_without_s),
            opt(x.cpu_with_s),
            x.saved_s,
            opt(x.saved_percent),
            opt(x.coupling_cpu_without_s),
            opt(x.coupling_cpu_with_s),
            opt(e.map(|e| e.particle_velocity)),
            opt(e.map(|e| e.drag)),
            opt(e.map(|e| e.pressure)),
            opt(e.map(|e| e.viscous)),
            opt(m.map(|e| e.particle_velocity)),
            opt(m.map(|e| e.drag)),
            opt(m.map(|e| e.pressure)),
            opt(m.map(|e| e.viscous)),
            opt(x.ring_porosity_diff),
            opt(x.ring_nb_diff),
            opt(x.asleep_share),
            opt(x.pairs_skipped_share),
        ));
    }
    write_report(out, "skips", r, &s)
}
