//! The paper's closed forms for one muscle, as `sedof analytic` reports them and the
//! Python package's `sedof.analytic()` returns them: Hill's `A` and `B` (Eqs. 13-14),
//! `A_rel`, `l_M,max` (Eq. 15), the maintenance heat coefficient `c_h0` (Eqs. 23-25) and
//! `h_0` (Eq. 22).
//!
//! The muscle is a scenario's, at the operating point `sedof hill` sweeps (full
//! activation, the isometric equilibrium at the protocol's initial length, the closure's
//! kappa), or one given by its parameters (a geared muscle; the defaults are the paper's
//! median piglet muscle of Section 3.1: 30 N, kappa 0.2, 1000 N·s/m, R_PDE 0).

use crate::sweep::Setup;
use sedof_core::analytic::HillParams;
use sedof_core::model::{default_c_h0, Closure};
use sedof_core::scenario::Scenario;
use serde_json::{json, Value};

/// The closed forms of one muscle.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedForms {
    /// The parameters of Eqs. 13-15.
    pub p: HillParams,
    /// The closure.
    pub closure: Closure,
    /// Isometric force `F_M,0` in N.
    pub f_m0: f64,
    /// `c_h0` the muscle uses (scenario value, default or given).
    pub c_h0: f64,
    /// Where `c_h0` comes from, in words.
    pub c_h0_source: &'static str,
    /// Scenario name, when there is one.
    pub scenario: Option<String>,
}

/// A parameter outside its range: its name, its value and the rule.
#[derive(Debug, Clone, PartialEq)]
pub struct BadParam {
    /// Parameter name (`kappa`, `f_ae_max`, ...).
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// The rule it breaks.
    pub rule: &'static str,
}

/// The message when kappa and R_PDE are both 0 (no finite `l_M,max`).
pub const BOTH_ZERO: &str = "A = 0 (Eq. 13) and l_M,max is infinite";

fn closure_name(c: Closure) -> &'static str {
    match c {
        Closure::Equilibrium => "equilibrium",
        Closure::Gearing { .. } => "gearing",
    }
}

fn default_source(closure: Closure) -> &'static str {
    match closure {
        Closure::Gearing { kappa } if kappa > 0.0 => "default (kappa/(1-kappa))², Eqs. 23-25",
        _ => "default (R_PDE/(1-R_PDE))², A_rel² at kappa = 0",
    }
}

impl ClosedForms {
    /// A scenario's muscle at its operating point. Errors: the operating point cannot be
    /// set up, or kappa = 0 with R_PDE = 0 (both as text).
    pub fn of_scenario(scenario: &Scenario) -> Result<Self, String> {
        // The same operating point as `sedof hill`, so that both report one A_rel, l_M,max.
        let setup = Setup::new(scenario).map_err(|e| e.to_string())?;
        let m = scenario.muscle();
        if setup.predicted.kappa == 0.0 && setup.predicted.r_pde == 0.0 {
            return Err(format!("muscle.r_pde = 0 with kappa = 0: {BOTH_ZERO}"));
        }
        Ok(ClosedForms {
            p: setup.predicted,
            closure: m.closure,
            f_m0: setup.f_m0,
            c_h0: m.c_h0(),
            c_h0_source: if m.c_h0.is_some() { "scenario muscle.c_h0" } else { default_source(m.closure) },
            scenario: Some(scenario.name().to_string()),
        })
    }

    /// A geared muscle given by its parameters (`f_m0` defaults to `f_ae_max`). Every
    /// parameter out of range is listed; an empty list with an error means kappa and
    /// R_PDE are both 0 ([`BOTH_ZERO`]).
    pub fn of_params(
        kappa: f64,
        f_ae_max: f64,
        d_pde_max: f64,
        r_pde: f64,
        f_m0: Option<f64>,
    ) -> Result<Self, Vec<BadParam>> {
        let f_m0 = f_m0.unwrap_or(f_ae_max);
        let mut bad = Vec::new();
        let mut need = |ok: bool, name: &'static str, value: f64, rule: &'static str| {
            if !ok {
                bad.push(BadParam { name, value, rule });
            }
        };
        need(kappa.is_finite() && (0.0..1.0).contains(&kappa), "kappa", kappa, "must be in [0, 1)");
        need(f_ae_max.is_finite() && f_ae_max > 0.0, "f_ae_max", f_ae_max, "must be > 0");
        need(d_pde_max.is_finite() && d_pde_max > 0.0, "d_pde_max", d_pde_max, "must be > 0");
        need(r_pde.is_finite() && (0.0..1.0).contains(&r_pde), "r_pde", r_pde, "must be in [0, 1)");
        need(f_m0.is_finite() && f_m0 > 0.0, "f_m0", f_m0, "must be > 0");
        if !bad.is_empty() || (kappa == 0.0 && r_pde == 0.0) {
            return Err(bad);
        }
        // The parameters describe a geared muscle; at kappa = 0 its steady states are C.1's.
        let closure = Closure::Gearing { kappa };
        Ok(ClosedForms {
            p: HillParams { f_ae_max, d_pde_max, r_pde, kappa },
            closure,
            f_m0,
            c_h0: default_c_h0(closure, r_pde),
            c_h0_source: default_source(closure),
            scenario: None,
        })
    }

