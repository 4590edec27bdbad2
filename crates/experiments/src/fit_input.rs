//! The input of a fit, checked before any fitting: the records, the scenario of each
//! (one file for all, or a folder with `<kind>-<label>.json` per record), the parameter
//! paths with their start values and bounds, and the solver settings. One checker for
//! every front end (`sedof fit`, `sedof.fit` in Python), with typed errors that name the
//! field, the value and the rule.

use crate::align::Alignment;
use crate::data::{DataError, Dataset};
use crate::fit::{value_at, with_params, Case, Param};
use crate::sim::with_lift_off;
use sedof_core::problem::Problem;
use sedof_core::scenario::{read, set, shipped, Scenario};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// What a fit was asked to do, as the command line or Python gave it.
#[derive(Debug, Clone, Default)]
pub struct Request {
    /// Scenario file for every record, or a folder of `<kind>-<label>.json` (also a
    /// shipped folder such as `scenarios/guenther2007`).
    pub scenario: PathBuf,
    /// Record files.
    pub data: Vec<PathBuf>,
    /// Dotted scenario paths of the fitted parameters.
    pub params: Vec<String>,
    /// Bounds as `PATH=LO:HI`.
    pub bounds: Vec<String>,
    /// Scenario overrides as `PATH=VALUE`, applied before fitting.
    pub sets: Vec<String>,
    /// Release at lift-off, recomputed for every parameter set.
    pub lift_off: bool,
    /// Most Levenberg-Marquardt iterations.
    pub max_iterations: usize,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
}

/// A checked request: the records with their scenarios, and the parameters.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// One case per record, in the order given.
    pub cases: Vec<Case>,
    /// The parameters with start values and bounds.
    pub params: Vec<Param>,
    /// The scenario file of each case (for messages).
    pub paths: Vec<PathBuf>,
}

/// Why a fit's input was refused. Each variant names what is at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum InputError {
    /// A record could not be read.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A scenario could not be found, read, edited or checked, or does not fit its record.
    #[error("{message}")]
    Scenario {
        /// The full message (file, field and rule).
        message: String,
    },
    /// A setting (`max_iterations`, `threads`) out of range.
    #[error("--{} {value}: {rule}", name.replace('_', "-"))]
    Setting {
        /// The setting's name.
        name: &'static str,
        /// Its value.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
    /// A parameter path that is no number of the scenario, or a start outside its bounds.
    #[error("--param {path}: {rule}")]
    Param {
        /// The path as given.
        path: String,
        /// The rule it breaks.
        rule: String,
    },
    /// No records or no parameters given.
    #[error("{0}")]
    Missing(String),
    /// A malformed `PATH=LO:HI`, or one naming no fitted parameter.
    #[error("--bounds {given}: {rule}")]
    Bounds {
        /// The argument as given.
        given: String,
        /// The rule it breaks.
        rule: String,
    },
}

impl InputError {
    /// The `(field, value, rule)` at fault, where one field is: `params`, `bounds`, a
    /// setting's name.
    pub fn problem(&self) -> Option<(String, String, String)> {
        match self {
            InputError::Setting { name, value, rule } => Some((name.to_string(), value.clone(), rule.clone())),
            InputError::Param { path, rule } => Some(("params".into(), path.clone(), rule.clone())),
            InputError::Bounds { given, rule } => Some(("bounds".into(), given.clone(), rule.clone())),
            InputError::Data(_) | InputError::Scenario { .. } | InputError::Missing(_) => None,
        }
    }
}

fn scenario_error(message: String) -> InputError {
    InputError::Scenario { message }
}

/// The scenario file for a record: the file itself, or `<dir>/<kind>-<label>.json`.
pub fn scenario_for(arg: &Path, data: &Dataset) -> Result<PathBuf, InputError> {
    // A shipped folder (`scenarios/guenther2007` from outside the repository): the
    // scenario path is looked up among the compiled-in copies when it is read.
    let shipped = (!arg.exists()).then(|| arg.to_str().and_then(shipped::folder)).flatten();
    if !arg.is_dir() && shipped.is_none() {
        return Ok(arg.to_path_buf());
    }
    let label = data.label_text().ok_or_else(|| {
        scenario_error(format!(
            "{}: the file name ends in no number, so no <kind>-<label>.json can be looked up in {}; give a scenario file instead",
            data.file_name(),
            arg.display()
        ))
    })?;
    let p = arg.join(format!("{}-{label}.json", data.kind.name()));
    if let Some(dir) = shipped {
        let name = format!("{dir}/{}-{label}", data.kind.name());
        if shipped::find(name.trim_start_matches('/')).is_some() {
            return Ok(p);
        }
    }
    if !p.is_file() {
        return Err(scenario_error(format!("{}: no scenario {} for this record", data.file_name(), p.display())));
    }
    Ok(p)
}

