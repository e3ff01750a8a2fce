//! The stages of the closed loop of [`crate::simulation::closed_loop`], one trait each, and their
//! implementations. The loop is generic over them and monomorphised per run, so a stage that does
//! nothing (a zero-sized type: [`Ideal`], [`Continuous`], [`StillWater`]) compiles away and the
//! paper's configuration runs the same code it would if written by hand.
//!
//! | stage | trait | implementations |
//! |---|---|---|
//! | plant | [`VesselDynamics`] | [`crate::vessel::Vessel`] (1)-(6) |
//! | reference source | [`StageSamples`] | slices of [`crate::reference::RefSample`], [`crate::reference::RefColumns`], the paper's paths |
//! | disturbance | [`DisturbanceStage`] | [`StageDisturbance`] (bias plus harmonics, (43)) |
//! | controller | [`Controller`] | C3, C2, C1, open loop ([`crate::controller`]) |
//! | actuator | [`ActuatorStage`] | [`Ideal`], [`Actuator`] (force limits, water-jet (7)) |
//! | sampling | [`SamplingStage`] | [`Continuous`], [`Sampled`] (zero-order hold, noise, delay) |
//! | environment | [`EnvironmentStage`] | [`StillWater`], [`EnvRuntime`] (current, wind, waves) |
//! | recorder | [`crate::simulation::records::Recorder`] | paper records, records with the optional stages |

use crate::actuator::{Actuator, ActuatorOutput};
use crate::controller::{Controller, CtrlState, Measurement};
use crate::disturbance::StageDisturbance;
use crate::environment::{EnvRuntime, EnvStage};
use crate::reference::RefSample;
use crate::rng::{Rng, Stream};
use crate::sampling::{Sampling, Schedule};
use crate::simulation::config::State;
use crate::simulation::divergence::problem;
use nalgebra::Vector3;
use std::collections::VecDeque;

pub use crate::reference::StageSamples;
pub use crate::vessel::VesselDynamics;

/// The disturbance stage: `d` at stage `k` of the run's time grid (stages in order).
pub trait DisturbanceStage {
    fn at(&mut self, k: u64) -> Vector3<f64>;
}

impl DisturbanceStage for StageDisturbance {
    #[inline]
    fn at(&mut self, k: u64) -> Vector3<f64> {
        StageDisturbance::at(self, k)
    }
}

/// The actuator stage: what force the plant gets for a command.
pub trait ActuatorStage {
    /// Whether any limit is configured (the controller's observer then sees the delivered force,
    /// [`Controller::state_dot_applied`]).
    fn is_active(&self) -> bool;
    /// The output before the first command.
    fn initial(&self) -> ActuatorOutput;
    /// Deliver `command` after `prev`; `period` is the control period (rate limits apply) or
    /// `None` (continuous-time control).
    fn apply(
        &self,
        command: &Vector3<f64>,
        prev: &ActuatorOutput,
        period: Option<f64>,
    ) -> ActuatorOutput;
}

/// The paper's ideal actuator, `tau = tau_c`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Ideal;

impl ActuatorStage for Ideal {
    #[inline]
    fn is_active(&self) -> bool {
        false
    }
    #[inline]
    fn initial(&self) -> ActuatorOutput {
        ActuatorOutput::forces(Vector3::zeros())
    }
    #[inline]
    fn apply(&self, command: &Vector3<f64>, _: &ActuatorOutput, _: Option<f64>) -> ActuatorOutput {
        ActuatorOutput::forces(*command)
    }
}

impl ActuatorStage for Actuator {
    #[inline]
    fn is_active(&self) -> bool {
        Actuator::is_active(self)
    }
    #[inline]
    fn initial(&self) -> ActuatorOutput {
        Actuator::initial(self)
    }
    #[inline]
    fn apply(
        &self,
        command: &Vector3<f64>,
        prev: &ActuatorOutput,
        period: Option<f64>,
    ) -> ActuatorOutput {
        Actuator::apply(self, command, prev, period)
    }
}

