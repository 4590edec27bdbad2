//! The six channels. Each channel's fields drive both its JSON Schema and the writing
//! of its messages, so the two cannot drift apart. The four sampled channels take their
//! fields from the one table of sample quantities
//! ([`sedof_core::problem::quantity::QUANTITIES`], which cites the paper's equations);
//! only `/protocol`'s `mode` (a string derived from the sample) and the step and event
//! channels are listed here.

use super::field::f;
pub(crate) use super::field::{Field, Get};
#[cfg(test)]
use super::json::Obj;
use sedof_core::integrate::StepRecord;
use sedof_core::problem::quantity::{channel_fields, Channel};
use sedof_core::problem::{Event, EventKind, Sample};

use super::options::Encoding;
use super::proto_schema;
use super::run_info::INFO;
use super::{scene, scene_json};
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;

/// Appends one message of `fields` for `v` to `out`: the plain writer, kept as the
/// reference that the output's encoder ([`super::encode`]) is tested against.
#[cfg(test)]
pub(crate) fn encode<T>(out: &mut Vec<u8>, fields: &[Field<T>], v: &T) {
    let mut o = Obj::begin(out);
    for fd in fields {
        match &fd.get {
            Get::Num(g) => o.num(fd.name, g(v)),
            Get::Opt(g) => o.opt(fd.name, g(v)),
            Get::Int(g) => o.int(fd.name, g(v)),
            Get::Bool(g) => o.bool(fd.name, g(v)),
            Get::Str(g, _) => o.str(fd.name, g(v)),
            Get::Nums(g) => o.nums(fd.name, g(v)),
        }
    }
    o.end();
}

/// The JSON Schema (draft 2020-12) of a channel: every property typed and described with
/// its unit in brackets; required unless it may be undefined; nothing else allowed.
///
/// Each property has one plain `type`: Foxglove turns the schema into field types for
/// its message-path picker and rejects a whole channel whose schema has a type list such
/// as `["number", "null"]`. That is why undefined values are left out of a message
/// rather than written as `null`.
pub(crate) fn schema<T>(title: &str, description: &str, fields: &[Field<T>]) -> Value {
    let mut props = Map::new();
    let mut required = Vec::new();
    for fd in fields {
        let desc = format!("{} [{}]", fd.doc, fd.unit);
        let p = match &fd.get {
            Get::Num(_) => json!({"type": "number", "description": desc}),
            Get::Opt(_) => json!({"type": "number", "description": desc}),
            Get::Int(_) => json!({"type": "integer", "minimum": 0, "description": desc}),
            Get::Bool(_) => json!({"type": "boolean", "description": desc}),
            Get::Str(_, []) => json!({"type": "string", "description": desc}),
            Get::Str(_, values) => json!({"type": "string", "enum": values, "description": desc}),
            Get::Nums(_) => json!({"type": "array", "items": {"type": "number"}, "description": desc}),
        };
        props.insert(fd.name.to_string(), p);
        if !matches!(fd.get, Get::Opt(_)) {
            required.push(fd.name);
        }
    }
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "description": description,
        "type": "object",
        "properties": props,
        "required": required,
        "additionalProperties": false,
    })
}

/// Topic names, in the order the channels are created: the six data channels, then
/// `/run/info` ([`super::run_info`]) and `/muscle/scene` ([`super::scene`]).
pub const TOPICS: [&str; 8] = [
    "/muscle/state",
    "/muscle/forces",
    "/muscle/energy",
    "/protocol",
    "/solver/step",
    "/events",
    "/run/info",
    "/muscle/scene",
];

/// Topics with one message per output grid point.
pub const SAMPLED_TOPICS: [&str; 4] = ["/muscle/state", "/muscle/forces", "/muscle/energy", "/protocol"];

/// A channel of the file: topic, schema name and description.
pub(crate) struct Spec {
    pub topic: &'static str,
    pub schema_name: &'static str,
    pub description: &'static str,
}

/// The sampled channels, in [`Channel::ALL`] order.
pub(crate) const SAMPLED: [(Channel, Spec); 4] = [
    (
        Channel::State,
        Spec {
            topic: "/muscle/state",
            schema_name: "sedof.MuscleState",
            description: "Lengths, velocities and activation of the three-element muscle at one output time",
        },
    ),
    (
        Channel::Forces,
        Spec {
            topic: "/muscle/forces",
            schema_name: "sedof.MuscleForces",
            description: "Forces of the muscle and its elements at one output time",
        },
    ),
    (
        Channel::Energy,
        Spec {
            topic: "/muscle/energy",
            schema_name: "sedof.MuscleEnergy",
            description: "Powers, energies and the energy balance (Section 3.2) at one output time",
        },
    ),
    (
        Channel::Protocol,
        Spec {
            topic: "/protocol",
            schema_name: "sedof.Protocol",
            description: "What the protocol commands at the outer end, and the activation, at one output time",
        },
    ),
];

