//! `grit validate coupled`: the four backend pairs (native or LIGGGHTS DEM, native or
//! OpenFOAM fluid), and LIGGGHTS on two MPI ranks with OpenFOAM, through one produce window
//! from the same perforated sample: the cross-check the native kernel exists for.
//!
//! The start. A reduced cases/mini/water.toml (every class count times `scale`, the cylinder
//! and the fill height times scale^(1/3), the CFD core cells and the hole kept at their size)
//! runs settle, consolidate, cement and perforate on the native kernel. Its particles (ids,
//! positions, radii; velocities and spins set to zero) and its top wall start every pair. Both
//! DEMs form their contacts afresh: one step makes every touching pair an original-JKR
//! contact, cementation makes them bonds, and the pairs that were Hertz in the prepared sample
//! (bonds the perforation broke) are set to Hertz again (`DemBackend::set_pair_states`); the
//! bonds the prepared sample held in tension beyond contact (overlap < 0) start as open
//! pairs, and tangential springs start at zero. The produce stage then runs as `grit run` runs
//! it (`Production`: the servo top wall, the outlet opened, model A every N steps).
//!
//! (a) Short window, the first `short` coupling steps: at each, before the DEM steps that
//!     follow it, every particle's position, the drag and the pressure-gradient force on it,
//!     and the fluid's U and p, against native + native. Judged: max over the steps and the
//!     particles or cells of |difference| / scale, the scales being the sample's mean grain
//!     radius (positions), max |F| of native + native at that step (forces), max |U| and
//!     max |p - p_outlet| (fluid). Tolerance 1e-6: the pairs solve the same equations, so only
//!     round-off (different summation orders) and its growth separate them.
//! (b) Long window (`--sample full`), the whole produce window: the produced mass, and per
//!     ring the porosity and N_b at the end, against native + native from seed A; the yardstick
//!     is the spread of native + native from seeds A, B, C (each prepared from its own seed),
//!     as in `grit validate liggghts` (b): RMS over rings (or the sample value) of the pairwise
//!     seed differences s, combined in quadrature with the step of one grain or one contact,
//!     tolerance 3 s.
//!
//! From a prepared sample (`--from DIR --case CASE`): the start is the perforated sample a
//! finished native run kept (a full-scale thesis sample, `grit run
//! cases/thesis/ch5-perforation.toml`), CASE's produce stage the window (`--window` seconds,
//! at least the short window), one seed. (a) as above; (b) at the window's end, with the
//! control's difference from native + native as the yardstick instead of the seeds' spread.
use crate::case::{Case, CouplingInterval, DemEngine, FluidEngine, Stage};
use crate::dem::contact::ContactState;
use crate::dem::particles::ParticleSet;
use crate::dem::{DemBackend, NativeDem, NativeStage, Vec3};
use crate::error::{GritError, Result};
use crate::post::{ring_stats, RingGeometry, RingRow};
use crate::run::production::Production;
use crate::run::RunOptions;
use crate::validate::Report;
use rustc_hash::FxHashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Tolerance of the short-window differences, relative to their scale.
pub const SHORT_TOL: f64 = 1e-6;
/// Tolerance of the long-window statistics, in units of the native seed spread.
pub const SPREAD_FACTOR: f64 = 3.0;
/// The control's start moves every particle by this many mean radii (a few units in the
/// last place of the positions).
pub const CONTROL_EPS: f64 = 1e-14;
/// The coupling interval of every run: N = 10 (the thesis's Set II; Set I's 100 in the case
/// file), so that the short window is over before a difference of round-off has grown past
/// 1e-6, and samples it ten times.
pub const INTERVAL: u64 = 10;
/// Native seeds of the long window; every pair runs from the first.
pub const SEEDS: [u64; 3] = [1, 2, 3];

/// Sizes of the check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Size {
    /// About 1100 grains, the short window only (CI).
    Ci,
    /// About 2200 grains, the short window in a produce window of 0.3 ms (3000 coupling
    /// steps), three native seeds.
    Full,
}

