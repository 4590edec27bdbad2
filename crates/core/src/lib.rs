//! # sedof-core
//!
//! The time-domain core of sedof, a simulator of the three-element muscle model of
//! Günther & Schmitt ("A macroscopic ansatz to deduce the Hill relation"): an active
//! element, a force-dependent parallel damper (Eq. 4) and a nonlinear serial elastic
//! element, with the internal length `l_SE` evolving by Eq. (C.1) or closed by the paper's
//! gearing ansatz (Eqs. 6-9).
//!
//! Data flows one way: [`scenario::Scenario`] (checked input) → [`problem::Problem`]
//! (phases, stop times, initial state) → [`integrate::run`] (integrators) →
//! [`integrate::Sink`]s (CSV, MCAP, summaries).
//!
//! ```
//! use sedof_core::{integrate, problem::Problem, scenario::Scenario};
//! let text = r#"{
//!   "name": "tetanus", "duration": 0.2,
//!   "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.01,
//!              "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000}},
//!   "activation": {"type": "steps", "points": [[0, 0], [0.01, 1]]},
//!   "protocol": {"type": "isometric", "length": 0.06}
//! }"#;
//! let problem = Problem::new(&Scenario::from_json(text).unwrap()).unwrap();
//! let mut sink = integrate::VecSink::default();
//! let report = integrate::run(&problem, &mut sink, &integrate::Control::default());
//! assert!(report.outcome.is_ok());
//! assert_eq!(sink.samples.len(), 2001);
//! // Isometric tetanus: the force rises towards F_AE = 30 N.
//! assert!(sink.samples.last().unwrap().state.f_m > 29.0);
//! ```

#![warn(missing_docs)]

pub mod analytic;
mod bisect;
pub mod integrate;
pub mod laws;
pub mod limits;
pub mod model;
pub mod num;
pub mod problem;
pub mod scenario;
pub mod sensitivity;
pub mod summary;
#[doc(hidden)]
pub mod test_models;
