//! `grit stress`: on the small dry pipeline (tests/cases/good/resume.toml), the perforation at
//! 48 m/s is stable at dt = 0.1 dt_r and blown up at dt = dt_r, where the overlap watchdog
//! fires (an independent sign: the same run at 0.1 dt_r keeps overlaps below 0.1 r); the map
//! and the table are written.
use grit::case::Case;
use grit::stress::{run, StressPlan};
use std::path::Path;

#[test]
fn perforation_at_the_rayleigh_time_is_found_unstable() {
    let case =
        Case::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/good/resume.toml"))
            .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut plan = StressPlan::for_case(&case, dir.path().to_path_buf()).unwrap();
    assert_eq!(case.stages[plan.stage].name(), "perforate");
    plan.dt_fractions = vec![0.1, 1.0];
    plan.penetrometer_speeds = vec![48.0];
    plan.quiet = true;
    let rows = run(&case, "test", &plan).unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0].verdict, "stable", "{:?}", rows[0]);
    assert!(rows[0].max_overlap_ratio < 0.1 && rows[0].steps > 4000);
    assert_eq!(rows[1].verdict, "unstable", "{:?}", rows[1]);
    assert!(rows[1].sign.contains("overlap"), "{}", rows[1].sign);
    assert!(rows[1].max_overlap_ratio > 0.1);
    let csv = std::fs::read_to_string(dir.path().join("stress.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3);
    assert!(dir.path().join("stress.png").metadata().unwrap().len() > 1000);
}

#[test]
fn a_stage_the_case_lacks_is_named_in_the_error() {
    let case =
        Case::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/good/servo.toml"))
            .unwrap();
    let e = StressPlan::stage_named(&case, "produce")
        .unwrap_err()
        .to_string();
    assert!(e.contains("generate, consolidate"), "{e}");
}
