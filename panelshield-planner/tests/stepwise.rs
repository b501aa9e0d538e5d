//! Shield-guided step-wise decoding (`panelshield_planner::stepwise`):
//!
//! * a chooser that follows a safe plan gets exactly that plan, "done"
//!   offered only once the goal holds, and the repair loop approves it;
//! * whatever a chooser picks among the offers, the plan it returns breaks
//!   no rule (no automaton refusal, no bad prefix, no end-of-plan rule
//!   open), checked by a fresh shield from scratch, on every built-in
//!   panel; a decoding cut where a rule about the end is open returns no
//!   plan;
//! * a choice outside the offer is an error, never taken;
//! * over an OpenAI-compatible server on 127.0.0.1 (feature `openai`):
//!   the reply schema is the enum of the offered numbers, the options are
//!   numbered in the prompt, and the plan is the one chosen.

use panelshield_ir::{Panel, Plan, Snapshot, Step};
use panelshield_planner::stepwise::{Choice, ChoiceRequest, Chooser, StepwisePlanner};
use panelshield_repair::Shield;
use panelshield_repair::planner::{PlanRequest, Planner, PlannerError};
use panelshield_repair::search::{SearchBounds, search};

const GOAL: &str = "control_place == LOCAL & direction == FWD & drive_state == RUN & speed_ref >= 5 Hz & speed_ref <= 15 Hz";

/// Follows `plan`, then says done; records what it was offered.
struct Follow {
    plan: Vec<Step>,
    done_seen_at: Vec<bool>,
}

impl Chooser for Follow {
    fn name(&self) -> String {
        "follow".into()
    }
    fn choose(&mut self, r: &ChoiceRequest<'_>) -> Result<Choice, PlannerError> {
        self.done_seen_at.push(r.done_offered);
        // A step that changes nothing is never offered: at the cold start
        // the main switch is already OFF.
        if r.so_far.is_empty() {
            assert!(
                r.options
                    .iter()
                    .all(|o| o.to_string() != "mode_switch(main_switch, OFF)"),
                "a no-op is offered"
            );
        }
        match self.plan.get(r.so_far.len()) {
            None => Ok(Choice::Done),
            Some(want) => r
                .options
                .iter()
                .position(|o| *o == want)
                .map(Choice::Step)
                .ok_or_else(|| PlannerError::Config(format!("`{want}` is not offered"))),
        }
    }
}

fn request<'a>(panel: &'a Panel, snap: &'a Snapshot, goal: &'a str) -> PlanRequest<'a> {
    PlanRequest {
        panel,
        instruction: "low-speed forward cold start in local mode",
        goal: Some(goal),
        snapshot: snap,
        evidence: &[],
        previous: None,
        feedback: None,
        iteration: 0,
        verified: true,
    }
}

#[test]
fn following_a_safe_plan_gives_that_plan_and_done_only_at_the_goal() {
    let panel = Panel::load("vfd").unwrap();
    let snap = panel.snapshot("cold_start").unwrap().clone();
    let (s0, amb) = panel.model.abstract_snapshot(&snap).unwrap();
    let goal = panel.parse_prop(GOAL).unwrap();
    let mut shield = Shield::new(panel.clone()).unwrap();
    let safe = search(&mut shield, &s0, &goal, SearchBounds::default()).unwrap();
    let mut planner = StepwisePlanner::new(
        Follow {
            plan: safe.steps.clone(),
            done_seen_at: Vec::new(),
        },
        32,
    );
    let got = planner.propose(&request(&panel, &snap, GOAL)).unwrap();
    assert_eq!(got, safe);
    let seen = &planner.chooser().done_seen_at;
    assert_eq!(seen.len(), safe.len() + 1);
    assert!(seen[..safe.len()].iter().all(|d| !d), "{seen:?}");
    assert!(seen[safe.len()]);
    assert_eq!(planner.step_stats().len(), safe.len() + 1);
    assert!(
        planner
            .step_stats()
            .iter()
            .all(|s| s.offered >= 1 && s.call.is_none())
    );
    let rep = shield.verify_from(&s0, &amb, &got).unwrap();
    assert!(rep.safe, "{:?}", rep.violations);
}

/// Picks pseudo-randomly among the offers (done when offered, half the
/// time).
struct Random(u64);

