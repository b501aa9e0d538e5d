//! AutoCheck(R, A): is every step of a run legal under the automaton?
//!
//! # The order of the checks
//!
//! For step j (1-based) with pre-state s_{j-1}, step η_j and post-state
//! s_j, the checker asks, in this order (the first violation of the run is
//! the first answer "no" in this order at the smallest j):
//!
//! 0. Is the mode of s_{j-1} known? If not, the ambiguity was reported
//!    where it arose (index 0 for s_0, or the step that produced it) and
//!    the step is not checked further: nothing can be certified from an
//!    unknown mode.
//! 1. **Forbid** entries of η_j's input, in file order: is the input
//!    forbidden in the mode of s_{j-1}? → [`Cause::ForbiddenInMode`].
//! 2. **Guards** of the input, in file order, evaluated in s_{j-1}: an
//!    interlock that holds → [`Cause::InterlockActive`], a permissive that
//!    does not → [`Cause::PermissiveMissing`], either unknown →
//!    [`Cause::Ambiguous`].
//! 3. **Fault reset**: in a fault state, the reset needs the fault's
//!    `cleared` condition → [`Cause::ResetWithCausePresent`] (or
//!    `Ambiguous`).
//! 4. Is the mode of s_j known? If not → [`Cause::Ambiguous`] for every
//!    unknown mode variable, and the step's remaining checks are skipped.
//! 5. **Fault exit**: leaving a fault state by anything but its reset →
//!    [`Cause::LeavesFaultWithoutReset`].
//! 6. **Transitions**, per mode variable in product order that changed:
//!    a required intermediate skipped → [`Cause::MissingIntermediate`]; an
//!    undeclared change, a change by an action no entry for it lists, or in
//!    a mode the `when` of every entry listing the action excludes →
//!    [`Cause::IllegalTransition`] (blaming the first entry that lists the
//!    action, else the first entry for the change).
//!
//! Index 0 is reserved for the initial state's preconditions: an unknown
//! mode in s_0 is reported there (whatever the plan).
//!
//! Action-level legality (may this action be taken here at all) comes
//! before outcome-level legality (is the change it caused allowed).

use std::fmt;
use std::ops::ControlFlow;

use panelshield_ir::{ResolvedStep, Run, Tri, Value, VarId};
use serde::Serialize;

use crate::automaton::{Automaton, Cell, Entry, GuardKind, Mode, NO_INPUT};
use crate::ids::{InputId, ModeId, StateId};

/// Why a step is illegal. Every variant prints as one sentence.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Cause<'a> {
    /// The action is forbidden in the current mode.
    ForbiddenInMode {
        /// The action class (as the forbid entry names it).
        action: &'a str,
        /// The mode the step was taken in.
        mode: Mode<'a>,
    },
    /// An interlock of the action holds.
    InterlockActive {
        /// The interlock, as written in the guard.
        which: &'a str,
    },
    /// A permissive of the action does not hold.
    PermissiveMissing {
        /// The permissive, as written in the guard.
        which: &'a str,
    },
    /// A mode variable skipped a required intermediate value.
    MissingIntermediate {
        /// The mode variable.
        variable: &'a str,
        /// Its value before the step.
        from: &'a str,
        /// Its value after the step.
        to: &'a str,
        /// The value it must pass through.
        via: &'a str,
    },
    /// A mode variable changed in a way the table does not allow.
    IllegalTransition {
        /// The mode variable.
        variable: &'a str,
        /// Its value before the step.
        from: &'a str,
        /// Its value after the step.
        to: &'a str,
        /// Why the change is not allowed.
        reason: Illegal<'a>,
    },
    /// The step left a fault state by something other than its reset.
    LeavesFaultWithoutReset {
        /// The fault state, as written (`drive_state == FAULT`).
        fault: &'a str,
        /// The reset action classes.
        reset: &'a str,
    },
    /// The fault reset was given while the fault's cause is still present.
    ResetWithCausePresent {
        /// The fault's `cleared` condition, which does not hold.
        cleared: &'a str,
    },
    /// A mode value or a guard is unknown: never legal.
    Ambiguous {
        /// The variable whose value is unknown (or, for a guard over a
        /// numeric interval that straddles its bound, uncertain).
        variable: &'a str,
    },
    /// The run was not built by this panel's model (its state vectors or
    /// action ids do not fit the automaton); nothing in it is approved.
    ForeignRun,
}

