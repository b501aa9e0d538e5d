//! Python objects ↔ JSON values, and the exceptions of `core::Error`.

use pyo3::exceptions::{PyFileNotFoundError, PyOSError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value;

use panelshield_ltl::ColumnError;

use crate::core::Error;
use crate::{
    LtlError, PanelShieldError, PlanError, PlannerError, RobotError, SnapshotError, SpecError,
    TraceError,
};

/// Nesting depth beyond which a value is rejected (also stops cycles).
const MAX_DEPTH: usize = 64;

/// A Python value (dict, list, tuple, str, int, float, bool, None) as JSON;
/// the error names the path (`steps[3].value`) and what was found.
pub fn to_json(obj: &Bound<'_, PyAny>) -> Result<Value, String> {
    let mut path = String::new();
    walk(obj, &mut path, 0)
}

fn here(path: &str) -> String {
    if path.is_empty() {
        "the value".to_string()
    } else {
        format!("`{path}`")
    }
}

fn walk(obj: &Bound<'_, PyAny>, path: &mut String, depth: usize) -> Result<Value, String> {
    if depth > MAX_DEPTH {
        return Err(format!(
            "{} nests deeper than {MAX_DEPTH} levels (or contains itself)",
            here(path)
        ));
    }
    // Strings first: most values of a plan are.
    if let Ok(s) = obj.cast::<PyString>() {
        return s
            .to_cow()
            .map(|s| Value::String(s.into_owned()))
            .map_err(|e| format!("{}: {e}", here(path)));
    }
    if obj.is_none() {
        return Ok(Value::Null);
    }
    // bool before int: Python's bool is an int.
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = obj.extract::<u64>() {
            return Ok(Value::from(u));
        }
        return Err(format!("{}: integer {obj} is out of range", here(path)));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        let x = f.value();
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| format!("{}: {x} is not a finite number", here(path)));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::with_capacity(d.len());
        for (k, v) in d.iter() {
            let Ok(key) = k.cast::<PyString>() else {
                return Err(format!(
                    "{}: dictionary keys must be strings, found {}",
                    here(path),
                    type_name(&k)
                ));
            };
            let key = key.to_cow().map_err(|e| e.to_string())?.into_owned();
            let len = path.len();
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(&key);
            let val = walk(&v, path, depth + 1)?;
            path.truncate(len);
            map.insert(key, val);
        }
        return Ok(Value::Object(map));
    }
    let items: Option<Vec<Bound<'_, PyAny>>> = if let Ok(l) = obj.cast::<PyList>() {
        Some(l.iter().collect())
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        Some(t.iter().collect())
    } else {
        None
    };
    if let Some(items) = items {
        let mut out = Vec::with_capacity(items.len());
        for (i, v) in items.iter().enumerate() {
            let len = path.len();
            path.push_str(&format!("[{i}]"));
            out.push(walk(v, path, depth + 1)?);
            path.truncate(len);
        }
        return Ok(Value::Array(out));
    }
    Err(format!(
        "{}: {} is not JSON data (use dict, list, str, int, float, bool or None)",
        here(path),
        type_name(obj)
    ))
}

/// The type name of a Python object, for messages.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into())
}

/// A JSON value as Python objects (dict, list, str, int, float, bool, None).
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Serialize a JSON value to text, compact or indented.
pub fn dumps(v: &Value, indent: Option<usize>) -> String {
    match indent {
        None => v.to_string(),
        Some(n) => {
            let pad = " ".repeat(n);
            let fmt = serde_json::ser::PrettyFormatter::with_indent(pad.as_bytes());
            let mut buf = Vec::new();
            let mut ser = serde_json::Serializer::with_formatter(&mut buf, fmt);
            match serde::Serialize::serialize(v, &mut ser) {
                Ok(()) => String::from_utf8(buf).unwrap_or_default(),
                Err(_) => v.to_string(),
            }
        }
    }
}

fn with_attrs(py: Python<'_>, err: PyErr, attrs: Vec<(&str, Bound<'_, PyAny>)>) -> PyErr {
    let value = err.value(py);
    for (k, v) in attrs {
        // Setting an attribute on a fresh exception instance cannot fail
        // in practice; if it does, the exception is still raised.
        let _ = value.setattr(k, v);
    }
    err
}

