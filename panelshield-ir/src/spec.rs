//! The panel spec format: one human-authored TOML file per panel family.
//!
//! Sections (each an array of tables unless noted):
//!
//! | section | what it declares |
//! |---|---|
//! | `[panel]` (table) | `name`, `title`, `description`, `confidence_threshold`, `default_snapshot` (the snapshot commands start from when none is chosen) |
//! | `[[clause]]` | manual evidence: `id`, `document`, `section`, `text` |
//! | `[[variable]]` | `name`, `type` (`bool`/`enum`/`number`), `role`, `values` (enum), `unit`, `range`, `bands`, `tolerance` (number), `observe` (`reading`/`bit`/`state`/`word`/`none`), `word` + `bit`, `initial` (for `none`), `description` |
//! | `[[control]]` | `id`, `kind` (`button`/`selector`/`toggle`/`knob`/`indicator`/`display`), `label`, `positions`, `unit`, `shows`, `description` |
//! | `[[atom]]` | derived atoms: `name`, `def` (a proposition), `description` |
//! | `[[action]]` | Trans: `primitive`, `control`, optional `arg`, and either `set` (unconditional) or `cases = [{ when, set }, …, { set }]` |
//! | `[[rule]]` | LTL rules: `id`, `formula`, `clauses`, `explain` |
//! | `[[task]]` | task templates: `id`, `phrases`, `goal`, `description` |
//! | `[grounding]` (table) | `keep`: states (propositions) the grounder keeps when they hold and the words do not change them, such as a running machine |
//! | `[[phrase]]` | the panel's words for the grounder: `says` (phrases), `goal` (a conjunction), `number` (a numeric variable a number in the words sets); see [`crate::lexicon::Phrase`] |
//! | `[snapshot.NAME]` | named initial snapshots (the snapshot JSON shape; names match `[A-Za-z0-9_-]+`) |
//! | `[fsm]`, `[layout]` | reserved for the FSM and robot crates, which read them through [`Panel::reserved_section`] |
//!
//! Loading validates everything once and reports every finding of the
//! file together, each with file, line and column.

use std::borrow::Cow;
use std::collections::{BTreeMap, HashSet};
use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeTable, DeValue, ValueDeserializer};

use crate::diag::{Diagnostic, Diagnostics, SourceFile};
use crate::ids::{ActionId, ControlId, DerivedId, FnvMap, SymbolId, VarId};
use crate::model::{
    Action, Band, Case, Clause, Control, ControlKind, Effect, Model, Observe, Role, VarType,
    Variable,
};
use crate::plan::PrimitiveKind;
use crate::prop::{Prop, PropAst, PropError, parse_prop};
use crate::state::{Snapshot, Value};
use crate::text::{escape, needs_escape};

/// An LTL rule as declared; the LTL crate parses `formula`.
#[derive(Clone, Debug, PartialEq)]
pub struct RuleSpec {
    /// The rule id (`R-DIR-OFF`).
    pub id: String,
    /// The formula text.
    pub formula: String,
    /// Byte offset of the formula text's first character in the spec file
    /// (for locating formula errors).
    pub formula_offset: usize,
    /// The clauses it cites.
    pub clauses: Vec<String>,
    /// One-line explanation.
    pub explain: String,
}

/// A spec that failed validation ([`Panel::from_toml_draft`]).
#[derive(Clone, Debug)]
pub struct Draft {
    /// Every diagnostic, in file order.
    pub diagnostics: Diagnostics,
    /// The panel as far as it loaded, when its model did: for finding the
    /// diagnostics of the other stages, never for verifying a plan (it did
    /// not pass validation).
    pub panel: Option<Box<Panel>>,
}

/// A task template: instruction phrases and the goal they mean.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    /// Task id.
    pub id: String,
    /// Instruction phrases that name this task (matched case-insensitively).
    pub phrases: Vec<String>,
    /// The goal proposition.
    pub goal: Prop,
    /// The goal's text.
    pub goal_text: String,
    /// One line for humans.
    pub description: String,
}

/// A loaded, validated panel: the model plus rules, tasks and snapshots.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Title from `[panel]`.
    pub title: String,
    /// Description from `[panel]`.
    pub description: String,
    /// The device model.
    pub model: Model,
    /// The LTL rules, in file order.
    pub rules: Vec<RuleSpec>,
    /// Task templates.
    pub tasks: Vec<Task>,
    /// The panel's words (`[[phrase]]`), for grounding instructions.
    pub phrases: Vec<crate::lexicon::Phrase>,
    /// `[grounding] keep`: states the grounder keeps when they hold in the
    /// snapshot and the instruction's words do not change them; each as
    /// text and compiled.
    pub keep: Vec<(String, Prop)>,
    /// Named initial snapshots, by name.
    pub snapshots: Vec<(String, Snapshot)>,
    /// `[panel] default_snapshot`: the snapshot to start from when none is
    /// chosen (validated: it names one of `snapshots`).
    pub default_snapshot: Option<String>,
    source: SourceFile,
}

impl Panel {
    /// The panel's name.
    pub fn name(&self) -> &str {
        self.model.name()
    }

    /// The spec file (for crates that parse reserved sections, and for
    /// locating diagnostics).
    pub fn source(&self) -> &SourceFile {
        &self.source
    }

