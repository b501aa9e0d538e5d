//! `panelshield lint`: the health of a panel's rule base.
//!
//! | finding | how it is found |
//! |---|---|
//! | unparsable rule, atom that names nothing | the rule's formula is parsed and each atom resolved against the model (the shield rejects these at load; the linter reports them instead of stopping) |
//! | unsatisfiable rule | no finite trace satisfies the rule (with the domain constraints below) |
//! | tautology | every finite trace satisfies the rule: it constrains nothing (left out of the pair checks, since every rule implies it) |
//! | contradicting pair | no finite trace satisfies both rules (`are_disjoint`) |
//! | implied rule | every trace satisfying rule A (and the constraints) satisfies rule B: B adds nothing to A |
//! | rule that never applies | every `G(trigger -> …)` conjunct of the rule has a trigger that is false in every state and step the model can reach from the panel's snapshots (bounded breadth-first exploration with the model's step catalog) |
//! | unused derived atom | a declared `[[atom]]` that no rule, action guard, derived atom, task goal or `[fsm]` condition mentions |
//! | unreachable mode | a point of the safety automaton's mode product that no step leads to from the initial modes and that the spec does not mark `[[fsm.unreachable]]` (marked ones are noted, not reported) |
//!
//! # Domain constraints
//!
//! The LTL crate's satisfiability treats every atom as an independent
//! proposition, so on its own it would call `G(direction == FWD ->
//! direction != FWD)` satisfiable-with-`direction == FWD`, and
//! `direction == FWD & direction == REV` possible. Before every check the
//! linter therefore conjoins, for the atoms of the rules involved, one
//! formula `G(v_1 | v_2 | …)` per group of atoms that read the same state
//! variables or step fields, where the `v_i` are the valuations of the group
//! that some concrete state and step actually produce. Those valuations are
//! computed by evaluating every atom (derived atoms expanded) with the
//! model's own labeling at representative points: every value of an
//! enumeration or boolean, the constants of numeric comparisons with the
//! midpoints between them and a point beyond each end, and the facts of
//! every step in the model's step catalog (set-points at the same numbers)
//! plus "no step" for the initial state. This is exact for what it covers —
//! mutual exclusion of enumeration values, `x <= 50` implying `x <= 60`,
//! `ctl == start_button` excluding `prim == safety_check` — and it is sound:
//! the constraint only excludes valuations that no state can produce. It does
//! not relate atoms across steps (that is what the rules are for) and does
//! not know the model's `Trans` (the vacuity check explores it instead).
//!
//! # Cost
//!
//! The LTL crate's satisfiability enumerates `2^m` letters per automaton
//! state, so a check is kept to [`MAX_CHECK_ATOMS`] atoms. Rules are split
//! into their conjuncts (`G(a & b)` is `G(a) & G(b)`); a pair of rules too
//! large to check whole is checked conjunct by conjunct: two rules
//! contradict when two of their conjuncts do, and A implies B when every
//! conjunct of B is implied by the conjuncts of A over the same state (or by
//! one of them). Both are sound (a reported finding holds) and incomplete (a
//! contradiction that needs three conjuncts at once is missed). The
//! conjunction of the whole rule base is not checked for the same reason;
//! skipped checks are counted in [`LintStats::skipped`].
//!
//! Three things keep the linter near-linear on real rule bases without
//! changing any finding:
//!
//! - **Classes.** Rules whose formulas print the same are one class: each
//!   check runs once per class, and a class is one finding listing its
//!   members (500 copies of a rule: one `equivalent` finding, not 125 250
//!   lines). Rules found equivalent by the pair checks join one class too,
//!   and an implication or contradiction between two classes is reported
//!   once.
//! - **Screening by trace.** Before a satisfiability check, the rules are
//!   evaluated (reference semantics) on 64 short pseudo-random traces
//!   whose letters satisfy the same domain constraints: a trace satisfying
//!   both rules refutes a contradiction, one satisfying A and falsifying B
//!   refutes "A implies B" (and likewise "unsatisfiable" and "tautology"
//!   for one rule). A refutation is a concrete counter-model, so only the
//!   checks that could come out true still run. Checks are memoised by
//!   their formulas.
//! - **A cap.** At most [`LintConfig::max_pair_findings`] findings of each
//!   pairwise kind are listed; the others are counted exactly in
//!   [`LintReport::omitted`].

use std::collections::{BTreeSet, HashMap, HashSet, VecDeque};
use std::time::Instant;

use panelshield_fsm as fsm;
use panelshield_ir::{Atom, DerivedId, Panel, PrimitiveKind, Prop, StepFacts, Tri, Value, VarType};
use panelshield_ltl::{self as ltl, BinaryOp, Formula, NodeId, NodeKind, UnaryOp};
use serde::Serialize;

/// Exploration bounds of the vacuity check.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct LintConfig {
    /// Most symbolic states explored.
    pub max_states: usize,
    /// Longest step sequence explored.
    pub max_depth: usize,
    /// Most findings listed per pairwise kind (contradiction, equivalent,
    /// implied); the rest are counted in [`LintReport::omitted`].
    pub max_pair_findings: usize,
}

impl Default for LintConfig {
    fn default() -> LintConfig {
        LintConfig {
            max_states: 20_000,
            max_depth: 16,
            max_pair_findings: 25,
        }
    }
}

/// What a finding is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FindingKind {
    /// The formula does not parse.
    Unparsable,
    /// An atom of the rule names nothing in the model.
    UnresolvedAtom,
    /// No trace satisfies the rule.
    Unsatisfiable,
    /// Every trace satisfies the rule: it constrains nothing.
    Tautology,
    /// No trace satisfies both rules.
    Contradiction,
    /// The two rules hold on exactly the same traces.
    Equivalent,
    /// The first rule implies the second.
    Implied,
    /// The rule's trigger is never true over the reachable states.
    NeverApplies,
    /// A declared derived atom nothing uses.
    UnusedAtom,
    /// A mode no step reaches.
    UnreachableMode,
}

impl FindingKind {
    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            FindingKind::Unparsable => "unparsable",
            FindingKind::UnresolvedAtom => "unresolved_atom",
            FindingKind::Unsatisfiable => "unsatisfiable",
            FindingKind::Tautology => "tautology",
            FindingKind::Contradiction => "contradiction",
            FindingKind::Equivalent => "equivalent",
            FindingKind::Implied => "implied",
            FindingKind::NeverApplies => "never_applies",
            FindingKind::UnusedAtom => "unused_atom",
            FindingKind::UnreachableMode => "unreachable_mode",
        }
    }
}

/// One finding.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Finding {
    /// The kind.
    pub kind: FindingKind,
    /// The rules, atoms or modes concerned.
    pub subjects: Vec<String>,
    /// What is wrong, in a sentence.
    pub message: String,
}

/// What the linter did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LintStats {
    /// LTL rules.
    pub rules: usize,
    /// Satisfiability checks run.
    pub sat_checks: usize,
    /// Satisfiability checks answered from the memo (the same formulas
    /// checked before).
    pub sat_memo_hits: usize,
    /// Rule pairs a concrete short trace already decided (a trace that
    /// satisfies both rules refutes a contradiction; one that satisfies A
    /// and falsifies B refutes "A implies B"), so no satisfiability check
    /// was needed. (Single rules are screened the same way for the
    /// unsatisfiable and tautology checks.)
    pub pairs_refuted_by_trace: usize,
    /// Rules whose formula prints the same as an earlier rule's: checked
    /// once, as one class.
    pub duplicate_rules: usize,
    /// Checks skipped (too many atoms or a compile error), with the reason.
    pub skipped: Vec<String>,
    /// Domain-constraint formulas added over all checks.
    pub constraints: usize,
    /// Symbolic states explored for the vacuity check.
    pub explored_states: usize,
    /// Whether the exploration covered every reachable state (`false`: it
    /// stopped at the bounds, and "never applies" means "within the bounds").
    pub exploration_complete: bool,
    /// Seconds spent.
    pub time_s: f64,
}

