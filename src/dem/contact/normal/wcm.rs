//! The weak cement model (WCM, thesis §3.1, Fig. 3.4): before cementation every contact is
//! original JKR (snap-in at A, breaks at D). Cementation turns every existing contact into a
//! bond, which follows the JKR curve and breaks for good at point C. Every contact made
//! after cementation, and every broken bond that touches again, is Hertz (Eq. 3.8). With
//! w = 0 every contact is Hertz.
use super::{Elastic, Model};
use crate::dem::contact::{hertz, jkr, ContactHistory, ContactLaw, ContactState};

/// delta_C / delta_D = 9^(-1/3): from delta_D = -3 a_D^2 / R*, delta_C = -a_C^2 / (3 R*) and
/// a_C^3 = 9 a_D^3.
pub const DELTA_C_OVER_DELTA_D: f64 = 0.480_749_856_769_136_2;

pub struct Wcm;

impl Model for Wcm {
    #[inline(always)]
    fn elastic(
        law: &ContactLaw,
        h: &mut ContactHistory,
        delta: f64,
        r_eff: f64,
        inv_r_eff: f64,
    ) -> Option<Elastic> {
        use ContactState::*;
        match h.state {
            Open => {
                if delta < 0.0 {
                    return None;
                }
                if law.w > 0.0 && !law.cemented {
                    h.state = Adhesive;
                    let a_d = jkr::a_d(r_eff, law.y_eff, law.w);
                    h.delta_break = jkr::overlap(a_d, r_eff, law.y_eff, law.w);
                } else {
                    h.state = Hertz;
                }
            }
            Adhesive | Bond => {
                if delta < h.delta_break {
                    let was_bond = h.state == Bond;
                    *h = ContactHistory::default();
                    // A broken bond is Hertz from now on if it still touches; JKR forms again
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
            let f = hertz::force(a, inv_r_eff, law.y_eff);
            Some(Elastic {
                force: f,
                coulomb_load: f,
                a,
                sqrt_a: a.sqrt(),
            })
        } else {
            let s = jkr::solve_sqrt_a(delta, r_eff, law.jkr_c, h.sqrt_a);
            h.sqrt_a = s;
            let f = jkr::force_of_sqrt_a(s, inv_r_eff, law.y_eff, law.jkr_k);
            Some(Elastic {
                force: f,
                // JKR-consistent Coulomb limit (Thornton & Yin 1991): mu |F + 2 F_C|.
                coulomb_load: f + 2.0 * jkr::pull_off(r_eff, law.w),
                a: s * s,
                sqrt_a: s,
            })
        }
    }

    /// Every original JKR contact becomes a bond: it breaks at C instead of D.
    fn cement(h: &mut ContactHistory) {
        if h.state == ContactState::Adhesive {
            h.state = ContactState::Bond;
            h.delta_break *= DELTA_C_OVER_DELTA_D;
        }
    }

    fn set_state(h: &mut ContactHistory, s: ContactState) -> bool {
        use ContactState::*;
        match (h.state, s) {
            (Adhesive, Bond) => h.delta_break *= DELTA_C_OVER_DELTA_D,
            (Bond, Adhesive) => h.delta_break /= DELTA_C_OVER_DELTA_D,
            _ => {}
        }
        h.state = s;
        true
    }
}
