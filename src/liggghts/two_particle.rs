//! Two-particle validation (issue 3, item 5a): the same loading, unloading and pull-off
//! history, prescribed step by step, run through LIGGGHTS + liggghts-ext and through an
//! independent Rust evaluation of the contact law, for Hertz, original JKR and WCM, particle-
//! particle and particle-wall.
//!
//! The motion is prescribed (positions and velocities set every step, nothing integrated),
//! so both sides see identical kinematics and the force histories must agree to round-off.
//! The native kernel's comparison (`grit validate liggghts`) feeds [`TwoParticleCase::motion`]
//! to the native contact code and compares its (overlap, normal force) with [`Trace`].
use super::client::Worker;
use super::translate;
use crate::error::{GritError, Result};
use std::f64::consts::PI;
use std::path::Path;

/// Which contact law the history exercises.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// Surface energy 0.
    Hertz,
    /// Original JKR (no cementation): snap-in at A, break at D; re-contact is JKR again.
    Jkr,
    /// Weak cement model: JKR contact, cementation at maximum load, bond breaks at C,
    /// re-contact is Hertz.
    Wcm,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Geometry {
    /// Particle i fixed at the origin, particle j moved along +x (and slid along y).
    ParticleParticle,
    /// One particle above the plane z = 0, moved along z (and slid along x).
    ParticleWall,
    /// The same against a triangle mesh of the plane z = 0 (`fix mesh/surface`, the kind of
    /// wall a penetrometer is), the particle above the middle of one triangle.
    ParticleMesh,
    /// Against the penetrometer: grit's STL mesh in LIGGGHTS, the analytic octagonal prism and
    /// pyramid (`dem::walls::Penetrometer`) in the native kernel; loaded along the outward
    /// normal at a spot of its surface, sliding along it.
    ParticlePenetrometer(PenSpot),
}

/// Where on the penetrometer a history loads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PenSpot {
    /// Middle of prism face 0 (normal +x).
    Face,
    /// The vertical edge between faces 0 and 1 (at 22.5 degrees), sliding along it.
    Edge,
    /// Centroid of pyramid face 0.
    TipFace,
    /// The apex, from below.
    Apex,
}

/// The penetrometer of the two-body histories (the mini case's, scaled: r = 0.25 mm).
pub const PEN_INRADIUS: f64 = 0.25e-3;
pub const PEN_TIP: f64 = 0.357e-3;
pub const PEN_LENGTH: f64 = 1.0e-3;
/// Apex height of the two-body penetrometer.
pub const PEN_APEX_Z: f64 = -0.8e-3;

fn unit(a: [f64; 3]) -> [f64; 3] {
    let l = norm(a);
    [a[0] / l, a[1] / l, a[2] / l]
}

/// Point on the wall's surface, outward normal (towards the particle), sliding direction.
pub fn wall_frame(g: Geometry) -> Option<([f64; 3], [f64; 3], [f64; 3])> {
    let (r, tip, a) = (PEN_INRADIUS, PEN_TIP, PEN_APEX_Z);
    Some(match g {
        Geometry::ParticleParticle => return None,
        Geometry::ParticleWall => ([0.0; 3], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        Geometry::ParticleMesh => (
            [MESH_SPOT[0], MESH_SPOT[1], 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0],
        ),
        Geometry::ParticlePenetrometer(spot) => match spot {
            PenSpot::Face => (
                [r, 0.0, a + tip + 0.5 * PEN_LENGTH],
                [1.0, 0.0, 0.0],
                [0.0, 0.0, 1.0],
            ),
            PenSpot::Edge => {
                let (c, s) = ((PI / 8.0).cos(), (PI / 8.0).sin());
                let rc = r / c;
                (
                    [rc * c, rc * s, a + tip + 0.5 * PEN_LENGTH],
                    [c, s, 0.0],
                    [0.0, 0.0, 1.0],
                )
            }
            PenSpot::TipFace => (
                [2.0 * r / 3.0, 0.0, a + 2.0 * tip / 3.0],
                unit([tip, 0.0, -r]),
                [0.0, 1.0, 0.0],
            ),
            PenSpot::Apex => ([0.0, 0.0, a], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]),
        },
    })
}

/// Where the mesh-wall particle sits in the plane (inside one of the two triangles).
const MESH_SPOT: [f64; 2] = [3e-4, -3e-4];
const MESH_HALF: f64 = 1e-3;

/// Material and contact-law parameters (one material for both bodies, walls included).
#[derive(Clone, Copy, Debug)]
pub struct Material {
    /// Young's modulus Y [Pa].
    pub youngs_modulus: f64,
    /// Poisson's ratio nu [-].
    pub poisson_ratio: f64,
    /// Coefficient of restitution e [-] (LIGGGHTS hertz damping).
    pub restitution: f64,
    /// Coulomb friction coefficient mu [-].
    pub friction: f64,
    /// Surface energy w [J/m^2] (thesis Table 5-2: 40).
    pub surface_energy: f64,
    /// Density [kg/m^3].
    pub density: f64,
}

