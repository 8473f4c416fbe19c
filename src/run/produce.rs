//! The `produce` stage: sand production from the perforated sample (thesis Ch. 4, 5.3, 6.2).
//!
//! The CFD mesh is an O-grid of the sample as it stands at the start of the stage (bottom wall
//! to the top wall, outlet of the hole's radius on the top wall). With `overburden_stress`
//! (Table 4-1: 1 MPa) the top wall keeps that stress on the sample through a proportional servo
//! (the consolidation's, [`Servo`]); without it the wall stays where the perforation left it.
//! The mesh stays at the initial height: the servo moves the wall by microns (elastic
//! compaction and the expansion of the damaged zone, `max_wall_shift` in summary.json) against
//! top cells a millimetre high, so the wall's motion is sub-cell and the fixed mesh keeps the
//! PISO step's fixed cell volumes (a moving mesh would need a mesh-flux term in continuity).
//! The produced zone and the outlet jet are measured from the wall as it is now; grains in the
//! sliver between the wall and the mesh top are in a cell and see that cell's fluid.
//! Every N DEM steps
//! (N = `fluid.coupling_interval`, CFD Δt = N DEM Δt):
//! 1. the model-A exchange (void fraction, Di Felice drag with implicit K_sl, -V∇p, V∇·τ) from
//!    the particles' positions and velocities and the fluid of the last step;
//! 2. those forces go to the particles and stay constant for the next N DEM steps;
//! 3. one PISO step of the fluid with the exchange's ε, K_sl and sources (CFDEM's order).
//!
//! Above the mesh the particles are outside it. With `fluid.outlet_jet` (default)
//! the fluid leaving the outlet is taken as a plug flow of the outlet's mean velocity
//! Q_out / (π r_hole²) over the hole (void fraction of the particles in the jet column of height
//! `delete_height` maximum diameters) and as fluid at rest beside it: particles there get Di
//! Felice drag and buoyancy (-V_p ρ_f g). Their drag reaction is not fed back: it acts on the
//! jet above the outlet, outside the fluid domain, whose boundary there is the fixed outlet
//! pressure; putting it into the cell under the outlet would load fluid below the grains (an
//! extra pressure drop inside the sample that the jet does not cause). CFDEM, as the thesis
//! ran it, gives particles outside the mesh no fluid force at all. Without the jet they feel no fluid. Particles that lie below the top surface
//! outside the mesh (slivers between the polygonal mesh and the cylinder) get no fluid force
//! and are counted in `coupling.csv` (`n_outside`).
//!
//! A particle counts as produced while its centre is more than `produced_height` of its own
//! diameters above the top surface, and is deleted above `delete_height` diameters (Ch. 6: 1
//! and 4); the produced count and mass are those of the particles in that zone plus the
//! deleted ones, so they drop when a particle falls back onto the top plate (as the thesis's
//! light-oil curve does between t2 and t3). `deleted` and `ever_produced` never drop.
use super::{Control, Driver, RunOptions};
use crate::case::{
    check_dt, Case, Container, CouplingInterval, Fluid as FluidCase, FluidEngine, ProduceStage,
    Stage,
};
use crate::coupling::adaptive::{AdaptiveInterval, AdaptiveStats};
use crate::coupling::viscous_skip::ViscousSkip;
use crate::coupling::{
    di_felice, Coupler, CouplingParams, DragTreatment, Exchange, FluidState, Particles,
    VoidFractionModel,
};
use crate::dem::vec3::norm;
use crate::dem::walls::Servo;
use crate::dem::{DemBackend, NativeDem, Vec3};
use crate::error::{GritError, Result};
use crate::fluid::vof::NativeVof;
use crate::fluid::vof_cuts::{
    mobility_ratio, mobility_ratio_dynamic, water_and_oil_cut, CutSample, OutletCuts,
};
use crate::fluid::vof_setup::{FluidSetup, Phases, VofBackend};
use crate::fluid::{sample_bcs, Convection, PisoControls, StepReport, VoidFractionRate};
use crate::mesh::{CellSizeCheck, CellSizeVerdict, OGridParams, PolyMesh};
use crate::post::plot::{line_plot, Series};
use crate::post::{ring_stats, RingRow};
use rustc_hash::FxHashSet;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::{Duration, Instant};

/// One row of coupling.csv: the state at a coupling step (thesis Figs. 6.5, 6.10-6.12).
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct CouplingSample {
    pub time: f64,
    pub dem_step: u64,
    /// Mean velocity over the meshed outlet patch, Q_out / A_outlet(mesh) [m/s].
    pub outlet_velocity: f64,
    /// Q_out / (π r_hole²): the jet through the DEM hole [m/s].
    pub jet_velocity: f64,
    /// Largest |U| over the cells [m/s].
    pub u_max: f64,
    /// Superficial volume flux in through the inlet and out through the outlet [m^3/s].
    pub inlet_flux: f64,
    pub outlet_flux: f64,
    /// Mean |v_p| over all particles [m/s].
    pub mean_particle_velocity: f64,
    /// Mean |F| per particle over all particles [N].
    pub mean_drag: f64,
    pub mean_pressure: f64,
    pub mean_viscous: f64,
    /// Eq. 6.3 Courant number, mean and max over cells.
    pub courant_mean: f64,
    pub courant_max: f64,
    /// Particles below the top surface that lie in no cell.
    pub n_outside: usize,
    /// Particles above the top surface (in the outlet jet or on the top plate).
    pub n_above: usize,
    /// |fluid reaction + Σ particle drag| / Σ |particle drag| for the particles in the mesh,
    /// with the reaction Σ_c V_c (K_sl (U_s - U) + f_explicit) at the U of the exchange.
    pub drag_balance: f64,
    /// Fluid continuity error of the step.
    pub continuity: f64,
    /// Top wall height [m] and the vertical stress of the grains on it [Pa].
    pub top_wall_z: f64,
    pub top_stress: f64,
    /// Mean over the grains of |drag| / weight, and the largest upward fluid force (drag,
    /// -V∇p with its buoyancy, V∇·τ) over weight: a grain rises where the latter exceeds 1.
    pub mean_drag_over_weight: f64,
    pub max_uplift_over_weight: f64,
    /// Pressure-solver iterations of the step.
    pub p_iterations: usize,
}

/// A deleted (escaped) particle.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Removed {
    pub id: u64,
    pub class: u16,
    pub mass: f64,
    pub time: f64,
}

/// One row of sand.csv.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct SandRow {
    pub time: f64,
    /// In the produced zone now, plus deleted.
    pub produced: usize,
    pub produced_mass: f64,
    pub deleted: usize,
    pub deleted_mass: f64,
    /// Particles that were ever in the produced zone (never drops).
    pub ever_produced: usize,
    pub ever_produced_mass: f64,
    /// Produced count and mass per size class (in the zone plus deleted).
    pub class_count: Vec<usize>,
    pub class_mass: Vec<f64>,
}

/// Wall time per part of the coupled stage.
#[derive(Clone, Copy, Debug, Default)]
pub struct StageTimers {
    pub exchange: Duration,
    pub fluid: Duration,
    pub bookkeeping: Duration,
    pub output: Duration,
    /// CPU seconds of the calling thread in the exchange and the fluid step (all of their
    /// CPU time on a one-thread pool, as `grit bench` runs).
    pub coupling_cpu_s: f64,
}

