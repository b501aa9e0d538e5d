//! Inverse kinematics: FK→IK round trips (random, near-singular and
//! axis-aligned configurations), a numerical-IK oracle in both directions,
//! unreachable targets, limits, seeds and TCP offsets.
//!
//! `PANELSHIELD_IK_CASES` sets the number of round-trip cases (the default
//! keeps the debug run well under a minute); the README records a 10⁶-case
//! release run.
#![allow(clippy::needless_range_loop)] // Parallel arrays indexed by joint.

mod common;

use std::f64::consts::{PI, TAU};

use common::{HALF_PI, Rng, joint_diff, joint_tolerance};
use panelshield_robot::nalgebra::{Matrix3, Matrix6, Vector3, Vector6};
use panelshield_robot::{
    ACCEPT_TOLERANCE, Arm, ArmModel, DUPLICATE_TOLERANCE, IkError, IkSolutions, JointLimits,
    Joints, Pose, Tcp, UnreachableReason, pose_error, pose_from_parts, reference_flange_pose,
    rotvec_from_rotation,
};

/// The reference pose of the arm's TCP: DH product with std trigonometry.
fn reference_pose(arm: &Arm, q: &Joints) -> Pose {
    arm.tcp().apply(&reference_flange_pose(arm.dh(), q))
}

#[derive(Default, Debug)]
struct Stats {
    cases: usize,
    solutions: usize,
    max_position: f64,
    max_rotation: f64,
    /// The same over solutions with no singularity flag.
    max_position_plain: f64,
    max_rotation_plain: f64,
    /// Largest joint difference to the original among well-conditioned
    /// cases (σ_min ≥ 1e-3; every eighth case is sampled).
    max_joint_regular: f64,
    /// Cases whose match needed the conditioning-widened tolerance.
    widened: usize,
    wrist_singular: usize,
    shoulder_singular: usize,
    elbow_singular: usize,
    misses: Vec<String>,
    /// The configuration with the largest residual, and that residual.
    worst: Option<(Joints, f64)>,
    /// The configuration with the largest position residual.
    worst_position: Option<(Joints, f64)>,
}

impl Stats {
    fn report(&self, what: &str) {
        eprintln!(
            "{what}: {} cases, {} solutions ({:.2}/case), max position error {:e} m, max rotation error {:e} rad, \
             max joint error (regular) {:e} rad, widened matches {}, singular solutions: wrist {} shoulder {} elbow {}, misses {}",
            self.cases,
            self.solutions,
            self.solutions as f64 / self.cases.max(1) as f64,
            self.max_position,
            self.max_rotation,
            self.max_joint_regular,
            self.widened,
            self.wrist_singular,
            self.shoulder_singular,
            self.elbow_singular,
            self.misses.len()
        );
        eprintln!(
            "{what}: solutions without singularity flags: max position error {:e} m, max rotation error {:e} rad",
            self.max_position_plain, self.max_rotation_plain
        );
        if let Some((q, e)) = self.worst {
            eprintln!("{what}: largest residual {e:e} at {q:?}");
        }
        if let Some((q, e)) = self.worst_position {
            eprintln!("{what}: largest position residual {e:e} m at {q:?}");
        }
    }

    fn assert_clean(&self, min_cases: usize) {
        assert!(
            self.cases >= min_cases,
            "nothing was tested ({} cases)",
            self.cases
        );
        assert!(
            self.misses.is_empty(),
            "{} misses, first: {}",
            self.misses.len(),
            self.misses
                .iter()
                .take(5)
                .cloned()
                .collect::<Vec<_>>()
                .join("\n")
        );
        assert!(self.max_position <= ACCEPT_TOLERANCE && self.max_rotation <= ACCEPT_TOLERANCE);
    }
}

