//! summary.json `skips`: the work a run left out because its scene does not need it, with
//! the time saved and the error of leaving it out where they were measured.
use super::output::StageSummary;
use crate::coupling::viscous_skip::ViscousSkip;
use serde::Serialize;

#[derive(Clone, Debug, Default, Serialize, serde::Deserialize)]
pub struct Skips {
    /// No fluid in the stages before the produce stage.
    pub dry_stages: DryStages,
    /// No alpha (VOF) equation in a one-phase produce stage.
    pub alpha_equation: String,
    /// The viscous force, dropped when measured negligible (src/coupling/viscous_skip.rs).
    pub viscous_force: ViscousSkip,
    /// Particles at rest: not skipped (no sleeping set in the native DEM yet).
    pub particles_at_rest: String,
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
    /// `stages`: the summaries of the stages run before the produce stage; `coupled_s`: the
    /// produce stage's fluid + exchange seconds over `produce_steps` DEM steps.
    pub fn of(
        stages: &[StageSummary],
        coupled_s: f64,
        produce_steps: u64,
        viscous: &ViscousSkip,
    ) -> Skips {
        let dry: Vec<&StageSummary> = stages.iter().filter(|s| s.stage != "produce").collect();
        let dem_steps = dry.iter().map(|s| s.steps).sum();
        Skips {
            dry_stages: DryStages {
                stages: dry.iter().map(|s| s.stage.clone()).collect(),
                dem_steps,
                saved_s_estimate: coupled_s / produce_steps.max(1) as f64 * dem_steps as f64,
                note: "the dry stages build no mesh and no fluid (the thesis runs them in the DEM alone, Ch. 5.2): no error, their physics has no fluid".into(),
            },
            alpha_equation: "one-phase produce stage: the one-phase PISO (src/fluid/piso.rs) runs, which has no alpha equation; saving not measured".into(),
            viscous_force: viscous.clone(),
            particles_at_rest: "not skipped: the native DEM has no sleeping set".into(),
        }
    }
}
