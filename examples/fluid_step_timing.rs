//! Time per fluid step on the 3920-cell O-grid (Set I water, 1e-5 m/s, uniform bed eps 0.45).
use grit::fluid::*;
fn main() {
    let mesh = grit::mesh::OGridParams::default().build().unwrap();
    let nc = mesh.n_cells();
    let bcs = sample_bcs(&mesh, 1e-5, 1e6).unwrap();
    let vp = std::f64::consts::PI * 0.227e-3f64.powi(3) / 6.0;
    let ksl = 0.55 / vp * grit::coupling::di_felice::beta(1000.0, 1e-3, 0.227e-3, 0.45, 0.0);
    let cf = CouplingFields::uniform(nc, 0.45, ksl);
    let mut f = NativeFluid::new(mesh, FluidProps::WATER, bcs, PisoControls::default()).unwrap();
    for _ in 0..5 {
        f.step(&cf).unwrap();
    }
    let n = 200;
    let t = std::time::Instant::now();
    let mut r = f.last_report();
    for _ in 0..n {
        r = f.step(&cf).unwrap();
    }
    println!(
        "{nc} cells: {:.3} ms per fluid step; last: {r}",
        1e3 * t.elapsed().as_secs_f64() / n as f64
    );
}