/// Check every property of the solutions for the pose of `q`; returns the
/// solutions.
fn round_trip(arm: &Arm, q: &Joints, seed: &Joints, stats: &mut Stats) -> Option<IkSolutions> {
    stats.cases += 1;
    let target = reference_pose(arm, q);
    let sols = match arm.ik(&target, seed) {
        Ok(s) => s,
        Err(e) => {
            stats.misses.push(format!("{q:?}: {e}"));
            return None;
        }
    };
    stats.solutions += sols.len();
    let mut prev = 0.0;
    for (i, s) in sols.iter().enumerate() {
        if !arm.limits().contains(&s.joints) {
            stats
                .misses
                .push(format!("{q:?}: solution {:?} outside limits", s.joints));
        }
        let e = pose_error(&reference_pose(arm, &s.joints), &target);
        stats.max_position = stats.max_position.max(e.position);
        stats.max_rotation = stats.max_rotation.max(e.rotation);
        if !s.singular.any() {
            stats.max_position_plain = stats.max_position_plain.max(e.position);
            stats.max_rotation_plain = stats.max_rotation_plain.max(e.rotation);
        }
        let w = e.position.max(e.rotation);
        if stats.worst.is_none_or(|(_, b)| w > b) {
            stats.worst = Some((*q, w));
        }
        if stats.worst_position.is_none_or(|(_, b)| e.position > b) {
            stats.worst_position = Some((*q, e.position));
        }
        if !(e.position <= ACCEPT_TOLERANCE && e.rotation <= ACCEPT_TOLERANCE) {
            stats
                .misses
                .push(format!("{q:?}: solution {:?} has error {e:?}", s.joints));
        }
        let d = arm.distance(&s.joints, seed);
        if d < prev {
            stats
                .misses
                .push(format!("{q:?}: solutions not sorted by distance"));
        }
        prev = d;
        for t in &sols.as_slice()[..i] {
            if joint_diff(&t.joints, &s.joints) <= DUPLICATE_TOLERANCE {
                stats
                    .misses
                    .push(format!("{q:?}: duplicate solutions {:?}", s.joints));
            }
        }
        stats.wrist_singular += usize::from(s.singular.wrist);
        stats.shoulder_singular += usize::from(s.singular.shoulder);
        stats.elbow_singular += usize::from(s.singular.elbow);
    }
    let best = sols
        .iter()
        .map(|s| joint_diff(&s.joints, q))
        .fold(f64::INFINITY, f64::min);
    if best > 1e-9 {
        let tol = joint_tolerance(arm, q);
        if best <= tol {
            stats.widened += 1;
        } else {
            stats.misses.push(format!(
                "{q:?} (seed {seed:?}): original not among {} solutions (nearest {best:e}, tolerance {tol:e}): {:?}",
                sols.len(),
                sols.iter().map(|s| s.joints).collect::<Vec<_>>()
            ));
        }
    } else if stats.cases.is_multiple_of(8) && common::sigma_min(arm, q) >= 1e-3 {
        // Sampled: the SVD is the costliest part of a debug run.
        stats.max_joint_regular = stats.max_joint_regular.max(best);
    }
    Some(sols)
}

/// Wrap into the joint's limits (elbow ±π, others ±2π).
fn into_limits(arm: &Arm, mut q: Joints) -> Joints {
    let l = arm.limits();
    for j in 0..6 {
        while q[j] > l.upper[j] {
            q[j] -= TAU;
        }
        while q[j] < l.lower[j] {
            q[j] += TAU;
        }
    }
    q
}

/// Configurations at and near the wrist singularity (q5 = 0, ±π, ±2π).
fn near_wrist_singular(rng: &mut Rng, arm: &Arm) -> Joints {
    let mut q = common::random_joints(rng, arm);
    let base = rng.pick(&[0.0, PI, -PI, TAU, -TAU]);
    let offset = rng.pick(&[
        0.0, 1e-300, 1e-15, 1e-13, 1e-12, 3e-12, 1e-11, 1e-10, 1e-9, 1e-7, 1e-5, 1e-3,
    ]);
    let sign = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
    q[4] = base + sign * offset;
    into_limits(arm, q)
}

