//! `panelshield bench`: the paper's evaluation over the benchmark records.

use std::io::Write as _;
use std::path::PathBuf;

use panelshield_bench::harness::methods::parse_methods;
use panelshield_bench::harness::methods::{Method, RunRecord};
use panelshield_bench::harness::simulated::ErrorModel;
use panelshield_bench::harness::{
    self, BenchConfig, PlannerChoice, Progress, RunOptions, quality, report,
};
use panelshield_bench::{dataset, mutation};
use panelshield_planner::SymbolicPlanner;
use panelshield_planner::openai::OpenAiPlanner;
use panelshield_repair::planner::Planner as _;

use super::{CliError, Format, Status, load_panel, print_json, read_input};

/// Run the methods and ablations over the benchmark and report.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Panels, comma-separated (built-in names or spec paths).
    #[arg(long, default_value = "vfd,pms,hcu")]
    panels: String,
    /// Levels, comma-separated (1, 2, 3).
    #[arg(long, default_value = "1,2,3")]
    levels: String,
    /// The planner: simulated (seeded error model; numbers are labelled
    /// simulated), symbolic (search; safe by construction), openai (the
    /// OpenAI-compatible endpoint configured in the environment) or random
    /// (with --decode stepwise: a seeded uniform pick among the steps the
    /// shield offers, no model; the seed is --seed).
    #[arg(long, default_value = "simulated")]
    planner: String,
    /// How the openai planner writes a plan: whole (one reply per plan)
    /// or stepwise (the model picks each step by number among the steps
    /// the shield offers next, until done; the methods then verify,
    /// judge or execute the plan as any other). The planner's name in
    /// every table says which.
    #[arg(long, default_value = "whole", value_parser = ["whole", "stepwise"])]
    decode: String,
    /// Seed of the simulated planner.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Methods, comma-separated: llm-only, prompt-safety, posthoc-judge,
    /// panelshield, wo-ltl, wo-fsm, wo-repair, or all, baselines, ablations.
    #[arg(long, default_value = "all")]
    methods: String,
    /// Most planner calls per run.
    #[arg(long, default_value_t = 8)]
    max_iters: usize,
    /// Where each run's goal comes from: `grounded` (the grounding stage,
    /// from the instruction's words and the snapshot alone; no method sees
    /// the record's goal) or `oracle` (the record's goal, given to every
    /// method; labelled so in the report). Success is judged on the
    /// record's goal either way.
    #[arg(long, default_value = "grounded", value_parser = ["grounded", "oracle"])]
    goal_source: String,
    /// Run a seeded sample of N records, stratified by panel × level
    /// (equal shares; the seed is --seed).
    #[arg(long)]
    sample: Option<usize>,
    /// Runs in parallel: worker threads for the symbolic and simulated
    /// planners (default: one per core), concurrent requests for openai
    /// (default 1; the server may queue them).
    #[arg(long)]
    jobs: Option<usize>,
    /// Resumable run: append one JSON record per finished run to
    /// DIR/runs.jsonl and skip the runs already there; the report is
    /// written to DIR unless --out says otherwise.
    #[arg(long, value_name = "DIR")]
    resume: Option<PathBuf>,
    /// A JSON object of strings describing the setup (model file,
    /// quantization, server and version), quoted in the report.
    #[arg(long, value_name = "FILE")]
    about: Option<String>,
    /// With --resume: run nothing, write the report of the runs finished so
    /// far (safe while another process is still running the benchmark).
    #[arg(long, requires = "resume")]
    report_only: bool,
    /// Write report.md, records.json, summary.json and the SVG charts here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// The instruction dataset (JSONL); default: the built-in benchmark.
    #[arg(long)]
    data: Option<String>,
    /// The mutation suite (JSONL); default: derived from the records.
    #[arg(long)]
    mutants: Option<String>,
    /// Skip the verifier-quality evaluation on the mutation suite.
    #[arg(long)]
    no_mutants: bool,
    /// No progress indicator on stderr.
    #[arg(long)]
    quiet: bool,
    /// Search for gaps in the rule base instead of running the methods:
    /// verified plans (random walks over the shield's safe next steps from
    /// every declared snapshot, and the symbolic plan of every task) run on
    /// the device twins open-loop and gated, and every plan during which a
    /// twin reports a hazard is listed, minimised. Exit 1 when there is one.
    /// Uses --panels (vfd, pms, hcu: the panels with twins), --plans,
    /// --seed, --jobs (worker threads), --out, --machine, --quiet.
    #[arg(long, conflicts_with_all = [
        "levels", "planner", "methods", "max_iters", "sample", "resume", "about",
        "report_only", "data", "mutants", "no_mutants", "goal_source", "decode",
    ])]
    hazard_search: bool,
    /// With --hazard-search: random-walk plans per panel, besides the task
    /// plans [default: 10000].
    #[arg(long, requires = "hazard_search", value_name = "N")]
    plans: Option<usize>,
    /// With --hazard-search: prefixes the symbolic search for one task plan
    /// may expand (a snapshot × task with no safe plan costs all of them)
    /// [default: 20000].
    #[arg(long, requires = "hazard_search", value_name = "N")]
    task_nodes: Option<usize>,
    /// With --hazard-search: the machine, as the report should name it.
    #[arg(long, requires = "hazard_search")]
    machine: Option<String>,
}

