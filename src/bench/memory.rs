//! `grit bench memory`: what this machine's memory gives, the yardstick of the DEM kernel's
//! speed (docs/speed.md). STREAM's copy (a = b) and triad (a = b + s c) over arrays far
//! larger than the caches, on each thread count asked for (the arrays split in equal parts,
//! one per thread), counted as STREAM counts them (16 and 24 bytes per element, the
//! write-allocate read not counted); and the latency of a dependent load, a pointer chase
//! through one random cycle over an array as large (each load waits for the one before).
use crate::error::{GritError, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// Timed repetitions of each kernel; the fastest counts (STREAM's rule).
const REPEATS: usize = 5;

#[derive(Clone, Debug)]
pub struct Options {
    /// Size of each array [MiB].
    pub array_mib: usize,
    pub threads: Vec<usize>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Bandwidth {
    pub threads: usize,
    /// Best of the repetitions [GB/s, 1e9 bytes].
    pub copy_gb_s: f64,
    pub triad_gb_s: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct MemoryReport {
    pub array_mib: usize,
    pub bandwidth: Vec<Bandwidth>,
    /// Nanoseconds per dependent load of the pointer chase.
    pub latency_ns: f64,
    pub chase_loads: usize,
}

impl std::fmt::Display for MemoryReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "memory: arrays of {} MiB, best of {REPEATS} (STREAM counting)",
            self.array_mib
        )?;
        writeln!(
            f,
            "{:>8} {:>12} {:>12}",
            "threads", "copy GB/s", "triad GB/s"
        )?;
        for b in &self.bandwidth {
            writeln!(
                f,
                "{:>8} {:>12.2} {:>12.2}",
                b.threads, b.copy_gb_s, b.triad_gb_s
            )?;
        }
        write!(
            f,
            "latency: {:.1} ns per dependent load ({} loads through a random cycle of {} MiB)",
            self.latency_ns, self.chase_loads, self.array_mib
        )
    }
}

/// Best seconds of `f` over the repetitions.
fn best(mut f: impl FnMut()) -> f64 {
    (0..REPEATS)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn bandwidth(n: usize, threads: usize) -> Result<Bandwidth> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| GritError::Backend {
            backend: "bench".into(),
            message: format!("cannot start {threads} threads: {e}"),
        })?;
    let part = n.div_ceil(threads);
    pool.install(|| {
        let mut a = vec![0.0f64; n];
        let b = vec![1.0f64; n];
        let c = vec![2.0f64; n];
        // First touch by the threads that use them.
        a.par_chunks_mut(part).for_each(|x| x.fill(0.5));
        let s = std::hint::black_box(3.0);
        let copy = best(|| {
            a.par_chunks_mut(part)
                .zip(b.par_chunks(part))
                .for_each(|(x, y)| x.copy_from_slice(y));
            std::hint::black_box(&a);
        });
        let triad = best(|| {
            a.par_chunks_mut(part)
                .zip(b.par_chunks(part).zip(c.par_chunks(part)))
                .for_each(|(x, (y, z))| {
                    for k in 0..x.len() {
                        x[k] = y[k] + s * z[k];
                    }
                });
            std::hint::black_box(&a);
        });
        let bytes = n as f64 * 8.0;
        Ok(Bandwidth {
            threads,
            copy_gb_s: 2.0 * bytes / copy / 1e9,
            triad_gb_s: 3.0 * bytes / triad / 1e9,
        })
    })
}

/// Nanoseconds per load of a chase through one random cycle of `n` indices (Sattolo's
/// shuffle: every index is visited once per lap).
fn latency(n: usize, loads: usize) -> f64 {
    let mut next: Vec<usize> = (0..n).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for i in (1..n).rev() {
        let j = rng.gen_range(0..i);
        next.swap(i, j);
    }
    let mut p = 0usize;
    let t = best(|| {
        for _ in 0..loads {
            p = next[p];
        }
        std::hint::black_box(p);
    });
    t / loads as f64 * 1e9
}

pub fn run(o: &Options) -> Result<MemoryReport> {
    let n = o.array_mib * (1 << 20) / 8;
    if n == 0 {
        return Err(GritError::invalid("--array-mib", o.array_mib, "at least 1"));
    }
    let bandwidth = o
        .threads
        .iter()
        .map(|&t| bandwidth(n, t.max(1)))
        .collect::<Result<Vec<_>>>()?;
    let chase_loads = 4_000_000;
    Ok(MemoryReport {
        array_mib: o.array_mib,
        bandwidth,
        latency_ns: latency(n, chase_loads),
        chase_loads,
    })
}
