//! Building the native DEM of a case: particles (generated or listed), walls, contact laws.
use crate::case::{Case, Container, Stage};
use crate::dem::generate::{generate, Region};
use crate::dem::params::TimeStep;
use crate::dem::particles::ParticleSet;
use crate::dem::walls::{Side, TopWall, Walls};
use crate::dem::NativeDem;
use crate::error::{GritError, Result};
use std::f64::consts::PI;

/// The sample geometry used by the post-processing.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// Radius of the rings' outer edge [m] (cylinder radius; half the smaller box side).
    pub radius: f64,
    /// Cross-section area under the top wall [m^2].
    pub area: f64,
    pub z_bottom: f64,
}

pub fn native_from_case(case: &Case) -> Result<(NativeDem, TimeStep, Sample)> {
    let ts = case.time_step()?;
    let particles = particles_from_case(case)?;
    let (walls, sample) = walls_from_case(case);
    let m = &case.material;
    let law = m.contact_law();
    let mut wall_law = law;
    if !case.dem.wall_adhesion {
        wall_law.w = 0.0;
    }
    let skin = case.dem.skin * case.min_radius();
    let mut dem = NativeDem::new(
        particles,
        law,
        wall_law,
        walls,
        case.dem.gravity,
        ts.dt,
        skin,
    );
    dem.set_sleep(case.dem.sleep_params());
    Ok((dem, ts, sample))
}

/// The initial particles of a case: generated (first stage `generate`, ids in generation
/// order) or the explicit list. Every backend starts from this state.
pub fn particles_from_case(case: &Case) -> Result<ParticleSet> {
    let m = &case.material;
    let mut particles = ParticleSet::default();
    match case.stages.first() {
        Some(Stage::Generate {
            fill_height,
            max_attempts,
        }) => {
            let region = match &case.container {
                Container::Cylinder { diameter, .. } => Region::Cylinder {
                    diameter: *diameter,
                },
                Container::Box { min, max } => Region::Box {
                    min: *min,
                    max: *max,
                },
                Container::None => {
                    return Err(GritError::invalid(
                        "container.kind",
                        "none",
                        "the generate stage needs a cylinder or box container",
                    ))
                }
            };
            let classes: Vec<(f64, u64)> = case
                .particles
                .classes
                .iter()
                .zip(case.class_counts())
                .map(|(c, n)| (0.5 * c.diameter, n))
                .collect();
            let placed = generate(
                &classes,
                region,
                case.case.seed,
                *fill_height,
                *max_attempts,
            )?;
            for (k, (class, x, r)) in placed.into_iter().enumerate() {
                particles.push(k as u64, class, x, [0.0; 3], [0.0; 3], r, m.density, false);
            }
        }
        _ => {
            for (k, s) in case.particles.list.iter().enumerate() {
                particles.push(
                    k as u64,
                    u16::MAX,
                    s.position,
                    s.initial_velocity(),
                    s.angular_velocity,
                    s.radius,
                    m.density,
                    s.prescribed(),
                );
            }
        }
    }
    Ok(particles)
}

/// The container walls of a case (top wall at rest, no penetrometer) and the sample geometry.
pub fn walls_from_case(case: &Case) -> (Walls, Sample) {
    match &case.container {
        Container::Cylinder { diameter, height } => {
            let r = 0.5 * diameter;
            (
                Walls {
                    bottom: Some(0.0),
                    top: Some(TopWall {
                        z: *height,
                        v: 0.0,
                        hole_radius: 0.0,
                    }),
                    side: Side::Cylinder { radius: r },
                    penetrometer: None,
                },
                Sample {
                    radius: r,
                    area: PI * r * r,
                    z_bottom: 0.0,
                },
            )
        }
        Container::Box { min, max } => (
            Walls {
                bottom: Some(min[2]),
                top: Some(TopWall {
                    z: max[2],
                    v: 0.0,
                    hole_radius: 0.0,
                }),
                side: Side::Box {
                    min: [min[0], min[1]],
                    max: [max[0], max[1]],
                },
                penetrometer: None,
            },
            Sample {
                radius: 0.5 * (max[0] - min[0]).min(max[1] - min[1]),
                area: (max[0] - min[0]) * (max[1] - min[1]),
                z_bottom: min[2],
            },
        ),
        Container::None => (
            Walls {
                bottom: None,
                top: None,
                side: Side::None,
                penetrometer: None,
            },
            Sample {
                radius: 0.0,
                area: 0.0,
                z_bottom: 0.0,
            },
        ),
    }
}
