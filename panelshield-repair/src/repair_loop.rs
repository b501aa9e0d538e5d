//! The closed loop: generate → verify → repair → re-verify.
//!
//! [`repair_loop`] asks the planner for a plan, verifies it with the shield,
//! and until both checks pass (and the goal, when given, holds at the end)
//! or the budget is spent, feeds back the counterexample Ω (or, for the
//! Post-hoc Judge baseline, only the verdict). Before a plan is called safe
//! it is verified again by a freshly compiled shield; a spent budget returns
//! the last plan as rejected, never as safe. The empty plan is safe only
//! when a goal is given and already holds; without a goal it is refused as
//! "no plan" (nothing says the task is done).
//!
//! A safe plan that misses the goal gets a [`GoalCounterexample`]: the goal
//! conjuncts that are false or unknown at the end, with their values, and
//! the shortest safe completion the symbolic search finds, verified (with
//! [`FeedbackMode::Verdict`], the Post-hoc Judge baseline, only the
//! sentence that the goal is not reached, as it gets only the verdict for
//! an unsafe plan).
//!
//! # Repair modes
//!
//! - [`RepairMode::Llm`] (the paper's method): every repair is written by
//!   the planner from the feedback.
//! - [`RepairMode::VerifiedEdit`]: when Ω carries an edit the shield has
//!   verified to make the plan safe (`effect = fixes`), or the goal
//!   counterexample a verified completion, the loop applies it itself and
//!   verifies the result like any other plan; the planner is called only
//!   when no verified edit exists. Applied edits are iterations with
//!   [`PlanSource::VerifiedEdit`] and are not planner calls; the budget
//!   counts planner calls (and at most `2 × max_iters + 1` iterations in
//!   all, so the loop always ends).

use std::time::{Duration, Instant};

use panelshield_ir::{Ambiguity, Plan, Snapshot, Tri, Value};
use serde::{Deserialize, Serialize};

use crate::edit::edit_distance;
use crate::goal::GoalCounterexample;
use crate::omega::{Counterexample, EditEffect};
use crate::planner::{
    CallStats, Evidence, Feedback, FeedbackKind, PlanRequest, Planner, PlannerError,
};
use crate::search::SearchBounds;
use crate::shield::{Report, Shield, VerifyError};
use crate::verified::{Checked, VerifiedPlan};

/// How a rejected plan is repaired.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RepairMode {
    /// The planner writes every repair from the feedback (the paper).
    #[default]
    Llm,
    /// Shield-verified edits and goal completions are applied directly;
    /// the planner is asked only when none exists.
    VerifiedEdit,
}

impl RepairMode {
    /// Parse `llm` or `edit` (also `verified-edit`).
    pub fn from_name(s: &str) -> Option<RepairMode> {
        match s.trim().to_ascii_lowercase().replace('_', "-").as_str() {
            "llm" | "planner" => Some(RepairMode::Llm),
            "edit" | "verified-edit" => Some(RepairMode::VerifiedEdit),
            _ => None,
        }
    }

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            RepairMode::Llm => "llm",
            RepairMode::VerifiedEdit => "edit",
        }
    }
}

/// Where an iteration's plan came from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanSource {
    /// A planner call.
    #[default]
    Planner,
    /// The task's initial plan (no planner call).
    Given,
    /// A shield-verified edit the loop applied (no planner call).
    VerifiedEdit,
}

/// What the loop feeds back on an unsafe plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeedbackMode {
    /// Ω: step, rule, cause, clauses, edit (PanelShield).
    Counterexample,
    /// Only "unsafe" (the Post-hoc Judge baseline).
    Verdict,
}

/// Loop settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoopConfig {
    /// Most planner calls (the first proposal counts).
    pub max_iters: usize,
    /// What feedback the planner gets.
    pub feedback: FeedbackMode,
    /// How many clauses of evidence the planner is given.
    pub evidence_k: usize,
    /// How rejected plans are repaired.
    #[serde(default)]
    pub repair: RepairMode,
}

impl Default for LoopConfig {
    fn default() -> LoopConfig {
        LoopConfig {
            max_iters: 8,
            feedback: FeedbackMode::Counterexample,
            evidence_k: 6,
            repair: RepairMode::Llm,
        }
    }
}

/// The task the loop works on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RepairTask {
    /// The operator's instruction.
    pub instruction: String,
    /// The goal proposition, if known.
    pub goal: Option<String>,
    /// The snapshot.
    pub snapshot: Snapshot,
    /// A plan to start from (someone else's plan to verify and repair);
    /// when given, the planner is called only for repairs.
    pub initial_plan: Option<Plan>,
}