impl Size {
    /// Fraction of cases/mini/water.toml's particle counts.
    pub fn scale(self) -> f64 {
        match self {
            Size::Ci => 0.125,
            Size::Full => 0.25,
        }
    }
    /// Coupling steps of the short window.
    pub fn short(self) -> u64 {
        10
    }
    /// The produce window at coupling interval `interval`.
    pub fn window(self, interval: u64) -> Window {
        Window {
            short: self.short(),
            steps: match self {
                Size::Ci => self.short() * interval,
                Size::Full => 30_000,
            },
        }
    }
    fn seeds(self) -> &'static [u64] {
        match self {
            Size::Ci => &SEEDS[..1],
            Size::Full => &SEEDS,
        }
    }
}

/// A pair's produce window: the coupling steps of (a) and the DEM steps in all.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    pub short: u64,
    pub steps: u64,
}

/// One backend pair: the DEM (on `ranks` MPI ranks for LIGGGHTS) and the fluid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair {
    pub dem: DemEngine,
    pub ranks: usize,
    pub fluid: FluidEngine,
}

const fn pair(dem: DemEngine, ranks: usize, fluid: FluidEngine) -> Pair {
    Pair { dem, ranks, fluid }
}

/// The backend pairs, native + native first (the reference of the short window); the last
/// runs LIGGGHTS on two MPI ranks (its domain split at x = 0, y = 0 through the hole).
pub const PAIRS: [Pair; 5] = [
    pair(DemEngine::Native, 1, FluidEngine::Native),
    pair(DemEngine::Native, 1, FluidEngine::Openfoam),
    pair(DemEngine::Liggghts, 1, FluidEngine::Native),
    pair(DemEngine::Liggghts, 1, FluidEngine::Openfoam),
    pair(DemEngine::Liggghts, 2, FluidEngine::Openfoam),
];

fn pair_name(p: Pair) -> String {
    if p.ranks > 1 {
        format!("{}x{}+{}", p.dem, p.ranks, p.fluid)
    } else {
        format!("{}+{}", p.dem, p.fluid)
    }
}

/// The reduced mini water case of `seed`, every stage on the native kernel; its produce
/// stage `steps` DEM steps long.
pub fn sample_case(size: Size, seed: u64) -> Case {
    let scale = size.scale();
    let mut c = Case::embedded_default();
    c.case.name = format!("coupled-sample-{scale}-seed{seed}");
    c.case.seed = seed;
    let l = c.scaled(scale);
    if let Some(f) = &mut c.fluid {
        f.coupling_interval = CouplingInterval::Fixed(INTERVAL);
        // the core cells (and so the meshed outlet) at their size in the smaller sample
        let m = &mut f.mesh;
        m.core_fraction = m.core_fraction.map(|x| x / l);
        m.transition_fraction = m.transition_fraction.map(|x| x / l);
        m.n_outer = m.n_outer.map(|n| ((n as f64 * l).round() as usize).max(1));
    }
    c
}

/// The prepared sample every pair of one seed starts from.
pub struct Start {
    pub seed: u64,
    /// The native kernel after perforation.
    pub prepared: NativeDem,
    /// Its particles at rest.
    pub particles: ParticleSet,
    pub top_z: f64,
    /// Radius of the top wall's hole [m].
    pub hole_radius: f64,
    /// The pairs in contact that were Hertz (broken bonds), to be set Hertz again.
    pub hertz: Vec<(u64, u64, ContactState)>,
    pub wall_s: f64,
}

/// Run the stages before the produce stage on the native kernel (outputs in `dir`).
pub fn prepare(case: &Case, dir: &Path) -> Result<Start> {
    let t0 = Instant::now();
    let opts = RunOptions {
        out: dir.to_path_buf(),
        threads: 1,
        progress: false,
        quiet: true,
    };
    let prepared = crate::run::production::prepare(case, "grit validate coupled", &opts)?.dem;
    let mut start = Start::of(case.case.seed, prepared)?;
    start.wall_s = t0.elapsed().as_secs_f64();
    Ok(start)
}

