//! The `[fsm]` section of a panel spec: its TOML shape.
//!
//! This module only reads the section (every entry deserialized on its own,
//! so one bad entry does not hide the others); [`crate::compile`] resolves
//! names and validates the table. The format is documented on the crate
//! ([`crate`], "The `[fsm]` section").

use std::ops::Range;

use panelshield_ir::{Diagnostic, Panel, SourceFile};
use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use toml::Spanned;
use toml::de::{DeValue, ValueDeserializer};

/// Collects located diagnostics of one file.
pub(crate) struct Diags<'s> {
    pub(crate) src: &'s SourceFile,
    pub(crate) list: Vec<Diagnostic>,
}

impl<'s> Diags<'s> {
    pub(crate) fn new(src: &'s SourceFile) -> Diags<'s> {
        Diags {
            src,
            list: Vec::new(),
        }
    }

    pub(crate) fn err(&mut self, span: Range<usize>, msg: impl Into<String>) {
        let d = self.src.diag(span, msg);
        self.list.push(d);
    }

    pub(crate) fn line(&self, span: &Range<usize>) -> usize {
        self.src.line_col(span.start).0
    }
}

/// A string or an array of strings (`from = "FWD"` or `from = ["FWD", "REV"]`).
#[derive(Debug)]
pub(crate) enum OneOrMany {
    One(String),
    Many(Vec<Spanned<String>>),
}

impl<'de> Deserialize<'de> for OneOrMany {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = OneOrMany;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a string or an array of strings")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(s.to_string()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<OneOrMany, A::Error> {
                let mut out = Vec::new();
                while let Some(x) = seq.next_element::<Spanned<String>>()? {
                    out.push(x);
                }
                Ok(OneOrMany::Many(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// The items of a [`OneOrMany`], each with its span.
pub(crate) fn items(v: &Spanned<OneOrMany>) -> Vec<(Range<usize>, &str)> {
    match v.get_ref() {
        OneOrMany::One(s) => vec![(v.span(), s.as_str())],
        OneOrMany::Many(xs) => xs
            .iter()
            .map(|x| (x.span(), x.get_ref().as_str()))
            .collect(),
    }
}

pub(crate) type Names = Spanned<Vec<Spanned<String>>>;

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAction {
    pub id: Spanned<String>,
    pub primitive: Option<Spanned<String>>,
    pub control: Option<Spanned<String>>,
    pub arg: Option<Spanned<String>>,
    #[serde(default)]
    #[allow(dead_code)]
    pub description: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMode {
    pub variable: Spanned<String>,
    pub id: Spanned<String>,
    pub clauses: Names,
    #[serde(default)]
    pub explain: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTransition {
    pub id: Spanned<String>,
    pub variable: Spanned<String>,
    pub from: Spanned<OneOrMany>,
    pub to: Spanned<String>,
    pub by: Names,
    pub when: Option<Spanned<String>>,
    pub clauses: Names,
    #[serde(default)]
    pub explain: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawVia {
    pub id: Spanned<String>,
    pub variable: Spanned<String>,
    pub from: Spanned<String>,
    pub to: Spanned<String>,
    pub via: Spanned<String>,
    pub clauses: Names,
    #[serde(default)]
    pub explain: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawForbid {
    pub id: Spanned<String>,
    pub actions: Names,
    #[serde(rename = "in")]
    pub in_: Option<Spanned<String>>,
    pub unless: Option<Spanned<String>>,
    pub clauses: Names,
    #[serde(default)]
    pub explain: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGuard {
    pub id: Spanned<String>,
    pub actions: Names,
    pub interlock: Option<Spanned<String>>,
    pub permissive: Option<Spanned<String>>,
    pub clauses: Names,
    #[serde(default)]
    pub explain: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFault {
    pub id: Spanned<String>,
    pub state: Spanned<String>,
    pub reset: Names,
    pub cleared: Option<Spanned<String>>,
    pub clauses: Names,
    #[serde(default)]
    pub explain: String,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawUnreachable {
    pub id: Spanned<String>,
    pub state: Spanned<String>,
    pub clauses: Names,
    #[serde(default)]
    pub explain: String,
}

/// The section as read, each entry with the span of its table.
#[derive(Debug, Default)]
pub(crate) struct RawFsm {
    pub span: Range<usize>,
    pub initial: Option<Spanned<String>>,
    pub actions: Vec<(Range<usize>, RawAction)>,
    pub modes: Vec<(Range<usize>, RawMode)>,
    pub transitions: Vec<(Range<usize>, RawTransition)>,
    pub vias: Vec<(Range<usize>, RawVia)>,
    pub forbids: Vec<(Range<usize>, RawForbid)>,
    pub guards: Vec<(Range<usize>, RawGuard)>,
    pub faults: Vec<(Range<usize>, RawFault)>,
    pub unreachable: Vec<(Range<usize>, RawUnreachable)>,
}

const KEYS: &[&str] = &[
    "initial",
    "action",
    "mode",
    "transition",
    "via",
    "forbid",
    "guard",
    "fault",
    "unreachable",
];

fn de<T: for<'de> Deserialize<'de>>(
    d: &mut Diags<'_>,
    v: &Spanned<DeValue<'_>>,
    what: &str,
) -> Option<T> {
    match T::deserialize(ValueDeserializer::from(v.clone())) {
        Ok(t) => Some(t),
        Err(e) => {
            let span = e.span().unwrap_or(v.span());
            d.err(span, format!("in {what}: {}", e.message().trim_end()));
            None
        }
    }
}

fn array<T: for<'de> Deserialize<'de>>(
    d: &mut Diags<'_>,
    v: &Spanned<DeValue<'_>>,
    key: &str,
) -> Vec<(Range<usize>, T)> {
    let what = format!("[[fsm.{key}]]");
    match v.get_ref() {
        DeValue::Array(a) => a
            .iter()
            .filter_map(|e| de::<T>(d, e, &what).map(|t| (e.span(), t)))
            .collect(),
        _ => {
            d.err(
                v.span(),
                format!("`fsm.{key}` must be an array of tables (`{what}`)"),
            );
            Vec::new()
        }
    }
}

/// Read the `[fsm]` section of `panel`. `None` when there is none or it is
/// not a table (with a diagnostic).
pub(crate) fn read(d: &mut Diags<'_>, panel: &Panel) -> Option<RawFsm> {
    let fsm = match panel.required_section("fsm", "the safety automaton needs its tables") {
        Ok(fsm) => fsm,
        Err(e) => {
            d.list.push(e);
            return None;
        }
    };
    // The span is the header `[fsm]` itself, for section-level diagnostics.
    let mut raw = RawFsm {
        span: fsm.span(),
        ..RawFsm::default()
    };
    for (k, v) in fsm.table().iter() {
        match k.get_ref().as_ref() {
            "initial" => raw.initial = de::<Spanned<String>>(d, v, "`fsm.initial`"),
            "action" => raw.actions = array(d, v, "action"),
            "mode" => raw.modes = array(d, v, "mode"),
            "transition" => raw.transitions = array(d, v, "transition"),
            "via" => raw.vias = array(d, v, "via"),
            "forbid" => raw.forbids = array(d, v, "forbid"),
            "guard" => raw.guards = array(d, v, "guard"),
            "fault" => raw.faults = array(d, v, "fault"),
            "unreachable" => raw.unreachable = array(d, v, "unreachable"),
            other => d.err(
                k.span(),
                format!(
                    "unknown key `fsm.{other}`; expected one of {}",
                    KEYS.join(", ")
                ),
            ),
        }
    }
    Some(raw)
}
