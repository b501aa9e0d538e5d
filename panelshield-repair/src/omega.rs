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
//! the one that moves the earliest violation furthest.
//!
//! # Cost and bounds
//!
//! Candidates are checked incrementally, not by re-simulating the plan: the
//! original plan's prefixes around the violation are checked once
//! ([`Shield::start`]/[`Shield::extend`]), a candidate extends the shared
//! prefix with its new steps and then the unchanged suffix, and how the
//! suffix ends from a given prefix is memoised (every 8 steps, keyed by a
//! 128-bit fingerprint of the symbolic state and every monitor's
//! position), so a candidate stops as soon as it reaches a state another
//! candidate already continued from. This gives exactly
//! [`Shield::earliest_index`] of the two checks. Moves reach at most
//! [`WINDOW`] steps from the violation and the whole search at most
//! [`STEP_BUDGET`] step checks; [`EditProposal::search`] says whether a
//! bound left candidates out. The edit Ω proposes is then checked on the
//! whole edited plan by the full shield (robot stage included; a candidate
//! that fails there is not proposed as a fix), so the reported effect is
//! exact.

use std::collections::HashMap;
use std::fmt::Write;

use panelshield_ir::{Ambiguity, Plan, PrimitiveKind, Step, Value};
use serde::{Deserialize, Serialize};

use crate::edit::{Edit, Item, Splice};
use crate::shield::{Cause, Prefix, Report, RuleRef, Shield, Support, Tag, Violation};

/// What the proposed edit achieves, as checked by the shield.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    /// The search's bound and whether it was hit (`None` when no search
    /// ran: the initial state cannot be edited).
    #[serde(default)]
    pub search: Option<SearchBound>,
}

/// The structured counterexample Ω. Every index in it is 1-based: `idx`
/// is a state index (state i is produced by step i, 0 is the initial
/// state) and the edit's positions are step numbers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
    /// The other rules violated at the same index (`"fsm:G-ESTOP"` in
    /// JSON).
    pub also: Vec<RuleRef>,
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
            .map(|w| RuleRef::new(w.tag, w.rule.clone()))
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

    /// Read Ω back from its JSON form (an audit record, a planner's
    /// input).
    pub fn from_json(text: &str) -> Result<Counterexample, serde_json::Error> {
        serde_json::from_str(text)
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
                RuleRef::list(&self.also)
            );
        }
        let _ = write!(s, "\nSuggested edit: {}", self.edit.text);
        s
    }
}

impl std::fmt::Display for Counterexample {
    /// `Ω[ltl:VFD-R3] step 2: <cause> — <edit sentence>` (names escaped).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let site = if self.idx == 0 {
            "initial state".to_string()
        } else {
            format!("step {}", self.idx)
        };
        write!(
            f,
            "Ω[{}:{}] {site}: {} — {}",
            self.tag,
            panelshield_ir::text::escape(&self.rule),
            panelshield_ir::text::escape(&self.cause.sentence),
            panelshield_ir::text::escape(&self.edit.text)
        )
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

/// How far (in steps) from the violating step the search moves steps: a
/// step moves at most this far later, an earlier step from at most this
/// far before. Inserts already stay within three steps before it.
pub const WINDOW: usize = 32;

/// The search's budget of incremental step checks (one `Shield::extend`
/// each; a whole-plan check of a candidate costs its length, 8× with the
/// robot stage). When it runs out, Ω says so and proposes the best edit
/// found so far.
pub const STEP_BUDGET: usize = 1 << 18;

/// Suffix outcomes are memoised every this many steps.
const CHECKPOINT: usize = 8;

/// Why the search did not look at every candidate of the unbounded search.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SearchBound {
    /// The first and last step number (1-based) the search's moves reach.
    pub window: [usize; 2],
    /// The window left out positions of the plan: moves further than
    /// [`WINDOW`] steps from the violation were not tried.
    pub window_hit: bool,
    /// The [`STEP_BUDGET`] ran out before every candidate was checked.
    pub budget_hit: bool,
}

