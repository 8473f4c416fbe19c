//! The DEM alone, native and LIGGGHTS, from the start `grit validate coupled --from` makes
//! (a prepared sample's grains, contacts formed afresh, cemented, broken bonds set Hertz):
//! the force and velocity of one grain and the top wall's force at each of 30 steps of 1e-8 s,
//! side by side. Finds where a backend difference of the check starts, without the fluid.
//!
//!     cargo run --release --features liggghts --example trace_start -- RUN_DIR CASE GRAIN_ID RANKS
use grit::case::Stage;
use grit::case::{Case, DemEngine};
use grit::validate::coupled as v;
use std::path::Path;

const STEPS: usize = 30;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 5 {
        eprintln!("usage: trace_start RUN_DIR CASE GRAIN_ID RANKS");
        std::process::exit(2);
    }
    let (id, ranks): (u64, usize) = (a[3].parse().unwrap(), a[4].parse().unwrap());
    let c = grit::run::checkpoint::load_sample(Path::new(&a[1])).unwrap();
    let mut case = Case::load(Path::new(&a[2])).unwrap();
    case.backend.dem_ranks = ranks;
    let dt = case.stages.iter().find_map(|s| match s {
        Stage::Produce(p) => p.dem_dt,
        _ => None,
    });
    let dem = grit::dem::NativeStage::from_state(&c.backend).unwrap().dem;
    let start = v::Start::of(case.case.seed, dem).unwrap();
    let dir = std::env::temp_dir().join("grit-trace-start");
    let mut runs = Vec::new();
    for e in [DemEngine::Native, DemEngine::Liggghts] {
        let (mut d, _) = v::started(e, &case, &start, dt, &dir).unwrap();
        let mut rows = Vec::new();
        for _ in 0..STEPS {
            d.run(1).unwrap();
            let k = d.ids().iter().position(|&i| i == id).unwrap();
            rows.push((d.step(), d.forces()[k], d.velocities()[k], d.top_force()));
        }
        runs.push(rows);
    }
    println!("step | force on the grain [N], native | LIGGGHTS | v_z native - LIGGGHTS [m/s] | top wall force [N], native, LIGGGHTS");
    for (&(step, fa, va, ta), &(_, fb, vb, tb)) in runs[0].iter().zip(&runs[1]) {
        println!(
            "{step:3} | {:+.6e} {:+.6e} {:+.6e} | {:+.6e} {:+.6e} {:+.6e} | {:.3e} | {ta:.6e} {tb:.6e}",
            fa[0], fa[1], fa[2], fb[0], fb[1], fb[2], va[2] - vb[2]
        );
    }
}
