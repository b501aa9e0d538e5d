//! Plan edits: the minimal local modifications Ω.edit proposes, and the
//! step-level edit distance between plans.

use std::fmt;

use panelshield_ir::{Plan, Step};
use serde::{Deserialize, Serialize};

/// One local modification of a plan. Every position is a 1-based step
/// number, the numbering of Ω's `idx`, of run states (state i is produced by
/// step i) and of every message: `at: 1` is the first step, and an insertion
/// or move before step `len + 1` appends.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Edit {
    /// Insert `steps` before step `at` (`at == len + 1` appends).
    Insert {
        /// The step number the steps go before.
        at: usize,
        /// The steps to insert, in order.
        steps: Vec<Step>,
    },
    /// Delete step `at`.
    Delete {
        /// Step number.
        at: usize,
    },
    /// Replace step `at` by `step`.
    Replace {
        /// Step number.
        at: usize,
        /// The new step.
        step: Step,
    },
    /// Change a parameter of step `at` (same primitive and control).
    ChangeParameter {
        /// Step number.
        at: usize,
        /// The step with the new parameter.
        step: Step,
    },
    /// Replace step `at` by the sequence `steps` (the automaton's
    /// shortest legal mode path when the step itself must change).
    ReplaceWith {
        /// Step number.
        at: usize,
        /// The replacement steps, in order.
        steps: Vec<Step>,
    },
    /// Move step `from` so that it comes before the step now numbered `to`
    /// (`to` counted in the plan before the move; `len + 1` moves it to the
    /// end).
    Move {
        /// The step number of the step to move.
        from: usize,
        /// The step number it goes before.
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

    /// Apply to a plan; `None` when a position is out of range (0, or past
    /// the plan) or a move would change nothing.
    pub fn apply(&self, plan: &Plan) -> Option<Plan> {
        let Splice {
            keep,
            items,
            resume,
        } = self.splice(plan.steps.len())?;
        let mut steps = Vec::with_capacity(keep + items.len() + plan.steps.len() - resume);
        steps.extend_from_slice(&plan.steps[..keep]);
        for it in items {
            steps.push(match it {
                Item::Orig(i) => plan.steps[i].clone(),
                Item::New(s) => s.clone(),
            });
        }
        steps.extend_from_slice(&plan.steps[resume..]);
        Some(Plan {
            steps,
            rationale: plan.rationale.clone(),
        })
    }

    /// The edited plan as `plan[..keep] ++ items ++ plan[resume..]` (0-based
    /// slice bounds) for a plan of `len` steps; `None` exactly when
    /// [`Edit::apply`] is. The incremental edit search checks an edit by
    /// extending the shared prefix `plan[..keep]` with the items only.
    pub(crate) fn splice(&self, len: usize) -> Option<Splice<'_>> {
        // Steps `at..at + drop` (1-based) give way to `steps`.
        fn one(len: usize, at: usize, steps: &[Step], drop: usize) -> Option<Splice<'_>> {
            if at == 0 || at - 1 + drop > len {
                return None;
            }
            Some(Splice {
                keep: at - 1,
                items: steps.iter().map(Item::New).collect(),
                resume: at - 1 + drop,
            })
        }
        match self {
            Edit::Insert { at, steps } => one(len, *at, steps, 0),
            Edit::Delete { at } => one(len, *at, &[], 1),
            Edit::Replace { at, step } | Edit::ChangeParameter { at, step } => {
                one(len, *at, std::slice::from_ref(step), 1)
            }
            Edit::ReplaceWith { at, steps } => one(len, *at, steps, 1),
            Edit::Move { from, to } => {
                if *from == 0 || *to == 0 || *from > len || *to > len + 1 || from == to {
                    return None;
                }
                let (f, t) = (from - 1, to - 1);
                if t > f {
                    // plan[..f] ++ plan[f+1..t] ++ [plan[f]] ++ plan[t..]
                    let mut items: Vec<Item<'_>> = (f + 1..t).map(Item::Orig).collect();
                    items.push(Item::Orig(f));
                    Some(Splice {
                        keep: f,
                        items,
                        resume: t,
                    })
                } else {
                    // plan[..t] ++ [plan[f]] ++ plan[t..f] ++ plan[f+1..]
                    let mut items = vec![Item::Orig(f)];
                    items.extend((t..f).map(Item::Orig));
                    Some(Splice {
                        keep: t,
                        items,
                        resume: f + 1,
                    })
                }
            }
        }
    }

    /// The instruction sentence for a prompt, given the plan it applies to.
    pub fn describe(&self, plan: &Plan) -> String {
        let step_at = |n: usize| {
            n.checked_sub(1)
                .and_then(|i| plan.steps.get(i))
                .map_or_else(|| "the end".to_string(), |s| format!("`{s}`"))
        };
        let list = |steps: &[Step]| {
            steps
                .iter()
                .map(|s| format!("`{s}`"))
                .collect::<Vec<_>>()
                .join(", then ")
        };
        match self {
            Edit::Insert { at, steps } => {
                if *at > plan.steps.len() {
                    format!("Append {} at the end.", list(steps))
                } else {
                    format!(
                        "Insert {} before step {at} ({}).",
                        list(steps),
                        step_at(*at)
                    )
                }
            }
            Edit::Delete { at } => format!("Delete step {at} ({}).", step_at(*at)),
            Edit::ReplaceWith { at, steps } => {
                format!("Replace step {at} ({}) by {}.", step_at(*at), list(steps))
            }
            Edit::Replace { at, step } => {
                format!("Replace step {at} ({}) by `{step}`.", step_at(*at))
            }
            Edit::ChangeParameter { at, step } => {
                format!("Change step {at} ({}) to `{step}`.", step_at(*at))
            }
            Edit::Move { from, to } => {
                if *to > plan.steps.len() {
                    format!("Move step {from} ({}) to the end.", step_at(*from))
                } else {
                    format!(
                        "Move step {from} ({}) before step {to} ({}).",
                        step_at(*from),
                        step_at(*to)
                    )
                }
            }
        }
    }
}

