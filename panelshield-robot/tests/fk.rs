//! Forward kinematics against the DH product and the committed URDFs; frame
//! conventions; rotation vectors.

mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use common::Rng;
use panelshield_robot::nalgebra::{Matrix3, Rotation3, Vector3};
use panelshield_robot::{
    Arm, ArmModel, JOINT_NAMES, JointKind, Pose, Tcp, UrdfChain, base_link_to_base,
    base_to_base_link, pose_error, pose_from_parts, pose_from_vector, pose_to_vector,
    reference_flange_pose, rotation_from_rotvec, rotvec_from_rotation, tool0_to_ros_flange,
};

fn assert_close(a: &Pose, b: &Pose, tol: f64, what: &str) {
    let e = pose_error(a, b);
    let entry = (a.to_homogeneous() - b.to_homogeneous()).amax();
    assert!(
        e.position <= tol && e.rotation <= tol && entry <= tol,
        "{what}: position {:e}, rotation {:e}, max entry {entry:e}",
        e.position,
        e.rotation
    );
}

#[test]
fn closed_form_matches_dh_product() {
    let mut rng = Rng(1);
    let mut n = 0;
    for model in ArmModel::ALL {
        let arm = Arm::new(model);
        for _ in 0..20_000 {
            let q = common::random_joints(&mut rng, &arm);
            assert_close(
                &arm.fk(&q),
                &reference_flange_pose(arm.dh(), &q),
                2e-15,
                "closed form vs DH",
            );
            n += 1;
        }
    }
    assert_eq!(n, 40_000);
}

#[test]
fn zero_pose_matches_the_controller() {
    // At all-zero joints the UR teach pendant shows the flange at
    // (a2 + a3, −(d4 + d6), d1 − d5) with the tool axis along −y: the arm
    // stretches along −x of the controller's base frame.
    for model in ArmModel::ALL {
        let dh = model.dh();
        let pose = Arm::new(model).fk(&[0.0; 6]);
        let expected = Vector3::new(dh.a2 + dh.a3, -(dh.d4 + dh.d6), dh.d1 - dh.d5);
        assert!(
            (pose.translation.vector - expected).amax() < 1e-15,
            "{model}"
        );
        let z = pose.rotation.matrix().column(2).into_owned();
        assert!(
            (z - Vector3::new(0.0, -1.0, 0.0)).amax() < 1e-15,
            "{model}: tool axis {z}"
        );
    }
    // UR3 numbers as printed by the pendant, in millimetres.
    let p = Arm::new(ArmModel::Ur3).fk(&[0.0; 6]).translation.vector * 1000.0;
    assert!(
        (p - Vector3::new(-456.9, -194.25, 66.55)).amax() < 1e-9,
        "{p}"
    );
}

#[test]
fn urdf_chain_matches_dh() {
    let mut rng = Rng(2);
    for model in ArmModel::ALL {
        let arm = Arm::new(model);
        let chain = UrdfChain::for_model(model, "base_link_inertia", "tool0").unwrap();
        let from_root = UrdfChain::for_model(model, "base_link", "tool0").unwrap();
        let flange = UrdfChain::for_model(model, "base_link_inertia", "flange").unwrap();
        let base = UrdfChain::for_model(model, "base_link", "base").unwrap();
        assert_eq!(chain.dof(), 6);
        let names: Vec<&str> = chain.movable().map(|j| j.name.as_str()).collect();
        assert_eq!(names, JOINT_NAMES);
        // The limits in the file are the model's.
        let limits = model.limits();
        for (j, joint) in chain.movable().enumerate() {
            assert_eq!(joint.kind, JointKind::Revolute);
            assert_eq!(
                joint.limit,
                (limits.lower[j], limits.upper[j], limits.velocity[j]),
                "{}",
                joint.name
            );
        }
        // `base` is the controller's frame, the same as the chain's frame 0.
        let base_pose = base.fk(&[]).unwrap();
        let inertia = UrdfChain::for_model(model, "base_link", "base_link_inertia").unwrap();
        assert_close(
            &base_pose,
            &inertia.fk(&[]).unwrap(),
            1e-15,
            "base vs base_link_inertia",
        );
        for _ in 0..5_000 {
            let q = common::random_joints(&mut rng, &arm);
            let dh = arm.fk_flange(&q);
            let urdf = chain.fk(&q).unwrap();
            assert_close(&urdf, &dh, 1e-12, "URDF tool0 vs DH");
            assert_close(
                &from_root.fk(&q).unwrap(),
                &base_to_base_link(&dh),
                1e-12,
                "URDF base_link",
            );
            assert_close(
                &flange.fk(&q).unwrap(),
                &tool0_to_ros_flange(&dh),
                1e-12,
                "URDF flange",
            );
        }
    }
}

#[test]
fn urdf_errors_are_reported() {
    assert!(UrdfChain::for_model(ArmModel::Ur3, "base_link", "no_such_link").is_err());
    assert!(UrdfChain::for_model(ArmModel::Ur3, "tool0", "base_link").is_err());
    assert!(UrdfChain::from_urdf_str("<robot", "a", "b").is_err());
    let chain = UrdfChain::for_model(ArmModel::Ur3, "base", "base").unwrap();
    assert_eq!(chain.dof(), 0);
    let six = UrdfChain::for_model(ArmModel::Ur3, "base_link", "tool0").unwrap();
    assert!(six.fk(&[0.0; 5]).is_err());
}

