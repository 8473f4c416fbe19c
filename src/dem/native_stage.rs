//! The native kernel as a [`DemBackend`]: one step per call, the top wall's servo applied
//! before each step.
use super::backend::{ContactCounts, ContactRow, DemBackend, DemSeconds, Vec3};
use super::contact::ContactState;
use super::walls::{Penetrometer, Servo};
use super::NativeDem;
use crate::error::{decode_state, encode_state, GritError, Result};

pub struct NativeStage {
    pub dem: NativeDem,
    /// The servo and the loaded area it divides the top force by.
    servo: Option<(Servo, f64)>,
}

impl NativeStage {
    pub fn new(dem: NativeDem) -> Self {
        NativeStage { dem, servo: None }
    }

    /// The state [`DemBackend::save_state`] wrote.
    pub fn from_state(bytes: &[u8]) -> Result<Self> {
        let (mut dem, servo): (NativeDem, _) = decode_state("native DEM", bytes)?;
        // The drag per DEM step, where the run had one, follows the kernel and its servo.
        let head = bincode::serialized_size(&(&dem, &servo)).map_err(|e| GritError::Backend {
            backend: "native".into(),
            message: format!("the checkpoint's state does not read back: {e}"),
        })? as usize;
        if let Some(tail) = bytes.get(head..).filter(|t| !t.is_empty()) {
            let (beta, u): (Vec<f64>, Vec<Vec3>) = decode_state("native DEM", tail)?;
            dem.set_grain_drag(&beta, &u)?;
        }
        Ok(NativeStage { dem, servo })
    }
}

