//! The sleeping set of the native DEM (src/dem/sleep.rs) against the same runs without it.
//!
//! Scene: two layers of equal Hertz spheres (4 x 4 touching on the floor of a box, 3 x 3 in
//! the hollows above) settle under gravity and fall asleep; a projectile sphere falling onto
//! the centre of the top layer then hits it. A sleeper's awake counterpart moves slower than
//! v_s while it sleeps, so up to the impact the two runs differ in position by less than
//! v_s t (t the time slept); the impact is a smooth map of that offset over the few contact
//! times it lasts, so the bound checked at the end is v_s times the whole run time.
use grit::case::Case;
use grit::dem::NativeDem;
use grit::setup::native_from_case;

/// FNV-1a over the bits of x, v and ω of every particle in id order.
fn state_hash(dem: &NativeDem) -> u64 {
    let p = &dem.particles;
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&i| p.id[i]);
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for i in order {
        for c in p.x[i].iter().chain(&p.v[i]).chain(&p.omega[i]) {
            for b in c.to_bits().to_le_bytes() {
                h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

/// With sleeping off (the default), the kernel is the one before the sleeping set: this
/// scene (the mini perforation sample, JKR contacts, squeezed by its top wall at 2 m/s for
/// 300 steps, one thread) hashed by this same code on commit 791899b gave this value.
#[test]
fn sleep_off_is_bit_identical_to_the_kernel_before_it() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let h = pool.install(|| {
        let case = Case::from_toml(grit::case::MINI_PERFORATION, "embedded").unwrap();
        let (mut dem, _, _) = native_from_case(&case).unwrap();
        assert!(dem.sleep.params.is_none());
        dem.walls.top.as_mut().unwrap().v = -2.0;
        dem.advance(300).unwrap();
        state_hash(&dem)
    });
    assert_eq!(h, 0x01ef_77fb_04f3_6b78);
}

const R: f64 = 1e-4;
const V_S: f64 = 1e-5;
/// Steps to settle and fall asleep (about 8000); the projectile lands after them, at
/// about step 18000.
const SETTLE: u64 = 14_000;
const AFTER: u64 = 16_000;

/// The scene with an n x n floor layer, (n - 1) x (n - 1) above it and the projectile (the
/// last particle, id n² + (n - 1)²) over the middle of the top layer.
fn scene(sleep: bool, n: usize) -> Case {
    let mut list = Vec::new();
    let mut add = |x: f64, y: f64, z: f64, vz: f64| {
        list.push(format!(
            "{{ position = [{x:e}, {y:e}, {z:e}], radius = {R:e}, velocity = [0.0, 0.0, {vz:e}] }}"
        ))
    };
    for i in 0..n {
        for j in 0..n {
            add(2.0 * R * i as f64, 2.0 * R * j as f64, R, 0.0);
        }
    }
    // Touching the four below: height R + sqrt(2) R.
    let z1 = R + 2f64.sqrt() * R;
    for i in 0..n - 1 {
        for j in 0..n - 1 {
            add(R + 2.0 * R * i as f64, R + 2.0 * R * j as f64, z1, 0.0);
        }
    }
    // The projectile above the centre top sphere, falling at 0.02 m/s: it touches down
    // after the packing has settled.
    let v0 = 0.02;
    let gap = v0 * 20_000.0 * 1.2e-8;
    let c = R + 2.0 * R * ((n - 1) / 2) as f64;
    add(c, c, z1 + 2.0 * R + gap, -v0);
    let text = format!(
        "[case]\nname = \"sleep\"\n[material]\nyoungs_modulus = 7e10\npoisson_ratio = 0.3\ndensity = 2500.0\nrestitution = 0.5\nfriction = 0.3\nsurface_energy = 0.0\n\
         [particles]\nlist = [\n{}\n]\n[container]\nkind = \"box\"\nmin = [{:e}, {:e}, 0.0]\nmax = [{:e}, {:e}, {:e}]\n\
         [dem]\ndt = 1.2e-8\n{}[[stages]]\nkind = \"run\"\nsteps = 1\n",
        list.join(",\n"),
        -R,
        -R,
        (2 * n - 1) as f64 * R,
        (2 * n - 1) as f64 * R,
        20.0 * R,
        if sleep {
            format!("sleep = true\nsleep_speed = {V_S:e}\nsleep_steps = 200\n")
        } else {
            String::new()
        }
    );
    Case::from_toml(&text, "tests/sleep.rs").unwrap()
}

/// Particle positions by id.
fn by_id(dem: &NativeDem) -> Vec<[f64; 3]> {
    let p = &dem.particles;
    let mut v: Vec<(u64, [f64; 3])> = p.id.iter().copied().zip(p.x.iter().copied()).collect();
    v.sort_by_key(|e| e.0);
    v.into_iter().map(|e| e.1).collect()
}

fn run(sleep: bool, threads: usize, n: usize) -> (NativeDem, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let (mut dem, _, _) = native_from_case(&scene(sleep, n)).unwrap();
        dem.advance(SETTLE).unwrap();
        let asleep_before = dem.sleep.n_asleep();
        dem.advance(AFTER).unwrap();
        (dem, asleep_before)
    })
}

