//! Forward kinematics (closed form and the plain DH product) and the
//! geometric Jacobian.

use nalgebra::{Matrix3, Matrix4, Matrix6, Vector3};

use crate::model::{DhParams, Joints};
use crate::pose::{Pose, pose_from_parts};
use crate::trig::sin_cos6;

/// The flange pose (DH frame 6 in DH frame 0), closed form.
///
/// The three parallel joints 2–4 collapse into sums of angles, so the
/// product of the six DH matrices reduces to six sine/cosine pairs and about
/// sixty flops; [`dh_frames`] computes the same pose as the plain product
/// (the tests compare them).
#[inline]
pub fn flange_pose(dh: &DhParams, q: &Joints) -> Pose {
    let (s, c) = sin_cos6(&fk_angles(q));
    pose_from_sin_cos(dh, &s, &c)
}

/// The angles whose sines and cosines the closed form needs: q1, q2,
/// q2 + q3, q2 + q3 + q4, q5, q6.
#[inline(always)]
pub(crate) fn fk_angles(q: &Joints) -> [f64; 6] {
    let q23 = q[1] + q[2];
    [q[0], q[1], q23, q23 + q[3], q[4], q[5]]
}

/// The closed form after the trigonometry (`s`, `c` of [`fk_angles`]).
#[inline(always)]
pub(crate) fn pose_from_sin_cos(dh: &DhParams, s: &[f64; 6], c: &[f64; 6]) -> Pose {
    let [s1, s2, s23, s234, s5, s6] = *s;
    let [c1, c2, c23, c234, c5, c6] = *c;
    // Columns of R₁⁶ and p₁⁶ in frame 1 (after joint 1's DH transform).
    let c5c6 = c5 * c6;
    let c5s6 = c5 * s6;
    let n = [c234 * c5c6 - s234 * s6, s234 * c5c6 + c234 * s6, s5 * c6];
    let o = [-c234 * c5s6 - s234 * c6, -s234 * c5s6 + c234 * c6, -s5 * s6];
    let a = [-c234 * s5, -s234 * s5, c5];
    let d6s5 = dh.d6 * s5;
    let p = [
        dh.a2 * c2 + dh.a3 * c23 + dh.d5 * s234 - d6s5 * c234,
        dh.a2 * s2 + dh.a3 * s23 - dh.d5 * c234 - d6s5 * s234,
        dh.d4 + dh.d6 * c5,
    ];
    // Frame 1 in frame 0: v ↦ (c1·vx + s1·vz, s1·vx − c1·vz, vy).
    let m = |v: [f64; 3]| [c1 * v[0] + s1 * v[2], s1 * v[0] - c1 * v[2], v[1]];
    let (n, o, a, p) = (m(n), m(o), m(a), m(p));
    #[rustfmt::skip]
    let r = Matrix3::new(
        n[0], o[0], a[0],
        n[1], o[1], a[1],
        n[2], o[2], a[2],
    );
    pose_from_parts(Vector3::new(p[0], p[1], p[2] + dh.d1), r)
}

/// One standard DH transform `Rz(θ)·Tz(d)·Tx(a)·Rx(α)` as a 4×4 matrix,
/// with `std` trigonometry.
pub fn dh_transform(theta: f64, d: f64, a: f64, alpha: f64) -> Matrix4<f64> {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    #[rustfmt::skip]
    let m = Matrix4::new(
        ct, -st * ca, st * sa, a * ct,
        st, ct * ca, -ct * sa, a * st,
        0.0, sa, ca, d,
        0.0, 0.0, 0.0, 1.0,
    );
    m
}

/// All seven DH frames 0…6 in frame 0, as the plain product of the six DH
/// matrices (frame 0 is the identity). The reference the closed form is
/// checked against, and the frames the Jacobian is built from.
pub fn dh_frames(dh: &DhParams, q: &Joints) -> [Matrix4<f64>; 7] {
    let mut frames = [Matrix4::identity(); 7];
    for (i, &(d, a, alpha)) in dh.table().iter().enumerate() {
        // A twist of exactly ±π/2 or 0: use exact sin/cos so that the
        // reference is not perturbed by cos(π/2) = 6e-17.
        let m = dh_transform(q[i], d, a, alpha);
        let m = exact_twist(m, alpha);
        frames[i + 1] = frames[i] * m;
    }
    frames
}

/// Replace the `cos α`, `sin α` entries by their exact values when α is 0
/// or ±π/2 (the only twists of UR arms).
fn exact_twist(mut m: Matrix4<f64>, alpha: f64) -> Matrix4<f64> {
    use std::f64::consts::FRAC_PI_2;
    let (sa, ca) = if alpha == 0.0 {
        (0.0, 1.0)
    } else if alpha == FRAC_PI_2 {
        (1.0, 0.0)
    } else if alpha == -FRAC_PI_2 {
        (-1.0, 0.0)
    } else {
        return m;
    };
    let (ct, st) = (m[(0, 0)], m[(1, 0)]);
    m[(0, 1)] = -st * ca;
    m[(0, 2)] = st * sa;
    m[(1, 1)] = ct * ca;
    m[(1, 2)] = -ct * sa;
    m[(2, 1)] = sa;
    m[(2, 2)] = ca;
    m
}

/// The geometric Jacobian of the point `tip` (a point rigidly attached to
/// frame 6, given in frame 0 for the configuration `q`): rows 0–2 map joint
/// rates to the point's linear velocity, rows 3–5 to the angular velocity,
/// both in frame 0.
pub fn jacobian(dh: &DhParams, q: &Joints, tip: &Vector3<f64>) -> Matrix6<f64> {
    let frames = dh_frames(dh, q);
    let mut j = Matrix6::zeros();
    for i in 0..6 {
        let f = &frames[i];
        let z = Vector3::new(f[(0, 2)], f[(1, 2)], f[(2, 2)]);
        let o = Vector3::new(f[(0, 3)], f[(1, 3)], f[(2, 3)]);
        let v = z.cross(&(tip - o));
        for r in 0..3 {
            j[(r, i)] = v[r];
            j[(r + 3, i)] = z[r];
        }
    }
    j
}
