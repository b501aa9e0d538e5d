//! The one rule for mapping the names a trace gives to a formula's atoms.
//!
//! A trace written by people or by another tool names its values: each
//! step is either a list of the names true there or a map from names to
//! values. [`TraceColumns`] turns such a step into the row the monitor
//! reads (one [`Tri`] per atom, in [`Formula::atoms`] order), by name, with
//! the atom syntax's spelling rules (`speed<=50` and `speed <= 50` are one
//! atom; [`Formula::lookup_atom`]):
//!
//! * a formula atom the step gives no value is an error naming the atom
//!   ([`ColumnError::MissingAtom`]) — except in a listed step, where an
//!   atom not listed is false by the form's own definition;
//! * a name the formula does not use is an error naming it
//!   ([`ColumnError::UnknownName`]) unless the caller opts in with
//!   [`ExtraNames::Ignore`] (a labelling of a real run carries many atoms
//!   a single formula does not read);
//! * one atom given twice in a step, under any spelling, is an error
//!   naming both ([`ColumnError::GivenTwice`]), never "last wins".
//!
//! The names are opaque here, as everywhere in this crate: what an atom
//! means is the caller's business.

use panelshield_tri::text::escape;

use crate::{Atom, Formula, Tri};

/// What a name in the trace that the formula does not use is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ExtraNames {
    /// An error naming it: a misspelt atom is caught (the default).
    #[default]
    Reject,
    /// Skipped: the trace may carry atoms of other formulas.
    Ignore,
}

/// Why a step of a named trace does not map to a row.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ColumnError {
    /// The trace names something the formula has no atom for (and extra
    /// names are rejected).
    #[error(
        "trace step {step}: the formula has no atom `{}` (its atoms: {})",
        escape(column),
        list(.atoms)
    )]
    UnknownName {
        /// The step (0-based).
        step: usize,
        /// The name as the trace writes it.
        column: String,
        /// The formula's atoms, printed, in atom order.
        atoms: Vec<String>,
    },
    /// A step that must give every atom a value gives this one none.
    #[error("trace step {step}: no value for atom `{atom}`")]
    MissingAtom {
        /// The step (0-based).
        step: usize,
        /// The atom, printed.
        atom: String,
    },
    /// Two names of one step are the same atom.
    #[error(
        "trace step {step}: atom `{atom}` is given twice (as `{}` and `{}`)",
        escape(first),
        escape(second)
    )]
    GivenTwice {
        /// The step (0-based).
        step: usize,
        /// The atom, printed.
        atom: String,
        /// The first name that gave it, as written.
        first: String,
        /// The second, as written.
        second: String,
    },
}

