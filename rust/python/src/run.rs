//! Resumable runs and batches for the Python layer.
//!
//! - `TimeGrid`: a run's steps and stage times, laid out once (`usvcore._run.prepare` makes one
//!   per run and hands it to the run's `Run`): the number of steps, the stage samples, the stage
//!   times of a chunk, without `dt` crossing the boundary again.
//! - `Run`: one closed loop fed its reference in chunks (`advance`, interpreter released), closed
//!   by `finish`. `usvcore.simulate` drives one, so a long run never holds its whole reference.
//! - `advance_many`: one chunk for each of many runs, spread over threads with the interpreter
//!   released; the calling thread checks for Ctrl-C and reports progress between ticks.

use crate::convert;
use crate::error::{internal_err, BindError, BindResult};
use crate::laws::{self, PyCallback, PyLaw, RunLaw};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::borrow::Cow;
use std::panic::{catch_unwind, AssertUnwindSafe};
use usvcore_core::batch::{advance_batch, BatchRun};
use usvcore_core::integrator::Integrator;
use usvcore_core::reference::{RefColumns, TimeGrid};
use usvcore_core::simulation::chunks::{check_columns_finite, prepare_batch, ChunkSource};
use usvcore_core::simulation::{self, initial_state, Run, RunConfig, RunOutput, Status};
use usvcore_core::stage_settings;
use usvcore_core::trajectory::PaperPath;
use usvcore_core::user_law;
use usvcore_core::{CoreError, CoreResult};

/// The steps of a run from 0 to `t_final` (`usvcore_core::reference::TimeGrid`), validated once
/// when made; immutable.
#[pyclass(module = "usvcore._core", name = "TimeGrid", frozen)]
pub struct PyTimeGrid {
    grid: TimeGrid,
}

#[pymethods]
impl PyTimeGrid {
    /// The grid of a run of step `dt` to `t_final` (a last, shorter step ends it there).
    #[new]
    fn new(dt: f64, t_final: f64) -> BindResult<Self> {
        crate::guarded("TimeGrid", || {
            Ok(Self {
                grid: TimeGrid::new(dt, t_final)?,
            })
        })
    }

    /// The RK4 step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.grid.dt
    }

    /// The end time (s).
    #[getter]
    fn t_final(&self) -> f64 {
        self.grid.t_final
    }

    /// RK4 steps of the run, `N`.
    #[getter]
    fn n_steps(&self) -> u64 {
        self.grid.n_steps()
    }

    /// Stage samples the run needs, `2 N + 1`.
    #[getter]
    fn n_stages(&self) -> u64 {
        self.grid.n_stages()
    }

    /// The stage times with index in `start..stop`, refused before allocating if the reference
    /// at those times would exceed `max_bytes` (default `DEFAULT_MAX_RECORD_BYTES`).
    #[pyo3(signature = (start, stop, max_bytes = None))]
    fn stage_times<'py>(
        &self,
        py: Python<'py>,
        start: &Bound<'py, PyAny>,
        stop: &Bound<'py, PyAny>,
        max_bytes: Option<&Bound<'py, PyAny>>,
    ) -> BindResult<Bound<'py, PyArray1<f64>>> {
        let start = convert::count(start, "start", 0)?;
        let stop = convert::count(stop, "stop", 0)?;
        let max_bytes = match max_bytes {
            Some(m) => convert::count(m, "max_bytes", 0)?,
            None => simulation::DEFAULT_MAX_RECORD_BYTES,
        };
        let times = simulation::stage_times(&self.grid, start, stop, max_bytes)?;
        Ok(times.into_pyarray(py))
    }

    fn __repr__(&self) -> String {
        let g = &self.grid;
        format!(
            "TimeGrid(dt={:?}, t_final={:?}, n_steps={})",
            g.dt,
            g.t_final,
            g.n_steps()
        )
    }
}

