//! JSON Schema (draft 2020-12) of the scenario format, printed by `sedof schema`.
//!
//! The schema states every field the checker (`check.rs`) reads, with its unit, range,
//! default and the tag (`law`, `type`) that selects a variant. It is the format's
//! reference for editors and other tools; the checker stays the authority, because some
//! rules span several fields and JSON Schema cannot say them:
//!
//! * times of events (`activation.points`, `protocol.steps`, `protocol.release`, ...)
//!   must increase strictly and lie within `duration`;
//! * table abscissae must increase strictly, and SE and PEE table forces too;
//! * the PEE power law in Haeufle's form needs `stretch_rel > rest_length_rel`, and
//!   `l_opt` unless the force-length law is a bell curve;
//! * `muscle.parallel` and `muscle.serial_damping` exclude each other;
//! * the initial muscle length must exceed the SE slack length, `initial.l_se` must be
//!   below it, and `duration · output.rate` may give at most 2e8 samples;
//! * a gearing run may not lengthen at or beyond `B` of Eq. (14).
//!
//! Everything the schema rejects the checker rejects too (the fuzz test in
//! `tests/fuzz.rs` asserts this on mutated scenarios); the converse holds for every rule
//! but the cross-field ones above.

use serde_json::{json, Map, Value};

/// A numeric property: a description (with its unit) and range keywords.
fn num(description: &str, range: Value) -> Value {
    let mut m = Map::new();
    m.insert("type".into(), json!("number"));
    m.insert("description".into(), json!(description));
    if let Value::Object(r) = range {
        m.extend(r);
    }
    Value::Object(m)
}

/// `> 0`.
fn positive(description: &str) -> Value {
    num(description, json!({"exclusiveMinimum": 0}))
}

/// `>= 0`.
fn non_negative(description: &str) -> Value {
    num(description, json!({"minimum": 0}))
}

/// An object with a fixed set of properties and nothing else.
fn object(description: &str, properties: Value, required: &[&str]) -> Value {
    json!({
        "type": "object",
        "description": description,
        "properties": properties,
        "required": required,
        "additionalProperties": false,
    })
}

/// One variant of a tagged object: `tag_key` must equal `tag`.
fn variant(tag_key: &str, tag: &str, description: &str, mut properties: Value, required: &[&str]) -> Value {
    properties
        .as_object_mut()
        .expect("properties are an object")
        .insert(tag_key.into(), json!({"const": tag, "description": format!("Selects this variant: \"{tag}\".")}));
    let mut req = vec![tag_key];
    req.extend_from_slice(required);
    let mut v = object(description, properties, &req);
    v["title"] = json!(tag);
    v
}

/// An `[x, y]` pair of numbers.
fn pair(description: &str, x: Value, y: Value) -> Value {
    json!({
        "type": "array",
        "description": description,
        "prefixItems": [x, y],
        "items": false,
        "minItems": 2,
    })
}

/// Table points `[[x, y], ...]`, at least two, x strictly increasing (checker).
fn table_points(description: &str, x: Value, y: Value) -> Value {
    json!({
        "type": "array",
        "description": description,
        "minItems": 2,
        "items": pair("One point [x, y].", x, y),
    })
}

fn interpolation() -> Value {
    json!({
        "enum": ["cubic", "linear"],
        "default": "cubic",
        "description": "Interpolation between points: \"cubic\" (monotone Fritsch-Carlson Hermite pieces, no overshoot) or \"linear\".",
    })
}

