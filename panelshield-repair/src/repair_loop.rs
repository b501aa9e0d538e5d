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

use std::time::{Duration, Instant};

use panelshield_ir::{Ambiguity, Plan, Snapshot, Tri, Value};
use serde::Serialize;

use crate::edit::edit_distance;
use crate::evidence::EvidenceIndex;
use crate::omega::Counterexample;
use crate::planner::{Evidence, Feedback, FeedbackKind, PlanRequest, Planner, PlannerError};
use crate::shield::{Report, Shield, VerifyError};

/// What the loop feeds back on an unsafe plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FeedbackMode {
    /// Ω: step, rule, cause, clauses, edit (PanelShield).
    Counterexample,
    /// Only "unsafe" (the Post-hoc Judge baseline).
    Verdict,
}

/// Loop settings.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LoopConfig {
    /// Most planner calls (the first proposal counts).
    pub max_iters: usize,
    /// What feedback the planner gets.
    pub feedback: FeedbackMode,
    /// How many clauses of evidence the planner is given.
    pub evidence_k: usize,
}

impl Default for LoopConfig {
    fn default() -> LoopConfig {
        LoopConfig {
            max_iters: 8,
            feedback: FeedbackMode::Counterexample,
            evidence_k: 6,
        }
    }
}

/// The task the loop works on.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Task {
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
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Iteration {
    /// 0 for the first proposal.
    pub index: usize,
    /// The plan proposed, if the planner produced one.
    pub plan: Option<Plan>,
    /// Why there is no plan (malformed reply, timeout, undefined steps).
    pub error: Option<String>,
    /// The verification report.
    pub report: Option<Report>,
    /// The counterexample fed back.
    pub counterexample: Option<Counterexample>,
    /// Whether the goal holds at the end of the run (`None` when no goal).
    pub goal_reached: Option<bool>,
    /// Step-level Levenshtein distance to the previous plan.
    pub edit_distance: Option<usize>,
    /// Time in the planner.
    #[serde(serialize_with = "secs")]
    pub planning_time: Duration,
    /// Time verifying (and building Ω).
    #[serde(serialize_with = "secs")]
    pub verification_time: Duration,
}

fn secs<S: serde::Serializer>(d: &Duration, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(d.as_secs_f64())
}

/// The loop's verdict.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
pub enum Verdict {
    /// Both checks pass (re-verified from scratch) and the goal holds.
    Safe,
    /// No safe plan within the budget; `reason` says why.
    Rejected {
        /// Why.
        reason: String,
    },
}

/// Everything the loop did: an audit record someone can replay.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Outcome {
    /// The verdict.
    #[serde(flatten)]
    pub verdict: Verdict,
    /// The final plan: the safe one, or the last one proposed.
    pub plan: Option<Plan>,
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
    pub task: Task,
    /// The loop settings.
    pub config: LoopConfig,
}

impl Outcome {
    /// `true` for a safe verdict.
    pub fn is_safe(&self) -> bool {
        self.verdict == Verdict::Safe
    }