/// The settings of one run: the dict `usvcore._run.PreparedRun.settings` builds, one field per
/// key. A new run setting is one field here, read in [`RunSettings::config`], and one key there.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct RunSettings<'py> {
    plant: Bound<'py, PyDict>,
    controller: Bound<'py, PyDict>,
    /// The nominal vessel of a model-based controller; `None`: the plant itself.
    controller_model: Option<Bound<'py, PyDict>>,
    disturbance_bias: Vec<f64>,
    /// `(n, 5)` rows `[channel, kind, amplitude, omega, phase]`.
    disturbance_terms: PyReadonlyArray2<'py, f64>,
    /// The run's time grid, laid out once by the caller; without it, `dt` and `t_final`.
    #[pyo3(default)]
    grid: Option<PyRef<'py, PyTimeGrid>>,
    #[pyo3(default)]
    dt: Option<f64>,
    #[pyo3(default)]
    t_final: Option<f64>,
    /// `[x, y, psi, u, v, r]`.
    initial_state: Vec<f64>,
    /// Python integers, converted by `convert::count` so that a bad one is named.
    record_every: Bound<'py, PyAny>,
    max_record_bytes: Bound<'py, PyAny>,
    divergence_bound: f64,
    /// The optional stages (`usvcore_core::stage_settings::optional_stages`); missing or `None`:
    /// none.
    #[pyo3(default)]
    extras: Option<Bound<'py, PyDict>>,
    /// A user's law driving the run in place of its controller (`usvcore.laws`).
    #[pyo3(default)]
    law: Option<PyRef<'py, PyLaw>>,
    /// The integration scheme, `"rk4"` or `"euler"`; missing or `None`: RK4.
    #[pyo3(default)]
    integrator: Option<String>,
    /// `False`: keep only `t = 0` and the end (`RunConfig::keep_records`); missing: `True`.
    #[pyo3(default)]
    records: Option<bool>,
}

impl RunSettings<'_> {
    /// The run's time grid: `grid`, or the grid of `dt` and `t_final`.
    fn grid(&self) -> BindResult<TimeGrid> {
        let missing = |key: &str| CoreError::MissingKey {
            what: "Run".into(),
            key: key.into(),
        };
        Ok(match (&self.grid, self.dt, self.t_final) {
            (Some(g), None, None) => g.grid,
            (Some(_), _, _) => return Err(CoreError::GridTwice.into()),
            (None, Some(dt), Some(t_final)) => TimeGrid::new(dt, t_final)?,
            (None, None, _) => return Err(missing("dt").into()),
            (None, Some(_), None) => return Err(missing("t_final").into()),
        })
    }

    /// The core's configuration of the run, converted (the core checks it as a whole, once,
    /// when the run is built: `Run::new`).
    fn config(&self) -> BindResult<RunConfig> {
        let record_every = convert::count(&self.record_every, "record_every", 1)?;
        let max_record_bytes = convert::count(&self.max_record_bytes, "max_record_bytes", 1)?;
        let plant = convert::vessel(&self.plant, "vessel")?;
        let model = match &self.controller_model {
            Some(d) => convert::vessel(d, "controller model")?,
            None => plant.clone(),
        };
        let controller = convert::controller(&self.controller, Some(model))?;
        let disturbance = convert::disturbance(&self.disturbance_bias, &self.disturbance_terms)?;
        let (eta0, nu0) = initial_state(&self.initial_state)?;
        let grid = self.grid()?;
        let mut cfg = RunConfig::new(plant, disturbance, controller, grid, eta0, nu0);
        cfg.record_every = record_every;
        cfg.keep_records = self.records.unwrap_or(true);
        cfg.max_record_bytes = max_record_bytes;
        cfg.divergence_bound = self.divergence_bound;
        if let Some(name) = &self.integrator {
            cfg.integrator = Integrator::from_name(name)?;
        }
        if let Some(e) = &self.extras {
            cfg.optional_stages =
                stage_settings::optional_stages(&crate::schema::value_of(e.as_any())?)?;
        }
        Ok(cfg)
    }
}

