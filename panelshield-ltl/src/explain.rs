//! Explanations: which subformula is responsible, and why, in words.
//!
//! The explanation is derived from the formula's structure and the
//! reference values ([`evaluate`]) on the actual trace, never from the
//! automaton: starting at the root (which is not true at step 0), each step
//! of the walk moves to a child whose value at some step accounts for the
//! parent's — for `G φ` the first step where `φ` is not true, for
//! `φ -> ψ` the consequent at a step where the antecedent held, for
//! `Y φ` the previous step — and stops at a subformula whose own definition
//! explains the failure (an atom that did not hold, an `F ψ` whose `ψ`
//! never held, an `O ψ` with no earlier `ψ`). Every sentence states facts
//! about the trace that are true of it.

use std::ops::Range;

use crate::Tri;
use crate::ast::{BinaryOp, Formula, NodeId, NodeKind, UnaryOp};
use crate::automaton::{Automaton, CompileError, FinalReport};
use crate::semantics::{Evaluation, TraceError, evaluate};

/// Why a formula is not satisfied by a trace.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Explanation {
    /// The responsible subformula.
    pub node: NodeId,
    /// Its byte span in the formula's source.
    pub span: Range<usize>,
    /// Its printed form.
    pub subformula: String,
    /// The step the explanation ends at.
    pub step: usize,
    /// A sentence naming the steps, e.g. "`start` held at step 4 but
    /// `ready_checked` never held at or before step 4".
    pub cause: String,
}

/// The monitor's report plus the explanation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Report {
    /// Verdict, earliest violation index and kind.
    pub report: FinalReport,
    /// `None` when satisfied.
    pub explanation: Option<Explanation>,
}

/// [`check`] failed.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CheckError {
    /// The formula cannot be compiled.
    #[error(transparent)]
    Compile(#[from] CompileError),
    /// The trace cannot be evaluated.
    #[error(transparent)]
    Trace(#[from] TraceError),
}

/// Compile `f`, monitor `trace` and explain the outcome. For repeated use
/// keep an [`Automaton`] and a cache instead, and call [`explain`] only
/// for the traces that fail.
///
/// # Errors
/// [`CheckError`] for a formula with too many atoms, an empty trace or a
/// step with too few values.
pub fn check<S: AsRef<[Tri]>>(f: &Formula, trace: &[S]) -> Result<Report, CheckError> {
    let aut = Automaton::new(f)?;
    let mut cache = aut.create_cache();
    let report = aut.check(&mut cache, trace)?;
    let explanation = explain(f, trace)?;
    Ok(Report {
        report,
        explanation,
    })
}

/// Explain why `f` is not true at step 0 of `trace`; `None` if it is.
///
/// # Errors
/// [`TraceError`] for an empty trace or a step with too few values.
pub fn explain<S: AsRef<[Tri]>>(
    f: &Formula,
    trace: &[S],
) -> Result<Option<Explanation>, TraceError> {
    let ev = evaluate(f, trace)?;
    if ev.get(f.root(), 0) == Tri::True {
        return Ok(None);
    }
    let w = Walker { f, ev: &ev };
    // The walk recurses once per level of the tree it descends, with a
    // large frame; a formula deeper than a typical stack allows (up to
    // MAX_TREE_DEPTH, from a long chain `a | b | …`) is walked on a
    // thread of its own with a stack sized for it, so no caller's stack
    // can overflow.
    let depth = f.depth();
    let e = if depth <= SHALLOW {
        w.not_true(f.root(), 0)
    } else {
        std::thread::scope(|s| {
            std::thread::Builder::new()
                .stack_size(depth.saturating_mul(FRAME_BYTES) + (1 << 20))
                .spawn_scoped(s, || w.not_true(f.root(), 0))
                .ok()
                .and_then(|h| h.join().ok())
        })
        .unwrap_or_else(|| E {
            node: f.root(),
            step: 0,
            cause: "the formula is not true at step 0 (it is too deep to explain further)"
                .to_owned(),
        })
    };
    Ok(Some(Explanation {
        node: e.node,
        span: f.node(e.node).span.clone(),
        subformula: f.subformula_string(e.node),
        step: e.step,
        cause: e.cause,
    }))
}

/// Trees up to this depth are walked on the caller's stack.
const SHALLOW: usize = 64;
/// A generous bound on one level of the walk's recursion (debug builds).
const FRAME_BYTES: usize = 16 << 10;

struct E {
    node: NodeId,
    step: usize,
    cause: String,
}

struct Walker<'a> {
    f: &'a Formula,
    ev: &'a Evaluation,
}

fn span_text(from: usize, to: usize) -> String {
    if from == to {
        format!("at step {from}")
    } else {
        format!("between step {from} and step {to}")
    }
}

