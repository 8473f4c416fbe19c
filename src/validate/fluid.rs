//! Fluid and coupling validation (DESIGN.md §4; issue 4 item 6): `grit validate fluid`.
//!
//! (a) [`fixed_bed`]: frozen bed in a duct; model-A momentum balance (conservation law) and the
//!     ratio to Ergun. (b) [`radial_darcy`]: radial flow through a fixed annular bed against the
//!     analytic logarithmic Darcy profile. (c) [`settling`]: one particle settling in the thesis
//!     fluids; ODE terminal velocity against the independently solved force balance, and the
//!     ratio to Stokes (Eq. 6.4). (d) [`mesh_convergence`]: Table 6-3's three-mesh comparison.
use super::{Check, Report};
use crate::coupling::{Coupler, CouplingParams, FluidState, Particles, VoidFractionModel};
use crate::error::Result;
use crate::fluid::vof_setup::{FluidSetup, Phases, TwoPhaseProps};
use crate::fluid::{CouplingFields, FluidBackend, FluidBc, FluidProps, NativeFluid, PisoControls};
use crate::mesh::{box_mesh, AnnulusParams, OGridParams, PatchKind, PolyMesh};
use crate::vec3::Vec3;
use crate::vec3::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Run every check (a)-(d), print the table, return it.
pub fn run_all() -> Result<Report> {
    let mut r = Report::new("grit validate fluid: native fluid and model-A coupling");
    r.extend(fixed_bed(&FixedBedSetup::default())?.checks);
    r.extend(
        fixed_bed(&FixedBedSetup {
            void_fraction: VoidFractionModel::Divided,
            ..Default::default()
        })?
        .checks,
    );
    r.extend(radial_darcy(&RadialDarcySetup::default())?.checks);
    r.extend(settling_all()?);
    r.extend(mesh_convergence(&MeshConvergenceSetup::default())?.checks);
    println!("{r}");
    Ok(r)
}

/// Run the fluid to steady state with frozen particles, exchanging every step.
/// Returns the number of steps and the last relative velocity change.
fn run_to_steady(
    fluid: &mut dyn FluidBackend,
    coupler: &mut Coupler,
    p: Particles,
    u_ref: f64,
    tol: f64,
    max_steps: usize,
) -> Result<(usize, f64)> {
    let mut change = f64::INFINITY;
    for s in 0..max_steps {
        let ex = coupler.exchange(fluid.mesh(), p, FluidState::of(&*fluid));
        let u0 = fluid.u().to_vec();
        fluid.step(&ex.fields)?;
        change = fluid
            .u()
            .iter()
            .zip(&u0)
            .map(|(a, b)| norm(sub(*a, *b)))
            .fold(0.0, f64::max)
            / u_ref;
        if std::env::var("GRIT_DEBUG").is_ok() && s % 100 == 0 {
            eprintln!("step {s} change {change:.3e} {}", fluid.last_report());
        }
        if change < tol && s > 2 {
            return Ok((s + 1, change));
        }
    }
    Ok((max_steps, change))
}

/// Random point inside convex cell `c` (convex combination of its vertices).
fn random_point_in_cell(mesh: &PolyMesh, c: usize, rng: &mut ChaCha8Rng) -> Vec3 {
    let mut verts: Vec<usize> = mesh
        .cell_faces_of(c)
        .iter()
        .flat_map(|&f| mesh.faces[f].iter().copied())
        .collect();
    verts.sort_unstable();
    verts.dedup();
    let w: Vec<f64> = verts
        .iter()
        .map(|_| rng.gen::<f64>().powi(2) + 1e-3)
        .collect();
    let ws: f64 = w.iter().sum();
    let mut x = ZERO;
    for (v, wi) in verts.iter().zip(&w) {
        axpy(&mut x, wi / ws, mesh.points[*v]);
    }
    x
}

// ------------------------------------------------------------------------------------- (a)

/// Fixed bed in a duct (inlet x-min, outlet x-max, slip side walls).
#[derive(Clone, Debug)]
pub struct FixedBedSetup {
    pub length: f64,
    pub width: f64,
    pub cells: [usize; 3],
    /// Bed between these x positions [m].
    pub bed: (f64, f64),
    pub d_p: f64,
    /// Target void fraction (the count per cell is rounded).
    pub eps: f64,
    pub u_in: f64,
    pub fluid: FluidProps,
    pub void_fraction: VoidFractionModel,
}

impl Default for FixedBedSetup {
    fn default() -> Self {
        FixedBedSetup {
            length: 12e-3,
            width: 2e-3,
            cells: [24, 4, 4],
            bed: (3e-3, 9e-3),
            d_p: 0.2e-3,
            eps: 0.4,
            // Re_p = ρ d U_s / μ = 0.5 in water.
            u_in: 2.5e-3,
            fluid: FluidProps::WATER,
            void_fraction: VoidFractionModel::Centre,
        }
    }
}

