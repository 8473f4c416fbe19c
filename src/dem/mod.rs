//! Native DEM kernel and the DEM backend trait.
pub mod backend;
pub use backend::{ContactCounts, DemBackend, Vec3};
