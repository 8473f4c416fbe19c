//! Chapter 7 outputs over two-phase fluid fields: water cut and oil cut at the outlet
//! (thesis Eqs. 7.1, 7.3), breakthrough time, and the mobility ratio M of each Table 7-2 case.
//!
//! Eq. 7.1, WC = V_water / V_total, is a ratio of produced volumes; [`OutletCuts`] integrates
//! the phase fluxes through the outlet patch (the fluxes the alpha equation used, so the
//! produced volumes are exactly those that left the domain), per step and cumulatively.
//! Eq. 7.3 as the thesis defines it ("the fraction of oil in a CFD cell", V_oil / V_total of
//! the outlet cell) is the volume fraction in the cells next to the outlet; both are reported.
//! Breakthrough is the first time the injected phase's flux-weighted fraction in the produced
//! fluid reaches a threshold (thesis: "first gas breakthrough in outlet cell").
use super::piso::FluidProps;
use super::vof_setup::{Phases, TwoPhaseProps, VofBackend};
use crate::error::{GritError, Result};

/// Table 7-1 fluids (kinematic viscosity, density).
pub mod table_7_1 {
    use super::FluidProps;
    /// Heavy oil (HO): ν = 161.796e-6 m²/s, ρ = 927.09 kg/m³.
    pub const HEAVY_OIL: FluidProps = FluidProps {
        rho: 927.09,
        nu: 161.796e-6,
    };
    pub const WATER: FluidProps = FluidProps {
        rho: 1000.0,
        nu: 1e-6,
    };
    /// CO2 at surface conditions (20 °C, 1 atm).
    pub const CO2_1MPA: FluidProps = FluidProps {
        rho: 1.836,
        nu: 8.36e-6,
    };
    /// CO2 at Karazhanbas Object 2 reservoir conditions.
    pub const CO2_4_5MPA: FluidProps = FluidProps {
        rho: 110.529,
        nu: 0.147e-6,
    };
}

/// One row of Table 7-2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table72Case {
    pub number: usize,
    pub name: &'static str,
    pub injected: (&'static str, FluidProps),
    pub reservoir: (&'static str, FluidProps),
    /// Overburden stress [Pa].
    pub overburden: f64,
    /// Reservoir (outlet) pressure [Pa].
    pub p_reservoir: f64,
    /// Injection velocity at the side wall [m/s] (Table 4-1 Set III at 1 MPa, Set IV at 4.5 MPa).
    pub u_in: f64,
}

/// The seven cases of Table 7-2.
pub fn table_7_2() -> [Table72Case; 7] {
    use table_7_1::*;
    let w = ("water", WATER);
    let ho = ("oil", HEAVY_OIL);
    let g1 = ("co2", CO2_1MPA);
    let g45 = ("co2", CO2_4_5MPA);
    let set3 = |number, name, injected, reservoir| Table72Case {
        number,
        name,
        injected,
        reservoir,
        overburden: 3e6,
        p_reservoir: 1e6,
        u_in: 1.39e-2,
    };
    let set4 = |number, name, injected, reservoir| Table72Case {
        number,
        name,
        injected,
        reservoir,
        overburden: 5.9e6,
        p_reservoir: 4.5e6,
        u_in: 2.83e-2,
    };
    [
        set3(1, "CO2-W", g1, w),
        set3(2, "Water_1MPa", w, w),
        set3(3, "CO2_1MPa", g1, g1),
        set4(4, "CO2-HO", g45, ho),
        set4(5, "W-HO", w, ho),
        set4(6, "CO2_4.5MPa", g45, g45),
        set4(7, "Water_4.5MPa", w, w),
    ]
}

impl Table72Case {
    /// One fluid when injected and reservoir fluids are the same, else phase 1 = injected,
    /// phase 2 = reservoir fluid, α₁ = 1 at the inlet.
    pub fn phases(&self) -> Phases {
        if self.injected.1 == self.reservoir.1 {
            Phases::One(self.injected.1)
        } else {
            let mut t = TwoPhaseProps::new(
                self.injected.0,
                self.injected.1,
                self.reservoir.0,
                self.reservoir.1,
            );
            t.inlet_alpha = 1.0;
            Phases::Two(t)
        }
    }
    /// The thesis's mobility ratio (Sec. 7.3.1): M = ν_displaced / ν_injected.
    pub fn mobility_ratio(&self) -> f64 {
        mobility_ratio(self.injected.1, self.reservoir.1)
    }
}

/// Mobility ratio as the thesis computes it, the ratio of the kinematic viscosities of the
/// displaced (reservoir) and the injected fluid: CO2-W 0.12, W-HO 161.8, CO2-HO 1100
/// (Sec. 7.3). With equal end-point permeabilities the usual definition is the ratio of
/// dynamic viscosities, [`mobility_ratio_dynamic`]; the two differ by ρ_d/ρ_i.
pub fn mobility_ratio(injected: FluidProps, displaced: FluidProps) -> f64 {
    displaced.nu / injected.nu
}

/// μ_displaced / μ_injected (end-point mobility ratio with equal relative permeabilities).
pub fn mobility_ratio_dynamic(injected: FluidProps, displaced: FluidProps) -> f64 {
    displaced.mu() / injected.mu()
}

/// One sample of [`OutletCuts`].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CutSample {
    pub time: f64,
    /// Volume produced through the outlet in this step [m³] (net outflow, total and phase 1).
    pub produced: f64,
    pub produced1: f64,
    /// Phase-1 fraction of this step's produced volume (Eq. 7.1 / 7.3 over one step).
    pub cut1: f64,
    /// Phase-1 fraction of the cumulative produced volume.
    pub cut1_cumulative: f64,
    /// Volume-weighted α₁ of the cells next to the outlet (the thesis's "fraction in the
    /// outlet cell").
    pub alpha1_outlet_cells: f64,
}

