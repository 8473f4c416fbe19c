//! The native DEM kernel: velocity Verlet (thesis Eqs. 3.11-3.13), pair forces computed once
//! per pair into a buffer and gathered per particle in a fixed order, so that the result is
//! bit-identical for any thread count.
use super::backend::{ContactCounts, Vec3};
use super::contact::{ContactHistory, ContactLaw, ContactState, PairConstants};
use super::gather;
use super::neighbor::PairList;
use super::pair_force::{self, PairOut};
use super::particles::ParticleSet;
use super::sleep::{SleepParams, SleepSet};
use super::wall_history::WallHistories;
use super::walls::Walls;
use crate::error::Result;
use crate::vec3::dot;
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Wall time spent in each part of the step.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Timers {
    pub neighbor: Duration,
    pub contacts: Duration,
    pub integrate: Duration,
}

#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct NativeDem {
    pub particles: ParticleSet,
    pub law: ContactLaw,
    /// Law for particle-wall contacts (the same one, or without adhesion).
    pub wall_law: ContactLaw,
    pub walls: Walls,
    pub gravity: Vec3,
    pub dt: f64,
    pub time: f64,
    pub step: u64,
    pub pairs: PairList,
    /// Per particle, N_SLOTS wall contact histories.
    wall_hist: WallHistories,
    /// Per pair, its last force. An open pair's entry is zero: it is written only when the
    /// pair is in contact or leaves contact, and emptied at every rebuild.
    out: Vec<PairOut>,
    /// R*, 1/R* and the dashpot constant of each pair, set at every rebuild.
    pair_consts: Vec<PairConstants>,
    /// Vertical force of the particles on the top wall [N] (positive = pushing it up).
    pub top_force: f64,
    /// Vertical force of the particles on the penetrometer [N].
    pub penetrometer_force: f64,
    /// Largest overlap over the smaller radius seen in the last force pass.
    pub max_overlap_ratio: f64,
    pub timers: Timers,
    /// How far apart a wall still counts (adhesive tension) [m].
    wall_reach: f64,
    /// Wall contacts are looked for only on the particles near a wall (see `mark_near_walls`).
    #[serde(skip)]
    near_walls: NearWalls,
    /// Particles at rest (src/dem/sleep.rs; off unless the case asks for it).
    pub sleep: SleepSet,
    /// L² of each particle's contact forces in the last force pass (sleeping on only).
    #[serde(skip)]
    contact_load2: Vec<f64>,
    /// Each particle's share of the gather's pass-wide sums (scratch).
    #[serde(skip)]
    sums: Vec<gather::Sums>,
}

/// The particles within `wall_reach + skin` of some wall when the list was made, with the
/// walls and the pair-list build it was made at. Until some particle has moved skin/2 (the
/// pair list then rebuilds) or a wall skin/2, every other particle stays beyond `wall_reach`
/// of every wall, so its wall contacts are open.
#[derive(Clone, Debug, Default)]
struct NearWalls {
    near: Vec<bool>,
    walls: Option<Walls>,
    build: u64,
}

impl NativeDem {
    pub fn new(
        particles: ParticleSet,
        law: ContactLaw,
        wall_law: ContactLaw,
        walls: Walls,
        gravity: Vec3,
        dt: f64,
        skin: f64,
    ) -> Self {
        let n = particles.len();
        NativeDem {
            particles,
            law,
            wall_law,
            walls,
            gravity,
            dt,
            time: 0.0,
            step: 0,
            pairs: PairList::new(skin),
            wall_hist: WallHistories::new(n),
            out: Vec::new(),
            pair_consts: Vec::new(),
            top_force: 0.0,
            penetrometer_force: 0.0,
            max_overlap_ratio: 0.0,
            timers: Timers::default(),
            wall_reach: skin,
            near_walls: NearWalls::default(),
            sleep: SleepSet::new(None, n),
            contact_load2: Vec::new(),
            sums: Vec::new(),
        }
    }

