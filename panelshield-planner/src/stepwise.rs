//! Shield-guided step-wise decoding: the planner can only pick a step
//! that keeps the plan checkable.
//!
//! A [`StepwisePlanner`] builds a plan one step at a time. Before each
//! step the shield computes, from the checked prefix, the steps that may
//! come next ([`Shield::safe_next_steps`]: the safety automaton allows
//! them and no rule's monitor reaches a bad prefix), less those that
//! change nothing (the state and every monitor stay where they were, so
//! no continuation is won or lost: a small model otherwise repeats
//! them), plus **done** once the
//! goal holds and every rule accepts the prefix as a whole plan. A
//! [`Chooser`] (a model) sees them as a numbered list and answers with one
//! number; nothing else can be said. The loop ends at **done**, when no
//! step is offered, or at the step budget; a plan that ends where the
//! rules would not accept it as a whole (a rule about the plan's end still
//! open) is not returned ([`PlannerError::Exhausted`]).
//!
//! The plan is safe by construction with respect to each rule separately
//! (no prefix is bad, and the whole plan is accepted);
//! it is still a proposal: the repair loop's shield verifies it from
//! scratch, as every plan (whether all rules hold *together* and the goal
//! is reached is that check's).
//!
//! The [`OpenAiChooser`] (feature `openai`) asks an OpenAI-compatible
//! server with the panel's part of the prompt as a fixed prefix (the
//! server's prompt cache reuses it), a short per-step suffix, and a reply
//! schema whose only field is the number, an enum of the offered ones.
//! Tokens and latency are kept per step ([`StepwisePlanner::step_stats`]).
//!
//! ```
//! use panelshield_ir::Panel;
//! use panelshield_planner::stepwise::{Choice, ChoiceRequest, Chooser, StepwisePlanner};
//! use panelshield_repair::PlannerError;
//! use panelshield_repair::repair_loop::{self, LoopConfig, RepairTask};
//! use panelshield_repair::Shield;
//!
//! /// Done when offered, else the first of its favourite steps on offer.
//! struct Prefer(&'static [&'static str]);
//! impl Chooser for Prefer {
//!     fn name(&self) -> String { "prefer".into() }
//!     fn choose(&mut self, r: &ChoiceRequest<'_>) -> Result<Choice, PlannerError> {
//!         if r.done_offered {
//!             return Ok(Choice::Done);
//!         }
//!         let pick = self.0.iter().find_map(|w| r.options.iter().position(|o| o.to_string() == *w));
//!         Ok(Choice::Step(pick.unwrap_or(0)))
//!     }
//! }
//!
//! let panel = Panel::builtin("vfd").unwrap();
//! let task = RepairTask {
//!     instruction: "turn on main power".into(),
//!     goal: Some("main_power".into()),
//!     snapshot: panel.snapshot("cold_start").unwrap().clone(),
//!     initial_plan: None,
//! };
//! let mut shield = Shield::new(panel).unwrap();
//! // Main power on is offered only once the direction selector is at OFF.
//! let prefer = Prefer(&["mode_switch(main_switch, ON)", "selector(direction_selector, OFF)"]);
//! let mut planner = StepwisePlanner::new(prefer, 8);
//! let out = repair_loop::run(&mut shield, &mut planner, &task, &LoopConfig::default()).unwrap();
//! assert!(out.is_safe());
//! ```

use panelshield_ir::{Panel, Plan, Step, Tri};
use panelshield_repair::{CallStats, Evidence, PlanRequest, Planner, PlannerError, Shield};

/// What the chooser picks: an offered step (its index in
/// [`ChoiceRequest::options`]) or done.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choice {
    /// The option at this index.
    Step(usize),
    /// The plan is complete.
    Done,
}