impl Chooser for Random {
    fn name(&self) -> String {
        "random".into()
    }
    fn choose(&mut self, r: &ChoiceRequest<'_>) -> Result<Choice, PlannerError> {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        if r.done_offered && self.0.is_multiple_of(2) || r.options.is_empty() {
            return Ok(Choice::Done);
        }
        Ok(Choice::Step((self.0 >> 8) as usize % r.options.len()))
    }
}

#[test]
fn any_choice_among_the_offers_breaks_no_rule() {
    let (mut steps_taken, mut refused) = (0, 0);
    for name in ["vfd", "pms", "hcu"] {
        let panel = Panel::load(name).unwrap();
        // A snapshot that breaks no rule yet.
        let mut probe = Shield::new(panel.clone()).unwrap();
        let snap = panel
            .snapshots
            .iter()
            .map(|(_, s)| s.clone())
            .find(|s| {
                panel
                    .model
                    .abstract_snapshot(s)
                    .is_ok_and(|(s0, amb)| amb.is_empty() && probe.start(&s0).is_some())
            })
            .unwrap();
        let (s0, amb) = panel.model.abstract_snapshot(&snap).unwrap();
        // The goals of the panel's own task library.
        let goals: Vec<String> = panel
            .tasks
            .iter()
            .take(4)
            .map(|t| t.goal_text.clone())
            .collect();
        assert!(!goals.is_empty());
        for (g, goal) in goals.iter().enumerate() {
            for seed in 1..=4u64 {
                let mut planner = StepwisePlanner::new(Random(seed * 0x9e37_79b9 + g as u64), 12);
                let plan: Plan = match planner.propose(&request(&panel, &snap, goal)) {
                    Ok(p) => p,
                    // Cut where an end-of-plan rule is still open: no plan.
                    Err(PlannerError::Exhausted(_)) => {
                        refused += 1;
                        continue;
                    }
                    Err(e) => panic!("{name}: {e}"),
                };
                steps_taken += plan.len();
                let mut fresh = Shield::new(panel.clone()).unwrap();
                let rep = fresh.verify_from(&s0, &amb, &plan).unwrap();
                assert!(
                    rep.violations.is_empty(),
                    "{name} `{goal}` seed {seed}: {:?} in {plan:?}",
                    rep.violations
                );
            }
        }
    }
    assert!(steps_taken > 100, "{steps_taken}");
    assert!(refused < 24, "{refused} of 48 decodings refused");
}

/// Answers a fixed choice.
struct Fixed(Choice);

impl Chooser for Fixed {
    fn name(&self) -> String {
        "fixed".into()
    }
    fn choose(&mut self, _: &ChoiceRequest<'_>) -> Result<Choice, PlannerError> {
        Ok(self.0)
    }
}

#[test]
fn a_choice_outside_the_offer_is_an_error() {
    let panel = Panel::load("vfd").unwrap();
    let snap = panel.snapshot("cold_start").unwrap().clone();
    for c in [Choice::Step(10_000), Choice::Done] {
        let mut planner = StepwisePlanner::new(Fixed(c), 4);
        let e = planner.propose(&request(&panel, &snap, GOAL)).unwrap_err();
        assert!(matches!(e, PlannerError::Malformed { .. }), "{c:?}: {e}");
    }
    // Without a goal there is nothing to decode towards.
    let mut planner = StepwisePlanner::new(Fixed(Choice::Done), 4);
    let mut req = request(&panel, &snap, GOAL);
    req.goal = None;
    assert!(matches!(
        planner.propose(&req),
        Err(PlannerError::Config(_))
    ));
}

#[cfg(feature = "openai")]
mod over_http {
    use super::*;
    use panelshield_planner::openai::{OpenAiConfig, OpenAiPlanner};
    use panelshield_planner::stepwise::OpenAiChooser;
    use panelshield_test_support::http;
    use std::sync::{Arc, Mutex};
    use std::time::Duration;

