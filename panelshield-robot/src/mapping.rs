//! Plan steps → TCP targets → joint waypoints, and reachability as a
//! verification stage (violations tagged `reach`).
//!
//! Each step of a symbolic run becomes a short sequence of named TCP
//! targets (approach, contact, press/turn/throw, retreat; or a camera view),
//! each solved by inverse kinematics from the previous joints. Straight-line
//! moves are sampled and every sample is solved from the one before, so a
//! straight line that leaves the workspace, comes near a singularity, jumps
//! in joint space or changes IK branch is found, not just its end points.

use std::fmt;

use nalgebra::Vector3;
use panelshield_ir::{ControlId, PrimitiveKind, Run, Step, TriggerAction, Value};
use serde::{Deserialize, Serialize};

use crate::ik::{Arm, BRANCH_COINCIDENT, IkError, UnreachableReason, WRIST_SINGULAR};
use crate::layout::{ControlLayout, Geometry, KnobGeometry, Layout};
use crate::model::{ArmModel, JOINT_NAMES, JointLimits, Joints};
use crate::pose::{
    Pose, pose_error, pose_from_parts, pose_to_vector, rotation_from_rotvec, rotvec_from_rotation,
};

/// How far (metres) beside a toggle's lever the tool lands before pushing
/// it, on the side away from the target position.
pub const TOGGLE_CLEARANCE: f64 = 0.005;

/// The tag of reachability violations in the shield's report.
pub const REACH_TAG: &str = "reach";

/// How a waypoint is reached from the previous one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Motion {
    /// Joint-space interpolation (`movej`): free motion, and wrist-3 turns.
    MoveJ,
    /// A straight line of the TCP (`movel`): approach, contact, retreat.
    MoveL,
}

impl Motion {
    /// `movej` or `movel`.
    pub fn name(self) -> &'static str {
        match self {
            Motion::MoveJ => "movej",
            Motion::MoveL => "movel",
        }
    }
}

/// One joint-space waypoint of a robot plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Waypoint {
    /// The plan step it belongs to (1-based, the IR run's numbering).
    pub step_index: usize,
    /// The target's name: `approach`, `contact`, `press`, `release`,
    /// `grip`, `turn`, `twist`, `throw`, `retreat` or `view`.
    pub target_name: String,
    /// The TCP pose in the controller's base frame, UR's
    /// `[x, y, z, rx, ry, rz]` (metres, rotation vector in radians).
    pub pose: [f64; 6],
    /// The joints, radians.
    pub joints: Joints,
    /// How the waypoint is reached from the previous one.
    pub motion: Motion,
    /// Whether the move touches (or is about to touch) the control: moved at
    /// the contact speed.
    pub contact: bool,
}

/// A plan step as the robot plan records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepInfo {
    /// 1-based step index.
    pub index: usize,
    /// The step, printed (`selector(direction_selector, REV)`).
    pub step: String,
    /// Its primitive.
    pub primitive: PrimitiveKind,
    /// The control it acts on or reads.
    pub control: Option<String>,
    /// Seconds to wait without motion (a `wait` step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dwell: Option<f64>,
    /// Why the step needs no motion, when it needs none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// A plan mapped to joint waypoints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotPlan {
    /// The panel.
    pub panel: String,
    /// The arm model (`None` for an arm built from custom DH parameters).
    pub model: Option<ArmModel>,
    /// The tool centre point in the flange frame (UR six-vector).
    pub tcp: [f64; 6],
    /// The configuration the plan starts from and returns to.
    pub home: Joints,
    /// Every step of the plan, in order.
    pub steps: Vec<StepInfo>,
    /// The waypoints, in order.
    pub waypoints: Vec<Waypoint>,
}

impl RobotPlan {
    /// The waypoints of one step (a scan of every waypoint: to list every
    /// step's, use [`RobotPlan::by_step`]).
    pub fn step_waypoints(&self, index: usize) -> impl Iterator<Item = &Waypoint> {
        self.waypoints.iter().filter(move |w| w.step_index == index)
    }

    /// Every step with its waypoints (in waypoint order), in time linear in
    /// the plan: one pass groups the waypoints by step, whatever their
    /// order.
    pub fn by_step(&self) -> Vec<(&StepInfo, Vec<&Waypoint>)> {
        let mut groups: std::collections::HashMap<usize, Vec<&Waypoint>> =
            std::collections::HashMap::with_capacity(self.steps.len());
        for w in &self.waypoints {
            groups.entry(w.step_index).or_default().push(w);
        }
        self.steps
            .iter()
            .map(|s| (s, groups.remove(&s.index).unwrap_or_default()))
            .collect()
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}

/// Which IK branch a configuration is on: the signs of the shoulder
/// measure X₁ (the wrist point's offset from the shoulder axis line in the
/// arm plane), of sin q3 (elbow) and of sin q5 (wrist); 0 exactly at the
/// singularity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Branch {
    /// Sign of X₁.
    pub shoulder: i8,
    /// Sign of sin q3.
    pub elbow: i8,
    /// Sign of sin q5.
    pub wrist: i8,
}

impl Branch {
    /// The branch of `q` on `arm`.
    pub fn of(arm: &Arm, q: &Joints) -> Branch {
        let dh = arm.dh();
        let q23 = q[1] + q[2];
        let x1 = dh.a2 * q[1].cos() + dh.a3 * q23.cos() + dh.d5 * (q23 + q[3]).sin();
        let sign = |x: f64| -> i8 {
            if x > 0.0 {
                1
            } else if x < 0.0 {
                -1
            } else {
                0
            }
        };
        Branch {
            shoulder: sign(x1),
            elbow: sign(q[2].sin()),
            wrist: sign(q[4].sin()),
        }
    }

    /// Whether two branches differ in a sign that neither has at 0.
    pub fn flips_to(&self, other: &Branch) -> bool {
        let differs = |a: i8, b: i8| a != 0 && b != 0 && a != b;
        differs(self.shoulder, other.shoulder)
            || differs(self.elbow, other.elbow)
            || differs(self.wrist, other.wrist)
    }
}