impl Start {
    /// The start from a native kernel after perforation.
    pub fn of(seed: u64, prepared: NativeDem) -> Result<Start> {
        let mut particles = prepared.particles.clone();
        for v in particles.v.iter_mut().chain(particles.omega.iter_mut()) {
            *v = [0.0; 3];
        }
        for f in particles.f_ext.iter_mut() {
            *f = [0.0; 3];
        }
        let (top_z, hole_radius) = prepared
            .walls
            .top
            .as_ref()
            .map(|t| (t.z, t.hole_radius))
            .ok_or_else(|| GritError::invalid("container", "no top wall", "needs a top wall"))?;
        let p = &prepared.particles;
        let mut hertz = Vec::new();
        for k in 0..prepared.pairs.len() {
            let (i, j) = (prepared.pairs.i[k] as usize, prepared.pairs.j[k] as usize);
            let d = [
                p.x[j][0] - p.x[i][0],
                p.x[j][1] - p.x[i][1],
                p.x[j][2] - p.x[i][2],
            ];
            let overlap = p.r[i] + p.r[j] - (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if prepared.pairs.hist[k].state == ContactState::Hertz && overlap > 0.0 {
                hertz.push((p.id[i], p.id[j], ContactState::Hertz));
            }
        }
        Ok(Start {
            seed,
            prepared,
            particles,
            top_z,
            hole_radius,
            hertz,
            wall_s: 0.0,
        })
    }

    /// The same start with every particle moved by `eps` mean radii along a fixed
    /// pseudo-random direction per id: the control of how fast the sample itself amplifies
    /// a difference that small.
    pub fn perturbed(&self, eps: f64) -> Start {
        let p = &self.particles;
        let r_mean = p.r.iter().sum::<f64>() / p.len().max(1) as f64;
        let mut particles = p.clone();
        for (x, &id) in particles.x.iter_mut().zip(&p.id) {
            // splitmix64 of the id: three signs
            let mut z = id.wrapping_add(0x9e37_79b9_7f4a_7c15);
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            for (k, c) in x.iter_mut().enumerate() {
                let sign = if (z >> k) & 1 == 0 { 1.0 } else { -1.0 };
                *c += sign * eps * r_mean;
            }
        }
        Start {
            seed: self.seed,
            prepared: self.prepared.clone(),
            particles,
            top_z: self.top_z,
            hole_radius: self.hole_radius,
            hertz: self.hertz.clone(),
            wall_s: 0.0,
        }
    }
}

/// The native kernel on the start's particles with no contact history and no cementation.
fn native_start(s: &Start) -> Result<NativeDem> {
    let p = &s.prepared;
    let (mut law, mut wall_law) = (p.law, p.wall_law);
    law.cemented = false;
    wall_law.cemented = false;
    let mut walls = p.walls.clone();
    if let Some(t) = &mut walls.top {
        t.v = 0.0;
        t.z = s.top_z;
    }
    let mut dem = NativeDem::new(
        s.particles.clone(),
        law,
        wall_law,
        walls,
        p.gravity,
        p.dt,
        p.pairs.skin,
    );
    dem.advance(0)?;
    Ok(dem)
}

pub fn dem_backend(
    engine: DemEngine,
    case: &Case,
    s: &Start,
    dir: &Path,
) -> Result<Box<dyn DemBackend>> {
    match engine {
        DemEngine::Native => Ok(Box::new(NativeStage::new(native_start(s)?))),
        DemEngine::Liggghts => liggghts_backend(case, s, dir),
    }
}

#[cfg(feature = "liggghts")]
fn liggghts_backend(case: &Case, s: &Start, dir: &Path) -> Result<Box<dyn DemBackend>> {
    let dir = std::path::absolute(dir)
        .map_err(|e| GritError::io(format!("When resolving {}", dir.display()), e))?;
    Ok(Box::new(crate::liggghts::LiggghtsStage::start_from(
        case,
        &dir,
        s.particles.clone(),
        Some(s.top_z),
    )?))
}

#[cfg(not(feature = "liggghts"))]
fn liggghts_backend(_: &Case, _: &Start, _: &Path) -> Result<Box<dyn DemBackend>> {
    Err(GritError::Backend {
        backend: "liggghts".into(),
        message: "grit validate coupled runs LIGGGHTS: build with `cargo build --release --features liggghts,openfoam`".into(),
    })
}

/// The DEM `engine` on `start` as every pair starts its produce window (at the step `dt`
/// where given): the top wall with the hole the perforation left (grains sit in it), then
/// contacts afresh: original JKR after one step, bonds after cementation, Hertz where the
/// prepared sample had broken bonds. Returns it and the number of pairs set Hertz.
pub fn started(
    engine: DemEngine,
    case: &Case,
    start: &Start,
    dt: Option<f64>,
    dir: &Path,
) -> Result<(Box<dyn DemBackend>, usize)> {
    let mut dem = dem_backend(engine, case, start, dir)?;
    if let Some(dt) = dt {
        dem.set_dt(dt)?;
    }
    dem.open_outlet(start.hole_radius)?;
    dem.run(1)?;
    dem.cement()?;
    let hertz_set = dem.set_pair_states(&start.hertz)?;
    Ok((dem, hertz_set))
}

/// One coupling step of the short window as a pair saw it.
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    pub dem_step: u64,
    /// By particle id.
    pub x: FxHashMap<u64, Vec3>,
    pub drag: FxHashMap<u64, Vec3>,
    pub pressure: FxHashMap<u64, Vec3>,
    pub u: Vec<Vec3>,
    pub p: Vec<f64>,
    pub top_z: f64,
}

