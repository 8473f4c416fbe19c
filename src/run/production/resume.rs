//! The produce stage in a checkpoint: everything the coupling loop carries from one step to
//! the next (the fluid's fields through its backend, the coupler's cells, N and the adaptive
//! rule, the viscous-force decision, the sand bookkeeping, the last exchange), so that a run
//! killed anywhere in the stage continues bit-identically (tests/resume.rs). The mesh, the
//! coupling parameters and the servo are built again from the case and the stage's opening.
use super::{CouplingSample, Opening, Production, Removed, StageTimers, TwoPhase};
use crate::case::{Case, Fluid as FluidCase, ProduceStage};
use crate::coupling::adaptive::AdaptiveInterval;
use crate::coupling::oscillation::OscillationWatch;
use crate::coupling::viscous_skip::ViscousSkip;
use crate::dem::{DemBackend, Vec3};
use crate::error::{decode_state, encode_state, Result};
use crate::fluid::vof_cuts::CutSample;
use rustc_hash::FxHashSet;
use serde::{Deserialize, Serialize};

const WHO: &str = "produce stage";

#[derive(Serialize, Deserialize)]
struct Saved {
    opening: Opening,
    fluid: Vec<u8>,
    two_phase: Option<TwoPhase>,
    last_cut: Option<CutSample>,
    coupler_cells: Vec<Option<usize>>,
    viscous_force: bool,
    interval: u64,
    adaptive: Option<AdaptiveInterval>,
    next_coupling: u64,
    viscous_skip: ViscousSkip,
    oscillation: Option<OscillationWatch>,
    max_wall_shift: f64,
    mesh_top: f64,
    flow_volumes: [f64; 2],
    initial_mass: f64,
    initial_particles: usize,
    deleted: Vec<Removed>,
    ever: FxHashSet<u64>,
    ever_mass: f64,
    timers: StageTimers,
    coupling_steps: u64,
    last_eps: Vec<f64>,
    last_us: Vec<Vec3>,
    last_sample: CouplingSample,
    last_drag: Vec<Vec3>,
    last_pressure: Vec<Vec3>,
    zone: (usize, f64),
}

impl Production {
    /// The stage's state for a checkpoint; None: its fluid backend does not checkpoint (the
    /// OpenFOAM plugin), and a run killed in the stage resumes at its start.
    pub fn save_state(&self) -> Option<Result<Vec<u8>>> {
        let fluid = self.fluid.save_state()?;
        Some(fluid.and_then(|fluid| {
            encode_state(
                WHO,
                &Saved {
                    opening: self.opening,
                    fluid,
                    two_phase: self.two_phase.clone(),
                    last_cut: self.last_cut,
                    coupler_cells: self.coupler.last_cells().to_vec(),
                    viscous_force: self.params.viscous_force,
                    interval: self.interval,
                    adaptive: self.adaptive.clone(),
                    next_coupling: self.next_coupling,
                    viscous_skip: self.viscous_skip.clone(),
                    oscillation: self.oscillation.clone(),
                    max_wall_shift: self.max_wall_shift,
                    mesh_top: self.mesh_top(),
                    flow_volumes: self.flow_volumes,
                    initial_mass: self.initial_mass,
                    initial_particles: self.initial_particles,
                    deleted: self.deleted.clone(),
                    ever: self.ever.clone(),
                    ever_mass: self.ever_mass,
                    timers: self.timers,
                    coupling_steps: self.coupling_steps,
                    last_eps: self.last_eps.clone(),
                    last_us: self.last_us.clone(),
                    last_sample: self.last_sample,
                    last_drag: self.last_drag.clone(),
                    last_pressure: self.last_pressure.clone(),
                    zone: self.zone,
                },
            )
        }))
    }

    /// The stage of a checkpoint: built again as it opened, then its state. The DEM, already
    /// restored, is read and left as it is (its outlet is open and its servo on).
    pub fn resume(
        case: &Case,
        fc: &FluidCase,
        stage: &ProduceStage,
        dem: &dyn DemBackend,
        state: &[u8],
    ) -> Result<Self> {
        let s: Saved = decode_state(WHO, state)?;
        let (mut p, _) = Self::build(case, fc, stage, dem, s.opening)?;
        // The mesh where the checkpoint's was (then the fluid's state, which says it rests).
        p.move_mesh_to(s.mesh_top, false)?;
        p.fluid.load_state(&s.fluid)?;
        p.fluid.set_viscous_stress(s.viscous_force);
        p.params.viscous_force = s.viscous_force;
        p.coupler.params.viscous_force = s.viscous_force;
        p.coupler.set_last_cells(s.coupler_cells);
        p.two_phase = s.two_phase;
        p.last_cut = s.last_cut;
        p.interval = s.interval;
        p.adaptive = s.adaptive;
        p.next_coupling = s.next_coupling;
        p.viscous_skip = s.viscous_skip;
        p.oscillation = s.oscillation;
        p.max_wall_shift = s.max_wall_shift;
        p.flow_volumes = s.flow_volumes;
        p.initial_mass = s.initial_mass;
        p.initial_particles = s.initial_particles;
        p.deleted = s.deleted;
        p.ever = s.ever;
        p.ever_mass = s.ever_mass;
        p.timers = s.timers;
        p.coupling_steps = s.coupling_steps;
        p.last_eps = s.last_eps;
        p.last_us = s.last_us;
        p.last_sample = s.last_sample;
        p.last_drag = s.last_drag;
        p.last_pressure = s.last_pressure;
        p.zone = s.zone;
        Ok(p)
    }
}
