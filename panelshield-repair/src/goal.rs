//! The goal counterexample: why a safe plan misses its goal, and the
//! shortest safe completion that reaches it.
//!
//! When a plan passes both checks but the goal does not hold when it ends,
//! [`GoalCounterexample::new`] names every conjunct of the goal (its
//! top-level `&`s) that is false or unknown in the final state, with the
//! values of the variables it reads, and proposes a completion: the
//! shortest safe continuation the symbolic search finds from the plan's
//! final checked prefix, as an [`Edit::Insert`] at the end. The completed
//! plan is verified by the full shield (and the goal re-evaluated on its
//! run) before the edit is reported as fixing the plan, so
//! `effect = fixes` means exactly that: safe and goal reached.
//!
//! Text and JSON have Ω's shape (see the crate docs), with
//! `"tag": "goal"`, `idx` the final state, `rule` the goal text, a
//! `cause` whose kind is `goal_not_reached`, and the same `edit` object;
//! `conjuncts` lists the failing conjuncts.

use std::collections::BTreeMap;
use std::fmt::Write;

use panelshield_ir::{
    Ambiguity, Panel, Plan, Prop, PropAst, Tri, Value, parse_prop as parse_prop_ast,
};
use serde::{Deserialize, Serialize};

use crate::edit::Edit;
use crate::omega::{EditEffect, EditProposal};
use crate::search::{SearchBounds, search_extension};
use crate::shield::Shield;

/// The truth of a goal conjunct in the final state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConjunctValue {
    /// It holds.
    True,
    /// It does not hold.
    False,
    /// It depends on an unknown value (never counted as holding).
    Unknown,
}

impl From<Tri> for ConjunctValue {
    fn from(t: Tri) -> ConjunctValue {
        match t {
            Tri::True => ConjunctValue::True,
            Tri::False => ConjunctValue::False,
            Tri::Unknown => ConjunctValue::Unknown,
        }
    }
}

/// One conjunct of the goal that does not hold at the end of the plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Conjunct {
    /// The conjunct, printed from the goal's syntax tree.
    pub text: String,
    /// `false` or `unknown`.
    pub value: ConjunctValue,
    /// The variables it reads and their values in the final state
    /// (`?` for unknown), by name.
    pub values: BTreeMap<String, String>,
}

/// The `cause` field of a goal counterexample (Ω's cause shape).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GoalCause {
    /// Always `goal_not_reached`.
    pub kind: String,
    /// One sentence: which conjuncts fail, with their values.
    pub sentence: String,
    /// The failing conjuncts' texts, by position (`"0"`, `"1"`, …).
    pub fields: BTreeMap<String, String>,
}

/// Why a safe plan misses its goal, and a verified completion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GoalCounterexample {
    /// Always `goal`.
    pub tag: String,
    /// The final state's index (the plan's length).
    pub idx: usize,
    /// The goal text.
    pub rule: String,
    /// The cause (Ω's shape).
    pub cause: GoalCause,
    /// The conjuncts that are false or unknown at the end.
    pub conjuncts: Vec<Conjunct>,
    /// The completion: an insertion at the end, verified by the full
    /// shield, or `none_found`.
    pub edit: EditProposal,
}

/// Print a parsed proposition so that it parses back to the same tree.
fn print_ast(p: &PropAst, out: &mut String) {
    let paren = |q: &PropAst, out: &mut String| {
        if matches!(q, PropAst::Atom(_) | PropAst::Const(_) | PropAst::Not(_)) {
            print_ast(q, out);
        } else {
            out.push('(');
            print_ast(q, out);
            out.push(')');
        }
    };
    match p {
        PropAst::Const(b) => out.push_str(if *b { "true" } else { "false" }),
        PropAst::Atom(a) => {
            out.push_str(&a.name);
            if let Some((op, lit)) = &a.cmp {
                let _ = write!(out, " {} {lit}", op.symbol());
            }
        }
        PropAst::Not(q) => {
            out.push('!');
            paren(q, out);
        }
        PropAst::And(ps) | PropAst::Or(ps) => {
            let op = if matches!(p, PropAst::And(_)) {
                " & "
            } else {
                " | "
            };
            for (i, q) in ps.iter().enumerate() {
                if i > 0 {
                    out.push_str(op);
                }
                paren(q, out);
            }
        }
        PropAst::Implies(a, b) => {
            paren(a, out);
            out.push_str(" -> ");
            paren(b, out);
        }
        PropAst::Iff(a, b) => {
            paren(a, out);
            out.push_str(" <-> ");
            paren(b, out);
        }
    }
}

