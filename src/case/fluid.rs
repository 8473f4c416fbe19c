//! The `[fluid]` table and the `produce` stage's keys (thesis Ch. 4, Tables 4-1 and 6-2; Ch. 5.3
//! and 6.2): fluid phase, boundary conditions, CFD mesh, CFD time step and coupling interval,
//! void-fraction model and force switches. docs/case-format.md, section "Sand production",
//! documents every key.
use crate::error::{GritError, Result};
use crate::fluid::vof_cuts::table_7_1;
use crate::fluid::vof_setup::{Phases, TwoPhaseProps};
use crate::fluid::FluidProps;
use serde::{Deserialize, Serialize};

/// The fluid of the coupled stage (one phase, model A).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// "water" (Ch. 5.3), "heavy_oil" or "light_oil" (Table 6-2), or "custom" (then `density`
    /// and `viscosity` are required). `density` / `viscosity` override a named phase.
    #[serde(default = "default_phase")]
    pub phase: String,
    /// Density rho_f [kg/m^3].
    pub density: Option<f64>,
    /// Kinematic viscosity nu [m^2/s] (the thesis tables give nu; mu = rho nu).
    pub viscosity: Option<f64>,
    /// Two-phase flow (thesis Ch. 7, Eqs. 3.40-3.45): the fluid that fills the pores at the
    /// start of the produce stage, displaced by `phase` (injected at the inlet). Same names as
    /// `phase`. Absent: one phase.
    pub reservoir: Option<String>,
    /// Density and kinematic viscosity of the reservoir fluid (override a named one).
    pub reservoir_density: Option<f64>,
    pub reservoir_viscosity: Option<f64>,
    /// Interface compression coefficient C_alpha (Eq. 3.44; the thesis's 1).
    #[serde(default = "one_f64")]
    pub c_alpha: f64,
    /// Surface tension sigma of the two fluids [N/m] (Eq. 3.36's F^sigma, CSF); 0: none.
    #[serde(default)]
    pub surface_tension: f64,
    /// Alpha correctors per fluid step (interFoam's nAlphaCorr).
    #[serde(default = "one_usize")]
    pub n_alpha_corr: usize,
    /// interFoam's MULESCorr: implicit upwind predictor, limited corrections.
    #[serde(default)]
    pub mules_corr: bool,
    /// Sub-steps of the alpha equation per fluid step (interFoam's nAlphaSubCycles).
    #[serde(default = "one_usize")]
    pub n_alpha_sub_cycles: usize,
    /// Breakthrough: the first time the injected fluid makes up this fraction of the fluid
    /// produced through the outlet (per coupling step).
    #[serde(default = "default_breakthrough")]
    pub breakthrough_cut: f64,
    /// Inlet velocity [m/s], radially inward on the whole side wall (Table 4-1).
    pub inlet_velocity: f64,
    /// Outlet pressure [Pa] (full pressure at the outlet, Table 4-1).
    pub outlet_pressure: f64,
    /// Outlet radius [m] on the top wall. Default: the penetrometer circumradius (the DEM hole).
    pub outlet_radius: Option<f64>,
    /// CFD time step [s]; must equal `coupling_interval` x the DEM step of the produce stage.
    /// Default: that product.
    pub dt: Option<f64>,
    /// Coupling interval N: one fluid step and one exchange every N DEM steps, or
    /// "adaptive": N picked at every coupling step (src/coupling/adaptive.rs).
    pub coupling_interval: CouplingInterval,
    /// Adaptive N: the largest N allowed.
    #[serde(default = "default_interval_max")]
    pub coupling_interval_max: u64,
    /// Adaptive N: the bound of the Climent criterion (Eq. 7.2), dx_cfd / (|u_p| t_c) > this.
    #[serde(default = "default_climent")]
    pub climent_ratio: f64,
    /// Adaptive N: the bound on the largest cell Courant number (Eq. 6.3).
    #[serde(default = "one_f")]
    pub courant_bound: f64,
    /// Watch for an exchange that oscillates with the coupling period and grows
    /// (src/coupling/oscillation.rs): a fixed N stops the run early with the N to try, an
    /// adaptive N halves. false: no watch (the overlap watchdog stops such a run later).
    #[serde(default = "yes")]
    pub oscillation_watch: bool,
    /// The drag on the grains evaluated at every DEM step, F = β (U - v_p), from the
    /// coupling step's β and fluid velocity at the grain and the grain's velocity of the
    /// step (CFDEM's implForceDEM), instead of the force of the coupling step held for N
    /// steps. The fluid side is the same. Native DEM only.
    #[serde(default)]
    pub drag_per_dem_step: bool,
    /// "centre" or "divided" (CFDEM voidFractionModel).
    #[serde(default = "default_void_fraction")]
    pub void_fraction: String,
    /// Lower bound of the void fraction (CFDEM alphaMin).
    #[serde(default = "default_eps_min")]
    pub eps_min: f64,
    /// Di Felice drag (Eqs. 3.18-3.21) on the particles and its reaction on the fluid.
    #[serde(default = "yes")]
    pub drag: bool,
    /// "implicit" (K_sl in the momentum matrix, CFDEM) or "explicit".
    #[serde(default = "default_treatment")]
    pub drag_treatment: String,
    /// Pressure-gradient force -V_p grad p (Eq. 3.3), buoyancy included.
    #[serde(default = "yes")]
    pub pressure_force: bool,
    /// Viscous force V_p div tau (Eq. 3.4): true or false forces it; left out, it is measured
    /// over the first coupling steps and dropped when its share of the total fluid force stays
    /// below `viscous_threshold` (src/coupling/skip.rs).
    pub viscous_force: Option<bool>,
    /// Share of |V div tau| in |total fluid force| below which the viscous force is skipped.
    #[serde(default = "default_viscous_threshold")]
    pub viscous_threshold: f64,
    /// Above the top surface (outside the mesh) the fluid leaving the outlet is a plug flow of
    /// the outlet's mean velocity over the hole and at rest beside it; particles there get drag
    /// and buoyancy from it. false: particles above the top surface feel no fluid at all.
    #[serde(default = "yes")]
    pub outlet_jet: bool,
    /// The fluid domain follows the servo's top wall: at every coupling step the mesh is
    /// stretched in z from the bottom wall to the wall as it stands, so the pore fluid the
    /// compaction squeezes out leaves through the outlet. false (the thesis's CFDEM): the mesh
    /// stays at the wall's height at the stage's start.
    #[serde(default)]
    pub mesh_follows_wall: bool,
    /// Keep the ∂ε/∂t terms of model A (continuity and ddt(ε U)), the default. false: ε is
    /// frozen over each fluid step (grains displace no fluid).
    #[serde(default = "yes")]
    pub ddt_void_fraction: bool,
    /// How ∂ε/∂t is evaluated with `ddt_void_fraction`: "solid_flux" (from the grains'
    /// velocities, the solid phase's continuity) or "positions" (ε of two exchanges).
    #[serde(default = "default_void_fraction_rate")]
    pub void_fraction_rate: String,
    /// PISO pressure correctors per fluid step.
    #[serde(default = "default_correctors")]
    pub n_correctors: usize,
    /// Convection scheme: "linear" or "upwind".
    #[serde(default = "default_convection")]
    pub convection: String,
    #[serde(default)]
    pub mesh: FluidMesh,
}

