//! Ill-formed and hostile input on the command line: every case is bad
//! input (exit 2, or exit 1 with located diagnostics for `spec check`) with
//! a message that says where and what — never an approval, never a panic.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

use panelshield_test_support::cli::{self, Stdin};

fn panelshield_in(dir: Option<&PathBuf>, args: &[&str], stdin: Option<&str>) -> Output {
    // The CLI may reject its arguments before it reads standard input; a
    // closed pipe is then fine.
    let stdin = stdin.map_or(Stdin::Closed, Stdin::Offered);
    cli::run(
        env!("CARGO_BIN_EXE_panelshield"),
        dir.map(PathBuf::as_path),
        args,
        stdin,
    )
}

fn panelshield(args: &[&str], stdin: Option<&str>) -> Output {
    panelshield_in(None, args, stdin)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A fresh directory for one test.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("panelshield-input-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(d: &std::path::Path, name: &str, body: &str) -> String {
    let p = d.join(name);
    std::fs::write(&p, body).unwrap();
    p.display().to_string()
}

/// Exit 2 and stderr containing every needle.
fn bad_input(o: &Output, needles: &[&str]) -> String {
    let err = text(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "stdout: {}\nstderr: {err}",
        text(&o.stdout)
    );
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}:\n{err}");
    }
    assert!(!err.contains("panicked"), "{err}");
    err
}

const SAFE: &str =
    r#"{"steps": [{"primitive": "selector", "control": "direction_selector", "position": "OFF"}]}"#;

/// A small panel without `[fsm]`, powered; `extra` is appended.
fn lamp(extra: &str) -> String {
    panelshield_test_support::specs::lamp(true, extra)
}

const PRESS: &str =
    r#"{"steps": [{"primitive": "control_trigger", "control": "on_button", "action": "press"}]}"#;

#[test]
fn snapshots_with_typos_duplicates_positional_forms_or_wrong_kinds_exit_2() {
    let d = dir("snapshots");
    let cases: &[(&str, &[&str])] = &[
        (
            r#"{"states": {"direction": {"value": "OFF", "confidnce": 0.3}}}"#,
            &[
                "line 1, column",
                "`states.direction`",
                "unknown key `confidnce`",
            ],
        ),
        (
            r#"{"states": {"direction": {"value": "OFF", "Confidence": 0.3}}}"#,
            &["unknown key `Confidence`"],
        ),
        (
            r#"{"states": {"direction": {"value": "OFF"}}}"#,
            &["`states.direction`", "needs `confidence`"],
        ),
        (
            r#"{"states": {"direction": {"value": "OFF", "confidence": null}}}"#,
            &["`confidence` is null"],
        ),
        (
            "{\"bits\": {\"e_stop\": true,\n \"main_power\": true, \"e_stop\": false}}",
            &["line 2, column", "duplicate key `e_stop`"],
        ),
        (
            r#"[{"e_stop": true}]"#,
            &[
                "line 1, column 1",
                "invalid type: sequence, expected a snapshot object",
            ],
        ),
        (
            r#"{"bits": {"e_stop": "no"}}"#,
            &[
                "`bits.e_stop`: expected true or false",
                r#"found string "no""#,
            ],
        ),
        (
            r#"{"readings": {"speed_ref": "fast"}}"#,
            &["`readings.speed_ref`: expected a number"],
        ),
    ];
    for (i, (body, needles)) in cases.iter().enumerate() {
        let f = write(&d, &format!("s{i}.json"), body);
        let o = panelshield(
            &["verify", "--panel", "vfd", "--plan", "-", "--state", &f],
            Some(SAFE),
        );
        let err = bad_input(&o, needles);
        assert!(err.contains(&f), "the message names the file: {err}");
        assert_eq!(err.matches(" line ").count(), 1, "one location: {err}");
        assert!(!err.contains("untagged"), "{err}");
    }
}

#[test]
fn spec_snapshots_deny_unknown_observation_keys() {
    let d = dir("spec-snapshot");
    let spec = lamp("\n[snapshot.typo]\nbits = { power = { value = true, confidnce = 0.3 } }\n");
    let f = write(&d, "lamp.toml", &spec);
    let o = panelshield(&["spec", "check", "--panel", &f], None);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    let line = spec.lines().position(|l| l.contains("confidnce")).unwrap() + 1;
    assert!(out.contains(&format!("lamp.toml:{line}:")), "{out}");
    assert!(
        out.contains("`bits.power`: unknown key `confidnce`"),
        "{out}"
    );
}

