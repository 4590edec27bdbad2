//! Scenario settings outside the muscle and protocol: the integration method, solver
//! tolerances and budgets, the output grid and the optional initial state.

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

/// `floor(duration · rate) + 1`, robust to the rounding of products such as `0.3 · 10000`.
pub fn grid_count(duration: f64, rate: f64) -> u64 {
    let x = duration * rate;
    let r = x.round();
    let n = if (x - r).abs() <= 1e-9 * r.max(1.0) { r } else { x.floor() };
    n as u64 + 1
}
