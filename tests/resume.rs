//! Checkpoint and restart (`grit run --resume DIR`): a run killed with SIGKILL twice (once in
//! the servo consolidation, once during the perforation; or twice in the produce stage) and
//! resumed each time writes output bit-identical to an uninterrupted run of the same case:
//! rings.csv, the particle and contact histories, sand.csv, coupling.csv, every VTK file
//! (particles and fluid), the ParaView collections and summary.json but for its wall-clock
//! fields. The reference is the uninterrupted run itself (an independent execution of the
//! same deterministic kernel).
use grit::run::checkpoint;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn case_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/cases/good")
        .join(name)
}

fn grit(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_grit"));
    c.args(args)
        .arg("--quiet")
        .arg("--threads")
        .arg("1")
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    c
}

/// Kill `child` with SIGKILL as soon as its checkpoint stands in stage `stage`, step > `step`.
fn kill_in(mut child: Child, dir: &Path, stage: usize, step: u64) {
    let t0 = Instant::now();
    loop {
        if let Ok(c) = checkpoint::load(dir) {
            if c.cursor.stage == stage && c.cursor.step > step {
                child.kill().unwrap(); // SIGKILL on Unix
                child.wait().unwrap();
                return;
            }
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "the run ended ({status}) before a checkpoint in stage {stage} after step {step}"
            );
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no checkpoint came"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Every output file of a run directory, summary.json without its wall-clock fields (the end
/// state, sample.bin, left out: it holds the run's wall-clock time).
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .chain(std::fs::read_dir(dir.join("vtk")).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && !p.ends_with(checkpoint::SAMPLE))
        .collect();
    files.sort();
    files
        .iter()
        .map(|p| {
            let name = p.strip_prefix(dir).unwrap().display().to_string();
            let mut bytes = std::fs::read(p).unwrap();
            if name == "summary.json" {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                strip_wall_clock(&mut v);
                bytes = serde_json::to_vec_pretty(&v).unwrap();
            }
            (name, bytes)
        })
        .collect()
}

/// Remove the wall-clock fields (seconds `*_s`, time shares `share_*` and the produce stage's
/// note of them, seconds per particle-step) from a summary at every depth.
fn strip_wall_clock(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|k, _| {
                !(k.ends_with("_s")
                    || k.ends_with("_s_estimate")
                    || k.starts_with("share_")
                    || k == "seconds_per_particle_step")
            });
            m.values_mut().for_each(strip_wall_clock);
        }
        serde_json::Value::Array(a) => {
            a.retain(|x| !x.as_str().is_some_and(|s| s.starts_with("time shares:")));
            a.iter_mut().for_each(strip_wall_clock)
        }
        _ => {}
    }
}

/// The outputs of `whole` and `cut` are the same files with the same bytes.
fn assert_same_outputs(whole: &Path, cut: &Path) -> Vec<String> {
    let (a, b) = (outputs(whole), outputs(cut));
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>(),
        "the same files"
    );
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name} differs after kill and resume");
    }
    a.into_iter().map(|f| f.0).collect()
}

#[test]
fn killed_twice_and_resumed_gives_bit_identical_output() {
    let case = || case_file("resume.toml");
    let tmp = tempfile::tempdir().unwrap();
    let (whole, cut) = (tmp.path().join("whole"), tmp.path().join("cut"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let ok = grit(&["run", &s(&case()), "--out", &s(&whole)])
        .status()
        .unwrap();
    assert!(ok.success());
    assert!(
        !checkpoint::path(&whole).exists(),
        "a finished run keeps no checkpoint"
    );
    assert!(
        whole.join(checkpoint::SAMPLE).exists(),
        "a finished run keeps its end state"
    );

    // Stage 1 is the consolidation (servo wall), stage 3 the perforation (penetrometer).
    let first = grit(&["run", &s(&case()), "--out", &s(&cut)])
        .spawn()
        .unwrap();
    kill_in(first, &cut, 1, 4000);
    // Killed: the ParaView collections are whole, and every file they list is there.
    for pvd in ["particles.pvd", "walls.pvd"] {
        let text = std::fs::read_to_string(cut.join(pvd)).unwrap();
        assert!(
            text.ends_with("</Collection>\n</VTKFile>\n"),
            "{pvd}: {text}"
        );
        for file in text.split(" file=\"").skip(1) {
            let file = &file[..file.find('"').unwrap()];
            assert!(cut.join(file).is_file(), "{pvd} lists {file}, not there");
        }
    }
    let second = grit(&["run", "--resume", &s(&cut)]).spawn().unwrap();
    kill_in(second, &cut, 3, 2000);
    let c = checkpoint::load(&cut).unwrap();
    assert!(matches!(
        c.cursor.control,
        checkpoint::ControlState::Perforate(_)
    ));
    let ok = grit(&["run", "--resume", &s(&cut)]).status().unwrap();
    assert!(ok.success());

    let files = assert_same_outputs(&whole, &cut);
    assert!(files.iter().any(|f| f == "particle_history.csv"));
    // The collections too: those of the killed and resumed run list the same files at the
    // same times, once each (tests/paraview.rs checks one against the VTK files).
    assert!(files.iter().any(|f| f == "particles.pvd") && files.iter().any(|f| f == "walls.pvd"));
}

#[test]
fn killed_twice_in_production_and_resumed_gives_bit_identical_output() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = killed_twice_in_production(&case_file("resume-produce.toml"), tmp.path());
    // The run the comparison is about: the adaptive rule picked N, the viscous force was
    // dropped after its window, the servo moved the wall ...
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(whole.join("summary.json")).unwrap()).unwrap();
    assert!(
        v["production"]["adaptive"]["coupling_steps"]
            .as_u64()
            .unwrap()
            > 10
    );
    assert_eq!(v["skips"]["viscous_force"]["skipped"], true);
    assert!(v["production"]["max_wall_shift"].as_f64().unwrap() > 0.0);
    // ... and the fluid domain followed it (a resumed run puts its mesh where it was).
    assert_eq!(v["production"]["mesh_follows_wall"], true);
    assert!(v["production"]["compaction_volume"].as_f64().unwrap() > 0.0);
}

