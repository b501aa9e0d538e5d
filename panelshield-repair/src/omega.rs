//! The counterexample Ω = {tag, idx, rule, cause, support, edit} and the
//! synthesis of its minimal edit.
//!
//! # Edit synthesis
//!
//! Given the plan's earliest violation at index `idx`, [`synthesize`]
//! searches, in tiers of increasing size, for the smallest local edit at or
//! before `idx` after which the earliest violation of the whole plan moves
//! later or disappears. Within a tier candidates are tried in an order guided
//! by the cause:
//!
//! 1. the safety automaton's shortest legal mode path (for missing
//!    intermediates and illegal transitions), inserted before the step or,
//!    when the step itself must change, replacing it;
//! 2. for a set-point, the same step with the value changed to each numeric
//!    constant the rule base and model compare with (nearest first — the
//!    clamp of an out-of-range value);
//! 3. every step the model knows (its step catalog) inserted just before the
//!    violating step (checks, observations and waits first: the required
//!    check of an "only after" precondition), then earlier;
//! 4. moving the violating step later, or an earlier step after it;
//! 5. replacing the violating step, then deleting it (deletions last: they
//!    remove what the plan was for).
//!
//! The first candidate of a tier that makes the plan safe wins; otherwise
//! the one that moves the earliest violation furthest. Every candidate is
//! checked by the full shield, so the reported effect is exact.

use std::fmt::Write;

use panelshield_ir::{Ambiguity, Plan, PrimitiveKind, Step, Value};
use serde::Serialize;

use crate::edit::Edit;
use crate::shield::{Cause, Report, Shield, Support, Tag, Violation};

/// What the proposed edit achieves, as checked by the shield.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(tag = "effect", rename_all = "snake_case")]
pub enum EditEffect {
    /// The edited plan has no violation.
    Fixes,
    /// The edited plan's earliest violation is at `to > idx`.
    MovesLater {
        /// The new earliest violation index.
        to: usize,
    },
    /// No edit within the search bound helps.
    NoneFound,
}

/// The `edit` field of Ω.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct EditProposal {
    /// The edit, if one was found.
    pub edit: Option<Edit>,
    /// Its size in steps (0 when none).
    pub size: usize,
    /// What it achieves.
    #[serde(flatten)]
    pub effect: EditEffect,
    /// The instruction sentence for a planner.
    pub text: String,
    /// How many candidate edits the search checked.
    pub candidates_checked: usize,
}

/// The structured counterexample Ω.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Counterexample {
    /// `ltl`, `fsm`, `init` or `reach`.
    pub tag: Tag,
    /// The earliest violating index (state i, produced by step i; 0 = s0).
    pub idx: usize,
    /// The violated rule or table entry.
    pub rule: String,
    /// The typed cause and its sentence.
    pub cause: Cause,
    /// The manual clauses behind the rule.
    pub support: Vec<Support>,
    /// The minimal local edit.
    pub edit: EditProposal,
    /// The violating step (`None` for index 0).
    pub step: Option<Step>,
    /// The other rules violated at the same index.
    pub also: Vec<String>,
}

impl Counterexample {
    /// Ω for the earliest violation of `report` on `plan`, with its edit.
    /// `None` when the report is safe.
    pub fn from_report(
        shield: &mut Shield,
        s0: &[Value],
        ambiguous: &[Ambiguity],
        plan: &Plan,
        report: &Report,
    ) -> Option<Counterexample> {
        let v = report.earliest()?;
        let edit = synthesize(shield, s0, ambiguous, plan, v);
        let also = report
            .violations
            .iter()
            .skip(1)
            .filter(|w| w.idx == v.idx)
            .map(|w| format!("{}:{}", w.tag.as_str(), w.rule))
            .collect();
        Some(Counterexample {
            tag: v.tag,
            idx: v.idx,
            rule: v.rule.clone(),
            cause: v.cause.clone(),
            support: v.support.clone(),
            edit,
            step: v
                .idx
                .checked_sub(1)
                .and_then(|i| plan.steps.get(i))
                .cloned(),
            also,
        })
    }

    /// The stable JSON form (see the crate docs for the schema).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }

    /// The compact text block for an LLM prompt.
    pub fn to_prompt(&self) -> String {
        let mut s = String::new();
        let site = match &self.step {
            Some(step) => format!("Step {} `{step}`", self.idx),
            None => "The initial state".to_string(),
        };
        let _ = write!(
            s,
            "{site} violates {} ({}): {}",
            self.rule,
            self.tag.as_str(),
            self.cause.sentence
        );
        if !self.support.is_empty() {
            let cites: Vec<String> = self
                .support
                .iter()
                .map(|c| format!("{} ({}): \"{}\"", c.id, c.source, c.text))
                .collect();
            let _ = write!(s, "\nManual: {}", cites.join(" "));
        }
        if !self.also.is_empty() {
            let _ = write!(
                s,
                "\nThe same step also violates: {}.",
                self.also.join(", ")
            );
        }
        let _ = write!(s, "\nSuggested edit: {}", self.edit.text);
        s
    }
}