/// The CFD mesh: an O-grid of the sample cylinder as it stands after perforation (top wall
/// height, outlet of the hole radius). Give one of `cells`, `spacing` or the explicit counts.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FluidMesh {
    /// Target cell count (the thesis: 3920 for Set I, 2344 for Set II).
    pub cells: Option<usize>,
    /// Nominal cell length [m] (the thesis Ch. 6: 3.98e-4).
    pub spacing: Option<f64>,
    /// Explicit O-grid counts (all four together).
    pub n_core: Option<usize>,
    pub n_transition: Option<usize>,
    pub n_outer: Option<usize>,
    pub n_z: Option<usize>,
    /// Core half-width a / R (default 0.3).
    pub core_fraction: Option<f64>,
    /// Transition circle radius r_t / R (default 0.55).
    pub transition_fraction: Option<f64>,
    /// Outer ring expansion ratio (default 1).
    pub radial_grading: Option<f64>,
    /// What a breach of Eq. 3.22 (dx_cfd / d_p > 3) does: "error" (default), "warn" or "off".
    /// A mesh whose smallest cells breach it but whose mean cell passes is always a warning.
    #[serde(default = "default_check")]
    pub cell_check: String,
    /// Particle diameter d_p of Eq. 3.22 [m]. Default: the mass-median diameter D50 of the
    /// size classes (the thesis: 0.227 mm).
    pub cell_check_diameter: Option<f64>,
}

