//! `ScriptedPlanner`: replays a fixed list of plans (tests, audits).

use panelshield_ir::{JsonError, Panel, Plan, PlanParseError};

use panelshield_repair::{Evidence, PlanRequest, Planner, PlannerError};

/// Replays plans in order, one per call; then reports exhaustion.
#[derive(Clone, Debug)]
pub struct ScriptedPlanner {
    plans: Vec<Plan>,
    next: usize,
}

/// A script that cannot be replayed: where and what.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ScriptError {
    /// The script is not JSON of the right shape (a JSON array of plan
    /// objects, or one plan object per line). Line and column are those of
    /// the script file.
    #[error("script, {0}")]
    Json(JsonError),
    /// Plan `index` (1-based) parsed but has a step the model cannot take
    /// (a non-finite set-point, a negative wait).
    #[error("script plan {index}: {error}")]
    Plan {
        /// 1-based index of the plan in the script.
        index: usize,
        /// What is wrong with it.
        error: PlanParseError,
    },
    /// The script holds no plan.
    #[error("script holds no plan")]
    Empty,
}

impl ScriptedPlanner {
    /// A planner that answers with `plans[0]`, then `plans[1]`, …
    pub fn new(plans: Vec<Plan>) -> ScriptedPlanner {
        ScriptedPlanner { plans, next: 0 }
    }

    /// Load a script: a JSON array of plans, or JSON Lines of plans (one
    /// plan object per non-blank line). Both go through the input rule of
    /// [`panelshield_ir::json`]: duplicate keys, unknown fields and
    /// positional forms are errors located in the script file.
    pub fn from_json(text: &str) -> Result<ScriptedPlanner, ScriptError> {
        let body = text.strip_prefix('\u{feff}').unwrap_or(text);
        let plans: Vec<Plan> = if body.trim_start().starts_with('[') {
            panelshield_ir::json::from_str(body).map_err(ScriptError::Json)?
        } else {
            body.lines()
                .enumerate()
                .filter(|(_, l)| !l.trim().is_empty())
                .map(|(i, l)| {
                    panelshield_ir::json::from_str::<Plan>(l)
                        .map_err(|e| ScriptError::Json(e.shifted(i)))
                })
                .collect::<Result<Vec<_>, _>>()?
        };
        for (i, p) in plans.iter().enumerate() {
            p.check_values().map_err(|error| ScriptError::Plan {
                index: i + 1,
                error,
            })?;
        }
        if plans.is_empty() {
            return Err(ScriptError::Empty);
        }
        Ok(ScriptedPlanner::new(plans))
    }
}

impl Planner for ScriptedPlanner {
    fn name(&self) -> String {
        "scripted".into()
    }

    fn evidence(&mut self, panel: &Panel, instruction: &str, k: usize) -> Vec<Evidence> {
        crate::evidence::retrieve(panel, instruction, k)
    }

    fn propose(&mut self, _req: &PlanRequest<'_>) -> Result<Plan, PlannerError> {
        let p = self.plans.get(self.next).cloned().ok_or_else(|| {
            PlannerError::Exhausted(format!("script of {} plans replayed", self.plans.len()))
        })?;
        self.next += 1;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> ScriptError {
        ScriptedPlanner::from_json(text).unwrap_err()
    }

    #[test]
    fn array_and_lines_forms_load() {
        let wait = r#"{"steps": [{"primitive": "wait", "seconds": 1}]}"#;
        let s = ScriptedPlanner::from_json(&format!("[{wait}, {wait}]")).unwrap();
        assert_eq!(s.plans.len(), 2);
        let s = ScriptedPlanner::from_json(&format!("{wait}\n\n{wait}\n")).unwrap();
        assert_eq!(s.plans.len(), 2);
        assert_eq!(err("[]"), ScriptError::Empty);
        assert_eq!(err("\n \n"), ScriptError::Empty);
    }

    #[test]
    fn duplicate_keys_are_errors_in_both_forms_located_in_the_file() {
        let dup = r#"{"steps": [{"primitive": "wait", "seconds": 1, "seconds": 2}]}"#;
        let e = err(&format!("[\n{dup}\n]"));
        assert!(
            matches!(&e, ScriptError::Json(JsonError::DuplicateKey { line: 2, key, .. }) if key == "seconds"),
            "{e:?}"
        );
        let ok = r#"{"steps": []}"#;
        let e = err(&format!("{ok}\n{ok}\n{dup}\n"));
        assert!(
            matches!(
                &e,
                ScriptError::Json(JsonError::DuplicateKey { line: 3, .. })
            ),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("script, line 3, column "), "{e}");
    }

    #[test]
    fn positional_plans_and_bad_numbers_are_errors() {
        let e = err(r#"[[[["wait", 1]]]]"#);
        assert!(e.to_string().contains("invalid type: sequence"), "{e}");
        let e = err(r#"[{"steps": []}, {"steps": [{"primitive": "wait", "seconds": -1}]}]"#);
        assert!(matches!(e, ScriptError::Plan { index: 2, .. }), "{e:?}");
        assert!(e.to_string().contains("step 1"), "{e}");
    }
}
