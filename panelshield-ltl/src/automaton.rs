//! The compiled monitor: a lazily built DFA over three-valued letters.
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
//! # Caching
//!
//! States and transitions are built on demand and kept in a [`Cache`], in
//! the spirit of regex-automata's hybrid engine: after warm-up a step is an
//! index computation and one table load. The transition table is dense
//! (`3^m` entries per state, `m` atoms) when `m <= DENSE_MAX_ATOMS`, and a
//! hash map keyed by `(state, letter)` otherwise. Per state the cache also
//! keeps the verdict: whether a `t`-accepting state is reachable over
//! two-valued letters (liveness, computed for a whole closure at once) and
//! whether every continuation stays `t`-accepting.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::ast::{AtomId, Formula};
use crate::pnode::{Arena, P, PK, translate};
use crate::residual::{RFALSE, RTRUE, ResId, Residuals};
use crate::semantics::TraceError;
use crate::tri::Tri;

/// Most atoms a compiled formula may have. The alphabet has `3^m` letters;
/// liveness analysis enumerates up to `2^m` two-valued letters per state.
pub const MAX_ATOMS: usize = 20;

/// Up to this many atoms the transition table is a dense array.
const DENSE_MAX_ATOMS: usize = 6;

const UNSET: u32 = u32::MAX;

/// The formula cannot be compiled.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CompileError {
    /// More atoms than [`MAX_ATOMS`].
    #[error("the formula has {count} distinct atoms; the monitor supports at most {max}")]
    TooManyAtoms {
        /// Atoms in the formula.
        count: usize,
        /// [`MAX_ATOMS`].
        max: usize,
    },
}

/// The verdict on a prefix, in the four-valued RV-LTL sense, extended to
/// three-valued letters. "Continuation" means any finite sequence of further
/// steps, including none; "true" means the Kleene value at step 0 is `True`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum PrefixVerdict {
    /// No continuation makes the formula true: the prefix is bad (the final
    /// verdict will be violated or unknown, whatever follows).
    ViolatedForGood = 0,
    /// Every continuation (including ones with unknown atoms) keeps the
    /// formula true.
    SatisfiedForGood = 1,
    /// True if the trace ended now, but some continuation falsifies it or
    /// makes it unknown.
    PresumablyTrue = 2,
    /// Not true if the trace ended now (false or unknown), but some
    /// continuation makes it true.
    PresumablyFalse = 3,
}

impl PrefixVerdict {
    fn from_u8(v: u8) -> PrefixVerdict {
        match v {
            0 => PrefixVerdict::ViolatedForGood,
            1 => PrefixVerdict::SatisfiedForGood,
            2 => PrefixVerdict::PresumablyTrue,
            _ => PrefixVerdict::PresumablyFalse,
        }
    }
}

/// The final verdict on a whole trace: the Kleene value at step 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// The formula is true on the trace.
    Satisfied,
    /// The formula is false on the trace.
    Violated,
    /// The formula's value is unknown (ambiguous atoms decide it).
    Unknown,
}

impl Verdict {
    /// The verdict for a Kleene value.
    #[must_use]
    pub fn from_tri(t: Tri) -> Verdict {
        match t {
            Tri::True => Verdict::Satisfied,
            Tri::False => Verdict::Violated,
            Tri::Unknown => Verdict::Unknown,
        }
    }
    /// `"satisfied"`, `"violated"` or `"unknown"`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Satisfied => "satisfied",
            Verdict::Violated => "violated",
            Verdict::Unknown => "unknown",
        }
    }
}

/// Why a trace is not satisfied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ViolationKind {
    /// Violated, and `trace[0..=index]` is a bad prefix (the smallest one).
    Prefix,
    /// Violated only because the trace ended (no prefix is bad); the index
    /// is the last step.
    End,
    /// The verdict is unknown. The index is the smallest bad prefix if there
    /// is one, else the last step.
    Ambiguous,
}

impl ViolationKind {
    /// `"prefix"`, `"end"` or `"ambiguous"`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            ViolationKind::Prefix => "prefix",
            ViolationKind::End => "end",
            ViolationKind::Ambiguous => "ambiguous",
        }
    }
}