fn list(atoms: &[String]) -> String {
    if atoms.is_empty() {
        return "none".to_string();
    }
    atoms
        .iter()
        .map(|a| format!("`{a}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Maps named trace steps to the rows of one formula; remembers which
/// atoms some step has named (for a caller that warns about atoms that
/// a listed trace never mentions).
#[derive(Clone, Debug)]
pub struct TraceColumns<'f> {
    formula: &'f Formula,
    extra: ExtraNames,
    named: Vec<bool>,
}

impl<'f> TraceColumns<'f> {
    /// The mapping for `formula`, with `extra` for names it does not use.
    #[must_use]
    pub fn new(formula: &'f Formula, extra: ExtraNames) -> TraceColumns<'f> {
        TraceColumns {
            formula,
            extra,
            named: vec![false; formula.atoms().len()],
        }
    }

    /// The row of step `step` that lists the names true there: every atom
    /// not listed is false.
    pub fn listed<'n>(
        &mut self,
        step: usize,
        names: impl IntoIterator<Item = &'n str>,
    ) -> Result<Vec<Tri>, ColumnError> {
        self.row(step, names.into_iter().map(|n| (n, Tri::True)), true)
    }

    /// The row of step `step` that gives values by name: every atom of the
    /// formula needs one ([`Tri::Unknown`] is a value).
    pub fn valued<'n>(
        &mut self,
        step: usize,
        values: impl IntoIterator<Item = (&'n str, Tri)>,
    ) -> Result<Vec<Tri>, ColumnError> {
        self.row(step, values.into_iter(), false)
    }

    /// The formula's atoms that no step mapped so far has named, in atom
    /// order.
    pub fn unnamed(&self) -> impl Iterator<Item = &'f Atom> + '_ {
        self.formula
            .atoms()
            .iter()
            .zip(&self.named)
            .filter(|&(_, &seen)| !seen)
            .map(|(a, _)| a)
    }

    fn row<'n>(
        &mut self,
        step: usize,
        items: impl Iterator<Item = (&'n str, Tri)>,
        listed: bool,
    ) -> Result<Vec<Tri>, ColumnError> {
        let atoms = self.formula.atoms();
        let mut given: Vec<Option<(Tri, &'n str)>> = vec![None; atoms.len()];
        for (name, t) in items {
            let Some(id) = self.formula.lookup_atom(name) else {
                match self.extra {
                    ExtraNames::Ignore => continue,
                    ExtraNames::Reject => {
                        return Err(ColumnError::UnknownName {
                            step,
                            column: name.to_string(),
                            atoms: atoms.iter().map(ToString::to_string).collect(),
                        });
                    }
                }
            };
            let k = id.index();
            if let Some((_, first)) = given[k] {
                return Err(ColumnError::GivenTwice {
                    step,
                    atom: atoms[k].to_string(),
                    first: first.to_string(),
                    second: name.to_string(),
                });
            }
            given[k] = Some((t, name));
        }
        let mut row = Vec::with_capacity(atoms.len());
        for (k, g) in given.iter().enumerate() {
            match g {
                Some((t, _)) => row.push(*t),
                None if listed => row.push(Tri::False),
                None => {
                    return Err(ColumnError::MissingAtom {
                        step,
                        atom: atoms[k].to_string(),
                    });
                }
            }
        }
        // Only a step that maps marks its atoms as named.
        for (seen, g) in self.named.iter_mut().zip(&given) {
            *seen |= g.is_some();
        }
        Ok(row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Tri::{False as F, True as T, Unknown as U};

    fn f(text: &str) -> Formula {
        crate::parse(text).expect("parses")
    }

    #[test]
    fn listed_steps_make_the_others_false_in_atom_order() {
        let f = f("G (start -> O ready)");
        let mut c = TraceColumns::new(&f, ExtraNames::Reject);
        let i = |n: &str| f.lookup_atom(n).expect("atom").index();
        let row = c.listed(0, ["ready"]).expect("maps");
        assert_eq!((row[i("start")], row[i("ready")]), (F, T));
        let row = c.listed(1, []).expect("maps");
        assert_eq!(row, vec![F, F]);
    }

    #[test]
    fn valued_steps_need_every_atom_and_keep_unknown() {
        let f = f("a & b");
        let mut c = TraceColumns::new(&f, ExtraNames::Reject);
        let a = f.lookup_atom("a").expect("a").index();
        let row = c.valued(0, [("b", U), ("a", T)]).expect("maps");
        assert_eq!((row[a], row[1 - a]), (T, U));
        let e = c.valued(3, [("a", T)]).expect_err("b has no value");
        assert_eq!(
            e,
            ColumnError::MissingAtom {
                step: 3,
                atom: "b".into()
            }
        );
        assert_eq!(e.to_string(), "trace step 3: no value for atom `b`");
    }

    /// A trace's names are input: printed through the one escaping rule,
    /// so a name cannot forge a line or recolour a terminal.
    #[test]
    fn names_from_the_trace_are_printed_escaped() {
        let f = f("F a");
        let e = TraceColumns::new(&f, ExtraNames::Reject)
            .listed(0, ["x\u{1b}[31m\ny\u{202e}"])
            .expect_err("unknown");
        let text = e.to_string();
        assert!(text.contains("`x\\u{1b}[31m\\ny\\u{202e}`"), "{text}");
        assert!(!text.contains(['\u{1b}', '\n', '\u{202e}']), "{text:?}");
    }

    #[test]
    fn an_unknown_name_is_an_error_unless_extras_are_ignored() {
        let f = f("F a");
        let e = TraceColumns::new(&f, ExtraNames::Reject)
            .listed(2, ["typo", "a"])
            .expect_err("typo is not an atom");
        assert_eq!(
            e,
            ColumnError::UnknownName {
                step: 2,
                column: "typo".into(),
                atoms: vec!["a".into()]
            }
        );
        assert_eq!(
            e.to_string(),
            "trace step 2: the formula has no atom `typo` (its atoms: `a`)"
        );
        let e = TraceColumns::new(&f, ExtraNames::Reject)
            .valued(0, [("a", T), ("x", U)])
            .expect_err("x is not an atom");
        assert!(matches!(e, ColumnError::UnknownName { ref column, .. } if column == "x"));
        // Opted in: skipped, in both forms.
        let mut c = TraceColumns::new(&f, ExtraNames::Ignore);
        assert_eq!(c.listed(0, ["typo", "a"]), Ok(vec![T]));
        assert_eq!(c.valued(1, [("x", U), ("a", F)]), Ok(vec![F]));
        // Ignoring extras does not excuse a missing atom.
        assert!(matches!(
            c.valued(2, [("x", T)]),
            Err(ColumnError::MissingAtom { step: 2, .. })
        ));
        let none = crate::parse("true").expect("parses");
        let e = TraceColumns::new(&none, ExtraNames::default())
            .listed(0, ["p"])
            .expect_err("the default rejects");
        assert!(e.to_string().ends_with("(its atoms: none)"), "{e}");
    }

    #[test]
    fn one_atom_twice_under_two_spellings_is_an_error() {
        let f = f("G (speed <= 50)");
        for extra in [ExtraNames::Reject, ExtraNames::Ignore] {
            let e = TraceColumns::new(&f, extra)
                .valued(0, [("speed<=50", F), ("speed <= 50", T)])
                .expect_err("given twice");
            assert_eq!(
                e.to_string(),
                "trace step 0: atom `speed <= 50` is given twice (as `speed<=50` and `speed <= 50`)"
            );
            let e = TraceColumns::new(&f, extra)
                .listed(1, ["speed <= 50", "speed <= 50"])
                .expect_err("listed twice");
            assert!(matches!(e, ColumnError::GivenTwice { step: 1, .. }), "{e}");
        }
    }

    #[test]
    fn unnamed_atoms_are_those_no_mapped_step_named() {
        let f = f("G (start -> O ready) & F stop");
        let mut c = TraceColumns::new(&f, ExtraNames::Ignore);
        let names = |c: &TraceColumns<'_>| c.unnamed().map(ToString::to_string).collect::<Vec<_>>();
        assert_eq!(names(&c), ["start", "ready", "stop"]);
        c.listed(0, ["start", "redy"]).expect("maps");
        assert_eq!(names(&c), ["ready", "stop"]);
        // A step that fails to map marks nothing.
        assert!(c.valued(1, [("ready", T)]).is_err());
        assert_eq!(names(&c), ["ready", "stop"]);
        c.valued(2, [("ready", F), ("start", F), ("stop", U)])
            .expect("maps");
        assert_eq!(names(&c).len(), 0);
    }
}
