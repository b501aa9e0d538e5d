//! Execute a verified plan on a device of your own under the runtime gate:
//! the device trips mid-plan, the gate sees the deviation before the next
//! actuation, and the executor replans from the observed state with *your*
//! planner.
//!
//! The device here is a few lines over the panel's own model (a dry run)
//! with one injected fault; a robot integration implements the same four
//! methods of `Device` against the arm and the camera.
//!
//! `cargo run --example gated_execution`

use std::error::Error;
use std::io::Write;

use panelshield::ir::{Model, Panel, Snapshot, Step, Value};
use panelshield::planner::SymbolicPlanner;
use panelshield::repair::shield::Shield;
use panelshield::repair::{PlanRequest, Planner, PlannerError};
use panelshield::runtime::{Device, DeviceError, ExecOutcome, ExecTask, GateConfig, execute};

fn main() -> Result<(), Box<dyn Error>> {
    run(&mut std::io::stdout().lock())
}

/// A VFD that follows its model, except that the drive trips (FAULT, motor
/// stopped) while the robot carries out the `trip_at`-th actuation.
struct TrippingDrive {
    model: Model,
    state: Vec<Value>,
    actuations: usize,
    trip_at: usize,
    t: f64,
}

impl Device for TrippingDrive {
    fn observe(&mut self) -> Result<Snapshot, DeviceError> {
        self.t += 0.2;
        Ok(self.model.shown_snapshot(&self.state))
    }

    fn actuate(&mut self, step: &Step) -> Result<(), DeviceError> {
        let rs = self.model.resolve_step(step)?;
        self.state = self.model.trans(&self.state, &rs);
        self.actuations += 1;
        self.t += 1.0;
        if self.actuations == self.trip_at {
            for (var, value) in [("drive_state", "FAULT"), ("motor", "STANDSTILL")] {
                let id = self.model.var_id(var).expect("a VFD variable");
                let v = &self.model.vars()[id.index()];
                self.state[id.index()] = Value::Enum(v.value_index(value).expect("a value"));
            }
        }
        Ok(())
    }

    fn wait(&mut self, seconds: f64) {
        self.t += seconds;
    }

    fn now(&self) -> f64 {
        self.t
    }
}

/// The caller's planner: the symbolic planner, counting its calls (a model
/// planner goes here the same way).
struct Counting {
    inner: SymbolicPlanner,
    calls: usize,
}

impl Planner for Counting {
    fn name(&self) -> String {
        "counting-symbolic".into()
    }

    fn propose(&mut self, req: &PlanRequest<'_>) -> Result<panelshield::ir::Plan, PlannerError> {
        self.calls += 1;
        self.inner.propose(req)
    }
}

/// The example's work, writing to `out` (the examples test calls it).
pub fn run(out: &mut dyn Write) -> Result<(), Box<dyn Error>> {
    let panel = Panel::load("vfd")?;
    let start = panel
        .snapshot("cold_start")
        .ok_or("no cold_start snapshot")?;
    let (state, _) = panel.model.abstract_snapshot(start)?;
    let mut device = TrippingDrive {
        model: panel.model.clone(),
        state,
        actuations: 0,
        trip_at: 2,
        t: 0.0,
    };
    let mut shield = Shield::new(panel)?;
    let mut planner = Counting {
        inner: SymbolicPlanner::new(),
        calls: 0,
    };
    let task = ExecTask {
        instruction: "low-speed forward cold start in local mode".into(),
        goal: None,
        plan: None,
    };
    let record = execute(
        &mut shield,
        &mut device,
        &mut planner,
        &task,
        &GateConfig::default(),
    )?;
    for d in &record.decisions {
        writeln!(
            out,
            "t={:5.1}s segment {} step {:>2}: {:?} → {:?}",
            d.t, d.segment, d.index, d.verdict, d.action
        )?;
    }
    writeln!(
        out,
        "\n{} plan(s), {} replan(s), {} planner call(s); outcome: {:?}",
        record.plans.len(),
        record.replans,
        planner.calls,
        record.outcome
    )?;
    if record.outcome != ExecOutcome::GoalReached {
        return Err(format!("the goal was not reached: {:?}", record.outcome).into());
    }
    Ok(())
}
