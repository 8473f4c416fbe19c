//! Native finite-volume fluid solver for CFD-DEM model A: incompressible PISO with void
//! fraction and implicit drag on the polyMesh ([`piso`]), its LDU linear solvers
//! ([`matrix`]), the backend trait ([`backend`]) and the fluid validation suite ([`validate`]).
pub mod backend;
pub mod eps_step;
pub mod fvc;
mod fvm;
pub mod matrix;
pub mod p_eqn;
pub mod piso;
pub mod solid_flux;
mod state;
pub mod time_step;
pub mod vof;
pub mod vof_cases;
pub mod vof_cuts;
pub mod vof_setup;

pub use backend::{CouplingFields, FluidBackend, StepReport};
pub use matrix::{SolveStats, SolverControls};
pub use piso::{
    sample_bcs, Convection, FluidBc, FluidProps, NativeFluid, PisoControls, VoidFractionRate,
};
