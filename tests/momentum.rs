//! Momentum conservation on the fluid's side of model A: grains moving through a dead-end duct
//! (slip walls, fixed pressure at x = L only) drag the pore fluid, which cannot flow, so the
//! fluid at steady state carries the grains' drag reaction by its pressure on the walls:
//! ε ∮ p n dA (the ε∇p term over a uniform bed) = -Σ_i F_drag,i, the sum over the particles
//! of the drag the exchange gave them. Both sides are computed independently: the left from
//! the solver's boundary pressures and the mesh's face areas, the right from the particles'
//! forces; a mis-deposited reaction, a wrong cell volume, a missing ε or a broken pressure
//! boundary breaks the equality.
use grit::coupling::{Coupler, CouplingParams, FluidState, Particles};
use grit::fluid::{FluidBackend, FluidBc, FluidProps, NativeFluid, PisoControls};
use grit::mesh::box_mesh;

#[test]
fn the_fluid_carries_the_grains_drag_reaction_to_its_walls() {
    let (l, w) = (4e-3, 1e-3);
    let mesh = box_mesh([0.0; 3], [l, w, w], [4, 1, 1]).unwrap();
    let bcs = mesh
        .patches
        .iter()
        .map(|p| {
            if p.name == "xmax" {
                FluidBc::Outlet(1e6)
            } else {
                FluidBc::Slip
            }
        })
        .collect();
    // ε frozen over each step (ddt_void_fraction off): the lattice below moves as a whole,
    // so with ∂ε/∂t on its ends would open and fill (the fluid would flow to fill them).
    let ctl = PisoControls {
        dt: 1e-5,
        gravity: [0.0; 3],
        ddt_void_fraction: false,
        ..Default::default()
    };
    let props = FluidProps {
        rho: 1000.0,
        nu: 1e-6,
    };
    let mut fluid = NativeFluid::new(mesh.clone(), props, bcs, ctl).unwrap();
    // A lattice of 3 x 3 x 3 grains per cell (r = 0.1 mm, ε = 0.70 in every cell), all
    // moving along +x at 1 cm/s.
    let (n, r, u_p) = (3usize, 1e-4, [1e-2, 0.0, 0.0]);
    let mut x = Vec::new();
    for i in 0..4 * n {
        for j in 0..n {
            for k in 0..n {
                let h = w / n as f64;
                x.push([
                    (i as f64 + 0.5) * h,
                    (j as f64 + 0.5) * h,
                    (k as f64 + 0.5) * h,
                ]);
            }
        }
    }
    let v = vec![u_p; x.len()];
    let radii = vec![r; x.len()];
    let mut coupler = Coupler::new(&mesh, CouplingParams::default());
    let mut drag_sum = [0.0; 3];
    let mut eps = 0.0;
    for _ in 0..20 {
        let ex = coupler.exchange(
            fluid.mesh(),
            Particles {
                x: &x,
                v: &v,
                r: &radii,
            },
            FluidState::of(&fluid),
        );
        assert!(ex.cell.iter().all(Option::is_some));
        drag_sum = ex
            .drag
            .iter()
            .fold([0.0; 3], |s, d| [s[0] + d[0], s[1] + d[1], s[2] + d[2]]);
        eps = ex.fields.eps[0];
        assert!(ex.fields.eps.iter().all(|&e| (e - eps).abs() < 1e-12));
        fluid.step(&ex.fields).unwrap();
    }
    // ε ∮ p n dA over every boundary face, with the solver's boundary pressures.
    let m = fluid.mesh();
    let nif = m.n_internal_faces();
    let mut wall_force = [0.0; 3];
    for f in nif..m.n_faces() {
        let p = fluid.boundary_p(f);
        for (w, s) in wall_force.iter_mut().zip(m.face_areas[f]) {
            *w += eps * p * s;
        }
    }
    assert!(
        drag_sum[0] < 0.0,
        "the fluid resists the grains: {drag_sum:?}"
    );
    let rel = (wall_force[0] + drag_sum[0]).abs() / drag_sum[0].abs();
    assert!(
        rel < 1e-6,
        "pressure on the walls {:e} N, drag reaction {:e} N (rel {rel:e})",
        wall_force[0],
        -drag_sum[0]
    );
    // ... and the fluid is at rest (it has nowhere to go).
    let u_max = fluid.u().iter().map(|u| u[0].abs()).fold(0.0, f64::max);
    assert!(u_max < 1e-6 * u_p[0], "fluid moves at {u_max:e} m/s");
}
