//! Python exceptions of usvcore, declared once, and the one mapping from core errors: the
//! exception class of each [`CoreError`], its message, and its fields as the attributes of
//! [`ATTRIBUTES`] (`None` on the classes, for the exceptions raised in Python).

use pyo3::create_exception;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use pyo3::IntoPyObjectExt;
use usvcore_core::error::{Field, LawFailure};
use usvcore_core::CoreError;

create_exception!(
    usvcore,
    UsvcoreError,
    PyValueError,
    "Base class of every usvcore error (a ValueError).

Attributes
----------
kind : str or None
    The core's name for this kind of error (``'NotPositive'``, ``'NotMultiple'``,
    ``'TooLarge'``, ``'Law'``, ...), stable where the wording of the message is not.
parameter : str or None
    The setting or argument the error is about, as the message names it at its head
    (``'dt'``, ``'sampling.period'``, ``'tau[2, 1]'``; for a law's failure the output at
    fault, ``'tau'``, ``'z_dot'`` or ``'d_hat'``).
got : float, int, str, tuple or None
    The value the parameter was given, where the error holds it.
expected : float, int, str or None
    What it had to be, where the error holds it: a bound or a unit, a count, a type, a
    shape or the choices.
reason : str or None
    The message without the parameter's name in front of it.

Each is None where it does not apply, and all are None on an error raised by the Python
layer rather than the core."
);
create_exception!(
    usvcore,
    ConfigurationError,
    UsvcoreError,
    "Bad input: the message names the parameter, its value and what was expected."
);
create_exception!(
    usvcore,
    MemoryLimitError,
    ConfigurationError,
    "A run whose records would not fit in the memory budget; the message says what would fit."
);
create_exception!(
    usvcore,
    LawError,
    UsvcoreError,
    "A user control law failed during a run: it raised (the exception is the __cause__), or it \
     returned the wrong shape, the wrong type or a non-finite value. The message names the law \
     and the time."
);

/// The binding's error: a core error (mapped to its exception in one place, below) or a Python
/// exception raised on the way. Every function of the binding returns [`BindResult`], so `?`
/// takes either (the orphan rule forbids `From<CoreError> for PyErr` itself).
pub enum BindError {
    Core(CoreError),
    Py(PyErr),
}

/// The result of every function of the binding.
pub type BindResult<T> = Result<T, BindError>;

impl From<CoreError> for BindError {
    fn from(e: CoreError) -> Self {
        Self::Core(e)
    }
}

impl From<PyErr> for BindError {
    fn from(e: PyErr) -> Self {
        Self::Py(e)
    }
}

impl From<BindError> for PyErr {
    fn from(e: BindError) -> Self {
        let e = match e {
            BindError::Core(e) => e,
            BindError::Py(e) => return e,
        };
        let message = e.to_string();
        let err = match e {
            CoreError::TooLarge { .. }
            | CoreError::ReferenceTooLarge { .. }
            | CoreError::Allocation { .. } => MemoryLimitError::new_err(message),
            CoreError::WrongType { .. } => PyTypeError::new_err(message),
            CoreError::Law(_) => LawError::new_err(message),
            CoreError::Internal { .. } | CoreError::NonFiniteOutput { .. } => {
                UsvcoreError::new_err(message)
            }
            _ => ConfigurationError::new_err(message),
        };
        Python::attach(|py| match set_fields(py, &err, &e) {
            Ok(()) => err,
            Err(failed) => failed,
        })
    }
}

/// The attributes of every usvcore exception (see `UsvcoreError`'s docstring).
pub const ATTRIBUTES: [&str; 5] = ["kind", "parameter", "got", "expected", "reason"];

/// `e`'s fields as the attributes of [`ATTRIBUTES`] on the exception `err` raised for it.
fn set_fields(py: Python<'_>, err: &PyErr, e: &CoreError) -> PyResult<()> {
    let value = err.value(py);
    value.setattr("kind", e.kind())?;
    value.setattr("parameter", e.parameter())?;
    value.setattr("got", field(py, e.got())?)?;
    value.setattr("expected", field(py, e.expected())?)?;
    value.setattr("reason", e.reason())
}

/// A field as a Python value: a float, an int, a str, or a tuple (a shape, a few floats).
fn field(py: Python<'_>, f: Option<Field>) -> PyResult<Bound<'_, PyAny>> {
    match f {
        None => Ok(py.None().into_bound(py)),
        Some(Field::Float(v)) => v.into_bound_py_any(py),
        Some(Field::Int(v)) => v.into_bound_py_any(py),
        Some(Field::UInt(v)) => v.into_bound_py_any(py),
        Some(Field::Text(v)) => v.into_bound_py_any(py),
        Some(Field::Shape(v)) => Ok(PyTuple::new(py, v)?.into_any()),
        Some(Field::Floats(v)) => Ok(PyTuple::new(py, v)?.into_any()),
    }
}

/// The [`ATTRIBUTES`] as `None` on the base class, so that every usvcore exception has them
/// (those the Python layer raises too).
pub fn init_attributes(py: Python<'_>) -> PyResult<()> {
    let base = py.get_type::<UsvcoreError>();
    for name in ATTRIBUTES {
        base.setattr(name, py.None())?;
    }
    Ok(())
}

/// A user law's failure as the `LawError` to raise, with its fields.
pub fn law_error(failure: LawFailure) -> PyErr {
    BindError::Core(CoreError::Law(Box::new(failure))).into()
}

/// A panic in the core in `what`, caught at the boundary: never a bare `PanicException`.
pub fn internal_err(what: &str) -> BindError {
    CoreError::Internal { what: what.into() }.into()
}
