//! Which scenario paths are differentiable parameters: a dotted path (the ones
//! `sedof fit --param` takes) names one [`Field`] of the checked model, given the law the
//! scenario chose at that place. Each sensitivity direction is a combination of fields
//! ([`Direction`]), so a derived quantity such as a lift-off release time that moves with
//! the muscle can be carried along with the parameter that moves it.

use super::error::SensitivityError;
use crate::laws::{ForceLengthLaw, ParallelLaw, SerialLaw};
use crate::model::activation::{ActivationDynamics, Drive, Signal};
use crate::model::Closure;
use crate::scenario::{Protocol, Scenario};

/// A differentiable scalar of the checked model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Field {
    FAeMax,
    DPdeMax,
    RPde,
    CH0,
    SerialStiffness,
    SerialSlack,
    ToeDuNll,
    ToeDuL,
    ToeDf0,
    FlSlope,
    FlLRef,
    BellLOpt,
    BellAscWidth,
    BellAscExponent,
    BellDesWidth,
    BellDesExponent,
    PeeStiffness,
    PeeSlack,
    PeeExponent,
    TauAct,
    TauDeact,
    QMin,
    Length,
    Velocity,
    Force,
    Mass,
    Gravity,
    Release,
    InitialLSe,
    Kappa,
    SdeDMax,
    SdeR,
    EccForceRatio,
    EccSlopeRatio,
    EccFloor,
    HatzeM,
    HatzeC,
    HatzeEta,
    HatzeK,
    HatzeQ0,
    HatzeNu,
    HatzeLOpt,
    /// The isovelocity ramp's start and stop.
    RampStart,
    RampStop,
    /// Time and size of the length step with this index.
    StepTime(u16),
    StepSize(u16),
    /// Time and value of the input signal's point with this index (`SignalValue(0)`: the
    /// value of a constant signal).
    SignalTime(u16),
    SignalValue(u16),
}

/// One sensitivity direction: the weights of the fields it moves (usually one field with
/// weight 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Direction {
    /// What the direction is called in outputs (the scenario path).
    pub name: String,
    /// `(field, d field / d direction)`.
    pub weights: Vec<(Field, f64)>,
    /// The size of the direction's unit for error control (the parameter's magnitude, so
    /// that the integrator controls `p · ds/dp`, which has the state's units); any
    /// positive number gives the same derivatives up to the tolerances.
    pub scale: f64,
}

fn unsupported(path: &str, reason: impl Into<String>) -> SensitivityError {
    SensitivityError::Unsupported { path: path.to_string(), reason: reason.into() }
}

const CUSTOM: &str = "the law is a user-supplied trait object (Custom): it is differentiated \
     with respect to the state through its analytic slope, but it has no parameters to \
     differentiate";
const TABLE: &str =
    "table points are not differentiable parameters (the law is differentiated with respect to the state only)";

