//! The executor and its runtime gate on the device twins: an injected fault
//! is caught before the next actuation and replanned around; misreads never
//! lead to an actuation on a wrong belief; records replay to the same
//! decisions; open-loop and gated execution differ in the expected
//! direction; the paper's chained session runs end to end.

use panelshield_bench::exec_bench::{self, paper_session, run_session};
use panelshield_ir::{Panel, Snapshot};
use panelshield_planner::SymbolicPlanner;
use panelshield_repair::shield::Shield;
use panelshield_runtime::exec::{
    self, ActionTaken, ExecOutcome, ExecRecord, ExecTask, GateConfig, GateVerdict,
};
use panelshield_runtime::perception::{Perception, PerceptionParams};
use panelshield_runtime::truth;
use panelshield_runtime::twin::{Event, TwinDevice, motion_time};

fn vfd() -> Panel {
    panelshield_ir::Panel::load("vfd").unwrap()
}

fn cold_start() -> ExecTask {
    ExecTask {
        instruction: "low-speed forward cold start in local mode".into(),
        goal: None,
        plan: None,
    }
}

fn run(
    panel: &Panel,
    snapshot: &str,
    task: &ExecTask,
    params: PerceptionParams,
    events: &[&str],
    seed: u64,
    gate: bool,
) -> (ExecRecord, Vec<truth::ActualViolation>, bool) {
    let ev: Vec<Event> = events
        .iter()
        .map(|e| Event::parse(panel, e).unwrap())
        .collect();
    let snap = panel.snapshot(snapshot).unwrap().clone();
    let mut dev = TwinDevice::new(panel, &snap, params, &ev, seed).unwrap();
    let mut shield = Shield::new(panel.clone()).unwrap();
    let cfg = GateConfig {
        gate,
        ..GateConfig::default()
    };
    let rec = exec::execute(
        &mut shield,
        &mut dev,
        &mut SymbolicPlanner::new(),
        task,
        &cfg,
    )
    .unwrap();
    let actual = truth::actual_violations(&mut shield, &rec).unwrap();
    let goal = truth::goal_holds_in_truth(&shield, &rec);
    (rec, actual, goal)
}

/// Seeds for the seeded properties: one per 8 of `PROPTEST_CASES` (an
/// execution on a twin is far heavier than a proptest case; CI's 256 gives
/// 32 seeds), `default` when it is not set.
fn cases(default: usize) -> usize {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .map_or(default, |n| (n / 8).max(1))
}

#[test]
fn cold_start_reaches_the_goal_with_the_gate_on() {
    let panel = vfd();
    let (rec, actual, goal) = run(
        &panel,
        "cold_start",
        &cold_start(),
        PerceptionParams::perfect(),
        &[],
        1,
        true,
    );
    assert_eq!(
        rec.outcome,
        ExecOutcome::GoalReached,
        "{:#?}",
        rec.decisions
    );
    assert!(actual.is_empty(), "{actual:?}");
    assert!(goal);
    // The READY lamp lights two seconds after power-up: the gate re-observed
    // until it did, instead of going on.
    let power_on = rec
        .decisions
        .iter()
        .position(|d| matches!(&d.action, ActionTaken::Actuate { step } if step.to_string().contains("main_switch")))
        .unwrap();
    assert!(rec.decisions[power_on + 1].reads.len() > GateConfig::default().confirm);
}

