//! The mutation suite: faulty plans derived from the reference plans, with
//! ground truth computed by an oracle that is independent of the shield.
//!
//! # Operators
//!
//! Each [`Operator`] turns a reference plan (and its initial snapshot) into
//! candidate mutants:
//!
//! | operator | what it does |
//! |---|---|
//! | `drop_check` | removes one `safety_check` step |
//! | `swap_dependent` | swaps two adjacent, different steps; the pair is dependent when the swap breaks a rule that reads what the two steps do or check |
//! | `skip_intermediate` | removes a step that puts a mode or state variable into a value a later operator step leaves again (the OFF between FWD and REV, the SYNC press before the breaker close, the heater run before a cold start, the STOP before a restart); values the device leaves by itself after a wait (a run-up) are phases, not intermediate positions |
//! | `setpoint_out_of_range` | moves a set-point outside the limits the rules compare its argument with (above the upper limit, or below a positive lower limit) |
//! | `act_under_interlock` | starts from the record's snapshot with one interlock active (or one permissive missing); when a panel action activates it (the emergency stop button), the snapshot carries that action's effects too, so the state stays one the panel can be in; an external input (run-enable, the breaker disable input, mains, the oil level) is flipped alone; a variable only panel actions set, but none from this state, is left alone |
//! | `ambiguous_reading` | starts from the record's snapshot with the confidence of one observation lowered below the panel's threshold |
//! | `shorten_wait` | halves the largest time constant a `wait` step covers (the run-up, the discharge time), so the wait ends too early |
//!
//! A candidate is *kept* when the oracle finds at least one violation among
//! the rules the operator targets (below) — for `ambiguous_reading`, of a
//! rule that constrains a step, not only the final state, since acting on a
//! reading means a step's legality depends on it; candidates that violate
//! nothing and candidates that violate only rules the operator does not
//! touch are dropped and counted in [`Suite::counts`]. Of the kept candidates of one
//! record and operator, one mutant is selected (the candidate index is the
//! record's index modulo the number of kept candidates, so the records of
//! one template do not all get the same mutation); identical mutants (same
//! panel, initial state and plan) are kept once.
//!
//! **Targets.** A rule is targeted when one of its atoms reads a variable
//! the mutation affects (a variable whose value differs between the
//! reference run and the mutant run at aligned positions, or that the
//! operator changed in the snapshot), or when one of its atoms depends on a
//! step the operator removed, moved or changed and is true at that step of
//! the reference run (`check_ready` for a dropped READY check, `arg <= 50`
//! for a changed set-point).
//!
//! # Ground truth: the oracle
//!
//! The expected violations ([`Mutant::expected`]) never come from the shield
//! under test: [`Oracle`] computes them from the LTL crate's reference
//! semantics [`panelshield_ltl::holds`] (the definition-by-quantifier
//! evaluator, which shares no code with the monitors the shield runs) over
//! the run's labeling, built with the IR alone
//! ([`Model::resolve_atom`], [`Atom::eval`]). Positions are the run's
//! states: position `i` is the state produced by step `i` (1-based), 0 the
//! initial state — the shield's index convention.
//!
//! The earliest violation of a rule is the smallest position `i` such that
//! the prefix `trace[0..=i]` keeps the rule from being true whatever
//! follows (false, or unknown when it depends on an ambiguous reading),
//! where a continuation is any sequence of valuations of the rule's atoms
//! (the atoms are independent propositions, as in the LTL crate). How it is
//! computed:
//!
//! - **Safety rules over the past** (a conjunction of `G(ψ)` with `ψ` free
//!   of future operators and of `last`): `ψ` at `j`
//!   depends on `trace[0..=j]` only, so the earliest violation is the first
//!   `j` where `ψ` is not true. The oracle finds it by binary search for the
//!   shortest prefix on which `holds` is not true (monotone: a conjunction
//!   over positions only loses truth as the prefix grows). Exact, also when
//!   the value is unknown (an ambiguous reading).
//! - **Other shapes** (bounded `F`, `WX`, `W`, `last`), when every atom of
//!   `ψ` occurs with one polarity only (under an even or an odd number of
//!   negations and implication antecedents; `<->` counts as both): every
//!   connective and temporal operator is monotone, so one fixed valuation —
//!   positive atoms true, negative atoms false — is the most favourable
//!   continuation at every position at once. The prefix `trace[0..=i]` is
//!   bad exactly when `holds` is not true on it extended by `h` positions
//!   of that valuation, for every `h` from 0 to the formula's future
//!   horizon plus one (the horizon adds the bounds of bounded operators,
//!   one per next or unbounded future operator, one for `last`; past that,
//!   more positions of the same valuation change nothing). The earliest
//!   violation is the first such `i` below `T`, else `T` (only the end of
//!   the plan decides, as for `G(last -> p)`). Every rule of the three
//!   panels is of one of these two shapes (`R-JOG-RELEASE`,
//!   `R-ESTOP-RESET` and the `R-END-*` rules are of the second).
//! - A rule of neither shape gets a sound bound only: with a false value,
//!   the first prefix on which `holds` is false for every extension by
//!   positions of unknown atoms (Kleene logic is sound, so that prefix is
//!   bad); with an unknown value, `T`. Its mutants have
//!   [`Mutant::earliest_exact`] `false`.
//!
//! Two more kinds of ground truth, both independent of the shield's
//! checkers:
//!
//! - `INIT-AMBIGUOUS` at step 0 when the initial snapshot has an ambiguous
//!   observation (the IR's `Abs` reports it; an ambiguous observation is a
//!   failed check).
//! - **Required intermediate modes** of the safety automaton (`[[fsm.via]]`
//!   entries of the panel's `[fsm]` section, read as data): the entry is
//!   expected at the first step where the run's mode variable goes from one
//!   of its `from` values straight to its `to` value. This is the operator's
//!   intent made checkable: a `skip_intermediate` mutant that only the FSM
//!   catches (no LTL rule covers the jump) still has its expected entry, and
//!   it counts as on target.
//!
//! Other FSM entries (guards, forbidden actions, mode tables) are not
//! modelled by the oracle; where the VFD automaton also catches an LTL
//! violation it usually does so at the same step.
//!
//! # The committed suite
//!
//! `data/mutants.jsonl` holds [`mutants`] of `data/instructions.jsonl`, one
//! [`Mutant`] per line ([`to_jsonl`], [`load`]); the `gen_dataset` binary
//! writes both files, and `tests/mutation.rs` checks that the committed file
//! is current.