fn none(py: Python<'_>) -> Bound<'_, PyAny> {
    py.None().into_bound(py)
}

/// The Python exception for a `core::Error`, with its attributes.
pub fn py_err(py: Python<'_>, e: Error) -> PyErr {
    match e {
        Error::Spec(d) => {
            let first = d.0.first().cloned();
            let diags: Vec<Bound<'_, PyAny>> =
                d.0.iter()
                    .filter_map(|x| {
                        Py::new(
                            py,
                            crate::py_panel::Diagnostic {
                                file: x.file.clone(),
                                line: x.line,
                                column: x.column,
                                message: x.message.clone(),
                            },
                        )
                        .ok()
                        .map(|p| p.into_bound(py).into_any())
                    })
                    .collect();
            let list = PyList::new(py, diags)
                .map(|l| l.into_any())
                .unwrap_or_else(|_| none(py));
            let err = SpecError::new_err(d.to_string());
            let (file, line, column, message) = match first {
                Some(f) => (
                    PyString::new(py, &f.file).into_any(),
                    opt_int(py, Some(f.line)),
                    opt_int(py, Some(f.column)),
                    PyString::new(py, &f.message).into_any(),
                ),
                None => (none(py), none(py), none(py), none(py)),
            };
            with_attrs(
                py,
                err,
                vec![
                    ("diagnostics", list),
                    ("file", file),
                    ("line", line),
                    ("column", column),
                    ("message", message),
                ],
            )
        }
        Error::Io(path, io) => {
            let msg = format!("cannot read `{path}`: {io}");
            if io.kind() == std::io::ErrorKind::NotFound {
                PyFileNotFoundError::new_err(msg)
            } else {
                PyOSError::new_err(msg)
            }
        }
        Error::PlanParse(msg, line, column) => {
            let (l, c) = if line > 0 {
                (opt_int(py, Some(line)), opt_int(py, Some(column)))
            } else {
                (none(py), none(py))
            };
            let errors = PyList::empty(py).into_any();
            with_attrs(
                py,
                PlanError::new_err(msg.clone()),
                vec![
                    ("message", PyString::new(py, &msg).into_any()),
                    ("line", l),
                    ("column", c),
                    ("errors", errors),
                ],
            )
        }
        Error::PlanSteps(errs) => {
            let msg = errs.to_string();
            let list = PyList::empty(py);
            for x in &errs.0 {
                let d = PyDict::new(py);
                let _ = d.set_item("index", x.index);
                let _ = d.set_item("step", &x.step);
                let _ = d.set_item("message", x.error.to_string());
                let _ = list.append(d);
            }
            with_attrs(
                py,
                PlanError::new_err(msg.clone()),
                vec![
                    ("message", PyString::new(py, &msg).into_any()),
                    ("line", none(py)),
                    ("column", none(py)),
                    ("errors", list.into_any()),
                ],
            )
        }
        Error::Snapshot(errs) => {
            let msg = errs.join("\n");
            let list = PyList::new(py, &errs)
                .map(|l| l.into_any())
                .unwrap_or_else(|_| none(py));
            with_attrs(
                py,
                SnapshotError::new_err(msg.clone()),
                vec![
                    ("message", PyString::new(py, &msg).into_any()),
                    ("errors", list),
                ],
            )
        }
        Error::Ltl {
            formula,
            message,
            span,
        } => {
            let col = formula.get(..span.0).map_or(span.0, |s| s.chars().count()) + 1;
            let caret = format!(
                "{message} (column {col})\n  {formula}\n  {}{}",
                " ".repeat(col - 1),
                "^".repeat(
                    formula
                        .get(span.0..span.1)
                        .map_or(1, |s| s.chars().count())
                        .max(1)
                )
            );
            let sp = PyTuple::new(py, [span.0, span.1])
                .map(|t| t.into_any())
                .unwrap_or_else(|_| none(py));
            with_attrs(
                py,
                LtlError::new_err(caret),
                vec![
                    ("message", PyString::new(py, &message).into_any()),
                    ("formula", PyString::new(py, &formula).into_any()),
                    ("span", sp),
                    ("column", opt_int(py, Some(col))),
                ],
            )
        }
        Error::Trace(m) => TraceError::new_err(m),
        Error::Column(e) => TraceError::new_err(match e {
            ColumnError::UnknownName { .. } => {
                format!("{e}; pass allow_extra_atoms=True to ignore names the formula does not use")
            }
            ColumnError::MissingAtom { .. } => format!("{e} (use None for unknown)"),
            e => e.to_string(),
        }),
        Error::Robot(m) => RobotError::new_err(m),
        Error::Planner(m) => PlannerError::new_err(m),
        Error::Usage(m) => PanelShieldError::new_err(m),
        Error::Goal(m) => crate::GoalError::new_err(m),
    }
}

fn opt_int(py: Python<'_>, v: Option<usize>) -> Bound<'_, PyAny> {
    match v.and_then(|x| x.into_pyobject(py).ok()) {
        Some(i) => i.into_any(),
        None => none(py),
    }
}

/// `core::Result` → `PyResult`.
pub trait IntoPy<T> {
    /// Convert the error into its Python exception.
    fn py(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> IntoPy<T> for crate::core::Result<T> {
    fn py(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| py_err(py, e))
    }
}

/// Six finite numbers from a sequence (joints, a pose vector, a tool
/// offset); `what` names the argument in errors.
pub fn six(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 6]> {
    let v: Vec<Bound<'_, PyAny>> = if let Ok(l) = obj.cast::<PyList>() {
        l.iter().collect()
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        t.iter().collect()
    } else if obj.cast::<PyString>().is_err() && obj.hasattr("__iter__").unwrap_or(false) {
        obj.try_iter()?.collect::<PyResult<_>>()?
    } else {
        return Err(RobotError::new_err(format!(
            "{what}: expected a sequence of 6 numbers, found {}",
            type_name(obj)
        )));
    };
    if v.len() != 6 {
        return Err(RobotError::new_err(format!(
            "{what}: expected 6 numbers, got {}",
            v.len()
        )));
    }
    let mut out = [0.0; 6];
    for (i, (slot, x)) in out.iter_mut().zip(&v).enumerate() {
        if x.cast::<PyBool>().is_ok() {
            return Err(RobotError::new_err(format!(
                "{what}[{i}]: expected a number, found bool"
            )));
        }
        let f: f64 = x.extract().map_err(|_| {
            RobotError::new_err(format!(
                "{what}[{i}]: expected a number, found {}",
                type_name(x)
            ))
        })?;
        if !f.is_finite() {
            return Err(RobotError::new_err(format!(
                "{what}[{i}]: {f} is not finite"
            )));
        }
        *slot = f;
    }
    Ok(out)
}

/// A string as Python's `repr` writes it (single quotes), for `__repr__`s.
pub fn q(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('\'');
    for c in s.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '\'' => out.push_str("\\'"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('\'');
    out
}

/// An optional string as Python's `repr` writes it.
pub fn oq(s: Option<&str>) -> String {
    s.map_or_else(|| "None".to_string(), q)
}