/// The outcome of monitoring a whole trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FinalReport {
    /// The Kleene value at step 0, as a verdict.
    pub verdict: Verdict,
    /// For a violated or unknown verdict: the earliest violation index (see
    /// [`ViolationKind`]). `None` when satisfied.
    pub earliest_violation: Option<usize>,
    /// What the index means. `None` when satisfied.
    pub kind: Option<ViolationKind>,
    /// Number of steps read.
    pub steps: usize,
}

/// A DFA state id, valid for the [`Cache`] that produced it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(transparent)]
pub struct StateId(u32);

impl StateId {
    /// The raw index.
    #[must_use]
    pub fn as_u32(self) -> u32 {
        self.0
    }
}

/// One past node's memory slots in the state vector.
#[derive(Clone, Debug)]
struct Slot {
    node: P,
    base: u32,
    len: u32,
    init: ResId,
}

/// A formula compiled for monitoring. Immutable (and `Sync`): the lazily
/// built states live in a [`Cache`], so one automaton can serve many
/// threads, each with its own cache.
#[derive(Clone, Debug)]
pub struct Automaton {
    id: u64,
    arena: Arena,
    roots: [P; 2],
    slots: Vec<Slot>,
    slot_of: HashMap<P, u32>,
    slot_count: usize,
    atoms: usize,
    /// Dense stride `3^m`, or 0 for the sparse table.
    stride: usize,
    /// Letter code with every atom unknown.
    unknown_code: u64,
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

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
}

const ACC_T: u8 = 1;
const ACC_F: u8 = 2;
const START: u8 = 4;
const VERDICT_UNSET: u8 = u8::MAX;

/// FxHash-style hasher for the sparse transition map (keys are integers).
#[derive(Default, Clone, Copy)]
struct Fx(u64);

impl Hasher for Fx {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u32(&mut self, i: u32) {
        self.write_u64(u64::from(i));
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

type FxMap<K, V> = HashMap<K, V, BuildHasherDefault<Fx>>;

/// The mutable, lazily built part of an [`Automaton`]: states, transitions
/// and per-state verdicts. Create one per automaton (and per thread) with
/// [`Automaton::create_cache`] and reuse it across traces; it only grows,
/// by at most the number of DFA states reachable on the letters seen.
#[derive(Clone, Debug)]
pub struct Cache {
    aut_id: u64,
    arena: Arena,
    res: Residuals,
    states: Vec<Box<[u32]>>,
    state_map: HashMap<Box<[u32]>, u32>,
    info: Vec<Info>,
    verdict: Vec<u8>,
    dense: Vec<u32>,
    sparse: FxMap<(u32, u64), u32>,
}

impl Automaton {
    /// Compile `f`. Cheap: only the translation and the start state are
    /// built; everything else is built on demand.
    ///
    /// # Errors
    /// [`CompileError::TooManyAtoms`] beyond [`MAX_ATOMS`] atoms.
    pub fn new(f: &Formula) -> Result<Automaton, CompileError> {
        let m = f.atoms().len();
        if m > MAX_ATOMS {
            return Err(CompileError::TooManyAtoms {
                count: m,
                max: MAX_ATOMS,
            });
        }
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
        let mut slot_of = HashMap::new();
        let mut base = 0u32;
        for p in past {
            let (len, init) = match arena.kind(p) {
                PK::Y(_) | PK::O(_) | PK::S(..) => (1, RFALSE),
                PK::Z(_) | PK::H(_) | PK::T(..) => (1, RTRUE),
                PK::OB(_, _, hi) => (hi, RFALSE),
                PK::HB(_, _, hi) => (hi, RTRUE),
                _ => continue,
            };
            slot_of.insert(p, slots.len() as u32);
            slots.push(Slot {
                node: p,
                base,
                len,
                init,
            });
            base += len;
        }
        let stride = if m <= DENSE_MAX_ATOMS {
            3usize.pow(m as u32)
        } else {
            0
        };
        let unknown_code = (0..m).fold(0u64, |c, _| c * 3 + 2);
        Ok(Automaton {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            arena,
            roots: [t, fr],
            slots,
            slot_of,
            slot_count: base as usize,
            atoms: m,
            stride,
            unknown_code,
        })
    }

    /// Number of atoms (the length of a valuation).
    #[must_use]
    pub fn atom_count(&self) -> usize {
        self.atoms
    }

