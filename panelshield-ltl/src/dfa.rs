//! The DFA of one formula (one group of conjuncts sharing atoms, see
//! [`crate::product`]), built lazily over three-valued letters.
//!
//! # Construction
//!
//! The formula is translated to its two dual-rail positive formulas `t` and
//! `f` (see [`crate::pnode`]). A DFA state after reading `σ_0 … σ_{i-1}` is
//!
//! * two flags: would `t` (resp. `f`) hold at step 0 if the trace had ended
//!   at step `i-1`;
//! * the residual of `t` and of `f` for step `i`: what must still hold from
//!   step `i` on, as a canonical monotone DNF over positive nodes
//!   ("obligations"), see [`crate::residual`];
//! * past memory: for each past node (`Y Z O H S T O[..] H[..]`), the
//!   residual of its relevant value at step `i-1` (a window of the last
//!   `hi` values for the bounded ones). A past node's value at a step does
//!   not depend on which obligation asks for it, so one memory per node
//!   serves every obligation, and because memories are residuals too, past
//!   operators over future subformulas (`O F p`, `Y X p`) are exact.
//!
//! Reading a letter evaluates, for every node `n` that is needed, the pair
//! `(L(n), P(n))`: the value of `n` at the current step if it were the last
//! one, and the residual of `n` for the next step if it is not. These are
//! the one-step unfoldings of the definitions, e.g. `L(φ U ψ) = L(ψ)`,
//! `P(φ U ψ) = P(ψ) ∨ (P(φ) ∧ [φ U ψ])`. The new state is the tuple of
//! `L`/`P` values of the old residuals and the updated memories, hash-consed
//! into a state id.
//!
//! **Invariant:** the evaluation never short-circuits, so the set of atoms a
//! state's transition reads (its *support*) depends on the state only.
//!
//! **Bounded operators** are deadlines, not unrolled windows: a pending
//! `F[lo,k] a` is one node whose bounds count down, and residuals are
//! minimised with the implications between bounded nodes whose windows
//! nest (see [`crate::residual`]), so `G(p -> F[0,B] q)` keeps only the
//! earliest pending deadline. A bounded past node over a present-time
//! child keeps `lo - 1` individual values and a last-seen counter
//! ([`Counter`]) instead of a window of `hi` residuals.
//!
//! # Caching
//!
//! States and transitions are built on demand and kept in a [`CoreCache`], in
//! the spirit of regex-automata's hybrid engine: after warm-up a step is an
//! index computation and one table load. The transition table is dense
//! (`3^m` entries per state, `m` atoms) when `m <= DENSE_MAX_ATOMS`, and a
//! hash map keyed by `(state, letter)` otherwise. Per state the cache also
//! keeps the verdict: whether a `t`-accepting state is reachable over
//! two-valued letters (liveness, decided lazily by a goal-directed search,
//! see [`crate::search::ensure_live`]) and whether every continuation stays
//! `t`-accepting.
//!
//! **Invariant:** a state is marked dead only after the search from it
//! explored its whole reachable closure; a state is marked live only on a
//! path to a `t`-accepting state (found by the search, or a constant
//! continuation evaluated on the residual, [`CoreCache::constant_live`]).
//! So the first dead state is the smallest bad prefix, exactly.

use std::collections::HashMap;

use crate::Tri;
use crate::ast::Formula;
use crate::automaton::PrefixVerdict;
use crate::pnode::{Arena, P, PK, translate};
use crate::residual::{FxMap, HashCons, RFALSE, RTRUE, ResId, Residuals, fx_hash};
use crate::search::{self, Code, Graph, bits_of, mask_code};

/// Up to this many atoms the transition table is a dense array.
const DENSE_MAX_ATOMS: usize = 6;

const UNSET: u32 = u32::MAX;

/// One past node's memory slots in the state vector.
#[derive(Clone, Debug)]
struct Slot {
    node: P,
    base: u32,
    len: u32,
    init: ResId,
    /// For `O[lo,hi] a` / `H[lo,hi] a` over a child without future
    /// operators (whose value at a step is known at that step): the
    /// number of individual slots (`lo - 1`, or 0), followed by one
    /// last-seen counter instead of the rest of the window. `None`: the
    /// whole window of `hi` residuals.
    counter: Option<Counter>,
}

/// The compressed window of a bounded past node: slots `0 .. ind` are the
/// child's values at distances `1 ..= ind` (not yet in the window), then a
/// counter: the smallest group position `c` (distance `ind + 1 + c`,
/// `c < glen`) at which the child was true (for `O`) or false (for `H`),
/// or [`NONE`]. Only the nearest such step matters: it stays in the window
/// longest, and the window's value is "some such step exists".
#[derive(Clone, Copy, Debug)]
struct Counter {
    ind: u32,
    glen: u32,
    once: bool,
}

/// The empty counter (no such step in the window).
const NONE: u32 = u32::MAX;

/// Whether the value of `p` at a step is determined by the steps up to it
/// (no future operator below): then its one-step residual is a constant.
fn present(arena: &Arena, p: P, memo: &mut HashMap<P, bool>) -> bool {
    if let Some(&b) = memo.get(&p) {
        return b;
    }
    let k = arena.kind(p);
    let b = match k {
        PK::X(_)
        | PK::WX(_)
        | PK::F(_)
        | PK::G(_)
        | PK::U(..)
        | PK::R(..)
        | PK::FB(..)
        | PK::GB(..)
        | PK::UB(..)
        | PK::RB(..) => false,
        _ => {
            let (a, c) = k.children();
            a.is_none_or(|a| present(arena, a, memo)) && c.is_none_or(|c| present(arena, c, memo))
        }
    };
    memo.insert(p, b);
    b
}

/// A formula compiled for monitoring. Immutable (and `Sync`): the lazily
/// built states live in a [`CoreCache`], so one automaton can serve many
/// threads, each with its own cache.
#[derive(Clone, Debug)]
pub(crate) struct Core {
    arena: Arena,
    roots: [P; 2],
    slots: Vec<Slot>,
    slot_of: FxMap<P, u32>,
    slot_count: usize,
    atoms: usize,
    /// Dense stride `3^m`, or 0 for the sparse table.
    stride: usize,
    /// Letter code with every atom unknown.
    unknown_code: Code,
}