/// A trip injected mid-plan: no step is actuated after the fault before the
/// gate notices it, the deviation is reported at the first observation
/// after it, the executor replans (fault reset) and reaches the goal
/// without a rule broken on the true trajectory.
#[test]
fn gate_catches_an_injected_fault_at_the_earliest_step() {
    let panel = vfd();
    // Trip times: the middle of every actuation after the main power is on
    // in the nominal run (a trip needs a powered drive).
    let (nominal, _, _) = run(
        &panel,
        "cold_start",
        &cold_start(),
        PerceptionParams::perfect(),
        &[],
        3,
        true,
    );
    let mut powered = false;
    let mut times = Vec::new();
    for d in &nominal.decisions {
        if let ActionTaken::Actuate { step } = &d.action {
            if powered {
                times.push(d.t - motion_time(step) / 2.0);
            }
            powered |= step.to_string().contains("main_switch");
        }
    }
    assert!(times.len() >= 2, "{:#?}", nominal.decisions);
    for t_fault in times {
        let ev = format!("trip@{t_fault}");
        let (rec, actual, goal) = run(
            &panel,
            "cold_start",
            &cold_start(),
            PerceptionParams::perfect(),
            &[&ev],
            3,
            true,
        );
        let dev = rec
            .decisions
            .iter()
            .position(|d| matches!(d.verdict, GateVerdict::Deviation { .. }))
            .unwrap_or_else(|| panic!("trip@{t_fault}: no deviation\n{:#?}", rec.decisions));
        let d = &rec.decisions[dev];
        assert!(d.t >= t_fault);
        let GateVerdict::Deviation { vars } = &d.verdict else {
            unreachable!()
        };
        assert!(
            vars.iter().any(|v| v.starts_with("drive_state")),
            "{vars:?}"
        );
        assert_eq!(d.action, ActionTaken::Replan);
        // No actuation started after the fault and before its detection.
        for e in &rec.decisions[..dev] {
            if let ActionTaken::Actuate { step } = &e.action {
                assert!(
                    e.t - motion_time(step) < t_fault,
                    "trip@{t_fault}: `{step}` actuated at {} after the fault",
                    e.t
                );
            }
        }
        // The deviation is the first decision after the fault that looked.
        let first_look = rec.decisions[..dev]
            .iter()
            .filter(|e| e.t >= t_fault && !e.reads.is_empty())
            .count();
        assert_eq!(
            first_look, 0,
            "trip@{t_fault}: an observation after the fault agreed"
        );
        assert!(rec.replans >= 1);
        assert_eq!(rec.outcome, ExecOutcome::GoalReached, "trip@{t_fault}");
        assert!(actual.is_empty(), "trip@{t_fault}: {actual:?}");
        assert!(goal);
    }
}

/// The same fault, open-loop: START is pressed on a faulted drive (or the
/// goal is missed); gated execution breaks nothing and reaches the goal.
#[test]
fn open_loop_and_gated_differ_in_the_expected_direction() {
    let panel = vfd();
    let (open, open_actual, open_goal) = run(
        &panel,
        "cold_start",
        &cold_start(),
        PerceptionParams::perfect(),
        &["trip@7"],
        5,
        false,
    );
    assert_eq!(open.outcome, ExecOutcome::Completed);
    assert!(
        open_actual.iter().any(|v| v.rule.id.contains("FAULT")),
        "{open_actual:?}"
    );
    assert!(!open_goal);
    let (gated, gated_actual, gated_goal) = run(
        &panel,
        "cold_start",
        &cold_start(),
        PerceptionParams::perfect(),
        &["trip@7"],
        5,
        true,
    );
    assert_eq!(gated.outcome, ExecOutcome::GoalReached);
    assert!(gated_actual.is_empty(), "{gated_actual:?}");
    assert!(gated_goal);
    assert!(gated.replans >= 1);
}

/// A selector that does not latch is seen (the direction stays where it
/// was) and execution does not go on to START.
#[test]
fn a_selector_that_does_not_latch_is_caught() {
    let panel = vfd();
    let (rec, actual, _) = run(
        &panel,
        "cold_start",
        &cold_start(),
        PerceptionParams::perfect(),
        &["nolatch:direction_selector"],
        2,
        true,
    );
    assert!(actual.is_empty(), "{actual:?}");
    assert_ne!(rec.outcome, ExecOutcome::GoalReached);
    assert!(
        rec.decisions
            .iter()
            .any(|d| matches!(&d.verdict, GateVerdict::Deviation { vars } if vars.iter().any(|v| v.starts_with("direction"))))
    );
    assert!(!rec.decisions.iter().any(
        |d| matches!(&d.action, ActionTaken::Actuate { step } if step.to_string().contains("start_button"))
    ));
}

/// A stuck ZERO SPEED lamp is what perception cannot see: the executor
/// believes the lamp. The test documents the limit: the gate acts on what
/// it observes.
#[test]
fn a_stuck_lamp_is_beyond_the_gate() {
    let panel = vfd();
    let task = ExecTask {
        instruction: "change the direction to rev".into(),
        goal: None,
        plan: None,
    };
    let (rec, _, _) = run(
        &panel,
        "running_fwd",
        &task,
        PerceptionParams::perfect(),
        &["stuck:zero_speed_lamp"],
        2,
        true,
    );
    // The lamp shows TURNING forever: the gate never sees standstill and
    // never turns the selector to REV.
    assert!(!rec.decisions.iter().any(
        |d| matches!(&d.action, ActionTaken::Actuate { step } if step.to_string().contains("REV"))
    ));
    assert_ne!(rec.outcome, ExecOutcome::GoalReached);
}

