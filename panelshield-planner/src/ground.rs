//! Grounding: from an operator's instruction to a goal in the panel's own
//! vocabulary, validated — or an abstention that says why.
//!
//! Backends are tried in order and the result names the one that produced
//! the goal ([`Source`]). Built so far: the spec's task templates
//! ([`Panel::match_task`], which takes a template only when its phrases
//! cover the whole instruction). A grounder that reads the spec's
//! vocabulary and an LLM backend that chooses among its candidates are
//! not built yet; without them an instruction no template covers
//! abstains.
//!
//! Every goal is validated whichever backend produced it: it compiles
//! against the panel (names exist, comparisons fit their variables), and
//! the symbolic search reaches it from the snapshot within its bounds
//! (which also shows it satisfiable). A goal that fails either is not
//! returned; the stage abstains with the reason and the goal as a
//! rejected candidate.

use panelshield_ir::{Panel, Prop, TaskMatch, Value};
use panelshield_repair::Shield;
use panelshield_repair::search::{SearchBounds, search};
use serde::Serialize;

/// Which backend produced a goal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Source {
    /// A task template of the spec (`[[task]]`).
    Template,
}

/// A goal a backend considered.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    /// The goal, in the spec's goal syntax.
    pub goal: String,
    /// The backend.
    pub source: Source,
    /// The task template it came from, when it did.
    pub task: Option<String>,
    /// Why it was not taken.
    pub rejected: String,
}

/// A goal the stage grounded and validated.
#[derive(Clone, Debug, PartialEq)]
pub struct Grounded {
    /// The goal, in the spec's goal syntax.
    pub goal: String,
    /// It, compiled.
    pub prop: Prop,
    /// The backend that produced it.
    pub source: Source,
    /// The task template it came from, when it did.
    pub task: Option<String>,
    /// The instruction's words it came from (the template phrases found
    /// in the instruction).
    pub words: Vec<String>,
    /// Steps of the shortest safe plan that reaches it from the snapshot
    /// (0 when it already holds there and every rule accepts the empty
    /// plan).
    pub plan_steps: usize,
}

/// What grounding concluded.
#[derive(Clone, Debug, PartialEq)]
pub enum Grounding {
    /// A validated goal.
    Goal(Grounded),
    /// No goal: why, and the goals considered and not taken.
    Abstain {
        /// Why.
        reason: String,
        /// The goals considered and not taken, each with why.
        candidates: Vec<Candidate>,
    },
}

impl Grounding {
    /// The result as one JSON object, the same for the CLI and the Python
    /// package: `goal` (a string, or null when it abstains), `source`
    /// (`template`, or null), `task`, `words`, `plan_steps`, `candidates`
    /// (each `{goal, source, task, rejected}`) and `reason` (null with a
    /// goal).
    pub fn document(&self) -> serde_json::Value {
        match self {
            Grounding::Goal(x) => serde_json::json!({
                "goal": x.goal, "source": x.source, "task": x.task, "words": x.words,
                "plan_steps": x.plan_steps, "candidates": [], "reason": null,
            }),
            Grounding::Abstain { reason, candidates } => serde_json::json!({
                "goal": null, "source": null, "task": null, "words": [],
                "plan_steps": null, "candidates": candidates, "reason": reason,
            }),
        }
    }
}

/// Ground `instruction` on `shield`'s panel from the abstract state `s0`;
/// the reachability check searches within `bounds`.
pub fn ground(
    shield: &mut Shield,
    s0: &[Value],
    instruction: &str,
    bounds: SearchBounds,
) -> Grounding {
    let panel: Panel = shield.panel().clone();
    let abstain =
        |reason: String, candidates: Vec<Candidate>| Grounding::Abstain { reason, candidates };
    let candidate = |t: &panelshield_ir::Task, why: String| Candidate {
        goal: t.goal_text.clone(),
        source: Source::Template,
        task: Some(t.id.clone()),
        rejected: why,
    };
    match panel.match_task(instruction) {
        TaskMatch::Task(t) => {
            let words = t.phrases_in(instruction);
            match search(shield, s0, &t.goal, bounds) {
                Ok(plan) => Grounding::Goal(Grounded {
                    goal: t.goal_text.clone(),
                    prop: t.goal.clone(),
                    source: Source::Template,
                    task: Some(t.id.clone()),
                    words,
                    plan_steps: plan.steps.len(),
                }),
                Err(e) => {
                    let why = format!("not reachable from the snapshot: {e}");
                    abstain(
                        format!("the goal of task `{}` is {why}", t.id),
                        vec![candidate(t, why)],
                    )
                }
            }
        }
        TaskMatch::Partial { task, rest } => {
            let why = format!("its phrases do not cover \"{rest}\"");
            abstain(
                format!(
                    "task `{}` names part of the instruction, but {why}: its goal would leave that out",
                    task.id
                ),
                vec![candidate(task, why)],
            )
        }
        TaskMatch::Ambiguous(ts) => abstain(
            "task templates with different goals all fit the instruction".to_string(),
            ts.iter()
                .map(|t| candidate(t, "another template with another goal fits too".into()))
                .collect(),
        ),
        _ => abstain(
            format!(
                "no task template of panel `{}` matches the instruction, and no other grounder is built yet; give the goal explicitly",
                panel.name()
            ),
            Vec::new(),
        ),
    }
}
