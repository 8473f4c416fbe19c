//! The sleeping set of the native DEM: particles at rest are not integrated, and a pair of two
//! sleeping particles is not recomputed (its last force stays in the pair buffer, so sleeping
//! neighbours go on feeling each other's frozen forces and stay in equilibrium). As the
//! sleeping islands of Box2D and Bullet, but per particle: a dense cemented sample is one
//! contact island, which would never sleep while any grain of it moves.
//!
//! With threshold speed v_s, K steps and balance ε (`[dem] sleep_speed`, `sleep_steps`,
//! `sleep_balance`), and L = (Σ_c |F_c|²)^½ the load of the particle's contacts (pairs and
//! walls):
//! - a particle falls asleep once |v| < v_s and |ω| r < v_s have held for K consecutive steps
//!   and it is in balance: |F_net| ≤ ε L and 2.5 |T_net| / r ≤ ε L (2.5 |T| / r: the force that
//!   gives the surface the same acceleration, I = 2/5 m r²). A particle with no contact
//!   (L = 0: in free flight) never sleeps. Its v and ω are set to zero: it is held where it
//!   is, and the pairs with its awake neighbours see a body at rest;
//! - it wakes when its net force or torque differs from what it was when it fell asleep by more
//!   than ε L (L as it was then: a neighbour pushing, a moving wall, a change of the fluid
//!   force), or when an awake contact partner or a wall in contact (servo top wall,
//!   penetrometer) moves faster than v_s.
//!
//! The error of holding a particle is that of the force it is held against, |F_net| ≤ 2 ε L
//! while asleep: with contact stiffness k ≈ 1.5 F / δ (Hertz, Eq. 3.8) its position is off
//! its equilibrium by about ε δ, a relative error ε in its contact forces. Every decision is a
//! function of the particle's own state and of its neighbours' state before the step, so
//! results stay bit-identical for any thread count.
use super::Vec3;
use serde::{Deserialize, Serialize};

/// The sleep knob (`[dem] sleep`, `sleep_speed`, `sleep_steps`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SleepParams {
    /// Threshold speed v_s [m/s] on |v| and |ω| r.
    pub speed: f64,
    /// Consecutive calm steps K before a particle falls asleep.
    pub steps: u32,
    /// Balance ε: net force over the load of the contacts below which a calm particle may
    /// sleep, and change of it that wakes a sleeper.
    pub balance: f64,
}

/// What a sleeping particle was held against when it fell asleep, and how long an awake one
/// has been calm.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
struct Rest {
    calm: u32,
    f: Vec3,
    t: Vec3,
    /// ε L when it fell asleep [N].
    tol: f64,
}

/// Particle-steps and pair evaluations, done and skipped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SleepStats {
    /// Particle-steps of the free (not prescribed) particles.
    pub particle_steps: u64,
    /// Of those, steps a particle slept through.
    pub asleep_steps: u64,
    /// Pair evaluations due and those skipped (both particles asleep).
    pub pair_evaluations: u64,
    pub pairs_skipped: u64,
    /// Times a particle fell asleep and was woken.
    pub fell_asleep: u64,
    pub woken: u64,
}

impl SleepStats {
    /// The counts since `before`.
    pub fn since(&self, before: &SleepStats) -> SleepStats {
        SleepStats {
            particle_steps: self.particle_steps - before.particle_steps,
            asleep_steps: self.asleep_steps - before.asleep_steps,
            pair_evaluations: self.pair_evaluations - before.pair_evaluations,
            pairs_skipped: self.pairs_skipped - before.pairs_skipped,
            fell_asleep: self.fell_asleep - before.fell_asleep,
            woken: self.woken - before.woken,
        }
    }
}

/// Per particle: asleep or not, and its rest record (in the particle order of the DEM).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct SleepSet {
    /// None: sleeping off (the arrays stay empty).
    pub params: Option<SleepParams>,
    asleep: Vec<bool>,
    rest: Vec<Rest>,
    n_asleep: usize,
    /// The pair-list build whose forces the pair buffer holds (frozen pairs may keep theirs
    /// only while the list is the one they were computed on).
    out_build: Option<u64>,
    pub stats: SleepStats,
    /// Per particle, awake and faster than v_s (marked before each force pass while someone
    /// sleeps).
    #[serde(skip)]
    moving: Vec<bool>,
}

