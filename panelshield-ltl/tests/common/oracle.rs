//! An independent oracle for bad prefixes, built on the reference's own
//! terms: the "type" (tableau) construction.
//!
//! A *column* assigns a Kleene value to every formula of the closure (the
//! subformulas plus the shifted-bound variants the bounded operators need)
//! at one step. The reference table of a trace, read column by column, is
//! the unique sequence of columns that is *locally consistent*: atoms match
//! the letter, Boolean nodes match their children, each past node matches
//! its one-step recurrence with the previous column (or the initial
//! condition at step 0), and each future node matches its recurrence with
//! the next column (or the end condition at the last step). The
//! recurrences are the textbook unfoldings of the quantifier definitions,
//! e.g. `(φ U ψ)(i) = ψ(i) ∨ (φ(i) ∧ (φ U ψ)(i+1))`, `(φ U ψ)(n-1) = ψ(n-1)`.
//! Uniqueness holds by induction on the formula (future values are fixed
//! backwards from the end, past values forwards from step 0).
//!
//! So "some continuation `w` of `u` (over a given set of letters) makes the
//! root take a value in `R`" is a reachability question in a finite graph
//! of columns: forward from the consistent columns at step 0 whose root is
//! in `R`, through `u`, then on over the continuation letters to a column
//! that satisfies the end conditions. That is exact — no bound on the
//! length of `w` is needed, because the graph is finite — and it shares no
//! code or idea with the monitor (which progresses residual obligations
//! deterministically and never guesses). The tests also check that the
//! oracle's acceptance equals `holds` on every trace they use.

use std::collections::{HashMap, HashSet, VecDeque};

use panelshield_ltl::{BinaryOp, Formula, NodeKind, Tri, UnaryOp};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum C {
    True,
    False,
    Atom(usize),
    Not(usize),
    And(usize, usize),
    Or(usize, usize),
    Implies(usize, usize),
    Iff(usize, usize),
    // Future (guessed) nodes.
    Last,
    Next(usize),
    WNext(usize),
    Ev(usize),
    Alw(usize),
    Until(usize, usize),
    Rel(usize, usize),
    WUntil(usize, usize),
    SRel(usize, usize),
    FIn(usize, u32, u32),
    GIn(usize, u32, u32),
    UIn(usize, usize, u32, u32),
    // Past nodes.
    Yest(usize),
    WYest(usize),
    Once(usize),
    Hist(usize),
    Since(usize, usize),
    Trig(usize, usize),
    OIn(usize, u32, u32),
    HIn(usize, u32, u32),
}

impl C {
    fn is_future(self) -> bool {
        matches!(
            self,
            C::Last
                | C::Next(_)
                | C::WNext(_)
                | C::Ev(_)
                | C::Alw(_)
                | C::Until(..)
                | C::Rel(..)
                | C::WUntil(..)
                | C::SRel(..)
                | C::FIn(..)
                | C::GIn(..)
                | C::UIn(..)
        )
    }
}

pub type Column = Vec<Tri>;

pub struct Oracle {
    /// `law_ref` per node, precomputed.
    refs_of: Vec<Option<usize>>,
    /// Shifted-bound variant per bounded node (`usize::MAX` if none).
    var_of: Vec<usize>,
    nodes: Vec<C>,
    index: HashMap<C, usize>,
    future: Vec<usize>,
    root: usize,
}

