//! DEM parameters: the particle material, the Rayleigh time and the time step.
use crate::dem::contact::{ContactLaw, NormalModel};
use serde::{Deserialize, Serialize};

/// Particle material (thesis Table 5-2).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus Y [Pa].
    pub youngs_modulus: f64,
    /// Poisson's ratio nu [-].
    pub poisson_ratio: f64,
    /// Particle density rho_p [kg/m^3].
    pub density: f64,
    /// Coefficient of restitution e [-] (0 < e <= 1; 1 = undamped).
    pub restitution: f64,
    /// Coulomb friction coefficient mu_c [-].
    pub friction: f64,
    /// Surface ("cohesion") energy gamma [J/m^2]; 0 makes every contact Hertz.
    #[serde(default)]
    pub surface_energy: f64,
    /// Normal contact model (src/dem/contact/normal): "wcm" (default) or "dmt".
    #[serde(default)]
    pub model: NormalModel,
}

impl Material {
    /// The contact law between two grains of this material.
    pub fn contact_law(&self) -> ContactLaw {
        ContactLaw::of_material(
            self.model,
            self.youngs_modulus,
            self.poisson_ratio,
            self.restitution,
            self.friction,
            self.surface_energy,
        )
    }
}

/// Rayleigh time [s], thesis Eq. (3.9): dt_r = pi r_min sqrt(rho/G) / (0.1631 nu + 0.8766).
pub fn rayleigh_time(r_min: f64, density: f64, youngs_modulus: f64, poisson_ratio: f64) -> f64 {
    let g = youngs_modulus / (2.0 * (1.0 + poisson_ratio));
    std::f64::consts::PI * r_min * (density / g).sqrt() / (0.1631 * poisson_ratio + 0.8766)
}

/// The time step of a case and its ratio to the Rayleigh time; a warning when dt > 0.2 dt_r.
pub struct TimeStep {
    pub dt: f64,
    pub rayleigh: f64,
    pub warning: Option<String>,
}

/// Largest stable fraction of the Rayleigh time before the run is refused.
pub const DT_REFUSE_FRACTION: f64 = 1.0;
/// Fraction of the Rayleigh time above which a warning is drawn.
pub const DT_WARN_FRACTION: f64 = 0.2;

/// A ratio such as dt / dt_r for a message: three decimals, or three significant digits in
/// scientific notation below 1e-3 (1e-11 s is 1.29e-4 x the Rayleigh time, not 0.000 x).
pub fn ratio_text(ratio: f64) -> String {
    if ratio != 0.0 && ratio.abs() < 1e-3 {
        format!("{ratio:.2e}")
    } else {
        format!("{ratio:.3}")
    }
}

/// The time step for particles of material `m` down to radius `r_min`: `dt`, or
/// `dt_fraction` of the Rayleigh time; refused above the Rayleigh time.
pub fn time_step(
    r_min: f64,
    m: &Material,
    dt: Option<f64>,
    dt_fraction: f64,
) -> crate::error::Result<TimeStep> {
    let rayleigh = rayleigh_time(r_min, m.density, m.youngs_modulus, m.poisson_ratio);
    let dt = dt.unwrap_or(dt_fraction * rayleigh);
    let ratio = dt / rayleigh;
    if ratio > DT_REFUSE_FRACTION {
        return Err(crate::error::GritError::invalid(
            "dem.dt",
            dt,
            format!("is {ratio:.2} x the Rayleigh time {rayleigh:.3e} s (Eq. 3.9): the explicit contact integration is unstable; use dem.dt <= {:.3e} s", DT_WARN_FRACTION * rayleigh),
        ));
    }
    let warning = (ratio > DT_WARN_FRACTION).then(|| {
        format!("dem.dt = {dt:.3e} s is {ratio:.2} x the Rayleigh time {rayleigh:.3e} s (Eq. 3.9), above the 0.2 usually taken as safe; contacts may be resolved poorly")
    });
    Ok(TimeStep {
        dt,
        rayleigh,
        warning,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn rayleigh_time_of_table_5_2_is_7_76e_8() {
        // DESIGN.md §2: with Table 5-2 and r_min = 75 um, Eq. 3.9 gives 7.76e-8 s.
        let t = rayleigh_time(75e-6, 2500.0, 7e10, 0.3);
        assert!((t - 7.76e-8).abs() < 0.005e-8, "{t}");
    }

    #[test]
    fn tiny_ratios_are_written_in_scientific_notation() {
        assert_eq!(ratio_text(0.2), "0.200");
        assert_eq!(ratio_text(1e-3), "0.001");
        assert_eq!(ratio_text(1.29e-4), "1.29e-4");
        assert_eq!(ratio_text(0.0), "0.000");
    }
}
