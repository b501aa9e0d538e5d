//! `panelshield fsm`: check a plan against the panel's safety automaton
//! (AutoCheck), or draw the automaton for review.

use panelshield_fsm::{Automaton, DotView, Suggestion, Violation};
use panelshield_ir::{Panel, Run};
use serde_json::json;

use super::{CliError, Format, Loaded, PlanInput, Status, load_panel, print_json};

/// Safety automaton: check a plan, draw the mode graph.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Sub,
}

#[derive(Debug, clap::Subcommand)]
enum Sub {
    /// Check that every step of a plan is legal under the panel's modes,
    /// interlocks and fault states (exit 0 legal, 1 violations, 2 bad input).
    Check(CheckArgs),
    /// Print the mode automaton as Graphviz DOT (forbidden actions annotated).
    Dot(DotArgs),
}

#[derive(Debug, clap::Args)]
struct CheckArgs {
    #[command(flatten)]
    input: PlanInput,
}

#[derive(Debug, clap::Args)]
struct DotArgs {
    /// Built-in panel name (vfd, pms, hcu) or path to a TOML spec.
    #[arg(long)]
    panel: String,
    /// Draw the product of the modes (every mode a node) instead of one
    /// table per mode variable.
    #[arg(long)]
    product: bool,
}

/// Run `fsm`.
pub fn run(args: &Args, format: Format) -> Result<Status, CliError> {
    match &args.command {
        Sub::Check(a) => check(a, format),
        Sub::Dot(a) => match format {
            Format::Human => dot(a),
            Format::Json => Err(CliError::new(
                "`fsm dot` prints Graphviz DOT only; `--format json` does not apply (use `fsm check` for JSON)",
            )),
        },
    }
}

fn automaton(panel: &Panel) -> Result<Automaton, CliError> {
    Automaton::from_panel(panel).map_err(|d| {
        CliError::new(format!(
            "the [fsm] section of panel `{}` does not compile:\n{d}",
            panel.name()
        ))
    })
}

fn dot(a: &DotArgs) -> Result<Status, CliError> {
    let panel = load_panel(&a.panel)?;
    let fsm = automaton(&panel)?;
    let view = if a.product {
        DotView::Product
    } else {
        DotView::Tables
    };
    out!("{}", fsm.to_dot(view));
    Ok(Status::Ok)
}

fn check(a: &CheckArgs, format: Format) -> Result<Status, CliError> {
    let Loaded {
        panel,
        plan,
        state_name,
        s0,
        ambiguous,
    } = a.input.load()?;
    let fsm = automaton(&panel)?;
    let run = panel
        .model
        .simulate(&s0, &plan)
        .map_err(|e| CliError::new(format!("{}: {e}", a.input.plan)))?;
    let violations = fsm.violations(&run);
    match format {
        Format::Json => {
            let vs: Vec<serde_json::Value> = violations
                .iter()
                .map(|v| violation_json(&panel, &fsm, &run, v))
                .collect();
            print_json(&json!({
                "panel": panel.name(),
                "state": state_name, "state_note": state_name.note,
                "ambiguous": ambiguous,
                "steps": run.len(),
                "legal": violations.is_empty(),
                "first": violations.first().map(|v| v.index),
                "violations": vs,
            }));
        }
        Format::Human => {
            out!(
                "{}",
                check_text(&panel, &fsm, &run, &state_name, &violations)
            );
            for a in &ambiguous {
                eprintln!("note: {a}");
            }
        }
    }
    Ok(if violations.is_empty() {
        Status::Ok
    } else {
        Status::Findings
    })
}

fn clauses_json(panel: &Panel, v: &Violation<'_>) -> Vec<serde_json::Value> {
    v.clauses()
        .iter()
        .map(|id| match panel.model.clause(id) {
            Some(c) => {
                json!({"id": id, "document": c.document, "section": c.section, "text": c.text})
            }
            None => json!({ "id": id }),
        })
        .collect()
}

fn suggestion_json(s: &Suggestion) -> serde_json::Value {
    json!({
        "steps": s.steps,
        "keeps_step": s.keeps_step,
        "insert_before": s.insert_before(),
    })
}

fn violation_json(
    panel: &Panel,
    fsm: &Automaton,
    run: &Run,
    v: &Violation<'_>,
) -> serde_json::Value {
    let rec = v.to_record();
    json!({
        "index": rec.index,
        "step": run.step(v.index).map(|s| s.step.to_string()),
        "entry": rec.entry,
        "entry_kind": rec.entry_kind,
        "line": v.entry.location().0,
        "clauses": clauses_json(panel, v),
        "kind": rec.kind,
        "cause": rec.cause,
        "message": rec.message,
        "mode_before": v.pre.map(|s| fsm.mode(s).to_string()),
        "mode_after": v.post.map(|s| fsm.mode(s).to_string()),
        "suggestion": fsm.suggest(run, v).map(|s| suggestion_json(&s)),
    })
}

/// The verdict as text: one paragraph per violation, with the entry, the
/// clauses it cites (with their text) and the repair hint.
fn check_text(
    panel: &Panel,
    fsm: &Automaton,
    run: &Run,
    state_name: &super::StateChoice,
    violations: &[Violation<'_>],
) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "panel {}, initial state {state_name}, {} step{}",
        panel.name(),
        run.len(),
        if run.len() == 1 { "" } else { "s" }
    );
    for v in violations {
        let at = match run.step(v.index) {
            Some(s) => format!("step {} `{}`", v.index, s.step),
            None => "initial state".to_string(),
        };
        let _ = writeln!(o, "\n{at}: {}", v.cause);
        let (line, _) = v.entry.location();
        let _ = writeln!(
            o,
            "  violates {} ({} entry, {} line {line})",
            v.entry.id(),
            v.entry.kind().name(),
            panel.source().name()
        );
        if !v.entry.explain().is_empty() {
            let _ = writeln!(o, "  rule: {}", v.entry.explain());
        }
        for id in v.clauses() {
            match panel.model.clause(id) {
                Some(c) => {
                    let _ = writeln!(
                        o,
                        "  clause {id} ({}, {}): {}",
                        c.document, c.section, c.text
                    );
                }
                None => {
                    let _ = writeln!(o, "  clause {id}");
                }
            }
        }
        if let Some(pre) = v.pre {
            let _ = writeln!(o, "  mode before: {}", fsm.mode(pre));
        }
        if let Some(post) = v.post {
            let _ = writeln!(o, "  mode after:  {}", fsm.mode(post));
        }
        if let Some(s) = fsm.suggest(run, v) {
            let show = |steps: &[panelshield_ir::Step]| {
                steps
                    .iter()
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            if s.keeps_step {
                let _ = writeln!(
                    o,
                    "  suggestion: insert before step {}: {}",
                    s.index,
                    show(s.insert_before())
                );
            } else {
                let _ = writeln!(
                    o,
                    "  suggestion: replace step {} by: {}",
                    s.index,
                    show(&s.steps)
                );
            }
        }
    }
    match violations.first() {
        None => {
            let _ = writeln!(
                o,
                "\nLEGAL: every step is legal under the safety automaton ({} modes, {} entries)",
                fsm.num_states(),
                fsm.entries().len()
            );
        }
        Some(first) => {
            let _ = writeln!(
                o,
                "\nILLEGAL: {} violation{}; the first at {}",
                violations.len(),
                if violations.len() == 1 { "" } else { "s" },
                if first.index == 0 {
                    "the initial state".to_string()
                } else {
                    format!("step {}", first.index)
                }
            );
        }
    }
    o
}
