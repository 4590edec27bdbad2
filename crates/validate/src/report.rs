//! The validation table as JSON: what `sedof validate --json` prints and what the Python
//! package's `sedof.validate()` returns (one builder for both). Each row names its group,
//! check, expected and obtained values (null where not finite), tolerance and verdict.

use crate::{Check, Fault};
use sedof_core::summary::finite_or_null;
use serde_json::{json, Value};

/// The `--json` document of a validation outcome.
pub fn to_json(checks: &[Check], fault: Option<Fault>) -> Value {
    let failed = checks.iter().filter(|c| !c.pass()).count();
    let rows: Vec<_> = checks
        .iter()
        .map(|c| {
            json!({"group": c.group, "check": c.name, "tests": c.tests, "expected": finite_or_null(c.expected),
                   "obtained": finite_or_null(c.obtained), "tolerance": c.tolerance_text(), "pass": c.pass()})
        })
        .collect();
    json!({"checks": rows, "fault": fault.map(|f| f.name()),
           "passed": failed == 0, "failed": failed, "total": checks.len()})
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Tolerance;

    #[test]
    fn rows_carry_every_field_and_the_totals_count_failures() {
        let row = |name: &str, tests: &'static str, obtained: f64| Check {
            group: "g",
            name: name.to_string(),
            tests,
            expected: 1.0,
            obtained,
            tolerance: Tolerance::Relative(1e-9),
        };
        let ok = row("within", "t1", 1.0 + 1e-12);
        let bad = row("off", "t2", f64::NAN);
        let doc = to_json(&[ok, bad], None);
        assert_eq!(doc["total"], 2);
        assert_eq!(doc["failed"], 1);
        assert_eq!(doc["passed"], false);
        assert!(doc["fault"].is_null());
        assert_eq!(doc["checks"][0]["check"], "within");
        assert_eq!(doc["checks"][0]["pass"], true);
        assert_eq!(doc["checks"][0]["expected"], 1.0);
        assert!(doc["checks"][1]["obtained"].is_null(), "NaN is null in JSON");
        assert_eq!(doc["checks"][1]["tests"], "t2");
    }
}
