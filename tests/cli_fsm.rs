//! `panelshield fsm check` and `panelshield fsm dot`: output, JSON shape and
//! exit codes (0 legal, 1 violations, 2 bad input).

use std::process::Output;

use panelshield_test_support::cli::{self, Stdin};

fn panelshield(args: &[&str], stdin: Option<&str>) -> Output {
    let stdin = stdin.map_or(Stdin::Closed, Stdin::Text);
    cli::run(env!("CARGO_BIN_EXE_panelshield"), None, args, stdin)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn tmp(name: &str, body: &str) -> String {
    let dir = std::env::temp_dir().join(format!("panelshield-cli-fsm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p.to_string_lossy().into_owned()
}

const REVERSE_WITHOUT_OFF: &str = r#"{"steps": [
  {"primitive": "selector", "control": "direction_selector", "position": "FWD"},
  {"primitive": "selector", "control": "direction_selector", "position": "REV"}
]}"#;

const START_FWD: &str = r#"{"steps": [
  {"primitive": "selector", "control": "direction_selector", "position": "FWD"},
  {"primitive": "safety_check", "control": "ready_lamp", "condition": "ready"},
  {"primitive": "control_trigger", "control": "start_button", "action": "press"}
]}"#;

#[test]
fn a_legal_plan_exits_0() {
    let p = tmp("start.json", START_FWD);
    let o = panelshield(
        &[
            "fsm",
            "check",
            "--panel",
            "vfd",
            "--plan",
            &p,
            "--state",
            "ready_local",
        ],
        None,
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    let out = text(&o.stdout);
    assert!(
        out.contains("panel vfd, initial state ready_local, 3 steps"),
        "{out}"
    );
    assert!(
        out.contains("LEGAL: every step is legal under the safety automaton (60 modes,"),
        "{out}"
    );
    // The plan from standard input, JSON output.
    let o = panelshield(
        &[
            "--format",
            "json",
            "fsm",
            "check",
            "--panel",
            "vfd",
            "--plan",
            "-",
            "--state",
            "ready_local",
        ],
        Some(START_FWD),
    );
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["legal"], true);
    assert_eq!(v["steps"], 3);
    assert!(v["first"].is_null());
    assert_eq!(v["violations"].as_array().unwrap().len(), 0);
}

