//! `grit run` on an interFoam case directory: OpenFOAM's stock damBreak tutorial (Debian's
//! openfoam-examples, installed with the `openfoam` feature's packages) runs as a fluid-only
//! case, and what grit cannot run is refused in words naming the file and line. The
//! comparison with interFoam itself is `grit validate vof` (src/validate/stock_dam_break.rs).
#![cfg(feature = "openfoam")]
use std::path::{Path, PathBuf};
use std::process::Command;

const TUTORIAL: &str =
    "/usr/share/doc/openfoam-examples/examples/multiphase/interFoam/laminar/damBreak/damBreak";

/// A copy of the tutorial in a fresh temporary directory, with `edit(file, text) -> text`
/// applied to the files it names.
fn tutorial_copy(edits: &[(&str, &str, &str)]) -> (tempfile::TempDir, PathBuf) {
    assert!(
        Path::new(TUTORIAL).is_dir(),
        "{TUTORIAL} missing: apt-get install openfoam-examples=1912.200626-1"
    );
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("damBreak");
    let st = Command::new("cp")
        .arg("-r")
        .arg(TUTORIAL)
        .arg(&dir)
        .status()
        .unwrap();
    assert!(st.success());
    for (file, from, to) in edits {
        let p = dir.join(file);
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.contains(from), "{file} has no '{from}'");
        std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    }
    (tmp, dir)
}

fn grit_run(dir: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_grit"))
        .arg("run")
        .arg(dir)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn the_stock_dam_break_runs_on_both_backends_with_its_write_times() {
    // Only the run length is changed, to keep the test short.
    let (tmp, dir) = tutorial_copy(&[(
        "system/controlDict",
        "endTime         1;",
        "endTime         0.1;",
    )]);
    for backend in ["native", "openfoam"] {
        let out = tmp.path().join(format!("out-{backend}"));
        let o = grit_run(&dir, &out, &["--set", &format!("backend.fluid={backend}")]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{backend}: {err}");
        assert!(err.contains("2268 cells"), "{err}");
        // fluid.pvd: t = 0 and the adjustable write times 0.05 and 0.1 exactly.
        let pvd = std::fs::read_to_string(out.join("fluid.pvd")).unwrap();
        let times: Vec<f64> = pvd
            .lines()
            .filter_map(|l| {
                let s = l.find("timestep=\"")? + 10;
                l[s..].split('"').next()?.parse().ok()
            })
            .collect();
        assert_eq!(times.len(), 3, "{pvd}");
        for (t, want) in times.iter().zip([0.0, 0.05, 0.1]) {
            assert!((t - want).abs() < 1e-12, "write at {t}, wanted {want}");
        }
        // fluid.csv: one row per step; the water volume conserved while no water reaches the
        // open top (to 0.1 s): Σ α V changes by the solver tolerances only (interFoam's log:
        // its volume fraction constant to its 6 digits). The α equation carries the flux's
        // continuity defect as a source, so a last pressure solve stopped at p_rgh's relTol
        // 0.05 instead of p_rghFinal's 0 shows here (the plugin did: +1.8e-5 by 0.1 s).
        let csv = std::fs::read_to_string(out.join("fluid.csv")).unwrap();
        let rows: Vec<Vec<f64>> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert!(rows.len() > 20, "{} steps", rows.len());
        let (v0, v1) = (rows[0][4], rows[rows.len() - 1][4]);
        assert!((v1 - v0).abs() / v0 < 1e-6, "water volume {v0} -> {v1}");
        assert!((rows[rows.len() - 1][1] - 0.1).abs() < 1e-12);
        assert!(out.join("vtk/fluid_00002.vtk").is_file());
    }
}

#[test]
fn what_grit_cannot_run_is_refused_with_file_and_line() {
    let cases: [(&str, &str, &str, &[&str]); 4] = [
        (
            "0/U",
            "type            pressureInletOutletVelocity;",
            "type            flowRateInletVelocity;",
            &[
                "0/U:",
                "patch atmosphere",
                "flowRateInletVelocity",
                "grit reads",
            ],
        ),
        (
            "system/fvSolution",
            "nOuterCorrectors    1;",
            "nOuterCorrectors    2;",
            &["fvSolution:", "nOuterCorrectors", "PISO"],
        ),
        (
            "system/fvSchemes",
            "div(rhoPhi,U)  Gauss linearUpwind grad(U);",
            "div(rhoPhi,U)  Gauss limitedLinearV 1;",
            &["fvSchemes:", "div(rhoPhi,U)", "linearUpwind"],
        ),
        (
            "constant/transportProperties",
            "nu              1e-06;",
            "nu              abc;",
            &["transportProperties:", "nu", "expected a number"],
        ),
    ];
    for (file, from, to, want) in cases {
        let (tmp, dir) = tutorial_copy(&[(file, from, to)]);
        let o = grit_run(&dir, &tmp.path().join("out"), &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{file}: '{to}' ran");
        for w in want {
            assert!(err.contains(w), "{file}: '{w}' not in: {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    }
    // A directory that is no case.
    let empty = tempfile::tempdir().unwrap();
    let o = grit_run(empty.path(), &empty.path().join("out"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("without system/controlDict"),
        "{err}"
    );
    // Keys other than the fluid backend are the case's dictionaries' business.
    let (tmp, dir) = tutorial_copy(&[]);
    let o = grit_run(
        &dir,
        &tmp.path().join("out"),
        &["--set", "fluid.mules_corr=false"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("backend.fluid"),
        "{err}"
    );
}

#[test]
fn n_alpha_sub_cycles_is_read_as_interfoam_reads_it() {
    use grit::fluid::vof_setup::Phases;
    for (entry, want) in [
        ("nAlphaSubCycles 1;", 1),
        ("nAlphaSubCycles 3;", 3),
        ("nAlphaSubCycles 0;", 1),
    ] {
        let (_tmp, dir) = tutorial_copy(&[("system/fvSolution", "nAlphaSubCycles 1;", entry)]);
        let case = grit::foam_case::read_case(&dir).unwrap();
        let Phases::Two(t) = &case.setup.phases else {
            panic!("damBreak is two-phase")
        };
        assert_eq!(t.n_alpha_sub_cycles, want, "{entry}");
    }
}
