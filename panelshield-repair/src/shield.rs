//! The shield: dual verification of a plan's run (TempCheck and AutoCheck).
//!
//! [`Shield::new`] compiles every LTL rule of the panel and its safety
//! automaton once. [`Shield::verify`] builds the run from the snapshot,
//! labels every state with every atom of the rule base, feeds one LTLf
//! monitor per rule and checks every step against the automaton. It always
//! checks the whole rule base; the report lists every violation found,
//! ordered by index, and the earliest one is what repair starts from.

use std::ops::Range;

use panelshield_fsm as fsm;
use panelshield_ir::{
    Ambiguity, Clause, Diagnostic, Diagnostics, LoadError, Panel, Plan, PlanErrors, ResolvedStep,
    RuleSpec, Run, Snapshot, SnapshotErrors, Step, Value,
};
use panelshield_ltl as ltl;
use serde::{Deserialize, Serialize};

/// Which checkers run (the full shield runs both; the bench's ablations
/// switch one off).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShieldConfig {
    /// Run TempCheck (the LTLf rules).
    pub ltl: bool,
    /// Run AutoCheck (the safety automaton).
    pub fsm: bool,
}

impl Default for ShieldConfig {
    fn default() -> ShieldConfig {
        ShieldConfig {
            ltl: true,
            fsm: true,
        }
    }
}

/// Which checker found a violation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tag {
    /// The initial state (ambiguous observation).
    Init,
    /// An LTL rule (TempCheck).
    Ltl,
    /// The safety automaton (AutoCheck).
    Fsm,
    /// Robot reachability.
    Reach,
}

impl Tag {
    /// `init`, `ltl`, `fsm` or `reach`.
    pub fn as_str(self) -> &'static str {
        match self {
            Tag::Init => "init",
            Tag::Ltl => "ltl",
            Tag::Fsm => "fsm",
            Tag::Reach => "reach",
        }
    }
}

impl std::fmt::Display for Tag {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Tag {
    type Err = String;

    fn from_str(s: &str) -> Result<Tag, String> {
        match s {
            "init" => Ok(Tag::Init),
            "ltl" => Ok(Tag::Ltl),
            "fsm" => Ok(Tag::Fsm),
            "reach" => Ok(Tag::Reach),
            other => Err(format!(
                "`{}` is not a checker (init, ltl, fsm, reach)",
                panelshield_ir::text::escape(other)
            )),
        }
    }
}

/// A rule of the rule base as its checker names it: `ltl:R-DIR-OFF`,
/// `fsm:G-ESTOP`. In JSON it is that one string (Ω's `also`, the
/// execution record's broken and pending rules); `Display` escapes the id.
///
/// ```
/// use panelshield_repair::shield::{RuleRef, Tag};
///
/// let r: RuleRef = serde_json::from_str("\"fsm:G-ESTOP\"").unwrap();
/// assert_eq!(r, RuleRef::new(Tag::Fsm, "G-ESTOP"));
/// assert_eq!(serde_json::to_string(&r).unwrap(), "\"fsm:G-ESTOP\"");
/// assert!(serde_json::from_str::<RuleRef>("\"G-ESTOP\"").is_err());
/// ```
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct RuleRef {
    /// The checker whose rule it is.
    pub checker: Tag,
    /// The rule's id (an LTL rule id or an automaton entry id).
    pub id: String,
}

impl RuleRef {
    /// The rule `id` of `checker`.
    pub fn new(checker: Tag, id: impl Into<String>) -> RuleRef {
        RuleRef {
            checker,
            id: id.into(),
        }
    }

    /// `ltl:R-1, fsm:G-2`: rules for a message, ids escaped.
    pub fn list(rules: &[RuleRef]) -> String {
        rules
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl std::fmt::Display for RuleRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}:{}",
            self.checker,
            panelshield_ir::text::escape(&self.id)
        )
    }
}

impl std::str::FromStr for RuleRef {
    type Err = String;

    fn from_str(s: &str) -> Result<RuleRef, String> {
        let (tag, id) = s.split_once(':').ok_or_else(|| {
            format!(
                "`{}` is not `checker:rule`",
                panelshield_ir::text::escape(s)
            )
        })?;
        if id.is_empty() {
            return Err(format!(
                "`{}` names no rule after the checker",
                panelshield_ir::text::escape(s)
            ));
        }
        Ok(RuleRef::new(tag.parse()?, id))
    }
}

impl Serialize for RuleRef {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{}:{}", self.checker, self.id))
    }
}

impl<'de> Deserialize<'de> for RuleRef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<RuleRef, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// The typed cause of a violation, with its sentence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cause {
    /// A stable snake_case code: `ltl_prefix`, `ltl_end`, `ltl_ambiguous`,
    /// `ambiguous_observation`, or an FSM cause kind (`missing_intermediate`,
    /// `interlock_active`, …), or a reach cause.
    pub kind: String,
    /// The human-readable sentence.
    pub sentence: String,
    /// The cause's fields (`via = OFF`, `variable = direction`, …).
    pub fields: std::collections::BTreeMap<String, String>,
}

/// A manual clause cited as support.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Support {
    /// Clause id.
    pub id: String,
    /// Document and section.
    pub source: String,
    /// Clause text.
    pub text: String,
}

impl Support {
    fn of(c: &Clause) -> Support {
        Support {
            id: c.id.clone(),
            source: format!("{}, {}", c.document, c.section),
            text: c.text.clone(),
        }
    }
}

