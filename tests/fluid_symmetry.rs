//! A symmetry law of the model-A fluid: the sample's O-grid is mirror-symmetric about the
//! x-z plane, its inflow is radial and its outlet on the axis, so no torque acts on the fluid
//! about the axis and the net swirl Σ U_θ V is zero in the exact solution; a discrete one
//! keeps it at round-off. This fails when a numerical mode grows from round-off: ddtCorr
//! with the cell velocity taken from the fluxes did, ×1.5 per step, to a swirl of 0.08 m/s
//! (6 x the 0.0139 m/s inflow) within 200 steps.
use grit::fluid::vof::NativeVof;
use grit::fluid::vof_setup::{FluidSetup, Phases, TwoPhaseProps, VofBackend};
use grit::fluid::{sample_bcs, CouplingFields, FluidProps, PisoControls};
use grit::mesh::{OGridParams, PolyMesh};

/// The mini sample's O-grid (D 5.4 mm, 3/1/2 cells, 2 layers) with the Set III inflow.
fn mini_setup(phases: Phases) -> FluidSetup {
    let p = OGridParams {
        n_core: 3,
        n_transition: 1,
        n_outer: 2,
        n_z: 2,
        ..OGridParams::with_target_cells(5.4e-3, 2.06e-3, 0.27e-3, 90)
    };
    let mesh = p.build().unwrap();
    let bcs = sample_bcs(&mesh, 0.0139, 1e6).unwrap();
    let ctl = PisoControls {
        dt: 2e-7,
        ..Default::default()
    };
    FluidSetup::new(mesh, phases, bcs, ctl)
}

/// A packed bed, ε 0.42 and K_sl 5e6 kg/(m³ s), with a cavity (ε 1, no drag) in the lower
/// layer's centre cell and its four neighbours: a symmetric set.
fn bed_with_cavity(mesh: &PolyMesh) -> CouplingFields {
    let n = mesh.n_cells();
    let mut cf = CouplingFields::uniform(n, 0.42, 5e6);
    for c in 0..n {
        let x = mesh.cell_centres[c];
        if x[2] < 1.03e-3 && x[0].hypot(x[1]) < 0.6e-3 {
            cf.eps[c] = 1.0;
            cf.ksl[c] = 0.0;
        }
    }
    assert_eq!(cf.eps.iter().filter(|&&e| e == 1.0).count(), 5);
    cf
}

/// Net swirl Σ U_θ V / Σ V over max |U|.
fn net_swirl(f: &dyn VofBackend) -> f64 {
    let m = f.mesh();
    let (mut s, mut v, mut umax) = (0.0, 0.0, 0.0f64);
    for (c, u) in f.u().iter().enumerate() {
        let x = m.cell_centres[c];
        let r = x[0].hypot(x[1]);
        if r > 1e-12 {
            s += (-x[1] * u[0] + x[0] * u[1]) / r * m.cell_volumes[c];
        }
        v += m.cell_volumes[c];
        umax = umax.max((u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt());
    }
    (s / v / umax).abs()
}

fn run(f: &mut dyn VofBackend, cf: &CouplingFields, steps: usize) -> f64 {
    let mut worst = 0.0f64;
    for _ in 0..steps {
        f.step(cf).unwrap();
        worst = worst.max(net_swirl(f));
    }
    worst
}

fn backends(setup: &FluidSetup) -> Vec<(&'static str, Box<dyn VofBackend>)> {
    #[allow(unused_mut)]
    let mut v: Vec<(&'static str, Box<dyn VofBackend>)> =
        vec![("native", Box::new(NativeVof::new(setup).unwrap()))];
    #[cfg(feature = "openfoam")]
    v.push((
        "plugin",
        Box::new(grit::openfoam::OpenFoamFluid::new(setup, None).unwrap()),
    ));
    v
}

#[test]
fn one_phase_flow_into_the_sample_does_not_swirl() {
    let setup = mini_setup(Phases::One(FluidProps::WATER));
    let cf = CouplingFields::uniform(setup.mesh.n_cells(), 0.42, 5e6);
    for (name, mut f) in backends(&setup) {
        let s = run(f.as_mut(), &cf, 300);
        assert!(s < 1e-9, "{name}: net swirl {s:e} of max |U|");
    }
}

#[test]
fn two_phase_flow_past_a_cavity_does_not_swirl() {
    let mut tp = TwoPhaseProps::new("co2", FluidProps::WATER, "water", FluidProps::WATER);
    tp.inlet_alpha = 1.0;
    let mut setup = mini_setup(Phases::Two(tp));
    setup.alpha0 = Some(vec![0.0; setup.mesh.n_cells()]);
    let cf = bed_with_cavity(&setup.mesh);
    for (name, mut f) in backends(&setup) {
        let s = run(f.as_mut(), &cf, 300);
        assert!(s < 1e-9, "{name}: net swirl {s:e} of max |U|");
    }
}