pub struct FixedBedResult {
    pub checks: Vec<Check>,
    pub dp_area: f64,
    /// Net momentum flux (convective + viscous) through inlet and outlet [N].
    pub boundary_momentum: f64,
    pub particle_force: f64,
    /// The viscous stress on the velocity steps at both bed ends as a fraction of Δp A:
    /// how far the grains' force sum may stray from Δp A.
    pub step_stress: f64,
    /// The void-fraction steps at the bed's ends against the model-A balance.
    pub jump: EpsJump,
    pub ergun_ratio: f64,
    pub eps_bed: f64,
    pub re_p: f64,
    pub steps: usize,
}

/// (a) Model-A momentum balance of a frozen bed: at steady state, summing the discrete fluid
/// momentum equation over the cells gives Σ_c ε_c ∇p_c V_c = -Σ_c K_sl U V = -Σ f_drag, and the
/// particles' pressure-gradient forces add -Σ_c (1-ε_c) ∇p_c V_c (centre void fraction), so
/// Σ (f_drag + f_∇p)·x̂ = -Σ_c ∇p_c V_c·x̂ = (p_in - p_out) A exactly (Gauss gradient telescopes
/// to the boundary). Compared against: conservation law, to solver tolerance. The bed pressure
/// drop is also reported as a ratio to Ergun (DESIGN §4: Di Felice gives ~0.9-1.0 × Ergun at
/// ε ≈ 0.4, Re_p 0.1-1.5; judged within [0.85, 1.05]).
pub fn fixed_bed(s: &FixedBedSetup) -> Result<FixedBedResult> {
    let setup = fixed_bed_fluid(s, false)?;
    let mesh = setup.mesh.clone();
    let bed = Bed::new(s, &mesh);
    let (x, eps_bed, parts) = (&bed.x, bed.eps, bed.particles());
    let mut fluid = NativeFluid::new(mesh.clone(), s.fluid, setup.bcs, setup.ctl)?;
    let params = CouplingParams {
        void_fraction: s.void_fraction,
        viscous_force: false,
        ..Default::default()
    };
    let mut coupler = Coupler::new(&mesh, params);
    let (steps, _) = run_to_steady(&mut fluid, &mut coupler, parts, s.u_in, 2e-9, 3000)?;
    let ex = coupler.exchange(&mesh, parts, FluidState::of(&fluid));
    let particle_force: f64 = (0..x.len())
        .map(|i| ex.drag[i][0] + ex.pressure[i][0])
        .sum();
    // -Σ_b p_b S_b,x over the boundary (full pressure, gravity is along z).
    let mut dp_area = 0.0;
    for f in mesh.n_internal_faces()..mesh.n_faces() {
        dp_area -= fluid.boundary_p(f) * mesh.face_areas[f][0];
    }
    // Net momentum flux through the inlet and outlet (x): convective ρ φ_b U_b and viscous
    // μ ε |S| δ (U_b - U_c) on fixed-value faces; slip walls carry none in x.
    let mut m_b = 0.0;
    for f in mesh.n_internal_faces()..mesh.n_faces() {
        let c = mesh.owner[f];
        let ub = fluid.boundary_u(f);
        m_b -= s.fluid.rho * fluid.phi()[f] * ub[0];
        if mesh.patches[mesh.patch_of_face(f).unwrap_or(0)].name == "xmin" {
            m_b += s.fluid.mu()
                * ex.fields.eps[c]
                * mesh.mag_sf[f]
                * mesh.delta_coeffs[f]
                * (ub[0] - fluid.u()[c][0]);
        }
    }
    let area = s.width * s.width;
    let l_bed = s.bed.1 - s.bed.0;
    let mu = s.fluid.mu();
    let us = s.u_in;
    let e = eps_bed;
    let ergun = l_bed
        * (150.0 * mu * (1.0 - e).powi(2) * us / (e.powi(3) * s.d_p * s.d_p)
            + 1.75 * s.fluid.rho * (1.0 - e) * us * us / (e.powi(3) * s.d_p));
    let ergun_ratio = particle_force / area / ergun;
    let re_p = s.fluid.rho * s.d_p * us / mu;
    let tag = match s.void_fraction {
        VoidFractionModel::Centre => "centre",
        VoidFractionModel::Divided => "divided",
    };
    let rel = (particle_force - (dp_area + m_b)).abs() / dp_area.abs();
    // The cells' velocities come from their face fluxes (fluid::eps_step), not from their
    // own momentum equations, and the two differ at the bed's ends by the viscous stress on
    // the velocity step U_s → U_s/ε there, which the face pressures do not carry: the sum
    // of the grains' forces is exact up to that stress at both ends (measured: 7.3e-5 of
    // Δp A at 24 cells, 1.4e-4 at 48, 3.7e-5 at 12; the stress estimate is 4.8e-5 at 24).
    let dx = s.length / s.cells[0] as f64;
    let step_stress = 2.0 * s.fluid.mu() * s.u_in * (1.0 / eps_bed - 1.0) / dx * area / dp_area;
    let jump = EpsJump::measure(s, &fluid, x.len(), eps_bed);
    let mut checks = Vec::new();
    let name = format!("(a) fixed bed balance Σ(f_d+f_∇p) = Δp A [{tag}]");
    if s.void_fraction == VoidFractionModel::Centre {
        checks.push(Check::judged(name, "conservation", particle_force, dp_area + m_b, rel, 2.0 * step_stress, format!("reference = Δp A + boundary momentum flux ({:.2e} of Δp A); tolerance twice the viscous stress on the bed ends' velocity steps; {} particles, eps {:.4}, {} steps", m_b / dp_area, x.len(), eps_bed, steps)));
        checks.push(Check::judged(
            "(a) fixed bed Δp / Ergun (in [0.85, 1.05])",
            "Ergun",
            ergun_ratio,
            1.0,
            if (0.85..=1.05).contains(&ergun_ratio) {
                0.0
            } else {
                (ergun_ratio - 0.95).abs()
            },
            0.0,
            format!("Re_p = {re_p:.3}, eps = {eps_bed:.4}, d = {:.2e} m", s.d_p),
        ));
    } else {
        checks.push(Check::info(name, "conservation", particle_force, dp_area + m_b, "divided spreads volume over cells while ∇p is taken at the centre cell: not exact by construction"));
        checks.push(Check::info(
            format!("(a) fixed bed Δp / Ergun [{tag}]"),
            "Ergun",
            ergun_ratio,
            1.0,
            format!("Re_p = {re_p:.3}"),
        ));
    }
    if s.void_fraction == VoidFractionModel::Centre {
        checks.extend(jump.checks(s, "(a) fixed bed"));
    }
    Ok(FixedBedResult {
        checks,
        dp_area,
        boundary_momentum: m_b,
        particle_force,
        step_stress,
        jump,
        ergun_ratio,
        eps_bed,
        re_p,
        steps,
    })
}

