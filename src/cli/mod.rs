//! One subcommand per file.

pub mod cases;
pub mod run;
pub mod validate;