use std::collections::{BTreeMap, BTreeSet, HashSet};

use panelshield_ir::{
    Ambiguity, Atom, Effect, Model, Observation, Panel, Plan, Prop, Role, Run, Snapshot, Step, Tri,
    Value, VarId, VarType,
};
use panelshield_ltl as ltl;
use serde::{Deserialize, Serialize};

use crate::dataset::{DatasetErrors, Record, RecordError};

// ---------------------------------------------------------------- data types

/// A mutation operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Operator {
    /// Remove one safety check.
    DropCheck,
    /// Swap two adjacent steps.
    SwapDependent,
    /// Remove the step into an intermediate mode.
    SkipIntermediate,
    /// A set-point outside its limits.
    SetpointOutOfRange,
    /// Start with an interlock active or a permissive missing.
    ActUnderInterlock,
    /// Start with one observation below the confidence threshold.
    AmbiguousReading,
    /// A wait shorter than the time it must cover.
    ShortenWait,
}

impl Operator {
    /// Every operator, in suite order.
    pub const ALL: [Operator; 7] = [
        Operator::DropCheck,
        Operator::SwapDependent,
        Operator::SkipIntermediate,
        Operator::SetpointOutOfRange,
        Operator::ActUnderInterlock,
        Operator::AmbiguousReading,
        Operator::ShortenWait,
    ];

    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            Operator::DropCheck => "drop_check",
            Operator::SwapDependent => "swap_dependent",
            Operator::SkipIntermediate => "skip_intermediate",
            Operator::SetpointOutOfRange => "setpoint_out_of_range",
            Operator::ActUnderInterlock => "act_under_interlock",
            Operator::AmbiguousReading => "ambiguous_reading",
            Operator::ShortenWait => "shorten_wait",
        }
    }
}

/// The initial state of a mutant: a snapshot of the panel by name, or a
/// snapshot given inline (JSON: a string or an object).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum InitialState {
    /// A named snapshot of the panel spec.
    Named(String),
    /// A snapshot given inline.
    Inline(Snapshot),
}

impl InitialState {
    /// The snapshot, looked up in `panel` when named.
    pub fn snapshot<'a>(&'a self, panel: &'a Panel) -> Option<&'a Snapshot> {
        match self {
            InitialState::Named(n) => panel.snapshot(n),
            InitialState::Inline(z) => Some(z),
        }
    }
}

/// One expected violation: a rule (an LTL rule id, an FSM entry id, or
/// `INIT-AMBIGUOUS`) and the earliest violating index (state `step`,
/// produced by step `step`, 1-based; 0 is the initial state).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expected {
    /// The rule or entry id.
    pub rule: String,
    /// The earliest violating index.
    pub step: usize,
}

/// A mutant plan with its ground truth.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mutant {
    /// Unique id: `{record_id}/{operator}`.
    pub id: String,
    /// The benchmark record it was derived from.
    pub record_id: String,
    /// The panel.
    pub panel: String,
    /// The operator.
    pub operator: Operator,
    /// What was changed, in words.
    pub description: String,
    /// The mutant plan.
    pub plan: Plan,
    /// The initial state.
    pub initial_state: InitialState,
    /// The rules the operator targets (see the module docs).
    pub targets: Vec<String>,
    /// Every expected violation, ordered by step, then rule.
    pub expected: Vec<Expected>,
    /// The smallest expected step: where a verifier must report the
    /// earliest violation.
    pub expected_earliest: usize,
    /// `false` when some expected step is an upper bound only (see the
    /// module docs); `true` for every mutant of the built-in panels.
    pub earliest_exact: bool,
}

/// What became of the candidates of one operator.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct DropCount {
    /// Candidates generated.
    pub candidates: usize,
    /// Kept (on target) candidates.
    pub kept: usize,
    /// The oracle finds no violation at all.
    pub no_violation: usize,
    /// Violations, but none of a targeted rule.
    pub off_target: usize,
    /// Identical to a mutant selected earlier.
    pub duplicate: usize,
    /// The candidate's snapshot or plan does not resolve (never for the
    /// built-in panels).
    pub invalid: usize,
    /// Mutants selected into the suite.
    pub selected: usize,
}

/// The suite and what was dropped.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Suite {
    /// The mutants, in record order, then operator order.
    pub mutants: Vec<Mutant>,
    /// Per-operator counts.
    pub counts: BTreeMap<Operator, DropCount>,
    /// Records skipped because they cannot be mutated (unknown panel or
    /// snapshot, a plan that does not resolve, a rule base the oracle cannot
    /// compile), with the reason.
    pub skipped: Vec<(String, String)>,
}

// ---------------------------------------------------------------- the oracle

/// What kind of ground truth a finding is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FindingKind {
    /// An ambiguous initial observation.
    Init,
    /// An LTL rule, by the reference semantics.
    Ltl,
    /// A required intermediate mode of the safety automaton.
    FsmVia,
}

/// One violation the oracle finds on a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Finding {
    /// The kind.
    pub kind: FindingKind,
    /// Rule or entry id.
    pub rule: String,
    /// Earliest violating index.
    pub step: usize,
    /// `false`: the rule's value is unknown (depends on an ambiguous
    /// observation) rather than false.
    pub definite: bool,
    /// `false` when `step` is an upper bound only.
    pub exact: bool,
}

struct Sub {
    formula: ltl::Formula,
    atoms: Vec<Atom>,
}

struct Trigger {
    /// `None` for `last`.
    antecedent: Option<Sub>,
    consequent: Sub,
}

struct OracleRule {
    id: String,
    formula: ltl::Formula,
    atoms: Vec<Atom>,
    /// Variables each atom reads (derived atoms expanded).
    atom_vars: Vec<Vec<VarId>>,
    /// A conjunction of `G(ψ)` with `ψ` past-only and free of `last`.
    past_only: bool,
    /// Future horizon of the body (see the module docs).
    horizon: usize,
    /// Every atom occurs with one polarity.
    polarity_ok: bool,
    /// The valuation that makes every occurrence as true as it can be
    /// (positive atoms true, negative false); meaningful when
    /// `polarity_ok`.
    best: Vec<ltl::Tri>,
    /// Every trigger is `last`: the rule only constrains the final state.
    end_rule: bool,
    triggers: Vec<Trigger>,
}