#[derive(Clone, Copy, Debug, Default)]
struct Info {
    /// bit 0: t accepts, bit 1: f accepts, bit 2: start state.
    acc: u8,
    /// 0 unknown, 1 live, 2 dead.
    live: u8,
    /// 0 unknown, 1 satisfied for good, 2 not.
    sfg: u8,
    /// Atoms read by this state's transitions, once known.
    support: Option<u64>,
    /// 0 unknown, 1 reaches a cycle of accepting states, 2 not shown
    /// ([`CoreCache::persists`]).
    perst: u8,
}

/// Most transitions [`CoreCache::persists`] explores.
const PERSIST_BUDGET: usize = 4096;

/// [`Graph`] view of one DFA and its cache.
struct CoreGraph<'a> {
    aut: &'a Core,
    c: &'a mut CoreCache,
}

impl Graph for CoreGraph<'_> {
    fn atoms(&self) -> usize {
        self.aut.atoms
    }
    fn support(&mut self, q: u32) -> u64 {
        self.c.support(self.aut, q)
    }
    fn goal_letter(&mut self, q: u32) -> Option<Code> {
        self.c.goal_letter(self.aut, q)
    }
    fn constant_live(&mut self, q: u32) -> bool {
        self.c.constant_live(self.aut, q)
    }
    fn next(&mut self, q: u32, code: Code) -> u32 {
        self.c.next_code(self.aut, q, code)
    }
    fn quick_live(&mut self, q: u32) -> Option<bool> {
        self.c.quick_live(q)
    }
    fn mark_live(&mut self, q: u32, live: bool) {
        if let Some(i) = self.c.info.get_mut(q as usize) {
            i.live = if live { 1 } else { 2 };
        }
    }
    fn accepts(&mut self, q: u32) -> bool {
        self.c.acc(q) & (ACC_T | START) == ACC_T
    }
}

pub(crate) const ACC_T: u8 = 1;
pub(crate) const ACC_F: u8 = 2;
pub(crate) const START: u8 = 4;
const VERDICT_UNSET: u8 = u8::MAX;

/// The mutable, lazily built part of an [`Core`]: states, transitions
/// and per-state verdicts. Create one per automaton (and per thread) with
/// [`Core::create_cache`] and reuse it across traces; it only grows,
/// by at most the number of DFA states reachable on the letters seen.
#[derive(Clone, Debug)]
pub(crate) struct CoreCache {
    arena: Arena,
    res: Residuals,
    states: HashCons<Box<[u32]>>,
    /// Scratch memos of [`Step`], kept to reuse their allocations.
    node_memo: FxMap<P, (bool, ResId)>,
    res_memo: FxMap<ResId, (bool, ResId)>,
    info: Vec<Info>,
    verdict: Vec<u8>,
    dense: Vec<u32>,
    sparse: FxMap<(u32, Code), u32>,
}

impl Core {
    /// Compile `f` (at most [`crate::MAX_ATOMS`] atoms, checked by the
    /// caller). Cheap: only the translation is built; states are built on
    /// demand.
    pub(crate) fn new(f: &Formula) -> Core {
        let m = f.atoms().len();
        let mut arena = Arena::new();
        let (t, fr) = translate(f, &mut arena);
        // Collect past nodes reachable from the roots.
        let mut seen = vec![false; arena.nodes.len()];
        let mut stack = vec![t, fr];
        let mut past = Vec::new();
        while let Some(p) = stack.pop() {
            if std::mem::replace(&mut seen[p as usize], true) {
                continue;
            }
            let k = arena.kind(p);
            if k.is_past() {
                past.push(p);
            }
            let (a, b) = k.children();
            stack.extend(a);
            stack.extend(b);
        }
        past.sort_unstable();
        let mut slots = Vec::new();
        let mut slot_of = FxMap::default();
        let mut base = 0u32;
        let mut memo = HashMap::new();
        for p in past {
            let (len, init, counter) = match arena.kind(p) {
                PK::Y(_) | PK::O(_) | PK::S(..) => (1, RFALSE, None),
                PK::Z(_) | PK::H(_) | PK::T(..) => (1, RTRUE, None),
                PK::OB(a, lo, hi) | PK::HB(a, lo, hi) => {
                    let once = matches!(arena.kind(p), PK::OB(..));
                    let init = if once { RFALSE } else { RTRUE };
                    if present(&arena, a, &mut memo) {
                        let ind = lo.saturating_sub(1);
                        let c = Counter {
                            ind,
                            glen: hi - ind,
                            once,
                        };
                        (ind + 1, init, Some(c))
                    } else {
                        (hi, init, None)
                    }
                }
                _ => continue,
            };
            slot_of.insert(p, slots.len() as u32);
            slots.push(Slot {
                node: p,
                base,
                len,
                init,
                counter,
            });
            base += len;
        }
        let stride = if m <= DENSE_MAX_ATOMS {
            3usize.pow(m as u32)
        } else {
            0
        };
        let unknown_code = (0..m).fold(0 as Code, |c, _| c * 3 + 2);
        Core {
            arena,
            roots: [t, fr],
            slots,
            slot_of,
            slot_count: base as usize,
            atoms: m,
            stride,
            unknown_code,
        }
    }

    /// A fresh cache for this automaton.
    #[must_use]
    pub(crate) fn create_cache(&self) -> CoreCache {
        let mut c = CoreCache {
            arena: self.arena.clone(),
            res: Residuals::new(),
            states: HashCons::default(),
            node_memo: FxMap::default(),
            res_memo: FxMap::default(),
            info: Vec::new(),
            verdict: Vec::new(),
            dense: Vec::new(),
            sparse: FxMap::default(),
        };
        let rt = obl(&mut c.arena, &mut c.res, self.roots[0]);
        let rf = obl(&mut c.arena, &mut c.res, self.roots[1]);
        let mut key = vec![u32::from(START), rt, rf];
        for s in &self.slots {
            match s.counter {
                Some(c) => {
                    key.extend(std::iter::repeat_n(s.init, c.ind as usize));
                    key.push(NONE);
                }
                None => key.extend(std::iter::repeat_n(s.init, s.len as usize)),
            }
        }
        c.intern_state(self, key);
        c
    }
}

/// The letter of a code (`atoms` values).
pub(crate) fn decode(mut code: Code, atoms: usize) -> Vec<Tri> {
    let mut v = Vec::with_capacity(atoms);
    for _ in 0..atoms {
        v.push(match code % 3 {
            0 => Tri::False,
            1 => Tri::True,
            _ => Tri::Unknown,
        });
        code /= 3;
    }
    v
}