/// Why a mode change is illegal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "why", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Illegal<'a> {
    /// No transition entry declares this change.
    Undeclared,
    /// The change is declared, but not for this action.
    NotByThisAction {
        /// The action classes that may cause it.
        by: &'a str,
    },
    /// The change is declared, but not in this mode.
    OutsideMode {
        /// The entry's `when` condition.
        when: &'a str,
    },
}

impl Cause<'_> {
    /// The snake_case name of the variant (as in the JSON `kind`).
    pub fn kind(&self) -> &'static str {
        match self {
            Cause::ForbiddenInMode { .. } => "forbidden_in_mode",
            Cause::InterlockActive { .. } => "interlock_active",
            Cause::PermissiveMissing { .. } => "permissive_missing",
            Cause::MissingIntermediate { .. } => "missing_intermediate",
            Cause::IllegalTransition { .. } => "illegal_transition",
            Cause::LeavesFaultWithoutReset { .. } => "leaves_fault_without_reset",
            Cause::ResetWithCausePresent { .. } => "reset_with_cause_present",
            Cause::Ambiguous { .. } => "ambiguous",
            Cause::ForeignRun => "foreign_run",
        }
    }
}

impl fmt::Display for Cause<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Cause::ForbiddenInMode { action, mode } => {
                write!(f, "action `{action}` is forbidden in mode ({mode})")
            }
            Cause::InterlockActive { which } => {
                write!(
                    f,
                    "the interlock `{which}` is active, so the action is forbidden"
                )
            }
            Cause::PermissiveMissing { which } => {
                write!(
                    f,
                    "the permissive `{which}` does not hold, so the action is not allowed"
                )
            }
            Cause::MissingIntermediate {
                variable,
                from,
                to,
                via,
            } => write!(
                f,
                "`{variable}` goes {from} → {to} directly; it must pass through {via} first (missing intermediate mode)"
            ),
            Cause::IllegalTransition {
                variable,
                from,
                to,
                reason,
            } => match reason {
                Illegal::Undeclared => {
                    write!(
                        f,
                        "`{variable}` {from} → {to} is not a transition the automaton allows"
                    )
                }
                Illegal::NotByThisAction { by } => {
                    write!(f, "`{variable}` {from} → {to} may only be caused by {by}")
                }
                Illegal::OutsideMode { when } => {
                    write!(
                        f,
                        "`{variable}` {from} → {to} is allowed only when `{when}`"
                    )
                }
            },
            Cause::LeavesFaultWithoutReset { fault, reset } => write!(
                f,
                "the step leaves the fault state `{fault}` without its reset ({reset})"
            ),
            Cause::ResetWithCausePresent { cleared } => write!(
                f,
                "fault reset while the fault's cause is still present: `{cleared}` does not hold"
            ),
            Cause::Ambiguous { variable } => write!(
                f,
                "`{variable}` is not known, so legality cannot be established (an unknown mode or guard is never legal)"
            ),
            Cause::ForeignRun => f.write_str("the run was not built by this panel's model"),
        }
    }
}

/// One illegal step: where, which entry, why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violation<'a> {
    /// The step j (1-based: state j is produced by step j); 0 for the
    /// initial state.
    pub index: usize,
    /// The table entry violated (its id, cited clauses, location).
    pub entry: &'a Entry,
    /// The typed cause.
    pub cause: Cause<'a>,
    /// The mode the step was taken in, when known.
    pub pre: Option<StateId>,
    /// The mode the step led to, when known.
    pub post: Option<StateId>,
}

