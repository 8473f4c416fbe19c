//! The produce stage on every DEM backend through the one `DemBackend` trait: the small
//! perforated sample of tests/cases/good/coupled.toml on native + native, LIGGGHTS + native
//! and (with the `openfoam` feature) LIGGGHTS + OpenFOAM writes the same files with the same
//! columns; LIGGGHTS + native and LIGGGHTS + OpenFOAM start the produce stage from the same
//! LIGGGHTS state, so their coupling series compare the two fluid solvers (independent
//! implementations) under the same moving grains; and LIGGGHTS deletes produced grains by tag.
#![cfg(feature = "liggghts")]
use grit::case::{Case, DemEngine, FluidEngine};
use grit::dem::DemBackend;
use grit::liggghts::LiggghtsStage;
use std::path::{Path, PathBuf};

const CASE: &str = include_str!("cases/good/coupled.toml");

fn run(dem: DemEngine, fluid: FluidEngine, dir: &Path) -> PathBuf {
    run_on(dem, fluid, 1, dir)
}

fn run_on(dem: DemEngine, fluid: FluidEngine, ranks: usize, dir: &Path) -> PathBuf {
    let mut case = Case::from_toml(CASE, "coupled.toml").unwrap();
    case.backend.dem = dem;
    case.backend.fluid = fluid;
    case.backend.dem_ranks = ranks;
    let out = dir.join(format!("{dem}-{fluid}-{ranks}"));
    let opts = grit::run::RunOptions {
        out: out.clone(),
        threads: 1,
        progress: false,
        quiet: true,
    };
    grit::run::run(&case, "coupled.toml", &opts).unwrap();
    out
}

/// Header and rows of a CSV file.
fn csv(path: &Path) -> (String, Vec<String>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    (header, lines.map(str::to_string).collect())
}

/// Header and rows of an all-numbers CSV file (coupling.csv).
fn numbers(path: &Path) -> (String, Vec<Vec<f64>>) {
    let (h, rows) = csv(path);
    let rows = rows
        .iter()
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (h, rows)
}

