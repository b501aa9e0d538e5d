//! `panelshield bench`: the paper's evaluation over the benchmark records.

use std::io::Write as _;
use std::path::PathBuf;

use panelshield_bench::harness::methods::parse_methods;
use panelshield_bench::harness::simulated::ErrorModel;
use panelshield_bench::harness::{self, BenchConfig, PlannerChoice, Progress, quality, report};
use panelshield_bench::{dataset, mutation};
use panelshield_repair::openai::OpenAiPlanner;
use panelshield_repair::symbolic::SymbolicPlanner;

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
    /// simulated), symbolic (search; safe by construction) or openai (the
    /// OpenAI-compatible endpoint configured in the environment).
    #[arg(long, default_value = "simulated")]
    planner: String,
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
            .ok_or_else(|| CliError(format!("--levels: `{p}` is not 1, 2 or 3")))?;
        if !out.contains(&l) {
            out.push(l);
        }
    }
    if out.is_empty() {
        return Err(CliError("--levels: no level given".into()));
    }
    out.sort_unstable();
    Ok(out)
}

/// Run `bench`.
pub fn run(args: &Args, format: Format) -> Result<Status, CliError> {
    if args.max_iters == 0 {
        return Err(CliError("--max-iters must be at least 1".into()));
    }
    let levels = parse_levels(&args.levels)?;
    let methods = parse_methods(&args.methods).map_err(|e| CliError(format!("--methods: {e}")))?;
    let names = list(&args.panels);
    if names.is_empty() {
        return Err(CliError("--panels: no panel given".into()));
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
    let mut planner = match args.planner.as_str() {
        "simulated" => PlannerChoice::Simulated(ErrorModel::default()),
        "symbolic" => PlannerChoice::Symbolic(Box::new(SymbolicPlanner::new())),
        "openai" => PlannerChoice::Custom(Box::new(
            OpenAiPlanner::from_env().map_err(|e| CliError(format!("--planner openai: {e}")))?,
        )),
        other => {
            return Err(CliError(format!(
                "--planner: unknown planner `{other}`; expected simulated, symbolic or openai"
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
    let others: Vec<panelshield_ir::Panel> = panelshield_bench::panels::names()
        .filter(|n| !panels.iter().any(|p| p.name() == *n))
        .filter_map(|n| panelshield_bench::panels::load(n).ok())
        .collect();
    let records = dataset::load(&file, &text, |n| {
        panels.iter().chain(&others).find(|p| p.name() == n)
    })
    .map_err(|e| CliError(format!("dataset:\n{e}")))?;
    let config = BenchConfig {
        panels: panels.iter().map(|p| p.name().to_string()).collect(),
        levels,
        methods,
        max_iters: args.max_iters,
        seed: args.seed,
        ..BenchConfig::default()
    };
    let show = !args.quiet;
    let mut stderr = std::io::stderr();
    let mut last = std::time::Instant::now();
    let mut progress = |p: Progress<'_>| {
        // At most five updates a second, plus the first and the last.
        if show && (p.done == 1 || p.done == p.total || last.elapsed().as_millis() >= 200) {
            last = std::time::Instant::now();
            let _ = write!(
                stderr,
                "\r[{:>5}/{}] {:<16} {:<14}",
                p.done,
                p.total,
                p.record,
                p.method.name()
            );
            if p.done == p.total {
                let _ = writeln!(stderr);
            }
            let _ = stderr.flush();
        }
    };
    // A given suite is read and checked before the (possibly long) run.
    let given_mutants = match (&args.mutants, args.no_mutants) {
        (Some(path), false) => Some(
            mutation::load(path, &read_input(path)?)
                .map_err(|e| CliError(format!("mutants:\n{e}")))?,
        ),
        _ => None,
    };
    let result = harness::run(&config, &records, &panels, &mut planner, &mut progress)
        .map_err(|e| CliError(e.to_string()))?;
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
        Some(quality::evaluate_suite(&chosen, &selected, &panels).map_err(CliError)?)
    };
    match format {
        Format::Json => print_json(&report::summary_json(&result, quality.as_ref())),
        Format::Human => print!("{}", report::text(&result, quality.as_ref())),
    }
    if let Some(dir) = &args.out {
        let written = report::write_dir(dir, &result, quality.as_ref())
            .map_err(|e| CliError(format!("--out {}: {e}", dir.display())))?;
        if format == Format::Human {
            println!();
            for p in written {
                println!("wrote {}", p.display());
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
