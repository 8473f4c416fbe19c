//! `grit bench tradeoff`: run time against error over the numerical settings of the produce
//! stage, and the cheapest setting within an error budget.
//!
//! The dry stages run once (or the prepared sample is read from `--sample`); a reference run
//! at the finest settings (N = 1, DEM dt = 0.1 of the Rayleigh time, `divided` void fraction,
//! the case's mesh and skin, viscous force on) then a run per setting, each changing one knob
//! or a pair of knobs, from a copy of the same sample for the same physical time:
//! - coupling interval N (fixed, or `adaptive`, src/coupling/adaptive.rs);
//! - DEM dt as a fraction of the Rayleigh time (Eq. 3.9);
//! - void-fraction model (`centre`, `divided`);
//! - mesh resolution (the `[fluid.mesh]` counts);
//! - neighbour skin (a fraction of the smallest radius);
//! - Young's-modulus scaling by s (a change of physics: the sample is prepared again with Y s
//!   and its dt_r, Eq. 3.9, scales as s^-1/2, so the same dt fraction is a larger dt);
//! - the viscous force left to the measured skip (src/coupling/viscous_skip.rs).
//!
//! Each run is sampled at fixed physical times (module [`super::coupled`]); its error is the
//! largest of the four L1 relative series errors (mean particle speed, drag, pressure and
//! viscous force) against the reference. Produced sand mass, ring porosity and N_b at the end
//! are reported beside it. Times are the CPU seconds of the run (getrusage, one thread).
use super::coupled::{
    check_duration, load_or_prepare, on_one_thread, produce_stage, run_coupled, series_errors,
    write_report, CoupledRun, SeriesErrors, MINI_WATER,
};
use crate::case::{Case, CouplingInterval, Fluid as FluidCase};
use crate::dem::params::rayleigh_time;
use crate::dem::NativeDem;
use crate::error::{GritError, Result};
use crate::post::plot::{line_plot, Series};
use serde::Serialize;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug)]
pub struct Options {
    pub case_text: String,
    pub origin: String,
    /// Physical time of each coupled run [s].
    pub duration: f64,
    /// Error budget [%] on the largest of the four series errors.
    pub budget: f64,
    pub out: PathBuf,
    /// Snapshot of the prepared sample: read if it exists, written otherwise (the Y-scaled
    /// samples go beside it, `<stem>.Y<s>.snap`).
    pub sample: Option<PathBuf>,
    /// Young's-modulus scale factors to offer (each prepares its own sample).
    pub youngs_scales: Vec<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            case_text: MINI_WATER.to_string(),
            origin: "cases/mini/water.toml (embedded)".into(),
            duration: 2e-4,
            budget: 5.0,
            out: PathBuf::from("runs/bench-tradeoff"),
            sample: None,
            youngs_scales: vec![0.1],
        }
    }
}

/// The reference's DEM dt as a fraction of the Rayleigh time.
pub const REFERENCE_DT_FRACTION: f64 = 0.1;

