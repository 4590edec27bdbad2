//! The driver: integrates a [`Problem`](crate::problem::Problem) phase by phase, between
//! stop times, with the chosen method, and streams samples, accepted steps and events to
//! a [`Sink`].
//!
//! * Samples lie on the uniform grid `t_k = k / rate`, `k = 0..=floor(duration · rate)`,
//!   each computed from the solver's own dense output; a grid point that falls on an event
//!   gets the state after the jump.
//! * Every accepted step is reported separately ([`StepRecord`]).
//! * `auto` starts each phase with `dopri5` and switches to `bdf` from the current state
//!   when `dopri5` reports stiffness or its steps stop making progress.
//! * A run never hangs and never loses what it produced: step and wall-clock budgets, a
//!   cancel flag, and checks of every accepted state end it with a [`RunError`] naming the
//!   time and the state, after every sample up to that point has been written.
//!
//! The driver (`driver.rs`) owns the loop for every method; the backends (`explicit.rs`,
//! `implicit.rs`, and `auto.rs` around the two) are steppers behind the trait in
//! `stepper.rs` and import nothing from the driver (`docs/architecture.md`).

mod auto;
mod control;
mod driver;
mod error;
mod explicit;
mod implicit;
mod report;
mod sink;
mod stepper;
#[cfg(test)]
mod stepper_tests;

pub use control::Control;
pub use driver::run;
pub use error::{RunError, StateReport};
pub use report::{Report, Stats, StepRecord};
pub use sink::{Flow, NullSink, Sink, Tee, VecSink};
