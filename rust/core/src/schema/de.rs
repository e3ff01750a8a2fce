//! serde's `Deserializer` over a [`Value`], with the path of every error (`k[1]`) and faults
//! typed by kind, so that [`SchemaError::at`] gives the core's error with the setting's name.

use super::Value;
use crate::error::CoreError;
use serde::de::{self, DeserializeSeed, IntoDeserializer, MapAccess, SeqAccess, Visitor};
use std::fmt::{self, Display};

/// Where in a setting a fault is, outermost first once complete.
#[derive(Debug, Clone, PartialEq)]
enum Segment {
    Key(String),
    Index(usize),
}

/// What is wrong with a value.
#[derive(Debug, Clone, PartialEq)]
enum Fault {
    /// A value of the wrong type (a `TypeError` in Python).
    Type {
        expected: String,
        got: String,
    },
    /// A value of the right type outside its domain, or of the wrong length.
    Value {
        expected: String,
        got: String,
    },
    UnknownField {
        field: String,
        expected: String,
    },
    UnknownVariant {
        got: String,
        expected: String,
    },
    Missing {
        field: String,
    },
    Custom(String),
}

/// A fault of a value read by serde, with its path (innermost segment pushed first).
#[derive(Debug, Clone, PartialEq)]
pub struct SchemaError {
    path: Vec<Segment>,
    fault: Fault,
}

impl SchemaError {
    fn new(fault: Fault) -> Self {
        Self {
            path: Vec::new(),
            fault,
        }
    }

    fn within(mut self, segment: Segment) -> Self {
        self.path.push(segment);
        self
    }

    /// The core's error, the setting named `what` (`"controller"`): `controller.k[1]`.
    pub fn at(self, what: &str) -> CoreError {
        let mut name = what.to_string();
        for segment in self.path.iter().rev() {
            match segment {
                Segment::Key(k) => {
                    if !name.is_empty() {
                        name.push('.');
                    }
                    name.push_str(k);
                }
                Segment::Index(i) => name.push_str(&format!("[{i}]")),
            }
        }
        match self.fault {
            Fault::Type { expected, got } => CoreError::WrongType {
                name,
                expected,
                got,
            },
            Fault::Value { expected, got } => CoreError::BadSetting {
                name,
                expected,
                got,
            },
            Fault::UnknownField { field, expected } => CoreError::UnknownParameter {
                what: name,
                name: field,
                expected,
            },
            Fault::UnknownVariant { got, expected } => CoreError::UnknownChoice {
                name,
                got,
                expected,
            },
            Fault::Missing { field } => CoreError::MissingKey {
                what: name,
                key: field,
            },
            Fault::Custom(detail) => CoreError::Setting { name, detail },
        }
    }
}

impl Display for SchemaError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.clone().at("setting"))
    }
}

impl std::error::Error for SchemaError {}

/// An unexpected value as Python prints it (the deserializer hands over whole values as
/// `Unexpected::Other(repr)`).
fn unexpected(u: de::Unexpected<'_>) -> String {
    use de::Unexpected as U;
    match u {
        U::Bool(true) => "True".into(),
        U::Bool(false) => "False".into(),
        U::Unsigned(i) => i.to_string(),
        U::Signed(i) => i.to_string(),
        U::Float(x) => super::py_float(x),
        U::Char(c) => format!("'{c}'"),
        U::Str(s) => format!("'{s}'"),
        U::Unit | U::Option => "None".into(),
        U::Seq => "a list".into(),
        U::Map => "a dict".into(),
        U::Other(s) => s.into(),
        other => other.to_string(),
    }
}

impl de::Error for SchemaError {
    fn custom<T: Display>(msg: T) -> Self {
        Self::new(Fault::Custom(msg.to_string()))
    }

    fn invalid_type(unexp: de::Unexpected<'_>, exp: &dyn de::Expected) -> Self {
        Self::new(Fault::Type {
            expected: exp.to_string(),
            got: unexpected(unexp),
        })
    }