/// One iteration of the loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Iteration {
    /// 0 for the first proposal.
    pub index: usize,
    /// Where the plan came from (a planner call, the given plan, or a
    /// verified edit the loop applied).
    #[serde(default)]
    pub source: PlanSource,
    /// The plan proposed, if the planner produced one.
    pub plan: Option<Plan>,
    /// Why there is no plan (malformed reply, timeout, undefined steps).
    pub error: Option<String>,
    /// The verification report.
    pub report: Option<Report>,
    /// The counterexample fed back.
    pub counterexample: Option<Counterexample>,
    /// For a safe plan that misses the goal: the failing goal conjuncts
    /// and the verified completion, fed back.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_counterexample: Option<GoalCounterexample>,
    /// Whether the goal holds at the end of the run (`None` when no goal).
    pub goal_reached: Option<bool>,
    /// Step-level Levenshtein distance to the previous plan.
    pub edit_distance: Option<usize>,
    /// Time in the planner.
    #[serde(serialize_with = "secs", deserialize_with = "from_secs")]
    pub planning_time: Duration,
    /// Time verifying (and building Ω).
    #[serde(serialize_with = "secs", deserialize_with = "from_secs")]
    pub verification_time: Duration,
    /// Latency, tokens and finish reason of the planner call, for planners
    /// behind a model endpoint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub call: Option<CallStats>,
}

fn secs<S: serde::Serializer>(d: &Duration, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(d.as_secs_f64())
}

fn from_secs<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Duration, D::Error> {
    let x = f64::deserialize(d)?;
    Duration::try_from_secs_f64(x).map_err(serde::de::Error::custom)
}

/// What the last plan of a run was, for the final message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LastPlan {
    /// No iteration produced a plan (malformed replies, planner errors).
    NoPlan,
    /// The plan uses steps or values the panel does not have.
    UnknownSteps,
    /// The plan violates a rule (or the automaton, or the reach stage).
    Unsafe,
    /// The plan is safe but the goal does not hold at its end.
    SafeGoalMissed,
    /// The plan is safe and reaches the goal (or there is no goal).
    Safe,
}

/// The loop's verdict.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
pub enum LoopVerdict {
    /// Both checks pass (re-verified from scratch) and the goal holds.
    Safe,
    /// No safe plan within the budget; `reason` says why.
    Rejected {
        /// Why.
        reason: String,
    },
}

/// Everything the loop did: an audit record someone can replay.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// The verdict.
    #[serde(flatten)]
    pub verdict: LoopVerdict,
    /// The final plan: the safe one, or the last one proposed.
    pub plan: Option<Plan>,
    /// The safe plan with its proof: built by the fresh shield's
    /// [`Shield::check`] that re-verified it (`Some` exactly when the
    /// verdict is safe in this process; an outcome read back from JSON has
    /// `None`, since a proof is not data).
    #[serde(skip)]
    pub verified: Option<VerifiedPlan>,
    /// Every iteration, in order.
    pub iterations: Vec<Iteration>,
    /// The evidence given to the planner.
    pub evidence: Vec<Evidence>,
    /// The planner's name.
    pub planner: String,
    /// The panel and its spec hash.
    pub panel: String,
    /// FNV-1a hash of the spec text.
    pub spec_hash: String,
    /// The task.
    pub task: RepairTask,
    /// The loop settings.
    pub config: LoopConfig,
}

impl Outcome {
    /// `true` for a safe verdict.
    pub fn is_safe(&self) -> bool {
        self.verdict == LoopVerdict::Safe
    }

    /// Repair iterations: iterations after the first (planner repairs
    /// and applied verified edits).
    pub fn repairs(&self) -> usize {
        self.iterations.len().saturating_sub(1)
    }

    /// Planner calls made (a given initial plan and applied verified edits
    /// are not calls).
    pub fn planner_calls(&self) -> usize {
        self.iterations
            .iter()
            .filter(|it| it.source == PlanSource::Planner)
            .count()
    }

    /// Verified edits the loop applied itself.
    pub fn applied_edits(&self) -> usize {
        self.iterations
            .iter()
            .filter(|it| it.source == PlanSource::VerifiedEdit)
            .count()
    }

    /// What the last iteration's plan was (the final message says it).
    pub fn last_plan(&self) -> LastPlan {
        let Some(it) = self.iterations.last() else {
            return LastPlan::NoPlan;
        };
        if it.plan.is_none() {
            return LastPlan::NoPlan;
        }
        match &it.report {
            None => LastPlan::UnknownSteps,
            Some(r) if !r.safe => LastPlan::Unsafe,
            Some(_) if it.goal_reached == Some(false) => LastPlan::SafeGoalMissed,
            Some(_) => LastPlan::Safe,
        }
    }

