//! The text of a comparison atom, shared by the IR's propositions and the
//! LTL crate's formulas: the operator ([`CmpOp`]), the value compared with
//! ([`Literal`]) and the one lexer of that value ([`lex_value`]). Both
//! parsers read `speed <= 50 Hz`, `v < 1.5 m/s` and `mode == REV` through
//! it, so an atom a rule writes and the same atom a proposition writes are
//! one atom, unit for unit.
//!
//! ```
//! use panelshield_tri::atom::{CmpOp, Literal, lex_value};
//! assert_eq!(CmpOp::lex(b"<= 50"), Some((CmpOp::Le, 2)));
//! let (v, end) = lex_value("x <= 1.5 m/s & y", 4, |_| false).unwrap().unwrap();
//! assert_eq!(v, Literal::Number { value: 1.5, unit: Some("m/s".into()) });
//! assert_eq!(end, 12);
//! ```

use std::fmt;
use std::ops::Range;

use crate::Tri;

/// A comparison operator of an atom.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CmpOp {
    /// `==`
    Eq,
    /// `!=`
    Ne,
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
}

impl CmpOp {
    /// Every operator.
    pub const ALL: [CmpOp; 6] = [
        CmpOp::Eq,
        CmpOp::Ne,
        CmpOp::Lt,
        CmpOp::Le,
        CmpOp::Gt,
        CmpOp::Ge,
    ];

    /// The operator as written.
    #[must_use]
    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Eq => "==",
            CmpOp::Ne => "!=",
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
        }
    }

    /// The operator at the start of `b` and its length in bytes. A caller
    /// whose language also has `<->` or `<>` tries those first: this reads
    /// their `<` as [`CmpOp::Lt`]. A lone `=` is not an operator.
    #[must_use]
    pub fn lex(b: &[u8]) -> Option<(CmpOp, usize)> {
        match b {
            [b'=', b'=', ..] => Some((CmpOp::Eq, 2)),
            [b'!', b'=', ..] => Some((CmpOp::Ne, 2)),
            [b'<', b'=', ..] => Some((CmpOp::Le, 2)),
            [b'>', b'=', ..] => Some((CmpOp::Ge, 2)),
            [b'<', ..] => Some((CmpOp::Lt, 1)),
            [b'>', ..] => Some((CmpOp::Gt, 1)),
            _ => None,
        }
    }

    /// Three-valued comparison of an interval `[lo, hi]` with `c`: true
    /// when every point satisfies it, false when none does.
    #[must_use]
    pub fn eval_interval(self, lo: f64, hi: f64, c: f64) -> Tri {
        let (all, none) = match self {
            CmpOp::Eq => (lo == c && hi == c, c < lo || c > hi),
            CmpOp::Ne => (c < lo || c > hi, lo == c && hi == c),
            CmpOp::Lt => (hi < c, lo >= c),
            CmpOp::Le => (hi <= c, lo > c),
            CmpOp::Gt => (lo > c, hi <= c),
            CmpOp::Ge => (lo >= c, hi < c),
        };
        if all {
            Tri::True
        } else if none {
            Tri::False
        } else {
            Tri::Unknown
        }
    }
}

impl fmt::Display for CmpOp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

/// The right-hand side of a comparison atom, as written.
#[derive(Clone, Debug, PartialEq)]
pub enum Literal {
    /// A name such as `REV`, `idle` or `true` (any word, keywords of the
    /// surrounding language included: the position makes it unambiguous).
    Ident(String),
    /// A finite number with an optional unit: `50`, `50 Hz`, `2.5s`,
    /// `80 %`, `1.5 m/s`.
    Number {
        /// The value (never NaN or infinite; `-0` is stored as `0`).
        value: f64,
        /// The unit, if written.
        unit: Option<String>,
    },
}

impl fmt::Display for Literal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Literal::Ident(s) => f.write_str(s),
            Literal::Number { value, unit: None } => write!(f, "{value}"),
            Literal::Number {
                value,
                unit: Some(u),
            } => write!(f, "{value} {u}"),
        }
    }
}

