//! One subcommand per file.

pub mod bench;
pub mod cases;
pub mod export;
pub mod report;
pub mod run;
pub mod stress;
pub mod sweep;
pub mod validate;

/// The case file named on the command line, or the embedded default; and where it came from.
pub fn case_or_default(
    path: Option<&std::path::Path>,
    settings: &[String],
) -> anyhow::Result<(grit::case::Case, String)> {
    use grit::case::{Case, DEFAULT_CASE, DEFAULT_CASE_NAME};
    let (text, name) = match path {
        Some(p) => (
            std::fs::read_to_string(p)
                .map_err(|e| anyhow::anyhow!("When reading case {}: {e}", p.display()))?,
            p.display().to_string(),
        ),
        None => (DEFAULT_CASE.to_string(), DEFAULT_CASE_NAME.to_string()),
    };
    // The origin says what was set over the file (summary.json, errors).
    let origin = std::iter::once(name)
        .chain(settings.iter().map(|s| format!("--set {s}")))
        .collect::<Vec<_>>()
        .join(" ");
    Ok((Case::from_toml_with(&text, &origin, settings)?, origin))
}
