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
//! States and transitions are built on demand and kept in a [`Cache`], in
//! the spirit of regex-automata's hybrid engine: after warm-up a step is an
//! index computation and one table load. The transition table is dense
//! (`3^m` entries per state, `m` atoms) when `m <= DENSE_MAX_ATOMS`, and a
//! hash map keyed by `(state, letter)` otherwise. Per state the cache also
//! keeps the verdict: whether a `t`-accepting state is reachable over
//! two-valued letters (liveness, decided lazily by a goal-directed search,
//! see [`Cache::ensure_live`]) and whether every continuation stays
//! `t`-accepting.
//!
//! **Invariant:** a state is marked dead only after the search from it
//! explored its whole reachable closure; a state is marked live only on a
//! path to a `t`-accepting state. So the first dead state is the smallest
//! bad prefix, exactly.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::Tri;
use crate::ast::{AtomId, Formula};
use crate::pnode::{Arena, P, PK, translate};
use crate::residual::{FxMap, RFALSE, RTRUE, ResId, Residuals};
use crate::semantics::TraceError;

/// Most atoms a compiled formula may have (a state's support is a 64-bit
/// set). The alphabet has `3^m` letters; no analysis enumerates it: see
/// the liveness section of the module documentation.
pub const MAX_ATOMS: usize = 64;

/// Up to this many atoms the transition table is a dense array.
const DENSE_MAX_ATOMS: usize = 6;

const UNSET: u32 = u32::MAX;

/// A letter code: `Σ v_k·3^k` over the atoms' [`Tri`] discriminants.
/// `3^64 < 2^102`, so 64 atoms fit.
type Code = u128;