/// A time signal in [0, 1]: a constant, or steps or ramps through `[t, value]` points.
fn signal(what: &str) -> Value {
    let points = json!({
        "type": "array",
        "minItems": 1,
        "description": format!("[t, {what}] points: t in s, >= 0, strictly increasing (checker), <= duration (checker); {what} dimensionless in [0, 1]."),
        "items": pair(
            "One point [t, value].",
            non_negative("Time in s."),
            num("Value, dimensionless.", json!({"minimum": 0, "maximum": 1})),
        ),
    });
    json!({
        "description": format!("The {what} signal, dimensionless in [0, 1]: a plain number for a constant, or an object tagged by `type`."),
        "oneOf": [
            num(&format!("Constant {what} for the whole run, dimensionless."), json!({"minimum": 0, "maximum": 1})),
            variant("type", "steps",
                "Piecewise constant: the value of the last point at or before t (the first value before the first point). Each point is an event: the run stops there and restarts after the jump (Appendix C loading and unloading).",
                json!({"points": points.clone()}), &["points"]),
            variant("type", "ramps",
                "Piecewise linear between the points, constant beyond the ends. Each point is a kink where the run restarts.",
                json!({"points": points}), &["points"]),
        ],
    })
}

fn force_length() -> Value {
    json!({
        "description": "Normalised force-length law f_L(l_AE) of the active element: F_AE = q · f_ae_max · f_L(l_AE) (under the gearing closure this is F_M,0, Eq. 6). Tagged by `law`; default plateau.",
        "default": {"law": "plateau"},
        "oneOf": [
            variant("law", "plateau", "f_L = 1: F_AE depends on q only (the paper's Section 2 setting).", json!({}), &[]),
            variant("law", "linear", "f_L = max(0, 1 + slope · (l_AE - l_ref)), a sloped law for the Appendix A study of the gearing ratio (Eq. A.2).",
                json!({
                    "slope": num("Slope of f_L in 1/m (any finite number; negative: force falls with length).", json!({})),
                    "l_ref": positive("Length where f_L = 1, in m."),
                }), &["slope", "l_ref"]),
            variant("law", "bell", "Asymmetric bell of Haeufle et al. (2014): f_L = exp(-|(l_AE / l_opt - 1) / width|^exponent), with its own width and exponent on the ascending (l_AE < l_opt) and descending limbs.",
                json!({
                    "l_opt": positive("Optimal AE length in m (f_L = 1 there)."),
                    "ascending": limb("Ascending limb (l_AE < l_opt)."),
                    "descending": limb("Descending limb (l_AE >= l_opt)."),
                }), &["l_opt", "ascending", "descending"]),
            variant("law", "table", "Interpolated [l_AE, f_L] points, held constant beyond the ends.",
                json!({
                    "points": table_points("[l_AE in m (> 0, strictly increasing: checker), f_L dimensionless (>= 0)] points, at least 2.",
                        positive("AE length in m."), non_negative("f_L, dimensionless.")),
                    "interpolation": interpolation(),
                }), &["points"]),
        ],
    })
}

fn limb(description: &str) -> Value {
    object(
        description,
        json!({
            "width": positive("Width of the limb, dimensionless (relative to l_opt)."),
            "exponent": positive("Exponent of the limb, dimensionless."),
        }),
        &["width", "exponent"],
    )
}

fn serial() -> Value {
    let first = pair(
        "The first point: [slack length in m (> 0), 0 N].",
        positive("Slack length in m."),
        json!({"const": 0, "description": "Force at the slack length: 0 N."}),
    );
    let rest = pair(
        "A point [l_SE in m, F_SE in N]; lengths and forces increase strictly (checker).",
        positive("SE length in m."),
        positive("SE force in N."),
    );
    json!({
        "description": "Serial elastic element law F_SE(l_SE), zero at and below its slack length, never negative. Tagged by `law`.",
        "oneOf": [
            variant("law", "linear", "F_SE = stiffness · (l_SE - slack_length) above slack.",
                json!({
                    "slack_length": positive("Slack length in m."),
                    "stiffness": positive("Stiffness in N/m."),
                }), &["slack_length", "stiffness"]),
            variant("law", "toe_linear", "Haeufle et al. (2014) SEE: with l_nll = (1 + du_nll) · slack_length and nu = du_nll / du_l, F = df0 · ((l - slack_length) / (l_nll - slack_length))^nu up to l_nll, then df0 + df0 / (du_l · slack_length) · (l - l_nll) (continuous slope).",
                json!({
                    "slack_length": positive("Slack length in m."),
                    "du_nll": positive("Relative stretch at the end of the non-linear toe, dimensionless."),
                    "du_l": positive("Relative stretch of the linear part per df0, dimensionless (sets the linear stiffness df0 / (du_l · slack_length))."),
                    "df0": positive("Force at the end of the toe, in N."),
                }), &["slack_length", "du_nll", "du_l", "df0"]),
            variant("law", "table", "Interpolated [l_SE, F_SE] points; the first has zero force and is the slack length; forces increase strictly so the law is invertible; beyond the last point the last slope continues.",
                json!({
                    "points": {
                        "type": "array",
                        "minItems": 2,
                        "description": "[l_SE in m, F_SE in N] points, at least 2: the first [slack_length, 0], then lengths and forces strictly increasing (checker).",
                        "prefixItems": [first],
                        "items": rest,
                    },
                    "interpolation": interpolation(),
                }), &["points"]),
        ],
    })
}

