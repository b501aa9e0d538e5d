//! Conjunctions of independent obligations: one DFA per group of
//! conjuncts, combined on the fly.
//!
//! The top-level conjunction `φ_1 ∧ … ∧ φ_n` is split into groups whose
//! atom sets are disjoint (conjuncts that share an atom, directly or
//! through others, are one group). Each group is its own lazily built DFA
//! over its own atoms ([`crate::dfa`]); a state of the whole formula is
//! the tuple of the groups' states, hash-consed into a joint state id, and
//! its transition on a letter is the tuple of the groups' transitions on
//! their parts of the letter. So `k` independent `G(p_i -> F q_i)` cost
//! `k` DFAs of three states instead of one DFA whose states are the sets
//! of pending obligations.
//!
//! # Verdicts, exactly
//!
//! * The value if the trace ended now is the Kleene conjunction of the
//!   groups' values.
//! * *Satisfied for good* iff every group is: a continuation falsifying
//!   one group extends to one of the whole (the atoms are disjoint).
//! * *Dead* (no continuation makes the formula true) is subtler: each
//!   group may be satisfiable on its own, but only at lengths the others
//!   cannot match (`F[0,2] Last ∧ X X X p`). A group state that reaches a
//!   cycle of accepting states ([`CoreCache::persists`]) is true after
//!   every long enough continuation along it, so when every group
//!   persists the whole is live. When every group is live but one is not
//!   shown to persist, liveness is decided by the exact search over the
//!   joint states ([`crate::search::ensure_live`]), as for one DFA. A dead
//!   group makes the whole dead.
//!
//! **Invariant:** a joint state is dead only by a dead group or by an
//! exhausted exact search; live only by persisting groups, an accepting
//! joint state, or a found path. So the earliest violation is exact, as
//! for one DFA.

use crate::Tri;
use crate::ast::{AtomId, BinaryOp, Formula, Node, NodeId, NodeKind};
use crate::automaton::PrefixVerdict;
use crate::dfa::{ACC_F, ACC_T, Core, CoreCache, START, decode};
use crate::residual::FxMap;
use crate::search::{self, Code, Graph};

/// One group of conjuncts: its DFA, and for each of its atoms the atom of
/// the whole formula.
#[derive(Clone, Debug)]
pub(crate) struct Part {
    pub(crate) core: Core,
    pub(crate) map: Vec<u32>,
}

impl Part {
    /// The code of this part's share of the letter with global values
    /// `letter`.
    fn local_code(&self, letter: &[Tri]) -> Code {
        self.map.iter().rev().fold(0 as Code, |c, &g| {
            c * 3 + letter.get(g as usize).copied().unwrap_or(Tri::Unknown) as Code
        })
    }

    /// A local letter code as a global one (other atoms false).
    fn global_code(&self, local: Code) -> Code {
        let mut code: Code = 0;
        let mut rest = local;
        for &g in &self.map {
            code += (rest % 3) * (3 as Code).pow(g);
            rest /= 3;
        }
        code
    }

    /// A local support as a global one.
    fn global_support(&self, local: u64) -> u64 {
        self.map
            .iter()
            .enumerate()
            .filter(|&(k, _)| local >> k & 1 == 1)
            .fold(0, |s, (_, &g)| s | 1 << g)
    }
}

