//! The command line's own texts: `grit cases` lists sweep files as sweeps, the run banner
//! writes a tiny dt / Rayleigh-time ratio readably, `grit validate --help` says what each
//! suite checks.
use std::process::Command;

fn grit(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_grit"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn cases_lists_a_sweep_file_as_a_sweep() {
    let out = grit(&["cases"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!text.contains("INVALID"), "{text}");
    let line = text
        .lines()
        .find(|l| l.starts_with("cases/sweeps/mini-speed.toml"))
        .unwrap_or_else(|| panic!("no line for the sweep file:\n{text}"));
    assert!(
        line.contains("sweep: 6 runs of cases/mini/perforation.toml over penetrometer.speed"),
        "{line}"
    );
    assert!(text
        .lines()
        .any(|l| l.starts_with("cases/mini/water.toml") && l.contains("8650 particles")));
}

#[test]
fn the_banner_writes_a_tiny_dt_ratio_in_scientific_notation() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("tiny-dt.toml");
    std::fs::write(
        &case,
        r#"
[case]
name = "tiny-dt"
[material]
youngs_modulus = 7e10
poisson_ratio = 0.3
density = 2500.0
restitution = 0.5
friction = 0.3
surface_energy = 0.0
[particles]
list = [{ position = [0.0, 0.0, 1e-3], radius = 1e-4 }]
[container]
kind = "cylinder"
diameter = 2e-3
height = 2e-3
[dem]
dt = 1e-11
[[stages]]
kind = "run"
steps = 1
"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let run = grit(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    // Eq. 3.9 for r = 0.1 mm of Table 5-2's material: dt_r = 1.034e-7 s.
    assert!(
        err.contains("(9.67e-5 x Rayleigh time 1.034e-7 s)"),
        "{err}"
    );
}

#[test]
fn validate_help_says_what_each_suite_checks() {
    let out = grit(&["validate", "--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    let between = |a: &str, b: &str| {
        let start = help.find(a).unwrap_or_else(|| panic!("no {a} in\n{help}"));
        let end = start + help[start..].find(b).unwrap();
        help[start..end].to_string()
    };
    let dem = between("- dem:", "- fluid:");
    // The dem suite has no servo check (src/validate/dem.rs).
    assert!(!dem.contains("servo"), "{dem}");
    for what in [
        "Hertz",
        "JKR",
        "WCM",
        "sphere-wall",
        "restitution",
        "2 threads",
    ] {
        assert!(dem.contains(what), "dem: no {what} in {dem}");
    }
    let fluid = between("- fluid:", "- liggghts:");
    for what in [
        "fixed bed",
        "Ergun",
        "radial Darcy",
        "Stokes",
        "mesh convergence",
    ] {
        assert!(fluid.contains(what), "fluid: no {what} in {fluid}");
    }
    let vof = between("- vof:", "Options:");
    for what in ["interFoam", "boundedness", "one phase"] {
        assert!(vof.contains(what), "vof: no {what} in {vof}");
    }
}

/// `grit bench dem --from RUN_DIR` times the run's own end state: its grains and bonds (the
/// summary's counts, not the mini sample's), and a directory without a state is refused in
/// words.
#[test]
fn bench_dem_from_a_run_times_that_runs_state() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("row.toml");
    // Three grains in a row, each pair overlapping by 1e-7 m, cemented: two bonds.
    std::fs::write(
        &case,
        r#"
[case]
name = "row"
[material]
youngs_modulus = 7e10
poisson_ratio = 0.3
density = 2500.0
restitution = 0.5
friction = 0.3
surface_energy = 40.0
[particles]
list = [
  { position = [-1.9999e-4, 0.0, 1e-3], radius = 1e-4 },
  { position = [0.0, 0.0, 1e-3], radius = 1e-4 },
  { position = [1.9999e-4, 0.0, 1e-3], radius = 1e-4 },
]
[container]
kind = "cylinder"
diameter = 2e-3
height = 2e-3
[dem]
dt = 1e-9
[[stages]]
kind = "run"
steps = 5
[[stages]]
kind = "cement"
relax_steps = 5
"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let run = grit(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let bonds = summary["stages"].as_array().unwrap().last().unwrap()["bonds"]
        .as_u64()
        .unwrap();
    assert_eq!(bonds, 2);
    let bench = grit(&[
        "bench",
        "dem",
        "--from",
        out.to_str().unwrap(),
        "--threads",
        "1",
        "--steps",
        "3",
        "--json",
    ]);
    assert!(
        bench.status.success(),
        "{}",
        String::from_utf8_lossy(&bench.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&bench.stdout).unwrap();
    let rows = report["measurements"].as_array().unwrap();
    assert_eq!(rows.len(), 1, "{report}");
    let m = &rows[0];
    assert_eq!(m["particles"].as_u64(), Some(3), "{m}");
    assert_eq!(m["steps"].as_u64(), Some(3), "{m}");
    assert_eq!(m["bonds_per_particle"].as_f64(), Some(4.0 / 3.0), "{m}");
    assert!(
        m["cpu_seconds_per_particle_step"].as_f64().unwrap() > 0.0,
        "{m}"
    );
    let none = grit(&["bench", "dem", "--from", dir.path().to_str().unwrap()]);
    let err = String::from_utf8_lossy(&none.stderr);
    assert!(!none.status.success());
    assert!(err.contains("no sample.bin in"), "{err}");
}
