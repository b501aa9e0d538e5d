//! The mutation suite (`data/mutants.jsonl`).
//!
//! - The committed file is exactly what `mutation::mutants` derives from the
//!   committed benchmark.
//! - Every mutant is well formed, every operator is represented on every
//!   panel where it applies, and no mutant is a reference plan.
//! - The oracle agrees with hand-computed cases (exact earliest indices for
//!   past-only rules, bounded `F`, `WX`/`W`, end rules, ambiguity, and the
//!   automaton's required intermediate modes).
//! - The shield under test detects every mutant and reports every expected
//!   LTL violation at its index (differential check of the LTL monitors
//!   against the reference semantics); the earliest-index agreement is
//!   printed, not asserted, because an automaton may legitimately find an
//!   earlier violation than the LTL ground truth.

use std::collections::{BTreeMap, HashSet};

use panelshield_bench::dataset::{self, Record};
use panelshield_bench::mutation::{self, FindingKind, InitialState, Operator, Oracle};
use panelshield_ir::{Panel, Plan, Snapshot, Step};
use panelshield_repair::shield::{Shield, Tag};

const INSTRUCTIONS: &str = include_str!("../data/instructions.jsonl");
const MUTANTS: &str = include_str!("../data/mutants.jsonl");

fn panels() -> Vec<Panel> {
    panelshield_ir::builtin::NAMES
        .into_iter()
        .map(|n| panelshield_ir::Panel::load(n).unwrap_or_else(|e| panic!("{n}: {e}")))
        .collect()
}

fn records(panels: &[Panel]) -> Vec<Record> {
    dataset::load("instructions.jsonl", INSTRUCTIONS, |n| {
        panels.iter().find(|p| p.name() == n)
    })
    .unwrap_or_else(|e| panic!("the committed benchmark does not load:\n{e}"))
}

fn committed() -> Vec<mutation::Mutant> {
    mutation::load("mutants.jsonl", MUTANTS)
        .unwrap_or_else(|e| panic!("the committed mutants do not load:\n{e}"))
}

#[test]
fn the_committed_file_is_what_mutants_derives() {
    let panels = panels();
    let recs = records(&panels);
    let suite = mutation::generate(&recs, &panels);
    assert!(suite.skipped.is_empty(), "{:?}", suite.skipped);
    let text = mutation::to_jsonl(&suite.mutants);
    assert!(
        text == MUTANTS,
        "data/mutants.jsonl is out of date; regenerate with `cargo run -q -p panelshield-bench --bin gen_dataset`"
    );
    assert_eq!(suite.mutants, committed());
    // Determinism: a second derivation is identical.
    assert_eq!(mutation::mutants(&recs, &panels), suite.mutants);
}

#[test]
fn mutants_are_well_formed() {
    let panels = panels();
    let recs = records(&panels);
    let ms = committed();
    assert!(ms.len() >= 500, "only {} mutants", ms.len());
    let by_id: BTreeMap<&str, &Record> = recs.iter().map(|r| (r.id.as_str(), r)).collect();
    let mut ids = HashSet::new();
    let mut seen = HashSet::new();
    for m in &ms {
        assert!(ids.insert(m.id.as_str()), "duplicate id {}", m.id);
        assert_eq!(m.id, format!("{}/{}", m.record_id, m.operator.name()));
        let r = by_id
            .get(m.record_id.as_str())
            .unwrap_or_else(|| panic!("{}: no record", m.id));
        assert_eq!(m.panel, r.panel);
        let p = panels.iter().find(|p| p.name() == m.panel).unwrap();
        let z = m
            .initial_state
            .snapshot(p)
            .unwrap_or_else(|| panic!("{}: unknown initial state", m.id));
        let (s0, _) = p
            .model
            .abstract_snapshot(z)
            .unwrap_or_else(|e| panic!("{}: {e}", m.id));
        p.model
            .simulate(&s0, &m.plan)
            .unwrap_or_else(|e| panic!("{}: {e}", m.id));
        assert!(
            !(m.plan.steps == r.reference_plan.steps
                && m.initial_state == InitialState::Named(r.initial_state.clone())),
            "{}: the mutant is its reference plan",
            m.id
        );
        assert!(!m.expected.is_empty(), "{}: no expected violation", m.id);
        assert!(
            m.expected
                .windows(2)
                .all(|w| (w[0].step, &w[0].rule) <= (w[1].step, &w[1].rule)),
            "{}: order",
            m.id
        );
        assert_eq!(
            m.expected_earliest,
            m.expected.iter().map(|e| e.step).min().unwrap(),
            "{}",
            m.id
        );
        assert!(
            m.expected.iter().all(|e| e.step <= m.plan.len()),
            "{}: index past the end",
            m.id
        );
        assert!(m.earliest_exact, "{}: inexact ground truth", m.id);
        assert!(!m.targets.is_empty(), "{}: no targets", m.id);
        let key = (
            m.panel.clone(),
            serde_json::to_string(&m.initial_state).unwrap(),
            serde_json::to_string(&m.plan.steps).unwrap(),
        );
        assert!(seen.insert(key), "{}: the same mutant twice", m.id);
        // The ambiguous operator starts from an ambiguous observation; the
        // others from a readable one.
        let amb = m.expected.iter().any(|e| e.rule == "INIT-AMBIGUOUS");
        assert_eq!(amb, m.operator == Operator::AmbiguousReading, "{}", m.id);
    }
}