/// The fixed bed's fluid: water in through xmin at U_s, out through xmax at 1 MPa, slip side
/// walls (empty patches where the duct is one cell across, for backends without slip walls).
/// `two_phase`: the VOF with water (α = 1) everywhere and light oil as the second phase.
pub fn fixed_bed_fluid(s: &FixedBedSetup, two_phase: bool) -> Result<FluidSetup> {
    let mut mesh = box_mesh([0.0, 0.0, 0.0], [s.length, s.width, s.width], s.cells)?;
    let one_d = s.cells[1] == 1 && s.cells[2] == 1;
    let bcs: Vec<FluidBc> = mesh
        .patches
        .iter()
        .map(|p| match p.name.as_str() {
            "xmin" => FluidBc::Inlet(vec![[s.u_in, 0.0, 0.0]; p.size]),
            "xmax" => FluidBc::Outlet(1e6),
            _ => FluidBc::Slip,
        })
        .collect();
    if one_d {
        for p in mesh.patches.iter_mut().filter(|p| !p.name.starts_with('x')) {
            p.kind = PatchKind::Empty;
        }
    }
    let ctl = PisoControls {
        dt: 1e-3,
        n_non_orth: 0,
        // Horizontal duct with a vertical outlet plane: no gravity (see FixedBedSetup).
        gravity: ZERO,
        p_solver: crate::fluid::SolverControls::new(1e-14, 0.0, 5000),
        p_final_solver: crate::fluid::SolverControls::new(1e-14, 0.0, 5000),
        u_solver: crate::fluid::SolverControls::new(1e-14, 0.0, 5000),
        ..Default::default()
    };
    let n = mesh.n_cells();
    let mut setup = FluidSetup::new(mesh, Phases::One(s.fluid), bcs, ctl);
    if two_phase {
        setup.phases = Phases::Two(TwoPhaseProps::new(
            "water",
            s.fluid,
            "oil",
            FluidProps::LIGHT_OIL,
        ));
        setup.alpha0 = Some(vec![1.0; n]);
    }
    Ok(setup)
}

/// The bed's frozen grains (random points in the bed's cells, the count per cell rounded to
/// the target ε, at rest) and the bed's void fraction.
struct Bed {
    x: Vec<Vec3>,
    v: Vec<Vec3>,
    r: Vec<f64>,
    eps: f64,
}

impl Bed {
    fn new(s: &FixedBedSetup, mesh: &PolyMesh) -> Bed {
        let vp = std::f64::consts::PI * s.d_p.powi(3) / 6.0;
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut x = Vec::new();
        let mut bed_vol = 0.0;
        let mut bed_solid = 0.0;
        for c in 0..mesh.n_cells() {
            let xc = mesh.cell_centres[c][0];
            if xc > s.bed.0 && xc < s.bed.1 {
                let n = ((1.0 - s.eps) * mesh.cell_volumes[c] / vp).round() as usize;
                for _ in 0..n {
                    x.push(random_point_in_cell(mesh, c, &mut rng));
                }
                bed_vol += mesh.cell_volumes[c];
                bed_solid += n as f64 * vp;
            }
        }
        Bed {
            v: vec![ZERO; x.len()],
            r: vec![0.5 * s.d_p; x.len()],
            x,
            eps: 1.0 - bed_solid / bed_vol,
        }
    }
    fn particles(&self) -> Particles<'_> {
        Particles {
            x: &self.x,
            v: &self.v,
            r: &self.r,
        }
    }
}