fn parallel() -> Value {
    let first = pair(
        "The first point: [slack length in m (> 0), 0 N].",
        positive("Slack length in m."),
        json!({"const": 0, "description": "Force at the slack length: 0 N."}),
    );
    let rest = pair(
        "A point [l_AE in m, F_PEE in N]; lengths and forces increase strictly (checker).",
        positive("AE length in m."),
        positive("PEE force in N."),
    );
    json!({
        "description": "Optional parallel elastic element F_PEE(l_AE) beside AE and PDE, in series with the SE (Haeufle et al. 2014): F_SE = F_AE + F_PDE + F_PEE. Zero at and below its slack length. Absent: none (the paper's model). Not with serial_damping. Tagged by `law`.",
        "oneOf": [
            variant("law", "linear", "F_PEE = stiffness · (l_AE - slack_length) above slack.",
                json!({
                    "slack_length": positive("Slack length in m."),
                    "stiffness": positive("Stiffness in N/m."),
                }), &["slack_length", "stiffness"]),
            variant("law", "power", "Haeufle et al. (2014): F_PEE = stiffness · (l_AE - slack_length)^exponent above slack (exponent 2.5 there).",
                json!({
                    "slack_length": positive("Slack length L_PEE,0 in m."),
                    "stiffness": positive("K_PEE in N/m^exponent."),
                    "exponent": num("Exponent nu, dimensionless, >= 1.", json!({"minimum": 1})),
                }), &["slack_length", "stiffness", "exponent"]),
            variant("law", "power", "The power law in Haeufle et al.'s (2014) own parameters (Table 1 there: rest_length_rel 0.9, exponent 2.5, force_rel 2 at stretch_rel 1.35): slack_length = rest_length_rel · l_opt, stiffness = force_rel · f_ae_max / (l_opt · (stretch_rel - rest_length_rel))^exponent. Not together with slack_length or stiffness; stretch_rel must exceed rest_length_rel (checker).",
                json!({
                    "rest_length_rel": positive("Rest (slack) length of the PEE over l_opt (Haeufle's L_PEE,0), dimensionless."),
                    "exponent": num("Exponent nu_PEE, dimensionless, >= 1.", json!({"minimum": 1})),
                    "force_rel": positive("Force over f_ae_max reached at stretch_rel (Haeufle's F_PEE), dimensionless."),
                    "stretch_rel": positive("AE length over l_opt at which the force is force_rel · f_ae_max (Haeufle: 1 + ΔW_limb,des), dimensionless, > rest_length_rel (checker)."),
                    "l_opt": positive("Optimal AE length in m; default the bell force-length curve's l_opt (required with any other force-length law)."),
                }), &["rest_length_rel", "exponent", "force_rel", "stretch_rel"]),
            variant("law", "exponential", "Thelen (2003): F_PEE = force_at_strain · (exp(shape · e) - 1) / (exp(shape) - 1) with e = (l_AE - slack_length) / (strain · slack_length), above slack (Thelen 2003 and OpenSim's Thelen2003Muscle: strain 0.6, shape 5).",
                json!({
                    "slack_length": positive("Slack length in m."),
                    "force_at_strain": positive("Force in N at the strain `strain`."),
                    "strain": positive("Strain (l_AE - slack_length) / slack_length at which the force is force_at_strain, dimensionless."),
                    "shape": positive("Shape factor k_PE, dimensionless."),
                }), &["slack_length", "force_at_strain", "strain", "shape"]),
            variant("law", "table", "Interpolated [l_AE, F_PEE] points; the first has zero force and is the slack length; forces increase strictly; beyond the last point the last slope continues.",
                json!({
                    "points": {
                        "type": "array",
                        "minItems": 2,
                        "description": "[l_AE in m, F_PEE in N] points, at least 2: the first [slack_length, 0], then lengths and forces strictly increasing (checker).",
                        "prefixItems": [first],
                        "items": rest,
                    },
                    "interpolation": interpolation(),
                }), &["points"]),
        ],
    })
}