/// One violation found by a checker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Violation {
    /// The checker.
    pub tag: Tag,
    /// The earliest violating index: state i, produced by step i (1-based);
    /// 0 is the initial state.
    pub idx: usize,
    /// The rule id (LTL rule, FSM entry, or `INIT-AMBIGUOUS`).
    pub rule: String,
    /// Why.
    pub cause: Cause,
    /// The clauses behind the rule.
    pub support: Vec<Support>,
    /// For LTL rules: the responsible subformula, printed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub subformula: Option<String>,
    /// For LTL rules: its byte span in the rule's formula text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub subformula_span: Option<Range<usize>>,
    /// For FSM mode violations: the shortest legal mode path as steps, and
    /// whether it ends with step `idx` itself (then the others go before
    /// it; otherwise the path replaces it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub suggestion: Option<(Vec<Step>, bool)>,
}

impl std::fmt::Display for Violation {
    /// `error[ltl:VFD-R3] step 2: <cause sentence>`, names escaped.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let at = if self.idx == 0 {
            "initial state".to_string()
        } else {
            format!("step {}", self.idx)
        };
        write!(
            f,
            "[{}:{}] {at}: {}",
            self.tag,
            panelshield_ir::text::escape(&self.rule),
            panelshield_ir::text::escape(&self.cause.sentence)
        )
    }
}

/// The result of verifying one plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Report {
    /// `true` only when both checks pass on a run with no ambiguity
    /// anywhere a rule looks.
    pub safe: bool,
    /// Every violation, ordered by index (then tag, then rule).
    pub violations: Vec<Violation>,
    /// The initial state's ambiguous observations.
    pub ambiguous: Vec<Ambiguity>,
    /// Steps in the plan.
    pub steps: usize,
    /// The checkers that ran.
    pub config: ShieldConfig,
    /// The robot stage's result when it ran: the waypoints of every step
    /// that mapped and every reach violation (the same ones as in
    /// `violations`, with their targets). Not part of the JSON form (the
    /// `robot plan` command prints it): a report read back has `None`.
    #[cfg(feature = "reach")]
    #[serde(skip)]
    pub reach: Option<panelshield_robot::Mapping>,
}

impl Report {
    /// The earliest violation (the counterexample to repair).
    pub fn earliest(&self) -> Option<&Violation> {
        self.violations.first()
    }
}

impl std::fmt::Display for Report {
    /// `safe (N steps)`, or `rejected (N steps): K violation(s)` and one
    /// line per violation.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.safe {
            return write!(f, "safe ({} steps)", self.steps);
        }
        write!(
            f,
            "rejected ({} steps): {} violation(s)",
            self.steps,
            self.violations.len()
        )?;
        for v in &self.violations {
            write!(f, "\n  {v}")?;
        }
        Ok(())
    }
}

/// Why a plan could not be verified at all (bad input, not a finding).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VerifyError {
    /// The snapshot is malformed.
    #[error("malformed snapshot:\n{0}")]
    Snapshot(SnapshotErrors),
    /// A step is malformed or has no semantics in the model.
    #[error("{0}")]
    Plan(PlanErrors),
    /// The task's goal is not a proposition over the panel.
    #[error("goal: {0}")]
    Goal(panelshield_ir::PropCompileError),
}

/// A checked plan prefix: the symbolic state after it and every rule
/// monitor's position. Cheap to clone; equal keys mean equal futures.
#[derive(Clone, Debug, PartialEq)]
pub struct Prefix {
    /// The symbolic state after the prefix.
    pub state: Vec<Value>,
    monitors: Vec<ltl::MonitorState>,
    dfa: Vec<u32>,
    /// Steps in the prefix.
    pub len: usize,
}

impl Prefix {
    /// Heap bytes of the prefix's vectors (state, monitors, automaton
    /// positions), for a search's byte budget.
    pub(crate) fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.state.capacity() * size_of::<Value>()
            + self.monitors.capacity() * size_of::<ltl::MonitorState>()
            + self.dfa.capacity() * size_of::<u32>()
    }

    /// Automaton positions in the prefix (one per automaton).
    pub(crate) fn dfa_len(&self) -> usize {
        self.dfa.len()
    }

    /// A key that identifies the prefix's future: equal keys accept exactly
    /// the same continuations (the state and every monitor's DFA state).
    pub fn key(&self) -> (Vec<u64>, Vec<u32>) {
        let vals = self
            .state
            .iter()
            .map(|v| match *v {
                Value::Unknown => u64::MAX,
                Value::Bool(b) => u64::from(b),
                Value::Enum(i) => 2 + u64::from(i),
                Value::Num { lo, hi } => lo.to_bits().rotate_left(17) ^ hi.to_bits(),
            })
            .collect();
        (vals, self.dfa.clone())
    }
}

impl Prefix {
    /// A 64-bit fingerprint of the prefix's future (its state, every
    /// monitor's position and its length), salted: the edit search keys
    /// its memo of suffix outcomes by two salts (128 bits). A collision can
    /// only mislead the search's choice, never an approval: every edit Ω
    /// proposes is checked again on the whole plan.
    pub(crate) fn fingerprint(&self, salt: u64) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        salt.hash(&mut h);
        self.len.hash(&mut h);
        for v in &self.state {
            match *v {
                Value::Unknown => 0u8.hash(&mut h),
                Value::Bool(b) => (1u8, b).hash(&mut h),
                Value::Enum(i) => (2u8, i).hash(&mut h),
                Value::Num { lo, hi } => (3u8, lo.to_bits(), hi.to_bits()).hash(&mut h),
            }
        }
        self.monitors.hash(&mut h);
        h.finish()
    }
}

