//! Broad phase: cell list and Verlet pair list with skin. The particles are re-sorted by
//! cell at every rebuild (memory locality); contact histories follow their pair by id.
use super::contact::{ContactHistory, ContactState};
use super::particles::ParticleSet;
use super::Vec3;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

/// Half pair list (i < j in the current particle order) with the contact history of each pair,
/// and both incidence lists for the force gather.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct PairList {
    pub i: Vec<u32>,
    pub j: Vec<u32>,
    pub hist: Vec<ContactHistory>,
    /// Pairs with first particle i: row_start[i]..row_start[i+1].
    pub row_start: Vec<u32>,
    /// Pairs with second particle j: col_pairs[col_start[j]..col_start[j+1]].
    pub col_start: Vec<u32>,
    pub col_pairs: Vec<u32>,
    /// Positions at the last build.
    x_build: Vec<Vec3>,
    /// Skin [m].
    pub skin: f64,
    pub builds: u64,
}

fn key(a: u64, b: u64) -> (u64, u64) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

impl PairList {
    pub fn new(skin: f64) -> Self {
        PairList {
            skin,
            ..Default::default()
        }
    }

    /// True when some particle has moved more than half the skin since the last build.
    pub fn needs_rebuild(&self, x: &[Vec3]) -> bool {
        if self.x_build.len() != x.len() {
            return true;
        }
        let lim = 0.25 * self.skin * self.skin;
        x.par_iter()
            .zip(self.x_build.par_iter())
            .with_min_len(4096)
            .any(|(a, b)| {
                let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
                d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > lim
            })
    }

    /// Contact histories of the pairs in contact, keyed by particle ids.
    pub fn harvest(&self, p: &ParticleSet) -> FxHashMap<(u64, u64), ContactHistory> {
        let mut map = FxHashMap::default();
        for k in 0..self.i.len() {
            let h = self.hist[k];
            if h.state != ContactState::Open {
                map.insert(key(p.id[self.i[k] as usize], p.id[self.j[k] as usize]), h);
            }
        }
        map
    }

    /// Rebuild: sort the particles by cell (returns the permutation applied, new k = old
    /// order[k]), then find every pair closer than r_i + r_j + skin.
    pub fn rebuild(&mut self, p: &mut ParticleSet) -> Vec<usize> {
        let old = self.harvest(p);
        self.rebuild_from(p, &old)
    }

    /// Rebuild with contact histories harvested earlier (before particles were removed).
    pub fn rebuild_from(
        &mut self,
        p: &mut ParticleSet,
        old: &FxHashMap<(u64, u64), ContactHistory>,
    ) -> Vec<usize> {
        let n = p.len();
        let r_max = p.r.iter().cloned().fold(0.0, f64::max);
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for x in &p.x {
            for k in 0..3 {
                lo[k] = lo[k].min(x[k]);
                hi[k] = hi[k].max(x[k]);
            }
        }
        let mut cell = 2.0 * r_max + self.skin;
        let dims = |c: f64| -> [usize; 3] {
            let mut d = [1usize; 3];
            for k in 0..3 {
                d[k] = (((hi[k] - lo[k]) / c).floor() as usize + 1).max(1);
            }
            d
        };
        let mut nd = dims(cell);
        // Sparse clouds: grow the cells so that the grid stays within a few cells per particle.
        while (nd[0] * nd[1] * nd[2]) as f64 > 8.0 * n.max(1) as f64 + 64.0 {
            cell *= 1.5;
            nd = dims(cell);
        }
        let inv = 1.0 / cell;
        let cell_of = |x: &Vec3| -> [usize; 3] {
            let mut c = [0usize; 3];
            for k in 0..3 {
                c[k] = (((x[k] - lo[k]) * inv) as usize).min(nd[k] - 1);
            }
            c
        };
        // Cells are numbered with the axis of most cells slowest and the one of fewest
        // fastest: the pairs of a particle then reach the fewest cells ahead (for a flat
        // sample, a column of cells rather than a whole layer), so the second particle's
        // data and the gather's column records are more often still in cache.
        let mut axes = [0usize, 1, 2];
        axes.sort_by_key(|&k| std::cmp::Reverse(nd[k]));
        let [slow, mid, fast] = axes;
        let lin = |c: [usize; 3]| (c[slow] * nd[mid] + c[mid]) * nd[fast] + c[fast];
        let mut order: Vec<usize> = (0..n).collect();
        let keys: Vec<usize> = p.x.iter().map(|x| lin(cell_of(x))).collect();
        order.sort_unstable_by_key(|&i| (keys[i], i));
        p.permute(&order);

        let ncell = nd[0] * nd[1] * nd[2];
        let mut start = vec![0u32; ncell + 1];
        let cells: Vec<[usize; 3]> = p.x.iter().map(cell_of).collect();
        for c in &cells {
            start[lin(*c) + 1] += 1;
        }
        for c in 0..ncell {
            start[c + 1] += start[c];
        }
        let skin = self.skin;
        let (x, r) = (&p.x, &p.r);
        let rows: Vec<Vec<u32>> = (0..n)
            .into_par_iter()
            .with_min_len(512)
            .map(|i| {
                let ci = cells[i];
                let mut row = Vec::new();
                for dz in -1i64..=1 {
                    for dy in -1i64..=1 {
                        for dx in -1i64..=1 {
                            let c = [ci[0] as i64 + dx, ci[1] as i64 + dy, ci[2] as i64 + dz];
                            if (0..3).any(|k| c[k] < 0 || c[k] >= nd[k] as i64) {
                                continue;
                            }
                            let l = lin([c[0] as usize, c[1] as usize, c[2] as usize]);
                            for j in start[l] as usize..start[l + 1] as usize {
                                if j <= i {
                                    continue;
                                }
                                let d = [x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]];
                                let cut = r[i] + r[j] + skin;
                                if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut {
                                    row.push(j as u32);
                                }
                            }
                        }
                    }
                }
                row.sort_unstable();
                row
            })
            .collect();

