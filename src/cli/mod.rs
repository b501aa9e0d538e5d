//! The `panelshield` command line: one module per subcommand.
//!
//! Exit codes are the same for every command: 0 ok (safe, satisfied, valid),
//! 1 the input has findings (violations, diagnostics, unreachable targets),
//! 2 bad input or usage (the message says where and what).
//! A closed stdout (`panelshield … | head`) ends the run quietly with 141.

use std::fmt;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use panelshield_ir::text::escape;

/// Write to stdout; when the reader has gone away (`panelshield … | head`),
/// end quietly with exit code 141 (128 + SIGPIPE, what a shell reports for
/// a writer killed by the signal) instead of panicking as `print!` does. A
/// cut-off output never exits 0.
pub(crate) fn write_stdout(args: fmt::Arguments<'_>) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(141);
        }
        eprintln!("error: cannot write to stdout: {e}");
        std::process::exit(2);
    }
}

/// `print!` that ends quietly on a closed pipe ([`write_stdout`]).
macro_rules! out {
    ($($t:tt)*) => { $crate::cli::write_stdout(format_args!($($t)*)) };
}

/// `println!` that ends quietly on a closed pipe ([`write_stdout`]).
macro_rules! outln {
    () => { $crate::cli::write_stdout(format_args!("\n")) };
    ($($t:tt)*) => { $crate::cli::write_stdout(format_args!("{}\n", format_args!($($t)*))) };
}

// Subcommand modules. Each exposes an `Args` struct (clap::Args) and
// `fn run(args: &Args, format: Format) -> Result<Status, CliError>`.
// -- subcommand modules --
pub mod bench;
pub mod demo;
pub mod exec;
pub mod fsm;
pub mod ground;
pub mod lint;
pub mod ltl;
pub mod repair;
pub mod robot;
pub mod run;
pub mod spec;
pub mod verify;

/// Output format shared by every subcommand.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Human-readable text.
    #[default]
    Human,
    /// One JSON document on stdout.
    Json,
}

/// The `--format` option: the shared formats, and `urscript`, which only
/// `robot plan` prints.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// Human-readable text.
    #[default]
    Human,
    /// One JSON document on stdout.
    Json,
    /// A URScript program for the UR controller (`robot plan` only).
    Urscript,
}

impl FormatArg {
    /// The format of a command that prints text or JSON; `urscript` is bad
    /// usage there.
    pub fn text(self) -> Result<Format, CliError> {
        match self {
            FormatArg::Human => Ok(Format::Human),
            FormatArg::Json => Ok(Format::Json),
            FormatArg::Urscript => Err(CliError::new(
                "`--format urscript` applies only to `robot plan` (this command prints human or json)",
            )),
        }
    }
}

/// What a command found, mapped to the process exit code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Exit 0: safe, satisfied, valid.
    Ok,
    /// Exit 1: the plan, spec, formula or target has findings.
    Findings,
}

/// Bad input or usage: printed on stderr, exit code 2; with `--format
/// json`, one JSON object with the message and, where the input has one,
/// its structured location.
#[derive(Debug)]
pub struct CliError {
    message: String,
    location: Option<Location>,
}

/// Where bad input is: a file (or the argument it came from) and a
/// 1-based line and column in it, as far as they are known.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Location {
    /// The file (spec, plan, snapshot, trace).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// The command-line argument the input came from (`--formula`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub argument: Option<String>,
    /// 1-based line.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// 1-based column.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub column: Option<usize>,
}

