//! Conversions from Python values to core types. Everything from Python is checked here or in the
//! core; nothing is unwrapped.

use crate::error::BindError;
use nalgebra::{Matrix3, Vector3};
use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyInt};
use pyo3::types::{PyDict, PyDictMethods};
use std::borrow::Cow;
use usvcore_core::controller::dobsmc::LawForm;
use usvcore_core::controller::{Adsc, ControllerSpec, DobSmc, OpenLoop, Pid};
use usvcore_core::disturbance::Disturbance;
use usvcore_core::error::all_finite;
use usvcore_core::simulation::disturbance_from_table;
use usvcore_core::vessel::{Vessel, VesselParams, PARAM_NAMES};
use usvcore_core::CoreError;

/// A short `repr` of a Python value for messages.
pub fn describe(obj: &Bound<'_, PyAny>) -> String {
    let text = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "<unprintable>".to_string());
    if text.chars().count() > 80 {
        format!("{}...", text.chars().take(77).collect::<String>())
    } else {
        text
    }
}

/// A `TypeError` naming the argument, what was expected and what was given.
pub fn type_err(name: &str, expected: &str, obj: &Bound<'_, PyAny>) -> PyErr {
    err(CoreError::WrongType {
        name: name.into(),
        expected: expected.into(),
        got: describe(obj),
    })
}

/// The exception of a core error.
pub fn err(e: CoreError) -> PyErr {
    BindError(e).into()
}

/// An integer argument `>= min` (bools refused).
pub fn count(obj: &Bound<'_, PyAny>, name: &str, min: u64) -> PyResult<u64> {
    if obj.is_instance_of::<PyBool>() || !obj.is_instance_of::<PyInt>() {
        return Err(type_err(name, "an integer", obj));
    }
    match obj.extract::<u64>() {
        Ok(v) if v >= min => Ok(v),
        _ => Err(err(CoreError::BadInteger {
            name: name.into(),
            min,
            got: describe(obj),
        })),
    }
}

/// An index or count argument (`>= min`, fits in `usize`), named in its error.
pub fn index(obj: &Bound<'_, PyAny>, name: &str, min: u64) -> PyResult<usize> {
    let v = count(obj, name, min)?;
    usize::try_from(v).map_err(|_| {
        err(CoreError::BadInteger {
            name: name.into(),
            min,
            got: describe(obj),
        })
    })
}

/// A vector of exactly `n` finite floats.
pub fn finite_vec(v: &[f64], name: &str, n: usize) -> PyResult<()> {
    if v.len() != n {
        return Err(err(CoreError::WrongLength {
            name: name.into(),
            expected: n,
            got: v.len(),
        }));
    }
    all_finite(name, v).map_err(BindError)?;
    Ok(())
}

/// A required string entry of a dict.
fn string(d: &Bound<'_, PyDict>, what: &str, key: &str) -> PyResult<String> {
    let obj = item(d, what, key)?;
    obj.extract()
        .map_err(|_| type_err(&format!("{what}.{key}"), "a str", &obj))
}

/// A required key of a dict.
pub(crate) fn item<'py>(
    d: &Bound<'py, PyDict>,
    what: &str,
    key: &str,
) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?.ok_or_else(|| missing(what, key))
}

/// The error of a required key missing from a dict.
fn missing(what: &str, key: &str) -> PyErr {
    err(CoreError::MissingKey {
        what: what.into(),
        key: key.into(),
    })
}

/// A float-vector entry of exactly `n` values.
pub(crate) fn vec_n(d: &Bound<'_, PyDict>, what: &str, key: &str, n: usize) -> PyResult<Vec<f64>> {
    let obj = item(d, what, key)?;
    let v: Vec<f64> = obj.extract().map_err(|_| {
        type_err(
            &format!("{what}.{key}"),
            &format!("a sequence of {n} floats"),
            &obj,
        )
    })?;
    if v.len() != n {
        return Err(err(CoreError::WrongLength {
            name: format!("{what}.{key}"),
            expected: n,
            got: v.len(),
        }));
    }
    Ok(v)
}

pub(crate) fn vec3(d: &Bound<'_, PyDict>, what: &str, key: &str) -> PyResult<Vector3<f64>> {
    Ok(Vector3::from_column_slice(&vec_n(d, what, key, 3)?))
}

pub(crate) fn float(d: &Bound<'_, PyDict>, what: &str, key: &str) -> PyResult<f64> {
    let obj = item(d, what, key)?;
    obj.extract()
        .map_err(|_| type_err(&format!("{what}.{key}"), "a float", &obj))
}