/// CPU seconds of the calling thread so far (CLOCK_THREAD_CPUTIME_ID).
pub fn thread_cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes the struct it is given; the clock id is a constant.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// What summary.json gets for a two-phase produce stage (thesis Ch. 7).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct TwoPhaseSummary {
    /// Injected fluid (phase 1, `fluid.phase`) and the fluid in the pores at the start
    /// (phase 2, `fluid.reservoir`).
    pub injected: String,
    pub reservoir: String,
    pub rho_reservoir: f64,
    pub nu_reservoir: f64,
    /// Mobility ratio as the thesis computes it (Sec. 7.3): ν_reservoir / ν_injected.
    pub mobility_ratio: f64,
    /// μ_reservoir / μ_injected (end-point mobility ratio with equal relative permeabilities).
    pub mobility_ratio_dynamic: f64,
    /// First time since the start of the stage at which the injected fluid makes up
    /// `breakthrough_cut` of the fluid produced in a coupling step; None: no breakthrough.
    pub breakthrough_time: Option<f64>,
    pub breakthrough_cut: f64,
    /// Eqs. 7.1 and 7.3 over the last coupling step and over all produced fluid.
    pub final_water_cut: f64,
    pub final_oil_cut: f64,
    pub cumulative_water_cut: f64,
    pub cumulative_oil_cut: f64,
    /// Injected-fluid fraction of the last step's produced fluid and of all of it.
    pub final_injected_cut: f64,
    pub cumulative_injected_cut: f64,
    /// Volume-weighted α of the cells next to the outlet at the end (the thesis's "fraction
    /// in the outlet cell").
    pub final_alpha_outlet_cells: f64,
    /// Fluid volume produced through the outlet [m³]: total and injected fluid.
    pub produced_volume: f64,
    pub produced_injected_volume: f64,
    /// Phase volumes Σ ε α V and Σ ε (1 - α) V in the mesh at the start and the end [m³].
    pub phase_volumes_start: [f64; 2],
    pub phase_volumes_end: [f64; 2],
    /// Extremes of α over cells and coupling steps (bounded: 0 ≤ α ≤ 1).
    pub alpha_min: f64,
    pub alpha_max: f64,
}

