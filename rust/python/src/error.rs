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

/// Wrapper so the core's error can become a `PyErr` through `?` (orphan rule).
pub struct BindError(pub CoreError);

impl From<CoreError> for BindError {
    fn from(e: CoreError) -> Self {
        Self(e)
    }
}

impl From<BindError> for PyErr {
    fn from(e: BindError) -> Self {
        match e.0 {
            err @ (CoreError::TooLarge { .. }
            | CoreError::ReferenceTooLarge { .. }
            | CoreError::Allocation { .. }) => MemoryLimitError::new_err(err.to_string()),
            err @ CoreError::WrongType { .. } => PyTypeError::new_err(err.to_string()),
            err @ (CoreError::Internal { .. } | CoreError::NonFiniteOutput { .. }) => {
                UsvcoreError::new_err(err.to_string())
            }
            err => ConfigurationError::new_err(err.to_string()),
        }
    }
}

/// A panic in the core in `what`, caught at the boundary: never a bare `PanicException`.
pub fn internal_err(what: &str) -> PyErr {
    BindError(CoreError::Internal { what: what.into() }).into()
}
