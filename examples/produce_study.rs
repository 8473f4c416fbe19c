//! Why a mini produce stage does (or does not) produce sand: the perforated sample is prepared
//! once and cached as a DEM snapshot, then the case's produce stage runs on it with the
//! diagnostics printed every 1/20 of the run: top wall height and stress, the grains in the
//! hole's column and their largest rise above the top surface, the produced count, the fluid
//! forces against grain weight (coupling.csv's columns), fluid and grain speeds.
//! Usage: cargo run --release --example produce_study -- [CASE [STEPS [SNAPSHOT]]]
//! (defaults: cases/mini/water.toml, the stage's duration, runs/mini-perforated.snap). The
//! snapshot is read whenever the file exists: the three mini cases share their dry stages
//! (examples/mini_sets.rs checks it), so one serves them all; delete it after changing them.
//! GRIT_DDT=0|1, GRIT_RATE=solid_flux|positions and GRIT_VF=centre|divided override
//! fluid.ddt_void_fraction, fluid.void_fraction_rate and fluid.void_fraction;
//! GRIT_OVERBURDEN=Pa|none and GRIT_SERVO_GAIN=m/s override the stage's overburden_stress and
//! servo_gain.
use grit::case::{Case, Stage};
use grit::dem::snapshot;
use grit::dem::DemBackend;
use grit::run::production::{prepare, Production};
use std::f64::consts::PI;
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let file = args
        .get(1)
        .cloned()
        .unwrap_or("cases/mini/water.toml".into());
    let snap = PathBuf::from(
        args.get(3)
            .cloned()
            .unwrap_or("runs/mini-perforated.snap".into()),
    );
    let case = Case::load(file.as_ref()).unwrap();
    let mut dem = if snap.exists() {
        snapshot::load(&snap).unwrap()
    } else {
        let opts = grit::run::RunOptions {
            out: "runs/study-prepare".into(),
            threads: 0,
            progress: false,
            quiet: true,
        };
        let t0 = Instant::now();
        let p = prepare(&case, &file, &opts).unwrap();
        eprintln!("prepared in {:.1} s", t0.elapsed().as_secs_f64());
        std::fs::create_dir_all(snap.parent().unwrap()).unwrap();
        snapshot::save(&p.dem, &snap).unwrap();
        p.dem
    };
    let mut stage = case
        .stages
        .iter()
        .find_map(|s| match s {
            Stage::Produce(p) => Some(p.clone()),
            _ => None,
        })
        .unwrap();
    let mut fc = case.fluid.clone().unwrap();
    if let Ok(v) = std::env::var("GRIT_DDT") {
        fc.ddt_void_fraction = v == "1";
    }
    if let Ok(v) = std::env::var("GRIT_RATE") {
        fc.void_fraction_rate = v;
    }
    if let Ok(v) = std::env::var("GRIT_VF") {
        fc.void_fraction = v;
    }
    if let Ok(v) = std::env::var("GRIT_OVERBURDEN") {
        stage.overburden_stress = v.parse().ok();
    }
    if let Ok(v) = std::env::var("GRIT_SERVO_GAIN") {
        stage.servo_gain = v.parse().expect("GRIT_SERVO_GAIN in m/s");
    }
    if let Some(dt) = stage.dem_dt {
        dem.dt = dt;
    }
    let steps: u64 = args
        .get(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or_else(|| (stage.duration.unwrap() / dem.dt).round() as u64);
    let mut st = grit::dem::NativeStage::new(dem);
    let (mut prod, warnings) = Production::new(&case, &fc, &stage, &mut st).unwrap();
    for w in warnings {
        eprintln!("warning: {w}");
    }
    let top = st.dem.walls.top.clone().unwrap();
    let (z0, hole) = (top.z, top.hole_radius);
    println!(
        "{file}: {} grains, top wall z {z0:.4e} m, hole r {hole:.3e} m, {steps} steps of {:.1e} s, overburden {:?}, ddt {} ({}), {}",
        st.dem.particles.len(),
        st.dem.dt,
        stage.overburden_stress,
        fc.ddt_void_fraction,
        fc.void_fraction_rate,
        fc.void_fraction
    );
    println!("    t[ms]  dz_wall[um] stress[MPa] n_col  max_rise[d] produced deleted  u_max[m/s] u_jet[m/s] vp_mean[m/s] drag/W_mean uplift/W_max");
    let t0 = Instant::now();
    let every = (steps / 20).max(1);
    let r_case = case_radius(&case);
    // The diagnostics after each 1/20's bookkeeping and coupling, and at the end.
    let run = prod.run(&mut st, steps, |step, _, prod, dem| {
        if step % every == 0 {
            print_row(step, prod, dem, z0, r_case);
        }
    });
    match run {
        Ok(()) => print_row(steps, &prod, &st, z0, r_case),
        Err(e) => println!("ERROR: {e}"),
    }
    // The highest grains over the hole: what holds them.
    let counts = st.dem.counts();
    let p = &st.dem.particles;
    let t = st.dem.walls.top.as_ref().unwrap();
    let g = grit::vec3::norm(st.dem.gravity);
    let mut col: Vec<usize> = (0..p.len())
        .filter(|&i| (p.x[i][0].powi(2) + p.x[i][1].powi(2)).sqrt() < t.hole_radius + p.r[i])
        .collect();
    col.sort_by(|&a, &b| p.x[b][2].total_cmp(&p.x[a][2]));
    println!("highest grains over the hole: rise[d] rho[hole r] d[mm] n_b n_c |v|[m/s] F_fluid,z/W F_total,z/W");
    for &i in col.iter().take(12) {
        let w = p.m[i] * g;
        println!(
            "  {:8.3} {:6.3} {:6.3} {:3} {:3} {:10.3e} {:10.3e} {:10.3e}",
            (p.x[i][2] - t.z) / (2.0 * p.r[i]),
            (p.x[i][0].powi(2) + p.x[i][1].powi(2)).sqrt() / t.hole_radius,
            2e3 * p.r[i],
            counts.n_b[i],
            counts.n_c[i],
            grit::vec3::norm(p.v[i]),
            p.f_ext[i][2] / w,
            p.f[i][2] / w
        );
    }
    let row = prod.sand_row(&st);
    println!(
        "produced {} ({:.4} mg), deleted {}, ever {}; per class {:?}; {:.1} s",
        row.produced,
        row.produced_mass * 1e6,
        row.deleted,
        row.ever_produced,
        row.class_count,
        t0.elapsed().as_secs_f64()
    );
}