/// Split `f` into groups of top-level conjuncts with disjoint atoms; one
/// group (the formula itself, atoms unchanged) when it does not split.
pub(crate) fn split(f: &Formula) -> Vec<Part> {
    let mut conjuncts = Vec::new();
    let mut stack = vec![f.root];
    while let Some(n) = stack.pop() {
        match f.node(n).kind {
            NodeKind::Binary(BinaryOp::And, a, b) => {
                stack.push(b);
                stack.push(a);
            }
            _ => conjuncts.push(n),
        }
    }
    let atoms: Vec<Vec<u32>> = conjuncts.iter().map(|&c| atoms_under(f, c)).collect();
    // Union-find over conjuncts, through shared atoms.
    let mut parent: Vec<usize> = (0..conjuncts.len()).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut owner: FxMap<u32, usize> = FxMap::default();
    for (i, set) in atoms.iter().enumerate() {
        for &a in set {
            match owner.get(&a) {
                Some(&j) => {
                    let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
                    parent[ri.max(rj)] = ri.min(rj);
                }
                None => {
                    owner.insert(a, i);
                }
            }
        }
    }
    let mut groups: Vec<(usize, Vec<NodeId>)> = Vec::new();
    for (i, &c) in conjuncts.iter().enumerate() {
        let r = find(&mut parent, i);
        match groups.iter_mut().find(|(root, _)| *root == r) {
            Some((_, g)) => g.push(c),
            None => groups.push((r, vec![c])),
        }
    }
    if groups.len() < 2 {
        return vec![Part {
            core: Core::new(f),
            map: (0..f.atoms().len() as u32).collect(),
        }];
    }
    groups
        .into_iter()
        .map(|(_, roots)| {
            let (sub, map) = restrict(f, &roots);
            Part {
                core: Core::new(&sub),
                map,
            }
        })
        .collect()
}

