//! Poses, rotation vectors, frame conventions and the tool (TCP) offset.

use nalgebra::{Matrix3, Rotation3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::model::ArmModelError;

/// A rigid transform with its rotation kept as an exact 3×3 matrix (not a
/// quaternion), so that poses computed by the kinematics are returned
/// without a conversion. `pose.to_homogeneous()` gives the 4×4 matrix.
pub type Pose = nalgebra::IsometryMatrix3<f64>;

/// Build a pose from a translation and a rotation matrix that the caller
/// knows to be orthonormal.
pub fn pose_from_parts(t: Vector3<f64>, r: Matrix3<f64>) -> Pose {
    Pose::from_parts(Translation3::from(t), Rotation3::from_matrix_unchecked(r))
}

/// The rotation of `v` in radians about the axis `v / |v|`, the
/// axis–angle form UR controllers use (`p[x, y, z, rx, ry, rz]`).
///
/// Rodrigues' formula `cos θ·I + sin θ·[u]× + (1 − cos θ)·u·uᵀ` with
/// `1 − cos θ` evaluated as `2·sin²(θ/2)` (no cancellation), and below
/// θ = 1e-8 its Taylor series in `v` itself. Exact for θ = 0; any θ is
/// accepted (angles beyond π wrap naturally).
pub fn rotation_from_rotvec(v: &Vector3<f64>) -> Rotation3<f64> {
    let theta2 = v.norm_squared();
    let theta = theta2.sqrt();
    if theta < 1e-8 {
        let k = v.cross_matrix();
        let m = Matrix3::identity() + k * (1.0 - theta2 / 6.0) + k * k * (0.5 - theta2 / 24.0);
        return Rotation3::from_matrix_unchecked(m);
    }
    let u = v / theta;
    let (s, c) = theta.sin_cos();
    let h = (0.5 * theta).sin();
    let t = 2.0 * h * h;
    let (x, y, z) = (u.x, u.y, u.z);
    #[rustfmt::skip]
    let m = Matrix3::new(
        c + t * x * x, t * x * y - s * z, t * x * z + s * y,
        t * x * y + s * z, c + t * y * y, t * y * z - s * x,
        t * x * z - s * y, t * y * z + s * x, c + t * z * z,
    );
    Rotation3::from_matrix_unchecked(m)
}

/// The rotation vector of `r`, with angle in [0, π].
///
/// The angle is `atan2(|skew part|, trace − 1)`, accurate everywhere (unlike
/// `acos`, which loses half the digits near 0 and π). Below 2π/3 the axis
/// comes from the skew-symmetric part; above it from the symmetric part
/// `(R + Rᵀ)/2 − cos θ·I = (1 − cos θ)·u·uᵀ` (its largest column, sign fixed
/// by the skew part), which stays well conditioned up to and at θ = π. At
/// exactly π both `±π·u` describe the rotation; the one whose largest
/// component is positive is returned.
pub fn rotvec_from_rotation(r: &Rotation3<f64>) -> Vector3<f64> {
    let m = r.matrix();
    let skew = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    );
    let two_sin = skew.norm();
    let two_cos = m.trace() - 1.0;
    let theta = two_sin.atan2(two_cos);
    if two_cos > -1.0 {
        // θ < 2π/3: sin θ is not small unless θ is, and then θ/sin θ → 1.
        let factor = if theta < 1e-6 {
            0.5 + theta * theta / 12.0
        } else {
            theta / two_sin
        };
        return skew * factor;
    }
    let cos = 0.5 * two_cos;
    let sym = (m + m.transpose()) * 0.5 - Matrix3::identity() * cos;
    let k = (0..3)
        .max_by(|&i, &j| sym[(i, i)].total_cmp(&sym[(j, j)]))
        .unwrap_or(0);
    let col = sym.column(k).into_owned();
    let norm = col.norm();
    if norm.is_nan() || norm <= 0.0 {
        // Only reachable for a non-rotation input (NaN or zero matrix).
        return Vector3::repeat(f64::NAN);
    }
    let mut axis = col / norm;
    let dot = axis.dot(&skew);
    if dot < 0.0 || (dot == 0.0 && axis[k] < 0.0) {
        axis = -axis;
    }
    axis * theta
}