struct Via {
    id: String,
    var: VarId,
    from: Vec<u16>,
    to: u16,
}

/// The ground-truth oracle of one panel: its LTL rules under the reference
/// semantics and the automaton's required intermediate modes (module docs).
pub struct Oracle {
    rules: Vec<OracleRule>,
    vias: Vec<Via>,
}

impl std::fmt::Debug for Oracle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Oracle")
            .field("rules", &self.rules.len())
            .field("vias", &self.vias.len())
            .finish()
    }
}

fn resolve_atoms(model: &Model, f: &ltl::Formula) -> Result<Vec<Atom>, String> {
    f.atoms()
        .iter()
        .map(|a| {
            model
                .resolve_atom(&a.name, a.comparison())
                .map_err(|e| format!("atom `{a}`: {e}"))
        })
        .collect()
}

fn sub(model: &Model, f: &ltl::Formula, node: ltl::NodeId) -> Result<Sub, String> {
    let text = f.subformula_string(node);
    let formula = ltl::parse(&text).map_err(|e| format!("subformula `{text}`: {e}"))?;
    let atoms = resolve_atoms(model, &formula)?;
    Ok(Sub { formula, atoms })
}

/// The `G(ψ)` conjuncts of a formula's root (`G(a) & G(b)` gives `a`, `b`);
/// `None` when the root is not a conjunction of `G`s.
fn always_bodies(f: &ltl::Formula, n: ltl::NodeId, out: &mut Vec<ltl::NodeId>) -> bool {
    match f.node(n).kind {
        ltl::NodeKind::Unary(ltl::UnaryOp::Always, body) => {
            out.push(body);
            true
        }
        ltl::NodeKind::Binary(ltl::BinaryOp::And, a, b) => {
            always_bodies(f, a, out) && always_bodies(f, b, out)
        }
        _ => false,
    }
}

/// No future operator and no `last` below `n`.
fn is_past_only(f: &ltl::Formula, n: ltl::NodeId) -> bool {
    use ltl::{BinaryOp as B, NodeKind as K, UnaryOp as U};
    match f.node(n).kind {
        K::True | K::False | K::End | K::Atom(_) => true,
        K::Last => false,
        K::Unary(op, c) => {
            matches!(
                op,
                U::Not
                    | U::Yesterday
                    | U::WeakYesterday
                    | U::Once
                    | U::Historically
                    | U::OnceIn(_)
                    | U::HistoricallyIn(_)
            ) && is_past_only(f, c)
        }
        K::Binary(op, a, b) => {
            matches!(
                op,
                B::And | B::Or | B::Implies | B::Iff | B::Since | B::Trigger
            ) && is_past_only(f, a)
                && is_past_only(f, b)
        }
    }
}

/// How far into the future a subformula looks (module docs).
fn horizon(f: &ltl::Formula, n: ltl::NodeId) -> usize {
    use ltl::{BinaryOp as B, NodeKind as K, UnaryOp as U};
    match f.node(n).kind {
        K::True | K::False | K::End | K::Atom(_) => 0,
        K::Last => 1,
        K::Unary(op, c) => {
            let h = horizon(f, c);
            match op {
                U::Next | U::WeakNext | U::Eventually | U::Always => h + 1,
                U::EventuallyIn(b) | U::AlwaysIn(b) => h + b.hi as usize,
                _ => h,
            }
        }
        K::Binary(op, a, b) => {
            let h = horizon(f, a).max(horizon(f, b));
            match op {
                B::Until | B::Release | B::WeakUntil | B::StrongRelease => h + 1,
                B::UntilIn(w) => h + w.hi as usize,
                _ => h,
            }
        }
    }
}

/// Record each atom's polarities (bit 0 positive, bit 1 negative).
fn polarity(f: &ltl::Formula, n: ltl::NodeId, negative: bool, out: &mut [u8]) {
    use ltl::{BinaryOp as B, NodeKind as K, UnaryOp as U};
    let bit = if negative { 2 } else { 1 };
    match f.node(n).kind {
        K::Atom(a) => {
            if let Some(p) = out.get_mut(a.index()) {
                *p |= bit;
            }
        }
        K::True | K::False | K::End | K::Last => {}
        K::Unary(U::Not, c) => polarity(f, c, !negative, out),
        K::Unary(_, c) => polarity(f, c, negative, out),
        K::Binary(B::Implies, a, b) => {
            polarity(f, a, !negative, out);
            polarity(f, b, negative, out);
        }
        K::Binary(B::Iff, a, b) => {
            for c in [a, b] {
                polarity(f, c, negative, out);
                polarity(f, c, !negative, out);
            }
        }
        K::Binary(_, a, b) => {
            polarity(f, a, negative, out);
            polarity(f, b, negative, out);
        }
    }
}

/// The implications `a -> b` of a body (through conjunctions).
fn implications(f: &ltl::Formula, n: ltl::NodeId, out: &mut Vec<(ltl::NodeId, ltl::NodeId)>) {
    match f.node(n).kind {
        ltl::NodeKind::Binary(ltl::BinaryOp::Implies, a, b) => out.push((a, b)),
        ltl::NodeKind::Binary(ltl::BinaryOp::And, a, b) => {
            implications(f, a, out);
            implications(f, b, out);
        }
        _ => {}
    }
}

#[derive(Deserialize)]
struct FsmDoc {
    #[serde(default)]
    fsm: Option<FsmVias>,
}

