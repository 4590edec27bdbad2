//! `sedof.Scenario`: a checked scenario, as the command line loads it.
//!
//! `Scenario.load(path)` reads a file, or a shipped scenario by name when no such file
//! exists (as `sedof run quick-release` does); `Scenario(dict)` checks a dict in the
//! scenario format (`sedof schema`); `set(path, value)` is `--set PATH=VALUE` without a
//! text round trip and returns a new checked scenario. The scenario file's text is kept
//! for the MCAP attachment, so `Run.write_mcap` writes what `sedof run` writes.
//!
//! A scenario is a value: two are equal when their resolved forms (every default filled
//! in) are, it hashes by that form, and it pickles as that form with its text and names
//! (`_scenario_from_state` checks it again on the way in).

use crate::errors;
use crate::json;
use pyo3::basic::CompareOp;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use sedof_core::scenario::{read, shipped, Scenario};
use std::path::Path;
use std::sync::Arc;

/// What a Scenario pickles as: its resolved form's JSON, its text, attachment name and
/// origin.
type State = (String, String, String, String);

/// A checked scenario, in the format ``sedof schema`` prints (docs/scenarios.md).
///
/// Parameters
/// ----------
/// data : dict
///     A scenario as a dict (numpy scalars and arrays are accepted where numbers and
///     lists are). ``Scenario.load`` reads a file or a shipped scenario instead.
///
/// Raises
/// ------
/// ScenarioError
///     Every problem the checker finds, each with its path, value and rule (NaN and
///     infinities included).
/// TypeError
///     ``data`` is not a dict.
///
/// Notes
/// -----
/// A Scenario never changes: ``set`` returns a new one. Two scenarios are equal when
/// their resolved forms (``to_dict()``) are; a Scenario hashes, pickles and copies.
///
/// Examples
/// --------
/// >>> sc = sedof.Scenario.load("quick-release")
/// >>> sc.set("protocol.mass", 0.4).to_dict()["protocol"]["mass"]
/// 0.4
/// >>> sedof.Scenario(sc.to_dict()) == sc
/// True
#[pyclass(name = "Scenario", module = "sedof", frozen)]
#[derive(Clone)]
pub struct PyScenario {
    /// The checked scenario (shared: a copy of a `Scenario` costs a reference count).
    pub checked: Arc<Scenario>,
    /// The scenario file's text (the MCAP attachment).
    pub text: Arc<str>,
    /// The attachment's name (`quick-release.json`).
    pub file_name: Arc<str>,
    /// Where it came from, for messages (the path, or `<dict>`).
    pub origin: Arc<str>,
}

impl PyScenario {
    /// Parses and checks `text`.
    fn from_text(py: Python<'_>, text: String, file_name: String, origin: String) -> PyResult<Self> {
        let value = read::parse_json(&text).map_err(|e| match &e.token {
            // A NaN or infinity that came from a Python float: the field, not a line
            // of a text the user never wrote.
            Some(t) if origin.starts_with("<dict") => errors::field(py, &origin, &e.path, t, &e.rule),
            _ => errors::from_json(py, &origin, &e),
        })?;
        let checked = Scenario::from_value(&value).map_err(|e| errors::from_scenario(py, &origin, &e))?;
        Ok(Self { checked: Arc::new(checked), text: text.into(), file_name: file_name.into(), origin: origin.into() })
    }

    /// A copy with a new checked scenario (same text and names).
    pub fn with_checked(&self, checked: Scenario) -> Self {
        Self { checked: Arc::new(checked), ..self.clone() }
    }

    /// The field at `path` set to a Python value, checked again.
    pub fn edited(&self, py: Python<'_>, path: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text = json::dumps(value, None).map_err(|e| PyTypeError::new_err(format!("{path}: {}", e.value(py))))?;
        let v: serde_json::Value = read::parse_json(&text).map_err(|e| {
            // The value's own path inside it, when it is a dict or list holding a NaN.
            let at = if e.path == "<scenario>" { path.to_string() } else { format!("{path}.{}", e.path) };
            errors::field(py, &self.origin, &at, e.token.as_deref().unwrap_or(&text), &e.rule)
        })?;
        let checked = self.checked.with(path, v).map_err(|e| errors::from_scenario(py, &self.origin, &e))?;
        Ok(self.with_checked(checked))
    }
}

#[pymethods]
impl PyScenario {
    #[new]
    fn new(py: Python<'_>, data: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::from_dict(py, data)
    }

