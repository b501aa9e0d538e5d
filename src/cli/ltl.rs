//! `panelshield ltl check`: check an LTLf formula against a trace.
//!
//! The trace is a JSON array of steps. A step is either
//!
//! * an array of the names of the atoms true at that step — every other
//!   atom of the formula is false there; or
//! * an object `{"atom": true | false | null}` giving every atom of the
//!   formula a value (`null` = unknown). An atom of the formula missing
//!   from an object step is an error: values are never silently false.
//!
//! Atom names are written as in the formula (`door_open`,
//! `speed <= 50 Hz`; spacing does not matter). A name the formula does not
//! use is an error (a typo would otherwise go unnoticed), unless
//! `--allow-extra-atoms` is given, which ignores such names so that one
//! trace file can serve several formulas.

use panelshield_ltl::{self as ltl, AtomId, Formula, Tri};
use serde_json::{Value, json};

use super::{CliError, Format, Status, print_json, read_input};

/// LTLf tools.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Sub,
}

#[derive(Debug, clap::Subcommand)]
enum Sub {
    /// Check a formula against a trace (exit 0 satisfied, 1 violated or
    /// unknown, 2 bad input).
    Check(CheckArgs),
}

#[derive(Debug, clap::Args)]
struct CheckArgs {
    /// The formula, e.g. 'G (start -> O ready_checked)'.
    #[arg(long)]
    formula: String,
    /// The trace: a JSON file, or `-` for standard input.
    #[arg(long)]
    trace: String,
    /// Ignore trace atoms the formula does not mention (default: error).
    #[arg(long)]
    allow_extra_atoms: bool,
}

/// Run `ltl`.
pub fn run(args: &Args, format: Format) -> Result<Status, CliError> {
    match &args.command {
        Sub::Check(a) => check(a, format),
    }
}

/// The formula with carets under `span` (byte offsets, shown per char).
fn underline(src: &str, span: &std::ops::Range<usize>) -> String {
    let start = src.get(..span.start).map_or(0, |s| s.chars().count());
    let width = src
        .get(span.clone())
        .map_or(1, |s| s.chars().count())
        .max(1);
    format!("  {src}\n  {}{}", " ".repeat(start), "^".repeat(width))
}

fn check(a: &CheckArgs, format: Format) -> Result<Status, CliError> {
    let f = ltl::parse(&a.formula)
        .map_err(|e| CliError(format!("formula: {e}\n{}", underline(&a.formula, &e.span))))?;
    let text = read_input(&a.trace)?;
    let trace = parse_trace(&f, &text, a.allow_extra_atoms)?;
    let r = ltl::check(&f, &trace).map_err(|e| CliError(format!("trace: {e}")))?;
    let rep = r.report;
    match format {
        Format::Json => print_json(&json!({
            "verdict": rep.verdict.as_str(),
            "earliest_violation": rep.earliest_violation,
            "kind": rep.kind.map(|k| k.as_str()),
            "cause": r.explanation.as_ref().map(|e| e.cause.clone()),
            "subformula": r.explanation.as_ref().map(|e| e.subformula.clone()),
        })),
        Format::Human => {
            let steps = rep.steps;
            match (rep.earliest_violation, rep.kind) {
                (Some(i), Some(kind)) => {
                    let what = match kind {
                        ltl::ViolationKind::Prefix => {
                            format!(
                                "violated at step {i}: no continuation can satisfy the formula from here"
                            )
                        }
                        ltl::ViolationKind::End => {
                            format!(
                                "violated: the trace ends at step {i} before the formula is satisfied"
                            )
                        }
                        ltl::ViolationKind::Ambiguous => format!(
                            "unknown: unknown atoms decide the formula (earliest step {i} at which it can no longer be shown to hold)"
                        ),
                    };
                    println!("{what}");
                    if let Some(e) = &r.explanation {
                        println!("{}", underline(&a.formula, &e.span));
                        println!(
                            "  cause: {} (subformula `{}`, step {})",
                            e.cause, e.subformula, e.step
                        );
                    }
                }
                _ => println!("satisfied ({steps} steps)"),
            }
        }
    }
    Ok(if rep.verdict == ltl::Verdict::Satisfied {
        Status::Ok
    } else {
        Status::Findings
    })
}

/// Parse the JSON trace into one valuation per step.
fn parse_trace(f: &Formula, text: &str, allow_extra: bool) -> Result<Vec<Vec<Tri>>, CliError> {
    let v: Value = serde_json::from_str(text).map_err(|e| {
        CliError(format!(
            "trace: invalid JSON at line {} column {}: {e}",
            e.line(),
            e.column()
        ))
    })?;
    let Value::Array(steps) = v else {
        return Err(CliError("trace: expected a JSON array of steps".into()));
    };
    let m = f.atoms().len();
    let lookup = |i: usize, name: &str| -> Result<Option<AtomId>, CliError> {
        match f.lookup_atom(name) {
            Some(id) => Ok(Some(id)),
            None if allow_extra => Ok(None),
            None => Err(CliError(format!(
                "trace step {i}: the formula has no atom `{name}` (atoms: {}; pass --allow-extra-atoms to ignore it)",
                f.atoms()
                    .iter()
                    .map(|a| format!("`{a}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        }
    };
    let mut out = Vec::with_capacity(steps.len());
    for (i, step) in steps.iter().enumerate() {
        let mut vals: Vec<Option<Tri>> = vec![None; m];
        let mut set = |i: usize, name: &str, id: AtomId, t: Tri| -> Result<(), CliError> {
            match vals[id.index()] {
                Some(old) if old != t => Err(CliError(format!(
                    "trace step {i}: atom `{name}` is given two different values"
                ))),
                _ => {
                    vals[id.index()] = Some(t);
                    Ok(())
                }
            }
        };
        match step {
            Value::Array(names) => {
                for n in names {
                    let Value::String(name) = n else {
                        return Err(CliError(format!(
                            "trace step {i}: expected atom names (strings), found {n}"
                        )));
                    };
                    if let Some(id) = lookup(i, name)? {
                        set(i, name, id, Tri::True)?;
                    }
                }
                out.push(vals.into_iter().map(|v| v.unwrap_or(Tri::False)).collect());
            }
            Value::Object(map) => {
                for (name, val) in map {
                    let t = match val {
                        Value::Bool(b) => Tri::from(*b),
                        Value::Null => Tri::Unknown,
                        other => {
                            return Err(CliError(format!(
                                "trace step {i}: atom `{name}` must be true, false or null, found {other}"
                            )));
                        }
                    };
                    if let Some(id) = lookup(i, name)? {
                        set(i, name, id, t)?;
                    }
                }
                let mut row = Vec::with_capacity(m);
                for (k, v) in vals.into_iter().enumerate() {
                    match v {
                        Some(t) => row.push(t),
                        None => {
                            return Err(CliError(format!(
                                "trace step {i}: no value for atom `{}` (use null for unknown)",
                                f.atoms()[k]
                            )));
                        }
                    }
                }
                out.push(row);
            }
            other => {
                return Err(CliError(format!(
                    "trace step {i}: expected an array of atom names or an object of atom values, found {other}"
                )));
            }
        }
    }
    Ok(out)
}
