//! The drag evaluated at every DEM step (`fluid.drag_per_dem_step`, CFDEM's implForceDEM):
//! a free grain in a uniform fluid velocity U with the drag F = β (U - v) relaxes as
//! v(t) = U (1 - exp(-t / τ)), τ = m / β (analytic). The kernel's velocity-Verlet with the
//! drag at the half-step velocity gives it to O(dt / τ).
use grit::setup::native_from_case;
use grit::validate::dem::two_body_case;

#[test]
fn a_free_grain_relaxes_to_the_fluid_velocity_as_the_analytic_exponential() {
    let case = two_body_case(1e-4, Some(1e-4), 0.0, 0.5, 0.0, 0.1, false);
    let (mut dem, _, _) = native_from_case(&case).unwrap();
    dem.gravity = [0.0; 3];
    // the two grains far apart (no contact), at rest
    dem.particles.x[1][0] += 1e-2;
    for v in dem.particles.v.iter_mut() {
        *v = [0.0; 3];
    }
    let dt = dem.dt;
    let m = dem.particles.m[0];
    let tau = 1000.0 * dt;
    let beta = m / tau;
    let u = [0.3, -0.1, 0.2];
    dem.set_grain_drag(&[beta, 0.0], &[u, [0.0; 3]]).unwrap();
    dem.advance(0).unwrap();
    let mut worst: f64 = 0.0;
    for k in 1..=3000 {
        dem.advance_one();
        let t = k as f64 * dt;
        for (&uc, &vc) in u.iter().zip(&dem.particles.v[0]) {
            let exact = uc * (1.0 - (-t / tau).exp());
            worst = worst.max((vc - exact).abs() / uc.abs());
        }
    }
    // O(dt / τ) = 1e-3 of U; measured 1.8e-4
    assert!(worst < 1e-3, "largest error {worst:e} of U");
    // the other grain has β = 0: untouched
    assert_eq!(dem.particles.v[1], [0.0; 3]);
    // no drag: the grain keeps its velocity
    dem.set_grain_drag(&[], &[]).unwrap();
    let v0 = dem.particles.v[0];
    dem.advance(10).unwrap();
    assert_eq!(dem.particles.v[0], v0);
    // a wrong length is an error in words
    let e = dem.set_grain_drag(&[beta], &[u]).unwrap_err().to_string();
    assert!(e.contains("of 2 particles"), "{e}");
}
