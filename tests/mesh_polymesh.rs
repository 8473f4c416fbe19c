//! polyMesh geometry, the O-grid generator, ASCII round trip and the Eq. 3.22 check.
//! References: exact volumes of boxes, the cylinder volume pi R^2 H (polygonal approximation
//! error bounded analytically), conservation (closed cells), and the written/read mesh itself.
#![allow(clippy::identity_op)] // written to mirror the mesh/equation layout
use grit::mesh::*;
use std::f64::consts::PI;

/// A box mesh: each cell volume and centre is exact, cells are closed, faces upper-triangular.
#[test]
fn box_geometry_is_exact() {
    let m = box_mesh([0.0, 0.0, 0.0], [2.0, 1.0, 0.5], [4, 2, 3]).unwrap();
    assert_eq!(m.n_cells(), 24);
    let v = 2.0 * 1.0 * 0.5 / 24.0;
    for c in 0..m.n_cells() {
        assert!((m.cell_volumes[c] - v).abs() < 1e-14);
    }
    assert!(m.max_open_cell() < 1e-14);
    assert!(m.upper_triangular);
    assert_eq!(m.n_internal_faces(), 3 * 2 * 3 + 4 * 1 * 3 + 4 * 2 * 2);
    assert!((m.patch_area("xmin") - 0.5).abs() < 1e-14);
}

/// The default O-grid has 3920 cells (thesis Ch. 5.3), is closed, and its volume matches the
/// polygonal cylinder: the side is a 4 n_core-gon, whose area is below pi R^2 by at most
/// 1 - sin(2 pi/N)/(2 pi/N).
#[test]
fn ogrid_3920_cells_volume_and_patches() {
    let p = OGridParams::default();
    let m = p.build().unwrap();
    assert_eq!(m.n_cells(), 3920);
    assert_eq!(p.n_cells(), 3920);
    let r = 0.5 * p.diameter;
    let exact = PI * r * r * p.height;
    let ntheta = (4 * p.n_core) as f64;
    let poly = 0.5 * ntheta * r * r * (2.0 * PI / ntheta).sin() * p.height;
    let vol = m.total_volume();
    assert!(
        vol <= exact && vol >= poly * (1.0 - 1e-12),
        "vol {vol} exact {exact} polygon {poly}"
    );
    assert!(
        (vol - poly).abs() / poly < 1e-12,
        "volume {vol} vs inscribed polygon {poly}"
    );
    assert!(m.max_open_cell() < 1e-12);
    assert!(m.upper_triangular);
    for name in ["inlet", "outlet", "top", "bottom"] {
        assert!(
            m.patch(name).map(|p| p.size > 0).unwrap_or(false),
            "patch {name}"
        );
    }
    let side = ntheta * 2.0 * r * (PI / ntheta).sin() * p.height;
    assert!((m.patch_area("inlet") - side).abs() / side < 1e-12);
    let top = m.patch_area("outlet") + m.patch_area("top");
    assert!((top - poly / p.height).abs() / top < 1e-12);
    assert!(m.cell_volumes.iter().all(|&v| v > 0.0));
    assert!(
        m.max_non_orthogonality() < 45.0,
        "non-orthogonality {}",
        m.max_non_orthogonality()
    );
}

#[test]
fn ogrid_target_cell_counts() {
    for target in [3920usize, 2344] {
        let p = OGridParams::with_target_cells(15.12e-3, 6.008e-3, 0.7e-3, target);
        let miss = p.n_cells().abs_diff(target) as f64 / target as f64;
        assert!(miss < 0.02, "target {target} got {}", p.n_cells());
        let m = p.build().unwrap();
        assert_eq!(m.n_cells(), p.n_cells());
    }
}

#[test]
fn annulus_volume_and_radii() {
    let p = AnnulusParams::default();
    let m = p.build().unwrap();
    let r = 0.5 * p.diameter;
    let nt = p.n_theta as f64;
    let poly = 0.5 * nt * (2.0 * PI / nt).sin() * (r * r - p.r_inner * p.r_inner) * p.height;
    assert!((m.total_volume() - poly).abs() / poly < 1e-12);
    assert!(m.max_open_cell() < 1e-12);
    assert_eq!(m.n_cells(), p.n_theta * p.n_radial * p.n_z);
}

/// Write, read back: identical lists and geometry.
#[test]
fn poly_mesh_ascii_round_trip() {
    let m = OGridParams {
        n_core: 4,
        n_transition: 2,
        n_outer: 3,
        n_z: 2,
        ..Default::default()
    }
    .build()
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let pm = dir.path().join("constant/polyMesh");
    write_poly_mesh(&m, &pm).unwrap();
    let r = read_poly_mesh(&pm).unwrap();
    assert_eq!(r.faces, m.faces);
    assert_eq!(r.owner, m.owner);
    assert_eq!(r.neighbour, m.neighbour);
    assert_eq!(r.patches, m.patches);
    for (a, b) in r.points.iter().zip(&m.points) {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() <= 1e-15 * b[k].abs().max(1e-3));
        }
    }
    for c in 0..m.n_cells() {
        assert!((r.cell_volumes[c] - m.cell_volumes[c]).abs() < 1e-12 * m.cell_volumes[c]);
    }
}

/// Eq. 3.22 with the thesis numbers: dx = 3.98e-4 m, D50 = 0.227 mm gives 1.75 (< 3): violated;
/// the message names dx, d_p and the ratio.
#[test]
fn eq_3_22_check_reports_numbers() {
    let c = CellSizeCheck::from_lengths(3.98e-4, 3.98e-4, 0.227e-3);
    assert_eq!(c.verdict, CellSizeVerdict::Violated);
    let msg = c.to_string();
    assert!(
        msg.contains("3.980e-4") && msg.contains("2.270e-4") && msg.contains("1.75"),
        "{msg}"
    );
    assert!(c.clone().into_result().is_err());
    let ok = CellSizeCheck::from_lengths(1e-3, 1e-3, 0.2e-3);
    assert!(ok.ok());
    let warn = CellSizeCheck::from_lengths(0.5e-3, 1e-3, 0.2e-3);
    assert_eq!(warn.verdict, CellSizeVerdict::SmallestCellsViolate);
}
