//! `cargo run --release --example validate_fluid [a|b|c|d|all]`: the fluid validation table
//! (what `grit validate fluid` prints once the lead wires it).
use grit::validate::fluid::*;
use grit::validate::Report;
fn main() -> grit::error::Result<()> {
    let which = std::env::args().nth(1).unwrap_or_else(|| "all".into());
    let mut r = Report::new("fluid validation");
    let t = std::time::Instant::now();
    match which.as_str() {
        "a" => {
            r.extend(fixed_bed(&FixedBedSetup::default())?.checks);
            r.extend(
                fixed_bed(&FixedBedSetup {
                    void_fraction: grit::coupling::VoidFractionModel::Divided,
                    ..Default::default()
                })?
                .checks,
            );
        }
        "b" => r.extend(radial_darcy(&RadialDarcySetup::default())?.checks),
        "c" => r.extend(settling_all()?),
        "d" => r.extend(mesh_convergence(&MeshConvergenceSetup::default())?.checks),
        _ => {
            r = run_all()?;
            println!("({:.1} s)", t.elapsed().as_secs_f64());
            std::process::exit(if r.passed() { 0 } else { 1 });
        }
    }
    println!("{r}\n({:.1} s)", t.elapsed().as_secs_f64());
    std::process::exit(if r.passed() { 0 } else { 1 });
}