/// One point of the settings space.
#[derive(Clone, Debug, Serialize)]
pub struct Setting {
    pub name: String,
    pub interval: String,
    pub dt_fraction: f64,
    pub void_fraction: String,
    /// n_core, n_transition, n_outer, n_z.
    pub mesh: [usize; 4],
    /// Verlet skin / smallest radius.
    pub skin: f64,
    pub youngs_scale: f64,
    /// None: the measured skip decides.
    pub viscous_force: Option<bool>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub setting: Setting,
    pub dem_dt: f64,
    pub cfd_dt_last: f64,
    pub cells: usize,
    pub steps: u64,
    pub coupling_steps: u64,
    pub cpu_s: f64,
    pub wall_s: f64,
    /// Reference CPU time over this one's.
    pub speedup: f64,
    pub errors: SeriesErrors,
    /// Largest of the four series errors [%] (the budget's measure).
    pub error_percent: f64,
    pub produced: usize,
    pub produced_mass: f64,
    /// |M - M_ref| / M_ref [%] (None when the reference produced nothing).
    pub sand_mass_error_percent: Option<f64>,
    /// Largest |porosity - porosity_ref| over the rings (absolute).
    pub ring_porosity_diff: f64,
    /// Largest |N_b - N_b,ref| over the rings (bonds per particle; a relative figure blows
    /// up in the damaged inner rings, where N_b,ref is near 0).
    pub ring_nb_diff: f64,
    /// Adaptive N: mean N picked.
    pub mean_n: Option<f64>,
    /// The viscous skip: dropped or not, and its measured share.
    pub viscous_skipped: bool,
    pub viscous_share: f64,
    /// The skip's own estimate of the seconds it saved (src/coupling/viscous_skip.rs).
    pub viscous_saved_s: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub case: String,
    pub particles: usize,
    pub rayleigh_time: f64,
    pub duration: f64,
    pub sample_period: f64,
    pub budget_percent: f64,
    pub prepare_s: f64,
    pub rows: Vec<Row>,
    /// The cheapest setting (CPU time) whose error is within the budget.
    pub cheapest_within_budget: Option<String>,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "grit bench tradeoff: {} ({} particles), {:.1e} s of coupled flow per run, sampled every {:.1e} s; error = largest L1 relative series error (v_p, drag, pressure, viscous) vs the reference; CPU seconds, one thread",
            self.case, self.particles, self.duration, self.sample_period
        )?;
        writeln!(
            f,
            "{:<26} {:>8} {:>7} | {:>7} {:>7} {:>7} {:>7} {:>7} | {:>7} {:>7} {:>7} {:>6}",
            "setting",
            "cpu [s]",
            "speedup",
            "err [%]",
            "v_p",
            "drag",
            "press",
            "visc",
            "sand[%]",
            "d_phi",
            "d_N_b",
            "mean N"
        )?;
        for r in &self.rows {
            let e = &r.errors.series_percent;
            writeln!(
                f,
                "{:<26} {:>8.2} {:>7.2} | {:>7.3} {:>7.3} {:>7.3} {:>7.3} {:>7.3} | {:>7} {:>7.4} {:>7.3} {:>6}",
                r.setting.name,
                r.cpu_s,
                r.speedup,
                r.error_percent,
                e.particle_velocity,
                e.drag,
                e.pressure,
                e.viscous,
                r.sand_mass_error_percent
                    .map(|v| format!("{v:.2}"))
                    .unwrap_or("-".into()),
                r.ring_porosity_diff,
                r.ring_nb_diff,
                r.mean_n.map(|v| format!("{v:.1}")).unwrap_or("-".into()),
            )?;
        }
        match &self.cheapest_within_budget {
            Some(n) => writeln!(f, "cheapest within {:.2} %: {n}", self.budget_percent),
            None => writeln!(
                f,
                "no setting but the reference is within {:.2} %",
                self.budget_percent
            ),
        }
    }
}

/// The settings: the reference first, then one knob at a time, then pairs.
pub fn settings(case: &Case) -> Result<Vec<Setting>> {
    let fc = case.fluid.as_ref().ok_or_else(|| {
        GritError::invalid("fluid", "none", "the bench needs a case with [fluid]")
    })?;
    let m = &fc.mesh;
    let mesh = match (m.n_core, m.n_transition, m.n_outer, m.n_z) {
        (Some(a), Some(b), Some(c), Some(d)) => [a, b, c, d],
        _ => {
            return Err(GritError::invalid(
                "fluid.mesh",
                "cells or spacing",
                "the tradeoff bench varies the explicit counts: give n_core, n_transition, n_outer and n_z",
            ))
        }
    };
    let reference = Setting {
        name: "reference".into(),
        interval: "1".into(),
        dt_fraction: REFERENCE_DT_FRACTION,
        void_fraction: "divided".into(),
        mesh,
        skin: case.dem.skin,
        youngs_scale: 1.0,
        viscous_force: Some(true),
    };
    let with = |name: String, f: &dyn Fn(&mut Setting)| {
        let mut s = reference.clone();
        s.name = name;
        f(&mut s);
        s
    };
    let mut v = vec![reference.clone()];
    for n in [10, 50, 100] {
        v.push(with(format!("N={n}"), &|s| s.interval = n.to_string()));
    }
    v.push(with("N=adaptive".into(), &|s| {
        s.interval = "adaptive".into()
    }));
    for fr in [0.2, 0.3] {
        v.push(with(format!("dt={fr}dt_r"), &|s| s.dt_fraction = fr));
    }
    v.push(with("void=centre".into(), &|s| {
        s.void_fraction = "centre".into()
    }));
    let [a, b, c, d] = mesh;
    if c > 1 {
        v.push(with(format!("mesh={a},{b},{},{d}", c - 1), &|s| {
            s.mesh = [a, b, c - 1, d]
        }));
    }
    v.push(with(format!("mesh={a},{b},{c},{}", d + 1), &|s| {
        s.mesh = [a, b, c, d + 1]
    }));
    for k in [0.5, 2.0] {
        let skin = case.dem.skin * k;
        v.push(with(format!("skin={skin:.2}r_min"), &|s| s.skin = skin));
    }
    v.push(with("viscous=auto".into(), &|s| s.viscous_force = None));
    // Pairs.
    v.push(with("N=10,dt=0.2dt_r".into(), &|s| {
        s.interval = "10".into();
        s.dt_fraction = 0.2;
    }));
    v.push(with("N=10,centre".into(), &|s| {
        s.interval = "10".into();
        s.void_fraction = "centre".into();
    }));
    v.push(with("N=adaptive,centre".into(), &|s| {
        s.interval = "adaptive".into();
        s.void_fraction = "centre".into();
    }));
    Ok(v)
}

