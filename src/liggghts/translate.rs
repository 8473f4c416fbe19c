//! A case in LIGGGHTS terms: the same particles (a data file with the positions the native
//! `generate` gives for the seed, or the explicit list), the same material, container,
//! time step, gravity and contact law (liggghts-ext `model grit`: grit's contact kernel), and the
//! commands of each stage action (top wall at rest or servo-controlled, the penetrometer in,
//! out and removed). `LiggghtsStage` sends these commands from grit; `export` writes them
//! into a standalone deck.
//!
//! Geometry, one to one with the native walls (`dem::walls`):
//! - bottom and side walls: LIGGGHTS primitive walls (`zplane`, `zcylinder`, `xplane`/`yplane`),
//!   exact like the native ones;
//! - top wall: a triangle-mesh plate (`fix mesh/surface/stress`, which measures the force on
//!   it) moved by `fix move/mesh linear/variable` with the equal-style variable `top_vz`: 0 at
//!   rest, in the consolidate stage the native servo law written as a LIGGGHTS formula of the
//!   measured stress (approach at max speed below `approach_fraction` of the target, then
//!   `-clamp(gain (target - stress) / target, vmax)`), evaluated every step; with a
//!   penetrometer the plate is two meshes, a plate with a central 32-gon hole (vertices on the
//!   native hole circle) and the plug that fills it, removed when the penetrometer goes in;
//! - penetrometer: the octagonal prism and pyramid tip of `dem::walls::Penetrometer` as an STL
//!   mesh moved by `fix move/mesh linear/variable` (speed from an equal-style variable, so
//!   in and out need no new fix).
//!
//! Walls are atom type 2: their surface energy with the particles is `material.surface_energy`
//! with `dem.wall_adhesion = true`, else 0 (Hertz walls, as the native `wall_law`).
use super::dem::EXTERNAL_FIX;
use crate::case::{Case, Container, Stage};
use crate::dem::contact::NormalModel;
use crate::dem::params::TimeStep;
use crate::dem::particles::ParticleSet;
use crate::dem::walls::{Servo, HOLE_SIDES};
use crate::dem::Vec3;
use crate::error::{GritError, Result};
use crate::setup::{particles_from_case, walls_from_case, Sample};
use std::f64::consts::PI;
use std::fmt::Write as _;

/// liggghts-ext's `model grit` (grit's contact kernel) for the particles and every wall.
pub const PAIR_STYLE: &str = "pair_style gran model grit";
pub const WALL_STYLE: &str = "wall/gran model grit";

/// The deck line that names the normal model `model grit` runs (src/dem/contact/normal).
pub fn normal_model_property(model: NormalModel) -> String {
    format!(
        "fix m6 all property/global gritNormalModel scalar {}   # grit normal model '{}'",
        model as u32,
        model.name()
    )
}
use std::path::Path;

/// Fix ids used by the deck.
pub mod id {
    pub const TOP_MESH: &str = "top";
    pub const PLUG_MESH: &str = "plug";
    pub const PLUG_SPEED: &str = "plug_vz";
    /// Equal-style variables: the top wall's speed and the stress it measures.
    pub const TOP_SPEED: &str = "top_vz";
    pub const STRESS: &str = "grit_stress";
    pub const PEN_MESH: &str = "pen";
    pub const PEN_SPEED: &str = "pen_vz";
    /// The one `fix wall/gran ... mesh` LIGGGHTS allows: every mesh wall is in it.
    pub const MESH_WALL: &str = "w_mesh";
    /// Equal-style variable: the step a mesh jumps to its park after.
    pub const PARK_STEP: &str = "grit_park_step";
    /// The group of produced atoms being deleted.
    pub const DELETE_GROUP: &str = "grit_del";
}

/// File names of the deck (next to the input script, or in the run's liggghts/ folder).
pub const DATA_FILE: &str = "particles.data";
pub const TOP_PLATE_STL: &str = "top_plate.stl";
pub const TOP_HOLE_STL: &str = "top_hole.stl";
pub const TOP_PLUG_STL: &str = "top_plug.stl";
pub const PENETROMETER_STL: &str = "penetrometer.stl";