    /// Turn the sleeping set on (`Some`) or off; every particle starts awake.
    pub fn set_sleep(&mut self, params: Option<SleepParams>) {
        self.sleep.set(params, self.particles.len());
    }

    /// Remake the near-wall list if particles or walls may have come within reach since it
    /// was made; the wall histories of the particles left out are reset (they are open).
    fn mark_near_walls(&mut self) {
        let nw = &self.near_walls;
        let n = self.particles.len();
        let skin = self.pairs.skin;
        let fresh = nw.near.len() == n
            && nw.build == self.pairs.builds
            && nw
                .walls
                .as_ref()
                .is_some_and(|w| self.walls.travel_since(w) < 0.5 * skin);
        if fresh {
            return;
        }
        let walls = &self.walls;
        let slots = walls.active_slots();
        let far = self.wall_reach + skin;
        let (x, r) = (&self.particles.x, &self.particles.r);
        let mut near = std::mem::take(&mut self.near_walls.near);
        near.resize(n, false);
        near.par_iter_mut()
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, near)| {
                *near = slots
                    .iter()
                    .any(|&s| walls.gap(s, x[i], r[i], far).is_some());
            });
        self.wall_hist.keep(&near);
        self.near_walls = NearWalls {
            near,
            walls: Some(self.walls.clone()),
            build: self.pairs.builds,
        };
    }

    fn rebuild(&mut self) {
        let order = self.pairs.rebuild(&mut self.particles);
        self.after_rebuild(&order);
    }

    /// Follow a pair-list rebuild that re-sorted the particles by `order`.
    fn after_rebuild(&mut self, order: &[usize]) {
        self.permute_per_particle(order);
        self.out.clear();
        let p = &self.particles;
        let law = &self.law;
        self.pair_consts = self
            .pairs
            .i
            .iter()
            .zip(&self.pairs.j)
            .map(|(&i, &j)| {
                let (i, j) = (i as usize, j as usize);
                law.pair_constants(p.r[i], p.r[j], p.m[i], p.m[j])
            })
            .collect();
    }

    /// Follow a re-sort or removal of the particles: wall histories and sleep states.
    fn permute_per_particle(&mut self, order: &[usize]) {
        self.wall_hist.permute(order);
        self.sleep.permute(order);
    }

    /// Remove the particles not flagged in `keep` (produced sand, for instance).
    pub fn retain(&mut self, keep: &[bool]) {
        let old = self.pairs.harvest(&self.particles);
        let order: Vec<usize> = (0..keep.len()).filter(|&i| keep[i]).collect();
        self.particles.permute(&order);
        self.permute_per_particle(&order);
        let order = self.pairs.rebuild_from(&mut self.particles, &old);
        self.after_rebuild(&order);
        self.refresh_forces();
    }

    /// A copy of this sample repeated `nx` x `ny` times in x and y with `pitch` between the
    /// copies, with every contact (bonds included) copied too, inside a box side wall around
    /// them (benchmark samples of 1e5 particles from one prepared mini sample).
    pub fn tiled(&self, nx: usize, ny: usize, pitch: f64) -> NativeDem {
        let src = &self.particles;
        let id_max = src.id.iter().copied().max().unwrap_or(0) + 1;
        let mut p = ParticleSet::default();
        let mut wall_hist = WallHistories::default();
        for ty in 0..ny {
            for tx in 0..nx {
                let t = (ty * nx + tx) as u64;
                let off = [tx as f64 * pitch, ty as f64 * pitch, 0.0];
                for i in 0..src.len() {
                    let x = src.x[i];
                    p.id.push(t * id_max + src.id[i]);
                    p.class.push(src.class[i]);
                    p.x.push([x[0] + off[0], x[1] + off[1], x[2]]);
                    p.v.push(src.v[i]);
                    p.omega.push(src.omega[i]);
                    p.f.push([0.0; 3]);
                    p.torque.push([0.0; 3]);
                    p.r.push(src.r[i]);
                    p.m.push(src.m[i]);
                    p.f_ext.push([0.0; 3]);
                    p.fixed.push(src.fixed[i]);
                }
                wall_hist.extend(&self.wall_hist);
            }
        }
        let old = self.pairs.harvest(src);
        let mut contacts = rustc_hash::FxHashMap::default();
        for t in 0..(nx * ny) as u64 {
            for (&(a, b), h) in &old {
                contacts.insert((t * id_max + a, t * id_max + b), *h);
            }
        }
        let r_max = src.r.iter().cloned().fold(0.0, f64::max);
        let half = 0.5 * pitch;
        let mut walls = self.walls.clone();
        walls.side = super::walls::Side::Box {
            min: [-half - r_max, -half - r_max],
            max: [
                (nx as f64 - 0.5) * pitch + r_max,
                (ny as f64 - 0.5) * pitch + r_max,
            ],
        };
        walls.penetrometer = None;
        // The side wall changes shape: its contacts start afresh.
        wall_hist.open_slots(super::walls::SIDE0..super::walls::PENETROMETER);
        let mut dem = NativeDem::new(
            p,
            self.law,
            self.wall_law,
            walls,
            self.gravity,
            self.dt,
            self.pairs.skin,
        );
        dem.wall_hist = wall_hist;
        dem.set_sleep(self.sleep.params);
        let order = dem.pairs.rebuild_from(&mut dem.particles, &contacts);
        dem.after_rebuild(&order);
        dem.compute_forces();
        dem
    }

    /// Change the Verlet skin [m] and rebuild the pair list (contacts are kept).
    pub fn set_skin(&mut self, skin: f64) {
        self.pairs.skin = skin;
        self.wall_reach = skin;
        self.rebuild();
        self.compute_forces();
    }

    /// Bytes held by the particle arrays, contact lists and histories.
    /// Particles on the near-wall list (those that look for wall contacts).
    pub fn near_wall_count(&self) -> usize {
        self.near_walls.near.iter().filter(|&&n| n).count()
    }

    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        let n = self.particles.len();
        let per_particle = 7 * size_of::<Vec3>()
            + 3 * size_of::<f64>()
            + size_of::<u16>()
            + size_of::<bool>()
            + 2 * size_of::<u32>()
            + size_of::<Vec3>()
            + self.sleep.bytes_per_particle();
        let per_pair = 2 * size_of::<u32>()
            + size_of::<ContactHistory>()
            + size_of::<PairOut>()
            + size_of::<u32>();
        n * per_particle + self.wall_hist.bytes() + self.pairs.len() * per_pair
    }

    /// Take the penetrometer out of the run (and forget its contacts).
    pub fn remove_penetrometer(&mut self) {
        self.walls.penetrometer = None;
        let pen = super::walls::PENETROMETER;
        self.wall_hist.open_slots(pen..pen + 1);
    }

    /// Forces and torques on every particle at the current positions and velocities.
    pub fn compute_forces(&mut self) {
        let t0 = Instant::now();
        if self.pairs.needs_rebuild(&self.particles.x) {
            self.rebuild();
        }
        self.mark_near_walls();
        let t1 = Instant::now();
        let dt = self.dt;
        let p = &self.particles;
        self.out.resize(self.pairs.i.len(), PairOut::default());
        let inputs = pair_force::Inputs {
            x: &p.x,
            r: &p.r,
            v: &p.v,
            w: &p.omega,
            asleep: self.sleep.asleep(),
            freeze: self.sleep.may_freeze(self.pairs.builds),
            law: self.law,
            dt,
        };
        const CHUNK: usize = 2048;
        let pairs = &mut self.pairs;
        let (max_ratio, frozen) = pairs
            .hist
            .par_chunks_mut(CHUNK)
            .zip(self.out.par_chunks_mut(CHUNK))
            .zip(self.pair_consts.par_chunks(CHUNK))
            .zip(pairs.i.par_chunks(CHUNK).zip(pairs.j.par_chunks(CHUNK)))
            .map(|(((hist, out), consts), (i, j))| {
                let chunk = pair_force::Chunk {
                    hist,
                    out,
                    consts,
                    i,
                    j,
                };
                pair_force::run(&inputs, chunk)
            })
            .reduce(|| (0.0, 0u64), |x, y| (x.0.max(y.0), x.1 + y.1));
        self.max_overlap_ratio = max_ratio;
        self.sleep
            .record_pairs(self.pairs.builds, self.pairs.len(), frozen);

        // Gather per particle: gravity, external force, pairs in fixed order, walls.
        self.sleep.mark_moving(&self.particles.v);
        let slots = self.walls.active_slots();
        let ParticleSet {
            x,
            v,
            omega,
            r,
            m,
            f_ext,
            drag_beta,
            drag_u,
            f,
            torque,
            ..
        } = &mut self.particles;
        let inputs = gather::Inputs {
            out: &self.out,
            pairs: &self.pairs,
            walls: &self.walls,
            wall_law: self.wall_law,
            gravity: self.gravity,
            reach: self.wall_reach,
            slots: &slots,
            sleep: &self.sleep,
            x,
            v,
            omega,
            r,
            m,
            f_ext,
            drag_beta,
            drag_u,
            dt,
        };
        self.sums.resize(f.len(), gather::Sums::default());
        gather::run(&inputs, f, torque, &mut self.wall_hist, &mut self.sums);
        // Serial sums: deterministic whatever the thread count.
        self.top_force = self.sums.iter().map(|s| s.top).sum();
        self.penetrometer_force = self.sums.iter().map(|s| s.penetrometer).sum();
        if self.sleep.n_asleep() > 0 {
            self.sleep.wake(self.sums.iter().map(|s| s.wake));
        }
        if self.sleep.params.is_some() {
            self.contact_load2 = self.sums.iter().map(|s| s.load2).collect();
        }
        let t3 = Instant::now();
        self.timers.neighbor += t1 - t0;
        self.timers.contacts += t3 - t1;
    }

    /// Half kick (Eqs. 3.11, 3.13 halves) of velocities and angular velocities.
    fn kick(&mut self) {
        let h = 0.5 * self.dt;
        let p = &mut self.particles;
        let (f, t, m, r, fixed) = (&p.f, &p.torque, &p.m, &p.r, &p.fixed);
        let asleep = self.sleep.asleep();
        p.v.par_iter_mut()
            .zip(p.omega.par_iter_mut())
            .zip(f.par_iter().zip(t.par_iter()))
            .zip(m.par_iter().zip(r.par_iter()).zip(fixed.par_iter()))
            .enumerate()
            .with_min_len(4096)
            .for_each(|(i, (((v, w), (f, t)), ((&m, &r), &fixed)))| {
                if fixed || asleep.get(i) == Some(&true) {
                    return;
                }
                let a = h / m;
                // Sphere: I = 2/5 m r^2.
                let b = h / (0.4 * m * r * r);
                for k in 0..3 {
                    v[k] += a * f[k];
                    w[k] += b * t[k];
                }
            });
    }

    /// One velocity-Verlet step (thesis Eqs. 3.11-3.13).
    pub fn advance_one(&mut self) {
        let t0 = Instant::now();
        self.kick();
        let dt = self.dt;
        let p = &mut self.particles;
        p.x.par_iter_mut()
            .zip(p.v.par_iter())
            .with_min_len(4096)
            .for_each(|(x, v)| {
                for k in 0..3 {
                    x[k] += dt * v[k];
                }
            });
        if let Some(t) = &mut self.walls.top {
            t.z += t.v * dt;
        }
        if let Some(pen) = &mut self.walls.penetrometer {
            pen.apex_z += pen.v * dt;
        }
        let t1 = Instant::now();
        self.compute_forces();
        let t2 = Instant::now();
        self.kick();
        let p = &mut self.particles;
        self.sleep.after_step(
            &mut p.v,
            &mut p.omega,
            &p.r,
            &p.f,
            &p.torque,
            &self.contact_load2,
            &p.fixed,
        );
        self.time += dt;
        self.step += 1;
        self.timers.integrate += (t1 - t0) + t2.elapsed();
    }

    /// Kinetic energy (translational + rotational) [J], summed in a fixed order.
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .map(|i| {
                let v = p.v[i];
                let w = p.omega[i];
                0.5 * p.m[i] * dot(v, v) + 0.2 * p.m[i] * p.r[i] * p.r[i] * dot(w, w)
            })
            .sum()
    }

    /// Root-mean-square particle speed [m/s].
    pub fn rms_speed(&self) -> f64 {
        let p = &self.particles;
        if p.is_empty() {
            return 0.0;
        }
        (p.v.iter().map(|v| dot(*v, *v)).sum::<f64>() / p.len() as f64).sqrt()
    }

    /// Contact state of the pair of particle ids (a, b), if they are in the pair list.
    pub fn pair_state(&self, a: u64, b: u64) -> Option<(f64, ContactHistory)> {
        let p = &self.particles;
        (0..self.pairs.len()).find_map(|k| {
            let (i, j) = (self.pairs.i[k] as usize, self.pairs.j[k] as usize);
            let (ia, ib) = (p.id[i], p.id[j]);
            if (ia, ib) == (a, b) || (ia, ib) == (b, a) {
                let d = [
                    p.x[j][0] - p.x[i][0],
                    p.x[j][1] - p.x[i][1],
                    p.x[j][2] - p.x[i][2],
                ];
                Some((p.r[i] + p.r[j] - dot(d, d).sqrt(), self.pairs.hist[k]))
            } else {
                None
            }
        })
    }
}