/// One decision: the task, the steps so far and what may come next.
#[derive(Debug)]
pub struct ChoiceRequest<'a> {
    /// The panel.
    pub panel: &'a Panel,
    /// The operator's instruction.
    pub instruction: &'a str,
    /// The goal, in the spec's goal syntax.
    pub goal: &'a str,
    /// The steps chosen so far.
    pub so_far: &'a [Step],
    /// The steps that may come next, in catalog order (never empty: with
    /// nothing to offer the plan ends without a question).
    pub options: Vec<&'a Step>,
    /// Whether "done" may be chosen: the goal holds after `so_far` and
    /// every rule accepts it as a whole plan.
    pub done_offered: bool,
}

/// Something that picks one of the offered steps: a model behind a
/// server, or a script in tests.
pub trait Chooser {
    /// A name for reports.
    fn name(&self) -> String;
    /// Pick one option, or done (only when offered). A choice outside the
    /// offer is an error of the chooser, never taken.
    fn choose(&mut self, req: &ChoiceRequest<'_>) -> Result<Choice, PlannerError>;
    /// Tokens and latency of the last [`Chooser::choose`], when it called a
    /// model.
    fn last_call(&self) -> Option<CallStats> {
        None
    }
}

/// The cost of one step's decision.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepStats {
    /// Options offered (done included).
    pub offered: usize,
    /// The model call, when there was one.
    pub call: Option<CallStats>,
}

/// A planner that decodes plans step by step among the shield's offers.
#[derive(Debug)]
pub struct StepwisePlanner<C> {
    chooser: C,
    max_steps: usize,
    shield: Option<Shield>,
    stats: Vec<StepStats>,
    last_call: Option<CallStats>,
}

impl<C: Chooser> StepwisePlanner<C> {
    /// A planner over `chooser` that stops after `max_steps` steps.
    pub fn new(chooser: C, max_steps: usize) -> StepwisePlanner<C> {
        StepwisePlanner {
            chooser,
            max_steps,
            shield: None,
            stats: Vec::new(),
            last_call: None,
        }
    }

    /// Per-step costs of the last proposal.
    pub fn step_stats(&self) -> &[StepStats] {
        &self.stats
    }

    /// The chooser.
    pub fn chooser(&self) -> &C {
        &self.chooser
    }

    fn shield_for(&mut self, panel: &Panel) -> Result<&mut Shield, PlannerError> {
        crate::shield_for(&mut self.shield, panel)
    }
}

impl<C: Chooser> Planner for StepwisePlanner<C> {
    fn name(&self) -> String {
        format!("stepwise:{}", self.chooser.name())
    }

    fn evidence(&mut self, panel: &Panel, instruction: &str, k: usize) -> Vec<Evidence> {
        crate::evidence::retrieve(panel, instruction, k)
    }