/// The case's own produce settings as a row (N, dt, void fraction, viscous as given).
fn case_setting(case: &Case, fc: &FluidCase, dem_dt: f64, dt_r: f64, mesh: [usize; 4]) -> Setting {
    Setting {
        name: "case as given".into(),
        interval: match fc.coupling_interval {
            CouplingInterval::Fixed(n) => n.to_string(),
            CouplingInterval::Adaptive => "adaptive".into(),
        },
        dt_fraction: dem_dt / dt_r,
        void_fraction: fc.void_fraction.clone(),
        mesh,
        skin: case.dem.skin,
        youngs_scale: 1.0,
        viscous_force: fc.viscous_force,
    }
}

fn fluid_of(fc0: &FluidCase, s: &Setting) -> FluidCase {
    let mut fc = fc0.clone();
    fc.coupling_interval = match s.interval.as_str() {
        "adaptive" => CouplingInterval::Adaptive,
        n => CouplingInterval::Fixed(n.parse().expect("settings() writes numbers")),
    };
    fc.dt = None;
    fc.void_fraction = s.void_fraction.clone();
    fc.viscous_force = s.viscous_force;
    let [a, b, c, d] = s.mesh;
    fc.mesh.n_core = Some(a);
    fc.mesh.n_transition = Some(b);
    fc.mesh.n_outer = Some(c);
    fc.mesh.n_z = Some(d);
    // A finer mesh breaks Eq. 3.22 on purpose: measure it, do not stop.
    if fc.mesh.cell_check == "error" {
        fc.mesh.cell_check = "warn".into();
    }
    fc
}

/// The case with Young's modulus scaled by `s` and its DEM dt by s^-1/2 (same dt / dt_r).
fn youngs_scaled(case: &Case, s: f64) -> Case {
    let mut c = case.clone();
    c.material.youngs_modulus *= s;
    if let Some(dt) = c.dem.dt {
        c.dem.dt = Some(dt / s.sqrt());
    }
    c
}

fn snapshot_for(sample: Option<&Path>, s: f64) -> Option<PathBuf> {
    sample.map(|p| {
        if s == 1.0 {
            p.to_path_buf()
        } else {
            let stem = p.file_stem().and_then(|x| x.to_str()).unwrap_or("sample");
            p.with_file_name(format!("{stem}.Y{s}.snap"))
        }
    })
}

/// Run the bench on one thread; writes tradeoff.{txt,csv,json,png} into `opts.out`.
pub fn run(opts: &Options) -> Result<Report> {
    if !(opts.budget.is_finite() && opts.budget > 0.0) {
        return Err(GritError::invalid(
            "--budget",
            opts.budget,
            "must be a relative error > 0 in percent (e.g. 5)",
        ));
    }
    check_duration(opts.duration)?;
    if let Some(s) = opts
        .youngs_scales
        .iter()
        .find(|s| !(**s > 0.0 && **s <= 1.0))
    {
        return Err(GritError::invalid(
            "--youngs",
            s,
            "must be a scale factor in (0, 1] (a softer sample, for a larger dt)",
        ));
    }
    on_one_thread(|| run_in_pool(opts))
}