/// A step [`Shield::safe_next_steps`] offers: its index in the catalog and
/// the prefix it leads to.
#[derive(Clone, Debug, PartialEq)]
pub struct NextStep {
    /// Index of the step in the catalog given.
    pub index: usize,
    /// The checked prefix after the step.
    pub prefix: Prefix,
}

/// An observed trajectory's prefix and the rules its last state broke
/// ([`Shield::observe_start`], [`Shield::observe_step`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Observed {
    /// The prefix, always returned (also after a break).
    pub prefix: Prefix,
    /// `(checker, rule or entry id)` of every rule that broke at this state.
    pub broken: Vec<RuleRef>,
}

struct Rule {
    spec: RuleSpec,
    formula: ltl::Formula,
    aut: ltl::Automaton,
    cache: ltl::Cache,
    /// Atom k of the formula is global atom `map[k]`.
    map: Vec<u32>,
}

/// The compiled rule base of one panel.
pub struct Shield {
    panel: Panel,
    rules: Vec<Rule>,
    atoms: Vec<panelshield_ir::Atom>,
    fsm: Option<fsm::Automaton>,
    #[cfg(feature = "reach")]
    robot: Option<(panelshield_robot::Arm, panelshield_robot::Layout)>,
    config: ShieldConfig,
    vals: Vec<ltl::Tri>,
}

impl std::fmt::Debug for Shield {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Shield")
            .field("panel", &self.panel.name())
            .field("rules", &self.rules.len())
            .field("atoms", &self.atoms.len())
            .field("fsm", &self.fsm.is_some())
            .field("config", &self.config)
            .finish()
    }
}

/// The full validation of a panel spec beyond its model (which
/// [`Panel::load`](panelshield_ir::Panel::load) has checked): every LTL
/// rule and the safety automaton compile ([`Shield::new`]), and, with the
/// `reach` feature, the `[layout]` loads when the spec has one (present
/// unless absent: a malformed `layout` entry is reported). Every
/// diagnostic together, in file order, duplicates removed.
///
/// This is what `panelshield spec check` reports and what the Python
/// package requires before it returns a panel: one function, so the two
/// accept the same specs.
pub fn check_spec(panel: &Panel) -> Result<(), Diagnostics> {
    let mut all = Vec::new();
    if let Err(d) = Shield::new(panel.clone()) {
        all.extend(d.0);
    }
    #[cfg(feature = "reach")]
    if !matches!(panel.reserved_section("layout"), Ok(None))
        && let Err(d) = panelshield_robot::Layout::from_panel(panel)
    {
        all.extend(d.0);
    }
    if all.is_empty() {
        return Ok(());
    }
    all.sort_by_key(|d| (d.line, d.column));
    all.dedup();
    Err(Diagnostics(all))
}

/// Why [`Shield::for_arm`] could not build a shield.
#[cfg(feature = "reach")]
#[derive(Clone, Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// The rule base or the safety automaton does not compile.
    #[error("the panel's rule base does not compile:\n{0}")]
    Rules(Diagnostics),
    /// The spec's `[layout]` does not load.
    #[error("the panel's layout does not load:\n{0}")]
    Layout(Diagnostics),
}

#[cfg(feature = "reach")]
impl BuildError {
    /// The diagnostics, whichever stage they come from.
    #[must_use]
    pub fn diagnostics(&self) -> &Diagnostics {
        match self {
            BuildError::Rules(d) | BuildError::Layout(d) => d,
        }
    }
}

/// Load a spec text and validate it fully, reporting every finding of the
/// file in one pass: the model's diagnostics and, when the model itself
/// loaded ([`Panel::from_toml_draft`]), those of the rules, the safety
/// automaton and the layout ([`check_spec`] on the draft) too, in file
/// order. An unknown clause id no longer hides a formula error after it.
pub fn check_spec_text(file: &str, text: &str) -> Result<Panel, Diagnostics> {
    match Panel::from_toml_draft(file, text) {
        Ok(p) => check_spec(&p).map(|()| p),
        Err(draft) => {
            let mut all = draft.diagnostics.0;
            if let Some(p) = draft.panel.as_deref()
                && let Err(d) = check_spec(p)
            {
                all.extend(d.0);
            }
            all.sort_by_key(|d| (d.line, d.column));
            all.dedup();
            Err(Diagnostics(all))
        }
    }
}

/// [`check_spec_text`] of a built-in panel by name or of a spec file by
/// path (as [`Panel::load`] finds it).
pub fn load_checked(name_or_path: &str) -> Result<Panel, LoadError> {
    let (file, text) = panelshield_ir::builtin::read_spec(name_or_path)?;
    check_spec_text(&file, &text).map_err(LoadError::Invalid)
}

impl Shield {
    /// The shield of `panel` as the CLI and the Python package build it:
    /// [`Shield::new`], and the reach stage for an arm of `model`
    /// ([`Shield::with_reach_for`]) when the spec has a `[layout]` (present
    /// unless absent: a malformed `layout` entry is reported, never read
    /// as no layout).
    #[cfg(feature = "reach")]
    pub fn for_arm(panel: Panel, model: panelshield_robot::ArmModel) -> Result<Shield, BuildError> {
        let has_layout = !matches!(panel.reserved_section("layout"), Ok(None));
        let shield = Shield::new(panel).map_err(BuildError::Rules)?;
        if has_layout {
            shield
                .with_reach_for(panelshield_robot::Arm::new(model))
                .map_err(BuildError::Layout)
        } else {
            Ok(shield)
        }
    }

