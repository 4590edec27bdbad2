//! # sedof-validate
//!
//! The validation suite of `sedof validate` (see `docs/validation.md`). Every row is a
//! [`Check`]: expected value, obtained value, a tolerance derived from the solver and
//! settle tolerances, and a note of what the row actually tests. Groups:
//!
//! * `paper` ([`paper`]): the numbers the paper prints (Appendix B, Section 3.1, Fig. 3)
//!   from `sedof_core::analytic`, within half a unit of the printed last digit.
//! * `steady`, `bidirectional`, `eq11` ([`steady`]): muscles built in code, steady states
//!   reached *dynamically* — quick releases against a hanging mass and isovelocity ramps
//!   through the elastic SE — fitted with Eq. (10) and compared with Eqs. (13)-(14) and
//!   Eq. (11) written out apart from `analytic.rs` ([`paper_eqs`]).
//! * `energy`, `integrators` ([`shipped`]): every shipped scenario closes its energy
//!   balance, and every method follows the same trajectory on the output grid.
//!
//! [`Fault`] perturbs one term of the simulated muscles (never the expected values), the
//! negative control: with any fault the suite must fail.

#![warn(missing_docs)]

pub mod fault;
pub mod paper;
pub mod paper_eqs;
pub mod shipped;
pub mod steady;

pub use fault::Fault;
use sedof_core::scenario::Scenario;
use sedof_hill::Analysis;

/// One row of the table.
#[derive(Debug, Clone)]
pub struct Check {
    /// Group (`paper`, `steady`, `bidirectional`, `eq11`, `energy`, `integrators`).
    pub group: &'static str,
    /// What is compared.
    pub name: String,
    /// What a failure of this row would point at (and what it cannot see).
    pub tests: &'static str,
    /// Expected value.
    pub expected: f64,
    /// Obtained value.
    pub obtained: f64,
    /// Tolerance and its kind.
    pub tolerance: Tolerance,
}

/// How a row is judged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    /// `|obtained - expected| <= tol · |expected|`.
    Relative(f64),
    /// `|obtained - expected| <= tol`.
    Absolute(f64),
    /// `obtained <= tol` (expected is the ideal, e.g. 0).
    AtMost(f64),
}

impl Check {
    /// Whether the row passes (NaN never does).
    pub fn pass(&self) -> bool {
        let d = (self.obtained - self.expected).abs();
        match self.tolerance {
            Tolerance::Relative(t) => d <= t * self.expected.abs(),
            Tolerance::Absolute(t) => d <= t,
            Tolerance::AtMost(t) => self.obtained <= t,
        }
    }

    /// The tolerance as text: `rel 2e-5`, `abs 5e-4`, `<= 1e-6`.
    pub fn tolerance_text(&self) -> String {
        let short = |t: f64| format!("{:.1e}", t).replace(".0e", "e");
        match self.tolerance {
            Tolerance::Relative(t) => format!("rel {}", short(t)),
            Tolerance::Absolute(t) => format!("abs {}", short(t)),
            Tolerance::AtMost(t) => format!("<= {}", short(t)),
        }
    }
}

/// What the suite runs on.
pub struct Input {
    /// The shipped scenarios by name: loaded, or why not.
    pub scenarios: Vec<(String, Result<Scenario, String>)>,
    /// The fault to inject (`None`: the model as built).
    pub fault: Option<Fault>,
    /// Worker threads of the steady-state sweeps.
    pub threads: usize,
}

/// What the suite found.
pub struct Outcome {
    /// Every row, in group order.
    pub checks: Vec<Check>,
    /// The steady-state analyses (label, analysis) for plots.
    pub analyses: Vec<(String, Analysis)>,
}

impl Outcome {
    /// Rows that fail.
    pub fn failed(&self) -> impl Iterator<Item = &Check> {
        self.checks.iter().filter(|c| !c.pass())
    }
}

/// Runs every group. An `Err` means a sweep could not be set up (not a failed check).
pub fn run(input: &Input) -> Result<Outcome, String> {
    let mut checks = paper::checks();
    let analyses = steady::checks(&mut checks, input.fault, input.threads)?;
    shipped::checks(&mut checks, &input.scenarios, input.fault);
    Ok(Outcome { checks, analyses })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(expected: f64, obtained: f64, tolerance: Tolerance) -> Check {
        Check { group: "paper", name: "x".into(), tests: "", expected, obtained, tolerance }
    }

    #[test]
    fn verdicts_and_tolerance_text() {
        assert!(row(1.0, 1.00001, Tolerance::Relative(2e-5)).pass());
        assert!(!row(1.0, 1.00003, Tolerance::Relative(2e-5)).pass());
        assert!(!row(1.0, f64::NAN, Tolerance::Absolute(1.0)).pass());
        assert!(!row(0.0, f64::NAN, Tolerance::AtMost(1.0)).pass());
        assert!(row(0.0, 0.5, Tolerance::AtMost(1.0)).pass());
        assert_eq!(row(1.0, 1.0, Tolerance::Relative(2e-5)).tolerance_text(), "rel 2e-5");
        assert_eq!(row(1.0, 1.0, Tolerance::Absolute(5e-4)).tolerance_text(), "abs 5e-4");
        assert_eq!(row(1.0, 1.0, Tolerance::AtMost(3.9e-6)).tolerance_text(), "<= 3.9e-6");
    }
}
