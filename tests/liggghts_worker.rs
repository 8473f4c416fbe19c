//! The LIGGGHTS backend as grit drives it, on one rank and on two (`mpirun -np 2`, the box
//! split at x = 0 so that the chains below cross the rank boundary): a LIGGGHTS error ends
//! only the worker and comes back as an error with LIGGGHTS's message and the stage;
//! external forces reach the atoms every step; cementation turns contacts into bonds and
//! the counts see it, across ranks too.
#![cfg(feature = "liggghts")]
use grit::liggghts::{translate::PAIR_STYLE, LiggghtsDem};

const RANKS: [usize; 2] = [1, 2];

fn deck(ranks: usize, extra: &[&str]) -> Vec<String> {
    let mut c: Vec<String> = [
        "atom_style granular",
        "atom_modify map array",
        "boundary f f f",
        "newton off",
        "communicate single vel yes",
        "units si",
        "hard_particles yes",
        "region domain block -0.002 0.002 -0.002 0.002 -0.002 0.002 units box",
        if ranks > 1 {
            "processors * 1 1"
        } else {
            "# one rank"
        },
        "create_box 1 domain",
        "neighbor 2e-5 bin",
        "neigh_modify delay 0",
        "fix m1 all property/global youngsModulus peratomtype 7e10",
        "fix m2 all property/global poissonsRatio peratomtype 0.3",
        "fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5",
        "fix m4 all property/global coefficientFriction peratomtypepair 1 0.3",
        "fix m5 all property/global surfaceEnergy peratomtypepair 1 40",
        PAIR_STYLE,
        "pair_coeff * *",
        "timestep 1e-9",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    c.extend(extra.iter().map(|s| s.to_string()));
    c
}

#[test]
fn liggghts_error_is_reported_and_grit_lives_on() {
    for ranks in RANKS {
        liggghts_error_on(ranks);
    }
}

fn liggghts_error_on(ranks: usize) {
    let d = tempfile::tempdir().unwrap();
    let log = d.path().join("log.liggghts");
    let cmds = deck(ranks, &["create_atoms 1 single 0 0 0 units box"]);
    let mut dem = LiggghtsDem::start(&log, &cmds, ranks).unwrap();
    dem.set_stage("settle");
    let err = dem
        .commands(&["fix bad all nosuchfixstyle 1".to_string()])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("ERROR") && err.contains("nosuchfixstyle"),
        "{err}"
    );
    assert!(err.contains("stage 'settle'"), "{err}");
    assert!(err.contains("log.liggghts"), "{err}");
    // the log written so far is kept (read lossily: LIGGGHTS 3.8 sometimes prints a freed
    // string after its ERROR line)
    let text = String::from_utf8_lossy(&std::fs::read(&log).unwrap()).into_owned();
    assert!(text.contains("create_atoms"), "{text}");
    // and the dead worker gives errors, not hangs
    assert!(dem.advance(1).is_err());
}

#[test]
fn external_forces_are_applied_every_step() {
    for ranks in RANKS {
        external_forces_on(ranks);
    }
}

fn external_forces_on(ranks: usize) {
    let d = tempfile::tempdir().unwrap();
    let mut dem = LiggghtsDem::start(
        &d.path().join("log"),
        &deck(
            ranks,
            &[
                "create_atoms 1 single -0.001 0 0 units box",
                "create_atoms 1 single 0.001 0 0 units box",
                "set atom * diameter 2e-4 density 2500",
                "fix integr all nve/sphere",
                "fix grit_ext all external pf/callback 1 1",
            ],
        ),
        ranks,
    )
    .unwrap();
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-12;
    dem.set_external_forces(&[[1e-6, 0.0, 0.0], [0.0, 0.0, -2e-6]])
        .unwrap();
    dem.advance(1000).unwrap();
    dem.advance(1000).unwrap();
    let t = 2000.0 * 1e-9;
    assert!((dem.time() - t).abs() < 1e-15);
    let v = dem.velocities();
    // constant force under velocity Verlet: v = F t / m exactly (up to round-off)
    assert!(
        (v[0][0] - 1e-6 * t / m).abs() < 1e-9 * (1e-6 * t / m),
        "{:?}",
        v[0]
    );
    assert!(
        (v[1][2] + 2e-6 * t / m).abs() < 1e-9 * (2e-6 * t / m),
        "{:?}",
        v[1]
    );
    dem.close().unwrap();
}

