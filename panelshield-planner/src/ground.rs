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

use panelshield_ir::{Prop, Snapshot, SnapshotErrors, TaskMatch, Value};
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

/// Why grounding cannot start from a snapshot.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SnapshotRefused {
    /// The snapshot does not abstract against the panel.
    #[error("malformed snapshot:\n{0}")]
    Malformed(SnapshotErrors),
    /// Observations are ambiguous: no goal is grounded on a guess.
    #[error("the snapshot is ambiguous ({0} observation(s)); grounding needs a confirmed state")]
    Ambiguous(usize),
}

/// [`ground`] from a concrete snapshot, which must abstract without
/// ambiguity (the CLI's `ground` and the Python package's `ground`).
pub fn ground_snapshot(
    shield: &mut Shield,
    snapshot: &Snapshot,
    instruction: &str,
    bounds: SearchBounds,
) -> Result<Grounding, SnapshotRefused> {
    let (s0, ambiguous) = shield
        .panel()
        .model
        .abstract_snapshot(snapshot)
        .map_err(SnapshotRefused::Malformed)?;
    if !ambiguous.is_empty() {
        return Err(SnapshotRefused::Ambiguous(ambiguous.len()));
    }
    Ok(ground(shield, &s0, instruction, bounds))
}

/// Ground `instruction` on `shield`'s panel from the abstract state `s0`;
/// the reachability check searches within `bounds`.
pub fn ground(
    shield: &mut Shield,
    s0: &[Value],
    instruction: &str,
    bounds: SearchBounds,
) -> Grounding {
    let abstain =
        |reason: String, candidates: Vec<Candidate>| Grounding::Abstain { reason, candidates };
    let candidate = |t: &panelshield_ir::Task, why: String| Candidate {
        goal: t.goal_text.clone(),
        source: Source::Template,
        task: Some(t.id.clone()),
        rejected: why,
    };
    let panel = shield.panel();
    // Only a matched task is searched for (which needs the shield
    // mutably): take that one task out of the panel's borrow.
    let t = match panel.match_task(instruction) {
        TaskMatch::Task(t) => t.clone(),
        TaskMatch::Partial { task, rest } => {
            let why = format!("its phrases do not cover \"{rest}\"");
            return abstain(
                format!(
                    "task `{}` names part of the instruction, but {why}: its goal would leave that out",
                    task.id
                ),
                vec![candidate(task, why)],
            );
        }
        TaskMatch::Ambiguous(ts) => {
            return abstain(
                "task templates with different goals all fit the instruction".to_string(),
                ts.iter()
                    .map(|t| candidate(t, "another template with another goal fits too".into()))
                    .collect(),
            );
        }
        _ => {
            return abstain(
                format!(
                    "no task template of panel `{}` matches the instruction, and no other grounder is built yet; give the goal explicitly",
                    panel.name()
                ),
                Vec::new(),
            );
        }
    };
    match search(shield, s0, &t.goal, bounds) {
        Ok(plan) => Grounding::Goal(Grounded {
            words: t.phrases_in(instruction),
            goal: t.goal_text,
            prop: t.goal,
            source: Source::Template,
            task: Some(t.id),
            plan_steps: plan.steps.len(),
        }),
        Err(e) => {
            let why = format!("not reachable from the snapshot: {e}");
            abstain(
                format!("the goal of task `{}` is {why}", t.id),
                vec![candidate(&t, why)],
            )
        }
    }
}
