//! Value types of the schema's fields that several settings share: a diagonal given as a scalar
//! or 3 values ([`Diag3`]), a 3x3 gain given as a scalar, a diagonal or a matrix ([`Gain3`]).
//! Each refuses a non-finite entry, named by its index (`controller.k[1]`).

use nalgebra::{Matrix3, Vector3};
use serde::de::{self, Deserializer, SeqAccess, Unexpected, Visitor};
use serde::{Deserialize, Serialize, Serializer};
use std::fmt;

/// A finite float (an entry of [`Diag3`] or [`Gain3`]).
struct Finite(f64);

impl<'de> Deserialize<'de> for Finite {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let x = f64::deserialize(d)?;
        finite::<D::Error>(x).map(Finite)
    }
}

fn finite<E: de::Error>(x: f64) -> Result<f64, E> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(E::invalid_value(Unexpected::Float(x), &"a finite number"))
    }
}

/// Three finite values, given as a scalar (the same three times) or as 3 values: the diagonal
/// of a gain (`K`, `eps`, `Kp`, ...) or a 3-vector (`d-hat(0)`, `tau`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diag3(pub Vector3<f64>);

impl Diag3 {
    /// `x` three times.
    pub fn repeat(x: f64) -> Self {
        Self(Vector3::repeat(x))
    }
}

impl From<[f64; 3]> for Diag3 {
    fn from(a: [f64; 3]) -> Self {
        Self(a.into())
    }
}

impl Serialize for Diag3 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        <[f64; 3]>::from(self.0).serialize(s)
    }
}

/// Reads a scalar or exactly `N` finite values.
struct Floats<const N: usize>(&'static str);

impl<'de, const N: usize> Visitor<'de> for Floats<N> {
    type Value = Vec<f64>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0)
    }

    fn visit_f64<E: de::Error>(self, x: f64) -> Result<Vec<f64>, E> {
        Ok(vec![finite(x)?])
    }

    fn visit_i64<E: de::Error>(self, x: i64) -> Result<Vec<f64>, E> {
        Ok(vec![x as f64])
    }

    fn visit_u64<E: de::Error>(self, x: u64) -> Result<Vec<f64>, E> {
        Ok(vec![x as f64])
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<f64>, A::Error> {
        let mut out = Vec::with_capacity(N);
        while let Some(Finite(x)) = seq.next_element()? {
            out.push(x);
        }
        if out.len() == N {
            Ok(out)
        } else {
            Err(de::Error::invalid_length(out.len(), &self))
        }
    }
}

impl<'de> Deserialize<'de> for Diag3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = d.deserialize_any(Floats::<3>("a scalar or 3 values"))?;
        Ok(Self(match v[..] {
            [x] => Vector3::repeat(x),
            _ => Vector3::from_column_slice(&v),
        }))
    }
}

/// A 3x3 gain, given as a scalar `h` (`h I`), 3 values (a diagonal), 9 values (row by row) or
/// 3 rows of 3; written as 3 rows of 3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gain3(pub Matrix3<f64>);

impl Serialize for Gain3 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let m = &self.0;
        let rows: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
        rows.serialize(s)
    }
}

/// One entry of a [`Gain3`] list: a number, or a row of 3 numbers.
enum Entry {
    Number(f64),
    Row([f64; 3]),
}

impl<'de> Deserialize<'de> for Entry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Entry;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or a row of 3 numbers")
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<Entry, E> {
                Ok(Entry::Number(finite(x)?))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<Entry, E> {
                Ok(Entry::Number(x as f64))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<Entry, E> {
                Ok(Entry::Number(x as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Entry, A::Error> {
                let v = Floats::<3>("a row of 3 values").visit_seq(seq)?;
                Ok(Entry::Row([v[0], v[1], v[2]]))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for Gain3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        const EXPECTED: &str = "a scalar, 3 values, 9 values or a 3x3 matrix";
        impl<'de> Visitor<'de> for V {
            type Value = Gain3;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<Gain3, E> {
                Ok(Gain3(Matrix3::identity() * finite(x)?))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<Gain3, E> {
                self.visit_f64(x as f64)
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<Gain3, E> {
                self.visit_f64(x as f64)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Gain3, A::Error> {
                let mut numbers = Vec::new();
                let mut rows = Vec::new();
                while let Some(entry) = seq.next_element::<Entry>()? {
                    match entry {
                        Entry::Number(x) => numbers.push(x),
                        Entry::Row(r) => rows.push(r),
                    }
                }
                let m = match (numbers.len(), rows.len()) {
                    (3, 0) => Matrix3::from_diagonal(&Vector3::from_column_slice(&numbers)),
                    (9, 0) => Matrix3::from_row_slice(&numbers),
                    (0, 3) => Matrix3::from_fn(|i, j| rows[i][j]),
                    (n, r) => return Err(de::Error::invalid_length(n + r, &EXPECTED)),
                };
                Ok(Gain3(m))
            }
        }
        d.deserialize_any(V)
    }
}

/// serde `with` module for a `Vector3<f64>` field given as a scalar or 3 floats of any value
/// (infinite limits, say; the setting's check says which values it takes).
pub mod spread3 {
    use super::*;

    /// Reads a scalar or exactly 3 floats.
    struct Spread;

    impl<'de> Visitor<'de> for Spread {
        type Value = Vector3<f64>;

        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a scalar or 3 values")
        }

        fn visit_f64<E: de::Error>(self, x: f64) -> Result<Vector3<f64>, E> {
            Ok(Vector3::repeat(x))
        }

        fn visit_i64<E: de::Error>(self, x: i64) -> Result<Vector3<f64>, E> {
            Ok(Vector3::repeat(x as f64))
        }

        fn visit_u64<E: de::Error>(self, x: u64) -> Result<Vector3<f64>, E> {
            Ok(Vector3::repeat(x as f64))
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vector3<f64>, A::Error> {
            let mut out = Vec::with_capacity(3);
            while let Some(x) = seq.next_element::<f64>()? {
                out.push(x);
            }
            if out.len() == 3 {
                Ok(Vector3::from_column_slice(&out))
            } else {
                Err(de::Error::invalid_length(out.len(), &self))
            }
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vector3<f64>, D::Error> {
        d.deserialize_any(Spread)
    }

    pub fn serialize<S: Serializer>(v: &Vector3<f64>, s: S) -> Result<S::Ok, S::Error> {
        <[f64; 3]>::from(*v).serialize(s)
    }
}
