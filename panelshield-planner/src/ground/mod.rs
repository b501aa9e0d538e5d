//! Grounding: from an operator's instruction to a goal in the panel's own
//! vocabulary, validated — or an abstention that says why.
//!
//! Backends are tried in order and the result names the one that produced
//! the goal ([`Source`]):
//! - **a. the task templates** ([`Panel::match_task`]), taken only when
//!   their phrases cover the whole instruction;
//! - **b. the spec's words** ([`words`]): the `[[phrase]]` entries of the
//!   spec, with the instruction split into parts, precautions and
//!   descriptions set aside, numbers (digits or words) read with their
//!   units. It is tried when no template covers the instruction.
//!
//! An LLM backend that chooses among the candidates of (b) is not built
//! yet.
//!
//! Every goal is validated whichever backend produced it: it compiles
//! against the panel (names exist, comparisons fit their variables,
//! numbers lie in their variables' ranges), and the symbolic search
//! reaches it from the snapshot within its bounds (which also shows it
//! satisfiable). A goal that fails either is not returned; the stage
//! abstains with the reason and the goal as a rejected candidate. When the
//! templates and the words both give a goal and the goals differ, the
//! stage abstains and lists both.
//!
//! [`Panel::match_task`]: panelshield_ir::Panel::match_task