impl Oracle {
    pub fn new(f: &Formula) -> Oracle {
        let mut o = Oracle {
            refs_of: Vec::new(),
            var_of: Vec::new(),
            nodes: Vec::new(),
            index: HashMap::new(),
            future: Vec::new(),
            root: 0,
        };
        let mut map = Vec::new();
        for node in f.nodes() {
            let c = |i: panelshield_ltl::NodeId| map[i.index()];
            let k = match node.kind {
                NodeKind::True => C::True,
                NodeKind::False | NodeKind::End => C::False,
                NodeKind::Last => C::Last,
                NodeKind::Atom(a) => C::Atom(a.index()),
                NodeKind::Unary(op, x) => {
                    let x = c(x);
                    match op {
                        UnaryOp::Not => C::Not(x),
                        UnaryOp::Next => C::Next(x),
                        UnaryOp::WeakNext => C::WNext(x),
                        UnaryOp::Eventually => C::Ev(x),
                        UnaryOp::Always => C::Alw(x),
                        UnaryOp::Yesterday => C::Yest(x),
                        UnaryOp::WeakYesterday => C::WYest(x),
                        UnaryOp::Once => C::Once(x),
                        UnaryOp::Historically => C::Hist(x),
                        UnaryOp::EventuallyIn(b) => C::FIn(x, b.lo, b.hi),
                        UnaryOp::AlwaysIn(b) => C::GIn(x, b.lo, b.hi),
                        UnaryOp::OnceIn(b) => C::OIn(x, b.lo, b.hi),
                        UnaryOp::HistoricallyIn(b) => C::HIn(x, b.lo, b.hi),
                    }
                }
                NodeKind::Binary(op, x, y) => {
                    let (x, y) = (c(x), c(y));
                    match op {
                        BinaryOp::And => C::And(x, y),
                        BinaryOp::Or => C::Or(x, y),
                        BinaryOp::Implies => C::Implies(x, y),
                        BinaryOp::Iff => C::Iff(x, y),
                        BinaryOp::Until => C::Until(x, y),
                        BinaryOp::Release => C::Rel(x, y),
                        BinaryOp::WeakUntil => C::WUntil(x, y),
                        BinaryOp::StrongRelease => C::SRel(x, y),
                        BinaryOp::Since => C::Since(x, y),
                        BinaryOp::Trigger => C::Trig(x, y),
                        BinaryOp::UntilIn(b) => C::UIn(x, y, b.lo, b.hi),
                    }
                }
            };
            let id = o.add(k);
            map.push(id);
        }
        o.root = map[f.root().index()];
        o.future = (0..o.nodes.len())
            .filter(|&i| o.nodes[i].is_future())
            .collect();
        o.var_of = (0..o.nodes.len())
            .map(|i| match o.nodes[i] {
                C::FIn(_, _, hi)
                | C::GIn(_, _, hi)
                | C::OIn(_, _, hi)
                | C::HIn(_, _, hi)
                | C::UIn(_, _, _, hi)
                    if hi > 0 =>
                {
                    o.variant_slow(o.nodes[i])
                }
                _ => usize::MAX,
            })
            .collect();
        o.refs_of = (0..o.nodes.len())
            .map(|i| {
                if o.nodes[i].is_future() {
                    o.law_ref_slow(i)
                } else {
                    None
                }
            })
            .collect();
        o
    }

    fn variant(&self, k: C) -> usize {
        self.var_of[self.index[&k]]
    }

    fn law_ref(&self, i: usize) -> Option<usize> {
        self.refs_of[i]
    }

    /// Add a node and the shifted-bound variants its recurrence refers to.
    fn add(&mut self, k: C) -> usize {
        if let Some(&i) = self.index.get(&k) {
            return i;
        }
        match k {
            C::FIn(x, lo, hi) | C::GIn(x, lo, hi) | C::OIn(x, lo, hi) | C::HIn(x, lo, hi)
                if hi > 0 =>
            {
                let (l2, h2) = if lo > 0 {
                    (lo - 1, hi - 1)
                } else {
                    (0, hi - 1)
                };
                let v = match k {
                    C::FIn(..) => C::FIn(x, l2, h2),
                    C::GIn(..) => C::GIn(x, l2, h2),
                    C::OIn(..) => C::OIn(x, l2, h2),
                    _ => C::HIn(x, l2, h2),
                };
                self.add(v);
            }
            C::UIn(x, y, lo, hi) if hi > 0 => {
                let (l2, h2) = if lo > 0 {
                    (lo - 1, hi - 1)
                } else {
                    (0, hi - 1)
                };
                self.add(C::UIn(x, y, l2, h2));
            }
            _ => {}
        }
        let i = self.nodes.len();
        self.nodes.push(k);
        self.index.insert(k, i);
        i
    }

