//! UR3/UR3e kinematics for PanelShield: exact forward kinematics, complete
//! and verified closed-form inverse kinematics, frame conventions; the
//! panel layout, plan steps mapped to joint waypoints, reachability as a
//! verification stage (violations tagged `reach`), and the speed limits of URScript output (the program is written by the shield's `VerifiedPlan`).
//!
//! # What this crate guarantees
//!
//! - **Accuracy.** Every inverse-kinematics solution returned by
//!   [`Arm::ik`] reproduces the target pose within [`ACCEPT_TOLERANCE`]
//!   (1e-10 m and 1e-10 rad). This is not an estimate: each candidate is
//!   re-checked by forward kinematics of the very joint values returned
//!   (polished by at most two Newton steps first if its residual exceeds
//!   [`REFINE_ABOVE`]), and dropped if it fails. The residual stored in
//!   [`Solution::error`] is bit for bit what [`Arm::fk`] of the returned
//!   joints gives (the check shares the placement and trigonometry of the
//!   joints candidates have in common, which changes no value). In practice
//!   the residuals are around 1e-15 (see the README for the measured
//!   maxima).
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
//! use panelshield_robot::{Arm, ArmModel, pose_to_vector, pose_from_vector};
//!
//! let arm = Arm::new(ArmModel::Ur3);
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
//! - **URDF.** `urdf/ur3.urdf` and `urdf/ur3e.urdf` ([`ArmModel::urdf`]) are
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
//!
//! # The `[layout]` section
//!
//! A panel spec's `[layout]` section (reserved by the IR; read here by
//! [`Layout::from_panel`] from the spec's source text) says where the panel
//! is in the robot's workspace and how each control is operated. Lengths
//! are metres, angles degrees, poses UR six-vectors `[x, y, z, rx, ry, rz]`
//! (rotation vector in radians). Angles of knobs and selectors count
//! counter-clockwise as seen facing the panel.
//!
//! | key | meaning |
//! |---|---|
//! | `panel` | required: the pose of the *panel frame* in the robot's base frame (the controller's base, DH frame 0). The panel frame has its origin on the panel's front plane (e.g. the control field's lower-left corner), x to the right and y up as seen facing the panel, z out of the panel toward the robot |
//! | `tcp` | the tool centre point in the flange frame, as `set_tcp` takes it; it must lie on the flange axis with its z along it (x = y = rx = ry = 0), so that selector and knob turns are wrist-3 rotations. Default: the flange |
//! | `camera` | the camera's pose in the flange frame, looking along its z. Default: the TCP |
//! | `home` | required: six joint angles (degrees) the plan starts from and returns to; the IK branch of the whole plan follows from it |
//! | `approach` | approach and retreat distance along a control's normal (default 0.05) |
//! | `view_distance` | camera distance from an indicator or display (default 0.10) |
//! | `tool_roll` | the neutral grasp: rotation of the tool about its axis (degrees, default 0) |
//! | `[layout.controls]` | required: one entry `ID = { … }` per control |
//!
//! | control entry | keys |
//! |---|---|
//! | every control | `at = [x, y, z]` (required): the contact point in the panel frame, z its height above the panel plane (button face, handle grip point, lever push point, lamp face); `normal = [nx, ny, nz]`: unit outward surface normal in the panel frame (default `[0, 0, 1]`); `approach` overrides the section's |
//! | button | `press` (required): press depth along the normal; `hold = true`: maintained, pressed by `press` and held until `release`; `twist`: a latching head (mushroom emergency stop) that `release` grips at the press depth and twists by this angle |
//! | selector | `angles = { POSITION = degrees, … }` (required): exactly the control's positions, in [−180, 180], at least 1° apart |
//! | toggle | `throw = [dx, dy]` (required): unit direction in the panel plane in which the lever moves from the first position to the second; `travel` (required): how far its push point moves |
//! | knob | either `per_unit` (an absolute knob: the set-point *v* is at angle `zero + v·per_unit`; `zero` default 0, `tolerance` default 2°) or `turn` (a value-independent gesture of that many degrees, e.g. an incremental dial) |
//! | indicator, display | `view = [x, y, z]`: the camera position relative to the control in its frame (z along the normal; default `[0, 0, view_distance]`); the camera looks at the control |
//!
//! Validation against the model reports every finding together, each with
//! file, line and column: unknown keys and controls; every control a step
//! can act on or read (every control with an action) has an entry; keys
//! that do not fit the control's kind; selector angles for exactly its
//! positions; toggles with two positions; unit vectors; lengths and angles
//! within sane ranges (a position in centimetres is caught); controls at
//! least [`layout::MIN_CONTROL_SPACING`] apart; `home` within the joint
//! limits. Where a motion depends on the control's current position, the
//! model must tell it: a selector's position is the value of the
//! enumeration variable its actions set (values named like its
//! positions); a toggle's (needed to flip it) that variable, or a boolean
//! its two `mode_switch` actions set to different constants; an absolute
//! knob's the `setpoint` variable its set-point action assigns (a
//! `reading`, such as a measured power, does not say where the knob stands:
//! such a knob must be laid out with `turn`).
//!
//! ```
//! use panelshield_ir::{Panel, Plan};
//! use panelshield_robot::{Arm, Layout, ArmModel, check_plan};
//!
//! let spec = r#"
//! [panel]
//! name = "demo"
//! title = "A selector and a start button"
//! confidence_threshold = 0.9
//!
//! [[variable]]
//! name = "mode"
//! type = "enum"
//! values = ["OFF", "ON"]
//! role = "mode"
//!
//! [[variable]]
//! name = "running"
//! type = "bool"
//! role = "state"
//!
//! [[control]]
//! id = "mode_selector"
//! kind = "selector"
//! positions = ["OFF", "ON"]
//!
//! [[control]]
//! id = "start_button"
//! kind = "button"
//!
//! [layout]
//! panel = [-0.40, -0.40, 0.15, 1.2091995761561452, 1.2091995761561452, 1.2091995761561452]
//! tcp = [0.0, 0.0, 0.10, 0.0, 0.0, 0.0]
//! home = [53.0, -57.0, 120.0, 116.0, -143.0, 0.0]
//! approach = 0.06
//!
//! [layout.controls]
//! mode_selector = { at = [0.15, 0.10, 0.03], angles = { OFF = 45, ON = -45 } }
//! start_button = { at = [0.10, 0.02, 0.015], press = 0.005 }
//!
//! [[action]]
//! primitive = "selector"
//! control = "mode_selector"
//! set = { mode = "$arg" }
//!
//! [[action]]
//! primitive = "control_trigger"
//! control = "start_button"
//! arg = "press"
//! cases = [ { when = "mode == ON", set = { running = true } }, { set = {} } ]
//!
//! [snapshot.off]
//! bits = { running = false }
//! states = { mode = "OFF" }
//! "#;
//! let panel = Panel::from_toml("demo.toml", spec).unwrap();
//! let layout = Layout::from_panel(&panel).unwrap();
//! let (s0, _) = panel.model.abstract_snapshot(panel.snapshot("off").unwrap()).unwrap();
//! let plan = Plan::from_json(r#"{"steps": [
//!     {"primitive": "selector", "control": "mode_selector", "position": "ON"},
//!     {"primitive": "control_trigger", "control": "start_button", "action": "press"}
//! ]}"#).unwrap();
//! let run = panel.model.simulate(&s0, &plan).unwrap();
//! let robot_plan = check_plan(&Arm::new(ArmModel::Ur3), &layout, &run).unwrap();
//! let names: Vec<&str> = robot_plan.step_waypoints(1).map(|w| w.target_name.as_str()).collect();
//! assert_eq!(names, ["approach", "grip", "turn", "retreat"]);
//! // The turn from OFF (45°) to ON (−45°) is wrist 3 alone, by +90°.
//! let w: Vec<_> = robot_plan.step_waypoints(1).collect();
//! assert_eq!(w[1].joints[..5], w[2].joints[..5]);
//! assert!((w[2].joints[5] - w[1].joints[5] - 90f64.to_radians()).abs() < 1e-9);
//! ```
//!
//! # From plan steps to motions
//!
//! [`check_plan`] maps each step of a symbolic [`Run`](panelshield_ir::Run)
//! to named TCP targets, solves each by IK from the previous joints, and
//! returns a [`RobotPlan`] of [`Waypoint`]s (1-based `step_index`, the IR
//! run's numbering). The tool points into the panel along the control's
//! normal.
//!
//! | step | targets |
//! |---|---|
//! | `control_trigger press` on a button | approach (`movej`) → contact → press (by the press depth) → retreat (`movel`); a held (`hold`) button stops at press |
//! | `control_trigger release` | held button: release → retreat; latching (`twist`): approach → grip at the latched depth → twist (wrist 3) → retreat; momentary: no motion |
//! | `selector`, `mode_switch` on a selector | approach → grip at the current position's angle → turn (wrist 3 alone, by −Δ: the tool looks into the panel) → retreat; no motion when it is there already |
//! | `mode_switch` on a toggle | approach → contact beside the lever on the side away from the target position → throw (to the target's end of the travel) → retreat: the same motion wherever the lever is |
//! | `control_trigger toggle` on a toggle | the same toward the other position, which needs the current one |
//! | `set_point` | absolute knob: grip, turn by (value − current)·`per_unit`, retreat, the grasp centred on the neutral roll; fixed: turn by `turn`; a value beyond the knob's scale is [`ReachCause::KnobRange`] |
//! | `observe`, `safety_check` | view: the camera at the viewing offset, looking at the control (`movej`) |
//! | `wait` | no motion: a dwell (`sleep` in URScript) |
//!
//! The current position of a selector, toggle or knob is read from the
//! symbolic state before the step ([`Run::state`](panelshield_ir::Run::state)`(i − 1)`);
//! when it is unknown the step is [`ReachCause::AmbiguousPosition`], never a
//! guess. While a maintained button is held, a step that needs the arm
//! elsewhere is [`ReachCause::Holding`]; a button still held at the end is
//! [`ReachCause::NeverReleased`].
//!
//! # Reachability: violations tagged `reach`
//!
//! A step is a [`ReachViolation`] (its 1-based index, the failing target,
//! a typed [`ReachCause`]) when a target has no IK solution (with the
//! solver's [`UnreachableReason`]) or needs a joint beyond its limits; when
//! the solver flags a singular configuration; when a straight-line move —
//! sampled every [`ReachLimits::linear_step`] and
//! [`ReachLimits::angular_step`], each sample solved from the previous one —
//! comes closer to a singularity than the margins (|X₁|, |sin q3|,
//! |sin q5|, |det J|), jumps in joint space, or changes IK branch within
//! the primitive; or when a free move would sweep the tool within
//! [`ReachLimits::free_clearance`] of the highest control face (a joint-space
//! move between two poses near the panel can dip toward it: such a move is
//! made a straight line instead when that line is feasible and clears).
//! [`check_plan`] returns the first violation, [`check_plan_all`] every one
//! (continuing from where the arm was), [`map_run`] both with custom
//! thresholds; [`first_violation`] says only whether the first violation
//! comes before a given step, mapping no further than that needs. Each
//! call solves every distinct (start joints, targets) pair of a plan once
//! (see [`map_run`]). The check is independent of the repair crate; the
//! shield merges it into its report under [`REACH_TAG`].
//!
//! What it does not model: collisions of the arm's links with the panel or
//! the cabinet (only the tool against a plane at the controls' faces), the
//! gripper's own geometry and I/O, contact forces, and calibrated
//! kinematics.
//!
//! # URScript
//!
//! `panelshield_repair::VerifiedPlan::to_urscript` writes the program, only
//! for a plan the shield passed (this crate cannot tell a verified plan
//! from another, so it has no URScript writer of its own): a
//! `def panelshield_plan(): … end` program: the
//! TCP (`set_tcp`), `movej` to home, per step a comment and its moves —
//! free moves and wrist turns as `movej` to the verified joint vector,
//! straight lines as `movel(p[…])` to the TCP pose in the controller's
//! base frame — with the speed and acceleration limits of [`Speeds`]
//! (conservative defaults; moves that touch a control at the contact
//! speed), `sleep` for waits, back home, and the call. The program waits
//! for its host before the first motion and before every step (at a check's
//! camera view), on the RTDE registers of a [`Handshake`], and halts on a
//! timeout or a refusal; it closes and opens the gripper on the
//! handshake's tool output; its header says what it enforces and what it
//! leaves to the host.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod fk;
mod ik;
pub mod input;
pub mod layout;
mod mapping;
mod model;
mod pose;
mod trig;
mod urdf;
mod urscript;

