//! `panelshield repair`: the closed loop generate → verify → repair.

use std::fmt::Write;

use panelshield_planner::SymbolicPlanner;
use panelshield_planner::openai::OpenAiPlanner;
use panelshield_planner::scripted::ScriptedPlanner;
use panelshield_repair::planner::Planner;
use panelshield_repair::repair_loop::{
    self, LoopConfig, LoopVerdict, Outcome, PlanSource, RepairMode, RepairTask,
};

use panelshield_ir::text::escape;

use super::{
    CliError, Format, Status, load_panel, load_plan, load_snapshot, one_stdin, print_json,
    read_input,
};

/// Plan, verify and repair until safe or out of budget.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Built-in panel name (vfd, pms, hcu) or path to a TOML spec.
    #[arg(long)]
    panel: String,
    /// The operator's instruction. Without --goal the grounding stage
    /// turns it into the goal from the words and the snapshot (as
    /// `panelshield ground`), or the command stops with why it abstained.
    #[arg(long, required_unless_present = "goal")]
    instruction: Option<String>,
    /// The goal as a proposition, e.g. "mode == LOCAL & running".
    #[arg(long)]
    goal: Option<String>,
    /// Initial snapshot: a snapshot name of the panel, or a JSON file when
    /// the argument is `-`, contains a path separator or ends in .json
    /// (write ./NAME for a file without that suffix). Default: the panel's
    /// `default_snapshot`.
    #[arg(long)]
    state: Option<String>,
    /// A plan to start from (verified and repaired instead of generated).
    #[arg(long)]
    plan: Option<String>,
    /// The planner: symbolic, openai, or scripted:FILE (JSON array or JSONL of plans).
    #[arg(long, default_value = "symbolic")]
    planner: String,
    /// How the planner writes a plan: whole (one reply per plan) or
    /// stepwise (with --planner openai: the shield offers the steps that
    /// may come next, numbered, and the model picks one number per step,
    /// until it says done; the plan is then verified as every plan).
    #[arg(long, default_value = "whole", value_parser = ["whole", "stepwise"])]
    decode: String,
    /// Most planner calls.
    #[arg(long, default_value_t = 8)]
    max_iters: usize,
    /// How rejected plans are repaired: llm (the planner rewrites the plan
    /// from the counterexample, the paper's method) or edit (the loop
    /// applies edits and goal completions the shield has verified, and
    /// asks the planner only when there is none).
    #[arg(long, default_value = "llm")]
    repair: String,
    /// The arm the reach stage checks (when the panel has a `[layout]`):
    /// ur3 or ur3e.
    #[arg(long, default_value = "ur3")]
    model: String,
    /// Memory budget of the symbolic planner's search, in MiB: beyond it
    /// the search stops with "search budget exhausted".
    #[arg(long, default_value_t = SEARCH_BUDGET_MIB, value_parser = clap::value_parser!(u64).range(1..=1 << 20))]
    pub search_budget_mib: u64,
}

/// The default of `--search-budget-mib`:
/// [`panelshield_repair::search::DEFAULT_MAX_BYTES`] in MiB.
pub const SEARCH_BUDGET_MIB: u64 = (panelshield_repair::search::DEFAULT_MAX_BYTES >> 20) as u64;

/// The symbolic planner with a search budget of `mib` MiB.
pub fn symbolic(mib: u64) -> SymbolicPlanner {
    SymbolicPlanner::with_bounds(search_bounds(mib))
}

/// The default search bounds with a byte budget of `mib` MiB.
pub fn search_bounds(mib: u64) -> panelshield_repair::search::SearchBounds {
    panelshield_repair::search::SearchBounds {
        max_bytes: usize::try_from(mib << 20).unwrap_or(usize::MAX),
        ..Default::default()
    }
}

