//! `Shield::verify_continuation`: a plan judged as the continuation of
//! steps already taken, with the obligations they opened.

use panelshield_ir::{Panel, Plan, Step};
use panelshield_repair::ContinuationError;
use panelshield_repair::shield::Shield;

#[test]
fn a_continuation_must_meet_what_the_history_opened() {
    let panel = Panel::builtin("vfd").unwrap();
    let model = panel.model.clone();
    let z = panel.snapshot("ready_local").unwrap().clone();
    let (s0, _) = model.abstract_snapshot(&z).unwrap();
    let mut shield = Shield::new(panel).unwrap();
    // History: direction FWD, JOG pressed (release due within two steps).
    let mut hist = shield.start(&s0).unwrap();
    for s in [
        Step::selector("direction_selector", "FWD"),
        Step::press("jog_button"),
    ] {
        hist = shield
            .extend(&hist, &model.resolve_step(&s).unwrap())
            .unwrap();
    }
    // Nothing more: the release is still owed.
    match shield.verify_continuation(&hist, &Plan::new(vec![])) {
        Err(ContinuationError::Pending { rules }) => {
            assert!(rules.iter().any(|r| r == "R-JOG-RELEASE"), "{rules:?}")
        }
        other => panic!("{other:?}"),
    }
    // Three steps before the release: too late.
    let late = Plan::new(vec![
        Step::wait(1.0),
        Step::wait(1.0),
        Step::release("jog_button"),
    ]);
    assert!(matches!(
        shield.verify_continuation(&hist, &late),
        Err(ContinuationError::Breaks { step: 2, .. })
    ));
    // The release next: a verified plan.
    let v = shield
        .verify_continuation(&hist, &Plan::new(vec![Step::release("jog_button")]))
        .unwrap();
    assert_eq!(v.plan().steps.len(), 1);
}
