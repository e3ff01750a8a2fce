//! Resumable runs and batches for the Python layer.
//!
//! - `Run`: one closed loop fed its reference in chunks (`advance`, interpreter released), closed
//!   by `finish`. `usvcore.simulate` drives one, so a long run never holds its whole reference.
//! - `advance_many`: one chunk for each of many runs, spread over threads with the interpreter
//!   released; the calling thread checks for Ctrl-C and reports progress between ticks.

use crate::convert;
use crate::error::{config_err, internal_err, BindError};
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use usvcore_core::batch::{for_each_parallel, DEFAULT_TICK};
use usvcore_core::error::slice_is_finite;
use usvcore_core::reference::{RefColumns, RefSample, StageSamples, TimeGrid};
use usvcore_core::simulation::{Run, RunConfig, RunOutput, Status};
use usvcore_core::trajectory::{PaperPath, PathSamples};

/// The run settings from the arguments `usvcore.simulate` builds, validated.
#[allow(clippy::too_many_arguments)]
pub fn config(
    plant: &Bound<'_, PyDict>,
    controller: &Bound<'_, PyDict>,
    controller_model: Option<&Bound<'_, PyDict>>,
    disturbance_bias: Vec<f64>,
    disturbance_terms: PyReadonlyArray2<'_, f64>,
    (dt, t_final): (f64, f64),
    initial_state: Vec<f64>,
    (record_every, max_record_bytes, divergence_bound): (u64, u64, f64),
    extras: Option<&Bound<'_, PyDict>>,
) -> PyResult<RunConfig> {
    let plant = convert::vessel(plant, "vessel")?;
    let model = match controller_model {
        Some(d) => Some(convert::vessel(d, "controller model")?),
        None => Some(plant.clone()),
    };
    let controller = convert::controller(controller, model)?;
    let disturbance = convert::disturbance(disturbance_bias, disturbance_terms)?;
    if initial_state.len() != 6 {
        return Err(config_err(format!(
            "initial_state: expected 6 values [x, y, psi, u, v, r], got {}",
            initial_state.len()
        )));
    }
    let grid = TimeGrid::new(dt, t_final).map_err(BindError)?;
    let mut cfg = RunConfig::new(
        plant,
        disturbance,
        controller,
        grid,
        nalgebra::Vector3::new(initial_state[0], initial_state[1], initial_state[2]),
        nalgebra::Vector3::new(initial_state[3], initial_state[4], initial_state[5]),
    );
    cfg.record_every = record_every;
    cfg.max_record_bytes = max_record_bytes;
    cfg.divergence_bound = divergence_bound;
    if let Some(e) = extras {
        cfg.extras = crate::convert_extras::extras(e)?;
    }
    cfg.validate().map_err(BindError)?;
    Ok(cfg)
}

/// A run's output as the dict `usvcore.simulation` reads; without `records`, only the indices.
/// The core stops a run at the first non-finite state or derivative, so what it returns is
/// finite; that is checked here once more (an internal error otherwise).
pub fn output<'py>(py: Python<'py>, out: RunOutput, records: bool) -> PyResult<Bound<'py, PyDict>> {
    let rec = &out.records;
    let all_finite = rec.is_finite()
        && out.miac.iter().all(|x| x.is_finite())
        && out.extras.as_ref().is_none_or(|x| {
            [
                &x.tau_command,
                &x.environment_load,
                &x.wave_elevation,
                &x.waterjet,
            ]
            .iter()
            .all(|v| slice_is_finite(v))
        });
    if !all_finite {
        let status = if out.status == Status::Ok {
            "ok"
        } else {
            "diverged"
        };
        return Err(crate::error::UsvcoreError::new_err(format!(
            "internal error: non-finite records or MIAC {:?} in a run reported '{status}'; \
             please report this with the inputs that caused it",
            out.miac
        )));
    }
    let (updates, limited) = out
        .extras
        .as_ref()
        .map_or((0, 0), |x| (x.actuator_updates, x.limited_updates));
    let d = PyDict::new(py);
    if records {
        let rec = out.records;
        d.set_item("t", crate::record_array(py, rec.t, 0)?)?;
        d.set_item("eta", crate::record_array(py, rec.eta, 3)?)?;
        d.set_item("nu", crate::record_array(py, rec.nu, 3)?)?;
        d.set_item("eta_d", crate::record_array(py, rec.eta_d, 3)?)?;
        d.set_item("eta_d_dot", crate::record_array(py, rec.eta_d_dot, 3)?)?;
        d.set_item("error", crate::record_array(py, rec.error, 3)?)?;
        d.set_item("tau", crate::record_array(py, rec.tau, 3)?)?;
        d.set_item("disturbance", crate::record_array(py, rec.disturbance, 3)?)?;
        if rec.d_hat.is_empty() {
            d.set_item("disturbance_estimate", py.None())?;
        } else {
            d.set_item(
                "disturbance_estimate",
                crate::record_array(py, rec.d_hat, 3)?,
            )?;
        }
        crate::extra_records(py, &d, out.extras)?;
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
    match out.status {
        Status::Ok => {
            d.set_item("status", "ok")?;
            d.set_item("status_time", py.None())?;
            d.set_item("status_reason", "")?;
            d.set_item("last_valid_time", out.t_end)?;
        }
        Status::Diverged {
            time,
            reason,
            last_valid,
        } => {
            d.set_item("status", "diverged")?;
            d.set_item("status_time", time)?;
            d.set_item("status_reason", reason)?;
            d.set_item("last_valid_time", last_valid)?;
        }
    }
    Ok(d)
}