/// The top-level conjuncts of a goal text, printed one by one; the whole
/// text when it is not a conjunction (or does not parse).
pub fn conjuncts_of(goal: &str) -> Vec<String> {
    fn flatten<'a>(p: &'a PropAst, out: &mut Vec<&'a PropAst>) {
        match p {
            PropAst::And(ps) => ps.iter().for_each(|q| flatten(q, out)),
            _ => out.push(p),
        }
    }
    match parse_prop_ast(goal) {
        Ok(ast) => {
            let mut parts = Vec::new();
            flatten(&ast, &mut parts);
            parts
                .into_iter()
                .map(|q| {
                    let mut s = String::new();
                    print_ast(q, &mut s);
                    s
                })
                .collect()
        }
        Err(_) => vec![goal.trim().to_string()],
    }
}

fn failing_conjuncts(panel: &Panel, goal: &str, state: &[Value]) -> Vec<Conjunct> {
    let model = &panel.model;
    let mut out = Vec::new();
    for text in conjuncts_of(goal) {
        let Ok(p) = panel.parse_prop(&text) else {
            continue;
        };
        let value = ConjunctValue::from(p.eval(state, None, model.derived()));
        if value == ConjunctValue::True {
            continue;
        }
        let mut vars = Vec::new();
        p.vars(model.derived(), &mut vars);
        let values = vars
            .into_iter()
            .map(|v| {
                let var = model.var(v);
                (var.name.clone(), var.show(state[v.index()]))
            })
            .collect();
        out.push(Conjunct {
            text,
            value,
            values,
        });
    }
    out
}

impl GoalCounterexample {
    /// The goal counterexample of a plan that `shield` passed but after
    /// which `goal` (the compiled `goal_text`) does not hold. `None` when
    /// the plan does not simulate, is not safe, or reaches the goal.
    pub fn new(
        shield: &mut Shield,
        s0: &[Value],
        ambiguous: &[Ambiguity],
        plan: &Plan,
        goal_text: &str,
        goal: &Prop,
        bounds: SearchBounds,
    ) -> Option<GoalCounterexample> {
        let model = shield.panel().model.clone();
        let run = model.simulate(s0, plan).ok()?;
        if model.eval_in_run(goal, &run, run.len()) == Tri::True {
            return None;
        }
        let last = run.state(run.len()).to_vec();
        let mut conjuncts = failing_conjuncts(shield.panel(), goal_text, &last);
        if conjuncts.is_empty() {
            // The goal fails as a whole (e.g. through a derived atom that
            // reads the last step): report it as one conjunct.
            let mut vars = Vec::new();
            goal.vars(model.derived(), &mut vars);
            conjuncts.push(Conjunct {
                text: goal_text.trim().to_string(),
                value: ConjunctValue::from(model.eval_in_run(goal, &run, run.len())),
                values: vars
                    .into_iter()
                    .map(|v| {
                        let var = model.var(v);
                        (var.name.clone(), var.show(last[v.index()]))
                    })
                    .collect(),
            });
        }
        let edit = completion(shield, s0, ambiguous, plan, goal, bounds);
        let described: Vec<String> = conjuncts
            .iter()
            .map(|c| {
                let vals = c
                    .values
                    .iter()
                    .map(|(k, v)| format!("{k} = {v}"))
                    .collect::<Vec<_>>()
                    .join(", ");
                let what = match c.value {
                    ConjunctValue::Unknown => "unknown",
                    _ => "false",
                };
                if vals.is_empty() {
                    format!("`{}` is {what}", c.text)
                } else {
                    format!("`{}` is {what} ({vals})", c.text)
                }
            })
            .collect();
        let sentence = format!(
            "The goal does not hold after the last step: {}.",
            described.join("; ")
        );
        let fields = conjuncts
            .iter()
            .enumerate()
            .map(|(i, c)| (i.to_string(), c.text.clone()))
            .collect();
        Some(GoalCounterexample {
            tag: "goal".into(),
            idx: plan.steps.len(),
            rule: goal_text.trim().to_string(),
            cause: GoalCause {
                kind: "goal_not_reached".into(),
                sentence,
                fields,
            },
            conjuncts,
            edit,
        })
    }