impl CliError {
    /// An error with a message and no location.
    pub fn new(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            location: None,
        }
    }

    /// An error at `location`.
    pub fn at(message: impl Into<String>, location: Location) -> CliError {
        CliError {
            message: message.into(),
            location: Some(location),
        }
    }

    /// An error in `file` at `line`, `column` (0 = unknown).
    pub fn in_file(message: impl Into<String>, file: &str, line: usize, column: usize) -> CliError {
        CliError::at(
            message,
            Location {
                file: Some(file.to_string()),
                argument: None,
                line: (line > 0).then_some(line),
                column: (column > 0).then_some(column),
            },
        )
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl<E: std::error::Error> From<E> for CliError {
    fn from(e: E) -> Self {
        CliError::new(e.to_string())
    }
}

/// Read a file argument; `-` means standard input.
pub fn read_input(path: &str) -> Result<String, CliError> {
    use std::io::Read;
    if path == "-" {
        let mut s = String::new();
        std::io::stdin()
            .read_to_string(&mut s)
            .map_err(|e| CliError::new(format!("cannot read standard input: {e}")))?;
        Ok(s)
    } else {
        std::fs::read_to_string(path)
            .map_err(|e| CliError::new(format!("cannot read `{path}`: {e}")))
    }
}

/// Load a panel by built-in name or path.
pub fn load_panel(name_or_path: &str) -> Result<panelshield_ir::Panel, CliError> {
    panelshield_ir::Panel::load(name_or_path).map_err(|e| load_error(&e))
}

/// A spec that does not load, located at its first diagnostic.
pub fn load_error(e: &panelshield_ir::LoadError) -> CliError {
    match e {
        panelshield_ir::LoadError::Invalid(d) => match d.0.first() {
            Some(first) => CliError::in_file(e.to_string(), &first.file, first.line, first.column),
            None => CliError::new(e.to_string()),
        },
        other => CliError::new(other.to_string()),
    }
}

/// Load a plan from a JSON file (`-` for standard input).
pub fn load_plan(path: &str) -> Result<panelshield_ir::Plan, CliError> {
    let text = read_input(path)?;
    panelshield_ir::Plan::from_json(&text)
        .map_err(|e| CliError::in_file(format!("{}: {e}", escape(path)), path, e.line, e.column))
}

/// How `--state ARG` is read: `true` (a file) only when the argument looks
/// like a path — `-` (standard input), it contains a path separator, or it
/// ends in `.json` — otherwise it is the name of one of the panel's
/// snapshots. Snapshot names match `[A-Za-z0-9_-]+`, so the two never
/// overlap; a snapshot name that is also a file in the working directory
/// reads the snapshot, with a warning.
pub fn state_is_path(arg: &str) -> bool {
    arg == "-"
        || arg.contains('/')
        || arg.contains(std::path::MAIN_SEPARATOR)
        || arg.ends_with(".json")
}

/// The initial snapshot: a named snapshot of the panel or a JSON file (the
/// rule of [`state_is_path`]); when `state` is `None`, the snapshot the
/// spec names as its `default_snapshot`. Returns the name it was taken
/// from, with why when it was not chosen explicitly (printed by every
/// command, so the choice is visible).
///
/// The choice's `Display` is the name with its note (for people); as JSON
/// it is the bare name, the note goes in a field of its own.
pub fn load_snapshot(
    panel: &panelshield_ir::Panel,
    state: Option<&str>,
) -> Result<(StateChoice, panelshield_ir::Snapshot), CliError> {
    let names = || {
        let n: Vec<&str> = panel.snapshots.iter().map(|(n, _)| n.as_str()).collect();
        if n.is_empty() {
            "none".to_string()
        } else {
            n.join(", ")
        }
    };
    match state {
        None => panel
            .default_snapshot()
            .map(|(n, s)| {
                (
                    StateChoice {
                        name: n.to_string(),
                        note: Some(
                            "the panel's default snapshot, `default_snapshot` in its spec; pass --state to choose"
                                .into(),
                        ),
                    },
                    s.clone(),
                )
            })
            .ok_or_else(|| {
                CliError::new(format!(
                    "panel `{}` names no default snapshot (`default_snapshot` in `[panel]`); pass --state NAME or --state FILE.json (its snapshots: {})",
                    panel.name(),
                    names()
                ))
            }),
        Some(arg) if state_is_path(arg) => {
            let text = read_input(arg)?;
            let s = panelshield_ir::Snapshot::from_json(&text)
                .map_err(|e| {
                    CliError::in_file(
                        format!("{}: snapshot JSON, {e}", escape(arg)),
                        arg,
                        e.line(),
                        e.column(),
                    )
                })?;
            Ok((StateChoice::named(escape(arg).into_owned()), s))
        }
        Some(name) => {
            let Some(s) = panel.snapshot(name) else {
                return Err(CliError::new(format!(
                    "--state `{}`: panel `{}` has no snapshot of that name (its snapshots: {}); a file is read only when the argument contains a path separator or ends in .json (e.g. ./{})",
                    escape(name),
                    panel.name(),
                    names(),
                    escape(name)
                )));
            };
            if std::path::Path::new(name).exists() {
                eprintln!(
                    "warning: --state `{name}` is the panel's snapshot `{name}`; a file `{name}` exists too and is not read (write ./{name} to read the file)"
                );
            }
            Ok((StateChoice::named(name.to_string()), s.clone()))
        }
    }
}

/// `--panel P --plan FILE [--state S]`: a plan on a panel from an initial
/// snapshot, the input of `run`, `verify`, `fsm check` and `robot plan`.
#[derive(Debug, clap::Args)]
pub struct PlanInput {
    /// Built-in panel name (vfd, pms, hcu) or path to a TOML spec.
    #[arg(long)]
    pub panel: String,
    /// The plan (JSON; `-` for standard input).
    #[arg(long)]
    pub plan: String,
    /// Initial snapshot: a snapshot name of the panel, or a JSON file when
    /// the argument is `-`, contains a path separator or ends in .json
    /// (write ./NAME for a file without that suffix). Default: the panel's
    /// `default_snapshot`.
    #[arg(long)]
    pub state: Option<String>,
}

/// A [`PlanInput`], loaded: the panel, the plan, where the initial
/// snapshot came from, and its abstraction.
pub struct Loaded {
    /// The panel.
    pub panel: panelshield_ir::Panel,
    /// The plan.
    pub plan: panelshield_ir::Plan,
    /// The snapshot's name (or file), as printed by every command.
    pub state_name: StateChoice,
    /// The initial symbolic state, Abs of the snapshot.
    pub s0: Vec<panelshield_ir::Value>,
    /// The snapshot's ambiguous observations.
    pub ambiguous: Vec<panelshield_ir::Ambiguity>,
}

/// Which snapshot a command starts from: its name (or the file's path,
/// escaped) and, when the command chose it, why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StateChoice {
    /// The snapshot's name or file.
    pub name: String,
    /// Why this one, when the user did not name it.
    pub note: Option<String>,
}