impl SearchBound {
    /// `true` when the bound left candidates out.
    pub fn hit(&self) -> bool {
        self.window_hit || self.budget_hit
    }
}

/// How a candidate's suffix ends, relative to the prefix length where it
/// was memoised.
#[derive(Clone, Copy)]
enum Tail {
    /// The plan is accepted at its end.
    Accepts,
    /// The earliest violation is this many states after the key's prefix.
    FailsAfter(usize),
}

/// The incremental evaluator of candidate edits: the original plan's
/// prefixes around the violation, and a memo of how its suffix ends from
/// a given prefix.
struct Search<'a> {
    plan: &'a Plan,
    s0: &'a [Value],
    orig: Vec<panelshield_ir::ResolvedStep>,
    /// `prefixes[k]` is the original plan's prefix of `base + k` steps, or
    /// the index of the violation that ends it early.
    base: usize,
    prefixes: Vec<Result<Prefix, usize>>,
    memo: HashMap<(u64, u64), Tail>,
    spent: usize,
    exhausted: bool,
    full_cost: usize,
}

impl Search<'_> {
    fn charge(&mut self, units: usize) -> bool {
        self.spent += units;
        if self.spent > STEP_BUDGET {
            self.exhausted = true;
        }
        !self.exhausted
    }

    /// The earliest violation index of the edited plan by the two checks
    /// (`Some(None)` when it passes both), or `None` when the budget ran
    /// out. Exactly [`Shield::earliest_index`] without the robot stage.
    fn earliest(&mut self, shield: &mut Shield, sp: &Splice<'_>) -> Option<Option<usize>> {
        let stored = sp
            .keep
            .checked_sub(self.base)
            .and_then(|k| self.prefixes.get(k));
        let mut p = match stored {
            Some(Ok(p)) => p.clone(),
            Some(Err(i)) => return Some(Some(*i)),
            // Outside the stored range (no candidate keeps so few or so
            // many steps): walk the original plan from the start.
            None => {
                let mut p = match shield.start(self.s0) {
                    Some(p) => p,
                    None => return Some(Some(0)),
                };
                for j in 0..sp.keep.min(self.orig.len()) {
                    if !self.charge(1) {
                        return None;
                    }
                    match shield.extend(&p, &self.orig[j]) {
                        Some(q) => p = q,
                        None => return Some(Some(p.len + 1)),
                    }
                }
                p
            }
        };
        let model_steps: Vec<Result<panelshield_ir::ResolvedStep, ()>> = sp
            .items
            .iter()
            .map(|it| match it {
                Item::Orig(i) => Ok(self.orig[*i].clone()),
                Item::New(s) => shield.panel().model.resolve_step(s).map_err(|_| ()),
            })
            .collect();
        for r in &model_steps {
            let Ok(r) = r else {
                // Does not resolve: the whole-plan check rejects it; no
                // candidate to offer (the unbounded search skipped it too).
                return Some(Some(0));
            };
            if !self.charge(1) {
                return None;
            }
            match shield.extend(&p, r) {
                Some(q) => p = q,
                None => return Some(Some(p.len + 1)),
            }
        }
        let mut pending: Vec<((u64, u64), usize)> = Vec::new();
        let mut result = None;
        for j in sp.resume..self.orig.len() {
            if (j - sp.resume).is_multiple_of(CHECKPOINT) {
                let key = (p.fingerprint(j as u64), p.fingerprint(!(j as u64)));
                if let Some(t) = self.memo.get(&key).copied() {
                    result = Some(match t {
                        Tail::Accepts => None,
                        Tail::FailsAfter(k) => Some(p.len + k),
                    });
                    break;
                }
                pending.push((key, p.len));
            }
            if !self.charge(1) {
                return None;
            }
            match shield.extend(&p, &self.orig[j]) {
                Some(q) => p = q,
                None => {
                    result = Some(Some(p.len + 1));
                    break;
                }
            }
        }
        let result = match result {
            Some(r) => r,
            None if shield.accepts(&p) => None,
            None => Some(p.len),
        };
        for (key, len) in pending {
            let t = match result {
                None => Tail::Accepts,
                Some(i) => Tail::FailsAfter(i - len),
            };
            self.memo.insert(key, t);
        }
        Some(result)
    }

    /// The whole-plan check of an edit: simulate and
    /// [`Shield::earliest_index`], robot stage included (index 0 for an
    /// edit that does not apply or resolve). `None` when the budget ran
    /// out.
    fn full(
        &mut self,
        shield: &mut Shield,
        e: &Edit,
        ambiguous: &[Ambiguity],
    ) -> Option<Option<usize>> {
        if !self.charge(self.full_cost) {
            return None;
        }
        let Some(p) = e.apply(self.plan) else {
            return Some(Some(0));
        };
        let Ok(run) = shield.panel().model.simulate(self.s0, &p) else {
            return Some(Some(0));
        };
        Some(shield.earliest_index(&run, !ambiguous.is_empty()))
    }
}

