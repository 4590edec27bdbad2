//! The integration suite: one test binary, modules by topic. Tests drive the real
//! `sedof` binary on real files in temporary folders, or the libraries directly.

mod activation;
mod anywhere;
mod bad_inputs;
mod cli_run;
mod closed_form;
mod common;
mod experiments;
mod extremes;
mod fuzz;
mod headline;
mod hill;
mod hostile;
mod impossible;
mod layouts;
mod mcap;
mod outputs;
mod paper;
mod plot;
mod scenarios;
mod scene;
mod schema;
mod sensitivity_cli;
mod serial_damping;
mod serve;