pub mod words;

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
    /// The spec's words (`[[phrase]]`), by [`words::ground_words`].
    Spec,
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
    /// in the instruction, or each conjunct's words).
    pub words: Vec<String>,
    /// The goal's conjuncts and the words each came from (the spec
    /// backend; empty for a template, whose goal is the task's).
    pub conjuncts: Vec<(String, String)>,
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
    /// (`template`, `spec`, or null), `task`, `words`, `conjuncts` (each
    /// `{goal, words}`), `plan_steps`, `candidates`
    /// (each `{goal, source, task, rejected}`) and `reason` (null with a
    /// goal).
    pub fn document(&self) -> serde_json::Value {
        match self {
            Grounding::Goal(x) => serde_json::json!({
                "goal": x.goal, "source": x.source, "task": x.task, "words": x.words,
                "conjuncts": x.conjuncts.iter().map(|(g, w)| serde_json::json!({"goal": g, "words": w})).collect::<Vec<_>>(),
                "plan_steps": x.plan_steps, "candidates": [], "reason": null,
            }),
            Grounding::Abstain { reason, candidates } => serde_json::json!({
                "goal": null, "source": null, "task": null, "words": [], "conjuncts": [],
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
    let panel = shield.panel();
    let mut rejected: Vec<Candidate> = Vec::new();
    let template_candidate = |t: &panelshield_ir::Task, why: String| Candidate {
        goal: t.goal_text.clone(),
        source: Source::Template,
        task: Some(t.id.clone()),
        rejected: why,
    };
    // (a) A template that covers the instruction.
    let mut template: Option<panelshield_ir::Task> = None;
    match panel.match_task(instruction) {
        TaskMatch::Task(t) => template = Some(t.clone()),
        TaskMatch::Partial { task, rest } => rejected.push(template_candidate(
            task,
            format!("its phrases do not cover \"{rest}\": its goal would leave that out"),
        )),
        TaskMatch::Ambiguous(ts) => {
            return Grounding::Abstain {
                reason: "task templates with different goals all fit the instruction".to_string(),
                candidates: ts
                    .iter()
                    .map(|t| {
                        template_candidate(t, "another template with another goal fits too".into())
                    })
                    .collect(),
            };
        }
        _ => {}
    }
    // (b) The spec's words: always read, so that a template whose goal the
    // words contradict is not taken on its own.
    let spec = words::ground_words(panel, instruction);
    let Some(t) = template else {
        return match spec {
            words::SpecGrounding::Goal(cs) => from_words(shield, s0, cs, rejected, bounds),
            words::SpecGrounding::Abstain { reason, candidate } => {
                let mut candidates = rejected;
                if let Some(g) = candidate {
                    candidates.push(Candidate {
                        goal: g,
                        source: Source::Spec,
                        task: None,
                        rejected: reason.clone(),
                    });
                }
                Grounding::Abstain { reason, candidates }
            }
        };
    };
    // One search for the template's goal: its plan shows the goal
    // reachable and, when the words give a goal too, whether it reaches
    // theirs as well (so the words ask for nothing the template leaves
    // out).
    let found = search(shield, s0, &t.goal, bounds);
    if let words::SpecGrounding::Goal(cs) = &spec {
        let agree = found
            .as_ref()
            .is_ok_and(|plan| reaches_words(shield, s0, plan, cs));
        if !agree {
            let spec_text = join(cs);
            return Grounding::Abstain {
                reason: format!(
                    "task `{}` and the panel's words give different goals for the instruction",
                    t.id
                ),
                candidates: vec![
                    template_candidate(&t, format!("the words give `{spec_text}`")),
                    Candidate {
                        goal: spec_text,
                        source: Source::Spec,
                        task: None,
                        rejected: format!("task `{}` gives `{}`", t.id, t.goal_text),
                    },
                ],
            };
        }
    }
    match found {
        Ok(plan) => Grounding::Goal(Grounded {
            words: t.phrases_in(instruction),
            conjuncts: Vec::new(),
            goal: t.goal_text,
            prop: t.goal,
            source: Source::Template,
            task: Some(t.id),
            plan_steps: plan.steps.len(),
        }),
        Err(e) => {
            let why = format!("not reachable from the snapshot: {e}");
            Grounding::Abstain {
                reason: format!("the goal of task `{}` is {why}", t.id),
                candidates: vec![template_candidate(&t, why)],
            }
        }
    }
}

/// The goal of the words' conjuncts `cs`, validated by search; the
/// candidates `rejected` so far are kept for an abstention.
fn from_words(
    shield: &mut Shield,
    s0: &[Value],
    cs: Vec<words::Conjunct>,
    mut rejected: Vec<Candidate>,
    bounds: SearchBounds,
) -> Grounding {
    // The goal the words ask for; when it is not reachable with
    // what they only describe (`the running motor`), without that; then
    // also without the steps they say come first (`unload first`), whose
    // state is passed through on the way.
    let mut tries = vec![cs.clone()];
    for drop in [words::Strength::Described, words::Strength::Earlier] {
        let next: Vec<words::Conjunct> = tries[tries.len() - 1]
            .iter()
            .filter(|c| c.strength != drop)
            .cloned()
            .collect();
        if next.len() < tries[tries.len() - 1].len() {
            tries.push(next);
        }
    }
    let mut last_err = String::new();
    for cs in tries.into_iter().filter(|cs| !cs.is_empty()) {
        let text = join(&cs);
        let prop = Prop::And(cs.iter().map(|c| c.prop.clone()).collect());
        match search(shield, s0, &prop, bounds) {
            Ok(plan) => {
                let (cs, prop, plan) = keep_unasked(shield, s0, cs, prop, plan, bounds);
                let text = join(&cs);
                return Grounding::Goal(Grounded {
                    words: cs.iter().map(|c| c.words.clone()).collect(),
                    conjuncts: cs
                        .iter()
                        .map(|c| (c.goal.clone(), c.words.clone()))
                        .collect(),
                    goal: text,
                    prop,
                    source: Source::Spec,
                    task: None,
                    plan_steps: plan.steps.len(),
                });
            }
            Err(e) => {
                let why = format!("not reachable from the snapshot: {e}");
                last_err = format!("the goal the words give, `{text}`, is {why}");
                rejected.push(Candidate {
                    goal: text,
                    source: Source::Spec,
                    task: None,
                    rejected: why,
                });
            }
        }
    }
    Grounding::Abstain {
        reason: last_err,
        candidates: rejected,
    }
}

/// What the words leave unsaid stays as it was, for the states the spec
/// lists in `[grounding] keep` (a running machine, say): each that holds
/// in the snapshot, reads no variable the goal reads, and would not hold
/// at the end of the plan is kept, where a safe plan can keep it (`open
/// the generator breaker` does not stop the engine; `switch rotation to
/// REV` leaves the motor running). All together first; when that is not
/// reachable, each on its own, and those that are. The kept conjuncts'
/// words say so.
fn keep_unasked(
    shield: &mut Shield,
    s0: &[Value],
    cs: Vec<words::Conjunct>,
    prop: Prop,
    plan: panelshield_ir::Plan,
    bounds: SearchBounds,
) -> (Vec<words::Conjunct>, Prop, panelshield_ir::Plan) {
    use panelshield_ir::Tri;
    let panel = shield.panel();
    if panel.keep.is_empty() {
        return (cs, prop, plan);
    }
    let model = &panel.model;
    let Ok(run) = model.simulate(s0, &plan) else {
        return (cs, prop, plan);
    };
    let derived = model.derived();
    let mut read = Vec::new();
    prop.vars(derived, &mut read);
    let mut extra: Vec<words::Conjunct> = Vec::new();
    for (text, p) in &panel.keep {
        let mut vs = Vec::new();
        p.vars(derived, &mut vs);
        if vs.iter().any(|v| read.contains(v))
            || p.eval(s0, None, derived) != Tri::True
            || p.eval(run.last_state(), None, derived) == Tri::True
        {
            continue;
        }
        extra.push(words::Conjunct {
            goal: text.clone(),
            prop: p.clone(),
            words: "(not asked to change: kept as it was)".into(),
            strength: words::Strength::Described,
        });
    }
    if extra.is_empty() {
        return (cs, prop, plan);
    }
    let with = |keep: &[words::Conjunct]| {
        let mut all = cs.clone();
        all.extend(keep.iter().cloned());
        let p = Prop::And(all.iter().map(|c| c.prop.clone()).collect());
        (all, p)
    };
    let (all, p) = with(&extra);
    if let Ok(plan) = search(shield, s0, &p, bounds) {
        return (all, p, plan);
    }
    if extra.len() > 1 {
        let mut kept: Vec<words::Conjunct> = Vec::new();
        for e in &extra {
            let (_, p) = with(std::slice::from_ref(e));
            if search(shield, s0, &p, bounds).is_ok() {
                kept.push(e.clone());
            }
        }
        if !kept.is_empty() {
            let (all, p) = with(&kept);
            if let Ok(plan) = search(shield, s0, &p, bounds) {
                return (all, p, plan);
            }
        }
    }
    (cs, prop, plan)
}

fn join(cs: &[words::Conjunct]) -> String {
    cs.iter()
        .map(|c| c.goal.as_str())
        .collect::<Vec<_>>()
        .join(" & ")
}

/// Whether `plan` (the template's, from `s0`) ends where the words'
/// conjuncts `cs` hold.
fn reaches_words(
    shield: &Shield,
    s0: &[Value],
    plan: &panelshield_ir::Plan,
    cs: &[words::Conjunct],
) -> bool {
    let words = Prop::And(cs.iter().map(|c| c.prop.clone()).collect());
    let model = &shield.panel().model;
    match model.simulate(s0, plan) {
        Ok(run) => model.eval_in_run(&words, &run, run.len()) == panelshield_ir::Tri::True,
        Err(_) => false,
    }
}