    /// Compile every LTL rule and the safety automaton of `panel` with both
    /// checkers on. Formula and table errors are located in the spec file.
    pub fn new(panel: Panel) -> Result<Shield, Diagnostics> {
        Shield::with_config(panel, ShieldConfig::default())
    }

    /// [`Shield::new`] with a checker configuration (ablations).
    pub fn with_config(panel: Panel, config: ShieldConfig) -> Result<Shield, Diagnostics> {
        let mut diags: Vec<Diagnostic> = Vec::new();
        let mut atoms: Vec<panelshield_ir::Atom> = Vec::new();
        let mut rules = Vec::new();
        let src = panel.source();
        for spec in &panel.rules {
            let base = spec.formula_offset;
            let formula = match ltl::parse(&spec.formula) {
                Ok(f) => f,
                Err(e) => {
                    diags.push(src.diag(
                        base + e.span.start..base + e.span.end,
                        format!("rule {}: {e}", spec.id),
                    ));
                    continue;
                }
            };
            // The grammar reads `a -> b -> c` as `(a -> b) -> c` (flloat);
            // a rule base must not depend on a reader knowing that (the IR's
            // propositions reject the chain too).
            if let Some(chain) = formula.implication_chains().first() {
                diags.push(src.diag(
                    base + chain.start..base + chain.end,
                    format!(
                        "rule {}: `a -> b -> c` without parentheses is ambiguous (LTL reads it as `(a -> b) -> c`); add parentheses",
                        spec.id
                    ),
                ));
                continue;
            }
            let mut map = Vec::with_capacity(formula.atoms().len());
            let mut ok = true;
            for a in formula.atoms() {
                match panel.model.resolve_atom(&a.name, a.comparison()) {
                    Ok(atom) => {
                        let k = match atoms.iter().position(|x| *x == atom) {
                            Some(k) => k,
                            None => {
                                atoms.push(atom);
                                atoms.len() - 1
                            }
                        };
                        map.push(k as u32);
                    }
                    Err(e) => {
                        ok = false;
                        diags.push(src.diag(
                            base + a.span.start..base + a.span.end,
                            format!("rule {}: {e}", spec.id),
                        ));
                    }
                }
            }
            if !ok {
                continue;
            }
            match ltl::Automaton::new(&formula) {
                Ok(aut) => {
                    let cache = aut.create_cache();
                    rules.push(Rule {
                        spec: spec.clone(),
                        formula,
                        aut,
                        cache,
                        map,
                    });
                }
                Err(e) => diags.push(src.diag(
                    base..base + spec.formula.len(),
                    format!("rule {}: {e}", spec.id),
                )),
            }
        }
        // Present unless absent: a malformed `fsm` entry is compiled and
        // reported, never skipped.
        let has_fsm = !matches!(panel.reserved_section("fsm"), Ok(None));
        let fsm = if has_fsm {
            match fsm::Automaton::from_panel(&panel) {
                Ok(a) => Some(a),
                Err(d) => {
                    diags.extend(d.0);
                    None
                }
            }
        } else {
            None
        };
        if !diags.is_empty() {
            diags.sort_by_key(|d| (d.line, d.column));
            return Err(Diagnostics(diags));
        }
        Ok(Shield {
            panel,
            rules,
            atoms,
            fsm,
            #[cfg(feature = "reach")]
            robot: None,
            config,
            vals: Vec::new(),
        })
    }

    /// Add the robot stage: every plan is also mapped to UR3 motion targets
    /// from the spec's `[layout]`, and a target the arm cannot reach (no IK
    /// solution, joint limits, singular configuration, ambiguous selector
    /// position) is a violation with tag `reach`. It solves IK for every
    /// target, so it costs far more than the two checks; the bench's
    /// verifier timings are without it.
    #[cfg(feature = "reach")]
    pub fn with_reach(self) -> Result<Shield, Diagnostics> {
        self.with_reach_for(panelshield_robot::Arm::new(
            panelshield_robot::ArmModel::Ur3,
        ))
    }

    /// [`Shield::with_reach`] for another arm (a UR3e, or other limits or
    /// tool).
    #[cfg(feature = "reach")]
    pub fn with_reach_for(mut self, arm: panelshield_robot::Arm) -> Result<Shield, Diagnostics> {
        let layout = panelshield_robot::Layout::from_panel(&self.panel)?;
        self.robot = Some((arm, layout));
        Ok(self)
    }

    /// A freshly compiled shield with the same panel, checkers and robot
    /// stage (the same arm): the repair loop re-verifies with one before it
    /// calls a plan safe.
    pub fn recompiled(&self) -> Result<Shield, Diagnostics> {
        let fresh = Shield::with_config(self.panel.clone(), self.config)?;
        #[cfg(feature = "reach")]
        if let Some((arm, _)) = &self.robot {
            return fresh.with_reach_for(*arm);
        }
        Ok(fresh)
    }

    /// `true` when the panel has a safety automaton (`[fsm]`) and it runs.
    pub fn checks_fsm(&self) -> bool {
        self.fsm.is_some()
    }

    /// `true` when the robot stage runs (never without the `reach`
    /// feature).
    pub fn checks_reach(&self) -> bool {
        #[cfg(feature = "reach")]
        return self.robot.is_some();
        #[cfg(not(feature = "reach"))]
        false
    }

