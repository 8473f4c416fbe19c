//! The per-particle gather of the native kernel: gravity and the external force, the pair
//! forces of the buffer in a fixed order (the particle's rows, then its columns) and its wall
//! contacts, summed per particle. The sums run over blocks of consecutive particles, each in
//! a plain loop; on x86-64 CPUs with AVX the block runs a copy compiled for AVX (the pair
//! buffer's records are four-lane, so a record is two vector loads and adds, with the same
//! IEEE operations in the same order: bit-identical results).
use super::contact::{ContactHistory, ContactLaw, ContactState, Kinematics};
use super::neighbor::PairList;
use super::pair_force::PairOut;
use super::sleep::SleepSet;
use super::wall_history::{WallBlock, WallHistories};
use super::walls::{self, Walls};
use super::Vec3;
use crate::vec3::{cross, dot, scale};
use rayon::prelude::*;

/// What the gather reads.
pub(super) struct Inputs<'a> {
    pub out: &'a [PairOut],
    pub pairs: &'a PairList,
    pub walls: &'a Walls,
    pub wall_law: ContactLaw,
    pub gravity: Vec3,
    /// How far apart a wall still counts [m].
    pub reach: f64,
    pub slots: &'a [usize],
    pub sleep: &'a SleepSet,
    pub x: &'a [Vec3],
    pub v: &'a [Vec3],
    pub omega: &'a [Vec3],
    pub r: &'a [f64],
    pub m: &'a [f64],
    pub f_ext: &'a [Vec3],
    /// β and U of the drag evaluated at every step (empty: none).
    pub drag_beta: &'a [f64],
    pub drag_u: &'a [Vec3],
    pub dt: f64,
}

/// One particle's share of the pass-wide results.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Sums {
    /// Vertical force on the top wall and on the penetrometer [N].
    pub top: f64,
    pub penetrometer: f64,
    /// An asleep particle that must wake.
    pub wake: bool,
    /// L² of its contact forces (sleeping on only).
    pub load2: f64,
}

/// Particles per block of the gather.
const BLOCK: usize = 1024;

/// Forces and torques of every particle into `f` and `torque`; advances the wall histories.
pub(super) fn run(
    inp: &Inputs,
    f: &mut [Vec3],
    torque: &mut [Vec3],
    wall_hist: &mut WallHistories,
    sums: &mut [Sums],
) {
    let track = inp.sleep.params.is_some();
    f.par_chunks_mut(BLOCK)
        .zip(torque.par_chunks_mut(BLOCK))
        .zip(wall_hist.blocks_mut(BLOCK))
        .zip(sums.par_chunks_mut(BLOCK))
        .enumerate()
        .for_each(|(b, (((f, t), w), s))| {
            let block = Block {
                start: b * BLOCK,
                f,
                t,
                w,
                s,
            };
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the CPU has AVX.
                return unsafe { block_avx(inp, block, track) };
            }
            block_portable(inp, block, track)
        });
}

/// A block of consecutive particles from `start` on.
struct Block<'a> {
    start: usize,
    f: &'a mut [Vec3],
    t: &'a mut [Vec3],
    /// The particles' wall histories (src/dem/wall_history.rs).
    w: WallBlock<'a>,
    s: &'a mut [Sums],
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn block_avx(inp: &Inputs, b: Block, track: bool) {
    block_portable(inp, b, track)
}

#[inline(always)]
fn block_portable(inp: &Inputs, b: Block, track: bool) {
    match (track, inp.drag_beta.is_empty()) {
        (true, true) => block_of::<true, false>(inp, b),
        (true, false) => block_of::<true, true>(inp, b),
        (false, true) => block_of::<false, false>(inp, b),
        (false, false) => block_of::<false, true>(inp, b),
    }
}

