//! Mutation fuzzing of the scenario loader, the checker, problem set-up and a short run of
//! whatever is accepted (issue 8).
//!
//! `cargo fuzz` needs a nightly toolchain and libFuzzer, which this machine does not have,
//! so this is a proptest generator instead: it starts from the shipped scenarios and a few
//! seeds that use every variant, applies up to eight mutations (numbers swapped for
//! extreme or non-finite ones, values for other types, fields deleted, renamed, added or
//! moved between variants, tags changed, subtrees crossed over from other seeds, arrays
//! reordered), optionally corrupts the JSON text, and checks:
//!
//! * nothing panics (proptest turns a panic into a failure and shrinks it);
//! * a text that does not parse gives a located error with a rule;
//! * a refusal lists at least one issue, each with a path, a value and a rule;
//! * whatever the JSON Schema refuses, the checker refuses too;
//! * an accepted scenario sets up or fails with a message, and its run (capped at 3000
//!   steps, 0.5 s of wall time and 2000 samples) completes with a finite energy residual
//!   or stops with an error naming a time inside the run.
//!
//! The short version runs in the suite. The long one, for at least ten minutes:
//! `SEDOF_FUZZ_SECONDS=600 cargo test --release --test sedof fuzz::long -- --ignored --nocapture`.

use crate::common::*;
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use sedof_core::integrate::{self, Control, NullSink};
use sedof_core::problem::Problem;
use sedof_core::scenario::{read, schema, Scenario, ScenarioError};
use serde_json::{json, Value};
use std::cell::RefCell;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Seeds: the shipped scenarios and hand-made ones that reach every variant.
fn seeds() -> &'static [Value] {
    static SEEDS: OnceLock<Vec<Value>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut v: Vec<Value> = all_scenarios()
            .iter()
            .map(|p| serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap())
            .collect();
        v.push(json!({
            "name": "seed-bell-toe-first-order", "duration": 0.1,
            "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.2, "c_h0": 0.04,
                "force_length": {"law": "bell", "l_opt": 0.05, "ascending": {"width": 0.35, "exponent": 3}, "descending": {"width": 0.35, "exponent": 1.5}},
                "serial": {"law": "toe_linear", "slack_length": 0.01, "du_nll": 0.05, "du_l": 0.02, "df0": 10}},
            "excitation": {"type": "steps", "points": [[0, 0], [0.01, 1], [0.06, 0.5]]},
            "activation_dynamics": {"type": "first_order", "tau_act": 0.01, "tau_deact": 0.04, "q_min": 0.01},
            "protocol": {"type": "isovelocity", "length": 0.06, "start": 0.03, "velocity": -0.05, "stop": 0.08},
            "solver": {"method": "auto", "rtol": 1e-6, "atol": 1e-10}, "output": {"rate": 1000}
        }));
        v.push(json!({
            "name": "seed-table-hatze", "duration": 0.1,
            "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.05,
                "force_length": {"law": "table", "interpolation": "cubic", "points": [[0.02, 0.1], [0.05, 1], [0.08, 0.2]]},
                "serial": {"law": "table", "interpolation": "linear", "points": [[0.01, 0], [0.0102, 5], [0.011, 40]]}},
            "excitation": {"type": "ramps", "points": [[0, 0.1], [0.05, 1]]},
            "activation_dynamics": {"type": "hatze", "l_opt": 0.05},
            "protocol": {"type": "length_steps", "length": 0.06, "steps": [[0.06, -0.0005], [0.08, 0.0005]]},
            "initial": {"l_se": 0.0101}, "output": {"rate": 1000}
        }));
        v.push(json!({
            "name": "seed-gearing-table", "duration": 0.1,
            "muscle": {"f_ae_max": 30, "d_pde_max": 2200, "r_pde": 0,
                "force_length": {"law": "linear", "slope": -5, "l_ref": 0.05},
                "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000},
                "closure": {"type": "gearing", "kappa": 0.09}},
            "activation": {"type": "ramps", "points": [[0, 0], [0.02, 1]]},
            "protocol": {"type": "length_table", "points": [[0, 0.06], [0.05, 0.058], [0.1, 0.0585]]},
            "solver": {"method": "bdf"}, "output": {"rate": 1000}
        }));
        v.push(json!({
            "name": "seed-serial-damping", "duration": 0.1,
            "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.01,
                "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000},
                "serial_damping": {"d_se_max": 50, "r_se": 0.2}},
            "activation": 1,
            "protocol": {"type": "isotonic", "length": 0.06, "release": 0.05, "force": 10},
            "solver": {"method": "esdirk34", "max_steps": 100000}, "output": {"rate": 1000}
        }));
        v.push(json!({
            "name": "seed-inertial", "duration": 0.1,
            "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.01,
                "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000}},
            "activation": {"type": "steps", "points": [[0, 1]]},
            "protocol": {"type": "inertial", "length": 0.06, "release": 0.02, "mass": 0.5, "gravity": 9.81},
            "solver": {"method": "tr_bdf2", "max_wall_time": 5}, "output": {"rate": 1000}
        }));
        v
    })
}

