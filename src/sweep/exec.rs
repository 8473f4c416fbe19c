//! Running one sweep run as its own `grit run` child process, K at a time.
//!
//! Each run gets a fresh directory with its resolved case.toml; the child writes summary.json
//! there (even when it fails), its stdout and stderr go to run.log, and exit.txt records the
//! exit code, wall time and host (the Slurm array script writes the same file), so that the
//! manifest can be rebuilt from the run directories alone (`grit sweep --collect`).
//!
//! A run restarted by `--resume` whose directory holds a checkpoint of the same case goes on
//! from it (`grit run --resume`), so a killed sweep loses at most `output.checkpoint_every`
//! steps of each run under way.
//!
//! Children die with the sweep: each is started with `PR_SET_PDEATHSIG = SIGKILL`, so a sweep
//! killed with SIGKILL leaves no run writing into a directory that `--resume` will redo.
use super::manifest::{results_from_summary, Status};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// One run to execute.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Job {
    pub index: usize,
    pub id: String,
    /// Absolute run directory.
    pub dir: PathBuf,
    pub case_text: String,
    /// `grit run --threads`.
    pub threads: usize,
    /// Kill the run after this many seconds.
    pub timeout_s: Option<f64>,
}

/// What became of a run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Outcome {
    pub index: usize,
    pub status: Status,
    pub reason: String,
    pub exit_code: Option<i32>,
    pub wall_s: Option<f64>,
    pub host: Option<String>,
    pub rank: Option<i32>,
    pub results: BTreeMap<String, f64>,
    pub stages: Vec<String>,
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_sig: libc::c_int) {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Catch SIGINT, SIGTERM and SIGHUP: the sweep then stops its runs, marks them interrupted in
/// the manifest and exits (Slurm's scancel and time limit send SIGTERM; mpirun forwards it).
pub fn install_signal_handlers() {
    for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
        unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
            sa.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(sig, &sa, std::ptr::null_mut());
        }
    }
}

pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// This machine's host name.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "localhost".into())
}

/// Fresh run directory with the resolved case.
pub fn prepare_dir(dir: &Path, case_text: &str) -> std::io::Result<()> {
    if dir.exists() {
        std::fs::remove_dir_all(dir)?;
    }
    std::fs::create_dir_all(dir)?;
    std::fs::write(dir.join("case.toml"), case_text)
}

/// The run directory holds a checkpoint of this very case (`grit run --resume` can go on).
fn resumable(dir: &Path, case_text: &str) -> bool {
    crate::run::checkpoint::path(dir).exists()
        && std::fs::read_to_string(dir.join("case.toml")).is_ok_and(|t| t == case_text)
}

/// exit.txt: `exit_code=N` (or `signal=N`), `wall_ms=N`, `host=NAME`, one per line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExitInfo {
    pub exit_code: Option<i32>,
    pub signal: Option<i32>,
    pub wall_s: Option<f64>,
    pub host: Option<String>,
    /// The sweep stopped the run itself: `timeout` or `interrupt`.
    pub killed_by: Option<Kill>,
}

impl ExitInfo {
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let mut s = String::new();
        if let Some(c) = self.exit_code {
            s.push_str(&format!("exit_code={c}\n"));
        }
        if let Some(c) = self.signal {
            s.push_str(&format!("signal={c}\n"));
        }
        if let Some(w) = self.wall_s {
            s.push_str(&format!("wall_ms={}\n", (w * 1e3).round() as u64));
        }
        if let Some(h) = &self.host {
            s.push_str(&format!("host={h}\n"));
        }
        match self.killed_by {
            Some(Kill::Timeout) => s.push_str("killed_by=timeout\n"),
            Some(Kill::Interrupt) => s.push_str("killed_by=interrupt\n"),
            None => {}
        }
        std::fs::write(dir.join("exit.txt"), s)
    }

    pub fn read(dir: &Path) -> Option<ExitInfo> {
        let text = std::fs::read_to_string(dir.join("exit.txt")).ok()?;
        let mut e = ExitInfo::default();
        for line in text.lines() {
            let Some((k, v)) = line.split_once('=') else {
                continue;
            };
            let v = v.trim();
            match k.trim() {
                "exit_code" => e.exit_code = v.parse().ok(),
                "signal" => e.signal = v.parse().ok(),
                "wall_ms" => e.wall_s = v.parse::<f64>().ok().map(|ms| ms * 1e-3),
                "host" => e.host = Some(v.to_string()),
                "killed_by" => {
                    e.killed_by = match v {
                        "timeout" => Some(Kill::Timeout),
                        "interrupt" => Some(Kill::Interrupt),
                        _ => None,
                    }
                }
                _ => {}
            }
        }
        Some(e)
    }
}

/// The last lines of run.log (the child's stdout and stderr), at most ~600 characters.
pub fn log_tail(dir: &Path) -> String {
    let text = std::fs::read(dir.join("run.log")).unwrap_or_default();
    let text = String::from_utf8_lossy(&text);
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let tail = lines[lines.len().saturating_sub(4)..].join(" | ");
    if tail.len() > 600 {
        let cut = tail
            .char_indices()
            .map(|(i, _)| i)
            .find(|&i| i >= tail.len() - 600)
            .unwrap_or(0);
        format!("...{}", &tail[cut..])
    } else {
        tail
    }
}