impl Walker<'_> {
    fn v(&self, n: NodeId, p: usize) -> Tri {
        self.ev.get(n, p)
    }

    fn name(&self, n: NodeId) -> String {
        format!("`{}`", self.f.subformula_string(n))
    }

    fn here(&self, n: NodeId, p: usize, cause: String) -> E {
        E {
            node: n,
            step: p,
            cause,
        }
    }

    /// Generic: "`φ` did not hold at step p" / "was unknown".
    fn plain_not_true(&self, n: NodeId, p: usize) -> E {
        let c = if self.v(n, p) == Tri::Unknown {
            format!("{} was unknown at step {p}", self.name(n))
        } else {
            format!("{} did not hold at step {p}", self.name(n))
        };
        self.here(n, p, c)
    }

    fn plain_not_false(&self, n: NodeId, p: usize) -> E {
        let c = if self.v(n, p) == Tri::Unknown {
            format!("{} was unknown at step {p}", self.name(n))
        } else {
            format!("{} held at step {p}", self.name(n))
        };
        self.here(n, p, c)
    }

    /// The first step in `range` where `c` is not true, preferring a false
    /// one when `want_false`.
    fn first_not_true(
        &self,
        c: NodeId,
        range: impl Iterator<Item = usize> + Clone,
        want_false: bool,
    ) -> Option<usize> {
        if want_false && let Some(j) = range.clone().find(|&j| self.v(c, j) == Tri::False) {
            return Some(j);
        }
        range.into_iter().find(|&j| self.v(c, j) != Tri::True)
    }

    /// Why node `n` is not true at step `p` (its value there is false or unknown).
    fn not_true(&self, n: NodeId, p: usize) -> E {
        let len = self.ev.len();
        let val = self.v(n, p);
        let is_false = val == Tri::False;
        match self.f.node(n).kind {
            NodeKind::False => self.here(n, p, "`false` never holds".into()),
            NodeKind::End => self.here(n, p, "`end` holds only on the empty trace".into()),
            NodeKind::Last => self.here(n, p, format!("step {p} is not the last step")),
            NodeKind::True | NodeKind::Atom(_) => self.plain_not_true(n, p),
            NodeKind::Unary(op, c) => match op {
                UnaryOp::Not => self.not_false(c, p),
                UnaryOp::Next => {
                    if p + 1 >= len {
                        self.here(
                            n,
                            p,
                            format!(
                                "step {p} is the last step, so {} has no next step",
                                self.name(n)
                            ),
                        )
                    } else {
                        self.not_true(c, p + 1)
                    }
                }
                UnaryOp::WeakNext if p + 1 < len => self.not_true(c, p + 1),
                UnaryOp::Eventually => {
                    if !is_false && let Some(j) = (p..len).find(|&j| self.v(c, j) == Tri::Unknown) {
                        return self.not_true(c, j);
                    }
                    let c_name = self.name(c);
                    self.here(
                        n,
                        p,
                        format!("{c_name} never held {}", span_text(p, len - 1)),
                    )
                }
                UnaryOp::Always => match self.first_not_true(c, p..len, is_false) {
                    Some(j) => self.not_true(c, j),
                    None => self.plain_not_true(n, p),
                },
                UnaryOp::Yesterday => {
                    if p == 0 {
                        self.here(
                            n,
                            p,
                            format!(
                                "step 0 has no previous step, so {} is false there",
                                self.name(n)
                            ),
                        )
                    } else {
                        self.not_true(c, p - 1)
                    }
                }
                UnaryOp::WeakYesterday if p > 0 => self.not_true(c, p - 1),
                UnaryOp::Once => {
                    if !is_false && let Some(j) = (0..=p).find(|&j| self.v(c, j) == Tri::Unknown) {
                        return self.not_true(c, j);
                    }
                    self.here(
                        n,
                        p,
                        format!("{} never held at or before step {p}", self.name(c)),
                    )
                }
                UnaryOp::Historically => match self.first_not_true(c, 0..=p, is_false) {
                    Some(j) => self.not_true(c, j),
                    None => self.plain_not_true(n, p),
                },
                UnaryOp::EventuallyIn(b) => {
                    let lo = p + b.lo as usize;
                    if lo >= len {
                        return self.here(
                            n,
                            p,
                            format!(
                                "the trace ended before step {lo}, which {} needs",
                                self.name(n)
                            ),
                        );
                    }
                    let hi = (p + b.hi as usize).min(len - 1);
                    if !is_false && let Some(j) = (lo..=hi).find(|&j| self.v(c, j) == Tri::Unknown)
                    {
                        return self.not_true(c, j);
                    }
                    self.here(
                        n,
                        p,
                        format!("{} did not hold {}", self.name(c), span_text(lo, hi)),
                    )
                }
                UnaryOp::AlwaysIn(b) => {
                    let lo = p + b.lo as usize;
                    let hi = (p + b.hi as usize).min(len.saturating_sub(1));
                    match self.first_not_true(c, lo..=hi, is_false) {
                        Some(j) if lo < len => self.not_true(c, j),
                        _ => self.plain_not_true(n, p),
                    }
                }
                UnaryOp::OnceIn(b) => {
                    if p < b.lo as usize {
                        return self.here(
                            n,
                            p,
                            format!(
                                "step {p} is before step {}, so {} has no step to look back to",
                                b.lo,
                                self.name(n)
                            ),
                        );
                    }
                    let (lo, hi) = (p.saturating_sub(b.hi as usize), p - b.lo as usize);
                    if !is_false && let Some(j) = (lo..=hi).find(|&j| self.v(c, j) == Tri::Unknown)
                    {
                        return self.not_true(c, j);
                    }
                    self.here(
                        n,
                        p,
                        format!("{} did not hold {}", self.name(c), span_text(lo, hi)),
                    )
                }
                UnaryOp::HistoricallyIn(b) => {
                    if p < b.lo as usize {
                        return self.plain_not_true(n, p);
                    }
                    let (lo, hi) = (p.saturating_sub(b.hi as usize), p - b.lo as usize);
                    match self.first_not_true(c, lo..=hi, is_false) {
                        Some(j) => self.not_true(c, j),
                        None => self.plain_not_true(n, p),
                    }
                }
                _ => self.plain_not_true(n, p),
            },
            NodeKind::Binary(op, a, b) => match op {
                BinaryOp::And => {
                    let pick = if is_false {
                        if self.v(a, p) == Tri::False { a } else { b }
                    } else if self.v(a, p) != Tri::True {
                        a
                    } else {
                        b
                    };
                    self.not_true(pick, p)
                }
                BinaryOp::Or => {
                    let (ea, eb) = (self.not_true(a, p), self.not_true(b, p));
                    self.here(n, p, format!("{}, and {}", ea.cause, eb.cause))
                }
                BinaryOp::Implies => {
                    let e = self.not_true(b, p);
                    let lead = if self.v(a, p) == Tri::True {
                        format!("{} held at step {p}", self.name(a))
                    } else {
                        format!("{} was unknown at step {p}", self.name(a))
                    };
                    E {
                        cause: format!("{lead} but {}", e.cause),
                        ..e
                    }
                }
                BinaryOp::Iff => {
                    let c = if is_false {
                        format!("{} and {} differ at step {p}", self.name(a), self.name(b))
                    } else {
                        format!(
                            "{} or {} was unknown at step {p}",
                            self.name(a),
                            self.name(b)
                        )
                    };
                    self.here(n, p, c)
                }
                BinaryOp::Until => {
                    if let Some(j) = (p..len).find(|&j| self.v(a, j) != Tri::True)
                        && (p..=j).all(|k| self.v(b, k) != Tri::True)
                    {
                        let e = self.not_true(a, j);
                        return E {
                            cause: format!(
                                "{} had not held by step {j} and {}",
                                self.name(b),
                                e.cause
                            ),
                            ..e
                        };
                    }
                    self.here(
                        n,
                        p,
                        format!("{} never held {}", self.name(b), span_text(p, len - 1)),
                    )
                }
                BinaryOp::Release => match self.first_not_true(b, p..len, false) {
                    Some(j) => {
                        let e = self.not_true(b, j);
                        if j > p {
                            E {
                                cause: format!(
                                    "{} had not held before step {j} and {}",
                                    self.name(a),
                                    e.cause
                                ),
                                ..e
                            }
                        } else {
                            e
                        }
                    }
                    None => self.plain_not_true(n, p),
                },
                BinaryOp::StrongRelease => {
                    if let Some(j) = (p..len).find(|&j| self.v(b, j) != Tri::True)
                        && (p..=j).all(|k| (self.v(a, k) & self.v(b, k)) != Tri::True)
                    {
                        let e = self.not_true(b, j);
                        return E {
                            cause: format!(
                                "{} had not held together with {} by step {j} and {}",
                                self.name(a),
                                self.name(b),
                                e.cause
                            ),
                            ..e
                        };
                    }
                    self.here(
                        n,
                        p,
                        format!(
                            "{} and {} never held together {}",
                            self.name(a),
                            self.name(b),
                            span_text(p, len - 1)
                        ),
                    )
                }
                BinaryOp::Since => match (0..=p).rev().find(|&j| self.v(b, j) == Tri::True) {
                    None => self.here(
                        n,
                        p,
                        format!("{} never held at or before step {p}", self.name(b)),
                    ),
                    Some(jb) => match (jb + 1..=p).find(|&m| self.v(a, m) != Tri::True) {
                        Some(m) => {
                            let e = self.not_true(a, m);
                            E {
                                cause: format!(
                                    "after {} held at step {jb}, {}",
                                    self.name(b),
                                    e.cause
                                ),
                                ..e
                            }
                        }
                        None => self.plain_not_true(n, p),
                    },
                },
                BinaryOp::Trigger => {
                    let j = (0..=p).rev().find(|&j| {
                        self.v(b, j) != Tri::True && (j + 1..=p).all(|m| self.v(a, m) != Tri::True)
                    });
                    match j {
                        Some(j) => {
                            let e = self.not_true(b, j);
                            if j < p {
                                E {
                                    cause: format!(
                                        "{}, and {} did not hold after it up to step {p}",
                                        e.cause,
                                        self.name(a)
                                    ),
                                    ..e
                                }
                            } else {
                                e
                            }
                        }
                        None => self.plain_not_true(n, p),
                    }
                }
                BinaryOp::UntilIn(w) => {
                    let lo = p + w.lo as usize;
                    if lo >= len {
                        return self.here(
                            n,
                            p,
                            format!(
                                "the trace ended before step {lo}, which {} needs",
                                self.name(n)
                            ),
                        );
                    }
                    let hi = (p + w.hi as usize).min(len - 1);
                    if let Some(j) = (p..=hi).find(|&j| self.v(a, j) != Tri::True)
                        && (lo..=j).all(|k| self.v(b, k) != Tri::True)
                    {
                        let e = self.not_true(a, j);
                        return E {
                            cause: format!(
                                "{} had not held by step {j} and {}",
                                self.name(b),
                                e.cause
                            ),
                            ..e
                        };
                    }
                    self.here(
                        n,
                        p,
                        format!("{} did not hold {}", self.name(b), span_text(lo, hi)),
                    )
                }
                BinaryOp::WeakUntil => self.plain_not_true(n, p),
            },
        }
    }

    /// Why node `n` is not false at step `p` (its value there is true or unknown).
    fn not_false(&self, n: NodeId, p: usize) -> E {
        let len = self.ev.len();
        let is_true = self.v(n, p) == Tri::True;
        match self.f.node(n).kind {
            NodeKind::True => self.here(n, p, "`true` always holds".into()),
            NodeKind::Last => self.here(n, p, format!("step {p} is the last step")),
            NodeKind::Unary(op, c) => match op {
                UnaryOp::Not => self.not_true(c, p),
                UnaryOp::Next if p + 1 < len => self.not_false(c, p + 1),
                UnaryOp::WeakNext => {
                    if p + 1 >= len {
                        self.here(n, p, format!("step {p} is the last step"))
                    } else {
                        self.not_false(c, p + 1)
                    }
                }
                UnaryOp::Yesterday if p > 0 => self.not_false(c, p - 1),
                UnaryOp::Eventually => {
                    let j = (p..len)
                        .find(|&j| is_true && self.v(c, j) == Tri::True)
                        .or_else(|| (p..len).find(|&j| self.v(c, j) != Tri::False));
                    match j {
                        Some(j) => self.not_false(c, j),
                        None => self.plain_not_false(n, p),
                    }
                }
                UnaryOp::Once => {
                    let j = (0..=p)
                        .rev()
                        .find(|&j| is_true && self.v(c, j) == Tri::True)
                        .or_else(|| (0..=p).rev().find(|&j| self.v(c, j) != Tri::False));
                    match j {
                        Some(j) => self.not_false(c, j),
                        None => self.plain_not_false(n, p),
                    }
                }
                UnaryOp::Always if is_true => self.here(
                    n,
                    p,
                    format!(
                        "{} held at every step {}",
                        self.name(c),
                        span_text(p, len - 1)
                    ),
                ),
                UnaryOp::Historically if is_true => self.here(
                    n,
                    p,
                    format!("{} held at every step {}", self.name(c), span_text(0, p)),
                ),
                _ => self.plain_not_false(n, p),
            },
            NodeKind::Binary(BinaryOp::Or, a, b) => {
                let pick = if is_true {
                    if self.v(a, p) == Tri::True { a } else { b }
                } else if self.v(a, p) != Tri::False {
                    a
                } else {
                    b
                };
                self.not_false(pick, p)
            }
            NodeKind::Binary(BinaryOp::And, a, b) => {
                let (ea, eb) = (self.not_false(a, p), self.not_false(b, p));
                self.here(n, p, format!("{} and {}", ea.cause, eb.cause))
            }
            NodeKind::Binary(BinaryOp::Implies, a, b) => {
                if self.v(b, p) == Tri::True || (!is_true && self.v(b, p) != Tri::False) {
                    self.not_false(b, p)
                } else {
                    self.not_true(a, p)
                }
            }
            _ => self.plain_not_false(n, p),
        }
    }
}