/// What summary.json gets for a produce stage.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct ProductionSummary {
    /// `backend.fluid`: "native" or "openfoam".
    pub fluid_backend: String,
    pub fluid: String,
    pub rho_f: f64,
    pub nu_f: f64,
    pub inlet_velocity: f64,
    pub outlet_pressure: f64,
    pub mesh_cells: usize,
    pub mesh_counts: [usize; 4],
    pub outlet_radius: f64,
    pub outlet_area_mesh: f64,
    pub cell_check: String,
    pub dem_dt: f64,
    pub cfd_dt: f64,
    /// The last coupling interval N (fixed N, or the last one the adaptive rule picked).
    pub coupling_interval: u64,
    pub coupling_steps: u64,
    /// `fluid.coupling_interval = "adaptive"`: what the rule picked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<AdaptiveStats>,

    pub duration: f64,
    /// The servo's target stress [Pa] (None: fixed top wall) and the largest distance of the
    /// top wall from the mesh top during the stage [m].
    pub overburden_stress: Option<f64>,
    pub max_wall_shift: f64,
    pub initial_particles: usize,
    pub initial_mass: f64,
    pub remaining_particles: usize,
    pub remaining_mass: f64,
    pub final_sand: SandRow,
    /// Diameters of the size classes [m] (the order of `final_sand.class_*`).
    pub class_diameters: Vec<f64>,
    /// Time of the last rise of the produced mass (t_end of Eq. 5.7), if any sand came out.
    pub t_end: Option<f64>,
    pub max_courant: f64,
    pub max_drag_balance: f64,
    /// Largest fluid speed and largest mean particle speed seen at a coupling step [m/s].
    pub max_u: f64,
    pub max_mean_particle_velocity: f64,
    /// Wall-clock seconds and shares of the stage.
    pub wall_s: f64,
    pub dem_s: f64,
    pub exchange_s: f64,
    pub fluid_s: f64,
    pub other_s: f64,
    pub share_dem: f64,
    pub share_exchange: f64,
    pub share_fluid: f64,
    pub share_other: f64,
    /// Two-phase runs (`fluid.reservoir`): cuts, breakthrough, mobility ratio.
    pub two_phase: Option<TwoPhaseSummary>,
}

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
fn fluid_backend(backend: FluidEngine, setup: &FluidSetup) -> Result<Box<dyn VofBackend>> {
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

/// Two-phase bookkeeping of the produce stage: the cuts at the outlet after every fluid step.
struct TwoPhase {
    cuts: OutletCuts,
    /// The case's fluid names, phase 1 (injected) and phase 2 (reservoir).
    names: [String; 2],
    alpha_range: (f64, f64),
    volumes_start: [f64; 2],
}

/// The coupled-stage state, independent of the driver (the bench runs it on a copy of a
/// prepared sample).
pub struct Production {
    /// The fluid (`backend.fluid`; one phase, or two with `fluid.reservoir`).
    pub fluid: Box<dyn VofBackend>,
    two_phase: Option<TwoPhase>,
    /// The last coupling step's cut sample (two phases).
    pub last_cut: Option<CutSample>,
    coupler: Coupler,
    params: CouplingParams,
    /// N of the current coupling period.
    pub interval: u64,
    /// `fluid.coupling_interval = "adaptive"`: the rule picking N.
    pub adaptive: Option<AdaptiveInterval>,
    /// DEM step (within the stage) of the next coupling step.
    next_coupling: u64,
    pub viscous_skip: ViscousSkip,
    /// Top of the mesh: the top wall's height at the start of the stage.
    z_mesh_top: f64,
    /// The top wall's stress servo, if any.
    servo: Option<Servo>,
    /// The top wall's area under load, π (R² - r_hole²) [m²].
    loaded_area: f64,
    pub max_wall_shift: f64,
    hole_radius: f64,
    outlet_area_mesh: f64,
    produced_h: f64,
    delete_h: f64,
    jet: bool,
    gravity: Vec3,
    n_classes: usize,
    pub initial_mass: f64,
    pub initial_particles: usize,
    pub deleted: Vec<Removed>,
    ever: FxHashSet<u64>,
    ever_mass: f64,
    pub timers: StageTimers,
    pub coupling_steps: u64,
    /// Last exchange's void fraction and U_s (for the fluid VTK files).
    last_eps: Vec<f64>,
    last_us: Vec<Vec3>,
    pub last_sample: CouplingSample,
    zone: (usize, f64),
    pub cell_check: CellSizeCheck,
    pub mesh_counts: [usize; 4],
}

/// What `Production::before_step` reports.
pub struct StepEvents {
    /// A coupling step happened: its sample.
    pub sample: Option<CouplingSample>,
    /// The produced or deleted count changed.
    pub sand_changed: bool,
}

impl Production {
    /// Mesh the sample, check Eq. 3.22, start the fluid at rest and the coupler.
    pub fn new(
        case: &Case,
        fc: &FluidCase,
        stage: &ProduceStage,
        dem: &mut dyn DemBackend,
    ) -> Result<(Self, Vec<String>)> {
        let mut warnings = Vec::new();
        let Container::Cylinder { diameter, .. } = case.container else {
            return Err(GritError::invalid(
                "container.kind",
                "not cylinder",
                "the produce stage needs a cylinder",
            ));
        };
        let Some(z_top) = dem.top_z() else {
            return Err(GritError::invalid(
                "container",
                "no top wall",
                "the produce stage needs a top wall",
            ));
        };
        let hole_dem = dem.top_hole_radius();
        let r_out = fc.outlet_radius.unwrap_or(if hole_dem > 0.0 {
            hole_dem
        } else {
            case.penetrometer
                .as_ref()
                .map(|p| p.inradius / (PI / 8.0).cos())
                .unwrap_or(0.0)
        });
        // The top wall starts at rest with its central hole; the servo (if any) moves it.
        let hole_radius = dem.open_outlet(r_out)?;
        let servo = stage.overburden_stress.map(|st| Servo {
            target_stress: st,
            max_wall_speed: stage.servo_gain,
            gain: stage.servo_gain,
            approach_fraction: 0.0,
        });
        let loaded_area = PI * (diameter * diameter / 4.0 - hole_radius * hole_radius);
        dem.set_servo(servo, loaded_area)?;
        let z_bottom = crate::setup::walls_from_case(case).1.z_bottom;
        let height = z_top - z_bottom;
        if !(height > 0.0) {
            return Err(GritError::invalid(
                "top wall height",
                height,
                "the sample must have a positive height",
            ));
        }
        let (mut mesh, og) = sample_mesh(fc, diameter, height, r_out)?;
        if z_bottom != 0.0 {
            // The generator puts the bottom at z = 0; shift the points and rebuild geometry.
            let pts = mesh
                .points
                .iter()
                .map(|p| [p[0], p[1], p[2] + z_bottom])
                .collect();
            mesh = PolyMesh::new(pts, mesh.faces, mesh.owner, mesh.neighbour, mesh.patches)?;
        }
        let m = &fc.mesh;
        let outlet_area_mesh = mesh.patch_area("outlet");
        if !(outlet_area_mesh > 0.0) {
            return Err(GritError::invalid(
                "fluid.mesh",
                format!("n_core = {}", og.n_core),
                format!(
                    "no top face of the mesh has its centre within the outlet radius {r_out:.3e} m: use an odd n_core or finer core cells"
                ),
            ));
        }
        let d_p = m.cell_check_diameter.unwrap_or_else(|| d50(case));
        let check = CellSizeCheck::evaluate(&mesh, d_p);
        match (check.verdict, m.cell_check.as_str()) {
            (_, "off") | (CellSizeVerdict::Satisfied, _) => {}
            (CellSizeVerdict::Violated, "error") => {
                return Err(GritError::invalid(
                    "fluid.mesh",
                    format!("{} cells", mesh.n_cells()),
                    format!("{check} (or set fluid.mesh.cell_check = \"warn\")"),
                ))
            }
            _ => warnings.push(format!("fluid.mesh ({} cells): {check}", mesh.n_cells())),
        }
        let dem_dt = dem.dt();
        let interval = fc.coupling_interval.initial();
        let cfd_dt = interval as f64 * dem_dt;
        if let (Some(dt), CouplingInterval::Fixed(n)) = (fc.dt, fc.coupling_interval) {
            check_dt(dt, dem_dt, n)?;
        }
        let adaptive = (fc.coupling_interval == CouplingInterval::Adaptive).then(|| {
            AdaptiveInterval::new(fc.coupling_interval_max, fc.climent_ratio, fc.courant_bound)
        });
        let viscous_skip = ViscousSkip::new(fc.viscous_force, fc.viscous_threshold);
        let ctl = PisoControls {
            dt: cfd_dt,
            n_correctors: fc.n_correctors,
            convection: if fc.convection == "upwind" {
                Convection::Upwind
            } else {
                Convection::Linear
            },
            gravity: dem.gravity(),
            ddt_void_fraction: fc.ddt_void_fraction,
            void_fraction_rate: if fc.void_fraction_rate == "positions" {
                VoidFractionRate::Positions
            } else {
                VoidFractionRate::SolidFlux
            },
            ..Default::default()
        };
        let bcs = sample_bcs(&mesh, fc.inlet_velocity, fc.outlet_pressure)?;
        let phases = fc.phases()?;
        let params = CouplingParams {
            void_fraction: if fc.void_fraction == "divided" {
                VoidFractionModel::Divided
            } else {
                VoidFractionModel::Centre
            },
            drag: fc.drag,
            drag_treatment: if fc.drag_treatment == "explicit" {
                DragTreatment::Explicit
            } else {
                DragTreatment::Implicit
            },
            pressure_force: fc.pressure_force,
            viscous_force: viscous_skip.initially_on(),
            eps_min: fc.eps_min,
        };
        let coupler = Coupler::new(&mesh, params);
        let nc = mesh.n_cells();
        let two = phases.is_two_phase();
        let mut setup = FluidSetup::new(mesh, phases, bcs, ctl);
        if two {
            // The pores are full of the reservoir fluid (α₁ = 0); phase 1 enters at the inlet.
            setup.alpha0 = Some(vec![0.0; nc]);
        }
        let mut fluid = fluid_backend(case.backend.fluid, &setup)?;
        fluid.set_viscous_stress(viscous_skip.initially_on());
        let two_phase = two.then(|| TwoPhase {
            cuts: OutletCuts::new("outlet"),
            names: [fc.phase.clone(), fc.reservoir.clone().unwrap_or_default()],
            alpha_range: (0.0, 0.0),
            volumes_start: [0.0; 2],
        });
        let initial_mass = dem.masses().iter().sum();
        Ok((
            Production {
                fluid,
                two_phase,
                last_cut: None,
                coupler,
                params,
                interval,
                adaptive,
                next_coupling: 0,
                viscous_skip,
                z_mesh_top: z_top,
                servo,
                loaded_area,
                max_wall_shift: 0.0,
                hole_radius,
                outlet_area_mesh,
                produced_h: stage.produced_height,
                delete_h: stage.delete_height,
                jet: fc.outlet_jet,
                gravity: dem.gravity(),
                n_classes: case.particles.classes.len(),
                initial_mass,
                initial_particles: dem.ids().len(),
                deleted: Vec::new(),
                ever: FxHashSet::default(),
                ever_mass: 0.0,
                timers: StageTimers::default(),
                coupling_steps: 0,
                last_eps: vec![1.0; nc],
                last_us: vec![[0.0; 3]; nc],
                last_sample: CouplingSample::default(),
                zone: (0, 0.0),
                cell_check: check,
                mesh_counts: [og.n_core, og.n_transition, og.n_outer, og.n_z],
            },
            warnings,
        ))
    }

    pub fn mesh(&self) -> &PolyMesh {
        self.fluid.mesh()
    }
    pub fn outlet_area_mesh(&self) -> f64 {
        self.outlet_area_mesh
    }
    pub fn hole_radius(&self) -> f64 {
        self.hole_radius
    }

    /// The top wall's height now [m].
    fn z_wall(dem: &dyn DemBackend) -> f64 {
        dem.top_z().expect("checked in new")
    }

    /// Height of the centre above the top surface `z_top` in units of the particle's diameter.
    fn lift(z_top: f64, x: Vec3, r: f64) -> f64 {
        (x[2] - z_top) / (2.0 * r)
    }

    /// Count the produced zone, delete the particles above `delete_height`. Returns whether
    /// a count changed.
    fn bookkeeping(&mut self, dem: &mut dyn DemBackend) -> Result<bool> {
        let z_top = Self::z_wall(dem);
        let (x, r, id, class, m) = (
            dem.positions(),
            dem.radii(),
            dem.ids(),
            dem.classes(),
            dem.masses(),
        );
        let n = x.len();
        let mut keep: Option<Vec<bool>> = None;
        let (mut n_zone, mut m_zone) = (0usize, 0.0);
        for i in 0..n {
            let h = Self::lift(z_top, x[i], r[i]);
            if h > self.delete_h {
                keep.get_or_insert_with(|| vec![true; n])[i] = false;
                self.deleted.push(Removed {
                    id: id[i],
                    class: class[i],
                    mass: m[i],
                    time: dem.time(),
                });
                if self.ever.insert(id[i]) {
                    self.ever_mass += m[i];
                }
            } else if h > self.produced_h {
                n_zone += 1;
                m_zone += m[i];
                if self.ever.insert(id[i]) {
                    self.ever_mass += m[i];
                }
            }
        }
        let deleted_now = keep.is_some();
        if let Some(k) = keep {
            dem.remove(&k)?;
        }
        let changed = deleted_now || n_zone != self.zone.0;
        self.zone = (n_zone, m_zone);
        Ok(changed)
    }

    /// The current sand counts.
    pub fn sand_row(&self, dem: &dyn DemBackend) -> SandRow {
        let nc = self.n_classes;
        let mut row = SandRow {
            time: dem.time(),
            class_count: vec![0; nc],
            class_mass: vec![0.0; nc],
            ..Default::default()
        };
        let add = |row: &mut SandRow, class: u16, m: f64| {
            row.produced += 1;
            row.produced_mass += m;
            if (class as usize) < nc {
                row.class_count[class as usize] += 1;
                row.class_mass[class as usize] += m;
            }
        };
        let z_top = Self::z_wall(dem);
        let (x, r, class, m) = (dem.positions(), dem.radii(), dem.classes(), dem.masses());
        for i in 0..x.len() {
            let h = Self::lift(z_top, x[i], r[i]);
            if h > self.produced_h {
                add(&mut row, class[i], m[i]);
            }
        }
        for d in &self.deleted {
            add(&mut row, d.class, d.mass);
            row.deleted += 1;
            row.deleted_mass += d.mass;
        }
        row.ever_produced = self.ever.len();
        row.ever_produced_mass = self.ever_mass;
        row
    }

    /// Fluid forces on the particles above the top surface and outside the mesh (outlet jet,
    /// module doc).
    fn above_forces(
        &self,
        dem: &dyn DemBackend,
        cell: &[Option<usize>],
        forces: &mut [Vec3],
        drag: &mut [Vec3],
        pres: &mut [Vec3],
    ) -> usize {
        let (x, v, r) = (dem.positions(), dem.velocities(), dem.radii());
        let u_jet =
            self.fluid.patch_outflow("outlet").0 / (PI * self.hole_radius * self.hole_radius);
        // The jet is the fluid that leaves: two phases, the mixture of the outlet cells.
        let (rho, mu) = match (self.fluid.phases(), &self.last_cut) {
            (Phases::Two(t), Some(c)) => {
                (t.rho(c.alpha1_outlet_cells), t.mu(c.alpha1_outlet_cells))
            }
            _ => (self.fluid.rho(), self.fluid.mu()),
        };
        let d_max = r.iter().cloned().fold(0.0, f64::max) * 2.0;
        let col = PI * self.hole_radius * self.hole_radius * self.delete_h * d_max.max(1e-30);
        let mut solid = 0.0;
        let mut above = Vec::new();
        let z_top = Self::z_wall(dem);
        for i in 0..x.len() {
            if x[i][2] > z_top && cell[i].is_none() {
                above.push(i);
                let rho_xy = (x[i][0].powi(2) + x[i][1].powi(2)).sqrt();
                if rho_xy < self.hole_radius {
                    solid += 4.0 / 3.0 * PI * r[i].powi(3);
                }
            }
        }
        if !self.jet {
            return above.len();
        }
        let eps_jet = (1.0 - solid / col).clamp(self.params.eps_min, 1.0);
        for &i in &above {
            let rho_xy = (x[i][0].powi(2) + x[i][1].powi(2)).sqrt();
            let (u_f, eps) = if rho_xy < self.hole_radius {
                ([0.0, 0.0, u_jet], eps_jet)
            } else {
                ([0.0; 3], 1.0)
            };
            let vp = 4.0 / 3.0 * PI * r[i].powi(3);
            let mut f = [0.0; 3];
            if self.params.drag {
                let ur = [u_f[0] - v[i][0], u_f[1] - v[i][1], u_f[2] - v[i][2]];
                let mag = (ur[0] * ur[0] + ur[1] * ur[1] + ur[2] * ur[2]).sqrt();
                let b = di_felice::beta(rho, mu, 2.0 * r[i], eps, mag);
                drag[i] = [b * ur[0], b * ur[1], b * ur[2]];
                for k in 0..3 {
                    f[k] += drag[i][k];
                }
            }
            if self.params.pressure_force {
                // Fluid at rest or in plug flow: grad p = rho_f g (hydrostatic).
                pres[i] = [
                    -vp * rho * self.gravity[0],
                    -vp * rho * self.gravity[1],
                    -vp * rho * self.gravity[2],
                ];
                for k in 0..3 {
                    f[k] += pres[i][k];
                }
            }
            forces[i] = f;
        }
        above.len()
    }

    /// One coupling step: exchange, forces to the DEM, one fluid step.
    pub fn couple(&mut self, dem: &mut dyn DemBackend) -> Result<CouplingSample> {
        let t0 = Instant::now();
        let cpu0 = thread_cpu_seconds();
        let ex: Exchange = {
            let mesh = self.fluid.mesh();
            self.coupler.exchange(
                mesh,
                Particles {
                    x: dem.positions(),
                    v: dem.velocities(),
                    r: dem.radii(),
                },
                FluidState::of_vof(self.fluid.as_ref()),
            )
        };
        // Momentum balance of the drag at the U of the exchange.
        let drag_balance = {
            let mesh = self.fluid.mesh();
            let u = self.fluid.u();
            let f = &ex.fields;
            let mut reaction = [0.0; 3];
            for c in 0..mesh.n_cells() {
                let v = mesh.cell_volumes[c];
                for k in 0..3 {
                    reaction[k] +=
                        v * (f.ksl[c] * (f.u_p_avg[c][k] - u[c][k]) + f.f_explicit[c][k]);
                }
            }
            let mut sum = [0.0; 3];
            let mut mag = 0.0;
            for (i, d) in ex.drag.iter().enumerate() {
                if ex.cell[i].is_some() {
                    for k in 0..3 {
                        sum[k] += d[k];
                    }
                    mag += (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                }
            }
            let res = ((reaction[0] + sum[0]).powi(2)
                + (reaction[1] + sum[1]).powi(2)
                + (reaction[2] + sum[2]).powi(2))
            .sqrt();
            if mag > 0.0 {
                res / mag
            } else {
                0.0
            }
        };
        let mut forces = ex.total();
        let mut drag = ex.drag.clone();
        let mut pres = ex.pressure.clone();
        let n_above = self.above_forces(dem, &ex.cell, &mut forces, &mut drag, &mut pres);
        let n_outside = ex.stats.n_outside.saturating_sub(n_above);
        dem.set_external_forces(&forces)?;
        if let Some(a) = &mut self.adaptive {
            // The next period's N, and the fluid steps over it.
            self.interval = a.pick(
                self.fluid.mesh(),
                dem.dt(),
                dem.velocities(),
                &ex.cell,
                self.fluid.u(),
            );
            self.fluid.set_dt(self.interval as f64 * dem.dt());
        }
        let div_tau_s = self.fluid.viscous_stress_time().as_secs_f64();
        if self
            .viscous_skip
            .observe(&ex.drag, &ex.pressure, &ex.viscous, &ex.cell, div_tau_s)
        {
            self.params.viscous_force = false;
            self.coupler.params.viscous_force = false;
            self.fluid.set_viscous_stress(false);
        }
        let t1 = Instant::now();
        self.timers.exchange += t1 - t0;
        if self.coupling_steps == 0 {
            if let Some(tp) = &mut self.two_phase {
                // Σ ε α V and Σ ε (1 - α) V with the first exchange's void fraction.
                let m = self.fluid.mesh();
                let a = self.fluid.alpha().unwrap_or(&[]);
                for c in 0..m.n_cells() {
                    let v = ex.fields.eps[c] * m.cell_volumes[c];
                    let a = a.get(c).copied().unwrap_or(1.0);
                    tp.volumes_start[0] += v * a;
                    tp.volumes_start[1] += v * (1.0 - a);
                }
            }
        }
        let rep: StepReport = self.fluid.step(&ex.fields)?;
        self.timers.fluid += t1.elapsed();
        self.timers.coupling_cpu_s += thread_cpu_seconds() - cpu0;
        if let Some(tp) = &mut self.two_phase {
            self.last_cut = Some(tp.cuts.sample(self.fluid.as_ref())?);
            if let Some(a) = self.fluid.alpha() {
                let (lo, hi) = a.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |r, &x| {
                    (r.0.min(x), r.1.max(x))
                });
                tp.alpha_range = if self.coupling_steps == 0 {
                    (lo, hi)
                } else {
                    (tp.alpha_range.0.min(lo), tp.alpha_range.1.max(hi))
                };
            }
        }
        self.coupling_steps += 1;
        self.last_eps.clone_from(&ex.fields.eps);
        self.last_us.clone_from(&ex.fields.u_p_avg);
        let np = dem.ids().len().max(1) as f64;
        let mean = |v: &[Vec3]| {
            v.iter()
                .map(|f| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt())
                .sum::<f64>()
                / np
        };
        let g = norm(self.gravity);
        let (mut drag_w, mut uplift_w) = (0.0, f64::NEG_INFINITY);
        if g > 0.0 {
            for (i, m) in dem.masses().iter().enumerate() {
                let w = m * g;
                drag_w += norm(drag[i]) / w;
                let f = forces[i];
                uplift_w = uplift_w.max(
                    -(f[0] * self.gravity[0] + f[1] * self.gravity[1] + f[2] * self.gravity[2])
                        / (g * w),
                );
            }
        }
        let top_wall_z = Self::z_wall(dem);
        let q = self.fluid.patch_outflow("outlet").0;
        let u_max = self
            .fluid
            .u()
            .iter()
            .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
            .fold(0.0, f64::max);
        if !u_max.is_finite() {
            return Err(GritError::Unstable {
                stage: "produce".into(),
                step: dem.step(),
                sign: "the fluid velocity is NaN or infinite".into(),
                cause: "the fluid step diverged".into(),
                fix: format!(
                    "lower fluid.coupling_interval (CFD dt now {:.3e} s, Courant max {:.3e})",
                    self.fluid.dt(),
                    rep.courant_max
                ),
            });
        }
        let s = CouplingSample {
            time: dem.time(),
            dem_step: dem.step(),
            outlet_velocity: q / self.outlet_area_mesh,
            jet_velocity: q / (PI * self.hole_radius * self.hole_radius),
            u_max,
            inlet_flux: -self.fluid.patch_outflow("inlet").0,
            outlet_flux: q,
            mean_particle_velocity: mean(dem.velocities()),
            mean_drag: mean(&drag),
            mean_pressure: mean(&pres),
            mean_viscous: mean(&ex.viscous),
            courant_mean: rep.courant_mean,
            courant_max: rep.courant_max,
            n_outside,
            n_above,
            drag_balance,
            continuity: rep.continuity_error,
            p_iterations: rep.p_iterations,
            top_wall_z,
            top_stress: dem.top_force() / self.loaded_area,
            mean_drag_over_weight: drag_w / np,
            max_uplift_over_weight: uplift_w.max(0.0),
        };
        self.last_sample = s;
        Ok(s)
    }

    /// Call before each DEM step `step` (0-based within the stage): production bookkeeping
    /// every step, the coupling every `interval` steps (the interval of each period: fixed, or
    /// picked by the adaptive rule at the coupling step that starts it).
    pub fn before_step(&mut self, dem: &mut dyn DemBackend, step: u64) -> Result<StepEvents> {
        let t0 = Instant::now();
        let sand_changed = self.bookkeeping(dem)?;
        self.max_wall_shift = self
            .max_wall_shift
            .max((Self::z_wall(dem) - self.z_mesh_top).abs());
        self.timers.bookkeeping += t0.elapsed();
        let sample = if step >= self.next_coupling {
            let s = self.couple(dem)?;
            self.next_coupling = step + self.interval;
            Some(s)
        } else {
            None
        };
        Ok(StepEvents {
            sample,
            sand_changed,
        })
    }

    /// DEM steps from stage step `step` to the next coupling step (at least 1).
    pub fn steps_to_coupling(&self, step: u64) -> u64 {
        self.next_coupling.saturating_sub(step).max(1)
    }

    /// The end of the stage: the servo (if any) stops, the top wall stays where it is.
    pub fn finish(&self, dem: &mut dyn DemBackend) -> Result<()> {
        if self.servo.is_some() {
            dem.set_servo(None, self.loaded_area)?;
        }
        Ok(())
    }

    /// The coupled loop without the stage's files (the benchmarks): `steps` DEM steps of `dem`,
    /// each step's bookkeeping and the coupling steps as in `grit run`, `observe` called with
    /// the stage step and its events before the DEM steps that follow it.
    pub fn run(
        &mut self,
        dem: &mut dyn DemBackend,
        steps: u64,
        mut observe: impl FnMut(u64, &StepEvents, &Production, &dyn DemBackend),
    ) -> Result<()> {
        let mut step = 0;
        while step < steps {
            let ev = self.before_step(dem, step)?;
            observe(step, &ev, self, dem);
            let k = dem
                .chunk()
                .min(self.steps_to_coupling(step))
                .min(steps - step);
            dem.run(k)?;
            step += k;
        }
        self.finish(dem)
    }

    /// Fluid cells to a legacy VTK file.
    pub fn write_fluid_vtk(&self, path: &Path, title: &str) -> Result<()> {
        crate::post::vtk::write_fluid_cells(
            path,
            title,
            self.fluid.mesh(),
            &crate::post::vtk::FluidCellFields {
                eps: &self.last_eps,
                u: self.fluid.u(),
                p: self.fluid.p(),
                u_p: &self.last_us,
                alpha: self
                    .two_phase
                    .as_ref()
                    .zip(self.fluid.alpha())
                    .map(|(tp, a)| (tp.names[0].as_str(), a)),
            },
        )
    }

    /// cuts.csv header and row of a cut sample (two phases): the phase-1 columns of
    /// [`OutletCuts`], then water cut (Eq. 7.1) and oil cut (Eq. 7.3), per step and cumulative.
    fn cuts_header(&self) -> Option<String> {
        let tp = self.two_phase.as_ref()?;
        Some(OutletCuts::csv_header([&tp.names[0], &tp.names[1]]))
    }
    fn cuts_row(&self, s: &CutSample) -> Option<String> {
        let tp = self.two_phase.as_ref()?;
        Some(OutletCuts::csv_row([&tp.names[0], &tp.names[1]], s))
    }

    /// The two-phase part of summary.json.
    pub fn two_phase_summary(&self, fc: &FluidCase) -> Result<Option<TwoPhaseSummary>> {
        let Some(tp) = &self.two_phase else {
            return Ok(None);
        };
        let inj = fc.props()?;
        let res = fc.reservoir_props()?.unwrap_or(inj);
        let names = [tp.names[0].as_str(), tp.names[1].as_str()];
        let last = self.last_cut.unwrap_or_default();
        let (wc, oc) = water_and_oil_cut(names, last.cut1);
        let (cw, co) = water_and_oil_cut(names, last.cut1_cumulative);
        let (total, total1) = tp.cuts.cumulative();
        Ok(Some(TwoPhaseSummary {
            injected: tp.names[0].clone(),
            reservoir: tp.names[1].clone(),
            rho_reservoir: res.rho,
            nu_reservoir: res.nu,
            mobility_ratio: mobility_ratio(inj, res),
            mobility_ratio_dynamic: mobility_ratio_dynamic(inj, res),
            breakthrough_time: tp.cuts.breakthrough(fc.breakthrough_cut),
            breakthrough_cut: fc.breakthrough_cut,
            final_water_cut: wc,
            final_oil_cut: oc,
            cumulative_water_cut: cw,
            cumulative_oil_cut: co,
            final_injected_cut: last.cut1,
            cumulative_injected_cut: last.cut1_cumulative,
            final_alpha_outlet_cells: last.alpha1_outlet_cells,
            produced_volume: total,
            produced_injected_volume: total1,
            phase_volumes_start: tp.volumes_start,
            phase_volumes_end: self.fluid.phase_volumes(),
            alpha_min: tp.alpha_range.0,
            alpha_max: tp.alpha_range.1,
        }))
    }
}

fn csv(path: &Path) -> Result<BufWriter<File>> {
    File::create(path)
        .map(BufWriter::new)
        .map_err(|e| GritError::io(format!("When creating {}", path.display()), e))
}

fn wr(path: &Path) -> impl Fn(std::io::Error) -> GritError + '_ {
    move |e| GritError::io(format!("When writing {}", path.display()), e)
}

