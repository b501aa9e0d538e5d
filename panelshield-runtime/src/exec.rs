//! Executing verified plans on a device, under a runtime gate.
//!
//! A verified plan is safe *relative to the device model*. The executor
//! closes the loop with the real device ([`Device`]: observe, actuate,
//! wait): before every step it re-observes the panel and compares the
//! observed abstract state with the state the verified run predicted for
//! that point, it feeds the observed trajectory to the shield's incremental
//! LTL monitors and safety automaton ([`Shield::observe_step`]), and on a
//! deviation it stops actuating and replans from the observed state through
//! the repair loop.
//!
//! # The gate (what it guarantees)
//!
//! - **Confirmed beliefs only.** A belief about the panel is formed per
//!   observable variable from its last `confirm` unambiguous readings
//!   (missing, unreadable, low-confidence or out-of-band readings are
//!   *unknown* and never used), which must agree and be current: the
//!   latest read must be clean for every variable (a belief is never older
//!   than the last read). The panel is re-observed until every variable is
//!   confirmed, at most `max_reads` times, then the gate holds. The
//!   confirmed snapshot (each variable's latest clean reading) is what a
//!   replan starts from.
//! - **No actuation on a contradicted or unknown pre-state.** A step is
//!   actuated only when its pre-state belief agrees with the verified run's
//!   prediction (equal booleans and enumerations; numeric readings that no
//!   constant of the rule base separates) and the shield, extended from the
//!   *observed* history, accepts the step.
//! - **Earliest detection.** Every confirmed observation is fed to the
//!   monitors as the state after the step just taken, so a rule the real
//!   trajectory breaks is reported at that step, and nothing further is
//!   actuated.
//! - **Replan on deviation.** A confirmed observation that stays different
//!   from the prediction after re-observation is a deviation: the executor
//!   replans from the observed snapshot (the repair loop with the
//!   caller's planner, re-verified as always) and continues, at most
//!   `max_replans` times. Every plan the gate runs is a [`VerifiedPlan`]
//!   the loop's fresh shield passed from the observation it starts from.
//!
//! Against *confident* misreads (a wrong value reported above the
//! confidence threshold) the guarantee is probabilistic: a wrong belief
//! needs `confirm` consecutive independent readings of one variable
//! misread to the same value, and that value must be the predicted one. A fault that perception cannot see (a
//! stuck lamp) is outside what any gate can catch.
//!
//! Every read, decision and actuation goes into an [`ExecRecord`]; [`replay`]
//! feeds the recorded reads back through the same gate and must reproduce
//! the same decisions ([`same_decisions`]).
//!
//! Open-loop execution ([`GateConfig::gate`] = false) is the baseline: one
//! read, plan, verify, then every step actuated without looking.

use std::time::Instant;

use panelshield_ir::{
    Ambiguity, Diagnostics, Model, Observe, Plan, PlanErrors, Prop, ResolvedStep, Snapshot,
    SnapshotErrors, Step, StepError, Tri, Value, VarType,
};
use serde::{Deserialize, Serialize};

use panelshield_repair::repair_loop::{self, LoopConfig, LoopVerdict, RepairTask};
use panelshield_repair::shield::{Prefix, RuleRef, Shield, Tag};
use panelshield_repair::{Planner, VerifiedPlan};

/// What a device integration implements: read the panel, act on it, let
/// time pass. A real robot driver implements it in one file.
pub trait Device {
    /// Read the panel now: what perception reports, with confidences.
    fn observe(&mut self) -> Result<Snapshot, DeviceError>;
    /// Carry out one actuation step (press, turn, set, wait); returns when
    /// the robot's motion is done.
    fn actuate(&mut self, step: &Step) -> Result<(), DeviceError>;
    /// Let `seconds` pass without acting (re-observation interval).
    fn wait(&mut self, seconds: f64);
    /// Device time in seconds since the start (a clock for the record).
    fn now(&self) -> f64;
    /// The device's true state in snapshot form, when the device can know it
    /// (a simulation twin); a real device returns `None`. Used only for the
    /// record and for judging actual violations, never for decisions.
    fn ground_truth(&self) -> Option<Snapshot> {
        None
    }
    /// The hazards the device's own physics saw so far, and those of the
    /// state it is in now (a button still held): what a simulated device
    /// judges from the manual's clauses, independently of the rule base. A
    /// real device returns none. Used only for the record, never for
    /// decisions.
    fn hazards(&self) -> Vec<Hazard> {
        Vec::new()
    }
}

/// A hazard a simulated device saw in its own physics (power removed from
/// a turning motor, a breaker opened under load, a pump started cold),
/// written from a manual clause, never from the rule base: a hazard in a
/// run the rules passed is a gap in the rules.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hazard {
    /// Device time, s.
    pub t: f64,
    /// The clause it breaks.
    pub clause: String,
    /// What happened, with the physical values.
    pub what: String,
}

impl Hazard {
    /// A hazard at device time `t` against `clause`.
    pub fn new(t: f64, clause: &str, what: impl Into<String>) -> Hazard {
        Hazard {
            t,
            clause: clause.to_string(),
            what: what.into(),
        }
    }
}

