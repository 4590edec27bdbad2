//! Stage two of loading: a JSON value becomes a checked [`Scenario`], or the full list of
//! problems. The field names, units and rules here are the ones `schema.rs` documents.

use super::check_eccentric::eccentric;
use super::check_parallel::parallel;
use super::check_table::{interpolation, spring_table, table_points};
use super::options::{grid_count, Initial, Method, OutputOptions, SolverOptions};
use super::protocol::Protocol;
use super::read::{join, number, pairs, show, Issue, Issues, Obj, Rule};
use crate::analytic::HillParams;
use crate::laws::{
    Bell, BellLimb, ForceLength, ForceLengthLaw, LinearForceLength, LinearSerial, ParallelDamper, SerialDamper,
    SerialLaw, Table, ToeLinear,
};
use crate::model::activation::{ActivationDynamics, Drive, Hatze, Signal};
use crate::model::{Closure, Muscle};
use crate::num::Num;
use serde_json::Value;

/// Most samples one run may write (a guard against `rate` typos filling a disk).
pub const MAX_SAMPLES: u64 = 200_000_000;

/// Every checked field of a scenario, for [`super::Scenario`] to take over (the checker
/// names no type that uses it, so the two files do not depend on each other).
#[derive(Debug)]
pub(super) struct Checked {
    pub name: String,
    pub description: Option<String>,
    pub duration: f64,
    pub muscle: Muscle,
    pub drive: Drive,
    pub protocol: Protocol,
    pub initial: Initial,
    pub solver: SolverOptions,
    pub output: OutputOptions,
    pub warnings: Vec<String>,
}

/// Checks every field of `v`; all problems at once.
/// Longest scenario name: output files are named after it (`NAME.mcap`, `NAME-hill.csv`),
/// and file systems allow 255 bytes a name.
pub const MAX_NAME_LEN: usize = 128;

pub(super) fn scenario(v: &Value) -> Result<Checked, Vec<Issue>> {
    let mut is = Issues::default();
    let Some(mut top) = Obj::new(v, "", &mut is) else {
        return Err(is.0);
    };
    let name = top.string("name", &mut is).map(str::to_string);
    if let Some(n) = &name {
        let ok = !n.is_empty()
            && n.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
            && !n.starts_with('.');
        let shown = show(&Value::String(n.clone()));
        if !ok {
            is.push(
                "name",
                shown,
                "must be non-empty, of ASCII letters and digits, '-', '_' or '.', not starting with '.' (it names output files)",
            );
        } else if n.len() > MAX_NAME_LEN {
            is.push(
                "name",
                shown,
                format!(
                    "is {} characters long; at most {MAX_NAME_LEN} are allowed (it names output files, whose names the file system limits to 255 bytes)",
                    n.len()
                ),
            );
        }
    }
    let description = match top.get("description") {
        None => None,
        Some(Value::String(s)) => Some(s.clone()),
        Some(other) => {
            is.push("description", show(other), "must be a string");
            None
        }
    };
    let duration = top.num("duration", Rule::Positive, &mut is);
    let muscle = top.require("muscle", &mut is).and_then(|m| muscle(m, &mut is));
    let protocol = top.require("protocol", &mut is).and_then(|p| protocol(p, duration, &mut is));
    let drive = drive(&mut top, duration, &muscle, &mut is);
    let initial = top.get("initial").map(|i| initial(i, &mut is)).unwrap_or(Some(Initial::default()));
    let solver = top.get("solver").map(|s| solver(s, &mut is)).unwrap_or(Some(SolverOptions::default()));
    let output = top.get("output").map(|o| output(o, &mut is)).unwrap_or(Some(OutputOptions::default()));
    top.finish(&mut is);

    let mut warnings = Vec::new();
    if let (Some(m), Some(p)) = (&muscle, &protocol) {
        cross_checks(m, p, &mut is, &mut warnings);
    }
    if let (Some(d), Some(o)) = (duration, &output) {
        // Checked on the product first: `grid_count` casts it to an integer, and a product
        // beyond u64 (duration 1e300) must be an issue, not an overflow.
        let x = d * o.rate;
        if x >= MAX_SAMPLES as f64 || grid_count(d, o.rate) > MAX_SAMPLES {
            is.push(
                "output.rate",
                o.rate,
                format!(
                    "duration · rate = {} s · {} /s gives {x:.4e} samples; at most {MAX_SAMPLES} are allowed",
                    Num(d),
                    Num(o.rate)
                ),
            );
        }
    }
    if let (Some(i), Some(p)) = (&initial, &protocol) {
        if let Some(l_se) = i.l_se {
            let l_m = p.initial_length();
            if l_se >= l_m {
                is.push(
                    "initial.l_se",
                    l_se,
                    format!("must be < the initial muscle length {} m (l_AE = l_M - l_SE must stay > 0)", Num(l_m)),
                );
            }
        }
    }
    if !is.0.is_empty() {
        return Err(is.0);
    }
    Ok(Checked {
        name: name.unwrap(),
        description,
        duration: duration.unwrap(),
        muscle: muscle.unwrap(),
        drive: drive.unwrap(),
        protocol: protocol.unwrap(),
        initial: initial.unwrap(),
        solver: solver.unwrap(),
        output: output.unwrap(),
        warnings,
    })
}

