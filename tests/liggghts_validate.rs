//! `grit validate liggghts` as tests: (a) the two-body histories through LIGGGHTS and through
//! the native kernel agree to 1e-9 (Hertz, JKR, WCM; pair, plane, mesh plane, penetrometer
//! face, edge, tip and apex); (b) the sample of about 2000 grains (`SampleSize::Full`: the
//! CI-sized one is shattered by the perforation, see `SampleSize::Ci`) through settle,
//! consolidate, cement and perforate on both backends, statistics within 3 x the native seed
//! spread, and the LIGGGHTS run's outputs (summary.json, rings.csv, VTK) written like the
//! native ones.
#![cfg(feature = "liggghts")]
use grit::validate::liggghts::{
    sample_report, sample_runs, sample_statistics, two_particle, two_particle_report, SampleSize,
};

#[test]
fn two_body_histories_native_vs_liggghts() {
    let d = tempfile::tempdir().unwrap();
    let results = two_particle(d.path()).unwrap();
    let (report, table) = two_particle_report(&results);
    println!("{table}\n{report}");
    assert_eq!(results.len(), 21 + 4);
    assert!(report.passed(), "{report}");
}

#[test]
fn sample_statistics_within_the_native_seed_spread() {
    let d = tempfile::tempdir().unwrap();
    let (native, lig) = sample_runs(SampleSize::Full, d.path()).unwrap();
    // the LIGGGHTS run wrote what a native run writes
    let out = d.path().join("liggghts-seed1");
    for f in [
        "summary.json",
        "rings.csv",
        "case.toml",
        "liggghts/log.liggghts",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let vtk = std::fs::read_dir(out.join("vtk")).unwrap().count();
    assert!(vtk >= 6, "{vtk} VTK files");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["backend"], "liggghts");
    assert_eq!(summary["status"], "done");
    let stages: Vec<&str> = summary["stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["stage"].as_str().unwrap())
        .collect();
    assert_eq!(
        stages,
        ["generate", "settle", "consolidate", "cement", "perforate"]
    );
    // same initial state on both backends (the sums run in another particle order)
    let (p0, p1) = (
        native[0].summary.stages[0].porosity,
        lig.summary.stages[0].porosity,
    );
    assert!((p0 - p1).abs() < 1e-12, "{p0} vs {p1}");
    let stats = sample_statistics(SampleSize::Full, &native, &lig);
    assert_eq!(stats.len(), 3 * 4 * 2);
    let (report, table) = sample_report(&stats, &native, &lig);
    println!("{table}\n{report}");
    assert!(report.passed(), "{table}");
}