impl Violation<'_> {
    /// The clauses the violated entry cites.
    pub fn clauses(&self) -> &[String] {
        self.entry.clauses()
    }

    /// An owned, serializable copy (for reports and counterexamples).
    pub fn to_record(&self) -> ViolationRecord {
        ViolationRecord {
            index: self.index,
            entry: self.entry.id().to_string(),
            entry_kind: self.entry.kind().name(),
            clauses: self.entry.clauses().to_vec(),
            kind: self.cause.kind(),
            cause: serde_json_like(&self.cause),
            message: self.cause.to_string(),
        }
    }
}

fn serde_json_like(c: &Cause<'_>) -> std::collections::BTreeMap<String, String> {
    let mut m = std::collections::BTreeMap::new();
    let mut put = |k: &str, v: String| {
        m.insert(k.to_string(), v);
    };
    match c {
        Cause::ForbiddenInMode { action, mode } => {
            put("action", action.to_string());
            put("mode", mode.to_string());
        }
        Cause::InterlockActive { which } | Cause::PermissiveMissing { which } => {
            put("which", which.to_string())
        }
        Cause::MissingIntermediate {
            variable,
            from,
            to,
            via,
        } => {
            put("variable", variable.to_string());
            put("from", from.to_string());
            put("to", to.to_string());
            put("via", via.to_string());
        }
        Cause::IllegalTransition {
            variable,
            from,
            to,
            reason,
        } => {
            put("variable", variable.to_string());
            put("from", from.to_string());
            put("to", to.to_string());
            match reason {
                Illegal::Undeclared => put("why", "undeclared".into()),
                Illegal::NotByThisAction { by } => {
                    put("why", "not_by_this_action".into());
                    put("by", by.to_string());
                }
                Illegal::OutsideMode { when } => {
                    put("why", "outside_mode".into());
                    put("when", when.to_string());
                }
            }
        }
        Cause::LeavesFaultWithoutReset { fault, reset } => {
            put("fault", fault.to_string());
            put("reset", reset.to_string());
        }
        Cause::ResetWithCausePresent { cleared } => put("cleared", cleared.to_string()),
        Cause::Ambiguous { variable } => put("variable", variable.to_string()),
        Cause::ForeignRun => {}
    }
    m
}

impl fmt::Display for Violation<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.index == 0 {
            f.write_str("initial state: ")?;
        } else {
            write!(f, "step {}: ", self.index)?;
        }
        write!(f, "{} [{}", self.cause, self.entry.id())?;
        if !self.entry.clauses().is_empty() {
            write!(f, "; {}", self.entry.clauses().join(", "))?;
        }
        f.write_str("]")
    }
}

impl std::error::Error for Violation<'_> {}

/// An owned violation: what a report or a counterexample keeps.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ViolationRecord {
    /// The step index (0 = initial state).
    pub index: usize,
    /// The violated entry's id.
    pub entry: String,
    /// The entry's table (`transition`, `guard`, …).
    pub entry_kind: &'static str,
    /// The clauses it cites.
    pub clauses: Vec<String>,
    /// The cause's kind (`missing_intermediate`, …).
    pub kind: &'static str,
    /// The cause's fields, as text (`via = OFF`, …).
    pub cause: std::collections::BTreeMap<String, String>,
    /// The cause as a sentence.
    pub message: String,
}

/// One step of a run, as the checker sees it: index, modes, states.
#[derive(Clone, Copy)]
struct StepView<'r> {
    j: usize,
    pre: StateId,
    pre_vals: &'r [Value],
    step: &'r ResolvedStep,
    post: Option<StateId>,
    post_vals: &'r [Value],
}