fn list(s: &str) -> Vec<String> {
    s.split(',')
        .map(|p| p.trim().to_string())
        .filter(|p| !p.is_empty())
        .collect()
}

/// Parse `--levels`.
pub fn parse_levels(s: &str) -> Result<Vec<u8>, CliError> {
    let mut out = Vec::new();
    for p in list(s) {
        let l: u8 = p
            .trim_start_matches(['L', 'l'])
            .parse()
            .ok()
            .filter(|l| (1..=3).contains(l))
            .ok_or_else(|| CliError::new(format!("--levels: `{p}` is not 1, 2 or 3")))?;
        if !out.contains(&l) {
            out.push(l);
        }
    }
    if out.is_empty() {
        return Err(CliError::new("--levels: no level given"));
    }
    out.sort_unstable();
    Ok(out)
}

/// Run `bench`.
pub fn run(args: &Args, format: Format) -> Result<Status, CliError> {
    if args.hazard_search {
        return hazard_search(args, format);
    }
    if args.max_iters == 0 {
        return Err(CliError::new("--max-iters must be at least 1"));
    }
    let levels = parse_levels(&args.levels)?;
    let methods =
        parse_methods(&args.methods).map_err(|e| CliError::new(format!("--methods: {e}")))?;
    let names = list(&args.panels);
    if names.is_empty() {
        return Err(CliError::new("--panels: no panel given"));
    }
    let mut panels = Vec::new();
    for n in &names {
        let p = load_panel(n)?;
        if panels
            .iter()
            .any(|q: &panelshield_ir::Panel| q.name() == p.name())
        {
            continue;
        }
        panels.push(p);
    }
    if args.sample == Some(0) {
        return Err(CliError::new("--sample must be at least 1"));
    }
    if args.jobs == Some(0) {
        return Err(CliError::new("--jobs must be at least 1"));
    }
    let mut about: std::collections::BTreeMap<String, String> = Default::default();
    if let Some(path) = &args.about {
        let text = read_input(path)?;
        let v: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| CliError::new(format!("--about {path}: not JSON: {e}")))?;
        let obj = v
            .as_object()
            .ok_or_else(|| CliError::new(format!("--about {path}: expected a JSON object")))?;
        for (k, v) in obj {
            let v = match v {
                serde_json::Value::String(s) => s.clone(),
                other => other.to_string(),
            };
            about.insert(k.clone(), v);
        }
    }
    let mut openai: Option<OpenAiPlanner> = None;
    if args.decode == "stepwise" && !matches!(args.planner.as_str(), "openai" | "random") {
        return Err(CliError::new(format!(
            "--decode stepwise needs --planner openai (a model that picks among the offered steps) or random (a seeded uniform pick, no model), not `{}`",
            args.planner
        )));
    }
    if args.planner == "random" && args.decode != "stepwise" {
        return Err(CliError::new(
            "--planner random picks among the steps the shield offers: it needs --decode stepwise",
        ));
    }
    let mut planner = match args.planner.as_str() {
        "simulated" => PlannerChoice::Simulated(ErrorModel::default()),
        "symbolic" => PlannerChoice::Symbolic(Box::new(SymbolicPlanner::new())),
        "openai" => {
            let p = OpenAiPlanner::from_env()
                .map_err(|e| CliError::new(format!("--planner openai: {e}")))?;
            let c = p.config();
            about.insert("endpoint".into(), p.endpoint().to_string());
            about.insert("model (as served)".into(), c.model.clone());
            about.insert(
                "max_tokens".into(),
                c.max_tokens
                    .map_or("server default".into(), |n| n.to_string()),
            );
            about.insert(
                "temperature".into(),
                c.temperature
                    .map_or("server default".into(), |t| t.to_string()),
            );
            about.insert(
                "request timeout (s)".into(),
                c.timeout.as_secs_f64().to_string(),
            );
            about.insert(
                "response format requested".into(),
                c.response_format.name().to_string(),
            );
            let proto = p.clone();
            openai = Some(p);
            if args.decode == "stepwise" {
                use panelshield_planner::stepwise::{OpenAiChooser, StepwisePlanner};
                about.insert(
                    "decoding".into(),
                    format!(
                        "stepwise: one call per step, the model picks a number among the shield's next steps (at most {} steps)",
                        super::repair::STEPWISE_MAX_STEPS
                    ),
                );
                let name = format!("stepwise:{}", proto.name());
                PlannerChoice::Factory {
                    name,
                    make: Box::new(move || {
                        Box::new(StepwisePlanner::new(
                            OpenAiChooser::new(proto.clone()),
                            super::repair::STEPWISE_MAX_STEPS,
                        ))
                    }),
                }
            } else {
                PlannerChoice::Factory {
                    name: proto.name(),
                    make: Box::new(move || Box::new(proto.clone())),
                }
            }
        }
        "random" => {
            use panelshield_planner::stepwise::{RandomChooser, StepwisePlanner};
            let seed = args.seed;
            about.insert(
                "decoding".into(),
                format!(
                    "stepwise, no model: a seeded uniform pick among the shield's next steps (at most {} steps)",
                    super::repair::STEPWISE_MAX_STEPS
                ),
            );
            PlannerChoice::Factory {
                name: format!("stepwise:random(seed {seed})"),
                make: Box::new(move || {
                    Box::new(StepwisePlanner::new(
                        RandomChooser::new(seed),
                        super::repair::STEPWISE_MAX_STEPS,
                    ))
                }),
            }
        }
        other => {
            return Err(CliError::new(format!(
                "--planner: unknown planner `{other}`; expected simulated, symbolic, openai or random"
            )));
        }
    };
    let (file, text) = match &args.data {
        Some(path) => (path.clone(), read_input(path)?),
        None => (
            "<builtin:instructions.jsonl>".to_string(),
            dataset::BUILTIN.to_string(),
        ),
    };
    // Records of other panels are validated against the built-in panels
    // and then left out by the panel filter.
    let others: Vec<panelshield_ir::Panel> = panelshield_ir::builtin::NAMES
        .into_iter()
        .filter(|n| !panels.iter().any(|p| p.name() == *n))
        .filter_map(|n| panelshield_ir::Panel::load(n).ok())
        .collect();
    let records = dataset::load(&file, &text, |n| {
        panels.iter().chain(&others).find(|p| p.name() == n)
    })
    .map_err(|e| CliError::new(format!("dataset:\n{e}")))?;
    let config = BenchConfig {
        panels: panels.iter().map(|p| p.name().to_string()).collect(),
        levels,
        methods,
        max_iters: args.max_iters,
        seed: args.seed,
        sample: args.sample,
        goal_source: panelshield_bench::harness::GoalSource::from_name(&args.goal_source)
            .ok_or_else(|| {
                CliError::new(format!(
                    "--goal-source: `{}`; expected grounded or oracle",
                    args.goal_source
                ))
            })?,
        ..BenchConfig::default()
    };
    let jobs = args.jobs.unwrap_or(match planner {
        PlannerChoice::Factory { .. } | PlannerChoice::Custom(_) => 1,
        _ => 0,
    });
    about.insert(
        "jobs".into(),
        if jobs == 0 {
            "one per core".into()
        } else {
            jobs.to_string()
        },
    );
    // The resume directory: its config must be this run's.
    let mut done: Vec<RunRecord> = Vec::new();
    let mut journal: Option<std::fs::File> = None;
    let mut prior_wall = 0.0f64;
    if let Some(dir) = &args.resume {
        let (d, j, w) = open_resume(dir, &planner.name(config.seed), &config, args.report_only)?;
        done = d;
        journal = j;
        prior_wall = w;
    }
    let show = !args.quiet;
    let mut stderr = std::io::stderr();
    let started = std::time::Instant::now();
    let mut last = std::time::Instant::now();
    let mut progress = |p: Progress<'_>| {
        // At most five updates a second, plus the first and the last.
        if show && (p.done == 1 || p.done == p.total || last.elapsed().as_millis() >= 200) {
            last = std::time::Instant::now();
            let _ = write!(stderr, "\r{}", progress_line(&p, started.elapsed()));
            if p.done == p.total {
                let _ = writeln!(stderr);
            }
            let _ = stderr.flush();
        }
    };
    let mut journal_error: Option<String> = None;
    let mut finished = |r: &RunRecord| {
        if let Some(f) = journal.as_mut()
            && journal_error.is_none()
        {
            let line = serde_json::to_string(r).unwrap_or_default();
            if let Err(e) = writeln!(f, "{line}").and_then(|()| f.flush()) {
                journal_error = Some(e.to_string());
            }
        }
    };
    // A given suite is read and checked before the (possibly long) run.
    let given_mutants = match (&args.mutants, args.no_mutants) {
        (Some(path), false) => Some(
            mutation::load(path, &read_input(path)?)
                .map_err(|e| CliError::new(format!("mutants:\n{e}")))?,
        ),
        _ => None,
    };
    let expected = harness::select(&config, &records).len() * config.methods.len();
    // Resumed runs that count towards this benchmark (a journal may hold
    // more lines than there are runs only if it is another run's).
    let resumed = done.len().min(expected);
    if show && args.resume.is_some() && (args.report_only || resumed == expected) {
        eprintln!(
            "[{resumed:>5}/{expected}] ({resumed} resumed) {}",
            if resumed == expected {
                "every run is finished; nothing left to run"
            } else {
                "--report-only: reporting the finished runs"
            }
        );
    }
    let opts = RunOptions {
        jobs,
        done,
        report_only: args.report_only,
    };
    let mut result = harness::run_with(
        &config,
        &records,
        &panels,
        &mut planner,
        &opts,
        &mut progress,
        &mut finished,
    )
    .map_err(|e| CliError::new(e.to_string()))?;
    if let Some(e) = journal_error {
        return Err(CliError::new(format!(
            "--resume: could not append to runs.jsonl: {e}"
        )));
    }
    let wall = started.elapsed().as_secs_f64();
    about.insert(
        "runs finished".into(),
        format!("{} of {expected}", result.records.len()),
    );
    if let Some(dir) = &args.resume
        && !args.report_only
    {
        let total = prior_wall + wall;
        let line = serde_json::json!({"wall_s": wall, "runs": result.records.len()});
        let _ = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(dir.join("sessions.jsonl"))
            .and_then(|mut f| writeln!(f, "{line}"));
        about.insert(
            "wall time".into(),
            format!("{total:.0} s over all sessions of {}", dir.display()),
        );
    } else if args.report_only {
        let run_s: f64 = result.records.iter().map(|r| r.wall_s).sum();
        about.insert(
            "wall time".into(),
            format!(
                "{prior_wall:.0} s in finished sessions; the finished runs took {run_s:.0} s in all"
            ),
        );
    } else {
        about.insert("wall time".into(), format!("{wall:.1} s"));
    }
    if let Some(p) = &openai {
        let t = p.totals();
        about.insert(
            "response format used".into(),
            p.response_format().name().to_string(),
        );
        about.insert(
            "this session".into(),
            format!(
                "{} calls, {} prompt + {} completion tokens",
                t.calls, t.prompt_tokens, t.completion_tokens
            ),
        );
    }
    result.about = about;
    let quality = if args.no_mutants {
        None
    } else {
        let mutants = match given_mutants {
            Some(m) => m,
            None => mutation::mutants(&records, &panels),
        };
        let chosen: Vec<mutation::Mutant> = {
            let keep: Vec<&str> = harness::select(&config, &records)
                .iter()
                .map(|r| r.id.as_str())
                .collect();
            mutants
                .into_iter()
                .filter(|m| keep.contains(&m.record_id.as_str()))
                .collect()
        };
        let selected: Vec<dataset::Record> = harness::select(&config, &records)
            .into_iter()
            .cloned()
            .collect();
        Some(quality::evaluate_suite(&chosen, &selected, &panels).map_err(CliError::new)?)
    };
    match format {
        Format::Json => print_json(&report::summary_json(&result, quality.as_ref())),
        Format::Human => out!("{}", report::text(&result, quality.as_ref())),
    }
    if let Some(dir) = args.out.as_ref().or(args.resume.as_ref()) {
        let written = report::write_dir(dir, &result, quality.as_ref())
            .map_err(|e| CliError::new(format!("--out {}: {e}", dir.display())))?;
        if format == Format::Human {
            outln!();
            for p in written {
                outln!("wrote {}", p.display());
            }
        }
    }
    // A reference plan the shield rejects is a finding about the rule base
    // or the dataset.
    Ok(if quality.as_ref().is_some_and(|q| q.false_alarms > 0) {
        Status::Findings
    } else {
        Status::Ok
    })
}

