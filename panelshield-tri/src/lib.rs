//! Kleene's strong three-valued logic: the one truth type of PanelShield.
//!
//! The IR's labeling Λ (`panelshield-ir`) and the LTL monitor
//! (`panelshield-ltl`) both evaluate in it and re-export it, so a value
//! computed over a panel is handed to a monitor as is. It lives in its own
//! dependency-free crate because neither of those two crates has reason to
//! depend on the other: the IR knows panels, the LTL crate knows nothing of
//! them.
//!
//! ```
//! use panelshield_tri::Tri;
//! assert_eq!(Tri::True & Tri::Unknown, Tri::Unknown);
//! assert_eq!(Tri::False & Tri::Unknown, Tri::False);
//! assert_eq!(!Tri::Unknown, Tri::Unknown);
//! assert!(!Tri::Unknown.is_true() && !Tri::Unknown.is_false());
//! ```
//!
//! It also holds, for the same reason, the text of a comparison atom that
//! both crates parse ([`atom`]: the operator, the value, and the one lexer
//! of a value with its unit) and the one rule for printing names that came
//! from input ([`text::escape`]).
#![deny(missing_docs)]

pub mod atom;
pub mod text;

use std::fmt;
use std::ops::{BitAnd, BitOr, Not};

/// A truth value in Kleene's strong three-valued logic.
///
/// `Unknown` stands for "could be either": an ambiguous sensor reading, a
/// state the planner could not pin down. The connectives are the Kleene
/// ones: with the order `False < Unknown < True`, `and` is the minimum, `or`
/// the maximum and `not` swaps `True` and `False`. The discriminants are
/// fixed (`False = 0`, `True = 1`, `Unknown = 2`) because the monitor uses
/// them to index its transition table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Tri {
    /// Definitely false.
    False = 0,
    /// Definitely true.
    True = 1,
    /// Either; not known.
    Unknown = 2,
}

impl Tri {
    /// All three values, in discriminant order.
    pub const ALL: [Tri; 3] = [Tri::False, Tri::True, Tri::Unknown];

    /// Kleene conjunction (the minimum in `False < Unknown < True`).
    #[inline]
    #[must_use]
    pub fn and(self, other: Tri) -> Tri {
        match (self, other) {
            (Tri::False, _) | (_, Tri::False) => Tri::False,
            (Tri::True, Tri::True) => Tri::True,
            _ => Tri::Unknown,
        }
    }

    /// Kleene disjunction (the maximum in `False < Unknown < True`).
    #[inline]
    #[must_use]
    pub fn or(self, other: Tri) -> Tri {
        match (self, other) {
            (Tri::True, _) | (_, Tri::True) => Tri::True,
            (Tri::False, Tri::False) => Tri::False,
            _ => Tri::Unknown,
        }
    }

    /// Kleene negation.
    #[inline]
    #[must_use]
    pub fn negate(self) -> Tri {
        match self {
            Tri::False => Tri::True,
            Tri::True => Tri::False,
            Tri::Unknown => Tri::Unknown,
        }
    }

    /// `Some(b)` for a definite value, `None` for `Unknown`.
    #[inline]
    #[must_use]
    pub fn to_bool(self) -> Option<bool> {
        match self {
            Tri::False => Some(false),
            Tri::True => Some(true),
            Tri::Unknown => None,
        }
    }

    /// `true` only for a definite `True` (an unknown value is never
    /// approved).
    #[inline]
    #[must_use]
    pub fn is_true(self) -> bool {
        self == Tri::True
    }

    /// `true` only for a definite `False`.
    #[inline]
    #[must_use]
    pub fn is_false(self) -> bool {
        self == Tri::False
    }

    /// Whether the value is `True` or `False`.
    #[inline]
    #[must_use]
    pub fn is_known(self) -> bool {
        self != Tri::Unknown
    }
}

impl From<bool> for Tri {
    #[inline]
    fn from(b: bool) -> Tri {
        if b { Tri::True } else { Tri::False }
    }
}

impl From<Option<bool>> for Tri {
    #[inline]
    fn from(b: Option<bool>) -> Tri {
        match b {
            Some(b) => Tri::from(b),
            None => Tri::Unknown,
        }
    }
}

impl Not for Tri {
    type Output = Tri;
    #[inline]
    fn not(self) -> Tri {
        self.negate()
    }
}

impl BitAnd for Tri {
    type Output = Tri;
    #[inline]
    fn bitand(self, rhs: Tri) -> Tri {
        self.and(rhs)
    }
}

impl BitOr for Tri {
    type Output = Tri;
    #[inline]
    fn bitor(self, rhs: Tri) -> Tri {
        self.or(rhs)
    }
}

impl fmt::Display for Tri {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Tri::False => "false",
            Tri::True => "true",
            Tri::Unknown => "unknown",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::Tri;

    #[test]
    fn kleene_tables() {
        use Tri::*;
        for a in Tri::ALL {
            for b in Tri::ALL {
                // min / max in False < Unknown < True.
                let rank = |t: Tri| match t {
                    False => 0,
                    Unknown => 1,
                    True => 2,
                };
                let min = if rank(a) <= rank(b) { a } else { b };
                let max = if rank(a) >= rank(b) { a } else { b };
                assert_eq!(a & b, min);
                assert_eq!(a | b, max);
                // De Morgan.
                assert_eq!(!(a & b), !a | !b);
            }
            assert_eq!(!!a, a);
        }
        assert_eq!(Unknown | !Unknown, Unknown, "no excluded middle");
    }

    #[test]
    fn kleene_tables_agree_with_completions() {
        // A Kleene value is the set of two-valued completions it stands for;
        // the connectives must be exact on those sets.
        fn set(t: Tri) -> Vec<bool> {
            match t {
                Tri::False => vec![false],
                Tri::True => vec![true],
                Tri::Unknown => vec![false, true],
            }
        }
        fn from_set(v: &[bool]) -> Tri {
            match (v.contains(&false), v.contains(&true)) {
                (true, false) => Tri::False,
                (false, true) => Tri::True,
                _ => Tri::Unknown,
            }
        }
        for a in Tri::ALL {
            assert_eq!(
                a.negate(),
                from_set(&set(a).iter().map(|x| !x).collect::<Vec<_>>())
            );
            assert_eq!(a.to_bool().map(Tri::from).unwrap_or(Tri::Unknown), a);
            assert_eq!(Tri::from(a.to_bool()), a);
            for b in Tri::ALL {
                let mut and = vec![];
                let mut or = vec![];
                for x in set(a) {
                    for y in set(b) {
                        and.push(x && y);
                        or.push(x || y);
                    }
                }
                assert_eq!(a.and(b), from_set(&and), "{a:?} & {b:?}");
                assert_eq!(a.or(b), from_set(&or), "{a:?} | {b:?}");
            }
        }
    }

    #[test]
    fn display_names() {
        let names: Vec<String> = Tri::ALL.iter().map(|t| t.to_string()).collect();
        assert_eq!(names, ["false", "true", "unknown"]);
    }
}
