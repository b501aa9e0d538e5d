//! Planners: anything that proposes a plan for an instruction.
//!
//! The repair loop calls [`Planner::propose`] once per iteration with the
//! instruction q, the snapshot z, the task-relevant evidence M and, from the
//! second iteration on, the previous plan and the feedback on it (the
//! counterexample Ω, a bare verdict, or the parse error of a malformed reply).

use panelshield_ir::{Panel, Plan, Snapshot};

/// One manual clause given to the planner as evidence.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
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
pub enum FeedbackKind {
    /// A structured counterexample Ω: step, rule, cause, clause, edit.
    Counterexample,
    /// Only "unsafe", without index or cause (the Post-hoc Judge baseline).
    Verdict,
    /// The previous reply was not a valid plan.
    ParseError,
    /// The plan was safe but does not reach the goal.
    GoalNotReached,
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
    /// The endpoint did not answer in time.
    #[error("the planner did not answer within {seconds} s")]
    Timeout {
        /// The timeout.
        seconds: f64,
    },
    /// Transport or HTTP failure.
    #[error("planner endpoint error: {0}")]
    Http(String),
    /// The planner has nothing (more) to propose.
    #[error("the planner has no plan: {0}")]
    Exhausted(String),
    /// Misconfiguration (missing model, URL, key).
    #[error("planner configuration: {0}")]
    Config(String),
}

/// A plan generator: an LLM, a search, a script.
pub trait Planner {
    /// A short name for reports (`symbolic`, `openai:gpt-4o`, `scripted`).
    fn name(&self) -> String;

    /// Propose a plan for the request.
    fn propose(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlannerError>;
}
