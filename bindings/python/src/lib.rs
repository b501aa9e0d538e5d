//! The `panelshield._native` Python extension: the PanelShield verifier,
//! Ω, the repair loop, LTLf and UR3 kinematics.
//!
//! `core` is the only module that calls the PanelShield crates; the others
//! convert Python arguments and results. The Python package
//! (`python/panelshield/`) arranges these names into `panelshield`,
//! `panelshield.ltl` and `panelshield.robot`.
#![deny(missing_docs)]

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

mod convert;
mod core;
mod py_ltl;
mod py_panel;
mod py_repair;
mod py_robot;
mod py_shield;

pyo3::create_exception!(
    panelshield,
    PanelShieldError,
    PyValueError,
    "Base class of PanelShield's errors (a ValueError): bad input, never a finding."
);
pyo3::create_exception!(
    panelshield,
    SpecError,
    PanelShieldError,
    "A panel spec with diagnostics: .diagnostics (every one), and .file, .line, .column, .message of the first."
);
pyo3::create_exception!(
    panelshield,
    PlanError,
    PanelShieldError,
    "A malformed plan (.line, .column for JSON text) or steps the panel has no semantics for (.errors)."
);
pyo3::create_exception!(
    panelshield,
    SnapshotError,
    PanelShieldError,
    "A malformed snapshot or an unknown snapshot name (.errors)."
);
pyo3::create_exception!(
    panelshield,
    LtlError,
    PanelShieldError,
    "An LTL formula that does not parse: .message, .formula, .span (byte offsets), .column."
);
pyo3::create_exception!(
    panelshield,
    TraceError,
    PanelShieldError,
    "A malformed LTL trace or valuation."
);
pyo3::create_exception!(
    panelshield,
    RobotError,
    PanelShieldError,
    "Bad kinematics input: unknown model, wrong length, non-finite values, invalid pose."
);
pyo3::create_exception!(
    panelshield,
    GoalError,
    PanelShieldError,
    "No goal for the instruction: it matches no task template, only part of one, or several with different goals."
);
pyo3::create_exception!(
    panelshield,
    PlannerError,
    PanelShieldError,
    "A planner that cannot be used (unknown name, missing configuration)."
);

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("PanelShieldError", py.get_type::<PanelShieldError>())?;
    m.add("SpecError", py.get_type::<SpecError>())?;
    m.add("PlanError", py.get_type::<PlanError>())?;
    m.add("SnapshotError", py.get_type::<SnapshotError>())?;
    m.add("LtlError", py.get_type::<LtlError>())?;
    m.add("TraceError", py.get_type::<TraceError>())?;
    m.add("RobotError", py.get_type::<RobotError>())?;
    m.add("PlannerError", py.get_type::<PlannerError>())?;
    m.add("GoalError", py.get_type::<GoalError>())?;
    m.add_class::<py_panel::Panel>()?;
    m.add_class::<py_panel::Plan>()?;
    m.add_class::<py_panel::Snapshot>()?;
    m.add_class::<py_panel::Diagnostic>()?;
    m.add_class::<py_shield::Shield>()?;
    m.add_class::<py_shield::Report>()?;
    m.add_class::<py_shield::Violation>()?;
    m.add_class::<py_repair::Outcome>()?;
    m.add_class::<py_repair::PlanRequest>()?;
    m.add_function(wrap_pyfunction!(py_repair::repair, m)?)?;
    m.add_function(wrap_pyfunction!(py_repair::ground, m)?)?;
    m.add_class::<py_ltl::LtlResult>()?;
    m.add_class::<py_ltl::Monitor>()?;
    m.add_function(wrap_pyfunction!(py_ltl::check, m)?)?;
    m.add_class::<py_robot::IkResult>()?;
    m.add_function(wrap_pyfunction!(py_robot::fk, m)?)?;
    m.add_function(wrap_pyfunction!(py_robot::ik, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
