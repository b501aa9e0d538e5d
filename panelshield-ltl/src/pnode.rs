//! Positive two-valued formulas over dual-rail literals.
//!
//! A Kleene value is a pair of bits: "is true" and "is false" (`Unknown` is
//! neither). Every operator of the language is an `or` or an `and` over
//! steps, and Kleene `and`/`or` act on the pair componentwise (the "true"
//! bit of `φ ∧ ψ` is the conjunction of the "true" bits; the "false" bit is
//! the disjunction of the "false" bits). So the Kleene value of `φ` is given
//! exactly by two negation-free two-valued formulas, `t(φ)` ("φ is true")
//! and `f(φ)` ("φ is false"), over literals `p⁺` ("atom p is true") and `p⁻`
//! ("atom p is false"). The automaton works on those two formulas with
//! ordinary two-valued reasoning.

use crate::ast::{BinaryOp, Formula, NodeKind, UnaryOp};

/// Id of a positive node.
pub(crate) type P = u32;

/// The constant false node.
pub(crate) const PFALSE: P = 0;
/// The constant true node.
pub(crate) const PTRUE: P = 1;

/// Positive node kinds. `Lit(2k)` is "atom k is true", `Lit(2k+1)` is
/// "atom k is false". Bounded kinds carry `(lo, hi)` with `lo <= hi`.
/// The two-valued meanings at step `i` of a trace of length `n` are the
/// definitions of [`crate::holds`] with Kleene replaced by Boolean logic;
/// `RB(a,b,lo,hi)` (bounded release, the dual of `UB`) is
/// "for all `j ∈ [i+lo, min(i+hi,n-1)]`: `b(j)` or `a(k)` for some `k ∈ [i,j)`".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum PK {
    False,
    True,
    Lit(u32),
    Last,
    NotLast,
    And(P, P),
    Or(P, P),
    X(P),
    WX(P),
    F(P),
    G(P),
    U(P, P),
    R(P, P),
    FB(P, u32, u32),
    GB(P, u32, u32),
    UB(P, P, u32, u32),
    RB(P, P, u32, u32),
    Y(P),
    Z(P),
    O(P),
    H(P),
    S(P, P),
    T(P, P),
    OB(P, u32, u32),
    HB(P, u32, u32),
}

impl PK {
    pub(crate) fn is_past(self) -> bool {
        matches!(
            self,
            PK::Y(_)
                | PK::Z(_)
                | PK::O(_)
                | PK::H(_)
                | PK::S(..)
                | PK::T(..)
                | PK::OB(..)
                | PK::HB(..)
        )
    }

    /// Children, for traversals.
    pub(crate) fn children(self) -> (Option<P>, Option<P>) {
        match self {
            PK::False | PK::True | PK::Lit(_) | PK::Last | PK::NotLast => (None, None),
            PK::And(a, b)
            | PK::Or(a, b)
            | PK::U(a, b)
            | PK::R(a, b)
            | PK::UB(a, b, ..)
            | PK::RB(a, b, ..)
            | PK::S(a, b)
            | PK::T(a, b) => (Some(a), Some(b)),
            PK::X(a)
            | PK::WX(a)
            | PK::F(a)
            | PK::G(a)
            | PK::FB(a, ..)
            | PK::GB(a, ..)
            | PK::Y(a)
            | PK::Z(a)
            | PK::O(a)
            | PK::H(a)
            | PK::OB(a, ..)
            | PK::HB(a, ..) => (Some(a), None),
        }
    }
}

/// Hash-consed arena of positive nodes with light constant folding (only
/// identities valid on non-empty finite traces).
#[derive(Clone, Debug)]
pub(crate) struct Arena {
    pub(crate) nodes: Vec<PK>,
    map: crate::residual::FxMap<PK, P>,
}

impl Arena {
    pub(crate) fn new() -> Arena {
        let mut a = Arena {
            nodes: Vec::new(),
            map: crate::residual::FxMap::default(),
        };
        a.intern(PK::False);
        a.intern(PK::True);
        a
    }

    fn intern(&mut self, k: PK) -> P {
        if let Some(&p) = self.map.get(&k) {
            return p;
        }
        let p = self.nodes.len() as P;
        self.nodes.push(k);
        self.map.insert(k, p);
        p
    }

