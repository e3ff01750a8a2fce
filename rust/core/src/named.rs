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
    };
}
pub(crate) use named_choices;