fn muscle(v: &Value, is: &mut Issues) -> Option<Muscle> {
    let mut o = Obj::new(v, "muscle", is)?;
    let f_ae_max = o.num("f_ae_max", Rule::Positive, is);
    let d_pde_max = o.num("d_pde_max", Rule::Positive, is);
    let closure = match o.get("closure") {
        None => Some(Closure::Equilibrium),
        Some(c) => closure(c, is),
    };
    let r_rule = match closure {
        Some(Closure::Gearing { .. }) => Rule::UnitHalfOpen,
        _ => Rule::UnitOpen,
    };
    let r_pde = match o.require("r_pde", is) {
        Some(r) => {
            let path = "muscle.r_pde";
            let x = number(r, path, Rule::Any, is);
            match x {
                Some(x) if matches!(r_rule, Rule::UnitOpen) && !(x > 0.0 && x < 1.0) => {
                    is.push(path, show(r), "must be in (0, 1) for the equilibrium closure (R_PDE = 0 with a slack SE divides by zero in Eq. C.1)");
                    None
                }
                Some(x) if !(0.0..1.0).contains(&x) => {
                    is.push(path, show(r), "must be in [0, 1) for the gearing closure");
                    None
                }
                x => x,
            }
        }
        None => None,
    };
    let force_length = match o.get("force_length") {
        None => Some(ForceLengthLaw::Plateau),
        Some(f) => force_length(f, is),
    };
    let serial = o.require("serial", is).and_then(|s| serial(s, is));
    let serial_damping = match o.get("serial_damping") {
        None => Some(None),
        Some(s) => serial_damping(s, f_ae_max, is).map(Some),
    };
    let c_h0 = o.opt_num("c_h0", Rule::NonNegative, is);
    let parallel = match o.get("parallel") {
        None => Some(None),
        Some(p) => parallel(p, f_ae_max, force_length.as_ref(), is).map(Some),
    };
    let eccentric = match o.get("eccentric") {
        None => Some(None),
        Some(e) => eccentric(e, d_pde_max, is).map(Some),
    };
    o.finish(is);
    if let Some(Some(_)) = &eccentric {
        let other = match (&closure, &serial_damping) {
            (Some(Closure::Gearing { .. }), _) => Some("the gearing closure (Eq. 9 sets both sides of its curve)"),
            (_, Some(Some(_))) => Some("muscle.serial_damping (its force balance is solved with Eq. 4 on both sides)"),
            _ => None,
        };
        if let Some(other) = other {
            is.push(
                "muscle.eccentric",
                "{...}",
                format!("is for the equilibrium closure without serial damping, not with {other}"),
            );
            return None;
        }
    }
    if let (Some(Some(_)), Some(Some(_))) = (&parallel, &serial_damping) {
        is.push(
            "muscle.parallel",
            "{...}",
            "is not available together with muscle.serial_damping (the damped SE's force balance is solved without a PEE; see docs/model.md)",
        );
        return None;
    }
    if let (Some(Closure::Gearing { .. }), Some(Some(_))) = (&closure, &serial_damping) {
        is.push(
            "muscle.serial_damping",
            "{...}",
            "is for the equilibrium closure only (the gearing closure has no SE dynamics to damp)",
        );
        return None;
    }
    let (f_ae_max, d_pde_max, r_pde) = (f_ae_max?, d_pde_max?, r_pde?);
    Some(Muscle {
        f_ae_max,
        pde: ParallelDamper { d_max: d_pde_max, r: r_pde, f_max: f_ae_max },
        force_length: force_length?,
        serial: serial?,
        closure: closure?,
        serial_damping: serial_damping?,
        c_h0: c_h0.ok()?,
        parallel: parallel?,
        eccentric: eccentric?,
    })
}

/// Allowed values of `muscle.closure.type`.
const CLOSURE_TYPES: &[&str] = &["equilibrium", "gearing"];
/// Allowed values of `muscle.force_length.law`.
const FORCE_LENGTH_LAWS: &[&str] = &["plateau", "linear", "bell", "table"];
/// Allowed values of `muscle.serial.law`.
const SERIAL_LAWS: &[&str] = &["linear", "toe_linear", "table"];
/// Allowed values of `activation.type` and `excitation.type`.
const SIGNAL_TYPES: &[&str] = &["steps", "ramps"];
/// Allowed values of `activation_dynamics.type`.
const DYNAMICS_TYPES: &[&str] = &["first_order", "hatze"];
/// Allowed values of `protocol.type`.
const PROTOCOL_TYPES: &[&str] = &["isometric", "isovelocity", "length_steps", "length_table", "isotonic", "inertial"];