/// Why the sweep stopped a child itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kill {
    Timeout,
    Interrupt,
}

/// Read what a finished (or never finished) run left in its directory. `exit` is None when
/// the run has no exit record (it never ran, or is still running, or was lost with its node).
pub fn outcome_from_dir(index: usize, dir: &Path, exit: Option<&ExitInfo>) -> Outcome {
    let summary: Option<serde_json::Value> = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let (results, stages) = summary
        .as_ref()
        .map(results_from_summary)
        .unwrap_or_default();
    let summary_status = summary
        .as_ref()
        .and_then(|s| s.get("status"))
        .and_then(|s| s.as_str())
        .map(str::to_string);
    let tail = log_tail(dir);
    let with_tail = |head: String| {
        if tail.is_empty() {
            head
        } else {
            format!("{head}: {tail}")
        }
    };
    let killed = exit.and_then(|e| e.killed_by);
    let (status, reason) = match (killed, exit) {
        (Some(Kill::Interrupt), _) => (Status::Interrupted, "interrupted: the sweep was stopped".to_string()),
        (Some(Kill::Timeout), _) => (
            Status::Failed,
            format!("timed out: killed after {:.0} s", exit.and_then(|e| e.wall_s).unwrap_or(0.0)),
        ),
        (None, None) => match summary_status.as_deref() {
            None if !dir.join("run.log").exists() => (Status::Pending, String::new()),
            Some("done") => (Status::Done, "done".into()),
            Some(s) if s.starts_with("failed") => (Status::Failed, s.to_string()),
            _ => (
                Status::Interrupted,
                with_tail("no exit record: the run is still going, or was killed (time limit, node failure)".into()),
            ),
        },
        (None, Some(e)) => match (e.exit_code, e.signal, summary_status.as_deref()) {
            (Some(0), _, Some("done")) => (Status::Done, "done".into()),
            (Some(0), _, _) => (Status::Failed, with_tail("exited 0 without a finished summary.json".into())),
            (_, _, Some(s)) if s.starts_with("failed") => (Status::Failed, s.to_string()),
            (Some(c), _, _) => (Status::Failed, with_tail(format!("exit code {c}"))),
            (None, Some(sig), _) => {
                let hint = match sig {
                    9 => " (SIGKILL: out of memory, or killed from outside)",
                    11 => " (SIGSEGV)",
                    6 => " (SIGABRT)",
                    _ => "",
                };
                (Status::Failed, with_tail(format!("killed by signal {sig}{hint}")))
            }
            (None, None, _) => (Status::Failed, with_tail("no exit code recorded".into())),
        },
    };
    Outcome {
        index,
        status,
        reason,
        exit_code: exit.and_then(|e| e.exit_code),
        wall_s: exit.and_then(|e| e.wall_s),
        host: exit.and_then(|e| e.host.clone()),
        rank: None,
        results,
        stages,
    }
}

struct Running {
    job: Job,
    child: Child,
    start: Instant,
    killed: Option<Kill>,
}

/// Up to `slots` child runs at a time on this machine. Poll it from one long-lived thread
/// (the death signal follows the thread that started the child).
pub struct LocalPool {
    exe: PathBuf,
    slots: usize,
    host: String,
    rank: Option<i32>,
    running: Vec<Running>,
    /// Runs that could not even be started, reported at the next poll.
    failed_to_start: Vec<Outcome>,
}

impl LocalPool {
    pub fn new(exe: PathBuf, slots: usize, rank: Option<i32>) -> LocalPool {
        LocalPool {
            exe,
            slots,
            host: host_name(),
            rank,
            running: Vec::new(),
            failed_to_start: Vec::new(),
        }
    }

    pub fn free(&self) -> usize {
        self.slots
            .saturating_sub(self.running.len() + self.failed_to_start.len())
    }

    pub fn busy(&self) -> usize {
        self.running.len() + self.failed_to_start.len()
    }

    pub fn start(&mut self, job: Job) {
        match self.spawn(&job) {
            Ok(child) => self.running.push(Running {
                job,
                child,
                start: Instant::now(),
                killed: None,
            }),
            Err(e) => self.failed_to_start.push(Outcome {
                index: job.index,
                status: Status::Failed,
                reason: format!("could not start the run in {}: {e}", job.dir.display()),
                exit_code: None,
                wall_s: None,
                host: Some(self.host.clone()),
                rank: self.rank,
                results: BTreeMap::new(),
                stages: Vec::new(),
            }),
        }
    }