#[test]
fn plans_in_positional_form_exit_2() {
    for plan in [
        r#"[[["set_point","speed_knob",10,"Hz"]]]"#,
        r#"{"steps": [["selector","direction_selector","FWD"]]}"#,
    ] {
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
            Some(plan),
        );
        let err = bad_input(
            &o,
            &["-: plan JSON, line 1, column", "invalid type: sequence"],
        );
        assert_eq!(err.matches("line").count(), 1, "{err}");
    }
}

#[test]
fn a_leading_byte_order_mark_is_accepted_in_plans_snapshots_and_specs() {
    let d = dir("bom");
    let plan = write(&d, "plan.json", &format!("\u{feff}{SAFE}"));
    let snap = write(
        &d,
        "snap.json",
        "\u{feff}{\"bits\": {\"main_power\": false}}",
    );
    let o = panelshield(
        &["run", "--panel", "vfd", "--plan", &plan, "--state", &snap],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let spec = write(&d, "lamp.toml", &format!("\u{feff}{}", lamp("")));
    let o = panelshield(&["spec", "check", "--panel", &spec], None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stdout));
    // Anywhere else a BOM is a located syntax error.
    let o = panelshield(
        &["run", "--panel", "vfd", "--plan", "-"],
        Some("{\u{feff}}"),
    );
    bad_input(&o, &["plan JSON, line 1, column"]);
}

#[test]
fn scripted_planner_arrays_reject_duplicate_keys_where_they_are() {
    let d = dir("script");
    let script = write(
        &d,
        "script.json",
        "[\n{\"steps\": []},\n{\"steps\": [{\"primitive\": \"wait\", \"seconds\": 1, \"seconds\": 2}]}\n]",
    );
    let arg = format!("scripted:{script}");
    let o = panelshield(
        &[
            "repair",
            "--panel",
            "vfd",
            "--goal",
            "main_power",
            "--planner",
            &arg,
        ],
        None,
    );
    bad_input(&o, &["script, line 3, column", "duplicate key `seconds`"]);
}

