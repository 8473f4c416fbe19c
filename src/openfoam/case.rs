//! Writing an OpenFOAM case directory (constant/polyMesh, constant/*, system/*, 0/*) from a
//! [`FluidSetup`], for the grit plugin ([`Flavour::Plugin`]) or for Debian's stock
//! `interFoam` ([`Flavour::InterFoam`], the reference of `grit validate vof`).
//!
//! Boundary conditions (per patch; `empty` patches are `empty` in every field):
//!
//! | grit            | U                         | p_rgh                          | alpha.<phase1>   |
//! |-----------------|---------------------------|--------------------------------|------------------|
//! | `Inlet(v)`      | fixedValue (per face)     | fixedGradient¹                 | fixedValue α_in  |
//! | `Wall`          | fixedValue (0 0 0)        | fixedGradient¹                 | zeroGradient     |
//! | `Outlet(p)`     | zeroGradient              | fixedValue p - ρ g·(x-x₀) - p_ref | zeroGradient  |
//! | `Open(p)`       | pressureInletOutletVelocity | totalPressure, p₀ as `Outlet` | inletOutlet 0 |
//!
//! ¹ the plugin sets the gradient every corrector so that the pressure flux closes the
//! prescribed boundary flux (interFoam's `fixedFluxPressure`, which the InterFoam flavour
//! writes).
use crate::error::{GritError, Result};
use crate::fluid::piso::{Convection, VoidFractionRate};
use crate::fluid::time_step::TimeStepControl;
use crate::fluid::vof_setup::{FluidSetup, Phases};
use crate::fluid::FluidBc;
use crate::mesh::write_poly_mesh;
use std::fmt::Write as _;
use std::path::Path;

/// Which solver the case is for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Flavour {
    /// The grit plugin (openfoam-ext): PISO dictionary, gritProperties.
    Plugin,
    /// Debian's `interFoam`, run to `n_steps` x the setup's Δt, fields written at the end:
    /// in steps of that Δt, or with `adjust` in interFoam's adjustable ones.
    InterFoam {
        n_steps: usize,
        adjust: Option<TimeStepControl>,
    },
}

fn header(class: &str, location: &str, object: &str) -> String {
    format!(
        "/*--------------------------------*- C++ -*----------------------------------*\\\n  \
         Written by grit (src/openfoam/case.rs) for OpenFOAM v1912\n\
         \\*---------------------------------------------------------------------------*/\n\
         FoamFile\n{{\n    version     2.0;\n    format      ascii;\n    class       {class};\n    \
         location    \"{location}\";\n    object      {object};\n}}\n\n"
    )
}

fn write(dir: &Path, rel: &str, s: &str) -> Result<()> {
    let p = dir.join(rel);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| GritError::io(format!("When creating {}", parent.display()), e))?;
    }
    std::fs::write(&p, s).map_err(|e| GritError::io(format!("When writing {}", p.display()), e))
}

fn vec3(v: [f64; 3]) -> String {
    format!("({:e} {:e} {:e})", v[0], v[1], v[2])
}

fn scalar_list(v: &[f64]) -> String {
    let mut s = format!("nonuniform List<scalar>\n{}\n(\n", v.len());
    for x in v {
        let _ = writeln!(s, "{x:e}");
    }
    s.push(')');
    s
}

fn vector_list(v: &[[f64; 3]]) -> String {
    let mut s = format!("nonuniform List<vector>\n{}\n(\n", v.len());
    for x in v {
        let _ = writeln!(s, "{}", vec3(*x));
    }
    s.push(')');
    s
}

/// The alpha field's name: `alpha.<phase1>`.
pub fn alpha_name(setup: &FluidSetup) -> Option<String> {
    match &setup.phases {
        Phases::Two(t) => Some(format!("alpha.{}", t.names[0])),
        Phases::One(_) => None,
    }
}