        self.i.clear();
        self.j.clear();
        self.row_start.clear();
        self.row_start.push(0);
        for (i, row) in rows.iter().enumerate() {
            for &j in row {
                self.i.push(i as u32);
                self.j.push(j);
            }
            self.row_start.push(self.i.len() as u32);
        }
        let ids = &p.id;
        self.hist = self
            .i
            .iter()
            .zip(&self.j)
            .map(|(&a, &b)| {
                old.get(&key(ids[a as usize], ids[b as usize]))
                    .copied()
                    .unwrap_or_default()
            })
            .collect();
        // Transposed incidence (pairs where the particle is second), in pair order.
        self.col_start = vec![0; n + 1];
        for &b in &self.j {
            self.col_start[b as usize + 1] += 1;
        }
        for k in 0..n {
            self.col_start[k + 1] += self.col_start[k];
        }
        let mut fill = self.col_start.clone();
        self.col_pairs = vec![0; self.j.len()];
        for (k, &b) in self.j.iter().enumerate() {
            self.col_pairs[fill[b as usize] as usize] = k as u32;
            fill[b as usize] += 1;
        }
        self.x_build = p.x.clone();
        self.builds += 1;
        order
    }

    pub fn len(&self) -> usize {
        self.i.len()
    }
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pair list holds exactly the pairs closer than r_i + r_j + skin (checked against
    /// all N^2 pairs, an independent brute force), whatever the particle order.
    #[test]
    fn pair_list_matches_brute_force() {
        let mut p = ParticleSet::default();
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for id in 0..2000 {
            let x = [3e-3 * rnd(), 2e-3 * rnd(), 1e-3 * rnd()];
            p.push(
                id,
                0,
                x,
                [0.0; 3],
                [0.0; 3],
                5e-5 + 5e-5 * rnd(),
                2500.0,
                false,
            );
        }
        let mut list = PairList::new(2e-5);
        list.rebuild(&mut p);
        let mut got: Vec<(u64, u64)> = (0..list.len())
            .map(|k| key(p.id[list.i[k] as usize], p.id[list.j[k] as usize]))
            .collect();
        got.sort_unstable();
        let mut want = Vec::new();
        for a in 0..p.len() {
            for b in a + 1..p.len() {
                let d: f64 = (0..3).map(|k| (p.x[a][k] - p.x[b][k]).powi(2)).sum();
                let cut = p.r[a] + p.r[b] + list.skin;
                if d < cut * cut {
                    want.push(key(p.id[a], p.id[b]));
                }
            }
        }
        want.sort_unstable();
        assert!(!want.is_empty());
        assert_eq!(got, want);
        for k in 0..list.len() {
            assert!(list.i[k] < list.j[k]);
        }
    }
}
