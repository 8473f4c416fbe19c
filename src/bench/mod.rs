//! Benchmarks behind `grit bench`.
pub mod coupling;
