//! The configured arm: forward kinematics, closed-form inverse kinematics
//! with verification, singularity measures.

use std::f64::consts::{FRAC_1_SQRT_2, PI, TAU};

use nalgebra::{Matrix6, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::fk;
use crate::model::{ArmModel, ArmModelError, DhParams, JointLimits, Joints};
use crate::pose::{
    InvalidPose, Pose, PoseError, Tcp, pose_from_parts, rotvec_from_rotation, validate_pose,
};
use crate::trig::{
    atan2, atan2_batch, ceil_small, floor_small, round_small, sin_cos, sin_cos_batch,
};

/// Every returned IK solution reproduces the target within this distance
/// (metres) and this angle (radians); candidates that do not are dropped.
pub const ACCEPT_TOLERANCE: f64 = 1e-10;

/// Residual (metres or radians) above which a candidate is polished with
/// Newton steps before acceptance. The closed form is usually at 1e-15.
pub const REFINE_ABOVE: f64 = 1e-13;

/// |sin q5| below which the wrist is treated as singular: joints 4 and 6
/// turn about the same axis, only q4 ± q6 is determined, and q6 is taken
/// from the seed. At this threshold the rotation error this causes is at
/// most 2·1e-12 rad, below [`ACCEPT_TOLERANCE`].
pub const WRIST_SINGULAR: f64 = 1e-12;

/// Near the wrist singularity, q2 + q3 + q4 and q6 trade off almost freely:
/// moving q234 by Δ (and q6 by ∓Δ) turns the flange by only |sin q5|·|Δ|.
/// A branch whose elbow cannot reach the wrist point is retried with q234
/// moved to the nearest reachable value when this rotation bound stays
/// within `WRIST_TRADE_BUDGET` radians. This is what makes the wrist-singular
/// family complete: the seed's q6 may put the elbow out of reach while
/// other q6 values reach.
pub const WRIST_TRADE_BUDGET: f64 = 4e-12;

/// Branch pairs closer than this (|X₁| in metres for the shoulder, |sin q3|
/// for the elbow) are merged into the singular configuration (X₁ = 0,
/// sin q3 = 0) and reported in [`Singularities`]. Rounding alone leaves
/// ~1e-8 here (both are square roots of a difference that should vanish);
/// merging moves the reproduced position by at most X₁²/(2|d4|) ≈ 4e-14 m
/// for the shoulder and |a2·a3|·sin²q3/(2ρ) ≈ 1e-15 m for the elbow, and
/// the verification still checks the result.
pub const BRANCH_COINCIDENT: f64 = 1e-7;

/// Targets this far (metres) beyond a reach boundary are still solved at
/// the boundary; the verification then decides whether the pose is
/// reproduced. Farther targets are unreachable outright.
pub const REACH_SLACK: f64 = 1e-9;

/// Two solutions whose joints all agree within this (radians, modulo 2π)
/// are one solution.
pub const DUPLICATE_TOLERANCE: f64 = 1e-9;

/// Singular configurations of one IK solution.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Singularities {
    /// The wrist point lies on the shoulder axis line: the two q1 branches
    /// coincide (|X₁| ≤ [`BRANCH_COINCIDENT`], merged into one).
    pub shoulder: bool,
    /// The arm is fully stretched or folded: the two elbow branches
    /// coincide (|sin q3| ≤ [`BRANCH_COINCIDENT`], merged into one with
    /// q3 = 0 or ±π).
    pub elbow: bool,
    /// |sin q5| < [`WRIST_SINGULAR`]: q6 was taken from the seed.
    pub wrist: bool,
}

impl Singularities {
    /// Whether any singularity is present.
    pub fn any(&self) -> bool {
        self.shoulder || self.elbow || self.wrist
    }
}

/// Distances of a configuration from the three singularities, for margins.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SingularityMeasures {
    /// |X₁|: horizontal distance (metres, in the arm plane) of the wrist
    /// point from the shoulder axis line.
    pub shoulder: f64,
    /// |sin q3|.
    pub elbow: f64,
    /// |sin q5|.
    pub wrist: f64,
}

/// One verified inverse-kinematics solution.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// The joint angles, within the arm's limits.
    pub joints: Joints,
    /// Which singularities the solution is at.
    pub singular: Singularities,
    /// The verified residual between the forward kinematics of
    /// [`Solution::joints`] and the target (both components at most
    /// [`ACCEPT_TOLERANCE`]).
    pub error: PoseError,
}

/// The solutions for one target, nearest to the seed first.
#[derive(Clone, Copy, Debug)]
pub struct IkSolutions {
    items: [Solution; 8],
    len: usize,
    out_of_limits: usize,
}

impl IkSolutions {
    /// The solutions, sorted by weighted distance to the seed (nearest
    /// first). Never empty.
    pub fn as_slice(&self) -> &[Solution] {
        &self.items[..self.len]
    }

    /// The solution nearest to the seed.
    pub fn selected(&self) -> &Solution {
        &self.items[0]
    }

    /// Number of solutions (1 to 8).
    #[allow(clippy::len_without_is_empty)]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Iterate over the solutions, nearest first.
    pub fn iter(&self) -> std::slice::Iter<'_, Solution> {
        self.as_slice().iter()
    }

    /// Branches that reproduce the target but have no representation within
    /// the joint limits (dropped from the solutions).
    pub fn out_of_limits(&self) -> usize {
        self.out_of_limits
    }
}