/// The kernel's own entry points (the stage driver reaches it through
/// [`super::native_stage::NativeStage`]).
impl NativeDem {
    /// Advance `n_steps` steps (forces first where none were computed yet).
    pub fn advance(&mut self, n_steps: u64) -> Result<()> {
        if self.pairs.is_empty() && self.out.is_empty() {
            self.compute_forces();
        }
        for _ in 0..n_steps {
            self.advance_one();
        }
        Ok(())
    }
    /// External (fluid) force on each particle, added every step until replaced, from the
    /// next half-step on.
    pub fn set_external_forces(&mut self, forces: &[Vec3]) -> Result<()> {
        if forces.len() != self.particles.len() {
            return Err(crate::error::GritError::Backend {
                backend: "native".into(),
                message: format!(
                    "{} external forces for {} particles",
                    forces.len(),
                    self.particles.len()
                ),
            });
        }
        // they act from the next half-step on: the total force of the last step takes the
        // difference (as liggghts-ext's external-force fix does)
        let p = &mut self.particles;
        for ((f, old), new) in p.f.iter_mut().zip(&p.f_ext).zip(forces) {
            for k in 0..3 {
                f[k] += new[k] - old[k];
            }
        }
        p.f_ext.copy_from_slice(forces);
        Ok(())
    }
    /// The drag evaluated at every step from now on, F_i = beta_i (u_i - v_i), in the order
    /// of the particles; empty slices: none. It enters at the next force evaluation.
    pub fn set_grain_drag(&mut self, beta: &[f64], u: &[Vec3]) -> Result<()> {
        let n = self.particles.len();
        if !(beta.is_empty() && u.is_empty()) && (beta.len() != n || u.len() != n) {
            return Err(crate::error::GritError::Backend {
                backend: "native".into(),
                message: format!(
                    "drag coefficients for {} and fluid velocities for {} of {n} particles",
                    beta.len(),
                    u.len()
                ),
            });
        }
        let p = &mut self.particles;
        p.drag_beta.clear();
        p.drag_beta.extend_from_slice(beta);
        p.drag_u.clear();
        p.drag_u.extend_from_slice(u);
        Ok(())
    }
    /// New velocities `(id, velocity)` of particles with prescribed motion, from the next
    /// step on.
    pub fn set_prescribed_velocities(&mut self, changes: &[(u64, Vec3)]) -> Result<()> {
        let p = &mut self.particles;
        for &(id, v) in changes {
            match p.id.iter().position(|&i| i == id) {
                Some(i) if p.fixed[i] => p.v[i] = v,
                found => {
                    return Err(crate::error::GritError::Backend {
                        backend: "native".into(),
                        message: format!(
                            "particle {id} {}: its velocity cannot be prescribed",
                            if found.is_some() {
                                "moves freely"
                            } else {
                                "is gone"
                            }
                        ),
                    })
                }
            }
        }
        Ok(())
    }
    /// Cementation: what the normal model makes of every existing contact (WCM: a bond).
    pub fn cement(&mut self) -> Result<()> {
        let model = self.law.normal;
        self.pairs.hist.iter_mut().for_each(|h| model.cement(h));
        let wall_model = self.wall_law.normal;
        self.wall_hist.for_each_mut(|h| wall_model.cement(h));
        self.law.cemented = true;
        self.wall_law.cemented = true;
        Ok(())
    }
    /// Set the normal state of the listed pairs (ids) that are in contact and evaluate the
    /// forces anew at the current state with the contact histories left as they were (what
    /// LIGGGHTS's run set-up does). Returns the number of pairs set.
    pub fn set_pair_states(&mut self, states: &[(u64, u64, ContactState)]) -> usize {
        let key = |a: u64, b: u64| (a.min(b), a.max(b));
        let want: rustc_hash::FxHashMap<(u64, u64), ContactState> =
            states.iter().map(|&(a, b, s)| (key(a, b), s)).collect();
        let id = &self.particles.id;
        let mut set = 0;
        for k in 0..self.pairs.len() {
            let (i, j) = (self.pairs.i[k] as usize, self.pairs.j[k] as usize);
            let Some(&s) = want.get(&key(id[i], id[j])) else {
                continue;
            };
            let h = &mut self.pairs.hist[k];
            if h.state == ContactState::Open {
                continue;
            }
            if self.law.normal.set_state(h, s) {
                set += 1;
            }
        }
        self.refresh_forces();
        set
    }

