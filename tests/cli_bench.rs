//! `bench` and `lint`: small runs end to end, reports on disk, exit codes.

use std::path::PathBuf;
use std::process::{Command, Output};

fn panelshield(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_panelshield"))
        .args(args)
        .output()
        .expect("spawn panelshield")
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
    let _ = std::fs::remove_dir_all(&dir);
}