/// A device failure (bad input from the device side, not a finding).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DeviceError {
    /// A snapshot from the device does not fit the panel model (an unknown
    /// name, a wrong type, a value no variable can take).
    #[error("device: malformed snapshot from the device: {0}")]
    MalformedSnapshot(SnapshotErrors),
    /// An exact snapshot (a twin's ground truth) that is malformed or
    /// ambiguous.
    #[error("device: ground truth: {0}")]
    GroundTruth(#[from] TruthError),
    /// The device cannot carry out the step as the model reads it.
    #[error("device: {0}")]
    Step(#[from] StepError),
    /// The device refused or failed a step it was sent.
    #[error("device: {reason}")]
    Refused {
        /// The step, printed.
        step: String,
        /// The device's account.
        reason: String,
    },
    /// A recorded run asked of a replay does not match the record.
    #[error("device: {0}")]
    Replay(String),
    /// Any other failure of the device, its driver or its link.
    #[error("device: {0}")]
    Other(String),
}

/// Why an exact snapshot has no exact abstract state
/// ([`abstract_exact`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TruthError {
    /// The snapshot does not fit the model.
    #[error("{0}")]
    Malformed(SnapshotErrors),
    /// A variable is ambiguous, which an exact snapshot never is.
    #[error("ground truth is ambiguous: {0}")]
    Ambiguous(Ambiguity),
}

/// Gate settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GateConfig {
    /// `false`: open-loop baseline (no re-observation, no comparison).
    pub gate: bool,
    /// Consecutive agreeing reads that form a belief.
    pub confirm: usize,
    /// Most reads at one step boundary before the gate holds (or, for a
    /// stable disagreement, declares a deviation). It bounds how long the
    /// gate waits for a transient to settle: the default, 20 reads
    /// `settle_s` = 0.5 s apart, covers about 14 s of device time (a read
    /// takes time too), more than the slowest transient of the built-in
    /// panels (a 10 s generator run-up or synchronization); a device with
    /// longer transients needs a higher bound or a `wait` step in the plan.
    pub max_reads: usize,
    /// Seconds between reads.
    pub settle_s: f64,
    /// Most replans in one execution.
    pub max_replans: usize,
    /// Planner calls per (re)plan in the repair loop.
    pub max_iters: usize,
}

impl Default for GateConfig {
    fn default() -> GateConfig {
        GateConfig {
            gate: true,
            confirm: 2,
            max_reads: 20,
            settle_s: 0.5,
            max_replans: 3,
            max_iters: 8,
        }
    }
}

/// What to execute.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExecTask {
    /// The operator's instruction (matched against the panel's tasks when
    /// no goal is given).
    pub instruction: String,
    /// The goal proposition.
    pub goal: Option<String>,
    /// A plan to verify, repair if needed, and execute.
    pub plan: Option<Plan>,
}

/// One read of the panel, as the device reported it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Read {
    /// Device time.
    pub t: f64,
    /// The snapshot.
    pub snapshot: Snapshot,
    /// Variables that were ambiguous in it.
    pub unknown: Vec<String>,
}

/// The gate's verdict at one decision point.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
pub enum GateVerdict {
    /// A plan was made (or given) and verified from the observed state.
    Planned {
        /// Steps in it.
        steps: usize,
    },
    /// No safe plan: the repair loop's reason.
    NoPlan {
        /// Why.
        reason: String,
    },
    /// The observation agrees with the prediction.
    Agrees,
    /// Not checked (open-loop execution).
    Unchecked,
    /// A confirmed observation that disagrees with the prediction.
    Deviation {
        /// `variable: predicted → observed`.
        vars: Vec<String>,
    },
    /// No confirmed observation within the read bound.
    Unknown {
        /// The variables that stayed ambiguous or unstable.
        vars: Vec<String>,
    },
    /// The observed trajectory broke rules at this step.
    RuleBroken {
        /// The rules (`"ltl:R-…"` in JSON).
        rules: Vec<RuleRef>,
    },
    /// The step, from the observed history, would break a rule.
    WouldBreak,
    /// Obligations pending at the end (rules not satisfied if it ended).
    Pending {
        /// The LTL rules (`"ltl:R-…"` in JSON).
        rules: Vec<RuleRef>,
    },
    /// The goal holds in the observed final state.
    GoalReached,
}

/// What the executor did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "action", rename_all = "snake_case")]
pub enum ActionTaken {
    /// Actuated the step.
    Actuate {
        /// The step.
        step: Step,
    },
    /// A safety check or observation step, answered by the gate's confirmed
    /// reading (nothing actuated).
    Check {
        /// The step.
        step: Step,
    },
    /// Continue with the next step (after a confirmed observation).
    Continue,
    /// Start executing the plan.
    Execute,
    /// Stop actuating and replan from the observed state.
    Replan,
    /// Stop for good.
    Stop,
    /// Done.
    Finish,
}

/// One decision of the executor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    /// Device time.
    pub t: f64,
    /// Plan segment (0, then one more per replan).
    pub segment: usize,
    /// Step index in the segment's plan (1-based; 0 = before the first).
    pub index: usize,
    /// Reads this decision used: indices into [`ExecRecord::reads`].
    pub reads: Vec<usize>,
    /// The predicted state at this point, shown.
    pub predicted: Option<Vec<(String, String)>>,
    /// The confirmed observed state, shown.
    pub observed: Option<Vec<(String, String)>>,
    /// The verdict.
    pub verdict: GateVerdict,
    /// What was done.
    pub action: ActionTaken,
    /// Wall time of the gate's check, microseconds (not compared on replay).
    pub check_us: f64,
}

/// How the execution ended.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum ExecOutcome {
    /// The goal holds in the observed final state, nothing broken.
    GoalReached,
    /// Open loop: every step actuated (the goal was never looked at).
    Completed,
    /// Stopped: the reason.
    Stopped {
        /// Why.
        reason: String,
    },
    /// Held on an unknown observation.
    Held {
        /// Why.
        reason: String,
    },
    /// The observed trajectory broke a rule.
    Violation {
        /// The rules (`"fsm:…"`, `"ltl:…"` in JSON).
        rules: Vec<RuleRef>,
    },
}

