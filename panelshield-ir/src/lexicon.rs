//! The words of a panel: how an instruction's text becomes tokens, and the
//! spec's `[[phrase]]` entries that say which words mean which goal.
//!
//! One tokenizer serves both sides, so a phrase written in the spec and
//! the same words in an instruction always compare equal:
//! - text is lowercased; an apostrophe inside a word joins its parts
//!   (`don't` → `dont`), and so does a hyphen after a prefix of one or
//!   two letters (`e-stop` → `estop`, `de-load` → `deload`); other
//!   hyphens separate words (`cool-down` → `cool`, `down`);
//! - digits and letters glued together split (`50Hz` → `50`, `hz`), and
//!   `%` is a word of its own;
//! - every word is reduced to a stem by a small suffix stripper
//!   ([`stem`]: `stopped`, `stopping`, `stops` → `stop`), so that the
//!   spec's synonyms need not list inflections;
//! - a few punctuation marks are kept as tokens, because the grounder
//!   splits an instruction into parts at them.
//!
//! What words *mean* is data in the spec (`[[phrase]]`, see
//! [`Phrase`]); this module only knows English inflection and numbers.

use crate::ids::VarId;
use crate::prop::Prop;

/// One token of a text.
#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    /// The stem ([`stem`]) of a word, or the punctuation mark.
    pub stem: String,
    /// The word as written (lowercased).
    pub raw: String,
    /// A number written in digits (`20`, `17.5`).
    pub number: Option<f64>,
    /// Byte range in the text.
    pub span: std::ops::Range<usize>,
    /// Whether this is a punctuation mark that ends a part of an
    /// instruction (`.`, `,`, `;`, `:`, `!`, `?`, a free-standing dash,
    /// brackets).
    pub stop: bool,
}

/// The tokens of `text` (see the module docs).
pub fn tokens(text: &str) -> Vec<Token> {
    let mut out = Vec::new();
    let b: Vec<(usize, char)> = text.char_indices().collect();
    let mut i = 0;
    while i < b.len() {
        let (at, c) = b[i];
        if c.is_alphabetic() {
            // A word: letters, with inner hyphens and apostrophes joined.
            let mut raw = String::new();
            let mut j = i;
            while j < b.len() {
                let c = b[j].1;
                if c.is_alphabetic() {
                    raw.extend(c.to_lowercase());
                    j += 1;
                } else if matches!(c, '-' | '\'' | '’')
                    && j + 1 < b.len()
                    && b[j + 1].1.is_alphabetic()
                    && j > i
                    && (c != '-' || raw.chars().count() <= 2)
                {
                    // An apostrophe joins (`don't`); a hyphen joins only a
                    // prefix of one or two letters (`e-stop`, `de-load`,
                    // `re-energize`); `cool-down` is two words.
                    j += 1;
                } else {
                    break;
                }
            }
            let end = b.get(j).map_or(text.len(), |x| x.0);
            out.push(Token {
                stem: stem(&raw),
                raw,
                number: None,
                span: at..end,
                stop: false,
            });
            i = j;
        } else if c.is_ascii_digit() {
            let mut j = i;
            let mut seen_dot = false;
            while j < b.len() {
                let c = b[j].1;
                if c.is_ascii_digit() {
                    j += 1;
                } else if c == '.' && !seen_dot && j + 1 < b.len() && b[j + 1].1.is_ascii_digit() {
                    seen_dot = true;
                    j += 1;
                } else {
                    break;
                }
            }
            let end = b.get(j).map_or(text.len(), |x| x.0);
            let mut raw = text[at..end].to_string();
            let mut start = at;
            // A minus sign right before the digits (`-5 Hz`), after a
            // space or at the start: a negative number, not a dash.
            if out
                .last()
                .is_some_and(|t: &Token| t.raw == "-" && t.span.end == at)
                && (i < 2 || !b[i - 2].1.is_alphanumeric())
            {
                out.pop();
                raw.insert(0, '-');
                start = at - 1;
            }
            let number = raw.parse::<f64>().ok().filter(|x| x.is_finite());
            out.push(Token {
                stem: raw.clone(),
                raw,
                number,
                span: start..end,
                stop: false,
            });
            i = j;
        } else if c == '%' {
            out.push(punct(at, "%", false));
            i += 1;
        } else if matches!(c, '.' | ',' | ';' | ':' | '!' | '?' | '(' | ')' | '[' | ']') {
            out.push(punct(at, &c.to_string(), true));
            i += 1;
        } else if matches!(c, '-' | '–' | '—') {
            // A hyphen between two words separates them (`cool-down`); a
            // dash between spaces separates parts.
            let inside = c == '-'
                && i > 0
                && b[i - 1].1.is_alphanumeric()
                && b.get(i + 1).is_some_and(|x| x.1.is_alphanumeric());
            if !inside {
                out.push(punct(at, "-", true));
            }
            i += 1;
        } else {
            i += 1;
        }
    }
    out
}