fn closure(v: &Value, is: &mut Issues) -> Option<Closure> {
    let mut o = Obj::new(v, "muscle.closure", is)?;
    let kind = o.tag("type", CLOSURE_TYPES, is);
    let out = match kind? {
        "equilibrium" => Some(Closure::Equilibrium),
        "gearing" => o.num("kappa", Rule::UnitHalfOpen, is).map(|kappa| Closure::Gearing { kappa }),
        other => o.unknown_tag("type", other, CLOSURE_TYPES, is),
    };
    o.finish(is);
    out
}

fn force_length(v: &Value, is: &mut Issues) -> Option<ForceLengthLaw> {
    let mut o = Obj::new(v, "muscle.force_length", is)?;
    let law = o.tag("law", FORCE_LENGTH_LAWS, is);
    // A closure, so that a missing value (`?`) still lets `finish` report unknown fields.
    let out = (|| match law {
        Some("plateau") => Some(ForceLengthLaw::Plateau),
        Some("linear") => {
            let slope = o.num("slope", Rule::Any, is);
            let l_ref = o.num("l_ref", Rule::Positive, is);
            Some(ForceLengthLaw::Linear(LinearForceLength { slope: slope?, l_ref: l_ref? }))
        }
        Some("bell") => {
            let l_opt = o.num("l_opt", Rule::Positive, is);
            let asc = o.require("ascending", is).and_then(|l| limb(l, &o.path_of("ascending"), is));
            let des = o.require("descending", is).and_then(|l| limb(l, &o.path_of("descending"), is));
            Some(ForceLengthLaw::Bell(Bell { l_opt: l_opt?, ascending: asc?, descending: des? }))
        }
        Some("table") => {
            let interp = interpolation(&mut o, is);
            let pts = table_points(&mut o, is);
            let mut ok = pts.is_some() && interp.is_some();
            if let Some(pts) = &pts {
                for (i, p) in pts.iter().enumerate() {
                    if p.1 < 0.0 {
                        is.push(&format!("muscle.force_length.points.{i}.1"), p.1, "must be >= 0");
                        ok = false;
                    }
                    if p.0 <= 0.0 {
                        is.push(&format!("muscle.force_length.points.{i}.0"), p.0, "must be > 0");
                        ok = false;
                    }
                }
            }
            if ok {
                let pts = pts.unwrap();
                Some(ForceLengthLaw::Table(Table::new(
                    pts.iter().map(|p| p.0).collect(),
                    pts.iter().map(|p| p.1).collect(),
                    interp.unwrap(),
                )))
            } else {
                None
            }
        }
        Some(other) => o.unknown_tag("law", other, FORCE_LENGTH_LAWS, is),
        None => None,
    })();
    o.finish(is);
    out
}

fn limb(v: &Value, path: &str, is: &mut Issues) -> Option<BellLimb> {
    let mut o = Obj::new(v, path, is)?;
    let width = o.num("width", Rule::Positive, is);
    let exponent = o.num("exponent", Rule::Positive, is);
    o.finish(is);
    Some(BellLimb { width: width?, exponent: exponent? })
}

fn serial(v: &Value, is: &mut Issues) -> Option<SerialLaw> {
    let mut o = Obj::new(v, "muscle.serial", is)?;
    let law = o.tag("law", SERIAL_LAWS, is);
    // A closure, so that a missing value (`?`) still lets `finish` report unknown fields.
    let out = (|| match law {
        Some("linear") => {
            let slack_length = o.num("slack_length", Rule::Positive, is);
            let stiffness = o.num("stiffness", Rule::Positive, is);
            Some(SerialLaw::Linear(LinearSerial { slack_length: slack_length?, stiffness: stiffness? }))
        }
        Some("toe_linear") => {
            let slack_length = o.num("slack_length", Rule::Positive, is);
            let du_nll = o.num("du_nll", Rule::Positive, is);
            let du_l = o.num("du_l", Rule::Positive, is);
            let df0 = o.num("df0", Rule::Positive, is);
            Some(SerialLaw::ToeLinear(ToeLinear {
                slack_length: slack_length?,
                du_nll: du_nll?,
                du_l: du_l?,
                df0: df0?,
            }))
        }
        Some("table") => spring_table(&mut o, is, "the SE law must be invertible").map(SerialLaw::Table),
        Some(other) => o.unknown_tag("law", other, SERIAL_LAWS, is),
        None => None,
    })();
    o.finish(is);
    out
}

