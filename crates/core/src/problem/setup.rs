//! A checked problem: the muscle, its drive, the protocol compiled into phases between
//! stop times (see `schedule.rs`), and the initial state.
//!
//! Every discontinuity (length step, activation or excitation step, ramp corner, release)
//! is a stop time. The driver integrates a phase up to it, asks [`Problem::transition`]
//! for the state just after it (booking the work and loss of the jump), and restarts.
//! Inside a phase the right-hand side is smooth.

use super::error::SetupError;
use super::event::Event;
use super::event_kind::EventKind;
use super::header::RunHeader;
use super::layout::{Layout, MechKind, StateFeatures};
use super::phase::{Mechanics, Phase};
use super::schedule::Schedule;
use crate::analytic::HillParams;
use crate::laws::{ForceLength, SerialElastic};
use crate::model::activation::{ActivationDynamics, Drive};
use crate::model::{Closure, Muscle};
use crate::scenario::{grid_count, OutputOptions, Scenario, SolverOptions};

/// A scenario turned into something an integrator can run.
#[derive(Debug, Clone)]
pub struct Problem {
    pub(crate) muscle: Muscle,
    pub(crate) drive: Drive,
    pub(crate) hill: HillParams,
    /// What sinks learn before the first sample.
    header: RunHeader,
    duration: f64,
    solver: SolverOptions,
    output: OutputOptions,
    schedule: Schedule,
    initial: Vec<f64>,
    initial_phase: Phase,
    /// `l_M,max` at full activation (Eq. 15) in m/s, for the maintenance heat (Eq. 22).
    pub(crate) v_max: f64,
    pub(crate) c_h0: f64,
    e_se0: f64,
    e_pee0: f64,
}

impl Problem {
    /// Sets up a checked scenario: the protocol compiled into a schedule (stop times,
    /// mechanics per piece, events), the initial state (isometric equilibrium unless
    /// `initial.l_se` is given). The problem keeps only what the run needs; the scenario's
    /// name, description and JSON reach the sinks as the run header ([`RunHeader`]), built
    /// here once.
    pub fn new(scenario: &Scenario) -> Result<Self, SetupError> {
        let muscle = scenario.muscle().clone();
        let drive = scenario.drive().clone();
        let hill = muscle.hill();
        let schedule = Schedule::new(scenario.protocol(), &drive, &muscle, scenario.duration());
        let v_max = hill.v_max(muscle.f_ae_max);
        let c_h0 = muscle.c_h0();
        let mut p = Problem {
            header: RunHeader::of(scenario),
            muscle,
            drive,
            hill,
            duration: scenario.duration(),
            solver: scenario.solver(),
            output: scenario.output(),
            schedule,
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
            e_pee0: 0.0,
        };
        p.set_initial_state(scenario.initial().l_se)?;
        Ok(p)
    }

    /// The run header sinks receive in [`Sink::begin`](crate::integrate::Sink::begin).
    pub fn header(&self) -> &RunHeader {
        &self.header
    }

    /// Run length in s.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Integrator settings.
    pub fn solver(&self) -> SolverOptions {
        self.solver
    }

    /// Output settings.
    pub fn output(&self) -> OutputOptions {
        self.output
    }

    /// Samples per second of the output grid.
    pub fn output_rate(&self) -> f64 {
        self.output.rate
    }

    /// Number of samples on the output grid, `floor(duration · rate) + 1`.
    pub fn sample_count(&self) -> u64 {
        grid_count(self.duration, self.output.rate)
    }

    /// The muscle.
    pub fn muscle(&self) -> &Muscle {
        &self.muscle
    }

    /// Activation source.
    pub fn drive(&self) -> &Drive {
        &self.drive
    }

    /// Stop times in (0, duration], increasing; the last one is the duration.
    pub fn stops(&self) -> &[f64] {
        self.schedule.stops()
    }

    /// True when a protocol or input event (step, kink, release, ramp corner) falls
    /// exactly at `t`. Used for events at the duration itself, which validation allows and
    /// whose grid point must show the state after the jump.
    pub fn has_event_at(&self, t: f64) -> bool {
        self.schedule.has_event_at(t)
    }

    /// The size in m of the protocol's length step at `t`, if it has one there.
    pub fn length_step_at(&self, t: f64) -> Option<f64> {
        self.schedule.length_step_at(t)
    }

    /// The phase and state at `t = 0`, before any event at `t = 0` is applied.
    pub fn initial(&self) -> (Phase, &[f64]) {
        (self.initial_phase, &self.initial)
    }

    /// SE energy at `t = 0` in J.
    pub fn e_se0(&self) -> f64 {
        self.e_se0
    }

    /// Parallel elastic element energy at `t = 0` in J (0 without one).
    pub fn e_pee0(&self) -> f64 {
        self.e_pee0
    }

