//! The mode graph: which modes a legal step can lead to.
//!
//! Nodes are the automaton's states (node index = [`StateId`] index), edges
//! are labeled by the input that takes one mode to another. An edge
//! `q --i--> q'` exists when
//!
//! 1. some case of the IR action behind input `i` may fire in `q`: its guard
//!    is not definitely false when only the mode is known (every other
//!    variable `Unknown`, a numeric parameter NaN, which every numeric
//!    comparison treats as unknown), and no earlier case is definitely
//!    true;
//! 2. that case's effects on the mode variables give `q' ≠ q`;
//! 3. the automaton allows it: `i` is not forbidden in `q`, no guard of `i`
//!    is definitely blocking in `q` (nor a fault's `cleared` condition
//!    definitely false for its reset), and the change passes the fault-exit
//!    and transition checks.
//!
//! So the graph over-approximates the legal behaviour of the model only in
//! what the mode does not determine (interlocks, permissives, readings); it
//! is exact in the mode. **Invariant** (tested): every accepted run is a
//! path in this graph, each step either keeping the mode or following an
//! edge labeled by its own input.

use std::ops::ControlFlow;

use panelshield_ir::{Effect, Model, Run, Step, Tri, Value};
use petgraph::graph::{DiGraph, NodeIndex};
use petgraph::visit::{Dfs, EdgeFiltered, EdgeRef};

use crate::automaton::{Automaton, Cell, GuardKind};
use crate::bitset::BitSet;
use crate::check::{Cause, Violation};
use crate::ids::{InputId, StateId};

/// A mode change the panel model can make but the automaton forbids: the
/// steps the checker will flag (a lint: the table and the model disagree
/// here by design or by mistake).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RejectedChange {
    /// The mode before.
    pub from: StateId,
    /// The input.
    pub input: InputId,
    /// The mode the model may lead to.
    pub to: StateId,
    /// The first entry that rejects it.
    pub entry: String,
}

/// A path in the mode graph.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModePath {
    /// The states, first to last (one more than `inputs`).
    pub states: Vec<StateId>,
    /// The input of each edge.
    pub inputs: Vec<InputId>,
}

/// The mode graph of an automaton (see the module docs).
#[derive(Clone, Debug)]
pub struct ModeGraph {
    pub(crate) graph: DiGraph<StateId, InputId>,
    pub(crate) reachable: BitSet,
    pub(crate) concrete: BitSet,
    pub(crate) rejected: Vec<RejectedChange>,
}

/// A suggested repair for an illegal mode change: the shortest legal way
/// from the mode the step was taken in to the mode it led to.
#[derive(Clone, Debug, PartialEq)]
pub struct Suggestion {
    /// The violating step j.
    pub index: usize,
    /// The legal mode path from s_{j-1}'s mode to s_j's.
    pub path: ModePath,
    /// One IR step per edge of the path. Replacing step j by these steps
    /// reaches the same mode legally (as far as the mode graph knows; the
    /// repaired plan must be re-checked).
    pub steps: Vec<Step>,
    /// The last of `steps` is step j's own input, so inserting all the
    /// others before step j is the same repair.
    pub keeps_step: bool,
}

impl Suggestion {
    /// The steps to insert before step j when it is kept (empty otherwise).
    pub fn insert_before(&self) -> &[Step] {
        match (self.keeps_step, self.steps.split_last()) {
            (true, Some((_, init))) => init,
            _ => &[],
        }
    }
}

pub(crate) struct Built {
    pub(crate) graph: ModeGraph,
    /// Per transition entry, per `from` value: does some edge use it?
    pub(crate) used: Vec<Vec<bool>>,
}

impl ModeGraph {
    pub(crate) fn empty(n: usize) -> ModeGraph {
        ModeGraph {
            graph: DiGraph::new(),
            reachable: BitSet::new(n),
            concrete: BitSet::new(0),
            rejected: Vec::new(),
        }
    }

    /// The petgraph graph (node weight = state, edge weight = input).
    pub fn petgraph(&self) -> &DiGraph<StateId, InputId> {
        &self.graph
    }

    /// The edges out of `s`: (input, target), ascending by input.
    pub fn successors(&self, s: StateId) -> Vec<(InputId, StateId)> {
        if s.index() >= self.graph.node_count() {
            return Vec::new();
        }
        let mut out: Vec<(InputId, StateId)> = self
            .graph
            .edges(NodeIndex::new(s.index()))
            .map(|e| (*e.weight(), StateId::from_index(e.target().index())))
            .collect();
        out.sort();
        out
    }

