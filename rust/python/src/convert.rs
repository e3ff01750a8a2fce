//! Conversions from Python values to core types. Everything from Python is checked here or in the
//! core; nothing is unwrapped.

use crate::error::{BindError, BindResult};
use nalgebra::{Matrix3, Vector3};
use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyInt};
use pyo3::types::{PyDict, PyDictMethods};
use std::borrow::Cow;
use usvcore_core::controller::dobsmc::LawForm;
use usvcore_core::controller::pid::{Derivative, IntegralFrame};
use usvcore_core::controller::{Adsc, ControllerSpec, DobSmc, OpenLoop, Pid};
use usvcore_core::disturbance::Disturbance;
use usvcore_core::error::at_least;
use usvcore_core::integrator::Integrator;
use usvcore_core::simulation::disturbance_from_table;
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

/// A settings dict being read: `what` names it in errors (`what.key`).
pub struct Dict<'a, 'py> {
    pub d: &'a Bound<'py, PyDict>,
    pub what: &'a str,
}

impl<'a, 'py> Dict<'a, 'py> {
    /// `d`, named `what` in errors.
    pub fn new(d: &'a Bound<'py, PyDict>, what: &'a str) -> Self {
        Self { d, what }
    }

    /// The value at `key` as `T`; a missing key or a wrong value is an error naming `what.key`.
    pub fn get<T: Item>(&self, key: &str) -> BindResult<T> {
        let at = Key {
            what: self.what,
            key,
        };
        T::convert(&self.item(key)?, &at)
    }

    /// The value at `key` as `T`, or `None` when the key is missing.
    pub fn get_opt<T: Item>(&self, key: &str) -> BindResult<Option<T>> {
        let at = Key {
            what: self.what,
            key,
        };
        match self.d.get_item(key)? {
            Some(obj) => Ok(Some(T::convert(&obj, &at)?)),
            None => Ok(None),
        }
    }

    /// The object at `key`, which must be there.
    pub fn item(&self, key: &str) -> BindResult<Bound<'py, PyAny>> {
        let missing = || CoreError::MissingKey {
            what: self.what.into(),
            key: key.into(),
        };
        Ok(self.d.get_item(key)?.ok_or_else(missing)?)
    }

    /// The sub-dict at `key`; missing or `None`: `None`.
    pub fn section(&self, key: &str) -> BindResult<Option<Bound<'py, PyDict>>> {
        match self.d.get_item(key)? {
            Some(v) if !v.is_none() => {
                Ok(Some(v.cast_into::<PyDict>().map_err(|_| {
                    err(CoreError::NotADict { key: key.into() })
                })?))
            }
            _ => Ok(None),
        }
    }
}

/// A core struct from a settings dict, each field from the key of its name, converted by the
/// field's [`Item`] type; a field may instead be given its value (`field: expr`):
/// `read!(d => Sampling { period, delay, noise_eta, noise_nu })`. A new field of such a struct
/// is its name added here.
macro_rules! read {
    ($dict:expr => $($ty:ident)::+ { $($field:ident $(: $value:expr)?),* $(,)? }) => {
        $($ty)::+ { $($field: read!(@field $dict, $field $(, $value)?)),* }
    };
    (@field $dict:expr, $field:ident) => {
        $dict.get(stringify!($field))?
    };
    (@field $dict:expr, $field:ident, $value:expr) => {
        $value
    };
}
pub(crate) use read;

/// Where a value of a settings dict is, for its errors: `what.key`.
pub struct Key<'a> {
    pub what: &'a str,
    pub key: &'a str,
}

impl Key<'_> {
    /// `what.key` (built only for an error).
    pub fn name(&self) -> String {
        format!("{}.{}", self.what, self.key)
    }
}

/// A value read from a settings dict; `at` names it in errors.
pub trait Item: Sized {
    fn convert(obj: &Bound<'_, PyAny>, at: &Key<'_>) -> BindResult<Self>;
}

impl Item for f64 {
    fn convert(obj: &Bound<'_, PyAny>, at: &Key<'_>) -> BindResult<Self> {
        obj.extract()
            .map_err(|_| type_err(&at.name(), "a float", obj))
    }
}

impl Item for String {
    fn convert(obj: &Bound<'_, PyAny>, at: &Key<'_>) -> BindResult<Self> {
        obj.extract()
            .map_err(|_| type_err(&at.name(), "a str", obj))
    }
}

/// Any number of floats (a table's column).
impl Item for Vec<f64> {
    fn convert(obj: &Bound<'_, PyAny>, at: &Key<'_>) -> BindResult<Self> {
        Ok(obj
            .extract()
            .map_err(|_| CoreError::NotFloats { name: at.name() })?)
    }
}

/// Exactly `N` floats.
impl<const N: usize> Item for [f64; N] {
    fn convert(obj: &Bound<'_, PyAny>, at: &Key<'_>) -> BindResult<Self> {
        let expected = || format!("a sequence of {N} floats");
        let v: Vec<f64> = obj
            .extract()
            .map_err(|_| type_err(&at.name(), &expected(), obj))?;
        let got = v.len();
        Ok(v.try_into().map_err(|_| CoreError::WrongLength {
            name: at.name(),
            expected: N,
            got,
        })?)
    }
}