/// The environment stage: loads and relative velocities beyond the lumped disturbance.
pub trait EnvironmentStage {
    /// What one RK4 stage needs from the environment.
    type Stage: Copy;
    /// Stage inputs of the step `[t, t + h]` from the pose and velocity at its start, and the
    /// wave elevation there.
    fn stages(
        &mut self,
        t: f64,
        h: f64,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
    ) -> ([Self::Stage; 3], f64);
    /// `nu-dot` of `plant` under `force` (control plus lumped disturbance) at one stage;
    /// `plant_forces` is the still-water plant's `(C(nu) + D(nu)) nu` at `nu` when the loop
    /// already has it ([`StageForce::model_forces`]).
    fn acceleration<P: VesselDynamics>(
        &self,
        plant: &P,
        stage: &Self::Stage,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
        force: &Vector3<f64>,
        plant_forces: Option<&Vector3<f64>>,
    ) -> Vector3<f64>;
    /// The environment's load on the hull relative to the still-water plant.
    fn load<P: VesselDynamics>(
        &self,
        plant: &P,
        stage: &Self::Stage,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
    ) -> Vector3<f64>;
    /// Advance the environment's random processes by `h` (after a step).
    fn advance(&mut self, h: f64);
}

/// Still water without wind: the paper's plant.
#[derive(Debug, Clone, Copy, Default)]
pub struct StillWater;

impl EnvironmentStage for StillWater {
    type Stage = ();
    #[inline]
    fn stages(&mut self, _: f64, _: f64, _: &Vector3<f64>, _: &Vector3<f64>) -> ([(); 3], f64) {
        ([(); 3], 0.0)
    }
    #[inline(always)]
    fn acceleration<P: VesselDynamics>(
        &self,
        plant: &P,
        _: &(),
        _: &Vector3<f64>,
        nu: &Vector3<f64>,
        force: &Vector3<f64>,
        plant_forces: Option<&Vector3<f64>>,
    ) -> Vector3<f64> {
        match plant_forces {
            Some(vf) => plant.acceleration_given(vf, force),
            None => plant.acceleration(nu, force),
        }
    }
    #[inline]
    fn load<P: VesselDynamics>(
        &self,
        _: &P,
        _: &(),
        _: &Vector3<f64>,
        _: &Vector3<f64>,
    ) -> Vector3<f64> {
        Vector3::zeros()
    }
    #[inline]
    fn advance(&mut self, _: f64) {}
}

impl EnvironmentStage for EnvRuntime {
    type Stage = EnvStage;
    #[inline]
    fn stages(
        &mut self,
        t: f64,
        h: f64,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
    ) -> ([EnvStage; 3], f64) {
        EnvRuntime::stages(self, t, h, eta, nu)
    }
    #[inline(always)]
    fn acceleration<P: VesselDynamics>(
        &self,
        plant: &P,
        stage: &EnvStage,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
        force: &Vector3<f64>,
        _: Option<&Vector3<f64>>, // a current makes the plant's velocity the relative one
    ) -> Vector3<f64> {
        EnvRuntime::acceleration(self, plant, stage, eta, nu, force)
    }
    #[inline]
    fn load<P: VesselDynamics>(
        &self,
        plant: &P,
        stage: &EnvStage,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
    ) -> Vector3<f64> {
        EnvRuntime::load(self, plant, stage, eta, nu)
    }
    #[inline]
    fn advance(&mut self, h: f64) {
        EnvRuntime::advance(self, h)
    }
}

/// What the controller side of one RK4 stage gives the plant and the records.
#[derive(Debug, Clone, Copy)]
pub struct StageForce {
    /// What the actuator delivers (`act.tau` acts on the plant).
    pub act: ActuatorOutput,
    /// Derivative of the controller states carried in the loop state (`x[6..]`).
    pub z_dot: CtrlState,
    /// The controller's command.
    pub tau_command: Vector3<f64>,
    /// The observer's estimate (zero without an observer).
    pub d_hat: Vector3<f64>,
    /// `(C(nu) + D(nu)) nu` of the controller's nominal model at this stage's `nu`, when the
    /// controller evaluated it here ([`Controller::control_with_forces`]; continuous-time control
    /// only: a sampled or held output was computed at another state).
    pub model_forces: Option<Vector3<f64>>,
}

/// Actuator updates of a run, and those in which a limit was active.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ActuatorCounts {
    pub updates: u64,
    pub limited: u64,
}

