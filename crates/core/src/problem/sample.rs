//! One output sample: the snapshot plus energetics (paper Section 3.2) and the running
//! energy balance `W_M = W_AE + Q_PDE + Q_SDE + ΔE_SE + ΔE_PEE + Q_events` (`ΔE_PEE = 0`
//! without a parallel elastic element).

use super::eval::{se_energy, Snapshot};
use super::{Event, Mechanics, Phase, Problem};

/// Below this `|dl_M/dt|` in m/s the emergent gearing ratio is not reported.
pub const KAPPA_EFF_MIN_SPEED: f64 = 1e-9;

/// Work and losses booked at events so far.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventTotals {
    /// Work done on the muscle at events in J.
    pub work: f64,
    /// Energy lost at events in J.
    pub loss: f64,
}

impl EventTotals {
    /// Adds one event.
    pub fn add(&mut self, e: &Event) {
        self.work += e.work;
        self.loss += e.loss;
    }
}

/// Everything logged at one output time (each number's name, unit and description:
/// [`super::quantity::QUANTITIES`]). Units SI; velocities are time derivatives of
/// lengths (shortening negative).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// The instantaneous mechanics.
    pub state: Snapshot,
    /// Emergent gearing ratio `(dl_SE/dt) / (dl_M/dt)`; `None` while `|dl_M/dt|` is
    /// below `KAPPA_EFF_MIN_SPEED` (m/s).
    pub kappa_eff: Option<f64>,
    /// Commanded muscle length in m (kinematic phases).
    pub cmd_length: Option<f64>,
    /// Commanded force in N (force-clamp phases).
    pub cmd_force: Option<f64>,
    /// Load velocity in m/s (inertial phases, after release).
    pub load_velocity: Option<f64>,
    /// `P_M = F_M · dl_M/dt` in W (power into the muscle).
    pub p_m: f64,
    /// `P_AE = F_AE · dl_AE/dt` in W.
    pub p_ae: f64,
    /// `P_PDE = d_PDE · (dl_AE/dt)²` in W (dissipated; the shortening heat rate `h`).
    pub p_pde: f64,
    /// `P_SE = F_SE · dl_SE/dt` in W (under gearing `F_M · dl_SE/dt`).
    pub p_se: f64,
    /// `P_SDE = d_SE · (dl_SE/dt)²` in W.
    pub p_sde: f64,
    /// Stored SE energy in J.
    pub e_se: f64,
    /// `P_PEE = F_PEE · dl_AE/dt = dE_PEE/dt` in W (0 without a PEE).
    pub p_pee: f64,
    /// Energy stored in the parallel elastic element in J (0 without a PEE).
    pub e_pee: f64,
    /// `W_M` including event work, in J.
    pub w_m: f64,
    /// `W_AE` in J.
    pub w_ae: f64,
    /// `Q_PDE` in J.
    pub q_pde: f64,
    /// `Q_SDE` in J.
    pub q_sde: f64,
    /// Energy lost at events in J.
    pub q_events: f64,
    /// Maintenance heat so far, `Q_h0 = ∫ h_0 dt` in J (a quadrature state). Not part of
    /// the mechanical balance (`residual`); with `Q_PDE + Q_SDE` it is the heat of
    /// Eq. (20) released so far, so `∫ H dt = -∫ P_M dt + Q_PDE + Q_SDE + Q_h0`.
    pub q_h0: f64,
    /// `W_M - (W_AE + Q_PDE + Q_SDE + ΔE_SE + ΔE_PEE + Q_events)` in J.
    pub residual: f64,
    /// Maintenance heat rate `h_0 = c_h0 · F_AE,max · l_M,max · q · f_L(l_AE)` in W.
    pub h0: f64,
    /// Enthalpy rate `H = -F_M · dl_M/dt + h + h_0` in W (Eq. 20), with `h = P_PDE`
    /// (plus `P_SDE` with serial damping).
    pub enthalpy_rate: f64,
    /// Mechanical efficiency `-F_M · dl_M/dt / H` (Eq. 21) where the muscle shortens and
    /// does work; `None` otherwise.
    pub efficiency: Option<f64>,
    /// `P_SE / P_M` (Section 3.3) where `|P_M|` is not negligible.
    pub se_share: Option<f64>,
    /// AE-side energy rate `H_AE = -F_AE · dl_AE/dt + h_0` in W: the mechanical power the
    /// active element supplies (of which the PDE turns `h` into heat) plus the
    /// maintenance heat. `H_AE = H + P_SE` (`H` of Eq. 20 with `P_SDE` in `h`; `P_SE` is
    /// `dE_SE/dt` for an elastic SE): it leaves out what the SE stores or returns, so
    /// during a transient the SE's recoil does not count as the muscle's turnover. At an
    /// equilibrium-closure steady state (`dl_SE/dt = 0`) it equals `H`; under gearing it
    /// is `H + F_M · dl_SE/dt` (the geared SE's work, which Eq. 20 counts as enthalpy).
    pub ae_rate: f64,
    /// AE-side efficiency `-F_M · dl_AE/dt / H_AE`: the work the contractile side (AE and
    /// PDE) delivers into the SE per energy it turns over, where that work is positive;
    /// `None` otherwise. Equals Eq. (21) at an equilibrium-closure steady state.
    pub ae_efficiency: Option<f64>,
}