/// The field a scenario path names in this scenario, or why it has none.
pub fn field_of(path: &str, scenario: &Scenario) -> Result<Field, SensitivityError> {
    let m = scenario.muscle();
    let p = scenario.protocol();
    let (head, rest) = path.split_once('.').unwrap_or((path, ""));
    let field = match (head, rest) {
        ("muscle", "f_ae_max") => Field::FAeMax,
        ("muscle", "d_pde_max") => Field::DPdeMax,
        ("muscle", "r_pde") => Field::RPde,
        ("muscle", "c_h0") if m.c_h0.is_some() => Field::CH0,
        ("muscle", r) if r.starts_with("serial.") => match (&m.serial, &r["serial.".len()..]) {
            (SerialLaw::Linear(_), "stiffness") => Field::SerialStiffness,
            (SerialLaw::Linear(_) | SerialLaw::ToeLinear(_), "slack_length") => Field::SerialSlack,
            (SerialLaw::ToeLinear(_), "du_nll") => Field::ToeDuNll,
            (SerialLaw::ToeLinear(_), "du_l") => Field::ToeDuL,
            (SerialLaw::ToeLinear(_), "df0") => Field::ToeDf0,
            (SerialLaw::Custom(_), _) => return Err(unsupported(path, CUSTOM)),
            (SerialLaw::Table(_), _) => return Err(unsupported(path, TABLE)),
            _ => return Err(unsupported(path, "not a numeric parameter of this serial law")),
        },
        ("muscle", r) if r.starts_with("force_length.") => match (&m.force_length, &r["force_length.".len()..]) {
            (ForceLengthLaw::Linear(_), "slope") => Field::FlSlope,
            (ForceLengthLaw::Linear(_), "l_ref") => Field::FlLRef,
            (ForceLengthLaw::Bell(_), "l_opt") => Field::BellLOpt,
            (ForceLengthLaw::Bell(_), "ascending.width") => Field::BellAscWidth,
            (ForceLengthLaw::Bell(_), "ascending.exponent") => Field::BellAscExponent,
            (ForceLengthLaw::Bell(_), "descending.width") => Field::BellDesWidth,
            (ForceLengthLaw::Bell(_), "descending.exponent") => Field::BellDesExponent,
            (ForceLengthLaw::Custom(_), _) => return Err(unsupported(path, CUSTOM)),
            (ForceLengthLaw::Table(_), _) => return Err(unsupported(path, TABLE)),
            _ => return Err(unsupported(path, "not a numeric parameter of this force-length law")),
        },
        // Haeufle's form of the power law (issue 35) derives K from the exponent: a
        // derivative at fixed K would not be the one its fields ask for.
        ("muscle", r)
            if r.starts_with("parallel.")
                && scenario.resolved().pointer("/muscle/parallel/rest_length_rel").is_some() =>
        {
            return Err(unsupported(
                path,
                "the power law is given in Haeufle et al.'s form (rest_length_rel, force_rel, stretch_rel): its parameters are not differentiable; give slack_length, stiffness and exponent instead",
            ))
        }
        ("muscle", r) if r.starts_with("parallel.") => match (&m.parallel, &r["parallel.".len()..]) {
            (Some(ParallelLaw::Linear(_) | ParallelLaw::Power(_)), "stiffness") => Field::PeeStiffness,
            (Some(ParallelLaw::Linear(_) | ParallelLaw::Power(_)), "slack_length") => Field::PeeSlack,
            (Some(ParallelLaw::Power(_)), "exponent") => Field::PeeExponent,
            (Some(ParallelLaw::Custom(_)), _) => return Err(unsupported(path, CUSTOM)),
            (Some(ParallelLaw::Table(_)), _) => return Err(unsupported(path, TABLE)),
            _ => {
                return Err(unsupported(
                    path,
                    "not a differentiable parameter of this parallel elastic law (supported: stiffness and slack_length of the linear and power laws, exponent of the power law)",
                ))
            }
        },
        ("muscle", "closure.kappa") if matches!(m.closure, Closure::Gearing { .. }) => Field::Kappa,
        ("muscle", "serial_damping.d_se_max") if m.serial_damping.is_some() => Field::SdeDMax,
        ("muscle", "serial_damping.r_se") if m.serial_damping.is_some() => Field::SdeR,
        ("muscle", "eccentric.force_ratio") if m.eccentric.is_some() => Field::EccForceRatio,
        ("muscle", "eccentric.slope_ratio") if m.eccentric.is_some() => Field::EccSlopeRatio,
        ("muscle", "eccentric.damping_floor") if m.eccentric.is_some() => Field::EccFloor,
        ("activation_dynamics", r) => match (scenario.drive(), r) {
            (Drive::Excited { dynamics: ActivationDynamics::FirstOrder { .. }, .. }, "tau_act") => Field::TauAct,
            (Drive::Excited { dynamics: ActivationDynamics::FirstOrder { .. }, .. }, "tau_deact") => Field::TauDeact,
            (Drive::Excited { dynamics: ActivationDynamics::FirstOrder { .. }, .. }, "q_min") => Field::QMin,
            (Drive::Excited { dynamics: ActivationDynamics::Hatze(_), .. }, r) => match r {
                "m" => Field::HatzeM,
                "c" => Field::HatzeC,
                "eta" => Field::HatzeEta,
                "k" => Field::HatzeK,
                "q0" => Field::HatzeQ0,
                "nu" => Field::HatzeNu,
                "l_opt" => Field::HatzeLOpt,
                _ => return Err(unsupported(path, "parameters of hatze dynamics: m, c, eta, k, q0, nu, l_opt")),
            },
            _ => {
                return Err(unsupported(
                    path,
                    "supported activation parameters: tau_act, tau_deact and q_min of first_order dynamics; m, c, eta, k, q0, nu and l_opt of hatze dynamics",
                ))
            }
        },
        ("protocol", r) => match (p, r) {
            (_, "length") if !matches!(p, Protocol::LengthTable { .. }) => Field::Length,
            (Protocol::Isovelocity { .. }, "start") => Field::RampStart,
            (Protocol::Isovelocity { stop: Some(_), .. }, "stop") => Field::RampStop,
            (Protocol::LengthSteps { steps, .. }, r) if point(r, "steps", steps.len()).is_some() => {
                let (k, j) = point(r, "steps", steps.len()).expect("checked");
                if j == 0 {
                    Field::StepTime(k)
                } else {
                    Field::StepSize(k)
                }
            }
            (Protocol::Isovelocity { .. }, "velocity") => Field::Velocity,
            (Protocol::Isotonic { .. }, "force") => Field::Force,
            (Protocol::Inertial { .. }, "mass") => Field::Mass,
            (Protocol::Inertial { .. }, "gravity") => Field::Gravity,
            (Protocol::Inertial { .. } | Protocol::Isotonic { .. }, "release") => Field::Release,
            _ => {
                return Err(unsupported(
                    path,
                    "supported protocol parameters: length (not for length_table), velocity, start and stop (isovelocity), steps.K.0 and steps.K.1 (the time and size of length step K), force (isotonic), mass and gravity (inertial), release (isotonic, inertial); the points of a length_table are not differentiated",
                ))
            }
        },
        ("initial", "l_se") if scenario.initial().l_se.is_some() => Field::InitialLSe,
        (key @ ("activation" | "excitation"), r) if key == input_key(scenario) => match (scenario.drive().signal(), r) {
            (Signal::Constant(_), "") => Field::SignalValue(0),
            (Signal::Steps(p) | Signal::Ramps(p), r) if point(r, "points", p.len()).is_some() => {
                let (k, j) = point(r, "points", p.len()).expect("checked");
                if j == 0 {
                    Field::SignalTime(k)
                } else {
                    Field::SignalValue(k)
                }
            }
            _ => {
                return Err(unsupported(
                    path,
                    format!("the {key} signal's differentiable numbers are its value (a constant) or points.K.0 and points.K.1 (time and value of point K)"),
                ))
            }
        },
        _ => {
            return Err(unsupported(
                path,
                "not a differentiable parameter (supported: muscle.f_ae_max, d_pde_max, r_pde, c_h0, closure.kappa, serial_damping.d_se_max and r_se, eccentric.force_ratio, slope_ratio and damping_floor, the parameters of the built-in serial, force-length and parallel laws and of the activation dynamics, protocol.length, velocity, start, stop, steps, force, mass, gravity and release, initial.l_se, the activation or excitation signal's value or points)",
            ))
        }
    };
    Ok(field)
}

