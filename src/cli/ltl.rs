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
//! `speed <= 50 Hz`; spacing does not matter). Names map to the formula's
//! atoms by the one rule of `panelshield_ltl::TraceColumns`, which the
//! Python package's `ltl.check` and `ltl.Monitor` follow too: a name the
//! formula does not use is an error naming it (exit 2) unless
//! `--allow-extra-atoms` is given (the labelling of a real run carries
//! many atoms); a formula atom that no step mentions gets a warning on
//! stderr (it is false throughout — a misspelt name?), and
//! `--deny-warnings` makes warnings errors (exit 2). A key given twice in
//! a step object (`{"p": false, "p": true}`), or one atom under two
//! spellings, is an error with its step (and position), never "last
//! wins"; so is a step that is neither an array of names nor an object.

use panelshield_ltl::{self as ltl, ColumnError, ExtraNames, Formula, TraceColumns, Tri};
use serde_json::{Value, json};

use super::{CliError, Format, Location, Status, print_json, read_input};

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
    /// Make warnings (a formula atom that no trace step mentions) errors
    /// (exit 2).
    #[arg(long)]
    deny_warnings: bool,
    /// Ignore names in the trace that the formula does not use (by default
    /// each is an error naming it, exit 2: the likelier typo), e.g. when
    /// the trace is the labelling of a whole rule base.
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

/// An error in the `--formula` argument at byte offset `start`.
fn formula_error(message: String, formula: &str, start: usize) -> CliError {
    let column = formula.get(..start).map_or(0, |s| s.chars().count()) + 1;
    CliError::at(
        message,
        Location {
            file: None,
            argument: Some("--formula".into()),
            line: Some(1),
            column: Some(column),
        },
    )
}

fn check(a: &CheckArgs, format: Format) -> Result<Status, CliError> {
    let f = ltl::parse(&a.formula).map_err(|e| {
        formula_error(
            format!("formula: {e}\n{}", underline(&a.formula, &e.span)),
            &a.formula,
            e.span.start,
        )
    })?;
    let text = read_input(&a.trace)?;
    let extra = if a.allow_extra_atoms {
        ExtraNames::Ignore
    } else {
        ExtraNames::Reject
    };
    let (trace, warnings) = parse_trace(&f, &text, &a.trace, extra)?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    if a.deny_warnings && !warnings.is_empty() {
        return Err(CliError::new(format!(
            "{} warning(s) and --deny-warnings was given",
            warnings.len()
        )));
    }
    let r = ltl::check(&f, &trace).map_err(|e| match e {
        ltl::CheckError::Compile(ltl::CompileError::TooManyAtoms { ref span, .. }) => {
            formula_error(
                format!("formula: {e}\n{}", underline(&a.formula, span)),
                &a.formula,
                span.start,
            )
        }
        ltl::CheckError::Compile(e) => CliError::new(format!("formula: {e}")),
        e => CliError::new(format!("trace: {e}")),
    })?;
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
                    outln!("{what}");
                    if let Some(e) = &r.explanation {
                        outln!("{}", underline(&a.formula, &e.span));
                        outln!(
                            "  cause: {} (subformula `{}`, step {})",
                            e.cause,
                            e.subformula,
                            e.step
                        );
                    }
                }
                _ => outln!("satisfied ({steps} steps)"),
            }
        }
    }
    Ok(if rep.verdict == ltl::Verdict::Satisfied {
        Status::Ok
    } else {
        Status::Findings
    })
}

/// One step as written: atom names as keys (object form) or as the list
/// of atoms that are true (array form), each with its value.
struct RawStep {
    /// `(name, value)` in the order written.
    atoms: Vec<(String, Tri)>,
    /// The array form: atoms not listed are false.
    listed: bool,
}

/// Reads the top-level array, numbering the steps for messages.
struct TraceSeed;

impl<'de> serde::de::DeserializeSeed<'de> for TraceSeed {
    type Value = Vec<RawStep>;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for TraceSeed {
    type Value = Vec<RawStep>;
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a JSON array of steps")
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut out = Vec::new();
        while let Some(s) = seq.next_element_seed(StepSeed(out.len()))? {
            out.push(s);
        }
        Ok(out)
    }
}