fn serial_damping(v: &Value, f_ae_max: Option<f64>, is: &mut Issues) -> Option<SerialDamper> {
    let mut o = Obj::new(v, "muscle.serial_damping", is)?;
    let d_max = o.num("d_se_max", Rule::Positive, is);
    let r = o.num("r_se", Rule::UnitLeftOpen, is);
    o.finish(is);
    Some(SerialDamper { d_max: d_max?, r: r?, f_max: f_ae_max? })
}

/// A time signal: a plain number, or `{type: steps|ramps, points}`.
fn signal(v: &Value, path: &str, duration: Option<f64>, is: &mut Issues) -> Option<Signal> {
    if v.is_number() {
        return number(v, path, Rule::UnitClosed, is).map(Signal::Constant);
    }
    if !v.is_object() {
        is.push(
            path,
            show(v),
            "must be a number in [0, 1] or an object {\"type\": \"steps\" | \"ramps\", \"points\": [[t, value], ...]}",
        );
        return None;
    }
    let mut o = Obj::new(v, path, is)?;
    let kind = o.tag("type", SIGNAL_TYPES, is);
    let pts_path = o.path_of("points");
    let pts = o.require("points", is).and_then(|p| pairs(p, &pts_path, is));
    o.finish(is);
    let pts = pts?;
    let mut ok = true;
    for (i, (t, q)) in pts.iter().enumerate() {
        if !(0.0..=1.0).contains(q) {
            is.push(&format!("{pts_path}.{i}.1"), q, "must be in [0, 1]");
            ok = false;
        }
        if *t < 0.0 {
            is.push(&format!("{pts_path}.{i}.0"), t, "must be >= 0");
            ok = false;
        }
        if let Some(d) = duration {
            if *t > d {
                is.push(&format!("{pts_path}.{i}.0"), t, format!("must be <= duration ({} s)", Num(d)));
                ok = false;
            }
        }
        if i > 0 && *t <= pts[i - 1].0 {
            is.push(
                &format!("{pts_path}.{i}.0"),
                t,
                format!("times must increase strictly (previous {})", Num(pts[i - 1].0)),
            );
            ok = false;
        }
    }
    if !ok {
        return None;
    }
    match kind? {
        "steps" => Some(Signal::Steps(pts)),
        "ramps" => Some(Signal::Ramps(pts)),
        other => {
            is.push(
                &format!("{path}.type"),
                format!("{other:?}"),
                format!("must be one of {}", SIGNAL_TYPES.join(", ")),
            );
            None
        }
    }
}

fn drive(top: &mut Obj, duration: Option<f64>, muscle: &Option<Muscle>, is: &mut Issues) -> Option<Drive> {
    let activation = top.get("activation");
    let excitation = top.get("excitation");
    let dynamics = top.get("activation_dynamics");
    match (activation, excitation) {
        (Some(a), None) => {
            if let Some(d) = dynamics {
                is.push(
                    "activation_dynamics",
                    show(d),
                    "needs `excitation` as its input (with `activation` the activation is prescribed)",
                );
                return None;
            }
            signal(a, "activation", duration, is).map(Drive::Prescribed)
        }
        (None, Some(e)) => {
            let excitation = signal(e, "excitation", duration, is);
            let Some(d) = dynamics else {
                is.push("activation_dynamics", "<missing>", "is required with `excitation`");
                return None;
            };
            let (dynamics, initial) = activation_dynamics(d, muscle, is)?;
            Some(Drive::Excited { excitation: excitation?, dynamics, initial })
        }
        (Some(_), Some(_)) => {
            is.push(
                "activation",
                "{...}",
                "give either `activation` (prescribed q) or `excitation` with `activation_dynamics`, not both",
            );
            None
        }
        (None, None) => {
            is.push("activation", "<missing>", "is required (or `excitation` with `activation_dynamics`)");
            None
        }
    }
}