/// The atoms (indices) occurring under `n`, sorted.
fn atoms_under(f: &Formula, n: NodeId) -> Vec<u32> {
    let mut out = Vec::new();
    let mut stack = vec![n];
    let mut seen = vec![false; f.nodes.len()];
    while let Some(x) = stack.pop() {
        if std::mem::replace(&mut seen[x.index()], true) {
            continue;
        }
        match f.node(x).kind {
            NodeKind::Atom(a) => out.push(a.as_u32()),
            NodeKind::Unary(_, c) => stack.push(c),
            NodeKind::Binary(_, a, b) => {
                stack.push(a);
                stack.push(b);
            }
            _ => {}
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The conjunction of the subformulas at `roots` as a formula of its own:
/// only their nodes (children before parents), atoms renumbered in order
/// of first occurrence; and for each new atom the old index.
fn restrict(f: &Formula, roots: &[NodeId]) -> (Formula, Vec<u32>) {
    let mut keep = vec![false; f.nodes.len()];
    let mut stack: Vec<NodeId> = roots.to_vec();
    while let Some(x) = stack.pop() {
        if std::mem::replace(&mut keep[x.index()], true) {
            continue;
        }
        match f.node(x).kind {
            NodeKind::Unary(_, c) => stack.push(c),
            NodeKind::Binary(_, a, b) => {
                stack.push(a);
                stack.push(b);
            }
            _ => {}
        }
    }
    let mut new_id: Vec<u32> = vec![u32::MAX; f.nodes.len()];
    let mut atom_id: FxMap<u32, u32> = FxMap::default();
    let mut map: Vec<u32> = Vec::new();
    let mut atoms = Vec::new();
    let mut nodes: Vec<Node> = Vec::new();
    let id = |new_id: &[u32], n: NodeId| NodeId::from_index(new_id[n.index()] as usize);
    for (i, node) in f.nodes.iter().enumerate() {
        if !keep[i] {
            continue;
        }
        let kind = match node.kind {
            NodeKind::Atom(a) => {
                let local = *atom_id.entry(a.as_u32()).or_insert_with(|| {
                    map.push(a.as_u32());
                    atoms.push(f.atoms[a.index()].clone());
                    (map.len() - 1) as u32
                });
                NodeKind::Atom(AtomId::new(local))
            }
            NodeKind::Unary(op, c) => NodeKind::Unary(op, id(&new_id, c)),
            NodeKind::Binary(op, a, b) => NodeKind::Binary(op, id(&new_id, a), id(&new_id, b)),
            k => k,
        };
        new_id[i] = nodes.len() as u32;
        nodes.push(Node {
            kind,
            span: node.span.clone(),
        });
    }
    let mut root = id(&new_id, roots[0]);
    for &r in &roots[1..] {
        nodes.push(Node {
            kind: NodeKind::Binary(BinaryOp::And, root, id(&new_id, r)),
            span: 0..0,
        });
        root = NodeId::from_index(nodes.len() - 1);
    }
    let sub = Formula {
        nodes,
        root,
        atoms,
        source: f.source.clone(),
    };
    (sub, map)
}

const VERDICT_UNSET: u8 = u8::MAX;

/// The joint states of a product and their transitions and verdicts.
#[derive(Clone, Debug, Default)]
pub(crate) struct Joint {
    states: Vec<Box<[u32]>>,
    map: FxMap<Box<[u32]>, u32>,
    acc: Vec<u8>,
    /// 0 unknown, 1 live, 2 dead.
    live: Vec<u8>,
    verdict: Vec<u8>,
    trans: FxMap<(u32, Code), u32>,
}

impl Joint {
    /// The joint state of the start states of `n` parts (id 0).
    pub(crate) fn new(n: usize) -> Joint {
        let mut j = Joint::default();
        j.intern(vec![0; n].into_boxed_slice(), START);
        j
    }

    fn intern(&mut self, key: Box<[u32]>, acc: u8) -> u32 {
        if let Some(&s) = self.map.get(&key) {
            return s;
        }
        let id = self.states.len() as u32;
        self.states.push(key.clone());
        self.map.insert(key, id);
        self.acc.push(acc);
        self.live.push(0);
        self.verdict.push(VERDICT_UNSET);
        id
    }

    /// Number of joint states built.
    pub(crate) fn len(&self) -> usize {
        self.states.len()
    }

    /// Approximate heap bytes of the joint tables.
    pub(crate) fn memory_usage(&self) -> usize {
        self.states.iter().map(|k| k.len() * 4 + 16).sum::<usize>() * 2
            + self.acc.len() * 3
            + self.trans.len() * 40
    }

    /// The acceptance bits of joint state `j`.
    pub(crate) fn acc(&self, j: u32) -> u8 {
        self.acc.get(j as usize).copied().unwrap_or(0)
    }

    /// Whether `j` is a joint state of this table.
    pub(crate) fn contains(&self, j: u32) -> bool {
        (j as usize) < self.states.len()
    }
}

/// A product: its parts, their caches and the joint table, borrowed
/// together.
pub(crate) struct Prod<'a> {
    pub(crate) parts: &'a [Part],
    pub(crate) caches: &'a mut [CoreCache],
    pub(crate) joint: &'a mut Joint,
    pub(crate) atoms: usize,
}

impl Prod<'_> {
    /// The transition of joint state `j` on global letter code `code`.
    #[inline]
    pub(crate) fn next_code(&mut self, j: u32, code: Code) -> u32 {
        let j = if self.joint.contains(j) { j } else { 0 };
        if let Some(&t) = self.joint.trans.get(&(j, code)) {
            return t;
        }
        self.compute(j, code)
    }

    #[cold]
    fn compute(&mut self, j: u32, code: Code) -> u32 {
        let letter = decode(code, self.atoms);
        let mut key = Vec::with_capacity(self.parts.len());
        let (mut all_t, mut any_f) = (true, false);
        for (part, cache, q) in self.at(j) {
            let t = cache.next_code(&part.core, q, part.local_code(&letter));
            let acc = cache.acc(t);
            all_t &= acc & ACC_T != 0;
            any_f |= acc & ACC_F != 0;
            key.push(t);
        }
        let acc = if all_t {
            ACC_T
        } else if any_f {
            ACC_F
        } else {
            0
        };
        let t = self.joint.intern(key.into_boxed_slice(), acc);
        self.joint.trans.insert((j, code), t);
        t
    }

    /// Each part, its cache and its state in joint state `j`.
    fn at(&mut self, j: u32) -> impl Iterator<Item = (&Part, &mut CoreCache, u32)> + '_ {
        let qs = self
            .joint
            .states
            .get(j as usize)
            .cloned()
            .unwrap_or_default();
        self.parts
            .iter()
            .zip(self.caches.iter_mut())
            .zip(qs.into_vec())
            .map(|((p, c), q)| (p, c, q))
    }

    /// The prefix verdict of joint state `j` (not the start state).
    #[inline]
    pub(crate) fn verdict_of(&mut self, j: u32) -> PrefixVerdict {
        match self.joint.verdict.get(j as usize) {
            Some(&v) if v != VERDICT_UNSET => PrefixVerdict::from_u8(v),
            _ => self.compute_verdict(j),
        }
    }

    #[cold]
    fn compute_verdict(&mut self, j: u32) -> PrefixVerdict {
        let mut all_sfg = true;
        let mut dead = false;
        for (part, cache, q) in self.at(j) {
            match cache.verdict_of(&part.core, q) {
                PrefixVerdict::ViolatedForGood => {
                    dead = true;
                    break;
                }
                PrefixVerdict::SatisfiedForGood => {}
                _ => all_sfg = false,
            }
        }
        let v = if dead {
            self.joint.live[j as usize] = 2;
            PrefixVerdict::ViolatedForGood
        } else if all_sfg {
            PrefixVerdict::SatisfiedForGood
        } else if !self.is_live(j) {
            PrefixVerdict::ViolatedForGood
        } else if self.joint.acc(j) & ACC_T != 0 {
            PrefixVerdict::PresumablyTrue
        } else {
            PrefixVerdict::PresumablyFalse
        };
        if let Some(slot) = self.joint.verdict.get_mut(j as usize) {
            *slot = v as u8;
        }
        v
    }

    /// Whether some two-valued continuation from `j` makes the formula
    /// true (deciding it first).
    pub(crate) fn is_live(&mut self, j: u32) -> bool {
        if !self.joint.contains(j) {
            return false;
        }
        search::ensure_live(self, j);
        self.joint.live[j as usize] == 1
    }

    /// A two-valued continuation from `j` that makes the formula true, as
    /// global letter codes ([`search::witness`]: the shortest when found
    /// within its budget).
    pub(crate) fn witness(&mut self, j: u32) -> Option<Vec<Code>> {
        if !self.joint.contains(j) {
            return None;
        }
        search::witness(self, j)
    }
}

