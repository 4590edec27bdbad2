//! The JSON form of `/muscle/scene` in a JSON file: a JSON Schema of
//! `foxglove.SceneUpdate` generated from the `foxglove` crate's protobuf descriptor of that
//! type ([`super::descriptor_schema`]), and messages in the JSON form Foxglove reads for its
//! well-known types: every property present, time stamps as `{sec, nsec}`, enums by
//! value, colors and vectors as objects, empty lists for unused primitives.
//!
//! The `foxglove` crate's serde form is not that form (it writes enums as names where
//! the schema has integers, and absent messages as `null`), so the messages are built
//! here from the same [`SceneUpdate`] value as the protobuf ones.

use foxglove::schemas::{Color, CubePrimitive, CylinderPrimitive, Pose, SceneUpdate, TextPrimitive, Vector3};
use serde_json::{json, Value};

/// The schema's bytes as written into a file, generated from the crate's descriptor (a
/// test checks that it generates; were it ever to fail, the channel would carry an empty
/// object schema rather than stop the run).
pub(crate) fn schema() -> Vec<u8> {
    let (name, set) = super::scene::protobuf_schema();
    let v = super::descriptor_schema::json_schema(&set, &name).unwrap_or_else(|_| json!({"type": "object"}));
    serde_json::to_vec(&v).unwrap_or_default()
}

/// A finite number (JSON has no NaN).
fn n(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        json!(0.0)
    }
}

fn vec3(v: Option<Vector3>) -> Value {
    let v = v.unwrap_or_default();
    json!({"x": n(v.x), "y": n(v.y), "z": n(v.z)})
}

fn pose(p: Option<Pose>) -> Value {
    let p = p.unwrap_or_default();
    let o = p.orientation.unwrap_or_default();
    json!({"position": vec3(p.position), "orientation": {"x": n(o.x), "y": n(o.y), "z": n(o.z), "w": n(o.w)}})
}

fn color(c: Option<Color>) -> Value {
    let c = c.unwrap_or_default();
    json!({"r": n(c.r), "g": n(c.g), "b": n(c.b), "a": n(c.a)})
}

fn cube(c: &CubePrimitive) -> Value {
    json!({"pose": pose(c.pose), "size": vec3(c.size), "color": color(c.color)})
}

fn cylinder(c: &CylinderPrimitive) -> Value {
    json!({
        "pose": pose(c.pose), "size": vec3(c.size), "bottom_scale": n(c.bottom_scale),
        "top_scale": n(c.top_scale), "color": color(c.color),
    })
}

fn text(t: &TextPrimitive) -> Value {
    json!({
        "pose": pose(t.pose), "billboard": t.billboard, "font_size": n(t.font_size),
        "scale_invariant": t.scale_invariant, "color": color(t.color), "text": t.text,
    })
}

/// The message of `u` as JSON. Only the primitives [`super::scene`] draws are written
/// (arrows, spheres, lines, triangles, models and metadata are empty lists there, and a
/// test keeps it so); deletions are never sent.
pub(crate) fn message(u: &SceneUpdate) -> Value {
    let entities: Vec<Value> = u
        .entities
        .iter()
        .map(|e| {
            let ts = e.timestamp.unwrap_or_default();
            let life = e.lifetime.unwrap_or_default();
            json!({
                "timestamp": {"sec": ts.sec(), "nsec": ts.nsec()},
                "frame_id": e.frame_id,
                "id": e.id,
                "lifetime": {"sec": life.sec(), "nsec": life.nsec()},
                "frame_locked": e.frame_locked,
                "metadata": [],
                "arrows": [],
                "cubes": e.cubes.iter().map(cube).collect::<Vec<_>>(),
                "spheres": [],
                "cylinders": e.cylinders.iter().map(cylinder).collect::<Vec<_>>(),
                "lines": [],
                "triangles": [],
                "texts": e.texts.iter().map(text).collect::<Vec<_>>(),
                "models": [],
            })
        })
        .collect();
    json!({"deletions": [], "entities": entities})
}

/// Appends the JSON message of `u`.
pub(crate) fn encode(out: &mut Vec<u8>, u: &SceneUpdate) {
    // Serializing a `Value` into a Vec cannot fail.
    let _ = serde_json::to_writer(out, &message(u));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mcap::scene::{update, Frame};

    #[test]
    fn the_schema_is_generated_from_the_crates_scene_update() {
        let (name, set) = crate::mcap::scene::protobuf_schema();
        let v = crate::mcap::descriptor_schema::json_schema(&set, &name).unwrap();
        assert_eq!(serde_json::to_vec(&v).unwrap(), schema());
        assert_eq!(v["title"], "foxglove.SceneUpdate");
        let entity = &v["properties"]["entities"]["items"];
        assert_eq!(entity["title"], "foxglove.SceneEntity");
        assert_eq!(entity["properties"]["timestamp"]["title"], "google.protobuf.Timestamp");
        assert_eq!(entity["properties"]["cylinders"]["items"]["properties"]["top_scale"]["type"], "number");
        let line = &entity["properties"]["lines"]["items"]["properties"]["type"];
        assert_eq!(line["type"], "integer");
        assert!(line["description"].as_str().unwrap().contains("LINE_STRIP = 0"), "{line}");
    }

    /// Every key the schema requires is written, nothing it does not know, and the
    /// primitives the scene does not use stay empty in the protobuf form too.
    #[test]
    fn messages_have_exactly_the_schemas_properties() {
        let u = update(&Frame { t: 0.5, l_ae: 0.04, l_se: 0.02, q: 1.0, f_m: 3.0, mass: true, width: 0.006 });
        let e = &u.entities[0];
        assert!(e.arrows.is_empty() && e.spheres.is_empty() && e.lines.is_empty());
        assert!(e.triangles.is_empty() && e.models.is_empty() && e.metadata.is_empty() && u.deletions.is_empty());
        let schema: Value = serde_json::from_slice(&schema()).unwrap();
        let msg = message(&u);
        fn check(schema: &Value, v: &Value, path: &str) {
            match v {
                Value::Object(m) => {
                    let props = schema["properties"].as_object().unwrap_or_else(|| panic!("{path}: no properties"));
                    for k in m.keys() {
                        assert!(props.contains_key(k), "{path}.{k} is not in the schema");
                    }
                    for r in schema["required"].as_array().into_iter().flatten() {
                        assert!(m.contains_key(r.as_str().unwrap()), "{path}: {r} missing");
                    }
                    for (k, x) in m {
                        check(&props[k], x, &format!("{path}.{k}"));
                    }
                }
                Value::Array(items) => {
                    assert_eq!(schema["type"], "array", "{path}");
                    for x in items {
                        check(&schema["items"], x, &format!("{path}[]"));
                    }
                }
                Value::Number(_) => assert!(matches!(schema["type"].as_str(), Some("number" | "integer")), "{path}"),
                Value::String(_) => assert_eq!(schema["type"], "string", "{path}"),
                Value::Bool(_) => assert_eq!(schema["type"], "boolean", "{path}"),
                Value::Null => panic!("{path}: null"),
            }
        }
        check(&schema, &msg, "");
        assert_eq!(msg["entities"][0]["timestamp"], json!({"sec": 0, "nsec": 500_000_000}));
        assert_eq!(msg["entities"][0]["cylinders"].as_array().unwrap().len(), 3);
        let mass = msg["entities"][0]["cubes"][1]["size"]["x"].as_f64().unwrap();
        assert!((mass - 0.009).abs() < 1e-15, "{mass}");
    }
}
