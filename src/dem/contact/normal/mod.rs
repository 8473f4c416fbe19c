//! The normal slot: a model gives the elastic normal force of a contact from its overlap,
//! keeps the contact's state and says when the contact ends. A model is one file in this
//! folder (a type implementing `Model`, with its analytic test) and one line of `models!`
//! below; that line makes it a `material.model` name of the case file and an id that
//! liggghts-ext's `model grit` reads (`fix ... property/global gritNormalModel scalar ID`).
use super::{ContactHistory, ContactLaw, ContactState};

/// What a normal model gives for a contact that is closed after this step.
#[derive(Clone, Copy, Debug)]
pub struct Elastic {
    /// Elastic normal force [N], positive = repulsive.
    pub force: f64,
    /// Coulomb reference load F_lim [N]: the tangential force is at most mu |F_lim|.
    pub coulomb_load: f64,
    /// Contact radius a [m]: the damping (S_n = 2 Y* a) and k_t = 8 G* a scale with it.
    pub a: f64,
    /// sqrt(a) [m^0.5].
    pub sqrt_a: f64,
}

/// A normal contact model.
pub trait Model {
    /// The elastic force at overlap `delta` (R* and 1/R* given), or `None` when the contact is
    /// open after this step. Advances `h.state` (and whatever else of `h` it keeps).
    fn elastic(
        law: &ContactLaw,
        h: &mut ContactHistory,
        delta: f64,
        r_eff: f64,
        inv_r_eff: f64,
    ) -> Option<Elastic>;
    /// Cementation (the `cement` stage): what an existing contact becomes. Default: nothing.
    fn cement(_h: &mut ContactHistory) {}
    /// Put a closed contact in state `s` (validation sets the states LIGGGHTS and the native
    /// kernel should share); `false` when the model has no such state.
    fn set_state(h: &mut ContactHistory, s: ContactState) -> bool {
        h.state = s;
        true
    }
}

/// Code generic over the normal model, run by `NormalModel::visit`.
pub trait Visit {
    type Out;
    fn visit<M: Model>(self) -> Self::Out;
}

macro_rules! models {
    ($($variant:ident => $module:ident::$model:ident, $name:literal;)+) => {
        $(pub mod $module;)+

        /// The registered normal models; the id (`as u32`) is the registry's order.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[cfg_attr(not(grit_kernel), derive(serde::Serialize, serde::Deserialize))]
        #[repr(u32)]
        pub enum NormalModel {
            $(#[cfg_attr(not(grit_kernel), serde(rename = $name))] $variant,)+
        }

        impl NormalModel {
            /// Every registered model, in id order.
            pub const ALL: &'static [NormalModel] = &[$(NormalModel::$variant),+];

            /// The name cases use.
            pub fn name(self) -> &'static str {
                match self {
                    $(NormalModel::$variant => $name,)+
                }
            }

            #[inline(always)]
            pub fn elastic(
                self,
                law: &ContactLaw,
                h: &mut ContactHistory,
                delta: f64,
                r_eff: f64,
                inv_r_eff: f64,
            ) -> Option<Elastic> {
                match self {
                    $(NormalModel::$variant => $module::$model::elastic(law, h, delta, r_eff, inv_r_eff),)+
                }
            }

            /// `v.visit::<M>()` for this model's type `M`: code generic over the model, picked
            /// once (the native pair pass).
            #[inline(always)]
            pub fn visit<V: Visit>(self, v: V) -> V::Out {
                match self {
                    $(NormalModel::$variant => v.visit::<$module::$model>(),)+
                }
            }

            pub fn cement(self, h: &mut ContactHistory) {
                match self {
                    $(NormalModel::$variant => $module::$model::cement(h),)+
                }
            }

            pub fn set_state(self, h: &mut ContactHistory, s: ContactState) -> bool {
                match self {
                    $(NormalModel::$variant => $module::$model::set_state(h, s),)+
                }
            }
        }
    };
}

models! {
    Wcm => wcm::Wcm, "wcm";
    Dmt => dmt::Dmt, "dmt";
}

impl NormalModel {
    /// The model of an id (`model as u32`).
    pub fn from_id(id: u32) -> Option<NormalModel> {
        NormalModel::ALL.get(id as usize).copied()
    }
}

/// The weak cement model, the thesis's law, unless a case names another.
impl Default for NormalModel {
    fn default() -> Self {
        NormalModel::Wcm
    }
}
