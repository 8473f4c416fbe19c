//! Stability study of the coupled stage on the mini water sample: prepare once, relax dry,
//! then short coupled runs with the void-fraction model and the ∂ε/∂t switch varied.
//! Usage: cargo run --release --example produce_variants [-- RELAX_STEPS RUN_STEPS]
use grit::case::{Case, Stage};
use grit::run::driver::produce::{prepare, Production};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let relax: u64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(20000);
    let steps: u64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(20000);
    let case = Case::load("cases/mini/water.toml".as_ref()).unwrap();
    let opts = grit::run::RunOptions {
        out: "/tmp/variants-prep".into(),
        threads: 0,
        progress: false,
        quiet: true,
    };
    let mut prepared = prepare(&case, "mini water", &opts).unwrap();
    let rms = |d: &grit::dem::NativeDem| {
        let v = &d.particles.v;
        (v.iter()
            .map(|v| v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            .sum::<f64>()
            / v.len() as f64)
            .sqrt()
    };
    println!("after perforate: rms {:.3e} m/s", rms(&prepared.dem));
    for k in 0..relax {
        prepared.dem.advance_one();
        if (k + 1) % 5000 == 0 {
            println!("dry relax {}: rms {:.3e} m/s", k + 1, rms(&prepared.dem));
        }
    }
    let stage = case
        .stages
        .iter()
        .find_map(|s| match s {
            Stage::Produce(p) => Some(p.clone()),
            _ => None,
        })
        .unwrap();
    for (vf, ddt) in [
        ("centre", true),
        ("divided", true),
        ("centre", false),
        ("divided", false),
    ] {
        let mut fc = case.fluid.clone().unwrap();
        fc.void_fraction = vf.into();
        fc.ddt_void_fraction = ddt;
        let mut dem = prepared.dem.clone();
        let (mut prod, _) = Production::new(&case, &fc, &stage, &mut dem).unwrap();
        let mut line = format!("{vf:>8} ddt {ddt:>5}:");
        for step in 0..steps {
            if let Err(e) = prod.before_step(&mut dem, step) {
                line.push_str(&format!(" ERR {e}"));
                break;
            }
            if step % (steps / 5) == 0 {
                let s = prod.last_sample;
                line.push_str(&format!(
                    " | vp {:.2e} u_max {:.2e} Fd {:.1e} Fp {:.1e}",
                    s.mean_particle_velocity, s.u_max, s.mean_drag, s.mean_pressure
                ));
            }
            dem.advance_one();
        }
        let s = prod.sand_row(&dem);
        println!(
            "{line} | rms end {:.2e}, produced {} deleted {}",
            rms(&dem),
            s.produced,
            s.deleted
        );
    }
}
