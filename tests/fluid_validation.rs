//! DESIGN.md §4 fluid targets, issue 4 item 6 (a)-(c). Each test runs the library check that
//! `grit validate fluid` prints and asserts on the measured numbers.
use grit::validate::fluid::*;

/// (a) Fixed bed in a duct. Compared against a conservation law: at steady state the summed
/// drag + pressure-gradient force on the frozen particles equals Δp·A plus the (tiny) net
/// momentum flux through inlet and outlet, up to the viscous stress on the velocity steps at
/// the bed's ends (the cell velocities come from the face fluxes, fluid::eps_step); the bed
/// Δp is 0.85-1.05 × Ergun (DESIGN §4 expects ~0.9-1.0 for Di Felice at ε ≈ 0.4, Re_p
/// 0.1-1.5).
#[test]
fn fixed_bed_momentum_balance_and_ergun() {
    let r = fixed_bed(&FixedBedSetup::default()).unwrap();
    let rel = (r.particle_force - (r.dp_area + r.boundary_momentum)).abs() / r.dp_area;
    assert!(
        rel < 2.0 * r.step_stress,
        "momentum balance off by {rel:e} (step stress {:e})",
        r.step_stress
    );
    assert!(
        r.boundary_momentum.abs() < 1e-5 * r.dp_area,
        "boundary momentum flux should be a small correction"
    );
    assert!(
        (0.85..=1.05).contains(&r.ergun_ratio),
        "Ergun ratio {}",
        r.ergun_ratio
    );
    assert!((r.eps_bed - 0.4).abs() < 0.01);
}

/// (a) The same bed's void-fraction steps (clear fluid on both sides, 12 layers), against the
/// model-A balance computed without the solver (n_p Di Felice drags at U_s/ε per bed cell):
/// the pressure drop within 1 %, every cell carrying the superficial velocity U_s (ε U in the
/// bed, U in the clear fluid) within 1 %. Linear interpolation across the steps gave 8.1 %
/// low, 0.51 in the first bed layer and -0.25 to 2.83 U_s in the clear cells.
#[test]
fn fixed_bed_void_fraction_steps_keep_the_model_a_balance() {
    let r = fixed_bed(&FixedBedSetup::default()).unwrap();
    let j = &r.jump;
    assert!(
        (j.dp / j.dp_balance - 1.0).abs() < 1e-2,
        "{} vs {}",
        j.dp,
        j.dp_balance
    );
    assert!(j.bed_velocity_error < 1e-2, "{:?}", j.layers);
    assert!(j.clear_velocity_error < 1e-2, "{:?}", j.layers);
    assert_eq!(j.layers.len(), 24);
}

/// (b) Radial flow through a fixed annular bed (hollow O-grid of the perforated sample).
/// Compared against the analytic logarithmic Darcy profile p - p_out = (K U_in R/ε) ln(r/r_i):
/// max deviation below 1 % of the total drop.
#[test]
fn radial_darcy_matches_log_profile() {
    let r = radial_darcy(&RadialDarcySetup::default()).unwrap();
    assert!(
        r.max_rel_error < 0.01,
        "max deviation {:.3} %",
        100.0 * r.max_rel_error
    );
    assert!(r.profile.len() > 10);
    // The profile increases with radius (cells at equal radius agree to 1e-6 of the drop).
    let dp = r.profile.last().unwrap().2;
    assert!(r.profile.windows(2).all(|w| w[1].1 >= w[0].1 - 1e-6 * dp));
}

/// (c) One particle settling in water, heavy oil and light oil (Table 6-2). Compared against
/// an independent implementation: the ODE terminal velocity (coupling exchange forces, RK4)
/// matches the bisection root of the force balance within 1 %; at Re < 0.01 within 5 % of
/// Stokes (Eq. 6.4; Di Felice tends to 24/23.04 × Stokes).
#[test]
fn settling_terminal_velocity_in_thesis_fluids() {
    let checks = settling_all().unwrap();
    assert_eq!(checks.iter().filter(|c| c.pass.is_some()).count(), 9 + 3);
    for c in &checks {
        assert!(
            c.pass != Some(false),
            "{} failed: measured {} reference {}",
            c.name,
            c.measured,
            c.reference
        );
    }
    let s = settling(grit::fluid::FluidProps::HEAVY_OIL, 0.227e-3, 2500.0).unwrap();
    assert!(s.re < 1e-3);
    assert!(
        (s.v_ode / s.v_stokes - 24.0 / 23.04).abs() < 0.01,
        "ratio {}",
        s.v_ode / s.v_stokes
    );
}