impl Graph for Prod<'_> {
    fn atoms(&self) -> usize {
        self.atoms
    }

    fn support(&mut self, j: u32) -> u64 {
        let mut s = 0;
        for (part, cache, q) in self.at(j) {
            s |= part.global_support(cache.support(&part.core, q));
        }
        s
    }

    fn goal_letter(&mut self, j: u32) -> Option<Code> {
        let mut code: Code = 0;
        for (part, cache, q) in self.at(j) {
            code += part.global_code(cache.goal_letter(&part.core, q)?);
        }
        Some(code)
    }

    fn next(&mut self, j: u32, code: Code) -> u32 {
        self.next_code(j, code)
    }

    fn quick_live(&mut self, j: u32) -> Option<bool> {
        match self.joint.live.get(j as usize) {
            Some(1) => return Some(true),
            Some(2) => return Some(false),
            None => return Some(false),
            _ => {}
        }
        if self.joint.acc(j) & (ACC_T | START) == ACC_T {
            return Some(true);
        }
        let mut all_persist = true;
        for (part, cache, q) in self.at(j) {
            if !cache.is_live(&part.core, q) {
                return Some(false);
            }
            if all_persist && !cache.persists(&part.core, q) {
                all_persist = false;
            }
        }
        all_persist.then_some(true)
    }

    fn mark_live(&mut self, j: u32, live: bool) {
        if let Some(l) = self.joint.live.get_mut(j as usize) {
            *l = if live { 1 } else { 2 };
        }
    }

    fn accepts(&mut self, j: u32) -> bool {
        self.joint.acc(j) & (ACC_T | START) == ACC_T
    }
}