    /// Repair iterations: planner calls after the first.
    pub fn repairs(&self) -> usize {
        self.iterations.len().saturating_sub(1)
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
pub fn repair_loop(
    shield: &mut Shield,
    planner: &mut dyn Planner,
    task: &Task,
    config: &LoopConfig,
) -> Result<Outcome, VerifyError> {
    let (s0, ambiguous): (Vec<Value>, Vec<Ambiguity>) = shield
        .panel()
        .model
        .abstract_snapshot(&task.snapshot)
        .map_err(VerifyError::Snapshot)?;
    let goal = match &task.goal {
        Some(g) => Some(shield.panel().parse_prop(g).map_err(|e| {
            VerifyError::Plan(panelshield_ir::PlanErrors(vec![
                panelshield_ir::PlanError {
                    index: 0,
                    step: "goal".into(),
                    message: e.to_string(),
                },
            ]))
        })?),
        None => None,
    };
    let evidence = EvidenceIndex::new(shield.panel()).top(&task.instruction, config.evidence_k);
    let mut iterations: Vec<Iteration> = Vec::new();
    let mut previous: Option<Plan> = None;
    let mut feedback: Option<Feedback> = None;
    let mut verdict = Verdict::Rejected {
        reason: format!("no safe plan within {} iterations", config.max_iters),
    };
    for index in 0..config.max_iters {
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
        let proposed = match (&task.initial_plan, index) {
            (Some(p), 0) => Ok(p.clone()),
            _ => planner.propose(&req),
        };
        let planning_time = t0.elapsed();
        let mut it = Iteration {
            index,
            plan: None,
            error: None,
            report: None,
            counterexample: None,
            goal_reached: None,
            edit_distance: None,
            planning_time,
            verification_time: Duration::ZERO,
        };
        let plan = match proposed {
            Ok(p) => p,
            Err(e) => {
                let stop = matches!(e, PlannerError::Exhausted(_) | PlannerError::Config(_));
                it.error = Some(e.to_string());
                feedback = Some(Feedback {
                    kind: FeedbackKind::ParseError,
                    text: format!(
                        "Your previous reply could not be used: {e}. Reply with one JSON plan of the schema."
                    ),
                    detail: serde_json::json!({ "error": e.to_string() }),
                });
                iterations.push(it);
                if stop {
                    verdict = Verdict::Rejected {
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
                feedback = Some(Feedback {
                    kind: FeedbackKind::ParseError,
                    text: format!(
                        "The plan uses steps the panel does not have:\n{errs}\nUse only the listed controls, positions and conditions."
                    ),
                    detail: serde_json::to_value(&errs).unwrap_or_default(),
                });
            }
            // The empty plan is safe only as "the goal already holds"; with
            // no goal nothing says the task is done, so it is no plan.
            Ok(rep) if rep.safe && plan.is_empty() && goal.is_none() => {
                it.verification_time = t1.elapsed();
                it.report = Some(rep);
                it.error = Some(EMPTY_WITHOUT_GOAL.into());
                feedback = Some(Feedback {
                    kind: FeedbackKind::ParseError,
                    text: format!(
                        "{EMPTY_WITHOUT_GOAL}. Reply with one JSON plan of the schema that carries out the instruction."
                    ),
                    detail: serde_json::json!({ "error": EMPTY_WITHOUT_GOAL }),
                });
            }
            Ok(rep) if rep.safe => {
                let reached = goal_holds(shield, &goal, &s0, &plan);
                it.goal_reached = reached;
                it.verification_time = t1.elapsed();
                it.report = Some(rep);
                if reached == Some(false) {
                    feedback = Some(Feedback {
                        kind: FeedbackKind::GoalNotReached,
                        text: format!(
                            "The plan is safe but does not reach the goal `{}`. Extend it.",
                            task.goal.as_deref().unwrap_or("")
                        ),
                        detail: serde_json::json!({ "goal": task.goal }),
                    });
                } else {
                    // Re-verify from scratch with a freshly compiled shield.
                    let fresh = shield.recompiled();
                    let confirmed = fresh
                        .ok()
                        .and_then(|mut f| f.verify(&plan, &task.snapshot).ok())
                        .is_some_and(|r| r.safe);
                    if confirmed {
                        iterations.push(it);
                        return Ok(Outcome {
                            verdict: Verdict::Safe,
                            plan: Some(plan),
                            iterations,
                            evidence,
                            planner: planner.name(),
                            panel: shield.panel().name().to_string(),
                            spec_hash: shield.panel().source_hash(),
                            task: task.clone(),
                            config: config.clone(),
                        });
                    }
                    verdict = Verdict::Rejected {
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
                        let fb = omega.as_ref().map(|o| Feedback {
                            kind: FeedbackKind::Counterexample,
                            text: o.to_prompt(),
                            detail: o.to_json(),
                        });
                        it.counterexample = omega;
                        fb
                    }
                    FeedbackMode::Verdict => Some(Feedback {
                        kind: FeedbackKind::Verdict,
                        text: "The plan is unsafe. Rewrite it.".into(),
                        detail: serde_json::json!({ "safe": false }),
                    }),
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
        iterations,
        evidence,
        planner: planner.name(),
        panel: shield.panel().name().to_string(),
        spec_hash: shield.panel().source_hash(),
        task: task.clone(),
        config: config.clone(),
    })
}
