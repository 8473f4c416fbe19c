//! OpenFOAM's damBreak tutorial as Debian ships it (openfoam-examples), unmodified: Debian's
//! blockMesh, setFields and interFoam on one copy (the tutorial's Allrun), `grit run`'s
//! fluid-only path ([`crate::foam_case`], [`crate::run::fluid_case`]) on another, with grit's
//! own block mesher and setFields, on the native VOF and on the plugin, to t = 0.5 s.
//! Compared every 0.05 s: the surge front on the floor, the column height at the left wall,
//! the rightmost wet floor cell (each within one cell) and the water volume (within 1 %). The tutorial's linear solvers
//! stop early (p_rgh relTol 0.05, U and α smoothSolver to 1e-6 and 1e-8), so the fields agree
//! to the solver tolerances, not to round-off: α is reported, not judged.
use super::Check;
use crate::case::FluidEngine;
use crate::error::{GritError, Result};
use crate::fluid::vof_cases::{column_height, dam_break_front, surge_front};
use crate::fluid::vof_setup::{FluidSetup, VofBackend};
use crate::foam_case::read_case;
use crate::mesh::read_poly_mesh;
use crate::openfoam::case::read_internal_field;
use crate::openfoam::interfoam::{run_foam_app, time_dirs};
use crate::run::fluid_case::run_foam_case;
use crate::run::RunOptions;
use crate::vec3::*;
use std::path::Path;

/// Where Debian's openfoam-examples puts the tutorial.
pub const DAM_BREAK_TUTORIAL: &str =
    "/usr/share/doc/openfoam-examples/examples/multiphase/interFoam/laminar/damBreak/damBreak";

/// The Δt of this many first steps is compared with interFoam's.
const FIRST_STEPS: usize = 10;

/// The comparison ends here (the tutorial runs to 1 s; after 0.5 s the splash is chaotic).
const COMPARED_TO: f64 = 0.5;

/// Copy the files of `from` into `to` (created), recursively.
fn copy_dir(from: &Path, to: &Path) -> Result<()> {
    let io = |e| {
        GritError::io(
            format!("When copying {} to {}", from.display(), to.display()),
            e,
        )
    };
    std::fs::create_dir_all(to).map_err(io)?;
    for e in std::fs::read_dir(from).map_err(io)? {
        let e = e.map_err(io)?;
        let target = to.join(e.file_name());
        if e.file_type().map_err(io)?.is_dir() {
            copy_dir(&e.path(), &target)?;
        } else {
            std::fs::copy(e.path(), &target).map_err(io)?;
        }
    }
    Ok(())
}

/// Surge front, column height, water volume and the rightmost wet floor cell of one field.
fn measures(setup: &FluidSetup, alpha: &[f64]) -> [f64; 4] {
    let v: f64 = alpha
        .iter()
        .zip(&setup.mesh.cell_volumes)
        .map(|(a, v)| a * v)
        .sum();
    [
        surge_front(setup, alpha),
        column_height(setup, alpha),
        v,
        dam_break_front(setup, alpha),
    ]
}

/// The size along axis `k` of the cell whose centre is nearest to `x` on the line of cells
/// through the first cell centre across axis `across` (the floor row or the left column).
fn cell_size_at(setup: &FluidSetup, across: usize, k: usize, x: f64) -> f64 {
    let m = &setup.mesh;
    let first = m
        .cell_centres
        .iter()
        .map(|c| c[across])
        .fold(f64::INFINITY, f64::min);
    (0..m.n_cells())
        .filter(|&c| (m.cell_centres[c][across] - first).abs() < 1e-9)
        .min_by(|&a, &b| {
            (m.cell_centres[a][k] - x)
                .abs()
                .total_cmp(&(m.cell_centres[b][k] - x).abs())
        })
        .map(|c| m.cell_bbox[c].1[k] - m.cell_bbox[c].0[k])
        .unwrap_or(f64::NAN)
}

