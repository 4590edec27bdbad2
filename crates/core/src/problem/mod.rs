//! A checked problem: the muscle, its drive, the protocol as a sequence of phases between
//! stop times, and the initial state.
//!
//! Every discontinuity (length step, activation or excitation step, ramp corner, release)
//! is a stop time. The driver integrates a phase up to it, asks [`Problem::transition`]
//! for the state just after it (booking the work and loss of the jump), and restarts.
//! Inside a phase the right-hand side is smooth.

mod eval;
mod event_kind;
mod header;
mod layout;
mod limits;
pub mod quantity;
mod sample;

pub use eval::Snapshot;
pub use event_kind::EventKind;
pub use header::{ClosedForms, RunHeader};
pub use layout::{Layout, MechKind, StateFeatures, MAX_STATES};
pub use limits::Impossible;
pub use sample::{EventTotals, Sample};

use crate::analytic::HillParams;
use crate::laws::{ForceLength, SerialElastic};
use crate::model::activation::{ActivationDynamics, Drive};
use crate::model::{Closure, Muscle};
use crate::scenario::{Protocol, Scenario};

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

/// What happened at a stop time.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// What happened (written to outputs by [`EventKind::as_str`]).
    pub kind: EventKind,
    /// Time in s.
    pub t: f64,
    /// Size of the jump (m for lengths, N for a force clamp, 1 for activation).
    pub jump: f64,
    /// Work done on the muscle at the event in J.
    pub work: f64,
    /// Energy lost at the event in J (`work - ΔE_SE`).
    pub loss: f64,
}

/// Why a problem could not be set up.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// No isometric equilibrium exists at the initial length and activation.
    #[error("no isometric equilibrium at l_M = {l_m} m, q = {q}: the SE carries only {f_se:.6} N when stretched to the whole muscle length but the AE pulls {f_ae:.6} N; lengthen `protocol.length` or soften the AE")]
    NoEquilibrium {
        /// Muscle length in m.
        l_m: f64,
        /// Activation.
        q: f64,
        /// `F_SE(l_M)` in N.
        f_se: f64,
        /// `F_AE` at `l_AE -> 0` in N.
        f_ae: f64,
    },
    /// The Hatze model has no value at the initial AE length.
    #[error("activation_dynamics (hatze): l_AE / l_opt = {ratio:.4} at t = 0 must be < k = {k}")]
    HatzeRange {
        /// `l_AE / l_opt`.
        ratio: f64,
        /// `k`.
        k: f64,
    },
}

/// A scenario turned into something an integrator can run.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The scenario it came from.
    pub scenario: Scenario,
    pub(crate) muscle: Muscle,
    pub(crate) drive: Drive,
    pub(crate) hill: HillParams,
    /// What sinks learn before the first sample.
    header: RunHeader,
    /// Stop times in (0, duration], increasing, the last one `duration`.
    stops: Vec<f64>,
    initial: Vec<f64>,
    initial_phase: Phase,
    /// `l_M,max` at full activation (Eq. 15) in m/s, for the maintenance heat (Eq. 22).
    pub(crate) v_max: f64,
    pub(crate) c_h0: f64,
    e_se0: f64,
}

impl Problem {
    /// Sets up a checked scenario: stop times, initial state (isometric equilibrium
    /// unless `initial.l_se` is given).
    pub fn new(scenario: Scenario) -> Result<Self, SetupError> {
        let muscle = scenario.muscle.clone();
        let drive = scenario.drive.clone();
        let hill = muscle.hill();
        let mut stops: Vec<f64> = protocol_times(&scenario.protocol)
            .into_iter()
            .chain(drive.signal().breakpoints())
            .filter(|t| *t > 0.0 && *t < scenario.duration)
            .collect();
        stops.push(scenario.duration);
        stops.sort_by(f64::total_cmp);
        stops.dedup();
        let v_max = hill.v_max(muscle.f_ae_max);
        let c_h0 = muscle.c_h0();
        let mut p = Problem {
            header: RunHeader::of(&scenario),
            muscle,
            drive,
            hill,
            stops,
            initial: Vec::new(),
            initial_phase: Phase {
                t0: 0.0,
                mech: Mechanics::Kinematic { l0: 0.0, v: 0.0 },
                input: (0.0, 0.0),
                layout: Layout::new(MechKind::Kinematic, StateFeatures::NONE),
            },
            v_max,
            c_h0,
            e_se0: 0.0,
            scenario,
        };
        p.set_initial_state()?;
        Ok(p)
    }

