//! Run controls that come from outside the scenario (a user's Ctrl-C).

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Run controls that are not part of the scenario.
#[derive(Debug, Clone, Default)]
pub struct Control {
    /// Set from outside (e.g. on SIGINT) to stop the run after the current step.
    pub cancel: Option<Arc<AtomicBool>>,
}