/// The same with `fluid.drag_per_dem_step`: the drag coefficients and fluid velocities the
/// DEM evaluates the drag with travel in its checkpointed state.
#[test]
fn killed_twice_in_production_with_the_drag_per_dem_step_resumes_bit_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(case_file("resume-produce.toml")).unwrap();
    let text = text.replace("[fluid]\n", "[fluid]\ndrag_per_dem_step = true\n");
    assert!(text.contains("drag_per_dem_step = true"));
    let case = tmp.path().join("drag-per-step.toml");
    std::fs::write(&case, text).unwrap();
    killed_twice_in_production(&case, tmp.path());
}

/// Run `case` whole, and again killed with SIGKILL in its produce stage (stage 5) after
/// step 3000 and after step 8000 and resumed each time; every output the same. Returns the
/// whole run's folder.
fn killed_twice_in_production(case: &Path, tmp: &Path) -> PathBuf {
    let (whole, cut) = (tmp.join("whole"), tmp.join("cut"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let ok = grit(&["run", &s(case), "--out", &s(&whole)])
        .status()
        .unwrap();
    assert!(ok.success());

    // Stage 5 is the produce stage (12 000 steps): killed after step 3000 and after 8000.
    let first = grit(&["run", &s(case), "--out", &s(&cut)]).spawn().unwrap();
    kill_in(first, &cut, 5, 3000);
    let c = checkpoint::load(&cut).unwrap();
    assert!(
        c.stage_state.is_some(),
        "a produce checkpoint keeps the stage"
    );
    let second = grit(&["run", "--resume", &s(&cut)]).spawn().unwrap();
    kill_in(second, &cut, 5, 8000);
    // grit report of the cut-off run says where it stands, with the summary.json of its
    // finished stages and, without that file (a run since `--from`), its checkpoint's.
    for hide in [false, true] {
        let (json, aside) = (cut.join("summary.json"), tmp.join("summary.aside"));
        if hide {
            std::fs::rename(&json, &aside).unwrap();
        }
        let report = Command::new(env!("CARGO_BIN_EXE_grit"))
            .args(["report", &s(&cut)])
            .output()
            .unwrap();
        if hide {
            std::fs::rename(&aside, &json).unwrap();
        }
        assert!(report.status.success(), "{report:?}");
        let md = std::fs::read_to_string(cut.join("report/report.md")).unwrap();
        assert!(md.contains("stage 6 (produce) at step 8"), "{md}");
        assert!(cut.join("report/sand.png").is_file());
    }
    std::fs::remove_dir_all(cut.join("report")).unwrap();
    let ok = grit(&["run", "--resume", &s(&cut)]).status().unwrap();
    assert!(ok.success());

    let files = assert_same_outputs(&whole, &cut);
    for f in ["sand.csv", "coupling.csv", "fluid.pvd", "rings_time.csv"] {
        assert!(files.iter().any(|g| g == f), "{f} written");
    }
    whole
}

#[test]
fn resume_without_a_checkpoint_says_why() {
    let tmp = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_grit"))
        .args(["run", "--resume"])
        .arg(tmp.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("no checkpoint in"), "{e}");
}

/// resume-produce.toml without its produce stage and fluid: the sample it prepares, named
/// `name`, on seed `seed`.
fn preparation(dir: &Path, name: &str, seed: i64) -> PathBuf {
    let text = std::fs::read_to_string(case_file("resume-produce.toml")).unwrap();
    let mut v: toml::Value = toml::from_str(&text).unwrap();
    let t = v.as_table_mut().unwrap();
    t.remove("fluid");
    let stages = t["stages"].as_array_mut().unwrap();
    assert_eq!(stages.pop().unwrap()["kind"].as_str(), Some("produce"));
    t["case"]["name"] = name.into();
    t["case"]["seed"] = seed.into();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, toml::to_string(&v).unwrap()).unwrap();
    path
}

/// The rows of a CSV file after its header.
fn rows(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().skip(1).map(str::to_string).collect()
}

/// A case that goes on from another run's sample (`grit run CASE --from DIR`) writes the
/// outputs of its remaining stages bit-identical to those of the whole case run at once; the
/// reference is the whole run.
#[test]
fn a_case_run_from_a_prepared_sample_goes_on_as_the_whole_case() {
    let tmp = tempfile::tempdir().unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let (prep, from, whole) = (
        tmp.path().join("prep"),
        tmp.path().join("from"),
        tmp.path().join("whole"),
    );
    let case = case_file("resume-produce.toml");
    let prep_case = preparation(tmp.path(), "prepared", 3);
    for args in [
        vec!["run".to_string(), s(&prep_case), "--out".into(), s(&prep)],
        vec![
            "run".into(),
            s(&case),
            "--out".into(),
            s(&from),
            "--from".into(),
            s(&prep),
        ],
        vec!["run".into(), s(&case), "--out".into(), s(&whole)],
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert!(grit(&args).status().unwrap().success(), "{args:?}");
    }
    for f in ["sand.csv", "coupling.csv", "rings_time.csv", "fluid.pvd"] {
        assert!(
            std::fs::read(from.join(f)).unwrap() == std::fs::read(whole.join(f)).unwrap(),
            "{f} differs"
        );
    }
    // rings.csv: the produce stage's rows of the whole run.
    let (a, b) = (
        rows(&from.join("rings.csv")),
        rows(&whole.join("rings.csv")),
    );
    assert!(!a.is_empty() && a.iter().all(|r| r.contains("produce")));
    assert_eq!(a, b[b.len() - a.len()..]);
    // Every VTK file of the continued run is the whole run's file of that name.
    let vtk: Vec<_> = std::fs::read_dir(from.join("vtk")).unwrap().collect();
    assert!(vtk.len() > 2);
    for e in vtk {
        let name = e.unwrap().file_name();
        assert!(
            std::fs::read(from.join("vtk").join(&name)).unwrap()
                == std::fs::read(whole.join("vtk").join(&name)).unwrap(),
            "{name:?} differs"
        );
    }
    // The summary: the same stages (the first five copied from the sample) and production.
    let summary = |d: &Path| {
        let mut v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join("summary.json")).unwrap()).unwrap();
        strip_wall_clock(&mut v);
        v
    };
    let (a, b) = (summary(&from), summary(&whole));
    for key in [
        "stages",
        "production",
        "perforation_delta_n_b_percent",
        "skips",
    ] {
        assert_eq!(a[key], b[key], "summary.json: {key}");
    }
    assert_eq!(
        Path::new(a["sample_from"].as_str().unwrap()),
        std::path::absolute(&prep).unwrap()
    );

    // grit report of the continued run: the ring profiles before and after the perforation
    // come from the prepared run's rings.csv, after production from its own; the figures
    // are written.
    let report = Command::new(env!("CARGO_BIN_EXE_grit"))
        .args(["report", &s(&from)])
        .output()
        .unwrap();
    assert!(report.status.success(), "{report:?}");
    let md = std::fs::read_to_string(from.join("report/report.md")).unwrap();
    let ring1 = |dir: &Path, stage: &str, label: &str| -> String {
        let text = std::fs::read_to_string(dir.join("rings.csv")).unwrap();
        let f: Vec<String> = text
            .lines()
            .find(|l| l.contains(&format!(",{stage},{label},1,")))
            .unwrap()
            .split(',')
            .map(str::to_string)
            .collect();
        let porosity: f64 = f[7].parse().unwrap();
        format!("{porosity:.4}")
    };
    let row = md.lines().find(|l| l.starts_with("| 1 |")).unwrap();
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    assert_eq!(cells[3], ring1(&prep, "perforate", "start"), "{row}");
    assert_eq!(
        cells[5],
        ring1(&prep, "perforate", "full_penetration"),
        "{row}"
    );
    assert_eq!(cells[7], ring1(&prep, "perforate", "end"), "{row}");
    assert_eq!(cells[9], ring1(&from, "produce", "end"), "{row}");
    for png in [
        "rings_porosity.png",
        "rings_nb.png",
        "delta_nb.png",
        "sand.png",
    ] {
        assert!(from.join("report").join(png).is_file(), "{png}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_grit"))
        .args(["report", &s(tmp.path())])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && e.contains("no resolved_case.toml"),
        "{e}"
    );

    // A case whose first stages are not the prepared run's, on the same sample (here another
    // seed), is refused in words that name what differs.
    let other = tmp.path().join("other-seed.toml");
    let text = std::fs::read_to_string(&case).unwrap();
    std::fs::write(&other, text.replacen("seed = 3", "seed = 4", 1)).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_grit"))
        .args(["run", &s(&other), "--from", &s(&prep), "--quiet"])
        .arg("--out")
        .arg(tmp.path().join("refused"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("cannot go on from the sample") && e.contains("[case] seed"),
        "{e}"
    );
}
