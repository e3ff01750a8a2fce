//! The closed loop: plant (1)-(3) driven by a controller, integrated by RK4 on the stage grid of
//! [`crate::reference`], with records and the indices of [`crate::metrics`] (MIAC (44) and the
//! rest) accumulated step by step.
//!
//! There is one loop, [`closed_loop::ClosedLoop`], generic over its stages
//! ([`stages`]: plant, reference source, disturbance, controller, actuator, sampling,
//! environment, recorder). [`Run`] chooses the stages once per run from its [`RunConfig`]: the
//! paper's configuration gets zero-sized stages that compile away; actuators, sampled-data
//! control and the environment are other implementations of the same stages, in the same loop.
//!
//! | module | what |
//! |---|---|
//! | [`config`] | [`RunConfig`], [`OptionalStages`], validation and the memory budget |
//! | [`stages`] | the stage traits and their implementations |
//! | [`closed_loop`] | the loop and its right-hand side |
//! | [`records`] | [`Records`], [`ExtraRecords`], [`RunOutput`], the recorder stage |
//! | [`divergence`] | [`Status`] and the checks that stop a diverging run |
//! | [`run`] | [`Run`]: resumable runs, fed the reference in chunks |
//! | [`lanes`] | several runs of the paper's loop stepped at once, one per SIMD lane (batches) |
//! | [`run_settings`] | [`run_settings::RunSettings`]: the run's own settings (dt, t_final, records, seed, ...), checked |
//! | [`chunks`] | the reference chunks callers hand to runs, and batch calls, checked |
//! | [`plant_step`] | the step API: the plant stepped from outside with a held force (MPC, RL), one or many (the loop with the [`plant_step::Held`] sampling stage) |
//! | [`plant_batch`] | the stepped plants as `usvcore.Plant` / `usvcore.PlantBatch` hold them: indices, shapes and steps checked |
//! | [`control_step`] | a built-in controller run one control instant at a time by the [`stages::Sampled`] stage |
//!
//! State vector (12 entries): `[eta (3), nu (3), controller states (6)]`. With continuous-time
//! control the controller is evaluated at every RK4 stage, so observer and PID states are
//! integrated with the plant.
//!
//! A [`Run`] is resumable: it takes the reference in chunks (stage samples in order, each chunk
//! ending on a step boundary) and keeps the full loop state in between, so a long run never
//! needs its whole reference in memory. Feeding the samples in one chunk or in many gives the
//! same result bit for bit; [`simulate`] is the one-chunk case.
//!
//! Work that depends only on time leaves the stage evaluation: the disturbance `d(t)` is
//! evaluated once per stage time for a whole chunk ([`crate::disturbance::StageDisturbance`], by
//! angle addition), not once per RK4 stage.

pub mod chunks;
pub mod closed_loop;
pub mod config;
pub mod control_step;
pub mod divergence;
pub mod lanes;
pub mod plant_batch;
pub mod plant_step;
pub mod records;
pub mod run;
pub mod run_settings;
pub mod stages;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_chunks;
#[cfg(test)]
mod tests_lanes;
#[cfg(test)]
mod tests_options;
#[cfg(test)]
mod tests_stages;

pub use config::{
    check_record_budget, disturbance_from_table, initial_state, n_records, stage_times,
    stages_at_once, OptionalStages, RunConfig, State, CHUNK_STEPS, DEFAULT_DIVERGENCE_BOUND,
    DEFAULT_MAX_RECORD_BYTES, N_STATE, REFERENCE_BYTES_PER_STAGE, VALUES_PER_SAMPLE,
};
pub use divergence::Status;
pub use records::{ExtraRecords, Records, RunOutput};
pub use run::Run;

use crate::controller::Controller;
use crate::error::{CoreError, CoreResult};
use crate::reference::RefSample;

/// Run the closed loop. `reference` holds the reference at every stage time of `cfg.grid`.
pub fn simulate(cfg: &RunConfig, reference: &[RefSample]) -> CoreResult<RunOutput> {
    let mut run = Run::new(cfg.clone())?;
    check_reference_len(cfg, reference)?;
    run.advance(reference)?;
    run.finish()
}

/// [`simulate`] with a controller of the caller's own (`cfg.controller` is not used), for
/// controllers defined outside the core and for benches (a zero controller gives the bare plant).
pub fn simulate_with<C: Controller>(
    cfg: &RunConfig,
    controller: &C,
    reference: &[RefSample],
) -> CoreResult<RunOutput> {
    let mut run = Run::new_with(cfg.clone(), controller)?;
    check_reference_len(cfg, reference)?;
    run.advance_with(controller, reference)?;
    run.finish_with(controller)
}

fn check_reference_len(cfg: &RunConfig, reference: &[RefSample]) -> CoreResult<()> {
    let expected = cfg.grid.n_stages();
    if reference.len() as u64 != expected {
        return Err(CoreError::ReferenceLength {
            expected: expected as usize,
            got: reference.len(),
        });
    }
    Ok(())
}