impl<'a> IntoIterator for &'a IkSolutions {
    type Item = &'a Solution;
    type IntoIter = std::slice::Iter<'a, Solution>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

/// Why a target has no solution.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, thiserror::Error)]
#[non_exhaustive]
pub enum UnreachableReason {
    /// The wrist point (flange origin minus d6 along the tool axis) is
    /// closer to the base z axis than the shoulder offset d4 allows.
    #[error(
        "the wrist point is {distance:.6} m from the base z axis, inside the shoulder offset radius {radius:.6} m"
    )]
    WristNearBaseAxis {
        /// Distance of the wrist point from the base z axis.
        distance: f64,
        /// |d4|.
        radius: f64,
    },
    /// For every shoulder and wrist branch, the distance the upper arm and
    /// forearm must span lies outside `[min, max]`; `distance` is the
    /// branch that came closest.
    #[error("the elbow must span {distance:.6} m, outside its reach [{min:.6}, {max:.6}] m")]
    OutOfReach {
        /// The span required by the closest branch.
        distance: f64,
        /// ||a2| − |a3||.
        min: f64,
        /// |a2| + |a3|.
        max: f64,
    },
    /// Branches reproduce the pose, but none has a representation within
    /// the joint limits.
    #[error("{branches} solution branch(es) exist but none is within the joint limits")]
    JointLimits {
        /// How many branches were dropped.
        branches: usize,
    },
    /// Candidates were computed but none reproduced the target within
    /// [`ACCEPT_TOLERANCE`] (the target lies on a reach boundary within
    /// [`REACH_SLACK`], or numerical trouble); the best residual is given.
    #[error("no candidate reproduces the pose (best residual {position:e} m, {rotation:e} rad)")]
    NotReproduced {
        /// Best position residual.
        position: f64,
        /// Best rotation residual.
        rotation: f64,
    },
}

/// Inverse kinematics failed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// The target is not a rigid transform.
    #[error("invalid target pose: {0}")]
    InvalidTarget(#[from] InvalidPose),
    /// A seed joint is NaN or infinite.
    #[error("seed joint {joint} is not finite ({value})")]
    NonFiniteSeed {
        /// Joint index, 0-based.
        joint: usize,
        /// The value.
        value: f64,
    },
    /// No configuration within the limits reaches the target.
    #[error("unreachable: {reason}")]
    Unreachable {
        /// Why.
        reason: UnreachableReason,
    },
}

/// A configured UR arm: DH parameters, joint limits, tool offset and the
/// joint weights used to pick the solution nearest to the seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arm {
    model: Option<ArmModel>,
    dh: DhParams,
    limits: JointLimits,
    tcp: Tcp,
    weights: Joints,
}

impl Arm {
    /// The arm with the model's published parameters and limits, no tool
    /// offset, and the default weights (see [`Arm::with_weights`]).
    pub fn new(model: ArmModel) -> Arm {
        let limits = model.limits();
        Arm {
            model: Some(model),
            dh: model.dh(),
            limits,
            tcp: Tcp::identity(),
            weights: default_weights(&limits),
        }
    }

    /// An arm with other DH lengths (e.g. a different UR size) and limits.
    pub fn from_dh(dh: DhParams, limits: JointLimits) -> Result<Arm, ArmModelError> {
        dh.validate()?;
        limits.validate()?;
        Ok(Arm {
            model: None,
            dh,
            limits,
            tcp: Tcp::identity(),
            weights: default_weights(&limits),
        })
    }

    /// Set the tool centre point: [`Arm::fk`] then returns the TCP pose and
    /// [`Arm::ik`] solves for it.
    pub fn with_tcp(mut self, tcp: Tcp) -> Arm {
        self.tcp = tcp;
        self
    }

    /// Replace the joint limits (weights are kept).
    pub fn with_limits(mut self, limits: JointLimits) -> Result<Arm, ArmModelError> {
        limits.validate()?;
        self.limits = limits;
        Ok(self)
    }

    /// Set the weights of the seed distance `√Σ (wⱼ·Δqⱼ)²` that orders the
    /// solutions. The default is `wⱼ = 1 / vmaxⱼ`, so the distance is the
    /// root sum of squares of the times each joint needs at full speed
    /// (the UR3's wrists count half as much as its base joints).
    pub fn with_weights(mut self, weights: Joints) -> Result<Arm, ArmModelError> {
        for (joint, &value) in weights.iter().enumerate() {
            if !(value.is_finite() && value > 0.0) {
                return Err(ArmModelError::Weight { joint, value });
            }
        }
        self.weights = weights;
        Ok(self)
    }

    /// The model, if the arm was built from one.
    pub fn model(&self) -> Option<ArmModel> {
        self.model
    }

    /// The DH lengths.
    pub fn dh(&self) -> &DhParams {
        &self.dh
    }

    /// The joint limits.
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// The tool centre point.
    pub fn tcp(&self) -> &Tcp {
        &self.tcp
    }

    /// The distance weights.
    pub fn weights(&self) -> &Joints {
        &self.weights
    }

    /// The weighted joint-space distance `√Σ (wⱼ·(aⱼ − bⱼ))²` (no 2π
    /// wrapping: representations differ in how far the joints travel).
    pub fn distance(&self, a: &Joints, b: &Joints) -> f64 {
        (0..6)
            .map(|j| {
                let d = self.weights[j] * (a[j] - b[j]);
                d * d
            })
            .sum::<f64>()
            .sqrt()
    }

