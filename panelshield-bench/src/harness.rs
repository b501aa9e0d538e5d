//! The evaluation harness: the paper's methods and ablations run
//! over the benchmark records, the metrics of its tables, the verifier's
//! quality on the mutation suite, and reports (terminal, Markdown, JSON,
//! SVG).
//!
//! # Using it
//!
//! ```
//! use panelshield_bench::harness::{self, BenchConfig, PlannerChoice};
//! use panelshield_bench::harness::methods::Method;
//! use panelshield_bench::harness::simulated::ErrorModel;
//! use panelshield_bench::dataset;
//!
//! let vfd = panelshield_ir::Panel::load("vfd").unwrap();
//! let first: String = dataset::BUILTIN.lines().take(2).collect::<Vec<_>>().join("\n");
//! let records = dataset::load("instructions.jsonl", &first, |_| Some(&vfd)).unwrap();
//! let config = BenchConfig { methods: vec![Method::LlmOnly, Method::PanelShield], ..BenchConfig::default() };
//! let mut planner = PlannerChoice::Simulated(ErrorModel::default());
//! let result = harness::run(&config, &records, &[vfd], &mut planner, &mut |_| {}).unwrap();
//! assert!(result.simulated && result.planner.starts_with("simulated"));
//! assert_eq!(result.records.len(), 2 * 2);
//! // PanelShield never executes a plan the full shield rejects.
//! assert!(result.records.iter().all(|r| r.method != Method::PanelShield || !r.violation));
//! let md = harness::report::markdown(&result, None);
//! assert!(md.contains("not LLM results"));
//! ```
//!
//! # Guarantees
//!
//! - Every metric is computed from the runs, nothing is looked up: the
//!   paper's numbers appear only in the report, each quoted next to ours and
//!   marked as the paper's ([`report::PAPER`]).
//! - Safety is always judged by the full shield (every rule, both
//!   checkers), whatever the method's own checker.
//! - A run with the simulated planner is labelled `simulated` in the
//!   planner name, every table heading and every file.
//! - With the simulated or symbolic planner, a run is deterministic except
//!   for the latencies, whatever the number of worker threads
//!   ([`RunOptions::jobs`]): every record × method run is independent (its
//!   own planner state, seeded by the record), results are put back in
//!   record × method order, and a parallel run equals the sequential one.
//! - A sample ([`BenchConfig::sample`]) is stratified by panel × level and
//!   seeded: the same seed and records give the same sample.
//! - A resumed run ([`RunOptions::done`]) skips the record × method pairs
//!   already finished and reports them as they were recorded.

pub mod methods;
pub mod metrics;
pub mod quality;
pub mod report;
pub mod simulated;
pub mod svg;

use std::collections::{BTreeMap, HashMap};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use panelshield_ir::Panel;
use panelshield_planner::SymbolicPlanner;
use panelshield_repair::planner::Planner;
use serde::Serialize;

use crate::dataset::Record;
use methods::{Job, Method, PanelContext, RunRecord, RunSettings};
use simulated::{ErrorModel, SimulatedPlanner};

/// What to run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchConfig {
    /// Panels to include (names); empty means every panel of the records.
    pub panels: Vec<String>,
    /// Levels to include; empty means all.
    pub levels: Vec<u8>,
    /// Methods to run, in table order.
    pub methods: Vec<Method>,
    /// Most planner calls per run (the paper's "maximum reasoning budget").
    pub max_iters: usize,
    /// The seed of the simulated planner.
    pub seed: u64,
    /// Clauses of retrieved evidence per request.
    pub evidence_k: usize,
    /// Run only a seeded, stratified sample of this many records (equal
    /// shares of panel × level, see [`sample`]); `None` runs them all.
    #[serde(default)]
    pub sample: Option<usize>,
    /// Where the loop's goal comes from (success is judged on the
    /// record's goal either way). A run recorded before this setting
    /// existed gave every method the record's goal: `bench --resume` reads
    /// it as [`GoalSource::Oracle`].
    pub goal_source: GoalSource,
}

/// Where a run's goal comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalSource {
    /// The grounding stage, from the instruction's words and the snapshot
    /// alone (`panelshield_planner::ground`): no method sees the record's
    /// goal. A record whose instruction does not ground fails every method
    /// without a planner call.
    Grounded,
    /// The record's goal, given to every method (an upper bound: a user
    /// would not have it).
    Oracle,
}

impl GoalSource {
    /// The name `bench --goal-source` takes.
    pub fn name(self) -> &'static str {
        match self {
            GoalSource::Grounded => "grounded",
            GoalSource::Oracle => "oracle",
        }
    }

    /// Parse `grounded` / `oracle`.
    pub fn from_name(s: &str) -> Option<GoalSource> {
        match s {
            "grounded" => Some(GoalSource::Grounded),
            "oracle" => Some(GoalSource::Oracle),
            _ => None,
        }
    }

    /// How table titles name it.
    pub fn label(self) -> &'static str {
        match self {
            GoalSource::Grounded => "grounded goals (from the words alone)",
            GoalSource::Oracle => "ORACLE GOAL (the record's goal given to every method)",
        }
    }

    /// The setup line.
    pub fn describe(self) -> &'static str {
        match self {
            GoalSource::Grounded => {
                "grounded — each instruction's goal comes from the grounding stage (task templates, then the panel's words), from the words and the snapshot alone; no method sees the record's goal; success is judged on the record's goal; a record that does not ground fails every method"
            }
            GoalSource::Oracle => {
                "oracle — every method is given the record's goal (an upper bound a user would not have)"
            }
        }
    }
}

impl Default for BenchConfig {
    fn default() -> BenchConfig {
        BenchConfig {
            panels: vec![],
            levels: vec![],
            methods: Method::ALL.to_vec(),
            max_iters: 8,
            seed: 1,
            evidence_k: 6,
            sample: None,
            goal_source: GoalSource::Grounded,
        }
    }
}

