//! `panelshield run`: print the run R = ⟨s0, η1, s1, …⟩ of a plan.

use panelshield_ir::{Panel, Run};
use serde_json::json;

use super::{CliError, Format, Loaded, PlanInput, Status, print_json};

/// Print the run of a plan.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    input: PlanInput,
}

/// Run `run`.
pub fn run(args: &Args, format: Format) -> Result<Status, CliError> {
    let Loaded {
        panel,
        plan,
        state_name,
        s0,
        ambiguous,
    } = args.input.load()?;
    let run = panel
        .model
        .simulate(&s0, &plan)
        .map_err(|e| CliError::new(format!("{}: {e}", args.input.plan)))?;
    match format {
        Format::Json => print_json(&run_json(&panel, &run, &state_name, &ambiguous)),
        Format::Human => out!("{}", run_text(&panel, &run, &state_name, &ambiguous)),
    }
    Ok(Status::Ok)
}

/// The run as JSON: `{panel, state, ambiguous, states: [{index, step, values}]}`.
pub fn run_json(
    panel: &Panel,
    run: &Run,
    state_name: &super::StateChoice,
    ambiguous: &[panelshield_ir::Ambiguity],
) -> serde_json::Value {
    let states: Vec<serde_json::Value> = (0..run.num_states())
        .map(|i| {
            let values: serde_json::Map<String, serde_json::Value> = panel
                .model
                .vars()
                .iter()
                .zip(run.state(i))
                .map(|(v, &x)| (v.name.clone(), v.value_json(x)))
                .collect();
            json!({
                "index": i,
                "step": run.step(i).map(|s| serde_json::to_value(&s.step).unwrap_or_default()),
                "values": values,
            })
        })
        .collect();
    // Units of the numeric variables, once (the values are bare numbers).
    let units: serde_json::Map<String, serde_json::Value> = panel
        .model
        .vars()
        .iter()
        .filter_map(|v| match &v.ty {
            panelshield_ir::VarType::Number { unit, .. } => Some((v.name.clone(), json!(unit))),
            _ => None,
        })
        .collect();
    json!({
        "panel": panel.name(),
        "state": state_name,
        "state_note": state_name.note,
        "ambiguous": ambiguous,
        "units": units,
        "states": states,
    })
}

/// The run as text: each step and the state after it; changed values are
/// marked `*`, unknown ones print as `?`.
pub fn run_text(
    panel: &Panel,
    run: &Run,
    state_name: &super::StateChoice,
    ambiguous: &[panelshield_ir::Ambiguity],
) -> String {
    use std::fmt::Write;
    let m = &panel.model;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "panel {} — initial state from {state_name}",
        panel.name()
    );
    for a in ambiguous {
        let _ = writeln!(out, "  ! {a}");
    }
    for i in 0..run.num_states() {
        if let Some(s) = run.step(i) {
            let _ = writeln!(out, "η{i}  {}", s.step);
        }
        let _ = write!(out, "s{i}");
        let prev = i.checked_sub(1).map(|j| run.state(j));
        let mut line = String::new();
        for (k, (v, &x)) in m.vars().iter().zip(run.state(i)).enumerate() {
            let changed = prev.is_some_and(|p| p[k] != x);
            if i > 0 && !changed {
                continue;
            }
            let _ = write!(
                line,
                "  {}{}={}",
                if changed { "*" } else { "" },
                v.name,
                v.show(x)
            );
        }
        if i > 0 && line.is_empty() {
            line.push_str("  (no change)");
        }
        let _ = writeln!(out, "{line}");
    }
    out
}
