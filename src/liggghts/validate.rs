//! `grit validate liggghts`: Debian's LIGGGHTS with liggghts-ext against grit's native kernel.
//!
//! (a) Two-body loading, unloading and pull-off histories (Hertz, original JKR, WCM;
//!     particle-particle, particle-plane, particle-triangle-mesh), the motion prescribed step by
//!     step in both codes: normal and tangential force histories must agree to 1e-9 of their
//!     peak, with the same contact state at every step.
//! (b) A small sample (a reduced copy of cases/mini/perforation.toml) through settle,
//!     consolidate, cement and perforate on both backends, from the same generated state.
//!     The runs are chaotic, so statistics are compared: bulk and per-ring porosity, mean N_b,
//!     N_c, coordination number, per-ring N_b after the perforation. The yardstick is the
//!     spread between two native runs of different seeds: for each kind of statistic the RMS
//!     of (native seed A - native seed B) over its stages or rings, s; LIGGGHTS (seed A) must be
//!     within 3 s of native seed A. If both backends were statistically equivalent and their
//!     difference as large as a seed change, |LIGGGHTS - native| / s would be a t-like
//!     variable, beyond 3 a few % of the time per statistic; sharing the initial state makes
//!     the backends closer than two seeds, so 3 s is not loose.
use super::two_particle::{compare, Comparison, TwoParticleCase};
use crate::case::{Case, Container, Stage};
use crate::error::{GritError, Result};
use crate::run::{RunOptions, RunSummary};
use crate::validate::Report;
use std::path::{Path, PathBuf};

/// Relative tolerance of the two-body histories.
pub const TWO_PARTICLE_TOL: f64 = 1e-9;
/// Tolerance of the sample statistics, in units of the native seed-to-seed spread.
pub const SPREAD_FACTOR: f64 = 3.0;

/// (a): every standard history through LIGGGHTS and the native kernel; logs in `dir`.
pub fn two_particle(dir: &Path) -> Result<Vec<(TwoParticleCase, Comparison, Comparison)>> {
    TwoParticleCase::standard_set()
        .into_iter()
        .map(|case| {
            let lig = case.run_liggghts(dir)?;
            let native = case.run_native()?;
            let reference = case.reference();
            let vs_native = compare(&case.name, &lig, &native);
            let vs_reference = compare(&case.name, &lig, &reference);
            Ok((case, vs_native, vs_reference))
        })
        .collect()
}

/// The table and checks of (a).
pub fn two_particle_report(results: &[(TwoParticleCase, Comparison, Comparison)]) -> (Report, String) {
    let mut r = Report::new("grit validate liggghts (a): two-body histories, LIGGGHTS + liggghts-ext vs native kernel");
    let mut t = format!(
        "{:<10} {:>6} {:>14} {:>14} {:>10} {:>14}\n",
        "history", "steps", "F_n vs native", "F_t vs native", "states", "F_n vs law"
    );
    for (case, n, a) in results {
        t += &format!(
            "{:<10} {:>6} {:>14.2e} {:>14.2e} {:>10} {:>14.2e}\n",
            case.name, n.steps, n.normal_rel, n.tangential_rel, n.state_mismatches, a.normal_rel
        );
        let what = "native NativeDem::compute_forces on the same prescribed motion";
        r.check(&format!("{}: normal force, max |dF| / max |F|", case.name), what, n.normal_rel, TWO_PARTICLE_TOL);
        r.check(&format!("{}: tangential force, max |dF| / max |F|", case.name), what, n.tangential_rel, TWO_PARTICLE_TOL);
        r.check(
            &format!("{}: steps with another contact state", case.name),
            "native pair state; independent law for walls",
            (n.state_mismatches + a.state_mismatches) as f64,
            0.0,
        );
    }
    (r, t)
}

/// Sizes of the sample of (b).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SampleSize {
    /// About 500 particles, for CI (a few minutes on 2 cores).
    Ci,
    /// About 2000 particles.
    Full,
}

impl SampleSize {
    /// Fraction of the mini case's particle counts.
    pub fn scale(self) -> f64 {
        match self {
            SampleSize::Ci => 0.125,
            SampleSize::Full => 0.5,
        }
    }
}

