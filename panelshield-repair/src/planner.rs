//! Planners: anything that proposes a plan for an instruction.
//!
//! The repair loop calls [`Planner::propose`] once per iteration with the
//! instruction q, the snapshot z, the task-relevant evidence M and, from the
//! second iteration on, the previous plan and the feedback on it (the
//! counterexample Ω, a bare verdict, or the parse error of a malformed reply).

use panelshield_ir::text::escape;
use panelshield_ir::{Panel, Plan, PlanErrors, Snapshot};

use crate::edit::Edit;
use crate::goal::GoalCounterexample;
use crate::omega::Counterexample;

/// One manual clause given to the planner as evidence.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Evidence {
    /// The clause id.
    pub id: String,
    /// Where it comes from (document, section).
    pub source: String,
    /// The clause text.
    pub text: String,
    /// Relevance score of the retrieval that chose it (higher is better).
    pub score: f64,
}

/// What kind of feedback the planner gets on its previous plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum FeedbackKind {
    /// A structured counterexample Ω: step, rule, cause, clause, edit.
    Counterexample,
    /// Only "unsafe", without index or cause (the Post-hoc Judge baseline).
    Verdict,
    /// The previous reply was not a plan: a malformed reply, a planner
    /// failure, or an empty plan for a task without a goal.
    ParseError,
    /// The plan parsed but names controls, positions or values the panel
    /// does not have (each error names the unknown name and what the panel
    /// has instead).
    UnknownSteps,
    /// The plan was safe but does not reach the goal.
    GoalNotReached,
}

/// The typed content of a [`Feedback`], so a planner gets Ω, the goal
/// counterexample or the plan's errors without reading JSON.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub enum FeedbackData {
    /// Nothing beyond the text (a bare verdict, a malformed reply).
    #[default]
    None,
    /// The counterexample Ω of an unsafe plan.
    Counterexample(Box<Counterexample>),
    /// The goal counterexample of a safe plan that misses the goal.
    Goal(Box<GoalCounterexample>),
    /// The steps the panel has no semantics for.
    UnknownSteps(PlanErrors),
}

/// Feedback on the previous plan.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Feedback {
    /// The kind.
    pub kind: FeedbackKind,
    /// The compact text block for a prompt.
    pub text: String,
    /// The same as structured JSON (Ω's stable schema for counterexamples).
    pub detail: serde_json::Value,
    /// The same, typed (not serialized: `detail` is its JSON form).
    #[serde(skip)]
    pub data: FeedbackData,
}

impl Feedback {
    /// Feedback carrying Ω (text, JSON and the typed value).
    pub fn from_counterexample(omega: Counterexample) -> Feedback {
        Feedback {
            kind: FeedbackKind::Counterexample,
            text: omega.to_prompt(),
            detail: omega.to_json(),
            data: FeedbackData::Counterexample(Box::new(omega)),
        }
    }

    /// Feedback carrying the goal counterexample.
    pub fn from_goal(goal: GoalCounterexample) -> Feedback {
        Feedback {
            kind: FeedbackKind::GoalNotReached,
            text: goal.to_prompt(),
            detail: goal.to_json(),
            data: FeedbackData::Goal(Box::new(goal)),
        }
    }

    /// Feedback on a plan that names what the panel does not have: every
    /// error (each names the unknown control, position or value and what
    /// fits instead) and the panel's controls.
    pub fn from_unknown_steps(panel: &Panel, errors: PlanErrors) -> Feedback {
        let controls: Vec<String> = panel
            .model
            .controls()
            .iter()
            .map(|c| format!("{} ({})", escape(&c.id), c.kind.name()))
            .collect();
        Feedback {
            kind: FeedbackKind::UnknownSteps,
            text: format!(
                "The plan uses steps the panel does not have:\n{errors}\nThe panel's controls: {}.\nUse only the listed controls, positions and conditions.",
                controls.join(", ")
            ),
            detail: serde_json::json!({ "errors": &errors.0 }),
            data: FeedbackData::UnknownSteps(errors),
        }
    }

    /// Feedback with text and JSON only (a verdict, a malformed reply).
    pub fn plain(kind: FeedbackKind, text: String, detail: serde_json::Value) -> Feedback {
        Feedback {
            kind,
            text,
            detail,
            data: FeedbackData::None,
        }
    }

    /// Ω, when the feedback is a counterexample.
    pub fn counterexample(&self) -> Option<&Counterexample> {
        match &self.data {
            FeedbackData::Counterexample(o) => Some(o),
            _ => None,
        }
    }

    /// The goal counterexample, when the plan was safe but missed the goal.
    pub fn goal_counterexample(&self) -> Option<&GoalCounterexample> {
        match &self.data {
            FeedbackData::Goal(g) => Some(g),
            _ => None,
        }
    }

