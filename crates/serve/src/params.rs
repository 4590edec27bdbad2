//! The scenario as Foxglove parameters: every numeric leaf of the resolved scenario JSON
//! (`duration`, `muscle.f_ae_max`, `muscle.serial.stiffness`, `activation`,
//! `protocol.release`, array items as `activation.points.1.0`, ...), named by the dotted
//! path `sedof run --set` takes, and the way back: values set by a client are put at
//! those paths and the whole scenario goes through the checker again.
//!
//! A field left at its default is not in the resolved JSON and so not listed; setting it
//! by name works as `--set` does (the checker names an unknown field).

use foxglove::websocket::{Parameter, ParameterValue};
use sedof_core::scenario::{set, Scenario, ScenarioError};
use serde_json::{Number, Value};

/// A numeric leaf: its dotted path and value.
#[derive(Debug, Clone, PartialEq)]
pub struct Leaf {
    /// Dotted path, as `--set` takes it.
    pub path: String,
    /// The JSON number.
    pub value: Number,
}

/// Every numeric leaf of `v`, depth first, keys in alphabetical order (the order of
/// `serde_json`'s maps; the Parameters panel lists them so).
pub fn leaves(v: &Value) -> Vec<Leaf> {
    let mut out = Vec::new();
    walk(v, "", &mut out);
    out
}

fn walk(v: &Value, path: &str, out: &mut Vec<Leaf>) {
    let join = |key: &str| if path.is_empty() { key.to_string() } else { format!("{path}.{key}") };
    match v {
        Value::Number(n) => out.push(Leaf { path: path.to_string(), value: n.clone() }),
        Value::Object(map) => map.iter().for_each(|(k, x)| walk(x, &join(k), out)),
        Value::Array(items) => items.iter().enumerate().for_each(|(i, x)| walk(x, &join(&i.to_string()), out)),
        Value::Null | Value::Bool(_) | Value::String(_) => {}
    }
}

/// A leaf as a parameter: integers (counts, budgets) as `integer`, the rest `float64`.
pub fn parameter(leaf: &Leaf) -> Parameter {
    match leaf.value.as_i64() {
        Some(i) if !leaf.value.is_f64() => Parameter::integer(&leaf.path, i),
        _ => Parameter::float64(&leaf.path, leaf.value.as_f64().unwrap_or(f64::NAN)),
    }
}

/// The parameters of `scenario` named in `names` (all of them when `names` is empty),
/// in the order of [`leaves`]; names that are no numeric leaf are left out.
pub fn parameters(scenario: &Scenario, names: &[String]) -> Vec<Parameter> {
    leaves(scenario.resolved()).iter().filter(|l| names.is_empty() || names.contains(&l.path)).map(parameter).collect()
}

/// Solver budgets a client may set, capped by the server's own options: a value above
/// a cap is refused (a scenario file given to the server at start is not capped; the
/// server's wall and byte limits still hold for it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Caps {
    /// The most `solver.max_steps` a client may ask for (`--max-steps`).
    pub max_steps: u64,
    /// The most `solver.max_wall_time` a client may ask for, in s (`--max-run-seconds`).
    pub max_wall_s: f64,
}

impl Caps {
    /// No cap.
    pub const NONE: Caps = Caps { max_steps: u64::MAX, max_wall_s: f64::INFINITY };
}

/// The scenario checker's problems as one short line (`muscle.f_ae_max = -5: must be >
/// 0; duration = 0: must be > 0`): an app shows it as an alert's title, where the
/// checker's heading and indented list would be cut before the first problem.
pub fn short(e: &ScenarioError) -> String {
    match e {
        ScenarioError::Invalid(issues) => issues.iter().map(ToString::to_string).collect::<Vec<_>>().join("; "),
        other => other.to_string(),
    }
}

/// `scenario` with the client's values put at their paths, checked again by the
/// scenario checker, then against `caps`. The error is the message to show (the
/// checker's problems in one line, or why a value is not a number or over a cap).
pub fn apply(scenario: &Scenario, params: &[Parameter], caps: Caps) -> Result<Scenario, String> {
    if params.is_empty() {
        return Err("no parameter to set".into());
    }
    let mut v = scenario.resolved().clone();
    for p in params {
        let number = match &p.value {
            Some(ParameterValue::Float64(x)) => {
                Number::from_f64(*x).ok_or_else(|| format!("{} = {x}: must be a finite number", p.name))?
            }
            Some(ParameterValue::Integer(i)) => Number::from(*i),
            Some(other) => return Err(format!("{} = {other:?}: must be a number", p.name)),
            None => return Err(format!("{}: no value given (a scenario field cannot be unset here)", p.name)),
        };
        set::put(&mut v, &p.name, Value::Number(number)).map_err(|e| e.to_string())?;
    }
    let checked = Scenario::from_value(&v).map_err(|e| short(&e))?;
    let given = |name: &str| params.iter().find(|p| p.name == name).and_then(|p| p.value.as_ref());
    let solver = checked.solver();
    if let Some(x) = given("solver.max_steps") {
        if solver.max_steps > caps.max_steps {
            return Err(format!(
                "solver.max_steps = {}: this server allows at most {} (sedof serve --max-steps)",
                show(x),
                caps.max_steps
            ));
        }
    }
    if let (Some(x), Some(wall)) = (given("solver.max_wall_time"), solver.max_wall_time) {
        if wall > caps.max_wall_s {
            return Err(format!(
                "solver.max_wall_time = {}: this server allows at most {} s (sedof serve --max-run-seconds)",
                show(x),
                caps.max_wall_s
            ));
        }
    }
    Ok(checked)
}