    /// The TCP pose (the flange pose if no TCP is set) in the controller's
    /// base frame. Non-finite joints give a non-finite pose.
    #[inline]
    pub fn fk(&self, q: &Joints) -> Pose {
        self.tcp.apply(&fk::flange_pose(&self.dh, q))
    }

    /// The flange pose (DH frame 6, `tool0`) in the controller's base frame.
    #[inline]
    pub fn fk_flange(&self, q: &Joints) -> Pose {
        fk::flange_pose(&self.dh, q)
    }

    /// The geometric Jacobian of the TCP (rows: linear then angular
    /// velocity, in the base frame).
    pub fn jacobian(&self, q: &Joints) -> Matrix6<f64> {
        let tip = self.fk(q).translation.vector;
        fk::jacobian(&self.dh, q, &tip)
    }

    /// [`Arm::distance`] squared (the same order, no square root).
    #[inline]
    fn distance_squared(&self, a: &Joints, b: &Joints) -> f64 {
        let mut sum = 0.0;
        for j in 0..6 {
            let d = self.weights[j] * (a[j] - b[j]);
            sum += d * d;
        }
        sum
    }

    /// How far `q` is from each singularity.
    pub fn singularity_measures(&self, q: &Joints) -> SingularityMeasures {
        let dh = &self.dh;
        let q23 = q[1] + q[2];
        let x1 = dh.a2 * q[1].cos() + dh.a3 * q23.cos() + dh.d5 * (q23 + q[3]).sin();
        SingularityMeasures {
            shoulder: x1.abs(),
            elbow: q[2].sin().abs(),
            wrist: q[4].sin().abs(),
        }
    }

    /// |det J|, the volume of the Jacobian (m³; the same for any point on
    /// the tool, since moving the reference point multiplies J by a matrix
    /// of determinant 1), in closed form: for the UR geometry it factors as
    /// `|a2·a3·sin q3·sin q5·X₁|` with X₁ the shoulder measure of
    /// [`Arm::singularity_measures`], so it vanishes exactly at the three
    /// singularities. The test `manipulability_is_the_jacobian_determinant`
    /// checks it against the determinant of [`Arm::jacobian`].
    pub fn manipulability(&self, q: &Joints) -> f64 {
        let m = self.singularity_measures(q);
        (self.dh.a2 * self.dh.a3).abs() * m.elbow * m.wrist * m.shoulder
    }

    /// Every solution for a TCP target pose given in the controller's base
    /// frame (see [`Arm::ik_flange`], which this calls after removing the
    /// TCP offset; the verification is done on the TCP pose itself).
    pub fn ik(&self, target: &Pose, seed: &Joints) -> Result<IkSolutions, IkError> {
        validate_pose(target)?;
        let flange = self.tcp.remove(target);
        self.solve(&flange, target, seed)
    }

    /// Every solution (up to 8) for a flange pose (DH frame 6 in the
    /// controller's base frame).
    ///
    /// Each solution is within the joint limits, reproduces the target to
    /// [`ACCEPT_TOLERANCE`] (checked by forward kinematics of the returned
    /// joints), and is given in its representation (modulo 2π per joint)
    /// nearest to the seed; the solutions are sorted by [`Arm::distance`] to
    /// the seed. At a wrist singularity q6 is the seed's (unless that puts
    /// the elbow out of reach: then the nearest q6 that reaches, see
    /// [`WRIST_TRADE_BUDGET`]). An empty result is an error saying why.
    pub fn ik_flange(&self, target: &Pose, seed: &Joints) -> Result<IkSolutions, IkError> {
        validate_pose(target)?;
        // Verify against the flange itself: solve as an arm without a TCP.
        let bare = self.with_tcp(Tcp::identity());
        bare.solve(target, target, seed)
    }

    /// The closed form. `flange` is the flange target, `goal` the pose the
    /// forward kinematics must reproduce (the TCP target).
    ///
    /// Three stages: every branch's sines, cosines and arctangent arguments
    /// (algebraic, no angle is needed yet); all arctangents in one batch;
    /// then the candidates, each placed within the limits, verified and
    /// collected.
    fn solve(&self, flange: &Pose, goal: &Pose, seed: &Joints) -> Result<IkSolutions, IkError> {
        if let Some((joint, &value)) = seed.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(IkError::NonFiniteSeed { joint, value });
        }
        let DhParams {
            d1,
            a2,
            a3,
            d4,
            d5,
            d6,
        } = self.dh;
        let m = flange.rotation.matrix();
        let (nx, ny, nz) = (m[(0, 0)], m[(1, 0)], m[(2, 0)]);
        let (ox, oy, oz) = (m[(0, 1)], m[(1, 1)], m[(2, 1)]);
        let (ax, ay, az) = (m[(0, 2)], m[(1, 2)], m[(2, 2)]);
        let p = flange.translation.vector;
        // Wrist point: origin of frames 4 and 5 shifted along z4 by d5.
        let (px, py, pz) = (p.x - d6 * ax, p.y - d6 * ay, p.z - d6 * az);

        let mut out = Collector::new(self, goal, seed);

