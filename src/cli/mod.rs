//! Subcommands of the `sedof` binary.

pub mod analytic;
pub mod compare;
pub mod fit;
pub mod hill;
pub mod hill_lengthening;
pub mod inspect;
pub mod load;
pub mod paper;
pub mod plot;
pub mod progress;
pub mod run;
pub mod scenarios;
pub mod serve;
pub mod stdout;
pub mod validate;
