//! grit: CFD-DEM co-simulation of sand production in weak sandstone.
#![allow(clippy::needless_range_loop)] // index loops mirror the equations (cells, components)
#![allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > 0.0)` is meant: it also rejects NaN
pub mod bench;
pub mod case;
pub mod coupling;
pub mod cpu;
pub mod dem;
pub mod error;
pub mod fluid;
pub mod foam_case;
#[cfg(feature = "liggghts")]
pub mod liggghts;
pub mod mesh;
#[cfg(feature = "openfoam")]
pub mod openfoam;
pub mod post;
pub mod run;
pub mod setup;
pub mod stress;
pub mod sweep;
pub mod validate;
pub mod vec3;
