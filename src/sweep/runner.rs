//! The sweep loop: hand runs to executors (local child processes, MPI ranks), record each
//! outcome in the manifest as it arrives, stop cleanly on a signal, and write the summary
//! table and plot at the end.
use super::exec::{interrupted, Job, LocalPool, Outcome};
use super::manifest::{Manifest, Status};
use super::plot;
use super::spec::Sweep;
use crate::error::{GritError, Result};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Something that runs jobs: a local pool of child processes, or the worker ranks of an MPI
/// job. Polled from the sweep's main thread.
pub trait Executor {
    /// Runs it can take now.
    fn free(&self) -> usize;
    /// Runs it has in flight.
    fn busy(&self) -> usize;
    fn start(&mut self, job: Job);
    /// Outcomes that arrived since the last poll.
    fn poll(&mut self) -> Vec<Outcome>;
    /// Stop everything in flight; the outcomes (interrupted) come back.
    fn abort(&mut self) -> Vec<Outcome>;
}

impl Executor for LocalPool {
    fn free(&self) -> usize {
        LocalPool::free(self)
    }
    fn busy(&self) -> usize {
        LocalPool::busy(self)
    }
    fn start(&mut self, job: Job) {
        LocalPool::start(self, job)
    }
    fn poll(&mut self) -> Vec<Outcome> {
        LocalPool::poll(self)
    }
    fn abort(&mut self) -> Vec<Outcome> {
        LocalPool::abort(self)
    }
}

#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Sweep directory (absolute).
    pub out: PathBuf,
    pub resume: bool,
    /// `grit run --threads` for every run.
    pub threads: usize,
    pub timeout_s: Option<f64>,
    /// No line per finished run.
    pub quiet: bool,
}

/// Number of cores of this machine.
pub fn cores() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// Open the manifest of a sweep directory: a new one, or with `resume` the one there (runs
/// found "running" were cut off with the sweep and become "interrupted").
pub fn open_manifest(sweep: &Sweep, out: &Path, resume: bool) -> Result<Manifest> {
    let path = out.join("manifest.json");
    if path.exists() {
        if !resume {
            return Err(GritError::CaseFile {
                path: path.display().to_string(),
                message: "this sweep directory already has a manifest: add --resume to finish it, or give another --out".into(),
            });
        }
        let mut m = Manifest::load(out)?;
        m.check_matches(sweep, out)?;
        // The sweep file may have a new plot choice.
        m.plot = sweep.plot.clone();
        for r in &mut m.runs {
            if r.status == Status::Running {
                r.status = Status::Interrupted;
                r.reason = "interrupted: the sweep stopped while this run was going".into();
            }
        }
        Ok(m)
    } else {
        std::fs::create_dir_all(out)
            .map_err(|e| GritError::io(format!("When creating {}", out.display()), e))?;
        Ok(Manifest::new(sweep))
    }
}

/// Record an outcome in the manifest.
pub fn record(m: &mut Manifest, o: Outcome) {
    if let Some(r) = m.runs.get_mut(o.index) {
        r.status = o.status;
        r.reason = o.reason;
        r.exit_code = o.exit_code;
        r.wall_s = o.wall_s;
        r.host = o.host;
        r.rank = o.rank;
        r.results = o.results;
        r.stages = o.stages;
    }
}

/// How a sweep ended.
#[derive(Debug)]
pub struct SweepReport {
    pub manifest: Manifest,
    pub interrupted: bool,
    pub wall_s: f64,
    /// Runs started in this invocation.
    pub started: usize,
}

