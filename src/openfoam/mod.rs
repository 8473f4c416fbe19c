//! The OpenFOAM fluid backend: Debian's OpenFOAM v1912 libraries driven through grit's
//! plugin (openfoam-ext/gritFoam.C, C ABI in openfoam-ext/grit_openfoam.h).
//!
//! [`OpenFoamFluid::new`] writes the OpenFOAM case from a [`FluidSetup`] ([`case`]: the grit
//! mesh as constant/polyMesh, 0/, constant/, system/), loads the plugin ([`ffi`], after
//! setting `WM_PROJECT_DIR`) and opens the case. It implements [`FluidBackend`] stage by stage
//! (pre_solve / momentum_predictor / pressure_corrector / post_solve) and [`VofBackend`], so
//! that it can stand wherever [`crate::fluid::NativeFluid`] or
//! [`crate::fluid::vof::NativeVof`] does.
pub mod case;
pub mod ffi;
pub mod interfoam;

use crate::dem::Vec3;
use crate::error::{GritError, Result};
use crate::fluid::vof_setup::{FluidSetup, Phases, VofBackend};
use crate::fluid::{CouplingFields, FluidBackend, SolveStats, StepReport};
use crate::mesh::PolyMesh;
use ffi::{Api, Handle};
use std::ffi::c_int;
use std::path::{Path, PathBuf};

/// Where the case lives: a temporary directory removed on drop, or one the caller keeps.
enum CaseDir {
    Temp(tempfile::TempDir),
    Kept(PathBuf),
}

impl CaseDir {
    fn path(&self) -> &Path {
        match self {
            CaseDir::Temp(t) => t.path(),
            CaseDir::Kept(p) => p,
        }
    }
}

/// The OpenFOAM plugin as a grit fluid backend.
pub struct OpenFoamFluid {
    api: &'static Api,
    h: Handle,
    mesh: PolyMesh,
    phases: Phases,
    dt: f64,
    p_ref: f64,
    case_dir: CaseDir,
    step: u64,
    time: f64,
    u: Vec<Vec3>,
    p: Vec<f64>,
    grad_p: Vec<Vec3>,
    div_tau: Vec<Vec3>,
    alpha: Option<Vec<f64>>,
    rho: Vec<f64>,
    mu: Vec<f64>,
    eps: Vec<f64>,
    phi: Vec<f64>,
    alpha_phi: Option<Vec<f64>>,
    phi_alpha: Option<Vec<f64>>,
    raw: [f64; ffi::REPORT_LEN],
    report: StepReport,
    stage: Stage,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    Idle,
    PreSolved,
    Predicted,
    Corrected,
}