    pub(crate) fn kind(&self, p: P) -> PK {
        self.nodes.get(p as usize).copied().unwrap_or(PK::False)
    }

    /// Make a node, folding constants.
    pub(crate) fn mk(&mut self, k: PK) -> P {
        use PK::*;
        let k = match k {
            And(a, b) => {
                if a == PFALSE || b == PFALSE {
                    return PFALSE;
                }
                if a == PTRUE || a == b {
                    return b;
                }
                if b == PTRUE {
                    return a;
                }
                And(a.min(b), a.max(b))
            }
            Or(a, b) => {
                if a == PTRUE || b == PTRUE {
                    return PTRUE;
                }
                if a == PFALSE || a == b {
                    return b;
                }
                if b == PFALSE {
                    return a;
                }
                Or(a.min(b), a.max(b))
            }
            X(PFALSE) | Y(PFALSE) | F(PFALSE) | G(PFALSE) | O(PFALSE) | H(PFALSE) => {
                return PFALSE;
            }
            WX(PTRUE) | Z(PTRUE) | F(PTRUE) | G(PTRUE) | O(PTRUE) | H(PTRUE) => return PTRUE,
            X(PTRUE) => NotLast,
            WX(PFALSE) => Last,
            // On finite traces `F F x = F x`, `G G x = G x`, and `F G x`
            // and `G F x` both say that `x` holds at the last step, from
            // every step. So nested `F`/`G` collapse to one `G F x` (the
            // canonical form; `F G x` is never built), and
            // `(G F)^k p` is as cheap as `G F p`.
            //
            // The same reading of the last step settles `F`/`G` over a
            // window that starts later (`lo > 0`) or over a next:
            // * `G x` needs `x` at the last step, where `X a`,
            //   `F[lo,hi] a` and `a U[lo,hi] b` with `lo > 0` are false
            //   (no step is left): so `G` of them is false, and dually
            //   `F` of `WX a`, `G[lo,hi] a`, `a R[lo,hi] b` (vacuously
            //   true there) is true;
            // * `G G[lo,hi] x`: every step from `lo` on is in some
            //   window, so it is `G[lo,lo] G x`; dually
            //   `F F[lo,hi] x = F[lo,lo] F x`.
            // So `G F[B,B] p` is `false` and `G G[B,B] p` one deadline,
            // not `B` pending windows.
            F(a) => match self.kind(a) {
                F(_) => return a,
                G(x) => {
                    let fx = self.mk(F(x));
                    return self.mk(G(fx));
                }
                WX(_) | Last => return PTRUE,
                GB(_, lo, _) | RB(_, _, lo, _) if lo > 0 => return PTRUE,
                FB(x, lo, _) => {
                    let fx = self.mk(F(x));
                    return self.mk(FB(fx, lo, lo));
                }
                _ => F(a),
            },
            G(a) => match self.kind(a) {
                G(_) => return a,
                X(_) | NotLast => return PFALSE,
                FB(_, lo, _) | UB(_, _, lo, _) if lo > 0 => return PFALSE,
                GB(x, lo, _) => {
                    let gx = self.mk(G(x));
                    return self.mk(GB(gx, lo, lo));
                }
                _ => G(a),
            },
            FB(PFALSE, ..) | OB(PFALSE, ..) => return PFALSE,
            GB(PTRUE, ..) | HB(PTRUE, ..) => return PTRUE,
            FB(a, 0, 0) | GB(a, 0, 0) | OB(a, 0, 0) | HB(a, 0, 0) => return a,
            UB(_, b, 0, 0) | RB(_, b, 0, 0) => return b,
            k => k,
        };
        self.intern(k)
    }
}

