//! `grit validate dem`: the native contact laws against their analytic curves (Hertz Eq. 3.8,
//! JKR in Maugis's closed form, WCM break at C), energy conservation and restitution of a binary
//! collision, and determinism across thread counts.
use super::Report;
use crate::case::Case;
use crate::dem::NativeDem;
use crate::setup::native_from_case;
use std::f64::consts::PI;

pub const Y: f64 = 7e10;
pub const NU: f64 = 0.3;
pub const W: f64 = 40.0;

/// A two-body verification case: particle 0 at the origin and, for a pair, particle 1 on the
/// +x axis; for a wall, particle 0 above the bottom wall of a box.
pub fn two_body_case(
    r1: f64,
    r2: Option<f64>,
    w: f64,
    restitution: f64,
    v: f64,
    dt_fraction: f64,
    fixed: bool,
) -> Case {
    let (container, list) = match r2 {
        Some(r2) => (
            "kind = \"none\"".to_string(),
            format!(
                "{{ position = [0.0, 0.0, 0.0], radius = {r1:e}, velocity = [{v:e}, 0.0, 0.0], fixed = {fixed} }},\n\
                 {{ position = [{:e}, 0.0, 0.0], radius = {r2:e}, velocity = [{:e}, 0.0, 0.0], fixed = {fixed} }}",
                r1 + r2 + 0.05 * r1.min(r2),
                -v
            ),
        ),
        None => (
            format!("kind = \"box\"\nmin = [{:e}, {:e}, 0.0]\nmax = [{:e}, {:e}, {:e}]", -20.0 * r1, -20.0 * r1, 20.0 * r1, 20.0 * r1, 40.0 * r1),
            format!("{{ position = [0.0, 0.0, {:e}], radius = {r1:e}, velocity = [0.0, 0.0, {:e}], fixed = {fixed} }}", 1.05 * r1, -v),
        ),
    };
    let text = format!(
        "[case]\nname = \"two-body\"\n[material]\nyoungs_modulus = {Y:e}\npoisson_ratio = {NU}\ndensity = 2500.0\nrestitution = {restitution}\nfriction = 0.3\nsurface_energy = {w:e}\n\
         [particles]\nlist = [\n{list}\n]\n[container]\n{container}\n[dem]\ndt_fraction = {dt_fraction}\ngravity = [0.0, 0.0, 0.0]\nwall_adhesion = true\n[[stages]]\nkind = \"run\"\nsteps = 1\n"
    );
    Case::from_toml(&text, "validate::two_body_case").expect("valid verification case")
}

/// Overlap of the two bodies and the normal force on body 1 (pair) or from the wall (wall),
/// positive = repulsive, after placing them at overlap `delta`.
fn place_and_measure(dem: &mut NativeDem, pair: bool, delta: f64) -> f64 {
    let p = &mut dem.particles;
    let i0 = p.id.iter().position(|&q| q == 0).expect("particle 0");
    if pair {
        let i1 = p.id.iter().position(|&q| q == 1).expect("particle 1");
        p.x[i0] = [0.0; 3];
        p.x[i1] = [p.r[i0] + p.r[i1] - delta, 0.0, 0.0];
        dem.compute_forces();
        let i1 = dem
            .particles
            .id
            .iter()
            .position(|&q| q == 1)
            .expect("particle 1");
        dem.particles.f[i1][0]
    } else {
        p.x[i0] = [0.0, 0.0, p.r[i0] - delta];
        dem.compute_forces();
        let i0 = dem
            .particles
            .id
            .iter()
            .position(|&q| q == 0)
            .expect("particle 0");
        dem.particles.f[i0][2]
    }
}

/// JKR in Maugis's dimensionless variables (Maugis 2000, "Contact, Adhesion and Rupture of
/// Elastic Solids", Ch. 5), written here apart from the kernel's src/dem/contact/jkr.rs: with
/// K = 4 Y*/3, a = Ā (π w R*²/K)^(1/3), δ = Δ̄ a*²/R*, F = P̄ π w R*,
///   P̄ = Ā³ - √(6 Ā³),   Δ̄ = Ā² - (2/3) √(6 Ā).
/// Point C (largest tension, dP̄/dĀ = 0): Ā³ = 3/2, P̄ = -3/2; point D (smallest overlap,
/// dΔ̄/dĀ = 0): Ā³ = 1/6, P̄ = -5/6; snap-in at Δ̄ = 0: Ā³ = 8/3, P̄ = -4/3.
pub mod maugis {
    use std::f64::consts::PI;

