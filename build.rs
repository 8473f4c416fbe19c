//! Build script. Without optional features it does nothing: the crate needs only the Rust
//! toolchain. Each feature's native build lives in its own file under build/.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    #[cfg(feature = "openfoam")]
    openfoam_build::run();
}

#[cfg(feature = "openfoam")]
#[path = "build/openfoam.rs"]
mod openfoam_build;
