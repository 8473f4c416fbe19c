//! What the stage driver needs from a DEM engine: stepping, the top wall (fixed or servo),
//! the penetrometer, cementation and the particle state for the outputs. The native kernel
//! ([`NativeStage`]) steps one at a time; the LIGGGHTS backend (`liggghts::LiggghtsStage`)
//! steps in chunks, so the driver asks each backend how many steps it likes per call and
//! lands the chunks on every output, watchdog and stage event.
use crate::dem::contact::ContactState;
use crate::dem::walls::Penetrometer;
use crate::dem::{ContactCounts, DemBackend, NativeDem, Vec3};
use crate::error::{GritError, Result};

/// The stress servo of the top wall (thesis Ch. 4), every step: down at `max_wall_speed`
/// while the stress is below `approach_fraction` of the target, then
/// `v = -clamp(gain * (target - stress) / target, -vmax, vmax)` (gain in m/s).
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct Servo {
    /// Target vertical stress [Pa].
    pub target_stress: f64,
    /// Approach speed and speed limit [m/s].
    pub max_wall_speed: f64,
    /// Proportional gain [m/s].
    pub gain: f64,
    pub approach_fraction: f64,
}

impl Servo {
    /// Wall speed [m/s] (negative = down) for the measured stress.
    pub fn speed(&self, stress: f64) -> f64 {
        let (st, vmax) = (self.target_stress, self.max_wall_speed);
        if stress < self.approach_fraction * st {
            -vmax
        } else {
            let err = (st - stress) / st;
            -(self.gain * err).clamp(-vmax, vmax)
        }
    }

    /// Set the native top wall's speed for the stress the particles put on its `area` now.
    pub fn drive(&self, dem: &mut NativeDem, area: f64) {
        let stress = if area > 0.0 {
            dem.top_force / area
        } else {
            0.0
        };
        if let Some(t) = dem.walls.top.as_mut() {
            t.v = self.speed(stress);
        }
    }
}

/// A contact for the contact-history output: overlap [m], state, elastic normal force [N].
pub type ContactRow = (f64, String, f64);

pub trait StageBackend: Sized {
    /// The produce stage (fluid coupling); only the native kernel couples to a fluid so far.
    fn produce(
        d: &mut super::driver::Driver<'_, Self>,
        _index: usize,
        _stage: &crate::case::ProduceStage,
        _notes: &mut Vec<String>,
    ) -> Result<u64> {
        Err(crate::error::GritError::Backend {
            backend: d.dem.backend_name().into(),
            message: "the produce stage (fluid coupling) runs on backend.dem = \"native\" only"
                .into(),
        })
    }

    /// "native" or "liggghts" (for the summary).
    fn backend_name(&self) -> &'static str;
    /// The backend's whole state for a checkpoint; `None`: this backend does not checkpoint.
    fn save_state(&self) -> Option<Result<Vec<u8>>> {
        None
    }
    /// Steps the backend likes to run per call (the driver runs fewer to hit an event).
    fn chunk(&self) -> u64;
    /// Advance `n` steps; the top wall follows its servo (if on) every step.
    fn run(&mut self, n: u64) -> Result<()>;
    /// Steps done since the start of the run.
    fn step(&self) -> u64;
    fn time(&self) -> f64;
    fn dt(&self) -> f64;

