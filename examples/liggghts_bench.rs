//! Native vs LIGGGHTS on the same sample, seconds per particle-step side by side: the
//! cemented mini sample of `grit bench dem` (`bench::dem::cemented_mini`, or the
//! `grit validate liggghts` CI sample through its cement stage), timed on the native kernel
//! (`bench::dem::measure`, 1 and 2 threads) and on Debian's LIGGGHTS with liggghts-ext
//! (`liggghts::bench`, 1 and 2 MPI ranks), the same state, contact law and walls.
//! `cargo run --release --features liggghts --example liggghts_bench -- [mini|ci] [STEPS]`
use grit::bench::dem::{cemented_mini, measure};
use grit::case::Stage;
use grit::liggghts::bench::{liggghts_seconds_per_particle_step, BenchSample};
use grit::run::{prepare, RunOptions};
use grit::validate::liggghts::{sample_case, SampleSize};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let which = args.first().cloned().unwrap_or_else(|| "mini".into());
    let steps: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let t0 = Instant::now();
    let (case, dem) = if which == "ci" {
        let case = sample_case(SampleSize::Ci.scale(), 1, grit::case::DemEngine::Native);
        let upto = case
            .stages
            .iter()
            .position(|s| matches!(s, Stage::Cement { .. }))
            .unwrap()
            + 1;
        let dir = tempfile::tempdir()?;
        let opts = RunOptions {
            out: dir.path().to_path_buf(),
            threads: 0,
            progress: false,
            quiet: true,
        };
        let (_, dem) = prepare(&case, "ci sample", &opts, upto)?;
        (case, dem)
    } else {
        cemented_mini()?
    };
    println!(
        "sample '{which}': {} particles, prepared in {:.1} s",
        dem.particles.len(),
        t0.elapsed().as_secs_f64()
    );
    let dir = std::env::temp_dir().join("grit-liggghts-bench");
    println!(
        "{:>6} {:>16} {:>18} {:>8} {:>8}",
        "cores", "native s/p-step", "LIGGGHTS s/p-step", "ratio", "N_b"
    );
    for k in [1usize, 2] {
        let nat = measure(&which, &mut dem.clone(), k, steps);
        let sample = BenchSample::from_native(&case, &dem, true);
        let lig =
            liggghts_seconds_per_particle_step(&sample, steps, k, &dir.join(format!("np{k}")))?;
        println!(
            "{k:>6} {:>16.3e} {:>18.3e} {:>8.2} {:>8.2}",
            nat.seconds_per_particle_step,
            lig.seconds_per_particle_step,
            lig.seconds_per_particle_step / nat.seconds_per_particle_step,
            nat.bonds_per_particle
        );
    }
    Ok(())
}
