//! The stage driver on small samples: the servo wall reaches its stress (1 MPa within 2 %) and
//! the stage records its CPU seconds; runs are deterministic (same case, seed and thread
//! count: bit-identical output; 1 and 2 threads: bit-identical positions).
use grit::case::Case;
use grit::run::{run, RunOptions};
use std::path::Path;

fn servo_case() -> Case {
    Case::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/good/servo.toml")).unwrap()
}

fn run_in(case: &Case, dir: &Path, threads: usize) -> grit::run::RunSummary {
    run(
        case,
        "test",
        &RunOptions {
            out: dir.to_path_buf(),
            threads,
            progress: false,
            quiet: true,
        },
    )
    .unwrap()
}

#[test]
fn servo_wall_reaches_target_stress() {
    let dir = tempfile::tempdir().unwrap();
    let s = run_in(&servo_case(), dir.path(), 1);
    let c = s.stages.iter().find(|s| s.stage == "consolidate").unwrap();
    assert!((c.stress - 1e6).abs() / 1e6 < 0.02, "stress {}", c.stress);
    assert!(c.rms_speed < 1e-2);
    assert!(dir.path().join("summary.json").exists() && dir.path().join("rings.csv").exists());
    // the stage's CPU seconds are recorded: the process's, so at least the one thread's
    // share of the wall time the stage's steps took, and at most the machine's
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    assert!(
        c.cpu_s > 0.0 && c.cpu_s <= cores * c.wall_clock_s + 0.05,
        "{} s CPU in {} s wall",
        c.cpu_s,
        c.wall_clock_s
    );
}

#[test]
fn same_case_same_threads_gives_identical_output() {
    let mut case = servo_case();
    case.stages.truncate(1);
    case.stages.push(grit::case::Stage::Run {
        steps: 3000,
        top_wall: vec![],
    });
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    run_in(&case, a.path(), 2);
    run_in(&case, b.path(), 2);
    let rings = |d: &Path| std::fs::read(d.join("rings.csv")).unwrap();
    assert_eq!(rings(a.path()), rings(b.path()));
    let vtk = |d: &Path| {
        let mut v: Vec<_> = std::fs::read_dir(d.join("vtk"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        v.sort();
        v.iter()
            .map(|p| std::fs::read(p).unwrap())
            .collect::<Vec<_>>()
    };
    assert_eq!(vtk(a.path()), vtk(b.path()));
}

#[test]
fn one_and_two_threads_give_identical_positions() {
    assert!(grit::validate::dem::determinism(500));
}
