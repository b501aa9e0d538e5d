//! Plan steps → TCP targets → joint waypoints: the geometry of each
//! primitive (checked by forward kinematics of the waypoints), and the
//! reachability violations (`reach`) with their step indices.

use nalgebra::{Rotation3, Vector3};
use panelshield_ir::{Panel, Plan, Run};
use panelshield_robot::{
    Arm, ArmModel, Layout, Motion, REACH_TAG, ReachCause, ReachLimits, RobotPlan, SingularKind,
    Speeds, TOGGLE_CLEARANCE, UnreachableReason, Waypoint, check_plan, check_plan_all, map_run,
    pose_error, pose_from_vector, pose_to_vector,
};

const MINI: &str = include_str!("fixtures/mini.toml");

fn panel(text: &str) -> Panel {
    Panel::from_toml("mini.toml", text).unwrap_or_else(|e| panic!("{e}"))
}

fn run(p: &Panel, snapshot: &str, plan: &str) -> Run {
    let plan = Plan::from_json(plan).unwrap_or_else(|e| panic!("{e}"));
    let (s0, _) = p
        .model
        .abstract_snapshot(p.snapshot(snapshot).unwrap())
        .unwrap();
    p.model
        .simulate(&s0, &plan)
        .unwrap_or_else(|e| panic!("{e}"))
}

fn setup(plan: &str) -> (Arm, Layout, RobotPlan) {
    setup_from("idle", plan)
}

fn setup_from(snapshot: &str, plan: &str) -> (Arm, Layout, RobotPlan) {
    let p = panel(MINI);
    let layout = Layout::from_panel(&p).unwrap_or_else(|e| panic!("{e}"));
    let arm = Arm::new(ArmModel::Ur3);
    let r = run(&p, snapshot, plan);
    let rp = check_plan(&arm, &layout, &r).unwrap_or_else(|v| panic!("{v}"));
    (arm.with_tcp(*layout.tcp()), layout, rp)
}

fn names(rp: &RobotPlan, index: usize) -> Vec<&str> {
    rp.step_waypoints(index)
        .map(|w| w.target_name.as_str())
        .collect()
}

fn get<'a>(rp: &'a RobotPlan, index: usize, name: &str) -> &'a Waypoint {
    rp.step_waypoints(index)
        .find(|w| w.target_name == name)
        .unwrap_or_else(|| panic!("step {index} has no `{name}`: {:?}", names(rp, index)))
}

/// The panel's outward normal in the base frame.
fn normal(layout: &Layout) -> Vector3<f64> {
    layout.panel_pose().rotation * Vector3::z()
}

fn fk(arm: &Arm, w: &Waypoint) -> panelshield_robot::Pose {
    arm.fk(&w.joints)
}

#[test]
fn every_waypoint_reproduces_its_pose() {
    let (arm, _, rp) = setup(
        r#"{"steps": [
            {"primitive": "mode_switch", "control": "power_switch", "mode": "ON"},
            {"primitive": "selector", "control": "direction_selector", "position": "FWD"},
            {"primitive": "set_point", "control": "speed_knob", "value": 20, "unit": "Hz"},
            {"primitive": "safety_check", "control": "run_lamp", "condition": "running"},
            {"primitive": "control_trigger", "control": "start_button", "action": "press"},
            {"primitive": "wait", "seconds": 2},
            {"primitive": "observe", "control": "run_lamp"},
            {"primitive": "control_trigger", "control": "estop_button", "action": "press"},
            {"primitive": "control_trigger", "control": "estop_button", "action": "release"},
            {"primitive": "set_point", "control": "trim_knob", "value": 40, "unit": "%"},
            {"primitive": "control_trigger", "control": "power_switch", "action": "toggle"}
        ]}"#,
    );
    assert_eq!(rp.steps.len(), 11);
    for w in &rp.waypoints {
        let e = pose_error(&fk(&arm, w), &pose_from_vector(&w.pose));
        assert!(e.position < 1e-9 && e.rotation < 1e-9, "{w:?}: {e:?}");
        assert!(arm.limits().contains(&w.joints));
    }
    // One IK branch for the whole plan.
    let b0 = panelshield_robot::Branch::of(&arm, &rp.waypoints[0].joints);
    assert!(
        rp.waypoints
            .iter()
            .all(|w| panelshield_robot::Branch::of(&arm, &w.joints) == b0)
    );
    // A wait has no motion but a dwell.
    assert_eq!(rp.step_waypoints(6).count(), 0);
    assert_eq!(rp.steps[5].dwell, Some(2.0));
    assert_eq!(names(&rp, 4), ["view"]);
    assert_eq!(names(&rp, 9), ["approach", "grip", "twist", "retreat"]);
}