/// Parses `PATH=LO:HI`.
pub fn parse_bounds(s: &str) -> Result<(String, f64, f64), InputError> {
    let bad = |why: &str| InputError::Bounds {
        given: s.to_string(),
        rule: format!("{why} (expected PATH=LO:HI, e.g. muscle.r_pde=0.001:0.5)"),
    };
    let (path, range) = s.split_once('=').ok_or_else(|| bad("no '='"))?;
    let (lo, hi) = range.split_once(':').ok_or_else(|| bad("no ':' between LO and HI"))?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad("LO is not a number"))?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad("HI is not a number"))?;
    if !lo.is_finite() || !hi.is_finite() || lo >= hi {
        return Err(bad("need finite LO < HI"));
    }
    Ok((path.trim().to_string(), lo, hi))
}

/// The path nearest to a misspelt parameter path: the first part missing from its
/// object is replaced by the nearest key there (as the scenario checker suggests), the
/// rest is kept.
pub fn param_hint(scenario: &Value, path: &str) -> Option<String> {
    let parts: Vec<&str> = path.split('.').collect();
    let mut node = scenario;
    for (i, part) in parts.iter().enumerate() {
        let next = match node {
            Value::Object(m) => m.get(*part),
            Value::Array(a) => part.parse::<usize>().ok().and_then(|k| a.get(k)),
            _ => return None,
        };
        match (next, node) {
            (Some(n), _) => node = n,
            (None, Value::Object(m)) => {
                let keys: Vec<&str> = m.keys().map(String::as_str).collect();
                let near = read::closest(part, &keys)?;
                let mut fixed: Vec<&str> = parts.clone();
                fixed[i] = near;
                let fixed = fixed.join(".");
                return value_at(scenario, &fixed).is_some().then_some(fixed);
            }
            _ => return None,
        }
    }
    None
}

impl Request {
    /// Checks every input (settings, records, scenarios, parameters, bounds) before any
    /// fitting. `read` gives a scenario file's text, or why it cannot (front ends differ
    /// in how they find shipped scenarios and report that they used one).
    pub fn prepare(&self, read: &dyn Fn(&Path) -> Result<String, String>) -> Result<Prepared, InputError> {
        if self.max_iterations == 0 {
            return Err(InputError::Setting { name: "max_iterations", value: "0".into(), rule: "must be >= 1".into() });
        }
        if self.threads == Some(0) {
            return Err(InputError::Setting { name: "threads", value: "0".into(), rule: "must be >= 1".into() });
        }
        let mut cases = Vec::new();
        let mut paths = Vec::new();
        for d in &self.data {
            let data = Dataset::load(d)?;
            let sp = scenario_for(&self.scenario, &data)?;
            let value = self.read_value(&sp, read)?;
            paths.push(sp);
            cases.push(Case { scenario: value, data, lift_off: self.lift_off });
        }
        if cases.is_empty() {
            return Err(InputError::Missing("no records given: at least one data file is needed".into()));
        }
        let params = self.params_of(&cases, &paths)?;
        check_start(&cases, &paths, &params)?;
        Ok(Prepared { cases, params, paths })
    }

    /// A scenario file as JSON with the overrides applied.
    fn read_value(&self, path: &Path, read: &dyn Fn(&Path) -> Result<String, String>) -> Result<Value, InputError> {
        let text = read(path).map_err(scenario_error)?;
        let mut value = read::parse_json(&text).map_err(|e| scenario_error(format!("{}: {e}", path.display())))?;
        for s in &self.sets {
            set::apply(&mut value, s).map_err(|e| scenario_error(e.to_string()))?;
        }
        Ok(value)
    }

