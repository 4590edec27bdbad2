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
//! * `pee`, `eccentric` ([`closed_form`]): the passive equilibrium of each PEE law and
//!   the steady lengthening force of the eccentric branch, reached dynamically, against
//!   their closed forms from the nominal laws (issue 35).
//! * `energy`, `integrators` ([`shipped`]): every shipped scenario closes its energy
//!   balance, and every method follows the same trajectory on the output grid.
//!
//! [`Fault`] perturbs one term of the simulated muscles (never the expected values), the
//! negative control: with any fault the suite must fail.

#![warn(missing_docs)]

mod check;
pub mod closed_form;
pub mod fault;
pub mod paper;
pub mod paper_eqs;
pub mod report;
pub mod shipped;
pub mod steady;

pub use check::{Check, Tolerance};
pub use fault::Fault;
use sedof_core::scenario::Scenario;
use sedof_hill::Analysis;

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
    closed_form::checks(&mut checks, input.fault, input.threads)?;
    shipped::checks(&mut checks, &input.scenarios, input.fault);
    Ok(Outcome { checks, analyses })
}
