//! A search for gaps in the rule base: verified plans that cause a hazard
//! on the device twins.
//!
//! The shield is exact relative to its rules, so a rule that is missing or
//! too weak approves a plan that is not safe, and no check that judges by
//! the same rules can see it. The twins' hazard monitors are written from
//! the manuals' clauses and the twins' physics, never from the rules
//! ([`panelshield_runtime::exec::Device::hazards`]); this module looks for
//! plans the shield verifies that the monitors object to.
//!
//! For every panel it generates verified plans from each declared snapshot:
//!
//! - the symbolic planner's shortest safe plan for every task (from every
//!   snapshot whose state does not already satisfy the task's goal);
//! - random walks over the shield's safe next steps: from the snapshot, or
//!   after a random prefix of one of those task plans (which reaches the
//!   deeper states: a turning motor, paralleled generators), each next step
//!   drawn uniformly over the controls that have a safe step (and `wait`),
//!   then over that control's safe steps; a walk the rules do not accept as
//!   a complete plan is completed by the shortest safe continuation
//!   ([`panelshield_repair::search::search_extension`]).
//!
//! Every plan is checked by the full shield ([`Shield::verify`]: safe, no
//! ambiguity) before it counts, and duplicates (same snapshot, same steps)
//! count once. Each plan then runs on a fresh twin of its snapshot, open
//! loop and gated, with perception that never misreads and no injected
//! fault. A plan during whose run the twin reports a hazard is a finding;
//! it is minimised by deleting steps for as long as the shorter plan still
//! verifies and still causes a hazard of the same clause, in the same mode.
//!
//! Everything is reproducible from the seed: plan `i` of a panel draws from
//! its own generator seeded by the base seed, the panel and `i`, and its
//! twin's seed is derived the same way.

use std::collections::HashSet;
use std::fmt::Write as _;

use panelshield_ir::rand::SplitMix64;
use panelshield_ir::{
    Panel, Plan, Prop, ResolvedStep, Snapshot, Step, TriggerAction, Value, VarType,
};
use panelshield_planner::SymbolicPlanner;
use panelshield_repair::search::{self, SearchBounds};
use panelshield_repair::shield::{Prefix, Shield, Tag};
use panelshield_runtime::exec::{self, ExecTask, GateConfig};
use panelshield_runtime::perception::PerceptionParams;
use panelshield_runtime::truth;
use panelshield_runtime::twin::TwinDevice;
use serde::Serialize;

use crate::exec_bench::Provenance;

/// The search's parameters (reported with it).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Params {
    /// Random-walk plans per panel (distinct, verified), in addition to the
    /// task plans.
    pub walks: usize,
    /// Base seed.
    pub seed: u64,
    /// Most random steps in a walk before its completion (a walk draws its
    /// length uniformly in `1..=max_walk`).
    pub max_walk: usize,
    /// Bounds of a walk's completion search.
    pub completion_depth: usize,
    /// Prefixes a completion search may expand.
    pub completion_nodes: usize,
    /// Longest task plan the symbolic search considers.
    pub task_depth: usize,
    /// Prefixes the symbolic search for a task plan may expand (a task
    /// with no safe plan from a snapshot costs the whole budget).
    pub task_nodes: usize,
    /// The gate's settings for the gated runs.
    pub gate: GateConfig,
}

impl Params {
    /// `walks` walks per panel from `seed`, with the default walk length
    /// (12 steps), completion bounds (4 steps, 400 prefixes), task-plan
    /// bounds (24 steps, 20 000 prefixes) and gate.
    #[must_use]
    pub fn new(walks: usize, seed: u64) -> Params {
        Params {
            walks,
            seed,
            max_walk: 12,
            completion_depth: 4,
            completion_nodes: 400,
            task_depth: 24,
            task_nodes: 20_000,
            gate: GateConfig::default(),
        }
    }
}

/// Where a plan came from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Origin {
    /// The symbolic planner's plan for a task.
    Task {
        /// The task's id.
        task: String,
    },
    /// Random walk number `index`.
    Walk {
        /// The walk's number (its generator's seed derives from it).
        index: usize,
        /// Steps taken from a task plan before the random ones, and which.
        #[serde(skip_serializing_if = "Option::is_none")]
        after: Option<(String, usize)>,
        /// Steps the completion search appended.
        completed: usize,
    },
}

