//! `ltl.check`, `ltl.Monitor`, `ltl.Result`.

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFrozenSet, PyList, PySet, PyString, PyTuple};

use crate::TraceError;
use crate::convert::{IntoPy, oq, q, type_name};
use crate::core::{self, TraceStep};

/// The verdict of a formula on a trace, with the explanation.
#[pyclass(frozen, eq, module = "panelshield.ltl", name = "Result")]
#[derive(Clone, PartialEq)]
pub struct LtlResult {
    /// "satisfied", "violated" or "unknown".
    #[pyo3(get)]
    verdict: &'static str,
    /// The earliest violation index (0-based step), or None when satisfied.
    #[pyo3(get)]
    earliest_violation: Option<usize>,
    /// "prefix", "end" or "ambiguous", or None when satisfied.
    #[pyo3(get)]
    kind: Option<&'static str>,
    /// The responsible subformula, printed.
    #[pyo3(get)]
    subformula: Option<String>,
    /// Its (start, end) byte span in the formula.
    #[pyo3(get)]
    span: Option<(usize, usize)>,
    /// The cause sentence.
    #[pyo3(get)]
    cause: Option<String>,
    /// Steps read.
    #[pyo3(get)]
    steps: usize,
}

impl From<core::LtlOutcome> for LtlResult {
    fn from(o: core::LtlOutcome) -> LtlResult {
        LtlResult {
            verdict: o.verdict,
            earliest_violation: o.earliest_violation,
            kind: o.kind,
            subformula: o.subformula,
            span: o.span,
            cause: o.cause,
            steps: o.steps,
        }
    }
}

#[pymethods]
impl LtlResult {
    /// True when the verdict is "satisfied".
    #[getter]
    fn satisfied(&self) -> bool {
        self.verdict == "satisfied"
    }

    /// The result as a dict (the keys of `panelshield ltl check --format json`,
    /// plus span and steps).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("verdict", self.verdict)?;
        d.set_item("earliest_violation", self.earliest_violation)?;
        d.set_item("kind", self.kind)?;
        d.set_item("cause", &self.cause)?;
        d.set_item("subformula", &self.subformula)?;
        d.set_item("span", self.span)?;
        d.set_item("steps", self.steps)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        match self.earliest_violation {
            None => format!("Result(verdict='satisfied', steps={})", self.steps),
            Some(i) => format!(
                "Result(verdict={}, earliest_violation={i}, kind={}, subformula={}, cause={})",
                q(self.verdict),
                oq(self.kind),
                oq(self.subformula.as_deref()),
                oq(self.cause.as_deref())
            ),
        }
    }
}

/// One trace step from Python: an iterable of the names of the true atoms
/// (list, tuple, set), or a dict atom → True / False / None.
fn trace_step(i: usize, obj: &Bound<'_, PyAny>) -> PyResult<TraceStep> {
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut pairs = Vec::with_capacity(d.len());
        for (k, v) in d.iter() {
            let Ok(name) = k.cast::<PyString>() else {
                return Err(TraceError::new_err(format!(
                    "trace step {i}: atom names must be strings, found {}",
                    type_name(&k)
                )));
            };
            let name = name.to_cow()?.into_owned();
            let val = if v.is_none() {
                None
            } else if let Ok(b) = v.cast::<PyBool>() {
                Some(b.is_true())
            } else {
                return Err(TraceError::new_err(format!(
                    "trace step {i}: atom `{name}` must be True, False or None, found {}",
                    type_name(&v)
                )));
            };
            pairs.push((name, val));
        }
        return Ok(TraceStep::Values(pairs));
    }
    let items: Option<Vec<Bound<'_, PyAny>>> = if let Ok(l) = obj.cast::<PyList>() {
        Some(l.iter().collect())
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        Some(t.iter().collect())
    } else if let Ok(s) = obj.cast::<PySet>() {
        Some(s.iter().collect())
    } else if let Ok(s) = obj.cast::<PyFrozenSet>() {
        Some(s.iter().collect())
    } else {
        None
    };
    let Some(items) = items else {
        return Err(TraceError::new_err(format!(
            "trace step {i}: expected a list of atom names or a dict of atom values, found {}",
            type_name(obj)
        )));
    };
    let mut names = Vec::with_capacity(items.len());
    for n in &items {
        let Ok(s) = n.cast::<PyString>() else {
            return Err(TraceError::new_err(format!(
                "trace step {i}: expected atom names (strings), found {}",
                type_name(n)
            )));
        };
        names.push(s.to_cow()?.into_owned());
    }
    Ok(TraceStep::True(names))
}