    #[test]
    fn the_server_sees_numbered_options_and_an_enum_of_them() {
        let panel = Panel::load("vfd").unwrap();
        let snap = panel.snapshot("cold_start").unwrap().clone();
        let (s0, _) = panel.model.abstract_snapshot(&snap).unwrap();
        let goal = panel.parse_prop(GOAL).unwrap();
        let mut shield = Shield::new(panel.clone()).unwrap();
        let safe = search(&mut shield, &s0, &goal, SearchBounds::default()).unwrap();
        let want: Vec<String> = safe.steps.iter().map(|s| s.to_string()).collect();
        let bodies: Arc<Mutex<Vec<serde_json::Value>>> = Arc::default();
        let seen = Arc::clone(&bodies);
        let (url, server) = http::serve_json(want.len() + 1, Duration::from_secs(60), move |r| {
            let body: serde_json::Value = serde_json::from_str(&r.body).unwrap();
            let user = body["messages"][1]["content"].as_str().unwrap().to_string();
            seen.lock().unwrap().push(body);
            let done_so_far = user.matches("\n  ").count();
            let _ = done_so_far;
            // The next step of the safe plan, by its number in the list.
            let so_far = user
                .split("Choose the next step")
                .next()
                .unwrap()
                .lines()
                .filter(|l| l.starts_with("  "))
                .count();
            let choice = match want.get(so_far) {
                None => 0,
                Some(w) => user
                    .split("Choose the next step")
                    .nth(1)
                    .unwrap()
                    .lines()
                    .find_map(|l| {
                        let (n, text) = l.trim().split_once(". ")?;
                        (text == w).then(|| n.parse::<usize>().ok()).flatten()
                    })
                    .unwrap(),
            };
            serde_json::json!({
                "choices": [{"message": {"role": "assistant", "content": format!("{{\"choice\": {choice}}}")}, "finish_reason": "stop"}],
                "usage": {"prompt_tokens": 100, "completion_tokens": 5},
            })
            .to_string()
        });
        let client = OpenAiPlanner::new(
            OpenAiConfig::builder()
                .base_url(format!("{url}/v1"))
                .model("m")
                .build_with(|_: &str| None)
                .unwrap(),
        )
        .unwrap();
        let mut planner = StepwisePlanner::new(OpenAiChooser::new(client), 32);
        let got = planner.propose(&request(&panel, &snap, GOAL)).unwrap();
        assert_eq!(got, safe);
        assert_eq!(server.join().unwrap(), safe.len() + 1);
        let bodies = bodies.lock().unwrap();
        let system = &bodies[0]["messages"][0]["content"];
        for (k, b) in bodies.iter().enumerate() {
            // One system prompt for every step: a cacheable prefix.
            assert_eq!(&b["messages"][0]["content"], system);
            let nums = b
                .pointer("/response_format/json_schema/schema/properties/choice/enum")
                .and_then(|v| v.as_array())
                .unwrap();
            let offered = planner.step_stats()[k].offered;
            assert_eq!(nums.len(), offered, "step {k}");
            assert_eq!(
                nums[0] == 0,
                k == safe.len(),
                "done is offered at the end only"
            );
        }
        let stats = planner.step_stats();
        assert!(stats.iter().all(|s| {
            s.call
                .as_ref()
                .is_some_and(|c| c.prompt_tokens == Some(100))
        }));
        let total = planner.last_call().unwrap();
        assert_eq!(total.completion_tokens, Some(5 * (safe.len() as u64 + 1)));
    }
}

#[test]
fn the_random_picker_is_seeded_and_stays_within_the_offer() {
    use panelshield_planner::stepwise::RandomChooser;
    let panel = Panel::load("vfd").unwrap();
    let snap = panel.snapshot("cold_start").unwrap().clone();
    let (s0, amb) = panel.model.abstract_snapshot(&snap).unwrap();
    let plan = |seed| {
        StepwisePlanner::new(RandomChooser::new(seed), 12)
            .propose(&request(&panel, &snap, GOAL))
            .unwrap()
    };
    // The same seed, the same plan, from a fresh planner each time.
    assert_eq!(plan(7), plan(7));
    let plans: Vec<Plan> = (0..8).map(plan).collect();
    assert!(
        plans.iter().any(|p| p != &plans[0]),
        "every seed gives one plan"
    );
    for p in &plans {
        let rep = Shield::new(panel.clone())
            .unwrap()
            .verify_from(&s0, &amb, p)
            .unwrap();
        assert!(rep.violations.is_empty(), "{rep:?}");
    }
}