/// Produced volumes and cuts at one outlet patch, sampled after every fluid step.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct OutletCuts {
    pub patch: String,
    pub samples: Vec<CutSample>,
    total: f64,
    total1: f64,
}

impl OutletCuts {
    pub fn new(patch: &str) -> Self {
        OutletCuts {
            patch: patch.to_string(),
            samples: Vec::new(),
            total: 0.0,
            total1: 0.0,
        }
    }

    /// Record the step `f` has just made.
    pub fn sample(&mut self, f: &dyn VofBackend) -> Result<CutSample> {
        let m = f.mesh();
        let p = m.patch(&self.patch).ok_or_else(|| {
            GritError::invalid("cuts.outlet", &self.patch, "no such patch in the mesh")
        })?;
        let dt = f.dt();
        let (phi, aphi) = match (f.alpha_step_phi(), f.alpha_phi()) {
            (Some(p), Some(a)) => (p, Some(a)),
            _ => (f.phi(), None),
        };
        let mut q = 0.0;
        let mut q1 = 0.0;
        let mut av = 0.0;
        let mut v = 0.0;
        for fc in p.faces() {
            q += phi[fc];
            q1 += aphi.map_or(phi[fc], |a| a[fc]);
            let c = m.owner[fc];
            let a = f.alpha().map_or(1.0, |a| a[c]);
            av += a * m.cell_volumes[c];
            v += m.cell_volumes[c];
        }
        let produced = q * dt;
        let produced1 = q1 * dt;
        self.total += produced;
        self.total1 += produced1;
        let s = CutSample {
            time: f.time(),
            produced,
            produced1,
            cut1: if produced != 0.0 {
                produced1 / produced
            } else {
                0.0
            },
            cut1_cumulative: if self.total != 0.0 {
                self.total1 / self.total
            } else {
                0.0
            },
            alpha1_outlet_cells: if v > 0.0 { av / v } else { 0.0 },
        };
        self.samples.push(s);
        Ok(s)
    }

    /// Cumulative produced volume [m³] (total, phase 1).
    pub fn cumulative(&self) -> (f64, f64) {
        (self.total, self.total1)
    }

    /// First time the phase-1 fraction of the produced fluid (per step) reaches `threshold`,
    /// interpolated linearly between samples; None before it happens.
    pub fn breakthrough(&self, threshold: f64) -> Option<f64> {
        let mut prev: Option<&CutSample> = None;
        for s in &self.samples {
            if s.cut1 >= threshold {
                return Some(match prev {
                    Some(p) if s.cut1 > p.cut1 => {
                        p.time + (s.time - p.time) * (threshold - p.cut1) / (s.cut1 - p.cut1)
                    }
                    _ => s.time,
                });
            }
            prev = Some(s);
        }
        None
    }

    /// CSV header: time, produced, produced phase 1, its cut, cumulative cut, outlet-cell
    /// alpha, then water cut (Eq. 7.1) and oil cut (Eq. 7.3), per step and cumulative.
    /// `names`: the fluids of phase 1 and phase 2.
    pub fn csv_header(names: [&str; 2]) -> String {
        let p1 = names[0];
        format!(
            "time_s,produced_m3,produced_{p1}_m3,{p1}_cut,{p1}_cut_cumulative,alpha_{p1}_outlet_cells,water_cut,oil_cut,water_cut_cumulative,oil_cut_cumulative\n"
        )
    }
    /// One CSV row of [`Self::csv_header`].
    pub fn csv_row(names: [&str; 2], x: &CutSample) -> String {
        let (wc, oc) = water_and_oil_cut(names, x.cut1);
        let (cw, co) = water_and_oil_cut(names, x.cut1_cumulative);
        format!(
            "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{wc:.9e},{oc:.9e},{cw:.9e},{co:.9e}\n",
            x.time, x.produced, x.produced1, x.cut1, x.cut1_cumulative, x.alpha1_outlet_cells
        )
    }
    /// The whole history as CSV.
    pub fn to_csv(&self, names: [&str; 2]) -> String {
        let mut s = Self::csv_header(names);
        for x in &self.samples {
            s.push_str(&Self::csv_row(names, x));
        }
        s
    }
}

/// What a named fluid is for the cuts: "water" (water, and its tracer "water_injected"),
/// "oil" (a name ending in "oil": oil, heavy_oil, light_oil) or "gas" (any other, e.g. co2).
pub fn fluid_kind(name: &str) -> &'static str {
    if name.starts_with("water") {
        "water"
    } else if name.ends_with("oil") {
        "oil"
    } else {
        "gas"
    }
}

/// Water cut (Eq. 7.1) and oil cut (Eq. 7.3) of a phase-1 fraction `cut1` of produced
/// fluid. `names` are the fluids of phase 1 and phase 2 (see [`fluid_kind`]); a one-phase run
/// passes its fluid twice with cut1 = 1. Returns (WC, OC).
pub fn water_and_oil_cut(names: [&str; 2], cut1: f64) -> (f64, f64) {
    let c = [cut1, 1.0 - cut1];
    let mut wc = 0.0;
    let mut oc = 0.0;
    for (k, n) in names.iter().enumerate() {
        match fluid_kind(n) {
            "water" => wc += c[k],
            "oil" => oc += c[k],
            _ => {}
        }
    }
    (wc, oc)
}
