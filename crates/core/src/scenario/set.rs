//! `--set PATH=VALUE` overrides applied to the scenario JSON before it is checked.
//!
//! `PATH` is dotted (`muscle.serial.stiffness`, `activation.points.1.0`); numeric parts
//! index arrays. `VALUE` is parsed as JSON, and taken as a plain string when it is not
//! JSON (so `--set name=run2` works). Objects along the path are created when missing;
//! whether the final field is a known one is decided by the checker, which names it.
//! `VALUE` `null` removes an object's field (so its default applies again); it cannot
//! remove an array item (that would renumber the ones after it).

use serde_json::{Map, Value};

/// Why an override could not be applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--set {assignment}: {reason}")]
pub struct SetError {
    /// The assignment as given.
    pub assignment: String,
    /// What is wrong.
    pub reason: String,
}

/// Splits `PATH=VALUE` and applies it to `root`.
pub fn apply(root: &mut Value, assignment: &str) -> Result<(), SetError> {
    let (path, raw) = assignment.split_once('=').ok_or_else(|| SetError {
        assignment: assignment.to_string(),
        reason: "expected PATH=VALUE (e.g. muscle.r_pde=0.2)".into(),
    })?;
    let value: Value = serde_json::from_str(raw).unwrap_or_else(|_| Value::String(raw.to_string()));
    walk(root, path.trim(), value, assignment)
}

/// Sets the field at the dotted `path` to `value` (the rules of [`apply`], without
/// parsing a text: a number arrives bit for bit).
pub fn put(root: &mut Value, path: &str, value: Value) -> Result<(), SetError> {
    let assignment = format!("{path}={value}");
    walk(root, path, value, &assignment)
}

fn walk(root: &mut Value, path: &str, value: Value, assignment: &str) -> Result<(), SetError> {
    let err = |reason: String| SetError { assignment: assignment.to_string(), reason };
    if path.is_empty() || path.split('.').any(str::is_empty) {
        return Err(err(format!("path {path:?} has an empty part")));
    }
    let parts: Vec<&str> = path.split('.').collect();
    let mut node = root;
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        let here = parts[..i].join(".");
        let here = if here.is_empty() { "<scenario>".to_string() } else { here };
        node = match node {
            Value::Object(map) => {
                if last {
                    if value.is_null() {
                        map.remove(*part);
                    } else {
                        map.insert(part.to_string(), value);
                    }
                    return Ok(());
                }
                map.entry(part.to_string()).or_insert_with(|| Value::Object(Map::new()))
            }
            Value::Array(items) => {
                let index: usize =
                    part.parse().map_err(|_| err(format!("{here} is an array; {part:?} is not an index")))?;
                let len = items.len();
                let slot = items
                    .get_mut(index)
                    .ok_or_else(|| err(format!("{here} has {len} item(s); index {index} does not exist")))?;
                if last {
                    if value.is_null() {
                        return Err(err(format!("{here} is an array; null cannot remove item {index}")));
                    }
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            other => {
                return Err(err(format!(
                    "{here} is {}, not an object or array, so it has no field {part:?}",
                    kind(other)
                )))
            }
        };
    }
    unreachable!("the loop returns at the last part")
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn sets_nested_fields_and_array_items() {
        let mut v = json!({"muscle": {"r_pde": 0.01}, "activation": {"points": [[0, 0], [0.1, 1]]}});
        apply(&mut v, "muscle.r_pde=0.2").unwrap();
        apply(&mut v, "activation.points.1.0=0.2").unwrap();
        apply(&mut v, "solver.method=bdf").unwrap();
        assert_eq!(v["muscle"]["r_pde"], json!(0.2));
        assert_eq!(v["activation"]["points"][1][0], json!(0.2));
        assert_eq!(v["solver"]["method"], json!("bdf"));
    }

    #[test]
    fn refuses_paths_through_scalars_and_missing_indices() {
        let mut v = json!({"duration": 1.0, "a": [1]});
        assert!(apply(&mut v, "duration.x=1").unwrap_err().reason.contains("a number"));
        assert!(apply(&mut v, "a.3=1").unwrap_err().reason.contains("index 3"));
        assert!(apply(&mut v, "noequals").is_err());
        assert!(apply(&mut v, "a.0=null").unwrap_err().reason.contains("cannot remove"));
    }

    #[test]
    fn null_removes_a_field() {
        let mut v = json!({"solver": {"method": "bdf", "rtol": 1e-6}});
        apply(&mut v, "solver.method=null").unwrap();
        assert_eq!(v, json!({"solver": {"rtol": 1e-6}}));
    }
}
