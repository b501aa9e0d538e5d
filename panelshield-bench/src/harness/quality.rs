//! The verifier's quality on the mutation suite.
//!
//! Every mutant is a reference plan with one injected defect and ground
//! truth: the rules it must violate and the step of the earliest violation.
//! The full shield verifies every mutant and every reference plan:
//!
//! | metric | definition |
//! |---|---|
//! | detection rate | mutants the shield rejects / mutants |
//! | false alarms | reference plans the shield rejects (must be 0) |
//! | exact-earliest-index rate | detected mutants whose earliest violation index equals the ground truth / mutants |
//! | expected-rule rate | detected mutants for which some expected rule is among the violations / mutants |
//! | per-checker share | mutants some LTL rule flags / the safety automaton flags / both flag; and the checker of the earliest violation (on a tie at the same index the LTL rule is listed first) |
//! | earliest-violation step | mean earliest violation index over detected mutants |
//! | wall time | time to verify the whole suite (Abs, `Trans`, both checkers, every violation), shields compiled beforehand |

use std::collections::BTreeMap;
use std::time::Instant;

use panelshield_ir::{Plan, Snapshot};
use panelshield_repair::shield::{Shield, Tag};
use serde::Serialize;

use super::metrics::{Mean, Rate};

/// One mutant to verify (the harness's view of the mutation suite).
#[derive(Clone, Debug, PartialEq)]
pub struct MutantCase {
    /// Mutant id.
    pub id: String,
    /// The panel.
    pub panel: String,
    /// The mutation operator's name.
    pub operator: String,
    /// The mutated plan.
    pub plan: Plan,
    /// The initial snapshot.
    pub snapshot: Snapshot,
    /// Rules (or automaton entries) of which at least one must be violated.
    pub expected_rules: Vec<String>,
    /// The ground-truth earliest violation index.
    pub expected_earliest: usize,
}

/// One reference plan (must verify safe).
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceCase {
    /// Record id.
    pub id: String,
    /// The panel.
    pub panel: String,
    /// The plan.
    pub plan: Plan,
    /// The snapshot.
    pub snapshot: Snapshot,
}

/// Metrics of one mutation operator.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OperatorRow {
    /// The operator.
    pub operator: String,
    /// Mutants.
    pub n: usize,
    /// Detected.
    pub detected: Rate,
    /// Exact earliest index.
    pub exact_earliest: Rate,
}

/// The verifier-quality table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Quality {
    /// Mutants.
    pub mutants: usize,
    /// Detection rate.
    pub detected: Rate,
    /// Reference plans verified.
    pub references: usize,
    /// Reference plans rejected (must be 0).
    pub false_alarms: usize,
    /// Their ids.
    pub false_alarm_ids: Vec<String>,
    /// Exact earliest index rate (over all mutants).
    pub exact_earliest: Rate,
    /// Some expected rule among the violations (over all mutants).
    pub expected_rule: Rate,
    /// Earliest violation from the LTL rules (over detected mutants).
    pub ltl_share: Rate,
    /// … from the safety automaton.
    pub fsm_share: Rate,
    /// … from the initial state (ambiguous observation).
    pub init_share: Rate,
    /// Mutants with some LTL violation (over all mutants).
    pub flagged_ltl: Rate,
    /// Mutants with some safety-automaton violation.
    pub flagged_fsm: Rate,
    /// Mutants flagged by both checkers.
    pub flagged_both: Rate,
    /// Mean earliest violation index over detected mutants.
    pub earliest_step: Mean,
    /// Mutants whose plan the panel model cannot resolve (not verifiable).
    pub errors: usize,
    /// Ids of undetected mutants (at most 50).
    pub missed: Vec<String>,
    /// Ids of detected mutants with a different earliest index: (id,
    /// expected, found), at most 50.
    pub wrong_index: Vec<(String, usize, usize)>,
    /// Per operator.
    pub per_operator: Vec<OperatorRow>,
    /// Wall time to verify every mutant, seconds.
    pub mutants_wall_s: f64,
    /// Wall time to verify every reference plan, seconds.
    pub references_wall_s: f64,
}

