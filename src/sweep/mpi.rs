//! `mpirun -np K grit sweep ...`: the runs spread over MPI ranks (cargo feature `mpi`).
//!
//! Rank 0 owns the sweep: it reads the sweep file, keeps the manifest (it alone writes it),
//! runs its own share of runs in local child processes, and hands runs to the other ranks.
//! Every other rank is a worker with its own pool of `--jobs` child processes.
//!
//! The protocol is pull-based so that no two ranks ever block sending to each other: a worker
//! sends a [`Request`] (its finished outcomes, its free slots) at least every 100 ms and then
//! waits for the [`Reply`] (runs to start, stop, or abort); rank 0 only ever sends in reply.
//! Messages are JSON bytes.
use super::exec::{interrupted, Job, LocalPool, Outcome};
use super::manifest::Status;
use super::runner::Executor;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::time::{Duration, Instant};

const TAG_REQUEST: mpi::Tag = 11;
const TAG_REPLY: mpi::Tag = 12;

/// Worker → rank 0.
#[derive(Debug, Serialize, Deserialize)]
pub struct Request {
    pub outcomes: Vec<Outcome>,
    pub free: usize,
    /// The worker is leaving (it was interrupted or told to abort); no reply.
    pub bye: bool,
}

/// Rank 0 → worker.
#[derive(Debug, Default, Serialize, Deserialize)]
pub struct Reply {
    pub jobs: Vec<Job>,
    /// No more runs: leave once idle.
    pub stop: bool,
    /// Kill what you run and leave.
    pub abort: bool,
}

fn send<T: Serialize>(world: &SimpleCommunicator, rank: i32, tag: mpi::Tag, msg: &T) {
    let bytes = serde_json::to_vec(msg).expect("messages serialise");
    world.process_at_rank(rank).send_with_tag(&bytes[..], tag);
}

/// Rank 0's view of the worker ranks, as one executor.
pub struct WorkerRanks<'w> {
    world: &'w SimpleCommunicator,
    /// Free slots per live worker (from its last request, less what waits in its outbox).
    free: BTreeMap<i32, usize>,
    outbox: HashMap<i32, Vec<Job>>,
    /// Run index → rank, for runs handed out and not yet reported.
    inflight: HashMap<usize, i32>,
    stopped: Vec<i32>,
}

impl<'w> WorkerRanks<'w> {
    pub fn new(world: &'w SimpleCommunicator) -> WorkerRanks<'w> {
        WorkerRanks {
            world,
            free: (1..world.size()).map(|r| (r, 0)).collect(),
            outbox: HashMap::new(),
            inflight: HashMap::new(),
            stopped: Vec::new(),
        }
    }

    /// Take one request if there is one; answer it with `reply(rank)`.
    fn serve(&mut self, mut reply: impl FnMut(&mut Self, i32) -> Reply) -> Option<Vec<Outcome>> {
        let (msg, status) = self
            .world
            .any_process()
            .immediate_matched_probe_with_tag(TAG_REQUEST)?;
        let (bytes, _) = (msg, status).matched_receive_vec::<u8>();
        let rank = status.source_rank();
        let req: Request = match serde_json::from_slice(&bytes) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("grit sweep: rank 0: unreadable message from rank {rank}: {e}");
                return Some(Vec::new());
            }
        };
        let mut got = Vec::new();
        for mut o in req.outcomes {
            self.inflight.remove(&o.index);
            o.rank.get_or_insert(rank);
            got.push(o);
        }
        if req.bye {
            self.free.remove(&rank);
            // Anything it still had is lost with it.
            let lost: Vec<usize> = self
                .inflight
                .iter()
                .filter(|(_, r)| **r == rank)
                .map(|(i, _)| *i)
                .collect();
            for i in lost {
                self.inflight.remove(&i);
                got.push(lost_outcome(i, rank));
            }
            for job in self.outbox.remove(&rank).unwrap_or_default() {
                got.push(lost_outcome(job.index, rank));
            }
            self.stopped.push(rank);
            return Some(got);
        }
        let r = reply(self, rank);
        let handed = r.jobs.len();
        for j in &r.jobs {
            self.inflight.insert(j.index, rank);
        }
        if let Some(f) = self.free.get_mut(&rank) {
            *f = req.free.saturating_sub(handed);
        }
        if r.stop || r.abort {
            self.free.remove(&rank);
        }
        send(self.world, rank, TAG_REPLY, &r);
        Some(got)
    }

    /// After the sweep: tell every live worker to stop (each is idle by then).
    pub fn shutdown(&mut self) {
        let deadline = Instant::now() + Duration::from_secs(60);
        while !self.free.is_empty() && Instant::now() < deadline {
            if self
                .serve(|_, _| Reply {
                    stop: true,
                    ..Default::default()
                })
                .is_none()
            {
                std::thread::sleep(Duration::from_millis(5));
            }
        }
    }
}

