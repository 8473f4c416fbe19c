//! (d) Mesh convergence in the manner of thesis Table 6-3 (Eqs. 6.1-6.2): three O-grids of the
//! Ch. 6 sample with Table 6-3's cell lengths, Set II heavy oil, 3e-4 s at Δt = 1e-6 s.
//! Compared against the medium mesh (self-convergence): the fine-medium differences of the
//! mean and maximum velocity on the z = 4.8 mm layer are smaller than the coarse-medium ones,
//! and the mean differs by less than 5 %. Takes ~40 s in release.
use grit::validate::fluid::*;

#[test]
fn mesh_convergence_table_6_3() {
    let r = mesh_convergence(&MeshConvergenceSetup::default()).unwrap();
    for c in &r.checks {
        assert!(
            c.pass != Some(false),
            "{}: measured {} reference {} ({})",
            c.name,
            c.measured,
            c.reference,
            c.note
        );
    }
    assert_eq!(r.runs.len(), 3);
    assert!(r.runs[0].n_cells > r.runs[1].n_cells && r.runs[1].n_cells > r.runs[2].n_cells);
    // Eq. 6.3 Courant numbers are reported and far below 1 at these velocities.
    assert!(r
        .runs
        .iter()
        .all(|m| m.courant_max > 0.0 && m.courant_max < 1e-3));
}
