//! Two-phase (VOF) validation, native part (`grit validate vof` without the `openfoam`
//! feature; with it, `crate::validate::openfoam` adds the comparisons with the OpenFOAM
//! plugin and Debian's interFoam).
//!
//! (c) Each phase's volume Σ ε α V changes per step exactly by what its boundary fluxes carry
//!     (relative residual ≤ 1e-6 of the phase's volume, floor 1e-3 of the fluid volume), and
//!     0 ≤ α ≤ 1 (to 1e-9), on the dam break and on the water flood of a fixed porous bed.
//!     A bed whose void fraction changes in time is reported (info): there α stays bounded
//!     and the phase volumes drift by the flux's continuity defect, which this scheme trades
//!     for boundedness.
//! (f) The fixed bed of `grit validate fluid` one cell across, water in the VOF: the pressure
//!     drop within 1 % of the model-A balance and every cell at the superficial velocity
//!     (the void-fraction steps at the bed's ends, `crate::fluid::eps_step`).
use super::fluid::{eps_steps, fixed_bed_fluid, FixedBedSetup};
use super::{Check, Report};
use crate::error::Result;
use crate::fluid::vof::NativeVof;
use crate::fluid::vof_cases::{dam_break, porous_flood, static_drop, PorousFlood};
use crate::fluid::vof_setup::VofBackend;
use crate::fluid::{CouplingFields, FluidBackend};
use crate::vec3::norm;
use std::time::Instant;

/// Problem sizes: full (`grit validate vof`) or reduced (CI, a few minutes on 2 cores).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VofValidationSize {
    /// Dam break: n × n cells, steps of 1 ms.
    pub dam_n: usize,
    pub dam_steps: usize,
    /// Porous flood: cells and steps.
    pub flood_cells: [usize; 3],
    pub flood_steps: usize,
}

impl VofValidationSize {
    /// The dam break at the tutorial's resolution (46 × 46 ≈ its 2268 cells) to t = 0.2 s.
    pub const FULL: VofValidationSize = VofValidationSize {
        dam_n: 46,
        dam_steps: 200,
        flood_cells: [40, 8, 8],
        flood_steps: 250,
    };
    pub const REDUCED: VofValidationSize = VofValidationSize {
        dam_n: 24,
        dam_steps: 100,
        flood_cells: [20, 5, 5],
        flood_steps: 100,
    };
}

/// Worst per-step conservation residuals and α bounds over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ConservationStats {
    /// max over steps |ΔV₁ + Δt Σ_b αφ_b| / max(V₁, 1e-3 V_fluid).
    pub phase1: f64,
    /// The same for phase 2 with the flux φ_α - αφ.
    pub phase2: f64,
    pub alpha_min: f64,
    pub alpha_max: f64,
    pub steps: usize,
    /// Wall time per step [s].
    pub wall_per_step: f64,
}

fn volumes_with(m: &crate::mesh::PolyMesh, eps: &[f64], alpha: Option<&[f64]>) -> [f64; 2] {
    let mut v = [0.0; 2];
    for c in 0..m.n_cells() {
        let a = alpha.map(|a| a[c]).unwrap_or(1.0);
        v[0] += eps[c] * a * m.cell_volumes[c];
        v[1] += eps[c] * (1.0 - a) * m.cell_volumes[c];
    }
    v
}

/// Step `f` `n` times with `coupling(step)` and track the phase balances.
pub fn run_tracked(
    f: &mut dyn VofBackend,
    n: usize,
    mut coupling: impl FnMut(usize) -> CouplingFields,
) -> Result<ConservationStats> {
    let mut st = ConservationStats {
        alpha_min: f64::INFINITY,
        alpha_max: f64::NEG_INFINITY,
        ..Default::default()
    };
    let mut wall = 0.0;
    for k in 0..n {
        let c = coupling(k);
        // Before the first step the backends start from the first void fraction at both
        // time levels: measure the initial volumes with it.
        let v0 = if k == 0 {
            volumes_with(f.mesh(), &c.eps, f.alpha())
        } else {
            f.phase_volumes()
        };
        let t0 = Instant::now();
        f.step(&c)?;
        wall += t0.elapsed().as_secs_f64();
        let v1 = f.phase_volumes();
        let dt = f.dt();
        let m = f.mesh();
        let nif = m.n_internal_faces();
        let (mut b1, mut b2) = (0.0, 0.0);
        if let (Some(ap), Some(pa)) = (f.alpha_phi(), f.alpha_step_phi()) {
            for fc in nif..m.n_faces() {
                b1 += ap[fc];
                b2 += pa[fc] - ap[fc];
            }
        }
        let vf = v1[0] + v1[1];
        let r1 = (v1[0] - v0[0] + dt * b1).abs() / v1[0].max(1e-3 * vf);
        let r2 = (v1[1] - v0[1] + dt * b2).abs() / v1[1].max(1e-3 * vf);
        st.phase1 = st.phase1.max(r1);
        st.phase2 = st.phase2.max(r2);
        if let Some(a) = f.alpha() {
            for &x in a {
                st.alpha_min = st.alpha_min.min(x);
                st.alpha_max = st.alpha_max.max(x);
            }
        }
        st.steps += 1;
    }
    st.wall_per_step = wall / n.max(1) as f64;
    Ok(st)
}

