//! `panelshield ltl check`: exit codes, JSON shape, human output, bad input.

use std::io::Write;
use std::process::{Command, Stdio};

fn run(args: &[&str], stdin: &str) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_panelshield"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run panelshield");
    // The CLI may exit (e.g. on a bad formula) before it reads its input;
    // the pipe is then closed and the write fails with EPIPE. That is not a
    // test failure: the exit code and stderr below are what is checked.
    let mut pipe = child.stdin.take().expect("stdin");
    match pipe.write_all(stdin.as_bytes()) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {}
        Err(e) => panic!("write stdin: {e}"),
    }
    drop(pipe);
    let out = child.wait_with_output().expect("wait");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json_check(formula: &str, trace: &str) -> (i32, serde_json::Value) {
    let (code, out, err) = run(
        &[
            "--format",
            "json",
            "ltl",
            "check",
            "--formula",
            formula,
            "--trace",
            "-",
        ],
        trace,
    );
    let v: serde_json::Value =
        serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out} {err}"));
    (code, v)
}

fn keys(v: &serde_json::Value) -> Vec<String> {
    let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
    k.sort();
    k
}

#[test]
fn satisfied_exits_0() {
    let (code, v) = json_check(
        "G (start -> O ready_checked)",
        r#"[["ready_checked"], ["start"], []]"#,
    );
    assert_eq!(code, 0);
    assert_eq!(
        keys(&v),
        [
            "cause",
            "earliest_violation",
            "kind",
            "subformula",
            "verdict"
        ]
    );
    assert_eq!(v["verdict"], "satisfied");
    assert!(v["earliest_violation"].is_null() && v["kind"].is_null());
    assert!(v["cause"].is_null() && v["subformula"].is_null());
}

#[test]
fn violated_exits_1_with_index_kind_and_cause() {
    let (code, v) = json_check(
        "G (start -> O ready_checked)",
        r#"[[], [], [], [], ["start"], ["ready_checked"]]"#,
    );
    assert_eq!(code, 1);
    assert_eq!(v["verdict"], "violated");
    assert_eq!(v["earliest_violation"], 4);
    assert_eq!(v["kind"], "prefix");
    assert_eq!(v["subformula"], "O ready_checked");
    assert_eq!(
        v["cause"],
        "`start` held at step 4 but `ready_checked` never held at or before step 4"
    );
    let (code, v) = json_check("F goal", r#"[{"goal": false}, {"goal": false}]"#);
    assert_eq!(code, 1);
    assert_eq!(
        (v["earliest_violation"].as_u64(), v["kind"].as_str()),
        (Some(1), Some("end"))
    );
}

#[test]
fn unknown_exits_1() {
    let (code, v) = json_check(
        "G guard_closed",
        r#"[{"guard_closed": true}, {"guard_closed": null}]"#,
    );
    assert_eq!(code, 1);
    assert_eq!(v["verdict"], "unknown");
    assert_eq!(v["kind"], "ambiguous");
    assert_eq!(v["earliest_violation"], 1);
}

#[test]
fn comparison_atoms_by_name() {
    let (code, v) = json_check(
        "G (speed <= 50 Hz | mode != AUTO)",
        r#"[{"speed<=50Hz": true, "mode != AUTO": false}, {"speed <= 50 Hz": false, "mode != AUTO": false}]"#,
    );
    assert_eq!(code, 1);
    assert_eq!(v["earliest_violation"], 1);
}

#[test]
fn human_output_underlines_and_names_the_step() {
    let (code, out, _) = run(
        &[
            "ltl",
            "check",
            "--formula",
            "G (start -> O ready_checked)",
            "--trace",
            "-",
        ],
        r#"[[], ["start"]]"#,
    );
    assert_eq!(code, 1);
    assert!(out.contains("violated at step 1"), "{out}");
    assert!(
        out.contains("  G (start -> O ready_checked)\n              ^^^^^^^^^^^^^^^\n"),
        "{out}"
    );
    assert!(out.contains("`start` held at step 1"), "{out}");
}

#[test]
fn bad_input_exits_2_with_position() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "a U",
            "[[]]",
            "expected formula after 'U', found end of input at 3..3",
        ),
        ("a", "[[\"a\"], ", "trace: invalid JSON: EOF while parsing"),
        ("a", "{}", "expected a JSON array of steps"),
        ("a", "[]", "empty trace"),
        (
            "a & b",
            r#"[{"a": true}]"#,
            "trace step 0: no value for atom `b`",
        ),
        ("a", r#"[{"a": 1}]"#, "must be true, false or null"),
        (
            "a",
            "[42]",
            "expected step 0 to be an array of atom names or an object of atom values at line 1 column 3",
        ),
        (
            "a",
            r#"[["a"], [true, false]]"#,
            "trace step 1: expected atom names (strings) in an array step, found true",
        ),
        // Duplicate keys are an error with a location, never "last wins".
        (
            "G p",
            r#"[{"p": false, "p": true}]"#,
            "trace step 0: duplicate key `p` (each atom is given once) at line 1 column 17",
        ),
        (
            "G p",
            r#"[{"p": true}, {"p": true, "p": true}]"#,
            "trace step 1: duplicate key `p`",
        ),
        (
            "G (speed <= 50)",
            r#"[{"speed<=50": false, "speed <= 50": true}]"#,
            "trace step 0: atom `speed <= 50` is given twice (as `speed<=50` and `speed <= 50`)",
        ),
        (
            "F p",
            r#"[["p", "p"]]"#,
            "trace step 0: atom `p` is listed twice",
        ),
        (
            "F p",
            r#"[["p"]] []"#,
            "trace: invalid JSON: trailing characters",
        ),
    ];
    let many = (0..65)
        .map(|i| format!("a{i}"))
        .collect::<Vec<_>>()
        .join(" | ");
    let at = many.find("a64").unwrap();
    let too_many = format!(
        "formula: the formula has 65 distinct atoms; the monitor supports at most 64 per formula (the first one over the limit, `a64`, is at {at}..{})",
        at + 3
    );
    let cases: Vec<(&str, &str, &str)> = cases
        .iter()
        .copied()
        .chain([(many.as_str(), "[[]]", too_many.as_str())])
        .collect();
    for (formula, trace, msg) in &cases {
        let (code, out, err) = run(
            &["ltl", "check", "--formula", formula, "--trace", "-"],
            trace,
        );
        assert_eq!(code, 2, "{formula} / {trace}: {out}{err}");
        assert!(
            err.contains(msg),
            "{formula} / {trace}: stderr {err:?} lacks {msg:?}"
        );
    }
}

