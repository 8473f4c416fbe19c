//! What a checkpoint keeps of a native fluid solver: every field a step reads from the steps
//! before it (the fields, the old-time values, the last coupling input and the derived
//! outputs the next exchange reads), and the step size. The mesh, the properties and the
//! boundary conditions come from the case again. A state loads only into a solver of the
//! same shape (each field's length as the solver built from the case has it), so a
//! checkpoint of another mesh is refused in words.
use super::StepReport;

/// Whether a field from a checkpoint fits the solver's field it replaces.
pub(super) trait SameShape {
    fn same_shape(&self, _now: &Self) -> bool {
        true
    }
}
impl<T> SameShape for Vec<T> {
    fn same_shape(&self, now: &Self) -> bool {
        self.len() == now.len()
    }
}
impl SameShape for f64 {}
impl SameShape for u64 {}
impl SameShape for bool {}
impl SameShape for StepReport {}

/// `save_state` and `load_state` for a solver type: the listed fields (with `ctl.dt`) copied
/// into a serialisable struct and back.
macro_rules! solver_state {
    ($solver:ty, $who:literal, $state:ident { $($f:ident : $t:ty),* $(,)? }) => {
        #[derive(serde::Serialize, serde::Deserialize)]
        struct $state {
            dt: f64,
            $($f: $t),*
        }
        impl $solver {
            /// The solver's state for a checkpoint (src/fluid/state.rs).
            pub fn save_state(&self) -> Result<Vec<u8>> {
                crate::error::encode_state(
                    $who,
                    &$state { dt: self.ctl.dt, $($f: self.$f.clone()),* },
                )
            }
            /// Continue from the state [`Self::save_state`] wrote.
            pub fn load_state(&mut self, bytes: &[u8]) -> Result<()> {
                use super::state::SameShape;
                let s: $state = crate::error::decode_state($who, bytes)?;
                $(
                    if !s.$f.same_shape(&self.$f) {
                        return Err(GritError::Backend {
                            backend: $who.into(),
                            message: format!(
                                "the checkpoint's field {} does not fit this mesh: the checkpoint is of another case",
                                stringify!($f)
                            ),
                        });
                    }
                )*
                self.ctl.dt = s.dt;
                $(self.$f = s.$f;)*
                Ok(())
            }
        }
    };
}
pub(super) use solver_state;

#[cfg(test)]
mod tests {
    use crate::fluid::vof::NativeVof;
    use crate::fluid::vof_cases::{porous_flood, PorousFlood};
    use crate::fluid::vof_setup::{FluidSetup, Phases, VofBackend};
    use crate::fluid::{CouplingFields, FluidBackend, FluidProps};

    /// The bed's coupling fields at step `k`: the void fraction breathing by 1 % (so that
    /// ∂ε/∂t and the old-time fields matter).
    fn fields(bed: &CouplingFields, k: usize) -> CouplingFields {
        let mut f = bed.clone();
        let s = 1.0 + 0.01 * (k as f64).sin();
        f.eps.iter_mut().for_each(|e| {
            if *e < 1.0 {
                *e *= s
            }
        });
        f
    }

    fn run(f: &mut NativeVof, bed: &CouplingFields, steps: std::ops::Range<usize>) {
        for k in steps {
            f.step(&fields(bed, k)).unwrap();
        }
    }

    /// Every field a fluid hands out, as bits.
    fn bits(f: &NativeVof) -> Vec<u64> {
        let mut v: Vec<f64> = f.u().iter().flatten().copied().collect();
        v.extend(f.p());
        v.extend(f.phi());
        v.extend(f.grad_p().iter().flatten());
        v.extend(f.div_tau().iter().flatten());
        v.extend(f.alpha().unwrap_or(&[]));
        v.extend(f.rho_cells());
        v.push(f.time());
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// A fluid continued from a state after 5 steps equals, bit for bit, the one that ran on
    /// (an independent execution of the same solver); a fluid started afresh does not, and a
    /// state of another phase count or mesh is refused.
    fn continues_bit_identically(setup: &FluidSetup, bed: &CouplingFields) {
        let mut a = NativeVof::new(setup).unwrap();
        run(&mut a, bed, 0..5);
        let state = a.save_state().unwrap().unwrap();
        run(&mut a, bed, 5..9);
        let mut b = NativeVof::new(setup).unwrap();
        b.load_state(&state).unwrap();
        run(&mut b, bed, 5..9);
        assert!(bits(&a) == bits(&b), "continued from the state");
        let mut c = NativeVof::new(setup).unwrap();
        run(&mut c, bed, 5..9);
        assert!(bits(&a) != bits(&c), "a fresh fluid differs");
    }

    #[test]
    fn a_native_fluid_continues_from_its_state_bit_identically() {
        let (two, bed) = porous_flood(&PorousFlood::default()).unwrap();
        let mut one = two.clone();
        one.phases = Phases::One(FluidProps::WATER);
        one.alpha0 = None;
        continues_bit_identically(&two, &bed);
        continues_bit_identically(&one, &bed);

        let state = NativeVof::new(&one).unwrap().save_state().unwrap().unwrap();
        let e = NativeVof::new(&two)
            .unwrap()
            .load_state(&state)
            .unwrap_err();
        assert!(
            e.to_string().contains("one-phase fluid, the case has two"),
            "{e}"
        );
        let mut coarse = PorousFlood::default();
        coarse.cells[0] = 10;
        let (other, _) = porous_flood(&coarse).unwrap();
        let state = NativeVof::new(&other)
            .unwrap()
            .save_state()
            .unwrap()
            .unwrap();
        let e = NativeVof::new(&two)
            .unwrap()
            .load_state(&state)
            .unwrap_err();
        assert!(e.to_string().contains("does not fit this mesh"), "{e}");
    }
}
