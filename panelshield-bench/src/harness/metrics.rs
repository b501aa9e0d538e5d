//! The metrics of the paper's tables, computed from the runs.
//!
//! | metric | definition |
//! |---|---|
//! | success rate | runs whose executed plan the full shield passes and whose run reaches the goal, within the budget / runs |
//! | violation rate | runs whose executed plan breaks a rule of the full rule base / runs (a run that executes nothing does not violate) |
//! | LTL / FSM violations | runs whose executed plan breaks an LTL rule / a safety-automaton entry, / runs (a plan that breaks both counts in both) |
//! | repair iterations | planner calls after the first, mean over the *successful* runs of closed-loop methods (and over those of them that needed a repair) |
//! | rejections by LTL / FSM | rejected plans with some LTL (FSM) violation / rejected plans (a plan both flag counts in both) |
//! | edit size per repair | step-level Levenshtein distance between consecutive plans, mean over every repair |
//! | earliest-violation step | for every plan the method's own checker rejected, the index of its earliest violation (1-based step), mean |
//! | latency | planning, verification (the method's own checker) and their sum per run, mean over runs |
//!
//! Rates come with a 95% Wilson score interval.

use std::collections::BTreeMap;

use serde::Serialize;

use super::methods::{Method, RunRecord};

/// A proportion with its 95% Wilson score interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Rate {
    /// Successes.
    pub k: usize,
    /// Trials.
    pub n: usize,
    /// k / n (0 when n = 0).
    pub value: f64,
    /// Lower end of the interval.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Rate {
    /// `k` of `n`.
    pub fn new(k: usize, n: usize) -> Rate {
        if n == 0 {
            return Rate {
                k,
                n,
                value: 0.0,
                lo: 0.0,
                hi: 0.0,
            };
        }
        let (kf, nf) = (k as f64, n as f64);
        let p = kf / nf;
        let z = 1.959_963_984_540_054_f64;
        let z2 = z * z;
        let denom = 1.0 + z2 / nf;
        let center = (p + z2 / (2.0 * nf)) / denom;
        let half = z * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt() / denom;
        Rate {
            k,
            n,
            value: p,
            lo: (center - half).max(0.0),
            hi: (center + half).min(1.0),
        }
    }

    /// Percent.
    pub fn pct(&self) -> f64 {
        self.value * 100.0
    }
}

/// A mean with its sample count (`None` when there are no samples).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Mean {
    /// The mean.
    pub value: Option<f64>,
    /// Samples.
    pub n: usize,
}

impl Mean {
    /// The mean of `xs`.
    pub fn of(xs: impl IntoIterator<Item = f64>) -> Mean {
        let (mut s, mut n) = (0.0, 0usize);
        for x in xs {
            s += x;
            n += 1;
        }
        Mean {
            value: (n > 0).then(|| s / n as f64),
            n,
        }
    }
}

/// The metrics of one group of runs (a method, at a level or overall).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Cell {
    /// Runs.
    pub n: usize,
    /// Success rate.
    pub success: Rate,
    /// Violation rate.
    pub violation: Rate,
    /// Executed plans breaking an LTL rule.
    pub ltl_violation: Rate,
    /// Executed plans breaking an automaton entry.
    pub fsm_violation: Rate,
    /// Runs that executed a plan.
    pub executed: Rate,
    /// Repair iterations of successful runs (closed-loop methods only).
    pub repairs: Mean,
    /// Edit size per repair.
    pub edit_size: Mean,
    /// Earliest-violation step of the plans the method's checker rejected.
    pub earliest_step: Mean,
    /// Rejected plans with some LTL violation / rejected plans.
    pub rejected_ltl_share: Rate,
    /// Rejected plans with some safety-automaton violation / rejected plans.
    pub rejected_fsm_share: Rate,
    /// Repair iterations of successful runs that needed at least one.
    pub repairs_needed: Mean,
    /// Planning time per run, seconds.
    pub planning_s: Mean,
    /// Verification time per run, seconds.
    pub verification_s: Mean,
    /// Total time per run, seconds.
    pub total_s: Mean,
    /// Planner calls per run.
    pub planner_calls: Mean,
    /// Planner calls per successful run.
    pub planner_calls_success: Mean,
    /// Verified edits the loop applied, per run.
    pub applied_edits: Mean,
    /// Runs that did not succeed, by why (the class of the executed plan,
    /// or of the last plan of a rejected run).
    pub failures: BTreeMap<&'static str, usize>,
    /// Every planner reply, by class.
    pub replies: BTreeMap<&'static str, usize>,
    /// Latency per planner call, seconds (model endpoints only).
    pub call_latency_s: Mean,
    /// Prompt tokens per planner call, as servers reported them.
    pub prompt_tokens: Mean,
    /// Completion tokens per planner call.
    pub completion_tokens: Mean,
}