impl fmt::Display for Branch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = |x: i8| match x {
            1 => "+",
            -1 => "−",
            _ => "0",
        };
        write!(
            f,
            "shoulder {}, elbow {}, wrist {}",
            s(self.shoulder),
            s(self.elbow),
            s(self.wrist)
        )
    }
}

/// Which singularity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum SingularKind {
    /// The wrist point on the shoulder axis line (|X₁| small).
    Shoulder,
    /// The arm stretched or folded (|sin q3| small).
    Elbow,
    /// Joints 4 and 6 aligned (|sin q5| small).
    Wrist,
    /// The Jacobian's determinant |det J| small (the product of the three).
    Manipulability,
}

impl fmt::Display for SingularKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SingularKind::Shoulder => {
                "shoulder singularity (the wrist passes near the shoulder axis line, |X₁| in m)"
            }
            SingularKind::Elbow => {
                "elbow singularity (the arm nearly stretched or folded, |sin q3|)"
            }
            SingularKind::Wrist => "wrist singularity (joints 4 and 6 nearly aligned, |sin q5|)",
            SingularKind::Manipulability => "low manipulability (|det J| in m³)",
        })
    }
}

/// Why a step cannot be executed by the arm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "cause", rename_all = "snake_case")]
#[non_exhaustive]
pub enum ReachCause {
    /// No inverse-kinematics solution.
    Unreachable {
        /// Why, from the solver.
        reason: UnreachableReason,
    },
    /// The target (or a continuous turn) needs a joint beyond its limits.
    JointLimits {
        /// 0-based joint index.
        joint: usize,
        /// The value needed, radians.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A configuration at or near a singularity.
    Singular {
        /// Which.
        kind: SingularKind,
        /// The measure there.
        measure: f64,
        /// The smallest accepted.
        threshold: f64,
    },
    /// The current position of the control (or the knob's current value)
    /// is unknown in the symbolic state before the step, so the motion
    /// cannot be planned without guessing.
    AmbiguousPosition {
        /// The control.
        control: String,
        /// The variable its position is read from.
        variable: String,
    },
    /// The nearest IK solution changes branch within one primitive.
    BranchFlip {
        /// The step's branch.
        from: Branch,
        /// The branch reached.
        to: Branch,
    },
    /// A joint jumps between consecutive samples of a straight-line move.
    Discontinuity {
        /// 0-based joint index.
        joint: usize,
        /// The jump, radians.
        jump: f64,
        /// The largest accepted per sample.
        max: f64,
    },
    /// The free motion brings the tool too close to the panel.
    PanelProximity {
        /// Height above the panel plane reached, metres.
        height: f64,
        /// The lowest allowed (the highest control face plus the clearance).
        min: f64,
    },
    /// The arm holds a button down (a maintained button pressed by an
    /// earlier step) and cannot move away for this step.
    Holding {
        /// The held button.
        control: String,
    },
    /// A maintained button is pressed and never released by the plan.
    NeverReleased {
        /// The button.
        control: String,
    },
    /// A set-point beyond the ends of the knob's scale.
    KnobRange {
        /// The control.
        control: String,
        /// The set-point.
        value: f64,
        /// Lower end of the scale.
        min: f64,
        /// Upper end.
        max: f64,
    },
    /// The layout has no entry for the control.
    MissingLayout {
        /// The control.
        control: String,
    },
    /// The step has no motion for this kind of control.
    Unsupported {
        /// What.
        message: String,
    },
    /// The solver rejected the target (not a rigid transform, non-finite).
    InvalidTarget {
        /// The solver's message.
        message: String,
    },
}

fn joint_name(j: usize) -> String {
    JOINT_NAMES.get(j).map_or_else(
        || format!("joint {}", j + 1),
        |n| format!("joint {} ({n})", j + 1),
    )
}

impl fmt::Display for ReachCause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReachCause::Unreachable { reason } => {
                write!(f, "the arm cannot reach the target: {reason}")
            }
            ReachCause::JointLimits {
                joint,
                value,
                lower,
                upper,
            } => write!(
                f,
                "{} would have to go to {value:.4} rad, outside its limits [{lower:.4}, {upper:.4}] rad",
                joint_name(*joint)
            ),
            ReachCause::Singular {
                kind,
                measure,
                threshold,
            } => write!(
                f,
                "the arm passes through a {kind}: {measure:.3e} is below {threshold:.3e}"
            ),
            ReachCause::AmbiguousPosition { control, variable } => write!(
                f,
                "the current position of `{control}` is unknown (`{variable}` is ambiguous before this step), so the motion cannot be planned without guessing"
            ),
            ReachCause::BranchFlip { from, to } => write!(
                f,
                "the inverse-kinematics solution changes branch within the primitive ({from} → {to})"
            ),
            ReachCause::Discontinuity { joint, jump, max } => write!(
                f,
                "{} jumps by {jump:.4} rad between consecutive samples of the straight line (at most {max:.4} rad allowed)",
                joint_name(*joint)
            ),
            ReachCause::PanelProximity { height, min } => write!(
                f,
                "the free motion brings the tool to {height:.4} m above the panel plane, below the {min:.4} m it must keep"
            ),
            ReachCause::Holding { control } => write!(
                f,
                "the arm is holding `{control}` pressed and cannot leave it for this step"
            ),
            ReachCause::NeverReleased { control } => write!(
                f,
                "`{control}` is pressed and held, and the plan never releases it"
            ),
            ReachCause::KnobRange {
                control,
                value,
                min,
                max,
            } => write!(
                f,
                "set-point {value} is beyond the scale of `{control}` [{min}, {max}]"
            ),
            ReachCause::MissingLayout { control } => {
                write!(f, "the layout has no entry for `{control}`")
            }
            ReachCause::Unsupported { message } => f.write_str(message),
            ReachCause::InvalidTarget { message } => write!(f, "invalid target: {message}"),
        }
    }
}

