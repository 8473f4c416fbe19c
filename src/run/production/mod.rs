//! The `produce` stage: sand production from the perforated sample (thesis Ch. 4, 5.3, 6.2).
//!
//! The CFD mesh is an O-grid of the sample as it stands at the start of the stage (bottom wall
//! to the top wall, outlet of the hole's radius on the top wall). With `overburden_stress`
//! (Table 4-1: 1 MPa) the top wall keeps that stress on the sample through a proportional servo
//! (the consolidation's, [`Servo`]); without it the wall stays where the perforation left it.
//! The mesh stays at that height (the thesis's CFDEM), or follows the wall with
//! `fluid.mesh_follows_wall` (`mesh_motion.rs`). The servo recompacts the perforated sample
//! by far more than its elastic strain (mini water: 135 µm, 7 % of its height, in 3 ms), and
//! on the fixed mesh the pore fluid that squeezes out stays in the sliver between the wall
//! and the mesh top instead of leaving through the outlet (docs/reproduction.md measures the
//! difference). The produced zone and the outlet jet are measured from the wall as it is now;
//! grains in the sliver between the wall and the mesh top are in a cell and see its fluid.
//! Every N DEM steps
//! (N = `fluid.coupling_interval`, CFD Δt = N DEM Δt):
//! 1. the model-A exchange (void fraction, Di Felice drag with implicit K_sl, -V∇p, V∇·τ) from
//!    the particles' positions and velocities and the fluid of the last step;
//! 2. those forces go to the particles and stay constant for the next N DEM steps;
//! 3. one PISO step of the fluid with the exchange's ε, K_sl and sources (CFDEM's order);
//! 4. the watch for an exchange that oscillates with the coupling period and grows
//!    (`fluid.oscillation_watch`, src/coupling/oscillation.rs): it stops a fixed-N run early,
//!    with the N to try, and halves an adaptive N.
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
//!
//! Here: the coupled-stage state and its start. `coupling_loop.rs`: the one loop that steps
//! the DEM and couples with the fluid every N steps (`grit run`, hence `grit stress`, and the
//! coupled benchmarks all run it); `coupling_step.rs`: one coupling step; `outlet_jet.rs`: the
//! fluid forces above the outlet; `sand.rs`: the produced-sand bookkeeping; `two_phase.rs`: the
//! cuts of a two-phase run; `sample_fluid.rs`: the mesh and the fluid backend; `outputs.rs`:
//! the stage's files and its part of summary.json; `stage.rs`: the stage as `grit run` drives
//! it; `resume.rs`: the stage's state in a checkpoint.
mod coupling_loop;
mod coupling_step;
mod mesh_motion;
mod outlet_jet;
mod outputs;
mod resume;
mod sample_fluid;
mod sand;
mod stage;
mod two_phase;

pub use coupling_loop::{CouplingHooks, StepEvents};
pub use coupling_step::{CouplingSample, StageTimers};
pub use outputs::{dimensionless, DimensionlessCurves, ProductionSummary};
pub(crate) use sample_fluid::fluid_backend;
pub use sample_fluid::{check_fluid_backend, d50, sample_mesh, NO_OPENFOAM};
pub use sand::{Removed, SandRow};
pub use stage::{prepare, Prepared};
pub use two_phase::TwoPhaseSummary;