/// A pose from UR's six-vector `[x, y, z, rx, ry, rz]` (metres, rotation
/// vector in radians).
pub fn pose_from_vector(v: &[f64; 6]) -> Pose {
    let r = rotation_from_rotvec(&Vector3::new(v[3], v[4], v[5]));
    Pose::from_parts(Translation3::new(v[0], v[1], v[2]), r)
}

/// UR's six-vector `[x, y, z, rx, ry, rz]` of a pose (rotation angle in
/// [0, π]).
pub fn pose_to_vector(p: &Pose) -> [f64; 6] {
    let t = p.translation.vector;
    let r = rotvec_from_rotation(&p.rotation);
    [t.x, t.y, t.z, r.x, r.y, r.z]
}

/// Rz(π), exactly: `diag(−1, −1, 1)`.
fn rz_pi() -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(Matrix3::from_diagonal(&Vector3::new(-1.0, -1.0, 1.0)))
}

/// The controller's base frame (DH frame 0, ROS `base`) expressed in ROS
/// `base_link`: a rotation by π about z, as in Universal Robots' ROS
/// descriptions (`base_link-base_fixed_joint`, `rpy="0 0 π"`) and in
/// `ur_kinematics` ("transform from base link to 0th link" = diag(−1, −1, 1)).
pub fn base_in_base_link() -> Pose {
    Pose::from_parts(Translation3::identity(), rz_pi())
}

/// Re-express a pose given in the controller's base frame (what
/// [`crate::Arm::fk`] returns and the teach pendant shows) in ROS
/// `base_link`: x and y change sign, in the position and in the rotation.
pub fn base_to_base_link(pose_in_base: &Pose) -> Pose {
    base_in_base_link() * pose_in_base
}

/// Re-express a pose given in ROS `base_link` in the controller's base frame
/// (the frame [`crate::Arm::ik`] expects).
pub fn base_link_to_base(pose_in_base_link: &Pose) -> Pose {
    // Rz(π) is its own inverse.
    base_in_base_link() * pose_in_base_link
}

/// The ROS-Industrial `flange` frame (x out of the flange, the convention
/// for attaching end-effector models) from a `tool0` pose (DH frame 6, z out
/// of the flange): `flange = tool0 · R` where R maps flange x → tool0 z,
/// flange y → −tool0 x, flange z → −tool0 y. This is `ur_kinematics`'
/// "transform from 6th link to end effector" and the fixed joints
/// `wrist_3-flange`/`flange-tool0` of Universal Robots' ROS descriptions
/// (the committed URDFs carry the same joints).
pub fn tool0_to_ros_flange(tool0: &Pose) -> Pose {
    #[rustfmt::skip]
    let r = Matrix3::new(
        0.0, -1.0, 0.0,
        0.0, 0.0, -1.0,
        1.0, 0.0, 0.0,
    );
    tool0 * Rotation3::from_matrix_unchecked(r)
}

/// A tool centre point: the pose of the TCP in the flange frame (DH frame
/// 6, `tool0`), as set on the controller (`set_tcp(p[x, y, z, rx, ry, rz])`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tcp {
    offset: Pose,
    identity: bool,
}

impl Default for Tcp {
    fn default() -> Self {
        Tcp::identity()
    }
}

impl Tcp {
    /// No offset: the TCP is the flange.
    pub fn identity() -> Tcp {
        Tcp {
            offset: Pose::identity(),
            identity: true,
        }
    }

