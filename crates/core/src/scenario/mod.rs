//! Scenario files: JSON in, a checked [`Scenario`] out.
//!
//! Loading has two stages, as everywhere in sedof: the JSON text is parsed, then
//! [`Scenario::from_value`] checks every field and reports *all* problems at once, each
//! naming its dotted path, the value and the rule (`muscle.serial.stiffness = -3: must be
//! > 0`). Overrides from the command line (`--set PATH=VALUE`) are applied to the JSON
//! value in between ([`set::apply`]). The JSON Schema of the format is [`schema::schema`].

mod check;
pub mod read;
pub mod schema;
pub mod set;
pub mod shipped;

pub use read::Issue;

use crate::model::activation::Drive;
use crate::model::Muscle;
use serde_json::Value;
use std::fmt;

/// The integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Start with `dopri5`; switch to `bdf` where it reports stiffness.
    Auto,
    /// Explicit Dormand-Prince 5(4) from `ode_solvers`, with its stiffness detection.
    Dopri5,
    /// Variable-order BDF (NDF) from `diffsol`.
    Bdf,
    /// Four-stage ESDIRK of order 3(4) from `diffsol`.
    Esdirk34,
    /// TR-BDF2 from `diffsol`.
    TrBdf2,
    /// Explicit Tsitouras 5(4) from `diffsol`.
    Tsit45,
}

impl Method {
    /// Every method, in the order the docs list them.
    pub const ALL: [Method; 6] =
        [Method::Auto, Method::Dopri5, Method::Bdf, Method::Esdirk34, Method::TrBdf2, Method::Tsit45];

    /// The name used in scenario files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Dopri5 => "dopri5",
            Method::Bdf => "bdf",
            Method::Esdirk34 => "esdirk34",
            Method::TrBdf2 => "tr_bdf2",
            Method::Tsit45 => "tsit45",
        }
    }

    /// Parses a method name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == s)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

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

/// Optional initial state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Initial {
    /// Serial element length in m (`None`: isometric equilibrium).
    pub l_se: Option<f64>,
}

/// Integrator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Method.
    pub method: Method,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (state units: m, m/s, J).
    pub atol: f64,
    /// Budget of accepted plus rejected steps for the whole run.
    pub max_steps: u64,
    /// Wall-clock budget in s (`None`: no limit).
    pub max_wall_time: Option<f64>,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self { method: Method::Auto, rtol: 1e-8, atol: 1e-12, max_steps: 2_000_000, max_wall_time: None }
    }
}

/// Output settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputOptions {
    /// Samples per second of the uniform output grid.
    pub rate: f64,
}

impl Default for OutputOptions {
    fn default() -> Self {
        Self { rate: 10_000.0 }
    }
}

/// A checked scenario: everything the run needs, every value in range.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Short name (used for default output names).
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// Run length in s.
    pub duration: f64,
    /// The muscle.
    pub muscle: Muscle,
    /// Activation source.
    pub drive: Drive,
    /// Outer-end protocol.
    pub protocol: Protocol,
    /// Initial state.
    pub initial: Initial,
    /// Integrator settings.
    pub solver: SolverOptions,
    /// Output settings.
    pub output: OutputOptions,
    /// Warnings found while checking (e.g. lengthening beyond `B`).
    pub warnings: Vec<String>,
    /// The scenario as JSON after overrides (what was run).
    pub resolved: Value,
}

impl Scenario {
    /// Checks a parsed scenario; all problems at once.
    pub fn from_value(v: &Value) -> Result<Self, ScenarioError> {
        check::scenario(v).map_err(ScenarioError::Invalid)
    }

    /// Parses and checks JSON text.
    pub fn from_json(text: &str) -> Result<Self, ScenarioError> {
        let v: Value = read::parse_json(text).map_err(|e| ScenarioError::Syntax {
            line: e.line,
            column: e.column,
            message: format!("{} = {}: {}", e.path, e.token.as_deref().unwrap_or("?"), e.rule),
        })?;
        Self::from_value(&v)
    }

    /// Number of samples on the output grid, `floor(duration · rate) + 1`.
    pub fn sample_count(&self) -> u64 {
        grid_count(self.duration, self.output.rate)
    }
}

/// `floor(duration · rate) + 1`, robust to the rounding of products such as `0.3 · 10000`.
pub fn grid_count(duration: f64, rate: f64) -> u64 {
    let x = duration * rate;
    let r = x.round();
    let n = if (x - r).abs() <= 1e-9 * r.max(1.0) { r } else { x.floor() };
    n as u64 + 1
}

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// Not JSON.
    #[error("not valid JSON at line {line}, column {column}: {message}")]
    Syntax {
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// Parser message.
        message: String,
    },
    /// JSON, but fields break the rules.
    #[error("{} problem(s) in the scenario:\n{}", .0.len(), .0.iter().map(|i| format!("  {i}")).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<Issue>),
}