/// The residual "`p` holds at the step this residual is evaluated at".
fn obl(arena: &mut Arena, res: &mut Residuals, p: P) -> ResId {
    match arena.kind(p) {
        PK::True => RTRUE,
        PK::False => RFALSE,
        PK::And(a, b) => {
            let x = obl(arena, res, a);
            let y = obl(arena, res, b);
            res.and(arena, x, y)
        }
        PK::Or(a, b) => {
            let x = obl(arena, res, a);
            let y = obl(arena, res, b);
            res.or(arena, x, y)
        }
        _ => res.single(p),
    }
}

/// Depth-first search for an assignment of `bits` under which the value-
/// if-last of residual `r` is `True` (then `ev.asg` holds it, unassigned
/// atoms counting as false). `budget` bounds the number of evaluations.
fn dpll(ev: &mut LastValue<'_>, r: ResId, bits: &[usize], i: usize, budget: &mut u32) -> bool {
    if *budget == 0 {
        return false;
    }
    *budget -= 1;
    ev.memo.clear();
    match ev.res(r) {
        Tri::True => return true,
        Tri::False => return false,
        Tri::Unknown => {}
    }
    let Some(&k) = bits.get(i) else {
        return false;
    };
    for v in [Tri::True, Tri::False] {
        ev.asg[k] = v;
        if dpll(ev, r, bits, i + 1, budget) {
            return true;
        }
    }
    ev.asg[k] = Tri::Unknown;
    false
}

/// The value-if-last (the `L` of [`Step::node_lp`]) of residuals and nodes
/// in one state, under a partial assignment (`Unknown` = not assigned), in
/// Kleene logic: sound for every completion of the assignment.
struct LastValue<'a> {
    aut: &'a Core,
    arena: &'a Arena,
    res: &'a Residuals,
    slots: &'a [u32],
    asg: Vec<Tri>,
    memo: FxMap<P, Tri>,
    /// Atoms read so far (bit `k`: atom `k`).
    reads: u64,
}

impl LastValue<'_> {
    fn res(&mut self, r: ResId) -> Tri {
        let mut acc = Tri::False;
        for term in self.res.terms(r) {
            let mut t = Tri::True;
            for &o in term.iter() {
                t = t & self.node(o);
                if t == Tri::False {
                    break;
                }
            }
            acc = acc | t;
            if acc == Tri::True {
                break;
            }
        }
        acc
    }

    fn slot(&mut self, node: P, k: u32) -> Tri {
        let s = self
            .aut
            .slot_of
            .get(&node)
            .map(|&i| &self.aut.slots[i as usize]);
        let r = s
            .and_then(|s| self.slots.get((s.base + k) as usize).copied())
            .unwrap_or(RFALSE);
        self.res(r)
    }

    fn counter(&self, node: P) -> Option<bool> {
        let s = &self.aut.slots[*self.aut.slot_of.get(&node)? as usize];
        let c = s.counter?;
        Some(
            self.slots
                .get((s.base + c.ind) as usize)
                .copied()
                .unwrap_or(NONE)
                != NONE,
        )
    }

    fn node(&mut self, n: P) -> Tri {
        if let Some(&v) = self.memo.get(&n) {
            return v;
        }
        use PK::*;
        let v = match self.arena.kind(n) {
            False | NotLast | X(_) => Tri::False,
            True | Last | WX(_) => Tri::True,
            Lit(l) => {
                self.reads |= 1u64.checked_shl(l / 2).unwrap_or(0);
                let v = self
                    .asg
                    .get((l / 2) as usize)
                    .copied()
                    .unwrap_or(Tri::Unknown);
                if l % 2 == 0 { v } else { !v }
            }
            And(a, b) => self.node(a) & self.node(b),
            Or(a, b) => self.node(a) | self.node(b),
            F(a) | G(a) => self.node(a),
            U(_, b) | R(_, b) => self.node(b),
            FB(a, lo, _) => {
                if lo == 0 {
                    self.node(a)
                } else {
                    Tri::False
                }
            }
            GB(a, lo, _) => {
                if lo == 0 {
                    self.node(a)
                } else {
                    Tri::True
                }
            }
            UB(_, b, lo, _) => {
                if lo == 0 {
                    self.node(b)
                } else {
                    Tri::False
                }
            }
            RB(_, b, lo, _) => {
                if lo == 0 {
                    self.node(b)
                } else {
                    Tri::True
                }
            }
            Y(_) | Z(_) => self.slot(n, 0),
            O(a) => self.node(a) | self.slot(n, 0),
            H(a) => self.node(a) & self.slot(n, 0),
            S(a, b) => self.node(b) | (self.node(a) & self.slot(n, 0)),
            T(a, b) => self.node(b) & (self.node(a) | self.slot(n, 0)),
            OB(a, lo, hi) => match self.counter(n) {
                Some(seen) => Tri::from(seen) | if lo == 0 { self.node(a) } else { Tri::False },
                None => {
                    let mut v = if lo == 0 { self.node(a) } else { Tri::False };
                    for k in lo.max(1)..=hi {
                        v = v | self.slot(n, k - 1);
                    }
                    v
                }
            },
            HB(a, lo, hi) => match self.counter(n) {
                Some(seen) => Tri::from(!seen) & if lo == 0 { self.node(a) } else { Tri::True },
                None => {
                    let mut v = if lo == 0 { self.node(a) } else { Tri::True };
                    for k in lo.max(1)..=hi {
                        v = v & self.slot(n, k - 1);
                    }
                    v
                }
            },
        };
        self.memo.insert(n, v);
        v
    }
}

/// Node evaluations one [`CoreCache::constant_live`] may spend, over all
/// its DPLL calls.
const CONST_WORK: u32 = 1 << 18;

/// The longest constant continuation [`CoreCache::constant_live`] tries.
const CONST_MAX_LEN: u32 = 1 << 14;

/// The value of residuals and nodes at the first step of a continuation
/// that repeats one letter `r` times and then ends (`r >= 1`), under a
/// partial assignment of that letter (`Unknown` = not assigned), in
/// Kleene logic: sound for every completion. A past node is `Unknown`
/// (its value is some Boolean: sound too). The two-valued meanings are
/// those of [`PK`]; a step `j` later has `r - j` steps left.
struct ConstValue<'a> {
    arena: &'a Arena,
    res: &'a Residuals,
    asg: Vec<Tri>,
    memo: FxMap<(P, u32), Tri>,
    /// Atoms read so far (bit `k`: atom `k`).
    reads: u64,
    /// Evaluations left; at 0 every value is `Unknown`.
    work: u32,
}