fn describe(m: &Manifest, index: usize) -> String {
    let r = &m.runs[index];
    m.axes
        .iter()
        .map(|a| {
            format!(
                "{} = {}",
                a.key,
                r.params
                    .get(&a.key)
                    .map(super::manifest::json_cell)
                    .unwrap_or_default()
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Rewrites the manifest whenever a run starts or ends, but spends at most about a tenth of
/// the time writing: a write that took 0.1 ms may follow the last at once, one of a 100 000
/// run manifest that took 0.5 s waits 5 s. What waits is written at the next chance, on an
/// interrupt and at the end; a SIGKILL meanwhile loses only "running" marks, and --resume
/// reruns what is not recorded done either way.
#[derive(Default)]
struct Writer {
    last: Option<Instant>,
    cost: Duration,
    dirty: bool,
}

impl Writer {
    fn write(&mut self, m: &mut Manifest, out: &Path, force: bool) -> Result<()> {
        let due = self.last.is_none_or(|t| t.elapsed() >= self.cost * 10);
        if force || due {
            let t = Instant::now();
            m.write(out)?;
            self.cost = t.elapsed();
            self.last = Some(Instant::now());
            self.dirty = false;
        } else {
            self.dirty = true;
        }
        Ok(())
    }
    fn flush(&mut self, m: &mut Manifest, out: &Path) -> Result<()> {
        if self.dirty {
            self.write(m, out, false)?;
        }
        Ok(())
    }
}

/// Run every run of the manifest that is not done, on the given executors.
pub fn run_sweep(
    sweep: &Sweep,
    mut manifest: Manifest,
    opts: &SweepOptions,
    executors: &mut [&mut dyn Executor],
) -> Result<SweepReport> {
    let t0 = Instant::now();
    let out = &opts.out;
    let mut queue: VecDeque<usize> = manifest
        .runs
        .iter()
        .filter(|r| r.status != Status::Done)
        .map(|r| r.index)
        .collect();
    let total = queue.len();
    let skipped = manifest.runs.len() - total;
    if !opts.quiet {
        eprintln!(
            "grit sweep: {} runs in {}{}",
            manifest.runs.len(),
            out.display(),
            if skipped > 0 {
                format!(" ({skipped} done before, {total} to run)")
            } else {
                String::new()
            }
        );
    }
    let mut writer = Writer::default();
    writer.write(&mut manifest, out, true)?;
    let mut finished = 0;
    let mut started = 0;
    let mut was_interrupted = false;
    loop {
        if interrupted() {
            was_interrupted = true;
            for ex in executors.iter_mut() {
                for o in ex.abort() {
                    record(&mut manifest, o);
                }
            }
            manifest.write(out)?;
            break;
        }
        let mut changed = false;
        // Fill free slots, executor by executor.
        for ex in executors.iter_mut() {
            while ex.free() > 0 {
                let Some(i) = queue.pop_front() else { break };
                let run = &sweep.runs[i];
                let job = Job {
                    index: i,
                    id: run.id.clone(),
                    dir: out.join(&manifest.runs[i].dir),
                    case_text: run.case_text.clone(),
                    threads: opts.threads,
                    timeout_s: opts.timeout_s,
                };
                let rec = &mut manifest.runs[i];
                rec.status = Status::Running;
                rec.reason = String::new();
                rec.attempts += 1;
                ex.start(job);
                started += 1;
                changed = true;
            }
        }
        if changed {
            writer.write(&mut manifest, out, false)?;
        }
        let mut got = Vec::new();
        for ex in executors.iter_mut() {
            got.extend(ex.poll());
        }
        for o in got {
            finished += 1;
            if !opts.quiet {
                let r = &manifest.runs[o.index];
                eprintln!(
                    "grit sweep: [{finished}/{total}] {} {} in {:.1} s ({}){}",
                    r.id,
                    o.status.as_str(),
                    o.wall_s.unwrap_or(0.0),
                    describe(&manifest, o.index),
                    if o.status == Status::Done {
                        String::new()
                    } else {
                        format!(": {}", o.reason)
                    }
                );
            }
            record(&mut manifest, o);
            writer.write(&mut manifest, out, false)?;
        }
        writer.flush(&mut manifest, out)?;
        let busy: usize = executors.iter().map(|e| e.busy()).sum();
        if queue.is_empty() && busy == 0 {
            break;
        }
        if !queue.is_empty() && busy == 0 && executors.iter().all(|e| e.free() == 0) {
            return Err(GritError::Backend {
                backend: "sweep".into(),
                message: format!("{} runs left and no executor can take them", queue.len()),
            });
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    finish(&mut manifest, out)?;
    Ok(SweepReport {
        manifest,
        interrupted: was_interrupted,
        wall_s: t0.elapsed().as_secs_f64(),
        started,
    })
}

/// The sweep-wide outputs: manifest, summary.csv and the plot (sweep.png).
pub fn finish(m: &mut Manifest, out: &Path) -> Result<Option<PathBuf>> {
    m.write(out)?;
    super::manifest::write_atomic(&out.join("summary.csv"), &m.summary_csv())?;
    plot::plot_manifest(m, &out.join("sweep.png"))
}