    /// A fresh cache for this automaton.
    #[must_use]
    pub fn create_cache(&self) -> Cache {
        let mut c = Cache {
            aut_id: self.id,
            arena: self.arena.clone(),
            res: Residuals::new(),
            states: Vec::new(),
            state_map: HashMap::new(),
            info: Vec::new(),
            verdict: Vec::new(),
            dense: Vec::new(),
            sparse: FxMap::default(),
        };
        let rt = obl(&mut c.arena, &mut c.res, self.roots[0]);
        let rf = obl(&mut c.arena, &mut c.res, self.roots[1]);
        let mut key = vec![u32::from(START), rt, rf];
        key.extend(
            self.slots
                .iter()
                .flat_map(|s| std::iter::repeat_n(s.init, s.len as usize)),
        );
        c.intern_state(self, key.into_boxed_slice());
        c
    }

    fn prepare(&self, cache: &mut Cache) {
        if cache.aut_id != self.id {
            *cache = self.create_cache();
        }
    }

    /// The start state (before any step).
    #[must_use]
    pub fn start_state(&self) -> StateId {
        StateId(0)
    }

    /// The letter code of a valuation: `Σ v_k·3^k` (missing atoms unknown).
    #[inline]
    fn code(&self, valuation: &[Tri]) -> u64 {
        let mut c = 0u64;
        for k in (0..self.atoms).rev() {
            let v = valuation.get(k).copied().unwrap_or(Tri::Unknown);
            c = c * 3 + v as u64;
        }
        c
    }

    #[inline]
    fn code_with(&self, mut value: impl FnMut(AtomId) -> Tri) -> u64 {
        let mut c = 0u64;
        for k in (0..self.atoms).rev() {
            c = c * 3 + value(AtomId::new(k as u32)) as u64;
        }
        c
    }

    #[inline]
    fn code_mapped(&self, global: &[Tri], map: &[u32]) -> u64 {
        let mut c = 0u64;
        for k in (0..self.atoms).rev() {
            let v = map
                .get(k)
                .and_then(|&g| global.get(g as usize))
                .copied()
                .unwrap_or(Tri::Unknown);
            c = c * 3 + v as u64;
        }
        c
    }

    /// The state after reading `valuation` (one value per atom, in
    /// `formula.atoms()` order; missing values count as unknown, extra ones
    /// are ignored) in state `from`. Allocation-free once the transition is
    /// cached.
    pub fn next_state(&self, cache: &mut Cache, from: StateId, valuation: &[Tri]) -> StateId {
        self.prepare(cache);
        let code = self.code(valuation);
        StateId(cache.next_code(self, from.0, code))
    }

    /// Whether `s` would be accepting (the value at step 0 if the trace
    /// ended now): `None` for the start state (empty traces have no value).
    pub fn value_if_ended(&self, cache: &mut Cache, s: StateId) -> Option<Tri> {
        self.prepare(cache);
        let info = cache.info.get(s.0 as usize)?;
        if info.acc & START != 0 {
            None
        } else if info.acc & ACC_T != 0 {
            Some(Tri::True)
        } else if info.acc & ACC_F != 0 {
            Some(Tri::False)
        } else {
            Some(Tri::Unknown)
        }
    }

    /// The prefix verdict of state `s`; `None` for the start state.
    pub fn prefix_verdict(&self, cache: &mut Cache, s: StateId) -> Option<PrefixVerdict> {
        self.prepare(cache);
        if cache.info.get(s.0 as usize)?.acc & START != 0 {
            return None;
        }
        Some(cache.verdict_of(self, s.0))
    }

    /// Whether some finite two-valued continuation from `s` (including the
    /// empty one, except at the start state) makes the formula true.
    pub fn is_live(&self, cache: &mut Cache, s: StateId) -> bool {
        self.prepare(cache);
        if s.0 as usize >= cache.info.len() {
            return false;
        }
        cache.ensure_live(self, s.0);
        cache.info[s.0 as usize].live == 1
    }

