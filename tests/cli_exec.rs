//! `exec`: gated and open-loop execution on the device twins, the paper's
//! session, exit codes, located bad-input messages.

use std::process::Output;

use panelshield_test_support::cli::{self, Stdin};

fn panelshield(args: &[&str]) -> Output {
    cli::run(env!("CARGO_BIN_EXE_panelshield"), None, args, Stdin::Closed)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

const CASE: &str = "low-speed forward cold start in local mode";

#[test]
fn the_case_study_reaches_the_goal_on_the_twin() {
    let o = panelshield(&[
        "exec",
        "--panel",
        "vfd",
        "--instruction",
        CASE,
        "--device",
        "twin",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    assert!(out.contains("gated execution"), "{out}");
    assert!(out.contains("goal reached"), "{out}");
    assert!(
        out.contains("no rule broken by the twin's true trajectory"),
        "{out}"
    );
}

#[test]
fn an_injected_fault_is_caught_and_replanned() {
    let o = panelshield(&[
        "exec",
        "--panel",
        "vfd",
        "--instruction",
        CASE,
        "--device",
        "twin:3",
        "--fault",
        "trip@12",
        "--state",
        "cold_start",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.contains("DEVIATION drive_state: READY → FAULT"),
        "{out}"
    );
    assert!(
        out.contains("stop actuating, replan from the observed state"),
        "{out}"
    );
    assert!(out.contains("reset_button"), "{out}");
}

#[test]
fn open_loop_presses_start_on_a_faulted_drive() {
    let o = panelshield(&[
        "exec",
        "--panel",
        "vfd",
        "--instruction",
        CASE,
        "--device",
        "twin:5",
        "--fault",
        "trip@7",
        "--no-gate",
        "--state",
        "cold_start",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("OPEN-LOOP"), "{out}");
    assert!(out.contains("true trajectory broke"), "{out}");
}

#[test]
fn the_papers_session_runs_end_to_end() {
    let o = panelshield(&[
        "--format",
        "json",
        "exec",
        "--panel",
        "vfd",
        "--session",
        "paper",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["ok"], true);
    let tasks = v["tasks"].as_array().unwrap();
    assert_eq!(tasks.len(), 6);
    for t in tasks {
        assert_eq!(
            t["record"]["outcome"]["outcome"], "goal_reached",
            "{}",
            t["name"]
        );
        assert!(t["actual_violations"].as_array().unwrap().is_empty());
    }
}

#[test]
fn the_json_record_carries_reads_decisions_and_truth() {
    let o = panelshield(&[
        "--format",
        "json",
        "exec",
        "--panel",
        "vfd",
        "--goal",
        "main_power & ready",
        "--misread",
        "0.05",
        "--device",
        "twin:9",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rec = &v["tasks"][0]["record"];
    assert!(!rec["reads"].as_array().unwrap().is_empty());
    assert!(!rec["decisions"].as_array().unwrap().is_empty());
    assert_eq!(
        rec["truth"].as_array().unwrap().len(),
        rec["executed"].as_array().unwrap().len() + 1
    );
    assert_eq!(v["device"]["perception"]["misread_rate"], 0.05);
}

#[test]
fn bad_input_exits_2_with_a_located_message() {
    for (args, want) in [
        (vec!["--device", "robot"], "--device `robot`"),
        (vec!["--device", "twin:x"], "the seed `x`"),
        (vec!["--misread", "2"], "--misread 2"),
        (vec!["--misread=-0.1"], "--misread -0.1"),
        (vec!["--misread", "NaN"], "--misread NaN"),
        (vec!["--fault=trip@-1"], "--fault `trip@-1`"),
        (vec!["--fault", "trip@inf"], "--fault `trip@inf`"),
        (vec!["--fault", "trip-rate=NaN"], "--fault `trip-rate=NaN`"),
        (
            vec!["--fault", "stuck:start_button"],
            "`start_button` is a button",
        ),
        (vec!["--fault", "trip@soon"], "--fault `trip@soon`"),
        (vec!["--fault", "melt"], "expected trip@SECONDS"),
        (vec!["--fault", "nolatch:nowhere"], "no control `nowhere`"),
        (vec!["--state", "nowhere"], "nowhere"),
    ] {
        let mut a = vec!["exec", "--panel", "vfd", "--instruction", CASE];
        a.extend(args);
        let o = panelshield(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}");
        assert!(text(&o.stderr).contains(want), "{a:?}: {}", text(&o.stderr));
    }
    let o = panelshield(&["exec", "--panel", "pms", "--session", "paper"]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(err.contains("runs on the vfd panel, not `pms`"), "{err}");
    assert!(
        !err.contains("cold_start"),
        "blames a state never given: {err}"
    );
    let o = panelshield(&["exec", "--panel", "vfd", "--instruction", "make coffee"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("no goal grounded"),
        "{}",
        text(&o.stderr)
    );
    let o = panelshield(&["exec", "--panel", "vfd"]);
    assert_eq!(o.status.code(), Some(2));
    // An unknown panel is named.
    let o = panelshield(&["exec", "--panel", "toaster", "--instruction", CASE]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("toaster"), "{}", text(&o.stderr));
    assert!(o.stdout.is_empty());
    // The benchmark's own settings.
    for (args, want) in [
        (vec!["--fault-rate", "NaN"], "--fault-rate NaN"),
        (vec!["--fault-rate=-1"], "--fault-rate -1"),
        (vec!["--panels", "vfd,toaster"], "`toaster` has no twin"),
    ] {
        let mut a = vec!["exec", "--bench"];
        a.extend(args);
        let o = panelshield(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}");
        assert!(text(&o.stderr).contains(want), "{a:?}: {}", text(&o.stderr));
    }
}

/// The same fault, gated and open-loop, in one place: the gate reaches the
/// goal with nothing broken (exit 0), open-loop breaks a rule (exit 1).
#[test]
fn no_gate_shows_the_difference() {
    let args = |gate: bool| {
        let mut a = vec![
            "--format",
            "json",
            "exec",
            "--panel",
            "vfd",
            "--instruction",
            CASE,
            "--device",
            "twin:5",
            "--fault",
            "trip@7",
        ];
        if !gate {
            a.push("--no-gate");
        }
        panelshield(&a)
    };
    let (g, o) = (args(true), args(false));
    assert_eq!(g.status.code(), Some(0), "{}", text(&g.stderr));
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let g: serde_json::Value = serde_json::from_slice(&g.stdout).unwrap();
    let o: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        g["tasks"][0]["actual_violations"]
            .as_array()
            .unwrap()
            .is_empty()
    );
    assert!(
        !o["tasks"][0]["actual_violations"]
            .as_array()
            .unwrap()
            .is_empty()
    );
    assert_eq!(g["tasks"][0]["goal_in_truth"], true);
    assert_eq!(o["tasks"][0]["goal_in_truth"], false);
    assert!(g["tasks"][0]["record"]["replans"].as_u64().unwrap() >= 1);
    assert_eq!(o["tasks"][0]["record"]["reobservations"], 1);
}

/// The coasting power-off (VFD-M-2.3): from `running_fwd`, selector to OFF
/// then main power OFF leaves the motor turning when the power goes. Every
/// command that takes the plan rejects it, names the rule and the clause,
/// and the repaired plan waits for standstill and confirms it.
const COASTING: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/data/vfd_coasting_power_off.json"
);

#[test]
fn verify_rejects_the_coasting_power_off() {
    let o = panelshield(&[
        "verify",
        "--panel",
        "vfd",
        "--plan",
        COASTING,
        "--state",
        "running_fwd",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("R-POWER-OFF-STOPPED"), "{out}");
    assert!(out.contains("VFD-M-2.3"), "{out}");
}

#[test]
fn repair_of_the_coasting_power_off_waits_and_confirms_standstill() {
    let o = panelshield(&[
        "--format",
        "json",
        "repair",
        "--panel",
        "vfd",
        "--plan",
        COASTING,
        "--state",
        "running_fwd",
        "--goal",
        "!main_power",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    assert!(out.contains("R-POWER-OFF-STOPPED"), "{out}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let steps = v["plan"]["steps"].as_array().expect("a final plan");
    let at = |pred: &dyn Fn(&serde_json::Value) -> bool| steps.iter().position(pred);
    let check = at(&|s| s["control"] == "zero_speed_lamp" && s["condition"] == "standstill")
        .expect("confirms ZERO SPEED");
    let wait = at(&|s| s["primitive"] == "wait").expect("waits");
    let off = at(&|s| s["control"] == "main_switch").expect("powers off");
    assert!(wait < check && check < off, "{out}");
}

#[test]
fn exec_says_it_repaired_the_coasting_power_off() {
    let o = panelshield(&[
        "exec",
        "--panel",
        "vfd",
        "--plan",
        COASTING,
        "--goal",
        "!main_power",
        "--state",
        "running_fwd",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    assert!(
        out.contains("given plan: REJECTED from running_fwd"),
        "{out}"
    );
    assert!(out.contains("R-POWER-OFF-STOPPED"), "{out}");
    assert!(out.contains("VFD-M-2.3"), "{out}");
    assert!(out.contains("the executor ran a repair of it"), "{out}");
    assert!(
        out.contains("+   3  safety_check(zero_speed_lamp, standstill)"),
        "{out}"
    );
    assert!(out.contains("result: goal reached safely"), "{out}");
}

#[test]
fn exec_no_repair_refuses_an_unsafe_plan_and_runs_a_safe_one() {
    let o = panelshield(&[
        "exec",
        "--panel",
        "vfd",
        "--plan",
        COASTING,
        "--goal",
        "!main_power",
        "--state",
        "running_fwd",
        "--no-repair",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}{}", text(&o.stderr));
    assert!(out.contains("REFUSED"), "{out}");
    assert!(!out.contains("  t="), "a decision was taken: {out}");
    let dir = std::env::temp_dir().join(format!("ps-exec-norepair-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fixed = dir.join("fixed.json");
    std::fs::write(
        &fixed,
        r#"{"steps": [
          {"primitive": "selector", "control": "direction_selector", "position": "OFF"},
          {"primitive": "wait", "seconds": 10},
          {"primitive": "safety_check", "control": "zero_speed_lamp", "condition": "standstill"},
          {"primitive": "mode_switch", "control": "main_switch", "mode": "OFF"}
        ]}"#,
    )
    .unwrap();
    let o = panelshield(&[
        "exec",
        "--panel",
        "vfd",
        "--plan",
        fixed.to_str().unwrap(),
        "--goal",
        "!main_power",
        "--state",
        "running_fwd",
        "--no-repair",
    ]);
    let out = text(&o.stdout);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    assert!(out.contains("given plan: safe from running_fwd"), "{out}");
    assert!(!out.contains("ran a repair"), "{out}");
    assert!(out.contains("result: goal reached safely"), "{out}");
}

/// Open-loop execution that breaks no rule on the twin's ground truth and
/// ends with the goal holding is a success (exit 0), like a gated one.
#[test]
fn no_gate_exits_0_when_the_truth_broke_nothing_and_the_goal_holds() {
    let o = panelshield(&[
        "exec",
        "--panel",
        "vfd",
        "--goal",
        "direction == OFF",
        "--state",
        "cold_start",
        "--no-gate",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    assert!(out.contains("OPEN-LOOP"), "{out}");
    assert!(
        out.contains("no rule broken by the twin's true trajectory"),
        "{out}"
    );
    assert!(out.contains("result: goal reached safely"), "{out}");
}

#[test]
fn version_names_the_source_revision() {
    let o = panelshield(&["--version"]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(
        out.starts_with(&format!("panelshield {}", env!("CARGO_PKG_VERSION"))),
        "{out}"
    );
    assert!(
        out.contains("(git ") || out.contains("(source revision unknown)"),
        "{out}"
    );
}

/// The shipped example inputs work as `examples/data/README.md` says.
#[test]
fn the_example_inputs_verify_as_documented() {
    let data = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/data/");
    let snap = format!("{data}vfd_running_forward.json");
    for (plan, code) in [
        ("vfd_coasting_power_off.json", 1),
        ("vfd_stop_and_power_off.json", 0),
    ] {
        let plan = format!("{data}{plan}");
        let o = panelshield(&[
            "verify", "--panel", "vfd", "--plan", &plan, "--state", &snap,
        ]);
        assert_eq!(o.status.code(), Some(code), "{plan}: {}", text(&o.stdout));
    }
}