impl ActuatorCounts {
    /// Count one actuator update, which gave `act`.
    #[inline(always)]
    pub fn count(&mut self, act: &ActuatorOutput) {
        self.updates += 1;
        self.limited += u64::from(act.limited);
    }
}

/// The sampling stage: when the controller runs, and how its output reaches the plant.
pub trait SamplingStage {
    /// Set the controller's initial state from the first measurement at `t = 0` (into the loop
    /// state `x[6..]`, or the stage's own).
    fn initialise<C: Controller>(
        &mut self,
        controller: &C,
        x: &mut State,
        eta0: &Vector3<f64>,
        nu0: &Vector3<f64>,
        r0: &RefSample,
    );

    /// At the start of step `step` (time `t`, loop state `x`, reference `r`): the control update
    /// if one is due. Returns why the run must stop, if it must.
    #[allow(clippy::too_many_arguments)]
    fn update<C: Controller, A: ActuatorStage>(
        &mut self,
        controller: &C,
        actuator: &A,
        step: u64,
        t: f64,
        x: &State,
        r: &RefSample,
        counts: &mut ActuatorCounts,
        bound: f64,
    ) -> Option<String>;

    /// The controller side of one RK4 stage: `m` is the stage's measurement, `z` the controller
    /// states of the loop state, `idle` the actuator's initial output.
    fn stage<C: Controller, A: ActuatorStage>(
        &self,
        controller: &C,
        actuator: &A,
        idle: &ActuatorOutput,
        m: &Measurement<'_>,
        z: &CtrlState,
    ) -> StageForce;

    /// Count the actuator update of the first stage of a step, if this stage updates per step.
    fn count_step(&self, force: &StageForce, counts: &mut ActuatorCounts);

    /// The controller's discrete update at the start of a step (a path follower's leg), on the
    /// states this stage keeps in the loop state. Default (the sampling stages that update the
    /// controller at their control instants): none.
    #[inline(always)]
    fn discrete_update<C: Controller>(&self, controller: &C, x: &mut State, m: &Measurement<'_>) {
        let _ = (controller, x, m);
    }

    /// The controller's states at the loop state `x` (`x[6..]`, or the stage's own).
    #[inline(always)]
    fn law_states(&self, x: &State) -> CtrlState {
        CtrlState::from_fn(|i, _| x[6 + i])
    }
}

/// Continuous-time control (the paper's): the controller and its observer are evaluated at every
/// RK4 stage and their states integrated with the plant in `x[6..]`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Continuous;

impl SamplingStage for Continuous {
    #[inline]
    fn initialise<C: Controller>(
        &mut self,
        controller: &C,
        x: &mut State,
        eta0: &Vector3<f64>,
        nu0: &Vector3<f64>,
        r0: &RefSample,
    ) {
        let m0 = Measurement::new(0.0, *eta0, *nu0, r0);
        x.fixed_rows_mut::<{ crate::controller::CTRL_STATES }>(6)
            .copy_from(&controller.initial_state(&m0));
    }

    #[inline]
    fn update<C: Controller, A: ActuatorStage>(
        &mut self,
        _: &C,
        _: &A,
        _: u64,
        _: f64,
        _: &State,
        _: &RefSample,
        _: &mut ActuatorCounts,
        _: f64,
    ) -> Option<String> {
        None
    }

    #[inline(always)]
    fn stage<C: Controller, A: ActuatorStage>(
        &self,
        controller: &C,
        actuator: &A,
        idle: &ActuatorOutput,
        m: &Measurement<'_>,
        z: &CtrlState,
    ) -> StageForce {
        let (out, model_forces) = controller.control_with_forces(m, z);
        let act = actuator.apply(&out.tau, idle, None);
        let z_dot = if actuator.is_active() {
            controller.state_dot_applied(&out, &act.tau)
        } else {
            out.state_dot
        };
        StageForce {
            act,
            z_dot,
            tau_command: out.tau,
            d_hat: out.d_hat,
            model_forces,
        }
    }

    #[inline]
    fn count_step(&self, force: &StageForce, counts: &mut ActuatorCounts) {
        counts.count(&force.act);
    }

    #[inline]
    fn discrete_update<C: Controller>(&self, controller: &C, x: &mut State, m: &Measurement<'_>) {
        let mut z = self.law_states(x);
        controller.discrete_update(m, &mut z);
        x.fixed_rows_mut::<{ crate::controller::CTRL_STATES }>(6)
            .copy_from(&z);
    }
}

