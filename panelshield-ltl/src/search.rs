//! The two searches over a lazily built DFA, written once for the DFA of
//! one formula ([`crate::dfa`]) and for the product of independent
//! conjuncts ([`crate::product`]): liveness (is a `t`-accepting state
//! reachable over two-valued letters?) and the shortest witness.

use std::collections::{HashMap, HashSet, VecDeque};

/// A letter code: `Σ v_k·3^k` over the atoms' [`crate::Tri`]
/// discriminants. `3^64 < 2^102`, so 64 atoms fit.
pub(crate) type Code = u128;

/// What the searches need of a lazily built DFA. States are `u32` ids;
/// letters are codes over the graph's own atoms.
pub(crate) trait Graph {
    /// Number of atoms of the letters.
    fn atoms(&self) -> usize;
    /// The atoms the transitions out of `q` read (bit `k`: atom `k`).
    fn support(&mut self, q: u32) -> u64;
    /// A two-valued letter after which the formula would be true if the
    /// trace ended there, when one is found cheaply; `None` otherwise (the
    /// search then enumerates letters).
    fn goal_letter(&mut self, q: u32) -> Option<Code>;
    /// Whether a continuation that repeats one two-valued letter is found
    /// cheaply after which the formula would be true (without building
    /// the states on the way); `false` when none is found.
    fn constant_live(&mut self, _q: u32) -> bool {
        false
    }
    /// The successor of `q` on `code`.
    fn next(&mut self, q: u32, code: Code) -> u32;
    /// Liveness of `q` when known without a search: `Some(true)` only with
    /// a proof that a `t`-accepting state is reachable, `Some(false)` only
    /// with a proof that none is.
    fn quick_live(&mut self, q: u32) -> Option<bool>;
    /// Record the liveness of `q`.
    fn mark_live(&mut self, q: u32, live: bool);
    /// Whether `q` is `t`-accepting (never the start state: the empty trace
    /// has no value).
    fn accepts(&mut self, q: u32) -> bool;
}

/// The code of the two-valued letter with atom `bits[i]` true iff bit `i`
/// of `mask` is set, every other atom false.
pub(crate) fn mask_code(bits: &[usize], mask: u128) -> Code {
    let mut code: Code = 0;
    for (i, &k) in bits.iter().enumerate() {
        if mask >> i & 1 == 1 {
            code += (3 as Code).pow(k as u32);
        }
    }
    code
}

/// The atoms (indices below `atoms`) whose bit is set in `support`.
pub(crate) fn bits_of(support: u64, atoms: usize) -> Vec<usize> {
    (0..atoms).filter(|&k| support >> k & 1 == 1).collect()
}

/// A state on a depth-first search's stack, with the letters still to try
/// from it: its goal letter first, then the two-valued letters over its
/// support, in order.
struct Frame {
    state: u32,
    /// The letter that led here (0 for the root).
    via: Code,
    bits: Vec<usize>,
    next: u128,
    goal_tried: bool,
}

impl Frame {
    fn new<G: Graph>(g: &mut G, state: u32, via: Code) -> Frame {
        let supp = g.support(state);
        Frame {
            state,
            via,
            bits: bits_of(supp, g.atoms()),
            next: 0,
            goal_tried: false,
        }
    }

    /// The next letter to try, `None` when every one is tried.
    fn next_letter<G: Graph>(&mut self, g: &mut G) -> Option<Code> {
        if !self.goal_tried {
            self.goal_tried = true;
            if let Some(c) = g.goal_letter(self.state) {
                return Some(c);
            }
        }
        if self.next < 1u128 << self.bits.len() {
            let c = mask_code(&self.bits, self.next);
            self.next += 1;
            Some(c)
        } else {
            None
        }
    }
}

/// Decide whether a `t`-accepting state is reachable from `q` over
/// two-valued letters, lazily: `q` is live at once when it has a goal
/// letter; otherwise a depth-first search that stops at the first state
/// known live and at each state first tries the goal letter,
/// and only then the other letters over the state's support, in order.
/// Live states are found after a few transitions whatever the number of
/// atoms; only a proof that `q` is dead visits its whole reachable closure
/// (deciding LTLf satisfiability is PSPACE-complete, so some search is
/// unavoidable). Found live: the states on the search path are live. Not
/// found: every visited state is dead (its whole closure was explored).
pub(crate) fn ensure_live<G: Graph>(g: &mut G, q: u32) {
    if let Some(b) = g.quick_live(q) {
        g.mark_live(q, b);
        return;
    }
    // A goal letter leads to a `t`-accepting state: live, with nothing
    // built.
    if g.goal_letter(q).is_some() || g.constant_live(q) {
        g.mark_live(q, true);
        return;
    }
    let mut visited: HashSet<u32> = HashSet::new();
    visited.insert(q);
    let mut root = Frame::new(g, q, 0);
    root.goal_tried = true;
    let mut stack = vec![root];
    let mut found = false;
    'search: while let Some(top) = stack.last_mut() {
        let s = top.state;
        let Some(code) = top.next_letter(g) else {
            stack.pop();
            continue;
        };
        let t = g.next(s, code);
        match g.quick_live(t) {
            Some(true) => {
                g.mark_live(t, true);
                found = true;
                break 'search;
            }
            Some(false) => {}
            None => {
                if visited.insert(t) {
                    let f = Frame::new(g, t, code);
                    stack.push(f);
                }
            }
        }
    }
    if found {
        for f in &stack {
            g.mark_live(f.state, true);
        }
    } else {
        for s in visited {
            g.mark_live(s, false);
        }
    }
}