impl StateChoice {
    /// A snapshot the user named.
    pub fn named(name: String) -> StateChoice {
        StateChoice { name, note: None }
    }
}

impl fmt::Display for StateChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.note {
            Some(n) => write!(f, "{} ({n})", self.name),
            None => f.write_str(&self.name),
        }
    }
}

impl serde::Serialize for StateChoice {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name)
    }
}

impl PlanInput {
    /// Load the panel, the plan and the snapshot, and abstract the snapshot;
    /// every malformed or unknown input is bad input naming the argument.
    pub fn load(&self) -> Result<Loaded, CliError> {
        one_stdin(&self.plan, self.state.as_deref())?;
        let panel = load_panel(&self.panel)?;
        let plan = load_plan(&self.plan)?;
        let (state_name, snap) = load_snapshot(&panel, self.state.as_deref())?;
        let (s0, ambiguous) = abstract_state(&panel, &snap)?;
        Ok(Loaded {
            panel,
            plan,
            state_name,
            s0,
            ambiguous,
        })
    }
}

/// Standard input can be read once: `--plan -` and `--state -` together
/// are bad usage.
pub fn one_stdin(plan: &str, state: Option<&str>) -> Result<(), CliError> {
    if plan == "-" && state == Some("-") {
        return Err(CliError::new(
            "`--plan -` and `--state -` both read standard input; give one of them as a file",
        ));
    }
    Ok(())
}

/// Abs of a snapshot, with malformed snapshots as bad input.
pub fn abstract_state(
    panel: &panelshield_ir::Panel,
    snap: &panelshield_ir::Snapshot,
) -> Result<(Vec<panelshield_ir::Value>, Vec<panelshield_ir::Ambiguity>), CliError> {
    panel
        .model
        .abstract_snapshot(snap)
        .map_err(|e| CliError::new(format!("malformed snapshot:\n{e}")))
}

/// How a grounded goal's source reads in the CLI's output.
pub fn grounded_source(g: &panelshield_planner::ground::Grounded) -> String {
    use panelshield_planner::ground::Source;
    match g.source {
        Source::Template => format!(
            "task template `{}` (from \"{}\")",
            g.task.as_deref().unwrap_or("?"),
            g.words.join("\", \"")
        ),
        _ => {
            let mut words: Vec<&str> = g.conjuncts.iter().map(|(_, w)| w.as_str()).collect();
            words.dedup();
            format!("the panel's words (from \"{}\")", words.join("\", \""))
        }
    }
}