#[test]
fn resting_packing_sleeps_and_a_projectile_wakes_it_within_the_bound() {
    let (reference, _) = run(false, 1, 4);
    let (slept, asleep_before) = run(true, 1, 4);
    // The packing (25 spheres; not the projectile) was asleep before the impact...
    assert!(asleep_before >= 20, "{asleep_before} of 25 asleep");
    let s = slept.sleep.stats;
    assert!(s.pairs_skipped > 0 && s.asleep_steps > 0);
    // ...and the impact woke the spheres it reached.
    assert!(s.woken >= 1, "{s:?}");
    let t = (SETTLE + AFTER) as f64 * slept.dt;
    let bound = V_S * t;
    let (a, b) = (by_id(&reference), by_id(&slept));
    let mut worst = 0.0f64;
    for (p, q) in a.iter().zip(&b) {
        let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        worst = worst.max(d);
    }
    // The projectile moved by far more than the bound: the comparison is not vacuous.
    let moved = (a[16 + 9][2] - (R + 2f64.sqrt() * R + 2.0 * R)).abs();
    assert!(moved > 10.0 * bound, "moved {moved:e}, bound {bound:e}");
    assert!(
        worst <= bound,
        "largest position difference {worst:e} > v_s t = {bound:e}"
    );
}

/// The scene at n = 33 (2113 spheres: enough for the gather, 1024 particles a piece, and the
/// pair loop, 2048 pairs a piece, to be split between threads): it falls asleep, the
/// projectile wakes part of it, and 1 and 2 threads agree bit for bit.
#[test]
fn sleeping_is_bit_identical_for_one_and_two_threads() {
    let ((a, asleep), (b, _)) = (run(true, 1, 33), run(true, 2, 33));
    assert!(
        asleep > 1000 && a.sleep.stats.woken > 0,
        "{:?}",
        a.sleep.stats
    );
    assert_eq!(state_hash(&a), state_hash(&b));
    assert_eq!(a.sleep.stats, b.sleep.stats);
}

/// A checkpoint (the DEM state through bincode, as `grit run --resume` and the snapshots
/// store it) taken while the packing sleeps continues bit-identically to the run it was
/// taken from: the sleep flags, rest records and frozen pair forces are part of the state.
#[test]
fn sleeping_state_survives_a_checkpoint_bit_identically() {
    let (mut a, _, _) = native_from_case(&scene(true, 4)).unwrap();
    a.advance(SETTLE).unwrap();
    assert!(a.sleep.n_asleep() >= 20);
    let bytes = bincode::serialize(&a).unwrap();
    let mut b: NativeDem = bincode::deserialize(&bytes).unwrap();
    a.advance(AFTER).unwrap();
    b.advance(AFTER).unwrap();
    assert_eq!(state_hash(&a), state_hash(&b));
    assert_eq!(a.sleep.stats, b.sleep.stats);
}
