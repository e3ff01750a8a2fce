//! The step API for the Python layer (`usvcore.Plant`, `usvcore.PlantBatch`,
//! `usvcore.ControlStepper`): converts arguments, delegates to `usvcore_core::simulation::plant_step` and
//! `usvcore_core::simulation::control_step`, converts back. Stepping releases the interpreter and takes it
//! back every tick (`DEFAULT_TICK`) to look for Ctrl-C, which stops the step at the end of a
//! chunk of sub-steps and raises `KeyboardInterrupt`; panics are caught here.

use crate::error::BindResult;
use crate::laws::{self, PyLaw, RunLaw};
use crate::{convert, guarded, rows};
use nalgebra::Vector3;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::Instant;
use usvcore_core::actuator::Actuator;
use usvcore_core::batch::DEFAULT_TICK;
use usvcore_core::simulation::control_step::ControlStepper;
use usvcore_core::simulation::initial_state;
use usvcore_core::simulation::plant_batch::{plant_config, PlantBatch};
use usvcore_core::simulation::plant_step::PlantStepper;
use usvcore_core::stage_settings;
use usvcore_core::user_law::UserLaw;

/// `("ok", "")` or `("diverged", reason)`: the status of `p` as Python reads it.
fn status_of(p: &PlantStepper) -> (&'static str, String) {
    (p.status().name(), p.status().reason().into())
}

/// One plant stepped from Python (`usvcore.Plant` wraps it).
#[pyclass(module = "usvcore._core", name = "PlantCore")]
#[derive(Clone)]
pub struct PyPlant {
    inner: PlantStepper,
}

#[pymethods]
impl PyPlant {
    /// `vessel` as `usvcore.Vessel.to_dict()`, the disturbance as `simulate` passes it, `extras`
    /// the dict of `{"seed", "actuator", "current", "wind", "waves"}` (sampling is not allowed:
    /// the caller is the controller).
    #[new]
    #[pyo3(signature = (*, vessel, disturbance_bias, disturbance_terms, dt, divergence_bound, extras=None))]
    fn new(
        vessel: &Bound<'_, PyDict>,
        disturbance_bias: Vec<f64>,
        disturbance_terms: PyReadonlyArray2<'_, f64>,
        dt: f64,
        divergence_bound: f64,
        extras: Option<&Bound<'_, PyDict>>,
    ) -> BindResult<Self> {
        let vessel = convert::vessel(vessel, "vessel")?;
        let disturbance = convert::disturbance(&disturbance_bias, &disturbance_terms)?;
        let extras = match extras {
            Some(e) => Some(stage_settings::optional_stages(&crate::schema::value_of(
                e.as_any(),
            )?)?),
            None => None,
        };
        let cfg = plant_config(vessel, disturbance, dt, divergence_bound, extras)?;
        let inner = guarded("Plant", || Ok(PlantStepper::new(cfg)?))?;
        Ok(Self { inner })
    }

    /// Start again at `state = [eta, nu]` at time `t`; `seed` restarts the environment's random
    /// processes from a new seed.
    #[pyo3(signature = (state, t, seed=None))]
    fn reset(&mut self, state: [f64; 6], t: f64, seed: Option<u64>) -> BindResult<()> {
        let (eta, nu) = initial_state(&state)?;
        guarded("Plant.reset", || Ok(self.inner.reset(eta, nu, t, seed)?))
    }

    /// What `reset(state, t)` would refuse, without resetting (a batch checks every vessel's
    /// new state before it resets any).
    fn check_reset(&self, state: [f64; 6], t: f64) -> BindResult<()> {
        let (eta, nu) = initial_state(&state)?;
        Ok(self.inner.check_reset(&eta, &nu, t)?)
    }

    /// Sub-steps of `dt` in `duration` (an error unless a positive multiple of `dt`).
    fn substeps(&self, duration: f64) -> BindResult<u64> {
        Ok(self.inner.substeps(duration)?)
    }

