//! `robot fk` and `robot ik`: JSON shape, round trip through the command
//! line, exit codes (0 ok, 1 unreachable, 2 malformed input).

use std::process::Output;

use panelshield_test_support::cli::{self, Stdin};

fn panelshield(args: &[&str]) -> Output {
    cli::run(env!("CARGO_BIN_EXE_panelshield"), None, args, Stdin::Closed)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn json(o: &Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", text(&o.stdout)))
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn join(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn fk_json_shape_and_zero_pose() {
    let o = panelshield(&[
        "--format",
        "json",
        "robot",
        "fk",
        "--model",
        "ur3",
        "--joints",
        "0,0,0,0,0,0",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v = json(&o);
    let p = numbers(&v["position"]);
    // The pendant's zero pose of a UR3: (−456.9, −194.25, 66.55) mm.
    for (a, b) in p.iter().zip([-0.4569, -0.19425, 0.06655]) {
        assert!((a - b).abs() < 1e-12, "{p:?}");
    }
    assert_eq!(numbers(&v["rotation_vector"]).len(), 3);
    let m = v["matrix"].as_array().unwrap();
    assert_eq!(m.len(), 4);
    assert_eq!(numbers(&m[3]), vec![0.0, 0.0, 0.0, 1.0]);
    assert_eq!(numbers(&m[0])[3], p[0]);
}

#[test]
fn fk_then_ik_round_trip() {
    let q = [0.3, -1.2, 1.4, -1.7, -1.5, 0.2];
    for model in ["ur3", "ur3e"] {
        for tcp in [None, Some("0,0,0.12,0,0,0.5")] {
            let mut args = vec!["--format", "json", "robot", "fk", "--model", model];
            let joints = join(&q);
            args.extend(["--joints", &joints]);
            if let Some(t) = tcp {
                args.extend(["--tcp", t]);
            }
            let fk = json(&panelshield(&args));
            let pose: Vec<f64> = numbers(&fk["position"])
                .into_iter()
                .chain(numbers(&fk["rotation_vector"]))
                .collect();
            let pose = join(&pose);
            let mut args = vec![
                "--format", "json", "robot", "ik", "--model", model, "--pose", &pose, "--seed",
                &joints,
            ];
            if let Some(t) = tcp {
                args.extend(["--tcp", t]);
            }
            let o = panelshield(&args);
            assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
            let v = json(&o);
            let sols = v["solutions"].as_array().unwrap();
            assert!(!sols.is_empty() && sols.len() <= 8);
            let sel = numbers(&v["selected"]);
            assert_eq!(sel, numbers(&sols[0]));
            for (a, b) in sel.iter().zip(q) {
                assert!((a - b).abs() < 1e-9, "{model} {tcp:?}: {sel:?}");
            }
        }
    }
}

#[test]
fn ik_human_output_lists_solutions() {
    let o = panelshield(&[
        "robot",
        "ik",
        "--model",
        "ur3e",
        "--pose",
        "-0.3,-0.2,0.3,0,3.14159,0",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("solution(s)") && out.contains("(selected"),
        "{out}"
    );
}

#[test]
fn unreachable_exits_1() {
    let o = panelshield(&[
        "--format",
        "json",
        "robot",
        "ik",
        "--model",
        "ur3",
        "--pose",
        "2,0,0,0,0,0",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let v = json(&o);
    assert_eq!(v["solutions"], serde_json::json!([]));
    assert!(v["selected"].is_null());
    assert!(v["unreachable"].as_str().unwrap().contains("reach"));
    let o = panelshield(&["robot", "ik", "--model", "ur3", "--pose", "2,0,0,0,0,0"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stdout).contains("unreachable"));
}

#[test]
fn malformed_input_exits_2_and_names_the_value() {
    let cases: [(&[&str], &str); 6] = [
        (
            &["robot", "fk", "--model", "ur3", "--joints", "0,0,0"],
            "6 comma-separated",
        ),
        (
            &["robot", "fk", "--model", "ur3", "--joints", "0,0,x,0,0,0"],
            "value 3",
        ),
        (
            &["robot", "fk", "--model", "ur3", "--joints", "0,0,0,0,NaN,0"],
            "value 5",
        ),
        (
            &["robot", "fk", "--model", "ur5", "--joints", "0,0,0,0,0,0"],
            "ur5",
        ),
        (
            &[
                "robot",
                "ik",
                "--model",
                "ur3",
                "--pose",
                "0.3,0.1,0.2,0,0,inf",
            ],
            "value 6",
        ),
        (
            &[
                "robot",
                "ik",
                "--model",
                "ur3",
                "--pose",
                "0.3,0.1,0.2,0,0,0",
                "--seed",
                "1,2",
            ],
            "--seed",
        ),
    ];
    for (args, needle) in cases {
        let o = panelshield(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stdout));
        assert!(
            text(&o.stderr).contains(needle),
            "{args:?}: {}",
            text(&o.stderr)
        );
    }
}

// ---------------------------------------------------------------- robot plan

fn tmp(name: &str, body: &str) -> String {
    let dir = std::env::temp_dir().join(format!("panelshield-cli-robot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p.to_string_lossy().into_owned()
}

const VFD: &str = include_str!("../panelshield-ir/panels/vfd.toml");

const START_FWD: &str = r#"{"steps": [
    {"primitive": "selector", "control": "direction_selector", "position": "FWD"},
    {"primitive": "safety_check", "control": "ready_lamp", "condition": "ready"},
    {"primitive": "set_point", "control": "speed_knob", "value": 20, "unit": "Hz"},
    {"primitive": "control_trigger", "control": "start_button", "action": "press"},
    {"primitive": "wait", "seconds": 5}
]}"#;

#[test]
fn plan_json_lists_the_waypoints_of_every_step() {
    let plan = tmp("start_fwd.json", START_FWD);
    let o = panelshield(&[
        "--format",
        "json",
        "robot",
        "plan",
        "--panel",
        "vfd",
        "--plan",
        &plan,
        "--state",
        "ready_local",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    let v = json(&o);
    assert_eq!(v["reachable"], true);
    assert_eq!(v["model"], "ur3");
    assert_eq!(v["violations"].as_array().unwrap().len(), 0);
    let wps = v["plan"]["waypoints"].as_array().unwrap();
    let of = |i: u64| -> Vec<&str> {
        wps.iter()
            .filter(|w| w["step_index"] == i)
            .map(|w| w["target_name"].as_str().unwrap())
            .collect()
    };
    assert_eq!(of(1), ["approach", "grip", "turn", "retreat"]);
    assert_eq!(of(2), ["view"]);
    assert_eq!(of(4), ["approach", "contact", "press", "retreat"]);
    assert!(of(5).is_empty());
    assert_eq!(v["plan"]["steps"][4]["dwell"], 5.0);
    for w in wps {
        assert_eq!(numbers(&w["joints"]).len(), 6);
        assert_eq!(numbers(&w["pose"]).len(), 6);
        assert!(["movej", "movel"].contains(&w["motion"].as_str().unwrap()));
    }
    // The turn is wrist 3 only: 45° for OFF → FWD.
    let grip = numbers(&wps[1]["joints"]);
    let turn = numbers(&wps[2]["joints"]);
    assert_eq!(grip[..5], turn[..5]);
    assert!((turn[5] - grip[5] - 45f64.to_radians()).abs() < 1e-9);

    // Human output, and the UR3e.
    let o = panelshield(&[
        "robot",
        "plan",
        "--panel",
        "vfd",
        "--plan",
        &plan,
        "--state",
        "ready_local",
        "--model",
        "ur3e",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stdout));
    let out = text(&o.stdout);
    assert!(out.contains("on a ur3e"), "{out}");
    assert!(
        out.contains("η1  selector(direction_selector, FWD)"),
        "{out}"
    );
    assert!(out.contains("reachable: 5 step(s)"), "{out}");
    assert!(
        out.contains("verified: every LTL rule holds, every transition is legal for the safety automaton, every target is reachable"),
        "{out}"
    );
}

#[test]
fn plan_urscript_is_a_program() {
    let plan = tmp("start_fwd_ur.json", START_FWD);
    let o = panelshield(&[
        "robot",
        "plan",
        "--panel",
        "vfd",
        "--plan",
        &plan,
        "--state",
        "ready_local",
        "--format",
        "urscript",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = text(&o.stdout);
    assert!(s.starts_with("def panelshield_plan():\n"), "{s}");
    assert!(s.ends_with("end\npanelshield_plan()\n"), "{s}");
    assert!(s.contains("  set_tcp(p["), "{s}");
    assert!(
        s.contains("  # step 4: control_trigger(start_button, press)"),
        "{s}"
    );
    assert!(s.contains("  sleep(5.000)"), "{s}");
    assert!(
        s.lines()
            .any(|l| l.trim_start().starts_with("movel(p[") && l.ends_with("# press"))
    );
    assert!(
        s.lines()
            .any(|l| l.trim_start().starts_with("movej([") && l.ends_with("# turn"))
    );
}

#[test]
fn plan_unreachable_exits_1_with_the_reach_violation() {
    // The emergency stop moved 0.9 m along the door: beyond a UR3.
    let moved = VFD.replacen(
        "estop_button = { at = [0.28, 0.03, 0.035]",
        "estop_button = { at = [0.90, 0.03, 0.035]",
        1,
    );
    assert_ne!(moved, VFD);
    let panel = tmp("vfd_far_estop.toml", &moved);
    let plan = tmp(
        "estop.json",
        r#"{"steps": [
            {"primitive": "safety_check", "control": "ready_lamp", "condition": "ready"},
            {"primitive": "control_trigger", "control": "estop_button", "action": "press"}
        ]}"#,
    );
    let o = panelshield(&[
        "--format",
        "json",
        "robot",
        "plan",
        "--panel",
        &panel,
        "--plan",
        &plan,
        "--state",
        "ready_local",
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    let v = json(&o);
    assert_eq!(v["reachable"], false);
    let viol = &v["violations"][0];
    assert_eq!(viol["tag"], "reach");
    assert_eq!(viol["index"], 2);
    assert_eq!(viol["target"], "approach");
    assert_eq!(viol["cause"]["cause"], "unreachable");
    assert!(
        viol["message"].as_str().unwrap().contains("cannot reach"),
        "{viol}"
    );
    // --format urscript prints no program for an unreachable plan: standard
    // output stays empty, the report goes to standard error.
    let o = panelshield(&[
        "robot",
        "plan",
        "--panel",
        &panel,
        "--plan",
        &plan,
        "--state",
        "ready_local",
        "--format",
        "urscript",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(o.stdout.is_empty(), "{}", text(&o.stdout));
    let err = text(&o.stderr);
    assert!(
        err.contains("[reach] step 2 `control_trigger(estop_button, press)`"),
        "{err}"
    );

    // An ambiguous selector position is a finding too, never a guess.
    let turn = tmp(
        "turn.json",
        r#"{"steps": [{"primitive": "selector", "control": "direction_selector", "position": "OFF"}]}"#,
    );
    let o = panelshield(&[
        "robot",
        "plan",
        "--panel",
        "vfd",
        "--plan",
        &turn,
        "--state",
        "ambiguous_direction",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stdout).contains("position of `direction_selector` is unknown"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn plan_bad_input_exits_2() {
    let plan = tmp("ok.json", START_FWD);
    let bad_plan = tmp("bad.json", r#"{"steps": [{"primitive": "teleport"}]}"#);
    let unknown_step = tmp(
        "unknown.json",
        r#"{"steps": [{"primitive": "selector", "control": "warp_drive", "position": "ON"}]}"#,
    );
    let start = VFD.find("\n[layout]").unwrap();
    let end = VFD
        .find("# ---------------------------------------------------------------- derived atoms")
        .unwrap();
    let no_layout = tmp(
        "no_layout.toml",
        &format!("{}\n{}", &VFD[..start], &VFD[end..]),
    );
    let bad_layout = tmp(
        "bad_layout.toml",
        &VFD.replacen("FWD = -45, OFF = 0, REV = 45", "FWD = -45, OFF = 0", 1),
    );
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "robot", "plan", "--panel", "vfd", "--plan", &plan, "--model", "ur5",
            ],
            "unknown robot model",
        ),
        (
            &["robot", "plan", "--panel", "vfd", "--plan", &bad_plan],
            "teleport",
        ),
        (
            &["robot", "plan", "--panel", "vfd", "--plan", &unknown_step],
            "warp_drive",
        ),
        (
            &[
                "robot",
                "plan",
                "--panel",
                "vfd",
                "--plan",
                "/nonexistent/plan.json",
            ],
            "cannot read",
        ),
        (
            &[
                "robot",
                "plan",
                "--panel",
                "vfd",
                "--plan",
                &plan,
                "--state",
                "no_such_state",
            ],
            "no_such_state",
        ),
        (
            &["robot", "plan", "--panel", &no_layout, "--plan", &plan],
            "no `[layout]` section",
        ),
        (
            &["robot", "plan", "--panel", &bad_layout, "--plan", &plan],
            "lacks position(s) REV",
        ),
    ];
    for (args, needle) in cases {
        let o = panelshield(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stdout));
        assert!(
            text(&o.stderr).contains(needle),
            "{args:?}: {}",
            text(&o.stderr)
        );
    }
}

const UNSAFE_START: &str = r#"{"steps": [
    {"primitive": "selector", "control": "direction_selector", "position": "FWD"},
    {"primitive": "set_point", "control": "speed_knob", "value": 20, "unit": "Hz"},
    {"primitive": "control_trigger", "control": "start_button", "action": "press"},
    {"primitive": "wait", "seconds": 5}
]}"#;

#[test]
fn plan_reachable_but_unsafe_gets_no_program() {
    // Every target is reachable, but START is pressed without the READY
    // check: the rule base rejects it, so no program for the controller.
    let plan = tmp("unsafe_start.json", UNSAFE_START);
    let args = |format: &'static str| {
        panelshield(&[
            "--format",
            format,
            "robot",
            "plan",
            "--panel",
            "vfd",
            "--plan",
            &plan,
            "--state",
            "ready_local",
        ])
    };
    let o = args("urscript");
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(o.stdout.is_empty(), "{}", text(&o.stdout));
    let out = text(&o.stderr);
    assert!(out.contains("reachable: 4 step(s)"), "{out}");
    assert!(out.contains("[ltl:R-START-READY] step 3:"), "{out}");
    assert!(
        out.contains("no URScript program: the plan is not verified safe"),
        "{out}"
    );
    let o = args("json");
    assert_eq!(o.status.code(), Some(1));
    let v = json(&o);
    assert_eq!(v["safe"], false);
    assert_eq!(v["reachable"], true);
    assert_eq!(v["rule_violations"][0]["rule"], "R-START-READY");
    assert_eq!(v["rule_violations"][0]["idx"], 3);
    // The safe version of the same task is verified in JSON too.
    let safe = tmp("start_fwd_json_safe.json", START_FWD);
    let o = panelshield(&[
        "--format",
        "json",
        "robot",
        "plan",
        "--panel",
        "vfd",
        "--plan",
        &safe,
        "--state",
        "ready_local",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v = json(&o);
    assert_eq!(v["safe"], true);
    assert_eq!(v["rule_violations"].as_array().map(Vec::len), Some(0));
}

#[test]
fn urscript_format_is_only_for_robot_plan() {
    for args in [
        &[
            "--format",
            "urscript",
            "robot",
            "fk",
            "--model",
            "ur3",
            "--joints",
            "0,0,0,0,0,0",
        ][..],
        &[
            "robot",
            "ik",
            "--model",
            "ur3",
            "--pose",
            "0.3,0.1,0.2,0,3.14,0",
            "--format",
            "urscript",
        ],
        &["--format", "urscript", "demo"],
        &["--format", "urscript", "spec", "check", "--panel", "vfd"],
    ] {
        let o = panelshield(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(
            text(&o.stderr).contains("`--format urscript` applies only to `robot plan`"),
            "{args:?}: {}",
            text(&o.stderr)
        );
        assert!(o.stdout.is_empty(), "{args:?}");
    }
}