/// A case translated for LIGGGHTS.
pub struct Translation {
    /// Folder prefix of the files in the commands ("" = the working directory).
    pub dir: String,
    pub particles: ParticleSet,
    pub ts: TimeStep,
    pub sample: Sample,
    /// Initial top wall height [m] (None: no container).
    pub top_z: Option<f64>,
    pub r_max: f64,
    /// The files the commands read: name and content.
    pub files: Vec<(String, String)>,
    /// Commands up to the first run: box and atoms, materials, contact law, walls, gravity,
    /// integration, the top wall at rest.
    pub setup: Vec<String>,
    /// Surface energy of wall contacts [J/m^2] (0 unless dem.wall_adhesion).
    pub wall_surface_energy: f64,
    /// The mesh walls as the set-up leaves them.
    pub meshes: MeshWalls,
}

fn f(x: f64) -> String {
    // round-trip exact
    format!("{x:.17e}")
}

impl Translation {
    pub fn new(case: &Case, dir: &str) -> Result<Translation> {
        Translation::check_dir(dir)?;
        let particles = particles_from_case(case)?;
        Translation::with_particles(case, dir, particles, None)
    }

    fn check_dir(dir: &str) -> Result<()> {
        if dir.chars().any(char::is_whitespace) {
            return Err(GritError::Backend {
                backend: "liggghts".into(),
                message: format!("LIGGGHTS input cannot name files in '{dir}' (white space in the path); use another output folder"),
            });
        }
        Ok(())
    }

