//! User control laws in the loop (`usvcore.PythonLaw`, `usvcore.CompiledLaw`): the binding side
//! of `usvcore_core::controller::callback`.
//!
//! - `Law`: what `usvcore.laws` hands a run: a name, the number of states, their initial value,
//!   and either a Python callable or the address of a C function (with its parameters).
//! - A Python law is called with the interpreter attached (`Python::attach`, cheap when the run
//!   holds it already, as a serial run does); an exception it raises is kept and re-raised by
//!   the run, chained (`__cause__`) to the user's exception and its traceback.
//! - A compiled law is a plain C call; runs driven by one release the interpreter for their
//!   whole chunk, serial or in a batch. The Python object that owns its code (`owner`: a ctypes
//!   callback, a numba cfunc) is kept by the `Law` and by every run built from it.
//! - A Python law's outputs are read as real numbers without numpy's lossy conversions: a
//!   complex, boolean or text array (or entry) is refused, as is a masked array; entries of an
//!   object array (or a list numpy makes one of) go through `float()`, whose exception is kept.

use crate::error::{law_error, BindResult};
use numpy::ndarray::Array2;
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArrayDescrMethods, PyArrayLike1, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyBytes, PyComplex, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::sync::{Arc, Mutex};
use usvcore_core::controller::callback::{
    check_law_source, law_states, CFnLaw, CallbackLaw, LawCallback, LawFault, LawFn, LawInput,
    LawOutput, LawValue, MAX_LAW_ADDRESS, MIN_LAW_ADDRESS,
};
use usvcore_core::error::CoreResult;
use usvcore_core::user_law::UserLaw;

/// A law as `usvcore.laws` describes it to the core, for one run.
#[pyclass(frozen, module = "usvcore._core", name = "Law")]
pub struct PyLaw {
    name: String,
    n_states: usize,
    initial_state: Vec<f64>,
    function: Option<Py<PyAny>>,
    address: usize,
    params: Vec<f64>,
    /// What owns the code at `address` (a ctypes callback, a numba cfunc), kept alive by this
    /// law and by every run built from it.
    owner: Option<Arc<Py<PyAny>>>,
}

#[pymethods]
impl PyLaw {
    /// `function(t, eta, nu, ref, z)` (a Python law) or `address` (a C function of the
    /// signature of `usvcore.LAW_SIGNATURE`, with `params`, and `owner`, the object that owns
    /// its code, if any): exactly one of the two.
    #[new]
    #[pyo3(signature = (*, name, n_states, initial_state, function = None, address = 0, params = Vec::new(), owner = None))]
    fn new(
        name: String,
        n_states: i64,
        initial_state: Vec<f64>,
        function: Option<Py<PyAny>>,
        address: usize,
        params: Vec<f64>,
        owner: Option<Py<PyAny>>,
    ) -> BindResult<Self> {
        let n_states = law_states(&name, n_states)?;
        check_law_source(&name, function.is_some(), address)?;
        let law = Self {
            name,
            n_states,
            initial_state,
            function,
            address,
            params,
            owner: owner.map(Arc::new),
        };
        // The checks of the core's law (states, initial state, params), before any run.
        law.build()?;
        Ok(law)
    }

    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    #[getter]
    fn n_states(&self) -> usize {
        self.n_states
    }

    #[getter]
    fn compiled(&self) -> bool {
        self.function.is_none()
    }

    /// The lowest function address a compiled law may have (below: the null page region).
    #[classattr]
    const MIN_ADDRESS: usize = MIN_LAW_ADDRESS;

    /// The end (exclusive) of the user-space address range of this platform.
    #[classattr]
    const MAX_ADDRESS: usize = MAX_LAW_ADDRESS;
}