#[test]
fn a_selector_turn_is_a_pure_wrist_3_rotation_by_the_angle_difference() {
    // OFF (0°) → FWD (−45°, clockwise seen facing the panel), then FWD → REV
    // (+45°).
    let (arm, layout, rp) = setup(
        r#"{"steps": [
            {"primitive": "selector", "control": "direction_selector", "position": "FWD"},
            {"primitive": "mode_switch", "control": "direction_selector", "mode": "REV"}
        ]}"#,
    );
    for (index, delta_deg) in [(1usize, -45.0f64), (2, 90.0)] {
        assert_eq!(names(&rp, index), ["approach", "grip", "turn", "retreat"]);
        let grip = get(&rp, index, "grip");
        let turn = get(&rp, index, "turn");
        assert_eq!(grip.motion, Motion::MoveL);
        assert_eq!(turn.motion, Motion::MoveJ);
        assert!(grip.contact && turn.contact);
        // Only wrist 3 moves, by −Δ (the tool points into the panel, so a
        // counter-clockwise knob turn is a clockwise tool turn).
        for j in 0..5 {
            assert_eq!(grip.joints[j], turn.joints[j], "joint {j}");
        }
        let dq6 = turn.joints[5] - grip.joints[5];
        assert!((dq6 + delta_deg.to_radians()).abs() < 1e-12, "Δq6 = {dq6}");
        // FK: the TCP stays put and turns about the panel normal by Δ.
        let (a, b) = (fk(&arm, grip), fk(&arm, turn));
        assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
        let about_normal = Rotation3::from_axis_angle(
            &nalgebra::Unit::new_normalize(normal(&layout)),
            delta_deg.to_radians(),
        );
        let want = about_normal * a.rotation;
        assert!(
            (want.matrix() - b.rotation.matrix()).norm() < 1e-12,
            "the grip turns about the normal by {delta_deg}°"
        );
        // The retreat backs off along the normal by the approach distance,
        // keeping the turned grasp.
        let r = fk(&arm, get(&rp, index, "retreat"));
        let back = r.translation.vector - b.translation.vector;
        assert!((back - normal(&layout) * 0.06).norm() < 1e-12, "{back}");
        assert!((r.rotation.matrix() - b.rotation.matrix()).norm() < 1e-12);
    }
    // A turn to where the selector already is needs no motion.
    let (_, _, rp) = setup(
        r#"{"steps": [{"primitive": "selector", "control": "direction_selector", "position": "OFF"}]}"#,
    );
    assert!(rp.waypoints.is_empty());
    assert!(
        rp.steps[0]
            .note
            .as_deref()
            .unwrap_or("")
            .contains("already")
    );
}

#[test]
fn a_button_press_moves_along_the_normal_by_the_press_depth() {
    let (arm, layout, rp) = setup(
        r#"{"steps": [
            {"primitive": "control_trigger", "control": "start_button", "action": "press"},
            {"primitive": "control_trigger", "control": "start_button", "action": "release"}
        ]}"#,
    );
    assert_eq!(names(&rp, 1), ["approach", "contact", "press", "retreat"]);
    let n = normal(&layout);
    let approach = fk(&arm, get(&rp, 1, "approach"));
    let contact = fk(&arm, get(&rp, 1, "contact"));
    let press = fk(&arm, get(&rp, 1, "press"));
    let retreat = fk(&arm, get(&rp, 1, "retreat"));
    // The contact is the button face: the layout's `at` in the base frame.
    let face = layout.panel_point(&Vector3::new(0.03, 0.02, 0.015));
    assert!((contact.translation.vector - face).norm() < 1e-12);
    let d = press.translation.vector - contact.translation.vector;
    assert!((d + n * 0.005).norm() < 1e-12, "press depth along −n: {d}");
    let a = approach.translation.vector - contact.translation.vector;
    assert!(
        (a - n * 0.06).norm() < 1e-12,
        "approach offset along n: {a}"
    );
    assert!(pose_error(&retreat, &approach).position < 1e-12);
    // The tool points into the panel.
    let tool_z = contact.rotation * Vector3::z();
    assert!((tool_z + n).norm() < 1e-12);
    assert_eq!(get(&rp, 1, "approach").motion, Motion::MoveJ);
    for t in ["contact", "press", "retreat"] {
        assert_eq!(get(&rp, 1, t).motion, Motion::MoveL);
    }
    assert!(!get(&rp, 1, "retreat").contact && get(&rp, 1, "press").contact);
    // A momentary button's release needs no motion.
    assert_eq!(rp.step_waypoints(2).count(), 0);
    assert!(
        rp.steps[1]
            .note
            .as_deref()
            .unwrap_or("")
            .contains("momentary")
    );
}