/// The zero-order hold of sampled-data control: what the actuator delivers from one update to
/// the next, with the command and the estimate it came from. [`Sampled`] sets it from the
/// controller; [`crate::simulation::plant_step::Held`] from the caller of the step API.
#[derive(Debug, Clone, Copy)]
pub struct Hold {
    act: ActuatorOutput,
    tau_command: Vector3<f64>,
    d_hat: Vector3<f64>,
}

impl Hold {
    /// Holding the actuator's `initial` output, `tau_command` its command, no estimate.
    pub fn new(initial: ActuatorOutput, tau_command: Vector3<f64>) -> Self {
        Self {
            act: initial,
            tau_command,
            d_hat: Vector3::zeros(),
        }
    }

    /// Deliver `tau_command` through `actuator` (its rate limits act over `period`, from the
    /// output held now) and hold it, with the estimate `d_hat`; the update is counted.
    #[inline]
    pub fn set<A: ActuatorStage>(
        &mut self,
        actuator: &A,
        tau_command: &Vector3<f64>,
        d_hat: &Vector3<f64>,
        period: f64,
        counts: &mut ActuatorCounts,
    ) {
        self.act = actuator.apply(tau_command, &self.act, Some(period));
        self.tau_command = *tau_command;
        self.d_hat = *d_hat;
        counts.count(&self.act);
    }

    /// What the actuator delivers.
    pub fn output(&self) -> &ActuatorOutput {
        &self.act
    }

    /// The command the held output came from.
    pub fn tau_command(&self) -> &Vector3<f64> {
        &self.tau_command
    }

    /// The estimate held with it (zero without an observer).
    pub fn d_hat(&self) -> &Vector3<f64> {
        &self.d_hat
    }

    /// The held output as every RK4 stage of a step sees it (no controller states in the loop
    /// state: they are the sampling stage's own).
    #[inline(always)]
    pub fn force(&self) -> StageForce {
        StageForce {
            act: self.act,
            z_dot: CtrlState::zeros(),
            tau_command: self.tau_command,
            d_hat: self.d_hat,
            model_forces: None,
        }
    }
}

/// Sampled-data control ([`crate::sampling`]): every `T_c` the plant is measured (with noise,
/// after the delay), the controller and actuator update and the controller states take an Euler
/// step `z += T_c z-dot`; in between the actuator output is held ([`Hold`], zero-order hold) and
/// the plant alone is integrated (the loop state's `x[6..]` stay zero).
#[derive(Debug, Clone)]
pub struct Sampled {
    schedule: Schedule,
    sampling: Sampling,
    z: CtrlState,
    rng: Rng,
    /// Measurements waiting out the delay.
    delay_line: VecDeque<(Vector3<f64>, Vector3<f64>)>,
    /// The measurement at `t = 0`, taken before the loop, used by the first update.
    first: Option<(Vector3<f64>, Vector3<f64>)>,
    hold: Hold,
}

impl Sampled {
    /// The stage for a run from `x0` (the first measurement is taken here, so it draws the first
    /// noise samples of `seed`'s measurement stream).
    pub fn new(
        schedule: Schedule,
        sampling: &Sampling,
        initial: ActuatorOutput,
        x0: &State,
        seed: u64,
    ) -> Self {
        let mut rng = Rng::stream(seed, Stream::MeasurementNoise);
        let y0 = measure(x0, sampling, schedule.noisy, &mut rng);
        let mut delay_line = VecDeque::with_capacity(schedule.delay_periods + 1);
        for _ in 0..schedule.delay_periods {
            delay_line.push_back(y0);
        }
        Self {
            schedule,
            sampling: sampling.clone(),
            z: CtrlState::zeros(),
            rng,
            delay_line,
            first: Some(y0),
            hold: Hold::new(initial, Vector3::zeros()),
        }
    }

