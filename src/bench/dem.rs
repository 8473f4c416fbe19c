//! `grit bench dem`: seconds per particle-step of the native kernel on the cemented mini
//! sample and on a large cemented sample (the mini sample tiled), on 1 and 2 threads, with the
//! share of time in neighbour search, contact forces and integration.
use crate::case::{Case, MINI_PERFORATION, MINI_PERFORATION_NAME};
use crate::case::{Container, Stage};
use crate::dem::NativeDem;
use crate::run::{prepare, RunOptions};
use serde::Serialize;
use std::time::Instant;

#[derive(Clone, Debug, Serialize)]
pub struct Measurement {
    pub sample: String,
    pub particles: usize,
    pub threads: usize,
    pub steps: u64,
    pub seconds_per_particle_step: f64,
    /// Per core: seconds per particle-step times the thread count.
    pub seconds_per_particle_step_per_core: f64,
    pub share_neighbor: f64,
    pub share_contacts: f64,
    pub share_integrate: f64,
    pub bonds_per_particle: f64,
    pub contacts_per_particle: f64,
    /// Resident memory per particle [bytes] of the DEM state (arrays and contact lists).
    pub bytes_per_particle: f64,
}

/// Time `steps` steps of a copy of `dem` on `threads` threads.
pub fn measure(sample: &str, dem: &NativeDem, threads: usize, steps: u64) -> Measurement {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let mut d = dem.clone();
        d.compute_forces();
        d.timers = Default::default();
        let t0 = Instant::now();
        for _ in 0..steps {
            d.advance_one();
        }
        let wall = t0.elapsed().as_secs_f64();
        let n = d.particles.len();
        let tm = d.timers;
        let total = (tm.neighbor + tm.contacts + tm.integrate)
            .as_secs_f64()
            .max(1e-300);
        let c = crate::dem::DemBackend::counts(&d);
        let per = |v: &[u32]| v.iter().map(|&x| x as f64).sum::<f64>() / n as f64;
        let sps = wall / (n as f64 * steps as f64);
        Measurement {
            sample: sample.into(),
            particles: n,
            threads,
            steps,
            seconds_per_particle_step: sps,
            seconds_per_particle_step_per_core: sps * threads as f64,
            share_neighbor: tm.neighbor.as_secs_f64() / total,
            share_contacts: tm.contacts.as_secs_f64() / total,
            share_integrate: tm.integrate.as_secs_f64() / total,
            bonds_per_particle: per(&c.n_b),
            contacts_per_particle: per(&c.n_c),
            bytes_per_particle: d.memory_bytes() as f64 / n as f64,
        }
    })
}

/// The cemented mini sample: the embedded mini case run through its cement stage.
pub fn cemented_mini() -> anyhow::Result<(Case, NativeDem)> {
    let case = Case::from_toml(MINI_PERFORATION, MINI_PERFORATION_NAME)?;
    let upto = case
        .stages
        .iter()
        .position(|s| matches!(s, Stage::Cement { .. }))
        .map(|i| i + 1)
        .unwrap_or(case.stages.len());
    let dir = tempfile::tempdir()?;
    let opts = RunOptions {
        out: dir.path().to_path_buf(),
        threads: 0,
        progress: false,
        quiet: true,
    };
    let (_, dem) = prepare(&case, MINI_PERFORATION_NAME, &opts, upto)?;
    Ok((case, dem))
}

/// `sample`: a snapshot file of the cemented mini sample, read if it exists, else written.
pub fn run(
    particles: usize,
    steps: u64,
    json: bool,
    sample: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    let case = Case::from_toml(MINI_PERFORATION, MINI_PERFORATION_NAME)?;
    let mini = match sample {
        Some(p) if p.exists() => crate::dem::snapshot::load(p)?,
        _ => {
            eprintln!("bench dem: preparing the cemented mini sample (the embedded case through its cement stage)...");
            let (_, dem) = cemented_mini()?;
            if let Some(p) = sample {
                crate::dem::snapshot::save(&dem, p)?;
            }
            dem
        }
    };
    let diameter = match case.container {
        Container::Cylinder { diameter, .. } => diameter,
        _ => anyhow::bail!("the mini case has a cylinder container"),
    };
    let k = ((particles as f64 / mini.particles.len() as f64)
        .sqrt()
        .round() as usize)
        .max(1);
    let big = mini.tiled(k, k, diameter);
    let mut rows = Vec::new();
    let r_min = mini
        .particles
        .r
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    for skin in [0.05, 0.1, 0.2] {
        let mut d = mini.clone();
        d.set_skin(skin * r_min);
        rows.push(measure(
            &format!("cemented mini, skin {skin} r_min"),
            &d,
            1,
            steps * 5,
        ));
    }
    for threads in [1, 2] {
        rows.push(measure("cemented mini sample", &mini, threads, steps * 5));
        rows.push(measure(
            &format!("cemented {k}x{k} tiled mini sample"),
            &big,
            threads,
            steps,
        ));
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    println!(
        "{:<34} {:>9} {:>3} {:>6} {:>11} {:>11} {:>6} {:>6} {:>6} {:>5} {:>5} {:>7}",
        "sample",
        "particles",
        "thr",
        "steps",
        "s/(p*step)",
        "per core",
        "neigh",
        "contact",
        "integr",
        "N_b",
        "N_c",
        "B/part"
    );
    for r in &rows {
        println!(
            "{:<34} {:>9} {:>3} {:>6} {:>11.3e} {:>11.3e} {:>5.1}% {:>5.1}% {:>5.1}% {:>5.2} {:>5.2} {:>7.0}",
            r.sample, r.particles, r.threads, r.steps, r.seconds_per_particle_step, r.seconds_per_particle_step_per_core,
            100.0 * r.share_neighbor, 100.0 * r.share_contacts, 100.0 * r.share_integrate, r.bonds_per_particle, r.contacts_per_particle, r.bytes_per_particle
        );
    }
    let speedup = |s: &str| {
        let one = rows
            .iter()
            .find(|r| r.sample == s && r.threads == 1)
            .map(|r| r.seconds_per_particle_step);
        let two = rows
            .iter()
            .find(|r| r.sample == s && r.threads == 2)
            .map(|r| r.seconds_per_particle_step);
        one.zip(two).map(|(a, b)| a / b).unwrap_or(f64::NAN)
    };
    println!(
        "2-thread speed-up: mini {:.2}x, large {:.2}x (target per core: 5e-8 s per particle-step)",
        speedup("cemented mini sample"),
        speedup(&rows[1].sample)
    );
    Ok(())
}
