//! The paper's case study: "low-speed forward cold start in local mode".
//!
//! The drive was last run in reverse: at cold start the direction selector
//! still stands at REV. The initial plan, as a planner that has not read
//! clause VFD-M-4.2 writes it, turns the selector straight to FWD.

use panelshield_ir::{Plan, Step, TriggerAction};

/// The operator's instruction.
pub const INSTRUCTION: &str = "low-speed forward cold start in local mode";

/// The panel.
pub const PANEL: &str = "vfd";

/// The initial snapshot's name in the VFD spec.
pub const SNAPSHOT: &str = "cold_start";

/// The goal of the instruction (the VFD task `cold_start_local_fwd`).
pub const GOAL: &str = "control_place == LOCAL & direction == FWD & drive_state == RUN & speed_ref >= 5 Hz & speed_ref <= 15 Hz";

/// The flawed initial plan: it powers up with the selector at REV and
/// reverses to FWD without passing OFF.
pub fn initial_plan() -> Plan {
    let mut plan = Plan::new(vec![
        Step::ModeSwitch {
            control: "main_switch".into(),
            mode: "ON".into(),
        },
        Step::ModeSwitch {
            control: "local_remote".into(),
            mode: "LOCAL".into(),
        },
        Step::Selector {
            control: "source_selector".into(),
            position: "PANEL".into(),
        },
        Step::SetPoint {
            control: "speed_knob".into(),
            value: 10.0,
            unit: "Hz".into(),
        },
        Step::Selector {
            control: "direction_selector".into(),
            position: "FWD".into(),
        },
        Step::SafetyCheck {
            control: "ready_lamp".into(),
            condition: "ready".into(),
        },
        Step::ControlTrigger {
            control: "start_button".into(),
            action: TriggerAction::Press,
        },
    ]);
    plan.rationale = Some(
        "Power up, take local control, set a low panel speed, select forward, check READY, start."
            .into(),
    );
    plan
}

/// A safe 50-step VFD plan from snapshot `ready_local` — run forward, stop,
/// wait for standstill, reverse, … — every step checked in full. The
/// verifier benches measure on it.
pub fn fifty_step_plan() -> Plan {
    use crate::steps::{check, observe, press, sel, set, wait};
    let cycle = |dir: &str| {
        vec![
            set("speed_knob", 10.0, "Hz"),
            sel("direction_selector", dir),
            check("ready_lamp", "ready"),
            press("start_button"),
            check("run_lamp", "running"),
            press("stop_button"),
            wait(15.0),
            check("zero_speed_lamp", "standstill"),
            sel("direction_selector", "OFF"),
            observe("speed_display"),
        ]
    };
    Plan::new(
        (0..5)
            .flat_map(|i| cycle(if i % 2 == 0 { "FWD" } else { "REV" }))
            .collect(),
    )
}