impl Automaton {
    /// AutoCheck(R, A): `Ok(())` when every step of the run is legal, else
    /// the first violation (smallest index; within a step, the first in the
    /// order documented in [`crate::check`]). Does not allocate.
    pub fn check(&self, run: &Run) -> Result<(), Violation<'_>> {
        let mut first = None;
        let _ = self.for_each_violation(run, |v| {
            first = Some(v);
            ControlFlow::Break(())
        });
        first.map_or(Ok(()), Err)
    }

    /// Every violation of the run, in order (allocates the list; use
    /// [`Automaton::for_each_violation`] to avoid that).
    pub fn violations(&self, run: &Run) -> Vec<Violation<'_>> {
        let mut out = Vec::new();
        let _ = self.for_each_violation(run, |v| {
            out.push(v);
            ControlFlow::Continue(())
        });
        out
    }

    /// Visit every violation of the run in order until `f` breaks. Does not
    /// allocate.
    pub fn for_each_violation<'a, F>(&'a self, run: &Run, mut f: F) -> ControlFlow<()>
    where
        F: FnMut(Violation<'a>) -> ControlFlow<()>,
    {
        let s0 = run.state(0);
        if s0.len() != self.n_vars {
            return f(self.foreign(0));
        }
        let mut pre = match self.state_of(s0) {
            Ok(s) => Some(s),
            Err(_) => {
                self.unknown_modes(0, None, s0, &mut f)?;
                None
            }
        };
        for j in 1..=run.len() {
            let Some(step) = run.step(j) else { break };
            let post_vals = run.state(j);
            let post = self.state_of(post_vals).ok();
            if let Some(p) = pre {
                let pre_vals = run.state(j - 1);
                if !self.is_legal(p, pre_vals, step, post) {
                    let view = StepView {
                        j,
                        pre: p,
                        pre_vals,
                        step,
                        post,
                        post_vals,
                    };
                    self.step_violations(&view, &mut f)?;
                }
            }
            pre = post;
        }
        ControlFlow::Continue(())
    }

    /// Check one step taken in mode `pre` (the mode of `pre_vals`) leading
    /// to `post_vals`; `index` is the step's index in its run. Does not
    /// allocate.
    pub fn check_step(
        &self,
        index: usize,
        pre_vals: &[Value],
        step: &ResolvedStep,
        post_vals: &[Value],
    ) -> Result<(), Violation<'_>> {
        if pre_vals.len() == self.n_vars
            && post_vals.len() == self.n_vars
            && let Ok(pre) = self.state_of(pre_vals)
            && self.is_legal(pre, pre_vals, step, self.state_of(post_vals).ok())
        {
            return Ok(());
        }
        self.check_step_slow(index, pre_vals, step, post_vals)
    }

    #[cold]
    #[inline(never)]
    fn check_step_slow(
        &self,
        index: usize,
        pre_vals: &[Value],
        step: &ResolvedStep,
        post_vals: &[Value],
    ) -> Result<(), Violation<'_>> {
        let mut first = None;
        let mut keep = |v| {
            first = Some(v);
            ControlFlow::Break(())
        };
        if pre_vals.len() != self.n_vars || post_vals.len() != self.n_vars {
            let _ = keep(self.foreign(index));
        } else {
            match self.state_of(pre_vals) {
                Ok(pre) => {
                    let post = self.state_of(post_vals).ok();
                    let view = StepView {
                        j: index,
                        pre,
                        pre_vals,
                        step,
                        post,
                        post_vals,
                    };
                    let _ = self.step_violations(&view, &mut keep);
                }
                Err(_) => {
                    let _ = self.unknown_modes(index, None, pre_vals, &mut keep);
                }
            }
        }
        first.map_or(Ok(()), Err)
    }

    /// The hot path: is the step (taken in the known mode `pre`) legal?
    /// Exactly "[`Automaton::step_violations`] reports nothing" for steps of
    /// this panel's model; `false` sends the caller to the reporting path,
    /// which decides (so a `false` on a legal step would cost time, never
    /// correctness).
    #[inline]
    fn is_legal(
        &self,
        pre: StateId,
        pre_vals: &[Value],
        step: &ResolvedStep,
        post: Option<StateId>,
    ) -> bool {
        let (Some(input), Some(post)) = (self.input_of(step), post) else {
            return false;
        };
        let cell = pre.index() * self.inputs.len() + input.index();
        if self.first_forbid.get(cell) != Some(&NO_INPUT) {
            return false;
        }
        for &gi in self.guard_index.row(input.index()) {
            let Some(g) = self.guards.get(gi as usize) else {
                return false;
            };
            let want = match g.kind {
                GuardKind::Interlock => Tri::False,
                GuardKind::Permissive => Tri::True,
            };
            if g.cond.eval(pre_vals, &self.derived) != want {
                return false;
            }
        }
        if self.fault_states.contains(pre.index()) {
            for fa in &self.faults {
                if fa.states.contains(pre.index())
                    && fa.reset.contains(input.index())
                    && fa
                        .cleared
                        .as_ref()
                        .is_some_and(|c| c.eval(pre_vals, &self.derived) != Tri::True)
                {
                    return false;
                }
            }
        }
        pre == post || self.legal_succ.row(cell).contains(&post.0)
    }

    fn foreign(&self, index: usize) -> Violation<'_> {
        Violation {
            index,
            entry: &self.builtin,
            cause: Cause::ForeignRun,
            pre: None,
            post: None,
        }
    }

    fn unknown_modes<'a, F>(
        &'a self,
        index: usize,
        pre: Option<StateId>,
        vals: &[Value],
        f: &mut F,
    ) -> ControlFlow<()>
    where
        F: FnMut(Violation<'a>) -> ControlFlow<()>,
    {
        for m in &self.modes {
            let known = matches!(vals.get(m.var.index()), Some(Value::Enum(v)) if (*v as usize) < m.values.len());
            if !known {
                f(Violation {
                    index,
                    entry: self.entry_ref(m.entry),
                    cause: Cause::Ambiguous { variable: &m.name },
                    pre,
                    post: None,
                })?;
            }
        }
        ControlFlow::Continue(())
    }

    fn step_violations<'a, F>(&'a self, s: &StepView<'_>, f: &mut F) -> ControlFlow<()>
    where
        F: FnMut(Violation<'a>) -> ControlFlow<()>,
    {
        let StepView {
            j,
            pre,
            pre_vals,
            step,
            post,
            post_vals,
        } = *s;
        let Some(input) = self.input_of(step) else {
            return f(self.foreign(j));
        };
        let v = |entry, cause| Violation {
            index: j,
            entry,
            cause,
            pre: Some(pre),
            post,
        };
        // 1. Forbidden in this mode.
        let cell = pre.index() * self.inputs.len() + input.index();
        let first = self.first_forbid.get(cell).map_or(0, |&k| k as usize);
        for &fi in self
            .forbid_index
            .row(input.index())
            .get(first..)
            .unwrap_or(&[])
        {
            if let Some(fb) = self.forbids.get(fi as usize)
                && fb.states.contains(pre.index())
            {
                let action = self.class_name_for(&fb.classes, input);
                f(v(
                    self.entry_ref(fb.entry),
                    Cause::ForbiddenInMode {
                        action,
                        mode: self.mode(pre),
                    },
                ))?;
            }
        }
        // 2. Guards.
        for &gi in self.guard_index.row(input.index()) {
            let Some(g) = self.guards.get(gi as usize) else {
                continue;
            };
            let cause = match (g.kind, g.cond.eval(pre_vals, &self.derived)) {
                (_, Tri::Unknown) => Cause::Ambiguous {
                    variable: self.uncertain(&g.cond.vars, pre_vals),
                },
                (GuardKind::Interlock, Tri::True) => Cause::InterlockActive {
                    which: &g.cond.text,
                },
                (GuardKind::Permissive, Tri::False) => Cause::PermissiveMissing {
                    which: &g.cond.text,
                },
                _ => continue,
            };
            f(v(self.entry_ref(g.entry), cause))?;
        }
        // 3. A reset needs the fault's cause cleared.
        let faulted = self.fault_states.contains(pre.index());
        for fa in self.faults.iter().filter(|_| faulted) {
            if fa.states.contains(pre.index())
                && fa.reset.contains(input.index())
                && let Some(c) = &fa.cleared
            {
                let cause = match c.eval(pre_vals, &self.derived) {
                    Tri::True => continue,
                    Tri::False => Cause::ResetWithCausePresent { cleared: &c.text },
                    Tri::Unknown => Cause::Ambiguous {
                        variable: self.uncertain(&c.vars, pre_vals),
                    },
                };
                f(v(self.entry_ref(fa.entry), cause))?;
            }
        }
        // 4. The resulting mode must be known.
        let Some(post) = post else {
            return self.unknown_modes(j, Some(pre), post_vals, f);
        };
        // 5 and 6.
        self.change_violations(j, pre, input, post, f)
    }

    /// The fault-exit and transition checks of a mode change (steps 5 and
    /// 6 of the order); shared by the checker and the mode graph.
    pub(crate) fn change_violations<'a, F>(
        &'a self,
        j: usize,
        pre: StateId,
        input: InputId,
        post: StateId,
        f: &mut F,
    ) -> ControlFlow<()>
    where
        F: FnMut(Violation<'a>) -> ControlFlow<()>,
    {
        if pre == post {
            return ControlFlow::Continue(());
        }
        let faulted = self.fault_states.contains(pre.index());
        let v = |entry, cause| Violation {
            index: j,
            entry,
            cause,
            pre: Some(pre),
            post: Some(post),
        };
        for fa in self.faults.iter().filter(|_| faulted) {
            if fa.states.contains(pre.index())
                && !fa.states.contains(post.index())
                && !fa.reset.contains(input.index())
            {
                let cause = Cause::LeavesFaultWithoutReset {
                    fault: &fa.state_text,
                    reset: &fa.reset_text,
                };
                f(v(self.entry_ref(fa.entry), cause))?;
            }
        }
        let (ra, rb) = (self.state_row(pre), self.state_row(post));
        for ((m, &a), &b) in self.modes.iter().zip(ra).zip(rb) {
            if a == b {
                continue;
            }
            let name = |x: u16| m.values.get(x as usize).map_or("?", String::as_str);
            let (variable, from, to) = (m.name.as_str(), name(a), name(b));
            let d = m.values.len();
            match m
                .cells
                .get(a as usize * d + b as usize)
                .copied()
                .unwrap_or(Cell::Undeclared)
            {
                Cell::Undeclared => {
                    let cause = Cause::IllegalTransition {
                        variable,
                        from,
                        to,
                        reason: Illegal::Undeclared,
                    };
                    f(v(self.entry_ref(m.entry), cause))?;
                }
                Cell::Via(vi) => {
                    if let Some(x) = self.vias.get(vi as usize) {
                        let cause = Cause::MissingIntermediate {
                            variable,
                            from,
                            to,
                            via: name(x.via),
                        };
                        f(v(self.entry_ref(x.entry), cause))?;
                    }
                }
                Cell::Declared(di) => {
                    // Legal when one entry lists the input and allows the
                    // mode; otherwise blame the first entry that lists the
                    // input (its `when` excludes this mode), else the first.
                    let Some(decl) = m.decls.get(di as usize) else {
                        continue;
                    };
                    let listing = || {
                        decl.items
                            .iter()
                            .filter_map(|&t| self.transitions.get(t as usize))
                            .filter(|t| t.by.contains(input.index()))
                    };
                    if listing()
                        .any(|t| t.when.as_ref().is_none_or(|(w, _)| w.contains(pre.index())))
                    {
                        continue;
                    }
                    let (entry, reason) = match listing().next() {
                        Some(t) => (
                            t.entry,
                            Illegal::OutsideMode {
                                when: t.when.as_ref().map_or("", |(_, w)| w.as_str()),
                            },
                        ),
                        None => match decl
                            .items
                            .first()
                            .and_then(|&t| self.transitions.get(t as usize))
                        {
                            Some(t) => (t.entry, Illegal::NotByThisAction { by: &decl.by_text }),
                            None => continue,
                        },
                    };
                    f(v(
                        self.entry_ref(entry),
                        Cause::IllegalTransition {
                            variable,
                            from,
                            to,
                            reason,
                        },
                    ))?;
                }
            }
        }
        ControlFlow::Continue(())
    }

    /// The variable to blame for an unknown guard: the first one read that
    /// is unknown, else the first numeric one whose interval is not a point.
    fn uncertain(&self, vars: &[VarId], vals: &[Value]) -> &str {
        let pick = vars
            .iter()
            .find(|v| matches!(vals.get(v.index()), Some(Value::Unknown) | None))
            .or_else(|| {
                vars.iter().find(
                    |v| matches!(vals.get(v.index()), Some(Value::Num { lo, hi }) if lo != hi),
                )
            })
            .or(vars.first());
        pick.map_or("?", |v| self.var_name(*v))
    }

    /// The first mode variable whose value is unknown in `vals`.
    pub fn unknown_mode(&self, vals: &[Value]) -> Option<ModeId> {
        self.state_of(vals).err()
    }
}

#[cfg(test)]
mod tests {
    use panelshield_ir::{Panel, Plan, Step, TriggerAction};

    use crate::Automaton;

    /// The fast path decides legal steps itself (it is not a stub that
    /// always defers to the reporting path) and never approves a step the
    /// reporting path would flag.
    #[test]
    fn the_fast_path_accepts_legal_steps_and_only_those() {
        let panel = Panel::builtin("vfd").unwrap();
        let fsm = Automaton::from_panel(&panel).unwrap();
        let m = &panel.model;
        let sel = |c: &str, p: &str| Step::Selector {
            control: c.into(),
            position: p.into(),
        };
        let press = |c: &str| Step::ControlTrigger {
            control: c.into(),
            action: TriggerAction::Press,
        };
        let (s0, _) = m
            .abstract_snapshot(panel.snapshot("ready_local").unwrap())
            .unwrap();
        let steps = vec![
            sel("direction_selector", "FWD"),
            press("start_button"),
            press("stop_button"),
            Step::Wait { seconds: 10.0 },
            sel("direction_selector", "OFF"),
            sel("direction_selector", "REV"),
            sel("direction_selector", "FWD"),
            press("reset_button"),
            Step::ModeSwitch {
                control: "main_switch".into(),
                mode: "OFF".into(),
            },
        ];
        let run = m.simulate(&s0, &Plan::new(steps)).unwrap();
        let mut fast = 0;
        for j in 1..=run.len() {
            let (pre, step, post) = (run.state(j - 1), run.step(j).unwrap(), run.state(j));
            let legal = fsm.is_legal(
                fsm.state_of(pre).unwrap(),
                pre,
                step,
                fsm.state_of(post).ok(),
            );
            let mut reported = 0;
            let view = super::StepView {
                j,
                pre: fsm.state_of(pre).unwrap(),
                pre_vals: pre,
                step,
                post: fsm.state_of(post).ok(),
                post_vals: post,
            };
            let _ = fsm.step_violations(&view, &mut |_| {
                reported += 1;
                std::ops::ControlFlow::Continue(())
            });
            assert_eq!(legal, reported == 0, "step {j}");
            fast += usize::from(legal);
        }
        // Steps 1-6 and 9 are legal; 7 (REV → FWD) and 8 (reset with a
        // direction selected) are not.
        assert_eq!(fast, 7);
    }
}