/// The lint report of one panel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LintReport {
    /// The panel.
    pub panel: String,
    /// The findings; empty means clean.
    pub findings: Vec<Finding>,
    /// Observations that are not findings (marked-unreachable modes, dead
    /// ends of the mode graph).
    pub notes: Vec<String>,
    /// What was checked.
    pub stats: LintStats,
    /// Pairwise findings left out of `findings` by
    /// [`LintConfig::max_pair_findings`], counted per kind (every one
    /// counted was found exactly as the listed ones).
    pub omitted: Vec<(FindingKind, usize)>,
}

impl LintReport {
    /// `true` when there is no finding.
    pub fn is_clean(&self) -> bool {
        self.findings.is_empty() && self.omitted.is_empty()
    }
}

/// A piece of state an atom reads: a variable, or the producing step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Key {
    Var(usize),
    Step,
}

fn keys_of(p: &Prop, derived: &[Prop], out: &mut BTreeSet<Key>, depth: usize) {
    if depth > 64 {
        return;
    }
    match p {
        Prop::Const(_) => {}
        Prop::Atom(a) => keys_of_atom(a, derived, out, depth),
        Prop::Not(q) => keys_of(q, derived, out, depth + 1),
        Prop::And(qs) | Prop::Or(qs) => qs.iter().for_each(|q| keys_of(q, derived, out, depth + 1)),
    }
}

fn keys_of_atom(a: &Atom, derived: &[Prop], out: &mut BTreeSet<Key>, depth: usize) {
    match a {
        Atom::Bool { var, .. }
        | Atom::EnumIs { var, .. }
        | Atom::NumCmp { var, .. }
        | Atom::InBand { var, .. } => {
            out.insert(Key::Var(var.index()));
        }
        Atom::Prim { .. }
        | Atom::Ctl { .. }
        | Atom::ArgSym { .. }
        | Atom::ArgNum { .. }
        | Atom::Stepped => {
            out.insert(Key::Step);
        }
        Atom::Derived(d) => {
            if let Some(p) = derived.get(d.index()) {
                keys_of(p, derived, out, depth + 1);
            }
        }
    }
}

/// Numeric constants atoms compare variables (`Some(var)`) or step
/// arguments (`None`) with.
fn constants(a: &Atom, derived: &[Prop], out: &mut Vec<(Option<usize>, f64)>, depth: usize) {
    if depth > 64 {
        return;
    }
    match a {
        Atom::NumCmp { var, rhs, .. } => out.push((Some(var.index()), *rhs)),
        Atom::InBand { var, lo, hi, .. } => {
            out.push((Some(var.index()), *lo));
            out.push((Some(var.index()), *hi));
        }
        Atom::ArgNum { rhs, .. } => out.push((None, *rhs)),
        Atom::Derived(d) => {
            if let Some(p) = derived.get(d.index()) {
                prop_constants(p, derived, out, depth + 1);
            }
        }
        _ => {}
    }
}

fn prop_constants(p: &Prop, derived: &[Prop], out: &mut Vec<(Option<usize>, f64)>, depth: usize) {
    match p {
        Prop::Atom(a) => constants(a, derived, out, depth),
        Prop::Not(q) => prop_constants(q, derived, out, depth + 1),
        Prop::And(qs) | Prop::Or(qs) => qs
            .iter()
            .for_each(|q| prop_constants(q, derived, out, depth + 1)),
        Prop::Const(_) => {}
    }
}

/// Representative numbers for constants `cs`: each constant, the midpoints
/// between neighbours, and one beyond each end.
fn representatives(cs: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = cs.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    if v.is_empty() {
        return vec![0.0];
    }
    let mut out = v.clone();
    for w in v.windows(2) {
        out.push((w[0] + w[1]) / 2.0);
    }
    out.push(v[0] - 1.0);
    out.push(v[v.len() - 1] + 1.0);
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

/// Every distinct atom of the rule base (by printed text), resolved.
struct AtomTable {
    text: Vec<String>,
    ir: Vec<Atom>,
    keys: Vec<BTreeSet<Key>>,
    index: HashMap<String, usize>,
}

/// The valuations of groups of atoms that some state/step produces.
struct Domain {
    /// Per variable: representative values.
    var_points: HashMap<usize, Vec<Value>>,
    /// Representative step facts (`None`: the initial state).
    step_points: Vec<Option<StepFacts>>,
    n_vars: usize,
}

impl Domain {
    fn new(panel: &Panel, table: &AtomTable) -> Domain {
        let model = &panel.model;
        let derived = model.derived();
        let mut consts: Vec<(Option<usize>, f64)> = Vec::new();
        for a in &table.ir {
            constants(a, derived, &mut consts, 0);
        }
        let mut var_points = HashMap::new();
        for (i, v) in model.vars().iter().enumerate() {
            let pts = match &v.ty {
                VarType::Bool => vec![Value::Bool(false), Value::Bool(true)],
                VarType::Enum { values } => {
                    (0..values.len()).map(|k| Value::Enum(k as u16)).collect()
                }
                VarType::Number { .. } => {
                    let cs: Vec<f64> = consts
                        .iter()
                        .filter(|(k, _)| *k == Some(i))
                        .map(|(_, x)| *x)
                        .collect();
                    representatives(&cs).into_iter().map(Value::num).collect()
                }
            };
            var_points.insert(i, pts);
        }
        let mut nums: Vec<f64> = consts
            .iter()
            .filter(|(k, _)| k.is_none())
            .map(|(_, x)| *x)
            .collect();
        nums.extend(model.arg_constants());
        let nums = representatives(&nums);
        let mut steps = model.step_catalog(&nums);
        for c in model.controls() {
            if c.kind.primitives().contains(&PrimitiveKind::SetPoint) {
                for &x in &nums {
                    steps.push(panelshield_ir::Step::SetPoint {
                        control: c.id.clone(),
                        value: x,
                        unit: c.unit.clone().unwrap_or_default(),
                    });
                }
            }
        }
        let mut step_points: Vec<Option<StepFacts>> = vec![None];
        for s in &steps {
            if let Ok(r) = model.resolve_step(s) {
                let f = Some(r.facts);
                if !step_points.contains(&f) {
                    step_points.push(f);
                }
            }
        }
        Domain {
            var_points,
            step_points,
            n_vars: model.vars().len(),
        }
    }

    /// The distinct valuations of `atoms` (indices into the table) over
    /// the product of the points of the keys they read; `None` when the
    /// product is too large to enumerate.
    fn valuations(
        &self,
        table: &AtomTable,
        atoms: &[usize],
        derived: &[Prop],
    ) -> Option<HashSet<Vec<bool>>> {
        let mut keys: BTreeSet<Key> = BTreeSet::new();
        for &a in atoms {
            keys.extend(table.keys[a].iter().copied());
        }
        let keys: Vec<Key> = keys.into_iter().collect();
        let sizes: Vec<usize> = keys
            .iter()
            .map(|k| match k {
                Key::Var(v) => self.var_points.get(v).map_or(1, Vec::len),
                Key::Step => self.step_points.len(),
            })
            .collect();
        let total = sizes
            .iter()
            .try_fold(1usize, |acc, &s| acc.checked_mul(s.max(1)))?;
        if total > 200_000 {
            return None;
        }
        let mut out: HashSet<Vec<bool>> = HashSet::new();
        let mut state = vec![Value::Unknown; self.n_vars];
        let mut idx = vec![0usize; keys.len()];
        for _ in 0..total {
            let mut facts: Option<StepFacts> = None;
            for (k, key) in keys.iter().enumerate() {
                match key {
                    Key::Var(v) => {
                        if let Some(p) = self.var_points.get(v).and_then(|p| p.get(idx[k])) {
                            state[*v] = *p;
                        }
                    }
                    Key::Step => facts = self.step_points.get(idx[k]).copied().flatten(),
                }
            }
            // Unknown (an atom reading something outside the keys) counts
            // as both values.
            let mut partial: Vec<Vec<bool>> = vec![Vec::with_capacity(atoms.len())];
            for &a in atoms {
                match table.ir[a].eval(&state, facts.as_ref(), derived) {
                    Tri::True => partial.iter_mut().for_each(|v| v.push(true)),
                    Tri::False => partial.iter_mut().for_each(|v| v.push(false)),
                    Tri::Unknown => {
                        let mut more = partial.clone();
                        partial.iter_mut().for_each(|v| v.push(true));
                        more.iter_mut().for_each(|v| v.push(false));
                        partial.extend(more);
                    }
                }
            }
            out.extend(partial);
            // Next point of the product.
            for k in 0..idx.len() {
                idx[k] += 1;
                if idx[k] < sizes[k].max(1) {
                    break;
                }
                idx[k] = 0;
            }
        }
        Some(out)
    }
}

struct Linter<'p> {
    panel: &'p Panel,
    table: AtomTable,
    domain: Domain,
    /// Valuations per (sorted) atom group.
    cache: HashMap<Vec<usize>, Option<HashSet<Vec<bool>>>>,
    /// Satisfiability per sorted list of formula texts.
    sat_memo: HashMap<Vec<String>, Option<bool>>,
    stats: LintStats,
}