/// States the breadth-first witness search may discover before it gives
/// up on a shortest witness and falls back to a depth-first one. Bounded
/// operators nested under untimed ones can make the states within a few
/// steps of `q` number in the millions (a depth-5 formula of the fuzz
/// decoder built 3.6·10⁶ of them, 177 s optimised, for a witness of 8
/// letters), while the depth-first search finds a witness after a few
/// transitions.
pub(crate) const WITNESS_BFS_BUDGET: usize = 1 << 14;

/// A two-valued continuation from `q` (as letter codes) after which the
/// formula is true (empty if `q` accepts), or `None` if there is none. The
/// shortest one when a breadth-first search over the two-valued letters of
/// each state's support finds it within [`WITNESS_BFS_BUDGET`] discovered
/// states; otherwise one found depth-first along live states (each
/// candidate successor's liveness decided by [`ensure_live`], the goal
/// letter tried first), which is found without building the closure.
pub(crate) fn witness<G: Graph>(g: &mut G, q: u32) -> Option<Vec<Code>> {
    if g.quick_live(q) == Some(false) {
        return None;
    }
    let mut parent: HashMap<u32, (u32, Code)> = HashMap::new();
    let mut queue = VecDeque::from([q]);
    parent.insert(q, (u32::MAX, 0));
    let mut found = None;
    while let Some(s) = queue.pop_front() {
        if g.accepts(s) {
            found = Some(s);
            break;
        }
        if parent.len() > WITNESS_BFS_BUDGET {
            return live_path(g, q);
        }
        let bits = bits_of(g.support(s), g.atoms());
        for mask in 0..1u128 << bits.len() {
            let code = mask_code(&bits, mask);
            let t = g.next(s, code);
            if let std::collections::hash_map::Entry::Vacant(e) = parent.entry(t) {
                e.insert((s, code));
                queue.push_back(t);
            }
        }
    }
    let mut s = found?;
    let mut path = Vec::new();
    while s != q {
        let &(p, code) = parent.get(&s)?;
        path.push(code);
        s = p;
    }
    path.reverse();
    Some(path)
}

/// Whether `q` is live, deciding it with [`ensure_live`] if not known.
fn live<G: Graph>(g: &mut G, q: u32) -> bool {
    if let Some(b) = g.quick_live(q) {
        return b;
    }
    ensure_live(g, q);
    g.quick_live(q) == Some(true)
}

/// A witness found depth-first: from `q`, over live successors only (the
/// goal letter first, then the letters of the state's support in order),
/// never revisiting a state, until a `t`-accepting state. Every state on
/// the stack is live, so some successor of the top leads on; a visited
/// state is never entered again, so the search ends within the live part
/// of `q`'s closure, and in practice after a few transitions.
fn live_path<G: Graph>(g: &mut G, q: u32) -> Option<Vec<Code>> {
    if !live(g, q) {
        return None;
    }
    let mut visited: HashSet<u32> = HashSet::from([q]);
    let mut stack = vec![Frame::new(g, q, 0)];
    while let Some(s) = stack.last().map(|f| f.state) {
        if g.accepts(s) {
            let states: Vec<u32> = stack.iter().map(|f| f.state).collect();
            let letters: Vec<Code> = stack.iter().skip(1).map(|f| f.via).collect();
            return Some(shortcut(g, states, letters));
        }
        let top = stack.last_mut()?;
        let Some(code) = top.next_letter(g) else {
            stack.pop();
            continue;
        };
        let t = g.next(s, code);
        if visited.insert(t) && live(g, t) {
            let f = Frame::new(g, t, code);
            stack.push(f);
        }
    }
    None
}

/// `letters` (leading through `states`, one more state than letters) with
/// every detour cut: wherever a letter of the support of `states[i]` leads
/// straight to a later state `states[j]`, the states between go. One pass
/// from the front, jumping as far as one letter reaches: the result leads
/// from the same start to the same end state.
fn shortcut<G: Graph>(g: &mut G, states: Vec<u32>, letters: Vec<Code>) -> Vec<Code> {
    let at: HashMap<u32, usize> = states.iter().enumerate().map(|(i, &s)| (s, i)).collect();
    let last = states.len() - 1;
    let mut out = Vec::new();
    let mut i = 0;
    while i < last {
        let bits = bits_of(g.support(states[i]), g.atoms());
        let (mut far, mut via) = (i + 1, letters[i]);
        for mask in 0..1u128 << bits.len() {
            let code = mask_code(&bits, mask);
            if let Some(&j) = at.get(&g.next(states[i], code))
                && j > far
            {
                (far, via) = (j, code);
            }
        }
        out.push(via);
        i = far;
    }
    out
}