/// Build a planner from its CLI name (`search_mib`: the symbolic
/// planner's search budget).
pub fn make_planner(name: &str, search_mib: u64) -> Result<Box<dyn Planner>, CliError> {
    if name == "symbolic" {
        return Ok(Box::new(symbolic(search_mib)));
    }
    if name == "openai" {
        return Ok(Box::new(
            OpenAiPlanner::from_env().map_err(|e| CliError::new(e.to_string()))?,
        ));
    }
    if let Some(path) = name.strip_prefix("scripted:") {
        let text = read_input(path)?;
        return Ok(Box::new(
            ScriptedPlanner::from_json(&text).map_err(|e| CliError::new(format!("{path}: {e}")))?,
        ));
    }
    Err(CliError::new(format!(
        "unknown planner `{name}`; expected symbolic, openai or scripted:FILE"
    )))
}

/// Steps a step-wise decoded plan has at most.
pub const STEPWISE_MAX_STEPS: usize = 32;

/// The step-wise decoder over the planner named `name` (only `openai`
/// has a model to choose).
pub fn stepwise_planner(name: &str) -> Result<Box<dyn Planner>, CliError> {
    use panelshield_planner::stepwise::{OpenAiChooser, StepwisePlanner};
    if name != "openai" {
        return Err(CliError::new(format!(
            "--decode stepwise needs --planner openai (a model that picks among the offered steps), not `{name}`"
        )));
    }
    let client = OpenAiPlanner::from_env().map_err(|e| CliError::new(e.to_string()))?;
    Ok(Box::new(StepwisePlanner::new(
        OpenAiChooser::new(client),
        STEPWISE_MAX_STEPS,
    )))
}

/// Run `repair`.
pub fn run(args: &Args, format: Format) -> Result<Status, CliError> {
    if args.max_iters == 0 {
        return Err(CliError::new("--max-iters must be at least 1"));
    }
    let repair = RepairMode::from_name(&args.repair).ok_or_else(|| {
        CliError::new(format!(
            "--repair: unknown mode `{}`; expected llm or edit",
            args.repair
        ))
    })?;
    if let Some(plan) = &args.plan {
        one_stdin(plan, args.state.as_deref())?;
    }
    let panel = load_panel(&args.panel)?;
    let (state_name, snapshot) = load_snapshot(&panel, args.state.as_deref())?;
    let initial_plan = args.plan.as_deref().map(load_plan).transpose()?;
    let instruction = args.instruction.clone().unwrap_or_default();
    // The goal: explicit, or grounded from the instruction (the task
    // templates, then the panel's words; validated). Without one
    // the loop cannot tell when the task is done (an empty plan would be
    // "safe"), so it is required whatever the planner.
    let (goal, source) = match &args.goal {
        Some(g) => {
            panel
                .parse_prop(g)
                .map_err(|e| CliError::new(format!("--goal: {e}")))?;
            (g.clone(), super::goal_source(&panel, &instruction, true))
        }
        None => super::ground_goal(&panel, &snapshot, &instruction, args.search_budget_mib)?,
    };
    let mut planner = if args.decode == "stepwise" {
        stepwise_planner(&args.planner)?
    } else {
        make_planner(&args.planner, args.search_budget_mib)?
    };
    let model = super::robot::parse_model(&args.model)?;
    let mut shield = super::verify::shield_of(panel, model)?;
    let task = RepairTask {
        instruction,
        goal: Some(goal),
        snapshot,
        initial_plan,
    };
    let config = LoopConfig {
        max_iters: args.max_iters,
        repair,
        ..LoopConfig::default()
    };
    let out = repair_loop::run(&mut shield, planner.as_mut(), &task, &config)
        .map_err(|e| CliError::new(e.to_string()))?;
    match format {
        Format::Json => print_json(&serde_json::to_value(&out).unwrap_or_default()),
        Format::Human => out!("{}", render(&out, &state_name, Some(&source))),
    }
    Ok(if out.is_safe() {
        Status::Ok
    } else {
        Status::Findings
    })
}

