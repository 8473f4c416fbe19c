use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct ReportArgs {
    /// A run's output directory (with case.toml, summary.json, rings.csv; sand.csv if it
    /// produced).
    pub run: PathBuf,
}

pub fn main(a: ReportArgs) -> Result<()> {
    let r = grit::post::report::write(&a.run)?;
    eprintln!("grit report: {} in {}", r.files.join(", "), r.dir.display());
    Ok(())
}