/// Configurations whose flange orientation is axis-aligned: q1, q5, q6 and
/// q2 + q3 + q4 multiples of π/2.
fn axis_aligned(rng: &mut Rng, arm: &Arm) -> Joints {
    let k = |rng: &mut Rng| (rng.u64() % 9) as f64 - 4.0;
    let mut q = common::random_joints(rng, arm);
    q[0] = k(rng) * HALF_PI;
    q[4] = k(rng) * HALF_PI;
    q[5] = k(rng) * HALF_PI;
    if rng.unit() < 0.3 {
        q[1] = k(rng) * HALF_PI;
        q[2] = rng.pick(&[0.0, HALF_PI, -HALF_PI, PI]);
    }
    let q234 = k(rng) * HALF_PI;
    q[3] = q234 - q[1] - q[2];
    into_limits(arm, q)
}

/// Configurations at the elbow (q3 = 0, ±π) and shoulder (wrist point on
/// the shoulder axis line) singularities.
fn elbow_or_shoulder_singular(rng: &mut Rng, arm: &Arm) -> Joints {
    let mut q = common::random_joints(rng, arm);
    if rng.unit() < 0.5 {
        q[2] = rng.pick(&[0.0, PI, -PI, 1e-12, -1e-10, 1e-8]);
        return q;
    }
    // X₁ = a2·c2 + a3·c23 + d5·s234 = 0: choose q3 and q234, solve for q2.
    let dh = arm.dh();
    let q234 = q[1] + q[2] + q[3];
    let k = -dh.d5 * q234.sin();
    let (k1, k2) = (dh.a2 + dh.a3 * q[2].cos(), dh.a3 * q[2].sin());
    // k1·c2 − k2·s2 = k  ⇔  R·cos(q2 + φ) = k.
    let radius = k1.hypot(k2);
    if k.abs() > radius {
        return q;
    }
    let phi = k2.atan2(k1);
    let sign = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
    q[1] = sign * (k / radius).acos() - phi;
    q[3] = q234 - q[1] - q[2];
    into_limits(arm, q)
}

#[test]
fn fk_ik_round_trip() {
    let total = common::case_count(30_000);
    let mut rng = Rng(0x5EED_0001);
    let arms = [Arm::new(ArmModel::Ur3), Arm::new(ArmModel::Ur3e)];
    let mut stats = Stats::default();
    let mut families = [0usize; 4];
    let mut widened = [0usize; 4];
    for i in 0..total {
        let arm = &arms[i % 2];
        let family = match i % 20 {
            0..=15 => 0,
            16 | 17 => 1,
            18 => 2,
            _ => 3,
        };
        families[family] += 1;
        let q = match family {
            0 => common::random_joints(&mut rng, arm),
            1 => near_wrist_singular(&mut rng, arm),
            2 => axis_aligned(&mut rng, arm),
            _ => elbow_or_shoulder_singular(&mut rng, arm),
        };
        // Regular cases alternate between the original and an unrelated
        // seed; the singular families seed with the original, since at a
        // wrist singularity q6 comes from the seed by design.
        let seed = if family == 0 && i % 4 == 0 {
            common::random_joints(&mut rng, arm)
        } else {
            q
        };
        let before = stats.widened;
        round_trip(arm, &q, &seed, &mut stats);
        widened[family] += stats.widened - before;
    }
    stats.report("fk_ik_round_trip");
    eprintln!(
        "families (random, wrist, axis-aligned, elbow/shoulder): {families:?}, widened matches per family: {widened:?}"
    );
    stats.assert_clean(total);
    if total >= 2_000 {
        assert!(
            stats.wrist_singular > 0 && stats.shoulder_singular > 0 && stats.elbow_singular > 0
        );
    }
}