    /// The parameters, their start values (from the first record's scenario) and bounds.
    fn params_of(&self, cases: &[Case], paths: &[PathBuf]) -> Result<Vec<Param>, InputError> {
        if self.params.is_empty() {
            return Err(InputError::Missing("no parameters given: name at least one with --param PATH".into()));
        }
        let bounds: Vec<(String, f64, f64)> = self.bounds.iter().map(|b| parse_bounds(b)).collect::<Result<_, _>>()?;
        if let Some((p, ..)) = bounds.iter().find(|(p, ..)| !self.params.contains(p)) {
            return Err(InputError::Bounds {
                given: format!("{p}=..."),
                rule: format!("{p} is not among the --param paths"),
            });
        }
        let mut params = Vec::new();
        for path in &self.params {
            let start = value_at(&cases[0].scenario, path).ok_or_else(|| InputError::Param {
                path: path.clone(),
                rule: format!(
                    "{} has no number at this path{}; the path must name a numeric field present in the scenario (e.g. muscle.d_pde_max)",
                    paths[0].display(),
                    param_hint(&cases[0].scenario, path).map(|p| format!(" (did you mean {p:?}?)")).unwrap_or_default()
                ),
            })?;
            let (lower, upper) = bounds
                .iter()
                .find(|(p, ..)| p == path)
                .map(|(_, l, h)| (*l, *h))
                .unwrap_or_else(|| Param::default_bounds(path, start));
            if !(lower..=upper).contains(&start) {
                return Err(InputError::Param {
                    path: path.clone(),
                    rule: format!("start value {start} lies outside its bounds [{lower}, {upper}]"),
                });
            }
            if params.iter().any(|q: &Param| &q.path == path) {
                return Err(InputError::Param { path: path.clone(), rule: "given twice".into() });
            }
            params.push(Param { path: path.clone(), start, lower, upper });
        }
        Ok(params)
    }
}

/// Every scenario must be valid at the start values and fit its record: bad input is
/// reported before any fitting, not as a failed fit later.
fn check_start(cases: &[Case], paths: &[PathBuf], params: &[Param]) -> Result<(), InputError> {
    let x0: Vec<f64> = params.iter().map(|p| p.start).collect();
    for (c, sp) in cases.iter().zip(paths) {
        let at = |e: &dyn std::fmt::Display| scenario_error(format!("{}: {e}", sp.display()));
        let v = with_params(&c.scenario, params, &x0).map_err(|e| at(&e))?;
        let s = Scenario::from_value(&v).map_err(|e| at(&e))?;
        Alignment::new(&s, c.data.kind)
            .map_err(|e| scenario_error(format!("{} with {}: {e}", sp.display(), c.data.file_name())))?;
        Problem::new(&s).map_err(|e| at(&e))?;
        if c.lift_off {
            with_lift_off(&v, &Default::default())
                .map_err(|e| scenario_error(format!("{}: --lift-off: {e}", sp.display())))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_parsed_or_refused_with_the_rule() {
        assert_eq!(parse_bounds("muscle.r_pde=0.001:0.5").unwrap(), ("muscle.r_pde".into(), 0.001, 0.5));
        let e = parse_bounds("muscle.r_pde=0.5:0.1").unwrap_err();
        assert_eq!(
            e.to_string(),
            "--bounds muscle.r_pde=0.5:0.1: need finite LO < HI (expected PATH=LO:HI, e.g. muscle.r_pde=0.001:0.5)"
        );
        assert_eq!(e.problem().unwrap().0, "bounds");
        assert!(parse_bounds("x=1").unwrap_err().to_string().contains("no ':'"));
        assert!(parse_bounds("x").unwrap_err().to_string().contains("no '='"));
    }

    #[test]
    fn settings_and_paths_are_refused_before_any_record_is_read() {
        let r = Request { max_iterations: 0, ..Request::default() };
        let e = r.prepare(&|_| Err("unused".into())).unwrap_err();
        assert_eq!(e.to_string(), "--max-iterations 0: must be >= 1");
        assert_eq!(e.problem(), Some(("max_iterations".into(), "0".into(), "must be >= 1".into())));
        let v = serde_json::json!({"muscle": {"d_pde_max": 1000.0}});
        assert_eq!(param_hint(&v, "muscle.d_pde_mx").as_deref(), Some("muscle.d_pde_max"));
    }
}