/// Stage samples from which `Run.advance` releases the interpreter (about a millisecond).
const DETACH_ROWS: usize = 4096;

/// One closed loop fed its reference in chunks. Built by `usvcore.simulate` and
/// `usvcore.simulate_batch`, which compute every argument.
#[pyclass(module = "usvcore._core", name = "Run")]
pub struct PyRun {
    /// `None` once finished (or after a panic inside the core).
    run: Option<Run>,
    n_stages: u64,
    /// A user's law driving the run in place of its controller (`usvcore.laws`).
    law: Option<crate::laws::RunLaw>,
}

fn closed() -> PyErr {
    config_err("run: this run is finished (or failed); make a new one")
}

impl PyRun {
    fn get(&self) -> PyResult<&Run> {
        self.run.as_ref().ok_or_else(closed)
    }

    /// Step the run through `samples`, with the interpreter released unless the chunk is short
    /// (under a millisecond of work: releasing and taking it back would cost more). A core error
    /// becomes its exception; after a panic the run is closed.
    fn step_through<S: StageSamples + Sync>(
        &mut self,
        py: Python<'_>,
        samples: &S,
        what: &str,
    ) -> PyResult<()> {
        let rows = samples.len();
        let run = self.run.as_mut().ok_or_else(closed)?;
        if let Some(law) = &self.law {
            return match crate::laws::step(py, law, run, samples) {
                Ok(Ok(())) => Ok(()),
                Ok(Err(e)) => {
                    self.run = None;
                    Err(e)
                }
                Err(()) => {
                    self.run = None;
                    Err(internal_err(&format!("{what} panicked")))
                }
            };
        }
        let mut step = || catch_unwind(AssertUnwindSafe(|| run.advance(samples)));
        let result = if rows < DETACH_ROWS {
            step()
        } else {
            py.detach(step)
        };
        match result {
            Ok(r) => r.map_err(|e| BindError(e).into()),
            Err(_) => {
                self.run = None;
                Err(internal_err(&format!("{what} panicked")))
            }
        }
    }
}

/// The paper's trajectory of this name, or a configuration error listing the two.
pub fn paper_path_named(name: &str) -> PyResult<PaperPath> {
    PaperPath::from_name(name).ok_or_else(|| {
        config_err(format!(
            "trajectory: the core evaluates 'SET1' and 'SET2', got {name:?}"
        ))
    })
}

