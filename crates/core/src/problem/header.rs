//! The run header: what every sink learns once, before the first sample.
//!
//! It names the run and carries the closed forms of the muscle's Hill relation at full
//! activation and optimal length, `F_M,0 = F_AE,max` (Eqs. 13-15 with the closure's
//! kappa, Eq. 8; `c_h0` of Eq. 22), and the output grid. Sinks read it in
//! [`Sink::begin`](crate::integrate::Sink::begin) instead of reaching back into the
//! scenario or the problem.

use crate::analytic::HillParams;
use crate::model::{Closure, Muscle};
use crate::scenario::{grid_count, Method, Scenario};

/// Built once per problem from its checked scenario; read-only for sinks.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RunHeader {
    /// Scenario name.
    pub name: String,
    /// Scenario description, empty when the scenario has none.
    pub description: String,
    /// The scenario with every default filled in, as compact JSON.
    pub resolved: String,
    /// Protocol kind (`isometric`, `isovelocity`, ...).
    pub protocol: &'static str,
    /// Simulated time in s.
    pub duration: f64,
    /// Output rate in samples per second.
    pub rate: f64,
    /// Grid samples the run produces when it completes, `floor(duration · rate) + 1`.
    pub expected_samples: u64,
    /// Integration method asked for.
    pub method: Method,
    /// Closed forms of the muscle.
    pub closed_forms: ClosedForms,
    /// Version of sedof that ran it.
    pub version: &'static str,
}

/// The muscle's closed-form Hill relation at `F_M,0 = F_AE,max`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ClosedForms {
    /// `equilibrium` or `gearing`.
    pub closure: &'static str,
    /// The closure's parameters (kappa, `F_AE,max`, `D_PDE,max`, `R_PDE`).
    pub hill: HillParams,
    /// `F_M,0 = F_AE,max` in N.
    pub f_m0: f64,
    /// Hill's `a` (Eq. 13) in N.
    pub hill_a: f64,
    /// Hill's `b` (Eq. 14) in m/s.
    pub hill_b: f64,
    /// `a / F_M,0`.
    pub hill_a_rel: f64,
    /// Maximum shortening speed `l_M,max` (Eq. 15) in m/s.
    pub v_max: f64,
    /// Maintenance heat coefficient `c_h0` (Eq. 22).
    pub c_h0: f64,
    /// True when `c_h0` was given in the scenario, false when it is the default.
    pub c_h0_given: bool,
}

impl ClosedForms {
    /// The closed forms of `muscle`.
    pub fn of(muscle: &Muscle) -> Self {
        let hill = muscle.hill();
        let f0 = muscle.f_ae_max;
        ClosedForms {
            closure: match muscle.closure {
                Closure::Equilibrium => "equilibrium",
                Closure::Gearing { .. } => "gearing",
            },
            hill,
            f_m0: f0,
            hill_a: hill.a(f0),
            hill_b: hill.b(),
            hill_a_rel: hill.a_rel(f0),
            v_max: hill.v_max(f0),
            c_h0: muscle.c_h0(),
            c_h0_given: muscle.c_h0.is_some(),
        }
    }
}

impl RunHeader {
    /// The header of a run of `scenario`.
    pub fn of(scenario: &Scenario) -> Self {
        RunHeader {
            name: scenario.name().to_string(),
            description: scenario.description().unwrap_or_default().to_string(),
            resolved: serde_json::to_string(scenario.resolved()).expect("a JSON value serialises"),
            protocol: scenario.protocol().kind(),
            duration: scenario.duration(),
            rate: scenario.output().rate,
            expected_samples: grid_count(scenario.duration(), scenario.output().rate),
            method: scenario.solver().method,
            closed_forms: ClosedForms::of(scenario.muscle()),
            version: env!("CARGO_PKG_VERSION"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_carries_the_grid_and_the_closed_forms_of_the_scenario() {
        let text = include_str!("../../../../scenarios/quick-release.json");
        let sc = Scenario::from_json(text).unwrap();
        let h = RunHeader::of(&sc);
        assert_eq!(h.name, sc.name());
        assert_eq!(h.expected_samples, sc.sample_count());
        assert_eq!(h.protocol, sc.protocol().kind());
        let hill = sc.muscle().hill();
        let f0 = sc.muscle().f_ae_max;
        // Eq. 15: v_max = b · F_M,0 / a.
        assert!((h.closed_forms.v_max - h.closed_forms.hill_b * f0 / h.closed_forms.hill_a).abs() < 1e-12);
        assert_eq!(h.closed_forms.hill_a, hill.a(f0));
        let back: serde_json::Value = serde_json::from_str(&h.resolved).unwrap();
        assert_eq!(&back, sc.resolved());
    }
}