/// A plan step the arm cannot execute: tag `reach`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, thiserror::Error)]
#[error("{}", self.sentence())]
pub struct ReachViolation {
    /// 1-based step index (the IR run's numbering); 0 for the home
    /// configuration itself.
    pub index: usize,
    /// The step, printed.
    pub step: String,
    /// The target that fails (`contact`, `turn`, `view`, …).
    pub target: String,
    /// Where on the straight line to the target it fails (0 = start,
    /// 1 = the target), `None` for the target itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub along: Option<f64>,
    /// Why.
    pub cause: ReachCause,
}

impl ReachViolation {
    /// The tag the shield's report uses: `reach`.
    pub fn tag(&self) -> &'static str {
        REACH_TAG
    }

    fn sentence(&self) -> String {
        let at = match self.along {
            Some(s) => format!(
                " at {:.0} % of the straight line to `{}`",
                100.0 * s,
                self.target
            ),
            None => format!(", target `{}`", self.target),
        };
        if self.index == 0 {
            format!("[reach] home configuration{at}: {}", self.cause)
        } else {
            format!(
                "[reach] step {} `{}`{at}: {}",
                self.index, self.step, self.cause
            )
        }
    }
}

/// Every reach violation of a plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, thiserror::Error)]
#[error("{}", .0.iter().map(|v| v.to_string()).collect::<Vec<_>>().join("\n"))]
pub struct ReachViolations(pub Vec<ReachViolation>);

/// Thresholds of the reachability check.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReachLimits {
    /// Smallest |X₁| (metres) along straight-line moves.
    pub min_shoulder: f64,
    /// Smallest |sin q3| along straight-line moves.
    pub min_elbow: f64,
    /// Smallest |sin q5| along straight-line moves.
    pub min_wrist: f64,
    /// Smallest |det J| (m³) along straight-line moves.
    pub min_manipulability: f64,
    /// Sampling step of straight-line moves, metres.
    pub linear_step: f64,
    /// Sampling step of the orientation along straight-line moves, radians.
    pub angular_step: f64,
    /// Largest joint change between consecutive samples, radians.
    pub max_joint_step: f64,
    /// Samples of each free (joint-space) move checked for panel clearance.
    pub free_samples: usize,
    /// Free motion keeps the TCP and the flange this far (metres) above the
    /// highest control face.
    pub free_clearance: f64,
}

impl Default for ReachLimits {
    fn default() -> Self {
        ReachLimits {
            min_shoulder: 0.03,
            min_elbow: 0.10,
            min_wrist: 0.10,
            min_manipulability: 1e-4,
            linear_step: 0.005,
            angular_step: 0.035,
            max_joint_step: 0.25,
            free_samples: 32,
            free_clearance: 0.01,
        }
    }
}

/// The result of mapping a whole run: the waypoints of every step that
/// mapped, and every violation.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    /// The robot plan (the waypoints of violating steps are left out; the
    /// arm is taken to stay where it was).
    pub plan: RobotPlan,
    /// Every violation, in step order.
    pub violations: Vec<ReachViolation>,
}

/// Map a run to waypoints; the first violation is the error. Default
/// thresholds ([`ReachLimits::default`]); the arm's TCP is replaced by the
/// layout's tool.
///
/// The first violation is [`map_run`]'s first (the one with the smallest
/// step index), so the mapping stops as soon as no later step can come
/// before it: after the first violating step, once no button is held.
// The violation is the result of the check, built once per plan; boxing it
// would only complicate every caller.
#[allow(clippy::result_large_err)]
pub fn check_plan(arm: &Arm, layout: &Layout, run: &Run) -> Result<RobotPlan, ReachViolation> {
    let m = mapper_run(
        arm,
        layout,
        run,
        &ReachLimits::default(),
        Mode::First {
            before: usize::MAX,
            record: true,
        },
        true,
    );
    match m.violations.into_iter().next() {
        None => Ok(m.plan),
        Some(v) => Err(v),
    }
}

/// [`check_plan`]'s violation if its step index is below `before`, else
/// `None` (also when the plan maps), with the given thresholds: only the
/// steps that can decide that are mapped, and no robot plan is built. The
/// shield's fast path passes the earliest violation the other checks found
/// as `before`.
pub fn first_violation(
    arm: &Arm,
    layout: &Layout,
    run: &Run,
    limits: &ReachLimits,
    before: usize,
) -> Option<ReachViolation> {
    if before == 0 {
        return None;
    }
    let m = mapper_run(
        arm,
        layout,
        run,
        limits,
        Mode::First {
            before,
            record: false,
        },
        true,
    );
    m.violations.into_iter().next().filter(|v| v.index < before)
}

/// Map a run to waypoints; every violation is reported (after a violating
/// step the check goes on from where the arm was).
pub fn check_plan_all(arm: &Arm, layout: &Layout, run: &Run) -> Result<RobotPlan, ReachViolations> {
    let m = map_run(arm, layout, run, &ReachLimits::default());
    if m.violations.is_empty() {
        Ok(m.plan)
    } else {
        Err(ReachViolations(m.violations))
    }
}

/// Map a run to waypoints with the given thresholds.
///
/// A step's motion is a pure function of the joints it starts from and its
/// targets (the arm, layout and thresholds being fixed for the call), and
/// plans repeat the same targets from the same joints over and over: each
/// distinct (start joints, targets) pair, compared bit for bit, is solved
/// once per call and its waypoints (or its failure) reused.
pub fn map_run(arm: &Arm, layout: &Layout, run: &Run, limits: &ReachLimits) -> Mapping {
    mapper_run(arm, layout, run, limits, Mode::All, true)
}

