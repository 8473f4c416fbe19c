//! The LIGGGHTS backend of every stage: a case translated by [`Translation`], run in the
//! worker process in chunks of steps, with the top wall servo and the penetrometer inside
//! LIGGGHTS (see `translate`), the fluid forces of the produce stage handed in through the
//! extension's external-force fix, produced grains deleted by tag, and everything the outputs
//! need pulled out after each chunk. `grit run` with `backend.dem = "liggghts"` drives it as
//! a [`DemBackend`].
use super::translate::{self, id, num, MeshWalls, Translation};
use super::LiggghtsDem;
use crate::case::Case;
use crate::dem::contact::{hertz, jkr, ContactLaw, ContactState};
use crate::dem::particles::ParticleSet;
use crate::dem::walls::{Penetrometer, Servo, Walls};
use crate::dem::{ContactCounts, ContactRow, DemBackend, DemSeconds, NativeDem, Vec3};
use crate::error::{GritError, Result};
use crate::setup::walls_from_case;
use rustc_hash::FxHashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Steps per `run` command: a chunk costs one round trip and one gather of all atoms.
pub const CHUNK: u64 = 50;

pub struct LiggghtsStage {
    dem: LiggghtsDem,
    pub tr: Translation,
    wall_adhesion: bool,
    law: ContactLaw,
    step: u64,
    dt: f64,
    /// grit ids (LIGGGHTS tag - 1), in the order of the pulled arrays.
    ids: Vec<u64>,
    classes: Vec<u16>,
    class_of: FxHashMap<u64, u16>,
    counts: Option<ContactCounts>,
    overlap: Option<f64>,
    /// The container as the native kernel sees it (for `outside`), top wall height tracked.
    walls: Walls,
    servo: bool,
    /// Speed of the top wall's schedule [m/s] (0: at rest or under the servo).
    top_speed: f64,
    top_force: f64,
    /// Penetrometer apex height and speed, advanced as the mesh is.
    pen: Option<(f64, f64)>,
    meshes: MeshWalls,
    dir: PathBuf,
    gravity: Vec3,
    /// Wall seconds in LIGGGHTS's `run` calls.
    run_s: f64,
}

impl LiggghtsStage {
    /// Translate the case, write its files into `dir` and start LIGGGHTS with the set-up.
    pub fn start(case: &Case, dir: &Path) -> Result<LiggghtsStage> {
        translate::check(case)?;
        let tr = Translation::new(case, &dir.display().to_string())?;
        Self::start_translated(case, dir, tr)
    }

    /// The same from a given particle state (ids, positions, velocities, spins, radii) with
    /// the top wall at `top_z`, contacts formed afresh: a run on another backend's sample.
    pub fn start_from(
        case: &Case,
        dir: &Path,
        particles: ParticleSet,
        top_z: Option<f64>,
    ) -> Result<LiggghtsStage> {
        translate::check(case)?;
        let tr = Translation::with_particles(case, &dir.display().to_string(), particles, top_z)?;
        Self::start_translated(case, dir, tr)
    }