    /// Contact-radius, overlap and force scales a*, δ* = a*²/R*, P* = π w R*.
    pub struct Scales {
        pub a: f64,
        pub delta: f64,
        pub force: f64,
    }

    pub fn scales(r_eff: f64, y_eff: f64, w: f64) -> Scales {
        let k = 4.0 * y_eff / 3.0;
        let a = (PI * w * r_eff * r_eff / k).cbrt();
        Scales {
            a,
            delta: a * a / r_eff,
            force: PI * w * r_eff,
        }
    }

    /// (Δ̄, P̄) at Ā.
    pub fn point(a: f64) -> (f64, f64) {
        (
            a * a - 2.0 / 3.0 * (6.0 * a).sqrt(),
            a * a * a - (6.0 * a * a * a).sqrt(),
        )
    }

    /// Ā at points C and D and at snap-in (Δ̄ = 0).
    pub fn a_c() -> f64 {
        1.5f64.cbrt()
    }
    pub fn a_d() -> f64 {
        (1.0f64 / 6.0).cbrt()
    }
    pub fn a_snap_in() -> f64 {
        (8.0f64 / 3.0).cbrt()
    }
}

/// The contact laws a curve check can follow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    Hertz,
    Jkr,
    Wcm,
}

/// One point of a loading path: the overlap set and the force expected from the analytic law.
#[derive(Clone, Copy, Debug)]
pub struct CurvePoint {
    pub delta: f64,
    pub expected: f64,
    /// Cement before this point (WCM).
    pub cement_before: bool,
}

/// The analytic loading-unloading path of a law for effective radius `r_eff`:
/// Hertz: load to delta_max and back, then apart. JKR: approach (no force), snap-in at A,
/// load, unload along the stable branch to just above D, break just below D, approach and
/// snap in again. WCM: snap-in, load, cement, unload to just above C, break just below C, stay
/// free back above C (no re-forming), then load again as Hertz.
pub fn analytic_path(law: Law, r_eff: f64) -> Vec<CurvePoint> {
    let e = Y / (2.0 * (1.0 - NU * NU));
    let hertz = |d: f64| 4.0 / 3.0 * e * r_eff.sqrt() * d.powf(1.5);
    let sc = maugis::scales(r_eff, e, W);
    // (δ, F) at contact radius a.
    let jkr_pt = |a: f64| {
        let (d, f) = maugis::point(a / sc.a);
        (d * sc.delta, f * sc.force)
    };
    let pt = |delta, expected| CurvePoint {
        delta,
        expected,
        cement_before: false,
    };
    let d_max = 2e-3 * r_eff;
    let mut v = Vec::new();
    match law {
        Law::Hertz => {
            for k in 1..=40 {
                let d = d_max * k as f64 / 40.0;
                v.push(pt(d, hertz(d)));
            }
            for k in (1..40).rev() {
                let d = d_max * k as f64 / 40.0;
                v.push(pt(d, hertz(d)));
            }
            v.push(pt(-1e-3 * d_max, 0.0));
        }
        Law::Jkr | Law::Wcm => {
            let a0 = maugis::a_snap_in() * sc.a;
            let (ac, ad) = (maugis::a_c() * sc.a, maugis::a_d() * sc.a);
            let (dc, dd) = (jkr_pt(ac).0, jkr_pt(ad).0);
            v.push(pt(0.5 * dd, 0.0));
            // Point A: snap-in at delta = 0 with F = -(8/9) 1.5 pi w R*.
            v.push(pt(0.0, -8.0 / 9.0 * 1.5 * PI * W * r_eff));
            let a_max = 6.0 * a0;
            for k in 1..=40 {
                let (d, f) = jkr_pt(a0 + (a_max - a0) * k as f64 / 40.0);
                v.push(pt(d, f));
            }
            let a_end = if law == Law::Jkr {
                ad * (1.0 + 1e-6)
            } else {
                ac * (1.0 + 1e-6)
            };
            for k in (0..40).rev() {
                let (d, f) = jkr_pt(a_end + (a_max - a_end) * k as f64 / 40.0);
                v.push(CurvePoint {
                    delta: d,
                    expected: f,
                    cement_before: law == Law::Wcm && k == 39,
                });
            }
            if law == Law::Jkr {
                // Break just past D, no force while apart, snap in again at A.
                v.push(pt(dd - 1e-6 * dd.abs(), 0.0));
                v.push(pt(0.5 * dd, 0.0));
                v.push(pt(0.0, -8.0 / 9.0 * 1.5 * PI * W * r_eff));
            } else {
                // Break just past C, no re-forming above C, Hertz when touching again.
                v.push(pt(dc - 1e-6 * dc.abs(), 0.0));
                v.push(pt(0.5 * dc, 0.0));
                for k in 1..=10 {
                    let d = d_max * k as f64 / 10.0;
                    v.push(pt(d, hertz(d)));
                }
            }
        }
    }
    v
}