fn closure() -> Value {
    json!({
        "description": "Closure of the internal degree of freedom l_SE. Tagged by `type`; default equilibrium.",
        "default": {"type": "equilibrium"},
        "oneOf": [
            variant("type", "equilibrium", "Eq. (C.1): force equilibrium F_SE = F_AE + F_PDE with an elastic SE; the gearing ratio kappa_eff is emergent.", json!({}), &[]),
            variant("type", "gearing", "The paper's ansatz (Eqs. 6-9): dl_SE/dt = kappa · dl_M/dt; F_M is algebraic (Eq. 9 for a given velocity, Eq. 11 for a given force). Length steps are not allowed, and lengthening at or beyond B (Eq. 14) is rejected (checker).",
                json!({"kappa": num("Gearing ratio (dl_SE/dt) / (dl_M/dt), dimensionless, in [0, 1).", json!({"minimum": 0, "exclusiveMaximum": 1}))}),
                &["kappa"]),
        ],
    })
}

fn muscle() -> Value {
    let mut m = object(
        "The three-element muscle: active element (AE), parallel damper (PDE, Eq. 4) and serial elastic element (SE).",
        json!({
            "f_ae_max": positive("Maximum isometric AE force F_AE,max in N."),
            "d_pde_max": positive("Maximum PDE damping D_PDE,max in N·s/m (Eq. 4)."),
            "r_pde": num("R_PDE of Eq. (4), dimensionless: d_PDE = D_PDE,max · ((1 - R_PDE) · F / F_AE,max + R_PDE). In (0, 1) for the equilibrium closure (R_PDE = 0 with a slack SE divides by zero in Eq. C.1); in [0, 1) for the gearing closure.",
                json!({"minimum": 0, "exclusiveMaximum": 1})),
            "force_length": force_length(),
            "serial": serial(),
            "closure": closure(),
            "serial_damping": object(
                "Optional serial damping element parallel to the SE (the paper's Section 4.1 proposal), d_SE = d_se_max · ((1 - r_se) · F_AE / F_AE,max + r_se). Equilibrium closure only; no length steps with it.",
                json!({
                    "d_se_max": positive("Maximum serial damping in N·s/m."),
                    "r_se": num("Force-independent fraction r_se, dimensionless, in (0, 1].", json!({"exclusiveMinimum": 0, "maximum": 1})),
                }),
                &["d_se_max", "r_se"],
            ),
            "parallel": parallel(),
            "eccentric": object(
                "Optional bounded eccentric branch (issue 22, after Haeufle et al. 2014): while the AE lengthens the PDE uses d_ecc = max(slope_ratio · d_PDE(F_AE) · (1 - (G - F_AE) / ((force_ratio - 1) · F_AE)), damping_floor · d_pde_max), G the force of AE and PDE, so the steady lengthening force tends to force_ratio · F_AE and stays finite at every speed. `{}` selects Haeufle's values. Equilibrium closure without serial damping only.",
                json!({
                    "force_ratio": num("Plateau of the lengthening force over the isometric force, F_e, dimensionless, > 1; default 1.5.", json!({"exclusiveMinimum": 1})),
                    "slope_ratio": positive("Slope of the force-velocity curve just above v = 0 over the slope just below it, S_e, dimensionless; default 2."),
                    "damping_floor": num("Least damping of a lengthening AE relative to d_pde_max, dimensionless, in (0, 1); default 0.001.", json!({"exclusiveMinimum": 0, "exclusiveMaximum": 1})),
                }),
                &[],
            ),
            "c_h0": non_negative("Maintenance-heat coefficient c_h0 of Eq. (22), dimensionless; default (kappa/(1-kappa))² under gearing (kappa > 0), (r_pde/(1-r_pde))² under the equilibrium closure (Eqs. 23-25)."),
        }),
        &["f_ae_max", "d_pde_max", "r_pde", "serial"],
    );
    // R_PDE = 0 is allowed only under the gearing closure; serial damping only without it.
    m["allOf"] = json!([
        {
            "if": {"properties": {"closure": {"properties": {"type": {"const": "gearing"}}, "required": ["type"]}}, "required": ["closure"]},
            "then": {"not": {"required": ["serial_damping"]}},
            "else": {"properties": {"r_pde": {"exclusiveMinimum": 0}}},
        }
    ]);
    m
}