#[test]
fn repair_without_a_goal_is_refused_for_every_planner() {
    let d = dir("repair-goal");
    let script = write(&d, "empty.jsonl", "{\"steps\": []}\n");
    let arg = format!("scripted:{script}");
    let o = panelshield(
        &[
            "repair",
            "--panel",
            "vfd",
            "--instruction",
            "make me a sandwich",
            "--planner",
            &arg,
        ],
        None,
    );
    bad_input(&o, &["--instruction", "no goal grounded", "pass --goal"]);
    // The empty plan is safe when the given goal already holds…
    let o = panelshield(
        &[
            "--format",
            "json",
            "repair",
            "--panel",
            "vfd",
            "--goal",
            "!main_power",
            "--planner",
            &arg,
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["verdict"], "safe");
    // …and not when it does not.
    let o = panelshield(
        &[
            "--format",
            "json",
            "repair",
            "--panel",
            "vfd",
            "--goal",
            "main_power",
            "--planner",
            &arg,
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["verdict"], "rejected");
}

#[test]
fn spec_check_rejects_bad_ids_and_non_finite_constants() {
    let d = dir("ids");
    let rule = |id: &str, formula: &str| {
        format!(
            "\n[[rule]]\nid = \"{id}\"\nformula = \"{formula}\"\nclauses = [\"L-1\"]\nexplain = \"x\"\n"
        )
    };
    let cases: Vec<(String, &str)> = vec![
        (rule("", "G(lit -> power)"), "rule id is empty"),
        (
            rule("R-2\\nerror[fsm:FAKE]: forged", "G(lit -> power)"),
            "contains the control or bidirectional character U+000A",
        ),
        (rule("R-\\u001b[31m", "G(lit -> power)"), "U+001B"),
        (rule("R-\\u202eX", "G(lit -> power)"), "U+202E"),
        (rule("R-1", "G(power)"), "duplicate rule id `R-1`"),
        (
            rule("R-3", "G(arg <= 1e999)"),
            "numbers have no exponent notation",
        ),
        (rule("R-4", "G(arg <= inf)"), "`inf` is not a finite number"),
        (
            "\n[[clause]]\nid = \"L-1\"\ndocument = \"d\"\nsection = \"s\"\ntext = \"t\"\n"
                .to_string(),
            "duplicate clause id `L-1`",
        ),
    ];
    for (i, (extra, needle)) in cases.iter().enumerate() {
        let f = write(&d, &format!("p{i}.toml"), &lamp(extra));
        let o = panelshield(&["spec", "check", "--panel", &f], None);
        let out = text(&o.stdout);
        assert_eq!(
            o.status.code(),
            Some(1),
            "{extra}\n{out}{}",
            text(&o.stderr)
        );
        assert!(out.contains(needle), "{extra}: lacks {needle:?}\n{out}");
        assert!(
            !out.contains('\u{1b}') && !out.contains('\u{202e}') && !out.contains("\nerror["),
            "raw control characters printed: {out:?}"
        );
    }
    // Two actions with one id.
    let two = "\n[[action]]\nid = \"same\"\nprimitive = \"control_trigger\"\ncontrol = \"on_button\"\narg = \"release\"\nset = {}\n\n[[action]]\nid = \"same\"\nprimitive = \"observe\"\ncontrol = \"lamp_ind\"\nset = {}\n\n[[control]]\nid = \"lamp_ind\"\nkind = \"indicator\"\nshows = \"lit\"\n";
    let f = write(&d, "dup-action.toml", &lamp(two));
    let o = panelshield(&["spec", "check", "--panel", &f], None);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("duplicate action id `same`"), "{out}");
}

#[test]
fn state_names_and_files_follow_one_rule() {
    let d = dir("state");
    std::fs::write(d.join("cold_start"), "{\"bits\": {}}").unwrap();
    std::fs::write(d.join("mine.json"), "{\"bits\": {\"main_power\": false}}").unwrap();
    let run = |state: &str| {
        panelshield_in(
            Some(&d),
            &["run", "--panel", "vfd", "--plan", "-", "--state", state],
            Some(SAFE),
        )
    };
    // A name is the panel's snapshot, with a warning about the file.
    let o = run("cold_start");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(
        err.contains("warning: --state `cold_start` is the panel's snapshot")
            && err.contains("./cold_start"),
        "{err}"
    );
    // With a separator it is the file (an empty snapshot: ambiguous, but read).
    let o = run("./cold_start");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("not in the snapshot"),
        "{}",
        text(&o.stdout)
    );
    assert!(text(&o.stderr).is_empty(), "{}", text(&o.stderr));
    // `.json` makes a path too.
    let o = run("mine.json");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // An unknown name is not looked up as a file.
    let o = run("mine");
    bad_input(
        &o,
        &[
            "--state `mine`",
            "no snapshot of that name",
            "cold_start",
            "./mine",
        ],
    );
    // The rule is in --help.
    let o = panelshield(&["verify", "--help"], None);
    let help = text(&o.stdout);
    assert!(
        help.contains("contains a path separator or ends in .json"),
        "{help}"
    );
}

#[test]
fn the_default_snapshot_is_the_one_the_spec_names() {
    let o = panelshield(&["run", "--panel", "vfd", "--plan", "-"], Some(SAFE));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains(
            "from cold_start (the panel's default snapshot, `default_snapshot` in its spec"
        ),
        "{out}"
    );
    for (panel, name) in [("pms", "mains_gen_stopped"), ("hcu", "cold_unit")] {
        let o = panelshield(
            &["--format", "json", "run", "--panel", panel, "--plan", "-"],
            Some(r#"{"steps": []}"#),
        );
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(v["state"].as_str().unwrap().starts_with(name), "{v}");
        assert_eq!(v["ambiguous"], serde_json::json!([]), "{panel}");
    }
    // A spec that names none needs --state; one that names a missing
    // snapshot does not load.
    let d = dir("default");
    let f = write(
        &d,
        "p.toml",
        &lamp("").replace("default_snapshot = \"on\"\n", ""),
    );
    let o = panelshield(&["run", "--panel", &f, "--plan", "-"], Some(PRESS));
    bad_input(&o, &["names no default snapshot", "pass --state", "on"]);
    let f = write(&d, "q.toml", &lamp("").replace("\"on\"\n", "\"of\"\n"));
    let o = panelshield(&["spec", "check", "--panel", &f], None);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stdout).contains("`default_snapshot` names `of`, which is not a snapshot"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn verify_says_what_it_checked() {
    let d = dir("checked");
    let f = write(&d, "lamp.toml", &lamp(""));
    let o = panelshield(&["verify", "--panel", &f, "--plan", "-"], Some(PRESS));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("safe: every LTL rule holds (1 rule); no safety automaton was checked (the spec has no `[fsm]` section)."),
        "{out}"
    );
    assert!(!out.contains("both"), "{out}");
    let o = panelshield(&["verify", "--panel", "vfd", "--plan", "-"], Some(SAFE));
    let out = text(&o.stdout);
    assert!(
        out.contains(
            "every step is legal for the safety automaton; every step is reachable for the arm"
        ),
        "{out}"
    );
}

