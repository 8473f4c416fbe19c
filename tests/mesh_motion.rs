//! The fluid domain following the servo's top wall (`fluid.mesh_follows_wall`,
//! src/run/production/mesh_motion.rs): a porous sample under a piston. The mesh is stretched
//! in z every step while its top wall (with the outlet in it) moves down at w; the grains rest
//! (u_s = 0) at a fixed void fraction. Volume conservation (the mixture flux is
//! divergence-free in absolute terms, and the wall carries its fluid and grains with it) gives
//! the outlet flux exactly: Q_out = w |S_top|, the piston's area times its speed, for any ε;
//! on a fixed mesh it would be zero. The reference is that conservation law; the mesh areas
//! are the mesh's own.
use grit::fluid::{
    sample_bcs, CouplingFields, FluidBackend, FluidProps, NativeFluid, PisoControls,
};
use grit::mesh::OGridParams;

#[test]
fn a_piston_on_a_porous_sample_pushes_its_pore_fluid_out_of_the_outlet() {
    let (h0, w, dt, eps) = (2.0e-3, 0.05, 1e-6, 0.45);
    let og = OGridParams {
        diameter: 3.0e-3,
        height: h0,
        outlet_radius: 0.5e-3,
        n_core: 3,
        n_transition: 1,
        n_outer: 2,
        n_z: 3,
        ..Default::default()
    };
    let mesh = og.build().unwrap();
    let base = mesh.points.clone();
    let bcs = sample_bcs(&mesh, 0.0, 1e6).unwrap();
    let props = FluidProps {
        rho: 1000.0,
        nu: 1e-6,
    };
    let ctl = PisoControls {
        dt,
        gravity: [0.0; 3],
        ..Default::default()
    };
    let mut fluid = NativeFluid::new(mesh, props, bcs, ctl).unwrap();
    let nc = fluid.mesh().n_cells();
    // Kozeny-Carman-like drag coefficient of a sand bed [kg/(m^3 s)]: the pores resist.
    let coupling = CouplingFields::uniform(nc, eps, 2e7);
    let moving: Vec<bool> = fluid
        .mesh()
        .patches
        .iter()
        .map(|p| p.name == "top" || p.name == "outlet")
        .collect();
    let mut h = h0;
    for step in 1..=20 {
        let h_new = h0 - w * dt * step as f64;
        let points = base
            .iter()
            .map(|p| [p[0], p[1], p[2] * h_new / h0])
            .collect();
        let shifts: Vec<[f64; 3]> = moving
            .iter()
            .map(|&m| if m { [0.0, 0.0, h_new - h] } else { [0.0; 3] })
            .collect();
        fluid.move_mesh(points, &shifts).unwrap();
        fluid.step(&coupling).unwrap();
        h = h_new;
        let m = fluid.mesh();
        let top = m.patch_area("top");
        let flux = |name: &str| -> f64 {
            let p = m.patch(name).unwrap();
            p.faces().map(|f| fluid.phi()[f]).sum()
        };
        let q_out = flux("outlet");
        let expected = w * top;
        assert!(
            ((q_out - expected) / expected).abs() < 1e-8,
            "step {step}: outlet flux {q_out:e} m^3/s, the piston displaces {expected:e}"
        );
        assert!(flux("inlet").abs() < 1e-12 * expected);
        // The mesh is where the piston is: its volume is the cylinder's (polygon) at h.
        let v: f64 = m.cell_volumes.iter().sum();
        let area = m.patch_area("bottom");
        assert!((v - area * h).abs() < 1e-12 * v);
    }
    // The pore pressure under the piston drives that flow: above the outlet's everywhere.
    let p_min = fluid.p().iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(p_min > 1e6, "pore pressure {p_min} Pa under the piston");
}
