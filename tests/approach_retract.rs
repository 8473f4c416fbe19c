//! cases/verification/jkr-approach-retract.toml: two spheres, one held, the other driven in
//! and out by a prescribed-motion schedule, quasi-statically and without damping. The force on
//! the held sphere is checked at every recorded step against JKR in Maugis's closed form
//! (grit::validate::dem::maugis, written apart from the kernel), inverted here by bisection:
//! no force on the way in until zero overlap, the stable branch in and out, the largest
//! tension the pull-off force, the break at point D. With `material.model = "dmt"` the same
//! file checks the DMT normal model against its closed form. On LIGGGHTS (feature `liggghts`)
//! the same file gives the same histories.
use grit::case::Case;
use grit::run::{run, RunOptions};
use grit::validate::dem::maugis;
use std::f64::consts::PI;
use std::path::Path;

const CASE: &str = "cases/verification/jkr-approach-retract.toml";

fn case(settings: &[&str]) -> Case {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(CASE);
    let text = std::fs::read_to_string(&path).unwrap();
    let settings: Vec<String> = settings.iter().map(|s| s.to_string()).collect();
    Case::from_toml_with(&text, CASE, &settings).unwrap()
}

/// One recorded step: time, x of both spheres, vx of the driven one, fx on the held one.
#[derive(Clone, Copy, Debug)]
struct Row {
    t: f64,
    x0: f64,
    x1: f64,
    v0: f64,
    f1: f64,
}

fn history(case: &Case, out: &Path) -> Vec<Row> {
    let opts = RunOptions {
        out: out.to_path_buf(),
        threads: 1,
        progress: false,
        quiet: true,
    };
    run(case, CASE, &opts).unwrap();
    let text = std::fs::read_to_string(out.join("particle_history.csv")).unwrap();
    let mut lines = text.lines();
    let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| cols.iter().position(|c| *c == name).unwrap();
    let (t, id, x, vx, fx) = (col("time"), col("id"), col("x"), col("vx"), col("fx"));
    let vals: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    vals.chunks(2)
        .map(|p| {
            let (a, b) = if p[0][id] == 0.0 {
                (&p[0], &p[1])
            } else {
                (&p[1], &p[0])
            };
            assert_eq!((a[id], b[id], a[t]), (0.0, 1.0, b[t]));
            Row {
                t: a[t],
                x0: a[x],
                x1: b[x],
                v0: a[vx],
                f1: b[fx],
            }
        })
        .collect()
}

/// The two equal spheres' radius, R*, Y* (written out here from the material) and w.
struct Pair {
    r: f64,
    r_eff: f64,
    y_eff: f64,
    w: f64,
}

impl Pair {
    fn of(c: &Case) -> Pair {
        let r = c.particles.list[0].radius;
        let m = &c.material;
        Pair {
            r,
            r_eff: 0.5 * r,
            y_eff: m.youngs_modulus / (2.0 * (1.0 - m.poisson_ratio.powi(2))),
            w: m.surface_energy,
        }
    }
}