impl Linter<'_> {
    /// The domain constraints for the atoms of `formulas`.
    fn constraints(&mut self, formulas: &[&Formula]) -> Vec<Formula> {
        let mut atoms: Vec<usize> = Vec::new();
        for f in formulas {
            for a in f.atoms() {
                if let Some(&i) = self.table.index.get(&a.to_string())
                    && !atoms.contains(&i)
                {
                    atoms.push(i);
                }
            }
        }
        // Group atoms that share a key (union-find over keys).
        let mut groups: Vec<(BTreeSet<Key>, Vec<usize>)> = Vec::new();
        for &a in &atoms {
            let ks = self.table.keys[a].clone();
            let mut merged = (ks, vec![a]);
            let mut rest = Vec::new();
            for g in groups.drain(..) {
                if g.0.intersection(&merged.0).next().is_some() {
                    merged.0.extend(g.0);
                    merged.1.extend(g.1);
                } else {
                    rest.push(g);
                }
            }
            rest.push(merged);
            groups = rest;
        }
        let derived = self.panel.model.derived();
        let mut out = Vec::new();
        for (_, g) in groups {
            let mut g = g;
            g.sort_unstable();
            let vals = match self.cache.get(&g) {
                Some(v) => v.clone(),
                None => {
                    let v = self.domain.valuations(&self.table, &g, derived);
                    self.cache.insert(g.clone(), v.clone());
                    v
                }
            };
            let Some(vals) = vals else {
                self.stats.skipped.push(format!(
                    "constraint over {} atoms: too many points",
                    g.len()
                ));
                continue;
            };
            if g.len() < 31 && vals.len() == 1usize << g.len() {
                continue;
            }
            let mut vals: Vec<Vec<bool>> = vals.into_iter().collect();
            vals.sort();
            let terms: Vec<String> = vals
                .iter()
                .map(|v| {
                    let lits: Vec<String> = g
                        .iter()
                        .zip(v)
                        .map(|(&a, &b)| {
                            if b {
                                format!("({})", self.table.text[a])
                            } else {
                                format!("!({})", self.table.text[a])
                            }
                        })
                        .collect();
                    format!("({})", lits.join(" & "))
                })
                .collect();
            let text = if terms.is_empty() {
                "G(false)".to_string()
            } else {
                format!("G({})", terms.join(" | "))
            };
            match ltl::parse(&text) {
                Ok(f) => out.push(f),
                Err(e) => self
                    .stats
                    .skipped
                    .push(format!("constraint `{text}` does not parse: {e}")),
            }
        }
        self.stats.constraints += out.len();
        out
    }

    /// The groups of `atoms` that share state, each with the valuations
    /// the domain allows (`None`: too many points to enumerate; the
    /// satisfiability check then adds no constraint for the group either).
    fn groups(&mut self, atoms: &[usize]) -> Vec<Group> {
        let mut groups: Vec<(BTreeSet<Key>, Vec<usize>)> = Vec::new();
        for &a in atoms {
            let ks = self.table.keys[a].clone();
            let mut merged = (ks, vec![a]);
            let mut rest = Vec::new();
            for g in groups.drain(..) {
                if g.0.intersection(&merged.0).next().is_some() {
                    merged.0.extend(g.0);
                    merged.1.extend(g.1);
                } else {
                    rest.push(g);
                }
            }
            rest.push(merged);
            groups = rest;
        }
        let derived = self.panel.model.derived();
        groups
            .into_iter()
            .map(|(_, mut g)| {
                g.sort_unstable();
                let vals = match self.cache.get(&g) {
                    Some(v) => v.clone(),
                    None => {
                        let v = self.domain.valuations(&self.table, &g, derived);
                        self.cache.insert(g.clone(), v.clone());
                        v
                    }
                };
                let vals = vals.map(|v| {
                    let mut v: Vec<Vec<bool>> = v.into_iter().collect();
                    v.sort();
                    v
                });
                (g, vals)
            })
            .collect()
    }

    /// Evaluate two rules on [`WITNESS_TRACES`] short pseudo-random traces
    /// (one to four steps) whose letters the domain constraints allow —
    /// exactly the traces the satisfiability checks range over. Only
    /// refutes: a trace satisfying both rules means they do not
    /// contradict, one satisfying A and falsifying B means A does not
    /// imply B.
    fn witness(&mut self, a: &Formula, b: &Formula, seed: u64) -> Seen {
        let mut seen = Seen::default();
        let idx = |f: &Formula, t: &AtomTable| -> Option<Vec<usize>> {
            f.atoms()
                .iter()
                .map(|x| t.index.get(&x.to_string()).copied())
                .collect()
        };
        let (Some(ia), Some(ib)) = (idx(a, &self.table), idx(b, &self.table)) else {
            return seen;
        };
        let mut atoms: Vec<usize> = ia.iter().chain(&ib).copied().collect();
        atoms.sort_unstable();
        atoms.dedup();
        let groups = self.groups(&atoms);
        let mut rng = seed ^ 0x9e37_79b9_7f4a_7c15;
        let mut next = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            rng
        };
        let mut letter = vec![false; self.table.text.len()];
        for t in 0..WITNESS_TRACES {
            let len = 1 + t % 4;
            let mut ta: Vec<Vec<ltl::Tri>> = Vec::with_capacity(len);
            let mut tb: Vec<Vec<ltl::Tri>> = Vec::with_capacity(len);
            for _ in 0..len {
                for (g, vals) in &groups {
                    match vals {
                        Some(v) if !v.is_empty() => {
                            let pick = &v[(next() % v.len() as u64) as usize];
                            for (k, &x) in g.iter().zip(pick) {
                                letter[*k] = x;
                            }
                        }
                        _ => {
                            for k in g {
                                letter[*k] = next() & 1 == 1;
                            }
                        }
                    }
                }
                ta.push(ia.iter().map(|&k| ltl::Tri::from(letter[k])).collect());
                tb.push(ib.iter().map(|&k| ltl::Tri::from(letter[k])).collect());
            }
            let (Ok(va), Ok(vb)) = (ltl::holds(a, &ta, 0), ltl::holds(b, &tb, 0)) else {
                return Seen::default();
            };
            seen.both |= va == ltl::Tri::True && vb == ltl::Tri::True;
            seen.a_not_b |= va == ltl::Tri::True && vb == ltl::Tri::False;
            seen.b_not_a |= vb == ltl::Tri::True && va == ltl::Tri::False;
            if seen.both && seen.a_not_b && seen.b_not_a {
                break;
            }
        }
        seen
    }

    /// Whether `formulas` plus their constraints are jointly satisfiable
    /// (`None`: skipped).
    fn satisfiable(&mut self, formulas: &[&Formula], what: &str) -> Option<bool> {
        let mut key: Vec<String> = formulas.iter().map(|f| f.to_string()).collect();
        key.sort_unstable();
        key.dedup();
        if let Some(r) = self.sat_memo.get(&key) {
            self.stats.sat_memo_hits += 1;
            return *r;
        }
        let r = self.satisfiable_uncached(formulas, what);
        self.sat_memo.insert(key, r);
        r
    }

    fn satisfiable_uncached(&mut self, formulas: &[&Formula], what: &str) -> Option<bool> {
        let atoms: HashSet<String> = formulas
            .iter()
            .flat_map(|f| f.atoms().iter().map(|a| a.to_string()))
            .collect();
        if atoms.len() > MAX_CHECK_ATOMS {
            self.stats.skipped.push(format!(
                "{what}: {} atoms (more than {MAX_CHECK_ATOMS})",
                atoms.len()
            ));
            return None;
        }
        let cs = self.constraints(formulas);
        let mut all: Vec<&Formula> = formulas.to_vec();
        all.extend(cs.iter());
        self.stats.sat_checks += 1;
        match ltl::jointly_satisfiable(&all) {
            Ok(b) => Some(b),
            Err(e) => {
                self.stats.skipped.push(format!("{what}: {e}"));
                None
            }
        }
    }
}