#[test]
fn a_toggle_is_pushed_from_beside_its_lever() {
    let (arm, layout, rp) = setup(
        r#"{"steps": [
            {"primitive": "mode_switch", "control": "power_switch", "mode": "ON"},
            {"primitive": "control_trigger", "control": "power_switch", "action": "toggle"}
        ]}"#,
    );
    // ON is the second position: throw along +y from the OFF side.
    let at = Vector3::new(0.03, 0.10, 0.025);
    let throw = Vector3::new(0.0, 1.0, 0.0);
    let start = layout.panel_point(&(at - throw * (0.01 + TOGGLE_CLEARANCE)));
    let end = layout.panel_point(&(at + throw * 0.01));
    assert_eq!(names(&rp, 1), ["approach", "contact", "throw", "retreat"]);
    assert!((fk(&arm, get(&rp, 1, "contact")).translation.vector - start).norm() < 1e-12);
    assert!((fk(&arm, get(&rp, 1, "throw")).translation.vector - end).norm() < 1e-12);
    // The flip in step 2 starts from ON (the run says power is on): it
    // pushes toward OFF.
    let start = layout.panel_point(&(at + throw * (0.01 + TOGGLE_CLEARANCE)));
    let end = layout.panel_point(&(at - throw * 0.01));
    assert!((fk(&arm, get(&rp, 2, "contact")).translation.vector - start).norm() < 1e-12);
    assert!((fk(&arm, get(&rp, 2, "throw")).translation.vector - end).norm() < 1e-12);
}

#[test]
fn knobs_turn_by_the_set_point_difference() {
    // Absolute knob: 0 Hz at 135°, −4.5°/Hz. The idle snapshot reads 0.0 Hz
    // (±0.05: the interval [0, 0.05], its midpoint 0.025 Hz).
    let (_, _, rp) = setup(
        r#"{"steps": [
            {"primitive": "set_point", "control": "speed_knob", "value": 20, "unit": "Hz"},
            {"primitive": "set_point", "control": "speed_knob", "value": 30, "unit": "Hz"},
            {"primitive": "set_point", "control": "speed_knob", "value": 30, "unit": "Hz"},
            {"primitive": "set_point", "control": "trim_knob", "value": 70, "unit": "%"}
        ]}"#,
    );
    let dq6 = |i| get(&rp, i, "turn").joints[5] - get(&rp, i, "grip").joints[5];
    assert!((dq6(1) - (4.5f64 * (20.0 - 0.025)).to_radians()).abs() < 1e-12);
    assert!((dq6(2) - 45f64.to_radians()).abs() < 1e-12);
    assert_eq!(rp.step_waypoints(3).count(), 0, "already at 30 Hz");
    // The fixed gesture: −30° whatever the value.
    assert!((dq6(4) - 30f64.to_radians()).abs() < 1e-12);
    // The grasp is centred on the neutral roll: the wrist turns
    // symmetrically about it.
    let g = get(&rp, 2, "grip").joints[5];
    let t = get(&rp, 2, "turn").joints[5];
    let r = get(&rp, 2, "retreat").joints[5];
    assert!((r - t).abs() < 1e-6, "the retreat keeps the turned grasp");
    assert!((g + t).abs() < 0.2, "centred: {g} {t}");
}

#[test]
fn a_held_button_is_released_in_place() {
    let (arm, _, rp) = setup(
        r#"{"steps": [
            {"primitive": "control_trigger", "control": "jog_button", "action": "press"},
            {"primitive": "wait", "seconds": 1},
            {"primitive": "control_trigger", "control": "jog_button", "action": "release"}
        ]}"#,
    );
    assert_eq!(names(&rp, 1), ["approach", "contact", "press"]);
    assert_eq!(names(&rp, 3), ["release", "retreat"]);
    let press = fk(&arm, get(&rp, 1, "press"));
    let release = fk(&arm, get(&rp, 3, "release"));
    let contact = fk(&arm, get(&rp, 1, "contact"));
    assert!(pose_error(&release, &contact).position < 1e-12);
    assert!((press.translation.vector - contact.translation.vector).norm() > 0.004);
}

