//! Problems with closed-form solutions, and the harness that runs every integrator on
//! them (paper references are to Günther & Schmitt, "A macroscopic ansatz to deduce the
//! Hill relation").
//!
//! The module is public but hidden from the docs so that the root integration tests can
//! compare CLI output with the same closed forms; it holds no simulator code.
//!
//! # Equilibrium closure on a plateau with a linear SE
//!
//! With `f_L = 1`, `F_AE = G = q · F_AE,max` is constant between events, and with
//! `F_SE = k · (l_SE - l_slack)` (SE taut) Eq. (C.1) at a constant outer velocity `v`
//! becomes an ODE for the force `F = F_SE` alone. Eq. (4) is linear in the force,
//! `d_PDE(F) = c1 · F + c0` with `c1 = D_PDE,max · (1 - R_PDE) / F_AE,max` and
//! `c0 = D_PDE,max · R_PDE`, so
//!
//! ```text
//! dF/dt = k · (v + (G - F) / (c1·F + c0)) = k · a · (F* - F) / d_PDE(F),
//! a = 1 - c1·v,   F* = (G + c0·v) / a,
//! ```
//!
//! where `F*` is the steady force, i.e. the solution of `v = (F - G) / d_PDE(F)`
//! (the kappa = 0 Hill hyperbola of Eqs. 10, 13-14). The ODE is separable. With the
//! distance to the steady state `x = F* - F` and `d_PDE(F) = d_PDE(F*) - c1·x`:
//!
//! ```text
//! k · a · (t - t0) = d_PDE(F*) · ln(x0 / x) - c1 · (x0 - x)
//! ```
//!
//! which is the closed-form `t(F)`. For `v = 0` it is the isometric SE loading
//! (`G > F0`) and unloading (`G < F0`) of Appendix C; for a small deviation it is an
//! exponential with the linearised time constant `tau = d_PDE(F*) / (k · a)`, which is
//! `d_PDE(F_AE) / k_SE` after a small isometric length step. It needs `a > 0`, i.e. a
//! lengthening speed below Hill's `B = F_AE,max / (D_PDE,max · (1 - R_PDE))` (Eq. 14 at
//! kappa = 0), and `F >= 0` throughout (the SE never goes slack).
//!
//! # Sloped force-length law (Appendix A)
//!
//! With `F_AE = q·F_AE,max·(1 + s·(l_AE - l_ref))` (slope `k_AE = q·F_AE,max·s`) and the
//! linear SE, an isovelocity ramp settles on a line of constant `kappa = v_SE / v_M`.
//! Differentiating `F_AE - F_SE = (kappa - 1)·v·d_PDE(F_SE)` along it gives
//! `k_AE·(1 - kappa) - k_SE·kappa + c1·k_SE·v·kappa·(1 - kappa) = 0`, whose root
//! near Eq. (A.2) is [`kappa_linear_laws`]; without damping (`c1·v -> 0`) it is
//! Eq. (A.2), `kappa = k_AE / (k_AE + k_SE)`.
//!
//! # Gearing closure (Eqs. 6-9)
//!
//! The force balance `F_M = F_AE + d_PDE(F_M) · (1 - kappa) · v` with Eq. (6),
//! `F_AE = F_M,0 + d_PDE(F_M,0) · kappa · v`, is linear in `F_M` ([`gearing_force`]).
//!
//! # What the tests here check, and how strictly
//!
//! Every method of [`crate::scenario::Method::ALL`] runs every case:
//!
//! * the exact `l_SE(t)` of loading/unloading, shortening and lengthening ramps, length
//!   steps and events at the duration, on the output grid (so dense output is checked
//!   too), within [`NORM_BOUND`] in the tolerance-scaled norm, and the energy
//!   quadratures `W_M` (length-step work included) and `W_AE` against their closed
//!   forms within [`QUADRATURE_BOUND`];
//! * convergence: each 100-fold tightening of the tolerances cuts the error at least
//!   5-fold, four decades at least 100-fold;
//! * a stiff case (`-k_SE / d_PDE` up to -6e6 1/s) within the same bound, with `auto`
//!   switching to BDF and taking fewer than half the steps of `dopri5`;
//! * steady states: the isovelocity force on `v = (F - F_AE) / d_PDE(F)` within the force
//!   error the `l_SE` bound allows; force clamp and isovelocity giving the same point
//!   (bidirectionality) for both closures;
//! * the small-step relaxation time `d_PDE(F_AE) / k_SE` within 0.3 % (0.1 % is the
//!   linearisation error of a 1 µm step);
//! * Appendix B's rounded numbers to half a unit of their last digit, the simulated
//!   values to rounding against Eqs. (6, 9, 11);
//! * Appendix A: `kappa_eff` against the exact linear-law value to 1e-6 and against
//!   Eq. (A.2) within 1 % where `|c1 · k_SE · v| / (k_AE + k_SE)` is 0.44 %.

/// Bound on the scaled global error `max |y - y_exact| / (atol + rtol · |y_exact|)` that
/// every integrator must meet on the closed-form cases. Local error control bounds the
/// error per step, not the accumulated error, so the bound is a small multiple of 1. At
/// `rtol = 1e-8`, `atol = 1e-12` the worst measured value over the cases is about 9
/// (`tr_bdf2`, the only second-order method, on the isovelocity shortening ramp); the
/// explicit methods stay below 2.
pub const NORM_BOUND: f64 = 20.0;

