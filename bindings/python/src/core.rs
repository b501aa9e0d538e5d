//! The one place that calls the PanelShield crates.
//!
//! Everything here is plain Rust — no Python types — so that a change of a
//! crate's API is adapted here and nowhere else. The Python classes in the
//! other modules only convert arguments and results.

use std::sync::Mutex;

use panelshield_ir::{Diagnostics, Panel, Plan, PlanErrors, Snapshot};
use panelshield_ltl::{self as ltl, Formula, Tri};
use panelshield_repair::VerifyDocument;
use panelshield_repair::edit::Edit;
use panelshield_repair::planner::{Planner, PlannerError};
use panelshield_repair::repair_loop::{
    self, FeedbackMode, LoopConfig, Outcome, RepairMode, RepairTask,
};
use panelshield_repair::shield::{Shield, VerifyError};
use panelshield_robot as robot;

/// Why a call failed: each variant becomes one Python exception type.
#[derive(Debug)]
pub enum Error {
    /// A panel spec with diagnostics (`SpecError`).
    Spec(Diagnostics),
    /// A spec file that cannot be read (`FileNotFoundError`/`OSError`).
    Io(String, std::io::Error),
    /// A malformed plan document (`PlanError`): message, JSON line, column.
    PlanParse(String, usize, usize),
    /// Steps the model has no semantics for (`PlanError`).
    PlanSteps(PlanErrors),
    /// A malformed snapshot or unknown snapshot name (`SnapshotError`).
    Snapshot(Vec<String>),
    /// An LTL formula that does not parse or compile (`LtlError`).
    Ltl {
        /// The formula text.
        formula: String,
        /// What is wrong.
        message: String,
        /// Byte span in the formula.
        span: (usize, usize),
    },
    /// A malformed trace or valuation (`TraceError`).
    Trace(String),
    /// A trace step whose names do not map to the formula's atoms
    /// (`TraceError`).
    Column(ltl::ColumnError),
    /// Bad kinematics input (`RobotError`).
    Robot(String),
    /// A planner that cannot be built (`PlannerError`).
    Planner(String),
    /// No goal: the instruction matches no task template, only part of
    /// one, or several with different goals (`GoalError`).
    Goal(String),
    /// Any other bad argument (`PanelShieldError`).
    Usage(String),
}

/// Result of this module.
pub type Result<T> = std::result::Result<T, Error>;

// ---------------------------------------------------------------- panels

/// The names of the built-in panels.
pub fn builtin_names() -> Vec<&'static str> {
    panelshield_ir::builtin::NAMES.to_vec()
}

/// A built-in panel by name.
pub fn panel_builtin(name: &str) -> Result<Panel> {
    let src = panelshield_ir::builtin::source(name).ok_or_else(|| {
        Error::Usage(format!(
            "unknown built-in panel `{name}`; the built-in panels are {}",
            builtin_names().join(", ")
        ))
    })?;
    panel_from_toml(&panelshield_ir::builtin::file_name(name), src)
}

/// A panel from a TOML file.
pub fn panel_from_file(path: &str) -> Result<Panel> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io(path.to_string(), e))?;
    panel_from_toml(path, &text)
}

/// A panel from TOML text; `file` names it in diagnostics. Validated as
/// `panelshield spec check` does ([`panelshield_repair::check_spec_text`]:
/// the model, every rule, the automaton and the layout, all diagnostics of
/// the file together in file order).
pub fn panel_from_toml(file: &str, text: &str) -> Result<Panel> {
    panelshield_repair::check_spec_text(file, text).map_err(Error::Spec)
}

/// A snapshot of the panel by name; an unknown name lists the known ones.
pub fn named_snapshot(panel: &Panel, name: &str) -> Result<Snapshot> {
    panel.snapshot(name).cloned().ok_or_else(|| {
        let names: Vec<&str> = panel.snapshots.iter().map(|(n, _)| n.as_str()).collect();
        Error::Snapshot(vec![format!(
            "panel `{}` has no snapshot `{name}`; its snapshots are {}",
            panel.name(),
            names.join(", ")
        )])
    })
}