/// pyo3's `KeyError` for a setting missing from `Run`'s dict, as the usvcore error naming
/// it; any other error of the extraction (a `TypeError` naming the field) as it is.
fn missing_setting(py: Python<'_>, e: PyErr) -> BindError {
    let key = e
        .is_instance_of::<PyKeyError>(py)
        .then(|| e.value(py).getattr("args"));
    match key.and_then(|args| args.ok()?.get_item(0).ok()?.extract::<String>().ok()) {
        Some(key) => convert::err(CoreError::MissingKey {
            what: "Run".into(),
            key,
        }),
        None => e.into(),
    }
}

/// A run's output (checked finite by `user_law::finish`) as the dict `usvcore.simulation`
/// reads; without `records`, only the indices.
pub fn output<'py>(
    py: Python<'py>,
    out: RunOutput,
    records: bool,
) -> BindResult<Bound<'py, PyDict>> {
    let (status_time, last_valid_time) = match out.status {
        Status::Ok => (None, Some(out.t_end)),
        Status::Diverged {
            time, last_valid, ..
        } => (Some(time), last_valid),
    };
    let (updates, limited) = out
        .extras
        .as_ref()
        .map_or((0, 0), |x| (x.actuator_updates, x.limited_updates));
    let d = PyDict::new(py);
    if records {
        let (rec, x) = (out.records, out.extras.unwrap_or_default());
        // (name, buffer, columns; 0: 1-D); an empty optional record is None.
        let columns = [
            ("t", rec.t, 0),
            ("eta", rec.eta, 3),
            ("nu", rec.nu, 3),
            ("eta_d", rec.eta_d, 3),
            ("eta_d_dot", rec.eta_d_dot, 3),
            ("error", rec.error, 3),
            ("tau", rec.tau, 3),
            ("disturbance", rec.disturbance, 3),
            ("disturbance_estimate", rec.d_hat, 3),
            ("tau_command", x.tau_command, 3),
            ("environment_load", x.environment_load, 3),
            ("wave_elevation", x.wave_elevation, 0),
            ("waterjet", x.waterjet, 2),
            ("path", x.path, 4),
        ];
        for (i, (name, v, cols)) in columns.into_iter().enumerate() {
            if i >= 8 && v.is_empty() {
                d.set_item(name, py.None())?;
            } else {
                d.set_item(name, crate::record_array(py, v, cols)?)?;
            }
        }
    }
    d.set_item("actuator_updates", updates)?;
    d.set_item("limited_updates", limited)?;
    let m = out.metrics;
    let triple = |v: [f64; 3]| (v[0], v[1], v[2]);
    d.set_item("miac", triple(out.miac))?;
    d.set_item("peak_error", triple(m.peak_error))?;
    d.set_item("control_effort", triple(m.control_effort))?;
    d.set_item("observer_error", m.observer_error.map(triple))?;
    d.set_item("steps", out.steps)?;
    d.set_item("t_end", out.t_end)?;
    d.set_item("status", out.status.name())?;
    d.set_item("status_time", status_time)?;
    d.set_item("status_reason", out.status.reason())?;
    d.set_item("last_valid_time", last_valid_time)?;
    Ok(d)
}

/// Stage samples from which `Run.advance` releases the interpreter (about a millisecond).
const DETACH_ROWS: usize = 4096;

/// One closed loop fed its reference in chunks. Built by `usvcore.simulate` and
/// `usvcore.simulate_batch` from the settings dict they compute ([`RunSettings`]).
#[pyclass(module = "usvcore._core", name = "Run")]
pub struct PyRun {
    /// `None` once finished (or after a panic inside the core), and while `advance_many`
    /// has it out (`busy`). Boxed: a run is some 4 KB, and a `Run` moved by value through the
    /// constructor's result types was copied several times (a tenth of `Run()`).
    run: Option<Box<Run>>,
    /// The run's time grid (kept when the run is closed or out in a batch call).
    grid: TimeGrid,
    /// A user's law driving the run in place of its controller (`usvcore.laws`).
    law: Option<RunLaw>,
    /// Whether `advance_many` has the run out, on its threads.
    busy: bool,
}

impl PyRun {
    /// The error of a run that is not there: out in a batch call, or finished.
    fn closed(&self) -> BindError {
        if self.busy {
            CoreError::RunBusy.into()
        } else {
            CoreError::RunClosed.into()
        }
    }