/// (t_end, cumulative curve, increments), each curve as (t_d, Mcum_d) points.
pub type DimensionlessCurves = (f64, Vec<(f64, f64)>, Vec<(f64, f64)>);

/// Eqs. 5.7-5.9: t_d = t / t_end, Mcum_d = M(t) / M(t_end) (the integral of the sand rate is
/// the produced mass), M_d^i = Mcum_d^i - Mcum_d^(i-1) on `bins` equal t_d intervals.
/// t_end is the time of the last rise of the produced mass. None when no sand came out.
pub fn dimensionless(rows: &[(f64, f64)], t0: f64, bins: usize) -> Option<DimensionlessCurves> {
    let mut t_end = None;
    let mut best = 0.0;
    for &(t, m) in rows {
        if m > best {
            best = m;
            t_end = Some(t);
        }
    }
    let t_end = t_end?;
    let m_end = rows
        .iter()
        .rev()
        .find(|r| r.0 <= t_end)
        .map(|r| r.1)
        .unwrap_or(best);
    let span = t_end - t0;
    if !(span > 0.0 && m_end > 0.0) {
        return None;
    }
    let curve: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.0 <= t_end)
        .map(|&(t, m)| ((t - t0) / span, m / m_end))
        .collect();
    let at = |td: f64| {
        curve
            .iter()
            .rev()
            .find(|c| c.0 <= td + 1e-12)
            .map(|c| c.1)
            .unwrap_or(0.0)
    };
    let inc = (1..=bins)
        .map(|i| {
            let td = i as f64 / bins as f64;
            (td, at(td) - at((i - 1) as f64 / bins as f64))
        })
        .collect();
    Some((t_end, curve, inc))
}

