//! What kind of discontinuity a stop time is (`docs/model.md`, "Events").
//!
//! The names returned by [`EventKind::as_str`] are part of the output formats (the MCAP
//! `/events` channel, the CSV events file, the `--json` summaries); they never change.

use std::fmt;

/// What happened at a stop time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EventKind {
    /// A commanded jump of the muscle length (`protocol.steps` of `length_steps`).
    LengthStep,
    /// A jump of the activation `q`.
    ActivationStep,
    /// A jump of the excitation (with activation dynamics).
    ExcitationStep,
    /// A change of slope of a piecewise-linear activation.
    ActivationKink,
    /// A change of slope of a piecewise-linear excitation.
    ExcitationKink,
    /// The start of an isovelocity ramp.
    RampStart,
    /// The end of an isovelocity ramp.
    RampStop,
    /// A change of velocity of a kinematic length table.
    LengthKink,
    /// The muscle is released into a force clamp or onto a free mass.
    Release,
}

impl EventKind {
    /// Every kind, in the order of the documentation.
    pub const ALL: [EventKind; 9] = [
        EventKind::LengthStep,
        EventKind::ActivationStep,
        EventKind::ExcitationStep,
        EventKind::ActivationKink,
        EventKind::ExcitationKink,
        EventKind::RampStart,
        EventKind::RampStop,
        EventKind::LengthKink,
        EventKind::Release,
    ];

    /// The name written to every output (`length_step`, `release`, ...).
    pub const fn as_str(self) -> &'static str {
        match self {
            EventKind::LengthStep => "length_step",
            EventKind::ActivationStep => "activation_step",
            EventKind::ExcitationStep => "excitation_step",
            EventKind::ActivationKink => "activation_kink",
            EventKind::ExcitationKink => "excitation_kink",
            EventKind::RampStart => "ramp_start",
            EventKind::RampStop => "ramp_stop",
            EventKind::LengthKink => "length_kink",
            EventKind::Release => "release",
        }
    }

    /// The unit of the event's `jump`: a length (m), a force (N), a velocity (m/s) or an
    /// activation or excitation (1).
    pub const fn jump_unit(self) -> &'static str {
        match self {
            EventKind::LengthStep => "m",
            EventKind::Release => "N",
            EventKind::RampStart | EventKind::RampStop | EventKind::LengthKink => "m/s",
            EventKind::ActivationStep
            | EventKind::ExcitationStep
            | EventKind::ActivationKink
            | EventKind::ExcitationKink => "1",
        }
    }
}

impl fmt::Display for EventKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_todays_output_strings() {
        let names: Vec<&str> = EventKind::ALL.iter().map(|k| k.as_str()).collect();
        assert_eq!(
            names,
            [
                "length_step",
                "activation_step",
                "excitation_step",
                "activation_kink",
                "excitation_kink",
                "ramp_start",
                "ramp_stop",
                "length_kink",
                "release"
            ]
        );
        assert_eq!(EventKind::RampStop.to_string(), "ramp_stop");
    }

    #[test]
    fn jump_units_follow_the_kind() {
        let units: Vec<&str> = EventKind::ALL.iter().map(|k| k.jump_unit()).collect();
        assert_eq!(units, ["m", "1", "1", "1", "1", "m/s", "m/s", "m/s", "N"]);
    }
}
