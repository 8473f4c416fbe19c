//! Every documented bad-input error: each file in tests/cases/bad carries the message it must
//! produce after `#^`; loading (or building the run from) it must fail with that message and
//! never panic.
use grit::case::Case;
use grit::setup::native_from_case;
use std::path::Path;

fn error_of(path: &Path) -> Option<String> {
    let case = match Case::load(path) {
        Ok(c) => c,
        Err(e) => {
            let msg = e.to_string();
            // A load error starts with the file it is about.
            assert!(msg.starts_with(&path.display().to_string()), "{msg}");
            return Some(msg);
        }
    };
    native_from_case(&case).err().map(|e| e.to_string())
}

#[test]
fn every_bad_case_gives_its_documented_error() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/bad");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let expected = text
            .lines()
            .find_map(|l| l.strip_prefix("#^ "))
            .unwrap_or_else(|| panic!("{} has no #^ line", path.display()));
        let got =
            error_of(&path).unwrap_or_else(|| panic!("{} loaded without error", path.display()));
        assert!(
            got.contains(expected),
            "{}:\n  expected: {expected}\n  got:      {got}",
            path.display()
        );
        n += 1;
    }
    assert!(n >= 10, "only {n} bad cases found");
}

#[test]
fn every_good_and_shipped_case_loads() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for dir in ["tests/cases/good", "cases/mini", "cases/thesis"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                Case::load(&path).unwrap_or_else(|e| panic!("{e}"));
            }
        }
    }
}

#[test]
fn dt_above_a_fifth_of_the_rayleigh_time_draws_a_warning() {
    let mut case = Case::embedded_default();
    case.dem.dt = None;
    case.dem.dt_fraction = 0.3;
    let ts = case.time_step().unwrap();
    assert!(ts
        .warning
        .as_deref()
        .unwrap_or("")
        .contains("Rayleigh time"));
    case.dem.dt_fraction = 0.15;
    assert!(case.time_step().unwrap().warning.is_none());
}