impl ConstValue<'_> {
    fn res(&mut self, r: ResId, len: u32) -> Tri {
        let mut acc = Tri::False;
        for term in self.res.terms(r) {
            let mut t = Tri::True;
            for &o in term.iter() {
                t = t & self.node(o, len);
                if t == Tri::False {
                    break;
                }
            }
            acc = acc | t;
            if acc == Tri::True {
                break;
            }
        }
        acc
    }

    /// `until` true: `b` at some step `j` in `lo ..= min(hi, r - 1)` with
    /// `a` at every step before it (`a = None`: no condition). `until`
    /// false, the dual: `b` at every such step unless `a` at a step before
    /// it (`a = None`: no release).
    fn window(&mut self, until: bool, a: Option<P>, b: P, lo: u32, hi: u32, r: u32) -> Tri {
        // For `U`: acc = acc ∨ (pre ∧ b), pre = pre ∧ a; for `R` the dual.
        let (join, meet) = if until {
            (
                Tri::or as fn(Tri, Tri) -> Tri,
                Tri::and as fn(Tri, Tri) -> Tri,
            )
        } else {
            (
                Tri::and as fn(Tri, Tri) -> Tri,
                Tri::or as fn(Tri, Tri) -> Tri,
            )
        };
        let (unit, zero) = (Tri::from(!until), Tri::from(until));
        let (mut acc, mut pre) = (unit, Tri::from(until));
        // Without a condition the steps before the window do not matter.
        let from = if a.is_some() { 0 } else { lo };
        for j in from..=hi.min(r - 1) {
            if j >= lo {
                acc = join(acc, meet(pre, self.node(b, r - j)));
            }
            if let Some(a) = a {
                pre = meet(pre, self.node(a, r - j));
            }
            if acc == zero || pre == unit {
                break;
            }
        }
        acc
    }

    fn node(&mut self, n: P, r: u32) -> Tri {
        if let Some(&v) = self.memo.get(&(n, r)) {
            return v;
        }
        if self.work == 0 {
            return Tri::Unknown;
        }
        self.work -= 1;
        use PK::*;
        const ALL: u32 = u32::MAX;
        let v = match self.arena.kind(n) {
            False => Tri::False,
            True => Tri::True,
            Last => Tri::from(r == 1),
            NotLast => Tri::from(r > 1),
            Lit(l) => {
                self.reads |= 1u64.checked_shl(l / 2).unwrap_or(0);
                let v = self
                    .asg
                    .get((l / 2) as usize)
                    .copied()
                    .unwrap_or(Tri::Unknown);
                if l % 2 == 0 { v } else { !v }
            }
            And(a, b) => self.node(a, r) & self.node(b, r),
            Or(a, b) => self.node(a, r) | self.node(b, r),
            X(a) => {
                if r > 1 {
                    self.node(a, r - 1)
                } else {
                    Tri::False
                }
            }
            WX(a) => {
                if r > 1 {
                    self.node(a, r - 1)
                } else {
                    Tri::True
                }
            }
            F(a) => self.window(true, None, a, 0, ALL, r),
            G(a) => self.window(false, None, a, 0, ALL, r),
            U(a, b) => self.window(true, Some(a), b, 0, ALL, r),
            R(a, b) => self.window(false, Some(a), b, 0, ALL, r),
            FB(a, lo, hi) => self.window(true, None, a, lo, hi, r),
            GB(a, lo, hi) => self.window(false, None, a, lo, hi, r),
            UB(a, b, lo, hi) => self.window(true, Some(a), b, lo, hi, r),
            RB(a, b, lo, hi) => self.window(false, Some(a), b, lo, hi, r),
            Y(_) | Z(_) | O(_) | H(_) | S(..) | T(..) | OB(..) | HB(..) => Tri::Unknown,
        };
        self.memo.insert((n, r), v);
        v
    }
}

/// [`dpll`] over a [`ConstValue`] at one length.
fn dpll_const(ev: &mut ConstValue<'_>, r: ResId, len: u32, bits: &[usize], i: usize) -> bool {
    if ev.work == 0 {
        return false;
    }
    ev.memo.clear();
    match ev.res(r, len) {
        Tri::True => return ev.work > 0,
        Tri::False => return false,
        Tri::Unknown => {}
    }
    let Some(&k) = bits.get(i) else {
        return false;
    };
    for v in [Tri::True, Tri::False] {
        ev.asg[k] = v;
        if dpll_const(ev, r, len, bits, i + 1) {
            return true;
        }
    }
    ev.asg[k] = Tri::Unknown;
    false
}

/// The steps a node looks ahead at most along one path of its operands:
/// a window's `lo` plus its operand's, a next's 1 plus its operand's
/// (saturating).
fn horizon(arena: &Arena, n: P, memo: &mut FxMap<P, u32>) -> u32 {
    if let Some(&h) = memo.get(&n) {
        return h;
    }
    use PK::*;
    let (a, b) = arena.kind(n).children();
    let below = a
        .map_or(0, |a| horizon(arena, a, memo))
        .max(b.map_or(0, |b| horizon(arena, b, memo)));
    let own = match arena.kind(n) {
        X(_) | WX(_) => 1,
        FB(_, lo, _) | GB(_, lo, _) | UB(_, _, lo, _) | RB(_, _, lo, _) => lo,
        _ => 0,
    };
    let h = below.saturating_add(own);
    memo.insert(n, h);
    h
}

/// Evaluation of one transition.
struct Step<'a> {
    aut: &'a Core,
    arena: &'a mut Arena,
    res: &'a mut Residuals,
    letter: &'a [Tri],
    slots: &'a [u32],
    node_memo: FxMap<P, (bool, ResId)>,
    res_memo: FxMap<ResId, (bool, ResId)>,
    reads: u64,
}

