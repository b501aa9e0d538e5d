//! `panelshield spec check`: validate a panel spec, print all diagnostics.

use serde_json::json;

use super::{CliError, Format, Status, print_json};

/// Panel spec commands.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Debug, clap::Subcommand)]
enum Cmd {
    /// Validate a spec — the model, the LTL rules, the safety automaton
    /// (`[fsm]`) and the robot layout (`[layout]`) — and print every
    /// diagnostic with file, line and column.
    Check {
        /// Built-in panel name (vfd, pms, hcu) or path to a TOML spec.
        #[arg(long)]
        panel: String,
    },
    /// What a panel offers before you write a plan: its controls (kind,
    /// positions, the primitives each accepts, a knob's unit and range, the
    /// conditions an indicator can be checked for), variables, snapshots,
    /// tasks with their phrases, and the rules (LTL rules and the safety
    /// automaton's entries) with the clauses they cite.
    Describe {
        /// Built-in panel name (vfd, pms, hcu) or path to a TOML spec.
        #[arg(long)]
        panel: String,
    },
    /// Print the JSON Schema of the plan format (for structured LLM
    /// output). With `--panel`, the panel's own schema: its controls,
    /// positions, actions, conditions, units and ranges as enums, consts
    /// and bounds, so a constrained decoder can only write steps the panel
    /// gives semantics to.
    PlanSchema {
        /// Built-in panel name (vfd, pms, hcu) or path to a TOML spec;
        /// without it, the generic schema of the format.
        #[arg(long)]
        panel: Option<String>,
    },
}

/// Run `spec ...`.
pub fn run(args: &Args, format: Format) -> Result<Status, CliError> {
    match &args.cmd {
        Cmd::PlanSchema { panel: None } => {
            print_json(&panelshield_ir::plan_json_schema());
            Ok(Status::Ok)
        }
        Cmd::PlanSchema { panel: Some(panel) } => {
            let p = panelshield_repair::load_checked(panel).map_err(|e| super::load_error(&e))?;
            print_json(&p.model.plan_schema());
            Ok(Status::Ok)
        }
        Cmd::Describe { panel } => {
            let p = panelshield_repair::load_checked(panel).map_err(|e| super::load_error(&e))?;
            let d = panelshield_repair::describe::describe(&p)
                .map_err(|e| CliError::new(e.to_string()))?;
            match format {
                Format::Json => {
                    print_json(&serde_json::to_value(&d).map_err(|e| CliError::new(e.to_string()))?)
                }
                Format::Human => out!("{}", d.to_text()),
            }
            Ok(Status::Ok)
        }
        Cmd::Check { panel } => match panelshield_repair::load_checked(panel) {
            Ok(p) => {
                match format {
                    Format::Json => print_json(&json!({
                        "panel": p.name(),
                        "valid": true,
                        "hash": p.source_hash(),
                        "variables": p.model.vars().len(),
                        "controls": p.model.controls().len(),
                        "actions": p.model.actions().len(),
                        "clauses": p.model.clauses().len(),
                        "rules": p.rules.len(),
                        "tasks": p.tasks.len(),
                        "snapshots": p.snapshots.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>(),
                        "diagnostics": [],
                    })),
                    Format::Human => outln!(
                        "{}: ok — {} variables, {} controls, {} actions, {} clauses, {} rules, {} tasks, {} snapshots",
                        p.source().name(),
                        p.model.vars().len(),
                        p.model.controls().len(),
                        p.model.actions().len(),
                        p.model.clauses().len(),
                        p.rules.len(),
                        p.tasks.len(),
                        p.snapshots.len()
                    ),
                }
                Ok(Status::Ok)
            }
            Err(panelshield_ir::LoadError::Invalid(d)) => {
                match format {
                    Format::Json => print_json(&json!({ "valid": false, "diagnostics": d.0 })),
                    Format::Human => {
                        outln!("{d}");
                        outln!(
                            "{} diagnostic{}",
                            d.0.len(),
                            if d.0.len() == 1 { "" } else { "s" }
                        );
                    }
                }
                Ok(Status::Findings)
            }
            Err(e) => Err(super::load_error(&e)),
        },
    }
}
