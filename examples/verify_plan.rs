//! Verify a plan built in code against the built-in VFD panel and print the
//! counterexample Ω of its earliest violation.
//!
//! `cargo run --example verify_plan`

use std::error::Error;
use std::io::Write;

use panelshield::ir::{Plan, Snapshot, Step};
use panelshield::repair::shield::Shield;

fn main() -> Result<(), Box<dyn Error>> {
    run(&mut std::io::stdout().lock())
}

/// The example's work, writing to `out` (the examples test calls it).
pub fn run(out: &mut dyn Write) -> Result<(), Box<dyn Error>> {
    let panel = panelshield::ir::Panel::load("vfd")?;
    // What perception read off the panel: a cold drive, the direction
    // selector still at REV from the last run.
    let z = Snapshot::builder()
        .panel("vfd")
        .bit("main_power", false)
        .bit("e_stop", false)
        .bit("run_enable", true)
        .bit("fault_cause", false)
        .state("control_place", "REMOTE")
        .state("source", "VFD")
        .state("direction", "REV")
        .state("drive_state", "NOT_READY")
        .state("motor", "STANDSTILL")
        .reading("speed_ref", 0.0)
        .confidence(0.95)
        .build_for(&panel.model)?;
    // Power up with the selector at REV (VFD-M-2.1), then reverse to forward
    // without passing OFF (VFD-M-4.2).
    let plan = Plan::new(vec![
        Step::mode_switch("main_switch", "ON"),
        Step::mode_switch("local_remote", "LOCAL"),
        Step::selector("source_selector", "PANEL"),
        Step::set_point("speed_knob", 10.0, "Hz"),
        Step::selector("direction_selector", "FWD"),
        Step::safety_check("ready_lamp", "ready"),
        Step::press("start_button"),
    ]);

    let mut shield = Shield::new(panel)?;
    // One call: the report, and Ω built from the same inputs.
    let checked = shield.check(&plan, &z)?;
    writeln!(out, "safe: {}", checked.is_safe())?;
    for v in &checked.report().violations {
        writeln!(
            out,
            "step {}: {} {} — {}",
            v.idx,
            v.tag.as_str(),
            v.rule,
            v.cause.sentence
        )?;
    }
    // Ω of the earliest violation, with its minimal shield-checked edit.
    if let Some(omega) = checked.counterexample() {
        writeln!(out, "\nΩ:\n{}", omega.to_prompt())?;
        if let Some(edit) = &omega.edit.edit
            && let Some(fixed) = edit.apply(&plan)
        {
            let again = shield.check(&fixed, &z)?;
            writeln!(out, "\nwith the edit applied, safe: {}", again.is_safe())?;
        }
    }
    Ok(())
}