impl Step<'_> {
    fn obl(&mut self, p: P) -> ResId {
        obl(self.arena, self.res, p)
    }

    fn mk_obl(&mut self, k: PK) -> ResId {
        let p = self.arena.mk(k);
        self.obl(p)
    }

    /// The counter of a compressed bounded past node, and whether it is set.
    fn counter(&self, node: P) -> Option<(Counter, bool)> {
        let s = &self.aut.slots[*self.aut.slot_of.get(&node)? as usize];
        let c = s.counter?;
        let v = self
            .slots
            .get((s.base + c.ind) as usize)
            .copied()
            .unwrap_or(NONE);
        Some((c, v != NONE))
    }

    fn slot_lp(&mut self, node: P, k: u32) -> (bool, ResId) {
        let slot = self
            .aut
            .slot_of
            .get(&node)
            .map(|&i| &self.aut.slots[i as usize]);
        let r = slot
            .and_then(|s| self.slots.get((s.base + k) as usize).copied())
            .unwrap_or(RFALSE);
        self.res_lp(r)
    }

    /// `(L, P)` of a residual.
    fn res_lp(&mut self, r: ResId) -> (bool, ResId) {
        if let Some(&v) = self.res_memo.get(&r) {
            return v;
        }
        // Residuals are immutable once interned (evaluating nodes only adds
        // new ones), so the terms are read by index instead of copied.
        let n = self.res.terms(r).len();
        let mut l = false;
        let mut ps = Vec::with_capacity(n);
        for i in 0..n {
            let mut lt = true;
            let mut pt = RTRUE;
            let len = self.res.terms(r).get(i).map_or(0, |t| t.len());
            for j in 0..len {
                let Some(&o) = self.res.terms(r).get(i).and_then(|t| t.get(j)) else {
                    break;
                };
                let (lo, po) = self.node_lp(o);
                lt &= lo;
                pt = self.res.and(self.arena, pt, po);
            }
            l |= lt;
            ps.push(pt);
        }
        let p = self.res.or_many(self.arena, &ps);
        self.res_memo.insert(r, (l, p));
        (l, p)
    }

    /// `(L, P)` of a node: its value here if this is the last step, and its
    /// residual for the next step otherwise.
    fn node_lp(&mut self, n: P) -> (bool, ResId) {
        if let Some(&v) = self.node_memo.get(&n) {
            return v;
        }
        use PK::*;
        let r = match self.arena.kind(n) {
            False => (false, RFALSE),
            True => (true, RTRUE),
            Lit(l) => {
                let atom = (l / 2) as usize;
                self.reads |= 1 << atom;
                let v = self.letter.get(atom).copied().unwrap_or(Tri::Unknown);
                let b = if l % 2 == 0 {
                    v == Tri::True
                } else {
                    v == Tri::False
                };
                (b, Residuals::constant(b))
            }
            Last => (true, RFALSE),
            NotLast => (false, RTRUE),
            And(a, b) => {
                let (la, pa) = self.node_lp(a);
                let (lb, pb) = self.node_lp(b);
                (la && lb, self.res.and(self.arena, pa, pb))
            }
            Or(..) => {
                // A chain of `Or` nodes (the `f` rail of a conjunction of
                // rules) is one n-ary disjunction: interned once.
                let mut leaves = Vec::new();
                let mut stack = vec![n];
                while let Some(x) = stack.pop() {
                    match self.arena.kind(x) {
                        Or(a, b) => {
                            stack.push(b);
                            stack.push(a);
                        }
                        _ => leaves.push(x),
                    }
                }
                let mut l = false;
                let mut ps = Vec::with_capacity(leaves.len());
                for x in leaves {
                    let (lx, px) = self.node_lp(x);
                    l |= lx;
                    ps.push(px);
                }
                (l, self.res.or_many(self.arena, &ps))
            }
            X(a) => (false, self.obl(a)),
            WX(a) => (true, self.obl(a)),
            F(a) => {
                let (la, pa) = self.node_lp(a);
                let o = self.obl(n);
                (la, self.res.or(self.arena, pa, o))
            }
            G(a) => {
                let (la, pa) = self.node_lp(a);
                let o = self.obl(n);
                (la, self.res.and(self.arena, pa, o))
            }
            U(a, b) => {
                let (_, pa) = self.node_lp(a);
                let (lb, pb) = self.node_lp(b);
                let o = self.obl(n);
                let keep = self.res.and(self.arena, pa, o);
                (lb, self.res.or(self.arena, pb, keep))
            }
            R(a, b) => {
                let (_, pa) = self.node_lp(a);
                let (lb, pb) = self.node_lp(b);
                let o = self.obl(n);
                let keep = self.res.or(self.arena, pa, o);
                (lb, self.res.and(self.arena, pb, keep))
            }
            FB(a, lo, hi) => {
                let (la, pa) = self.node_lp(a);
                if lo == 0 {
                    let nx = if hi > 0 {
                        self.mk_obl(FB(a, 0, hi - 1))
                    } else {
                        RFALSE
                    };
                    (la, self.res.or(self.arena, pa, nx))
                } else {
                    (false, self.mk_obl(FB(a, lo - 1, hi - 1)))
                }
            }
            GB(a, lo, hi) => {
                let (la, pa) = self.node_lp(a);
                if lo == 0 {
                    let nx = if hi > 0 {
                        self.mk_obl(GB(a, 0, hi - 1))
                    } else {
                        RTRUE
                    };
                    (la, self.res.and(self.arena, pa, nx))
                } else {
                    (true, self.mk_obl(GB(a, lo - 1, hi - 1)))
                }
            }
            UB(a, b, lo, hi) => {
                let (_, pa) = self.node_lp(a);
                let (lb, pb) = self.node_lp(b);
                if lo == 0 {
                    let nx = if hi > 0 {
                        self.mk_obl(UB(a, b, 0, hi - 1))
                    } else {
                        RFALSE
                    };
                    let keep = self.res.and(self.arena, pa, nx);
                    (lb, self.res.or(self.arena, pb, keep))
                } else {
                    let nx = self.mk_obl(UB(a, b, lo - 1, hi - 1));
                    (false, self.res.and(self.arena, pa, nx))
                }
            }
            RB(a, b, lo, hi) => {
                let (_, pa) = self.node_lp(a);
                let (lb, pb) = self.node_lp(b);
                if lo == 0 {
                    let nx = if hi > 0 {
                        self.mk_obl(RB(a, b, 0, hi - 1))
                    } else {
                        RTRUE
                    };
                    let keep = self.res.or(self.arena, pa, nx);
                    (lb, self.res.and(self.arena, pb, keep))
                } else {
                    let nx = self.mk_obl(RB(a, b, lo - 1, hi - 1));
                    (true, self.res.or(self.arena, pa, nx))
                }
            }
            Y(a) | Z(a) => {
                self.node_lp(a);
                self.slot_lp(n, 0)
            }
            O(a) => {
                let (la, pa) = self.node_lp(a);
                let (ls, ps) = self.slot_lp(n, 0);
                (la || ls, self.res.or(self.arena, pa, ps))
            }
            H(a) => {
                let (la, pa) = self.node_lp(a);
                let (ls, ps) = self.slot_lp(n, 0);
                (la && ls, self.res.and(self.arena, pa, ps))
            }
            S(a, b) => {
                let (la, pa) = self.node_lp(a);
                let (lb, pb) = self.node_lp(b);
                let (ls, ps) = self.slot_lp(n, 0);
                let keep = self.res.and(self.arena, pa, ps);
                (lb || (la && ls), self.res.or(self.arena, pb, keep))
            }
            T(a, b) => {
                let (la, pa) = self.node_lp(a);
                let (lb, pb) = self.node_lp(b);
                let (ls, ps) = self.slot_lp(n, 0);
                let keep = self.res.or(self.arena, pa, ps);
                (lb && (la || ls), self.res.and(self.arena, pb, keep))
            }
            OB(a, lo, _) | HB(a, lo, _) if self.counter(n).is_some() => {
                let (la, pa) = self.node_lp(a);
                debug_assert!(pa == RTRUE || pa == RFALSE, "present child");
                let (once, seen) = self.counter(n).map_or((true, false), |(c, v)| (c.once, v));
                let (l, p) = if once {
                    (lo == 0 && la || seen, lo == 0 && pa == RTRUE || seen)
                } else {
                    ((lo != 0 || la) && !seen, (lo != 0 || pa == RTRUE) && !seen)
                };
                (l, Residuals::constant(p))
            }
            OB(a, lo, hi) => {
                let (la, pa) = self.node_lp(a);
                let (mut l, mut p) = if lo == 0 { (la, pa) } else { (false, RFALSE) };
                for k in lo.max(1)..=hi {
                    let (ls, ps) = self.slot_lp(n, k - 1);
                    l |= ls;
                    p = self.res.or(self.arena, p, ps);
                }
                (l, p)
            }
            HB(a, lo, hi) => {
                let (la, pa) = self.node_lp(a);
                let (mut l, mut p) = if lo == 0 { (la, pa) } else { (true, RTRUE) };
                for k in lo.max(1)..=hi {
                    let (ls, ps) = self.slot_lp(n, k - 1);
                    l &= ls;
                    p = self.res.and(self.arena, p, ps);
                }
                (l, p)
            }
        };
        self.node_memo.insert(n, r);
        r
    }
}