    /// The stage of a controller stepped by a caller who hands it each measurement
    /// ([`crate::simulation::control_step::ControlStepper`]): an update at every step it is
    /// asked for, on the state it is given (no noise, no delay), `period` the Euler step of the
    /// controller states and the span of the actuator's rate limits.
    pub fn exact(period: f64, initial: ActuatorOutput) -> Self {
        Self {
            schedule: Schedule {
                substeps: 1,
                delay_periods: 0,
                noisy: false,
            },
            sampling: Sampling {
                period,
                delay: 0.0,
                noise_eta: Vector3::zeros(),
                noise_nu: Vector3::zeros(),
            },
            z: CtrlState::zeros(),
            rng: Rng::stream(0, Stream::MeasurementNoise),
            delay_line: VecDeque::new(),
            first: None,
            hold: Hold::new(initial, Vector3::zeros()),
        }
    }

    /// The controller states.
    pub fn states(&self) -> &CtrlState {
        &self.z
    }

    /// The control period.
    pub fn period(&self) -> f64 {
        self.sampling.period
    }

    /// The output held now.
    pub fn hold(&self) -> &Hold {
        &self.hold
    }

    /// What an update of a stage made by [`Sampled::exact`] changes (the controller states and
    /// the hold), to put back with [`Sampled::restore`].
    pub fn saved(&self) -> (CtrlState, Hold) {
        (self.z, self.hold)
    }

    /// Back to the states and hold of [`Sampled::saved`].
    pub fn restore(&mut self, (z, hold): (CtrlState, Hold)) {
        (self.z, self.hold) = (z, hold);
    }
}

/// The measurement of `[eta, nu]` of the loop state `x`, noisy if `noisy`.
#[inline]
fn measure(x: &State, smp: &Sampling, noisy: bool, rng: &mut Rng) -> (Vector3<f64>, Vector3<f64>) {
    let mut eta = Vector3::new(x[0], x[1], x[2]);
    let mut nu = Vector3::new(x[3], x[4], x[5]);
    if noisy {
        for i in 0..3 {
            eta[i] += smp.noise_eta[i] * rng.normal();
        }
        for i in 0..3 {
            nu[i] += smp.noise_nu[i] * rng.normal();
        }
    }
    (eta, nu)
}

impl SamplingStage for Sampled {
    fn initialise<C: Controller>(
        &mut self,
        controller: &C,
        _: &mut State,
        eta0: &Vector3<f64>,
        nu0: &Vector3<f64>,
        r0: &RefSample,
    ) {
        let (eta, nu) = self.first.unwrap_or((*eta0, *nu0));
        let m0 = Measurement::new(0.0, eta, nu, r0);
        self.z = controller.initial_state(&m0);
    }

    fn update<C: Controller, A: ActuatorStage>(
        &mut self,
        controller: &C,
        actuator: &A,
        step: u64,
        t: f64,
        x: &State,
        r: &RefSample,
        counts: &mut ActuatorCounts,
        bound: f64,
    ) -> Option<String> {
        if step % self.schedule.substeps != 0 {
            return None;
        }
        let y = match self.first.take() {
            Some(y0) => y0,
            None => measure(x, &self.sampling, self.schedule.noisy, &mut self.rng),
        };
        // Without a delay the measurement is used now (no trip through the delay line, which
        // a `ControlStepper`'s copy of this stage would allocate at every update).
        let (eta_m, nu_m) = if self.schedule.delay_periods == 0 {
            y
        } else {
            self.delay_line.push_back(y);
            self.delay_line.pop_front().unwrap_or(y)
        };
        let m = Measurement::new(t, eta_m, nu_m, r);
        if C::PATH {
            controller.discrete_update(&m, &mut self.z);
        }
        let out = controller.control(&m, &self.z);
        let period = self.sampling.period;
        self.hold
            .set(actuator, &out.tau, &out.d_hat, period, counts);
        self.z += controller.state_dot_applied(&out, &self.hold.act.tau) * period;
        let z_name = |i: usize| format!("controller state z[{i}]");
        problem(self.z.as_slice(), z_name, bound, false)
    }

    #[inline]
    fn stage<C: Controller, A: ActuatorStage>(
        &self,
        _: &C,
        _: &A,
        _: &ActuatorOutput,
        _: &Measurement<'_>,
        _: &CtrlState,
    ) -> StageForce {
        self.hold.force()
    }

    #[inline]
    fn count_step(&self, _: &StageForce, _: &mut ActuatorCounts) {}

    fn law_states(&self, _: &State) -> CtrlState {
        self.z
    }
}
