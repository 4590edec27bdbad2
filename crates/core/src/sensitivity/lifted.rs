//! The checked problem's parameters lifted to a [`Real`]: every scalar the right-hand side
//! reads, with its derivative lanes seeded from the sensitivity directions, and the laws
//! written over `R` with the same operations, in the same order, as `crate::laws` (so the
//! `f64` instantiation gives the same bits; `tests.rs` pins it).
//!
//! Laws and elements: Eq. (4) for the PDE coefficient, the eccentric branch and the
//! serial damper, the gearing closure's Eqs. (6), (9) and (11), the force-length, serial
//! and parallel elastic laws of `crate::laws`, first-order and Hatze activation dynamics
//! (`crate::model::activation`), the maintenance heat rate of Eq. (22) with `l_M,max` of
//! Eq. (15). Laws without differentiable parameters (tables, `Custom` trait
//! objects) are differentiated with respect to the state through their analytic slope.

use super::params::Field;
use super::real::Real;
use super::times::{stop_time, time_fields, SignalR};
use crate::laws::{ForceLength, ForceLengthLaw, ParallelElastic, ParallelLaw, SerialElastic, SerialLaw};
use crate::model::activation::{ActivationDynamics, Drive};
use crate::model::Closure;
use crate::problem::{Mechanics, Phase, Problem};
use crate::scenario::{Protocol, Scenario};

/// Force-length law over `R`.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Fl<'a, R> {
    Plateau,
    Linear { slope: R, l_ref: R },
    Bell { l_opt: R, asc: (R, R), des: (R, R) },
    Chain(&'a ForceLengthLaw),
}

/// Serial elastic law over `R`.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Se<'a, R> {
    Linear { slack: R, k: R },
    Toe { slack: R, du_nll: R, du_l: R, df0: R },
    Chain(&'a SerialLaw),
}

/// Parallel elastic law over `R`.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Pee<'a, R> {
    Linear { slack: R, k: R },
    Power { slack: R, k: R, e: R },
    Chain(&'a ParallelLaw),
}

/// Activation over `R`.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Act<R> {
    Prescribed,
    FirstOrder { tau_act: R, tau_deact: R, q_min: R },
    Hatze(HatzeR<R>),
}

/// Hatze's calcium model over `R` (the fields of `model::activation::Hatze`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct HatzeR<R> {
    pub m: R,
    pub c: R,
    pub eta: R,
    pub k: R,
    pub q0: R,
    pub nu: R,
    pub l_opt: R,
}

/// The closure over `R`: Eq. (C.1) with its optional serial damper
/// `(d_SE,max, R_SE)` or eccentric branch `(F_e, S_e, d_floor)`, or the gearing ratio.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Cl<R> {
    Equilibrium { sde: Option<(R, R)>, ecc: Option<(R, R, R)> },
    Gearing { kappa: R },
}

/// Every scalar the right-hand side reads, over `R`.
#[derive(Debug, Clone)]
pub(crate) struct Lifted<'a, R> {
    pub f_ae_max: R,
    pub d_max: R,
    pub r: R,
    pub fl: Fl<'a, R>,
    pub serial: Se<'a, R>,
    pub pee: Option<Pee<'a, R>>,
    pub act: Act<R>,
    pub closure: Cl<R>,
    /// `c_h0 · l_M,max` (Eqs. 15, 22): the maintenance heat rate per newton of `F_M,0`.
    pub h0: R,
    pub length: R,
    pub velocity: R,
    pub force: R,
    pub mass: R,
    pub gravity: R,
    pub initial_l_se: R,
    /// The ramp start and end (isovelocity; else unused).
    pub start: R,
    pub stop: Option<R>,
    /// `(t, delta)` of the length steps.
    pub steps: Vec<(R, R)>,
    /// The input signal.
    pub signal: SignalR<R>,
    /// Every stop time a field sets, over `R`.
    pub stops: Vec<(f64, R)>,
    protocol: &'a Protocol,
    serial_law: &'a SerialLaw,
}

