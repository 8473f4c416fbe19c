//! An interFoam case directory read into a [`FluidSetup`] and its [`RunControl`]: the mesh
//! (constant/polyMesh, or system/blockMeshDict meshed by grit), the phases and σ
//! (constant/transportProperties), g, the initial fields of 0/ with system/setFieldsDict
//! applied (as the tutorials' Allrun: blockMesh, setFields, interFoam), the boundary
//! conditions, the schemes, the solver controls and the time controls.
use super::block_mesh_dict::read_block_mesh_dict;
use super::dict::{Dict, FieldValue};
use super::set_fields::{self, InitialFields};
use crate::error::{GritError, Result};
use crate::fluid::time_step::{RunControl, TimeStepControl, WriteControl};
use crate::fluid::vof_setup::{FluidSetup, Phases, TwoPhaseProps};
use crate::fluid::{Convection, FluidBc, FluidProps, PisoControls, SolverControls};
use crate::mesh::{block_mesh, read_poly_mesh, PatchKind, PolyMesh};
use crate::vec3::*;
use std::path::{Path, PathBuf};

/// A fluid-only case read from an OpenFOAM case directory.
#[derive(Clone, Debug)]
pub struct FoamCase {
    pub dir: PathBuf,
    pub setup: FluidSetup,
    pub run: RunControl,
    /// Where grit runs the case differently from OpenFOAM, in words (printed before the run).
    pub notes: Vec<String>,
}

/// Whether `dir` looks like an OpenFOAM case (it has system/controlDict).
pub fn is_foam_case(dir: &Path) -> bool {
    dir.join("system").join("controlDict").is_file()
}