#[test]
fn approach_and_retract_follows_the_jkr_curve_and_breaks_at_d() {
    let c = case(&[]);
    let tmp = tempfile::tempdir().unwrap();
    let rows = history(&c, tmp.path());
    let Pair { r, r_eff, y_eff, w } = Pair::of(&c);
    let sc = maugis::scales(r_eff, y_eff, w);
    let f_c = 1.5 * PI * w * r_eff;
    let delta_d = maugis::point(maugis::a_d()).0 * sc.delta;
    // Force on the held sphere (positive: pushed away) on the stable branch at overlap d.
    let jkr = |d: f64| {
        let target = d / sc.delta;
        let (mut lo, mut hi) = (maugis::a_d(), 10.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if maugis::point(mid).0 < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        maugis::point(0.5 * (lo + hi)).1 * sc.force
    };

    let mut touching = false;
    let (mut snapped, mut broke) = (None, None);
    let mut worst: f64 = 0.0;
    let mut least = f64::INFINITY;
    for (k, row) in rows.iter().enumerate() {
        let d = 2.0 * r - (row.x1 - row.x0);
        if !touching && broke.is_none() && d >= 0.0 {
            touching = true;
            snapped = Some(k);
        }
        if touching && d < delta_d {
            touching = false;
            broke = Some(k);
        }
        let expected = if touching { jkr(d) } else { 0.0 };
        worst = worst.max((row.f1 - expected).abs() / f_c);
        least = least.min(row.f1);
    }
    let (snapped, broke) = (snapped.unwrap(), broke.unwrap());
    assert!(worst < 1e-9, "largest force error {worst:e} F_C");
    // Snap-in within a step of zero overlap, with -8/9 F_C there (Maugis's P = -4/3), and
    // the largest tension F_C (point C), reached within the sampling of the curve.
    let d_at = |k: usize| 2.0 * r - (rows[k].x1 - rows[k].x0);
    assert!(rows[snapped - 1].f1 == 0.0 && d_at(snapped) < 1e-10);
    assert!(((rows[snapped].f1 + 8.0 / 9.0 * f_c) / f_c).abs() < 1e-3);
    assert!(
        least >= -f_c * (1.0 + 1e-12) && least < -f_c * (1.0 - 1e-5),
        "{least:e}"
    );
    // The break: in contact at the row before it, free from it on, and D between them.
    assert!(rows[broke - 1].f1 < 0.0 && rows[broke..].iter().all(|r| r.f1 == 0.0));
    assert!(d_at(broke) < delta_d && delta_d <= d_at(broke - 1));
    // The schedule: 1 mm/s in for 150 us, held 50 us, out for 250 us, then at rest where
    // it stopped, 100 nm behind its start.
    let v_at = |t: f64| rows.iter().find(|r| (r.t - t).abs() < 1e-12).unwrap().v0;
    assert_eq!((v_at(1e-4), v_at(1.8e-4), v_at(3e-4)), (1e-3, 0.0, -1e-3));
    let last = rows.last().unwrap();
    assert_eq!(last.v0, 0.0);
    assert!((last.x0 + 1e-7).abs() < 1e-15, "{:e}", last.x0);
}

/// DMT (Derjaguin, Muller & Toporov 1975) on the same path, against its closed form written
/// out here: no force until zero overlap, then 4/3 Y* sqrt(R*) delta^1.5 - 2 pi w R* in and
/// out, the largest tension the DMT pull-off force 2 pi w R* at zero overlap, where the
/// contact ends on the way out (no JKR neck).
#[test]
fn dmt_approach_and_retract_follows_its_closed_form() {
    let c = case(&[DMT]);
    let tmp = tempfile::tempdir().unwrap();
    let rows = history(&c, tmp.path());
    let Pair { r, r_eff, y_eff, w } = Pair::of(&c);
    let pull = 2.0 * PI * w * r_eff;
    let dmt = |d: f64| {
        if d >= 0.0 {
            4.0 / 3.0 * y_eff * r_eff.sqrt() * d.powf(1.5) - pull
        } else {
            0.0
        }
    };
    let d_at = |row: &Row| 2.0 * r - (row.x1 - row.x0);
    let mut worst: f64 = 0.0;
    for row in &rows {
        worst = worst.max((row.f1 - dmt(d_at(row))).abs() / pull);
    }
    assert!(
        worst < 1e-9,
        "largest force error {worst:e} of the pull-off force"
    );
    // It touched, pulled with the whole pull-off force near zero overlap, and let go there.
    let least = rows.iter().map(|r| r.f1).fold(f64::INFINITY, f64::min);
    assert!(
        least >= -pull * (1.0 + 1e-12) && least < -pull * (1.0 - 1e-3),
        "{least:e}"
    );
    let last_touch = rows.iter().rposition(|r| r.f1 != 0.0).unwrap();
    assert!(d_at(&rows[last_touch]) >= 0.0 && d_at(&rows[last_touch + 1]) < 0.0);
    assert!(rows[last_touch].f1 < -pull * (1.0 - 1e-3));
}

const DMT: &str = "material.model=\"dmt\"";

/// The same case file on Debian's LIGGGHTS (liggghts-ext's `model grit`, `fix move linear`
/// replaced at each piece) against the native kernel, for the WCM and for DMT: the same path,
/// and forces to 1e-9 F_C.
#[cfg(feature = "liggghts")]
#[test]
fn approach_and_retract_on_liggghts_as_on_native() {
    for model in [None, Some(DMT)] {
        let tmp = tempfile::tempdir().unwrap();
        let native = history(&case(model.as_slice()), &tmp.path().join("native"));
        let lig_settings: Vec<&str> = model
            .into_iter()
            .chain(["backend.dem=\"liggghts\""])
            .collect();
        let c = case(&lig_settings);
        let lig = history(&c, &tmp.path().join("liggghts"));
        assert_eq!(native.len(), lig.len());
        let f_c = 1.5 * PI * c.material.surface_energy * 0.5 * c.particles.list[0].radius;
        let mut worst: (f64, f64) = (0.0, 0.0);
        for (a, b) in native.iter().zip(&lig) {
            assert_eq!(a.t, b.t);
            worst.0 = worst
                .0
                .max((a.x0 - b.x0).abs().max((a.v0 - b.v0).abs() * 1e-8));
            worst.1 = worst.1.max((a.f1 - b.f1).abs() / f_c);
        }
        assert!(
            worst.0 < 1e-15,
            "{model:?}: positions differ by {:e} m",
            worst.0
        );
        assert!(
            worst.1 < 1e-9,
            "{model:?}: forces differ by {:e} F_C",
            worst.1
        );
        assert!(
            lig.iter().any(|r| r.f1 < 0.0),
            "{model:?}: no tension on LIGGGHTS"
        );
    }
}
