//! Contact laws: Hertz, original JKR and the weak cement model (WCM), with damping and the
//! tangential spring. Pure functions of the contact kinematics and the per-contact history.
//!
//! WCM (thesis §3.1, Fig. 3.4): before cementation every contact is original JKR (snap-in at
//! A, breaks at D). `cement` turns every existing contact into a bond, which follows the JKR
//! curve and breaks for good at point C. Every contact made after cementation, and every
//! broken bond that touches again, is Hertz.
pub mod hertz;
pub mod jkr;
pub mod tangential;

use crate::dem::params::Material;
use crate::dem::Vec3;
use crate::vec3::{add, cross, dot, scale, sub};

/// State of one contact (particle pair or particle-wall).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum ContactState {
    /// Not in contact.
    #[default]
    Open = 0,
    /// Original JKR (auto-adhesive, before cementation): breaks at D, may re-form.
    Jkr = 1,
    /// Bond (modified JKR after cementation): breaks at C, never re-forms.
    Bond = 2,
    /// Hertz (no adhesion).
    Hertz = 3,
}

/// Per-contact history.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactHistory {
    pub state: ContactState,
    /// sqrt of the contact radius of the last step [m^0.5] (warm start of the JKR inversion).
    pub sqrt_a: f64,
    /// Tangential spring [m].
    pub xi: Vec3,
    /// Overlap below which the contact breaks [m]: delta_D for original JKR, delta_C for a
    /// bond (both scale as R*^(1/3), so they are computed once when the contact forms).
    pub delta_break: f64,
}

/// delta_C / delta_D = 9^(-1/3): from delta_D = -3 a_D^2 / R*, delta_C = -a_C^2 / (3 R*) and
/// a_C^3 = 9 a_D^3.
pub const DELTA_C_OVER_DELTA_D: f64 = 0.480_749_856_769_136_2;

/// Material constants of the contact law (one material; walls use it too).
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct ContactLaw {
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
    jkr_c: f64,
    /// JKR adhesion constant sqrt(8 pi w Y*): the adhesive force is this times a^(3/2).
    jkr_k: f64,
    /// Contacts formed from now on are Hertz (after the cement stage).
    pub cemented: bool,
}

impl ContactLaw {
    pub fn new(m: &Material) -> ContactLaw {
        let (y, nu) = (m.youngs_modulus, m.poisson_ratio);
        let y_eff = y * y / (2.0 * y * (1.0 - nu * nu));
        let g_eff = 1.0 / (2.0 * 2.0 * (2.0 - nu) * (1.0 + nu) / y);
        let ln_e = m.restitution.ln();
        let beta = ln_e / (ln_e * ln_e + std::f64::consts::PI.powi(2)).sqrt();
        ContactLaw {
            y_eff,
            g_eff,
            w: m.surface_energy,
            mu: m.friction,
            damp: -2.0 * (5.0f64 / 6.0).sqrt() * beta,
            damp_t_ratio: (4.0 * g_eff / y_eff).sqrt(),
            jkr_c: jkr::overlap_constant(y_eff, m.surface_energy),
            jkr_k: (8.0 * std::f64::consts::PI * m.surface_energy * y_eff).sqrt(),
            cemented: false,
        }
    }

    /// Elastic normal force F_el [N] (positive = repulsive), the Coulomb reference load
    /// F_lim, the contact radius a and sqrt(a); `None` when the contact is open. Advances the
    /// state.
    #[inline(always)]
    pub fn normal(
        &self,
        h: &mut ContactHistory,
        delta: f64,
        r_eff: f64,
        inv_r_eff: f64,
    ) -> Option<(f64, f64, f64, f64)> {
        use ContactState::*;
        let adhesive = self.w > 0.0;
        match h.state {
            Open => {
                if delta < 0.0 {
                    return None;
                }
                if adhesive && !self.cemented {
                    h.state = Jkr;
                    let a_d = jkr::a_d(r_eff, self.y_eff, self.w);
                    h.delta_break = jkr::overlap(a_d, r_eff, self.y_eff, self.w);
                } else {
                    h.state = Hertz;
                }
            }
            Jkr | Bond => {
                if delta < h.delta_break {
                    let was_bond = h.state == Bond;
                    *h = ContactHistory::default();
                    // A broken bond is Hertz from now on if it still touches; JKR re-forms
                    // only through snap-in at delta = 0.
                    if !was_bond || delta < 0.0 {
                        return None;
                    }
                    h.state = Hertz;
                }
            }
            Hertz => {
                if delta < 0.0 {
                    *h = ContactHistory::default();
                    return None;
                }
            }
        }
        if h.state == Hertz {
            let a = hertz::contact_radius(delta, r_eff);
            // hertz::force with 1/R* precomputed.
            let f = 4.0 / 3.0 * self.y_eff * a * a * a * inv_r_eff;
            Some((f, f, a, a.sqrt()))
        } else {
            let s = jkr::solve_sqrt_a(delta, r_eff, self.jkr_c, h.sqrt_a);
            h.sqrt_a = s;
            let a = s * s;
            // jkr::force with sqrt(8 pi w Y* a^3) = jkr_k a s and 1/R* precomputed.
            let f = 4.0 / 3.0 * self.y_eff * a * a * a * inv_r_eff - self.jkr_k * a * s;
            // JKR-consistent Coulomb limit (Thornton & Yin 1991): mu |F + 2 F_C|.
            Some((f, f + 2.0 * jkr::pull_off(r_eff, self.w), a, s))
        }
    }

    /// The pair constants of two bodies (a wall: `r_j`, `m_j` infinite).
    #[inline]
    pub fn pair_constants(&self, r_i: f64, r_j: f64, m_i: f64, m_j: f64) -> PairConstants {
        let (r_eff, m_eff) = if r_j.is_finite() {
            (r_i * r_j / (r_i + r_j), m_i * m_j / (m_i + m_j))
        } else {
            (r_i, m_i)
        };
        PairConstants {
            r_eff,
            inv_r_eff: 1.0 / r_eff,
            damp_n: self.damp * (2.0 * self.y_eff * m_eff).sqrt(),
        }
    }

    /// Full contact force on body i from body j (or a wall).
    #[inline(always)]
    pub fn force(&self, k: &Kinematics, h: &mut ContactHistory, dt: f64) -> Option<ContactForce> {
        let (f_el, f_lim, a, sqrt_a) = self.normal(h, k.delta, k.r_eff, k.inv_r_eff)?;
        let v_n = dot(k.v_rel, k.n);
        // LIGGGHTS hertz damping: S_n = 2 Y* a, gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*).
        let gamma_n = k.damp_n * sqrt_a;
        let f_n = scale(k.n, -(f_el + gamma_n * v_n));
        let k_t = 8.0 * self.g_eff * a;
        let gamma_t = self.damp_t_ratio * gamma_n;
        let v_t = sub(k.v_rel, scale(k.n, v_n));
        let f_t = tangential::force(&mut h.xi, k.n, v_t, k_t, gamma_t, self.mu * f_lim.abs(), dt);
        Some(ContactForce {
            f: add(f_n, f_t),
            m: cross(k.n, f_t),
            f_el,
        })
    }
}

/// Constants of a pair that do not change while it is in the pair list.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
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