    /// Is `s` reachable from the automaton's initial modes?
    pub fn is_reachable(&self, s: StateId) -> bool {
        self.reachable.contains(s.index())
    }

    /// The states the initial modes do not reach (the marked ones among
    /// them).
    pub fn unreachable(&self) -> Vec<StateId> {
        (0..self.graph.node_count())
            .filter(|&s| !self.reachable.contains(s))
            .map(StateId::from_index)
            .collect()
    }

    /// Every state reachable from `s` (including `s`), ascending.
    pub fn reachable_from(&self, s: StateId) -> Vec<StateId> {
        if s.index() >= self.graph.node_count() {
            return Vec::new();
        }
        let mut dfs = Dfs::new(&self.graph, NodeIndex::new(s.index()));
        let mut out = Vec::new();
        while let Some(n) = dfs.next(&self.graph) {
            out.push(StateId::from_index(n.index()));
        }
        out.sort();
        out
    }

    /// Can a sequence of legal steps lead from `a` to `b`?
    pub fn can_reach(&self, a: StateId, b: StateId) -> bool {
        let n = self.graph.node_count();
        a.index() < n
            && b.index() < n
            && petgraph::algo::has_path_connecting(
                &self.graph,
                NodeIndex::new(a.index()),
                NodeIndex::new(b.index()),
                None,
            )
    }

    /// Reachable states no legal step leads out of.
    pub fn dead_ends(&self) -> Vec<StateId> {
        self.graph
            .node_indices()
            .filter(|n| self.reachable.contains(n.index()) && self.graph.edges(*n).next().is_none())
            .map(|n| StateId::from_index(n.index()))
            .collect()
    }

    /// Mode changes the model can make that the automaton rejects.
    pub fn rejected_changes(&self) -> &[RejectedChange] {
        &self.rejected
    }

    /// The shortest path from `a` to `b` over edges whose input is a
    /// concrete step (not a set-point or wait, whose parameter the table
    /// leaves open). Among parallel edges the lowest input id is taken.
    pub fn shortest_path(&self, a: StateId, b: StateId) -> Option<ModePath> {
        let nodes = self.node_path(a, b)?;
        self.label(&nodes, None)
    }

    fn node_path(&self, a: StateId, b: StateId) -> Option<Vec<NodeIndex>> {
        let n = self.graph.node_count();
        if a.index() >= n || b.index() >= n {
            return None;
        }
        let concrete = &self.concrete;
        let g = EdgeFiltered::from_fn(&self.graph, |e| concrete.contains(e.weight().index()));
        let goal = NodeIndex::new(b.index());
        petgraph::algo::astar(
            &g,
            NodeIndex::new(a.index()),
            |x| x == goal,
            |_| 1usize,
            |_| 0,
        )
        .map(|(_, p)| p)
    }

    /// Label a node path with inputs; the last hop prefers `last`.
    fn label(&self, nodes: &[NodeIndex], last: Option<InputId>) -> Option<ModePath> {
        let mut inputs = Vec::new();
        for (i, w) in nodes.windows(2).enumerate() {
            let (x, y) = (w[0], w[1]);
            let mut cands: Vec<InputId> = self
                .graph
                .edges(x)
                .filter(|e| e.target() == y && self.concrete.contains(e.weight().index()))
                .map(|e| *e.weight())
                .collect();
            cands.sort();
            let pick = match last {
                Some(l) if i + 2 == nodes.len() && cands.contains(&l) => l,
                _ => *cands.first()?,
            };
            inputs.push(pick);
        }
        Some(ModePath {
            states: nodes
                .iter()
                .map(|n| StateId::from_index(n.index()))
                .collect(),
            inputs,
        })
    }
}

impl Automaton {
    /// The IR steps of a mode path, or `None` if one of its inputs has an
    /// open numeric parameter.
    pub fn path_steps(&self, p: &ModePath) -> Option<Vec<Step>> {
        p.inputs.iter().map(|&i| self.input_step(i)).collect()
    }

