//! Criterion bench `fsm`: AutoCheck on a 50-step VFD plan, one step, and
//! compiling the automaton. Targets: the 50-step check ≤ 2 µs
//! median, one step ≤ 20 ns.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use panelshield::bench::steps::sel;
use panelshield::fsm::Automaton;
use panelshield::ir::Plan;

fn bench(c: &mut Criterion) {
    let panel = panelshield::ir::Panel::load("vfd").expect("vfd");
    let fsm = Automaton::from_panel(&panel).expect("the [fsm] section compiles");
    let (s0, _) = panel
        .model
        .abstract_snapshot(panel.snapshot("ready_local").unwrap())
        .unwrap();
    let plan = panelshield::bench::case_study::fifty_step_plan();
    assert_eq!(plan.len(), 50);
    let run = panel.model.simulate(&s0, &plan).unwrap();
    assert_eq!(fsm.check(&run), Ok(()), "the bench plan is legal");

    c.bench_function("fsm/check_50_steps", |b| {
        b.iter(|| black_box(fsm.check(black_box(&run))))
    });

    // One step: START from READY, the heaviest step of the plan (four
    // forbid entries and two guards to test, a transition to look up) —
    // step 4 of the plan; and a safety check, the lightest (step 3).
    for (name, j) in [
        ("fsm/check_step_start", 4),
        ("fsm/check_step_safety_check", 3),
    ] {
        let (pre, step, post) = (run.state(j - 1), run.step(j).unwrap(), run.state(j));
        assert_eq!(fsm.check_step(j, pre, step, post), Ok(()));
        c.bench_function(name, |b| {
            b.iter(|| {
                black_box(fsm.check_step(j, black_box(pre), black_box(step), black_box(post)))
            })
        });
    }

    // The paper's violation, all causes, with the suggested repair.
    let bad = panel
        .model
        .simulate(
            &s0,
            &Plan::new(vec![
                sel("direction_selector", "FWD"),
                sel("direction_selector", "REV"),
            ]),
        )
        .unwrap();
    c.bench_function("fsm/violation_and_suggestion", |b| {
        b.iter(|| {
            let v = fsm.check(black_box(&bad)).unwrap_err();
            black_box(fsm.suggest(&bad, &v))
        })
    });

    c.bench_function("fsm/compile_vfd", |b| {
        b.iter(|| black_box(Automaton::from_panel(black_box(&panel)).is_ok()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