impl<'a, R: Real> Lifted<'a, R> {
    /// The problem's parameters with `tangent(field)` as their derivative lanes.
    pub fn new(p: &'a Problem, sc: &'a Scenario, tangent: &dyn Fn(Field) -> Vec<f64>) -> Self {
        let m = &p.muscle;
        let protocol = sc.protocol();
        let l_se0 = sc.initial().l_se;
        let hatze_l_opt_given = sc.resolved().pointer("/activation_dynamics/l_opt").is_some();
        let v = |x: f64, f: Field| R::lift(x, &tangent(f));
        let f_ae_max = v(m.f_ae_max, Field::FAeMax);
        let d_max = v(m.pde.d_max, Field::DPdeMax);
        let r = v(m.pde.r, Field::RPde);
        let fl = match &m.force_length {
            ForceLengthLaw::Plateau => Fl::Plateau,
            ForceLengthLaw::Linear(l) => {
                Fl::Linear { slope: v(l.slope, Field::FlSlope), l_ref: v(l.l_ref, Field::FlLRef) }
            }
            ForceLengthLaw::Bell(b) => Fl::Bell {
                l_opt: v(b.l_opt, Field::BellLOpt),
                asc: (v(b.ascending.width, Field::BellAscWidth), v(b.ascending.exponent, Field::BellAscExponent)),
                des: (v(b.descending.width, Field::BellDesWidth), v(b.descending.exponent, Field::BellDesExponent)),
            },
            law => Fl::Chain(law),
        };
        let serial = match &m.serial {
            SerialLaw::Linear(l) => {
                Se::Linear { slack: v(l.slack_length, Field::SerialSlack), k: v(l.stiffness, Field::SerialStiffness) }
            }
            SerialLaw::ToeLinear(l) => Se::Toe {
                slack: v(l.slack_length, Field::SerialSlack),
                du_nll: v(l.du_nll, Field::ToeDuNll),
                du_l: v(l.du_l, Field::ToeDuL),
                df0: v(l.df0, Field::ToeDf0),
            },
            law => Se::Chain(law),
        };
        let pee = m.parallel.as_ref().map(|law| match law {
            ParallelLaw::Linear(l) => {
                Pee::Linear { slack: v(l.slack_length, Field::PeeSlack), k: v(l.stiffness, Field::PeeStiffness) }
            }
            ParallelLaw::Power(l) => Pee::Power {
                slack: v(l.slack_length, Field::PeeSlack),
                k: v(l.stiffness, Field::PeeStiffness),
                e: v(l.exponent, Field::PeeExponent),
            },
            law => Pee::Chain(law),
        });
        let act = match &p.drive {
            Drive::Prescribed(_) => Act::Prescribed,
            Drive::Excited { dynamics: ActivationDynamics::FirstOrder { tau_act, tau_deact, q_min }, .. } => {
                Act::FirstOrder {
                    tau_act: v(*tau_act, Field::TauAct),
                    tau_deact: v(*tau_deact, Field::TauDeact),
                    q_min: v(*q_min, Field::QMin),
                }
            }
            Drive::Excited { dynamics: ActivationDynamics::Hatze(h), .. } => Act::Hatze(HatzeR {
                m: v(h.m, Field::HatzeM),
                c: v(h.c, Field::HatzeC),
                eta: v(h.eta, Field::HatzeEta),
                k: v(h.k, Field::HatzeK),
                q0: v(h.q0, Field::HatzeQ0),
                nu: v(h.nu, Field::HatzeNu),
                // Without its own `l_opt` the model takes the bell curve's (scenario check),
                // so it moves with `muscle.force_length.l_opt` too.
                l_opt: match (&m.force_length, hatze_l_opt_given) {
                    (ForceLengthLaw::Bell(_), false) => {
                        let lanes: Vec<f64> = tangent(Field::HatzeLOpt)
                            .iter()
                            .zip(tangent(Field::BellLOpt))
                            .map(|(a, b)| a + b)
                            .collect();
                        R::lift(h.l_opt, &lanes)
                    }
                    _ => v(h.l_opt, Field::HatzeLOpt),
                },
            }),
        };
        let closure = match m.closure {
            Closure::Equilibrium => Cl::Equilibrium {
                sde: m.serial_damping.map(|d| (v(d.d_max, Field::SdeDMax), v(d.r, Field::SdeR))),
                ecc: m.eccentric.map(|e| {
                    // The scenario gives the floor relative to D_PDE,max: d_floor = rel · D_PDE,max.
                    let rel = e.floor / m.pde.d_max;
                    let lanes: Vec<f64> = tangent(Field::EccFloor)
                        .iter()
                        .zip(tangent(Field::DPdeMax))
                        .map(|(a, b)| a * m.pde.d_max + b * rel)
                        .collect();
                    (
                        v(e.force_ratio, Field::EccForceRatio),
                        v(e.slope_ratio, Field::EccSlopeRatio),
                        R::lift(e.floor, &lanes),
                    )
                }),
            },
            Closure::Gearing { kappa } => Cl::Gearing { kappa: v(kappa, Field::Kappa) },
        };
        // Eq. (15) as `HillParams::v_max` computes it, with F_M,0 = F_AE,max.
        let kappa = match closure {
            Cl::Gearing { kappa } => kappa,
            Cl::Equilibrium { .. } => R::cst(0.0),
        };
        let a = r / (r.rsub(1.0) * kappa.rsub(1.0)) * f_ae_max + kappa / kappa.rsub(1.0) * f_ae_max;
        let b = f_ae_max / (d_max * r.rsub(1.0) * kappa.rsub(1.0));
        let v_max = b / a * f_ae_max;
        // `default_c_h0`: A_rel² from the curvature parameter (Eqs. 23-25).
        let c_h0 = match m.c_h0 {
            Some(c) => v(c, Field::CH0),
            None => {
                let a_rel = match m.closure {
                    Closure::Gearing { kappa: k } if k > 0.0 => kappa / kappa.rsub(1.0),
                    _ => r / r.rsub(1.0),
                };
                a_rel * a_rel
            }
        };
        let (length, velocity, force, mass, gravity) = match *protocol {
            Protocol::Isometric { length } | Protocol::LengthSteps { length, .. } => (length, 0.0, 0.0, 0.0, 0.0),
            Protocol::Isovelocity { length, velocity, .. } => (length, velocity, 0.0, 0.0, 0.0),
            Protocol::Isotonic { length, force, .. } => (length, 0.0, force, 0.0, 0.0),
            Protocol::Inertial { length, mass, gravity, .. } => (length, 0.0, 0.0, mass, gravity),
            Protocol::LengthTable { .. } => (0.0, 0.0, 0.0, 0.0, 0.0),
        };
        let (start, stop) = match *protocol {
            Protocol::Isovelocity { start, stop, .. } => {
                (v(start, Field::RampStart), stop.map(|s| v(s, Field::RampStop)))
            }
            _ => (R::cst(0.0), None),
        };
        let steps = match protocol {
            Protocol::LengthSteps { steps, .. } => steps
                .iter()
                .enumerate()
                .map(|(k, (t, d))| (v(*t, Field::StepTime(k as u16)), v(*d, Field::StepSize(k as u16))))
                .collect(),
            _ => Vec::new(),
        };
        let times = time_fields(protocol, p.drive.signal());
        let stops = times.iter().map(|(t, _)| (*t, stop_time(&times, *t, &v))).collect();
        Lifted {
            f_ae_max,
            d_max,
            r,
            fl,
            serial,
            pee,
            act,
            closure,
            h0: c_h0 * v_max,
            length: v(length, Field::Length),
            velocity: v(velocity, Field::Velocity),
            force: v(force, Field::Force),
            mass: v(mass, Field::Mass),
            gravity: v(gravity, Field::Gravity),
            start,
            stop,
            steps,
            signal: SignalR::new(p.drive.signal(), &v),
            stops,
            initial_l_se: v(l_se0.unwrap_or(0.0), Field::InitialLSe),
            protocol,
            serial_law: &m.serial,
        }
    }