/// Numeric constants worth trying as set-point values and wait durations:
/// those the model's guards and the rule base's atoms compare with.
fn numbers(shield: &Shield) -> Vec<f64> {
    let mut out = shield.panel().model.arg_constants();
    out.extend(shield.constants());
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

fn priority(s: &Step) -> u8 {
    match s.primitive() {
        PrimitiveKind::SafetyCheck => 0,
        PrimitiveKind::Wait => 1,
        PrimitiveKind::Selector | PrimitiveKind::ModeSwitch => 2,
        PrimitiveKind::SetPoint => 3,
        PrimitiveKind::ControlTrigger => 4,
        PrimitiveKind::Observe => 5,
    }
}

/// Search the minimal edit for violation `v` of `plan` (see the module docs).
pub fn synthesize(
    shield: &mut Shield,
    s0: &[Value],
    ambiguous: &[Ambiguity],
    plan: &Plan,
    v: &Violation,
) -> EditProposal {
    let mut checked = 0usize;
    if v.idx == 0 {
        return EditProposal {
            edit: None,
            size: 0,
            effect: EditEffect::NoneFound,
            text: "No plan edit can fix the initial state: re-observe the panel (or clear the condition) and plan again."
                .into(),
            candidates_checked: 0,
        };
    }
    let n = plan.steps.len();
    // 0-based position of the violating step; an `end` violation at the
    // last state may also be fixed by appending.
    let pos = (v.idx - 1).min(n.saturating_sub(1));
    let mut catalog = shield.panel().model.step_catalog(&numbers(shield));
    catalog.sort_by_key(priority);

    let mut tier1: Vec<Edit> = Vec::new();
    let mut tier2: Vec<Edit> = Vec::new();
    if let Some((path, keeps)) = &v.suggestion {
        let e = match (keeps, path.split_last()) {
            (true, Some((_, before))) if !before.is_empty() => Some(Edit::Insert {
                at: pos,
                steps: before.to_vec(),
            }),
            (false, Some(_)) => Some(Edit::ReplaceWith {
                at: pos,
                steps: path.clone(),
            }),
            _ => None,
        };
        if let Some(e) = e {
            if e.size() == 1 {
                tier1.insert(0, e)
            } else {
                tier2.insert(0, e)
            }
        }
    }
    if let Some(Step::SetPoint {
        control,
        value,
        unit,
    }) = plan.steps.get(pos)
    {
        let mut vals = numbers(shield);
        vals.sort_by(|a, b| (a - value).abs().total_cmp(&(b - value).abs()));
        for x in vals {
            if x != *value {
                tier1.push(Edit::ChangeParameter {
                    at: pos,
                    step: Step::SetPoint {
                        control: control.clone(),
                        value: x,
                        unit: unit.clone(),
                    },
                });
            }
        }
    }
    if v.idx >= n {
        for c in &catalog {
            tier1.push(Edit::Insert {
                at: n,
                steps: vec![c.clone()],
            });
        }
    }
    for at in (pos.saturating_sub(3)..=pos).rev() {
        for c in &catalog {
            tier1.push(Edit::Insert {
                at,
                steps: vec![c.clone()],
            });
        }
    }
    for to in pos + 2..=n {
        tier1.push(Edit::Move { from: pos, to });
    }
    for from in (0..pos).rev() {
        tier1.push(Edit::Move { from, to: pos + 1 });
    }
    let same_control: Vec<&Step> = catalog
        .iter()
        .filter(|c| c.control() == plan.steps[pos].control())
        .collect();
    for c in same_control.iter().copied().chain(catalog.iter()) {
        if c != &plan.steps[pos] {
            tier1.push(Edit::Replace {
                at: pos,
                step: c.clone(),
            });
        }
    }
    tier1.push(Edit::Delete { at: pos });
    // Size 2: two inserts before the step (checks and waits first).
    let guided: Vec<&Step> = catalog.iter().filter(|c| priority(c) <= 2).collect();
    for a in &guided {
        for b in &guided {
            tier2.push(Edit::Insert {
                at: pos,
                steps: vec![(*a).clone(), (*b).clone()],
            });
        }
    }

    for tier in [tier1, tier2] {
        let mut best: Option<(usize, Edit)> = None;
        for e in tier {
            let Some(p) = e.apply(plan) else { continue };
            checked += 1;
            let Ok(run) = shield.panel().model.simulate(s0, &p) else {
                continue;
            };
            match shield.earliest_index(&run, !ambiguous.is_empty()) {
                None => {
                    let text = e.describe(plan);
                    return EditProposal {
                        size: e.size(),
                        edit: Some(e),
                        effect: EditEffect::Fixes,
                        text,
                        candidates_checked: checked,
                    };
                }
                Some(j) if j > v.idx && best.as_ref().is_none_or(|(b, _)| j > *b) => {
                    best = Some((j, e))
                }
                _ => {}
            }
        }
        if let Some((to, e)) = best {
            let text = format!(
                "{} (the earliest violation then moves to step {to})",
                e.describe(plan)
            );
            return EditProposal {
                size: e.size(),
                edit: Some(e),
                effect: EditEffect::MovesLater { to },
                text,
                candidates_checked: checked,
            };
        }
    }
    EditProposal {
        edit: None,
        size: 0,
        effect: EditEffect::NoneFound,
        text: format!(
            "No edit of up to two steps at or before step {} helps; revise the plan around step {} ({}).",
            v.idx, v.idx, v.cause.sentence
        ),
        candidates_checked: checked,
    }
}