fn validator() -> &'static jsonschema::Validator {
    static V: OnceLock<jsonschema::Validator> = OnceLock::new();
    V.get_or_init(|| jsonschema::draft202012::new(&schema::schema()).expect("schema compiles"))
}

const NUMBERS: [f64; 24] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    2.0,
    1e-300,
    -1e-300,
    1e300,
    -1e300,
    1e-9,
    1e9,
    1e-6,
    1e6,
    9.007e15,
    1.7e308,
    5e-324,
    0.999_999_999,
    1.000_000_001,
    1e-15,
    0.01,
    0.06,
    200.0,
    3.0e4,
];
const WORDS: [&str; 28] = [
    "linear",
    "toe_linear",
    "table",
    "plateau",
    "bell",
    "equilibrium",
    "gearing",
    "steps",
    "ramps",
    "isometric",
    "isovelocity",
    "length_steps",
    "length_table",
    "isotonic",
    "inertial",
    "first_order",
    "hatze",
    "auto",
    "bdf",
    "dopri5",
    "esdirk34",
    "tr_bdf2",
    "tsit45",
    "cubic",
    "NaN",
    "-inf",
    "1e999",
    "",
];
const KEYS: [&str; 12] =
    ["stiffness", "kappa", "points", "type", "law", "length", "release", "mass", "rate", "l_se", "unknown", "x"];

