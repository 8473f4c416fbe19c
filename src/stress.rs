//! `grit stress CASE`: the numerical stability map of one stage of a case.
//!
//! The stages before the stressed one run once (the prepared sample); then the stressed stage
//! runs from a copy of that sample for every setting of a grid over the DEM step as a fraction
//! of the Rayleigh time (Eq. 3.9), the penetrometer speed (perforate), the inlet velocity and
//! the coupling interval N, i.e. the CFD step N dt (produce), each for the same window of
//! simulated time. A run is classified by measured signs:
//! - the watchdogs of every run (NaN or Inf positions or fluid velocities, an overlap beyond
//!   0.1 of the radius, a particle through a wall): `unstable`, with the sign the watchdog gave;
//! - kinetic energy growth: the largest particle kinetic energy of the window is more than
//!   [`KE_GROWTH`] times that of the run with the smallest dt at the same other settings (the
//!   reference: energy the scheme makes, not energy the loading puts in): `unstable`;
//! - fluid volume loss (produce): the fluid's continuity error, the largest volume imbalance
//!   of a cell over a fluid step (fluxes plus V ∂ε/∂t, over V; coupling.csv `continuity`),
//!   above [`CONTINUITY_BOUND`] at any coupling step: `unstable`. (|Q_in - Q_out| is no sign:
//!   with model A's ∂ε/∂t the grains displace fluid and the two differ by d/dt ∫ε dV.)
//! - a setting the case rules refuse (dt above the Rayleigh time, a CFD cell check):
//!   `refused`, with the rule's message.
//!
//! Outputs: stress.csv (one row a run), stress.png (the map) and each run's own directory.
use crate::case::{Case, Stage};
use crate::error::{GritError, Result};
use crate::post::plot::{line_plot, Series};
use crate::run::{prepare, run_from, RunOptions};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Kinetic energy over the finest-dt run's beyond which a run is called unstable.
pub const KE_GROWTH: f64 = 10.0;
/// Fluid continuity error (a cell's volume imbalance over a step, over its volume) beyond
/// which a run is called unstable; the linear solvers leave ~1e-15.
pub const CONTINUITY_BOUND: f64 = 1e-6;

/// What to sweep; an empty list keeps the case's value.
#[derive(Clone, Debug)]
pub struct StressPlan {
    /// Index of the stressed stage in the case.
    pub stage: usize,
    pub dt_fractions: Vec<f64>,
    pub penetrometer_speeds: Vec<f64>,
    pub inlet_velocities: Vec<f64>,
    pub coupling_intervals: Vec<u64>,
    /// Simulated time of the stressed stage per run [s].
    pub window: f64,
    pub out: PathBuf,
    pub quiet: bool,
}

impl StressPlan {
    /// The default plan for a case: its perforation (or, without one, its last stage) over
    /// dt / dt_r = 0.05 ... 1 and, for a perforation, 3 to 48 m/s.
    pub fn for_case(case: &Case, out: PathBuf) -> Result<StressPlan> {
        let stage = case
            .stages
            .iter()
            .position(|s| matches!(s, Stage::Perforate { .. }))
            .unwrap_or(case.stages.len().saturating_sub(1));
        let perforate = matches!(case.stages.get(stage), Some(Stage::Perforate { .. }));
        Ok(StressPlan {
            stage,
            dt_fractions: vec![0.05, 0.1, 0.2, 0.4, 0.7, 1.0],
            penetrometer_speeds: if perforate {
                vec![3.0, 12.0, 48.0]
            } else {
                Vec::new()
            },
            inlet_velocities: Vec::new(),
            coupling_intervals: Vec::new(),
            window: 5e-5,
            out,
            quiet: false,
        })
    }