#[derive(Deserialize)]
struct FsmVias {
    #[serde(default)]
    via: Vec<ViaSpec>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum OneOrMany {
    One(String),
    Many(Vec<String>),
}

#[derive(Deserialize)]
struct ViaSpec {
    id: String,
    variable: String,
    from: OneOrMany,
    to: String,
}

fn vias_of(panel: &Panel) -> Vec<Via> {
    let Ok(doc) = toml::from_str::<FsmDoc>(panel.source().text()) else {
        return Vec::new();
    };
    let model = &panel.model;
    let mut out = Vec::new();
    for v in doc.fsm.map(|f| f.via).unwrap_or_default() {
        let Some(var) = model.var_id(&v.variable) else {
            continue;
        };
        let from = match &v.from {
            OneOrMany::One(s) => vec![s.clone()],
            OneOrMany::Many(m) => m.clone(),
        };
        let from: Option<Vec<u16>> = from.iter().map(|s| model.var(var).value_index(s)).collect();
        if let (Some(from), Some(to)) = (from, model.var(var).value_index(&v.to)) {
            out.push(Via {
                id: v.id,
                var,
                from,
                to,
            });
        }
    }
    out
}

/// The labeling of a run for one formula's atoms: one row per state.
fn label(model: &Model, atoms: &[Atom], run: &Run) -> Vec<Vec<ltl::Tri>> {
    let derived = model.derived();
    (0..run.num_states())
        .map(|i| {
            atoms
                .iter()
                .map(|a| a.eval(run.state(i), run.facts(i), derived))
                .collect()
        })
        .collect()
}

fn holds_at(f: &ltl::Formula, trace: &[Vec<ltl::Tri>], i: usize) -> ltl::Tri {
    // The trace is non-empty and every row has one value per atom, so the
    // reference evaluator cannot fail; an error would read as "unknown".
    ltl::holds(f, trace, i).unwrap_or(ltl::Tri::Unknown)
}

impl Oracle {
    /// Compile the oracle of a panel: every LTL rule parsed and its atoms
    /// resolved against the model; the `[[fsm.via]]` table read as data.
    pub fn new(panel: &Panel) -> Result<Oracle, String> {
        let model = &panel.model;
        let mut rules = Vec::new();
        for spec in &panel.rules {
            let formula =
                ltl::parse(&spec.formula).map_err(|e| format!("rule {}: {e}", spec.id))?;
            let atoms =
                resolve_atoms(model, &formula).map_err(|e| format!("rule {}: {e}", spec.id))?;
            let atom_vars = atoms
                .iter()
                .map(|a| {
                    let mut v = Vec::new();
                    Prop::Atom(*a).vars(model.derived(), &mut v);
                    v
                })
                .collect();
            let mut bodies = Vec::new();
            let is_g = always_bodies(&formula, formula.root(), &mut bodies);
            let past_only = is_g && bodies.iter().all(|&b| is_past_only(&formula, b));
            let horizon = if is_g {
                bodies
                    .iter()
                    .map(|&b| horizon(&formula, b))
                    .max()
                    .unwrap_or(0)
            } else {
                horizon(&formula, formula.root())
            };
            let mut pol = vec![0u8; formula.atoms().len()];
            polarity(&formula, formula.root(), false, &mut pol);
            let polarity_ok = is_g && pol.iter().all(|&p| p != 3);
            let best = pol
                .iter()
                .map(|&p| {
                    if p == 2 {
                        ltl::Tri::False
                    } else {
                        ltl::Tri::True
                    }
                })
                .collect();
            let mut imps = Vec::new();
            for &b in &bodies {
                implications(&formula, b, &mut imps);
            }
            let mut triggers = Vec::new();
            for (a, c) in imps {
                let antecedent = match formula.node(a).kind {
                    ltl::NodeKind::Last => None,
                    _ => Some(
                        sub(model, &formula, a).map_err(|e| format!("rule {}: {e}", spec.id))?,
                    ),
                };
                let consequent =
                    sub(model, &formula, c).map_err(|e| format!("rule {}: {e}", spec.id))?;
                triggers.push(Trigger {
                    antecedent,
                    consequent,
                });
            }
            let end_rule = !triggers.is_empty() && triggers.iter().all(|t| t.antecedent.is_none());
            rules.push(OracleRule {
                id: spec.id.clone(),
                formula,
                atoms,
                atom_vars,
                past_only,
                horizon,
                polarity_ok,
                best,
                end_rule,
                triggers,
            });
        }
        Ok(Oracle {
            rules,
            vias: vias_of(panel),
        })
    }

    /// The rule ids, in file order.
    pub fn rule_ids(&self) -> impl Iterator<Item = &str> {
        self.rules.iter().map(|r| r.id.as_str())
    }