/// One pair's run.
pub struct PairRun {
    pub pair: Pair,
    pub seed: u64,
    /// The perturbed start of [`Start::perturbed`] (native + native).
    pub control: bool,
    /// Pairs set back to Hertz at the start.
    pub hertz_set: usize,
    pub bonds_start: usize,
    pub short: Vec<Snapshot>,
    pub produced_mass: f64,
    pub produced: usize,
    pub rings: Vec<RingRow>,
    pub steps: u64,
    pub wall_s: f64,
}

/// The short window's particles, one row per coupling step and particle id.
fn write_short(path: &Path, short: &[Snapshot]) -> Result<()> {
    use std::fmt::Write as _;
    let mut t =
        String::from("dem_step,id,x,y,z,drag_x,drag_y,drag_z,pressure_x,pressure_y,pressure_z\n");
    for s in short {
        let mut ids: Vec<u64> = s.x.keys().copied().collect();
        ids.sort_unstable();
        for id in ids {
            let (x, d, p) = (s.x[&id], s.drag[&id], s.pressure[&id]);
            let _ = writeln!(
                t,
                "{},{id},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e}",
                s.dem_step, x[0], x[1], x[2], d[0], d[1], d[2], p[0], p[1], p[2]
            );
        }
    }
    std::fs::write(path, t)
        .map_err(|e| GritError::io(format!("When writing {}", path.display()), e))
}

impl PairRun {
    /// The pair's name, or the control's.
    pub fn label(&self) -> String {
        if self.control {
            format!("control ({CONTROL_EPS:.0e} r)")
        } else {
            pair_name(self.pair)
        }
    }
}

