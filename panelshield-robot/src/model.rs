//! Robot models: Denavit–Hartenberg parameters, joint position and velocity
//! limits of the UR3 and the UR3e.

use std::f64::consts::{PI, TAU};
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// Six joint angles in radians, base (shoulder pan) first, wrist 3 last.
pub type Joints = [f64; 6];

/// The joint names of a UR arm, in chain order, as ROS descriptions spell
/// them.
pub const JOINT_NAMES: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];

/// The standard DH twist angles α₁…α₆ shared by every UR arm:
/// π/2, 0, 0, π/2, −π/2, 0.
pub const DH_ALPHA: [f64; 6] = [PI / 2.0, 0.0, 0.0, PI / 2.0, -PI / 2.0, 0.0];

/// A robot model with published parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum ArmModel {
    /// Universal Robots UR3 (CB3 series).
    Ur3,
    /// Universal Robots UR3e (e-Series).
    Ur3e,
}

impl ArmModel {
    /// Every model, in declaration order.
    pub const ALL: [ArmModel; 2] = [ArmModel::Ur3, ArmModel::Ur3e];

    /// The lower-case name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            ArmModel::Ur3 => "ur3",
            ArmModel::Ur3e => "ur3e",
        }
    }

    /// Universal Robots' published standard DH parameters.
    pub fn dh(self) -> DhParams {
        match self {
            ArmModel::Ur3 => DhParams {
                d1: 0.1519,
                a2: -0.24365,
                a3: -0.21325,
                d4: 0.11235,
                d5: 0.08535,
                d6: 0.0819,
            },
            ArmModel::Ur3e => DhParams {
                d1: 0.15185,
                a2: -0.24355,
                a3: -0.2132,
                d4: 0.13105,
                d5: 0.08535,
                d6: 0.0921,
            },
        }
    }

    /// Joint limits: positions ±2π (the elbow ±π, as the ROS descriptions
    /// cap it because the upper arm blocks it beyond that), and the
    /// published maximum joint speeds. Both arms have the same limits: the
    /// base, shoulder and elbow turn at most 180°/s, the three wrists
    /// 360°/s (UR3 CB3 and UR3e user manuals, as quoted by the
    /// `joint_limits.yaml` files of Universal Robots' ROS 2 description).
    ///
    /// The CB3 UR3's wrist 3 can physically turn without end; it is capped
    /// at ±2π here like the UR3e's, which keeps every joint's set of
    /// representations finite.
    pub fn limits(self) -> JointLimits {
        let wide = TAU;
        let lower = [-wide, -wide, -PI, -wide, -wide, -wide];
        let upper = [wide, wide, PI, wide, wide, wide];
        let velocity = [PI, PI, PI, TAU, TAU, TAU];
        match self {
            ArmModel::Ur3 | ArmModel::Ur3e => JointLimits {
                lower,
                upper,
                velocity,
            },
        }
    }

    /// The committed URDF of this model (expanded, no xacro), written from
    /// [`ArmModel::dh`]: see the crate documentation for its frames.
    pub fn urdf(self) -> &'static str {
        match self {
            ArmModel::Ur3 => include_str!("../urdf/ur3.urdf"),
            ArmModel::Ur3e => include_str!("../urdf/ur3e.urdf"),
        }
    }
}

impl fmt::Display for ArmModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The model name is not one of `ur3`, `ur3e`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown robot model `{0}` (expected one of: ur3, ur3e)")]
pub struct UnknownArmModel(pub String);

impl FromStr for ArmModel {
    type Err = UnknownArmModel;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ArmModel::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| UnknownArmModel(s.to_owned()))
    }
}

/// The six non-zero standard DH lengths of a UR arm, in metres.
///
/// The remaining parameters are fixed by the UR architecture: a₁ = a₄ =
/// a₅ = a₆ = 0, d₂ = d₃ = 0, and the twists [`DH_ALPHA`]. Frame i is
/// obtained from frame i−1 by `Rz(qᵢ)·Tz(dᵢ)·Tx(aᵢ)·Rx(αᵢ)`; frame 0 is the
/// controller's base frame and frame 6 the tool flange (`tool0`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DhParams {
    /// Shoulder height above the base.
    pub d1: f64,
    /// Upper-arm length (negative in UR's convention).
    pub a2: f64,
    /// Forearm length (negative in UR's convention).
    pub a3: f64,
    /// Shoulder-to-wrist-1 offset along the parallel joint axes.
    pub d4: f64,
    /// Wrist 1 to wrist 2 offset.
    pub d5: f64,
    /// Wrist 2 to flange offset.
    pub d6: f64,
}