fn activation_dynamics(
    v: &Value,
    muscle: &Option<Muscle>,
    is: &mut Issues,
) -> Option<(ActivationDynamics, Option<f64>)> {
    let mut o = Obj::new(v, "activation_dynamics", is)?;
    let kind = o.tag("type", DYNAMICS_TYPES, is);
    let initial = o.opt_num("initial", Rule::UnitClosed, is);
    // A closure, so that a missing value (`?`) still lets `finish` report unknown fields.
    let out = (|| match kind {
        Some("first_order") => {
            let tau_act = o.num("tau_act", Rule::Positive, is);
            let tau_deact = o.num("tau_deact", Rule::Positive, is);
            let q_min = o.opt_num("q_min", Rule::UnitHalfOpen, is);
            Some(ActivationDynamics::FirstOrder {
                tau_act: tau_act?,
                tau_deact: tau_deact?,
                q_min: q_min.ok()?.unwrap_or(0.0),
            })
        }
        Some("hatze") => {
            let bell_l_opt = match muscle.as_ref().map(|m| &m.force_length) {
                Some(ForceLengthLaw::Bell(b)) => Some(b.l_opt),
                _ => None,
            };
            let d = Hatze::haeufle(f64::NAN);
            let m = o.opt_num("m", Rule::Positive, is);
            let c = o.opt_num("c", Rule::Positive, is);
            let eta = o.opt_num("eta", Rule::Positive, is);
            let k = o.opt_num("k", Rule::GreaterThanOne, is);
            let q0 = o.opt_num("q0", Rule::UnitHalfOpen, is);
            let nu = o.opt_num("nu", Rule::Positive, is);
            let l_opt = match o.opt_num("l_opt", Rule::Positive, is) {
                Ok(Some(l)) => Some(l),
                Ok(None) => {
                    if bell_l_opt.is_none() {
                        is.push(
                            "activation_dynamics.l_opt",
                            "<missing>",
                            "is required unless muscle.force_length is a bell curve (whose l_opt is then used)",
                        );
                    }
                    bell_l_opt
                }
                Err(()) => None,
            };
            if initial.is_ok_and(|i| i.is_some()) {
                is.push(
                    "activation_dynamics.initial",
                    "...",
                    "is for first_order only (the Hatze state is the calcium level, which starts at its steady state)",
                );
                return None;
            }
            Some(ActivationDynamics::Hatze(Hatze {
                m: m.ok()?.unwrap_or(d.m),
                c: c.ok()?.unwrap_or(d.c),
                eta: eta.ok()?.unwrap_or(d.eta),
                k: k.ok()?.unwrap_or(d.k),
                q0: q0.ok()?.unwrap_or(d.q0),
                nu: nu.ok()?.unwrap_or(d.nu),
                l_opt: l_opt?,
            }))
        }
        Some(other) => o.unknown_tag("type", other, DYNAMICS_TYPES, is),
        None => None,
    })();
    o.finish(is);
    Some((out?, initial.ok()?))
}

fn time_in_run(o: &mut Obj, key: &'static str, duration: Option<f64>, is: &mut Issues) -> Option<f64> {
    let t = o.num(key, Rule::NonNegative, is)?;
    if let Some(d) = duration {
        if t > d {
            is.push(&o.path_of(key), t, format!("must be <= duration ({} s)", Num(d)));
            return None;
        }
    }
    Some(t)
}

fn protocol(v: &Value, duration: Option<f64>, is: &mut Issues) -> Option<Protocol> {
    let mut o = Obj::new(v, "protocol", is)?;
    let kind = o.tag("type", PROTOCOL_TYPES, is);
    // A closure, so that a missing value (`?`) still lets `finish` report unknown fields.
    let out = (|| match kind {
        Some("isometric") => o.num("length", Rule::Positive, is).map(|length| Protocol::Isometric { length }),
        Some("isovelocity") => {
            let length = o.num("length", Rule::Positive, is);
            let start = time_in_run(&mut o, "start", duration, is);
            let velocity = o.num("velocity", Rule::Any, is);
            let stop = match o.get("stop") {
                None => Some(None),
                Some(_) => time_in_run(&mut o, "stop", duration, is).map(Some),
            };
            let (length, start, velocity, stop) = (length?, start?, velocity?, stop?);
            if let Some(s) = stop {
                if s <= start {
                    is.push("protocol.stop", s, format!("must be > start ({} s)", Num(start)));
                    return None;
                }
            }
            let end = stop.or(duration).unwrap_or(start);
            let l_end = length + velocity * (end - start);
            if l_end <= 0.0 {
                is.push(
                    "protocol.velocity",
                    velocity,
                    format!("drives the muscle length to {:.4} m by t = {} s; it must stay > 0", Num(l_end), Num(end)),
                );
                return None;
            }
            Some(Protocol::Isovelocity { length, start, velocity, stop })
        }
        Some("length_steps") => {
            let length = o.num("length", Rule::Positive, is);
            let steps = o.require("steps", is).and_then(|s| pairs(s, "protocol.steps", is));
            let (length, steps) = (length?, steps?);
            let mut l = length;
            for (i, (t, delta)) in steps.iter().enumerate() {
                let p = format!("protocol.steps.{i}.0");
                if *t < 0.0 {
                    is.push(&p, t, "must be >= 0");
                    return None;
                }
                if duration.is_some_and(|d| *t > d) {
                    is.push(&p, t, format!("must be <= duration ({} s)", Num(duration.unwrap())));
                    return None;
                }
                if i > 0 && *t <= steps[i - 1].0 {
                    is.push(&p, t, format!("times must increase strictly (previous {})", Num(steps[i - 1].0)));
                    return None;
                }
                l += delta;
                if l <= 0.0 {
                    is.push(
                        &format!("protocol.steps.{i}.1"),
                        delta,
                        format!("takes the muscle length to {} m; it must stay > 0", Num(l)),
                    );
                    return None;
                }
            }
            Some(Protocol::LengthSteps { length, steps })
        }
        Some("length_table") => {
            let pts = o.require("points", is).and_then(|p| pairs(p, "protocol.points", is))?;
            if pts[0].0 != 0.0 {
                is.push("protocol.points.0.0", pts[0].0, "must be 0 (the table starts the run)");
                return None;
            }
            for (i, (t, l)) in pts.iter().enumerate() {
                if *l <= 0.0 {
                    is.push(&format!("protocol.points.{i}.1"), l, "must be > 0");
                    return None;
                }
                if duration.is_some_and(|d| *t > d) {
                    is.push(
                        &format!("protocol.points.{i}.0"),
                        t,
                        format!("must be <= duration ({} s)", Num(duration.unwrap())),
                    );
                    return None;
                }
                if i > 0 && *t <= pts[i - 1].0 {
                    is.push(
                        &format!("protocol.points.{i}.0"),
                        t,
                        format!("times must increase strictly (previous {})", Num(pts[i - 1].0)),
                    );
                    return None;
                }
            }
            Some(Protocol::LengthTable { points: pts })
        }
        Some("isotonic") => {
            let length = o.num("length", Rule::Positive, is);
            let release = time_in_run(&mut o, "release", duration, is);
            let force = o.num("force", Rule::NonNegative, is);
            Some(Protocol::Isotonic { length: length?, release: release?, force: force? })
        }
        Some("inertial") => {
            let length = o.num("length", Rule::Positive, is);
            let release = time_in_run(&mut o, "release", duration, is);
            let mass = o.num("mass", Rule::Positive, is);
            let gravity = o.opt_num("gravity", Rule::NonNegative, is);
            Some(Protocol::Inertial {
                length: length?,
                release: release?,
                mass: mass?,
                gravity: gravity.ok()?.unwrap_or(9.81),
            })
        }
        Some(other) => o.unknown_tag("type", other, PROTOCOL_TYPES, is),
        None => None,
    })();
    o.finish(is);
    out
}

