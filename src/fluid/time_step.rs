//! interFoam's time loop for fluid-only runs of either backend: the adjustable time step
//! (setInitialDeltaT.H and VoF's setDeltaT.H), Δt from the flux Courant number
//! (CourantNo.H, 0.5 max Σ_f |φ_f| Δt / V) and the same over the cells at the interface,
//! 0.01 <= α₁ <= 0.99 (alphaCourantNo.H), growing by at most 20 % a step, and the write
//! times (Time::adjustDeltaT, Time::operator++).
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
    /// is already faster, never raised; None where the initial flux is at rest (Δt is left
    /// alone).
    fn initial(&self, f: &dyn VofBackend) -> Option<f64> {
        let (co, _) = Self::courant(f);
        let dt = f.dt();
        (co > SMALL).then(|| (self.max_co * dt / co).min(dt.min(self.max_dt)))
    }

    /// Δt of the next step from the last step's (setDeltaT.H).
    fn next(&self, f: &dyn VofBackend) -> f64 {
        let (co, alpha_co) = Self::courant(f);
        let most = (self.max_co / (co + SMALL)).min(self.max_alpha_co / (alpha_co + SMALL));
        let fact = most.min(1.0 + 0.1 * most).min(1.2);
        (fact * f.dt()).min(self.max_dt)
    }
}

/// When a run writes its fields (controlDict's writeControl and writeInterval).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WriteControl {
    /// Every n steps (`timeStep`).
    TimeStep(usize),
    /// At the first step ending past each multiple of the interval (`runTime`).
    RunTime(f64),
    /// At each multiple of the interval exactly, the steps before it adjusted to end there
    /// (`adjustable` / `adjustableRunTime`, with `adjustTimeStep yes`).
    AdjustableRunTime(f64),
}

/// A fluid-only run from its start to `end` as interFoam's time loop: Δt adjusted under
/// `adjust` (None: fixed), fields written per `write`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunControl {
    pub end: f64,
    pub adjust: Option<TimeStepControl>,
    pub write: Option<WriteControl>,
}

impl RunControl {
    /// Time::adjustDeltaT: with adjustable writes, Δt changed (within a factor 2 up and 5
    /// down) so that a whole number of steps ends on the next write time.
    fn ending_on_write(&self, dt: f64, elapsed: f64, write_index: usize) -> f64 {
        let (Some(_), Some(WriteControl::AdjustableRunTime(wi))) = (self.adjust, self.write) else {
            return dt;
        };
        let to_write = ((write_index + 1) as f64 * wi - elapsed).max(0.0);
        let n_steps = to_write / dt;
        if n_steps >= i32::MAX as f64 {
            return dt;
        }
        let new_dt = to_write / n_steps.round().max(1.0);
        if new_dt >= dt {
            new_dt.min(2.0 * dt)
        } else {
            new_dt.max(0.2 * dt)
        }
    }

    /// Run `f` from its time to `end` (a step starts while t < end - Δt/2, Δt set before
    /// each); `on_step(f, steps)` after each step, `on_write(f, steps)` after a step that
    /// ends at a write time. Returns the number of steps.
    pub fn run(
        &self,
        f: &mut dyn VofBackend,
        mut coupling: impl FnMut(usize) -> CouplingFields,
        mut on_step: impl FnMut(&dyn VofBackend, usize),
        mut on_write: impl FnMut(&dyn VofBackend, usize) -> Result<()>,
    ) -> Result<usize> {
        let start = f.time();
        let mut write_index = 0;
        if let Some(dt) = self.adjust.and_then(|a| a.initial(f)) {
            f.set_dt(self.ending_on_write(dt, 0.0, write_index));
        }
        let mut steps = 0;
        while f.time() < self.end - 0.5 * f.dt() {
            if let Some(a) = self.adjust {
                let dt = self.ending_on_write(a.next(f), f.time() - start, write_index);
                f.set_dt(dt);
            }
            f.step(&coupling(steps))?;
            steps += 1;
            on_step(f, steps);
            let write = match self.write {
                None => false,
                Some(WriteControl::TimeStep(n)) => steps % n.max(1) == 0,
                Some(WriteControl::RunTime(wi) | WriteControl::AdjustableRunTime(wi)) => {
                    let index = ((f.time() - start + 0.5 * f.dt()) / wi) as usize;
                    let due = index > write_index;
                    write_index = write_index.max(index);
                    due
                }
            };
            if write {
                on_write(f, steps)?;
            }
        }
        Ok(steps)
    }
}