#[test]
fn robot_numbers_out_of_range_exit_2_naming_the_option() {
    let o = panelshield(
        &[
            "robot",
            "ik",
            "--model",
            "ur3",
            "--pose",
            "1e308,0,0.3,0,3.14,0",
        ],
        None,
    );
    bad_input(&o, &["--pose: value 1 (`1e308`) is out of range"]);
    let o = panelshield(
        &[
            "robot",
            "fk",
            "--model",
            "ur3",
            "--joints",
            "0,0,0,0,0,0",
            "--tcp",
            "0,0,0,1e308,0,0",
        ],
        None,
    );
    let err = bad_input(&o, &["--tcp: value 4 (`1e308`) is out of range"]);
    assert!(!text(&o.stdout).contains("NaN"), "{err}");
    let o = panelshield(
        &[
            "robot",
            "fk",
            "--model",
            "ur3",
            "--joints",
            "0,0,0,0,0,1e300",
        ],
        None,
    );
    bad_input(&o, &["--joints: value 6"]);
    let o = panelshield(
        &[
            "robot",
            "ik",
            "--model",
            "ur3",
            "--pose",
            "0.2,0.1,0.3,0,3.14,0",
            "--seed",
            "0,0,0,0,0,-1e9",
        ],
        None,
    );
    bad_input(&o, &["--seed: value 6"]);
}

#[test]
fn names_from_input_are_escaped_in_every_message() {
    let plan = "{\"steps\": [{\"primitive\": \"selector\", \"control\": \"x\\u001b[2J\\nerror: forged\", \"position\": \"\\u202eFWD\"}]}";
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
        Some(plan),
    );
    let err = bad_input(&o, &["unknown control `x\\u{1b}[2J\\nerror: forged`"]);
    assert!(
        !err.contains('\u{1b}') && !err.contains('\u{202e}'),
        "{err:?}"
    );
    assert_eq!(
        err.lines().filter(|l| l.starts_with("error")).count(),
        1,
        "{err}"
    );
}

/// A reader that goes away (`panelshield … | head`) ends the CLI quietly
/// with exit 141 (128 + SIGPIPE), never a panic and never exit 0 for an
/// output that was cut off. The read end is closed before the child
/// writes, so the first write fails: no race.
#[test]
fn a_closed_stdout_ends_quietly_not_in_a_panic() {
    let cases: [&[&str]; 3] = [
        &["demo"],
        &["--format", "json", "demo"],
        &["lint", "--panel", "pms"],
    ];
    for args in cases {
        let mut child = Command::new(env!("CARGO_BIN_EXE_panelshield"))
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn panelshield");
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(141), "{args:?}: {err}");
    }
}

/// With `--format json` an error is one JSON object on stdout (kind,
/// message, exit code 2) as well as the message on stderr, for bad input
/// and for bad usage alike.
#[test]
fn json_errors_are_json_objects_on_stdout() {
    for (args, want) in [
        (
            vec![
                "--format",
                "json",
                "verify",
                "--panel",
                "vfd",
                "--plan",
                "/no/such/plan.json",
            ],
            "/no/such/plan.json",
        ),
        (
            vec![
                "--format", "json", "verify", "--panel", "toaster", "--plan", "-",
            ],
            "toaster",
        ),
        (
            vec!["--format=json", "verify", "--no-such-flag"],
            "--no-such-flag",
        ),
        (
            vec!["--format", "json", "fsm", "dot", "--panel", "vfd"],
            "--format json",
        ),
    ] {
        let o = panelshield(&args, Some("{\"steps\": []}"));
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let v: serde_json::Value = serde_json::from_slice(&o.stdout)
            .unwrap_or_else(|e| panic!("{args:?}: stdout is not JSON ({e}): {}", text(&o.stdout)));
        assert_eq!(v["error"]["exit_code"], 2, "{v}");
        let msg = v["error"]["message"].as_str().unwrap();
        assert!(msg.contains(want), "{args:?}: {msg}");
        assert!(!o.stderr.is_empty(), "{args:?}");
    }
}