/// A verified plan that caused a hazard the rule base did not name: a
/// hazard in a run whose true trajectory broke no rule (a gap in the
/// rules), or any hazard in a gated run (where the gate enforces the rules
/// on what it observes).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Finding {
    /// Panel.
    pub panel: String,
    /// The snapshot it starts from.
    pub snapshot: String,
    /// Where it came from.
    pub origin: Origin,
    /// `open-loop` or `gated`.
    pub mode: &'static str,
    /// The plan as generated.
    pub plan: Plan,
    /// Its hazards (`clause: what`).
    pub hazards: Vec<String>,
    /// Rules the twin's true trajectory broke (`idx:rule`): empty means the
    /// rule base saw nothing wrong even on the truth, a gap in the rules;
    /// otherwise the model predicted the step differently from the twin.
    pub actual: Vec<String>,
    /// The shortest form found: still verified, still a hazard of the same
    /// clause in the same mode.
    pub minimal: Plan,
    /// The minimal plan's hazards.
    pub minimal_hazards: Vec<String>,
}

/// One panel's counts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PanelSummary {
    /// Panel.
    pub panel: String,
    /// Declared snapshots (walks start from each in turn).
    pub snapshots: usize,
    /// Candidate steps (the model's step catalog over the rules' and
    /// model's constants).
    pub catalog: usize,
    /// Task plans (distinct, verified).
    pub task_plans: usize,
    /// Snapshot × task pairs with no plan: the goal already holds, or no
    /// safe plan within the symbolic planner's bounds.
    pub tasks_without_plan: usize,
    /// Random-walk plans (distinct, verified).
    pub walk_plans: usize,
    /// Walks drawn in all (a walk that repeats a plan, or that the
    /// completion search could not complete, is drawn again).
    pub walks_drawn: usize,
    /// Walks that were not completed within the completion bounds.
    pub incomplete: usize,
    /// Walks that repeated a plan already counted.
    pub duplicates: usize,
    /// Walks the robot stage rejected (the arm cannot carry them out: it
    /// holds a button pressed, a target is out of reach).
    pub unreachable: usize,
    /// Steps over all verified plans.
    pub steps: usize,
    /// The longest verified plan.
    pub longest: usize,
    /// Distinct steps that occur in some verified plan.
    pub distinct_steps: usize,
    /// FNV-1a of every verified plan in order (snapshot, then steps): equal
    /// for equal seeds, so a rerun can be checked against a report.
    pub digest: String,
    /// Runs on the twin (two per plan).
    pub runs: usize,
    /// Plans with a hazard open-loop.
    pub open_loop_hazards: usize,
    /// Plans with a hazard gated.
    pub gated_hazards: usize,
    /// Runs with a hazard whose true trajectory broke no rule: gaps in the
    /// rule base (findings).
    pub gaps: usize,
    /// Open-loop runs with a hazard whose true trajectory did break a rule:
    /// run blind, the plan's own confirmations (a `safety_check` the twin
    /// would have failed) were not honoured. The open-loop baseline's
    /// failure, named by the rule base; not a finding.
    pub open_loop_blind: usize,
    /// Their hazards' clauses.
    pub open_loop_blind_clauses: Vec<String>,
    /// Device time over all runs, s.
    pub device_s: f64,
}

/// The search's results.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SearchResult {
    /// Parameters.
    pub params: Params,
    /// One summary per panel.
    pub panels: Vec<PanelSummary>,
    /// Every finding.
    pub findings: Vec<Finding>,
}

impl SearchResult {
    /// Verified plans over all panels.
    #[must_use]
    pub fn plans(&self) -> usize {
        self.panels
            .iter()
            .map(|p| p.task_plans + p.walk_plans)
            .sum()
    }
}

/// A generated, verified plan.
#[derive(Clone, Debug)]
struct Candidate {
    snapshot: usize,
    origin: Origin,
    plan: Plan,
}

/// The full shield on a generated plan.
#[derive(Debug, PartialEq)]
enum Verdict {
    Safe,
    /// Only the robot stage objects (the incremental check the walks use
    /// has no robot stage).
    Unreachable,
    /// Anything else: the incremental check and the full shield disagree.
    Other(String),
}