    /// A named snapshot.
    pub fn snapshot(&self, name: &str) -> Option<&Snapshot> {
        self.snapshots
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, s)| s)
    }

    /// A 64-bit FNV-1a hash of the spec text, hex; identifies the exact rule
    /// base in audit records (not a cryptographic digest).
    pub fn source_hash(&self) -> String {
        format!("{:016x}", crate::rand::fnv1a(self.source.text().as_bytes()))
    }

    /// Parse a proposition (goal, guard) against this panel's model.
    pub fn parse_prop(&self, text: &str) -> Result<Prop, PropCompileError> {
        let ast = parse_prop(text).map_err(PropCompileError::Syntax)?;
        compile_prop(&self.model, &ast)
            .map_err(|(span, message)| PropCompileError::Resolve { span, message })
    }

    /// The task template an instruction names, if exactly one does: the
    /// tasks whose phrases cover the instruction ([`Panel::match_task`]);
    /// `None` when none does, when a task covers only part of the
    /// instruction, or when tasks of different goals fit.
    pub fn task_for(&self, instruction: &str) -> Option<&Task> {
        match self.match_task(instruction) {
            TaskMatch::Task(t) => Some(t),
            _ => None,
        }
    }

    /// Match an instruction against the task templates, word by word
    /// (case-insensitively; words are runs of letters and digits). A task
    /// *covers* the instruction when its phrases, found as whole-word runs
    /// in it, leave none of its words uncovered but filler (`please`, `the`,
    /// `a`, `an`, `now`, `and`, `then`, `kindly`), or when the whole
    /// instruction is a run of one of its phrases. A task whose phrase is
    /// found but leaves other words is a partial match: its goal would
    /// ignore what the rest of the instruction asks ("stop the motor *and
    /// power the drive off*"), so it is never taken.
    pub fn match_task(&self, instruction: &str) -> TaskMatch<'_> {
        let ws = words(instruction);
        if ws.is_empty() {
            return TaskMatch::None;
        }
        let mut covering: Vec<&Task> = Vec::new();
        let mut partial: Option<(&Task, Vec<&str>)> = None;
        for t in &self.tasks {
            let mut covered = vec![false; ws.len()];
            let mut inside = false;
            for hit in t.phrase_hits(&ws) {
                inside |= hit.inside;
                for &at in &hit.at {
                    covered[at..at + hit.words.len()]
                        .iter_mut()
                        .for_each(|c| *c = true);
                }
            }
            if !inside && !covered.contains(&true) {
                continue;
            }
            let rest: Vec<&str> = ws
                .iter()
                .zip(&covered)
                .filter(|&(w, &c)| !c && !FILLER.contains(&w.as_str()))
                .map(|(w, _)| w.as_str())
                .collect();
            if inside || rest.is_empty() {
                if !covering.iter().any(|c| c.goal_text == t.goal_text) {
                    covering.push(t);
                }
            } else if partial.is_none() {
                partial = Some((t, rest));
            }
        }
        match covering.len() {
            1 => TaskMatch::Task(covering[0]),
            0 => match partial {
                Some((task, rest)) => TaskMatch::Partial {
                    task,
                    rest: rest.join(" "),
                },
                None => TaskMatch::None,
            },
            _ => TaskMatch::Ambiguous(covering),
        }
    }

    /// The goal of an instruction, as text and compiled: `goal` when given
    /// (it must compile against this panel), else the goal of the task
    /// [`Panel::task_for`] finds.
    pub fn goal_for(
        &self,
        instruction: &str,
        goal: Option<&str>,
    ) -> Result<(String, Prop), GoalError> {
        if let Some(g) = goal {
            return self
                .parse_prop(g)
                .map(|p| (g.to_string(), p))
                .map_err(|error| GoalError::Invalid {
                    text: g.to_string(),
                    error,
                });
        }
        match self.match_task(instruction) {
            TaskMatch::Task(t) => Ok((t.goal_text.clone(), t.goal.clone())),
            TaskMatch::Partial { task, rest } => Err(GoalError::PartialTask {
                panel: self.name().to_string(),
                instruction: instruction.to_string(),
                task: task.id.clone(),
                rest,
            }),
            TaskMatch::Ambiguous(ts) => Err(GoalError::AmbiguousTask {
                panel: self.name().to_string(),
                instruction: instruction.to_string(),
                tasks: ts
                    .iter()
                    .map(|t| format!("{} ({})", t.id, t.goal_text))
                    .collect(),
            }),
            _ => Err(GoalError::NoTask {
                panel: self.name().to_string(),
                instruction: instruction.to_string(),
                tasks: self.tasks.iter().map(|t| t.id.clone()).collect(),
            }),
        }
    }

    /// The snapshot commands start from when none is chosen: the one the
    /// spec names in `[panel] default_snapshot`. `None` when the spec names
    /// none (then a command needs an explicit snapshot).
    pub fn default_snapshot(&self) -> Option<(&str, &Snapshot)> {
        let name = self.default_snapshot.as_deref()?;
        self.snapshot(name).map(|s| (name, s))
    }

    /// Load and validate a panel spec. `file` names it in diagnostics.
    ///
    /// A leading UTF-8 byte order mark is ignored (as in every input
    /// document, see [`crate::json`]); locations count from the character
    /// after it.
    pub fn from_toml(file: &str, text: &str) -> Result<Panel, Diagnostics> {
        Panel::from_toml_draft(file, text).map_err(|d| d.diagnostics)
    }

    /// [`Panel::from_toml`] for a checker that reports every finding of a
    /// file in one pass: on failure, the diagnostics and, when the model
    /// itself (clauses, variables, controls, actions, derived atoms) has
    /// none, the panel without the rules, tasks and snapshots that failed
    /// ([`Draft::panel`]), so that what this crate cannot see (the rule
    /// formulas, the `[fsm]` and `[layout]` sections) can be checked too.
    pub fn from_toml_draft(file: &str, text: &str) -> Result<Panel, Draft> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        Loader::new(SourceFile::new(file, text)).load()
    }

    /// The top-level table `name` of the spec file, parsed with its spans:
    /// how the crates that own a reserved section (`[fsm]`, `[layout]`)
    /// read it. This crate does not interpret the section; it only finds it.
    ///
    /// - `Ok(Some(section))`: the table, each key and value with its byte
    ///   span in [`Panel::source`], and the span of the section itself
    ///   ([`ReservedSection::span`]) for diagnostics about the section as a
    ///   whole.
    /// - `Ok(None)`: the spec has no section `name`. Whether that is an
    ///   error, and what to say, is the caller's business.
    /// - `Err`: `name` is there but is not a table (`fsm = 1`), or the file
    ///   is not TOML (which cannot happen for a panel that loaded); the
    ///   error carries a located diagnostic of the spec file.
    ///
    /// The spec is parsed again on every call (nothing is cached), so call
    /// it once per reading of a section.
    ///
    /// ```
    /// # use panelshield_ir::Panel;
    /// let spec = r#"
    /// [panel]
    /// name = "p"
    /// title = "P"
    /// confidence_threshold = 0.9
    ///
    /// [layout]
    /// home = [0, 0, 0, 0, 0, 0]
    /// "#;
    /// let panel = Panel::from_toml("p.toml", spec).unwrap();
    /// let layout = panel.reserved_section("layout").unwrap().unwrap();
    /// assert_eq!(&spec[layout.span()], "[layout]");
    /// assert!(layout.table().get("home").is_some());
    /// assert!(panel.reserved_section("fsm").unwrap().is_none());
    /// ```
    pub fn reserved_section(
        &self,
        name: &str,
    ) -> Result<Option<ReservedSection<'_>>, SectionError> {
        let mut doc = parse_document(&self.source)
            .map_err(SectionError::Syntax)?
            .into_inner();
        let Some(value) = doc.remove(name) else {
            return Ok(None);
        };
        let span = value.span();
        match value.into_inner() {
            DeValue::Table(table) => Ok(Some(ReservedSection {
                source: &self.source,
                span,
                table,
            })),
            _ => Err(SectionError::NotATable(
                self.source
                    .diag(span, format!("`{name}` must be a table (`[{name}]`)")),
            )),
        }
    }

    /// [`Panel::reserved_section`] for a reader that cannot do without the
    /// section: its absence is a diagnostic too, "the panel spec has no
    /// `[name]` section: {needed_for}", at the start of the file.
    pub fn required_section(
        &self,
        name: &str,
        needed_for: &str,
    ) -> Result<ReservedSection<'_>, Diagnostic> {
        match self.reserved_section(name) {
            Ok(Some(section)) => Ok(section),
            Ok(None) => Err(self.source.diag(
                0..0,
                format!("the panel spec has no `[{name}]` section: {needed_for}"),
            )),
            Err(e) => Err(e.into_diagnostic()),
        }
    }
}

/// A top-level table of a panel spec, located in the file: what
/// [`Panel::reserved_section`] returns.
#[derive(Clone, Debug)]
pub struct ReservedSection<'p> {
    source: &'p SourceFile,
    span: Range<usize>,
    table: DeTable<'p>,
}

impl<'p> ReservedSection<'p> {
    /// The section's entries: every key and value carries its byte span in
    /// [`ReservedSection::source`]; deserialize a value (with its spans)
    /// through [`toml::de::ValueDeserializer`].
    pub fn table(&self) -> &DeTable<'p> {
        &self.table
    }

    /// Where the section is: its header (`[fsm]`) when the file has one,
    /// otherwise the first mention of its name (a dotted key `fsm.initial`
    /// or a sub-table header `[[fsm.mode]]`). Diagnostics about the section
    /// as a whole (a missing key) point here.
    pub fn span(&self) -> Range<usize> {
        self.span.clone()
    }

    /// The spec file the spans refer to (the panel's [`Panel::source`]).
    pub fn source(&self) -> &'p SourceFile {
        self.source
    }
}

