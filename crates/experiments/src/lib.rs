//! # sedof-experiments
//!
//! sedof against real muscle: the digitised piglet-muscle experiments of Günther,
//! Schmitt & Wank (2007, Biol Cybern 97:63-79) — isometric force rises at eight lengths,
//! shortening velocity after release against seven loads, and quick-release phase-plane
//! trajectories against six masses.
//!
//! * [`data`] reads a record (two tab-separated columns, SI units) with errors that name
//!   the file, the line and the rule.
//! * [`sim`] runs a scenario and keeps `t`, `F_M` and `dl_M/dt`.
//! * [`align`] maps the run onto the record (F(t), v(t) or the v-F phase plane; the
//!   records' velocities are shortening-positive, the simulator's `dl_M/dt` is negative
//!   when shortening) and computes RMS and maximum errors.
//! * [`report`] writes the SVG overlay and the CSV of both.
//! * [`fit`] estimates scenario parameters by bounded Levenberg-Marquardt (`sedof-lm`) over
//!   full simulations, with finite-difference Jacobians computed in parallel.
//! * [`fit_input`] checks a fit's request (records, scenarios, parameter paths, bounds,
//!   settings) for every front end, with typed errors naming field, value and rule.
//! * [`noise`] estimates a record's noise level from the record and weights the records
//!   of a fit by it, so records of mixed kinds can be fitted jointly.
//! * [`correlation`] turns the fit's covariance into correlations and flags the pairs the
//!   records cannot tell apart; [`fit_report`] writes the fit's JSON.
//! * [`bootstrap`] states the uncertainty by the moving-block bootstrap of the residuals,
//!   which keeps their autocorrelation (`--uncertainty block-bootstrap`).
//! * [`profile`] computes profile likelihoods (the others refitted with one parameter
//!   held), their 95 % intervals and flat-profile flags; [`profile_report`] writes them.
//!
//! ```
//! use sedof_experiments::{align, data::Dataset, sim};
//! let scenario = serde_json::json!({
//!   "name": "qr", "duration": 0.06,
//!   "muscle": {"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.01,
//!              "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000}},
//!   "activation": 1.0,
//!   "protocol": {"type": "inertial", "length": 0.06, "release": 0.01, "mass": 0.5}
//! });
//! let trace = sim::simulate(&scenario, &Default::default()).unwrap();
//! // A phase-plane record: force falls from the isometric 30 N as the mass speeds up.
//! let data = Dataset::parse("qr500.dat".as_ref(), "vel\tforce\n0\t30\n0.05\t12\n").unwrap();
//! let c = align::compare(&trace, &data).unwrap();
//! assert_eq!(c.points.len(), 2);
//! assert!(c.points[0].error.abs() < 0.5, "the run starts at the isometric force");
//! ```

#![warn(missing_docs)]

pub mod align;
pub mod align_tangent;
pub mod bootstrap;
pub mod correlation;
pub mod data;
pub mod fit;
pub mod fit_input;
pub mod fit_report;
pub mod gradient;
pub mod noise;
pub mod profile;
pub mod profile_report;
pub mod report;
pub mod sim;
