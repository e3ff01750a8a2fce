//! Conversions from Python values to core types. Everything from Python is checked here or in the
//! core; nothing is unwrapped.

use crate::error::BindError;
use nalgebra::{Matrix3, Vector3};
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyInt};
use pyo3::types::{PyDict, PyDictMethods};
use std::borrow::Cow;
use usvcore_core::controller::dobsmc::LawForm;
use usvcore_core::controller::pid::{Derivative, IntegralFrame};
use usvcore_core::controller::{Adsc, ControllerSpec, DobSmc, OpenLoop, Pid};
use usvcore_core::disturbance::{Disturbance, Harmonic, Term};
use usvcore_core::error::all_finite;
use usvcore_core::integrator::Integrator;
use usvcore_core::reference::RefSample;
use usvcore_core::vessel::{CoriolisForm, Vessel, VesselParams, PARAM_NAMES};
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
    d.get_item(key)?.ok_or_else(|| {
        err(CoreError::MissingKey {
            what: what.into(),
            key: key.into(),
        })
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

/// A vessel from a dict of the 24 parameters of [`PARAM_NAMES`] and, optionally, `"coriolis_form"`
/// (the reading of (5); `"printed"` when absent); unknown keys are refused.
pub fn vessel(d: &Bound<'_, PyDict>, what: &str) -> PyResult<Vessel> {
    let form = match d.get_item("coriolis_form")? {
        None => CoriolisForm::Printed,
        Some(o) => CoriolisForm::from_name(
            &o.extract::<String>()
                .map_err(|_| type_err(&format!("{what}.coriolis_form"), "a str", &o))?,
        )
        .map_err(BindError)?,
    };
    let n_params = d.len() - usize::from(d.contains("coriolis_form")?);
    // Fast path: exactly the 24 names, all floats (what usvcore.Vessel.to_dict gives).
    if n_params == PARAM_NAMES.len() {
        let mut a = [0.0; 24];
        let mut all = true;
        for (slot, name) in a.iter_mut().zip(PARAM_NAMES) {
            match d.get_item(name)?.map(|o| o.extract::<f64>()) {
                Some(Ok(v)) => *slot = v,
                _ => {
                    all = false;
                    break;
                }
            }
        }
        if all {
            let v = Vessel::new(VesselParams::from_array(&a), what).map_err(BindError)?;
            return Ok(v.with_coriolis(form));
        }
    }
    // Otherwise check key by key, for the message.
    for key in d.keys() {
        let k: String = key
            .extract()
            .map_err(|_| type_err(&format!("{what} parameter name"), "a str", &key))?;
        if k != "coriolis_form" && !PARAM_NAMES.contains(&k.as_str()) {
            return Err(err(CoreError::UnknownParameter {
                what: what.into(),
                name: k,
                expected: PARAM_NAMES.join(", "),
            }));
        }
    }
    let mut a = [0.0; 24];
    for (slot, name) in a.iter_mut().zip(PARAM_NAMES) {
        *slot = float(d, what, name)?;
    }
    let v = Vessel::new(VesselParams::from_array(&a), what).map_err(BindError)?;
    Ok(v.with_coriolis(form))
}

/// The integration scheme named `name` (`"rk4"` when `None`).
pub fn integrator(name: Option<&str>) -> PyResult<Integrator> {
    name.map_or(Ok(Integrator::Rk4), |n| {
        Integrator::from_name(n).map_err(|e| BindError(e).into())
    })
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
            let choice = |key: &str| -> PyResult<Option<String>> {
                match d.get_item(key)? {
                    None => Ok(None),
                    Some(_) => string(d, "controller", key).map(Some),
                }
            };
            let mut c = Pid::new(
                vec3(d, "controller", "kp")?,
                vec3(d, "controller", "kd")?,
                vec3(d, "controller", "ki")?,
            );
            if let Some(f) = choice("integral_frame")? {
                c.integral_frame = IntegralFrame::from_name(&f).map_err(BindError)?;
            }
            if let Some(f) = choice("derivative")? {
                c.derivative = Derivative::from_name(&f).map_err(BindError)?;
            }
            if d.contains("xi0")? {
                c.xi0 = vec3(d, "controller", "xi0")?;
            }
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
/// phase]` rows, `kind` 0 for sine and 1 for cosine.
pub fn disturbance(bias: Vec<f64>, terms: PyReadonlyArray2<'_, f64>) -> PyResult<Disturbance> {
    if bias.len() != 3 {
        return Err(err(CoreError::WrongLength {
            name: "disturbance.bias".into(),
            expected: 3,
            got: bias.len(),
        }));
    }
    let arr = terms.as_array();
    if arr.ncols() != 5 {
        return Err(err(CoreError::WrongShape {
            name: "disturbance.terms".into(),
            expected: "(n, 5)".into(),
            got: arr.shape().to_vec(),
        }));
    }
    let mut out = Vec::with_capacity(arr.nrows());
    for (i, row) in arr.rows().into_iter().enumerate() {
        let channel = row[0];
        if !(channel == 0.0 || channel == 1.0 || channel == 2.0) {
            return Err(err(CoreError::BadChannel { index: i, channel }));
        }
        let kind = if row[1] == 0.0 {
            Harmonic::Sin
        } else if row[1] == 1.0 {
            Harmonic::Cos
        } else {
            return Err(err(CoreError::BadTermKind {
                index: i,
                value: row[1],
            }));
        };
        out.push(Term {
            channel: channel as usize,
            kind,
            amplitude: row[2],
            omega: row[3],
            phase: row[4],
        });
    }
    let d = Disturbance {
        bias: Vector3::from_column_slice(&bias),
        terms: out,
    };
    d.validate().map_err(BindError)?;
    Ok(d)
}

/// Reference samples from an `(n_stages, 9)` array `[eta_d, eta_d-dot, eta_d-ddot]`.
pub fn reference(arr: PyReadonlyArray2<'_, f64>) -> PyResult<Vec<RefSample>> {
    let a = arr.as_array();
    if a.ncols() != 9 {
        return Err(err(CoreError::WrongShape {
            name: "reference".into(),
            expected: "(n_stages, 9)".into(),
            got: a.shape().to_vec(),
        }));
    }
    let mut out = Vec::with_capacity(a.nrows());
    for (i, row) in a.rows().into_iter().enumerate() {
        if let Some(j) = row.iter().position(|v| !v.is_finite()) {
            return Err(err(CoreError::NonFiniteReference {
                stage: i as u64,
                column: j,
                value: row[j],
            }));
        }
        out.push(RefSample {
            eta: Vector3::new(row[0], row[1], row[2]),
            eta_dot: Vector3::new(row[3], row[4], row[5]),
            eta_ddot: Vector3::new(row[6], row[7], row[8]),
        });
    }
    Ok(out)
}

/// One `(m, 3)` array of a reference chunk, flat and row-major: the array's own memory when it is
/// C-contiguous (the usual case, no copy), a copy otherwise.
pub fn flat<'a>(
    a: &'a PyReadonlyArray2<'_, f64>,
    name: &str,
    rows: usize,
) -> PyResult<Cow<'a, [f64]>> {
    let v = a.as_array();
    if v.ncols() != 3 || v.nrows() != rows {
        return Err(err(CoreError::WrongShape {
            name: format!("reference.{name}"),
            expected: format!("({rows}, 3)"),
            got: v.shape().to_vec(),
        }));
    }
    Ok(match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(v.iter().copied().collect()),
    })
}
