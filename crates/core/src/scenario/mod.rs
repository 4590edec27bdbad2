//! Scenario files: JSON in, a checked [`Scenario`] out.
//!
//! Loading has two stages, as everywhere in sedof: the JSON text is parsed, then
//! [`Scenario::from_value`] checks every field and reports *all* problems at once, each
//! naming its dotted path, the value and the rule (`muscle.serial.stiffness = -3: must be
//! > 0`). Overrides from the command line (`--set PATH=VALUE`) are applied to the JSON
//! value in between ([`set::apply`]). The JSON Schema of the format is [`schema::schema`].
//!
//! A [`Scenario`] exists only as the checker's output: its fields are private, and every
//! programmatic change ([`Scenario::edited`], [`Scenario::with_sets`],
//! [`Scenario::with`], [`Scenario::with_muscle`]) returns a new scenario that has been
//! through the checker again.
//!
//! This file only declares and re-exports: the types live in `options.rs`,
//! `protocol.rs`, `checked.rs` and `error.rs`.

mod check;
mod check_eccentric;
mod check_parallel;
mod check_table;
mod checked;
mod duplicates;
mod error;
mod options;
mod protocol;
pub mod read;
pub mod schema;
pub mod set;
pub mod shipped;

pub use checked::Scenario;
pub use error::ScenarioError;
pub use options::{grid_count, Initial, Method, OutputOptions, SolverOptions};
pub use protocol::Protocol;
pub use read::Issue;