    /// For a [`Cause::MissingIntermediate`] or [`Cause::IllegalTransition`]
    /// of `run`, the shortest legal mode path from the step's mode to the
    /// mode it led to, as IR steps; paths that end with the violating
    /// step's own input are preferred when no longer, so that the repair
    /// only inserts steps (the missing OFF before REV). `None` for other
    /// causes, or when no legal path exists.
    pub fn suggest(&self, run: &Run, v: &Violation<'_>) -> Option<Suggestion> {
        if !matches!(
            v.cause,
            Cause::MissingIntermediate { .. } | Cause::IllegalTransition { .. }
        ) {
            return None;
        }
        let (pre, post) = (v.pre?, v.post?);
        let g = &self.graph;
        let last = run.step(v.index).and_then(|s| self.input_of(s));
        // Paths that end with the step's own input.
        let mut best: Option<Vec<NodeIndex>> = None;
        if let Some(l) = last.filter(|l| g.concrete.contains(l.index())) {
            let target = NodeIndex::new(post.index());
            for e in g
                .graph
                .edges_directed(target, petgraph::Direction::Incoming)
            {
                if *e.weight() != l {
                    continue;
                }
                let q = StateId::from_index(e.source().index());
                if let Some(mut p) = g.node_path(pre, q) {
                    p.push(target);
                    if best.as_ref().is_none_or(|b| p.len() < b.len()) {
                        best = Some(p);
                    }
                }
            }
        }
        let plain = g.node_path(pre, post);
        let (nodes, keeps) = match (best, plain) {
            (Some(b), Some(p)) if b.len() <= p.len() => (b, true),
            (Some(b), None) => (b, true),
            (_, Some(p)) => (p, false),
            (None, None) => return None,
        };
        let path = g.label(&nodes, if keeps { last } else { None })?;
        let steps = self.path_steps(&path)?;
        let keeps_step = keeps && path.inputs.last() == last.as_ref();
        Some(Suggestion {
            index: v.index,
            path,
            steps,
            keeps_step,
        })
    }
}

/// The graph's edges as rows per (state, input) cell (see
/// `Automaton::legal_succ`).
pub(crate) fn successor_rows(a: &Automaton) -> crate::automaton::Rows {
    let n = a.inputs.len();
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); a.n_states * n];
    for e in a.graph.graph.edge_references() {
        if let Some(c) = cells.get_mut(e.source().index() * n + e.weight().index()) {
            c.push(e.target().index() as u32);
        }
    }
    crate::automaton::Rows::build(cells.len(), |i| std::mem::take(&mut cells[i]))
}

