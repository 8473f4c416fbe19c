//! Native two-phase (VOF) solver: conservation, bounds, the one-phase path (issue 5 item 3).
use grit::fluid::vof::NativeVof;
use grit::fluid::vof_cases::{dam_break, dam_break_front};
use grit::fluid::vof_setup::{FluidSetup, Phases, VofBackend};
use grit::fluid::vof_validate::{run_native, VofValidationSize};
use grit::fluid::{CouplingFields, FluidBackend, FluidBc, FluidProps, NativeFluid, PisoControls};
use grit::mesh::box_mesh;

#[test]
fn native_vof_conserves_each_phase_and_stays_bounded() {
    let r = run_native(VofValidationSize::REDUCED).unwrap();
    eprintln!("{r}");
    assert!(r.passed());
}

#[test]
fn dam_break_front_advances_and_water_volume_is_kept() {
    let setup = dam_break(16, 2e-3).unwrap();
    let n = setup.mesh.n_cells();
    let mut f = NativeVof::new(&setup).unwrap();
    let v0 = f.phase_volumes();
    let x0 = dam_break_front(&setup, f.alpha().unwrap());
    for _ in 0..50 {
        f.step(&CouplingFields::clear(n)).unwrap();
    }
    let v1 = f.phase_volumes();
    let x1 = dam_break_front(&setup, f.alpha().unwrap());
    // A closed box below the open top: the water stays, its front runs out along the floor.
    assert!(((v1[0] - v0[0]) / v0[0]).abs() < 1e-9, "{v0:?} {v1:?}");
    assert!(x1 > x0 + 0.05, "front {x0} -> {x1}");
}

#[test]
fn one_phase_native_vof_is_the_native_piso() {
    let mesh = box_mesh([0.0; 3], [2e-3, 1e-3, 1e-3], [8, 4, 4]).unwrap();
    let bcs: Vec<FluidBc> = mesh
        .patches
        .iter()
        .map(|p| match p.name.as_str() {
            "xmin" => FluidBc::uniform_inlet(&mesh, "xmin", [1e-2, 0.0, 0.0]).unwrap(),
            "xmax" => FluidBc::Outlet(0.0),
            _ => FluidBc::Wall,
        })
        .collect();
    let ctl = PisoControls::default();
    let setup = FluidSetup::new(
        mesh.clone(),
        Phases::One(FluidProps::WATER),
        bcs.clone(),
        ctl,
    );
    let mut a = NativeVof::new(&setup).unwrap();
    let mut b = NativeFluid::new(mesh, FluidProps::WATER, bcs, ctl).unwrap();
    let cf = CouplingFields::uniform(setup.mesh.n_cells(), 0.5, 1e6);
    for _ in 0..5 {
        a.step(&cf).unwrap();
        b.step(&cf).unwrap();
    }
    assert_eq!(a.u(), b.u());
    assert!(a.alpha().is_none());
}