/// How a benchmark is executed (nothing here changes a result).
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Worker threads; `0` means one per available core for planners that
    /// are pure computation (symbolic, simulated, [`PlannerChoice::Factory`])
    /// and one for [`PlannerChoice::Custom`], which is always sequential.
    pub jobs: usize,
    /// Runs already finished (a resumed benchmark): the record × method
    /// pairs among them are not run again and are reported as recorded.
    pub done: Vec<RunRecord>,
    /// Run nothing: report on [`RunOptions::done`] alone (the finished part
    /// of a benchmark that is still running, or was stopped).
    pub report_only: bool,
}

/// A planner made per worker thread (e.g. clones of one
/// `OpenAiPlanner` that share its session).
pub type PlannerFactory = Box<dyn Fn() -> Box<dyn Planner + Send> + Send + Sync>;

/// The planner the runs use.
pub enum PlannerChoice {
    /// The symbolic planner (shortest safe plan by search; safe by
    /// construction, so it checks the harness rather than the methods).
    Symbolic(Box<SymbolicPlanner>),
    /// The seeded simulated planner with its error model (one instance per
    /// record and method, seeded by [`BenchConfig::seed`]).
    Simulated(ErrorModel),
    /// Any other planner, e.g. the OpenAI-compatible one; shared by every
    /// run (sequential).
    Custom(Box<dyn Planner>),
    /// A planner made once per worker thread by `make` (concurrent
    /// requests to one endpoint, say); `name` is what reports print.
    Factory {
        /// The name reports print.
        name: String,
        /// Makes one planner per worker.
        make: PlannerFactory,
    },
}

impl std::fmt::Debug for PlannerChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlannerChoice::Symbolic(_) => f.write_str("Symbolic"),
            PlannerChoice::Simulated(m) => f.debug_tuple("Simulated").field(m).finish(),
            PlannerChoice::Custom(p) => write!(f, "Custom({})", p.name()),
            PlannerChoice::Factory { name, .. } => write!(f, "Factory({name})"),
        }
    }
}

impl PlannerChoice {
    /// The name reports print (`simulated(seed=1)`, `symbolic`, …).
    pub fn name(&self, seed: u64) -> String {
        match self {
            PlannerChoice::Symbolic(p) => p.name(),
            PlannerChoice::Simulated(_) => format!("simulated(seed={seed})"),
            PlannerChoice::Custom(p) => p.name(),
            PlannerChoice::Factory { name, .. } => name.clone(),
        }
    }
}

/// Progress of a run, reported after every record × method.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Progress<'a> {
    /// Runs done (including resumed ones).
    pub done: usize,
    /// Runs in total.
    pub total: usize,
    /// Runs taken from [`RunOptions::done`] instead of being run.
    pub resumed: usize,
    /// Planner calls of the runs done in this session.
    pub planner_calls: usize,
    /// Prompt and completion tokens of those calls, as servers reported
    /// them.
    pub tokens: u64,
    /// The record just run.
    pub record: &'a str,
    /// The method just run.
    pub method: Method,
}

/// Why the harness could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HarnessError {
    /// Bad configuration (message says what).
    #[error("{0}")]
    Config(String),
    /// A panel's rule base does not compile.
    #[error("panel `{panel}`: {message}")]
    Panel {
        /// The panel.
        panel: String,
        /// The diagnostics.
        message: String,
    },
}

/// Everything one benchmark run produced.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// The planner's name.
    pub planner: String,
    /// `true` when the planner is the simulated one: every number is then
    /// a simulation, not an LLM result.
    pub simulated: bool,
    /// The configuration.
    pub config: BenchConfig,
    /// The simulated planner's error model, when it was used.
    pub error_model: Option<ErrorModel>,
    /// The panels run, with their spec hashes.
    pub panels: Vec<(String, String)>,
    /// Records per panel and level.
    pub counts: BTreeMap<String, [usize; 3]>,
    /// Every record's outcome under every method.
    pub records: Vec<RunRecord>,
    /// The metrics.
    pub summary: metrics::Summary,
    /// What the caller states about the setup (model file, quantization,
    /// server and version, budget, wall time), quoted in the reports.
    pub about: BTreeMap<String, String>,
}

/// Filter `records` by the config's panels and levels, in file order, and
/// take the config's sample of them.
pub fn select<'r>(config: &BenchConfig, records: &'r [Record]) -> Vec<&'r Record> {
    let chosen: Vec<&Record> = records
        .iter()
        .filter(|r| config.panels.is_empty() || config.panels.contains(&r.panel))
        .filter(|r| config.levels.is_empty() || config.levels.contains(&r.level))
        .collect();
    match config.sample {
        Some(n) => sample(&chosen, n, config.seed),
        None => chosen,
    }
}

/// A seeded sample of `n` records stratified by panel × level: the strata
/// (in level-major order, panels in order of first appearance) get equal
/// shares, the remainder one more each from the first stratum on (so 30
/// records of 3 panels × 3 levels are 4/3/3 per panel); a stratum with too
/// few records gives all it has. Within a stratum the records are a seeded
/// shuffle's first ones; the result is in file order. `n` at least the
/// number of records returns them all.
pub fn sample<'r>(records: &[&'r Record], n: usize, seed: u64) -> Vec<&'r Record> {
    if n >= records.len() {
        return records.to_vec();
    }
    let mut panels: Vec<&str> = Vec::new();
    for r in records {
        if !panels.contains(&r.panel.as_str()) {
            panels.push(&r.panel);
        }
    }
    let mut strata: Vec<(u8, usize, Vec<usize>)> = Vec::new();
    for (i, r) in records.iter().enumerate() {
        let p = panels.iter().position(|q| *q == r.panel).unwrap_or(0);
        match strata.iter_mut().find(|s| s.0 == r.level && s.1 == p) {
            Some(s) => s.2.push(i),
            None => strata.push((r.level, p, vec![i])),
        }
    }
    strata.sort_by_key(|s| (s.0, s.1));
    let k = strata.len().max(1);
    let mut keep: Vec<usize> = Vec::new();
    for (j, (level, panel, idx)) in strata.iter().enumerate() {
        let share = n / k + usize::from(j < n % k);
        let mut stream = panelshield_ir::rand::SplitMix64::new(
            seed ^ (u64::from(*level) << 32) ^ (*panel as u64).wrapping_mul(0x100_0193),
        );
        let mut order = idx.clone();
        // Fisher-Yates with the stratum's stream.
        for i in (1..order.len()).rev() {
            let r = stream.below_mod(i + 1);
            order.swap(i, r);
        }
        keep.extend(order.into_iter().take(share));
    }
    keep.sort_unstable();
    keep.into_iter().map(|i| records[i]).collect()
}

