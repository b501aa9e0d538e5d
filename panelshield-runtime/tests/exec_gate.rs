//! The runtime gate's guarantees, each on a scripted device: a device that
//! follows the spec's own Trans (so the verified run's prediction is what
//! it shows) with one scripted disturbance per test. Deterministic: no
//! randomness, no clock.
//!
//! - an unknown pre-state is re-observed up to the bound, then held, and
//!   nothing is actuated;
//! - a transient unknown is re-observed and execution goes on;
//! - a contradicted prediction stops actuation at that step and replans
//!   from the observed state, then continues to the goal;
//! - a rule the observed trajectory breaks is reported at the step that
//!   broke it, and nothing further is actuated;
//! - the record replays to the same decisions, and a tampered one does not;
//! - open-loop execution actuates on regardless (the baseline).

use panelshield_ir::{Model, Observation, Panel, Plan, Snapshot, Step, Value, VarType};
use panelshield_planner::SymbolicPlanner;
use panelshield_repair::shield::Shield;
use panelshield_repair::{PlanRequest, Planner, PlannerError};
use panelshield_runtime::exec::{
    self, ActionTaken, Device, DeviceError, ExecOutcome, ExecRecord, ExecTask, GateConfig,
    GateVerdict,
};

fn panel() -> Panel {
    Panel::builtin("vfd").expect("the built-in VFD panel")
}

/// What the disturbance sees and may change: the device's state, which
/// read this is since the last actuation, and the actuations so far.
type Hook = Box<dyn FnMut(&Model, &mut [Value], Stage) -> Option<Snapshot>>;

#[derive(Clone, Copy, Debug)]
enum Stage {
    /// After the n-th actuation (1-based), the k-th read since (0-based).
    Read { actuations: usize, k: usize },
    /// Right after the n-th actuation took effect.
    Actuated { actuations: usize },
}

/// A device that follows the model's Trans exactly, with a hook.
struct ModelDevice {
    model: Model,
    state: Vec<Value>,
    actuated: Vec<Step>,
    reads_since: usize,
    t: f64,
    hook: Hook,
}

fn to_snapshot(model: &Model, s: &[Value]) -> Snapshot {
    model.shown_snapshot(s)
}

impl ModelDevice {
    fn new(panel: &Panel, snapshot: &str, hook: Hook) -> ModelDevice {
        let model = panel.model.clone();
        let z = panel.snapshot(snapshot).expect("snapshot").clone();
        let state = exec::abstract_exact(&model, &z).expect("exact snapshot");
        ModelDevice {
            model,
            state,
            actuated: vec![],
            reads_since: 0,
            t: 0.0,
            hook,
        }
    }
}

impl Device for ModelDevice {
    fn observe(&mut self) -> Result<Snapshot, DeviceError> {
        self.t += 0.2;
        let stage = Stage::Read {
            actuations: self.actuated.len(),
            k: self.reads_since,
        };
        self.reads_since += 1;
        let shown = (self.hook)(&self.model, &mut self.state, stage);
        Ok(shown.unwrap_or_else(|| to_snapshot(&self.model, &self.state)))
    }

    fn actuate(&mut self, step: &Step) -> Result<(), DeviceError> {
        let rs = self.model.resolve_step(step)?;
        self.state = self.model.trans(&self.state, &rs);
        self.actuated.push(step.clone());
        self.reads_since = 0;
        self.t += 1.0;
        let stage = Stage::Actuated {
            actuations: self.actuated.len(),
        };
        (self.hook)(&self.model, &mut self.state, stage);
        Ok(())
    }

    fn wait(&mut self, seconds: f64) {
        self.t += seconds;
    }

    fn now(&self) -> f64 {
        self.t
    }
}

fn cold_start() -> ExecTask {
    ExecTask {
        instruction: "low-speed forward cold start in local mode".into(),
        goal: None,
        plan: None,
    }
}

fn run(hook: Hook, gate: bool) -> (ExecRecord, Vec<Step>) {
    let panel = panel();
    let mut dev = ModelDevice::new(&panel, "cold_start", hook);
    let mut shield = Shield::new(panel).expect("shield");
    let cfg = GateConfig {
        gate,
        ..GateConfig::default()
    };
    let rec = exec::execute(
        &mut shield,
        &mut dev,
        &mut SymbolicPlanner::new(),
        &cold_start(),
        &cfg,
    )
    .expect("executes");
    (rec, dev.actuated)
}

fn set(model: &Model, s: &mut [Value], var: &str, value: &str) {
    let id = model.var_id(var).expect("variable");
    let v = &model.vars()[id.index()];
    s[id.index()] = match &v.ty {
        VarType::Bool => Value::Bool(value == "true"),
        VarType::Enum { .. } => Value::Enum(v.value_index(value).expect("value")),
        VarType::Number { .. } => Value::num(value.parse().expect("number")),
    };
}

