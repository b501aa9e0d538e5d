//! Kinematics benchmarks: forward kinematics, all closed-form IK solutions
//! for one pose, and the `k` crate's Jacobian IK on the same URDF; and
//! mapping a 50-step plan to checked joint waypoints.
//!
//! Run with `cargo bench --bench robot -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use k::InverseKinematicsSolver;
use panelshield::robot::{Arm, ArmModel, Joints, Pose, base_to_base_link};

/// A fixed, well-conditioned working configuration of a UR3 pressing a
/// panel button in front of it, and 64 variations of it.
const HOME: Joints = [0.4, -1.3, 1.5, -1.8, -1.4, 0.6];

fn variations() -> Vec<Joints> {
    (0..64)
        .map(|i| {
            let t = f64::from(i) / 64.0;
            std::array::from_fn(|j| HOME[j] + 0.3 * (std::f64::consts::TAU * t + j as f64).sin())
        })
        .collect()
}

/// A `k` (nalgebra 0.30) isometry from one of ours (nalgebra 0.35).
fn to_k(p: &Pose) -> k::Isometry3<f64> {
    let t = p.translation.vector;
    let m = p.rotation.matrix();
    let r = k::nalgebra::Matrix3::from_fn(|i, j| m[(i, j)]);
    let rot =
        k::UnitQuaternion::from_rotation_matrix(&k::nalgebra::Rotation3::from_matrix_unchecked(r));
    k::Isometry3::from_parts(k::Translation3::new(t.x, t.y, t.z), rot)
}

fn kinematics(c: &mut Criterion) {
    let arm = Arm::new(ArmModel::Ur3);
    let configs = variations();
    let poses: Vec<Pose> = configs.iter().map(|q| arm.fk(q)).collect();

    c.bench_function("robot/fk", |b| b.iter(|| arm.fk(black_box(&HOME))));

    let home_pose = arm.fk(&HOME);
    c.bench_function("robot/ik_all_solutions", |b| {
        b.iter(|| {
            arm.ik(black_box(&home_pose), black_box(&HOME))
                .map(|s| s.len())
        })
    });
    let mut i = 0;
    c.bench_function("robot/ik_all_solutions_64_poses", |b| {
        b.iter(|| {
            i = (i + 1) % poses.len();
            arm.ik(black_box(&poses[i]), black_box(&configs[i]))
                .map(|s| s.len())
        })
    });

    // The `k` crate on the committed URDF, root `base_link`, tip `tool0`:
    // targets re-expressed in base_link, started 0.05 rad from the answer,
    // full Newton steps, 1e-10 m / 1e-10 rad tolerances (ours are 1e-10 with
    // residuals around 1e-15).
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/panelshield-robot/urdf/ur3.urdf"
    );
    let chain = k::Chain::<f64>::from_urdf_file(urdf).expect("URDF loads");
    let tip = chain.find("flange-tool0").expect("tool0 joint");
    let serial = k::SerialChain::from_end(tip);
    let solver = k::JacobianIkSolver::new(1e-10, 1e-10, 1.0, 100);
    let start: Vec<f64> = HOME.iter().map(|q| q + 0.05).collect();
    let target = to_k(&base_to_base_link(&home_pose));
    serial.set_joint_positions(&start).expect("within limits");
    solver.solve(&serial, &target).expect("k converges");
    let reached = serial.joint_positions();
    let err = (0..6)
        .map(|j| (reached[j] - HOME[j]).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-8, "k reached {reached:?}");
    c.bench_function("robot/k_jacobian_ik_one_solution", |b| {
        b.iter(|| {
            serial.set_joint_positions_unchecked(&start);
            solver.solve(&serial, black_box(&target)).is_ok()
        })
    });
}

/// A 50-step plan on the VFD panel (selector turns, camera checks, knob
/// set-points, button presses, waits), from the `ready_local` snapshot,
/// mapped to waypoints with every reachability check.
fn mapping(c: &mut Criterion) {
    use panelshield::ir::{Plan, Step, TriggerAction};
    use panelshield::robot::{Layout, ReachLimits, map_run};
    let panel = panelshield::ir::Panel::load("vfd").expect("vfd");
    let layout = Layout::from_panel(&panel).expect("layout");
    let cycle = |i: usize| -> Vec<Step> {
        let dir = if i.is_multiple_of(2) { "FWD" } else { "REV" };
        vec![
            Step::Selector {
                control: "direction_selector".into(),
                position: dir.into(),
            },
            Step::SafetyCheck {
                control: "ready_lamp".into(),
                condition: "ready".into(),
            },
            Step::SetPoint {
                control: "speed_knob".into(),
                value: 10.0 + 5.0 * i as f64,
                unit: "Hz".into(),
            },
            Step::ControlTrigger {
                control: "start_button".into(),
                action: TriggerAction::Press,
            },
            Step::Wait { seconds: 5.0 },
            Step::SafetyCheck {
                control: "zero_speed_lamp".into(),
                condition: "standstill".into(),
            },
            Step::ControlTrigger {
                control: "stop_button".into(),
                action: TriggerAction::Press,
            },
            Step::Wait { seconds: 10.0 },
            Step::Selector {
                control: "direction_selector".into(),
                position: "OFF".into(),
            },
            Step::Observe {
                control: "fault_lamp".into(),
            },
        ]
    };
    let plan = Plan::new((0..5).flat_map(cycle).collect());
    assert_eq!(plan.len(), 50);
    let snap = panel.snapshot("ready_local").expect("snapshot");
    let (s0, _) = panel.model.abstract_snapshot(snap).expect("abstract");
    let run = panel.model.simulate(&s0, &plan).expect("run");
    let arm = Arm::new(ArmModel::Ur3);
    let limits = ReachLimits::default();
    let m = map_run(&arm, &layout, &run, &limits);
    assert!(m.violations.is_empty(), "{:?}", m.violations);
    c.bench_function("robot/map_plan_50_steps", |b| {
        b.iter(|| {
            map_run(&arm, &layout, black_box(&run), &limits)
                .plan
                .waypoints
                .len()
        })
    });
}

criterion_group!(benches, kinematics, mapping);
criterion_main!(benches);