    fn variant_slow(&self, k: C) -> usize {
        let shift = |lo: u32, hi: u32| {
            if lo > 0 {
                (lo - 1, hi - 1)
            } else {
                (0, hi - 1)
            }
        };
        let v = match k {
            C::FIn(x, lo, hi) => {
                let (a, b) = shift(lo, hi);
                C::FIn(x, a, b)
            }
            C::GIn(x, lo, hi) => {
                let (a, b) = shift(lo, hi);
                C::GIn(x, a, b)
            }
            C::OIn(x, lo, hi) => {
                let (a, b) = shift(lo, hi);
                C::OIn(x, a, b)
            }
            C::HIn(x, lo, hi) => {
                let (a, b) = shift(lo, hi);
                C::HIn(x, a, b)
            }
            C::UIn(x, y, lo, hi) => {
                let (a, b) = shift(lo, hi);
                C::UIn(x, y, a, b)
            }
            _ => unreachable!(),
        };
        self.index[&v]
    }

    /// The next-column entry a future node's recurrence reads (`None` for
    /// `last`, which only asks whether there is a next step).
    fn law_ref_slow(&self, i: usize) -> Option<usize> {
        match self.nodes[i] {
            C::Last => None,
            C::Next(x) | C::WNext(x) => Some(x),
            C::Ev(_) | C::Alw(_) | C::Until(..) | C::Rel(..) | C::WUntil(..) | C::SRel(..) => {
                Some(i)
            }
            C::FIn(_, _, hi) | C::GIn(_, _, hi) | C::UIn(_, _, _, hi) => {
                (hi > 0).then(|| self.variant_slow(self.nodes[i]))
            }
            _ => unreachable!(),
        }
    }

    /// Future recurrence: the value node `i` must have in `cur`, given the
    /// value `n` of the next-column entry [`law_ref`] names (`None` at the
    /// last step).
    fn law_val(&self, i: usize, cur: &[Tri], n: Option<Tri>, has_next: bool) -> Tri {
        let k = self.nodes[i];
        match k {
            C::Last => Tri::from(!has_next),
            C::Next(_) => n.unwrap_or(Tri::False),
            C::WNext(_) => n.unwrap_or(Tri::True),
            C::Ev(x) => n.map_or(cur[x], |n| cur[x] | n),
            C::Alw(x) => n.map_or(cur[x], |n| cur[x] & n),
            C::Until(x, y) => n.map_or(cur[y], |n| cur[y] | (cur[x] & n)),
            C::Rel(x, y) => n.map_or(cur[y], |n| cur[y] & (cur[x] | n)),
            C::WUntil(x, y) => n.map_or(cur[x] | cur[y], |n| (cur[x] | cur[y]) & (cur[y] | n)),
            C::SRel(x, y) => n.map_or(cur[x] & cur[y], |n| (cur[x] & cur[y]) | (cur[y] & n)),
            C::FIn(x, lo, _) => {
                if lo > 0 {
                    n.unwrap_or(Tri::False)
                } else {
                    cur[x] | n.unwrap_or(Tri::False)
                }
            }
            C::GIn(x, lo, _) => {
                if lo > 0 {
                    n.unwrap_or(Tri::True)
                } else {
                    cur[x] & n.unwrap_or(Tri::True)
                }
            }
            C::UIn(x, y, lo, _) => {
                if lo > 0 {
                    n.map_or(Tri::False, |n| cur[x] & n)
                } else {
                    cur[y] | (cur[x] & n.unwrap_or(Tri::False))
                }
            }
            _ => unreachable!(),
        }
    }

    /// Number of next-column entries the future recurrences read (the
    /// oracle's cost grows as `|dom|` to this power).
    pub fn boundary_size(&self) -> usize {
        self.refs().len()
    }

    /// Number of future nodes: each step's successor columns are searched
    /// over guesses for all of them (up to `|dom|` to this power).
    pub fn future_len(&self) -> usize {
        self.future.len()
    }

    /// The next-column entries that some future recurrence reads.
    fn refs(&self) -> Vec<usize> {
        let mut refs: Vec<usize> = self
            .future
            .iter()
            .filter_map(|&f| self.law_ref(f))
            .collect();
        refs.sort_unstable();
        refs.dedup();
        refs
    }

    /// Future recurrence with the whole next column (`None` at the last step).
    fn future_law(&self, i: usize, cur: &[Tri], next: Option<&[Tri]>) -> Tri {
        let n = match (next, self.law_ref(i)) {
            (Some(col), Some(r)) => Some(col[r]),
            _ => None,
        };
        self.law_val(i, cur, n, next.is_some())
    }

