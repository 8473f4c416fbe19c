//! Native vs LIGGGHTS on the same sample, seconds per particle-step side by side: the
//! `grit validate liggghts` sample (ci: ~500, full: ~2000 particles, or the mini case) is
//! settled and consolidated by the native kernel (servo to 1 MPa), cemented, and then both
//! backends run the same cemented state for STEPS steps: native `NativeDem::advance` on 1 and
//! 2 threads, LIGGGHTS (`liggghts::bench`) on 1 and 2 MPI ranks.
//! `cargo run --release --features liggghts --example liggghts_bench -- ci|full|mini [STEPS]`
use grit::case::Case;
use grit::dem::DemBackend;
use grit::liggghts::bench::{liggghts_seconds_per_particle_step, BenchSample};
use grit::liggghts::validate::{sample_case, SampleSize};
use grit::run::setup::native_from_case;
use grit::run::stage::Servo;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let which = args.first().cloned().unwrap_or_else(|| "ci".into());
    let steps: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let case: Case = match which.as_str() {
        "mini" => Case::embedded_default(),
        "full" => sample_case(SampleSize::Full.scale(), 1, "native"),
        _ => sample_case(SampleSize::Ci.scale(), 1, "native"),
    };
    let t0 = Instant::now();
    let (mut dem, _, sample) = native_from_case(&case).expect("case");
    dem.advance(2000).unwrap();
    // consolidate: the native servo law until the stress holds within 5 % for 500 steps
    let servo = Servo {
        target_stress: 1e6,
        max_wall_speed: 0.5,
        gain: 0.5,
        approach_fraction: 0.05,
    };
    let mut held = 0;
    for _ in 0..600_000 {
        let stress = dem.top_force / sample.area;
        dem.walls.top.as_mut().unwrap().v = servo.speed(stress);
        dem.advance_one();
        held = if ((stress - 1e6) / 1e6).abs() < 0.05 && dem.rms_speed() < 0.01 {
            held + 1
        } else {
            0
        };
        if held >= 500 {
            break;
        }
    }
    dem.walls.top.as_mut().unwrap().v = 0.0;
    dem.cement().unwrap();
    dem.advance(1000).unwrap();
    let c = dem.counts();
    let n = dem.particles.len();
    println!(
        "sample '{which}': {n} particles, consolidated and cemented natively in {:.1} s; {:.2} bonds per particle",
        t0.elapsed().as_secs_f64(),
        c.n_b.iter().map(|&b| b as f64).sum::<f64>() / n as f64
    );
    let native = |threads: usize| {
        let mut d = native_from_case(&case).unwrap().0;
        // the same state: particles, walls, contact histories
        d.particles = dem.particles.clone();
        d.walls = dem.walls.clone();
        d.pairs = dem.pairs.clone();
        d.law = dem.law;
        d.wall_law = dem.wall_law;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            d.advance(10).unwrap();
            let t = Instant::now();
            d.advance(steps).unwrap();
            t.elapsed().as_secs_f64() / (steps as f64 * n as f64)
        })
    };
    let dir = std::env::temp_dir().join("grit-liggghts-bench");
    let bench = |ranks: usize| {
        let s = BenchSample::from_native(&case, &dem, true);
        liggghts_seconds_per_particle_step(&s, steps, ranks, &dir.join(format!("np{ranks}")))
            .expect("LIGGGHTS bench")
    };
    println!(
        "{:>8} {:>16} {:>16} {:>10}",
        "cores", "native s/p-step", "LIGGGHTS s/p-step", "ratio"
    );
    for k in [1usize, 2] {
        let nat = native(k);
        let lig = bench(k);
        println!(
            "{k:>8} {nat:>16.3e} {:>16.3e} {:>10.2}",
            lig.seconds_per_particle_step,
            lig.seconds_per_particle_step / nat
        );
    }
}
