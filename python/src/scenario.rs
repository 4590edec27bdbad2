//! `sedof.Scenario`: a checked scenario, as the command line loads it.
//!
//! `Scenario.load(path)` reads a file, or a shipped scenario by name when no such file
//! exists (as `sedof run quick-release` does); `Scenario(dict)` checks a dict in the
//! scenario format (`sedof schema`); `set(path, value)` is `--set PATH=VALUE` without a
//! text round trip and returns a new checked scenario. The scenario file's text is kept
//! for the MCAP attachment, so `Run.write_mcap` writes what `sedof run` writes.

use crate::errors;
use crate::json;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sedof_core::scenario::{read, shipped, Scenario};
use std::path::Path;
use std::sync::Arc;

/// A checked scenario with the text it was read from.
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
        let value = read::parse_json(&text).map_err(|e| errors::from_json(py, &origin, &e))?;
        let checked = Scenario::from_value(&value).map_err(|e| errors::from_scenario(py, &origin, &e))?;
        Ok(Self { checked: Arc::new(checked), text: text.into(), file_name: file_name.into(), origin: origin.into() })
    }

    /// A copy with a new checked scenario (same text and names).
    pub fn with_checked(&self, checked: Scenario) -> Self {
        Self { checked: Arc::new(checked), ..self.clone() }
    }

    /// The field at `path` set to a Python value, checked again.
    pub fn edited(&self, py: Python<'_>, path: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text = json::dumps(value, None)?;
        let v: serde_json::Value = read::parse_json(&text).map_err(|e| PyTypeError::new_err(format!("{path}: {e}")))?;
        let checked = self.checked.with(path, v).map_err(|e| errors::from_scenario(py, &self.origin, &e))?;
        Ok(self.with_checked(checked))
    }
}

#[pymethods]
impl PyScenario {
    /// Checks a dict in the scenario format (`sedof schema` prints it).
    #[new]
    fn new(py: Python<'_>, data: &Bound<'_, PyAny>) -> PyResult<Self> {
        if !data.is_instance_of::<PyDict>() {
            return Err(PyTypeError::new_err(format!(
                "Scenario(data): data must be a dict in the scenario format, not {}; use Scenario.load(path) for a file",
                data.get_type().name()?
            )));
        }
        let text = json::dumps(data, Some(2))?;
        Self::from_text(py, text, "scenario.json".into(), "<dict>".into())
    }

    /// Reads a scenario file, or the shipped scenario a name stands for when no such file
    /// exists (`"quick-release"`, `"guenther2007/quickrelease-200"`).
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

    /// A new checked scenario with the field at the dotted `path` set to `value`
    /// (`--set PATH=VALUE`; a float arrives bit for bit).
    fn set(&self, py: Python<'_>, path: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        self.edited(py, path, value)
    }

    /// The resolved scenario (defaults filled in) as a dict; `Scenario(s.to_dict())` is
    /// the same scenario.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json::to_py(py, self.checked.resolved())
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        self.checked.name()
    }

    /// Its duration in s.
    #[getter]
    fn duration(&self) -> f64 {
        self.checked.duration()
    }

    /// The checker's warnings (what `sedof run` prints as `warning: ...`).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.checked.warnings().to_vec()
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

/// The names of the scenarios compiled into sedof (`sedof scenarios`).
#[pyfunction]
pub fn scenarios() -> Vec<String> {
    shipped::ALL.iter().map(|s| s.name().to_string()).collect()
}
