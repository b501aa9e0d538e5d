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
//! `speed <= 50 Hz`; spacing does not matter). Names the formula does not
//! use are ignored, as flloat and Spot do (the labelling of a real run
//! carries many atoms); instead a formula atom that no step mentions gets
//! a warning on stderr (the likelier typo), and `--deny-warnings` makes
//! warnings errors (exit 2). A key given twice in a step object
//! (`{"p": false, "p": true}`), or one atom under two spellings, is an
//! error with its step and position, never "last wins"; so is a step that
//! is neither an array of names nor an object.

use panelshield_ltl::{self as ltl, Formula, Tri};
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
    /// Make warnings (a formula atom that no trace step mentions) errors
    /// (exit 2).
    #[arg(long)]
    deny_warnings: bool,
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
    let (trace, warnings) = parse_trace(&f, &text)?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    if a.deny_warnings && !warnings.is_empty() {
        return Err(CliError(format!(
            "{} warning(s) and --deny-warnings was given",
            warnings.len()
        )));
    }
    let r = ltl::check(&f, &trace).map_err(|e| match e {
        ltl::CheckError::Compile(ltl::CompileError::TooManyAtoms { ref span, .. }) => {
            CliError(format!("formula: {e}\n{}", underline(&a.formula, span)))
        }
        ltl::CheckError::Compile(e) => CliError(format!("formula: {e}")),
        e => CliError(format!("trace: {e}")),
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
        while let Some(v) = seq.next_element::<serde_json::Value>()? {
            let Value::String(name) = v else {
                return Err(A::Error::custom(format!(
                    "trace step {}: expected atom names (strings) in an array step, found {v}",
                    self.0
                )));
            };
            if atoms.iter().any(|(n, _)| *n == name) {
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
        while let Some(name) = map.next_key::<String>()? {
            if atoms.iter().any(|(n, _)| *n == name) {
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
/// formula atoms that no step mentions.
///
/// Trace atoms the formula does not use are ignored (a labelling of a real
/// run has many). Within a step every atom is given at most once, whatever
/// the spelling (`speed<=50` and `speed <= 50` are one atom).
fn parse_trace(f: &Formula, text: &str) -> Result<(Vec<Vec<Tri>>, Vec<String>), CliError> {
    use serde::de::DeserializeSeed;
    let mut de = serde_json::Deserializer::from_str(text);
    let steps = TraceSeed
        .deserialize(&mut de)
        .and_then(|s| de.end().map(|()| s))
        .map_err(|e| {
            let msg = e.to_string();
            if e.is_syntax() || e.is_eof() {
                CliError(format!("trace: invalid JSON: {msg}"))
            } else if msg.starts_with("trace step") {
                CliError(msg)
            } else {
                CliError(format!("trace: {msg}"))
            }
        })?;
    let m = f.atoms().len();
    let mut mentioned = vec![false; m];
    let mut out = Vec::with_capacity(steps.len());
    for (i, step) in steps.iter().enumerate() {
        let mut vals: Vec<Option<(Tri, &str)>> = vec![None; m];
        for (name, t) in &step.atoms {
            let Some(id) = f.lookup_atom(name) else {
                continue;
            };
            if let Some((_, first)) = vals[id.index()] {
                return Err(CliError(format!(
                    "trace step {i}: atom `{}` is given twice (as `{first}` and `{name}`)",
                    f.atoms()[id.index()]
                )));
            }
            vals[id.index()] = Some((*t, name));
            mentioned[id.index()] = true;
        }
        let mut row = Vec::with_capacity(m);
        for (k, v) in vals.into_iter().enumerate() {
            match v {
                Some((t, _)) => row.push(t),
                None if step.listed => row.push(Tri::False),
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
    let warnings = f
        .atoms()
        .iter()
        .zip(&mentioned)
        .filter(|&(_, &seen)| !seen)
        .map(|(a, _)| {
            format!(
                "the formula's atom `{a}` (at {}..{}) appears in no step of the trace, so it is false throughout; a misspelt name?",
                a.span.start, a.span.end
            )
        })
        .collect();
    Ok((out, warnings))
}
