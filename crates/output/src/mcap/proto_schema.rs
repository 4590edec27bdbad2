//! The protobuf schema of a channel: a serialized `google.protobuf.FileDescriptorSet`
//! holding one proto3 file with one message, generated from the channel's field list
//! (for the four sampled channels, the quantity table; see [`super::channels`]). This is
//! the schema record Foxglove reads for schema encoding `protobuf`.
//!
//! The descriptor protos are written by hand on the wire (a few dozen bytes of framing;
//! a protobuf crate would only have been needed for these types). What the descriptor
//! says:
//!
//! * field `k` (from 1) is the `k`-th field of the channel, in the channel's order, with
//!   the same name as in the JSON channels (so message paths such as
//!   `/muscle/forces.f_m` are the same in both encodings); `json_name` is the name
//!   itself, not protoc's camel case;
//! * a list of numbers is a `repeated double` (packed, as proto3 writes it);
//! * numbers are `double`; a quantity that may be undefined is proto3 `optional double`
//!   (with its synthetic one-of, as protoc writes it) and is left out of a message where
//!   undefined, as in JSON; counts are `uint64`, flags `bool`;
//! * `mode`, `method`, `kind` and `jump_unit` are `string`s holding the same words as the
//!   JSON messages (not enums: the values read the same in both encodings, and a new
//!   event kind does not change the schema);
//! * every field carries its description and unit, `doc [unit]`, as its leading comment
//!   in the source code info.

use super::field::{Field, Get};
use std::collections::BTreeMap;

/// `FieldDescriptorProto.Type` values used here.
const TYPE_DOUBLE: u64 = 1;
const TYPE_UINT64: u64 = 4;
const TYPE_BOOL: u64 = 8;
const TYPE_STRING: u64 = 9;
/// `FieldDescriptorProto.Label.LABEL_OPTIONAL` (every proto3 singular field).
const LABEL_OPTIONAL: u64 = 1;
/// `LABEL_REPEATED` (a list; proto3 packs a repeated double).
const LABEL_REPEATED: u64 = 3;

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn key(out: &mut Vec<u8>, field: u64, wire: u64) {
    varint(out, (field << 3) | wire);
}

fn int_field(out: &mut Vec<u8>, field: u64, v: u64) {
    key(out, field, 0);
    varint(out, v);
}

fn bytes_field(out: &mut Vec<u8>, field: u64, b: &[u8]) {
    key(out, field, 2);
    varint(out, b.len() as u64);
    out.extend_from_slice(b);
}

/// A packed `repeated int32` of non-negative values.
fn packed(out: &mut Vec<u8>, field: u64, vs: &[u64]) {
    let mut b = Vec::new();
    for &v in vs {
        varint(&mut b, v);
    }
    bytes_field(out, field, &b);
}

/// The protobuf type of a field.
fn proto_type<T>(g: &Get<T>) -> u64 {
    match g {
        Get::Num(_) | Get::Opt(_) | Get::Nums(_) => TYPE_DOUBLE,
        Get::Int(_) => TYPE_UINT64,
        Get::Bool(_) => TYPE_BOOL,
        Get::Str(..) => TYPE_STRING,
    }
}

/// `FieldDescriptorProto` of field number `number`; `oneof` is the index of its synthetic
/// one-of when it is proto3 `optional`.
fn field_descriptor<T>(fd: &Field<T>, number: u64, oneof: Option<u64>) -> Vec<u8> {
    let mut b = Vec::new();
    bytes_field(&mut b, 1, fd.name.as_bytes());
    int_field(&mut b, 3, number);
    int_field(&mut b, 4, if matches!(fd.get, Get::Nums(_)) { LABEL_REPEATED } else { LABEL_OPTIONAL });
    int_field(&mut b, 5, proto_type(&fd.get));
    if let Some(i) = oneof {
        int_field(&mut b, 9, i);
    }
    bytes_field(&mut b, 10, fd.name.as_bytes());
    if oneof.is_some() {
        int_field(&mut b, 17, 1);
    }
    b
}

/// The serialized `FileDescriptorSet` of message `full_name` (`package.Message`) with
/// `fields`, described by `description`.
pub(crate) fn descriptor_set<T>(full_name: &str, description: &str, fields: &[Field<T>]) -> Vec<u8> {
    let (package, message) = full_name.rsplit_once('.').unwrap_or(("", full_name));
    let mut msg = Vec::new();
    bytes_field(&mut msg, 1, message.as_bytes());
    let mut oneofs = Vec::new();
    for (i, fd) in fields.iter().enumerate() {
        let oneof = matches!(fd.get, Get::Opt(_)).then(|| {
            oneofs.push(format!("_{}", fd.name));
            (oneofs.len() - 1) as u64
        });
        bytes_field(&mut msg, 2, &field_descriptor(fd, i as u64 + 1, oneof));
    }
    for name in &oneofs {
        let mut o = Vec::new();
        bytes_field(&mut o, 1, name.as_bytes());
        bytes_field(&mut msg, 8, &o);
    }
    // Source code info: the message's comment at path [4, 0], each field's at
    // [4, 0, 2, i]; spans are required, a one-line file has them all on line 0.
    let mut info = Vec::new();
    let mut location = |path: &[u64], comment: &str| {
        let mut l = Vec::new();
        packed(&mut l, 1, path);
        packed(&mut l, 2, &[0, 0, 0]);
        bytes_field(&mut l, 3, format!(" {comment}\n").as_bytes());
        bytes_field(&mut info, 1, &l);
    };
    location(&[4, 0], description);
    for (i, fd) in fields.iter().enumerate() {
        location(&[4, 0, 2, i as u64], &format!("{} [{}]", fd.doc, fd.unit));
    }
    let mut file = Vec::new();
    bytes_field(&mut file, 1, format!("{}.proto", full_name.replace('.', "/")).as_bytes());
    if !package.is_empty() {
        bytes_field(&mut file, 2, package.as_bytes());
    }
    bytes_field(&mut file, 4, &msg);
    bytes_field(&mut file, 9, &info);
    bytes_field(&mut file, 12, b"proto3");
    let mut set = Vec::new();
    bytes_field(&mut set, 1, &file);
    set
}

/// The `units` entry of a protobuf channel's metadata: a JSON object from field name to
/// unit, in field order.
pub(crate) fn units<T>(fields: &[Field<T>]) -> BTreeMap<String, String> {
    let mut o = String::from("{");
    for (i, fd) in fields.iter().enumerate() {
        if i > 0 {
            o.push(',');
        }
        o.push_str(&serde_json::to_string(fd.name).unwrap_or_default());
        o.push(':');
        o.push_str(&serde_json::to_string(fd.unit).unwrap_or_default());
    }
    o.push('}');
    BTreeMap::from([("units".to_string(), o)])
}