    /// Stop times in (0, duration], increasing; the last one is the duration.
    pub fn stops(&self) -> &[f64] {
        &self.stops
    }

    /// True when a protocol or input event (step, kink, release, ramp corner) falls
    /// exactly at `t`. Used for events at the duration itself, which validation allows and
    /// whose grid point must show the state after the jump.
    pub fn has_event_at(&self, t: f64) -> bool {
        protocol_times(&self.scenario.protocol).contains(&t) || self.drive.signal().breakpoints().contains(&t)
    }

    /// The phase and state at `t = 0`, before any event at `t = 0` is applied.
    pub fn initial(&self) -> (Phase, &[f64]) {
        (self.initial_phase, &self.initial)
    }

    /// SE energy at `t = 0` in J.
    pub fn e_se0(&self) -> f64 {
        self.e_se0
    }

    /// The run header sinks receive in [`Sink::begin`](crate::integrate::Sink::begin).
    pub fn header(&self) -> &RunHeader {
        &self.header
    }

    /// The closed-form Hill parameters of the muscle (closure kappa).
    pub fn hill(&self) -> HillParams {
        self.hill
    }

    /// The mechanics in force from `t` on (`after = true`: events at `t` applied).
    pub fn mechanics_at(&self, t: f64, after: bool) -> Mechanics {
        let passed = |te: f64| if after { te <= t } else { te < t };
        match &self.scenario.protocol {
            Protocol::Isometric { length } => Mechanics::Kinematic { l0: *length, v: 0.0 },
            Protocol::Isovelocity { length, start, velocity, stop } => {
                let end = stop.unwrap_or(f64::INFINITY);
                if !passed(*start) {
                    Mechanics::Kinematic { l0: *length, v: 0.0 }
                } else if !passed(end) {
                    Mechanics::Kinematic { l0: length + velocity * (t - start), v: *velocity }
                } else {
                    Mechanics::Kinematic { l0: length + velocity * (end - start), v: 0.0 }
                }
            }
            Protocol::LengthSteps { length, steps } => {
                let l = length + steps.iter().filter(|s| passed(s.0)).map(|s| s.1).sum::<f64>();
                Mechanics::Kinematic { l0: l, v: 0.0 }
            }
            Protocol::LengthTable { points } => {
                let k = points.partition_point(|p| passed(p.0));
                if k == 0 || k == points.len() {
                    let last = points[k.saturating_sub(1)];
                    Mechanics::Kinematic { l0: last.1, v: 0.0 }
                } else {
                    let (t0, l0) = points[k - 1];
                    let (t1, l1) = points[k];
                    let v = (l1 - l0) / (t1 - t0);
                    Mechanics::Kinematic { l0: l0 + v * (t - t0), v }
                }
            }
            Protocol::Isotonic { length, release, force } => {
                if passed(*release) {
                    Mechanics::ForceClamp { force: *force, l_se: self.muscle.serial.length_at(*force) }
                } else {
                    Mechanics::Kinematic { l0: *length, v: 0.0 }
                }
            }
            Protocol::Inertial { length, release, mass, gravity } => {
                if passed(*release) {
                    Mechanics::Inertial { mass: *mass, gravity: *gravity }
                } else {
                    Mechanics::Kinematic { l0: *length, v: 0.0 }
                }
            }
        }
    }

    fn layout_for(&self, kind: MechKind) -> Layout {
        let features = StateFeatures {
            activation: matches!(self.drive, Drive::Excited { .. }),
            serial_damping: self.muscle.serial_damping.is_some(),
            gearing: matches!(self.muscle.closure, Closure::Gearing { .. }),
        };
        Layout::new(kind, features)
    }

