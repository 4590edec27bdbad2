//! A phase: one smooth stretch of the run, with the outer-end mechanics in force in it.

use super::layout::{Layout, MechKind};

/// The outer-end mechanics of one phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mechanics {
    /// `l_M(t) = l0 + v · (t - t0)`.
    Kinematic {
        /// Length at the phase start in m.
        l0: f64,
        /// Velocity in m/s.
        v: f64,
    },
    /// `F_M = force`; `l_se` is the SE length the clamp force sets (used when `l_SE` is
    /// not a state).
    ForceClamp {
        /// Clamp force in N.
        force: f64,
        /// `F_SE^{-1}(force)` in m.
        l_se: f64,
    },
    /// A mass under gravity: `m · d²l_M/dt² = m · g - F_M`.
    Inertial {
        /// Mass in kg.
        mass: f64,
        /// Gravity in m/s².
        gravity: f64,
    },
}

impl Mechanics {
    /// The kind.
    pub fn kind(&self) -> MechKind {
        match self {
            Mechanics::Kinematic { .. } => MechKind::Kinematic,
            Mechanics::ForceClamp { .. } => MechKind::ForceClamp,
            Mechanics::Inertial { .. } => MechKind::Inertial,
        }
    }
}

/// A smooth stretch of the run, from `t0` to the next stop time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    /// Start time in s.
    pub t0: f64,
    /// Outer-end mechanics.
    pub mech: Mechanics,
    /// Input signal (activation or excitation) as `(value at t0, slope)`.
    pub input: (f64, f64),
    /// State layout.
    pub layout: Layout,
}