/// The block's particles; `TRACK`: the sleeping set is on (contact loads and wake-ups);
/// `DRAG`: the drag is evaluated at every step (`drag_beta`, `drag_u`).
#[inline(always)]
fn block_of<const TRACK: bool, const DRAG: bool>(inp: &Inputs, b: Block) {
    let (pairs, out, r) = (inp.pairs, inp.out, inp.r);
    let moving = inp.sleep.moving();
    let asleep = inp.sleep.asleep();
    let v_s2 = inp.sleep.params.map_or(0.0, |s| s.speed * s.speed);
    for (k, (((fi, ti), s), (wall_hist, wc))) in
        b.f.iter_mut()
            .zip(b.t.iter_mut())
            .zip(b.s.iter_mut())
            .zip(b.w.particles())
            .enumerate()
    {
        let i = b.start + k;
        let (ri, mi, mut fe, g) = (r[i], inp.m[i], inp.f_ext[i], inp.gravity);
        if DRAG {
            // The drag with this step's velocity (the half-step one, as the damping's).
            let (b, u, v) = (inp.drag_beta[i], inp.drag_u[i], inp.v[i]);
            for k in 0..3 {
                fe[k] += b * (u[k] - v[k]);
            }
        }
        // Lane 3 of `acc` sums the records' half overlaps and is dropped; lane 3 of `tq`
        // sums zeros.
        let mut acc = [mi * g[0] + fe[0], mi * g[1] + fe[1], mi * g[2] + fe[2], 0.0];
        let mut tq = [0.0; 4];
        // The contact load of the sleep balance (src/dem/sleep.rs), and whether a wall or an
        // awake partner in contact (the pair gave a force) moves faster than v_s.
        let mut load2 = 0.0;
        let sleeping = TRACK && !asleep.is_empty() && asleep[i];
        let mut moved = false;
        let rows = pairs.row_start[i] as usize..pairs.row_start[i + 1] as usize;
        for (o, &j) in out[rows.clone()].iter().zip(&pairs.j[rows]) {
            let l = ri - o.f_hd[3];
            for c in 0..4 {
                acc[c] += o.f_hd[c];
                tq[c] += l * o.m[c];
            }
            if TRACK {
                load2 += o.f_hd[0] * o.f_hd[0] + o.f_hd[1] * o.f_hd[1] + o.f_hd[2] * o.f_hd[2];
                moved |= sleeping && o.f_hd[3] != 0.0 && moving[j as usize];
            }
        }
        let cols = pairs.col_start[i] as usize..pairs.col_start[i + 1] as usize;
        for &p in &pairs.col_pairs[cols] {
            let o = &out[p as usize];
            let l = ri - o.f_hd[3];
            for c in 0..4 {
                acc[c] -= o.f_hd[c];
                tq[c] += l * o.m[c];
            }
            if TRACK {
                load2 += o.f_hd[0] * o.f_hd[0] + o.f_hd[1] * o.f_hd[1] + o.f_hd[2] * o.f_hd[2];
                moved |= sleeping && o.f_hd[3] != 0.0 && moving[pairs.i[p as usize] as usize];
            }
        }
        let mut acc = [acc[0], acc[1], acc[2]];
        let mut tq = [tq[0], tq[1], tq[2]];
        *s = Sums::default();
        if let Some(wh) = wall_hist {
            for &slot in inp.slots {
                let Some(c) = wall_contact(inp, i, slot, &mut wh[slot], wc) else {
                    continue;
                };
                for k in 0..3 {
                    acc[k] += c.f[k];
                    tq[k] += c.lever * c.m[k];
                }
                if TRACK {
                    load2 += dot(c.f, c.f);
                    moved |= dot(c.v_wall, c.v_wall) > v_s2;
                }
                match slot {
                    walls::TOP => s.top -= c.f[2],
                    walls::PENETROMETER => s.penetrometer -= c.f[2],
                    _ => {}
                }
            }
        }
        if TRACK {
            // A wall or an awake partner in contact faster than v_s, or a push off its rest.
            s.wake = sleeping && (moved || inp.sleep.pushed(i, acc, tq, ri));
            s.load2 = load2;
        }
        *fi = acc;
        *ti = tq;
    }
}

/// A particle's contact with one wall.
struct WallForce {
    f: Vec3,
    m: Vec3,
    lever: f64,
    v_wall: Vec3,
}

/// The force of wall `slot` on particle `i`, if they touch; advances the contact's history
/// (reset when the wall is out of reach) and its bit in `closed` (the history is read only
/// where the bit says the contact is closed, or the particle touches the wall).
#[inline(always)]
fn wall_contact(
    inp: &Inputs,
    i: usize,
    slot: usize,
    h: &mut ContactHistory,
    closed: &mut u8,
) -> Option<WallForce> {
    let r = inp.r[i];
    let bit = 1u8 << slot;
    let Some(gap) = inp.walls.gap(slot, inp.x[i], r, inp.reach) else {
        if *closed & bit != 0 {
            *h = ContactHistory::default();
            *closed &= !bit;
        }
        return None;
    };
    if *closed & bit == 0 && gap.delta < 0.0 {
        return None;
    }
    let c = wall_force(inp, i, &gap, h);
    if h.state == ContactState::Open {
        *closed &= !bit;
    } else {
        *closed |= bit;
    }
    c
}

/// The force of a wall at `gap` on particle `i` (touching, or in a closed contact);
/// advances the contact's history.
#[inline(always)]
fn wall_force(
    inp: &Inputs,
    i: usize,
    gap: &walls::WallGap,
    h: &mut ContactHistory,
) -> Option<WallForce> {
    let r = inp.r[i];
    let (v, m) = (inp.v[i], inp.m[i]);
    let lever = r - 0.5 * gap.delta;
    let rot = cross(scale(inp.omega[i], lever), gap.n);
    let v_rel = [
        v[0] + rot[0] - gap.v_wall[0],
        v[1] + rot[1] - gap.v_wall[1],
        v[2] + rot[2] - gap.v_wall[2],
    ];
    let pc = inp
        .wall_law
        .pair_constants(r, f64::INFINITY, m, f64::INFINITY);
    let kin = Kinematics {
        n: gap.n,
        delta: gap.delta,
        r_eff: pc.r_eff,
        inv_r_eff: pc.inv_r_eff,
        damp_n: pc.damp_n,
        v_rel,
    };
    let c = inp.wall_law.force(&kin, h, inp.dt)?;
    Some(WallForce {
        f: c.f,
        m: c.m,
        lever,
        v_wall: gap.v_wall,
    })
}