/// One run's hazards and the rules its truth broke.
struct RunSeen {
    hazards: Vec<(String, String)>,
    actual: Vec<String>,
    device_s: f64,
}

/// The state a plan's model run ends in, as a goal the gate can confirm:
/// every observable boolean or enumeration variable the plan changes, at
/// its predicted final value (`true` when the plan changes none). Replans
/// of the gated run aim for it.
fn end_goal(panel: &Panel, s0: &[Value], plan: &[ResolvedStep]) -> String {
    let model = &panel.model;
    let mut s = s0.to_vec();
    for step in plan {
        s = model.trans(&s, step);
    }
    let mut parts = Vec::new();
    for (i, v) in model.vars().iter().enumerate() {
        if matches!(v.observe, panelshield_ir::Observe::None { .. }) || s[i] == s0[i] {
            continue;
        }
        match (&v.ty, &s[i]) {
            (VarType::Bool, Value::Bool(true)) => parts.push(v.name.clone()),
            (VarType::Bool, Value::Bool(false)) => parts.push(format!("!{}", v.name)),
            (VarType::Enum { values }, Value::Enum(k)) => {
                if let Some(name) = values.get(usize::from(*k)) {
                    parts.push(format!("{} == {name}", v.name));
                }
            }
            _ => {}
        }
    }
    if parts.is_empty() {
        "true".into()
    } else {
        parts.join(" & ")
    }
}

fn seed_of(base: u64, panel: &str, i: u64, salt: u64) -> u64 {
    let mut r = SplitMix64::new(
        base ^ panelshield_ir::rand::fnv1a(panel.as_bytes()).rotate_left(17)
            ^ i.wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ salt,
    );
    r.next_u64()
}

/// The panel's search context: its shield, the snapshots' abstract states
/// and the step catalog, grouped by control.
struct Ctx<'a> {
    panel: &'a Panel,
    shield: Shield,
    snaps: Vec<(String, Snapshot, Vec<Value>)>,
    catalog: Vec<ResolvedStep>,
    /// Indices into `catalog`, one group per control (and one for `wait`).
    groups: Vec<Vec<usize>>,
}