impl Default for Material {
    /// Thesis Table 5-2 (Y = 7e10 Pa, nu = 0.3, rho = 2500, mu = 0.3, gamma = 40 J/m^2),
    /// restitution 0.5.
    fn default() -> Self {
        Material {
            youngs_modulus: 7e10,
            poisson_ratio: 0.3,
            restitution: 0.5,
            friction: 0.3,
            surface_energy: 40.0,
            density: 2500.0,
        }
    }
}

/// One two-body history.
#[derive(Clone, Debug)]
pub struct TwoParticleCase {
    pub name: String,
    pub law: Law,
    pub geometry: Geometry,
    /// Radius of the fixed particle i (particle-particle) [m].
    pub r_i: f64,
    /// Radius of the moving particle (j; or the particle at the wall) [m].
    pub r_j: f64,
    pub material: Material,
    /// Time step [s].
    pub dt: f64,
    /// Normal approach / retreat speed [m/s].
    pub speed: f64,
    /// Tangential sliding speed [m/s] (exercises the tangential spring and its limit).
    pub slide: f64,
    /// Spin of the moving body [rad/s], about an axis oblique to the normal and the slide
    /// (the contact point then moves by ω × lever too, and the tangential force has a torque
    /// arm on both bodies); 0 in the standard set.
    pub spin: f64,
    /// Maximum overlap of the first loading [m].
    pub delta_max: f64,
}

/// Per-step result of one side.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Overlap delta [m] (positive = overlap).
    pub delta: Vec<f64>,
    /// Normal force [N] on the fixed body from the moving one, positive repulsive.
    pub f_normal: Vec<f64>,
    /// Tangential force [N] on the moving body.
    pub f_tangential: Vec<[f64; 3]>,
    /// Torque [N m] on the moving body (empty: not computed, the independent law).
    pub torque: Vec<[f64; 3]>,
    /// Contact state after the step (0 none, 1 JKR, 2 bond, 3 Hertz).
    pub state: Vec<i32>,
}

/// Prescribed kinematics of one step: the moving body's position and velocity, and
/// whether cementation happens just before this step.
#[derive(Clone, Copy, Debug)]
pub struct Step {
    pub x: [f64; 3],
    pub v: [f64; 3],
    /// Angular velocity [rad/s].
    pub w: [f64; 3],
    pub cement_before: bool,
}

fn y_eff(m: &Material) -> f64 {
    // Y* = Y_i Y_j / (Y_j (1 - nu_i^2) + Y_i (1 - nu_j^2)) with one material
    let (y, nu) = (m.youngs_modulus, m.poisson_ratio);
    y * y / (y * (1.0 - nu * nu) + y * (1.0 - nu * nu))
}

fn g_eff(m: &Material) -> f64 {
    // G* = 1 / (2 (2 - nu_i)(1 + nu_i) / Y_i + 2 (2 - nu_j)(1 + nu_j) / Y_j)
    let (y, nu) = (m.youngs_modulus, m.poisson_ratio);
    1.0 / (4.0 * (2.0 - nu) * (1.0 + nu) / y)
}

impl TwoParticleCase {
    /// The six standard histories: Hertz, JKR, WCM x particle-particle (unequal radii),
    /// particle-wall.
    pub fn standard_set() -> Vec<TwoParticleCase> {
        let mut v = Vec::new();
        let pens = [
            PenSpot::Face,
            PenSpot::Edge,
            PenSpot::TipFace,
            PenSpot::Apex,
        ]
        .map(Geometry::ParticlePenetrometer);
        for geometry in [
            Geometry::ParticleParticle,
            Geometry::ParticleWall,
            Geometry::ParticleMesh,
        ]
        .into_iter()
        .chain(pens)
        {
            for law in [Law::Hertz, Law::Jkr, Law::Wcm] {
                let g = match geometry {
                    Geometry::ParticleParticle => "pp",
                    Geometry::ParticleWall => "pw",
                    Geometry::ParticleMesh => "pm",
                    Geometry::ParticlePenetrometer(PenSpot::Face) => "pen-face",
                    Geometry::ParticlePenetrometer(PenSpot::Edge) => "pen-edge",
                    Geometry::ParticlePenetrometer(PenSpot::TipFace) => "pen-tip",
                    Geometry::ParticlePenetrometer(PenSpot::Apex) => "pen-apex",
                };
                let l = match law {
                    Law::Hertz => "hertz",
                    Law::Jkr => "jkr",
                    Law::Wcm => "wcm",
                };
                v.push(TwoParticleCase {
                    name: format!("{l}-{g}"),
                    law,
                    geometry,
                    r_i: 1.0e-4,
                    r_j: 0.75e-4,
                    material: Material {
                        surface_energy: if law == Law::Hertz { 0.0 } else { 40.0 },
                        ..Material::default()
                    },
                    dt: 1e-9,
                    speed: 0.1,
                    slide: 0.02,
                    spin: 0.0,
                    delta_max: 2e-7,
                });
            }
        }
        v
    }

