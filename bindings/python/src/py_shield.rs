//! `Shield`, `Report`, `Violation`.

use std::sync::Arc;

use panelshield_ltl::Tri;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use crate::convert::{IntoPy, dumps, q, to_py};
use crate::core;
use crate::py_panel::{Panel, plan_arg, snapshot_arg};

/// The compiled rule base of a panel: every LTL rule, the safety
/// automaton, and the reach stage for an arm when the panel has a
/// `[layout]`.
#[pyclass(frozen, module = "panelshield")]
pub struct Shield {
    pool: Arc<core::ShieldPool>,
    panel: Panel,
}

#[pymethods]
impl Shield {
    /// Compile the shield. `reach` is the arm of the reach stage ("ur3" or
    /// "ur3e"; it runs only when the panel has a `[layout]`), or None to
    /// check the rule base alone.
    #[new]
    #[pyo3(signature = (panel, reach = Some("ur3".to_string())))]
    fn py_new(py: Python<'_>, panel: &Panel, reach: Option<String>) -> PyResult<Shield> {
        let model = reach.as_deref().map(core::parse_model).transpose().py(py)?;
        let p = (*panel.inner).clone();
        let pool = py.detach(|| core::ShieldPool::new(p, model)).py(py)?;
        Ok(Shield {
            pool: Arc::new(pool),
            panel: panel.clone(),
        })
    }

    /// Verify a plan from a snapshot. `plan`: a Plan, a list of step dicts,
    /// a dict with "steps", or JSON text; `snapshot`: a snapshot name of the
    /// panel, a dict or a Snapshot. The GIL is released while verifying.
    fn verify(&self, plan: &Bound<'_, PyAny>, snapshot: &Bound<'_, PyAny>) -> PyResult<Report> {
        let py = plan.py();
        let plan = plan_arg(plan)?;
        let (state, snap) = snapshot_arg(self.pool.panel(), snapshot)?;
        let pool = Arc::clone(&self.pool);
        let v = py.detach(move || pool.verify(&plan, &snap));
        let doc = v.py(py)?.with_state(state, None);
        Ok(Report {
            json: core::to_value(&doc),
            doc,
        })
    }

    /// The labeled run the LTL rules are checked on: one dict per state
    /// (the initial state, then one per step), every atom of the rule base
    /// → True, False or None (unknown). Feed it to `ltl.check` with
    /// `allow_extra_atoms=True`.
    fn trace<'py>(
        &self,
        plan: &Bound<'py, PyAny>,
        snapshot: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyList>> {
        let py = plan.py();
        let plan = plan_arg(plan)?;
        let (_, snap) = snapshot_arg(self.pool.panel(), snapshot)?;
        let (names, rows) = core::labeled_run(self.pool.panel(), &plan, &snap).py(py)?;
        let keys: Vec<Bound<'py, PyString>> = names.iter().map(|n| PyString::new(py, n)).collect();
        let out = PyList::empty(py);
        for row in rows {
            let d = PyDict::new(py);
            for (k, t) in keys.iter().zip(row) {
                match t {
                    Tri::True => d.set_item(k, true)?,
                    Tri::False => d.set_item(k, false)?,
                    Tri::Unknown => d.set_item(k, py.None())?,
                }
            }
            out.append(d)?;
        }
        Ok(out)
    }

    /// The panel.
    #[getter]
    fn panel(&self) -> Panel {
        self.panel.clone()
    }

    /// Whether the reach stage runs (an arm was given and the panel has a
    /// `[layout]`).
    #[getter]
    fn checks_reach(&self) -> bool {
        self.pool.checks_reach()
    }

    /// Whether the panel has a safety automaton.
    #[getter]
    fn checks_fsm(&self) -> bool {
        self.pool.checks_fsm()
    }

    /// Number of LTL rules compiled.
    #[getter]
    fn num_rules(&self) -> usize {
        self.pool.num_rules()
    }

    fn __repr__(&self) -> String {
        format!(
            "Shield(panel={}, rules={}, fsm={}, reach={})",
            q(self.pool.panel().name()),
            self.pool.num_rules(),
            if self.pool.checks_fsm() {
                "True"
            } else {
                "False"
            },
            match self.pool.reach() {
                Some(m) => q(m.name()),
                None => "None".into(),
            }
        )
    }
}