/// The produce stage of `case`, cut to `window`, on `pair` from `start`.
pub fn run_pair(
    case: &Case,
    pair: Pair,
    start: &Start,
    window: Window,
    dir: &Path,
) -> Result<PairRun> {
    let t0 = Instant::now();
    let mut case = case.clone();
    case.backend.dem = pair.dem;
    case.backend.fluid = pair.fluid;
    case.backend.dem_ranks = pair.ranks;
    let stage = case
        .stages
        .iter()
        .find_map(|s| match s {
            Stage::Produce(p) => Some(p.clone()),
            _ => None,
        })
        .ok_or_else(|| GritError::invalid("stages", "no produce", "needs a produce stage"))?;
    let fc = case.fluid.clone().expect("a produce stage has [fluid]");
    std::fs::create_dir_all(dir)
        .map_err(|e| GritError::io(format!("When creating {}", dir.display()), e))?;
    let (mut dem, hertz_set) = started(pair.dem, &case, start, stage.dem_dt, dir)?;
    let bonds_start = dem.counts()?.n_b.iter().map(|&n| n as usize).sum::<usize>() / 2;
    let (mut prod, _) = Production::new(&case, &fc, &stage, dem.as_mut())?;
    let p_out = fc.outlet_pressure;
    let (short_n, steps) = (window.short, window.steps);
    let mut short = Vec::new();
    prod.run(dem.as_mut(), steps, |_, ev, prod, dem| {
        if ev.sample.is_some() && (short.len() as u64) < short_n {
            let ids = dem.ids();
            let by_id = |v: &[Vec3]| ids.iter().copied().zip(v.iter().copied()).collect();
            short.push(Snapshot {
                dem_step: dem.step(),
                x: by_id(dem.positions()),
                drag: by_id(&prod.last_drag),
                pressure: by_id(&prod.last_pressure),
                u: prod.fluid.u().to_vec(),
                p: prod.fluid.p().iter().map(|p| p - p_out).collect(),
                top_z: dem.top_z().unwrap_or(0.0),
            });
        }
    })?;
    write_short(&dir.join("short.csv"), &short)?;
    let sand = prod.sand_row(dem.as_ref());
    let (_, sample) = crate::setup::walls_from_case(&case);
    let geo = RingGeometry {
        width: crate::post::ring_width(&case, sample.radius),
        radius: sample.radius,
        z_bottom: sample.z_bottom,
        z_top: dem.top_z().unwrap_or(f64::INFINITY),
    };
    let counts = dem.counts()?;
    let rings = ring_stats(&geo, dem.positions(), dem.radii(), &counts);
    Ok(PairRun {
        pair,
        seed: start.seed,
        control: false,
        hertz_set,
        bonds_start,
        short,
        produced_mass: sand.produced_mass,
        produced: sand.produced,
        rings,
        steps,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// Every run of the check: the starts of the seeds, each pair from seed A, native + native
/// from the other seeds (long window only). Runs in `dir`.
pub fn run_all(size: Size, dir: &Path) -> Result<(Vec<Start>, Vec<PairRun>)> {
    let mut starts = Vec::new();
    let mut runs = Vec::new();
    for &seed in size.seeds() {
        let case = sample_case(size, seed);
        let start = prepare(&case, &dir.join(format!("prepare-seed{seed}")))?;
        let window = size.window(INTERVAL);
        if seed == SEEDS[0] {
            runs.extend(every_pair(&case, &start, window, dir)?);
        } else {
            let d = dir.join(format!("seed{seed}-{}", pair_name(PAIRS[0])));
            runs.push(run_pair(&case, PAIRS[0], &start, window, &d)?);
        }
        starts.push(start);
    }
    Ok((starts, runs))
}

/// Every pair from `start`, then the control (native + native from the perturbed start).
fn every_pair(case: &Case, start: &Start, window: Window, dir: &Path) -> Result<Vec<PairRun>> {
    let seed = start.seed;
    let mut runs = Vec::new();
    for &pair in &PAIRS {
        let d = dir.join(format!("seed{seed}-{}", pair_name(pair)));
        runs.push(run_pair(case, pair, start, window, &d)?);
    }
    let d = dir.join(format!("seed{seed}-control"));
    let mut c = run_pair(case, PAIRS[0], &start.perturbed(CONTROL_EPS), window, &d)?;
    c.control = true;
    runs.push(c);
    Ok(runs)
}

/// The check from the perforated sample that a finished native run of another case kept
/// (`grit validate coupled --from DIR --case CASE`: a full-scale thesis sample): `case` must
/// go on from that run's stages ([`Case::continues`]) with its produce stage next. Every
/// pair and the control run the produce stage at N = [`INTERVAL`] for `duration` seconds
/// (at least the short window). Runs in `dir`.
pub fn run_from_sample(
    case: &Case,
    origin: &str,
    from: &Path,
    duration: Option<f64>,
    dir: &Path,
) -> Result<(Start, Vec<PairRun>)> {
    use crate::run::driver::{prepared_sample, refuse_sample};
    let (c, prepared) = prepared_sample(case, origin, from)?;
    let stage = &case.stages[prepared.stages.len()];
    let Stage::Produce(p) = stage else {
        return Err(refuse_sample(
            origin,
            from,
            &format!(
                "the stage after the prepared ones is '{}'; grit validate coupled runs a produce stage there",
                stage.name()
            ),
        ));
    };
    let mut case = case.clone();
    if let Some(f) = &mut case.fluid {
        f.coupling_interval = CouplingInterval::Fixed(INTERVAL);
    }
    let dt = p.dem_dt.unwrap_or(case.time_step()?.dt);
    let short = Size::Ci.short();
    let steps = duration.map_or(0, |d| (d / dt).round() as u64);
    let window = Window {
        short,
        steps: steps.max(short * INTERVAL),
    };
    let dem = crate::dem::NativeStage::from_state(&c.backend)?.dem;
    let start = Start::of(case.case.seed, dem)?;
    let runs = every_pair(&case, &start, window, dir)?;
    Ok((start, runs))
}

fn max_diff3(a: &FxHashMap<u64, Vec3>, b: &FxHashMap<u64, Vec3>) -> f64 {
    let mut m = 0.0f64;
    for (id, x) in a {
        match b.get(id) {
            Some(y) => {
                for k in 0..3 {
                    m = m.max((x[k] - y[k]).abs());
                }
            }
            None => return f64::INFINITY,
        }
    }
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    m
}

fn max_norm3<'a>(v: impl Iterator<Item = &'a Vec3>) -> f64 {
    v.map(|x| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt())
        .fold(0.0, f64::max)
}

/// The short-window differences of `run` against `reference`, per coupling step: positions,
/// drag, pressure force, U, p, top wall (each over its scale).
pub fn short_differences(reference: &PairRun, run: &PairRun, r_mean: f64) -> Vec<[f64; 6]> {
    reference
        .short
        .iter()
        .zip(&run.short)
        .map(|(a, b)| {
            let vec_diff = |x: &[Vec3], y: &[Vec3]| {
                if x.len() != y.len() {
                    return f64::INFINITY;
                }
                x.iter()
                    .zip(y)
                    .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).abs()).fold(0.0, f64::max))
                    .fold(0.0, f64::max)
            };
            let p_diff = if a.p.len() == b.p.len() {
                a.p.iter()
                    .zip(&b.p)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
            } else {
                f64::INFINITY
            };
            let scale = |s: f64| if s > 0.0 { s } else { 1.0 };
            [
                max_diff3(&a.x, &b.x) / r_mean,
                max_diff3(&a.drag, &b.drag) / scale(max_norm3(a.drag.values())),
                max_diff3(&a.pressure, &b.pressure) / scale(max_norm3(a.pressure.values())),
                vec_diff(&a.u, &b.u) / scale(max_norm3(a.u.iter())),
                p_diff / scale(a.p.iter().map(|p| p.abs()).fold(0.0, f64::max)),
                (a.top_z - b.top_z).abs() / r_mean,
            ]
        })
        .collect()
}

