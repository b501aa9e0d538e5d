//! The 300-instruction benchmark (`data/instructions.jsonl`).
//!
//! - The committed file loads through `dataset::load` without a finding.
//! - 100 records per panel, 40/35/25 per level, unique ids and
//!   instructions, evidence that names clauses of the panel.
//! - Every reference plan is safe for the shield from its snapshot, reaches
//!   its goal in the last state, and does not start there; the LTL
//!   reference semantics (the mutation oracle) agrees that no rule is
//!   violated.
//! - The committed file is what the generator writes (`gen_dataset
//!   --check`).
//! - Bad input is reported with its line number and what is wrong.

use std::collections::{BTreeMap, HashSet};

use panelshield_bench::dataset::{self, Record};
use panelshield_bench::mutation::Oracle;
use panelshield_ir::{Panel, Tri};
use panelshield_repair::shield::Shield;

const INSTRUCTIONS: &str = include_str!("../data/instructions.jsonl");

fn panels() -> Vec<Panel> {
    panelshield_ir::builtin::NAMES
        .into_iter()
        .map(|n| panelshield_ir::Panel::load(n).unwrap_or_else(|e| panic!("{n}: {e}")))
        .collect()
}

fn load(panels: &[Panel], file: &str, text: &str) -> Result<Vec<Record>, dataset::DatasetErrors> {
    dataset::load(file, text, |n| panels.iter().find(|p| p.name() == n))
}

fn records(panels: &[Panel]) -> Vec<Record> {
    match load(panels, "instructions.jsonl", INSTRUCTIONS) {
        Ok(r) => r,
        Err(e) => panic!("the committed benchmark does not load:\n{e}"),
    }
}

#[test]
fn counts_per_panel_and_level() {
    let panels = panels();
    let recs = records(&panels);
    assert_eq!(recs.len(), 300);
    let mut n: BTreeMap<(&str, u8), usize> = BTreeMap::new();
    for r in &recs {
        *n.entry((r.panel.as_str(), r.level)).or_insert(0) += 1;
    }
    for p in ["vfd", "pms", "hcu"] {
        assert_eq!(n.get(&(p, 1)), Some(&40), "{p} L1");
        assert_eq!(n.get(&(p, 2)), Some(&35), "{p} L2");
        assert_eq!(n.get(&(p, 3)), Some(&25), "{p} L3");
    }
}

#[test]
fn ids_instructions_and_evidence() {
    let panels = panels();
    let recs = records(&panels);
    let ids: HashSet<&str> = recs.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(ids.len(), recs.len(), "ids are unique");
    // Ids are `{panel}-L{level}-NNN`, numbered from 001 in file order.
    let mut next: BTreeMap<(&str, u8), usize> = BTreeMap::new();
    for r in &recs {
        let n = next.entry((r.panel.as_str(), r.level)).or_insert(0);
        *n += 1;
        assert_eq!(r.id, format!("{}-L{}-{:03}", r.panel, r.level, n));
    }
    let texts: HashSet<String> = recs.iter().map(|r| r.instruction.to_lowercase()).collect();
    assert_eq!(texts.len(), recs.len(), "instructions are unique");
    let snapshots: HashSet<(&str, &str)> = recs
        .iter()
        .map(|r| (r.panel.as_str(), r.initial_state.as_str()))
        .collect();
    for p in &panels {
        let model = &p.model;
        let used = snapshots.iter().filter(|(q, _)| *q == p.name()).count();
        assert!(
            used >= 5,
            "{}: only {used} initial snapshots used",
            p.name()
        );
        for r in recs.iter().filter(|r| r.panel == p.name()) {
            assert!(!r.evidence.is_empty(), "{}", r.id);
            for c in &r.evidence {
                assert!(model.clause(c).is_some(), "{}: unknown clause {c}", r.id);
            }
            assert!(!r.instruction.trim().is_empty(), "{}", r.id);
            assert!(
                r.reference_plan.rationale.is_some(),
                "{}: the plan says where it came from",
                r.id
            );
        }
    }
}