    /// The same with a given particle state (ids, positions, velocities, radii) instead of
    /// the case's initial one, and the top wall at `top` (default: the container height): the
    /// bench runs LIGGGHTS on the native kernel's sample.
    pub fn with_particles(
        case: &Case,
        dir: &str,
        particles: ParticleSet,
        top: Option<f64>,
    ) -> Result<Translation> {
        Translation::check_dir(dir)?;
        let ts = case.time_step()?;
        let (_, sample) = walls_from_case(case);
        let r_max = particles.r.iter().cloned().fold(0.0, f64::max);
        let m = &case.material;
        let wall_w = if case.dem.wall_adhesion {
            m.surface_energy
        } else {
            0.0
        };
        let margin = 2.0 * r_max;
        let top_z = match &case.container {
            Container::None => None,
            c => Some(top.unwrap_or(c.height())),
        };
        // how far the plug and the penetrometer jump to their park (MeshWalls), if there are
        let park = top_z.map_or(0.0, |z| park_drop(case, sample.z_bottom, z, r_max));
        // Box: the container plus margins; up to the penetrometer's top at its start.
        let (lo, hi) = {
            let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
            for (x, r) in particles.x.iter().zip(&particles.r) {
                for d in 0..3 {
                    lo[d] = lo[d].min(x[d] - r);
                    hi[d] = hi[d].max(x[d] + r);
                }
            }
            match &case.container {
                Container::Cylinder { diameter, height } => {
                    let e = 0.5 * diameter + 2.0 * margin;
                    lo = [-e, -e, -margin];
                    hi = [e, e, height + margin];
                }
                Container::Box { min, max } => {
                    lo = [
                        min[0] - 2.0 * margin,
                        min[1] - 2.0 * margin,
                        min[2] - margin,
                    ];
                    hi = [
                        max[0] + 2.0 * margin,
                        max[1] + 2.0 * margin,
                        max[2] + margin,
                    ];
                }
                Container::None => {
                    let e = (hi[0] - lo[0])
                        .max(hi[1] - lo[1])
                        .max(hi[2] - lo[2])
                        .max(1e-9);
                    for d in 0..3 {
                        lo[d] -= e;
                        hi[d] += e;
                    }
                }
            }
            if let (Some(p), Some(z)) = (&case.penetrometer, top_z) {
                hi[2] = hi[2].max(z + r_max + p.tip_length + p.length + margin);
                // the park of the plug and the penetrometer, below the bottom
                lo[2] = lo[2].min(sample.z_bottom - park - margin);
            }
            (lo, hi)
        };
        // The holed top plate is a 32-gon round the z axis (the penetrometer's axis) that
        // covers the container and a margin; the box holds it.
        let plate_inradius = match &case.container {
            Container::Cylinder { diameter, .. } => 0.5 * diameter + margin,
            Container::Box { min, max } => {
                [
                    (min[0], min[1]),
                    (min[0], max[1]),
                    (max[0], min[1]),
                    (max[0], max[1]),
                ]
                .iter()
                .map(|(x, y)| (x * x + y * y).sqrt())
                .fold(0.0, f64::max)
                    + margin
            }
            Container::None => 0.0,
        };
        let (lo, hi) = if case.penetrometer.is_some() && top_z.is_some() {
            let e = plate_inradius / (PI / HOLE_SIDES as f64).cos() + margin;
            (
                [lo[0].min(-e), lo[1].min(-e), lo[2]],
                [hi[0].max(e), hi[1].max(e), hi[2]],
            )
        } else {
            (lo, hi)
        };

        let mut files = vec![(DATA_FILE.to_string(), data_file(case, &particles, lo, hi))];
        let path = |name: &str| {
            if dir.is_empty() {
                name.to_string()
            } else {
                format!("{dir}/{name}")
            }
        };
        let mut c: Vec<String> = vec![
            format!(
                "# grit case '{}': {} particles",
                case.case.name,
                particles.len()
            ),
            "atom_style granular".into(),
            "atom_modify map array".into(),
            "boundary f f f".into(),
            "newton off".into(),
            "communicate single vel yes".into(),
            "units si".into(),
        ];
        if m.youngs_modulus > 1e9 {
            c.push("hard_particles yes".into());
        }
        if case.backend.dem_ranks > 1 {
            // a grid over x and y: the default split may put every particle on one rank
            c.push("processors * * 1".into());
        }
        c.push(format!("read_data {}", path(DATA_FILE)));
        c.push(format!(
            "neighbor {} bin",
            f(case.dem.skin * case.min_radius())
        ));
        c.push("neigh_modify delay 0".into());
        c.push("# material (thesis Table 5-2); atom type 2 = walls".into());
        c.push(format!(
            "fix m1 all property/global youngsModulus peratomtype {} {}",
            f(m.youngs_modulus),
            f(m.youngs_modulus)
        ));
        c.push(format!(
            "fix m2 all property/global poissonsRatio peratomtype {} {}",
            m.poisson_ratio, m.poisson_ratio
        ));
        let e = m.restitution;
        c.push(format!(
            "fix m3 all property/global coefficientRestitution peratomtypepair 2 {e} {e} {e} {e}"
        ));
        let mu = m.friction;
        c.push(format!(
            "fix m4 all property/global coefficientFriction peratomtypepair 2 {mu} {mu} {mu} {mu}"
        ));
        c.push(format!(
            "fix m5 all property/global surfaceEnergy peratomtypepair 2 {} {} {} 0",
            m.surface_energy, wall_w, wall_w
        ));
        c.push(normal_model_property(m.model));
        c.push(PAIR_STYLE.into());
        c.push("pair_coeff * *".into());
        c.push(format!("timestep {}", f(ts.dt)));
        let g = case.dem.gravity;
        let gm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        if gm > 0.0 {
            c.push(format!(
                "fix gravi all gravity {} vector {} {} {}",
                f(gm),
                f(g[0] / gm),
                f(g[1] / gm),
                f(g[2] / gm)
            ));
        }
        let wall = WALL_STYLE;
        match &case.container {
            Container::Cylinder { diameter, .. } => {
                c.push(format!(
                    "fix w_bottom all {wall} primitive type 2 zplane {}",
                    f(sample.z_bottom)
                ));
                c.push(format!(
                    "fix w_side all {wall} primitive type 2 zcylinder {} 0 0",
                    f(0.5 * diameter)
                ));
            }
            Container::Box { min, max } => {
                c.push(format!(
                    "fix w_bottom all {wall} primitive type 2 zplane {}",
                    f(min[2])
                ));
                c.push(format!(
                    "fix w_xlo all {wall} primitive type 2 xplane {}",
                    f(min[0])
                ));
                c.push(format!(
                    "fix w_xhi all {wall} primitive type 2 xplane {}",
                    f(max[0])
                ));
                c.push(format!(
                    "fix w_ylo all {wall} primitive type 2 yplane {}",
                    f(min[1])
                ));
                c.push(format!(
                    "fix w_yhi all {wall} primitive type 2 yplane {}",
                    f(max[1])
                ));
            }
            Container::None => {}
        }
        c.push("variable grit_zero equal 0".into());
        let mut meshes = MeshWalls {
            area: sample.area,
            dt: ts.dt,
            ..MeshWalls::default()
        };
        if let Some(z) = top_z {
            let (x0, x1, y0, y1) = (
                lo[0] + margin,
                hi[0] - margin,
                lo[1] + margin,
                hi[1] - margin,
            );
            match &case.penetrometer {
                Some(p) => {
                    let outer = plate_inradius;
                    let hole = p.inradius / (PI / 8.0).cos();
                    files.push((TOP_HOLE_STL.into(), holed_plate_stl(hole, outer)));
                    files.push((TOP_PLUG_STL.into(), plug_stl(hole)));
                    meshes.hole = hole;
                    meshes.park_drop = park;
                    let pen = RidingPenetrometer {
                        stl: &path(PENETROMETER_STL),
                        plug: &path(TOP_PLUG_STL),
                        apex_over_plate: r_max,
                    };
                    c.extend(meshes.setup(&path(TOP_HOLE_STL), Some(pen), z));
                }
                None => {
                    files.push((TOP_PLATE_STL.into(), plate_stl(x0, x1, y0, y1)));
                    c.extend(meshes.setup(&path(TOP_PLATE_STL), None, z));
                }
            }
        }
        if let Some(p) = &case.penetrometer {
            files.push((
                PENETROMETER_STL.into(),
                penetrometer_stl(p.inradius, p.tip_length, p.length),
            ));
        }
        c.extend(integration(&particles));
        c.push(format!("fix {EXTERNAL_FIX} all external pf/callback 1 1"));
        c.push("thermo_style custom step atoms ke".into());
        c.push("thermo_modify lost error norm no".into());
        c.push("thermo 100000".into());
        Ok(Translation {
            dir: dir.to_string(),
            particles,
            ts,
            sample,
            top_z,
            r_max,
            files,
            setup: c,
            wall_surface_energy: wall_w,
            meshes,
        })
    }

