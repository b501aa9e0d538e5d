//! `ScriptedPlanner`: replays a fixed list of plans (tests, audits).

use panelshield_ir::Plan;

use crate::planner::{PlanRequest, Planner, PlannerError};

/// Replays plans in order, one per call; then reports exhaustion.
#[derive(Clone, Debug)]
pub struct ScriptedPlanner {
    plans: Vec<Plan>,
    next: usize,
}

impl ScriptedPlanner {
    /// A planner that answers with `plans[0]`, then `plans[1]`, …
    pub fn new(plans: Vec<Plan>) -> ScriptedPlanner {
        ScriptedPlanner { plans, next: 0 }
    }

    /// Load a script: a JSON array of plans, or JSON Lines of plans.
    pub fn from_json(text: &str) -> Result<ScriptedPlanner, String> {
        let trimmed = text.trim_start();
        let plans = if trimmed.starts_with('[') {
            let values: Vec<serde_json::Value> = serde_json::from_str(text)
                .map_err(|e| format!("script, line {}, column {}: {e}", e.line(), e.column()))?;
            values
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    Plan::from_json(&v.to_string())
                        .map_err(|e| format!("script plan {}: {e}", i + 1))
                })
                .collect::<Result<Vec<_>, _>>()?
        } else {
            text.lines()
                .enumerate()
                .filter(|(_, l)| !l.trim().is_empty())
                .map(|(i, l)| Plan::from_json(l).map_err(|e| format!("script line {}: {e}", i + 1)))
                .collect::<Result<Vec<_>, _>>()?
        };
        if plans.is_empty() {
            return Err("script holds no plan".into());
        }
        Ok(ScriptedPlanner::new(plans))
    }
}

impl Planner for ScriptedPlanner {
    fn name(&self) -> String {
        "scripted".into()
    }

    fn propose(&mut self, _req: &PlanRequest<'_>) -> Result<Plan, PlannerError> {
        let p = self.plans.get(self.next).cloned().ok_or_else(|| {
            PlannerError::Exhausted(format!("script of {} plans replayed", self.plans.len()))
        })?;
        self.next += 1;
        Ok(p)
    }
}