/// The snapshot of `s` with `var` read at a confidence below threshold.
fn low_confidence(model: &Model, s: &[Value], var: &str) -> Snapshot {
    let mut z = to_snapshot(model, s);
    let o = z.states.get_mut(var).expect("a state variable");
    *o = Observation::WithConfidence {
        value: o.parts().0.cloned(),
        confidence: 0.1,
    };
    z
}

#[test]
fn undisturbed_the_gate_reaches_the_goal() {
    let (rec, actuated) = run(Box::new(|_, _, _| None), true);
    assert_eq!(
        rec.outcome,
        ExecOutcome::GoalReached,
        "{:#?}",
        rec.decisions
    );
    assert_eq!(rec.replans, 0);
    assert!(!actuated.is_empty());
    // Every step boundary: exactly `confirm` reads (nothing to re-observe).
    for d in &rec.decisions {
        assert!(d.reads.is_empty() || d.reads.len() == GateConfig::default().confirm);
    }
}

#[test]
fn an_unknown_pre_state_is_reobserved_up_to_the_bound_then_held() {
    // The direction selector is never read with confidence.
    let (rec, actuated) = run(
        Box::new(|m, s, st| match st {
            Stage::Read { .. } => Some(low_confidence(m, s, "direction")),
            Stage::Actuated { .. } => None,
        }),
        true,
    );
    assert!(actuated.is_empty(), "actuated {actuated:?}");
    assert!(
        matches!(rec.outcome, ExecOutcome::Held { .. }),
        "{:?}",
        rec.outcome
    );
    assert_eq!(rec.reads.len(), GateConfig::default().max_reads);
    let last = rec.decisions.last().unwrap();
    assert!(
        matches!(&last.verdict, GateVerdict::Unknown { vars } if vars == &["direction".to_string()]),
        "{:?}",
        last.verdict
    );
    assert_eq!(last.action, ActionTaken::Stop);
}

#[test]
fn an_unknown_mid_plan_holds_before_the_next_actuation() {
    // After the second actuation the drive state is unreadable for good.
    let (rec, actuated) = run(
        Box::new(|m, s, st| match st {
            Stage::Read { actuations, .. } if actuations >= 2 => {
                Some(low_confidence(m, s, "drive_state"))
            }
            _ => None,
        }),
        true,
    );
    assert_eq!(actuated.len(), 2, "{actuated:?}");
    assert!(
        matches!(rec.outcome, ExecOutcome::Held { .. }),
        "{:?}",
        rec.outcome
    );
    let last = rec.decisions.last().unwrap();
    assert_eq!(last.index, 2);
    assert_eq!(last.reads.len(), GateConfig::default().max_reads);
}

#[test]
fn a_transient_unknown_is_reobserved_and_execution_goes_on() {
    // The first three reads after each actuation are low-confidence.
    let (rec, _) = run(
        Box::new(|m, s, st| match st {
            Stage::Read { k, .. } if k < 3 => Some(low_confidence(m, s, "drive_state")),
            _ => None,
        }),
        true,
    );
    assert_eq!(
        rec.outcome,
        ExecOutcome::GoalReached,
        "{:#?}",
        rec.decisions
    );
    // Each boundary: 3 unusable reads, then `confirm` agreeing ones.
    let confirm = GateConfig::default().confirm;
    assert!(
        rec.decisions
            .iter()
            .filter(|d| !d.reads.is_empty())
            .all(|d| d.reads.len() == 3 + confirm)
    );
}

/// The drive trips while the second actuation is carried out.
fn trip_on_second(m: &Model, s: &mut [Value], st: Stage) -> Option<Snapshot> {
    if let Stage::Actuated { actuations: 2 } = st {
        set(m, s, "drive_state", "FAULT");
        set(m, s, "motor", "STANDSTILL");
    }
    None
}