/// The checks between the typed muscle and protocol; run again after a code edit of the
/// muscle ([`super::Scenario::with_muscle`]).
pub(super) fn typed_cross_checks(m: &Muscle, p: &Protocol) -> Result<Vec<String>, Vec<Issue>> {
    let (mut is, mut warnings) = (Issues::default(), Vec::new());
    cross_checks(m, p, &mut is, &mut warnings);
    if is.0.is_empty() {
        Ok(warnings)
    } else {
        Err(is.0)
    }
}

fn cross_checks(m: &Muscle, p: &Protocol, is: &mut Issues, warnings: &mut Vec<String>) {
    if matches!(p, Protocol::LengthSteps { .. }) {
        if let Closure::Gearing { .. } = m.closure {
            is.push(
                "protocol.type",
                "\"length_steps\"",
                "is not allowed with the gearing closure (it has no internal dynamics to absorb an instantaneous step)",
            );
        }
        if m.serial_damping.is_some() {
            is.push(
                "protocol.type",
                "\"length_steps\"",
                "is not allowed with serial damping (a step in zero time across a damper needs an infinite force)",
            );
        }
    }
    let slack = crate::laws::SerialElastic::slack_length(&m.serial);
    let l0 = p.initial_length();
    if l0 <= slack {
        let path = if matches!(p, Protocol::LengthTable { .. }) { "protocol.points.0.1" } else { "protocol.length" };
        is.push(path, l0, format!("must exceed the SE slack length {slack} m (the AE needs a positive length)"));
    }
    // Lengthening faster than B (Eq. 14): Eq. (9) has no finite force.
    let hill =
        HillParams { f_ae_max: m.f_ae_max, d_pde_max: m.pde.d_max, r_pde: m.pde.r, kappa: m.closure.hill_kappa() };
    let b = hill.b();
    let fastest = match p {
        Protocol::Isovelocity { velocity, .. } => Some((*velocity, "protocol.velocity".to_string())),
        Protocol::LengthTable { points } => points
            .windows(2)
            .enumerate()
            .map(|(i, w)| ((w[1].1 - w[0].1) / (w[1].0 - w[0].0), format!("protocol.points.{}", i + 1)))
            .max_by(|a, b| a.0.total_cmp(&b.0)),
        _ => None,
    };
    if let Some((v, path)) = fastest {
        if v >= b {
            match m.closure {
                Closure::Gearing { .. } => is.push(
                    &path,
                    v,
                    format!("lengthens at {} m/s, at or beyond B = {:.6} m/s (Eq. 14), where Eq. (9) has no finite force", Num(v), Num(b)),
                ),
                // With the eccentric branch the force stays finite at every speed.
                Closure::Equilibrium if m.eccentric.is_some() => {}
                Closure::Equilibrium => warnings.push(format!(
                    "{path} = {v}: lengthening at or beyond B = {b:.6} m/s (Eq. 14); the equilibrium closure has no steady state there and its force grows without bound"
                )),
            }
        }
    }
    if let Closure::Gearing { .. } = m.closure {
        gearing_shortening(m, p, &hill, is);
    }
    let _ = join;
}

