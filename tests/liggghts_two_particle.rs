//! Issue 3, item 5a: two-body loading, unloading and pull-off histories run in Debian's
//! LIGGGHTS through liggghts-ext must match an independent evaluation of the contact law
//! (Hertz, original JKR with snap-in at A and break at D, WCM with cementation at maximum
//! load, bond break at C and Hertz re-contact), particle-particle and particle-wall, to
//! 1e-9 of the peak force, with the same contact state at every step.
#![cfg(feature = "liggghts")]
use grit::liggghts::two_particle::{compare, Geometry, Law, PenSpot, TwoParticleCase};

fn dir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn two_particle_histories_match_the_contact_law() {
    let d = dir();
    let mut failures = Vec::new();
    for case in TwoParticleCase::standard_set() {
        // the independent law here assumes a plane; at the apex the contact normal turns as the
        // body slides (tests/liggghts_validate.rs checks the apex against the native penetrometer)
        if case.geometry == Geometry::ParticlePenetrometer(PenSpot::Apex) {
            continue;
        }
        let lig = case
            .run_liggghts(d.path())
            .unwrap_or_else(|e| panic!("{}: {e}", case.name));
        let reference = case.reference();
        let c = compare(&case.name, &lig, &reference);
        println!(
            "{:10} steps {:5}  normal {:.2e}  tangential {:.2e}  state mismatches {}",
            c.name, c.steps, c.normal_rel, c.tangential_rel, c.state_mismatches
        );
        // the history really goes through the states it is meant to (mesh walls have no state
        // look-up: there the reference's states stand, tied to LIGGGHTS by the forces)
        let st = if lig.state.iter().all(|&s| s < 0) {
            &reference.state
        } else {
            &lig.state
        };
        let has = |s: i32| st.contains(&s);
        match case.law {
            Law::Hertz => assert!(
                has(3) && !has(1) && !has(2),
                "{}: states {:?}",
                case.name,
                states(st)
            ),
            Law::Jkr => assert!(
                has(1) && !has(2) && !has(3),
                "{}: states {:?}",
                case.name,
                states(st)
            ),
            Law::Wcm => assert!(
                has(1) && has(2) && has(3),
                "{}: states {:?}",
                case.name,
                states(st)
            ),
        }
        // JKR breaks at D, a bond at C: the first open step after contact lies just past it
        let (delta_d, delta_c) = case.delta_d_c();
        let step = case.speed * case.dt;
        for k in 1..st.len() {
            let (before, after) = (st[k - 1], st[k]);
            if after == 0 && (before == 1 || before == 2) {
                let brk = if before == 1 { delta_d } else { delta_c };
                assert!(
                    lig.delta[k] < brk
                        && lig.delta[k - 1] >= brk
                        && brk - lig.delta[k] <= 1.01 * step,
                    "{}: state {before} broke at delta {:e} (before {:e}), expected {:e}",
                    case.name,
                    lig.delta[k],
                    lig.delta[k - 1],
                    brk
                );
            }
            // snap-in at A: the first JKR step is in tension, F = -(8/9) 1.5 pi w R* plus the
            // damping of the approach (about 13 % of it here)
            if before == 0 && after == 1 {
                let f_a = -8.0 / 9.0
                    * 1.5
                    * std::f64::consts::PI
                    * case.material.surface_energy
                    * case.r_eff();
                let f = lig.f_normal[k];
                assert!(
                    f < 0.0 && (f - f_a).abs() < 0.2 * f_a.abs(),
                    "{}: snap-in {f} vs {f_a}",
                    case.name
                );
            }
        }
        if !c.passes(1e-9) {
            failures.push(format!("{c:?}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

fn states(s: &[i32]) -> Vec<i32> {
    let mut v: Vec<i32> = Vec::new();
    for &x in s {
        if v.last() != Some(&x) {
            v.push(x);
        }
    }
    v
}