#[test]
fn base_link_is_rotated_pi_about_z() {
    let arm = Arm::new(ArmModel::Ur3e);
    let q = [0.4, -1.1, 1.3, -0.2, 0.9, 2.0];
    let base = arm.fk(&q);
    let link = base_to_base_link(&base);
    let (b, l) = (base.translation.vector, link.translation.vector);
    assert_eq!((l.x, l.y, l.z), (-b.x, -b.y, b.z));
    assert_close(&base_link_to_base(&link), &base, 0.0, "round trip");
}

#[test]
fn ros_flange_axes() {
    let tool0 = Arm::new(ArmModel::Ur3).fk(&[0.1, -1.0, 1.2, 0.3, -0.4, 0.5]);
    let flange = tool0_to_ros_flange(&tool0);
    let (t, f) = (tool0.rotation.matrix(), flange.rotation.matrix());
    assert_eq!(f.column(0), t.column(2));
    assert_eq!(f.column(1), -t.column(0));
    assert_eq!(f.column(2), -t.column(1));
}

#[test]
fn tcp_offset_is_applied_in_the_flange_frame() {
    let tcp = Tcp::from_vector(&[0.0, 0.0, 0.15, 0.0, 0.0, FRAC_PI_2]).unwrap();
    let arm = Arm::new(ArmModel::Ur3);
    let with = arm.with_tcp(tcp);
    let q = [0.2, -1.4, 1.1, -1.2, -1.5, 0.7];
    let flange = arm.fk(&q);
    let tool = with.fk(&q);
    let along = tool.translation.vector - flange.translation.vector;
    let z = flange.rotation.matrix().column(2).into_owned();
    assert!((along - z * 0.15).amax() < 1e-15);
    assert_close(&tcp.remove(&tool), &flange, 1e-15, "remove");
    assert!(Tcp::from_vector(&[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]).is_err());
}

#[test]
fn jacobian_matches_finite_differences() {
    let mut rng = Rng(3);
    let arm = Arm::new(ArmModel::Ur3)
        .with_tcp(Tcp::from_vector(&[0.01, 0.02, 0.1, 0.0, 0.3, 0.0]).unwrap());
    for _ in 0..200 {
        let q = common::random_joints(&mut rng, &arm);
        let j = arm.jacobian(&q);
        let p0 = arm.fk(&q);
        let h = 1e-6;
        for i in 0..6 {
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let (pp, pm) = (arm.fk(&qp), arm.fk(&qm));
            let v = (pp.translation.vector - pm.translation.vector) / (2.0 * h);
            let w = (rotvec_from_rotation(&(pp.rotation * p0.rotation.inverse()))
                - rotvec_from_rotation(&(pm.rotation * p0.rotation.inverse())))
                / (2.0 * h);
            for r in 0..3 {
                assert!((j[(r, i)] - v[r]).abs() < 1e-8, "linear ({r},{i})");
                assert!((j[(r + 3, i)] - w[r]).abs() < 1e-8, "angular ({r},{i})");
            }
        }
    }
}

/// Rotation vectors: random, tiny, near π, exactly π and axis-aligned.
#[test]
fn rotation_vector_round_trips() {
    let mut rng = Rng(4);
    let mut cases: Vec<Vector3<f64>> = Vec::new();
    for _ in 0..20_000 {
        let axis = Vector3::new(rng.normal(), rng.normal(), rng.normal()).normalize();
        let angle = match rng.u64() % 5 {
            0 => rng.range(0.0, PI),
            1 => 10f64.powf(rng.range(-17.0, -3.0)),
            2 => PI - 10f64.powf(rng.range(-16.0, -3.0)),
            3 => PI,
            _ => rng.range(2.0, PI),
        };
        cases.push(axis * angle);
    }
    for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
        for angle in [0.0, 1e-300, 1e-12, FRAC_PI_2, PI - 1e-12, PI] {
            cases.push(axis * angle);
            cases.push(-axis * angle);
        }
    }
    for v in &cases {
        let r = rotation_from_rotvec(v);
        // A proper rotation, agreeing with nalgebra's own construction.
        let m = r.matrix();
        let ortho = (m.transpose() * m - Matrix3::identity()).amax();
        assert!(ortho < 2e-15, "{v}: {ortho:e}");
        let reference = Rotation3::from_scaled_axis(*v);
        let diff = (m - reference.matrix()).amax();
        assert!(diff < 2e-15, "{v}: {diff:e}");
        // Back to a vector: the same rotation, angle in [0, π].
        let back = rotvec_from_rotation(&r);
        assert!(back.norm() <= PI + 1e-15);
        let again = rotation_from_rotvec(&back);
        let again_diff = (again.matrix() - m).amax();
        assert!(again_diff < 2e-15, "{v} -> {back}: {again_diff:e}");
        // The vector itself comes back unless the angle is π (where ±v are
        // the same rotation).
        if v.norm() < PI - 1e-6 {
            assert!(
                (back - v).amax() <= 1e-15 * (1.0 + v.norm()),
                "{v} -> {back}"
            );
        } else {
            assert!(
                (back - v).amax() < 1e-9 || (back + v).amax() < 1e-9,
                "{v} -> {back}"
            );
        }
    }
    // Exactly π about x: the positive axis is chosen.
    let flip =
        Rotation3::from_matrix_unchecked(Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)));
    assert_eq!(rotvec_from_rotation(&flip), Vector3::new(PI, 0.0, 0.0));
}

#[test]
fn pose_vector_round_trip() {
    let mut rng = Rng(5);
    for _ in 0..2_000 {
        let pose = pose_from_parts(
            Vector3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            ),
            rng.rotation(),
        );
        let v = pose_to_vector(&pose);
        assert_close(&pose_from_vector(&v), &pose, 2e-15, "pose vector");
    }
}
