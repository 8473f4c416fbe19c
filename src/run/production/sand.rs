//! The produced sand (thesis Ch. 6): the particles in the produced zone above the top surface,
//! the ones deleted above `delete_height`, and the counts of sand.csv.
use super::Production;
use crate::dem::{DemBackend, Vec3};
use crate::error::Result;
use serde::{Deserialize, Serialize};

/// A deleted (escaped) particle.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Removed {
    pub id: u64,
    pub class: u16,
    pub mass: f64,
    pub time: f64,
}

/// One row of sand.csv.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct SandRow {
    pub time: f64,
    /// In the produced zone now, plus deleted.
    pub produced: usize,
    pub produced_mass: f64,
    pub deleted: usize,
    pub deleted_mass: f64,
    /// Particles that were ever in the produced zone (never drops).
    pub ever_produced: usize,
    pub ever_produced_mass: f64,
    /// Produced count and mass per size class (in the zone plus deleted).
    pub class_count: Vec<usize>,
    pub class_mass: Vec<f64>,
}

impl Production {
    /// Height of the centre above the top surface `z_top` in units of the particle's diameter.
    fn lift(z_top: f64, x: Vec3, r: f64) -> f64 {
        (x[2] - z_top) / (2.0 * r)
    }

    /// Count the produced zone, delete the particles above `delete_height`. Returns whether
    /// a count changed.
    pub(super) fn bookkeeping(&mut self, dem: &mut dyn DemBackend) -> Result<bool> {
        let z_top = Self::z_wall(dem);
        let (x, r, id, class, m) = (
            dem.positions(),
            dem.radii(),
            dem.ids(),
            dem.classes(),
            dem.masses(),
        );
        let n = x.len();
        let mut keep: Option<Vec<bool>> = None;
        let (mut n_zone, mut m_zone) = (0usize, 0.0);
        for i in 0..n {
            let h = Self::lift(z_top, x[i], r[i]);
            if h > self.delete_h {
                keep.get_or_insert_with(|| vec![true; n])[i] = false;
                self.deleted.push(Removed {
                    id: id[i],
                    class: class[i],
                    mass: m[i],
                    time: dem.time(),
                });
                if self.ever.insert(id[i]) {
                    self.ever_mass += m[i];
                }
            } else if h > self.produced_h {
                n_zone += 1;
                m_zone += m[i];
                if self.ever.insert(id[i]) {
                    self.ever_mass += m[i];
                }
            }
        }
        let deleted_now = keep.is_some();
        if let Some(k) = keep {
            dem.remove(&k)?;
        }
        let changed = deleted_now || n_zone != self.zone.0;
        self.zone = (n_zone, m_zone);
        Ok(changed)
    }

    /// The current sand counts.
    pub fn sand_row(&self, dem: &dyn DemBackend) -> SandRow {
        let nc = self.n_classes;
        let mut row = SandRow {
            time: dem.time(),
            class_count: vec![0; nc],
            class_mass: vec![0.0; nc],
            ..Default::default()
        };
        let add = |row: &mut SandRow, class: u16, m: f64| {
            row.produced += 1;
            row.produced_mass += m;
            if (class as usize) < nc {
                row.class_count[class as usize] += 1;
                row.class_mass[class as usize] += m;
            }
        };
        let z_top = Self::z_wall(dem);
        let (x, r, class, m) = (dem.positions(), dem.radii(), dem.classes(), dem.masses());
        for i in 0..x.len() {
            let h = Self::lift(z_top, x[i], r[i]);
            if h > self.produced_h {
                add(&mut row, class[i], m[i]);
            }
        }
        for d in &self.deleted {
            add(&mut row, d.class, d.mass);
            row.deleted += 1;
            row.deleted_mass += d.mass;
        }
        row.ever_produced = self.ever.len();
        row.ever_produced_mass = self.ever_mass;
        row
    }
}
