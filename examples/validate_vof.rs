//! The VOF validation table (issue 5 item 4): `cargo run --release --features openfoam
//! --example validate_vof [-- --reduced]`. Without the feature only the native checks run.
use grit::fluid::vof_validate::VofValidationSize;

fn main() -> anyhow::Result<()> {
    let reduced = std::env::args().any(|a| a == "--reduced");
    let size = if reduced {
        VofValidationSize::REDUCED
    } else {
        VofValidationSize::FULL
    };
    let t0 = std::time::Instant::now();
    #[cfg(feature = "openfoam")]
    let report = grit::openfoam::validate::run_all(size)?;
    #[cfg(not(feature = "openfoam"))]
    let report = grit::fluid::vof_validate::run_native(size)?;
    println!("{report}");
    println!("({:.1} s)", t0.elapsed().as_secs_f64());
    if !report.passed() {
        std::process::exit(1);
    }
    Ok(())
}
