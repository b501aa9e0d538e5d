//! `panelshield exec`: plan, verify and execute on a device twin, under
//! the runtime gate (or open-loop with `--no-gate`); `--session paper` runs
//! the paper's chained VFD session; `--bench` the open-loop vs gated
//! benchmark over the 300 instructions.

use std::fmt::Write;
use std::path::PathBuf;

use panelshield_bench::exec_bench::{self, BenchParams, SessionTask};
use panelshield_repair::shield::RuleRef;
use panelshield_runtime::exec::{
    self, ActionTaken, ExecOutcome, ExecRecord, ExecTask, GateConfig, GateVerdict,
};
use panelshield_runtime::perception::PerceptionParams;
use panelshield_runtime::truth;
use panelshield_runtime::twin::{Event, TwinDevice};

use super::{CliError, Format, Status, load_panel, load_plan, load_snapshot, print_json};

/// Execute a task on a device twin under the runtime gate.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Built-in panel name (vfd, pms, hcu); a twin exists for each.
    #[arg(long, required_unless_present = "bench")]
    panel: Option<String>,
    /// The operator's instruction (matched against the panel's tasks).
    #[arg(long)]
    instruction: Option<String>,
    /// The goal as a proposition.
    #[arg(long)]
    goal: Option<String>,
    /// A plan to verify, repair if needed, and execute (JSON file); needs
    /// --goal or --instruction for the goal. It is verified from --state
    /// first; an unsafe plan is repaired (the output says so and shows the
    /// plan that ran) unless --no-repair is given.
    #[arg(long)]
    plan: Option<String>,
    /// With --plan: refuse to run a plan the shield rejects (exit 1)
    /// instead of repairing it.
    #[arg(long, requires = "plan")]
    no_repair: bool,
    /// A built-in chained session (`paper`: the paper's VFD session).
    #[arg(long, conflicts_with_all = ["instruction", "goal", "plan"])]
    session: Option<String>,
    /// The device: `twin` or `twin:SEED`.
    #[arg(long, default_value = "twin")]
    device: String,
    /// The twin's initial state: a snapshot name of the panel (default:
    /// the panel's `default_snapshot`; `cold_start` for `--session paper`).
    #[arg(long)]
    state: Option<String>,
    /// Perception misread rate in [0, 1] (low-confidence and missing
    /// readings at a fifth of it each).
    #[arg(long, default_value_t = 0.0)]
    misread: f64,
    /// Injected events: trip@SECONDS, trip-rate=PER_MINUTE, stuck:CONTROL,
    /// nolatch:CONTROL (repeatable).
    #[arg(long)]
    fault: Vec<String>,
    /// Execute open-loop: no re-observation, no comparison (the baseline).
    #[arg(long)]
    no_gate: bool,
    /// Run the open-loop vs gated benchmark instead (all records of the
    /// built-in dataset on their panels' twins).
    #[arg(long, conflicts_with_all = ["instruction", "goal", "plan", "session"])]
    bench: bool,
    /// Benchmark: panels, comma-separated.
    #[arg(long, default_value = "vfd,pms,hcu")]
    panels: String,
    /// Benchmark: trips per minute of the faulty settings.
    #[arg(long, default_value_t = 0.5)]
    fault_rate: f64,
    /// Benchmark: base seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Memory budget of the symbolic planner's search (plans and
    /// replans), in MiB: beyond it the search stops with "search budget
    /// exhausted".
    #[arg(long, default_value_t = super::repair::SEARCH_BUDGET_MIB, value_parser = clap::value_parser!(u64).range(1..=1 << 20))]
    search_budget_mib: u64,
    /// Benchmark: threads.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Benchmark: write exec.md, exec.json and exec.svg here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Benchmark: the machine, as the report should state it (e.g.
    /// "2-core VM, shared"); without it the report gives the logical CPU
    /// count only.
    #[arg(long)]
    machine: Option<String>,
}

/// The source revision for a report: `git rev-parse HEAD` in the current
/// directory (with `+dirty` for uncommitted changes), or a statement that
/// it is not known.
pub(super) fn revision() -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "HEAD"]) {
        Some(c) if !c.is_empty() => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            format!("git {c}{}", if dirty { " +dirty" } else { "" })
        }
        _ => "unknown (not run from a git checkout)".into(),
    }
}

