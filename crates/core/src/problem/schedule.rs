//! The protocol compiled once into a schedule: the pieces of outer-end mechanics between
//! protocol times, the stop times of the run, and what each protocol time is (a length
//! step, a ramp start, a kink, a release).
//!
//! A protocol (see `docs/scenarios.md`) says what the outer end does as a function of
//! time. [`Schedule::new`] turns it into pieces `[from_k, from_{k+1})`, each with a rule
//! for the mechanics inside it; every later question of the run (the mechanics at `t`,
//! whether `t` is a length step) reads the schedule instead of the protocol. The first
//! piece starts at `-∞`, so the state before an event at `t = 0` has mechanics too.
//! Lengths are computed by the same expressions, in the same order, as the protocol
//! definitions (`l0 + v · (t - t0)`, the sum of the steps so far), so the numbers do not
//! depend on this compilation.

use super::event_kind::EventKind;
use super::phase::Mechanics;
use crate::laws::SerialElastic;
use crate::model::activation::Drive;
use crate::model::Muscle;
use crate::scenario::Protocol;

/// The rule for the mechanics inside one piece.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rule {
    /// `l_M = l`, at rest.
    Hold(f64),
    /// `l_M(t) = l0 + v · (t - t0)`.
    Ramp { t0: f64, l0: f64, v: f64 },
    /// A mechanics that does not depend on `t` (force clamp, inertial load).
    Fixed(Mechanics),
}

/// What the kinks of a kinematic protocol are called in outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kinks {
    /// An isovelocity ramp: its start and its stop.
    Ramp { start: f64 },
    /// Corners of a length table.
    Table,
}

/// A protocol compiled for one run.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Schedule {
    /// `(from, rule)`, `from` non-decreasing, the first `-∞`.
    pieces: Vec<(f64, Rule)>,
    /// Every time the protocol names (steps, ramp corners, table points, release).
    protocol_times: Vec<f64>,
    /// The input signal's breakpoints.
    input_times: Vec<f64>,
    /// `(t, delta)` of the length steps.
    steps: Vec<(f64, f64)>,
    kinks: Kinks,
    /// Stop times in (0, duration], increasing, the last one `duration`.
    stops: Vec<f64>,
}

impl Schedule {
    /// Compiles `protocol` (and the breakpoints of `drive`) for a run of `duration` s.
    pub(crate) fn new(protocol: &Protocol, drive: &Drive, muscle: &Muscle, duration: f64) -> Self {
        let from_start = f64::NEG_INFINITY;
        let mut kinks = Kinks::Table;
        let mut steps = Vec::new();
        let (pieces, protocol_times) = match protocol {
            Protocol::Isometric { length } => (vec![(from_start, Rule::Hold(*length))], vec![]),
            Protocol::Isovelocity { length, start, velocity, stop } => {
                kinks = Kinks::Ramp { start: *start };
                let mut pieces = vec![
                    (from_start, Rule::Hold(*length)),
                    (*start, Rule::Ramp { t0: *start, l0: *length, v: *velocity }),
                ];
                if let Some(end) = stop {
                    pieces.push((*end, Rule::Hold(length + velocity * (end - start))));
                }
                (pieces, std::iter::once(*start).chain(*stop).collect())
            }
            Protocol::LengthSteps { length, steps: given } => {
                steps.clone_from(given);
                let mut pieces = vec![(from_start, Rule::Hold(*length))];
                for k in 1..=given.len() {
                    let l = length + given[..k].iter().map(|s| s.1).sum::<f64>();
                    pieces.push((given[k - 1].0, Rule::Hold(l)));
                }
                (pieces, given.iter().map(|s| s.0).collect())
            }
            Protocol::LengthTable { points } => {
                let mut pieces = vec![(from_start, Rule::Hold(points[0].1))];
                for w in points.windows(2) {
                    let ((t0, l0), (t1, l1)) = (w[0], w[1]);
                    pieces.push((t0, Rule::Ramp { t0, l0, v: (l1 - l0) / (t1 - t0) }));
                }
                let last = points[points.len() - 1];
                pieces.push((last.0, Rule::Hold(last.1)));
                (pieces, points.iter().map(|p| p.0).collect())
            }
            Protocol::Isotonic { length, release, force } => {
                let clamp = Mechanics::ForceClamp { force: *force, l_se: muscle.serial.length_at(*force) };
                (vec![(from_start, Rule::Hold(*length)), (*release, Rule::Fixed(clamp))], vec![*release])
            }
            Protocol::Inertial { length, release, mass, gravity } => {
                let load = Mechanics::Inertial { mass: *mass, gravity: *gravity };
                (vec![(from_start, Rule::Hold(*length)), (*release, Rule::Fixed(load))], vec![*release])
            }
        };
        let input_times = drive.signal().breakpoints();
        let mut stops: Vec<f64> =
            protocol_times.iter().chain(&input_times).copied().filter(|t| *t > 0.0 && *t < duration).collect();
        stops.push(duration);
        stops.sort_by(f64::total_cmp);
        stops.dedup();
        Schedule { pieces, protocol_times, input_times, steps, kinks, stops }
    }