    /// Hold `tau` for `n` sub-steps (interpreter released; Ctrl-C stops it at the end of a
    /// chunk, the plant left there, and raises `KeyboardInterrupt`).
    fn step(&mut self, py: Python<'_>, tau: [f64; 3], n: u64) -> BindResult<()> {
        let inner = &mut self.inner;
        let tau = Vector3::from(tau);
        let mut interrupt: Option<PyErr> = None;
        let mut last = Instant::now();
        let mut stop = || {
            if last.elapsed() < DEFAULT_TICK {
                return false;
            }
            last = Instant::now();
            let signals = Python::attach(|py| py.check_signals());
            signals.map_err(|e| interrupt = Some(e)).is_err()
        };
        py.detach(|| guarded("Plant.step", || Ok(inner.step_until(&tau, n, &mut stop)?)))?;
        interrupt.map_or(Ok(()), |e| Err(e.into()))
    }

    /// `[eta, nu]` now (a new list).
    fn state(&self) -> [f64; 6] {
        self.inner.state()
    }

    #[getter]
    fn t(&self) -> f64 {
        self.inner.t()
    }

    #[getter]
    fn dt(&self) -> f64 {
        self.inner.config().dt
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.inner.config().seed
    }

    /// The true `d(t)` now.
    fn disturbance(&self) -> [f64; 3] {
        self.inner.disturbance().into()
    }

    /// The force the actuator delivers now.
    fn applied(&self) -> [f64; 3] {
        self.inner.applied().into()
    }

    /// `("ok", "")` or `("diverged", reason)`.
    fn status(&self) -> (&'static str, String) {
        status_of(&self.inner)
    }
}

/// Many plants stepped in one call across threads (`usvcore.PlantBatch` wraps it).
#[pyclass(module = "usvcore._core", name = "PlantBatchCore")]
pub struct PyPlantBatch {
    inner: PlantBatch,
}

#[pymethods]
impl PyPlantBatch {
    /// A batch of copies of `plants` (each in its present state).
    #[new]
    fn new(plants: Vec<PyRef<'_, PyPlant>>) -> BindResult<Self> {
        let plants = plants.iter().map(|p| p.inner.clone()).collect();
        Ok(Self {
            inner: PlantBatch::new(plants)?,
        })
    }

    fn __len__(&self) -> usize {
        self.inner.plants().len()
    }

    /// Reset plant `i` to `state` at `t` (and its environment to `seed`).
    #[pyo3(signature = (i, state, t, seed=None))]
    fn reset(&mut self, i: i64, state: [f64; 6], t: f64, seed: Option<u64>) -> BindResult<()> {
        self.inner.get(i)?;
        let (eta, nu) = initial_state(&state)?;
        guarded("PlantBatch.reset", || {
            Ok(self.inner.reset(i, eta, nu, t, seed)?)
        })
    }

    /// Put a copy of `plant` (in its present state) in place of plant `i`.
    fn replace(&mut self, i: i64, plant: PyRef<'_, PyPlant>) -> BindResult<()> {
        Ok(self.inner.replace(i, plant.inner.clone())?)
    }

    /// Hold row `i` of `tau` (`(n, 3)`) on plant `i` for `substeps` sub-steps, on `threads`
    /// threads with the interpreter released; with `active`, only the plants flagged. Ctrl-C
    /// stops every plant at the end of its present chunk and raises `KeyboardInterrupt`. With
    /// `lanes` (the default) plants in still water are stepped several at once in SIMD lanes,
    /// bit for bit as alone (`usvcore_core::simulation::lanes`).
    #[pyo3(signature = (tau, substeps, threads, active=None, lanes=true))]
    fn step(
        &mut self,
        py: Python<'_>,
        tau: PyReadonlyArray2<'_, f64>,
        substeps: u64,
        threads: usize,
        active: Option<Vec<bool>>,
        lanes: bool,
    ) -> BindResult<()> {
        let (values, shape) = (convert::contiguous(&tau), tau.shape());
        let inner = &mut self.inner;
        let mut interrupt: Option<PyErr> = None;
        let monitor = || {
            let signals = Python::attach(|py| py.check_signals());
            signals.map_err(|e| interrupt = Some(e)).is_ok()
        };
        py.detach(|| {
            guarded("PlantBatch.step", || {
                let active = active.as_deref();
                Ok(inner.step_until(&values, shape, substeps, threads, active, lanes, monitor)?)
            })
        })?;
        interrupt.map_or(Ok(()), |e| Err(e.into()))
    }