    /// Eq. (4): `d_PDE(F) = D_PDE,max · ((1 - R_PDE) · F / F_AE,max + R_PDE)`.
    #[inline(always)]
    pub fn d_pde(&self, f: R) -> R {
        self.d_max * (self.r.rsub(1.0) * f / self.f_ae_max + self.r)
    }

    /// `f_L(l_AE)`.
    #[inline(always)]
    pub fn f_l(&self, l: R) -> R {
        match self.fl {
            Fl::Plateau => R::cst(1.0),
            Fl::Linear { slope, l_ref } => (slope * (l - l_ref) + 1.0).max(R::cst(0.0)),
            Fl::Bell { l_opt, asc, des } => {
                let (w, e) = if l.re() < l_opt.re() { asc } else { des };
                let x = ((l / l_opt - 1.0) / w).abs();
                (-x.powf(e)).exp()
            }
            Fl::Chain(law) => l.chain(law.value(l.re()), law.slope(l.re())),
        }
    }

    /// `F_SE(l_SE)`.
    #[inline(always)]
    pub fn f_se(&self, l: R) -> R {
        match self.serial {
            Se::Linear { slack, k } => k * (l - slack).max(R::cst(0.0)),
            Se::Toe { slack, du_nll, du_l, df0 } => {
                let l_nll = (du_nll + 1.0) * slack;
                if l.re() <= slack.re() {
                    R::cst(0.0)
                } else if l.re() < l_nll.re() {
                    df0 * ((l - slack) / (l_nll - slack)).powf(du_nll / du_l)
                } else {
                    df0 + df0 / (du_l * slack) * (l - l_nll)
                }
            }
            Se::Chain(law) => l.chain(law.force(l.re()), law.stiffness(l.re())),
        }
    }

    /// `F_PEE(l_AE)`, 0 without a parallel elastic element.
    #[inline(always)]
    pub fn f_pee(&self, l: R) -> R {
        match self.pee {
            None => R::cst(0.0),
            Some(Pee::Linear { slack, k }) => k * (l - slack).max(R::cst(0.0)),
            Some(Pee::Power { slack, k, e }) => {
                let u = l - slack;
                if u.re() > 0.0 {
                    k * u.powf(e)
                } else {
                    R::cst(0.0)
                }
            }
            Some(Pee::Chain(law)) => l.chain(law.force(l.re()), law.stiffness(l.re())),
        }
    }

