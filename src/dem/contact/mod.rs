//! Contact laws in slots, as LAMMPS's GRANULAR package has them: a normal model (the elastic
//! normal force, the contact's state and when it ends: one file in `normal` and one line of
//! its registry), the normal damping, and the tangential spring with its Coulomb limit, which
//! serve every normal model. Pure functions of the contact kinematics and the per-contact
//! history.
//!
//! This folder is also compiled on its own (with src/vec3.rs, `--cfg grit_kernel`) into the
//! static library that liggghts-ext links, so LIGGGHTS evaluates every contact with these
//! same functions through `ffi`; nothing here may reach outside `crate::vec3` and this folder.
pub mod ffi;
pub mod hertz;
pub mod jkr;
pub mod normal;
pub mod tangential;

pub use normal::NormalModel;

use crate::vec3::{add, cross, dot, scale, sub, Vec3};

/// State of one contact (particle pair or particle-wall), shared by the normal models.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(not(grit_kernel), derive(serde::Serialize, serde::Deserialize))]
#[repr(u8)]
pub enum ContactState {
    /// Not in contact.
    #[default]
    Open = 0,
    /// Auto-adhesive contact that ends at `delta_break` and may form again (original JKR
    /// before cementation, DMT).
    Adhesive = 1,
    /// Bond (modified JKR after cementation): breaks at C, never re-forms.
    Bond = 2,
    /// Hertz (no adhesion).
    Hertz = 3,
}

impl ContactState {
    /// The state of its code (`self as u8`); `None` for a code no state has.
    pub fn from_code(code: u8) -> Option<ContactState> {
        use ContactState::*;
        [Open, Adhesive, Bond, Hertz].get(code as usize).copied()
    }
}

/// Per-contact history.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(not(grit_kernel), derive(serde::Serialize, serde::Deserialize))]
pub struct ContactHistory {
    pub state: ContactState,
    /// sqrt of the contact radius of the last step [m^0.5] (warm start of the JKR inversion).
    pub sqrt_a: f64,
    /// Tangential spring [m].
    pub xi: Vec3,
    /// Overlap below which the contact ends [m] (set by the normal model when it forms).
    pub delta_break: f64,
}

/// Material constants of the contact law (one material; walls use it too).
#[derive(Clone, Copy, Debug)]
#[cfg_attr(not(grit_kernel), derive(serde::Serialize, serde::Deserialize))]
pub struct ContactLaw {
    /// The normal model (`material.model`).
    pub normal: NormalModel,
    /// Y* [Pa], thesis (3.8).
    pub y_eff: f64,
    /// G* [Pa] (LIGGGHTS convention).
    pub g_eff: f64,
    /// Surface energy w = gamma [J/m^2].
    pub w: f64,
    /// Friction coefficient mu_c.
    pub mu: f64,
    /// -2 sqrt(5/6) beta with beta = ln e / sqrt(ln^2 e + pi^2) (>= 0).
    pub damp: f64,
    /// gamma_t / gamma_n = sqrt(k_t / S_n) = sqrt(4 G* / Y*).
    pub damp_t_ratio: f64,
    /// JKR overlap constant c = sqrt(2 pi w / Y*).
    pub jkr_c: f64,
    /// JKR adhesion constant sqrt(8 pi w Y*): the adhesive force is this times a^(3/2).
    pub jkr_k: f64,
    /// Cementation happened: contacts formed from now on are Hertz (WCM).
    pub cemented: bool,
}

impl ContactLaw {
    /// The law of a material: Young's modulus, Poisson's ratio, restitution, friction and
    /// surface energy of both bodies.
    pub fn of_material(normal: NormalModel, y: f64, nu: f64, e: f64, mu: f64, w: f64) -> Self {
        let y_eff = y * y / (2.0 * y * (1.0 - nu * nu));
        let g_eff = 1.0 / (2.0 * 2.0 * (2.0 - nu) * (1.0 + nu) / y);
        let ln_e = e.ln();
        let beta = ln_e / (ln_e * ln_e + std::f64::consts::PI.powi(2)).sqrt();
        ContactLaw::new(normal, y_eff, g_eff, w, mu, beta)
    }

