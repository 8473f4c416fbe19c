//! One subcommand per file.

pub mod bench;
pub mod cases;
pub mod export;
pub mod run;
pub mod stress;
pub mod sweep;
pub mod validate;