/// The controls of a panel as JSON objects (the variable an indicator
/// shows by name).
pub fn controls_json(panel: &Panel) -> Vec<serde_json::Value> {
    let m = &panel.model;
    m.controls()
        .iter()
        .map(|c| {
            serde_json::json!({
                "id": c.id,
                "kind": c.kind,
                "label": c.label,
                "positions": c.positions,
                "unit": c.unit,
                "shows": c.shows.map(|v| m.var(v).name.clone()),
                "description": c.description,
            })
        })
        .collect()
}

/// The LTL rules of a panel as JSON objects.
pub fn rules_json(panel: &Panel) -> Vec<serde_json::Value> {
    panel
        .rules
        .iter()
        .map(|r| {
            serde_json::json!({
                "id": r.id,
                "formula": r.formula,
                "clauses": r.clauses,
                "explain": r.explain,
            })
        })
        .collect()
}

/// The manual clauses of a panel as JSON objects.
pub fn clauses_json(panel: &Panel) -> Vec<serde_json::Value> {
    panel
        .model
        .clauses()
        .iter()
        .map(|c| serde_json::to_value(c).unwrap_or_default())
        .collect()
}

/// The task templates of a panel as JSON objects.
pub fn tasks_json(panel: &Panel) -> Vec<serde_json::Value> {
    panel
        .tasks
        .iter()
        .map(|t| {
            serde_json::json!({
                "id": t.id,
                "phrases": t.phrases,
                "goal": t.goal_text,
                "description": t.description,
            })
        })
        .collect()
}

// ---------------------------------------------------------------- plans and snapshots

/// A plan from parsed JSON (dicts and lists).
pub fn plan_from_value(v: serde_json::Value) -> Result<Plan> {
    Plan::from_value(v).map_err(|e| Error::PlanParse(format!("plan: {}", e.message), 0, 0))
}

/// A plan from JSON text.
pub fn plan_from_json(text: &str) -> Result<Plan> {
    Plan::from_json(text).map_err(|e| Error::PlanParse(e.to_string(), e.line, e.column))
}

/// A plan's JSON value.
pub fn plan_to_value(plan: &Plan) -> serde_json::Value {
    serde_json::to_value(plan).unwrap_or_default()
}

/// Apply an edit (Ω's `edit.edit`, as JSON) to a plan.
pub fn apply_edit(plan: &Plan, edit: serde_json::Value) -> Result<Plan> {
    let e: Edit = serde_json::from_value(edit)
        .map_err(|e| Error::Usage(format!("not an edit of Ω's schema: {e}")))?;
    e.apply(plan).ok_or_else(|| {
        Error::Usage(format!(
            "the edit `{}` refers to a position outside the plan of {} steps",
            e.describe(plan),
            plan.len()
        ))
    })
}

/// A snapshot from parsed JSON.
pub fn snapshot_from_value(v: serde_json::Value) -> Result<Snapshot> {
    serde_json::from_value(v).map_err(|e| Error::Snapshot(vec![format!("snapshot: {e}")]))
}

/// A snapshot from JSON text.
pub fn snapshot_from_json(text: &str) -> Result<Snapshot> {
    Snapshot::from_json(text).map_err(|e| Error::Snapshot(vec![e.to_string()]))
}

/// A snapshot's JSON value.
pub fn snapshot_to_value(s: &Snapshot) -> serde_json::Value {
    serde_json::to_value(s).unwrap_or_default()
}

/// The JSON Schema of the plan format.
pub fn plan_schema() -> serde_json::Value {
    panelshield_ir::plan_json_schema()
}

// ---------------------------------------------------------------- the shield

/// An arm model by name (`ur3`, `ur3e`).
pub fn parse_model(name: &str) -> Result<robot::ArmModel> {
    name.parse()
        .map_err(|e: robot::UnknownArmModel| Error::Robot(format!("model: {e}")))
}