#[test]
fn the_paper_case_exits_1_with_the_cause_clause_and_repair() {
    let p = tmp("reverse.json", REVERSE_WITHOUT_OFF);
    let o = panelshield(
        &[
            "fsm",
            "check",
            "--panel",
            "vfd",
            "--plan",
            &p,
            "--state",
            "ready_local",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("step 2 `selector(direction_selector, REV)`: `direction` goes FWD → REV directly; it must pass through OFF first"),
        "{out}"
    );
    assert!(
        out.contains("violates V-DIR-FWD-REV (via entry, <builtin:vfd> line "),
        "{out}"
    );
    assert!(out.contains("clause VFD-M-4.2 (drive operating manual, 4.2 Reversing): Direction switching must return to OFF first"), "{out}");
    assert!(
        out.contains("suggestion: insert before step 2: selector(direction_selector, OFF)"),
        "{out}"
    );
    assert!(
        out.contains("ILLEGAL: 1 violation; the first at step 2"),
        "{out}"
    );

    let o = panelshield(
        &[
            "--format",
            "json",
            "fsm",
            "check",
            "--panel",
            "vfd",
            "--plan",
            &p,
            "--state",
            "ready_local",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["legal"], false);
    assert_eq!(v["first"], 2);
    let x = &v["violations"][0];
    assert_eq!(x["index"], 2);
    assert_eq!(x["entry"], "V-DIR-FWD-REV");
    assert_eq!(x["kind"], "missing_intermediate");
    assert_eq!(x["cause"]["via"], "OFF");
    assert_eq!(x["clauses"][0]["id"], "VFD-M-4.2");
    assert_eq!(x["step"], "selector(direction_selector, REV)");
    assert_eq!(
        x["mode_before"],
        "control_place=LOCAL, source=PANEL, direction=FWD, drive_state=READY"
    );
    assert_eq!(x["suggestion"]["keeps_step"], true);
    assert_eq!(x["suggestion"]["insert_before"][0]["position"], "OFF");
    assert_eq!(x["suggestion"]["steps"].as_array().unwrap().len(), 2);
}

#[test]
fn an_ambiguous_initial_state_is_reported_at_index_0() {
    let p = tmp("start2.json", START_FWD);
    let o = panelshield(
        &[
            "--format",
            "json",
            "fsm",
            "check",
            "--panel",
            "vfd",
            "--plan",
            &p,
            "--state",
            "ambiguous_direction",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["first"], 0);
    assert_eq!(v["violations"][0]["kind"], "ambiguous");
    assert_eq!(v["violations"][0]["cause"]["variable"], "direction");
    assert!(v["violations"][0]["step"].is_null());
    assert_eq!(v["ambiguous"][0]["variable"], "direction");
    // A snapshot from a JSON file works the same way.
    let snap = tmp(
        "snap.json",
        r#"{"bits": {"main_power": true, "e_stop": true, "run_enable": true, "fault_cause": false},
        "states": {"control_place": "LOCAL", "source": "PANEL", "direction": "OFF", "drive_state": "READY", "motor": "STANDSTILL"},
        "readings": {"speed_ref": 10.0}}"#,
    );
    let o = panelshield(
        &[
            "fsm", "check", "--panel", "vfd", "--plan", &p, "--state", &snap,
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stdout).contains(
            "step 3 `control_trigger(start_button, press)`: the interlock `e_stop` is active"
        ),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn bad_input_exits_2() {
    let bad_plan = tmp(
        "bad.json",
        r#"{"steps": [{"primitive": "selector", "control": "direction_selector", "position": "UP"}]}"#,
    );
    let o = panelshield(
        &[
            "fsm",
            "check",
            "--panel",
            "vfd",
            "--plan",
            &bad_plan,
            "--state",
            "ready_local",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("`UP` is not a position"),
        "{}",
        text(&o.stderr)
    );
    let o = panelshield(
        &["fsm", "check", "--panel", "nope", "--plan", &bad_plan],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    // A spec whose [fsm] section does not compile is bad input, located.
    let vfd = include_str!("../panelshield-ir/panels/vfd.toml")
        .replace("by = [\"dir_rev\"]", "by = [\"dir_reverse\"]");
    let spec = tmp("broken.toml", &vfd);
    let o = panelshield(&["fsm", "dot", "--panel", &spec], None);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("the [fsm] section of panel `vfd` does not compile"),
        "{err}"
    );
    assert!(
        err.contains("broken.toml:") && err.contains("unknown action class `dir_reverse`"),
        "{err}"
    );
    // Usage errors.
    let o = panelshield(&["fsm", "check", "--panel", "vfd"], None);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn dot_draws_the_tables_and_the_product() {
    let o = panelshield(&["fsm", "dot", "--panel", "vfd"], None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.starts_with("digraph \"vfd fsm\" {"), "{out}");
    assert!(
        out.contains("subgraph cluster_m2"),
        "one cluster per mode variable"
    );
    assert!(out.contains("V-DIR-FWD-REV: only via OFF"), "{out}");
    assert!(out.contains("Forbidden actions"), "{out}");
    let o = panelshield(&["fsm", "dot", "--panel", "vfd", "--product"], None);
    assert_eq!(o.status.code(), Some(0));
    let out = text(&o.stdout);
    assert!(out.starts_with("digraph \"vfd modes\" {"), "{out}");
    assert!(out.contains("forbidden: start, jog"), "{out}");
}

#[test]
fn dot_with_format_json_is_a_usage_error() {
    let o = panelshield(&["--format", "json", "fsm", "dot", "--panel", "vfd"], None);
    assert_eq!(o.status.code(), Some(2));
    // Not DOT: the error as JSON (and on stderr).
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("a JSON error, not DOT");
    assert_eq!(v["error"]["exit_code"], 2);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--format json"), "{err}");
}
