//! A custom `Planner` in the closed loop: it proposes a first plan and, on
//! each counterexample, applies the minimal edit Ω proposes.
//!
//! `cargo run --example custom_planner`

use std::error::Error;
use std::io::Write;

use panelshield::prelude::*;

/// Starts from a fixed plan; then follows Ω's edits.
struct EditFollower {
    first: Plan,
}

impl Planner for EditFollower {
    fn name(&self) -> String {
        "edit-follower".into()
    }

    fn propose(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlannerError> {
        let (Some(previous), Some(feedback)) = (req.previous, req.feedback) else {
            return Ok(self.first.clone());
        };
        // The typed feedback: Ω (or the goal counterexample) and its
        // shield-checked edit, without reading JSON.
        let Some(edit) = feedback.edit() else {
            return Err(PlannerError::Exhausted(format!(
                "no edit to follow: {}",
                feedback.text
            )));
        };
        edit.apply(previous)
            .ok_or_else(|| PlannerError::Exhausted("the edit does not fit the plan".into()))
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    run(&mut std::io::stdout().lock())
}

/// The example's work, writing to `out` (the examples test calls it).
pub fn run(out: &mut dyn Write) -> Result<(), Box<dyn Error>> {
    let panel = Panel::builtin("vfd").ok_or("vfd is a built-in panel")?;
    let snapshot = panel
        .snapshot("cold_start")
        .ok_or("the VFD spec has a cold_start snapshot")?
        .clone();
    let mut planner = EditFollower {
        first: Plan::new(vec![
            Step::mode_switch("main_switch", "ON"),
            Step::mode_switch("local_remote", "LOCAL"),
            Step::selector("source_selector", "PANEL"),
            Step::set_point("speed_knob", 10.0, "Hz"),
            Step::selector("direction_selector", "FWD"),
            Step::press("start_button"),
        ]),
    };
    let task = RepairTask {
        instruction: "low-speed forward cold start in local mode".into(),
        goal: Some("direction == FWD & drive_state == RUN".into()),
        snapshot,
        initial_plan: None,
    };
    let mut shield = Shield::new(panel)?;
    let outcome = repair_loop::run(&mut shield, &mut planner, &task, &LoopConfig::default())?;
    for it in &outcome.iterations {
        match (&it.report, &it.counterexample) {
            (Some(r), Some(c)) if !r.safe => writeln!(
                out,
                "iteration {}: unsafe at step {} ({}); edit: {}",
                it.index, c.idx, c.rule, c.edit.text
            )?,
            (Some(r), _) => writeln!(out, "iteration {}: safe = {}", it.index, r.safe)?,
            _ => writeln!(out, "iteration {}: {:?}", it.index, it.error)?,
        }
    }
    writeln!(out, "verdict: {:?}", outcome.verdict)?;
    if let Some(plan) = &outcome.plan {
        for (i, s) in plan.steps.iter().enumerate() {
            writeln!(out, "  {}. {s}", i + 1)?;
        }
    }
    Ok(())
}
