//! A two-phase produce stage (`fluid.reservoir`, thesis Ch. 7): the cuts at the outlet after
//! every fluid step, the range of α and the phase volumes, and their part of summary.json.
use super::Production;
use crate::case::Fluid as FluidCase;
use crate::error::Result;
use crate::fluid::vof_cuts::{
    mobility_ratio, mobility_ratio_dynamic, water_and_oil_cut, CutSample, OutletCuts,
};
use serde::{Deserialize, Serialize};

/// Two-phase bookkeeping of the produce stage: the cuts at the outlet after every fluid step.
#[derive(Clone, Serialize, Deserialize)]
pub(super) struct TwoPhase {
    pub(super) cuts: OutletCuts,
    /// The case's fluid names, phase 1 (injected) and phase 2 (reservoir).
    pub(super) names: [String; 2],
    pub(super) alpha_range: (f64, f64),
    pub(super) volumes_start: [f64; 2],
}

/// What summary.json gets for a two-phase produce stage (thesis Ch. 7).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct TwoPhaseSummary {
    /// Injected fluid (phase 1, `fluid.phase`) and the fluid in the pores at the start
    /// (phase 2, `fluid.reservoir`).
    pub injected: String,
    pub reservoir: String,
    pub rho_reservoir: f64,
    pub nu_reservoir: f64,
    /// Mobility ratio as the thesis computes it (Sec. 7.3): ν_reservoir / ν_injected.
    pub mobility_ratio: f64,
    /// μ_reservoir / μ_injected (end-point mobility ratio with equal relative permeabilities).
    pub mobility_ratio_dynamic: f64,
    /// First time since the start of the stage at which the injected fluid makes up
    /// `breakthrough_cut` of the fluid produced in a coupling step; None: no breakthrough.
    pub breakthrough_time: Option<f64>,
    pub breakthrough_cut: f64,
    /// Eqs. 7.1 and 7.3 over the last coupling step and over all produced fluid.
    pub final_water_cut: f64,
    pub final_oil_cut: f64,
    pub cumulative_water_cut: f64,
    pub cumulative_oil_cut: f64,
    /// Injected-fluid fraction of the last step's produced fluid and of all of it.
    pub final_injected_cut: f64,
    pub cumulative_injected_cut: f64,
    /// Volume-weighted α of the cells next to the outlet at the end (the thesis's "fraction
    /// in the outlet cell").
    pub final_alpha_outlet_cells: f64,
    /// Fluid volume produced through the outlet [m³]: total and injected fluid.
    pub produced_volume: f64,
    pub produced_injected_volume: f64,
    /// Phase volumes Σ ε α V and Σ ε (1 - α) V in the mesh at the start and the end [m³].
    pub phase_volumes_start: [f64; 2],
    pub phase_volumes_end: [f64; 2],
    /// Extremes of α over cells and coupling steps (bounded: 0 ≤ α ≤ 1).
    pub alpha_min: f64,
    pub alpha_max: f64,
}

impl Production {
    /// cuts.csv header and row of a cut sample (two phases): the phase-1 columns of
    /// [`OutletCuts`], then water cut (Eq. 7.1) and oil cut (Eq. 7.3), per step and cumulative.
    pub(super) fn cuts_header(&self) -> Option<String> {
        let tp = self.two_phase.as_ref()?;
        Some(OutletCuts::csv_header([&tp.names[0], &tp.names[1]]))
    }
    pub(super) fn cuts_row(&self, s: &CutSample) -> Option<String> {
        let tp = self.two_phase.as_ref()?;
        Some(OutletCuts::csv_row([&tp.names[0], &tp.names[1]], s))
    }

    /// The two-phase part of summary.json.
    pub fn two_phase_summary(&self, fc: &FluidCase) -> Result<Option<TwoPhaseSummary>> {
        let Some(tp) = &self.two_phase else {
            return Ok(None);
        };
        let inj = fc.props()?;
        let res = fc.reservoir_props()?.unwrap_or(inj);
        let names = [tp.names[0].as_str(), tp.names[1].as_str()];
        let last = self.last_cut.unwrap_or_default();
        let (wc, oc) = water_and_oil_cut(names, last.cut1);
        let (cw, co) = water_and_oil_cut(names, last.cut1_cumulative);
        let (total, total1) = tp.cuts.cumulative();
        Ok(Some(TwoPhaseSummary {
            injected: tp.names[0].clone(),
            reservoir: tp.names[1].clone(),
            rho_reservoir: res.rho,
            nu_reservoir: res.nu,
            mobility_ratio: mobility_ratio(inj, res),
            mobility_ratio_dynamic: mobility_ratio_dynamic(inj, res),
            breakthrough_time: tp.cuts.breakthrough(fc.breakthrough_cut),
            breakthrough_cut: fc.breakthrough_cut,
            final_water_cut: wc,
            final_oil_cut: oc,
            cumulative_water_cut: cw,
            cumulative_oil_cut: co,
            final_injected_cut: last.cut1,
            cumulative_injected_cut: last.cut1_cumulative,
            final_alpha_outlet_cells: last.alpha1_outlet_cells,
            produced_volume: total,
            produced_injected_volume: total1,
            phase_volumes_start: tp.volumes_start,
            phase_volumes_end: self.fluid.phase_volumes(),
            alpha_min: tp.alpha_range.0,
            alpha_max: tp.alpha_range.1,
        }))
    }
}