impl<'a> Driver<'a> {
    /// The produce stage (thesis Ch. 5.3 and 6.2).
    pub(crate) fn produce(
        &mut self,
        index: usize,
        stage: &ProduceStage,
        notes: &mut Vec<String>,
    ) -> Result<u64> {
        let case = self.case;
        let fc = case
            .fluid
            .as_ref()
            .expect("validated: produce needs [fluid]");
        if let Some(dt) = stage.dem_dt {
            self.dem.set_dt(dt)?;
        }
        let dem_dt = self.dem.dt();
        if dem_dt > 0.2 * self.summary.rayleigh_time {
            let w = format!(
                "produce: DEM dt {dem_dt:.3e} s is {:.3} x the Rayleigh time (> 0.2)",
                dem_dt / self.summary.rayleigh_time
            );
            eprintln!("warning: {w}");
            self.summary.warnings.push(w);
        }
        let total = match (stage.duration, stage.steps) {
            (_, Some(s)) => s,
            (Some(d), None) => (d / dem_dt).round().max(1.0) as u64,
            _ => unreachable!("validated"),
        };
        let (mut prod, warnings) = Production::new(case, fc, stage, self.dem.as_mut())?;
        for w in warnings {
            eprintln!("warning: {w}");
            self.summary.warnings.push(w.clone());
            notes.push(w);
        }
        let props = fc.props()?;
        eprintln!(
            "  produce: {} fluid, {}{} ({} kg/m^3, nu {:.3e} m^2/s), inlet {:.3e} m/s, outlet {:.3e} Pa; O-grid {} cells {:?}, outlet r {:.3e} m; DEM dt {dem_dt:.3e} s, CFD dt {:.3e} s (N = {}); {total} DEM steps",
            case.backend.fluid, fc.phase, fc.reservoir.as_ref().map_or(String::new(), |r| format!(" into {r}")), props.rho, props.nu, fc.inlet_velocity, fc.outlet_pressure,
            prod.mesh().n_cells(), prod.mesh_counts, prod.hole_radius(), prod.fluid.dt(), prod.interval
        );
        notes.push(prod.cell_check.to_string());
        let dir = self.out.dir.clone();
        let sand_path = dir.join("sand.csv");
        let series_path = dir.join("coupling.csv");
        let mut sand = csv(&sand_path)?;
        let diam: Vec<f64> = case.particles.classes.iter().map(|c| c.diameter).collect();
        {
            let mut h = String::from(
                "time,produced,produced_mass,deleted,deleted_mass,ever_produced,ever_produced_mass",
            );
            for d in &diam {
                h.push_str(&format!(",n_{:.3}mm", d * 1e3));
            }
            for d in &diam {
                h.push_str(&format!(",m_{:.3}mm", d * 1e3));
            }
            writeln!(sand, "{h}").map_err(wr(&sand_path))?;
        }
        let cuts_path = dir.join("cuts.csv");
        let mut cuts = match prod.cuts_header() {
            Some(h) => {
                let mut w = csv(&cuts_path)?;
                write!(w, "{h}").map_err(wr(&cuts_path))?;
                Some(w)
            }
            None => None,
        };
        let mut series = csv(&series_path)?;
        writeln!(series, "time,dem_step,outlet_velocity,jet_velocity,u_max,inlet_flux,outlet_flux,mean_particle_velocity,mean_drag,mean_pressure,mean_viscous,courant_mean,courant_max,n_outside,n_above,drag_balance,continuity,p_iterations,top_wall_z,top_stress,mean_drag_over_weight,max_uplift_over_weight,coupling_interval").map_err(wr(&series_path))?;
        let t_start = self.dem.time();
        let dem_t0 = self.dem.seconds();
        let wall0 = Instant::now();
        let every = stage.series_every;
        let vtk_every = stage.fluid_vtk_every;
        let rings_every = if case.output.rings_every > 0 {
            case.output.rings_every
        } else {
            (total / 20).max(1)
        };
        let mut ring_series: Vec<(f64, Vec<RingRow>)> = Vec::new();
        let mut sand_series: Vec<(f64, f64, f64)> = Vec::new();
        let mut failure: Option<GritError> = None;
        let mut max_courant = 0.0f64;
        let mut max_balance = 0.0f64;
        let mut max_u = 0.0f64;
        let mut max_vp = 0.0f64;
        let name = "produce";
        let (steps, _) = self.run_steps(index, name, total, total, |d, step| {
            if step >= total || failure.is_some() {
                return Ok(Control::Done(String::new()));
            }
            let ev = match prod.before_step(d.dem.as_mut(), step) {
                Ok(ev) => ev,
                Err(e) => {
                    failure = Some(e);
                    return Ok(Control::Done(String::new()));
                }
            };
            let t0 = Instant::now();
            let mut io = || -> Result<()> {
                let coupled = ev.sample.is_some();
                if let Some(s) = &ev.sample {
                    max_courant = max_courant.max(s.courant_max);
                    max_balance = max_balance.max(s.drag_balance);
                    max_u = max_u.max(s.u_max);
                    max_vp = max_vp.max(s.mean_particle_velocity);
                }
                let k = prod.coupling_steps;
                if ev.sand_changed || (coupled && (k - 1) % every == 0) {
                    let row = prod.sand_row(d.dem.as_ref());
                    sand_series.push((row.time - t_start, row.produced_mass, row.deleted_mass));
                    write_sand_row(&row, &mut sand).map_err(wr(&sand_path))?;
                }
                if let Some(s) = ev.sample.filter(|_| (k - 1) % every == 0) {
                    writeln!(
                        series,
                        "{:.9e},{},{:.6e},{:.6e},{:.6e},{:.9e},{:.9e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{},{},{:.3e},{:.3e},{},{:.9e},{:.6e},{:.6e},{:.6e},{}",
                        s.time, s.dem_step, s.outlet_velocity, s.jet_velocity, s.u_max, s.inlet_flux, s.outlet_flux,
                        s.mean_particle_velocity, s.mean_drag, s.mean_pressure, s.mean_viscous,
                        s.courant_mean, s.courant_max, s.n_outside, s.n_above, s.drag_balance,
                        s.continuity, s.p_iterations, s.top_wall_z, s.top_stress,
                        s.mean_drag_over_weight, s.max_uplift_over_weight, prod.interval
                    )
                    .map_err(wr(&series_path))?;
                    if let (Some(w), Some(row)) =
                        (cuts.as_mut(), prod.last_cut.and_then(|c| prod.cuts_row(&c)))
                    {
                        write!(w, "{row}").map_err(wr(&cuts_path))?;
                    }
                }
                if coupled && (k == 1 || (vtk_every > 0 && k % vtk_every == 0)) {
                    let path = dir
                        .join("vtk")
                        .join(format!("fluid_{:09}_produce.vtk", d.dem.step()));
                    prod.write_fluid_vtk(&path, &format!("grit fluid t={:.6e}", d.dem.time()))?;
                    d.out.fluid_written(d.dem.time(), &path)?;
                }
                if step % rings_every == 0 {
                    let counts = d.dem.counts()?;
                    ring_series.push((
                        d.dem.time() - t_start,
                        ring_stats(
                            &d.ring_geometry(),
                            d.dem.positions(),
                            d.dem.radii(),
                            &counts,
                        ),
                    ));
                }
                Ok(())
            };
            if let Err(e) = io() {
                failure = Some(e);
                return Ok(Control::Done(String::new()));
            }
            prod.timers.output += t0.elapsed();
            // Per step on a backend that steps one at a time (native), else at coupling steps.
            Ok(Control::Within(
                prod.steps_to_coupling(step)
                    .min(rings_every - step % rings_every),
            ))
        })?;
        prod.finish(self.dem.as_mut())?;
        if let Some(w) = cuts.as_mut() {
            w.flush().map_err(wr(&cuts_path))?;
        }
        if let Some(e) = failure {
            return Err(e);
        }
        let wall = wall0.elapsed().as_secs_f64();
        // Final rows and files.
        let last = prod.sand_row(self.dem.as_ref());
        sand_series.push((last.time - t_start, last.produced_mass, last.deleted_mass));
        write_sand_row(&last, &mut sand).map_err(wr(&sand_path))?;
        sand.flush().map_err(wr(&sand_path))?;
        series.flush().map_err(wr(&series_path))?;
        {
            let counts = self.dem.counts()?;
            ring_series.push((
                self.dem.time() - t_start,
                ring_stats(
                    &self.ring_geometry(),
                    self.dem.positions(),
                    self.dem.radii(),
                    &counts,
                ),
            ));
        }
        let path = dir
            .join("vtk")
            .join(format!("fluid_{:09}_produce_end.vtk", self.dem.step()));
        prod.write_fluid_vtk(&path, &format!("grit fluid t={:.6e}", self.dem.time()))?;
        self.out.fluid_written(self.dem.time(), &path)?;
        let t_end = write_dimensionless(&dir, &sand_series)?;
        write_plots(&dir, &sand_series, &ring_series)?;
        let dt_dem = (self.dem.seconds().total - dem_t0.total).max(0.0);
        let ex_s = prod.timers.exchange.as_secs_f64();
        let fl_s = prod.timers.fluid.as_secs_f64();
        let other = (wall - dt_dem - ex_s - fl_s).max(0.0);
        let remaining_mass: f64 = self.dem.masses().iter().sum();
        let two_phase = prod.two_phase_summary(fc)?;
        if let Some(t) = &two_phase {
            notes.push(format!(
                "two-phase {} -> {}: M = {:.4} (nu ratio; mu ratio {:.4}); breakthrough {}; final water cut {:.4}, oil cut {:.4} (cumulative {:.4}, {:.4}); alpha in [{:.3e}, {:.6}]",
                t.injected, t.reservoir, t.mobility_ratio, t.mobility_ratio_dynamic,
                t.breakthrough_time.map_or("none".to_string(), |b| format!("at {b:.5} s")),
                t.final_water_cut, t.final_oil_cut, t.cumulative_water_cut, t.cumulative_oil_cut,
                t.alpha_min, t.alpha_max
            ));
            eprintln!("  produce: {}", notes[notes.len() - 1]);
        }
        let ps = ProductionSummary {
            fluid_backend: case.backend.fluid.to_string(),
            fluid: fc.phase.clone(),
            rho_f: props.rho,
            nu_f: props.nu,
            inlet_velocity: fc.inlet_velocity,
            outlet_pressure: fc.outlet_pressure,
            mesh_cells: prod.mesh().n_cells(),
            mesh_counts: prod.mesh_counts,
            outlet_radius: prod.hole_radius(),
            outlet_area_mesh: prod.outlet_area_mesh(),
            cell_check: prod.cell_check.to_string(),
            dem_dt,
            cfd_dt: prod.fluid.dt(),
            coupling_interval: prod.interval,
            coupling_steps: prod.coupling_steps,
            adaptive: prod.adaptive.as_ref().map(|a| a.stats.clone()),
            duration: self.dem.time() - t_start,
            overburden_stress: stage.overburden_stress,
            max_wall_shift: prod.max_wall_shift,
            initial_particles: prod.initial_particles,
            initial_mass: prod.initial_mass,
            remaining_particles: self.dem.ids().len(),
            remaining_mass,
            final_sand: last.clone(),
            class_diameters: diam.clone(),
            t_end: t_end.map(|t| t + t_start),
            max_courant,
            max_drag_balance: max_balance,
            max_u,
            max_mean_particle_velocity: max_vp,
            wall_s: wall,
            dem_s: dt_dem,
            exchange_s: ex_s,
            fluid_s: fl_s,
            other_s: other,
            share_dem: dt_dem / wall,
            share_exchange: ex_s / wall,
            share_fluid: fl_s / wall,
            share_other: other / wall,
            two_phase,
        };
        notes.push(format!(
            "produced {} particles, {:.4e} kg ({:.4} mg; {} deleted, {} ever produced) of {:.4e} kg; per class {:?}",
            last.produced, last.produced_mass, last.produced_mass * 1e6, last.deleted, last.ever_produced,
            prod.initial_mass, last.class_count
        ));
        notes.push(format!(
            "time shares: DEM {:.1} %, exchange {:.1} %, fluid {:.1} %, other {:.1} % of {wall:.1} s",
            100.0 * ps.share_dem, 100.0 * ps.share_exchange, 100.0 * ps.share_fluid, 100.0 * ps.share_other
        ));
        eprintln!("  produce: {}", notes[notes.len() - 2]);
        eprintln!("  produce: {}", notes[notes.len() - 1]);
        self.summary.skips = Some(crate::run::skips::Skips::of(
            &self.summary.stages,
            ex_s + fl_s,
            steps,
            &prod.viscous_skip,
            match self.dem.sleep() {
                Some(sleep) => {
                    crate::run::skips::ParticlesAtRest::of(sleep, self.dem.seconds().contacts)
                }
                None => crate::run::skips::ParticlesAtRest::none(self.dem.name()),
            },
        ));
        self.summary.production = Some(ps);
        Ok(steps)
    }
}