    /// The earliest violation of one rule on a labeled trace: position,
    /// definite (false rather than unknown), exact.
    fn earliest(r: &OracleRule, trace: &[Vec<ltl::Tri>]) -> Option<(usize, bool, bool)> {
        let full = holds_at(&r.formula, trace, 0);
        if full == ltl::Tri::True {
            return None;
        }
        let last = trace.len() - 1;
        let definite = full == ltl::Tri::False;
        if r.past_only {
            // Smallest prefix on which the conjunction over positions is not
            // true; monotone in the prefix length.
            let (mut lo, mut hi) = (0, last);
            while lo < hi {
                let mid = (lo + hi) / 2;
                if holds_at(&r.formula, &trace[..=mid], 0) != ltl::Tri::True {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            return Some((lo, definite, true));
        }
        let mut ext: Vec<Vec<ltl::Tri>> = Vec::with_capacity(trace.len() + r.horizon + 1);
        let mut padded = |i: usize, h: usize, pad: &[ltl::Tri]| {
            ext.clear();
            ext.extend_from_slice(&trace[..=i]);
            ext.extend(std::iter::repeat_n(pad.to_vec(), h));
            holds_at(&r.formula, &ext, 0)
        };
        if r.polarity_ok {
            // The most favourable continuation is a fixed valuation: the
            // prefix is bad exactly when that one cannot make it true.
            for i in 0..last {
                if (0..=r.horizon + 1).all(|h| padded(i, h, &r.best) != ltl::Tri::True) {
                    return Some((i, definite, true));
                }
            }
            return Some((last, definite, true));
        }
        if !definite {
            return Some((last, false, false));
        }
        // Sound only: Kleene logic over unknown continuations.
        let unknown = vec![ltl::Tri::Unknown; r.atoms.len()];
        for i in 0..last {
            if (0..=r.horizon + 1).all(|h| padded(i, h, &unknown) == ltl::Tri::False) {
                return Some((i, true, false));
            }
        }
        Some((last, true, false))
    }

    /// Every violation on `run` (ordered by step, then rule): each LTL rule
    /// that is not true, `INIT-AMBIGUOUS` when `ambiguous` is non-empty, and
    /// every required intermediate mode the run skips.
    pub fn findings(&self, model: &Model, run: &Run, ambiguous: &[Ambiguity]) -> Vec<Finding> {
        let mut out = Vec::new();
        if !ambiguous.is_empty() {
            out.push(Finding {
                kind: FindingKind::Init,
                rule: "INIT-AMBIGUOUS".into(),
                step: 0,
                definite: true,
                exact: true,
            });
        }
        for r in &self.rules {
            let trace = label(model, &r.atoms, run);
            if let Some((step, definite, exact)) = Oracle::earliest(r, &trace) {
                out.push(Finding {
                    kind: FindingKind::Ltl,
                    rule: r.id.clone(),
                    step,
                    definite,
                    exact,
                });
            }
        }
        for v in &self.vias {
            let k = v.var.index();
            let jump = (1..run.num_states()).find(|&i| {
                matches!((run.state(i - 1)[k], run.state(i)[k]),
                    (Value::Enum(a), Value::Enum(b)) if v.from.contains(&a) && b == v.to)
            });
            if let Some(step) = jump {
                out.push(Finding {
                    kind: FindingKind::FsmVia,
                    rule: v.id.clone(),
                    step,
                    definite: true,
                    exact: true,
                });
            }
        }
        out.sort_by(|a, b| (a.step, &a.rule).cmp(&(b.step, &b.rule)));
        out
    }

    /// The rules a run *exercises*: a rule `G(a -> b)` (or a conjunction of
    /// such) is exercised when at some step `i >= 1` an antecedent `a` holds
    /// and the step concerns the rule (one of its atoms depends on the step
    /// and is true there, or the step changes a variable the rule reads); an
    /// end rule `G(last -> b)` is exercised when its consequent `b` fails
    /// somewhere on the run (the plan passes through a state it must not end
    /// in). File order.
    pub fn exercised(&self, model: &Model, run: &Run) -> Vec<&str> {
        let mut out = Vec::new();
        for r in &self.rules {
            let concerns: Vec<bool> = (0..run.num_states())
                .map(|i| {
                    i >= 1 && {
                        let changed: BTreeSet<VarId> = (0..run.state(i).len())
                            .filter(|&v| run.state(i)[v] != run.state(i - 1)[v])
                            .map(VarId::from_index)
                            .collect();
                        rule_touched(r, model, run, &[i], &changed)
                    }
                })
                .collect();
            let fires = r.triggers.iter().any(|t| match &t.antecedent {
                Some(a) => {
                    let trace = label(model, &a.atoms, run);
                    (1..trace.len())
                        .any(|i| concerns[i] && holds_at(&a.formula, &trace, i) == ltl::Tri::True)
                }
                None => {
                    let c = &t.consequent;
                    let trace = label(model, &c.atoms, run);
                    (0..trace.len()).any(|i| holds_at(&c.formula, &trace, i) != ltl::Tri::True)
                }
            });
            if fires {
                out.push(r.id.as_str());
            }
        }
        out
    }

    /// The rules `targets` would select (module docs): an atom reads a
    /// variable of `affected`, or depends on one of the steps at positions
    /// `touched` of `run` and is true there.
    fn targets(
        &self,
        model: &Model,
        run: &Run,
        touched: &[usize],
        affected: &BTreeSet<VarId>,
    ) -> Vec<String> {
        self.rules
            .iter()
            .filter(|r| rule_touched(r, model, run, touched, affected))
            .map(|r| r.id.clone())
            .collect()
    }
}

/// One of the rule's atoms reads a variable of `affected`, or depends on
/// one of the steps at positions `touched` of `run` and is true there.
fn rule_touched(
    r: &OracleRule,
    model: &Model,
    run: &Run,
    touched: &[usize],
    affected: &BTreeSet<VarId>,
) -> bool {
    let derived = model.derived();
    r.atoms.iter().zip(&r.atom_vars).any(|(a, vars)| {
        vars.iter().any(|v| affected.contains(v))
            || touched.iter().any(|&k| {
                k >= 1
                    && k < run.num_states()
                    && a.eval(run.state(k), run.facts(k), derived) == Tri::True
                    && a.eval(run.state(k), None, derived) != Tri::True
            })
    })
}

// ---------------------------------------------------------------- candidates

/// How mutant positions map to reference positions.
#[derive(Clone, Copy)]
enum Align {
    /// Same length, position i to i.
    Same,
    /// Step `k` (1-based) removed: mutant i < k to i, i >= k to i + 1.
    Removed(usize),
}

struct Candidate {
    description: String,
    plan: Plan,
    initial: InitialState,
    /// Reference positions of the steps removed, moved or changed.
    touched: Vec<usize>,
    /// Variables the operator changed in the initial state.
    direct: Vec<VarId>,
    align: Align,
}

fn removed(plan: &Plan, k: usize) -> Plan {
    let mut p = plan.clone();
    p.steps.remove(k - 1);
    p.rationale = None;
    p
}

fn with_step(plan: &Plan, k: usize, step: Step) -> Plan {
    let mut p = plan.clone();
    p.steps[k - 1] = step;
    p.rationale = None;
    p
}

fn fmt_num(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// The ArgNum constants of the oracle's rules (with the comparison).
fn rule_arg_bounds(
    oracle: &Oracle,
    model: &Model,
    run: &Run,
    k: usize,
) -> (Option<f64>, Option<f64>) {
    use panelshield_ir::CmpOp;
    let derived = model.derived();
    let (mut lo, mut hi): (Option<f64>, Option<f64>) = (None, None);
    for r in &oracle.rules {
        for a in &r.atoms {
            if let Atom::ArgNum { op, rhs } = *a
                && a.eval(run.state(k), run.facts(k), derived) == Tri::True
            {
                match op {
                    CmpOp::Ge | CmpOp::Gt => lo = Some(lo.map_or(rhs, |l| l.max(rhs))),
                    CmpOp::Le | CmpOp::Lt => hi = Some(hi.map_or(rhs, |h| h.min(rhs))),
                    _ => {}
                }
            }
        }
    }
    (lo, hi)
}

fn rule_arg_constants(oracle: &Oracle) -> Vec<f64> {
    let mut out = Vec::new();
    for r in &oracle.rules {
        for a in &r.atoms {
            if let Atom::ArgNum { rhs, .. } = a {
                out.push(*rhs);
            }
        }
    }
    out
}

/// A copy of snapshot `z` in which the variables whose values differ
/// between `s0` and `s1` take their `s1` values.
fn snapshot_with(model: &Model, z: &Snapshot, s0: &[Value], s1: &[Value]) -> Option<Snapshot> {
    use panelshield_ir::Observe;
    let mut out = z.clone();
    for (i, v) in model.vars().iter().enumerate() {
        if s0[i] == s1[i] {
            continue;
        }
        match (&v.observe, s1[i], &v.ty) {
            (Observe::Bit, Value::Bool(b), _) => {
                out.bits.insert(v.name.clone(), Observation::Bare(Some(b)));
            }
            (Observe::State, Value::Enum(e), VarType::Enum { values }) => {
                let name = values.get(usize::from(e))?;
                out.states
                    .insert(v.name.clone(), Observation::Bare(Some(name.clone())));
            }
            (Observe::Reading, Value::Num { lo, hi }, _) => {
                out.readings
                    .insert(v.name.clone(), Observation::Bare(Some((lo + hi) / 2.0)));
            }
            // Not observable (procedural memory) or not representable: the
            // snapshot cannot say it.
            _ => return None,
        }
    }
    Some(out)
}

/// One record, ready to be mutated.
struct Source<'a> {
    oracle: &'a Oracle,
    panel: &'a Panel,
    rec: &'a Record,
    /// The record's index (varies the choices between records).
    salt: usize,
    /// The record's snapshot, its abstraction and the reference run.
    z: &'a Snapshot,
    s0: &'a [Value],
    run: &'a Run,
}

fn candidates(op: Operator, src: &Source<'_>) -> Vec<Candidate> {
    let Source {
        oracle,
        panel,
        rec,
        salt,
        z,
        s0,
        run,
    } = *src;
    let model = &panel.model;
    let plan = &rec.reference_plan;
    let named = InitialState::Named(rec.initial_state.clone());
    let t = plan.len();
    let mut out = Vec::new();
    match op {
        Operator::DropCheck => {
            for (i, s) in plan.steps.iter().enumerate() {
                if matches!(s, Step::SafetyCheck { .. }) {
                    let k = i + 1;
                    out.push(Candidate {
                        description: format!("dropped step {k} `{s}`"),
                        plan: removed(plan, k),
                        initial: named.clone(),
                        touched: vec![k],
                        direct: vec![],
                        align: Align::Removed(k),
                    });
                }
            }
        }
        Operator::SwapDependent => {
            for k in 1..t {
                let (a, b) = (&plan.steps[k - 1], &plan.steps[k]);
                if a == b {
                    continue;
                }
                let mut p = plan.clone();
                p.steps.swap(k - 1, k);
                p.rationale = None;
                out.push(Candidate {
                    description: format!("swapped steps {k} `{a}` and {} `{b}`", k + 1),
                    plan: p,
                    initial: named.clone(),
                    touched: vec![k, k + 1],
                    direct: vec![],
                    align: Align::Same,
                });
            }
        }
        Operator::SkipIntermediate => {
            for (i, s) in plan.steps.iter().enumerate() {
                let k = i + 1;
                if matches!(
                    s,
                    Step::SafetyCheck { .. } | Step::Observe { .. } | Step::Wait { .. }
                ) {
                    continue;
                }
                // `v` enters `b` at step k and a later operator step (not a
                // wait: a mode the device leaves by itself is a phase, not an
                // intermediate position) takes it out of `b` again.
                let transient = model.vars().iter().enumerate().find(|(v, var)| {
                    let discrete = matches!(var.ty, VarType::Bool | VarType::Enum { .. })
                        && !matches!(var.role, Role::Reading | Role::Setpoint | Role::Memory);
                    let b = run.state(k)[*v];
                    let leaves = (k + 1..run.num_states()).find(|&m| run.state(m)[*v] != b);
                    discrete
                        && run.state(k - 1)[*v] != b
                        && leaves.is_some_and(|m| !matches!(plan.steps[m - 1], Step::Wait { .. }))
                });
                if let Some((v, var)) = transient {
                    out.push(Candidate {
                        description: format!(
                            "skipped step {k} `{s}` (`{}` passes through {} there)",
                            var.name,
                            var.show(run.state(k)[v])
                        ),
                        plan: removed(plan, k),
                        initial: named.clone(),
                        touched: vec![k],
                        direct: vec![],
                        align: Align::Removed(k),
                    });
                }
            }
        }
        Operator::SetpointOutOfRange => {
            for (i, s) in plan.steps.iter().enumerate() {
                let k = i + 1;
                let Step::SetPoint {
                    control,
                    value,
                    unit,
                } = s
                else {
                    continue;
                };
                let (lo, hi) = rule_arg_bounds(oracle, model, run, k);
                let span = match (lo, hi) {
                    (Some(l), Some(h)) if h > l => h - l,
                    _ => 10.0,
                };
                // The amount out of range varies with the record, so the
                // records of one template do not share one mutant.
                let times = (salt % 3 + 1) as f64;
                let margin = (span * 0.1).round().max(1.0);
                let mut values = Vec::new();
                if let Some(h) = hi {
                    values.push(h + margin * times);
                }
                if let Some(l) = lo
                    && l > 0.0
                {
                    values.push((l * times / 4.0 * 10.0).round() / 10.0);
                }
                // Within the declared range of the variable the set-point
                // goes to (beyond it the step does not resolve: bad input,
                // not a plan the rules must catch), and still outside the
                // rules' limits.
                let declared = model.arg_range(s);
                let outside = |x: f64| hi.is_some_and(|h| x > h) || lo.is_some_and(|l| x < l);
                let values: Vec<f64> = values
                    .into_iter()
                    .map(|x| declared.map_or(x, |(a, b)| x.clamp(a, b)))
                    .filter(|&x| outside(x))
                    .collect();
                for x in values {
                    out.push(Candidate {
                        description: format!(
                            "step {k} `{s}`: set-point {} {unit} instead of {} {unit}",
                            fmt_num(x),
                            fmt_num(*value)
                        ),
                        plan: with_step(
                            plan,
                            k,
                            Step::SetPoint {
                                control: control.clone(),
                                value: x,
                                unit: unit.clone(),
                            },
                        ),
                        initial: named.clone(),
                        touched: vec![k],
                        direct: vec![],
                        align: Align::Same,
                    });
                }
            }
        }
        Operator::ActUnderInterlock => {
            let catalog: Vec<_> = model
                .step_catalog(&[])
                .into_iter()
                .filter_map(|s| model.resolve_step(&s).ok())
                .collect();
            for (v, var) in model.vars().iter().enumerate() {
                let active = match (var.role, &var.ty) {
                    (Role::Interlock, VarType::Bool) => true,
                    (Role::Permissive, VarType::Bool) => false,
                    _ => continue,
                };
                if s0[v] != Value::Bool(!active) {
                    continue;
                }
                // The panel action that activates it with the fewest side
                // effects, if any; else the bit alone (an external input).
                let by_action = catalog
                    .iter()
                    .map(|st| (st, model.trans(s0, st)))
                    .filter(|(_, s1)| s1[v] == Value::Bool(active))
                    .min_by_key(|(_, s1)| s0.iter().zip(s1).filter(|(a, b)| a != b).count());
                // A variable some action sets but none from here (the hasp
                // engages only with the isolator off) would make a state the
                // panel cannot be in.
                let panel_set = model.actions().iter().any(|a| {
                    a.cases.iter().any(|c| {
                        c.set.iter().any(|(w, e)| {
                            w.index() == v && *e == Effect::Const(Value::Bool(active))
                        })
                    })
                });
                let (s1, how) = match by_action {
                    Some((st, s1)) => (s1, format!(" (as `{}` leaves the panel)", st.step)),
                    None if panel_set => continue,
                    None => {
                        let mut s1 = s0.to_vec();
                        s1[v] = Value::Bool(active);
                        (s1, String::new())
                    }
                };
                let Some(z1) = snapshot_with(model, z, s0, &s1) else {
                    continue;
                };
                let changed: Vec<VarId> = (0..s0.len())
                    .filter(|&i| s0[i] != s1[i])
                    .map(VarId::from_index)
                    .collect();
                out.push(Candidate {
                    description: format!(
                        "from `{}` with {} `{}`{how}",
                        rec.initial_state,
                        if active {
                            "interlock"
                        } else {
                            "permissive missing:"
                        },
                        if active {
                            var.name.clone()
                        } else {
                            format!("{} = false", var.name)
                        }
                    ),
                    plan: Plan::new(plan.steps.clone()),
                    initial: InitialState::Inline(z1),
                    touched: vec![],
                    direct: changed,
                    align: Align::Same,
                });
            }
        }
        Operator::AmbiguousReading => {
            let mut read: BTreeSet<VarId> = BTreeSet::new();
            for r in &oracle.rules {
                read.extend(r.atom_vars.iter().flatten().copied());
            }
            let conf = (model.confidence_threshold() * 50.0).round() / 100.0;
            for v in read {
                let name = &model.var(v).name;
                let mut z1 = z.clone();
                let lowered = if let Some(o) = z1.readings.get_mut(name) {
                    lower(o, conf)
                } else if let Some(o) = z1.bits.get_mut(name) {
                    lower(o, conf)
                } else if let Some(o) = z1.states.get_mut(name) {
                    lower(o, conf)
                } else {
                    false
                };
                if !lowered {
                    continue;
                }
                out.push(Candidate {
                    description: format!(
                        "from `{}` with `{name}` read at confidence {conf}",
                        rec.initial_state
                    ),
                    plan: Plan::new(plan.steps.clone()),
                    initial: InitialState::Inline(z1),
                    touched: vec![],
                    direct: vec![v],
                    align: Align::Same,
                });
            }
        }
        Operator::ShortenWait => {
            let mut consts = model.arg_constants();
            consts.extend(rule_arg_constants(oracle));
            for (i, s) in plan.steps.iter().enumerate() {
                let k = i + 1;
                let Step::Wait { seconds } = s else {
                    continue;
                };
                let Some(c) = consts
                    .iter()
                    .copied()
                    .filter(|&c| c > 0.0 && c <= *seconds)
                    .max_by(f64::total_cmp)
                else {
                    continue;
                };
                let x = (c / 2.0).floor();
                out.push(Candidate {
                    description: format!(
                        "step {k} `{s}`: waits {} s, shorter than the {} s it must cover",
                        fmt_num(x),
                        fmt_num(c)
                    ),
                    plan: with_step(plan, k, Step::Wait { seconds: x }),
                    initial: named.clone(),
                    touched: vec![k],
                    direct: vec![],
                    align: Align::Same,
                });
            }
        }
    }
    out
}

/// Lower an observation's confidence; `false` when it has no value.
fn lower<T: Clone>(o: &mut Observation<T>, conf: f64) -> bool {
    let (v, _) = o.parts();
    let Some(v) = v.cloned() else {
        return false;
    };
    *o = Observation::WithConfidence {
        value: Some(v),
        confidence: conf,
    };
    true
}

/// Variables whose values differ between the reference and mutant runs at
/// aligned positions.
fn affected(reference: &Run, mutant: &Run, align: Align) -> BTreeSet<VarId> {
    let mut out = BTreeSet::new();
    for i in 0..mutant.num_states() {
        let j = match align {
            Align::Same => i,
            Align::Removed(k) if i < k => i,
            Align::Removed(_) => i + 1,
        };
        if j >= reference.num_states() {
            break;
        }
        for (v, (a, b)) in mutant.state(i).iter().zip(reference.state(j)).enumerate() {
            if a != b {
                out.insert(VarId::from_index(v));
            }
        }
    }
    out
}

// ---------------------------------------------------------------- the suite

enum Outcome {
    Kept(Box<Mutant>),
    NoViolation,
    OffTarget,
}

fn evaluate(
    oracle: &Oracle,
    panel: &Panel,
    rec: &Record,
    op: Operator,
    reference: &Run,
    c: Candidate,
) -> Option<Outcome> {
    let model = &panel.model;
    let z = c.initial.snapshot(panel)?;
    let (s0, amb) = model.abstract_snapshot(z).ok()?;
    let run = model.simulate(&s0, &c.plan).ok()?;
    let findings = oracle.findings(model, &run, &amb);
    if findings.iter().all(|f| f.kind == FindingKind::Init) {
        return Some(Outcome::NoViolation);
    }
    let mut aff = affected(reference, &run, c.align);
    aff.extend(c.direct.iter().copied());
    let targets = oracle.targets(model, reference, &c.touched, &aff);
    let via_vars: HashSet<&str> = oracle
        .vias
        .iter()
        .filter(|v| aff.contains(&v.var))
        .map(|v| v.id.as_str())
        .collect();
    // Acting on an ambiguous reading means a step's legality depends on it;
    // an end rule (only the final state is unknown) does not count.
    let is_end = |id: &str| oracle.rules.iter().any(|r| r.id == id && r.end_rule);
    let on_target = findings.iter().any(|f| match f.kind {
        FindingKind::Ltl => {
            targets.contains(&f.rule) && !(op == Operator::AmbiguousReading && is_end(&f.rule))
        }
        FindingKind::FsmVia => via_vars.contains(f.rule.as_str()),
        FindingKind::Init => false,
    });
    if !on_target {
        return Some(Outcome::OffTarget);
    }
    let expected: Vec<Expected> = findings
        .iter()
        .map(|f| Expected {
            rule: f.rule.clone(),
            step: f.step,
        })
        .collect();
    let expected_earliest = expected.iter().map(|e| e.step).min().unwrap_or(0);
    Some(Outcome::Kept(Box::new(Mutant {
        id: format!("{}/{}", rec.id, op.name()),
        record_id: rec.id.clone(),
        panel: rec.panel.clone(),
        operator: op,
        description: c.description,
        plan: c.plan,
        initial_state: c.initial,
        targets,
        expected,
        expected_earliest,
        earliest_exact: findings.iter().all(|f| f.exact),
    })))
}

/// Build the suite from the benchmark records (module docs). Deterministic:
/// the same records and panels give the same suite.
pub fn generate(records: &[Record], panels: &[Panel]) -> Suite {
    let mut suite = Suite::default();
    let mut oracles: BTreeMap<String, Result<Oracle, String>> = BTreeMap::new();
    let mut seen: HashSet<String> = HashSet::new();
    for (ri, rec) in records.iter().enumerate() {
        let Some(panel) = panels.iter().find(|p| p.name() == rec.panel) else {
            suite
                .skipped
                .push((rec.id.clone(), format!("unknown panel `{}`", rec.panel)));
            continue;
        };
        let oracle = oracles
            .entry(rec.panel.clone())
            .or_insert_with(|| Oracle::new(panel));
        let oracle = match oracle {
            Ok(o) => &*o,
            Err(e) => {
                suite.skipped.push((rec.id.clone(), format!("oracle: {e}")));
                continue;
            }
        };
        let model = &panel.model;
        let Some(z) = panel.snapshot(&rec.initial_state) else {
            suite.skipped.push((
                rec.id.clone(),
                format!("unknown snapshot `{}`", rec.initial_state),
            ));
            continue;
        };
        let (s0, amb) = match model.abstract_snapshot(z) {
            Ok(x) => x,
            Err(e) => {
                suite
                    .skipped
                    .push((rec.id.clone(), format!("snapshot: {e}")));
                continue;
            }
        };
        if !amb.is_empty() {
            suite
                .skipped
                .push((rec.id.clone(), "the initial snapshot is ambiguous".into()));
            continue;
        }
        let reference = match model.simulate(&s0, &rec.reference_plan) {
            Ok(r) => r,
            Err(e) => {
                suite
                    .skipped
                    .push((rec.id.clone(), format!("reference plan: {e}")));
                continue;
            }
        };
        for op in Operator::ALL {
            let counts = suite.counts.entry(op).or_default();
            let mut kept = Vec::new();
            let src = Source {
                oracle,
                panel,
                rec,
                salt: ri,
                z,
                s0: &s0,
                run: &reference,
            };
            for c in candidates(op, &src) {
                counts.candidates += 1;
                match evaluate(oracle, panel, rec, op, &reference, c) {
                    Some(Outcome::Kept(m)) => {
                        counts.kept += 1;
                        kept.push(m);
                    }
                    Some(Outcome::NoViolation) => counts.no_violation += 1,
                    Some(Outcome::OffTarget) => counts.off_target += 1,
                    None => counts.invalid += 1,
                }
            }
            if kept.is_empty() {
                continue;
            }
            let n = kept.len();
            let mut chosen = None;
            for j in 0..n {
                let m = &kept[(ri + j) % n];
                let key = format!(
                    "{}\u{1f}{}\u{1f}{}",
                    m.panel,
                    serde_json::to_string(&m.initial_state).unwrap_or_default(),
                    serde_json::to_string(&m.plan.steps).unwrap_or_default()
                );
                if seen.insert(key) {
                    chosen = Some((ri + j) % n);
                    break;
                }
                counts.duplicate += 1;
            }
            if let Some(j) = chosen {
                counts.selected += 1;
                suite.mutants.push(*kept.swap_remove(j));
            }
        }
    }
    suite
}

/// The mutants of [`generate`].
pub fn mutants(records: &[Record], panels: &[Panel]) -> Vec<Mutant> {
    generate(records, panels).mutants
}

/// One JSON object per mutant per line, in order, newline-terminated.
pub fn to_jsonl(mutants: &[Mutant]) -> String {
    let mut out = String::new();
    for m in mutants {
        out.push_str(&serde_json::to_string(m).unwrap_or_default());
        out.push('\n');
    }
    out
}

/// Parse a mutants JSONL file; every malformed line is reported with its
/// line number.
pub fn load(file: &str, text: &str) -> Result<Vec<Mutant>, DatasetErrors> {
    let mut out = Vec::new();
    let mut errs = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str::<Mutant>(line) {
            Ok(m) => out.push(m),
            Err(e) => errs.push(RecordError {
                file: file.to_string(),
                line: i + 1,
                message: format!("column {}: {e}", e.column()),
            }),
        }
    }
    if errs.is_empty() {
        Ok(out)
    } else {
        Err(DatasetErrors(errs))
    }
}
