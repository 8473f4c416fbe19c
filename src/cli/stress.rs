use anyhow::Result;
use clap::Args;
use grit::stress::StressPlan;
use std::path::PathBuf;

#[derive(Args)]
pub struct StressArgs {
    /// Case file (TOML); without it the embedded default case.
    pub case: Option<PathBuf>,
    /// The stage to stress (default: the perforation, or the last stage).
    #[arg(long)]
    pub stage: Option<String>,
    /// DEM steps as fractions of the Rayleigh time (Eq. 3.9).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.05,0.1,0.2,0.4,0.7,1.0"
    )]
    pub dt_fractions: Vec<f64>,
    /// Penetrometer speeds [m/s] (perforate; default 3,12,48 there).
    #[arg(long, value_delimiter = ',')]
    pub speeds: Option<Vec<f64>>,
    /// Inlet velocities [m/s] (produce).
    #[arg(long, value_delimiter = ',')]
    pub inlet_velocities: Vec<f64>,
    /// Coupling intervals N, i.e. CFD steps N x dt (produce).
    #[arg(long, value_delimiter = ',')]
    pub coupling_intervals: Vec<u64>,
    /// Simulated time of the stressed stage per run [s].
    #[arg(long, default_value_t = 5e-5)]
    pub window: f64,
    /// Output directory (default: runs/<case name>-stress).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[arg(long)]
    pub quiet: bool,
}

pub fn main(a: StressArgs) -> Result<()> {
    let (case, origin) = super::case_or_default(a.case.as_deref(), &[])?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("{}-stress", case.case.name)));
    let mut plan = StressPlan::for_case(&case, out.clone())?;
    if let Some(name) = &a.stage {
        plan.stage = StressPlan::stage_named(&case, name)?;
        if name != "perforate" {
            plan.penetrometer_speeds.clear();
        }
    }
    plan.dt_fractions = a.dt_fractions;
    if let Some(v) = a.speeds {
        plan.penetrometer_speeds = v;
    }
    plan.inlet_velocities = a.inlet_velocities;
    plan.coupling_intervals = a.coupling_intervals;
    plan.window = a.window;
    plan.quiet = a.quiet;
    let rows = grit::stress::run(&case, &origin, &plan)?;
    let n = |v: &str| rows.iter().filter(|r| r.verdict == v).count();
    eprintln!(
        "grit stress: {} stable, {} unstable, {} refused, {} error; stress.csv and stress.png in {}",
        n("stable"),
        n("unstable"),
        n("refused"),
        n("error"),
        out.display()
    );
    Ok(())
}
