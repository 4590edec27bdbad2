//! What happened at a stop time (a jump in length, force or input, or a kink).

use super::event_kind::EventKind;

/// What happened at a stop time.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// What happened (written to outputs by [`EventKind::as_str`]).
    pub kind: EventKind,
    /// Time in s.
    pub t: f64,
    /// Size of the jump (m for lengths, N for a force clamp, 1 for activation).
    pub jump: f64,
    /// Work done on the muscle at the event in J.
    pub work: f64,
    /// Energy lost at the event in J (`work - ΔE_SE`).
    pub loss: f64,
}
