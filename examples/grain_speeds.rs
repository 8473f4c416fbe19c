//! The grains' speeds in a run's checkpoint (else its sample): quantiles, the share below
//! the sleeping set's speeds, and by distance from the axis. What a sleeping set
//! (src/dem/sleep.rs) could put to sleep in that scene.
//!
//!     cargo run --release --example grain_speeds -- RUN_DIR
use grit::run::checkpoint;
use std::path::Path;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 2 {
        eprintln!("usage: grain_speeds RUN_DIR");
        std::process::exit(2);
    }
    let dir = Path::new(&a[1]);
    let c = if checkpoint::path(dir).exists() {
        checkpoint::load(dir)
    } else {
        checkpoint::load_sample(dir)
    }
    .unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });
    let p = grit::dem::NativeStage::from_state(&c.backend)
        .unwrap()
        .dem
        .particles;
    let speed = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let sorted = |mut s: Vec<f64>| {
        s.sort_by(|a, b| a.total_cmp(b));
        s
    };
    let below =
        |s: &[f64], v: f64| 100.0 * s.iter().filter(|&&x| x < v).count() as f64 / s.len() as f64;
    let s = sorted(p.v.iter().map(speed).collect());
    println!(
        "{} grains, stage {} step {}",
        s.len(),
        c.cursor.stage + 1,
        c.cursor.step
    );
    for q in [0.01, 0.1, 0.5, 0.9, 0.99] {
        println!(
            "  quantile {q}: {:.3e} m/s",
            s[(q * s.len() as f64) as usize]
        );
    }
    for v in [1e-5, 1e-4, 1e-3, 1e-2] {
        println!("  below {v:.0e} m/s: {:.1} %", below(&s, v));
    }
    for k in 0..4 {
        let (lo, hi) = (2e-3 * k as f64, 2e-3 * (k + 1) as f64);
        let ring = sorted(
            p.x.iter()
                .zip(&p.v)
                .filter(|(x, _)| (lo..hi).contains(&x[0].hypot(x[1])))
                .map(|(_, v)| speed(v))
                .collect(),
        );
        if let Some(m) = ring.get(ring.len() / 2) {
            println!(
                "  r {:.0}-{:.0} mm: {} grains, median {m:.3e} m/s, below 1e-4 m/s {:.1} %",
                lo * 1e3,
                hi * 1e3,
                ring.len(),
                below(&ring, 1e-4)
            );
        }
    }
}