/// The sample of (b): cases/mini/perforation.toml with every class count times `scale` and
/// the cylinder scaled by scale^(1/3) in diameter and height (same shape, same particle sizes,
/// same penetrometer). Servo settings suited to the smaller sample (gain 1, 0.5 m/s) and a
/// 4 m/s penetrometer keep both kernels in their stable range; settle and consolidation criteria
/// as in the mini case, relaxed a little for the small sample.
pub fn sample_case(scale: f64, seed: u64, backend: &str) -> Case {
    let mut c = Case::embedded_default();
    c.case.name = format!("liggghts-sample-{scale}-seed{seed}-{backend}");
    c.case.seed = seed;
    c.backend.dem = backend.to_string();
    for k in &mut c.particles.classes {
        if let Some(n) = &mut k.count {
            *n = ((*n as f64 * scale).round() as u64).max(1);
        }
    }
    let l = scale.cbrt();
    if let Container::Cylinder { diameter, height } = &mut c.container {
        *diameter *= l;
        *height *= l;
    }
    if let Some(p) = &mut c.penetrometer {
        p.speed = 4.0;
    }
    for s in &mut c.stages {
        match s {
            Stage::Generate { fill_height, .. } => *fill_height *= l,
            Stage::Settle { min_steps, max_steps, .. } => {
                *min_steps = 1000;
                *max_steps = 20_000;
            }
            Stage::Consolidate { tolerance, max_wall_speed, gain, rest_speed, hold_steps, max_steps, .. } => {
                *tolerance = 0.05;
                *max_wall_speed = 0.5;
                *gain = 1.0;
                *rest_speed = 0.01;
                *hold_steps = 500;
                *max_steps = 400_000;
            }
            Stage::Cement { relax_steps } => *relax_steps = 2000,
            Stage::Perforate { relax_steps, .. } => *relax_steps = 1000,
            _ => {}
        }
    }
    c.output.rings_every = 0;
    c.output.vtk_every = 0;
    c
}

/// One run of (b): the summary and the ring rows at the end of each stage.
#[derive(Clone, Debug)]
pub struct SampleRun {
    pub summary: RunSummary,
    /// (stage, ring porosity, ring N_b) per ring at the stage's end.
    pub rings: Vec<(String, Vec<f64>, Vec<f64>)>,
    pub wall_s: f64,
}