/// A value after a comparison operator that starts like one but is not:
/// a number out of range, a `/` with no unit after it.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ValueError {
    /// A number too large to be finite.
    OutOfRange {
        /// Byte span of the number.
        span: Range<usize>,
    },
    /// A unit's `/` is not followed by a unit word.
    UnitAfterSlash {
        /// Byte span of what follows the `/` (empty at the end).
        span: Range<usize>,
    },
}

impl ValueError {
    /// Byte span of the offending text.
    #[must_use]
    pub fn span(&self) -> Range<usize> {
        match self {
            ValueError::OutOfRange { span } | ValueError::UnitAfterSlash { span } => span.clone(),
        }
    }
}

impl fmt::Display for ValueError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ValueError::OutOfRange { .. } => f.write_str("number out of range"),
            ValueError::UnitAfterSlash { .. } => f.write_str("expected a unit after '/'"),
        }
    }
}

impl std::error::Error for ValueError {}

/// Length of the word `[A-Za-z_][A-Za-z0-9_]*` at the start of `b` (0 if
/// none).
fn word_len(b: &[u8]) -> usize {
    match b.first() {
        Some(c) if c.is_ascii_alphabetic() || *c == b'_' => {
            1 + b[1..]
                .iter()
                .take_while(|c| c.is_ascii_alphanumeric() || **c == b'_')
                .count()
        }
        _ => 0,
    }
}

/// Length of the unit part at byte `at` of `src`: 1 for `%`, a word's
/// length unless `reserved` says the word is the caller's; 0 otherwise.
fn unit_len(src: &str, at: usize, reserved: &impl Fn(&str) -> bool) -> usize {
    let b = &src.as_bytes()[at.min(src.len())..];
    if b.first() == Some(&b'%') {
        return 1;
    }
    let w = word_len(b);
    if w > 0 && !reserved(&src[at..at + w]) {
        w
    } else {
        0
    }
}

fn digits_len(b: &[u8]) -> usize {
    b.iter().take_while(|c| c.is_ascii_digit()).count()
}