    /// The stage by name (the first of that kind).
    pub fn stage_named(case: &Case, name: &str) -> Result<usize> {
        case.stages
            .iter()
            .position(|s| s.name() == name)
            .ok_or_else(|| {
                GritError::invalid(
                    "--stage",
                    name,
                    format!(
                        "the case has no such stage (it has: {})",
                        case.stages
                            .iter()
                            .map(|s| s.name())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })
    }
}

/// One setting of the grid.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Setting {
    pub dt_fraction: f64,
    pub penetrometer_speed: Option<f64>,
    pub inlet_velocity: Option<f64>,
    pub coupling_interval: Option<u64>,
}

#[derive(Clone, Debug, Serialize)]
pub struct StressRow {
    pub run: usize,
    #[serde(flatten)]
    pub setting: Setting,
    pub dt: f64,
    /// "stable", "unstable", "refused" (by the case rules) or "error" (another failure).
    pub verdict: String,
    /// The sign that decided an unstable verdict, or the refusal.
    pub sign: String,
    pub steps: u64,
    pub max_overlap_ratio: f64,
    pub max_kinetic_energy: f64,
    /// max_kinetic_energy over the finest-dt run's at the same other settings.
    pub kinetic_energy_ratio: f64,
    /// Largest fluid continuity error over the coupling steps (produce).
    pub max_continuity_error: f64,
    pub wall_s: f64,
}

fn grid(plan: &StressPlan) -> Vec<Setting> {
    let opt = |v: &[f64]| -> Vec<Option<f64>> {
        if v.is_empty() {
            vec![None]
        } else {
            v.iter().map(|&x| Some(x)).collect()
        }
    };
    let mut out = Vec::new();
    let ns: Vec<Option<u64>> = if plan.coupling_intervals.is_empty() {
        vec![None]
    } else {
        plan.coupling_intervals.iter().map(|&n| Some(n)).collect()
    };
    for &speed in &opt(&plan.penetrometer_speeds) {
        for &u in &opt(&plan.inlet_velocities) {
            for &n in &ns {
                for &f in &plan.dt_fractions {
                    out.push(Setting {
                        dt_fraction: f,
                        penetrometer_speed: speed,
                        inlet_velocity: u,
                        coupling_interval: n,
                    });
                }
            }
        }
    }
    out
}

/// The case of one stress run: the stressed stage alone, with the setting, for the window.
fn stressed_case(case: &Case, plan: &StressPlan, s: &Setting) -> Result<(Case, f64)> {
    let mut c = case.clone();
    let rayleigh = case.time_step()?.rayleigh;
    let dt = s.dt_fraction * rayleigh;
    c.dem.dt = Some(dt);
    c.output.checkpoint_every = 0;
    c.output.vtk_every = 0;
    c.output.rings_every = 0;
    c.output.history = Default::default();
    let mut stage = case.stages[plan.stage].clone();
    let steps = (plan.window / dt).ceil() as u64;
    match &mut stage {
        Stage::Perforate { max_steps, .. } => *max_steps = steps,
        Stage::Produce(p) => {
            p.dem_dt = Some(dt);
            p.duration = Some(plan.window);
            p.steps = None;
        }
        Stage::Settle { max_steps, .. } | Stage::Consolidate { max_steps, .. } => {
            *max_steps = steps
        }
        Stage::Run { steps: n, .. } => *n = steps,
        Stage::Cement { relax_steps } => *relax_steps = steps,
        Stage::Generate { .. } => {
            return Err(GritError::invalid(
                "--stage",
                "generate",
                "places particles and takes no steps: stress a stage that steps",
            ))
        }
    }
    if let Some(v) = s.penetrometer_speed {
        let p = c
            .penetrometer
            .as_mut()
            .ok_or_else(|| GritError::invalid("--speeds", v, "the case has no [penetrometer]"))?;
        p.speed = v;
    }
    if s.inlet_velocity.is_some() || s.coupling_interval.is_some() {
        let f = c.fluid.as_mut().ok_or_else(|| {
            GritError::invalid(
                "--inlet-velocities / --coupling-intervals",
                "given",
                "the case has no [fluid]",
            )
        })?;
        if let Some(u) = s.inlet_velocity {
            f.inlet_velocity = u;
        }
        if let Some(n) = s.coupling_interval {
            f.coupling_interval = crate::case::CouplingInterval::Fixed(n);
        }
        f.dt = None;
    }
    if !matches!(stage, Stage::Produce(_)) {
        // A dry stage alone: its case has no use for the fluid table (and the rules refuse one).
        c.fluid = None;
    }
    c.stages = vec![stage];
    // Through the case rules, as a case file would go.
    let text = toml::to_string(&c).expect("a case serialises");
    Ok((Case::from_toml(&text, "stress setting")?, dt))
}

/// Largest continuity error in a produce run's coupling.csv (0 without one; a NaN is
/// infinite).
fn continuity_error(dir: &Path) -> f64 {
    let Ok(text) = std::fs::read_to_string(dir.join("coupling.csv")) else {
        return 0.0;
    };
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let Some(k) = head.iter().position(|h| *h == "continuity") else {
        return 0.0;
    };
    lines
        .filter_map(|l| l.split(',').nth(k).map(|x| x.parse().unwrap_or(f64::NAN)))
        .fold(
            0.0,
            |m, x: f64| if x.is_nan() { f64::INFINITY } else { m.max(x) },
        )
}

/// Run the plan; the rows also go to `plan.out`/stress.csv and the map to stress.png.
pub fn run(case: &Case, origin: &str, plan: &StressPlan) -> Result<Vec<StressRow>> {
    let settings = grid(plan);
    std::fs::create_dir_all(&plan.out)
        .map_err(|e| GritError::io(format!("When creating {}", plan.out.display()), e))?;
    let opts = |dir: PathBuf| RunOptions {
        out: dir,
        threads: 0,
        progress: false,
        quiet: true,
    };
    let name = case.stages[plan.stage].name();
    if !plan.quiet {
        eprintln!(
            "grit stress: stage {} ({name}) of '{}', {} settings, {:.2e} s each; preparing the sample (stages 1-{})",
            plan.stage + 1,
            case.case.name,
            settings.len(),
            plan.window,
            plan.stage
        );
    }
    let (_, sample) = prepare(case, origin, &opts(plan.out.join("prepare")), plan.stage)?;
    let mut rows = Vec::new();
    for (k, s) in settings.iter().enumerate() {
        let dir = plan.out.join(format!("run-{k:03}"));
        let t0 = std::time::Instant::now();
        let mut row = StressRow {
            run: k,
            setting: s.clone(),
            dt: f64::NAN,
            verdict: "stable".into(),
            sign: String::new(),
            steps: 0,
            max_overlap_ratio: f64::NAN,
            max_kinetic_energy: f64::NAN,
            kinetic_energy_ratio: f64::NAN,
            max_continuity_error: 0.0,
            wall_s: 0.0,
        };
        match stressed_case(case, plan, s) {
            Err(e) => {
                row.verdict = "refused".into();
                row.sign = e.to_string();
            }
            Ok((c, dt)) => {
                row.dt = dt;
                let result = run_from(&c, origin, &opts(dir.clone()), sample.clone());
                // The stage's summary, also of a failed stage (the driver writes it; a NaN
                // there is a JSON null).
                if let Some(st) = std::fs::read_to_string(dir.join("summary.json"))
                    .ok()
                    .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
                    .and_then(|v| v["stages"].as_array()?.last().cloned())
                {
                    let f = |k: &str| st[k].as_f64().unwrap_or(f64::NAN);
                    row.steps = st["steps"].as_u64().unwrap_or(0);
                    row.max_overlap_ratio = f("max_overlap_ratio");
                    row.max_kinetic_energy = f("max_kinetic_energy");
                }
                match result {
                    // The window ended before the stage did: stable over the window.
                    Ok(_) | Err(GritError::StageGuard { .. }) => {}
                    Err(GritError::Unstable { sign, step, .. }) => {
                        row.verdict = "unstable".into();
                        row.sign = format!("{sign} (step {step})");
                    }
                    Err(GritError::CaseFile { message, .. }) => {
                        row.verdict = "refused".into();
                        row.sign = message;
                    }
                    Err(e) => {
                        row.verdict = "error".into();
                        row.sign = e.to_string();
                    }
                }
                row.max_continuity_error = continuity_error(&dir);
            }
        }
        row.wall_s = t0.elapsed().as_secs_f64();
        if !plan.quiet {
            eprintln!(
                "  run {k:3}: dt/dt_r {:.3}{}{}{}: {} {} ({:.1} s)",
                s.dt_fraction,
                s.penetrometer_speed
                    .map(|v| format!(", speed {v} m/s"))
                    .unwrap_or_default(),
                s.inlet_velocity
                    .map(|v| format!(", inlet {v:e} m/s"))
                    .unwrap_or_default(),
                s.coupling_interval
                    .map(|n| format!(", N {n}"))
                    .unwrap_or_default(),
                row.verdict,
                row.sign,
                row.wall_s
            );
        }
        rows.push(row);
    }
    classify_energy_and_volume(&mut rows);
    write_csv(&plan.out.join("stress.csv"), &rows)?;
    plot(&plan.out.join("stress.png"), name, plan, &rows)?;
    Ok(rows)
}

/// The verdicts that compare runs: kinetic energy against the finest-dt run of the same other
/// settings, fluid volume balance.
fn classify_energy_and_volume(rows: &mut [StressRow]) {
    let same = |a: &Setting, b: &Setting| {
        a.penetrometer_speed == b.penetrometer_speed
            && a.inlet_velocity == b.inlet_velocity
            && a.coupling_interval == b.coupling_interval
    };
    let reference: Vec<f64> = rows
        .iter()
        .map(|r| {
            rows.iter()
                .filter(|q| same(&q.setting, &r.setting) && q.max_kinetic_energy.is_finite())
                .min_by(|a, b| a.setting.dt_fraction.total_cmp(&b.setting.dt_fraction))
                .map(|q| q.max_kinetic_energy)
                .unwrap_or(f64::NAN)
        })
        .collect();
    for (r, ke0) in rows.iter_mut().zip(reference) {
        r.kinetic_energy_ratio = r.max_kinetic_energy / ke0;
        if r.verdict != "stable" {
            continue;
        }
        if r.kinetic_energy_ratio > KE_GROWTH {
            r.verdict = "unstable".into();
            r.sign = format!(
                "kinetic energy {:.1} x that of the finest-dt run (limit {KE_GROWTH})",
                r.kinetic_energy_ratio
            );
        } else if r.max_continuity_error > CONTINUITY_BOUND {
            r.verdict = "unstable".into();
            r.sign = format!(
                "fluid volume not conserved: continuity error {:.2e} (limit {CONTINUITY_BOUND:e})",
                r.max_continuity_error
            );
        }
    }
}

fn write_csv(path: &Path, rows: &[StressRow]) -> Result<()> {
    let io = |e| GritError::io(format!("When writing {}", path.display()), e);
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    writeln!(w, "run,dt_fraction,dt,penetrometer_speed,inlet_velocity,coupling_interval,verdict,sign,steps,max_overlap_ratio,max_kinetic_energy,kinetic_energy_ratio,max_continuity_error,wall_s").map_err(io)?;
    let o = |x: Option<f64>| x.map(|v| format!("{v:e}")).unwrap_or_default();
    for r in rows {
        let s = &r.setting;
        writeln!(
            w,
            "{},{},{:e},{},{},{},{},\"{}\",{},{:e},{:e},{:e},{:e},{:.3}",
            r.run,
            s.dt_fraction,
            r.dt,
            o(s.penetrometer_speed),
            o(s.inlet_velocity),
            s.coupling_interval
                .map(|n| n.to_string())
                .unwrap_or_default(),
            r.verdict,
            r.sign.replace('"', "'"),
            r.steps,
            r.max_overlap_ratio,
            r.max_kinetic_energy,
            r.kinetic_energy_ratio,
            r.max_continuity_error,
            r.wall_s
        )
        .map_err(io)?;
    }
    w.flush().map_err(io)
}

/// The map: dt / dt_r against the second axis (speed, inlet velocity or N), one marker
/// series per verdict; with dt alone, against the largest overlap ratio.
fn plot(path: &Path, stage: &str, plan: &StressPlan, rows: &[StressRow]) -> Result<()> {
    type Axis = (&'static str, fn(&StressRow) -> f64);
    let y: Axis = if !plan.penetrometer_speeds.is_empty() {
        ("penetrometer speed [m/s]", |r| {
            r.setting.penetrometer_speed.unwrap_or(f64::NAN)
        })
    } else if !plan.inlet_velocities.is_empty() {
        ("inlet velocity [m/s]", |r| {
            r.setting.inlet_velocity.unwrap_or(f64::NAN)
        })
    } else if !plan.coupling_intervals.is_empty() {
        ("coupling interval N", |r| {
            r.setting
                .coupling_interval
                .map(|n| n as f64)
                .unwrap_or(f64::NAN)
        })
    } else {
        ("max overlap / radius", |r| r.max_overlap_ratio)
    };
    let series: Vec<Series> = ["stable", "unstable", "refused", "error"]
        .iter()
        .map(|v| {
            Series::scatter(
                *v,
                rows.iter()
                    .filter(|r| r.verdict == *v)
                    .map(|r| (r.setting.dt_fraction, (y.1)(r)))
                    .collect(),
            )
        })
        .filter(|s| !s.points.is_empty())
        .collect();
    line_plot(
        path,
        &format!("stability map: {stage}, {:.1e} s per run", plan.window),
        "dt / Rayleigh time",
        y.0,
        &series,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default case (mini water, with a fluid table) stresses its dry perforation alone:
    /// the stressed case passes the case rules without the fluid table.
    #[test]
    fn a_dry_stage_of_a_coupled_case_is_stressed_without_its_fluid() {
        let case = Case::embedded_default();
        assert!(case.fluid.is_some());
        let plan = StressPlan::for_case(&case, PathBuf::from("unused")).unwrap();
        assert_eq!(case.stages[plan.stage].name(), "perforate");
        let s = &grid(&plan)[0];
        let (c, dt) = stressed_case(&case, &plan, s).unwrap();
        assert!(c.fluid.is_none() && c.stages.len() == 1);
        assert_eq!(c.dem.dt, Some(dt));
    }
}
