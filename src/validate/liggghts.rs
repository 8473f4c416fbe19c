//! `grit validate liggghts`: Debian's LIGGGHTS with liggghts-ext against grit's native kernel.
//!
//! (a) Two-body loading, unloading and pull-off histories (Hertz, original JKR, WCM;
//!     particle-particle, particle-plane, particle-triangle-mesh), the motion prescribed step by
//!     step in both codes: normal and tangential force histories must agree to 1e-9 of their
//!     peak, with the same contact state at every step.
//! (b) A small sample (a reduced copy of cases/mini/perforation.toml) through settle,
//!     consolidate, cement and perforate on both backends, LIGGGHTS from the same generated
//!     state as native seed A. The runs are chaotic, so statistics are compared: per ring and
//!     over the sample, porosity, mean N_b, mean N_c and coordination number N_t, at the end
//!     of the consolidate, cement and perforate stages. The yardstick is the seed spread of
//!     the native kernel: native seeds A, B, C give, for each statistic and stage, the RMS
//!     over the rings of the pairwise seed differences, s (2 degrees of freedom per ring).
//!     - Rings: RMS over the rings of (LIGGGHTS - native A) <= 3 s. If LIGGGHTS were just
//!       another seed this ratio squared would be F-distributed (n_rings, 2 n_rings degrees of
//!       freedom): 9 is beyond its 99.9 % point for 6 rings or more, so a pass is not luck.
//!     - Over the sample: |LIGGGHTS - native A| <= 3 s sqrt(sum_k w_k^2), the ring spread
//!       carried to the particle-weighted (volume-weighted for porosity) mean over rings, as
//!       if rings were independent. That holds only where the seeds' differences are local:
//!       a mode of the whole sample (the locked outer annulus of a shattered CI-sized sample,
//!       `SampleSize::Ci`) breaks it, which is why the perforate stage is compared only on
//!       the full-size sample.
//!     Sharing the initial state only brings the two backends closer than two seeds.
//!     The ring values are means over a few dozen particles, so they move in steps: one
//!     contact more in ring k (both ends in it) changes its N_b, N_c or N_t by 2/n_k, one grain
//!     more its porosity by about (1 - phi_k)/n_k. Where a statistic counts rare events (the
//!     few contacts made in the cement stage's relaxation: 0 to 2 per run) the seeds' spread
//!     says nothing about that step, so s is combined in quadrature with it:
//!     s_eff = sqrt(s^2 + RMS_k(step_k)^2) (and step = 2/N or (1 - phi)/N over the sample).
use crate::case::{Case, DemEngine, Stage};
use crate::error::{GritError, Result};
use crate::liggghts::two_particle::{compare, Comparison, TwoParticleCase};
use crate::run::{RunOptions, RunSummary};
use crate::validate::Report;
use std::path::{Path, PathBuf};

/// Relative tolerance of the two-body histories.
pub const TWO_PARTICLE_TOL: f64 = 1e-9;
/// Tolerance of the sample statistics, in units of the native seed-to-seed spread.
pub const SPREAD_FACTOR: f64 = 3.0;

/// (a): every standard history and every rotation history through LIGGGHTS and the native
/// kernel (and, without rotation, the independent law); logs in `dir`.
pub fn two_particle(dir: &Path) -> Result<Vec<(TwoParticleCase, Comparison, Option<Comparison>)>> {
    TwoParticleCase::standard_set()
        .into_iter()
        .chain(TwoParticleCase::rotation_set())
        .map(|case| {
            let lig = case.run_liggghts(dir)?;
            let native = case.run_native()?;
            let vs_native = compare(&case.name, &lig, &native);
            let vs_reference =
                (case.spin == 0.0).then(|| compare(&case.name, &lig, &case.reference()));
            Ok((case, vs_native, vs_reference))
        })
        .collect()
}