    /// Writes the files the commands read into `dir`.
    pub fn write_files(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir)
            .map_err(|e| GritError::io(format!("When creating {}", dir.display()), e))?;
        for (name, text) in &self.files {
            let p = dir.join(name);
            std::fs::write(&p, text)
                .map_err(|e| GritError::io(format!("When writing {}", p.display()), e))?;
        }
        Ok(())
    }

    fn path(&self, name: &str) -> String {
        if self.dir.is_empty() {
            name.to_string()
        } else {
            format!("{}/{name}", self.dir)
        }
    }

    /// File path as the commands name it.
    pub fn file(&self, name: &str) -> String {
        self.path(name)
    }
}

/// A number for a command, exact.
pub fn num(x: f64) -> String {
    f(x)
}

/// The mesh walls (top plate and plug, penetrometer) and the commands that change them.
/// LIGGGHTS 3.8 takes one `fix wall/gran` with meshes ("More than one wall of type 'mesh' is
/// not supported"), and redefining it to add or drop a mesh restarts every mesh contact's
/// history: the top plate's tangential springs would be lost under full load when the
/// penetrometer goes in, and again when it leaves (on the native kernel they persist; their
/// loss raises the unbonded contacts left after perforation, `grit validate liggghts` (b)).
/// So every mesh is in the one wall fix from the start and the perforation removes none: the
/// penetrometer rides one r_max above the top plate (where the perforation starts it) until
/// it goes in; the plug, and the penetrometer once out, jump in one step to a park below the
/// bottom wall, out of every grain's reach. Only an outlet opened without a perforation
/// (`open_hole`) redefines the fix.
#[derive(Clone, Debug, Default)]
pub struct MeshWalls {
    /// Cross-section of the sample [m^2] (stress = force / area).
    pub area: f64,
    top: bool,
    plug: bool,
    pen: bool,
    /// Circumradius of the plate's hole [m] (0: none).
    hole: f64,
    /// How far a mesh jumps down to its park [m], and the time step it jumps in [s].
    park_drop: f64,
    dt: f64,
}

/// The penetrometer of a holed top plate: its STL and its apex's height over the plate.
pub struct RidingPenetrometer<'a> {
    pub stl: &'a str,
    pub plug: &'a str,
    pub apex_over_plate: f64,
}