/// Rows for one run's conservation statistics.
pub fn conservation_checks(label: &str, s: &ConservationStats) -> Vec<Check> {
    vec![
        Check::judged(
            format!("{label}: phase-1 volume balance / step"),
            "conservation",
            s.phase1,
            0.0,
            s.phase1,
            1e-6,
            format!("max over {} steps, relative", s.steps),
        ),
        Check::judged(
            format!("{label}: phase-2 volume balance / step"),
            "conservation",
            s.phase2,
            0.0,
            s.phase2,
            1e-6,
            "relative",
        ),
        Check::judged(
            format!("{label}: min alpha"),
            "bound 0",
            s.alpha_min,
            0.0,
            (-s.alpha_min).max(0.0),
            1e-9,
            "MULES lower bound",
        ),
        Check::judged(
            format!("{label}: max alpha"),
            "bound 1",
            s.alpha_max,
            1.0,
            (s.alpha_max - 1.0).max(0.0),
            1e-9,
            "MULES upper bound",
        ),
    ]
}

/// The flood of [`PorousFlood`] with `cells`, its bed's void fraction optionally oscillating
/// in time (amplitude `eps_amp`, period 50 steps).
pub fn flood_coupling(base: &CouplingFields, eps_amp: f64, step: usize) -> CouplingFields {
    let mut c = base.clone();
    if eps_amp != 0.0 {
        let s = (2.0 * std::f64::consts::PI * (step + 1) as f64 / 50.0).sin();
        for e in c.eps.iter_mut() {
            if *e < 1.0 {
                *e += eps_amp * s;
            }
        }
    }
    c
}

/// `setup` with ∂ε/∂t from the void fractions of two exchanges
/// ([`crate::fluid::VoidFractionRate::Positions`]), for a bed whose ε changes with no grain
/// velocities given.
pub fn positions_rate(
    setup: &crate::fluid::vof_setup::FluidSetup,
) -> crate::fluid::vof_setup::FluidSetup {
    let mut s = setup.clone();
    s.ctl.void_fraction_rate = crate::fluid::VoidFractionRate::Positions;
    s
}