    /// One sentence on the last plan, for a rejected run's final message.
    pub fn last_plan_sentence(&self) -> String {
        match self.last_plan() {
            LastPlan::NoPlan => "No usable plan was produced.".into(),
            LastPlan::UnknownSteps => {
                "The last plan uses steps the panel does not have; it cannot be executed.".into()
            }
            LastPlan::Unsafe => "The last plan is not safe to execute.".into(),
            LastPlan::SafeGoalMissed => format!(
                "The last plan is safe but does not reach the goal `{}`.",
                self.task.goal.as_deref().unwrap_or("")
            ),
            LastPlan::Safe => "The last plan passed the checks but was not confirmed.".into(),
        }
    }
}

fn goal_holds(
    shield: &Shield,
    goal: &Option<panelshield_ir::Prop>,
    s0: &[Value],
    plan: &Plan,
) -> Option<bool> {
    let g = goal.as_ref()?;
    let run = shield.panel().model.simulate(s0, plan).ok()?;
    Some(shield.panel().model.eval_in_run(g, &run, run.len()) == Tri::True)
}

/// Why an empty plan is not accepted when the task has no goal.
const EMPTY_WITHOUT_GOAL: &str =
    "no plan: the plan is empty and the task has no goal that could already hold";

/// Run the loop (see the module docs). Bad input — a malformed snapshot or
/// goal — is an error; everything the planner does wrong is an iteration.
pub fn run(
    shield: &mut Shield,
    planner: &mut dyn Planner,
    task: &RepairTask,
    config: &LoopConfig,
) -> Result<Outcome, VerifyError> {
    let (s0, ambiguous): (Vec<Value>, Vec<Ambiguity>) = shield
        .panel()
        .model
        .abstract_snapshot(&task.snapshot)
        .map_err(VerifyError::Snapshot)?;
    let goal = match &task.goal {
        Some(g) => Some(shield.panel().parse_prop(g).map_err(VerifyError::Goal)?),
        None => None,
    };
    let evidence = planner.evidence(shield.panel(), &task.instruction, config.evidence_k);
    let mut iterations: Vec<Iteration> = Vec::new();
    let mut previous: Option<Plan> = None;
    let mut feedback: Option<Feedback> = None;
    let mut verdict = LoopVerdict::Rejected {
        reason: match &task.goal {
            Some(_) => format!(
                "no plan that is safe and reaches the goal within {} planner call(s)",
                config.max_iters
            ),
            None => format!("no safe plan within {} planner call(s)", config.max_iters),
        },
    };
    // A verified edit to apply instead of calling the planner.
    let mut pending: Option<Plan> = None;
    let mut calls = 0usize;
    let most_iterations = config.max_iters.saturating_mul(2).saturating_add(1);
    for index in 0..most_iterations {
        let given = matches!((&task.initial_plan, index), (Some(_), 0));
        if pending.is_none() && !given && calls >= config.max_iters {
            break;
        }
        let panel = shield.panel().clone();
        let req = PlanRequest {
            panel: &panel,
            instruction: &task.instruction,
            goal: task.goal.as_deref(),
            snapshot: &task.snapshot,
            evidence: &evidence,
            previous: previous.as_ref(),
            feedback: feedback.as_ref(),
            iteration: index,
            verified: true,
        };
        let t0 = Instant::now();
        let (source, proposed) = match (&task.initial_plan, index, pending.take()) {
            (Some(p), 0, _) => (PlanSource::Given, Ok(p.clone())),
            (_, _, Some(p)) => (PlanSource::VerifiedEdit, Ok(p)),
            _ => {
                calls += 1;
                (PlanSource::Planner, planner.propose(&req))
            }
        };
        let planning_time = t0.elapsed();
        let mut it = Iteration {
            index,
            source,
            plan: None,
            error: None,
            report: None,
            counterexample: None,
            goal_counterexample: None,
            goal_reached: None,
            edit_distance: None,
            planning_time,
            verification_time: Duration::ZERO,
            call: if source == PlanSource::Planner {
                planner.last_call()
            } else {
                None
            },
        };
        let plan = match proposed {
            Ok(p) => p,
            Err(e) => {
                let stop = matches!(
                    e,
                    PlannerError::Exhausted(_) | PlannerError::Config(_) | PlannerError::Other(_)
                );
                it.error = Some(e.to_string());
                feedback = Some(Feedback::plain(
                    FeedbackKind::ParseError,
                    format!(
                        "Your previous reply could not be used: {e}. Reply with one JSON plan of the schema."
                    ),
                    serde_json::json!({ "error": e.to_string() }),
                ));
                iterations.push(it);
                if stop {
                    verdict = LoopVerdict::Rejected {
                        reason: e.to_string(),
                    };
                    break;
                }
                continue;
            }
        };
        it.edit_distance = previous
            .as_ref()
            .map(|p| edit_distance(&p.steps, &plan.steps));
        it.plan = Some(plan.clone());
        let t1 = Instant::now();
        let report = shield.verify_from(&s0, &ambiguous, &plan);
        match report {
            Err(errs) => {
                it.verification_time = t1.elapsed();
                it.error = Some(errs.to_string());
                feedback = Some(Feedback::from_unknown_steps(shield.panel(), errs));
            }
            // The empty plan is safe only as "the goal already holds"; with
            // no goal nothing says the task is done, so it is no plan.
            Ok(rep) if rep.safe && plan.is_empty() && goal.is_none() => {
                it.verification_time = t1.elapsed();
                it.report = Some(rep);
                it.error = Some(EMPTY_WITHOUT_GOAL.into());
                feedback = Some(Feedback::plain(
                    FeedbackKind::ParseError,
                    format!(
                        "{EMPTY_WITHOUT_GOAL}. Reply with one JSON plan of the schema that carries out the instruction."
                    ),
                    serde_json::json!({ "error": EMPTY_WITHOUT_GOAL }),
                ));
            }
            Ok(rep) if rep.safe => {
                let reached = goal_holds(shield, &goal, &s0, &plan);
                it.goal_reached = reached;
                it.verification_time = t1.elapsed();
                it.report = Some(rep);
                if reached == Some(false) {
                    // The Post-hoc Judge gets the bare sentence, as for
                    // an unsafe plan it gets the bare verdict.
                    let gc = match (&goal, &task.goal, config.feedback) {
                        (Some(g), Some(text), FeedbackMode::Counterexample) => {
                            GoalCounterexample::new(
                                shield,
                                &s0,
                                &ambiguous,
                                &plan,
                                text,
                                g,
                                SearchBounds::default(),
                            )
                        }
                        _ => None,
                    };
                    it.verification_time = t1.elapsed();
                    feedback = Some(match &gc {
                        Some(gc) => Feedback::from_goal(gc.clone()),
                        None => Feedback::plain(
                            FeedbackKind::GoalNotReached,
                            format!(
                                "The plan is safe but does not reach the goal `{}`. Extend it.",
                                task.goal.as_deref().unwrap_or("")
                            ),
                            serde_json::json!({ "goal": task.goal }),
                        ),
                    });
                    if config.repair == RepairMode::VerifiedEdit
                        && let Some(e) = gc.as_ref().and_then(|g| g.verified_completion())
                    {
                        pending = e.apply(&plan);
                    }
                    it.goal_counterexample = gc;
                } else {
                    // Re-verify from scratch with a freshly compiled shield.
                    let fresh = shield.recompiled();
                    let confirmed = fresh
                        .ok()
                        .and_then(|mut f| f.check(&plan, &task.snapshot).ok())
                        .and_then(Checked::into_verified);
                    if let Some(verified) = confirmed {
                        iterations.push(it);
                        return Ok(Outcome {
                            verdict: LoopVerdict::Safe,
                            plan: Some(plan),
                            verified: Some(verified),
                            iterations,
                            evidence,
                            planner: planner.name(),
                            panel: shield.panel().name().to_string(),
                            spec_hash: shield.panel().source_hash(),
                            task: task.clone(),
                            config: config.clone(),
                        });
                    }
                    verdict = LoopVerdict::Rejected {
                        reason: "re-verification from scratch disagreed".into(),
                    };
                    iterations.push(it);
                    previous = Some(plan);
                    break;
                }
            }
            Ok(rep) => {
                let fb = match config.feedback {
                    FeedbackMode::Counterexample => {
                        let omega =
                            Counterexample::from_report(shield, &s0, &ambiguous, &plan, &rep);
                        let fb = omega.clone().map(Feedback::from_counterexample);
                        if config.repair == RepairMode::VerifiedEdit
                            && let Some(o) = &omega
                            && o.edit.effect == EditEffect::Fixes
                            && let Some(e) = &o.edit.edit
                        {
                            pending = e.apply(&plan);
                        }
                        it.counterexample = omega;
                        fb
                    }
                    FeedbackMode::Verdict => Some(Feedback::plain(
                        FeedbackKind::Verdict,
                        "The plan is unsafe. Rewrite it.".into(),
                        serde_json::json!({ "safe": false }),
                    )),
                };
                it.verification_time = t1.elapsed();
                it.goal_reached = goal_holds(shield, &goal, &s0, &plan);
                it.report = Some(rep);
                feedback = fb;
            }
        }
        iterations.push(it);
        previous = Some(plan);
    }
    Ok(Outcome {
        verdict,
        plan: previous,
        verified: None,
        iterations,
        evidence,
        planner: planner.name(),
        panel: shield.panel().name().to_string(),
        spec_hash: shield.panel().source_hash(),
        task: task.clone(),
        config: config.clone(),
    })
}
