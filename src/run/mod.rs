//! Running a case: the stage driver, its outputs and the progress bar.
pub mod driver;
pub mod output;
pub mod progress;
pub mod setup;
pub mod skips;
pub mod stage;

pub use driver::{prepare, run, RunOptions};
pub use output::{RunSummary, StageSummary};