/// Translate `f` into the arena: returns `(t(root), f(root))`.
pub(crate) fn translate(f: &Formula, arena: &mut Arena) -> (P, P) {
    use PK::*;
    let mut tf: Vec<(P, P)> = Vec::with_capacity(f.nodes().len());
    for node in f.nodes() {
        let pair = match node.kind {
            NodeKind::True => (PTRUE, PFALSE),
            NodeKind::False | NodeKind::End => (PFALSE, PTRUE),
            NodeKind::Last => (arena.mk(Last), arena.mk(NotLast)),
            NodeKind::Atom(a) => (
                arena.mk(Lit(2 * a.as_u32())),
                arena.mk(Lit(2 * a.as_u32() + 1)),
            ),
            NodeKind::Unary(op, c) => {
                let (t, fa) = tf[c.index()];
                match op {
                    UnaryOp::Not => (fa, t),
                    UnaryOp::Next => (arena.mk(X(t)), arena.mk(WX(fa))),
                    UnaryOp::WeakNext => (arena.mk(WX(t)), arena.mk(X(fa))),
                    UnaryOp::Eventually => (arena.mk(F(t)), arena.mk(G(fa))),
                    UnaryOp::Always => (arena.mk(G(t)), arena.mk(F(fa))),
                    UnaryOp::Yesterday => (arena.mk(Y(t)), arena.mk(Z(fa))),
                    UnaryOp::WeakYesterday => (arena.mk(Z(t)), arena.mk(Y(fa))),
                    UnaryOp::Once => (arena.mk(O(t)), arena.mk(H(fa))),
                    UnaryOp::Historically => (arena.mk(H(t)), arena.mk(O(fa))),
                    UnaryOp::EventuallyIn(b) => {
                        (arena.mk(FB(t, b.lo, b.hi)), arena.mk(GB(fa, b.lo, b.hi)))
                    }
                    UnaryOp::AlwaysIn(b) => {
                        (arena.mk(GB(t, b.lo, b.hi)), arena.mk(FB(fa, b.lo, b.hi)))
                    }
                    UnaryOp::OnceIn(b) => {
                        (arena.mk(OB(t, b.lo, b.hi)), arena.mk(HB(fa, b.lo, b.hi)))
                    }
                    UnaryOp::HistoricallyIn(b) => {
                        (arena.mk(HB(t, b.lo, b.hi)), arena.mk(OB(fa, b.lo, b.hi)))
                    }
                }
            }
            NodeKind::Binary(op, a, b) => {
                let (ta, fa) = tf[a.index()];
                let (tb, fb) = tf[b.index()];
                match op {
                    BinaryOp::And => (arena.mk(And(ta, tb)), arena.mk(Or(fa, fb))),
                    BinaryOp::Or => (arena.mk(Or(ta, tb)), arena.mk(And(fa, fb))),
                    BinaryOp::Implies => (arena.mk(Or(fa, tb)), arena.mk(And(ta, fb))),
                    BinaryOp::Iff => {
                        let l = arena.mk(Or(fa, tb));
                        let r = arena.mk(Or(ta, fb));
                        let t = arena.mk(And(l, r));
                        let x = arena.mk(And(ta, fb));
                        let y = arena.mk(And(fa, tb));
                        (t, arena.mk(Or(x, y)))
                    }
                    BinaryOp::Until => (arena.mk(U(ta, tb)), arena.mk(R(fa, fb))),
                    BinaryOp::Release => (arena.mk(R(ta, tb)), arena.mk(U(fa, fb))),
                    // φ W ψ is defined as ψ R (φ ∨ ψ); its dual is ¬φ M ¬ψ.
                    BinaryOp::WeakUntil => {
                        let t_or = arena.mk(Or(ta, tb));
                        let f_and = arena.mk(And(fa, fb));
                        (arena.mk(R(tb, t_or)), arena.mk(U(fb, f_and)))
                    }
                    // φ M ψ is defined as ψ U (φ ∧ ψ); its dual is ¬φ W ¬ψ.
                    BinaryOp::StrongRelease => {
                        let t_and = arena.mk(And(ta, tb));
                        let f_or = arena.mk(Or(fa, fb));
                        (arena.mk(U(tb, t_and)), arena.mk(R(fb, f_or)))
                    }
                    BinaryOp::Since => (arena.mk(S(ta, tb)), arena.mk(T(fa, fb))),
                    BinaryOp::Trigger => (arena.mk(T(ta, tb)), arena.mk(S(fa, fb))),
                    BinaryOp::UntilIn(w) => (
                        arena.mk(UB(ta, tb, w.lo, w.hi)),
                        arena.mk(RB(fa, fb, w.lo, w.hi)),
                    ),
                }
            }
        };
        tf.push(pair);
    }
    tf[f.root().index()]
}