/// How an instruction matches the task templates ([`Panel::match_task`]).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum TaskMatch<'p> {
    /// One task covers the instruction (or several with the same goal).
    Task(&'p Task),
    /// A task's phrase is in the instruction, but other words are not
    /// covered by it: the task's goal would not be the instruction's.
    Partial {
        /// The first such task.
        task: &'p Task,
        /// The words its phrases leave (filler left out).
        rest: String,
    },
    /// Tasks with different goals cover the instruction.
    Ambiguous(Vec<&'p Task>),
    /// No task's phrase is in the instruction.
    None,
}

impl Task {
    /// The phrases of this task found in `instruction`, word for word as
    /// [`Panel::match_task`] finds them, in the order they appear (a
    /// phrase the whole instruction lies inside is the instruction's
    /// words).
    pub fn phrases_in(&self, instruction: &str) -> Vec<String> {
        let ws = words(instruction);
        let mut found: Vec<(usize, String)> = Vec::new();
        for hit in self.phrase_hits(&ws) {
            if let Some(&at) = hit.at.first() {
                found.push((at, hit.words.join(" ")));
            } else if hit.inside {
                found.push((0, ws.join(" ")));
            }
        }
        found.sort();
        found.dedup_by(|a, b| a.1 == b.1);
        found.into_iter().map(|(_, p)| p).collect()
    }

    /// Where each of this task's phrases occurs in the instruction's words
    /// `ws` (phrases and instructions without words left out): the one
    /// lookup [`Panel::match_task`] and [`Task::phrases_in`] share.
    fn phrase_hits<'a>(&'a self, ws: &'a [String]) -> impl Iterator<Item = PhraseHit> + 'a {
        self.phrases
            .iter()
            .map(|p| words(p))
            .filter(move |pw| !pw.is_empty() && !ws.is_empty())
            .map(move |pw| {
                let at = find_runs(ws, &pw).collect();
                let inside = find_runs(&pw, ws).next().is_some();
                PhraseHit {
                    words: pw,
                    at,
                    inside,
                }
            })
    }
}

/// One phrase of a task against an instruction ([`Task::phrase_hits`]).
struct PhraseHit {
    /// The phrase's words.
    words: Vec<String>,
    /// Where the phrase starts in the instruction, every occurrence.
    at: Vec<usize>,
    /// Whether the whole instruction lies inside the phrase.
    inside: bool,
}

/// Words a task match leaves uncovered without changing what is asked.
const FILLER: [&str; 8] = ["please", "the", "a", "an", "now", "and", "then", "kindly"];

/// The lowercase words of `s`: maximal runs of letters and digits.
fn words(s: &str) -> Vec<String> {
    s.split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
        .collect()
}

/// The start of every run of `needle` in `hay`, word for word.
fn find_runs<'a>(hay: &'a [String], needle: &'a [String]) -> impl Iterator<Item = usize> + 'a {
    (0..=hay.len().saturating_sub(needle.len()))
        .filter(move |&i| needle.len() <= hay.len() && hay[i..i + needle.len()] == *needle)
}

/// Why [`Panel::goal_for`] found no goal.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum GoalError {
    /// The explicit goal does not compile against the panel.
    #[error("goal `{}`: {error}", escape(text))]
    Invalid {
        /// The goal text.
        text: String,
        /// Why it does not compile.
        error: PropCompileError,
    },
    /// No goal was given and a task template's phrase is in the
    /// instruction, but the instruction asks for more than the phrase
    /// says: the task's goal would leave that out, so it is not taken.
    #[error(
        "task `{task}` of panel `{}` names part of \"{}\" but not \"{}\"; its goal would leave that out, so no goal is taken from it; give the goal explicitly",
        escape(panel),
        escape(instruction),
        escape(rest)
    )]
    PartialTask {
        /// The panel.
        panel: String,
        /// The instruction.
        instruction: String,
        /// The task whose phrase is in the instruction.
        task: String,
        /// The words its phrases leave.
        rest: String,
    },
    /// No goal was given and task templates with different goals all fit
    /// the instruction.
    #[error("tasks of panel `{}` with different goals all fit \"{}\": {}; give the goal explicitly", escape(panel), escape(instruction), tasks.join("; "))]
    AmbiguousTask {
        /// The panel.
        panel: String,
        /// The instruction.
        instruction: String,
        /// The tasks, each with its goal.
        tasks: Vec<String>,
    },
    /// No goal was given and no task template matches the instruction.
    #[error("no task template of panel `{}` matches \"{}\"; give the goal explicitly (known tasks: {})", escape(panel), escape(instruction), tasks.join(", "))]
    NoTask {
        /// The panel.
        panel: String,
        /// The instruction.
        instruction: String,
        /// The panel's task ids.
        tasks: Vec<String>,
    },
}

/// Why [`Panel::parse_prop`] could not compile a proposition: where in the
/// text (byte span) and what.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum PropCompileError {
    /// The text is not a proposition.
    #[error("{0}")]
    Syntax(PropError),
    /// It parses, but names something the model does not have, or compares
    /// it wrongly.
    #[error("{message} at {}..{}", span.start, span.end)]
    Resolve {
        /// Byte span in the text.
        span: Range<usize>,
        /// What is wrong.
        message: String,
    },
}

impl PropCompileError {
    /// Byte span of the error in the proposition's text.
    pub fn span(&self) -> Range<usize> {
        match self {
            PropCompileError::Syntax(e) => e.span.clone(),
            PropCompileError::Resolve { span, .. } => span.clone(),
        }
    }

    /// What is wrong, without the span.
    pub fn message(&self) -> &str {
        match self {
            PropCompileError::Syntax(e) => &e.message,
            PropCompileError::Resolve { message, .. } => message,
        }
    }
}

/// Why [`Panel::reserved_section`] could not return a section. Each variant
/// carries the located diagnostic to report.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SectionError {
    /// The name is there but its value is not a table (`fsm = 1`).
    #[error("{0}")]
    NotATable(Diagnostic),
    /// The spec file is not valid TOML. A loaded panel's source always
    /// parses, so this does not happen in practice.
    #[error("{0}")]
    Syntax(Diagnostic),
}

impl SectionError {
    /// The located diagnostic.
    pub fn diagnostic(&self) -> &Diagnostic {
        match self {
            SectionError::NotATable(d) | SectionError::Syntax(d) => d,
        }
    }

    /// The located diagnostic, by value.
    pub fn into_diagnostic(self) -> Diagnostic {
        match self {
            SectionError::NotATable(d) | SectionError::Syntax(d) => d,
        }
    }
}

/// Parse a whole spec file, keeping spans; a syntax error becomes a
/// located diagnostic.
fn parse_document(src: &SourceFile) -> Result<Spanned<DeTable<'_>>, Diagnostic> {
    DeTable::parse(src.text()).map_err(|e| {
        src.diag(
            e.span().unwrap_or(0..0),
            format!("TOML syntax: {}", e.message().trim_end()),
        )
    })
}

