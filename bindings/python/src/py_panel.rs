//! `Panel`, `Plan`, `Snapshot` and the `Diagnostic` of a `SpecError`.

use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use crate::SnapshotError;
use crate::convert::{IntoPy, dumps, q, to_json, to_py, type_name};
use crate::core;

/// One located finding in a panel spec.
#[pyclass(frozen, eq, module = "panelshield")]
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// File name or `<builtin:NAME>`.
    #[pyo3(get)]
    pub file: String,
    /// 1-based line.
    #[pyo3(get)]
    pub line: usize,
    /// 1-based column.
    #[pyo3(get)]
    pub column: usize,
    /// What is wrong.
    #[pyo3(get)]
    pub message: String,
}

#[pymethods]
impl Diagnostic {
    fn __repr__(&self) -> String {
        format!(
            "Diagnostic(file={}, line={}, column={}, message={})",
            q(&self.file),
            self.line,
            self.column,
            q(&self.message)
        )
    }

    fn __str__(&self) -> String {
        format!(
            "{}:{}:{}: {}",
            self.file, self.line, self.column, self.message
        )
    }
}

/// A validated panel spec: device model, LTL rules, automaton, snapshots.
#[pyclass(frozen, module = "panelshield")]
#[derive(Clone)]
pub struct Panel {
    pub inner: Arc<panelshield_ir::Panel>,
}

impl Panel {
    pub fn new(p: panelshield_ir::Panel) -> Panel {
        Panel { inner: Arc::new(p) }
    }
}

#[pymethods]
impl Panel {
    /// A built-in panel: "vfd", "pms" or "hcu".
    #[staticmethod]
    fn builtin(py: Python<'_>, name: &str) -> PyResult<Panel> {
        core::panel_builtin(name).py(py).map(Panel::new)
    }

    /// The names of the built-in panels.
    #[staticmethod]
    fn builtin_names() -> Vec<&'static str> {
        core::builtin_names()
    }

    /// Load a panel spec from a TOML file.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Panel> {
        let p = path.to_string_lossy().into_owned();
        core::panel_from_file(&p).py(py).map(Panel::new)
    }

    /// Load a panel spec from TOML text; `file` names it in diagnostics.
    #[staticmethod]
    #[pyo3(signature = (text, file = "<string>"))]
    fn from_toml(py: Python<'_>, text: &str, file: &str) -> PyResult<Panel> {
        core::panel_from_toml(file, text).py(py).map(Panel::new)
    }

    /// The panel's name.
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// The panel's title.
    #[getter]
    fn title(&self) -> &str {
        &self.inner.title
    }

    /// FNV-1a hash of the spec text (identifies the rule base in audit
    /// records).
    #[getter]
    fn source_hash(&self) -> String {
        self.inner.source_hash()
    }

    /// The panel's own plan schema (JSON Schema): its controls, positions,
    /// actions, conditions, units and ranges as enums, consts and bounds,
    /// so that a schema-constrained decoder writes only steps the panel
    /// gives semantics to. `Plan.json_schema()` is the generic format.
    fn plan_schema<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.model.plan_schema())
    }

    /// The declared snapshots: name → snapshot dict.
    #[getter]
    fn snapshots<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, s) in &self.inner.snapshots {
            d.set_item(n, to_py(py, &core::snapshot_to_value(s))?)?;
        }
        Ok(d)
    }

    /// The controls: id, kind, label, positions, unit, shows, description.
    #[getter]
    fn controls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(
            py,
            &serde_json::Value::Array(core::controls_json(&self.inner)),
        )
    }

    /// The LTL rules: id, formula, clauses, explain.
    #[getter]
    fn rules<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &serde_json::Value::Array(core::rules_json(&self.inner)))
    }

    /// The manual clauses: id, document, section, text.
    #[getter]
    fn clauses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(
            py,
            &serde_json::Value::Array(core::clauses_json(&self.inner)),
        )
    }

    /// The task templates: id, phrases, goal, description.
    #[getter]
    fn tasks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &serde_json::Value::Array(core::tasks_json(&self.inner)))
    }

    /// A declared snapshot by name.
    fn snapshot(&self, py: Python<'_>, name: &str) -> PyResult<Snapshot> {
        core::named_snapshot(&self.inner, name)
            .py(py)
            .map(|inner| Snapshot { inner })
    }

    fn __repr__(&self) -> String {
        let snaps: Vec<&str> = self
            .inner
            .snapshots
            .iter()
            .map(|(n, _)| n.as_str())
            .collect();
        format!(
            "Panel(name={}, title={}, rules={}, controls={}, snapshots=[{}])",
            q(self.inner.name()),
            q(&self.inner.title),
            self.inner.rules.len(),
            self.inner.model.controls().len(),
            snaps.iter().map(|s| q(s)).collect::<Vec<_>>().join(", ")
        )
    }
}