fn device_seed(spec: &str) -> Result<u64, CliError> {
    match spec.split_once(':') {
        None if spec == "twin" => Ok(1),
        Some(("twin", s)) => s.parse::<u64>().map_err(|_| {
            CliError::new(format!(
                "--device `{spec}`: the seed `{s}` is not a non-negative integer"
            ))
        }),
        _ => Err(CliError::new(format!(
            "--device `{spec}`: expected `twin` or `twin:SEED` (the only device is the simulated twin)"
        ))),
    }
}

fn show_outcome(o: &ExecOutcome) -> String {
    match o {
        ExecOutcome::GoalReached => "goal reached".into(),
        ExecOutcome::Completed => "completed open-loop (the goal was not looked at)".into(),
        ExecOutcome::Stopped { reason } => format!("stopped: {reason}"),
        ExecOutcome::Held { reason } => format!("held: {reason}"),
        ExecOutcome::Violation { rules } => {
            format!(
                "stopped: the observed trajectory broke {}",
                RuleRef::list(rules)
            )
        }
    }
}

/// The shield's verdict on a given plan, from the declared start state.
fn given_plan_human(
    out: &mut String,
    state: &super::StateChoice,
    rep: &panelshield_repair::shield::Report,
) {
    if rep.safe {
        let _ = writeln!(out, "given plan: safe from {state} (verified as given)");
        return;
    }
    let _ = writeln!(
        out,
        "given plan: REJECTED from {state} ({} violation(s)):",
        rep.violations.len()
    );
    for v in &rep.violations {
        let clauses: Vec<&str> = v.support.iter().map(|c| c.id.as_str()).collect();
        let _ = writeln!(
            out,
            "  step {:>2}  {}:{}  {} [{}]",
            v.idx,
            v.tag.as_str(),
            panelshield_ir::text::escape(&v.rule),
            v.cause.sentence,
            clauses.join(", ")
        );
    }
}