    /// Histories with the moving body spinning (300 rad/s: a surface speed of 0.02 m/s, the
    /// slide's): Hertz and WCM, particle-particle and particle-wall. Compared with the native
    /// kernel, torques included; the independent law has no rotation.
    pub fn rotation_set() -> Vec<TwoParticleCase> {
        Self::standard_set()
            .into_iter()
            .filter(|c| {
                matches!(
                    c.geometry,
                    Geometry::ParticleParticle | Geometry::ParticleWall
                ) && c.law != Law::Jkr
            })
            .map(|c| TwoParticleCase {
                name: format!("{}-spin", c.name),
                spin: 300.0,
                ..c
            })
            .collect()
    }

    /// The spin axis: oblique to the normal n (from the fixed body to the moving one), the
    /// slide direction t and n × t.
    fn spin_axis(&self) -> [f64; 3] {
        let (n, t) = match wall_frame(self.geometry) {
            None => ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            Some((_, n, t)) => (n, t),
        };
        let b = [
            n[1] * t[2] - n[2] * t[1],
            n[2] * t[0] - n[0] * t[2],
            n[0] * t[1] - n[1] * t[0],
        ];
        unit([
            0.3 * n[0] + 0.5 * t[0] + 0.8 * b[0],
            0.3 * n[1] + 0.5 * t[1] + 0.8 * b[1],
            0.3 * n[2] + 0.5 * t[2] + 0.8 * b[2],
        ])
    }

    /// Effective radius R* (R_i for a wall).
    pub fn r_eff(&self) -> f64 {
        match self.geometry {
            Geometry::ParticleParticle => self.r_i * self.r_j / (self.r_i + self.r_j),
            _ => self.r_j,
        }
    }

    fn mass(&self, r: f64) -> f64 {
        self.material.density * 4.0 / 3.0 * PI * r * r * r
    }

    /// JKR overlaps at the break points (0 for Hertz).
    pub fn delta_d_c(&self) -> (f64, f64) {
        let (r, y, w) = (
            self.r_eff(),
            y_eff(&self.material),
            self.material.surface_energy,
        );
        let a_d = (PI * w * r * r / (8.0 * y)).cbrt();
        let a_c = (9.0 * PI * w * r * r / (8.0 * y)).cbrt();
        (-3.0 * a_d * a_d / r, -a_c * a_c / (3.0 * r))
    }

    /// The overlap history, as phases of constant normal speed: load from a small gap to
    /// delta_max, pull until well past the break point, reload to delta_max / 2, pull apart.
    /// WCM cements at the end of the first loading.
    pub fn motion(&self) -> Vec<Step> {
        let (dd, _) = self.delta_d_c();
        let step_len = self.speed * self.dt;
        // off the step grid, so no step lands on delta = 0 where "touching" is a round-off call
        let gap = 2e-8 + 0.37 * step_len;
        let past_break = 1.5 * dd.min(-gap);
        let phases: [(f64, f64); 4] = [
            (-gap, self.delta_max),
            (self.delta_max, past_break),
            (past_break, 0.5 * self.delta_max),
            (0.5 * self.delta_max, past_break),
        ];
        let mut out = Vec::new();
        let mut t = 0.0;
        let axis = self.spin_axis();
        let w = [
            self.spin * axis[0],
            self.spin * axis[1],
            self.spin * axis[2],
        ];
        for (k, &(from, to)) in phases.iter().enumerate() {
            let n = ((to - from).abs() / step_len).round() as usize;
            let sign = if to > from { 1.0 } else { -1.0 };
            for s in 0..n {
                let delta = from + sign * step_len * (s as f64 + 1.0);
                t += self.dt;
                let tangential = self.slide * t;
                // d(delta)/dt = sign * speed; the moving body retreats as delta grows
                let (x, v) = match wall_frame(self.geometry) {
                    None => (
                        [self.r_i + self.r_j - delta, tangential, 0.0],
                        [-sign * self.speed, self.slide, 0.0],
                    ),
                    Some((p, n, t)) => {
                        let h = self.r_j - delta;
                        (
                            [
                                p[0] + t[0] * tangential + n[0] * h,
                                p[1] + t[1] * tangential + n[1] * h,
                                p[2] + t[2] * tangential + n[2] * h,
                            ],
                            [
                                t[0] * self.slide - n[0] * sign * self.speed,
                                t[1] * self.slide - n[1] * sign * self.speed,
                                t[2] * self.slide - n[2] * sign * self.speed,
                            ],
                        )
                    }
                };
                out.push(Step {
                    x,
                    v,
                    w,
                    cement_before: self.law == Law::Wcm && k == 1 && s == 0,
                });
            }
        }
        out
    }

