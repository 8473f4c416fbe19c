//! The OpenFOAM plugin against the native solvers (feature `openfoam`; needs Debian's
//! openfoam/libopenfoam and the headers of scripts/fetch-openfoam-headers.sh).
#![cfg(feature = "openfoam")]
use grit::fluid::vof_setup::{FluidSetup, Phases};
use grit::fluid::{CouplingFields, FluidBackend, FluidBc, FluidProps, NativeFluid, PisoControls};
use grit::mesh::box_mesh;
use grit::openfoam::OpenFoamFluid;

fn channel_setup() -> FluidSetup {
    let mesh = box_mesh([0.0, 0.0, 0.0], [4e-3, 1e-3, 1e-3], [16, 4, 4]).unwrap();
    let bcs: Vec<FluidBc> = mesh
        .patches
        .iter()
        .map(|p| match p.name.as_str() {
            "xmin" => FluidBc::uniform_inlet(&mesh, "xmin", [1e-2, 0.0, 0.0]).unwrap(),
            "xmax" => FluidBc::Outlet(1e5),
            _ => FluidBc::Wall,
        })
        .collect();
    let ctl = PisoControls {
        dt: 1e-5,
        ..Default::default()
    };
    FluidSetup::new(mesh, Phases::One(FluidProps::WATER), bcs, ctl)
}

fn max_abs_diff3(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (0..3).map(|k| (x[k] - y[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max)
}

#[test]
fn one_phase_plugin_matches_native_piso() {
    let setup = channel_setup();
    let n = setup.mesh.n_cells();
    let mut nat = NativeFluid::new(setup.mesh.clone(), FluidProps::WATER, setup.bcs.clone(), setup.ctl).unwrap();
    let mut of = OpenFoamFluid::new(&setup, None).unwrap();
    let mut cf = CouplingFields::uniform(n, 0.6, 2e6);
    for (c, x) in setup.mesh.cell_centres.iter().enumerate() {
        if x[0] > 2e-3 {
            cf.eps[c] = 0.45;
            cf.ksl[c] = 8e6;
        }
    }
    for step in 0..20 {
        let rn = nat.step(&cf).unwrap();
        let ro = of.step(&cf).unwrap();
        if step == 0 || step == 19 {
            eprintln!("native  {rn}\nopenfoam {ro}");
        }
    }
    let umax = nat.u().iter().map(|u| u[0].abs()).fold(0.0, f64::max);
    let du = max_abs_diff3(nat.u(), of.u());
    let pmax = nat.p().iter().map(|p| (p - 1e5).abs()).fold(0.0, f64::max);
    let dp = nat.p().iter().zip(of.p()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let dg = max_abs_diff3(nat.grad_p(), of.grad_p());
    let gmax = nat.grad_p().iter().map(|g| g[0].abs()).fold(0.0, f64::max);
    eprintln!("|U| max {umax:.4e} dU {du:.3e}; p-p_out max {pmax:.4e} dp {dp:.3e}; gradp max {gmax:.3e} d {dg:.3e}");
    assert!(du <= 1e-6 * umax, "U differs by {du:e} (max {umax:e})");
    assert!(dp <= 1e-6 * pmax, "p differs by {dp:e} (max {pmax:e})");
}

#[test]
fn dam_break_plugin_matches_native_vof() {
    use grit::fluid::vof::NativeVof;
    use grit::fluid::vof_cases::{dam_break, dam_break_front};
    use grit::fluid::vof_setup::VofBackend;
    let setup = dam_break(24, 1e-3).unwrap();
    let n = setup.mesh.n_cells();
    let mut nat = NativeVof::new(&setup).unwrap();
    let mut of = OpenFoamFluid::new(&setup, None).unwrap();
    let cf = CouplingFields::clear(n);
    let t0 = std::time::Instant::now();
    for _ in 0..20 {
        nat.step(&cf).unwrap();
    }
    let tn = t0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    for _ in 0..20 {
        of.step(&cf).unwrap();
    }
    let to = t0.elapsed().as_secs_f64();
    let an = nat.alpha().unwrap();
    let ao = of.alpha().unwrap();
    let da = an.iter().zip(ao).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let du = max_abs_diff3(nat.u(), of.u());
    let umax = nat.u().iter().map(|u| (u[0] * u[0] + u[1] * u[1]).sqrt()).fold(0.0, f64::max);
    let dp = nat.p().iter().zip(of.p()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    eprintln!(
        "dam break 24x24, 20 steps: native {tn:.3} s, plugin {to:.3} s; d alpha {da:.3e}; dU {du:.3e} (max {umax:.3e}); dp {dp:.3e}; front {:.5} / {:.5}",
        dam_break_front(&setup, an),
        dam_break_front(&setup, ao)
    );
    assert!(da < 1e-6);
}

#[test]
fn dam_break_against_stock_interfoam() {
    use grit::fluid::vof::NativeVof;
    use grit::fluid::vof_cases::{dam_break, dam_break_front};
    use grit::fluid::vof_setup::VofBackend;
    use grit::openfoam::interfoam::run_interfoam;
    let n_steps = 100;
    let setup = dam_break(24, 1e-3).unwrap();
    let n = setup.mesh.n_cells();
    let dir = tempfile::tempdir().unwrap();
    let r = run_interfoam(&setup, n_steps, &dir.path().join("interFoam")).unwrap();
    let mut of = OpenFoamFluid::new(&setup, None).unwrap();
    let mut nat = NativeVof::new(&setup).unwrap();
    let cf = CouplingFields::clear(n);
    for _ in 0..n_steps {
        of.step(&cf).unwrap();
        nat.step(&cf).unwrap();
    }
    let ao = of.alpha().unwrap();
    let an = nat.alpha().unwrap();
    let d_of = ao.iter().zip(&r.alpha).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let d_nat = an.iter().zip(&r.alpha).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let fi = dam_break_front(&setup, &r.alpha);
    let fo = dam_break_front(&setup, ao);
    let fnat = dam_break_front(&setup, an);
    let dprgh = of.p().iter().zip(&r.p).map(|(a, b)| (a - of.p_ref() - b).abs()).fold(0.0, f64::max);
    eprintln!("t = {} ({} s wall interFoam): alpha max diff plugin {d_of:.3e} native {d_nat:.3e}; front interFoam {fi:.5} plugin {fo:.5} native {fnat:.5}; p diff {dprgh:.3e}", r.time, r.wall_s);
    assert!(d_of < 1e-3);
}
