//! The LIGGGHTS backend of `grit run`: a stage that hits its max-steps guard stops the run with
//! the guard's message and leaves summary.json (status failed) and the last state in VTK, as
//! the native driver does; the exported deck of a case runs in stock LIGGGHTS, and its own
//! guard stops it with a non-zero status and the stage named.
#![cfg(feature = "liggghts")]
use grit::case::Case;
use grit::run::{run, RunOptions};

fn small_case(backend: &str, settle_max: u64, rest: f64) -> Case {
    let text = format!(
        r#"
[case]
name = "small-{backend}"
seed = 3
[material]
youngs_modulus = 7e10
poisson_ratio = 0.3
density = 2500.0
restitution = 0.5
friction = 0.3
surface_energy = 40.0
[particles]
classes = [ {{ diameter = 0.2e-3, count = 60 }}, {{ diameter = 0.3e-3, count = 20 }} ]
[container]
kind = "cylinder"
diameter = 1.6e-3
height = 1.6e-3
[dem]
dt = 1e-8
[penetrometer]
inradius = 0.2e-3
length = 2e-3
tip_length = 0.3e-3
speed = 4.0
[[stages]]
kind = "generate"
fill_height = 1.5e-3
[[stages]]
kind = "settle"
min_steps = 100
max_steps = {settle_max}
rest_speed = {rest:e}
[[stages]]
kind = "consolidate"
target_stress = 2e5
tolerance = 0.3
max_wall_speed = 0.5
gain = 1.0
rest_speed = 1.0
hold_steps = 100
max_steps = 200000
[[stages]]
kind = "cement"
relax_steps = 200
[[stages]]
kind = "perforate"
relax_steps = 200
max_steps = 100000
[backend]
dem = "{backend}"
"#
    );
    Case::from_toml(&text, "tests/liggghts_run.rs").unwrap()
}

#[test]
fn stage_guard_stops_a_liggghts_run_and_keeps_the_outputs() {
    let d = tempfile::tempdir().unwrap();
    let case = small_case("liggghts", 300, 1e-12);
    let opts = RunOptions {
        out: d.path().to_path_buf(),
        threads: 1,
        progress: false,
        quiet: true,
    };
    let err = run(&case, "test", &opts).unwrap_err().to_string();
    assert!(
        err.contains("stage 'settle' reached its max_steps guard (300 steps)"),
        "{err}"
    );
    let summary = std::fs::read_to_string(d.path().join("summary.json")).unwrap();
    assert!(
        summary.contains("failed: stage 'settle'") && summary.contains("\"backend\": \"liggghts\""),
        "{summary}"
    );
    let vtk: Vec<String> = std::fs::read_dir(d.path().join("vtk"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(vtk.iter().any(|f| f.ends_with("_failed.vtk")), "{vtk:?}");
}

#[test]
fn exported_case_deck_runs_all_stages_in_stock_liggghts() {
    let d = tempfile::tempdir().unwrap();
    let case = small_case("native", 5000, 1e-2);
    let launcher = grit::liggghts::export::export_case(&case, d.path()).unwrap();
    let out = std::process::Command::new(&launcher)
        .arg("-echo")
        .arg("none")
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && !log.contains("ERROR"),
        "{log}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        log.contains("settle: ") && log.contains("consolidate: ") && log.contains("grit deck done"),
        "{log}"
    );
    for stage in [
        "settle",
        "consolidate",
        "cement",
        "full_penetration",
        "perforate",
    ] {
        assert!(
            d.path().join(format!("stage_{stage}.dump")).exists(),
            "{stage}"
        );
    }
    // its guard: an impossible settle criterion stops the deck with an error naming the stage
    let d2 = tempfile::tempdir().unwrap();
    let case = small_case("native", 300, 1e-12);
    let launcher = grit::liggghts::export::export_case(&case, d2.path()).unwrap();
    let out = std::process::Command::new(&launcher)
        .arg("-echo")
        .arg("none")
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success(), "{log}");
    assert!(
        log.contains("stage settle (stages[1]) reached its max_steps guard"),
        "{log}"
    );
}
