//! Debian's LIGGGHTS 3.8 as a DEM backend (cargo feature `liggghts`).
//!
//! - `liggghts-ext/` (C++, built by build.rs) adds the weak cement model to the unmodified
//!   libliggghts: `pair_style gran model grit` (grit's contact kernel), the same for `fix wall/gran`.
//! - [`library`]: libliggghts + liggghts-ext loaded with libloading, bindgen bindings in [`ffi`].
//! - LIGGGHTS runs in a worker process ([`worker`], binary `grit-liggghts-worker`); grit talks
//!   to it through [`client::Worker`], so a LIGGGHTS error (exit(1), MPI_Abort) is reported
//!   with its message, the stage and the log tail instead of killing grit.
//! - [`dem::LiggghtsDem`] implements [`crate::dem::DemBackend`].
//! - [`translate`]: a case as LIGGGHTS commands (data file with the native generate positions,
//!   walls, servo, penetrometer STL); [`stage::LiggghtsStage`] runs it under the shared stage
//!   driver (`grit run` with `backend.dem = "liggghts"`), same outputs as native.
//! - [`export`]: `grit export liggghts`, the case as a standalone deck for stock `liggghts`.
//! - [`two_particle`], [`validate`]: `grit validate liggghts`, (a) two-body histories against
//!   the native kernel, (b) sample statistics against the native seed spread.
//! - [`bench`]: LIGGGHTS's seconds per particle-step on a given (native) sample.
pub mod bench;
pub mod client;
pub mod dem;
pub mod export;
pub mod ffi;
pub mod library;
pub mod protocol;
pub mod stage;
pub mod translate;
pub mod two_particle;
pub mod worker;

pub use client::Worker;
pub use dem::LiggghtsDem;
pub use stage::LiggghtsStage;