fn activation_dynamics() -> Value {
    json!({
        "description": "Activation dynamics turning `excitation` u(t) into activation q (extra states). Tagged by `type`.",
        "oneOf": [
            variant("type", "first_order", "dq/dt = (u' - q) · (u / tau_act + (1 - u) / tau_deact) with target u' = max(u, q_min).",
                json!({
                    "tau_act": positive("Activation time constant in s (at u = 1)."),
                    "tau_deact": positive("Deactivation time constant in s (at u = 0)."),
                    "q_min": num("Minimum activation, dimensionless, in [0, 1); default 0.", json!({"minimum": 0, "exclusiveMaximum": 1, "default": 0})),
                    "initial": num("Activation at t = 0, dimensionless, in [0, 1]; default: the steady state of the initial excitation.", json!({"minimum": 0, "maximum": 1})),
                }), &["tau_act", "tau_deact"]),
            variant("type", "hatze", "Hatze (1977) as in Haeufle et al. (2014): dgamma/dt = m · (u - gamma), q = (q0 + (rho · gamma)^nu) / (1 + (rho · gamma)^nu), rho = c · eta · (k - 1) / (k - l_AE / l_opt) · l_AE / l_opt (needs l_AE / l_opt < k). Defaults are Haeufle et al.'s values. gamma starts at its steady state.",
                json!({
                    "m": num("Rate constant m in 1/s; default 11.3.", json!({"exclusiveMinimum": 0, "default": 11.3})),
                    "c": num("c in mol/l; default 1.37e-4.", json!({"exclusiveMinimum": 0, "default": 1.37e-4})),
                    "eta": num("eta in l/mol; default 5.27e4.", json!({"exclusiveMinimum": 0, "default": 5.27e4})),
                    "k": num("k, dimensionless, > 1; default 2.9.", json!({"exclusiveMinimum": 1, "default": 2.9})),
                    "q0": num("Resting activation q0, dimensionless, in [0, 1); default 0.005.", json!({"minimum": 0, "exclusiveMaximum": 1, "default": 0.005})),
                    "nu": num("Exponent nu, dimensionless; default 3.", json!({"exclusiveMinimum": 0, "default": 3})),
                    "l_opt": positive("Optimal AE length in m for the length dependence; default: muscle.force_length.l_opt of a bell law (required otherwise: checker)."),
                }), &[]),
        ],
    })
}

