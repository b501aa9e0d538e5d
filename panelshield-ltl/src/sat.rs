//! Satisfiability, implication and consistency, from the same automaton.
//!
//! All questions are about finite, non-empty, two-valued traces (every atom
//! true or false at every step), with atoms as independent propositions:
//! `speed <= 50` and `speed <= 60` are unrelated here. A caller that knows
//! constraints between atoms can conjoin them as formulas first.

use crate::Tri;
use crate::ast::Formula;
use crate::automaton::{Automaton, CompileError};

/// Whether some finite non-empty two-valued trace satisfies `f`.
///
/// # Errors
/// [`CompileError`] if `f` cannot be compiled.
pub fn is_satisfiable(f: &Formula) -> Result<bool, CompileError> {
    let aut = Automaton::new(f)?;
    let mut cache = aut.create_cache();
    let s = aut.start_state();
    Ok(aut.is_live(&mut cache, s))
}

/// A two-valued trace satisfying `f` (one `bool` per atom per step, in
/// `f.atoms()` order), or `None` if `f` is unsatisfiable: a shortest one
/// unless the search for it passes its budget ([`Automaton::witness`]).
///
/// # Errors
/// [`CompileError`] if `f` cannot be compiled.
pub fn find_model(f: &Formula) -> Result<Option<Vec<Vec<bool>>>, CompileError> {
    let aut = Automaton::new(f)?;
    let mut cache = aut.create_cache();
    let s = aut.start_state();
    Ok(aut.witness(&mut cache, s).map(|w| {
        w.into_iter()
            .map(|step| step.into_iter().map(|v| v == Tri::True).collect())
            .collect()
    }))
}

/// Whether every finite two-valued trace that satisfies `a` satisfies `b`
/// (atoms are matched by their text across the two formulas).
///
/// # Errors
/// [`CompileError`] if `a & !b` cannot be compiled.
pub fn implies(a: &Formula, b: &Formula) -> Result<bool, CompileError> {
    let nb = b.negated();
    let both = Formula::conjunction(&[a, &nb]).unwrap_or_else(|| a.clone());
    Ok(!is_satisfiable(&both)?)
}

/// Whether `a` and `b` hold on exactly the same finite two-valued traces.
///
/// # Errors
/// [`CompileError`] as for [`implies`].
pub fn equivalent(a: &Formula, b: &Formula) -> Result<bool, CompileError> {
    Ok(implies(a, b)? && implies(b, a)?)
}

/// Whether some finite two-valued trace satisfies all of `formulas` at
/// once (true for an empty list). `false` means the rule set is
/// inconsistent: no plan can satisfy every rule.
///
/// # Errors
/// [`CompileError`] if the conjunction cannot be compiled.
pub fn jointly_satisfiable(formulas: &[&Formula]) -> Result<bool, CompileError> {
    match Formula::conjunction(formulas) {
        Some(f) => is_satisfiable(&f),
        None => Ok(true),
    }
}

/// Whether no finite two-valued trace satisfies both `a` and `b`.
///
/// # Errors
/// [`CompileError`] as for [`jointly_satisfiable`].
pub fn are_disjoint(a: &Formula, b: &Formula) -> Result<bool, CompileError> {
    Ok(!jointly_satisfiable(&[a, b])?)
}
