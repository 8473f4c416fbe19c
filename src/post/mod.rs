//! Post-processing of the thesis (its appendix is a C# version): annular rings, bond and
//! contact statistics per ring and per size class, porosity; CSV, JSON and VTK output.
pub mod fluid_rings;
pub mod plot;
pub mod report;
pub mod rings;
pub mod vtk;

pub use rings::{class_bonds, coordination_number, ring_stats, ring_width, RingGeometry, RingRow};