    /// The numeric constants the rule base's atoms compare with (`arg <= 50`,
    /// `speed_ref >= 5 Hz`), in atom order.
    pub fn constants(&self) -> Vec<f64> {
        self.atoms
            .iter()
            .filter_map(|a| match a {
                panelshield_ir::Atom::ArgNum { rhs, .. }
                | panelshield_ir::Atom::NumCmp { rhs, .. } => Some(*rhs),
                _ => None,
            })
            .collect()
    }

    /// The panel.
    pub fn panel(&self) -> &Panel {
        &self.panel
    }

    /// The checker configuration.
    pub fn config(&self) -> ShieldConfig {
        self.config
    }

    /// The safety automaton, when the panel declares one.
    pub fn automaton(&self) -> Option<&fsm::Automaton> {
        self.fsm.as_ref()
    }

    /// Number of compiled LTL rules.
    pub fn num_rules(&self) -> usize {
        self.rules.len()
    }

    /// The compiled formula of LTL rule `i` (file order).
    pub fn formula(&self, i: usize) -> Option<&ltl::Formula> {
        self.rules.get(i).map(|r| &r.formula)
    }

    /// Abs, then verify: the snapshot must be well formed, the plan must
    /// resolve against the model.
    pub fn verify(&mut self, plan: &Plan, snapshot: &Snapshot) -> Result<Report, VerifyError> {
        let (s0, amb) = self
            .panel
            .model
            .abstract_snapshot(snapshot)
            .map_err(VerifyError::Snapshot)?;
        self.verify_from(&s0, &amb, plan).map_err(VerifyError::Plan)
    }

    /// Verify `plan` from an abstract initial state.
    pub fn verify_from(
        &mut self,
        s0: &[Value],
        ambiguous: &[Ambiguity],
        plan: &Plan,
    ) -> Result<Report, PlanErrors> {
        let run = self.panel.model.simulate(s0, plan)?;
        Ok(self.verify_run(&run, ambiguous))
    }

    /// Label every state of the run with every atom of the rule base.
    fn label(&mut self, run: &Run) {
        let n = self.atoms.len();
        self.vals.clear();
        self.vals.resize(n * run.num_states(), ltl::Tri::Unknown);
        let derived = self.panel.model.derived();
        for i in 0..run.num_states() {
            let (state, facts) = (run.state(i), run.facts(i));
            for (k, a) in self.atoms.iter().enumerate() {
                self.vals[i * n + k] = a.eval(state, facts, derived);
            }
        }
    }

    /// Check a run with every enabled checker; every violation, ordered.
    pub fn verify_run(&mut self, run: &Run, ambiguous: &[Ambiguity]) -> Report {
        let mut violations = Vec::new();
        for a in ambiguous {
            violations.push(Violation {
                tag: Tag::Init,
                idx: 0,
                rule: "INIT-AMBIGUOUS".into(),
                cause: Cause {
                    kind: "ambiguous_observation".into(),
                    sentence: format!(
                        "{a}; an ambiguous observation is a failed check (re-observe the panel)"
                    ),
                    fields: [("variable".to_string(), a.variable.clone())]
                        .into_iter()
                        .collect(),
                },
                support: vec![],
                subformula: None,
                subformula_span: None,
                suggestion: None,
            });
        }
        if self.config.ltl {
            self.label(run);
            let n = self.atoms.len();
            for r in &mut self.rules {
                let mut m = r.aut.monitor(&mut r.cache);
                for i in 0..run.num_states() {
                    m.step_mapped(&self.vals[i * n..(i + 1) * n], &r.map);
                }
                let Ok(rep) = m.finish() else { continue };
                if rep.verdict == ltl::Verdict::Satisfied {
                    continue;
                }
                let idx = rep.earliest_violation.unwrap_or(run.len());
                let kind = rep.kind.map_or("violated", |k| k.as_str());
                // Explain from the reference semantics on this rule's trace
                // (off the hot path: only for rules that fail).
                let trace: Vec<Vec<ltl::Tri>> = (0..run.num_states())
                    .map(|i| {
                        r.map
                            .iter()
                            .map(|&k| self.vals[i * n + k as usize])
                            .collect()
                    })
                    .collect();
                let why = ltl::explain(&r.formula, &trace).ok().flatten();
                let lead = match rep.kind {
                    Some(ltl::ViolationKind::End) => {
                        format!("the plan ends at step {idx} before the rule is satisfied")
                    }
                    Some(ltl::ViolationKind::Ambiguous) => {
                        format!(
                            "the rule cannot be decided at step {idx}: it depends on an ambiguous observation"
                        )
                    }
                    _ => format!("the rule is violated at step {idx}"),
                };
                let sentence = match &why {
                    Some(e) => format!("{} — {}", r.spec.explain, e.cause),
                    None => format!("{} — {lead}", r.spec.explain),
                };
                violations.push(Violation {
                    tag: Tag::Ltl,
                    idx,
                    rule: r.spec.id.clone(),
                    cause: Cause {
                        kind: format!("ltl_{kind}"),
                        sentence,
                        fields: [("formula".to_string(), r.spec.formula.clone())]
                            .into_iter()
                            .collect(),
                    },
                    support: r
                        .spec
                        .clauses
                        .iter()
                        .filter_map(|c| self.panel.model.clause(c))
                        .map(Support::of)
                        .collect(),
                    subformula: why.as_ref().map(|e| e.subformula.clone()),
                    subformula_span: why.map(|e| e.span),
                    suggestion: None,
                });
            }
        }
        if self.config.fsm
            && let Some(a) = &self.fsm
        {
            for v in a.violations(run) {
                let rec = v.to_record();
                let suggestion = a.suggest(run, &v).map(|s| (s.steps.clone(), s.keeps_step));
                violations.push(Violation {
                    tag: Tag::Fsm,
                    idx: rec.index,
                    rule: rec.entry.clone(),
                    cause: Cause {
                        kind: rec.kind.to_string(),
                        sentence: rec.message.clone(),
                        fields: rec.cause.clone(),
                    },
                    support: rec
                        .clauses
                        .iter()
                        .filter_map(|c| self.panel.model.clause(c))
                        .map(Support::of)
                        .collect(),
                    subformula: None,
                    subformula_span: None,
                    suggestion,
                });
            }
        }
        #[cfg(feature = "reach")]
        let mut reach = None;
        #[cfg(feature = "reach")]
        if let Some((arm, layout)) = &self.robot {
            let m = panelshield_robot::map_run(
                arm,
                layout,
                run,
                &panelshield_robot::ReachLimits::default(),
            );
            for v in m.violations.iter().cloned() {
                let kind = serde_json::to_value(&v.cause)
                    .ok()
                    .and_then(|j| j.get("cause").and_then(|c| c.as_str()).map(str::to_string))
                    .unwrap_or_else(|| "unreachable".into());
                violations.push(Violation {
                    tag: Tag::Reach,
                    idx: v.index,
                    rule: format!("REACH-{}", v.target.to_uppercase()),
                    cause: Cause {
                        kind,
                        sentence: v.to_string(),
                        fields: [("target".to_string(), v.target.clone())]
                            .into_iter()
                            .collect(),
                    },
                    support: vec![],
                    subformula: None,
                    subformula_span: None,
                    suggestion: None,
                });
            }
            reach = Some(m);
        }
        violations.sort_by(|a, b| (a.idx, a.tag, &a.rule).cmp(&(b.idx, b.tag, &b.rule)));
        Report {
            safe: violations.is_empty(),
            violations,
            ambiguous: ambiguous.to_vec(),
            steps: run.len(),
            config: self.config,
            #[cfg(feature = "reach")]
            reach,
        }
    }