/// One line of the diagnostics at stage step `step` (top wall at `z0` at the start of the stage,
/// sample radius `r_case`).
fn print_row(step: u64, prod: &Production, dem: &dyn DemBackend, z0: f64, r_case: f64) {
    let (x, r) = (dem.positions(), dem.radii());
    let (z_top, hole) = (dem.top_z().unwrap(), dem.top_hole_radius());
    let mut n_col = 0;
    let mut rise = f64::NEG_INFINITY;
    for i in 0..x.len() {
        if (x[i][0].powi(2) + x[i][1].powi(2)).sqrt() < hole {
            n_col += 1;
            rise = rise.max((x[i][2] - z_top) / (2.0 * r[i]));
        }
    }
    let s = prod.last_sample;
    let row = prod.sand_row(dem);
    println!(
        "{:9.4} {:10.3} {:10.4} {:6} {:10.3} {:8} {:7} {:11.3e} {:10.3e} {:11.3e} {:11.3e} {:11.3e}",
        (step as f64) * dem.dt() * 1e3,
        (z_top - z0) * 1e6,
        dem.top_force() / (PI * (r_case.powi(2) - hole.powi(2))) / 1e6,
        n_col,
        rise,
        row.produced,
        row.deleted,
        s.u_max,
        s.jet_velocity,
        s.mean_particle_velocity,
        s.mean_drag_over_weight,
        s.max_uplift_over_weight
    );
}

fn case_radius(case: &Case) -> f64 {
    match case.container {
        grit::case::Container::Cylinder { diameter, .. } => diameter / 2.0,
        _ => unreachable!("produce needs a cylinder"),
    }
}
