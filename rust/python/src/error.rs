//! Python exceptions of usvcore, declared once, and the one mapping from core errors.

use pyo3::create_exception;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::PyErr;
use usvcore_core::CoreError;

create_exception!(
    usvcore,
    UsvcoreError,
    PyValueError,
    "Base class of every usvcore error (a ValueError)."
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
        match e {
            err @ (CoreError::TooLarge { .. }
            | CoreError::ReferenceTooLarge { .. }
            | CoreError::Allocation { .. }) => MemoryLimitError::new_err(err.to_string()),
            err @ CoreError::WrongType { .. } => PyTypeError::new_err(err.to_string()),
            err @ CoreError::Law(_) => LawError::new_err(err.to_string()),
            err @ (CoreError::Internal { .. } | CoreError::NonFiniteOutput { .. }) => {
                UsvcoreError::new_err(err.to_string())
            }
            err => ConfigurationError::new_err(err.to_string()),
        }
    }
}

/// A panic in the core in `what`, caught at the boundary: never a bare `PanicException`.
pub fn internal_err(what: &str) -> BindError {
    CoreError::Internal { what: what.into() }.into()
}
