//! Criterion bench `shield`: the dual check on a 50-step VFD plan, edit
//! synthesis for one counterexample, and a full symbolic repair.

use criterion::{Criterion, criterion_group, criterion_main};
use panelshield::bench::case_study;

use panelshield::repair::omega::Counterexample;
use panelshield::repair::repair_loop::{LoopConfig, Task, repair_loop};
use panelshield::repair::shield::Shield;
use panelshield::repair::symbolic::SymbolicPlanner;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let panel = panelshield::bench::panels::load("vfd").expect("vfd");
    let ready = panel.snapshot("ready_local").unwrap().clone();
    let (s0, amb) = panel.model.abstract_snapshot(&ready).unwrap();
    let mut shield = Shield::new(panel.clone()).unwrap();
    let plan = panelshield::bench::case_study::fifty_step_plan();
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
