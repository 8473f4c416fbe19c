//! Running Debian's stock `interFoam` (package `openfoam`) on a [`FluidSetup`], the reference
//! of the particle-free VOF validation: the same mesh, fields, schemes and solver settings
//! as the plugin's case, in interFoam's own case format (PIMPLE dictionary,
//! fixedFluxPressure, hRef).
use super::case::{self, Flavour};
use super::ffi;
use crate::error::{GritError, Result};
use crate::fluid::time_step::TimeStepControl;
use crate::fluid::vof_setup::FluidSetup;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Fields interFoam wrote at its last time.
#[derive(Clone, Debug)]
pub struct InterFoamResult {
    pub case_dir: PathBuf,
    pub time: f64,
    pub steps: usize,
    pub alpha: Vec<f64>,
    /// 3 values per cell.
    pub u: Vec<f64>,
    pub p_rgh: Vec<f64>,
    /// interFoam's p = p_rgh + ρ gh (no p_ref).
    pub p: Vec<f64>,
    /// The least and greatest α over the run, from the log's Min()/Max() after each alpha
    /// solve (NaN without them).
    pub alpha_range: (f64, f64),
    pub wall_s: f64,
}

/// Path of one of Debian's OpenFOAM applications (interFoam, blockMesh, setFields).
fn foam_binary(app: &str) -> Result<PathBuf> {
    for d in std::env::var("PATH")
        .unwrap_or_default()
        .split(':')
        .chain(["/usr/bin"])
    {
        let p = Path::new(d).join(app);
        if p.is_file() {
            return Ok(p);
        }
    }
    Err(GritError::Backend {
        backend: app.into(),
        message: format!("{app} not found (apt-get install openfoam)"),
    })
}

/// Run Debian's OpenFOAM application `app` on the case in `dir`, its output in
/// `dir/log.<app>`; returns its standard output and the wall time.
pub fn run_foam_app(app: &str, dir: &Path) -> Result<(String, f64)> {
    let bin = foam_binary(app)?;
    let t0 = Instant::now();
    let out = Command::new(&bin)
        .arg("-case")
        .arg(dir)
        .envs(ffi::foam_env())
        .output()
        .map_err(|e| GritError::io(format!("When running {}", bin.display()), e))?;
    let wall_s = t0.elapsed().as_secs_f64();
    let log = dir.join(format!("log.{app}"));
    std::fs::write(&log, [&out.stdout[..], &out.stderr[..]].concat())
        .map_err(|e| GritError::io(format!("When writing {}", log.display()), e))?;
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.status.success() {
        let all = format!("{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
        let lines: Vec<&str> = all.lines().collect();
        let tail = lines[lines.len().saturating_sub(30)..].join("\n");
        return Err(GritError::Backend {
            backend: app.into(),
            message: format!("failed ({}) in {}:\n{tail}", out.status, dir.display()),
        });
    }
    Ok((stdout, wall_s))
}

/// Run interFoam for `n_steps` fixed steps of `setup.ctl.dt` in `dir` (created).
pub fn run_interfoam(setup: &FluidSetup, n_steps: usize, dir: &Path) -> Result<InterFoamResult> {
    run_interfoam_with(setup, n_steps, None, dir)
}

/// [`run_interfoam`] to `n_steps` x the setup's Δt in interFoam's adjustable steps under
/// `adjust` (fixed steps: `None`).
pub fn run_interfoam_with(
    setup: &FluidSetup,
    n_steps: usize,
    adjust: Option<TimeStepControl>,
    dir: &Path,
) -> Result<InterFoamResult> {
    let alpha_name = case::alpha_name(setup)
        .ok_or_else(|| GritError::invalid("fluid.phases", "one", "interFoam needs two phases"))?;
    let _ = std::fs::remove_dir_all(dir);
    case::write_case(setup, dir, Flavour::InterFoam { n_steps, adjust })?;
    let (stdout, wall_s) = run_foam_app("interFoam", dir)?;
    let (time, tdir) = time_dirs(dir)?.pop().ok_or_else(|| GritError::Backend {
        backend: "interFoam".into(),
        message: format!("no time directory written in {}", dir.display()),
    })?;
    let n = setup.mesh.n_cells();
    Ok(InterFoamResult {
        case_dir: dir.to_path_buf(),
        time,
        // The steps interFoam ran: one "Time = " line each.
        steps: stdout.lines().filter(|l| l.starts_with("Time = ")).count(),
        alpha: case::read_internal_field(&tdir.join(&alpha_name), n)?,
        u: case::read_internal_field(&tdir.join("U"), n)?,
        p_rgh: case::read_internal_field(&tdir.join("p_rgh"), n)?,
        p: case::read_internal_field(&tdir.join("p"), n)?,
        alpha_range: alpha_range(&stdout, &alpha_name),
        wall_s,
    })
}

/// The time directories after 0 of the case in `dir`, earliest first.
pub fn time_dirs(dir: &Path) -> Result<Vec<(f64, PathBuf)>> {
    let list = |e| GritError::io(format!("When listing {}", dir.display()), e);
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).map_err(list)? {
        let e = e.map_err(list)?;
        if let Ok(t) = e.file_name().to_string_lossy().parse::<f64>() {
            if t > 0.0 {
                v.push((t, e.path()));
            }
        }
    }
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(v)
}

/// The least and greatest α₁ in interFoam's log lines "... Min(alpha.X) = a  Max(alpha.X) = b".
fn alpha_range(log: &str, alpha_name: &str) -> (f64, f64) {
    let (min_key, max_key) = (
        format!("Min({alpha_name}) = "),
        format!("Max({alpha_name}) = "),
    );
    let value = |line: &str, key: &str| -> Option<f64> {
        let rest = &line[line.find(key)? + key.len()..];
        rest.split_whitespace().next()?.parse().ok()
    };
    let (mut lo, mut hi) = (f64::NAN, f64::NAN);
    for line in log.lines() {
        if let (Some(a), Some(b)) = (value(line, &min_key), value(line, &max_key)) {
            lo = if lo.is_nan() { a } else { lo.min(a) };
            hi = if hi.is_nan() { b } else { hi.max(b) };
        }
    }
    (lo, hi)
}
