//! No particle leaves through a wall: a grain fired at the cylinder side, the bottom and the
//! top wall bounces back inside (momentum reversed, speed below the impact speed with damping);
//! a grain in the path of the moving penetrometer is pushed aside, never inside it.
use grit::case::Case;
use grit::dem::walls::Penetrometer;
use grit::setup::native_from_case;

fn one_grain(position: [f64; 3], velocity: [f64; 3]) -> Case {
    let text = format!(
        "[case]\nname = \"wall\"\n[material]\nyoungs_modulus = 7e10\npoisson_ratio = 0.3\ndensity = 2500.0\nrestitution = 0.5\nfriction = 0.3\n\
         [particles]\nlist = [ {{ position = {position:?}, radius = 1e-4, velocity = {velocity:?} }} ]\n\
         [container]\nkind = \"cylinder\"\ndiameter = 2e-3\nheight = 2e-3\n[dem]\ngravity = [0.0, 0.0, 0.0]\n[[stages]]\nkind = \"run\"\nsteps = 1\n"
    );
    Case::from_toml(&text, "walls test").unwrap()
}

#[test]
fn grains_bounce_off_side_bottom_and_top() {
    for (x, v) in [
        ([0.8e-3, 0.0, 1e-3], [5.0, 0.0, 0.0]),
        ([0.0, 0.0, 0.3e-3], [0.0, 0.0, -5.0]),
        ([0.0, 0.0, 1.7e-3], [0.0, 0.0, 5.0]),
        ([0.5e-3, 0.5e-3, 1e-3], [3.0, 3.0, 0.0]),
    ] {
        let (mut dem, _, _) = native_from_case(&one_grain(x, v)).unwrap();
        dem.compute_forces();
        for _ in 0..20000 {
            dem.advance_one();
            assert!(
                !dem.walls.outside(dem.particles.x[0]),
                "grain left at {:?}",
                dem.particles.x[0]
            );
        }
        let u = dem.particles.v[0];
        let speed_in = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let along = (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / speed_in;
        assert!(along < 0.0, "grain at {x:?} did not bounce back: v = {u:?}");
        assert!(
            along.abs() < speed_in,
            "damped bounce is slower than the impact"
        );
    }
}

#[test]
fn penetrometer_pushes_a_grain_aside() {
    let (mut dem, _, _) = native_from_case(&one_grain([0.3e-3, 0.1e-3, 0.5e-3], [0.0; 3])).unwrap();
    let pen = Penetrometer {
        inradius: 0.25e-3,
        tip_length: 0.357e-3,
        apex_z: 1.0e-3,
        v: -12.0,
    };
    dem.walls.penetrometer = Some(pen);
    dem.compute_forces();
    let mut deepest = f64::INFINITY;
    for _ in 0..8000 {
        dem.advance_one();
        let p = dem.walls.penetrometer.as_ref().unwrap();
        let (d, _) = p.signed_distance(dem.particles.x[0]);
        deepest = deepest.min(d);
        assert!(
            d > 0.0,
            "grain centre inside the penetrometer (signed distance {d})"
        );
    }
    let x = dem.particles.x[0];
    let rho = (x[0] * x[0] + x[1] * x[1]).sqrt();
    assert!(
        rho > 0.25e-3 + 0.9e-4,
        "grain not pushed out of the penetrometer's path: rho = {rho}"
    );
    assert!(
        deepest < 1e-4,
        "the grain never touched the penetrometer (closest {deepest})"
    );
}
