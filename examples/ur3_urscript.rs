//! Plan → verified UR3 waypoints → URScript: the shield runs the whole rule
//! base and the reach stage; only a plan it passes becomes a program.
//!
//! `cargo run --example ur3_urscript`

use std::error::Error;
use std::io::Write;

use panelshield::ir::{Plan, Step};
use panelshield::repair::shield::Shield;
use panelshield::robot::{Arm, ArmModel, Speeds};

fn main() -> Result<(), Box<dyn Error>> {
    run(&mut std::io::stdout().lock())
}

/// The example's work, writing to `out` (the examples test calls it).
pub fn run(out: &mut dyn Write) -> Result<(), Box<dyn Error>> {
    let panel = panelshield::ir::Panel::load("vfd")?;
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
    let arm = Arm::new(ArmModel::Ur3);
    let mut shield = Shield::new(panel)?.with_reach_for(arm)?;
    // One call: Abs, both checks, the reach stage, and Ω when it fails.
    let checked = shield.check(&plan, &z)?;
    let Some(verified) = checked.verified() else {
        if let Some(omega) = checked.counterexample() {
            writeln!(out, "{omega}")?;
        }
        return Err("the plan is not verified; no robot program".into());
    };
    // Only a verified plan has a program; its waypoints are the ones the
    // reach stage solved (IK is not run again).
    let robot_plan = verified.robot_plan().ok_or("the reach stage ran")?;
    writeln!(
        out,
        "{} steps, {} waypoints",
        robot_plan.steps.len(),
        robot_plan.waypoints.len()
    )?;
    let script = verified
        .to_urscript(&Speeds::default())
        .ok_or("verified waypoints")?;
    writeln!(out, "{script}")?;
    Ok(())
}