/// Largest error along the path: relative where a force is expected, |F|/F_C where none is.
pub fn curve_error(law: Law, r1: f64, r2: Option<f64>) -> f64 {
    let w = if law == Law::Hertz { 0.0 } else { W };
    let case = two_body_case(r1, r2, w, 1.0, 0.0, 0.1, true);
    let (mut dem, _, _) = native_from_case(&case).expect("verification case builds");
    let r_eff = match r2 {
        Some(r2) => r1 * r2 / (r1 + r2),
        None => r1,
    };
    let scale = 1.5 * PI * W * r_eff;
    let mut worst = 0.0f64;
    for p in analytic_path(law, r_eff) {
        if p.cement_before {
            dem.cement().expect("native cement");
        }
        let f = place_and_measure(&mut dem, r2.is_some(), p.delta);
        let err = if p.expected == 0.0 {
            f.abs() / scale
        } else {
            ((f - p.expected) / p.expected).abs()
        };
        worst = worst.max(err);
    }
    worst
}

/// Binary head-on collision of two free particles (or one on the wall): coefficient of
/// restitution measured as separation speed over approach speed, and the kinetic energy ratio.
pub fn collision(restitution: f64, r1: f64, r2: Option<f64>, dt_fraction: f64) -> (f64, f64) {
    let v0 = 0.5;
    let case = two_body_case(r1, r2, 0.0, restitution, v0, dt_fraction, false);
    let (mut dem, _, _) = native_from_case(&case).expect("verification case builds");
    let ke0 = dem.kinetic_energy();
    let rel = |d: &NativeDem| {
        let p = &d.particles;
        match r2 {
            Some(_) => {
                let i0 = p.id.iter().position(|&q| q == 0).unwrap();
                let i1 = p.id.iter().position(|&q| q == 1).unwrap();
                p.v[i0][0] - p.v[i1][0]
            }
            None => -p.v[0][2],
        }
    };
    let v_app = rel(&dem);
    dem.advance(0).unwrap();
    let mut touched = false;
    for _ in 0..2_000_000 {
        dem.advance_one();
        let in_contact = dem.particles.f.iter().any(|f| f.iter().any(|c| *c != 0.0));
        touched |= in_contact;
        if touched && !in_contact {
            break;
        }
    }
    (-rel(&dem) / v_app, dem.kinetic_energy() / ke0)
}

