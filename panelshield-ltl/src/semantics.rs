//! The reference semantics, written as directly as the definitions.
//!
//! [`holds`] evaluates each operator by its quantifier definition (an `or`
//! over "there is a step", an `and` over "every step") with Kleene's
//! connectives. It is the test oracle for everything else in the crate and
//! deliberately shares no code with the monitor. [`evaluate`] computes the
//! same table with the usual one-step recurrences, in time linear in the
//! trace (the explanation pass uses it); a test checks the two agree.

use crate::Tri;
use crate::ast::{BinaryOp, Formula, NodeKind, UnaryOp};

/// The trace cannot be evaluated.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum TraceError {
    /// LTLf traces are non-empty.
    #[error("empty trace: an LTLf trace has at least one step")]
    Empty,
    /// A step has fewer values than the formula has atoms.
    #[error("step {step} has {found} atom values but the formula has {expected} atoms")]
    ShortStep {
        /// The step.
        step: usize,
        /// Values given.
        found: usize,
        /// `formula.atoms().len()`.
        expected: usize,
    },
    /// The position is not a step of the trace.
    #[error("position {position} is outside the trace of {len} steps")]
    Position {
        /// The position asked for.
        position: usize,
        /// The trace length.
        len: usize,
    },
}

fn check<S: AsRef<[Tri]>>(f: &Formula, trace: &[S]) -> Result<(), TraceError> {
    if trace.is_empty() {
        return Err(TraceError::Empty);
    }
    let expected = f.atoms().len();
    for (step, s) in trace.iter().enumerate() {
        let found = s.as_ref().len();
        if found < expected {
            return Err(TraceError::ShortStep {
                step,
                found,
                expected,
            });
        }
    }
    Ok(())
}

/// Values of every node at every step: `get(node, step)`.
#[derive(Clone, Debug)]
pub struct Evaluation {
    len: usize,
    values: Vec<Tri>,
}

impl Evaluation {
    /// Trace length.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }
    /// Always false: traces are non-empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The value of node `n` at step `i` (`Unknown` if out of range).
    #[must_use]
    pub fn get(&self, n: crate::NodeId, i: usize) -> Tri {
        if i >= self.len {
            return Tri::Unknown;
        }
        self.values
            .get(n.index() * self.len + i)
            .copied()
            .unwrap_or(Tri::Unknown)
    }
}

/// The Kleene value of `f` at step `i` of `trace` (one [`Tri`] per atom per
/// step, in `f.atoms()` order), computed from the definitions:
///
/// * `X φ` at `i` is `φ` at `i+1` if `i+1 < n`, else false; `WX φ` is true there.
/// * `F φ` = or over `j ∈ [i,n)` of `φ(j)`; `G φ` = and over the same range.
/// * `φ U ψ` = or over `j ∈ [i,n)` of `ψ(j) ∧ (and over k ∈ [i,j) of φ(k))`.
/// * `φ R ψ` = and over `j ∈ [i,n)` of `ψ(j) ∨ (or over k ∈ [i,j) of φ(k))`.
/// * `φ W ψ` = and over `j ∈ [i,n)` of `(φ(j) ∨ ψ(j)) ∨ (or over k ∈ [i,j) of ψ(k))`.
/// * `φ M ψ` = or over `j ∈ [i,n)` of `(φ(j) ∧ ψ(j)) ∧ (and over k ∈ [i,j) of ψ(k))`.
/// * Past operators mirror these over `[0,i]`; `S` and `T` quantify `k ∈ (j,i]`.
/// * Bounded operators quantify over the window clipped to the trace.
///
/// # Errors
/// [`TraceError`] for an empty trace, a short step, or `i` out of range.
pub fn holds<S: AsRef<[Tri]>>(f: &Formula, trace: &[S], i: usize) -> Result<Tri, TraceError> {
    check(f, trace)?;
    let n = trace.len();
    if i >= n {
        return Err(TraceError::Position {
            position: i,
            len: n,
        });
    }
    let mut val: Vec<Vec<Tri>> = Vec::with_capacity(f.nodes().len());
    for node in f.nodes() {
        let row: Vec<Tri> = (0..n)
            .map(|i| direct(&val, node.kind, trace, n, i))
            .collect();
        val.push(row);
    }
    Ok(val[f.root().index()][i])
}

/// Or over `it`, false when empty.
fn any(it: impl Iterator<Item = Tri>) -> Tri {
    it.fold(Tri::False, Tri::or)
}

/// And over `it`, true when empty.
fn all(it: impl Iterator<Item = Tri>) -> Tri {
    it.fold(Tri::True, Tri::and)
}