    fn invalid_value(unexp: de::Unexpected<'_>, exp: &dyn de::Expected) -> Self {
        Self::new(Fault::Value {
            expected: exp.to_string(),
            got: unexpected(unexp),
        })
    }

    fn invalid_length(len: usize, exp: &dyn de::Expected) -> Self {
        Self::new(Fault::Value {
            expected: exp.to_string(),
            got: format!("{len} values"),
        })
    }

    fn unknown_variant(variant: &str, expected: &'static [&'static str]) -> Self {
        Self::new(Fault::UnknownVariant {
            got: format!("'{variant}'"),
            expected: super::choices(expected),
        })
    }

    fn unknown_field(field: &str, expected: &'static [&'static str]) -> Self {
        Self::new(Fault::UnknownField {
            field: field.into(),
            expected: expected.join(", "),
        })
    }

    fn missing_field(field: &'static str) -> Self {
        Self::new(Fault::Missing {
            field: field.into(),
        })
    }
}

/// `T` from `value`, passing over the key `skip` of a map.
pub(super) fn from_value<'de, T: de::Deserialize<'de>>(
    value: &'de Value,
    skip: &'de [&'de str],
) -> Result<T, SchemaError> {
    T::deserialize(De { value, skip })
}

struct De<'a> {
    value: &'a Value,
    skip: &'a [&'a str],
}

impl<'a> De<'a> {
    fn of(value: &'a Value) -> Self {
        Self { value, skip: &[] }
    }

    fn wrong(&self, expected: &str) -> SchemaError {
        SchemaError::new(Fault::Type {
            expected: expected.into(),
            got: self.value.repr(),
        })
    }

    fn float(&self) -> Result<f64, SchemaError> {
        match self.value {
            Value::Float(x) => Ok(*x),
            Value::Int(i) => Ok(*i as f64),
            Value::Huge(repr) => Err(huge(repr)),
            _ => Err(self.wrong("a float")),
        }
    }
}

/// A number beyond a float's range: refused (never taken as infinite, "no limit").
fn huge(repr: &str) -> SchemaError {
    SchemaError::new(Fault::Value {
        expected: "a number a float can hold (at most 1.8e308 in magnitude; inf for no limit)"
            .into(),
        got: repr.into(),
    })
}

macro_rules! integer {
    ($method:ident, $visit:ident, $ty:ty) => {
        fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
            match self.value {
                Value::Int(i) => match <$ty>::try_from(*i) {
                    Ok(v) => visitor.$visit(v),
                    Err(_) => Err(SchemaError::new(Fault::Value {
                        expected: concat!("an integer that fits ", stringify!($ty)).into(),
                        got: i.to_string(),
                    })),
                },
                _ => Err(self.wrong("an integer")),
            }
        }
    };
}

