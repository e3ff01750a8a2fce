//! Readers of settings tables: the vessel and (in [`crate::stage_settings`]) the
//! optional stages, from nested key-value tables such as the dicts the Python layer builds. A
//! front end implements [`Table`] (only the conversion of its values to `f64`, strings and
//! lists); every check and every message is here, so each reads the same in every front end.

use crate::error::CoreError;
use crate::vessel::{CoriolisForm, Vessel, VesselParams, PARAM_NAMES};

/// What a [`Table`] found at a key: `None` when the key is missing, `Some(Err(got))` for a value
/// of another type (`got`: its short repr, for the message), or the value.
pub type Found<T> = Option<Result<T, String>>;

/// A table of settings: string keys to floats, strings, lists of floats, integers or tables.
pub trait Table: Sized {
    /// An error of the table itself (say a Python exception raised by a lookup); core errors
    /// convert into it.
    type Error: From<CoreError>;

    /// The value at `key` as a float.
    fn float(&self, key: &str) -> Result<Found<f64>, Self::Error>;
    /// The value at `key` as a string.
    fn text(&self, key: &str) -> Result<Found<String>, Self::Error>;
    /// The value at `key` as a sequence of floats, of any length.
    fn floats(&self, key: &str) -> Result<Found<Vec<f64>>, Self::Error>;
    /// The value at `key` as an integer (`i128`, so that any `i64` or `u64` fits).
    fn integer(&self, key: &str) -> Result<Found<i128>, Self::Error>;
    /// The table at `key`; a null value counts as missing (`Some(Err(_))`: not a table).
    fn section(&self, key: &str) -> Result<Found<Self>, Self::Error>;
    /// The keys, each a string or the repr of a key that is not one.
    fn keys(&self) -> Result<Vec<Result<String, String>>, Self::Error>;
    /// The whole table as plain data, for the settings read through [`crate::schema`].
    fn value(&self) -> Result<crate::schema::Value, Self::Error>;
    /// The number of keys.
    fn len(&self) -> usize;
    /// Whether there is no key.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A table being read: `what` names it in errors (`what.key`).
pub struct Section<'a, T> {
    pub table: &'a T,
    pub what: &'a str,
}

impl<'a, T: Table> Section<'a, T> {
    /// `table`, named `what` in errors.
    pub fn new(table: &'a T, what: &'a str) -> Self {
        Self { table, what }
    }

    /// The value at `key` as `I`; a missing key or a wrong value is an error naming `what.key`.
    pub fn get<I: Item>(&self, key: &str) -> Result<I, T::Error> {
        self.get_opt(key)?.ok_or_else(|| self.missing(key).into())
    }

    /// The value at `key` as `I`, or `None` when the key is missing.
    pub fn get_opt<I: Item>(&self, key: &str) -> Result<Option<I>, T::Error> {
        I::read(
            self.table,
            &Key {
                what: self.what,
                key,
            },
        )
    }

    /// The error of a key that is not there.
    pub fn missing(&self, key: &str) -> CoreError {
        CoreError::MissingKey {
            what: self.what.into(),
            key: key.into(),
        }
    }

    /// The sub-table at `key`; missing or null: `None`.
    pub fn section(&self, key: &str) -> Result<Option<T>, T::Error> {
        match self.table.section(key)? {
            Some(Ok(t)) => Ok(Some(t)),
            Some(Err(_)) => Err(CoreError::NotADict { key: key.into() }.into()),
            None => Ok(None),
        }
    }
}

/// Where a value of a settings table is, for its errors: `what.key`.
pub struct Key<'a> {
    pub what: &'a str,
    pub key: &'a str,
}

impl Key<'_> {
    /// `what.key` (built only for an error).
    pub fn name(&self) -> String {
        format!("{}.{}", self.what, self.key)
    }

    /// The error of a value that is not `expected`.
    fn wrong_type(&self, expected: &str, got: String) -> CoreError {
        CoreError::WrongType {
            name: self.name(),
            expected: expected.into(),
            got,
        }
    }
}

