//! `robot.fk`, `robot.ik`, `robot.IkResult`.
//!
//! Poses are the flange (DH frame 6, `tool0`) in the controller's base
//! frame, as the UR teach pendant gives them: `[x, y, z, rx, ry, rz]` in
//! metres and a rotation vector in radians (or the dict `fk` returns).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::RobotError;
use crate::convert::{IntoPy, six, type_name};
use crate::core;

fn opt_six(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<[f64; 6]>> {
    obj.filter(|o| !o.is_none())
        .map(|o| six(o, what))
        .transpose()
}

/// A pose argument: six numbers, or a dict with "position" and
/// "rotation_vector" (what `fk` returns).
fn pose_arg(obj: &Bound<'_, PyAny>) -> PyResult<[f64; 6]> {
    if let Ok(d) = obj.cast::<PyDict>() {
        let (Some(p), Some(r)) = (d.get_item("position")?, d.get_item("rotation_vector")?) else {
            return Err(RobotError::new_err(
                "pose: a dict pose needs \"position\" and \"rotation_vector\"",
            ));
        };
        let p: Vec<f64> = p.extract().map_err(|_| {
            RobotError::new_err(format!(
                "pose: position must be 3 numbers, found {}",
                type_name(&p)
            ))
        })?;
        let r: Vec<f64> = r.extract().map_err(|_| {
            RobotError::new_err(format!(
                "pose: rotation_vector must be 3 numbers, found {}",
                type_name(&r)
            ))
        })?;
        if p.len() != 3 || r.len() != 3 {
            return Err(RobotError::new_err(
                "pose: position and rotation_vector need 3 numbers each",
            ));
        }
        let v = [p[0], p[1], p[2], r[0], r[1], r[2]];
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(RobotError::new_err(format!(
                "pose[{i}]: {} is not finite",
                v[i]
            )));
        }
        return Ok(v);
    }
    six(obj, "pose")
}

/// Forward kinematics: the flange (or, with `tcp`, the tool) pose of six
/// joint angles (radians, base first) as {"position", "rotation_vector",
/// "matrix"}.
#[pyfunction]
#[pyo3(signature = (model, joints, tcp = None))]
pub fn fk<'py>(
    py: Python<'py>,
    model: &str,
    joints: &Bound<'py, PyAny>,
    tcp: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let q = six(joints, "joints")?;
    let tcp = opt_six(tcp, "tcp")?;
    let p = core::fk(model, q, tcp).py(py)?;
    let d = PyDict::new(py);
    d.set_item("position", p.position.to_vec())?;
    d.set_item("rotation_vector", p.rotation_vector.to_vec())?;
    d.set_item(
        "matrix",
        p.matrix.iter().map(|r| r.to_vec()).collect::<Vec<_>>(),
    )?;
    Ok(d)
}

/// Every inverse-kinematics solution of a pose.
#[pyclass(frozen, module = "panelshield.robot")]
pub struct IkResult {
    /// The joint solutions (radians), nearest to the seed first; empty when
    /// the pose is unreachable.
    #[pyo3(get)]
    solutions: Vec<[f64; 6]>,
    /// Singularities of each solution: {"shoulder", "elbow", "wrist"}.
    singular: Vec<(bool, bool, bool)>,
    /// Residual of each solution: (position m, rotation rad).
    #[pyo3(get)]
    errors: Vec<(f64, f64)>,
    /// Branches that reach the pose outside the joint limits.
    #[pyo3(get)]
    out_of_limits: usize,
    /// Why the pose is unreachable, or None.
    #[pyo3(get)]
    unreachable: Option<String>,
}

#[pymethods]
impl IkResult {
    /// The solution nearest to the seed, or None when unreachable.
    #[getter]
    fn selected(&self) -> Option<[f64; 6]> {
        self.solutions.first().copied()
    }

    /// True when at least one solution exists.
    #[getter]
    fn reachable(&self) -> bool {
        !self.solutions.is_empty()
    }

    /// Singularities of each solution: [{"shoulder", "elbow", "wrist"}].
    #[getter]
    fn singularities<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.singular
            .iter()
            .map(|&(s, e, w)| {
                let d = PyDict::new(py);
                d.set_item("shoulder", s)?;
                d.set_item("elbow", e)?;
                d.set_item("wrist", w)?;
                Ok(d)
            })
            .collect()
    }

    fn __len__(&self) -> usize {
        self.solutions.len()
    }

    fn __repr__(&self) -> String {
        match &self.unreachable {
            Some(r) => format!("IkResult(unreachable={})", crate::convert::q(r)),
            None => format!(
                "IkResult(solutions={}, selected={:?}, out_of_limits={})",
                self.solutions.len(),
                self.solutions[0],
                self.out_of_limits
            ),
        }
    }
}

/// Inverse kinematics: every joint solution for a flange (or TCP) pose,
/// nearest to `seed` (default all zeros) first. An unreachable pose is a
/// result with no solutions and the reason; bad input raises RobotError.
/// The GIL is released while solving.
#[pyfunction]
#[pyo3(signature = (model, pose, seed = None, tcp = None))]
pub fn ik(
    py: Python<'_>,
    model: &str,
    pose: &Bound<'_, PyAny>,
    seed: Option<&Bound<'_, PyAny>>,
    tcp: Option<&Bound<'_, PyAny>>,
) -> PyResult<IkResult> {
    let target = pose_arg(pose)?;
    let seed = opt_six(seed, "seed")?.unwrap_or([0.0; 6]);
    let tcp = opt_six(tcp, "tcp")?;
    let model = model.to_string();
    let out = py
        .detach(move || core::ik(&model, target, seed, tcp))
        .py(py)?;
    Ok(IkResult {
        solutions: out.solutions,
        singular: out.singular,
        errors: out.errors,
        out_of_limits: out.out_of_limits,
        unreachable: out.unreachable,
    })
}
