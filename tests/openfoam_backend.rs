//! The OpenFOAM plugin against the native solvers and Debian's interFoam (issue 5 item 4,
//! reduced sizes). Feature `openfoam`; needs Debian's openfoam/libopenfoam
//! (1912.200626-1+b1) and the headers of scripts/fetch-openfoam-headers.sh.
#![cfg(feature = "openfoam")]
use grit::fluid::vof_setup::{FluidSetup, Phases};
use grit::fluid::{
    CouplingFields, FluidBackend, FluidBc, FluidProps, NativeFluid, PisoControls, VoidFractionRate,
};
use grit::mesh::box_mesh;
use grit::openfoam::OpenFoamFluid;
use grit::validate::openfoam as validate;
use grit::validate::vof::VofValidationSize;
use grit::validate::{Check, Report};

fn assert_all_pass(name: &str, checks: Vec<Check>) {
    let r = Report {
        title: "OpenFOAM plugin against interFoam".into(),
        checks,
    };
    eprintln!("{name}:\n{r}");
    assert!(r.passed(), "{name}: a judged check failed:\n{r}");
}

#[test]
fn a_dam_break_plugin_and_native_match_stock_interfoam() {
    assert_all_pass(
        "dam break",
        validate::dam_break_checks(VofValidationSize::REDUCED).unwrap(),
    );
}

#[test]
fn b_c_porous_flood_plugin_matches_native_and_conserves() {
    assert_all_pass(
        "porous flood",
        validate::porous_checks(VofValidationSize::REDUCED).unwrap(),
    );
}

#[test]
fn d_one_phase_plugin_matches_native_piso() {
    assert_all_pass(
        "one phase",
        validate::one_phase_checks(VofValidationSize::REDUCED).unwrap(),
    );
}

/// Model A's solid-flux ∂ε/∂t (the shipped default) in the plugin against the native PISO on a
/// bed of moving grains whose ε changes every step, and the plugin's mixture-volume balance.
/// The effect the comparison must resolve (frozen ε vs solid flux) is printed with the checks.
#[test]
fn e_one_phase_solid_flux_ddt_eps_plugin_matches_native() {
    assert_all_pass(
        "solid-flux ddt(eps)",
        validate::solid_flux_checks(VofValidationSize::REDUCED).unwrap(),
    );
}

/// (f) The fixed bed's void-fraction steps (clear fluid on both sides) through the plugin and
/// the native PISO against the model-A balance computed without the solver.
#[test]
fn f_fixed_bed_void_fraction_steps_plugin_and_native_keep_the_balance() {
    assert_all_pass("void-fraction steps", validate::eps_step_checks().unwrap());
}

fn channel_setup(rate: VoidFractionRate) -> FluidSetup {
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
        void_fraction_rate: rate,
        ..Default::default()
    };
    FluidSetup::new(mesh, Phases::One(FluidProps::WATER), bcs, ctl)
}

/// Stage by stage through the trait, with a void fraction that changes every step (a bed
/// being eroded): the plugin tracks the native PISO to round-off, with ∂ε/∂t from the
/// difference of the exchanges and from the solid flux.
#[test]
fn one_phase_stages_with_moving_void_fraction() {
    for rate in [VoidFractionRate::Positions, VoidFractionRate::SolidFlux] {
        one_phase_stages(rate);
    }
}

fn one_phase_stages(rate: VoidFractionRate) {
    let setup = channel_setup(rate);
    let n = setup.mesh.n_cells();
    let mut nat = NativeFluid::new(
        setup.mesh.clone(),
        FluidProps::WATER,
        setup.bcs.clone(),
        setup.ctl,
    )
    .unwrap();
    let mut of = OpenFoamFluid::new(&setup, None).unwrap();
    for step in 0..20 {
        let mut cf = CouplingFields::uniform(n, 0.6, 2e6);
        for (c, x) in setup.mesh.cell_centres.iter().enumerate() {
            if x[0] > 2e-3 {
                cf.eps[c] = 0.45 + 0.002 * step as f64;
                cf.ksl[c] = 8e6;
                cf.u_p_avg[c] = [1e-4, 0.0, 0.0];
            }
        }
        for f in [&mut nat as &mut dyn FluidBackend, &mut of] {
            f.pre_solve(&cf).unwrap();
            f.momentum_predictor().unwrap();
            f.pressure_corrector().unwrap();
            f.post_solve().unwrap();
        }
    }
    let umax = nat.u().iter().map(|u| u[0].abs()).fold(0.0, f64::max);
    let du = nat
        .u()
        .iter()
        .zip(of.u())
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    let dp = nat
        .p()
        .iter()
        .zip(of.p())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let pmax = nat.p().iter().map(|p| (p - 1e5).abs()).fold(0.0, f64::max);
    eprintln!(
        "{rate:?}: dU {du:.3e} of {umax:.3e}, dp {dp:.3e} of {pmax:.3e}; continuity {:.2e} / {:.2e}",
        nat.last_report().continuity_error,
        of.last_report().continuity_error
    );
    assert!(du <= 1e-9 * umax);
    assert!(dp <= 1e-9 * pmax);
    assert!(of.last_report().continuity_error < 1e-10);
}

/// Errors come back as strings and the host process (and other open cases) survive.
#[test]
fn plugin_errors_are_reported_not_fatal() {
    let setup = channel_setup(VoidFractionRate::SolidFlux);
    let n = setup.mesh.n_cells();
    let mut of = OpenFoamFluid::new(&setup, None).unwrap();
    // Out-of-order stage: refused on the Rust side.
    assert!(of.pressure_corrector().is_err());
    // A wrong-length coupling field.
    assert!(of.pre_solve(&CouplingFields::clear(3)).is_err());
    // Cases with a dictionary OpenFOAM cannot use: each FatalIOError comes back as a message.
    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken");
    drop(OpenFoamFluid::new(&setup, Some(&broken)).unwrap());
    let props = broken.join("constant/gritProperties");
    let good = std::fs::read_to_string(&props).unwrap();
    let header =
        "FoamFile { version 2.0; format ascii; class dictionary; object gritProperties; }\n";
    for (text, expect) in [
        (header.to_string(), "twoPhase"),
        (
            good.replace(
                "voidFractionRate solidFlux",
                "voidFractionRate fromPositions",
            ),
            "voidFractionRate must be positions or solidFlux",
        ),
    ] {
        assert_ne!(text, good);
        std::fs::write(&props, text).unwrap();
        let msg = open_error(&broken);
        eprintln!("error from OpenFOAM: {msg}");
        assert!(msg.contains(expect), "{msg}");
    }
    // The first case still runs.
    of.step(&CouplingFields::uniform(n, 0.6, 1e6)).unwrap();
    assert!(of.u().iter().all(|u| u[0].is_finite()));
}

/// grit_of_create on a case that must fail: its error message.
fn open_error(case: &std::path::Path) -> String {
    let api = grit::openfoam::ffi::api().unwrap();
    let c = grit::openfoam::ffi::cstring(&case.to_string_lossy());
    let mut err = vec![0 as std::ffi::c_char; 1024];
    let h = {
        let _g = grit::openfoam::ffi::lock();
        // SAFETY: valid path and buffer.
        unsafe { (api.create)(c.as_ptr(), err.as_mut_ptr(), err.len() as i32) }
    };
    assert!(h.is_null(), "{} opened", case.display());
    // SAFETY: NUL-terminated by the plugin.
    unsafe { std::ffi::CStr::from_ptr(err.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}