fn direct<S: AsRef<[Tri]>>(
    val: &[Vec<Tri>],
    kind: NodeKind,
    trace: &[S],
    n: usize,
    i: usize,
) -> Tri {
    let v = |c: crate::NodeId, j: usize| val[c.index()][j];
    match kind {
        NodeKind::True => Tri::True,
        NodeKind::False | NodeKind::End => Tri::False,
        NodeKind::Last => Tri::from(i == n - 1),
        NodeKind::Atom(a) => trace[i].as_ref()[a.index()],
        NodeKind::Unary(op, c) => match op {
            UnaryOp::Not => !v(c, i),
            UnaryOp::Next => {
                if i + 1 < n {
                    v(c, i + 1)
                } else {
                    Tri::False
                }
            }
            UnaryOp::WeakNext => {
                if i + 1 < n {
                    v(c, i + 1)
                } else {
                    Tri::True
                }
            }
            UnaryOp::Eventually => any((i..n).map(|j| v(c, j))),
            UnaryOp::Always => all((i..n).map(|j| v(c, j))),
            UnaryOp::Yesterday => {
                if i > 0 {
                    v(c, i - 1)
                } else {
                    Tri::False
                }
            }
            UnaryOp::WeakYesterday => {
                if i > 0 {
                    v(c, i - 1)
                } else {
                    Tri::True
                }
            }
            UnaryOp::Once => any((0..=i).map(|j| v(c, j))),
            UnaryOp::Historically => all((0..=i).map(|j| v(c, j))),
            UnaryOp::EventuallyIn(b) => any(future_window(i, n, b).map(|j| v(c, j))),
            UnaryOp::AlwaysIn(b) => all(future_window(i, n, b).map(|j| v(c, j))),
            UnaryOp::OnceIn(b) => any(past_window(i, b).map(|j| v(c, j))),
            UnaryOp::HistoricallyIn(b) => all(past_window(i, b).map(|j| v(c, j))),
        },
        NodeKind::Binary(op, a, b) => match op {
            BinaryOp::And => v(a, i) & v(b, i),
            BinaryOp::Or => v(a, i) | v(b, i),
            BinaryOp::Implies => !v(a, i) | v(b, i),
            BinaryOp::Iff => (!v(a, i) | v(b, i)) & (v(a, i) | !v(b, i)),
            BinaryOp::Until => any((i..n).map(|j| v(b, j) & all((i..j).map(|k| v(a, k))))),
            BinaryOp::Release => all((i..n).map(|j| v(b, j) | any((i..j).map(|k| v(a, k))))),
            BinaryOp::WeakUntil => {
                all((i..n).map(|j| (v(a, j) | v(b, j)) | any((i..j).map(|k| v(b, k)))))
            }
            BinaryOp::StrongRelease => {
                any((i..n).map(|j| (v(a, j) & v(b, j)) & all((i..j).map(|k| v(b, k)))))
            }
            BinaryOp::Since => any((0..=i).map(|j| v(b, j) & all((j + 1..=i).map(|k| v(a, k))))),
            BinaryOp::Trigger => all((0..=i).map(|j| v(b, j) | any((j + 1..=i).map(|k| v(a, k))))),
            BinaryOp::UntilIn(w) => {
                any(future_window(i, n, w).map(|j| v(b, j) & all((i..j).map(|k| v(a, k)))))
            }
        },
    }
}

/// Steps `i+lo ..= min(i+hi, n-1)`, always inside `0..n`; empty (`n..n`)
/// when the window starts at or after the end of the trace.
fn future_window(i: usize, n: usize, b: crate::Bounds) -> std::ops::Range<usize> {
    let lo = i.saturating_add(b.lo as usize);
    if lo >= n {
        return n..n;
    }
    let hi = i.saturating_add(b.hi as usize).min(n - 1);
    lo..hi + 1
}

/// Steps `max(0, i-hi) ..= i-lo` (empty if `i < lo`).
fn past_window(i: usize, b: crate::Bounds) -> std::ops::Range<usize> {
    if i < b.lo as usize {
        return 0..0;
    }
    i.saturating_sub(b.hi as usize)..i - b.lo as usize + 1
}