        // Joint 1: (px, py) = Rz(q1)·(X₁, −d4), so X₁ = ±√(r² − d4²).
        let r = (px * px + py * py).sqrt();
        let radius = d4.abs();
        let mut disc = (r - radius) * (r + radius);
        if disc < 0.0 {
            if r < radius - REACH_SLACK {
                return Err(IkError::Unreachable {
                    reason: UnreachableReason::WristNearBaseAxis {
                        distance: r,
                        radius,
                    },
                });
            }
            disc = 0.0;
        }
        let mut x1_abs = disc.sqrt();
        let shoulder = x1_abs <= BRANCH_COINCIDENT;
        if shoulder {
            x1_abs = 0.0;
        }
        let reach_max = (a2 + a3).abs();
        let reach_min = (a2 - a3).abs();
        let inv_elbow_den = 1.0 / (2.0 * a2 * a3);

        // Arctangent arguments: slots 4b..4b+4 hold q1, q5 (positive
        // branch), q6 and q2 + q3 + q4 (both of the first wrist branch) of
        // shoulder branch b; slots 8 + 3w.. hold q3 (positive branch), γ and
        // β (positive branch) of wrist record w = 2b + wrist branch. The
        // second wrist branch's q6 and q234 are the first's plus π. Unused
        // slots stay at atan2(0, 1).
        let mut ys = [0.0; ATAN_SLOTS];
        let mut xs = [1.0; ATAN_SLOTS];
        let mut shoulders: [Option<ShoulderBranch>; 2] = [None; 2];
        let mut wrists: [Option<WristBranch>; 4] = [None; 4];
        // Squared reach bounds with the slack, for the square-root-free
        // reach tests.
        let reach_max_slack2 = (reach_max + REACH_SLACK) * (reach_max + REACH_SLACK);
        let reach_min_slack2 = (reach_min - REACH_SLACK).max(0.0).powi(2);

        for (b, x1) in [x1_abs, -x1_abs].into_iter().enumerate() {
            if b == 1 && x1_abs == 0.0 {
                break;
            }
            let cn = x1 * px - d4 * py;
            let sn = x1 * py + d4 * px;
            let h1 = (cn * cn + sn * sn).sqrt();
            if h1.is_nan() || h1 <= 0.0 {
                continue;
            }
            let inv1 = 1.0 / h1;
            let (c1, s1) = (cn * inv1, sn * inv1);
            (ys[4 * b], xs[4 * b]) = (sn, cn);

            // Joint 5 from the tool axis in frame 1: a₁ = (−c234·s5,
            // −s234·s5, c5).
            let c5 = s1 * ax - c1 * ay;
            let a1x = c1 * ax + s1 * ay;
            let s5_abs = (a1x * a1x + az * az).sqrt();
            (ys[4 * b + 1], xs[4 * b + 1]) = (s5_abs, c5);
            let wrist = s5_abs < WRIST_SINGULAR;
            // Joint 6 from the third rows of n and o in frame 1: (s5·c6,
            // −s5·s6). Its scale s5 needs no normalising: only the direction
            // of (wx, wy) below is used.
            let nzp = s1 * nx - c1 * ny;
            let ozp = s1 * ox - c1 * oy;
            let (n1x, o1x) = (c1 * nx + s1 * ny, c1 * ox + s1 * oy);
            let (s6, c6, q6_fixed) = if wrist {
                let q6 = wrap(seed[5]);
                let (s, c) = sin_cos(q6);
                (s, c, Some(q6))
            } else {
                (ys[4 * b + 2], xs[4 * b + 2]) = (-ozp, nzp);
                (-ozp, nzp, None)
            };
            shoulders[b] = Some(ShoulderBranch { q6_fixed, wrist });
            // q2 + q3 + q4 from n·s6 + o·c6 = (−s234, c234, 0) in frame 1
            // (first wrist branch; the second negates s6, c6 and so s234,
            // c234).
            let wx = n1x * s6 + o1x * c6;
            let wy = nz * s6 + oz * c6;
            let inv234 = 1.0 / (wx * wx + wy * wy).sqrt();
            let (s234_first, c234_first) = (-wx * inv234, wy * inv234);
            (ys[4 * b + 3], xs[4 * b + 3]) = (-wx, wy);
            // The planar two-link problem for joints 2 and 3.
            let xw = c1 * px + s1 * py;
            let zw = pz - d1;

            // The second wrist branch (−q5, q6 + π, q4 + π) coincides with the
            // first at a wrist singularity.
            for wb in 0..if wrist { 1 } else { 2 } {
                let w = 2 * b + wb;
                let slot = WRIST_SLOTS + 3 * w;
                let (mut s234, mut c234) = if wb == 0 {
                    (s234_first, c234_first)
                } else {
                    (-s234_first, -c234_first)
                };
                let mut x = xw - d5 * s234;
                let mut y = zw + d5 * c234;
                let mut rho2 = x * x + y * y;
                let mut q234_fixed = None;
                let mut q6_shift = 0.0;
                // (Above |s5| = 1e-6 the budget allows moves below 4e-6 rad,
                // which cannot matter; the test keeps the common path short.)
                if s5_abs <= 1e-6
                    && !(reach_min * reach_min..=reach_max * reach_max).contains(&rho2)
                {
                    // Near the wrist singularity q234 and q6 trade off almost
                    // freely, but q234 moves the wrist point: if the seed's
                    // (or a noise-dominated) q6 puts the elbow out of reach,
                    // move q234 to the nearest value that reaches, within the
                    // rotation budget. The verification checks the result.
                    let bound = if rho2 > reach_max * reach_max {
                        reach_max
                    } else {
                        reach_min
                    };
                    let q234 = atan2(s234, c234);
                    if let Some(q234_new) = reachable_q234(xw, zw, d5, bound, q234)
                        && s5_abs * wrap(q234_new - q234).abs() <= WRIST_TRADE_BUDGET
                    {
                        q6_shift = -c5.signum() * wrap(q234_new - q234);
                        q234_fixed = Some(q234_new);
                        (s234, c234) = sin_cos(q234_new);
                        x = xw - d5 * s234;
                        y = zw + d5 * c234;
                        rho2 = x * x + y * y;
                    }
                }
                // 1 − c3 and 1 + c3 from ρ² = a2² + a3² + 2·a2·a3·c3, each
                // as a difference of squares (no square root on this path).
                let mut one_minus = (reach_max * reach_max - rho2) * inv_elbow_den;
                let mut one_plus = (rho2 - reach_min * reach_min) * inv_elbow_den;
                if one_minus < 0.0 {
                    if rho2 > reach_max_slack2 {
                        let rho = rho2.sqrt();
                        out.miss_reach(rho - reach_max, rho, reach_min, reach_max);
                        continue;
                    }
                    one_minus = 0.0;
                }
                if one_plus < 0.0 {
                    if rho2 < reach_min_slack2 {
                        let rho = rho2.sqrt();
                        out.miss_reach(reach_min - rho, rho, reach_min, reach_max);
                        continue;
                    }
                    one_plus = 0.0;
                }
                // (s3, c3) up to a rounding-level scale, which the
                // arctangents ignore.
                let mut s3_abs = (one_minus * one_plus).sqrt();
                let mut c3 = 0.5 * (one_plus - one_minus);
                let elbow = s3_abs <= BRANCH_COINCIDENT;
                if elbow {
                    s3_abs = 0.0;
                    c3 = c3.signum();
                }
                (ys[slot], xs[slot]) = (s3_abs, c3);
                (ys[slot + 1], xs[slot + 1]) = (y, x);
                (ys[slot + 2], xs[slot + 2]) = (a3 * s3_abs, a2 + a3 * c3);
                wrists[w] = Some(WristBranch {
                    q234_fixed,
                    q6_shift,
                    elbow_pair: s3_abs > 0.0,
                    singular: Singularities {
                        shoulder,
                        elbow,
                        wrist,
                    },
                });
            }
        }