    fn get(&self) -> BindResult<&Run> {
        self.run.as_deref().ok_or_else(|| self.closed())
    }

    /// Apply `step` to the run (`rows` stage samples of work), with the interpreter released
    /// unless the chunk is short (under a millisecond of work: releasing and taking it back
    /// would cost more). A core error becomes its exception; after a panic the run is closed.
    fn step_through(
        &mut self,
        py: Python<'_>,
        rows: usize,
        what: &str,
        step: impl FnOnce(&mut Run, Option<&RunLaw>) -> CoreResult<()> + Send,
    ) -> BindResult<()> {
        let Some(run) = self.run.as_mut() else {
            return Err(self.closed());
        };
        let law = self.law.as_ref();
        let step = || catch_unwind(AssertUnwindSafe(|| step(run, law)));
        // A Python law takes the interpreter back at every call: keep it.
        let result = if rows < DETACH_ROWS || law.is_some_and(|l| !l.is_compiled()) {
            step()
        } else {
            py.detach(step)
        };
        if let Some(e) = law.and_then(|l| laws::failure(l, py)) {
            self.run = None;
            return Err(e.into());
        }
        match result {
            Ok(r) => Ok(r?),
            Err(_) => {
                self.run = None;
                Err(internal_err(what))
            }
        }
    }
}

#[pymethods]
impl PyRun {
    /// A run of `settings`, the dict of [`RunSettings`].
    #[new]
    fn new(settings: &Bound<'_, PyDict>) -> BindResult<Self> {
        crate::guarded("Run", || {
            let settings: RunSettings<'_> = settings
                .extract()
                .map_err(|e| missing_setting(settings.py(), e))?;
            let cfg = settings.config()?;
            let grid = cfg.grid;
            let law = settings.law.as_deref().map(PyLaw::build).transpose()?;
            let run = match &law {
                Some(l) => l.run(cfg),
                None => Run::new(cfg),
            }?;
            Ok(Self {
                run: Some(Box::new(run)),
                grid,
                law,
                busy: false,
            })
        })
    }

    /// Stage samples the whole run needs, `2 N + 1`.
    #[getter]
    fn n_stages(&self) -> u64 {
        self.grid.n_stages()
    }

    /// RK4 steps of the whole run, `N`.
    #[getter]
    fn n_steps(&self) -> u64 {
        self.grid.n_steps()
    }

    /// Stage samples given so far: the index of the next one.
    #[getter]
    fn stages_received(&self) -> BindResult<u64> {
        Ok(self.get()?.stages_received())
    }

    /// RK4 steps taken so far.
    #[getter]
    fn steps_taken(&self) -> BindResult<u64> {
        Ok(self.get()?.steps_taken())
    }

    /// Step through the next chunk of stage samples (rows of the three `(m, 3)` arrays), with the
    /// interpreter released.
    fn advance(
        &mut self,
        py: Python<'_>,
        eta_d: PyReadonlyArray2<'_, f64>,
        eta_d_dot: PyReadonlyArray2<'_, f64>,
        eta_d_ddot: PyReadonlyArray2<'_, f64>,
    ) -> BindResult<()> {
        let first = self.get()?.stages_received();
        let rows = eta_d.as_array().nrows();
        let [a, b, c] = convert::columns(&eta_d, &eta_d_dot, &eta_d_ddot)?;
        check_columns_finite([&a, &b, &c], first)?;
        // The arrays are read in place while the interpreter is released: the Python layer
        // makes them for this call and does not touch them until it returns.
        let samples = RefColumns::new(&a, &b, &c)?;
        self.step_through(py, rows, "Run.advance", |run, law| {
            user_law::advance(run, law, &samples)
        })
    }