impl PyLaw {
    /// The law for one run.
    pub fn build(&self) -> CoreResult<RunLaw> {
        let (name, n, z0) = (&self.name, self.n_states, &self.initial_state[..]);
        Ok(match &self.function {
            Some(f) => UserLaw::Callback(CallbackLaw::new(
                PyCallback {
                    f: Python::attach(|py| f.clone_ref(py)),
                    raised: Mutex::new(None),
                },
                name,
                n,
                z0,
            )?),
            None => {
                // SAFETY: `usvcore.CompiledLaw` checked the function's signature (a numba cfunc
                // against LAW_SIGNATURE) or its user vouched for it (a raw address, documented
                // as needing that C signature); the address is not null.
                let f: LawFn = unsafe { std::mem::transmute::<usize, LawFn>(self.address) };
                let mut cf = unsafe { CFnLaw::new(f, self.params.clone()) }?;
                if let Some(owner) = &self.owner {
                    cf = cf.owned_by(owner.clone());
                }
                UserLaw::Compiled(CallbackLaw::new(cf, name, n, z0)?)
            }
        })
    }
}

/// A Python callable as a law; the first exception it raised, for the run to re-raise.
pub struct PyCallback {
    f: Py<PyAny>,
    raised: Mutex<Option<PyErr>>,
}

/// `obj` as `n` floats written to `out`, or what is wrong with it (`value`: which output; the
/// exception of an entry's `float()` is kept in `raised`). The values are looked at as numpy
/// sees them before any conversion: numpy would drop an imaginary part, read a bool as 0 or 1
/// and parse a string, so a complex, boolean or text array is refused, and so is a masked
/// array (its mask would be lost); an object array's entries go through `float()`. A bool in a
/// list or tuple is refused too (numpy would promote `[1.0, True, 0.0]` to floats).
fn floats(
    obj: &Bound<'_, PyAny>,
    value: LawValue,
    expected: usize,
    out: &mut [f64],
    raised: &Mutex<Option<PyErr>>,
) -> Result<(), LawFault> {
    let given = obj.cast::<PyUntypedArray>().ok();
    let array = match given {
        Some(a) => Some(a.clone()),
        // A string is not a sequence of numbers (numpy would make a 0-d text array of it).
        None if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() => None,
        None => {
            if let Some((index, x)) = first_bool(obj) {
                return Err(LawFault::NotRealEntry {
                    value,
                    index,
                    type_name: type_name(&x),
                    expected,
                });
            }
            match as_array(obj) {
                Ok(a) => a,
                Err(e) => {
                    let repr = e.value(obj.py()).repr().ok().map(|r| r.to_string());
                    *raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                    return Err(LawFault::ArrayRaised {
                        value,
                        type_name: type_name(obj),
                        repr,
                    });
                }
            }
        }
    };
    if let Some(a) = array.filter(|a| a.ndim() == 1) {
        if given.is_some() && !obj.is_exact_instance_of::<PyUntypedArray>() && is_masked(obj) {
            return Err(LawFault::Masked { value, expected });
        }
        let dtype = a.dtype();
        match dtype.kind() {
            b'f' | b'i' | b'u' => return numbers(a.as_any(), value, expected, out),
            b'O' => return object_floats(&a, value, expected, out, raised),
            kind => {
                return Err(LawFault::NotReal {
                    value,
                    kind: char::from(kind),
                    dtype: dtype.to_string(),
                    expected,
                })
            }
        }
    }
    numbers(obj, value, expected, out)
}

static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static NUMPY_BOOL: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static NUMPY_COMPLEX: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static IS_MASKED: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// Whether `x` is an instance of numpy's `name` (`cell` holds it once imported).
fn numpy_instance(x: &Bound<'_, PyAny>, cell: &PyOnceLock<Py<PyAny>>, name: &str) -> bool {
    cell.import(x.py(), "numpy", name)
        .is_ok_and(|t| x.is_instance(t).unwrap_or(false))
}

/// Whether `x` is a Python or numpy bool (a float or an int at once: the common case).
fn is_bool(x: &Bound<'_, PyAny>) -> bool {
    if x.is_exact_instance_of::<PyFloat>() || x.is_exact_instance_of::<PyInt>() {
        return false;
    }
    x.is_instance_of::<PyBool>() || numpy_instance(x, &NUMPY_BOOL, "bool_")
}

