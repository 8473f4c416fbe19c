//! Model-A fluid-particle coupling, shared by every DEM/fluid backend pair: particle location
//! ([`locate`]), void fraction, cell-averaged particle velocity, Di Felice drag with implicit
//! K_sl, pressure-gradient and viscous forces ([`exchange`]). The coupling interval N
//! (CFD Δt = N DEM Δt) is the driver's: it calls [`Coupler::exchange`] every N DEM steps,
//! passes `Exchange::fields` to `FluidBackend::step`, and `Exchange::total()` to the DEM.
pub mod adaptive;
pub mod di_felice;
pub mod exchange;
pub mod locate;
pub mod oscillation;
pub mod viscous_skip;

pub use exchange::{
    exchange, Coupler, CouplingParams, DragTreatment, Exchange, ExchangeStats, FluidState,
    Particles, VoidFractionModel,
};
pub use locate::CellLocator;
