//! Model-A exchange: location, void fraction, drag split, out-of-mesh particles.
//! References: brute-force search over all cells (location), conservation of particle volume
//! (void fraction), the particle drag sum (implicit/explicit fluid source), Eq. 3.3 directly.
use grit::coupling::*;
use grit::fluid::CouplingFields;
use grit::mesh::*;
use rand::{Rng, SeedableRng};

fn random_points(mesh: &PolyMesh, n: usize, seed: u64) -> Vec<[f64; 3]> {
    let (lo, hi) = mesh.bounds();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| [0, 1, 2].map(|k| lo[k] + (hi[k] - lo[k]) * rng.gen::<f64>()))
        .collect()
}

/// The locator agrees with a brute-force face-plane search on the O-grid (cells are convex
/// hexes), and points outside the cylinder are reported outside.
#[test]
fn locator_agrees_with_brute_force_on_ogrid() {
    let mesh = OGridParams {
        n_core: 6,
        n_transition: 3,
        n_outer: 4,
        n_z: 3,
        ..Default::default()
    }
    .build()
    .unwrap();
    let loc = CellLocator::new(&mesh);
    let pts = random_points(&mesh, 4000, 1);
    let mut hint = None;
    let (mut inside, mut outside) = (0, 0);
    for x in pts {
        let got = loc.locate(&mesh, x, hint);
        let brute: Vec<usize> = (0..mesh.n_cells())
            .filter(|&c| mesh.point_cell_violation(x, c) <= 0.0)
            .collect();
        match got {
            Some(c) => {
                assert!(
                    brute.contains(&c),
                    "point {x:?}: locator {c}, brute {brute:?}"
                );
                inside += 1;
            }
            None => {
                assert!(brute.is_empty(), "point {x:?} missed, brute {brute:?}");
                outside += 1;
            }
        }
        hint = got;
    }
    assert!(
        inside > 2000 && outside > 300,
        "inside {inside} outside {outside}"
    );
}

fn field_state<'a>(u: &'a [[f64; 3]], gp: &'a [[f64; 3]], dt: &'a [[f64; 3]]) -> FluidState<'a> {
    FluidState {
        u,
        grad_p: gp,
        div_tau: dt,
        rho: 1000.0,
        mu: 1e-3,
        mixture: None,
    }
}

/// Centre and divided void fraction both conserve particle volume: Σ (1 - ε) V = Σ V_p for
/// particles inside the mesh; particles outside get no force and are counted.
#[test]
fn void_fraction_conserves_volume_and_outside_is_counted() {
    let mesh = box_mesh([0.0; 3], [4e-3, 4e-3, 4e-3], [4, 4, 4]).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut x: Vec<[f64; 3]> = (0..500)
        .map(|_| [0, 1, 2].map(|_| 0.3e-3 + 3.4e-3 * rng.gen::<f64>()))
        .collect();
    x.push([5e-3, 1e-3, 1e-3]); // outside
    let r = vec![0.1e-3; x.len()];
    let v = vec![[1e-3, 0.0, 0.0]; x.len()];
    let nc = mesh.n_cells();
    let u = vec![[2e-3, 0.0, 0.0]; nc];
    let gp = vec![[-100.0, 0.0, -9810.0]; nc];
    let dt = vec![[0.0; 3]; nc];
    for vf in [VoidFractionModel::Centre, VoidFractionModel::Divided] {
        let ex = exchange(
            &mesh,
            Particles {
                x: &x,
                v: &v,
                r: &r,
            },
            field_state(&u, &gp, &dt),
            CouplingParams {
                void_fraction: vf,
                ..Default::default()
            },
        );
        let vp = 4.0 / 3.0 * std::f64::consts::PI * 1e-12;
        let solid: f64 = (0..nc)
            .map(|c| (1.0 - ex.fields.eps[c]) * mesh.cell_volumes[c])
            .sum();
        assert!(
            (solid - 500.0 * vp).abs() < 1e-9 * solid,
            "{vf:?}: {solid} vs {}",
            500.0 * vp
        );
        assert_eq!(ex.stats.n_outside, 1);
        assert_eq!(ex.drag[500], [0.0; 3]);
        assert_eq!(ex.pressure[500], [0.0; 3]);
        // Eq. 3.3 on an inside particle.
        assert!((ex.pressure[0][2] - 9810.0 * vp).abs() < 1e-12 * 9810.0 * vp);
        // Drag along +x (fluid faster than particles).
        assert!(ex.drag[0][0] > 0.0);
        // U_s is the particle velocity where particles are.
        for c in 0..nc {
            if ex.fields.eps[c] < 1.0 {
                assert!((ex.fields.u_p_avg[c][0] - 1e-3).abs() < 1e-15);
            }
        }
    }
}

/// Implicit and explicit treatments give the fluid the same momentum source at the exchange
/// velocity, and it equals minus the summed particle drag (momentum conservation).
#[test]
fn drag_reaction_implicit_equals_explicit_and_conserves() {
    let mesh = box_mesh([0.0; 3], [3e-3, 3e-3, 3e-3], [3, 3, 3]).unwrap();
    let nc = mesh.n_cells();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let x: Vec<[f64; 3]> = (0..300)
        .map(|_| [0, 1, 2].map(|_| 3e-3 * rng.gen::<f64>()))
        .collect();
    let r: Vec<f64> = (0..300)
        .map(|i| if i % 2 == 0 { 0.08e-3 } else { 0.12e-3 })
        .collect();
    let v: Vec<[f64; 3]> = (0..300)
        .map(|_| [0, 1, 2].map(|_| 1e-3 * (rng.gen::<f64>() - 0.5)))
        .collect();
    let u: Vec<[f64; 3]> = (0..nc)
        .map(|c| [1e-3 + mesh.cell_centres[c][1], -2e-4, 3e-4])
        .collect();
    let z = vec![[0.0; 3]; nc];
    let src = |f: &CouplingFields, c: usize| -> [f64; 3] {
        [0, 1, 2].map(|k| -f.ksl[c] * u[c][k] + f.ksl[c] * f.u_p_avg[c][k] + f.f_explicit[c][k])
    };
    for vf in [VoidFractionModel::Centre, VoidFractionModel::Divided] {
        let p = Particles {
            x: &x,
            v: &v,
            r: &r,
        };
        let im = exchange(
            &mesh,
            p,
            field_state(&u, &z, &z),
            CouplingParams {
                void_fraction: vf,
                drag_treatment: DragTreatment::Implicit,
                ..Default::default()
            },
        );
        let ex = exchange(
            &mesh,
            p,
            field_state(&u, &z, &z),
            CouplingParams {
                void_fraction: vf,
                drag_treatment: DragTreatment::Explicit,
                ..Default::default()
            },
        );
        let mut total = [0.0; 3];
        for c in 0..nc {
            let a = src(&im.fields, c);
            let b = src(&ex.fields, c);
            for k in 0..3 {
                assert!(
                    (a[k] - b[k]).abs() <= 1e-9 * (a[k].abs() + b[k].abs() + 1e-20),
                    "{vf:?} cell {c}: {a:?} vs {b:?}"
                );
                total[k] += a[k] * mesh.cell_volumes[c];
            }
        }
        let drag: [f64; 3] = [0, 1, 2].map(|k| im.drag.iter().map(|d| d[k]).sum::<f64>());
        for k in 0..3 {
            assert!(
                (total[k] + drag[k]).abs() <= 1e-9 * drag[k].abs().max(1e-30),
                "{vf:?}: fluid {total:?} vs particles {drag:?}"
            );
        }
    }
}