impl SleepSet {
    pub fn new(params: Option<SleepParams>, n: usize) -> SleepSet {
        let mut s = SleepSet {
            params,
            ..Default::default()
        };
        s.resize(n);
        s
    }

    /// Everyone awake, arrays sized for `n` particles (empty when off).
    fn resize(&mut self, n: usize) {
        let n = if self.params.is_some() { n } else { 0 };
        self.asleep = vec![false; n];
        self.rest = vec![Rest::default(); n];
        self.n_asleep = 0;
        self.out_build = None;
    }

    /// Turn sleeping on or off; every particle starts awake.
    pub fn set(&mut self, params: Option<SleepParams>, n: usize) {
        self.params = params;
        self.resize(n);
    }

    /// Follow a re-sort or removal of the particles (new k = old order[k]).
    pub fn permute(&mut self, order: &[usize]) {
        if self.params.is_none() {
            return;
        }
        self.asleep = order.iter().map(|&i| self.asleep[i]).collect();
        self.rest = order.iter().map(|&i| self.rest[i]).collect();
        self.n_asleep = self.asleep.iter().filter(|&&a| a).count();
    }

    /// Mark the awake particles faster than v_s (before a force pass; nothing while no one
    /// sleeps).
    pub fn mark_moving(&mut self, v: &[Vec3]) {
        let (Some(p), true) = (self.params, self.n_asleep > 0) else {
            return;
        };
        let vs2 = p.speed * p.speed;
        self.moving.clear();
        self.moving.extend(
            v.iter()
                .zip(&self.asleep)
                .map(|(v, &a)| !a && v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > vs2),
        );
    }
    /// The flags of `mark_moving` (meaningful only for the sleepers' partners).
    pub fn moving(&self) -> &[bool] {
        &self.moving
    }

    /// The per-particle flags, empty when sleeping is off.
    pub fn asleep(&self) -> &[bool] {
        &self.asleep
    }
    pub fn n_asleep(&self) -> usize {
        self.n_asleep
    }

    /// Whether the pairs of two sleepers may keep their force from the buffer this pass:
    /// someone sleeps and the buffer was computed on pair-list build `build`.
    pub fn may_freeze(&self, build: u64) -> bool {
        self.n_asleep > 0 && self.out_build == Some(build)
    }

    /// After a pair pass on build `build` with `pairs` pairs of which `skipped` frozen.
    pub fn record_pairs(&mut self, build: u64, pairs: usize, skipped: u64) {
        if self.params.is_some() {
            self.out_build = Some(build);
            self.stats.pair_evaluations += pairs as u64;
            self.stats.pairs_skipped += skipped;
        }
    }

    /// Bytes held per particle.
    pub fn bytes_per_particle(&self) -> usize {
        if self.params.is_some() {
            std::mem::size_of::<bool>() + std::mem::size_of::<Rest>()
        } else {
            0
        }
    }

    /// Whether sleeping particle `i`, now under force `f` and torque `t`, is pushed out of
    /// its rest: |F - F_rest| > ε L_rest or 2.5 |T - T_rest| / r > ε L_rest.
    pub fn pushed(&self, i: usize, f: Vec3, t: Vec3, r: f64) -> bool {
        let q = &self.rest[i];
        let d2 = |a: Vec3, b: Vec3| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
        d2(f, q.f) > q.tol * q.tol || 6.25 * d2(t, q.t) > (q.tol * r).powi(2)
    }

    /// Wake the flagged particles.
    pub fn wake(&mut self, flags: impl Iterator<Item = bool>) {
        for (i, w) in flags.enumerate() {
            if w && self.asleep[i] {
                self.asleep[i] = false;
                self.rest[i].calm = 0;
                self.n_asleep -= 1;
                self.stats.woken += 1;
            }
        }
    }