    fn propose(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlannerError> {
        self.stats.clear();
        self.last_call = None;
        let Some(goal_text) = req.goal else {
            return Err(PlannerError::Config(
                "step-wise decoding needs the goal (ground the instruction first)".into(),
            ));
        };
        let goal = req
            .panel
            .parse_prop(goal_text)
            .map_err(|e| PlannerError::Config(format!("goal: {e}")))?;
        let (s0, _) = req
            .panel
            .model
            .abstract_snapshot(req.snapshot)
            .map_err(|e| PlannerError::Config(format!("snapshot: {e}")))?;
        let max_steps = self.max_steps;
        let shield = self.shield_for(req.panel)?;
        let catalog = shield.step_catalog(Some(&goal));
        let mut prefix = shield
            .start(&s0)
            .ok_or_else(|| PlannerError::Exhausted("the snapshot already breaks a rule".into()))?;
        let mut steps: Vec<Step> = Vec::new();
        let mut stats = Vec::new();
        let mut total: Option<CallStats> = None;
        for _ in 0..max_steps {
            let shield = self
                .shield
                .as_mut()
                .ok_or_else(|| PlannerError::Config("no shield".into()))?;
            // A step after which the state and every monitor are where
            // they were changes no future (equal keys accept the same
            // continuations): never worth offering.
            let here = prefix.key();
            let mut next = shield.safe_next_steps(&prefix, &catalog);
            next.retain(|n| n.prefix.key() != here);
            let last = steps
                .last()
                .and_then(|st| req.panel.model.resolve_step(st).ok());
            let done_offered = goal.eval(
                &prefix.state,
                last.as_ref().map(|r| &r.facts),
                req.panel.model.derived(),
            ) == Tri::True
                && shield.accepts(&prefix);
            if next.is_empty() {
                // Nothing may follow: the plan ends here (done or not;
                // the loop's verification says which).
                break;
            }
            let options: Vec<&Step> = next.iter().map(|n| &catalog[n.index].step).collect();
            let offered = options.len() + usize::from(done_offered);
            let creq = ChoiceRequest {
                panel: req.panel,
                instruction: req.instruction,
                goal: goal_text,
                so_far: &steps,
                options,
                done_offered,
            };
            let choice = self.chooser.choose(&creq);
            let call = self.chooser.last_call();
            if let Some(c) = &call {
                total = Some(add_calls(total, c));
            }
            stats.push(StepStats { offered, call });
            // The costs so far stay on record whatever the answer was.
            self.stats.clone_from(&stats);
            self.last_call.clone_from(&total);
            match choice? {
                Choice::Done if done_offered => break,
                Choice::Step(i) if i < next.len() => {
                    steps.push(catalog[next[i].index].step.clone());
                    prefix = next[i].prefix.clone();
                }
                other => {
                    return Err(PlannerError::Malformed {
                        raw: format!("{other:?}"),
                        error: format!(
                            "the choice is not among the {offered} offered (done {})",
                            if done_offered {
                                "offered"
                            } else {
                                "not offered"
                            }
                        ),
                    });
                }
            }
        }
        self.stats = stats;
        self.last_call = total;
        // Cut by the step budget (or by an empty offer) where the rules
        // would not accept the plan as a whole (an end-of-plan rule still
        // open): no plan, rather than one that breaks a rule at its end.
        let shield = self
            .shield
            .as_mut()
            .ok_or_else(|| PlannerError::Config("no shield".into()))?;
        if !shield.accepts(&prefix) {
            return Err(PlannerError::Exhausted(format!(
                "step-wise decoding stopped after {} step(s) where the rules do not accept the plan as a whole (a rule about the plan's end is still open)",
                steps.len()
            )));
        }
        Ok(Plan::new(steps))
    }

    fn last_call(&self) -> Option<CallStats> {
        self.last_call.clone()
    }
}

/// A seeded uniform-random [`Chooser`]: no model, one of the offered
/// steps (or done, when offered) with equal chances. The baseline that
/// measures what the shield's offer alone is worth. Each pick is a hash of
/// the seed, the instruction, the goal and the steps so far, so a run's
/// plan does not depend on which worker thread made it.
#[derive(Clone, Debug)]
pub struct RandomChooser {
    seed: u64,
}

impl RandomChooser {
    /// A picker with this seed.
    pub fn new(seed: u64) -> RandomChooser {
        RandomChooser { seed }
    }
}

impl Chooser for RandomChooser {
    fn name(&self) -> String {
        format!("random(seed {})", self.seed)
    }

    fn choose(&mut self, req: &ChoiceRequest<'_>) -> Result<Choice, PlannerError> {
        let mut text = format!("{}\u{1f}{}\u{1f}{}", self.seed, req.instruction, req.goal);
        for st in req.so_far {
            text.push('\u{1f}');
            text.push_str(&st.to_string());
        }
        let h = panelshield_ir::rand::fnv1a(text.as_bytes());
        // SplitMix64's finaliser spreads FNV's low bits.
        let mut z = h.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        let n = req.options.len() + usize::from(req.done_offered);
        let k = (z % n as u64) as usize;
        Ok(if k < req.options.len() {
            Choice::Step(k)
        } else {
            Choice::Done
        })
    }
}

/// The sum of two calls' costs (latency and tokens; the last finish
/// reason and response form).
fn add_calls(a: Option<CallStats>, b: &CallStats) -> CallStats {
    let Some(a) = a else {
        return b.clone();
    };
    let sum = |x: Option<u64>, y: Option<u64>| match (x, y) {
        (None, None) => None,
        (x, y) => Some(x.unwrap_or(0) + y.unwrap_or(0)),
    };
    CallStats {
        latency_s: a.latency_s + b.latency_s,
        prompt_tokens: sum(a.prompt_tokens, b.prompt_tokens),
        completion_tokens: sum(a.completion_tokens, b.completion_tokens),
        finish_reason: b.finish_reason.clone(),
        response_format: b.response_format.clone(),
        requests: a.requests + b.requests,
    }
}

#[cfg(feature = "openai")]
pub use self::openai_chooser::OpenAiChooser;

#[cfg(feature = "openai")]
mod openai_chooser {
    use super::{Choice, ChoiceRequest, Chooser};
    use crate::openai::{Message, OpenAiPlanner};
    use panelshield_repair::{CallStats, Planner, PlannerError};