/// `fluid.coupling_interval`: a number of DEM steps or "adaptive".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CouplingInterval {
    Fixed(u64),
    Adaptive,
}

impl CouplingInterval {
    /// N of the first coupling period (adaptive: 1, the finest).
    pub fn initial(self) -> u64 {
        match self {
            CouplingInterval::Fixed(n) => n,
            CouplingInterval::Adaptive => 1,
        }
    }
}

impl Serialize for CouplingInterval {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            CouplingInterval::Fixed(n) => s.serialize_u64(*n),
            CouplingInterval::Adaptive => s.serialize_str("adaptive"),
        }
    }
}

impl<'de> Deserialize<'de> for CouplingInterval {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = CouplingInterval;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number of DEM steps >= 1 or \"adaptive\"")
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<Self::Value, E> {
                u64::try_from(v).map(CouplingInterval::Fixed).map_err(|_| {
                    E::custom(format!(
                        "{v}: must be a number of DEM steps >= 1 or \"adaptive\""
                    ))
                })
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<Self::Value, E> {
                Ok(CouplingInterval::Fixed(v))
            }
            fn visit_str<E: serde::de::Error>(
                self,
                v: &str,
            ) -> std::result::Result<Self::Value, E> {
                if v == "adaptive" {
                    Ok(CouplingInterval::Adaptive)
                } else {
                    Err(E::custom(format!(
                        "\"{v}\": must be a number of DEM steps >= 1 or \"adaptive\""
                    )))
                }
            }
        }
        d.deserialize_any(V)
    }
}

fn default_interval_max() -> u64 {
    100
}
fn default_climent() -> f64 {
    3.0
}
fn one_f() -> f64 {
    1.0
}
fn default_viscous_threshold() -> f64 {
    0.01
}
fn default_phase() -> String {
    "water".into()
}
fn default_void_fraction_rate() -> String {
    "solid_flux".into()
}
fn one_f64() -> f64 {
    1.0
}
fn default_breakthrough() -> f64 {
    0.01
}
fn default_void_fraction() -> String {
    "centre".into()
}
fn default_eps_min() -> f64 {
    0.1
}
fn yes() -> bool {
    true
}
fn default_treatment() -> String {
    "implicit".into()
}
fn default_correctors() -> usize {
    2
}
fn one_usize() -> usize {
    1
}
fn default_convection() -> String {
    "linear".into()
}
fn default_check() -> String {
    "error".into()
}

