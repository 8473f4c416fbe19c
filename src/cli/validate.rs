use anyhow::{bail, Result};
use clap::{Args, ValueEnum};

#[derive(Clone, Copy, ValueEnum)]
pub enum Suite {
    /// Native DEM contact laws, restitution, energy, servo, determinism.
    Dem,
}

#[derive(Args)]
pub struct ValidateArgs {
    pub suite: Suite,
}

pub fn main(a: ValidateArgs) -> Result<()> {
    let report = match a.suite {
        Suite::Dem => grit::validate::dem::run_all(),
    };
    println!("{report}");
    if !report.passed() {
        bail!("validation failed");
    }
    Ok(())
}
