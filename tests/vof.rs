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

#[test]
fn mobility_ratios_of_table_7_2_are_the_thesis_values() {
    use grit::fluid::vof_cuts::table_7_2;
    let cases = table_7_2();
    let m = |name: &str| {
        cases
            .iter()
            .find(|c| c.name == name)
            .unwrap()
            .mobility_ratio()
    };
    // Thesis Sec. 7.3: CO2-W 0.12, W-HO 161.8, CO2-HO 1100 (as printed, rounded).
    assert!((m("CO2-W") - 0.12).abs() < 0.005, "{}", m("CO2-W"));
    assert!((m("W-HO") - 161.8).abs() < 0.05, "{}", m("W-HO"));
    assert!((m("CO2-HO") - 1100.0).abs() < 1.0, "{}", m("CO2-HO"));
    for c in &cases {
        if c.injected.1 == c.reservoir.1 {
            assert_eq!(c.mobility_ratio(), 1.0);
            assert!(!c.phases().is_two_phase());
        }
    }
}

#[test]
fn water_flood_breakthrough_and_cuts() {
    use grit::fluid::vof_cases::{porous_flood, PorousFlood};
    use grit::fluid::vof_cuts::{water_and_oil_cut, OutletCuts};
    let pf = PorousFlood::default();
    let (setup, cf) = porous_flood(&pf).unwrap();
    let mut f = NativeVof::new(&setup).unwrap();
    let mut cuts = OutletCuts::new("xmax");
    // Pore volume over the injection rate.
    let pv: f64 = (0..setup.mesh.n_cells())
        .map(|c| cf.eps[c] * setup.mesh.cell_volumes[c])
        .sum();
    let q = pf.u_in * pf.size[1] * pf.size[2];
    let t_pv = pv / q;
    let mut last = None;
    while f.time() < 1.5 * t_pv {
        f.step(&cf).unwrap();
        last = Some(cuts.sample(&f).unwrap());
    }
    let bt = cuts
        .breakthrough(0.01)
        .expect("water breaks through within 1.5 pore volumes");
    let (total, water) = cuts.cumulative();
    let s = last.unwrap();
    let (wc, oc) = water_and_oil_cut(["water", "oil"], s.cut1);
    eprintln!("pore volume / Q = {t_pv:.4} s, breakthrough {bt:.4} s, final WC {wc:.4} OC {oc:.4}, cumulative water {:.4}", water / total);
    // Unfavourable mobility (M = 162): water breaks through before one pore volume.
    assert!(bt > 0.2 * t_pv && bt < t_pv, "breakthrough {bt} vs {t_pv}");
    assert!((wc + oc - 1.0).abs() < 1e-9);
    assert!(wc > 0.5 && wc <= 1.0 + 1e-9);
    // Produced volume = injected volume (incompressible, static bed).
    assert!(
        (total - q * f.time()).abs() < 1e-9 * total,
        "{total} vs {}",
        q * f.time()
    );
}