const SHORT_NAMES: [&str; 6] = [
    "positions / mean radius",
    "drag / max |drag|",
    "pressure force / max |F_p|",
    "fluid U / max |U|",
    "fluid p - p_out / max",
    "top wall z / mean radius",
];

/// The table and checks of (a).
pub fn short_report(runs: &[PairRun], start: &Start) -> (Report, String) {
    let mut r = Report::new(
        "grit validate coupled (a): short window, every backend pair against native+native, tolerance 1e-6 of scale",
    );
    let p = &start.particles;
    let r_mean = p.r.iter().sum::<f64>() / p.len().max(1) as f64;
    let reference = runs
        .iter()
        .find(|x| x.seed == start.seed && x.pair == PAIRS[0] && !x.control)
        .expect("native+native runs first");
    let mut t = format!(
        "{:<18} {:>5} {:>6} {:>8}  {}\n",
        "pair",
        "step",
        "hertz",
        "bonds",
        SHORT_NAMES.join(" | ")
    );
    for run in runs.iter().filter(|x| x.seed == start.seed) {
        let d = short_differences(reference, run, r_mean);
        let name = run.label();
        for (k, (row, snap)) in d.iter().zip(&run.short).enumerate() {
            t += &format!(
                "{:<18} {:>5} {:>6} {:>8}  {}\n",
                if k == 0 { name.clone() } else { String::new() },
                snap.dem_step,
                if k == 0 {
                    run.hertz_set.to_string()
                } else {
                    String::new()
                },
                if k == 0 {
                    run.bonds_start.to_string()
                } else {
                    String::new()
                },
                row.iter()
                    .map(|x| format!("{x:.2e}"))
                    .collect::<Vec<_>>()
                    .join(" | ")
            );
        }
        if run.pair == PAIRS[0] {
            continue;
        }
        r.check(
            &format!("{name}: pairs set Hertz at the start, difference"),
            "native+native: the same broken bonds",
            (run.hertz_set as f64 - reference.hertz_set as f64).abs(),
            0.0,
        );
        r.check(
            &format!("{name}: coupling steps in the short window, missing"),
            "native+native",
            (reference.short.len() as f64 - run.short.len() as f64).abs(),
            0.0,
        );
        for (q, what) in SHORT_NAMES.iter().enumerate() {
            let worst = d.iter().map(|row| row[q]).fold(0.0, f64::max);
            r.check(
                &format!("{name}: {what}"),
                "native+native, same start",
                worst,
                SHORT_TOL,
            );
        }
    }
    (r, t)
}

