//! The one rule for six numbers given to the kinematics (joints, a seed, a
//! pose, a tool offset): finite and within a range far beyond any real
//! value but small enough that the kinematics stay finite. The CLI and the
//! Python package both check through it, so they accept the same inputs.

/// Largest length accepted in a pose or tool offset, metres: far beyond any
/// arm's reach, small enough that the kinematics stay finite.
pub const MAX_LENGTH_M: f64 = 100.0;
/// Largest angle accepted in joints, seeds and rotation vectors, radians
/// (more than 150 turns: surely an input error).
pub const MAX_ANGLE_RAD: f64 = 1000.0;

/// What six numbers are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Six {
    /// Six joint angles (radians).
    Joints,
    /// x, y, z (metres) then a rotation vector (radians).
    Pose,
}

/// Why six numbers are not an input of their kind ([`check_six`]). The
/// index is 1-based, as a user counts.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SixError {
    /// A value is NaN or infinite.
    #[error("value {index} ({value:?}) is not finite")]
    NotFinite {
        /// 1-based position.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A value is outside its range.
    #[error("value {index} ({value:?}) is out of range: at most {limit} {unit} in magnitude")]
    OutOfRange {
        /// 1-based position.
        index: usize,
        /// The value.
        value: f64,
        /// The largest magnitude.
        limit: f64,
        /// `m` or `rad`.
        unit: &'static str,
    },
    /// The forward kinematics of valid numbers is not finite (it never
    /// is within the ranges; kept as a guard, never a NaN pose).
    #[error("the pose is not finite for these numbers")]
    PoseNotFinite,
}

/// Check six numbers of `kind`: each finite, lengths at most
/// [`MAX_LENGTH_M`], angles at most [`MAX_ANGLE_RAD`] in magnitude.
///
/// # Errors
/// The first value that is not.
pub fn check_six(v: &[f64; 6], kind: Six) -> Result<(), SixError> {
    for (i, &x) in v.iter().enumerate() {
        let index = i + 1;
        if !x.is_finite() {
            return Err(SixError::NotFinite { index, value: x });
        }
        let (limit, unit) = match kind {
            Six::Pose if i < 3 => (MAX_LENGTH_M, "m"),
            _ => (MAX_ANGLE_RAD, "rad"),
        };
        if x.abs() > limit {
            return Err(SixError::OutOfRange {
                index,
                value: x,
                limit,
                unit,
            });
        }
    }
    Ok(())
}

impl crate::Arm {
    /// [`Arm::fk`](crate::Arm::fk) of checked joints ([`check_six`]), never
    /// a pose that is not finite.
    ///
    /// # Errors
    /// [`SixError`] for joints out of their range, or a pose that is not
    /// finite.
    pub fn fk_checked(&self, q: &[f64; 6]) -> Result<crate::Pose, SixError> {
        check_six(q, Six::Joints)?;
        let pose = self.fk(q);
        if crate::pose_to_vector(&pose).iter().all(|x| x.is_finite()) {
            Ok(pose)
        } else {
            Err(SixError::PoseNotFinite)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_by_kind() {
        assert_eq!(check_six(&[0.0; 6], Six::Joints), Ok(()));
        assert_eq!(
            check_six(&[1000.0, -1000.0, 0.0, 0.0, 0.0, 0.0], Six::Joints),
            Ok(())
        );
        assert!(matches!(
            check_six(&[0.0, 1e308, 0.0, 0.0, 0.0, 0.0], Six::Joints),
            Err(SixError::OutOfRange {
                index: 2,
                unit: "rad",
                ..
            })
        ));
        assert!(matches!(
            check_six(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0], Six::Pose),
            Err(SixError::NotFinite { index: 3, .. })
        ));
        assert!(matches!(
            check_six(&[101.0, 0.0, 0.0, 0.0, 0.0, 0.0], Six::Pose),
            Err(SixError::OutOfRange {
                index: 1,
                unit: "m",
                ..
            })
        ));
        // A rotation vector component is an angle: 101 rad is fine.
        assert_eq!(
            check_six(&[0.0, 0.0, 0.0, 101.0, 0.0, 0.0], Six::Pose),
            Ok(())
        );
    }
}