/// Read the interFoam case in `dir`.
pub fn read_case(dir: &Path) -> Result<FoamCase> {
    let read = |rel: &str| Dict::read(&dir.join(rel));
    let control = read("system/controlDict")?;
    let app = control.word("application")?;
    if app != "interFoam" {
        return Err(control.error(
            "application",
            format!("'{app}': grit runs interFoam cases (two phases, laminar) as fluid-only cases"),
        ));
    }
    let mut notes = Vec::new();
    let mesh = case_mesh(dir)?;
    let transport = read("constant/transportProperties")?;
    let (tp, sigma) = phases(&transport)?;
    let turbulence = dir.join("constant/turbulenceProperties");
    if turbulence.is_file() {
        let t = Dict::read(&turbulence)?;
        let sim = t.word("simulationType")?;
        if sim != "laminar" {
            return Err(t.error(
                "simulationType",
                format!("'{sim}': grit's fluid is laminar (model A); set simulationType laminar"),
            ));
        }
    }
    let g = read("constant/g")?.vector("value")?;
    // interFoam's gh = g·x - ghRef, ghRef = g·(cmptMag(g)/|g|) hRef (gh.H; hRef 0 without
    // constant/hRef), so x₀ = cmptMag(g)/|g| hRef. The
    // split p = p_rgh + ρ gh matters, since the momentum predictor meets the last step's
    // p_rgh with this step's ρ.
    let h_ref_file = dir.join("constant/hRef");
    let h_ref = if h_ref_file.is_file() {
        Dict::read(&h_ref_file)?.scalar("value")?
    } else {
        0.0
    };
    let g_mag = norm(g);

    let alpha_name = format!("alpha.{}", tp.names[0]);
    let u_dict = field_dict(dir, "U")?;
    let p_dict = field_dict(dir, "p_rgh")?;
    let a_dict = field_dict(dir, &alpha_name)?;
    let n = mesh.n_cells();
    let mut fields = InitialFields {
        alpha_name: alpha_name.clone(),
        alpha: scalar_field(&a_dict, "internalField", n)?,
        u: vector_field(&u_dict, "internalField", n)?,
    };
    let set_fields_dict = dir.join("system/setFieldsDict");
    if set_fields_dict.is_file() {
        set_fields::apply(&Dict::read(&set_fields_dict)?, &mesh, &mut fields)?;
    }

    let (bcs, inlet_alpha) = boundary_conditions(&mesh, &u_dict, &p_dict, &a_dict, g)?;
    let schemes = read("system/fvSchemes")?;
    let convection = schemes_convection(&schemes)?;
    let solution = read("system/fvSolution")?;
    let solvers = solution.dict("solvers")?;
    let pimple = solution.dict("PIMPLE")?;
    let p_solver = solver(solvers, "p_rgh")?;
    let p_final_solver = if solvers.get("p_rghFinal").is_some() {
        solver(solvers, "p_rghFinal")?
    } else {
        p_solver
    };
    // interFoam's one outer corrector is its final one: the momentum predictor solves with
    // UFinal (and fails without it); grit falls back to U.
    let u_solver = solver(
        solvers,
        if solvers.get("UFinal").is_some() {
            "UFinal"
        } else {
            "U"
        },
    )?;
    let alpha = solvers.dict(&alpha_name)?;
    if pimple.opt_label("nOuterCorrectors")?.unwrap_or(1) != 1 {
        return Err(pimple.error(
            "nOuterCorrectors",
            "grit's fluid is PISO (one outer corrector): set nOuterCorrectors 1",
        ));
    }
    for (key, ours) in [
        ("p_rgh", "PCG"),
        ("U", "BiCGStab"),
        (alpha_name.as_str(), "BiCGStab"),
    ] {
        let named = solvers
            .opt_dict(key)?
            .and_then(|d| d.opt_word("solver").ok()?);
        if let Some(s) = named.filter(|s| !s.contains(ours)) {
            notes.push(format!(
                "{}: solver {s} runs as grit's {ours} (tolerance, relTol and maxIter as written)",
                solvers.locate(key)
            ));
        }
    }
    let ctl = PisoControls {
        dt: control.scalar("deltaT")?,
        n_correctors: pimple.opt_label("nCorrectors")?.unwrap_or(1),
        n_non_orth: pimple.opt_label("nNonOrthogonalCorrectors")?.unwrap_or(0),
        momentum_predictor: pimple.opt_switch("momentumPredictor")?.unwrap_or(true),
        convection,
        gravity: g,
        p_solver,
        p_final_solver,
        u_solver,
        ..PisoControls::default()
    };
    let mut tp = tp;
    tp.sigma = sigma;
    tp.c_alpha = alpha.opt_scalar("cAlpha")?.unwrap_or(0.0);
    tp.n_alpha_corr = alpha.opt_label("nAlphaCorr")?.unwrap_or(1);
    tp.n_limiter_iter = alpha.opt_label("nLimiterIter")?.unwrap_or(3);
    // interFoam sub-cycles for nAlphaSubCycles > 1 and solves once otherwise (0 included).
    tp.n_alpha_sub_cycles = alpha.opt_label("nAlphaSubCycles")?.unwrap_or(1).max(1);
    tp.mules_corr = alpha.opt_switch("MULESCorr")?.unwrap_or(false);
    if tp.mules_corr {
        tp.alpha_solver = solver(solvers, &alpha_name)?;
    }
    tp.inlet_alpha = inlet_alpha;
    tp.correct_phi = pimple.opt_switch("correctPhi")?.unwrap_or(false);
    let mut setup = FluidSetup::new(mesh, Phases::Two(tp), bcs, ctl);
    setup.alpha0 = Some(fields.alpha);
    setup.u0 = Some(fields.u);
    setup.h_ref = Some(if g_mag > 0.0 {
        scale([g[0].abs(), g[1].abs(), g[2].abs()], h_ref / g_mag)
    } else {
        ZERO
    });
    setup.check()?;
    let run = run_control(&control)?;
    Ok(FoamCase {
        dir: dir.to_path_buf(),
        setup,
        run,
        notes,
    })
}

/// constant/polyMesh if it has a mesh, otherwise system/blockMeshDict meshed by grit.
fn case_mesh(dir: &Path) -> Result<PolyMesh> {
    let poly = dir.join("constant/polyMesh");
    if poly.join("faces").is_file() {
        return read_poly_mesh(&poly);
    }
    let bmd = [dir.join("system/blockMeshDict"), poly.join("blockMeshDict")]
        .into_iter()
        .find(|p| p.is_file())
        .ok_or_else(|| GritError::CaseFile {
            path: dir.display().to_string(),
            message: "no mesh: neither constant/polyMesh nor system/blockMeshDict".into(),
        })?;
    block_mesh(&read_block_mesh_dict(&Dict::read(&bmd)?)?)
}

