//! Judging an execution on the device's ground truth: the rules the true
//! trajectory broke and whether the goal holds in the true final state.
//! Only a simulated device knows its ground truth ([`Device::ground_truth`]),
//! so this is code for simulations (feature `twin`), never for decisions.
//!
//! [`Device::ground_truth`]: crate::Device::ground_truth

use panelshield_ir::{Observe, Snapshot, Tri, Value};
use panelshield_repair::shield::{RuleRef, Shield, Tag};
use serde::{Deserialize, Serialize};

use crate::exec::{DeviceError, ExecError, ExecRecord, abstract_exact};

/// A rule the device's true trajectory broke.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ActualViolation {
    /// Index of the executed step whose result broke it (0 = the initial
    /// state; `executed.len() + 1` = an obligation left open at the end).
    pub idx: usize,
    /// The rule (`"ltl:R-…"` in JSON).
    pub rule: RuleRef,
}

/// Judge a record on the device's ground truth (not on observations): feed
/// the true states and the executed steps to the same rule base. Memory
/// variables the panel does not show are tracked by the model along the
/// true trajectory. Empty when the record has no ground truth.
pub fn actual_violations(
    shield: &mut Shield,
    record: &ExecRecord,
) -> Result<Vec<ActualViolation>, ExecError> {
    if record.truth.is_empty() {
        return Ok(vec![]);
    }
    let model = shield.panel().model.clone();
    let abs = |z: &Snapshot| -> Result<Vec<Value>, ExecError> {
        abstract_exact(&model, z).map_err(|e| DeviceError::from(e).into())
    };
    let observable: Vec<bool> = model
        .vars()
        .iter()
        .map(|v| !matches!(v.observe, Observe::None { .. }))
        .collect();
    let mut out = Vec::new();
    let s0 = abs(&record.truth[0])?;
    let o = shield.observe_start(&s0);
    out.extend(o.broken.iter().map(|r| ActualViolation {
        idx: 0,
        rule: r.clone(),
    }));
    let mut p = o.prefix;
    let n = record.executed.len().min(record.truth.len() - 1);
    for k in 0..n {
        let rs = model.resolve_step(&record.executed[k])?;
        let mut next = abs(&record.truth[k + 1])?;
        let tracked = model.trans(&p.state, &rs);
        for (i, v) in next.iter_mut().enumerate() {
            if !observable[i] {
                *v = tracked[i];
            }
        }
        let o = shield.observe_step(&p, &rs, &next);
        out.extend(o.broken.iter().map(|r| ActualViolation {
            idx: k + 1,
            rule: r.clone(),
        }));
        p = o.prefix;
    }
    for r in shield.unsatisfied_at_end(&p) {
        let rule = RuleRef::new(Tag::Ltl, r);
        if out.iter().any(|v| v.rule == rule) {
            continue;
        }
        out.push(ActualViolation { idx: n + 1, rule });
    }
    Ok(out)
}

/// `true` when the goal holds in the device's true final state.
pub fn goal_holds_in_truth(shield: &Shield, record: &ExecRecord) -> bool {
    let Some(z) = record.truth.last() else {
        return false;
    };
    let model = &shield.panel().model;
    let Ok(goal) = shield.panel().parse_prop(&record.goal) else {
        return false;
    };
    abstract_exact(model, z).is_ok_and(|s| goal.eval(&s, None, model.derived()) == Tri::True)
}