impl MeshWalls {
    /// The top plate (with its plug and the penetrometer riding above it) at height `z`, at
    /// rest.
    fn setup(&mut self, plate: &str, pen: Option<RidingPenetrometer>, z: f64) -> Vec<String> {
        let mut c = vec![format!("variable {} equal 0", id::TOP_SPEED)];
        let mesh = |c: &mut Vec<String>, style: &str, mesh: &str, file: &str, z: f64, v: &str| {
            c.push(format!(
                "fix {mesh} all {style} file {file} type 2 move 0 0 {}",
                f(z)
            ));
            c.push(format!(
                "fix {mesh}_move all move/mesh mesh {mesh} linear/variable v_grit_zero v_grit_zero v_{v}"
            ));
        };
        mesh(
            &mut c,
            "mesh/surface/stress",
            id::TOP_MESH,
            plate,
            z,
            id::TOP_SPEED,
        );
        self.top = true;
        let mut meshes = vec![id::TOP_MESH];
        if let Some(p) = pen {
            // both ride with the plate until the perforation
            for v in [id::PLUG_SPEED, id::PEN_SPEED] {
                c.push(format!("variable {v} equal v_{}", id::TOP_SPEED));
            }
            mesh(
                &mut c,
                "mesh/surface/stress",
                id::PLUG_MESH,
                p.plug,
                z,
                id::PLUG_SPEED,
            );
            mesh(
                &mut c,
                "mesh/surface",
                id::PEN_MESH,
                p.stl,
                z + p.apex_over_plate,
                id::PEN_SPEED,
            );
            self.plug = true;
            self.pen = true;
            meshes.extend([id::PLUG_MESH, id::PEN_MESH]);
        }
        c.push(self.stress_variable());
        c.push(wall_fix(&meshes));
        c
    }

    /// The mesh fixes whose force is the top wall's (the plate, and the plug while it is in).
    pub fn top_meshes(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.top {
            v.push(id::TOP_MESH);
        }
        if self.plug {
            v.push(id::PLUG_MESH);
        }
        v
    }

    pub fn has_top(&self) -> bool {
        self.top
    }

    fn stress_variable(&self) -> String {
        let forces: Vec<String> = self
            .top_meshes()
            .iter()
            .map(|m| format!("f_{m}[3]"))
            .collect();
        format!(
            "variable {} equal ({})/{}",
            id::STRESS,
            forces.join("+"),
            f(self.area)
        )
    }

    /// The area the top wall's stress is measured over (the loaded area once there is a
    /// hole): the stress variable redefined where it changes.
    pub fn stress_area(&mut self, area: f64) -> Vec<String> {
        if area > 0.0 && area != self.area {
            self.area = area;
            vec![self.stress_variable()]
        } else {
            vec![]
        }
    }

    /// The top wall's motion: the native servo law (`Servo::speed`) as LIGGGHTS variables of
    /// the measured stress, evaluated by `fix move/mesh` every step; None: at rest.
    pub fn servo(&self, servo: Option<&Servo>) -> Vec<String> {
        match servo {
            None => vec![top_speed(0.0)],
            Some(s) => {
                let (st, vmax) = (f(s.target_stress), f(s.max_wall_speed));
                let a = f(s.approach_fraction * s.target_stress);
                let sg = format!("v_{}", id::STRESS);
                vec![
                    format!("variable grit_err equal ({st}-{sg})/{st}"),
                    format!("variable grit_u equal {}*v_grit_err/{vmax}", f(s.gain)),
                    // clamp(u, -1, 1) without min/max (not in LIGGGHTS 3.8 formulas)
                    "variable grit_clamp equal v_grit_u*(abs(v_grit_u)<=1)+(v_grit_u>1)-(v_grit_u<-1)".into(),
                    format!("variable {} equal -{vmax}*({sg}<{a})-{vmax}*v_grit_clamp*({sg}>={a})", id::TOP_SPEED),
                ]
            }
        }
    }

    /// The speed variable of a mesh that jumps to its park in the next step and rests there.
    fn park(&self, speed: &str) -> Vec<String> {
        vec![
            format!("variable {} equal step", id::PARK_STEP),
            format!(
                "variable {speed} equal -{}*(step==${{{}}}+1)",
                f(self.park_drop / self.dt),
                id::PARK_STEP
            ),
        ]
    }

    /// The penetrometer goes in from where it rode, at `v` [m/s] (negative = down); the plug
    /// leaves the plate.
    pub fn penetrometer_insert(&mut self, v: f64) -> Vec<String> {
        let mut c = self.remove_plug();
        c.push(format!("variable {} equal {}", id::PEN_SPEED, f(v)));
        c
    }

    fn remove_plug(&mut self) -> Vec<String> {
        if !self.plug {
            return vec![];
        }
        let mut c = self.park(id::PLUG_SPEED);
        self.plug = false;
        c.push(self.stress_variable());
        c
    }

