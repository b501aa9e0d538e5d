//! The compiled monitor: lazily built DFAs over three-valued letters.
//!
//! [`Automaton::new`] splits the formula's top-level conjunction into
//! groups of conjuncts with disjoint atoms ([`crate::product`]) and
//! translates each group into a DFA built on demand ([`crate::dfa`]: the
//! construction, the bounded operators as deadlines, the caching). A
//! formula that does not split is one DFA and pays nothing for the
//! product; otherwise a state is the tuple of the groups' states.
//!
//! **Invariant:** a state is marked dead only after a proof that no
//! continuation makes the formula true (an explored closure, or a dead
//! group); a state is marked live only with a path to a `t`-accepting
//! state (or groups that each reach a cycle of accepting states). So the
//! first dead state is the smallest bad prefix, exactly.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::Tri;
use crate::ast::{AtomId, Formula};
use crate::dfa::{ACC_F, ACC_T, START, decode};
use crate::product::{Joint, Part, Prod, split};
use crate::search::Code;
use crate::semantics::TraceError;

/// Most atoms a compiled formula may have (a state's support is a 64-bit
/// set). The alphabet has `3^m` letters; no analysis enumerates it: see
/// the liveness section of the module documentation.
pub const MAX_ATOMS: usize = 64;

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
    pub(crate) fn from_u8(v: u8) -> PrefixVerdict {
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

/// A compiled formula: immutable, shareable between threads; the states
/// built so far live in a [`Cache`], so one automaton can serve many
/// threads, each with its own cache.
#[derive(Clone, Debug)]
pub struct Automaton {
    id: u64,
    atoms: usize,
    /// One part, or the groups of a conjunction with disjoint atoms.
    parts: Vec<Part>,
}

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// The mutable, lazily built part of an [`Automaton`]: states, transitions
/// and per-state verdicts. Create one per automaton (and per thread) with
/// [`Automaton::create_cache`] and reuse it across traces; it only grows,
/// by at most the number of DFA states reachable on the letters seen.
#[derive(Clone, Debug)]
pub struct Cache {
    aut_id: u64,
    parts: Vec<crate::dfa::CoreCache>,
    /// The joint states (unused for one part).
    joint: Joint,
}

/// The automaton and its cache, one DFA or a product.
enum View<'a> {
    One(&'a crate::dfa::Core, &'a mut crate::dfa::CoreCache),
    Many(Prod<'a>),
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
        Ok(Automaton {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            atoms: m,
            parts: split(f),
        })
    }

    /// Number of atoms (the length of a valuation).
    #[must_use]
    pub fn atom_count(&self) -> usize {
        self.atoms
    }

    /// Number of independent groups of conjuncts the formula was split
    /// into (1 when it does not split), each monitored by its own DFA.
    #[must_use]
    pub fn group_count(&self) -> usize {
        self.parts.len()
    }

    /// A fresh cache for this automaton.
    #[must_use]
    pub fn create_cache(&self) -> Cache {
        Cache {
            aut_id: self.id,
            parts: self.parts.iter().map(|p| p.core.create_cache()).collect(),
            joint: Joint::new(self.parts.len()),
        }
    }

    fn prepare(&self, cache: &mut Cache) {
        if cache.aut_id != self.id || cache.parts.len() != self.parts.len() {
            *cache = self.create_cache();
        }
    }

    /// This automaton with `cache` (prepared).
    #[inline]
    fn view<'a>(&'a self, cache: &'a mut Cache) -> View<'a> {
        match (&self.parts[..], &mut cache.parts[..]) {
            ([p], [c]) => View::One(&p.core, c),
            (parts, caches) => View::Many(Prod {
                parts,
                caches,
                joint: &mut cache.joint,
                atoms: self.atoms,
            }),
        }
    }

    /// The state after `code` from `from`, and its verdict: one dispatch
    /// on the cache's shape for both (the monitor's warm step).
    #[inline]
    fn step_code(&self, cache: &mut Cache, from: u32, code: Code) -> (u32, PrefixVerdict) {
        match self.view(cache) {
            View::One(a, c) => {
                let next = c.next_code(a, from, code);
                (next, c.verdict_of(a, next))
            }
            View::Many(mut p) => {
                let next = p.next_code(from, code);
                (next, p.verdict_of(next))
            }
        }
    }

    #[inline]
    fn next_code(&self, cache: &mut Cache, from: u32, code: Code) -> u32 {
        match self.view(cache) {
            View::One(a, c) => c.next_code(a, from, code),
            View::Many(mut p) => p.next_code(from, code),
        }
    }

    #[inline]
    fn verdict_of(&self, cache: &mut Cache, s: u32) -> PrefixVerdict {
        match self.view(cache) {
            View::One(a, c) => c.verdict_of(a, s),
            View::Many(mut p) => p.verdict_of(s),
        }
    }

    /// The acceptance bits of state `s` (0 for an unknown id).
    fn acc(&self, cache: &Cache, s: u32) -> u8 {
        match &cache.parts[..] {
            [c] if self.parts.len() == 1 => c.acc(s),
            _ => cache.joint.acc(s),
        }
    }

    /// Whether `s` is a state of `cache`.
    fn contains(&self, cache: &Cache, s: u32) -> bool {
        match &cache.parts[..] {
            [c] if self.parts.len() == 1 => (s as usize) < c.len(),
            _ => cache.joint.contains(s),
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
        StateId(self.next_code(cache, from.0, code))
    }

    /// Whether `s` would be accepting (the value at step 0 if the trace
    /// ended now): `None` for the start state (empty traces have no value).
    pub fn value_if_ended(&self, cache: &mut Cache, s: StateId) -> Option<Tri> {
        self.prepare(cache);
        if !self.contains(cache, s.0) {
            return None;
        }
        let acc = self.acc(cache, s.0);
        if acc & START != 0 {
            None
        } else if acc & ACC_T != 0 {
            Some(Tri::True)
        } else if acc & ACC_F != 0 {
            Some(Tri::False)
        } else {
            Some(Tri::Unknown)
        }
    }

    /// The prefix verdict of state `s`; `None` for the start state.
    pub fn prefix_verdict(&self, cache: &mut Cache, s: StateId) -> Option<PrefixVerdict> {
        self.prepare(cache);
        if !self.contains(cache, s.0) || self.acc(cache, s.0) & START != 0 {
            return None;
        }
        Some(self.verdict_of(cache, s.0))
    }

    /// Whether some finite two-valued continuation from `s` (including the
    /// empty one, except at the start state) makes the formula true.
    pub fn is_live(&self, cache: &mut Cache, s: StateId) -> bool {
        self.prepare(cache);
        if !self.contains(cache, s.0) {
            return false;
        }
        match self.view(cache) {
            View::One(a, c) => c.is_live(a, s.0),
            View::Many(mut p) => p.is_live(s.0),
        }
    }

    /// A two-valued continuation from `s` after which the formula is true
    /// (empty if `s` itself accepts), or `None` if there is none. It is a
    /// shortest one when a breadth-first search finds one within a budget
    /// of 16 384 discovered states; past that, one found depth-first along
    /// live states, so that the time stays near that of [`Self::is_live`]
    /// where the states within a few steps number in the millions.
    pub fn witness(&self, cache: &mut Cache, s: StateId) -> Option<Vec<Vec<Tri>>> {
        self.prepare(cache);
        if !self.contains(cache, s.0) {
            return None;
        }
        let codes = match self.view(cache) {
            View::One(a, c) => c.witness(a, s.0),
            View::Many(mut p) => p.witness(s.0),
        }?;
        Some(codes.into_iter().map(|c| decode(c, self.atoms)).collect())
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

    /// Number of states built so far in `cache` (of the whole formula: for
    /// a split formula the joint states; [`Cache::len`] counts the groups'
    /// DFA states too).
    #[must_use]
    pub fn state_count(&self, cache: &Cache) -> usize {
        if cache.aut_id != self.id {
            0
        } else if self.parts.len() == 1 {
            cache.parts.first().map_or(0, |c| c.len())
        } else {
            cache.joint.len()
        }
    }
}

impl Cache {
    /// Number of states built: the DFA states of every group, and for a
    /// split formula the joint states too.
    #[must_use]
    pub fn len(&self) -> usize {
        let parts: usize = self.parts.iter().map(|c| c.len()).sum();
        if self.parts.len() == 1 {
            parts
        } else {
            parts + self.joint.len()
        }
    }

    /// Whether no state is built (never: the start state always exists).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Approximate heap bytes used by the tables.
    #[must_use]
    pub fn memory_usage(&self) -> usize {
        self.parts.iter().map(|c| c.memory_usage()).sum::<usize>() + self.joint.memory_usage()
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
        let (next, v) = self.aut.step_code(self.cache, self.st.state.0, code);
        self.st.state = StateId(next);
        self.st.steps += 1;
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
    let acc = aut.acc(cache, st.state.0);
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