/// Compile the shield of a panel: every rule, the automaton and — when the
/// spec has a `[layout]` and an arm is given — the reach stage (as the
/// CLI's `verify` does).
fn compile(panel: Panel, reach: Option<robot::ArmModel>) -> Result<Shield> {
    match reach {
        Some(model) => {
            Shield::for_arm(panel, model).map_err(|e| Error::Spec(e.diagnostics().clone()))
        }
        None => Shield::new(panel).map_err(Error::Spec),
    }
}

/// A compiled shield shared by threads: a pool of compiled shields (one is
/// compiled per thread that finds the pool empty), so that concurrent
/// verifications on one Python object run in parallel.
pub struct ShieldPool {
    panel: Panel,
    reach: Option<robot::ArmModel>,
    checks_reach: bool,
    checks_fsm: bool,
    num_rules: usize,
    pool: Mutex<Vec<Shield>>,
}

impl ShieldPool {
    /// Compile the shield (spec errors are `Error::Spec`).
    pub fn new(panel: Panel, reach: Option<robot::ArmModel>) -> Result<ShieldPool> {
        let shield = compile(panel.clone(), reach)?;
        Ok(ShieldPool {
            checks_reach: shield.checks_reach(),
            checks_fsm: shield.checks_fsm(),
            num_rules: shield.num_rules(),
            panel,
            reach,
            pool: Mutex::new(vec![shield]),
        })
    }

    /// The panel.
    pub fn panel(&self) -> &Panel {
        &self.panel
    }

    /// Whether the reach stage runs.
    pub fn checks_reach(&self) -> bool {
        self.checks_reach
    }

    /// Whether the panel has a safety automaton.
    pub fn checks_fsm(&self) -> bool {
        self.checks_fsm
    }

    /// Number of LTL rules.
    pub fn num_rules(&self) -> usize {
        self.num_rules
    }

    /// The arm of the reach stage, when it runs.
    pub fn reach(&self) -> Option<robot::ArmModel> {
        self.reach.filter(|_| self.checks_reach)
    }

    fn take(&self) -> Result<Shield> {
        let popped = self.pool.lock().ok().and_then(|mut p| p.pop());
        match popped {
            Some(s) => Ok(s),
            None => compile(self.panel.clone(), self.reach),
        }
    }

    fn give_back(&self, s: Shield) {
        if let Ok(mut p) = self.pool.lock() {
            p.push(s);
        }
    }

    /// Abs, both checks (and reach), and Ω for the earliest violation: the
    /// document of `panelshield verify --format json`, with `state` unset
    /// (the caller names the snapshot).
    pub fn verify(&self, plan: &Plan, snapshot: &Snapshot) -> Result<VerifyDocument> {
        let mut shield = self.take()?;
        // One call: the report and Ω from the same inputs.
        let out = shield
            .check(plan, snapshot)
            .map(|checked| VerifyDocument::new(&shield, checked))
            .map_err(verify_error);
        self.give_back(shield);
        out
    }
}

fn verify_error(e: VerifyError) -> Error {
    match e {
        VerifyError::Snapshot(s) => Error::Snapshot(s.0),
        VerifyError::Plan(p) => Error::PlanSteps(p),
        other => Error::Usage(other.to_string()),
    }
}

/// The labeled run of a plan: the text of every atom of the rule base
/// (first occurrence order), and one row of values per state (T + 1) —
/// the trace the LTL rules are checked on.
pub fn labeled_run(
    panel: &Panel,
    plan: &Plan,
    snapshot: &Snapshot,
) -> Result<(Vec<String>, Vec<Vec<Tri>>)> {
    let model = &panel.model;
    let (s0, _) = model
        .abstract_snapshot(snapshot)
        .map_err(|e| Error::Snapshot(e.0))?;
    let run = model.simulate(&s0, plan).map_err(Error::PlanSteps)?;
    let mut names: Vec<String> = Vec::new();
    let mut atoms = Vec::new();
    for r in &panel.rules {
        let f = parse_formula(&r.formula)?;
        for a in f.atoms() {
            let text = a.to_string();
            if names.contains(&text) {
                continue;
            }
            let atom = model
                .resolve_atom(&a.name, a.comparison())
                .map_err(|e| Error::Usage(format!("rule {}: {e}", r.id)))?;
            names.push(text);
            atoms.push(atom);
        }
    }
    let derived = model.derived();
    let rows = (0..run.num_states())
        .map(|i| {
            atoms
                .iter()
                .map(|a| a.eval(run.state(i), run.facts(i), derived))
                .collect()
        })
        .collect();
    Ok((names, rows))
}