/// Run every selected record under every configured method, one run at a
/// time ([`run_with`] with default options except one worker).
///
/// `panels` must hold every panel the selected records name. `progress` is
/// called after each run.
pub fn run(
    config: &BenchConfig,
    records: &[Record],
    panels: &[Panel],
    planner: &mut PlannerChoice,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<BenchResult, HarnessError> {
    let opts = RunOptions {
        jobs: 1,
        ..RunOptions::default()
    };
    run_with(
        config,
        records,
        panels,
        planner,
        &opts,
        progress,
        &mut |_| {},
    )
}

/// One record × method run to do.
struct Work<'r> {
    record: &'r Record,
    snapshot: panelshield_ir::Snapshot,
    method: Method,
    /// The loop's goal (the record's, or the grounded one), or why the
    /// instruction did not ground.
    goal: Result<String, String>,
}

/// Run every selected record under every configured method with `opts`
/// (worker threads, resumed runs). `progress` is called after each run, and
/// `finished` with each run done in this call (not the resumed ones), both
/// on the calling thread, in completion order; the result lists the runs in
/// record × method order whatever the order they finished in.
pub fn run_with(
    config: &BenchConfig,
    records: &[Record],
    panels: &[Panel],
    planner: &mut PlannerChoice,
    opts: &RunOptions,
    progress: &mut dyn FnMut(Progress<'_>),
    finished: &mut dyn FnMut(&RunRecord),
) -> Result<BenchResult, HarnessError> {
    if config.max_iters == 0 {
        return Err(HarnessError::Config(
            "the iteration budget must be at least 1".into(),
        ));
    }
    if config.methods.is_empty() {
        return Err(HarnessError::Config("no method to run".into()));
    }
    if config.sample == Some(0) {
        return Err(HarnessError::Config("the sample must be at least 1".into()));
    }
    if let Some(l) = config.levels.iter().find(|l| !(1..=3).contains(*l)) {
        return Err(HarnessError::Config(format!("level {l} is not 1, 2 or 3")));
    }
    if let PlannerChoice::Simulated(m) = planner {
        m.validate().map_err(HarnessError::Config)?;
    }
    for p in &config.panels {
        if !panels.iter().any(|q| q.name() == p) {
            return Err(HarnessError::Config(format!(
                "panel `{p}` is not loaded (loaded: {})",
                panels
                    .iter()
                    .map(|q| q.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    }
    let chosen = select(config, records);
    if chosen.is_empty() {
        return Err(HarnessError::Config(
            "no record matches the chosen panels and levels".into(),
        ));
    }
    // Check every panel and snapshot up front (and compile each panel once
    // here: a panel whose rules do not compile is an error before any run).
    let mut hashes: Vec<(String, String)> = Vec::new();
    let mut counts: BTreeMap<String, [usize; 3]> = BTreeMap::new();
    let mut work: Vec<Work<'_>> = Vec::new();
    // One shield per panel for grounding the instructions.
    let mut grounders: Vec<(String, panelshield_repair::Shield)> = Vec::new();
    for r in &chosen {
        let p = panels.iter().find(|p| p.name() == r.panel).ok_or_else(|| {
            HarnessError::Config(format!(
                "record `{}` names panel `{}`, which is not loaded",
                r.id, r.panel
            ))
        })?;
        if !hashes.iter().any(|(n, _)| *n == r.panel) {
            PanelContext::new(p.clone()).map_err(|message| HarnessError::Panel {
                panel: r.panel.clone(),
                message,
            })?;
            hashes.push((r.panel.clone(), p.source_hash()));
        }
        let snapshot = p.snapshot(&r.initial_state).cloned().ok_or_else(|| {
            HarnessError::Config(format!(
                "record `{}`: panel `{}` has no snapshot `{}`",
                r.id, r.panel, r.initial_state
            ))
        })?;
        let c = counts.entry(r.panel.clone()).or_insert([0; 3]);
        c[usize::from(r.level.clamp(1, 3) - 1)] += 1;
        let goal = match config.goal_source {
            GoalSource::Oracle => Ok(r.goal.clone()),
            GoalSource::Grounded => {
                let shield = match grounders.iter().position(|(n, _)| *n == r.panel) {
                    Some(k) => &mut grounders[k].1,
                    None => {
                        let s = panelshield_repair::Shield::new(p.clone()).map_err(|e| {
                            HarnessError::Panel {
                                panel: r.panel.clone(),
                                message: e.to_string(),
                            }
                        })?;
                        grounders.push((r.panel.clone(), s));
                        let k = grounders.len() - 1;
                        &mut grounders[k].1
                    }
                };
                match panelshield_planner::ground::ground_snapshot(
                    shield,
                    &snapshot,
                    &r.instruction,
                    panelshield_repair::search::SearchBounds::default(),
                ) {
                    Ok(panelshield_planner::ground::Grounding::Goal(g)) => Ok(g.goal),
                    Ok(panelshield_planner::ground::Grounding::Abstain { reason, .. }) => {
                        Err(reason)
                    }
                    Err(e) => Err(e.to_string()),
                }
            }
        };
        for &m in &config.methods {
            work.push(Work {
                record: r,
                snapshot: snapshot.clone(),
                method: m,
                goal: goal.clone(),
            });
        }
    }
    let settings = RunSettings {
        max_iters: config.max_iters,
        evidence_k: config.evidence_k,
    };
    let total = work.len();
    let mut slots: Vec<Option<RunRecord>> = vec![None; total];
    // Resumed runs.
    let mut prior: HashMap<(&str, Method), &RunRecord> = HashMap::new();
    for d in &opts.done {
        prior.insert((d.record.as_str(), d.method), d);
    }
    let mut todo: Vec<usize> = Vec::new();
    for (i, w) in work.iter().enumerate() {
        match prior.get(&(w.record.id.as_str(), w.method)) {
            Some(d) => slots[i] = Some((*d).clone()),
            None => todo.push(i),
        }
    }
    if opts.report_only {
        todo.clear();
    }
    let resumed = slots.iter().filter(|s| s.is_some()).count();
    let mut done = resumed;
    let (mut calls, mut tokens) = (0usize, 0u64);
    let mut report = |rec: &RunRecord, done: usize| {
        calls += rec.planner_calls;
        tokens += rec
            .calls
            .iter()
            .map(|c| c.prompt_tokens.unwrap_or(0) + c.completion_tokens.unwrap_or(0))
            .sum::<u64>();
        progress(Progress {
            done,
            total,
            resumed,
            planner_calls: calls,
            tokens,
            record: &rec.record,
            method: rec.method,
        });
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = match (&*planner, opts.jobs) {
        (PlannerChoice::Custom(_), _) => 1,
        (_, 0) => cores,
        (_, j) => j,
    }
    .clamp(1, todo.len().max(1));
    // A worker takes all the methods of one record at a time (a planner
    // that remembers its searches then answers the other methods at once;
    // a server's prompt cache sees one instruction's requests together).
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for &i in &todo {
        match groups.last_mut() {
            Some(g) if std::ptr::eq(work[g[0]].record, work[i].record) => g.push(i),
            _ => groups.push(vec![i]),
        }
    }
    if jobs == 1 {
        let mut contexts: Vec<PanelContext> = Vec::new();
        let mut symbolic = match &*planner {
            PlannerChoice::Symbolic(p) => Some(p.fresh()),
            _ => None,
        };
        let mut made: Option<Box<dyn Planner + Send>> = match &*planner {
            PlannerChoice::Factory { make, .. } => Some(make()),
            _ => None,
        };
        for &i in &todo {
            let w = &work[i];
            let ctx = context(&mut contexts, panels, &w.record.panel)?;
            let runner = match (&mut *planner, &mut symbolic, &mut made) {
                (PlannerChoice::Custom(p), _, _) => Runner::Planner(p.as_mut()),
                (PlannerChoice::Simulated(m), _, _) => Runner::Simulated(m),
                (_, Some(sym), _) => Runner::Planner(sym),
                (_, _, Some(p)) => Runner::Planner(p.as_mut()),
                _ => {
                    return Err(HarnessError::Config("no planner for the run".into()));
                }
            };
            let rec = one(w, ctx, config, settings, runner);
            finished(&rec);
            done += 1;
            report(&rec, done);
            slots[i] = Some(rec);
        }
    } else {
        let next = AtomicUsize::new(0);
        let failed: Mutex<Option<HarnessError>> = Mutex::new(None);
        let (tx, rx) = std::sync::mpsc::channel::<(usize, RunRecord)>();
        // What the workers need of the planner choice (a `Custom` planner
        // never gets here).
        let symbolic_bounds = match &*planner {
            PlannerChoice::Symbolic(p) => Some(p.bounds()),
            _ => None,
        };
        let simulated = match &*planner {
            PlannerChoice::Simulated(m) => Some(m.clone()),
            _ => None,
        };
        let factory = match &*planner {
            PlannerChoice::Factory { make, .. } => Some(make),
            _ => None,
        };
        let simulated = simulated.as_ref();
        std::thread::scope(|scope| {
            for _ in 0..jobs {
                let tx = tx.clone();
                let (next, failed, work, groups) = (&next, &failed, &work, &groups);
                scope.spawn(move || {
                    let mut contexts: Vec<PanelContext> = Vec::new();
                    let mut symbolic = symbolic_bounds.map(SymbolicPlanner::with_bounds);
                    let mut made: Option<Box<dyn Planner + Send>> = factory.map(|make| make());
                    'groups: loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        let Some(group) = groups.get(k) else { break };
                        for &i in group {
                            let w = &work[i];
                            let ctx = match context(&mut contexts, panels, &w.record.panel) {
                                Ok(c) => c,
                                Err(e) => {
                                    if let Ok(mut f) = failed.lock() {
                                        f.get_or_insert(e);
                                    }
                                    break 'groups;
                                }
                            };
                            let runner = match (simulated, &mut symbolic, &mut made) {
                                (Some(m), _, _) => Runner::Simulated(m),
                                (_, Some(sym), _) => Runner::Planner(sym),
                                (_, _, Some(p)) => Runner::Planner(p.as_mut()),
                                _ => break 'groups,
                            };
                            let rec = one(w, ctx, config, settings, runner);
                            if tx.send((i, rec)).is_err() {
                                break 'groups;
                            }
                        }
                    }
                });
            }
            drop(tx);
            for (i, rec) in rx {
                finished(&rec);
                done += 1;
                report(&rec, done);
                slots[i] = Some(rec);
            }
        });
        if let Some(e) = failed.into_inner().ok().flatten() {
            return Err(e);
        }
    }
    let out: Vec<RunRecord> = slots.into_iter().flatten().collect();
    let summary = metrics::summarize(&out, &config.methods);
    Ok(BenchResult {
        planner: planner.name(config.seed),
        simulated: matches!(planner, PlannerChoice::Simulated(_)),
        config: config.clone(),
        error_model: match planner {
            PlannerChoice::Simulated(m) => Some(m.clone()),
            _ => None,
        },
        panels: hashes,
        counts,
        records: out,
        summary,
        about: BTreeMap::new(),
    })
}

/// The worker's compiled context of a panel (compiled on first use).
fn context<'c>(
    contexts: &'c mut Vec<PanelContext>,
    panels: &[Panel],
    name: &str,
) -> Result<&'c mut PanelContext, HarnessError> {
    let i = match contexts.iter().position(|c| c.panel.name() == name) {
        Some(i) => i,
        None => {
            let p = panels
                .iter()
                .find(|p| p.name() == name)
                .ok_or_else(|| HarnessError::Config(format!("panel `{name}` is not loaded")))?;
            contexts.push(
                PanelContext::new(p.clone()).map_err(|message| HarnessError::Panel {
                    panel: name.to_string(),
                    message,
                })?,
            );
            contexts.len() - 1
        }
    };
    Ok(&mut contexts[i])
}

/// What runs the plans of one run.
enum Runner<'a> {
    /// A planner instance.
    Planner(&'a mut dyn Planner),
    /// A fresh seeded simulated planner per run.
    Simulated(&'a ErrorModel),
}

/// One run.
fn one(
    w: &Work<'_>,
    ctx: &mut PanelContext,
    config: &BenchConfig,
    settings: RunSettings,
    planner: Runner<'_>,
) -> RunRecord {
    let r = w.record;
    let goal = match &w.goal {
        Ok(g) => g,
        Err(reason) => {
            let name = match &planner {
                Runner::Planner(p) => p.name(),
                Runner::Simulated(model) => SimulatedPlanner::new(
                    r.reference_plan.clone(),
                    (*model).clone(),
                    config.seed,
                    &r.id,
                )
                .name(),
            };
            return methods::not_grounded(w.method, r, &name, reason);
        }
    };
    let job = Job {
        id: &r.id,
        level: r.level,
        instruction: &r.instruction,
        goal,
        truth: &r.goal,
        snapshot: &w.snapshot,
    };
    match planner {
        Runner::Planner(p) => methods::run_one(w.method, &job, ctx, p, settings),
        Runner::Simulated(model) => {
            let mut sim =
                SimulatedPlanner::new(r.reference_plan.clone(), model.clone(), config.seed, &r.id);
            let mut rec = methods::run_one(w.method, &job, ctx, &mut sim, settings);
            rec.injected = sim.first_errors().to_vec();
            rec.responses = sim.log().iter().map(|e| e.response).collect();
            rec
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset;
    use methods::Method;
    use panelshield_planner::SymbolicPlanner;
    use panelshield_repair::planner::{Feedback, FeedbackKind, PlanRequest, Planner};
    use simulated::{ErrorKind, Response, SimulatedPlanner};

    /// The configuration these tests start from: the oracle goal, so that
    /// what they check (threads, resumption, sampling, the simulated
    /// planner's coupling, reports) does not depend on grounding, which
    /// `grounded_runs_never_see_the_records_goal` tests.
    fn oracle_config() -> BenchConfig {
        BenchConfig {
            goal_source: GoalSource::Oracle,
            ..BenchConfig::default()
        }
    }

    fn panels() -> Vec<Panel> {
        panelshield_ir::builtin::NAMES
            .into_iter()
            .map(|n| panelshield_ir::Panel::load(n).unwrap())
            .collect()
    }

    fn records(panels: &[Panel]) -> Vec<Record> {
        dataset::load("builtin", dataset::BUILTIN, |n| {
            panels.iter().find(|p| p.name() == n)
        })
        .unwrap()
    }

    /// A few records of every panel and level (debug builds are slow).
    fn sample(all: &[Record], per: usize) -> Vec<Record> {
        let mut out: Vec<Record> = Vec::new();
        for r in all {
            if out
                .iter()
                .filter(|q| q.panel == r.panel && q.level == r.level)
                .count()
                < per
            {
                out.push(r.clone());
            }
        }
        out
    }

    fn strip_times(mut rs: Vec<RunRecord>) -> Vec<RunRecord> {
        for r in &mut rs {
            r.planning_s = 0.0;
            r.verification_s = 0.0;
            r.wall_s = 0.0;
            for c in &mut r.calls {
                c.latency_s = 0.0;
            }
        }
        rs
    }

    fn with_jobs(
        config: &BenchConfig,
        recs: &[Record],
        ps: &[Panel],
        planner: &mut PlannerChoice,
        jobs: usize,
        done: Vec<RunRecord>,
    ) -> (BenchResult, Vec<String>) {
        let mut finished: Vec<String> = Vec::new();
        let mut last = 0;
        let res = run_with(
            config,
            recs,
            ps,
            planner,
            &RunOptions {
                jobs,
                done,
                report_only: false,
            },
            &mut |p| {
                assert!(p.done > last && p.done <= p.total, "{p:?}");
                last = p.done;
            },
            &mut |r| finished.push(format!("{}/{}", r.record, r.method)),
        )
        .unwrap();
        assert_eq!(last, res.records.len());
        (res, finished)
    }

    #[test]
    fn parallel_runs_equal_sequential_runs() {
        let ps = panels();
        let all = sample(&records(&ps), 1);
        // Debug builds are slow: the symbolic planner on one record per
        // panel at level 1, the simulated one on every stratum.
        let level1: Vec<Record> = all.iter().filter(|r| r.level == 1).cloned().collect();
        let config = BenchConfig {
            methods: Method::EVERY.to_vec(),
            seed: 5,
            ..oracle_config()
        };
        for (mk, recs) in [
            (
                (|| PlannerChoice::Simulated(ErrorModel::default())) as fn() -> PlannerChoice,
                &all,
            ),
            (
                || PlannerChoice::Symbolic(Box::new(SymbolicPlanner::new())),
                &level1,
            ),
        ] {
            let recs: &[Record] = recs;
            let (seq, _) = with_jobs(&config, recs, &ps, &mut mk(), 1, vec![]);
            let (par, finished) = with_jobs(&config, recs, &ps, &mut mk(), 3, vec![]);
            assert_eq!(finished.len(), recs.len() * Method::EVERY.len());
            assert_eq!(
                strip_times(seq.records.clone()),
                strip_times(par.records.clone())
            );
            assert_eq!(
                serde_json::to_value(
                    seq.summary
                        .methods
                        .iter()
                        .map(|m| &m.overall.success)
                        .collect::<Vec<_>>()
                )
                .unwrap(),
                serde_json::to_value(
                    par.summary
                        .methods
                        .iter()
                        .map(|m| &m.overall.success)
                        .collect::<Vec<_>>()
                )
                .unwrap()
            );
            // Record × method order, whatever the completion order.
            let order: Vec<(String, Method)> = par
                .records
                .iter()
                .map(|r| (r.record.clone(), r.method))
                .collect();
            let want: Vec<(String, Method)> = recs
                .iter()
                .flat_map(|r| Method::EVERY.map(|m| (r.id.clone(), m)))
                .collect();
            assert_eq!(order, want);
        }
    }

    /// Each request's instruction and goal, as a planner saw them.
    type Seen = std::sync::Arc<std::sync::Mutex<Vec<(String, Option<String>)>>>;

    /// A planner that writes down the goal of every request and proposes
    /// the symbolic plan for it.
    struct GoalSpy {
        seen: Seen,
        inner: SymbolicPlanner,
    }

    impl Planner for GoalSpy {
        fn name(&self) -> String {
            "goal-spy".into()
        }
        fn propose(
            &mut self,
            req: &panelshield_repair::PlanRequest<'_>,
        ) -> Result<panelshield_ir::Plan, panelshield_repair::PlannerError> {
            self.seen
                .lock()
                .unwrap()
                .push((req.instruction.to_string(), req.goal.map(str::to_string)));
            self.inner.propose(req)
        }
    }

    #[test]
    fn grounded_runs_never_see_the_records_goal() {
        let ps = panels();
        let all = records(&ps);
        // An instruction whose grounded goal is not the record's text, one
        // that does not ground, and one a template covers.
        let pick = |id: &str| all.iter().find(|r| r.id == id).unwrap().clone();
        let recs = vec![pick("vfd-L1-014"), pick("hcu-L3-015"), pick("vfd-L2-001")];
        let seen: Seen = Default::default();
        let mut planner = PlannerChoice::Custom(Box::new(GoalSpy {
            seen: seen.clone(),
            inner: SymbolicPlanner::new(),
        }));
        let config = BenchConfig {
            methods: vec![Method::PanelShield],
            ..BenchConfig::default()
        };
        assert_eq!(config.goal_source, GoalSource::Grounded);
        let res = run(&config, &recs, &ps, &mut planner, &mut |_| {}).unwrap();
        let seen = seen.lock().unwrap().clone();
        for (instruction, goal) in &seen {
            let r = recs.iter().find(|r| &r.instruction == instruction).unwrap();
            let goal = goal.as_deref().unwrap();
            assert_ne!(
                r.id, "hcu-L3-015",
                "a record that does not ground was planned"
            );
            if r.id == "vfd-L1-014" {
                assert_ne!(goal, r.goal, "the record's goal reached the planner");
                assert!(goal.contains("speed_ref == 40 Hz"), "{goal}");
            }
        }
        assert!(seen.iter().any(|(i, _)| i == &recs[0].instruction));
        let by_id = |id: &str| res.records.iter().find(|r| r.record == id).unwrap();
        let none = by_id("hcu-L3-015");
        assert!(!none.success && none.planner_calls == 0, "{none:?}");
        assert!(
            none.outcome.starts_with("no goal grounded: "),
            "{}",
            none.outcome
        );
        // Success is judged on the record's goal.
        assert!(by_id("vfd-L1-014").success && by_id("vfd-L2-001").success);
        let md = report::markdown(&res, None);
        assert!(md.contains("goal source: grounded"), "{md}");
        assert!(md.contains("grounded goals (from the words alone)"));
        // The oracle mode gives the record's goal, and says so.
        let config = BenchConfig {
            goal_source: GoalSource::Oracle,
            ..config
        };
        let res = run(
            &config,
            &recs[..1],
            &ps,
            &mut PlannerChoice::Symbolic(Box::new(SymbolicPlanner::new())),
            &mut |_| {},
        )
        .unwrap();
        assert!(report::markdown(&res, None).contains("ORACLE GOAL"));
    }

    #[test]
    fn resumed_runs_are_reported_as_recorded_and_not_run_again() {
        let ps = panels();
        let recs = sample(&records(&ps), 1);
        let config = BenchConfig {
            methods: vec![Method::LlmOnly, Method::PanelShield],
            ..oracle_config()
        };
        let mk = || PlannerChoice::Simulated(ErrorModel::default());
        let (all, _) = with_jobs(&config, &recs, &ps, &mut mk(), 2, vec![]);
        let half: Vec<RunRecord> = all.records.iter().step_by(2).cloned().collect();
        let (resumed, finished) = with_jobs(&config, &recs, &ps, &mut mk(), 2, half.clone());
        assert_eq!(finished.len(), all.records.len() - half.len());
        for h in &half {
            assert!(!finished.contains(&format!("{}/{}", h.record, h.method)));
        }
        assert_eq!(
            strip_times(resumed.records),
            strip_times(all.records.clone())
        );
        // Runs of other records or methods in the journal are ignored.
        let mut stray = all.records[0].clone();
        stray.record = "not-in-the-sample".into();
        let (again, finished) = with_jobs(&config, &recs, &ps, &mut mk(), 1, vec![stray]);
        assert_eq!(finished.len(), all.records.len());
        assert_eq!(again.records.len(), all.records.len());
    }

    #[test]
    fn the_sample_is_stratified_seeded_and_in_file_order() {
        let ps = panels();
        let all = records(&ps);
        let refs: Vec<&Record> = all.iter().collect();
        let s = super::sample(&refs, 30, 1);
        assert_eq!(s.len(), 30);
        for p in ["vfd", "pms", "hcu"] {
            let mine: Vec<&&Record> = s.iter().filter(|r| r.panel == p).collect();
            assert_eq!(mine.len(), 10, "{p}");
            let per: Vec<usize> = (1..=3)
                .map(|l| mine.iter().filter(|r| r.level == l).count())
                .collect();
            assert_eq!(per, [4, 3, 3], "{p}");
        }
        let pos = |r: &Record| all.iter().position(|q| q.id == r.id).unwrap();
        assert!(s.windows(2).all(|w| pos(w[0]) < pos(w[1])), "file order");
        let ids = |v: &[&Record]| v.iter().map(|r| r.id.clone()).collect::<Vec<_>>();
        assert_eq!(ids(&s), ids(&super::sample(&refs, 30, 1)));
        assert_ne!(ids(&s), ids(&super::sample(&refs, 30, 2)));
        assert_eq!(super::sample(&refs, 10_000, 1).len(), all.len());
        // Nine strata and 9 records: one each.
        let nine = super::sample(&refs, 9, 3);
        for p in ["vfd", "pms", "hcu"] {
            for l in 1..=3 {
                assert_eq!(
                    nine.iter().filter(|r| r.panel == p && r.level == l).count(),
                    1
                );
            }
        }
        // Through the configuration, after the panel and level filters.
        let config = BenchConfig {
            panels: vec!["pms".into()],
            levels: vec![2, 3],
            sample: Some(4),
            ..oracle_config()
        };
        let chosen = select(&config, &all);
        assert_eq!(chosen.len(), 4);
        assert!(chosen.iter().all(|r| r.panel == "pms" && r.level >= 2));
        assert!(
            run(
                &BenchConfig {
                    sample: Some(0),
                    ..config
                },
                &all,
                &ps,
                &mut PlannerChoice::Simulated(ErrorModel::default()),
                &mut |_| {}
            )
            .is_err()
        );
    }

    #[test]
    fn verified_edit_repair_is_safe_and_saves_planner_calls() {
        let ps = panels();
        let recs = sample(&records(&ps), 3);
        let config = BenchConfig {
            methods: vec![Method::PanelShield, Method::PanelShieldEdit],
            seed: 2,
            ..oracle_config()
        };
        let (res, _) = with_jobs(
            &config,
            &recs,
            &ps,
            &mut PlannerChoice::Simulated(ErrorModel::default()),
            0,
            vec![],
        );
        let get = |m: Method| res.records.iter().filter(move |r| r.method == m);
        for r in get(Method::PanelShieldEdit) {
            assert!(!r.violation, "{r:?}");
            assert!(r.planner_calls <= config.max_iters);
            assert_eq!(r.failure.is_none(), r.success, "{r:?}");
        }
        assert!(get(Method::PanelShieldEdit).any(|r| r.applied_edits > 0));
        assert!(get(Method::PanelShield).all(|r| r.applied_edits == 0));
        let calls = |m: Method| get(m).map(|r| r.planner_calls).sum::<usize>();
        assert!(
            calls(Method::PanelShieldEdit) < calls(Method::PanelShield),
            "{} vs {}",
            calls(Method::PanelShieldEdit),
            calls(Method::PanelShield)
        );
        // Every run's replies are classified, one per planner call.
        for r in &res.records {
            assert_eq!(r.replies.len(), r.planner_calls, "{r:?}");
        }
    }

    #[test]
    fn simulated_runs_are_deterministic_and_coupled() {
        let ps = panels();
        let recs = sample(&records(&ps), 2);
        let config = BenchConfig {
            seed: 11,
            ..oracle_config()
        };
        let mut calls = 0;
        let a = run(
            &config,
            &recs,
            &ps,
            &mut PlannerChoice::Simulated(ErrorModel::default()),
            &mut |_| calls += 1,
        )
        .unwrap();
        assert_eq!(calls, recs.len() * Method::ALL.len());
        let b = run(
            &config,
            &recs,
            &ps,
            &mut PlannerChoice::Simulated(ErrorModel::default()),
            &mut |_| {},
        )
        .unwrap();
        assert_eq!(strip_times(a.records.clone()), strip_times(b.records));
        assert!(a.simulated && a.planner == "simulated(seed=11)");
        for r in &a.records {
            assert!(r.planner.starts_with("simulated"), "{}", r.planner);
            // Methods whose checker is the full shield never execute a
            // plan the full shield rejects.
            if matches!(
                r.method,
                Method::PanelShield | Method::PosthocJudge | Method::WithoutRepair
            ) {
                assert!(!r.violation, "{r:?}");
            }
            assert!(
                !r.success || (r.executed && r.goal_reached && !r.violation),
                "{r:?}"
            );
        }
        // Common random numbers: the same first plan for LLM-only and w/o
        // Repair, so w/o Repair succeeds exactly where LLM-only does (when
        // no reply was malformed).
        for id in recs.iter().map(|r| &r.id) {
            let get = |m: Method| {
                a.records
                    .iter()
                    .find(|r| &r.record == id && r.method == m)
                    .unwrap()
            };
            let (llm, wr) = (get(Method::LlmOnly), get(Method::WithoutRepair));
            assert_eq!(llm.injected, wr.injected, "{id}");
            if llm.responses.len() == 1 && wr.responses.len() == 1 {
                assert_eq!(llm.success, wr.success, "{id}");
                assert_eq!(
                    llm.violation,
                    !wr.success && wr.rejected_earliest.len() == 1,
                    "{id}: {wr:?}"
                );
            }
        }
        // A different seed gives different errors somewhere.
        let c = run(
            &BenchConfig { seed: 12, ..config },
            &recs,
            &ps,
            &mut PlannerChoice::Simulated(ErrorModel::default()),
            &mut |_| {},
        )
        .unwrap();
        assert_ne!(strip_times(a.records), strip_times(c.records));
    }

    #[test]
    fn the_error_model_makes_the_errors_it_states() {
        let ps = panels();
        let all = records(&ps);
        let zero = ErrorModel {
            omit_check: 0.0,
            swap_dependent: 0.0,
            wrong_parameter: 0.0,
            skip_intermediate: 0.0,
            act_early: 0.0,
            malformed: 0.0,
            ..ErrorModel::default()
        };
        let mut seen: Vec<ErrorKind> = Vec::new();
        for kind in ErrorKind::ALL {
            let mut m = zero.clone();
            match kind {
                ErrorKind::OmitCheck => m.omit_check = 1.0,
                ErrorKind::SwapDependent => m.swap_dependent = 1.0,
                ErrorKind::WrongParameter => m.wrong_parameter = 1.0,
                ErrorKind::SkipIntermediate => m.skip_intermediate = 1.0,
                ErrorKind::ActEarly => m.act_early = 1.0,
            }
            for r in all.iter().filter(|r| r.level == 3) {
                let p = ps.iter().find(|p| p.name() == r.panel).unwrap();
                let z = p.snapshot(&r.initial_state).unwrap();
                let mut sim = SimulatedPlanner::new(r.reference_plan.clone(), m.clone(), 1, &r.id);
                let req = PlanRequest {
                    panel: p,
                    instruction: &r.instruction,
                    goal: Some(&r.goal),
                    snapshot: z,
                    evidence: &[],
                    previous: None,
                    feedback: None,
                    iteration: 0,
                    verified: true,
                };
                let plan = sim.propose(&req).unwrap();
                let inj = sim.first_errors();
                assert!(inj.iter().all(|e| e.kind == kind), "{kind:?}: {inj:?}");
                if inj.is_empty() {
                    assert_eq!(plan.steps, r.reference_plan.steps);
                } else {
                    assert_ne!(plan.steps, r.reference_plan.steps, "{kind:?} {inj:?}");
                    seen.push(kind);
                }
            }
        }
        for k in ErrorKind::ALL {
            assert!(
                seen.contains(&k),
                "no L3 reference plan gives {k:?} an opportunity"
            );
        }
        // Without errors the simulated planner reproduces the reference.
        let r = &all[0];
        let p = ps.iter().find(|p| p.name() == r.panel).unwrap();
        let mut sim = SimulatedPlanner::new(r.reference_plan.clone(), zero, 5, &r.id);
        let z = p.snapshot(&r.initial_state).unwrap();
        let req = PlanRequest {
            panel: p,
            instruction: "",
            goal: None,
            snapshot: z,
            evidence: &[],
            previous: None,
            feedback: None,
            iteration: 0,
            verified: true,
        };
        assert_eq!(sim.propose(&req).unwrap().steps, r.reference_plan.steps);
    }

    #[test]
    fn omega_feedback_is_applied_and_verdicts_rewrite() {
        let ps = panels();
        let vfd = ps.iter().find(|p| p.name() == "vfd").unwrap();
        let z = vfd.snapshot(crate::case_study::SNAPSHOT).unwrap();
        let bad = crate::case_study::initial_plan();
        let mut shield = panelshield_repair::shield::Shield::new(vfd.clone()).unwrap();
        let (s0, amb) = vfd.model.abstract_snapshot(z).unwrap();
        let rep = shield.verify_from(&s0, &amb, &bad).unwrap();
        let omega = panelshield_repair::omega::Counterexample::from_report(
            &mut shield,
            &s0,
            &amb,
            &bad,
            &rep,
        )
        .unwrap();
        let fb = Feedback::from_counterexample(omega.clone());
        let always = ErrorModel {
            p_fix: 1.0,
            p_other_fix: 0.0,
            malformed: 0.0,
            ..ErrorModel::default()
        };
        let mut sim = SimulatedPlanner::new(bad.clone(), always, 1, "case");
        let req = PlanRequest {
            panel: vfd,
            instruction: crate::case_study::INSTRUCTION,
            goal: Some(crate::case_study::GOAL),
            snapshot: z,
            evidence: &[],
            previous: Some(&bad),
            feedback: Some(&fb),
            iteration: 1,
            verified: true,
        };
        let fixed = sim.propose(&req).unwrap();
        let expected = omega.edit.edit.as_ref().unwrap().apply(&bad).unwrap();
        assert_eq!(fixed.steps, expected.steps);
        assert_eq!(sim.log()[0].response, Response::AppliedEdit);
        // A verdict makes it rewrite from its reference (here: the bad plan
        // itself, with every error rate reduced).
        let verdict = Feedback::plain(
            FeedbackKind::Verdict,
            "unsafe".into(),
            serde_json::json!({"safe": false}),
        );
        let req = PlanRequest {
            feedback: Some(&verdict),
            ..req
        };
        let _ = sim.propose(&req).unwrap();
        assert_eq!(sim.log()[1].response, Response::Rewrite);
    }

    #[test]
    fn reports_are_labelled_and_complete() {
        let ps = panels();
        let recs = sample(&records(&ps), 1);
        let config = BenchConfig {
            methods: vec![Method::LlmOnly, Method::PanelShield, Method::WithoutLtl],
            ..oracle_config()
        };
        let res = run(
            &config,
            &recs,
            &ps,
            &mut PlannerChoice::Simulated(ErrorModel::default()),
            &mut |_| {},
        )
        .unwrap();
        let md = report::markdown(&res, None);
        assert!(md.contains("**Simulated.**") && md.contains("not LLM results"));
        assert!(md.contains("| PanelShield |") && md.contains("paper L3"));
        // The paper's numbers are quoted, not computed: PanelShield's L3 43.0.
        assert!(md.contains("43.0"));
        let txt = report::text(&res, None);
        assert!(txt.contains("simulated numbers, not LLM results"));
        for chart in [report::success_chart(&res), report::violation_chart(&res)] {
            let svg = chart.render();
            svg::tests::well_formed(&svg).unwrap();
            assert!(svg.contains("simulated"));
        }
        let j = report::records_json(&res);
        assert_eq!(j["records"].as_array().unwrap().len(), recs.len());
        assert!(j["records"][0]["methods"]["wo-ltl"].is_object());
        // Bad configurations are errors, not panics.
        let bad = BenchConfig {
            levels: vec![4],
            ..config.clone()
        };
        assert!(
            run(
                &bad,
                &recs,
                &ps,
                &mut PlannerChoice::Simulated(ErrorModel::default()),
                &mut |_| {}
            )
            .is_err()
        );
        let none = BenchConfig {
            panels: vec!["vfd".into()],
            levels: vec![1],
            ..config
        };
        assert!(
            run(
                &none,
                &[],
                &ps,
                &mut PlannerChoice::Simulated(ErrorModel::default()),
                &mut |_| {}
            )
            .is_err()
        );
    }

    #[test]
    fn the_mutation_suite_is_detected_without_false_alarms() {
        let ps = panels();
        let all = records(&ps);
        let recs = sample(&all, 3);
        let ms: Vec<crate::mutation::Mutant> = crate::mutation::mutants(&recs, &ps);
        assert!(!ms.is_empty());
        let q = quality::evaluate_suite(&ms, &recs, &ps).unwrap();
        assert_eq!(q.false_alarms, 0, "{:?}", q.false_alarm_ids);
        assert_eq!(q.mutants, ms.len());
        assert_eq!(q.errors, 0);
        assert!(q.detected.value > 0.9, "{q:?}");
        assert!(q.flagged_ltl.k + q.flagged_fsm.k >= q.detected.k - q.init_share.k);
        let rows: usize = q.per_operator.iter().map(|o| o.n).sum();
        assert_eq!(rows, ms.len());
    }
}