impl CoreCache {
    fn intern_state(&mut self, aut: &Core, key: Vec<u32>) -> u32 {
        let h = fx_hash(&key[..]);
        if let Some(s) = self.states.find(h, |k| k[..] == key[..]) {
            return s;
        }
        let acc = key.first().copied().unwrap_or(0) as u8;
        let id = self.states.push(h, key.into_boxed_slice());
        self.info.push(Info {
            acc,
            ..Info::default()
        });
        self.verdict.push(VERDICT_UNSET);
        if aut.stride > 0 {
            self.dense.resize(self.dense.len() + aut.stride, UNSET);
        }
        id
    }

    /// Transition on a letter code, cached.
    #[inline]
    pub(crate) fn next_code(&mut self, aut: &Core, from: u32, code: Code) -> u32 {
        let from = if (from as usize) < self.states.len() {
            from
        } else {
            0
        };
        if aut.stride > 0 {
            let i = from as usize * aut.stride + code as usize;
            if let Some(&t) = self.dense.get(i)
                && t != UNSET
            {
                return t;
            }
        } else if let Some(&t) = self.sparse.get(&(from, code)) {
            return t;
        }
        self.compute(aut, from, code).0
    }

    /// Build the transition `from --code-->`; returns the target and the
    /// atoms read.
    fn compute(&mut self, aut: &Core, from: u32, code: Code) -> (u32, u64) {
        let letter = decode(code, aut.atoms);
        let key = self.states.get(from).cloned().unwrap_or_default();
        let mut node_memo = std::mem::take(&mut self.node_memo);
        let mut res_memo = std::mem::take(&mut self.res_memo);
        node_memo.clear();
        res_memo.clear();
        let mut st = Step {
            aut,
            arena: &mut self.arena,
            res: &mut self.res,
            letter: &letter,
            slots: key.get(3..).unwrap_or(&[]),
            node_memo,
            res_memo,
            reads: 0,
        };
        let (lt, pt) = st.res_lp(key[1]);
        let (lf, pf) = st.res_lp(key[2]);
        let mut new_key = Vec::with_capacity(key.len());
        new_key.push(u32::from(lt) | u32::from(lf) << 1);
        new_key.push(pt);
        new_key.push(pf);
        for s in &aut.slots {
            match st.arena.kind(s.node) {
                PK::Y(a) | PK::Z(a) => {
                    let (_, pa) = st.node_lp(a);
                    new_key.push(pa);
                }
                PK::OB(a, ..) | PK::HB(a, ..) if s.counter.is_some() => {
                    let c = s.counter.unwrap_or(Counter {
                        ind: 0,
                        glen: 0,
                        once: true,
                    });
                    let (_, pa) = st.node_lp(a);
                    let old = |k: u32| st.slots.get((s.base + k) as usize).copied();
                    let moving_in = if c.ind == 0 { Some(pa) } else { old(c.ind - 1) };
                    let count = old(c.ind).unwrap_or(NONE);
                    if c.ind > 0 {
                        new_key.push(pa);
                        for k in 1..c.ind {
                            new_key.push(old(k - 1).unwrap_or(s.init));
                        }
                    }
                    let hit = moving_in == Some(if c.once { RTRUE } else { RFALSE });
                    new_key.push(if hit {
                        0
                    } else if count == NONE || count + 1 >= c.glen {
                        NONE
                    } else {
                        count + 1
                    });
                }
                PK::OB(a, ..) | PK::HB(a, ..) => {
                    let (_, pa) = st.node_lp(a);
                    new_key.push(pa);
                    for k in 1..s.len {
                        let (_, pk) = st.slot_lp(s.node, k - 1);
                        new_key.push(pk);
                    }
                }
                _ => {
                    let (_, p) = st.node_lp(s.node);
                    new_key.push(p);
                }
            }
        }
        let reads = st.reads;
        self.node_memo = st.node_memo;
        self.res_memo = st.res_memo;
        debug_assert_eq!(new_key.len(), 3 + aut.slot_count);
        let to = self.intern_state(aut, new_key);
        if aut.stride > 0 {
            let i = from as usize * aut.stride + code as usize;
            if let Some(slot) = self.dense.get_mut(i) {
                *slot = to;
            }
        } else {
            self.sparse.insert((from, code), to);
        }
        if let Some(info) = self.info.get_mut(from as usize) {
            info.support = Some(reads);
        }
        (to, reads)
    }