/// Bound on the error of the energy quadratures `W_M`, `W_AE` (integrated as states),
/// scaled by `atol + rtol · max_t |W|`. A quadrature is not contractive: it accumulates
/// the error of the states it integrates over the whole run (for an isometric run
/// `W_AE = -F_AE · Δl_SE` exactly, and every Runge-Kutta or BDF step keeps that linear
/// relation, so the quadrature carries the `l_SE` error times `F_AE`). The worst measured
/// value is about 50 (`tr_bdf2`); the other methods stay below 25.
pub const QUADRATURE_BOUND: f64 = 100.0;

/// Parameters of a muscle with a force-length plateau and a linear SE.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateauLinear {
    /// `F_AE,max` in N.
    pub f_ae_max: f64,
    /// `D_PDE,max` in N·s/m.
    pub d_pde_max: f64,
    /// `R_PDE`, dimensionless.
    pub r_pde: f64,
    /// SE stiffness `k` in N/m.
    pub stiffness: f64,
    /// SE slack length in m.
    pub slack: f64,
}

impl PlateauLinear {
    /// `c0 = D_PDE,max · R_PDE` in N·s/m.
    pub fn c0(&self) -> f64 {
        self.d_pde_max * self.r_pde
    }

    /// `c1 = D_PDE,max · (1 - R_PDE) / F_AE,max` in s/m.
    pub fn c1(&self) -> f64 {
        self.d_pde_max * (1.0 - self.r_pde) / self.f_ae_max
    }

    /// `d_PDE(F)` in N·s/m (Eq. 4).
    pub fn d_pde(&self, f: f64) -> f64 {
        self.c1() * f + self.c0()
    }

    /// The steady force `F*` at outer velocity `v` with active force `g`: the solution of
    /// `v = (F - g) / d_PDE(F)`. `None` at or beyond the lengthening limit `v >= 1/c1`.
    pub fn steady_force(&self, g: f64, v: f64) -> Option<f64> {
        let a = 1.0 - self.c1() * v;
        (a > 0.0).then(|| (g + self.c0() * v) / a)
    }

    /// The steady velocity `(F - g) / d_PDE(F)` at force `f` in m/s.
    pub fn steady_velocity(&self, f: f64, g: f64) -> f64 {
        (f - g) / self.d_pde(f)
    }

    /// Linearised relaxation time constant `d_PDE(F*) / (k · a)` in s at velocity `v`.
    pub fn tau(&self, g: f64, v: f64) -> f64 {
        let a = 1.0 - self.c1() * v;
        self.d_pde(self.steady_force(g, v).expect("v below the lengthening limit")) / (self.stiffness * a)
    }

    /// The closed form `t(F) - t0`: time to go from `f0` to `f` at constant `g`, `v`.
    pub fn time_between(&self, f0: f64, f: f64, g: f64, v: f64) -> f64 {
        let a = 1.0 - self.c1() * v;
        let f_star = self.steady_force(g, v).expect("v below the lengthening limit");
        let (x0, x) = (f_star - f0, f_star - f);
        (self.d_pde(f_star) * (x0 / x).ln() - self.c1() * (x0 - x)) / (self.stiffness * a)
    }

    /// Time from `f0` until the distance to the steady force has shrunk by `factor`
    /// (by the closed form: the approach is slower than `tau` while `d_PDE` is large).
    pub fn settling_time(&self, f0: f64, g: f64, v: f64, factor: f64) -> f64 {
        let f_star = self.steady_force(g, v).expect("v below the lengthening limit");
        self.time_between(f0, f_star - factor * (f_star - f0), g, v)
    }

    /// The force after `dt` from `f0` at constant `g`, `v`: the closed form inverted by
    /// Newton's method in `u = ln(x0 / x)`, where `d_PDE(F*)·u - c1·x0·(1 - e^-u)` is
    /// monotone (its slope is `d_PDE(F) > 0`).
    pub fn force_after(&self, f0: f64, g: f64, v: f64, dt: f64) -> f64 {
        let a = 1.0 - self.c1() * v;
        let f_star = self.steady_force(g, v).expect("v below the lengthening limit");
        let x0 = f_star - f0;
        if x0 == 0.0 || dt <= 0.0 {
            return f0;
        }
        let (d_star, c1) = (self.d_pde(f_star), self.c1());
        let target = self.stiffness * a * dt;
        let mut u = 0.0f64;
        for _ in 0..200 {
            let e = (-u).exp();
            let h = d_star * u - c1 * x0 * (1.0 - e) - target;
            let slope = d_star - c1 * x0 * e;
            let step = h / slope;
            u -= step;
            if step.abs() <= 1e-15 * u.abs().max(1.0) {
                break;
            }
        }
        f_star - x0 * (-u).exp()
    }
}

/// From this time on, activation `q` and outer velocity `v` hold; the muscle length
/// first jumps by `step` (an instantaneous length step, taken whole by the SE).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start time in s.
    pub t0: f64,
    /// Activation from `t0` on.
    pub q: f64,
    /// `dl_M/dt` from `t0` on in m/s.
    pub v: f64,
    /// Length step at `t0` in m.
    pub step: f64,
}

/// The exact state at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactState {
    /// `l_M` in m.
    pub l_m: f64,
    /// `l_SE` in m.
    pub l_se: f64,
    /// `F_M = F_SE` in N.
    pub f_m: f64,
    /// Work done on the muscle `W_M = ∫ F_M dl_M` in J, length steps included (a step
    /// does `ΔE_SE` of work: the SE takes it whole).
    pub w_m: f64,
    /// Work of the active element `W_AE = ∫ F_AE dl_AE` in J: `G · Δl_AE` per segment.
    pub w_ae: f64,
}