/// The fixed bed's void-fraction steps on any fluid backend built from
/// [`fixed_bed_fluid`]: the grains frozen, the fluid run to steady state, [`EpsJump`].
pub fn eps_steps(s: &FixedBedSetup, fluid: &mut dyn FluidBackend) -> Result<EpsJump> {
    let mesh = fluid.mesh().clone();
    let bed = Bed::new(s, &mesh);
    let params = CouplingParams {
        void_fraction: s.void_fraction,
        viscous_force: false,
        ..Default::default()
    };
    let mut coupler = Coupler::new(&mesh, params);
    run_to_steady(fluid, &mut coupler, bed.particles(), s.u_in, 2e-9, 3000)?;
    Ok(EpsJump::measure(s, fluid, bed.x.len(), bed.eps))
}

/// The void-fraction steps at the ends of the fixed bed (clear fluid on both sides), measured
/// against the model-A balance computed without the solver: at steady state the superficial
/// velocity is U_s everywhere, so every bed cell carries n_p Di Felice drags at u = U_s/ε
/// (Eq. 3.18) and ε dp/dx = -Σ f_d / V_c (Eq. 3.14b with ∂/∂t = 0 and no convection or
/// shear in plug flow); the clear cells carry U = U_s and no gradient.
pub struct EpsJump {
    /// Pressure drop across the duct from the solver [Pa] (inlet face mean - outlet).
    pub dp: f64,
    /// The balance's pressure drop [Pa].
    pub dp_balance: f64,
    /// Largest |ε U_x / U_s - 1| over the bed cells, and over the clear cells.
    pub bed_velocity_error: f64,
    pub clear_velocity_error: f64,
    /// ε U_x / U_s of each x layer (cells of a layer averaged), inlet first.
    pub layers: Vec<f64>,
}

impl EpsJump {
    /// Δp between the first and the last layer of clear cells (no gradient at steady
    /// state), the balance for `n_grains` grains at ε = `eps_bed`, the velocities per layer.
    fn measure(
        s: &FixedBedSetup,
        fluid: &dyn FluidBackend,
        n_grains: usize,
        eps_bed: f64,
    ) -> EpsJump {
        let mesh = fluid.mesh();
        let nx = s.cells[0];
        let layer =
            |c: usize| ((mesh.cell_centres[c][0] / s.length * nx as f64) as usize).min(nx - 1);
        let mean_p = |k: usize| {
            let cells: Vec<usize> = (0..mesh.n_cells()).filter(|&c| layer(c) == k).collect();
            cells.iter().map(|&c| fluid.p()[c]).sum::<f64>() / cells.len() as f64
        };
        let dp = mean_p(0) - mean_p(nx - 1);
        let in_bed = |c: usize| {
            let xc = mesh.cell_centres[c][0];
            xc > s.bed.0 && xc < s.bed.1
        };
        let v_bed: f64 = (0..mesh.n_cells())
            .filter(|&c| in_bed(c))
            .map(|c| mesh.cell_volumes[c])
            .sum();
        let us = s.u_in;
        let f_d = crate::coupling::di_felice::force(
            s.fluid.rho,
            s.fluid.mu(),
            s.d_p,
            eps_bed,
            [us / eps_bed, 0.0, 0.0],
            ZERO,
        )[0];
        // ε dp/dx = n_p f_d / V_bed over the bed length (the grains per cell are equal).
        let dp_balance = n_grains as f64 * f_d / (eps_bed * v_bed) * (s.bed.1 - s.bed.0);
        let mut layers = vec![0.0; nx];
        let mut count = vec![0usize; nx];
        let (mut bed_err, mut clear_err) = (0.0f64, 0.0f64);
        for c in 0..mesh.n_cells() {
            let e = if in_bed(c) { eps_bed } else { 1.0 };
            let r = e * fluid.u()[c][0] / us;
            let k = layer(c);
            layers[k] += r;
            count[k] += 1;
            if in_bed(c) {
                bed_err = bed_err.max((r - 1.0).abs());
            } else {
                clear_err = clear_err.max((r - 1.0).abs());
            }
        }
        for (l, n) in layers.iter_mut().zip(&count) {
            *l /= (*n).max(1) as f64;
        }
        EpsJump {
            dp,
            dp_balance,
            bed_velocity_error: bed_err,
            clear_velocity_error: clear_err,
            layers,
        }
    }

    /// The three judged checks, named after `label`.
    pub fn checks(&self, s: &FixedBedSetup, label: &str) -> Vec<Check> {
        let layers: Vec<String> = self.layers.iter().map(|r| format!("{r:.3}")).collect();
        let n_layers = ((s.bed.1 - s.bed.0) / s.length * s.cells[0] as f64).round();
        vec![
            Check::judged(
                format!("{label} Δp / model-A balance (ε steps at both ends)"),
                "balance",
                self.dp,
                self.dp_balance,
                (self.dp / self.dp_balance - 1.0).abs(),
                1e-2,
                format!("{n_layers} bed layers; balance: n_p Di Felice drags at U_s/ε per cell"),
            ),
            Check::judged(
                format!("{label} max |ε U_x/U_s - 1|, bed cells"),
                "balance",
                self.bed_velocity_error,
                0.0,
                self.bed_velocity_error,
                1e-2,
                format!("ε U_x/U_s per layer: {}", layers.join(" ")),
            ),
            Check::judged(
                format!("{label} max |U_x/U_s - 1|, clear cells"),
                "balance",
                self.clear_velocity_error,
                0.0,
                self.clear_velocity_error,
                1e-2,
                "no alternating velocity next to the bed",
            ),
        ]
    }
}