    /// The outlet opened without a perforation (a produce stage from a perforated sample):
    /// the plug and the penetrometer that rode for the perforation leave the wall fix at
    /// once, before the next run's set-up evaluates them (in such a sample grains stand where
    /// the plug is, so a jump one step later would first push them out with overlap forces).
    /// This redefines the wall fix, so the top plate's contact histories restart: the
    /// sample's were not carried into LIGGGHTS anyway. Nothing where the plug is out already.
    pub fn open_hole(&mut self) -> Vec<String> {
        if !self.plug {
            return vec![];
        }
        let mut c = vec![format!("unfix {}", id::MESH_WALL)];
        let mut drop = vec![id::PLUG_MESH];
        if self.pen {
            drop.push(id::PEN_MESH);
        }
        for m in drop {
            c.push(format!("unfix {m}_move"));
            c.push(format!("unfix {m}"));
        }
        (self.plug, self.pen) = (false, false);
        c.push(self.stress_variable());
        c.push(wall_fix(&[id::TOP_MESH]));
        c
    }

    /// Circumradius of the top plate's hole [m] (0: a plate without one).
    pub fn hole_radius(&self) -> f64 {
        self.hole
    }

    /// New penetrometer speed (an equal-style variable fix move/mesh reads every step).
    pub fn penetrometer_speed(v: f64) -> Vec<String> {
        vec![format!("variable {} equal {}", id::PEN_SPEED, f(v))]
    }

    /// The penetrometer out: to its park in the next step.
    pub fn penetrometer_remove(&mut self) -> Vec<String> {
        if !self.pen {
            return vec![];
        }
        self.pen = false;
        self.park(id::PEN_SPEED)
    }
}

/// The one wall fix of the mesh walls.
fn wall_fix(meshes: &[&str]) -> String {
    format!(
        "fix {} all {WALL_STYLE} mesh n_meshes {} meshes {}",
        id::MESH_WALL,
        meshes.len(),
        meshes.join(" ")
    )
}

/// How far the plug and the penetrometer jump down to their park [m]: from anywhere between
/// the bottom wall and the penetrometer's top above the initial top plate `z_top` to two
/// margins (2 r_max each) below the bottom wall.
fn park_drop(case: &Case, z_bottom: f64, z_top: f64, r_max: f64) -> f64 {
    let p = case
        .penetrometer
        .as_ref()
        .map_or(0.0, |p| p.tip_length + p.length);
    z_top - z_bottom + r_max + p + 4.0 * r_max
}

/// LIGGGHTS data file (atom_style granular: id type diameter density x y z), tags = id + 1.
/// The time integration: nve/sphere for the free particles; a particle with prescribed
/// motion (`fixed = true`) moves at its velocity whatever the forces, as on the native kernel:
/// LIGGGHTS's `fix move linear` on a group of its own, outside the integrator's group.
fn integration(p: &ParticleSet) -> Vec<String> {
    let fixed: Vec<usize> = (0..p.len()).filter(|&i| p.fixed[i]).collect();
    if fixed.is_empty() {
        return vec!["fix integr all nve/sphere".into()];
    }
    let tags: Vec<String> = fixed.iter().map(|&i| (p.id[i] + 1).to_string()).collect();
    let mut c = vec![
        "# prescribed motion (particles.list[].fixed): fix move linear, no integration".into(),
        format!("group grit_fixed id {}", tags.join(" ")),
        "group grit_free subtract all grit_fixed".into(),
        "fix integr grit_free nve/sphere".into(),
    ];
    for (&i, tag) in fixed.iter().zip(&tags) {
        c.push(format!("group grit_fixed_{tag} id {tag}"));
        c.push(move_linear(tag, p.v[i]));
    }
    c
}

/// The top wall's speed [m/s] along z, as the variable its `fix move/mesh` reads.
pub fn top_speed(v: f64) -> String {
    format!("variable {} equal {}", id::TOP_SPEED, f(v))
}

/// The `fix move linear` of the prescribed particle with LIGGGHTS tag `tag` (on its own
/// group, made by the deck's integration commands).
pub fn move_linear(tag: &str, v: Vec3) -> String {
    format!(
        "fix grit_move_{tag} grit_fixed_{tag} move linear {} {} {}",
        f(v[0]),
        f(v[1]),
        f(v[2])
    )
}

