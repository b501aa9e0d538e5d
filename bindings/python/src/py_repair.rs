//! `repair`, its `Outcome`, and Python callables as planners.

use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyString;

use panelshield_repair::planner::{PlanRequest as RustRequest, Planner, PlannerError};

use crate::convert::{IntoPy, dumps, oq, q, to_py};
use crate::core;
use crate::py_panel::{Panel, Plan, plan_arg, snapshot_arg};

/// What a Python planner is asked: everything the built-in planners get.
#[pyclass(frozen, module = "panelshield")]
pub struct PlanRequest {
    /// The panel.
    #[pyo3(get)]
    panel: Py<Panel>,
    /// The operator's instruction.
    #[pyo3(get)]
    instruction: String,
    /// The goal proposition, when known.
    #[pyo3(get)]
    goal: Option<String>,
    /// The snapshot, as a dict.
    #[pyo3(get)]
    snapshot: Py<PyAny>,
    /// The task-relevant manual clauses: [{"id", "source", "text", "score"}].
    #[pyo3(get)]
    evidence: Py<PyAny>,
    /// The previous plan (repair iterations), or None.
    #[pyo3(get)]
    previous: Option<Py<Plan>>,
    /// "counterexample", "verdict", "parse_error", "goal_not_reached" or None.
    #[pyo3(get)]
    feedback_kind: Option<&'static str>,
    /// The feedback as prompt text, or None on the first call.
    #[pyo3(get)]
    feedback: Option<String>,
    /// The same feedback as JSON (Ω's stable schema for counterexamples).
    #[pyo3(get)]
    feedback_json: Py<PyAny>,
    /// 0 for the first proposal, then 1, 2, … for repairs.
    #[pyo3(get)]
    iteration: usize,
}

#[pymethods]
impl PlanRequest {
    /// The request as a dict (the panel by name).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = pyo3::types::PyDict::new(py);
        d.set_item("panel", self.panel.bind(py).get().inner.name())?;
        d.set_item("instruction", &self.instruction)?;
        d.set_item("goal", &self.goal)?;
        d.set_item("snapshot", self.snapshot.bind(py))?;
        d.set_item("evidence", self.evidence.bind(py))?;
        match &self.previous {
            Some(p) => d.set_item(
                "previous",
                to_py(py, &core::plan_to_value(&p.bind(py).get().inner))?,
            )?,
            None => d.set_item("previous", py.None())?,
        }
        d.set_item("feedback_kind", self.feedback_kind)?;
        d.set_item("feedback", &self.feedback)?;
        d.set_item("feedback_json", self.feedback_json.bind(py))?;
        d.set_item("iteration", self.iteration)?;
        Ok(d.into_any())
    }

    fn __repr__(&self) -> String {
        format!(
            "PlanRequest(iteration={}, instruction={}, goal={}, feedback_kind={})",
            self.iteration,
            q(&self.instruction),
            oq(self.goal.as_deref()),
            oq(self.feedback_kind)
        )
    }
}

fn feedback_kind(k: panelshield_repair::planner::FeedbackKind) -> &'static str {
    use panelshield_repair::planner::FeedbackKind as K;
    match k {
        K::Counterexample => "counterexample",
        K::Verdict => "verdict",
        K::ParseError => "parse_error",
        K::UnknownSteps => "unknown_steps",
        K::GoalNotReached => "goal_not_reached",
        _ => "other",
    }
}

/// A Python callable as a planner. An exception inside it ends the loop
/// and is recorded in the audit record (the iteration's `error`, the
/// verdict's `reason`); `KeyboardInterrupt`, `SystemExit` and other
/// non-`Exception`s are also re-raised after the loop.
struct PyPlanner {
    f: Py<PyAny>,
    name: String,
    panel: Py<Panel>,
    fatal: Option<PyErr>,
}

impl PyPlanner {
    fn request(&self, py: Python<'_>, req: &RustRequest<'_>) -> PyResult<PlanRequest> {
        let (kind, text, json) = match req.feedback {
            Some(f) => (
                Some(feedback_kind(f.kind)),
                Some(f.text.clone()),
                to_py(py, &f.detail)?.unbind(),
            ),
            None => (None, None, py.None()),
        };
        Ok(PlanRequest {
            panel: self.panel.clone_ref(py),
            instruction: req.instruction.to_string(),
            goal: req.goal.map(str::to_string),
            snapshot: to_py(py, &core::snapshot_to_value(req.snapshot))?.unbind(),
            evidence: to_py(py, &core::to_value(&req.evidence))?.unbind(),
            previous: req
                .previous
                .map(|p| Py::new(py, Plan { inner: p.clone() }))
                .transpose()?,
            feedback_kind: kind,
            feedback: text,
            feedback_json: json,
            iteration: req.iteration,
        })
    }
}

