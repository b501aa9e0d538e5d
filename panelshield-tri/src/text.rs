//! Printing names that came from input: one escaping rule for every
//! printer.
//!
//! Ids, keys and names in specs, plans and snapshots are user input. Printed
//! raw, a newline or an ANSI escape in a rule id forges a line of `verify`
//! output, and a bidirectional override (U+202E) makes a terminal show
//! text in another order than it is. Every place that prints such a name
//! goes through [`escape`] (spec loading also rejects ids that would need
//! it, so a loaded panel's ids print as they are written).

use std::borrow::Cow;
use std::fmt::Write;

/// `true` for a character that [`escape`] rewrites: C0 and C1 controls
/// (NUL, newline, ESC, DEL, …), the Unicode bidirectional formatting
/// characters (U+061C, U+200E, U+200F, U+202A–U+202E, U+2066–U+2069), the
/// line and paragraph separators U+2028/U+2029 and the byte order mark /
/// zero-width no-break space U+FEFF.
pub fn needs_escape(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{061c}'
                | '\u{200e}'
                | '\u{200f}'
                | '\u{202a}'..='\u{202e}'
                | '\u{2066}'..='\u{2069}'
                | '\u{2028}'
                | '\u{2029}'
                | '\u{feff}'
        )
}

/// `true` when `s` prints as itself: it has no character [`needs_escape`]
/// rewrites.
pub fn is_printable(s: &str) -> bool {
    !s.chars().any(needs_escape)
}

/// `s` with every character [`needs_escape`] flags written as a Rust-style
/// escape (`\n`, `\r`, `\t`, otherwise `\u{1b}`); borrowed when nothing
/// needs escaping.
pub fn escape(s: &str) -> Cow<'_, str> {
    if is_printable(s) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        match c {
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if needs_escape(c) => {
                let _ = write!(out, "\\u{{{:x}}}", c as u32);
            }
            c => out.push(c),
        }
    }
    Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn escapes_controls_and_bidi() {
        assert_eq!(escape("R-1"), "R-1");
        assert!(matches!(escape("R-1"), Cow::Borrowed(_)));
        assert_eq!(escape("a\nb"), "a\\nb");
        assert_eq!(escape("a\u{1b}[31mb"), "a\\u{1b}[31mb");
        assert_eq!(escape("\0"), "\\u{0}");
        assert_eq!(escape("ab\u{202e}cd"), "ab\\u{202e}cd");
        assert_eq!(escape("\u{85}"), "\\u{85}");
        assert_eq!(escape("Ω °C é"), "Ω °C é");
    }

    proptest! {
        /// Whatever the input, the escaped text has no character that
        /// needs escaping, and printable text is unchanged.
        #[test]
        fn escaped_text_is_printable(s in "\\PC*", bad in prop::collection::vec(
            prop::sample::select(vec!['\0', '\n', '\r', '\u{1b}', '\u{7f}', '\u{85}', '\u{9b}',
                '\u{202e}', '\u{202a}', '\u{2066}', '\u{2069}', '\u{200f}', '\u{61c}', '\u{2028}', '\u{feff}']), 0..4),
            at in any::<prop::sample::Index>()) {
            let mut t: Vec<char> = s.chars().collect();
            for c in &bad {
                let i = at.index(t.len() + 1);
                t.insert(i, *c);
            }
            let t: String = t.into_iter().collect();
            let e = escape(&t);
            prop_assert!(is_printable(&e), "{e:?}");
            prop_assert_eq!(bad.is_empty() && is_printable(&s), e == t);
        }
    }
}