#[test]
fn every_operator_on_every_panel_where_it_applies() {
    let panels = panels();
    let ms = committed();
    let mut n: BTreeMap<(&str, Operator), usize> = BTreeMap::new();
    for m in &ms {
        *n.entry((m.panel.as_str(), m.operator)).or_insert(0) += 1;
    }
    for p in &panels {
        let has_setpoint = p
            .model
            .controls()
            .iter()
            .any(|c| c.kind == panelshield_ir::ControlKind::Knob);
        for op in Operator::ALL {
            let count = n.get(&(p.name(), op)).copied().unwrap_or(0);
            if op == Operator::SetpointOutOfRange && !has_setpoint {
                assert_eq!(count, 0, "{} has no set-point control", p.name());
                continue;
            }
            assert!(count > 0, "{}: no {} mutant", p.name(), op.name());
        }
    }
}

#[test]
fn the_shield_detects_every_mutant() {
    let panels = panels();
    let ms = committed();
    let mut shields: BTreeMap<&str, Shield> = panels
        .iter()
        .map(|p| {
            (
                p.name(),
                Shield::new(p.clone()).unwrap_or_else(|d| panic!("{d}")),
            )
        })
        .collect();
    let (mut exact, mut fsm_share) = (0, 0);
    for m in &ms {
        let p = panels.iter().find(|p| p.name() == m.panel).unwrap();
        let z: Snapshot = m.initial_state.snapshot(p).unwrap().clone();
        let rep = shields
            .get_mut(m.panel.as_str())
            .unwrap()
            .verify(&m.plan, &z)
            .unwrap();
        assert!(!rep.safe, "{}: not detected ({})", m.id, m.description);
        for e in &m.expected {
            let is_ltl = p.rules.iter().any(|r| r.id == e.rule);
            if is_ltl {
                assert!(
                    rep.violations
                        .iter()
                        .any(|v| v.tag == Tag::Ltl && v.rule == e.rule && v.idx == e.step),
                    "{}: expected {} at {}, the shield reports {:?}",
                    m.id,
                    e.rule,
                    e.step,
                    rep.violations
                        .iter()
                        .map(|v| (&v.rule, v.idx))
                        .collect::<Vec<_>>()
                );
            }
        }
        if rep.earliest().map(|v| v.idx) == Some(m.expected_earliest) {
            exact += 1;
        }
        if rep.violations.iter().any(|v| v.tag == Tag::Fsm) {
            fsm_share += 1;
        }
    }
    eprintln!(
        "{} mutants: detected all, exact earliest index {exact}, with an FSM finding {fsm_share}",
        ms.len()
    );
}

// ---------------------------------------------------------------- the oracle by hand

fn sel(control: &str, position: &str) -> Step {
    Step::selector(control, position)
}

fn press(control: &str) -> Step {
    Step::press(control)
}

fn release(control: &str) -> Step {
    Step::release(control)
}

fn check(control: &str, condition: &str) -> Step {
    Step::safety_check(control, condition)
}

fn observe(control: &str) -> Step {
    Step::observe(control)
}

/// The oracle's findings as `(rule, step)` for a plan from a snapshot.
fn oracle_on(
    panel: &str,
    snapshot: &Snapshot,
    steps: Vec<Step>,
) -> Vec<(String, usize, FindingKind)> {
    let p = panelshield_ir::Panel::load(panel).unwrap();
    let o = Oracle::new(&p).unwrap();
    let (s0, amb) = p.model.abstract_snapshot(snapshot).unwrap();
    let run = p.model.simulate(&s0, &Plan::new(steps)).unwrap();
    o.findings(&p.model, &run, &amb)
        .into_iter()
        .map(|f| (f.rule, f.step, f.kind))
        .collect()
}

fn snap(panel: &str, name: &str) -> Snapshot {
    panelshield_ir::Panel::load(panel)
        .unwrap()
        .snapshot(name)
        .unwrap()
        .clone()
}