    pub(crate) fn support(&mut self, aut: &Core, q: u32) -> u64 {
        if let Some(s) = self.info[q as usize].support {
            return s;
        }
        // Reading the all-false letter records the support (and caches
        // that transition); the support does not depend on the letter.
        self.compute(aut, q, 0).1
    }

    /// Liveness of `q` when it is decided without a search: known already,
    /// `t`-accepting (the empty continuation), or a `t` residual of false
    /// (no continuation) or true (any one-step continuation).
    fn quick_live(&self, q: u32) -> Option<bool> {
        let info = self.info[q as usize];
        match info.live {
            1 => return Some(true),
            2 => return Some(false),
            _ => {}
        }
        if info.acc & (ACC_T | START) == ACC_T {
            return Some(true);
        }
        match self.states.get(q).and_then(|k| k.get(1)).copied() {
            Some(RFALSE) => Some(false),
            Some(RTRUE) => Some(true),
            _ => None,
        }
    }

    /// Decide the liveness of `q` ([`search::ensure_live`]).
    pub(crate) fn ensure_live(&mut self, aut: &Core, q: u32) {
        search::ensure_live(&mut CoreGraph { aut, c: self }, q);
    }

    /// Whether `q` is live (deciding it first).
    pub(crate) fn is_live(&mut self, aut: &Core, q: u32) -> bool {
        self.ensure_live(aut, q);
        self.info[q as usize].live == 1
    }

    /// A two-valued continuation from `q` that makes the formula true, as
    /// letter codes ([`search::witness`]: the shortest when found within
    /// its budget).
    pub(crate) fn witness(&mut self, aut: &Core, q: u32) -> Option<Vec<Code>> {
        search::witness(&mut CoreGraph { aut, c: self }, q)
    }

    /// The acceptance bits of `q` (`ACC_T`, `ACC_F`, `START`).
    pub(crate) fn acc(&self, q: u32) -> u8 {
        self.info.get(q as usize).map_or(0, |i| i.acc)
    }

    /// The greatest set of explored, fully expanded, `t`-accepting states
    /// each with a successor in the set (`order[i]` has successors
    /// `succ[i]`; `index` inverts `order`).
    fn accepting_core(
        &self,
        order: &[u32],
        index: &FxMap<u32, usize>,
        succ: &[Vec<u32>],
    ) -> Vec<bool> {
        let n = succ.len();
        let mut inside: Vec<bool> = (0..n)
            .map(|i| self.acc(order[i]) & (ACC_T | START) == ACC_T)
            .collect();
        loop {
            let mut changed = false;
            for i in 0..n {
                if inside[i]
                    && !succ[i]
                        .iter()
                        .any(|t| index.get(t).is_some_and(|&j| j < n && inside[j]))
                {
                    inside[i] = false;
                    changed = true;
                }
            }
            if !changed {
                return inside;
            }
        }
    }

    /// Whether some two-valued path from `q` reaches a cycle of
    /// `t`-accepting states, so that the formula is true after every
    /// long enough continuation along it: the lengths at which a
    /// continuation can make the formula true include all large enough
    /// ones. (A live state need not persist: `F[0,2] Last` is true only on
    /// short traces.) Decided by a breadth-first exploration of at most
    /// [`PERSIST_BUDGET`] transitions and a greatest fixpoint over the
    /// explored states whose successors were all explored: `true` is a
    /// proof; `false` means "not shown" (the caller then falls back to an
    /// exact search).
    pub(crate) fn persists(&mut self, aut: &Core, q: u32) -> bool {
        match self.info[q as usize].perst {
            1 => return true,
            2 => return false,
            _ => {}
        }
        let mut order: Vec<u32> = vec![q];
        let mut index: FxMap<u32, usize> = FxMap::default();
        index.insert(q, 0);
        let mut succ: Vec<Vec<u32>> = Vec::new();
        let mut budget = PERSIST_BUDGET;
        let mut check_at = 1;
        let inside = loop {
            let expanded = succ.len();
            let stuck = match order.get(expanded) {
                None => true,
                Some(&s) => {
                    let supp = self.support(aut, s);
                    let bits: Vec<usize> = bits_of(supp, aut.atoms);
                    let letters = 1usize.checked_shl(bits.len() as u32).unwrap_or(usize::MAX);
                    if letters > budget {
                        true
                    } else {
                        budget -= letters;
                        let mut out = Vec::with_capacity(letters);
                        for mask in 0..letters as u128 {
                            let t = self.next_code(aut, s, mask_code(&bits, mask));
                            if let std::collections::hash_map::Entry::Vacant(e) = index.entry(t) {
                                e.insert(order.len());
                                order.push(t);
                            }
                            out.push(t);
                        }
                        succ.push(out);
                        false
                    }
                }
            };
            // The fixpoint at doubling sizes (and at the end): a cycle
            // near `q` is found without exploring the whole budget.
            if stuck || succ.len() >= check_at {
                check_at = succ.len() * 2;
                let inside = self.accepting_core(&order, &index, &succ);
                if stuck || inside.iter().any(|&b| b) {
                    break inside;
                }
            }
        };
        let found = inside.iter().any(|&b| b);
        // Every explored state is reachable from `q`; the states of the
        // fixpoint persist themselves.
        self.info[q as usize].perst = if found { 1 } else { 2 };
        for (i, &b) in inside.iter().enumerate() {
            if b {
                self.info[order[i] as usize].perst = 1;
            }
        }
        found
    }

    /// A two-valued letter after which, from `q`, the formula would be true
    /// if the trace ended there, or `None` if there is none (or the DPLL
    /// budget ran out; the caller then enumerates letters). The value-if-
    /// last of `q`'s `t` residual is a positive function of the letter's
    /// literals, evaluated in Kleene logic under a partial assignment:
    /// `True` means every completion makes it true.
    ///
    /// The DPLL branches only on the atoms the value-if-last reads when no
    /// atom is assigned: Kleene evaluation only skips a node behind a value
    /// that no assignment changes, so the value depends on those atoms
    /// alone (and no transition has to be built to find them).
    pub(crate) fn goal_letter(&mut self, aut: &Core, q: u32) -> Option<Code> {
        let key: &[u32] = self.states.get(q).map_or(&[], |k| &k[..]);
        let root = key.get(1).copied().unwrap_or(RFALSE);
        let mut ev = LastValue {
            aut,
            arena: &self.arena,
            res: &self.res,
            slots: key.get(3..).unwrap_or(&[]),
            asg: vec![Tri::Unknown; aut.atoms],
            memo: FxMap::default(),
            reads: 0,
        };
        ev.res(root);
        let read = ev.reads;
        let bits: Vec<usize> = bits_of(read, aut.atoms);
        let mut budget = 1u32 << 14;
        let ok = dpll(&mut ev, root, &bits, 0, &mut budget);
        ok.then(|| {
            ev.asg
                .iter()
                .enumerate()
                .rev()
                .fold(0 as Code, |c, (_, &v)| {
                    c * 3 + if v == Tri::True { 1 } else { 0 }
                })
        })
    }