    /// The law from the effective moduli Y*, G*, the surface energy w, the friction
    /// coefficient and LIGGGHTS's damping ratio beta (<= 0).
    pub fn new(normal: NormalModel, y_eff: f64, g_eff: f64, w: f64, mu: f64, beta: f64) -> Self {
        ContactLaw {
            normal,
            y_eff,
            g_eff,
            w,
            mu,
            damp: -2.0 * (5.0f64 / 6.0).sqrt() * beta,
            damp_t_ratio: (4.0 * g_eff / y_eff).sqrt(),
            jkr_c: jkr::overlap_constant(y_eff, w),
            jkr_k: jkr::adhesion_constant(y_eff, w),
            cemented: false,
        }
    }

    /// The pair constants of two bodies (a wall: `r_j`, `m_j` infinite).
    #[inline]
    pub fn pair_constants(&self, r_i: f64, r_j: f64, m_i: f64, m_j: f64) -> PairConstants {
        if r_j.is_finite() {
            self.constants(r_i * r_j / (r_i + r_j), m_i * m_j / (m_i + m_j))
        } else {
            self.constants(r_i, m_i)
        }
    }

    /// The pair constants for R* and m*.
    #[inline]
    pub fn constants(&self, r_eff: f64, m_eff: f64) -> PairConstants {
        PairConstants {
            r_eff,
            inv_r_eff: 1.0 / r_eff,
            damp_n: self.damp * (2.0 * self.y_eff * m_eff).sqrt(),
        }
    }

    /// Full contact force on body i from body j (or a wall); `None` when the contact is open
    /// after this step. Advances the history.
    #[inline(always)]
    pub fn force(&self, k: &Kinematics, h: &mut ContactHistory, dt: f64) -> Option<ContactForce> {
        let el = self
            .normal
            .elastic(self, h, k.delta, k.r_eff, k.inv_r_eff)?;
        Some(self.response(k, h, el, dt))
    }

    /// `force` for the normal model `M` known at compile time (the native pair pass picks it
    /// once per pass, not per pair); `self.normal` must be `M`.
    #[inline(always)]
    pub fn force_of<M: normal::Model>(
        &self,
        k: &Kinematics,
        h: &mut ContactHistory,
        dt: f64,
    ) -> Option<ContactForce> {
        let el = M::elastic(self, h, k.delta, k.r_eff, k.inv_r_eff)?;
        Some(self.response(k, h, el, dt))
    }

    /// Damping and the tangential spring on top of the normal model's elastic force.
    #[inline(always)]
    fn response(
        &self,
        k: &Kinematics,
        h: &mut ContactHistory,
        el: normal::Elastic,
        dt: f64,
    ) -> ContactForce {
        let v_n = dot(k.v_rel, k.n);
        // LIGGGHTS hertz damping: S_n = 2 Y* a, gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*).
        let gamma_n = k.damp_n * el.sqrt_a;
        let f_n = scale(k.n, -(el.force + gamma_n * v_n));
        let k_t = 8.0 * self.g_eff * el.a;
        let gamma_t = self.damp_t_ratio * gamma_n;
        let v_t = sub(k.v_rel, scale(k.n, v_n));
        let f_max = self.mu * el.coulomb_load.abs();
        let f_t = tangential::force(&mut h.xi, k.n, v_t, k_t, gamma_t, f_max, dt);
        ContactForce {
            f: add(f_n, f_t),
            m: cross(k.n, f_t),
            f_el: el.force,
        }
    }
}

/// Constants of a pair that do not change while it is in the pair list.
#[derive(Clone, Copy, Debug, Default)]
#[cfg_attr(not(grit_kernel), derive(serde::Serialize, serde::Deserialize))]
pub struct PairConstants {
    pub r_eff: f64,
    pub inv_r_eff: f64,
    pub damp_n: f64,
}

/// Kinematics of one contact, seen from body i.
#[derive(Clone, Copy, Debug)]
pub struct Kinematics {
    /// Unit normal from i towards j (or towards the wall).
    pub n: Vec3,
    /// Overlap delta = R_i + R_j - |x_j - x_i| [m] (Eq. 3.6), positive in compression.
    pub delta: f64,
    /// R* [m].
    pub r_eff: f64,
    /// 1 / R* [1/m].
    pub inv_r_eff: f64,
    /// -2 sqrt(5/6) beta sqrt(2 Y* m*): the normal dashpot is this times sqrt(a).
    pub damp_n: f64,
    /// Velocity of i's contact point relative to j's [m/s].
    pub v_rel: Vec3,
}

/// Force on body i, and n x F_t (the torque on either body is its lever arm times this).
#[derive(Clone, Copy, Debug)]
pub struct ContactForce {
    pub f: Vec3,
    pub m: Vec3,
    /// Elastic normal force (for histories).
    pub f_el: f64,
}