/// Check an LTLf formula on a finite trace. Each step is a list of the
/// atoms true there (the others are false) or a dict giving every atom of
/// the formula True, False or None (unknown). Names map to atoms by the
/// rule of the CLI's `ltl check` (one function for both): a name the
/// formula does not have is a `TraceError` naming it unless
/// `allow_extra_atoms` (the CLI's `--allow-extra-atoms`); an atom given
/// twice in a step is one too.
#[pyfunction]
#[pyo3(signature = (formula, trace, allow_extra_atoms = false))]
pub fn check(
    py: Python<'_>,
    formula: &str,
    trace: &Bound<'_, PyAny>,
    allow_extra_atoms: bool,
) -> PyResult<LtlResult> {
    let f = core::parse_formula(formula).py(py)?;
    let steps: Vec<Bound<'_, PyAny>> = if let Ok(l) = trace.cast::<PyList>() {
        l.iter().collect()
    } else if let Ok(t) = trace.cast::<PyTuple>() {
        t.iter().collect()
    } else {
        return Err(TraceError::new_err(format!(
            "trace: expected a list of steps, found {}",
            type_name(trace)
        )));
    };
    let mut rows = Vec::with_capacity(steps.len());
    for (i, s) in steps.iter().enumerate() {
        let step = trace_step(i, s)?;
        rows.push(core::valuation(&f, i, &step, allow_extra_atoms).py(py)?);
    }
    let out = py.detach(|| core::ltl_check(&f, &rows)).py(py)?;
    Ok(out.into())
}

/// An online LTLf monitor: feed one valuation per step, get the verdict on
/// the prefix so far ("violated_for_good", "satisfied_for_good",
/// "presumably_true", "presumably_false").
#[pyclass(module = "panelshield.ltl")]
pub struct Monitor {
    m: core::OnlineMonitor,
    allow_extra: bool,
}

#[pymethods]
impl Monitor {
    /// Compile a monitor for `formula`; `allow_extra_atoms` as for
    /// `check`.
    #[new]
    #[pyo3(signature = (formula, allow_extra_atoms = false))]
    fn py_new(py: Python<'_>, formula: &str, allow_extra_atoms: bool) -> PyResult<Monitor> {
        let f = core::parse_formula(formula).py(py)?;
        let m = core::OnlineMonitor::new(f).py(py)?;
        Ok(Monitor {
            m,
            allow_extra: allow_extra_atoms,
        })
    }

    /// Read one step (a list of the true atoms, or a dict of every atom's
    /// value); returns the verdict on the prefix read so far.
    fn step(&mut self, py: Python<'_>, valuation: &Bound<'_, PyAny>) -> PyResult<&'static str> {
        let (i, _) = self.m.position();
        let step = trace_step(i, valuation)?;
        let row = core::valuation(self.m.formula(), i, &step, self.allow_extra).py(py)?;
        Ok(core::prefix_verdict_name(self.m.step(&row)))
    }

    /// The final verdict on the trace read so far (earliest violation and
    /// kind; use `ltl.check` on the whole trace for the explanation).
    fn finish(&mut self, py: Python<'_>) -> PyResult<LtlResult> {
        self.m.finish().py(py).map(Into::into)
    }

    /// Back to the start of a new trace.
    fn reset(&mut self) {
        self.m.reset();
    }

    /// Steps read so far.
    #[getter]
    fn steps(&mut self) -> usize {
        self.m.position().0
    }

    /// The verdict after the last step, or None before the first.
    #[getter]
    fn verdict(&mut self) -> Option<&'static str> {
        self.m.position().1.map(core::prefix_verdict_name)
    }

    /// The formula's atoms, as trace steps name them.
    #[getter]
    fn atoms(&self) -> Vec<String> {
        core::atom_names(self.m.formula())
    }

    /// The formula, printed.
    #[getter]
    fn formula(&self) -> String {
        self.m.formula().to_string()
    }

    fn __repr__(&mut self) -> String {
        let (n, v) = self.m.position();
        format!(
            "Monitor(formula={}, steps={n}, verdict={})",
            q(self.m.formula().source()),
            oq(v.map(core::prefix_verdict_name))
        )
    }
}
