//! Random sequential insertion without overlap (the `generate` stage): particles of each size
//! class placed at random in the container between the bottom and `fill_height`, largest
//! first, rejected on overlap with those already placed.
use crate::error::{GritError, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustc_hash::FxHashMap;

/// Generated particle: class index, centre, radius.
pub type Placed = (u16, [f64; 3], f64);

/// Where the particles go: a cylinder about the z axis or a box, from its bottom up to the
/// fill height.
#[derive(Clone, Copy, Debug)]
pub enum Region {
    Cylinder { diameter: f64 },
    Box { min: [f64; 3], max: [f64; 3] },
}

/// `classes[c] = (radius, count)` placed in `region` up to `fill_height` with the random
/// stream of `seed`.
pub fn generate(
    classes: &[(f64, u64)],
    region: Region,
    seed: u64,
    fill_height: f64,
    max_attempts: u64,
) -> Result<Vec<Placed>> {
    let mut todo: Vec<(u16, f64)> = Vec::new();
    for (c, &(r, n)) in classes.iter().enumerate() {
        todo.extend(std::iter::repeat_n((c as u16, r), n as usize));
    }
    // Largest first; stable so that the order within a class is fixed.
    todo.sort_by(|a, b| b.1.partial_cmp(&a.1).unwrap());
    let r_max = todo.first().map(|t| t.1).unwrap_or(0.0);
    let cell = 2.0 * r_max;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut grid: FxHashMap<(i64, i64, i64), Vec<usize>> = FxHashMap::default();
    let mut placed: Vec<Placed> = Vec::with_capacity(todo.len());
    let key = |x: &[f64; 3]| {
        (
            (x[0] / cell).floor() as i64,
            (x[1] / cell).floor() as i64,
            (x[2] / cell).floor() as i64,
        )
    };
    for (k, &(class, r)) in todo.iter().enumerate() {
        let mut ok = false;
        for _ in 0..max_attempts {
            let x = match region {
                Region::Cylinder { diameter } => {
                    let rc = 0.5 * diameter - r;
                    // Uniform in the disc: sqrt of a uniform radius fraction.
                    let rho = rc * rng.gen::<f64>().sqrt();
                    let phi = rng.gen::<f64>() * std::f64::consts::TAU;
                    [
                        rho * phi.cos(),
                        rho * phi.sin(),
                        r + rng.gen::<f64>() * (fill_height - 2.0 * r),
                    ]
                }
                Region::Box { min, max } => [
                    min[0] + r + rng.gen::<f64>() * (max[0] - min[0] - 2.0 * r),
                    min[1] + r + rng.gen::<f64>() * (max[1] - min[1] - 2.0 * r),
                    min[2] + r + rng.gen::<f64>() * (fill_height - min[2] - 2.0 * r),
                ],
            };
            let c = key(&x);
            let mut free = true;
            'search: for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        if let Some(list) = grid.get(&(c.0 + dx, c.1 + dy, c.2 + dz)) {
                            for &q in list {
                                let (_, y, rq) = placed[q];
                                let d = [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
                                if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < (r + rq) * (r + rq) {
                                    free = false;
                                    break 'search;
                                }
                            }
                        }
                    }
                }
            }
            if free {
                grid.entry(c).or_default().push(placed.len());
                placed.push((class, x, r));
                ok = true;
                break;
            }
        }
        if !ok {
            let solid: f64 = todo
                .iter()
                .map(|t| 4.0 / 3.0 * std::f64::consts::PI * t.1.powi(3))
                .sum();
            return Err(GritError::invalid(
                "stages[0].fill_height",
                fill_height,
                format!(
                    "placed only {k} of {} particles in {max_attempts} attempts each (solid volume {solid:.3e} m^3); raise fill_height (random insertion jams near 35 % solid fraction) or max_attempts",
                    todo.len()
                ),
            ));
        }
    }
    Ok(placed)
}