/// One violation found by a checker.
#[pyclass(frozen, module = "panelshield")]
#[derive(Clone)]
pub struct Violation {
    v: panelshield_repair::shield::Violation,
}

impl Violation {
    fn json(&self) -> serde_json::Value {
        core::to_value(&self.v)
    }
}

#[pymethods]
impl Violation {
    /// The earliest violating index: state i, produced by step i (1-based);
    /// 0 is the initial state.
    #[getter]
    fn index(&self) -> usize {
        self.v.idx
    }

    /// "ltl", "fsm", "init" or "reach".
    #[getter]
    fn tag(&self) -> &'static str {
        self.v.tag.as_str()
    }

    /// The rule id (LTL rule, automaton entry, INIT-AMBIGUOUS, reach).
    #[getter]
    fn rule(&self) -> &str {
        &self.v.rule
    }

    /// The cause: {"kind", "sentence", "fields"}.
    #[getter]
    fn cause<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &core::to_value(&self.v.cause))
    }

    /// The manual clauses behind the rule: [{"id", "source", "text"}].
    #[getter]
    fn clauses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &core::to_value(&self.v.support))
    }

    /// For LTL rules: the responsible subformula.
    #[getter]
    fn subformula(&self) -> Option<String> {
        self.v.subformula.clone()
    }

    /// For LTL rules: its (start, end) byte span in the rule's formula.
    #[getter]
    fn subformula_span<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyTuple>>> {
        self.v
            .subformula_span
            .as_ref()
            .map(|s| PyTuple::new(py, [s.start, s.end]))
            .transpose()
    }

    /// The violation as a dict (the CLI's JSON form).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.json())
    }

    fn __repr__(&self) -> String {
        format!(
            "Violation(index={}, tag={}, rule={}, cause={})",
            self.v.idx,
            q(self.v.tag.as_str()),
            q(&self.v.rule),
            q(&self.v.cause.sentence)
        )
    }
}

/// The result of verifying one plan, with Ω for its earliest violation:
/// the document `panelshield verify --format json` prints (one type,
/// `VerifyDocument`, for both), and its JSON value.
#[pyclass(frozen, module = "panelshield")]
pub struct Report {
    doc: panelshield_repair::VerifyDocument,
    json: serde_json::Value,
}

#[pymethods]
impl Report {
    /// True only when every check passes with nothing ambiguous.
    #[getter]
    fn safe(&self) -> bool {
        self.doc.safe
    }

    /// Steps in the plan.
    #[getter]
    fn steps(&self) -> usize {
        self.doc.steps
    }

    /// Every violation, ordered by index.
    #[getter]
    fn violations(&self) -> Vec<Violation> {
        self.doc
            .violations
            .iter()
            .map(|v| Violation { v: v.clone() })
            .collect()
    }

    /// The earliest violation (what repair starts from), or None.
    #[getter]
    fn earliest(&self) -> Option<Violation> {
        self.doc.earliest().map(|v| Violation { v: v.clone() })
    }

    /// Ω = {tag, idx, rule, cause, support, edit, step, also} as a dict
    /// (the stable schema), or None when safe.
    #[getter]
    fn counterexample<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.json["counterexample"])
    }

    /// The initial state's ambiguous observations.
    #[getter]
    fn ambiguous<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.json["ambiguous"])
    }

    /// The report as a dict, with the keys of `panelshield verify --format json`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.json)
    }

    /// The report as JSON text.
    #[pyo3(signature = (indent = None))]
    fn to_json(&self, indent: Option<usize>) -> String {
        dumps(&self.json, indent)
    }

    fn __repr__(&self) -> String {
        let r = &self.doc;
        match r.earliest() {
            None => format!("Report(safe=True, steps={})", r.steps),
            Some(v) => format!(
                "Report(safe=False, steps={}, violations={}, earliest={}:{} at {})",
                r.steps,
                r.violations.len(),
                v.tag.as_str(),
                v.rule,
                v.idx
            ),
        }
    }
}