impl<'de> de::Deserializer<'de> for De<'de> {
    type Error = SchemaError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        match self.value {
            Value::Null => visitor.visit_unit(),
            Value::Bool(b) => visitor.visit_bool(*b),
            Value::Int(i) => match i64::try_from(*i) {
                Ok(v) => visitor.visit_i64(v),
                Err(_) => match u64::try_from(*i) {
                    Ok(v) => visitor.visit_u64(v),
                    Err(_) => visitor.visit_i128(*i),
                },
            },
            Value::Float(x) => visitor.visit_f64(*x),
            Value::Str(s) => visitor.visit_borrowed_str(s),
            Value::List(items) => visitor.visit_seq(Seq { items, next: 0 }),
            Value::Map(pairs) => visitor.visit_map(Map {
                pairs,
                next: 0,
                skip: self.skip,
                key: None,
            }),
            Value::Huge(repr) => Err(huge(repr)),
            Value::Other(repr) => Err(SchemaError::new(Fault::Type {
                expected: "a number, a str, a list or a dict".into(),
                got: repr.clone(),
            })),
        }
    }

    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        visitor.visit_f64(self.float()?)
    }

    fn deserialize_f32<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        self.deserialize_f64(visitor)
    }

    integer!(deserialize_u64, visit_u64, u64);
    integer!(deserialize_u32, visit_u32, u32);
    integer!(deserialize_u16, visit_u16, u16);
    integer!(deserialize_u8, visit_u8, u8);
    integer!(deserialize_i64, visit_i64, i64);
    integer!(deserialize_i32, visit_i32, i32);
    integer!(deserialize_i16, visit_i16, i16);
    integer!(deserialize_i8, visit_i8, i8);
    integer!(deserialize_u128, visit_u128, u128);
    integer!(deserialize_i128, visit_i128, i128);

    fn deserialize_bool<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        match self.value {
            Value::Bool(b) => visitor.visit_bool(*b),
            _ => Err(self.wrong("True or False")),
        }
    }

    fn deserialize_str<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        match self.value {
            Value::Str(s) => visitor.visit_borrowed_str(s),
            _ => Err(self.wrong("a str")),
        }
    }

    fn deserialize_string<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        self.deserialize_str(visitor)
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        match self.value {
            Value::Null => visitor.visit_none(),
            _ => visitor.visit_some(self),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, SchemaError> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        match self.value {
            Value::List(items) => visitor.visit_seq(Seq { items, next: 0 }),
            _ => Err(self.wrong("a list")),
        }
    }

    /// A fixed-length list (`[f64; N]`): exactly `len` items (serde's visitor would read the
    /// first `len` and leave the rest unread).
    fn deserialize_tuple<V: Visitor<'de>>(
        self,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, SchemaError> {
        if let Value::List(items) = self.value {
            if items.len() != len {
                return Err(SchemaError::new(Fault::Value {
                    expected: format!("{len} values"),
                    got: format!("{} values", items.len()),
                }));
            }
        }
        self.deserialize_seq(visitor)
    }

    fn deserialize_map<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        match self.value {
            Value::Map(pairs) => visitor.visit_map(Map {
                pairs,
                next: 0,
                skip: self.skip,
                key: None,
            }),
            _ => Err(self.wrong("a dict")),
        }
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, SchemaError> {
        self.deserialize_map(visitor)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, SchemaError> {
        match self.value {
            Value::Str(s) => visitor.visit_enum(s.as_str().into_deserializer()),
            _ => Err(self.wrong("a str")),
        }
    }

    serde::forward_to_deserialize_any! {
        char bytes byte_buf unit unit_struct tuple_struct identifier ignored_any
    }
}

struct Seq<'a> {
    items: &'a [Value],
    next: usize,
}

impl<'de> SeqAccess<'de> for Seq<'de> {
    type Error = SchemaError;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, SchemaError> {
        let Some(item) = self.items.get(self.next) else {
            return Ok(None);
        };
        let index = self.next;
        self.next += 1;
        seed.deserialize(De::of(item))
            .map(Some)
            .map_err(|e| e.within(Segment::Index(index)))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.items.len() - self.next)
    }
}

struct Map<'a> {
    pairs: &'a [(String, Value)],
    next: usize,
    skip: &'a [&'a str],
    key: Option<&'a str>,
}

impl<'de> MapAccess<'de> for Map<'de> {
    type Error = SchemaError;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, SchemaError> {
        while let Some((key, _)) = self.pairs.get(self.next) {
            if self.skip.contains(&key.as_str()) {
                self.next += 1;
                continue;
            }
            self.key = Some(key);
            return seed.deserialize(key.as_str().into_deserializer()).map(Some);
        }
        Ok(None)
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(
        &mut self,
        seed: V,
    ) -> Result<V::Value, SchemaError> {
        let (key, value) = &self.pairs[self.next];
        self.next += 1;
        seed.deserialize(De::of(value))
            .map_err(|e| e.within(Segment::Key(key.clone())))
    }
}