    /// A [`Chooser`] that asks an OpenAI-compatible server. The system
    /// message is the planner's panel description (the same for every
    /// step of every task on the panel: a cacheable prefix); the user
    /// message holds the instruction, the goal, the steps so far and the
    /// numbered options; the reply's schema is `{"choice": N}` with `N` an
    /// enum of the offered numbers (0 is done).
    #[derive(Clone, Debug)]
    pub struct OpenAiChooser {
        client: OpenAiPlanner,
    }

    impl OpenAiChooser {
        /// A chooser over `client`'s server and settings.
        pub fn new(client: OpenAiPlanner) -> OpenAiChooser {
            OpenAiChooser { client }
        }
    }

    /// The user message of one decision (short: only what changes).
    pub(crate) fn step_prompt(req: &ChoiceRequest<'_>) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let _ = writeln!(s, "Instruction: {}", req.instruction);
        let _ = writeln!(s, "Goal: {}", req.goal);
        if req.so_far.is_empty() {
            s.push_str("Steps so far: none\n");
        } else {
            s.push_str("Steps so far:\n");
            for (i, st) in req.so_far.iter().enumerate() {
                let _ = writeln!(s, "  {}. {st}", i + 1);
            }
        }
        s.push_str("Choose the next step (every option keeps the plan safe):\n");
        if req.done_offered {
            s.push_str("  0. done (the goal holds)\n");
        }
        for (i, st) in req.options.iter().enumerate() {
            let _ = writeln!(s, "  {}. {st}", i + 1);
        }
        s.push_str("Reply with JSON {\"choice\": N}.");
        s
    }

    /// The reply schema: one integer field, an enum of the offered numbers.
    pub(crate) fn choice_schema(req: &ChoiceRequest<'_>) -> serde_json::Value {
        let mut nums: Vec<usize> = (1..=req.options.len()).collect();
        if req.done_offered {
            nums.insert(0, 0);
        }
        serde_json::json!({
            "type": "object",
            "additionalProperties": false,
            "required": ["choice"],
            "properties": {"choice": {"type": "integer", "enum": nums}},
        })
    }

    impl Chooser for OpenAiChooser {
        fn name(&self) -> String {
            self.client.name()
        }

        fn choose(&mut self, req: &ChoiceRequest<'_>) -> Result<Choice, PlannerError> {
            let messages = [
                Message::system(crate::prompt::system_prompt(req.panel)),
                Message::user(step_prompt(req)),
            ];
            let content = self
                .client
                .complete_with_schema(&messages, choice_schema(req))?;
            let bad = |error: String| PlannerError::Malformed {
                raw: content.clone(),
                error,
            };
            let v: serde_json::Value = serde_json::from_str(crate::prompt::extract_json(&content))
                .map_err(|e| bad(format!("the reply is not JSON ({e})")))?;
            let n = v
                .get("choice")
                .and_then(serde_json::Value::as_u64)
                .ok_or_else(|| bad("no integer `choice`".into()))?;
            match usize::try_from(n) {
                Ok(0) if req.done_offered => Ok(Choice::Done),
                Ok(k) if (1..=req.options.len()).contains(&k) => Ok(Choice::Step(k - 1)),
                _ => Err(bad(format!("choice {n} is not offered"))),
            }
        }

        fn last_call(&self) -> Option<CallStats> {
            self.client.last_call()
        }
    }
}