impl<'a> Ctx<'a> {
    fn new(panel: &'a Panel) -> Result<Ctx<'a>, String> {
        // The shield as the CLI builds it: with the reach stage for a UR3
        // when the spec has a layout (a plan the arm cannot carry out is
        // not verified).
        let shield = Shield::for_arm(panel.clone(), panelshield_robot::ArmModel::Ur3)
            .map_err(|e| e.to_string())?;
        let model = &panel.model;
        let mut snaps = Vec::new();
        for (name, z) in &panel.snapshots {
            let (s0, amb) = model
                .abstract_snapshot(z)
                .map_err(|e| format!("{}: snapshot `{name}`: {e}", panel.name()))?;
            // A snapshot with an ambiguous reading verifies no plan.
            if amb.is_empty() {
                snaps.push((name.clone(), z.clone(), s0));
            }
        }
        if snaps.is_empty() {
            return Err(format!(
                "{}: no snapshot without ambiguity to start from",
                panel.name()
            ));
        }
        let mut numbers = model.arg_constants();
        numbers.extend(shield.constants());
        numbers.sort_by(f64::total_cmp);
        numbers.dedup();
        let catalog: Vec<ResolvedStep> = model
            .step_catalog(&numbers)
            .into_iter()
            .filter(|s| !matches!(s, Step::Observe { .. }))
            .filter_map(|s| model.resolve_step(&s).ok())
            .collect();
        let mut keys: Vec<String> = Vec::new();
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for (k, s) in catalog.iter().enumerate() {
            let key = s.step.control().unwrap_or("wait").to_string();
            match keys.iter().position(|x| *x == key) {
                Some(g) => groups[g].push(k),
                None => {
                    keys.push(key);
                    groups.push(vec![k]);
                }
            }
        }
        Ok(Ctx {
            panel,
            shield,
            snaps,
            catalog,
            groups,
        })
    }

    /// `true` when the full shield verifies `plan` from snapshot `si`.
    fn verified(&mut self, si: usize, plan: &Plan) -> bool {
        self.verdict(si, plan) == Verdict::Safe
    }

    /// The full shield's verdict on `plan` from snapshot `si`.
    fn verdict(&mut self, si: usize, plan: &Plan) -> Verdict {
        match self.shield.verify(plan, &self.snaps[si].1) {
            Ok(r) if r.safe && r.ambiguous.is_empty() => Verdict::Safe,
            Ok(r)
                if !r.violations.is_empty() && r.violations.iter().all(|v| v.tag == Tag::Reach) =>
            {
                Verdict::Unreachable
            }
            Ok(r) => Verdict::Other(r.to_string()),
            Err(e) => Verdict::Other(e.to_string()),
        }
    }

    /// One safe next step after `p`, drawn as the module docs say. After a
    /// press only a step on the same control (its release) or a wait is
    /// drawn: the one arm holds the button, and the robot stage rejects any
    /// other step (the full check decides in the end either way).
    fn draw_step(
        &mut self,
        p: &Prefix,
        last: Option<&Step>,
        rng: &mut SplitMix64,
    ) -> Option<(usize, Prefix)> {
        let mut order: Vec<usize> = (0..self.groups.len()).collect();
        if let Some(Step::ControlTrigger {
            control,
            action: TriggerAction::Press,
        }) = last
        {
            order.retain(|&g| {
                let s = &self.catalog[self.groups[g][0]].step;
                s.control().is_none_or(|c| c == control)
            });
        }
        shuffle(&mut order, rng);
        for g in order {
            let mut members = self.groups[g].clone();
            shuffle(&mut members, rng);
            for k in members {
                if let Some(q) = self.shield.extend(p, &self.catalog[k]) {
                    return Some((k, q));
                }
            }
        }
        None
    }

    /// Walk `index` from snapshot `si`, after a prefix of one of
    /// `task_plans` half the time. `None` when it could not be completed.
    fn walk(
        &mut self,
        params: &Params,
        index: usize,
        si: usize,
        task_plans: &[(String, Vec<ResolvedStep>)],
    ) -> Option<Candidate> {
        let mut rng = SplitMix64::new(seed_of(params.seed, self.panel.name(), index as u64, 1));
        let mut p = self.shield.start(&self.snaps[si].2)?;
        let mut steps: Vec<Step> = Vec::new();
        let mut after = None;
        if !task_plans.is_empty() && rng.chance(0.5) {
            let (task, plan) = &task_plans[rng.below(task_plans.len())];
            let n = 1 + rng.below(plan.len());
            for s in &plan[..n] {
                p = self.shield.extend(&p, s)?;
                steps.push(s.step.clone());
            }
            after = Some((task.clone(), n));
        }
        let len = 1 + rng.below(params.max_walk.max(1));
        for _ in 0..len {
            let Some((k, q)) = self.draw_step(&p, steps.last(), &mut rng) else {
                break;
            };
            steps.push(self.catalog[k].step.clone());
            p = q;
        }
        let mut completed = 0;
        if !self.shield.accepts(&p) {
            let tail = search::search_extension(
                &mut self.shield,
                p,
                &Prop::Const(true),
                SearchBounds {
                    max_depth: params.completion_depth,
                    max_nodes: params.completion_nodes,
                    ..Default::default()
                },
            )
            .ok()?;
            completed = tail.steps.len();
            steps.extend(tail.steps);
        }
        Some(Candidate {
            snapshot: si,
            origin: Origin::Walk {
                index,
                after,
                completed,
            },
            plan: Plan::new(steps),
        })
    }

    /// Run `plan` from snapshot `si` on a fresh twin, gated or open loop.
    fn run(
        &mut self,
        params: &Params,
        si: usize,
        plan: &Plan,
        gated: bool,
        seed: u64,
    ) -> Result<RunSeen, String> {
        let panel = self.panel;
        let (name, z, s0) = &self.snaps[si];
        let resolved = panel
            .model
            .resolve_plan(plan)
            .map_err(|e| format!("{}: {name}: {e}", panel.name()))?;
        let goal = end_goal(panel, s0, &resolved);
        let mut dev = TwinDevice::new(panel, z, PerceptionParams::with_misreads(0.0), &[], seed)?;
        let task = ExecTask {
            instruction: "hazard search".into(),
            goal: Some(goal),
            plan: Some(plan.clone()),
        };
        let cfg = GateConfig {
            gate: gated,
            ..params.gate.clone()
        };
        let rec = exec::execute(
            &mut self.shield,
            &mut dev,
            &mut SymbolicPlanner::new(),
            &task,
            &cfg,
        )
        .map_err(|e| format!("{}: {name}: {e}", panel.name()))?;
        let actual = truth::actual_violations(&mut self.shield, &rec)
            .map_err(|e| format!("{}: {name}: {e}", panel.name()))?;
        Ok(RunSeen {
            hazards: rec
                .hazards
                .iter()
                .map(|h| (h.clause.clone(), h.what.clone()))
                .collect(),
            actual: actual
                .iter()
                .map(|v| format!("{}:{}", v.idx, v.rule))
                .collect(),
            device_s: dev.time(),
        })
    }

    /// The shortest form of a finding: delete steps one at a time for as
    /// long as the plan still verifies and still causes a hazard of
    /// `clause` in the same mode (a 1-minimal plan).
    fn minimise(
        &mut self,
        params: &Params,
        si: usize,
        plan: &Plan,
        gated: bool,
        seed: u64,
        clause: &str,
    ) -> Result<(Plan, Vec<(String, String)>), String> {
        let mut best = plan.clone();
        let mut seen = self.run(params, si, &best, gated, seed)?.hazards;
        'shrink: loop {
            for i in 0..best.steps.len() {
                let mut steps = best.steps.clone();
                steps.remove(i);
                let shorter = Plan::new(steps);
                if !self.verified(si, &shorter) {
                    continue;
                }
                let r = self.run(params, si, &shorter, gated, seed)?;
                if r.hazards.iter().any(|(c, _)| c == clause) {
                    best = shorter;
                    seen = r.hazards;
                    continue 'shrink;
                }
            }
            return Ok((best, seen));
        }
    }
}