/// The goal of `instruction` from the grounding stage (templates, then the
/// panel's words), validated from `snapshot`, and its source as the output
/// names it; an abstention is an error that says why (the command cannot
/// tell when the task is done without a goal).
pub fn ground_goal(
    panel: &panelshield_ir::Panel,
    snapshot: &panelshield_ir::Snapshot,
    instruction: &str,
    budget_mib: u64,
) -> Result<(String, String), CliError> {
    use panelshield_planner::ground::{self, Grounding};
    let mut shield =
        panelshield_repair::Shield::new(panel.clone()).map_err(|e| CliError::new(e.to_string()))?;
    let bounds = repair::search_bounds(budget_mib);
    match ground::ground_snapshot(&mut shield, snapshot, instruction, bounds) {
        Ok(Grounding::Goal(g)) => Ok((g.goal.clone(), grounded_source(&g))),
        Ok(Grounding::Abstain { reason, candidates }) => {
            let mut m = format!("--instruction: no goal grounded: {reason}");
            for c in candidates {
                m.push_str(&format!("\n  candidate `{}`: {}", c.goal, c.rejected));
            }
            m.push_str(
                "\npass --goal PROP (without a goal the loop cannot tell when the task is done)",
            );
            Err(CliError::at(
                m,
                Location {
                    file: None,
                    argument: Some("--instruction".into()),
                    line: None,
                    column: None,
                },
            ))
        }
        Err(e) => Err(CliError::new(format!("--instruction: {e}"))),
    }
}

/// Where a command's goal came from, as printed before planning: `--goal`
/// when one was given, else the task template the instruction names and
/// the phrases of it found there.
pub fn goal_source(panel: &panelshield_ir::Panel, instruction: &str, given: bool) -> String {
    if given {
        return "--goal".to_string();
    }
    match panel.task_for(instruction) {
        Some(t) => format!(
            "task template `{}` (from \"{}\")",
            t.id,
            t.phrases_in(instruction).join("\", \"")
        ),
        None => "task template".to_string(),
    }
}

/// The machine a report was produced on: `--machine`'s description, if
/// given, and the number of logical CPUs the OS reports.
pub fn machine_label(machine: Option<&str>) -> String {
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    match machine {
        Some(m) => format!("{m} ({cpus} logical CPUs reported)"),
        None => format!("{cpus} logical CPUs reported"),
    }
}

/// Write a report's files into the `--out` directory `dir` (created if
/// missing); an error names the file.
pub fn write_report_files(dir: &std::path::Path, files: &[(&str, String)]) -> Result<(), CliError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::new(format!("--out {}: {e}", dir.display())))?;
    for (name, text) in files {
        std::fs::write(dir.join(name), text)
            .map_err(|e| CliError::new(format!("--out {}: {e}", dir.join(name).display())))?;
    }
    Ok(())
}

/// Print a JSON value on stdout.
///
/// A top-level `state_note` is present only when the command chose the
/// snapshot (a `null` one is left out), so a document for an explicit
/// `--state` is the same as the library's (the Python package's) for it.
pub fn print_json(v: &serde_json::Value) {
    let pruned;
    let v = match v.get("state_note") {
        Some(serde_json::Value::Null) => {
            let mut w = v.clone();
            if let Some(o) = w.as_object_mut() {
                o.remove("state_note");
            }
            pruned = w;
            &pruned
        }
        _ => v,
    };
    outln!(
        "{}",
        serde_json::to_string_pretty(v).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    );
}

