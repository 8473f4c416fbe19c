use anyhow::Result;
use clap::{Args, ValueEnum};

#[derive(Clone, Copy, ValueEnum)]
pub enum Target {
    /// Native DEM: seconds per particle-step, 1 and 2 threads, time shares.
    Dem,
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
}

pub fn main(a: BenchArgs) -> Result<()> {
    match a.target {
        Target::Dem => grit::bench::dem::run(a.particles, a.steps, a.json, a.sample.as_deref()),
    }
}
