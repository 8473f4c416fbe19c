//! DMT adhesion (Derjaguin, Muller & Toporov 1975), the stiff-contact limit of elastic
//! adhesion, used for cohesive powders and weakly cemented grains in DEM: the Hertz force
//! (Eq. 3.8) less a constant adhesive pull 2 pi w R* while the surfaces touch,
//!   F(delta) = 4/3 Y* sqrt(R*) delta^(3/2) - 2 pi w R*,   delta >= 0,
//! so the pull-off force is 2 pi w R* (JKR's is 1.5 pi w R*) at zero overlap, where the
//! contact ends and from where it forms again. The Coulomb limit is mu |F + 4 pi w R*|, the
//! form Thornton & Yin (1991) give JKR (mu |F + 2 F_pull-off|). Cementation does not change it.
use super::{Elastic, Model};
use crate::dem::contact::{hertz, ContactHistory, ContactLaw, ContactState};
use std::f64::consts::PI;

pub struct Dmt;

/// The DMT pull-off force 2 pi w R* [N].
#[inline]
pub fn pull_off(r_eff: f64, w: f64) -> f64 {
    2.0 * PI * w * r_eff
}

impl Model for Dmt {
    #[inline(always)]
    fn elastic(
        law: &ContactLaw,
        h: &mut ContactHistory,
        delta: f64,
        r_eff: f64,
        inv_r_eff: f64,
    ) -> Option<Elastic> {
        if delta < 0.0 {
            *h = ContactHistory::default();
            return None;
        }
        h.state = ContactState::Adhesive;
        let a = hertz::contact_radius(delta, r_eff);
        let pull = pull_off(r_eff, law.w);
        let f = hertz::force(a, inv_r_eff, law.y_eff) - pull;
        Some(Elastic {
            force: f,
            coulomb_load: f + 2.0 * pull,
            a,
            sqrt_a: a.sqrt(),
        })
    }

    fn set_state(h: &mut ContactHistory, s: ContactState) -> bool {
        h.state = s;
        s == ContactState::Adhesive
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::contact::NormalModel;

    /// Against DMT's closed form written out here: 4/3 Y* sqrt(R*) delta^1.5 - 2 pi w R*.
    #[test]
    fn force_is_hertz_less_the_dmt_pull_and_ends_at_zero_overlap() {
        let (y, nu, w, r_eff) = (7e10, 0.3, 40.0, 5e-5);
        let law = ContactLaw::of_material(NormalModel::Dmt, y, nu, 0.5, 0.3, w);
        let y_eff = y / (2.0 * (1.0 - nu * nu));
        let mut h = ContactHistory::default();
        for k in 0..=100 {
            let delta = 1e-9 * k as f64;
            let el = Dmt::elastic(&law, &mut h, delta, r_eff, 1.0 / r_eff).unwrap();
            let exact = 4.0 / 3.0 * y_eff * r_eff.sqrt() * delta.powf(1.5) - 2.0 * PI * w * r_eff;
            assert!((el.force - exact).abs() <= 1e-12 * exact.abs(), "{delta:e}");
            assert!((el.coulomb_load - (exact + 4.0 * PI * w * r_eff)).abs() <= 1e-12 * exact.abs());
        }
        assert_eq!(h.state, ContactState::Adhesive);
        assert!(Dmt::elastic(&law, &mut h, -1e-15, r_eff, 1.0 / r_eff).is_none());
        assert_eq!(h, ContactHistory::default());
    }
}