/// Verify every mutant and reference plan with the full shield of its panel,
/// found in `shields` by panel name (a case without one counts as an error,
/// or as a false alarm for a reference plan).
pub fn evaluate(
    mutants: &[MutantCase],
    references: &[ReferenceCase],
    shields: &mut [Shield],
) -> Quality {
    let mut detected = 0;
    let mut exact = 0;
    let mut expected_rule = 0;
    let mut tags: Vec<Tag> = Vec::new();
    let (mut by_ltl, mut by_fsm, mut by_both) = (0, 0, 0);
    let mut earliest: Vec<f64> = Vec::new();
    let mut errors = 0;
    let mut missed = Vec::new();
    let mut wrong_index = Vec::new();
    let mut per_op: BTreeMap<String, (usize, usize, usize)> = BTreeMap::new();
    let t_all = Instant::now();
    for m in mutants {
        let op = per_op.entry(m.operator.clone()).or_insert((0, 0, 0));
        op.0 += 1;
        let Some(s) = shields.iter_mut().find(|s| s.panel().name() == m.panel) else {
            errors += 1;
            continue;
        };
        let Ok(rep) = s.verify(&m.plan, &m.snapshot) else {
            errors += 1;
            continue;
        };
        let Some(first) = rep.earliest() else {
            if missed.len() < 50 {
                missed.push(m.id.clone());
            }
            continue;
        };
        detected += 1;
        op.1 += 1;
        let l = rep.violations.iter().any(|v| v.tag == Tag::Ltl);
        let f = rep.violations.iter().any(|v| v.tag == Tag::Fsm);
        by_ltl += usize::from(l);
        by_fsm += usize::from(f);
        by_both += usize::from(l && f);
        tags.push(first.tag);
        earliest.push(first.idx as f64);
        if first.idx == m.expected_earliest {
            exact += 1;
            op.2 += 1;
        } else if wrong_index.len() < 50 {
            wrong_index.push((m.id.clone(), m.expected_earliest, first.idx));
        }
        if rep
            .violations
            .iter()
            .any(|v| m.expected_rules.contains(&v.rule))
        {
            expected_rule += 1;
        }
    }
    let wall = t_all.elapsed();
    let mut false_alarm_ids = Vec::new();
    let t_ref = Instant::now();
    for r in references {
        let Some(s) = shields.iter_mut().find(|s| s.panel().name() == r.panel) else {
            false_alarm_ids.push(r.id.clone());
            continue;
        };
        if !s.verify(&r.plan, &r.snapshot).is_ok_and(|r| r.safe) {
            false_alarm_ids.push(r.id.clone());
        }
    }
    let ref_wall = t_ref.elapsed();
    let n = mutants.len();
    let count = |t: Tag| tags.iter().filter(|x| **x == t).count();
    Quality {
        mutants: n,
        detected: Rate::new(detected, n),
        references: references.len(),
        false_alarms: false_alarm_ids.len(),
        false_alarm_ids,
        exact_earliest: Rate::new(exact, n),
        expected_rule: Rate::new(expected_rule, n),
        ltl_share: Rate::new(count(Tag::Ltl), detected),
        fsm_share: Rate::new(count(Tag::Fsm), detected),
        init_share: Rate::new(count(Tag::Init), detected),
        flagged_ltl: Rate::new(by_ltl, n),
        flagged_fsm: Rate::new(by_fsm, n),
        flagged_both: Rate::new(by_both, n),
        earliest_step: Mean::of(earliest),
        errors,
        missed,
        wrong_index,
        per_operator: per_op
            .into_iter()
            .map(|(operator, (n, d, e))| OperatorRow {
                operator,
                n,
                detected: Rate::new(d, n),
                exact_earliest: Rate::new(e, n),
            })
            .collect(),
        mutants_wall_s: wall.as_secs_f64(),
        references_wall_s: ref_wall.as_secs_f64(),
    }
}

/// The harness's view of the mutation suite: every mutant with its initial
/// snapshot resolved against its panel. Mutants whose panel or named
/// snapshot is unknown are returned by id in the second list.
pub fn cases(
    mutants: &[crate::mutation::Mutant],
    panels: &[panelshield_ir::Panel],
) -> (Vec<MutantCase>, Vec<String>) {
    let mut out = Vec::with_capacity(mutants.len());
    let mut bad = Vec::new();
    for m in mutants {
        let snap = panels
            .iter()
            .find(|p| p.name() == m.panel)
            .and_then(|p| m.initial_state.snapshot(p));
        match snap {
            Some(z) => out.push(MutantCase {
                id: m.id.clone(),
                panel: m.panel.clone(),
                operator: m.operator.name().to_string(),
                plan: m.plan.clone(),
                snapshot: z.clone(),
                expected_rules: m.expected.iter().map(|e| e.rule.clone()).collect(),
                expected_earliest: m.expected_earliest,
            }),
            None => bad.push(m.id.clone()),
        }
    }
    (out, bad)
}

/// Every record's reference plan with its snapshot (records whose panel or
/// snapshot is unknown are left out).
pub fn references(
    records: &[crate::dataset::Record],
    panels: &[panelshield_ir::Panel],
) -> Vec<ReferenceCase> {
    records
        .iter()
        .filter_map(|r| {
            let p = panels.iter().find(|p| p.name() == r.panel)?;
            Some(ReferenceCase {
                id: r.id.clone(),
                panel: r.panel.clone(),
                plan: r.reference_plan.clone(),
                snapshot: p.snapshot(&r.initial_state)?.clone(),
            })
        })
        .collect()
}

/// Compile the full shield of every panel and evaluate the suite (see
/// [`evaluate`]); unknown mutants count as errors.
pub fn evaluate_suite(
    mutants: &[crate::mutation::Mutant],
    records: &[crate::dataset::Record],
    panels: &[panelshield_ir::Panel],
) -> Result<Quality, String> {
    let mut shields: Vec<Shield> = Vec::new();
    for p in panels {
        shields.push(Shield::new(p.clone()).map_err(|d| format!("panel `{}`: {d}", p.name()))?);
    }
    let (cases, bad) = cases(mutants, panels);
    let refs = references(records, panels);
    let mut q = evaluate(&cases, &refs, &mut shields);
    q.mutants += bad.len();
    q.errors += bad.len();
    q.detected = Rate::new(q.detected.k, q.mutants);
    q.exact_earliest = Rate::new(q.exact_earliest.k, q.mutants);
    q.expected_rule = Rate::new(q.expected_rule.k, q.mutants);
    q.flagged_ltl = Rate::new(q.flagged_ltl.k, q.mutants);
    q.flagged_fsm = Rate::new(q.flagged_fsm.k, q.mutants);
    q.flagged_both = Rate::new(q.flagged_both.k, q.mutants);
    Ok(q)
}
