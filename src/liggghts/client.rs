//! grit's side of the worker: spawns `grit-liggghts-worker`, sends requests, and turns the
//! worker's death (a LIGGGHTS error calls exit(1) or MPI_Abort) into a [`GritError`] that
//! carries LIGGGHTS's message, the stage, the command and the log tail.
use super::protocol::{op, Reader, Writer, ERR, OK};
use crate::error::{GritError, Result};
use std::collections::VecDeque;
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

const BACKEND: &str = "liggghts";
const TAIL_LINES: usize = 40;

fn backend_err(message: impl Into<String>) -> GritError {
    GritError::Backend {
        backend: BACKEND.into(),
        message: message.into(),
    }
}

/// The worker binary: `GRIT_LIGGGHTS_WORKER`, else next to the running executable (or one
/// folder up, for test binaries in target/<profile>/deps), else where cargo built it.
pub fn worker_path() -> Result<PathBuf> {
    const NAME: &str = "grit-liggghts-worker";
    if let Some(p) = std::env::var_os("GRIT_LIGGGHTS_WORKER") {
        return Ok(PathBuf::from(p));
    }
    let mut candidates = Vec::new();
    if let Ok(exe) = std::env::current_exe() {
        if let Some(d) = exe.parent() {
            candidates.push(d.join(NAME));
            if let Some(up) = d.parent() {
                candidates.push(up.join(NAME));
            }
        }
    }
    candidates.push(Path::new(env!("GRIT_PROFILE_DIR")).join(NAME));
    candidates.into_iter().find(|p| p.exists()).ok_or_else(|| {
        backend_err(format!(
            "{NAME} not found next to grit or in {}: build it with `cargo build --features liggghts` \
             or set GRIT_LIGGGHTS_WORKER",
            env!("GRIT_PROFILE_DIR")
        ))
    })
}

/// A running worker with one LIGGGHTS instance (on one or many MPI ranks).
pub struct Worker {
    child: Child,
    to: BufWriter<Box<dyn Write>>,
    from: BufReader<Box<dyn Read>>,
    stderr_tail: Arc<Mutex<VecDeque<String>>>,
    stderr_thread: Option<JoinHandle<()>>,
    log_path: PathBuf,
    /// Folder of rank 0's socket (ranks > 1), removed with the worker.
    _socket_dir: Option<tempfile::TempDir>,
    /// Stage name reported with errors (set by the driver).
    pub stage: String,
    last_request: String,
    dead: Option<String>,
}

/// How the worker is started on `ranks` MPI ranks: `GRIT_MPIRUN` with `{ranks}` replaced
/// (e.g. `srun -n {ranks}` in a Slurm allocation, `mpirun -np {ranks} --hostfile hosts`),
/// else `mpirun -np {ranks} --oversubscribe` (and `--allow-run-as-root` as root).
pub fn launcher(ranks: usize) -> Vec<String> {
    let template = std::env::var("GRIT_MPIRUN").unwrap_or_else(|_| {
        let root = if unsafe { libc::geteuid() } == 0 {
            " --allow-run-as-root"
        } else {
            ""
        };
        format!("mpirun -np {{ranks}} --oversubscribe{root}")
    });
    template
        .split_whitespace()
        .map(|w| w.replace("{ranks}", &ranks.to_string()))
        .collect()
}

/// Seconds grit waits for rank 0 of a launched worker to connect.
const CONNECT_TIMEOUT_S: u64 = 300;

