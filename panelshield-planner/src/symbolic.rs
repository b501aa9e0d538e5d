//! `SymbolicPlanner`: plans without any LLM, by shortest search over the
//! device model ([`panelshield_repair::search`]), every prefix checked by
//! the shield as it grows. When repairing someone else's plan it applies
//! Ω's edit, and searches from scratch only when Ω offers none.

use panelshield_ir::{Panel, Plan};
use panelshield_repair::search::{SearchBounds, SearchError, search};
use panelshield_repair::shield::Shield;
use panelshield_repair::{Evidence, PlanRequest, Planner, PlannerError};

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
        crate::shield_for(&mut self.shield, panel)
    }
}

impl Planner for SymbolicPlanner {
    fn name(&self) -> String {
        "symbolic".into()
    }

    fn evidence(&mut self, panel: &Panel, instruction: &str, k: usize) -> Vec<Evidence> {
        crate::evidence::retrieve(panel, instruction, k)
    }

    fn propose(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlannerError> {
        // Repairing: apply Ω's edit when it offers one.
        if let (Some(prev), Some(fb)) = (req.previous, req.feedback)
            && let Some(edit) = fb.counterexample().and_then(|o| o.edit.edit.as_ref())
            && let Some(p) = edit.apply(prev)
        {
            return Ok(p);
        }
        let (goal_text, goal) = req
            .panel
            .goal_for(req.instruction, req.goal)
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
