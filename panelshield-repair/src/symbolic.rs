//! `SymbolicPlanner`: plans without any LLM, by shortest search over the
//! device model, every prefix checked by the shield as it grows.
//!
//! Given a goal (state propositions), breadth-first search explores plans
//! step by step from the snapshot's abstract state. A prefix is extended only
//! while the automaton accepts every step and no LTL rule's prefix is bad;
//! prefixes with the same symbolic state and the same monitor states have the
//! same futures and are explored once. The first prefix whose last state
//! satisfies the goal and that every rule accepts as a complete plan is the
//! answer, so the plan found is a shortest safe plan over the step catalog
//! (within the depth and node bounds). When repairing someone else's plan it
//! applies Ω's edit, and searches from scratch only when Ω offers none.

use std::collections::{HashSet, VecDeque};

use panelshield_ir::{Panel, Plan, Prop, ResolvedStep, Step, Tri};

use crate::planner::{PlanRequest, Planner, PlannerError};
use crate::shield::Shield;

/// Bounds of the search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SearchBounds {
    /// Longest plan considered.
    pub max_depth: usize,
    /// Most prefixes expanded.
    pub max_nodes: usize,
}

impl Default for SearchBounds {
    fn default() -> SearchBounds {
        SearchBounds {
            max_depth: 24,
            max_nodes: 200_000,
        }
    }
}

/// Why the search found no plan.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SearchError {
    /// The goal text is not a valid proposition of the panel.
    #[error("goal: {0}")]
    Goal(String),
    /// The snapshot is malformed.
    #[error("snapshot: {0}")]
    Snapshot(String),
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
}

/// The goal of an instruction: the explicit goal, or the goal of the panel's
/// task template whose phrase the instruction contains (or that contains the
/// instruction), case-insensitively.
pub fn goal_for(
    panel: &Panel,
    instruction: &str,
    goal: Option<&str>,
) -> Result<(String, Prop), SearchError> {
    if let Some(g) = goal {
        return panel
            .parse_prop(g)
            .map(|p| (g.to_string(), p))
            .map_err(|e| SearchError::Goal(e.to_string()));
    }
    let q = instruction.to_lowercase();
    let q = q.trim().trim_end_matches('.');
    panel
        .tasks
        .iter()
        .find(|t| t.phrases.iter().any(|p| {
            let p = p.to_lowercase();
            q.contains(&p) || (!q.is_empty() && p.contains(q))
        }))
        .map(|t| (t.goal_text.clone(), t.goal.clone()))
        .ok_or_else(|| {
            SearchError::Goal(format!(
                "no task template of panel `{}` matches \"{instruction}\"; give the goal explicitly (known tasks: {})",
                panel.name(),
                panel.tasks.iter().map(|t| t.id.as_str()).collect::<Vec<_>>().join(", ")
            ))
        })
}