        let angles = atan2_batch(&ys, &xs);

        for (b, sh) in shoulders.iter().enumerate() {
            let Some(sh) = sh else { continue };
            let q1 = angles[4 * b];
            let q5_pos = angles[4 * b + 1];
            let q6_first = sh.q6_fixed.unwrap_or(angles[4 * b + 2]);
            let q234_first = angles[4 * b + 3];
            for wb in 0..if sh.wrist { 1 } else { 2 } {
                let w = 2 * b + wb;
                let Some(rec) = wrists[w] else { continue };
                let slot = WRIST_SLOTS + 3 * w;
                let (q5, mut q6, q234) = if wb == 0 {
                    (q5_pos, q6_first, q234_first)
                } else {
                    (-q5_pos, wrap(q6_first + PI), wrap(q234_first + PI))
                };
                if rec.q6_shift != 0.0 {
                    q6 = wrap(q6 + rec.q6_shift);
                }
                let q234 = rec.q234_fixed.unwrap_or(q234);
                let (q3_pos, gamma, beta_pos) = (angles[slot], angles[slot + 1], angles[slot + 2]);
                let mut arms = [[0.0; 3]; 2];
                for (k, (q3, beta)) in [(q3_pos, beta_pos), (-q3_pos, -beta_pos)]
                    .into_iter()
                    .enumerate()
                {
                    let q2 = wrap(gamma - beta);
                    arms[k] = [q2, q3, wrap(q234 - q2 - q3)];
                }
                let elbows = if rec.elbow_pair { 2 } else { 1 };
                out.push_group([q1, q5, q6], &arms[..elbows], rec.singular);
            }
        }
        out.finish()
    }
}

/// Arctangent slots of the two shoulder branches (four each).
const WRIST_SLOTS: usize = 8;
/// All arctangent slots: the shoulder branches' and three per wrist record.
const ATAN_SLOTS: usize = WRIST_SLOTS + 3 * 4;

/// Per shoulder branch: q6 when fixed by the seed (wrist singular).
#[derive(Clone, Copy, Debug)]
struct ShoulderBranch {
    q6_fixed: Option<f64>,
    wrist: bool,
}

/// Per shoulder × wrist branch whose elbow reaches.
#[derive(Clone, Copy, Debug)]
struct WristBranch {
    /// q234 when moved to make the elbow reach.
    q234_fixed: Option<f64>,
    /// The matching change of q6.
    q6_shift: f64,
    /// Whether the two elbow branches differ.
    elbow_pair: bool,
    singular: Singularities,
}

/// The q2 + q3 + q4 nearest to `current` for which the planar two-link
/// target `(xw − d5·sin q, zw + d5·cos q)` is at distance `bound` from the
/// shoulder, if any: ρ² = xw² + zw² + d5² − 2·d5·R₀·sin(q − φ₀).
#[cold]
fn reachable_q234(xw: f64, zw: f64, d5: f64, bound: f64, current: f64) -> Option<f64> {
    let r0 = xw.hypot(zw);
    if r0 == 0.0 || d5 == 0.0 {
        return None;
    }
    let phi0 = zw.atan2(xw);
    let s = (xw * xw + zw * zw + d5 * d5 - bound * bound) / (2.0 * d5 * r0);
    if !(-1.0..=1.0).contains(&s) {
        return None;
    }
    let a = s.asin();
    let (first, second) = (wrap(phi0 + a), wrap(phi0 + PI - a));
    if wrap(first - current).abs() <= wrap(second - current).abs() {
        Some(first)
    } else {
        Some(second)
    }
}

