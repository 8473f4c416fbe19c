//! summary.json `skips`: the work a run left out because its scene does not need it, with
//! the time saved and the error of leaving it out where they were measured.
use crate::coupling::viscous_skip::ViscousSkip;
use crate::dem::sleep::{SleepParams, SleepSet, SleepStats};
use serde::Serialize;

#[derive(Clone, Debug, Default, Serialize, serde::Deserialize)]
pub struct Skips {
    /// No fluid in the stages before the produce stage.
    pub dry_stages: DryStages,
    /// No alpha (VOF) equation in a one-phase produce stage.
    pub alpha_equation: String,
    /// The viscous force, dropped when measured negligible (src/coupling/viscous_skip.rs).
    pub viscous_force: ViscousSkip,
    /// Particles at rest: the sleeping set of the native DEM (src/dem/sleep.rs).
    pub particles_at_rest: ParticlesAtRest,
}

/// What the sleeping set skipped over the whole run (every stage).
#[derive(Clone, Debug, Default, Serialize, serde::Deserialize)]
pub struct ParticlesAtRest {
    /// The knob, `[dem] sleep` with `sleep_speed`, `sleep_steps`, `sleep_balance` (None: off).
    pub sleep: Option<SleepParams>,
    pub stats: SleepStats,
    /// Share of the particle-steps slept through (not integrated).
    pub asleep_share: f64,
    /// Share of the pair evaluations skipped (both particles asleep).
    pub pairs_skipped_share: f64,
    /// Wall seconds of the DEM force passes over the run (pairs, gather, sleep checks). The
    /// saving is not estimated from the skipped pairs: the checks cost time too, and
    /// `grit bench skips` measured a net cost on the mini water case (docs/skips.md).
    pub force_pass_s: f64,
    pub note: String,
}

impl ParticlesAtRest {
    /// A backend without a sleeping set.
    pub fn none(backend: &str) -> ParticlesAtRest {
        ParticlesAtRest {
            note: format!("the {backend} DEM backend has no sleeping set"),
            ..ParticlesAtRest::default()
        }
    }

    /// From the DEM's sleeping set and the seconds of its force passes over the run.
    pub fn of(sleep: &SleepSet, force_pass_s: f64) -> ParticlesAtRest {
        let s = sleep.stats;
        let share = |a: u64, b: u64| if b > 0 { a as f64 / b as f64 } else { 0.0 };
        ParticlesAtRest {
            sleep: sleep.params,
            stats: s,
            asleep_share: share(s.asleep_steps, s.particle_steps),
            pairs_skipped_share: share(s.pairs_skipped, s.pair_evaluations),
            force_pass_s,
            note: match sleep.params {
                None => "off ([dem] sleep = false, the default): its saving and error are measured by `grit bench skips` (docs/skips.md)".into(),
                Some(_) => "on: saving and error not measured per run (that takes the run without it): `grit bench skips` measures both against the same window without it (docs/skips.md)".into(),
            },
        }
    }
}

#[derive(Clone, Debug, Default, Serialize, serde::Deserialize)]
pub struct DryStages {
    pub stages: Vec<String>,
    pub dem_steps: u64,
    /// The produce stage's measured fluid + exchange seconds per DEM step times the dry
    /// stages' DEM steps: what the fluid would have cost at the produce stage's N.
    pub saved_s_estimate: f64,
    pub note: String,
}

impl Skips {
    /// `stages`: name and DEM steps of each stage run before the produce stage;
    /// `coupled_s`: the produce stage's fluid + exchange seconds over `produce_steps` DEM
    /// steps.
    pub fn of(
        stages: &[(&str, u64)],
        coupled_s: f64,
        produce_steps: u64,
        viscous: &ViscousSkip,
        particles_at_rest: ParticlesAtRest,
    ) -> Skips {
        let dry: Vec<&(&str, u64)> = stages.iter().filter(|s| s.0 != "produce").collect();
        let dem_steps = dry.iter().map(|s| s.1).sum();
        Skips {
            dry_stages: DryStages {
                stages: dry.iter().map(|s| s.0.to_string()).collect(),
                dem_steps,
                saved_s_estimate: coupled_s / produce_steps.max(1) as f64 * dem_steps as f64,
                note: "the dry stages build no mesh and no fluid (the thesis runs them in the DEM alone, Ch. 5.2): no error, their physics has no fluid; `grit bench skips` measures the exchange + fluid CPU per DEM step this extrapolates (docs/skips.md)".into(),
            },
            alpha_equation: "one-phase produce stage: the one-phase PISO (src/fluid/piso.rs) runs, which has no alpha equation; not measured per run (it would take a second fluid): `grit bench skips` runs the same window through the two-phase VOF and measures saving and error (docs/skips.md)".into(),
            viscous_force: viscous.clone(),
            particles_at_rest,
        }
    }
}