/// The two phases of transportProperties (Newtonian) and σ.
fn phases(t: &Dict) -> Result<(TwoPhaseProps, f64)> {
    let mut c = super::Cursor::new(t, "phases")?;
    c.punct('(')?;
    let names = [c.word()?.to_string(), c.word()?.to_string()];
    c.punct(')')?;
    let props = |name: &str| -> Result<FluidProps> {
        let p = t.dict(name)?;
        let model = p.opt_word("transportModel")?.unwrap_or("Newtonian");
        if model != "Newtonian" {
            return Err(p.error(
                "transportModel",
                format!("'{model}': grit's fluids are Newtonian"),
            ));
        }
        Ok(FluidProps {
            rho: p.scalar("rho")?,
            nu: p.scalar("nu")?,
        })
    };
    let tp = TwoPhaseProps::new(&names[0], props(&names[0])?, &names[1], props(&names[1])?);
    let sigma = match t.get("sigma") {
        Some(_) => t.scalar("sigma")?,
        None => 0.0,
    };
    Ok((tp, sigma))
}

/// 0/<name>, or 0/<name>.orig as restore0Dir would copy it.
fn field_dict(dir: &Path, name: &str) -> Result<Dict> {
    let p = dir.join("0").join(name);
    let orig = dir.join("0").join(format!("{name}.orig"));
    let orig_dir = dir.join("0.orig").join(name);
    match [p, orig, orig_dir].into_iter().find(|p| p.is_file()) {
        Some(p) => Dict::read(&p),
        None => Err(GritError::CaseFile {
            path: dir.join("0").join(name).display().to_string(),
            message: format!("the initial field {name} is missing"),
        }),
    }
}

fn scalar_field(d: &Dict, key: &str, n: usize) -> Result<Vec<f64>> {
    match d.field(key)? {
        FieldValue::UniformScalar(x) => Ok(vec![x; n]),
        FieldValue::Scalars(v) if v.len() == n => Ok(v),
        FieldValue::Scalars(v) => Err(d.error(
            key,
            format!(
                "{} values for {n} cells: the field is not of this mesh",
                v.len()
            ),
        )),
        _ => Err(d.error(key, "expected a scalar field")),
    }
}

fn vector_field(d: &Dict, key: &str, n: usize) -> Result<Vec<Vec3>> {
    match d.field(key)? {
        FieldValue::UniformVector(x) => Ok(vec![x; n]),
        FieldValue::Vectors(v) if v.len() == n => Ok(v),
        FieldValue::Vectors(v) => Err(d.error(
            key,
            format!(
                "{} values for {n} entries: the field is not of this mesh",
                v.len()
            ),
        )),
        _ => Err(d.error(key, "expected a vector field")),
    }
}

