//! The OpenFOAM plugin against the native solvers (feature `openfoam`; needs Debian's
//! openfoam/libopenfoam and the headers of scripts/fetch-openfoam-headers.sh).
#![cfg(feature = "openfoam")]
use grit::fluid::vof_setup::{FluidSetup, Phases};
use grit::fluid::{CouplingFields, FluidBackend, FluidBc, FluidProps, NativeFluid, PisoControls};
use grit::mesh::box_mesh;
use grit::openfoam::OpenFoamFluid;

fn channel_setup() -> FluidSetup {
    let mesh = box_mesh([0.0, 0.0, 0.0], [4e-3, 1e-3, 1e-3], [16, 4, 4]).unwrap();
    let bcs: Vec<FluidBc> = mesh
        .patches
        .iter()
        .map(|p| match p.name.as_str() {
            "xmin" => FluidBc::uniform_inlet(&mesh, "xmin", [1e-2, 0.0, 0.0]).unwrap(),
            "xmax" => FluidBc::Outlet(1e5),
            _ => FluidBc::Wall,
        })
        .collect();
    let ctl = PisoControls {
        dt: 1e-5,
        ..Default::default()
    };
    FluidSetup::new(mesh, Phases::One(FluidProps::WATER), bcs, ctl)
}

fn max_abs_diff3(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (0..3).map(|k| (x[k] - y[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max)
}

#[test]
fn one_phase_plugin_matches_native_piso() {
    let setup = channel_setup();
    let n = setup.mesh.n_cells();
    let mut nat = NativeFluid::new(setup.mesh.clone(), FluidProps::WATER, setup.bcs.clone(), setup.ctl).unwrap();
    let mut of = OpenFoamFluid::new(&setup, None).unwrap();
    let mut cf = CouplingFields::uniform(n, 0.6, 2e6);
    for (c, x) in setup.mesh.cell_centres.iter().enumerate() {
        if x[0] > 2e-3 {
            cf.eps[c] = 0.45;
            cf.ksl[c] = 8e6;
        }
    }
    for step in 0..20 {
        let rn = nat.step(&cf).unwrap();
        let ro = of.step(&cf).unwrap();
        if step == 0 || step == 19 {
            eprintln!("native  {rn}\nopenfoam {ro}");
        }
    }
    let umax = nat.u().iter().map(|u| u[0].abs()).fold(0.0, f64::max);
    let du = max_abs_diff3(nat.u(), of.u());
    let pmax = nat.p().iter().map(|p| (p - 1e5).abs()).fold(0.0, f64::max);
    let dp = nat.p().iter().zip(of.p()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let dg = max_abs_diff3(nat.grad_p(), of.grad_p());
    let gmax = nat.grad_p().iter().map(|g| g[0].abs()).fold(0.0, f64::max);
    eprintln!("|U| max {umax:.4e} dU {du:.3e}; p-p_out max {pmax:.4e} dp {dp:.3e}; gradp max {gmax:.3e} d {dg:.3e}");
    assert!(du <= 1e-6 * umax, "U differs by {du:e} (max {umax:e})");
    assert!(dp <= 1e-6 * pmax, "p differs by {dp:e} (max {pmax:e})");
}