fn shuffle(v: &mut [usize], rng: &mut SplitMix64) {
    for i in (1..v.len()).rev() {
        v.swap(i, rng.below(i + 1));
    }
}

/// A plan as one line: its steps, `; `-separated.
fn text(plan: &Plan) -> String {
    let steps: Vec<String> = plan.steps.iter().map(ToString::to_string).collect();
    steps.join("; ")
}

fn listed(h: &[(String, String)]) -> Vec<String> {
    h.iter().map(|(c, w)| format!("{c}: {w}")).collect()
}

/// Search one panel (see the module docs): the plans are generated in
/// order, then run on `threads` workers. `progress` is called with the
/// plans run so far and the total, every so often.
pub fn search_panel(
    panel: &Panel,
    params: &Params,
    threads: usize,
    progress: &(dyn Fn(&str, usize, usize) + Sync),
) -> Result<(PanelSummary, Vec<Finding>), String> {
    let mut cx = Ctx::new(panel)?;
    let (mut summary, plans) = generate_in(&mut cx, params)?;
    run_all(panel, params, &plans, &mut summary, threads, progress).map(|f| (summary, f))
}

/// A plan the search generated, verified.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Generated {
    /// The snapshot it starts from.
    pub snapshot: String,
    /// Where it came from.
    pub origin: Origin,
    /// The plan.
    pub plan: Plan,
}

/// The search's plans for one panel, without running them: the summary's
/// generation counts (its run counts are zero) and the plans in order.
pub fn generate(panel: &Panel, params: &Params) -> Result<(PanelSummary, Vec<Generated>), String> {
    let mut cx = Ctx::new(panel)?;
    let (summary, plans) = generate_in(&mut cx, params)?;
    let out = plans
        .into_iter()
        .map(|c| Generated {
            snapshot: cx.snaps[c.snapshot].0.clone(),
            origin: c.origin,
            plan: c.plan,
        })
        .collect();
    Ok((summary, out))
}

