//! The produce stage: a short coupled run on a small explicit sample checks the conservation
//! laws (fluid reaction = -Σ particle drag at every coupling step; produced + remaining mass =
//! initial mass) and the produced/deleted bookkeeping; plus the case-key rules.
use grit::case::Case;
use std::f64::consts::PI;

const H: f64 = 2.0e-3;
const R_P: f64 = 0.1e-3;

/// A 4 mm x 2 mm cylinder with a loose lattice of 0.2 mm particles below the top wall, and
/// three particles in the outlet hole above it: A in the produced zone (2 d above the top),
/// B just under the deletion height (3.9 d) rising at 2 m/s, C below the produced height
/// (0.5 d).
fn case_text(phase: &str, n: u64, steps: u64, extra_fluid: &str) -> String {
    let mut list = String::new();
    let mut count = 0;
    let s = 0.26e-3;
    for k in 0..6 {
        for i in -7..=7 {
            for j in -7..=7 {
                let (x, y, z) = (i as f64 * s, j as f64 * s, 0.15e-3 + k as f64 * s);
                // Outside the tunnel (r > 0.45 mm) and inside the wall (r < 1.85 mm).
                let rho = (x * x + y * y).sqrt();
                if !(0.45e-3..=1.85e-3).contains(&rho) {
                    continue;
                }
                list.push_str(&format!(
                    "  {{ position = [{x:e}, {y:e}, {z:e}], radius = {R_P:e} }},\n"
                ));
                count += 1;
            }
        }
    }
    assert!(count > 150, "{count}");
    let d = 2.0 * R_P;
    for (x, y, h, vz) in [
        (0.0, 0.0, 2.0, 0.0),
        (0.21e-3, 0.0, 3.9, 2.0),
        (-0.21e-3, 0.0, 0.5, 0.0),
    ] {
        list.push_str(&format!(
            "  {{ position = [{x:e}, {y:e}, {:e}], radius = {R_P:e}, velocity = [0.0, 0.0, {vz}] }},\n",
            H + h * d
        ));
    }
    format!(
        r#"
[case]
name = "produce-test"

[material]
youngs_modulus = 7e10
poisson_ratio = 0.3
density = 2500.0
restitution = 0.5
friction = 0.3
surface_energy = 0.0

[particles]
list = [
{list}]

[container]
kind = "cylinder"
diameter = 4e-3
height = {H:e}

[dem]
dt = 1e-8

[[stages]]
kind = "produce"
steps = {steps}
series_every = 1

[fluid]
phase = "{phase}"
inlet_velocity = 5e-5
outlet_pressure = 1e6
outlet_radius = 0.35e-3
coupling_interval = {n}
{extra_fluid}

[fluid.mesh]
n_core = 3
n_transition = 1
n_outer = 2
n_z = 2
cell_check = "warn"
"#
    )
}

