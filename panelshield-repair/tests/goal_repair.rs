//! The goal counterexample, verified-edit repair, the final message and
//! the audit record's round trip, with scripted planners on the VFD panel.

use panelshield_ir::{Panel, Plan, Step};
use panelshield_planner::scripted::ScriptedPlanner;
use panelshield_repair::goal::{ConjunctValue, GoalCounterexample, conjuncts_of};
use panelshield_repair::omega::EditEffect;
use panelshield_repair::repair_loop::{
    self, LastPlan, LoopConfig, Outcome, PlanSource, RepairMode, RepairTask,
};
use panelshield_repair::search::SearchBounds;
use panelshield_repair::shield::Shield;
use proptest::prelude::*;

const VFD: &str = include_str!("../../panelshield-ir/panels/vfd.toml");
const GOAL: &str = "control_place == LOCAL & direction == FWD & drive_state == RUN & speed_ref >= 5 Hz & speed_ref <= 15 Hz";

fn panel() -> Panel {
    Panel::from_toml("vfd.toml", VFD).expect("vfd loads")
}

/// What SmolLM2-135M proposed for the case study, four times in a row.
fn waits() -> Plan {
    Plan::new(vec![
        Step::Wait { seconds: 10.0 },
        Step::Wait { seconds: 25.0 },
    ])
}

/// The case study's flawed plan: FWD straight from REV.
fn flawed() -> Plan {
    let sel = |c: &str, p: &str| Step::selector(c, p);
    Plan::new(vec![
        Step::mode_switch("main_switch", "ON"),
        Step::mode_switch("local_remote", "LOCAL"),
        sel("source_selector", "PANEL"),
        Step::set_point("speed_knob", 10.0, "Hz"),
        sel("direction_selector", "FWD"),
        Step::safety_check("ready_lamp", "ready"),
        Step::press("start_button"),
    ])
}

fn task(goal: Option<&str>) -> RepairTask {
    RepairTask {
        instruction: "low-speed forward cold start in local mode".into(),
        goal: goal.map(str::to_string),
        snapshot: panel().snapshot("cold_start").expect("snapshot").clone(),
        initial_plan: None,
    }
}

fn run(plans: Vec<Plan>, repair: RepairMode, max_iters: usize) -> Outcome {
    let mut shield = Shield::new(panel()).expect("shield");
    let mut planner = ScriptedPlanner::new(plans);
    let cfg = LoopConfig {
        max_iters,
        repair,
        ..LoopConfig::default()
    };
    repair_loop::run(&mut shield, &mut planner, &task(Some(GOAL)), &cfg).expect("loop")
}

/// Safe by a fresh shield and the goal holds at the end.
fn reaches(plan: &Plan, goal: &str) -> bool {
    let p = panel();
    let z = p.snapshot("cold_start").expect("snapshot");
    let mut fresh = Shield::new(p.clone()).expect("shield");
    let safe = fresh.verify(plan, z).is_ok_and(|r| r.safe);
    let g = p.parse_prop(goal).expect("goal");
    let (s0, _) = p.model.abstract_snapshot(z).expect("abs");
    let run = p.model.simulate(&s0, plan).expect("simulate");
    safe && p.model.eval_in_run(&g, &run, run.len()) == panelshield_ir::Tri::True
}

#[test]
fn conjuncts_are_the_top_level_ands_printed_back() {
    assert_eq!(
        conjuncts_of(GOAL),
        [
            "control_place == LOCAL",
            "direction == FWD",
            "drive_state == RUN",
            "speed_ref >= 5 Hz",
            "speed_ref <= 15 Hz"
        ]
    );
    assert_eq!(conjuncts_of("(a | b) & !c"), ["a | b", "!c"]);
    assert_eq!(conjuncts_of("a -> b"), ["a -> b"]);
    // Every printed conjunct parses back to itself.
    for c in conjuncts_of("(a | !(b & c)) & (x <-> y) & speed_ref >= 5 Hz") {
        assert_eq!(conjuncts_of(&c).len(), 1, "{c}");
        assert_eq!(conjuncts_of(&c)[0], c);
    }
}