fn violations(snapshot: &str, plan: &str, text: &str) -> Vec<panelshield_robot::ReachViolation> {
    let p = panel(text);
    let layout = Layout::from_panel(&p).unwrap_or_else(|e| panic!("{e}"));
    let r = run(&p, snapshot, plan);
    match check_plan_all(&Arm::new(ArmModel::Ur3), &layout, &r) {
        Ok(_) => Vec::new(),
        Err(v) => v.0,
    }
}

#[test]
fn holding_a_button_blocks_other_motion_and_must_end() {
    let v = violations(
        "idle",
        r#"{"steps": [
            {"primitive": "control_trigger", "control": "jog_button", "action": "press"},
            {"primitive": "observe", "control": "run_lamp"}
        ]}"#,
        MINI,
    );
    assert_eq!(v.len(), 2, "{v:?}");
    assert_eq!(v[0].index, 1);
    assert!(
        matches!(&v[0].cause, ReachCause::NeverReleased { control } if control == "jog_button")
    );
    assert_eq!(v[1].index, 2);
    assert!(matches!(&v[1].cause, ReachCause::Holding { control } if control == "jog_button"));
    assert!(
        v[1].to_string().contains("holding `jog_button`"),
        "{}",
        v[1]
    );
}

#[test]
fn an_unknown_position_is_ambiguous_never_guessed() {
    let v = violations(
        "unknown_direction",
        r#"{"steps": [
            {"primitive": "control_trigger", "control": "start_button", "action": "press"},
            {"primitive": "selector", "control": "direction_selector", "position": "OFF"}
        ]}"#,
        MINI,
    );
    assert_eq!(v.len(), 1, "{v:?}");
    assert_eq!(v[0].index, 2);
    assert_eq!(v[0].tag(), REACH_TAG);
    assert_eq!(
        v[0].cause,
        ReachCause::AmbiguousPosition {
            control: "direction_selector".into(),
            variable: "direction".into()
        }
    );
    // A set-point beyond the knob's scale (the variable's declared range)
    // has no run to map: the model refuses the step first. The robot
    // stage's own `KnobRange` check stays as a second line for runs built
    // from any other source.
    let p = panel(MINI);
    let e = p
        .model
        .resolve_step(&panelshield_ir::Step::set_point("speed_knob", 75.0, "Hz"))
        .unwrap_err();
    assert!(
        matches!(
            &e,
            panelshield_ir::StepError::OutOfRange { value, min, max, .. }
                if *value == 75.0 && *min == 0.0 && *max == 60.0
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("outside the declared range [0, 60] Hz"),
        "{e}"
    );
}

#[test]
fn an_out_of_reach_control_is_reported_at_its_step() {
    // The emergency stop mounted 1.2 m along the panel: beyond a UR3.
    let text = MINI.replacen(
        "estop_button = { at = [0.28, 0.03, 0.035]",
        "estop_button = { at = [1.2, 0.03, 0.035]",
        1,
    );
    let plan = r#"{"steps": [
        {"primitive": "control_trigger", "control": "start_button", "action": "press"},
        {"primitive": "wait", "seconds": 5},
        {"primitive": "control_trigger", "control": "estop_button", "action": "press"},
        {"primitive": "observe", "control": "run_lamp"}
    ]}"#;
    let v = violations("idle", plan, &text);
    assert_eq!(v.len(), 1, "{v:?}");
    assert_eq!(v[0].index, 3);
    assert_eq!(v[0].target, "approach");
    assert!(
        matches!(
            v[0].cause,
            ReachCause::Unreachable {
                reason: UnreachableReason::OutOfReach { .. }
            }
        ),
        "{v:?}"
    );
    let s = v[0].to_string();
    assert!(s.starts_with("[reach] step 3 `control_trigger(estop_button, press)`, target `approach`: the arm cannot reach the target"), "{s}");
    // The first violation is what check_plan returns; the other steps map.
    let p = panel(&text);
    let layout = Layout::from_panel(&p).unwrap();
    let r = run(&p, "idle", plan);
    let first = check_plan(&Arm::new(ArmModel::Ur3), &layout, &r).unwrap_err();
    assert_eq!(first, v[0]);
    let m = map_run(
        &Arm::new(ArmModel::Ur3),
        &layout,
        &r,
        &ReachLimits::default(),
    );
    assert_eq!(m.plan.step_waypoints(1).count(), 4);
    assert_eq!(m.plan.step_waypoints(3).count(), 0);
    assert_eq!(m.plan.step_waypoints(4).count(), 1);
}