/// Most atoms of one satisfiability check: the LTL crate's liveness
/// analysis enumerates `2^m` letters per automaton state, so larger checks
/// are split into conjuncts (see [`Linter::disjoint`], [`Linter::implies`]).
pub const MAX_CHECK_ATOMS: usize = 10;

/// What short concrete traces showed about a pair of rules.
#[derive(Clone, Copy, Debug, Default)]
struct Seen {
    /// A trace satisfies both.
    both: bool,
    /// A trace satisfies the first and falsifies the second.
    a_not_b: bool,
    /// A trace satisfies the second and falsifies the first.
    b_not_a: bool,
}

/// A group of atoms (table indices) that share state, with the valuations
/// the domain allows (`None`: not enumerated).
type Group = (Vec<usize>, Option<Vec<Vec<bool>>>);

/// Concrete traces tried per pair before a satisfiability check.
const WITNESS_TRACES: usize = 64;

/// A formula with what the checks need to know about it.
struct Part {
    f: Formula,
    atoms: usize,
    keys: BTreeSet<Key>,
}

/// The conjuncts of a rule: `a & b` and `G(a & b)` split recursively.
fn split(f: &Formula) -> Vec<Formula> {
    fn walk(f: &Formula, n: NodeId, under_g: bool, out: &mut Vec<String>) {
        match f.node(n).kind {
            NodeKind::Binary(BinaryOp::And, a, b) => {
                walk(f, a, under_g, out);
                walk(f, b, under_g, out);
            }
            NodeKind::Unary(UnaryOp::Always, c) if !under_g => walk(f, c, true, out),
            _ => {
                let t = f.subformula_string(n);
                out.push(if under_g { format!("G({t})") } else { t });
            }
        }
    }
    let mut texts = Vec::new();
    walk(f, f.root(), false, &mut texts);
    let parts: Option<Vec<Formula>> = texts.iter().map(|t| ltl::parse(t).ok()).collect();
    match parts {
        Some(p) if p.len() > 1 => p,
        _ => vec![f.clone()],
    }
}

impl Linter<'_> {
    fn part(&self, f: Formula) -> Part {
        let keys = f
            .atoms()
            .iter()
            .filter_map(|x| self.table.index.get(&x.to_string()))
            .flat_map(|&k| self.table.keys[k].iter().copied())
            .collect();
        Part {
            atoms: f.atoms().len(),
            keys,
            f,
        }
    }

    fn union_atoms(parts: &[&Part]) -> usize {
        let mut set: HashSet<String> = HashSet::new();
        for p in parts {
            set.extend(p.f.atoms().iter().map(|a| a.to_string()));
        }
        set.len()
    }

    /// Whether no trace satisfies both rules: the two whole rules when
    /// small enough, else any pair of their conjuncts (sound, incomplete).
    fn disjoint(&mut self, a: &Part, b: &Part, pa: &[Part], pb: &[Part], what: &str) -> bool {
        if Linter::union_atoms(&[a, b]) <= MAX_CHECK_ATOMS {
            return self.satisfiable(&[&a.f, &b.f], what) == Some(false);
        }
        for x in pa {
            for y in pb {
                if x.keys.intersection(&y.keys).next().is_none() {
                    continue;
                }
                if Linter::union_atoms(&[x, y]) > MAX_CHECK_ATOMS {
                    self.stats.skipped.push(format!(
                        "{what}: conjuncts with more than {MAX_CHECK_ATOMS} atoms"
                    ));
                    continue;
                }
                if self.satisfiable(&[&x.f, &y.f], what) == Some(false) {
                    return true;
                }
            }
        }
        false
    }

    /// Whether rule `a` implies rule `b`: every conjunct of `b` is implied
    /// by the conjuncts of `a` that share state with it (or, when those
    /// are too many atoms, by one of them). Sound, incomplete.
    fn implies(&mut self, a: &Part, pa: &[Part], pb: &[Part], what: &str) -> bool {
        for y in pb {
            let ny = y.f.negated();
            let ny = Part {
                atoms: y.atoms,
                keys: y.keys.clone(),
                f: ny,
            };
            if Linter::union_atoms(&[a, &ny]) <= MAX_CHECK_ATOMS {
                if self.satisfiable(&[&a.f, &ny.f], what) != Some(false) {
                    return false;
                }
                continue;
            }
            let rel: Vec<&Part> = pa
                .iter()
                .filter(|x| x.keys.intersection(&y.keys).next().is_some())
                .collect();
            if rel.is_empty() {
                return false;
            }
            let mut all = rel.clone();
            all.push(&ny);
            let ok = if Linter::union_atoms(&all) <= MAX_CHECK_ATOMS {
                let fs: Vec<&Formula> = all.iter().map(|p| &p.f).collect();
                self.satisfiable(&fs, what) == Some(false)
            } else {
                let mut found = false;
                for x in &rel {
                    if Linter::union_atoms(&[x, &ny]) > MAX_CHECK_ATOMS {
                        self.stats.skipped.push(format!(
                            "{what}: conjuncts with more than {MAX_CHECK_ATOMS} atoms"
                        ));
                        continue;
                    }
                    if self.satisfiable(&[&x.f, &ny.f], what) == Some(false) {
                        found = true;
                        break;
                    }
                }
                found
            };
            if !ok {
                return false;
            }
        }
        !pb.is_empty()
    }
}

/// The triggers of a rule: for each `G(trigger -> …)` conjunct its trigger;
/// `None` when some conjunct is not of that shape (the rule applies
/// everywhere).
fn triggers(f: &Formula) -> Option<Vec<NodeId>> {
    fn conj(f: &Formula, n: NodeId, out: &mut Vec<NodeId>) -> bool {
        match f.node(n).kind {
            NodeKind::Binary(BinaryOp::And, a, b) => conj(f, a, out) && conj(f, b, out),
            NodeKind::Unary(UnaryOp::Always, c) => body(f, c, out),
            _ => false,
        }
    }
    fn body(f: &Formula, n: NodeId, out: &mut Vec<NodeId>) -> bool {
        match f.node(n).kind {
            NodeKind::Binary(BinaryOp::Implies, a, _) => {
                out.push(a);
                true
            }
            NodeKind::Binary(BinaryOp::And, a, b) => body(f, a, out) && body(f, b, out),
            _ => false,
        }
    }
    let mut out = Vec::new();
    (conj(f, f.root(), &mut out) && !out.is_empty()).then_some(out)
}