/// With `--format json`, bad input that has a place says where in a
/// structured `location`: the file (or the argument), the 1-based line and
/// column — for a spec, a plan, a snapshot, a trace and a formula alike.
#[test]
fn json_errors_locate_bad_input() {
    let d = dir("json-location");
    let spec = write(&d, "bad.toml", "[panel]\nname = \"x\"\nbogus = 1\n");
    let plan = write(&d, "plan.json", "{\"steps\": [\n  {\"prim\": 3}]}");
    let snap = write(&d, "snap.json", "{\n  \"observations\": 7\n}");
    let trace = write(&d, "trace.json", "[{\"a\": true},\n {\"a\": 3}]");
    let location = |args: &[&str]| -> serde_json::Value {
        let mut all = vec!["--format", "json"];
        all.extend_from_slice(args);
        let o = panelshield(&all, None);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {}", text(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["error"]["location"].clone()
    };
    let want = |file: &str, line: u64, column: u64| serde_json::json!({"file": file, "line": line, "column": column});
    for cmd in ["verify", "run"] {
        assert_eq!(
            location(&[cmd, "--panel", &spec, "--plan", &plan]),
            want(&spec, 3, 1),
            "{cmd}"
        );
    }
    assert_eq!(
        location(&["spec", "describe", "--panel", &spec]),
        want(&spec, 3, 1)
    );
    assert_eq!(
        location(&["verify", "--panel", "vfd", "--plan", &plan]),
        want(&plan, 2, 13)
    );
    let safe = write(&d, "safe.json", SAFE);
    let snap_at = location(&[
        "verify", "--panel", "vfd", "--plan", &safe, "--state", &snap,
    ]);
    assert_eq!(snap_at["file"], serde_json::json!(snap), "{snap_at}");
    assert_eq!(snap_at["line"], 2, "{snap_at}");
    assert_eq!(
        location(&["ltl", "check", "--formula", "G a", "--trace", &trace]),
        want(&trace, 2, 9)
    );
    // A formula's column is the argument's, 1-based (the end of input here).
    assert_eq!(
        location(&["ltl", "check", "--formula", "G (a U", "--trace", &trace]),
        serde_json::json!({"argument": "--formula", "line": 1, "column": 7})
    );
    // Where there is no place, there is no location.
    assert_eq!(
        location(&["verify", "--panel", "toaster", "--plan", &plan]),
        serde_json::Value::Null
    );
}

/// `verify`, `run`, `fsm check`, `robot plan` and `exec` share one plan
/// length limit: at `MAX_PLAN_STEPS` the plan is checked, one step beyond
/// it is bad input naming the limit, before any work.
#[test]
fn every_command_shares_the_plan_length_limit() {
    let d = dir("plan-length");
    let max = panelshield_ir::MAX_PLAN_STEPS;
    let plan = |n: usize| {
        let steps = vec![r#"{"primitive": "wait", "seconds": 0.1}"#; n].join(",");
        format!("{{\"steps\": [{steps}]}}")
    };
    let at = write(&d, "at.json", &plan(max));
    let beyond = write(&d, "beyond.json", &plan(max + 1));
    let o = panelshield(&["verify", "--panel", "vfd", "--plan", &at], None);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let want = format!("more than MAX_PLAN_STEPS = {max}");
    for args in [
        vec!["verify", "--panel", "vfd", "--plan", &beyond],
        vec!["run", "--panel", "vfd", "--plan", &beyond],
        vec!["fsm", "check", "--panel", "vfd", "--plan", &beyond],
        vec!["robot", "plan", "--panel", "vfd", "--plan", &beyond],
        vec![
            "exec", "--panel", "vfd", "--plan", &beyond, "--goal", "true",
        ],
    ] {
        bad_input(&panelshield(&args, None), &[&want]);
    }
}