/// Under gearing, Eq. (9) at a shortening speed beyond `l_M,max` (Eq. 15) gives
/// `F_M < 0`, a pushing muscle. `l_M,max` grows with `F_M,0`, so a prescribed constant
/// velocity beyond `l_M,max` at the largest isometric force the law allows (`q = 1`,
/// largest `f_L` over the lengths the protocol reaches) pushes during the whole ramp:
/// refused here. Slower ramps can still push when `q` or `f_L` falls; the driver stops
/// those (`l_M,max` then depends on the state).
fn gearing_shortening(m: &Muscle, p: &Protocol, hill: &HillParams, is: &mut Issues) {
    let ramps: Vec<(f64, String)> = match p {
        Protocol::Isovelocity { velocity, .. } => vec![(*velocity, "protocol.velocity".to_string())],
        Protocol::LengthTable { points } => points
            .windows(2)
            .enumerate()
            .map(|(i, w)| ((w[1].1 - w[0].1) / (w[1].0 - w[0].0), format!("protocol.points.{}", i + 1)))
            .collect(),
        _ => Vec::new(),
    };
    let Some((v, path)) = ramps.into_iter().min_by(|a, b| a.0.total_cmp(&b.0)) else { return };
    let Some(f_l_max) = largest_f_l(&m.force_length, p) else { return };
    let f_m0 = m.f_ae_max * f_l_max;
    if v >= 0.0 || f_m0 <= 0.0 {
        return;
    }
    let v_max = hill.v_max(f_m0);
    if -v > v_max {
        is.push(
            &path,
            v,
            format!(
                "shortens at {} m/s, faster than l_M,max = {v_max:.6} m/s (Eq. 15) of the gearing closure even at \
                 full activation (F_M,0 = {f_m0} N); there Eq. (9) gives F_M < 0, a pushing muscle",
                -v
            ),
        );
    }
}

/// The largest `f_L` the law can give over the AE lengths the protocol allows (AE no
/// longer than the longest muscle length); `None` for a custom law.
fn largest_f_l(law: &ForceLengthLaw, p: &Protocol) -> Option<f64> {
    let longest = match p {
        Protocol::Isovelocity { length, start, velocity, stop } => {
            let end = stop.map_or(*length, |s| length + velocity * (s - start));
            length.max(end)
        }
        Protocol::LengthTable { points } => points.iter().map(|q| q.1).fold(0.0, f64::max),
        _ => p.initial_length(),
    };
    match law {
        ForceLengthLaw::Plateau | ForceLengthLaw::Bell(_) => Some(1.0),
        ForceLengthLaw::Linear(l) => Some(l.value(0.0).max(l.value(longest))),
        // Linear and Fritsch-Carlson cubic interpolation do not overshoot the points.
        ForceLengthLaw::Table(t) => Some(t.ys().iter().copied().fold(0.0, f64::max)),
        ForceLengthLaw::Custom(_) => None,
    }
}

fn initial(v: &Value, is: &mut Issues) -> Option<Initial> {
    let mut o = Obj::new(v, "initial", is)?;
    let l_se = o.opt_num("l_se", Rule::Positive, is);
    o.finish(is);
    Some(Initial { l_se: l_se.ok()? })
}

fn solver(v: &Value, is: &mut Issues) -> Option<SolverOptions> {
    let mut o = Obj::new(v, "solver", is)?;
    let d = SolverOptions::default();
    let method = match o.get("method") {
        None => Some(d.method),
        Some(Value::String(s)) => match Method::from_name(s) {
            Some(m) => Some(m),
            None => {
                let names: Vec<_> = Method::ALL.iter().map(|m| m.name()).collect();
                is.push("solver.method", format!("{s:?}"), format!("must be one of {}", names.join(", ")));
                None
            }
        },
        Some(other) => {
            is.push("solver.method", show(other), "must be a string");
            None
        }
    };
    let rtol = o.opt_num("rtol", Rule::UnitOpen, is);
    let atol = o.opt_num("atol", Rule::Positive, is);
    let max_steps = match o.get("max_steps") {
        None => Some(d.max_steps),
        // Whole numbers written as floats (`1e6`) count: budgets are usually typed so.
        Some(v) => match v.as_u64().or_else(|| {
            v.as_f64().filter(|x| x.fract() == 0.0 && *x >= 1.0 && *x <= 9.007_199_254_740_992e15).map(|x| x as u64)
        }) {
            Some(n) if n > 0 => Some(n),
            _ => {
                is.push("solver.max_steps", show(v), "must be a positive whole number");
                None
            }
        },
    };
    let max_wall_time = o.opt_num("max_wall_time", Rule::Positive, is);
    o.finish(is);
    if let Ok(Some(r)) = rtol {
        if r < 1e-14 {
            is.push("solver.rtol", r, "must be >= 1e-14 (below that the step size underflows in double precision)");
            return None;
        }
    }
    Some(SolverOptions {
        method: method?,
        rtol: rtol.ok()?.unwrap_or(d.rtol),
        atol: atol.ok()?.unwrap_or(d.atol),
        max_steps: max_steps?,
        max_wall_time: max_wall_time.ok()?,
    })
}