/// Every node of `v` by a path of object keys / array indices, in depth-first order.
fn nodes(v: &Value, here: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
    out.push(here.clone());
    match v {
        Value::Object(m) => {
            for (k, c) in m {
                here.push(json!(k));
                nodes(c, here, out);
                here.pop();
            }
        }
        Value::Array(a) => {
            for (i, c) in a.iter().enumerate() {
                here.push(json!(i));
                nodes(c, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(v: &'a mut Value, path: &[Value]) -> &'a mut Value {
    path.iter().fold(v, |n, p| match p {
        Value::String(k) => &mut n[k.as_str()],
        Value::Number(i) => &mut n[i.as_u64().unwrap() as usize],
        _ => unreachable!(),
    })
}

/// One mutation: `op` picks what, `target` which node, `choice` and `extra` the details.
fn mutate(v: &mut Value, op: u8, target: u32, choice: u32, extra: u32) {
    let mut all = Vec::new();
    nodes(v, &mut Vec::new(), &mut all);
    let path = all[target as usize % all.len()].clone();
    let node = at(v, &path);
    let c = choice as usize;
    match op % 12 {
        // An extreme number.
        0 => *node = json!(NUMBERS[c % NUMBERS.len()]),
        // Scale a number by a power of ten, or flip its sign.
        1 => {
            if let Some(x) = node.as_f64() {
                let k = (extra % 41) as i32 - 20;
                let y = if matches!(c % 3, 0) { -x } else { x * 10f64.powi(k) };
                if y.is_finite() {
                    *node = json!(y);
                }
            }
        }
        // Another type.
        2 => {
            *node = match c % 7 {
                0 => Value::Null,
                1 => json!(true),
                2 => json!([]),
                3 => json!({}),
                4 => json!(node.to_string()),
                5 => json!([node.clone()]),
                _ => json!(-7),
            }
        }
        // A word: tags of other variants, non-finite strings.
        3 => *node = json!(WORDS[c % WORDS.len()]),
        // Delete a field or an item.
        4 => match node {
            Value::Object(m) if !m.is_empty() => {
                let k = m.keys().nth(c % m.len()).unwrap().clone();
                m.remove(&k);
            }
            Value::Array(a) if !a.is_empty() => {
                a.remove(c % a.len());
            }
            _ => {}
        },
        // Add a field (known names in the wrong place, unknown names).
        5 => {
            if let Value::Object(m) = node {
                m.insert(KEYS[c % KEYS.len()].to_string(), json!(NUMBERS[extra as usize % NUMBERS.len()]));
            }
        }
        // Misspell a field: drop or swap characters.
        6 => {
            if let Value::Object(m) = node {
                if !m.is_empty() {
                    let k = m.keys().nth(c % m.len()).unwrap().clone();
                    let val = m.remove(&k).unwrap();
                    let mut chars: Vec<char> = k.chars().collect();
                    if !chars.is_empty() {
                        let i = extra as usize % chars.len();
                        if matches!(extra % 2, 0) || chars.len() < 2 {
                            chars.remove(i);
                        } else {
                            let n = chars.len();
                            chars.swap(i, (i + 1) % n);
                        }
                    }
                    m.insert(chars.into_iter().collect(), val);
                }
            }
        }
        // Reorder an array (events out of order).
        7 => {
            if let Value::Array(a) = node {
                if matches!(c % 2, 0) {
                    a.reverse();
                } else if a.len() >= 2 {
                    let i = extra as usize % a.len();
                    let n = a.len();
                    a.swap(i, (i + 1) % n);
                }
            }
        }
        // Duplicate an item (two events at one time, repeated table points).
        8 => {
            if let Value::Array(a) = node {
                if !a.is_empty() && a.len() < 64 {
                    let item = a[c % a.len()].clone();
                    a.insert(c % a.len(), item);
                }
            }
        }
        // Cross over: a node from another seed.
        9 => {
            let s = &seeds()[c % seeds().len()];
            let mut other = Vec::new();
            nodes(s, &mut Vec::new(), &mut other);
            let p = &other[extra as usize % other.len()];
            let mut s = s.clone();
            *node = at(&mut s, p).clone();
        }
        // Nudge a number by one ulp-ish amount (boundaries: 1 - eps, exactly at duration).
        10 => {
            if let Some(x) = node.as_f64() {
                let y = if matches!(c % 2, 0) { x * (1.0 + 1e-15) } else { x + f64::EPSILON };
                *node = json!(y);
            }
        }
        // Grow an array of pairs (many events close together).
        _ => {
            if let Value::Array(a) = node {
                if let Some(Value::Array(last)) = a.last().cloned() {
                    if let (Some(t), Some(y)) = (last.first().and_then(Value::as_f64), last.get(1)) {
                        let dt = [1e-9, 1e-6, 1e-3][c % 3];
                        for i in 1..=(extra % 5 + 1) {
                            a.push(json!([t + dt * i as f64, y]));
                        }
                    }
                }
            }
        }
    }
}

/// Text-level corruption: cut the text, or insert a byte.
fn corrupt(text: &str, how: u32, at: u32) -> String {
    let mut bytes = text.as_bytes().to_vec();
    let i = at as usize % (bytes.len() + 1);
    match how % 4 {
        0 => bytes.truncate(i),
        1 => bytes.insert(i, b"{}[],:\"x0-e."[(at as usize / 7) % 12]),
        2 => {
            if i < bytes.len() {
                bytes.remove(i);
            }
        }
        _ => bytes.splice(i..i, b"1e999".iter().copied()).for_each(drop),
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

#[derive(Debug, Clone)]
struct Case {
    seed: usize,
    mutations: Vec<(u8, u32, u32, u32)>,
    corruption: Option<(u32, u32)>,
}

fn case() -> impl Strategy<Value = Case> {
    (
        0..64usize,
        prop::collection::vec((any::<u8>(), any::<u32>(), any::<u32>(), any::<u32>()), 0..8),
        prop::option::weighted(0.1, (any::<u32>(), any::<u32>())),
    )
        .prop_map(|(seed, mutations, corruption)| Case { seed, mutations, corruption })
}

/// What the harness saw, for the long run's statistics.
#[derive(Debug, Default, Clone, Copy)]
struct Tally {
    cases: u64,
    syntax: u64,
    refused: u64,
    setup_failed: u64,
    completed: u64,
    stopped: u64,
}

fn check(c: &Case, tally: &mut Tally) -> Result<(), TestCaseError> {
    tally.cases += 1;
    let mut v = seeds()[c.seed % seeds().len()].clone();
    for &(op, target, choice, extra) in &c.mutations {
        mutate(&mut v, op, target, choice, extra);
    }
    let mut text = serde_json::to_string_pretty(&v).unwrap();
    if let Some((how, at)) = c.corruption {
        text = corrupt(&text, how, at);
    }
    let v = match read::parse_json(&text) {
        Ok(v) => v,
        Err(e) => {
            tally.syntax += 1;
            prop_assert!(!e.path.is_empty() && !e.rule.is_empty(), "unlocated syntax error {e:?}");
            return Ok(());
        }
    };
    let schema_ok = validator().is_valid(&v);
    let scenario = match Scenario::from_value(&v) {
        Ok(s) => s,
        Err(ScenarioError::Invalid(issues)) => {
            tally.refused += 1;
            prop_assert!(!issues.is_empty(), "refused without an issue");
            for i in &issues {
                prop_assert!(!i.path.is_empty() && !i.value.is_empty() && !i.rule.is_empty(), "incomplete issue {i:?}");
            }
            return Ok(());
        }
        Err(e) => return Err(TestCaseError::fail(format!("unexpected error kind {e}"))),
    };
    prop_assert!(
        schema_ok,
        "the checker accepts what the schema refuses: {:?}",
        validator().iter_errors(&v).map(|e| e.to_string()).collect::<Vec<_>>()
    );
    // Cap the run: few samples, few steps, little wall time.
    // The caps go through the checker like any edit; a capped accepted scenario must stay
    // accepted.
    let d = scenario.duration();
    let (output, solver) = (scenario.output(), scenario.solver());
    let capped = scenario.edited(|v| {
        v["output"]["rate"] = json!(output.rate.min(2000.0 / d).max(f64::MIN_POSITIVE));
        v["solver"]["max_steps"] = json!(solver.max_steps.min(3000));
        v["solver"]["max_wall_time"] = json!(solver.max_wall_time.unwrap_or(0.5).min(0.5));
    });
    let scenario = match capped {
        Ok(s) => s,
        Err(e) => return Err(TestCaseError::fail(format!("the checker refuses the capped scenario: {e}"))),
    };
    let problem = match Problem::new(&scenario) {
        Ok(p) => p,
        Err(e) => {
            tally.setup_failed += 1;
            prop_assert!(!e.to_string().is_empty());
            return Ok(());
        }
    };
    let r = integrate::run(&problem, &mut NullSink, &Control::default());
    match &r.outcome {
        Ok(()) => {
            tally.completed += 1;
            prop_assert!(r.relative_residual().is_finite(), "non-finite energy residual");
        }
        Err(e) => {
            tally.stopped += 1;
            let t = e.time();
            prop_assert!(
                t.is_some_and(|t| (0.0..=d * (1.0 + 1e-12)).contains(&t)),
                "error time {t:?} outside [0, {d}]: {e}"
            );
            prop_assert!(e.to_string().contains("t = "), "{e}");
        }
    }
    Ok(())
}

/// A runner for `cases` cases; `round` seeds its generator (0: proptest's default seed).
fn runner(cases: u32, round: u64) -> TestRunner {
    let config = Config {
        cases,
        // Failures are saved to tests/fuzz.regressions and replayed first on later runs.
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource("regressions"))),
        source_file: Some(file!()),
        ..Config::default()
    };
    if round == 0 {
        return TestRunner::new(config);
    }
    let mut seed = [0u8; 32];
    seed[..8].copy_from_slice(&round.to_le_bytes());
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &seed))
}

/// Cases once found by the long run, kept so they stay fixed (see docs/reliability.md).
#[test]
fn regressions() {
    // `duration · rate` beyond u64 overflowed the sample count (integer overflow panic).
    let mut v = seeds()[0].clone();
    v["duration"] = json!(1e300);
    v["output"] = json!({"rate": 1e10});
    let e = Scenario::from_value(&v).unwrap_err().to_string();
    assert!(e.contains("output.rate = 10000000000: duration · rate"), "{e}");

    // A denormal damper (5e-324 N·s/m) with serial damping and a force clamp. In the tree
    // the long run first found it in, the state after the release was refused while the
    // driver already held the new phase beside the old phase's state, and building the
    // report panicked on an index (fixed in driver.rs: the phase is recorded with its
    // state). Today's integrators fail this input earlier, so the case guards that every
    // method ends it with an error naming the time and the state.
    let v = json!({"activation": 1, "duration": 0.1, "name": "denormal-damper",
        "muscle": {"d_pde_max": 5e-324, "f_ae_max": 30, "r_pde": 0.01,
            "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000},
            "serial_damping": {"d_se_max": 50, "r_se": 0.2}},
        "output": {"rate": 1000},
        "protocol": {"force": 10, "length": 0.06, "release": 0.05, "type": "isotonic"},
        "solver": {"max_steps": 100000, "method": "esdirk34"}});
    for method in ["esdirk34", "auto", "bdf", "tr_bdf2", "dopri5"] {
        let mut v = v.clone();
        v["solver"]["method"] = json!(method);
        let p = Problem::new(&Scenario::from_value(&v).unwrap()).unwrap();
        let r = integrate::run(&p, &mut NullSink, &Control::default());
        let e = r.outcome.as_ref().expect_err("a 5e-324 N·s/m damper cannot be integrated");
        assert!(e.time().is_some() && e.to_string().contains("l_AE = "), "{method}: {e}");
        assert!(r.last.is_some());
    }
}

#[test]
fn short() {
    for s in seeds() {
        Scenario::from_value(s).unwrap_or_else(|e| panic!("seed {}: {e}", s["name"]));
        assert!(validator().is_valid(s), "seed {} fails the schema", s["name"]);
    }
    let tally = RefCell::new(Tally::default());
    let result = runner(300, 0).run(&case(), |c| check(&c, &mut tally.borrow_mut()));
    let tally = tally.into_inner();
    eprintln!("fuzz::short {tally:?}");
    if let Err(e) = result {
        panic!("{e}");
    }
    assert!(tally.refused > 0 && tally.completed > 0, "the generator reaches both outcomes: {tally:?}");
}

#[test]
#[ignore = "long fuzz run: SEDOF_FUZZ_SECONDS=600 cargo test --release --test sedof fuzz::long -- --ignored --nocapture"]
fn long() {
    let secs: u64 = std::env::var("SEDOF_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(600);
    let started = Instant::now();
    let tally = RefCell::new(Tally::default());
    // Each round draws fresh cases from its own seed (a runner's cases are used up by one
    // `run`); a failure names its round, which replays it.
    let first: u64 = std::env::var("SEDOF_FUZZ_ROUND").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut round = first;
    while started.elapsed() < Duration::from_secs(secs) {
        if let Err(e) = runner(1000, round).run(&case(), |c| check(&c, &mut tally.borrow_mut())) {
            panic!("round {round} (SEDOF_FUZZ_ROUND={round} replays it), after {:?}: {e}", tally.borrow());
        }
        eprintln!("fuzz::long {:.0} s, round {round}: {:?}", started.elapsed().as_secs_f64(), tally.borrow());
        round += 1;
    }
    assert!(round > first, "no round ran");
}