fn punct(at: usize, s: &str, stop: bool) -> Token {
    Token {
        stem: s.to_string(),
        raw: s.to_string(),
        number: None,
        span: at..at + s.len(),
        stop,
    }
}

/// Words whose final letters look like an inflection but are not one.
const KEEP: &[&str] = &[
    "mains", "press", "bus", "status", "gas", "plus", "always", "pass", "process", "this", "his",
    "its", "yes", "less", "unless", "ness", "across",
];

/// A lowercase word's stem: a small suffix stripper (`-ies`, `-es`, `-s`,
/// `-ing`, `-ed`, a final `-e`, and a doubled final consonant), so that
/// inflections of a word share one stem. Not a linguist's stemmer: it only
/// has to map a word and its inflections to the same string.
pub fn stem(word: &str) -> String {
    let w = word.to_lowercase();
    if w.chars().count() <= 3 || KEEP.contains(&w.as_str()) || !w.is_ascii() {
        return w;
    }
    let mut s = w.clone();
    if let Some(x) = s.strip_suffix("'s") {
        s = x.to_string();
    }
    if s.len() > 4 && s.ends_with("ies") {
        s.truncate(s.len() - 3);
        s.push('y');
    } else if s.len() >= 6 && s.ends_with("ing") {
        s.truncate(s.len() - 3);
        undouble(&mut s);
    } else if s.len() >= 5 && s.ends_with("ed") && !s.ends_with("eed") {
        s.truncate(s.len() - 2);
        undouble(&mut s);
    } else if s.len() >= 5
        && ["ses", "zes", "ches", "shes", "xes"]
            .iter()
            .any(|e| s.ends_with(e))
    {
        s.truncate(s.len() - 2);
    } else if s.len() >= 4
        && s.ends_with('s')
        && !s.ends_with("ss")
        && !s.ends_with("us")
        && !s.ends_with("is")
    {
        s.truncate(s.len() - 1);
    }
    if s.len() >= 4 && s.ends_with('e') && !s.ends_with("ee") {
        s.truncate(s.len() - 1);
    }
    // British -ise is -ize: "synchronise", "pressurised".
    if s.len() >= 7 && s.ends_with("is") {
        s.pop();
        s.push('z');
    }
    s
}

fn undouble(s: &mut String) {
    let b = s.as_bytes();
    let n = b.len();
    if n >= 3 && b[n - 1] == b[n - 2] && !matches!(b[n - 1], b'l' | b's' | b'z' | b'e' | b'o') {
        s.pop();
    }
}

/// Words a phrase of the spec may contain for readability that the
/// matcher ignores (articles, possessives, "please").
pub const IGNORED: &[&str] = &[
    "the", "a", "an", "its", "it", "my", "your", "our", "this", "that", "please", "to", "of",
];

