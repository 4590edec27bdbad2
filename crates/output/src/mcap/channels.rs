//! The six channels: one table of fields per channel drives both its JSON Schema and the
//! writing of its messages, so the two cannot drift apart.
//!
//! Quantities and their equations (seed paper, Günther & Schmitt): lengths and velocities
//! of the three-element model (Fig. 1), `F_PDE = d_PDE · dl_AE/dt` with `d_PDE` of Eq. (4),
//! the emergent gearing ratio `kappa_eff = (dl_SE/dt)/(dl_M/dt)` (the quantity Eq. 8 holds
//! fixed), powers and the energy balance of Section 3.2, the enthalpy rate of Eq. (20),
//! the efficiency of Eq. (21) and the maintenance heat of Eq. (22).

#[cfg(test)]
use super::json::Obj;
use sedof_core::integrate::StepRecord;
use sedof_core::problem::{Event, EventKind, Sample};

use serde_json::{json, Map, Value};

/// How a field's value is read and typed.
pub(crate) enum Get<T> {
    /// Always a finite number.
    Num(fn(&T) -> f64),
    /// A number, left out of the message where undefined.
    Opt(fn(&T) -> Option<f64>),
    /// A non-negative integer.
    Int(fn(&T) -> u64),
    /// A boolean.
    Bool(fn(&T) -> bool),
    /// A string, with its allowed values (empty: any).
    Str(fn(&T) -> &'static str, &'static [&'static str]),
}

/// One property of a channel's messages.
pub(crate) struct Field<T> {
    pub(crate) name: &'static str,
    pub(crate) unit: &'static str,
    pub(crate) doc: &'static str,
    pub(crate) get: Get<T>,
}

const fn f<T>(name: &'static str, unit: &'static str, doc: &'static str, get: Get<T>) -> Field<T> {
    Field { name, unit, doc, get }
}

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

/// Topic names, in the order the channels are created.
pub const TOPICS: [&str; 6] =
    ["/muscle/state", "/muscle/forces", "/muscle/energy", "/protocol", "/solver/step", "/events"];

/// Topics with one message per output grid point.
pub const SAMPLED_TOPICS: [&str; 4] = ["/muscle/state", "/muscle/forces", "/muscle/energy", "/protocol"];

pub(crate) const STATE: &[Field<Sample>] = &[
    f("t", "s", "Simulation time", Get::Num(|s| s.s.t)),
    f("q", "1", "Activation q in [0, 1]", Get::Num(|s| s.s.q)),
    f("u", "1", "Input signal: neural excitation u with activation dynamics, else equal to q", Get::Num(|s| s.s.u)),
    f("l_m", "m", "Muscle length l_M (outer end)", Get::Num(|s| s.s.l_m)),
    f("l_se", "m", "Serial elastic element length l_SE", Get::Num(|s| s.s.l_se)),
    f("l_ae", "m", "Active element (= parallel damper) length l_AE = l_M - l_SE", Get::Num(|s| s.s.l_ae)),
    f("v_m", "m/s", "Muscle velocity dl_M/dt (shortening negative)", Get::Num(|s| s.s.v_m)),
    f("v_se", "m/s", "SE velocity dl_SE/dt", Get::Num(|s| s.s.v_se)),
    f("v_ae", "m/s", "AE velocity dl_AE/dt", Get::Num(|s| s.s.v_ae)),
    f("a_m", "m/s^2", "Muscle acceleration d2l_M/dt2 (inertial phases, else 0)", Get::Num(|s| s.s.a_m)),
    f(
        "kappa_eff",
        "1",
        "Emergent gearing ratio (dl_SE/dt)/(dl_M/dt), cf. Eq. 8; absent while |dl_M/dt| < 1e-9 m/s",
        Get::Opt(|s| s.kappa_eff),
    ),
];

pub(crate) const FORCES: &[Field<Sample>] = &[
    f("t", "s", "Simulation time", Get::Num(|s| s.s.t)),
    f("f_m", "N", "Muscle force F_M at the outer end", Get::Num(|s| s.s.f_m)),
    f("f_se", "N", "Elastic force of the serial element F_SE(l_SE)", Get::Num(|s| s.s.f_se)),
    f("f_ae", "N", "Active element force F_AE", Get::Num(|s| s.s.f_ae)),
    f("f_m0", "N", "Isometric force F_M,0 = q * F_AE,max * f_L(l_AE)", Get::Num(|s| s.s.f_m0)),
    f("f_pde", "N", "Parallel damper force F_PDE = d_PDE * dl_AE/dt", Get::Num(|s| s.s.f_pde)),
    f("d_pde", "N*s/m", "Parallel damper coefficient d_PDE(F_M) of Eq. 4", Get::Num(|s| s.s.d_pde)),
    f("f_sde", "N", "Serial damper force (0 without a serial damper)", Get::Num(|s| s.s.f_sde)),
    f("d_se", "N*s/m", "Serial damper coefficient (0 without a serial damper)", Get::Num(|s| s.s.d_se)),
];

pub(crate) const ENERGY: &[Field<Sample>] = &[
    f("t", "s", "Simulation time", Get::Num(|s| s.s.t)),
    f("p_m", "W", "Power into the muscle P_M = F_M * dl_M/dt", Get::Num(|s| s.p_m)),
    f("p_ae", "W", "Active element power P_AE = F_AE * dl_AE/dt", Get::Num(|s| s.p_ae)),
    f(
        "p_pde",
        "W",
        "Power dissipated in the parallel damper d_PDE * (dl_AE/dt)^2 (shortening heat rate h)",
        Get::Num(|s| s.p_pde),
    ),
    f("p_se", "W", "Serial element power F_SE * dl_SE/dt (under gearing F_M * dl_SE/dt)", Get::Num(|s| s.p_se)),
    f("p_sde", "W", "Power dissipated in the serial damper", Get::Num(|s| s.p_sde)),
    f("e_se", "J", "Energy stored in the serial element", Get::Num(|s| s.e_se)),
    f("w_m", "J", "Work done on the muscle W_M, running integral of P_M plus work at events", Get::Num(|s| s.w_m)),
    f("w_ae", "J", "Running integral of P_AE, W_AE", Get::Num(|s| s.w_ae)),
    f("q_pde", "J", "Heat dissipated in the parallel damper so far, Q_PDE", Get::Num(|s| s.q_pde)),
    f("q_sde", "J", "Heat dissipated in the serial damper so far, Q_SDE", Get::Num(|s| s.q_sde)),
    f("q_events", "J", "Energy lost at events so far", Get::Num(|s| s.q_events)),
    f(
        "residual",
        "J",
        "Energy-balance residual W_M - (W_AE + Q_PDE + Q_SDE + (E_SE - E_SE(0)) + Q_events); 0 up to solver error",
        Get::Num(|s| s.residual),
    ),
    f("h0", "W", "Maintenance heat rate h_0 (Eq. 22) scaled by q * f_L(l_AE)", Get::Num(|s| s.h0)),
    f("enthalpy_rate", "W", "Enthalpy rate H = -F_M * dl_M/dt + h + h_0 (Eq. 20)", Get::Num(|s| s.enthalpy_rate)),
    f(
        "efficiency",
        "1",
        "Mechanical efficiency -F_M * dl_M/dt / H (Eq. 21); absent unless the muscle shortens and does work",
        Get::Opt(|s| s.efficiency),
    ),
    f(
        "se_share",
        "1",
        "Share of the muscle power taken by the SE, P_SE / P_M (Section 3.3); absent where |P_M| is negligible",
        Get::Opt(|s| s.se_share),
    ),
    f(
        "ae_rate",
        "W",
        "AE-side energy rate H_AE = -F_AE * dl_AE/dt + h_0 = H + P_SE: what the active element turns over, without the SE's storage or recoil (equals H at an equilibrium-closure steady state)",
        Get::Num(|s| s.ae_rate),
    ),
    f(
        "ae_efficiency",
        "1",
        "AE-side efficiency -F_M * dl_AE/dt / H_AE (work the contractile side delivers into the SE); absent unless that work is positive",
        Get::Opt(|s| s.ae_efficiency),
    ),
];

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

pub(crate) const PROTOCOL: &[Field<Sample>] = &[
    f("t", "s", "Simulation time", Get::Num(|s| s.s.t)),
    f(
        "mode",
        "1",
        "What holds the outer end: kinematic (commanded length), force_clamp (commanded force) or inertial (free mass)",
        Get::Str(mode, &["kinematic", "force_clamp", "inertial"]),
    ),
    f("cmd_length", "m", "Commanded muscle length (kinematic phases, else absent)", Get::Opt(|s| s.cmd_length)),
    f("cmd_force", "N", "Commanded force (force-clamp phases, else absent)", Get::Opt(|s| s.cmd_force)),
    f(
        "load_velocity",
        "m/s",
        "Velocity of the load (inertial phases after release, else absent)",
        Get::Opt(|s| s.load_velocity),
    ),
    f("q", "1", "Activation q in [0, 1]", Get::Num(|s| s.s.q)),
    f("u", "1", "Input signal: neural excitation u with activation dynamics, else equal to q", Get::Num(|s| s.s.u)),
];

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

    /// The sampled channels and the CSV take their units from one table
    /// (`sedof_core::problem::QUANTITIES`): every field named there has its unit here.
    #[test]
    fn sampled_fields_carry_the_units_of_the_quantity_table() {
        let mut checked = 0;
        for fields in [STATE, FORCES, ENERGY, PROTOCOL] {
            for fd in fields {
                if let Some(unit) = sedof_core::problem::quantity_unit(fd.name) {
                    assert_eq!(fd.unit, unit, "{}", fd.name);
                    checked += 1;
                }
            }
        }
        assert!(checked >= 36, "{checked} fields checked");
    }

    /// The JSON writer copies field names without escaping them.
    #[test]
    fn every_field_name_is_a_plain_identifier() {
        let names = STATE
            .iter()
            .map(|f| f.name)
            .chain(FORCES.iter().map(|f| f.name))
            .chain(ENERGY.iter().map(|f| f.name))
            .chain(PROTOCOL.iter().map(|f| f.name))
            .chain(STEP.iter().map(|f| f.name))
            .chain(EVENT.iter().map(|f| f.name));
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
        let s = schema("x", "y", STATE);
        let props = s["properties"].as_object().unwrap();
        assert_eq!(props.len(), STATE.len());
        for (k, p) in props {
            let d = p["description"].as_str().unwrap();
            assert!(d.ends_with(']') && d.contains(" ["), "{k}: {d}");
        }
        assert_eq!(props["kappa_eff"]["type"], "number");
        assert_eq!(props["l_m"]["type"], "number");
        let required: Vec<&str> = s["required"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        assert!(required.contains(&"l_m") && !required.contains(&"kappa_eff"));
        assert_eq!(required.len(), STATE.len() - 1);
    }
}