/// "ValueError: boom (planner.py:12 in my_planner)".
fn describe(py: Python<'_>, e: &PyErr) -> String {
    let ty = e
        .get_type(py)
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "exception".into());
    let msg = e.value(py).str().map(|s| s.to_string()).unwrap_or_default();
    let mut out = if msg.is_empty() {
        ty
    } else {
        format!("{ty}: {msg}")
    };
    if let Some(tb) = e.traceback(py)
        && let Ok(text) = tb.format()
        && let Some(last) = text
            .lines()
            .rev()
            .find(|l| l.trim_start().starts_with("File "))
    {
        out.push_str(&format!(" ({})", last.trim()));
    }
    out
}

impl Planner for PyPlanner {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn evidence(
        &mut self,
        panel: &panelshield_ir::Panel,
        instruction: &str,
        k: usize,
    ) -> Vec<panelshield_repair::Evidence> {
        panelshield_planner::evidence::retrieve(panel, instruction, k)
    }

    fn propose(&mut self, req: &RustRequest<'_>) -> Result<panelshield_ir::Plan, PlannerError> {
        Python::attach(|py| {
            let request = self
                .request(py, req)
                .map_err(|e| core::exhausted(format!("cannot build the planner request: {e}")))?;
            let result = self.f.bind(py).call1((request,));
            match result {
                Ok(obj) if obj.is_none() => Err(core::exhausted(
                    "the Python planner returned None (no plan)".into(),
                )),
                Ok(obj) => plan_arg(&obj).map_err(|e| {
                    let raw = obj
                        .repr()
                        .map(|r| r.to_string())
                        .unwrap_or_else(|_| "<unprintable>".into());
                    let raw: String = raw.chars().take(2000).collect();
                    let err = e.value(py).str().map(|s| s.to_string()).unwrap_or_default();
                    core::malformed(raw, err)
                }),
                Err(e) => {
                    let why = format!("the Python planner raised {}", describe(py, &e));
                    if !e.is_instance_of::<PyException>(py) {
                        self.fatal = Some(e);
                    }
                    Err(core::planner_failed(why))
                }
            }
        })
    }
}

/// The audit record of the closed loop.
#[pyclass(frozen, module = "panelshield")]
pub struct Outcome {
    out: panelshield_repair::repair_loop::Outcome,
    json: serde_json::Value,
}

#[pymethods]
impl Outcome {
    /// "safe" or "rejected".
    #[getter]
    fn verdict(&self) -> &'static str {
        if self.out.is_safe() {
            "safe"
        } else {
            "rejected"
        }
    }

    /// Why the loop rejected, or None when safe.
    #[getter]
    fn reason(&self) -> Option<String> {
        match &self.out.verdict {
            panelshield_repair::repair_loop::LoopVerdict::Rejected { reason } => {
                Some(reason.clone())
            }
            _ => None,
        }
    }

    /// True when the final plan was re-verified safe (and reaches the goal).
    #[getter]
    fn safe(&self) -> bool {
        self.out.is_safe()
    }

    /// The final plan: the safe one, or the last one proposed.
    #[getter]
    fn plan(&self) -> Option<Plan> {
        self.out.plan.clone().map(|inner| Plan { inner })
    }

    /// Every iteration as a dict: index, plan, error, report,
    /// counterexample, goal_reached, edit_distance, planning_time,
    /// verification_time.
    #[getter]
    fn iterations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.json["iterations"])
    }

    /// Iterations after the first (planner repairs and applied verified
    /// edits).
    #[getter]
    fn repairs(&self) -> usize {
        self.out.repairs()
    }

    /// Planner calls made (a given initial plan and applied verified edits
    /// are not calls).
    #[getter]
    fn planner_calls(&self) -> usize {
        self.out.planner_calls()
    }

    /// Shield-verified edits the loop applied itself (`repair="edit"`).
    #[getter]
    fn applied_edits(&self) -> usize {
        self.out.applied_edits()
    }

    /// The planner's name.
    #[getter]
    fn planner(&self) -> &str {
        &self.out.planner
    }

    /// The evidence given to the planner.
    #[getter]
    fn evidence<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.json["evidence"])
    }

    /// The whole audit record as a dict (the CLI's `repair --format json`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.json)
    }

    /// The whole audit record as JSON text.
    #[pyo3(signature = (indent = None))]
    fn to_json(&self, indent: Option<usize>) -> String {
        dumps(&self.json, indent)
    }

    fn __repr__(&self) -> String {
        match self.reason() {
            None => format!(
                "Outcome(verdict='safe', iterations={}, planner_calls={}, steps={}, planner={})",
                self.out.iterations.len(),
                self.out.planner_calls(),
                self.out.plan.as_ref().map_or(0, |p| p.len()),
                q(&self.out.planner)
            ),
            Some(r) => format!(
                "Outcome(verdict='rejected', iterations={}, planner_calls={}, reason={}, planner={})",
                self.out.iterations.len(),
                self.out.planner_calls(),
                q(&r),
                q(&self.out.planner)
            ),
        }
    }
}