/// The table and checks of (a).
pub fn two_particle_report(
    results: &[(TwoParticleCase, Comparison, Option<Comparison>)],
) -> (Report, String) {
    let mut r = Report::new(
        "grit validate liggghts (a): two-body histories, LIGGGHTS + liggghts-ext vs native kernel",
    );
    let mut t = format!(
        "{:<15} {:>6} {:>14} {:>14} {:>14} {:>8} {:>12}\n",
        "history", "steps", "F_n vs native", "F_t vs native", "T vs native", "states", "F_n vs law"
    );
    for (case, n, a) in results {
        t += &format!(
            "{:<15} {:>6} {:>14.2e} {:>14.2e} {:>14.2e} {:>8} {:>12}\n",
            case.name,
            n.steps,
            n.normal_rel,
            n.tangential_rel,
            n.torque_rel,
            n.state_mismatches,
            a.as_ref()
                .map_or("-".to_string(), |a| format!("{:.2e}", a.normal_rel))
        );
        let what = "native NativeDem::compute_forces on the same prescribed motion";
        r.check(
            &format!("{}: normal force, max |dF| / max |F|", case.name),
            what,
            n.normal_rel,
            TWO_PARTICLE_TOL,
        );
        r.check(
            &format!("{}: tangential force, max |dF| / max |F|", case.name),
            what,
            n.tangential_rel,
            TWO_PARTICLE_TOL,
        );
        r.check(
            &format!(
                "{}: torque on the moving body, max |dT| / max |T|",
                case.name
            ),
            what,
            n.torque_rel,
            TWO_PARTICLE_TOL,
        );
        r.check(
            &format!("{}: steps with another contact state", case.name),
            "native pair state; independent law for walls",
            (n.state_mismatches + a.as_ref().map_or(0, |a| a.state_mismatches)) as f64,
            0.0,
        );
    }
    (r, t)
}

/// Sizes of the sample of (b).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SampleSize {
    /// About 500 particles (half a minute on 2 cores). The mini case's penetrometer shatters
    /// a sample this small (5 to 19 % of the bonds are left, 12 native seeds), so its
    /// perforate-stage statistics describe a shattered granular gas, not a damage zone, and
    /// they are bimodal: in 1 of 12 native seeds (and in LIGGGHTS's seed 1) the outer
    /// annulus stays locked and N_c doubles (native seed 11 against seeds 1-3 fails the N_c
    /// check, 0.408 against 0.216). Only the consolidate and cement stages are compared.
    Ci,
    /// About 2000 particles (two minutes on 2 cores): 33 to 53 % of the bonds survive the
    /// perforation (native seeds 1-3), and every stage is compared. The size CI runs.
    Full,
}

impl SampleSize {
    /// The stages whose end states (b) compares.
    pub fn compared_stages(self) -> &'static [&'static str] {
        match self {
            SampleSize::Ci => &["consolidate", "cement"],
            SampleSize::Full => &["consolidate", "cement", "perforate"],
        }
    }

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
/// same penetrometer, same stage settings; settle's minimum steps halved).
pub fn sample_case(scale: f64, seed: u64, backend: DemEngine) -> Case {
    let mut c = Case::mini_perforation();
    c.case.name = format!("liggghts-sample-{scale}-seed{seed}-{backend}");
    c.case.seed = seed;
    c.backend.dem = backend;
    c.scaled(scale);
    for s in &mut c.stages {
        if let Stage::Settle { min_steps, .. } = s {
            *min_steps /= 2;
        }
    }
    c
}

/// Ring values at the end of a stage (from rings.csv).
#[derive(Clone, Debug, Default)]
pub struct Ring {
    pub count: f64,
    /// Annulus area over the full disc's [-] (volume weight).
    pub area_fraction: f64,
    pub porosity: f64,
    pub n_b: f64,
    pub n_c: f64,
    pub n_t: f64,
}

/// One run of (b): the summary and the rings at the end of each stage.
#[derive(Clone, Debug)]
pub struct SampleRun {
    pub summary: RunSummary,
    pub rings: Vec<(String, Vec<Ring>)>,
    pub wall_s: f64,
}

fn run_sample(case: &Case, out: &Path) -> Result<SampleRun> {
    // the case as a file, to rerun one by hand with `grit run`
    std::fs::create_dir_all(out)
        .map_err(|e| GritError::io(format!("When creating {}", out.display()), e))?;
    let toml = toml::to_string(case).expect("a case serialises");
    let p = out.join("case.toml");
    std::fs::write(&p, toml)
        .map_err(|e| GritError::io(format!("When writing {}", p.display()), e))?;
    let t0 = std::time::Instant::now();
    let opts = RunOptions {
        out: out.to_path_buf(),
        threads: 1,
        progress: false,
        quiet: true,
    };
    let summary = crate::run::run(
        case,
        &format!("grit validate liggghts ({})", case.backend.dem),
        &opts,
    )?;
    let wall_s = t0.elapsed().as_secs_f64();
    let path = out.join("rings.csv");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| GritError::io(format!("When reading {}", path.display()), e))?;
    let mut rings: Vec<(String, Vec<Ring>)> = Vec::new();
    for l in text.lines().skip(1) {
        let c: Vec<&str> = l.split(',').collect();
        if c.len() < 11 || c[2] != "end" {
            continue;
        }
        let v = |i: usize| c[i].parse::<f64>().unwrap_or(f64::NAN);
        let ring = Ring {
            count: v(6),
            area_fraction: v(5) * v(5) - v(4) * v(4),
            porosity: v(7),
            n_b: v(8),
            n_c: v(9),
            n_t: v(10),
        };
        match rings.last_mut() {
            Some(r) if r.0 == c[1] => r.1.push(ring),
            _ => rings.push((c[1].to_string(), vec![ring])),
        }
    }
    for (_, rs) in &mut rings {
        let total: f64 = rs.iter().map(|r| r.area_fraction).sum();
        for r in rs.iter_mut() {
            r.area_fraction /= total;
        }
    }
    Ok(SampleRun {
        summary,
        rings,
        wall_s,
    })
}