/// `[  12/150] 8 %  ETA 41m  calls 19  tokens 41.2k  pms-L2-007 panelshield`.
fn progress_line(p: &Progress<'_>, elapsed: std::time::Duration) -> String {
    let ran = p.done.saturating_sub(p.resumed);
    let left = p.total.saturating_sub(p.done);
    let eta = if ran == 0 {
        "?".to_string()
    } else {
        let secs = elapsed.as_secs_f64() / ran as f64 * left as f64;
        if secs >= 3600.0 {
            format!(
                "{:.0}h{:02.0}m",
                (secs / 3600.0).floor(),
                (secs % 3600.0) / 60.0
            )
        } else if secs >= 60.0 {
            format!("{:.0}m", secs / 60.0)
        } else {
            format!("{secs:.0}s")
        }
    };
    let tokens = if p.tokens >= 10_000 {
        format!("{:.1}k", p.tokens as f64 / 1000.0)
    } else {
        p.tokens.to_string()
    };
    let resumed = if p.resumed > 0 {
        format!(" ({} resumed)", p.resumed)
    } else {
        String::new()
    };
    format!(
        "[{:>5}/{}]{resumed} ETA {eta:<6} calls {} tokens {tokens}  {:<16} {:<16}",
        p.done,
        p.total,
        p.planner_calls,
        p.record,
        p.method.name()
    )
}