#[test]
fn a_contradiction_stops_actuation_at_that_step_and_replans() {
    let (rec, actuated) = run(Box::new(trip_on_second), true);
    let dev = rec
        .decisions
        .iter()
        .position(|d| matches!(d.verdict, GateVerdict::Deviation { .. }))
        .expect("a deviation");
    let d = &rec.decisions[dev];
    assert_eq!((d.segment, d.index), (0, 2), "{d:?}");
    assert_eq!(d.action, ActionTaken::Replan);
    let GateVerdict::Deviation { vars } = &d.verdict else {
        unreachable!()
    };
    assert!(
        vars.iter().any(|v| v.starts_with("drive_state")),
        "{vars:?}"
    );
    // Nothing of segment 0 was actuated after the deviation; the next
    // decision is the new plan, made from the observed (faulted) state.
    assert!(rec.decisions[dev + 1..].iter().all(|e| e.segment >= 1));
    assert!(matches!(
        rec.decisions[dev + 1].verdict,
        GateVerdict::Planned { .. }
    ));
    assert_eq!(rec.plans.len(), 2);
    assert!(
        rec.plans[1]
            .steps
            .iter()
            .any(|s| s.to_string().contains("reset_button")),
        "{:?}",
        rec.plans[1]
    );
    assert_eq!(rec.replans, 1);
    assert_eq!(
        rec.outcome,
        ExecOutcome::GoalReached,
        "{:#?}",
        rec.decisions
    );
    // The device saw the first two steps of plan 0, then plan 1.
    assert_eq!(actuated[..2], rec.plans[0].steps[..2]);
}

#[test]
fn open_loop_actuates_on_regardless() {
    let (rec, actuated) = run(Box::new(trip_on_second), false);
    assert_eq!(rec.outcome, ExecOutcome::Completed);
    assert_eq!(rec.plans.len(), 1);
    let n = rec.plans[0]
        .steps
        .iter()
        .filter(|s| !matches!(s, Step::SafetyCheck { .. } | Step::Observe { .. }))
        .count();
    assert_eq!(actuated.len(), n);
    assert_eq!(rec.reads.len(), 1);
}

#[test]
fn a_rule_the_observed_trajectory_breaks_is_caught_at_that_step() {
    // Powering on with the direction selector off is required
    // (R-POWER-ON-DIR-OFF); this device's selector jumps to FWD when the
    // main switch closes.
    let (rec, actuated) = run(
        Box::new(|m, s, st| {
            if let Stage::Actuated { .. } = st {
                let p = m.var_id("main_power").unwrap().index();
                let d = m.var_id("direction").unwrap().index();
                if s[p] == Value::Bool(true) && s[d] == Value::Enum(1) {
                    set(m, s, "direction", "FWD");
                }
            }
            None
        }),
        true,
    );
    let k = rec.plans[0]
        .steps
        .iter()
        .position(|s| s.to_string().contains("main_switch"))
        .expect("the plan powers on")
        + 1;
    let ExecOutcome::Violation { rules } = &rec.outcome else {
        panic!("{:?}", rec.outcome)
    };
    assert!(
        rules.iter().any(|r| r.id == "R-POWER-ON-DIR-OFF"),
        "{rules:?}"
    );
    let last = rec.decisions.last().unwrap();
    assert!(matches!(last.verdict, GateVerdict::RuleBroken { .. }));
    assert_eq!((last.segment, last.index), (0, k));
    assert_eq!(last.action, ActionTaken::Stop);
    // The power-on was the last actuation.
    assert_eq!(actuated.len(), k);
    assert!(actuated[k - 1].to_string().contains("main_switch"));
}

#[test]
fn the_record_replays_to_the_same_decisions() {
    let (rec, _) = run(Box::new(trip_on_second), true);
    let json = serde_json::to_string(&rec).unwrap();
    let back: ExecRecord = serde_json::from_str(&json).unwrap();
    assert_eq!(back, rec);
    let mut shield = Shield::new(panel()).unwrap();
    let again = exec::replay(&mut shield, &mut SymbolicPlanner::new(), &back).unwrap();
    assert!(exec::same_decisions(&rec, &again));
    // Tampered: the drive reads FAULT from the start; the replay plans
    // otherwise, so it asks for actuations the record does not have, or
    // decides otherwise.
    let mut tampered = back.clone();
    for r in &mut tampered.reads {
        r.snapshot.states.insert(
            "drive_state".into(),
            Observation::Bare(Some("FAULT".into())),
        );
    }
    match exec::replay(&mut shield, &mut SymbolicPlanner::new(), &tampered) {
        Ok(other) => assert!(!exec::same_decisions(&rec, &other)),
        Err(e) => assert!(e.to_string().starts_with("replay"), "{e}"),
    }
}