pub use fk::{dh_frames, dh_transform, flange_pose, jacobian};
pub use ik::{
    ACCEPT_TOLERANCE, Arm, BRANCH_COINCIDENT, DUPLICATE_TOLERANCE, IkError, IkSolutions,
    REACH_SLACK, REFINE_ABOVE, Singularities, SingularityMeasures, Solution, UnreachableReason,
    WRIST_SINGULAR, WRIST_TRADE_BUDGET, reference_flange_pose,
};
pub use input::{MAX_ANGLE_RAD, MAX_LENGTH_M, Six, SixError, check_six};
pub use layout::{ControlLayout, Geometry, KnobGeometry, Layout, PositionSource};
#[doc(hidden)]
pub use mapping::map_run_unmemoized;
pub use mapping::{
    Branch, Mapping, Motion, REACH_TAG, ReachCause, ReachLimits, ReachViolation, ReachViolations,
    RobotPlan, SingularKind, StepInfo, TOGGLE_CLEARANCE, Waypoint, check_plan, check_plan_all,
    first_violation, map_run,
};
pub use model::{
    ArmModel, ArmModelError, DH_ALPHA, DhParams, JOINT_NAMES, JointLimits, Joints, UnknownArmModel,
};
pub use pose::{
    InvalidPose, ORTHONORMALITY_TOLERANCE, Pose, PoseError, Tcp, base_in_base_link,
    base_link_to_base, base_to_base_link, pose_error, pose_from_parts, pose_from_vector,
    pose_to_vector, rotation_from_rotvec, rotvec_from_rotation, tool0_to_ros_flange, validate_pose,
};
pub use urdf::{JointKind, UrdfChain, UrdfError, UrdfJoint, rotation_from_rpy};
pub use urscript::{Handshake, HandshakeError, SpeedError, Speeds};

/// The linear-algebra crate the poses are expressed in (re-exported so that
/// users need not pin the same version).
pub use nalgebra;
