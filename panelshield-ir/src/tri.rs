//! Kleene three-valued truth.

use serde::{Deserialize, Serialize};

/// A Kleene truth value: what PanelShield knows about a proposition.
///
/// `Unknown` is the value of anything that depends on an ambiguous
/// observation. Checkers treat it as a failed check: it is never approved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Tri {
    /// Definitely false.
    False,
    /// Definitely true.
    True,
    /// Cannot be decided from what was observed.
    Unknown,
}

impl Tri {
    /// Kleene conjunction: false dominates, then unknown.
    #[inline]
    pub fn and(self, other: Tri) -> Tri {
        match (self, other) {
            (Tri::False, _) | (_, Tri::False) => Tri::False,
            (Tri::True, Tri::True) => Tri::True,
            _ => Tri::Unknown,
        }
    }

    /// Kleene disjunction: true dominates, then unknown.
    #[inline]
    pub fn or(self, other: Tri) -> Tri {
        match (self, other) {
            (Tri::True, _) | (_, Tri::True) => Tri::True,
            (Tri::False, Tri::False) => Tri::False,
            _ => Tri::Unknown,
        }
    }

    /// Kleene negation: unknown stays unknown.
    #[inline]
    #[allow(clippy::should_implement_trait)]
    pub fn not(self) -> Tri {
        match self {
            Tri::False => Tri::True,
            Tri::True => Tri::False,
            Tri::Unknown => Tri::Unknown,
        }
    }

    /// `true` only for a definite `True`.
    #[inline]
    pub fn is_true(self) -> bool {
        self == Tri::True
    }

    /// `true` only for a definite `False`.
    #[inline]
    pub fn is_false(self) -> bool {
        self == Tri::False
    }
}

impl From<bool> for Tri {
    #[inline]
    fn from(b: bool) -> Tri {
        if b { Tri::True } else { Tri::False }
    }
}

#[cfg(test)]
mod tests {
    use super::Tri::{self, *};

    const ALL: [Tri; 3] = [False, True, Unknown];

    #[test]
    fn kleene_tables_agree_with_completions() {
        // A Kleene value is the set of two-valued completions it stands for;
        // the connectives must be exact on those sets.
        fn set(t: Tri) -> Vec<bool> {
            match t {
                False => vec![false],
                True => vec![true],
                Unknown => vec![false, true],
            }
        }
        fn from_set(v: &[bool]) -> Tri {
            match (v.contains(&false), v.contains(&true)) {
                (true, false) => False,
                (false, true) => True,
                _ => Unknown,
            }
        }
        for a in ALL {
            assert_eq!(
                a.not(),
                from_set(&set(a).iter().map(|x| !x).collect::<Vec<_>>())
            );
            for b in ALL {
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
}
