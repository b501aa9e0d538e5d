//! What the loop feeds back, typed: an unknown control is fed back as what
//! it is (naming it and the panel's controls), Ω and its edit arrive as
//! values, and a planner's own failure ends the loop as `Other`.

use panelshield_planner::ScriptedPlanner;
use panelshield_repair::prelude::*;

/// Replies from a script and records the feedback of every call.
struct Recorder {
    replies: Vec<Result<Plan, PlannerError>>,
    seen: Vec<Option<Feedback>>,
}

impl Planner for Recorder {
    fn name(&self) -> String {
        "recorder".into()
    }
    fn propose(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlannerError> {
        self.seen.push(req.feedback.cloned());
        if self.replies.is_empty() {
            return Err(PlannerError::Exhausted("script done".into()));
        }
        self.replies.remove(0)
    }
}

fn task(panel: &Panel) -> RepairTask {
    RepairTask {
        instruction: "reverse the drive".into(),
        goal: Some("direction == REV".into()),
        snapshot: panel.snapshot("ready_local").unwrap().clone(),
        initial_plan: None,
    }
}

#[test]
fn unknown_control_then_counterexample_then_safe() {
    let panel = Panel::builtin("vfd").unwrap();
    let mut planner = Recorder {
        replies: vec![
            Ok(Plan::new(vec![Step::selector("directon_selector", "REV")])),
            Ok(Plan::new(vec![
                Step::selector("direction_selector", "FWD"),
                Step::selector("direction_selector", "REV"),
            ])),
            Ok(Plan::new(vec![
                Step::selector("direction_selector", "FWD"),
                Step::selector("direction_selector", "OFF"),
                Step::selector("direction_selector", "REV"),
            ])),
        ],
        seen: Vec::new(),
    };
    let mut shield = Shield::new(panel.clone()).unwrap();
    let out = repair_loop::run(
        &mut shield,
        &mut planner,
        &task(&panel),
        &LoopConfig::default(),
    )
    .unwrap();
    assert_eq!(out.verdict, LoopVerdict::Safe, "{out:#?}");
    assert_eq!(planner.seen.len(), 3);
    assert!(planner.seen[0].is_none());

    // The plan parsed; its control does not exist: said as such.
    let unknown = planner.seen[1].as_ref().unwrap();
    assert_eq!(unknown.kind, FeedbackKind::UnknownSteps);
    assert!(
        unknown.text.contains("unknown control `directon_selector`"),
        "{}",
        unknown.text
    );
    assert!(
        unknown.text.contains("direction_selector (selector)"),
        "{}",
        unknown.text
    );
    let errs = unknown.plan_errors().expect("typed plan errors");
    assert_eq!(errs.0.len(), 1);
    assert_eq!(errs.0[0].index, 1);
    assert!(unknown.counterexample().is_none() && unknown.edit().is_none());
    assert_eq!(unknown.detail["errors"][0]["index"], 1);

    // Ω arrives typed, with the edit the JSON also carries.
    let omega_fb = planner.seen[2].as_ref().unwrap();
    assert_eq!(omega_fb.kind, FeedbackKind::Counterexample);
    let omega = omega_fb.counterexample().expect("typed Ω");
    assert_eq!(omega.idx, 2);
    assert_eq!(omega.edit.effect, EditEffect::Fixes);
    let edit = omega_fb.edit().expect("an edit");
    let from_json: Edit = serde_json::from_value(omega_fb.detail["edit"]["edit"].clone()).unwrap();
    assert_eq!(edit, &from_json);
    assert_eq!(
        edit,
        &Edit::Insert {
            at: 2,
            steps: vec![Step::selector("direction_selector", "OFF")]
        }
    );
}

#[test]
fn a_planners_own_failure_is_other_and_ends_the_loop() {
    let panel = Panel::builtin("vfd").unwrap();
    let mut planner = Recorder {
        replies: vec![
            Err(PlannerError::Other("ValueError: no model loaded".into())),
            Ok(Plan::new(vec![Step::selector("direction_selector", "REV")])),
        ],
        seen: Vec::new(),
    };
    let mut shield = Shield::new(panel.clone()).unwrap();
    let out = repair_loop::run(
        &mut shield,
        &mut planner,
        &task(&panel),
        &LoopConfig::default(),
    )
    .unwrap();
    assert_eq!(planner.seen.len(), 1, "the loop stopped after the failure");
    assert_eq!(out.iterations.len(), 1);
    let err = out.iterations[0].error.as_deref().unwrap();
    assert_eq!(err, "the planner failed: ValueError: no model loaded");
    assert_eq!(
        out.verdict,
        LoopVerdict::Rejected {
            reason: "the planner failed: ValueError: no model loaded".into()
        }
    );
}

#[test]
fn a_goal_that_is_not_a_proposition_is_a_typed_error() {
    let panel = Panel::builtin("vfd").unwrap();
    let mut t = task(&panel);
    t.goal = Some("direction == SIDEWAYS".into());
    let mut planner = ScriptedPlanner::new(vec![]);
    let mut shield = Shield::new(panel).unwrap();
    match repair_loop::run(&mut shield, &mut planner, &t, &LoopConfig::default()) {
        Err(VerifyError::Goal(e)) => assert!(e.to_string().contains("SIDEWAYS"), "{e}"),
        other => panic!("expected a goal error, got {other:?}"),
    }
}
