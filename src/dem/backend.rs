//! The DEM backend: everything a stage (the dry stages and the coupled produce stage alike)
//! asks of a DEM engine. One object-safe trait, driven as `&mut dyn DemBackend`; implemented
//! by the native kernel ([`super::native_stage::NativeStage`]) and, behind the `liggghts`
//! feature, by Debian's LIGGGHTS (`liggghts::LiggghtsStage`). The walls, the top-wall servo
//! and the penetrometer belong to the backend; the stage driver only commands them.
use super::contact::ContactState;
use super::walls::{Penetrometer, Servo};
use crate::error::Result;

pub use crate::vec3::Vec3;

/// Per-particle bond and contact counts (thesis Eqs. 5.1-5.3): N_b bonded (modified-JKR)
/// contacts, N_c unbonded (Hertz or original-JKR) contacts.
#[derive(Clone, Debug, Default)]
pub struct ContactCounts {
    pub n_b: Vec<u32>,
    pub n_c: Vec<u32>,
}

/// A contact for the contact-history output: overlap [m], state, elastic normal force [N].
pub type ContactRow = (f64, String, f64);

/// Seconds a backend spent in its own DEM work, and what its sleeping set skipped.
#[derive(Clone, Copy, Debug, Default)]
pub struct DemSeconds {
    /// Neighbour list, contact forces and integration (native), or the `run` calls (LIGGGHTS).
    pub total: f64,
    /// The contact-force passes alone (native; 0 where the backend does not say).
    pub contacts: f64,
    /// Moving particle state out of the backend's process and external forces into it
    /// (LIGGGHTS's gathers and force scatters; 0 native). The gathers after `run` calls are
    /// in `total` too.
    pub transfer: f64,
}

pub trait DemBackend {
    /// "native" or "liggghts" (for the summary).
    fn name(&self) -> &'static str;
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
    /// A new time step from the next step on (a produce stage's `dem_dt`).
    fn set_dt(&mut self, dt: f64) -> Result<()>;
    /// Gravity [m/s^2].
    fn gravity(&self) -> Vec3;

    fn ids(&self) -> &[u64];
    /// Size class of each particle (u16::MAX for explicit-list particles).
    fn classes(&self) -> &[u16];
    fn positions(&self) -> &[Vec3];
    fn velocities(&self) -> &[Vec3];
    fn radii(&self) -> &[f64];
    fn masses(&self) -> &[f64];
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

    /// External (fluid) force on each particle, in the order of `ids()`, added every step
    /// until replaced, from the next half-step on (the total force takes the difference).
    fn set_external_forces(&mut self, forces: &[Vec3]) -> Result<()>;
    /// Drag evaluated at every step until replaced, F_i = beta_i (u_i - v_i) with the
    /// particle's velocity of the step (`fluid.drag_per_dem_step`, CFDEM's implForceDEM), in
    /// the order of `ids()`; empty slices: none.
    fn set_grain_drag(&mut self, beta: &[f64], u: &[Vec3]) -> Result<()>;
    /// Remove the particles whose `keep` entry is false (produced sand above the outlet).
    fn remove(&mut self, keep: &[bool]) -> Result<()>;

    /// Height of the top wall [m] (None without one).
    fn top_z(&self) -> Option<f64>;
    /// Vertical force of the particles on the top wall [N] (positive = pushing it up).
    fn top_force(&self) -> f64;
    /// Radius of the top wall's central hole [m] (0: none).
    fn top_hole_radius(&self) -> f64;
    /// Start (Some) or stop (None: the wall stays where it is, at rest) the servo; `area` is
    /// the loaded area the stress is measured over.
    fn set_servo(&mut self, servo: Option<Servo>, area: f64) -> Result<()>;
    /// Make the top wall an outlet: at rest, with a central hole of `radius` where it has
    /// none yet, and the forces evaluated for the walls as they now stand. Returns the hole
    /// radius in use.
    fn open_outlet(&mut self, radius: f64) -> Result<f64>;

    /// Cementation (WCM): every existing contact becomes a bond.
    fn cement(&mut self) -> Result<()>;

    /// Set the normal state of the particle pairs `(id a, id b, state)` that are in contact
    /// (pairs out of contact are left as they are), and evaluate the forces of the current
    /// state anew for them without advancing any contact history (as LIGGGHTS's run set-up
    /// does). Returns the number of pairs set. A run that starts from another run's particles
    /// with its contacts formed afresh gives them back their bond states so.
    fn set_pair_states(&mut self, states: &[(u64, u64, ContactState)]) -> Result<usize>;

    /// Put the penetrometer in (apex at `geometry.apex_z`, moving at `geometry.v`) and open a
    /// hole of `hole_radius` in the top wall.
    fn insert_penetrometer(&mut self, geometry: &Penetrometer, hole_radius: f64) -> Result<()>;
    /// Apex height [m] of the penetrometer, if it is in.
    fn penetrometer_apex(&self) -> Option<f64>;
    fn set_penetrometer_speed(&mut self, v: f64) -> Result<()>;
    fn remove_penetrometer(&mut self) -> Result<()>;

    /// The top wall moves at `speed` [m/s] along z from the next step on (a piece of a wall
    /// schedule begins; the servo is off).
    fn set_top_wall_speed(&mut self, speed: f64) -> Result<()>;

    /// New velocities of particles with prescribed motion, `(id, velocity)`, from the next
    /// step on (a piece of a `motion` schedule begins).
    fn set_prescribed_velocities(&mut self, changes: &[(u64, Vec3)]) -> Result<()>;

    /// State of the contact between particle ids a and b (None: not a neighbour pair).
    fn contact(&mut self, a: u64, b: u64) -> Result<Option<ContactRow>>;

    /// Seconds of DEM work since the start of the run.
    fn seconds(&self) -> DemSeconds;
    /// The native sleeping set, where the backend has one.
    fn sleep(&self) -> Option<&super::sleep::SleepSet> {
        None
    }
    /// The native kernel inside, if this is it (benchmarks continue from a prepared sample).
    fn into_native(self: Box<Self>) -> Option<super::NativeDem>;
}