fn data_file(case: &Case, p: &ParticleSet, lo: [f64; 3], hi: [f64; 3]) -> String {
    let mut s = format!(
        "LIGGGHTS data file of grit case '{}' (tag = grit id + 1)\n\n{} atoms\n2 atom types\n\n{} {} xlo xhi\n{} {} ylo yhi\n{} {} zlo zhi\n\nAtoms\n\n",
        case.case.name,
        p.len(),
        f(lo[0]),
        f(hi[0]),
        f(lo[1]),
        f(hi[1]),
        f(lo[2]),
        f(hi[2])
    );
    let rho = case.material.density;
    for i in 0..p.len() {
        let x = p.x[i];
        let _ = writeln!(
            s,
            "{} 1 {} {} {} {} {}",
            p.id[i] + 1,
            f(2.0 * p.r[i]),
            rho,
            f(x[0]),
            f(x[1]),
            f(x[2])
        );
    }
    let moving =
        p.v.iter()
            .chain(&p.omega)
            .any(|v| v.iter().any(|&c| c != 0.0));
    if moving {
        s += "\nVelocities\n\n";
        for i in 0..p.len() {
            let (v, w) = (p.v[i], p.omega[i]);
            let _ = writeln!(
                s,
                "{} {} {} {} {} {} {}",
                p.id[i] + 1,
                f(v[0]),
                f(v[1]),
                f(v[2]),
                f(w[0]),
                f(w[1]),
                f(w[2])
            );
        }
    }
    s
}

type P3 = [f64; 3];

fn stl(name: &str, tris: &[[P3; 3]]) -> String {
    let mut s = format!("solid {name}\n");
    for t in tris {
        let u = [t[1][0] - t[0][0], t[1][1] - t[0][1], t[1][2] - t[0][2]];
        let v = [t[2][0] - t[0][0], t[2][1] - t[0][1], t[2][2] - t[0][2]];
        let mut n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if l > 0.0 {
            n = [n[0] / l, n[1] / l, n[2] / l];
        }
        let _ = writeln!(
            s,
            "facet normal {:e} {:e} {:e}\nouter loop",
            n[0], n[1], n[2]
        );
        for p in t {
            let _ = writeln!(s, "vertex {} {} {}", f(p[0]), f(p[1]), f(p[2]));
        }
        s += "endloop\nendfacet\n";
    }
    s + &format!("endsolid {name}\n")
}

/// The plate z = 0 over [x0, x1] x [y0, y1], two triangles.
/// The triangles of an ASCII STL that [`stl`] wrote, in file order (the order LIGGGHTS reads
/// them in). Lines that are not `vertex x y z` are skipped.
pub fn read_stl(text: &str) -> Vec<[P3; 3]> {
    let v: Vec<P3> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("vertex "))
        .filter_map(|l| {
            let c: Vec<f64> = l
                .split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect();
            (c.len() == 3).then(|| [c[0], c[1], c[2]])
        })
        .collect();
    v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

fn plate_stl(x0: f64, x1: f64, y0: f64, y1: f64) -> String {
    stl(
        "top_plate",
        &[
            [[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0]],
            [[x0, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]],
        ],
    )
}

/// The plate z = 0 with a central hole: rings of 32-gons from radius `hole` (vertices on the
/// native hole circle) out to a 32-gon whose inradius is `outer`, spaced so the triangles
/// stay near equilateral.
fn holed_plate_stl(hole: f64, outer: f64) -> String {
    let n = HOLE_SIDES;
    let r_out = outer / (PI / n as f64).cos();
    let q = 1.0 + 2.0 * PI / n as f64;
    let rings = (((r_out / hole).ln() / q.ln()).ceil() as usize).max(1);
    let radius = |k: usize| hole * (r_out / hole).powf(k as f64 / rings as f64);
    let pt = |r: f64, i: usize| {
        let a = 2.0 * PI * (i % n) as f64 / n as f64;
        [r * a.cos(), r * a.sin(), 0.0]
    };
    let mut tris = Vec::new();
    for k in 0..rings {
        let (ra, rb) = (radius(k), radius(k + 1));
        for i in 0..n {
            let (a0, a1, b0, b1) = (pt(ra, i), pt(ra, i + 1), pt(rb, i), pt(rb, i + 1));
            tris.push([a0, b0, b1]);
            tris.push([a0, b1, a1]);
        }
    }
    stl("top_hole", &tris)
}