    /// The stable JSON form (Ω's shape with `"tag": "goal"`).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    /// The compact text block for an LLM prompt.
    pub fn to_prompt(&self) -> String {
        format!(
            "The plan is safe, but it does not reach the goal `{}`. {}\nSuggested edit: {}",
            self.rule, self.cause.sentence, self.edit.text
        )
    }

    /// The completion, when the shield verified that it makes the plan
    /// safe and reach the goal.
    pub fn verified_completion(&self) -> Option<&Edit> {
        match self.edit.effect {
            EditEffect::Fixes => self.edit.edit.as_ref(),
            _ => None,
        }
    }
}

/// The shortest safe completion of `plan` towards `goal`, checked.
fn completion(
    shield: &mut Shield,
    s0: &[Value],
    ambiguous: &[Ambiguity],
    plan: &Plan,
    goal: &Prop,
    bounds: SearchBounds,
) -> EditProposal {
    let none = |text: String, checked: usize| EditProposal {
        edit: None,
        size: 0,
        effect: EditEffect::NoneFound,
        text,
        candidates_checked: checked,
        search: None,
    };
    let model = shield.panel().model.clone();
    let Some(mut prefix) = shield.start(s0) else {
        return none(
            "No completion: the initial state already violates the rule base.".into(),
            0,
        );
    };
    for step in &plan.steps {
        let Ok(r) = model.resolve_step(step) else {
            return none(
                "No completion: the plan has a step the panel does not know.".into(),
                0,
            );
        };
        match shield.extend(&prefix, &r) {
            Some(next) => prefix = next,
            None => {
                return none(
                    "No completion: the plan's prefix cannot be continued safely.".into(),
                    0,
                );
            }
        }
    }
    let extension = match search_extension(shield, prefix, goal, bounds) {
        Ok(e) => e,
        Err(e) => return none(format!("No safe completion found: {e}."), 0),
    };
    // Appended: positions are 1-based step numbers (`len + 1` is the end).
    let edit = Edit::Insert {
        at: plan.steps.len() + 1,
        steps: extension.steps.clone(),
    };
    let Some(completed) = edit.apply(plan) else {
        return none("No completion could be applied.".into(), 1);
    };
    // Verified by the full shield and the goal re-evaluated on its run.
    let safe = shield
        .verify_from(s0, ambiguous, &completed)
        .is_ok_and(|r| r.safe);
    let reached = model
        .simulate(s0, &completed)
        .ok()
        .is_some_and(|run| model.eval_in_run(goal, &run, run.len()) == Tri::True);
    if !(safe && reached) {
        return none(
            format!(
                "No verified completion: the shortest continuation found ({}) does not pass the \
                 full check.",
                extension
                    .steps
                    .iter()
                    .map(|s| format!("`{s}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            1,
        );
    }
    EditProposal {
        size: edit.size(),
        text: format!(
            "{} The completed plan passes every rule and reaches the goal.",
            edit.describe(plan)
        ),
        edit: Some(edit),
        effect: EditEffect::Fixes,
        candidates_checked: 1,
        search: None,
    }
}