/// The names of the run's files, LIGGGHTS's own folder and the native end state (sample.bin:
/// LIGGGHTS keeps none) left out, VTK step numbers cut off.
fn files(out: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "liggghts" && n != grit::run::checkpoint::SAMPLE)
        .collect();
    v.sort();
    v
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn produce_stage_runs_on_liggghts_with_either_fluid_and_writes_the_native_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let native = run(DemEngine::Native, FluidEngine::Native, dir.path());
    let lig = run(DemEngine::Liggghts, FluidEngine::Native, dir.path());
    assert_eq!(files(&native), files(&lig));
    for f in ["sand.csv", "coupling.csv", "rings.csv"] {
        let (ha, ra) = csv(&native.join(f));
        let (hb, rb) = csv(&lig.join(f));
        assert_eq!(ha, hb, "{f}");
        if f == "coupling.csv" {
            // 3000 steps at N = 100 on both: 30 coupling steps
            assert_eq!((ra.len(), rb.len()), (30, 30));
        }
    }
    let (sn, sl) = (summary(&native), summary(&lig));
    assert_eq!(sl["backend"], "liggghts");
    let pn = sn["production"].as_object().unwrap();
    let pl = sl["production"].as_object().unwrap();
    assert_eq!(pn.keys().collect::<Vec<_>>(), pl.keys().collect::<Vec<_>>());
    // The fluid forces reached LIGGGHTS's grains: drag on them at every coupling step, and
    // the exchange's momentum balance holds as on native.
    let (h, rows) = numbers(&lig.join("coupling.csv"));
    let col = |name: &str| h.split(',').position(|c| c == name).unwrap();
    assert!(rows.iter().all(|r| r[col("mean_drag")] > 0.0));
    assert!(pl["max_drag_balance"].as_f64().unwrap() < 1e-9);
    // The servo is off and the wall where the perforation left it (no overburden here).
    assert_eq!(pl["max_wall_shift"].as_f64().unwrap(), 0.0);

    // The same run with LIGGGHTS split over two MPI ranks: every stage, the produce stage's
    // gathers and force scatters included, through the rank-0 worker.
    let two = run_on(DemEngine::Liggghts, FluidEngine::Native, 2, dir.path());
    let log = std::fs::read_to_string(two.join("liggghts/log.liggghts")).unwrap();
    assert!(
        log.contains("1 by 2 by 1 MPI processor grid")
            || log.contains("2 by 1 by 1 MPI processor grid"),
        "not on two ranks: {}",
        log.lines()
            .filter(|l| l.contains("processor grid"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert_eq!(files(&lig), files(&two));
    let (h2, rows2) = numbers(&two.join("coupling.csv"));
    assert_eq!((&h, rows2.len()), (&h2, 30));
    assert!(rows2.iter().all(|r| r[col("mean_drag")] > 0.0));
    assert!(
        summary(&two)["production"]["max_drag_balance"]
            .as_f64()
            .unwrap()
            < 1e-9
    );

    if cfg!(feature = "openfoam") {
        // Both foreign solvers stepped by grit in one run; from the same LIGGGHTS state the
        // fluid of the OpenFOAM plugin and the native PISO give the same coupling series to
        // their solver tolerance (pressure solves to 1e-10 relative, here 1e-6 of each
        // column's scale).
        let lof = run(DemEngine::Liggghts, FluidEngine::Openfoam, dir.path());
        let (ho, ro) = numbers(&lof.join("coupling.csv"));
        assert_eq!(h, ho);
        for name in [
            "outlet_flux",
            "u_max",
            "mean_particle_velocity",
            "mean_drag",
            "mean_pressure",
            "top_stress",
        ] {
            let k = col(name);
            let scale = rows.iter().map(|r| r[k].abs()).fold(0.0, f64::max);
            let diff = rows
                .iter()
                .zip(&ro)
                .map(|(a, b)| (a[k] - b[k]).abs())
                .fold(0.0, f64::max);
            assert!(
                diff <= 1e-6 * scale,
                "{name}: native vs OpenFOAM fluid differ by {diff:e} (scale {scale:e})"
            );
        }
        assert_eq!(summary(&lof)["production"]["fluid_backend"], "openfoam");
    }
}

#[test]
fn liggghts_removes_grains_by_tag_and_keeps_the_rest() {
    let case = Case::from_toml(
        r#"
[case]
name = "remove"
[material]
youngs_modulus = 7e10
poisson_ratio = 0.3
density = 2500.0
restitution = 0.5
friction = 0.3
surface_energy = 0.0
[particles]
list = [
  { position = [0.0, 0.0, 1e-3], radius = 1e-4, velocity = [0.0, 0.0, 1.0] },
  { position = [1e-3, 0.0, 1e-3], radius = 1e-4 },
  { position = [-1e-3, 0.0, 1e-3], radius = 1e-4, velocity = [0.5, 0.0, 0.0] },
]
[container]
kind = "box"
min = [-2e-3, -2e-3, 0.0]
max = [2e-3, 2e-3, 3e-3]
[dem]
dt = 1e-8
gravity = [0.0, 0.0, 0.0]
[[stages]]
kind = "run"
steps = 10
"#,
        "remove",
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut dem = LiggghtsStage::start(&case, &dir.path().join("liggghts")).unwrap();
    dem.run(10).unwrap();
    assert_eq!(dem.ids(), &[0, 1, 2]);
    let before: Vec<[f64; 3]> = dem.positions().to_vec();
    dem.remove(&[true, false, true]).unwrap();
    assert_eq!(dem.ids(), &[0, 2]);
    assert_eq!(dem.positions(), &[before[0], before[2]]);
    // The others go on as free particles, now pushed by a constant external (fluid) force on
    // the first: x = x0 + v t + F t^2 / 2m (velocity Verlet is exact for constant forces).
    let f = 1e-6;
    dem.set_external_forces(&[[0.0, f, 0.0], [0.0; 3]]).unwrap();
    let m = dem.masses()[0];
    let t = 10.0 * 1e-8;
    dem.run(10).unwrap();
    let x = dem.positions();
    assert!((x[0][2] - (before[0][2] + 1.0 * t)).abs() < 1e-15);
    let dy = x[0][1] - before[0][1];
    assert!(
        (dy - 0.5 * f / m * t * t).abs() < 1e-9 * dy.abs(),
        "{dy:e} vs {:e}",
        0.5 * f / m * t * t
    );
    assert!((x[1][0] - (before[2][0] + 0.5 * t)).abs() < 1e-15);
    assert_eq!(x[1][1], before[2][1]);
}

/// `grit validate coupled --from DIR --case CASE`: every backend pair and the control run the
/// produce stage of coupled.toml from the perforated sample a native run of its first stages
/// kept. (a) the pairs against native + native over the short window, 1e-6 of scale (an
/// independent implementation: Debian's LIGGGHTS, OpenFOAM); (b) at the window's end within
/// 3 x the control's difference. A case that does not go on from the sample is refused.
#[cfg(feature = "openfoam")]
#[test]
fn validate_coupled_from_a_prepared_sample_runs_every_pair() {
    use grit::validate::coupled as v;
    let tmp = tempfile::tempdir().unwrap();
    let case = Case::from_toml(CASE, "coupled.toml").unwrap();
    let mut prep = case.clone();
    prep.stages.pop();
    prep.fluid = None;
    let opts = grit::run::RunOptions {
        out: tmp.path().join("prep"),
        threads: 1,
        progress: false,
        quiet: true,
    };
    grit::run::run(&prep, "prep.toml", &opts).unwrap();
    let window = 2e-5;
    let dir = tmp.path().join("check");
    let (start, runs) =
        v::run_from_sample(&case, "coupled.toml", &opts.out, Some(window), &dir).unwrap();
    assert_eq!(runs.len(), v::PAIRS.len() + 1);
    for r in &runs {
        assert_eq!(r.steps, (window / 1e-8_f64).round() as u64, "{}", r.label());
        assert_eq!(r.short.len() as u64, v::Size::Ci.short(), "{}", r.label());
    }
    let (ra, ta) = v::short_report(&runs, &start);
    assert!(ra.passed(), "{ta}\n{ra}");
    let stats = v::long_statistics(&runs, v::Yardstick::Control);
    assert_eq!(stats.len(), 3 * (v::PAIRS.len() - 1));
    let (rb, tb) = v::long_report(&stats, &runs, v::Yardstick::Control);
    assert!(rb.passed(), "{tb}\n{rb}");

    let mut other = case.clone();
    other.case.seed += 1;
    let e = v::run_from_sample(&other, "other.toml", &opts.out, None, &dir)
        .err()
        .expect("a case on another seed is refused")
        .to_string();
    assert!(
        e.contains("cannot go on from the sample") && e.contains("seed"),
        "{e}"
    );
}