/// The native-only checks (c).
/// Pressure jump and largest (spurious) speed of [`static_drop`] after `steps` steps: the
/// mean p_rgh of the cells with α₁ > 0.99 less that of the cells with α₁ < 0.01.
pub fn static_drop_jump(n: usize, sigma: f64, steps: usize) -> Result<(f64, f64)> {
    let setup = static_drop(n, 0.25, sigma, 1e-5)?;
    let nc = setup.mesh.n_cells();
    let mut f = NativeVof::new(&setup)?;
    run_tracked(&mut f, steps, |_| CouplingFields::clear(nc))?;
    let a = f.alpha().expect("two phases");
    let mean = |keep: &dyn Fn(f64) -> bool| {
        let v: Vec<f64> = (0..nc).filter(|&c| keep(a[c])).map(|c| f.p()[c]).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let jump = mean(&|x| x > 0.99) - mean(&|x| x < 0.01);
    let u_max = f.u().iter().map(|u| norm(*u)).fold(0.0, f64::max);
    Ok((jump, u_max))
}

/// (g) Laplace's law for a 2-D drop (R = 1 mm in a 4 mm box, water in light oil,
/// σ = 0.03 N/m, 20 steps of 10 µs): the pressure jump against σ / R at 10 and 20 cells per R.
pub fn laplace_checks() -> Result<Vec<Check>> {
    let sigma = 0.03;
    let exact = sigma / 1e-3;
    let mut v = Vec::new();
    for n in [40, 80] {
        let (jump, u_max) = static_drop_jump(n, sigma, 20)?;
        v.push(Check::judged(
            format!("(g) static drop, {n} x {n} cells: pressure jump"),
            "Laplace, sigma / R",
            jump,
            exact,
            (jump - exact).abs() / exact,
            LAPLACE_TOL,
            format!("largest spurious speed {u_max:.2e} m/s"),
        ));
    }
    Ok(v)
}

/// Relative error of the CSF pressure jump allowed at 10 cells per drop radius and above, on
/// an interface two cells wide.
const LAPLACE_TOL: f64 = 0.03;

pub fn run_native(size: VofValidationSize) -> Result<Report> {
    let mut r = Report::new("grit validate vof: two-phase VOF, phase conservation and boundedness");
    let setup = dam_break(size.dam_n, 1e-3)?;
    let n = setup.mesh.n_cells();
    let mut f = NativeVof::new(&setup)?;
    let st = run_tracked(&mut f, size.dam_steps, |_| CouplingFields::clear(n))?;
    r.extend(conservation_checks("native dam break", &st));
    r.checks.push(Check::info(
        "native dam break: ms / step",
        "timing",
        st.wall_per_step * 1e3,
        f64::NAN,
        format!("{n} cells"),
    ));
    let pf = PorousFlood {
        cells: size.flood_cells,
        ..Default::default()
    };
    let (setup, cf) = porous_flood(&pf)?;
    let mut f = NativeVof::new(&setup)?;
    let st = run_tracked(&mut f, size.flood_steps, |_| cf.clone())?;
    r.extend(conservation_checks("native porous flood (W-HO)", &st));
    r.checks.push(Check::info(
        "native porous flood: ms / step",
        "timing",
        st.wall_per_step * 1e3,
        f64::NAN,
        format!("{} cells", setup.mesh.n_cells()),
    ));
    // The bed's void fraction oscillating in time (as moving particles make it), with no
    // grain velocities given: ∂ε/∂t from the exchanges (the solid flux would see none).
    let setup = positions_rate(&setup);
    let mut f = NativeVof::new(&setup)?;
    let st = run_tracked(&mut f, size.flood_steps, |k| flood_coupling(&cf, 0.02, k))?;
    r.extend(conservation_checks(
        "native flood, bed eps(t) = 0.42 +- 0.02",
        &st,
    ));
    // The same without correctPhi: alpha stays bounded, the phases drift (info).
    let mut s2 = setup.clone();
    if let crate::fluid::vof_setup::Phases::Two(t) = &mut s2.phases {
        t.correct_phi = false;
    }
    let mut f = NativeVof::new(&s2)?;
    let st = run_tracked(&mut f, size.flood_steps, |k| flood_coupling(&cf, 0.02, k))?;
    r.checks.push(Check::info(
        "native flood, eps(t), no correctPhi: phase-1 balance",
        "conservation",
        st.phase1,
        f64::NAN,
        "the continuity defect goes into the alpha source Sp",
    ));
    r.checks.push(Check::info(
        "native flood, eps(t), no correctPhi: phase-2 balance",
        "conservation",
        st.phase2,
        f64::NAN,
        "",
    ));
    r.checks.push(Check::judged(
        "native flood, eps(t), no correctPhi: alpha bounds",
        "bounds [0,1]",
        st.alpha_max,
        1.0,
        (st.alpha_max - 1.0).max(0.0).max(-st.alpha_min),
        1e-9,
        format!("min {:.3e}", st.alpha_min),
    ));
    // (f) The fixed bed's void-fraction steps in the VOF (water everywhere): the model-A
    // balance and the superficial velocity in every cell (fluid::eps_step).
    let s = FixedBedSetup {
        cells: [24, 1, 1],
        ..Default::default()
    };
    let mut f = NativeVof::new(&fixed_bed_fluid(&s, true)?)?;
    r.extend(eps_steps(&s, &mut f)?.checks(&s, "(f) 1-D fixed bed, native VOF:"));
    r.extend(laplace_checks()?);
    Ok(r)
}