#[test]
fn seed_picks_representation_and_nearest_solution() {
    let mut rng = Rng(7);
    let arm = Arm::new(ArmModel::Ur3);
    let mut stats = Stats::default();
    for _ in 0..2_000 {
        let q = common::random_joints(&mut rng, &arm);
        let Some(sols) = round_trip(&arm, &q, &q, &mut stats) else {
            continue;
        };
        // Seeded with the original, the first solution is the original
        // itself, in the same representation (no 2π jumps).
        let sel = sols.selected().joints;
        let raw = (0..6).map(|j| (sel[j] - q[j]).abs()).fold(0.0, f64::max);
        assert!(raw <= joint_tolerance(&arm, &q), "{q:?} -> {sel:?}");
        // It is the argmin of the weighted distance.
        let best = sols
            .iter()
            .map(|s| arm.distance(&s.joints, &q))
            .fold(f64::INFINITY, f64::min);
        assert_eq!(arm.distance(&sel, &q), best);
        // Every solution is in its representation nearest the seed.
        for s in &sols {
            for j in 0..6 {
                for k in [-1.0, 1.0] {
                    let alt = s.joints[j] + k * TAU;
                    if arm.limits().lower[j] <= alt && alt <= arm.limits().upper[j] {
                        assert!((alt - q[j]).abs() >= (s.joints[j] - q[j]).abs() - 1e-12);
                    }
                }
            }
        }
    }
    stats.assert_clean(2_000);
}

#[test]
fn wrist_singularity_takes_q6_from_the_seed() {
    let arm = Arm::new(ArmModel::Ur3e);
    let mut rng = Rng(8);
    for _ in 0..500 {
        let mut q = common::random_joints(&mut rng, &arm);
        q[4] = rng.pick(&[0.0, PI, -PI]);
        let target = arm.fk(&q);
        for _ in 0..4 {
            let mut seed = common::random_joints(&mut rng, &arm);
            seed[4] = q[4];
            let sols = arm.ik(&target, &seed).expect("reachable");
            let singular: Vec<_> = sols.iter().filter(|s| s.singular.wrist).collect();
            assert!(!singular.is_empty(), "{q:?}");
            for s in singular {
                // The seed's q6, unless it put the elbow out of reach (then
                // the nearest reachable one, with the arm stretched or
                // folded).
                assert!(
                    s.joints[5] == seed[5] || s.singular.elbow,
                    "q6 {} vs seed {}",
                    s.joints[5],
                    seed[5]
                );
                let e = pose_error(&reference_pose(&arm, &s.joints), &target);
                assert!(e.position <= 1e-10 && e.rotation <= 1e-10);
            }
            // Seeded with the original, the original itself comes back: the
            // family q4 ± q6 is resolved by the seed.
            let own = arm.ik(&target, &q).expect("reachable");
            let found = own.iter().any(|s| joint_diff(&s.joints, &q) <= 1e-9);
            assert!(found, "{q:?} seed {seed:?}");
        }
    }
}

#[test]
fn tcp_round_trip_and_flange_variant() {
    let mut rng = Rng(9);
    let tcp = Tcp::from_vector(&[0.02, -0.01, 0.18, 0.1, -0.2, 0.3]).unwrap();
    let mut stats = Stats::default();
    for model in ArmModel::ALL {
        let arm = Arm::new(model).with_tcp(tcp);
        for _ in 0..1_000 {
            let q = common::random_joints(&mut rng, &arm);
            round_trip(&arm, &q, &q, &mut stats);
            // The flange variant ignores the TCP.
            let flange = arm.fk_flange(&q);
            let sols = arm.ik_flange(&flange, &q).unwrap();
            assert!(
                sols.iter()
                    .any(|s| joint_diff(&s.joints, &q) <= joint_tolerance(&arm, &q))
            );
            for s in &sols {
                assert!(pose_error(&arm.fk_flange(&s.joints), &flange).position <= 1e-10);
            }
        }
    }
    stats.assert_clean(2_000);
}