impl Problem {
    /// Maintenance heat rate `h_0 = c_h0 · F_AE,max · l_M,max · q · f_L(l_AE)` in W:
    /// Eq. (22) for the fully active muscle at optimal length, scaled by the active
    /// fraction `q · f_L`, i.e. by the number of active cross-bridges. `s.f_m0` is
    /// `q · F_AE,max · f_L(l_AE)`.
    #[inline]
    pub fn maintenance_heat_rate(&self, s: &Snapshot) -> f64 {
        self.c_h0 * self.v_max * s.f_m0
    }

    /// Builds the output sample at `(t, y)` of phase `ph`.
    pub fn sample(&self, ph: &Phase, t: f64, y: &[f64], ev: &EventTotals) -> Sample {
        let s = self.snapshot(ph, t, y);
        let lay = &ph.layout;
        let e_se = se_energy(self, lay, &s, y);
        let w_m = y[lay.w_m] + ev.work;
        let w_ae = y[lay.w_ae];
        let q_pde = y[lay.q_pde];
        let q_sde = lay.q_sde.map_or(0.0, |i| y[i]);
        let e_pee = self.muscle.e_pee(s.l_ae);
        // Without a PEE the paper's balance exactly (no `+ 0.0` that could turn a -0 into 0).
        let residual = match self.muscle.parallel {
            None => w_m - (w_ae + q_pde + q_sde + (e_se - self.e_se0()) + ev.loss),
            Some(_) => w_m - (w_ae + q_pde + q_sde + (e_se - self.e_se0()) + (e_pee - self.e_pee0()) + ev.loss),
        };
        let p_m = s.f_m * s.v_m;
        let p_pde = s.d_pde * s.v_ae * s.v_ae;
        let p_sde = s.d_se * s.v_se * s.v_se;
        // Eq. (22) at full activation and optimal length, scaled by q · f_L(l_AE).
        let h0 = self.maintenance_heat_rate(&s);
        let enthalpy_rate = -p_m + p_pde + p_sde + h0;
        let efficiency = (s.v_m < 0.0 && -p_m > 0.0 && enthalpy_rate > 0.0).then(|| -p_m / enthalpy_rate);
        let p_se = match lay.w_se {
            Some(_) => s.f_m * s.v_se,
            None => s.f_se * s.v_se,
        };
        let p_ae = s.f_ae * s.v_ae;
        let ae_rate = -p_ae + h0;
        let ae_work = -s.f_m * s.v_ae;
        let ae_efficiency = (ae_work > 0.0 && ae_rate > 0.0).then(|| ae_work / ae_rate);
        let significant = 1e-12 * self.muscle.f_ae_max * self.v_max.max(1e-12);
        Sample {
            kappa_eff: (s.v_m.abs() > KAPPA_EFF_MIN_SPEED).then(|| s.v_se / s.v_m),
            cmd_length: matches!(ph.mech, Mechanics::Kinematic { .. }).then_some(s.l_m),
            cmd_force: match ph.mech {
                Mechanics::ForceClamp { force, .. } => Some(force),
                _ => None,
            },
            load_velocity: matches!(ph.mech, Mechanics::Inertial { .. }).then_some(s.v_m),
            p_m,
            p_ae,
            p_pde,
            p_se,
            p_sde,
            e_se,
            p_pee: s.f_pee * s.v_ae,
            e_pee,
            w_m,
            w_ae,
            q_pde,
            q_sde,
            q_events: ev.loss,
            q_h0: y[lay.q_h0],
            residual,
            h0,
            enthalpy_rate,
            efficiency,
            se_share: (p_m.abs() > significant).then(|| p_se / p_m),
            ae_rate,
            ae_efficiency,
            state: s,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::integrate::{self, Control, VecSink};
    use crate::problem::{Problem, Sample};
    use crate::scenario::Scenario;

    fn run(closure: &str, protocol: &str, duration: f64) -> Vec<Sample> {
        let text = format!(
            r#"{{"name": "t", "duration": {duration},
            "muscle": {{"f_ae_max": 30, "d_pde_max": 1000, "r_pde": 0.01, "c_h0": 0.0625,
                       "serial": {{"law": "linear", "slack_length": 0.01, "stiffness": 30000}}{closure}}},
            "activation": 1.0, "protocol": {protocol}}}"#
        );
        let p = Problem::new(&Scenario::from_json(&text).unwrap()).unwrap();
        let mut sink = VecSink::default();
        let r = integrate::run(&p, &mut sink, &Control::default());
        assert!(r.outcome.is_ok());
        sink.samples
    }