/// Each iteration's plan, Ω and edit, then the verdict; `goal_source`
/// says where the goal came from (`--goal`, a task template).
pub fn render(out: &Outcome, state: &super::StateChoice, goal_source: Option<&str>) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "panel {} (spec {}) from {state}; planner {}",
        out.panel, out.spec_hash, out.planner
    );
    if !out.task.instruction.is_empty() {
        let _ = writeln!(s, "instruction: \"{}\"", escape(&out.task.instruction));
    }
    if let Some(g) = &out.task.goal {
        let _ = match goal_source {
            Some(from) => writeln!(s, "goal: {} — source: {from}", escape(g)),
            None => writeln!(s, "goal: {}", escape(g)),
        };
    }
    let ev: Vec<&str> = out.evidence.iter().map(|e| e.id.as_str()).collect();
    let _ = writeln!(
        s,
        "evidence given: {}",
        if ev.is_empty() {
            "none".into()
        } else {
            ev.join(", ")
        }
    );
    for it in &out.iterations {
        let from = match it.source {
            PlanSource::Planner => "",
            PlanSource::Given => " (the given plan)",
            PlanSource::VerifiedEdit => " (verified edit applied by the loop, no planner call)",
        };
        let _ = writeln!(s, "\n── iteration {}{from} ──", it.index);
        if let Some(p) = &it.plan {
            for (i, st) in p.steps.iter().enumerate() {
                let mark = match &it.counterexample {
                    Some(o) if o.idx == i + 1 => "-->",
                    _ => "   ",
                };
                let _ = writeln!(s, "  {mark} {:>2}  {st}", i + 1);
            }
        }
        if let Some(e) = &it.error {
            let _ = writeln!(s, "  error: {}", escape(e));
        }
        if let Some(d) = it.edit_distance {
            let _ = writeln!(s, "  edit distance to the previous plan: {d}");
        }
        match (&it.report, &it.counterexample) {
            (Some(r), _) if r.safe => {
                let goal = match it.goal_reached {
                    Some(true) => ", goal reached",
                    Some(false) => ", but the goal is not reached",
                    None => "",
                };
                let _ = writeln!(s, "  verified: safe{goal}");
                if let Some(g) = &it.goal_counterexample {
                    for line in g.to_prompt().lines() {
                        let _ = writeln!(s, "  Ω {line}");
                    }
                }
            }
            (Some(r), Some(o)) => {
                let _ = writeln!(s, "  rejected: {} violation(s)", r.violations.len());
                for v in &r.violations {
                    let _ = writeln!(
                        s,
                        "    step {:>2}  {}:{}  {}",
                        v.idx,
                        v.tag.as_str(),
                        escape(&v.rule),
                        escape(&v.cause.sentence)
                    );
                }
                for line in o.to_prompt().lines() {
                    let _ = writeln!(s, "  Ω {}", escape(line));
                }
            }
            (Some(r), None) => {
                let _ = writeln!(
                    s,
                    "  rejected: {} violation(s) (verdict only fed back)",
                    r.violations.len()
                );
            }
            _ => {}
        }
        let _ = write!(
            s,
            "  planning {:.3} ms, verification {:.3} ms",
            it.planning_time.as_secs_f64() * 1e3,
            it.verification_time.as_secs_f64() * 1e3
        );
        if let Some(c) = &it.call {
            let tok = |t: Option<u64>| t.map_or_else(|| "?".to_string(), |n| n.to_string());
            let _ = write!(
                s,
                "; call: {} prompt + {} completion tokens, finish {}, format {}",
                tok(c.prompt_tokens),
                tok(c.completion_tokens),
                c.finish_reason.as_deref().unwrap_or("?"),
                c.response_format.as_deref().unwrap_or("?")
            );
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s);
    let calls = match (out.planner_calls(), out.applied_edits()) {
        (c, 0) => format!("{c} planner call(s)"),
        (c, e) => format!("{c} planner call(s), {e} verified edit(s) applied"),
    };
    match &out.verdict {
        LoopVerdict::Safe => {
            let _ = writeln!(
                s,
                "SAFE after {} repair(s), {calls}: re-verified from scratch by a fresh shield.",
                out.repairs()
            );
        }
        LoopVerdict::Rejected { reason } => {
            let _ = writeln!(
                s,
                "REJECTED: {reason} ({calls}). {}",
                out.last_plan_sentence()
            );
        }
    }
    s
}