/// One statistic of (b).
#[derive(Clone, Debug)]
pub struct Statistic {
    pub pair: String,
    pub kind: &'static str,
    /// Native + native of seeds A, B, C.
    pub native: Vec<f64>,
    pub value: f64,
    pub diff: f64,
    pub spread: f64,
    pub tolerance: f64,
}

fn ring_value(kind: &str, r: &RingRow) -> f64 {
    if kind == "porosity" {
        r.porosity
    } else {
        r.n_b
    }
}

/// What the differences of (b) are measured against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Yardstick {
    /// The spread of native + native from seeds A, B, C (each prepared from its own seed).
    Seeds,
    /// The difference of the control (native + native from the start moved by
    /// [`CONTROL_EPS`]) from native + native: how far the sample itself carries a difference
    /// of round-off over the window (one prepared sample, `--from`).
    Control,
}

impl Yardstick {
    fn title(self) -> &'static str {
        match self {
            Yardstick::Seeds => "grit validate coupled (b): long window, every pair against native+native seed A, tolerance 3 x native seed spread",
            Yardstick::Control => "grit validate coupled (b): the window, every pair against native+native, tolerance 3 x the control's difference",
        }
    }
    fn columns(self) -> [&'static str; 3] {
        match self {
            Yardstick::Seeds => ["native A", "native B", "native C"],
            Yardstick::Control => ["native", "control", "-"],
        }
    }
}