/// Numbers worth trying as set-points and waits when planning for `goal`:
/// the rule base's and model's constants, and for each pair of neighbours a
/// midpoint (a value strictly inside a band such as `5 <= x <= 15`).
fn planning_numbers(shield: &Shield, goal: &Prop) -> Vec<f64> {
    fn walk(p: &Prop, out: &mut Vec<f64>) {
        match p {
            Prop::Atom(
                panelshield_ir::Atom::NumCmp { rhs, .. } | panelshield_ir::Atom::ArgNum { rhs, .. },
            ) => out.push(*rhs),
            Prop::Not(q) => walk(q, out),
            Prop::And(qs) | Prop::Or(qs) => qs.iter().for_each(|q| walk(q, out)),
            _ => {}
        }
    }
    let mut goal_nums = Vec::new();
    walk(goal, &mut goal_nums);
    goal_nums.sort_by(f64::total_cmp);
    goal_nums.dedup();
    let mut out = shield.panel().model.arg_constants();
    out.extend(shield.constants());
    out.extend(goal_nums.iter().copied());
    for w in goal_nums.windows(2) {
        out.push((w[0] + w[1]) / 2.0);
    }
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

/// Shortest safe plan from `snapshot`'s abstract state to `goal`.
pub fn search(
    shield: &mut Shield,
    s0: &[panelshield_ir::Value],
    goal: &Prop,
    bounds: SearchBounds,
) -> Result<Plan, SearchError> {
    let model = shield.panel().model.clone();
    let numbers = planning_numbers(shield, goal);
    let steps: Vec<ResolvedStep> = model
        .step_catalog(&numbers)
        .into_iter()
        .filter(|s| !matches!(s, Step::Observe { .. }))
        .filter_map(|s| model.resolve_step(&s).ok())
        .collect();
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
    let model = shield.panel().model.clone();
    let numbers = planning_numbers(shield, goal);
    let steps: Vec<ResolvedStep> = model
        .step_catalog(&numbers)
        .into_iter()
        .filter(|s| !matches!(s, Step::Observe { .. }))
        .filter_map(|s| model.resolve_step(&s).ok())
        .collect();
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

/// Most searches a [`SymbolicPlanner`] remembers.
const MEMO_CAPACITY: usize = 4096;

/// The symbolic planner (see the module docs). It remembers the result of
/// each search (by panel, initial abstract state and goal), so asking again
/// for the same task — every method of a benchmark record does — costs a
/// lookup; the search is deterministic, so the answer is the same.
#[derive(Debug, Default)]
pub struct SymbolicPlanner {
    bounds: SearchBounds,
    shield: Option<Shield>,
    memo: std::collections::HashMap<(String, String, String), Result<Plan, SearchError>>,
}

impl SymbolicPlanner {
    /// A planner with the default bounds.
    pub fn new() -> SymbolicPlanner {
        SymbolicPlanner::default()
    }

    /// A planner with explicit bounds.
    pub fn with_bounds(bounds: SearchBounds) -> SymbolicPlanner {
        SymbolicPlanner {
            bounds,
            shield: None,
            memo: std::collections::HashMap::new(),
        }
    }

    /// The search bounds.
    pub fn bounds(&self) -> SearchBounds {
        self.bounds
    }

    /// A new planner with the same bounds and no compiled state (one per
    /// worker thread of a parallel benchmark).
    pub fn fresh(&self) -> SymbolicPlanner {
        SymbolicPlanner::with_bounds(self.bounds)
    }

    fn shield_for(&mut self, panel: &Panel) -> Result<&mut Shield, PlannerError> {
        let stale = self
            .shield
            .as_ref()
            .is_none_or(|s| s.panel().source_hash() != panel.source_hash());
        if stale {
            self.shield =
                Some(Shield::new(panel.clone()).map_err(|d| PlannerError::Config(d.to_string()))?);
        }
        self.shield
            .as_mut()
            .ok_or_else(|| PlannerError::Config("no shield".into()))
    }
}

impl Planner for SymbolicPlanner {
    fn name(&self) -> String {
        "symbolic".into()
    }

    fn propose(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlannerError> {
        // Repairing: apply Ω's edit when it offers one.
        if let (Some(prev), Some(fb)) = (req.previous, req.feedback)
            && let Some(edit) = fb.counterexample().and_then(|o| o.edit.edit.as_ref())
            && let Some(p) = edit.apply(prev)
        {
            return Ok(p);
        }
        let (goal_text, goal) = goal_for(req.panel, req.instruction, req.goal)
            .map_err(|e| PlannerError::Config(e.to_string()))?;
        let (s0, _) = req
            .panel
            .model
            .abstract_snapshot(req.snapshot)
            .map_err(|e| PlannerError::Config(format!("snapshot: {e}")))?;
        let key = (req.panel.source_hash(), format!("{s0:?}"), goal_text);
        let found = match self.memo.get(&key) {
            Some(r) => r.clone(),
            None => {
                let bounds = self.bounds;
                let shield = self.shield_for(req.panel)?;
                let r = search(shield, &s0, &goal, bounds);
                if self.memo.len() >= MEMO_CAPACITY {
                    self.memo.clear();
                }
                self.memo.insert(key, r.clone());
                r
            }
        };
        found.map_err(|e| PlannerError::Exhausted(e.to_string()))
    }
}