/// The scenario key of the input signal.
fn input_key(scenario: &Scenario) -> &'static str {
    match scenario.drive() {
        Drive::Prescribed(_) => "activation",
        Drive::Excited { .. } => "excitation",
    }
}

/// `(K, J)` of a path `"<list>.K.J"` into a list of `n` pairs (`J` 0 or 1).
fn point(rest: &str, list: &str, n: usize) -> Option<(u16, u8)> {
    let tail = rest.strip_prefix(list)?.strip_prefix('.')?;
    let (k, j) = tail.split_once('.')?;
    let (k, j): (usize, u8) = (k.parse().ok()?, j.parse().ok()?);
    (k < n && j < 2).then_some((k as u16, j))
}

/// The directions of plain parameter paths (weight 1 each).
pub fn directions(paths: &[&str], scenario: &Scenario) -> Result<Vec<Direction>, SensitivityError> {
    paths
        .iter()
        .map(|p| {
            let field = field_of(p, scenario)?;
            let value = value_at(scenario.resolved(), p).unwrap_or(1.0).abs();
            let scale = if value > 0.0 && value.is_finite() { value } else { 1.0 };
            Ok(Direction { name: p.to_string(), weights: vec![(field, 1.0)], scale })
        })
        .collect()
}

/// The number at a dotted path of a JSON document.
fn value_at(v: &serde_json::Value, path: &str) -> Option<f64> {
    path.split('.').try_fold(v, |node, part| node.get(part)).and_then(serde_json::Value::as_f64)
}
