//! A Table 7-2 case on the sample mesh with the fluid alone: a fixed bed (no DEM) whose drag
//! follows the mixture viscosity cell by cell, Set III/IV inflow from the side wall, outlet at
//! the centre of the top. Reports breakthrough time, final water/oil cut and M.
//!
//! cargo run --release [--features openfoam] --example table_7_2 -- CASE [options]
//!   CASE: CO2-W | W-HO | CO2-HO (two-phase cases of Table 7-2)
//!   --backend native|openfoam   (default native)
//!   --cells N      O-grid cells (default 2344, the thesis's Set III/IV mesh)
//!   --t-end T      physical time [s] (default 0.03)
//!   --dt DT        fluid time step [s] (default 1e-5)
//!   --eps E        bed void fraction (default 0.37, Sec. 7.3.1)
//!   --csv FILE     write the outlet cut history
use grit::fluid::vof::NativeVof;
use grit::fluid::vof_cuts::{mobility_ratio_dynamic, table_7_2, water_and_oil_cut, OutletCuts};
use grit::fluid::vof_setup::{FluidSetup, Phases, VofBackend};
use grit::fluid::{sample_bcs, CouplingFields, PisoControls};
use grit::mesh::OGridParams;

fn arg<T: std::str::FromStr>(args: &[String], key: &str, default: T) -> T {
    args.iter()
        .position(|a| a == key)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).cloned().unwrap_or_else(|| "CO2-W".into());
    let case = table_7_2()
        .into_iter()
        .find(|c| c.name == name)
        .ok_or_else(|| anyhow::anyhow!("no Table 7-2 case {name}"))?;
    let backend: String = arg(&args, "--backend", "native".to_string());
    let cells: usize = arg(&args, "--cells", 2344);
    let t_end: f64 = arg(&args, "--t-end", 0.03);
    let dt: f64 = arg(&args, "--dt", 1e-5);
    let eps: f64 = arg(&args, "--eps", 0.37);
    let csv: Option<String> = args
        .iter()
        .position(|a| a == "--csv")
        .and_then(|i| args.get(i + 1).cloned());
    // Heights of Sec. 7.2.1: 5.826 mm at 3 MPa, 5.727 mm at 5.9 MPa.
    let h = if case.overburden < 4e6 {
        5.826e-3
    } else {
        5.727e-3
    };
    let mesh = OGridParams::with_target_cells(15.12e-3, h, 0.7e-3, cells).build()?;
    let bcs = sample_bcs(&mesh, case.u_in, case.p_reservoir)?;
    let n = mesh.n_cells();
    let ctl = PisoControls {
        dt,
        ..Default::default()
    };
    let phases = case.phases();
    let mut setup = FluidSetup::new(mesh, phases.clone(), bcs, ctl);
    setup.alpha0 = Some(vec![0.0; n]);
    let mut f: Box<dyn VofBackend> = match backend.as_str() {
        "native" => Box::new(NativeVof::new(&setup)?),
        #[cfg(feature = "openfoam")]
        "openfoam" => Box::new(grit::openfoam::OpenFoamFluid::new(&setup, None)?),
        b => anyhow::bail!("backend {b} (openfoam needs --features openfoam)"),
    };
    // Fixed bed, Ergun's viscous term with the cell's mixture viscosity (model A:
    // eps grad p = -K_sl U with U interstitial): K_sl = 150 mu (1-eps)^2 / (eps d^2).
    let d50 = 0.227e-3;
    let ksl_of = |mu: f64| 150.0 * mu * (1.0 - eps).powi(2) / (eps * d50 * d50);
    let mut cf = CouplingFields::uniform(n, eps, 0.0);
    let names = match &phases {
        Phases::Two(t) => [t.names[0].clone(), t.names[1].clone()],
        Phases::One(_) => [case.injected.0.to_string(), case.injected.0.to_string()],
    };
    let mut cuts = OutletCuts::new("outlet");
    let t0 = std::time::Instant::now();
    let mut last = None;
    let mut next_print = 0.0;
    while f.time() < t_end - 0.5 * dt {
        for (c, k) in cf.ksl.iter_mut().enumerate() {
            *k = ksl_of(f.mu_cells()[c]);
        }
        f.step(&cf)?;
        let s = cuts.sample(f.as_ref())?;
        if f.time() >= next_print {
            let (wc, oc) = water_and_oil_cut([&names[0], &names[1]], s.cut1);
            eprintln!(
                "t = {:.5} s  {}-cut {:.4}  WC {:.4}  OC {:.4}  outlet-cell alpha {:.4}  Co {:.3}",
                f.time(),
                names[0],
                s.cut1,
                wc,
                oc,
                s.alpha1_outlet_cells,
                f.last_report().courant_flux_max
            );
            next_print += t_end / 20.0;
        }
        last = Some(s);
    }
    let wall = t0.elapsed().as_secs_f64();
    let s = last.expect("at least one step");
    let (wc, oc) = water_and_oil_cut([&names[0], &names[1]], s.cut1);
    println!(
        "case {} ({backend}, {n} cells, dt {dt:e}, eps {eps}): t = {:.4} s",
        case.name,
        f.time()
    );
    println!(
        "  M (thesis, nu_d/nu_i) = {:.4}; mu_d/mu_i = {:.4}",
        case.mobility_ratio(),
        mobility_ratio_dynamic(case.injected.1, case.reservoir.1)
    );
    match cuts.breakthrough(0.01) {
        Some(t) => println!(
            "  breakthrough of {} (1 % of the produced fluid): {t:.5} s",
            names[0]
        ),
        None => println!("  no breakthrough of {} by t = {:.4} s", names[0], f.time()),
    }
    let (tot, p1) = cuts.cumulative();
    println!(
        "  final: WC {wc:.4}, OC {oc:.4}; cumulative {}-fraction {:.4}; {:.1} ms/step",
        names[0],
        p1 / tot,
        wall / cuts.samples.len() as f64 * 1e3
    );
    if let Some(path) = csv {
        std::fs::write(&path, cuts.to_csv([&names[0], &names[1]]))?;
        println!("  cut history: {path}");
    }
    Ok(())
}