/// Native seeds of (b); LIGGGHTS runs the first.
pub const SEEDS: [u64; 3] = [1, 2, 3];

/// The runs of (b): native seeds A, B, C (in a thread, one after the other) and LIGGGHTS seed
/// A (in its worker process) at the same time.
pub fn sample_runs(size: SampleSize, dir: &Path) -> Result<(Vec<SampleRun>, SampleRun)> {
    let scale = size.scale();
    let dirs: Vec<(u64, PathBuf)> = SEEDS
        .iter()
        .map(|&s| (s, dir.join(format!("native-seed{s}"))))
        .collect();
    let native = std::thread::spawn(move || -> Result<Vec<SampleRun>> {
        dirs.iter()
            .map(|(s, d)| run_sample(&sample_case(scale, *s, DemEngine::Native), d))
            .collect()
    });
    let a = SEEDS[0];
    let lig = run_sample(
        &sample_case(scale, a, DemEngine::Liggghts),
        &dir.join(format!("liggghts-seed{a}")),
    );
    let native = native.join().map_err(|_| GritError::Backend {
        backend: "native".into(),
        message: "the native runs panicked".into(),
    })?;
    Ok((native?, lig?))
}

/// One check of (b).
#[derive(Clone, Debug)]
pub struct Statistic {
    pub kind: &'static str,
    pub stage: String,
    /// "rings (RMS)" or "sample".
    pub scope: &'static str,
    /// Native seed A, B, C values (sample means; for rings the RMS of seed A's ring values).
    pub native: Vec<f64>,
    pub liggghts: f64,
    /// |LIGGGHTS - native A| (sample) or RMS over rings of it.
    pub diff: f64,
    /// Native seed spread s_eff (ring RMS of pairwise differences, with the count step), and
    /// the tolerance 3 s_eff.
    pub spread: f64,
    pub tolerance: f64,
}

impl Statistic {
    pub fn passes(&self) -> bool {
        self.diff <= self.tolerance
    }
}

const KINDS: [&str; 4] = ["porosity", "N_b", "N_c", "N_t (coordination)"];

fn value(kind: &str, r: &Ring) -> f64 {
    match kind {
        "porosity" => r.porosity,
        "N_b" => r.n_b,
        "N_c" => r.n_c,
        _ => r.n_t,
    }
}