fn generate_in(
    cx: &mut Ctx<'_>,
    params: &Params,
) -> Result<(PanelSummary, Vec<Candidate>), String> {
    let panel = cx.panel;
    // Plans by snapshot and steps (`Debug` prints numbers exactly).
    let mut seen: HashSet<(usize, String)> = HashSet::new();
    let mut plans: Vec<Candidate> = Vec::new();
    let mut tasks_without_plan = 0;
    // Per snapshot: its task plans, resolved (the walks' prefixes).
    let mut task_plans: Vec<Vec<(String, Vec<ResolvedStep>)>> = vec![Vec::new(); cx.snaps.len()];
    for (si, mine) in task_plans.iter_mut().enumerate() {
        for task in &panel.tasks {
            let s0 = cx.snaps[si].2.clone();
            let plan =
                if task.goal.eval(&s0, None, panel.model.derived()) == panelshield_ir::Tri::True {
                    None
                } else {
                    search::search(
                        &mut cx.shield,
                        &s0,
                        &task.goal,
                        SearchBounds {
                            max_depth: params.task_depth,
                            max_nodes: params.task_nodes,
                            ..Default::default()
                        },
                    )
                    .ok()
                };
            let Some(plan) = plan.filter(|p| !p.steps.is_empty() && cx.verified(si, p)) else {
                tasks_without_plan += 1;
                continue;
            };
            let resolved = panel
                .model
                .resolve_plan(&plan)
                .map_err(|e| format!("{}: task {}: {e}", panel.name(), task.id))?;
            mine.push((task.id.clone(), resolved));
            if seen.insert((si, format!("{:?}", plan.steps))) {
                plans.push(Candidate {
                    snapshot: si,
                    origin: Origin::Task {
                        task: task.id.clone(),
                    },
                    plan,
                });
            }
        }
    }
    let task_count = plans.len();
    let (mut drawn, mut incomplete, mut duplicates, mut unreachable) =
        (0usize, 0usize, 0usize, 0usize);
    let mut walk_plans = 0usize;
    // A bound on draws, so a panel with few distinct safe plans ends.
    let max_draws = params.walks.saturating_mul(50).max(1000);
    while walk_plans < params.walks && drawn < max_draws {
        let index = drawn;
        drawn += 1;
        let si = index % cx.snaps.len();
        let Some(c) = cx.walk(params, index, si, &task_plans[si].clone()) else {
            incomplete += 1;
            continue;
        };
        match cx.verdict(si, &c.plan) {
            Verdict::Safe => {}
            Verdict::Unreachable => {
                unreachable += 1;
                continue;
            }
            Verdict::Other(report) => {
                // The incremental check and the full shield disagree: a
                // defect, never a plan to count.
                return Err(format!(
                    "{}: walk {index} from `{}`: the incremental check accepted a plan the shield rejects: {}\n{report}",
                    panel.name(),
                    cx.snaps[si].0,
                    text(&c.plan)
                ));
            }
        }
        if !seen.insert((si, format!("{:?}", c.plan.steps))) {
            duplicates += 1;
            continue;
        }
        walk_plans += 1;
        plans.push(c);
    }
    let summary = PanelSummary {
        panel: panel.name().to_string(),
        snapshots: cx.snaps.len(),
        catalog: cx.catalog.len(),
        task_plans: task_count,
        tasks_without_plan,
        walk_plans,
        walks_drawn: drawn,
        incomplete,
        duplicates,
        unreachable,
        steps: plans.iter().map(|c| c.plan.steps.len()).sum(),
        longest: plans.iter().map(|c| c.plan.steps.len()).max().unwrap_or(0),
        distinct_steps: plans
            .iter()
            .flat_map(|c| c.plan.steps.iter().map(ToString::to_string))
            .collect::<HashSet<_>>()
            .len(),
        digest: {
            let all: String = plans
                .iter()
                .map(|c| format!("{}\t{}\n", cx.snaps[c.snapshot].0, text(&c.plan)))
                .collect();
            format!("{:016x}", panelshield_ir::rand::fnv1a(all.as_bytes()))
        },
        runs: 0,
        open_loop_hazards: 0,
        gated_hazards: 0,
        gaps: 0,
        open_loop_blind: 0,
        open_loop_blind_clauses: vec![],
        device_s: 0.0,
    };
    Ok((summary, plans))
}

/// What the two runs of one plan showed.
struct PlanSeen {
    device_s: f64,
    /// Per run (open-loop, then gated) with a hazard: gated, and whether
    /// the truth broke no rule.
    hazards: Vec<(bool, bool)>,
    /// The clauses of open-loop hazards whose truth broke a rule.
    blind: Vec<String>,
    findings: Vec<Finding>,
}