    /// The phase that starts at `t` (events at `t` applied).
    pub fn phase_at(&self, t: f64) -> Phase {
        let mech = self.mechanics_at(t, true);
        Phase { t0: t, mech, input: self.drive.signal().piece_at(t), layout: self.layout_for(mech.kind()) }
    }

    fn set_initial_state(&mut self) -> Result<(), SetupError> {
        let mech = self.mechanics_at(0.0, false);
        let layout = self.layout_for(MechKind::Kinematic);
        let Mechanics::Kinematic { l0: l_m, .. } = mech else {
            unreachable!("every protocol starts with a held length")
        };
        let input = self.drive.signal().piece_at(0.0);
        let act0 = match &self.drive {
            Drive::Prescribed(_) => None,
            Drive::Excited { dynamics, initial, .. } => Some(initial.unwrap_or_else(|| dynamics.steady_state(input.0))),
        };
        let q_of = |l_ae: f64| match (&self.drive, act0) {
            (Drive::Excited { dynamics, .. }, Some(a)) => dynamics.activation(a, l_ae),
            _ => input.0,
        };
        let l_se = match self.scenario.initial.l_se {
            Some(l) => l,
            None => self.equilibrium_l_se(l_m, &q_of)?,
        };
        if let Drive::Excited { dynamics: ActivationDynamics::Hatze(h), .. } = &self.drive {
            if h.rho(l_m - l_se).is_none() {
                return Err(SetupError::HatzeRange { ratio: (l_m - l_se) / h.l_opt, k: h.k });
            }
        }
        let mut y = vec![0.0; layout.n];
        y[layout.l_se.unwrap()] = l_se;
        if let (Some(i), Some(a)) = (layout.act, act0) {
            y[i] = a;
        }
        self.e_se0 = match layout.w_se {
            Some(_) => 0.0,
            None => self.muscle.serial.energy(l_se),
        };
        self.initial_phase = Phase { t0: 0.0, mech, input, layout };
        self.initial = y;
        Ok(())
    }