fn protocol() -> Value {
    let length = || {
        positive(
            "Muscle length l_M in m at t = 0 (held until the first event); must exceed the SE slack length (checker).",
        )
    };
    let time = |what: &str| non_negative(&format!("{what} in s, >= 0 and <= duration (checker)."));
    json!({
        "description": "What drives the outer end of the muscle. Tagged by `type`. Every discontinuity is an event: the run stops there, applies the jump and restarts.",
        "oneOf": [
            variant("type", "isometric", "Fixed muscle length.", json!({"length": length()}), &["length"]),
            variant("type", "isovelocity", "Hold `length`, from `start` move at `velocity` until `stop` (or the end), then hold. The length must stay > 0 (checker).",
                json!({
                    "length": length(),
                    "start": time("Ramp start"),
                    "velocity": num("Ramp velocity dl_M/dt in m/s (negative = shortening). Under the gearing closure it must stay below B of Eq. (14) (checker).", json!({})),
                    "stop": time("Ramp end (> start; default: the end of the run)"),
                }), &["length", "start", "velocity"]),
            variant("type", "length_steps", "Instantaneous length steps from `length`; the SE takes each step whole (the PDE cannot move in zero time), then relaxes. Not with the gearing closure or serial damping.",
                json!({
                    "length": length(),
                    "steps": {
                        "type": "array",
                        "minItems": 1,
                        "description": "[t in s, delta in m] steps: t >= 0, strictly increasing, <= duration; the length must stay > 0 (checker).",
                        "items": pair("One step [t, delta].", non_negative("Step time in s."), num("Length change in m.", json!({}))),
                    },
                }), &["length", "steps"]),
            variant("type", "length_table", "Piecewise-linear muscle length through [t, l_M] points, held after the last one.",
                json!({
                    "points": {
                        "type": "array",
                        "minItems": 1,
                        "description": "[t in s, l_M in m] points: the first at t = 0, times strictly increasing and <= duration, lengths > 0 (checker).",
                        "items": pair("One point [t, l_M].", non_negative("Time in s."), positive("Muscle length in m.")),
                    },
                }), &["points"]),
            variant("type", "isotonic", "Ideal force clamp: hold `length`, then at `release` clamp F_M to `force`; l_SE jumps to F_SE^-1(force) (quick-release recoil).",
                json!({
                    "length": length(),
                    "release": time("Release time"),
                    "force": non_negative("Clamp force F_M in N."),
                }), &["length", "release", "force"]),
            variant("type", "inertial", "Quick release against a hanging mass: hold `length`, at `release` the mass hangs free under gravity: m · d²l_M/dt² = m · g - F_M.",
                json!({
                    "length": length(),
                    "release": time("Release time"),
                    "mass": positive("Load mass in kg."),
                    "gravity": num("Gravitational acceleration in m/s² (pulls the muscle longer); default 9.81.", json!({"minimum": 0, "default": 9.81})),
                }), &["length", "release", "mass"]),
        ],
    })
}

