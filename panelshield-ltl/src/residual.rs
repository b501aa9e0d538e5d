//! Residual obligations: monotone Boolean functions over positive nodes, in
//! their unique minimal disjunctive normal form.
//!
//! A residual is what is left to satisfy from the current step on: a set of
//! terms, each term a set of positive nodes that must all hold at the
//! current step. Every positive formula built by progression is monotone
//! (negation-free), and a monotone Boolean function has exactly one
//! antichain of minimal terms, so this representation is canonical: two
//! residuals are equal as functions iff their ids are equal. That makes
//! the set of DFA states finite and small.

use std::collections::HashMap;

use crate::pnode::P;

/// Id of an interned residual.
pub(crate) type ResId = u32;
/// The residual with no terms: false.
pub(crate) const RFALSE: ResId = 0;
/// The residual with one empty term: true.
pub(crate) const RTRUE: ResId = 1;

type Term = Box<[P]>;
type Dnf = Box<[Term]>;

#[derive(Clone, Debug)]
pub(crate) struct Residuals {
    list: Vec<Dnf>,
    map: HashMap<Dnf, ResId>,
    and_memo: HashMap<(ResId, ResId), ResId>,
    or_memo: HashMap<(ResId, ResId), ResId>,
}

impl Residuals {
    pub(crate) fn new() -> Residuals {
        let mut r = Residuals {
            list: Vec::new(),
            map: HashMap::new(),
            and_memo: HashMap::new(),
            or_memo: HashMap::new(),
        };
        r.intern(Vec::new());
        r.intern(vec![Vec::new()]);
        r
    }

    pub(crate) fn terms(&self, r: ResId) -> &[Term] {
        self.list.get(r as usize).map_or(&[], |d| &d[..])
    }

    pub(crate) fn len(&self) -> usize {
        self.list.len()
    }

    /// Intern a DNF already in minimal form (terms sorted and deduplicated,
    /// list sorted, no term containing another).
    fn intern(&mut self, terms: Vec<Vec<P>>) -> ResId {
        let dnf: Dnf = terms.into_iter().map(Vec::into_boxed_slice).collect();
        if let Some(&id) = self.map.get(&dnf) {
            return id;
        }
        let id = self.list.len() as ResId;
        self.list.push(dnf.clone());
        self.map.insert(dnf, id);
        id
    }

    pub(crate) fn constant(b: bool) -> ResId {
        if b { RTRUE } else { RFALSE }
    }

    pub(crate) fn single(&mut self, p: P) -> ResId {
        self.intern(vec![vec![p]])
    }

    pub(crate) fn or(&mut self, a: ResId, b: ResId) -> ResId {
        if a == RTRUE || b == RTRUE {
            return RTRUE;
        }
        if a == RFALSE || a == b {
            return b;
        }
        if b == RFALSE {
            return a;
        }
        let key = (a.min(b), a.max(b));
        if let Some(&r) = self.or_memo.get(&key) {
            return r;
        }
        let mut terms: Vec<Vec<P>> = self.terms(a).iter().map(|t| t.to_vec()).collect();
        terms.extend(self.terms(b).iter().map(|t| t.to_vec()));
        let r = self.intern(minimize(terms));
        self.or_memo.insert(key, r);
        r
    }

    pub(crate) fn and(&mut self, a: ResId, b: ResId) -> ResId {
        if a == RFALSE || b == RFALSE {
            return RFALSE;
        }
        if a == RTRUE || a == b {
            return b;
        }
        if b == RTRUE {
            return a;
        }
        let key = (a.min(b), a.max(b));
        if let Some(&r) = self.and_memo.get(&key) {
            return r;
        }
        let mut terms = Vec::with_capacity(self.terms(a).len() * self.terms(b).len());
        for x in self.terms(a) {
            for y in self.terms(b) {
                terms.push(union(x, y));
            }
        }
        let r = self.intern(minimize(terms));
        self.and_memo.insert(key, r);
        r
    }
}

/// Union of two sorted, duplicate-free slices.
fn union(x: &[P], y: &[P]) -> Vec<P> {
    let mut out = Vec::with_capacity(x.len() + y.len());
    let (mut i, mut j) = (0, 0);
    while i < x.len() && j < y.len() {
        match x[i].cmp(&y[j]) {
            std::cmp::Ordering::Less => {
                out.push(x[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(y[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                out.push(x[i]);
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&x[i..]);
    out.extend_from_slice(&y[j..]);
    out
}

/// Whether sorted `small` is a subset of sorted `big`.
fn subset(small: &[P], big: &[P]) -> bool {
    let mut j = 0;
    for &s in small {
        while j < big.len() && big[j] < s {
            j += 1;
        }
        if j == big.len() || big[j] != s {
            return false;
        }
        j += 1;
    }
    true
}

/// Sort, deduplicate and drop every term that contains another (absorption).
fn minimize(mut terms: Vec<Vec<P>>) -> Vec<Vec<P>> {
    terms.sort_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
    terms.dedup();
    let mut kept: Vec<Vec<P>> = Vec::with_capacity(terms.len());
    for t in terms {
        if !kept.iter().any(|k| subset(k, &t)) {
            kept.push(t);
        }
    }
    kept.sort();
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absorption_and_canonical_form() {
        let mut r = Residuals::new();
        let a = r.single(10);
        let b = r.single(11);
        let ab = r.and(a, b);
        // a ∨ (a ∧ b) = a
        assert_eq!(r.or(a, ab), a);
        // (a ∨ b) ∧ a = a
        let a_or_b = r.or(a, b);
        assert_eq!(r.and(a_or_b, a), a);
        // commutativity gives the same id
        assert_eq!(r.or(b, a), a_or_b);
        assert_eq!(r.and(RTRUE, a), a);
        assert_eq!(r.or(RFALSE, b), b);
        assert_eq!(r.and(RFALSE, b), RFALSE);
    }
}