/// A plan: a list of steps (dicts of the plan JSON schema).
#[pyclass(frozen, eq, module = "panelshield")]
#[derive(Clone, PartialEq)]
pub struct Plan {
    pub inner: panelshield_ir::Plan,
}

/// A plan from anything the API accepts: a `Plan`, a list of step dicts,
/// a dict `{"steps": [...]}` or JSON text.
pub fn plan_arg(obj: &Bound<'_, PyAny>) -> PyResult<panelshield_ir::Plan> {
    let py = obj.py();
    if let Ok(p) = obj.cast::<Plan>() {
        return Ok(p.get().inner.clone());
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return core::plan_from_json(&s.to_cow()?).py(py);
    }
    let v = to_json(obj).map_err(|e| plan_error(py, format!("plan: {e}")))?;
    let v = match v {
        serde_json::Value::Array(_) => serde_json::json!({ "steps": v }),
        serde_json::Value::Object(_) => v,
        _ => {
            return Err(plan_error(
                py,
                format!(
                    "plan: expected a Plan, a list of step dicts, a dict with \"steps\" or JSON text, found {}",
                    type_name(obj)
                ),
            ));
        }
    };
    core::plan_from_value(v).py(py)
}

fn plan_error(py: Python<'_>, msg: String) -> PyErr {
    crate::convert::py_err(py, core::Error::PlanParse(msg, 0, 0))
}

#[pymethods]
impl Plan {
    /// A plan of the given steps (dicts such as
    /// `{"primitive": "selector", "control": "direction_selector", "position": "OFF"}`).
    #[new]
    #[pyo3(signature = (steps, rationale = None))]
    fn py_new(steps: &Bound<'_, PyAny>, rationale: Option<String>) -> PyResult<Plan> {
        let py = steps.py();
        if steps.cast::<PyList>().is_err() && steps.cast::<pyo3::types::PyTuple>().is_err() {
            return Err(plan_error(
                py,
                format!(
                    "plan: steps must be a list of step dicts, found {}",
                    type_name(steps)
                ),
            ));
        }
        let v = to_json(steps).map_err(|e| plan_error(py, format!("plan: steps: {e}")))?;
        let mut inner = core::plan_from_value(serde_json::json!({ "steps": v })).py(py)?;
        inner.rationale = rationale;
        Ok(Plan { inner })
    }

    /// Parse a plan from JSON text (`{"steps": [...]}`).
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<Plan> {
        core::plan_from_json(text)
            .py(py)
            .map(|inner| Plan { inner })
    }

