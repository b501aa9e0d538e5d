//! The one input rule for JSON documents (plans, snapshots, planner
//! scripts): how they are read, and what is an error.
//!
//! [`from_str`] is the only way the crates of this workspace read a JSON
//! document a user or a planner wrote. It applies the same rule to every
//! document:
//!
//! - **A leading UTF-8 byte order mark is accepted and ignored** (editors on
//!   Windows write one; RFC 8259 allows a parser to ignore it). Only the
//!   first character: a BOM anywhere else is an ordinary syntax error.
//! - **A duplicate key in any object is an error**, located at the second
//!   occurrence, in every object of the document — including objects whose
//!   keys are data (snapshot sections), where serde's maps would silently
//!   keep the last value.
//! - **Objects are objects.** Every type of this crate that the schema
//!   describes as an object ([`Plan`](crate::Plan), [`Step`](crate::Step),
//!   [`Snapshot`](crate::Snapshot), an observation with a confidence)
//!   rejects serde's positional sequence form (`["wait", 5]`) and unknown
//!   fields. That part lives in the types' `Deserialize` impls (so it holds
//!   for any deserializer, TOML included), built on [`object_only`].
//! - **One location per error**: [`JsonError`] carries line and column, and
//!   its message does not repeat them.
//!
//! Duplicate keys are found by a first pass over the document that checks
//! only its structure; the typed pass follows. Both are linear in the size
//! of the document; serde_json's nesting limit (128) bounds the recursion.

use std::cell::RefCell;
use std::collections::HashSet;
use std::fmt;
use std::marker::PhantomData;

use serde::Deserialize;
use serde::de::{self, DeserializeOwned, DeserializeSeed, MapAccess, SeqAccess, Visitor};

/// A JSON document that does not follow the input rule: where and what.
///
/// Line and column are 1-based and count characters of the document as
/// given (a leading byte order mark is not counted).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum JsonError {
    /// Not JSON: a syntax error or a truncated document.
    #[error("line {line}, column {column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What was wrong.
        message: String,
    },
    /// An object has the same key twice.
    #[error(
        "line {line}, column {column}: duplicate key `{}` (every key may appear once per object)",
        crate::text::escape(key)
    )]
    DuplicateKey {
        /// 1-based line of the second occurrence (just after the key).
        line: usize,
        /// 1-based column.
        column: usize,
        /// The key.
        key: String,
    },
    /// Valid JSON of the wrong shape: unknown or missing field, wrong type,
    /// positional array where an object is expected.
    #[error("line {line}, column {column}: {message}")]
    Shape {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What was wrong and what was expected.
        message: String,
    },
}

impl JsonError {
    /// 1-based line of the error.
    pub fn line(&self) -> usize {
        match self {
            JsonError::Syntax { line, .. }
            | JsonError::DuplicateKey { line, .. }
            | JsonError::Shape { line, .. } => *line,
        }
    }

    /// 1-based column of the error.
    pub fn column(&self) -> usize {
        match self {
            JsonError::Syntax { column, .. }
            | JsonError::DuplicateKey { column, .. }
            | JsonError::Shape { column, .. } => *column,
        }
    }

    /// What was wrong, without the location.
    pub fn message(&self) -> String {
        match self {
            JsonError::Syntax { message, .. } | JsonError::Shape { message, .. } => message.clone(),
            JsonError::DuplicateKey { key, .. } => format!(
                "duplicate key `{}` (every key may appear once per object)",
                crate::text::escape(key)
            ),
        }
    }

    /// The same error `lines` lines further down (for a document that is
    /// one line of a larger file, such as a JSON Lines script).
    pub fn shifted(mut self, lines: usize) -> JsonError {
        match &mut self {
            JsonError::Syntax { line, .. }
            | JsonError::DuplicateKey { line, .. }
            | JsonError::Shape { line, .. } => *line += lines,
        }
        self
    }

    fn from_serde(e: &serde_json::Error) -> JsonError {
        // serde_json's column is 0 before the first character of a line
        // is consumed; locations here are 1-based.
        let (line, column) = (e.line().max(1), e.column().max(1));
        let message = message_of(e);
        match e.classify() {
            serde_json::error::Category::Data => JsonError::Shape {
                line,
                column,
                message,
            },
            _ => JsonError::Syntax {
                line,
                column,
                message,
            },
        }
    }
}

/// serde_json's message without the " at line L column C" it appends.
fn message_of(e: &serde_json::Error) -> String {
    let full = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    match full.strip_suffix(&suffix) {
        Some(m) => m.to_string(),
        None => full,
    }
}

