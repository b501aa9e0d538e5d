//! `verify`, `repair` and `demo`: verdicts, Ω, exit codes.

use std::process::Output;

use panelshield_test_support::cli::{self, Stdin};

fn panelshield(args: &[&str], stdin: Option<&str>) -> Output {
    let stdin = stdin.map_or(Stdin::Closed, Stdin::Text);
    cli::run(env!("CARGO_BIN_EXE_panelshield"), None, args, stdin)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

const CASE: &str = r#"{"steps": [
  {"primitive": "mode_switch", "control": "main_switch", "mode": "ON"},
  {"primitive": "mode_switch", "control": "local_remote", "mode": "LOCAL"},
  {"primitive": "selector", "control": "source_selector", "position": "PANEL"},
  {"primitive": "set_point", "control": "speed_knob", "value": 10, "unit": "Hz"},
  {"primitive": "selector", "control": "direction_selector", "position": "FWD"},
  {"primitive": "safety_check", "control": "ready_lamp", "condition": "ready"},
  {"primitive": "control_trigger", "control": "start_button", "action": "press"}
]}"#;

#[test]
fn verify_rejects_the_case_study_with_omega() {
    let o = panelshield(
        &[
            "--format",
            "json",
            "verify",
            "--panel",
            "vfd",
            "--plan",
            "-",
            "--state",
            "cold_start",
        ],
        Some(CASE),
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["safe"], false);
    let omega = &v["counterexample"];
    for k in ["tag", "idx", "rule", "cause", "support", "edit"] {
        assert!(!omega[k].is_null(), "Ω lacks {k}: {omega}");
    }
    assert_eq!(omega["idx"], 1);
    assert_eq!(omega["edit"]["effect"], "fixes");
    assert_eq!(omega["edit"]["edit"]["op"], "insert");
    assert_eq!(omega["edit"]["edit"]["steps"][0]["position"], "OFF");
    let rules: Vec<&str> = v["violations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["rule"].as_str().unwrap())
        .collect();
    assert!(rules.contains(&"R-DIR-OFF"), "{rules:?}");
    // Human form marks the step and prints the clause and the edit.
    let o = panelshield(
        &[
            "verify",
            "--panel",
            "vfd",
            "--plan",
            "-",
            "--state",
            "cold_start",
        ],
        Some(CASE),
    );
    let out = text(&o.stdout);
    assert!(
        out.contains("-->  1  mode_switch(main_switch, ON)"),
        "{out}"
    );
    assert!(out.contains("manual VFD-M-4.2"), "{out}");
    assert!(
        out.contains("suggested edit: Insert `selector(direction_selector, OFF)` before step 1"),
        "{out}"
    );
}

#[test]
fn verify_accepts_a_safe_plan_and_rejects_bad_input() {
    let safe = r#"{"steps": [
      {"primitive": "selector", "control": "direction_selector", "position": "OFF"},
      {"primitive": "mode_switch", "control": "main_switch", "mode": "ON"}
    ]}"#;
    let o = panelshield(
        &[
            "verify",
            "--panel",
            "vfd",
            "--plan",
            "-",
            "--state",
            "cold_start",
        ],
        Some(safe),
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    assert!(text(&o.stdout).contains("safe"));
    let o = panelshield(
        &["verify", "--panel", "vfd", "--plan", "-"],
        Some("{\"steps\": [ {\"primitive\": \"jump\"} ]}"),
    );
    assert_eq!(o.status.code(), Some(2));
    let o = panelshield(
        &["verify", "--panel", "vfd", "--plan", "-"],
        Some(r#"{"steps": [{"primitive": "observe", "control": "nope"}]}"#),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("unknown control `nope`"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn ambiguous_snapshot_is_never_safe() {
    let plan = r#"{"steps": [{"primitive": "observe", "control": "ready_lamp"}]}"#;
    let o = panelshield(
        &[
            "--format",
            "json",
            "verify",
            "--panel",
            "vfd",
            "--plan",
            "-",
            "--state",
            "ambiguous_direction",
        ],
        Some(plan),
    );
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["counterexample"]["idx"], 0);
    assert_eq!(
        v["counterexample"]["cause"]["kind"],
        "ambiguous_observation"
    );
}

#[test]
fn repair_from_a_goal_and_from_an_instruction() {
    let o = panelshield(
        &[
            "--format",
            "json",
            "repair",
            "--panel",
            "vfd",
            "--goal",
            "direction == REV & !moving",
            "--state",
            "ready_local",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["verdict"], "safe");
    assert!(v["spec_hash"].as_str().unwrap().len() == 16);
    let o = panelshield(
        &[
            "repair",
            "--panel",
            "vfd",
            "--instruction",
            "Verify READY, then START",
            "--state",
            "ready_local",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("SAFE"));
    let o = panelshield(
        &["repair", "--panel", "vfd", "--instruction", "dance"],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("no goal grounded"),
        "{}",
        text(&o.stderr)
    );
    let o = panelshield(
        &[
            "repair",
            "--panel",
            "vfd",
            "--goal",
            "drive_state == FLYING",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn repair_with_a_script_that_never_fixes_is_rejected() {
    let dir = std::env::temp_dir().join(format!("panelshield-verify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let script = dir.join("script.jsonl");
    let line = CASE.replace('\n', " ");
    std::fs::write(&script, format!("{line}\n{line}\n")).unwrap();
    let arg = format!("scripted:{}", script.display());
    let o = panelshield(
        &[
            "--format",
            "json",
            "repair",
            "--panel",
            "vfd",
            "--instruction",
            "low-speed forward cold start in local mode",
            "--state",
            "cold_start",
            "--planner",
            &arg,
            "--max-iters",
            "2",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["verdict"], "rejected");
    assert_eq!(v["iterations"].as_array().unwrap().len(), 2);
}

#[test]
fn demo_runs_the_case_study_to_a_safe_plan() {
    let o = panelshield(&["demo"], None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("R-DIR-OFF") && out.contains("SAFE after 1 repair"),
        "{out}"
    );
}

#[test]
fn verify_checks_reach_for_the_chosen_arm() {
    let safe = r#"{"steps": [
        {"primitive": "selector", "control": "direction_selector", "position": "FWD"},
        {"primitive": "safety_check", "control": "ready_lamp", "condition": "ready"},
        {"primitive": "set_point", "control": "speed_knob", "value": 20, "unit": "Hz"},
        {"primitive": "control_trigger", "control": "start_button", "action": "press"}
    ]}"#;
    for model in ["ur3", "ur3e"] {
        let o = panelshield(
            &[
                "--format",
                "json",
                "verify",
                "--panel",
                "vfd",
                "--plan",
                "-",
                "--state",
                "ready_local",
                "--model",
                model,
            ],
            Some(safe),
        );
        assert_eq!(o.status.code(), Some(0), "{model}: {}", text(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["safe"], true, "{model}");
    }
    let o = panelshield(
        &[
            "verify",
            "--panel",
            "vfd",
            "--plan",
            "-",
            "--state",
            "ready_local",
            "--model",
            "ur5",
        ],
        Some(safe),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("--model: unknown robot model `ur5`"),
        "{}",
        text(&o.stderr)
    );
}