/// Any serializable value as JSON.
pub fn to_value<T: serde::Serialize>(t: &T) -> serde_json::Value {
    serde_json::to_value(t).unwrap_or_default()
}

// ---------------------------------------------------------------- repair

/// The built-in planners by name: `symbolic`, `openai`.
pub fn builtin_planner(name: &str) -> Result<Box<dyn Planner + Send>> {
    match name {
        "symbolic" => Ok(Box::new(panelshield_planner::SymbolicPlanner::new())),
        "openai" => Ok(Box::new(
            panelshield_planner::openai::OpenAiPlanner::from_env()
                .map_err(|e| Error::Planner(e.to_string()))?,
        )),
        other => Err(Error::Planner(format!(
            "unknown planner `{other}`; expected \"symbolic\", \"openai\" or a callable"
        ))),
    }
}

/// What `repair` is asked to do.
pub struct RepairArgs {
    /// The operator's instruction (may be empty when a goal is given).
    pub instruction: String,
    /// The goal proposition.
    pub goal: Option<String>,
    /// The snapshot.
    pub snapshot: Snapshot,
    /// A plan to start from.
    pub plan: Option<Plan>,
    /// Most planner calls.
    pub max_iters: usize,
    /// `counterexample` (Ω) or `verdict` (the post-hoc judge baseline).
    pub feedback: String,
    /// `llm` (the planner writes every repair) or `edit` (shield-verified
    /// edits applied by the loop), as the CLI's `--repair`.
    pub repair: String,
    /// The arm of the reach stage (when the panel has a `[layout]`).
    pub reach: Option<robot::ArmModel>,
}

/// Check the arguments of `repair` before any planner runs: the goal
/// (explicit, or grounded from the instruction, as the CLI does), the
/// budget, the feedback mode.
pub fn repair_config(panel: &Panel, a: &RepairArgs) -> Result<(Option<String>, LoopConfig)> {
    if a.max_iters == 0 {
        return Err(Error::Usage("max_iters must be at least 1".into()));
    }
    let feedback = match a.feedback.as_str() {
        "counterexample" => FeedbackMode::Counterexample,
        "verdict" => FeedbackMode::Verdict,
        other => {
            return Err(Error::Usage(format!(
                "unknown feedback `{other}`; expected \"counterexample\" or \"verdict\""
            )));
        }
    };
    let repair = RepairMode::from_name(&a.repair).ok_or_else(|| {
        Error::Usage(format!(
            "unknown repair `{}`; expected \"llm\" or \"edit\"",
            a.repair
        ))
    })?;
    let goal = match &a.goal {
        Some(g) => {
            panel
                .parse_prop(g)
                .map_err(|e| Error::Usage(format!("goal: {e}")))?;
            Some(g.clone())
        }
        // Without a goal the loop cannot tell when the task is done (any
        // safe plan would pass), so an instruction the grounding stage
        // cannot ground is an error whatever the planner, as on the
        // command line.
        None => Some(grounded_goal(panel, &a.snapshot, &a.instruction)?),
    };
    Ok((
        goal,
        LoopConfig {
            max_iters: a.max_iters,
            feedback,
            repair,
            ..LoopConfig::default()
        },
    ))
}

/// Run the closed loop with any planner.
pub fn repair(
    panel: &Panel,
    a: RepairArgs,
    goal: Option<String>,
    config: &LoopConfig,
    planner: &mut dyn Planner,
) -> Result<Outcome> {
    let mut shield = compile(panel.clone(), a.reach)?;
    let task = RepairTask {
        instruction: a.instruction,
        goal,
        snapshot: a.snapshot,
        initial_plan: a.plan,
    };
    repair_loop::run(&mut shield, planner, &task, config).map_err(verify_error)
}

/// The planner error for a reply that is not a plan.
pub fn malformed(raw: String, error: String) -> PlannerError {
    PlannerError::Malformed { raw, error }
}

