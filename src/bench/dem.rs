//! `grit bench dem`: seconds per particle-step of the native kernel on the cemented mini
//! sample and on a large cemented sample (the mini sample tiled), on the asked thread counts,
//! with the share of time in neighbour search, contact forces and integration, the CPU time
//! per particle-step (load-independent on a shared machine, unlike the wall time) and the
//! memory per particle; beside it, with `--backend native,liggghts`, Debian's LIGGGHTS on the
//! same sample and rank count, measured in the same run.
use super::transfer::{print as print_transfer, TransferRow};
use crate::case::{Case, MINI_PERFORATION, MINI_PERFORATION_NAME};
use crate::case::{Container, Stage};
use crate::dem::walls::Side;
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
    /// CPU time (user + system, all threads) per particle-step [s].
    pub cpu_seconds_per_particle_step: f64,
    pub share_neighbor: f64,
    pub share_contacts: f64,
    pub share_integrate: f64,
    pub bonds_per_particle: f64,
    pub contacts_per_particle: f64,
    /// Pairs in the pair list (within r_i + r_j + skin) per particle.
    pub pairs_per_particle: f64,
    /// Pair-list rebuilds per 1000 steps.
    pub rebuilds_per_kilostep: f64,
    /// Share of the particles near a wall (those that look for wall contacts).
    pub near_wall_share: f64,
    /// Memory per particle [bytes] of the DEM state (arrays and contact lists).
    pub bytes_per_particle: f64,
    /// Resident memory of the whole process after the run over the particles [bytes].
    pub rss_bytes_per_particle: f64,
    /// LIGGGHTS on the same sample on `threads` MPI ranks: its loop time per particle-step.
    pub liggghts_seconds_per_particle_step: Option<f64>,
    /// LIGGGHTS's CPU time (all ranks, its setup and warm-up steps included: an upper
    /// bound) per timed particle-step.
    pub liggghts_cpu_seconds_per_particle_step: Option<f64>,
}

/// Resident and peak resident memory of this process [bytes] (0 where /proc is missing).
pub fn rss_bytes() -> (u64, u64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kb = |key: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.split_whitespace().next()?.parse::<u64>().ok())
            .unwrap_or(0)
            * 1024
    };
    (kb("VmRSS:"), kb("VmHWM:"))
}