/// Kleene value of a propositional trigger at a state and step; temporal
/// operators and `last` are unknown.
fn eval_trigger(
    f: &Formula,
    n: NodeId,
    map: &[Option<Atom>],
    state: &[Value],
    facts: Option<&StepFacts>,
    derived: &[Prop],
) -> Tri {
    let ev = |m: NodeId| eval_trigger(f, m, map, state, facts, derived);
    match f.node(n).kind {
        NodeKind::True => Tri::True,
        NodeKind::False | NodeKind::End => Tri::False,
        NodeKind::Last => Tri::Unknown,
        NodeKind::Atom(a) => map
            .get(a.index())
            .copied()
            .flatten()
            .map_or(Tri::Unknown, |x| x.eval(state, facts, derived)),
        NodeKind::Unary(UnaryOp::Not, c) => ev(c).negate(),
        NodeKind::Unary(..) => Tri::Unknown,
        NodeKind::Binary(op, a, b) => match op {
            BinaryOp::And => ev(a).and(ev(b)),
            BinaryOp::Or => ev(a).or(ev(b)),
            BinaryOp::Implies => ev(a).negate().or(ev(b)),
            BinaryOp::Iff => {
                let (x, y) = (ev(a), ev(b));
                x.and(y).or(x.negate().and(y.negate()))
            }
            _ => Tri::Unknown,
        },
    }
}

fn state_key(s: &[Value]) -> Vec<u64> {
    s.iter()
        .map(|v| match *v {
            Value::Unknown => u64::MAX,
            Value::Bool(b) => u64::from(b),
            Value::Enum(i) => 2 + u64::from(i),
            Value::Num { lo, hi } => lo.to_bits().rotate_left(17) ^ hi.to_bits(),
        })
        .collect()
}

