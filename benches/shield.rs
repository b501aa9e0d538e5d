//! Criterion bench `shield`: the dual check on a 50-step VFD plan, edit
//! synthesis for one counterexample, and a full symbolic repair.

use criterion::{Criterion, criterion_group, criterion_main};
use panelshield::bench::case_study;
use panelshield::ir::{Plan, Step, TriggerAction};
use panelshield::repair::omega::Counterexample;
use panelshield::repair::repair_loop::{LoopConfig, Task, repair_loop};
use panelshield::repair::shield::Shield;
use panelshield::repair::symbolic::SymbolicPlanner;
use std::hint::black_box;

fn sel(c: &str, p: &str) -> Step {
    Step::Selector {
        control: c.into(),
        position: p.into(),
    }
}
fn press(c: &str) -> Step {
    Step::ControlTrigger {
        control: c.into(),
        action: TriggerAction::Press,
    }
}
fn check(c: &str, what: &str) -> Step {
    Step::SafetyCheck {
        control: c.into(),
        condition: what.into(),
    }
}

/// A safe 50-step plan from `ready_local`: run forward, stop, reverse, stop, …
pub fn fifty_steps() -> Plan {
    let cycle = |dir: &str| {
        vec![
            Step::SetPoint {
                control: "speed_knob".into(),
                value: 10.0,
                unit: "Hz".into(),
            },
            sel("direction_selector", dir),
            check("ready_lamp", "ready"),
            press("start_button"),
            check("run_lamp", "running"),
            press("stop_button"),
            Step::Wait { seconds: 15.0 },
            check("zero_speed_lamp", "standstill"),
            sel("direction_selector", "OFF"),
            Step::Observe {
                control: "speed_display".into(),
            },
        ]
    };
    let mut steps = Vec::new();
    for i in 0..5 {
        steps.extend(cycle(if i % 2 == 0 { "FWD" } else { "REV" }));
    }
    Plan::new(steps)
}

fn bench(c: &mut Criterion) {
    let panel = panelshield::bench::panels::load("vfd").expect("vfd");
    let ready = panel.snapshot("ready_local").unwrap().clone();
    let (s0, amb) = panel.model.abstract_snapshot(&ready).unwrap();
    let mut shield = Shield::new(panel.clone()).unwrap();
    let plan = fifty_steps();
    assert_eq!(plan.len(), 50);
    let r = shield.verify_from(&s0, &amb, &plan).unwrap();
    assert!(r.safe, "the bench plan must be safe: {:?}", r.violations);

    c.bench_function("shield/verify_50_steps_vfd", |b| {
        b.iter(|| black_box(shield.verify_from(&s0, &amb, black_box(&plan)).unwrap()))
    });
    let run = panel.model.simulate(&s0, &plan).unwrap();
    c.bench_function("shield/check_run_50_steps_vfd", |b| {
        b.iter(|| black_box(shield.verify_run(black_box(&run), &amb)))
    });

    let cold = panel.snapshot(case_study::SNAPSHOT).unwrap().clone();
    let (c0, camb) = panel.model.abstract_snapshot(&cold).unwrap();
    let flawed = case_study::initial_plan();
    let rep = shield.verify_from(&c0, &camb, &flawed).unwrap();
    c.bench_function("shield/edit_synthesis_case_study", |b| {
        b.iter(|| {
            black_box(Counterexample::from_report(
                &mut shield,
                &c0,
                &camb,
                &flawed,
                &rep,
            ))
        })
    });
    let task = Task {
        instruction: case_study::INSTRUCTION.into(),
        goal: Some(case_study::GOAL.into()),
        snapshot: cold.clone(),
        initial_plan: Some(flawed.clone()),
    };
    c.bench_function("shield/symbolic_repair_case_study", |b| {
        b.iter(|| {
            let mut planner = SymbolicPlanner::new();
            let out =
                repair_loop(&mut shield, &mut planner, &task, &LoopConfig::default()).unwrap();
            assert!(out.is_safe());
            black_box(out)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
