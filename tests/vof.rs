//! Native two-phase (VOF) solver: conservation, bounds, and against the one-phase PISO (a
//! second solver) where both phases are the same fluid.
use grit::fluid::p_eqn::Coupling;
use grit::fluid::vof::{NativeVof, VofSolver};
use grit::fluid::vof_cases::{dam_break, dam_break_front, inlet_duct};
use grit::fluid::vof_setup::VofBackend;
use grit::fluid::{CouplingFields, FluidBackend, FluidProps, NativeFluid};
use grit::validate::vof::{run_native, VofValidationSize};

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

/// The two-phase solver with water as both phases (α from 0 to 1 along the channel) solves
/// the one-phase equations; the one-phase PISO (src/fluid/piso.rs, its own momentum
/// assembly) is the independent reference. Through a porous bed (ε = 0.5, K_sl = 1e6
/// kg/(m³ s)) from an inlet to an outlet, 100 steps of 1 µs. Both run the same pressure
/// corrector (src/fluid/p_eqn.rs); the two-phase solver is set to the one-phase coupling
/// (Coupling::MODEL_A), since with its own (interFoam's) the inlet cells' velocity alternates
/// as interFoam's does (0.0078, 0.0116, 0.0092, 0.0103 m/s: `grit validate vof`'s inlet duct).
/// Measured: |ΔU| 6.6e-11 of 1.05e-2 m/s, |Δp| 9.4e-8 of 42 Pa (the solvers' tolerance);
/// without the dev2(∇Uᵀ) term in one of them, 2.5e-8 and 1.4e-4.
#[test]
fn two_phase_solver_with_one_fluid_is_the_one_phase_piso() {
    let mut setup = inlet_duct().unwrap();
    let ctl = setup.ctl;
    setup.ctl.pressure_coupling = Some(Coupling::MODEL_A);
    let mut a = VofSolver::new(&setup).unwrap();
    let mut b = NativeFluid::new(
        setup.mesh.clone(),
        FluidProps::WATER,
        setup.bcs.clone(),
        ctl,
    )
    .unwrap();
    let cf = CouplingFields::uniform(setup.mesh.n_cells(), 0.5, 1e6);
    for _ in 0..100 {
        a.step(&cf).unwrap();
        b.step(&cf).unwrap();
    }
    let scale = b.u().iter().map(|u| u[0].abs()).fold(0.0, f64::max);
    let du = a
        .u()
        .iter()
        .zip(b.u())
        .flat_map(|(x, y)| (0..3).map(move |k| (x[k] - y[k]).abs()))
        .fold(0.0, f64::max);
    let p_scale = b.p().iter().map(|p| p.abs()).fold(0.0, f64::max).max(1.0);
    let dp = a
        .p()
        .iter()
        .zip(b.p())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    eprintln!("|dU| {du:.3e} of {scale:.3e} m/s, |dp| {dp:.3e} of {p_scale:.3e} Pa");
    assert!(scale > 1e-3, "the flow runs: {scale}");
    assert!(du < 1e-8 * scale, "U: {du:.3e} of {scale:.3e}");
    assert!(dp < 1e-8 * p_scale, "p: {dp:.3e} of {p_scale:.3e}");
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