/// The planner error that ends the loop because the planner has nothing
/// (more) to propose (a Python planner returned `None`).
pub fn exhausted(why: String) -> PlannerError {
    PlannerError::Exhausted(why)
}

/// The planner's own failure (an exception in a Python planner): recorded
/// and ends the loop, distinct from a malformed reply.
pub fn planner_failed(why: String) -> PlannerError {
    PlannerError::Other(why)
}

// ---------------------------------------------------------------- LTL

/// One step of a trace as given by the caller.
pub enum TraceStep {
    /// The names of the atoms true at the step; every other atom is false.
    True(Vec<String>),
    /// A value for every atom (`None` = unknown).
    Values(Vec<(String, Option<bool>)>),
}

/// Parse a formula, with the syntax error as `Error::Ltl`.
pub fn parse_formula(text: &str) -> Result<Formula> {
    ltl::parse(text).map_err(|e| Error::Ltl {
        formula: text.to_string(),
        message: e.message.clone(),
        span: (e.span.start, e.span.end),
    })
}

/// The atom names of a formula, in atom-table order.
pub fn atom_names(f: &Formula) -> Vec<String> {
    f.atoms().iter().map(|a| a.to_string()).collect()
}

/// One valuation row in atom order, by the one rule the CLI's `ltl check`
/// follows too ([`ltl::TraceColumns`]): atoms named in a list are true
/// and the others false; a dict must give every atom a value; an atom
/// given twice is an error; a name the formula does not have is an error
/// unless `allow_extra`.
pub fn valuation(f: &Formula, i: usize, step: &TraceStep, allow_extra: bool) -> Result<Vec<Tri>> {
    let extra = if allow_extra {
        ltl::ExtraNames::Ignore
    } else {
        ltl::ExtraNames::Reject
    };
    let mut columns = ltl::TraceColumns::new(f, extra);
    let row = match step {
        TraceStep::True(names) => columns.listed(i, names.iter().map(String::as_str)),
        TraceStep::Values(pairs) => columns.valued(
            i,
            pairs
                .iter()
                .map(|(n, v)| (n.as_str(), v.map_or(Tri::Unknown, Tri::from))),
        ),
    };
    row.map_err(Error::Column)
}

/// The outcome of checking a formula on a trace.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LtlOutcome {
    /// `satisfied`, `violated` or `unknown`.
    pub verdict: &'static str,
    /// The earliest violation index.
    pub earliest_violation: Option<usize>,
    /// `prefix`, `end` or `ambiguous`.
    pub kind: Option<&'static str>,
    /// The responsible subformula, printed.
    pub subformula: Option<String>,
    /// Its byte span in the formula.
    pub span: Option<(usize, usize)>,
    /// The cause sentence.
    pub cause: Option<String>,
    /// The step the explanation ends at.
    pub step: Option<usize>,
    /// Steps read.
    pub steps: usize,
}

fn outcome_of(rep: ltl::FinalReport, ex: Option<&ltl::Explanation>) -> LtlOutcome {
    LtlOutcome {
        verdict: rep.verdict.as_str(),
        earliest_violation: rep.earliest_violation,
        kind: rep.kind.map(|k| k.as_str()),
        subformula: ex.map(|e| e.subformula.clone()),
        span: ex.map(|e| (e.span.start, e.span.end)),
        cause: ex.map(|e| e.cause.clone()),
        step: ex.map(|e| e.step),
        steps: rep.steps,
    }
}

fn compile_error(f: &Formula, e: impl std::fmt::Display) -> Error {
    Error::Ltl {
        formula: f.source().to_string(),
        message: e.to_string(),
        span: (0, f.source().len()),
    }
}

/// Check a formula on a whole trace: verdict, earliest violation and the
/// explanation.
pub fn ltl_check(f: &Formula, trace: &[Vec<Tri>]) -> Result<LtlOutcome> {
    if trace.is_empty() {
        return Err(Error::Trace(
            "the trace is empty (LTLf needs at least one step)".into(),
        ));
    }
    let r = ltl::check(f, trace).map_err(|e| match e {
        ltl::CheckError::Trace(t) => Error::Trace(t.to_string()),
        other => compile_error(f, other),
    })?;
    Ok(outcome_of(r.report, r.explanation.as_ref()))
}

