//! Checkpoint and restart (`grit run --resume DIR`): a run killed with SIGKILL twice (once in
//! the servo consolidation, once during the perforation) and resumed each time writes output
//! bit-identical to an uninterrupted run of the same case: rings.csv, the particle and contact
//! histories, every VTK file, the ParaView collections and summary.json but for its
//! wall-clock fields. The reference is the uninterrupted run itself (an independent execution
//! of the same deterministic kernel).
use grit::run::checkpoint;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn case() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/good/resume.toml")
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

/// Every output file of a run directory, summary.json without its wall-clock fields.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .chain(std::fs::read_dir(dir.join("vtk")).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
        .iter()
        .map(|p| {
            let name = p.strip_prefix(dir).unwrap().display().to_string();
            let mut bytes = std::fs::read(p).unwrap();
            if name == "summary.json" {
                let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                v.as_object_mut()
                    .unwrap()
                    .remove("seconds_per_particle_step");
                for s in v["stages"].as_array_mut().unwrap() {
                    s.as_object_mut().unwrap().remove("wall_clock_s");
                }
                bytes = serde_json::to_vec_pretty(&v).unwrap();
            }
            (name, bytes)
        })
        .collect()
}

#[test]
fn killed_twice_and_resumed_gives_bit_identical_output() {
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

    let (a, b) = (outputs(&whole), outputs(&cut));
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>(),
        "the same files"
    );
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name} differs after kill and resume");
    }
    assert!(a.iter().any(|f| f.0 == "particle_history.csv"));
    // The collections too: those of the killed and resumed run list the same files at the
    // same times, once each (tests/paraview.rs checks one against the VTK files).
    assert!(a.iter().any(|f| f.0 == "particles.pvd") && a.iter().any(|f| f.0 == "walls.pvd"));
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
