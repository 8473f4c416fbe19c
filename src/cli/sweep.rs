use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use grit::sweep::exec::{install_signal_handlers, LocalPool};
use grit::sweep::manifest::json_cell;
use grit::sweep::runner::{cores, finish, open_manifest, run_sweep, Executor, SweepOptions};
use grit::sweep::slurm::{collect, write_array_job, SlurmOptions};
use grit::sweep::spec::PlotSpec;
use grit::sweep::{Manifest, Status, Sweep};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct SweepArgs {
    /// Sweep file (TOML): a base case and parameter axes (docs/sweeps.md).
    pub sweep: Option<PathBuf>,
    /// Sweep directory (default: sweeps/<sweep name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Runs at a time (default: the number of cores; per rank under MPI).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Threads of each run, `grit run --threads` (default: cores / jobs, at least 1).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Finish a sweep directory: skip done runs, rerun failed and interrupted ones.
    #[arg(long)]
    pub resume: bool,
    /// Kill a run after this many seconds (it is recorded as failed).
    #[arg(long, value_name = "SECONDS")]
    pub run_timeout: Option<f64>,
    /// Write a Slurm array job (one task per run not done) instead of running.
    #[arg(long)]
    pub slurm: bool,
    /// Rebuild the manifest, summary.csv and plot from the run directories (after --slurm).
    #[arg(long, conflicts_with_all = ["slurm", "resume"])]
    pub collect: bool,
    /// List the runs and their parameters; run nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Axis on the plot's x axis (default: the sweep file's plot.x, or the first axis).
    #[arg(long)]
    pub plot_x: Option<String>,
    /// Result on the plot's y axis (default: plot.y, or final.porosity).
    #[arg(long)]
    pub plot_y: Option<String>,
    /// No line per finished run.
    #[arg(long)]
    pub quiet: bool,
}

fn absolute(p: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(p).with_context(|| format!("When creating {}", p.display()))?;
    p.canonicalize()
        .with_context(|| format!("When resolving {}", p.display()))
}

fn apply_plot_args(a: &SweepArgs, axes: &[String], plot: &mut Option<PlotSpec>) -> Result<()> {
    if a.plot_x.is_none() && a.plot_y.is_none() {
        return Ok(());
    }
    let x = a
        .plot_x
        .clone()
        .or_else(|| plot.as_ref().map(|p| p.x.clone()))
        .or_else(|| axes.first().cloned())
        .unwrap_or_default();
    if !axes.contains(&x) {
        bail!("--plot-x {x}: not one of the axes ({})", axes.join(", "));
    }
    let y = a
        .plot_y
        .clone()
        .or_else(|| plot.as_ref().map(|p| p.y.clone()))
        .unwrap_or_else(|| "final.porosity".into());
    *plot = Some(PlotSpec { x, y });
    Ok(())
}

fn report(m: &Manifest, out: &Path, png: Option<PathBuf>) {
    eprintln!("grit sweep: {} in {}", m.tally(), out.display());
    eprintln!("  manifest.json, manifest.csv, summary.csv");
    match png {
        Some(p) => {
            let (x, y) = match &m.plot {
                Some(p) => (p.x.clone(), p.y.clone()),
                None => ("the first axis".into(), grit::sweep::plot::default_y(m)),
            };
            eprintln!("  {} ({y} against {x})", p.display())
        }
        None => eprintln!("  no plot: no finished run has the plotted result"),
    }
}

/// The sweep file, read, with the plot choice of the command line applied.
fn load(a: &SweepArgs) -> Result<(PathBuf, Sweep)> {
    let file = a
        .sweep
        .clone()
        .ok_or_else(|| anyhow!("give a sweep file (grit sweep SWEEP.toml)"))?;
    let mut sweep = Sweep::load(&file)?;
    let axes: Vec<String> = sweep.axes.iter().map(|x| x.key.clone()).collect();
    apply_plot_args(a, &axes, &mut sweep.plot)?;
    Ok((file, sweep))
}

fn out_dir(a: &SweepArgs, sweep: &Sweep) -> Result<PathBuf> {
    absolute(
        &a.out
            .clone()
            .unwrap_or_else(|| PathBuf::from("sweeps").join(&sweep.name)),
    )
}