    fn start_translated(case: &Case, dir: &Path, tr: Translation) -> Result<LiggghtsStage> {
        tr.write_files(dir)?;
        let mut dem =
            LiggghtsDem::start(&dir.join("log.liggghts"), &tr.setup, case.backend.dem_ranks)?;
        dem.auto_counts = false;
        let class_of = tr
            .particles
            .id
            .iter()
            .copied()
            .zip(tr.particles.class.iter().copied())
            .collect();
        let (mut walls, _) = walls_from_case(case);
        if let (Some(t), Some(z)) = (&mut walls.top, tr.top_z) {
            t.z = z;
        }
        let mut s = LiggghtsStage {
            dem,
            wall_adhesion: case.dem.wall_adhesion,
            law: case.material.contact_law(),
            step: 0,
            dt: tr.ts.dt,
            ids: vec![],
            classes: vec![],
            class_of,
            counts: None,
            overlap: None,
            walls,
            servo: false,
            top_speed: 0.0,
            top_force: 0.0,
            pen: None,
            meshes: tr.meshes.clone(),
            tr,
            dir: dir.to_path_buf(),
            gravity: case.dem.gravity,
            run_s: 0.0,
        };
        s.pulled();
        Ok(s)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn dem(&mut self) -> &mut LiggghtsDem {
        &mut self.dem
    }

    /// After new atom arrays came in.
    fn pulled(&mut self) {
        self.ids = self.dem.ids().iter().map(|&t| t - 1).collect();
        self.classes = self
            .ids
            .iter()
            .map(|i| self.class_of.get(i).copied().unwrap_or(u16::MAX))
            .collect();
        self.counts = None;
        self.overlap = None;
    }

    fn commands(&mut self, cmds: Vec<String>) -> Result<()> {
        self.dem.commands(&cmds)?;
        self.pulled();
        Ok(())
    }

    /// Top wall force from the mesh fixes (f_ID[3]), and its height while the servo or a
    /// schedule moves it.
    fn read_top(&mut self) -> Result<()> {
        if self.walls.top.is_none() || !self.meshes.has_top() {
            return Ok(());
        }
        let want: Vec<(&str, i32)> = self
            .meshes
            .top_meshes()
            .into_iter()
            .map(|m| (m, 2))
            .collect();
        let v = self.dem.worker().fix_vector(&want)?;
        self.top_force = v.iter().sum();
        if self.servo || self.top_speed != 0.0 {
            let (lo, _) = self.dem.worker().mesh_z_range(id::TOP_MESH)?;
            if let Some(t) = &mut self.walls.top {
                t.z = lo;
            }
        }
        Ok(())
    }
}

/// Largest pair overlap over the smaller radius, from the positions (cell list of size 2 r_max).
pub fn max_overlap_ratio(x: &[Vec3], r: &[f64]) -> f64 {
    let r_max = r.iter().cloned().fold(0.0, f64::max);
    if x.is_empty() || r_max <= 0.0 {
        return 0.0;
    }
    let cell = 2.0 * r_max;
    let key = |p: &Vec3| {
        (
            (p[0] / cell).floor() as i64,
            (p[1] / cell).floor() as i64,
            (p[2] / cell).floor() as i64,
        )
    };
    let mut grid: FxHashMap<(i64, i64, i64), Vec<usize>> = FxHashMap::default();
    for (i, p) in x.iter().enumerate() {
        if p.iter().all(|c| c.is_finite()) {
            grid.entry(key(p)).or_default().push(i);
        }
    }
    let mut worst = 0.0f64;
    for (i, p) in x.iter().enumerate() {
        if !p.iter().all(|c| c.is_finite()) {
            continue;
        }
        let c = key(p);
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(list) = grid.get(&(c.0 + dx, c.1 + dy, c.2 + dz)) {
                        for &j in list {
                            if j <= i {
                                continue;
                            }
                            let d = [x[j][0] - p[0], x[j][1] - p[1], x[j][2] - p[2]];
                            let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                            let delta = r[i] + r[j] - dist;
                            if delta > 0.0 {
                                worst = worst.max(delta / r[i].min(r[j]));
                            }
                        }
                    }
                }
            }
        }
    }
    worst
}

