//! Running a case: the stage driver, the coupled produce stage, their outputs and the progress
//! bar.
pub mod checkpoint;
pub mod driver;
pub mod fluid_case;
pub mod output;
pub mod paraview;
pub mod production;
pub mod progress;
pub mod skips;

pub use driver::{prepare, resume, run, run_from, run_from_sample, RunOptions, RESOLVED_CASE};
pub use output::{RunSummary, StageSummary};
