//! The sleeping set (src/dem/sleep.rs) in the DEM alone, on a snapshot of a prepared sample
//! (no fluid, walls as the snapshot left them): CPU seconds (getrusage, one thread) and the
//! largest position difference against the same steps without sleeping, per threshold speed.
//! Usage: cargo run --release --example sleep_dem -- SNAPSHOT STEPS DT V_S...
//! (e.g. runs/mini-water.after0.003s.<hash>.snap 5000 1e-8 1e-5 1e-4 1e-3 1e-2, the sample that
//! `grit bench skips --sample runs/mini-water.snap --warmup 3e-3` leaves)
use grit::bench::coupled::on_one_thread;
use grit::cpu::process_seconds as cpu_seconds;
use grit::dem::sleep::SleepParams;
use grit::dem::{snapshot, NativeDem};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() < 5 {
        eprintln!("usage: sleep_dem SNAPSHOT STEPS DT V_S...");
        std::process::exit(2);
    }
    let num = |s: &str| s.parse::<f64>().expect("a number");
    let (steps, dt) = (num(&a[2]) as u64, num(&a[3]));
    let speeds: Vec<f64> = a[4..].iter().map(|s| num(s)).collect();
    // The case defaults of K and the balance.
    let d = grit::case::DemSettings {
        sleep: true,
        ..Default::default()
    }
    .sleep_params()
    .expect("sleep on");
    let res = on_one_thread(|| {
        let sample = snapshot::load(std::path::Path::new(&a[1]))?;
        let run = |v_s: Option<f64>| -> grit::error::Result<(NativeDem, f64)> {
            let mut dem = sample.clone();
            dem.dt = dt;
            dem.set_sleep(v_s.map(|speed| SleepParams { speed, ..d }));
            let t0 = cpu_seconds();
            dem.advance(steps)?;
            Ok((dem, cpu_seconds() - t0))
        };
        let (reference, cpu0) = run(None)?;
        println!(
            "{steps} DEM steps of {} grains, dt {dt:e} s, K = {}, balance {:e}",
            sample.particles.len(),
            d.steps,
            d.balance
        );
        println!("off: {cpu0:.3} s CPU");
        for &v in &speeds {
            let (dem, cpu) = run(Some(v))?;
            let s = dem.sleep.stats;
            let mut worst = 0.0f64;
            for (i, &id) in dem.particles.id.iter().enumerate() {
                let j = reference
                    .particles
                    .id
                    .iter()
                    .position(|&q| q == id)
                    .expect("same ids");
                let (p, q) = (dem.particles.x[i], reference.particles.x[j]);
                worst = worst.max(
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt(),
                );
            }
            println!(
                "v_s = {v:e} m/s: {cpu:.3} s CPU ({:+.1} %), asleep {:.3} of particle-steps, pairs skipped {:.3}, largest position difference {worst:.3e} m",
                100.0 * (cpu - cpu0) / cpu0,
                s.asleep_steps as f64 / s.particle_steps.max(1) as f64,
                s.pairs_skipped as f64 / s.pair_evaluations.max(1) as f64
            );
        }
        Ok(())
    });
    if let Err(e) = res {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