/// The four-valued verdict on a prefix, by name.
pub fn prefix_verdict_name(v: ltl::PrefixVerdict) -> &'static str {
    match v {
        ltl::PrefixVerdict::ViolatedForGood => "violated_for_good",
        ltl::PrefixVerdict::SatisfiedForGood => "satisfied_for_good",
        ltl::PrefixVerdict::PresumablyTrue => "presumably_true",
        ltl::PrefixVerdict::PresumablyFalse => "presumably_false",
    }
}

/// An online monitor that owns its automaton and cache.
pub struct OnlineMonitor {
    formula: Formula,
    aut: ltl::Automaton,
    cache: ltl::Cache,
    state: ltl::MonitorState,
    start: ltl::MonitorState,
}

impl OnlineMonitor {
    /// Compile a monitor for `f`.
    pub fn new(f: Formula) -> Result<OnlineMonitor> {
        let aut = ltl::Automaton::new(&f).map_err(|e| compile_error(&f, e))?;
        let mut cache = aut.create_cache();
        let start = aut.monitor(&mut cache).snapshot();
        Ok(OnlineMonitor {
            formula: f,
            aut,
            cache,
            state: start,
            start,
        })
    }

    /// The formula.
    pub fn formula(&self) -> &Formula {
        &self.formula
    }

    /// Read one step; the verdict on the prefix so far.
    pub fn step(&mut self, row: &[Tri]) -> ltl::PrefixVerdict {
        let mut m = self.aut.monitor(&mut self.cache);
        m.restore(self.state);
        let v = m.step(row);
        self.state = m.snapshot();
        v
    }

    /// Back to the start.
    pub fn reset(&mut self) {
        self.state = self.start;
    }

    /// Steps read and the last verdict.
    pub fn position(&mut self) -> (usize, Option<ltl::PrefixVerdict>) {
        let mut m = self.aut.monitor(&mut self.cache);
        m.restore(self.state);
        (m.steps(), m.verdict())
    }

    /// The final verdict on the trace read so far (no explanation: the
    /// monitor keeps no trace).
    pub fn finish(&mut self) -> Result<LtlOutcome> {
        let mut m = self.aut.monitor(&mut self.cache);
        m.restore(self.state);
        let rep = m
            .finish()
            .map_err(|_| Error::Trace("the monitor has read no step yet".into()))?;
        Ok(outcome_of(rep, None))
    }
}

// ---------------------------------------------------------------- robot

fn arm(model: &str, tcp: Option<[f64; 6]>) -> Result<robot::Arm> {
    let mut arm = robot::Arm::new(parse_model(model)?);
    if let Some(t) = tcp {
        robot::check_six(&t, robot::Six::Pose).map_err(|e| Error::Robot(format!("tcp: {e}")))?;
        let tcp = robot::Tcp::from_vector(&t).map_err(|e| Error::Robot(format!("tcp: {e}")))?;
        arm = arm.with_tcp(tcp);
    }
    Ok(arm)
}

/// A pose as the CLI prints it: position, rotation vector, 4×4 matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseOut {
    /// x, y, z in metres.
    pub position: [f64; 3],
    /// rx, ry, rz in radians.
    pub rotation_vector: [f64; 3],
    /// The homogeneous matrix, row by row.
    pub matrix: [[f64; 4]; 4],
}

/// Forward kinematics of the flange (or the TCP).
pub fn fk(model: &str, joints: [f64; 6], tcp: Option<[f64; 6]>) -> Result<PoseOut> {
    let arm = arm(model, tcp)?;
    let pose = arm
        .fk_checked(&joints)
        .map_err(|e| Error::Robot(format!("joints: {e}")))?;
    let v = robot::pose_to_vector(&pose);
    let h = pose.to_homogeneous();
    let mut matrix = [[0.0; 4]; 4];
    for (i, row) in matrix.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = h[(i, j)];
        }
    }
    Ok(PoseOut {
        position: [v[0], v[1], v[2]],
        rotation_vector: [v[3], v[4], v[5]],
        matrix,
    })
}