    /// Step through the stages up to `stop` (exclusive) on the paper's trajectory `path`
    /// ("SET1" or "SET2"), evaluated by the core at each stage time: `advance` without the
    /// reference arrays. The chunk rules of `advance` apply to `stop`.
    fn advance_path(
        &mut self,
        py: Python<'_>,
        path: &str,
        stop: &Bound<'_, PyAny>,
    ) -> BindResult<()> {
        let stop = convert::count(stop, "stop", 0)?;
        let path = PaperPath::named(path)?;
        let rows = stop.saturating_sub(self.get()?.stages_received()) as usize;
        self.step_through(py, rows, "Run.advance_path", |run, law| {
            user_law::advance_path(run, law, path, stop)
        })
    }

    /// Close the run and return its output (records only if asked).
    #[pyo3(signature = (*, records = true))]
    fn finish<'py>(&mut self, py: Python<'py>, records: bool) -> BindResult<Bound<'py, PyDict>> {
        let Some(run) = self.run.take() else {
            return Err(self.closed());
        };
        let law = self.law.as_ref();
        let out = catch_unwind(AssertUnwindSafe(|| user_law::finish(*run, law)))
            .map_err(|_| internal_err("Run.finish"))?;
        if let Some(e) = law.and_then(|l| laws::failure(l, py)) {
            return Err(e.into());
        }
        let d = output(py, out?, records)?;
        if let Some(l) = law {
            laws::fix_output(l, &d)?;
        }
        Ok(d)
    }
}

/// A reference chunk of a batch as Python passes it: `(first_stage, eta_d, eta_d_dot,
/// eta_d_ddot)`, or `(first_stage, stop, path)` for a trajectory the core evaluates itself;
/// `index` names it in errors (`references[index]`).
pub enum RefArg<'py> {
    Arrays(
        u64,
        PyReadonlyArray2<'py, f64>,
        PyReadonlyArray2<'py, f64>,
        PyReadonlyArray2<'py, f64>,
    ),
    Path(u64, u64, PaperPath),
}

impl<'py> RefArg<'py> {
    fn new(obj: &Bound<'py, PyAny>, index: usize) -> BindResult<Self> {
        let name = |k: usize| format!("references[{index}][{k}]");
        let tuple = obj
            .cast::<PyTuple>()
            .map_err(|_| convert::type_err(&format!("references[{index}]"), "a tuple", obj))?;
        let item = |k: usize| tuple.get_item(k);
        let first = || convert::count(&item(0)?, &name(0), 0);
        match tuple.len() {
            4 => {
                let array = |k: usize| -> BindResult<PyReadonlyArray2<'py, f64>> {
                    let a = item(k)?;
                    a.extract()
                        .map_err(|_| convert::type_err(&name(k), "a float64 array (m, 3)", &a))
                };
                Ok(Self::Arrays(first()?, array(1)?, array(2)?, array(3)?))
            }
            3 => {
                let stop = convert::count(&item(1)?, &name(1), 0)?;
                let path = item(2)?;
                let path: String = path
                    .extract()
                    .map_err(|_| convert::type_err(&name(2), "a str", &path))?;
                Ok(Self::Path(first()?, stop, PaperPath::named(&path)?))
            }
            got => Err(CoreError::ReferenceTuple { index, got }.into()),
        }
    }
}

