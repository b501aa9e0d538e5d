//! URScript comes only from a plan the shield passed
//! (`VerifiedPlan::to_urscript`), through the waypoints the shield's robot
//! stage verified.

use panelshield_ir::{Panel, Plan};
use panelshield_repair::Checked;
use panelshield_repair::shield::Shield;
use panelshield_robot::{RobotPlan, Speeds};

fn panel(file: &str) -> Panel {
    let path = format!("{}/../{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    Panel::from_toml(file, &text).unwrap_or_else(|e| panic!("{e}"))
}

/// The plan checked on the robot fixture panel (no rules: every plan that
/// maps passes) from `idle`; the robot plan from the report.
fn verified(plan: &str) -> (Checked, RobotPlan) {
    let p = panel("panelshield-robot/tests/fixtures/mini.toml");
    let snap = p.snapshot("idle").unwrap().clone();
    let plan = Plan::from_json(plan).unwrap_or_else(|e| panic!("{e}"));
    let mut sh = Shield::new(p).unwrap().with_reach().unwrap();
    let checked = sh.check(&plan, &snap).unwrap();
    assert!(checked.is_safe(), "{}", checked.report());
    let rp = checked
        .verified()
        .and_then(|v| v.robot_plan())
        .expect("waypoints")
        .clone();
    (checked, rp)
}

#[test]
fn urscript_program_shape() {
    let (checked, rp) = verified(
        r#"{"steps": [
            {"primitive": "control_trigger", "control": "start_button", "action": "press"},
            {"primitive": "wait", "seconds": 10},
            {"primitive": "selector", "control": "direction_selector", "position": "FWD"},
            {"primitive": "observe", "control": "run_lamp"}
        ]}"#,
    );
    let v = checked.verified().expect("the plan passes the shield");
    let s = v
        .to_urscript(&Speeds::default())
        .expect("the robot stage ran");
    assert!(s.starts_with("def panelshield_plan():\n"), "{s}");
    assert!(s.ends_with("end\npanelshield_plan()\n"), "{s}");
    assert!(s.contains("  set_tcp(p[0.000000, 0.000000, 0.100000, 0.000000, 0.000000, 0.000000])"));
    assert!(s.contains("  # step 1: control_trigger(start_button, press)"));
    assert!(s.contains("  # step 2: wait(10 s)\n  panelshield_await(2)\n  sleep(10.000)"));
    // The structure every program has (the handshake, the gripper).
    panelshield_test_support::urscript::check_program(&s, &rp, 0)
        .unwrap_or_else(|e| panic!("{e}\n{s}"));
    // A check waits at its camera view for the host.
    let view = s.lines().position(|l| l.ends_with("# view")).unwrap();
    let lines: Vec<&str> = s.lines().collect();
    assert!(lines[view + 1].starts_with("  sleep(0.500)"), "{s}");
    assert_eq!(
        lines[view + 2],
        "  panelshield_await(4)  # the host reads the control here"
    );
    assert!(s.contains("  # step 3: selector(direction_selector, FWD)"));
    // Contact moves at the contact speed, free moves at the joint speed.
    let contact = s.lines().find(|l| l.ends_with("# press")).unwrap();
    assert!(
        contact.contains("movel(p[") && contact.contains("a=0.200, v=0.020"),
        "{contact}"
    );
    let approach = s.lines().find(|l| l.ends_with("# approach")).unwrap();
    assert!(
        approach.contains("movej([") && approach.contains("a=0.700, v=0.350"),
        "{approach}"
    );
    let turn = s.lines().find(|l| l.ends_with("# turn")).unwrap();
    assert!(
        turn.contains("movej([") && turn.contains("a=1.000, v=0.500"),
        "{turn}"
    );
    // The numbers are the waypoints'.
    let press = rp
        .waypoints
        .iter()
        .find(|w| w.target_name == "press")
        .unwrap();
    let inside = contact
        .split("p[")
        .nth(1)
        .unwrap()
        .split(']')
        .next()
        .unwrap();
    let nums: Vec<f64> = inside.split(", ").map(|x| x.parse().unwrap()).collect();
    for (a, b) in nums.iter().zip(press.pose) {
        assert!((a - b).abs() <= 5e-7, "{nums:?} vs {:?}", press.pose);
    }
    // One move per waypoint, plus home at both ends.
    let moves = s
        .lines()
        .filter(|l| l.trim_start().starts_with("move"))
        .count();
    assert_eq!(moves, rp.waypoints.len() + 2);
    // Invalid speeds fall back to the defaults.
    let bad = Speeds {
        contact_speed: f64::NAN,
        joint_speed: 9.0,
        ..Speeds::default()
    };
    assert!(bad.validate().is_err());
    assert_eq!(v.to_urscript(&bad).unwrap(), s);
}

