//! grit: CFD-DEM co-simulation of sand production in weak sandstone.
pub mod case;
pub mod dem;
pub mod error;
pub mod post;
pub mod run;
pub mod mesh;
pub mod fluid;
pub mod coupling;
