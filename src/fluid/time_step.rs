//! interFoam's adjustable time step for fluid-only runs of either backend
//! (setInitialDeltaT.H and VoF's setDeltaT.H): Δt from the flux Courant number
//! (CourantNo.H, 0.5 max Σ_f |φ_f| Δt / V) and the same over the cells at the interface,
//! 0.01 <= α₁ <= 0.99 (alphaCourantNo.H), growing by at most 20 % a step.
use super::fvc;
use super::vof_setup::VofBackend;
use super::CouplingFields;
use crate::error::Result;

const SMALL: f64 = 1e-15;

/// The controlDict's maxCo, maxAlphaCo and maxDeltaT.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeStepControl {
    pub max_co: f64,
    pub max_alpha_co: f64,
    pub max_dt: f64,
}

impl TimeStepControl {
    /// Courant numbers of the backend's last flux at its Δt: everywhere and at the interface.
    fn courant(f: &dyn VofBackend) -> (f64, f64) {
        let (m, phi, dt) = (f.mesh(), f.phi(), f.dt());
        let co = fvc::flux_courant(m, phi, dt, |_| true);
        let alpha_co = match f.alpha() {
            Some(a) => fvc::flux_courant_in(
                m,
                phi,
                dt,
                |_| true,
                |c| a[c] - 0.01 >= 0.0 && 0.99 - a[c] >= 0.0,
            ),
            None => 0.0,
        };
        (co, alpha_co)
    }

    /// Δt before the first step (setInitialDeltaT.H): lowered to maxCo where the initial flux
    /// is already faster, never raised.
    pub fn initial(&self, f: &dyn VofBackend) -> f64 {
        let (co, _) = Self::courant(f);
        let dt = f.dt();
        if co > SMALL {
            (self.max_co * dt / co).min(dt.min(self.max_dt))
        } else {
            dt
        }
    }

    /// Δt of the next step from the last step's (setDeltaT.H).
    pub fn next(&self, f: &dyn VofBackend) -> f64 {
        let (co, alpha_co) = Self::courant(f);
        let most = (self.max_co / (co + SMALL)).min(self.max_alpha_co / (alpha_co + SMALL));
        let fact = most.min(1.0 + 0.1 * most).min(1.2);
        (fact * f.dt()).min(self.max_dt)
    }

    /// Run `f` from its time to `end` as interFoam's `while (runTime.run())` does (a step
    /// starts while t < end - Δt/2, Δt set before each); returns the number of steps.
    pub fn run_to(
        &self,
        f: &mut dyn VofBackend,
        end: f64,
        mut coupling: impl FnMut(usize) -> CouplingFields,
    ) -> Result<usize> {
        let dt = self.initial(f);
        f.set_dt(dt);
        let mut steps = 0;
        while f.time() < end - 0.5 * f.dt() {
            let dt = self.next(f);
            f.set_dt(dt);
            f.step(&coupling(steps))?;
            steps += 1;
        }
        Ok(steps)
    }
}
