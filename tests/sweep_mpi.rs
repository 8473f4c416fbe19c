//! `mpirun -np 2 grit sweep` with Debian's OpenMPI on loopback (cargo feature `mpi`): rank 0
//! hands the six runs of tests/cases/sweep/restitution.toml out, both ranks run them, only
//! rank 0 writes the manifest, and the manifest is the one a local sweep gives.
#![cfg(feature = "mpi")]
use grit::sweep::{Manifest, Status};
use std::path::Path;
use std::process::Command;

#[test]
fn mpirun_two_ranks_share_the_runs_and_rank_0_writes_the_manifest() {
    let cases = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/sweep");
    let d = tempfile::tempdir().unwrap();
    // Runs of ~0.1-0.3 s, so that the worker rank (asking for work every 100 ms) gets some.
    let base = cases.join("two_grains.toml");
    let sweep = d.path().join("mpi.toml");
    let text = std::fs::read_to_string(cases.join("restitution.toml"))
        .unwrap()
        .replace(
            "base = \"two_grains.toml\"",
            &format!("base = \"{}\"", base.display()),
        )
        .replace(
            "mode = \"zip\"\n",
            "mode = \"zip\"\n\n[set]\n\"stages[0].steps\" = 300000\n",
        );
    std::fs::write(&sweep, text).unwrap();
    let out = d.path().join("sw");
    let t0 = std::time::Instant::now();
    let res = Command::new("mpirun")
        .args(["--allow-run-as-root", "--oversubscribe", "-np", "2"])
        .arg(env!("CARGO_BIN_EXE_grit"))
        .args(["sweep", "--jobs", "1", "--out"])
        .arg(&out)
        .arg(&sweep)
        .output()
        .expect("mpirun (apt-get install openmpi-bin libopenmpi-dev)");
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(res.status.success(), "{}\n{err}", res.status);
    eprintln!("mpirun -np 2: {:.2} s\n{err}", t0.elapsed().as_secs_f64());
    assert!(err.contains("MPI, 2 ranks x 1 runs at a time"), "{err}");
    let m = Manifest::load(&out).unwrap();
    assert_eq!(m.count(Status::Done), 4, "{}", m.tally());
    assert_eq!(m.count(Status::Failed), 2, "{}", m.tally());
    assert!(
        m.runs[2].reason.contains("must be in (0, 1]"),
        "{}",
        m.runs[2].reason
    );
    assert!(
        m.runs[4].reason.contains("x the Rayleigh time"),
        "{}",
        m.runs[4].reason
    );
    let ranks: Vec<i32> = m
        .runs
        .iter()
        .map(|r| r.rank.expect("rank recorded"))
        .collect();
    assert!(ranks.contains(&0) && ranks.contains(&1), "ranks {ranks:?}");
    for (r, e) in m.runs.iter().zip([0.3, 0.5, 0.0, 0.7, 0.8, 0.9]) {
        assert_eq!(r.attempts, 1);
        if r.status == Status::Done {
            let v = r.results["final.rms_speed"];
            assert!((v / (0.1 * e) - 1.0).abs() < 0.01, "{}: {v}", r.id);
        }
    }
    // Only rank 0 wrote: no temporary manifest of another process is left behind.
    let stray: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
}
