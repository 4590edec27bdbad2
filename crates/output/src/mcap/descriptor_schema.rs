//! A JSON Schema generated from a protobuf descriptor: for a JSON channel of a message type
//! whose definition is a protobuf `FileDescriptorSet` (Foxglove's `foxglove.SceneUpdate`,
//! from the `foxglove` crate), the schema of its JSON form as Foxglove reads JSON messages
//! of its well-known types: objects with the fields' names, numbers for floating-point
//! fields, integers for integer and enum fields (enums by value), strings, booleans, lists
//! for repeated fields, and `google.protobuf.Timestamp` / `Duration` as `{sec, nsec}`.
//!
//! Generating it keeps the one definition (the crate's descriptor) behind both encodings.
//!
//! Descriptor field numbers used (descriptor.proto): `FileDescriptorSet.file = 1`;
//! `FileDescriptorProto.package = 2`, `.message_type = 4`, `.enum_type = 5`;
//! `DescriptorProto.name = 1`, `.field = 2`, `.nested_type = 3`, `.enum_type = 4`;
//! `EnumDescriptorProto.name = 1`, `.value = 2` (`EnumValueDescriptorProto.name = 1`,
//! `.number = 2`); `FieldDescriptorProto.name = 1`, `.number = 3`, `.label = 4`,
//! `.type = 5`, `.type_name = 6`.

use crate::read::wire::{fields, text, text_field, WireValue};
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;

/// One field of a message, as the schema needs it.
#[derive(Debug, Clone, Default)]
struct FieldDef {
    name: String,
    repeated: bool,
    ty: u64,
    type_name: String,
}

/// What the descriptor set defines, by full name (`.package.Name`).
#[derive(Debug, Default)]
struct Types {
    messages: BTreeMap<String, Vec<FieldDef>>,
    /// Enum value names and numbers.
    enums: BTreeMap<String, Vec<(String, i64)>>,
}

fn enum_def(types: &mut Types, scope: &str, b: &[u8]) -> Result<(), String> {
    let (mut name, mut values) = (String::new(), Vec::new());
    for (n, v) in fields(b)? {
        match (n, v) {
            (1, WireValue::Bytes(s)) => name = text(s)?,
            (2, WireValue::Bytes(val)) => {
                let (mut vn, mut num) = (String::new(), 0i64);
                for (n, v) in fields(val)? {
                    match (n, v) {
                        (1, WireValue::Bytes(s)) => vn = text(s)?,
                        (2, WireValue::Varint(x)) => num = x as i64,
                        _ => {}
                    }
                }
                values.push((vn, num));
            }
            _ => {}
        }
    }
    types.enums.insert(format!("{scope}.{name}"), values);
    Ok(())
}

fn message_def(types: &mut Types, scope: &str, b: &[u8]) -> Result<(), String> {
    let parts = fields(b)?;
    let name = text_field(&parts, 1)?.unwrap_or_default();
    let full = format!("{scope}.{name}");
    let mut defs = Vec::new();
    for (n, v) in &parts {
        match (n, v) {
            (2, WireValue::Bytes(f)) => {
                let mut d = FieldDef::default();
                for (n, v) in fields(f)? {
                    match (n, v) {
                        (1, WireValue::Bytes(s)) => d.name = text(s)?,
                        (4, WireValue::Varint(x)) => d.repeated = x == 3,
                        (5, WireValue::Varint(x)) => d.ty = x,
                        (6, WireValue::Bytes(s)) => d.type_name = text(s)?,
                        _ => {}
                    }
                }
                defs.push(d);
            }
            (3, WireValue::Bytes(m)) => message_def(types, &full, m)?,
            (4, WireValue::Bytes(e)) => enum_def(types, &full, e)?,
            _ => {}
        }
    }
    types.messages.insert(full, defs);
    Ok(())
}

fn parse(set: &[u8]) -> Result<Types, String> {
    let mut types = Types::default();
    for (n, file) in fields(set)? {
        let (1, WireValue::Bytes(file)) = (n, file) else { continue };
        let parts = fields(file)?;
        let package = text_field(&parts, 2)?.unwrap_or_default();
        let scope = if package.is_empty() { String::new() } else { format!(".{package}") };
        for (n, v) in &parts {
            match (n, v) {
                (4, WireValue::Bytes(m)) => message_def(&mut types, &scope, m)?,
                (5, WireValue::Bytes(e)) => enum_def(&mut types, &scope, e)?,
                _ => {}
            }
        }
    }
    Ok(types)
}