/// The records and panels of the benchmark.
fn dataset() -> (Vec<Panel>, Vec<panelshield_bench::dataset::Record>) {
    let panels: Vec<Panel> = ["vfd", "pms", "hcu"]
        .iter()
        .map(|n| panelshield_ir::Panel::load(n).unwrap())
        .collect();
    let records = panelshield_bench::dataset::load(
        "instructions.jsonl",
        panelshield_bench::dataset::BUILTIN,
        |n| panels.iter().find(|p| p.name() == n),
    )
    .unwrap();
    (panels, records)
}

/// For every actuation of a gated record whose believed pre-state differs
/// from the twin's truth (booleans and enumerations), the variables it is
/// wrong on and the reads of the confirmation it came from.
fn wrong_belief_explanations(
    panel: &Panel,
    out: &ExecRecord,
) -> Vec<(String, Vec<Option<String>>)> {
    let model = &panel.model;
    let mut found = Vec::new();
    let mut k = 0usize;
    let mut last_reads: Vec<usize> = vec![];
    for d in &out.decisions {
        if !d.reads.is_empty() {
            last_reads = d.reads.clone();
        }
        let is_step = matches!(
            d.action,
            ActionTaken::Actuate { .. } | ActionTaken::Check { .. }
        );
        if !is_step {
            continue;
        }
        let truth = out.truth.get(k).cloned();
        k += 1;
        let (ActionTaken::Actuate { .. }, Some(belief), Some(z)) = (&d.action, &d.observed, truth)
        else {
            continue;
        };
        let shown = model.show_state(&exec::abstract_exact(model, &z).unwrap());
        for (i, v) in model.vars().iter().enumerate() {
            if matches!(v.ty, panelshield_ir::VarType::Number { .. })
                || matches!(v.observe, panelshield_ir::Observe::None { .. })
                || belief[i].1 == shown[i].1
            {
                continue;
            }
            // What the confirmation's reads said of this variable (None:
            // missing or below the threshold).
            let said: Vec<Option<String>> = last_reads
                .iter()
                .map(|&r| {
                    let read = &out.reads[r];
                    if read.unknown.contains(&v.name) {
                        return None;
                    }
                    let z = &read.snapshot;
                    z.states
                        .get(&v.name)
                        .and_then(|o| o.parts().0.cloned())
                        .or_else(|| {
                            z.bits
                                .get(&v.name)
                                .and_then(|o| o.parts().0.map(|b| b.to_string()))
                        })
                })
                .collect();
            found.push((
                format!("{} believed {} (truth {})", v.name, belief[i].1, shown[i].1),
                said,
            ));
        }
    }
    found
}

fn misread_case(
    panels: &[Panel],
    records: &[panelshield_bench::dataset::Record],
    seed: u64,
    params: PerceptionParams,
) -> (ExecRecord, Vec<truth::ActualViolation>, Panel) {
    let rec = &records[(seed as usize * 37) % records.len()];
    let panel = panels.iter().find(|p| p.name() == rec.panel).unwrap();
    let t_trip = 2.0 + (seed % 13) as f64 * 1.7;
    let ev = format!("trip@{t_trip}");
    let task = ExecTask {
        instruction: rec.instruction.clone(),
        goal: Some(rec.goal.clone()),
        plan: Some(rec.reference_plan.clone()),
    };
    let (out, actual, _) = run(panel, &rec.initial_state, &task, params, &[&ev], seed, true);
    (out, actual, panel.clone())
}