    /// Issue 15: `H_AE = -P_AE + h_0 = H + P_SE` at every sample, and after a quick release
    /// (the SE recoils) it is far below Eq. (20)'s `H`, while the two agree once the
    /// release has settled (`dl_SE/dt -> 0`).
    #[test]
    fn ae_side_rate_leaves_out_the_se_recoil() {
        let release = r#"{"type": "inertial", "length": 0.06, "release": 0.2, "mass": 0.5}"#;
        let samples = run("", release, 0.35);
        for s in &samples {
            let scale = s.enthalpy_rate.abs().max(s.p_se.abs()).max(s.h0);
            assert!((s.ae_rate - (s.enthalpy_rate + s.p_se)).abs() <= 1e-12 * scale, "t = {}", s.state.t);
            assert!((s.ae_rate - (-s.p_ae + s.h0)).abs() <= 1e-15 * scale.max(1.0));
        }
        let early = samples.iter().find(|s| (s.state.t - 0.2014).abs() < 1e-9).unwrap();
        let (excess, ae_excess) = (early.enthalpy_rate - early.h0, early.ae_rate - early.h0);
        assert!(ae_excess < 0.05 * excess, "{ae_excess} vs {excess}");
        assert!(early.ae_efficiency.unwrap() < 0.5 * early.efficiency.unwrap());
        let last = samples.last().unwrap();
        assert!((last.ae_rate / last.enthalpy_rate - 1.0).abs() < 1e-4, "{} vs {}", last.ae_rate, last.enthalpy_rate);
        assert!((last.ae_efficiency.unwrap() - last.efficiency.unwrap()).abs() < 1e-4);
    }

    /// Under gearing the two differ even on a steady ramp, by the geared SE's power
    /// `F_M · kappa · dl_M/dt` (which Eq. 20 counts as enthalpy).
    #[test]
    fn under_gearing_ae_side_rate_differs_by_the_geared_se_power() {
        let ramp = r#"{"type": "isovelocity", "length": 0.06, "start": 0.0, "velocity": -0.05}"#;
        let samples = run(r#", "closure": {"type": "gearing", "kappa": 0.2}"#, ramp, 0.05);
        let last = samples.last().unwrap();
        let geared = last.state.f_m * 0.2 * last.state.v_m;
        assert!(geared < -1e-3, "{geared}");
        assert!((last.ae_rate - (last.enthalpy_rate + geared)).abs() < 1e-12 * last.enthalpy_rate);
    }
}