/// `panelshield ltl check ARGS --trace -` on `trace`, through the shared
/// helper: (exit code, stdout, stderr).
fn check_with(args: &[&str], trace: &str) -> (i32, String, String) {
    use panelshield_test_support::cli;
    let mut all = vec!["ltl", "check"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--trace", "-"]);
    let out = cli::run(
        env!("CARGO_BIN_EXE_panelshield"),
        None,
        &all,
        cli::Stdin::Offered(trace),
    );
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_trace_name_the_formula_does_not_use_exits_2_unless_allowed() {
    // Listed and object steps alike: the error names the step, the name
    // and the formula's atoms, and says how to opt in.
    for trace in [
        r#"[["typo"], ["a"]]"#,
        r#"[{"a": false}, {"a": true, "typo": null}]"#,
    ] {
        let (code, out, err) = check_with(&["--formula", "F a"], trace);
        assert_eq!(code, 2, "{trace}: {out}{err}");
        assert!(
            err.contains("the formula has no atom `typo` (its atoms: `a`)"),
            "{trace}: {err}"
        );
        assert!(err.contains("pass --allow-extra-atoms"), "{err}");
        let step = if trace.starts_with("[[") { 0 } else { 1 };
        assert!(err.contains(&format!("trace step {step}:")), "{err}");
        // Opted in: ignored, and the verdict is the formula's own.
        let (code, out, err) = check_with(&["--formula", "F a", "--allow-extra-atoms"], trace);
        assert_eq!(code, 0, "{trace}: {out}{err}");
        assert!(out.contains("satisfied (2 steps)"), "{out}");
        assert!(!err.contains("warning"), "{err}");
    }
    // The JSON error document says the same (exit 2).
    let (code, out, _) = check_with(
        &["--formula", "F a", "--format", "json"],
        r#"[["a", "typo"]]"#,
    );
    assert_eq!(code, 2);
    let v: serde_json::Value = serde_json::from_str(&out).expect("one JSON document");
    let msg = v["error"]["message"].as_str().expect("a message");
    assert!(msg.contains("no atom `typo`"), "{msg}");
    // The flag is documented.
    let (code, out, _) = check_with(&["--help"], "");
    assert_eq!(code, 0);
    assert!(out.contains("--allow-extra-atoms"), "{out}");
}

#[test]
fn unseen_formula_atoms_are_warned() {
    // A formula atom that no step mentions is warned about (the likelier
    // typo), with its span in the formula; here the trace's misspelling is
    // an extra name, allowed.
    let args = ["--formula", "G (start -> O ready)", "--allow-extra-atoms"];
    let (code, _, err) = check_with(&args, r#"[["start", "redy"]]"#);
    assert_eq!(code, 1);
    assert!(
        err.contains(
            "warning: the formula's atom `ready` (at 14..19) appears in no step of the trace"
        ),
        "{err}"
    );
    // Without the flag the misspelt name itself is the error.
    let (code, _, err) = check_with(&args[..2], r#"[["start", "redy"]]"#);
    assert_eq!(code, 2);
    assert!(err.contains("no atom `redy`"), "{err}");
    // --deny-warnings turns the warning into an error.
    let mut strict = args.to_vec();
    strict.push("--deny-warnings");
    let (code, out, err) = check_with(&strict, r#"[["start", "redy"]]"#);
    assert_eq!(code, 2, "{out}{err}");
    assert!(
        err.contains("1 warning(s) and --deny-warnings was given"),
        "{err}"
    );
    // No warning, no error.
    let (code, _, err) = check_with(&strict, r#"[["ready"], ["start"]]"#);
    assert_eq!(code, 0, "{err}");
}