#[test]
fn a_singular_configuration_is_reported() {
    // Mount the panel so that the start button's face is reached exactly
    // at a wrist singularity (q5 = 0: joints 4 and 6 aligned).
    let arm = Arm::new(ArmModel::Ur3)
        .with_tcp(panelshield_robot::Tcp::from_vector(&[0.0, 0.0, 0.10, 0.0, 0.0, 0.0]).unwrap());
    let q: [f64; 6] = [35f64, -66.0, 120.0, -54.0, 0.0, 0.0].map(f64::to_radians);
    let tcp = arm.fk(&q);
    // The tool is the control frame turned by Rx(π): the panel frame is the
    // TCP frame turned back.
    let flip = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let panel_pose =
        panelshield_robot::pose_from_parts(tcp.translation.vector, *(tcp.rotation * flip).matrix());
    let v = pose_to_vector(&panel_pose);
    let text = MINI
        .replacen(
            "panel = [-0.40, -0.40, 0.15, 1.2091995761561452, 1.2091995761561452, 1.2091995761561452]",
            &format!("panel = [{}]", v.map(|x| format!("{x:?}")).join(", ")),
            1,
        )
        .replacen("start_button = { at = [0.03, 0.02, 0.015]", "start_button = { at = [0.0, 0.0, 0.0]", 1);
    let p = panel(&text);
    let layout = Layout::from_panel(&p).unwrap_or_else(|e| panic!("{e}"));
    let r = run(
        &p,
        "idle",
        r#"{"steps": [{"primitive": "control_trigger", "control": "start_button", "action": "press"}]}"#,
    );
    // The panel is mounted oddly: leave the free-motion clearance aside.
    let limits = ReachLimits {
        free_clearance: -10.0,
        ..ReachLimits::default()
    };
    let m = map_run(&Arm::new(ArmModel::Ur3), &layout, &r, &limits);
    assert_eq!(m.violations.len(), 1, "{:?}", m.violations);
    let v = &m.violations[0];
    assert_eq!(v.index, 1);
    assert!(
        matches!(v.cause, ReachCause::Singular { kind: SingularKind::Wrist, measure, threshold } if measure < threshold),
        "{v}"
    );
    assert!(v.to_string().contains("wrist singularity"), "{v}");
    // With a low-manipulability threshold above anything reachable, the
    // determinant test fires on ordinary plans too.
    let p = panel(MINI);
    let layout = Layout::from_panel(&p).unwrap();
    let r = run(
        &p,
        "idle",
        r#"{"steps": [{"primitive": "control_trigger", "control": "start_button", "action": "press"}]}"#,
    );
    let limits = ReachLimits {
        min_manipulability: 1.0,
        ..ReachLimits::default()
    };
    let m = map_run(&Arm::new(ArmModel::Ur3), &layout, &r, &limits);
    assert!(
        matches!(
            m.violations[0].cause,
            ReachCause::Singular {
                kind: SingularKind::Manipulability,
                ..
            }
        ),
        "{:?}",
        m.violations
    );
    assert_eq!(m.violations[0].target, "contact");
    assert!(m.violations[0].along.is_some());
}

#[test]
fn robot_plans_round_trip_through_json() {
    let (_, _, rp) = setup(
        r#"{"steps": [
            {"primitive": "selector", "control": "direction_selector", "position": "REV"},
            {"primitive": "wait", "seconds": 3}
        ]}"#,
    );
    let j = rp.to_json();
    let back: RobotPlan = serde_json::from_str(&j).unwrap();
    assert_eq!(back, rp);
    let v: serde_json::Value = serde_json::from_str(&j).unwrap();
    assert_eq!(v["model"], "ur3");
    assert_eq!(v["waypoints"][0]["step_index"], 1);
    assert_eq!(v["waypoints"][0]["motion"], "movej");
    assert_eq!(v["waypoints"][1]["motion"], "movel");
    assert_eq!(v["steps"][1]["dwell"], 3.0);
}

#[test]
fn invalid_speeds_are_found_and_sanitized_to_the_defaults() {
    // (The URScript writer is the shield's `VerifiedPlan::to_urscript`,
    // tested in panelshield-repair/tests/urscript.rs.)
    let bad = Speeds {
        contact_speed: f64::NAN,
        joint_speed: 9.0,
        ..Speeds::default()
    };
    assert!(bad.validate().is_err());
    assert_eq!(bad.sanitized(), Speeds::default());
    assert!(Speeds::default().validate().is_ok());
}
