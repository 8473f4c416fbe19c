//! Benchmarks: ratios measured side by side in one run (the machine is shared and noisy, so
//! absolute times are only indicative).
pub mod coupled;
pub mod coupling;
pub mod dem;
pub mod memory;
pub mod skips;
pub mod tradeoff;
pub mod transfer;
