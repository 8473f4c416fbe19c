use grit::fluid::*;
use grit::mesh::*;
fn main() {
    let a: Vec<usize> = std::env::args().skip(1).map(|s| s.parse().unwrap()).collect();
    let mesh = OGridParams { n_core: 4, n_transition: 2, n_outer: 3, n_z: 4, ..Default::default() }.build().unwrap();
    let bcs = sample_bcs(&mesh, 0.0, 1e6).unwrap();
    let nc = mesh.n_cells();
    let g = if a[2] == 1 { [0.0, 0.0, -9.81] } else { [0.0; 3] };
    let mut f = NativeFluid::new(mesh, FluidProps::WATER, bcs, PisoControls { n_non_orth: a[0], ddt_corr: a[1] == 1, gravity: g, ..Default::default() }).unwrap();
    for s in 0..3 { let r = f.step(&CouplingFields::clear(nc)).unwrap(); let m = f.u().iter().map(|u| grit::mesh::vec3::norm(*u)).fold(0.0, f64::max); println!("{s} umax {m:.3e} {r}"); }
}