#[test]
fn unreachable_targets_are_reported() {
    let arm = Arm::new(ArmModel::Ur3);
    let seed = [0.0; 6];
    // Far away.
    let far = pose_from_parts(Vector3::new(1.5, 0.3, 0.2), Matrix3::identity());
    match arm.ik(&far, &seed) {
        Err(IkError::Unreachable {
            reason: UnreachableReason::OutOfReach { distance, min, max },
        }) => assert!(distance > max && min < max, "{distance} {min} {max}"),
        other => panic!("expected OutOfReach, got {other:?}"),
    }
    // Tool pointing down with the wrist point on the base axis.
    let mut down = Matrix3::identity();
    down[(1, 1)] = -1.0;
    down[(2, 2)] = -1.0;
    let d6 = arm.dh().d6;
    let on_axis = pose_from_parts(Vector3::new(0.0, 0.0, 0.35 - d6), down);
    match arm.ik(&on_axis, &seed) {
        Err(IkError::Unreachable {
            reason: UnreachableReason::WristNearBaseAxis { distance, radius },
        }) => assert!(distance < 1e-12 && (radius - arm.dh().d4).abs() < 1e-15),
        other => panic!("expected WristNearBaseAxis, got {other:?}"),
    }
    // Joint limits: q1 restricted to [1.0, 1.2].
    let mut limits = arm.limits().to_owned();
    limits.lower[0] = 1.0;
    limits.upper[0] = 1.2;
    let narrow = arm.with_limits(limits).unwrap();
    let mut rng = Rng(10);
    let (mut inside, mut rejected) = (0, 0);
    for _ in 0..300 {
        let mut q = common::random_joints(&mut rng, &arm);
        q[0] = rng.range(1.0, 1.2);
        let sols = narrow
            .ik(&arm.fk(&q), &q)
            .expect("q itself is within the limits");
        assert!(sols.iter().all(|s| (1.0..=1.2).contains(&s.joints[0])));
        assert!(
            sols.iter()
                .any(|s| joint_diff(&s.joints, &q) <= joint_tolerance(&arm, &q))
        );
        inside += 1;
        q[0] = -2.0;
        match narrow.ik(&arm.fk(&q), &q) {
            Ok(sols) => assert!(sols.iter().all(|s| (1.0..=1.2).contains(&s.joints[0]))),
            Err(IkError::Unreachable {
                reason: UnreachableReason::JointLimits { branches },
            }) => {
                assert!(branches > 0);
                rejected += 1;
            }
            Err(e) => panic!("{e}"),
        }
    }
    assert!(inside == 300 && rejected > 0, "{rejected}");
}

#[test]
fn invalid_inputs_are_errors() {
    let arm = Arm::new(ArmModel::Ur3);
    let good = arm.fk(&[0.1, -1.0, 1.0, -1.0, -1.5, 0.0]);
    let mut nan = good;
    nan.translation.vector.x = f64::NAN;
    assert!(matches!(
        arm.ik(&nan, &[0.0; 6]),
        Err(IkError::InvalidTarget(_))
    ));
    let skewed = pose_from_parts(good.translation.vector, good.rotation.matrix() * 1.001);
    assert!(matches!(
        arm.ik(&skewed, &[0.0; 6]),
        Err(IkError::InvalidTarget(_))
    ));
    let mirror = pose_from_parts(good.translation.vector, -good.rotation.matrix());
    assert!(matches!(
        arm.ik(&mirror, &[0.0; 6]),
        Err(IkError::InvalidTarget(_))
    ));
    let mut seed = [0.0; 6];
    seed[3] = f64::INFINITY;
    assert!(matches!(
        arm.ik(&good, &seed),
        Err(IkError::NonFiniteSeed { joint: 3, .. })
    ));
    // Invalid models and limits.
    let mut dh = arm.dh().to_owned();
    dh.a3 = 0.0;
    assert!(Arm::from_dh(dh, *arm.limits()).is_err());
    let mut limits: JointLimits = *arm.limits();
    limits.lower[2] = 5.0;
    assert!(arm.with_limits(limits).is_err());
    assert!(arm.with_weights([1.0, 1.0, 0.0, 1.0, 1.0, 1.0]).is_err());
}