fn default_weights(limits: &JointLimits) -> Joints {
    limits.velocity.map(|v| 1.0 / v)
}

/// 2π − `TAU` rounded.
const TAU_LO: f64 = 2.449_293_598_294_706_4e-16;

/// Wrap an angle into [−π, π].
#[inline]
fn wrap(x: f64) -> f64 {
    if (-PI..=PI).contains(&x) {
        return x;
    }
    if !x.is_finite() {
        return x;
    }
    let n = round_small(x * FRAC_1_TAU);
    (x - n * TAU) - n * TAU_LO
}

/// 1/(2π).
const FRAC_1_TAU: f64 = 1.0 / TAU;

/// The representation `θ + 2πk` within `[lo, hi]` nearest to `seed`.
#[inline]
fn representative(theta: f64, lo: f64, hi: f64, seed: f64) -> Option<f64> {
    // The common case: θ itself is within the limits and no other
    // representation can be nearer (the others are 2π apart).
    if lo <= theta && theta <= hi && (theta - seed).abs() <= PI {
        return Some(if (theta - seed).abs() <= SNAP_TO_SEED {
            seed
        } else {
            theta
        });
    }
    // Limits and angles are finite (validated), and far below 2⁶²·2π. The
    // multiplications may round k across an integer; the bounds are then
    // corrected against the exact test `lo ≤ θ + 2πk ≤ hi`.
    let mut k_min = ceil_small((lo - theta) * FRAC_1_TAU);
    if theta + (k_min - 1.0) * TAU >= lo {
        k_min -= 1.0;
    }
    let mut k_max = floor_small((hi - theta) * FRAC_1_TAU);
    if theta + (k_max + 1.0) * TAU <= hi {
        k_max += 1.0;
    }
    if k_min > k_max {
        return None;
    }
    let k = round_small((seed - theta) * FRAC_1_TAU).clamp(k_min, k_max);
    let v = (theta + k * TAU).clamp(lo, hi);
    // Equal to the seed up to the rounding of the 2π shifts: return the
    // seed's own value (a wrist-singular q6 then is the seed's exactly).
    if (v - seed).abs() <= SNAP_TO_SEED && (lo..=hi).contains(&seed) {
        return Some(seed);
    }
    Some(v)
}

/// Joint values this close to the seed's (radians) are returned as the
/// seed's value.
const SNAP_TO_SEED: f64 = 1e-14;

/// Residual of a candidate: position distance and the Frobenius distance of
/// the rotations divided by √2 (equal to the rotation angle to f64
/// precision below 1e-5 rad).
#[inline]
fn residual(a: &Pose, b: &Pose) -> PoseError {
    let position = (a.translation.vector - b.translation.vector).norm();
    let rotation = (a.rotation.matrix() - b.rotation.matrix()).norm() * FRAC_1_SQRT_2;
    PoseError { position, rotation }
}

#[inline]
fn worst(e: &PoseError) -> f64 {
    // Not `f64::max`: NaN must stay NaN (and fail every acceptance test).
    if e.position >= e.rotation || e.position.is_nan() {
        e.position
    } else {
        e.rotation
    }
}

/// A joint value placed within its limits, with its sine and cosine.
type Placed = (f64, f64, f64);

/// Gathers verified solutions and the reasons candidates failed.
struct Collector<'a> {
    arm: &'a Arm,
    goal: &'a Pose,
    seed: &'a Joints,
    /// The last shoulder branch's q1: its bits before placement, and the
    /// placed value with its sine and cosine.
    q1_memo: Option<(u64, Option<Placed>)>,
    items: [Solution; 8],
    dist: [f64; 8],
    len: usize,
    out_of_limits: usize,
    closest_reach: Option<(f64, f64, f64, f64)>,
    best_residual: Option<PoseError>,
}

impl<'a> Collector<'a> {
    fn new(arm: &'a Arm, goal: &'a Pose, seed: &'a Joints) -> Self {
        Collector {
            arm,
            goal,
            seed,
            q1_memo: None,
            items: [Solution::default(); 8],
            dist: [0.0; 8],
            len: 0,
            out_of_limits: 0,
            closest_reach: None,
            best_residual: None,
        }
    }

    #[cold]
    fn miss_reach(&mut self, gap: f64, rho: f64, min: f64, max: f64) {
        if self.closest_reach.is_none_or(|(g, ..)| gap < g) {
            self.closest_reach = Some((gap, rho, min, max));
        }
    }

