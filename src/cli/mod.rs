//! One subcommand per file.

pub mod cases;
pub mod export;
pub mod run;
pub mod validate;
