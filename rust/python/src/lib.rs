//! pyo3 bindings of usvcore: convert Python values to core types, delegate, convert back.
//! No algorithm lives here. Long runs release the interpreter (`py.detach`), and panics are
//! caught at the boundary.

mod convert;
mod error;
mod guidance;
mod laws;
mod plant;
mod run;
mod schema;

use error::{internal_err, BindResult};
use numpy::ndarray::{Array2, ArrayView1, ArrayView2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::panic::{catch_unwind, AssertUnwindSafe};
use usvcore_core::environment::{Jonswap, WaveField};
use usvcore_core::evaluate;
use usvcore_core::stage_settings;

/// `v` as a `(len / cols, cols)` array; numpy takes the Vec over.
fn rows<T: numpy::Element>(
    py: Python<'_>,
    v: Vec<T>,
    cols: usize,
) -> BindResult<Bound<'_, PyArray2<T>>> {
    let n = v.len() / cols;
    let a = Array2::from_shape_vec((n, cols), v).map_err(|e| internal_err(&e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// The owner of a record buffer behind numpy arrays: when the last array is collected the
/// buffer goes back to `usvcore_core::record_buffers` for the next run instead of to the allocator.
#[pyclass(frozen, module = "usvcore._core", name = "RecordBuffer")]
struct RecordBuffer {
    data: Vec<f64>,
}

impl Drop for RecordBuffer {
    fn drop(&mut self) {
        usvcore_core::record_buffers::give_back(std::mem::take(&mut self.data));
    }
}

/// `a` with its WRITEABLE flag cleared (a run's records are results; `SimulationResult` holds
/// them read-only, and clearing the flag here costs less than `setflags` from Python).
fn read_only<'py, D: numpy::ndarray::Dimension>(
    a: Bound<'py, numpy::PyArray<f64, D>>,
) -> BindResult<Bound<'py, PyAny>> {
    let borrowed = a
        .try_readwrite()
        .map_err(|e| internal_err(&format!("a new record array: {e}")))?;
    drop(borrowed.make_nonwriteable());
    Ok(a.into_any())
}

/// A run's record column as a read-only numpy array over its buffer, `(n, cols)` (`cols = 0`:
/// 1-D), without a copy; the buffer is recycled once the array is gone.
fn record_array(py: Python<'_>, v: Vec<f64>, cols: usize) -> BindResult<Bound<'_, PyAny>> {
    let n_rows = v.len().checked_div(cols); // None: 1-D
    let shape_err = |e: numpy::ndarray::ShapeError| internal_err(&e.to_string());
    if v.capacity() * 8 < usvcore_core::record_buffers::MIN_POOLED_BYTES {
        // Not worth pooling: numpy takes the Vec over.
        return match n_rows {
            None => read_only(v.into_pyarray(py)),
            Some(_) => read_only(rows(py, v, cols)?),
        };
    }
    let owner = Bound::new(py, RecordBuffer { data: v })?;
    let data = &owner.get().data[..];
    let base = owner.clone().into_any();
    // SAFETY: `owner` becomes the array's base object, so the array cannot outlive it, and the
    // buffer is never touched again (the pyclass is frozen and has no methods) until `owner` is
    // dropped, when no array can refer to it any more.
    match n_rows {
        None => read_only(unsafe { PyArray1::borrow_from_array(&ArrayView1::from(data), base) }),
        Some(n) => {
            let view = ArrayView2::from_shape((n, cols), data).map_err(shape_err)?;
            read_only(unsafe { PyArray2::borrow_from_array(&view, base) })
        }
    }
}

/// Run `f`; a panic becomes a usvcore error instead of reaching Python as `PanicException`.
pub(crate) fn guarded<T>(what: &str, f: impl FnOnce() -> BindResult<T>) -> BindResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|_| Err(internal_err(what)))
}

/// Three 2-D arrays (the matrices of a vessel, the three parts of a reference).
type Triple<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
);

/// The parameters of the vessel preset `name` ("paper", "cybership2"), by their names in
/// `VESSEL_PARAMS` order.
#[pyfunction]
fn vessel_preset(name: &str) -> BindResult<Vec<(&'static str, f64)>> {
    use usvcore_core::vessel::{VesselParams, PARAM_NAMES, PRESETS};
    let params = VesselParams::preset(name).ok_or_else(|| {
        convert::err(usvcore_core::CoreError::UnknownChoice {
            name: "vessel".into(),
            got: format!("'{name}'"),
            expected: usvcore_core::schema::choices(&PRESETS),
        })
    })?;
    Ok(PARAM_NAMES.into_iter().zip(params.to_array()).collect())
}