impl DhParams {
    /// The DH table as `(d, a, α)` per joint, in chain order.
    pub fn table(&self) -> [(f64, f64, f64); 6] {
        [
            (self.d1, 0.0, DH_ALPHA[0]),
            (0.0, self.a2, DH_ALPHA[1]),
            (0.0, self.a3, DH_ALPHA[2]),
            (self.d4, 0.0, DH_ALPHA[3]),
            (self.d5, 0.0, DH_ALPHA[4]),
            (self.d6, 0.0, DH_ALPHA[5]),
        ]
    }

    /// Check the assumptions the closed-form inverse kinematics rests on:
    /// every length finite, the upper arm and forearm non-zero and of the
    /// same sign (so that the elbow's reach is the annulus between
    /// `||a2| − |a3||` and `|a2| + |a3|`).
    pub fn validate(&self) -> Result<(), ArmModelError> {
        let named = [
            ("d1", self.d1),
            ("a2", self.a2),
            ("a3", self.a3),
            ("d4", self.d4),
            ("d5", self.d5),
            ("d6", self.d6),
        ];
        for (name, v) in named {
            if !v.is_finite() {
                return Err(ArmModelError::NonFinite { name, value: v });
            }
        }
        if self.a2 == 0.0 || self.a3 == 0.0 || (self.a2 < 0.0) != (self.a3 < 0.0) {
            return Err(ArmModelError::ArmLengths {
                a2: self.a2,
                a3: self.a3,
            });
        }
        Ok(())
    }
}

/// Joint position limits (radians) and velocity limits (radians per second).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Lowest allowed position of each joint.
    pub lower: Joints,
    /// Highest allowed position of each joint.
    pub upper: Joints,
    /// Maximum speed of each joint.
    pub velocity: Joints,
}

impl JointLimits {
    /// Check that every bound is finite, `lower ≤ upper`, and every velocity
    /// limit is positive.
    pub fn validate(&self) -> Result<(), ArmModelError> {
        for j in 0..6 {
            let (lo, hi, v) = (self.lower[j], self.upper[j], self.velocity[j]);
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(ArmModelError::PositionLimits {
                    joint: j,
                    lower: lo,
                    upper: hi,
                });
            }
            if !(v.is_finite() && v > 0.0) {
                return Err(ArmModelError::VelocityLimit { joint: j, value: v });
            }
        }
        Ok(())
    }

    /// Whether every joint lies within its position limits.
    pub fn contains(&self, q: &Joints) -> bool {
        (0..6).all(|j| self.lower[j] <= q[j] && q[j] <= self.upper[j])
    }
}

/// Invalid model parameters, limits or weights.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ArmModelError {
    /// A DH length is NaN or infinite.
    #[error("DH parameter {name} = {value} is not finite")]
    NonFinite {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The upper arm or forearm length is zero, or they differ in sign.
    #[error("DH lengths a2 = {a2}, a3 = {a3} must be non-zero and of the same sign")]
    ArmLengths {
        /// Upper-arm length.
        a2: f64,
        /// Forearm length.
        a3: f64,
    },
    /// A position limit is not finite, or lower > upper.
    #[error("joint {joint}: position limits [{lower}, {upper}] are not a finite interval")]
    PositionLimits {
        /// Joint index, 0-based.
        joint: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// A velocity limit is not finite and positive.
    #[error("joint {joint}: velocity limit {value} is not finite and positive")]
    VelocityLimit {
        /// Joint index, 0-based.
        joint: usize,
        /// The value.
        value: f64,
    },
    /// A distance weight is not finite and positive.
    #[error("joint {joint}: distance weight {value} is not finite and positive")]
    Weight {
        /// Joint index, 0-based.
        joint: usize,
        /// The value.
        value: f64,
    },
    /// A TCP offset component is not finite.
    #[error("TCP offset has a non-finite component")]
    Tcp,
}
