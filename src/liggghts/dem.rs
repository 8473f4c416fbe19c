//! Debian's LIGGGHTS run in a worker process: commands, runs and the atoms pulled after each.
use super::client::{Gathered, Worker};
use crate::dem::{ContactCounts, Vec3};
use crate::error::Result;
use std::path::Path;
use std::time::Instant;

/// Fix id of the `fix external pf/callback 1 1` that carries the host's per-atom forces.
pub const EXTERNAL_FIX: &str = "grit_ext";

pub struct LiggghtsDem {
    worker: Worker,
    /// Setup (`run ... pre yes`) is needed after commands changed fixes or atoms.
    setup_needed: bool,
    time: f64,
    ids: Vec<u64>,
    x: Vec<Vec3>,
    v: Vec<Vec3>,
    f: Vec<Vec3>,
    r: Vec<f64>,
    m: Vec<f64>,
    counts: ContactCounts,
    /// Wall seconds moving particle state out of LIGGGHTS (gathers) and external forces in.
    pub transfer_s: f64,
    /// Pull the bond and contact counts after every advance (default); the stage driver
    /// turns this off and asks with [`LiggghtsDem::refresh_counts`] when it needs them.
    pub auto_counts: bool,
}

/// `fix external pf/callback` refuses to run without a callback: give a new grit_ext fix
/// the extension's (with zero forces until the host sets some).
fn install_external(worker: &mut Worker, cmds: &[String]) -> Result<()> {
    let prefix = format!("fix {EXTERNAL_FIX} ");
    if cmds.iter().any(|c| c.trim_start().starts_with(&prefix)) {
        worker.set_external_forces(EXTERNAL_FIX, &[], &[])?;
    }
    Ok(())
}

fn to_vec3(a: &[f64]) -> Vec<Vec3> {
    a.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

impl LiggghtsDem {
    /// Starts a worker on `ranks` MPI ranks, runs the input commands (a whole deck: box,
    /// atoms, materials, pair style, fixes) and pulls the atoms.
    pub fn start(log_path: &Path, commands: &[String], ranks: usize) -> Result<LiggghtsDem> {
        let mut worker = Worker::spawn(log_path, ranks)?;
        worker.stage = "setup".into();
        worker.commands(commands)?;
        install_external(&mut worker, commands)?;
        let mut d = LiggghtsDem {
            worker,
            setup_needed: true,
            time: 0.0,
            ids: vec![],
            x: vec![],
            v: vec![],
            f: vec![],
            r: vec![],
            m: vec![],
            counts: ContactCounts::default(),
            transfer_s: 0.0,
            auto_counts: true,
        };
        d.refresh()?;
        Ok(d)
    }

    /// The stage name reported when LIGGGHTS fails.
    pub fn set_stage(&mut self, stage: &str) {
        self.worker.stage = stage.to_string();
    }

    /// More input commands (stage set-up: fixes, walls, insertion, deletion).
    pub fn commands(&mut self, cmds: &[String]) -> Result<()> {
        self.worker.commands(cmds)?;
        install_external(&mut self.worker, cmds)?;
        self.setup_needed = true;
        self.refresh()
    }

    /// Make the next run start with LIGGGHTS's set-up (forces evaluated anew, e.g. after
    /// contact states were changed through the extension).
    pub fn set_up_next_run(&mut self) {
        self.setup_needed = true;
    }

    pub fn worker(&mut self) -> &mut Worker {
        &mut self.worker
    }

    /// Per-atom forces of the last step, in the order of `ids()`.
    pub fn gather(&mut self) -> Result<Gathered> {
        self.worker.gather()
    }

    pub fn close(self) -> Result<()> {
        self.worker.close()
    }

    /// Total force on each particle after the last step, in the order of `ids()`.
    pub fn forces(&self) -> &[Vec3] {
        &self.f
    }

    /// Particle masses [kg], in the order of `ids()`.
    pub fn masses(&self) -> &[f64] {
        &self.m
    }

    fn refresh(&mut self) -> Result<()> {
        let t0 = Instant::now();
        let g = self.worker.gather()?;
        self.transfer_s += t0.elapsed().as_secs_f64();
        self.ids = g.tag.iter().map(|&t| t as u64).collect();
        self.x = to_vec3(&g.x);
        self.v = to_vec3(&g.v);
        self.f = to_vec3(&g.f);
        self.r = g.radius;
        self.m = g.rmass;
        if self.auto_counts {
            self.refresh_counts()?;
        }
        Ok(())
    }

    /// Pull the bond and contact counts now (see `auto_counts`).
    pub fn refresh_counts(&mut self) -> Result<()> {
        let len = self
            .ids
            .iter()
            .copied()
            .max()
            .map(|m| m as usize + 1)
            .unwrap_or(0);
        match self.worker.counts(len) {
            Ok((nb, nc, _, _)) => {
                self.counts = ContactCounts {
                    n_b: self.ids.iter().map(|&t| nb[t as usize] as u32).collect(),
                    n_c: self.ids.iter().map(|&t| nc[t as usize] as u32).collect(),
                };
            }
            // pair style not (yet) gran wcm: no counts
            Err(_) if self.worker_alive() => self.counts = ContactCounts::default(),
            Err(e) => return Err(e),
        }
        Ok(())
    }

    fn worker_alive(&mut self) -> bool {
        self.worker.global("dt").is_ok()
    }
}

impl LiggghtsDem {
    /// Advance `n_steps` steps (with LIGGGHTS's set-up where commands changed it).
    pub fn advance(&mut self, n_steps: u64) -> Result<()> {
        if n_steps == 0 {
            return Ok(());
        }
        let dt = self.worker.global("dt")?;
        if self.setup_needed {
            // The set-up apart: LIGGGHTS's adds this rank's wall forces to the mesh force
            // totals the last step left, and the top wall's servo reads them on the first
            // step (about twice the stress on one rank); from zero and summed over the ranks
            // they are the totals of the state the set-up evaluates, as on native.
            self.worker.mesh_stress(false)?;
            self.worker.command("run 0 post no")?;
            self.worker.mesh_stress(true)?;
            self.setup_needed = false;
        }
        self.worker
            .command(&format!("run {n_steps} pre no post no"))?;
        self.time += n_steps as f64 * dt;
        self.refresh()
    }
    pub fn time(&self) -> f64 {
        self.time
    }
    pub fn ids(&self) -> &[u64] {
        &self.ids
    }
    pub fn positions(&self) -> &[Vec3] {
        &self.x
    }
    pub fn velocities(&self) -> &[Vec3] {
        &self.v
    }
    pub fn radii(&self) -> &[f64] {
        &self.r
    }
    /// External (fluid) force per atom, in the order of `ids()`, added every step until
    /// replaced (`fix external pf/callback` of the extension).
    pub fn set_external_forces(&mut self, forces: &[Vec3]) -> Result<()> {
        let tags: Vec<i32> = self.ids.iter().map(|&t| t as i32).collect();
        let flat: Vec<f64> = forces.iter().flatten().copied().collect();
        let t0 = Instant::now();
        self.worker
            .set_external_forces(EXTERNAL_FIX, &tags, &flat)?;
        self.transfer_s += t0.elapsed().as_secs_f64();
        Ok(())
    }
    /// Cementation: every existing contact (walls too) becomes a bond.
    pub fn cement(&mut self) -> Result<()> {
        self.worker.cement(true)?;
        self.refresh_counts()
    }
    /// The bond and contact counts last pulled.
    pub fn counts(&self) -> ContactCounts {
        self.counts.clone()
    }
}