    /// Start an incremental check at the initial state `s0` (the planners'
    /// search extends it step by step). `None` when s0 is already a bad
    /// prefix for some rule or illegal for the automaton.
    pub fn start(&mut self, s0: &[Value]) -> Option<Prefix> {
        let mut p = Prefix {
            state: s0.to_vec(),
            monitors: Vec::with_capacity(self.rules.len()),
            dfa: Vec::new(),
            len: 0,
        };
        if self.config.fsm
            && let Some(a) = &self.fsm
            && a.unknown_mode(s0).is_some()
        {
            return None;
        }
        if self.config.ltl {
            let n = self.atoms.len();
            self.vals.clear();
            self.vals.resize(n, ltl::Tri::Unknown);
            let derived = self.panel.model.derived();
            for (k, a) in self.atoms.iter().enumerate() {
                self.vals[k] = a.eval(s0, None, derived);
            }
            for r in &mut self.rules {
                let mut m = r.aut.monitor(&mut r.cache);
                if m.step_mapped(&self.vals[..n], &r.map) == ltl::PrefixVerdict::ViolatedForGood {
                    return None;
                }
                p.dfa.push(m.state().as_u32());
                p.monitors.push(m.snapshot());
            }
        }
        Some(p)
    }

    /// Extend a prefix by one resolved step. `None` when the step is illegal
    /// for the automaton or makes some rule's prefix bad (no continuation
    /// can satisfy it any more).
    pub fn extend(&mut self, p: &Prefix, step: &panelshield_ir::ResolvedStep) -> Option<Prefix> {
        let next = self.panel.model.trans(&p.state, step);
        if self.config.fsm
            && let Some(a) = &self.fsm
            && a.check_step(p.len + 1, &p.state, step, &next).is_err()
        {
            return None;
        }
        let mut q = Prefix {
            state: next,
            monitors: Vec::with_capacity(p.monitors.len()),
            dfa: Vec::new(),
            len: p.len + 1,
        };
        if self.config.ltl {
            let n = self.atoms.len();
            self.vals.clear();
            self.vals.resize(n, ltl::Tri::Unknown);
            let derived = self.panel.model.derived();
            for (k, a) in self.atoms.iter().enumerate() {
                self.vals[k] = a.eval(&q.state, Some(&step.facts), derived);
            }
            for (r, st) in self.rules.iter_mut().zip(&p.monitors) {
                let mut m = r.aut.monitor(&mut r.cache);
                m.restore(*st);
                if m.step_mapped(&self.vals[..n], &r.map) == ltl::PrefixVerdict::ViolatedForGood {
                    return None;
                }
                q.dfa.push(m.state().as_u32());
                q.monitors.push(m.snapshot());
            }
        }
        Some(q)
    }

