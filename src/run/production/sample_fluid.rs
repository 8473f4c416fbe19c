//! The fluid of the sample: the O-grid of `[fluid.mesh]`, the D50 of Eq. 3.22's cell check and
//! the fluid backend of `backend.fluid` (native PISO / VOF or the OpenFOAM plugin).
use crate::case::{Case, Fluid as FluidCase, FluidEngine};
use crate::error::{GritError, Result};
use crate::fluid::vof::NativeVof;
use crate::fluid::vof_setup::{FluidSetup, VofBackend};
use crate::mesh::{OGridParams, PolyMesh};

/// Mass-median diameter D50 of the size classes: the cumulative mass fraction at the class
/// diameters, interpolated linearly to 50 %.
pub fn d50(case: &Case) -> f64 {
    let counts = case.class_counts();
    let mut cl: Vec<(f64, f64)> = case
        .particles
        .classes
        .iter()
        .zip(&counts)
        .map(|(c, &n)| (c.diameter, n as f64 * c.diameter.powi(3)))
        .collect();
    if cl.is_empty() {
        return 2.0 * case.max_radius();
    }
    cl.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = cl.iter().map(|c| c.1).sum();
    let mut cum = 0.0;
    let mut prev = (cl[0].0, 0.0);
    for &(d, m) in &cl {
        cum += m / total;
        if cum >= 0.5 {
            if prev.1 >= 0.5 || cum == prev.1 {
                return d;
            }
            return prev.0 + (d - prev.0) * (0.5 - prev.1) / (cum - prev.1);
        }
        prev = (d, cum);
    }
    cl[cl.len() - 1].0
}

/// The O-grid of `[fluid.mesh]` for a sample of this diameter and height (bottom at z = 0).
pub fn sample_mesh(
    fc: &FluidCase,
    diameter: f64,
    height: f64,
    r_out: f64,
) -> Result<(PolyMesh, OGridParams)> {
    let m = &fc.mesh;
    let mut og = if let Some(n) = m.cells {
        OGridParams::with_target_cells(diameter, height, r_out, n)
    } else if let Some(dx) = m.spacing {
        OGridParams::with_spacing(diameter, height, r_out, dx)
    } else {
        OGridParams {
            diameter,
            height,
            outlet_radius: r_out,
            n_core: m.n_core.unwrap_or(1),
            n_transition: m.n_transition.unwrap_or(1),
            n_outer: m.n_outer.unwrap_or(1),
            n_z: m.n_z.unwrap_or(1),
            ..Default::default()
        }
    };
    if let Some(v) = m.core_fraction {
        og.core_fraction = v;
    }
    if let Some(v) = m.transition_fraction {
        og.transition_fraction = v;
    }
    if let Some(v) = m.radial_grading {
        og.radial_grading = v;
    }
    Ok((og.build()?, og))
}

/// The fluid of `backend.fluid` for this setup: the native PISO / VOF or the OpenFOAM plugin.
pub(crate) fn fluid_backend(
    backend: FluidEngine,
    setup: &FluidSetup,
) -> Result<Box<dyn VofBackend>> {
    match backend {
        FluidEngine::Native => Ok(Box::new(NativeVof::new(setup)?)),
        #[cfg(feature = "openfoam")]
        FluidEngine::Openfoam => Ok(Box::new(crate::openfoam::OpenFoamFluid::new(setup, None)?)),
        #[cfg(not(feature = "openfoam"))]
        FluidEngine::Openfoam => Err(GritError::Backend {
            backend: backend.to_string(),
            message: NO_OPENFOAM.into(),
        }),
    }
}

/// Why `backend.fluid = "openfoam"` does not run in a build without the feature.
pub const NO_OPENFOAM: &str = "this build has the native fluid only (backend.fluid = \"native\"); the OpenFOAM fluid needs `cargo build --release --features openfoam`, Debian's packages (apt-get install openfoam=1912.200626-1+b1 libopenfoam=1912.200626-1+b1 bzip2) and their headers (sudo scripts/fetch-openfoam-headers.sh); see docs/openfoam-backend.md";

/// Whether this build can run the fluid backend a case names (checked before any stage).
pub fn check_fluid_backend(case: &Case) -> Result<()> {
    let wants = case.backend.fluid;
    if wants == FluidEngine::Openfoam && !cfg!(feature = "openfoam") {
        return Err(GritError::Backend {
            backend: wants.to_string(),
            message: NO_OPENFOAM.into(),
        });
    }
    Ok(())
}
