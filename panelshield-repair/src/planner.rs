//! Planners: anything that proposes a plan for an instruction.
//!
//! The repair loop calls [`Planner::propose`] once per iteration with the
//! instruction q, the snapshot z, the task-relevant evidence M and, from the
//! second iteration on, the previous plan and the feedback on it (the
//! counterexample Ω, a bare verdict, or the parse error of a malformed reply).

use panelshield_ir::{Panel, Plan, Snapshot};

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

    /// Latency, tokens and finish reason of the last [`Planner::propose`]
    /// call, for planners behind a model endpoint; `None` for computed
    /// planners (and before the first call).
    fn last_call(&self) -> Option<CallStats> {
        None
    }
}