/// Lint `panel` (see the module docs).
pub fn lint(panel: &Panel, config: &LintConfig) -> LintReport {
    let t0 = Instant::now();
    let model = &panel.model;
    let derived = model.derived();
    let mut findings: Vec<Finding> = Vec::new();
    let mut notes: Vec<String> = Vec::new();

    // Parse and resolve every rule.
    let mut parsed: Vec<(String, Formula, Vec<Option<Atom>>)> = Vec::new();
    let mut table = AtomTable {
        text: vec![],
        ir: vec![],
        keys: vec![],
        index: HashMap::new(),
    };
    for r in &panel.rules {
        let f = match ltl::parse(&r.formula) {
            Ok(f) => f,
            Err(e) => {
                findings.push(Finding {
                    kind: FindingKind::Unparsable,
                    subjects: vec![r.id.clone()],
                    message: format!("rule {} does not parse: {e}", r.id),
                });
                continue;
            }
        };
        // The shield rejects the ambiguous chain; so does the linter.
        if let Some(chain) = f.implication_chains().first() {
            findings.push(Finding {
                kind: FindingKind::Unparsable,
                subjects: vec![r.id.clone()],
                message: format!(
                    "rule {}: `a -> b -> c` without parentheses at {}..{} is ambiguous (LTL reads it as `(a -> b) -> c`); add parentheses",
                    r.id, chain.start, chain.end
                ),
            });
            continue;
        }
        let mut map = Vec::new();
        let mut ok = true;
        for a in f.atoms() {
            match model.resolve_atom(&a.name, a.comparison()) {
                Ok(atom) => {
                    let text = a.to_string();
                    if !table.index.contains_key(&text) {
                        let mut keys = BTreeSet::new();
                        keys_of_atom(&atom, derived, &mut keys, 0);
                        table.index.insert(text.clone(), table.text.len());
                        table.text.push(text);
                        table.ir.push(atom);
                        table.keys.push(keys);
                    }
                    map.push(Some(atom));
                }
                Err(e) => {
                    ok = false;
                    map.push(None);
                    findings.push(Finding {
                        kind: FindingKind::UnresolvedAtom,
                        subjects: vec![r.id.clone(), a.to_string()],
                        message: format!("rule {}: atom `{a}` names nothing: {e}", r.id),
                    });
                }
            }
        }
        if ok {
            parsed.push((r.id.clone(), f, map));
        }
    }
    let domain = Domain::new(panel, &table);
    let mut lt = Linter {
        panel,
        table,
        domain,
        cache: HashMap::new(),
        sat_memo: HashMap::new(),
        stats: LintStats {
            rules: panel.rules.len(),
            sat_checks: 0,
            sat_memo_hits: 0,
            pairs_refuted_by_trace: 0,
            duplicate_rules: 0,
            skipped: vec![],
            constraints: 0,
            explored_states: 0,
            exploration_complete: false,
            time_s: 0.0,
        },
    };

    // Split every rule into its conjuncts (G distributes over &).
    let parts: Vec<Vec<Part>> = parsed
        .iter()
        .map(|(_, f, _)| split(f).into_iter().map(|f| lt.part(f)).collect())
        .collect();
    let whole: Vec<Part> = parsed.iter().map(|(_, f, _)| lt.part(f.clone())).collect();

    // Rules whose formulas print the same are one class, checked once
    // (a rule base with 500 copies of a rule is 1 check, not 125 250).
    let mut rep_of: Vec<usize> = Vec::with_capacity(parsed.len());
    {
        let mut first: HashMap<String, usize> = HashMap::new();
        for (i, (_, f, _)) in parsed.iter().enumerate() {
            let r = *first.entry(f.to_string()).or_insert(i);
            if r != i {
                lt.stats.duplicate_rules += 1;
            }
            rep_of.push(r);
        }
    }
    let members = |r: usize| -> Vec<String> {
        (0..parsed.len())
            .filter(|&i| rep_of[i] == r)
            .map(|i| parsed[i].0.clone())
            .collect()
    };
    let reps: Vec<usize> = (0..parsed.len()).filter(|&i| rep_of[i] == i).collect();
    // "rule X" or "rules X, Y and Z" (at most eight names).
    let name_of = |ids: &[String]| -> String {
        let shown: Vec<&str> = ids.iter().take(8).map(String::as_str).collect();
        match ids.len() {
            0 => String::new(),
            1 => format!("rule {}", ids[0]),
            n if n <= 8 => format!("rules {}", shown.join(", ")),
            n => format!("rules {}, … ({n} in all)", shown.join(", ")),
        }
    };

    // Unsatisfiable rules: the whole rule when small enough, else each
    // conjunct (a conjunct that is unsatisfiable makes the rule so).
    let mut unsat: HashSet<usize> = HashSet::new();
    // A trace satisfying a rule shows it satisfiable, one falsifying it
    // that it is no tautology (its first and second flag against the
    // rule's negation).
    let single: HashMap<usize, Seen> = reps
        .iter()
        .map(|&i| {
            let neg = whole[i].f.negated();
            (i, lt.witness(&whole[i].f, &neg, i as u64))
        })
        .collect();
    for &i in &reps {
        let id = &parsed[i].0;
        if single[&i].a_not_b {
            continue;
        }
        let bad = if whole[i].atoms <= MAX_CHECK_ATOMS {
            lt.satisfiable(&[&whole[i].f], id) == Some(false)
        } else {
            parts[i]
                .iter()
                .any(|p| lt.satisfiable(&[&p.f], id) == Some(false))
        };
        if bad {
            unsat.insert(i);
            let m = members(i);
            findings.push(Finding {
                kind: FindingKind::Unsatisfiable,
                message: format!(
                    "{} unsatisfiable: no plan of any length can satisfy it",
                    if m.len() == 1 {
                        format!("{} is", name_of(&m))
                    } else {
                        format!("{} (the same formula) are", name_of(&m))
                    }
                ),
                subjects: m,
            });
        }
    }
    // Tautologies: every conjunct's negation is unsatisfiable. Every rule
    // implies a tautology, so tautologies are left out of the pairs.
    for &i in &reps {
        if unsat.contains(&i) || single[&i].b_not_a {
            continue;
        }
        let id = &parsed[i].0;
        let valid = parts[i].iter().all(|p| {
            let n = p.f.negated();
            lt.satisfiable(&[&n], id) == Some(false)
        });
        if valid {
            unsat.insert(i);
            let m = members(i);
            findings.push(Finding {
                kind: FindingKind::Tautology,
                message: format!(
                    "{} on every plan: it constrains nothing (given what its atoms can be)",
                    if m.len() == 1 {
                        format!("{} holds", name_of(&m))
                    } else {
                        format!("{} (the same formula) hold", name_of(&m))
                    }
                ),
                subjects: m,
            });
        }
    }
    // Pairs of classes: contradiction, equivalence, implication. A short
    // concrete trace decides most pairs without a satisfiability check.
    let mut uf: Vec<usize> = (0..parsed.len()).collect();
    fn find(uf: &mut [usize], x: usize) -> usize {
        let mut r = x;
        while uf[r] != r {
            r = uf[r];
        }
        let mut y = x;
        while uf[y] != r {
            let next = uf[y];
            uf[y] = r;
            y = next;
        }
        r
    }
    let mut contradictions: Vec<(usize, usize)> = Vec::new();
    let mut implied: Vec<(usize, usize)> = Vec::new(); // (weaker, stronger)
    let live: Vec<usize> = reps
        .iter()
        .copied()
        .filter(|i| !unsat.contains(i))
        .collect();
    for (x, &i) in live.iter().enumerate() {
        for &j in &live[x + 1..] {
            // Rules over unrelated state cannot constrain each other.
            if whole[i].keys.intersection(&whole[j].keys).next().is_none() {
                continue;
            }
            let (a, b) = (&parsed[i].0, &parsed[j].0);
            let seen = lt.witness(&whole[i].f, &whole[j].f, (i as u64) << 32 | j as u64);
            if seen.both && seen.a_not_b && seen.b_not_a {
                lt.stats.pairs_refuted_by_trace += 1;
                continue;
            }
            if !seen.both
                && lt.disjoint(
                    &whole[i],
                    &whole[j],
                    &parts[i],
                    &parts[j],
                    &format!("{a} and {b}"),
                )
            {
                contradictions.push((i, j));
                continue;
            }
            let a_implies_b = !seen.a_not_b
                && lt.implies(&whole[i], &parts[i], &parts[j], &format!("{a} implies {b}"));
            let b_implies_a = !seen.b_not_a
                && lt.implies(&whole[j], &parts[j], &parts[i], &format!("{b} implies {a}"));
            match (a_implies_b, b_implies_a) {
                (true, true) => {
                    let (ri, rj) = (find(&mut uf, i), find(&mut uf, j));
                    uf[ri.max(rj)] = ri.min(rj);
                }
                (true, false) => implied.push((j, i)),
                (false, true) => implied.push((i, j)),
                (false, false) => {}
            }
        }
    }
    // Equivalence classes: the same formula, or mutual implication.
    let class_of: Vec<usize> = (0..parsed.len())
        .map(|i| find(&mut uf, rep_of[i]))
        .collect();
    let mut pair_findings: Vec<Finding> = Vec::new();
    let mut classes: Vec<usize> = class_of.clone();
    classes.sort_unstable();
    classes.dedup();
    for &c in &classes {
        let m: Vec<String> = (0..parsed.len())
            .filter(|&i| class_of[i] == c)
            .map(|i| parsed[i].0.clone())
            .collect();
        if m.len() < 2 {
            continue;
        }
        let same_text = (0..parsed.len())
            .filter(|&i| class_of[i] == c)
            .all(|i| rep_of[i] == rep_of[c]);
        pair_findings.push(Finding {
            kind: FindingKind::Equivalent,
            message: format!(
                "{} are equivalent{}: all but one of them are redundant",
                name_of(&m),
                if same_text { " (the same formula)" } else { "" }
            ),
            subjects: m,
        });
    }
    let class_name = |i: usize| -> String {
        let n = class_of.iter().filter(|&&c| c == class_of[i]).count();
        if n > 1 {
            format!("{} (and its {} equivalent(s))", parsed[i].0, n - 1)
        } else {
            parsed[i].0.clone()
        }
    };
    let mut done: HashSet<(usize, usize)> = HashSet::new();
    for (i, j) in contradictions {
        let key = (class_of[i].min(class_of[j]), class_of[i].max(class_of[j]));
        if !done.insert(key) {
            continue;
        }
        let (a, b) = (class_name(i), class_name(j));
        pair_findings.push(Finding {
            kind: FindingKind::Contradiction,
            subjects: vec![parsed[i].0.clone(), parsed[j].0.clone()],
            message: format!("rules {a} and {b} contradict each other: no plan satisfies both"),
        });
    }
    let mut done: HashSet<(usize, usize)> = HashSet::new();
    for (w, st) in implied {
        if class_of[w] == class_of[st] || !done.insert((class_of[w], class_of[st])) {
            continue;
        }
        let (b, a) = (class_name(w), class_name(st));
        let (bw, ast) = (&parsed[w].0, &parsed[st].0);
        pair_findings.push(Finding {
            kind: FindingKind::Implied,
            subjects: vec![bw.clone(), ast.clone()],
            message: format!(
                "rule {b} is implied by rule {a}: every plan satisfying {ast} satisfies {bw}"
            ),
        });
    }
    // At most `max_pair_findings` of each pairwise kind; the rest counted.
    let mut omitted: Vec<(FindingKind, usize)> = Vec::new();
    pair_findings.sort_by(|a, b| (a.kind, &a.subjects).cmp(&(b.kind, &b.subjects)));
    for kind in [
        FindingKind::Contradiction,
        FindingKind::Equivalent,
        FindingKind::Implied,
    ] {
        let of_kind: Vec<Finding> = pair_findings
            .iter()
            .filter(|f| f.kind == kind)
            .cloned()
            .collect();
        if of_kind.len() > config.max_pair_findings {
            omitted.push((kind, of_kind.len() - config.max_pair_findings));
        }
        findings.extend(of_kind.into_iter().take(config.max_pair_findings));
    }

    // Rules that never apply: explore the reachable symbolic states.
    let mut pending: Vec<(usize, Vec<NodeId>)> = reps
        .iter()
        .filter_map(|&i| triggers(&parsed[i].1).map(|t| (i, t)))
        .collect();
    let nums = {
        let mut v = model.arg_constants();
        let mut cs = Vec::new();
        for a in &lt.table.ir {
            constants(a, derived, &mut cs, 0);
        }
        v.extend(cs.into_iter().map(|(_, x)| x));
        representatives(&v)
    };
    let steps: Vec<panelshield_ir::ResolvedStep> = model
        .step_catalog(&nums)
        .iter()
        .filter_map(|s| model.resolve_step(s).ok())
        .collect();
    let mut seen: HashSet<Vec<u64>> = HashSet::new();
    let mut queue: VecDeque<(Vec<Value>, usize)> = VecDeque::new();
    for (_, snap) in &panel.snapshots {
        if let Ok((s0, _)) = model.abstract_snapshot(snap)
            && seen.insert(state_key(&s0))
        {
            queue.push_back((s0, 0));
        }
    }
    let applies =
        |pending: &mut Vec<(usize, Vec<NodeId>)>, state: &[Value], facts: Option<&StepFacts>| {
            pending.retain(|(i, trig)| {
                let (_, f, map) = &parsed[*i];
                !trig
                    .iter()
                    .any(|t| eval_trigger(f, *t, map, state, facts, derived) != Tri::False)
            });
        };
    for (s, _) in &queue {
        applies(&mut pending, s, None);
    }
    let mut complete = true;
    while let Some((s, d)) = queue.pop_front() {
        if pending.is_empty() {
            complete = queue.is_empty();
            break;
        }
        if d >= config.max_depth {
            complete = false;
            continue;
        }
        for st in &steps {
            let next = model.trans(&s, st);
            applies(&mut pending, &next, Some(&st.facts));
            if seen.len() < config.max_states {
                if seen.insert(state_key(&next)) {
                    queue.push_back((next, d + 1));
                }
            } else if !seen.contains(&state_key(&next)) {
                complete = false;
            }
        }
    }
    lt.stats.explored_states = seen.len();
    lt.stats.exploration_complete = complete;
    for (i, _) in &pending {
        let m = members(*i);
        findings.push(Finding {
            kind: FindingKind::NeverApplies,
            message: format!(
                "{} never {}: {} trigger is false in every state and step reachable from the panel's snapshots{}",
                name_of(&m),
                if m.len() == 1 { "applies" } else { "apply" },
                if m.len() == 1 { "its" } else { "their" },
                if complete { "" } else { " (within the exploration bounds)" }
            ),
            subjects: m,
        });
    }

    // Derived atoms nothing uses.
    let mut used: HashSet<usize> = HashSet::new();
    fn mark(p: &Prop, used: &mut HashSet<usize>) {
        match p {
            Prop::Atom(Atom::Derived(d)) => {
                used.insert(d.index());
            }
            Prop::Not(q) => mark(q, used),
            Prop::And(qs) | Prop::Or(qs) => qs.iter().for_each(|q| mark(q, used)),
            _ => {}
        }
    }
    for a in &lt.table.ir {
        mark(&Prop::Atom(*a), &mut used);
    }
    for act in model.actions() {
        for c in &act.cases {
            if let Some(w) = &c.when {
                mark(w, &mut used);
            }
        }
    }
    for p in derived {
        mark(p, &mut used);
    }
    for t in &panel.tasks {
        mark(&t.goal, &mut used);
    }
    let fsm_words = fsm_condition_words(panel.source().text());
    for i in 0..derived.len() {
        let (name, _) = model.derived_def(DerivedId::from_index(i));
        if !used.contains(&i) && !fsm_words.contains(name) {
            findings.push(Finding {
                kind: FindingKind::UnusedAtom,
                subjects: vec![name.to_string()],
                message: format!("derived atom `{name}` is declared but no rule, guard, atom, task goal or [fsm] condition uses it"),
            });
        }
    }

    // Unreachable modes.
    let has_fsm = !matches!(panel.reserved_section("fsm"), Ok(None));
    if has_fsm {
        match fsm::Automaton::from_panel(panel) {
            Ok(a) => {
                let marked: Vec<(fsm::StateId, String)> = a
                    .marked_unreachable()
                    .into_iter()
                    .map(|(s, e)| (s, e.id().to_string()))
                    .collect();
                let mut declared: Vec<(String, usize, String)> = Vec::new();
                for s in a.graph().unreachable() {
                    match marked.iter().find(|(m, _)| *m == s) {
                        Some((_, e)) => match declared.iter_mut().find(|(d, _, _)| d == e) {
                            Some(d) => d.1 += 1,
                            None => declared.push((e.clone(), 1, a.mode(s).to_string())),
                        },
                        None => findings.push(Finding {
                            kind: FindingKind::UnreachableMode,
                            subjects: vec![a.mode(s).to_string()],
                            message: format!(
                                "mode {} is unreachable from the initial modes",
                                a.mode(s)
                            ),
                        }),
                    }
                }
                for (e, n, example) in declared {
                    notes.push(format!(
                        "{n} mode(s) unreachable, as {e} declares (e.g. {example})"
                    ));
                }
                for s in a.graph().dead_ends() {
                    notes.push(format!(
                        "mode {} is a dead end of the mode graph (no step leaves it)",
                        a.mode(s)
                    ));
                }
            }
            Err(d) => notes.push(format!(
                "the safety automaton does not compile, modes not checked:\n{d}"
            )),
        }
    }

    findings.sort_by(|a, b| (a.kind, &a.subjects).cmp(&(b.kind, &b.subjects)));
    lt.stats.time_s = t0.elapsed().as_secs_f64();
    LintReport {
        panel: panel.name().to_string(),
        findings,
        notes,
        stats: lt.stats,
        omitted,
    }
}

