//! A fluid-only run: an interFoam case directory ([`crate::foam_case`]) on the native VOF or
//! the OpenFOAM plugin, in interFoam's time loop, with progress, `fluid.csv` (one row per
//! step) and a VTK file per write time in `fluid.pvd` for ParaView.
use super::driver::RunOptions;
use super::paraview::Collection;
use super::production::fluid_backend;
use super::progress::Progress;
use crate::case::FluidEngine;
use crate::error::{GritError, Result};
use crate::fluid::fvc;
use crate::fluid::vof_setup::VofBackend;
use crate::fluid::CouplingFields;
use crate::foam_case::FoamCase;
use crate::post::vtk::{write_fluid_cells, FluidCellFields};
use crate::vec3::norm;
use std::io::Write;
use std::time::Instant;

/// What a fluid-only run did.
#[derive(Clone, Debug)]
pub struct FluidRunSummary {
    pub steps: usize,
    pub time: f64,
    pub wall_s: f64,
    /// Σ α₁ V at the start and at the end [m³].
    pub phase1_volume: (f64, f64),
}

/// Σ α₁ V of a backend [m³] (0 for one phase).
pub fn phase1_volume(f: &dyn VofBackend) -> f64 {
    let m = f.mesh();
    f.alpha().map_or(0.0, |a| {
        a.iter().zip(&m.cell_volumes).map(|(a, v)| a * v).sum()
    })
}

/// Run `case` on `engine`, writing into `opts.out`; `on_write(f)` at t = 0 and at each write
/// time after the files are written.
pub fn run_foam_case(
    case: &FoamCase,
    engine: FluidEngine,
    opts: &RunOptions,
    mut on_write: impl FnMut(&dyn VofBackend) -> Result<()>,
) -> Result<FluidRunSummary> {
    let start = Instant::now();
    let out = &opts.out;
    let vtk_dir = out.join("vtk");
    std::fs::create_dir_all(&vtk_dir)
        .map_err(|e| GritError::io(format!("When creating {}", vtk_dir.display()), e))?;
    let mut f = fluid_backend(engine, &case.setup)?;
    let alpha_name = match &case.setup.phases {
        crate::fluid::vof_setup::Phases::Two(t) => t.names[0].clone(),
        crate::fluid::vof_setup::Phases::One(_) => String::new(),
    };
    let csv_path = out.join("fluid.csv");
    let mut csv = std::io::BufWriter::new(
        std::fs::File::create(&csv_path)
            .map_err(|e| GritError::io(format!("When creating {}", csv_path.display()), e))?,
    );
    let io = |e| GritError::io(format!("When writing {}", csv_path.display()), e);
    writeln!(csv, "step,time,dt,courant,alpha_{alpha_name}_volume,u_max").map_err(io)?;
    let mut pvd = Collection::fresh(out.join("fluid.pvd"))?;
    let n = case.setup.mesh.n_cells();
    let mut written = 0usize;
    let mut write = |f: &dyn VofBackend, pvd: &mut Collection| -> Result<()> {
        let path = vtk_dir.join(format!("fluid_{written:05}.vtk"));
        let eps = vec![1.0; n];
        let zero = vec![[0.0; 3]; n];
        write_fluid_cells(
            &path,
            &format!("{} t = {} s", case.dir.display(), f.time()),
            f.mesh(),
            &FluidCellFields {
                eps: &eps,
                u: f.u(),
                p: f.p(),
                u_p: &zero,
                alpha: f.alpha().map(|a| (alpha_name.as_str(), a)),
            },
        )?;
        pvd.add(f.time(), &path)?;
        written += 1;
        Ok(())
    };
    write(f.as_ref(), &mut pvd)?;
    on_write(f.as_ref())?;
    let v0 = phase1_volume(f.as_ref());
    let end = case.run.end;
    let (unit, per_s) = if end >= 0.1 {
        ("ms", 1e3)
    } else {
        ("µs", 1e6)
    };
    let progress = Progress::in_time(
        opts.progress,
        opts.quiet,
        "interFoam case",
        (end * per_s).ceil() as u64,
        unit,
    );
    let mut row_err = None;
    let steps = case.run.run(
        f.as_mut(),
        |_| CouplingFields::clear(n),
        |f, step| {
            let co = fvc::flux_courant(f.mesh(), f.phi(), f.dt(), |_| true);
            let u_max = f.u().iter().map(|&u| norm(u)).fold(0.0, f64::max);
            if let Err(e) = writeln!(
                csv,
                "{step},{:.12e},{:.6e},{co:.6e},{:.12e},{u_max:.6e}",
                f.time(),
                f.dt(),
                phase1_volume(f)
            ) {
                row_err.get_or_insert(e);
            }
            progress.update(
                (f.time() * per_s) as u64,
                &format!("step {step}, t = {:.4e} s, dt = {:.3e} s", f.time(), f.dt()),
            );
        },
        |f, _| {
            write(f, &mut pvd)?;
            on_write(f)
        },
    );
    progress.finish();
    csv.flush().map_err(io)?;
    if let Some(e) = row_err {
        return Err(io(e));
    }
    let steps = steps?;
    Ok(FluidRunSummary {
        steps,
        time: f.time(),
        wall_s: start.elapsed().as_secs_f64(),
        phase1_volume: (v0, phase1_volume(f.as_ref())),
    })
}
