//! serde's `Serializer` into a [`Value`]: a setting as plain data, for the front ends.

use super::Value;
use serde::ser::{self, Serialize};
use std::fmt::{self, Display};

/// Only types the schema does not use (bytes, maps with non-string keys) fail.
#[derive(Debug)]
pub struct WriteError(String);

impl Display for WriteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for WriteError {}

impl ser::Error for WriteError {
    fn custom<T: Display>(msg: T) -> Self {
        Self(msg.to_string())
    }
}

/// `value` as plain data. The schema's settings are numbers, strings, lists and structs, all of
/// which serialise; anything else is a bug of the schema, reported as a string value.
pub(super) fn to_value<T: Serialize + ?Sized>(value: &T) -> Value {
    value
        .serialize(ToValue)
        .unwrap_or_else(|e| Value::Other(format!("<not serialisable: {e}>")))
}

struct ToValue;

type Done = Result<Value, WriteError>;

/// A list or a struct being written.
pub struct Items(Vec<Value>);
pub struct Fields(Vec<(String, Value)>);

impl ser::Serializer for ToValue {
    type Ok = Value;
    type Error = WriteError;
    type SerializeSeq = Items;
    type SerializeTuple = Items;
    type SerializeTupleStruct = Items;
    type SerializeTupleVariant = Items;
    type SerializeMap = Fields;
    type SerializeStruct = Fields;
    type SerializeStructVariant = Fields;

    fn serialize_bool(self, v: bool) -> Done {
        Ok(Value::Bool(v))
    }
    fn serialize_i8(self, v: i8) -> Done {
        Ok(Value::Int(v.into()))
    }
    fn serialize_i16(self, v: i16) -> Done {
        Ok(Value::Int(v.into()))
    }
    fn serialize_i32(self, v: i32) -> Done {
        Ok(Value::Int(v.into()))
    }
    fn serialize_i64(self, v: i64) -> Done {
        Ok(Value::Int(v.into()))
    }
    fn serialize_u8(self, v: u8) -> Done {
        Ok(Value::Int(v.into()))
    }
    fn serialize_u16(self, v: u16) -> Done {
        Ok(Value::Int(v.into()))
    }
    fn serialize_u32(self, v: u32) -> Done {
        Ok(Value::Int(v.into()))
    }
    fn serialize_u64(self, v: u64) -> Done {
        Ok(Value::Int(v.into()))
    }
    fn serialize_i128(self, v: i128) -> Done {
        Ok(Value::Int(v))
    }
    fn serialize_u128(self, v: u128) -> Done {
        Ok(i128::try_from(v).map_or_else(|_| Value::Huge(v.to_string()), Value::Int))
    }
    fn serialize_f32(self, v: f32) -> Done {
        Ok(Value::Float(v.into()))
    }
    fn serialize_f64(self, v: f64) -> Done {
        Ok(Value::Float(v))
    }
    fn serialize_char(self, v: char) -> Done {
        Ok(Value::Str(v.to_string()))
    }
    fn serialize_str(self, v: &str) -> Done {
        Ok(Value::Str(v.into()))
    }
    fn serialize_bytes(self, _: &[u8]) -> Done {
        Err(ser::Error::custom("bytes"))
    }
    fn serialize_none(self) -> Done {
        Ok(Value::Null)
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Done {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Done {
        Ok(Value::Null)
    }
    fn serialize_unit_struct(self, _: &'static str) -> Done {
        Ok(Value::Null)
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, variant: &'static str) -> Done {
        Ok(Value::Str(variant.into()))
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, value: &T) -> Done {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        value: &T,
    ) -> Done {
        Ok(Value::Map(vec![(variant.into(), to_value(value))]))
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<Items, WriteError> {
        Ok(Items(Vec::with_capacity(len.unwrap_or(0))))
    }
    fn serialize_tuple(self, len: usize) -> Result<Items, WriteError> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_struct(self, _: &'static str, len: usize) -> Result<Items, WriteError> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        len: usize,
    ) -> Result<Items, WriteError> {
        self.serialize_seq(Some(len))
    }
    fn serialize_map(self, len: Option<usize>) -> Result<Fields, WriteError> {
        Ok(Fields(Vec::with_capacity(len.unwrap_or(0))))
    }
    fn serialize_struct(self, _: &'static str, len: usize) -> Result<Fields, WriteError> {
        self.serialize_map(Some(len))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        len: usize,
    ) -> Result<Fields, WriteError> {
        self.serialize_map(Some(len))
    }
}

impl Items {
    fn push<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), WriteError> {
        self.0.push(value.serialize(ToValue)?);
        Ok(())
    }
}

/// A list's four serde traits: each pushes an element and ends in a [`Value::List`].
macro_rules! list_traits {
    ($($tr:ident :: $method:ident),*) => {$(
        impl ser::$tr for Items {
            type Ok = Value;
            type Error = WriteError;
            fn $method<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), WriteError> {
                self.push(value)
            }
            fn end(self) -> Done {
                Ok(Value::List(self.0))
            }
        }
    )*};
}

list_traits!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field
);

impl ser::SerializeMap for Fields {
    type Ok = Value;
    type Error = WriteError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), WriteError> {
        match key.serialize(ToValue)? {
            Value::Str(k) => {
                self.0.push((k, Value::Null));
                Ok(())
            }
            _ => Err(ser::Error::custom("a key that is not a string")),
        }
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), WriteError> {
        let v = value.serialize(ToValue)?;
        match self.0.last_mut() {
            Some(slot) => {
                slot.1 = v;
                Ok(())
            }
            None => Err(ser::Error::custom("a value without a key")),
        }
    }
    fn end(self) -> Done {
        Ok(Value::Map(self.0))
    }
}

/// A struct's two serde traits: each pushes a named field and ends in a [`Value::Map`].
macro_rules! struct_traits {
    ($($tr:ident),*) => {$(
        impl ser::$tr for Fields {
            type Ok = Value;
            type Error = WriteError;
            fn serialize_field<T: Serialize + ?Sized>(
                &mut self,
                key: &'static str,
                value: &T,
            ) -> Result<(), WriteError> {
                self.0.push((key.into(), value.serialize(ToValue)?));
                Ok(())
            }
            fn end(self) -> Done {
                Ok(Value::Map(self.0))
            }
        }
    )*};
}

struct_traits!(SerializeStruct, SerializeStructVariant);