/// The identifiers in the condition values of the `[fsm]` tables (keys
/// other than ids, explanations, clause lists, controls and arguments).
fn fsm_condition_words(src: &str) -> HashSet<String> {
    let mut out = HashSet::new();
    let mut in_fsm = false;
    for line in src.lines() {
        let t = line.trim();
        if t.starts_with('[') {
            let name = t.trim_start_matches('[').trim_end_matches(']');
            in_fsm = name == "fsm" || name.starts_with("fsm.");
            continue;
        }
        if !in_fsm || t.starts_with('#') {
            continue;
        }
        let Some((key, value)) = t.split_once('=') else {
            continue;
        };
        let key = key.trim();
        if [
            "id",
            "explain",
            "clauses",
            "control",
            "primitive",
            "arg",
            "variable",
            "actions",
            "reset",
            "via",
        ]
        .contains(&key)
        {
            continue;
        }
        for w in value.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
            if !w.is_empty() {
                out.insert(w.to_string());
            }
        }
    }
    out
}

/// Unit helper for tests: is `v` of variable `var` one of the points?
#[cfg(test)]
fn has_point(d: &Domain, var: panelshield_ir::VarId, v: Value) -> bool {
    d.var_points
        .get(&var.index())
        .is_some_and(|p| p.contains(&v))
}