fn write_sand_row(row: &SandRow, w: &mut BufWriter<File>) -> std::io::Result<()> {
    write!(
        w,
        "{:.9e},{},{:.6e},{},{:.6e},{},{:.6e}",
        row.time,
        row.produced,
        row.produced_mass,
        row.deleted,
        row.deleted_mass,
        row.ever_produced,
        row.ever_produced_mass
    )?;
    for n in &row.class_count {
        write!(w, ",{n}")?;
    }
    for m in &row.class_mass {
        write!(w, ",{m:.6e}")?;
    }
    writeln!(w)
}

/// sand_dimensionless.csv (Eqs. 5.7-5.8) and sand_increments.csv (Eq. 5.9, ten t_d bins).
fn write_dimensionless(dir: &Path, sand: &[(f64, f64, f64)]) -> Result<Option<f64>> {
    let rows: Vec<(f64, f64)> = sand.iter().map(|s| (s.0, s.1)).collect();
    let p1 = dir.join("sand_dimensionless.csv");
    let p2 = dir.join("sand_increments.csv");
    let mut w1 = csv(&p1)?;
    let mut w2 = csv(&p2)?;
    writeln!(w1, "t_d,Mcum_d").map_err(wr(&p1))?;
    writeln!(w2, "t_d,M_d").map_err(wr(&p2))?;
    let res = dimensionless(&rows, 0.0, 10);
    let t_end = match &res {
        Some((t_end, curve, inc)) => {
            for (t, m) in curve {
                writeln!(w1, "{t:.6},{m:.6}").map_err(wr(&p1))?;
            }
            for (t, m) in inc {
                writeln!(w2, "{t:.2},{m:.6}").map_err(wr(&p2))?;
            }
            Some(*t_end)
        }
        None => None,
    };
    w1.flush().map_err(wr(&p1))?;
    w2.flush().map_err(wr(&p2))?;
    Ok(t_end)
}

