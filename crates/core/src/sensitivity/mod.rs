//! Forward sensitivities of a run: the derivatives of every sampled quantity with respect
//! to scenario parameters, exact to the integration tolerance.
//!
//! The right-hand side of both closures (Eq. C.1 with Eq. (4)'s damper, the eccentric
//! branch or the serial damper; the gearing closure, Eqs. 6-11), with the laws of the
//! elements, activation dynamics and the energy quadratures (Eq. 22), is written once
//! more over a scalar [`Real`] (`rhs.rs`, `lifted.rs`, `times.rs`); its `f64`
//! instantiation reproduces `Problem::rhs` bit for bit, and over [`Dual`] it yields
//! `f_y s + f_p` for all directions in one pass. [`run`] integrates state and
//! sensitivities together and carries them through every stop time, with the jump
//! condition for a stop time (release, ramp corner, length step, input point) that moves
//! with a parameter. See `docs/experiments.md` ("Exact gradients").

mod closure_laws;
mod dopri;
mod dual;
mod energy;
mod error;
mod lifted;
mod output;
mod params;
mod real;
mod rhs;
mod run;
#[cfg(test)]
mod tests;
mod times;

pub use dual::Dual;
pub use error::SensitivityError;
pub use output::{ErrorControl, Sensitivities, COLUMNS};
pub use params::{directions, field_of, Direction, Field};
pub use real::Real;
pub use run::{check, run, run_columns, run_directions, run_with};