/// A kinematic run of a [`PlateauLinear`] muscle under the equilibrium closure, exact.
#[derive(Debug, Clone)]
pub struct PlateauRun {
    /// The muscle.
    pub m: PlateauLinear,
    /// Segments in time order; the first starts at `t = 0`.
    pub segments: Vec<Segment>,
    /// Muscle length, force, `W_M` and `W_AE` at each segment start, after its step.
    starts: Vec<(f64, f64, f64, f64)>,
}

impl PlateauRun {
    /// Starts at length `l_m0` with SE force `f0` (the isometric equilibrium is
    /// `f0 = q · F_AE,max`, or 0 at `q = 0`).
    pub fn new(m: PlateauLinear, l_m0: f64, f0: f64, segments: Vec<Segment>) -> Self {
        assert!(segments.first().is_some_and(|s| s.t0 == 0.0), "the first segment starts at t = 0");
        let mut starts = Vec::with_capacity(segments.len());
        let (mut l_m, mut f, mut w_m, mut w_ae) = (l_m0, f0, 0.0, 0.0);
        for (i, s) in segments.iter().enumerate() {
            if i > 0 {
                let p = segments[i - 1];
                let e = Self::advance(&m, p, (l_m, f, w_m, w_ae), s.t0 - p.t0);
                (l_m, f, w_m, w_ae) = (e.l_m, e.f_m, e.w_m, e.w_ae);
            }
            let f_after = f + m.stiffness * s.step;
            w_m += (f_after * f_after - f * f) / (2.0 * m.stiffness);
            f = f_after;
            l_m += s.step;
            assert!(f >= 0.0, "the closed form needs a taut SE (F = {f} N at t = {} s)", s.t0);
            starts.push((l_m, f, w_m, w_ae));
        }
        PlateauRun { m, segments, starts }
    }

    /// The exact state at `t` (at an event time: after the jump).
    pub fn at(&self, t: f64) -> ExactState {
        let i = self.segments.partition_point(|s| s.t0 <= t + 1e-12).max(1) - 1;
        Self::advance(&self.m, self.segments[i], self.starts[i], (t - self.segments[i].t0).max(0.0))
    }

    /// The state `dt` into segment `s` from its start `(l_M, F, W_M, W_AE)`. With
    /// `x = F* - F`, `∫ F dt = F*·dt - ∫ x dt` and, from `dt = -d_PDE(F) dx / (k·a·x)`,
    /// `k·a·∫ x dt = d_PDE(F*)·(x0 - x) - c1·(x0² - x²)/2`.
    fn advance(m: &PlateauLinear, s: Segment, start: (f64, f64, f64, f64), dt: f64) -> ExactState {
        let (l_m0, f0, w_m0, w_ae0) = start;
        let g = s.q * m.f_ae_max;
        let f = m.force_after(f0, g, s.v, dt);
        let f_star = m.steady_force(g, s.v).expect("v below the lengthening limit");
        let (x0, x) = (f_star - f0, f_star - f);
        let a = 1.0 - m.c1() * s.v;
        let int_x = (m.d_pde(f_star) * (x0 - x) - m.c1() * (x0 * x0 - x * x) / 2.0) / (m.stiffness * a);
        let int_f = f_star * dt - int_x;
        let (l_se0, l_se) = (m.slack + f0 / m.stiffness, m.slack + f / m.stiffness);
        let l_m = l_m0 + s.v * dt;
        ExactState { l_m, l_se, f_m: f, w_m: w_m0 + s.v * int_f, w_ae: w_ae0 + g * ((l_m - l_se) - (l_m0 - l_se0)) }
    }
}

/// The asymptotic gearing ratio of an isovelocity ramp with linear force-length and SE
/// laws under the equilibrium closure: the root near Eq. (A.2) of
/// `c1·k_SE·v·kappa² - (c1·k_SE·v - k_AE - k_SE)·kappa - k_AE = 0`, written in a form that
/// is stable as `c1·v -> 0`. `k_ae`, `k_se` in N/m, `c1` in s/m, `v` in m/s.
pub fn kappa_linear_laws(k_ae: f64, k_se: f64, c1: f64, v: f64) -> f64 {
    let beta = c1 * k_se * v;
    let p = k_ae + k_se - beta;
    2.0 * k_ae / (p + (p * p + 4.0 * beta * k_ae).sqrt())
}

/// Eq. (A.2): `kappa = k_AE / (k_AE + k_SE)`, the gearing ratio without damping.
pub fn kappa_appendix_a(k_ae: f64, k_se: f64) -> f64 {
    k_ae / (k_ae + k_se)
}

/// Gearing closure: the muscle force at contraction velocity `v` (Eqs. 6-9), from the
/// force balance `F_M = F_AE + d_PDE(F_M)·(1 - kappa)·v` with
/// `F_AE = F_M,0 + d_PDE(F_M,0)·kappa·v`; `d_PDE` is Eq. (4) with `m`'s damper.
pub fn gearing_force(m: &PlateauLinear, kappa: f64, f_m0: f64, v: f64) -> f64 {
    let f_ae = f_m0 + m.d_pde(f_m0) * kappa * v;
    // F_M - (c1·F_M + c0)·(1 - kappa)·v = F_AE.
    (f_ae + m.c0() * (1.0 - kappa) * v) / (1.0 - m.c1() * (1.0 - kappa) * v)
}

