//! Located diagnostics for human-authored files.

use std::fmt;
use std::ops::Range;

use serde::Serialize;

use crate::text::escape;

/// A source file kept for locating diagnostics (line and column of a byte).
#[derive(Clone, Debug)]
pub struct SourceFile {
    name: String,
    text: String,
    line_starts: Vec<usize>,
}

impl SourceFile {
    /// Wrap `text`, reported under `name` (a path or `<builtin:vfd>`).
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> SourceFile {
        let text = text.into();
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        SourceFile {
            name: name.into(),
            text,
            line_starts,
        }
    }

    /// The name diagnostics use.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The whole text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// 1-based (line, column) of a byte offset; columns count characters.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let start = self.line_starts[line];
        let col = self
            .text
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count());
        (line + 1, col + 1)
    }

    /// A diagnostic at `span` of this file.
    pub fn diag(&self, span: Range<usize>, message: impl Into<String>) -> Diagnostic {
        let (line, column) = self.line_col(span.start);
        Diagnostic {
            file: self.name.clone(),
            line,
            column,
            span,
            message: message.into(),
        }
    }

    /// Byte offset where the content of the TOML string literal at `span`
    /// starts (after the opening quote or triple quote and, for multi-line
    /// strings, the newline that directly follows it). Offsets inside the
    /// content map one to one as long as the string has no escapes.
    pub fn string_content_start(&self, span: &Range<usize>) -> usize {
        let s = self.text.get(span.clone()).unwrap_or("");
        if s.starts_with("\"\"\"") || s.starts_with("'''") {
            let after = span.start + 3;
            if self.text[after..].starts_with("\r\n") {
                after + 2
            } else if self.text[after..].starts_with('\n') {
                after + 1
            } else {
                after
            }
        } else if s.starts_with('"') || s.starts_with('\'') {
            span.start + 1
        } else {
            span.start
        }
    }
}

/// One located finding in a spec or data file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Diagnostic {
    /// File name or `<builtin:NAME>`.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// Byte span in the file.
    #[serde(skip)]
    pub span: Range<usize>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    /// `file:line:col: message`, one line: the file name and the message
    /// print through [`crate::text::escape`] (a message may quote input
    /// that holds control characters).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}",
            escape(&self.file),
            self.line,
            self.column,
            escape(&self.message)
        )
    }
}

/// Every diagnostic of one file, reported together.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        let f = SourceFile::new("a.toml", "ab\ncdé\nx");
        assert_eq!(f.line_col(0), (1, 1));
        assert_eq!(f.line_col(3), (2, 1));
        assert_eq!(f.line_col(4), (2, 2));
        assert_eq!(f.line_col(7), (2, 4));
        assert_eq!(f.line_col(8), (3, 1));
        assert_eq!(f.diag(4..5, "m").to_string(), "a.toml:2:2: m");
        // One line, whatever the message quotes.
        assert_eq!(
            f.diag(0..1, "rule id `a\nerror: b`").to_string(),
            "a.toml:1:1: rule id `a\\nerror: b`"
        );
    }

    #[test]
    fn string_content_offsets() {
        let f = SourceFile::new("a", "x = \"abc\"\ny = \"\"\"\nq\"\"\"");
        assert_eq!(f.string_content_start(&(4..9)), 5);
        assert_eq!(f.string_content_start(&(14..21)), 18);
    }
}