/// A value read from a settings table; `None` when the key at `at` is missing.
pub trait Item: Sized {
    fn read<T: Table>(table: &T, at: &Key<'_>) -> Result<Option<Self>, T::Error>;
}

/// A found value or, for one of another type, the error `wrong` makes of its repr.
fn checked<T, E: From<CoreError>>(
    found: Found<T>,
    wrong: impl FnOnce(String) -> CoreError,
) -> Result<Option<T>, E> {
    found
        .map(|r| r.map_err(|got| wrong(got).into()))
        .transpose()
}

impl Item for f64 {
    fn read<T: Table>(table: &T, at: &Key<'_>) -> Result<Option<Self>, T::Error> {
        checked(table.float(at.key)?, |got| at.wrong_type("a float", got))
    }
}

impl Item for String {
    fn read<T: Table>(table: &T, at: &Key<'_>) -> Result<Option<Self>, T::Error> {
        checked(table.text(at.key)?, |got| at.wrong_type("a str", got))
    }
}

/// The readings the core names by a string (its `from_name` checks the name).
macro_rules! named_item {
    ($($ty:ty),*) => {$(
        impl Item for $ty {
            fn read<T: Table>(table: &T, at: &Key<'_>) -> Result<Option<Self>, T::Error> {
                match String::read(table, at)? {
                    Some(name) => Ok(Some(<$ty>::from_name(&name)?)),
                    None => Ok(None),
                }
            }
        }
    )*};
}
named_item!(CoriolisForm);

/// A vessel from a table of the 24 parameters of [`PARAM_NAMES`] and, optionally,
/// `"coriolis_form"` (the reading of (5); `"printed"` when absent); unknown keys are refused.
pub fn vessel<T: Table>(table: &T, what: &str) -> Result<Vessel, T::Error> {
    let s = Section::new(table, what);
    let form: Option<CoriolisForm> = s.get_opt("coriolis_form")?;
    let mut a = [0.0; 24];
    for (slot, name) in a.iter_mut().zip(PARAM_NAMES) {
        // A key missing or wrong: an unknown (say misspelt) key is named first.
        *slot = s
            .get(name)
            .or_else(|e| known_names(table, what).and(Err(e)))?;
    }
    // All 24 names present: any further key is unknown.
    if table.len() != PARAM_NAMES.len() + usize::from(form.is_some()) {
        known_names(table, what)?;
    }
    let v = Vessel::new(VesselParams::from_array(&a), what)?;
    Ok(v.with_coriolis(form.unwrap_or_default()))
}

/// Refuse a key of a vessel table that is not one of [`PARAM_NAMES`] or `"coriolis_form"`.
fn known_names<T: Table>(table: &T, what: &str) -> Result<(), T::Error> {
    for key in table.keys()? {
        let k = key.map_err(|got| CoreError::WrongType {
            name: format!("{what} parameter name"),
            expected: "a str".into(),
            got,
        })?;
        if k != "coriolis_form" && !PARAM_NAMES.contains(&k.as_str()) {
            return Err(CoreError::UnknownParameter {
                what: what.into(),
                name: k,
                expected: PARAM_NAMES.join(", "),
            }
            .into());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    //! The readers against a plain-Rust table (no Python): the messages are the core's own.
    use super::*;
    use std::collections::BTreeMap;

    /// A value of [`Map`].
    #[derive(Clone)]
    enum V {
        F(f64),
        S(&'static str),
    }

    #[derive(Clone, Default)]
    struct Map(BTreeMap<String, V>);

    /// The repr of a value of another type.
    fn repr(v: &V) -> String {
        match v {
            V::F(x) => format!("{x}"),
            V::S(s) => format!("'{s}'"),
        }
    }

    impl Map {
        fn found<T>(&self, key: &str, want: impl Fn(&V) -> Option<T>) -> Found<T> {
            self.0.get(key).map(|v| want(v).ok_or_else(|| repr(v)))
        }
    }

    impl Table for Map {
        type Error = CoreError;
        fn float(&self, key: &str) -> Result<Found<f64>, CoreError> {
            Ok(self.found(key, |v| match v {
                V::F(x) => Some(*x),
                _ => None,
            }))
        }
        fn text(&self, key: &str) -> Result<Found<String>, CoreError> {
            Ok(self.found(key, |v| match v {
                V::S(s) => Some(s.to_string()),
                _ => None,
            }))
        }
        fn floats(&self, key: &str) -> Result<Found<Vec<f64>>, CoreError> {
            Ok(self.found(key, |_| None))
        }
        fn integer(&self, _: &str) -> Result<Found<i128>, CoreError> {
            Ok(None)
        }
        fn section(&self, _: &str) -> Result<Found<Self>, CoreError> {
            Ok(None)
        }
        fn keys(&self) -> Result<Vec<Result<String, String>>, CoreError> {
            Ok(self.0.keys().cloned().map(Ok).collect())
        }
        fn value(&self) -> Result<crate::schema::Value, CoreError> {
            Err(CoreError::Internal {
                what: "the test table has no plain-data form".into(),
            })
        }
        fn len(&self) -> usize {
            self.0.len()
        }
    }

    fn cybership2() -> Map {
        let a = crate::vessel::VesselParams::cybership2().to_array();
        let pairs = PARAM_NAMES
            .iter()
            .zip(a)
            .map(|(k, x)| (k.to_string(), V::F(x)));
        Map(pairs.collect())
    }

    #[test]
    fn a_full_table_reads_as_the_vessel_it_lists() {
        let v = vessel(&cybership2(), "vessel").unwrap();
        let expected = Vessel::new(crate::vessel::VesselParams::cybership2(), "vessel").unwrap();
        assert_eq!(v, expected);
    }

    #[test]
    fn a_misspelt_key_is_named_before_the_key_it_stands_for() {
        let mut t = cybership2();
        let m = t.0.remove("m").unwrap();
        t.0.insert("mass".into(), m);
        let e = vessel(&t, "vessel").unwrap_err().to_string();
        assert!(
            e.starts_with("vessel: unknown parameter 'mass'; expected m, iz"),
            "{e}"
        );
        t.0.remove("mass");
        assert_eq!(
            vessel(&t, "vessel").unwrap_err(),
            CoreError::MissingKey {
                what: "vessel".into(),
                key: "m".into()
            }
        );
    }

    #[test]
    fn a_wrong_value_is_named_with_its_table_and_key() {
        let mut t = cybership2();
        t.0.insert("iz".into(), V::S("big"));
        let e = vessel(&t, "controller model").unwrap_err();
        assert_eq!(
            e,
            CoreError::WrongType {
                name: "controller model.iz".into(),
                expected: "a float".into(),
                got: "'big'".into()
            }
        );
    }
}