    /// The same with a given `c_h0` (>= 0; `Err` names the rule).
    pub fn with_c_h0(mut self, c_h0: f64) -> Result<Self, &'static str> {
        if !(c_h0.is_finite() && c_h0 >= 0.0) {
            return Err("must be >= 0");
        }
        self.c_h0 = c_h0;
        self.c_h0_source = "given";
        Ok(self)
    }

    /// The closure's name (`gearing`, `equilibrium`).
    pub fn closure_name(&self) -> &'static str {
        closure_name(self.closure)
    }

    /// Maintenance heat rate `h_0` in W (Eq. 22).
    pub fn maintenance_heat(&self) -> f64 {
        self.p.maintenance_heat(self.c_h0, self.f_m0)
    }

    /// The `sedof analytic --json` document.
    pub fn to_json(&self) -> Value {
        let (p, f_m0) = (&self.p, self.f_m0);
        json!({
            "scenario": self.scenario,
            "closure": self.closure_name(),
            "inputs": {"kappa": p.kappa, "f_ae_max": p.f_ae_max, "d_pde_max": p.d_pde_max, "r_pde": p.r_pde, "f_m0": f_m0},
            "a": p.a(f_m0), "b": p.b(), "a_rel": p.a_rel(f_m0), "v_max": p.v_max(f_m0), "c_h0": self.c_h0,
            "c_h0_source": self.c_h0_source,
            "maintenance_heat": self.maintenance_heat(), "kappa_d_pde_max": p.kappa * p.d_pde_max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_piglet_muscle_has_the_papers_closed_forms() {
        let c = ClosedForms::of_params(0.2, 30.0, 1000.0, 0.0, None).unwrap();
        let j = c.to_json();
        assert_eq!(j["closure"], "gearing");
        assert!(j["scenario"].is_null());
        // Eq. 14 at R_PDE = 0: B = kappa · F_AE,max / D_PDE,max... as HillParams computes it.
        assert_eq!(j["b"].as_f64(), Some(c.p.b()));
        assert_eq!(j["a"].as_f64(), Some(c.p.a(30.0)));
        assert_eq!(j["c_h0"].as_f64(), Some((0.2f64 / 0.8).powi(2)));
        assert_eq!(j["kappa_d_pde_max"].as_f64(), Some(200.0));
        assert_eq!(j["inputs"]["f_m0"].as_f64(), Some(30.0));
    }

    #[test]
    fn every_bad_parameter_is_named_and_both_zero_is_refused() {
        let bad = ClosedForms::of_params(1.5, -1.0, 1000.0, 0.1, None).unwrap_err();
        let names: Vec<_> = bad.iter().map(|b| b.name).collect();
        assert_eq!(names, ["kappa", "f_ae_max", "f_m0"]);
        assert_eq!(ClosedForms::of_params(0.0, 30.0, 1000.0, 0.0, None).unwrap_err(), vec![]);
        let c = ClosedForms::of_params(0.2, 30.0, 1000.0, 0.0, None).unwrap();
        assert_eq!(c.clone().with_c_h0(-1.0), Err("must be >= 0"));
        assert_eq!(c.with_c_h0(0.5).unwrap().c_h0_source, "given");
    }

    #[test]
    fn a_scenario_is_evaluated_at_its_operating_point() {
        let sc = Scenario::from_json(include_str!("../../../scenarios/isotonic-clamp.json")).unwrap();
        let c = ClosedForms::of_scenario(&sc).unwrap();
        assert_eq!(c.scenario.as_deref(), Some("isotonic-clamp"));
        assert!(c.f_m0 > 0.0 && c.f_m0 <= sc.muscle().f_ae_max);
        assert_eq!(c.to_json()["v_max"].as_f64(), Some(c.p.v_max(c.f_m0)));
    }
}
