//! Native DEM kernel and the DEM backend trait.
pub mod backend;
pub mod contact;
mod gather;
pub mod generate;
pub mod native;
pub mod native_stage;
pub mod neighbor;
mod pair_force;
pub mod params;
pub mod particles;
pub mod sleep;
pub mod snapshot;
mod wall_history;
pub mod walls;

pub use backend::{ContactCounts, ContactRow, DemBackend, DemSeconds, Vec3};
pub use native::NativeDem;
pub use native_stage::NativeStage;
