//! One subcommand per file.

pub mod bench;
pub mod cases;
pub mod export;
pub mod run;
pub mod stress;
pub mod sweep;
pub mod validate;

/// The case file named on the command line, or the embedded default; and where it came from.
pub fn case_or_default(
    path: Option<&std::path::Path>,
) -> anyhow::Result<(grit::case::Case, String)> {
    Ok(match path {
        Some(p) => (grit::case::Case::load(p)?, p.display().to_string()),
        None => (
            grit::case::Case::embedded_default(),
            grit::case::DEFAULT_CASE_NAME.to_string(),
        ),
    })
}