/// Compile a parsed proposition against a model.
pub fn compile_prop(model: &Model, ast: &PropAst) -> Result<Prop, (Range<usize>, String)> {
    Ok(match ast {
        PropAst::Const(b) => Prop::Const(*b),
        PropAst::Atom(a) => Prop::Atom(
            model
                .resolve_atom(&a.name, a.cmp.as_ref().map(|(op, l)| (*op, l)))
                .map_err(|e| (a.span.clone(), e.0))?,
        ),
        PropAst::Not(p) => Prop::Not(Box::new(compile_prop(model, p)?)),
        PropAst::And(ps) => Prop::And(
            ps.iter()
                .map(|p| compile_prop(model, p))
                .collect::<Result<_, _>>()?,
        ),
        PropAst::Or(ps) => Prop::Or(
            ps.iter()
                .map(|p| compile_prop(model, p))
                .collect::<Result<_, _>>()?,
        ),
        PropAst::Implies(a, b) => Prop::Or(vec![
            Prop::Not(Box::new(compile_prop(model, a)?)),
            compile_prop(model, b)?,
        ]),
        PropAst::Iff(a, b) => {
            let (a, b) = (compile_prop(model, a)?, compile_prop(model, b)?);
            Prop::And(vec![
                Prop::Or(vec![Prop::Not(Box::new(a.clone())), b.clone()]),
                Prop::Or(vec![a, Prop::Not(Box::new(b))]),
            ])
        }
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPanel {
    name: Spanned<String>,
    title: String,
    #[serde(default)]
    description: String,
    confidence_threshold: Spanned<f64>,
    default_snapshot: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawClause {
    id: Spanned<String>,
    document: String,
    section: String,
    text: Spanned<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBand {
    name: Spanned<String>,
    min: f64,
    max: f64,
}

#[derive(Deserialize, Clone)]
#[serde(untagged)]
enum Lit {
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVariable {
    name: Spanned<String>,
    #[serde(rename = "type")]
    ty: Spanned<String>,
    role: Spanned<String>,
    #[serde(default)]
    values: Vec<Spanned<String>>,
    unit: Option<Spanned<String>>,
    range: Option<Spanned<Vec<f64>>>,
    #[serde(default)]
    bands: Vec<Spanned<RawBand>>,
    tolerance: Option<Spanned<f64>>,
    observe: Option<Spanned<String>>,
    word: Option<Spanned<String>>,
    bit: Option<Spanned<u32>>,
    initial: Option<Spanned<Lit>>,
    #[serde(default)]
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawControl {
    id: Spanned<String>,
    kind: Spanned<String>,
    #[serde(default)]
    label: String,
    #[serde(default)]
    positions: Vec<Spanned<String>>,
    unit: Option<Spanned<String>>,
    shows: Option<Spanned<String>>,
    #[serde(default)]
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAtomDecl {
    name: Spanned<String>,
    def: Spanned<String>,
    #[serde(default)]
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCase {
    when: Option<Spanned<String>>,
    #[serde(default)]
    set: BTreeMap<Spanned<String>, Spanned<Lit>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAction {
    id: Option<Spanned<String>>,
    primitive: Spanned<String>,
    control: Option<Spanned<String>>,
    arg: Option<Spanned<String>>,
    set: Option<BTreeMap<Spanned<String>, Spanned<Lit>>>,
    cases: Option<Spanned<Vec<Spanned<RawCase>>>>,
    #[serde(default)]
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRule {
    id: Spanned<String>,
    formula: Spanned<String>,
    clauses: Spanned<Vec<Spanned<String>>>,
    explain: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrounding {
    #[serde(default)]
    keep: Vec<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPhrase {
    says: Option<Spanned<Vec<Spanned<String>>>>,
    goal: Option<Spanned<String>>,
    number: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTask {
    id: Spanned<String>,
    phrases: Vec<String>,
    goal: Spanned<String>,
    #[serde(default)]
    description: String,
}

const SECTIONS: &[&str] = &[
    "panel",
    "clause",
    "variable",
    "control",
    "atom",
    "action",
    "rule",
    "task",
    "phrase",
    "grounding",
    "snapshot",
    "fsm",
    "layout",
];

struct Loader {
    src: SourceFile,
    diags: Vec<Diagnostic>,
}

type Entry<'i> = Spanned<DeValue<'i>>;

impl Loader {
    fn new(src: SourceFile) -> Loader {
        Loader {
            src,
            diags: Vec::new(),
        }
    }

    fn err(&mut self, span: Range<usize>, msg: impl Into<String>) {
        let d = self.src.diag(span, msg);
        self.diags.push(d);
    }

    fn de<T: for<'de> Deserialize<'de>>(&mut self, v: &Entry<'_>, what: &str) -> Option<T> {
        match T::deserialize(ValueDeserializer::from(v.clone())) {
            Ok(t) => Some(t),
            Err(e) => {
                let span = e.span().unwrap_or(v.span());
                self.err(span, format!("in {what}: {}", e.message().trim_end()));
                None
            }
        }
    }

    fn entries<'i>(&mut self, doc: &DeTable<'i>, key: &str) -> Vec<Entry<'i>> {
        match doc.get(key) {
            None => vec![],
            Some(v) => match v.get_ref() {
                DeValue::Array(a) => a.to_vec(),
                _ => {
                    self.err(
                        v.span(),
                        format!("`{key}` must be an array of tables (`[[{key}]]`)"),
                    );
                    vec![]
                }
            },
        }
    }

    fn prop_at(&mut self, model: &Model, text: &Spanned<String>) -> Option<Prop> {
        let base = self.src.string_content_start(&text.span());
        match parse_prop(text.get_ref()) {
            Err(e) => {
                self.err(base + e.span.start..base + e.span.end, e.message);
                None
            }
            Ok(ast) => match compile_prop(model, &ast) {
                Ok(p) => Some(p),
                Err((sp, m)) => {
                    self.err(base + sp.start..base + sp.end, m);
                    None
                }
            },
        }
    }

    fn load(mut self) -> Result<Panel, Draft> {
        let src = self.src.clone();
        let doc = match parse_document(&src) {
            Ok(d) => d.into_inner(),
            Err(d) => {
                self.diags.push(d);
                return Err(Draft {
                    diagnostics: Diagnostics(self.diags),
                    panel: None,
                });
            }
        };
        for (k, v) in doc.iter() {
            if !SECTIONS.contains(&k.get_ref().as_ref()) {
                self.err(
                    k.span(),
                    format!(
                        "unknown section `{}`; expected one of {}",
                        k.get_ref(),
                        SECTIONS.join(", ")
                    ),
                );
                let _ = v;
            }
        }
        // [panel]
        let panel: Option<RawPanel> = match doc.get("panel") {
            Some(v) => self.de(v, "[panel]"),
            None => {
                self.err(
                    0..0,
                    "missing `[panel]` table (name, title, confidence_threshold)",
                );
                None
            }
        };
        let mut default_snapshot = None;
        let (name, title, description, threshold) = match panel {
            Some(p) => {
                default_snapshot = p.default_snapshot;
                let t = *p.confidence_threshold.get_ref();
                if !(0.0..=1.0).contains(&t) {
                    self.err(
                        p.confidence_threshold.span(),
                        format!("confidence_threshold {t} outside [0, 1]"),
                    );
                }
                check_ident(&mut self, &p.name, "panel name");
                (p.name.into_inner(), p.title, p.description, t)
            }
            None => (String::new(), String::new(), String::new(), 1.0),
        };
        let mut model = Model {
            name,
            confidence_threshold: threshold,
            clauses: vec![],
            clause_index: FnvMap::default(),
            vars: vec![],
            var_index: FnvMap::default(),
            controls: vec![],
            control_index: FnvMap::default(),
            actions: vec![],
            action_index: FnvMap::default(),
            symbols: vec![],
            symbol_index: FnvMap::default(),
            derived: vec![],
            derived_names: vec![],
            derived_text: vec![],
            derived_index: FnvMap::default(),
        };
        self.load_clauses(&doc, &mut model);
        self.load_variables(&doc, &mut model);
        self.load_controls(&doc, &mut model);
        let actions = self.raw_actions(&doc, &mut model);
        self.load_atoms(&doc, &mut model);
        self.load_actions(actions, &mut model);
        // What follows refers to the model and drops what fails; with the
        // model intact, a failed spec still gives a draft to check further.
        let model_ok = self.diags.is_empty();
        let rules = self.load_rules(&doc, &model);
        let tasks = self.load_tasks(&doc, &model);
        let phrases = self.load_phrases(&doc, &model);
        let keep = self.load_keep(&doc, &model);
        let snapshots = self.load_snapshots(&doc, &model);
        if let Some(d) = &default_snapshot
            && !snapshots.iter().any(|(n, _)| n == d.get_ref())
        {
            let names: Vec<&str> = snapshots.iter().map(|(n, _)| n.as_str()).collect();
            self.err(
                d.span(),
                format!(
                    "`default_snapshot` names `{}`, which is not a snapshot of this spec; its snapshots: {}",
                    escape(d.get_ref()),
                    if names.is_empty() { "none".to_string() } else { names.join(", ") }
                ),
            );
        }
        let panel = Panel {
            title,
            description,
            model,
            rules,
            tasks,
            phrases,
            keep,
            snapshots,
            default_snapshot: default_snapshot.map(Spanned::into_inner),
            source: self.src,
        };
        if self.diags.is_empty() {
            Ok(panel)
        } else {
            self.diags.sort_by_key(|d| (d.span.start, d.span.end));
            Err(Draft {
                diagnostics: Diagnostics(self.diags),
                panel: model_ok.then(|| Box::new(panel)),
            })
        }
    }

    fn load_clauses(&mut self, doc: &DeTable<'_>, model: &mut Model) {
        for e in self.entries(doc, "clause") {
            let Some(c) = self.de::<RawClause>(&e, "[[clause]]") else {
                continue;
            };
            if !check_printable_id(self, &c.id, "clause id") {
                continue;
            }
            if model.clause_index.contains_key(c.id.get_ref()) {
                self.err(
                    c.id.span(),
                    format!("duplicate clause id `{}`", c.id.get_ref()),
                );
                continue;
            }
            if c.text.get_ref().trim().is_empty() {
                self.err(c.text.span(), "clause text is empty");
            }
            model
                .clause_index
                .insert(c.id.get_ref().clone(), model.clauses.len());
            model.clauses.push(Clause {
                id: c.id.into_inner(),
                document: c.document,
                section: c.section,
                text: c.text.into_inner(),
            });
        }
    }

    fn load_variables(&mut self, doc: &DeTable<'_>, model: &mut Model) {
        for e in self.entries(doc, "variable") {
            let Some(v) = self.de::<RawVariable>(&e, "[[variable]]") else {
                continue;
            };
            if !check_ident(self, &v.name, "variable name") {
                continue;
            }
            if is_reserved(v.name.get_ref()) {
                self.err(
                    v.name.span(),
                    format!("`{}` is reserved for step fields", v.name.get_ref()),
                );
                continue;
            }
            if model.var_index.contains_key(v.name.get_ref()) {
                self.err(
                    v.name.span(),
                    format!("duplicate variable `{}`", v.name.get_ref()),
                );
                continue;
            }
            let role = match Role::parse(v.role.get_ref()) {
                Some(r) => r,
                None => {
                    self.err(
                        v.role.span(),
                        format!(
                            "unknown role `{}`; expected one of {}",
                            v.role.get_ref(),
                            Role::NAMES
                        ),
                    );
                    continue;
                }
            };
            let ty = match v.ty.get_ref().as_str() {
                "bool" => VarType::Bool,
                "enum" => {
                    if v.values.is_empty() {
                        self.err(v.ty.span(), "an enum variable needs `values = [...]`");
                        continue;
                    }
                    let mut seen = HashSet::new();
                    for val in &v.values {
                        if !seen.insert(val.get_ref().clone()) {
                            self.err(val.span(), format!("duplicate value `{}`", val.get_ref()));
                        }
                        check_value_ident(self, val);
                    }
                    VarType::Enum {
                        values: v.values.iter().map(|s| s.get_ref().clone()).collect(),
                    }
                }
                "number" => {
                    let Some(unit) = v.unit.as_ref() else {
                        self.err(v.ty.span(), "a number variable needs a `unit`");
                        continue;
                    };
                    let Some(range) = v.range.as_ref() else {
                        self.err(v.ty.span(), "a number variable needs `range = [min, max]`");
                        continue;
                    };
                    let r = range.get_ref();
                    if r.len() != 2 || !r.iter().all(|x| x.is_finite()) || r[0] > r[1] {
                        self.err(
                            range.span(),
                            "`range` must be [min, max] with finite min <= max",
                        );
                        continue;
                    }
                    let mut bands: Vec<Band> = Vec::new();
                    for b in &v.bands {
                        let rb = b.get_ref();
                        if !(rb.min.is_finite() && rb.max.is_finite() && rb.min <= rb.max) {
                            self.err(b.span(), "band needs finite min <= max");
                        } else if rb.min < r[0] || rb.max > r[1] {
                            self.err(
                                b.span(),
                                format!(
                                    "band `{}` leaves the range [{}, {}]",
                                    rb.name.get_ref(),
                                    r[0],
                                    r[1]
                                ),
                            );
                        }
                        if bands.iter().any(|x| &x.name == rb.name.get_ref()) {
                            self.err(
                                rb.name.span(),
                                format!("duplicate band `{}`", rb.name.get_ref()),
                            );
                        }
                        check_value_ident(self, &rb.name);
                        bands.push(Band {
                            name: rb.name.get_ref().clone(),
                            min: rb.min,
                            max: rb.max,
                        });
                    }
                    let tolerance = v.tolerance.as_ref().map_or(0.0, |t| *t.get_ref());
                    if let Some(t) = &v.tolerance
                        && !(t.get_ref().is_finite() && *t.get_ref() >= 0.0)
                    {
                        self.err(t.span(), "tolerance must be finite and >= 0");
                    }
                    VarType::Number {
                        unit: unit.get_ref().clone(),
                        min: r[0],
                        max: r[1],
                        bands,
                        tolerance,
                    }
                }
                other => {
                    self.err(
                        v.ty.span(),
                        format!("unknown type `{other}`; expected bool, enum or number"),
                    );
                    continue;
                }
            };
            let default_obs = match ty {
                VarType::Bool => "bit",
                VarType::Enum { .. } => "state",
                VarType::Number { .. } => "reading",
            };
            let obs_name = v
                .observe
                .as_ref()
                .map_or(default_obs, |o| o.get_ref().as_str())
                .to_string();
            let obs_span = v.observe.as_ref().map_or(v.name.span(), |o| o.span());
            let observe = match obs_name.as_str() {
                "none" => {
                    let Some(init) = &v.initial else {
                        self.err(
                            obs_span,
                            "a variable with `observe = \"none\"` needs an `initial` value",
                        );
                        continue;
                    };
                    match lit_value(&ty, init.get_ref()) {
                        Ok(val) => Observe::None { initial: val },
                        Err(m) => {
                            self.err(init.span(), m);
                            continue;
                        }
                    }
                }
                "bit" | "state" | "reading" if obs_name != default_obs => {
                    self.err(
                        obs_span,
                        format!(
                            "a {} variable is observed as `{default_obs}`, not `{obs_name}`",
                            v.ty.get_ref()
                        ),
                    );
                    continue;
                }
                "bit" => Observe::Bit,
                "state" => Observe::State,
                "reading" => Observe::Reading,
                "word" => {
                    if !matches!(ty, VarType::Bool) {
                        self.err(obs_span, "only bool variables are read from word bits");
                        continue;
                    }
                    match (&v.word, &v.bit) {
                        (Some(w), Some(b)) if *b.get_ref() < 64 => Observe::WordBit {
                            word: w.get_ref().clone(),
                            bit: *b.get_ref(),
                        },
                        (Some(_), Some(b)) => {
                            self.err(b.span(), "bit must be in 0..64");
                            continue;
                        }
                        _ => {
                            self.err(obs_span, "`observe = \"word\"` needs `word` and `bit`");
                            continue;
                        }
                    }
                }
                other => {
                    self.err(
                        obs_span,
                        format!(
                            "unknown observe `{other}`; expected reading, bit, state, word or none"
                        ),
                    );
                    continue;
                }
            };
            if v.initial.is_some() && !matches!(observe, Observe::None { .. }) {
                self.err(v.initial.as_ref().map_or(0..0, |i| i.span()), "`initial` is only for `observe = \"none\"`; observed variables start from the snapshot");
            }
            let id = VarId::from_index(model.vars.len());
            model.var_index.insert(v.name.get_ref().clone(), id);
            model.vars.push(Variable {
                name: v.name.into_inner(),
                ty,
                role,
                observe,
                description: v.description,
            });
        }
    }

    fn load_controls(&mut self, doc: &DeTable<'_>, model: &mut Model) {
        for e in self.entries(doc, "control") {
            let Some(c) = self.de::<RawControl>(&e, "[[control]]") else {
                continue;
            };
            if !check_ident(self, &c.id, "control id") {
                continue;
            }
            if model.control_index.contains_key(c.id.get_ref()) {
                self.err(
                    c.id.span(),
                    format!("duplicate control `{}`", c.id.get_ref()),
                );
                continue;
            }
            let Some(kind) = ControlKind::parse(c.kind.get_ref()) else {
                self.err(
                    c.kind.span(),
                    format!("unknown control kind `{}`; expected button, selector, toggle, knob, indicator or display", c.kind.get_ref()),
                );
                continue;
            };
            let needs_positions = matches!(kind, ControlKind::Selector | ControlKind::Toggle);
            if needs_positions && c.positions.len() < 2 {
                self.err(
                    c.kind.span(),
                    format!("a {} needs at least two `positions`", kind.name()),
                );
            }
            if !needs_positions && !c.positions.is_empty() {
                self.err(
                    c.positions[0].span(),
                    format!("a {} has no positions", kind.name()),
                );
            }
            for p in &c.positions {
                check_value_ident(self, p);
            }
            if kind == ControlKind::Knob && c.unit.is_none() {
                self.err(c.kind.span(), "a knob needs the `unit` of its set-point");
            }
            let shows = match &c.shows {
                None => {
                    if matches!(kind, ControlKind::Indicator | ControlKind::Display) {
                        self.err(
                            c.kind.span(),
                            format!("an {} needs `shows = \"VARIABLE\"`", kind.name()),
                        );
                    }
                    None
                }
                Some(s) => match model.var_id(s.get_ref()) {
                    Some(v) => Some(v),
                    None => {
                        self.err(s.span(), format!("unknown variable `{}`", s.get_ref()));
                        None
                    }
                },
            };
            let id = ControlId::from_index(model.controls.len());
            model.control_index.insert(c.id.get_ref().clone(), id);
            for p in &c.positions {
                intern(model, p.get_ref());
            }
            if matches!(kind, ControlKind::Button | ControlKind::Toggle) {
                for verb in ["press", "release", "toggle"] {
                    intern(model, verb);
                }
            }
            model.controls.push(Control {
                id: c.id.into_inner(),
                kind,
                label: c.label,
                positions: c.positions.into_iter().map(|p| p.into_inner()).collect(),
                unit: c.unit.map(|u| u.into_inner()),
                shows,
                description: c.description,
            });
        }
    }

    fn load_atoms(&mut self, doc: &DeTable<'_>, model: &mut Model) {
        for e in self.entries(doc, "atom") {
            let Some(a) = self.de::<RawAtomDecl>(&e, "[[atom]]") else {
                continue;
            };
            if !check_ident(self, &a.name, "atom name") {
                continue;
            }
            let n = a.name.get_ref();
            if model.var_index.contains_key(n)
                || model.derived_index.contains_key(n)
                || is_reserved(n)
            {
                self.err(
                    a.name.span(),
                    format!("atom name `{n}` is already a variable, atom or step field"),
                );
                continue;
            }
            // A derived atom may mention variables, controls, step fields and
            // derived atoms declared above it (so definitions cannot cycle).
            let Some(p) = self.prop_at(model, &a.def) else {
                continue;
            };
            let id = DerivedId::from_index(model.derived.len());
            model.derived_index.insert(n.clone(), id);
            model.derived_names.push(n.clone());
            model.derived_text.push(a.def.into_inner());
            model.derived.push(p);
            let _ = a.description;
        }
    }

    fn effects(
        &mut self,
        model: &Model,
        set: &BTreeMap<Spanned<String>, Spanned<Lit>>,
        prim: PrimitiveKind,
        control: Option<ControlId>,
    ) -> Vec<(VarId, Effect)> {
        let mut out = Vec::new();
        for (k, v) in set {
            let Some(var) = model.var_id(k.get_ref()) else {
                self.err(k.span(), format!("unknown variable `{}`", k.get_ref()));
                continue;
            };
            let ty = &model.var(var).ty;
            if let Lit::Str(s) = v.get_ref()
                && s == "$arg"
            {
                let ok = match (ty, prim) {
                    (VarType::Number { .. }, PrimitiveKind::SetPoint | PrimitiveKind::Wait) => true,
                    (
                        VarType::Enum { values },
                        PrimitiveKind::Selector | PrimitiveKind::ModeSwitch,
                    ) => match control.map(|c| &model.control(c).positions) {
                        Some(ps) => {
                            let missing: Vec<&String> =
                                ps.iter().filter(|p| !values.contains(p)).collect();
                            if !missing.is_empty() {
                                self.err(v.span(), format!(
                                        "`$arg` takes the control's positions, but {} {} not values of `{}`",
                                        missing.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", "),
                                        if missing.len() == 1 { "is" } else { "are" },
                                        k.get_ref()
                                    ));
                            }
                            true
                        }
                        None => false,
                    },
                    _ => false,
                };
                if !ok {
                    self.err(
                        v.span(),
                        format!(
                            "`$arg` of a {prim} step cannot be assigned to `{}`",
                            k.get_ref()
                        ),
                    );
                    continue;
                }
                out.push((var, Effect::Arg));
                continue;
            }
            match lit_value(ty, v.get_ref()) {
                Ok(val) => out.push((var, Effect::Const(val))),
                Err(m) => self.err(v.span(), format!("`{}`: {m}", k.get_ref())),
            }
        }
        out
    }

    /// Parse the actions and intern their arguments, so that derived atoms
    /// and guards may compare `arg == NAME` for any name an action takes.
    fn raw_actions(
        &mut self,
        doc: &DeTable<'_>,
        model: &mut Model,
    ) -> Vec<(Range<usize>, RawAction)> {
        let raws: Vec<(Range<usize>, RawAction)> = self
            .entries(doc, "action")
            .iter()
            .filter_map(|e| self.de::<RawAction>(e, "[[action]]").map(|a| (e.span(), a)))
            .collect();
        for (_, a) in &raws {
            if let Some(arg) = &a.arg {
                intern(model, arg.get_ref());
            }
        }
        raws
    }

    fn load_actions(&mut self, raws: Vec<(Range<usize>, RawAction)>, model: &mut Model) {
        for (span, a) in raws {
            let Some(prim) = PrimitiveKind::from_name(a.primitive.get_ref()) else {
                self.err(
                    a.primitive.span(),
                    format!(
                        "unknown primitive `{}`; expected one of {}",
                        a.primitive.get_ref(),
                        PrimitiveKind::ALL.map(|p| p.name()).join(", ")
                    ),
                );
                continue;
            };
            let control = match (&a.control, prim) {
                (None, PrimitiveKind::Wait) => None,
                (Some(c), PrimitiveKind::Wait) => {
                    self.err(c.span(), "`wait` acts on no control");
                    continue;
                }
                (None, _) => {
                    self.err(
                        a.primitive.span(),
                        format!("a `{prim}` action needs a `control`"),
                    );
                    continue;
                }
                (Some(c), _) => match model.control_id(c.get_ref()) {
                    None => {
                        self.err(c.span(), format!("unknown control `{}`", c.get_ref()));
                        continue;
                    }
                    Some(id) => {
                        let kind = model.control(id).kind;
                        if !kind.primitives().contains(&prim) {
                            self.err(
                                c.span(),
                                format!("`{prim}` cannot act on {} `{}`", kind.name(), c.get_ref()),
                            );
                            continue;
                        }
                        Some(id)
                    }
                },
            };
            let arg = match &a.arg {
                None => {
                    if prim == PrimitiveKind::SafetyCheck {
                        self.err(a.primitive.span(), "a `safety_check` action names the condition it confirms: `arg = \"NAME\"`");
                        continue;
                    }
                    None
                }
                Some(s) => {
                    let valid = match (prim, control) {
                        (PrimitiveKind::Selector | PrimitiveKind::ModeSwitch, Some(c)) => {
                            model.control(c).positions.iter().any(|p| p == s.get_ref())
                        }
                        (PrimitiveKind::ControlTrigger, Some(c)) => match model.control(c).kind {
                            ControlKind::Toggle => s.get_ref() == "toggle",
                            _ => s.get_ref() == "press" || s.get_ref() == "release",
                        },
                        (PrimitiveKind::SafetyCheck, _) => check_value_ident(self, s),
                        _ => {
                            self.err(s.span(), format!("a `{prim}` action takes no named `arg`"));
                            continue;
                        }
                    };
                    if !valid {
                        self.err(
                            s.span(),
                            format!(
                                "`{}` is not a valid parameter of this control for `{prim}`",
                                s.get_ref()
                            ),
                        );
                        continue;
                    }
                    model.symbol_id(s.get_ref())
                }
            };
            let cases = match (a.set, a.cases) {
                (Some(set), None) => {
                    vec![Case {
                        when: None,
                        when_text: None,
                        set: self.effects(model, &set, prim, control),
                    }]
                }
                (None, Some(cases)) => {
                    let n = cases.get_ref().len();
                    if n == 0 {
                        self.err(cases.span(), "`cases` is empty");
                    }
                    let mut out = Vec::new();
                    for (i, c) in cases.get_ref().iter().enumerate() {
                        let c = c.get_ref();
                        let when = match &c.when {
                            Some(w) => {
                                if i + 1 == n {
                                    self.err(w.span(), "the last case must have no `when`: it is the default, so the model says what happens otherwise (use `set = {}` for no change)");
                                }
                                self.prop_at(model, w)
                            }
                            None => {
                                if i + 1 != n {
                                    self.err(cases.span(), format!("case {} has no `when`, so the cases after it can never apply", i + 1));
                                }
                                None
                            }
                        };
                        let set = self.effects(model, &c.set, prim, control);
                        out.push(Case {
                            when,
                            when_text: c.when.as_ref().map(|w| w.get_ref().clone()),
                            set,
                        });
                    }
                    out
                }
                (Some(_), Some(c)) => {
                    self.err(c.span(), "give either `set` or `cases`, not both");
                    continue;
                }
                (None, None) => {
                    self.err(a.primitive.span(), "an action needs `set = {...}` or `cases = [...]` (use `set = {}` for a step that changes nothing)");
                    continue;
                }
            };
            let key = (prim, control, arg);
            if let Some(&prev) = model.action_index.get(&key) {
                self.err(
                    span,
                    format!(
                        "duplicate action: `{}` already gives this step its semantics",
                        model.action(prev).id
                    ),
                );
                continue;
            }
            if let Some(id) = &a.id
                && !check_printable_id(self, id, "action id")
            {
                continue;
            }
            let id_span = a.id.as_ref().map_or(span.clone(), |i| i.span());
            let id = ActionId::from_index(model.actions.len());
            let name = a.id.map(|s| s.into_inner()).unwrap_or_else(|| {
                let c = control.map_or("", |c| model.control(c).id.as_str());
                match arg {
                    Some(s) => format!("{prim}:{c}:{}", model.symbol(s)),
                    None => format!("{prim}:{c}"),
                }
            });
            if model.actions.iter().any(|x| x.id == name) {
                self.err(
                    id_span,
                    format!("duplicate action id `{name}` (ids are unique; an action without `id` is named `primitive:control:arg`)"),
                );
                continue;
            }
            model.action_index.insert(key, id);
            model.actions.push(Action {
                id: name,
                primitive: prim,
                control,
                arg,
                cases,
                description: a.description,
            });
        }
    }

    fn load_rules(&mut self, doc: &DeTable<'_>, model: &Model) -> Vec<RuleSpec> {
        let mut out: Vec<RuleSpec> = Vec::new();
        for e in self.entries(doc, "rule") {
            let Some(r) = self.de::<RawRule>(&e, "[[rule]]") else {
                continue;
            };
            if !check_printable_id(self, &r.id, "rule id") {
                continue;
            }
            if out.iter().any(|x| &x.id == r.id.get_ref()) {
                self.err(
                    r.id.span(),
                    format!("duplicate rule id `{}`", r.id.get_ref()),
                );
                continue;
            }
            if r.clauses.get_ref().is_empty() {
                self.err(r.clauses.span(), "a rule must cite at least one clause");
            }
            for c in r.clauses.get_ref() {
                if model.clause(c.get_ref()).is_none() {
                    self.err(c.span(), format!("unknown clause id `{}`", c.get_ref()));
                }
            }
            if r.formula.get_ref().trim().is_empty() {
                self.err(r.formula.span(), "empty formula");
            }
            out.push(RuleSpec {
                id: r.id.get_ref().clone(),
                formula_offset: self.src.string_content_start(&r.formula.span()),
                formula: r.formula.into_inner(),
                clauses: r
                    .clauses
                    .into_inner()
                    .into_iter()
                    .map(|c| c.into_inner())
                    .collect(),
                explain: r.explain,
            });
        }
        out
    }

    fn load_tasks(&mut self, doc: &DeTable<'_>, model: &Model) -> Vec<Task> {
        let mut out: Vec<Task> = Vec::new();
        for e in self.entries(doc, "task") {
            let Some(t) = self.de::<RawTask>(&e, "[[task]]") else {
                continue;
            };
            if !check_printable_id(self, &t.id, "task id") {
                continue;
            }
            if out.iter().any(|x| &x.id == t.id.get_ref()) {
                self.err(
                    t.id.span(),
                    format!("duplicate task id `{}`", t.id.get_ref()),
                );
                continue;
            }
            let Some(goal) = self.prop_at(model, &t.goal) else {
                continue;
            };
            out.push(Task {
                id: t.id.into_inner(),
                phrases: t.phrases,
                goal,
                goal_text: t.goal.into_inner(),
                description: t.description,
            });
        }
        out
    }

    fn load_keep(&mut self, doc: &DeTable<'_>, model: &Model) -> Vec<(String, Prop)> {
        let Some(v) = doc.get("grounding") else {
            return Vec::new();
        };
        let Some(g) = self.de::<RawGrounding>(v, "[grounding]") else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for k in g.keep {
            if let Some(p) = self.prop_at(model, &k) {
                out.push((k.into_inner(), p));
            }
        }
        out
    }

    fn load_phrases(&mut self, doc: &DeTable<'_>, model: &Model) -> Vec<crate::lexicon::Phrase> {
        use crate::lexicon::{Phrase, conjunct_texts, phrase_stems};
        let mut out = Vec::new();
        for e in self.entries(doc, "phrase") {
            let Some(p) = self.de::<RawPhrase>(&e, "[[phrase]]") else {
                continue;
            };
            let offset = e.span().start;
            let mut ok = true;
            let mut stems = Vec::new();
            let says: Vec<Spanned<String>> =
                p.says.clone().map(Spanned::into_inner).unwrap_or_default();
            for s in &says {
                let st = phrase_stems(s.get_ref());
                if st.is_empty() {
                    self.err(s.span(), "a phrase needs at least one word");
                    ok = false;
                }
                stems.push(st);
            }
            let number = match &p.number {
                None => None,
                Some(n) => match model.var_id(n.get_ref()) {
                    Some(v) if matches!(model.var(v).ty, VarType::Number { .. }) => Some(v),
                    Some(_) => {
                        self.err(
                            n.span(),
                            format!(
                                "`number` names `{}`, which is not a numeric variable",
                                escape(n.get_ref())
                            ),
                        );
                        ok = false;
                        None
                    }
                    None => {
                        self.err(
                            n.span(),
                            format!(
                                "`number` names `{}`, which is not a variable of this panel",
                                escape(n.get_ref())
                            ),
                        );
                        ok = false;
                        None
                    }
                },
            };
            if says.is_empty() && number.is_none() {
                self.err(
                    p.says.as_ref().map_or(e.span(), |s| s.span()),
                    "a phrase needs `says` (only an entry with `number` may match a number alone)",
                );
                ok = false;
            }
            let mut goal = Vec::new();
            match &p.goal {
                None if number.is_none() => {
                    self.err(e.span(), "a phrase needs a `goal`, a `number`, or both");
                    ok = false;
                }
                None => {}
                Some(g) => {
                    let base = self.src.string_content_start(&g.span());
                    for c in conjunct_texts(g.get_ref()) {
                        let at = g.get_ref().find(c.as_str()).unwrap_or(0);
                        match parse_prop(&c) {
                            Err(er) => {
                                self.err(
                                    base + at + er.span.start..base + at + er.span.end,
                                    er.message,
                                );
                                ok = false;
                            }
                            Ok(ast) => match compile_prop(model, &ast) {
                                Ok(prop) => goal.push((c, prop)),
                                Err((s, m)) => {
                                    self.err(base + at + s.start..base + at + s.end, m);
                                    ok = false;
                                }
                            },
                        }
                    }
                    if goal.is_empty() && ok {
                        self.err(g.span(), "a phrase's goal needs at least one conjunct");
                        ok = false;
                    }
                }
            }
            if ok {
                out.push(Phrase {
                    says: says.into_iter().map(Spanned::into_inner).collect(),
                    stems,
                    goal,
                    number,
                    offset,
                });
            }
        }
        out
    }

    fn load_snapshots(&mut self, doc: &DeTable<'_>, model: &Model) -> Vec<(String, Snapshot)> {
        let mut out = Vec::new();
        let Some(v) = doc.get("snapshot") else {
            return out;
        };
        let DeValue::Table(t) = v.get_ref() else {
            self.err(
                v.span(),
                "`snapshot` must be a table of named snapshots (`[snapshot.NAME]`)",
            );
            return out;
        };
        for (k, v) in t.iter() {
            let name: &Cow<'_, str> = k.get_ref();
            if !is_snapshot_name(name) {
                self.err(
                    k.span(),
                    format!(
                        "snapshot name `{}` must match [A-Za-z0-9_-]+ (it is what `--state` takes)",
                        escape(name)
                    ),
                );
                continue;
            }
            let what = format!("[snapshot.{name}]");
            let Some(s) = self.de::<Snapshot>(v, &what) else {
                continue;
            };
            match model.abstract_snapshot(&s) {
                Ok(_) => out.push((name.to_string(), s)),
                Err(errs) => {
                    for m in errs.0 {
                        self.err(v.span(), format!("{what}: {m}"));
                    }
                }
            }
        }
        out
    }
}

fn intern(model: &mut Model, s: &str) -> SymbolId {
    if let Some(&id) = model.symbol_index.get(s) {
        return id;
    }
    let id = SymbolId::from_index(model.symbols.len());
    model.symbols.push(s.to_string());
    model.symbol_index.insert(s.to_string(), id);
    id
}

fn is_reserved(s: &str) -> bool {
    matches!(
        s,
        "prim" | "ctl" | "arg" | "stepped" | "true" | "false" | "last" | "end"
    )
}

fn check_ident(l: &mut Loader, s: &Spanned<String>, what: &str) -> bool {
    let v = s.get_ref();
    let mut cs = v.chars();
    let ok = matches!(cs.next(), Some(c) if c.is_ascii_lowercase() || c == '_')
        && cs.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
    if !ok {
        l.err(
            s.span(),
            format!("{what} `{v}` must match [a-z_][a-z0-9_]*"),
        );
    }
    ok
}

/// Ids that are printed (clauses, rules, actions, tasks) are free text but
/// non-empty, without surrounding spaces, and printable: no control or
/// bidirectional character ([`crate::text::needs_escape`]), which printed
/// raw would forge or reorder output lines.
fn check_printable_id(l: &mut Loader, s: &Spanned<String>, what: &str) -> bool {
    let v = s.get_ref();
    let msg = if let Some(c) = v.chars().find(|&c| needs_escape(c)) {
        format!(
            "{what} `{}` contains the control or bidirectional character U+{:04X}; ids must be printable",
            escape(v),
            c as u32
        )
    } else if v.trim().is_empty() {
        format!("{what} is empty")
    } else if v.trim() != v {
        format!("{what} `{v}` has leading or trailing spaces")
    } else {
        return true;
    };
    l.err(s.span(), msg);
    false
}

/// A snapshot name: what `--state NAME` takes, never mistaken for a path.
fn is_snapshot_name(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

fn check_value_ident(l: &mut Loader, s: &Spanned<String>) -> bool {
    let v = s.get_ref();
    let mut cs = v.chars();
    let ok = matches!(cs.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && cs.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ok {
        l.err(
            s.span(),
            format!("name `{v}` must match [A-Za-z_][A-Za-z0-9_]*"),
        );
    }
    ok
}

fn lit_value(ty: &VarType, lit: &Lit) -> Result<Value, String> {
    match (ty, lit) {
        (VarType::Bool, Lit::Bool(b)) => Ok(Value::Bool(*b)),
        (VarType::Enum { values }, Lit::Str(s)) => values
            .iter()
            .position(|v| v == s)
            .map(|i| Value::Enum(i as u16))
            .ok_or_else(|| format!("`{s}` is not one of {}", values.join(", "))),
        (VarType::Number { min, max, unit, .. }, Lit::Int(_) | Lit::Float(_)) => {
            let x = if let Lit::Int(i) = lit {
                *i as f64
            } else if let Lit::Float(f) = lit {
                *f
            } else {
                f64::NAN
            };
            if !x.is_finite() || x < *min || x > *max {
                Err(format!("{x} {unit} is outside the range [{min}, {max}]"))
            } else {
                Ok(Value::num(x))
            }
        }
        (VarType::Bool, _) => Err("expected true or false".into()),
        (VarType::Enum { values }, _) => {
            Err(format!("expected a string, one of {}", values.join(", ")))
        }
        (VarType::Number { .. }, _) => Err("expected a number".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "[panel]\nname = \"p\"\ntitle = \"P\"\nconfidence_threshold = 0.9\n";

    /// A panel spec with `top` (top-level keys) before `[panel]` and `rest`
    /// after it.
    fn spec(top: &str, rest: &str) -> Panel {
        let text = format!("{top}{HEAD}{rest}");
        Panel::from_toml("p.toml", &text).unwrap_or_else(|e| panic!("{e}"))
    }

    fn panel(rest: &str) -> Panel {
        spec("", rest)
    }

    #[test]
    fn reserved_section_present() {
        let p = panel("\n[fsm]\ninitial = \"x\"\n\n[[fsm.mode]]\nid = \"m\"\n");
        let text = p.source().text();
        let s = p.reserved_section("fsm").unwrap().unwrap();
        assert_eq!(&text[s.span()], "[fsm]");
        assert_eq!(p.source().line_col(s.span().start), (6, 1));
        assert!(std::ptr::eq(s.source(), p.source()));
        let keys: Vec<&str> = s
            .table()
            .iter()
            .map(|(k, _)| k.get_ref().as_ref())
            .collect();
        assert_eq!(keys, ["initial", "mode"]);
        let (k, v) = s.table().iter().next().unwrap();
        assert_eq!(&text[k.span()], "initial");
        assert_eq!(&text[v.span()], "\"x\"");
        let initial = Spanned::<String>::deserialize(ValueDeserializer::from(v.clone())).unwrap();
        assert_eq!(initial.get_ref(), "x");
        assert_eq!(p.source().line_col(initial.span().start), (7, 11));
        // The other reserved section is independent.
        assert!(p.reserved_section("layout").unwrap().is_none());
    }

    #[test]
    fn reserved_section_without_header_is_located_at_its_first_mention() {
        let p = spec("fsm.initial = \"x\"\n", "");
        let s = p.reserved_section("fsm").unwrap().unwrap();
        assert_eq!(p.source().line_col(s.span().start), (1, 1));
        assert_eq!(&p.source().text()[s.span()], "fsm");
        assert!(s.table().get("initial").is_some());

        let p = panel("\n[[layout.controls]]\nx = 1\n");
        let s = p.reserved_section("layout").unwrap().unwrap();
        assert_eq!(p.source().line_col(s.span().start), (6, 3));
        assert!(matches!(
            s.table().get("controls").map(|v| v.get_ref()),
            Some(DeValue::Array(_))
        ));
    }

    #[test]
    fn reserved_section_absent() {
        let p = panel("");
        assert!(p.reserved_section("fsm").unwrap().is_none());
        assert!(p.reserved_section("layout").unwrap().is_none());
        // Required, its absence is a diagnostic at the start of the file.
        let e = p
            .required_section("fsm", "the automaton needs it")
            .unwrap_err();
        assert_eq!(
            e.message,
            "the panel spec has no `[fsm]` section: the automaton needs it"
        );
        assert_eq!((e.line, e.column), (1, 1));
    }

    #[test]
    fn reserved_section_that_is_not_a_table() {
        let p = spec("fsm = 1\nlayout = [1, 2]\n", "");
        let e = p.reserved_section("fsm").unwrap_err();
        assert!(matches!(e, SectionError::NotATable(_)), "{e:?}");
        assert_eq!(e.to_string(), "p.toml:1:7: `fsm` must be a table (`[fsm]`)");
        assert_eq!(e.diagnostic().span, 6..7);
        let d = p.reserved_section("layout").unwrap_err().into_diagnostic();
        assert_eq!((d.line, d.column), (2, 10));
        assert_eq!(d.message, "`layout` must be a table (`[layout]`)");

        // An array of tables is not a table either.
        let p = panel("[[fsm]]\nx = 1\n");
        let d = p.reserved_section("fsm").unwrap_err().into_diagnostic();
        assert_eq!((d.line, d.column), (5, 1));
    }

    #[test]
    fn phrases_and_keep_are_validated_with_locations() {
        let vars = "[[variable]]\nname = \"on\"\ntype = \"bool\"\nrole = \"lamp\"\n\n[[variable]]\nname = \"v\"\ntype = \"number\"\nunit = \"Hz\"\nrange = [0.0, 10.0]\nrole = \"setpoint\"\n";
        let ok = panel(&format!(
            "{vars}[[phrase]]\nsays = [\"switch on\", \"light\"]\ngoal = \"on & v >= 1 Hz\"\n\n[[phrase]]\nnumber = \"v\"\n\n[grounding]\nkeep = [\"on\"]\n"
        ));
        assert_eq!(ok.phrases.len(), 2);
        assert_eq!(ok.phrases[0].stems, [vec!["switch", "on"], vec!["light"]]);
        assert_eq!(ok.phrases[0].goal.len(), 2);
        assert_eq!(ok.phrases[0].goal[1].0, "v >= 1 Hz");
        assert!(ok.phrases[1].number.is_some() && ok.phrases[1].goal.is_empty());
        assert_eq!(ok.keep.len(), 1);
        let bad = |rest: &str| -> String {
            let text = format!("{HEAD}{vars}{rest}");
            Panel::from_toml("p.toml", &text).unwrap_err().to_string()
        };
        let e = bad("[[phrase]]\nsays = [\"x\"]\ngoal = \"on & nope\"\n");
        assert!(e.starts_with("p.toml:18:14:") && e.contains("nope"), "{e}");
        let e = bad("[[phrase]]\nsays = [\"x\"]\nnumber = \"on\"\n");
        assert!(e.contains("not a numeric variable"), "{e}");
        let e = bad("[[phrase]]\nsays = [\"x\"]\nnumber = \"w\"\n");
        assert!(e.contains("not a variable of this panel"), "{e}");
        let e = bad("[[phrase]]\nsays = [\"x\"]\n");
        assert!(e.contains("needs a `goal`, a `number`, or both"), "{e}");
        let e = bad("[[phrase]]\ngoal = \"on\"\n");
        assert!(e.contains("a phrase needs `says`"), "{e}");
        let e = bad("[[phrase]]\nsays = [\"the\"]\ngoal = \"on\"\n");
        assert!(e.contains("at least one word"), "{e}");
        let e = bad("[[phrase]]\nsays = [\"x\"]\ngoal = \"on\"\nwords = 1\n");
        assert!(e.contains("unknown field `words`"), "{e}");
        let e = bad("[grounding]\nkeep = [\"missing\"]\n");
        assert!(e.contains("missing"), "{e}");
    }

    #[test]
    fn snapshot_tables_follow_the_input_rule() {
        let bad = |rest: &str| -> String {
            let text = format!(
                "{HEAD}[[variable]]\nname = \"on\"\ntype = \"bool\"\nrole = \"lamp\"\n{rest}"
            );
            Panel::from_toml("p.toml", &text).unwrap_err().to_string()
        };
        // TOML itself refuses a repeated key, with its location.
        let e = bad("[snapshot.s]\nbits = { on = true, on = false }\n");
        assert!(
            e.starts_with("p.toml:10:21:") && e.contains("duplicate key"),
            "{e}"
        );
        let e = bad("[snapshot.s]\nbits = { on = { value = true, confidnce = 0.2 } }\n");
        assert!(e.contains("`bits.on`: unknown key `confidnce`"), "{e}");
        let e = bad("[snapshot.s]\nbits = { on = { value = true } }\n");
        assert!(e.contains("needs `confidence`"), "{e}");
        let e = bad("[snapshot.s]\nbits = { on = [true] }\n");
        assert!(e.contains("`bits.on`: expected true or false"), "{e}");
        let e = bad("[snapshot.\"a b\"]\nbits = { on = true }\n");
        assert!(e.contains("snapshot name `a b` must match"), "{e}");
        let e = bad("[snapshot.s]\nbits = { on = { value = true, confidence = nan } }\n");
        assert!(e.contains("confidence NaN outside [0, 1]"), "{e}");
        // A BOM before the spec is ignored; locations count after it.
        let p = Panel::from_toml("p.toml", &format!("\u{feff}{HEAD}")).unwrap();
        assert_eq!(p.name(), "p");
        let e = Panel::from_toml("p.toml", &format!("\u{feff}{HEAD}x = 1\n")).unwrap_err();
        assert_eq!((e.0[0].line, e.0[0].column), (5, 1), "{e}");
    }

    #[test]
    fn reserved_section_of_unparsable_source_is_a_diagnostic() {
        let mut p = panel("");
        p.source = SourceFile::new("p.toml", "a = 1\n[fsm\n");
        let e = p.reserved_section("fsm").unwrap_err();
        assert!(matches!(e, SectionError::Syntax(_)), "{e:?}");
        let d = e.into_diagnostic();
        assert_eq!(d.line, 2);
        assert!(d.message.starts_with("TOML syntax: "), "{}", d.message);
    }
}