fn lost_outcome(index: usize, rank: i32) -> Outcome {
    Outcome {
        index,
        status: Status::Interrupted,
        reason: format!("interrupted: rank {rank} left before the run finished"),
        exit_code: None,
        wall_s: None,
        host: None,
        rank: Some(rank),
        results: Default::default(),
        stages: Vec::new(),
    }
}

impl Executor for WorkerRanks<'_> {
    fn free(&self) -> usize {
        self.free.values().sum()
    }
    fn busy(&self) -> usize {
        self.inflight.len() + self.outbox.values().map(Vec::len).sum::<usize>()
    }
    fn start(&mut self, job: Job) {
        // The worker with the most free slots (the lowest rank on a tie).
        let rank = self
            .free
            .iter()
            .max_by_key(|(r, f)| (**f, -**r))
            .map(|(r, _)| *r)
            .expect("start is only called when a slot is free");
        *self.free.get_mut(&rank).expect("live") -= 1;
        self.outbox.entry(rank).or_default().push(job);
    }
    fn poll(&mut self) -> Vec<Outcome> {
        let mut got = Vec::new();
        while let Some(o) = self.serve(|s, rank| Reply {
            jobs: s.outbox.remove(&rank).unwrap_or_default(),
            ..Default::default()
        }) {
            got.extend(o);
        }
        got
    }
    fn abort(&mut self) -> Vec<Outcome> {
        // Runs not yet handed out never started: give them back as interrupted.
        let mut got: Vec<Outcome> = Vec::new();
        for (rank, jobs) in self.outbox.drain() {
            for j in jobs {
                got.push(lost_outcome(j.index, rank));
            }
        }
        let deadline = Instant::now() + Duration::from_secs(30);
        let live = |s: &Self| {
            (1..s.world.size())
                .filter(|r| !s.stopped.contains(r))
                .count()
        };
        while live(self) > 0 && Instant::now() < deadline {
            match self.serve(|_, _| Reply {
                abort: true,
                ..Default::default()
            }) {
                Some(o) => got.extend(o),
                None => std::thread::sleep(Duration::from_millis(5)),
            }
        }
        for (i, rank) in self.inflight.drain() {
            got.push(lost_outcome(i, rank));
        }
        got
    }
}

/// A worker rank: run what rank 0 hands out until told to stop.
pub fn worker(world: &SimpleCommunicator, mut pool: LocalPool) {
    let mut outcomes: Vec<Outcome> = Vec::new();
    let mut last = Instant::now() - Duration::from_secs(1);
    let mut stopping = false;
    loop {
        outcomes.extend(pool.poll());
        if interrupted() {
            outcomes.extend(pool.abort());
            send(
                world,
                0,
                TAG_REQUEST,
                &Request {
                    outcomes,
                    free: 0,
                    bye: true,
                },
            );
            return;
        }
        let due = last.elapsed() >= Duration::from_millis(100);
        if !outcomes.is_empty() || due {
            let req = Request {
                outcomes: std::mem::take(&mut outcomes),
                free: pool.free(),
                bye: false,
            };
            send(world, 0, TAG_REQUEST, &req);
            last = Instant::now();
            let (bytes, _) = world
                .process_at_rank(0)
                .receive_vec_with_tag::<u8>(TAG_REPLY);
            let reply: Reply = serde_json::from_slice(&bytes).unwrap_or_else(|e| {
                eprintln!(
                    "grit sweep: rank {}: unreadable reply from rank 0: {e}",
                    world.rank()
                );
                Reply {
                    abort: true,
                    ..Default::default()
                }
            });
            if reply.abort {
                let outcomes = pool.abort();
                send(
                    world,
                    0,
                    TAG_REQUEST,
                    &Request {
                        outcomes,
                        free: 0,
                        bye: true,
                    },
                );
                return;
            }
            for job in reply.jobs {
                pool.start(job);
            }
            stopping |= reply.stop;
        }
        if stopping && pool.busy() == 0 {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Ranks on this node (for the default number of jobs per rank).
pub fn local_ranks() -> usize {
    for var in [
        "OMPI_COMM_WORLD_LOCAL_SIZE",
        "MPI_LOCALNRANKS",
        "SLURM_NTASKS_PER_NODE",
    ] {
        if let Some(n) = std::env::var(var)
            .ok()
            .and_then(|v| v.trim().parse::<usize>().ok())
        {
            return n.max(1);
        }
    }
    1
}
