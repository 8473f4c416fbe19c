//! A top-wall schedule in a `run` stage (`top_wall = [{ duration, speed }, ...]`): a sphere
//! squeezed between the bottom and the top wall of a box, the top wall driven down 0.2 um at
//! 1 mm/s and held. Checked against Hertz (Eq. 3.8, two equal wall contacts in series, the
//! sphere at rest between them: F = 4/3 Y* sqrt(R) (delta/2)^1.5) and the wall's travel
//! (sum of speed x duration); on LIGGGHTS (feature `liggghts`) the same case gives the same.
use grit::case::Case;
use grit::run::{run, RunOptions};

const R: f64 = 1e-4;
const DROP: f64 = 2e-7;

fn case(backend: &str) -> Case {
    let text = format!(
        r#"
[case]
name = "wall-schedule-{backend}"
[material]
youngs_modulus = 7e10
poisson_ratio = 0.3
density = 2500.0
restitution = 0.5
friction = 0.3
[[particles.list]]
position = [0.0, 0.0, {R:e}]
radius = {R:e}
[container]
kind = "box"
min = [-5e-4, -5e-4, 0.0]
max = [5e-4, 5e-4, {h:e}]
[dem]
dt = 1e-8
gravity = [0.0, 0.0, 0.0]
[[stages]]
kind = "run"
steps = 50000
top_wall = [
  {{ duration = 2e-4, speed = -1e-3 }},
  {{ duration = 1e-4 }},
]
[backend]
dem = "{backend}"
"#,
        h = 2.0 * R
    );
    Case::from_toml(&text, "wall_schedule").unwrap()
}

/// Top wall height and stress at the end of the run stage (summary.json).
fn end_state(backend: &str, dir: &std::path::Path) -> (f64, f64) {
    let opts = RunOptions {
        out: dir.to_path_buf(),
        threads: 1,
        progress: false,
        quiet: true,
    };
    run(&case(backend), "wall_schedule", &opts).unwrap();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let stage = s["stages"]
        .as_array()
        .unwrap()
        .iter()
        .find(|st| st["stage"] == "run")
        .unwrap();
    (
        stage["top_wall_z"].as_f64().unwrap(),
        stage["stress"].as_f64().unwrap(),
    )
}

fn hertz_stress() -> f64 {
    let y_eff = 7e10 / (2.0 * (1.0 - 0.09));
    4.0 / 3.0 * y_eff * R.sqrt() * (0.5 * DROP).powf(1.5) / 1e-6
}

#[test]
fn a_top_wall_schedule_moves_the_wall_and_squeezes_the_sphere_as_hertz() {
    let tmp = tempfile::tempdir().unwrap();
    let (z, stress) = end_state("native", tmp.path());
    assert!((z - (2.0 * R - DROP)).abs() < 1e-15, "top wall at {z:e}");
    let want = hertz_stress();
    assert!(
        ((stress - want) / want).abs() < 1e-6,
        "{stress:e} Pa against {want:e}"
    );
}

#[cfg(feature = "liggghts")]
#[test]
fn a_top_wall_schedule_on_liggghts_as_on_native() {
    let tmp = tempfile::tempdir().unwrap();
    let native = end_state("native", &tmp.path().join("native"));
    let lig = end_state("liggghts", &tmp.path().join("liggghts"));
    assert!((native.0 - lig.0).abs() < 1e-15, "{native:?} {lig:?}");
    assert!(
        ((native.1 - lig.1) / native.1).abs() < 1e-9,
        "{native:?} {lig:?}"
    );
}