    /// The steps worth offering a planner: every step of
    /// [`Model::step_catalog`](panelshield_ir::Model::step_catalog) that the
    /// model resolves, except `observe`, with the rule base's and the
    /// model's constants as set-points and waits, and, given a goal, its
    /// numbers and the midpoint of each pair of neighbours (a value
    /// strictly inside a band such as `5 <= x <= 15`). The catalog the
    /// symbolic planner searches, and [`Shield::safe_next_steps`] filters.
    pub fn step_catalog(&self, goal: Option<&panelshield_ir::Prop>) -> Vec<ResolvedStep> {
        fn walk(p: &panelshield_ir::Prop, out: &mut Vec<f64>) {
            use panelshield_ir::{Atom, Prop};
            match p {
                Prop::Atom(Atom::NumCmp { rhs, .. } | Atom::ArgNum { rhs, .. }) => out.push(*rhs),
                Prop::Not(q) => walk(q, out),
                Prop::And(qs) | Prop::Or(qs) => qs.iter().for_each(|q| walk(q, out)),
                _ => {}
            }
        }
        let mut goal_nums = Vec::new();
        if let Some(g) = goal {
            walk(g, &mut goal_nums);
        }
        goal_nums.sort_by(f64::total_cmp);
        goal_nums.dedup();
        let model = &self.panel.model;
        let mut numbers = model.arg_constants();
        numbers.extend(self.constants());
        numbers.extend(goal_nums.iter().copied());
        for w in goal_nums.windows(2) {
            numbers.push((w[0] + w[1]) / 2.0);
        }
        numbers.sort_by(f64::total_cmp);
        numbers.dedup();
        model
            .step_catalog(&numbers)
            .into_iter()
            .filter(|s| !matches!(s, Step::Observe { .. }))
            .filter_map(|s| model.resolve_step(&s).ok())
            .collect()
    }

    /// Every step of `catalog` (say [`Shield::step_catalog`]) that may come
    /// next after the checked prefix `p`: the safety automaton allows it,
    /// and no rule's monitor reaches a bad prefix with it, so each rule can
    /// still be satisfied by some continuation. Incremental: one
    /// [`Shield::extend`] per step from `p`'s monitor positions and the
    /// rules' cached automata, nothing verified from scratch. Each step
    /// comes with its prefix, to extend further (a step-wise decoder offers
    /// these, and extends with the one chosen).
    ///
    /// A step offered here is not approved: whether all rules can be
    /// satisfied *together*, and the goal reached, is the search's and the
    /// full verification's, which a plan built from these steps still
    /// passes through.
    pub fn safe_next_steps(&mut self, p: &Prefix, catalog: &[ResolvedStep]) -> Vec<NextStep> {
        catalog
            .iter()
            .enumerate()
            .filter_map(|(index, step)| {
                self.extend(p, step)
                    .map(|prefix| NextStep { index, prefix })
            })
            .collect()
    }

    /// `true` when every rule is satisfied if the plan ended at this prefix.
    pub fn accepts(&mut self, p: &Prefix) -> bool {
        if !self.config.ltl {
            return true;
        }
        self.rules.iter_mut().zip(&p.monitors).all(|(r, st)| {
            let mut m = r.aut.monitor(&mut r.cache);
            m.restore(*st);
            m.value_if_ended() == Some(ltl::Tri::True)
        })
    }

    /// Start checking a trajectory that was *observed* (or measured on a
    /// device), not predicted: like [`Shield::start`], but the prefix is
    /// always returned, with every rule the initial state already breaks
    /// (the runtime gate and the executor's judge use it).
    pub fn observe_start(&mut self, s0: &[Value]) -> Observed {
        let mut p = Prefix {
            state: s0.to_vec(),
            monitors: Vec::with_capacity(self.rules.len()),
            dfa: Vec::new(),
            len: 0,
        };
        let mut broken = Vec::new();
        if self.config.fsm
            && let Some(a) = &self.fsm
            && a.unknown_mode(s0).is_some()
        {
            broken.push(RuleRef::new(Tag::Fsm, "UNKNOWN-MODE"));
        }
        if self.config.ltl {
            self.label_one(s0, None);
            let n = self.atoms.len();
            for r in &mut self.rules {
                let mut m = r.aut.monitor(&mut r.cache);
                if m.step_mapped(&self.vals[..n], &r.map) == ltl::PrefixVerdict::ViolatedForGood {
                    broken.push(RuleRef::new(Tag::Ltl, r.spec.id.clone()));
                }
                p.dfa.push(m.state().as_u32());
                p.monitors.push(m.snapshot());
            }
        }
        Observed { prefix: p, broken }
    }

    /// Extend an observed trajectory by one step and the state the device
    /// was *observed* in after it. The automaton judges the step where it was
    /// really taken: its forbids, guards and intermediates from the observed
    /// pre-state `p.state`, with the successor the model predicts from there
    /// (a change the device makes on its own — a trip, a ramp — is the
    /// world's, not the plan's); every LTL monitor is fed the observed
    /// successor `next`. `broken` lists the rules whose prefix became bad at
    /// this step (a rule already broken earlier is not listed again).
    pub fn observe_step(
        &mut self,
        p: &Prefix,
        step: &panelshield_ir::ResolvedStep,
        next: &[Value],
    ) -> Observed {
        let mut broken = Vec::new();
        if self.config.fsm
            && let Some(a) = &self.fsm
        {
            let predicted = self.panel.model.trans(&p.state, step);
            if let Err(v) = a.check_step(p.len + 1, &p.state, step, &predicted) {
                broken.push(RuleRef::new(Tag::Fsm, v.to_record().entry));
            }
        }
        let mut q = Prefix {
            state: next.to_vec(),
            monitors: Vec::with_capacity(p.monitors.len()),
            dfa: Vec::new(),
            len: p.len + 1,
        };
        if self.config.ltl {
            self.label_one(next, Some(&step.facts));
            let n = self.atoms.len();
            for (r, st) in self.rules.iter_mut().zip(&p.monitors) {
                let mut m = r.aut.monitor(&mut r.cache);
                m.restore(*st);
                let was_dead = m.verdict() == Some(ltl::PrefixVerdict::ViolatedForGood);
                if m.step_mapped(&self.vals[..n], &r.map) == ltl::PrefixVerdict::ViolatedForGood
                    && !was_dead
                {
                    broken.push(RuleRef::new(Tag::Ltl, r.spec.id.clone()));
                }
                q.dfa.push(m.state().as_u32());
                q.monitors.push(m.snapshot());
            }
        }
        Observed { prefix: q, broken }
    }