#[test]
fn a_rejected_plan_has_no_verified_plan_and_so_no_program() {
    let p = panel("panelshield-ir/panels/vfd.toml");
    let snap = p.snapshot("ready_local").unwrap().clone();
    let plan = Plan::from_json(
        r#"{"steps": [{"primitive": "control_trigger", "control": "start_button", "action": "press"}]}"#,
    )
    .unwrap();
    let mut sh = Shield::new(p).unwrap().with_reach().unwrap();
    let checked = sh.check(&plan, &snap).unwrap();
    assert!(!checked.is_safe());
    assert!(checked.verified().is_none());
    assert!(checked.counterexample().is_some());
    // The report still carries the mapping, for inspection.
    assert!(checked.report().reach.is_some());
}

#[test]
fn without_the_robot_stage_a_verified_plan_has_no_program() {
    let p = panel("panelshield-robot/tests/fixtures/mini.toml");
    let snap = p.snapshot("idle").unwrap().clone();
    let plan = Plan::from_json(r#"{"steps": [{"primitive": "wait", "seconds": 1}]}"#).unwrap();
    let mut sh = Shield::new(p).unwrap();
    let checked = sh.check(&plan, &snap).unwrap();
    let v = checked.into_verified().expect("safe");
    assert!(v.robot_plan().is_none());
    assert!(v.to_urscript(&Speeds::default()).is_none());
}

/// Another handshake: its registers, timeout and tool output are the
/// program's; the structure holds for it too, and a program with its
/// confirmation removed, or a grip without closing, fails the check.
#[test]
fn the_handshake_is_configurable_and_the_check_can_fail() {
    let (checked, rp) = verified(
        r#"{"steps": [
            {"primitive": "selector", "control": "direction_selector", "position": "FWD"},
            {"primitive": "observe", "control": "run_lamp"}
        ]}"#,
    );
    let v = checked.verified().unwrap();
    let hs = panelshield_robot::Handshake::new(3, 4, 5, 12.5, 1, 0.25).unwrap();
    let s = v.to_urscript_with(&Speeds::default(), &hs).unwrap();
    assert!(
        s.contains("    write_output_integer_register(3, k)\n"),
        "{s}"
    );
    assert!(
        s.contains("    while read_input_integer_register(4) != k:\n"),
        "{s}"
    );
    assert!(
        s.contains("    if not read_input_boolean_register(5):\n"),
        "{s}"
    );
    assert!(s.contains("      if waited >= 12.500:\n"), "{s}");
    assert!(
        s.contains("  set_tool_digital_out(1, True)  # close the gripper\n  sleep(0.250)"),
        "{s}"
    );
    use panelshield_test_support::urscript::check_program;
    check_program(&s, &rp, 1).unwrap_or_else(|e| panic!("{e}\n{s}"));
    // The same program against the wrong tool output, with a step's
    // confirmation removed, with a grip that does not close: refused.
    assert!(check_program(&s, &rp, 0).is_err());
    let unconfirmed = s.replacen("  panelshield_await(1)\n", "", 1);
    assert!(check_program(&unconfirmed, &rp, 1).is_err());
    let open_grip = s.replacen(
        "  set_tool_digital_out(1, True)  # close the gripper\n",
        "",
        1,
    );
    assert!(check_program(&open_grip, &rp, 1).is_err());
}
