//! Seconds per particle-step of Debian's LIGGGHTS with the WCM (liggghts-ext), one core:
//! a simple-cubic block of touching spheres (every neighbour in JKR contact, then all bonded).
//! `cargo run --release --features liggghts --example liggghts_timing -- [N_PER_SIDE] [STEPS]`
use grit::liggghts::LiggghtsDem;
use std::time::Instant;

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("integer"))
        .collect();
    let n = *args.first().unwrap_or(&12);
    let steps = *args.get(1).unwrap_or(&1000) as u64;
    let d = 2e-4;
    let a = 0.99999 * d; // lattice spacing: overlap 2 nm
    let len = n as f64 * a;
    let cmds: Vec<String> = vec![
        "atom_style granular".into(),
        "atom_modify map array".into(),
        "boundary f f f".into(),
        "newton off".into(),
        "communicate single vel yes".into(),
        "units si".into(),
        "hard_particles yes".into(),
        format!(
            "region domain block {:e} {:e} {:e} {:e} {:e} {:e} units box",
            -a,
            len + a,
            -a,
            len + a,
            -a,
            len + a
        ),
        "create_box 1 domain".into(),
        "neighbor 2e-5 bin".into(),
        "neigh_modify delay 0".into(),
        "fix m1 all property/global youngsModulus peratomtype 7e10".into(),
        "fix m2 all property/global poissonsRatio peratomtype 0.3".into(),
        "fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5".into(),
        "fix m4 all property/global coefficientFriction peratomtypepair 1 0.3".into(),
        "fix m5 all property/global surfaceEnergy peratomtypepair 1 40".into(),
        grit::liggghts::translate::PAIR_STYLE.into(),
        "pair_coeff * *".into(),
        "timestep 1e-8".into(),
        format!("lattice sc {a:e}"),
        format!("region blk block 0 {n} 0 {n} 0 {n} units lattice"),
        "create_atoms 1 region blk".into(),
        format!("set group all diameter {d:e} density 2500"),
        "fix integr all nve/sphere".into(),
        "fix grit_ext all external pf/callback 1 1".into(),
    ];
    let dir = std::env::temp_dir().join("grit-liggghts-timing");
    std::fs::create_dir_all(&dir).unwrap();
    let mut dem = LiggghtsDem::start(&dir.join("log.liggghts"), &cmds, 1).expect("LIGGGHTS start");
    let np = dem.ids().len();
    dem.advance(10).unwrap();
    for phase in ["jkr", "bonded"] {
        if phase == "bonded" {
            dem.cement().unwrap();
        }
        let t0 = Instant::now();
        dem.advance(steps).unwrap();
        let s = t0.elapsed().as_secs_f64();
        let c = dem.counts();
        let nb: u32 = c.n_b.iter().sum();
        let nc: u32 = c.n_c.iter().sum();
        println!(
            "{phase:7} {np} particles, {steps} steps: {s:.3} s, {:.3e} s per particle-step, contacts per particle: bonds {:.2}, other {:.2}",
            s / (np as f64 * steps as f64),
            nb as f64 / np as f64,
            nc as f64 / np as f64
        );
    }
    dem.close().unwrap();
}