    /// A shortest two-valued continuation from `s` after which the formula
    /// is true (empty if `s` itself accepts), or `None` if there is none.
    pub fn witness(&self, cache: &mut Cache, s: StateId) -> Option<Vec<Vec<Tri>>> {
        self.prepare(cache);
        if s.0 as usize >= cache.info.len() {
            return None;
        }
        // Breadth-first search over two-valued letters.
        let mut parent: HashMap<u32, (u32, u64)> = HashMap::new();
        let mut queue = std::collections::VecDeque::from([s.0]);
        parent.insert(s.0, (u32::MAX, 0));
        let mut found = None;
        while let Some(q) = queue.pop_front() {
            if cache.info[q as usize].acc & (ACC_T | START) == ACC_T {
                found = Some(q);
                break;
            }
            let supp = cache.support(self, q);
            for code in two_valued_codes(supp, self.atoms) {
                let t = cache.next_code(self, q, code);
                if let std::collections::hash_map::Entry::Vacant(e) = parent.entry(t) {
                    e.insert((q, code));
                    queue.push_back(t);
                }
            }
        }
        let mut q = found?;
        let mut path = Vec::new();
        while q != s.0 {
            let (p, code) = parent[&q];
            path.push(decode(code, self.atoms));
            q = p;
        }
        path.reverse();
        Some(path)
    }

    /// A monitor reading one trace, using `cache`.
    pub fn monitor<'a>(&'a self, cache: &'a mut Cache) -> Monitor<'a> {
        Monitor::new(self, cache)
    }

    /// Monitor a whole trace.
    ///
    /// # Errors
    /// [`TraceError::Empty`] for an empty trace.
    pub fn check<S: AsRef<[Tri]>>(
        &self,
        cache: &mut Cache,
        trace: &[S],
    ) -> Result<FinalReport, TraceError> {
        let mut m = self.monitor(cache);
        for s in trace {
            m.step(s.as_ref());
        }
        m.finish()
    }

    /// Number of states built so far in `cache`.
    #[must_use]
    pub fn state_count(&self, cache: &Cache) -> usize {
        if cache.aut_id == self.id {
            cache.states.len()
        } else {
            0
        }
    }
}

/// Letter codes of all two-valued letters over the atoms in `support`
/// (other atoms false).
fn two_valued_codes(support: u64, atoms: usize) -> Vec<u64> {
    let bits: Vec<usize> = (0..atoms).filter(|&k| support >> k & 1 == 1).collect();
    let mut out = Vec::with_capacity(1 << bits.len());
    for mask in 0u64..(1u64 << bits.len()) {
        let mut code = 0u64;
        for (i, &k) in bits.iter().enumerate() {
            if mask >> i & 1 == 1 {
                code += 3u64.pow(k as u32);
            }
        }
        out.push(code);
    }
    out
}

fn decode(mut code: u64, atoms: usize) -> Vec<Tri> {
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
            res.and(x, y)
        }
        PK::Or(a, b) => {
            let x = obl(arena, res, a);
            let y = obl(arena, res, b);
            res.or(x, y)
        }
        _ => res.single(p),
    }
}

