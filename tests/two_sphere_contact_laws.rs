//! Two-body normal force against overlap, loading and unloading, through the native kernel's
//! force pass (particles placed, `compute_forces` called), against the analytic curves:
//! Hertz (thesis Eq. 3.8) and JKR in Maugis's dimensionless closed form in the contact radius
//! (`validate::dem::maugis`, written apart from the kernel's src/dem/contact/jkr.rs), for
//! equal and unequal radii, sphere-sphere and sphere-wall. Relative error < 1e-6.
use grit::dem::contact::jkr;
use grit::setup::native_from_case;
use grit::validate::dem::{analytic_path, curve_error, two_body_case, Law, NU, W, Y};
use std::f64::consts::PI;

const EQUAL: f64 = 125e-6;
const SMALL: f64 = 75e-6;
const LARGE: f64 = 177.5e-6;

fn all(law: Law) {
    for (r1, r2) in [
        (EQUAL, Some(EQUAL)),
        (SMALL, Some(LARGE)),
        (EQUAL, None),
        (SMALL, None),
    ] {
        let e = curve_error(law, r1, r2);
        assert!(e < 1e-6, "{law:?} r1={r1} r2={r2:?}: max error {e}");
    }
}

#[test]
fn hertz_loading_unloading_matches_eq_3_8() {
    all(Law::Hertz);
}

#[test]
fn jkr_snap_in_at_a_loading_unloading_break_at_d() {
    all(Law::Jkr);
}

#[test]
fn wcm_bond_follows_jkr_breaks_at_c_then_hertz() {
    all(Law::Wcm);
}

/// The path itself holds the points the issue names: snap-in force -(8/9) 1.5 pi w R* at
/// delta = 0, a break just past D (JKR) or C (WCM). Check they are there, so the curve checks
/// above cannot pass on a path that skips them.
#[test]
fn paths_contain_snap_in_and_break_points() {
    let r = EQUAL / 2.0;
    let e = Y / (2.0 * (1.0 - NU * NU));
    let fa = -8.0 / 9.0 * 1.5 * PI * W * r;
    let dd = jkr::overlap(jkr::a_d(r, e, W), r, e, W);
    let dc = jkr::overlap(jkr::a_c(r, e, W), r, e, W);
    let jkr_path = analytic_path(Law::Jkr, r);
    assert!(jkr_path.iter().any(|p| p.delta == 0.0 && p.expected == fa));
    assert!(jkr_path
        .iter()
        .any(|p| p.expected == 0.0 && p.delta < dd && p.delta > dd * (1.0 + 1e-5)));
    let wcm = analytic_path(Law::Wcm, r);
    assert!(wcm
        .iter()
        .any(|p| p.expected == 0.0 && p.delta < dc && p.delta > dc * (1.0 + 1e-5)));
    // delta_C = -a_C^2 / (3 R*) and F_C = -1.5 pi w R* (Johnson 1971).
    let ac = jkr::a_c(r, e, W);
    assert!((dc + ac * ac / (3.0 * r)).abs() < 1e-12 * dc.abs());
    assert!((jkr::force(ac, r, e, W) + 1.5 * PI * W * r).abs() < 1e-12 * r * W);
}

/// A broken bond never re-forms: after breaking at C the pair sits above C (still in
/// "tension" range) with no force, and touching again gives the Hertz force, not JKR.
#[test]
fn broken_bond_never_reforms() {
    let case = two_body_case(EQUAL, Some(EQUAL), W, 1.0, 0.0, 0.1, true);
    let (mut dem, _, _) = native_from_case(&case).unwrap();
    let r_eff = EQUAL / 2.0;
    let e = Y / (2.0 * (1.0 - NU * NU));
    let dc = jkr::overlap(jkr::a_c(r_eff, e, W), r_eff, e, W);
    let force_at = |dem: &mut grit::dem::NativeDem, delta: f64| {
        let p = &mut dem.particles;
        let i1 = p.id.iter().position(|&q| q == 1).unwrap();
        let i0 = p.id.iter().position(|&q| q == 0).unwrap();
        p.x[i0] = [0.0; 3];
        p.x[i1] = [2.0 * EQUAL - delta, 0.0, 0.0];
        dem.compute_forces();
        let i1 = dem.particles.id.iter().position(|&q| q == 1).unwrap();
        dem.particles.f[i1][0]
    };
    force_at(&mut dem, 1e-8);
    dem.cement().unwrap();
    assert_eq!(dem.counts().n_b.iter().sum::<u32>(), 2);
    assert!(
        force_at(&mut dem, dc * 0.99) < 0.0,
        "bond holds just above C"
    );
    assert_eq!(force_at(&mut dem, dc * 1.01), 0.0, "bond breaks past C");
    assert_eq!(force_at(&mut dem, dc * 0.5), 0.0, "no re-forming above C");
    assert_eq!(dem.counts().n_b.iter().sum::<u32>(), 0);
    let d = 1e-7;
    let f = force_at(&mut dem, d);
    let hertz = 4.0 / 3.0 * e * r_eff.sqrt() * d.powf(1.5);
    assert!(((f - hertz) / hertz).abs() < 1e-9, "{f} vs Hertz {hertz}");
    assert_eq!(dem.counts().n_c.iter().sum::<u32>(), 2);
}
