//! Shared helpers for the kinematics tests: a seeded generator, random
//! configurations, the conditioning-aware "same configuration" check.
#![allow(dead_code)]

use std::f64::consts::{PI, TAU};

use panelshield_robot::nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector4};
use panelshield_robot::{Arm, Joints, Pose, pose_from_parts};

/// xorshift64* — tiny, deterministic, good enough for test inputs.
pub struct Rng(pub u64);

impl Rng {
    pub fn u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    pub fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[(self.u64() % items.len() as u64) as usize]
    }

    /// A standard normal sample (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.unit().max(1e-300);
        let v = self.unit();
        (-2.0 * u.ln()).sqrt() * (TAU * v).cos()
    }

    /// A uniformly distributed rotation.
    pub fn rotation(&mut self) -> Matrix3<f64> {
        let q = Vector4::new(self.normal(), self.normal(), self.normal(), self.normal());
        let q = UnitQuaternion::from_quaternion(panelshield_robot::nalgebra::Quaternion::from(q));
        q.to_rotation_matrix().into_inner()
    }
}

/// A configuration uniform within the arm's limits.
pub fn random_joints(rng: &mut Rng, arm: &Arm) -> Joints {
    let l = arm.limits();
    std::array::from_fn(|j| rng.range(l.lower[j], l.upper[j]))
}

/// A random pose with position in a box.
pub fn random_pose(rng: &mut Rng, half: f64) -> Pose {
    let t = Vector3::new(
        rng.range(-half, half),
        rng.range(-half, half),
        rng.range(-half, half),
    );
    pose_from_parts(t, rng.rotation())
}

/// Wrapped difference of two angles, in [0, π].
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d)
}

/// Largest per-joint wrapped difference.
pub fn joint_diff(a: &Joints, b: &Joints) -> f64 {
    (0..6).map(|j| angle_diff(a[j], b[j])).fold(0.0, f64::max)
}

/// Smallest singular value of the arm's Jacobian at `q`.
pub fn sigma_min(arm: &Arm, q: &Joints) -> f64 {
    arm.jacobian(q).singular_values().min()
}

/// The joint-space tolerance within which a solution counts as the same
/// configuration as `q`: 1e-9 rad, widened near singularities by the
/// inverse problem's conditioning (a 1e-13 pose perturbation moves the
/// joints by up to 1e-13/σ_min; this is inherent, not solver error).
pub fn joint_tolerance(arm: &Arm, q: &Joints) -> f64 {
    1e-9 + 1e-13 / sigma_min(arm, q).max(1e-300)
}

/// `PANELSHIELD_IK_CASES` or the default.
pub fn case_count(default: usize) -> usize {
    match std::env::var("PANELSHIELD_IK_CASES") {
        Ok(s) => s
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("PANELSHIELD_IK_CASES={s:?} is not a count")),
        Err(_) => default,
    }
}

pub const HALF_PI: f64 = PI / 2.0;