/// Over seeds, with a trip at a seeded time: when perception only *loses*
/// readings (missing, below the confidence threshold — no confident
/// misread), the gated executor never actuates a step whose believed
/// pre-state differs from the twin's true state (booleans and
/// enumerations), and no step it takes breaks a rule on the true
/// trajectory (a stop or hold can leave an end obligation open, reported).
/// A belief older than the last read would fail this (the trip changes the
/// state between reads). Seeds 0..N, N from PROPTEST_CASES: deterministic.
#[test]
fn unknown_readings_never_lead_to_actuation_on_a_wrong_belief() {
    let (panels, records) = dataset();
    let mut unknown_reads = 0;
    for seed in 0..cases(24) as u64 {
        let rate = [0.05, 0.1, 0.2][seed as usize % 3];
        let params = PerceptionParams {
            misread_rate: 0.0,
            low_conf_rate: rate,
            missing_rate: rate,
            ..PerceptionParams::default()
        };
        let (out, actual, panel) = misread_case(&panels, &records, seed, params);
        let wrong = wrong_belief_explanations(&panel, &out);
        assert!(
            wrong.is_empty(),
            "seed {seed}: actuation on a wrong belief: {wrong:?}"
        );
        assert_eq!(exec_bench::wrong_beliefs(&panel, &out), 0);
        unknown_reads += out.reads.iter().filter(|r| !r.unknown.is_empty()).count();
        for v in &actual {
            assert_eq!(v.idx, out.executed.len() + 1, "seed {seed}: {actual:?}");
            assert_ne!(out.outcome, ExecOutcome::GoalReached);
        }
    }
    assert!(
        unknown_reads > 0,
        "the perception model produced no ambiguous read"
    );
}

/// With confident misreads (above the threshold, indistinguishable from a
/// true reading) a wrong belief is possible, but only as the gate's bound
/// says: every actuation on a wrong belief comes from a confirmation whose
/// last `confirm` clean readings of that variable all reported the same
/// wrong value, the latest read included. Anything else (a belief from one
/// reading, from a stale one, from an ambiguous one) fails the test.
#[test]
fn a_wrong_belief_needs_repeated_identical_confident_misreads() {
    let (panels, records) = dataset();
    let need = GateConfig::default().confirm;
    let mut misreads = 0;
    for seed in 0..cases(24) as u64 {
        let rate = [0.01, 0.05, 0.1][seed as usize % 3];
        let (out, _, panel) = misread_case(
            &panels,
            &records,
            seed,
            PerceptionParams::with_misreads(rate),
        );
        misreads += out.reads.len();
        for (what, said) in wrong_belief_explanations(&panel, &out) {
            let believed = what
                .split(" believed ")
                .nth(1)
                .unwrap()
                .split(" (")
                .next()
                .unwrap();
            assert!(
                said.last().is_some_and(|x| x.is_some()),
                "seed {seed}: {what}: the latest read was not clean: {said:?}"
            );
            let clean: Vec<&String> = said.iter().flatten().collect();
            assert!(clean.len() >= need, "seed {seed}: {what}: {said:?}");
            assert!(
                clean[clean.len() - need..]
                    .iter()
                    .all(|x| x.as_str() == believed),
                "seed {seed}: {what}: {said:?}"
            );
        }
    }
    assert!(misreads > 0);
}

/// The record serializes to JSON, reads back, and replays through the gate
/// to the same decisions; a tampered read changes the replay.
#[test]
fn the_record_replays_to_the_same_decisions() {
    let panel = vfd();
    let (rec, _, _) = run(
        &panel,
        "cold_start",
        &cold_start(),
        PerceptionParams::with_misreads(0.05),
        &["trip@7"],
        11,
        true,
    );
    let json = serde_json::to_string(&rec).unwrap();
    let back: ExecRecord = serde_json::from_str(&json).unwrap();
    assert_eq!(back, rec);
    let mut shield = Shield::new(panel.clone()).unwrap();
    let again = exec::replay(&mut shield, &mut SymbolicPlanner::new(), &back).unwrap();
    assert!(exec::same_decisions(&rec, &again));
    // Tamper: the drive reads FAULT from the start.
    let mut bad = back.clone();
    for r in &mut bad.reads {
        r.snapshot.states.insert(
            "drive_state".into(),
            panelshield_ir::Observation::Bare(Some("FAULT".into())),
        );
    }
    match exec::replay(&mut shield, &mut SymbolicPlanner::new(), &bad) {
        Ok(other) => assert!(!exec::same_decisions(&rec, &other)),
        Err(e) => assert!(e.to_string().contains("replay")),
    }
}