/// The step channel.
pub(crate) const STEP_SPEC: Spec =
    Spec { topic: "/solver/step", schema_name: "sedof.SolverStep", description: "One accepted integrator step" };

/// The run's description, one message at `t = 0`.
pub(crate) const INFO_SPEC: Spec = Spec {
    topic: "/run/info",
    schema_name: "sedof.RunInfo",
    description: "The scenario, the model's closed forms (the model metadata) and the run's settings, at t = 0",
};

/// The event channel.
pub(crate) const EVENT_SPEC: Spec = Spec {
    topic: "/events",
    schema_name: "sedof.Event",
    description: "One discontinuity handled between integrations",
};

/// What holds the outer end: derived from which command the sample carries.
fn mode(s: &Sample) -> &'static str {
    if s.cmd_force.is_some() {
        "force_clamp"
    } else if s.load_velocity.is_some() {
        "inertial"
    } else {
        "kinematic"
    }
}

/// Fields of a sampled channel that are not sample quantities, placed after the time.
fn extra(c: Channel) -> &'static [Field<Sample>] {
    const MODE: &[Field<Sample>] = &[f(
        "mode",
        "1",
        "What holds the outer end: kinematic (commanded length), force_clamp (commanded force) or inertial (free mass)",
        Get::Str(mode, &["kinematic", "force_clamp", "inertial"]),
    )];
    match c {
        Channel::Protocol => MODE,
        Channel::State | Channel::Forces | Channel::Energy => &[],
    }
}

/// The fields of sampled channel `c`: its quantities from the table, with the
/// channel's own extra fields after the time stamp.
pub(crate) fn sampled_fields(c: Channel) -> Vec<Field<Sample>> {
    let mut fields: Vec<Field<Sample>> = channel_fields(c).map(Field::of).collect();
    fields.splice(1..1, extra(c).iter().cloned());
    fields
}

/// A channel as written: topic, schema name, schema bytes and channel metadata.
pub(crate) struct Written {
    pub topic: &'static str,
    pub schema_name: &'static str,
    pub schema: Vec<u8>,
    pub metadata: BTreeMap<String, String>,
}

impl Written {
    fn of<T>(sp: &Spec, fields: &[Field<T>], encoding: Encoding) -> Self {
        let (schema, metadata) = match encoding {
            Encoding::Json => {
                // Serializing a `Value` cannot fail.
                let s = serde_json::to_vec(&schema(sp.schema_name, sp.description, fields)).unwrap_or_default();
                (s, BTreeMap::new())
            }
            Encoding::Protobuf => {
                (proto_schema::descriptor_set(sp.schema_name, sp.description, fields), proto_schema::units(fields))
            }
        };
        Written { topic: sp.topic, schema_name: sp.schema_name, schema, metadata }
    }
}

/// Every channel in `encoding`, in file order ([`TOPICS`]): the JSON Schema, or the
/// protobuf descriptor set with the `units` metadata.
pub(crate) fn schemas(encoding: Encoding) -> Vec<Written> {
    let mut out: Vec<_> = SAMPLED.iter().map(|(c, sp)| Written::of(sp, &sampled_fields(*c), encoding)).collect();
    out.push(Written::of(&STEP_SPEC, STEP, encoding));
    out.push(Written::of(&EVENT_SPEC, EVENT, encoding));
    out.push(Written::of(&INFO_SPEC, INFO, encoding));
    out.push(scene_channel(encoding));
    out
}

/// `/muscle/scene`: Foxglove's `foxglove.SceneUpdate` in `encoding` (the `foxglove`
/// crate's descriptor, or the published JSON Schema); no channel metadata (the schema is
/// Foxglove's, its units are metres).
fn scene_channel(encoding: Encoding) -> Written {
    let schema = match encoding {
        Encoding::Protobuf => scene::protobuf_schema().1,
        Encoding::Json => scene_json::schema(),
    };
    Written { topic: scene::TOPIC, schema_name: "foxglove.SceneUpdate", schema, metadata: BTreeMap::new() }
}

/// `Method::name` of every method (a test keeps this in step with `Method::ALL`).
const METHOD_NAMES: [&str; 6] = ["auto", "dopri5", "bdf", "esdirk34", "tr_bdf2", "tsit45"];