/// Evaluation of one transition.
struct Step<'a> {
    aut: &'a Automaton,
    arena: &'a mut Arena,
    res: &'a mut Residuals,
    letter: &'a [Tri],
    slots: &'a [u32],
    node_memo: HashMap<P, (bool, ResId)>,
    res_memo: HashMap<ResId, (bool, ResId)>,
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
        let terms: Vec<Box<[P]>> = self.res.terms(r).to_vec();
        let mut l = false;
        let mut p = RFALSE;
        for term in terms {
            let mut lt = true;
            let mut pt = RTRUE;
            for &o in term.iter() {
                let (lo, po) = self.node_lp(o);
                lt &= lo;
                pt = self.res.and(pt, po);
            }
            l |= lt;
            p = self.res.or(p, pt);
        }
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
                (la && lb, self.res.and(pa, pb))
            }
            Or(a, b) => {
                let (la, pa) = self.node_lp(a);
                let (lb, pb) = self.node_lp(b);
                (la || lb, self.res.or(pa, pb))
            }
            X(a) => (false, self.obl(a)),
            WX(a) => (true, self.obl(a)),
            F(a) => {
                let (la, pa) = self.node_lp(a);
                let o = self.obl(n);
                (la, self.res.or(pa, o))
            }
            G(a) => {
                let (la, pa) = self.node_lp(a);
                let o = self.obl(n);
                (la, self.res.and(pa, o))
            }
            U(a, b) => {
                let (_, pa) = self.node_lp(a);
                let (lb, pb) = self.node_lp(b);
                let o = self.obl(n);
                let keep = self.res.and(pa, o);
                (lb, self.res.or(pb, keep))
            }
            R(a, b) => {
                let (_, pa) = self.node_lp(a);
                let (lb, pb) = self.node_lp(b);
                let o = self.obl(n);
                let keep = self.res.or(pa, o);
                (lb, self.res.and(pb, keep))
            }
            FB(a, lo, hi) => {
                let (la, pa) = self.node_lp(a);
                if lo == 0 {
                    let nx = if hi > 0 {
                        self.mk_obl(FB(a, 0, hi - 1))
                    } else {
                        RFALSE
                    };
                    (la, self.res.or(pa, nx))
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
                    (la, self.res.and(pa, nx))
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
                    let keep = self.res.and(pa, nx);
                    (lb, self.res.or(pb, keep))
                } else {
                    let nx = self.mk_obl(UB(a, b, lo - 1, hi - 1));
                    (false, self.res.and(pa, nx))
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
                    let keep = self.res.or(pa, nx);
                    (lb, self.res.and(pb, keep))
                } else {
                    let nx = self.mk_obl(RB(a, b, lo - 1, hi - 1));
                    (true, self.res.or(pa, nx))
                }
            }
            Y(a) | Z(a) => {
                self.node_lp(a);
                self.slot_lp(n, 0)
            }
            O(a) => {
                let (la, pa) = self.node_lp(a);
                let (ls, ps) = self.slot_lp(n, 0);
                (la || ls, self.res.or(pa, ps))
            }
            H(a) => {
                let (la, pa) = self.node_lp(a);
                let (ls, ps) = self.slot_lp(n, 0);
                (la && ls, self.res.and(pa, ps))
            }
            S(a, b) => {
                let (la, pa) = self.node_lp(a);
                let (lb, pb) = self.node_lp(b);
                let (ls, ps) = self.slot_lp(n, 0);
                let keep = self.res.and(pa, ps);
                (lb || (la && ls), self.res.or(pb, keep))
            }
            T(a, b) => {
                let (la, pa) = self.node_lp(a);
                let (lb, pb) = self.node_lp(b);
                let (ls, ps) = self.slot_lp(n, 0);
                let keep = self.res.or(pa, ps);
                (lb && (la || ls), self.res.and(pb, keep))
            }
            OB(a, lo, hi) => {
                let (la, pa) = self.node_lp(a);
                let (mut l, mut p) = if lo == 0 { (la, pa) } else { (false, RFALSE) };
                for k in lo.max(1)..=hi {
                    let (ls, ps) = self.slot_lp(n, k - 1);
                    l |= ls;
                    p = self.res.or(p, ps);
                }
                (l, p)
            }
            HB(a, lo, hi) => {
                let (la, pa) = self.node_lp(a);
                let (mut l, mut p) = if lo == 0 { (la, pa) } else { (true, RTRUE) };
                for k in lo.max(1)..=hi {
                    let (ls, ps) = self.slot_lp(n, k - 1);
                    l &= ls;
                    p = self.res.and(p, ps);
                }
                (l, p)
            }
        };
        self.node_memo.insert(n, r);
        r
    }
}

