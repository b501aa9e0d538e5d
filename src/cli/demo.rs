//! `panelshield demo`: the paper's case study on the built-in VFD panel —
//! the flawed initial plan is verified, rejected at the right step, repaired
//! from Ω by the symbolic planner, re-verified and printed.

use panelshield_bench::case_study;
use panelshield_planner::SymbolicPlanner;
use panelshield_repair::repair_loop::{self, LoopConfig, RepairTask};

use super::{CliError, Format, Status, load_panel, print_json};

/// Run the case study.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `demo`.
pub fn run(_args: &Args, format: Format) -> Result<Status, CliError> {
    let panel = load_panel(case_study::PANEL)?;
    let snapshot = panel
        .snapshot(case_study::SNAPSHOT)
        .ok_or_else(|| {
            CliError::new(format!(
                "the VFD spec lacks snapshot `{}`",
                case_study::SNAPSHOT
            ))
        })?
        .clone();
    // The paper's robot.
    let mut shield = super::verify::shield_of(panel, panelshield_robot::ArmModel::Ur3)?;
    let task = RepairTask {
        instruction: case_study::INSTRUCTION.into(),
        goal: Some(case_study::GOAL.into()),
        snapshot,
        initial_plan: Some(case_study::initial_plan()),
    };
    let mut planner = SymbolicPlanner::new();
    let out = repair_loop::run(&mut shield, &mut planner, &task, &LoopConfig::default())
        .map_err(|e| CliError::new(e.to_string()))?;
    match format {
        Format::Json => print_json(&serde_json::to_value(&out).unwrap_or_default()),
        Format::Human => {
            outln!("PanelShield demo — the paper's case study on the built-in VFD panel.");
            outln!(
                "The drive was last run in reverse, so at cold start the direction selector stands at REV."
            );
            outln!(
                "The initial plan (as an LLM that skipped clause VFD-M-4.2 writes it) is verified first.\n"
            );
            let state = super::StateChoice::named(case_study::SNAPSHOT.into());
            out!("{}", super::repair::render(&out, &state, None));
        }
    }
    Ok(if out.is_safe() {
        Status::Ok
    } else {
        Status::Findings
    })
}
