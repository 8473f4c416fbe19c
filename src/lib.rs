//! grit: CFD-DEM co-simulation of sand production in weak sandstone.
pub mod bench;
pub mod case;
pub mod coupling;
pub mod dem;
pub mod error;
pub mod fluid;
pub mod mesh;
pub mod post;
pub mod run;
pub mod validate;