/// A parameter value as the client gave it.
fn show(v: &ParameterValue) -> String {
    match v {
        ParameterValue::Float64(x) => sedof_output::shortest(*x),
        ParameterValue::Integer(i) => i.to_string(),
        other => format!("{other:?}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario() -> Scenario {
        Scenario::from_json(include_str!("../../../scenarios/quick-release.json")).unwrap()
    }

    #[test]
    fn every_numeric_leaf_is_a_parameter_named_as_set_takes_it() {
        let all = parameters(&scenario(), &[]);
        let names: Vec<&str> = all.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "activation",
                "duration",
                "muscle.d_pde_max",
                "muscle.f_ae_max",
                "muscle.r_pde",
                "muscle.serial.slack_length",
                "muscle.serial.stiffness",
                "protocol.length",
                "protocol.mass",
                "protocol.release"
            ]
        );
        assert_eq!(all[3].value, Some(ParameterValue::Float64(30.0)));
        let one = parameters(&scenario(), &["muscle.r_pde".to_string(), "nope".to_string()]);
        assert_eq!(one, [Parameter::float64("muscle.r_pde", 0.2)]);
        // The same path through `--set` gives the same scenario.
        let a = apply(&scenario(), &[Parameter::float64("muscle.f_ae_max", 40.0)], Caps::NONE).unwrap();
        let b = scenario().with_sets(&["muscle.f_ae_max=40.0"]).unwrap();
        assert_eq!(a.resolved(), b.resolved());
        assert_eq!(a.muscle().f_ae_max, 40.0);
    }

    #[test]
    fn arrays_are_indexed_and_integers_stay_integers() {
        let v: Value = serde_json::from_str(r#"{"n": 3, "s": "x", "a": {"points": [[0, 0.5], [1.5, 2]]}}"#).unwrap();
        let ps: Vec<Parameter> = leaves(&v).iter().map(parameter).collect();
        assert_eq!(
            ps,
            [
                Parameter::integer("a.points.0.0", 0),
                Parameter::float64("a.points.0.1", 0.5),
                Parameter::float64("a.points.1.0", 1.5),
                Parameter::integer("a.points.1.1", 2),
                Parameter::integer("n", 3),
            ]
        );
    }

    #[test]
    fn a_bad_value_gets_the_checkers_message_and_no_number_is_refused() {
        let e = apply(&scenario(), &[Parameter::float64("muscle.f_ae_max", -5.0)], Caps::NONE).unwrap_err();
        assert!(e.contains("muscle.f_ae_max") && e.contains("-5"), "{e}");
        let e = apply(&scenario(), &[Parameter::string("duration", "long")], Caps::NONE).unwrap_err();
        assert!(e.contains("duration") && e.contains("must be a number"), "{e}");
        let e = apply(&scenario(), &[Parameter::empty("duration")], Caps::NONE).unwrap_err();
        assert!(e.contains("no value"), "{e}");
        let e = apply(&scenario(), &[Parameter::float64("muscle.no_such_field", 1.0)], Caps::NONE).unwrap_err();
        assert!(e.contains("no_such_field"), "{e}");
    }
    #[test]
    fn the_message_is_the_checkers_problems_in_one_line_and_budgets_are_capped() {
        let e = apply(&scenario(), &[Parameter::float64("muscle.f_ae_max", -5.0)], Caps::NONE).unwrap_err();
        let checker = scenario().with("muscle.f_ae_max", -5.0).unwrap_err();
        let ScenarioError::Invalid(issues) = &checker else { panic!("{checker}") };
        assert_eq!(e, issues[0].to_string(), "the checker's own words, without its heading");
        assert!(e.starts_with("muscle.f_ae_max = -5") && !e.contains('\n'), "{e}");
        let two = [Parameter::float64("muscle.f_ae_max", -5.0), Parameter::float64("duration", -1.0)];
        let e = apply(&scenario(), &two, Caps::NONE).unwrap_err();
        assert_eq!(e.matches("; ").count(), 1, "{e}");
        let caps = Caps { max_steps: 1000, max_wall_s: 10.0 };
        let e =
            apply(&scenario(), &[Parameter::integer("solver.max_steps", 9_000_000_000_000_000_000)], caps).unwrap_err();
        assert_eq!(
            e,
            "solver.max_steps = 9000000000000000000: this server allows at most 1000 (sedof serve --max-steps)"
        );
        let e = apply(&scenario(), &[Parameter::float64("solver.max_wall_time", 3600.0)], caps).unwrap_err();
        assert!(e.contains("at most 10 s") && e.contains("--max-run-seconds"), "{e}");
        assert!(apply(&scenario(), &[Parameter::integer("solver.max_steps", 1000)], caps).is_ok());
        // An unrelated change is not held to a cap the scenario file itself passes.
        let big = scenario().with("solver.max_steps", 5000).unwrap();
        assert!(apply(&big, &[Parameter::float64("muscle.f_ae_max", 40.0)], caps).is_ok());
    }
}
