use anyhow::Result;
use clap::{Args, ValueEnum};
use grit::case::{Case, MINI_PERFORATION_NAME};
use std::path::PathBuf;

#[derive(Clone, Copy, ValueEnum)]
pub enum Format {
    /// A standalone LIGGGHTS input deck with the case's stages, its data file and meshes,
    /// liggghts-ext and a launcher (run.sh) for Debian's stock `liggghts`.
    Liggghts,
}

#[derive(Args)]
pub struct ExportArgs {
    pub format: Format,
    /// Case file (TOML); "-" or nothing: the embedded mini perforation case.
    pub case: Option<PathBuf>,
    /// Output folder (default: export/<case name>).
    pub dir: Option<PathBuf>,
}

pub fn main(a: ExportArgs) -> Result<()> {
    let case = match &a.case {
        Some(p) if p.as_os_str() != "-" => Case::load(p)?,
        _ => {
            eprintln!("grit: exporting {MINI_PERFORATION_NAME}");
            Case::mini_perforation()
        }
    };
    let dir = a
        .dir
        .clone()
        .unwrap_or_else(|| PathBuf::from("export").join(&case.case.name));
    match a.format {
        Format::Liggghts => export_liggghts(&case, &dir),
    }
}

#[cfg(feature = "liggghts")]
fn export_liggghts(case: &Case, dir: &std::path::Path) -> Result<()> {
    let launcher = grit::liggghts::export::export_case(case, dir)?;
    println!(
        "grit: LIGGGHTS deck of '{}' in {}; run it with {}",
        case.case.name,
        dir.display(),
        launcher.display()
    );
    Ok(())
}

#[cfg(not(feature = "liggghts"))]
fn export_liggghts(_case: &Case, _dir: &std::path::Path) -> Result<()> {
    anyhow::bail!(
        "this build has no LIGGGHTS support: build with `cargo build --release --features liggghts` \
         (and apt-get install liggghts libliggghts-dev libopenmpi-dev libclang-dev clang)"
    )
}