    /// Stop times in (0, duration], increasing; the last one is the duration.
    pub(crate) fn stops(&self) -> &[f64] {
        &self.stops
    }

    /// The mechanics in force from `t` on (`after = true`: events at `t` applied).
    pub(crate) fn mechanics_at(&self, t: f64, after: bool) -> Mechanics {
        let passed = |te: f64| if after { te <= t } else { te < t };
        // The first piece starts at -∞ and so has always begun.
        let k = self.pieces.partition_point(|p| passed(p.0)).max(1);
        match self.pieces[k - 1].1 {
            Rule::Hold(l) => Mechanics::Kinematic { l0: l, v: 0.0 },
            Rule::Ramp { t0, l0, v } => Mechanics::Kinematic { l0: l0 + v * (t - t0), v },
            Rule::Fixed(m) => m,
        }
    }

    /// True when a protocol or input event falls exactly at `t`.
    pub(crate) fn has_event_at(&self, t: f64) -> bool {
        self.protocol_times.contains(&t) || self.input_times.contains(&t)
    }

    /// The size in m of the length step at `t`, if the protocol has one there.
    pub(crate) fn length_step_at(&self, t: f64) -> Option<f64> {
        self.steps.iter().find(|s| s.0 == t).map(|s| s.1)
    }

    /// What a change of the outer-end velocity at `t` is called.
    pub(crate) fn kink_kind(&self, t: f64) -> EventKind {
        match self.kinks {
            Kinks::Ramp { start } if start == t => EventKind::RampStart,
            Kinks::Ramp { .. } => EventKind::RampStop,
            Kinks::Table => EventKind::LengthKink,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::activation::Signal;
    use crate::scenario::Scenario;
    use serde_json::json;

    fn muscle() -> Muscle {
        let v = json!({
            "name": "m", "duration": 1.0, "activation": 1.0,
            "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.2,
                       "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0}},
            "protocol": {"type": "isometric", "length": 0.06}
        });
        Scenario::from_value(&v).unwrap().muscle().clone()
    }

    fn kinematic(m: Mechanics) -> (f64, f64) {
        match m {
            Mechanics::Kinematic { l0, v } => (l0, v),
            other => panic!("expected kinematic mechanics, got {other:?}"),
        }
    }

    #[test]
    fn isovelocity_ramp_starts_moves_and_stops() {
        let p = Protocol::Isovelocity { length: 0.06, start: 0.1, velocity: -0.02, stop: Some(0.3) };
        let s = Schedule::new(&p, &Drive::Prescribed(Signal::Constant(1.0)), &muscle(), 0.5);
        assert_eq!(s.stops(), &[0.1, 0.3, 0.5]);
        assert_eq!(kinematic(s.mechanics_at(0.1, false)), (0.06, 0.0));
        assert_eq!(kinematic(s.mechanics_at(0.1, true)), (0.06, -0.02));
        assert_eq!(kinematic(s.mechanics_at(0.2, true)), (0.06 + -0.02 * (0.2 - 0.1), -0.02));
        assert_eq!(kinematic(s.mechanics_at(0.3, false)).1, -0.02);
        assert_eq!(kinematic(s.mechanics_at(0.3, true)), (0.06 + -0.02 * (0.3 - 0.1), 0.0));
        assert_eq!(s.kink_kind(0.1), EventKind::RampStart);
        assert_eq!(s.kink_kind(0.3), EventKind::RampStop);
        assert!(s.has_event_at(0.3) && !s.has_event_at(0.2));
        assert_eq!(s.length_step_at(0.1), None);
    }

    #[test]
    fn open_ended_ramp_never_stops() {
        let p = Protocol::Isovelocity { length: 0.06, start: 0.0, velocity: 0.01, stop: None };
        let s = Schedule::new(&p, &Drive::Prescribed(Signal::Constant(1.0)), &muscle(), 0.4);
        assert_eq!(s.stops(), &[0.4]);
        assert_eq!(kinematic(s.mechanics_at(0.0, false)), (0.06, 0.0));
        assert_eq!(kinematic(s.mechanics_at(0.4, true)), (0.06 + 0.01 * 0.4, 0.01));
    }

    #[test]
    fn length_steps_add_up_and_name_their_times() {
        let p = Protocol::LengthSteps { length: 0.06, steps: vec![(0.1, 0.001), (0.2, -0.003), (0.6, 0.5)] };
        let s = Schedule::new(&p, &Drive::Prescribed(Signal::Constant(1.0)), &muscle(), 0.5);
        // The step after the end is no stop time; the end is.
        assert_eq!(s.stops(), &[0.1, 0.2, 0.5]);
        assert_eq!(kinematic(s.mechanics_at(0.1, false)), (0.06, 0.0));
        assert_eq!(kinematic(s.mechanics_at(0.1, true)), (0.06 + 0.001, 0.0));
        assert_eq!(kinematic(s.mechanics_at(0.2, true)), (0.06 + (0.001 + -0.003), 0.0));
        assert_eq!(kinematic(s.mechanics_at(0.15, true)).0, 0.06 + 0.001);
        assert_eq!(s.length_step_at(0.2), Some(-0.003));
        assert_eq!(s.length_step_at(0.15), None);
    }

    #[test]
    fn length_table_ramps_between_points_and_holds_after_the_last() {
        let p = Protocol::LengthTable { points: vec![(0.0, 0.06), (0.1, 0.07), (0.3, 0.07), (0.4, 0.05)] };
        let s = Schedule::new(&p, &Drive::Prescribed(Signal::Constant(1.0)), &muscle(), 1.0);
        assert_eq!(s.stops(), &[0.1, 0.3, 0.4, 1.0]);
        assert_eq!(kinematic(s.mechanics_at(0.0, false)), (0.06, 0.0));
        let v = (0.07 - 0.06) / (0.1 - 0.0);
        assert_eq!(kinematic(s.mechanics_at(0.0, true)), (0.06, v));
        assert_eq!(kinematic(s.mechanics_at(0.05, true)), (0.06 + v * 0.05, v));
        assert_eq!(kinematic(s.mechanics_at(0.2, true)), (0.07, 0.0));
        assert_eq!(kinematic(s.mechanics_at(0.4, true)), (0.05, 0.0));
        assert_eq!(s.kink_kind(0.3), EventKind::LengthKink);
    }

    #[test]
    fn a_release_switches_to_the_clamp_or_the_load() {
        let m = muscle();
        let q = Drive::Prescribed(Signal::Constant(1.0));
        let iso = Schedule::new(&Protocol::Isotonic { length: 0.06, release: 0.2, force: 10.0 }, &q, &m, 0.5);
        assert_eq!(kinematic(iso.mechanics_at(0.2, false)), (0.06, 0.0));
        assert_eq!(iso.mechanics_at(0.2, true), Mechanics::ForceClamp { force: 10.0, l_se: m.serial.length_at(10.0) });
        let protocol = Protocol::Inertial { length: 0.06, release: 0.2, mass: 0.1, gravity: 9.81 };
        let load = Schedule::new(&protocol, &q, &m, 0.5);
        assert_eq!(load.mechanics_at(0.3, true), Mechanics::Inertial { mass: 0.1, gravity: 9.81 });
        assert_eq!(load.stops(), &[0.2, 0.5]);
    }
}