    /// Whether the all-unknown continuation from `q` surely reaches a
    /// state that is not `t`-accepting, seen from `q`'s `t` residual
    /// alone: it is one conjunction, and one of its nodes is a window
    /// `G[lo,hi] x` (or `a R[lo,hi] b`) over present-time propositions.
    /// Unknown letters make every literal false, so `x` fails when the
    /// window opens, after `lo + 1` letters; every term the conjunction
    /// becomes on the way keeps that node or a stronger one (`G x`, a
    /// wider window), which fails no later. So [`ensure_sfg`]'s walk would
    /// end `false` there, and need not build the `lo` states on the way,
    /// each as large as the pending windows (`G(p -> G[B,B] q)` has one
    /// per trigger: the walk was quadratic in `B`).
    fn closes_unknown(&self, q: u32) -> bool {
        let Some(&t) = self.states.get(q).and_then(|k| k.get(1)) else {
            return false;
        };
        let [term] = self.res.terms(t) else {
            return false;
        };
        term.iter().any(|&n| match self.arena.kind(n) {
            PK::GB(x, ..) => self.propositional(x),
            PK::RB(a, b, ..) => self.propositional(a) && self.propositional(b),
            _ => false,
        })
    }

    /// Whether `p` is built of literals, `and` and `or` only (so it is
    /// false under the all-unknown letter).
    fn propositional(&self, p: P) -> bool {
        let mut stack = vec![p];
        while let Some(n) = stack.pop() {
            match self.arena.kind(n) {
                PK::Lit(_) => {}
                PK::And(a, b) | PK::Or(a, b) => {
                    stack.push(a);
                    stack.push(b);
                }
                _ => return false,
            }
        }
        true
    }

    /// Whether some two-valued letter, repeated `L` times, leads from `q`
    /// to a `t`-accepting state, where `L` is one more than the farthest
    /// look-ahead of `q`'s `t` residual (so every pending window has
    /// opened). Found by DPLL over the letter, each candidate evaluated
    /// on the residual's nodes directly ([`ConstValue`]), so no state on
    /// the way is built: a state of `G(p -> F[B,B] q)` carries one window
    /// per trigger, and reaching acceptance by search built up to `B`
    /// states of that size for every state of the trace. `true` is a
    /// proof (the continuation); `false` only means "not found within the
    /// work bound", and the search decides.
    pub(crate) fn constant_live(&mut self, aut: &Core, q: u32) -> bool {
        let key: &[u32] = self.states.get(q).map_or(&[], |k| &k[..]);
        let root = key.get(1).copied().unwrap_or(RFALSE);
        if root == RFALSE || aut.atoms == 0 {
            return false;
        }
        let mut memo = FxMap::default();
        let mut far = 0u32;
        for term in self.res.terms(root) {
            for &o in term.iter() {
                far = far.max(horizon(&self.arena, o, &mut memo));
            }
        }
        let Some(len) = far.checked_add(1).filter(|&l| l <= CONST_MAX_LEN) else {
            return false;
        };
        let mut ev = ConstValue {
            arena: &self.arena,
            res: &self.res,
            asg: vec![Tri::Unknown; aut.atoms],
            memo: FxMap::default(),
            reads: 0,
            work: CONST_WORK,
        };
        ev.res(root, len);
        let bits: Vec<usize> = bits_of(ev.reads, aut.atoms);
        dpll_const(&mut ev, root, len, &bits, 0)
    }

    /// Whether every continuation keeps `t` accepting. By monotonicity of
    /// Kleene logic in the information order it suffices to follow the
    /// all-unknown letter: every letter refines it.
    pub(crate) fn ensure_sfg(&mut self, aut: &Core, q: u32) -> bool {
        let mut path: Vec<u32> = Vec::new();
        let mut cur = q;
        let result = loop {
            let info = self.info[cur as usize];
            if info.sfg != 0 {
                break info.sfg == 1;
            }
            if info.acc & (ACC_T | START) != ACC_T || self.closes_unknown(cur) {
                break false;
            }
            if path.contains(&cur) {
                break true;
            }
            path.push(cur);
            cur = self.next_code(aut, cur, aut.unknown_code);
        };
        for s in path {
            self.info[s as usize].sfg = if result { 1 } else { 2 };
        }
        result
    }

    #[inline]
    pub(crate) fn verdict_of(&mut self, aut: &Core, s: u32) -> PrefixVerdict {
        match self.verdict.get(s as usize) {
            Some(&v) if v != VERDICT_UNSET => PrefixVerdict::from_u8(v),
            _ => self.compute_verdict(aut, s),
        }
    }

    #[cold]
    fn compute_verdict(&mut self, aut: &Core, s: u32) -> PrefixVerdict {
        self.ensure_live(aut, s);
        let info = self.info[s as usize];
        let v = if info.live == 2 {
            PrefixVerdict::ViolatedForGood
        } else if info.acc & ACC_T != 0 {
            if self.ensure_sfg(aut, s) {
                PrefixVerdict::SatisfiedForGood
            } else {
                PrefixVerdict::PresumablyTrue
            }
        } else {
            PrefixVerdict::PresumablyFalse
        };
        self.verdict[s as usize] = v as u8;
        v
    }

    /// Number of states built.
    #[must_use]
    pub(crate) fn len(&self) -> usize {
        self.states.len()
    }

    /// Approximate heap bytes used by the tables.
    #[must_use]
    pub(crate) fn memory_usage(&self) -> usize {
        self.dense.len() * 4
            + self.sparse.len() * 24
            + self.states.iter().map(|k| k.len() * 4 + 16).sum::<usize>()
            + self.states.len() * 24
            + self.info.len() * 24
            + self.res.len() * 32
    }
}