    /// `q` from the activation state (Hatze's length dependence included).
    #[inline(always)]
    pub fn activation(&self, state: R, l_ae: R) -> R {
        match self.act {
            Act::Prescribed | Act::FirstOrder { .. } => state,
            Act::Hatze(h) => {
                let x = l_ae / h.l_opt;
                if x.re() >= h.k.re() || x.re() <= 0.0 {
                    return if l_ae.re() <= 0.0 { h.q0 } else { R::cst(1.0) };
                }
                // c · eta · (k - 1) / (k - x) · x, in the order of `Hatze::rho`.
                let rho = h.c * h.eta * (h.k - 1.0) / (h.k - x) * x;
                let p = (rho * state.max(R::cst(0.0))).powf(h.nu);
                (p + h.q0) / (p + 1.0)
            }
        }
    }

    /// The activation state's rate.
    #[inline(always)]
    pub fn rate(&self, state: R, u: R) -> R {
        match self.act {
            Act::Prescribed => R::cst(0.0),
            Act::FirstOrder { tau_act, tau_deact, q_min } => {
                (u.max(q_min) - state) * (u / tau_act + u.rsub(1.0) / tau_deact)
            }
            Act::Hatze(h) => (u - state) * h.m,
        }
    }

    /// The outer-end mechanics of a phase over `R`.
    pub fn mechanics(&self, ph: &Phase) -> Mech<R> {
        let z = R::cst(0.0);
        match ph.mech {
            Mechanics::Kinematic { l0, v } => {
                let (dl, dv) = match *self.protocol {
                    Protocol::Isovelocity { start, stop, .. } => {
                        // The ramp's elapsed time at the phase start (`Schedule`'s rule),
                        // over `R`: 0 before the ramp, `stop - start` after it.
                        let end = stop.unwrap_or(f64::INFINITY);
                        let elapsed = if ph.t0 < start {
                            z
                        } else if ph.t0 >= end {
                            self.stop.expect("a finite end is a stop") - self.start
                        } else {
                            self.stop_time(ph.t0) - self.start
                        };
                        let ramp = ph.t0 >= start && ph.t0 < end;
                        (self.length + self.velocity * elapsed, if ramp { self.velocity } else { z })
                    }
                    Protocol::LengthSteps { .. } => {
                        let done = self.steps.iter().filter(|(t, _)| t.re() <= ph.t0);
                        (done.fold(self.length, |l, (_, d)| l + *d), z)
                    }
                    _ => (self.length, z),
                };
                Mech::Kinematic { l0: dl.with_re(l0), v: dv.with_re(v) }
            }
            Mechanics::ForceClamp { force, l_se } => {
                // l_SE = F_SE^-1(F): by the implicit function theorem dl = (dF - dF_SE|_l) / F_SE'(l).
                let lc = R::cst(l_se);
                let k = self.stiffness(l_se);
                let dl = (self.force - self.f_se(lc)) / k;
                Mech::ForceClamp { force: self.force.with_re(force), l_se: dl.with_re(l_se) }
            }
            Mechanics::Inertial { mass, gravity } => {
                Mech::Inertial { mass: self.mass.with_re(mass), gravity: self.gravity.with_re(gravity) }
            }
        }
    }

    /// A phase over `R`: its mechanics, its start time and its input piece (the value at
    /// the start and the slope), whose values are the phase's own bits.
    pub fn phase(&self, ph: &Phase) -> PhaseR<R> {
        let t0 = self.stop_time(ph.t0);
        let (u0, slope) = self.signal.piece_at(ph.t0, t0);
        PhaseR { mech: self.mechanics(ph), t0, input: (u0.with_re(ph.input.0), slope.with_re(ph.input.1)) }
    }

    /// A stop time over `R` (its lanes: the fields that set it), or the constant `t`.
    pub fn stop_time(&self, t: f64) -> R {
        self.stops.iter().find(|(x, _)| *x == t).map_or(R::cst(t), |(_, r)| *r)
    }

    /// The SE slack length over `R`.
    pub fn slack(&self) -> R {
        match self.serial {
            Se::Linear { slack, .. } | Se::Toe { slack, .. } => slack,
            Se::Chain(law) => R::cst(law.slack_length()),
        }
    }

    /// `F_SE'(l)` as a number (the lifted law's value lane is the problem's law).
    pub fn stiffness(&self, l: f64) -> f64 {
        self.serial_law.stiffness(l)
    }
}

/// A phase over `R` ([`Lifted::phase`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PhaseR<R> {
    pub mech: Mech<R>,
    pub t0: R,
    pub input: (R, R),
}

/// Mechanics of the outer end over `R`.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Mech<R> {
    Kinematic { l0: R, v: R },
    ForceClamp { force: R, l_se: R },
    Inertial { mass: R, gravity: R },
}