impl Worker {
    /// Starts the worker on `ranks` MPI ranks (1: a plain process) and opens LIGGGHTS with
    /// its log in `log_path` (`-log log_path -echo log`; screen output goes to the worker's
    /// stderr, kept as a tail and copied to `log_path` + ".stderr").
    pub fn spawn(log_path: &Path, ranks: usize) -> Result<Worker> {
        let exe = worker_path()?;
        let socket_dir = if ranks > 1 {
            Some(
                tempfile::Builder::new()
                    .prefix("grit-")
                    .tempdir()
                    .map_err(|e| {
                        backend_err(format!("cannot make a folder for the worker's socket: {e}"))
                    })?,
            )
        } else {
            None
        };
        let socket = socket_dir.as_ref().map(|d| d.path().join("worker.sock"));
        let listener = match &socket {
            Some(p) => Some(
                UnixListener::bind(p)
                    .map_err(|e| backend_err(format!("cannot listen on {}: {e}", p.display())))?,
            ),
            None => None,
        };
        let mut cmd = match &socket {
            Some(p) => {
                let words = launcher(ranks);
                let mut c = Command::new(&words[0]);
                c.args(&words[1..]).arg(&exe).arg("--connect").arg(p);
                c
            }
            None => Command::new(&exe),
        };
        let mut child = cmd
            .stdin(if socket.is_some() {
                Stdio::null()
            } else {
                Stdio::piped()
            })
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| {
                let what = match &socket {
                    Some(_) => format!(
                        "the MPI launcher `{}` for backend.dem_ranks = {ranks}: {e} (apt-get install openmpi-bin, or set GRIT_MPIRUN)",
                        launcher(ranks).join(" ")
                    ),
                    None => format!("{}: {e}", exe.display()),
                };
                backend_err(format!("cannot start {what}"))
            })?;
        let stderr = child.stderr.take().unwrap();
        let tail = Arc::new(Mutex::new(VecDeque::new()));
        let tail2 = tail.clone();
        let copy_path = PathBuf::from(format!("{}.stderr", log_path.display()));
        let stderr_thread = std::thread::spawn(move || {
            let mut copy = std::fs::File::create(copy_path).ok();
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if let Some(f) = copy.as_mut() {
                    let _ = writeln!(f, "{line}");
                }
                let mut t = tail2.lock().unwrap();
                if t.len() == TAIL_LINES {
                    t.pop_front();
                }
                t.push_back(line);
            }
        });
        let stdout = child.stdout.take().unwrap();
        let stdin = child.stdin.take();
        let mut w = Worker {
            // placeholders until rank 0 has connected (ranks > 1)
            to: BufWriter::new(Box::new(std::io::sink())),
            from: BufReader::new(Box::new(std::io::empty())),
            child,
            stderr_tail: tail,
            stderr_thread: Some(stderr_thread),
            log_path: log_path.to_path_buf(),
            _socket_dir: socket_dir,
            stage: "start".into(),
            last_request: "start-up".into(),
            dead: None,
        };
        match listener {
            Some(l) => {
                let s = w.accept(&l)?;
                let read = s
                    .try_clone()
                    .map_err(|e| backend_err(format!("worker socket: {e}")))?;
                w.from = BufReader::new(Box::new(read));
                w.to = BufWriter::new(Box::new(s));
                // mpirun's stdout is the ranks' stdout: keep it drained
                std::thread::spawn(move || {
                    let _ = std::io::copy(&mut BufReader::new(stdout), &mut std::io::sink());
                });
            }
            None => {
                w.from = BufReader::new(Box::new(stdout));
                w.to = BufWriter::new(Box::new(stdin.unwrap()));
            }
        }
        let args: Vec<String> = [
            "liggghts",
            "-log",
            &log_path.display().to_string(),
            "-echo",
            "log",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        w.request(Writer::new(op::OPEN).strs(&args), "open LIGGGHTS")?;
        Ok(w)
    }

    /// Rank 0's connection, or the launcher's failure in words.
    fn accept(&mut self, listener: &UnixListener) -> Result<UnixStream> {
        listener
            .set_nonblocking(true)
            .map_err(|e| backend_err(format!("worker socket: {e}")))?;
        let t0 = Instant::now();
        loop {
            match listener.accept() {
                Ok((s, _)) => {
                    s.set_nonblocking(false)
                        .map_err(|e| backend_err(format!("worker socket: {e}")))?;
                    return Ok(s);
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
                Err(e) => return Err(backend_err(format!("worker socket: {e}"))),
            }
            if let Ok(Some(_)) = self.child.try_wait() {
                return Err(self.died());
            }
            if t0.elapsed().as_secs() > CONNECT_TIMEOUT_S {
                let _ = self.child.kill();
                self.last_request = format!(
                    "start-up (rank 0 did not connect within {CONNECT_TIMEOUT_S} s: it must run on grit's node)"
                );
                return Err(self.died());
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }

    pub fn log_path(&self) -> &Path {
        &self.log_path
    }

    /// Sends one request; a worker that dies on it gives the error with LIGGGHTS's message.
    pub fn request(&mut self, w: Writer, what: &str) -> Result<Reader> {
        if let Some(d) = &self.dead {
            return Err(backend_err(format!("the LIGGGHTS worker is gone: {d}")));
        }
        self.last_request = what.to_string();
        let reply = w
            .send(&mut self.to)
            .and_then(|_| Reader::recv(&mut self.from));
        match reply {
            Ok(Some(mut r)) => match r.u8() {
                Ok(OK) => Ok(r),
                Ok(ERR) => Err(backend_err(format!(
                    "in stage '{}', {}: {}",
                    self.stage,
                    what,
                    r.str().unwrap_or_default()
                ))),
                _ => Err(self.died()),
            },
            _ => Err(self.died()),
        }
    }

    /// The worker is gone: collect its status, LIGGGHTS's error line and the log tail.
    fn died(&mut self) -> GritError {
        let status = self
            .child
            .wait()
            .map(|s| s.to_string())
            .unwrap_or_else(|e| format!("unknown status ({e})"));
        if let Some(t) = self.stderr_thread.take() {
            let _ = t.join();
        }
        let stderr: Vec<String> = self.stderr_tail.lock().unwrap().iter().cloned().collect();
        let log = String::from_utf8_lossy(&std::fs::read(&self.log_path).unwrap_or_default())
            .into_owned();
        let log_tail: Vec<&str> = {
            let lines: Vec<&str> = log.lines().collect();
            lines[lines.len().saturating_sub(TAIL_LINES)..].to_vec()
        };
        let error_line = stderr
            .iter()
            .map(|s| s.as_str())
            .chain(log_tail.iter().copied())
            .find(|l| l.contains("ERROR"))
            .unwrap_or("(no ERROR line; see the log tail)")
            .to_string();
        let msg = format!(
            "LIGGGHTS stopped ({status}) in stage '{}' during {}: {}\n--- last lines of {} ---\n{}\n--- worker stderr ---\n{}",
            self.stage,
            self.last_request,
            error_line.trim(),
            self.log_path.display(),
            log_tail.join("\n"),
            stderr.join("\n")
        );
        self.dead = Some(error_line);
        backend_err(msg)
    }

    /// LIGGGHTS input commands, in order.
    pub fn commands(&mut self, cmds: &[String]) -> Result<()> {
        let what = match cmds {
            [one] => format!("`{one}`"),
            _ => format!(
                "{} commands ending with `{}`",
                cmds.len(),
                cmds.last().map(|s| s.as_str()).unwrap_or("")
            ),
        };
        self.request(Writer::new(op::COMMANDS).strs(cmds), &what)
            .map(|_| ())
    }

    pub fn command(&mut self, cmd: &str) -> Result<()> {
        self.commands(&[cmd.to_string()])
    }

    pub fn global(&mut self, name: &str) -> Result<f64> {
        let mut r = self.request(
            Writer::new(op::GLOBAL).str(name),
            &format!("reading global {name}"),
        )?;
        r.f64().map_err(|e| backend_err(e.to_string()))
    }

    pub fn gather(&mut self) -> Result<Gathered> {
        let mut r = self.request(Writer::new(op::GATHER), "gathering atoms")?;
        let e = |e: std::io::Error| backend_err(e.to_string());
        Ok(Gathered {
            tag: r.i32s().map_err(e)?,
            x: r.f64s().map_err(e)?,
            v: r.f64s().map_err(e)?,
            f: r.f64s().map_err(e)?,
            omega: r.f64s().map_err(e)?,
            radius: r.f64s().map_err(e)?,
            rmass: r.f64s().map_err(e)?,
        })
    }

    /// Elements (0-based index) of global fix vectors, e.g. `("top", 2)` = f_top[3].
    pub fn fix_vector(&mut self, elements: &[(&str, i32)]) -> Result<Vec<f64>> {
        let ids: Vec<String> = elements.iter().map(|e| e.0.to_string()).collect();
        let idx: Vec<i32> = elements.iter().map(|e| e.1).collect();
        let mut r = self.request(
            Writer::new(op::FIX_VECTOR).strs(&ids).i32s(&idx),
            "reading fix vectors",
        )?;
        r.f64s().map_err(|e| backend_err(e.to_string()))
    }

    /// Lowest and highest node height of a mesh fix [m].
    pub fn mesh_z_range(&mut self, fix_id: &str) -> Result<(f64, f64)> {
        let mut r = self.request(
            Writer::new(op::MESH_Z).str(fix_id),
            "reading a mesh position",
        )?;
        let e = |e: std::io::Error| backend_err(e.to_string());
        Ok((r.f64().map_err(e)?, r.f64().map_err(e)?))
    }

    /// The mesh/surface/stress force totals: zero on each rank (`sum` false) or summed over
    /// the ranks (see grit_wcm.h, `grit_wcm_mesh_stress`).
    pub fn mesh_stress(&mut self, sum: bool) -> Result<()> {
        self.request(
            Writer::new(op::MESH_STRESS).u8(sum as u8),
            "resetting the mesh force totals",
        )
        .map(|_| ())
    }

    pub fn set_external_forces(
        &mut self,
        fix_id: &str,
        tags: &[i32],
        forces: &[f64],
    ) -> Result<()> {
        let w = Writer::new(op::EXTERNAL_FORCES)
            .str(fix_id)
            .i32s(tags)
            .f64s(forces);
        self.request(w, "setting external forces").map(|_| ())
    }

    pub fn cement(&mut self, walls: bool) -> Result<()> {
        self.request(Writer::new(op::CEMENT).u8(walls as u8), "cementation")
            .map(|_| ())
    }

    /// (n_b, n_c) indexed by tag (len = max tag + 1), and the pair totals (bonds, contacts).
    pub fn counts(&mut self, len: usize) -> Result<(Vec<i32>, Vec<i32>, i64, i64)> {
        let mut r = self.request(
            Writer::new(op::COUNTS).i64(len as i64),
            "counting bonds and contacts",
        )?;
        let e = |e: std::io::Error| backend_err(e.to_string());
        Ok((
            r.i32s().map_err(e)?,
            r.i32s().map_err(e)?,
            r.i64().map_err(e)?,
            r.i64().map_err(e)?,
        ))
    }

    /// State (0 none, 1 JKR, 2 bond, 3 Hertz; -1 no entry) and contact radius of a pair.
    pub fn pair_state(&mut self, ti: i32, tj: i32) -> Result<(i64, f64)> {
        let mut r = self.request(
            Writer::new(op::PAIR_STATE).i64(ti as i64).i64(tj as i64),
            "reading a pair state",
        )?;
        let e = |e: std::io::Error| backend_err(e.to_string());
        Ok((r.i64().map_err(e)?, r.f64().map_err(e)?))
    }

    /// Set the normal state of the listed pairs (tags) where they are in contact; the number
    /// of pairs set.
    pub fn set_pair_states(&mut self, ti: &[i32], tj: &[i32], states: &[i32]) -> Result<i64> {
        let mut r = self.request(
            Writer::new(op::SET_PAIR_STATES)
                .i32s(ti)
                .i32s(tj)
                .i32s(states),
            "setting pair states",
        )?;
        r.i64().map_err(|e| backend_err(e.to_string()))
    }

    /// Prescribed-motion trace (see the worker).
    pub fn trace(
        &mut self,
        move_tag: i32,
        xs: &[f64],
        vs: &[f64],
        ws: &[f64],
        record: &[i32],
        wall_fix: &str,
    ) -> Result<TraceRows> {
        let w = Writer::new(op::TRACE)
            .i64(move_tag as i64)
            .f64s(xs)
            .f64s(vs)
            .f64s(ws)
            .i32s(record)
            .str(wall_fix);
        let mut r = self.request(w, "a prescribed-motion trace")?;
        let e = |e: std::io::Error| backend_err(e.to_string());
        Ok(TraceRows {
            f: r.f64s().map_err(e)?,
            x: r.f64s().map_err(e)?,
            torque: r.f64s().map_err(e)?,
            state: r.i32s().map_err(e)?,
        })
    }

    /// Closes LIGGGHTS and waits for the worker.
    pub fn close(mut self) -> Result<()> {
        if self.dead.is_none() {
            self.request(Writer::new(op::CLOSE), "closing LIGGGHTS")?;
        }
        let _ = self.child.wait();
        Ok(())
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // SIGTERM: an MPI launcher forwards it to the ranks (SIGKILL would orphan them)
        if let Ok(None) = self.child.try_wait() {
            unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        }
        let _ = self.child.wait();
    }
}

/// Local atoms sorted by tag, flat arrays (3 per atom for vectors).
#[derive(Clone, Debug, Default)]
/// A prescribed-motion trace: per step the force, position and torque of each recorded atom
/// (3 values each, in the order asked for) and the contact state.
pub struct TraceRows {
    pub f: Vec<f64>,
    pub x: Vec<f64>,
    pub torque: Vec<f64>,
    pub state: Vec<i32>,
}

pub struct Gathered {
    pub tag: Vec<i32>,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    pub f: Vec<f64>,
    pub omega: Vec<f64>,
    pub radius: Vec<f64>,
    pub rmass: Vec<f64>,
}
