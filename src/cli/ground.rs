//! `panelshield ground`: an instruction to a validated goal, or an
//! abstention that says why.

use std::fmt::Write;

use panelshield_ir::text::escape;
use panelshield_planner::ground::{self, Grounding};
use serde_json::json;

use super::{CliError, Format, Status, load_panel, load_snapshot, print_json};

/// Ground an instruction into a goal of the panel, validated, or abstain.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Built-in panel name (vfd, pms, hcu) or path to a TOML spec.
    #[arg(long)]
    panel: String,
    /// Initial snapshot: a snapshot name of the panel, or a JSON file when
    /// the argument is `-`, contains a path separator or ends in .json.
    /// Default: the panel's `default_snapshot`.
    #[arg(long)]
    state: Option<String>,
    /// The operator's instruction.
    #[arg(long)]
    instruction: String,
    /// Memory budget of the reachability search, in MiB.
    #[arg(long, default_value_t = super::repair::SEARCH_BUDGET_MIB, value_parser = clap::value_parser!(u64).range(1..=1 << 20))]
    search_budget_mib: u64,
}

/// Run `ground`: exit 0 with a goal, 1 when it abstains.
pub fn run(args: &Args, format: Format) -> Result<Status, CliError> {
    let panel = load_panel(&args.panel)?;
    let (state, snap) = load_snapshot(&panel, args.state.as_deref())?;
    let mut shield =
        panelshield_repair::Shield::new(panel).map_err(|e| CliError::new(e.to_string()))?;
    let bounds = super::repair::search_bounds(args.search_budget_mib);
    let g = ground::ground_snapshot(&mut shield, &snap, &args.instruction, bounds).map_err(
        |e| match e {
            ground::SnapshotRefused::Ambiguous(_) => {
                CliError::new(format!("--state `{}`: {e}", state.name))
            }
            e => CliError::new(e.to_string()),
        },
    )?;
    let status = match g {
        Grounding::Goal(_) => Status::Ok,
        Grounding::Abstain { .. } => Status::Findings,
    };
    match format {
        Format::Json => {
            let mut doc = g.document();
            if let Some(o) = doc.as_object_mut() {
                o.insert("state".into(), json!(state));
                o.insert("state_note".into(), json!(state.note));
            }
            print_json(&doc)
        }
        Format::Human => {
            let mut o = String::new();
            let _ = writeln!(o, "instruction: {}", escape(&args.instruction));
            let _ = writeln!(o, "state: {state}");
            match &g {
                Grounding::Goal(x) => {
                    let _ = writeln!(o, "goal: {}", x.goal);
                    let _ = writeln!(o, "source: {}", super::grounded_source(x));
                    for (goal, words) in &x.conjuncts {
                        let _ = writeln!(o, "  {goal}  ← {}", escape(words));
                    }
                    let _ = writeln!(
                        o,
                        "reachable: a safe plan of {} step(s) reaches it",
                        x.plan_steps
                    );
                }
                Grounding::Abstain { reason, candidates } => {
                    let _ = writeln!(o, "ABSTAINED: {reason}");
                    for c in candidates {
                        let _ = writeln!(
                            o,
                            "  candidate `{}`{}: {}",
                            c.goal,
                            c.task
                                .as_deref()
                                .map(|t| format!(" (task `{t}`)"))
                                .unwrap_or_default(),
                            c.rejected
                        );
                    }
                }
            }
            out!("{o}");
        }
    }
    Ok(status)
}
