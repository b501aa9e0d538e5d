//! Criterion bench `fsm`: AutoCheck on a 50-step VFD plan, one step, and
//! compiling the automaton. Targets (issue 4): the 50-step check ≤ 2 µs
//! median, one step ≤ 20 ns.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use panelshield::fsm::Automaton;
use panelshield::ir::{Plan, Step, TriggerAction};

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

/// A legal 50-step plan from `ready_local`: run forward, stop, reverse, …
/// Every step is checked in full (no early exit).
fn fifty_steps() -> Plan {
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
    let fsm = Automaton::from_panel(&panel).expect("the [fsm] section compiles");
    let (s0, _) = panel
        .model
        .abstract_snapshot(panel.snapshot("ready_local").unwrap())
        .unwrap();
    let plan = fifty_steps();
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