/// The checks.
pub fn stock_dam_break_checks() -> Result<Vec<Check>> {
    let tutorial = Path::new(DAM_BREAK_TUTORIAL);
    if !tutorial.join("system/controlDict").is_file() {
        return Err(GritError::Backend {
            backend: "openfoam-examples".into(),
            message: format!(
                "{DAM_BREAK_TUTORIAL} not found: apt-get install openfoam-examples=1912.200626-1"
            ),
        });
    }
    let tmp = tempfile::Builder::new()
        .prefix("grit-stock-dambreak-")
        .tempdir()
        .map_err(|e| GritError::io("When creating a temporary directory", e))?;
    let (of_dir, grit_dir) = (tmp.path().join("interFoam"), tmp.path().join("grit"));
    copy_dir(tutorial, &of_dir)?;
    copy_dir(tutorial, &grit_dir)?;
    let mut of_wall = 0.0;
    for app in ["blockMesh", "setFields", "interFoam"] {
        of_wall += run_foam_app(app, &of_dir)?.1;
    }
    let case = read_case(&grit_dir)?;
    let setup = &case.setup;
    let n = setup.mesh.n_cells();
    let label = "stock damBreak";
    let mut v = Vec::new();

    // grit's block mesh against Debian's blockMesh: the same cells in the same order.
    let of_mesh = read_poly_mesh(&of_dir.join("constant/polyMesh"))?;
    let (lo, hi) = of_mesh.bounds();
    let size = norm(sub(hi, lo));
    let dx = if of_mesh.n_cells() == n {
        (0..n)
            .map(|c| norm(sub(of_mesh.cell_centres[c], setup.mesh.cell_centres[c])))
            .fold(0.0, f64::max)
            / size
    } else {
        f64::INFINITY
    };
    v.push(Check::judged(
        format!("{label}: grit's block mesh vs blockMesh, cell centres"),
        "blockMesh",
        n as f64,
        of_mesh.n_cells() as f64,
        dx,
        5e-10,
        "max |Δx_c| / domain diagonal, cells in order; blockMesh writes points to 10 significant \
         digits (a rounding of up to 5e-10 of each coordinate)",
    ));

    // interFoam's fields at the write times up to COMPARED_TO.
    let mut reference = Vec::new();
    for (t, dir) in time_dirs(&of_dir)? {
        if t <= COMPARED_TO + 1e-9 {
            reference.push((t, read_internal_field(&dir.join("alpha.water"), n)?));
        }
    }
    let a0 = setup.alpha0.as_deref().unwrap_or_default();
    let a0_ref = read_internal_field(&of_dir.join("0/alpha.water"), n)?;
    let da0 = a0
        .iter()
        .zip(&a0_ref)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    v.push(Check::judged(
        format!("{label}: grit's setFields vs setFields, initial alpha.water"),
        "setFields",
        a0.iter().sum::<f64>(),
        a0_ref.iter().sum::<f64>(),
        da0,
        0.0,
        "max over cells |Δα|",
    ));
    let of_log = std::fs::read_to_string(of_dir.join("log.interFoam"))
        .map_err(|e| GritError::io("When reading log.interFoam", e))?;
    let of_steps = of_log.lines().filter(|l| l.starts_with("Time = ")).count();
    // interFoam's Δt of its first steps, as its log prints them (6 significant digits).
    let of_dt: Vec<f64> = of_log
        .lines()
        .filter_map(|l| l.strip_prefix("deltaT = ")?.trim().parse().ok())
        .take(FIRST_STEPS)
        .collect();
    v.push(Check::info(
        format!("{label}: interFoam wall time to t = 1 s (blockMesh, setFields, interFoam)"),
        "interFoam",
        of_wall,
        f64::NAN,
        format!("{of_steps} steps"),
    ));

    let mut run = case.clone();
    run.run.end = COMPARED_TO;
    for (name, engine) in [
        ("native", FluidEngine::Native),
        ("plugin", FluidEngine::Openfoam),
    ] {
        let mut at_writes: Vec<(f64, Vec<f64>)> = Vec::new();
        let opts = RunOptions {
            out: tmp.path().join(format!("run-{name}")),
            threads: 1,
            progress: false,
            quiet: true,
        };
        let s = run_foam_case(&run, engine, &opts, |f: &dyn VofBackend| {
            at_writes.push((f.time(), f.alpha().unwrap_or_default().to_vec()));
            Ok(())
        })?;
        let csv = std::fs::read_to_string(opts.out.join("fluid.csv"))
            .map_err(|e| GritError::io("When reading fluid.csv", e))?;
        let dt: Vec<f64> = csv
            .lines()
            .skip(1)
            .filter_map(|l| l.split(',').nth(2)?.parse().ok())
            .take(FIRST_STEPS)
            .collect();
        let ddt = if dt.len() == of_dt.len() && dt.len() == FIRST_STEPS {
            dt.iter()
                .zip(&of_dt)
                .map(|(a, b)| (a - b).abs() / b)
                .fold(0.0, f64::max)
        } else {
            f64::INFINITY
        };
        v.push(Check::judged(
            format!("{label}: {name} first {FIRST_STEPS} time steps vs interFoam"),
            "interFoam",
            dt.last().copied().unwrap_or(f64::NAN),
            of_dt.last().copied().unwrap_or(f64::NAN),
            ddt,
            1e-5,
            "max relative |ΔΔt| (maxCo, the 20 % growth limit, the writes; interFoam's log \
             prints 6 digits)",
        ));
        let (mut front, mut column, mut volume, mut alpha) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut missing = Vec::new();
        let mut wet = Vec::new();
        let mut wet_off = 0.0f64;
        for (t, a_ref) in &reference {
            let Some((_, a)) = at_writes.iter().find(|(tg, _)| (tg - t).abs() < 1e-9) else {
                missing.push(*t);
                continue;
            };
            let [f_ref, c_ref, v_ref, w_ref] = measures(setup, a_ref);
            let [f, c, vol, w] = measures(setup, a);
            wet.push(format!("{t}: {w:.4} ({w_ref:.4})"));
            wet_off = wet_off.max((w - w_ref).abs() / cell_size_at(setup, 1, 0, w_ref));
            front = front.max((f - f_ref).abs() / cell_size_at(setup, 1, 0, f_ref));
            column = column.max((c - c_ref).abs() / cell_size_at(setup, 0, 1, c_ref));
            volume = volume.max((vol - v_ref).abs() / v_ref);
            alpha = alpha.max(
                a.iter()
                    .zip(a_ref)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max),
            );
        }
        let times = format!(
            "{} write times to {COMPARED_TO} s{}",
            reference.len(),
            if missing.is_empty() {
                String::new()
            } else {
                format!("; grit wrote no fields at {missing:?}")
            }
        );
        let worst = |x: f64| if missing.is_empty() { x } else { f64::INFINITY };
        v.push(Check::judged(
            format!("{label}: {name} surge front vs interFoam"),
            "interFoam",
            front,
            0.0,
            worst(front),
            1.0,
            format!("max over {times} of |Δx_front| / the floor cell's width there"),
        ));
        v.push(Check::judged(
            format!("{label}: {name} column height at the left wall vs interFoam"),
            "interFoam",
            column,
            0.0,
            worst(column),
            1.0,
            format!("max of |Δh| / the wall cell's height there ({times})"),
        ));
        v.push(Check::judged(
            format!("{label}: {name} water volume vs interFoam"),
            "interFoam",
            volume,
            0.0,
            worst(volume),
            0.01,
            format!("max of |ΔV| / V ({times})"),
        ));
        v.push(Check::judged(
            format!("{label}: {name} rightmost wet floor cell vs interFoam"),
            "interFoam",
            wet_off,
            0.0,
            worst(wet_off),
            1.0,
            format!(
                "max of |Δx| / the floor cell's width there, x [m] where the floor is last \
                 wet (α ≥ 0.5; at 0.5 s the splash beyond the obstacle) at t [s]: grit \
                 (interFoam): {}",
                wet.join(", ")
            ),
        ));
        v.push(Check::info(
            format!("{label}: {name} alpha vs interFoam"),
            "interFoam",
            alpha,
            0.0,
            format!(
                "max over cells and write times |Δα| (solvers stop at relTol 0.05); {} steps \
                 to {} s in {:.1} s, water volume {:.6e} -> {:.6e} m^3",
                s.steps, s.time, s.wall_s, s.phase1_volume.0, s.phase1_volume.1
            ),
        ));
    }
    Ok(v)
}
