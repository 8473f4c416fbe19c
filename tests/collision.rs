//! Binary collisions: an undamped Hertz collision conserves kinetic energy (conservation law);
//! a damped one gives the requested coefficient of restitution within 1 %.
use grit::validate::dem::collision;

#[test]
fn undamped_hertz_collision_conserves_energy() {
    let (e, ke) = collision(1.0, 125e-6, Some(125e-6), 0.01);
    assert!((ke - 1.0).abs() < 1e-6, "KE ratio {ke}");
    assert!((e - 1.0).abs() < 1e-6, "restitution {e}");
}

#[test]
fn damped_collision_gives_requested_restitution() {
    for target in [0.9, 0.7, 0.5, 0.3] {
        for r2 in [Some(177.5e-6), None] {
            let (e, _) = collision(target, 75e-6, r2, 0.05);
            assert!(
                (e / target - 1.0).abs() < 0.01,
                "e = {target}, r2 = {r2:?}: measured {e}"
            );
        }
    }
}