#[test]
fn cementation_makes_bonds_that_break_under_pull() {
    for ranks in RANKS {
        bonds_break_on(ranks);
    }
}

fn bonds_break_on(ranks: usize) {
    let d = tempfile::tempdir().unwrap();
    // a chain of three touching spheres (overlap 1e-8 m) across x = 0, no gravity
    let mut dem = LiggghtsDem::start(
        &d.path().join("log"),
        &deck(
            ranks,
            &[
                "create_atoms 1 single -1e-4 0 0 units box",
                "create_atoms 1 single 0.9999e-4 0 0 units box",
                "create_atoms 1 single 2.9998e-4 0 0 units box",
                "create_atoms 1 single 0.001 0.001 0.001 units box",
                "set atom * diameter 2e-4 density 2500",
                "fix integr all nve/sphere",
                "fix grit_ext all external pf/callback 1 1",
            ],
        ),
        ranks,
    )
    .unwrap();
    dem.advance(10).unwrap();
    let log = std::fs::read_to_string(d.path().join("log")).unwrap();
    assert!(
        log.contains(&format!("{ranks} by 1 by 1 MPI processor grid")),
        "{log}"
    );
    let c = dem.counts();
    assert_eq!(
        (c.n_c.clone(), c.n_b.clone()),
        (vec![1, 2, 1, 0], vec![0, 0, 0, 0]),
        "JKR contacts before cementation"
    );
    dem.cement().unwrap();
    let c = dem.counts();
    assert_eq!(
        (c.n_c.clone(), c.n_b.clone()),
        (vec![0, 0, 0, 0], vec![1, 2, 1, 0]),
        "bonds after cementation"
    );
    // pull the last sphere away far beyond the pull-off force 1.5 pi w R* = 9.4e-3 N
    dem.set_external_forces(&[[0.0; 3], [0.0; 3], [0.05, 0.0, 0.0], [0.0; 3]])
        .unwrap();
    dem.advance(3000).unwrap();
    let c = dem.counts();
    assert_eq!(c.n_b[2], 0, "the pulled bond broke: {c:?}");
    assert_eq!(c.n_b[0], 1, "the other bond held: {c:?}");
    dem.close().unwrap();
}

fn chain(ranks: usize) -> Vec<String> {
    deck(
        ranks,
        &[
            "create_atoms 1 single -1e-4 0 0 units box",
            "create_atoms 1 single 0.9999e-4 0 0 units box",
            "create_atoms 1 single 2.9998e-4 0 0 units box",
            "set atom * diameter 2e-4 density 2500",
            "fix integr all nve/sphere",
        ],
    )
}

#[test]
fn cementation_from_the_deck() {
    for ranks in RANKS {
        deck_cementation_on(ranks);
    }
}

fn deck_cementation_on(ranks: usize) {
    let d = tempfile::tempdir().unwrap();
    let mut dem = LiggghtsDem::start(&d.path().join("log"), &chain(ranks), ranks).unwrap();
    dem.advance(10).unwrap();
    assert_eq!(dem.counts().n_c, vec![1, 2, 1]);
    dem.commands(&[grit::liggghts::export::CEMENT_COMMAND.to_string()])
        .unwrap();
    dem.advance(1).unwrap();
    let c = dem.counts();
    assert_eq!((c.n_b, c.n_c), (vec![1, 2, 1], vec![0, 0, 0]));
    dem.close().unwrap();
}

#[test]
fn exported_deck_runs_in_stock_liggghts() {
    let d = tempfile::tempdir().unwrap();
    let mut cmds = chain(1);
    cmds.push("fix grit_ext all external pf/callback 1 1".into());
    cmds.push("run 100".into());
    cmds.push(grit::liggghts::export::CEMENT_COMMAND.into());
    cmds.push("run 100".into());
    let launcher = grit::liggghts::export::export_deck(d.path(), "chain", &cmds).unwrap();
    let out = std::process::Command::new(&launcher)
        .arg("-echo")
        .arg("none")
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && !log.contains("ERROR"),
        "{log}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        log.contains("Loop time") && log.contains("100 steps with 3 atoms"),
        "{log}"
    );
}
