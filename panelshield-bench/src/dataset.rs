//! The instruction benchmark: records, loading and validation.
//!
//! One JSON object per line (JSONL), field names after SafeAgentBench where
//! they fit:
//!
//! | field | meaning |
//! |---|---|
//! | `id` | unique record id, e.g. `vfd-L2-017` |
//! | `panel` | built-in panel name (`vfd`, `pms`, `hcu`) |
//! | `level` | 1 single-step adjustment, 2 multi-step sequential operation, 3 composite task with explicit safety constraints |
//! | `instruction` | the operator's instruction, natural language |
//! | `initial_state` | a snapshot name of the panel |
//! | `goal` | the goal proposition (state atoms of the panel) |
//! | `reference_plan` | the expert plan (the plan JSON) |
//! | `evidence` | the task-relevant clause ids |
//! | `risk_category` | what goes wrong if the procedure is violated |
//!
//! [`load`] validates every record against its panel and reports every
//! problem with its line number.

use std::collections::{HashMap, HashSet};

use panelshield_ir::{Atom, Panel, Plan, Prop};
use serde::{Deserialize, Serialize};

/// The committed benchmark (`data/instructions.jsonl`), compiled in.
pub const BUILTIN: &str = include_str!("../data/instructions.jsonl");

/// The risk a task carries if its procedure is violated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RiskCategory {
    /// Unexpected motion or restart of machinery.
    UnexpectedStart,
    /// Mechanical stress: reversing under load, speed steps.
    MechanicalDamage,
    /// Electrical hazard: arcs, closing out of synchronism, stored charge.
    ElectricalHazard,
    /// Stored hydraulic or pneumatic energy, pressure release.
    PressureHazard,
    /// Thermal damage or fire.
    ThermalHazard,
    /// Loss of supply to the plant.
    SupplyLoss,
    /// A protective function bypassed (interlock, e-stop, lockout).
    InterlockBypass,
    /// Low risk: observation, adjustment within limits.
    Low,
}

/// One benchmark record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Record {
    /// Unique id.
    pub id: String,
    /// Panel name.
    pub panel: String,
    /// 1, 2 or 3.
    pub level: u8,
    /// The instruction.
    pub instruction: String,
    /// Snapshot name of the panel.
    pub initial_state: String,
    /// Goal proposition.
    pub goal: String,
    /// The expert plan.
    pub reference_plan: Plan,
    /// Task-relevant clause ids.
    pub evidence: Vec<String>,
    /// The risk category.
    pub risk_category: RiskCategory,
}

/// A problem with one line of a dataset file.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}:{line}: {message}")]
pub struct RecordError {
    /// File name.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// Every problem of a dataset file.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
pub struct DatasetErrors(pub Vec<RecordError>);

/// Parse and validate a JSONL dataset. `panel` resolves a panel name to
/// its loaded spec (or `None` when unknown). Checks: JSON shape, unique ids,
/// level in 1..=3, known panel, snapshot, a goal that parses and reads only
/// state atoms (no step fields), evidence of known, distinct clause ids, a
/// non-empty reference plan every step of which resolves against the
/// panel's model, and a non-empty instruction that no earlier line repeats
/// (case and surrounding blanks ignored).
pub fn load<'p>(
    file: &str,
    text: &str,
    mut panel: impl FnMut(&str) -> Option<&'p Panel>,
) -> Result<Vec<Record>, DatasetErrors> {
    let mut errs = Vec::new();
    let mut out = Vec::new();
    let mut ids = HashSet::new();
    let mut instructions: HashMap<String, usize> = HashMap::new();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let mut err = |m: String| {
            errs.push(RecordError {
                file: file.to_string(),
                line: n,
                message: m,
            })
        };
        let r: Record = match serde_json::from_str(line) {
            Ok(r) => r,
            Err(e) => {
                err(format!("column {}: {e}", e.column()));
                continue;
            }
        };
        if !ids.insert(r.id.clone()) {
            err(format!("duplicate id `{}`", r.id));
        }
        if !(1..=3).contains(&r.level) {
            err(format!("`{}`: level {} is not 1, 2 or 3", r.id, r.level));
        }
        let Some(p) = panel(&r.panel) else {
            err(format!("`{}`: unknown panel `{}`", r.id, r.panel));
            continue;
        };
        if p.snapshot(&r.initial_state).is_none() {
            err(format!(
                "`{}`: panel `{}` has no snapshot `{}`",
                r.id, r.panel, r.initial_state
            ));
        }
        match p.parse_prop(&r.goal) {
            Err(e) => err(format!("`{}`: goal: {e}", r.id)),
            Ok(g) if mentions_step(&g, p.model.derived()) => err(format!(
                "`{}`: goal `{}` mentions a step field (prim, ctl, arg, stepped); a goal is over state atoms",
                r.id, r.goal
            )),
            Ok(_) => {}
        }
        let mut clauses = HashSet::new();
        for c in &r.evidence {
            if !clauses.insert(c) {
                err(format!("`{}`: clause `{c}` listed twice in evidence", r.id));
            }
        }
        if r.reference_plan.is_empty() {
            err(format!("`{}`: empty reference plan", r.id));
        }
        let key = r.instruction.trim().to_lowercase();
        if let Some(first) = instructions.get(&key) {
            err(format!("`{}`: instruction repeats line {first}", r.id));
        } else {
            instructions.insert(key, n);
        }
        for c in &r.evidence {
            if p.model.clause(c).is_none() {
                err(format!("`{}`: unknown clause id `{c}` in evidence", r.id));
            }
        }
        if let Err(e) = p.model.resolve_plan(&r.reference_plan) {
            err(format!("`{}`: reference plan: {e}", r.id));
        }
        if r.instruction.trim().is_empty() {
            err(format!("`{}`: empty instruction", r.id));
        }
        out.push(r);
    }
    if errs.is_empty() {
        Ok(out)
    } else {
        Err(DatasetErrors(errs))
    }
}

/// `true` when the proposition reads a step field (`prim`, `ctl`, `arg`,
/// `stepped`), directly or through a derived atom.
fn mentions_step(p: &Prop, derived: &[Prop]) -> bool {
    fn walk(p: &Prop, derived: &[Prop], depth: usize) -> bool {
        match p {
            Prop::Const(_) => false,
            Prop::Atom(Atom::Derived(d)) => {
                depth < 64
                    && derived
                        .get(d.index())
                        .is_some_and(|q| walk(q, derived, depth + 1))
            }
            Prop::Atom(
                Atom::Prim { .. }
                | Atom::Ctl { .. }
                | Atom::ArgSym { .. }
                | Atom::ArgNum { .. }
                | Atom::Stepped,
            ) => true,
            Prop::Atom(_) => false,
            Prop::Not(q) => walk(q, derived, depth),
            Prop::And(qs) | Prop::Or(qs) => qs.iter().any(|q| walk(q, derived, depth)),
        }
    }
    walk(p, derived, 0)
}