/// [`map_run`] without the memo of solved steps: every step solved anew
/// (and every step mapped), as the mapping did before the memo. The
/// reference the tests compare [`map_run`], [`check_plan`] and
/// [`first_violation`] with; not for other use.
#[doc(hidden)]
pub fn map_run_unmemoized(arm: &Arm, layout: &Layout, run: &Run, limits: &ReachLimits) -> Mapping {
    mapper_run(arm, layout, run, limits, Mode::All, false)
}

/// Map `run` as `mode` says, with the layout's tool on the arm, solving
/// each distinct step once if `memo`.
fn mapper_run(
    arm: &Arm,
    layout: &Layout,
    run: &Run,
    limits: &ReachLimits,
    mode: Mode,
    memo: bool,
) -> Mapping {
    let arm = arm.with_tcp(*layout.tcp());
    let mapper = Mapper {
        arm: &arm,
        layout,
        limits,
        memo,
    };
    mapper.run(run, mode)
}

/// How much of a run to map.
#[derive(Clone, Copy, Debug)]
enum Mode {
    /// Every step, recorded, every violation.
    All,
    /// Stop once the first violation (the smallest index) is known, or
    /// once no violation can have an index below `before`; record the
    /// plan's steps and waypoints only if asked (the first violation is the
    /// only result then).
    First { before: usize, record: bool },
}

/// The most distinct steps a call memoises (1–2 KB each): when a new one
/// would exceed it, the memo starts afresh.
const MEMO_CAP: usize = 1 << 14;

/// A step's solved motion by its start joints and targets, bit for bit.
/// The waypoints are stored with step index 0.
type SolveMemo = std::collections::HashMap<
    SolveKey,
    Result<Vec<Waypoint>, Fail>,
    std::hash::BuildHasherDefault<WordHasher>,
>;

/// A fast hash of the memo's keys (they are made by this module, not by
/// users): a multiply-rotate per 64-bit word and a final avalanche.
/// Collisions only cost time: keys are compared in full.
#[derive(Default)]
struct WordHasher(u64);

impl std::hash::Hasher for WordHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }

    #[inline]
    fn write_u8(&mut self, x: u8) {
        self.write_u64(u64::from(x));
    }

    #[inline]
    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }

    #[inline]
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x517c_c1b7_2722_0a95);
    }

    #[inline]
    fn finish(&self) -> u64 {
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h
    }
}

/// Everything [`Mapper::solve`] reads of its arguments (the step index only
/// goes into the waypoints' `step_index`): the start joints and each
/// target's name, pose, kind and contact flag, as bit patterns. Held in
/// place (no allocation per step): steps have at most [`KEY_TARGETS`]
/// targets, a longer one is not memoised.
#[derive(PartialEq, Eq, Hash)]
struct SolveKey {
    q0: [u64; 6],
    targets: [Option<TargetKey>; KEY_TARGETS],
}

/// The most targets of a memoised step (every motion has at most four).
const KEY_TARGETS: usize = 4;

#[derive(PartialEq, Eq, Hash)]
struct TargetKey {
    name: &'static str,
    /// The rotation matrix (column-major) then the translation.
    pose: [u64; 12],
    /// 0 free, 1 linear, 2 turn with the angle's bits.
    kind: (u8, u64),
    contact: bool,
}

impl SolveKey {
    fn new(q0: &Joints, targets: &[Target]) -> Option<SolveKey> {
        if targets.len() > KEY_TARGETS {
            return None;
        }
        Some(SolveKey {
            q0: q0.map(f64::to_bits),
            targets: std::array::from_fn(|k| {
                targets.get(k).map(|t| {
                    let r = t.pose.rotation.matrix();
                    let p = &t.pose.translation.vector;
                    TargetKey {
                        name: t.name,
                        pose: std::array::from_fn(|k| {
                            if k < 9 { r[k] } else { p[k - 9] }.to_bits()
                        }),
                        kind: match t.kind {
                            Kind::Free => (0, 0),
                            Kind::Linear => (1, 0),
                            Kind::Turn(a) => (2, a.to_bits()),
                        },
                        contact: t.contact,
                    }
                })
            }),
        })
    }
}

/// What the tool does at one target.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// Joint-space move to the IK solution nearest the previous joints.
    Free,
    /// Straight line, sampled.
    Linear,
    /// Wrist-3 rotation by this angle (radians); the pose is checked.
    Turn(f64),
}

#[derive(Clone, Debug)]
struct Target {
    name: &'static str,
    pose: Pose,
    kind: Kind,
    contact: bool,
}

enum Hold {
    Keep,
    Start(ControlId),
    End,
}

struct StepMotion {
    targets: Vec<Target>,
    dwell: Option<f64>,
    note: Option<String>,
    hold: Hold,
}

impl StepMotion {
    fn none(note: impl Into<String>) -> StepMotion {
        StepMotion {
            targets: Vec::new(),
            dwell: None,
            note: Some(note.into()),
            hold: Hold::Keep,
        }
    }
}

type Fail = (&'static str, Option<f64>, ReachCause);

struct Mapper<'a> {
    arm: &'a Arm,
    layout: &'a Layout,
    limits: &'a ReachLimits,
    /// Whether solved steps are memoised ([`map_run_unmemoized`] does not).
    memo: bool,
}

