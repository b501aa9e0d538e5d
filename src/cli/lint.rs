//! `panelshield lint`: the health of a panel's rule base.

use std::fmt::Write as _;

use panelshield_repair::lint::{LintConfig, LintReport, lint};

use super::{CliError, Format, Status, load_panel, print_json};

/// Check a panel's rule base: unsatisfiable, contradicting, implied and
/// never-applying rules, unused atoms, unreachable modes.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Built-in panel name (vfd, pms, hcu) or path to a TOML spec.
    #[arg(long)]
    panel: String,
    /// Most symbolic states explored for the "never applies" check.
    #[arg(long, default_value_t = LintConfig::default().max_states)]
    max_states: usize,
    /// Longest step sequence explored.
    #[arg(long, default_value_t = LintConfig::default().max_depth)]
    max_depth: usize,
    /// Most findings listed per pairwise kind (contradiction, equivalent,
    /// implied); the rest are counted.
    #[arg(long, default_value_t = LintConfig::default().max_pair_findings)]
    max_findings: usize,
}

/// Run `lint`.
pub fn run(args: &Args, format: Format) -> Result<Status, CliError> {
    if args.max_states == 0 {
        return Err(CliError::new("--max-states must be at least 1"));
    }
    let panel = load_panel(&args.panel)?;
    let report = lint(
        &panel,
        &LintConfig {
            max_states: args.max_states,
            max_depth: args.max_depth,
            max_pair_findings: args.max_findings,
        },
    );
    match format {
        Format::Json => print_json(&serde_json::to_value(&report).unwrap_or_default()),
        Format::Human => out!("{}", render(&report)),
    }
    Ok(if report.is_clean() {
        Status::Ok
    } else {
        Status::Findings
    })
}

/// The report as text.
pub fn render(r: &LintReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "panel {}: {} rule(s) ({} with a duplicate formula), {} satisfiability check(s) ({} memoised, {} pair(s) decided by a trace), {} domain constraint(s), {} state(s) explored{}",
        r.panel,
        r.stats.rules,
        r.stats.duplicate_rules,
        r.stats.sat_checks,
        r.stats.sat_memo_hits,
        r.stats.pairs_refuted_by_trace,
        r.stats.constraints,
        r.stats.explored_states,
        if r.stats.exploration_complete {
            " (complete)"
        } else {
            " (bounded)"
        }
    );
    let omitted: usize = r.omitted.iter().map(|(_, n)| n).sum();
    if r.findings.is_empty() && omitted == 0 {
        let _ = writeln!(s, "clean: no finding");
    } else if r.findings.is_empty() {
        let _ = writeln!(
            s,
            "{omitted} finding(s), none listed (--max-findings caps the list):"
        );
    } else {
        let _ = writeln!(s, "{} finding(s):", r.findings.len());
        for f in &r.findings {
            let _ = writeln!(s, "  [{}] {}", f.kind.name(), f.message);
        }
    }
    for (kind, n) in &r.omitted {
        let _ = writeln!(
            s,
            "  … and {n} more `{}` finding(s) not listed (--max-findings)",
            kind.name()
        );
    }
    if !r.notes.is_empty() {
        let _ = writeln!(s, "notes:");
        for n in &r.notes {
            let _ = writeln!(s, "  {n}");
        }
    }
    if !r.stats.skipped.is_empty() {
        let _ = writeln!(
            s,
            "{} check(s) skipped (too many atoms for one check), e.g.:",
            r.stats.skipped.len()
        );
        for k in r.stats.skipped.iter().take(3) {
            let _ = writeln!(s, "  {k}");
        }
    }
    let _ = writeln!(s, "({:.2} s)", r.stats.time_s);
    s
}