/// The boundary condition of each patch from U, p_rgh and α's conditions, and α₁ of the fluid
/// entering through inlets.
fn boundary_conditions(
    mesh: &PolyMesh,
    u: &Dict,
    p: &Dict,
    a: &Dict,
    g: Vec3,
) -> Result<(Vec<FluidBc>, f64)> {
    let (ub, pb, ab) = (
        u.dict("boundaryField")?,
        p.dict("boundaryField")?,
        a.dict("boundaryField")?,
    );
    let mut bcs = Vec::new();
    let mut inlet_alpha: Option<f64> = None;
    let mut pressure_patches = 0;
    for patch in &mesh.patches {
        let name = patch.name.as_str();
        let (u, p, a) = (ub.dict(name)?, pb.dict(name)?, ab.dict(name)?);
        let (ut, pt, at) = (u.word("type")?, p.word("type")?, a.word("type")?);
        if patch.kind == PatchKind::Empty {
            for (d, t) in [(u, ut), (p, pt), (a, at)] {
                if t != "empty" {
                    return Err(d.error("type", format!("patch {name} is empty in the mesh")));
                }
            }
            bcs.push(FluidBc::Wall);
            continue;
        }
        let fixed_flux = matches!(pt, "fixedFluxPressure" | "zeroGradient");
        let unsupported = || {
            u.error(
                "type",
                format!(
                    "patch {name}: U {ut}, p_rgh {pt}, {} {at}: grit reads a wall (noSlip or \
                     fixedValue 0; fixedFluxPressure; zeroGradient), a slip wall (slip), an \
                     inlet (fixedValue U; fixedFluxPressure; fixedValue α), an outlet \
                     (zeroGradient or inletOutlet U; fixedValue p_rgh; zeroGradient or \
                     inletOutlet α) and an atmosphere (pressureInletOutletVelocity; \
                     totalPressure; inletOutlet with inletValue 0)",
                    a.locate("type")
                ),
            )
        };
        let bc = match ut {
            "noSlip" if fixed_flux && at == "zeroGradient" => FluidBc::Wall,
            "slip" if fixed_flux && at == "zeroGradient" => FluidBc::Slip,
            "fixedValue" if fixed_flux => {
                let v = match u.field("value")? {
                    FieldValue::UniformVector(v) => vec![v; patch.size],
                    FieldValue::Vectors(v) if v.len() == patch.size => v,
                    _ => return Err(u.error("value", format!("patch {name}: one vector per face"))),
                };
                if v.iter().all(|x| *x == ZERO) && at == "zeroGradient" {
                    FluidBc::Wall
                } else if at == "fixedValue" {
                    let x = match a.field("value")? {
                        FieldValue::UniformScalar(x) => x,
                        _ => {
                            return Err(a.error(
                                "value",
                                format!("patch {name}: grit's inlets bring one uniform α"),
                            ))
                        }
                    };
                    if inlet_alpha.is_some_and(|y| y != x) {
                        return Err(a.error("value", "every inlet must bring the same α"));
                    }
                    inlet_alpha = Some(x);
                    FluidBc::Inlet(v)
                } else {
                    return Err(unsupported());
                }
            }
            "pressureInletOutletVelocity" if pt == "totalPressure" && at == "inletOutlet" => {
                if a.field("inletValue")? != FieldValue::UniformScalar(0.0) {
                    return Err(a.error(
                        "inletValue",
                        format!("patch {name}: grit's atmosphere lets phase 2 in (inletValue uniform 0)"),
                    ));
                }
                pressure_patches += 1;
                FluidBc::Open(uniform(p, "p0", name)?)
            }
            "zeroGradient" | "inletOutlet"
                if pt == "fixedValue" && matches!(at, "zeroGradient" | "inletOutlet") =>
            {
                pressure_patches += 1;
                FluidBc::Outlet(uniform(p, "value", name)?)
            }
            _ => return Err(unsupported()),
        };
        if bc.pressure().is_some() {
            level_under_gravity(mesh, patch.faces(), g, p, name)?;
        }
        bcs.push(bc);
    }
    if pressure_patches > 1 {
        return Err(p.error(
            "boundaryField",
            "grit holds the pressure on one patch only (p_rgh fixedValue or totalPressure)",
        ));
    }
    Ok((bcs, inlet_alpha.unwrap_or(1.0)))
}

fn uniform(d: &Dict, key: &str, patch: &str) -> Result<f64> {
    match d.field(key)? {
        FieldValue::UniformScalar(x) => Ok(x),
        _ => Err(d.error(key, format!("patch {patch}: grit holds a uniform pressure"))),
    }
}

/// A fixed-pressure patch must be level: grit holds one full pressure on it, OpenFOAM one
/// p_rgh, the same only where g·x is the same on every face.
fn level_under_gravity(
    mesh: &PolyMesh,
    faces: std::ops::Range<usize>,
    g: Vec3,
    p: &Dict,
    name: &str,
) -> Result<()> {
    let gx: Vec<f64> = faces.map(|f| dot(g, mesh.face_centres[f])).collect();
    let (lo, hi) = gx
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    let (bmin, bmax) = mesh.bounds();
    let scale = norm(g) * norm(sub(bmax, bmin));
    if hi - lo > 1e-9 * scale {
        return Err(p.error(
            "boundaryField",
            format!("patch {name} is not level under g: grit's fixed-pressure patch must be"),
        ));
    }
    Ok(())
}

