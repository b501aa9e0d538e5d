//! Plan edits: the minimal local modifications Ω.edit proposes, and the
//! step-level edit distance between plans.

use std::fmt;

use panelshield_ir::{Plan, Step};
use serde::{Deserialize, Serialize};

/// One local modification of a plan. Positions are 0-based indices into
/// `plan.steps`; step numbers in messages are 1-based like run indices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Edit {
    /// Insert `steps` before position `at` (`at == len` appends).
    Insert {
        /// Insertion position.
        at: usize,
        /// The steps to insert, in order.
        steps: Vec<Step>,
    },
    /// Delete the step at `at`.
    Delete {
        /// Position.
        at: usize,
    },
    /// Replace the step at `at` by `step`.
    Replace {
        /// Position.
        at: usize,
        /// The new step.
        step: Step,
    },
    /// Change a parameter of the step at `at` (same primitive and control).
    ChangeParameter {
        /// Position.
        at: usize,
        /// The step with the new parameter.
        step: Step,
    },
    /// Replace the step at `at` by the sequence `steps` (the automaton's
    /// shortest legal mode path when the step itself must change).
    ReplaceWith {
        /// Position.
        at: usize,
        /// The replacement steps, in order.
        steps: Vec<Step>,
    },
    /// Move the step at `from` so that it comes before the step now at `to`
    /// (`to` counted in the plan before the move).
    Move {
        /// Current position.
        from: usize,
        /// Target position.
        to: usize,
    },
}

impl Edit {
    /// Size in steps: inserted steps count one each, everything else one.
    pub fn size(&self) -> usize {
        match self {
            Edit::Insert { steps, .. } | Edit::ReplaceWith { steps, .. } => steps.len(),
            _ => 1,
        }
    }

    /// Apply to a plan; `None` when a position is out of range.
    pub fn apply(&self, plan: &Plan) -> Option<Plan> {
        let mut p = plan.clone();
        let n = p.steps.len();
        match self {
            Edit::Insert { at, steps } => {
                if *at > n {
                    return None;
                }
                p.steps.splice(*at..*at, steps.iter().cloned());
            }
            Edit::Delete { at } => {
                if *at >= n {
                    return None;
                }
                p.steps.remove(*at);
            }
            Edit::Replace { at, step } | Edit::ChangeParameter { at, step } => {
                *p.steps.get_mut(*at)? = step.clone();
            }
            Edit::ReplaceWith { at, steps } => {
                if *at >= n {
                    return None;
                }
                p.steps.splice(*at..*at + 1, steps.iter().cloned());
            }
            Edit::Move { from, to } => {
                if *from >= n || *to > n || from == to {
                    return None;
                }
                let s = p.steps.remove(*from);
                let to = if to > from { to - 1 } else { *to };
                p.steps.insert(to, s);
            }
        }
        Some(p)
    }

    /// The instruction sentence for a prompt, given the plan it applies to.
    pub fn describe(&self, plan: &Plan) -> String {
        let step_at = |i: usize| {
            plan.steps
                .get(i)
                .map_or_else(|| "the end".to_string(), |s| format!("`{s}`"))
        };
        match self {
            Edit::Insert { at, steps } => {
                let list = steps
                    .iter()
                    .map(|s| format!("`{s}`"))
                    .collect::<Vec<_>>()
                    .join(", then ");
                if *at >= plan.steps.len() {
                    format!("Append {list} at the end.")
                } else {
                    format!("Insert {list} before step {} ({}).", at + 1, step_at(*at))
                }
            }
            Edit::Delete { at } => format!("Delete step {} ({}).", at + 1, step_at(*at)),
            Edit::ReplaceWith { at, steps } => {
                let list = steps
                    .iter()
                    .map(|s| format!("`{s}`"))
                    .collect::<Vec<_>>()
                    .join(", then ");
                format!("Replace step {} ({}) by {list}.", at + 1, step_at(*at))
            }
            Edit::Replace { at, step } => {
                format!("Replace step {} ({}) by `{step}`.", at + 1, step_at(*at))
            }
            Edit::ChangeParameter { at, step } => {
                format!("Change step {} ({}) to `{step}`.", at + 1, step_at(*at))
            }
            Edit::Move { from, to } => {
                format!(
                    "Move step {} ({}) before step {} ({}).",
                    from + 1,
                    step_at(*from),
                    to + 1,
                    step_at(*to)
                )
            }
        }
    }
}