    /// Verify the candidates of one wrist record: q1, q5, q6 (`wrist`,
    /// in [−π, π]) are shared, the elbow branches give q2, q3, q4 (`arms`).
    ///
    /// Each joint is placed within the limits nearest the seed (the shared
    /// ones once, q1 once per shoulder branch), and each candidate's forward
    /// kinematics is computed from the placed values, bit for bit what
    /// [`Arm::fk`] returns for them: the shared joints' sines and cosines are
    /// the same kernel's values for the same arguments.
    fn push_group(&mut self, wrist: [f64; 3], arms: &[[f64; 3]], singular: Singularities) {
        let q1 = match self.q1_memo {
            Some((key, value)) if key == wrist[0].to_bits() => value,
            _ => {
                let value = self.shared(0, wrist[0]);
                self.q1_memo = Some((wrist[0].to_bits(), value));
                value
            }
        };
        let (arm, seed) = (self.arm, self.seed);
        let l = &arm.limits;
        let place = |j: usize, v: f64| representative(v, l.lower[j], l.upper[j], seed[j]);
        let (Some(q1), Some(q5), Some(q6)) = (q1, place(4, wrist[1]), place(5, wrist[2])) else {
            self.out_of_limits += arms.len();
            return;
        };
        // Both elbow branches' q2, q3, q4 placed, and every sine and cosine
        // the two forward kinematics still need in one batch.
        let mut placed = [None; 2];
        let mut angles = [q5, q6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        for (k, a) in arms.iter().enumerate() {
            if let (Some(q2), Some(q3), Some(q4)) = (place(1, a[0]), place(2, a[1]), place(3, a[2]))
            {
                let q = [q1.0, q2, q3, q4, q5, q6];
                let fa = fk::fk_angles(&q);
                angles[2 + 3 * k..5 + 3 * k].copy_from_slice(&fa[1..4]);
                placed[k] = Some(q);
            }
        }
        let (s, c) = sin_cos_batch(&angles);
        for (k, q) in placed.iter().enumerate().take(arms.len()) {
            let Some(q) = *q else {
                self.out_of_limits += 1;
                continue;
            };
            let i = 2 + 3 * k;
            let flange = fk::pose_from_sin_cos(
                &arm.dh,
                &[q1.1, s[i], s[i + 1], s[i + 2], s[0], s[1]],
                &[q1.2, c[i], c[i + 1], c[i + 2], c[0], c[1]],
            );
            let err = residual(&arm.tcp.apply(&flange), self.goal);
            self.accept(q, singular, err);
        }
    }

    /// Joint `j` placed within its limits nearest the seed, with its sine
    /// and cosine.
    #[inline]
    fn shared(&self, j: usize, wrapped: f64) -> Option<Placed> {
        let l = &self.arm.limits;
        let v = representative(wrapped, l.lower[j], l.upper[j], self.seed[j])?;
        let (s, c) = sin_cos(v);
        Some((v, s, c))
    }

    /// Polish a placed candidate if needed, check its residual, and keep it
    /// unless it duplicates one already kept.
    fn accept(&mut self, mut q: Joints, singular: Singularities, mut err: PoseError) {
        let limits = &self.arm.limits;
        // At a flagged singularity the Jacobian is singular and a Newton step
        // would only trade one residual for another; those candidates carry
        // their own error bounds (see the constants) and go straight to the
        // verification.
        if worst(&err) > REFINE_ABOVE
            && !singular.any()
            && let Some((q_new, e_new)) = self.newton(q, err)
        {
            q = q_new;
            err = e_new;
        }
        if !(err.position <= ACCEPT_TOLERANCE && err.rotation <= ACCEPT_TOLERANCE) {
            if self.best_residual.is_none_or(|b| worst(&err) < worst(&b)) {
                self.best_residual = Some(err);
            }
            return;
        }
        debug_assert!(limits.contains(&q));
        let duplicate = self.items[..self.len]
            .iter()
            .any(|s| (0..6).all(|j| wrap(s.joints[j] - q[j]).abs() <= DUPLICATE_TOLERANCE));
        if duplicate || self.len == 8 {
            return;
        }
        let d = self.arm.distance_squared(&q, self.seed);
        // Insertion keeps the list sorted, nearest to the seed first.
        let mut i = self.len;
        while i > 0 && self.dist[i - 1] > d {
            self.items[i] = self.items[i - 1];
            self.dist[i] = self.dist[i - 1];
            i -= 1;
        }
        self.items[i] = Solution {
            joints: q,
            singular,
            error: err,
        };
        self.dist[i] = d;
        self.len += 1;
    }

    /// Up to two Newton steps on the pose residual; only improvements are
    /// kept (the worst residual decreases, neither grows beyond
    /// [`REFINE_ABOVE`]), and the result must stay within the limits.
    #[cold]
    #[inline(never)]
    fn newton(&self, mut q: Joints, mut err: PoseError) -> Option<(Joints, PoseError)> {
        let arm = self.arm;
        let mut improved = false;
        for _ in 0..2 {
            let pose = arm.fk(&q);
            let dp = self.goal.translation.vector - pose.translation.vector;
            let dw = rotvec_from_rotation(&(self.goal.rotation * pose.rotation.inverse()));
            let rhs = Vector6::new(dp.x, dp.y, dp.z, dw.x, dw.y, dw.z);
            let Some(dq) = arm.jacobian(&q).lu().solve(&rhs) else {
                break;
            };
            let mut next = q;
            for j in 0..6 {
                next[j] += dq[j];
            }
            if !arm.limits.contains(&next) {
                break;
            }
            let e = residual(&arm.fk(&next), self.goal);
            // Keep only a step that improves the worst residual without
            // worsening either one.
            if worst(&e).is_nan()
                || worst(&e) >= worst(&err)
                || e.position > err.position.max(REFINE_ABOVE)
                || e.rotation > err.rotation.max(REFINE_ABOVE)
            {
                break;
            }
            q = next;
            err = e;
            improved = true;
            if worst(&err) <= REFINE_ABOVE {
                break;
            }
        }
        improved.then_some((q, err))
    }

    fn finish(self) -> Result<IkSolutions, IkError> {
        if self.len > 0 {
            return Ok(IkSolutions {
                items: self.items,
                len: self.len,
                out_of_limits: self.out_of_limits,
            });
        }
        let reason = if self.out_of_limits > 0 {
            UnreachableReason::JointLimits {
                branches: self.out_of_limits,
            }
        } else if let Some(e) = self.best_residual {
            UnreachableReason::NotReproduced {
                position: e.position,
                rotation: e.rotation,
            }
        } else if let Some((_, distance, min, max)) = self.closest_reach {
            UnreachableReason::OutOfReach { distance, min, max }
        } else {
            // Every branch was skipped without a recorded reason: only
            // possible for a degenerate arm with r = d4 = 0.
            UnreachableReason::NotReproduced {
                position: f64::NAN,
                rotation: f64::NAN,
            }
        };
        Err(IkError::Unreachable { reason })
    }
}

/// The pose of the flange for joints `q`, through the generic DH product
/// (slow; for tests and cross-checks).
pub fn reference_flange_pose(dh: &DhParams, q: &Joints) -> Pose {
    let f = fk::dh_frames(dh, q)[6];
    pose_from_parts(
        Vector3::new(f[(0, 3)], f[(1, 3)], f[(2, 3)]),
        f.fixed_view::<3, 3>(0, 0).into_owned(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic xorshift stream of uniform numbers in [0, 1).
    fn uniform(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The verification inside the solver is the forward kinematics of the
    /// returned joints, bit for bit (it shares sines and cosines between
    /// candidates, which must not change a single value).
    #[test]
    fn reported_error_is_the_fk_of_the_returned_joints() {
        let mut next = uniform(0x9E37_79B9_7F4A_7C15);
        let tcp = Tcp::from_vector(&[0.01, -0.02, 0.15, 0.1, 0.2, -0.3]).expect("valid TCP");
        let mut checked = 0;
        for model in ArmModel::ALL {
            for arm in [Arm::new(model), Arm::new(model).with_tcp(tcp)] {
                for _ in 0..2_000 {
                    let q: Joints = std::array::from_fn(|j| {
                        let span = if j == 2 { PI } else { TAU };
                        (next() * 2.0 - 1.0) * span
                    });
                    let seed: Joints = std::array::from_fn(|j| q[j] + (next() - 0.5));
                    let target = arm.fk(&q);
                    let Ok(solutions) = arm.ik(&target, &seed) else {
                        continue;
                    };
                    for s in &solutions {
                        let e = residual(&arm.fk(&s.joints), &target);
                        assert_eq!(e.position.to_bits(), s.error.position.to_bits());
                        assert_eq!(e.rotation.to_bits(), s.error.rotation.to_bits());
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 20_000, "only {checked} solutions checked");
    }

    #[test]
    fn manipulability_is_the_jacobian_determinant() {
        let mut next = uniform(0x2545_F491_4F6C_DD1D);
        let tcp = Tcp::from_vector(&[0.02, 0.01, 0.12, 0.3, -0.2, 0.1]).expect("valid TCP");
        let mut worst = 0.0f64;
        for model in ArmModel::ALL {
            for arm in [Arm::new(model), Arm::new(model).with_tcp(tcp)] {
                for _ in 0..5_000 {
                    let q: Joints = std::array::from_fn(|_| (next() * 2.0 - 1.0) * TAU);
                    let det = arm.jacobian(&q).determinant().abs();
                    worst = worst.max((arm.manipulability(&q) - det).abs());
                }
                // Zero at each singularity.
                assert_eq!(arm.manipulability(&[0.3, -1.0, 0.0, 0.4, 1.0, 0.2]), 0.0);
                assert_eq!(arm.manipulability(&[0.3, -1.0, 1.2, 0.4, 0.0, 0.2]), 0.0);
            }
        }
        // |det J| is at most ~1e-3 m³ for a UR3; rounding of the 6×6 LU is
        // far below 1e-15.
        assert!(worst < 1e-15, "closed form differs from det J by {worst:e}");
    }

    #[test]
    fn wrap_and_representative() {
        assert_eq!(wrap(0.5), 0.5);
        assert!((wrap(3.0 * PI + 0.25) - (-PI + 0.25)).abs() < 1e-15);
        assert!((wrap(-7.0) - (-7.0 + TAU)).abs() < 1e-15);
        // Nearest the seed within ±2π.
        assert_eq!(representative(-1.0, -TAU, TAU, 6.0), Some(-1.0 + TAU));
        assert_eq!(representative(1.0, -TAU, TAU, 6.0), Some(1.0));
        assert_eq!(representative(1.0, -TAU, TAU, -4.0), Some(1.0 - TAU));
        assert_eq!(representative(1.0, -TAU, TAU, 0.0), Some(1.0));
        // Elbow-style limits: only one representation.
        assert_eq!(representative(-3.0, -PI, PI, 3.0), Some(-3.0));
        // Nothing within a narrow window.
        assert_eq!(representative(1.0, 2.0, 3.0, 2.5), None);
        assert_eq!(representative(0.0, -TAU, TAU, 7.0), Some(TAU));
    }
}