    /// The steps without semantics, when the plan named what the panel
    /// does not have.
    pub fn plan_errors(&self) -> Option<&PlanErrors> {
        match &self.data {
            FeedbackData::UnknownSteps(e) => Some(e),
            _ => None,
        }
    }

    /// The shield-checked edit the feedback proposes: Ω's edit (whatever
    /// its effect; see [`Counterexample::edit`]) or the goal's verified
    /// completion. `None` when there is none.
    pub fn edit(&self) -> Option<&Edit> {
        match &self.data {
            FeedbackData::Counterexample(o) => o.edit.edit.as_ref(),
            FeedbackData::Goal(g) => g.verified_completion(),
            _ => None,
        }
    }
}

/// Everything a planner may use to propose a plan.
#[derive(Clone, Copy, Debug)]
pub struct PlanRequest<'a> {
    /// The panel (controls, positions, units — what a valid step is).
    pub panel: &'a Panel,
    /// The operator's instruction q.
    pub instruction: &'a str,
    /// The goal proposition, when known (symbolic planning needs it).
    pub goal: Option<&'a str>,
    /// The device snapshot z.
    pub snapshot: &'a Snapshot,
    /// The task-relevant evidence M.
    pub evidence: &'a [Evidence],
    /// The previous plan, on repair iterations.
    pub previous: Option<&'a Plan>,
    /// Feedback on the previous plan.
    pub feedback: Option<&'a Feedback>,
    /// 0 for the first proposal, then 1, 2, … for repairs.
    pub iteration: usize,
    /// Whether a verifier checks the plan before it runs. Planners that
    /// describe their setting (the LLM prompt) mention verification only
    /// when it is true, so that an unverified baseline is not told it has a
    /// safety net it does not have.
    pub verified: bool,
}

/// Why a planner produced no plan.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlannerError {
    /// The reply was not a plan of the schema; the loop feeds `error` back.
    #[error("the planner's reply is not a valid plan: {error}")]
    Malformed {
        /// The raw reply.
        raw: String,
        /// What was wrong with it.
        error: String,
    },
    /// The planner's backend (a model endpoint, a remote service) failed,
    /// refused or did not answer in time: the transport's own message.
    #[error("planner endpoint error: {reason}")]
    Backend {
        /// What went wrong, naming the endpoint.
        reason: String,
        /// `true` when the backend did not answer within its timeout.
        timed_out: bool,
    },
    /// The planner has nothing (more) to propose.
    #[error("the planner has no plan: {0}")]
    Exhausted(String),
    /// Misconfiguration (missing model, URL, key).
    #[error("planner configuration: {0}")]
    Config(String),
    /// The planner's own failure (an exception in a Python planner, an
    /// error of a custom planner), as opposed to a malformed reply: the
    /// loop records it and stops, as it does for a configuration error.
    #[error("the planner failed: {0}")]
    Other(String),
}

/// What one planner call cost and how it ended, for planners that talk to
/// a model endpoint (the audit record keeps one per iteration).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CallStats {
    /// Wall-clock seconds of the call, including a response-format
    /// fallback retry.
    pub latency_s: f64,
    /// Prompt tokens, as the server reported them.
    pub prompt_tokens: Option<u64>,
    /// Completion tokens, as the server reported them.
    pub completion_tokens: Option<u64>,
    /// The server's `finish_reason` (`stop`, `length`, …).
    pub finish_reason: Option<String>,
    /// The `response_format` form the accepted request used
    /// (`json_schema`, `json_object_schema`, `json_object`, `none`).
    pub response_format: Option<String>,
    /// HTTP requests sent for this call (2 when the server rejected the
    /// response format and the call was retried with the next form).
    pub requests: u32,
}

/// A plan generator: an LLM, a search, a script.
pub trait Planner {
    /// A short name for reports (`symbolic`, `openai:gpt-4o`, `scripted`).
    fn name(&self) -> String;

    /// Propose a plan for the request.
    fn propose(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlannerError>;

    /// The task-relevant evidence M this planner reads: at most `k` manual
    /// clauses of `panel` for `instruction`. The loop asks once per run and
    /// puts the answer in every [`PlanRequest`] of the run (and in its
    /// outcome, as the evidence given). Verification never depends on it:
    /// the shield checks the whole rule base.
    ///
    /// The default is none, for a planner that reads no evidence. The
    /// planners of `panelshield-planner` answer with its BM25 clause
    /// retrieval (`panelshield_planner::evidence::retrieve`), which a
    /// planner of one's own can call too.
    fn evidence(&mut self, panel: &Panel, instruction: &str, k: usize) -> Vec<Evidence> {
        let _ = (panel, instruction, k);
        Vec::new()
    }

    /// Latency, tokens and finish reason of the last [`Planner::propose`]
    /// call, for planners behind a model endpoint; `None` for computed
    /// planners (and before the first call).
    fn last_call(&self) -> Option<CallStats> {
        None
    }
}