#[test]
fn a_safe_plan_that_misses_the_goal_gets_its_failing_conjuncts_and_a_verified_completion() {
    let p = panel();
    let z = p.snapshot("cold_start").expect("snapshot");
    let mut shield = Shield::new(p.clone()).expect("shield");
    let (s0, amb) = p.model.abstract_snapshot(z).expect("abs");
    let plan = waits();
    assert!(shield.verify_from(&s0, &amb, &plan).expect("verify").safe);
    let goal = p.parse_prop(GOAL).expect("goal");
    let gc = GoalCounterexample::new(
        &mut shield,
        &s0,
        &amb,
        &plan,
        GOAL,
        &goal,
        SearchBounds::default(),
    )
    .expect("the goal is missed");
    assert_eq!(gc.tag, "goal");
    assert_eq!(gc.idx, 2);
    assert_eq!(gc.rule, GOAL);
    let texts: Vec<&str> = gc.conjuncts.iter().map(|c| c.text.as_str()).collect();
    // Cold start: REMOTE, REV, NOT_READY, 0 Hz; `speed_ref <= 15 Hz` holds.
    assert_eq!(
        texts,
        [
            "control_place == LOCAL",
            "direction == FWD",
            "drive_state == RUN",
            "speed_ref >= 5 Hz"
        ]
    );
    assert!(gc.conjuncts.iter().all(|c| c.value == ConjunctValue::False));
    assert_eq!(gc.conjuncts[0].values["control_place"], "REMOTE");
    assert_eq!(gc.conjuncts[1].values["direction"], "REV");
    assert_eq!(gc.cause.kind, "goal_not_reached");
    assert!(
        gc.cause
            .sentence
            .contains("`direction == FWD` is false (direction = REV)")
    );
    // The completion is an insertion at the end, verified.
    assert_eq!(gc.edit.effect, EditEffect::Fixes);
    let edit = gc.verified_completion().expect("a verified completion");
    let completed = edit.apply(&plan).expect("applies");
    assert_eq!(&completed.steps[..2], &plan.steps[..]);
    assert!(reaches(&completed, GOAL));
    assert_eq!(gc.edit.size, completed.steps.len() - 2);
    // Text and JSON have Ω's shape.
    let prompt = gc.to_prompt();
    assert!(
        prompt.contains("does not reach the goal") && prompt.contains("Suggested edit: Append")
    );
    let j = gc.to_json();
    for key in ["tag", "idx", "rule", "cause", "edit", "conjuncts"] {
        assert!(j.get(key).is_some(), "{key} missing in {j}");
    }
    assert_eq!(j["edit"]["effect"], "fixes");
    assert_eq!(j["edit"]["edit"]["op"], "insert");
    // 1-based step numbers: inserting before step 3 of a 2-step plan appends.
    assert_eq!(j["edit"]["edit"]["at"], 3);
    let back: GoalCounterexample = serde_json::from_value(j).expect("round trip");
    assert_eq!(back, gc);
    // A plan that reaches the goal has no goal counterexample.
    assert!(
        GoalCounterexample::new(
            &mut shield,
            &s0,
            &amb,
            &completed,
            GOAL,
            &goal,
            SearchBounds::default()
        )
        .is_none()
    );
}

#[test]
fn llm_repair_feeds_the_goal_counterexample_back_and_the_final_message_says_safe_but_missed() {
    // A planner stuck on one answer: the same two waits again and again.
    let out = run(vec![waits(), waits()], RepairMode::Llm, 2);
    assert!(!out.is_safe());
    assert_eq!(out.planner_calls(), 2);
    assert_eq!(out.applied_edits(), 0);
    assert_eq!(out.last_plan(), LastPlan::SafeGoalMissed);
    let sentence = out.last_plan_sentence();
    assert!(
        sentence.contains("safe but does not reach the goal"),
        "{sentence}"
    );
    assert!(!sentence.contains("not safe"), "{sentence}");
    for it in &out.iterations {
        let gc = it
            .goal_counterexample
            .as_ref()
            .expect("goal counterexample");
        assert_eq!(gc.edit.effect, EditEffect::Fixes);
        assert_eq!(it.source, PlanSource::Planner);
    }
    // An unsafe last plan still says so.
    let out = run(vec![flawed()], RepairMode::Llm, 1);
    assert_eq!(out.last_plan(), LastPlan::Unsafe);
    assert!(out.last_plan_sentence().contains("not safe to execute"));
}

#[test]
fn verified_edit_repair_completes_the_goal_without_asking_the_planner_again() {
    let out = run(vec![waits(), waits()], RepairMode::VerifiedEdit, 4);
    assert!(out.is_safe(), "{:?}", out.verdict);
    assert_eq!(out.planner_calls(), 1);
    assert_eq!(out.applied_edits(), 1);
    assert_eq!(out.iterations[1].source, PlanSource::VerifiedEdit);
    assert!(reaches(out.plan.as_ref().expect("plan"), GOAL));
}

#[test]
fn verified_edit_repair_applies_omegas_fixing_edit_then_the_goal_completion() {
    let out = run(vec![flawed()], RepairMode::VerifiedEdit, 1);
    assert!(out.is_safe(), "{:?}", out.verdict);
    assert_eq!(out.planner_calls(), 1);
    assert!(out.applied_edits() >= 1);
    let first = &out.iterations[0];
    let omega = first.counterexample.as_ref().expect("Ω");
    assert_eq!(omega.edit.effect, EditEffect::Fixes);
    let fixed = omega
        .edit
        .edit
        .as_ref()
        .expect("edit")
        .apply(&flawed())
        .expect("applies");
    assert_eq!(out.iterations[1].plan.as_ref(), Some(&fixed));
    assert!(reaches(out.plan.as_ref().expect("plan"), GOAL));
    // LLM repair with the same budget and planner: one call, rejected.
    let llm = run(vec![flawed()], RepairMode::Llm, 1);
    assert!(!llm.is_safe());
    assert_eq!(llm.planner_calls(), 1);
}

