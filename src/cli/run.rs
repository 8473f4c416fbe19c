use anyhow::Result;
use clap::Args;
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(Args)]
pub struct RunArgs {
    /// Case file (TOML), or an interFoam case directory (system/controlDict; a fluid-only run,
    /// e.g. OpenFOAM's damBreak tutorial); without it the embedded mini water case
    /// (perforation, then production).
    pub case: Option<PathBuf>,
    /// Output directory (default: runs/<case name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: the case's dem.threads, 0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// No progress bar or progress lines.
    #[arg(long)]
    pub quiet: bool,
    /// Continue the run whose output directory (with its checkpoint.bin) this is.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["case", "out"])]
    pub resume: Option<PathBuf>,
    /// Go on from the end state of a finished run of a case this one begins with (its
    /// sample.bin): the stages that run did are not run again.
    #[arg(long, value_name = "DIR", conflicts_with = "resume")]
    pub from: Option<PathBuf>,
    /// Set a key of the case, KEY=VALUE (repeatable): e.g. --set case.seed=2,
    /// --set fluid.mesh_follows_wall=true, --set stages.5.duration=1e-3 (0-based). An
    /// interFoam case directory takes backend.fluid=native|openfoam only.
    #[arg(long = "set", value_name = "KEY=VALUE", conflicts_with = "resume")]
    pub settings: Vec<String>,
}

pub fn main(a: RunArgs) -> Result<()> {
    let start = std::time::Instant::now();
    let progress = std::io::stderr().is_terminal();
    if let Some(dir) = &a.resume {
        let s = grit::run::resume(dir, a.threads, progress, a.quiet)?;
        done(&s, dir, start);
        return Ok(());
    }
    if let Some(dir) = a.case.as_deref().filter(|d| d.is_dir()) {
        if !grit::foam_case::is_foam_case(dir) {
            anyhow::bail!(
                "{} is a directory without system/controlDict: give a case file (TOML) or an \
                 interFoam case directory",
                dir.display()
            );
        }
        return foam_case(dir, &a, progress, start);
    }
    let (case, origin) = super::case_or_default(a.case.as_deref(), &a.settings)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&case.case.name));
    let opts = grit::run::RunOptions {
        out: out.clone(),
        threads: a.threads,
        progress,
        quiet: a.quiet,
    };
    let s = match &a.from {
        Some(dir) => grit::run::run_from_sample(&case, &origin, &opts, dir)?,
        None => grit::run::run(&case, &origin, &opts)?,
    };
    done(&s, &out, start);
    Ok(())
}

/// The end line: the wall-clock time of this invocation (a run that went on from another's
/// sample lists that run's stages in summary.json too, a resumed one its time before the kill).
fn done(s: &grit::run::RunSummary, out: &std::path::Path, start: std::time::Instant) {
    eprintln!(
        "grit: done in {:.1} s ({:.3e} s per particle-step); summary.json, rings.csv and vtk/ in {}",
        start.elapsed().as_secs_f64(),
        s.seconds_per_particle_step,
        out.display()
    );
}

/// A fluid-only run of an interFoam case directory.
fn foam_case(
    dir: &std::path::Path,
    a: &RunArgs,
    progress: bool,
    start: std::time::Instant,
) -> Result<()> {
    let mut engine = grit::case::FluidEngine::Native;
    for s in &a.settings {
        engine = match s.as_str() {
            "backend.fluid=native" => grit::case::FluidEngine::Native,
            "backend.fluid=openfoam" => grit::case::FluidEngine::Openfoam,
            _ => anyhow::bail!(
                "--set {s}: an interFoam case directory takes --set backend.fluid=native or \
                 --set backend.fluid=openfoam only; change the case's dictionaries for the rest"
            ),
        };
    }
    let case = grit::foam_case::read_case(dir)?;
    let name = dir
        .canonicalize()
        .ok()
        .and_then(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_else(|| "foam-case".into());
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(name));
    let m = &case.setup.mesh;
    eprintln!(
        "grit: interFoam case {}: {} cells, to t = {} s, {} fluid, output in {}",
        dir.display(),
        m.n_cells(),
        case.run.end,
        engine,
        out.display()
    );
    for n in &case.notes {
        eprintln!("  note: {n}");
    }
    let opts = grit::run::RunOptions {
        out: out.clone(),
        threads: a.threads,
        progress,
        quiet: a.quiet,
    };
    let s = grit::run::fluid_case::run_foam_case(&case, engine, &opts, |_| Ok(()))?;
    eprintln!(
        "grit: done in {:.1} s: {} steps to t = {} s; phase 1 volume {:.6e} -> {:.6e} m^3; \
         fluid.csv and fluid.pvd in {}",
        start.elapsed().as_secs_f64(),
        s.steps,
        s.time,
        s.phase1_volume.0,
        s.phase1_volume.1,
        out.display()
    );
    Ok(())
}