/// The scenario JSON Schema.
pub fn schema() -> Value {
    let d = super::SolverOptions::default();
    let methods: Vec<&str> = super::Method::ALL.iter().map(|m| m.name()).collect();
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://sedof.invalid/scenario.schema.json",
        "title": "sedof scenario",
        "description": "A sedof run: one muscle (Günther & Schmitt's three-element model), its activation and the protocol driving its outer end. SI units throughout (m, s, N, N·s/m, kg). Tension is positive; shortening velocities are negative.",
        "type": "object",
        "additionalProperties": false,
        "required": ["name", "duration", "muscle", "protocol"],
        "properties": {
            "name": {
                "type": "string",
                "description": "Short name of the run; names output files. Letters, digits, '-', '_' and '.', not starting with '.'.",
                "pattern": "^[A-Za-z0-9_-][A-Za-z0-9._-]*$",
            },
            "description": {"type": "string", "description": "Free text."},
            "duration": positive("Length of the run in s."),
            "muscle": muscle(),
            "activation": signal("activation"),
            "excitation": signal("excitation"),
            "activation_dynamics": activation_dynamics(),
            "protocol": protocol(),
            "initial": object("Initial state; absent: isometric equilibrium F_SE(l_SE) = F_AE(q, l_M - l_SE) at the initial length and activation (at q = 0: the slack length).",
                json!({"l_se": positive("Initial SE length in m; must be below the initial muscle length (checker).")}), &[]),
            "solver": object("Integrator settings.",
                json!({
                    "method": {"enum": methods, "default": d.method.name(),
                        "description": "auto: dopri5, switching to bdf where dopri5 reports stiffness; dopri5 (ode_solvers); bdf, esdirk34, tr_bdf2, tsit45 (diffsol)."},
                    "rtol": num(&format!("Relative tolerance, dimensionless, in [1e-14, 1); default {:e}.", d.rtol), json!({"minimum": 1e-14, "exclusiveMaximum": 1, "default": d.rtol})),
                    "atol": num(&format!("Absolute tolerance in state units (m, m/s, J); default {:e}.", d.atol), json!({"exclusiveMinimum": 0, "default": d.atol})),
                    "max_steps": {"type": "integer", "minimum": 1, "default": d.max_steps,
                        "description": "Budget of accepted plus rejected steps for the whole run; the run stops with exit 3 when it is used up."},
                    "max_wall_time": positive("Wall-clock budget in s; the run stops with exit 3 when it is used up. Default: none."),
                }), &[]),
            "output": object("Output settings.",
                json!({"rate": num("Output rate in 1/s: samples per second of the uniform output grid (floor(duration · rate) + 1 samples, at most 2e8: checker); default 10000.",
                    json!({"exclusiveMinimum": 0, "default": 10000}))}), &[]),
        },
        // Either a prescribed activation, or an excitation through activation dynamics.
        "oneOf": [
            {
                "title": "prescribed activation",
                "required": ["activation"],
                "not": {"anyOf": [{"required": ["excitation"]}, {"required": ["activation_dynamics"]}]},
            },
            {
                "title": "excitation through activation dynamics",
                "required": ["excitation", "activation_dynamics"],
                "not": {"required": ["activation"]},
            },
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every property of every object says what it is (and, for numbers, its unit or
    /// that it is dimensionless).
    fn walk(v: &Value, path: &str, missing: &mut Vec<String>) {
        if let Some(props) = v.get("properties").and_then(Value::as_object) {
            assert_eq!(v.get("additionalProperties"), Some(&json!(false)), "{path} must forbid unknown fields");
            for (k, p) in props {
                let here = format!("{path}.{k}");
                let desc = p.get("description").and_then(Value::as_str).unwrap_or("");
                if desc.is_empty() {
                    missing.push(format!("{here}: no description"));
                } else if p.get("type") == Some(&json!("number"))
                    && !["in m", "in s", "in N", "in kg", "dimensionless", "in 1/", "in mol", "in l/mol", "m/s"]
                        .iter()
                        .any(|u| desc.contains(u))
                {
                    missing.push(format!("{here}: no unit in {desc:?}"));
                }
                walk(p, &here, missing);
            }
        }
        for key in ["oneOf", "prefixItems", "allOf"] {
            if let Some(items) = v.get(key).and_then(Value::as_array) {
                for (i, item) in items.iter().enumerate() {
                    walk(item, &format!("{path}/{key}{i}"), missing);
                }
            }
        }
        if let Some(items) = v.get("items") {
            walk(items, &format!("{path}[]"), missing);
        }
    }

    #[test]
    fn every_property_has_a_description_with_its_unit() {
        let mut missing = Vec::new();
        walk(&schema(), "", &mut missing);
        assert!(missing.is_empty(), "{missing:#?}");
    }

    #[test]
    fn lists_every_solver_method() {
        let s = schema();
        let methods = s["properties"]["solver"]["properties"]["method"]["enum"].as_array().unwrap();
        assert_eq!(methods.len(), super::super::Method::ALL.len());
    }
}