fn run_in_pool(opts: &Options) -> Result<Report> {
    let case = Case::from_toml(&opts.case_text, &opts.origin)?;
    let stage = produce_stage(&case, &opts.origin)?;
    let fc0 = case.fluid.clone().expect("validated: produce has [fluid]");
    let mut list = settings(&case)?;
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| GritError::io(format!("When creating {}", opts.out.display()), e))?;
    let what = "bench tradeoff";
    let (dem, mut prepare_s) =
        load_or_prepare(&case, &opts.origin, opts.sample.as_deref(), &opts.out, what)?;
    let m = &case.material;
    let dt_r = |y: f64| rayleigh_time(case.min_radius(), m.density, y, m.poisson_ratio);
    let case_dt = stage.dem_dt.unwrap_or(dem.dt);
    list.insert(
        1,
        case_setting(&case, &fc0, case_dt, dt_r(m.youngs_modulus), list[0].mesh),
    );
    // The Y-scaled samples.
    let mut scaled: Vec<(f64, Case, NativeDem)> = Vec::new();
    for &s in &opts.youngs_scales {
        if s == 1.0 {
            continue;
        }
        let c = youngs_scaled(&case, s);
        let (d, sec) = load_or_prepare(
            &c,
            &format!("{} with Y x {s}", opts.origin),
            snapshot_for(opts.sample.as_deref(), s).as_deref(),
            &opts.out.join(format!("Y{s}")),
            what,
        )?;
        prepare_s += sec;
        let mut st = list[0].clone();
        st.name = format!(
            "Y={s}Y (dt={:.2e})",
            REFERENCE_DT_FRACTION * dt_r(m.youngs_modulus * s)
        );
        st.youngs_scale = s;
        list.push(st.clone());
        let mut pair = st;
        pair.name = format!("Y={s}Y,N=10");
        pair.interval = "10".into();
        list.push(pair);
        scaled.push((s, c, d));
    }
    let period = opts.duration / 50.0;
    let mut runs: Vec<(Setting, f64, CoupledRun)> = Vec::new();
    for s in list {
        let (c, d) = match scaled.iter().find(|x| x.0 == s.youngs_scale) {
            Some((_, c, d)) => (c, d),
            None => (&case, &dem),
        };
        let dem_dt = s.dt_fraction * dt_r(c.material.youngs_modulus);
        let mut d = d.clone();
        if s.skin != c.dem.skin {
            d.set_skin(s.skin * c.min_radius());
        }
        let fc = fluid_of(&fc0, &s);
        eprintln!("{what}: {} (dt {dem_dt:.3e} s) ...", s.name);
        let r = run_coupled(c, &fc, &stage, &mut d, dem_dt, opts.duration, period)?;
        eprintln!(
            "{what}: {}: {:.2} s CPU, {} coupling steps",
            s.name, r.cpu_s, r.coupling_steps
        );
        runs.push((s, dem_dt, r));
    }
    let reference = runs[0].2.clone();
    let rows: Vec<Row> = runs
        .into_iter()
        .map(|(s, dem_dt, r)| row(s, dem_dt, &r, &reference))
        .collect();
    let cheapest = rows
        .iter()
        .skip(1)
        .filter(|r| r.error_percent <= opts.budget)
        .min_by(|a, b| a.cpu_s.total_cmp(&b.cpu_s))
        .map(|r| r.setting.name.clone());
    let report = Report {
        case: case.case.name.clone(),
        particles: dem.particles.len(),
        rayleigh_time: dt_r(m.youngs_modulus),
        duration: opts.duration,
        sample_period: period,
        budget_percent: opts.budget,
        prepare_s,
        rows,
        cheapest_within_budget: cheapest,
    };
    write_outputs(&opts.out, &report)?;
    Ok(report)
}

fn row(s: Setting, dem_dt: f64, r: &CoupledRun, reference: &CoupledRun) -> Row {
    let errors = series_errors(&r.samples, &reference.samples);
    let m_ref = reference.sand.produced_mass;
    let mut d_phi = 0.0f64;
    let mut nb = 0.0f64;
    for (a, b) in r.rings.iter().zip(&reference.rings) {
        d_phi = d_phi.max((a.porosity - b.porosity).abs());
        nb = nb.max((a.n_b - b.n_b).abs());
    }
    Row {
        dem_dt,
        cfd_dt_last: r.cfd_dt,
        cells: r.cells,
        steps: r.steps,
        coupling_steps: r.coupling_steps,
        cpu_s: r.cpu_s,
        wall_s: r.wall_s,
        speedup: reference.cpu_s / r.cpu_s,
        error_percent: errors.series_percent.max(),
        errors,
        produced: r.sand.produced,
        produced_mass: r.sand.produced_mass,
        sand_mass_error_percent: (m_ref > 0.0)
            .then(|| 100.0 * (r.sand.produced_mass - m_ref).abs() / m_ref),
        ring_porosity_diff: d_phi,
        ring_nb_diff: nb,
        mean_n: r.adaptive.as_ref().map(|a| a.mean_n),
        viscous_skipped: r.viscous.skipped,
        viscous_share: r.viscous.max_share,
        viscous_saved_s: r.viscous.saved_s,
        setting: s,
    }
}

