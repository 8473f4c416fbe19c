//! A particle with prescribed motion (`fixed = true`) on the LIGGGHTS backend: LIGGGHTS's
//! `fix move linear` on its own group, outside the integrator. One case file, run on both
//! backends: a fixed sphere driven at 0.2 m/s into a free one at rest (Hertz and Mindlin of
//! Table 5-2, no adhesion). The reference is the native kernel (an independent
//! implementation); the two trajectories agree to round-off, the driven sphere keeps its
//! velocity through the contact and the free one leaves with the momentum it was given.
#![cfg(feature = "liggghts")]
use grit::case::Case;
use grit::run::{run, RunOptions};

fn case(backend: &str) -> Case {
    let text = format!(
        r#"
[case]
name = "prescribed-{backend}"
[material]
youngs_modulus = 7e10
poisson_ratio = 0.3
density = 2500.0
restitution = 0.5
friction = 0.3
surface_energy = 0.0
[particles]
list = [
  {{ position = [0.0, 0.0, 0.0], radius = 1e-4, velocity = [0.2, 0.0, 0.0], fixed = true }},
  {{ position = [2.05e-4, 3e-5, 0.0], radius = 1e-4 }},
]
[container]
kind = "none"
[dem]
dt = 1e-8
gravity = [0.0, 0.0, 0.0]
[[stages]]
kind = "run"
steps = 6000
[output.history]
every = 100
particles = [0, 1]
[backend]
dem = "{backend}"
"#
    );
    Case::from_toml(&text, "prescribed").unwrap()
}

/// particle_history.csv as rows of numbers after the header (id, then x, v, F).
fn history(dir: &std::path::Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("particle_history.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').filter_map(|v| v.parse::<f64>().ok()).collect())
        .collect()
}

#[test]
fn a_fixed_particle_moves_at_its_velocity_on_liggghts_as_on_native() {
    let tmp = tempfile::tempdir().unwrap();
    let mut rows = Vec::new();
    for backend in ["native", "liggghts"] {
        let out = tmp.path().join(backend);
        let opts = RunOptions {
            out: out.clone(),
            threads: 1,
            progress: false,
            quiet: true,
        };
        run(&case(backend), "prescribed", &opts).unwrap();
        rows.push(history(&out));
    }
    let (native, lig) = (&rows[0], &rows[1]);
    assert_eq!(native.len(), lig.len());
    assert!(native.len() >= 100, "{} rows", native.len());
    let header = std::fs::read_to_string(tmp.path().join("native/particle_history.csv")).unwrap();
    let cols: Vec<&str> = header.lines().next().unwrap().split(',').collect();
    let col = |name: &str| cols.iter().position(|c| *c == name).unwrap();
    let (id, vx) = (col("id"), col("vx"));
    let xs = [col("x"), col("y"), col("z")];
    let mut worst: f64 = 0.0;
    for (a, b) in native.iter().zip(lig) {
        assert_eq!(a[id], b[id]);
        for &c in &xs {
            worst = worst.max((a[c] - b[c]).abs() / 1e-4);
        }
        worst = worst.max((a[vx] - b[vx]).abs() / 0.2);
    }
    eprintln!("native vs LIGGGHTS: {worst:e} (of r, of the drive speed)");
    assert!(
        worst < 1e-9,
        "native vs LIGGGHTS: {worst:e} (of r, of the drive speed)"
    );
    // The driven sphere kept its 0.2 m/s; the free one was hit and moves along +x.
    let last = |id_: f64| native.iter().rev().find(|r| r[id] == id_).unwrap();
    assert_eq!(last(0.0)[vx], 0.2);
    let v_free = last(1.0)[vx];
    assert!(
        v_free > 0.2,
        "the free sphere leaves faster than the driver: {v_free}"
    );
}