pub(crate) const STEP: &[Field<StepRecord>] = &[
    f("t", "s", "Simulation time at the end of the accepted step", Get::Num(|s| s.t)),
    f("h", "s", "Step size", Get::Num(|s| s.h)),
    f("method", "1", "Integrator that took the step", Get::Str(|s| s.method.name(), &METHOD_NAMES)),
    f(
        "rhs_evals",
        "1",
        "Right-hand-side evaluations so far (finite-difference Jacobians included)",
        Get::Int(|s| s.rhs_evals),
    ),
    f("rejected", "1", "Rejected steps so far", Get::Int(|s| s.rejected)),
    f("switched", "1", "True on the first step after the auto method switched integrators", Get::Bool(|s| s.switched)),
];

/// The unit of an event's `jump`, by kind (see `sedof_core::problem::EventKind::jump_unit`).
pub fn jump_unit(kind: EventKind) -> &'static str {
    kind.jump_unit()
}

pub(crate) const EVENT: &[Field<Event>] = &[
    f("t", "s", "Time of the discontinuity", Get::Num(|e| e.t)),
    f(
        "kind",
        "1",
        "What happened: length_step, activation_step, excitation_step, activation_kink, excitation_kink, ramp_start, ramp_stop, length_kink or release",
        Get::Str(|e| e.kind.as_str(), &[]),
    ),
    f(
        "jump",
        "see jump_unit",
        "Size of the jump: length change (length_step), force change (release into a force clamp; 0 for a free mass), velocity change (ramp_start, ramp_stop, length_kink), activation or excitation change (steps; 0 at kinks)",
        Get::Num(|e| e.jump),
    ),
    f("jump_unit", "1", "Unit of jump: m, N, m/s or 1", Get::Str(|e| jump_unit(e.kind), &["m", "N", "m/s", "1"])),
    f("work", "J", "Work done on the muscle at the event", Get::Num(|e| e.work)),
    f("loss", "J", "Energy lost at the event (work minus the change of stored SE energy)", Get::Num(|e| e.loss)),
];

#[cfg(test)]
mod tests {
    use super::*;
    use sedof_core::scenario::Method;

    /// Today's field order of every sampled channel, kept by the table's order.
    #[test]
    fn sampled_channels_keep_their_field_order() {
        let names = |c| sampled_fields(c).iter().map(|f| f.name).collect::<Vec<_>>().join(",");
        assert_eq!(names(Channel::State), "t,q,u,l_m,l_se,l_ae,v_m,v_se,v_ae,a_m,kappa_eff");
        assert_eq!(names(Channel::Forces), "t,f_m,f_se,f_ae,f_m0,f_pde,d_pde,f_sde,d_se,f_pee");
        assert_eq!(
            names(Channel::Energy),
            "t,p_m,p_ae,p_pde,p_se,p_sde,e_se,w_m,w_ae,q_pde,q_sde,q_events,residual,h0,enthalpy_rate,efficiency,se_share,ae_rate,ae_efficiency,p_pee,e_pee"
        );
        assert_eq!(names(Channel::Protocol), "t,mode,cmd_length,cmd_force,load_velocity,q,u");
        let topics: Vec<&str> = schemas(Encoding::Json).iter().map(|s| s.topic).collect();
        assert_eq!(topics, TOPICS);
        assert_eq!(SAMPLED.map(|s| s.1.topic), SAMPLED_TOPICS);
        assert_eq!(SAMPLED.map(|s| s.0), Channel::ALL);
    }

    /// The JSON writer copies field names without escaping them.
    #[test]
    fn every_field_name_is_a_plain_identifier() {
        let sampled = Channel::ALL.iter().flat_map(|&c| sampled_fields(c)).map(|f| f.name);
        let names = sampled.chain(STEP.iter().map(|f| f.name)).chain(EVENT.iter().map(|f| f.name));
        for n in names {
            assert!(crate::mcap::json::plain_key(n), "{n:?}");
        }
    }

    #[test]
    fn method_names_match_the_core() {
        let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
        assert_eq!(names, METHOD_NAMES);
    }

    #[test]
    fn every_property_names_its_unit_and_optional_fields_are_not_required() {
        let state = sampled_fields(Channel::State);
        let s = schema("x", "y", &state);
        let props = s["properties"].as_object().unwrap();
        assert_eq!(props.len(), state.len());
        for (k, p) in props {
            let d = p["description"].as_str().unwrap();
            assert!(d.ends_with(']') && d.contains(" ["), "{k}: {d}");
        }
        assert_eq!(props["kappa_eff"]["type"], "number");
        assert_eq!(props["l_m"]["type"], "number");
        let required: Vec<&str> = s["required"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        assert!(required.contains(&"l_m") && !required.contains(&"kappa_eff"));
        assert_eq!(required.len(), state.len() - 1);
    }
}