/// Keys of the `produce` stage.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ProduceStage {
    /// Physical time of the stage [s]. Give `duration` or `steps`.
    pub duration: Option<f64>,
    /// DEM steps of the stage.
    pub steps: Option<u64>,
    /// DEM time step of the stage [s] (Table 4-1: 1e-8 Set I, 2e-8 Set II). Default: dem.dt.
    pub dem_dt: Option<f64>,
    /// A particle counts as produced while its centre is more than this many of its own
    /// diameters above the top surface (Ch. 6: one).
    #[serde(default = "default_produced")]
    pub produced_height: f64,
    /// ... and is deleted from the run above this many diameters (Ch. 6: four).
    #[serde(default = "default_delete")]
    pub delete_height: f64,
    /// Coupling steps between two rows of coupling.csv (and sand.csv).
    #[serde(default = "one")]
    pub series_every: u64,
    /// Coupling steps between two fluid VTK files (0: at the start and the end only).
    #[serde(default)]
    pub fluid_vtk_every: u64,
    /// Vertical stress [Pa] the top wall keeps on the sample during the stage (Table 4-1's
    /// overburden stress, 1 MPa for Sets I and II): the wall follows a proportional servo.
    /// Absent: the top wall stays where the perforation left it.
    pub overburden_stress: Option<f64>,
    /// Servo gain [m/s]: wall speed = gain x (target - stress) / target, at most `gain`.
    #[serde(default = "default_servo_gain")]
    pub servo_gain: f64,
}
fn default_servo_gain() -> f64 {
    0.1
}
fn default_produced() -> f64 {
    1.0
}
fn default_delete() -> f64 {
    4.0
}
fn one() -> u64 {
    1
}

/// The named fluids: Table 6-2 (water, heavy and light oil) and the CO2 states of Table 7-1.
const NAMED: [(&str, FluidProps); 5] = [
    ("water", FluidProps::WATER),
    ("heavy_oil", FluidProps::HEAVY_OIL),
    ("light_oil", FluidProps::LIGHT_OIL),
    ("co2_1mpa", table_7_1::CO2_1MPA),
    ("co2_4.5mpa", table_7_1::CO2_4_5MPA),
];

/// A named or custom fluid with optional overrides; `key` names the case key in errors.
fn named_props(
    key: &str,
    name: &str,
    rho: (&str, Option<f64>),
    nu: (&str, Option<f64>),
) -> Result<FluidProps> {
    let base = match NAMED.iter().find(|n| n.0 == name) {
        Some(n) => Some(n.1),
        None if name == "custom" => None,
        None => {
            return Err(GritError::invalid(
                key,
                name,
                "must be \"water\", \"heavy_oil\", \"light_oil\", \"co2_1mpa\", \"co2_4.5mpa\" or \"custom\"",
            ))
        }
    };
    match (rho.1.or(base.map(|b| b.rho)), nu.1.or(base.map(|b| b.nu))) {
        (Some(r), Some(n)) => Ok(FluidProps { rho: r, nu: n }),
        _ => Err(GritError::invalid(
            key,
            "custom",
            format!("needs {} and {}", rho.0, nu.0),
        )),
    }
}

impl Fluid {
    /// Density and kinematic viscosity of the (injected) phase.
    pub fn props(&self) -> Result<FluidProps> {
        named_props(
            "fluid.phase",
            &self.phase,
            ("fluid.density", self.density),
            ("fluid.viscosity", self.viscosity),
        )
    }
    /// Density and kinematic viscosity of the reservoir fluid, if the flow is two-phase.
    pub fn reservoir_props(&self) -> Result<Option<FluidProps>> {
        self.reservoir
            .as_deref()
            .map(|r| {
                named_props(
                    "fluid.reservoir",
                    r,
                    ("fluid.reservoir_density", self.reservoir_density),
                    ("fluid.reservoir_viscosity", self.reservoir_viscosity),
                )
            })
            .transpose()
    }
    /// One phase, or two (phase 1 injected, α₁ = 1 at the inlet; phase 2 the reservoir
    /// fluid). OpenFOAM phase names are the case's names with '.' as '_', and "_injected"
    /// appended to phase 1 when both are the same fluid (a tracer run).
    pub fn phases(&self) -> Result<Phases> {
        let p1 = self.props()?;
        let Some(p2) = self.reservoir_props()? else {
            return Ok(Phases::One(p1));
        };
        let word = |n: &str| n.replace('.', "_");
        let r = self.reservoir.as_deref().unwrap_or_default();
        let mut n1 = word(&self.phase);
        let n2 = word(r);
        if n1 == n2 {
            n1.push_str("_injected");
        }
        let mut t = TwoPhaseProps::new(&n1, p1, &n2, p2);
        t.c_alpha = self.c_alpha;
        t.sigma = self.surface_tension;
        t.n_alpha_corr = self.n_alpha_corr;
        t.mules_corr = self.mules_corr;
        t.n_alpha_sub_cycles = self.n_alpha_sub_cycles;
        t.inlet_alpha = 1.0;
        Ok(Phases::Two(t))
    }
}