    /// After a step: count the calm steps of the awake free particles and put to sleep those
    /// calm for K steps and in balance against their contact load `load2` (L², from the
    /// force pass); count the particle-steps.
    #[allow(clippy::too_many_arguments)]
    pub fn after_step(
        &mut self,
        v: &mut [Vec3],
        omega: &mut [Vec3],
        r: &[f64],
        f: &[Vec3],
        t: &[Vec3],
        load2: &[f64],
        fixed: &[bool],
    ) {
        let Some(p) = self.params else {
            return;
        };
        let vs2 = p.speed * p.speed;
        let mut free = 0u64;
        for i in 0..v.len() {
            if fixed[i] {
                continue;
            }
            free += 1;
            if self.asleep[i] {
                continue;
            }
            let q = &mut self.rest[i];
            let (vi, wi) = (v[i], omega[i]);
            let w2 = (wi[0] * wi[0] + wi[1] * wi[1] + wi[2] * wi[2]) * r[i] * r[i];
            if vi[0] * vi[0] + vi[1] * vi[1] + vi[2] * vi[2] < vs2 && w2 < vs2 {
                q.calm += 1;
            } else {
                q.calm = 0;
                continue;
            }
            let tol2 = p.balance * p.balance * load2[i];
            let (fi, ti) = (f[i], t[i]);
            let f2 = fi[0] * fi[0] + fi[1] * fi[1] + fi[2] * fi[2];
            let t2 = ti[0] * ti[0] + ti[1] * ti[1] + ti[2] * ti[2];
            if q.calm >= p.steps && tol2 > 0.0 && f2 <= tol2 && 6.25 * t2 <= tol2 * r[i] * r[i] {
                self.asleep[i] = true;
                *q = Rest {
                    calm: 0,
                    f: fi,
                    t: ti,
                    tol: tol2.sqrt(),
                };
                v[i] = [0.0; 3];
                omega[i] = [0.0; 3];
                self.n_asleep += 1;
                self.stats.fell_asleep += 1;
            }
        }
        self.stats.particle_steps += free;
        self.stats.asleep_steps += self.n_asleep as u64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A particle calm for K - 1 steps stays awake, asleep after the K-th with v = ω = 0 when
    /// in balance (|F| ≤ ε L); one fast step resets the count; out of balance or without
    /// contacts (free flight) it never sleeps; a change of force of more than ε L wakes it,
    /// one of less does not.
    #[test]
    fn falls_asleep_after_k_calm_balanced_steps_and_wakes_on_a_push() {
        let p = SleepParams {
            speed: 1e-3,
            steps: 3,
            balance: 1e-2,
        };
        let (r, load) = ([1e-4], 1e-3);
        let tol = p.balance * load;
        let t = [[0.0; 3]];
        let step = |s: &mut SleepSet, v: Vec3, f: Vec3, load2: f64| {
            let (mut v, mut w) = ([v], [[0.0; 3]]);
            s.after_step(&mut v, &mut w, &r, &[f], &t, &[load2], &[false]);
            v[0]
        };
        let calm = [5e-4, 0.0, 0.0];
        let f = [0.0, 0.0, 0.5 * tol];
        for (load2, f) in [(0.0, f), (load * load, [0.0, 0.0, 1.1 * tol])] {
            let mut s = SleepSet::new(Some(p), 1);
            for _ in 0..10 {
                step(&mut s, calm, f, load2);
            }
            assert_eq!(s.n_asleep(), 0);
        }
        let mut s = SleepSet::new(Some(p), 1);
        let load2 = load * load;
        step(&mut s, calm, f, load2);
        step(&mut s, [2e-3, 0.0, 0.0], f, load2);
        step(&mut s, calm, f, load2);
        step(&mut s, calm, f, load2);
        assert_eq!(s.n_asleep(), 0);
        assert_eq!(step(&mut s, calm, f, load2), [0.0; 3]);
        assert_eq!(s.n_asleep(), 1);
        assert!(!s.pushed(0, [0.0, 0.0, 1.4 * tol], t[0], r[0]));
        assert!(s.pushed(0, [0.0, 0.0, 1.6 * tol], t[0], r[0]));
        s.wake([true].into_iter());
        assert_eq!(
            (s.n_asleep(), s.stats.woken, s.stats.fell_asleep),
            (0, 1, 1)
        );
        assert_eq!(s.stats.particle_steps, 5);
        assert_eq!(s.stats.asleep_steps, 1);
    }
}