    /// Solves `F_SE(l_SE) = F_AE(q, l_M - l_SE)` on `(slack, l_M)` by bisection.
    fn equilibrium_l_se(&self, l_m: f64, q_of: &dyn Fn(f64) -> f64) -> Result<f64, SetupError> {
        let m = &self.muscle;
        let f_ae = |l_ae: f64| q_of(l_ae) * m.f_ae_max * m.force_length.value(l_ae);
        let slack = m.serial.slack_length();
        let g = |l_se: f64| m.serial.force(l_se) - f_ae(l_m - l_se);
        if f_ae(l_m - slack) <= 0.0 {
            return Ok(slack);
        }
        let (mut lo, mut hi) = (slack, l_m);
        if g(hi) <= 0.0 {
            return Err(SetupError::NoEquilibrium { l_m, q: q_of(0.0), f_se: m.serial.force(l_m), f_ae: f_ae(0.0) });
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if g(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(0.5 * (lo + hi))
    }

    /// Applies the events at stop time `t` to the state `y` of phase `old` (at `t`):
    /// returns the new phase, writes its state into `out`, and appends what happened to
    /// `events`.
    pub fn transition(&self, old: &Phase, t: f64, y: &[f64], out: &mut Vec<f64>, events: &mut Vec<Event>) -> Phase {
        let s = self.snapshot(old, t, y);
        let new = self.phase_at(t);
        let (lo, ln) = (&old.layout, &new.layout);
        out.clear();
        out.resize(ln.n, 0.0);
        // Carry activation and quadratures.
        if let (Some(a), Some(b)) = (lo.act, ln.act) {
            out[b] = y[a];
        }
        out[ln.w_m] = y[lo.w_m];
        out[ln.w_ae] = y[lo.w_ae];
        out[ln.q_pde] = y[lo.q_pde];
        out[ln.q_h0] = y[lo.q_h0];
        if let (Some(a), Some(b)) = (lo.q_sde, ln.q_sde) {
            out[b] = y[a];
        }
        if let (Some(a), Some(b)) = (lo.w_se, ln.w_se) {
            out[b] = y[a];
        }
        let serial = &self.muscle.serial;
        match new.mech {
            Mechanics::Kinematic { l0, .. } => {
                // The PDE cannot move in zero time: the SE takes a length step whole.
                let delta = l0 - s.l_m;
                let l_se = s.l_se + delta;
                out[ln.l_se.unwrap()] = l_se;
                if delta != 0.0 && self.is_length_step(t) {
                    let work = serial.energy(l_se) - serial.energy(s.l_se);
                    events.push(Event { kind: EventKind::LengthStep, t, jump: delta, work, loss: 0.0 });
                }
            }
            Mechanics::ForceClamp { force, l_se: l_clamp } => {
                out[ln.l_ae.unwrap()] = s.l_ae;
                let released = old.mech.kind() != MechKind::ForceClamp;
                let (work, loss) = match ln.l_se {
                    // A damped or geared SE keeps its length through the force step.
                    Some(i) => {
                        out[i] = s.l_se;
                        (0.0, 0.0)
                    }
                    // Quick-release recoil: l_SE jumps to F_SE^{-1}(F_clamp) while the load
                    // does F_clamp · Δl_SE of work; the rest of ΔE_SE is lost at once.
                    None => {
                        let work = force * (l_clamp - s.l_se);
                        (work, work - (serial.energy(l_clamp) - serial.energy(s.l_se)))
                    }
                };
                if released {
                    events.push(Event { kind: EventKind::Release, t, jump: force - s.f_m, work, loss });
                }
            }
            Mechanics::Inertial { .. } => {
                out[ln.l_m.unwrap()] = s.l_m;
                out[ln.v_m.unwrap()] = s.v_m;
                out[ln.l_se.unwrap()] = s.l_se;
                if old.mech.kind() != MechKind::Inertial {
                    events.push(Event { kind: EventKind::Release, t, jump: 0.0, work: 0.0, loss: 0.0 });
                }
            }
        }
        self.input_events(t, events);
        self.kink_events(old, &new, t, events);
        new
    }

    fn is_length_step(&self, t: f64) -> bool {
        matches!(&self.scenario.protocol, Protocol::LengthSteps { steps, .. } if steps.iter().any(|s| s.0 == t))
    }

    fn input_events(&self, t: f64, events: &mut Vec<Event>) {
        let signal = self.drive.signal();
        let jump = signal.jump_at(t);
        let excited = matches!(self.drive, Drive::Excited { .. });
        if jump != 0.0 {
            let kind = if excited { EventKind::ExcitationStep } else { EventKind::ActivationStep };
            events.push(Event { kind, t, jump, work: 0.0, loss: 0.0 });
        } else if signal.breakpoints().contains(&t) {
            let kind = if excited { EventKind::ExcitationKink } else { EventKind::ActivationKink };
            events.push(Event { kind, t, jump: 0.0, work: 0.0, loss: 0.0 });
        }
    }

    fn kink_events(&self, old: &Phase, new: &Phase, t: f64, events: &mut Vec<Event>) {
        if let (Mechanics::Kinematic { v: v0, .. }, Mechanics::Kinematic { v: v1, .. }) = (old.mech, new.mech) {
            if v0 != v1 {
                let kind = match &self.scenario.protocol {
                    Protocol::Isovelocity { start, .. } if *start == t => EventKind::RampStart,
                    Protocol::Isovelocity { .. } => EventKind::RampStop,
                    _ => EventKind::LengthKink,
                };
                events.push(Event { kind, t, jump: v1 - v0, work: 0.0, loss: 0.0 });
            }
        }
    }
}

fn protocol_times(p: &Protocol) -> Vec<f64> {
    match p {
        Protocol::Isometric { .. } => vec![],
        Protocol::Isovelocity { start, stop, .. } => std::iter::once(*start).chain(*stop).collect(),
        Protocol::LengthSteps { steps, .. } => steps.iter().map(|s| s.0).collect(),
        Protocol::LengthTable { points } => points.iter().map(|p| p.0).collect(),
        Protocol::Isotonic { release, .. } | Protocol::Inertial { release, .. } => vec![*release],
    }
}