impl fmt::Display for Edit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Edit::Insert { at, steps } => {
                write!(f, "insert at {}:", at + 1)?;
                for s in steps {
                    write!(f, " {s}")?;
                }
                Ok(())
            }
            Edit::Delete { at } => write!(f, "delete {}", at + 1),
            Edit::ReplaceWith { at, steps } => {
                write!(f, "replace {} by:", at + 1)?;
                for s in steps {
                    write!(f, " {s}")?;
                }
                Ok(())
            }
            Edit::Replace { at, step } => write!(f, "replace {} by {step}", at + 1),
            Edit::ChangeParameter { at, step } => write!(f, "change {} to {step}", at + 1),
            Edit::Move { from, to } => write!(f, "move {} before {}", from + 1, to + 1),
        }
    }
}

/// Step-level Levenshtein distance: insertions, deletions and substitutions
/// of whole steps.
pub fn edit_distance(a: &[Step], b: &[Step]) -> usize {
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, x) in a.iter().enumerate() {
        cur[0] = i + 1;
        for (j, y) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(x != y);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn w(s: f64) -> Step {
        Step::Wait { seconds: s }
    }

    #[test]
    fn apply_and_size() {
        let p = Plan::new(vec![w(1.0), w(2.0), w(3.0)]);
        let e = Edit::Insert {
            at: 1,
            steps: vec![w(9.0), w(8.0)],
        };
        assert_eq!(e.size(), 2);
        assert_eq!(
            e.apply(&p).unwrap().steps,
            vec![w(1.0), w(9.0), w(8.0), w(2.0), w(3.0)]
        );
        assert_eq!(
            Edit::Move { from: 0, to: 3 }.apply(&p).unwrap().steps,
            vec![w(2.0), w(3.0), w(1.0)]
        );
        assert_eq!(
            Edit::Move { from: 2, to: 0 }.apply(&p).unwrap().steps,
            vec![w(3.0), w(1.0), w(2.0)]
        );
        assert_eq!(Edit::Delete { at: 3 }.apply(&p), None);
        assert_eq!(
            Edit::Insert {
                at: 0,
                steps: vec![w(0.0)]
            }
            .describe(&p),
            "Insert `wait(0 s)` before step 1 (`wait(1 s)`)."
        );
    }

    proptest! {
        #[test]
        fn distance_is_a_metric_bounded_by_edits(
            a in proptest::collection::vec(0u8..4, 0..8),
            b in proptest::collection::vec(0u8..4, 0..8),
            c in proptest::collection::vec(0u8..4, 0..8),
        ) {
            let s = |v: &[u8]| v.iter().map(|&x| w(f64::from(x))).collect::<Vec<_>>();
            let (a, b, c) = (s(&a), s(&b), s(&c));
            let d = edit_distance(&a, &b);
            prop_assert_eq!(d, edit_distance(&b, &a));
            prop_assert_eq!(edit_distance(&a, &a), 0);
            prop_assert!(d <= a.len().max(b.len()));
            prop_assert!(d >= a.len().abs_diff(b.len()));
            prop_assert!(edit_distance(&a, &c) <= d + edit_distance(&b, &c));
            // One edit changes the distance by at most its size.
            let p = Plan::new(a.clone());
            let e = Edit::Insert { at: a.len() / 2, steps: vec![w(7.0)] };
            prop_assert_eq!(edit_distance(&a, &e.apply(&p).unwrap().steps), 1);
        }
    }
}