/// Build the mode graph of `a` from the model's actions.
pub(crate) fn build(a: &Automaton, model: &Model) -> Built {
    let n = a.n_states;
    let mut graph: DiGraph<StateId, InputId> = DiGraph::with_capacity(n, n * 4);
    for s in 0..n {
        graph.add_node(StateId::from_index(s));
    }
    let mut used: Vec<Vec<bool>> = a
        .transitions
        .iter()
        .map(|t| vec![false; t.from.len()])
        .collect();
    let mut rejected = Vec::new();
    let mut mode_of_var = vec![None; a.n_vars];
    for (k, m) in a.modes.iter().enumerate() {
        if let Some(slot) = mode_of_var.get_mut(m.var.index()) {
            *slot = Some(k);
        }
    }
    let mut scratch = vec![Value::Unknown; a.n_vars];
    let mut targets: Vec<usize> = Vec::new();
    for q in 0..n {
        let qs = StateId::from_index(q);
        for (k, m) in a.modes.iter().enumerate() {
            if let (Some(slot), Some(v)) = (scratch.get_mut(m.var.index()), a.value_index(qs, k)) {
                *slot = Value::Enum(v);
            }
        }
        for (ii, input) in a.inputs.iter().enumerate() {
            let iid = InputId::from_index(ii);
            if blocked(a, q, ii, &scratch) {
                continue;
            }
            let Some(action) = model.actions().get(input.action.index()) else {
                continue;
            };
            targets.clear();
            for case in &action.cases {
                let g = case.when.as_ref().map_or(Tri::True, |p| {
                    p.eval(&scratch, Some(&input.facts), model.derived())
                });
                if g == Tri::False {
                    continue;
                }
                let mut t = q;
                let mut known = true;
                for (var, eff) in &case.set {
                    let Some(Some(k)) = mode_of_var.get(var.index()) else {
                        continue;
                    };
                    let Some(m) = a.modes.get(*k) else { continue };
                    let new = match eff {
                        Effect::Const(Value::Enum(v)) => Some(*v),
                        Effect::Arg => input
                            .arg
                            .and_then(|s| model.var(*var).value_index(model.symbol(s))),
                        Effect::Const(_) => None,
                    };
                    match (new, a.value_index(qs, *k)) {
                        (Some(v), Some(cur)) if (v as usize) < m.values.len() => {
                            t = t - cur as usize * m.stride + v as usize * m.stride;
                        }
                        _ => known = false,
                    }
                }
                if known && !targets.contains(&t) {
                    targets.push(t);
                }
                if g == Tri::True {
                    break;
                }
            }
            for &t in &targets {
                if t == q {
                    continue;
                }
                let ts = StateId::from_index(t);
                let mut bad = None;
                let _ = a.change_violations(0, qs, iid, ts, &mut |v| {
                    bad = Some(v.entry.id().to_string());
                    ControlFlow::Break(())
                });
                match bad {
                    Some(entry) => rejected.push(RejectedChange {
                        from: qs,
                        input: iid,
                        to: ts,
                        entry,
                    }),
                    None => {
                        graph.add_edge(NodeIndex::new(q), NodeIndex::new(t), iid);
                        for (k, m) in a.modes.iter().enumerate() {
                            let (Some(x), Some(y)) = (a.value_index(qs, k), a.value_index(ts, k))
                            else {
                                continue;
                            };
                            if x == y {
                                continue;
                            }
                            let d = m.values.len();
                            let Some(Cell::Declared(di)) = m.cells.get(x as usize * d + y as usize)
                            else {
                                continue;
                            };
                            let Some(decl) = m.decls.get(*di as usize) else {
                                continue;
                            };
                            for &ti in &decl.items {
                                if let Some(t) = a.transitions.get(ti as usize)
                                    && t.by.contains(ii)
                                    && t.when.as_ref().is_none_or(|(w, _)| w.contains(q))
                                    && let Some(fi) = t.from.iter().position(|&f| f == x)
                                    && let Some(u) =
                                        used.get_mut(ti as usize).and_then(|u| u.get_mut(fi))
                                {
                                    *u = true;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    let mut reachable = BitSet::new(n);
    let mut dfs = Dfs::empty(&graph);
    for s in a.initial.iter() {
        if reachable.contains(s) {
            continue;
        }
        dfs.move_to(NodeIndex::new(s));
        while let Some(x) = dfs.next(&graph) {
            reachable.insert(x.index());
        }
    }
    let mut concrete = BitSet::new(a.inputs.len());
    for (i, x) in a.inputs.iter().enumerate() {
        if x.step.is_some() {
            concrete.insert(i);
        }
    }
    Built {
        graph: ModeGraph {
            graph,
            reachable,
            concrete,
            rejected,
        },
        used,
    }
}

/// Is input `i` definitely not legal in state `q` (only the mode known)?
fn blocked(a: &Automaton, q: usize, i: usize, scratch: &[Value]) -> bool {
    if a.forbid_index.row(i).iter().any(|&f| {
        a.forbids
            .get(f as usize)
            .is_some_and(|f| f.states.contains(q))
    }) {
        return true;
    }
    for &gi in a.guard_index.row(i) {
        let Some(g) = a.guards.get(gi as usize) else {
            continue;
        };
        match (g.kind, g.cond.eval(scratch, &a.derived)) {
            (GuardKind::Interlock, Tri::True) | (GuardKind::Permissive, Tri::False) => return true,
            _ => {}
        }
    }
    a.faults.iter().any(|f| {
        f.states.contains(q)
            && f.reset.contains(i)
            && f.cleared
                .as_ref()
                .is_some_and(|c| c.eval(scratch, &a.derived) == Tri::False)
    })
}

#[cfg(test)]
mod tests {
    use panelshield_ir::{CmpOp, Tri};

    /// The mode graph gives an input with a numeric parameter the value NaN
    /// and relies on every numeric comparison of it being unknown (so that
    /// no case guard on the parameter is decided).
    #[test]
    fn nan_parameters_compare_as_unknown() {
        for op in CmpOp::ALL {
            for c in [-1.0, 0.0, 5.0, f64::INFINITY] {
                assert_eq!(
                    op.eval_interval(f64::NAN, f64::NAN, c),
                    Tri::Unknown,
                    "{op:?} {c}"
                );
            }
        }
    }
}