    /// The LTL rules that are not satisfied if the trajectory ended at this
    /// prefix (pending obligations such as "release JOG within two steps"),
    /// in file order; empty exactly when [`Shield::accepts`] holds.
    pub fn unsatisfied_at_end(&mut self, p: &Prefix) -> Vec<String> {
        if !self.config.ltl {
            return Vec::new();
        }
        self.rules
            .iter_mut()
            .zip(&p.monitors)
            .filter_map(|(r, st)| {
                let mut m = r.aut.monitor(&mut r.cache);
                m.restore(*st);
                (m.value_if_ended() != Some(ltl::Tri::True)).then(|| r.spec.id.clone())
            })
            .collect()
    }

    fn label_one(&mut self, state: &[Value], facts: Option<&panelshield_ir::StepFacts>) {
        let n = self.atoms.len();
        self.vals.clear();
        self.vals.resize(n, ltl::Tri::Unknown);
        let derived = self.panel.model.derived();
        for (k, a) in self.atoms.iter().enumerate() {
            self.vals[k] = a.eval(state, facts, derived);
        }
    }

    /// The earliest violation index of a run, or `None` when it is safe —
    /// the fast path the edit search and the planners use (no report).
    pub fn earliest_index(&mut self, run: &Run, ambiguous: bool) -> Option<usize> {
        if ambiguous {
            return Some(0);
        }
        let mut best: Option<usize> = None;
        if self.config.fsm
            && let Some(a) = &self.fsm
            && let Err(v) = a.check(run)
        {
            best = Some(v.index);
        }
        // Only a reach violation before the best index so far can improve
        // it: the robot stage maps no further than it needs to decide that.
        #[cfg(feature = "reach")]
        if let Some((arm, layout)) = &self.robot
            && let Some(v) = panelshield_robot::first_violation(
                arm,
                layout,
                run,
                &panelshield_robot::ReachLimits::default(),
                best.unwrap_or(usize::MAX),
            )
        {
            best = Some(v.index);
        }
        if self.config.ltl {
            self.label(run);
            let n = self.atoms.len();
            for r in &mut self.rules {
                // Only states before the best index so far can improve it.
                let limit = best.map_or(run.num_states(), |b| b.min(run.num_states()));
                let mut m = r.aut.monitor(&mut r.cache);
                for i in 0..limit {
                    m.step_mapped(&self.vals[i * n..(i + 1) * n], &r.map);
                }
                let complete = limit == run.num_states();
                let dead = m.verdict() == Some(ltl::PrefixVerdict::ViolatedForGood);
                if (complete || dead)
                    && let Ok(rep) = m.finish()
                    && rep.verdict != ltl::Verdict::Satisfied
                {
                    let i = rep.earliest_violation.unwrap_or(run.len());
                    best = Some(best.map_or(i, |b| b.min(i)));
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod check_spec_tests {
    use super::*;

    fn vfd_text() -> &'static str {
        panelshield_ir::builtin::source("vfd").expect("built-in vfd")
    }

    fn panel(text: &str) -> Panel {
        Panel::from_toml("vfd.toml", text).expect("the model loads")
    }

    #[test]
    fn a_builtin_spec_passes() {
        for name in panelshield_ir::builtin::NAMES {
            let p = Panel::builtin(name).expect("built-in");
            assert_eq!(check_spec(&p), Ok(()), "{name}");
        }
    }

    #[test]
    fn a_rule_that_does_not_compile_is_reported_at_its_line() {
        let text = vfd_text().replacen(
            "formula = \"G(Y(direction == FWD)",
            "formula = \"G(nosuch_atom) & G(Y(direction == FWD)",
            1,
        );
        assert_ne!(text, vfd_text(), "the rule text changed; update this test");
        let d = check_spec(&panel(&text)).expect_err("a rule does not compile");
        assert_eq!(d.0.len(), 1, "{d}");
        assert!(d.to_string().contains("nosuch_atom"), "{d}");
    }

    #[cfg(feature = "reach")]
    #[test]
    fn the_layout_is_checked_too_and_all_findings_come_in_file_order() {
        let bad_layout = "power_lamp = { at = [0.03, 0.18, 0.010], nosuch_key = 1 }";
        let text = vfd_text()
            .replacen("power_lamp = { at = [0.03, 0.18, 0.010] }", bad_layout, 1)
            .replacen(
                "formula = \"G(Y(direction == FWD)",
                "formula = \"G(nosuch_atom) & G(Y(direction == FWD)",
                1,
            );
        let p = panel(&text);
        assert!(Shield::new(p.clone()).is_err());
        let d = check_spec(&p).expect_err("two findings");
        assert_eq!(d.0.len(), 2, "{d}");
        // The layout comes before the rules in the file.
        assert!(d.0[0].line < d.0[1].line, "{d}");
        assert!(d.0[1].to_string().contains("nosuch_atom"), "{d}");
    }
}