    /// The LIGGGHTS input deck of this case (everything but the motion).
    pub fn commands(&self) -> Vec<String> {
        let m = &self.material;
        let mut c: Vec<String> = [
            "atom_style granular",
            "atom_modify map array",
            "boundary f f f",
            "newton off",
            "communicate single vel yes",
            "units si",
            "hard_particles yes",
            "region domain block -0.0012 0.0012 -0.0012 0.0012 -0.0012 0.0012 units box",
            "create_box 1 domain",
            "neighbor 2e-5 bin",
            "neigh_modify delay 0",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        c.push(format!(
            "fix m1 all property/global youngsModulus peratomtype {:e}",
            m.youngs_modulus
        ));
        c.push(format!(
            "fix m2 all property/global poissonsRatio peratomtype {}",
            m.poisson_ratio
        ));
        c.push(format!(
            "fix m3 all property/global coefficientRestitution peratomtypepair 1 {}",
            m.restitution
        ));
        c.push(format!(
            "fix m4 all property/global coefficientFriction peratomtypepair 1 {}",
            m.friction
        ));
        c.push(format!(
            "fix m5 all property/global surfaceEnergy peratomtypepair 1 {}",
            m.surface_energy
        ));
        c.push(translate::PAIR_STYLE.into());
        c.push("pair_coeff * *".into());
        c.push(format!("timestep {:e}", self.dt));
        let first = self.motion()[0];
        match self.geometry {
            Geometry::ParticleParticle => {
                c.push("create_atoms 1 single 0 0 0 units box".into());
                c.push(format!(
                    "create_atoms 1 single {:.17e} {:.17e} {:.17e} units box",
                    first.x[0], first.x[1], first.x[2]
                ));
                c.push(format!(
                    "set atom 1 diameter {:.17e} density {}",
                    2.0 * self.r_i,
                    m.density
                ));
                c.push(format!(
                    "set atom 2 diameter {:.17e} density {}",
                    2.0 * self.r_j,
                    m.density
                ));
            }
            g => {
                c.push(format!(
                    "create_atoms 1 single {:.17e} {:.17e} {:.17e} units box",
                    first.x[0], first.x[1], first.x[2]
                ));
                c.push(format!(
                    "set atom 1 diameter {:.17e} density {}",
                    2.0 * self.r_j,
                    m.density
                ));
                match g {
                    Geometry::ParticleWall => c.push(format!(
                        "fix wall all {} primitive type 1 zplane 0.0",
                        translate::WALL_STYLE
                    )),
                    Geometry::ParticleMesh => {
                        c.push(
                            "fix plane all mesh/surface file PLANE_STL type 1 verbose no".into(),
                        );
                        c.push(format!(
                            "fix wall all {} mesh n_meshes 1 meshes plane",
                            translate::WALL_STYLE
                        ));
                    }
                    _ => {
                        c.push(format!("fix plane all mesh/surface file PEN_STL type 1 verbose no move 0 0 {PEN_APEX_Z:e}"));
                        c.push(format!(
                            "fix wall all {} mesh n_meshes 1 meshes plane",
                            translate::WALL_STYLE
                        ));
                    }
                }
            }
        }
        c.push("run 0".into());
        c
    }

    /// Runs the history in LIGGGHTS through the worker; its log goes to `dir/<name>.log`.
    pub fn run_liggghts(&self, dir: &Path) -> Result<Trace> {
        std::fs::create_dir_all(dir)
            .map_err(|e| GritError::io(format!("When creating {}", dir.display()), e))?;
        let mut w = Worker::spawn(&dir.join(format!("{}.log", self.name)), 1)?;
        w.stage = format!("two-particle {}", self.name);
        let stl = dir.join(format!("{}-plane.stl", self.name));
        std::fs::write(&stl, plane_stl(MESH_HALF))
            .map_err(|e| GritError::io(format!("When writing {}", stl.display()), e))?;
        let pen = dir.join(format!("{}-penetrometer.stl", self.name));
        std::fs::write(
            &pen,
            super::translate::penetrometer_stl(PEN_INRADIUS, PEN_TIP, PEN_LENGTH),
        )
        .map_err(|e| GritError::io(format!("When writing {}", pen.display()), e))?;
        let cmds: Vec<String> = self
            .commands()
            .into_iter()
            .map(|c| {
                c.replace("PLANE_STL", &stl.display().to_string())
                    .replace("PEN_STL", &pen.display().to_string())
            })
            .collect();
        w.commands(&cmds)?;
        let motion = self.motion();
        let (move_tag, record, wall_fix) = match self.geometry {
            Geometry::ParticleParticle => (2, vec![2, 1], ""),
            Geometry::ParticleWall => (1, vec![1], "wall"),
            // the mesh history has no state look-up: the forces tell
            Geometry::ParticleMesh | Geometry::ParticlePenetrometer(_) => (1, vec![1], ""),
        };
        let mut trace = Trace::default();
        // one trace request per stretch between cementations
        let mut start = 0;
        while start < motion.len() {
            let end = motion[start + 1..]
                .iter()
                .position(|s| s.cement_before)
                .map(|p| p + start + 1)
                .unwrap_or(motion.len());
            if motion[start].cement_before {
                w.cement(true)?;
            }
            let xs: Vec<f64> = motion[start..end].iter().flat_map(|s| s.x).collect();
            let vs: Vec<f64> = motion[start..end].iter().flat_map(|s| s.v).collect();
            let ws: Vec<f64> = motion[start..end].iter().flat_map(|s| s.w).collect();
            let rows = w.trace(move_tag, &xs, &vs, &ws, &record, wall_fix)?;
            let (f, x, tq, st) = (rows.f, rows.x, rows.torque, rows.state);
            let nrec = record.len();
            for k in 0..(end - start) {
                let fm = [f[3 * nrec * k], f[3 * nrec * k + 1], f[3 * nrec * k + 2]];
                trace
                    .torque
                    .push([tq[3 * nrec * k], tq[3 * nrec * k + 1], tq[3 * nrec * k + 2]]);
                let xm = [x[3 * nrec * k], x[3 * nrec * k + 1], x[3 * nrec * k + 2]];
                // en from the moving body towards the fixed one
                let (delta, en) = match self.geometry {
                    Geometry::ParticleParticle => {
                        let xi = [
                            x[3 * nrec * k + 3],
                            x[3 * nrec * k + 4],
                            x[3 * nrec * k + 5],
                        ];
                        let d = [xi[0] - xm[0], xi[1] - xm[1], xi[2] - xm[2]];
                        let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                        (self.r_i + self.r_j - r, [d[0] / r, d[1] / r, d[2] / r])
                    }
                    g => {
                        let (p, n, _) = wall_frame(g).expect("a wall");
                        (
                            self.r_j - dot([xm[0] - p[0], xm[1] - p[1], xm[2] - p[2]], n),
                            [-n[0], -n[1], -n[2]],
                        )
                    }
                };
                // force on the moving body is -Fn en_(fixed->moving)... = +Fn along -en here
                let fn_m = fm[0] * en[0] + fm[1] * en[1] + fm[2] * en[2];
                trace.delta.push(delta);
                trace.f_normal.push(-fn_m);
                trace.f_tangential.push([
                    fm[0] - fn_m * en[0],
                    fm[1] - fn_m * en[1],
                    fm[2] - fn_m * en[2],
                ]);
                trace.state.push(st[k]);
            }
            start = end;
        }
        w.close()?;
        Ok(trace)
    }

    /// The same history evaluated by an independent Rust implementation of the contact law
    /// (DESIGN.md section 2 and the state machine), from the prescribed kinematics.
    pub fn reference(&self) -> Trace {
        let m = &self.material;
        let (y, g, w) = (y_eff(m), g_eff(m), m.surface_energy);
        let r = self.r_eff();
        let mass = match self.geometry {
            Geometry::ParticleParticle => {
                let (mi, mj) = (self.mass(self.r_i), self.mass(self.r_j));
                mi * mj / (mi + mj)
            }
            _ => self.mass(self.r_j),
        };
        let le = m.restitution.ln();
        let beta = le / (le * le + PI * PI).sqrt();
        let sq56 = (5.0f64 / 6.0).sqrt();
        let (delta_d, delta_c) = self.delta_d_c();
        let mut state = 0i32;
        let mut a_prev = 0.0;
        let mut xi = [0.0f64; 3];
        let mut cemented = false;
        let mut out = Trace::default();
        for s in self.motion() {
            if s.cement_before {
                cemented = true;
            }
            // geometry, normal n from the moving body to the fixed one
            let (delta, n, vrel) = match self.geometry {
                Geometry::ParticleParticle => {
                    let d = [-s.x[0], -s.x[1], -s.x[2]];
                    let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                    (
                        self.r_i + self.r_j - dist,
                        [d[0] / dist, d[1] / dist, d[2] / dist],
                        s.v,
                    )
                }
                g => {
                    let (p, n, _) = wall_frame(g).expect("a wall");
                    let h = dot([s.x[0] - p[0], s.x[1] - p[1], s.x[2] - p[2]], n);
                    (self.r_j - h, [-n[0], -n[1], -n[2]], s.v)
                }
            };
            // relative velocity of the moving body w.r.t. the fixed one; approach: vn > 0
            let vn = vrel[0] * n[0] + vrel[1] * n[1] + vrel[2] * n[2];
            let vt = [
                vrel[0] - vn * n[0],
                vrel[1] - vn * n[1],
                vrel[2] - vn * n[2],
            ];
            if state == 1 && cemented {
                state = 2;
            }
            if state == 0 && delta >= 0.0 {
                state = if cemented || w <= 0.0 { 3 } else { 1 };
            }
            let mut active = state != 0;
            let (mut a, mut f_el, mut f_lim) = (0.0, 0.0, 0.0);
            if active {
                if state == 3 || w <= 0.0 {
                    if delta < 0.0 {
                        active = false;
                    } else {
                        a = (r * delta).sqrt();
                        f_el = 4.0 / 3.0 * y * a * a * a / r;
                        f_lim = f_el.abs();
                    }
                } else {
                    let brk = if state == 2 { delta_c } else { delta_d };
                    if delta < brk {
                        active = false;
                    } else {
                        a = jkr_contact_radius(delta, r, y, w, a_prev);
                        f_el =
                            4.0 * y * a * a * a / (3.0 * r) - (8.0 * PI * w * y * a * a * a).sqrt();
                        f_lim = (f_el + 3.0 * PI * w * r).abs();
                    }
                }
            }
            if !active {
                state = 0;
                a_prev = 0.0;
                xi = [0.0; 3];
                out.delta.push(delta);
                out.f_normal.push(0.0);
                out.f_tangential.push([0.0; 3]);
                out.state.push(0);
                continue;
            }
            a_prev = a;
            // damping: the approach speed of the moving body is vn; F_damp = gamma_n * vn
            let gamma_n = -2.0 * sq56 * beta * (2.0 * y * a * mass).sqrt();
            let f_n = f_el + gamma_n * vn;
            // tangential spring: keep magnitude on the tangent plane, integrate, Coulomb limit
            let kt = 8.0 * g * a;
            let gamma_t = -2.0 * sq56 * beta * (kt * mass).sqrt();
            let mag = norm(xi);
            let xn = dot(xi, n);
            let mut p = [xi[0] - xn * n[0], xi[1] - xn * n[1], xi[2] - xn * n[2]];
            let mp = norm(p);
            if mp > 0.0 {
                p = [p[0] * mag / mp, p[1] * mag / mp, p[2] * mag / mp];
            }
            // v_t of the moving body relative to the fixed one
            xi = [
                p[0] + vt[0] * self.dt,
                p[1] + vt[1] * self.dt,
                p[2] + vt[2] * self.dt,
            ];
            let fs = [-kt * xi[0], -kt * xi[1], -kt * xi[2]];
            let fs_mag = norm(fs);
            let ft = if fs_mag > m.friction * f_lim {
                let ratio = if fs_mag > 0.0 {
                    m.friction * f_lim / fs_mag
                } else {
                    0.0
                };
                let ft = [fs[0] * ratio, fs[1] * ratio, fs[2] * ratio];
                if kt > 0.0 {
                    xi = [-ft[0] / kt, -ft[1] / kt, -ft[2] / kt];
                }
                ft
            } else {
                [
                    fs[0] - gamma_t * vt[0],
                    fs[1] - gamma_t * vt[1],
                    fs[2] - gamma_t * vt[2],
                ]
            };
            out.delta.push(delta);
            out.f_normal.push(f_n);
            out.f_tangential.push(ft);
            out.state.push(state);
        }
        out
    }
}

/// ASCII STL of the square [-h, h]^2 in the plane z = 0, normal +z, as two triangles.
fn plane_stl(h: f64) -> String {
    let tri = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        format!(
            "facet normal 0 0 1\nouter loop\nvertex {:e} {:e} 0\nvertex {:e} {:e} 0\nvertex {:e} {:e} 0\nendloop\nendfacet\n",
            a[0], a[1], b[0], b[1], c[0], c[1]
        )
    };
    format!(
        "solid plane\n{}{}endsolid plane\n",
        tri([-h, -h], [h, -h], [h, h]),
        tri([-h, -h], [h, h], [-h, h])
    )
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Contact radius on the stable JKR branch (a >= a_D) for delta >= delta_D: Newton on
/// f(s) = s^4/R - c s - delta with s = sqrt(a), c = sqrt(2 pi w / Y), from the right.
pub fn jkr_contact_radius(delta: f64, r: f64, y: f64, w: f64, a_guess: f64) -> f64 {
    let c = (2.0 * PI * w / y).sqrt();
    let s_d = (PI * w * r * r / (8.0 * y)).cbrt().sqrt();
    let f = |s: f64| s.powi(4) / r - c * s - delta;
    let sg = a_guess.max(0.0).sqrt();
    let mut s = if sg >= s_d && f(sg) >= 0.0 {
        sg
    } else {
        ((r * delta.max(0.0)).sqrt().sqrt() + (r * c).cbrt()).max(s_d)
    };
    for _ in 0..100 {
        let df = 4.0 * s * s * s / r - c;
        if df <= 0.0 {
            break;
        }
        let step = f(s) / df;
        let s_new = s - step;
        if s_new >= s || s_new < s_d {
            if s_new < s_d {
                s = s_d;
            }
            break;
        }
        s = s_new;
        if step <= 1e-16 * s {
            break;
        }
    }
    s * s
}

/// How far two traces are apart.
#[derive(Clone, Debug)]
pub struct Comparison {
    pub name: String,
    pub steps: usize,
    /// max |F_n,a - F_n,b| / max |F_n,b|
    pub normal_rel: f64,
    /// max |F_t,a - F_t,b| / max |F_t,b|
    pub tangential_rel: f64,
    /// steps whose contact state differs
    pub state_mismatches: usize,
    /// max |delta_a - delta_b| [m]
    pub delta_abs: f64,
    /// max |T_a - T_b| / max |T_b| on the moving body (0 where a side has no torques)
    pub torque_rel: f64,
}

impl Comparison {
    pub fn passes(&self, tol: f64) -> bool {
        self.normal_rel <= tol
            && self.tangential_rel <= tol
            && self.torque_rel <= tol
            && self.state_mismatches == 0
    }
}

/// Compares `a` (e.g. LIGGGHTS) with `b` (the reference or the native kernel).
pub fn compare(name: &str, a: &Trace, b: &Trace) -> Comparison {
    let n = a.delta.len().min(b.delta.len());
    let fmax = b.f_normal.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let tmax = b.f_tangential.iter().fold(0.0f64, |m, x| m.max(norm(*x)));
    let mut c = Comparison {
        name: name.to_string(),
        steps: n,
        normal_rel: 0.0,
        tangential_rel: 0.0,
        state_mismatches: a.delta.len().abs_diff(b.delta.len()),
        delta_abs: 0.0,
        torque_rel: 0.0,
    };
    let qmax = b.torque.iter().fold(0.0f64, |m, x| m.max(norm(*x)));
    for (ta, tb) in a.torque.iter().zip(&b.torque) {
        let d = [ta[0] - tb[0], ta[1] - tb[1], ta[2] - tb[2]];
        c.torque_rel = c.torque_rel.max(norm(d) / qmax.max(f64::MIN_POSITIVE));
    }
    for k in 0..n {
        c.normal_rel = c
            .normal_rel
            .max((a.f_normal[k] - b.f_normal[k]).abs() / fmax.max(f64::MIN_POSITIVE));
        let dt = [
            a.f_tangential[k][0] - b.f_tangential[k][0],
            a.f_tangential[k][1] - b.f_tangential[k][1],
            a.f_tangential[k][2] - b.f_tangential[k][2],
        ];
        c.tangential_rel = c.tangential_rel.max(norm(dt) / tmax.max(f64::MIN_POSITIVE));
        c.delta_abs = c.delta_abs.max((a.delta[k] - b.delta[k]).abs());
        if a.state[k] >= 0 && b.state[k] >= 0 && a.state[k] != b.state[k] {
            c.state_mismatches += 1;
        }
    }
    c
}

/// Runs the standard set in LIGGGHTS and against the Rust reference; logs in `dir`.
pub fn validate(dir: &Path) -> Result<Vec<(TwoParticleCase, Trace, Comparison)>> {
    TwoParticleCase::standard_set()
        .into_iter()
        .map(|case| {
            let lig = case.run_liggghts(dir)?;
            let reference = case.reference();
            let cmp = compare(&case.name, &lig, &reference);
            Ok((case, lig, cmp))
        })
        .collect()
}

/// The table `grit validate liggghts` prints for [`validate`]'s results, and whether all
/// pass at `tol`.
pub fn table(results: &[(TwoParticleCase, Trace, Comparison)], tol: f64) -> (String, bool) {
    let mut s = format!(
        "{:<10} {:>6} {:>12} {:>12} {:>8}  {}\n",
        "case", "steps", "normal rel", "tangent rel", "states", "result"
    );
    let mut ok = true;
    for (_, _, c) in results {
        let pass = c.passes(tol);
        ok &= pass;
        s += &format!(
            "{:<10} {:>6} {:>12.2e} {:>12.2e} {:>8}  {}\n",
            c.name,
            c.steps,
            c.normal_rel,
            c.tangential_rel,
            c.state_mismatches,
            if pass { "ok" } else { "FAIL" }
        );
    }
    (s, ok)
}

impl TwoParticleCase {
    /// The native kernel's case of this history: the same bodies and material, no gravity,
    /// walls adhesive like the LIGGGHTS deck's (one atom type for particles and walls).
    pub fn native_case(&self) -> crate::case::Case {
        let m = &self.material;
        let first = self.motion()[0];
        let (container, list) = match self.geometry {
            Geometry::ParticleParticle => (
                "kind = \"none\"".to_string(),
                format!(
                    "{{ position = [0.0, 0.0, 0.0], radius = {:e} }},\n{{ position = [{:e}, {:e}, {:e}], radius = {:e} }}",
                    self.r_i, first.x[0], first.x[1], first.x[2], self.r_j
                ),
            ),
            Geometry::ParticlePenetrometer(_) => (
                "kind = \"none\"".to_string(),
                format!("{{ position = [{:e}, {:e}, {:e}], radius = {:e} }}", first.x[0], first.x[1], first.x[2], self.r_j),
            ),
            Geometry::ParticleWall | Geometry::ParticleMesh => {
                let e = 20.0 * self.r_j;
                (
                    format!("kind = \"box\"\nmin = [{:e}, {:e}, 0.0]\nmax = [{e:e}, {e:e}, {:e}]", -e, -e, 2.0 * e),
                    format!("{{ position = [{:e}, {:e}, {:e}], radius = {:e} }}", first.x[0], first.x[1], first.x[2], self.r_j),
                )
            }
        };
        let text = format!(
            "[case]\nname = \"two-particle-{}\"\n[material]\nyoungs_modulus = {:e}\npoisson_ratio = {}\ndensity = {:e}\nrestitution = {}\nfriction = {}\nsurface_energy = {:e}\n\
             [particles]\nlist = [\n{list}\n]\n[container]\n{container}\n[dem]\ndt = {:e}\ngravity = [0.0, 0.0, 0.0]\nwall_adhesion = true\n[[stages]]\nkind = \"run\"\nsteps = 1\n",
            self.name, m.youngs_modulus, m.poisson_ratio, m.density, m.restitution, m.friction, m.surface_energy, self.dt
        );
        crate::case::Case::from_toml(&text, "two_particle::native_case")
            .expect("valid two-particle case")
    }