/// PanelShield: verify, explain and repair plans for robots that operate
/// industrial control panels.
#[derive(Debug, Parser)]
#[command(
    name = "panelshield",
    version = concat!(env!("CARGO_PKG_VERSION"), " (", env!("PANELSHIELD_GIT_REV"), ")"),
    about,
    long_about = None
)]
pub struct Cli {
    /// Output format (`urscript`: `robot plan` only).
    #[arg(long, value_enum, global = true, default_value_t = FormatArg::Human)]
    pub format: FormatArg,
    /// The subcommand to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    // -- subcommand variants --
    /// Run the paper's methods and ablations over the benchmark; tables and reports.
    Bench(bench::Args),
    /// Check a panel's rule base: contradictions, redundancy, vacuity, unreachable modes.
    Lint(lint::Args),
    /// LTLf tools: check a formula against a trace.
    Ltl(ltl::Args),
    /// Safety automaton: check a plan, draw the mode graph.
    Fsm(fsm::Args),
    /// UR3/UR3e kinematics.
    Robot(robot::Args),
    /// Run the paper's case study on the built-in VFD panel.
    Demo(demo::Args),
    /// Panel specs: validate and print every diagnostic.
    Spec(spec::Args),
    /// Print the run of a plan: each step and the symbolic state after it.
    Run(run::Args),
    /// Verify a plan: LTL rules and safety automaton; Ω for the earliest violation.
    Verify(verify::Args),
    /// Ground an instruction into a validated goal of the panel, or abstain.
    Ground(ground::Args),
    /// Plan, verify and repair until safe or out of budget.
    Repair(repair::Args),
    /// Execute on a device twin under the runtime gate (or open-loop); the
    /// paper's chained session; the open-loop vs gated benchmark.
    Exec(exec::Args),
}

/// Parse arguments, run the command, map the result to an exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            if e.use_stderr() {
                // Usage errors too are one JSON object on stdout when JSON
                // was asked for (the arguments did not parse, so look for
                // the option itself).
                let args: Vec<String> = std::env::args().collect();
                let json = args
                    .windows(2)
                    .any(|w| w[0] == "--format" && w[1] == "json")
                    || args.iter().any(|a| a == "--format=json");
                if json {
                    let _ = e.print();
                    return json_error(&e.kind().to_string(), &e.to_string(), None);
                }
            }
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let result: Result<Status, CliError> = match &cli.command {
        // -- subcommand dispatch --
        Command::Bench(a) => cli.format.text().and_then(|f| bench::run(a, f)),
        Command::Lint(a) => cli.format.text().and_then(|f| lint::run(a, f)),
        Command::Ltl(a) => cli.format.text().and_then(|f| ltl::run(a, f)),
        Command::Fsm(a) => cli.format.text().and_then(|f| fsm::run(a, f)),
        Command::Robot(a) => robot::run(a, cli.format),
        Command::Demo(a) => cli.format.text().and_then(|f| demo::run(a, f)),
        Command::Spec(a) => cli.format.text().and_then(|f| spec::run(a, f)),
        Command::Run(a) => cli.format.text().and_then(|f| run::run(a, f)),
        Command::Verify(a) => cli.format.text().and_then(|f| verify::run(a, f)),
        Command::Ground(a) => cli.format.text().and_then(|f| ground::run(a, f)),
        Command::Repair(a) => cli.format.text().and_then(|f| repair::run(a, f)),
        Command::Exec(a) => cli.format.text().and_then(|f| exec::run(a, f)),
    };
    match result {
        Ok(Status::Ok) => ExitCode::SUCCESS,
        Ok(Status::Findings) => ExitCode::from(1),
        Err(e) => {
            // Line by line through the escaping rule: a message may quote
            // input, and no input may forge or reorder a line of it.
            let lines: Vec<_> = e.message.lines().map(escape).collect();
            eprintln!("error: {}", lines.join("\n"));
            if cli.format == FormatArg::Json {
                return json_error("bad_input", &e.message, e.location.as_ref());
            }
            ExitCode::from(2)
        }
    }
}

/// Exit 2 with the error as one JSON object on stdout (`--format json`):
/// `{"error": {"kind", "message", "location"?, "exit_code": 2}}`. The
/// message is the same text as on stderr; `location` (`file` or
/// `argument`, `line`, `column`, each when known) is there when the input
/// has one.
fn json_error(kind: &str, message: &str, location: Option<&Location>) -> ExitCode {
    let mut error = serde_json::json!({
        "kind": kind, "message": message.trim_end(), "exit_code": 2
    });
    if let (Some(l), Some(obj)) = (location, error.as_object_mut()) {
        obj.insert(
            "location".into(),
            serde_json::to_value(l).unwrap_or(serde_json::Value::Null),
        );
    }
    let doc = serde_json::json!({ "error": error });
    if let Ok(text) = serde_json::to_string_pretty(&doc) {
        write_stdout(format_args!("{text}\n"));
    }
    ExitCode::from(2)
}
