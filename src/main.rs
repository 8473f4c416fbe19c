//! grit command line: thin dispatch onto the library.
use clap::{Parser, Subcommand};

mod cli;

/// grit: CFD-DEM co-simulation of sand production in weak sandstone.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case (default: the embedded mini water case, cases/mini/water.toml).
    Run(cli::run::RunArgs),
    /// List the shipped cases, one line each.
    Cases,
    /// Validation checks against analytic solutions and conservation laws.
    Validate(cli::validate::ValidateArgs),
    /// Benchmarks: seconds per particle-step, time shares.
    Bench(cli::bench::BenchArgs),
    /// Export a case for another program (LIGGGHTS: a standalone input deck).
    Export(cli::export::ExportArgs),
    /// Parameter sweep: each run its own process, K at a time, MPI ranks or a Slurm array.
    Sweep(cli::sweep::SweepArgs),
    /// Stability map of a stage: dt / Rayleigh time, penetrometer speed, inlet velocity, N.
    Stress(cli::stress::StressArgs),
    /// The thesis's figures and tables of a finished run (ring profiles, N_b per class,
    /// produced sand), into RUN_DIR/report/.
    Report(cli::report::ReportArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(a) => cli::run::main(a),
        Command::Cases => cli::cases::main(),
        Command::Validate(a) => cli::validate::main(a),
        Command::Bench(a) => cli::bench::main(a),
        Command::Export(a) => cli::export::main(a),
        Command::Sweep(a) => cli::sweep::main(a),
        Command::Stress(a) => cli::stress::main(a),
        Command::Report(a) => cli::report::main(a),
    };
    if let Err(e) = result {
        eprintln!("error: {}", message(&e));
        std::process::exit(1);
    }
}

/// The error and its causes, each cause once (an I/O error's text is already in grit's own
/// message for it).
fn message(e: &anyhow::Error) -> String {
    let mut m = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !m.contains(&c) {
            m = format!("{m}: {c}");
        }
    }
    m
}