fn to_vec3(v: &[f64]) -> Vec<Vec3> {
    v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

fn flat(v: &[Vec3]) -> Vec<f64> {
    v.iter().flat_map(|x| x.iter().copied()).collect()
}

impl OpenFoamFluid {
    /// Write the case (into `case_dir`, kept, or a temporary directory) and open it in the
    /// plugin.
    pub fn new(setup: &FluidSetup, case_dir: Option<&Path>) -> Result<Self> {
        setup.check()?;
        let api = ffi::api()?;
        let dir = match case_dir {
            Some(p) => {
                std::fs::create_dir_all(p)
                    .map_err(|e| GritError::io(format!("When creating {}", p.display()), e))?;
                CaseDir::Kept(p.to_path_buf())
            }
            None => CaseDir::Temp(
                tempfile::Builder::new()
                    .prefix("grit-openfoam-")
                    .tempdir()
                    .map_err(|e| GritError::io("When creating a temporary OpenFOAM case", e))?,
            ),
        };
        let p_ref = case::write_case(setup, dir.path(), case::Flavour::Plugin)?;
        let cdir = ffi::cstring(&dir.path().to_string_lossy());
        let mut err = vec![0 as std::ffi::c_char; 4096];
        let h = {
            let _g = ffi::lock();
            // SAFETY: valid NUL-terminated path and error buffer of the stated length.
            unsafe { (api.create)(cdir.as_ptr(), err.as_mut_ptr(), err.len() as c_int) }
        };
        if h.is_null() {
            // SAFETY: the plugin NUL-terminates err.
            let msg = unsafe { std::ffi::CStr::from_ptr(err.as_ptr()) }
                .to_string_lossy()
                .into_owned();
            return Err(GritError::Backend {
                backend: "openfoam".into(),
                message: format!("opening case {}: {msg}", dir.path().display()),
            });
        }
        let mesh = setup.mesh.clone();
        let nc = mesh.n_cells();
        let nf = mesh.n_faces();
        let mut s = OpenFoamFluid {
            api,
            h,
            mesh,
            phases: setup.phases.clone(),
            dt: setup.ctl.dt,
            p_ref,
            case_dir: dir,
            step: 0,
            time: 0.0,
            u: vec![[0.0; 3]; nc],
            p: vec![0.0; nc],
            grad_p: vec![[0.0; 3]; nc],
            div_tau: vec![[0.0; 3]; nc],
            alpha: None,
            rho: vec![0.0; nc],
            mu: vec![0.0; nc],
            eps: vec![1.0; nc],
            phi: vec![0.0; nf],
            alpha_phi: None,
            phi_alpha: None,
            raw: [0.0; ffi::REPORT_LEN],
            report: StepReport::default(),
            stage: Stage::Idle,
        };
        let mut sizes = [0 as c_int; 4];
        s.call("sizes", |a, h| unsafe { (a.sizes)(h, sizes.as_mut_ptr()) })?;
        if sizes[0] as usize != nc
            || sizes[1] as usize != nf
            || sizes[2] as usize != s.mesh.n_internal_faces()
        {
            return Err(GritError::Backend {
                backend: "openfoam".into(),
                message: format!(
                    "OpenFOAM read {} cells / {} faces / {} internal faces, grit's mesh has {nc} / {nf} / {}",
                    sizes[0],
                    sizes[1],
                    sizes[2],
                    s.mesh.n_internal_faces()
                ),
            });
        }
        // OpenFOAM's geometry must be grit's (same primitiveMesh algorithms).
        let c = s.cell_field("C", 3)?;
        let v = s.cell_field("V", 1)?;
        let mut worst = 0.0f64;
        for i in 0..nc {
            let l = s.mesh.cell_length(i);
            for k in 0..3 {
                worst = worst.max((c[3 * i + k] - s.mesh.cell_centres[i][k]).abs() / l);
            }
            worst = worst.max((v[i] - s.mesh.cell_volumes[i]).abs() / s.mesh.cell_volumes[i]);
        }
        if worst > 1e-8 {
            return Err(GritError::Backend {
                backend: "openfoam".into(),
                message: format!(
                    "cell centres/volumes differ from grit's by {worst:.2e} (relative)"
                ),
            });
        }
        s.set_dt(setup.ctl.dt);
        if let Some(u0) = &setup.u0 {
            let f = flat(u0);
            let name = ffi::cstring("U");
            s.call("set U", |a, h| unsafe {
                (a.set_cell_field)(h, name.as_ptr(), f.as_ptr(), f.len() as c_int)
            })?;
        }
        if let (Phases::Two(_), Some(a0)) = (&setup.phases, &setup.alpha0) {
            let name = ffi::cstring("alpha");
            s.call("set alpha", |a, h| unsafe {
                (a.set_cell_field)(h, name.as_ptr(), a0.as_ptr(), a0.len() as c_int)
            })?;
        }
        s.pull()?;
        Ok(s)
    }

    /// The case directory (kept or temporary).
    pub fn case_dir(&self) -> &Path {
        self.case_dir.path()
    }
    /// The plugin's path.
    pub fn plugin_path(&self) -> &Path {
        &self.api.path
    }
    /// p = p_rgh + ρ g·(x - x_ref) + p_ref.
    pub fn p_ref(&self) -> f64 {
        self.p_ref
    }
    /// The raw report of the last step (see grit_openfoam.h).
    pub fn raw_report(&self) -> &[f64; ffi::REPORT_LEN] {
        &self.raw
    }

    fn call(&self, what: &str, f: impl FnOnce(&Api, Handle) -> c_int) -> Result<()> {
        let _g = ffi::lock();
        let rc = f(self.api, self.h);
        if rc != 0 {
            return Err(GritError::Backend {
                backend: "openfoam".into(),
                message: format!("{what}: {}", ffi::last_error(self.api, self.h)),
            });
        }
        Ok(())
    }

    fn cell_field(&self, name: &str, ncomp: usize) -> Result<Vec<f64>> {
        let mut out = vec![0.0; ncomp * self.mesh.n_cells()];
        let n = ffi::cstring(name);
        self.call(&format!("get {name}"), |a, h| unsafe {
            (a.get_cell_field)(h, n.as_ptr(), out.as_mut_ptr(), out.len() as c_int)
        })?;
        Ok(out)
    }

    fn face_flux(&self, name: &str) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.mesh.n_faces()];
        let n = ffi::cstring(name);
        self.call(&format!("get {name}"), |a, h| unsafe {
            (a.get_face_flux)(h, n.as_ptr(), out.as_mut_ptr(), out.len() as c_int)
        })?;
        Ok(out)
    }

    /// Copy every output field out of OpenFOAM.
    fn pull(&mut self) -> Result<()> {
        self.u = to_vec3(&self.cell_field("U", 3)?);
        self.p = self.cell_field("p", 1)?;
        self.grad_p = to_vec3(&self.cell_field("grad_p", 3)?);
        self.div_tau = to_vec3(&self.cell_field("div_tau", 3)?);
        self.rho = self.cell_field("rho", 1)?;
        self.mu = self.cell_field("mu", 1)?;
        self.eps = self.cell_field("eps", 1)?;
        self.phi = self.face_flux("phi")?;
        if self.phases.is_two_phase() {
            self.alpha = Some(self.cell_field("alpha", 1)?);
            self.alpha_phi = Some(self.face_flux("alphaPhi")?);
            self.phi_alpha = Some(self.face_flux("phiAlpha")?);
        }
        // SAFETY: live handle.
        self.time = {
            let _g = ffi::lock();
            unsafe { (self.api.time)(self.h) }
        };
        Ok(())
    }

    fn check_stage(&self, want: Stage, what: &str) -> Result<()> {
        if self.stage != want {
            return Err(GritError::Backend {
                backend: "openfoam".into(),
                message: format!("{what} called out of order (after {:?})", self.stage),
            });
        }
        Ok(())
    }
}