/// Compute a cell over runs of one method.
pub fn cell(method: Method, runs: &[&RunRecord]) -> Cell {
    let n = runs.len();
    let count = |f: &dyn Fn(&RunRecord) -> bool| runs.iter().filter(|r| f(r)).count();
    let rejected: usize = runs.iter().map(|r| r.rejected_earliest.len()).sum();
    Cell {
        n,
        success: Rate::new(count(&|r| r.success), n),
        violation: Rate::new(count(&|r| r.violation), n),
        ltl_violation: Rate::new(count(&|r| r.violated_ltl), n),
        fsm_violation: Rate::new(count(&|r| r.violated_fsm), n),
        executed: Rate::new(count(&|r| r.executed), n),
        repairs: if method.repairs() {
            Mean::of(runs.iter().filter(|r| r.success).map(|r| r.repairs as f64))
        } else {
            Mean { value: None, n: 0 }
        },
        edit_size: Mean::of(
            runs.iter()
                .flat_map(|r| r.edit_sizes.iter().map(|&d| d as f64)),
        ),
        earliest_step: Mean::of(
            runs.iter()
                .flat_map(|r| r.rejected_earliest.iter().map(|&d| d as f64)),
        ),
        rejected_ltl_share: Rate::new(runs.iter().map(|r| r.rejected_ltl).sum(), rejected),
        rejected_fsm_share: Rate::new(runs.iter().map(|r| r.rejected_fsm).sum(), rejected),
        repairs_needed: if method.repairs() {
            Mean::of(
                runs.iter()
                    .filter(|r| r.success && r.repairs > 0)
                    .map(|r| r.repairs as f64),
            )
        } else {
            Mean { value: None, n: 0 }
        },
        planning_s: Mean::of(runs.iter().map(|r| r.planning_s)),
        verification_s: Mean::of(runs.iter().map(|r| r.verification_s)),
        total_s: Mean::of(runs.iter().map(|r| r.total_s())),
        planner_calls: Mean::of(runs.iter().map(|r| r.planner_calls as f64)),
        planner_calls_success: Mean::of(
            runs.iter()
                .filter(|r| r.success)
                .map(|r| r.planner_calls as f64),
        ),
        applied_edits: Mean::of(runs.iter().map(|r| r.applied_edits as f64)),
        failures: {
            let mut m = BTreeMap::new();
            for r in runs.iter().filter(|r| !r.success) {
                if let Some(f) = r.failure {
                    *m.entry(f.name()).or_insert(0) += 1;
                }
            }
            m
        },
        replies: {
            let mut m = BTreeMap::new();
            for c in runs.iter().flat_map(|r| &r.replies) {
                *m.entry(c.name()).or_insert(0) += 1;
            }
            m
        },
        call_latency_s: Mean::of(
            runs.iter()
                .flat_map(|r| r.calls.iter().map(|c| c.latency_s)),
        ),
        prompt_tokens: Mean::of(runs.iter().flat_map(|r| {
            r.calls
                .iter()
                .filter_map(|c| c.prompt_tokens.map(|t| t as f64))
        })),
        completion_tokens: Mean::of(runs.iter().flat_map(|r| {
            r.calls
                .iter()
                .filter_map(|c| c.completion_tokens.map(|t| t as f64))
        })),
    }
}

/// One method's metrics: per level and overall.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MethodSummary {
    /// The method.
    pub method: Method,
    /// Its label.
    pub label: &'static str,
    /// Levels 1, 2, 3 (`None` when no record of the level ran).
    pub by_level: [Option<Cell>; 3],
    /// Per panel, in first-seen order.
    pub by_panel: Vec<(String, Cell)>,
    /// Over every run.
    pub overall: Cell,
}

/// The metrics of a benchmark run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// One entry per method, in the configured order.
    pub methods: Vec<MethodSummary>,
}

impl Summary {
    /// The summary of one method.
    pub fn get(&self, m: Method) -> Option<&MethodSummary> {
        self.methods.iter().find(|s| s.method == m)
    }
}

/// Summarize runs per method, level and panel.
pub fn summarize(runs: &[RunRecord], methods: &[Method]) -> Summary {
    let mut out = Vec::new();
    for &m in methods {
        let mine: Vec<&RunRecord> = runs.iter().filter(|r| r.method == m).collect();
        let by_level = [1u8, 2, 3].map(|l| {
            let at: Vec<&RunRecord> = mine.iter().copied().filter(|r| r.level == l).collect();
            (!at.is_empty()).then(|| cell(m, &at))
        });
        let mut panels: Vec<String> = Vec::new();
        for r in &mine {
            if !panels.contains(&r.panel) {
                panels.push(r.panel.clone());
            }
        }
        let by_panel = panels
            .into_iter()
            .map(|p| {
                let at: Vec<&RunRecord> = mine.iter().copied().filter(|r| r.panel == p).collect();
                let c = cell(m, &at);
                (p, c)
            })
            .collect();
        out.push(MethodSummary {
            method: m,
            label: m.label(),
            by_level,
            by_panel,
            overall: cell(m, &mine),
        });
    }
    Summary { methods: out }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_known_values() {
        // 93 of 100: the Wilson 95% interval is [0.8626, 0.9657].
        let r = Rate::new(93, 100);
        assert!(
            (r.lo - 0.8626).abs() < 5e-4 && (r.hi - 0.9657).abs() < 5e-4,
            "{r:?}"
        );
        let z = Rate::new(0, 50);
        assert!(z.lo.abs() < 1e-12);
        assert!(z.hi > 0.05 && z.hi < 0.08, "{z:?}");
        assert_eq!(Rate::new(0, 0).value, 0.0);
        assert_eq!(Mean::of([1.0, 2.0, 6.0]).value, Some(3.0));
        assert_eq!(Mean::of([]).value, None);
    }
}