#[test]
fn the_audit_record_round_trips_through_json() {
    for out in [
        run(vec![flawed()], RepairMode::VerifiedEdit, 2),
        run(vec![waits(), flawed()], RepairMode::Llm, 2),
    ] {
        let text = serde_json::to_string(&out).expect("serialize");
        let back: Outcome = serde_json::from_str(&text).expect("deserialize");
        // Durations go through f64 seconds: compare the JSON forms.
        assert_eq!(
            serde_json::to_value(&back).expect("value"),
            serde_json::to_value(&out).expect("value")
        );
        assert_eq!(back.verdict, out.verdict);
        assert_eq!(back.plan, out.plan);
        assert_eq!(back.iterations.len(), out.iterations.len());
        assert_eq!(back.config, out.config);
    }
}

fn random_plan(p: &Panel, picks: &[u16]) -> Plan {
    let steps = p.model.step_catalog(&[0.0, 5.0, 10.0, 15.0, 50.0]);
    Plan::new(
        picks
            .iter()
            .map(|&i| steps[i as usize % steps.len()].clone())
            .collect(),
    )
}

use panelshield_test_support::scaled;

/// Whatever the planner proposes, verified-edit repair never calls an
/// unsafe plan safe or one that misses the goal, makes at most the budget's
/// planner calls, and ends; every goal completion it reports as fixing does
/// fix (checked by a fresh shield). Each case runs Ω's edit searches and
/// the completion search (about a second in a debug build): a thirty-second
/// of `PROPTEST_CASES`, at least 4.
#[test]
fn verified_edit_repair_is_sound_and_bounded() {
    let plans = proptest::collection::vec(proptest::collection::vec(any::<u16>(), 0..6), 1..3);
    scaled::run(
        "proptest-regressions/goal_repair.txt",
        scaled::scaled(1, 32, 4),
        (plans, 1usize..3, any::<bool>()),
        |(plans, budget, edit_mode)| sound_and_bounded(&plans, budget, edit_mode),
    );
}

fn sound_and_bounded(
    plans: &[Vec<u16>],
    budget: usize,
    edit_mode: bool,
) -> Result<(), TestCaseError> {
    let p = panel();
    let goal = GOAL.to_string();
    let script: Vec<Plan> = plans.iter().map(|ps| random_plan(&p, ps)).collect();
    let mut shield = Shield::new(p.clone()).unwrap();
    let mut planner = ScriptedPlanner::new(script);
    let cfg = LoopConfig {
        max_iters: budget,
        repair: if edit_mode {
            RepairMode::VerifiedEdit
        } else {
            RepairMode::Llm
        },
        ..LoopConfig::default()
    };
    let out = repair_loop::run(&mut shield, &mut planner, &task(Some(&goal)), &cfg).unwrap();
    prop_assert!(out.planner_calls() <= budget);
    prop_assert!(out.iterations.len() <= 2 * budget + 1);
    if !edit_mode {
        prop_assert_eq!(out.applied_edits(), 0);
    }
    if out.is_safe() {
        prop_assert!(reaches(out.plan.as_ref().unwrap(), &goal));
    } else {
        prop_assert_ne!(out.last_plan(), LastPlan::Safe);
    }
    for it in &out.iterations {
        if let (Some(gc), Some(plan)) = (&it.goal_counterexample, &it.plan)
            && let Some(e) = gc.verified_completion()
        {
            prop_assert!(reaches(&e.apply(plan).unwrap(), &goal));
        }
        if it.goal_counterexample.is_some() {
            prop_assert_eq!(it.goal_reached, Some(false));
        }
    }
    Ok(())
}

/// The runner above runs exactly the count it is given, whatever
/// `PROPTEST_CASES` says (the `proptest!` macro would replace the count
/// by the variable).
#[test]
fn a_scaled_property_runs_exactly_its_count() {
    use std::sync::atomic::{AtomicU32, Ordering};
    let calls = AtomicU32::new(0);
    scaled::run("proptest-regressions/scaled.txt", 3, any::<u8>(), |_| {
        calls.fetch_add(1, Ordering::Relaxed);
        Ok(())
    });
    assert_eq!(calls.load(Ordering::Relaxed), 3);
    assert!(scaled::scaled(1, 32, 4) >= 4);
    assert_eq!(scaled::scaled(1, 1, 1), scaled::base());
}