impl Cache {
    fn intern_state(&mut self, aut: &Automaton, key: Box<[u32]>) -> u32 {
        if let Some(&s) = self.state_map.get(&key) {
            return s;
        }
        let id = self.states.len() as u32;
        let acc = key.first().copied().unwrap_or(0) as u8;
        self.states.push(key.clone());
        self.state_map.insert(key, id);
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
    fn next_code(&mut self, aut: &Automaton, from: u32, code: u64) -> u32 {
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
    fn compute(&mut self, aut: &Automaton, from: u32, code: u64) -> (u32, u64) {
        let letter = decode(code, aut.atoms);
        let key = self.states[from as usize].clone();
        let mut st = Step {
            aut,
            arena: &mut self.arena,
            res: &mut self.res,
            letter: &letter,
            slots: key.get(3..).unwrap_or(&[]),
            node_memo: HashMap::new(),
            res_memo: HashMap::new(),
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
        debug_assert_eq!(new_key.len(), 3 + aut.slot_count);
        let to = self.intern_state(aut, new_key.into_boxed_slice());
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

    fn support(&mut self, aut: &Automaton, q: u32) -> u64 {
        if let Some(s) = self.info[q as usize].support {
            return s;
        }
        // Reading the all-false letter records the support (and caches
        // that transition); the support does not depend on the letter.
        self.compute(aut, q, 0).1
    }

    /// Compute liveness for `q` and every state in its two-valued closure.
    fn ensure_live(&mut self, aut: &Automaton, q: u32) {
        if self.info[q as usize].live != 0 {
            return;
        }
        let mut index: HashMap<u32, usize> = HashMap::new();
        let mut order: Vec<u32> = Vec::new();
        let mut edges: Vec<Vec<u32>> = Vec::new();
        let mut stack = vec![q];
        index.insert(q, 0);
        order.push(q);
        edges.push(Vec::new());
        while let Some(s) = stack.pop() {
            let supp = self.support(aut, s);
            let si = index[&s];
            for code in two_valued_codes(supp, aut.atoms) {
                let t = self.next_code(aut, s, code);
                edges[si].push(t);
                if self.info[t as usize].live == 0 && !index.contains_key(&t) {
                    index.insert(t, order.len());
                    order.push(t);
                    edges.push(Vec::new());
                    stack.push(t);
                }
            }
        }
        // Backward propagation from accepting or already-live states.
        let mut live = vec![false; order.len()];
        let mut rev: Vec<Vec<usize>> = vec![Vec::new(); order.len()];
        let mut work = Vec::new();
        for (i, &s) in order.iter().enumerate() {
            let info = self.info[s as usize];
            if info.acc & (ACC_T | START) == ACC_T {
                live[i] = true;
            }
            for &t in &edges[i] {
                match index.get(&t) {
                    Some(&j) => rev[j].push(i),
                    None => {
                        if self.info[t as usize].live == 1 {
                            live[i] = true;
                        }
                    }
                }
            }
            if live[i] {
                work.push(i);
            }
        }
        while let Some(j) = work.pop() {
            for &i in &rev[j] {
                if !live[i] {
                    live[i] = true;
                    work.push(i);
                }
            }
        }
        for (i, &s) in order.iter().enumerate() {
            self.info[s as usize].live = if live[i] { 1 } else { 2 };
        }
    }

    /// Whether every continuation keeps `t` accepting. By monotonicity of
    /// Kleene logic in the information order it suffices to follow the
    /// all-unknown letter: every letter refines it.
    fn ensure_sfg(&mut self, aut: &Automaton, q: u32) -> bool {
        let mut path: Vec<u32> = Vec::new();
        let mut cur = q;
        let result = loop {
            let info = self.info[cur as usize];
            if info.sfg != 0 {
                break info.sfg == 1;
            }
            if info.acc & (ACC_T | START) != ACC_T {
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
    fn verdict_of(&mut self, aut: &Automaton, s: u32) -> PrefixVerdict {
        match self.verdict.get(s as usize) {
            Some(&v) if v != VERDICT_UNSET => PrefixVerdict::from_u8(v),
            _ => self.compute_verdict(aut, s),
        }
    }

    #[cold]
    fn compute_verdict(&mut self, aut: &Automaton, s: u32) -> PrefixVerdict {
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
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether no state is built (never: the start state always exists).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// Approximate heap bytes used by the tables.
    #[must_use]
    pub fn memory_usage(&self) -> usize {
        self.dense.len() * 4
            + self.sparse.len() * 24
            + self.states.iter().map(|k| k.len() * 4 + 16).sum::<usize>() * 2
            + self.info.len() * 24
            + self.res.len() * 32
    }
}

/// A snapshot of a monitor's position, to branch or rewind cheaply.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MonitorState {
    state: StateId,
    steps: usize,
    first_dead: Option<usize>,
    last: Option<PrefixVerdict>,
}

/// Reads one trace step by step. Borrows the automaton and a cache, so one
/// compiled rule base serves many plans: create a monitor per plan (or
/// [`reset`](Monitor::reset) it) with the same cache.
///
/// After warm-up (once the states and transitions a trace needs are in the
/// cache) [`step`](Monitor::step) does not allocate.
#[derive(Debug)]
pub struct Monitor<'a> {
    aut: &'a Automaton,
    cache: &'a mut Cache,
    st: MonitorState,
}

impl<'a> Monitor<'a> {
    /// A monitor at the start of a trace.
    pub fn new(aut: &'a Automaton, cache: &'a mut Cache) -> Monitor<'a> {
        aut.prepare(cache);
        Monitor {
            aut,
            cache,
            st: MonitorState {
                state: StateId(0),
                steps: 0,
                first_dead: None,
                last: None,
            },
        }
    }

    /// Back to the start of a (new) trace.
    pub fn reset(&mut self) {
        self.st = MonitorState {
            state: StateId(0),
            steps: 0,
            first_dead: None,
            last: None,
        };
    }

    /// The current position.
    #[must_use]
    pub fn snapshot(&self) -> MonitorState {
        self.st
    }

    /// Return to a position taken from this monitor (or another monitor on
    /// the same automaton and cache).
    pub fn restore(&mut self, s: MonitorState) {
        self.st = s;
    }

    #[inline]
    fn advance(&mut self, code: u64) -> PrefixVerdict {
        let next = self.cache.next_code(self.aut, self.st.state.0, code);
        self.st.state = StateId(next);
        self.st.steps += 1;
        let v = self.cache.verdict_of(self.aut, next);
        if v == PrefixVerdict::ViolatedForGood && self.st.first_dead.is_none() {
            self.st.first_dead = Some(self.st.steps - 1);
        }
        self.st.last = Some(v);
        v
    }

    /// Read one step: one value per atom in `formula.atoms()` order
    /// (missing values count as unknown; extra values are ignored).
    #[inline]
    pub fn step(&mut self, valuation: &[Tri]) -> PrefixVerdict {
        let code = self.aut.code(valuation);
        self.advance(code)
    }

    /// Read one step, asking `value` for each atom.
    #[inline]
    pub fn step_with(&mut self, value: impl FnMut(AtomId) -> Tri) -> PrefixVerdict {
        let code = self.aut.code_with(value);
        self.advance(code)
    }

    /// Read one step from a global valuation: atom `k` of this formula has
    /// the value `global[map[k]]` (missing entries count as unknown).
    #[inline]
    pub fn step_mapped(&mut self, global: &[Tri], map: &[u32]) -> PrefixVerdict {
        let code = self.aut.code_mapped(global, map);
        self.advance(code)
    }

    /// Steps read so far.
    #[must_use]
    pub fn steps(&self) -> usize {
        self.st.steps
    }

    /// The verdict after the last step (`None` before the first).
    #[must_use]
    pub fn verdict(&self) -> Option<PrefixVerdict> {
        self.st.last
    }

    /// The current DFA state.
    #[must_use]
    pub fn state(&self) -> StateId {
        self.st.state
    }

    /// The value at step 0 if the trace ended now (`None` before the first step).
    #[must_use]
    pub fn value_if_ended(&mut self) -> Option<Tri> {
        self.aut.value_if_ended(self.cache, self.st.state)
    }

    /// The final report for the trace read so far.
    ///
    /// # Errors
    /// [`TraceError::Empty`] if no step was read.
    pub fn finish(&self) -> Result<FinalReport, TraceError> {
        if self.st.steps == 0 {
            return Err(TraceError::Empty);
        }
        let acc = self
            .cache
            .info
            .get(self.st.state.0 as usize)
            .map_or(0, |i| i.acc);
        let value = if acc & ACC_T != 0 {
            Tri::True
        } else if acc & ACC_F != 0 {
            Tri::False
        } else {
            Tri::Unknown
        };
        let last = self.st.steps - 1;
        let (earliest, kind) = match value {
            Tri::True => (None, None),
            Tri::False => match self.st.first_dead {
                Some(i) => (Some(i), Some(ViolationKind::Prefix)),
                None => (Some(last), Some(ViolationKind::End)),
            },
            Tri::Unknown => (
                Some(self.st.first_dead.unwrap_or(last)),
                Some(ViolationKind::Ambiguous),
            ),
        };
        Ok(FinalReport {
            verdict: Verdict::from_tri(value),
            earliest_violation: earliest,
            kind,
            steps: self.st.steps,
        })
    }
}
