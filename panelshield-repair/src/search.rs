//! Shortest safe plans by search over the device model, every prefix
//! checked by the shield as it grows: what the goal counterexample's
//! verified completion and verified-edit repair use, and what the symbolic
//! planner (`panelshield-planner`) plans with.
//!
//! Given a goal (state propositions), breadth-first search explores plans
//! step by step from the snapshot's abstract state. A prefix is extended only
//! while the automaton accepts every step and no LTL rule's prefix is bad;
//! prefixes with the same symbolic state and the same monitor states have the
//! same futures and are explored once. The first prefix whose last state
//! satisfies the goal and that every rule accepts as a complete plan is the
//! answer, so the plan found is a shortest safe plan over the step catalog
//! (within the depth, node and byte bounds).
//!
//! The search's memory is bounded in bytes, not only in prefixes: every
//! prefix it keeps (its state, its monitors' positions, its key in the
//! set of seen futures) is counted, and when the total would pass
//! [`SearchBounds::max_bytes`] the search stops with
//! [`SearchError::BudgetExhausted`]. A panel with many controls has many
//! successors per prefix, so a bound on expanded prefixes alone let a
//! 10 KB spec take gigabytes.

use std::collections::{HashSet, VecDeque};

use panelshield_ir::{Plan, Prop, ResolvedStep, Tri};

use crate::shield::Shield;

/// Bounds of the search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SearchBounds {
    /// Longest plan considered.
    pub max_depth: usize,
    /// Most prefixes expanded.
    pub max_nodes: usize,
    /// Most bytes of search state (kept prefixes and their keys, an
    /// estimate from their sizes): [`DEFAULT_MAX_BYTES`] by default.
    pub max_bytes: usize,
}

/// The default byte budget of a search, 512 MiB.
pub const DEFAULT_MAX_BYTES: usize = 512 << 20;

impl Default for SearchBounds {
    fn default() -> SearchBounds {
        SearchBounds {
            max_depth: 24,
            max_nodes: 200_000,
            max_bytes: DEFAULT_MAX_BYTES,
        }
    }
}

/// Why the search found no plan.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SearchError {
    /// The initial state already violates a rule.
    #[error("the initial state already violates the rule base; no plan from it can be safe")]
    BadStart,
    /// No safe plan reaches the goal within the bounds.
    #[error("no safe plan of at most {depth} steps reaches the goal ({nodes} prefixes explored)")]
    NotFound {
        /// The depth bound.
        depth: usize,
        /// Prefixes explored.
        nodes: usize,
    },
    /// The search state outgrew its byte budget before a plan was found.
    #[error(
        "search budget exhausted: the search kept {bytes} bytes of prefixes, more than its budget of {budget} bytes, without finding a safe plan ({nodes} prefixes explored, depth {depth} reached)"
    )]
    BudgetExhausted {
        /// The estimate when the search stopped.
        bytes: usize,
        /// The budget.
        budget: usize,
        /// Prefixes explored.
        nodes: usize,
        /// The deepest prefix reached (steps beyond the start).
        depth: usize,
    },
}

/// Shortest safe plan from `snapshot`'s abstract state to `goal`.
pub fn search(
    shield: &mut Shield,
    s0: &[panelshield_ir::Value],
    goal: &Prop,
    bounds: SearchBounds,
) -> Result<Plan, SearchError> {
    let steps = shield.step_catalog(Some(goal));
    let start = shield.start(s0).ok_or(SearchError::BadStart)?;
    search_steps(shield, start, goal, &steps, bounds)
}

/// The shortest safe continuation of an already checked prefix (a safe
/// plan's run, say) that makes `goal` hold at its end: the steps to append.
/// Empty when the goal holds at the prefix and every rule accepts it as a
/// complete plan. Same step catalog and bounds as [`search`].
pub fn search_extension(
    shield: &mut Shield,
    start: crate::shield::Prefix,
    goal: &Prop,
    bounds: SearchBounds,
) -> Result<Plan, SearchError> {
    let steps = shield.step_catalog(Some(goal));
    search_steps(shield, start, goal, &steps, bounds)
}

/// Breadth-first search from `start` over `steps` (see the module docs).
fn search_steps(
    shield: &mut Shield,
    start: crate::shield::Prefix,
    goal: &Prop,
    steps: &[ResolvedStep],
    bounds: SearchBounds,
) -> Result<Plan, SearchError> {
    let model = shield.panel().model.clone();
    let depth0 = start.len;
    // Node arena: (prefix, parent, step index).
    let mut nodes: Vec<(crate::shield::Prefix, usize, usize)> =
        vec![(start.clone(), usize::MAX, usize::MAX)];
    let mut seen: HashSet<(Vec<u64>, Vec<u32>)> = HashSet::new();
    seen.insert(start.key());
    let mut queue = VecDeque::from([0usize]);
    let mut expanded = 0usize;
    let mut bytes = kept_bytes(&start);
    while let Some(i) = queue.pop_front() {
        let (prefix, _, si) = nodes[i].clone();
        let facts = steps.get(si).map(|s| &s.facts);
        if goal.eval(&prefix.state, facts, model.derived()) == Tri::True && shield.accepts(&prefix)
        {
            let mut out = Vec::new();
            let mut k = i;
            while nodes[k].1 != usize::MAX {
                out.push(steps[nodes[k].2].step.clone());
                k = nodes[k].1;
            }
            out.reverse();
            return Ok(Plan::new(out));
        }
        if prefix.len - depth0 >= bounds.max_depth || expanded >= bounds.max_nodes {
            continue;
        }
        expanded += 1;
        for (k, step) in steps.iter().enumerate() {
            if let Some(next) = shield.extend(&prefix, step)
                && seen.insert(next.key())
            {
                bytes += kept_bytes(&next);
                if bytes > bounds.max_bytes {
                    return Err(SearchError::BudgetExhausted {
                        bytes,
                        budget: bounds.max_bytes,
                        nodes: expanded,
                        depth: next.len - depth0,
                    });
                }
                nodes.push((next, i, k));
                queue.push_back(nodes.len() - 1);
            }
        }
    }
    Err(SearchError::NotFound {
        depth: bounds.max_depth,
        nodes: expanded,
    })
}

/// The bytes the search keeps for one prefix: its arena entry and heap
/// (state, monitors, automaton positions), its key in the seen set (with
/// a hash-table slot), and its queue slot.
fn kept_bytes(p: &crate::shield::Prefix) -> usize {
    use std::mem::size_of;
    let (vals, dfa) = (p.state.len(), p.dfa_len());
    size_of::<(crate::shield::Prefix, usize, usize)>()
        + p.heap_bytes()
        + size_of::<(Vec<u64>, Vec<u32>)>()
        + vals * size_of::<u64>()
        + dfa * size_of::<u32>()
        + 2 * size_of::<usize>()
}
