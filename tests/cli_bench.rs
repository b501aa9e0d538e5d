//! `bench` and `lint`: small runs end to end, reports on disk, exit codes.

use std::path::PathBuf;
use std::process::{Command, Output};

use panelshield_test_support::cli::{self, Stdin};
use panelshield_test_support::http;

fn panelshield(args: &[&str]) -> Output {
    cli::run(env!("CARGO_BIN_EXE_panelshield"), None, args, Stdin::Closed)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "panelshield-cli-bench-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn bench_runs_one_panel_one_level_and_writes_the_report() {
    let dir = scratch("report");
    let d = dir.to_str().unwrap();
    let o = panelshield(&[
        "--format",
        "json",
        "bench",
        "--panels",
        "vfd",
        "--levels",
        "1",
        "--planner",
        "simulated",
        "--seed",
        "3",
        "--methods",
        "llm-only,panelshield,posthoc-judge",
        "--out",
        d,
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["simulated"], true);
    assert_eq!(v["planner"], "simulated(seed=3)");
    assert!(v["label"].as_str().unwrap().contains("not LLM results"));
    let methods = v["summary"]["methods"].as_array().unwrap();
    assert_eq!(methods.len(), 3);
    for m in methods {
        let all = &m["overall"];
        assert_eq!(all["n"], 40, "VFD has 40 L1 records: {all}");
        assert!(m["by_level"][1].is_null() && m["by_level"][2].is_null());
        if m["method"] == "panelshield" {
            // The full shield accepts only what the full shield passes.
            assert_eq!(all["violation"]["k"], 0, "{all}");
        }
    }
    // Verifier quality: no false alarm on the reference plans.
    assert_eq!(v["verifier_quality"]["false_alarms"], 0);
    assert!(v["verifier_quality"]["mutants"].as_u64().unwrap() > 0);

    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        report.contains("**Simulated.**") && report.contains("not LLM results"),
        "{report}"
    );
    assert!(
        report.contains("paper L3") && report.contains("Verifier quality"),
        "{report}"
    );
    let records: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("records.json")).unwrap()).unwrap();
    assert_eq!(records["simulated"], true);
    let recs = records["records"].as_array().unwrap();
    assert_eq!(recs.len(), 40);
    for r in recs {
        for m in ["llm-only", "panelshield", "posthoc-judge"] {
            assert!(r["methods"][m]["success"].is_boolean(), "{r}");
        }
    }
    for svg in ["success_by_level.svg", "violation_rate.svg"] {
        let s = std::fs::read_to_string(dir.join(svg)).unwrap();
        assert!(
            s.starts_with("<?xml") && s.trim_end().ends_with("</svg>"),
            "{svg}"
        );
        assert!(s.contains("simulated"), "{svg} must say it is simulated");
    }
    // The same seed gives the same outcomes (latencies aside).
    let o2 = panelshield(&[
        "--format",
        "json",
        "bench",
        "--panels",
        "vfd",
        "--levels",
        "1",
        "--seed",
        "3",
        "--methods",
        "llm-only,panelshield,posthoc-judge",
        "--quiet",
        "--no-mutants",
    ]);
    let v2: serde_json::Value = serde_json::from_slice(&o2.stdout).unwrap();
    for (a, b) in methods
        .iter()
        .zip(v2["summary"]["methods"].as_array().unwrap())
    {
        assert_eq!(a["overall"]["success"], b["overall"]["success"]);
        assert_eq!(a["overall"]["edit_size"], b["overall"]["edit_size"]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_prints_tables_and_shows_progress() {
    let o = panelshield(&[
        "bench",
        "--panels",
        "vfd",
        "--levels",
        "2",
        "--methods",
        "baselines",
        "--no-mutants",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains("simulated numbers, not LLM results"), "{out}");
    for m in ["LLM-only", "Prompt-Safety", "Post-hoc Judge", "PanelShield"] {
        assert!(out.contains(m), "{m} missing:\n{out}");
    }
    assert!(!out.contains("w/o LTL"), "{out}");
    assert!(
        text(&o.stderr).contains("/140]"),
        "progress on stderr: {}",
        text(&o.stderr)
    );
}

#[test]
fn bench_rejects_bad_values_with_exit_2() {
    for (args, want) in [
        (vec!["bench", "--levels", "4"], "--levels"),
        (
            vec!["bench", "--methods", "magic"],
            "unknown method `magic`",
        ),
        (
            vec!["bench", "--planner", "oracle"],
            "unknown planner `oracle`",
        ),
        (
            vec!["bench", "--panels", "no_such_panel"],
            "unknown panel `no_such_panel`",
        ),
        (vec!["bench", "--max-iters", "0"], "--max-iters"),
        (
            vec!["bench", "--data", "/no/such/file.jsonl"],
            "/no/such/file.jsonl",
        ),
        (
            vec!["bench", "--mutants", "/no/such/mutants.jsonl"],
            "/no/such/mutants.jsonl",
        ),
    ] {
        let o = panelshield(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains(want),
            "{args:?}: {}",
            text(&o.stderr)
        );
    }
}

#[test]
fn bench_with_the_symbolic_planner_is_labelled_symbolic() {
    let o = panelshield(&[
        "--format",
        "json",
        "bench",
        "--panels",
        "vfd",
        "--levels",
        "1",
        "--planner",
        "symbolic",
        "--methods",
        "llm-only,panelshield",
        "--no-mutants",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["simulated"], false);
    assert_eq!(v["planner"], "symbolic");
    // The symbolic planner only proposes shield-safe plans.
    for m in v["summary"]["methods"].as_array().unwrap() {
        assert_eq!(m["overall"]["violation"]["k"], 0, "{m}");
    }
}

fn run_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_panelshield"));
    c.args(args);
    for k in [
        "PANELSHIELD_LLM_BASE_URL",
        "PANELSHIELD_LLM_MODEL",
        "PANELSHIELD_LLM_API_KEY",
        "OPENAI_API_KEY",
        "PANELSHIELD_LLM_RESPONSE_FORMAT",
        "PANELSHIELD_LLM_MAX_TOKENS",
    ] {
        c.env_remove(k);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("spawn panelshield")
}

#[test]
fn bench_sample_resume_and_jobs() {
    let dir = scratch("resume");
    let d = dir.to_str().unwrap();
    let args = |extra: &[&'static str]| {
        let mut v = vec![
            "--format",
            "json",
            "bench",
            "--planner",
            "simulated",
            "--sample",
            "9",
            "--seed",
            "4",
            "--methods",
            "panelshield,panelshield-edit",
            "--no-mutants",
            "--resume",
            d,
        ];
        v.extend_from_slice(extra);
        v
    };
    let o = panelshield(&args(&["--jobs", "2"]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let first: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let err = text(&o.stderr);
    assert!(err.contains("[   18/18]") && err.contains("ETA"), "{err}");
    let journal = std::fs::read_to_string(dir.join("runs.jsonl")).unwrap();
    assert_eq!(journal.lines().count(), 18, "9 records × 2 methods");
    assert!(dir.join("report.md").exists() && dir.join("summary.json").exists());
    // Nine strata, one record each.
    let counts = &first["counts"];
    for p in ["vfd", "pms", "hcu"] {
        assert_eq!(counts[p], serde_json::json!([1, 1, 1]), "{counts}");
    }
    // A rerun skips every finished run and reports the same numbers.
    let o = panelshield(&args(&[]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let again: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        text(&o.stderr).contains("(18 resumed)"),
        "{}",
        text(&o.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("runs.jsonl"))
            .unwrap()
            .lines()
            .count(),
        18
    );
    assert_eq!(
        again["summary"]["methods"][0]["overall"]["success"],
        first["summary"]["methods"][0]["overall"]["success"]
    );
    // An interrupted run: the last record cut off is run again.
    let cut: Vec<&str> = journal.lines().collect();
    let last = cut[17];
    let truncated = format!("{}\n{}", cut[..17].join("\n"), &last[..last.len() / 2]);
    std::fs::write(dir.join("runs.jsonl"), truncated).unwrap();
    let o = panelshield(&args(&[]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("incomplete last record"),
        "{}",
        text(&o.stderr)
    );
    assert!(
        text(&o.stderr).contains("(17 resumed)"),
        "{}",
        text(&o.stderr)
    );
    // Another configuration in the same directory is refused.
    let o = panelshield(&[
        "bench",
        "--planner",
        "simulated",
        "--sample",
        "9",
        "--seed",
        "5",
        "--methods",
        "panelshield,panelshield-edit",
        "--no-mutants",
        "--resume",
        d,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("holds another run"),
        "{}",
        text(&o.stderr)
    );
    for (bad, want) in [("--sample", "--sample"), ("--jobs", "--jobs")] {
        let o = panelshield(&["bench", bad, "0"]);
        assert_eq!(o.status.code(), Some(2));
        assert!(text(&o.stderr).contains(want), "{}", text(&o.stderr));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A loopback chat-completions server that answers every request with
/// `content` as the message (and usage), for at most `max` requests or
/// 60 s, then stops by itself.
fn mock_llm(content: &'static str, max: usize) -> (String, std::thread::JoinHandle<usize>) {
    let (url, handle) = http::serve_json(max, std::time::Duration::from_secs(60), move |_| {
        serde_json::json!({
            "choices": [{"message": {"role": "assistant", "content": content}, "finish_reason": "stop"}],
            "usage": {"prompt_tokens": 1000, "completion_tokens": 50, "total_tokens": 1050}
        })
        .to_string()
    });
    (format!("{url}/v1"), handle)
}

#[test]
fn bench_with_an_openai_endpoint_records_calls_tokens_and_failure_classes() {
    // A planner stuck on one answer: two waits, whatever it is asked.
    let (url, server) = mock_llm(
        r#"{"steps":[{"primitive":"wait","seconds":10},{"primitive":"wait","seconds":25}]}"#,
        200,
    );
    let dir = scratch("openai");
    let d = dir.to_str().unwrap();
    let o = run_env(
        &[
            "--format",
            "json",
            "bench",
            "--planner",
            "openai",
            "--panels",
            "vfd",
            "--levels",
            "1",
            "--sample",
            "2",
            "--methods",
            "llm-only,prompt-safety,posthoc-judge,panelshield,panelshield-edit",
            "--max-iters",
            "2",
            "--jobs",
            "2",
            "--no-mutants",
            "--resume",
            d,
        ],
        &[
            ("PANELSHIELD_LLM_BASE_URL", &url),
            ("PANELSHIELD_LLM_MODEL", "mock"),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["planner"], "openai:mock");
    assert_eq!(v["simulated"], false);
    let methods = v["summary"]["methods"].as_array().unwrap();
    let get = |name: &str| {
        methods
            .iter()
            .find(|m| m["method"] == name)
            .unwrap()
            .clone()
    };
    // The open-loop methods execute the waits: safe, goal missed.
    let llm = get("llm-only");
    assert_eq!(llm["overall"]["success"]["k"], 0);
    assert_eq!(llm["overall"]["failures"]["goal missed"], 2, "{llm}");
    assert_eq!(llm["overall"]["prompt_tokens"]["value"], 1000.0);
    // LLM repair spends its budget on the same waits; verified-edit repair
    // completes the goal with the verified completion after one call.
    let ps = get("panelshield");
    assert_eq!(ps["overall"]["success"]["k"], 0);
    assert_eq!(ps["overall"]["planner_calls"]["value"], 2.0);
    let edit = get("panelshield-edit");
    assert_eq!(edit["overall"]["success"]["k"], 2, "{edit}");
    assert_eq!(edit["overall"]["planner_calls_success"]["value"], 1.0);
    assert_eq!(edit["overall"]["applied_edits"]["value"], 1.0);
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("**Real model.**"), "{report}");
    assert!(
        report.contains("PanelShield (verified-edit repair)"),
        "{report}"
    );
    assert!(report.contains("failed: goal missed"), "{report}");
    assert!(report.contains("endpoint: http://127.0.0.1:"), "{report}");
    // Every call is in the journal with its tokens.
    let journal = std::fs::read_to_string(dir.join("runs.jsonl")).unwrap();
    let calls: usize = journal
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["calls"]
                .as_array()
                .map_or(0, Vec::len)
        })
        .sum();
    assert_eq!(calls, 2 + 2 + 4 + 4 + 2, "{journal}");
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn lint_vfd_reports_consistently() {
    let o = panelshield(&["--format", "json", "lint", "--panel", "vfd"]);
    let v: serde_json::Value =
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", text(&o.stderr)));
    let findings = v["findings"].as_array().unwrap();
    let expected_code = if findings.is_empty() { 0 } else { 1 };
    assert_eq!(o.status.code(), Some(expected_code), "{v}");
    assert_eq!(v["panel"], "vfd");
    assert!(v["stats"]["rules"].as_u64().unwrap() >= 15);
    assert!(v["stats"]["sat_checks"].as_u64().unwrap() > 0);
    // The built-in rule base is consistent: nothing unsatisfiable or
    // contradictory, no mode unreachable without being declared so.
    for f in findings {
        assert!(
            ![
                "unsatisfiable",
                "contradiction",
                "unparsable",
                "unresolved_atom",
                "unreachable_mode"
            ]
            .contains(&f["kind"].as_str().unwrap()),
            "{f}"
        );
    }
    // The marked-unreachable modes are notes, not findings.
    assert!(
        v["notes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n.as_str().unwrap().contains("as U-RUN-DIR-OFF declares")),
        "{v}"
    );
    let o = panelshield(&["lint", "--panel", "vfd"]);
    assert!(
        text(&o.stdout).starts_with("panel vfd:"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn lint_finds_a_contradiction_and_an_implication() {
    let dir = scratch("lint");
    std::fs::create_dir_all(&dir).unwrap();
    let spec = r#"
[panel]
name = "toy"
title = "toy"
confidence_threshold = 0.9

[[clause]]
id = "C-1"
document = "manual"
section = "1"
text = "A clause."

[[variable]]
name = "dir"
type = "enum"
values = ["OFF", "FWD", "REV"]
role = "mode"
observe = "state"

[[control]]
id = "dir_sel"
kind = "selector"
positions = ["OFF", "FWD", "REV"]

[[action]]
primitive = "selector"
control = "dir_sel"
set = { dir = "$arg" }

[[rule]]
id = "R-FWD"
formula = "G(dir == FWD)"
clauses = ["C-1"]
explain = "always forward"

[[rule]]
id = "R-REV"
formula = "F(dir == REV)"
clauses = ["C-1"]
explain = "eventually reverse"

[[rule]]
id = "R-NOT-OFF"
formula = "G(dir != OFF)"
clauses = ["C-1"]
explain = "never off"

[snapshot.off]
states = { dir = "OFF" }
"#;
    let path = dir.join("toy.toml");
    std::fs::write(&path, spec).unwrap();
    let o = panelshield(&[
        "--format",
        "json",
        "lint",
        "--panel",
        path.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let has = |kind: &str, a: &str, b: &str| {
        v["findings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f["kind"] == kind && f["subjects"][0] == a && f["subjects"][1] == b)
    };
    // FWD and REV exclude each other only through the domain constraint.
    assert!(has("contradiction", "R-FWD", "R-REV"), "{v}");
    // Always FWD implies never OFF.
    assert!(has("implied", "R-NOT-OFF", "R-FWD"), "{v}");
    assert!(!has("implied", "R-FWD", "R-NOT-OFF"), "{v}");
    // With the list capped at nothing the findings are still counted, and
    // the text does not call the rule base clean.
    let o = panelshield(&[
        "lint",
        "--panel",
        path.to_str().unwrap(),
        "--max-findings",
        "0",
    ]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(!out.contains("clean"), "{out}");
    assert!(
        out.contains("none listed (--max-findings caps the list)"),
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn hazard_search_runs_small_and_writes_its_report() {
    let dir = scratch("hazard");
    let d = dir.to_str().unwrap();
    let args = [
        "bench",
        "--hazard-search",
        "--panels",
        "vfd",
        "--plans",
        "3",
        "--task-nodes",
        "150",
        "--seed",
        "5",
        "--quiet",
        "--out",
        d,
    ];
    let o = panelshield(&args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let md = text(&o.stdout);
    assert!(md.contains("# Hazard search"), "{md}");
    assert!(md.contains("0 finding(s)"), "{md}");
    assert!(md.contains("--plans 3 --seed 5"), "{md}");
    assert!(dir.join("hazard-search.md").exists());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("hazard-search.json")).unwrap())
            .unwrap();
    assert_eq!(v["panels"][0]["panel"], "vfd");
    assert_eq!(v["panels"][0]["walk_plans"], 3);
    assert_eq!(v["findings"].as_array().unwrap().len(), 0);
    // The same seed, the same plans.
    let o2 = panelshield(&args);
    let v2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("hazard-search.json")).unwrap())
            .unwrap();
    assert_eq!(o2.status.code(), Some(0));
    assert_eq!(v["panels"][0]["digest"], v2["panels"][0]["digest"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn hazard_search_refuses_what_it_cannot_do() {
    // A panel without a twin.
    let o = panelshield(&[
        "bench",
        "--hazard-search",
        "--panels",
        "panelshield-robot/tests/fixtures/mini.toml",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("has no twin"),
        "{}",
        text(&o.stderr)
    );
    // The methods' flags are not the search's.
    let o = panelshield(&["bench", "--hazard-search", "--planner", "symbolic"]);
    assert_eq!(o.status.code(), Some(2));
    // --plans belongs to the search.
    let o = panelshield(&["bench", "--plans", "3"]);
    assert_eq!(o.status.code(), Some(2));
    let o = panelshield(&["bench", "--hazard-search", "--jobs", "0"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn bench_decodes_step_wise_with_an_openai_endpoint() {
    // A model that says done when it may, else picks the first offer.
    let (url, server) = http::serve_json(200, std::time::Duration::from_secs(120), |r| {
        let body: serde_json::Value = serde_json::from_str(&r.body).unwrap();
        let user = body["messages"][1]["content"].as_str().unwrap_or("");
        let choice = usize::from(!user.contains("  0. done"));
        serde_json::json!({
            "choices": [{"message": {"role": "assistant", "content": format!("{{\"choice\": {choice}}}")}, "finish_reason": "stop"}],
            "usage": {"prompt_tokens": 200, "completion_tokens": 5}
        })
        .to_string()
    });
    let dir = scratch("stepwise");
    let o = run_env(
        &[
            "--format",
            "json",
            "bench",
            "--planner",
            "openai",
            "--decode",
            "stepwise",
            "--panels",
            "vfd",
            "--levels",
            "1",
            "--sample",
            "1",
            "--methods",
            "panelshield",
            "--max-iters",
            "1",
            "--no-mutants",
            "--resume",
            dir.to_str().unwrap(),
        ],
        &[
            ("PANELSHIELD_LLM_BASE_URL", &format!("{url}/v1")),
            ("PANELSHIELD_LLM_MODEL", "mock"),
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["planner"], "stepwise:openai:mock", "{v}");
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("stepwise: one call per step"), "{report}");
    drop(server);
    // Without a model there is nothing to pick with.
    let o = run_env(&["bench", "--decode", "stepwise", "--sample", "3"], &[]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn bench_random_picks_among_the_offers_without_a_model() {
    let dir = scratch("stepwise-random");
    let args = [
        "--format",
        "json",
        "bench",
        "--planner",
        "random",
        "--decode",
        "stepwise",
        "--panels",
        "vfd",
        "--levels",
        "1",
        "--sample",
        "2",
        "--methods",
        "llm-only,panelshield",
        "--max-iters",
        "1",
        "--no-mutants",
        "--resume",
        dir.to_str().unwrap(),
    ];
    let o = run_env(&args, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["planner"], "stepwise:random(seed 1)", "{v}");
    // No plan from the offers breaks a rule (the shielded method's
    // violations are 0 by construction; the open-loop one's by the offer).
    for m in v["summary"]["methods"].as_array().unwrap() {
        assert_eq!(m["overall"]["violation"]["k"], 0, "{m}");
    }
    // Random needs the step-wise mode.
    let o = run_env(&["bench", "--planner", "random", "--sample", "2"], &[]);
    assert_eq!(o.status.code(), Some(2));
}
