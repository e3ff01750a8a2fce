//! The one schema of a run's settings. Each setting (a controller's gains, and in time every
//! stage's settings) is a Rust type that derives its (de)serialisation with serde and holds the
//! *only* checks of its values ([`Setting::check`]); its `Default` is the preset (the paper's
//! values, defined nowhere else).
//!
//! A front end hands a setting over as a [`Value`] (plain data: numbers, strings, lists and
//! string-keyed maps); [`read`] turns it into the setting, checked, and every error names where
//! it is (`controller.k[1]`) in a [`CoreError`]. [`write`] gives a setting back as a [`Value`]:
//! the normalised form the Python dataclasses hold and the scenario files store, so that a
//! setting read, written and read again is the same setting, bit for bit.
//!
//! The binding converts a Python mapping to a [`Value`] and back (`rust/python/src/schema.rs`)
//! and nothing more; the scenario files (TOML) are read by Python's `tomllib` into the same
//! plain data, so files, dataclasses and runs go through these checks alone.

mod de;
mod fields;
mod ser;
mod value_serde;

pub use crate::numfmt::py_float;
pub use de::SchemaError;
pub use fields::{spread3, Diag3, Gain3};

use crate::error::{CoreError, CoreResult};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Plain data, as a front end hands a setting over.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Python's `None`.
    Null,
    Bool(bool),
    /// Any integer of 64 bits, signed or not.
    Int(i128),
    Float(f64),
    Str(String),
    /// A list, a tuple or an array (of any dimension: nested lists).
    List(Vec<Value>),
    /// A map with string keys, in the front end's order.
    Map(Vec<(String, Value)>),
    /// A value of no type above (a complex number, an object): its repr, for the messages.
    Other(String),
    /// A number no float can hold (an integer or a long double beyond 1.8e308): its repr.
    Huge(String),
}

impl Value {
    /// The value as Python's `repr` prints it, cut to 80 characters (for messages).
    pub fn repr(&self) -> String {
        let text = self.full_repr();
        if text.chars().count() > 80 {
            format!("{}...", text.chars().take(77).collect::<String>())
        } else {
            text
        }
    }

    fn full_repr(&self) -> String {
        match self {
            Value::Null => "None".into(),
            Value::Bool(true) => "True".into(),
            Value::Bool(false) => "False".into(),
            Value::Int(i) => i.to_string(),
            Value::Float(x) => py_float(*x),
            Value::Str(s) => format!("'{s}'"),
            Value::List(items) => {
                let items: Vec<String> = items.iter().map(Value::full_repr).collect();
                format!("[{}]", items.join(", "))
            }
            Value::Map(pairs) => {
                let pairs: Vec<String> = pairs
                    .iter()
                    .map(|(k, v)| format!("'{k}': {}", v.full_repr()))
                    .collect();
                format!("{{{}}}", pairs.join(", "))
            }
            Value::Other(repr) | Value::Huge(repr) => repr.clone(),
        }
    }

    /// The value at `key` of a map (`None` for a missing key or a value that is not a map).
    pub fn get(&self, key: &str) -> Option<&Value> {
        match self {
            Value::Map(pairs) => pairs.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }
}

/// Names as a message lists choices: `'a', 'b' or 'c'`.
pub fn choices(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
    match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => quoted.join(""),
    }
}

/// A setting of the schema: its values' types from serde, its checks and messages here.
pub trait Setting: Serialize + DeserializeOwned {
    /// Check the values' domain (finite, positive, invertible, ...); `what` names the setting
    /// in the errors (`"controller"`).
    fn check(&self, what: &str) -> CoreResult<()>;
}

/// The setting `T` from `value`, checked; `what` names it in the errors. Keys `T` does not
/// have are refused, keys it has and `value` lacks take their defaults; `skip` are keys to pass
/// over (`"kind"`, read by the caller).
pub fn read<T: Setting>(value: &Value, what: &str, skip: &[&str]) -> CoreResult<T> {
    let setting: T = de::from_value(value, skip).map_err(|e| e.at(what))?;
    setting.check(what)?;
    Ok(setting)
}

/// `T` from the map `value` but the keys `skip`, unchecked beyond its type.
pub fn decode_skipping<T: DeserializeOwned>(
    value: &Value,
    what: &str,
    skip: &[&str],
) -> CoreResult<T> {
    de::from_value(value, skip).map_err(|e| e.at(what))
}

/// `T` from `value`, unchecked beyond its type; `what` names it in the errors.
pub fn decode<T: DeserializeOwned>(value: &Value, what: &str) -> CoreResult<T> {
    de::from_value(value, &[]).map_err(|e| e.at(what))
}

/// `setting` as plain data (a map of its fields).
pub fn write<T: Serialize>(setting: &T) -> Value {
    ser::to_value(setting)
}

/// `fields` (a map) with `"kind": kind` first.
pub fn with_kind(kind: &str, fields: Value) -> Value {
    let mut pairs = vec![("kind".to_string(), Value::Str(kind.into()))];
    if let Value::Map(rest) = fields {
        pairs.extend(rest);
    }
    Value::Map(pairs)
}

/// The `"kind"` of a map, named `what.kind` in errors.
pub fn kind<'a>(value: &'a Value, what: &str) -> CoreResult<&'a str> {
    match value {
        Value::Map(_) => match value.get("kind") {
            Some(Value::Str(k)) => Ok(k),
            Some(other) => Err(CoreError::WrongType {
                name: format!("{what}.kind"),
                expected: "a str".into(),
                got: other.repr(),
            }),
            None => Err(CoreError::MissingKey {
                what: what.into(),
                key: "kind".into(),
            }),
        },
        other => Err(CoreError::WrongType {
            name: what.into(),
            expected: "a dict".into(),
            got: other.repr(),
        }),
    }
}

#[cfg(test)]
mod tests;