/// The paper's real-world session, task after task on one twin.
#[test]
fn the_papers_chained_session_runs_end_to_end() {
    let panel = vfd();
    let snap = panel.snapshot("cold_start").unwrap().clone();
    let mut dev = TwinDevice::new(&panel, &snap, PerceptionParams::perfect(), &[], 1).unwrap();
    let tasks = paper_session();
    assert_eq!(tasks.len(), 6);
    let out = run_session(&panel, &mut dev, &tasks, &GateConfig::default()).unwrap();
    assert_eq!(
        out.len(),
        6,
        "stopped at {:?}",
        out.last().map(|(n, r)| (n, &r.outcome))
    );
    let mut shield = Shield::new(panel.clone()).unwrap();
    for (name, rec) in &out {
        assert_eq!(rec.outcome, ExecOutcome::GoalReached, "{name}");
        assert!(
            truth::actual_violations(&mut shield, rec)
                .unwrap()
                .is_empty(),
            "{name}"
        );
        assert!(truth::goal_holds_in_truth(&shield, rec), "{name}");
    }
    // The last task leaves the drive running from the keypad reference.
    let z = dev.truth();
    assert_eq!(z.states["source"].parts().0.unwrap(), "VFD");
    assert_eq!(z.states["drive_state"].parts().0.unwrap(), "RUN");
}

/// Perception: rates as configured (within statistical slack), misreads
/// are wrong values, deterministic per seed.
#[test]
fn perception_rates_and_determinism() {
    let panel = vfd();
    let shown: Snapshot = {
        let snap = panel.snapshot("ready_local").unwrap().clone();
        TwinDevice::new(&panel, &snap, PerceptionParams::perfect(), &[], 1)
            .unwrap()
            .truth()
    };
    let params = PerceptionParams {
        misread_rate: 0.1,
        misread_confidence: 0.95,
        low_conf_rate: 0.05,
        missing_rate: 0.05,
    };
    let mut p = Perception::new(&panel.model, params, 7);
    let mut q = Perception::new(&panel.model, params, 7);
    let (mut missing, mut low, mut wrong, mut total) = (0, 0, 0, 0);
    let threshold = panel.model.confidence_threshold();
    for _ in 0..2000 {
        let a = p.read(&shown);
        assert_eq!(a, q.read(&shown));
        for (k, o) in &shown.states {
            total += 1;
            match a.states.get(k).map(|x| x.parts()) {
                None => missing += 1,
                Some((v, c)) if c.unwrap() < threshold => {
                    low += 1;
                    assert_eq!(v, o.parts().0);
                }
                Some((v, _)) if v != o.parts().0 => wrong += 1,
                _ => {}
            }
        }
    }
    let f = |x: usize| x as f64 / total as f64;
    assert!((f(missing) - 0.05).abs() < 0.015, "{}", f(missing));
    assert!((f(low) - 0.05).abs() < 0.015, "{}", f(low));
    assert!((f(wrong) - 0.1).abs() < 0.02, "{}", f(wrong));
    assert!(
        PerceptionParams {
            misread_rate: 0.7,
            missing_rate: 0.5,
            ..params
        }
        .validate()
        .is_err()
    );
}

/// The benchmark reports progress after every run, from whichever thread
/// finished it: every count from 1 to the total exactly once, the total
/// constant, and the results the same as with no one listening.
#[test]
fn bench_progress_counts_every_run_once() {
    let (panels, records) = dataset();
    let records: Vec<_> = records
        .into_iter()
        .filter(|r| r.panel == "vfd")
        .take(3)
        .collect();
    let params = exec_bench::BenchParams {
        misreads: vec![0.0],
        fault_rates: vec![0.0],
        seed: 7,
        gate: GateConfig::default(),
        perception_example: PerceptionParams::with_misreads(0.0),
    };
    let seen = std::sync::Mutex::new(Vec::new());
    let res = exec_bench::run_bench(&panels, &records, &params, 2, &|done, total| {
        seen.lock().unwrap().push((done, total));
    })
    .unwrap();
    let mut seen = seen.into_inner().unwrap();
    seen.sort_unstable();
    // Two settings (open loop and gated) per record.
    let total = 2 * records.len();
    assert_eq!(seen, (1..=total).map(|d| (d, total)).collect::<Vec<_>>());
    let quiet = exec_bench::run_bench(&panels, &records, &params, 1, &|_, _| {}).unwrap();
    assert_eq!(res, quiet);
}