/// A vessel from a dict of the 24 parameters of [`PARAM_NAMES`]; unknown keys are refused.
pub fn vessel(d: &Bound<'_, PyDict>, what: &str) -> PyResult<Vessel> {
    let mut a = [0.0; 24];
    for (slot, name) in a.iter_mut().zip(PARAM_NAMES) {
        let Some(v) = d.get_item(name)? else {
            known_names(d, what)?; // a misspelt name is named before the one it lacks
            return Err(missing(what, name));
        };
        *slot = v
            .extract()
            .map_err(|_| type_err(&format!("{what}.{name}"), "a float", &v))?;
    }
    // All 24 names present: any further key is unknown.
    if d.len() != PARAM_NAMES.len() {
        known_names(d, what)?;
    }
    Ok(Vessel::new(VesselParams::from_array(&a), what).map_err(BindError)?)
}

/// Refuse a key of a vessel dict that is not one of [`PARAM_NAMES`].
fn known_names(d: &Bound<'_, PyDict>, what: &str) -> PyResult<()> {
    for key in d.keys() {
        let k: String = key
            .extract()
            .map_err(|_| type_err(&format!("{what} parameter name"), "a str", &key))?;
        if !PARAM_NAMES.contains(&k.as_str()) {
            return Err(err(CoreError::UnknownParameter {
                what: what.into(),
                name: k,
                expected: PARAM_NAMES.join(", "),
            }));
        }
    }
    Ok(())
}

/// A controller from `{"kind": ..., ...}`; `model` is the nominal vessel it is built on.
pub fn controller(d: &Bound<'_, PyDict>, model: Option<Vessel>) -> PyResult<ControllerSpec> {
    let kind = string(d, "controller", "kind")?;
    match kind.as_str() {
        "dobsmc" => {
            let model = model.ok_or_else(|| err(CoreError::NoModel))?;
            let h = vec_n(d, "controller", "h", 9)?;
            let form = string(d, "controller", "form")?;
            let form = match form.as_str() {
                "exact" => LawForm::Exact,
                "printed" => LawForm::Printed,
                other => {
                    return Err(err(CoreError::BadChoice {
                        name: "controller.form",
                        expected: "'exact' or 'printed'",
                        got: other.into(),
                    }))
                }
            };
            let c = DobSmc::new(
                model,
                vec3(d, "controller", "k")?,
                vec3(d, "controller", "epsilon")?,
                float(d, "controller", "delta")?,
                Matrix3::from_row_slice(&h),
                vec3(d, "controller", "d_hat0")?,
                form,
            )
            .map_err(BindError)?;
            Ok(ControllerSpec::DobSmc(c))
        }
        "pid" => {
            let c = Pid {
                kp: vec3(d, "controller", "kp")?,
                kd: vec3(d, "controller", "kd")?,
                ki: vec3(d, "controller", "ki")?,
            };
            c.validate().map_err(BindError)?;
            Ok(ControllerSpec::Pid(c))
        }
        "adsc" => {
            let c = Adsc::new(
                vec3(d, "controller", "a")?,
                vec3(d, "controller", "b")?,
                float(d, "controller", "k_v")?,
                float(d, "controller", "k_c1")?,
                float(d, "controller", "k_c2")?,
                float(d, "controller", "d_w")?,
                float(d, "controller", "tau")?,
                vec3(d, "controller", "gamma")?,
            )
            .map_err(BindError)?;
            Ok(ControllerSpec::Adsc(c))
        }
        "open_loop" => {
            let c = OpenLoop::new(vec3(d, "controller", "tau")?).map_err(BindError)?;
            Ok(ControllerSpec::OpenLoop(c))
        }
        other => Err(err(CoreError::UnknownKind {
            what: "controller",
            got: other.into(),
            expected: "'dobsmc', 'pid', 'adsc' or 'open_loop'",
        })),
    }
}

/// A disturbance from its bias and an `(n, 5)` array of `[channel, kind, amplitude, omega,
/// phase]` rows (`usvcore_core::simulation::disturbance_from_table` checks both).
pub fn disturbance(bias: &[f64], terms: &PyReadonlyArray2<'_, f64>) -> PyResult<Disturbance> {
    let table = contiguous(terms);
    Ok(disturbance_from_table(bias, &table, terms.shape()).map_err(BindError)?)
}

/// An array's values, flat and row-major: its own memory when it is C-contiguous (the usual
/// case, no copy), a copy otherwise.
fn contiguous<'a>(a: &'a PyReadonlyArray2<'_, f64>) -> Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// One `(m, 3)` array of a reference chunk, flat and row-major (see [`contiguous`]).
pub fn flat<'a>(
    a: &'a PyReadonlyArray2<'_, f64>,
    name: &str,
    rows: usize,
) -> PyResult<Cow<'a, [f64]>> {
    if a.shape() != [rows, 3] {
        return Err(err(CoreError::WrongShape {
            name: format!("reference.{name}"),
            expected: format!("({rows}, 3)"),
            got: a.shape().to_vec(),
        }));
    }
    Ok(contiguous(a))
}