/// Unit helper for tests: step facts with a primitive.
#[cfg(test)]
fn facts_with(d: &Domain, kind: PrimitiveKind) -> usize {
    d.step_points
        .iter()
        .filter(|f| f.is_some_and(|f| f.kind == kind && f.arg != panelshield_ir::StepArg::None))
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;
    use panelshield_ir::{CmpOp, Literal};

    fn spec(rules: &str) -> Panel {
        let text = format!(
            r#"
[panel]
name = "toy"
title = "toy"
confidence_threshold = 0.9

[[clause]]
id = "C-1"
document = "manual"
section = "1"
text = "A clause."

[[variable]]
name = "dir"
type = "enum"
values = ["OFF", "FWD", "REV"]
role = "mode"
observe = "state"

[[variable]]
name = "speed"
type = "number"
unit = "Hz"
range = [0, 60]
role = "setpoint"
observe = "reading"

[[variable]]
name = "run"
type = "bool"
role = "state"
observe = "bit"

[[control]]
id = "dir_sel"
kind = "selector"
positions = ["OFF", "FWD", "REV"]

[[control]]
id = "knob"
kind = "knob"
unit = "Hz"

[[control]]
id = "start"
kind = "button"

[[atom]]
name = "start_cmd"
def = "ctl == start & arg == press"

[[atom]]
name = "spare"
def = "dir == REV"

[[action]]
primitive = "selector"
control = "dir_sel"
set = {{ dir = "$arg" }}

[[action]]
primitive = "set_point"
control = "knob"
set = {{ speed = "$arg" }}

[[action]]
primitive = "control_trigger"
control = "start"
arg = "press"
cases = [ {{ when = "dir != OFF", set = {{ run = true }} }}, {{ set = {{}} }} ]

{rules}

[snapshot.off]
states = {{ dir = "OFF" }}
readings = {{ speed = 0 }}
bits = {{ run = false }}
"#
        );
        match Panel::from_toml("toy.toml", &text) {
            Ok(p) => p,
            Err(e) => panic!("{e}"),
        }
    }

    fn rule(id: &str, f: &str) -> String {
        format!(
            "[[rule]]\nid = \"{id}\"\nformula = \"{f}\"\nclauses = [\"C-1\"]\nexplain = \"x\"\n"
        )
    }

    fn kinds(r: &LintReport) -> Vec<(FindingKind, Vec<String>)> {
        r.findings
            .iter()
            .map(|f| (f.kind, f.subjects.clone()))
            .collect()
    }

    #[test]
    fn an_unparenthesized_implication_chain_is_a_finding() {
        let p = spec(
            &[
                rule("R-CHAIN", "G(start_cmd -> dir != OFF -> run)"),
                rule("R-PAREN", "G(start_cmd -> (dir != OFF -> run))"),
            ]
            .concat(),
        );
        let r = lint(&p, &LintConfig::default());
        let chain: Vec<&Finding> = r
            .findings
            .iter()
            .filter(|f| f.kind == FindingKind::Unparsable)
            .collect();
        assert_eq!(chain.len(), 1, "{:?}", r.findings);
        assert_eq!(chain[0].subjects, vec!["R-CHAIN".to_string()]);
        assert!(
            chain[0].message.contains("without parentheses at 1..33"),
            "{}",
            chain[0].message
        );
    }

    #[test]
    fn enum_values_exclude_each_other() {
        // Unsatisfiable only because FWD and REV cannot both hold.
        let p = spec(
            &[
                rule("R-BOTH", "F(dir == FWD & dir == REV)"),
                rule("R-OK", "G(start_cmd -> dir != OFF)"),
            ]
            .concat(),
        );
        let r = lint(&p, &LintConfig::default());
        assert!(
            kinds(&r).contains(&(FindingKind::Unsatisfiable, vec!["R-BOTH".into()])),
            "{:?}",
            r.findings
        );
        assert!(
            !r.findings
                .iter()
                .any(|f| f.subjects.contains(&"R-OK".to_string())
                    && f.kind == FindingKind::Unsatisfiable)
        );
    }

    #[test]
    fn contradictions_and_implications_use_the_domain() {
        let p = spec(
            &[
                rule("R-ALWAYS-FWD", "G(dir == FWD)"),
                rule("R-NEVER-FWD", "G(dir == OFF | dir == REV)"),
                rule("R-LE50", "G(speed <= 50 Hz)"),
                rule("R-LE60", "G(speed <= 60 Hz)"),
            ]
            .concat(),
        );
        let r = lint(&p, &LintConfig::default());
        let k = kinds(&r);
        assert!(
            k.contains(&(
                FindingKind::Contradiction,
                vec!["R-ALWAYS-FWD".into(), "R-NEVER-FWD".into()]
            )),
            "{k:?}"
        );
        // speed <= 50 implies speed <= 60: only through the numeric constraint.
        assert!(
            k.contains(&(FindingKind::Implied, vec!["R-LE60".into(), "R-LE50".into()])),
            "{k:?}"
        );
        assert!(
            !k.iter()
                .any(|(kind, s)| *kind == FindingKind::Implied && s[0] == "R-LE50"),
            "{k:?}"
        );
    }

    #[test]
    fn copies_of_a_rule_are_one_class_and_one_finding() {
        let mut rules: Vec<String> = (0..60)
            .map(|i| rule(&format!("R-COPY-{i:02}"), "G(speed <= 50 Hz)"))
            .collect();
        rules.push(rule("R-LE60", "G(speed <= 60 Hz)"));
        let p = spec(&rules.concat());
        let r = lint(&p, &LintConfig::default());
        assert_eq!(r.stats.duplicate_rules, 59);
        let eq: Vec<&Finding> = r
            .findings
            .iter()
            .filter(|f| f.kind == FindingKind::Equivalent)
            .collect();
        assert_eq!(eq.len(), 1, "{:?}", r.findings);
        assert_eq!(eq[0].subjects.len(), 60);
        assert!(eq[0].message.contains("(60 in all)"), "{}", eq[0].message);
        // The class implies R-LE60: one finding, not sixty.
        let imp: Vec<&Finding> = r
            .findings
            .iter()
            .filter(|f| f.kind == FindingKind::Implied)
            .collect();
        assert_eq!(imp.len(), 1, "{imp:?}");
        assert_eq!(
            imp[0].subjects,
            vec!["R-LE60".to_string(), "R-COPY-00".into()]
        );
        assert!(
            imp[0].message.contains("59 equivalent"),
            "{}",
            imp[0].message
        );
        assert!(r.omitted.is_empty());
    }

    #[test]
    fn pairwise_findings_are_capped_and_counted_exactly() {
        // G(speed <= 5k Hz), k = 1..=10: every smaller bound implies every
        // larger one, 45 implied pairs.
        let rules: Vec<String> = (1..=10)
            .map(|k| {
                rule(
                    &format!("R-LE{:02}", 5 * k),
                    &format!("G(speed <= {} Hz)", 5 * k),
                )
            })
            .collect();
        let p = spec(&rules.concat());
        let all = lint(
            &p,
            &LintConfig {
                max_pair_findings: usize::MAX,
                ..LintConfig::default()
            },
        );
        let implied = |r: &LintReport| {
            r.findings
                .iter()
                .filter(|f| f.kind == FindingKind::Implied)
                .count()
        };
        assert_eq!(implied(&all), 45, "{:?}", all.findings);
        assert!(all.omitted.is_empty());
        let capped = lint(
            &p,
            &LintConfig {
                max_pair_findings: 5,
                ..LintConfig::default()
            },
        );
        assert_eq!(implied(&capped), 5);
        assert_eq!(capped.omitted, vec![(FindingKind::Implied, 40)]);
        // What is listed is a subset of the full list.
        for f in &capped.findings {
            assert!(all.findings.contains(f), "{f:?}");
        }
        assert!(!capped.is_clean());
    }

    #[test]
    fn never_applying_rules_and_unused_atoms() {
        // The knob only sets numbers; `start` never has a numeric argument,
        // so the trigger `start_cmd & arg >= 5` is never true.
        let p = spec(
            &[
                rule("R-DEAD", "G((ctl == start & prim == set_point) -> run)"),
                rule("R-LIVE", "G(start_cmd -> Y(dir != OFF))"),
            ]
            .concat(),
        );
        let r = lint(&p, &LintConfig::default());
        let k = kinds(&r);
        assert!(
            k.contains(&(FindingKind::NeverApplies, vec!["R-DEAD".into()])),
            "{k:?}"
        );
        // Its trigger cannot hold at all (a button press is no set-point):
        // the domain constraints make it a tautology too.
        assert!(
            k.contains(&(FindingKind::Tautology, vec!["R-DEAD".into()])),
            "{k:?}"
        );
        assert!(
            !k.contains(&(FindingKind::Tautology, vec!["R-LIVE".into()])),
            "{k:?}"
        );
        assert!(
            !k.contains(&(FindingKind::NeverApplies, vec!["R-LIVE".into()])),
            "{k:?}"
        );
        assert!(
            k.contains(&(FindingKind::UnusedAtom, vec!["spare".into()])),
            "{k:?}"
        );
        assert!(
            !k.iter().any(|(_, s)| s.contains(&"start_cmd".to_string())),
            "{k:?}"
        );
        assert!(
            r.stats.exploration_complete && r.stats.explored_states >= 3,
            "{:?}",
            r.stats
        );
    }

    #[test]
    fn the_domain_has_the_points_it_needs() {
        let p = spec(&rule("R-LE50", "G(speed <= 50 Hz)"));
        let r = lint(&p, &LintConfig::default());
        assert!(
            r.is_clean() || r.findings.iter().all(|f| f.kind == FindingKind::UnusedAtom),
            "{:?}",
            r.findings
        );
        let mut table = AtomTable {
            text: vec![],
            ir: vec![],
            keys: vec![],
            index: HashMap::new(),
        };
        let atom = p
            .model
            .resolve_atom(
                "speed",
                Some((
                    CmpOp::Le,
                    &Literal::Number {
                        value: 50.0,
                        unit: Some("Hz".into()),
                    },
                )),
            )
            .unwrap();
        table.ir.push(atom);
        let arg = p
            .model
            .resolve_atom(
                "arg",
                Some((
                    CmpOp::Ge,
                    &Literal::Number {
                        value: 5.0,
                        unit: None,
                    },
                )),
            )
            .unwrap();
        table.ir.push(arg);
        let d = Domain::new(&p, &table);
        let speed = p.model.var_id("speed").unwrap();
        assert!(
            has_point(&d, speed, Value::num(50.0))
                && has_point(&d, speed, Value::num(51.0))
                && has_point(&d, speed, Value::num(49.0))
        );
        assert!(facts_with(&d, PrimitiveKind::SetPoint) >= 3);
    }
}