/// Write the whole case into `dir` (created). Returns p_ref (p = p_rgh + ρ g·(x-x₀) + p_ref).
pub fn write_case(setup: &FluidSetup, dir: &Path, flavour: Flavour) -> Result<f64> {
    setup.check()?;
    if let Some(i) = setup
        .bcs
        .iter()
        .enumerate()
        .position(|(i, b)| matches!(b, FluidBc::Slip) && !setup.is_empty_patch(i))
    {
        return Err(GritError::invalid(
            format!("fluid.boundary.{}", setup.mesh.patches[i].name),
            "slip",
            "the openfoam backend supports inlet, wall and outlet conditions (and empty patches)",
        ));
    }
    let mesh = &setup.mesh;
    write_poly_mesh(mesh, &dir.join("constant").join("polyMesh"))?;
    let ctl = &setup.ctl;
    let two = setup.phases.is_two_phase();
    let (p_ref, p_out) = setup.outlet_p_rgh();
    let x0 = setup.h_ref_point();
    let g = ctl.gravity;

    // constant/g, constant/hRef (interFoam: gh = g·x - ghRef, ghRef = -|g| hRef along g).
    let mut s = header("uniformDimensionedVectorField", "constant", "g");
    let _ = writeln!(
        s,
        "dimensions      [0 1 -2 0 0 0 0];\nvalue           {};",
        vec3(g)
    );
    write(dir, "constant/g", &s)?;
    // interFoam: ghRef = (g · cmptMag(g)/|g|) hRef; we want ghRef = g·x₀.
    let gmag = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    let g_dir = (g[0] * g[0].abs() + g[1] * g[1].abs() + g[2] * g[2].abs()) / gmag;
    let h_ref = if gmag > 0.0 && g_dir.abs() > 0.0 {
        (g[0] * x0[0] + g[1] * x0[1] + g[2] * x0[2]) / g_dir
    } else {
        0.0
    };
    let mut s = header("uniformDimensionedScalarField", "constant", "hRef");
    let _ = writeln!(
        s,
        "dimensions      [0 1 0 0 0 0 0];\nvalue           {h_ref:e};"
    );
    write(dir, "constant/hRef", &s)?;

    let rate = match ctl.void_fraction_rate {
        VoidFractionRate::SolidFlux => "solidFlux",
        VoidFractionRate::Positions => "positions",
    };
    let mut s = header("dictionary", "constant", "gritProperties");
    let _ = writeln!(
        s,
        "twoPhase        {};\ncorrectPhi      {};\npRef            {p_ref:e};\nddtCorr         {};\nddtVoidFraction {};\nvoidFractionRate {rate};\nhRefPoint       {};",
        if two { "yes" } else { "no" },
        match &setup.phases {
            Phases::Two(t) if t.correct_phi => "yes",
            _ => "no",
        },
        if ctl.ddt_corr { "yes" } else { "no" },
        if ctl.ddt_void_fraction { "yes" } else { "no" },
        vec3(x0)
    );
    write(dir, "constant/gritProperties", &s)?;

    let mut s = header("dictionary", "constant", "transportProperties");
    match &setup.phases {
        Phases::One(p) => {
            let _ = writeln!(
                s,
                "transportModel  Newtonian;\nrho             {:e};\nnu              {:e};",
                p.rho, p.nu
            );
        }
        Phases::Two(t) => {
            let _ = writeln!(s, "phases ({} {});\n", t.names[0], t.names[1]);
            for (n, p) in [(&t.names[0], &t.phase1), (&t.names[1], &t.phase2)] {
                let _ = writeln!(
                    s,
                    "{n}\n{{\n    transportModel  Newtonian;\n    nu              {:e};\n    rho             {:e};\n}}\n",
                    p.nu, p.rho
                );
            }
            let _ = writeln!(s, "sigma           {:e};", t.sigma);
        }
    }
    write(dir, "constant/transportProperties", &s)?;
    let mut s = header("dictionary", "constant", "turbulenceProperties");
    s.push_str("simulationType  laminar;\n");
    write(dir, "constant/turbulenceProperties", &s)?;

    // system/controlDict
    let (app, end_steps, write_steps, adjust) = match flavour {
        Flavour::Plugin => ("gritFoam", 1_000_000_000usize, 1_000_000_000usize, None),
        Flavour::InterFoam { n_steps, adjust } => {
            // Adjustable steps: write every step and keep the last.
            let every = if adjust.is_some() { 1 } else { n_steps };
            ("interFoam", n_steps, every, adjust)
        }
    };
    let (adjust_word, co) = match adjust {
        Some(a) => ("yes", [a.max_co, a.max_alpha_co, a.max_dt]),
        None => ("no", [1e30, 1e30, 1.0]),
    };
    let mut s = header("dictionary", "system", "controlDict");
    let _ = writeln!(
        s,
        "application     {app};\nstartFrom       startTime;\nstartTime       0;\nstopAt          endTime;\n\
         endTime         {:.17e};\ndeltaT          {:.17e};\nwriteControl    timeStep;\nwriteInterval   {write_steps};\n\
         purgeWrite      {};\nwriteFormat     ascii;\nwritePrecision  17;\nwriteCompression off;\n\
         timeFormat      general;\ntimePrecision   12;\nrunTimeModifiable false;\nadjustTimeStep  {adjust_word};\n\
         maxCo           {:.17e};\nmaxAlphaCo      {:.17e};\nmaxDeltaT       {:.17e};",
        ctl.dt * end_steps as f64,
        ctl.dt,
        if adjust.is_some() { 1 } else { 0 },
        co[0],
        co[1],
        co[2],
    );
    write(dir, "system/controlDict", &s)?;

    // system/fvSchemes: every scheme the plugin's expressions (and interFoam's) name.
    let corrected = ctl.n_non_orth > 0;
    let conv = match ctl.convection {
        Convection::Linear => "Gauss linear",
        Convection::Upwind => "Gauss upwind",
        Convection::LinearUpwind => "Gauss linearUpwind grad(U)",
        Convection::VanLeer => "Gauss vanLeer",
    };
    let mut s = header("dictionary", "system", "fvSchemes");
    let _ = writeln!(
        s,
        "ddtSchemes\n{{\n    default         Euler;\n}}\n\n\
         gradSchemes\n{{\n    default         Gauss linear;\n}}\n\n\
         divSchemes\n{{\n    default         none;\n    div(rhoPhi,U)   {conv};\n    \
         div(phi,alpha)  Gauss vanLeer;\n    div(phirb,alpha) Gauss linear;\n    \
         div(tauMuT)     Gauss linear;\n    div(((rho*nuEff)*dev2(T(grad(U))))) Gauss linear;\n}}\n\n\
         laplacianSchemes\n{{\n    default         Gauss linear {c};\n}}\n\n\
         interpolationSchemes\n{{\n    default         linear;\n}}\n\n\
         snGradSchemes\n{{\n    default         {c};\n}}",
        c = if corrected { "corrected" } else { "uncorrected" }
    );
    write(dir, "system/fvSchemes", &s)?;

    // system/fvSolution
    let ps = &ctl.p_solver;
    let pf = &ctl.p_final_solver;
    let us = &ctl.u_solver;
    let mut s = header("dictionary", "system", "fvSolution");
    let _ = writeln!(
        s,
        "solvers\n{{\n    p_rgh\n    {{\n        solver          PCG;\n        preconditioner  DIC;\n        \
         tolerance       {:e};\n        relTol          {:e};\n        maxIter         {};\n    }}\n    \
         p_rghFinal\n    {{\n        $p_rgh;\n        tolerance       {:e};\n        relTol          {:e};\n        maxIter         {};\n    }}\n    \
         U\n    {{\n        solver          PBiCGStab;\n        preconditioner  DILU;\n        \
         tolerance       {:e};\n        relTol          {:e};\n        maxIter         {};\n    }}\n    \
         UFinal\n    {{\n        $U;\n    }}\n    \
         \"pcorr.*\"\n    {{\n        $p_rgh;\n    }}",
        ps.tolerance,
        ps.rel_tol,
        ps.max_iter,
        pf.tolerance,
        pf.rel_tol,
        pf.max_iter,
        us.tolerance,
        us.rel_tol,
        us.max_iter
    );
    if let Phases::Two(t) = &setup.phases {
        let _ = writeln!(
            s,
            "    \"alpha.{}.*\"\n    {{\n        nAlphaCorr      {};\n        nAlphaSubCycles {};\n        \
             cAlpha          {:e};\n        MULESCorr       {};\n        nLimiterIter    {};\n        \
             solver          PBiCGStab;\n        preconditioner  DILU;\n        tolerance       {:e};\n        \
             relTol          0;\n        maxIter         {};\n    }}",
            t.names[0],
            t.n_alpha_corr,
            t.n_alpha_sub_cycles,
            t.c_alpha,
            if t.mules_corr { "yes" } else { "no" },
            t.n_limiter_iter,
            t.alpha_solver.tolerance,
            t.alpha_solver.max_iter
        );
    }
    s.push_str("}\n\n");
    let mp = if ctl.momentum_predictor { "yes" } else { "no" };
    let _ = writeln!(
        s,
        "PISO\n{{\n    momentumPredictor {mp};\n    nCorrectors     {};\n    nNonOrthogonalCorrectors {};\n}}\n\n\
         PIMPLE\n{{\n    momentumPredictor {mp};\n    correctPhi      no;\n    nOuterCorrectors 1;\n    nCorrectors     {};\n    \
         nNonOrthogonalCorrectors {};\n}}",
        ctl.n_correctors, ctl.n_non_orth, ctl.n_correctors, ctl.n_non_orth
    );
    write(dir, "system/fvSolution", &s)?;

    // 0/U
    let mut s = header("volVectorField", "0", "U");
    s.push_str("dimensions      [0 1 -1 0 0 0 0];\n\n");
    match &setup.u0 {
        Some(u) => {
            let _ = writeln!(s, "internalField   {};\n", vector_list(u));
        }
        None => s.push_str("internalField   uniform (0 0 0);\n\n"),
    }
    s.push_str("boundaryField\n{\n");
    for (i, p) in mesh.patches.iter().enumerate() {
        let body = if setup.is_empty_patch(i) {
            "type            empty;".to_string()
        } else {
            match &setup.bcs[i] {
                FluidBc::Inlet(v) => format!(
                    "type            fixedValue;\n        value           {};",
                    vector_list(v)
                ),
                FluidBc::Wall | FluidBc::Slip => {
                    "type            fixedValue;\n        value           uniform (0 0 0);".into()
                }
                FluidBc::Outlet(_) => "type            zeroGradient;".into(),
                FluidBc::Open(_) => "type            pressureInletOutletVelocity;\n        value           uniform (0 0 0);".into(),
            }
        };
        let _ = writeln!(s, "    {}\n    {{\n        {body}\n    }}", p.name);
    }
    s.push_str("}\n");
    write(dir, "0/U", &s)?;

    // 0/p_rgh
    let mut s = header("volScalarField", "0", "p_rgh");
    s.push_str(
        "dimensions      [1 -1 -2 0 0 0 0];\n\ninternalField   uniform 0;\n\nboundaryField\n{\n",
    );
    for (i, p) in mesh.patches.iter().enumerate() {
        let body = if setup.is_empty_patch(i) {
            "type            empty;".to_string()
        } else {
            match &setup.bcs[i] {
                FluidBc::Outlet(_) => format!(
                    "type            fixedValue;\n        value           {};",
                    scalar_list(p_out[i].as_ref().expect("outlet values"))
                ),
                FluidBc::Open(_) => {
                    let v = scalar_list(p_out[i].as_ref().expect("outlet values"));
                    format!("type            totalPressure;\n        p0              {v};\n        value           {v};")
                }
                _ => match flavour {
                    Flavour::Plugin => {
                        "type            fixedGradient;\n        gradient        uniform 0;".into()
                    }
                    Flavour::InterFoam { .. } => {
                        "type            fixedFluxPressure;\n        value           uniform 0;"
                            .into()
                    }
                },
            }
        };
        let _ = writeln!(s, "    {}\n    {{\n        {body}\n    }}", p.name);
    }
    s.push_str("}\n");
    write(dir, "0/p_rgh", &s)?;

    // 0/alpha.<phase1>
    if let Phases::Two(t) = &setup.phases {
        let name = format!("alpha.{}", t.names[0]);
        let mut s = header("volScalarField", "0", &name);
        s.push_str("dimensions      [0 0 0 0 0 0 0];\n\n");
        match &setup.alpha0 {
            Some(a) => {
                let _ = writeln!(s, "internalField   {};\n", scalar_list(a));
            }
            None => s.push_str("internalField   uniform 0;\n\n"),
        }
        s.push_str("boundaryField\n{\n");
        for (i, p) in mesh.patches.iter().enumerate() {
            let body = if setup.is_empty_patch(i) {
                "type            empty;".to_string()
            } else {
                match &setup.bcs[i] {
                    FluidBc::Inlet(_) => format!(
                        "type            fixedValue;\n        value           uniform {:e};",
                        t.inlet_alpha
                    ),
                    FluidBc::Open(_) => "type            inletOutlet;\n        inletValue      uniform 0;\n        value           uniform 0;".into(),
                    _ => "type            zeroGradient;".into(),
                }
            };
            let _ = writeln!(s, "    {}\n    {{\n        {body}\n    }}", p.name);
        }
        s.push_str("}\n");
        write(dir, &format!("0/{name}"), &s)?;
    }
    Ok(p_ref)
}

