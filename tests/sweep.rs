//! `grit sweep` end to end, each run a real `grit run` child process of two colliding grains
//! (tests/cases/sweep/two_grains.toml): six runs, two of which fail on purpose (restitution 0
//! is a case validation error; dt = 1e-6 s is 7.7 x the Rayleigh time and refused at setup).
//! The four that finish rebound at e x 0.1 m/s, so `final.rms_speed` checks that each run got
//! its own parameters. Then: SIGKILL of the sweep mid-way and `--resume`, SIGTERM, the Slurm
//! array script (run here by bash, task by task, as Slurm would), and `--collect`.
use grit::sweep::{Manifest, Status};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};

fn grit() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_grit"));
    // Never let a test sweep think it runs under mpirun.
    for v in [
        "OMPI_COMM_WORLD_SIZE",
        "PMI_SIZE",
        "PMIX_SIZE",
        "MPI_LOCALNRANKS",
    ] {
        c.env_remove(v);
    }
    c
}

fn cases() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/sweep")
}

fn ok(out: Output) -> Output {
    assert!(
        out.status.success(),
        "grit failed: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The shipped six-run sweep with every run made `steps` steps long (for the kill tests).
pub fn long_sweep(dir: &Path, steps: u64) -> PathBuf {
    let base = cases().join("two_grains.toml");
    let text = std::fs::read_to_string(cases().join("restitution.toml"))
        .unwrap()
        .replace(
            "base = \"two_grains.toml\"",
            &format!("base = \"{}\"", base.display()),
        )
        .replace(
            "mode = \"zip\"\n",
            &format!("mode = \"zip\"\n\n[set]\n\"stages[0].steps\" = {steps}\n\"output.checkpoint_every\" = {}\n", steps / 8),
        );
    assert!(text.contains("[set]"));
    let p = dir.join("long.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The manifest every correct run of the six-run sweep ends with.
fn check_final(m: &Manifest) {
    assert_eq!(m.runs.len(), 6);
    let want = [
        Status::Done,
        Status::Done,
        Status::Failed,
        Status::Done,
        Status::Failed,
        Status::Done,
    ];
    for (r, w) in m.runs.iter().zip(want) {
        assert_eq!(
            r.status,
            w,
            "{}: {} ({})",
            r.id,
            r.status.as_str(),
            r.reason
        );
    }
    assert!(
        m.runs[2]
            .reason
            .contains("material.restitution = 0: must be in (0, 1]"),
        "{}",
        m.runs[2].reason
    );
    assert!(
        m.runs[4].reason.contains("x the Rayleigh time"),
        "{}",
        m.runs[4].reason
    );
    let e = [0.3, 0.5, 0.0, 0.7, 0.8, 0.9];
    for (r, e) in m.runs.iter().zip(e) {
        assert_eq!(r.params["material.restitution"].as_f64(), Some(e));
        if r.status == Status::Done {
            assert_eq!(r.reason, "done");
            assert_eq!(r.exit_code, Some(0));
            assert!(r.wall_s.unwrap() > 0.0);
            assert_eq!(r.results["final.particles"], 2.0);
            // Rebound speed of each grain: e x the approach speed 0.1 m/s.
            let v = r.results["final.rms_speed"];
            assert!(
                (v / (0.1 * e) - 1.0).abs() < 0.01,
                "{}: e = {e}, v = {v}",
                r.id
            );
        } else {
            assert_eq!(r.exit_code, Some(1));
        }
    }
}

#[test]
fn six_runs_one_bad_value_one_unstable_dt_give_the_right_manifest() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("sw");
    ok(grit()
        .args(["sweep", "--jobs", "2", "--quiet", "--out"])
        .arg(&out)
        .arg(cases().join("restitution.toml"))
        .output()
        .unwrap());
    let m = Manifest::load(&out).unwrap();
    check_final(&m);
    for r in &m.runs {
        assert_eq!(r.attempts, 1);
        assert_eq!(r.dir, format!("runs/{}", r.id));
        // Each run has its resolved case, with its own value.
        let case: toml::Value =
            toml::from_str(&std::fs::read_to_string(out.join(&r.dir).join("case.toml")).unwrap())
                .unwrap();
        assert_eq!(
            case["material"]["restitution"].as_float(),
            r.params["material.restitution"].as_f64()
        );
        assert_eq!(case["dem"]["dt"].as_float(), r.params["dem.dt"].as_f64());
    }
    // manifest.csv: a header and one row per run, the same statuses.
    let csv = std::fs::read_to_string(out.join("manifest.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 7);
    assert!(lines[0].starts_with(
        "id,status,attempts,exit_code,wall_s,host,rank,material.restitution,dem.dt,final.stress"
    ));
    for (l, r) in lines[1..].iter().zip(&m.runs) {
        assert!(
            l.starts_with(&format!("{},{},1,", r.id, r.status.as_str())),
            "{l}"
        );
    }
    assert!(lines[3].contains("must be in (0, 1]"));
    // summary.csv has every result column; the plot is a PNG.
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary.lines().next().unwrap().contains("final.rms_speed"));
    assert_eq!(summary.lines().count(), 7);
    let png = std::fs::read(out.join("sweep.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 5000, "{} bytes", png.len());

    // Without --resume an existing sweep directory is refused; with it, nothing is left to run.
    let again = grit()
        .args(["sweep", "--quiet", "--out"])
        .arg(&out)
        .arg(cases().join("restitution.toml"))
        .output()
        .unwrap();
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("add --resume"));
}

#[test]
fn dry_run_lists_a_grid_and_typos_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let base = cases().join("two_grains.toml");
    let grid = d.path().join("grid.toml");
    std::fs::write(
        &grid,
        format!(
            "[sweep]\nname = \"g\"\nbase = \"{}\"\n[[axes]]\nkey = \"material.friction\"\nrange = {{ from = 0.1, to = 0.5, steps = 3 }}\n[[axes]]\nkey = \"dem.dt\"\nlog_range = {{ from = 1e-9, to = 1e-8, steps = 2 }}\n",
            base.display()
        ),
    )
    .unwrap();
    let out = ok(grit()
        .args(["sweep", "--dry-run"])
        .arg(&grid)
        .output()
        .unwrap());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("6 runs"), "{text}");
    assert!(
        text.contains("run-0005  material.friction = 0.5, dem.dt = 1e-8"),
        "{text}"
    );
    std::fs::write(
        &grid,
        format!(
            "[sweep]\nname = \"g\"\nbase = \"{}\"\n[[axes]]\nkey = \"material.fricton\"\nvalues = [0.1]\n",
            base.display()
        ),
    )
    .unwrap();
    let out = grit()
        .args(["sweep", "--dry-run"])
        .arg(&grid)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("axes[0].key = \"material.fricton\": not a key of the case format"),
        "{err}"
    );
}

fn wait_for(out: &Path, what: impl Fn(&Manifest) -> bool, limit: Duration) -> Manifest {
    let t0 = Instant::now();
    loop {
        // The manifest is replaced atomically: any read is a whole manifest.
        if let Ok(m) = Manifest::load(out) {
            if what(&m) {
                return m;
            }
        }
        assert!(
            t0.elapsed() < limit,
            "timed out waiting on {}",
            out.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Processes whose command line mentions `needle`.
fn processes_with(needle: &str) -> Vec<String> {
    let mut found = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        if let Ok(cmd) = std::fs::read(e.path().join("cmdline")) {
            let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
            if cmd.contains(needle) {
                found.push(cmd);
            }
        }
    }
    found
}

fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

#[test]
fn sigkill_mid_sweep_then_resume_finishes_with_the_right_manifest() {
    let d = tempfile::tempdir().unwrap();
    // About 0.2-0.5 s a run on a loaded machine, one at a time.
    let sweep = long_sweep(d.path(), 400_000);
    let out = d.path().join("sw");
    let mut child = grit()
        .args(["sweep", "--jobs", "1", "--quiet", "--out"])
        .arg(&out)
        .arg(&sweep)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    // Kill while run-0003 (a good one, runs 0.1-0.5 s) is going, after its first checkpoint:
    // 0 and 1 done, 2 failed.
    let before = wait_for(
        &out,
        |m| {
            m.runs[3].status == Status::Running
                && grit::run::checkpoint::path(&out.join(&m.runs[3].dir)).exists()
        },
        Duration::from_secs(120),
    );
    child.kill().unwrap(); // SIGKILL: no handler, no last manifest write.
    child.wait().unwrap();
    eprintln!("killed after {:.2} s", t0.elapsed().as_secs_f64());
    let killed = Manifest::load(&out).unwrap();
    eprintln!("manifest at the kill: {}", killed.tally());
    assert!(killed.count(Status::Done) >= 2);
    // One run was going (or had just finished, if the kill fell between two runs).
    assert!(killed.count(Status::Running) <= 1, "{}", killed.tally());
    assert!(killed.count(Status::Pending) >= 1, "{}", killed.tally());
    assert!(killed.count(Status::Done) >= before.count(Status::Done));
    // The run that was going died with the sweep (PR_SET_PDEATHSIG), so nothing writes into
    // a directory that --resume will redo: after longer than a run takes, its summary.json
    // still says "running" (an orphan would have finished it as "done") and no process of
    // the sweep is left.
    std::thread::sleep(Duration::from_millis(1500));
    let needle = out.join("runs").display().to_string();
    assert!(
        processes_with(&needle).is_empty(),
        "orphaned runs: {:?}",
        processes_with(&needle)
    );
    for r in killed.runs.iter().filter(|r| r.status == Status::Running) {
        let s = std::fs::read_to_string(out.join(&r.dir).join("summary.json")).unwrap_or_default();
        assert!(
            !s.contains("\"status\": \"done\""),
            "{} finished after the kill",
            r.id
        );
        assert!(!out.join(&r.dir).join("exit.txt").exists());
    }
    // Cut-off runs that had reached a checkpoint go on from it.
    let checkpointed: Vec<usize> = killed
        .runs
        .iter()
        .filter(|r| r.status == Status::Running)
        .filter(|r| grit::run::checkpoint::path(&out.join(&r.dir)).exists())
        .map(|r| r.index)
        .collect();
    assert!(!checkpointed.is_empty(), "{}", killed.tally());
    let done_before: Vec<(usize, SystemTime)> = killed
        .runs
        .iter()
        .filter(|r| r.status == Status::Done)
        .map(|r| (r.index, mtime(&out.join(&r.dir).join("summary.json"))))
        .collect();

    ok(grit()
        .args(["sweep", "--jobs", "2", "--quiet", "--resume", "--out"])
        .arg(&out)
        .arg(&sweep)
        .output()
        .unwrap());
    let m = Manifest::load(&out).unwrap();
    check_final(&m);
    for (r, k) in m.runs.iter().zip(&killed.runs) {
        match k.status {
            // Skipped: not rerun, its outputs untouched.
            Status::Done => assert_eq!(r.attempts, 1, "{}", r.id),
            // Cut off, failed or never started: run (again) once.
            _ => assert_eq!(
                r.attempts,
                k.attempts + 1,
                "{} was {}",
                r.id,
                k.status.as_str()
            ),
        }
    }
    for &i in &checkpointed {
        let log = std::fs::read_to_string(out.join(&m.runs[i].dir).join("run.log")).unwrap();
        assert!(log.contains("grit: resumed at"), "{log}");
    }
    for (i, t) in done_before {
        assert_eq!(mtime(&out.join(&m.runs[i].dir).join("summary.json")), t);
    }

    // The same results as an uninterrupted sweep: the runs are deterministic.
    let clean = d.path().join("clean");
    ok(grit()
        .args(["sweep", "--jobs", "2", "--quiet", "--out"])
        .arg(&clean)
        .arg(&sweep)
        .output()
        .unwrap());
    let c = Manifest::load(&clean).unwrap();
    for (a, b) in m.runs.iter().zip(&c.runs) {
        assert_eq!(a.status, b.status);
        let strip = |r: &grit::sweep::RunRecord| {
            let mut x = r.results.clone();
            x.retain(|k, _| {
                !(k.ends_with("wall_clock_s") || k.ends_with("cpu_s"))
                    && k != "seconds_per_particle_step"
            });
            x
        };
        assert_eq!(strip(a), strip(b), "{}", a.id);
    }
}

#[test]
fn sigterm_marks_the_running_run_interrupted_and_resume_reruns_it() {
    let d = tempfile::tempdir().unwrap();
    let sweep = long_sweep(d.path(), 400_000);
    let out = d.path().join("sw");
    let child = grit()
        .args(["sweep", "--jobs", "1", "--quiet", "--out"])
        .arg(&out)
        .arg(&sweep)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(
        &out,
        |m| m.runs[3].status == Status::Running,
        Duration::from_secs(120),
    );
    // SAFETY: plain kill(2) on our own child.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGTERM);
    }
    let res = child.wait_with_output().unwrap();
    assert!(!res.status.success());
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(
        err.contains("sweep interrupted") && err.contains("--resume"),
        "{err}"
    );
    let m = Manifest::load(&out).unwrap();
    assert_eq!(m.count(Status::Interrupted), 1, "{}", m.tally());
    assert_eq!(m.count(Status::Running), 0, "{}", m.tally());
    let r = m
        .runs
        .iter()
        .find(|r| r.status == Status::Interrupted)
        .unwrap();
    let exit = std::fs::read_to_string(out.join(&r.dir).join("exit.txt")).unwrap();
    assert!(exit.contains("killed_by=interrupt"), "{exit}");
    let idx = r.index;
    assert_eq!(idx, 3);

    ok(grit()
        .args(["sweep", "--jobs", "2", "--quiet", "--resume", "--out"])
        .arg(&out)
        .arg(&sweep)
        .output()
        .unwrap());
    let m = Manifest::load(&out).unwrap();
    check_final(&m);
    assert_eq!(m.runs[idx].attempts, 2);
}

#[test]
fn resume_with_another_sweep_file_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("sw");
    ok(grit()
        .args(["sweep", "--quiet", "--out"])
        .arg(&out)
        .arg(cases().join("restitution.toml"))
        .output()
        .unwrap());
    let refused = |sweep: &Path| {
        let res = grit()
            .args(["sweep", "--quiet", "--resume", "--out"])
            .arg(&out)
            .arg(sweep)
            .output()
            .unwrap();
        assert!(!res.status.success());
        String::from_utf8_lossy(&res.stderr).into_owned()
    };
    // Same parameters, but every run changed by [set]: not the same runs.
    let other = long_sweep(d.path(), 100);
    let err = refused(&other);
    assert!(
        err.contains("written for a different sweep (run-0000: the resolved case differs"),
        "{err}"
    );
    // Another value on an axis.
    let text = std::fs::read_to_string(cases().join("restitution.toml"))
        .unwrap()
        .replace(
            "base = \"two_grains.toml\"",
            &format!("base = \"{}\"", cases().join("two_grains.toml").display()),
        )
        .replace("0.9]", "0.95]");
    std::fs::write(&other, text).unwrap();
    let err = refused(&other);
    assert!(
        err.contains("written for a different sweep (run-0005 has other parameters)"),
        "{err}"
    );
    // The same sweep file moved elsewhere is the same sweep: only the two failed runs rerun.
    let text = std::fs::read_to_string(&other)
        .unwrap()
        .replace("0.95]", "0.9]");
    std::fs::write(&other, text).unwrap();
    let res = ok(grit()
        .args(["sweep", "--resume", "--out"])
        .arg(&out)
        .arg(&other)
        .output()
        .unwrap());
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(err.contains("(4 done before, 2 to run)"), "{err}");
}

#[test]
fn slurm_array_script_runs_task_by_task_and_collect_builds_the_manifest() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("sw");
    ok(grit()
        .args(["sweep", "--slurm", "--jobs", "3", "--out"])
        .arg(&out)
        .arg(cases().join("restitution.toml"))
        .output()
        .unwrap());
    let script_path = out.join("sweep.slurm");
    let script = std::fs::read_to_string(&script_path).unwrap();
    assert!(script.starts_with("#!/bin/bash\n"));
    assert!(script.contains("#SBATCH --array=0-5%3\n"), "{script}");
    assert!(script.contains("#SBATCH --cpus-per-task=1\n"));
    assert!(script.contains(" run \"$DIR/case.toml\" --out \"$DIR\""));
    let m = Manifest::load(&out).unwrap();
    assert_eq!(m.count(Status::Pending), 6);
    for r in &m.runs {
        assert!(out.join(&r.dir).join("case.toml").exists());
    }

    // Slurm runs each array task with SLURM_ARRAY_TASK_ID set; do the same for tasks 0-3.
    let task = |i: usize| {
        let st = Command::new("bash")
            .arg(&script_path)
            .env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env("SLURM_CPUS_PER_TASK", "1")
            .status()
            .unwrap();
        assert_eq!(st.success(), i != 2 && i != 4, "task {i}: {st}");
    };
    for i in 0..4 {
        task(i);
    }
    let collect = || {
        ok(grit()
            .args(["sweep", "--collect", "--out"])
            .arg(&out)
            .output()
            .unwrap());
        Manifest::load(&out).unwrap()
    };
    let m = collect();
    assert_eq!(m.count(Status::Done), 3, "{}", m.tally());
    assert_eq!(m.count(Status::Failed), 1, "{}", m.tally());
    assert_eq!(m.count(Status::Pending), 2, "{}", m.tally());
    assert!(
        m.runs[2].reason.contains("must be in (0, 1]"),
        "{}",
        m.runs[2].reason
    );
    assert!(m.runs[0].host.is_some() && m.runs[0].wall_s.is_some());

    // Resubmit what is not done: the failed run and the two never run.
    ok(grit()
        .args(["sweep", "--slurm", "--resume", "--out"])
        .arg(&out)
        .arg(cases().join("restitution.toml"))
        .output()
        .unwrap());
    let script = std::fs::read_to_string(&script_path).unwrap();
    assert!(script.contains("#SBATCH --array=2,4-5\n"), "{script}");
    for i in [2, 4, 5] {
        task(i);
    }
    let m = collect();
    check_final(&m);
    assert_eq!(m.runs[2].attempts, 2);
    assert_eq!(m.runs[0].attempts, 1);
    assert!(out.join("summary.csv").exists() && out.join("sweep.png").exists());
}

#[cfg(not(feature = "mpi"))]
#[test]
fn under_mpirun_without_the_mpi_feature_the_sweep_refuses() {
    let res = Command::new(env!("CARGO_BIN_EXE_grit"))
        .args(["sweep", "--quiet", "--out"])
        .arg(tempfile::tempdir().unwrap().path())
        .arg(cases().join("restitution.toml"))
        .env("OMPI_COMM_WORLD_SIZE", "2")
        .output()
        .unwrap();
    assert!(!res.status.success());
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(
        err.contains("built without MPI") && err.contains("--features mpi"),
        "{err}"
    );
}

#[test]
fn a_run_past_its_timeout_is_killed_and_recorded_failed() {
    let d = tempfile::tempdir().unwrap();
    let sweep = d.path().join("t.toml");
    std::fs::write(
        &sweep,
        format!(
            "[sweep]\nname = \"t\"\nbase = \"{}\"\n[[axes]]\nkey = \"stages[0].steps\"\nvalues = [1000, 1000000000]\n",
            cases().join("two_grains.toml").display()
        ),
    )
    .unwrap();
    let out = d.path().join("sw");
    let t0 = Instant::now();
    ok(grit()
        .args([
            "sweep",
            "--quiet",
            "--jobs",
            "2",
            "--run-timeout",
            "1",
            "--out",
        ])
        .arg(&out)
        .arg(&sweep)
        .output()
        .unwrap());
    assert!(t0.elapsed() < Duration::from_secs(30));
    let m = Manifest::load(&out).unwrap();
    assert_eq!(m.runs[0].status, Status::Done);
    assert_eq!(m.runs[1].status, Status::Failed);
    assert!(
        m.runs[1].reason.starts_with("timed out: killed after 1 s"),
        "{}",
        m.runs[1].reason
    );
    // --collect reads the same from the run directories.
    ok(grit()
        .args(["sweep", "--collect", "--out"])
        .arg(&out)
        .output()
        .unwrap());
    let c = Manifest::load(&out).unwrap();
    assert_eq!(c.runs[1].status, Status::Failed);
    assert_eq!(c.runs[1].reason, m.runs[1].reason);
    assert_eq!(c.runs[0].results, m.runs[0].results);
}

#[test]
fn a_run_stopped_by_its_stage_guard_is_recorded_with_the_summary_reason_and_partial_results() {
    // The 300-grain servo sample with a consolidation guard far too short for 1 MPa: the run
    // generates, then fails in the solver loop; summary.json carries the reason.
    let d = tempfile::tempdir().unwrap();
    let sweep = d.path().join("guard.toml");
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/good/servo.toml");
    std::fs::write(
        &sweep,
        format!(
            "[sweep]\nname = \"guard\"\nbase = \"{}\"\n[[axes]]\nkey = \"stages[1].max_steps\"\nvalues = [50]\n",
            base.display()
        ),
    )
    .unwrap();
    let out = d.path().join("sw");
    ok(grit()
        .args(["sweep", "--quiet", "--out"])
        .arg(&out)
        .arg(&sweep)
        .output()
        .unwrap());
    let m = Manifest::load(&out).unwrap();
    let r = &m.runs[0];
    assert_eq!(r.status, Status::Failed);
    assert!(
        r.reason.starts_with("failed: ") && r.reason.contains("max_steps guard"),
        "{}",
        r.reason
    );
    assert_ne!(r.exit_code, Some(0));
    // What ran before the failure is kept: the generated sample's numbers.
    assert_eq!(r.results["generate.particles"], 300.0, "{:?}", r.results);
    assert!(r.results["generate.porosity"] > 0.3 && r.results["generate.porosity"] < 0.9);
}