    /// The column at a step, given the previous column (`None` at step 0),
    /// the letter, and guesses for the future nodes.
    fn build_into(&self, prev: Option<&[Tri]>, letter: &[Tri], guess: &[Tri], col: &mut [Tri]) {
        let mut g = 0;
        for i in 0..self.nodes.len() {
            if self.nodes[i].is_future() {
                col[i] = guess[g];
                g += 1;
            } else {
                self.build_one(i, prev, letter, col);
            }
        }
    }

    fn consistent(&self, cur: &[Tri], next: Option<&[Tri]>) -> bool {
        self.future
            .iter()
            .all(|&i| cur[i] == self.future_law(i, cur, next))
    }

    fn successors(&self, c: &[Tri], letter: &[Tri], dom: &[Tri]) -> Vec<Column> {
        // Values each future entry of the next column may take, from the
        // recurrences of the current column that read it directly. This only
        // prunes guesses: every candidate is checked in full below.
        let mut allowed: Vec<Vec<Tri>> = vec![dom.to_vec(); self.future.len()];
        for &f in &self.future {
            if let Some(r) = self.law_ref(f)
                && let Ok(pos) = self.future.binary_search(&r)
            {
                allowed[pos].retain(|&v| self.law_val(f, c, Some(v), true) == c[f]);
            }
        }
        let mut out = Vec::new();
        if allowed.iter().any(Vec::is_empty) {
            return out;
        }
        let mut buf = vec![Tri::False; self.nodes.len()];
        let mut idx = vec![0usize; allowed.len()];
        let mut guess: Vec<Tri> = allowed.iter().map(|a| a[0]).collect();
        loop {
            self.build_into(Some(c), letter, &guess, &mut buf);
            if self.consistent(c, Some(&buf)) {
                out.push(buf.clone());
            }
            // Next combination.
            let mut k = 0;
            loop {
                if k == idx.len() {
                    return out;
                }
                idx[k] += 1;
                if idx[k] < allowed[k].len() {
                    guess[k] = allowed[k][idx[k]];
                    break;
                }
                idx[k] = 0;
                guess[k] = allowed[k][0];
                k += 1;
            }
        }
    }

    /// Whether the trace read so far can stop here (some column in `set`
    /// satisfies the end conditions).
    pub fn accepts_now(&self, set: &HashSet<Column>) -> bool {
        set.iter().any(|c| self.consistent(c, None))
    }

    /// The columns at the last step of `u` over all traces that extend `u`
    /// (or stop after it) and whose root value at step 0 is in `root_ok`:
    /// the reference table of `u` computed with every possible boundary at
    /// step `|u|` (the next-column entries the future recurrences read,
    /// each from `dom`) and with the end condition. A bogus boundary only
    /// yields a column with no consistent successor, which [`Reach`] then
    /// rejects; the true boundary of every extension is enumerated, so the
    /// result is exact for reachability questions.
    #[allow(clippy::needless_range_loop)]
    pub fn prefix_columns(&self, u: &[Vec<Tri>], root_ok: &[Tri], dom: &[Tri]) -> HashSet<Column> {
        let refs = self.refs();
        let mut out = HashSet::new();
        let mut boundaries: Vec<Option<Vec<Tri>>> = vec![None];
        let mut all: Vec<Vec<Tri>> = vec![Vec::new()];
        for _ in &refs {
            all = all
                .into_iter()
                .flat_map(|g| {
                    dom.iter().map(move |&v| {
                        let mut g2 = g.clone();
                        g2.push(v);
                        g2
                    })
                })
                .collect();
        }
        boundaries.extend(all.into_iter().map(Some));
        let l = u.len();
        let n = self.nodes.len();
        let mut cols = vec![vec![Tri::False; n]; l];
        for b in boundaries {
            for i in 0..n {
                if self.nodes[i].is_future() {
                    let r = self.law_ref(i);
                    for p in (0..l).rev() {
                        let (nv, has_next) = if p + 1 < l {
                            (r.map(|r| cols[p + 1][r]), true)
                        } else {
                            match &b {
                                None => (None, false),
                                Some(vals) => {
                                    (r.map(|r| vals[refs.binary_search(&r).unwrap_or(0)]), true)
                                }
                            }
                        };
                        let v = self.law_val(i, &cols[p], nv, has_next);
                        cols[p][i] = v;
                    }
                } else {
                    for p in 0..l {
                        let (before, rest) = cols.split_at_mut(p);
                        let prev = before.last().map(Vec::as_slice);
                        self.build_one(i, prev, &u[p], &mut rest[0]);
                    }
                }
            }
            if root_ok.contains(&cols[0][self.root]) {
                out.insert(cols[l - 1].clone());
            }
        }
        out
    }