/// Bit-identical positions after `steps` of the mini case's first stages on 1, 2 and 3 threads.
pub fn determinism(steps: u64) -> bool {
    let text = crate::case::MINI_PERFORATION;
    let case = Case::from_toml(text, "embedded").unwrap();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let (mut dem, _, _) = native_from_case(&case).unwrap();
            dem.walls.top.as_mut().unwrap().v = -2.0;
            dem.advance(steps).unwrap();
            let mut v: Vec<(u64, [f64; 3])> = dem
                .particles
                .id
                .iter()
                .copied()
                .zip(dem.particles.x.iter().copied())
                .collect();
            v.sort_by_key(|e| e.0);
            v
        })
    };
    let a = run(1);
    // 3942 particles: 4 gather blocks and 7 or more pair chunks, shared by 2 and 3 threads.
    [run(2), run(3)].iter().all(|b| {
        a.len() == b.len()
            && a.iter().zip(b).all(|(p, q)| {
                p.0 == q.0
                    && p.1
                        .iter()
                        .zip(&q.1)
                        .all(|(x, y)| x.to_bits() == y.to_bits())
            })
    })
}

pub fn run_all() -> Report {
    let mut r = Report::new("grit validate dem: native DEM kernel");
    let (small, large, equal) = (75e-6, 177.5e-6, 125e-6);
    for (law, name) in [
        (Law::Hertz, "Hertz"),
        (Law::Jkr, "JKR (breaks at D)"),
        (Law::Wcm, "WCM (bond breaks at C, Hertz after)"),
    ] {
        let reference = match law {
            Law::Hertz => "analytic Hertz, Eq. 3.8",
            _ => "analytic JKR in parametric form (a -> delta, F)",
        };
        r.check(
            &format!("{name}: sphere-sphere, equal radii"),
            reference,
            curve_error(law, equal, Some(equal)),
            1e-6,
        );
        r.check(
            &format!("{name}: sphere-sphere, unequal radii"),
            reference,
            curve_error(law, small, Some(large)),
            1e-6,
        );
        r.check(
            &format!("{name}: sphere-wall"),
            reference,
            curve_error(law, equal, None),
            1e-6,
        );
    }
    // Velocity Verlet's energy error after a collision falls as dt^2: at 0.01 dt_r it is 3e-7.
    let (_, ke) = collision(1.0, equal, Some(equal), 0.01);
    r.check(
        "undamped Hertz collision at dt = 0.01 dt_r: |KE ratio - 1|",
        "energy conservation",
        (ke - 1.0).abs(),
        1e-6,
    );
    for target in [0.9, 0.5, 0.2] {
        let (e, _) = collision(target, small, Some(large), 0.05);
        r.check(
            &format!("restitution e = {target}: |e_measured/e - 1|, pair"),
            "requested coefficient",
            (e / target - 1.0).abs(),
            0.01,
        );
        let (e, _) = collision(target, equal, None, 0.05);
        r.check(
            &format!("restitution e = {target}: |e_measured/e - 1|, wall"),
            "requested coefficient",
            (e / target - 1.0).abs(),
            0.01,
        );
    }
    r.check(
        "determinism: 1 vs 2 and 3 threads, 300 steps of the mini case",
        "bit-identical positions",
        if determinism(300) { 0.0 } else { 1.0 },
        0.0,
    );
    r
}

#[cfg(test)]
mod tests {
    use super::maugis;

    /// The reference's textbook points: C at P̄ = -3/2 with dP̄/dĀ = 0, D at P̄ = -5/6 with
    /// dΔ̄/dĀ = 0, snap-in at Δ̄ = 0 with P̄ = -4/3 (Maugis 2000, Ch. 5).
    #[test]
    fn maugis_reference_has_the_textbook_points() {
        let slope = |f: &dyn Fn(f64) -> f64, a: f64| {
            (f(a * (1.0 + 1e-6)) - f(a * (1.0 - 1e-6))) / (2e-6 * a)
        };
        let p = |a: f64| maugis::point(a).1;
        let d = |a: f64| maugis::point(a).0;
        assert!((p(maugis::a_c()) + 1.5).abs() < 1e-14);
        assert!(slope(&p, maugis::a_c()).abs() < 1e-9);
        assert!((p(maugis::a_d()) + 5.0 / 6.0).abs() < 1e-14);
        assert!(slope(&d, maugis::a_d()).abs() < 1e-9);
        assert!(d(maugis::a_snap_in()).abs() < 1e-14);
        assert!((p(maugis::a_snap_in()) + 4.0 / 3.0).abs() < 1e-14);
    }
}
