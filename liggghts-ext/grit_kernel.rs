//! grit's contact kernel alone: the crate root build.rs compiles (`--cfg grit_kernel`) into
//! the static library libgrit_wcm.so links, so LIGGGHTS's `model grit` runs grit's own
//! src/dem/contact (and src/vec3.rs), nothing else of grit. The C ABI is src/dem/contact/ffi.rs.
#![allow(dead_code)]

#[path = "../src/vec3.rs"]
pub mod vec3;

#[path = "../src/dem/contact/mod.rs"]
pub mod contact;

/// The paths the kernel's files use inside grit (`crate::dem::contact`).
pub mod dem {
    pub use crate::contact;
}