    fn spawn(&self, job: &Job) -> std::io::Result<Child> {
        let mut cmd = Command::new(&self.exe);
        cmd.arg("run");
        let log = if resumable(&job.dir, &job.case_text) {
            // An interrupted run of the same case: on from its checkpoint (bit-identical to a
            // fresh run, and the work done is kept).
            cmd.arg("--resume").arg(&job.dir);
            let _ = std::fs::remove_file(job.dir.join("exit.txt"));
            std::fs::OpenOptions::new()
                .append(true)
                .create(true)
                .open(job.dir.join("run.log"))?
        } else {
            prepare_dir(&job.dir, &job.case_text)?;
            cmd.arg(job.dir.join("case.toml"))
                .arg("--out")
                .arg(&job.dir);
            std::fs::File::create(job.dir.join("run.log"))?
        };
        cmd.arg("--quiet")
            .arg("--threads")
            .arg(job.threads.max(1).to_string())
            .stdin(Stdio::null())
            .stdout(log.try_clone()?)
            .stderr(log);
        // SAFETY: prctl is async-signal-safe; nothing else runs between fork and exec.
        unsafe {
            cmd.pre_exec(|| {
                if libc::prctl(
                    libc::PR_SET_PDEATHSIG,
                    libc::SIGKILL as libc::c_ulong,
                    0,
                    0,
                    0,
                ) != 0
                {
                    return Err(std::io::Error::last_os_error());
                }
                // The parent may have died between fork and prctl.
                if libc::getppid() == 1 {
                    libc::_exit(1);
                }
                Ok(())
            });
        }
        cmd.spawn()
    }

    /// Runs that have finished since the last poll (and kills those past their timeout).
    pub fn poll(&mut self) -> Vec<Outcome> {
        let mut done = std::mem::take(&mut self.failed_to_start);
        let mut k = 0;
        while k < self.running.len() {
            let r = &mut self.running[k];
            if r.killed.is_none() {
                if let Some(t) = r.job.timeout_s {
                    if r.start.elapsed() > Duration::from_secs_f64(t) {
                        let _ = r.child.kill();
                        r.killed = Some(Kill::Timeout);
                    }
                }
            }
            match r.child.try_wait() {
                Ok(Some(status)) => {
                    let r = self.running.swap_remove(k);
                    done.push(self.finish(r, Some(status)));
                }
                Ok(None) => k += 1,
                Err(_) => {
                    let r = self.running.swap_remove(k);
                    done.push(self.finish(r, None));
                }
            }
        }
        done
    }

    fn finish(&self, r: Running, status: Option<std::process::ExitStatus>) -> Outcome {
        let wall = r.start.elapsed().as_secs_f64();
        let exit = ExitInfo {
            exit_code: status.and_then(|s| s.code()),
            signal: status.and_then(|s| s.signal()),
            wall_s: Some(wall),
            host: Some(self.host.clone()),
            killed_by: r.killed,
        };
        let _ = exit.write(&r.job.dir);
        let mut o = outcome_from_dir(r.job.index, &r.job.dir, Some(&exit));
        o.rank = self.rank;
        o
    }

    /// Kill every running child and report them interrupted.
    pub fn abort(&mut self) -> Vec<Outcome> {
        for r in &mut self.running {
            let _ = r.child.kill();
            r.killed = Some(Kill::Interrupt);
        }
        let mut out = std::mem::take(&mut self.failed_to_start);
        for mut r in std::mem::take(&mut self.running) {
            let status = r.child.wait().ok();
            out.push(self.finish(r, status));
        }
        out
    }
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn exit_info_round_trips() {
        let d = tempfile::tempdir().unwrap();
        let e = ExitInfo {
            exit_code: Some(1),
            signal: None,
            wall_s: Some(2.5),
            host: Some("node7".into()),
            killed_by: Some(Kill::Timeout),
        };
        e.write(d.path()).unwrap();
        assert_eq!(ExitInfo::read(d.path()), Some(e));
    }

    #[test]
    fn outcome_reads_failure_from_summary_then_log() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path();
        assert_eq!(outcome_from_dir(0, p, None).status, Status::Pending);
        std::fs::write(
            p.join("run.log"),
            "line 1\nerror: bad.toml: material.restitution = 0: must be in (0, 1]\n",
        )
        .unwrap();
        let exit = ExitInfo {
            exit_code: Some(1),
            ..Default::default()
        };
        let o = outcome_from_dir(0, p, Some(&exit));
        assert_eq!(o.status, Status::Failed);
        assert!(
            o.reason.contains("exit code 1") && o.reason.contains("must be in (0, 1]"),
            "{}",
            o.reason
        );
        std::fs::write(
            p.join("summary.json"),
            r#"{"status": "failed: run unstable", "stages": []}"#,
        )
        .unwrap();
        let o = outcome_from_dir(0, p, Some(&exit));
        assert_eq!(o.reason, "failed: run unstable");
        std::fs::write(
            p.join("summary.json"),
            r#"{"status": "running", "stages": []}"#,
        )
        .unwrap();
        assert_eq!(outcome_from_dir(0, p, None).status, Status::Interrupted);
        let exit = ExitInfo {
            signal: Some(9),
            ..Default::default()
        };
        assert!(outcome_from_dir(0, p, Some(&exit))
            .reason
            .contains("signal 9"));
    }
}