    /// Forces and torques anew at the current state with the contact histories left as they
    /// were: between steps, after the walls or the particles changed (LIGGGHTS's run set-up
    /// evaluates them so too).
    pub fn refresh_forces(&mut self) {
        if self.pairs.needs_rebuild(&self.particles.x) {
            self.rebuild();
        }
        // The wall histories go back with the near-wall list they were kept for (a list
        // remade by this pass would leave near grains without their histories).
        let (pairs, walls) = (self.pairs.hist.clone(), self.wall_hist.clone());
        let near = self.near_walls.clone();
        self.compute_forces();
        self.pairs.hist = pairs;
        self.wall_hist = walls;
        self.near_walls = near;
    }
    /// Bond and unbonded-contact counts per particle.
    pub fn counts(&self) -> ContactCounts {
        let n = self.particles.len();
        let mut c = ContactCounts {
            n_b: vec![0; n],
            n_c: vec![0; n],
        };
        for k in 0..self.pairs.len() {
            let (i, j) = (self.pairs.i[k] as usize, self.pairs.j[k] as usize);
            match self.pairs.hist[k].state {
                ContactState::Open => {}
                ContactState::Bond => {
                    c.n_b[i] += 1;
                    c.n_b[j] += 1;
                }
                _ => {
                    c.n_c[i] += 1;
                    c.n_c[j] += 1;
                }
            }
        }
        c
    }
}
