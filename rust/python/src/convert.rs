//! Conversions from Python values to core types. Everything from Python is checked here or in the
//! core; nothing is unwrapped.

use crate::error::{BindError, BindResult};
pub use crate::schema::describe;
use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use pyo3::types::{PyBool, PyInt};
use std::borrow::Cow;
use usvcore_core::controller::ControllerSpec;
use usvcore_core::disturbance::Disturbance;
use usvcore_core::error::at_least;
use usvcore_core::simulation::disturbance_from_table;
use usvcore_core::vessel::Vessel;
use usvcore_core::CoreError;

/// A `TypeError` naming the argument, what was expected and what was given.
pub fn type_err(name: &str, expected: &str, obj: &Bound<'_, PyAny>) -> BindError {
    err(CoreError::WrongType {
        name: name.into(),
        expected: expected.into(),
        got: describe(obj),
    })
}

/// The binding error of a core error.
pub fn err(e: CoreError) -> BindError {
    e.into()
}

/// An integer argument `>= min` (bools refused; the core checks the bound).
pub fn count(obj: &Bound<'_, PyAny>, name: &str, min: u64) -> BindResult<u64> {
    if obj.is_instance_of::<PyBool>() || !obj.is_instance_of::<PyInt>() {
        return Err(type_err(name, "an integer", obj));
    }
    let v = obj.extract().map_err(|_| bad_integer(obj, name, min))?;
    Ok(at_least(name, v, min)?)
}

/// An index or count argument (`>= min`, fits in `usize`), named in its error.
pub fn index(obj: &Bound<'_, PyAny>, name: &str, min: u64) -> BindResult<usize> {
    usize::try_from(count(obj, name, min)?).map_err(|_| bad_integer(obj, name, min))
}

fn bad_integer(obj: &Bound<'_, PyAny>, name: &str, min: u64) -> BindError {
    let (name, got) = (name.into(), describe(obj));
    CoreError::BadInteger { name, min, got }.into()
}

/// A vessel from a dict (`usvcore.Vessel.to_dict()`), named `what` in errors.
pub fn vessel(d: &Bound<'_, PyDict>, what: &str) -> BindResult<Vessel> {
    let value = crate::schema::value_of(d.as_any())?;
    Ok(usvcore_core::vessel::from_settings(&value, what)?)
}

/// A controller from `{"kind": ..., ...}`; `model` is the nominal vessel it is built on.
pub fn controller(d: &Bound<'_, PyDict>, model: Option<Vessel>) -> BindResult<ControllerSpec> {
    let value = crate::schema::value_of(d.as_any())?;
    Ok(usvcore_core::controller::from_settings(&value, model)?)
}

/// A disturbance from its bias and an `(n, 5)` array of `[channel, kind, amplitude, omega,
/// phase]` rows (`usvcore_core::simulation::disturbance_from_table` checks both).
pub fn disturbance(bias: &[f64], terms: &PyReadonlyArray2<'_, f64>) -> BindResult<Disturbance> {
    let table = contiguous(terms);
    Ok(disturbance_from_table(bias, &table, terms.shape())?)
}

/// An array's values, flat and row-major: its own memory when it is C-contiguous (the usual
/// case, no copy), a copy otherwise.
pub fn contiguous<'a>(a: &'a PyReadonlyArray2<'_, f64>) -> Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// The three `(m, 3)` arrays `[eta_d, eta_d-dot, eta_d-ddot]` of a reference chunk, flat and
/// row-major (see [`contiguous`]); `m` is the first one's.
pub fn columns<'a>(
    eta_d: &'a PyReadonlyArray2<'_, f64>,
    eta_d_dot: &'a PyReadonlyArray2<'_, f64>,
    eta_d_ddot: &'a PyReadonlyArray2<'_, f64>,
) -> BindResult<[Cow<'a, [f64]>; 3]> {
    let rows = eta_d.shape()[0];
    let column = |a: &'a PyReadonlyArray2<'_, f64>, name: &str| {
        if a.shape() != [rows, 3] {
            return Err(BindError::from(CoreError::WrongShape {
                name: format!("reference.{name}"),
                expected: format!("({rows}, 3)"),
                got: a.shape().to_vec(),
            }));
        }
        Ok(contiguous(a))
    };
    Ok([
        column(eta_d, "eta_d")?,
        column(eta_d_dot, "eta_d_dot")?,
        column(eta_d_ddot, "eta_d_ddot")?,
    ])
}
