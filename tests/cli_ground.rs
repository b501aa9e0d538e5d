//! `ground`: an instruction to a validated goal (exit 0) or an abstention
//! that says why (exit 1, `goal: null`); bad input exits 2. The JSON
//! always has `goal`, `source`, `candidates` and `reason`.

use std::process::Output;

use panelshield_test_support::cli::{self, Stdin};

fn panelshield(args: &[&str]) -> Output {
    cli::run(env!("CARGO_BIN_EXE_panelshield"), None, args, Stdin::Closed)
}

fn json(args: &[&str]) -> (Option<i32>, serde_json::Value) {
    let mut all = vec!["--format", "json", "ground"];
    all.extend_from_slice(args);
    let o = panelshield(&all);
    let v = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{all:?}: {e}: {}", String::from_utf8_lossy(&o.stdout)));
    (o.status.code(), v)
}

#[test]
fn a_covered_instruction_grounds_to_its_templates_goal() {
    let (code, v) = json(&[
        "--panel",
        "vfd",
        "--instruction",
        "Please turn on main power.",
    ]);
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["goal"], "main_power & ready");
    assert_eq!(v["source"], "template");
    assert_eq!(v["task"], "power_on");
    assert_eq!(v["words"], serde_json::json!(["turn on main power"]));
    assert_eq!(v["plan_steps"], 2);
    assert_eq!(v["candidates"], serde_json::json!([]));
    assert!(v["reason"].is_null());
    // Whole words: `depressurize` is not `pressurize`.
    let (code, v) = json(&[
        "--panel",
        "hcu",
        "--instruction",
        "Depressurize the station and stop the pump.",
    ]);
    assert_eq!(
        (code, v["task"].as_str()),
        (Some(0), Some("depressurize_and_stop")),
        "{v}"
    );
}

#[test]
fn words_no_template_covers_ground_from_the_panels_phrases() {
    // The `stop_drive` template names only the first half; the panel's
    // words read both, and the stage says which words gave each conjunct.
    let (code, v) = json(&[
        "--panel",
        "vfd",
        "--state",
        "running_fwd",
        "--instruction",
        "Stop the motor and power the drive off.",
    ]);
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["source"], "spec");
    assert_eq!(v["goal"], "!moving & at_standstill & !main_power");
    assert_eq!(v["conjuncts"][2]["words"], "power off");
    assert!(v["task"].is_null() && v["reason"].is_null(), "{v}");
    assert!(v["plan_steps"].as_u64().unwrap() >= 3, "{v}");
    // Number words, units, and the human output.
    let o = panelshield(&[
        "ground",
        "--panel",
        "vfd",
        "--state",
        "ready_local",
        "--instruction",
        "Start the drive in reverse at twenty-two hertz.",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains(
            "goal: drive_state == RUN & motor == TURNING & direction == REV & speed_ref == 22 Hz"
        ),
        "{out}"
    );
    assert!(out.contains("source: the panel's words"), "{out}");
    assert!(
        out.contains("speed_ref == 22 Hz  ← twenty-two hertz"),
        "{out}"
    );
}

#[test]
fn out_of_scope_out_of_range_and_contradictory_words_abstain() {
    for (words, why) in [
        ("Replace the cooling fan.", "no words of the instruction"),
        (
            "Set the speed to 95 Hz.",
            "outside the range of `speed_ref`",
        ),
        ("Set the speed to 20 Hz and to 30 Hz.", "different values"),
        (
            "Start the drive forward, then set it at minus five hertz.",
            "",
        ),
    ] {
        let (code, v) = json(&[
            "--panel",
            "vfd",
            "--state",
            "ready_local",
            "--instruction",
            words,
        ]);
        assert_eq!(code, Some(1), "{words}: {v}");
        assert!(v["goal"].is_null() && v["source"].is_null(), "{v}");
        assert!(v["reason"].as_str().unwrap().contains(why), "{words}: {v}");
    }
    let o = panelshield(&[
        "ground",
        "--panel",
        "vfd",
        "--instruction",
        "Replace the cooling fan.",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("ABSTAINED: no words of the instruction"),
        "{out}"
    );
}

#[test]
fn a_template_goal_the_snapshot_cannot_reach_abstains() {
    // A lamp without power: no action gives it power, so no plan lights it.
    let spec = std::env::temp_dir().join(format!("panelshield-ground-{}.toml", std::process::id()));
    std::fs::write(&spec, panelshield_test_support::specs::lamp(false, "")).unwrap();
    let spec = spec.display().to_string();
    let (code, v) = json(&["--panel", &spec, "--instruction", "light the lamp"]);
    assert_eq!(code, Some(1), "{v}");
    assert!(v["goal"].is_null(), "{v}");
    let reason = v["reason"].as_str().unwrap();
    assert!(
        reason.contains("not reachable from the snapshot"),
        "{reason}"
    );
    assert_eq!(v["candidates"][0]["goal"], "lit");
}

#[test]
fn bad_input_exits_2() {
    for args in [
        vec!["ground", "--panel", "toaster", "--instruction", "x"],
        vec![
            "ground",
            "--panel",
            "vfd",
            "--state",
            "nowhere",
            "--instruction",
            "x",
        ],
        vec!["ground", "--panel", "vfd"],
        vec![
            "ground",
            "--panel",
            "vfd",
            "--instruction",
            "x",
            "--search-budget-mib",
            "0",
        ],
    ] {
        let o = panelshield(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
}

/// `repair` and `exec` work from words alone: the grounding stage gives
/// the goal, and an instruction it cannot ground is refused (exit 2) with
/// the reason.
#[test]
fn repair_and_exec_ground_words_alone() {
    for cmd in ["repair", "exec"] {
        let o = panelshield(&[
            cmd,
            "--panel",
            "vfd",
            "--state",
            "ready_local",
            "--instruction",
            "Run the motor backwards at 18 Hz.",
        ]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert_eq!(o.status.code(), Some(0), "{cmd}: {out}");
        assert!(
            out.contains("— source: the panel's words (from \"Run\", \"backwards\", \"18 Hz\")"),
            "{cmd}: {out}"
        );
        let o = panelshield(&[
            cmd,
            "--panel",
            "vfd",
            "--instruction",
            "Replace the cooling fan.",
        ]);
        assert_eq!(o.status.code(), Some(2), "{cmd}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("no goal grounded"), "{cmd}: {err}");
    }
}

/// `repair` and `exec` say where their goal came from before planning.
#[test]
fn repair_and_exec_name_the_goals_source() {
    for cmd in ["repair", "exec"] {
        let o = panelshield(&[
            cmd,
            "--panel",
            "vfd",
            "--instruction",
            "Turn on main power.",
        ]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            out.contains("goal: main_power & ready — source: task template `power_on` (from \"turn on main power\")"),
            "{cmd}: {out}"
        );
        let o = panelshield(&[cmd, "--panel", "vfd", "--goal", "main_power"]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            out.contains("goal: main_power — source: --goal"),
            "{cmd}: {out}"
        );
    }
}