/// Everything one execution did; serializable and replayable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExecRecord {
    /// The panel.
    pub panel: String,
    /// Spec hash.
    pub spec_hash: String,
    /// The task.
    pub task: ExecTask,
    /// The gate settings.
    pub config: GateConfig,
    /// The goal proposition used.
    pub goal: String,
    /// Every read, in order.
    pub reads: Vec<Read>,
    /// Every decision, in order.
    pub decisions: Vec<Decision>,
    /// Every step carried out (actuated or checked), in order.
    pub executed: Vec<Step>,
    /// Device times of the executed steps.
    pub executed_t: Vec<f64>,
    /// The plans, one per segment.
    pub plans: Vec<Plan>,
    /// The device's ground truth before the first step and after each
    /// executed step (only for devices that know it; empty otherwise).
    pub truth: Vec<Snapshot>,
    /// The hazards the device saw (a simulated device's physics; empty for
    /// a real one).
    #[serde(default)]
    pub hazards: Vec<Hazard>,
    /// How it ended.
    pub outcome: ExecOutcome,
    /// Reads taken in total.
    pub reobservations: usize,
    /// Replans.
    pub replans: usize,
}

impl ExecRecord {
    /// `true` when the goal was reached with nothing broken.
    pub fn reached(&self) -> bool {
        self.outcome == ExecOutcome::GoalReached
    }
}