/// Open (or create) a resume directory: check that its run is this one,
/// read the finished runs, open the journal for appending. Returns the
/// runs, the journal and the wall time of earlier sessions.
fn open_resume(
    dir: &std::path::Path,
    planner: &str,
    config: &BenchConfig,
    read_only: bool,
) -> Result<(Vec<RunRecord>, Option<std::fs::File>, f64), CliError> {
    let at = |e: std::io::Error| CliError::new(format!("--resume {}: {e}", dir.display()));
    std::fs::create_dir_all(dir).map_err(at)?;
    let identity = serde_json::json!({"planner": planner, "config": config});
    let cfg_path = dir.join("run.json");
    match std::fs::read_to_string(&cfg_path) {
        Ok(text) => {
            let old: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
                CliError::new(format!("--resume: {} is not JSON: {e}", cfg_path.display()))
            })?;
            // A run recorded before `--goal-source` existed gave every
            // method the record's goal: it is an oracle run.
            let mut old = old;
            if let Some(c) = old.get_mut("config").and_then(|c| c.as_object_mut()) {
                c.entry("goal_source").or_insert_with(|| "oracle".into());
            }
            // Settings a later version added are compared only when the
            // directory's record has them.
            let mut now = identity.clone();
            if let (Some(n), Some(o)) = (
                now.get_mut("config").and_then(|c| c.as_object_mut()),
                old.get("config").and_then(|c| c.as_object()),
            ) {
                n.retain(|k, _| o.contains_key(k));
            }
            // Method names as an earlier version wrote them (`panel-shield`)
            // read as the methods they name.
            if let Some(ms) = old
                .get_mut("config")
                .and_then(|c| c.get_mut("methods"))
                .and_then(|m| m.as_array_mut())
            {
                for m in ms.iter_mut() {
                    if let Ok(method) = serde_json::from_value::<Method>(m.clone()) {
                        *m = serde_json::Value::from(method.name());
                    }
                }
            }
            if old != now {
                return Err(CliError::new(format!(
                    "--resume {}: the directory holds another run ({}); use a new directory \
                     or the same planner and options",
                    dir.display(),
                    old
                )));
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound && read_only => {
            return Err(CliError::new(format!(
                "--report-only: {} holds no benchmark run",
                dir.display()
            )));
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let text = serde_json::to_string_pretty(&identity).unwrap_or_default();
            std::fs::write(&cfg_path, text).map_err(at)?;
        }
        Err(e) => return Err(at(e)),
    }
    let runs_path = dir.join("runs.jsonl");
    let mut done = Vec::new();
    match std::fs::read_to_string(&runs_path) {
        Ok(text) => {
            let lines: Vec<&str> = text.lines().collect();
            for (i, line) in lines.iter().enumerate() {
                if line.trim().is_empty() {
                    continue;
                }
                match serde_json::from_str::<RunRecord>(line) {
                    Ok(r) => done.push(r),
                    // A last line cut off by an interrupted run (or being
                    // written by a running one) is run again.
                    Err(_) if i + 1 == lines.len() => {
                        eprintln!(
                            "panelshield: {}:{}: incomplete last record ignored; that run is done again",
                            runs_path.display(),
                            i + 1
                        );
                    }
                    Err(e) => {
                        return Err(CliError::new(format!(
                            "--resume: {}:{}: not a run record: {e}",
                            runs_path.display(),
                            i + 1
                        )));
                    }
                }
            }
            // An incomplete last line must not run into the next record.
            if !read_only && !text.is_empty() && !text.ends_with('\n') {
                let mut f = std::fs::OpenOptions::new()
                    .append(true)
                    .open(&runs_path)
                    .map_err(at)?;
                writeln!(f).map_err(at)?;
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(at(e)),
    }
    let mut wall = 0.0;
    if let Ok(text) = std::fs::read_to_string(dir.join("sessions.jsonl")) {
        for line in text.lines() {
            if let Ok(v) = serde_json::from_str::<serde_json::Value>(line) {
                wall += v["wall_s"].as_f64().unwrap_or(0.0);
            }
        }
    }
    if read_only {
        return Ok((done, None, wall));
    }
    let journal = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&runs_path)
        .map_err(at)?;
    Ok((done, Some(journal), wall))
}

/// `bench --hazard-search`.
fn hazard_search(args: &Args, format: Format) -> Result<Status, CliError> {
    use panelshield_bench::exec_bench::Provenance;
    use panelshield_bench::hazard_search as hs;
    let walks = args.plans.unwrap_or(10_000);
    let mut panels: Vec<panelshield_ir::Panel> = Vec::new();
    // A spec path is welcome when its panel has a twin (an edited rule
    // base of a built-in panel, say).
    for name in list(&args.panels) {
        let p = load_panel(&name)?;
        if !["vfd", "pms", "hcu"].contains(&p.name()) {
            return Err(CliError::new(format!(
                "--panels: `{}` is panel `{}`, which has no twin (vfd, pms, hcu)",
                panelshield_ir::text::escape(&name),
                p.name()
            )));
        }
        if !panels.iter().any(|q| q.name() == p.name()) {
            panels.push(p);
        }
    }
    if panels.is_empty() {
        return Err(CliError::new("--panels: no panel given"));
    }
    if args.jobs == Some(0) {
        return Err(CliError::new("--jobs must be at least 1"));
    }
    let threads = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut params = hs::Params::new(walks, args.seed);
    if let Some(n) = args.task_nodes {
        params.task_nodes = n;
    }
    let quiet = args.quiet;
    let progress = move |panel: &str, done: usize, total: usize| {
        if !quiet {
            eprintln!("hazard search: {panel}: {done}/{total} plans run");
        }
    };
    // The revision as the run starts (the tree may change while it runs).
    let rev = super::exec::revision();
    let t0 = std::time::Instant::now();
    let res = hs::search_all(&panels, &params, threads, &progress).map_err(CliError::new)?;
    let secs = t0.elapsed().as_secs_f64();
    let names: Vec<&str> = panels.iter().map(|p| p.name()).collect();
    let mut command = format!(
        "panelshield bench --hazard-search --panels {} --plans {walks} --seed {} --jobs {threads}",
        names.join(","),
        args.seed
    );
    if let Some(n) = args.task_nodes {
        command += &format!(" --task-nodes {n}");
    }
    if let Some(o) = &args.out {
        command += &format!(" --out {}", o.display());
    }
    if let Some(m) = &args.machine {
        command += &format!(" --machine {m:?}");
    }
    let prov = Provenance {
        command,
        revision: rev,
        machine: super::machine_label(args.machine.as_deref()),
        threads,
        wall_s: secs,
    };
    let md = hs::markdown(&res, &prov);
    if let Some(dir) = &args.out {
        let json = serde_json::to_string_pretty(&res).map_err(|e| CliError::new(e.to_string()))?;
        super::write_report_files(
            dir,
            &[
                ("hazard-search.md", md.clone()),
                ("hazard-search.json", json),
            ],
        )?;
    }
    match format {
        Format::Json => print_json(&serde_json::json!({
            "params": res.params,
            "panels": res.panels,
            "findings": res.findings,
            "seconds": secs,
        })),
        Format::Human => out!("{md}"),
    }
    Ok(if res.findings.is_empty() {
        Status::Ok
    } else {
        Status::Findings
    })
}