#[pymethods]
impl PyRun {
    #[new]
    #[pyo3(signature = (*, plant, controller, controller_model, disturbance_bias, disturbance_terms,
        dt, t_final, initial_state, record_every, max_record_bytes, divergence_bound, extras=None,
        law=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        plant: &Bound<'_, PyDict>,
        controller: &Bound<'_, PyDict>,
        controller_model: Option<&Bound<'_, PyDict>>,
        disturbance_bias: Vec<f64>,
        disturbance_terms: PyReadonlyArray2<'_, f64>,
        dt: f64,
        t_final: f64,
        initial_state: Vec<f64>,
        record_every: &Bound<'_, PyAny>,
        max_record_bytes: &Bound<'_, PyAny>,
        divergence_bound: f64,
        extras: Option<&Bound<'_, PyDict>>,
        law: Option<PyRef<'_, crate::laws::PyLaw>>,
    ) -> PyResult<Self> {
        crate::guarded("Run", || {
            let record_every = convert::count(record_every, "record_every", 1)?;
            let max_record_bytes = convert::count(max_record_bytes, "max_record_bytes", 1)?;
            let cfg = config(
                plant,
                controller,
                controller_model,
                disturbance_bias,
                disturbance_terms,
                (dt, t_final),
                initial_state,
                (record_every, max_record_bytes, divergence_bound),
                extras,
            )?;
            let n_stages = cfg.grid.n_stages();
            let law = law.map(|l| crate::laws::RunLaw::new(&l)).transpose()?;
            let run = match &law {
                Some(l) => l.run(cfg),
                None => Run::new(cfg),
            }
            .map_err(BindError)?;
            Ok(Self {
                run: Some(run),
                n_stages,
                law,
            })
        })
    }

    /// Stage samples the whole run needs, `2 N + 1`.
    #[getter]
    fn n_stages(&self) -> u64 {
        self.n_stages
    }

    /// Stage samples given so far: the index of the next one.
    #[getter]
    fn stages_received(&self) -> PyResult<u64> {
        Ok(self.get()?.stages_received())
    }

    /// RK4 steps taken so far.
    #[getter]
    fn steps_taken(&self) -> PyResult<u64> {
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
    ) -> PyResult<()> {
        let first = self.get()?.stages_received();
        let rows = eta_d.as_array().nrows();
        let a = convert::flat(&eta_d, "eta_d", rows)?;
        let b = convert::flat(&eta_d_dot, "eta_d_dot", rows)?;
        let c = convert::flat(&eta_d_ddot, "eta_d_ddot", rows)?;
        convert::check_finite([&a, &b, &c], first)?;
        // The arrays are read in place while the interpreter is released: the Python layer
        // makes them for this call and does not touch them until it returns.
        let samples = RefColumns::new(&a, &b, &c).map_err(BindError)?;
        self.step_through(py, &samples, "Run.advance")
    }

    /// Step through the stages up to `stop` (exclusive) on the paper's trajectory `path`
    /// ("SET1" or "SET2"), evaluated by the core at each stage time: `advance` without the
    /// reference arrays. The chunk rules of `advance` apply to `stop`.
    fn advance_path(&mut self, py: Python<'_>, path: &str, stop: u64) -> PyResult<()> {
        let path = paper_path_named(path)?;
        let run = self.run.as_mut().ok_or_else(closed)?;
        let first = run.stages_received();
        if stop <= first || stop > self.n_stages {
            return Err(config_err(format!(
                "advance_path: stop must be in ({first}, {}], got {stop}",
                self.n_stages
            )));
        }
        let samples = PathSamples {
            path,
            grid: run.config().grid,
            first,
            len: (stop - first) as usize,
        };
        self.step_through(py, &samples, "Run.advance_path")
    }

    /// Close the run and return its output (records only if asked).
    #[pyo3(signature = (*, records = true))]
    fn finish<'py>(&mut self, py: Python<'py>, records: bool) -> PyResult<Bound<'py, PyDict>> {
        let run = self.run.take().ok_or_else(closed)?;
        let out = catch_unwind(AssertUnwindSafe(|| match &self.law {
            Some(l) => l.finish(run),
            None => run.finish(),
        }))
        .map_err(|_| internal_err("Run.finish panicked"))?;
        if let Some(e) = self.law.as_ref().and_then(|l| l.failure(py)) {
            return Err(e);
        }
        let d = output(py, out.map_err(BindError)?, records)?;
        if let Some(l) = &self.law {
            l.fix_output(&d)?;
        }
        Ok(d)
    }
}