    fn ids(&self) -> &[u64];
    /// Size class of each particle (u16::MAX for explicit-list particles).
    fn classes(&self) -> &[u16];
    fn positions(&self) -> &[Vec3];
    fn velocities(&self) -> &[Vec3];
    fn radii(&self) -> &[f64];
    /// Total force on each particle after the last step.
    fn forces(&self) -> &[Vec3];
    /// Bond and unbonded-contact counts per particle, in the order of `ids()`.
    fn counts(&mut self) -> Result<ContactCounts>;
    fn rms_speed(&self) -> f64 {
        let v = self.velocities();
        if v.is_empty() {
            return 0.0;
        }
        (v.iter()
            .map(|v| v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            .sum::<f64>()
            / v.len() as f64)
            .sqrt()
    }
    /// Largest particle-pair overlap over the smaller radius.
    fn max_overlap_ratio(&mut self) -> f64;
    /// Index of a particle whose centre is outside the container, if any.
    fn outside(&self) -> Option<usize>;

    /// Height of the top wall [m] (None without one).
    fn top_z(&self) -> Option<f64>;
    /// Vertical force of the particles on the top wall [N] (positive = pushing it up).
    fn top_force(&self) -> f64;
    /// Start (Some) or stop (None: the wall stays where it is, at rest) the servo.
    fn set_servo(&mut self, servo: Option<Servo>, area: f64) -> Result<()>;

    /// Cementation (WCM): every existing contact becomes a bond.
    fn cement(&mut self) -> Result<()>;

    /// Put the penetrometer in (apex at `geometry.apex_z`, moving at `geometry.v`) and open a
    /// hole of `hole_radius` in the top wall.
    fn insert_penetrometer(&mut self, geometry: &Penetrometer, hole_radius: f64) -> Result<()>;
    /// Apex height [m] of the penetrometer, if it is in.
    fn penetrometer_apex(&self) -> Option<f64>;
    fn penetrometer_speed(&self) -> f64;
    fn set_penetrometer_speed(&mut self, v: f64) -> Result<()>;
    fn remove_penetrometer(&mut self) -> Result<()>;

    /// State of the contact between particle ids a and b (None: not a neighbour pair).
    fn contact(&mut self, a: u64, b: u64) -> Result<Option<ContactRow>>;
}

/// The native kernel as a stage backend: one step per call, the servo applied before each.
pub struct NativeStage {
    pub dem: NativeDem,
    servo: Option<(Servo, f64)>,
}

impl NativeStage {
    pub fn new(dem: NativeDem) -> Self {
        NativeStage { dem, servo: None }
    }

    /// The state [`StageBackend::save_state`] wrote.
    pub fn from_state(bytes: &[u8]) -> Result<Self> {
        let (dem, servo) = bincode::deserialize(bytes).map_err(|e| GritError::Backend {
            backend: "native".into(),
            message: format!("the checkpoint's DEM state does not read back: {e}"),
        })?;
        Ok(NativeStage { dem, servo })
    }
}

impl StageBackend for NativeStage {
    fn produce(
        d: &mut super::driver::Driver<'_, Self>,
        index: usize,
        stage: &crate::case::ProduceStage,
        notes: &mut Vec<String>,
    ) -> Result<u64> {
        d.produce(index, stage, notes)
    }

    fn backend_name(&self) -> &'static str {
        "native"
    }
    fn save_state(&self) -> Option<Result<Vec<u8>>> {
        Some(
            bincode::serialize(&(&self.dem, &self.servo)).map_err(|e| GritError::Backend {
                backend: "native".into(),
                message: format!("cannot serialise the DEM state: {e}"),
            }),
        )
    }
    fn chunk(&self) -> u64 {
        1
    }
    fn run(&mut self, n: u64) -> Result<()> {
        for _ in 0..n {
            if let Some((s, area)) = self.servo {
                s.drive(&mut self.dem, area);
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
    fn forces(&self) -> &[Vec3] {
        &self.dem.particles.f
    }
    fn counts(&mut self) -> Result<ContactCounts> {
        Ok(DemBackend::counts(&self.dem))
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
    fn top_z(&self) -> Option<f64> {
        self.dem.walls.top.as_ref().map(|t| t.z)
    }
    fn top_force(&self) -> f64 {
        self.dem.top_force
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
    fn cement(&mut self) -> Result<()> {
        DemBackend::cement(&mut self.dem)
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
    fn penetrometer_speed(&self) -> f64 {
        self.dem
            .walls
            .penetrometer
            .as_ref()
            .map(|p| p.v)
            .unwrap_or(0.0)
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
                dem.law
                    .normal(&mut copy, delta, r_eff, 1.0 / r_eff)
                    .map(|n| n.0)
                    .unwrap_or(0.0)
            };
            (delta, format!("{:?}", hist.state), f)
        }))
    }
}