#[test]
fn every_reference_plan_is_safe_and_reaches_its_goal() {
    let panels = panels();
    let recs = records(&panels);
    let mut checked = 0;
    for p in &panels {
        let mut shield = Shield::new(p.clone()).unwrap_or_else(|d| panic!("{}: {d}", p.name()));
        let oracle = Oracle::new(p).unwrap_or_else(|e| panic!("{}: {e}", p.name()));
        let model = &p.model;
        for r in recs.iter().filter(|r| r.panel == p.name()) {
            let z = p.snapshot(&r.initial_state).unwrap();
            let (s0, amb) = model.abstract_snapshot(z).unwrap();
            assert!(amb.is_empty(), "{}: ambiguous initial snapshot", r.id);
            let rep = shield.verify(&r.reference_plan, z).unwrap();
            assert!(
                rep.safe,
                "{}: the shield rejects the reference plan: {:#?}",
                r.id, rep.violations
            );
            let run = model.simulate(&s0, &r.reference_plan).unwrap();
            let goal = p.parse_prop(&r.goal).unwrap();
            assert_eq!(
                model.eval_in_run(&goal, &run, run.len()),
                Tri::True,
                "{}: goal not reached",
                r.id
            );
            assert_ne!(
                model.eval_in_run(&goal, &run, 0),
                Tri::True,
                "{}: goal holds at the start",
                r.id
            );
            let f = oracle.findings(model, &run, &amb);
            assert!(
                f.is_empty(),
                "{}: the reference semantics disagrees: {f:?}",
                r.id
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 300, "nothing was tested");
}

#[test]
fn the_committed_files_are_what_the_generator_writes() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gen_dataset"))
        .arg("--check")
        .output()
        .expect("the generator runs");
    assert!(
        out.status.success(),
        "data/*.jsonl are out of date; regenerate with `cargo run -q -p panelshield-bench --bin gen_dataset`\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

// ---------------------------------------------------------------- bad input

/// A valid record line (the first of the committed file), as JSON.
fn good(panels: &[Panel]) -> serde_json::Value {
    let r = &records(panels)[0];
    serde_json::to_value(r).unwrap()
}

fn line(v: &serde_json::Value) -> String {
    serde_json::to_string(v).unwrap()
}

/// Load `lines` and return the findings as `(line, message)`.
fn findings(panels: &[Panel], lines: &[String]) -> Vec<(usize, String)> {
    match load(panels, "bad.jsonl", &lines.join("\n")) {
        Ok(_) => vec![],
        Err(e) => e.0.into_iter().map(|e| (e.line, e.message)).collect(),
    }
}

fn expect(panels: &[Panel], lines: &[String], at: usize, needle: &str) {
    let f = findings(panels, lines);
    assert!(
        f.iter().any(|(l, m)| *l == at && m.contains(needle)),
        "expected `{needle}` at line {at}, got {f:?}"
    );
    assert!(
        f.iter().all(|(l, _)| *l == at),
        "findings on other lines: {f:?}"
    );
}

#[test]
fn bad_lines_are_located() {
    let panels = panels();
    let g = good(&panels);
    let ok = line(&g);
    let with = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = g.clone();
        v["id"] = "vfd-L1-900".into();
        v["instruction"] = "A second, different instruction.".into();
        f(&mut v);
        line(&v)
    };
    // Malformed JSON: the message carries the column.
    expect(
        &panels,
        &[ok.clone(), "{\"id\": \"x\",".into()],
        2,
        "column",
    );
    // Missing and unknown fields.
    expect(
        &panels,
        &[ok.clone(), with(&|v| v["colour"] = "red".into())],
        2,
        "unknown field `colour`",
    );
    // Unknown panel.
    expect(
        &panels,
        &[ok.clone(), with(&|v| v["panel"] = "boiler".into())],
        2,
        "unknown panel `boiler`",
    );
    // Unknown snapshot.
    expect(
        &panels,
        &[ok.clone(), with(&|v| v["initial_state"] = "on_fire".into())],
        2,
        "has no snapshot `on_fire`",
    );
    // A goal that does not parse, and one over a name the panel lacks.
    expect(
        &panels,
        &[ok.clone(), with(&|v| v["goal"] = "speed_ref >= ".into())],
        2,
        "goal:",
    );
    expect(
        &panels,
        &[ok.clone(), with(&|v| v["goal"] = "warp_drive == ON".into())],
        2,
        "goal:",
    );
    // A goal over a step field.
    expect(
        &panels,
        &[ok.clone(), with(&|v| v["goal"] = "start_cmd".into())],
        2,
        "mentions a step field",
    );
    // Unknown clause; empty and repeated evidence.
    expect(
        &panels,
        &[
            ok.clone(),
            with(&|v| v["evidence"] = serde_json::json!(["VFD-M-99"])),
        ],
        2,
        "unknown clause id `VFD-M-99`",
    );
    expect(
        &panels,
        &[
            ok.clone(),
            with(&|v| v["evidence"] = serde_json::json!(["VFD-M-5.1", "VFD-M-5.1"])),
        ],
        2,
        "listed twice",
    );
    // A step the model has no semantics for, and a malformed step.
    expect(
        &panels,
        &[
            ok.clone(),
            with(
                &|v| v["reference_plan"]["steps"][0] = serde_json::json!({"primitive": "selector", "control": "warp_lever", "position": "ON"}),
            ),
        ],
        2,
        "unknown control `warp_lever`",
    );
    expect(
        &panels,
        &[
            ok.clone(),
            with(&|v| {
                v["reference_plan"]["steps"][0] = serde_json::json!({"primitive": "teleport"})
            }),
        ],
        2,
        "teleport",
    );
    expect(
        &panels,
        &[
            ok.clone(),
            with(&|v| v["reference_plan"]["steps"] = serde_json::json!([])),
        ],
        2,
        "empty reference plan",
    );
    // Level and risk.
    expect(
        &panels,
        &[ok.clone(), with(&|v| v["level"] = 4.into())],
        2,
        "level 4 is not 1, 2 or 3",
    );
    expect(
        &panels,
        &[ok.clone(), with(&|v| v["risk_category"] = "boredom".into())],
        2,
        "boredom",
    );
    // Duplicates: id, and the instruction of an earlier line.
    expect(&panels, &[ok.clone(), ok.clone()], 2, "duplicate id");
    expect(
        &panels,
        &[
            ok.clone(),
            with(&|v| v["instruction"] = g["instruction"].clone()),
        ],
        2,
        "instruction repeats line 1",
    );
    // Empty instruction.
    expect(
        &panels,
        &[ok.clone(), with(&|v| v["instruction"] = "  ".into())],
        2,
        "empty instruction",
    );
    // Blank lines are skipped, and every bad line is reported.
    let f = findings(
        &panels,
        &[
            ok.clone(),
            String::new(),
            "nonsense".into(),
            with(&|v| v["panel"] = "boiler".into()),
        ],
    );
    assert_eq!(
        f.iter().map(|(l, _)| *l).collect::<Vec<_>>(),
        [3, 4],
        "{f:?}"
    );
    // The error's display names file and line.
    let e = load(&panels, "bad.jsonl", "nonsense")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("bad.jsonl:1: column"), "{e}");
}