impl DemBackend for LiggghtsStage {
    fn name(&self) -> &'static str {
        "liggghts"
    }
    fn chunk(&self) -> u64 {
        CHUNK
    }
    fn run(&mut self, n: u64) -> Result<()> {
        let t0 = Instant::now();
        self.dem.advance(n)?;
        self.run_s += t0.elapsed().as_secs_f64();
        self.step += n;
        if let Some((apex, v)) = &mut self.pen {
            for _ in 0..n {
                *apex += *v * self.dt;
            }
        }
        self.pulled();
        self.read_top()
    }
    fn step(&self) -> u64 {
        self.step
    }
    fn time(&self) -> f64 {
        self.dem.time()
    }
    fn dt(&self) -> f64 {
        self.dt
    }
    fn set_dt(&mut self, dt: f64) -> Result<()> {
        if dt != self.dt {
            self.commands(vec![format!("timestep {}", num(dt))])?;
            self.dt = dt;
        }
        Ok(())
    }
    fn gravity(&self) -> Vec3 {
        self.gravity
    }
    fn ids(&self) -> &[u64] {
        &self.ids
    }
    fn classes(&self) -> &[u16] {
        &self.classes
    }
    fn positions(&self) -> &[Vec3] {
        self.dem.positions()
    }
    fn velocities(&self) -> &[Vec3] {
        self.dem.velocities()
    }
    fn radii(&self) -> &[f64] {
        self.dem.radii()
    }
    fn masses(&self) -> &[f64] {
        self.dem.masses()
    }
    fn forces(&self) -> &[Vec3] {
        self.dem.forces()
    }
    fn counts(&mut self) -> Result<ContactCounts> {
        if self.counts.is_none() {
            self.dem.refresh_counts()?;
            self.counts = Some(self.dem.counts());
        }
        Ok(self.counts.clone().expect("set above"))
    }
    fn max_overlap_ratio(&mut self) -> f64 {
        if self.overlap.is_none() {
            self.overlap = Some(max_overlap_ratio(self.dem.positions(), self.dem.radii()));
        }
        self.overlap.expect("set above")
    }
    fn outside(&self) -> Option<usize> {
        self.dem
            .positions()
            .iter()
            .position(|x| self.walls.outside(*x))
    }
    fn set_external_forces(&mut self, forces: &[Vec3]) -> Result<()> {
        self.dem.set_external_forces(forces)
    }
    fn set_grain_drag(&mut self, beta: &[f64], _u: &[Vec3]) -> Result<()> {
        if beta.is_empty() {
            return Ok(());
        }
        Err(GritError::Backend {
            backend: "liggghts".into(),
            message: "the drag per DEM step (fluid.drag_per_dem_step) is native-DEM only: liggghts-ext applies the coupling step's force for N steps".into(),
        })
    }
    fn remove(&mut self, keep: &[bool]) -> Result<()> {
        // LIGGGHTS tags, in lines of at most 100 (input lines have a length limit)
        let tags: Vec<String> = self
            .dem
            .ids()
            .iter()
            .zip(keep)
            .filter(|(_, &k)| !k)
            .map(|(t, _)| t.to_string())
            .collect();
        if tags.is_empty() {
            return Ok(());
        }
        let mut c: Vec<String> = tags
            .chunks(100)
            .map(|ts| format!("group {} id {}", id::DELETE_GROUP, ts.join(" ")))
            .collect();
        c.push(format!(
            "delete_atoms group {} compress no",
            id::DELETE_GROUP
        ));
        c.push(format!("group {} delete", id::DELETE_GROUP));
        self.commands(c)
    }
    fn top_z(&self) -> Option<f64> {
        self.walls.top.as_ref().map(|t| t.z)
    }
    fn top_force(&self) -> f64 {
        self.top_force
    }
    fn top_hole_radius(&self) -> f64 {
        self.walls
            .top
            .as_ref()
            .map(|t| t.hole_radius)
            .unwrap_or(0.0)
    }
    fn set_servo(&mut self, servo: Option<Servo>, area: f64) -> Result<()> {
        if self.top_z().is_none() {
            return Ok(());
        }
        // LIGGGHTS 3.8's move/mesh keeps evaluating a redefined formula variable the old way
        // until the next set-up: `commands` makes the next run do one
        let mut c = self.meshes.stress_area(area);
        c.extend(self.meshes.servo(servo.as_ref()));
        self.commands(c)?;
        if servo.is_none() {
            self.read_top()?; // where the servo left the wall
        }
        self.servo = servo.is_some();
        Ok(())
    }
    fn open_outlet(&mut self, radius: f64) -> Result<f64> {
        if self.top_hole_radius() <= 0.0 {
            // the hole is in the plate's mesh: the plug leaves it, at the plate's radius
            let hole = self.meshes.hole_radius();
            if hole <= 0.0 {
                // refused when the case is loaded (a produce stage on LIGGGHTS needs the
                // penetrometer's holed plate)
                return Err(GritError::Backend {
                    backend: "liggghts".into(),
                    message: "the produce stage needs a hole in the top-wall mesh: give the case a [penetrometer] (its hole is the outlet)".into(),
                });
            }
            if (radius - hole).abs() > 1e-9 * hole {
                return Err(GritError::invalid(
                    "fluid.outlet_radius",
                    radius,
                    format!("LIGGGHTS's top plate has the penetrometer's hole, r = {hole:.6e} m: leave fluid.outlet_radius out, or set it to that"),
                ));
            }
            let c = self.meshes.open_hole();
            self.commands(c)?;
            if let Some(t) = &mut self.walls.top {
                t.hole_radius = hole;
            }
        }
        Ok(self.top_hole_radius())
    }
    fn set_top_wall_speed(&mut self, speed: f64) -> Result<()> {
        if self.servo || !self.meshes.has_top() {
            return Err(GritError::Backend {
                backend: "liggghts".into(),
                message:
                    "the top wall's speed can be prescribed only for a top wall without its servo"
                        .into(),
            });
        }
        // the speed variable fix move/mesh reads every step (re-read at the next set-up)
        self.commands(vec![super::translate::top_speed(speed)])?;
        self.top_speed = speed;
        Ok(())
    }
    fn set_prescribed_velocities(&mut self, changes: &[(u64, Vec3)]) -> Result<()> {
        // A new piece: the particle's `fix move linear` replaced (LIGGGHTS moves it from
        // where it stands).
        let mut c = Vec::new();
        for &(id, v) in changes {
            let tag = (id + 1).to_string();
            c.push(format!("unfix grit_move_{tag}"));
            c.push(super::translate::move_linear(&tag, v));
        }
        self.commands(c)
    }
    fn cement(&mut self) -> Result<()> {
        self.dem.worker().cement(self.wall_adhesion)?;
        self.counts = None;
        Ok(())
    }
    fn set_pair_states(&mut self, states: &[(u64, u64, ContactState)]) -> Result<usize> {
        let tag = |id: u64| id as i32 + 1;
        let ti: Vec<i32> = states.iter().map(|s| tag(s.0)).collect();
        let tj: Vec<i32> = states.iter().map(|s| tag(s.1)).collect();
        let st: Vec<i32> = states.iter().map(|s| s.2 as i32).collect();
        let set = self.dem.worker().set_pair_states(&ti, &tj, &st)?;
        // the next run starts with LIGGGHTS's set-up: the forces anew, no history written
        self.dem.set_up_next_run();
        self.counts = None;
        Ok(set as usize)
    }
    fn insert_penetrometer(&mut self, geometry: &Penetrometer, hole_radius: f64) -> Result<()> {
        if let Some(t) = &mut self.walls.top {
            t.hole_radius = hole_radius;
        }
        // the penetrometer rode one r_max above the top plate (MeshWalls): it starts there
        let (apex, _) = self.dem.worker().mesh_z_range(id::PEN_MESH)?;
        if (apex - geometry.apex_z).abs() > 1e-9 * geometry.inradius {
            return Err(GritError::Backend {
                backend: "liggghts".into(),
                message: format!(
                    "the penetrometer rides with its apex at z = {apex:.9e} m, and the perforation asks for it at {:.9e} m: on LIGGGHTS it starts one largest radius above the top plate",
                    geometry.apex_z
                ),
            });
        }
        let c = self.meshes.penetrometer_insert(geometry.v);
        self.commands(c)?;
        self.pen = Some((apex, geometry.v));
        Ok(())
    }
    fn penetrometer_apex(&self) -> Option<f64> {
        self.pen.map(|p| p.0)
    }
    fn set_penetrometer_speed(&mut self, v: f64) -> Result<()> {
        // an equal-style variable read by fix move/mesh every step (a set-up follows, see
        // `set_servo`)
        let c = MeshWalls::penetrometer_speed(v);
        self.commands(c)?;
        if let Some(p) = &mut self.pen {
            p.1 = v;
        }
        Ok(())
    }
    fn remove_penetrometer(&mut self) -> Result<()> {
        let c = self.meshes.penetrometer_remove();
        self.commands(c)?;
        self.pen = None;
        Ok(())
    }
    fn contact(&mut self, a: u64, b: u64) -> Result<Option<ContactRow>> {
        let (state, a_r) = self.dem.worker().pair_state(a as i32 + 1, b as i32 + 1)?;
        if state < 0 {
            return Ok(None);
        }
        let (ia, ib) = (
            self.ids.iter().position(|&q| q == a),
            self.ids.iter().position(|&q| q == b),
        );
        let (Some(i), Some(j)) = (ia, ib) else {
            return Ok(None);
        };
        let (x, r) = (self.dem.positions(), self.dem.radii());
        let d = [x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]];
        let delta = r[i] + r[j] - (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let r_eff = r[i] * r[j] / (r[i] + r[j]);
        let (name, f) = match state {
            1 => ("Jkr", jkr::force(a_r, r_eff, self.law.y_eff, self.law.w)),
            2 => ("Bond", jkr::force(a_r, r_eff, self.law.y_eff, self.law.w)),
            3 => ("Hertz", hertz::force(a_r, 1.0 / r_eff, self.law.y_eff)),
            _ => ("Open", 0.0),
        };
        Ok(Some((delta, name.to_string(), f)))
    }
    fn seconds(&self) -> DemSeconds {
        DemSeconds {
            total: self.run_s,
            contacts: 0.0,
            transfer: self.dem.transfer_s,
        }
    }
    fn into_native(self: Box<Self>) -> Option<NativeDem> {
        None
    }
}
