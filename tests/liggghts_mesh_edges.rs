//! A grain under LIGGGHTS's meshed top plate that slides across the edge two of its coplanar
//! triangles share feels the plate once, as on the native kernel's plane (an independent
//! implementation of the same wall). LIGGGHTS itself keeps a second contact when the grain
//! moves onto the triangle of lower index (it visits triangles in index order and drops a new
//! contact only if a coplanar one was handled earlier in the pass); liggghts-ext's wall model
//! gives that second contact no force (liggghts-ext/grit_models.h, `duplicate`;
//! docs/cross-check.md, "At full scale", where a 1e5-grain start found it).
#![cfg(feature = "liggghts")]
use grit::case::{Case, DemEngine};
use grit::liggghts::translate::read_stl;
use grit::validate::coupled::{dem_backend, Start};
use std::f64::consts::PI;

const R: f64 = 1.25e-4;
/// Overlap of each grain with the plate [m], held by an upward external force.
const DELTA: f64 = 1e-7;
/// Lateral speed across the edge [m/s] (2e-10 m per step).
const SPEED: f64 = 2e-2;
/// Distance from the edge at the start [m], beyond the tolerance of LIGGGHTS's face test
/// (at 2e-9 m the grain starts in contact with both triangles and keeps one): the crossing
/// comes near step 1400 (the grain rolls as well as slides).
const D0: f64 = 2e-7;
const STEPS: u64 = 3000;

fn case(grains: &[[f64; 3]]) -> Case {
    let list: String = grains
        .iter()
        .map(|x| {
            format!(
                "[[particles.list]]\nposition = [{:e}, {:e}, {:e}]\nradius = {R:e}\n",
                x[0], x[1], x[2]
            )
        })
        .collect();
    let text = format!(
        r#"
[case]
name = "mesh-edges"
[material]
youngs_modulus = 7e10
poisson_ratio = 0.3
density = 2500.0
restitution = 0.5
friction = 0.3
surface_energy = 40.0
{list}
[container]
kind = "cylinder"
diameter = 3.0e-3
height = 1.0e-3
[dem]
dt = 1e-8
gravity = [0.0, 0.0, 0.0]
wall_adhesion = false
[penetrometer]
inradius = 0.45e-3
length = 1e-3
tip_length = 0.4e-3
speed = 3.0
[[stages]]
kind = "run"
steps = 1
"#
    );
    Case::from_toml(&text, "mesh_edges").unwrap()
}

type P = [f64; 3];

/// Start and velocity of a grain that crosses the edge shared by triangles `from` and `to`
/// (in the plate's plane), D0 away from it on `from`'s side, moving towards `to`; and the
/// edge's midpoint and in-plane normal towards `to`.
fn across(tris: &[[P; 3]], from: usize, to: usize) -> (P, P, [f64; 4]) {
    let shared: Vec<P> = tris[from]
        .iter()
        .filter(|p| tris[to].iter().any(|q| q == *p))
        .copied()
        .collect();
    assert_eq!(shared.len(), 2, "triangles {from} and {to} share an edge");
    let (a, b) = (shared[0], shared[1]);
    let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
    let e = [b[0] - a[0], b[1] - a[1]];
    let l = (e[0] * e[0] + e[1] * e[1]).sqrt();
    let mut m = [-e[1] / l, e[0] / l];
    let c = tris[to];
    let centroid = [
        (c[0][0] + c[1][0] + c[2][0]) / 3.0,
        (c[0][1] + c[1][1] + c[2][1]) / 3.0,
    ];
    if (centroid[0] - mid[0]) * m[0] + (centroid[1] - mid[1]) * m[1] < 0.0 {
        m = [-m[0], -m[1]];
    }
    (
        [mid[0] - D0 * m[0], mid[1] - D0 * m[1], 0.0],
        [SPEED * m[0], SPEED * m[1], 0.0],
        [mid[0], mid[1], m[0], m[1]],
    )
}