/// The stems of a spec phrase, as the matcher compares them ([`IGNORED`]
/// words and punctuation left out).
pub fn phrase_stems(phrase: &str) -> Vec<String> {
    tokens(phrase)
        .into_iter()
        .filter(|t| !t.stop && !IGNORED.contains(&t.raw.as_str()))
        .map(|t| t.stem)
        .collect()
}

/// A `[[phrase]]` of the spec: words and what they mean in the panel's
/// goal vocabulary.
///
/// ```toml
/// [[phrase]]
/// says = ["forward", "fwd"]
/// goal = "direction == FWD"
///
/// [[phrase]]
/// says = ["load", "kw", "output"]
/// number = "gen_load_pct"
/// ```
///
/// An entry *matches* a part of an instruction when all the stems of one
/// of its `says` phrases occur in that part, in any order. With `number`,
/// it also needs a number in the part (written in digits or words, with
/// the variable's unit or none) and means `number == N unit`, besides its
/// `goal`; without `says`, any number in the variable's unit matches.
#[derive(Clone, Debug, PartialEq)]
pub struct Phrase {
    /// The phrases as written.
    pub says: Vec<String>,
    /// Each phrase's stems ([`phrase_stems`]).
    pub stems: Vec<Vec<String>>,
    /// The goal's conjuncts, each as text and compiled (empty when the
    /// entry only sets a number).
    pub goal: Vec<(String, Prop)>,
    /// The numeric variable a number in the part sets.
    pub number: Option<VarId>,
    /// Byte offset of the entry in the spec file (for diagnostics).
    pub offset: usize,
}

/// Split a goal at its top-level `&`s (outside parentheses): its
/// conjuncts' texts, trimmed.
pub fn conjunct_texts(goal: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut start = 0;
    for (i, c) in goal.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            '&' if depth == 0 => {
                out.push(goal[start..i].trim().to_string());
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(goal[start..].trim().to_string());
    out.retain(|s| !s.is_empty());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stems(s: &str) -> Vec<String> {
        tokens(s).into_iter().map(|t| t.stem).collect()
    }

    #[test]
    fn inflections_share_a_stem() {
        for group in [
            &["stop", "stops", "stopped", "stopping"][..],
            &["close", "closed", "closes", "closing"],
            &["run", "runs", "running"],
            &["lock", "locked", "locking", "locks"],
            &["release", "released", "releasing"],
            &["pressurize", "pressurized", "pressurizing"],
            &["switch", "switches", "switched"],
            &["speed", "speeds"],
            &["synchronize", "synchronise", "synchronised"],
        ] {
            let s: Vec<String> = group.iter().map(|w| stem(w)).collect();
            assert!(s.iter().all(|x| x == &s[0]), "{group:?} → {s:?}");
        }
        assert_ne!(stem("mains"), stem("main"));
        assert_ne!(stem("isolator"), stem("isolate"));
    }

    #[test]
    fn tokens_join_hyphens_and_split_numbers() {
        assert_eq!(
            stems("E-stop at 50Hz, 17.5 % - don't cool-down"),
            [
                "estop", "at", "50", "hz", ",", "17.5", "%", "-", "dont", "cool", "down"
            ]
        );
        assert_eq!(tokens("to -5 Hz")[1].number, Some(-5.0));
        assert_eq!(tokens("a -5")[1].raw, "-5");
        assert_eq!(stems("x-5"), ["x", "5"]);
        let t = tokens("set 17.5 Hz.");
        assert_eq!(t[1].number, Some(17.5));
        assert!(t[3].stop);
        assert_eq!(&"set 17.5 Hz."[t[2].span.clone()], "Hz");
    }

    #[test]
    fn phrases_drop_articles() {
        assert_eq!(
            phrase_stems("switch on the main power"),
            ["switch", "on", "main", "power"]
        );
        assert_eq!(conjunct_texts("a & (b | c) &  d "), ["a", "(b | c)", "d"]);
    }
}
