use grit::fluid::*;
use grit::mesh::*;
fn main() {
    let mesh = box_mesh([0.0; 3], [12e-3, 2e-3, 2e-3], [24, 4, 4]).unwrap();
    let bcs: Vec<FluidBc> = mesh.patches.iter().map(|p| match p.name.as_str() {
        "xmin" => FluidBc::Inlet(vec![[2.5e-3, 0.0, 0.0]; p.size]),
        "xmax" => FluidBc::Outlet(1e6),
        _ => FluidBc::Slip,
    }).collect();
    let dt: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(1e-3);
    let ksl: f64 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let ctl = PisoControls { dt, n_non_orth: 0, gravity: [0.0; 3], ddt_corr: std::env::var("DDT").is_ok(), ..Default::default() };
    let nc = mesh.n_cells();
    let mut f = NativeFluid::new(mesh, FluidProps::WATER, bcs, ctl).unwrap();
    let e0: f64 = std::env::args().nth(3).map(|s| s.parse().unwrap()).unwrap_or(0.4); let mut cf = CouplingFields::uniform(nc, e0, ksl);
    for c in 0..nc { let x = f.mesh().cell_centres[c][0]; if x < 3e-3 || x > 9e-3 { cf.eps[c] = 1.0; cf.ksl[c] = 0.0; } }
    for s in 0..100 { if s < 3 { dump(&f); }
        let r = f.step(&cf);
        match r { Ok(r) => if s % 10 == 0 || s < 5 { let u = f.u(); println!("{s} {r}  u0 {:?} umid {:?} p0 {:.6e}", u[0], u[nc/2], f.p()[0]-1e6) }, Err(e) => { println!("{e}"); break; } }
    }
}
#[allow(dead_code)]
fn dump(f: &NativeFluid) {
    let m = f.mesh();
    for c in 0..24 { print!("{:.4e} ", f.u()[c][0]); }
    println!();
    for c in 0..24 { print!("{:.4e} ", f.p()[c]-1e6); }
    println!();
    for fc in 0..m.n_internal_faces() { if m.owner[fc] < 24 && m.neighbour[fc] == m.owner[fc]+1 { print!("{:.4e} ", f.phi()[fc]/m.mag_sf[fc]); } }
    println!();
}
