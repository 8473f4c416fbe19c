//! PISO basics. References: the exact plug-flow solution of a slip-walled duct (continuity
//! fixes U = U_in everywhere after one step), Darcy's law in a uniform porous duct, and the
//! definition of the Courant number (Eq. 6.3).
#![allow(clippy::needless_range_loop)] // written to mirror the mesh/equation layout
use grit::fluid::*;
use grit::mesh::*;

fn duct(u_in: f64, eps: f64, ksl: f64) -> (NativeFluid, CouplingFields) {
    let mesh = box_mesh([0.0; 3], [6e-3, 1e-3, 1e-3], [12, 2, 2]).unwrap();
    let bcs = mesh
        .patches
        .iter()
        .map(|p| match p.name.as_str() {
            "xmin" => FluidBc::Inlet(vec![[u_in, 0.0, 0.0]; p.size]),
            "xmax" => FluidBc::Outlet(0.0),
            _ => FluidBc::Slip,
        })
        .collect();
    let nc = mesh.n_cells();
    let f = NativeFluid::new(
        mesh,
        FluidProps::WATER,
        bcs,
        PisoControls {
            dt: 1e-4,
            n_non_orth: 0,
            gravity: [0.0; 3],
            ..Default::default()
        },
    )
    .unwrap();
    (f, CouplingFields::uniform(nc, eps, ksl))
}

#[test]
fn plug_flow_after_one_step_and_courant_eq_6_3() {
    let (mut f, cf) = duct(1e-3, 1.0, 0.0);
    let rep = f.step(&cf).unwrap();
    // Continuity gives the exact flux after one step; cell velocities follow within steps.
    let m = f.mesh().clone();
    for fc in 0..m.n_internal_faces() {
        let sx = m.face_areas[fc][0];
        assert!(
            (f.phi()[fc] - 1e-3 * sx).abs() < 1e-9 * 1e-3 * m.mag_sf[fc],
            "face {fc}"
        );
    }
    // Cell velocities are reconstructed from the face fluxes (U = reconstruct(φ)/ε), so they
    // carry the exact flux too. (With CFDEM's U = HbyA - rAU ε ∇p the inlet-adjacent cells
    // were off by 1.2e-3 after the impulsive start.)
    for c in 0..m.n_cells() {
        let u = f.u()[c];
        let tol = 1e-9;
        assert!(
            (u[0] - 1e-3).abs() < tol * 1e-3 && u[1].abs() < 1e-9 && u[2].abs() < 1e-9,
            "cell {c}: {u:?}"
        );
    }
    // C = |U| dt / V^(1/3), cells 0.5 mm: 1e-3 * 1e-4 / 5e-4 = 2e-4.
    assert!(
        (rep.courant_max - 2e-4).abs() < 2e-3 * 2e-4,
        "{}",
        rep.courant_max
    );
    assert!((rep.courant_mean - 2e-4).abs() < 2e-3 * 2e-4);
    assert!(rep.continuity_error < 1e-9);
}

/// Uniform porous duct: model A gives ε dp/dx = -K_sl U, U = U_in (interstitial, ε uniform).
#[test]
fn uniform_porous_duct_follows_darcy() {
    let (eps, ksl, u_in) = (0.4, 2e6, 1e-4);
    let (mut f, cf) = duct(u_in, eps, ksl);
    for _ in 0..30 {
        f.step(&cf).unwrap();
    }
    let gp = f.grad_p();
    let mesh = f.mesh();
    for c in 0..mesh.n_cells() {
        let expect = -ksl * u_in / eps;
        assert!(
            (gp[c][0] - expect).abs() < 1e-6 * expect.abs(),
            "cell {c}: {} vs {expect}",
            gp[c][0]
        );
        assert!((f.u()[c][0] - u_in).abs() < 1e-9 * u_in);
    }
}

/// A fluid at rest under gravity stays at rest with the hydrostatic gradient ρ g.
#[test]
fn hydrostatic_rest_state() {
    let mesh = OGridParams {
        n_core: 4,
        n_transition: 2,
        n_outer: 3,
        n_z: 4,
        ..Default::default()
    }
    .build()
    .unwrap();
    let bcs = sample_bcs(&mesh, 0.0, 1e6).unwrap();
    let nc = mesh.n_cells();
    let mut f = NativeFluid::new(mesh, FluidProps::WATER, bcs, PisoControls::default()).unwrap();
    for _ in 0..3 {
        f.step(&CouplingFields::clear(nc)).unwrap();
    }
    for c in 0..nc {
        assert!(
            grit::vec3::norm(f.u()[c]) < 1e-12,
            "cell {c}: {:?}",
            f.u()[c]
        );
        assert!(
            (f.grad_p()[c][2] + 9810.0).abs() < 1e-6,
            "{:?}",
            f.grad_p()[c]
        );
    }
}

/// Model A's ∂ε/∂t from the solid phase's continuity (`VoidFractionRate::SolidFlux`): in a
/// closed column with one outlet on top, the mixture's volume is conserved, so through every
/// horizontal face the fluid flux is minus the solids' flux (1-ε) U_s (conservation law; the
/// solids' flux at a face is the mean of the two cells', at the outlet the top cell's).
#[test]
fn solid_flux_void_fraction_rate_conserves_mixture_volume() {
    let mesh = box_mesh([0.0; 3], [1e-3, 1e-3, 4e-3], [1, 1, 4]).unwrap();
    let bcs = mesh
        .patches
        .iter()
        .map(|p| match p.name.as_str() {
            "zmax" => FluidBc::Outlet(0.0),
            _ => FluidBc::Slip,
        })
        .collect();
    let mut f = NativeFluid::new(
        mesh,
        FluidProps::WATER,
        bcs,
        PisoControls {
            dt: 1e-6,
            n_non_orth: 0,
            gravity: [0.0; 3],
            ..Default::default()
        },
    )
    .unwrap();
    let mut cf = CouplingFields::uniform(4, 1.0, 0.0);
    // Cells bottom to top (box_mesh orders z last): grains rising at 1 cm/s, except cell 2.
    let eps = [0.6, 0.6, 1.0, 0.6];
    let u_s = [0.01, 0.01, 0.0, 0.01];
    for c in 0..4 {
        let k = (f.mesh().cell_centres[c][2] / 1e-3) as usize;
        cf.eps[c] = eps[k];
        cf.u_p_avg[c] = [0.0, 0.0, u_s[k]];
    }
    let rep = f.step(&cf).unwrap();
    // (1-ε) U_s at z = 1, 2, 3 and the outlet z = 4 mm [m/s].
    let solid = [0.004, 0.002, 0.002, 0.004];
    let m = f.mesh();
    let mut checked = 0;
    for face in 0..m.n_faces() {
        let s = m.face_areas[face];
        let z = m.face_centres[face][2];
        if s[2].abs() < 1e-12 || z < 0.5e-3 {
            continue;
        }
        let k = (z / 1e-3).round() as usize - 1;
        let expect = -solid[k] * s[2];
        assert!(
            (f.phi()[face] - expect).abs() < 1e-6 * solid[k] * s[2].abs(),
            "face at z = {z:e}: fluid flux {:e}, expected {expect:e}",
            f.phi()[face]
        );
        checked += 1;
    }
    assert_eq!(checked, 4);
    assert!(rep.continuity_error < 1e-9, "{}", rep.continuity_error);
}