fn positive(key: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(GritError::invalid(key, v, "must be a finite number > 0"))
    }
}

/// Rules of the `[fluid]` table (those that need no run-time state).
pub fn validate_fluid(f: &Fluid, dem_dt: Option<f64>) -> Result<()> {
    let props = f.props()?;
    positive("fluid.density", props.rho)?;
    positive("fluid.viscosity", props.nu)?;
    if let Some(r) = f.reservoir_props()? {
        positive("fluid.reservoir_density", r.rho)?;
        positive("fluid.reservoir_viscosity", r.nu)?;
    } else if f.reservoir_density.is_some() || f.reservoir_viscosity.is_some() {
        return Err(GritError::invalid(
            "fluid.reservoir_density",
            "given",
            "needs fluid.reservoir (the fluid in the pores at the start)",
        ));
    }
    if f.mesh_follows_wall {
        if f.reservoir.is_some() {
            return Err(GritError::invalid(
                "fluid.mesh_follows_wall",
                true,
                "works with one phase only (the two-phase solver keeps its mesh fixed): drop it or fluid.reservoir",
            ));
        }
        if f.ddt_void_fraction && f.void_fraction_rate == "positions" {
            return Err(GritError::invalid(
                "fluid.mesh_follows_wall",
                true,
                "needs void_fraction_rate = \"solid_flux\" (ε of two exchanges on two meshes has no ∂ε/∂t)",
            ));
        }
    }
    if !(f.c_alpha.is_finite() && f.c_alpha >= 0.0) {
        return Err(GritError::invalid(
            "fluid.c_alpha",
            f.c_alpha,
            "must be >= 0",
        ));
    }
    if !(f.surface_tension.is_finite() && f.surface_tension >= 0.0) {
        return Err(GritError::invalid(
            "fluid.surface_tension",
            f.surface_tension,
            "must be a finite number >= 0 [N/m]",
        ));
    }
    if f.surface_tension > 0.0 && f.reservoir.is_none() {
        return Err(GritError::invalid(
            "fluid.surface_tension",
            f.surface_tension,
            "acts between two fluids: give fluid.reservoir, or drop it",
        ));
    }
    if !(1..=20).contains(&f.n_alpha_corr) {
        return Err(GritError::invalid(
            "fluid.n_alpha_corr",
            f.n_alpha_corr,
            "must be 1 to 20",
        ));
    }
    if !(1..=20).contains(&f.n_alpha_sub_cycles) {
        return Err(GritError::invalid(
            "fluid.n_alpha_sub_cycles",
            f.n_alpha_sub_cycles,
            "must be 1 to 20",
        ));
    }
    if !(f.breakthrough_cut > 0.0 && f.breakthrough_cut <= 1.0) {
        return Err(GritError::invalid(
            "fluid.breakthrough_cut",
            f.breakthrough_cut,
            "must be in (0, 1]",
        ));
    }
    if !(f.inlet_velocity.is_finite() && f.inlet_velocity >= 0.0) {
        return Err(GritError::invalid(
            "fluid.inlet_velocity",
            f.inlet_velocity,
            "must be a finite number >= 0 (m/s, radially inward)",
        ));
    }
    if !f.outlet_pressure.is_finite() {
        return Err(GritError::invalid(
            "fluid.outlet_pressure",
            f.outlet_pressure,
            "must be finite",
        ));
    }
    if let Some(r) = f.outlet_radius {
        positive("fluid.outlet_radius", r)?;
    }
    match f.coupling_interval {
        CouplingInterval::Fixed(0) => {
            return Err(GritError::invalid(
                "fluid.coupling_interval",
                0,
                "must be >= 1 (DEM steps per fluid step) or \"adaptive\"",
            ))
        }
        CouplingInterval::Fixed(n) => {
            if let Some(dt) = f.dt {
                positive("fluid.dt", dt)?;
                if let Some(d) = dem_dt {
                    check_dt(dt, d, n)?;
                }
            }
        }
        CouplingInterval::Adaptive => {
            if let Some(dt) = f.dt {
                return Err(GritError::invalid(
                    "fluid.dt",
                    dt,
                    "cannot be given with fluid.coupling_interval = \"adaptive\" (the CFD dt is N x the DEM step with N picked at every coupling step): leave fluid.dt out",
                ));
            }
            if f.coupling_interval_max == 0 {
                return Err(GritError::invalid(
                    "fluid.coupling_interval_max",
                    0,
                    "must be >= 1 (the largest adaptive N)",
                ));
            }
            positive("fluid.climent_ratio", f.climent_ratio)?;
            positive("fluid.courant_bound", f.courant_bound)?;
        }
    }
    if !(f.viscous_threshold.is_finite() && (0.0..1.0).contains(&f.viscous_threshold)) {
        return Err(GritError::invalid(
            "fluid.viscous_threshold",
            f.viscous_threshold,
            "must be in [0, 1) (a share of the total fluid force; 0 never skips)",
        ));
    }
    if !matches!(f.void_fraction.as_str(), "centre" | "divided") {
        return Err(GritError::invalid(
            "fluid.void_fraction",
            &f.void_fraction,
            "must be \"centre\" or \"divided\"",
        ));
    }
    if !matches!(f.void_fraction_rate.as_str(), "solid_flux" | "positions") {
        return Err(GritError::invalid(
            "fluid.void_fraction_rate",
            &f.void_fraction_rate,
            "must be \"solid_flux\" or \"positions\"",
        ));
    }
    if !(f.eps_min > 0.0 && f.eps_min < 1.0) {
        return Err(GritError::invalid(
            "fluid.eps_min",
            f.eps_min,
            "must be in (0, 1)",
        ));
    }
    if !matches!(f.drag_treatment.as_str(), "implicit" | "explicit") {
        return Err(GritError::invalid(
            "fluid.drag_treatment",
            &f.drag_treatment,
            "must be \"implicit\" or \"explicit\"",
        ));
    }
    if crate::fluid::Convection::from_name(&f.convection).is_none() {
        return Err(GritError::invalid(
            "fluid.convection",
            &f.convection,
            "must be \"linear\", \"upwind\", \"linearUpwind\" or \"vanLeer\"",
        ));
    }
    if f.n_correctors == 0 || f.n_correctors > 20 {
        return Err(GritError::invalid(
            "fluid.n_correctors",
            f.n_correctors,
            "must be in [1, 20]",
        ));
    }
    let m = &f.mesh;
    let explicit = [m.n_core, m.n_transition, m.n_outer, m.n_z];
    let n_explicit = explicit.iter().filter(|v| v.is_some()).count();
    let ways =
        m.cells.is_some() as usize + m.spacing.is_some() as usize + (n_explicit > 0) as usize;
    if ways > 1 {
        return Err(GritError::invalid(
            "fluid.mesh",
            "cells/spacing/n_core..",
            "give one of fluid.mesh.cells, fluid.mesh.spacing or the explicit counts",
        ));
    }
    if ways == 0 {
        return Err(GritError::invalid(
            "fluid.mesh",
            "{}",
            "give fluid.mesh.cells, fluid.mesh.spacing or n_core, n_transition, n_outer and n_z",
        ));
    }
    if n_explicit > 0 && n_explicit < 4 {
        return Err(GritError::invalid(
            "fluid.mesh",
            format!("{n_explicit} of 4 counts"),
            "n_core, n_transition, n_outer and n_z go together",
        ));
    }
    for (k, v) in [
        ("fluid.mesh.n_core", m.n_core),
        ("fluid.mesh.n_transition", m.n_transition),
        ("fluid.mesh.n_outer", m.n_outer),
        ("fluid.mesh.n_z", m.n_z),
    ] {
        if v == Some(0) {
            return Err(GritError::invalid(k, 0, "must be >= 1"));
        }
    }
    if let Some(c) = m.cells {
        if !(20..=2_000_000).contains(&c) {
            return Err(GritError::invalid(
                "fluid.mesh.cells",
                c,
                "must be in [20, 2e6]",
            ));
        }
    }
    if let Some(s) = m.spacing {
        positive("fluid.mesh.spacing", s)?;
    }
    if let Some(v) = m.core_fraction {
        if !(v > 0.0 && v < 0.7) {
            return Err(GritError::invalid(
                "fluid.mesh.core_fraction",
                v,
                "must be in (0, 0.7)",
            ));
        }
    }
    if let Some(v) = m.transition_fraction {
        if !(v > 0.0 && v < 1.0) {
            return Err(GritError::invalid(
                "fluid.mesh.transition_fraction",
                v,
                "must be in (0, 1)",
            ));
        }
    }
    if let Some(v) = m.radial_grading {
        positive("fluid.mesh.radial_grading", v)?;
    }
    if !matches!(m.cell_check.as_str(), "error" | "warn" | "off") {
        return Err(GritError::invalid(
            "fluid.mesh.cell_check",
            &m.cell_check,
            "must be \"error\", \"warn\" or \"off\"",
        ));
    }
    if let Some(d) = m.cell_check_diameter {
        positive("fluid.mesh.cell_check_diameter", d)?;
    }
    Ok(())
}

