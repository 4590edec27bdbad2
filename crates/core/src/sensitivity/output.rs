//! What a run with sensitivities returns: the samples on the scenario's output grid and,
//! per direction, the derivative of every column at every sample.

/// The columns of a run with sensitivities, in order (names as in the CSV and MCAP
/// outputs, `crate::problem::quantity`): the snapshot quantities, the powers, the elastic
/// energies, the work and heat quadratures with the events' work and loss, the heat and
/// enthalpy rates and the energy balance's residual. Not columns: the optional ratios
/// (`kappa_eff`, `efficiency`, `se_share`, `ae_efficiency`) and the commanded values
/// (`cmd_length`, `cmd_force`, `load_velocity`: `l_m`, the clamp force, `v_m`).
pub const COLUMNS: [&str; 36] = [
    "q",
    "u",
    "l_m",
    "l_se",
    "l_ae",
    "v_m",
    "v_se",
    "v_ae",
    "a_m",
    "f_m",
    "f_se",
    "f_ae",
    "f_m0",
    "f_pde",
    "d_pde",
    "f_pee",
    "p_m",
    "w_ae",
    "q_pde",
    "q_h0",
    "f_sde",
    "d_se",
    "p_ae",
    "p_pde",
    "p_se",
    "p_sde",
    "p_pee",
    "e_se",
    "e_pee",
    "w_m",
    "q_sde",
    "q_events",
    "residual",
    "h0",
    "enthalpy_rate",
    "ae_rate",
];

/// What the integrator's error test covers in a run with sensitivities.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ErrorControl {
    /// State and sensitivities: every derivative is accurate to the tolerances (CVODES'
    /// `errconS = true`). The default.
    #[default]
    Full,
    /// The state only: the sensitivities ride on the state's steps, and are then the
    /// derivatives of the computed (discrete) solution along that step sequence (the
    /// augmented Runge-Kutta step is the forward-mode derivative of the state's step);
    /// about half the steps. What a fit's Jacobian needs.
    State,
}

/// Samples and their derivatives.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensitivities {
    /// Direction names (the scenario paths), in the order asked.
    pub directions: Vec<String>,
    /// The columns computed (all of [`COLUMNS`], or those asked for), in this order.
    pub columns: Vec<&'static str>,
    /// Sample times in s (the output grid).
    pub t: Vec<f64>,
    /// `values[i * columns.len() + c]`: column `c` at sample `i`.
    pub values: Vec<f64>,
    /// `derivatives[(k * t.len() + i) * columns.len() + c]`: d column `c` at sample `i` /
    /// d direction `k`.
    pub derivatives: Vec<f64>,
    /// Accepted steps of the augmented integration.
    pub steps: u64,
}

impl Sensitivities {
    /// The index of a column by name (`None` if it is not one of this run's columns).
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| *c == name)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True without samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Column `c` at sample `i`.
    pub fn value(&self, i: usize, c: usize) -> f64 {
        self.values[i * self.columns.len() + c]
    }

    /// d column `c` at sample `i` / d direction `k`.
    pub fn derivative(&self, k: usize, i: usize, c: usize) -> f64 {
        self.derivatives[(k * self.t.len() + i) * self.columns.len() + c]
    }

    /// A whole column over the samples.
    pub fn series(&self, c: usize) -> Vec<f64> {
        (0..self.len()).map(|i| self.value(i, c)).collect()
    }

    /// A column's derivative over the samples.
    pub fn derivative_series(&self, k: usize, c: usize) -> Vec<f64> {
        (0..self.len()).map(|i| self.derivative(k, i, c)).collect()
    }
}