/// The checks of (b): every pair against native + native of seed A (with the start of
/// `runs`), tolerance 3 x the yardstick's spread (with the step of one grain or one contact).
pub fn long_statistics(runs: &[PairRun], yardstick: Yardstick) -> Vec<Statistic> {
    let natives: Vec<&PairRun> = match yardstick {
        Yardstick::Seeds => SEEDS
            .iter()
            .filter_map(|&s| {
                runs.iter()
                    .find(|x| x.seed == s && x.pair == PAIRS[0] && !x.control)
            })
            .collect(),
        Yardstick::Control => [false, true]
            .iter()
            .filter_map(|&c| runs.iter().find(|x| x.pair == PAIRS[0] && x.control == c))
            .collect(),
    };
    if natives.len() < 2 {
        return Vec::new();
    }
    let a = natives[0];
    let mut out = Vec::new();
    for run in runs
        .iter()
        .filter(|x| x.seed == a.seed && x.pair != PAIRS[0])
    {
        // produced mass: the sample value; one grain's mass as the count step
        let seeds_m: Vec<f64> = natives.iter().map(|n| n.produced_mass).collect();
        let mut sum = 0.0;
        let mut n = 0;
        for i in 0..seeds_m.len() {
            for j in i + 1..seeds_m.len() {
                sum += (seeds_m[i] - seeds_m[j]).powi(2);
                n += 1;
            }
        }
        let grain = a.produced_mass / a.produced.max(1) as f64;
        let spread = (sum / n as f64 + grain * grain).sqrt();
        out.push(Statistic {
            pair: pair_name(run.pair),
            kind: "produced mass [kg]",
            native: seeds_m,
            value: run.produced_mass,
            diff: (run.produced_mass - a.produced_mass).abs(),
            spread,
            tolerance: SPREAD_FACTOR * spread,
        });
        for kind in ["porosity", "N_b"] {
            let nr = natives
                .iter()
                .map(|x| x.rings.len())
                .chain([run.rings.len()])
                .min()
                .unwrap_or(0);
            let v = |x: &PairRun, k: usize| ring_value(kind, &x.rings[k]);
            let (mut sum, mut n) = (0.0, 0usize);
            for i in 0..natives.len() {
                for j in i + 1..natives.len() {
                    for k in 0..nr {
                        sum += (v(natives[i], k) - v(natives[j], k)).powi(2);
                        n += 1;
                    }
                }
            }
            let step = |r: &RingRow| {
                let c = r.count.max(1) as f64;
                if kind == "porosity" {
                    (1.0 - r.porosity).max(0.0) / c
                } else {
                    2.0 / c
                }
            };
            let step_rms = (a.rings[..nr].iter().map(|r| step(r).powi(2)).sum::<f64>()
                / nr.max(1) as f64)
                .sqrt();
            let spread = (sum / n.max(1) as f64 + step_rms * step_rms).sqrt();
            let rms = |x: &PairRun, y: &PairRun| {
                ((0..nr).map(|k| (v(x, k) - v(y, k)).powi(2)).sum::<f64>() / nr.max(1) as f64)
                    .sqrt()
            };
            let level = |x: &PairRun| {
                ((0..nr).map(|k| v(x, k).powi(2)).sum::<f64>() / nr.max(1) as f64).sqrt()
            };
            out.push(Statistic {
                pair: pair_name(run.pair),
                kind: if kind == "porosity" {
                    "ring porosity (RMS)"
                } else {
                    "ring N_b (RMS)"
                },
                native: natives.iter().map(|x| level(x)).collect(),
                value: level(run),
                diff: rms(run, a),
                spread,
                tolerance: SPREAD_FACTOR * spread,
            });
        }
    }
    out
}

/// The table and checks of (b).
pub fn long_report(
    stats: &[Statistic],
    runs: &[PairRun],
    yardstick: Yardstick,
) -> (Report, String) {
    let mut r = Report::new(yardstick.title());
    let [c0, c1, c2] = yardstick.columns();
    let mut t = format!(
        "{:<18} {:<20} {:>11} {:>11} {:>11} {:>11} {:>10} {:>10} {:>10}\n",
        "pair", "statistic", c0, c1, c2, "pair", "|pair - A|", "spread", "tolerance"
    );
    for s in stats {
        let n = |i: usize| s.native.get(i).copied().unwrap_or(f64::NAN);
        t +=
            &format!(
            "{:<18} {:<20} {:>11.4e} {:>11.4e} {:>11.4e} {:>11.4e} {:>10.2e} {:>10.2e} {:>10.2e}\n",
            s.pair, s.kind, n(0), n(1), n(2), s.value, s.diff, s.spread, s.tolerance
        );
        r.check(&format!("{}: {}", s.pair, s.kind), c0, s.diff, s.tolerance);
    }
    if stats.is_empty() {
        t.clear();
    }
    for run in runs {
        t += &format!(
            "seed {} {:<20} {} DEM steps, {} grains produced, {:.1} s wall\n",
            run.seed,
            run.label(),
            run.steps,
            run.produced,
            run.wall_s
        );
    }
    (r, t)
}

/// Where `grit validate coupled` writes its runs by default.
pub fn default_dir() -> PathBuf {
    PathBuf::from("runs").join("validate-coupled")
}