/// Read the internal field of an ASCII OpenFOAM field file: `uniform v` (expanded to
/// `n_cells` values) or `nonuniform List<scalar|vector> N ( ... )`. Vectors come back as
/// 3 values per cell.
pub fn read_internal_field(path: &Path, n_cells: usize) -> Result<Vec<f64>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| GritError::io(format!("When reading {}", path.display()), e))?;
    let bad = |m: &str| GritError::Backend {
        backend: "openfoam".into(),
        message: format!("{}: {m}", path.display()),
    };
    let start = text
        .find("internalField")
        .ok_or_else(|| bad("no internalField"))?;
    let rest = &text[start + "internalField".len()..];
    let rest = rest.trim_start();
    let num_list = |s: &str| -> Result<Vec<f64>> {
        s.split(|c: char| c.is_whitespace() || c == '(' || c == ')')
            .filter(|t| !t.is_empty())
            .map(|t| {
                t.parse::<f64>()
                    .map_err(|_| bad(&format!("bad number {t}")))
            })
            .collect()
    };
    if let Some(r) = rest.strip_prefix("uniform") {
        let end = r.find(';').ok_or_else(|| bad("no ; after uniform"))?;
        let v = num_list(&r[..end])?;
        let mut out = Vec::with_capacity(v.len() * n_cells);
        for _ in 0..n_cells {
            out.extend_from_slice(&v);
        }
        return Ok(out);
    }
    let r = rest
        .strip_prefix("nonuniform")
        .ok_or_else(|| bad("neither uniform nor nonuniform"))?;
    let r = r.trim_start();
    let (ncomp, r) = if let Some(r) = r.strip_prefix("List<scalar>") {
        (1, r)
    } else if let Some(r) = r.strip_prefix("List<vector>") {
        (3, r)
    } else {
        return Err(bad("expected List<scalar> or List<vector>"));
    };
    let r = r.trim_start();
    let open = r.find('(').ok_or_else(|| bad("no ("))?;
    let n: usize = r[..open].trim().parse().map_err(|_| bad("bad list size"))?;
    if n != n_cells {
        return Err(bad(&format!("{n} values, mesh has {n_cells} cells")));
    }
    let end = r.find(';').ok_or_else(|| bad("no ; after list"))?;
    let body = &r[open + 1..end];
    let body = &body[..body.rfind(')').ok_or_else(|| bad("no )"))?];
    let v = num_list(body)?;
    if v.len() != n * ncomp {
        return Err(bad(&format!("{} numbers, expected {}", v.len(), n * ncomp)));
    }
    Ok(v)
}