/// A reference chunk converted: its columns flat (borrowed or copied), or its path.
enum Flat<'a> {
    Columns(u64, [Cow<'a, [f64]>; 3]),
    Path(u64, u64, PaperPath),
}

/// Advance each of `runs` by one chunk, `references[which[i]]` for run `i`, on `threads` threads
/// with the interpreter released. A reference is `(first_stage, eta_d, eta_d_dot, eta_d_ddot)`,
/// or `(first_stage, stop, path)` with `path` "SET1" or "SET2" (evaluated by the core on the
/// grid of the runs that use it, which must share it); runs may share one. The core checks the
/// call as a whole first (`usvcore_core::simulation::chunks::prepare_batch`). `progress(steps)`
/// is called every tick with the steps taken so far in this call; with `lanes` (the default)
/// runs of the paper's loop with C3 are stepped several at once in SIMD lanes, bit for bit as
/// alone (`usvcore_core::simulation::lanes`). Ctrl-C stops the batch (runs
/// being stepped finish their chunk) and raises. Returns, per run, `None` or the message of its
/// failure (a core error or panic; that run is closed).
///
/// While the runs are out on the threads their objects are not borrowed: `progress` may read
/// them, and gets a usvcore error saying they are busy.
#[pyfunction]
#[pyo3(signature = (runs, references, which, *, threads, progress = None, lanes = true))]
pub fn advance_many<'py>(
    py: Python<'py>,
    runs: Vec<Bound<'py, PyRun>>,
    references: Vec<Bound<'py, PyAny>>,
    which: Vec<Bound<'py, PyAny>>,
    threads: &Bound<'py, PyAny>,
    progress: Option<Py<PyAny>>,
    lanes: bool,
) -> BindResult<Vec<Option<String>>> {
    let threads = convert::index(threads, "threads", 0)?;
    let which = which
        .iter()
        .enumerate()
        .map(|(i, w)| convert::index(w, &format!("which[{i}]"), 0))
        .collect::<BindResult<Vec<_>>>()?;
    let references = references
        .iter()
        .enumerate()
        .map(|(i, r)| RefArg::new(r, i))
        .collect::<BindResult<Vec<_>>>()?;
    let mut flat = Vec::with_capacity(references.len());
    for r in &references {
        flat.push(match r {
            RefArg::Arrays(first, a, b, c) => Flat::Columns(*first, convert::columns(a, b, c)?),
            &RefArg::Path(first, stop, path) => Flat::Path(first, stop, path),
        });
    }
    // Read in place while the interpreter is released (see `PyRun::advance`).
    let sources: Vec<ChunkSource<'_>> = flat
        .iter()
        .map(|f| match f {
            Flat::Columns(first, [a, b, c]) => ChunkSource::Columns {
                first: *first,
                eta: a,
                eta_dot: b,
                eta_ddot: c,
            },
            &Flat::Path(first, stop, path) => ChunkSource::Path { first, stop, path },
        })
        .collect();
    let mut guards = Vec::with_capacity(runs.len());
    for (i, r) in runs.iter().enumerate() {
        let guard = r.try_borrow_mut();
        guards.push(guard.map_err(|_| CoreError::RunTwice { run: i })?);
    }
    // Everything is checked before any run is taken out of its object.
    let samples = {
        let refs = guards
            .iter()
            .map(|g| g.get())
            .collect::<BindResult<Vec<_>>>()?;
        prepare_batch(&sources, &refs, &which, threads)?
    };
    let mut items: Vec<BatchRun<'_, PyCallback>> = guards
        .iter_mut()
        .zip(&which)
        .map(|(g, &w)| {
            g.busy = true;
            BatchRun {
                law: g.law.take(),
                run: *g.run.take().unwrap_or_else(|| unreachable!("checked")),
                samples: &samples[w],
                failure: None,
            }
        })
        .collect();
    // The runs are out: their objects need not stay borrowed while the threads work.
    drop(guards);

    let mut interrupt: Option<PyErr> = None;
    // Every tick: Ctrl-C, then `progress(steps)`; an exception from either stops the batch.
    let monitor = |steps: u64| {
        Python::attach(|py| {
            let outcome = py.check_signals().and_then(|()| match &progress {
                Some(cb) => cb.bind(py).call1((steps,)).map(|_| ()),
                None => Ok(()),
            });
            outcome.map_err(|e| interrupt = Some(e)).is_ok()
        })
    };
    py.detach(|| advance_batch(&mut items, threads, "advance_many", lanes, monitor));

    let mut failures = Vec::with_capacity(items.len());
    for (r, item) in runs.iter().zip(items) {
        // Not borrowed now: `progress` has returned, and only it could have held a borrow.
        let mut g = r
            .try_borrow_mut()
            .map_err(|_| internal_err("advance_many"))?;
        g.busy = false;
        g.run = item.failure.is_none().then(|| Box::new(item.run));
        g.law = item.law;
        failures.push(item.failure.map(|e| e.to_string()));
    }
    interrupt.map_or(Ok(failures), |e| Err(e.into()))
}