/// Gearing closure: the contraction velocity at muscle force `f_m` (Eq. 11).
pub fn gearing_velocity(m: &PlateauLinear, kappa: f64, f_m0: f64, f_m: f64) -> f64 {
    (f_m - f_m0) / ((1.0 - kappa) * m.d_pde(f_m) + kappa * m.d_pde(f_m0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{self, Control, Report, VecSink};
    use crate::problem::{Problem, Sample};
    use crate::scenario::{Method, Scenario};
    use serde_json::{json, Value};

    /// The median piglet muscle of Section 3.1 with a linear SE that stretches 1 mm at
    /// `F_AE,max`.
    const PIGLET: PlateauLinear =
        PlateauLinear { f_ae_max: 30.0, d_pde_max: 1000.0, r_pde: 0.01, stiffness: 30_000.0, slack: 0.01 };

    fn muscle_json(m: &PlateauLinear) -> Value {
        json!({
            "f_ae_max": m.f_ae_max, "d_pde_max": m.d_pde_max, "r_pde": m.r_pde,
            "serial": {"law": "linear", "slack_length": m.slack, "stiffness": m.stiffness},
        })
    }

    /// Runs `scenario` with `method` and tolerances; panics unless it completes.
    fn run(mut scenario: Value, method: Method, rtol: f64, atol: f64) -> (Report, Vec<Sample>) {
        scenario["solver"] = json!({"method": method.name(), "rtol": rtol, "atol": atol});
        let s = Scenario::from_value(&scenario).unwrap_or_else(|e| panic!("{e}"));
        let problem = Problem::new(&s).unwrap();
        let mut sink = VecSink::default();
        let report = integrate::run(&problem, &mut sink, &Control::default());
        if let Err(e) = &report.outcome {
            panic!("{} with {method}: {e}", scenario["name"]);
        }
        assert_eq!(sink.samples.len() as u64, problem.sample_count());
        (report, sink.samples)
    }

    /// Largest scaled error `|y - y_exact| / (atol + rtol · |y_exact|)` and largest
    /// absolute error over the samples.
    fn error_norm(samples: &[Sample], pick: impl Fn(&Sample) -> (f64, f64), rtol: f64, atol: f64) -> (f64, f64) {
        samples.iter().fold((0.0f64, 0.0f64), |(n, a), s| {
            let (y, exact) = pick(s);
            let e = (y - exact).abs();
            (n.max(e / (atol + rtol * exact.abs())), a.max(e))
        })
    }

    /// A closed-form case: a scenario and the exact `l_SE(t)` it must follow.
    struct Case {
        name: &'static str,
        scenario: Value,
        exact: PlateauRun,
    }

    fn cases() -> Vec<Case> {
        let m = PIGLET;
        let g = m.f_ae_max;
        let seg = |t0, q, v, step| Segment { t0, q, v, step };
        vec![
            // Appendix C: loading from a slack SE by an activation step up, unloading by a
            // step down to q = 0.3.
            Case {
                name: "se-loading-unloading",
                scenario: json!({
                    "name": "se-loading-unloading", "duration": 0.25, "muscle": muscle_json(&m),
                    "activation": {"type": "steps", "points": [[0.0, 0.0], [0.01, 1.0], [0.12, 0.3]]},
                    "protocol": {"type": "isometric", "length": 0.06},
                    "output": {"rate": 2000},
                }),
                exact: PlateauRun::new(
                    m,
                    0.06,
                    0.0,
                    vec![seg(0.0, 0.0, 0.0, 0.0), seg(0.01, 1.0, 0.0, 0.0), seg(0.12, 0.3, 0.0, 0.0)],
                ),
            },
            // Isovelocity shortening at -30 mm/s from the isometric equilibrium, then hold.
            Case {
                name: "isovelocity-shortening",
                scenario: json!({
                    "name": "isovelocity-shortening", "duration": 0.2, "muscle": muscle_json(&m),
                    "activation": 1.0,
                    "protocol": {"type": "isovelocity", "length": 0.06, "start": 0.02, "velocity": -0.03, "stop": 0.12},
                    "output": {"rate": 2000},
                }),
                exact: PlateauRun::new(
                    m,
                    0.06,
                    g,
                    vec![seg(0.0, 1.0, 0.0, 0.0), seg(0.02, 1.0, -0.03, 0.0), seg(0.12, 1.0, 0.0, 0.0)],
                ),
            },
            // Lengthening at 1/3 of the limit B = 30.3 mm/s: the force rises towards 44.9 N.
            Case {
                name: "isovelocity-lengthening",
                scenario: json!({
                    "name": "isovelocity-lengthening", "duration": 0.2, "muscle": muscle_json(&m),
                    "activation": 1.0,
                    "protocol": {"type": "isovelocity", "length": 0.06, "start": 0.02, "velocity": 0.01, "stop": 0.15},
                    "output": {"rate": 2000},
                }),
                exact: PlateauRun::new(
                    m,
                    0.06,
                    g,
                    vec![seg(0.0, 1.0, 0.0, 0.0), seg(0.02, 1.0, 0.01, 0.0), seg(0.15, 1.0, 0.0, 0.0)],
                ),
            },
            // A 0.5 mm release and restretch: the SE takes each step whole, then relaxes.
            Case {
                name: "length-steps",
                scenario: json!({
                    "name": "length-steps", "duration": 0.2, "muscle": muscle_json(&m),
                    "activation": 1.0,
                    "protocol": {"type": "length_steps", "length": 0.06, "steps": [[0.02, -0.0005], [0.1, 0.0005]]},
                    "output": {"rate": 2000},
                }),
                exact: PlateauRun::new(
                    m,
                    0.06,
                    g,
                    vec![seg(0.0, 1.0, 0.0, 0.0), seg(0.02, 1.0, 0.0, -0.0005), seg(0.1, 1.0, 0.0, 0.0005)],
                ),
            },
            // Regression: events exactly at the duration (allowed by validation) were
            // never applied, so the last grid point showed the state before the jump.
            Case {
                name: "events-at-the-end",
                scenario: json!({
                    "name": "events-at-the-end", "duration": 0.1, "muscle": muscle_json(&m),
                    "activation": {"type": "steps", "points": [[0.0, 1.0], [0.1, 0.5]]},
                    "protocol": {"type": "length_steps", "length": 0.06, "steps": [[0.0, 0.001], [0.1, -0.001]]},
                    "output": {"rate": 2000},
                }),
                exact: PlateauRun::new(m, 0.06, g, vec![seg(0.0, 1.0, 0.0, 0.001), seg(0.1, 0.5, 0.0, -0.001)]),
            },
        ]
    }

    fn l_se_error(case: &Case, samples: &[Sample], rtol: f64, atol: f64) -> (f64, f64) {
        error_norm(samples, |s| (s.state.l_se, case.exact.at(s.state.t).l_se), rtol, atol)
    }

    /// The closed form against itself: `t(F)` and its inverse agree, and the exact
    /// trajectory solves Eq. (C.1) (checked by a central difference).
    #[test]
    fn the_closed_form_solves_c1() {
        let m = PIGLET;
        for (f0, g, v) in
            [(0.0, 30.0, 0.0), (30.0, 9.0, 0.0), (30.0, 30.0, -0.03), (30.0, 30.0, 0.01), (15.0, 30.0, 0.0)]
        {
            for dt in [1e-4, 3e-3, 0.02, 0.1] {
                let f = m.force_after(f0, g, v, dt);
                if f != m.steady_force(g, v).unwrap() {
                    let back = m.time_between(f0, f, g, v);
                    assert!((back - dt).abs() < 1e-9 * dt.max(1e-3), "t(F) inverts force_after: {back} vs {dt}");
                }
                let h = 1e-7;
                let df = (m.force_after(f0, g, v, dt + h) - m.force_after(f0, g, v, dt - h)) / (2.0 * h);
                let c1 = m.stiffness * (v + (g - f) / m.d_pde(f));
                assert!((df - c1).abs() < 1e-5 * c1.abs().max(1.0), "dF/dt = {df}, Eq. C.1 gives {c1}");
            }
        }
    }

    /// Every integrator follows the closed forms within a small multiple of the requested
    /// tolerance, on the output grid (dense output included).
    #[test]
    fn every_integrator_follows_the_closed_forms() {
        let (rtol, atol) = (1e-8, 1e-12);
        for case in cases() {
            for method in Method::ALL {
                let (report, samples) = run(case.scenario.clone(), method, rtol, atol);
                let (norm, abs) = l_se_error(&case, &samples, rtol, atol);
                eprintln!(
                    "{:24} {:9} norm {norm:8.3} abs {abs:.2e} steps {}",
                    case.name,
                    method.name(),
                    report.stats.steps
                );
                assert!(norm < NORM_BOUND, "{} with {method}: scaled error {norm} (abs {abs:e} m)", case.name);
                // The energy quadratures (integrated as states) against their closed forms,
                // scaled by the largest |W| of the run (W crosses zero in some cases).
                for what in ["W_M", "W_AE"] {
                    let pick = |s: &Sample| {
                        let e = case.exact.at(s.state.t);
                        if what == "W_M" {
                            (s.w_m, e.w_m)
                        } else {
                            (s.w_ae, e.w_ae)
                        }
                    };
                    let scale = samples.iter().fold(0.0f64, |m, s| m.max(pick(s).1.abs()));
                    let abs = samples.iter().fold(0.0f64, |m, s| {
                        let (y, exact) = pick(s);
                        m.max((y - exact).abs())
                    });
                    let n = abs / (atol + rtol * scale);
                    eprintln!("{:24} {:9} {what} norm {n:8.3} abs {abs:.2e} J", case.name, method.name());
                    assert!(
                        n < QUADRATURE_BOUND,
                        "{} with {method}: scaled {what} error {n} (abs {abs:e} J)",
                        case.name
                    );
                }
                // The outer length follows the protocol exactly, steps included (also the
                // step at the last grid point).
                for s in &samples {
                    let l_m = case.exact.at(s.state.t).l_m;
                    assert!(
                        (s.state.l_m - l_m).abs() < 1e-15,
                        "{} with {method}: l_M({}) = {} vs {l_m}",
                        case.name,
                        s.state.t,
                        s.state.l_m
                    );
                }
            }
        }
    }

    /// Error falls as the tolerance tightens: each 100-fold tightening of `rtol` (and
    /// `atol`) cuts the largest error at least 5-fold, four decades at least 100-fold, and
    /// the scaled error stays within the bound at every tolerance.
    #[test]
    fn errors_fall_as_the_tolerance_tightens() {
        for case in cases().into_iter().take(2) {
            for method in Method::ALL {
                let errs: Vec<f64> = [1e-4, 1e-6, 1e-8]
                    .iter()
                    .map(|&rtol| {
                        let atol = rtol * 1e-4;
                        let (_, samples) = run(case.scenario.clone(), method, rtol, atol);
                        let (norm, abs) = l_se_error(&case, &samples, rtol, atol);
                        assert!(norm < NORM_BOUND, "{} with {method} at rtol {rtol}: scaled error {norm}", case.name);
                        abs
                    })
                    .collect();
                let what = format!("{} with {method}: max |l_SE error| {errs:?} at rtol 1e-4, 1e-6, 1e-8", case.name);
                assert!(errs[0] > 5.0 * errs[1] && errs[1] > 5.0 * errs[2], "{what}");
                assert!(errs[0] > 100.0 * errs[2], "{what}");
            }
        }
    }

    /// A stiff muscle (small damping, stiff SE: eigenvalue `-k_SE / d_PDE` of -6e4 1/s
    /// at full force, -6e6 1/s near slack): every method stays within the bound, and
    /// `auto` switches to BDF and needs far fewer steps than plain `dopri5`.
    #[test]
    fn a_stiff_case_is_accurate_and_auto_switches() {
        let m = PlateauLinear { f_ae_max: 30.0, d_pde_max: 5.0, r_pde: 0.01, stiffness: 3e5, slack: 0.01 };
        let scenario = json!({
            "name": "stiff", "duration": 0.05, "muscle": muscle_json(&m),
            "activation": {"type": "steps", "points": [[0.0, 0.0], [0.005, 1.0], [0.03, 0.5]]},
            "protocol": {"type": "isometric", "length": 0.06},
            "output": {"rate": 20000},
        });
        let seg = |t0, q| Segment { t0, q, v: 0.0, step: 0.0 };
        let exact = PlateauRun::new(m, 0.06, 0.0, vec![seg(0.0, 0.0), seg(0.005, 1.0), seg(0.03, 0.5)]);
        let (rtol, atol) = (1e-8, 1e-12);
        let mut steps = std::collections::HashMap::new();
        for method in Method::ALL {
            let (report, samples) = run(scenario.clone(), method, rtol, atol);
            let (norm, abs) = error_norm(&samples, |s| (s.state.l_se, exact.at(s.state.t).l_se), rtol, atol);
            assert!(norm < NORM_BOUND, "stiff case with {method}: scaled error {norm} (abs {abs:e} m)");
            steps.insert(method.name(), (report.stats.steps, report.stats.switches));
        }
        let (auto, switches) = steps["auto"];
        assert!(switches >= 1, "auto detects the stiffness");
        assert!(2 * auto < steps["dopri5"].0, "auto {auto} steps vs dopri5 {}", steps["dopri5"].0);
    }

    /// Runs `f` with every method.
    fn for_each_method(mut f: impl FnMut(Method)) {
        Method::ALL.into_iter().for_each(&mut f);
    }

    /// On a plateau the isovelocity force settles on `v = (F - F_AE) / d_PDE(F)`, for
    /// shortening and for lengthening below `B`, once the closed form says the distance
    /// to it has shrunk 1e12-fold.
    #[test]
    fn isovelocity_steady_force_solves_the_plateau_hyperbola() {
        let m = PIGLET;
        let g = m.f_ae_max;
        let (rtol, atol) = (1e-8, 1e-12);
        for_each_method(|method| {
            for v in [-0.5, -0.1, -0.03, -0.005, 0.003, 0.01] {
                let f_star = m.steady_force(g, v).unwrap();
                let duration = 0.01 + m.settling_time(g, g, v, 1e-12);
                let scenario = json!({
                    "name": "steady", "duration": duration, "muscle": muscle_json(&m), "activation": 1.0,
                    "protocol": {"type": "isovelocity", "length": 0.06, "start": 0.01, "velocity": v},
                    "output": {"rate": 200.0 / duration},
                });
                let (_, samples) = run(scenario, method, rtol, atol);
                let last = samples.last().unwrap();
                // The force error allowed by the l_SE error bound.
                let l_se = m.slack + f_star / m.stiffness;
                let tol = NORM_BOUND * (atol + rtol * l_se) * m.stiffness;
                let f = last.state.f_m;
                assert!((f - f_star).abs() < tol, "{method}, v = {v}: F = {f} vs F* = {f_star} (tol {tol:e})");
                let v_of_f = (f - g) / m.d_pde(f);
                // dv/dF = (1 - c1 · v) / d_PDE(F) along the hyperbola.
                let v_tol = tol * (1.0 - m.c1() * v) / m.d_pde(f);
                assert!((v_of_f - v).abs() < v_tol, "{method}, v = {v}: the hyperbola gives {v_of_f}");
                // Steady: dl_SE/dt = v + (F_AE - F) / d_PDE(F) vanishes up to the force error.
                let k_tol = tol / (m.d_pde(f) * v.abs());
                let k = last.kappa_eff.unwrap();
                assert!(k.abs() < k_tol, "{method}, v = {v}: steady kappa_eff = {k:e} (tol {k_tol:e})");
            }
        });
    }

    /// A small isometric length step relaxes with the linearised time constant
    /// `tau = d_PDE(F_AE) / k_SE` (33.3 ms here). The step changes the force by
    /// `k_SE · 1 µm = 0.03 N`, so `d_PDE` varies by `c1 · 0.03 N`, 0.1 % of `d_PDE(F_AE)`:
    /// the measured `tau` (least-squares slope of `ln |F - F_AE|` over three `tau`) must
    /// agree within 0.3 %, which leaves 0.2 % for the integration error.
    #[test]
    fn a_small_length_step_relaxes_with_d_pde_over_k_se() {
        let m = PIGLET;
        let g = m.f_ae_max;
        let tau = m.d_pde(g) / m.stiffness;
        let (rtol, atol) = (1e-10, 1e-15);
        for_each_method(|method| {
            for step in [-1e-6, 1e-6] {
                let scenario = json!({
                    "name": "small-step", "duration": 0.01 + 3.0 * tau, "muscle": muscle_json(&m), "activation": 1.0,
                    "protocol": {"type": "length_steps", "length": 0.06, "steps": [[0.01, step]]},
                    "output": {"rate": 3000},
                });
                let (_, samples) = run(scenario, method, rtol, atol);
                let pts: Vec<(f64, f64)> = samples
                    .iter()
                    .filter(|s| s.state.t >= 0.01)
                    .map(|s| (s.state.t - 0.01, (s.state.f_m - g).abs().ln()))
                    .collect();
                let n = pts.len() as f64;
                let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
                let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
                let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
                let measured = -sxx / sxy;
                let rel = (measured / tau - 1.0).abs();
                assert!(rel < 3e-3, "{method}, step {step} m: tau = {measured} s vs d_PDE/k_SE = {tau} s ({rel:e})");
            }
        });
    }

    /// Bidirectionality (equilibrium closure): a force clamp at `F` shortens (or
    /// lengthens) at the constant `v = (F - F_AE) / d_PDE(F)`, and an isovelocity ramp at
    /// that `v` settles at the force `F`.
    #[test]
    fn force_clamp_and_isovelocity_steady_states_agree() {
        let m = PIGLET;
        let g = m.f_ae_max;
        let (rtol, atol) = (1e-8, 1e-12);
        for_each_method(|method| {
            for force in [3.0, 10.0, 20.0, 29.0, 35.0, 40.0] {
                let clamp = json!({
                    "name": "clamp", "duration": 0.03, "muscle": muscle_json(&m), "activation": 1.0,
                    "protocol": {"type": "isotonic", "length": 0.06, "release": 0.01, "force": force},
                    "output": {"rate": 1000},
                });
                let (_, samples) = run(clamp, method, rtol, atol);
                let after: Vec<&Sample> = samples.iter().filter(|s| s.state.t >= 0.01).collect();
                let v = after[after.len() / 2].state.v_m;
                let exact_v = m.steady_velocity(force, g);
                for s in &after {
                    assert!(
                        (s.state.v_m - exact_v).abs() < 1e-12,
                        "{method}, F = {force}: clamp velocity {} vs {exact_v}",
                        s.state.v_m
                    );
                    assert!((s.state.l_se - (m.slack + force / m.stiffness)).abs() < 1e-15, "l_SE = F_SE^-1(F)");
                }
                let duration = 0.01 + m.settling_time(g, g, v, 1e-12);
                let ramp = json!({
                    "name": "ramp", "duration": duration, "muscle": muscle_json(&m), "activation": 1.0,
                    "protocol": {"type": "isovelocity", "length": 0.06, "start": 0.01, "velocity": v},
                    "output": {"rate": 100.0 / duration},
                });
                let (_, samples) = run(ramp, method, rtol, atol);
                let f = samples.last().unwrap().state.f_m;
                let tol = NORM_BOUND * (atol + rtol * (m.slack + force / m.stiffness)) * m.stiffness;
                assert!(
                    (f - force).abs() < tol,
                    "{method}: clamp at {force} N moves at {v} m/s, the ramp at {v} m/s settles at {f} N"
                );
            }
        });
    }

    /// The gearing closure in the time domain reproduces Appendix B / Fig. 5
    /// (`kappa = 0.09`, 30 N, 2200 N·s/m, `R_PDE = 0`): at a clamped 6 N the muscle
    /// shortens at -0.040 m/s with `dl_SE/dt = -0.0036 m/s` and `F_AE = 22 N`; unloaded it
    /// shortens at `l_M,max = 0.152 m/s`. The paper's numbers are rounded, so they are
    /// checked to half a unit of their last digit; the simulated values must equal the
    /// closed forms (Eqs. 6, 9, 11) to rounding. Isovelocity at the clamp's velocity
    /// returns the clamp force (bidirectionality), and isovelocity at the rounded
    /// -0.040 m/s gives 6 N within what that rounding allows.
    #[test]
    fn gearing_closure_reproduces_appendix_b_in_the_time_domain() {
        let m = PlateauLinear { f_ae_max: 30.0, d_pde_max: 2200.0, r_pde: 0.0, stiffness: 30_000.0, slack: 0.01 };
        let kappa = 0.09;
        let mut muscle = muscle_json(&m);
        muscle["closure"] = json!({"type": "gearing", "kappa": kappa});
        let (rtol, atol) = (1e-8, 1e-12);
        for_each_method(|method| {
            let clamp = |force: f64| {
                let s = json!({
                    "name": "appendix-b", "duration": 0.03, "muscle": muscle.clone(), "activation": 1.0,
                    "protocol": {"type": "isotonic", "length": 0.06, "release": 0.01, "force": force},
                    "output": {"rate": 1000},
                });
                run(s, method, rtol, atol).1.into_iter().filter(|s| s.state.t >= 0.01).collect::<Vec<_>>()
            };
            let after = clamp(6.0);
            let exact_v = gearing_velocity(&m, kappa, 30.0, 6.0);
            for s in &after {
                assert!(
                    (s.state.v_m - exact_v).abs() < 1e-15 && (s.state.v_se - kappa * exact_v).abs() < 1e-15,
                    "{method}: Eq. 11"
                );
                assert!((s.state.f_ae - (30.0 + m.d_pde(30.0) * kappa * exact_v)).abs() < 1e-12, "{method}: Eq. 6");
            }
            let s = after.last().unwrap().state;
            assert!((s.v_m + 0.040).abs() <= 0.0005, "{method}: dl_M/dt = {} vs the paper's -0.040 m/s", s.v_m);
            assert!((s.v_se + 0.0036).abs() <= 0.00005, "{method}: dl_SE/dt = {} vs -0.0036 m/s", s.v_se);
            assert!((s.f_ae - 22.0).abs() <= 0.5, "{method}: F_AE = {} vs 22 N", s.f_ae);
            // Over the 20 ms after release l_M moves at exactly that speed.
            let (first, last) = (after.first().unwrap().state, after.last().unwrap().state);
            let slope = (last.l_m - first.l_m) / (last.t - first.t);
            assert!((slope - exact_v).abs() < 1e-9, "{method}: l_M(t) slope {slope}");
            let v_max = -clamp(0.0).last().unwrap().state.v_m;
            assert!((v_max - 0.152).abs() <= 0.0005, "{method}: l_M,max = {v_max} vs 0.152 m/s");

            let ramp = |v: f64| {
                let s = json!({
                    "name": "appendix-b", "duration": 0.03, "muscle": muscle.clone(), "activation": 1.0,
                    "protocol": {"type": "isovelocity", "length": 0.06, "start": 0.01, "velocity": v},
                    "output": {"rate": 1000},
                });
                run(s, method, rtol, atol).1.last().unwrap().state
            };
            let back = ramp(exact_v);
            assert!((back.f_m - 6.0).abs() < 1e-12, "{method}: the ramp at the clamp's velocity gives {} N", back.f_m);
            assert!(
                (back.l_se - (after[0].state.l_se + kappa * exact_v * 0.02)).abs() < 1e-12,
                "l_SE follows kappa · dl_M/dt"
            );
            let rounding =
                (gearing_force(&m, kappa, 30.0, -0.0405) - gearing_force(&m, kappa, 30.0, -0.0395)).abs() / 2.0;
            let at_paper_v = ramp(-0.040).f_m;
            assert!(
                (at_paper_v - 6.0).abs() <= rounding,
                "{method}: F({}) = {at_paper_v} N vs 6 N ± {rounding}",
                -0.040
            );
        });
    }

    /// Appendix A: an isovelocity ramp on a sloped force-length law. The emergent
    /// `kappa_eff` settles on the exact value of the linear laws (to 1e-6 after 30
    /// relaxation times `d_PDE / (k_SE + k_AE)`), and, where damping is negligible
    /// (`|c1 · k_SE · v| / (k_AE + k_SE)` = 0.44 % here), on Eq. (A.2),
    /// `kappa = k_AE / (k_AE + k_SE)`, within 1 %. With ten times the damping the measured
    /// value departs from Eq. (A.2) (printed beside it) but still meets the exact value.
    #[test]
    fn kappa_eff_on_a_sloped_force_length_law_meets_appendix_a() {
        let (k_se, slope, f_max, v) = (3000.0, 50.0, 30.0, -0.02);
        let k_ae = f_max * slope;
        let a2 = kappa_appendix_a(k_ae, k_se);
        let (rtol, atol) = (1e-8, 1e-12);
        for_each_method(|method| {
            for (d_pde_max, a2_tol) in [(10.0, Some(0.01)), (100.0, None)] {
                let m = PlateauLinear { f_ae_max: f_max, d_pde_max, r_pde: 0.01, stiffness: k_se, slack: 0.01 };
                let mut muscle = muscle_json(&m);
                muscle["force_length"] = json!({"law": "linear", "slope": slope, "l_ref": 0.04});
                // At l_M = 0.06 the isometric equilibrium is l_AE = l_ref, F = 30 N.
                let tau = m.d_pde(f_max) / (k_se + k_ae);
                let duration = 0.01 + 30.0 * tau;
                let scenario = json!({
                    "name": "appendix-a", "duration": duration, "muscle": muscle, "activation": 1.0,
                    "protocol": {"type": "isovelocity", "length": 0.06, "start": 0.01, "velocity": v},
                    "output": {"rate": 100.0 / duration},
                });
                let (_, samples) = run(scenario, method, rtol, atol);
                let measured = samples.last().unwrap().kappa_eff.unwrap();
                let exact = kappa_linear_laws(k_ae, k_se, m.c1(), v);
                eprintln!("Appendix A, D_PDE,max = {d_pde_max}, {method}: kappa_eff = {measured:.6}, linear laws {exact:.6}, Eq. (A.2) {a2:.6}");
                assert!((measured / exact - 1.0).abs() < 1e-6, "{method}: kappa_eff {measured} vs exact {exact}");
                if let Some(tol) = a2_tol {
                    assert!((measured / a2 - 1.0).abs() < tol, "{method}: kappa_eff {measured} vs Eq. A.2 {a2}");
                } else {
                    assert!((measured / a2 - 1.0).abs() > 0.01, "with damping kappa_eff departs from Eq. A.2");
                }
            }
        });
    }
}