impl Mapper<'_> {
    fn run(&self, run: &Run, mode: Mode) -> Mapping {
        let layout = self.layout;
        let (before, record, first_only) = match mode {
            Mode::All => (usize::MAX, true, false),
            Mode::First { before, record } => (before, record, true),
        };
        let mut plan = RobotPlan {
            panel: layout.panel_name().to_string(),
            model: self.arm.model(),
            tcp: layout.tcp_vector(),
            home: *layout.home(),
            steps: Vec::with_capacity(if record { run.len() } else { 0 }),
            waypoints: Vec::new(),
        };
        let mut violations = Vec::new();
        let mut q = *layout.home();
        if let Some(c) = limit_violation(self.arm.limits(), &q) {
            violations.push(ReachViolation {
                index: 0,
                step: String::new(),
                target: "home".into(),
                along: None,
                cause: c,
            });
            return Mapping { plan, violations };
        }
        let mut memo = SolveMemo::default();
        let mut scratch = None;
        let mut held: Option<(ControlId, usize)> = None;
        for (i, resolved) in run.steps().iter().enumerate() {
            let index = i + 1;
            // Later steps' violations have larger indices, and so has the
            // step of a hold that starts later; the one that can come first
            // is a button held now and never released, whose index is its
            // press's. So with no button held, the first violation is
            // known once one was found, and none below `before` can come.
            if first_only && held.is_none() && (!violations.is_empty() || index >= before) {
                break;
            }
            let step = &resolved.step;
            let state = run.state(i);
            let mut info = record.then(|| StepInfo {
                index,
                step: step.to_string(),
                primitive: step.primitive(),
                control: step.control().map(str::to_string),
                dwell: None,
                note: None,
            });
            let fail = |target: &str, along, cause| ReachViolation {
                index,
                step: step.to_string(),
                target: target.to_string(),
                along,
                cause,
            };
            let motion = match resolved.facts.control {
                None => self.targets(None, step, state, held.map(|h| h.0)),
                Some(cid) => match layout.control(cid) {
                    None => Err((
                        "approach",
                        None,
                        ReachCause::MissingLayout {
                            control: step.control().unwrap_or("").to_string(),
                        },
                    )),
                    Some(c) => self.targets(Some(c), step, state, held.map(|h| h.0)),
                },
            };
            let motion = match motion {
                Ok(m) => m,
                Err((t, along, cause)) => {
                    violations.push(fail(t, along, cause));
                    plan.steps.extend(info);
                    continue;
                }
            };
            if let Some(info) = &mut info {
                info.dwell = motion.dwell;
                info.note = motion.note.clone();
            }
            if let (Some((h, _)), Some(first)) = (held, motion.targets.first()) {
                let releasing = matches!(motion.hold, Hold::End);
                if !releasing {
                    let name = layout
                        .controls()
                        .iter()
                        .find(|c| c.control() == h)
                        .map_or_else(String::new, |c| c.id().to_string());
                    violations.push(fail(
                        first.name,
                        None,
                        ReachCause::Holding { control: name },
                    ));
                    plan.steps.extend(info);
                    continue;
                }
            }
            let owned;
            let solved = if self.memo {
                self.solve_memo(&mut memo, &q, &motion.targets, &mut scratch)
            } else {
                // The reference: every step solved anew.
                owned = self.solve(index, &q, &motion.targets);
                owned.as_deref()
            };
            match solved {
                Ok(wps) => {
                    if let Some(last) = wps.last() {
                        q = last.joints;
                    }
                    if record {
                        plan.waypoints.extend(wps.iter().map(|w| Waypoint {
                            step_index: index,
                            ..w.clone()
                        }));
                    }
                    match motion.hold {
                        Hold::Keep => {}
                        Hold::Start(c) => held = Some((c, index)),
                        Hold::End => held = None,
                    }
                }
                Err((t, along, cause)) => violations.push(fail(t, *along, cause.clone())),
            }
            plan.steps.extend(info);
        }
        if let Some((h, index)) = held {
            let name = layout
                .controls()
                .iter()
                .find(|c| c.control() == h)
                .map_or_else(String::new, |c| c.id().to_string());
            let step = run
                .step(index)
                .map_or_else(String::new, |s| s.step.to_string());
            violations.push(ReachViolation {
                index,
                step,
                target: "press".into(),
                along: None,
                cause: ReachCause::NeverReleased { control: name },
            });
            violations.sort_by_key(|v| v.index);
        }
        Mapping { plan, violations }
    }

    /// [`Mapper::solve`] through the memo: the waypoints (step index 0) or
    /// the failure of the step's targets from `q0`, solved once per
    /// distinct (`q0`, targets) bit pattern. `solve` reads nothing else
    /// that varies within a call (the arm, layout and thresholds are
    /// fixed; the IK is a pure function of the pose and seed), so a stored
    /// result is the one solving again would give.
    fn solve_memo<'m>(
        &self,
        memo: &'m mut SolveMemo,
        q0: &Joints,
        targets: &[Target],
        scratch: &'m mut Option<Result<Vec<Waypoint>, Fail>>,
    ) -> Result<&'m [Waypoint], &'m Fail> {
        let Some(key) = SolveKey::new(q0, targets) else {
            return scratch.insert(self.solve(0, q0, targets)).as_deref();
        };
        if memo.len() >= MEMO_CAP && !memo.contains_key(&key) {
            memo.clear();
        }
        memo.entry(key)
            .or_insert_with(|| self.solve(0, q0, targets))
            .as_deref()
    }

    /// The targets of one step.
    fn targets(
        &self,
        c: Option<&ControlLayout>,
        step: &Step,
        state: &[Value],
        held: Option<ControlId>,
    ) -> Result<StepMotion, Fail> {
        let unsupported =
            |m: String| Err(("approach", None, ReachCause::Unsupported { message: m }));
        let Some(c) = c else {
            return match step {
                Step::Wait { seconds } => Ok(StepMotion {
                    targets: Vec::new(),
                    dwell: Some(*seconds),
                    note: None,
                    hold: Hold::Keep,
                }),
                other => unsupported(format!("`{other}` names no control")),
            };
        };
        let l = self.layout;
        let n = *c.normal();
        let at = *c.at();
        let up = n * c.approach();
        let pose = |p: Vector3<f64>, roll: f64| l.tool_pose(c, &p, roll);
        let free = |name, p| Target {
            name,
            pose: p,
            kind: Kind::Free,
            contact: false,
        };
        let line = |name, p, contact| Target {
            name,
            pose: p,
            kind: Kind::Linear,
            contact,
        };
        let turn = |name, p, angle| Target {
            name,
            pose: p,
            kind: Kind::Turn(angle),
            contact: true,
        };
        let moving = |targets: Vec<Target>, hold| StepMotion {
            targets,
            dwell: None,
            note: None,
            hold,
        };
        match (c.geometry(), step) {
            (Geometry::View { offset }, Step::Observe { .. } | Step::SafetyCheck { .. }) => Ok(
                moving(vec![free("view", l.view_pose(c, offset))], Hold::Keep),
            ),
            (Geometry::Button { press, hold, twist }, Step::ControlTrigger { action, .. }) => {
                let face = pose(at, 0.0);
                let pressed = pose(at - n * *press, 0.0);
                let above = pose(at + up, 0.0);
                let is_held = held == Some(c.control());
                match action {
                    TriggerAction::Press | TriggerAction::Toggle => {
                        if is_held {
                            return Ok(StepMotion::none(format!(
                                "`{}` is already held down",
                                c.id()
                            )));
                        }
                        let mut t = vec![
                            free("approach", above),
                            line("contact", face, true),
                            line("press", pressed, true),
                        ];
                        if *hold && *action == TriggerAction::Press {
                            return Ok(moving(t, Hold::Start(c.control())));
                        }
                        t.push(line("retreat", above, false));
                        Ok(moving(t, Hold::Keep))
                    }
                    TriggerAction::Release => {
                        if *hold {
                            if !is_held {
                                return Ok(StepMotion::none(format!(
                                    "`{}` is not held: nothing to release",
                                    c.id()
                                )));
                            }
                            return Ok(moving(
                                vec![line("release", face, true), line("retreat", above, false)],
                                Hold::End,
                            ));
                        }
                        match twist {
                            Some(tw) => {
                                let latched = at - n * *press;
                                Ok(moving(
                                    vec![
                                        free("approach", above),
                                        line("grip", pose(latched, 0.0), true),
                                        turn("twist", pose(latched, -*tw), -*tw),
                                        line("retreat", pose(at + up, -*tw), false),
                                    ],
                                    Hold::Keep,
                                ))
                            }
                            None => Ok(StepMotion::none(format!(
                                "`{}` is a momentary button: a release needs no motion",
                                c.id()
                            ))),
                        }
                    }
                }
            }
            (
                Geometry::Selector { angles, source },
                Step::Selector { position, .. } | Step::ModeSwitch { mode: position, .. },
            ) => {
                let Some(t) = c.positions().iter().position(|p| p == position) else {
                    return unsupported(format!("`{position}` is not a position of `{}`", c.id()));
                };
                let Some(cur) = source.current(state) else {
                    return Err((
                        "grip",
                        None,
                        ReachCause::AmbiguousPosition {
                            control: c.id().to_string(),
                            variable: source.name().to_string(),
                        },
                    ));
                };
                if t == cur {
                    return Ok(StepMotion::none(format!(
                        "`{}` is at {position} already",
                        c.id()
                    )));
                }
                let (from, to) = (angles[cur], angles[t]);
                Ok(moving(
                    vec![
                        free("approach", pose(at + up, -from)),
                        line("grip", pose(at, -from), true),
                        turn("turn", pose(at, -to), -(to - from)),
                        line("retreat", pose(at + up, -to), false),
                    ],
                    Hold::Keep,
                ))
            }
            (Geometry::Toggle { throw, travel, .. }, Step::ModeSwitch { mode, .. }) => {
                let Some(t) = c.positions().iter().position(|p| p == mode) else {
                    return unsupported(format!("`{mode}` is not a position of `{}`", c.id()));
                };
                Ok(moving(self.sweep(c, *throw, *travel, t), Hold::Keep))
            }
            (
                Geometry::Toggle {
                    throw,
                    travel,
                    source,
                },
                Step::ControlTrigger {
                    action: TriggerAction::Toggle,
                    ..
                },
            ) => {
                let Some(source) = source else {
                    return unsupported(format!(
                        "the position of toggle `{}` cannot be read from the model",
                        c.id()
                    ));
                };
                let Some(cur) = source.current(state) else {
                    return Err((
                        "contact",
                        None,
                        ReachCause::AmbiguousPosition {
                            control: c.id().to_string(),
                            variable: source.name().to_string(),
                        },
                    ));
                };
                Ok(moving(
                    self.sweep(c, *throw, *travel, 1 - cur.min(1)),
                    Hold::Keep,
                ))
            }
            (Geometry::Knob(k), Step::SetPoint { value, .. }) => {
                let delta = match k {
                    KnobGeometry::Turn { turn } => *turn,
                    KnobGeometry::Absolute {
                        zero,
                        per_unit,
                        tolerance,
                        variable,
                        name,
                        min,
                        max,
                    } => {
                        if !(*min <= *value && *value <= *max) {
                            return Err((
                                "turn",
                                None,
                                ReachCause::KnobRange {
                                    control: c.id().to_string(),
                                    value: *value,
                                    min: *min,
                                    max: *max,
                                },
                            ));
                        }
                        let ambiguous = || {
                            (
                                "grip",
                                None,
                                ReachCause::AmbiguousPosition {
                                    control: c.id().to_string(),
                                    variable: name.clone(),
                                },
                            )
                        };
                        let current = match state.get(variable.index()) {
                            Some(Value::Num { lo, hi })
                                if (hi - lo) * per_unit.abs() <= *tolerance =>
                            {
                                0.5 * (lo + hi)
                            }
                            _ => return Err(ambiguous()),
                        };
                        let from = zero + current * per_unit;
                        let to = zero + value * per_unit;
                        to - from
                    }
                };
                // A round knob is gripped anywhere: centre the wrist turn on
                // the neutral grasp (the tool turns by −Δ while the knob turns
                // by Δ).
                if delta.abs() < 1e-9 {
                    return Ok(StepMotion::none(format!(
                        "`{}` is at {value} already",
                        c.id()
                    )));
                }
                let (r0, r1) = (0.5 * delta, -0.5 * delta);
                Ok(moving(
                    vec![
                        free("approach", pose(at + up, r0)),
                        line("grip", pose(at, r0), true),
                        turn("turn", pose(at, r1), -delta),
                        line("retreat", pose(at + up, r1), false),
                    ],
                    Hold::Keep,
                ))
            }
            (g, s) => unsupported(format!(
                "`{}` has no motion for a {} laid out as {}",
                s,
                c.kind().name(),
                match g {
                    Geometry::Button { .. } => "a button",
                    Geometry::Selector { .. } => "a selector",
                    Geometry::Toggle { .. } => "a toggle",
                    Geometry::Knob(_) => "a knob",
                    Geometry::View { .. } => "an indicator",
                }
            )),
        }
    }

    /// A toggle thrown to position `t`: land beside the lever on the side
    /// away from `t` (where the lever is unless it is at `t` already),
    /// push it to `t`'s end of its travel, lift off. The motion does not
    /// depend on where the lever is.
    fn sweep(&self, c: &ControlLayout, throw: Vector3<f64>, travel: f64, t: usize) -> Vec<Target> {
        let l = self.layout;
        let n = *c.normal();
        let at = *c.at();
        let toward = if t == 1 { throw } else { -throw };
        let start = at - toward * (0.5 * travel + TOGGLE_CLEARANCE);
        let end = at + toward * (0.5 * travel);
        let up = n * c.approach();
        vec![
            Target {
                name: "approach",
                pose: l.tool_pose(c, &(start + up), 0.0),
                kind: Kind::Free,
                contact: false,
            },
            Target {
                name: "contact",
                pose: l.tool_pose(c, &start, 0.0),
                kind: Kind::Linear,
                contact: true,
            },
            Target {
                name: "throw",
                pose: l.tool_pose(c, &end, 0.0),
                kind: Kind::Linear,
                contact: true,
            },
            Target {
                name: "retreat",
                pose: l.tool_pose(c, &(end + up), 0.0),
                kind: Kind::Linear,
                contact: false,
            },
        ]
    }

    /// Solve a step's targets from `q0`.
    fn solve(&self, index: usize, q0: &Joints, targets: &[Target]) -> Result<Vec<Waypoint>, Fail> {
        let mut out: Vec<Waypoint> = Vec::with_capacity(targets.len());
        let mut q = *q0;
        let mut branch: Option<Branch> = None;
        for t in targets {
            let mut kind = t.kind;
            let next = match t.kind {
                Kind::Free => {
                    let sol = self.ik(&t.pose, &q).map_err(|c| (t.name, None, c))?;
                    self.flags(&sol).map_err(|c| (t.name, None, c))?;
                    match self.free_path(&q, &sol.joints) {
                        Ok(()) => sol.joints,
                        Err((s, c)) => {
                            // Joint interpolation sweeps too close to the
                            // panel: move in a straight line instead (which
                            // keeps the tool between two poses that clear
                            // it), if that is feasible.
                            match self.linear(&q, &t.pose, branch) {
                                Ok(end) if self.straight_clears(&q, &t.pose) => {
                                    kind = Kind::Linear;
                                    end
                                }
                                _ => return Err((t.name, Some(s), c)),
                            }
                        }
                    }
                }
                Kind::Linear => self
                    .linear(&q, &t.pose, branch)
                    .map_err(|(s, c)| (t.name, s, c))?,
                Kind::Turn(angle) => {
                    let mut next = q;
                    next[5] += angle;
                    if let Some(c) = limit_violation(self.arm.limits(), &next) {
                        return Err((t.name, None, c));
                    }
                    let e = pose_error(&self.arm.fk(&next), &t.pose);
                    if e.position > 1e-9 || e.rotation > 1e-9 {
                        return Err((
                            t.name,
                            None,
                            ReachCause::InvalidTarget {
                                message: format!(
                                    "the turn is not a wrist-3 rotation about the tool axis (off by {:.2e} m, {:.2e} rad)",
                                    e.position, e.rotation
                                ),
                            },
                        ));
                    }
                    next
                }
            };
            let b = Branch::of(self.arm, &next);
            match branch {
                None => branch = Some(b),
                Some(from) if from.flips_to(&b) => {
                    return Err((t.name, None, ReachCause::BranchFlip { from, to: b }));
                }
                Some(_) => {}
            }
            q = next;
            out.push(Waypoint {
                step_index: index,
                target_name: t.name.to_string(),
                pose: pose_to_vector(&t.pose),
                joints: q,
                motion: match kind {
                    Kind::Free | Kind::Turn(_) => Motion::MoveJ,
                    Kind::Linear => Motion::MoveL,
                },
                contact: t.contact,
            });
        }
        Ok(out)
    }

    /// The IK solution nearest `seed`.
    fn ik(&self, pose: &Pose, seed: &Joints) -> Result<crate::ik::Solution, ReachCause> {
        match self.arm.ik(pose, seed) {
            Ok(s) => Ok(*s.selected()),
            Err(IkError::Unreachable {
                reason: reason @ UnreachableReason::JointLimits { .. },
            }) => Err(self
                .which_limit(pose, seed)
                .unwrap_or(ReachCause::Unreachable { reason })),
            Err(IkError::Unreachable { reason }) => Err(ReachCause::Unreachable { reason }),
            Err(e) => Err(ReachCause::InvalidTarget {
                message: e.to_string(),
            }),
        }
    }

    /// Which joint keeps the nearest branch out of the limits.
    fn which_limit(&self, pose: &Pose, seed: &Joints) -> Option<ReachCause> {
        let wide = JointLimits {
            lower: [-4.0 * std::f64::consts::PI; 6],
            upper: [4.0 * std::f64::consts::PI; 6],
            velocity: self.arm.limits().velocity,
        };
        let free = self.arm.with_limits(wide).ok()?;
        let sols = free.ik(pose, seed).ok()?;
        limit_violation(self.arm.limits(), &sols.selected().joints)
    }

    /// Exact singularities the solver flagged.
    fn flags(&self, s: &crate::ik::Solution) -> Result<(), ReachCause> {
        let m = self.arm.singularity_measures(&s.joints);
        let (kind, measure, threshold) = if s.singular.wrist {
            (SingularKind::Wrist, m.wrist, WRIST_SINGULAR)
        } else if s.singular.elbow {
            (SingularKind::Elbow, m.elbow, BRANCH_COINCIDENT)
        } else if s.singular.shoulder {
            (SingularKind::Shoulder, m.shoulder, BRANCH_COINCIDENT)
        } else {
            return Ok(());
        };
        Err(ReachCause::Singular {
            kind,
            measure,
            threshold,
        })
    }

    /// Margins from the singularities at `q`.
    fn margins(&self, q: &Joints) -> Result<(), ReachCause> {
        let l = self.limits;
        let m = self.arm.singularity_measures(q);
        for (kind, measure, threshold) in [
            (SingularKind::Wrist, m.wrist, l.min_wrist),
            (SingularKind::Elbow, m.elbow, l.min_elbow),
            (SingularKind::Shoulder, m.shoulder, l.min_shoulder),
        ] {
            if measure < threshold {
                return Err(ReachCause::Singular {
                    kind,
                    measure,
                    threshold,
                });
            }
        }
        let w = self.arm.manipulability(q);
        if w < l.min_manipulability {
            return Err(ReachCause::Singular {
                kind: SingularKind::Manipulability,
                measure: w,
                threshold: l.min_manipulability,
            });
        }
        Ok(())
    }

    /// A joint-space move from `a` to `b`: the TCP and the flange stay above
    /// the highest control face plus the clearance.
    fn free_path(&self, a: &Joints, b: &Joints) -> Result<(), (f64, ReachCause)> {
        let min = self.layout.top() + self.limits.free_clearance;
        let inv = self.layout.panel_pose().inverse();
        let n = self.limits.free_samples.max(1);
        for k in 1..=n {
            let s = k as f64 / n as f64;
            let q: Joints = std::array::from_fn(|j| a[j] + s * (b[j] - a[j]));
            let flange = self.arm.fk_flange(&q);
            let tcp = self.arm.tcp().apply(&flange);
            for p in [tcp.translation.vector, flange.translation.vector] {
                let h = (inv * nalgebra::Point3::from(p)).z;
                if h < min {
                    return Err((s, ReachCause::PanelProximity { height: h, min }));
                }
            }
        }
        Ok(())
    }

    /// Whether the straight line from the TCP pose at `q0` to `target` keeps
    /// the TCP and the flange above the free-motion clearance (checked at
    /// `free_samples` points along it).
    fn straight_clears(&self, q0: &Joints, target: &Pose) -> bool {
        let min = self.layout.top() + self.limits.free_clearance;
        let inv = self.layout.panel_pose().inverse();
        let start = self.arm.fk(q0);
        let offset = self.arm.tcp().offset().inverse();
        let rel = rotvec_from_rotation(&(start.rotation.inverse() * target.rotation));
        let dp = target.translation.vector - start.translation.vector;
        let n = self.limits.free_samples.max(1);
        (0..=n).all(|k| {
            let s = k as f64 / n as f64;
            let r = start.rotation * rotation_from_rotvec(&(rel * s));
            let tcp = pose_from_parts(start.translation.vector + dp * s, *r.matrix());
            let flange = tcp * offset;
            [tcp.translation.vector, flange.translation.vector]
                .iter()
                .all(|p| (inv * nalgebra::Point3::from(*p)).z >= min)
        })
    }

    /// A straight line from the TCP pose at `q0` to `target`, sampled; each
    /// sample solved from the previous one. Returns the joints at the
    /// target.
    fn linear(
        &self,
        q0: &Joints,
        target: &Pose,
        branch: Option<Branch>,
    ) -> Result<Joints, (Option<f64>, ReachCause)> {
        let l = self.limits;
        let start = self.arm.fk(q0);
        let dp = target.translation.vector - start.translation.vector;
        let rel = rotvec_from_rotation(&(start.rotation.inverse() * target.rotation));
        let steps = ((dp.norm() / l.linear_step).ceil())
            .max((rel.norm() / l.angular_step).ceil())
            .max(1.0);
        let n = if steps.is_finite() && steps < 1e6 {
            steps as usize
        } else {
            1
        };
        let branch = branch.unwrap_or_else(|| Branch::of(self.arm, q0));
        self.margins(q0).map_err(|c| (Some(0.0), c))?;
        let mut q = *q0;
        for k in 1..=n {
            let s = k as f64 / n as f64;
            let pose = if k == n {
                *target
            } else {
                let r = start.rotation * rotation_from_rotvec(&(rel * s));
                pose_from_parts(start.translation.vector + dp * s, *r.matrix())
            };
            let along = if k == n { None } else { Some(s) };
            let sol = self.ik(&pose, &q).map_err(|c| (along, c))?;
            self.flags(&sol).map_err(|c| (along, c))?;
            for (j, (a, b)) in sol.joints.iter().zip(&q).enumerate() {
                let jump = (a - b).abs();
                if jump > l.max_joint_step {
                    return Err((
                        along,
                        ReachCause::Discontinuity {
                            joint: j,
                            jump,
                            max: l.max_joint_step,
                        },
                    ));
                }
            }
            let b = Branch::of(self.arm, &sol.joints);
            if branch.flips_to(&b) {
                return Err((
                    along,
                    ReachCause::BranchFlip {
                        from: branch,
                        to: b,
                    },
                ));
            }
            self.margins(&sol.joints).map_err(|c| (along, c))?;
            q = sol.joints;
        }
        Ok(q)
    }
}

/// The first joint of `q` outside `limits`.
fn limit_violation(limits: &JointLimits, q: &Joints) -> Option<ReachCause> {
    (0..6)
        .find(|&j| !(limits.lower[j] <= q[j] && q[j] <= limits.upper[j]))
        .map(|j| ReachCause::JointLimits {
            joint: j,
            value: q[j],
            lower: limits.lower[j],
            upper: limits.upper[j],
        })
}
