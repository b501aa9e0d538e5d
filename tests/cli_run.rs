//! The `demo`, `spec check` and `run` commands: output, JSON shape and exit
//! codes (0 ok, 1 findings, 2 bad input).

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
    let dir = std::env::temp_dir().join(format!("panelshield-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn spec_check_builtin_ok() {
    let o = panelshield(&["spec", "check", "--panel", "vfd"], None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("ok"), "{}", text(&o.stdout));
    let o = panelshield(
        &["--format", "json", "spec", "check", "--panel", "vfd"],
        None,
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["valid"], true);
    assert!(v["rules"].as_u64().unwrap() >= 15);
}

#[test]
fn spec_check_reports_all_diagnostics_with_exit_1() {
    let p = tmp(
        "bad.toml",
        "[panel]\nname = \"x\"\ntitle = \"t\"\nconfidence_threshold = 2.0\n\n[[variable]]\nname = \"a\"\ntype = \"bool\"\nrole = \"nope\"\n",
    );
    let o = panelshield(&["spec", "check", "--panel", &p], None);
    assert_eq!(o.status.code(), Some(1));
    let out = text(&o.stdout);
    assert!(
        out.contains("bad.toml:4:24: confidence_threshold 2 outside [0, 1]"),
        "{out}"
    );
    assert!(out.contains("bad.toml:9:8: unknown role `nope`"), "{out}");
    assert!(out.contains("2 diagnostics"), "{out}");
}

/// One pass over a spec: an error in the model-level entries of a rule (an
/// unknown clause id) does not hide the errors the shield finds in the
/// formulas (an unknown atom, a syntax error), before or after it; an
/// error in the model itself stops there (the formulas need the model).
#[test]
fn spec_check_reports_rule_metadata_and_formula_errors_together() {
    let vfd = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/panelshield-ir/panels/vfd.toml"
    ))
    .unwrap();
    let cite = "clauses = [\"VFD-M-4.2\"]";
    let before = "formula = \"G((dir_change & direction != OFF) -> Y(at_standstill))\"";
    let after = "formula = \"G((start_cmd | jog_cmd) -> Y(direction != OFF))\"";
    for part in [cite, before, after] {
        assert!(vfd.contains(part), "{part}");
    }
    let bad = vfd
        .replacen(cite, "clauses = [\"VFD-X-9\"]", 1)
        .replacen(before, &before.replace("dir_change", "dir_chang"), 1)
        .replacen(after, &after.replace("!=", "!!="), 1);
    let p = tmp("vfd_three.toml", &bad);
    let o = panelshield(&["spec", "check", "--panel", &p], None);
    assert_eq!(o.status.code(), Some(1));
    let out = text(&o.stdout);
    assert!(out.contains("unknown clause id `VFD-X-9`"), "{out}");
    assert!(out.contains("unknown atom `dir_chang`"), "{out}");
    assert!(
        out.contains("rule R-DIR-BEFORE-START: expected ')'"),
        "{out}"
    );
    assert!(out.contains("3 diagnostics"), "{out}");
    let lines: Vec<&str> = out.lines().collect();
    assert!(
        lines[0].contains("VFD-X-9") && lines[2].contains("R-DIR-BEFORE-START"),
        "{out}"
    );
    // A broken variable: the model does not load, so only that is said.
    let broken = bad.replacen("type = \"bool\"", "type = \"boolean\"", 1);
    let p = tmp("vfd_model.toml", &broken);
    let o = panelshield(&["spec", "check", "--panel", &p], None);
    assert_eq!(o.status.code(), Some(1));
    let out = text(&o.stdout);
    assert!(!out.contains("dir_chang"), "{out}");
}

#[test]
fn unknown_panel_is_bad_input() {
    let o = panelshield(&["spec", "check", "--panel", "nope"], None);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("unknown panel `nope`"));
}