#[test]
fn a_belief_is_never_older_than_the_last_read() {
    // After the second actuation: read 0 loses the motor, read 1 is clean
    // (the drive state is now seen twice, the motor once); then the drive
    // trips and read 2 loses the drive state. A belief taken from read 1
    // would be stale: the gate must read on and see the fault.
    let (rec, actuated) = run(
        Box::new(|m, s, st| match st {
            Stage::Read {
                actuations: 2,
                k: 0,
            } => Some(low_confidence(m, s, "motor")),
            Stage::Read {
                actuations: 2,
                k: 2,
            } => {
                set(m, s, "drive_state", "FAULT");
                set(m, s, "motor", "STANDSTILL");
                Some(low_confidence(m, s, "drive_state"))
            }
            _ => None,
        }),
        true,
    );
    let d = rec
        .decisions
        .iter()
        .find(|d| d.segment == 0 && d.index == 2 && !d.reads.is_empty())
        .expect("the confirmation after step 2");
    assert!(
        matches!(&d.verdict, GateVerdict::Deviation { vars } if vars.iter().any(|v| v.starts_with("drive_state"))),
        "{:?}",
        d.verdict
    );
    assert!(d.reads.len() > 3, "{:?}", d.reads);
    assert_eq!(actuated[..2], rec.plans[0].steps[..2]);
    assert_eq!(
        rec.outcome,
        ExecOutcome::GoalReached,
        "{:#?}",
        rec.decisions
    );
}

/// A planner that answers the first request as the symbolic planner does
/// and every later one (the replans) with the symbolic plan behind an extra
/// look at the FAULT lamp: a plan the symbolic planner itself never makes.
struct LooksFirst {
    symbolic: SymbolicPlanner,
    calls: usize,
}

impl Planner for LooksFirst {
    fn name(&self) -> String {
        "looks-first".into()
    }

    fn propose(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlannerError> {
        self.calls += 1;
        let mut plan = self.symbolic.propose(req)?;
        if self.calls > 1 {
            plan.steps.insert(0, Step::observe("fault_lamp"));
        }
        Ok(plan)
    }
}

#[test]
fn a_replan_uses_the_callers_planner() {
    let panel = panel();
    let mut dev = ModelDevice::new(&panel, "cold_start", Box::new(trip_on_second));
    let mut shield = Shield::new(panel).expect("shield");
    let mut planner = LooksFirst {
        symbolic: SymbolicPlanner::new(),
        calls: 0,
    };
    let rec = exec::execute(
        &mut shield,
        &mut dev,
        &mut planner,
        &cold_start(),
        &GateConfig::default(),
    )
    .expect("executes");
    assert_eq!(rec.replans, 1);
    assert_eq!(rec.plans.len(), 2);
    assert!(planner.calls >= 2, "{} planner calls", planner.calls);
    assert_eq!(rec.plans[1].steps[0], Step::observe("fault_lamp"));
    // The symbolic planner's own replan from the same state differs.
    let (symbolic, _) = run(Box::new(trip_on_second), true);
    assert_ne!(symbolic.plans[1], rec.plans[1]);
    assert_eq!(
        rec.outcome,
        ExecOutcome::GoalReached,
        "{:#?}",
        rec.decisions
    );
    // The gate ran the replan, the planner's extra look included.
    assert!(rec.executed.contains(&Step::observe("fault_lamp")));
}

/// The drive trips the moment JOG is pressed (the second actuation). The
/// replan is made from the faulted snapshot, which does not show that JOG
/// is held and due for release within two steps: it runs only as a
/// verified continuation of what was executed, so JOG is released in
/// time and the goal is reached with no obligation left open (before, the
/// snapshot's replan began with a reset, the gate refused it, and the run
/// stopped with JOG held).
#[test]
fn a_replan_continues_what_the_executed_steps_left_under_way() {
    let panel = panel();
    let trip_on_jog = |m: &Model, s: &mut [Value], st: Stage| {
        if let Stage::Actuated { actuations: 2 } = st {
            set(m, s, "drive_state", "FAULT");
            set(m, s, "motor", "STANDSTILL");
        }
        None
    };
    let mut dev = ModelDevice::new(&panel, "ready_local", Box::new(trip_on_jog));
    let mut shield = Shield::new(panel).expect("shield");
    let task = ExecTask {
        instruction: "jog forward".into(),
        goal: Some("drive_state == READY".into()),
        plan: Some(Plan::new(vec![
            Step::selector("direction_selector", "FWD"),
            Step::press("jog_button"),
            Step::release("jog_button"),
        ])),
    };
    let rec = exec::execute(
        &mut shield,
        &mut dev,
        &mut SymbolicPlanner::new(),
        &task,
        &GateConfig::default(),
    )
    .expect("executes");
    assert_eq!(rec.replans, 1, "{:#?}", rec.decisions);
    assert_eq!(
        rec.outcome,
        ExecOutcome::GoalReached,
        "{:#?}",
        rec.decisions
    );
    // Within two steps of the press (R-JOG-RELEASE), the continuation
    // releases JOG.
    assert_eq!(dev.actuated[1], Step::press("jog_button"));
    assert!(
        rec.plans[1].steps[..2].contains(&Step::release("jog_button")),
        "{:?}",
        rec.plans[1]
    );
    assert!(dev.actuated[2..4].contains(&Step::release("jog_button")));
}