/// Mass (4), Coriolis (5) and damping (6) matrices of a vessel at `nu`.
#[pyfunction]
fn vessel_matrices<'py>(
    py: Python<'py>,
    vessel: &Bound<'py, PyDict>,
    nu: Vec<f64>,
) -> BindResult<Triple<'py>> {
    guarded("vessel_matrices", || {
        let v = convert::vessel(vessel, "vessel")?;
        // Row-major: the transpose's column-major storage.
        let to_py = |m: nalgebra::Matrix3<f64>| rows(py, m.transpose().as_slice().to_vec(), 3);
        let [m, c, d] = evaluate::vessel_matrices(&v, &nu)?;
        Ok((to_py(m)?, to_py(c)?, to_py(d)?))
    })
}

/// Water-jet mapping (7).
#[pyfunction]
fn waterjet_tau(thrust: f64, delta: f64, x_delta: f64) -> BindResult<[f64; 3]> {
    guarded("waterjet_tau", || {
        Ok(evaluate::waterjet_tau(thrust, delta, x_delta)?.into())
    })
}

/// `controller_output`'s dict.
#[derive(IntoPyObject)]
struct LawEvaluation {
    tau: [f64; 3],
    state_dot: [f64; 6],
    d_hat: [f64; 3],
    initial_state: [f64; 6],
}

/// One evaluation of a controller's law: `tau`, the derivative of its internal state and its
/// disturbance estimate at `(t, eta, nu)` with reference row `[eta_d, eta_d-dot, eta_d-ddot]`
/// and internal state `state` (default: the controller's initial state at this measurement,
/// which is returned too). For checking a law against an independent implementation.
#[pyfunction]
#[pyo3(signature = (*, controller, model, t, eta, nu, reference, state=None))]
#[allow(clippy::too_many_arguments)]
fn controller_output(
    controller: &Bound<'_, PyDict>,
    model: Option<&Bound<'_, PyDict>>,
    t: f64,
    eta: [f64; 3],
    nu: [f64; 3],
    reference: [f64; 9],
    state: Option<[f64; 6]>,
) -> BindResult<LawEvaluation> {
    let model = match model {
        Some(d) => Some(convert::vessel(d, "controller model")?),
        None => None,
    };
    let spec = convert::controller(controller, model)?;
    guarded("controller_output", || {
        let (x0, out) = evaluate::controller_output(&spec, t, eta, nu, &reference, state.as_ref())?;
        Ok(LawEvaluation {
            tau: out.tau.into(),
            state_dot: out.state_dot.into(),
            d_hat: out.d_hat.into(),
            initial_state: x0.into(),
        })
    })
}

type Columns1<'py> = Bound<'py, PyArray1<f64>>;

/// The realisation of the wave settings `waves` for `seed`.
fn wave_field(waves: &Bound<'_, PyDict>, seed: &Bound<'_, PyAny>) -> BindResult<WaveField> {
    let seed = convert::count(seed, "seed", 0)?;
    Ok(WaveField::new(
        stage_settings::waves(&schema::value_of(waves.as_any())?)?,
        seed,
    )?)
}

/// The realised components of a wave field: `(omega, amplitude, phase, k)` arrays.
#[pyfunction]
fn wave_components<'py>(
    py: Python<'py>,
    waves: &Bound<'py, PyDict>,
    seed: &Bound<'py, PyAny>,
) -> BindResult<(Columns1<'py>, Columns1<'py>, Columns1<'py>, Columns1<'py>)> {
    let field = wave_field(waves, seed)?;
    let [a, b, c, d] = field.component_columns().map(|v| v.into_pyarray(py));
    Ok((a, b, c, d))
}

/// Wave elevation at earth-frame point `(x, y)` at times `t`, for the realisation of `seed`.
#[pyfunction]
fn wave_elevation<'py>(
    py: Python<'py>,
    waves: &Bound<'py, PyDict>,
    seed: &Bound<'py, PyAny>,
    t: PyReadonlyArray1<'py, f64>,
    x: f64,
    y: f64,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let field = wave_field(waves, seed)?;
    let times: Vec<f64> = t.as_array().iter().copied().collect();
    let out = py.detach(|| field.elevations(&times, x, y));
    Ok(out?.into_pyarray(py))
}