/// The value of a comparison in `src` from byte `at` on (after the
/// operator; leading ASCII white space is skipped), and the byte offset
/// where it ends. `None` when no value starts there (the caller says what
/// it expected).
///
/// A value is a word (`[A-Za-z_][A-Za-z0-9_]*`, a [`Literal::Ident`]) or a
/// number `-?[0-9]+(\.[0-9]+)?` with an optional unit after optional white
/// space: `%`, or a word for which `reserved` is false (so that `x > 5 U y`
/// in LTL leaves `U` to the formula), continued by `/word` or `/%` segments
/// without spaces (`m/s`, `%/s`).
///
/// # Errors
/// [`ValueError`] for a number that is not finite and a `/` with no unit
/// after it.
pub fn lex_value(
    src: &str,
    at: usize,
    reserved: impl Fn(&str) -> bool,
) -> Option<Result<(Literal, usize), ValueError>> {
    let b = src.as_bytes();
    let mut i = at.min(b.len());
    while i < b.len() && b[i].is_ascii_whitespace() {
        i += 1;
    }
    let start = i;
    let w = word_len(&b[i..]);
    if w > 0 {
        return Some(Ok((Literal::Ident(src[i..i + w].to_owned()), i + w)));
    }
    let neg = b.get(i) == Some(&b'-');
    let d0 = i + usize::from(neg);
    let int = digits_len(&b[d0.min(b.len())..]);
    if int == 0 {
        return None;
    }
    let mut j = d0 + int;
    if b.get(j) == Some(&b'.') && b.get(j + 1).is_some_and(u8::is_ascii_digit) {
        j += 1 + digits_len(&b[j + 1..]);
    }
    let Some(v) = src[start..j].parse::<f64>().ok().filter(|v| v.is_finite()) else {
        return Some(Err(ValueError::OutOfRange { span: start..j }));
    };
    // `+ 0.0` turns -0 into 0, so that `-0` and `0` are one atom.
    let value = v + 0.0;
    let mut end = j;
    let mut k = j;
    while k < b.len() && b[k].is_ascii_whitespace() {
        k += 1;
    }
    let first = unit_len(src, k, &reserved);
    if first == 0 {
        return Some(Ok((Literal::Number { value, unit: None }, end)));
    }
    end = k + first;
    while b.get(end) == Some(&b'/') {
        let seg = unit_len(src, end + 1, &reserved);
        if seg == 0 {
            let next = src[end + 1..].chars().next().map_or(0, char::len_utf8);
            return Some(Err(ValueError::UnitAfterSlash {
                span: end + 1..end + 1 + next,
            }));
        }
        end += 1 + seg;
    }
    let unit = src[k..end].to_owned();
    Some(Ok((
        Literal::Number {
            value,
            unit: Some(unit),
        },
        end,
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value(src: &str) -> Option<Result<(Literal, usize), ValueError>> {
        lex_value(src, 0, |w| w == "U")
    }

    fn num(value: f64, unit: Option<&str>) -> Literal {
        Literal::Number {
            value,
            unit: unit.map(str::to_owned),
        }
    }

    #[test]
    fn operators() {
        for op in CmpOp::ALL {
            let text = format!("{op} 1");
            assert_eq!(CmpOp::lex(text.as_bytes()), Some((op, op.symbol().len())));
        }
        assert_eq!(CmpOp::lex(b"= 1"), None);
        assert_eq!(CmpOp::lex(b""), None);
    }

    #[test]
    fn values_and_units() {
        assert_eq!(value(" REV)"), Some(Ok((Literal::Ident("REV".into()), 4))));
        assert_eq!(value("50"), Some(Ok((num(50.0, None), 2))));
        assert_eq!(value("50 Hz & x"), Some(Ok((num(50.0, Some("Hz")), 5))));
        assert_eq!(value("2.5s"), Some(Ok((num(2.5, Some("s")), 4))));
        assert_eq!(value("80 %"), Some(Ok((num(80.0, Some("%")), 4))));
        assert_eq!(value("1.5 m/s)"), Some(Ok((num(1.5, Some("m/s")), 7))));
        assert_eq!(value("3 %/s"), Some(Ok((num(3.0, Some("%/s")), 5))));
        assert_eq!(value("-0"), Some(Ok((num(0.0, None), 2))));
        assert!(
            matches!(value("-0"), Some(Ok((Literal::Number { value, .. }, _))) if value.is_sign_positive())
        );
        assert_eq!(value("-4.25 V"), Some(Ok((num(-4.25, Some("V")), 7))));
        // A reserved word after a number is not its unit.
        assert_eq!(value("5 U y"), Some(Ok((num(5.0, None), 1))));
        // `5.` is the number 5 followed by a `.` for the caller.
        assert_eq!(value("5."), Some(Ok((num(5.0, None), 1))));
    }

    #[test]
    fn no_value_and_bad_values() {
        for src in ["", "  ", "(", "-", "-x", ".5", "&"] {
            assert_eq!(value(src), None, "{src:?}");
        }
        let big = "9".repeat(400);
        assert_eq!(
            value(&big),
            Some(Err(ValueError::OutOfRange { span: 0..400 }))
        );
        assert_eq!(
            value("1 m/"),
            Some(Err(ValueError::UnitAfterSlash { span: 4..4 }))
        );
        assert_eq!(
            value("1 m/U"),
            Some(Err(ValueError::UnitAfterSlash { span: 4..5 }))
        );
        assert_eq!(
            value("1 m/é"),
            Some(Err(ValueError::UnitAfterSlash { span: 4..6 }))
        );
    }

    #[test]
    fn interval_comparison() {
        assert_eq!(CmpOp::Le.eval_interval(10.0, 20.0, 20.0), Tri::True);
        assert_eq!(CmpOp::Le.eval_interval(10.0, 20.0, 15.0), Tri::Unknown);
        assert_eq!(CmpOp::Le.eval_interval(10.0, 20.0, 5.0), Tri::False);
        assert_eq!(CmpOp::Eq.eval_interval(5.0, 5.0, 5.0), Tri::True);
        assert_eq!(CmpOp::Ne.eval_interval(5.0, 6.0, 5.5), Tri::Unknown);
        assert_eq!(CmpOp::Gt.eval_interval(5.0, 6.0, 4.9), Tri::True);
    }
}
