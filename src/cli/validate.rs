use anyhow::{bail, Result};
use clap::{Args, ValueEnum};

#[derive(Clone, Copy, ValueEnum)]
pub enum Suite {
    /// Native DEM contact laws, restitution, energy, servo, determinism.
    Dem,
    /// Native fluid and model-A coupling: fixed bed, radial Darcy, settling, mesh convergence.
    Fluid,
}

#[derive(Args)]
pub struct ValidateArgs {
    pub suite: Suite,
}

pub fn main(a: ValidateArgs) -> Result<()> {
    let passed = match a.suite {
        Suite::Dem => {
            let report = grit::validate::dem::run_all();
            println!("{report}");
            report.passed()
        }
        Suite::Fluid => {
            let report = grit::fluid::validate::run_all()?;
            println!("{report}");
            report.passed()
        }
    };
    if !passed {
        bail!("validation failed");
    }
    Ok(())
}
