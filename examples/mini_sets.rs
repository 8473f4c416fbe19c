//! The mini Set I and Set II cases from one prepared sample: the dry stages of
//! cases/mini/{water,heavy-oil,light-oil}.toml are identical (checked), so the perforated sample
//! is prepared once, each fluid's produce stage runs on a copy (the same loop as `grit run`,
//! which is deterministic), and then the coupling bench (N = 1, 10, 50, 100) on mini water.
//! Usage: cargo run --release --example mini_sets [-- OUT_DIR [CASE...]]
//! GRIT_DURATION=s overrides the produce stages' duration; GRIT_NO_BENCH=1 skips the sweep.
use grit::bench::coupling::{produce_from, sweep, Options};
use grit::case::{Case, Stage};
use grit::run::production::prepare;
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out = PathBuf::from(args.get(1).cloned().unwrap_or("runs/mini-sets".into()));
    let files: Vec<String> = if args.len() > 2 {
        args[2..].to_vec()
    } else {
        ["water", "heavy-oil", "light-oil"]
            .iter()
            .map(|n| format!("cases/mini/{n}.toml"))
            .collect()
    };
    let mut cases: Vec<Case> = files
        .iter()
        .map(|f| Case::load(f.as_ref()).unwrap())
        .collect();
    if let Ok(d) = std::env::var("GRIT_DURATION") {
        let d: f64 = d.parse().expect("GRIT_DURATION in seconds");
        for c in &mut cases {
            for s in &mut c.stages {
                if let Stage::Produce(p) = s {
                    p.duration = Some(d);
                    p.steps = None;
                }
            }
        }
    }
    let dry = |c: &Case| {
        let s: Vec<&Stage> = c
            .stages
            .iter()
            .filter(|s| !matches!(s, Stage::Produce(_)))
            .collect();
        serde_json::to_string(&(
            s,
            &c.particles,
            &c.material,
            &c.container,
            &c.dem,
            &c.penetrometer,
            c.case.seed,
        ))
        .unwrap()
    };
    for c in &cases[1..] {
        assert_eq!(
            dry(c),
            dry(&cases[0]),
            "{}: dry stages differ from {}",
            c.case.name,
            cases[0].case.name
        );
    }
    let t0 = Instant::now();
    let opts = grit::run::RunOptions {
        out: out.join("prepare"),
        threads: 0,
        progress: false,
        quiet: true,
    };
    let prepared = prepare(&cases[0], &files[0], &opts).unwrap();
    let prep_s = t0.elapsed().as_secs_f64();
    eprintln!(
        "prepared in {prep_s:.1} s: {} particles",
        prepared.dem.particles.len()
    );
    let mut results = Vec::new();
    for c in &cases {
        let r = produce_from(c, &prepared).unwrap();
        let s = &r.sand;
        println!(
            "{}: {} steps in {:.1} s: produced {} ({:.4} mg), deleted {} ({:.4} mg), ever {}; per class {:?}; jet {:.3e} m/s, Courant max {:.2e}",
            r.case, r.steps, r.wall_s, s.produced, s.produced_mass * 1e6, s.deleted, s.deleted_mass * 1e6,
            s.ever_produced, s.class_count, r.last.jet_velocity, r.max_courant
        );
        results.push(r);
    }
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(
        out.join("mini_sets.json"),
        serde_json::to_string_pretty(&results).unwrap(),
    )
    .unwrap();
    if cases[0].case.name == "mini-water" && std::env::var("GRIT_NO_BENCH").is_err() {
        let o = Options {
            out: out.clone(),
            ..Default::default()
        };
        let rep = sweep(&o, &cases[0], &prepared, prep_s).unwrap();
        println!("{rep}");
    }
}