/// Read a JSON document under the input rule (see the module docs).
pub fn from_str<T: DeserializeOwned>(text: &str) -> Result<T, JsonError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    check_structure(text)?;
    serde_json::from_str(text).map_err(|e| JsonError::from_serde(&e))
}

/// The first pass: syntax and duplicate keys, nothing typed.
fn check_structure(text: &str) -> Result<(), JsonError> {
    let dup = RefCell::new(None);
    let mut de = serde_json::Deserializer::from_str(text);
    let r = Structure { dup: &dup }
        .deserialize(&mut de)
        .and_then(|()| de.end());
    match r {
        Ok(()) => Ok(()),
        Err(e) => Err(match dup.into_inner() {
            Some(key) => JsonError::DuplicateKey {
                line: e.line().max(1),
                column: e.column().max(1),
                key,
            },
            None => JsonError::from_serde(&e),
        }),
    }
}

/// A seed that walks any JSON value and fails on the first duplicate key,
/// recording it.
#[derive(Clone, Copy)]
struct Structure<'a> {
    dup: &'a RefCell<Option<String>>,
}

impl<'de> DeserializeSeed<'de> for Structure<'_> {
    type Value = ();
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Structure<'_> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_i128<E>(self, _: i128) -> Result<(), E> {
        Ok(())
    }
    fn visit_u128<E>(self, _: u128) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }
    fn visit_none<E>(self) -> Result<(), E> {
        Ok(())
    }
    fn visit_some<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        while seq.next_element_seed(self)?.is_some() {}
        Ok(())
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen: HashSet<String> = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if seen.contains(&key) {
                let msg = format!("duplicate key `{}`", crate::text::escape(&key));
                *self.dup.borrow_mut() = Some(key);
                return Err(de::Error::custom(msg));
            }
            seen.insert(key);
            map.next_value_seed(self)?;
        }
        Ok(())
    }
}

/// Deserialize `T` from a map only: serde's sequence form of a struct
/// (`["selector", "x", "FWD"]`) is an "invalid type: sequence, expected
/// {expecting}" error. `T` sees the map through
/// [`serde::de::value::MapAccessDeserializer`].
pub(crate) fn object_only<'de, D, T>(d: D, expecting: &'static str) -> Result<T, D::Error>
where
    D: de::Deserializer<'de>,
    T: Deserialize<'de>,
{
    struct V<T>(PhantomData<T>, &'static str);
    impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
        type Value = T;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str(self.1)
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
            T::deserialize(de::value::MapAccessDeserializer::new(map))
        }
    }
    d.deserialize_map(V(PhantomData, expecting))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicate_keys_are_located_at_the_second_occurrence() {
        let e =
            from_str::<serde_json::Value>("{\"a\": 1,\n \"b\": {\"c\": 1, \"c\": 2}}").unwrap_err();
        assert!(
            matches!(&e, JsonError::DuplicateKey { key, line: 2, .. } if key == "c"),
            "{e:?}"
        );
        assert_eq!(e.column(), 18, "{e}");
        // Inside arrays too.
        let e = from_str::<serde_json::Value>(r#"[{"x": 1}, {"y": 1, "y": 1}]"#).unwrap_err();
        assert!(matches!(e, JsonError::DuplicateKey { .. }), "{e:?}");
        // The same key in different objects is fine.
        assert!(from_str::<serde_json::Value>(r#"[{"x": 1}, {"x": 1}]"#).is_ok());
    }

    #[test]
    fn one_location_per_message() {
        let e = from_str::<serde_json::Value>("{\"a\": tru}").unwrap_err();
        assert!(matches!(e, JsonError::Syntax { line: 1, .. }), "{e:?}");
        let s = e.to_string();
        assert!(s.starts_with("line 1, column "), "{s}");
        assert!(!s.contains(" at line "), "{s}");
        let e = from_str::<Vec<u8>>("[1, -1]").unwrap_err();
        assert!(matches!(e, JsonError::Shape { .. }), "{e:?}");
        assert!(!e.to_string().contains(" at line "), "{e}");
    }

    #[test]
    fn a_leading_bom_is_ignored_elsewhere_an_error() {
        assert_eq!(from_str::<Vec<u8>>("\u{feff}[1]").unwrap(), vec![1]);
        assert!(from_str::<Vec<u8>>("[\u{feff}1]").is_err());
        assert!(from_str::<Vec<u8>>("\u{feff}\u{feff}[1]").is_err());
    }

    #[test]
    fn trailing_content_is_an_error() {
        let e = from_str::<Vec<u8>>("[1] [2]").unwrap_err();
        assert!(matches!(e, JsonError::Syntax { .. }), "{e:?}");
    }
}
