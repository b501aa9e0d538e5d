//! Plan → verified UR3 waypoints → URScript: the shield runs the whole rule
//! base and the reach stage; only a plan it passes becomes a program.
//!
//! `cargo run --example ur3_urscript`

use std::error::Error;
use std::io::Write;

use panelshield::bench::panels;
use panelshield::ir::{Plan, Step};
use panelshield::repair::shield::Shield;
use panelshield::robot::{Arm, Layout, Model, Speeds, check_plan, to_urscript};

fn main() -> Result<(), Box<dyn Error>> {
    run(&mut std::io::stdout().lock())
}

/// The example's work, writing to `out` (the examples test calls it).
pub fn run(out: &mut dyn Write) -> Result<(), Box<dyn Error>> {
    let panel = panels::load("vfd")?;
    let z = panel
        .snapshot("ready_local")
        .ok_or("snapshot ready_local")?
        .clone();
    let plan = Plan::new(vec![
        Step::set_point("speed_knob", 10.0, "Hz"),
        Step::selector("direction_selector", "FWD"),
        Step::safety_check("ready_lamp", "ready"),
        Step::press("start_button"),
        Step::safety_check("run_lamp", "running"),
        Step::press("stop_button"),
        Step::wait(15.0),
        Step::safety_check("zero_speed_lamp", "standstill"),
        Step::selector("direction_selector", "OFF"),
    ]);
    let arm = Arm::new(Model::Ur3);
    let layout = Layout::from_panel(&panel)?;
    let mut shield = Shield::new(panel)?.with_reach_for(arm)?;
    let report = shield.verify(&plan, &z)?;
    if !report.safe {
        for v in &report.violations {
            writeln!(out, "step {}: {} {}", v.idx, v.rule, v.cause.sentence)?;
        }
        return Err("the plan is not verified; no robot program".into());
    }
    // Verified by every rule and the reach stage: map it to waypoints.
    let model = &shield.panel().model;
    let (s0, _) = model.abstract_snapshot(&z)?;
    let run = model.simulate(&s0, &plan)?;
    let robot_plan = check_plan(&arm, &layout, &run)?;
    writeln!(
        out,
        "{} steps, {} waypoints",
        robot_plan.steps.len(),
        robot_plan.waypoints.len()
    )?;
    let script = to_urscript(&robot_plan, &Speeds::default());
    writeln!(out, "{script}")?;
    Ok(())
}