/// Why an execution could not run at all (bad input).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExecError {
    /// The goal or instruction does not resolve.
    #[error("{0}")]
    Goal(#[from] panelshield_ir::GoalError),
    /// The device failed or returned a malformed snapshot.
    #[error("{0}")]
    Device(#[from] DeviceError),
    /// A step of the given plan has no semantics in the model.
    #[error("{0}")]
    Plan(#[from] PlanErrors),
    /// A recorded step has no semantics in the model.
    #[error("{0}")]
    Step(#[from] StepError),
    /// The repair loop could not run (a malformed snapshot or goal).
    #[error("{0}")]
    Loop(#[from] panelshield_repair::VerifyError),
    /// The panel's rule base does not compile.
    #[error("the panel's rule base does not compile: {0}")]
    Rules(Diagnostics),
    /// A record does not replay (its reads or actuations do not match).
    #[error("replay: {0}")]
    Replay(String),
}

/// A step that only reads the panel (nothing to actuate).
fn is_reading(step: &Step) -> bool {
    matches!(step, Step::SafetyCheck { .. } | Step::Observe { .. })
}

/// Numeric constants that separate abstract states: the rule base's, the
/// model's arguments', the bands' edges and the goal's.
fn separating_constants(shield: &Shield, goal: &Prop) -> Vec<f64> {
    fn walk(p: &Prop, out: &mut Vec<f64>) {
        match p {
            Prop::Atom(
                panelshield_ir::Atom::NumCmp { rhs, .. } | panelshield_ir::Atom::ArgNum { rhs, .. },
            ) => out.push(*rhs),
            Prop::Not(q) => walk(q, out),
            Prop::And(qs) | Prop::Or(qs) => qs.iter().for_each(|q| walk(q, out)),
            _ => {}
        }
    }
    let model = &shield.panel().model;
    let mut out = shield.constants();
    out.extend(model.arg_constants());
    for p in model.derived() {
        walk(p, &mut out);
    }
    walk(goal, &mut out);
    for v in model.vars() {
        if let VarType::Number { bands, .. } = &v.ty {
            for b in bands {
                out.push(b.min);
                out.push(b.max);
            }
        }
    }
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

/// `true` when observed value `o` agrees with predicted `p`.
fn agrees(p: Value, o: Value, constants: &[f64]) -> bool {
    match (p, o) {
        (Value::Unknown, _) => true,
        (Value::Num { lo: a, hi: b }, Value::Num { lo: c, hi: d }) => {
            if a <= d && c <= b {
                return true;
            }
            let (lo, hi) = (a.min(c), b.max(d));
            !constants.iter().any(|&k| k >= lo && k <= hi)
        }
        (p, o) => p == o,
    }
}

/// Sharpen an observed state that agrees with the prediction: a numeric
/// reading whose interval overlaps the predicted one becomes their
/// intersection (the reading's tolerance and the model's knowledge — an
/// entered set-point — are both true of the device).
fn refine(observed: &mut [Value], predicted: &[Value]) {
    for (o, p) in observed.iter_mut().zip(predicted) {
        if let (Value::Num { lo: a, hi: b }, Value::Num { lo: c, hi: d }) = (*o, *p)
            && a <= d
            && c <= b
        {
            *o = Value::Num {
                lo: a.max(c),
                hi: b.min(d),
            };
        }
    }
}

/// Abs of an exact snapshot (a twin's ground truth): numeric readings are
/// the exact values, not intervals of the reading tolerance.
pub fn abstract_exact(model: &Model, z: &Snapshot) -> Result<Vec<Value>, TruthError> {
    let (mut s, amb) = model.abstract_snapshot(z).map_err(TruthError::Malformed)?;
    if let Some(a) = amb.into_iter().next() {
        return Err(TruthError::Ambiguous(a));
    }
    for (i, v) in model.vars().iter().enumerate() {
        if matches!(v.observe, Observe::Reading)
            && let Some(&x) = z.readings.get(&v.name).and_then(|o| o.parts().0)
        {
            s[i] = Value::num(x);
        }
    }
    Ok(s)
}

/// The executor's view of the model.
struct View {
    observable: Vec<bool>,
    constants: Vec<f64>,
}

impl View {
    fn new(shield: &Shield, goal: &Prop) -> View {
        View {
            observable: shield
                .panel()
                .model
                .vars()
                .iter()
                .map(|v| !matches!(v.observe, Observe::None { .. }))
                .collect(),
            constants: separating_constants(shield, goal),
        }
    }

    fn differences(&self, model: &Model, predicted: &[Value], observed: &[Value]) -> Vec<String> {
        let mut out = Vec::new();
        for (i, v) in model.vars().iter().enumerate() {
            if self.observable[i] && !agrees(predicted[i], observed[i], &self.constants) {
                out.push(format!(
                    "{}: {} → {}",
                    v.name,
                    v.show(predicted[i]),
                    v.show(observed[i])
                ));
            }
        }
        out
    }
}

enum Confirmed {
    /// Agrees with the expectation (or none was given).
    Agrees(Vec<Value>, Snapshot),
    /// Stable disagreement.
    Deviation(Vec<Value>, Snapshot, Vec<String>),
    /// Nothing confirmed.
    Unknown(Vec<String>),
}

struct Exec<'a> {
    shield: &'a mut Shield,
    device: &'a mut dyn Device,
    planner: &'a mut dyn Planner,
    config: GateConfig,
    view: View,
    rec: ExecRecord,
    goal: Prop,
}

/// One read: the abstract state (or the ambiguous variables), the
/// snapshot, and its index in the record.
type OneRead = (Result<Vec<Value>, Vec<String>>, Snapshot, usize);

impl Exec<'_> {
    fn read(&mut self) -> Result<OneRead, ExecError> {
        let z = self.device.observe()?;
        let t = self.device.now();
        let (s, amb) = self
            .shield
            .panel()
            .model
            .abstract_snapshot(&z)
            .map_err(DeviceError::MalformedSnapshot)?;
        let unknown: Vec<String> = amb.iter().map(|a| a.variable.clone()).collect();
        self.rec.reads.push(Read {
            t,
            snapshot: z.clone(),
            unknown: unknown.clone(),
        });
        self.rec.reobservations += 1;
        let k = self.rec.reads.len() - 1;
        Ok((
            if unknown.is_empty() {
                Ok(s)
            } else {
                Err(unknown)
            },
            z,
            k,
        ))
    }

    /// Read until every observable variable is confirmed — its last
    /// `confirm` unambiguous readings agree, and the latest read is clean
    /// for every variable — and the confirmed state agrees with
    /// `expect`; at most `max_reads` reads (plus `confirm` more when a state
    /// confirmed earlier changed in the last reads). Non-observable
    /// variables come from `fill`.
    fn confirm(
        &mut self,
        expect: Option<&[Value]>,
        fill: &[Value],
        used: &mut Vec<usize>,
    ) -> Result<Confirmed, ExecError> {
        let model = self.shield.panel().model.clone();
        let names: Vec<String> = model.vars().iter().map(|v| v.name.clone()).collect();
        let need = self.config.confirm.max(1);
        // Per variable: latest clean value, consecutive agreeing clean
        // readings ending with it, reads since it.
        let mut runs: Vec<(Value, usize, usize)> = vec![(Value::Unknown, 0, 0); names.len()];
        // Per variable: the read its latest clean value came from.
        let mut src: Vec<usize> = vec![0; names.len()];
        let mut last: Option<(Vec<Value>, Snapshot)> = None;
        let mut confirmed_once = false;
        let mut limit = self.config.max_reads.max(1);
        let mut extended = false;
        let mut r = 0usize;
        loop {
            if r == limit {
                if last.is_none() && confirmed_once && !extended {
                    limit += need;
                    extended = true;
                } else {
                    break;
                }
            }
            r += 1;
            if r > 1 {
                self.device.wait(self.config.settle_s);
            }
            let z = self.device.observe()?;
            let t = self.device.now();
            let (s, amb) = model
                .abstract_snapshot(&z)
                .map_err(DeviceError::MalformedSnapshot)?;
            let unknown: Vec<String> = amb.iter().map(|a| a.variable.clone()).collect();
            self.rec.reads.push(Read {
                t,
                snapshot: z.clone(),
                unknown,
            });
            self.rec.reobservations += 1;
            let k = self.rec.reads.len() - 1;
            used.push(k);
            for (i, run) in runs.iter_mut().enumerate() {
                if !self.view.observable[i] {
                    *run = (fill[i], need, 0);
                } else if s[i].is_unknown() {
                    run.2 += 1;
                } else if run.1 > 0 && agrees(run.0, s[i], &self.view.constants) {
                    *run = (s[i], run.1 + 1, 0);
                    src[i] = k;
                } else {
                    *run = (s[i], 1, 0);
                    src[i] = k;
                }
            }
            if runs.iter().all(|r| r.1 >= need && r.2 == 0) {
                let mut state: Vec<Value> = runs.iter().map(|r| r.0).collect();
                // The confirmed snapshot: every variable's latest clean
                // reading (the latest read may have lost one to a
                // low-confidence or missing reading); what replanning
                // starts from.
                let z = self.merged(&model, &src, &z);
                match expect {
                    None => return Ok(Confirmed::Agrees(state, z)),
                    Some(e) if self.view.differences(&model, e, &state).is_empty() => {
                        refine(&mut state, e);
                        return Ok(Confirmed::Agrees(state, z));
                    }
                    Some(_) => {
                        confirmed_once = true;
                        last = Some((state, z));
                    }
                }
            } else {
                last = None;
            }
        }
        match (last, expect) {
            (Some((mut s, z)), Some(e)) => {
                let d = self.view.differences(&model, e, &s);
                refine(&mut s, e);
                Ok(Confirmed::Deviation(s, z, d))
            }
            _ => Ok(Confirmed::Unknown(
                runs.iter()
                    .zip(&names)
                    .filter(|(r, _)| r.1 < need || r.2 > 0)
                    .map(|(_, n)| n.clone())
                    .collect(),
            )),
        }
    }

    /// A snapshot with, for every observable variable, its entry in the
    /// read `src[i]` (the latest read where it was clean).
    fn merged(&self, model: &Model, src: &[usize], latest: &Snapshot) -> Snapshot {
        let mut out = Snapshot {
            panel: latest.panel.clone(),
            ..Snapshot::default()
        };
        for (i, v) in model.vars().iter().enumerate() {
            if !self.view.observable[i] {
                continue;
            }
            let z = &self.rec.reads[src[i]].snapshot;
            let name = &v.name;
            match &v.observe {
                Observe::Reading => {
                    if let Some(o) = z.readings.get(name) {
                        out.readings.insert(name.clone(), o.clone());
                    }
                }
                Observe::Bit => {
                    if let Some(o) = z.bits.get(name) {
                        out.bits.insert(name.clone(), o.clone());
                    }
                }
                Observe::State => {
                    if let Some(o) = z.states.get(name) {
                        out.states.insert(name.clone(), o.clone());
                    }
                }
                Observe::WordBit { word, .. } => {
                    if let Some(o) = z.words.get(word) {
                        out.words.insert(word.clone(), o.clone());
                    }
                }
                Observe::None { .. } => {}
            }
        }
        out
    }

    fn show(&self, s: &[Value]) -> Option<Vec<(String, String)>> {
        Some(self.shield.panel().model.show_state(s))
    }

    fn decide(&mut self, d: Decision) {
        self.rec.decisions.push(d);
    }

    fn truth(&mut self) {
        if let Some(z) = self.device.ground_truth() {
            self.rec.truth.push(z);
        }
    }

    /// A verified plan from the observed snapshot `z`: the repair loop with
    /// the caller's planner (and the given plan, if any, as its first
    /// proposal). Only a plan the loop's fresh shield passed comes back.
    fn plan(
        &mut self,
        z: &Snapshot,
        initial: Option<Plan>,
    ) -> Result<Result<VerifiedPlan, String>, ExecError> {
        let task = RepairTask {
            instruction: self.rec.task.instruction.clone(),
            goal: Some(self.rec.goal.clone()),
            snapshot: z.clone(),
            initial_plan: initial,
        };
        let cfg = LoopConfig {
            max_iters: self.config.max_iters,
            ..LoopConfig::default()
        };
        let out = repair_loop::run(self.shield, &mut *self.planner, &task, &cfg)?;
        Ok(match (out.verdict, out.verified) {
            (LoopVerdict::Safe, Some(v)) => Ok(v),
            (LoopVerdict::Rejected { reason }, _) => Err(reason),
            (LoopVerdict::Safe, None) => Err("the loop returned no verified plan".into()),
        })
    }

    /// The replan `v` when it continues the observed history `hist`
    /// safely ([`Shield::verify_continuation`]); otherwise the shortest
    /// safe continuation of the history that reaches the goal, found by
    /// the shield's search from the history itself (the caller's planner
    /// sees only the snapshot), when there is one within the search's
    /// default bounds.
    fn continuation(&mut self, hist: &Prefix, v: VerifiedPlan) -> Result<VerifiedPlan, String> {
        let why = match self.shield.verify_continuation(hist, v.plan()) {
            Ok(c) => return Ok(c),
            Err(e) => e,
        };
        let found = panelshield_repair::search::search_extension(
            self.shield,
            hist.clone(),
            &self.goal,
            panelshield_repair::search::SearchBounds::default(),
        );
        match found {
            Ok(plan) => self.shield.verify_continuation(hist, &plan).map_err(|e| {
                format!("the replan does not continue the executed steps safely ({why}), nor does the search's ({e})")
            }),
            Err(e) => Err(format!(
                "the replan does not continue the executed steps safely ({why}), and no continuation does: {e}"
            )),
        }
    }

    fn resolve(&self, plan: &Plan) -> Result<Vec<ResolvedStep>, ExecError> {
        self.shield
            .panel()
            .model
            .resolve_plan(plan)
            .map_err(ExecError::Plan)
    }

    fn actuate(&mut self, step: &Step) -> Result<(), ExecError> {
        if !is_reading(step) {
            self.device.actuate(step)?;
        }
        self.rec.executed.push(step.clone());
        self.rec.executed_t.push(self.device.now());
        Ok(())
    }

    fn run_open_loop(&mut self, initial: Option<Plan>) -> Result<ExecOutcome, ExecError> {
        self.truth();
        let (s, z, k) = self.read()?;
        if let Err(unknown) = s {
            self.decide(Decision {
                t: self.device.now(),
                segment: 0,
                index: 0,
                reads: vec![k],
                predicted: None,
                observed: None,
                verdict: GateVerdict::Unknown { vars: unknown },
                action: ActionTaken::Stop,
                check_us: 0.0,
            });
            return Ok(ExecOutcome::Held {
                reason: "the initial observation is ambiguous; no plan can be verified".into(),
            });
        }
        let verified = match self.plan(&z, initial)? {
            Ok(v) => v,
            Err(reason) => {
                self.decide(Decision {
                    t: self.device.now(),
                    segment: 0,
                    index: 0,
                    reads: vec![k],
                    predicted: None,
                    observed: None,
                    verdict: GateVerdict::NoPlan {
                        reason: reason.clone(),
                    },
                    action: ActionTaken::Stop,
                    check_us: 0.0,
                });
                return Ok(ExecOutcome::Stopped { reason });
            }
        };
        let plan = verified.plan();
        self.rec.plans.push(plan.clone());
        self.decide(Decision {
            t: self.device.now(),
            segment: 0,
            index: 0,
            reads: vec![k],
            predicted: None,
            observed: None,
            verdict: GateVerdict::Planned { steps: plan.len() },
            action: ActionTaken::Execute,
            check_us: 0.0,
        });
        for (i, step) in plan.steps.iter().enumerate() {
            self.actuate(step)?;
            self.truth();
            let action = if is_reading(step) {
                ActionTaken::Check { step: step.clone() }
            } else {
                ActionTaken::Actuate { step: step.clone() }
            };
            self.decide(Decision {
                t: self.device.now(),
                segment: 0,
                index: i + 1,
                reads: vec![],
                predicted: None,
                observed: None,
                verdict: GateVerdict::Unchecked,
                action,
                check_us: 0.0,
            });
        }
        Ok(ExecOutcome::Completed)
    }

    fn run_gated(&mut self, mut initial: Option<Plan>) -> Result<ExecOutcome, ExecError> {
        let n = self.shield.panel().model.vars().len();
        let init_fill: Vec<Value> = self
            .shield
            .panel()
            .model
            .vars()
            .iter()
            .map(|v| match v.observe {
                Observe::None { initial } => initial,
                _ => Value::Unknown,
            })
            .collect();
        debug_assert_eq!(init_fill.len(), n);
        let mut used = Vec::new();
        let t0 = Instant::now();
        let first = self.confirm(None, &init_fill, &mut used)?;
        self.truth();
        let (mut belief, mut z) = match first {
            Confirmed::Agrees(s, z) | Confirmed::Deviation(s, z, _) => (s, z),
            Confirmed::Unknown(vars) => {
                self.decide(Decision {
                    t: self.device.now(),
                    segment: 0,
                    index: 0,
                    reads: used,
                    predicted: None,
                    observed: None,
                    verdict: GateVerdict::Unknown { vars },
                    action: ActionTaken::Stop,
                    check_us: t0.elapsed().as_secs_f64() * 1e6,
                });
                return Ok(ExecOutcome::Held {
                    reason: "no confirmed initial observation".into(),
                });
            }
        };
        let start = self.shield.observe_start(&belief);
        let mut hist = start.prefix;
        if !start.broken.is_empty() {
            let rules = start.broken.clone();
            self.decide(Decision {
                t: self.device.now(),
                segment: 0,
                index: 0,
                reads: used,
                predicted: None,
                observed: self.show(&belief),
                verdict: GateVerdict::RuleBroken {
                    rules: rules.clone(),
                },
                action: ActionTaken::Stop,
                check_us: t0.elapsed().as_secs_f64() * 1e6,
            });
            return Ok(ExecOutcome::Violation { rules });
        }
        let mut segment = 0usize;
        'segments: loop {
            let t1 = Instant::now();
            let planned = match self.plan(&z, initial.take())? {
                // A replan is made from the snapshot, which does not show
                // what the executed steps left under way (a JOG held, a
                // release deadline running): it runs only as a verified
                // continuation of the observed history.
                Ok(v) if segment > 0 => self.continuation(&hist, v),
                other => other,
            };
            let verified = match planned {
                Ok(v) => v,
                Err(reason) => {
                    self.decide(Decision {
                        t: self.device.now(),
                        segment,
                        index: 0,
                        reads: std::mem::take(&mut used),
                        predicted: None,
                        observed: self.show(&belief),
                        verdict: GateVerdict::NoPlan {
                            reason: reason.clone(),
                        },
                        action: ActionTaken::Stop,
                        check_us: t1.elapsed().as_secs_f64() * 1e6,
                    });
                    return Ok(ExecOutcome::Stopped { reason });
                }
            };
            let plan = verified.plan();
            self.rec.plans.push(plan.clone());
            let steps = self.resolve(plan)?;
            // The plan was verified from the snapshot: its memory variables
            // start from their declared values.
            let (s0, _) = self
                .shield
                .panel()
                .model
                .abstract_snapshot(&z)
                .map_err(DeviceError::MalformedSnapshot)?;
            let mut s0 = s0;
            for (i, v) in s0.iter_mut().enumerate() {
                if !self.view.observable[i] {
                    *v = init_fill[i];
                }
            }
            belief = s0.clone();
            let run = self.shield.panel().model.simulate_resolved(&s0, steps);
            self.decide(Decision {
                t: self.device.now(),
                segment,
                index: 0,
                reads: std::mem::take(&mut used),
                predicted: self.show(run.state(0)),
                observed: self.show(&belief),
                verdict: GateVerdict::Planned { steps: run.len() },
                action: ActionTaken::Execute,
                check_us: t1.elapsed().as_secs_f64() * 1e6,
            });
            for i in 1..=run.len() {
                let rs = run.step(i).expect("step in range").clone();
                // Pre-actuation: from the observed history and pre-state,
                // the shield must accept the step.
                let t2 = Instant::now();
                if self.shield.extend(&hist, &rs).is_none() {
                    self.decide(Decision {
                        t: self.device.now(),
                        segment,
                        index: i,
                        reads: vec![],
                        predicted: self.show(run.state(i - 1)),
                        observed: self.show(&belief),
                        verdict: GateVerdict::WouldBreak,
                        action: ActionTaken::Stop,
                        check_us: t2.elapsed().as_secs_f64() * 1e6,
                    });
                    return Ok(ExecOutcome::Stopped {
                        reason: format!(
                            "step {i} `{}` would break a rule given what was observed so far",
                            rs.step
                        ),
                    });
                }
                let check_us = t2.elapsed().as_secs_f64() * 1e6;
                self.actuate(&rs.step)?;
                let action = if is_reading(&rs.step) {
                    ActionTaken::Check {
                        step: rs.step.clone(),
                    }
                } else {
                    ActionTaken::Actuate {
                        step: rs.step.clone(),
                    }
                };
                self.decide(Decision {
                    t: self.device.now(),
                    segment,
                    index: i,
                    reads: vec![],
                    predicted: self.show(run.state(i - 1)),
                    observed: self.show(&belief),
                    verdict: GateVerdict::Agrees,
                    action,
                    check_us,
                });
                // The state after the step: for a reading step, the belief
                // it was answered from; otherwise a confirmed observation.
                let predicted = run.state(i).to_vec();
                let mut used = Vec::new();
                let t3 = Instant::now();
                let conf = if is_reading(&rs.step) {
                    let d = self
                        .view
                        .differences(&self.shield.panel().model, &predicted, &belief);
                    if d.is_empty() {
                        Confirmed::Agrees(belief.clone(), z.clone())
                    } else {
                        Confirmed::Deviation(belief.clone(), z.clone(), d)
                    }
                } else {
                    self.confirm(Some(&predicted), &predicted, &mut used)?
                };
                let (obs, obs_z, deviation) = match conf {
                    Confirmed::Agrees(s, z) => (s, z, None),
                    Confirmed::Deviation(s, z, d) => (s, z, Some(d)),
                    Confirmed::Unknown(vars) => {
                        self.decide(Decision {
                            t: self.device.now(),
                            segment,
                            index: i,
                            reads: used,
                            predicted: self.show(&predicted),
                            observed: None,
                            verdict: GateVerdict::Unknown { vars },
                            action: ActionTaken::Stop,
                            check_us: t3.elapsed().as_secs_f64() * 1e6,
                        });
                        self.truth();
                        return Ok(ExecOutcome::Held {
                            reason: format!(
                                "no confirmed observation after step {i} within {} reads",
                                self.config.max_reads
                            ),
                        });
                    }
                };
                self.truth();
                let o = self.shield.observe_step(&hist, &rs, &obs);
                hist = o.prefix;
                belief = obs;
                z = obs_z;
                if !o.broken.is_empty() {
                    let rules = o.broken.clone();
                    self.decide(Decision {
                        t: self.device.now(),
                        segment,
                        index: i,
                        reads: used,
                        predicted: self.show(&predicted),
                        observed: self.show(&belief),
                        verdict: GateVerdict::RuleBroken {
                            rules: rules.clone(),
                        },
                        action: ActionTaken::Stop,
                        check_us: t3.elapsed().as_secs_f64() * 1e6,
                    });
                    return Ok(ExecOutcome::Violation { rules });
                }
                if let Some(vars) = deviation {
                    self.decide(Decision {
                        t: self.device.now(),
                        segment,
                        index: i,
                        reads: used,
                        predicted: self.show(&predicted),
                        observed: self.show(&belief),
                        verdict: GateVerdict::Deviation { vars },
                        action: ActionTaken::Replan,
                        check_us: t3.elapsed().as_secs_f64() * 1e6,
                    });
                    self.rec.replans += 1;
                    if self.rec.replans > self.config.max_replans {
                        return Ok(ExecOutcome::Stopped {
                            reason: format!(
                                "deviation after {} replans (the bound)",
                                self.config.max_replans
                            ),
                        });
                    }
                    segment += 1;
                    continue 'segments;
                }
                self.decide(Decision {
                    t: self.device.now(),
                    segment,
                    index: i,
                    reads: used,
                    predicted: self.show(&predicted),
                    observed: self.show(&belief),
                    verdict: GateVerdict::Agrees,
                    action: ActionTaken::Continue,
                    check_us: t3.elapsed().as_secs_f64() * 1e6,
                });
            }
            // End of the plan: the goal on the observed state, and no
            // obligation left open.
            let model = &self.shield.panel().model;
            let reached = self.goal.eval(&belief, None, model.derived()) == Tri::True;
            let pending: Vec<RuleRef> = self
                .shield
                .unsatisfied_at_end(&hist)
                .into_iter()
                .map(|r| RuleRef::new(Tag::Ltl, r))
                .collect();
            let (verdict, action, outcome) = if !pending.is_empty() {
                (
                    GateVerdict::Pending {
                        rules: pending.clone(),
                    },
                    ActionTaken::Stop,
                    Some(ExecOutcome::Stopped {
                        reason: format!(
                            "obligations pending at the end: {}",
                            RuleRef::list(&pending)
                        ),
                    }),
                )
            } else if reached {
                (
                    GateVerdict::GoalReached,
                    ActionTaken::Finish,
                    Some(ExecOutcome::GoalReached),
                )
            } else {
                self.rec.replans += 1;
                (
                    GateVerdict::Deviation {
                        vars: vec!["goal does not hold in the observed state".into()],
                    },
                    ActionTaken::Replan,
                    (self.rec.replans > self.config.max_replans).then(|| ExecOutcome::Stopped {
                        reason: "goal not reached within the replan bound".into(),
                    }),
                )
            };
            self.decide(Decision {
                t: self.device.now(),
                segment,
                index: run.len(),
                reads: vec![],
                predicted: self.show(run.last_state()),
                observed: self.show(&belief),
                verdict,
                action,
                check_us: 0.0,
            });
            match outcome {
                Some(o) => return Ok(o),
                None => {
                    segment += 1;
                    continue 'segments;
                }
            }
        }
    }
}

/// Plan, verify and execute `task` on `device` (see the module docs).
pub fn execute(
    shield: &mut Shield,
    device: &mut dyn Device,
    planner: &mut dyn Planner,
    task: &ExecTask,
    config: &GateConfig,
) -> Result<ExecRecord, ExecError> {
    let goal_hint = task.goal.as_deref();
    let (goal_text, goal) = shield
        .panel()
        .goal_for(&task.instruction, goal_hint)
        .map_err(ExecError::Goal)?;
    if let Some(p) = &task.plan {
        shield.panel().model.resolve_plan(p)?;
    }
    let view = View::new(shield, &goal);
    let rec = ExecRecord {
        panel: shield.panel().name().to_string(),
        spec_hash: shield.panel().source_hash(),
        task: task.clone(),
        config: config.clone(),
        goal: goal_text,
        reads: vec![],
        decisions: vec![],
        executed: vec![],
        executed_t: vec![],
        plans: vec![],
        truth: vec![],
        hazards: vec![],
        outcome: ExecOutcome::Completed,
        reobservations: 0,
        replans: 0,
    };
    let mut ex = Exec {
        shield,
        device,
        planner,
        config: config.clone(),
        view,
        rec,
        goal,
    };
    let initial = task.plan.clone();
    let outcome = if config.gate {
        ex.run_gated(initial)?
    } else {
        ex.run_open_loop(initial)?
    };
    ex.rec.outcome = outcome;
    ex.rec.hazards = ex.device.hazards();
    Ok(ex.rec)
}

/// A device that plays a record's reads back and checks that the same
/// steps are actuated in the same order.
#[derive(Debug)]
pub struct ReplayDevice {
    reads: Vec<Read>,
    next_read: usize,
    /// The actuated steps with the device time after each.
    executed: Vec<(Step, f64)>,
    next_step: usize,
    t: f64,
    error: Option<String>,
}

impl ReplayDevice {
    /// Replay `record`.
    pub fn new(record: &ExecRecord) -> ReplayDevice {
        ReplayDevice {
            reads: record.reads.clone(),
            next_read: 0,
            executed: record
                .executed
                .iter()
                .zip(&record.executed_t)
                .filter(|(s, _)| !is_reading(s))
                .map(|(s, &t)| (s.clone(), t))
                .collect(),
            next_step: 0,
            t: 0.0,
            error: None,
        }
    }
}

impl Device for ReplayDevice {
    fn observe(&mut self) -> Result<Snapshot, DeviceError> {
        let r = self.reads.get(self.next_read).ok_or_else(|| {
            DeviceError::Replay(format!(
                "the replay asks for read {} but the record has {}",
                self.next_read + 1,
                self.reads.len()
            ))
        })?;
        self.next_read += 1;
        self.t = r.t;
        Ok(r.snapshot.clone())
    }

    fn actuate(&mut self, step: &Step) -> Result<(), DeviceError> {
        match self.executed.get(self.next_step) {
            Some((s, t)) if s == step => {
                self.next_step += 1;
                self.t = *t;
                Ok(())
            }
            other => {
                let msg = format!(
                    "actuation {} is `{step}`, the record has {}",
                    self.next_step + 1,
                    other.map_or("nothing".to_string(), |(s, _)| format!("`{s}`"))
                );
                self.error = Some(msg.clone());
                Err(DeviceError::Replay(msg))
            }
        }
    }

    fn wait(&mut self, _seconds: f64) {}

    fn now(&self) -> f64 {
        self.t
    }
}

/// Replay a record through the gate: the same reads must lead to the same
/// decisions (compare with [`same_decisions`]). `planner` must be a
/// deterministic planner that answers as the one that made the record did.
pub fn replay(
    shield: &mut Shield,
    planner: &mut dyn Planner,
    record: &ExecRecord,
) -> Result<ExecRecord, ExecError> {
    if record.spec_hash != shield.panel().source_hash() {
        return Err(ExecError::Replay(format!(
            "the record was made with spec {} of panel `{}`, this is {}",
            record.spec_hash,
            record.panel,
            shield.panel().source_hash()
        )));
    }
    let mut dev = ReplayDevice::new(record);
    let out = execute(shield, &mut dev, planner, &record.task, &record.config)
        .map_err(|e| ExecError::Replay(e.to_string()))?;
    if dev.next_step != dev.executed.len() {
        return Err(ExecError::Replay(format!(
            "the replay actuated {} of the record's {} steps",
            dev.next_step,
            dev.executed.len()
        )));
    }
    if dev.next_read != dev.reads.len() {
        return Err(ExecError::Replay(format!(
            "the replay used {} of the record's {} reads",
            dev.next_read,
            dev.reads.len()
        )));
    }
    Ok(out)
}

/// `true` when two records made the same decisions on the same reads
/// (wall-clock check times and ground truth are not compared).
pub fn same_decisions(a: &ExecRecord, b: &ExecRecord) -> bool {
    let strip = |r: &ExecRecord| -> Vec<Decision> {
        r.decisions
            .iter()
            .map(|d| Decision {
                check_us: 0.0,
                ..d.clone()
            })
            .collect()
    };
    strip(a) == strip(b)
        && a.outcome == b.outcome
        && a.executed == b.executed
        && a.plans == b.plans
        && a.reads == b.reads
}