/// sand.png, rings_porosity.png, rings_nb.png and rings_time.csv (the plotted ring series).
fn write_plots(dir: &Path, sand: &[(f64, f64, f64)], rings: &[(f64, Vec<RingRow>)]) -> Result<()> {
    let ms = |t: f64| t * 1e3;
    line_plot(
        &dir.join("sand.png"),
        "Produced sand",
        "time in produce stage [ms]",
        "mass [mg]",
        &[
            Series::line(
                "produced (zone + deleted)",
                sand.iter().map(|s| (ms(s.0), s.1 * 1e6)).collect(),
            ),
            Series::line(
                "deleted (escaped)",
                sand.iter().map(|s| (ms(s.0), s.2 * 1e6)).collect(),
            ),
        ],
    )?;
    let n_rings = rings.first().map(|r| r.1.len()).unwrap_or(0);
    let ring = |f: &dyn Fn(&RingRow) -> f64| -> Vec<Series> {
        (0..n_rings)
            .map(|k| {
                Series::line(
                    format!("ring {}", k + 1),
                    rings
                        .iter()
                        .map(|(t, rows)| (ms(*t), f(&rows[k])))
                        .collect(),
                )
            })
            .collect()
    };
    line_plot(
        &dir.join("rings_porosity.png"),
        "Ring porosity",
        "time in produce stage [ms]",
        "porosity [-]",
        &ring(&|r| r.porosity),
    )?;
    line_plot(
        &dir.join("rings_nb.png"),
        "Ring bond number N_b",
        "time in produce stage [ms]",
        "mean N_b [-]",
        &ring(&|r| r.n_b),
    )?;
    let p = dir.join("rings_time.csv");
    let mut w = csv(&p)?;
    writeln!(w, "time,ring,count,porosity,n_b,n_c,n_t").map_err(wr(&p))?;
    for (t, rows) in rings {
        for r in rows {
            writeln!(
                w,
                "{t:.9e},{},{},{:.6},{:.4},{:.4},{:.4}",
                r.ring, r.count, r.porosity, r.n_b, r.n_c, r.n_t
            )
            .map_err(wr(&p))?;
        }
    }
    w.flush().map_err(wr(&p))
}

/// A sample prepared by the stages before the first produce stage.
pub struct Prepared {
    pub dem: NativeDem,
    pub summary: super::RunSummary,
}

/// Run the stages of `case` before its first produce stage (for `grit bench coupling`).
pub fn prepare(case: &Case, origin: &str, opts: &RunOptions) -> Result<Prepared> {
    let first = case
        .stages
        .iter()
        .position(|s| matches!(s, Stage::Produce(_)))
        .unwrap_or(case.stages.len());
    let (summary, dem) = super::prepare(case, origin, opts, first)?;
    Ok(Prepared { dem, summary })
}