pub fn main(a: SweepArgs) -> Result<()> {
    if a.jobs == Some(0) {
        bail!("--jobs 0: must be >= 1");
    }
    if a.threads == Some(0) {
        bail!("--threads 0: must be >= 1");
    }
    if a.collect {
        let out = match (&a.out, &a.sweep) {
            (Some(o), _) => o.clone(),
            (None, Some(s)) => PathBuf::from("sweeps").join(Sweep::load(s)?.name),
            (None, None) => bail!("--collect needs --out DIR (or the sweep file)"),
        };
        let mut m = collect(&out)?;
        if let Some(s) = &a.sweep {
            m.check_matches(&Sweep::load(s)?, &out)?;
        }
        let axes: Vec<String> = m.axes.iter().map(|x| x.key.clone()).collect();
        apply_plot_args(&a, &axes, &mut m.plot)?;
        let png = finish(&mut m, &out)?;
        report(&m, &out, png);
        return Ok(());
    }
    let ranks = grit::sweep::launcher_size();
    if ranks > 1 && !a.slurm && !a.dry_run {
        return mpi_main(&a, ranks);
    }
    let (file, sweep) = load(&a)?;

    if a.dry_run {
        println!(
            "{} runs ({:?} of {} axes), base {}",
            sweep.runs.len(),
            sweep.mode,
            sweep.axes.len(),
            sweep.base.display()
        );
        for r in &sweep.runs {
            let p: Vec<String> = r
                .params
                .iter()
                .map(|(k, v)| format!("{k} = {}", json_cell(v)))
                .collect();
            println!("{}  {}", r.id, p.join(", "));
        }
        return Ok(());
    }
    let out = out_dir(&a, &sweep)?;
    let exe = std::env::current_exe().context("When finding the grit executable")?;

    if a.slurm {
        let mut m = open_manifest(&sweep, &out, a.resume)?;
        if a.resume {
            // What finished since the last submission counts as done.
            let fresh = collect(&out)?;
            for (r, f) in m.runs.iter_mut().zip(fresh.runs) {
                if f.status == Status::Done {
                    *r = f;
                }
            }
        }
        let cpus = a.threads.or(sweep.slurm.cpus_per_task).unwrap_or(1);
        let (script, n) = write_array_job(
            &sweep,
            &mut m,
            &SlurmOptions {
                out: out.clone(),
                exe,
                max_parallel: a.jobs,
                cpus_per_task: cpus,
            },
        )?;
        eprintln!(
            "grit sweep: wrote {} ({n} array tasks, {cpus} CPUs each)",
            script.display()
        );
        eprintln!("  submit:  sbatch {}", script.display());
        eprintln!("  collect: grit sweep --collect --out {}", out.display());
        return Ok(());
    }

    let jobs = a.jobs.unwrap_or_else(cores);
    let opts = SweepOptions {
        out: out.clone(),
        resume: a.resume,
        threads: a.threads.unwrap_or((cores() / jobs).max(1)),
        timeout_s: a.run_timeout,
        quiet: a.quiet,
    };
    install_signal_handlers();
    let manifest = open_manifest(&sweep, &out, a.resume)?;
    let mut pool = LocalPool::new(exe, jobs, None);
    let mut execs: [&mut dyn Executor; 1] = [&mut pool];
    let rep = run_sweep(&sweep, manifest, &opts, &mut execs)?;
    let png = out.join("sweep.png");
    report(&rep.manifest, &out, png.exists().then_some(png));
    eprintln!(
        "  {:.1} s for {} runs at {} a time",
        rep.wall_s, rep.started, jobs
    );
    if rep.interrupted {
        bail!(
            "sweep interrupted ({} runs interrupted); finish it with: grit sweep {} --out {} --resume",
            rep.manifest.count(Status::Interrupted),
            file.display(),
            out.display()
        );
    }
    Ok(())
}

#[cfg(not(feature = "mpi"))]
fn mpi_main(_a: &SweepArgs, ranks: usize) -> Result<()> {
    bail!(
        "started by an MPI launcher with {ranks} ranks, but this grit was built without MPI: every rank would run the whole sweep. Build with `cargo build --release --features mpi` (needs libopenmpi-dev), or run `grit sweep` without mpirun"
    )
}

#[cfg(feature = "mpi")]
fn mpi_main(a: &SweepArgs, _ranks: usize) -> Result<()> {
    use grit::sweep::mpi::{local_ranks, worker, WorkerRanks};
    use mpi::traits::*;
    let universe = mpi::initialize().ok_or_else(|| anyhow!("MPI was initialised twice"))?;
    let world = universe.world();
    let rank = world.rank();
    let jobs = a.jobs.unwrap_or_else(|| (cores() / local_ranks()).max(1));
    let threads = a
        .threads
        .unwrap_or((cores() / (jobs * local_ranks())).max(1));
    install_signal_handlers();
    let exe = std::env::current_exe().context("When finding the grit executable")?;
    let pool = LocalPool::new(exe, jobs, Some(rank));
    if rank != 0 {
        // A worker needs neither the sweep file nor the sweep directory: rank 0 sends each
        // run's case and directory, and the worker sends the outcome back.
        worker(&world, pool);
        return Ok(());
    }
    let mut pool = pool;
    // Rank 0 reads the sweep; if that fails, it lets the workers go before failing.
    let setup = || -> Result<_> {
        let (file, sweep) = load(a)?;
        let out = out_dir(a, &sweep)?;
        let manifest = open_manifest(&sweep, &out, a.resume)?;
        Ok((file, sweep, out, manifest))
    };
    let (_file, sweep, out, manifest) = match setup() {
        Ok(x) => x,
        Err(e) => {
            WorkerRanks::new(&world).shutdown();
            return Err(e);
        }
    };
    let (sweep, out) = (&sweep, out.as_path());
    let opts = SweepOptions {
        out: out.to_path_buf(),
        resume: a.resume,
        threads,
        timeout_s: a.run_timeout,
        quiet: a.quiet,
    };
    if !a.quiet {
        eprintln!(
            "grit sweep: MPI, {} ranks x {jobs} runs at a time",
            world.size()
        );
    }
    let mut remote = WorkerRanks::new(&world);
    let rep = {
        let mut execs: [&mut dyn Executor; 2] = [&mut pool, &mut remote];
        run_sweep(sweep, manifest, &opts, &mut execs)
    };
    remote.shutdown();
    let rep = rep?;
    let png = out.join("sweep.png");
    report(&rep.manifest, out, png.exists().then_some(png));
    eprintln!(
        "  {:.1} s for {} runs on {} ranks",
        rep.wall_s,
        rep.started,
        world.size()
    );
    if rep.interrupted {
        // Said here too: mpirun may stop forwarding output once the ranks finalise.
        let hint = format!(
            "sweep interrupted ({} runs interrupted); finish it with --resume (same mpirun line, or without mpirun)",
            rep.manifest.count(Status::Interrupted)
        );
        eprintln!("grit sweep: {hint}");
        bail!(hint);
    }
    Ok(())
}
