//! The DEM backend trait: what the stage driver and the fluid coupling need from a DEM engine.
//! Implemented by the native kernel (`dem::NativeDem`) and, behind the `liggghts` feature,
//! by Debian's LIGGGHTS (`liggghts::LiggghtsDem`).
use crate::error::Result;

pub type Vec3 = [f64; 3];

/// Per-particle bond and contact counts (thesis Eqs. 5.1-5.3): N_b bonded (modified-JKR)
/// contacts, N_c unbonded (Hertz or original-JKR) contacts.
#[derive(Clone, Debug, Default)]
pub struct ContactCounts {
    pub n_b: Vec<u32>,
    pub n_c: Vec<u32>,
}

pub trait DemBackend {
    /// Advance `n_steps` DEM steps of the current time step.
    fn advance(&mut self, n_steps: u64) -> Result<()>;
    fn time(&self) -> f64;
    fn ids(&self) -> &[u64];
    fn positions(&self) -> &[Vec3];
    fn velocities(&self) -> &[Vec3];
    fn radii(&self) -> &[f64];
    /// External (fluid) force per particle, in the order of `ids()`, added every step until replaced.
    fn set_external_forces(&mut self, forces: &[Vec3]) -> Result<()>;
    /// Cementation: every existing contact becomes a bond (WCM).
    fn cement(&mut self) -> Result<()>;
    fn counts(&self) -> ContactCounts;
}