/// The rows of coupling.csv as numbers.
fn coupling_rows(out: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(out.join("coupling.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect()
}

fn run(text: &str) -> (serde_json::Value, std::path::PathBuf, tempfile::TempDir) {
    let (r, out, dir) = try_run(text);
    r.unwrap();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (s, out, dir)
}

#[test]
fn coupled_run_conserves_momentum_and_mass_and_counts_sand() {
    let steps = 1500;
    let n = 10;
    let (s, out, _dir) = run(&case_text("water", n, steps, ""));
    let p = &s["production"];
    let m_p = 2500.0 * 4.0 / 3.0 * PI * R_P.powi(3);
    // Bookkeeping: B rises 0.1 d = 20 um at 2 m/s (10 us, 1000 steps) and is deleted; A stays
    // in the produced zone; C never reaches it.
    let sand = &p["final_sand"];
    assert_eq!(sand["deleted"], 1, "{sand}");
    assert_eq!(sand["produced"], 2, "{sand}");
    assert_eq!(sand["ever_produced"], 2, "{sand}");
    let deleted_mass = sand["deleted_mass"].as_f64().unwrap();
    assert!((deleted_mass - m_p).abs() < 1e-12 * m_p);
    // Mass: remaining + deleted = initial, to round-off.
    let m0 = p["initial_mass"].as_f64().unwrap();
    let m1 = p["remaining_mass"].as_f64().unwrap();
    assert!(
        ((m1 + deleted_mass) - m0).abs() < 1e-12 * m0,
        "initial {m0:e}, remaining {m1:e} + deleted {deleted_mass:e}"
    );
    assert_eq!(
        p["remaining_particles"].as_u64().unwrap() + 1,
        p["initial_particles"].as_u64().unwrap()
    );
    // The exchange's bookkeeping: at every coupling step the fluid's drag source (K_sl and the
    // explicit part, at the exchange's U) is minus the particles' drag. It holds by the
    // implicit/explicit split's construction; the conservation law that can fail is
    // tests/momentum.rs (the wall pressure against the grains' drag).
    let balance = p["max_drag_balance"].as_f64().unwrap();
    assert!(balance < 1e-10, "drag balance {balance:e}");
    assert_eq!(p["coupling_steps"], steps / n);
    // The coupling series: one row per coupling step, finite, the fluid flowing out.
    let rows = coupling_rows(&out);
    assert_eq!(rows.len() as u64, steps / n);
    let last = rows.last().unwrap();
    assert!(last.iter().all(|v| v.is_finite()));
    // Continuity: with the particles nearly at rest (d eps/dt ~ 0) what comes in goes out.
    // The inlet velocity is the interstitial one (CFDEM's fixedValue U), so the inflow is
    // eps_wall x u_in x the polygonal side area: between 0.8 and 1 of u_in x pi D H here.
    let (q_in, q_out) = (last[5], last[6]);
    let nominal = 5e-5 * PI * 4e-3 * H;
    assert!(
        q_in > 0.8 * nominal && q_in < nominal,
        "Q_in {q_in:e} vs {nominal:e}"
    );
    assert!(
        ((q_out - q_in) / q_in).abs() < 1e-4,
        "Q_out {q_out:e} vs Q_in {q_in:e}"
    );
    // The jet velocity is Q_out over the hole (to the 7 digits the CSV prints).
    assert!((last[3] * PI * 0.35e-3f64.powi(2) - q_out).abs() < 1e-6 * q_out);
    assert!(last[8] > 0.0, "mean drag {}", last[8]);
    // sand.csv ends with the final counts; the plots and the fluid VTK exist.
    let sand_csv = std::fs::read_to_string(out.join("sand.csv")).unwrap();
    let last_row: Vec<&str> = sand_csv.lines().last().unwrap().split(',').collect();
    assert_eq!((last_row[1], last_row[3]), ("2", "1"));
    for f in [
        "sand.png",
        "rings_porosity.png",
        "rings_nb.png",
        "sand_dimensionless.csv",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let vtk: Vec<_> = std::fs::read_dir(out.join("vtk"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with("fluid_"))
        .collect();
    assert!(vtk.len() >= 2);
    // The fluid VTK reads back: 90 hexahedra with voidfraction, U and p per cell.
    let v = vtkio::Vtk::import(vtk[0].path()).unwrap();
    let vtkio::model::DataSet::UnstructuredGrid { pieces, .. } = v.data else {
        panic!("not an unstructured grid")
    };
    let vtkio::model::Piece::Inline(piece) = &pieces[0] else {
        panic!()
    };
    assert_eq!(piece.cells.types.len(), 90);
    assert!(piece
        .cells
        .types
        .iter()
        .all(|t| *t == vtkio::model::CellType::Hexahedron));
    let names: Vec<String> = piece
        .data
        .cell
        .iter()
        .map(|a| a.name().to_string())
        .collect();
    for n in ["voidfraction", "U", "p"] {
        assert!(names.iter().any(|m| m == n), "{names:?}");
    }
    // Time shares add up.
    let shares: f64 = ["share_dem", "share_exchange", "share_fluid", "share_other"]
        .iter()
        .map(|k| p[k].as_f64().unwrap())
        .sum();
    assert!((shares - 1.0).abs() < 1e-9, "{shares}");
}

#[test]
fn explicit_drag_and_divided_void_fraction_balance_too() {
    let (s, _out, _dir) = run(&case_text(
        "heavy_oil",
        5,
        200,
        "drag_treatment = \"explicit\"\nvoid_fraction = \"divided\"",
    ));
    let b = s["production"]["max_drag_balance"].as_f64().unwrap();
    assert!(b < 1e-10, "{b:e}");
}

/// With `overburden_stress` the top wall follows the servo: no grain touches it here (the
/// lattice ends 0.45 mm below), so the stress is 0 and the wall goes down at the servo's speed
/// limit `servo_gain` (analytic: z = H - gain t), and the coupling rows record it.
#[test]
fn top_wall_follows_the_overburden_servo() {
    let steps = 300;
    let text = case_text("water", 10, steps, "").replace(
        "series_every = 1",
        "series_every = 1\noverburden_stress = 1e6\nservo_gain = 0.2",
    );
    let (s, out, _dir) = run(&text);
    let p = &s["production"];
    assert_eq!(p["overburden_stress"].as_f64(), Some(1e6));
    let (v, dt) = (0.2, 1e-8);
    let shift = p["max_wall_shift"].as_f64().unwrap();
    // Recorded before each step: the last step's motion is not in it.
    assert!(
        (shift - v * (steps - 1) as f64 * dt).abs() < 1e-3 * v * dt,
        "{shift:e}"
    );
    let csv = std::fs::read_to_string(out.join("coupling.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (c_step, c_z, c_s) = (col("dem_step"), col("top_wall_z"), col("top_stress"));
    let mut rows = 0;
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let step: f64 = f[c_step].parse().unwrap();
        let z: f64 = f[c_z].parse().unwrap();
        assert!(
            (z - (H - v * step * dt)).abs() < 1e-12,
            "step {step}: z {z:e}"
        );
        assert_eq!(f[c_s].parse::<f64>().unwrap(), 0.0);
        rows += 1;
    }
    assert_eq!(rows, steps / 10);
}

/// Loaded: the servo sample (tests/cases/good/servo.toml, 300 grains consolidated to 1 MPa)
/// produced in water with `overburden_stress` 1.5 MPa. The servo must press the top wall
/// down until the grains carry 1.5 MPa, and hold it there: the stress of the coupling rows
/// starts at the consolidation's 1 MPa, and over the last quarter of the stage stays within
/// 2 % of the target (the servo is proportional: its error decays, nothing holds it off
/// target). The unbonded packing gives way now and then as it is loaded (the stress falls by
/// up to 15 % and the servo brings it back), so the stage is 30000 steps: over five seeds, on
/// two builds, the last quarter held within 0.5 % in all ten runs, and after 6000 steps, the
/// earlier length, nine of the ten were still 6 to 29 % off. With the gain at 0.02: 20 % off.
#[test]
fn overburden_servo_loads_the_sample_to_its_target_and_holds_it() {
    let base = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/good/servo.toml"),
    )
    .unwrap();
    let text = format!(
        "{base}\n[[stages]]\nkind = \"produce\"\nsteps = 30000\noverburden_stress = 1.5e6\nservo_gain = 1.0\nseries_every = 1\n\n\
         [fluid]\nphase = \"water\"\ninlet_velocity = 1e-3\noutlet_pressure = 1e6\ncoupling_interval = 50\noutlet_radius = 0.3e-3\n\
         [fluid.mesh]\nn_core = 3\nn_transition = 1\nn_outer = 1\nn_z = 1\ncell_check = \"warn\"\n"
    );
    let (_, out, _dir) = run(&text);
    let csv = std::fs::read_to_string(out.join("coupling.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let c = head.iter().position(|h| *h == "top_stress").unwrap();
    let stress: Vec<f64> = lines
        .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
        .collect();
    let target = 1.5e6;
    assert!(
        (stress[0] - 1e6).abs() < 0.1e6,
        "starts at the consolidation's stress: {:e}",
        stress[0]
    );
    let held = &stress[3 * stress.len() / 4..];
    let worst = held
        .iter()
        .map(|s| (s - target).abs() / target)
        .fold(0.0, f64::max);
    assert!(
        worst < 0.02,
        "held within {worst:.3e} of the target: {held:?}"
    );
}

fn err(text: &str) -> String {
    Case::from_toml(text, "t").unwrap_err().to_string()
}

#[test]
fn produce_keys_are_validated_with_key_value_and_rule() {
    let ok = case_text("water", 10, 100, "");
    assert!(Case::from_toml(&ok, "t").is_ok());
    let e = err(&ok.replace("coupling_interval = 10", "coupling_interval = 0"));
    assert!(e.contains("fluid.coupling_interval = 0"), "{e}");
    let e = err(&ok.replace(
        "coupling_interval = 10",
        "coupling_interval = 10\ndt = 2e-7",
    ));
    assert!(
        e.contains("fluid.dt = 0.0000002") && e.contains("10 x 1e-8"),
        "{e}"
    );
    let e = err(&ok.replace("phase = \"water\"", "phase = \"mud\""));
    assert!(e.contains("fluid.phase = mud"), "{e}");
    let e = err(&ok.replace("phase = \"water\"", "phase = \"custom\""));
    assert!(e.contains("needs fluid.density and fluid.viscosity"), "{e}");
    let e = err(&ok.replace("n_z = 2\n", ""));
    assert!(
        e.contains("n_core, n_transition, n_outer and n_z go together"),
        "{e}"
    );
    let e = err(&ok.replace("steps = 100", "steps = 100\nduration = 1e-3"));
    assert!(
        e.contains("stages[0].duration") && e.contains("not both"),
        "{e}"
    );
    let e = err(&ok.replace("series_every = 1", "delete_height = 0.5"));
    assert!(e.contains("stages[0].delete_height = 0.5"), "{e}");
    let e = err(&ok.replace("cell_check = \"warn\"", "cell_check = \"maybe\""));
    assert!(e.contains("fluid.mesh.cell_check = maybe"), "{e}");
    let per_step = ok.replace("[fluid]\n", "[fluid]\ndrag_per_dem_step = true\n");
    assert!(Case::from_toml(&per_step, "t").is_ok());
    let e = err(&format!("{per_step}\n[backend]\ndem = \"liggghts\"\n"));
    assert!(
        e.contains("fluid.drag_per_dem_step = true") && e.contains("native-DEM only"),
        "{e}"
    );
    // A produce stage without [fluid], and a [fluid] without a produce stage.
    let no_fluid = ok[..ok.find("[fluid]").unwrap()].to_string();
    let e = err(&no_fluid);
    assert!(
        e.contains("stages[0].kind = produce: needs a [fluid] table"),
        "{e}"
    );
    let no_stage = ok.replace(
        "kind = \"produce\"\nsteps = 100\nseries_every = 1",
        "kind = \"run\"\nsteps = 100",
    );
    let e = err(&no_stage);
    assert!(e.contains("is used by a produce stage only"), "{e}");
}

#[test]
fn eq_3_22_breach_is_an_error_unless_downgraded() {
    let fine = case_text("water", 10, 100, "").replace(
        "n_core = 3\nn_transition = 1\nn_outer = 2\nn_z = 2\ncell_check = \"warn\"",
        "n_core = 9\nn_transition = 3\nn_outer = 6\nn_z = 8",
    );
    let case = Case::from_toml(&fine, "t").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let opts = grit::run::RunOptions {
        out: dir.path().join("r"),
        threads: 1,
        progress: false,
        quiet: true,
    };
    let e = grit::run::run(&case, "t", &opts).unwrap_err().to_string();
    assert!(
        e.contains("Eq. 3.22 violated") && e.contains("cell_check"),
        "{e}"
    );
}

/// The shipped thesis and mini cases mesh to the thesis's cell counts (or the minis' 114 and
/// 90) with an outlet on the axis, at the sample heights the thesis reports; the mini Set I
/// and II meshes' outlet faces cover the hole's area (their core is laid out for it).
#[test]
fn shipped_cases_mesh_with_an_outlet() {
    use grit::run::production::{d50, sample_mesh};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    for (file, height, cells) in [
        ("thesis/set1-water.toml", 6.471e-3, 3920),
        ("thesis/set2-heavy-oil.toml", 6.008e-3, 2344),
        ("thesis/set2-light-oil.toml", 6.008e-3, 2344),
        ("mini/water.toml", 2.02e-3, 114),
        ("mini/heavy-oil.toml", 2.02e-3, 114),
        ("mini/light-oil.toml", 2.02e-3, 114),
        // Table 7-2 (Sec. 7.2.1: 5.826 mm at 3 MPa, 5.727 mm at 5.9 MPa; 2344 cells).
        ("thesis/set3-co2-w.toml", 5.826e-3, 2344),
        ("thesis/set3-water-1mpa.toml", 5.826e-3, 2344),
        ("thesis/set3-co2-1mpa.toml", 5.826e-3, 2344),
        ("thesis/set4-co2-ho.toml", 5.727e-3, 2344),
        ("thesis/set4-w-ho.toml", 5.727e-3, 2344),
        ("thesis/set4-co2-4.5mpa.toml", 5.727e-3, 2344),
        ("thesis/set4-water-4.5mpa.toml", 5.727e-3, 2344),
        ("mini/co2-w.toml", 2.06e-3, 90),
        ("mini/water-1mpa.toml", 2.06e-3, 90),
        ("mini/co2-1mpa.toml", 2.06e-3, 90),
        ("mini/co2-ho.toml", 2.06e-3, 90),
        ("mini/w-ho.toml", 2.06e-3, 90),
        ("mini/co2-4.5mpa.toml", 2.06e-3, 90),
        ("mini/water-4.5mpa.toml", 2.06e-3, 90),
    ] {
        let case = Case::load(&root.join(file)).unwrap();
        let fc = case.fluid.as_ref().unwrap();
        let pen = case.penetrometer.as_ref().unwrap();
        let r_out = pen.inradius / (PI / 8.0).cos();
        let grit::case::Container::Cylinder { diameter, .. } = case.container else {
            panic!()
        };
        // Every fluid of these cases is a known one (two phases: both).
        assert!(fc.phases().is_ok(), "{file}");
        let (mesh, _) = sample_mesh(fc, diameter, height, r_out).unwrap();
        let n = mesh.n_cells() as f64;
        assert!(
            (n - cells as f64).abs() <= 0.03 * cells as f64,
            "{file}: {n} cells"
        );
        let a = mesh.patch_area("outlet");
        assert!(a > 0.0, "{file}: no outlet face");
        if cells == 114 {
            let hole = PI * r_out * r_out;
            assert!(
                (a / hole - 1.0).abs() < 0.01,
                "{file}: outlet {a:e} vs hole {hole:e}"
            );
        }
        // Table 5-1's D50 by mass.
        let d = d50(&case);
        assert!(d > 0.22e-3 && d < 0.25e-3, "{file}: D50 {d:e}");
    }
}

/// The Table 7-2 case files name the Table 7-1 fluids: their mobility ratios are the thesis's
/// (Sec. 7.3: CO2-W 0.12, W-HO 161.8, CO2-HO 1100).
#[test]
fn table_7_2_case_files_have_the_thesis_mobility_ratios() {
    use grit::fluid::vof_setup::Phases;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    for (file, m) in [
        ("thesis/set3-co2-w.toml", 0.12),
        ("thesis/set4-w-ho.toml", 161.8),
        ("thesis/set4-co2-ho.toml", 1100.0),
        ("mini/co2-w.toml", 0.12),
        ("mini/w-ho.toml", 161.8),
    ] {
        let case = Case::load(&root.join(file)).unwrap();
        let Phases::Two(t) = case.fluid.unwrap().phases().unwrap() else {
            panic!("{file}: one phase")
        };
        let got = t.phase2.nu / t.phase1.nu;
        assert!((got - m).abs() < 0.005 * m, "{file}: M = {got}");
    }
}

/// Eqs. 5.7-5.9 on a hand-made record: t_end is the last rise, Mcum_d ends at 1, the
/// increments add up to 1.
#[test]
fn dimensionless_curves_follow_eqs_5_7_to_5_9() {
    use grit::run::production::dimensionless;
    let rows = [
        (0.0, 0.0),
        (1.0, 1.0),
        (2.0, 3.0),
        (3.0, 2.0),
        (4.0, 4.0),
        (6.0, 4.0),
    ];
    let (t_end, curve, inc) = dimensionless(&rows, 0.0, 4).unwrap();
    assert_eq!(t_end, 4.0);
    assert_eq!(curve.last().unwrap(), &(1.0, 1.0));
    assert_eq!(curve[2], (0.5, 0.75));
    let total: f64 = inc.iter().map(|i| i.1).sum();
    assert!((total - 1.0).abs() < 1e-12);
    assert_eq!(inc[0], (0.25, 0.25));
    assert!(dimensionless(&[(0.0, 0.0), (1.0, 0.0)], 0.0, 10).is_none());
}

/// `fluid.coupling_interval = "adaptive"`: each coupling period lasts the N written in its
/// coupling.csv row (the schedule adds up to the stage's steps), the Courant bound (Eq. 6.3)
/// set low enough to bind makes N vary, and the drag's momentum balance (fluid reaction =
/// -Σ particle drag, a conservation law) holds with the changing CFD dt. The summary reports
/// the picks and the skips.
#[test]
fn adaptive_interval_follows_its_schedule_and_conserves_momentum() {
    let steps = 1500;
    let text = case_text("water", 10, steps, "").replace(
        "coupling_interval = 10",
        "coupling_interval = \"adaptive\"\ncoupling_interval_max = 40\ncourant_bound = 2e-6",
    );
    let (s, out, _dir) = run(&text);
    let p = &s["production"];
    let a = &p["adaptive"];
    assert!(a["by_courant"].as_u64().unwrap() > 0, "{a}");
    let (lo, hi) = (a["min_n"].as_u64().unwrap(), a["max_n"].as_u64().unwrap());
    assert!(lo < hi && hi <= 40, "{a}");
    let balance = p["max_drag_balance"].as_f64().unwrap();
    assert!(balance < 1e-10, "drag balance {balance:e}");
    let rows = coupling_rows(&out);
    assert_eq!(rows.len() as u64, p["coupling_steps"].as_u64().unwrap());
    let header = std::fs::read_to_string(out.join("coupling.csv")).unwrap();
    let n_col = header
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == "coupling_interval")
        .unwrap();
    for w in rows.windows(2) {
        assert_eq!(w[1][1] - w[0][1], w[0][n_col], "{:?} -> {:?}", w[0], w[1]);
    }
    let last = rows.last().unwrap();
    let start = rows[0][1];
    assert!(last[1] - start < steps as f64 && last[1] - start + last[n_col] >= steps as f64);
    // Skips: the viscous force left to the measurement was measured over the window.
    let v = &s["skips"]["viscous_force"];
    assert_eq!(
        v["measured_steps"].as_u64().unwrap(),
        grit::coupling::viscous_skip::WINDOW
    );
    assert!(v["max_share"].as_f64().unwrap() >= 0.0, "{v}");
    assert!(s["skips"]["dry_stages"]["stages"]
        .as_array()
        .unwrap()
        .is_empty());
    // Sleeping is off by default: nothing counted.
    let r = &s["skips"]["particles_at_rest"];
    assert!(r["sleep"].is_null(), "{r}");
    assert_eq!(r["stats"]["particle_steps"].as_u64().unwrap(), 0);
}

/// `[dem] sleep = true`: summary.json `skips.particles_at_rest` carries the knob and the
/// sleeping set's counts over the run, every free particle-step counted once (produced
/// grains leave); grains falling freely are slow at first but never fall asleep.
#[test]
fn particles_at_rest_reports_the_sleeping_set() {
    let steps = 2000;
    let text = case_text("water", 10, steps, "").replace(
        "dt = 1e-8\n",
        "dt = 1e-8\nsleep = true\nsleep_speed = 1e-3\nsleep_steps = 100\n",
    );
    let (s, _out, _dir) = run(&text);
    let r = &s["skips"]["particles_at_rest"];
    assert_eq!(r["sleep"]["speed"].as_f64().unwrap(), 1e-3, "{r}");
    assert_eq!(r["sleep"]["steps"].as_u64().unwrap(), 100);
    let st = &r["stats"];
    let p = &s["production"];
    let (n1, n0) = (
        p["remaining_particles"].as_u64().unwrap(),
        p["initial_particles"].as_u64().unwrap(),
    );
    let ps = st["particle_steps"].as_u64().unwrap();
    assert!(
        n1 * steps <= ps && ps <= n0 * steps,
        "{ps} for {n0} -> {n1} particles"
    );
    // The grains start at rest and fall: calm by speed (g t < v_s over these 2e-5 s) for
    // far more than K steps, but in free flight (no contact, L = 0), so none may sleep.
    assert!(9.81 * steps as f64 * 1e-8 < 1e-3);
    assert_eq!(st["asleep_steps"].as_u64().unwrap(), 0, "{st}");
    assert_eq!(st["fell_asleep"].as_u64().unwrap(), 0, "{st}");
    assert_eq!(r["asleep_share"].as_f64().unwrap(), 0.0);
}

#[test]
fn adaptive_keys_are_validated_with_key_value_and_rule() {
    let ok = case_text("water", 10, 100, "");
    let adaptive = ok.replace("coupling_interval = 10", "coupling_interval = \"adaptive\"");
    assert!(Case::from_toml(&adaptive, "t").is_ok());
    let e = err(&ok.replace("coupling_interval = 10", "coupling_interval = \"fast\""));
    assert!(e.contains("\"fast\"") && e.contains("\"adaptive\""), "{e}");
    let e = err(&ok.replace("coupling_interval = 10", "coupling_interval = -3"));
    assert!(e.contains("-3") && e.contains(">= 1"), "{e}");
    let e = err(&adaptive.replace("\"adaptive\"", "\"adaptive\"\ndt = 1e-7"));
    assert!(
        e.contains("fluid.dt") && e.contains("leave fluid.dt out"),
        "{e}"
    );
    for (key, bad) in [
        ("coupling_interval_max", "0"),
        ("climent_ratio", "0.0"),
        ("courant_bound", "-1.0"),
    ] {
        let e = err(&adaptive.replace("\"adaptive\"", &format!("\"adaptive\"\n{key} = {bad}")));
        assert!(e.contains(&format!("fluid.{key}")), "{e}");
    }
    let e = err(&ok.replace(
        "coupling_interval = 10",
        "coupling_interval = 10\nviscous_threshold = 1.5",
    ));
    assert!(e.contains("fluid.viscous_threshold = 1.5"), "{e}");
}

/// Rows of a CSV written by the produce stage (header skipped).
fn csv_rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect()
}

/// Two-phase production (thesis Ch. 7, W-HO fluids) on the native VOF: cuts.csv gets a row
/// per coupling step, α stays in [0, 1] and the injected water is conserved: the water in the
/// mesh at the end is what came in through the inlet (α = 1 there) minus what left through
/// the outlet (a conservation law; the grains do not cross a face in these 3 µs, so ε is the
/// same at every step and no water volume is displaced).
#[test]
fn two_phase_production_conserves_the_injected_water_and_reports_cuts() {
    let steps = 300;
    let n = 10;
    let (s, out, _dir) = run(&(case_text(
        "water",
        n,
        steps,
        "reservoir = \"heavy_oil\"\nreservoir_viscosity = 161.796e-6\nddt_void_fraction = false",
    )
    // Table 4-1 Set IV's injection velocity: 2.4e-4 of the pore volume in 3 µs.
    .replace("inlet_velocity = 5e-5", "inlet_velocity = 2.83e-2")
        + "\n[output]\nrings_every = 100\n"));
    let p = &s["production"];
    let t = &p["two_phase"];
    assert_eq!(t["injected"], "water");
    assert_eq!(t["reservoir"], "heavy_oil");
    // M as the thesis computes it for W-HO (Sec. 7.3.2: 161.8).
    let m = t["mobility_ratio"].as_f64().unwrap();
    assert!((m - 161.796).abs() < 1e-9, "M {m}");
    let (lo, hi) = (
        t["alpha_min"].as_f64().unwrap(),
        t["alpha_max"].as_f64().unwrap(),
    );
    assert!(
        lo >= -1e-9 && hi <= 1.0 + 1e-9 && hi > 0.0,
        "alpha in [{lo}, {hi}]"
    );
    let cuts = csv_rows(&out.join("cuts.csv"));
    assert_eq!(cuts.len() as u64, steps / n);
    let series = csv_rows(&out.join("coupling.csv"));
    let dt = p["cfd_dt"].as_f64().unwrap();
    let inflow: f64 = series.iter().map(|r| r[5] * dt).sum();
    let out1 = t["produced_injected_volume"].as_f64().unwrap();
    let v0 = t["phase_volumes_start"][0].as_f64().unwrap();
    let v1 = t["phase_volumes_end"][0].as_f64().unwrap();
    let fluid = t["phase_volumes_end"][1].as_f64().unwrap() + v1;
    // The CSV prints the inlet flux to 10 digits.
    assert!(
        ((v1 - v0) - (inflow - out1)).abs() < 1e-8 * inflow,
        "water in the mesh {:e} -> {v1:e}, in {inflow:e}, out {out1:e}",
        v0
    );
    assert!(
        inflow > 5e-5 * fluid,
        "inflow {inflow:e} of fluid {fluid:e}"
    );
    assert!(
        hi > 1e-4,
        "the water entered the inlet cells: alpha max {hi}"
    );
    // fluid_rings.csv: at the end, the bins' pore volumes times their injected share add up
    // to the water in the mesh (every cell is within the sample's height here).
    let rings = csv_rows(&out.join("fluid_rings.csv"));
    let t_end = rings.last().unwrap()[0];
    let last: Vec<&Vec<f64>> = rings.iter().filter(|r| r[0] == t_end).collect();
    assert!(last.len() > 1 && last.iter().map(|r| r[4]).sum::<f64>() > 0.0);
    let water: f64 = last.iter().map(|r| r[6] * r[7]).sum();
    let pores: f64 = last.iter().map(|r| r[6]).sum();
    assert!(
        (water - v1).abs() < 1e-6 * v1 && (pores - fluid).abs() < 1e-8 * fluid,
        "bins: water {water:e} of {pores:e}, the mesh {v1:e} of {fluid:e} (t = {t_end})"
    );
    // Water cut = injected cut here (phase 1 is water), oil cut its complement.
    let last = cuts.last().unwrap();
    assert!((last[6] - last[3]).abs() < 1e-12 && (last[6] + last[7] - 1.0).abs() < 1e-9);
    // The fluid VTK has alpha.water.
    let vtk = std::fs::read_dir(out.join("vtk"))
        .unwrap()
        .filter_map(|e| e.ok())
        .find(|e| e.file_name().to_string_lossy().starts_with("fluid_"))
        .unwrap();
    let text = std::fs::read(vtk.path()).unwrap();
    assert!(text.windows(11).any(|w| w == b"alpha.water"));
}

/// backend.fluid = "openfoam" (the plugin on Debian's OpenFOAM) against the native fluid on
/// the same coupled production, one phase (water) and two (water into heavy oil), 30
/// coupling steps: the coupling series and the cuts agree. The two fluids solve the same
/// discretised equations to a linear-solver tolerance of 1e-10 (validation (b), (d): fields
/// within ~1e-10 relative); the DEM feeds each difference back through the forces, so the
/// tolerance is 1e-7 of each column's scale: far below any modelling difference, above
/// round-off growth over 30 coupled steps.
#[cfg(feature = "openfoam")]
#[test]
fn openfoam_fluid_backend_matches_native_in_production() {
    // One phase with the default solid-flux ∂ε/∂t and with ε frozen over each fluid step;
    // two phases with the solid flux.
    for extra in ["", "ddt_void_fraction = false", "reservoir = \"heavy_oil\""] {
        let mut native = case_text("water", 10, 300, extra);
        if extra.contains("reservoir") {
            // Set IV's injection velocity, so that water enters the mesh in these 3 µs.
            native = native.replace("inlet_velocity = 5e-5", "inlet_velocity = 2.83e-2");
        }
        let of = format!("{native}\n[backend]\nfluid = \"openfoam\"\n");
        let (sn, on, _dn) = run(&native);
        let (so, oo, _do) = run(&of);
        assert_eq!(so["production"]["fluid_backend"], "openfoam");
        let mut files = vec!["coupling.csv"];
        if extra.contains("reservoir") {
            files.push("cuts.csv");
        }
        for file in files {
            let (a, b) = (csv_rows(&on.join(file)), csv_rows(&oo.join(file)));
            assert_eq!(a.len(), b.len(), "{file}");
            // coupling.csv's last three columns are diagnostics at round-off (drag
            // balance, continuity error) and solver iteration counts: not compared.
            let cols = if file == "coupling.csv" {
                15
            } else {
                a[0].len()
            };
            let max_abs = |k: usize| a.iter().map(|r| r[k].abs()).fold(0.0, f64::max);
            for k in 0..cols {
                // cuts.csv: volumes on the scale of the total produced volume (column 1),
                // fractions on their natural scale 1.
                let scale = match (file, k) {
                    ("cuts.csv", 1 | 2) => max_abs(1),
                    ("cuts.csv", 3..) => 1.0,
                    _ => max_abs(k),
                };
                let diff = a
                    .iter()
                    .zip(&b)
                    .map(|(x, y)| (x[k] - y[k]).abs())
                    .fold(0.0, f64::max);
                eprintln!("{extra:?} {file} column {k}: max diff {diff:.3e} of {scale:.3e}");
                assert!(
                    diff <= 1e-7 * scale + 1e-300,
                    "{extra:?} {file} column {k}: {diff:e} of {scale:e}"
                );
            }
        }
        assert_eq!(
            sn["production"]["final_sand"],
            so["production"]["final_sand"]
        );
    }
}

/// The default ∂ε/∂t (solid flux) and the exchanges' ("positions") are accepted by every fluid,
/// one phase and two, in any build.
#[test]
fn every_void_fraction_rate_is_accepted_by_every_fluid() {
    for fluid in ["native", "openfoam"] {
        for extra in [
            "",
            "reservoir = \"heavy_oil\"",
            "reservoir = \"heavy_oil\"\nvoid_fraction_rate = \"positions\"",
        ] {
            let text = format!(
                "{}\n[backend]\nfluid = \"{fluid}\"\n",
                case_text("water", 10, 20, extra)
            );
            assert!(Case::from_toml(&text, "t").is_ok(), "{extra}, {fluid}");
        }
    }
    // The shipped mini water case (its defaults: solid flux) runs with either fluid.
    let mini = format!(
        "{}\n[backend]\nfluid = \"openfoam\"\n",
        grit::case::DEFAULT_CASE
    );
    assert!(Case::from_toml(&mini, "cases/mini/water.toml").is_ok());
}

#[test]
fn openfoam_fluid_without_the_feature_says_how_to_enable_it() {
    let text = format!(
        "{}\n[backend]\nfluid = \"openfoam\"\n",
        case_text("water", 10, 20, "ddt_void_fraction = false")
    );
    if cfg!(feature = "openfoam") {
        run(&text);
    } else {
        let case = Case::from_toml(&text, "t").unwrap();
        let dir = tempfile::tempdir().unwrap();
        let opts = grit::run::RunOptions {
            out: dir.path().join("run"),
            threads: 1,
            progress: false,
            quiet: true,
        };
        let e = grit::run::run(&case, "t", &opts).unwrap_err().to_string();
        assert!(
            e.contains("--features openfoam") && e.contains("apt-get install openfoam"),
            "{e}"
        );
    }
    let e = err(&text.replace("fluid = \"openfoam\"", "fluid = \"fluent\""));
    assert!(
        e.contains("unknown variant `fluent`, expected `native` or `openfoam`"),
        "{e}"
    );
}

/// A produce run that may fail: its error, and its directory.
fn try_run(text: &str) -> (Result<(), String>, std::path::PathBuf, tempfile::TempDir) {
    let case = Case::from_toml(text, "test").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let opts = grit::run::RunOptions {
        out: out.clone(),
        threads: 1,
        progress: false,
        quiet: true,
    };
    let r = grit::run::run(&case, "test", &opts).map_err(|e| e.to_string());
    (r.map(|_| ()), out, dir)
}

/// Largest fluid speed of each coupling.csv row.
fn u_max(out: &std::path::Path) -> Vec<f64> {
    csv_rows(&out.join("coupling.csv"))
        .iter()
        .map(|r| r[4])
        .collect()
}

/// The exchange in heavy oil with a coupling period far beyond the grains' drag relaxation
/// time (3e-5 s against ~2e-5 s in this loose lattice) swings and grows until the contacts
/// fail: without the watch, the largest fluid speed grows 100-fold within 40 coupling steps
/// (the reference: the run itself). The watch (src/coupling/oscillation.rs) stops the same
/// run before that (it waits for a growth over two windows of 8 coupling steps held for 4,
/// which one event cannot make), says why and what N to try; at that N the run holds (no report, speed steady), and the adaptive rule, allowed the
/// long period, halves N once and runs to the end. A faster growth, which the overlap
/// watchdog stops first, gets the coupling interval named in that message.
#[test]
fn oscillation_watch_stops_a_growing_exchange_and_adaptive_halves_n() {
    let n = 3000;
    let steps = 60 * n;
    let unwatched = try_run(&case_text(
        "heavy_oil",
        n,
        steps,
        "oscillation_watch = false",
    ));
    let u = u_max(&unwatched.1);
    let grown = u.iter().position(|&v| v > 100.0 * u[2]);
    assert!(
        grown.is_some_and(|k| k < 40),
        "without the watch the exchange should blow up within 40 coupling steps: u_max {u:?}"
    );
    let (watched, out, _d) = try_run(&case_text("heavy_oil", n, steps, ""));
    let e = watched.expect_err("the watch should stop the run");
    assert!(
        e.contains("oscillates with the coupling period")
            && e.contains("lower fluid.coupling_interval to 1500 or less"),
        "{e}"
    );
    // The same run up to the stop, which comes before the speed grew 100-fold.
    let w = u_max(&out);
    assert_eq!(w[..], u[..w.len()]);
    assert!(w.len() <= grown.unwrap(), "stopped too late: u_max {w:?}");
    // Growing 2 x per step (N = 4000), the overlap watchdog stops the run before the watch has
    // held its window; its message then names the coupling interval too.
    let (fast, _out, _d) = try_run(&case_text("heavy_oil", 4000, 60 * 4000, ""));
    let e = fast.expect_err("N = 4000 blows up");
    assert!(
        e.contains("after the RMS fluid velocity grew")
            && e.contains("or lower fluid.coupling_interval (to 1000 or less)"),
        "{e}"
    );
    // At the N it suggests: no report over 60 coupling steps, the speed steady.
    let (half, out, _d) = try_run(&case_text("heavy_oil", n / 2, 60 * n / 2, ""));
    half.expect("N = 1500 holds");
    let u = u_max(&out);
    assert!(u.iter().all(|&v| v < 2.0 * u[2]), "u_max {u:?}");
    // Adaptive, allowed N = 3000: halved once, to the end.
    let adaptive = case_text(
        "heavy_oil",
        n,
        steps,
        &format!("coupling_interval_max = {n}"),
    )
    .replace(
        &format!("coupling_interval = {n}"),
        "coupling_interval = \"adaptive\"",
    );
    let (s, _out, _d) = run(&adaptive);
    let a = &s["production"]["adaptive"];
    assert_eq!(a["oscillation_cuts"], 1, "{a}");
    assert_eq!(a["max_n"], n, "{a}");
    assert_eq!(a["min_n"].as_u64().unwrap(), n / 2, "{a}");
}

/// `fluid.drag_per_dem_step` (CFDEM's implForceDEM): the DEM evaluates β (U - v_p) at every
/// step. Where the force held for N = 3000 steps blows up 100-fold within 40 coupling steps
/// (the test above), it holds: over 60 coupling steps the fluid speed stays within 2 x its
/// value after two steps. Where the held force holds (N = 1500), the two give the same flow:
/// within 1 % while it settles (measured 0.22 %, the held force's lag), to 1e-5 once settled
/// (the last 20 coupling steps; measured 6e-6): the grains' side of the exchange changes its
/// stability, not its answer.
#[test]
fn drag_per_dem_step_holds_where_the_held_force_blows_up() {
    let n = 3000;
    let per_step = "drag_per_dem_step = true";
    let (r, out, _d) = try_run(&case_text("heavy_oil", n, 60 * n, per_step));
    r.expect("the drag per DEM step holds at N = 3000");
    let u = u_max(&out);
    assert_eq!(u.len(), 60, "{u:?}");
    assert!(u.iter().all(|&v| v < 2.0 * u[2]), "u_max {u:?}");
    let series = |extra: &str| {
        let (r, out, _d) = try_run(&case_text("heavy_oil", n / 2, 60 * n / 2, extra));
        r.expect("N = 1500 holds");
        u_max(&out)
    };
    let (held, each) = (series(""), series(per_step));
    assert_eq!(held.len(), each.len());
    for (k, (a, b)) in held.iter().zip(&each).enumerate() {
        let tol = if k < 40 { 1e-2 } else { 1e-5 };
        assert!(
            (a - b).abs() < tol * a,
            "step {k}: held {held:?}\nper step {each:?}"
        );
    }
}
