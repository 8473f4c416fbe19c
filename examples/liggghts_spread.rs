//! Seed spread of the `grit validate liggghts` sample statistics: runs the sample with native
//! seeds 1..=N and LIGGGHTS seeds 1..=M and prints each statistic per run, with the mean and
//! standard deviation of each backend, so the tolerance (3 x the native seed-to-seed spread)
//! can be judged against more than two seeds.
//! `cargo run --release --features liggghts --example liggghts_spread -- ci|full N M [DIR]`
use grit::case::DemEngine;
use grit::run::{run, RunOptions};
use grit::validate::liggghts::{sample_case, SampleSize};
use std::path::PathBuf;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let size = match args.first().map(|s| s.as_str()) {
        Some("full") => SampleSize::Full,
        _ => SampleSize::Ci,
    };
    let n: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(4);
    let m: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2);
    let dir = PathBuf::from(
        args.get(3)
            .cloned()
            .unwrap_or_else(|| "runs/liggghts-spread".into()),
    );
    let mut jobs: Vec<(DemEngine, u64)> = (1..=n).map(|s| (DemEngine::Native, s)).collect();
    jobs.extend((1..=m).map(|s| (DemEngine::Liggghts, s)));
    // two at a time: the machine's two cores
    let mut results = Vec::new();
    for pair in jobs.chunks(2) {
        let handles: Vec<_> = pair
            .iter()
            .cloned()
            .map(|(backend, seed)| {
                let dir = dir.clone();
                std::thread::spawn(move || {
                    let case = sample_case(size.scale(), seed, backend);
                    let out = dir.join(format!("{backend}-seed{seed}"));
                    let opts = RunOptions {
                        out,
                        threads: 1,
                        progress: false,
                        quiet: true,
                    };
                    (backend, seed, run(&case, "liggghts_spread", &opts))
                })
            })
            .collect();
        for h in handles {
            results.push(h.join().expect("run thread"));
        }
    }
    println!(
        "{:<10} {:>4} {:>11} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "backend",
        "seed",
        "cons steps",
        "por cons",
        "Z cons",
        "N_b cem",
        "N_b perf",
        "N_c perf",
        "Z perf"
    );
    let mut per: std::collections::BTreeMap<String, Vec<[f64; 6]>> = Default::default();
    for (backend, seed, r) in &results {
        match r {
            Ok(s) => {
                let st = |n: &str| s.stages.iter().find(|x| x.stage == n).cloned().unwrap();
                let (c, ce, p) = (st("consolidate"), st("cement"), st("perforate"));
                let mean =
                    |x: &grit::run::StageSummary, k: u64| 2.0 * k as f64 / x.particles as f64;
                let row = [
                    c.porosity,
                    c.coordination_number,
                    mean(&ce, ce.bonds),
                    mean(&p, p.bonds),
                    mean(&p, p.contacts),
                    p.coordination_number,
                ];
                println!(
                    "{backend:<10} {seed:>4} {:>11} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4}",
                    c.steps, row[0], row[1], row[2], row[3], row[4], row[5]
                );
                per.entry(backend.to_string()).or_default().push(row);
            }
            Err(e) => println!("{backend:<10} {seed:>4} failed: {e}"),
        }
    }
    for (backend, rows) in per {
        let k = rows.len() as f64;
        let mean: Vec<f64> = (0..6)
            .map(|j| rows.iter().map(|r| r[j]).sum::<f64>() / k)
            .collect();
        let sd: Vec<f64> = (0..6)
            .map(|j| {
                (rows.iter().map(|r| (r[j] - mean[j]).powi(2)).sum::<f64>() / (k - 1.0).max(1.0))
                    .sqrt()
            })
            .collect();
        println!(
            "{backend:<10} mean {:>16.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4}",
            mean[0], mean[1], mean[2], mean[3], mean[4], mean[5]
        );
        println!(
            "{backend:<10} sd   {:>16.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4}",
            sd[0], sd[1], sd[2], sd[3], sd[4], sd[5]
        );
    }
}