/// One run's share of a batch call.
struct Item<'a> {
    run: Run,
    law: Option<crate::laws::RunLaw>,
    samples: &'a BatchSamples<'a>,
    failure: Option<String>,
}

/// A reference chunk of a batch as Python passes it: `(first_stage, eta_d, eta_d_dot,
/// eta_d_ddot)`, or `(first_stage, stop, path)` for a trajectory the core evaluates itself.
#[derive(FromPyObject)]
pub enum RefArg<'py> {
    Arrays(
        u64,
        PyReadonlyArray2<'py, f64>,
        PyReadonlyArray2<'py, f64>,
        PyReadonlyArray2<'py, f64>,
    ),
    Path(u64, u64, String),
}

/// A batch's reference chunk once checked: the three columns, or a path and its length.
enum Prepared<'a> {
    Columns([std::borrow::Cow<'a, [f64]>; 3]),
    Path(PaperPath, usize),
}

/// A batch's reference chunk, read in place or evaluated by the core.
enum BatchSamples<'a> {
    Columns(RefColumns<'a>),
    Path(PathSamples),
}

impl StageSamples for BatchSamples<'_> {
    #[inline]
    fn len(&self) -> usize {
        match self {
            Self::Columns(c) => c.len(),
            Self::Path(p) => p.len(),
        }
    }

    #[inline]
    fn get(&self, k: usize) -> RefSample {
        match self {
            Self::Columns(c) => c.get(k),
            Self::Path(p) => p.get(k),
        }
    }
}

