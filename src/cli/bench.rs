use anyhow::Result;
use clap::{Args, ValueEnum};

#[derive(Clone, Copy, ValueEnum)]
pub enum Target {
    /// Native DEM: seconds per particle-step, 1 and 2 threads, time shares.
    Dem,
    /// Coupling interval N = 1, 10, 50, 100 on the mini water case: run time vs relative error
    /// of particle velocity, drag, pressure and viscous force (Table 7-3), time in the exchange.
    Coupling,
}

#[derive(Args)]
pub struct BenchArgs {
    pub target: Target,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Particles of the large cemented sample.
    #[arg(long, default_value_t = 100_000)]
    pub particles: usize,
    /// Steps per measurement.
    #[arg(long, default_value_t = 200)]
    pub steps: u64,
    /// Snapshot of the prepared sample: read if it exists, written otherwise.
    #[arg(long)]
    pub sample: Option<std::path::PathBuf>,
    /// coupling: physical time of each coupled run [s] (Table 7-3: 2e-4).
    #[arg(long, default_value_t = 2e-4)]
    pub duration: f64,
    /// coupling: output directory of the table, CSV, JSON and PNG.
    #[arg(long, default_value = "runs/bench-coupling")]
    pub out: std::path::PathBuf,
}

pub fn main(a: BenchArgs) -> Result<()> {
    match a.target {
        Target::Dem => grit::bench::dem::run(a.particles, a.steps, a.json, a.sample.as_deref()),
        Target::Coupling => {
            let o = grit::bench::coupling::Options {
                duration: a.duration,
                out: a.out,
                ..Default::default()
            };
            let r = grit::bench::coupling::run(&o)?;
            if a.json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!("{r}");
            }
            Ok(())
        }
    }
}