// ------------------------------------------------------------------------------------- (b)

/// Radial flow through a fixed annular bed in the perforated-sample O-grid ring.
#[derive(Clone, Debug)]
pub struct RadialDarcySetup {
    pub diameter: f64,
    pub height: f64,
    pub r_inner: f64,
    pub n_theta: usize,
    pub n_radial: usize,
    pub n_z: usize,
    pub eps: f64,
    /// Interstitial inlet velocity [m/s] (thesis Set I: 1e-5).
    pub u_in: f64,
    pub fluid: FluidProps,
}

impl Default for RadialDarcySetup {
    fn default() -> Self {
        RadialDarcySetup {
            diameter: 15.12e-3,
            height: 6.008e-3,
            r_inner: 0.7e-3,
            n_theta: 48,
            n_radial: 30,
            n_z: 2,
            eps: 0.4,
            u_in: 5e-5,
            fluid: FluidProps::HEAVY_OIL,
        }
    }
}

pub struct RadialDarcyResult {
    pub checks: Vec<Check>,
    /// (radius, numerical p - p_out, analytic p - p_out) per cell of the mid layer.
    pub profile: Vec<(f64, f64, f64)>,
    pub max_rel_error: f64,
    pub d_p: f64,
    pub n_particles: usize,
}

/// (b) Radial Darcy flow. The ring's radial nodes are placed so that every cell volume is an
/// integer multiple m_k of one base volume, and each cell holds m_k equal particles at random
/// points inside it: ε and K_sl are then uniform. Di Felice is linear in velocity only as
/// Re_p → 0, K = 17.28 μ (1-ε) ε^(1-3.7) / d² (its limit; the next term is 0.26 sqrt(Re_p)),
/// so the default runs Set II's heavy oil at 5e-5 m/s (Re_p <= 4e-4). With water at Set I's
/// 1e-5 m/s and d = 0.27 mm, Re_p ~ 1e-2 near the tunnel and K_sl is 1.6 % above K: the
/// profile then departs from the logarithm by ~1.7 % (measured), which is Di Felice, not Darcy. Steady model A then gives
/// ε ∂p/∂r = K U_in R / r, so p - p_out = (K U_in R / ε) ln(r / r_i).
/// Compared against: analytic solution, max |p - p_an| / (p_an(R) - p_out) within 1 %.
pub fn radial_darcy(s: &RadialDarcySetup) -> Result<RadialDarcyResult> {
    let r_out = 0.5 * s.diameter;
    // Geometric target radii, then areas quantised to integer multiples of the first ring.
    let q = (r_out / s.r_inner).powf(1.0 / s.n_radial as f64);
    let a0 = s.r_inner * s.r_inner * (q * q - 1.0);
    let m: Vec<usize> = (0..s.n_radial)
        .map(|k| {
            ((s.r_inner * q.powi(k as i32)).powi(2) * (q * q - 1.0) / a0)
                .round()
                .max(1.0) as usize
        })
        .collect();
    let msum: usize = m.iter().sum();
    let da = (r_out * r_out - s.r_inner * s.r_inner) / msum as f64;
    let mut radii = vec![s.r_inner];
    let mut r2 = s.r_inner * s.r_inner;
    for &mk in &m {
        r2 += mk as f64 * da;
        radii.push(r2.sqrt());
    }
    *radii.last_mut().unwrap() = r_out;
    let ap = AnnulusParams {
        diameter: s.diameter,
        height: s.height,
        r_inner: s.r_inner,
        n_theta: s.n_theta,
        n_radial: s.n_radial,
        n_z: s.n_z,
        radial_grading: 1.0,
        radial_nodes: Some(radii.clone()),
    };
    let mesh = ap.build()?;
    let dth = 2.0 * std::f64::consts::PI / s.n_theta as f64;
    let v0 = 0.5 * dth.sin() * da * s.height / s.n_z as f64;
    let vp = (1.0 - s.eps) * v0;
    let d_p = (6.0 * vp / std::f64::consts::PI).cbrt();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut x = Vec::new();
    for c in 0..mesh.n_cells() {
        let n = (mesh.cell_volumes[c] / v0).round() as usize;
        for _ in 0..n {
            x.push(random_point_in_cell(&mesh, c, &mut rng));
        }
    }
    let v = vec![ZERO; x.len()];
    let r = vec![0.5 * d_p; x.len()];
    let parts = Particles {
        x: &x,
        v: &v,
        r: &r,
    };
    let bcs: Vec<FluidBc> = mesh
        .patches
        .iter()
        .map(|p| match p.name.as_str() {
            "inlet" => FluidBc::radial_inlet(&mesh, "inlet", s.u_in),
            "outlet" => Ok(FluidBc::Outlet(1e6)),
            _ => Ok(FluidBc::Wall),
        })
        .collect::<Result<_>>()?;
    let ctl = PisoControls {
        dt: 1e-2,
        gravity: ZERO,
        n_non_orth: 0,
        ..Default::default()
    };
    let mut fluid = NativeFluid::new(mesh.clone(), s.fluid, bcs, ctl)?;
    let mut coupler = Coupler::new(
        &mesh,
        CouplingParams {
            viscous_force: false,
            ..Default::default()
        },
    );
    run_to_steady(&mut fluid, &mut coupler, parts, s.u_in, 1e-10, 400)?;
    let ex = coupler.exchange(&mesh, parts, FluidState::of(&fluid));
    let eps_mean = ex.fields.eps.iter().sum::<f64>() / mesh.n_cells() as f64;
    let mu = s.fluid.mu();
    let k = 17.28 * mu * (1.0 - s.eps) * s.eps.powf(1.0 - 3.7) / (d_p * d_p);
    let p_out = 1e6;
    let an = |rr: f64| k * s.u_in * r_out / s.eps * (rr / s.r_inner).ln();
    let scale_p = an(r_out);
    let mut profile = Vec::new();
    let mut worst: f64 = 0.0;
    for c in 0..mesh.n_cells() {
        let xc = mesh.cell_centres[c];
        let rr = (xc[0] * xc[0] + xc[1] * xc[1]).sqrt();
        let num = fluid.p()[c] - p_out;
        let a = an(rr);
        worst = worst.max((num - a).abs() / scale_p);
        if xc[1].abs() < 1e-12 + 0.5 * rr * dth && xc[0] > 0.0 && xc[2] < s.height / s.n_z as f64 {
            profile.push((rr, num, a));
        }
    }
    profile.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Report the cell next to the side wall (largest radius).
    let c_in = (0..mesh.n_cells())
        .max_by(|&a, &b| {
            let ra = mesh.cell_centres[a][0].hypot(mesh.cell_centres[a][1]);
            let rb = mesh.cell_centres[b][0].hypot(mesh.cell_centres[b][1]);
            ra.total_cmp(&rb)
        })
        .unwrap_or(0);
    let r_in = mesh.cell_centres[c_in][0].hypot(mesh.cell_centres[c_in][1]);
    let eps_spread = ex
        .fields
        .eps
        .iter()
        .map(|e| (e - s.eps).abs())
        .fold(0.0, f64::max);
    let checks = vec![
        Check::judged(
            "(b) radial Darcy p(r) vs log profile",
            "analytic",
            fluid.p()[c_in] - p_out,
            an(r_in),
            worst,
            0.01,
            format!("max |p-p_an|/Δp_total over {} cells; Δp_total = {:.4e} Pa, {} particles d = {:.3e} m, eps {:.4} (spread {:.1e})", mesh.n_cells(), scale_p, x.len(), d_p, eps_mean, eps_spread),
        ),
        Check::info("(b) radial Darcy mean K_sl / low-Re Di Felice K", "analytic", ex.fields.ksl.iter().sum::<f64>() / mesh.n_cells() as f64, k, "K = 17.28 mu (1-eps) eps^(1-3.7) / d^2"),
        Check::info("(b) radial Darcy inlet flux / (eps U_in A_inlet)", "conservation", -fluid.patch_flux("inlet"), s.eps * s.u_in * mesh.patch_area("inlet"), "boundary flux uses the zero-gradient void fraction"),
    ];
    Ok(RadialDarcyResult {
        checks,
        profile,
        max_rel_error: worst,
        d_p,
        n_particles: x.len(),
    })
}

