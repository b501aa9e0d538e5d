//! UR3/UR3e kinematics for PanelShield: exact forward kinematics, complete
//! and verified closed-form inverse kinematics, frame conventions.
//!
//! # What this crate guarantees
//!
//! - **Accuracy.** Every inverse-kinematics solution returned by
//!   [`Arm::ik`] reproduces the target pose within [`ACCEPT_TOLERANCE`]
//!   (1e-10 m and 1e-10 rad). This is not an estimate: each candidate is
//!   re-checked by forward kinematics of the very joint values returned
//!   (polished by at most two Newton steps first if its residual exceeds
//!   [`REFINE_ABOVE`]), and dropped if it fails. In practice the residuals
//!   are around 1e-15 (see the README for the measured maxima).
//! - **Completeness.** All branches of the analytic solution are computed:
//!   two shoulder (q1) × two wrist (q5) × two elbow (q3) branches, up to 8
//!   solutions; branches that coincide at a singularity are returned once.
//!   The property test `fk_ik_round_trip` checks that the configuration a
//!   pose was computed from is always among the solutions, including at and
//!   near q5 = 0/π and for axis-aligned tool orientations.
//! - **Unreachable is reported as such.** An empty solution set is an
//!   [`IkError::Unreachable`] whose [`UnreachableReason`] says why (wrist
//!   point inside the shoulder-offset cylinder, elbow out of reach, joint
//!   limits); a wrong solution is never returned.
//! - **Singularities are reported.** Each [`Solution`] flags the shoulder,
//!   elbow and wrist singularities ([`Singularities`]); at a wrist
//!   singularity (|sin q5| < [`WRIST_SINGULAR`]) only q4 ± q6 is determined
//!   and q6 is taken from the seed instead of failing.
//! - **Joint limits and representations.** With ±2π limits an angle has two
//!   representations (three at 0); each solution is returned once, in the
//!   representation within the limits nearest to the seed, and the
//!   solutions are sorted by the weighted distance [`Arm::distance`] to the
//!   seed, so [`IkSolutions::selected`] is the nearest one.
//! - **Never panics on input.** NaN or infinite inputs and non-rotation
//!   matrices are errors ([`IkError`], [`InvalidPose`]).
//!
//! ```
//! use panelshield_robot::{Arm, Model, pose_to_vector, pose_from_vector};
//!
//! let arm = Arm::new(Model::Ur3);
//! let q = [0.3, -1.2, 1.4, -1.7, -1.5708, 0.2];
//! let pose = arm.fk(&q);
//! // The pose as the UR controller prints it: p[x, y, z, rx, ry, rz].
//! let v = pose_to_vector(&pose);
//! let solutions = arm.ik(&pose_from_vector(&v), &q).unwrap();
//! assert!(solutions.len() <= 8);
//! // The seed configuration is the nearest solution.
//! let best = solutions.selected();
//! assert!(best.joints.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9));
//! assert!(best.error.position <= 1e-10 && best.error.rotation <= 1e-10);
//! ```
//!
//! # Frame conventions
//!
//! - **Base.** Poses are given in the *controller's base frame*, which is
//!   DH frame 0: z up along the base joint axis, and at all-zero joints the
//!   arm stretches along −x. ROS descriptions of UR arms use a REP-103 root
//!   `base_link` (x forward, where the arm points at zero), which is rotated
//!   by π about z relative to the controller's base (`base_link-base_fixed_joint`
//!   with `rpy="0 0 π"` in Universal Robots' ROS description; `ur_kinematics`
//!   documents the same "transform from base link to 0th link",
//!   diag(−1, −1, 1)). Convert with [`base_to_base_link`] and
//!   [`base_link_to_base`]; never by hand.
//! - **Flange.** The flange pose is DH frame 6 (ROS `tool0`): origin at the
//!   tool flange face, z out of the flange. The ROS-Industrial `flange` frame
//!   (x out of the flange) is [`tool0_to_ros_flange`].
//! - **TCP.** A [`Tcp`] is the pose of the tool centre point in the flange
//!   frame, as set on the controller; [`Arm::with_tcp`] makes [`Arm::fk`]
//!   and [`Arm::ik`] work on the TCP ([`Arm::fk_flange`] and
//!   [`Arm::ik_flange`] always on the flange).
//! - **Rotation vectors.** UR's `p[x, y, z, rx, ry, rz]` uses the axis–angle
//!   vector: [`pose_from_vector`], [`pose_to_vector`],
//!   [`rotation_from_rotvec`], [`rotvec_from_rotation`] (robust at 0 and π).
//! - **URDF.** `urdf/ur3.urdf` and `urdf/ur3e.urdf` ([`Model::urdf`]) are
//!   written from the DH parameters: link i is DH frame i−1 turned by joint
//!   i, so the chain `base_link_inertia` → `tool0` is the DH product exactly;
//!   `base_link` is the REP-103 root. [`UrdfChain`] evaluates any URDF chain
//!   for cross-checks.
//!
//! # Assumptions
//!
//! The closed form relies on the UR architecture (three parallel middle
//! joints, the twists [`DH_ALPHA`], the zero DH entries listed at
//! [`DhParams`]) with the nominal parameters. A calibrated arm's extra
//! offsets are not modelled: its true pose differs from these kinematics by
//! up to millimetres, which is a property of the model, not of the solver.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod fk;
mod ik;
mod model;
mod pose;
mod trig;
mod urdf;

pub use fk::{dh_frames, dh_transform, flange_pose, jacobian};
pub use ik::{
    ACCEPT_TOLERANCE, Arm, BRANCH_COINCIDENT, DUPLICATE_TOLERANCE, IkError, IkSolutions,
    REACH_SLACK, REFINE_ABOVE, Singularities, SingularityMeasures, Solution, UnreachableReason,
    WRIST_SINGULAR, WRIST_TRADE_BUDGET, reference_flange_pose,
};
pub use model::{
    DH_ALPHA, DhParams, JOINT_NAMES, JointLimits, Joints, Model, ModelError, UnknownModel,
};
pub use pose::{
    InvalidPose, ORTHONORMALITY_TOLERANCE, Pose, PoseError, Tcp, base_in_base_link,
    base_link_to_base, base_to_base_link, pose_error, pose_from_parts, pose_from_vector,
    pose_to_vector, rotation_from_rotvec, rotvec_from_rotation, tool0_to_ros_flange, validate_pose,
};
pub use urdf::{JointKind, UrdfChain, UrdfError, UrdfJoint, rotation_from_rpy};

/// The linear-algebra crate the poses are expressed in (re-exported so that
/// users need not pin the same version).
pub use nalgebra;