/// The first bool in the list or tuple `obj`, with its index.
fn first_bool<'py>(obj: &Bound<'py, PyAny>) -> Option<(usize, Bound<'py, PyAny>)> {
    if let Ok(l) = obj.cast::<PyList>() {
        return l.iter().enumerate().find(|(_, x)| is_bool(x));
    }
    let t = obj.cast::<PyTuple>().ok()?;
    t.iter().enumerate().find(|(_, x)| is_bool(x))
}

/// The name of `x`'s type.
fn type_name(x: &Bound<'_, PyAny>) -> String {
    x.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// `numpy.asarray(obj)` (no conversion), or the exception it raised (`None`: not an array).
fn as_array<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Option<Bound<'py, PyUntypedArray>>> {
    let asarray = ASARRAY.import(obj.py(), "numpy", "asarray")?;
    Ok(asarray.call1((obj,))?.cast_into::<PyUntypedArray>().ok())
}

/// Whether the ndarray subclass `obj` is a numpy masked array.
fn is_masked(obj: &Bound<'_, PyAny>) -> bool {
    IS_MASKED
        .import(obj.py(), "numpy.ma", "isMaskedArray")
        .and_then(|f| f.call1((obj,)))
        .and_then(|r| r.is_truthy())
        .unwrap_or(false)
}

/// The entries of the 1-D object array `a` through `float()`; a bool, complex or string entry
/// (or one of a type with neither `__float__` nor `__index__`) is refused.
fn object_floats(
    a: &Bound<'_, PyUntypedArray>,
    value: LawValue,
    expected: usize,
    out: &mut [f64],
    raised: &Mutex<Option<PyErr>>,
) -> Result<(), LawFault> {
    let py = a.py();
    let got = a.len();
    if got != expected {
        return Err(LawFault::WrongLength {
            value,
            got,
            expected,
        });
    }
    let not_real = |x: &Bound<'_, PyAny>| -> bool {
        if is_bool(x)
            || x.is_instance_of::<PyComplex>()
            || x.is_instance_of::<PyString>()
            || x.is_instance_of::<PyBytes>()
        {
            return true;
        }
        let ty = x.get_type();
        numpy_instance(x, &NUMPY_COMPLEX, "complexfloating")
            || !(ty.hasattr("__float__").unwrap_or(false)
                || ty.hasattr("__index__").unwrap_or(false))
    };
    let entries = a.as_any().try_iter().map_err(|_| LawFault::NotAnArray {
        value,
        type_name: Some("ndarray".into()),
        expected,
    })?;
    for (index, (x, o)) in entries.zip(out.iter_mut()).enumerate() {
        let Ok(x) = x else {
            return Err(LawFault::NotAnArray {
                value,
                type_name: Some("ndarray".into()),
                expected,
            });
        };
        if not_real(&x) {
            return Err(LawFault::NotRealEntry {
                value,
                index,
                type_name: type_name(&x),
                expected,
            });
        }
        match x.extract::<f64>() {
            Ok(v) => *o = v,
            Err(e) => {
                let repr = e.value(py).repr().ok().map(|r| r.to_string());
                *raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                return Err(LawFault::EntryRaised {
                    value,
                    index,
                    type_name: type_name(&x),
                    repr,
                });
            }
        }
    }
    Ok(())
}

/// `obj` (real numbers) as `n` floats written to `out`, converted by numpy.
fn numbers(
    obj: &Bound<'_, PyAny>,
    value: LawValue,
    expected: usize,
    out: &mut [f64],
) -> Result<(), LawFault> {
    let Ok(a) = obj.extract::<PyArrayLike1<'_, f64, AllowTypeChange>>() else {
        return Err(match obj.cast::<numpy::PyUntypedArray>() {
            Ok(a) => LawFault::WrongArray {
                value,
                shape: a.shape().to_vec(),
                dtype: a.dtype().to_string(),
                expected,
            },
            Err(_) => LawFault::NotAnArray {
                value,
                type_name: obj.get_type().name().ok().map(|n| n.to_string()),
                expected,
            },
        });
    };
    let v = a.as_array();
    if v.len() != expected {
        let got = v.len();
        return Err(LawFault::WrongLength {
            value,
            got,
            expected,
        });
    }
    for (o, x) in out.iter_mut().zip(v.iter()) {
        *o = *x;
    }
    Ok(())
}

