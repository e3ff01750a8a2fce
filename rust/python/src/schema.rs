//! Python values to the core's settings schema (`usvcore_core::schema::Value`) and back. Only
//! conversion lives here: the checks and the messages are the core's.

use crate::error::BindResult;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use usvcore_core::disturbance::DisturbanceSettings;
use usvcore_core::environment::settings::{
    CoefficientSettings, CurrentSettings, HullSettings, WavesSettings, WindSettings,
};
use usvcore_core::sampling::Sampling;
use usvcore_core::schema::{self, Value};
use usvcore_core::simulation::run_settings::RunSettings;
use usvcore_core::{actuator, controller, guidance, vessel};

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

/// `obj` as plain data: numbers, strings, lists (a tuple or a numpy array too, through
/// `tolist`), string-keyed dicts, None; anything else is kept as its repr, which the core
/// refuses with a message naming the setting.
pub fn value_of(obj: &Bound<'_, PyAny>) -> PyResult<Value> {
    value_at(obj, 0)
}

/// Lists and dicts nested deeper than this are no setting's shape (a run's deepest, a
/// path-following controller's waypoints, is 5 deep): refused without going further, so that
/// a deeply nested value cannot exhaust the stack.
const MAX_DEPTH: usize = 16;

fn value_at(obj: &Bound<'_, PyAny>, depth: usize) -> PyResult<Value> {
    if depth > MAX_DEPTH {
        return Ok(Value::Other(format!(
            "a value nested more than {MAX_DEPTH} deep"
        )));
    }
    // The common cases first: a float (numpy's float64 is one), a str, a list.
    if let Ok(x) = obj.cast::<PyFloat>() {
        return Ok(Value::Float(x.value()));
    }
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        return Ok(match obj.extract::<i128>() {
            Ok(i) => Value::Int(i),
            Err(_) => match obj.extract::<f64>() {
                Ok(x) => Value::Float(x),
                Err(_) => Value::Huge(describe(obj)),
            },
        });
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::Str(s.to_str()?.to_owned()));
    }
    if let Ok(list) = obj.cast::<PyList>() {
        return list
            .iter()
            .map(|v| value_at(&v, depth + 1))
            .collect::<PyResult<_>>()
            .map(Value::List);
    }
    if let Ok(tuple) = obj.cast::<PyTuple>() {
        return tuple
            .iter()
            .map(|v| value_at(&v, depth + 1))
            .collect::<PyResult<_>>()
            .map(Value::List);
    }
    if let Ok(dict) = obj.cast::<PyDict>() {
        let mut pairs = Vec::with_capacity(dict.len());
        for (k, v) in dict.iter() {
            let key = match k.cast::<PyString>() {
                Ok(s) => s.to_str()?.to_owned(),
                Err(_) => return Ok(Value::Other(describe(obj))),
            };
            pairs.push((key, value_at(&v, depth + 1)?));
        }
        return Ok(Value::Map(pairs));
    }
    // numpy arrays and scalars: their plain values (a complex or object entry stays itself and
    // is refused by the core).
    if is_numpy(obj) {
        if let Ok(plain) = obj.call_method0("tolist") {
            if !is_numpy(&plain) {
                return value_at(&plain, depth);
            }
        }
        // A numpy scalar that stays one (a long double): its float, unless it is beyond one.
        if let Ok(x) = obj
            .call_method0("__float__")
            .and_then(|f| f.extract::<f64>())
        {
            let beyond = x.is_infinite() && obj.call_method0("__abs__")?.lt(f64::INFINITY)?;
            return Ok(if beyond {
                Value::Huge(describe(obj))
            } else {
                Value::Float(x)
            });
        }
    }
    Ok(Value::Other(describe(obj)))
}

fn is_numpy(obj: &Bound<'_, PyAny>) -> bool {
    obj.get_type()
        .module()
        .map(|m| m.to_str().is_ok_and(|m| m == "numpy"))
        .unwrap_or(false)
}

/// `value` as Python data: floats, ints, strs, bools, None, lists and dicts.
pub fn to_py<'py>(py: Python<'py>, value: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Int(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(x) => PyFloat::new(py, *x).into_any(),
        Value::Str(s) => PyString::new(py, s).into_any(),
        Value::List(items) => {
            let items = items
                .iter()
                .map(|v| to_py(py, v))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Map(pairs) => {
            let d = PyDict::new(py);
            for (k, v) in pairs {
                d.set_item(k, to_py(py, v)?)?;
            }
            d.into_any()
        }
        Value::Other(repr) | Value::Huge(repr) => PyString::new(py, repr).into_any(),
    })
}

/// The setting `what` (`"vessel"`, `"disturbance"`, `"controller"`, `"actuator"`, `"sampling"`, `"current"`, `"wind"`,
/// `"wind.coefficients"`, `"waves"`, `"waves.hull"`, `"run"`: the run's own scalars, named
/// without a prefix; a path follower's `"path"`, `"guidance"`, `"heading_filter"` and `"law"`)
/// checked by the core and
/// written back whole (every field, the defaults filled in; a controller's or an actuator's
/// `kind` first, a scalar gain spread to 3 values, H as 3 rows).
#[pyfunction]
pub fn check_setting<'py>(
    py: Python<'py>,
    what: &str,
    settings: &Bound<'py, PyAny>,
) -> BindResult<Bound<'py, PyAny>> {
    let value = value_of(settings)?;
    let checked = match what {
        "controller" => controller::normalise(&value)?,
        "actuator" => actuator::normalise(&value)?,
        "vessel" => vessel::normalise(&value, what)?,
        "disturbance" => schema::write(&schema::read::<DisturbanceSettings>(&value, what, &[])?),
        "sampling" => schema::write(&schema::read::<Sampling>(&value, what, &[])?),
        "current" => schema::write(&schema::read::<CurrentSettings>(&value, what, &[])?),
        "wind" => schema::write(&schema::read::<WindSettings>(&value, what, &[])?),
        "wind.coefficients" => {
            schema::write(&schema::read::<CoefficientSettings>(&value, what, &[])?)
        }
        "waves" => schema::write(&schema::read::<WavesSettings>(&value, what, &[])?.with_band()?),
        "waves.hull" => schema::write(&schema::read::<HullSettings>(&value, what, &[])?),
        "run" => schema::write(&schema::read::<RunSettings>(&value, "", &[])?),
        "path" => schema::write(&schema::read::<guidance::PathSettings>(&value, what, &[])?),
        "guidance" => schema::write(&schema::read::<guidance::LawSettings>(&value, what, &[])?),
        "heading_filter" => schema::write(&schema::read::<guidance::HeadingFilterSettings>(
            &value,
            what,
            &[],
        )?),
        "law" => controller::path_following::normalise_law(&value, what)?,
        other => {
            return Err(crate::error::internal_err(&format!("no setting {other:?}")));
        }
    };
    Ok(to_py(py, &checked)?)
}

/// The default settings of the controller `kind` (the paper's), written whole.
#[pyfunction]
pub fn controller_defaults<'py>(py: Python<'py>, kind: &str) -> BindResult<Bound<'py, PyAny>> {
    Ok(to_py(py, &controller::defaults(kind)?)?)
}