/// Every IK solution, nearest to the seed first; or why there is none.
pub struct IkOut {
    /// The solutions (joints), nearest first; empty when unreachable.
    pub solutions: Vec<[f64; 6]>,
    /// Singularities of each solution: (shoulder, elbow, wrist).
    pub singular: Vec<(bool, bool, bool)>,
    /// Residual of each solution: (position m, rotation rad).
    pub errors: Vec<(f64, f64)>,
    /// Branches outside the joint limits.
    pub out_of_limits: usize,
    /// Why the pose is unreachable.
    pub unreachable: Option<String>,
}

/// Inverse kinematics: every solution for a flange (or TCP) pose.
pub fn ik(model: &str, pose: [f64; 6], seed: [f64; 6], tcp: Option<[f64; 6]>) -> Result<IkOut> {
    let arm = arm(model, tcp)?;
    robot::check_six(&pose, robot::Six::Pose).map_err(|e| Error::Robot(format!("pose: {e}")))?;
    robot::check_six(&seed, robot::Six::Joints).map_err(|e| Error::Robot(format!("seed: {e}")))?;
    let target = robot::pose_from_vector(&pose);
    match arm.ik(&target, &seed) {
        Ok(sols) => Ok(IkOut {
            solutions: sols.iter().map(|s| s.joints).collect(),
            singular: sols
                .iter()
                .map(|s| (s.singular.shoulder, s.singular.elbow, s.singular.wrist))
                .collect(),
            errors: sols
                .iter()
                .map(|s| (s.error.position, s.error.rotation))
                .collect(),
            out_of_limits: sols.out_of_limits(),
            unreachable: None,
        }),
        Err(robot::IkError::Unreachable { reason }) => Ok(IkOut {
            solutions: Vec::new(),
            singular: Vec::new(),
            errors: Vec::new(),
            out_of_limits: 0,
            unreachable: Some(reason.to_string()),
        }),
        Err(e) => Err(Error::Robot(e.to_string())),
    }
}

/// The goal the grounding stage gives `instruction` from `snapshot` (the
/// task templates, then the panel's words; validated), or a `GoalError`
/// with the reason it abstained.
fn grounded_goal(panel: &Panel, snapshot: &Snapshot, instruction: &str) -> Result<String> {
    use panelshield_planner::ground::{self, Grounding, SnapshotRefused};
    let mut shield = Shield::new(panel.clone()).map_err(Error::Spec)?;
    let bounds = panelshield_repair::search::SearchBounds::default();
    match ground::ground_snapshot(&mut shield, snapshot, instruction, bounds) {
        Ok(Grounding::Goal(g)) => Ok(g.goal),
        Ok(Grounding::Abstain { reason, .. }) => Err(Error::Goal(format!(
            "instruction: no goal grounded: {reason}; pass goal=... (without a goal the loop cannot tell when the task is done)"
        ))),
        Err(SnapshotRefused::Malformed(e)) => Err(Error::Snapshot(e.0)),
        Err(e) => Err(Error::Snapshot(vec![e.to_string()])),
    }
}

/// Ground an instruction on a panel from a snapshot: the document of
/// [`panelshield_planner::ground::Grounding::document`], the same as
/// `panelshield ground --format json` (without its `state` fields).
pub fn ground(panel: &Panel, snapshot: &Snapshot, instruction: &str) -> Result<serde_json::Value> {
    use panelshield_planner::ground::{self, SnapshotRefused};
    let mut shield = Shield::new(panel.clone()).map_err(Error::Spec)?;
    let bounds = panelshield_repair::search::SearchBounds::default();
    match ground::ground_snapshot(&mut shield, snapshot, instruction, bounds) {
        Ok(g) => Ok(g.document()),
        Err(SnapshotRefused::Malformed(e)) => Err(Error::Snapshot(e.0)),
        Err(e) => Err(Error::Snapshot(vec![e.to_string()])),
    }
}