#[test]
fn run_prints_every_state() {
    let plan = r#"{"steps": [
        {"primitive": "mode_switch", "control": "main_switch", "mode": "ON"},
        {"primitive": "selector", "control": "direction_selector", "position": "OFF"}
    ]}"#;
    let o = panelshield(
        &[
            "run",
            "--panel",
            "vfd",
            "--plan",
            "-",
            "--state",
            "cold_start",
        ],
        Some(plan),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("s0")
            && out.contains("η1  mode_switch(main_switch, ON)")
            && out.contains("s2"),
        "{out}"
    );
    assert!(out.contains("*direction=OFF"), "{out}");
    let o = panelshield(
        &[
            "--format",
            "json",
            "run",
            "--panel",
            "vfd",
            "--plan",
            "-",
            "--state",
            "ambiguous_direction",
        ],
        Some(plan),
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["states"].as_array().unwrap().len(), 3);
    assert_eq!(
        v["states"][0]["values"]["direction"],
        serde_json::Value::Null
    );
    assert_eq!(v["ambiguous"][0]["variable"], "direction");
    assert_eq!(v["states"][2]["values"]["direction"], "OFF");
}

#[test]
fn run_bad_inputs_exit_2_with_location() {
    let o = panelshield(
        &["run", "--panel", "vfd", "--plan", "-"],
        Some("{\"steps\": [\n {\"primitive\": \"selector\"}]}"),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("line 2"), "{}", text(&o.stderr));
    let o = panelshield(
        &["run", "--panel", "vfd", "--plan", "-"],
        Some(
            r#"{"steps": [{"primitive": "selector", "control": "direction_selector", "position": "UP"}]}"#,
        ),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("step 1"), "{}", text(&o.stderr));
    let snap = tmp("snap.json", r#"{"bits": {"main_powr": true}}"#);
    let o = panelshield(
        &["run", "--panel", "vfd", "--plan", "-", "--state", &snap],
        Some(r#"{"steps": []}"#),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("bits.main_powr: unknown variable"),
        "{}",
        text(&o.stderr)
    );
    let o = panelshield(&["run", "--panel", "vfd"], None);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn plan_schema_is_json() {
    let o = panelshield(&["spec", "plan-schema"], None);
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v.to_string().contains("set_point"));
    // The panel's own schema: its controls as consts, no free strings.
    let o = panelshield(&["spec", "plan-schema", "--panel", "vfd"], None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let alts = v["properties"]["steps"]["items"]["anyOf"]
        .as_array()
        .unwrap();
    assert!(
        alts.iter()
            .any(|a| a["properties"]["control"]["const"] == "speed_knob")
    );
    assert!(!v.to_string().contains("main_power"));
    let o = panelshield(&["spec", "plan-schema", "--panel", "no-such-panel"], None);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn spec_check_compiles_rules_automaton_and_layout_too() {
    // What `verify` and `robot plan` compile is checked here as well: a rule
    // that does not parse, a chained `->`, and a layout entry renamed to a
    // control that does not exist (so the real one has none) are all
    // reported together, located, in file order, with exit 1.
    const VFD: &str = include_str!("../panelshield-ir/panels/vfd.toml");
    let first = VFD.find("formula = \"").expect("a rule formula");
    let end = first + VFD[first..].find('\n').expect("line end");
    let second = end + VFD[end..].find("formula = \"").expect("a second formula");
    let end2 = second + VFD[second..].find('\n').expect("line end");
    let mut spec = format!(
        "{}formula = \"G(start_cmd U)\"{}formula = \"G(start_cmd -> check_ready -> ready)\"{}",
        &VFD[..first],
        &VFD[end..second],
        &VFD[end2..]
    );
    let estop = "estop_button = { at = [";
    assert!(spec.contains(estop));
    spec = spec.replacen(estop, "no_such_button = { at = [", 1);
    let p = tmp("bad_sections.toml", &spec);
    let o = panelshield(&["spec", "check", "--panel", &p], None);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    // Line numbers from the original file: the edits keep every line.
    let line = |at: usize| VFD[..at].matches('\n').count() + 1;
    assert!(
        out.contains(&format!("bad_sections.toml:{}:", line(first)))
            && out.contains("expected formula after 'U'"),
        "{out}"
    );
    assert!(
        out.contains(&format!("bad_sections.toml:{}:13:", line(second)))
            && out.contains("without parentheses is ambiguous"),
        "{out}"
    );
    assert!(out.contains("unknown control `no_such_button`"), "{out}");
    assert!(out.contains("has no entry for `estop_button`"), "{out}");
    assert!(out.contains("4 diagnostics"), "{out}");
    let o = panelshield(&["--format", "json", "spec", "check", "--panel", &p], None);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["valid"], false);
    assert_eq!(v["diagnostics"].as_array().map(Vec::len), Some(4));
}

#[test]
fn plan_and_state_cannot_both_be_stdin() {
    for cmd in [
        &["run"][..],
        &["verify"],
        &["fsm", "check"],
        &["robot", "plan"],
    ] {
        let mut args: Vec<&str> = cmd.to_vec();
        args.extend(["--panel", "vfd", "--plan", "-", "--state", "-"]);
        // Refused before anything is read.
        let o = panelshield(&args, None);
        assert_eq!(o.status.code(), Some(2), "{cmd:?}");
        assert!(
            text(&o.stderr).contains("`--plan -` and `--state -` both read standard input"),
            "{cmd:?}: {}",
            text(&o.stderr)
        );
    }
}

/// The run's JSON is typed: booleans, numbers (units once, under `units`),
/// enumeration names and `{lo, hi}` intervals; `state` is the snapshot's
/// bare name and the reason a default was chosen is `state_note`.
#[test]
fn run_json_values_are_typed_and_the_state_is_a_name() {
    let plan =
        r#"{"steps": [{"primitive": "mode_switch", "control": "main_switch", "mode": "ON"}]}"#;
    let o = panelshield(
        &["--format", "json", "run", "--panel", "vfd", "--plan", "-"],
        Some(plan),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["state"], "cold_start");
    assert!(
        v["state_note"]
            .as_str()
            .unwrap()
            .contains("default snapshot"),
        "{v}"
    );
    assert_eq!(v["units"]["speed_ref"], "Hz");
    let s0 = &v["states"][0]["values"];
    assert_eq!(s0["main_power"], false);
    assert_eq!(s0["direction"], "REV");
    // A reading at confidence: the tolerance band, as an interval.
    assert!(
        s0["speed_ref"]["lo"].is_number() && s0["speed_ref"]["hi"].is_number(),
        "{s0}"
    );
    assert_eq!(v["states"][1]["values"]["main_power"], true);
    let o = panelshield(
        &[
            "--format",
            "json",
            "run",
            "--panel",
            "vfd",
            "--plan",
            "-",
            "--state",
            "ready_local",
        ],
        Some(plan),
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["state"], "ready_local");
    assert!(v["state_note"].is_null(), "{v}");
}

#[test]
fn spec_describe_lists_what_a_plan_can_use() {
    let o = panelshield(&["spec", "describe", "--panel", "vfd"], None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("direction_selector [selector]") && out.contains("FWD | OFF | REV"),
        "{out}"
    );
    assert!(out.contains("R-POWER-OFF-STOPPED [ltl]"), "{out}");
    assert!(out.contains("G-POWER-OFF-STANDSTILL [guard]"), "{out}");
    let o = panelshield(
        &["--format", "json", "spec", "describe", "--panel", "vfd"],
        None,
    );
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["panel"], "vfd");
    let knob = v["controls"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["kind"] == "knob")
        .expect("the VFD has a speed knob");
    assert_eq!(knob["primitives"], serde_json::json!(["set_point"]));
    assert_eq!(knob["unit"], "Hz");
    assert!(knob["range"].as_array().unwrap().len() == 2, "{knob}");
    let rules = v["rules"].as_array().unwrap();
    let check = panelshield(
        &["--format", "json", "spec", "check", "--panel", "vfd"],
        None,
    );
    let c: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
    let ltl = rules.iter().filter(|r| r["kind"] == "ltl").count();
    assert_eq!(ltl as u64, c["rules"].as_u64().unwrap());
    assert!(
        rules
            .iter()
            .all(|r| !r["clauses"].as_array().unwrap().is_empty() || r["kind"] != "ltl")
    );
    assert!(
        v["tasks"]
            .as_array()
            .unwrap()
            .iter()
            .all(|t| !t["phrases"].as_array().unwrap().is_empty())
    );
    let o = panelshield(&["spec", "describe", "--panel", "no-such-panel"], None);
    assert_eq!(o.status.code(), Some(2));
}