impl Item for Vector3<f64> {
    fn convert(obj: &Bound<'_, PyAny>, at: &Key<'_>) -> BindResult<Self> {
        Ok(<[f64; 3]>::convert(obj, at)?.into())
    }
}

/// Nine floats, row by row.
impl Item for Matrix3<f64> {
    fn convert(obj: &Bound<'_, PyAny>, at: &Key<'_>) -> BindResult<Self> {
        Ok(Matrix3::from_row_slice(&<[f64; 9]>::convert(obj, at)?))
    }
}

/// One of the strings of `choices`, as its value; `expected` lists them for the error.
pub fn choice<T: Copy>(
    obj: &Bound<'_, PyAny>,
    at: &Key<'_>,
    expected: &'static str,
    choices: &[(&str, T)],
) -> BindResult<T> {
    let got = String::convert(obj, at)?;
    match choices.iter().find(|(text, _)| *text == got) {
        Some(&(_, value)) => Ok(value),
        None => Err(CoreError::BadChoice {
            name: at.name(),
            expected,
            got,
        }
        .into()),
    }
}

/// The readings the core names by a string (its `from_name` checks the name).
macro_rules! named_item {
    ($($ty:ty),*) => {$(
        impl Item for $ty {
            fn convert(obj: &Bound<'_, PyAny>, at: &Key<'_>) -> BindResult<Self> {
                Ok(<$ty>::from_name(&String::convert(obj, at)?)?)
            }
        }
    )*};
}
named_item!(IntegralFrame, Derivative, CoriolisForm, Integrator);

impl Item for LawForm {
    fn convert(obj: &Bound<'_, PyAny>, at: &Key<'_>) -> BindResult<Self> {
        let choices = [("exact", LawForm::Exact), ("printed", LawForm::Printed)];
        choice(obj, at, "'exact' or 'printed'", &choices)
    }
}

/// A vessel from a dict of the 24 parameters of [`PARAM_NAMES`] and, optionally,
/// `"coriolis_form"` (the reading of (5); `"printed"` when absent); unknown keys are refused.
pub fn vessel(d: &Bound<'_, PyDict>, what: &str) -> BindResult<Vessel> {
    let dict = Dict::new(d, what);
    let form: Option<CoriolisForm> = dict.get_opt("coriolis_form")?;
    let mut a = [0.0; 24];
    for (slot, name) in a.iter_mut().zip(PARAM_NAMES) {
        // A key missing or wrong: an unknown (say misspelt) key is named first.
        *slot = dict
            .get(name)
            .or_else(|e| known_names(d, what).and(Err(e)))?;
    }
    // All 24 names present: any further key is unknown.
    if d.len() != PARAM_NAMES.len() + usize::from(form.is_some()) {
        known_names(d, what)?;
    }
    let v = Vessel::new(VesselParams::from_array(&a), what)?;
    Ok(v.with_coriolis(form.unwrap_or_default()))
}

/// Refuse a key of a vessel dict that is not one of [`PARAM_NAMES`] or `"coriolis_form"`.
fn known_names(d: &Bound<'_, PyDict>, what: &str) -> BindResult<()> {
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
    Ok(())
}

/// A controller from `{"kind": ..., ...}`; `model` is the nominal vessel it is built on.
pub fn controller(d: &Bound<'_, PyDict>, model: Option<Vessel>) -> BindResult<ControllerSpec> {
    let c = Dict::new(d, "controller");
    let spec = match c.get::<String>("kind")?.as_str() {
        "dobsmc" => ControllerSpec::DobSmc(DobSmc::new(
            model.ok_or_else(|| err(CoreError::NoModel))?,
            c.get("k")?,
            c.get("epsilon")?,
            c.get("delta")?,
            c.get("h")?,
            c.get("d_hat0")?,
            c.get("form")?,
        )?),
        "pid" => {
            let mut pid = Pid::new(c.get("kp")?, c.get("kd")?, c.get("ki")?);
            // the readings of (42) beyond the printed one; absent: as printed
            pid.integral_frame = c.get_opt("integral_frame")?.unwrap_or_default();
            pid.derivative = c.get_opt("derivative")?.unwrap_or_default();
            pid.xi0 = c.get_opt("xi0")?.unwrap_or_default();
            pid.validate()?;
            ControllerSpec::Pid(pid)
        }
        "adsc" => ControllerSpec::Adsc(Adsc::new(
            c.get("a")?,
            c.get("b")?,
            c.get("k_v")?,
            c.get("k_c1")?,
            c.get("k_c2")?,
            c.get("d_w")?,
            c.get("tau")?,
            c.get("gamma")?,
        )?),
        "open_loop" => ControllerSpec::OpenLoop(OpenLoop::new(c.get("tau")?)?),
        other => {
            return Err(err(CoreError::UnknownKind {
                what: "controller",
                got: other.into(),
                expected: "'dobsmc', 'pid', 'adsc' or 'open_loop'",
            }))
        }
    };
    Ok(spec)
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