    /// Compute the non-future entry `i` of `col` from lower entries, the
    /// letter and the previous column.
    fn build_one(&self, i: usize, prev: Option<&[Tri]>, letter: &[Tri], col: &mut [Tri]) {
        let k = self.nodes[i];
        let pv = |j: usize| prev.map(|p| p[j]);
        col[i] = match k {
            C::True => Tri::True,
            C::False => Tri::False,
            C::Atom(a) => letter[a],
            C::Not(x) => !col[x],
            C::And(x, y) => col[x] & col[y],
            C::Or(x, y) => col[x] | col[y],
            C::Implies(x, y) => !col[x] | col[y],
            C::Iff(x, y) => (!col[x] | col[y]) & (col[x] | !col[y]),
            C::Yest(x) => pv(x).unwrap_or(Tri::False),
            C::WYest(x) => pv(x).unwrap_or(Tri::True),
            C::Once(x) => pv(i).map_or(col[x], |p| col[x] | p),
            C::Hist(x) => pv(i).map_or(col[x], |p| col[x] & p),
            C::Since(x, y) => pv(i).map_or(col[y], |p| col[y] | (col[x] & p)),
            C::Trig(x, y) => pv(i).map_or(col[y], |p| col[y] & (col[x] | p)),
            C::OIn(x, lo, hi) => {
                if lo > 0 {
                    prev.map_or(Tri::False, |p| p[self.var_of[i]])
                } else {
                    let rest = if hi > 0 {
                        prev.map(|p| p[self.var_of[i]])
                    } else {
                        None
                    };
                    col[x] | rest.unwrap_or(Tri::False)
                }
            }
            C::HIn(x, lo, hi) => {
                if lo > 0 {
                    prev.map_or(Tri::True, |p| p[self.var_of[i]])
                } else {
                    let rest = if hi > 0 {
                        prev.map(|p| p[self.var_of[i]])
                    } else {
                        None
                    };
                    col[x] & rest.unwrap_or(Tri::True)
                }
            }
            _ => unreachable!(),
        };
    }
}

/// Reachability of an end-consistent column over a fixed set of
/// continuation letters, memoized per column.
pub struct Reach<'o> {
    oracle: &'o Oracle,
    letters: Vec<Vec<Tri>>,
    dom: Vec<Tri>,
    memo: HashMap<Column, bool>,
}

impl<'o> Reach<'o> {
    pub fn new(oracle: &'o Oracle, letters: Vec<Vec<Tri>>, dom: &[Tri]) -> Reach<'o> {
        Reach {
            oracle,
            letters,
            dom: dom.to_vec(),
            memo: HashMap::new(),
        }
    }

    /// Whether some continuation (possibly empty) from some column of `set`
    /// ends consistently.
    pub fn any(&mut self, set: &HashSet<Column>) -> bool {
        set.iter().any(|c| self.from(c))
    }

    fn from(&mut self, c: &Column) -> bool {
        if let Some(&b) = self.memo.get(c) {
            return b;
        }
        let mut seen: HashSet<Column> = HashSet::new();
        let mut queue = VecDeque::from([c.clone()]);
        seen.insert(c.clone());
        let mut found = false;
        while let Some(x) = queue.pop_front() {
            if self.memo.get(&x) == Some(&true) || self.oracle.consistent(&x, None) {
                found = true;
                break;
            }
            if self.memo.get(&x) == Some(&false) {
                continue;
            }
            for l in &self.letters {
                for n in self.oracle.successors(&x, l, &self.dom) {
                    if seen.insert(n.clone()) {
                        queue.push_back(n);
                    }
                }
            }
        }
        if found {
            self.memo.insert(c.clone(), true);
        } else {
            // Everything reachable from `c` was explored (or known to reach
            // no end): none of it can end consistently.
            for s in seen {
                self.memo.insert(s, false);
            }
        }
        found
    }
}
