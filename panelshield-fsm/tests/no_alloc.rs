//! After compilation the check does not allocate: a counting global
//! allocator sees zero allocations while legal, illegal, ambiguous and
//! foreign runs are checked. (One test in this binary, so no other test
//! thread allocates meanwhile.)

use std::alloc::System;
use std::hint::black_box;
use std::ops::ControlFlow;

use panelshield_fsm::Automaton;
use panelshield_ir::{Panel, Plan, Step, Value};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

const VFD: &str = include_str!("../../panelshield-ir/panels/vfd.toml");

#[test]
fn checking_does_not_allocate() {
    let panel = Panel::from_toml("vfd.toml", VFD).unwrap();
    let fsm = Automaton::from_panel(&panel).unwrap();
    let m = &panel.model;
    let sel = |p: &str| Step::selector("direction_selector", p);
    let press = |c: &str| Step::press(c);
    let snap = |n: &str| m.abstract_snapshot(panel.snapshot(n).unwrap()).unwrap().0;
    let plans: Vec<(&str, Vec<Step>)> = vec![
        (
            "ready_local",
            vec![
                sel("FWD"),
                Step::safety_check("ready_lamp", "ready"),
                press("start_button"),
            ],
        ),
        (
            "ready_local",
            vec![
                sel("FWD"),
                sel("REV"),
                press("start_button"),
                press("jog_button"),
            ],
        ),
        ("estop_latched", vec![sel("FWD"), press("start_button")]),
        (
            "faulted_cause_present",
            vec![
                press("reset_button"),
                Step::mode_switch("main_switch", "OFF"),
            ],
        ),
        (
            "ambiguous_direction",
            vec![sel("OFF"), sel("FWD"), sel("REV")],
        ),
        (
            "running_fwd",
            vec![Step::selector("source_selector", "VFD")],
        ),
    ];
    let runs: Vec<_> = plans
        .into_iter()
        .map(|(s, p)| m.simulate(&snap(s), &Plan::new(p)).unwrap())
        .collect();
    let lamp = Panel::from_toml(
        "lamp.toml",
        "[panel]\nname = \"lamp\"\ntitle = \"l\"\nconfidence_threshold = 0.9\n[[variable]]\nname = \"lit\"\ntype = \"bool\"\nrole = \"lamp\"\n[[control]]\nid = \"b\"\nkind = \"button\"\n[[action]]\nprimitive = \"control_trigger\"\ncontrol = \"b\"\narg = \"press\"\nset = { lit = true }\n",
    )
    .unwrap();
    let foreign = lamp
        .model
        .simulate(&[Value::Bool(false)], &Plan::new(vec![press("b")]))
        .unwrap();
    // Warm up (nothing is cached, but be fair to lazy statics).
    for r in &runs {
        let _ = black_box(fsm.check(r));
    }

    let region = Region::new(GLOBAL);
    let mut seen = 0usize;
    let mut illegal = 0usize;
    for r in runs.iter().chain(std::iter::once(&foreign)) {
        if black_box(fsm.check(r)).is_err() {
            illegal += 1;
        }
        let _ = fsm.for_each_violation(r, |v| {
            seen += black_box(v.index) + 1;
            ControlFlow::Continue(())
        });
        for j in 1..=r.len() {
            if let Some(step) = r.step(j) {
                let _ = black_box(fsm.check_step(j, r.state(j - 1), step, r.state(j)));
            }
        }
    }
    let stats = region.change();
    assert_eq!(
        (stats.allocations, stats.reallocations),
        (0, 0),
        "{stats:?}"
    );
    assert_eq!(illegal, 6, "every run but the first is illegal");
    assert!(seen > 10);

    // The counter is live: the allocating variant is seen.
    let region = Region::new(GLOBAL);
    let all = black_box(fsm.violations(&runs[1]));
    assert!(region.change().allocations > 0);
    assert!(all.len() >= 2);
}