/// The settings no other setting beats on both CPU time and error, by CPU time.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for q in p {
        if front.last().is_none_or(|l| q.1 < l.1) {
            front.push(q);
        }
    }
    front
}

fn write_outputs(out: &Path, r: &Report) -> Result<()> {
    let mut s = String::from("setting,interval,dt_fraction,void_fraction,mesh,skin,youngs_scale,viscous_force,dem_dt,cells,coupling_steps,mean_n,cpu_s,wall_s,speedup,error_percent,err_particle_velocity,err_drag,err_pressure,err_viscous,mean_err_particle_velocity,mean_err_drag,mean_err_pressure,mean_err_viscous,produced,produced_mass,sand_mass_error_percent,ring_porosity_diff,ring_nb_diff,viscous_skipped,viscous_share,viscous_saved_s\n");
    for x in &r.rows {
        let (e, m, st) = (&x.errors.series_percent, &x.errors.mean_percent, &x.setting);
        let opt = |v: Option<f64>| v.map(|v| format!("{v:.5}")).unwrap_or_default();
        s.push_str(&format!(
            "\"{}\",{},{},{},{}x{}x{}x{},{},{},{},{:e},{},{},{},{:.4},{:.4},{:.4},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{},{:e},{},{:.6},{:.4},{},{:.6e},{:.6e}\n",
            st.name, st.interval, st.dt_fraction, st.void_fraction, st.mesh[0], st.mesh[1], st.mesh[2], st.mesh[3],
            st.skin, st.youngs_scale, st.viscous_force.map(|v| v.to_string()).unwrap_or("auto".into()),
            x.dem_dt, x.cells, x.coupling_steps, opt(x.mean_n), x.cpu_s, x.wall_s, x.speedup,
            x.error_percent, e.particle_velocity, e.drag, e.pressure, e.viscous,
            m.particle_velocity, m.drag, m.pressure, m.viscous,
            x.produced, x.produced_mass, opt(x.sand_mass_error_percent), x.ring_porosity_diff,
            x.ring_nb_diff, x.viscous_skipped, x.viscous_share, x.viscous_saved_s
        ));
    }
    write_report(out, "tradeoff", r, &s)?;
    // Pareto plot: log10 of the error (the reference, error 0, is left out).
    let pts: Vec<(f64, f64)> = r
        .rows
        .iter()
        .skip(1)
        .map(|x| (x.cpu_s, x.error_percent.max(1e-6).log10()))
        .collect();
    let t_max = r.rows.iter().map(|x| x.cpu_s).fold(0.0, f64::max);
    let series = vec![
        Series::scatter("settings", pts.clone()),
        Series::line("Pareto front", pareto_front(&pts)).with_markers(),
        Series::line(
            format!("budget {} %", r.budget_percent),
            vec![
                (0.0, r.budget_percent.log10()),
                (t_max, r.budget_percent.log10()),
            ],
        ),
    ];
    line_plot(
        &out.join("tradeoff.png"),
        "Run time vs error (reference left out)",
        "CPU time of the coupled run [s]",
        "log10 of the largest relative series error [%]",
        &series,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_front_keeps_only_undominated_points() {
        // (time, error): (2, 5) is beaten by (1, 4), (3, 3) by (3, 1).
        let f = pareto_front(&[(1.0, 4.0), (2.0, 5.0), (3.0, 3.0), (3.0, 1.0), (5.0, 0.5)]);
        assert_eq!(f, vec![(1.0, 4.0), (3.0, 1.0), (5.0, 0.5)]);
    }

    #[test]
    fn settings_of_the_mini_case_vary_one_knob_at_a_time_from_the_reference() {
        let case = Case::from_toml(MINI_WATER, "mini").unwrap();
        let v = settings(&case).unwrap();
        let r = &v[0];
        assert_eq!(
            (r.interval.as_str(), r.void_fraction.as_str()),
            ("1", "divided")
        );
        for s in &v[1..] {
            let changed = [
                s.interval != r.interval,
                s.dt_fraction != r.dt_fraction,
                s.void_fraction != r.void_fraction,
                s.mesh != r.mesh,
                s.skin != r.skin,
                s.viscous_force != r.viscous_force,
            ]
            .iter()
            .filter(|&&c| c)
            .count();
            let pair = s.name.contains(',') && !s.name.starts_with("mesh");
            assert_eq!(changed, if pair { 2 } else { 1 }, "{}", s.name);
        }
    }
}