/// Advance each of `runs` by one chunk, `references[which[i]]` for run `i`, on `threads` threads
/// with the interpreter released. A reference is `(first_stage, eta_d, eta_d_dot, eta_d_ddot)`,
/// or `(first_stage, stop, path)` with `path` "SET1" or "SET2" (evaluated by the core on the
/// grid of the runs that use it, which must share it); runs may share one. `progress(steps)` is called every tick with the steps taken so far in this
/// call. Ctrl-C stops the batch (runs being stepped finish their chunk) and raises. Returns, per
/// run, `None` or the message of its failure (a core error or panic; that run is closed).
#[pyfunction]
#[pyo3(signature = (runs, references, which, *, threads, progress = None))]
#[allow(clippy::type_complexity)]
pub fn advance_many(
    py: Python<'_>,
    runs: Vec<Bound<'_, PyRun>>,
    references: Vec<RefArg<'_>>,
    which: Vec<usize>,
    threads: usize,
    progress: Option<Py<PyAny>>,
) -> PyResult<Vec<Option<String>>> {
    if threads == 0 {
        return Err(config_err("threads: must be >= 1, got 0"));
    }
    if which.len() != runs.len() {
        return Err(config_err(format!(
            "which: expected one reference index per run ({}), got {}",
            runs.len(),
            which.len()
        )));
    }
    // The arrays, flattened (or borrowed) once; paths need the grid of their first run.
    // Each reference checked once: arrays flattened (or borrowed), paths named.
    let mut prepared = Vec::with_capacity(references.len());
    for r in &references {
        prepared.push(match r {
            RefArg::Arrays(first, a, b, c) => {
                let rows = a.as_array().nrows();
                let cols = [
                    convert::flat(a, "eta_d", rows)?,
                    convert::flat(b, "eta_d_dot", rows)?,
                    convert::flat(c, "eta_d_ddot", rows)?,
                ];
                convert::check_finite([&cols[0], &cols[1], &cols[2]], *first)?;
                (*first, Prepared::Columns(cols))
            }
            RefArg::Path(first, stop, name) => {
                let path = paper_path_named(name)?;
                if stop <= first {
                    return Err(config_err(format!(
                        "references: a path chunk needs first < stop, got {first} and {stop}"
                    )));
                }
                (*first, Prepared::Path(path, (stop - first) as usize))
            }
        });
    }
    // The time grid of each reference's runs (a path is evaluated on it; they must share it).
    let mut grids: Vec<Option<TimeGrid>> = vec![None; references.len()];
    for (i, (r, &w)) in runs.iter().zip(&which).enumerate() {
        let Some(slot) = grids.get_mut(w) else {
            return Err(config_err(format!("which[{i}]: no reference {w}")));
        };
        let grid = r
            .try_borrow()
            .map_err(|_| {
                config_err(format!(
                    "runs[{i}]: the same run appears twice in one batch"
                ))
            })?
            .get()?
            .config()
            .grid;
        match slot {
            None => *slot = Some(grid),
            Some(g) if *g != grid => {
                return Err(config_err(format!(
                    "runs[{i}]: its time grid differs from that of the other runs on reference {w}"
                )))
            }
            Some(_) => {}
        }
    }
    let firsts: Vec<u64> = prepared.iter().map(|(first, _)| *first).collect();
    // Read in place while the interpreter is released (see `PyRun::advance`).
    let samples = prepared
        .iter()
        .zip(&grids)
        .enumerate()
        .map(|(j, ((first, p), grid))| match p {
            Prepared::Columns([a, b, c]) => RefColumns::new(a, b, c)
                .map(BatchSamples::Columns)
                .map_err(|e| BindError(e).into()),
            Prepared::Path(path, len) => Ok(BatchSamples::Path(PathSamples {
                path: *path,
                grid: grid.ok_or_else(|| {
                    config_err(format!("references[{j}]: no run uses this path chunk"))
                })?,
                first: *first,
                len: *len,
            })),
        })
        .collect::<PyResult<Vec<_>>>()?;
    // Check everything before taking any run out of its object.
    let mut guards = Vec::with_capacity(runs.len());
    for (i, (r, &w)) in runs.iter().zip(&which).enumerate() {
        let guard = r.try_borrow_mut().map_err(|_| {
            config_err(format!(
                "runs[{i}]: the same run appears twice in one batch"
            ))
        })?;
        let first = *firsts
            .get(w)
            .ok_or_else(|| config_err(format!("which[{i}]: no reference {w}")))?;
        let got = guard.get()?.stages_received();
        if got != first {
            return Err(config_err(format!(
                "runs[{i}]: has {got} stage samples, its reference chunk starts at stage {first}"
            )));
        }
        guards.push(guard);
    }
    let mut items: Vec<Item<'_>> = guards
        .iter_mut()
        .zip(&which)
        .map(|(g, &w)| Item {
            law: g.law.take(),
            run: g
                .run
                .take()
                .unwrap_or_else(|| unreachable!("checked above")),
            samples: &samples[w],
            failure: None,
        })
        .collect();

    let steps = AtomicU64::new(0);
    let cancel = AtomicBool::new(false);
    let mut interrupt: Option<PyErr> = None;
    py.detach(|| {
        let work = |item: &mut Item<'_>| {
            let before = item.run.steps_taken();
            let law = item.law.as_ref();
            let run = &mut item.run;
            let samples = item.samples;
            match catch_unwind(AssertUnwindSafe(|| match law {
                Some(l) => l.advance(run, samples),
                None => run.advance(samples),
            })) {
                Ok(Ok(())) if law.is_some_and(|l| l.failure_message().is_some()) => {
                    item.failure = law.and_then(|l| l.failure_message());
                }
                Ok(Ok(())) => {}
                Ok(Err(e)) => item.failure = Some(e.to_string()),
                Err(_) => {
                    item.failure = Some("internal error: the core panicked on this run".into())
                }
            }
            steps.fetch_add(item.run.steps_taken() - before, Ordering::Relaxed);
        };
        let monitor = || {
            Python::attach(|py| {
                let outcome = py.check_signals().and_then(|()| match &progress {
                    Some(cb) => cb
                        .bind(py)
                        .call1((steps.load(Ordering::Relaxed),))
                        .map(|_| ()),
                    None => Ok(()),
                });
                match outcome {
                    Ok(()) => true,
                    Err(e) => {
                        interrupt = Some(e);
                        false
                    }
                }
            })
        };
        for_each_parallel(&mut items, threads, &cancel, DEFAULT_TICK, work, monitor);
    });

    let mut failures = Vec::with_capacity(items.len());
    for (g, item) in guards.iter_mut().zip(items) {
        g.run = if item.failure.is_some() {
            None
        } else {
            Some(item.run)
        };
        g.law = item.law;
        failures.push(item.failure);
    }
    match interrupt {
        Some(e) => Err(e),
        None => Ok(failures),
    }
}
