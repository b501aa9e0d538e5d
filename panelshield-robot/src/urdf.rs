//! Serial chains read from URDF files, and their forward kinematics
//! composed joint by joint (origin `xyz`/`rpy`, then the joint motion), to
//! cross-check the DH kinematics against a URDF.

use nalgebra::{Rotation3, Translation3, Unit, Vector3};

use crate::model::ArmModel;
use crate::pose::Pose;

/// Errors reading a URDF chain or evaluating it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum UrdfError {
    /// The XML is not a URDF `urdf-rs` can read.
    #[error("cannot read URDF: {0}")]
    Parse(#[from] urdf_rs::UrdfError),
    /// No joint has this link as its child, and it is not the root.
    #[error("no path from link `{root}` to link `{tip}`")]
    NoPath {
        /// The requested root link.
        root: String,
        /// The requested tip link.
        tip: String,
    },
    /// A joint type other than fixed, revolute, continuous or prismatic.
    #[error("joint `{name}` has unsupported type {kind}")]
    UnsupportedJoint {
        /// Joint name.
        name: String,
        /// Its type, as `urdf-rs` prints it.
        kind: String,
    },
    /// A revolute or prismatic joint's axis is zero or not finite.
    #[error("joint `{name}` has a degenerate axis")]
    DegenerateAxis {
        /// Joint name.
        name: String,
    },
    /// The joint vector's length is not the chain's number of movable
    /// joints.
    #[error("the chain has {expected} movable joints, {got} values were given")]
    JointCount {
        /// Movable joints in the chain.
        expected: usize,
        /// Values given.
        got: usize,
    },
}

/// How a chain joint moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum JointKind {
    /// Does not move.
    Fixed,
    /// Rotates about its axis (revolute or continuous).
    Revolute,
    /// Slides along its axis.
    Prismatic,
}

/// One joint of a [`UrdfChain`], from parent to child.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfJoint {
    /// Joint name.
    pub name: String,
    /// How it moves.
    pub kind: JointKind,
    /// The child joint frame in the parent link frame at zero motion.
    pub origin: Pose,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// `(lower, upper, velocity)` from the `<limit>` element.
    pub limit: (f64, f64, f64),
}

/// The serial chain between two links of a URDF.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfChain {
    joints: Vec<UrdfJoint>,
}

/// URDF `rpy`: fixed-axis roll about x, then pitch about y, then yaw about
/// z, i.e. `Rz(yaw)·Ry(pitch)·Rx(roll)`.
pub fn rotation_from_rpy(roll: f64, pitch: f64, yaw: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), roll)
}

impl UrdfChain {
    /// The chain from link `root` to link `tip` of a URDF document.
    pub fn from_urdf_str(xml: &str, root: &str, tip: &str) -> Result<UrdfChain, UrdfError> {
        let robot = urdf_rs::read_from_string(xml)?;
        let no_path = || UrdfError::NoPath {
            root: root.to_owned(),
            tip: tip.to_owned(),
        };
        let mut chain = Vec::new();
        let mut link = tip.to_owned();
        // A chain visits each joint at most once; a longer walk is a cycle.
        while link != root {
            if chain.len() > robot.joints.len() {
                return Err(no_path());
            }
            let joint = robot
                .joints
                .iter()
                .find(|j| j.child.link == link)
                .ok_or_else(no_path)?;
            chain.push(convert(joint)?);
            link = joint.parent.link.clone();
        }
        if !robot.links.iter().any(|l| l.name == root) {
            return Err(no_path());
        }
        chain.reverse();
        Ok(UrdfChain { joints: chain })
    }

    /// The chain from `root` to `tip` in the committed URDF of `model`.
    pub fn for_model(model: ArmModel, root: &str, tip: &str) -> Result<UrdfChain, UrdfError> {
        UrdfChain::from_urdf_str(model.urdf(), root, tip)
    }

    /// The joints from root to tip, fixed ones included.
    pub fn joints(&self) -> &[UrdfJoint] {
        &self.joints
    }

    /// The movable joints, in order.
    pub fn movable(&self) -> impl Iterator<Item = &UrdfJoint> {
        self.joints.iter().filter(|j| j.kind != JointKind::Fixed)
    }

    /// The number of movable joints.
    pub fn dof(&self) -> usize {
        self.movable().count()
    }

    /// The tip link's pose in the root link's frame for the movable joints'
    /// values `q` (radians or metres).
    pub fn fk(&self, q: &[f64]) -> Result<Pose, UrdfError> {
        let expected = self.dof();
        if q.len() != expected {
            return Err(UrdfError::JointCount {
                expected,
                got: q.len(),
            });
        }
        let mut pose = Pose::identity();
        let mut values = q.iter();
        for j in &self.joints {
            pose *= j.origin;
            match j.kind {
                JointKind::Fixed => {}
                JointKind::Revolute => {
                    let v = values.next().copied().unwrap_or(0.0);
                    pose *= Rotation3::from_axis_angle(&j.axis, v);
                }
                JointKind::Prismatic => {
                    let v = values.next().copied().unwrap_or(0.0);
                    pose *= Translation3::from(j.axis.into_inner() * v);
                }
            }
        }
        Ok(pose)
    }
}

fn convert(j: &urdf_rs::Joint) -> Result<UrdfJoint, UrdfError> {
    let kind = match j.joint_type {
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointKind::Revolute,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        ref other => {
            return Err(UrdfError::UnsupportedJoint {
                name: j.name.clone(),
                kind: format!("{other:?}"),
            });
        }
    };
    let [x, y, z] = j.origin.xyz.0;
    let [roll, pitch, yaw] = j.origin.rpy.0;
    let origin = Pose::from_parts(
        Translation3::new(x, y, z),
        rotation_from_rpy(roll, pitch, yaw),
    );
    let axis_v = Vector3::from(j.axis.xyz.0);
    let axis = if kind == JointKind::Fixed {
        Unit::try_new(axis_v, 0.0).unwrap_or(Vector3::z_axis())
    } else {
        Unit::try_new(axis_v, 1e-12)
            .filter(|a| a.iter().all(|c| c.is_finite()))
            .ok_or_else(|| UrdfError::DegenerateAxis {
                name: j.name.clone(),
            })?
    };
    Ok(UrdfJoint {
        name: j.name.clone(),
        kind,
        origin,
        axis,
        limit: (j.limit.lower, j.limit.upper, j.limit.velocity),
    })
}