impl Drop for OpenFoamFluid {
    fn drop(&mut self) {
        let _g = ffi::lock();
        // SAFETY: h came from create and is destroyed once.
        unsafe { (self.api.destroy)(self.h) };
    }
}

fn stats(init: f64, fin: f64, it: f64) -> SolveStats {
    SolveStats {
        initial_residual: init,
        final_residual: fin,
        iterations: it as usize,
    }
}

impl FluidBackend for OpenFoamFluid {
    fn mesh(&self) -> &PolyMesh {
        &self.mesh
    }
    fn time(&self) -> f64 {
        self.time
    }
    fn dt(&self) -> f64 {
        self.dt
    }
    fn set_dt(&mut self, dt: f64) {
        let _ = self.call("set_dt", |a, h| unsafe { (a.set_dt)(h, dt) });
        self.dt = dt;
    }
    /// One phase: its density. Two phases: the volume mean of the mixture density
    /// (per-cell values: [`VofBackend::rho_cells`]).
    fn rho(&self) -> f64 {
        match &self.phases {
            Phases::One(p) => p.rho,
            Phases::Two(_) => volume_mean(&self.mesh, &self.rho),
        }
    }
    fn mu(&self) -> f64 {
        match &self.phases {
            Phases::One(p) => p.mu(),
            Phases::Two(_) => volume_mean(&self.mesh, &self.mu),
        }
    }
    fn pre_solve(&mut self, c: &CouplingFields) -> Result<()> {
        let nc = self.mesh.n_cells();
        c.check(nc)?;
        let f = flat(&c.f_explicit);
        let us = flat(&c.u_p_avg);
        self.call("pre_solve", |a, h| unsafe {
            (a.pre_solve)(h, c.eps.as_ptr(), c.ksl.as_ptr(), f.as_ptr(), us.as_ptr())
        })?;
        self.step += 1;
        self.time += self.dt;
        self.stage = Stage::PreSolved;
        Ok(())
    }
    fn momentum_predictor(&mut self) -> Result<()> {
        self.check_stage(Stage::PreSolved, "momentum_predictor")?;
        self.call("momentum_predictor", |a, h| unsafe {
            (a.momentum_predictor)(h)
        })?;
        self.stage = Stage::Predicted;
        Ok(())
    }
    fn pressure_corrector(&mut self) -> Result<()> {
        self.check_stage(Stage::Predicted, "pressure_corrector")?;
        self.call("pressure_corrector", |a, h| unsafe {
            (a.pressure_corrector)(h)
        })?;
        self.stage = Stage::Corrected;
        Ok(())
    }
    fn post_solve(&mut self) -> Result<StepReport> {
        self.check_stage(Stage::Corrected, "post_solve")?;
        let mut raw = [0.0; ffi::REPORT_LEN];
        self.call("post_solve", |a, h| unsafe {
            (a.post_solve)(h, raw.as_mut_ptr(), ffi::REPORT_LEN as c_int)
        })?;
        self.raw = raw;
        self.pull()?;
        self.stage = Stage::Idle;
        let (courant_mean, courant_max) = crate::fluid::fvc::courant(&self.mesh, &self.u, self.dt);
        self.report = StepReport {
            time: self.time,
            step: self.step,
            dt: self.dt,
            courant_mean,
            courant_max,
            courant_flux_max: raw[11],
            u_solve: stats(raw[0], raw[1], raw[2]),
            p_solve_first: stats(raw[3], raw[4], raw[5]),
            p_solve_last: stats(raw[6], raw[7], raw[8]),
            p_iterations: raw[9] as usize,
            continuity_error: raw[10],
        };
        let bad = self.u.iter().position(|u| !u.iter().all(|x| x.is_finite()));
        let bad_p = self.p.iter().position(|p| !p.is_finite());
        if let Some(c) = bad.or(bad_p) {
            return Err(GritError::Unstable {
                stage: "fluid (openfoam)".into(),
                step: self.step,
                sign: format!("non-finite velocity or pressure in cell {c}"),
                cause: "CFD time step too large, or inconsistent coupling fields".into(),
                fix: "reduce fluid dt or check eps/ksl from the coupling".into(),
            });
        }
        Ok(self.report)
    }
    fn u(&self) -> &[Vec3] {
        &self.u
    }
    fn p(&self) -> &[f64] {
        &self.p
    }
    fn grad_p(&self) -> &[Vec3] {
        &self.grad_p
    }
    fn div_tau(&self) -> &[Vec3] {
        &self.div_tau
    }
    fn last_report(&self) -> StepReport {
        self.report
    }
}

fn volume_mean(m: &PolyMesh, v: &[f64]) -> f64 {
    let mut s = 0.0;
    let mut w = 0.0;
    for c in 0..m.n_cells() {
        s += v[c] * m.cell_volumes[c];
        w += m.cell_volumes[c];
    }
    s / w
}

impl VofBackend for OpenFoamFluid {
    fn phases(&self) -> &Phases {
        &self.phases
    }
    fn alpha(&self) -> Option<&[f64]> {
        self.alpha.as_deref()
    }
    fn phi(&self) -> &[f64] {
        &self.phi
    }
    fn alpha_phi(&self) -> Option<&[f64]> {
        self.alpha_phi.as_deref()
    }
    fn alpha_step_phi(&self) -> Option<&[f64]> {
        self.phi_alpha.as_deref()
    }
    fn rho_cells(&self) -> &[f64] {
        &self.rho
    }
    fn mu_cells(&self) -> &[f64] {
        &self.mu
    }
    fn eps(&self) -> &[f64] {
        &self.eps
    }
}
