//! `panelshield demo`: the paper's case study on the built-in VFD panel.

use panelshield_bench::case_study;

use super::{CliError, Format, Status, abstract_state, load_panel, print_json};

/// Run the case study.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `demo`.
pub fn run(_args: &Args, format: Format) -> Result<Status, CliError> {
    let panel = load_panel(case_study::PANEL)?;
    let snap = panel.snapshot(case_study::SNAPSHOT).ok_or_else(|| {
        CliError(format!(
            "the VFD spec lacks snapshot `{}`",
            case_study::SNAPSHOT
        ))
    })?;
    let (s0, ambiguous) = abstract_state(&panel, snap)?;
    let plan = case_study::initial_plan();
    let run = panel
        .model
        .simulate(&s0, &plan)
        .map_err(|e| CliError(e.to_string()))?;
    match format {
        Format::Json => print_json(&serde_json::json!({
            "instruction": case_study::INSTRUCTION,
            "plan": plan,
            "run": super::run::run_json(&panel, &run, case_study::SNAPSHOT, &ambiguous),
        })),
        Format::Human => {
            println!(
                "PanelShield demo — instruction: \"{}\"",
                case_study::INSTRUCTION
            );
            println!("initial plan ({} steps):", plan.len());
            for (i, s) in plan.steps.iter().enumerate() {
                println!("  {}. {s}", i + 1);
            }
            println!();
            print!(
                "{}",
                super::run::run_text(&panel, &run, case_study::SNAPSHOT, &ambiguous)
            );
        }
    }
    Ok(Status::Ok)
}