/// Values of every node at every step, by the one-step recurrences (time
/// linear in the trace for unbounded operators, times the bound for bounded
/// ones). Equal to [`holds`] everywhere (checked by the test suite).
///
/// # Errors
/// [`TraceError`] for an empty trace or a short step.
// Index loops read `row[i - 1]` / `row[i + 1]` next to `row[i]`: clearer than iterators.
#[allow(clippy::needless_range_loop)]
pub fn evaluate<S: AsRef<[Tri]>>(f: &Formula, trace: &[S]) -> Result<Evaluation, TraceError> {
    check(f, trace)?;
    let n = trace.len();
    let mut values = vec![Tri::False; f.nodes().len() * n];
    for (k, node) in f.nodes().iter().enumerate() {
        let (done, rest) = values.split_at_mut(k * n);
        let row = &mut rest[..n];
        let v = |c: crate::NodeId, j: usize| done[c.index() * n + j];
        match node.kind {
            NodeKind::True => row.fill(Tri::True),
            NodeKind::False | NodeKind::End => row.fill(Tri::False),
            NodeKind::Last => {
                row.fill(Tri::False);
                row[n - 1] = Tri::True;
            }
            NodeKind::Atom(a) => {
                for (i, r) in row.iter_mut().enumerate() {
                    *r = trace[i].as_ref()[a.index()];
                }
            }
            NodeKind::Unary(op, c) => {
                for i in 0..n {
                    row[i] = match op {
                        UnaryOp::Not => !v(c, i),
                        UnaryOp::Next | UnaryOp::WeakNext => continue,
                        UnaryOp::Eventually | UnaryOp::Always => continue,
                        UnaryOp::Yesterday => {
                            if i > 0 {
                                v(c, i - 1)
                            } else {
                                Tri::False
                            }
                        }
                        UnaryOp::WeakYesterday => {
                            if i > 0 {
                                v(c, i - 1)
                            } else {
                                Tri::True
                            }
                        }
                        UnaryOp::Once => {
                            if i > 0 {
                                v(c, i) | row[i - 1]
                            } else {
                                v(c, i)
                            }
                        }
                        UnaryOp::Historically => {
                            if i > 0 {
                                v(c, i) & row[i - 1]
                            } else {
                                v(c, i)
                            }
                        }
                        UnaryOp::EventuallyIn(b) => any(future_window(i, n, b).map(|j| v(c, j))),
                        UnaryOp::AlwaysIn(b) => all(future_window(i, n, b).map(|j| v(c, j))),
                        UnaryOp::OnceIn(b) => any(past_window(i, b).map(|j| v(c, j))),
                        UnaryOp::HistoricallyIn(b) => all(past_window(i, b).map(|j| v(c, j))),
                    };
                }
                // Future recurrences run backwards.
                for i in (0..n).rev() {
                    let next = |row: &[Tri]| if i + 1 < n { Some(row[i + 1]) } else { None };
                    match op {
                        UnaryOp::Next => row[i] = if i + 1 < n { v(c, i + 1) } else { Tri::False },
                        UnaryOp::WeakNext => {
                            row[i] = if i + 1 < n { v(c, i + 1) } else { Tri::True }
                        }
                        UnaryOp::Eventually => {
                            row[i] = next(row).map_or(v(c, i), |x| v(c, i) | x);
                        }
                        UnaryOp::Always => row[i] = next(row).map_or(v(c, i), |x| v(c, i) & x),
                        _ => {}
                    }
                }
            }
            NodeKind::Binary(op, a, b) => match op {
                BinaryOp::And | BinaryOp::Or | BinaryOp::Implies | BinaryOp::Iff => {
                    for i in 0..n {
                        let (x, y) = (v(a, i), v(b, i));
                        row[i] = match op {
                            BinaryOp::And => x & y,
                            BinaryOp::Or => x | y,
                            BinaryOp::Implies => !x | y,
                            _ => (!x | y) & (x | !y),
                        };
                    }
                }
                BinaryOp::Since | BinaryOp::Trigger => {
                    for i in 0..n {
                        let (x, y) = (v(a, i), v(b, i));
                        row[i] = match (op, i) {
                            (BinaryOp::Since, 0) | (BinaryOp::Trigger, 0) => y,
                            (BinaryOp::Since, _) => y | (x & row[i - 1]),
                            _ => y & (x | row[i - 1]),
                        };
                    }
                }
                BinaryOp::UntilIn(w) => {
                    for i in 0..n {
                        // `prefix` is the conjunction of `a` over `i..j`;
                        // the window is clipped to the trace, so `j < n`.
                        let window = future_window(i, n, w);
                        let mut acc = Tri::False;
                        let mut prefix = Tri::True;
                        for j in i..window.end {
                            if j >= window.start {
                                acc = acc | (v(b, j) & prefix);
                            }
                            prefix = prefix & v(a, j);
                        }
                        row[i] = acc;
                    }
                }
                _ => {
                    for i in (0..n).rev() {
                        let (x, y) = (v(a, i), v(b, i));
                        let nx = if i + 1 < n { Some(row[i + 1]) } else { None };
                        row[i] = match op {
                            BinaryOp::Until => nx.map_or(y, |r| y | (x & r)),
                            BinaryOp::Release => nx.map_or(y, |r| y & (x | r)),
                            BinaryOp::WeakUntil => nx.map_or(x | y, |r| (x | y) & (y | r)),
                            _ => nx.map_or(x & y, |r| (x & y) | (y & r)),
                        };
                    }
                }
            },
        }
    }
    Ok(Evaluation { len: n, values })
}