fn run_sample(case: &Case, out: &Path) -> Result<SampleRun> {
    // the case as a file, to rerun one by hand with `grit run`
    std::fs::create_dir_all(out).map_err(|e| GritError::io(format!("When creating {}", out.display()), e))?;
    let toml = toml::to_string(case).expect("a case serialises");
    let p = out.join("case.toml");
    std::fs::write(&p, toml).map_err(|e| GritError::io(format!("When writing {}", p.display()), e))?;
    let t0 = std::time::Instant::now();
    let opts = RunOptions { out: out.to_path_buf(), threads: 1, progress: false };
    let summary = crate::run::run(case, &format!("grit validate liggghts ({})", case.backend.dem), &opts)?;
    let wall_s = t0.elapsed().as_secs_f64();
    let path = out.join("rings.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| GritError::io(format!("When reading {}", path.display()), e))?;
    let mut rings: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
    for l in text.lines().skip(1) {
        let c: Vec<&str> = l.split(',').collect();
        if c.len() < 11 || c[2] != "end" {
            continue;
        }
        let (por, nb) = (c[7].parse().unwrap_or(f64::NAN), c[8].parse().unwrap_or(f64::NAN));
        match rings.last_mut() {
            Some(r) if r.0 == c[1] => {
                r.1.push(por);
                r.2.push(nb);
            }
            _ => rings.push((c[1].to_string(), vec![por], vec![nb])),
        }
    }
    Ok(SampleRun { summary, rings, wall_s })
}

/// The three runs of (b): native seeds A and B and LIGGGHTS seed A (LIGGGHTS in its worker
/// process alongside the native runs).
pub fn sample_runs(size: SampleSize, dir: &Path) -> Result<(SampleRun, SampleRun, SampleRun)> {
    let scale = size.scale();
    let (a, b) = (1, 2);
    let native_dir = |s: u64| dir.join(format!("native-seed{s}"));
    let (na, nb) = (native_dir(a), native_dir(b));
    let native = std::thread::spawn(move || -> Result<(SampleRun, SampleRun)> {
        let ra = run_sample(&sample_case(scale, a, "native"), &na)?;
        let rb = run_sample(&sample_case(scale, b, "native"), &nb)?;
        Ok((ra, rb))
    });
    let lig = run_sample(&sample_case(scale, a, "liggghts"), &dir.join(format!("liggghts-seed{a}")));
    let native = native.join().map_err(|_| GritError::Backend { backend: "native".into(), message: "the native run panicked".into() })?;
    let (ra, rb) = native?;
    Ok((ra, rb, lig?))
}

/// One statistic of (b).
#[derive(Clone, Debug)]
pub struct Statistic {
    pub kind: &'static str,
    pub at: String,
    pub native_a: f64,
    pub native_b: f64,
    pub liggghts: f64,
    pub tolerance: f64,
}

impl Statistic {
    pub fn diff(&self) -> f64 {
        (self.liggghts - self.native_a).abs()
    }
    pub fn passes(&self) -> bool {
        self.diff() <= self.tolerance
    }
}

/// The statistics of (b) with their tolerances (3 x the pooled native seed spread per kind).
pub fn sample_statistics(na: &SampleRun, nb: &SampleRun, lig: &SampleRun) -> Vec<Statistic> {
    let mut stats: Vec<Statistic> = Vec::new();
    let stage = |r: &SampleRun, name: &str| r.summary.stages.iter().find(|s| s.stage == name).cloned();
    let mut push = |kind: &'static str, at: String, v: [f64; 3]| {
        stats.push(Statistic { kind, at, native_a: v[0], native_b: v[1], liggghts: v[2], tolerance: 0.0 });
    };
    for name in ["settle", "consolidate", "cement", "perforate"] {
        let (Some(a), Some(b), Some(l)) = (stage(na, name), stage(nb, name), stage(lig, name)) else { continue };
        let mean = |s: &crate::run::StageSummary, n: u64| 2.0 * n as f64 / s.particles.max(1) as f64;
        if name != "settle" {
            push("bulk porosity", name.into(), [a.porosity, b.porosity, l.porosity]);
        }
        if name == "cement" || name == "perforate" {
            push("mean N_b", name.into(), [mean(&a, a.bonds), mean(&b, b.bonds), mean(&l, l.bonds)]);
        }
        push("mean N_c", name.into(), [mean(&a, a.contacts), mean(&b, b.contacts), mean(&l, l.contacts)]);
        push("coordination number", name.into(), [a.coordination_number, b.coordination_number, l.coordination_number]);
    }
    let rings = |r: &SampleRun, name: &str| r.rings.iter().find(|x| x.0 == name).cloned();
    for (name, kind, which) in [("consolidate", "ring porosity", 1), ("perforate", "ring porosity", 1), ("perforate", "ring N_b", 2)] {
        let (Some(a), Some(b), Some(l)) = (rings(na, name), rings(nb, name), rings(lig, name)) else { continue };
        let pick = |x: &(String, Vec<f64>, Vec<f64>)| if which == 1 { x.1.clone() } else { x.2.clone() };
        let (a, b, l) = (pick(&a), pick(&b), pick(&l));
        for k in 0..a.len().min(b.len()).min(l.len()) {
            push(kind, format!("{name}, ring {}", k + 1), [a[k], b[k], l[k]]);
        }
    }
    // pooled spread per kind
    let mut kinds: Vec<&'static str> = Vec::new();
    for s in &stats {
        if !kinds.contains(&s.kind) {
            kinds.push(s.kind);
        }
    }
    for kind in kinds {
        let d: Vec<f64> = stats.iter().filter(|s| s.kind == kind).map(|s| s.native_a - s.native_b).collect();
        let spread = (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt();
        for s in stats.iter_mut().filter(|s| s.kind == kind) {
            s.tolerance = SPREAD_FACTOR * spread;
        }
    }
    stats
}

/// The table and checks of (b).
pub fn sample_report(stats: &[Statistic], runs: [&SampleRun; 3]) -> (Report, String) {
    let mut r = Report::new("grit validate liggghts (b): sample statistics, LIGGGHTS vs native (same seed), tolerance 3 x native seed spread");
    let mut t = format!(
        "{:<20} {:<22} {:>11} {:>11} {:>11} {:>10} {:>10}  {}\n",
        "statistic", "at", "native A", "native B", "liggghts A", "|lig - A|", "tolerance", ""
    );
    for s in stats {
        t += &format!(
            "{:<20} {:<22} {:>11.5} {:>11.5} {:>11.5} {:>10.2e} {:>10.2e}  {}\n",
            s.kind,
            s.at,
            s.native_a,
            s.native_b,
            s.liggghts,
            s.diff(),
            s.tolerance,
            if s.passes() { "ok" } else { "FAIL" }
        );
        r.check(&format!("{} ({})", s.kind, s.at), "native seed A; tolerance 3 x RMS(native A - native B) of the kind", s.diff(), s.tolerance);
    }
    let [a, b, l] = runs;
    t += &format!(
        "particles {}; wall time: native A {:.1} s, native B {:.1} s, liggghts A {:.1} s; s per particle-step: native {:.3e}, liggghts {:.3e}\n",
        a.summary.particles, a.wall_s, b.wall_s, l.wall_s, a.summary.seconds_per_particle_step, l.summary.seconds_per_particle_step
    );
    (r, t)
}

/// Where `grit validate liggghts` writes its runs and logs by default.
pub fn default_dir() -> PathBuf {
    PathBuf::from("runs").join("validate-liggghts")
}