/// The formula cannot be compiled.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CompileError {
    /// More atoms than [`MAX_ATOMS`].
    #[error(
        "the formula has {count} distinct atoms; the monitor supports at most {max} per formula \
         (the first one over the limit, `{first_over}`, is at {}..{}); split the formula into \
         several rules",
        span.start, span.end
    )]
    TooManyAtoms {
        /// Atoms in the formula.
        count: usize,
        /// [`MAX_ATOMS`].
        max: usize,
        /// The first atom over the limit (atoms are numbered in order of
        /// first occurrence), as written.
        first_over: String,
        /// Its byte span in the formula's source.
        span: std::ops::Range<usize>,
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
/// built states live in a [`Cache`], so one automaton can serve many
/// threads, each with its own cache.
#[derive(Clone, Debug)]
pub struct Automaton {
    id: u64,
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
    state_map: FxMap<Box<[u32]>, u32>,
    info: Vec<Info>,
    verdict: Vec<u8>,
    dense: Vec<u32>,
    sparse: FxMap<(u32, Code), u32>,
}

impl Automaton {
    /// Compile `f`. Cheap: only the translation and the start state are
    /// built; everything else is built on demand.
    ///
    /// # Errors
    /// [`CompileError::TooManyAtoms`] beyond [`MAX_ATOMS`] atoms.
    pub fn new(f: &Formula) -> Result<Automaton, CompileError> {
        let m = f.atoms().len();
        if let Some(a) = f.atoms().get(MAX_ATOMS) {
            return Err(CompileError::TooManyAtoms {
                count: m,
                max: MAX_ATOMS,
                first_over: a.to_string(),
                span: a.span.clone(),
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
            state_map: FxMap::default(),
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

    /// The letter code `Σ v_k·3^k` of the values `value(k)`, in 64-bit
    /// arithmetic while `3^m` fits (up to 40 atoms).
    #[inline]
    fn code_of(&self, mut value: impl FnMut(usize) -> Tri) -> Code {
        if self.atoms <= 40 {
            let mut c = 0u64;
            for k in (0..self.atoms).rev() {
                c = c * 3 + value(k) as u64;
            }
            Code::from(c)
        } else {
            let mut c: Code = 0;
            for k in (0..self.atoms).rev() {
                c = c * 3 + value(k) as Code;
            }
            c
        }
    }

    /// The letter code of a valuation (missing atoms unknown).
    #[inline]
    fn code(&self, valuation: &[Tri]) -> Code {
        self.code_of(|k| valuation.get(k).copied().unwrap_or(Tri::Unknown))
    }

    #[inline]
    fn code_with(&self, mut value: impl FnMut(AtomId) -> Tri) -> Code {
        self.code_of(|k| value(AtomId::new(k as u32)))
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
        let mut parent: HashMap<u32, (u32, Code)> = HashMap::new();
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
    /// [`TraceError::Empty`] for an empty trace, [`TraceError::ShortStep`]
    /// for a row with fewer values than the formula has atoms.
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
fn two_valued_codes(support: u64, atoms: usize) -> impl Iterator<Item = Code> {
    let bits: Vec<usize> = (0..atoms).filter(|&k| support >> k & 1 == 1).collect();
    let total: u128 = 1u128 << bits.len();
    (0..total).map(move |mask| mask_code(&bits, mask))
}

/// The code of the two-valued letter with atom `bits[i]` true iff bit `i`
/// of `mask` is set, every other atom false.
fn mask_code(bits: &[usize], mask: u128) -> Code {
    let mut code: Code = 0;
    for (i, &k) in bits.iter().enumerate() {
        if mask >> i & 1 == 1 {
            code += (3 as Code).pow(k as u32);
        }
    }
    code
}

fn decode(mut code: Code, atoms: usize) -> Vec<Tri> {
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
    aut: &'a Automaton,
    arena: &'a Arena,
    res: &'a Residuals,
    slots: &'a [u32],
    asg: Vec<Tri>,
    memo: FxMap<P, Tri>,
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

/// Evaluation of one transition.
struct Step<'a> {
    aut: &'a Automaton,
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
        let terms: Vec<Box<[P]>> = self.res.terms(r).to_vec();
        let mut l = false;
        let mut ps = Vec::with_capacity(terms.len());
        for term in terms {
            let mut lt = true;
            let mut pt = RTRUE;
            for &o in term.iter() {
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
    fn next_code(&mut self, aut: &Automaton, from: u32, code: Code) -> u32 {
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
    fn compute(&mut self, aut: &Automaton, from: u32, code: Code) -> (u32, u64) {
        let letter = decode(code, aut.atoms);
        let key = self.states[from as usize].clone();
        let mut st = Step {
            aut,
            arena: &mut self.arena,
            res: &mut self.res,
            letter: &letter,
            slots: key.get(3..).unwrap_or(&[]),
            node_memo: FxMap::default(),
            res_memo: FxMap::default(),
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
        match self.states[q as usize].get(1).copied() {
            Some(RFALSE) => Some(false),
            Some(RTRUE) => Some(true),
            _ => None,
        }
    }

    /// Decide whether a `t`-accepting state is reachable from `q` over
    /// two-valued letters, lazily: a depth-first search that stops at the
    /// first accepting state and at each state first tries a *goal letter*
    /// (one that makes the `t` residual true if the trace ended right
    /// after it, found by a small DPLL over the residual's value-if-last,
    /// [`Self::goal_letter`]), and only then the other letters over the
    /// state's support, in order. Live states are found after a few
    /// transitions whatever the number of atoms; only a proof that `q` is
    /// dead visits its whole reachable closure (deciding LTLf
    /// satisfiability is PSPACE-complete, so some search is unavoidable).
    /// Found live: the states on the search path are live. Not found:
    /// every visited state is dead (its whole closure was explored).
    fn ensure_live(&mut self, aut: &Automaton, q: u32) {
        if let Some(b) = self.quick_live(q) {
            self.info[q as usize].live = if b { 1 } else { 2 };
            return;
        }
        struct Frame {
            state: u32,
            bits: Vec<usize>,
            next: u128,
            goal_tried: bool,
        }
        let frame = |c: &mut Cache, s: u32| {
            let supp = c.support(aut, s);
            Frame {
                state: s,
                bits: (0..aut.atoms).filter(|&k| supp >> k & 1 == 1).collect(),
                next: 0,
                goal_tried: false,
            }
        };
        let mut visited: std::collections::HashSet<u32> = std::collections::HashSet::new();
        visited.insert(q);
        let mut stack = vec![frame(self, q)];
        let mut found = false;
        'search: while let Some(top) = stack.last_mut() {
            let s = top.state;
            let code = if !top.goal_tried {
                top.goal_tried = true;
                match self.goal_letter(aut, s) {
                    Some(c) => c,
                    None => continue,
                }
            } else if top.next < 1u128 << top.bits.len() {
                let c = mask_code(&top.bits, top.next);
                top.next += 1;
                c
            } else {
                stack.pop();
                continue;
            };
            let t = self.next_code(aut, s, code);
            match self.quick_live(t) {
                Some(true) => {
                    self.info[t as usize].live = 1;
                    found = true;
                    break 'search;
                }
                Some(false) => {}
                None => {
                    if visited.insert(t) {
                        let f = frame(self, t);
                        stack.push(f);
                    }
                }
            }
        }
        if found {
            for f in &stack {
                self.info[f.state as usize].live = 1;
            }
        } else {
            for s in visited {
                self.info[s as usize].live = 2;
            }
        }
    }

    /// A two-valued letter after which, from `q`, the formula would be true
    /// if the trace ended there, or `None` if there is none (or the DPLL
    /// budget ran out; the caller then enumerates letters). The value-if-
    /// last of `q`'s `t` residual is a positive function of the letter's
    /// literals, evaluated in Kleene logic under a partial assignment:
    /// `True` means every completion makes it true.
    fn goal_letter(&mut self, aut: &Automaton, q: u32) -> Option<Code> {
        let supp = self.support(aut, q);
        let bits: Vec<usize> = (0..aut.atoms).filter(|&k| supp >> k & 1 == 1).collect();
        let key = &self.states[q as usize];
        let mut ev = LastValue {
            aut,
            arena: &self.arena,
            res: &self.res,
            slots: key.get(3..).unwrap_or(&[]),
            asg: vec![Tri::Unknown; aut.atoms],
            memo: FxMap::default(),
        };
        let root = key[1];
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
    /// The first short row read: `(step, values found)`.
    short: Option<(usize, usize)>,
}

impl MonitorState {
    const START: MonitorState = MonitorState {
        state: StateId(0),
        steps: 0,
        first_dead: None,
        last: None,
        short: None,
    };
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
            st: MonitorState::START,
        }
    }

    /// Back to the start of a (new) trace.
    pub fn reset(&mut self) {
        self.st = MonitorState::START;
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
    fn advance(&mut self, code: Code) -> PrefixVerdict {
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

    /// Record a short row (the first one) for [`finish`](Monitor::finish).
    #[inline]
    fn note_short(&mut self, found: usize) {
        if self.st.short.is_none() {
            self.st.short = Some((self.st.steps, found));
        }
    }

    /// Read one step: one value per atom in `formula.atoms()` order (extra
    /// values are ignored).
    ///
    /// **Short rows.** A row with fewer values than the formula has atoms
    /// is an error, on every path: [`try_step`](Monitor::try_step) returns
    /// it at once; `step` (which cannot fail, for the hot path) reads the
    /// missing values as unknown — so the row can never help approve — and
    /// records the error, which [`finish`](Monitor::finish) then returns;
    /// [`Automaton::check`], [`crate::check`] and [`crate::holds`] reject
    /// the trace.
    #[inline]
    pub fn step(&mut self, valuation: &[Tri]) -> PrefixVerdict {
        if valuation.len() < self.aut.atoms {
            self.note_short(valuation.len());
        }
        let code = self.aut.code(valuation);
        self.advance(code)
    }

    /// [`step`](Monitor::step), but a short row is an error here and now
    /// (the monitor does not move).
    ///
    /// # Errors
    /// [`TraceError::ShortStep`] for a row with fewer values than atoms.
    #[inline]
    pub fn try_step(&mut self, valuation: &[Tri]) -> Result<PrefixVerdict, TraceError> {
        if valuation.len() < self.aut.atoms {
            return Err(TraceError::ShortStep {
                step: self.st.steps,
                found: valuation.len(),
                expected: self.aut.atoms,
            });
        }
        Ok(self.step(valuation))
    }

    /// Read one step, asking `value` for each atom.
    #[inline]
    pub fn step_with(&mut self, value: impl FnMut(AtomId) -> Tri) -> PrefixVerdict {
        let code = self.aut.code_with(value);
        self.advance(code)
    }

    /// Read one step from a global valuation: atom `k` of this formula has
    /// the value `global[map[k]]`. A missing entry (a short `map`, or an
    /// index past `global`) is a short row: read as unknown and reported
    /// by [`finish`](Monitor::finish), as for [`step`](Monitor::step).
    #[inline]
    pub fn step_mapped(&mut self, global: &[Tri], map: &[u32]) -> PrefixVerdict {
        let mut found = self.aut.atoms;
        let code = self
            .aut
            .code_of(|k| match map.get(k).and_then(|&g| global.get(g as usize)) {
                Some(&v) => v,
                None => {
                    found = found.min(k);
                    Tri::Unknown
                }
            });
        if found < self.aut.atoms {
            self.note_short(found);
        }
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
        finish(self.aut, self.cache, &self.st)
    }
}

/// The final report of a monitor at `st`.
fn finish(aut: &Automaton, cache: &Cache, st: &MonitorState) -> Result<FinalReport, TraceError> {
    if st.steps == 0 {
        return Err(TraceError::Empty);
    }
    if let Some((step, found)) = st.short {
        return Err(TraceError::ShortStep {
            step,
            found,
            expected: aut.atoms,
        });
    }
    let acc = cache.info.get(st.state.0 as usize).map_or(0, |i| i.acc);
    let value = if acc & ACC_T != 0 {
        Tri::True
    } else if acc & ACC_F != 0 {
        Tri::False
    } else {
        Tri::Unknown
    };
    let last = st.steps - 1;
    let (earliest, kind) = match value {
        Tri::True => (None, None),
        Tri::False => match st.first_dead {
            Some(i) => (Some(i), Some(ViolationKind::Prefix)),
            None => (Some(last), Some(ViolationKind::End)),
        },
        Tri::Unknown => (
            Some(st.first_dead.unwrap_or(last)),
            Some(ViolationKind::Ambiguous),
        ),
    };
    Ok(FinalReport {
        verdict: Verdict::from_tri(value),
        earliest_violation: earliest,
        kind,
        steps: st.steps,
    })
}

/// A monitor that owns its cache and shares its automaton through an
/// [`Arc`](std::sync::Arc), so it can live in a struct (a robot
/// controller's state, a streaming session) without borrowing: feed it one
/// state valuation at a time with [`step`](StreamMonitor::step).
///
/// Short rows follow the one rule of [`Monitor::step`]: here `step`
/// returns the error at once (the monitor does not move).
///
/// ```
/// use std::sync::Arc;
/// use panelshield_ltl::{parse, Automaton, PrefixVerdict, StreamMonitor, Tri};
///
/// struct Controller {
///     rule: StreamMonitor,
/// }
/// let f = parse("G (start -> O ready)")?;
/// let aut = Arc::new(Automaton::new(&f)?);
/// let mut c = Controller { rule: StreamMonitor::new(aut) };
/// // atoms in f.atoms() order: start, ready
/// assert_eq!(c.rule.step(&[Tri::False, Tri::False])?, PrefixVerdict::PresumablyTrue);
/// assert_eq!(c.rule.step(&[Tri::False, Tri::True])?, PrefixVerdict::SatisfiedForGood);
/// assert!(c.rule.step(&[Tri::True]).is_err()); // a short row
/// assert_eq!(c.rule.finish()?.verdict, panelshield_ltl::Verdict::Satisfied);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct StreamMonitor {
    aut: std::sync::Arc<Automaton>,
    cache: Cache,
    st: MonitorState,
}

impl StreamMonitor {
    /// A monitor at the start of a trace, with a fresh cache.
    #[must_use]
    pub fn new(aut: std::sync::Arc<Automaton>) -> StreamMonitor {
        let cache = aut.create_cache();
        StreamMonitor {
            aut,
            cache,
            st: MonitorState::START,
        }
    }

    /// A monitor reusing `cache` (one built for another automaton is
    /// replaced by a fresh one).
    #[must_use]
    pub fn with_cache(aut: std::sync::Arc<Automaton>, mut cache: Cache) -> StreamMonitor {
        aut.prepare(&mut cache);
        StreamMonitor {
            aut,
            cache,
            st: MonitorState::START,
        }
    }

    fn with<R>(&mut self, f: impl FnOnce(&mut Monitor<'_>) -> R) -> R {
        let mut m = Monitor {
            aut: &self.aut,
            cache: &mut self.cache,
            st: self.st,
        };
        let r = f(&mut m);
        self.st = m.st;
        r
    }

    /// Read one step (one value per atom, in `formula.atoms()` order).
    ///
    /// # Errors
    /// [`TraceError::ShortStep`] for a row with fewer values than atoms.
    pub fn step(&mut self, valuation: &[Tri]) -> Result<PrefixVerdict, TraceError> {
        self.with(|m| m.try_step(valuation))
    }

    /// Read one step, asking `value` for each atom.
    pub fn step_with(&mut self, value: impl FnMut(AtomId) -> Tri) -> PrefixVerdict {
        self.with(|m| m.step_with(value))
    }

    /// The final report for the trace read so far.
    ///
    /// # Errors
    /// [`TraceError::Empty`] if no step was read.
    pub fn finish(&self) -> Result<FinalReport, TraceError> {
        finish(&self.aut, &self.cache, &self.st)
    }

    /// Back to the start of a (new) trace; the cache is kept.
    pub fn reset(&mut self) {
        self.st = MonitorState::START;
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

    /// The value at step 0 if the trace ended now (`None` before the first step).
    pub fn value_if_ended(&mut self) -> Option<Tri> {
        self.with(|m| m.value_if_ended())
    }

    /// The automaton.
    #[must_use]
    pub fn automaton(&self) -> &std::sync::Arc<Automaton> {
        &self.aut
    }

    /// Give back the cache (to reuse it for another monitor).
    #[must_use]
    pub fn into_cache(self) -> Cache {
        self.cache
    }
}