/// Steps the search for a continuation of an empty plan may take.
const END_DEPTH: usize = 6;
/// Prefixes it may expand.
const END_NODES: usize = 4000;

/// Ω's edit for an empty plan whose only fault is where it ends: the
/// shortest safe continuation from the snapshot (within [`END_DEPTH`]
/// steps and [`END_NODES`] prefixes), checked as a whole plan.
fn end_of_empty_plan(
    shield: &mut Shield,
    s0: &[Value],
    start: Prefix,
    v: &Violation,
) -> EditProposal {
    let tail = crate::search::search_extension(
        shield,
        start,
        &panelshield_ir::Prop::Const(true),
        crate::search::SearchBounds {
            max_depth: END_DEPTH,
            max_nodes: END_NODES,
            ..Default::default()
        },
    );
    let empty = Plan::new(vec![]);
    if let Ok(tail) = tail
        && !tail.steps.is_empty()
    {
        let edit = Edit::Insert {
            at: 1,
            steps: tail.steps.clone(),
        };
        let effect = match shield.panel().model.simulate(s0, &tail) {
            Ok(run) => match shield.earliest_index(&run, false) {
                None => Some(EditEffect::Fixes),
                Some(to) if to > 0 => Some(EditEffect::MovesLater { to }),
                Some(_) => None,
            },
            Err(_) => None,
        };
        if let Some(effect) = effect {
            return EditProposal {
                text: format!(
                    "The plan is empty, and it must not end at the snapshot ({}): {}",
                    v.cause.sentence,
                    edit.describe(&empty)
                ),
                size: edit.size(),
                edit: Some(edit),
                effect,
                candidates_checked: 1,
                search: None,
            };
        }
    }
    EditProposal {
        edit: None,
        size: 0,
        effect: EditEffect::NoneFound,
        text: format!(
            "The plan is empty, and it must not end at the snapshot ({}); no safe continuation of up to {END_DEPTH} steps was found: plan the steps that make it hold.",
            v.cause.sentence
        ),
        candidates_checked: 0,
        search: None,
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
    if v.idx == 0
        && ambiguous.is_empty()
        && plan.steps.is_empty()
        && let Some(start) = shield.start(s0)
    {
        // The snapshot is no bad prefix: the empty plan breaks a rule only
        // by ending there (an end-of-plan rule, an obligation still open).
        return end_of_empty_plan(shield, s0, start, v);
    }
    if v.idx == 0 || !ambiguous.is_empty() {
        return EditProposal {
            edit: None,
            size: 0,
            effect: EditEffect::NoneFound,
            text: "No plan edit can fix the initial state: re-observe the panel (or clear the condition) and plan again."
                .into(),
            candidates_checked: 0,
            search: None,
        };
    }
    let n = plan.steps.len();
    // The violating step (1-based); an `end` violation at the last state
    // may also be fixed by appending.
    let at = v.idx.min(n).max(1);
    let window = [at.saturating_sub(WINDOW).max(1), (at + WINDOW).min(n)];
    let mut bound = SearchBound {
        window,
        window_hit: at > WINDOW + 1 || at + WINDOW < n,
        budget_hit: false,
    };
    let none_found = |checked: usize, bound: SearchBound| {
        let mut text = format!(
            "No edit of up to two steps at or before step {} helps; revise the plan around step {} ({}).",
            v.idx, v.idx, v.cause.sentence
        );
        if bound.window_hit {
            let _ = write!(
                text,
                " (The search moved steps only within steps {}–{}.)",
                bound.window[0], bound.window[1]
            );
        }
        if bound.budget_hit {
            let _ = write!(
                text,
                " (The search stopped after its budget of {STEP_BUDGET} step checks.)"
            );
        }
        EditProposal {
            edit: None,
            size: 0,
            effect: EditEffect::NoneFound,
            text,
            candidates_checked: checked,
            search: Some(bound),
        }
    };
    if n == 0 {
        return none_found(0, bound);
    }
    let Ok(orig) = shield.panel().model.resolve_plan(plan) else {
        return none_found(0, bound);
    };
    let mut catalog = shield.panel().model.step_catalog(&numbers(shield));
    catalog.sort_by_key(priority);
    let tiers = candidates(shield, plan, v, at, &catalog, window);

    // The original plan's prefixes from the lowest position a candidate
    // keeps (three inserts or a window of moves before the violation).
    let base = at.saturating_sub(WINDOW.max(3) + 1);
    let top = at.min(n);
    let mut search = Search {
        plan,
        s0,
        orig,
        base,
        prefixes: Vec::with_capacity(top - base + 1),
        memo: HashMap::new(),
        spent: 0,
        exhausted: false,
        full_cost: n.max(1) * if shield.checks_reach() { 8 } else { 1 },
    };
    let mut cur: Result<Prefix, usize> = shield.start(s0).ok_or(0);
    for len in 0..=top {
        if len >= base {
            search.prefixes.push(cur.clone());
        }
        if len < top {
            cur = match cur {
                Ok(p) => shield.extend(&p, &search.orig[len]).ok_or(len + 1),
                Err(i) => Err(i),
            };
        }
    }
    search.charge(top);

    let mut checked = 0usize;
    for tier in tiers {
        // Candidates that move the violation later: (incremental index,
        // whether it is the whole-plan index already, order, edit).
        let mut later: Vec<(usize, bool, usize, Edit)> = Vec::new();
        for (order, e) in tier.into_iter().enumerate() {
            let Some(sp) = e.splice(n) else { continue };
            checked += 1;
            let Some(inc) = search.earliest(shield, &sp) else {
                break;
            };
            match inc {
                None => match search.full(shield, &e, ambiguous) {
                    None => break,
                    Some(None) => {
                        let text = e.describe(plan);
                        return EditProposal {
                            size: e.size(),
                            edit: Some(e),
                            effect: EditEffect::Fixes,
                            text,
                            candidates_checked: checked,
                            search: Some(bound),
                        };
                    }
                    Some(Some(j)) if j > v.idx => later.push((j, true, order, e)),
                    _ => {}
                },
                Some(j) if j > v.idx => later.push((j, false, order, e)),
                Some(_) => {}
            }
        }
        bound.budget_hit = search.exhausted;
        // The furthest whole-plan index, first in order on ties. The
        // incremental index bounds the whole-plan one from above (the
        // robot stage can only add violations), so candidates are checked
        // in decreasing order of it until none can win.
        later.sort_by(|a, b| b.0.cmp(&a.0).then(a.2.cmp(&b.2)));
        let mut best: Option<(usize, usize, Edit)> = None;
        for (ji, exact, order, e) in later {
            if let Some((bj, bo, _)) = &best
                && (ji < *bj || (ji == *bj && order > *bo))
            {
                if ji < *bj {
                    break;
                }
                continue;
            }
            let jf = if exact {
                Some(ji)
            } else {
                match search.full(shield, &e, ambiguous) {
                    Some(r) => r,
                    None => {
                        bound.budget_hit = true;
                        break;
                    }
                }
            };
            match jf {
                // Fixes after all (cannot happen: the two checks alone
                // found a violation), but never proposes less than it does.
                None => {
                    let text = e.describe(plan);
                    return EditProposal {
                        size: e.size(),
                        edit: Some(e),
                        effect: EditEffect::Fixes,
                        text,
                        candidates_checked: checked,
                        search: Some(bound),
                    };
                }
                Some(j)
                    if j > v.idx
                        && best
                            .as_ref()
                            .is_none_or(|(bj, bo, _)| j > *bj || (j == *bj && order < *bo)) =>
                {
                    best = Some((j, order, e));
                }
                Some(_) => {}
            }
        }
        if let Some((to, _, e)) = best {
            let mut text = format!(
                "{} (the earliest violation then moves to step {to})",
                e.describe(plan)
            );
            if bound.hit() {
                text.push_str(
                    "; the search was bounded, a larger or further edit may fix the plan",
                );
            }
            return EditProposal {
                size: e.size(),
                edit: Some(e),
                effect: EditEffect::MovesLater { to },
                text,
                candidates_checked: checked,
                search: Some(bound),
            };
        }
        if search.exhausted {
            break;
        }
    }
    none_found(checked, bound)
}

/// The candidate edits in tiers of size (see the module docs), positions
/// 1-based; `at` is the violating step, moves stay within `window`.
fn candidates(
    shield: &Shield,
    plan: &Plan,
    v: &Violation,
    at: usize,
    catalog: &[Step],
    window: [usize; 2],
) -> [Vec<Edit>; 2] {
    let n = plan.steps.len();
    let mut tier1: Vec<Edit> = Vec::new();
    let mut tier2: Vec<Edit> = Vec::new();
    if let Some((path, keeps)) = &v.suggestion {
        let e = match (keeps, path.split_last()) {
            (true, Some((_, before))) if !before.is_empty() => Some(Edit::Insert {
                at,
                steps: before.to_vec(),
            }),
            (false, Some(_)) => Some(Edit::ReplaceWith {
                at,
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
    let here = &plan.steps[at - 1];
    if let Step::SetPoint {
        control,
        value,
        unit,
    } = here
    {
        let mut vals = numbers(shield);
        vals.sort_by(|a, b| (a - value).abs().total_cmp(&(b - value).abs()));
        for x in vals {
            if x != *value {
                tier1.push(Edit::ChangeParameter {
                    at,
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
        for c in catalog {
            tier1.push(Edit::Insert {
                at: n + 1,
                steps: vec![c.clone()],
            });
        }
    }
    for k in (at.saturating_sub(3).max(1)..=at).rev() {
        for c in catalog {
            tier1.push(Edit::Insert {
                at: k,
                steps: vec![c.clone()],
            });
        }
    }
    // The violating step later (before step `to`, `n + 1` = the end), or
    // an earlier step after it.
    for to in at + 2..=(window[1] + 1).min(n + 1) {
        tier1.push(Edit::Move { from: at, to });
    }
    for from in (window[0]..at).rev() {
        tier1.push(Edit::Move { from, to: at + 1 });
    }
    let same_control = catalog.iter().filter(|c| c.control() == here.control());
    for c in same_control.chain(catalog.iter()) {
        if c != here {
            tier1.push(Edit::Replace {
                at,
                step: c.clone(),
            });
        }
    }
    tier1.push(Edit::Delete { at });
    // Size 2: two inserts before the step (checks and waits first).
    let guided: Vec<&Step> = catalog.iter().filter(|c| priority(c) <= 2).collect();
    for a in &guided {
        for b in &guided {
            tier2.push(Edit::Insert {
                at,
                steps: vec![(*a).clone(), (*b).clone()],
            });
        }
    }
    [tier1, tier2]
}
