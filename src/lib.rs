//! grit: CFD-DEM co-simulation of sand production in weak sandstone.
pub mod case;
pub mod dem;
pub mod error;
#[cfg(feature = "liggghts")]
pub mod liggghts;
pub mod post;
pub mod run;
pub mod validate;