impl DemBackend for NativeStage {
    fn name(&self) -> &'static str {
        "native"
    }
    fn save_state(&self) -> Option<Result<Vec<u8>>> {
        let p = &self.dem.particles;
        Some(
            encode_state("native DEM", &(&self.dem, &self.servo)).and_then(|mut bytes| {
                if !p.drag_beta.is_empty() {
                    bytes.extend(encode_state("native DEM", &(&p.drag_beta, &p.drag_u))?);
                }
                Ok(bytes)
            }),
        )
    }
    fn chunk(&self) -> u64 {
        1
    }
    fn run(&mut self, n: u64) -> Result<()> {
        for _ in 0..n {
            if let Some((s, area)) = self.servo {
                let stress = if area > 0.0 {
                    self.dem.top_force / area
                } else {
                    0.0
                };
                if let Some(t) = self.dem.walls.top.as_mut() {
                    t.v = s.speed(stress);
                }
            }
            self.dem.advance_one();
        }
        Ok(())
    }
    fn step(&self) -> u64 {
        self.dem.step
    }
    fn time(&self) -> f64 {
        self.dem.time
    }
    fn dt(&self) -> f64 {
        self.dem.dt
    }
    fn set_dt(&mut self, dt: f64) -> Result<()> {
        self.dem.dt = dt;
        Ok(())
    }
    fn gravity(&self) -> Vec3 {
        self.dem.gravity
    }
    fn ids(&self) -> &[u64] {
        &self.dem.particles.id
    }
    fn classes(&self) -> &[u16] {
        &self.dem.particles.class
    }
    fn positions(&self) -> &[Vec3] {
        &self.dem.particles.x
    }
    fn velocities(&self) -> &[Vec3] {
        &self.dem.particles.v
    }
    fn radii(&self) -> &[f64] {
        &self.dem.particles.r
    }
    fn masses(&self) -> &[f64] {
        &self.dem.particles.m
    }
    fn forces(&self) -> &[Vec3] {
        &self.dem.particles.f
    }
    fn counts(&mut self) -> Result<ContactCounts> {
        Ok(self.dem.counts())
    }
    fn rms_speed(&self) -> f64 {
        self.dem.rms_speed()
    }
    fn max_overlap_ratio(&mut self) -> f64 {
        self.dem.max_overlap_ratio
    }
    fn outside(&self) -> Option<usize> {
        self.dem
            .particles
            .x
            .iter()
            .position(|x| self.dem.walls.outside(*x))
    }
    fn set_external_forces(&mut self, forces: &[Vec3]) -> Result<()> {
        self.dem.set_external_forces(forces)
    }
    fn set_grain_drag(&mut self, beta: &[f64], u: &[Vec3]) -> Result<()> {
        self.dem.set_grain_drag(beta, u)
    }
    fn remove(&mut self, keep: &[bool]) -> Result<()> {
        self.dem.retain(keep);
        Ok(())
    }
    fn top_z(&self) -> Option<f64> {
        self.dem.walls.top.as_ref().map(|t| t.z)
    }
    fn top_force(&self) -> f64 {
        self.dem.top_force
    }
    fn top_hole_radius(&self) -> f64 {
        self.dem
            .walls
            .top
            .as_ref()
            .map(|t| t.hole_radius)
            .unwrap_or(0.0)
    }
    fn set_servo(&mut self, servo: Option<Servo>, area: f64) -> Result<()> {
        self.servo = servo.map(|s| (s, area));
        if servo.is_none() {
            if let Some(t) = &mut self.dem.walls.top {
                t.v = 0.0;
            }
        }
        Ok(())
    }
    fn open_outlet(&mut self, radius: f64) -> Result<f64> {
        let top = self.dem.walls.top.as_mut().ok_or_else(|| {
            GritError::invalid(
                "container",
                "no top wall",
                "the produce stage needs a top wall",
            )
        })?;
        top.v = 0.0;
        if top.hole_radius <= 0.0 {
            top.hole_radius = radius;
        }
        let r = top.hole_radius;
        self.dem.refresh_forces();
        Ok(r)
    }
    fn set_top_wall_speed(&mut self, speed: f64) -> Result<()> {
        match self.dem.walls.top.as_mut() {
            Some(t) if self.servo.is_none() => {
                t.v = speed;
                Ok(())
            }
            _ => Err(GritError::Backend {
                backend: "native".into(),
                message:
                    "the top wall's speed can be prescribed only for a top wall without its servo"
                        .into(),
            }),
        }
    }
    fn set_prescribed_velocities(&mut self, changes: &[(u64, Vec3)]) -> Result<()> {
        self.dem.set_prescribed_velocities(changes)
    }
    fn cement(&mut self) -> Result<()> {
        self.dem.cement()
    }
    fn set_pair_states(&mut self, states: &[(u64, u64, ContactState)]) -> Result<usize> {
        Ok(self.dem.set_pair_states(states))
    }
    fn insert_penetrometer(&mut self, geometry: &Penetrometer, hole_radius: f64) -> Result<()> {
        if let Some(t) = &mut self.dem.walls.top {
            t.hole_radius = hole_radius;
            t.v = 0.0;
        }
        self.dem.walls.penetrometer = Some(geometry.clone());
        Ok(())
    }
    fn penetrometer_apex(&self) -> Option<f64> {
        self.dem.walls.penetrometer.as_ref().map(|p| p.apex_z)
    }
    fn set_penetrometer_speed(&mut self, v: f64) -> Result<()> {
        if let Some(p) = &mut self.dem.walls.penetrometer {
            p.v = v;
        }
        Ok(())
    }
    fn remove_penetrometer(&mut self) -> Result<()> {
        self.dem.remove_penetrometer();
        Ok(())
    }
    fn contact(&mut self, a: u64, b: u64) -> Result<Option<ContactRow>> {
        let dem = &self.dem;
        let p = &dem.particles;
        Ok(dem.pair_state(a, b).map(|(delta, hist)| {
            let (ia, ib) = (
                p.id.iter().position(|&q| q == a),
                p.id.iter().position(|&q| q == b),
            );
            let r_eff = match (ia, ib) {
                (Some(i), Some(j)) => p.r[i] * p.r[j] / (p.r[i] + p.r[j]),
                _ => 0.0,
            };
            let mut copy = hist;
            let f = if hist.state == ContactState::Open {
                0.0
            } else {
                let law = &dem.law;
                law.normal
                    .elastic(law, &mut copy, delta, r_eff, 1.0 / r_eff)
                    .map(|n| n.force)
                    .unwrap_or(0.0)
            };
            (delta, format!("{:?}", hist.state), f)
        }))
    }
    fn seconds(&self) -> DemSeconds {
        let t = self.dem.timers;
        DemSeconds {
            total: (t.neighbor + t.contacts + t.integrate).as_secs_f64(),
            contacts: t.contacts.as_secs_f64(),
            transfer: 0.0,
        }
    }
    fn sleep(&self) -> Option<&super::sleep::SleepSet> {
        Some(&self.dem.sleep)
    }
    fn into_native(self: Box<Self>) -> Option<NativeDem> {
        Some(self.dem)
    }
}