    /// The closed-form Hill parameters of the muscle (closure kappa).
    pub fn hill(&self) -> HillParams {
        self.hill
    }

    /// The mechanics in force from `t` on (`after = true`: events at `t` applied).
    pub fn mechanics_at(&self, t: f64, after: bool) -> Mechanics {
        self.schedule.mechanics_at(t, after)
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

    fn set_initial_state(&mut self, initial_l_se: Option<f64>) -> Result<(), SetupError> {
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
        let l_se = match initial_l_se {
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
        self.e_pee0 = self.muscle.e_pee(l_m - l_se);
        self.initial_phase = Phase { t0: 0.0, mech, input, layout };
        self.initial = y;
        Ok(())
    }

    /// Solves `F_SE(l_SE) = F_AE(q, l_M - l_SE) + F_PEE(l_M - l_SE)` on `(slack, l_M)` by
    /// bisection (the PEE term is 0 without one).
    fn equilibrium_l_se(&self, l_m: f64, q_of: &dyn Fn(f64) -> f64) -> Result<f64, SetupError> {
        let m = &self.muscle;
        let active = |l_ae: f64| q_of(l_ae) * m.f_ae_max * m.force_length.value(l_ae);
        let f_ae = |l_ae: f64| match &m.parallel {
            None => active(l_ae),
            Some(_) => active(l_ae) + m.f_pee(l_ae),
        };
        let slack = m.serial.slack_length();
        let g = |l_se: f64| m.serial.force(l_se) - f_ae(l_m - l_se);
        if f_ae(l_m - slack) <= 0.0 {
            return Ok(slack);
        }
        if g(l_m) <= 0.0 {
            return Err(SetupError::NoEquilibrium { l_m, q: q_of(0.0), f_se: m.serial.force(l_m), f_ae: f_ae(0.0) });
        }
        Ok(crate::bisect::root_of_increasing(g, slack, l_m))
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
                if delta != 0.0 && self.schedule.length_step_at(t).is_some() {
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
                let kind = self.schedule.kink_kind(t);
                events.push(Event { kind, t, jump: v1 - v0, work: 0.0, loss: 0.0 });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{self, Control, VecSink};
    use serde_json::json;

    fn scenario(protocol: serde_json::Value) -> Scenario {
        Scenario::from_value(&json!({
            "name": "schedule", "duration": 0.4, "output": {"rate": 1000},
            "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.2,
                       "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0}},
            "activation": {"type": "steps", "points": [[0, 0], [0.05, 1]]},
            "protocol": protocol
        }))
        .unwrap()
    }

    fn events(p: &Problem) -> Vec<(EventKind, f64)> {
        let mut sink = VecSink::default();
        assert!(integrate::run(p, &mut sink, &Control::default()).outcome.is_ok());
        sink.events.iter().map(|e| (e.kind, e.t)).collect()
    }

    #[test]
    fn isovelocity_stop_times_and_events_come_from_the_schedule() {
        let s = scenario(json!({"type": "isovelocity", "length": 0.06, "start": 0.1, "velocity": -0.01, "stop": 0.3}));
        let p = Problem::new(&s).unwrap();
        assert_eq!(p.stops(), &[0.05, 0.1, 0.3, 0.4]);
        assert_eq!((p.duration(), p.output_rate(), p.sample_count()), (0.4, 1000.0, 401));
        assert!(p.has_event_at(0.3) && !p.has_event_at(0.2));
        assert_eq!(
            events(&p),
            [
                (EventKind::ActivationKink, 0.0),
                (EventKind::ActivationStep, 0.05),
                (EventKind::RampStart, 0.1),
                (EventKind::RampStop, 0.3)
            ]
        );
        assert_eq!(p.mechanics_at(0.3, true), Mechanics::Kinematic { l0: 0.06 + -0.01 * (0.3 - 0.1), v: 0.0 });
    }

    #[test]
    fn length_step_stop_times_and_events_come_from_the_schedule() {
        let s = scenario(json!({"type": "length_steps", "length": 0.06, "steps": [[0.2, -0.0005], [0.3, 0.0005]]}));
        let p = Problem::new(&s).unwrap();
        assert_eq!(p.stops(), &[0.05, 0.2, 0.3, 0.4]);
        assert_eq!((p.length_step_at(0.2), p.length_step_at(0.25)), (Some(-0.0005), None));
        let ev = events(&p);
        // The step of the activation points at t = 0 is a kink (no jump: 0 -> 0).
        assert_eq!(
            ev,
            [
                (EventKind::ActivationKink, 0.0),
                (EventKind::ActivationStep, 0.05),
                (EventKind::LengthStep, 0.2),
                (EventKind::LengthStep, 0.3)
            ]
        );
        assert_eq!(p.mechanics_at(0.3, false), Mechanics::Kinematic { l0: 0.06 + -0.0005, v: 0.0 });
    }
}