#[test]
fn a_grain_crossing_a_mesh_edge_of_the_top_plate_feels_it_once() {
    let tmp = tempfile::tempdir().unwrap();
    let hole = 0.45e-3 / (PI / 8.0).cos();
    // The plate's triangles: from a LIGGGHTS start of the same case.
    let probe = case(&[[0.0, 1.2e-3, 0.5e-3]]);
    let (dem, _, _) = grit::setup::native_from_case(&probe).unwrap();
    let start = Start::of(1, dem).unwrap();
    let mut l = dem_backend(DemEngine::Liggghts, &probe, &start, tmp.path()).unwrap();
    l.open_outlet(hole).unwrap();
    drop(l);
    let stl = std::fs::read_to_string(tmp.path().join("top_hole.stl")).unwrap();
    let tris = read_stl(&stl);
    // Ring k's quad i is triangles 2m = [a0, b0, b1] and 2m + 1 = [a0, b1, a1], m = 32 k + i
    // (a on the inner circle, b on the outer): ring 1's triangle 2m and ring 2's 2m' + 1
    // share the circle b0-b1. Grain 0 crosses it inwards onto the lower index (where
    // LIGGGHTS keeps two contacts: without liggghts-ext's check the plate's force is three
    // grains' Hertz force from step 1363 on), grain 1 outwards onto the higher.
    let (m0, m1) = (32 + 3, 32 + 19);
    let (x0, v0, e0) = across(&tris, 2 * (m0 + 32) + 1, 2 * m0);
    let (x1, v1, e1) = across(&tris, 2 * m1, 2 * (m1 + 32) + 1);
    let top = start.top_z;
    let z = top - R + DELTA;
    let grains = [[x0[0], x0[1], z], [x1[0], x1[1], z]];
    let c = case(&grains);
    let (dem, _, _) = grit::setup::native_from_case(&c).unwrap();
    let mut start = Start::of(1, dem).unwrap();
    start.particles.v = vec![v0, v1];
    // Hertz at DELTA against a rigid plane (Eq. 3.8, R_eff = R), pushed back up.
    let y_eff = 7e10 / (2.0 * (1.0 - 0.3 * 0.3));
    let f = 4.0 / 3.0 * y_eff * R.sqrt() * DELTA.powf(1.5);
    let mut series = Vec::new();
    for engine in [DemEngine::Native, DemEngine::Liggghts] {
        let dir = tmp.path().join(engine.to_string());
        std::fs::create_dir_all(&dir).unwrap();
        let mut d = dem_backend(engine, &c, &start, &dir).unwrap();
        d.open_outlet(hole).unwrap();
        d.set_external_forces(&[[0.0, 0.0, f], [0.0, 0.0, f]])
            .unwrap();
        let mut s = Vec::new();
        for _ in 0..STEPS {
            d.run(1).unwrap();
            // positions by id (the native kernel renumbers its particles)
            let mut x: Vec<(u64, P)> = d
                .ids()
                .iter()
                .copied()
                .zip(d.positions().to_vec())
                .collect();
            x.sort_by_key(|p| p.0);
            s.push((
                d.top_force(),
                x.into_iter().map(|p| p.1).collect::<Vec<P>>(),
            ));
        }
        series.push(s);
    }
    // Both grains crossed their edge: on the far side of it at the end.
    let end = &series[0].last().unwrap().1;
    for (x, e) in end.iter().zip([e0, e1]) {
        let side = (x[0] - e[0]) * e[2] + (x[1] - e[1]) * e[3];
        assert!(side > 0.0, "a grain still {side:e} m before its edge");
    }
    for (step, ((fa, xa), (fb, xb))) in series[0].iter().zip(&series[1]).enumerate() {
        assert!(
            (fa - fb).abs() <= 1e-9 * fa.abs(),
            "step {}: top wall force native {fa:e} N, LIGGGHTS {fb:e} N (Hertz {f:e} N per grain)",
            step + 1
        );
        for (p, q) in xa.iter().zip(xb) {
            assert!(
                (p[2] - q[2]).abs() < 1e-15,
                "step {}: z {} against {}",
                step + 1,
                p[2],
                q[2]
            );
        }
    }
    // The plate carries both grains' Hertz force (they sit near their equilibrium overlap).
    let last = series[0].last().unwrap().0;
    assert!(
        (last - 2.0 * f).abs() < 0.5 * f,
        "top force {last:e} N, Hertz {f:e} N per grain"
    );
}