/// One step of a [`Splice`]: a step of the original plan (0-based) or a
/// new one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Item<'a> {
    /// `plan.steps[i]`.
    Orig(usize),
    /// A step the edit brings in.
    New(&'a Step),
}

/// An edit as a splice of the plan (see [`Edit::splice`]).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Splice<'a> {
    /// Steps `plan[..keep]` are unchanged.
    pub keep: usize,
    /// What comes after them.
    pub items: Vec<Item<'a>>,
    /// Then `plan[resume..]`.
    pub resume: usize,
}

impl fmt::Display for Edit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Edit::Insert { at, steps } => {
                write!(f, "insert at {}:", at)?;
                for s in steps {
                    write!(f, " {s}")?;
                }
                Ok(())
            }
            Edit::Delete { at } => write!(f, "delete {}", at),
            Edit::ReplaceWith { at, steps } => {
                write!(f, "replace {} by:", at)?;
                for s in steps {
                    write!(f, " {s}")?;
                }
                Ok(())
            }
            Edit::Replace { at, step } => write!(f, "replace {} by {step}", at),
            Edit::ChangeParameter { at, step } => write!(f, "change {} to {step}", at),
            Edit::Move { from, to } => write!(f, "move {} before {}", from, to),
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
            at: 2,
            steps: vec![w(9.0), w(8.0)],
        };
        assert_eq!(e.size(), 2);
        assert_eq!(
            e.apply(&p).unwrap().steps,
            vec![w(1.0), w(9.0), w(8.0), w(2.0), w(3.0)]
        );
        assert_eq!(
            Edit::Move { from: 1, to: 4 }.apply(&p).unwrap().steps,
            vec![w(2.0), w(3.0), w(1.0)]
        );
        assert_eq!(
            Edit::Move { from: 3, to: 1 }.apply(&p).unwrap().steps,
            vec![w(3.0), w(1.0), w(2.0)]
        );
        assert_eq!(Edit::Delete { at: 4 }.apply(&p), None);
        assert_eq!(Edit::Delete { at: 0 }.apply(&p), None);
        assert_eq!(
            Edit::Insert {
                at: 1,
                steps: vec![w(0.0)]
            }
            .describe(&p),
            "Insert `wait(0 s)` before step 1 (`wait(1 s)`)."
        );
    }

    /// The edit applied the naive way, on a `Vec`, from the documented
    /// 1-based meaning of each position.
    fn naive(e: &Edit, steps: &[Step]) -> Option<Vec<Step>> {
        let n = steps.len();
        let mut v = steps.to_vec();
        match e {
            Edit::Insert { at, steps: s } => {
                if !(1..=n + 1).contains(at) {
                    return None;
                }
                for (k, x) in s.iter().enumerate() {
                    v.insert(at - 1 + k, x.clone());
                }
            }
            Edit::Delete { at } => {
                if !(1..=n).contains(at) {
                    return None;
                }
                v.remove(at - 1);
            }
            Edit::Replace { at, step } | Edit::ChangeParameter { at, step } => {
                if !(1..=n).contains(at) {
                    return None;
                }
                v[at - 1] = step.clone();
            }
            Edit::ReplaceWith { at, steps: s } => {
                if !(1..=n).contains(at) {
                    return None;
                }
                v.remove(at - 1);
                for (k, x) in s.iter().enumerate() {
                    v.insert(at - 1 + k, x.clone());
                }
            }
            Edit::Move { from, to } => {
                if !(1..=n).contains(from) || !(1..=n + 1).contains(to) || from == to {
                    return None;
                }
                // Mark the step, insert a copy before step `to`, drop the old.
                let moved = v[from - 1].clone();
                let mut out = Vec::new();
                for (i, x) in v.iter().enumerate() {
                    if i + 1 == *to {
                        out.push(moved.clone());
                    }
                    if i + 1 != *from {
                        out.push(x.clone());
                    }
                }
                if *to == n + 1 {
                    out.push(moved);
                }
                v = out;
            }
        }
        Some(v)
    }

    fn any_edit() -> impl Strategy<Value = Edit> {
        let steps = proptest::collection::vec((10u8..14).prop_map(|x| w(f64::from(x))), 0..3);
        prop_oneof![
            (0usize..8, steps.clone()).prop_map(|(at, steps)| Edit::Insert { at, steps }),
            (0usize..8).prop_map(|at| Edit::Delete { at }),
            (0usize..8, 10u8..14).prop_map(|(at, x)| Edit::Replace {
                at,
                step: w(f64::from(x))
            }),
            (0usize..8, 10u8..14).prop_map(|(at, x)| Edit::ChangeParameter {
                at,
                step: w(f64::from(x))
            }),
            (0usize..8, steps).prop_map(|(at, steps)| Edit::ReplaceWith { at, steps }),
            (0usize..8, 0usize..8).prop_map(|(from, to)| Edit::Move { from, to }),
        ]
    }

    proptest! {
        /// `apply` (through `splice`, which the incremental search uses)
        /// matches the documented 1-based meaning on every position,
        /// including the out-of-range ones.
        #[test]
        fn apply_matches_the_naive_meaning(
            a in proptest::collection::vec(0u8..4, 0..6),
            e in any_edit(),
        ) {
            let steps: Vec<Step> = a.iter().map(|&x| w(f64::from(x))).collect();
            let got = e.apply(&Plan::new(steps.clone())).map(|p| p.steps);
            prop_assert_eq!(got, naive(&e, &steps));
        }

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
            let e = Edit::Insert { at: a.len() / 2 + 1, steps: vec![w(7.0)] };
            prop_assert_eq!(edit_distance(&a, &e.apply(&p).unwrap().steps), 1);
        }
    }
}