/// The disc that fills the hole of [`holed_plate_stl`]: the same 32-gon, a fan from the centre.
fn plug_stl(hole: f64) -> String {
    let n = HOLE_SIDES;
    let pt = |i: usize| {
        let a = 2.0 * PI * (i % n) as f64 / n as f64;
        [hole * a.cos(), hole * a.sin(), 0.0]
    };
    let tris: Vec<[P3; 3]> = (0..n)
        .map(|i| [[0.0, 0.0, 0.0], pt(i), pt(i + 1)])
        .collect();
    stl("top_plug", &tris)
}

/// The penetrometer of `dem::walls::Penetrometer` with its apex at the origin: octagonal
/// pyramid (8 triangles) up to z = tip, prism of inradius r up to tip + length (split along z
/// into near-square faces), closed on top. Face k has its outward normal at 45 k degrees.
pub fn penetrometer_stl(inradius: f64, tip: f64, length: f64) -> String {
    let rc = inradius / (PI / 8.0).cos();
    let side = 2.0 * inradius * (PI / 8.0).tan();
    let v = |k: usize, z: f64| {
        let a = PI / 8.0 + PI / 4.0 * (k % 8) as f64;
        [rc * a.cos(), rc * a.sin(), z]
    };
    let apex = [0.0, 0.0, 0.0];
    let mut tris = Vec::new();
    for k in 0..8 {
        // outward: seen from outside, counter-clockwise
        tris.push([apex, v(k + 1, tip), v(k, tip)]);
    }
    let segments = ((length / side).ceil() as usize).max(1);
    for s in 0..segments {
        let (z0, z1) = (
            tip + length * s as f64 / segments as f64,
            tip + length * (s + 1) as f64 / segments as f64,
        );
        for k in 0..8 {
            tris.push([v(k, z0), v(k + 1, z0), v(k + 1, z1)]);
            tris.push([v(k, z0), v(k + 1, z1), v(k, z1)]);
        }
    }
    let top = tip + length;
    let centre = [0.0, 0.0, top];
    for k in 0..8 {
        tris.push([centre, v(k, top), v(k + 1, top)]);
    }
    stl("penetrometer", &tris)
}

/// Whether a case can run on LIGGGHTS (what the translation supports).
pub fn check(case: &Case) -> Result<()> {
    for (i, s) in case.stages.iter().enumerate() {
        if let Stage::Generate { .. } = s {
            if i != 0 {
                return Err(GritError::invalid(
                    format!("stages[{i}].kind"),
                    "generate",
                    "generate must be the first stage",
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::walls::Penetrometer;

    /// Every vertex of the penetrometer mesh lies on the native penetrometer's surface, and
    /// face centroids too (the mesh is the same solid, not an approximation).
    #[test]
    fn penetrometer_mesh_is_the_native_solid() {
        let (r, tip, len) = (0.25e-3, 0.357e-3, 10e-3);
        let native = Penetrometer {
            inradius: r,
            tip_length: tip,
            apex_z: 0.0,
            v: 0.0,
        };
        let tris = read_stl(&penetrometer_stl(r, tip, len));
        assert_eq!(
            tris.len(),
            8 + 8 * 2 * ((len / (2.0 * r * (PI / 8.0).tan())).ceil() as usize) + 8
        );
        for t in &tris {
            let c = [
                (t[0][0] + t[1][0] + t[2][0]) / 3.0,
                (t[0][1] + t[1][1] + t[2][1]) / 3.0,
                (t[0][2] + t[1][2] + t[2][2]) / 3.0,
            ];
            if c[2] > tip + len - 1e-9 {
                continue; // the cap: the native prism has no top
            }
            for p in t.iter().chain(std::iter::once(&c)) {
                let (d, _) = native.signed_distance(*p);
                assert!(
                    d.abs() < 1e-15,
                    "point {p:?} is {d:e} off the native surface"
                );
            }
        }
    }

    #[test]
    fn holed_plate_leaves_the_hole_open_and_covers_the_sample() {
        let tris = read_stl(&holed_plate_stl(0.27e-3, 3.0e-3));
        let rho = |p: &P3| (p[0] * p[0] + p[1] * p[1]).sqrt();
        let min = tris.iter().flatten().map(rho).fold(f64::INFINITY, f64::min);
        let max = tris.iter().flatten().map(rho).fold(0.0, f64::max);
        assert!((min - 0.27e-3).abs() < 1e-15 && max > 3.0e-3);
    }
}