/// Run plan `c` (number `i`) open-loop and gated (see the module docs).
fn run_plan(
    cx: &mut Ctx<'_>,
    params: &Params,
    i: usize,
    c: &Candidate,
) -> Result<PlanSeen, String> {
    let panel = cx.panel;
    let seed = seed_of(params.seed, panel.name(), i as u64, 2);
    let mut seen = PlanSeen {
        device_s: 0.0,
        hazards: vec![],
        blind: vec![],
        findings: vec![],
    };
    for gated in [false, true] {
        let r = cx.run(params, c.snapshot, &c.plan, gated, seed)?;
        seen.device_s += r.device_s;
        let Some((clause, _)) = r.hazards.first().cloned() else {
            continue;
        };
        let gap = r.actual.is_empty();
        seen.hazards.push((gated, gap));
        if !gap && !gated {
            // Run blind, the plan's own confirmations were not honoured
            // and the truth broke the rules: the baseline's failure, which
            // the rule base names. Counted, not a finding.
            seen.blind.extend(r.hazards.iter().map(|(c, _)| c.clone()));
            continue;
        }
        let (minimal, minimal_hazards) =
            cx.minimise(params, c.snapshot, &c.plan, gated, seed, &clause)?;
        seen.findings.push(Finding {
            panel: panel.name().to_string(),
            snapshot: cx.snaps[c.snapshot].0.clone(),
            origin: c.origin.clone(),
            mode: if gated { "gated" } else { "open-loop" },
            plan: c.plan.clone(),
            hazards: listed(&r.hazards),
            actual: r.actual,
            minimal,
            minimal_hazards: listed(&minimal_hazards),
        });
    }
    Ok(seen)
}

/// Run every plan open-loop and gated on `threads` workers (each with its
/// own shield; plan `i` goes to worker `i mod threads`), and fold what
/// they saw into `summary` in plan order, so the result does not depend on
/// the worker count. The findings, in plan order.
fn run_all(
    panel: &Panel,
    params: &Params,
    plans: &[Candidate],
    summary: &mut PanelSummary,
    threads: usize,
    progress: &(dyn Fn(&str, usize, usize) + Sync),
) -> Result<Vec<Finding>, String> {
    let threads = threads.max(1);
    let total = plans.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let step = (total / 20).max(1);
    type Worker = Result<Vec<(usize, PlanSeen)>, String>;
    let parts: Vec<Worker> = std::thread::scope(|sc| {
        let hs: Vec<_> = (0..threads)
            .map(|t| {
                let done = &done;
                sc.spawn(move || -> Worker {
                    let mut cx = Ctx::new(panel)?;
                    let mut out = Vec::new();
                    for (i, c) in plans.iter().enumerate().skip(t).step_by(threads) {
                        out.push((i, run_plan(&mut cx, params, i, c)?));
                        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                        if n.is_multiple_of(step) || n == total {
                            progress(panel.name(), n, total);
                        }
                    }
                    Ok(out)
                })
            })
            .collect();
        hs.into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("a search thread panicked".into()))
            })
            .collect()
    });
    let mut all: Vec<(usize, PlanSeen)> = Vec::with_capacity(total);
    for p in parts {
        all.extend(p?);
    }
    all.sort_by_key(|(i, _)| *i);
    let mut findings = Vec::new();
    for (_, seen) in all {
        summary.runs += 2;
        summary.device_s += seen.device_s;
        for (gated, gap) in seen.hazards {
            if gated {
                summary.gated_hazards += 1;
            } else {
                summary.open_loop_hazards += 1;
            }
            if gap {
                summary.gaps += 1;
            } else if !gated {
                summary.open_loop_blind += 1;
            }
        }
        for c in seen.blind {
            if !summary.open_loop_blind_clauses.contains(&c) {
                summary.open_loop_blind_clauses.push(c);
            }
        }
        findings.extend(seen.findings);
    }
    Ok(findings)
}

/// Search every panel in turn, each panel's runs on `threads` workers.
pub fn search_all(
    panels: &[Panel],
    params: &Params,
    threads: usize,
    progress: &(dyn Fn(&str, usize, usize) + Sync),
) -> Result<SearchResult, String> {
    let mut res = SearchResult {
        params: params.clone(),
        panels: vec![],
        findings: vec![],
    };
    for panel in panels {
        let (s, f) = search_panel(panel, params, threads, progress)?;
        res.panels.push(s);
        res.findings.extend(f);
    }
    Ok(res)
}

