//! Small two-phase cases used by the VOF validation (`grit validate vof`) and the tests:
//! a 2-D dam break (the interFoam tutorial's geometry without the obstacle), a 2-D drop at
//! rest held by surface tension, water started through a duct from an inlet, and a water flood through a fixed porous bed saturated with
//! heavy oil (a Set IV W-HO analogue).
use super::piso::{Convection, FluidBc, FluidProps, PisoControls, VoidFractionRate};
use super::vof_setup::{FluidSetup, Phases, TwoPhaseProps};
use super::{CouplingFields, SolverControls};
use crate::error::Result;
use crate::mesh::{box_mesh, PatchKind};

/// Air (interFoam damBreak tutorial): ρ = 1 kg/m³, ν = 1.48e-5 m²/s.
pub const AIR: FluidProps = FluidProps {
    rho: 1.0,
    nu: 1.48e-5,
};

/// A 2 x 1 x 1 mm duct of 8 x 4 x 4 cells, water started at 1 cm/s through the inlet
/// (`xmin`) to a fixed-pressure outlet (`xmax`, p = 0), no-slip walls; "water" and "water2"
/// (the same fluid) with α from 1 at the inlet to 0 at the outlet, so that the two-phase
/// solver solves one phase's equations. Default PISO controls (Δt = 1 µs).
pub fn inlet_duct() -> Result<FluidSetup> {
    let mesh = box_mesh([0.0; 3], [2e-3, 1e-3, 1e-3], [8, 4, 4])?;
    let bcs = mesh
        .patches
        .iter()
        .map(|p| {
            Ok(match p.name.as_str() {
                "xmin" => FluidBc::uniform_inlet(&mesh, "xmin", [1e-2, 0.0, 0.0])?,
                "xmax" => FluidBc::Outlet(0.0),
                _ => FluidBc::Wall,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let tp = TwoPhaseProps::new("water", FluidProps::WATER, "water2", FluidProps::WATER);
    let alpha0 = mesh
        .cell_centres
        .iter()
        .map(|c| 1.0 - c[0] / 2e-3)
        .collect();
    let mut s = FluidSetup::new(mesh, Phases::Two(tp), bcs, PisoControls::default());
    s.alpha0 = Some(alpha0);
    Ok(s)
}

/// The dam break of OpenFOAM's damBreak tutorial (0.584 m square, water column 0.1461 m wide
/// and 0.292 m high at the left wall), without the obstacle: `n` × `n` cells, one cell thick
/// (front and back `empty`), walls left, right and bottom, the top open at p = 0
/// (fixed p_rgh, zero-gradient U). Fixed time step `dt`.
pub fn dam_break(n: usize, dt: f64) -> Result<FluidSetup> {
    let (mesh, bcs) = open_box(0.584, n)?;
    let alpha0 = mesh
        .cell_centres
        .iter()
        .map(|c| {
            if c[0] < 0.1461 && c[1] < 0.292 {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let mut tp = TwoPhaseProps::new("water", FluidProps::WATER, "air", AIR);
    tp.inlet_alpha = 0.0;
    let ctl = PisoControls {
        dt,
        n_correctors: 3,
        n_non_orth: 0,
        momentum_predictor: true,
        convection: Convection::Upwind,
        ddt_corr: true,
        ddt_void_fraction: true,
        void_fraction_rate: VoidFractionRate::SolidFlux,
        gravity: [0.0, -9.81, 0.0],
        p_solver: SolverControls::new(1e-10, 0.0, 2000),
        p_final_solver: SolverControls::new(1e-10, 0.0, 2000),
        u_solver: SolverControls::new(1e-10, 0.0, 1000),
        pressure_coupling: None,
    };
    let mut s = FluidSetup::new(mesh, Phases::Two(tp), bcs, ctl);
    s.alpha0 = Some(alpha0);
    Ok(s)
}

/// A square box of side `l`, `n` x `n` cells, one cell thick (front and back `empty`), walls
/// left, right and bottom, the top open at p = 0 (fixed p_rgh, zero-gradient U).
fn open_box(l: f64, n: usize) -> Result<(crate::mesh::PolyMesh, Vec<FluidBc>)> {
    let mut mesh = box_mesh([0.0, 0.0, 0.0], [l, l, l / n as f64], [n, n, 1])?;
    for p in mesh.patches.iter_mut() {
        p.kind = match p.name.as_str() {
            "zmin" | "zmax" => PatchKind::Empty,
            "ymax" => PatchKind::Patch,
            _ => PatchKind::Wall,
        };
    }
    let bcs = mesh
        .patches
        .iter()
        .map(|p| match p.name.as_str() {
            "ymax" => FluidBc::Outlet(0.0),
            _ => FluidBc::Wall,
        })
        .collect();
    Ok((mesh, bcs))
}

/// A 2-D drop at rest: a water cylinder of radius `radius` x the box side in oil (Table 6-2's
/// light oil) at the centre of [`open_box`] of side 4 mm, `n` x `n` cells; no gravity;
/// surface tension `sigma`; the dam break's solver controls, time step `dt`. The interface is
/// smooth, α₁ = (1 - tanh(d / 2Δx)) / 2 at distance d outside the circle: on a sharp one
/// (α₁ the cells' area fractions) interFoam's curvature, and grit's with it, comes out about
/// 20 % low whatever the resolution (Laplace jump 23.7 Pa of 30 at 10 cells per radius). Laplace: the pressure inside exceeds that outside by sigma / R.
pub fn static_drop(n: usize, radius: f64, sigma: f64, dt: f64) -> Result<FluidSetup> {
    let l = 4e-3;
    let (mut s, r) = (dam_break(n, dt)?, radius * l);
    (s.mesh, s.bcs) = open_box(l, n)?;
    let c = 0.5 * l;
    s.alpha0 = Some(
        s.mesh
            .cell_centres
            .iter()
            .map(|x| {
                let d = ((x[0] - c).powi(2) + (x[1] - c).powi(2)).sqrt() - r;
                0.5 * (1.0 - (d / (2.0 * l / n as f64)).tanh())
            })
            .collect(),
    );
    let mut tp = TwoPhaseProps::new("water", FluidProps::WATER, "oil", FluidProps::LIGHT_OIL);
    tp.inlet_alpha = 0.0;
    tp.sigma = sigma;
    s.phases = Phases::Two(tp);
    s.ctl.gravity = [0.0; 3];
    Ok(s)
}

/// The dam-break front: the largest x at which the bottom row of cells holds α ≥ 0.5
/// (linear interpolation between cell centres), as in Martin & Moyce's surge front.
pub fn dam_break_front(setup: &FluidSetup, alpha: &[f64]) -> f64 {
    crossing(&setup.mesh, alpha, 1, 0, false)
}

/// The front of the water layer attached to the left wall: along the bottom row from the
/// left, where α first falls below 0.5 (with an obstacle on the floor, water that has gone
/// over it and landed beyond is not this front).
pub fn surge_front(setup: &FluidSetup, alpha: &[f64]) -> f64 {
    crossing(&setup.mesh, alpha, 1, 0, true)
}

/// The water column's height at the left wall: up the leftmost column of cells from the
/// floor, where α first falls below 0.5.
pub fn column_height(setup: &FluidSetup, alpha: &[f64]) -> f64 {
    crossing(&setup.mesh, alpha, 0, 1, true)
}

/// Along the line of cells whose centres have the least coordinate `across`, the coordinate
/// `along` where α crosses 0.5 downwards, interpolated linearly between centres: the first
/// crossing from the start of the line, or the last (the largest coordinate still wet).
fn crossing(
    m: &crate::mesh::PolyMesh,
    alpha: &[f64],
    across: usize,
    along: usize,
    first_crossing: bool,
) -> f64 {
    let first = m
        .cell_centres
        .iter()
        .map(|c| c[across])
        .fold(f64::INFINITY, f64::min);
    let mut row: Vec<(f64, f64)> = m
        .cell_centres
        .iter()
        .zip(alpha)
        .filter(|(c, _)| (c[across] - first).abs() < 1e-9)
        .map(|(c, &a)| (c[along], a))
        .collect();
    row.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut front = row.first().map(|r| r.0).unwrap_or(0.0);
    for w in row.windows(2) {
        let ((x0, a0), (x1, a1)) = (w[0], w[1]);
        if a0 >= 0.5 {
            front = if a1 < 0.5 {
                x0 + (x1 - x0) * (a0 - 0.5) / (a0 - a1)
            } else {
                x1
            };
        } else if first_crossing {
            break;
        }
    }
    front
}

/// Geometry and flow of [`porous_flood`].
#[derive(Clone, Copy, Debug)]
pub struct PorousFlood {
    /// Channel length (x), height (y), depth (z) [m].
    pub size: [f64; 3],
    pub cells: [usize; 3],
    /// Superficial inlet velocity [m/s] (thesis Set IV: 2.83e-2 m/s).
    pub u_in: f64,
    /// Outlet pressure [Pa] (Set IV: 4.5 MPa).
    pub p_out: f64,
    /// Void fraction of the bed, which fills x in [bed_start, bed_end] (fraction of length).
    pub eps_bed: f64,
    pub bed: [f64; 2],
    /// Implicit drag coefficient in the bed [kg/(m³ s)].
    pub ksl_bed: f64,
    pub dt: f64,
}

impl Default for PorousFlood {
    fn default() -> Self {
        PorousFlood {
            size: [4e-3, 1e-3, 1e-3],
            cells: [20, 5, 5],
            u_in: 2.83e-2,
            p_out: 4.5e6,
            eps_bed: 0.42,
            bed: [0.25, 0.75],
            ksl_bed: 5e6,
            dt: 2e-4,
        }
    }
}

/// Water (phase 1) injected at x = 0 into a channel saturated with heavy oil, through a fixed
/// porous bed (thesis W-HO, Table 7-2 case 5, without particles moving). Returns the setup
/// and the bed's coupling fields.
pub fn porous_flood(p: &PorousFlood) -> Result<(FluidSetup, CouplingFields)> {
    let mesh = box_mesh([0.0, 0.0, 0.0], p.size, p.cells)?;
    let bcs = mesh
        .patches
        .iter()
        .map(|pt| match pt.name.as_str() {
            "xmin" => FluidBc::uniform_inlet(&mesh, "xmin", [p.u_in, 0.0, 0.0]),
            "xmax" => Ok(FluidBc::Outlet(p.p_out)),
            _ => Ok(FluidBc::Wall),
        })
        .collect::<Result<Vec<_>>>()?;
    let n = mesh.n_cells();
    let mut cf = CouplingFields::clear(n);
    for (c, x) in mesh.cell_centres.iter().enumerate() {
        let s = x[0] / p.size[0];
        if s >= p.bed[0] && s <= p.bed[1] {
            cf.eps[c] = p.eps_bed;
            cf.ksl[c] = p.ksl_bed;
        }
    }
    let tp = TwoPhaseProps::new("water", FluidProps::WATER, "oil", FluidProps::HEAVY_OIL);
    let ctl = PisoControls {
        dt: p.dt,
        n_correctors: 2,
        n_non_orth: 0,
        momentum_predictor: true,
        convection: Convection::Upwind,
        ddt_corr: true,
        ddt_void_fraction: true,
        void_fraction_rate: VoidFractionRate::SolidFlux,
        gravity: [0.0, 0.0, -9.81],
        p_solver: SolverControls::new(1e-12, 0.0, 2000),
        p_final_solver: SolverControls::new(1e-12, 0.0, 2000),
        u_solver: SolverControls::new(1e-12, 0.0, 1000),
        pressure_coupling: None,
    };
    let mut s = FluidSetup::new(mesh, Phases::Two(tp), bcs, ctl);
    s.alpha0 = Some(vec![0.0; n]);
    Ok((s, cf))
}