/// Time `steps` steps of `dem` (advanced in place) on `threads` threads.
pub fn measure(sample: &str, dem: &mut NativeDem, threads: usize, steps: u64) -> Measurement {
    in_pool(threads, || {
        let d = dem;
        d.compute_forces();
        d.timers = Default::default();
        let builds0 = d.pairs.builds;
        let c0 = crate::cpu::process_seconds();
        let t0 = Instant::now();
        for _ in 0..steps {
            d.advance_one();
        }
        let wall = t0.elapsed().as_secs_f64();
        let cpu = crate::cpu::process_seconds() - c0;
        let n = d.particles.len();
        let tm = d.timers;
        let total = (tm.neighbor + tm.contacts + tm.integrate)
            .as_secs_f64()
            .max(1e-300);
        let c = d.counts();
        let per = |v: &[u32]| v.iter().map(|&x| x as f64).sum::<f64>() / n as f64;
        let ps = n as f64 * steps as f64;
        Measurement {
            sample: sample.into(),
            particles: n,
            threads,
            steps,
            seconds_per_particle_step: wall / ps,
            seconds_per_particle_step_per_core: wall / ps * threads as f64,
            cpu_seconds_per_particle_step: cpu / ps,
            share_neighbor: tm.neighbor.as_secs_f64() / total,
            share_contacts: tm.contacts.as_secs_f64() / total,
            share_integrate: tm.integrate.as_secs_f64() / total,
            bonds_per_particle: per(&c.n_b),
            contacts_per_particle: per(&c.n_c),
            pairs_per_particle: d.pairs.len() as f64 / n as f64,
            rebuilds_per_kilostep: (d.pairs.builds - builds0) as f64 * 1000.0 / steps as f64,
            near_wall_share: d.near_wall_count() as f64 / n as f64,
            bytes_per_particle: d.memory_bytes() as f64 / n as f64,
            rss_bytes_per_particle: rss_bytes().0 as f64 / n as f64,
            liggghts_seconds_per_particle_step: None,
            liggghts_cpu_seconds_per_particle_step: None,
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

/// Which DEM kernels `grit bench dem` times.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    Native,
    Liggghts,
}

/// What `grit bench dem` measures.
#[derive(Clone, Debug)]
pub struct Options {
    /// Particles of the large sample (the mini sample tiled k x k); 0: no large sample.
    pub particles: usize,
    /// Steps of each large-sample measurement (the mini sample runs 5 times as many).
    pub steps: u64,
    pub threads: Vec<usize>,
    pub backends: Vec<Backend>,
    /// Time the mini sample too.
    pub mini: bool,
    /// Time the mini sample at skins 0.05, 0.1 and 0.2 r_min (1 thread).
    pub skin_sweep: bool,
    /// Snapshot of the cemented mini sample: read if it exists, else written.
    pub sample: Option<std::path::PathBuf>,
    /// A run directory: time its own state (checkpoint.bin, else sample.bin) instead of the
    /// mini and tiled samples.
    pub from: Option<std::path::PathBuf>,
}

/// The native DEM state a run directory keeps (its checkpoint, else the sample it ended
/// with), its case, and a name for the table.
fn run_state(dir: &std::path::Path) -> anyhow::Result<(Case, NativeDem, String)> {
    use crate::run::checkpoint;
    let (c, what) = if checkpoint::path(dir).exists() {
        (checkpoint::load(dir)?, "checkpoint")
    } else {
        (checkpoint::load_sample(dir)?, "sample")
    };
    let case = Case::from_toml(&c.case_toml, &c.origin)?;
    let dem = crate::dem::NativeStage::from_state(&c.backend)?.dem;
    let stage = case
        .stages
        .get(c.cursor.stage)
        .map_or("end".to_string(), |s| s.name().to_string());
    let name = format!("{} {what}, {stage}", case.case.name);
    Ok((case, dem, name))
}

/// LIGGGHTS's loop time and CPU time (setup included) per particle-step on `dem`'s state on
/// `ranks` ranks.
#[cfg(feature = "liggghts")]
fn liggghts_time(
    case: &Case,
    dem: &NativeDem,
    steps: u64,
    ranks: usize,
) -> anyhow::Result<(f64, f64)> {
    use crate::liggghts::bench::{liggghts_seconds_per_particle_step, BenchSample};
    let dir = tempfile::tempdir()?;
    let sample = BenchSample::from_native(case, dem, true);
    let c0 = crate::cpu::children_seconds();
    let r = liggghts_seconds_per_particle_step(&sample, steps, ranks, dir.path())?;
    let cpu = (crate::cpu::children_seconds() - c0) / (r.particles as f64 * r.steps as f64);
    Ok((r.seconds_per_particle_step, cpu))
}

/// The coupled step's transfer through grit's worker on `ranks` ranks, beside the Rust
/// exchange on the same particles.
#[cfg(feature = "liggghts")]
fn liggghts_transfer(
    case: &Case,
    name: &str,
    dem: &NativeDem,
    steps: u64,
    ranks: usize,
) -> anyhow::Result<TransferRow> {
    use super::transfer::exchange_seconds;
    use crate::liggghts::bench::{worker_times, BenchSample};
    let dir = tempfile::tempdir()?;
    let w = worker_times(
        &BenchSample::from_native(case, dem, true),
        steps,
        ranks,
        dir.path(),
    )?;
    let exchange = in_pool(1, || exchange_seconds(dem))?;
    Ok(TransferRow::new(
        name,
        w.particles,
        ranks,
        w.step_s,
        w.gather_s,
        exchange,
        w.scatter_s,
    ))
}

#[cfg(not(feature = "liggghts"))]
fn liggghts_transfer(
    _: &Case,
    _: &str,
    _: &NativeDem,
    _: u64,
    _: usize,
) -> anyhow::Result<TransferRow> {
    anyhow::bail!(NO_LIGGGHTS)
}

/// `f` on a pool of `threads` threads.
fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

const NO_LIGGGHTS: &str = "--backend liggghts: this grit was built without the LIGGGHTS \
    backend; build it with `cargo build --release --features liggghts` (needs Debian's liggghts \
    and libliggghts-dev)";

#[cfg(not(feature = "liggghts"))]
fn liggghts_time(_: &Case, _: &NativeDem, _: u64, _: usize) -> anyhow::Result<(f64, f64)> {
    anyhow::bail!(NO_LIGGGHTS)
}

pub fn run(o: &Options, json: bool) -> anyhow::Result<()> {
    let case = Case::from_toml(MINI_PERFORATION, MINI_PERFORATION_NAME)?;
    if o.threads.is_empty() || o.threads.contains(&0) {
        anyhow::bail!(
            "--threads {:?}: give one or more thread counts >= 1",
            o.threads
        );
    }
    let with_liggghts = o.backends.contains(&Backend::Liggghts);
    if with_liggghts && !cfg!(feature = "liggghts") {
        anyhow::bail!(NO_LIGGGHTS);
    }
    let mut t = Table::default();
    if let Some(dir) = &o.from {
        let (case, dem, name) = run_state(dir)?;
        t.timed(o, &case, &name, &dem, o.steps)?;
        return t.report(json);
    }
    let mini = match &o.sample {
        Some(p) if p.exists() => crate::dem::snapshot::load(p)?,
        _ => {
            eprintln!("bench dem: preparing the cemented mini sample (the embedded case through its cement stage)...");
            let (_, dem) = cemented_mini()?;
            if let Some(p) = &o.sample {
                crate::dem::snapshot::save(&dem, p)?;
            }
            dem
        }
    };
    let diameter = match case.container {
        Container::Cylinder { diameter, .. } => diameter,
        _ => anyhow::bail!("the mini case has a cylinder container"),
    };
    if o.skin_sweep {
        let r_min = mini
            .particles
            .r
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        for skin in [0.05, 0.1, 0.2] {
            let mut d = mini.clone();
            d.set_skin(skin * r_min);
            let name = format!("cemented mini, skin {skin} r_min");
            t.rows.push(measure(&name, &mut d, 1, o.steps * 5));
        }
    }
    if o.mini {
        t.timed(o, &case, "cemented mini sample", &mini, o.steps * 5)?;
    }
    if o.particles > 0 {
        let k = ((o.particles as f64 / mini.particles.len() as f64)
            .sqrt()
            .round() as usize)
            .max(1);
        let big = mini.tiled(k, k, diameter);
        drop(mini);
        let name = format!("cemented {k}x{k} tiled mini sample");
        if with_liggghts {
            // LIGGGHTS's box and walls come from the case: the tiled sample's box.
            let mut tiled_case = case.clone();
            if let Side::Box { min, max } = big.walls.side {
                let z0 = big.walls.bottom.unwrap_or(0.0);
                let z1 = big
                    .walls
                    .top
                    .as_ref()
                    .map_or(tiled_case.container.height(), |t| t.z);
                tiled_case.container = Container::Box {
                    min: [min[0], min[1], z0],
                    max: [max[0], max[1], z1],
                };
            }
            tiled_case.penetrometer = None;
            t.timed(o, &tiled_case, &name, &big, o.steps)?;
        } else {
            // Advanced in place (no copy): the resident memory is that of one sample.
            let mut big = big;
            for &threads in &o.threads {
                t.rows.push(measure(&name, &mut big, threads, o.steps));
            }
        }
    }
    t.report(json)
}

/// The measurements of one `grit bench dem`.
#[derive(Default)]
struct Table {
    rows: Vec<Measurement>,
    transfer: Vec<TransferRow>,
}

impl Table {
    /// `dem` on each of the asked thread counts; LIGGGHTS first, from the same state, where
    /// asked.
    fn timed(
        &mut self,
        o: &Options,
        case: &Case,
        name: &str,
        dem: &NativeDem,
        steps: u64,
    ) -> anyhow::Result<()> {
        for &threads in &o.threads {
            let lig = if o.backends.contains(&Backend::Liggghts) {
                self.transfer
                    .push(liggghts_transfer(case, name, dem, steps, threads)?);
                Some(liggghts_time(case, dem, steps, threads)?)
            } else {
                None
            };
            let mut d = dem.clone();
            let mut m = measure(name, &mut d, threads, steps);
            m.liggghts_seconds_per_particle_step = lig.map(|l| l.0);
            m.liggghts_cpu_seconds_per_particle_step = lig.map(|l| l.1);
            self.rows.push(m);
        }
        Ok(())
    }

    /// The table (or JSON) of the measurements.
    fn report(&self, json: bool) -> anyhow::Result<()> {
        let (rows, transfer) = (&self.rows, &self.transfer);
        let (_, peak) = rss_bytes();
        if json {
            #[derive(Serialize)]
            struct Report<'a> {
                measurements: &'a [Measurement],
                transfer: &'a [TransferRow],
            }
            let report = Report {
                measurements: rows,
                transfer,
            };
            println!("{}", serde_json::to_string_pretty(&report)?);
            return Ok(());
        }
        println!(
        "{:<34} {:>9} {:>3} {:>6} {:>10} {:>10} {:>10} {:>6} {:>7} {:>6} {:>5} {:>5} {:>5} {:>6} {:>5} {:>6} {:>6} {:>10} {:>6} {:>10} {:>6}",
        "sample", "particles", "thr", "steps", "s/(p*step)", "per core", "CPU s/p-s", "neigh",
        "contact", "integr", "N_b", "N_c", "pairs", "reb/ks", "wall", "B/part", "RSS/p", "LIGGGHTS", "ratio", "LIG CPU", "ratio"
    );
        for r in rows {
            let vs = |l: Option<f64>, native: f64| match l {
                Some(l) => (format!("{l:.3e}"), format!("{:.2}", l / native)),
                None => ("-".into(), "-".into()),
            };
            let (lig, ratio) = vs(
                r.liggghts_seconds_per_particle_step,
                r.seconds_per_particle_step,
            );
            let (lig_cpu, ratio_cpu) = vs(
                r.liggghts_cpu_seconds_per_particle_step,
                r.cpu_seconds_per_particle_step,
            );
            println!(
            "{:<34} {:>9} {:>3} {:>6} {:>10.3e} {:>10.3e} {:>10.3e} {:>5.1}% {:>6.1}% {:>5.1}% {:>5.2} {:>5.2} {:>5.2} {:>6.2} {:>4.1}% {:>6.0} {:>6.0} {:>10} {:>6} {:>10} {:>6}",
            r.sample, r.particles, r.threads, r.steps, r.seconds_per_particle_step,
            r.seconds_per_particle_step_per_core, r.cpu_seconds_per_particle_step,
            100.0 * r.share_neighbor, 100.0 * r.share_contacts, 100.0 * r.share_integrate,
            r.bonds_per_particle, r.contacts_per_particle, r.pairs_per_particle,
            r.rebuilds_per_kilostep, 100.0 * r.near_wall_share, r.bytes_per_particle,
            r.rss_bytes_per_particle, lig, ratio, lig_cpu, ratio_cpu
        );
        }
        if let Some(n) = rows.iter().map(|r| r.particles).max() {
            println!(
                "peak resident memory {:.1} MiB = {:.0} B per particle of the largest sample ({n})",
                peak as f64 / 1048576.0,
                peak as f64 / n as f64
            );
        }
        print_transfer(transfer);
        println!(
            "target: 5e-8 s per particle-step per core (CPU s/p-s is load-independent; ratio = \
         LIGGGHTS loop time / native wall time, same run; CPU ratio = LIGGGHTS CPU time with its \
         setup / native CPU time)"
        );
        Ok(())
    }
}