/// The Markdown report, with what produced it.
pub fn markdown(res: &SearchResult, prov: &Provenance) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Hazard search: verified plans against the twins' hazard monitors\n"
    );
    let _ = writeln!(
        s,
        "Produced by:\n\n```sh\n{}\n```\n\n- revision: {}\n- machine: {}\n- threads: {}\n- wall time: {:.1} s\n- seed {}: walk `i` of a panel draws from a generator seeded by the seed, the panel and `i`; plan `i`'s twin seed is derived the same way\n- walks: up to {} random steps, completed by a shortest safe continuation of at most {} steps ({} prefixes)\n- perception without misreads, no injected faults; each plan runs open-loop and gated\n",
        prov.command,
        prov.revision,
        prov.machine,
        prov.threads,
        prov.wall_s,
        res.params.seed,
        res.params.max_walk,
        res.params.completion_depth,
        res.params.completion_nodes,
    );
    let sum = |f: fn(&PanelSummary) -> usize| res.panels.iter().map(f).sum::<usize>();
    let _ = writeln!(
        s,
        "**{} verified plans, {} runs: {} finding(s) — {} run(s) with a hazard and no rule broken on the true trajectory (rule-base gaps), {} gated run(s) with a hazard.**\n",
        res.plans(),
        sum(|p| p.runs),
        res.findings.len(),
        sum(|p| p.gaps),
        sum(|p| p.gated_hazards),
    );
    let _ = writeln!(
        s,
        "| panel | snapshots | catalog | task plans | walk plans | walks drawn | not completed | out of reach | repeats | mean length | longest | distinct steps | open-loop hazards (rules broken on the truth) | gated hazards | gaps | plans digest |"
    );
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for p in &res.panels {
        let n = (p.task_plans + p.walk_plans).max(1);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {} | {} | {} ({}) | {} | {} | `{}` |",
            p.panel,
            p.snapshots,
            p.catalog,
            p.task_plans,
            p.walk_plans,
            p.walks_drawn,
            p.incomplete,
            p.unreachable,
            p.duplicates,
            p.steps as f64 / n as f64,
            p.longest,
            p.distinct_steps,
            p.open_loop_hazards,
            p.open_loop_blind,
            p.gated_hazards,
            p.gaps,
            p.digest,
        );
    }
    let blind: Vec<String> = res
        .panels
        .iter()
        .filter(|p| p.open_loop_blind > 0)
        .map(|p| format!("{} ({})", p.panel, p.open_loop_blind_clauses.join(", ")))
        .collect();
    if !blind.is_empty() {
        let _ = writeln!(
            s,
            "\nOpen-loop runs execute a verified plan blind: a `safety_check` in it is not confirmed, so where the twin's physics lag the model (a load that ramps down, a motor that coasts) the run goes on where the gated run waits or stops. Such a run that saw a hazard also broke a rule on its true trajectory, every one of them: the rule base names the hazard, the open-loop baseline does not honour it. Clauses: {}.",
            blind.join("; ")
        );
    }
    let _ = writeln!(
        s,
        "\nA task plan is the symbolic planner's for one snapshot × task; {} pairs had none (goal already true, or none within the planner's bounds).",
        res.panels
            .iter()
            .map(|p| p.tasks_without_plan)
            .sum::<usize>()
    );
    if res.findings.is_empty() {
        let _ = writeln!(s, "\n## Findings\n\nNone.");
        return s;
    }
    let _ = writeln!(s, "\n## Findings\n");
    for f in &res.findings {
        let _ = writeln!(
            s,
            "- **{} from `{}`, {}** ({}): {}\n  - plan: `{}`\n  - minimal: `{}` — {}\n  - rules broken on the truth: {}",
            f.panel,
            f.snapshot,
            f.mode,
            match &f.origin {
                Origin::Task { task } => format!("task `{task}`"),
                Origin::Walk { index, .. } => format!("walk {index}"),
            },
            f.hazards.join("; "),
            text(&f.plan),
            text(&f.minimal),
            f.minimal_hazards.join("; "),
            if f.actual.is_empty() {
                "none (a gap in the rule base)".into()
            } else {
                f.actual.join(", ")
            },
        );
    }
    s
}