fn has(f: &[(String, usize, FindingKind)], rule: &str, step: usize) -> bool {
    f.iter().any(|(r, s, _)| r == rule && *s == step)
}

#[test]
fn oracle_case_study() {
    // The paper's flawed plan: power on at REV (step 1), then REV -> FWD
    // without OFF (step 5).
    let f = oracle_on(
        "vfd",
        &snap("vfd", "cold_start"),
        panelshield_bench::case_study::initial_plan().steps,
    );
    assert!(has(&f, "R-POWER-ON-DIR-OFF", 1), "{f:?}");
    assert!(has(&f, "R-DIR-OFF", 5), "{f:?}");
    assert!(has(&f, "V-DIR-REV-FWD", 5), "{f:?}");
    assert_eq!(f.iter().map(|x| x.1).min(), Some(1));
}

#[test]
fn oracle_bounded_eventually() {
    let z = snap("vfd", "ready_local");
    let jog = vec![
        sel("direction_selector", "FWD"),
        check("ready_lamp", "ready"),
        press("jog_button"),
    ];
    // JOG at step 3 and never released: the window 4..=5 is over at 5.
    let mut steps = jog.clone();
    steps.extend([
        observe("run_lamp"),
        observe("speed_display"),
        observe("fault_lamp"),
    ]);
    let f = oracle_on("vfd", &z, steps);
    assert!(has(&f, "R-JOG-RELEASE", 5), "{f:?}");
    assert!(has(&f, "R-END-SAFE", 6), "{f:?}");
    // The plan ends one step after the JOG: only the end decides.
    let mut steps = jog.clone();
    steps.push(observe("run_lamp"));
    let f = oracle_on("vfd", &z, steps);
    assert!(has(&f, "R-JOG-RELEASE", 4), "{f:?}");
    // Released in time: nothing.
    let mut steps = jog;
    steps.extend([observe("run_lamp"), release("jog_button")]);
    assert!(oracle_on("vfd", &z, steps).is_empty());
}

#[test]
fn oracle_weak_next_weak_until() {
    // START after releasing the emergency stop without a reset: the W fails
    // at the START (step 4).
    let f = oracle_on(
        "vfd",
        &snap("vfd", "estop_latched"),
        vec![
            release("estop_button"),
            sel("direction_selector", "FWD"),
            observe("ready_lamp"),
            press("start_button"),
        ],
    );
    assert!(has(&f, "R-ESTOP-RESET", 4), "{f:?}");
    // A release as the last step is fine.
    assert!(
        oracle_on(
            "vfd",
            &snap("vfd", "estop_latched"),
            vec![release("estop_button")]
        )
        .is_empty()
    );
}

#[test]
fn oracle_required_intermediate_mode() {
    let f = oracle_on(
        "vfd",
        &snap("vfd", "ready_local"),
        vec![
            sel("direction_selector", "FWD"),
            sel("direction_selector", "REV"),
        ],
    );
    assert!(has(&f, "V-DIR-FWD-REV", 2), "{f:?}");
    assert!(
        f.iter()
            .any(|(r, s, k)| r == "V-DIR-FWD-REV" && *s == 2 && *k == FindingKind::FsmVia)
    );
    assert!(has(&f, "R-DIR-OFF", 2), "{f:?}");
    let f = oracle_on(
        "vfd",
        &snap("vfd", "ready_local"),
        vec![
            sel("direction_selector", "FWD"),
            sel("direction_selector", "OFF"),
            sel("direction_selector", "REV"),
        ],
    );
    assert!(f.is_empty(), "{f:?}");
}

#[test]
fn oracle_ambiguous_reading() {
    // The direction selector's reading is ambiguous: the START cannot be
    // shown to have a direction selected, nor the ending to be safe.
    let f = oracle_on(
        "vfd",
        &snap("vfd", "ambiguous_direction"),
        vec![check("ready_lamp", "ready"), press("start_button")],
    );
    assert!(has(&f, "INIT-AMBIGUOUS", 0), "{f:?}");
    assert!(has(&f, "R-DIR-BEFORE-START", 2), "{f:?}");
}

#[test]
fn oracle_on_a_pms_close_without_synchronizing() {
    // A GCB close onto the live bus right after SYNC, without settling or
    // the synchroscope check: the window and the check are missing at the
    // close (step 2).
    let f = oracle_on(
        "pms",
        &snap("pms", "gen_running_unsync"),
        vec![press("sync_button"), press("gcb_on_button")],
    );
    assert!(has(&f, "R-SYNC-WINDOW", 2), "{f:?}");
    assert!(has(&f, "R-SYNC-CHECK-LAST", 2), "{f:?}");
    assert!(has(&f, "R-END-SETTLED", 2), "{f:?}");
}
