//! Settings that are one of two names (the strings of the Python layer and of scenario files):
//! their list of names, `from_name` (a [`crate::error::CoreError::BadChoice`] for any other
//! string) and `name`, written once for every such enum.

/// `NAMES`, `from_name` and `name` for a fieldless enum of two variants named by strings;
/// `$setting` names the setting in the error (`"integrator"`, `"controller.derivative"`).
macro_rules! named_choices {
    ($ty:ty, $setting:literal, $first:literal => $v1:ident, $second:literal => $v2:ident) => {
        impl $ty {
            /// The names the Python layer and scenario files use.
            pub const NAMES: &'static str = concat!("'", $first, "' or '", $second, "'");

            /// The value named `name`.
            pub fn from_name(name: &str) -> $crate::error::CoreResult<Self> {
                match name {
                    $first => Ok(Self::$v1),
                    $second => Ok(Self::$v2),
                    other => Err($crate::error::CoreError::BadChoice {
                        name: $setting.into(),
                        expected: Self::NAMES,
                        got: other.into(),
                    }),
                }
            }

            /// The value's name, as `from_name` takes it.
            pub fn name(self) -> &'static str {
                match self {
                    Self::$v1 => $first,
                    Self::$v2 => $second,
                }
            }
        }

        /// Written as its name.
        impl serde::Serialize for $ty {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.name())
            }
        }

        /// Read from its name; any other value (a string or not) is a value error naming the
        /// choices.
        impl<'de> serde::Deserialize<'de> for $ty {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                use serde::de::{Error, Unexpected};
                struct Choice;
                impl<'de> serde::de::Visitor<'de> for Choice {
                    type Value = $ty;
                    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                        f.write_str(<$ty>::NAMES)
                    }
                    fn visit_str<E: Error>(self, v: &str) -> Result<$ty, E> {
                        <$ty>::from_name(v).map_err(|_| E::invalid_value(Unexpected::Str(v), &self))
                    }
                    fn visit_bool<E: Error>(self, v: bool) -> Result<$ty, E> {
                        Err(E::invalid_value(Unexpected::Bool(v), &self))
                    }
                    fn visit_i64<E: Error>(self, v: i64) -> Result<$ty, E> {
                        Err(E::invalid_value(Unexpected::Signed(v), &self))
                    }
                    fn visit_u64<E: Error>(self, v: u64) -> Result<$ty, E> {
                        Err(E::invalid_value(Unexpected::Unsigned(v), &self))
                    }
                    fn visit_f64<E: Error>(self, v: f64) -> Result<$ty, E> {
                        Err(E::invalid_value(Unexpected::Float(v), &self))
                    }
                    fn visit_unit<E: Error>(self) -> Result<$ty, E> {
                        Err(E::invalid_value(Unexpected::Unit, &self))
                    }
                    fn visit_seq<A: serde::de::SeqAccess<'de>>(
                        self,
                        _: A,
                    ) -> Result<$ty, A::Error> {
                        Err(A::Error::invalid_value(Unexpected::Seq, &self))
                    }
                    fn visit_map<A: serde::de::MapAccess<'de>>(
                        self,
                        _: A,
                    ) -> Result<$ty, A::Error> {
                        Err(A::Error::invalid_value(Unexpected::Map, &self))
                    }
                }
                d.deserialize_any(Choice)
            }
        }
    };
}
pub(crate) use named_choices;