    /// Reads a scenario file, or the shipped scenario a name stands for.
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike
    ///     A scenario file, or, when no such file exists, the name of a shipped scenario
    ///     (``"quick-release"``, ``"scenarios/quick-release.json"``,
    ///     ``"guenther2007/quickrelease-200"``; ``sedof.scenarios()`` lists them).
    ///
    /// Returns
    /// -------
    /// Scenario
    ///
    /// Raises
    /// ------
    /// FileNotFoundError
    ///     No such file, and no shipped scenario of that name.
    /// ScenarioError
    ///     The file is not JSON or breaks a rule of the format.
    ///
    /// Examples
    /// --------
    /// >>> sedof.Scenario.load("quick-release").duration
    /// 0.35
    #[staticmethod]
    fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let shown = path.display().to_string();
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => match path.to_str().and_then(shipped::find) {
                Some(s) => s.text.to_string(),
                None => {
                    return Err(PyFileNotFoundError::new_err(format!(
                        "cannot read scenario {shown}: {e} (nor is it a shipped scenario: sedof.scenarios() lists them)"
                    )))
                }
            },
            Err(e) => return Err(PyOSError::new_err(format!("cannot read scenario {shown}: {e}"))),
        };
        Self::from_text(py, text, attachment_name(&path), shown)
    }

    /// A new scenario with one field set, checked again (``--set PATH=VALUE``).
    ///
    /// Parameters
    /// ----------
    /// path : str
    ///     The field's dotted path (``"protocol.velocity"``, ``"muscle.serial.stiffness"``).
    /// value : object
    ///     Its new value: a number (a float arrives bit for bit), str, bool, list or
    ///     dict; ``None`` removes the field so that its default applies.
    ///
    /// Returns
    /// -------
    /// Scenario
    ///     The new scenario; this one is unchanged.
    ///
    /// Raises
    /// ------
    /// ScenarioError
    ///     The value breaks a rule (NaN and infinities included), or no such field.
    /// TypeError
    ///     ``path`` is not a str, or ``value`` is no JSON value.
    ///
    /// Examples
    /// --------
    /// >>> sc = sedof.Scenario.load("isovelocity-ramp").set("protocol.velocity", -0.05)
    /// >>> sc.to_dict()["protocol"]["velocity"]
    /// -0.05
    fn set(&self, py: Python<'_>, path: &Bound<'_, PyAny>, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path = crate::args::string("path", path, "a dotted path such as \"muscle.f_ae_max\"")?;
        self.edited(py, &path, value)
    }

    /// The resolved scenario, every default filled in, as a dict.
    ///
    /// Returns
    /// -------
    /// dict
    ///     As the MCAP ``scenario`` metadata holds it; ``Scenario(s.to_dict()) == s``.
    ///
    /// Examples
    /// --------
    /// >>> sedof.Scenario.load("quick-release").to_dict()["name"]
    /// 'quick-release'
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json::to_py(py, self.checked.resolved())
    }

    /// The scenario's name (``name`` in the file).
    #[getter]
    fn name(&self) -> &str {
        self.checked.name()
    }

    /// Its duration in s (``duration``).
    #[getter]
    fn duration(&self) -> f64 {
        self.checked.duration()
    }

    /// The checker's warnings (what ``sedof run`` prints as ``warning: ...``).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.checked.warnings().to_vec()
    }

    fn __richcmp__(&self, other: &Bound<'_, PyAny>, op: CompareOp) -> PyResult<Py<PyAny>> {
        let py = other.py();
        let Ok(other) = other.cast::<PyScenario>() else { return Ok(py.NotImplemented()) };
        let same = self.checked.resolved() == other.get().checked.resolved();
        match op {
            CompareOp::Eq => Ok(same.into_pyobject(py)?.to_owned().into_any().unbind()),
            CompareOp::Ne => Ok((!same).into_pyobject(py)?.to_owned().into_any().unbind()),
            _ => Ok(py.NotImplemented()),
        }
    }

    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.checked.resolved().to_string().hash(&mut h);
        h.finish()
    }

    fn __copy__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __deepcopy__<'py>(slf: PyRef<'py, Self>, _memo: &Bound<'py, PyAny>) -> PyRef<'py, Self> {
        slf
    }

    /// Pickled as its resolved form (checked again when unpickled), its text and names.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, State)> {
        let rebuild = py.import("sedof._sedof")?.getattr("_scenario_from_state")?;
        let state = (
            self.checked.resolved().to_string(),
            self.text.to_string(),
            self.file_name.to_string(),
            self.origin.to_string(),
        );
        Ok((rebuild, state))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, duration={} s, protocol={})",
            self.checked.name(),
            self.checked.duration(),
            self.checked.protocol().kind()
        )
    }
}

impl PyScenario {
    /// `Scenario(dict)`: checks a dict in the scenario format.
    pub fn from_dict(py: Python<'_>, data: &Bound<'_, PyAny>) -> PyResult<Self> {
        if !data.is_instance_of::<PyDict>() {
            return Err(PyTypeError::new_err(format!(
                "Scenario(data): data must be a dict in the scenario format, not {}; use Scenario.load(path) for a file",
                data.get_type().name()?
            )));
        }
        // Named in messages by its `name` where it has one: `<dict "mine">`.
        let origin = match data.get_item("name").ok().filter(|n| n.is_instance_of::<PyString>()) {
            Some(n) => format!("<dict {:?}>", n.to_string()),
            None => "<dict>".to_string(),
        };
        let text = json::dumps(data, Some(2))?;
        Self::from_text(py, text, "scenario.json".into(), origin)
    }
}

/// A Scenario from the state its `__reduce__` gave.
#[pyfunction]
pub fn _scenario_from_state(
    py: Python<'_>,
    resolved: &str,
    text: &str,
    file_name: &str,
    origin: &str,
) -> PyResult<PyScenario> {
    let value = read::parse_json(resolved)
        .map_err(|e| PyValueError::new_err(format!("Scenario state: {e} (not a pickled sedof.Scenario)")))?;
    let checked = Scenario::from_value(&value).map_err(|e| errors::from_scenario(py, origin, &e))?;
    Ok(PyScenario { checked: Arc::new(checked), text: text.into(), file_name: file_name.into(), origin: origin.into() })
}

/// The attachment's name as `sedof run` gives it: the argument's file name, with
/// `.json` added when missing.
fn attachment_name(path: &Path) -> String {
    let name = path.file_name().map_or_else(|| "scenario.json".to_string(), |n| n.to_string_lossy().into_owned());
    if name.ends_with(".json") {
        name
    } else {
        format!("{name}.json")
    }
}

/// The names of the scenarios compiled into sedof (``sedof scenarios``).
///
/// Returns
/// -------
/// list of str
///     Each works anywhere a scenario goes: ``sedof.run("quick-release")``.
///
/// Examples
/// --------
/// >>> "quick-release" in sedof.scenarios()
/// True
#[pyfunction]
pub fn scenarios() -> Vec<String> {
    shipped::ALL.iter().map(|s| s.name().to_string()).collect()
}