/// div(rhoPhi,U)'s scheme, and the schemes grit's VOF has fixed, checked.
fn schemes_convection(s: &Dict) -> Result<Convection> {
    let ddt = s.dict("ddtSchemes")?;
    if ddt.word("default")? != "Euler" {
        return Err(ddt.error("default", "grit's fluid steps with Euler"));
    }
    let div = s.dict("divSchemes")?;
    let words = |key: &str| -> Result<Vec<String>> {
        Ok(div
            .tokens(key)?
            .iter()
            .map(|t| match t {
                super::dict::Token::Word(w) | super::dict::Token::Str(w) => w.clone(),
                _ => String::new(),
            })
            .collect())
    };
    let refuse = |key: &str, given: &[String], ours: &str| {
        div.error(
            key,
            format!("{key} {}: grit reads {ours}", given.join(" ").trim()),
        )
    };
    let u = words("div(rhoPhi,U)")?;
    let conv = match u.get(1).map(String::as_str) {
        Some(name) if u[0] == "Gauss" => Convection::from_name(name),
        _ => None,
    }
    .ok_or_else(|| {
        refuse(
            "div(rhoPhi,U)",
            &u,
            "Gauss upwind, linear, linearUpwind grad(U) and vanLeer",
        )
    })?;
    let alpha = words("div(phi,alpha)")?;
    if alpha != ["Gauss", "vanLeer"] {
        return Err(refuse(
            "div(phi,alpha)",
            &alpha,
            "Gauss vanLeer (grit's α flux)",
        ));
    }
    if div.contains("div(phirb,alpha)") {
        let phirb = words("div(phirb,alpha)")?;
        if phirb != ["Gauss", "linear"] {
            return Err(refuse(
                "div(phirb,alpha)",
                &phirb,
                "Gauss linear (grit's compression flux)",
            ));
        }
    }
    Ok(conv)
}

/// tolerance, relTol and maxIter of a solver entry.
fn solver(solvers: &Dict, key: &str) -> Result<SolverControls> {
    let d = solvers.dict(key)?;
    Ok(SolverControls::new(
        d.scalar("tolerance")?,
        d.opt_scalar("relTol")?.unwrap_or(0.0),
        d.opt_label("maxIter")?.unwrap_or(1000),
    ))
}

/// End time, Δt control and writes of controlDict.
fn run_control(c: &Dict) -> Result<RunControl> {
    if c.opt_word("startFrom")?.unwrap_or("startTime") != "startTime"
        || c.opt_scalar("startTime")?.unwrap_or(0.0) != 0.0
    {
        return Err(c.error(
            "startFrom",
            "grit starts fluid-only cases from 0/: set startFrom startTime and startTime 0",
        ));
    }
    if c.opt_word("stopAt")?.unwrap_or("endTime") != "endTime" {
        return Err(c.error("stopAt", "grit stops at endTime"));
    }
    let adjust = if c.opt_switch("adjustTimeStep")?.unwrap_or(false) {
        Some(TimeStepControl {
            max_co: c.opt_scalar("maxCo")?.unwrap_or(1.0),
            max_alpha_co: c.opt_scalar("maxAlphaCo")?.unwrap_or(1.0),
            max_dt: c.opt_scalar("maxDeltaT")?.unwrap_or(f64::MAX),
        })
    } else {
        None
    };
    let interval = c.scalar("writeInterval")?;
    let write = match c.word("writeControl")? {
        "timeStep" => WriteControl::TimeStep(c.label("writeInterval")?),
        "runTime" => WriteControl::RunTime(interval),
        "adjustable" | "adjustableRunTime" => {
            if adjust.is_some() {
                WriteControl::AdjustableRunTime(interval)
            } else {
                WriteControl::RunTime(interval)
            }
        }
        other => {
            return Err(c.error(
                "writeControl",
                format!("'{other}': grit writes by timeStep, runTime or adjustable(RunTime)"),
            ))
        }
    };
    Ok(RunControl {
        end: c.scalar("endTime")?,
        adjust,
        write: Some(write),
    })
}
