//! The part of a protobuf schema record (a serialized `google.protobuf.FileDescriptorSet`)
//! needed to decode sedof's flat messages: for the named message, each field's number,
//! name and type; and the decoding of one message into named JSON values with it.
//!
//! Descriptor field numbers used (descriptor.proto): `FileDescriptorSet.file = 1`;
//! `FileDescriptorProto.package = 2`, `.message_type = 4`; `DescriptorProto.name = 1`,
//! `.field = 2`; `FieldDescriptorProto.name = 1`, `.number = 3`, `.type = 5`.

use super::wire::{fields, text, text_field, WireValue};
use serde_json::{Number, Value};

/// `FieldDescriptorProto.Type` values sedof writes.
const TYPE_DOUBLE: u64 = 1;
const TYPE_UINT64: u64 = 4;
const TYPE_BOOL: u64 = 8;
const TYPE_STRING: u64 = 9;

/// One field of a message.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FieldDesc {
    pub number: u64,
    pub name: String,
    pub ty: u64,
    /// `LABEL_REPEATED`: a list.
    pub repeated: bool,
}

impl FieldDesc {
    /// Whether the field holds text.
    pub(crate) fn is_text(&self) -> bool {
        self.ty == TYPE_STRING
    }
}

/// A message type: its fields in declaration order.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct MessageDesc {
    pub fields: Vec<FieldDesc>,
}

fn field_desc(b: &[u8]) -> Result<FieldDesc, String> {
    let mut fd = FieldDesc { number: 0, name: String::new(), ty: 0, repeated: false };
    for (n, v) in fields(b)? {
        match (n, v) {
            (1, WireValue::Bytes(s)) => fd.name = text(s)?,
            (3, WireValue::Varint(x)) => fd.number = x,
            (4, WireValue::Varint(x)) => fd.repeated = x == 3,
            (5, WireValue::Varint(x)) => fd.ty = x,
            _ => {}
        }
    }
    Ok(fd)
}

/// The message `full_name` (`package.Message`) of a serialized `FileDescriptorSet`.
pub(crate) fn find_message(set: &[u8], full_name: &str) -> Result<MessageDesc, String> {
    for (n, file) in fields(set)? {
        let (1, WireValue::Bytes(file)) = (n, file) else { continue };
        let parts = fields(file)?;
        let package = text_field(&parts, 2)?.unwrap_or_default();
        for (n, v) in &parts {
            let (4, WireValue::Bytes(msg)) = (n, v) else { continue };
            let mut name = String::new();
            let mut fds = Vec::new();
            for (n, v) in fields(msg)? {
                match (n, v) {
                    (1, WireValue::Bytes(s)) => name = text(s)?,
                    (2, WireValue::Bytes(f)) => fds.push(field_desc(f)?),
                    _ => {}
                }
            }
            let full = if package.is_empty() { name } else { format!("{package}.{name}") };
            if full == full_name {
                return Ok(MessageDesc { fields: fds });
            }
        }
    }
    Err(format!("the schema does not define message {full_name}"))
}

/// One decoded field value.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Decoded {
    Num(f64),
    Int(u64),
    Bool(bool),
    Str(String),
    Nums(Vec<f64>),
}

impl Decoded {
    /// As JSON (a non-finite number, which JSON cannot hold, becomes `null`).
    pub(crate) fn to_json(&self) -> Value {
        match self {
            Decoded::Num(x) => Number::from_f64(*x).map_or(Value::Null, Value::Number),
            Decoded::Int(x) => Value::from(*x),
            Decoded::Bool(b) => Value::Bool(*b),
            Decoded::Str(s) => Value::String(s.clone()),
            Decoded::Nums(xs) => {
                Value::Array(xs.iter().map(|x| Number::from_f64(*x).map_or(Value::Null, Value::Number)).collect())
            }
        }
    }
}

impl MessageDesc {
    /// Decodes one message into its fields by name, in declaration order (fields absent
    /// from the message, such as an undefined optional number, are absent here too).
    pub(crate) fn decode(&self, msg: &[u8]) -> Result<Vec<(&str, Decoded)>, String> {
        let mut found: Vec<Option<Decoded>> = vec![None; self.fields.len()];
        for (n, v) in fields(msg)? {
            let Some(i) = self.fields.iter().position(|f| f.number == n) else { continue };
            let fd = &self.fields[i];
            if fd.repeated {
                let list = found[i].get_or_insert(Decoded::Nums(Vec::new()));
                let Decoded::Nums(xs) = list else { unreachable!("lists start as Nums") };
                match (fd.ty, v) {
                    (TYPE_DOUBLE, WireValue::Bytes(b)) if b.len() % 8 == 0 => {
                        xs.extend(b.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))));
                    }
                    (TYPE_DOUBLE, WireValue::Fixed64(b)) => xs.push(f64::from_le_bytes(b)),
                    (ty, v) => return Err(format!("list field {} (type {ty}) has wire value {v:?}", fd.name)),
                }
                continue;
            }
            found[i] = Some(match (fd.ty, v) {
                (TYPE_DOUBLE, WireValue::Fixed64(b)) => Decoded::Num(f64::from_le_bytes(b)),
                (TYPE_UINT64, WireValue::Varint(x)) => Decoded::Int(x),
                (TYPE_BOOL, WireValue::Varint(x)) => Decoded::Bool(x != 0),
                (TYPE_STRING, WireValue::Bytes(s)) => {
                    Decoded::Str(String::from_utf8(s.to_vec()).map_err(|_| format!("field {} is not UTF-8", fd.name))?)
                }
                (ty, v) => return Err(format!("field {} (type {ty}) has wire value {v:?}", fd.name)),
            });
        }
        Ok(self.fields.iter().zip(found).filter_map(|(f, v)| Some((f.name.as_str(), v?))).collect())
    }
}