/// CFD dt = N x DEM dt (thesis Ch. 5.3: "an integer multiple of the DEM time-step").
pub fn check_dt(cfd_dt: f64, dem_dt: f64, n: u64) -> Result<()> {
    let want = n as f64 * dem_dt;
    if (cfd_dt - want).abs() > 1e-9 * want {
        return Err(GritError::invalid(
            "fluid.dt",
            cfd_dt,
            format!(
                "must equal fluid.coupling_interval x the DEM step = {n} x {dem_dt:e} = {want:e} s (or leave fluid.dt out)"
            ),
        ));
    }
    Ok(())
}

/// Rules of one produce stage.
pub fn validate_produce(key: &dyn Fn(&str) -> String, p: &ProduceStage) -> Result<()> {
    match (p.duration, p.steps) {
        (Some(_), Some(_)) => {
            return Err(GritError::invalid(
                key("duration"),
                "duration and steps",
                "give duration or steps, not both",
            ))
        }
        (None, None) => {
            return Err(GritError::invalid(
                key("duration"),
                "none",
                "give duration (s) or steps",
            ))
        }
        (Some(d), None) => positive(&key("duration"), d)?,
        (None, Some(s)) => {
            if s == 0 {
                return Err(GritError::invalid(key("steps"), 0, "must be > 0"));
            }
        }
    }
    if let Some(dt) = p.dem_dt {
        positive(&key("dem_dt"), dt)?;
    }
    positive(&key("produced_height"), p.produced_height)?;
    if !(p.delete_height.is_finite() && p.delete_height > p.produced_height) {
        return Err(GritError::invalid(
            key("delete_height"),
            p.delete_height,
            format!("must be > produced_height = {}", p.produced_height),
        ));
    }
    if p.series_every == 0 {
        return Err(GritError::invalid(key("series_every"), 0, "must be >= 1"));
    }
    if let Some(s) = p.overburden_stress {
        positive(&key("overburden_stress"), s)?;
    }
    positive(&key("servo_gain"), p.servo_gain)?;
    Ok(())
}