/// Damped least squares from several starts, polished by Newton steps; the
/// result is trusted only if the reference forward kinematics confirms it.
fn numeric_ik(arm: &Arm, target: &Pose, rng: &mut Rng, starts: usize) -> Vec<Joints> {
    let mut found = Vec::new();
    for _ in 0..starts {
        let mut q = common::random_joints(rng, arm);
        for it in 0..80 {
            let pose = arm.fk(&q);
            let dp = target.translation.vector - pose.translation.vector;
            let dw = rotvec_from_rotation(&(target.rotation * pose.rotation.inverse()));
            let e = Vector6::new(dp.x, dp.y, dp.z, dw.x, dw.y, dw.z);
            if e.amax() < 1e-14 {
                break;
            }
            let j = arm.jacobian(&q);
            let lambda2 = if it < 60 { 1e-4 } else { 0.0 };
            let a = j.transpose() * j + Matrix6::identity() * lambda2;
            let Some(dq) = a.lu().solve(&(j.transpose() * e)) else {
                break;
            };
            let step = dq.amax();
            let scale = if step > 0.5 { 0.5 / step } else { 1.0 };
            for k in 0..6 {
                q[k] += dq[k] * scale;
            }
        }
        let q = into_limits(arm, q.map(|x| (x + PI).rem_euclid(TAU) - PI));
        let e = pose_error(&reference_pose(arm, &q), target);
        if e.position <= 1e-11 && e.rotation <= 1e-11 && arm.limits().contains(&q) {
            found.push(q);
        }
    }
    found
}

/// Both directions against an independent numerical solver: whatever it
/// finds, the closed form returns too; and when the closed form says
/// unreachable, the numerical solver finds nothing.
#[test]
fn numeric_oracle_agrees() {
    let poses = common::case_count(30_000) / 200;
    let mut rng = Rng(11);
    let (mut confirmed, mut unreachable, mut checked) = (0, 0, 0);
    for i in 0..poses.max(50) {
        let arm = Arm::new(if i % 2 == 0 {
            ArmModel::Ur3
        } else {
            ArmModel::Ur3e
        });
        let target = if i % 3 == 0 {
            reference_pose(&arm, &common::random_joints(&mut rng, &arm))
        } else {
            common::random_pose(&mut rng, 0.55)
        };
        let numeric = numeric_ik(&arm, &target, &mut rng, 12);
        checked += 1;
        match arm.ik(&target, &[0.0; 6]) {
            Ok(sols) => {
                for q in &numeric {
                    let near = sols
                        .iter()
                        .map(|s| joint_diff(&s.joints, q))
                        .fold(f64::INFINITY, f64::min);
                    assert!(
                        near <= joint_tolerance(&arm, q) + 1e-8,
                        "numeric solution {q:?} missing from {:?} (nearest {near:e})",
                        sols.iter().map(|s| s.joints).collect::<Vec<_>>()
                    );
                    confirmed += 1;
                }
            }
            Err(IkError::Unreachable { reason }) => {
                assert!(
                    numeric.is_empty(),
                    "closed form says {reason}, numeric found {numeric:?}"
                );
                unreachable += 1;
            }
            Err(e) => panic!("{e}"),
        }
    }
    eprintln!(
        "numeric oracle: {checked} poses, {confirmed} numeric solutions confirmed, {unreachable} unreachable"
    );
    assert!(
        confirmed >= checked / 3 && unreachable > 0,
        "oracle too weak: {confirmed} {unreachable}"
    );
}
