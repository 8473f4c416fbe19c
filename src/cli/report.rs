use anyhow::Result;
use clap::Args;
use grit::case::Case;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct ReportArgs {
    /// A run's output directory (with resolved_case.toml, summary.json, rings.csv; sand.csv if
    /// it produced).
    pub run: PathBuf,
}

pub fn main(a: ReportArgs) -> Result<()> {
    let case = run_case(&a.run)?;
    let r = grit::post::report::write(&a.run, &case)?;
    eprintln!("grit report: {} in {}", r.files.join(", "), r.dir.display());
    Ok(())
}

/// The case a run ran: the one it resolved, else the case.toml it was started from (grit
/// sweep's runs), else the one in its end state (sample.bin).
fn run_case(run: &Path) -> Result<Case> {
    for name in [grit::run::RESOLVED_CASE, "case.toml"] {
        let path = run.join(name);
        if path.exists() {
            return Ok(Case::load(&path)?);
        }
    }
    let c = grit::run::checkpoint::load_sample(run).map_err(|e| {
        anyhow::anyhow!(
            "{}: no {} or case.toml, and {e} (is it a run directory of grit run?)",
            run.display(),
            grit::run::RESOLVED_CASE
        )
    })?;
    Ok(Case::from_toml(&c.case_toml, &c.origin)?)
}