/// Reads one step (`.0` is its index).
struct StepSeed(usize);

impl<'de> serde::de::DeserializeSeed<'de> for StepSeed {
    type Value = RawStep;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for StepSeed {
    type Value = RawStep;
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "step {} to be an array of atom names or an object of atom values",
            self.0
        )
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        use serde::de::Error;
        let mut atoms: Vec<(String, Tri)> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        while let Some(v) = seq.next_element::<serde_json::Value>()? {
            let Value::String(name) = v else {
                return Err(A::Error::custom(format!(
                    "trace step {}: expected atom names (strings) in an array step, found {v}",
                    self.0
                )));
            };
            if !seen.insert(name.clone()) {
                return Err(A::Error::custom(format!(
                    "trace step {}: atom `{name}` is listed twice",
                    self.0
                )));
            }
            atoms.push((name, Tri::True));
        }
        Ok(RawStep {
            atoms,
            listed: true,
        })
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        use serde::de::Error;
        let mut atoms: Vec<(String, Tri)> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        while let Some(name) = map.next_key::<String>()? {
            if !seen.insert(name.clone()) {
                return Err(A::Error::custom(format!(
                    "trace step {}: duplicate key `{name}` (each atom is given once)",
                    self.0
                )));
            }
            let t = match map.next_value::<serde_json::Value>()? {
                Value::Bool(b) => Tri::from(b),
                Value::Null => Tri::Unknown,
                other => {
                    return Err(A::Error::custom(format!(
                        "trace step {}: atom `{name}` must be true, false or null, found {other}",
                        self.0
                    )));
                }
            };
            atoms.push((name, t));
        }
        Ok(RawStep {
            atoms,
            listed: false,
        })
    }
}

/// Parse the JSON trace into one valuation per step, and the warnings:
/// formula atoms that no step mentions. `file` is the trace's path (`-`
/// for standard input), for the location of a JSON error.
///
/// Names map to atoms by [`TraceColumns`]: a name the formula does not use
/// is an error unless `extra` ignores it; within a step every atom is given
/// at most once, whatever the spelling (`speed<=50` and `speed <= 50` are
/// one atom).
fn parse_trace(
    f: &Formula,
    text: &str,
    file: &str,
    extra: ExtraNames,
) -> Result<(Vec<Vec<Tri>>, Vec<String>), CliError> {
    use serde::de::DeserializeSeed;
    let mut de = serde_json::Deserializer::from_str(text);
    let steps = TraceSeed
        .deserialize(&mut de)
        .and_then(|s| de.end().map(|()| s))
        .map_err(|e| {
            let msg = e.to_string();
            let msg = if e.is_syntax() || e.is_eof() {
                format!("trace: invalid JSON: {msg}")
            } else if msg.starts_with("trace step") {
                msg
            } else {
                format!("trace: {msg}")
            };
            CliError::in_file(msg, file, e.line(), e.column())
        })?;
    let mut columns = TraceColumns::new(f, extra);
    let mut out = Vec::with_capacity(steps.len());
    for (i, step) in steps.iter().enumerate() {
        let named = step.atoms.iter().map(|(n, t)| (n.as_str(), *t));
        let row = if step.listed {
            columns.listed(i, named.map(|(n, _)| n))
        } else {
            columns.valued(i, named)
        };
        out.push(row.map_err(column_error)?);
    }
    let warnings = columns
        .unnamed()
        .map(|a| {
            format!(
                "the formula's atom `{a}` (at {}..{}) appears in no step of the trace, so it is false throughout; a misspelt name?",
                a.span.start, a.span.end
            )
        })
        .collect();
    Ok((out, warnings))
}

/// A trace name that does not map, with what to do about it.
fn column_error(e: ColumnError) -> CliError {
    match e {
        ColumnError::UnknownName { .. } => CliError::new(format!(
            "{e}; pass --allow-extra-atoms to ignore names the formula does not use"
        )),
        ColumnError::MissingAtom { .. } => CliError::new(format!("{e} (use null for unknown)")),
        e => CliError::new(e.to_string()),
    }
}