/// Body-frame wave loads at times `t` on a hull at pose `eta`, for the realisation of `seed`.
#[pyfunction]
fn wave_loads<'py>(
    py: Python<'py>,
    waves: &Bound<'py, PyDict>,
    seed: &Bound<'py, PyAny>,
    t: PyReadonlyArray1<'py, f64>,
    eta: [f64; 3],
) -> BindResult<Bound<'py, PyArray2<f64>>> {
    let field = wave_field(waves, seed)?;
    let times: Vec<f64> = t.as_array().iter().copied().collect();
    rows(py, field.loads_at(&times, &nalgebra::Vector3::from(eta)), 3)
}

/// The paper's trajectory `name` ("SET1" or "SET2") at times `t`: `(eta_d, eta_d_dot,
/// eta_d_ddot)`, each `(n, 3)`, from the same code a run on it evaluates at its stage times.
#[pyfunction]
fn paper_path<'py>(
    py: Python<'py>,
    name: &str,
    t: PyReadonlyArray1<'py, f64>,
) -> BindResult<Triple<'py>> {
    let path = usvcore_core::trajectory::PaperPath::named(name)?;
    let times: Vec<f64> = t.as_array().iter().copied().collect();
    let [a, b, c] = path.columns(&times);
    Ok((rows(py, a, 3)?, rows(py, b, 3)?, rows(py, c, 3)?))
}

/// The JONSWAP density `S(omega)` of `usvcore_core::environment::waves`.
#[pyfunction]
fn jonswap_density<'py>(
    py: Python<'py>,
    hs: f64,
    tp: f64,
    gamma: f64,
    omega: PyReadonlyArray1<'py, f64>,
) -> BindResult<Bound<'py, PyArray1<f64>>> {
    let s = Jonswap { hs, tp, gamma };
    Ok(omega
        .as_array()
        .iter()
        .map(|&w| s.density(w))
        .collect::<Vec<f64>>()
        .into_pyarray(py))
}

/// The compiled core of usvcore.
#[pymodule]
mod _core {
    #[pymodule_export]
    use super::error::{ConfigurationError, LawError, MemoryLimitError, UsvcoreError};
    #[pymodule_export]
    use super::guidance::PyPathBatch;
    #[pymodule_export]
    use super::laws::PyLaw;
    #[pymodule_export]
    use super::plant::{PyControlStepper, PyPlant, PyPlantBatch};
    #[pymodule_export]
    use super::run::{advance_many, PyRun, PyTimeGrid};
    #[pymodule_export]
    use super::schema::{check_setting, controller_defaults};
    #[pymodule_export]
    use super::{controller_output, paper_path, vessel_matrices, vessel_preset, waterjet_tau};
    #[pymodule_export]
    use super::{jonswap_density, wave_components, wave_elevation, wave_loads};

    #[pymodule_export]
    const VESSEL_PARAMS: [&str; 24] = usvcore_core::vessel::PARAM_NAMES;

    #[pymodule_export]
    const DEFAULT_DIVERGENCE_BOUND: f64 = usvcore_core::simulation::DEFAULT_DIVERGENCE_BOUND;

    #[pymodule_export]
    const ERROR_ATTRIBUTES: [&str; 5] = super::error::ATTRIBUTES;

    #[pymodule_export]
    const DEFAULT_MAX_RECORD_BYTES: u64 = usvcore_core::simulation::DEFAULT_MAX_RECORD_BYTES;

    #[pymodule_export]
    const MAX_LAW_STATES: usize = usvcore_core::controller::callback::MAX_LAW_STATES;

    #[pymodule_export]
    const CHUNK_STEPS: u64 = usvcore_core::simulation::CHUNK_STEPS;

    #[pymodule_export]
    const MAX_PLANT_STEPS: u64 = usvcore_core::simulation::plant_step::MAX_PLANT_STEPS;

    #[pymodule_export]
    const MAX_CALL_STEPS: u64 = usvcore_core::simulation::plant_step::MAX_CALL_STEPS;

    #[pymodule_export]
    const PLANT_CHUNK_STEPS: u64 = usvcore_core::simulation::plant_step::CHUNK_STEPS;

    #[pymodule_export]
    const TIME_RESOLUTION: f64 = usvcore_core::simulation::plant_step::TIME_RESOLUTION;

    /// The error attributes on the exception classes (`None` until a core error sets them).
    #[pymodule_init]
    fn init(m: &pyo3::Bound<'_, pyo3::types::PyModule>) -> pyo3::PyResult<()> {
        super::error::init_attributes(m.py())
    }
}
