//! The pair pass of the native kernel: the contact force of every pair in the list, into the
//! buffer that the per-particle gather of src/dem/native.rs reads. It runs in chunks; on
//! x86-64 CPUs with AVX each chunk runs a copy of the same code compiled for AVX (the same
//! IEEE operations in three-operand form, without fused multiply-adds: bit-identical results,
//! with fewer register moves).
use super::backend::Vec3;
use super::contact::normal::{Model, Visit};
use super::contact::{ContactHistory, ContactLaw, ContactState, Kinematics, PairConstants};
use crate::vec3::{cross, dot, scale};

/// Result of one pair for the gather, as two four-lane records (src/dem/gather.rs loads
/// each as one vector): the force on i [N] and half the overlap [m]; n x F_t [N] and 0.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
#[serde(from = "Stored", into = "Stored")]
#[repr(C, align(32))]
pub(super) struct PairOut {
    pub f_hd: [f64; 4],
    pub m: [f64; 4],
}

/// A `PairOut` in snapshots and checkpoints: the seven numbers, without the padding lane.
#[derive(serde::Serialize, serde::Deserialize)]
struct Stored {
    f: Vec3,
    m: Vec3,
    half_delta: f64,
}

impl From<Stored> for PairOut {
    fn from(s: Stored) -> Self {
        PairOut {
            f_hd: [s.f[0], s.f[1], s.f[2], s.half_delta],
            m: [s.m[0], s.m[1], s.m[2], 0.0],
        }
    }
}

impl From<PairOut> for Stored {
    fn from(o: PairOut) -> Self {
        Stored {
            f: [o.f_hd[0], o.f_hd[1], o.f_hd[2]],
            m: [o.m[0], o.m[1], o.m[2]],
            half_delta: o.f_hd[3],
        }
    }
}

/// What the pair pass reads of the particles and the law.
pub(super) struct Inputs<'a> {
    pub x: &'a [Vec3],
    pub r: &'a [f64],
    pub v: &'a [Vec3],
    pub w: &'a [Vec3],
    /// Asleep flags (empty when sleeping is off) and whether asleep pairs keep their force.
    pub asleep: &'a [bool],
    pub freeze: bool,
    pub law: ContactLaw,
    pub dt: f64,
}

/// A run of consecutive pairs: histories, force buffer, constants and particle indices.
pub(super) struct Chunk<'a> {
    pub hist: &'a mut [ContactHistory],
    pub out: &'a mut [PairOut],
    pub consts: &'a [PairConstants],
    pub i: &'a [u32],
    pub j: &'a [u32],
}

/// Forces of the chunk's pairs; returns the largest overlap over the smaller radius and the
/// number of pairs left frozen (both asleep).
pub(super) fn run(inp: &Inputs, c: Chunk) -> (f64, u64) {
    inp.law.normal.visit(Pass { inp, c })
}

/// The pass for one normal model, compiled for it (no dispatch per pair).
struct Pass<'a, 'b> {
    inp: &'a Inputs<'a>,
    c: Chunk<'b>,
}

impl Visit for Pass<'_, '_> {
    type Out = (f64, u64);
    fn visit<M: Model>(self) -> (f64, u64) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            return unsafe { run_avx::<M>(self.inp, self.c) };
        }
        run_portable::<M>(self.inp, self.c)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn run_avx<M: Model>(inp: &Inputs, c: Chunk) -> (f64, u64) {
    run_portable::<M>(inp, c)
}

#[inline(always)]
fn run_portable<M: Model>(inp: &Inputs, c: Chunk) -> (f64, u64) {
    let mut acc = (0.0f64, 0u64);
    for ((h, o), (pc, (&i, &j))) in c
        .hist
        .iter_mut()
        .zip(c.out.iter_mut())
        .zip(c.consts.iter().zip(c.i.iter().zip(c.j)))
    {
        let (ratio, frozen) = pair::<M>(inp, h, o, pc, i as usize, j as usize);
        acc = (acc.0.max(ratio), acc.1 + frozen);
    }
    acc
}

/// One pair: its force into `o`; returns its overlap ratio and whether it stayed frozen.
#[inline(always)]
fn pair<M: Model>(
    inp: &Inputs,
    h: &mut ContactHistory,
    o: &mut PairOut,
    pc: &PairConstants,
    i: usize,
    j: usize,
) -> (f64, u64) {
    let (ri, rj) = (inp.r[i], inp.r[j]);
    if inp.freeze && inp.asleep[i] && inp.asleep[j] {
        // Both asleep, so neither moved since the buffer's force was computed: it stands,
        // with its overlap (twice the half overlap is delta exactly).
        return (2.0 * o.f_hd[3] / ri.min(rj), 1);
    }
    let (xi, xj) = (inp.x[i], inp.x[j]);
    let d = [xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]];
    let d2 = dot(d, d);
    if h.state == ContactState::Open && d2 > (ri + rj) * (ri + rj) {
        // An open pair's buffer already holds zero (see `NativeDem::out`).
        return (0.0, 0);
    }
    let dist = d2.sqrt();
    // Thesis (3.6): delta = R_i + R_j - d
    let delta = ri + rj - dist;
    let n = scale(d, 1.0 / dist);
    let half = 0.5 * delta;
    let (li, lj) = (ri - half, rj - half);
    let (wi, wj, vi, vj) = (inp.w[i], inp.w[j], inp.v[i], inp.v[j]);
    let wn = [
        li * wi[0] + lj * wj[0],
        li * wi[1] + lj * wj[1],
        li * wi[2] + lj * wj[2],
    ];
    let rot = cross(wn, n);
    let v_rel = [
        vi[0] - vj[0] + rot[0],
        vi[1] - vj[1] + rot[1],
        vi[2] - vj[2] + rot[2],
    ];
    let kin = Kinematics {
        n,
        delta,
        r_eff: pc.r_eff,
        inv_r_eff: pc.inv_r_eff,
        damp_n: pc.damp_n,
        v_rel,
    };
    match inp.law.force_of::<M>(&kin, h, inp.dt) {
        Some(c) => {
            *o = PairOut {
                f_hd: [c.f[0], c.f[1], c.f[2], half],
                m: [c.m[0], c.m[1], c.m[2], 0.0],
            };
            (delta / ri.min(rj), 0)
        }
        None => {
            *o = PairOut::default();
            (0.0, 0)
        }
    }
}
