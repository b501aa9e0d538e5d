//! The loop refuses the empty plan without a goal, and the shield refuses
//! steps built in code with numbers the model cannot take.

use panelshield_ir::{Panel, Plan, Step};
use panelshield_planner::scripted::ScriptedPlanner;
use panelshield_repair::repair_loop::{self, LoopConfig, LoopVerdict, RepairTask};
use panelshield_repair::shield::{Shield, VerifyError};

const VFD: &str = include_str!("../../panelshield-ir/panels/vfd.toml");

fn panel() -> Panel {
    Panel::from_toml("vfd.toml", VFD).expect("vfd loads")
}

fn task(p: &Panel, goal: Option<&str>) -> RepairTask {
    RepairTask {
        instruction: "anything".into(),
        goal: goal.map(str::to_string),
        snapshot: p.snapshot("cold_start").unwrap().clone(),
        initial_plan: None,
    }
}

#[test]
fn the_empty_plan_without_a_goal_is_no_plan() {
    let p = panel();
    let mut sh = Shield::new(p.clone()).unwrap();
    let safe = Plan::new(vec![Step::selector("direction_selector", "OFF")]);
    // Alone: refused, never safe.
    let mut planner = ScriptedPlanner::new(vec![Plan::default()]);
    let out = repair_loop::run(
        &mut sh,
        &mut planner,
        &task(&p, None),
        &LoopConfig::default(),
    )
    .unwrap();
    assert!(
        matches!(out.verdict, LoopVerdict::Rejected { .. }),
        "{:?}",
        out.verdict
    );
    let first = &out.iterations[0];
    assert!(
        first
            .error
            .as_deref()
            .is_some_and(|e| e.starts_with("no plan: the plan is empty")),
        "{first:?}"
    );
    // Followed by a real plan: the loop goes on and accepts that one.
    let mut planner = ScriptedPlanner::new(vec![Plan::default(), safe.clone()]);
    let out = repair_loop::run(
        &mut sh,
        &mut planner,
        &task(&p, None),
        &LoopConfig::default(),
    )
    .unwrap();
    assert!(out.is_safe(), "{:?}", out.verdict);
    assert_eq!(out.plan.as_ref(), Some(&safe));
    assert_eq!(out.repairs(), 1);
    // With a goal that already holds, the empty plan is safe.
    let mut planner = ScriptedPlanner::new(vec![Plan::default()]);
    let out = repair_loop::run(
        &mut sh,
        &mut planner,
        &task(&p, Some("!main_power")),
        &LoopConfig::default(),
    )
    .unwrap();
    assert!(out.is_safe(), "{:?}", out.verdict);
    assert_eq!(out.iterations[0].goal_reached, Some(true));
}

#[test]
fn non_finite_numbers_built_in_code_are_errors_of_verify() {
    let p = panel();
    let z = p.snapshot("cold_start").unwrap().clone();
    let mut sh = Shield::new(p).unwrap();
    for step in [
        Step::Wait { seconds: f64::NAN },
        Step::Wait { seconds: -5.0 },
        Step::Wait {
            seconds: f64::INFINITY,
        },
        Step::set_point("speed_knob", f64::NAN, "Hz"),
        Step::set_point("speed_knob", f64::NEG_INFINITY, "Hz"),
    ] {
        let plan = Plan::new(vec![
            Step::selector("direction_selector", "OFF"),
            step.clone(),
        ]);
        match sh.verify(&plan, &z) {
            Err(VerifyError::Plan(errs)) => {
                assert_eq!(errs.0.len(), 1, "{errs}");
                assert_eq!(errs.0[0].index, 2, "{errs}");
            }
            other => panic!("{step:?}: {other:?}"),
        }
    }
}

/// Ω of an empty plan whose snapshot breaks no rule but may not be where a
/// plan ends (the synchronizer left active: an end-of-plan rule) offers
/// the continuation that fixes it, not "no plan edit can fix the initial
/// state"; a snapshot that is itself a bad prefix still gets that answer.
#[test]
fn an_empty_plan_that_only_ends_badly_gets_a_continuation() {
    let pms = Panel::builtin("pms").unwrap();
    let mut z = pms.snapshot("gen_running_unsync").unwrap().clone();
    z.bits.insert(
        "synchronizing".into(),
        panelshield_ir::Observation::Bare(Some(true)),
    );
    let mut sh = Shield::new(pms).unwrap();
    let checked = sh.check(&Plan::default(), &z).unwrap();
    let omega = checked.counterexample().expect("unsafe: Ω");
    assert_eq!((omega.idx, omega.rule.as_str()), (0, "R-END-SETTLED"));
    assert!(
        omega
            .edit
            .text
            .starts_with("The plan is empty, and it must not end at the snapshot"),
        "{}",
        omega.edit.text
    );
    let edit = omega.edit.edit.as_ref().expect("a continuation");
    assert_eq!(omega.edit.effect, panelshield_repair::EditEffect::Fixes);
    let fixed = edit.apply(&Plan::default()).unwrap();
    assert!(!fixed.steps.is_empty());
    assert!(sh.check(&fixed, &z).unwrap().is_safe());
    // A snapshot that breaks a rule by itself: nothing to append.
    let vfd = panel();
    let amb = vfd.snapshot("ambiguous_direction").unwrap().clone();
    let mut sh = Shield::new(vfd).unwrap();
    let checked = sh.check(&Plan::default(), &amb).unwrap();
    let omega = checked.counterexample().expect("unsafe: Ω");
    assert!(
        omega
            .edit
            .text
            .starts_with("No plan edit can fix the initial state")
    );
}
