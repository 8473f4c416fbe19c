//! The coupling loop: the one place where the DEM steps and, every N DEM steps (N =
//! `fluid.coupling_interval`, fixed or adaptive), couples with the fluid. `grit run`'s produce
//! stage (hence `grit stress`) and the coupled benchmarks run it; what each does around the DEM
//! steps (files, checkpoints, watchdogs, progress, samples) comes through [`CouplingHooks`].
use super::{CouplingSample, Production};
use crate::dem::DemBackend;
use crate::error::Result;

/// What the bookkeeping and coupling before a DEM step report.
pub struct StepEvents {
    /// A coupling step happened: its sample.
    pub sample: Option<CouplingSample>,
    /// The produced or deleted count changed.
    pub sand_changed: bool,
}

/// The caller's side of the coupling loop: it holds the DEM the loop steps and acts around the
/// DEM steps.
pub trait CouplingHooks {
    /// The DEM the loop steps.
    fn dem(&mut self) -> &mut dyn DemBackend;
    /// After the bookkeeping and the coupling (if due) of stage step `step`, before the DEM
    /// steps that follow it: the most DEM steps to run before the next call.
    fn before_steps(&mut self, step: u64, events: &StepEvents, prod: &Production) -> Result<u64>;
    /// After the DEM steps from stage step `from` to stage step `to`.
    fn after_steps(&mut self, from: u64, to: u64, prod: &Production) -> Result<()>;
}

/// Hooks that only observe: `observe` gets the stage step, its events, the coupled state and
/// the DEM before the DEM steps that follow the step.
struct Observed<'d, F> {
    dem: &'d mut dyn DemBackend,
    observe: F,
}

impl<F: FnMut(u64, &StepEvents, &Production, &dyn DemBackend)> CouplingHooks for Observed<'_, F> {
    fn dem(&mut self) -> &mut dyn DemBackend {
        &mut *self.dem
    }
    fn before_steps(&mut self, step: u64, events: &StepEvents, prod: &Production) -> Result<u64> {
        (self.observe)(step, events, prod, &*self.dem);
        Ok(u64::MAX)
    }
    fn after_steps(&mut self, _: u64, _: u64, _: &Production) -> Result<()> {
        Ok(())
    }
}

impl Production {
    /// The coupled loop: the hooks' DEM from stage step `from` (0, or where a checkpoint stood)
    /// to stage step `steps`. Before
    /// each DEM step the production bookkeeping, and every `interval` steps the coupling step
    /// (the interval of each period: fixed, or picked by the adaptive rule at the coupling step
    /// that starts it); the DEM runs as many steps at once as its backend likes, up to the next
    /// coupling step and the hooks' limit. At the end (also after a failure) the servo, if
    /// any, stops.
    pub fn advance(&mut self, from: u64, steps: u64, hooks: &mut impl CouplingHooks) -> Result<()> {
        let looped = self.advance_steps(from, steps, hooks);
        let finished = self.finish(hooks.dem());
        looped.and(finished)
    }

    fn advance_steps(
        &mut self,
        from: u64,
        steps: u64,
        hooks: &mut impl CouplingHooks,
    ) -> Result<()> {
        let mut step = from;
        while step < steps {
            let events = self.before_step(hooks.dem(), step)?;
            let within = hooks.before_steps(step, &events, self)?;
            let dem = hooks.dem();
            let k = dem
                .chunk()
                .min(self.steps_to_coupling(step))
                .min(within)
                .min(steps - step);
            dem.run(k)?;
            hooks.after_steps(step, step + k, self)?;
            step += k;
        }
        Ok(())
    }

    /// [`Production::advance`] without the stage's files (the benchmarks): `observe` gets the
    /// stage step and its events before the DEM steps that follow it.
    pub fn run(
        &mut self,
        dem: &mut dyn DemBackend,
        steps: u64,
        observe: impl FnMut(u64, &StepEvents, &Production, &dyn DemBackend),
    ) -> Result<()> {
        self.advance(0, steps, &mut Observed { dem, observe })
    }

    /// Before DEM step `step` (0-based within the stage): the production bookkeeping, and the
    /// coupling step when it is due.
    fn before_step(&mut self, dem: &mut dyn DemBackend, step: u64) -> Result<StepEvents> {
        let sand_changed = self.bookkeeping(dem)?;
        self.max_wall_shift = self
            .max_wall_shift
            .max((Self::z_wall(dem) - self.mesh_top()).abs());
        let sample = if step >= self.next_coupling {
            let s = self.couple(dem)?;
            self.next_coupling = step + self.interval;
            Some(s)
        } else {
            None
        };
        Ok(StepEvents {
            sample,
            sand_changed,
        })
    }

    /// DEM steps from stage step `step` to the next coupling step (at least 1).
    fn steps_to_coupling(&self, step: u64) -> u64 {
        self.next_coupling.saturating_sub(step).max(1)
    }

    /// The end of the stage: the servo (if any) stops, the top wall stays where it is.
    fn finish(&self, dem: &mut dyn DemBackend) -> Result<()> {
        if self.servo.is_some() {
            dem.set_servo(None, self.loaded_area)?;
        }
        Ok(())
    }
}