    /// A TCP from UR's six-vector `[x, y, z, rx, ry, rz]` in the flange
    /// frame.
    pub fn from_vector(v: &[f64; 6]) -> Result<Tcp, ArmModelError> {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(ArmModelError::Tcp);
        }
        Ok(Tcp::from_pose(pose_from_vector(v)))
    }

    /// A TCP from its pose in the flange frame (assumed a proper rigid
    /// transform).
    pub fn from_pose(offset: Pose) -> Tcp {
        Tcp {
            offset,
            identity: offset == Pose::identity(),
        }
    }

    /// The TCP's pose in the flange frame.
    pub fn offset(&self) -> &Pose {
        &self.offset
    }

    /// Whether the TCP is the flange itself.
    pub fn is_identity(&self) -> bool {
        self.identity
    }

    /// The TCP pose for a flange pose: `flange · offset`.
    #[inline]
    pub fn apply(&self, flange: &Pose) -> Pose {
        if self.identity {
            *flange
        } else {
            flange * self.offset
        }
    }

    /// The flange pose that puts the TCP at `tcp`: `tcp · offset⁻¹`.
    #[inline]
    pub fn remove(&self, tcp: &Pose) -> Pose {
        if self.identity {
            *tcp
        } else {
            tcp * self.offset.inverse()
        }
    }
}

/// How far apart two poses are.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseError {
    /// Distance between the origins, metres.
    pub position: f64,
    /// Angle of the relative rotation, radians.
    pub rotation: f64,
}

/// The position distance and the relative rotation angle of two poses. The
/// angle is computed from `‖Ra − Rb‖_F = 2√2·sin(θ/2)` below 90° (exact for
/// tiny angles) and from the rotation vector above.
pub fn pose_error(a: &Pose, b: &Pose) -> PoseError {
    let position = (a.translation.vector - b.translation.vector).norm();
    let f = (a.rotation.matrix() - b.rotation.matrix()).norm();
    let rotation = if f < 2.0 {
        2.0 * (f / (2.0 * std::f64::consts::SQRT_2)).asin()
    } else {
        rotvec_from_rotation(&(a.rotation.inverse() * b.rotation)).norm()
    };
    PoseError { position, rotation }
}

/// A target pose that is not a rigid transform.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InvalidPose {
    /// A translation or rotation entry is NaN or infinite.
    #[error("the pose has a non-finite entry")]
    NonFinite,
    /// The rotation matrix is not orthonormal with determinant +1.
    #[error(
        "the rotation is not a proper rotation matrix (max |RᵀR − I| = {orthonormality:e}, det = {determinant})"
    )]
    NotARotation {
        /// Largest entry of `RᵀR − I`.
        orthonormality: f64,
        /// The determinant.
        determinant: f64,
    },
}

/// Largest deviation of `RᵀR` from the identity accepted for a target.
pub const ORTHONORMALITY_TOLERANCE: f64 = 1e-10;

/// Check that a pose is finite and its rotation is a proper rotation
/// matrix within [`ORTHONORMALITY_TOLERANCE`].
pub fn validate_pose(p: &Pose) -> Result<(), InvalidPose> {
    let m = p.rotation.matrix();
    if !(m.iter().all(|x| x.is_finite()) && p.translation.vector.iter().all(|x| x.is_finite())) {
        return Err(InvalidPose::NonFinite);
    }
    // RᵀR is symmetric: its six distinct entries are the columns' dot
    // products.
    let (a, b, c) = (m.column(0), m.column(1), m.column(2));
    let orthonormality = [
        a.dot(&a) - 1.0,
        b.dot(&b) - 1.0,
        c.dot(&c) - 1.0,
        a.dot(&b),
        a.dot(&c),
        b.dot(&c),
    ]
    .iter()
    .fold(0.0f64, |acc, x| acc.max(x.abs()));
    let determinant = a.dot(&b.cross(&c));
    if !(orthonormality <= ORTHONORMALITY_TOLERANCE && determinant > 0.0) {
        return Err(InvalidPose::NotARotation {
            orthonormality,
            determinant,
        });
    }
    Ok(())
}
