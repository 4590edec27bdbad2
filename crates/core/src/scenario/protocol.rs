//! What the outer end of the muscle does: the protocol kinds of a scenario file, as
//! checked values. [`crate::problem`] compiles one into a schedule of phases.

/// What drives the outer end of the muscle.
#[derive(Debug, Clone, PartialEq)]
pub enum Protocol {
    /// Fixed length.
    Isometric {
        /// Muscle length in m.
        length: f64,
    },
    /// Hold `length`, move at `velocity` from `start` until `stop` (or the end), hold.
    Isovelocity {
        /// Initial muscle length in m.
        length: f64,
        /// Ramp start in s.
        start: f64,
        /// Ramp velocity `dl_M/dt` in m/s (negative = shortening).
        velocity: f64,
        /// Ramp end in s (`None`: until the end of the run).
        stop: Option<f64>,
    },
    /// Instantaneous length steps `[t, delta]` from `length`.
    LengthSteps {
        /// Initial muscle length in m.
        length: f64,
        /// `(t in s, delta in m)`, times strictly increasing.
        steps: Vec<(f64, f64)>,
    },
    /// Piecewise-linear length `[t, l]`; the first point is at `t = 0`.
    LengthTable {
        /// `(t in s, l_M in m)`, times strictly increasing.
        points: Vec<(f64, f64)>,
    },
    /// Ideal force clamp: hold `length`, then at `release` clamp the force to `force`.
    Isotonic {
        /// Muscle length before release in m.
        length: f64,
        /// Release time in s.
        release: f64,
        /// Clamped force in N.
        force: f64,
    },
    /// Quick release against a hanging mass under gravity.
    Inertial {
        /// Muscle length before release in m.
        length: f64,
        /// Release time in s.
        release: f64,
        /// Load mass in kg.
        mass: f64,
        /// Gravitational acceleration in m/s² (pulls the muscle longer).
        gravity: f64,
    },
}

impl Protocol {
    /// The name used in scenario files.
    pub fn kind(&self) -> &'static str {
        match self {
            Protocol::Isometric { .. } => "isometric",
            Protocol::Isovelocity { .. } => "isovelocity",
            Protocol::LengthSteps { .. } => "length_steps",
            Protocol::LengthTable { .. } => "length_table",
            Protocol::Isotonic { .. } => "isotonic",
            Protocol::Inertial { .. } => "inertial",
        }
    }

    /// Muscle length at `t = 0` in m.
    pub fn initial_length(&self) -> f64 {
        match self {
            Protocol::Isometric { length }
            | Protocol::Isovelocity { length, .. }
            | Protocol::LengthSteps { length, .. }
            | Protocol::Isotonic { length, .. }
            | Protocol::Inertial { length, .. } => *length,
            Protocol::LengthTable { points } => points[0].1,
        }
    }
}
