use anyhow::Result;
use clap::{Args, ValueEnum};

#[derive(Clone, Copy, ValueEnum)]
pub enum Target {
    /// Native DEM: seconds per particle-step, 1 and 2 threads, time shares.
    Dem,
    /// Coupling interval N = 1, 10, 50, 100 on the mini water case: run time vs relative error
    /// of particle velocity, drag, pressure and viscous force (Table 7-3), time in the exchange.
    Coupling,
    /// Produce-stage settings (N, adaptive N, DEM dt, void fraction, mesh, skin, Young's
    /// modulus, viscous skip) against a finest reference: CPU time vs error, Pareto plot, the
    /// cheapest setting within --budget.
    Tradeoff,
    /// Each skip (particles at rest, alpha equation, viscous force, dry stages) against the
    /// same produce window without it: CPU time saved and the error it makes.
    Skips,
    /// This machine's memory: STREAM copy and triad bandwidth on each of --threads, and the
    /// latency of a dependent load (the yardstick of the DEM kernel's speed).
    Memory,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum DemKernel {
    Native,
    Liggghts,
}

#[derive(Args)]
pub struct BenchArgs {
    pub target: Target,
    /// tradeoff, skips: the case (default: the embedded cases/mini/water.toml).
    pub case: Option<std::path::PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// dem: particles of the large cemented sample (the mini sample tiled; 1000000 for the
    /// memory check of a 1e6 sample); 0: none.
    #[arg(long, default_value_t = 100_000)]
    pub particles: usize,
    /// dem: steps per large-sample measurement (the mini sample runs 5 times as many).
    #[arg(long, default_value_t = 200)]
    pub steps: u64,
    /// dem, memory: thread counts (LIGGGHTS: MPI ranks) to time.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// dem: kernels to time side by side on the same samples in one run (liggghts needs the
    /// `liggghts` feature).
    #[arg(long, value_delimiter = ',', default_value = "native")]
    pub backend: Vec<DemKernel>,
    /// dem: do not time the mini sample itself (only the large one).
    #[arg(long)]
    pub no_mini: bool,
    /// dem: also time the mini sample at skins 0.05, 0.1 and 0.2 r_min (1 thread).
    #[arg(long)]
    pub skin_sweep: bool,
    /// dem: snapshot of the cemented mini sample: read if it exists, written otherwise.
    #[arg(long)]
    pub sample: Option<std::path::PathBuf>,
    /// dem: a run directory: time the native kernel on its own state (checkpoint.bin, else
    /// sample.bin; the DEM alone, the fluid's forces held) instead of the mini and tiled
    /// samples.
    #[arg(long)]
    pub from: Option<std::path::PathBuf>,
    /// coupling, tradeoff, skips: physical time of each coupled run [s] (Table 7-3: 2e-4).
    #[arg(long, default_value_t = 2e-4)]
    pub duration: f64,
    /// skips: seconds of the produce stage run before the measured window (the sample at
    /// rest after the perforation's transient; with --sample, cached beside it).
    #[arg(long, default_value_t = 0.0)]
    pub warmup: f64,
    /// coupling, tradeoff, skips: output directory of the table, CSV, JSON and PNG (default
    /// runs/bench-coupling, runs/bench-tradeoff, runs/bench-skips).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// tradeoff: error budget [%] on the largest relative series error.
    #[arg(long, default_value_t = 5.0)]
    pub budget: f64,
    /// memory: size of each array [MiB] (far above the caches).
    #[arg(long, default_value_t = 256)]
    pub array_mib: usize,
    /// tradeoff: Young's-modulus scale factors to offer, comma-separated (each prepares its
    /// own sample; "1" offers none).
    #[arg(long, value_delimiter = ',', default_value = "0.1")]
    pub youngs: Vec<f64>,
}

pub fn main(a: BenchArgs) -> Result<()> {
    match a.target {
        Target::Dem => {
            use grit::bench::dem::{Backend, Options};
            let o = Options {
                particles: a.particles,
                steps: a.steps,
                threads: a.threads,
                backends: a
                    .backend
                    .iter()
                    .map(|b| match b {
                        DemKernel::Native => Backend::Native,
                        DemKernel::Liggghts => Backend::Liggghts,
                    })
                    .collect(),
                mini: !a.no_mini,
                skin_sweep: a.skin_sweep,
                sample: a.sample,
                from: a.from,
            };
            grit::bench::dem::run(&o, a.json)
        }
        Target::Coupling => {
            let o = grit::bench::coupling::Options {
                duration: a.duration,
                out: a.out.unwrap_or("runs/bench-coupling".into()),
                sample: a.sample,
                ..Default::default()
            };
            print(&grit::bench::coupling::run(&o)?, a.json)
        }
        Target::Tradeoff => {
            let mut o = grit::bench::tradeoff::Options {
                duration: a.duration,
                budget: a.budget,
                out: a.out.unwrap_or("runs/bench-tradeoff".into()),
                sample: a.sample,
                youngs_scales: a.youngs,
                ..Default::default()
            };
            if let Some(p) = &a.case {
                (o.case_text, o.origin) = read_case(p)?;
            }
            print(&grit::bench::tradeoff::run(&o)?, a.json)
        }
        Target::Skips => {
            let mut o = grit::bench::skips::Options {
                duration: a.duration,
                warmup: a.warmup,
                out: a.out.unwrap_or("runs/bench-skips".into()),
                sample: a.sample,
                ..Default::default()
            };
            if let Some(p) = &a.case {
                (o.case_text, o.origin) = read_case(p)?;
            }
            print(&grit::bench::skips::run(&o)?, a.json)
        }
        Target::Memory => {
            let o = grit::bench::memory::Options {
                array_mib: a.array_mib,
                threads: a.threads,
            };
            print(&grit::bench::memory::run(&o)?, a.json)
        }
    }
}

/// The text and the origin of a case file given on the command line.
fn read_case(p: &std::path::Path) -> Result<(String, String)> {
    let text = std::fs::read_to_string(p)
        .map_err(|e| anyhow::anyhow!("When reading {}: {e}", p.display()))?;
    Ok((text, p.display().to_string()))
}

/// A bench report as its table, or as JSON.
fn print<R: serde::Serialize + std::fmt::Display>(r: &R, json: bool) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(r)?);
    } else {
        println!("{r}");
    }
    Ok(())
}