    /// The same prescribed history through grit's native kernel: every step the moving body
    /// is put at its position with its velocity (as the worker does in LIGGGHTS) and
    /// `NativeDem::compute_forces` evaluates the contact once, with the contact history.
    /// The native wall history is internal, so wall states are -1 (not compared); the
    /// forces tell.
    pub fn run_native(&self) -> Result<Trace> {
        let case = self.native_case();
        let (mut dem, _, _) = crate::setup::native_from_case(&case)?;
        if let Geometry::ParticlePenetrometer(_) = self.geometry {
            dem.walls.penetrometer = Some(crate::dem::walls::Penetrometer {
                inradius: PEN_INRADIUS,
                tip_length: PEN_TIP,
                apex_z: PEN_APEX_Z,
                v: 0.0,
            });
        }
        dem.advance(0)?;
        let pair = self.geometry == Geometry::ParticleParticle;
        let moving_id = if pair { 1 } else { 0 };
        let mut trace = Trace::default();
        for s in self.motion() {
            if s.cement_before {
                dem.cement()?;
            }
            let p = &mut dem.particles;
            let m =
                p.id.iter()
                    .position(|&q| q == moving_id)
                    .expect("moving body");
            p.x[m] = s.x;
            p.v[m] = s.v;
            p.omega[m] = s.w;
            if pair {
                let i = p.id.iter().position(|&q| q == 0).expect("fixed body");
                p.x[i] = [0.0; 3];
                p.v[i] = [0.0; 3];
                p.omega[i] = [0.0; 3];
            }
            dem.compute_forces();
            let p = &dem.particles;
            let m =
                p.id.iter()
                    .position(|&q| q == moving_id)
                    .expect("moving body");
            let (xm, fm) = (p.x[m], p.f[m]);
            trace.torque.push(p.torque[m]);
            let (delta, en) = if pair {
                let i = p.id.iter().position(|&q| q == 0).expect("fixed body");
                let d = [p.x[i][0] - xm[0], p.x[i][1] - xm[1], p.x[i][2] - xm[2]];
                let r = norm(d);
                (self.r_i + self.r_j - r, [d[0] / r, d[1] / r, d[2] / r])
            } else {
                let (p, n, _) = wall_frame(self.geometry).expect("a wall");
                (
                    self.r_j - dot([xm[0] - p[0], xm[1] - p[1], xm[2] - p[2]], n),
                    [-n[0], -n[1], -n[2]],
                )
            };
            let fn_m = dot(fm, en);
            trace.delta.push(delta);
            trace.f_normal.push(-fn_m);
            trace.f_tangential.push([
                fm[0] - fn_m * en[0],
                fm[1] - fn_m * en[1],
                fm[2] - fn_m * en[2],
            ]);
            let state = if pair {
                match dem.pair_state(0, 1).map(|(_, h)| h.state) {
                    Some(crate::dem::contact::ContactState::Adhesive) => 1,
                    Some(crate::dem::contact::ContactState::Bond) => 2,
                    Some(crate::dem::contact::ContactState::Hertz) => 3,
                    _ => 0,
                }
            } else {
                -1
            };
            trace.state.push(state);
        }
        Ok(trace)
    }
}