    /// `(n, 6)` states `[eta, nu]` (a new array).
    fn states<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray2<f64>>> {
        rows(py, self.inner.states(), 6)
    }

    /// `(n,)` times.
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.times().into_pyarray(py)
    }

    /// `(n, 3)` true disturbances now.
    fn disturbances<'py>(&self, py: Python<'py>) -> BindResult<Bound<'py, PyArray2<f64>>> {
        rows(py, self.inner.disturbances(), 3)
    }

    /// `(n,)` whether each plant diverged.
    fn diverged<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.inner.diverged().into_pyarray(py)
    }

    /// `("ok", "")` or `("diverged", reason)` of plant `i`.
    fn status(&self, i: i64) -> BindResult<(&'static str, String)> {
        Ok(status_of(self.inner.get(i)?))
    }

    /// The sub-step of plant `i`.
    fn dt(&self, i: i64) -> BindResult<f64> {
        Ok(self.inner.get(i)?.config().dt)
    }
}

/// A controller run one control instant at a time (`usvcore.ControlStepper`): a built-in one,
/// or a user's law set with `set_law` (the built-in controller is then a placeholder).
#[pyclass(module = "usvcore._core", name = "ControlStepperCore")]
pub struct PyControlStepper {
    inner: ControlStepper,
    law: Option<RunLaw>,
}

#[pymethods]
impl PyControlStepper {
    /// `controller` and `model` as `simulate` passes them; `actuator` as in `extras`.
    #[new]
    #[pyo3(signature = (*, controller, model, period, actuator=None))]
    fn new(
        controller: &Bound<'_, PyDict>,
        model: &Bound<'_, PyDict>,
        period: f64,
        actuator: Option<&Bound<'_, PyDict>>,
    ) -> BindResult<Self> {
        let model = convert::vessel(model, "controller model")?;
        let spec = convert::controller(controller, Some(model))?;
        let actuator = match actuator {
            Some(a) => {
                usvcore_core::actuator::from_settings(&crate::schema::value_of(a.as_any())?)?
            }
            None => Actuator::Ideal,
        };
        let inner = ControlStepper::new(spec, actuator, period)?;
        Ok(Self { inner, law: None })
    }

    /// Run `law` (a `usvcore._core.Law`, its initial state that of the run to come) from the
    /// next update on, the stepper's states afresh.
    fn set_law(&mut self, law: PyRef<'_, PyLaw>) -> BindResult<()> {
        self.law = Some(law.build()?);
        self.inner.reset();
        Ok(())
    }

    /// `(tau, tau_command, d_hat)` at the control instant `t` with reference row
    /// `[eta_d, eta_d-dot, eta_d-ddot]`.
    fn update(
        &mut self,
        py: Python<'_>,
        t: f64,
        eta: [f64; 3],
        nu: [f64; 3],
        reference: [f64; 9],
    ) -> BindResult<([f64; 3], [f64; 3], [f64; 3])> {
        let sample = usvcore_core::evaluate::reference_row(&reference);
        let (eta, nu) = (Vector3::from(eta), Vector3::from(nu));
        let (inner, law) = (&mut self.inner, self.law.as_ref());
        let u = guarded("ControlStepper.update", || {
            Ok(match law {
                None => inner.update(t, &eta, &nu, &sample),
                Some(UserLaw::Callback(c)) => inner.update_with(c, t, &eta, &nu, &sample),
                Some(UserLaw::Compiled(c)) => inner.update_with(c, t, &eta, &nu, &sample),
            })
        })?;
        // A law that failed (raised, or gave a bad value) is reported as such, not as the NaN
        // it leaves behind.
        if let Some(e) = law.and_then(|l| laws::failure(l, py)) {
            return Err(e.into());
        }
        let u = u?;
        Ok((u.tau.into(), u.tau_command.into(), u.d_hat.into()))
    }

    /// Forget the states (the next update starts afresh); a user's law is dropped (set it
    /// again before the next update).
    fn reset(&mut self) {
        self.inner.reset();
        self.law = None;
    }

    /// The controller's internal states now.
    fn states(&self) -> [f64; 6] {
        let z = self.inner.states();
        [z[0], z[1], z[2], z[3], z[4], z[5]]
    }

    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }
}