fn output(v: &Value, is: &mut Issues) -> Option<OutputOptions> {
    let mut o = Obj::new(v, "output", is)?;
    let rate = o.opt_num("rate", Rule::Positive, is);
    o.finish(is);
    Some(OutputOptions { rate: rate.ok()?.unwrap_or(OutputOptions::default().rate) })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn base() -> Value {
        json!({
            "name": "t",
            "duration": 0.1,
            "muscle": {"f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.2,
                       "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0}},
            "activation": 1.0,
            "protocol": {"type": "isometric", "length": 0.06}
        })
    }

    fn issues_of(v: &Value) -> Vec<super::super::Issue> {
        scenario(v).err().unwrap_or_default()
    }

    /// Sets `v[path] = value` for a dotted path, creating objects on the way.
    fn set(v: &mut Value, path: &str, value: Value) {
        let mut cur = v;
        let keys: Vec<&str> = path.split('.').collect();
        for k in &keys[..keys.len() - 1] {
            cur = cur.as_object_mut().unwrap().entry(k.to_string()).or_insert_with(|| json!({}));
        }
        cur[keys[keys.len() - 1]] = value;
    }

    /// Every tagged object, the scenario it sits in, and its allowed values.
    fn places() -> Vec<(&'static str, Value, &'static [&'static str])> {
        let mut excited = base();
        excited.as_object_mut().unwrap().remove("activation");
        excited["excitation"] = json!(1.0);
        vec![
            ("muscle.closure.type", base(), CLOSURE_TYPES),
            ("muscle.force_length.law", base(), FORCE_LENGTH_LAWS),
            ("muscle.serial.law", base(), SERIAL_LAWS),
            ("activation.type", base(), SIGNAL_TYPES),
            ("activation_dynamics.type", excited, DYNAMICS_TYPES),
            ("protocol.type", base(), PROTOCOL_TYPES),
        ]
    }

    #[test]
    fn the_base_scenario_is_valid() {
        assert!(issues_of(&base()).is_empty(), "{:?}", issues_of(&base()));
    }

    #[test]
    fn an_unknown_tag_is_refused_naming_field_value_and_allowed_values() {
        for (path, mut v, allowed) in places() {
            if path == "activation.type" {
                v["activation"] = json!({"points": [[0.0, 1.0]]});
            }
            set(&mut v, path, json!("bogus"));
            let is = issues_of(&v);
            let hit = is.iter().find(|i| i.path == path).unwrap_or_else(|| panic!("{path}: no issue in {is:?}"));
            assert_eq!(hit.value, "\"bogus\"", "{path}");
            assert!(hit.rule.starts_with(&format!("must be one of {}", allowed.join(", "))), "{path}: {}", hit.rule);
        }
    }

    /// Each allowed tag has its own parser: none falls through to the "unknown tag" issue
    /// (a tag added to a list without its arm would).
    #[test]
    fn every_allowed_tag_has_its_own_arm() {
        for (path, v, allowed) in places() {
            for tag in allowed {
                let mut v = v.clone();
                if path == "activation.type" {
                    v["activation"] = json!({"points": [[0.0, 1.0]]});
                }
                set(&mut v, path, json!(tag));
                let is = issues_of(&v);
                assert!(
                    !is.iter().any(|i| i.path == path && i.rule.starts_with("must be one of")),
                    "{path} = {tag:?} was not parsed by its own arm: {is:?}"
                );
            }
        }
    }

    #[test]
    fn a_tag_without_an_arm_is_an_issue_not_a_silent_parse() {
        let v = json!({"type": "new_kind"});
        let mut is = Issues::default();
        let mut o = Obj::new(&v, "protocol", &mut is).unwrap();
        let out: Option<Protocol> = o.unknown_tag("type", "new_kind", PROTOCOL_TYPES, &mut is);
        o.finish(&mut is);
        assert!(out.is_none());
        assert_eq!(is.0.len(), 1, "{:?}", is.0);
        assert_eq!((is.0[0].path.as_str(), is.0[0].value.as_str()), ("protocol.type", "\"new_kind\""));
        assert!(is.0[0].rule.contains("isometric, isovelocity"), "{}", is.0[0].rule);
    }
}