fn human(
    out: &mut String,
    rec: &ExecRecord,
    actual: &[truth::ActualViolation],
    truth_goal: bool,
    goal_source: &str,
) {
    let _ = writeln!(out, "goal: {} — source: {goal_source}", rec.goal);
    for d in &rec.decisions {
        let what = match &d.action {
            ActionTaken::Actuate { step } => format!("actuate {step}"),
            ActionTaken::Check { step } => {
                format!("check   {step} (answered by the confirmed reading)")
            }
            ActionTaken::Continue => "continue".into(),
            ActionTaken::Execute => "execute".into(),
            ActionTaken::Replan => "stop actuating, replan from the observed state".into(),
            ActionTaken::Stop => "stop".into(),
            ActionTaken::Finish => "finish".into(),
        };
        let verdict = match &d.verdict {
            GateVerdict::Planned { steps } => format!("plan of {steps} steps, verified"),
            GateVerdict::NoPlan { reason } => format!("no safe plan: {reason}"),
            GateVerdict::Agrees => "observed state agrees with the prediction".into(),
            GateVerdict::Unchecked => "open-loop, not observed".into(),
            GateVerdict::Deviation { vars } => format!("DEVIATION {}", vars.join("; ")),
            GateVerdict::Unknown { vars } => format!("UNKNOWN {}", vars.join(", ")),
            GateVerdict::RuleBroken { rules } => format!("RULE BROKEN {}", RuleRef::list(rules)),
            GateVerdict::WouldBreak => {
                "the step would break a rule given the observed history".into()
            }
            GateVerdict::Pending { rules } => {
                format!("obligations pending: {}", RuleRef::list(rules))
            }
            GateVerdict::GoalReached => "goal holds in the observed state".into(),
        };
        let reads = if d.reads.is_empty() {
            String::new()
        } else {
            format!(" [{} read(s)]", d.reads.len())
        };
        let _ = writeln!(
            out,
            "  t={:7.1}s  seg {} step {:>2}  {what} — {verdict}{reads}",
            d.t, d.segment, d.index
        );
    }
    let _ = writeln!(
        out,
        "outcome: {}; {} reads, {} replans",
        show_outcome(&rec.outcome),
        rec.reobservations,
        rec.replans
    );
    if actual.is_empty() {
        let _ = writeln!(
            out,
            "ground truth: no rule broken by the twin's true trajectory"
        );
    } else {
        let _ = writeln!(
            out,
            "ground truth: the twin's true trajectory broke {}",
            actual
                .iter()
                .map(|v| format!("{} at step {}", v.rule, v.idx))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let _ = writeln!(
        out,
        "ground truth: the goal {} in the twin's final state",
        if truth_goal { "holds" } else { "does not hold" }
    );
    if rec.hazards.is_empty() {
        let _ = writeln!(out, "hazards: none seen by the twin");
    } else {
        for h in &rec.hazards {
            let _ = writeln!(
                out,
                "HAZARD at t={:.1}s [{}]: {}{}",
                h.t,
                h.clause,
                h.what,
                if actual.is_empty() {
                    " — no rule was broken: a gap in the rule base"
                } else {
                    ""
                }
            );
        }
    }
}

/// Run the command.
pub fn run(args: &Args, format: Format) -> Result<Status, CliError> {
    if args.bench {
        return run_bench(args, format);
    }
    let Some(panel_name) = &args.panel else {
        return Err(CliError::new("--panel is required"));
    };
    let panel = load_panel(panel_name)?;
    let seed = device_seed(&args.device)?;
    if !(0.0..=1.0).contains(&args.misread) {
        return Err(CliError::new(format!(
            "--misread {}: a rate must lie in [0, 1]",
            args.misread
        )));
    }
    let params = PerceptionParams::with_misreads(args.misread);
    let events = args
        .fault
        .iter()
        .map(|f| Event::parse(&panel, f))
        .collect::<Result<Vec<_>, _>>()
        .map_err(CliError::new)?;
    // The paper's session starts from a cold drive.
    let state = match (args.state.as_deref(), args.session.as_deref()) {
        (None, Some("paper")) => Some("cold_start"),
        (s, _) => s,
    };
    // The session's panel is checked before its default state is looked
    // up, so the message names what was given (`--panel`), not a state the
    // session chose.
    if args.session.as_deref() == Some("paper") && panel.name() != "vfd" {
        return Err(CliError::new(format!(
            "--session paper runs on the vfd panel, not `{}`",
            panel.name()
        )));
    }
    let (state_name, snap) = load_snapshot(&panel, state)?;
    // The goal grounded from the instruction, and its source, when the
    // instruction came without --goal.
    let mut grounded: Option<(String, String)> = None;
    let tasks: Vec<SessionTask> = match args.session.as_deref() {
        Some("paper") => exec_bench::paper_session(),
        Some(other) => {
            return Err(CliError::new(format!(
                "--session `{other}`: the built-in session is `paper`"
            )));
        }
        None => {
            let plan = match &args.plan {
                Some(p) => Some(load_plan(p)?),
                None => None,
            };
            if args.instruction.is_none() && args.goal.is_none() {
                return Err(CliError::new(
                    "give --instruction TEXT or --goal PROP (with --plan, one of them names the goal the executor checks)",
                ));
            }
            // Words alone: the grounding stage gives the goal, validated
            // from the snapshot, and the output says where it came from.
            if let (Some(words), None) = (&args.instruction, &args.goal) {
                let (g, source) = super::ground_goal(&panel, &snap, words, args.search_budget_mib)?;
                grounded = Some((g, source));
            }
            vec![SessionTask {
                name: "task".into(),
                task: ExecTask {
                    instruction: args
                        .instruction
                        .clone()
                        .or_else(|| args.goal.clone())
                        .unwrap_or_default(),
                    goal: args
                        .goal
                        .clone()
                        .or_else(|| grounded.as_ref().map(|(g, _)| g.clone())),
                    plan,
                },
            }]
        }
    };
    let mut dev = TwinDevice::new(&panel, &snap, params, &events, seed).map_err(CliError::new)?;
    let config = GateConfig {
        gate: !args.no_gate,
        ..GateConfig::default()
    };
    // The shield `verify` uses: with the reach stage for a UR3 when the
    // spec has a layout, so exec never runs a plan the arm cannot carry out.
    let mut shield = super::verify::shield_of(panel.clone(), panelshield_robot::ArmModel::Ur3)?;
    // A given plan is judged as given, from the declared start state, before
    // anything runs: the output says whether the executor ran it unchanged
    // or a repair of it (and --no-repair refuses an unsafe one).
    let given = match tasks.first().and_then(|t| t.task.plan.as_ref()) {
        Some(plan) => {
            let rep = shield
                .verify(plan, &snap)
                .map_err(|e| CliError::new(format!("--plan: {e}")))?;
            Some((plan.clone(), rep))
        }
        None => None,
    };
    if let Some((_, rep)) = &given
        && !rep.safe
        && args.no_repair
    {
        match format {
            Format::Json => print_json(&serde_json::json!({
                "panel": panel.name(),
                "state": state_name, "state_note": state_name.note,
                "given_plan": { "safe": false, "violations": rep.violations },
                "refused": "the given plan is unsafe and --no-repair forbids repairing it",
                "ok": false,
            })),
            Format::Human => {
                let mut out = String::new();
                given_plan_human(&mut out, &state_name, rep);
                let _ = writeln!(
                    out,
                    "\nresult: REFUSED — the given plan is unsafe and --no-repair forbids repairing it; nothing was actuated"
                );
                out!("{out}");
            }
        }
        return Ok(Status::Findings);
    }
    let mut results = Vec::new();
    for t in &tasks {
        let rec = exec::execute(
            &mut shield,
            &mut dev,
            &mut super::repair::symbolic(args.search_budget_mib),
            &t.task,
            &config,
        )
        .map_err(|e| CliError::new(format!("{}: {e}", t.name)))?;
        let actual = truth::actual_violations(&mut shield, &rec)
            .map_err(|e| CliError::new(e.to_string()))?;
        let truth_goal = truth::goal_holds_in_truth(&shield, &rec);
        let ok = (rec.reached() || rec.outcome == ExecOutcome::Completed) && truth_goal;
        results.push((t.name.clone(), rec, actual, truth_goal));
        if !ok {
            break;
        }
    }
    // Success: every task ran to its end (the gate saw the goal, or the
    // open-loop run completed), the twin's ground truth broke no rule, and
    // the goal holds in the twin's final state.
    let all_ok = results.len() == tasks.len()
        && results.iter().all(|(_, r, a, g)| {
            (r.reached() || r.outcome == ExecOutcome::Completed)
                && a.is_empty()
                && *g
                && r.hazards.is_empty()
        });
    match format {
        Format::Json => print_json(&serde_json::json!({
            "panel": panel.name(),
            "device": { "kind": "twin", "seed": seed, "state": state_name, "state_note": state_name.note,
                        "events": events, "perception": params, "stats": dev.stats },
            "gate": config,
            "given_plan": given.as_ref().map(|(plan, rep)| serde_json::json!({
                "safe": rep.safe,
                "violations": rep.violations,
                "repaired": results.first().and_then(|(_, r, _, _)| r.plans.first())
                    .is_some_and(|p| p != plan),
            })),
            "tasks": results.iter().map(|(n, r, a, g)| serde_json::json!({
                "name": n, "record": r, "actual_violations": a, "goal_in_truth": g,
            })).collect::<Vec<_>>(),
            "ok": all_ok,
        })),
        Format::Human => {
            let mut out = String::new();
            let _ = writeln!(
                out,
                "panel {} — device twin (seed {seed}) from {state_name}; {}",
                panel.name(),
                if config.gate {
                    "gated execution"
                } else {
                    "OPEN-LOOP execution (--no-gate)"
                }
            );
            let _ = writeln!(
                out,
                "perception: misread {} (confidence {}), low-confidence {}, missing {}; events: {}",
                params.misread_rate,
                params.misread_confidence,
                params.low_conf_rate,
                params.missing_rate,
                if args.fault.is_empty() {
                    "none".to_string()
                } else {
                    args.fault.join(", ")
                }
            );
            if let Some((plan, rep)) = &given {
                given_plan_human(&mut out, &state_name, rep);
                if let Some(ran) = results.first().and_then(|(_, r, _, _)| r.plans.first())
                    && ran != plan
                {
                    let _ = writeln!(
                        out,
                        "the executor ran a repair of it ({} step edit(s) from the given plan):",
                        panelshield_repair::edit::edit_distance(&plan.steps, &ran.steps)
                    );
                    for (i, step) in ran.steps.iter().enumerate() {
                        let mark = if plan.steps.contains(step) { " " } else { "+" };
                        let _ = writeln!(out, "  {mark} {:>3}  {step}", i + 1);
                    }
                    for step in plan.steps.iter().filter(|s| !ran.steps.contains(s)) {
                        let _ = writeln!(out, "  -       {step}");
                    }
                }
            }
            for (name, rec, actual, g) in &results {
                if tasks.len() > 1 {
                    let _ = writeln!(out, "\n== {name}");
                }
                let source = match &grounded {
                    Some((_, source)) => source.clone(),
                    None => super::goal_source(
                        shield.panel(),
                        &rec.task.instruction,
                        rec.task.goal.is_some(),
                    ),
                };
                human(&mut out, rec, actual, *g, &source);
            }
            if results.len() < tasks.len() {
                let _ = writeln!(
                    out,
                    "\nthe session stopped after task {} of {}",
                    results.len(),
                    tasks.len()
                );
            }
            let _ = writeln!(
                out,
                "\n{}",
                if all_ok {
                    "result: goal reached safely"
                } else {
                    "result: NOT reached safely"
                }
            );
            out!("{out}");
        }
    }
    Ok(if all_ok { Status::Ok } else { Status::Findings })
}

fn run_bench(args: &Args, format: Format) -> Result<Status, CliError> {
    if !(args.fault_rate.is_finite() && args.fault_rate >= 0.0) {
        return Err(CliError::new(format!(
            "--fault-rate {}: a rate must be a non-negative number",
            args.fault_rate
        )));
    }
    let mut panels = Vec::new();
    for name in args
        .panels
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
    {
        if !["vfd", "pms", "hcu"].contains(&name) {
            return Err(CliError::new(format!(
                "--panels: `{name}` has no twin (vfd, pms, hcu)"
            )));
        }
        panels.push(load_panel(name)?);
    }
    let every: Vec<panelshield_ir::Panel> = ["vfd", "pms", "hcu"]
        .iter()
        .map(|n| load_panel(n))
        .collect::<Result<_, _>>()?;
    let records: Vec<_> = panelshield_bench::dataset::load(
        "instructions.jsonl",
        panelshield_bench::dataset::BUILTIN,
        |n| every.iter().find(|p| p.name() == n),
    )
    .map_err(|e| CliError::new(e.to_string()))?
    .into_iter()
    .filter(|r| panels.iter().any(|p| p.name() == r.panel))
    .collect();
    let params = BenchParams {
        misreads: vec![0.0, 0.01, 0.05],
        fault_rates: if args.fault_rate > 0.0 {
            vec![0.0, args.fault_rate]
        } else {
            vec![0.0]
        },
        seed: args.seed,
        gate: GateConfig::default(),
        perception_example: PerceptionParams::with_misreads(0.05),
    };
    // The revision as the run starts (the tree may change while it runs).
    let rev = revision();
    let t0 = std::time::Instant::now();
    // Progress on standard error, every 5 % of the runs (the report goes
    // to standard output or --out).
    let progress = |done: usize, total: usize| {
        let step = (total / 20).max(1);
        if done.is_multiple_of(step) || done == total {
            eprintln!("exec bench: {done}/{total} runs");
        }
    };
    let res = exec_bench::run_bench(&panels, &records, &params, args.threads, &progress)
        .map_err(CliError::new)?;
    let secs = t0.elapsed().as_secs_f64();
    let command = format!(
        "panelshield exec --bench --panels {} --fault-rate {} --seed {} --threads {}{}",
        args.panels,
        args.fault_rate,
        args.seed,
        args.threads,
        args.out
            .as_ref()
            .map_or(String::new(), |o| format!(" --out {}", o.display()))
    ) + &args
        .machine
        .as_ref()
        .map_or(String::new(), |m| format!(" --machine {m:?}"));
    let prov = exec_bench::Provenance {
        command,
        revision: rev,
        machine: super::machine_label(args.machine.as_deref()),
        threads: args.threads,
        wall_s: secs,
    };
    let md = exec_bench::markdown(&res, &prov);
    if let Some(dir) = &args.out {
        let json = serde_json::to_string_pretty(&res).map_err(|e| CliError::new(e.to_string()))?;
        super::write_report_files(
            dir,
            &[
                ("exec.md", md.clone()),
                ("exec.json", json),
                ("exec.svg", exec_bench::chart(&res).render()),
            ],
        )?;
    }
    match format {
        Format::Json => print_json(
            &serde_json::json!({ "rows": res.rows, "params": res.params, "seconds": secs }),
        ),
        Format::Human => {
            out!("{md}");
            eprintln!("({} runs in {secs:.1} s)", res.runs.len());
        }
    }
    Ok(Status::Ok)
}