/// Plan, verify and repair until safe or out of budget (the closed loop).
#[pyfunction]
#[pyo3(signature = (
    panel, *, snapshot, instruction = None, goal = None, planner = None,
    max_iters = 8, feedback = "counterexample", plan = None,
    reach = Some("ur3".to_string()), repair = "llm"
))]
#[allow(clippy::too_many_arguments)]
pub fn repair(
    py: Python<'_>,
    panel: &Bound<'_, Panel>,
    snapshot: &Bound<'_, PyAny>,
    instruction: Option<String>,
    goal: Option<String>,
    planner: Option<&Bound<'_, PyAny>>,
    max_iters: usize,
    feedback: &str,
    plan: Option<&Bound<'_, PyAny>>,
    reach: Option<String>,
    repair: &str,
) -> PyResult<Outcome> {
    let p = panel.get().inner.clone();
    if instruction.is_none() && goal.is_none() {
        return Err(crate::PanelShieldError::new_err(
            "repair needs an instruction or a goal (or both)",
        ));
    }
    let (_, snap) = snapshot_arg(&p, snapshot)?;
    let initial = plan.map(plan_arg).transpose()?;
    let reach = reach.as_deref().map(core::parse_model).transpose().py(py)?;
    enum Which {
        Builtin(Box<dyn Planner + Send>),
        Python(PyPlanner),
    }
    let which = match planner {
        None => Which::Builtin(core::builtin_planner("symbolic").py(py)?),
        Some(obj) if obj.cast::<PyString>().is_ok() => {
            let name: String = obj.extract()?;
            Which::Builtin(core::builtin_planner(&name).py(py)?)
        }
        Some(obj) if obj.is_callable() => {
            let name = obj
                .getattr("__qualname__")
                .or_else(|_| obj.getattr("__name__"))
                .and_then(|n| n.extract::<String>())
                .unwrap_or_else(|_| crate::convert::type_name(obj));
            Which::Python(PyPlanner {
                f: obj.clone().unbind(),
                name: format!("python:{name}"),
                panel: panel.clone().unbind(),
                fatal: None,
            })
        }
        Some(obj) => {
            return Err(crate::PlannerError::new_err(format!(
                "planner must be \"symbolic\", \"openai\" or a callable, found {}",
                crate::convert::type_name(obj)
            )));
        }
    };
    let args = core::RepairArgs {
        instruction: instruction.unwrap_or_default(),
        goal,
        snapshot: snap,
        plan: initial,
        max_iters,
        feedback: feedback.to_string(),
        repair: repair.to_string(),
        reach,
    };
    let (goal, config) = core::repair_config(&p, &args).py(py)?;
    let (out, fatal) = match which {
        Which::Builtin(mut b) => {
            let out = py.detach(|| core::repair(&p, args, goal, &config, b.as_mut()));
            (out, None)
        }
        Which::Python(mut pp) => {
            let out = py.detach(|| core::repair(&p, args, goal, &config, &mut pp));
            (out, pp.fatal.take())
        }
    };
    if let Some(e) = fatal {
        return Err(e);
    }
    let out = out.py(py)?;
    let json = core::to_value(&out);
    Ok(Outcome { out, json })
}

/// Ground an operator's instruction into a validated goal of the panel,
/// or abstain: a dict with `goal` (None when it abstains), `source`,
/// `task`, `words`, `plan_steps`, `candidates` and `reason`.
#[pyfunction]
#[pyo3(signature = (panel, instruction, *, snapshot))]
pub fn ground<'py>(
    py: Python<'py>,
    panel: &Bound<'py, Panel>,
    instruction: &str,
    snapshot: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = &panel.get().inner;
    let (_, snap) = snapshot_arg(p, snapshot)?;
    let doc = core::ground(p, &snap, instruction).py(py)?;
    to_py(py, &doc)
}