    /// The JSON Schema of the plan format (for structured LLM output).
    #[staticmethod]
    fn json_schema<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &core::plan_schema())
    }

    /// The steps as dicts.
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &core::to_value(&self.inner.steps))
    }

    /// The planner's free-text rationale, if any.
    #[getter]
    fn rationale(&self) -> Option<String> {
        self.inner.rationale.clone()
    }

    /// The plan as a dict (`{"steps": [...], "rationale"?: str}`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &core::plan_to_value(&self.inner))
    }

    /// The plan as JSON text.
    #[pyo3(signature = (indent = None))]
    fn to_json(&self, indent: Option<usize>) -> String {
        dumps(&core::plan_to_value(&self.inner), indent)
    }

    /// The plan with an edit of Ω applied (`omega["edit"]["edit"]`).
    fn apply_edit(&self, edit: &Bound<'_, PyAny>) -> PyResult<Plan> {
        let py = edit.py();
        let v =
            to_json(edit).map_err(|e| crate::PanelShieldError::new_err(format!("edit: {e}")))?;
        core::apply_edit(&self.inner, v)
            .py(py)
            .map(|inner| Plan { inner })
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __str__(&self) -> String {
        self.inner
            .steps
            .iter()
            .enumerate()
            .map(|(i, s)| format!("{:>3}  {s}", i + 1))
            .collect::<Vec<_>>()
            .join("\n")
    }

    fn __repr__(&self) -> String {
        let shown: Vec<String> = self
            .inner
            .steps
            .iter()
            .take(3)
            .map(|s| s.to_string())
            .collect();
        let more = if self.inner.len() > 3 { ", …" } else { "" };
        format!(
            "Plan({} steps: [{}{more}])",
            self.inner.len(),
            shown.join(", ")
        )
    }
}

/// A device snapshot: what perception read off the panel.
#[pyclass(frozen, eq, module = "panelshield")]
#[derive(Clone, PartialEq)]
pub struct Snapshot {
    pub inner: panelshield_ir::Snapshot,
}

/// A snapshot from a name of the panel (a string is always a name; use
/// `Snapshot.from_json` for JSON text), a dict or a `Snapshot`. Returns
/// the name when given one.
pub fn snapshot_arg(
    panel: &panelshield_ir::Panel,
    obj: &Bound<'_, PyAny>,
) -> PyResult<(Option<String>, panelshield_ir::Snapshot)> {
    let py = obj.py();
    if let Ok(s) = obj.cast::<Snapshot>() {
        return Ok((None, s.get().inner.clone()));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        let name = &*s.to_cow()?;
        return core::named_snapshot(panel, name)
            .py(py)
            .map(|s| (Some(name.to_string()), s));
    }
    if obj.cast::<PyDict>().is_ok() {
        let v = to_json(obj).map_err(|e| SnapshotError::new_err(format!("snapshot: {e}")))?;
        return core::snapshot_from_value(v).py(py).map(|s| (None, s));
    }
    Err(crate::convert::py_err(
        py,
        core::Error::Snapshot(vec![format!(
            "snapshot: expected a snapshot name, a dict or a Snapshot, found {}",
            type_name(obj)
        )]),
    ))
}

#[pymethods]
impl Snapshot {
    /// A snapshot from a dict with `readings`, `bits`, `states`, `words`
    /// (and optionally `panel`).
    #[new]
    fn py_new(data: &Bound<'_, PyAny>) -> PyResult<Snapshot> {
        let py = data.py();
        if data.cast::<PyDict>().is_err() {
            return Err(crate::convert::py_err(
                py,
                core::Error::Snapshot(vec![format!(
                    "snapshot: expected a dict, found {}",
                    type_name(data)
                )]),
            ));
        }
        let v = to_json(data).map_err(|e| SnapshotError::new_err(format!("snapshot: {e}")))?;
        core::snapshot_from_value(v)
            .py(py)
            .map(|inner| Snapshot { inner })
    }

    /// Parse a snapshot from JSON text.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<Snapshot> {
        core::snapshot_from_json(text)
            .py(py)
            .map(|inner| Snapshot { inner })
    }

    /// The snapshot as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &core::snapshot_to_value(&self.inner))
    }

    /// The snapshot as JSON text.
    #[pyo3(signature = (indent = None))]
    fn to_json(&self, indent: Option<usize>) -> String {
        dumps(&core::snapshot_to_value(&self.inner), indent)
    }

    fn __repr__(&self) -> String {
        format!("Snapshot({})", core::snapshot_to_value(&self.inner))
    }
}