/// The checks of (b), at the end of the stages `size` compares.
pub fn sample_statistics(
    size: SampleSize,
    native: &[SampleRun],
    lig: &SampleRun,
) -> Vec<Statistic> {
    let mut out = Vec::new();
    let rings_of =
        |r: &SampleRun, stage: &str| r.rings.iter().find(|x| x.0 == stage).map(|x| x.1.clone());
    for &stage in size.compared_stages() {
        let Some(l) = rings_of(lig, stage) else {
            continue;
        };
        let nat: Vec<Vec<Ring>> = native.iter().filter_map(|r| rings_of(r, stage)).collect();
        if nat.len() < 2 {
            continue;
        }
        let nr = nat.iter().map(|n| n.len()).min().unwrap_or(0).min(l.len());
        for kind in KINDS {
            let v = |rs: &[Ring], k: usize| value(kind, &rs[k]);
            // native spread: RMS over rings and seed pairs
            let (mut sum, mut n) = (0.0, 0usize);
            for a in 0..nat.len() {
                for b in a + 1..nat.len() {
                    for k in 0..nr {
                        sum += (v(&nat[a], k) - v(&nat[b], k)).powi(2);
                        n += 1;
                    }
                }
            }
            let spread = (sum / n.max(1) as f64).sqrt();
            // the step of one contact (one grain for porosity) per ring, seed A's counts
            let step = |r: &Ring| {
                let n = r.count.max(1.0);
                if kind == "porosity" {
                    (1.0 - r.porosity).max(0.0) / n
                } else {
                    2.0 / n
                }
            };
            let step_rms = (nat[0][..nr].iter().map(|r| step(r).powi(2)).sum::<f64>()
                / nr.max(1) as f64)
                .sqrt();
            let ring_spread = (spread * spread + step_rms * step_rms).sqrt();
            let rms = |x: &[Ring], y: &[Ring]| {
                ((0..nr).map(|k| (v(x, k) - v(y, k)).powi(2)).sum::<f64>() / nr.max(1) as f64)
                    .sqrt()
            };
            let ring_rms = |x: &[Ring]| {
                ((0..nr).map(|k| v(x, k).powi(2)).sum::<f64>() / nr.max(1) as f64).sqrt()
            };
            out.push(Statistic {
                kind,
                stage: stage.into(),
                scope: "rings (RMS)",
                native: nat.iter().map(|n| ring_rms(n)).collect(),
                liggghts: ring_rms(&l),
                diff: rms(&l, &nat[0]),
                spread: ring_spread,
                tolerance: SPREAD_FACTOR * ring_spread,
            });
            // the sample mean over the rings, weights from native A's rings
            let w: Vec<f64> = if kind == "porosity" {
                nat[0][..nr].iter().map(|r| r.area_fraction).collect()
            } else {
                let total: f64 = nat[0][..nr].iter().map(|r| r.count).sum();
                nat[0][..nr]
                    .iter()
                    .map(|r| r.count / total.max(1.0))
                    .collect()
            };
            let mean = |x: &[Ring]| (0..nr).map(|k| w[k] * v(x, k)).sum::<f64>();
            let carry = w.iter().map(|x| x * x).sum::<f64>().sqrt();
            let total: f64 = nat[0][..nr].iter().map(|r| r.count).sum::<f64>().max(1.0);
            let sample_step = if kind == "porosity" {
                (1.0 - mean(&nat[0])).max(0.0) / total
            } else {
                2.0 / total
            };
            let sample_spread = ((spread * carry).powi(2) + sample_step * sample_step).sqrt();
            out.push(Statistic {
                kind,
                stage: stage.into(),
                scope: "sample",
                native: nat.iter().map(|n| mean(n)).collect(),
                liggghts: mean(&l),
                diff: (mean(&l) - mean(&nat[0])).abs(),
                spread: sample_spread,
                tolerance: SPREAD_FACTOR * sample_spread,
            });
        }
    }
    out
}

/// The table and checks of (b).
pub fn sample_report(
    stats: &[Statistic],
    native: &[SampleRun],
    lig: &SampleRun,
) -> (Report, String) {
    let mut r = Report::new("grit validate liggghts (b): sample statistics, LIGGGHTS vs native seed A, tolerance 3 x native seed spread");
    let mut t = format!(
        "{:<19} {:<12} {:<12} {:>9} {:>9} {:>9} {:>10} {:>10} {:>10} {:>10}  {}
",
        "statistic",
        "stage",
        "scope",
        "native A",
        "native B",
        "native C",
        "liggghts",
        "|lig - A|",
        "spread s",
        "tolerance",
        ""
    );
    for s in stats {
        let n = |i: usize| s.native.get(i).copied().unwrap_or(f64::NAN);
        t += &format!(
            "{:<19} {:<12} {:<12} {:>9.4} {:>9.4} {:>9.4} {:>10.4} {:>10.2e} {:>10.2e} {:>10.2e}  {}
",
            s.kind,
            s.stage,
            s.scope,
            n(0),
            n(1),
            n(2),
            s.liggghts,
            s.diff,
            s.spread,
            s.tolerance,
            if s.passes() { "ok" } else { "FAIL" }
        );
        r.check(
            &format!("{} {}, {}", s.kind, s.scope, s.stage),
            "native seed A; tolerance 3 x native seed spread",
            s.diff,
            s.tolerance,
        );
    }
    let a = &native[0];
    t += &format!(
        "particles {}; wall time: native {} s, liggghts {:.1} s; s per particle-step: native {:.3e}, liggghts {:.3e} (1 core each, both at once)
",
        a.summary.particles,
        native.iter().map(|n| format!("{:.1}", n.wall_s)).collect::<Vec<_>>().join(" / "),
        lig.wall_s,
        a.summary.seconds_per_particle_step,
        lig.summary.seconds_per_particle_step
    );
    (r, t)
}

/// Where `grit validate liggghts` writes its runs and logs by default.
pub fn default_dir() -> PathBuf {
    PathBuf::from("runs").join("validate-liggghts")
}
