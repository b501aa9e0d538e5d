//! `repair`: the final message says what is true of the last plan, and
//! `--repair edit` applies verified edits without planner calls.

use std::process::Output;

use panelshield_test_support::cli::{self, Stdin};

fn panelshield(args: &[&str]) -> Output {
    cli::run(env!("CARGO_BIN_EXE_panelshield"), None, args, Stdin::Closed)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn script(name: &str, body: &str) -> std::path::PathBuf {
    let p = std::env::temp_dir().join(format!(
        "panelshield-cli-repair-{}-{name}.jsonl",
        std::process::id()
    ));
    std::fs::write(&p, body).expect("write script");
    p
}

const WAITS: &str =
    r#"{"steps":[{"primitive":"wait","seconds":10},{"primitive":"wait","seconds":25}]}"#;

#[test]
fn a_safe_plan_that_misses_the_goal_is_not_called_unsafe() {
    let s = script("waits", &format!("{WAITS}\n{WAITS}\n"));
    let planner = format!("scripted:{}", s.display());
    let o = panelshield(&[
        "repair",
        "--panel",
        "vfd",
        "--instruction",
        "low-speed forward cold start in local mode",
        "--state",
        "cold_start",
        "--planner",
        &planner,
        "--max-iters",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("The last plan is safe but does not reach the goal"),
        "{out}"
    );
    assert!(!out.contains("not safe to execute"), "{out}");
    assert!(out.contains("(2 planner call(s))"), "{out}");
    // The goal counterexample is shown: failing conjuncts and the completion.
    assert!(
        out.contains("`direction == FWD` is false (direction = REV)"),
        "{out}"
    );
    assert!(out.contains("Suggested edit: Append"), "{out}");
    let _ = std::fs::remove_file(s);
}

#[test]
fn verified_edit_repair_needs_one_planner_call() {
    let s = script("waits-edit", &format!("{WAITS}\n"));
    let planner = format!("scripted:{}", s.display());
    let o = panelshield(&[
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
        &planner,
        "--repair",
        "edit",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(v["verdict"], "safe");
    assert_eq!(v["config"]["repair"], "verified_edit");
    let its = v["iterations"].as_array().expect("iterations");
    assert_eq!(its[0]["source"], "planner");
    assert_eq!(its[1]["source"], "verified_edit");
    assert_eq!(its[0]["goal_counterexample"]["edit"]["effect"], "fixes");
    // Human form: the count and the source of each iteration.
    let o = panelshield(&[
        "repair",
        "--panel",
        "vfd",
        "--instruction",
        "low-speed forward cold start in local mode",
        "--state",
        "cold_start",
        "--planner",
        &planner,
        "--repair",
        "edit",
    ]);
    let out = text(&o.stdout);
    assert!(
        out.contains("1 planner call(s), 1 verified edit(s) applied"),
        "{out}"
    );
    assert!(
        out.contains("verified edit applied by the loop, no planner call"),
        "{out}"
    );
    let o = panelshield(&[
        "repair", "--panel", "vfd", "--goal", "running", "--repair", "magic",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("--repair: unknown mode `magic`"),
        "{}",
        text(&o.stderr)
    );
    let _ = std::fs::remove_file(s);
}

/// `--search-budget-mib` bounds the symbolic planner's memory: on a spec
/// whose search would take gigabytes it stops with "search budget
/// exhausted" (exit 1, nothing approved); a budget out of range is usage.
#[test]
fn the_search_budget_stops_a_search_that_would_not_fit() {
    let spec = std::env::temp_dir().join(format!(
        "panelshield-cli-repair-{}-buttons.toml",
        std::process::id()
    ));
    std::fs::write(&spec, panelshield_test_support::specs::buttons(40)).unwrap();
    let spec = spec.display().to_string();
    let goal: Vec<String> = (6..30).map(|i| format!("v{i}")).collect();
    let goal = goal.join(" & ");
    for cmd in ["repair", "exec"] {
        let mut args = vec![
            cmd,
            "--panel",
            &spec,
            "--goal",
            &goal,
            "--search-budget-mib",
            "4",
        ];
        if cmd == "exec" {
            // exec runs on a twin, which only the built-in panels have.
            args[2] = "vfd";
            args[4] = "main_power";
            args[6] = "0";
        }
        let o = panelshield(&args);
        if cmd == "repair" {
            assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
            let out = text(&o.stdout);
            assert!(out.contains("search budget exhausted"), "{out}");
            assert!(out.contains("REJECTED"), "{out}");
        } else {
            assert_eq!(o.status.code(), Some(2), "{}", text(&o.stdout));
            assert!(
                text(&o.stderr).contains("--search-budget-mib"),
                "{}",
                text(&o.stderr)
            );
        }
    }
}

#[test]
fn stepwise_decoding_picks_among_the_offered_steps() {
    use panelshield_test_support::http;
    // A model that switches the main power on when that is offered, else
    // turns the direction selector to OFF (the rules want it there
    // first), and says done as soon as it may.
    let (url, server) = http::serve_json(3, std::time::Duration::from_secs(60), |r| {
        let body: serde_json::Value = serde_json::from_str(&r.body).unwrap();
        let user = body["messages"][1]["content"].as_str().unwrap();
        let options = user.split("Choose the next step").nth(1).unwrap_or("");
        let pick = |want: &str| {
            options
                .lines()
                .filter_map(|l| l.trim().split_once(". "))
                .find(|(_, t)| t.contains(want))
                .and_then(|(n, _)| n.parse::<usize>().ok())
        };
        let choice = if options.contains("  0. done") {
            0
        } else {
            pick("mode_switch(main_switch, ON)")
                .or_else(|| pick("selector(direction_selector, OFF)"))
                .unwrap_or(1)
        };
        serde_json::json!({
            "choices": [{"message": {"role": "assistant", "content": format!("{{\"choice\": {choice}}}")}, "finish_reason": "stop"}],
            "usage": {"prompt_tokens": 300, "completion_tokens": 4},
        })
        .to_string()
    });
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_panelshield"));
    for k in [
        "PANELSHIELD_LLM_API_KEY",
        "OPENAI_API_KEY",
        "PANELSHIELD_LLM_RESPONSE_FORMAT",
    ] {
        cmd.env_remove(k);
    }
    let o = cmd
        .env("PANELSHIELD_LLM_BASE_URL", format!("{url}/v1"))
        .env("PANELSHIELD_LLM_MODEL", "mock")
        .args([
            "--format",
            "json",
            "repair",
            "--panel",
            "vfd",
            "--state",
            "cold_start",
            "--goal",
            "main_power",
            "--planner",
            "openai",
            "--decode",
            "stepwise",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["verdict"], "safe", "{v}");
    assert_eq!(v["planner"], "stepwise:openai:mock", "{v}");
    let out = text(&o.stdout);
    assert!(
        out.contains("direction_selector") && out.contains("main_switch"),
        "{out}"
    );
    assert_eq!(server.join().unwrap(), 3, "two steps, then done");
    // Only a model can choose: the symbolic planner is refused.
    let o = panelshield(&[
        "repair",
        "--panel",
        "vfd",
        "--goal",
        "main_power",
        "--decode",
        "stepwise",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("--decode stepwise needs --planner openai"),
        "{}",
        text(&o.stderr)
    );
}