impl PyCallback {
    fn call_py(
        &self,
        py: Python<'_>,
        input: &LawInput<'_>,
        out: &mut LawOutput,
    ) -> Result<(), LawFault> {
        let eta = PyArray1::from_slice(py, &input.eta[..3]);
        let nu = PyArray1::from_slice(py, &input.nu);
        let r = &input.reference;
        let reference = Array2::from_shape_fn((3, 3), |(i, j)| r[3 * i + j]).into_pyarray(py);
        let z = PyArray1::from_slice(py, input.z);
        let ret = match self.f.bind(py).call1((input.t, eta, nu, reference, z)) {
            Ok(r) => r,
            Err(e) => {
                let repr = e.value(py).repr().ok().map(|r| r.to_string());
                *self.raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                return Err(LawFault::Raised { repr });
            }
        };
        let n = input.z.len();
        // `(tau, z_dot)` or `(tau, z_dot, d_hat)`: a tuple whose first item is not a number.
        let parts: Vec<Bound<'_, PyAny>> = match ret.cast::<PyTuple>() {
            Ok(t)
                if (2..=3).contains(&t.len())
                    && t.get_item(0).is_ok_and(|x| x.extract::<f64>().is_err()) =>
            {
                t.iter().collect()
            }
            _ => vec![ret],
        };
        let raised = &self.raised;
        floats(&parts[0], LawValue::Tau, 3, &mut out.tau, raised)?;
        match parts.get(1) {
            Some(z_dot) => floats(z_dot, LawValue::ZDot, n, &mut out.z_dot[..n], raised)?,
            None if n > 0 => return Err(LawFault::TauAlone { n_states: n }),
            None => {}
        }
        if let Some(d_hat) = parts.get(2) {
            floats(d_hat, LawValue::DHat, 3, &mut out.d_hat, raised)?;
            // A NaN the law returned is not "no estimate" (as an unwritten d_hat of a compiled
            // law is): reported as it is, unless tau or z_dot is already (the core says which).
            let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
            if out.d_hat.iter().any(|x| x.is_nan()) && finite(&out.tau) && finite(&out.z_dot[..n]) {
                let values = out.d_hat.to_vec();
                let value = LawValue::DHat;
                return Err(LawFault::NonFinite { value, values });
            }
        }
        Ok(())
    }
}

impl LawCallback for PyCallback {
    fn call(&self, input: &LawInput<'_>, out: &mut LawOutput) -> Result<(), LawFault> {
        Python::attach(|py| self.call_py(py, input, out))
    }
}

/// A law as a run holds it.
pub type RunLaw = UserLaw<PyCallback>;

/// The law's failure as the exception to raise: a `LawError` naming the law and the time,
/// chained to the user's exception; a `KeyboardInterrupt` (or other non-`Exception`) as it was.
pub fn failure(law: &RunLaw, py: Python<'_>) -> Option<PyErr> {
    let failure = law.failure()?;
    let raised = match law {
        UserLaw::Callback(l) => l
            .callback()
            .raised
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take(),
        UserLaw::Compiled(_) => None,
    };
    Some(match raised {
        Some(e) if !e.is_instance_of::<PyException>(py) => e,
        Some(e) => {
            let err = law_error(failure);
            err.set_cause(py, Some(e));
            err
        }
        None => law_error(failure),
    })
}

/// Drop the estimate column of the output of a run driven by a law that never gave one.
pub fn fix_output(law: &RunLaw, d: &Bound<'_, PyDict>) -> BindResult<()> {
    if !law.gave_estimate() {
        let py = d.py();
        d.set_item("disturbance_estimate", py.None())?;
        d.set_item("observer_error", py.None())?;
    }
    Ok(())
}