/// The schema of one value of field `f`.
fn value_schema(types: &Types, f: &FieldDef, depth: usize) -> Result<Value, String> {
    Ok(match f.ty {
        1 | 2 => json!({"type": "number"}),
        3 | 4 | 5 | 6 | 7 | 13 | 15 | 16 | 17 | 18 => json!({"type": "integer"}),
        8 => json!({"type": "boolean"}),
        9 => json!({"type": "string"}),
        12 => json!({"type": "string", "contentEncoding": "base64"}),
        14 => {
            let values = types.enums.get(&f.type_name).ok_or_else(|| format!("enum {} is not defined", f.type_name))?;
            let names: Vec<String> = values.iter().map(|(n, v)| format!("{n} = {v}")).collect();
            json!({"type": "integer", "description": names.join(", ")})
        }
        11 | 10 => match f.type_name.as_str() {
            ".google.protobuf.Timestamp" | ".google.protobuf.Duration" => json!({
                "type": "object",
                "title": f.type_name.trim_start_matches('.'),
                "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}},
            }),
            name => object_schema(types, name, depth + 1)?,
        },
        t => return Err(format!("field {} has type {t}, which is not supported", f.name)),
    })
}

fn object_schema(types: &Types, full: &str, depth: usize) -> Result<Value, String> {
    if depth > 16 {
        return Err(format!("{full} nests more than 16 levels deep"));
    }
    let defs = types.messages.get(full).ok_or_else(|| format!("message {full} is not defined"))?;
    let mut props = Map::new();
    for f in defs {
        let v = value_schema(types, f, depth)?;
        let v = if f.repeated { json!({"type": "array", "items": v}) } else { v };
        props.insert(f.name.clone(), v);
    }
    Ok(json!({"type": "object", "title": full.trim_start_matches('.'), "properties": props}))
}

/// The JSON Schema (draft 2020-12) of message `full_name` (`package.Message`) defined in
/// the serialized `FileDescriptorSet` `set`.
pub(crate) fn json_schema(set: &[u8], full_name: &str) -> Result<Value, String> {
    let types = parse(set)?;
    let mut schema = object_schema(&types, &format!(".{full_name}"), 0)?;
    if let Value::Object(m) = &mut schema {
        m.insert("$schema".into(), json!("https://json-schema.org/draft/2020-12/schema"));
    }
    Ok(schema)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bytes(out: &mut Vec<u8>, field: u64, b: &[u8]) {
        let mut k = Vec::new();
        crate::read::wire::put_varint(&mut k, (field << 3) | 2);
        crate::read::wire::put_varint(&mut k, b.len() as u64);
        out.extend_from_slice(&k);
        out.extend_from_slice(b);
    }

    fn int(out: &mut Vec<u8>, field: u64, v: u64) {
        crate::read::wire::put_varint(out, field << 3);
        crate::read::wire::put_varint(out, v);
    }

    fn field(name: &str, label: u64, ty: u64, type_name: &str) -> Vec<u8> {
        let mut f = Vec::new();
        bytes(&mut f, 1, name.as_bytes());
        int(&mut f, 4, label);
        int(&mut f, 5, ty);
        if !type_name.is_empty() {
            bytes(&mut f, 6, type_name.as_bytes());
        }
        f
    }

    /// A hand-built set: `p.Outer { double x; repeated p.Inner items; p.Kind kind;
    /// google.protobuf.Timestamp at; }`, `p.Inner { string s; }`, `enum p.Kind { A = 0; B = 1; }`.
    #[test]
    fn nested_repeated_enum_and_time_fields() {
        let mut inner = Vec::new();
        bytes(&mut inner, 1, b"Inner");
        bytes(&mut inner, 2, &field("s", 1, 9, ""));
        let mut outer = Vec::new();
        bytes(&mut outer, 1, b"Outer");
        bytes(&mut outer, 2, &field("x", 1, 1, ""));
        bytes(&mut outer, 2, &field("items", 3, 11, ".p.Inner"));
        bytes(&mut outer, 2, &field("kind", 1, 14, ".p.Kind"));
        bytes(&mut outer, 2, &field("at", 1, 11, ".google.protobuf.Timestamp"));
        let mut kind = Vec::new();
        bytes(&mut kind, 1, b"Kind");
        for (n, v) in [("A", 0), ("B", 1)] {
            let mut val = Vec::new();
            bytes(&mut val, 1, n.as_bytes());
            int(&mut val, 2, v);
            bytes(&mut kind, 2, &val);
        }
        let mut file = Vec::new();
        bytes(&mut file, 2, b"p");
        bytes(&mut file, 4, &outer);
        bytes(&mut file, 4, &inner);
        bytes(&mut file, 5, &kind);
        let mut set = Vec::new();
        bytes(&mut set, 1, &file);
        let s = json_schema(&set, "p.Outer").unwrap();
        assert_eq!(s["title"], "p.Outer");
        assert_eq!(s["properties"]["x"]["type"], "number");
        assert_eq!(s["properties"]["items"]["type"], "array");
        assert_eq!(s["properties"]["items"]["items"]["properties"]["s"]["type"], "string");
        assert_eq!(s["properties"]["kind"], json!({"type": "integer", "description": "A = 0, B = 1"}));
        assert_eq!(s["properties"]["at"]["properties"]["nsec"]["type"], "integer");
        assert!(json_schema(&set, "p.Missing").unwrap_err().contains("p.Missing"));
    }
}