use crate::case::{check_dt, Case, Container, CouplingInterval, Fluid as FluidCase, ProduceStage};
use crate::coupling::adaptive::AdaptiveInterval;
use crate::coupling::oscillation::OscillationWatch;
use crate::coupling::viscous_skip::ViscousSkip;
use crate::coupling::{Coupler, CouplingParams, DragTreatment, VoidFractionModel};
use crate::dem::walls::Servo;
use crate::dem::{DemBackend, Vec3};
use crate::error::{GritError, Result};
use crate::fluid::vof_cuts::{CutSample, OutletCuts};
use crate::fluid::vof_setup::{FluidSetup, VofBackend};
use crate::fluid::{sample_bcs, Convection, PisoControls, VoidFractionRate};
use crate::mesh::{CellSizeCheck, CellSizeVerdict, PolyMesh};
use rustc_hash::FxHashSet;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use two_phase::TwoPhase;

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
    /// `fluid.oscillation_watch`: the watch for a growing oscillation of the exchange.
    oscillation: Option<OscillationWatch>,
    /// `fluid.drag_per_dem_step`: the DEM evaluates the drag at every step from the coupling
    /// step's β and fluid velocity.
    drag_per_dem_step: bool,
    /// The top wall's height at the start of the stage (the top of the mesh), the outlet
    /// radius of the mesh and the DEM's hole radius.
    opening: Opening,
    /// The top wall's stress servo, if any.
    servo: Option<Servo>,
    /// The top wall's area under load, π (R² - r_hole²) [m²].
    loaded_area: f64,
    pub max_wall_shift: f64,
    /// `fluid.mesh_follows_wall`: the mesh's motion with the top wall.
    mesh_motion: Option<mesh_motion::MeshMotion>,
    /// Fluid volume in through the inlet and out through the outlet so far [m³].
    pub flow_volumes: [f64; 2],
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
    /// The last coupling step's drag and pressure-gradient force on each particle, in the
    /// order of the DEM's `ids()` then.
    pub last_drag: Vec<Vec3>,
    pub last_pressure: Vec<Vec3>,
    zone: (usize, f64),
    pub cell_check: CellSizeCheck,
    pub mesh_counts: [usize; 4],
}

/// Where the stage opened: the top wall's height (the mesh top), the outlet radius of the
/// mesh and the hole's radius in the DEM.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub(super) struct Opening {
    z_top: f64,
    r_out: f64,
    hole_radius: f64,
}

impl Production {
    /// Open the outlet in the DEM, start the top wall's servo, mesh the sample, check Eq.
    /// 3.22, start the fluid at rest and the coupler.
    pub fn new(
        case: &Case,
        fc: &FluidCase,
        stage: &ProduceStage,
        dem: &mut dyn DemBackend,
    ) -> Result<(Self, Vec<String>)> {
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
        let opening = Opening {
            z_top,
            r_out,
            hole_radius,
        };
        let built = Self::build(case, fc, stage, dem, opening)?;
        dem.set_servo(built.0.servo, built.0.loaded_area)?;
        Ok(built)
    }

    /// The stage as it opened at `opening`, with the fluid at rest: the mesh, the fluid
    /// backend, the coupler and the servo (not yet started in the DEM).
    fn build(
        case: &Case,
        fc: &FluidCase,
        stage: &ProduceStage,
        dem: &dyn DemBackend,
        opening: Opening,
    ) -> Result<(Self, Vec<String>)> {
        let mut warnings = Vec::new();
        let Container::Cylinder { diameter, .. } = case.container else {
            return Err(GritError::invalid(
                "container.kind",
                "not cylinder",
                "the produce stage needs a cylinder",
            ));
        };
        let Opening {
            z_top,
            r_out,
            hole_radius,
        } = opening;
        let servo = stage.overburden_stress.map(|st| Servo {
            target_stress: st,
            max_wall_speed: stage.servo_gain,
            gain: stage.servo_gain,
            approach_fraction: 0.0,
        });
        let loaded_area = PI * (diameter * diameter / 4.0 - hole_radius * hole_radius);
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
            convection: Convection::from_name(&fc.convection).unwrap_or_default(),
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
        let mesh_motion = fc
            .mesh_follows_wall
            .then(|| mesh_motion::MeshMotion::new(&mesh, z_bottom, z_top));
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
                oscillation: fc.oscillation_watch.then(OscillationWatch::default),
                drag_per_dem_step: fc.drag_per_dem_step,
                opening,
                servo,
                loaded_area,
                max_wall_shift: 0.0,
                mesh_motion,
                flow_volumes: [0.0; 2],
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
                last_drag: Vec::new(),
                last_pressure: Vec::new(),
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
        self.opening.hole_radius
    }

    /// The top wall's height now [m].
    fn z_wall(dem: &dyn DemBackend) -> f64 {
        dem.top_z().expect("checked in new")
    }
}
