//! Criterion bench `shield`: the dual check on a 50-step VFD plan, edit
//! synthesis for one counterexample, the next-step sets along the case
//! study's safe plan, and a full symbolic repair.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use panelshield::bench::case_study;

use panelshield::planner::SymbolicPlanner;
use panelshield::repair::omega::Counterexample;
use panelshield::repair::repair_loop::{self, LoopConfig, RepairTask};
use panelshield::repair::shield::Shield;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let panel = panelshield::ir::Panel::load("vfd").expect("vfd");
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
    // Next-step sets: every step the shield offers after each prefix of
    // the case study's safe plan (what a step-wise decoder asks at every
    // step), from the prefixes' monitor positions.
    let goal = panel.parse_prop(case_study::GOAL).unwrap();
    let safe = panelshield::repair::search::search(
        &mut shield,
        &c0,
        &goal,
        panelshield::repair::search::SearchBounds::default(),
    )
    .unwrap();
    let catalog = shield.step_catalog(Some(&goal));
    let mut prefixes = vec![shield.start(&c0).unwrap()];
    for st in &safe.steps {
        let rs = panel.model.resolve_step(st).unwrap();
        let next = shield.extend(prefixes.last().unwrap(), &rs).unwrap();
        prefixes.push(next);
    }
    c.bench_function("shield/safe_next_steps_case_study_run", |b| {
        b.iter(|| {
            let mut n = 0;
            for p in &prefixes {
                n += shield.safe_next_steps(black_box(p), &catalog).len();
            }
            black_box(n)
        })
    });
    let task = RepairTask {
        instruction: case_study::INSTRUCTION.into(),
        goal: Some(case_study::GOAL.into()),
        snapshot: cold.clone(),
        initial_plan: Some(flawed.clone()),
    };
    c.bench_function("shield/symbolic_repair_case_study", |b| {
        b.iter(|| {
            let mut planner = SymbolicPlanner::new();
            let out =
                repair_loop::run(&mut shield, &mut planner, &task, &LoopConfig::default()).unwrap();
            assert!(out.is_safe());
            black_box(out)
        })
    });
}

/// A plan of `len` steps violating at step 1 (START pressed from READY with
/// the direction selector at OFF), then safe run cycles: verify + Ω must
/// stay linear in the plan (an exhaustive search took 8.3 s at 401 steps,
/// 52 s at 1001).
fn long_plan(len: usize) -> panelshield::ir::Plan {
    use panelshield::bench::steps::press;
    let cycle = panelshield::bench::case_study::fifty_step_plan().steps;
    let mut v = vec![press("start_button")];
    v.extend(cycle.iter().cycle().take(len - 1).cloned());
    panelshield::ir::Plan::new(v)
}

fn scaling(c: &mut Criterion) {
    let panel = panelshield::ir::Panel::load("vfd").expect("vfd");
    let ready = panel.snapshot("ready_local").unwrap().clone();
    let mut g = c.benchmark_group("shield/verify_with_omega_violating_at_1");
    g.sample_size(10);
    for reach in [false, true] {
        let mut shield = Shield::new(panel.clone()).unwrap();
        if reach {
            shield = shield.with_reach().unwrap();
        }
        for len in [101, 1001, 10_000] {
            let plan = long_plan(len);
            let checked = shield.check(&plan, &ready).unwrap();
            let omega = checked.counterexample().expect("violates");
            assert_eq!(omega.idx, 1);
            assert_eq!(
                omega.edit.effect,
                panelshield::repair::omega::EditEffect::Fixes,
                "{}",
                omega.edit.text
            );
            let name = if reach { "with_reach" } else { "two_checks" };
            g.bench_with_input(BenchmarkId::new(name, len), &plan, |b, plan| {
                b.iter(|| black_box(shield.check(black_box(plan), &ready).unwrap()))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench, scaling);
criterion_main!(benches);