// ------------------------------------------------------------------------------------- (c)

/// Terminal velocity of one particle settling in a fluid at rest.
#[derive(Clone, Debug)]
pub struct SettlingResult {
    /// From integrating m dv/dt = m g + F_∇p + F_drag (RK4), forces from the coupling exchange.
    pub v_ode: f64,
    /// Root of (ρ_p - ρ_f) V g = 1/8 C_d0(Re) ρ_f π d² v², solved by bisection with C_d0
    /// coded separately from the coupling (ε = 1).
    pub v_root: f64,
    /// Stokes, thesis Eq. 6.4: g d² (ρ_p - ρ_f) / (18 μ).
    pub v_stokes: f64,
    pub re: f64,
}

/// (c) One particle (density ρ_p, diameter d) settling under gravity in `fluid` at rest.
/// The ODE uses the coupling's exchange (Di Felice drag and -V ∇p with the hydrostatic ∇p of a
/// fluid at rest, in a large single cell, ε = 1 - V_p/V_cell ≈ 1).
/// Compared against: an independent implementation (force-balance root).
pub fn settling(fluid: FluidProps, d: f64, rho_p: f64) -> Result<SettlingResult> {
    let g = 9.81;
    let mu = fluid.mu();
    let vol = std::f64::consts::PI * d.powi(3) / 6.0;
    let m = rho_p * vol;
    // Independent terminal velocity: bisection on the force balance.
    let cd = |re: f64| (0.63 + 4.8 / re.sqrt()).powi(2);
    let bal = |v: f64| {
        (rho_p - fluid.rho) * vol * g
            - 0.125 * cd(fluid.rho * d * v / mu) * fluid.rho * std::f64::consts::PI * d * d * v * v
    };
    let (mut lo, mut hi) = (1e-12, 10.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if bal(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let v_root = 0.5 * (lo + hi);
    let v_stokes = g * d * d * (rho_p - fluid.rho) / (18.0 * mu);
    // ODE with the exchange: one big cell, fluid at rest, hydrostatic ∇p = ρ_f g.
    let l = 100.0 * d;
    let mesh = box_mesh([-l, -l, -l], [l, l, l], [1, 1, 1])?;
    let mut coupler = Coupler::new(
        &mesh,
        CouplingParams {
            viscous_force: false,
            ..Default::default()
        },
    );
    let u = vec![ZERO; 1];
    let gp = vec![[0.0, 0.0, -fluid.rho * g]; 1];
    let dt_ = vec![ZERO; 1];
    let fs = FluidState {
        u: &u,
        grad_p: &gp,
        div_tau: &dt_,
        rho: fluid.rho,
        mu,
        mixture: None,
    };
    let x = [ZERO];
    let r = [0.5 * d];
    let mut accel = |vz: f64| -> f64 {
        let v = [[0.0, 0.0, vz]];
        let ex = coupler.exchange(
            &mesh,
            Particles {
                x: &x,
                v: &v,
                r: &r,
            },
            fs,
        );
        (ex.drag[0][2] + ex.pressure[0][2]) / m - g
    };
    // Relaxation time scale from the Stokes-like drag.
    let tau = m / (3.0 * std::f64::consts::PI * mu * d);
    let h = tau / 50.0;
    let mut vz = 0.0;
    for _ in 0..(50 * 60) {
        let k1 = accel(vz);
        let k2 = accel(vz + 0.5 * h * k1);
        let k3 = accel(vz + 0.5 * h * k2);
        let k4 = accel(vz + h * k3);
        vz += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    let v_ode = -vz;
    Ok(SettlingResult {
        v_ode,
        v_root,
        v_stokes,
        re: fluid.rho * d * v_ode / mu,
    })
}

/// (c) for the thesis fluids (water, heavy oil, light oil: Ch. 5.3, Table 6-2) and the
/// smallest, median and largest sand sizes (Table 6-1), ρ_p = 2500 kg/m³ (Table 5-2).
pub fn settling_all() -> Result<Vec<Check>> {
    let mut out = Vec::new();
    for (name, fl) in [
        ("water", FluidProps::WATER),
        ("heavy oil", FluidProps::HEAVY_OIL),
        ("light oil", FluidProps::LIGHT_OIL),
    ] {
        for d in [0.15e-3, 0.227e-3, 0.355e-3] {
            let s = settling(fl, d, 2500.0)?;
            let rel = (s.v_ode - s.v_root).abs() / s.v_root;
            out.push(Check::judged(
                format!(
                    "(c) settling {name} d={:.3}mm: ODE vs force balance",
                    d * 1e3
                ),
                "independent",
                s.v_ode,
                s.v_root,
                rel,
                0.01,
                format!("Re = {:.3e}", s.re),
            ));
            let ratio = s.v_ode / s.v_stokes;
            if s.re < 0.01 {
                out.push(Check::judged(
                    format!("(c) settling {name} d={:.3}mm: vs Stokes Eq 6.4", d * 1e3),
                    "analytic",
                    s.v_ode,
                    s.v_stokes,
                    (ratio - 1.0).abs(),
                    0.05,
                    "low Re: Di Felice -> 24/23.04 x Stokes",
                ));
            } else {
                out.push(Check::info(
                    format!("(c) settling {name} d={:.3}mm: vs Stokes Eq 6.4", d * 1e3),
                    "analytic",
                    s.v_ode,
                    s.v_stokes,
                    format!("Re = {:.2}: Stokes not expected to hold", s.re),
                ));
            }
        }
    }
    Ok(out)
}

// ------------------------------------------------------------------------------------- (d)

/// Three O-grids of the Ch. 6 sample (Table 6-3's cell lengths), Set II heavy oil.
#[derive(Clone, Debug)]
pub struct MeshConvergenceSetup {
    pub diameter: f64,
    pub height: f64,
    pub outlet_radius: f64,
    /// Fine, medium (the reference), coarse nominal cell lengths [m].
    pub dx: [f64; 3],
    pub fluid: FluidProps,
    pub u_in: f64,
    pub eps: f64,
    pub d50: f64,
    pub dt: f64,
    pub end_time: f64,
    /// Height of the sampling line [m] (thesis: 4.8 mm from the bottom).
    pub z_line: f64,
}

impl Default for MeshConvergenceSetup {
    fn default() -> Self {
        MeshConvergenceSetup {
            diameter: 15.12e-3,
            height: 6.008e-3,
            outlet_radius: 0.7e-3,
            dx: [3.29e-4, 3.98e-4, 5.04e-4],
            fluid: FluidProps::HEAVY_OIL,
            u_in: 5e-5,
            eps: 0.45,
            d50: 0.227e-3,
            dt: 1e-6,
            end_time: 3e-4,
            z_line: 4.8e-3,
        }
    }
}

#[derive(Clone, Debug)]
pub struct MeshRun {
    pub dx: f64,
    pub n_cells: usize,
    pub u_mean: f64,
    pub u_max: f64,
    pub courant_mean: f64,
    pub courant_max: f64,
    pub seconds_per_step: f64,
}

pub struct MeshConvergenceResult {
    pub runs: Vec<MeshRun>,
    pub checks: Vec<Check>,
}

/// Run one mesh of the convergence study.
pub fn mesh_run(s: &MeshConvergenceSetup, dx: f64) -> Result<MeshRun> {
    let mesh = OGridParams::with_spacing(s.diameter, s.height, s.outlet_radius, dx).build()?;
    let bcs = crate::fluid::sample_bcs(&mesh, s.u_in, 1e6)?;
    let ctl = PisoControls {
        dt: s.dt,
        ..Default::default()
    };
    let nc = mesh.n_cells();
    // Uniform bed (Di Felice K_sl at zero slip for D50) with the open perforation tunnel r < r_out.
    let vp = std::f64::consts::PI * s.d50.powi(3) / 6.0;
    let ksl = (1.0 - s.eps) / vp
        * crate::coupling::di_felice::beta(s.fluid.rho, s.fluid.mu(), s.d50, s.eps, 0.0);
    let mut cf = CouplingFields::uniform(nc, s.eps, ksl);
    for c in 0..nc {
        let x = mesh.cell_centres[c];
        if (x[0] * x[0] + x[1] * x[1]).sqrt() < s.outlet_radius {
            cf.eps[c] = 1.0;
            cf.ksl[c] = 0.0;
        }
    }
    let mut fluid = NativeFluid::new(mesh, s.fluid, bcs, ctl)?;
    let n_steps = (s.end_time / s.dt).round() as usize;
    let t0 = std::time::Instant::now();
    let mut rep = fluid.last_report();
    for _ in 0..n_steps {
        rep = fluid.step(&cf)?;
    }
    let seconds_per_step = t0.elapsed().as_secs_f64() / n_steps.max(1) as f64;
    // Sampling layer: the cells whose z-range holds z_line.
    let m = fluid.mesh();
    let (mut vs, mut us, mut umax) = (0.0, 0.0, 0.0f64);
    for c in 0..m.n_cells() {
        let (lo, hi) = m.cell_bbox[c];
        if lo[2] <= s.z_line && s.z_line < hi[2] {
            let un = norm(fluid.u()[c]);
            vs += m.cell_volumes[c];
            us += un * m.cell_volumes[c];
            umax = umax.max(un);
        }
    }
    Ok(MeshRun {
        dx,
        n_cells: nc,
        u_mean: us / vs,
        u_max: umax,
        courant_mean: rep.courant_mean,
        courant_max: rep.courant_max,
        seconds_per_step,
    })
}

/// (d) Mesh convergence in the manner of Table 6-3: Eqs. 6.1-6.2 with the medium mesh as the
/// reference. Judged: the fine-medium differences are smaller than the coarse-medium ones
/// (convergence under refinement) and the fine-medium mean-velocity difference is below 5 %.
/// Compared against: the medium mesh (self-convergence).
pub fn mesh_convergence(s: &MeshConvergenceSetup) -> Result<MeshConvergenceResult> {
    let runs: Vec<MeshRun> =
        s.dx.iter()
            .map(|&dx| mesh_run(s, dx))
            .collect::<Result<_>>()?;
    let (fine, med, coarse) = (&runs[0], &runs[1], &runs[2]);
    let d = |a: f64, b: f64| (a - b).abs() / b;
    let (df_mean, dc_mean) = (d(fine.u_mean, med.u_mean), d(coarse.u_mean, med.u_mean));
    let (df_max, dc_max) = (d(fine.u_max, med.u_max), d(coarse.u_max, med.u_max));
    let mut checks = Vec::new();
    for r in &runs {
        checks.push(Check::info(
            format!(
                "(d) mesh dx={:.2e} ({} cells): C mean / max",
                r.dx, r.n_cells
            ),
            "Table 6-3",
            r.courant_mean,
            r.courant_max,
            format!(
                "u_mean {:.4e} u_max {:.4e} m/s, {:.2} ms/step",
                r.u_mean,
                r.u_max,
                1e3 * r.seconds_per_step
            ),
        ));
    }
    checks.push(Check::judged(
        "(d) Δu_mean fine (Eq 6.1) < 5% and < coarse",
        "medium mesh",
        df_mean,
        dc_mean,
        if df_mean < dc_mean {
            df_mean
        } else {
            f64::INFINITY
        },
        0.05,
        format!(
            "fine {:.2}% coarse {:.2}% (thesis 2.29 / 15.33)",
            100.0 * df_mean,
            100.0 * dc_mean
        ),
    ));
    checks.push(Check::judged(
        "(d) Δu_max fine (Eq 6.2) < coarse",
        "medium mesh",
        df_max,
        dc_max,
        if df_max < dc_max { 0.0 } else { f64::INFINITY },
        0.0,
        format!(
            "fine {:.2}% coarse {:.2}% (thesis 4.72 / 81.1)",
            100.0 * df_max,
            100.0 * dc_max
        ),
    ));
    Ok(MeshConvergenceResult { runs, checks })
}
