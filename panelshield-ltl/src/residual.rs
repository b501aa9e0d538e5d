//! Residual obligations: monotone Boolean functions over positive nodes, in
//! their unique minimal disjunctive normal form.
//!
//! A residual is what is left to satisfy from the current step on: a set of
//! terms, each term a set of positive nodes that must all hold at the
//! current step. Every positive formula built by progression is monotone
//! (negation-free), and a monotone Boolean function has exactly one
//! antichain of minimal terms, so this representation is canonical for
//! the nodes taken as independent variables.
//!
//! Nodes are not always independent: `F[0,3] q` implies `F[0,5] q`, and a
//! monitor of `G(p -> F[0,B] q)` collects one such deadline per trigger.
//! So absorption also uses the implications between bounded nodes of the
//! same operator and operands whose windows nest ([`implies`]): inside a
//! term the weaker obligation is dropped (`F[0,3] q ∧ F[0,5] q` is
//! `F[0,3] q`, the earliest pending deadline), and a term that implies
//! another term is dropped from the disjunction. Both rewrites are
//! equivalences, so every residual still denotes exactly the function it
//! was built as; they keep the number of residuals linear in the bound
//! where it was exponential.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};

use crate::pnode::{Arena, P, PK};

/// FxHash-style hasher for the crate's integer-keyed maps (transition
/// table, interning, memos): much cheaper than SipHash, and the keys are
/// not attacker-chosen hash-flooding material (ids the crate assigns).
#[derive(Default, Clone, Copy)]
pub(crate) struct Fx(u64);

impl Hasher for Fx {
    fn finish(&self) -> u64 {
        // The multiply mixes only upwards; hashbrown takes the bucket from
        // the low bits, so bring the well-mixed high bits down.
        self.0.rotate_left(26)
    }
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            let mut w = [0u8; 8];
            w.copy_from_slice(c);
            self.write_u64(u64::from_le_bytes(w));
        }
        for &b in chunks.remainder() {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u32(&mut self, i: u32) {
        self.write_u64(u64::from(i));
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_u128(&mut self, i: u128) {
        self.write_u64(i as u64);
        self.write_u64((i >> 64) as u64);
    }
}

pub(crate) type FxMap<K, V> = HashMap<K, V, BuildHasherDefault<Fx>>;

/// The Fx hash of a value (as the maps above would hash it).
pub(crate) fn fx_hash<T: Hash + ?Sized>(x: &T) -> u64 {
    let mut h = Fx::default();
    x.hash(&mut h);
    h.finish()
}

/// Hash-consing without a second copy of each key: values live once in a
/// list; the map goes from a hash to the newest id with that hash, and
/// ids with the same hash are chained. A lookup takes the value in any
/// borrowed form (a `Vec` of `Vec`s for a boxed DNF) and allocates
/// nothing.
#[derive(Clone, Debug, Default)]
pub(crate) struct HashCons<T> {
    list: Vec<T>,
    heads: FxMap<u64, u32>,
    chain: Vec<u32>,
}

impl<T> HashCons<T> {
    /// The id of a value with hash `h` for which `eq` holds.
    #[inline]
    pub(crate) fn find(&self, h: u64, mut eq: impl FnMut(&T) -> bool) -> Option<u32> {
        let mut id = *self.heads.get(&h)?;
        loop {
            if eq(&self.list[id as usize]) {
                return Some(id);
            }
            id = self.chain[id as usize];
            if id == u32::MAX {
                return None;
            }
        }
    }

    /// Add a value (not present) with hash `h`; its id.
    pub(crate) fn push(&mut self, h: u64, v: T) -> u32 {
        let id = self.list.len() as u32;
        let prev = self.heads.insert(h, id).unwrap_or(u32::MAX);
        self.chain.push(prev);
        self.list.push(v);
        id
    }

    /// The value with id `id`.
    #[inline]
    pub(crate) fn get(&self, id: u32) -> Option<&T> {
        self.list.get(id as usize)
    }

    /// Number of values.
    pub(crate) fn len(&self) -> usize {
        self.list.len()
    }

    /// All values, by id.
    pub(crate) fn iter(&self) -> std::slice::Iter<'_, T> {
        self.list.iter()
    }
}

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
    dnfs: HashCons<Dnf>,
    and_memo: FxMap<(ResId, ResId), ResId>,
    or_memo: FxMap<(ResId, ResId), ResId>,
    single_memo: FxMap<P, ResId>,
}

impl Residuals {
    pub(crate) fn new() -> Residuals {
        let mut r = Residuals {
            dnfs: HashCons::default(),
            and_memo: FxMap::default(),
            or_memo: FxMap::default(),
            single_memo: FxMap::default(),
        };
        r.intern(Vec::new());
        r.intern(vec![Vec::new()]);
        r
    }

    pub(crate) fn terms(&self, r: ResId) -> &[Term] {
        self.dnfs.get(r).map_or(&[], |d| &d[..])
    }

    pub(crate) fn len(&self) -> usize {
        self.dnfs.len()
    }

    /// Intern a DNF already in minimal form (terms sorted and deduplicated,
    /// list sorted, no term containing another).
    fn intern(&mut self, terms: Vec<Vec<P>>) -> ResId {
        // A boxed slice hashes as the slice it holds, so `Vec<Vec<P>>` and
        // `Box<[Box<[P]>]>` of the same terms hash alike.
        let h = fx_hash(&terms[..]);
        let same =
            |d: &Dnf| d.len() == terms.len() && d.iter().zip(&terms).all(|(x, y)| x[..] == y[..]);
        if let Some(id) = self.dnfs.find(h, same) {
            return id;
        }
        let dnf: Dnf = terms.into_iter().map(Vec::into_boxed_slice).collect();
        self.dnfs.push(h, dnf)
    }

    pub(crate) fn constant(b: bool) -> ResId {
        if b { RTRUE } else { RFALSE }
    }

    pub(crate) fn single(&mut self, p: P) -> ResId {
        if let Some(&r) = self.single_memo.get(&p) {
            return r;
        }
        let r = self.intern(vec![vec![p]]);
        self.single_memo.insert(p, r);
        r
    }

    pub(crate) fn or(&mut self, ar: &Arena, a: ResId, b: ResId) -> ResId {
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
        let r = if self.has_bounded(ar, a) || self.has_bounded(ar, b) {
            let mut terms: Vec<Vec<P>> = self.terms(a).iter().map(|t| t.to_vec()).collect();
            terms.extend(self.terms(b).iter().map(|t| t.to_vec()));
            self.intern(minimize(ar, terms))
        } else {
            // Both sides are antichains already: only a term of one side
            // can absorb a term of the other (|a|·|b| subset tests, not a
            // re-minimisation of the union). An equal term is kept once.
            let (ta, tb) = (self.terms(a), self.terms(b));
            let mut terms: Vec<Vec<P>> = Vec::with_capacity(ta.len() + tb.len());
            for x in ta {
                if !tb.iter().any(|y| y[..] != x[..] && subset(y, x)) {
                    terms.push(x.to_vec());
                }
            }
            for y in tb {
                if !ta.iter().any(|x| subset(x, y)) {
                    terms.push(y.to_vec());
                }
            }
            terms.sort();
            self.intern(terms)
        };
        self.or_memo.insert(key, r);
        r
    }

    /// The disjunction of all of `rs`, interned once (a chain of binary
    /// `or`s would intern every intermediate residual).
    pub(crate) fn or_many(&mut self, ar: &Arena, rs: &[ResId]) -> ResId {
        let mut live: Vec<ResId> = Vec::with_capacity(rs.len());
        for &r in rs {
            if r == RTRUE {
                return RTRUE;
            }
            if r != RFALSE && !live.contains(&r) {
                live.push(r);
            }
        }
        match live.len() {
            0 => return RFALSE,
            1 => return live[0],
            2 => return self.or(ar, live[0], live[1]),
            _ => {}
        }
        let mut terms: Vec<Vec<P>> = Vec::new();
        for &r in &live {
            terms.extend(self.terms(r).iter().map(|t| t.to_vec()));
        }
        self.intern(minimize(ar, terms))
    }

    /// Whether a node of residual `r` is a bounded one (for which
    /// absorption needs the implication rules, not only subsets).
    fn has_bounded(&self, ar: &Arena, r: ResId) -> bool {
        self.terms(r).iter().flatten().any(|&o| {
            matches!(
                ar.kind(o),
                PK::FB(..) | PK::GB(..) | PK::UB(..) | PK::RB(..)
            )
        })
    }

    pub(crate) fn and(&mut self, ar: &Arena, a: ResId, b: ResId) -> ResId {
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
        let r = self.intern(minimize(ar, terms));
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

/// Whether node `a` implies node `b` at every step of every finite trace,
/// by a syntactic rule: equal nodes, or bounded nodes of one operator over
/// the same operands whose windows nest (the existential ones `F[..]`,
/// `U[..]` get weaker with a wider window, the universal ones `G[..]`,
/// `R[..]` stronger), or a bounded node against its unbounded form.
/// Sound, not complete: `false` only means "not known".
pub(crate) fn implies(ar: &Arena, a: P, b: P) -> bool {
    use PK::*;
    if a == b {
        return true;
    }
    match (ar.kind(a), ar.kind(b)) {
        (FB(x, l1, h1), FB(y, l2, h2)) => x == y && l2 <= l1 && h1 <= h2,
        (GB(x, l1, h1), GB(y, l2, h2)) => x == y && l1 <= l2 && h2 <= h1,
        (UB(x, u, l1, h1), UB(y, v, l2, h2)) => x == y && u == v && l2 <= l1 && h1 <= h2,
        (RB(x, u, l1, h1), RB(y, v, l2, h2)) => x == y && u == v && l1 <= l2 && h2 <= h1,
        (FB(x, ..), F(y)) | (G(x), GB(y, ..)) => x == y,
        (UB(x, u, ..), U(y, v)) | (R(x, u), RB(y, v, ..)) => x == y && u == v,
        _ => false,
    }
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

/// Whether the conjunction `t` implies the conjunction `k`: every node of
/// `k` is implied by some node of `t` (the subset test when no bounded
/// nodes are involved).
fn term_implies(ar: &Arena, t: &[P], k: &[P]) -> bool {
    k.iter().all(|&o| t.iter().any(|&s| implies(ar, s, o)))
}

/// The family of node `p` for [`implies`]: a node implies another node
/// only within its family (a bounded node and its unbounded form over the
/// same operands are one; any other node is a family of its own, implied
/// only by itself).
fn family(ar: &Arena, p: P) -> u64 {
    use PK::*;
    match ar.kind(p) {
        FB(x, ..) | F(x) => fx_hash(&(1u8, x)),
        GB(x, ..) | G(x) => fx_hash(&(2u8, x)),
        UB(x, u, ..) | U(x, u) => fx_hash(&(3u8, x, u)),
        RB(x, u, ..) | R(x, u) => fx_hash(&(4u8, x, u)),
        _ => fx_hash(&(0u8, p)),
    }
}

/// A 64-bit summary of the families of a term's nodes: if `t` implies `k`
/// ([`term_implies`]), every bit of `signature(k)` is set in
/// `signature(t)`.
fn signature(ar: &Arena, t: &[P]) -> u64 {
    t.iter()
        .fold(0, |acc, &p| acc | 1u64 << (family(ar, p) >> 58))
}

/// Above this many nodes in a term (or terms in a residual) implication
/// is found through an [`ImplIndex`] instead of testing every pair: a
/// monitor of `G(F[B,B] p)` carries `B` pending deadlines, none implying
/// another, and the pairwise tests made building its `B` states cubic.
const INDEX_MIN: usize = 32;

/// Drop every node of a sorted term that another node of it implies.
fn reduce_term(ar: &Arena, t: &mut Vec<P>) {
    if t.len() < 2 {
        return;
    }
    let keep = if t.len() <= INDEX_MIN {
        kept_pairwise(ar, t)
    } else {
        kept_indexed(ar, t)
    };
    let mut i = 0;
    t.retain(|_| {
        i += 1;
        keep[i - 1]
    });
}

/// For each node of a term, whether no other node implies it (ties to the
/// earlier), by testing every pair.
fn kept_pairwise(ar: &Arena, t: &[P]) -> Vec<bool> {
    t.iter()
        .enumerate()
        .map(|(i, &o)| {
            !t.iter()
                .enumerate()
                .any(|(j, &s)| j != i && implies(ar, s, o) && (!implies(ar, o, s) || j < i))
        })
        .collect()
}

/// [`kept_pairwise`] through an [`ImplIndex`].
fn kept_indexed(ar: &Arena, t: &[P]) -> Vec<bool> {
    let index = ImplIndex::new(ar, t.iter().enumerate().map(|(i, &o)| (o, i as u32)));
    t.iter()
        .enumerate()
        .map(|(i, &o)| {
            !index.any_stronger(ar, o, |s, j| {
                j as usize != i && (!implies(ar, o, s) || (j as usize) < i)
            })
        })
        .collect()
}

/// Which way a bounded family's implication runs: for `F[..]` / `U[..]`
/// a narrower window implies a wider one and the bounded node implies the
/// unbounded one; for `G[..]` / `R[..]` a wider window implies a narrower
/// one and the unbounded node implies every bounded one.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Dir {
    Exists,
    Forall,
}

/// A node's place in a bounded family: the family's key, its direction,
/// and the window (`None` for the unbounded member).
fn window(ar: &Arena, p: P) -> Option<(FamilyKey, Dir, Option<Window>)> {
    use PK::*;
    const NO: P = P::MAX;
    Some(match ar.kind(p) {
        FB(x, l, h) => ((1, x, NO), Dir::Exists, Some((l, h))),
        F(x) => ((1, x, NO), Dir::Exists, None),
        UB(x, u, l, h) => ((3, x, u), Dir::Exists, Some((l, h))),
        U(x, u) => ((3, x, u), Dir::Exists, None),
        GB(x, l, h) => ((2, x, NO), Dir::Forall, Some((l, h))),
        G(x) => ((2, x, NO), Dir::Forall, None),
        RB(x, u, l, h) => ((4, x, u), Dir::Forall, Some((l, h))),
        R(x, u) => ((4, x, u), Dir::Forall, None),
        _ => return None,
    })
}

/// A bounded family: the operator (1 `F`, 2 `G`, 3 `U`, 4 `R`) and its
/// operands (`P::MAX` for the missing second one).
type FamilyKey = (u8, P, P);

/// A bounded node's window `[lo, hi]`.
type Window = (u32, u32);

/// One bounded family's members in an [`ImplIndex`].
#[derive(Default)]
struct Family {
    /// `(lo, hi, node, owner)`, sorted.
    bounded: Vec<(u32, u32, P, u32)>,
    /// `max_hi[i]`: the largest `hi` of `bounded[..=i]`.
    max_hi: Vec<u32>,
    /// The unbounded member's `(node, owner)`s.
    unbounded: Vec<(P, u32)>,
}

/// Nodes (each with an owner: its position in a term, or the term it
/// keys) indexed for [`implies`] queries: the nodes a given node implies,
/// or that imply it, without a scan of all of them. Every query visits
/// exactly the indexed nodes `implies` relates to the given one (and a few
/// windows of the same family the interval bounds cannot skip).
struct ImplIndex {
    exact: FxMap<P, Vec<u32>>,
    families: FxMap<FamilyKey, Family>,
}

impl ImplIndex {
    fn new(ar: &Arena, items: impl Iterator<Item = (P, u32)>) -> ImplIndex {
        let mut exact: FxMap<P, Vec<u32>> = FxMap::default();
        let mut families: FxMap<FamilyKey, Family> = FxMap::default();
        for (p, owner) in items {
            exact.entry(p).or_default().push(owner);
            if let Some((key, _, win)) = window(ar, p) {
                let fam = families.entry(key).or_default();
                match win {
                    Some((l, h)) => fam.bounded.push((l, h, p, owner)),
                    None => fam.unbounded.push((p, owner)),
                }
            }
        }
        for fam in families.values_mut() {
            fam.bounded.sort_unstable();
            let mut m = 0;
            fam.max_hi = fam
                .bounded
                .iter()
                .map(|&(_, h, ..)| {
                    m = m.max(h);
                    m
                })
                .collect();
        }
        ImplIndex { exact, families }
    }

    /// Whether some indexed node `k` with `implies(s, k)` has an owner for
    /// which `f(k, owner)` holds.
    fn any_weaker(&self, ar: &Arena, s: P, mut f: impl FnMut(P, u32) -> bool) -> bool {
        if self
            .exact
            .get(&s)
            .is_some_and(|o| o.iter().any(|&j| f(s, j)))
        {
            return true;
        }
        let Some((key, dir, win)) = window(ar, s) else {
            return false;
        };
        let Some(fam) = self.families.get(&key) else {
            return false;
        };
        match (dir, win) {
            // A narrower window implies a wider one, and the unbounded node.
            (Dir::Exists, Some((l, h))) => {
                fam.unbounded.iter().any(|&(k, j)| f(k, j))
                    || containing(fam, l, h).any(|(k, j)| f(k, j))
            }
            // The unbounded node implies only itself.
            (Dir::Exists, None) => false,
            // A wider window implies a narrower one.
            (Dir::Forall, Some((l, h))) => contained(fam, l, h).any(|(k, j)| f(k, j)),
            // The unbounded node implies every bounded one.
            (Dir::Forall, None) => fam.bounded.iter().any(|&(_, _, k, j)| f(k, j)),
        }
    }

    /// Whether some indexed node `s` with `implies(s, o)` has an owner for
    /// which `f(s, owner)` holds.
    fn any_stronger(&self, ar: &Arena, o: P, mut f: impl FnMut(P, u32) -> bool) -> bool {
        if self
            .exact
            .get(&o)
            .is_some_and(|v| v.iter().any(|&j| f(o, j)))
        {
            return true;
        }
        let Some((key, dir, win)) = window(ar, o) else {
            return false;
        };
        let Some(fam) = self.families.get(&key) else {
            return false;
        };
        match (dir, win) {
            (Dir::Exists, Some((l, h))) => contained(fam, l, h).any(|(k, j)| f(k, j)),
            (Dir::Exists, None) => fam.bounded.iter().any(|&(_, _, k, j)| f(k, j)),
            (Dir::Forall, Some((l, h))) => {
                fam.unbounded.iter().any(|&(k, j)| f(k, j))
                    || containing(fam, l, h).any(|(k, j)| f(k, j))
            }
            (Dir::Forall, None) => false,
        }
    }
}

/// The bounded members of `fam` whose window contains `[l, h]`
/// (`lo <= l` and `hi >= h`): from the last `lo <= l` back while some
/// earlier window still reaches `h`.
fn containing(fam: &Family, l: u32, h: u32) -> impl Iterator<Item = (P, u32)> + '_ {
    let end = fam.bounded.partition_point(|&(lo, ..)| lo <= l);
    (0..end)
        .rev()
        .take_while(move |&i| fam.max_hi[i] >= h)
        .map(move |i| fam.bounded[i])
        .filter(move |&(_, hi, ..)| hi >= h)
        .map(|(_, _, k, j)| (k, j))
}

/// The bounded members of `fam` whose window lies within `[l, h]`
/// (`lo >= l` and `hi <= h`).
fn contained(fam: &Family, l: u32, h: u32) -> impl Iterator<Item = (P, u32)> + '_ {
    let start = fam.bounded.partition_point(|&(lo, ..)| lo < l);
    fam.bounded[start..]
        .iter()
        .take_while(move |&&(lo, ..)| lo <= h)
        .filter(move |&&(_, hi, ..)| hi <= h)
        .map(|&(_, _, k, j)| (k, j))
}

/// For each term, whether it implies another one not already dropped
/// (ties to the earlier), by testing every pair: the terms [`minimize`]
/// drops. `sigs` are the terms' [`signature`]s.
fn absorbed_pairwise(ar: &Arena, terms: &[Vec<P>], sigs: &[u64]) -> Vec<bool> {
    let n = terms.len();
    let mut dropped = vec![false; n];
    for i in 0..n {
        for j in 0..n {
            if i != j
                && !dropped[j]
                && sigs[j] & !sigs[i] == 0
                && term_implies(ar, &terms[i], &terms[j])
                && (!term_implies(ar, &terms[j], &terms[i]) || j < i)
            {
                dropped[i] = true;
                break;
            }
        }
    }
    dropped
}

/// For each term, whether it implies another one (ties to the earlier):
/// [`absorbed_pairwise`], found by looking up, for each node of a
/// term, the terms whose first node it implies (a term `j` implied by
/// term `i` has its first node implied by some node of `i`).
///
/// Equal to the pairwise loop of [`minimize`], which skips terms already
/// dropped: [`term_implies`] is transitive, so a term that implies a
/// dropped term implies the kept term that dropped it.
fn absorbed(ar: &Arena, terms: &[Vec<P>], sigs: &[u64]) -> Vec<bool> {
    if let Some(e) = terms.iter().position(Vec::is_empty) {
        // The empty term (true) is implied by every term and implies none
        // but itself; the terms are deduplicated, so it is the only one.
        return (0..terms.len()).map(|i| i != e).collect();
    }
    let index = ImplIndex::new(ar, terms.iter().enumerate().map(|(j, t)| (t[0], j as u32)));
    (0..terms.len())
        .map(|i| {
            terms[i].iter().any(|&s| {
                index.any_weaker(ar, s, |_, j| {
                    let j = j as usize;
                    j != i
                        && sigs[j] & !sigs[i] == 0
                        && term_implies(ar, &terms[i], &terms[j])
                        && (!term_implies(ar, &terms[j], &terms[i]) || j < i)
                })
            })
        })
        .collect()
}

/// Reduce every term, sort, deduplicate and drop every term that implies
/// another one (absorption: `x ∨ (x ∧ y)` is `x`).
fn minimize(ar: &Arena, mut terms: Vec<Vec<P>>) -> Vec<Vec<P>> {
    let bounded = terms.iter().flatten().any(|&o| {
        matches!(
            ar.kind(o),
            PK::FB(..) | PK::GB(..) | PK::UB(..) | PK::RB(..)
        )
    });
    if !bounded {
        // Without bounded nodes `implies` is equality: plain absorption,
        // shorter terms first (only a shorter term can be a subset).
        terms.sort_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
        terms.dedup();
        let mut kept: Vec<Vec<P>> = Vec::with_capacity(terms.len());
        for t in terms {
            if !kept.iter().any(|k| subset(k, &t)) {
                kept.push(t);
            }
        }
        kept.sort();
        return kept;
    }
    for t in &mut terms {
        reduce_term(ar, t);
    }
    terms.sort_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
    terms.dedup();
    let n = terms.len();
    // `term_implies(t, k)` needs every family of `k` among those of `t`:
    // a bit test rejects most pairs before the node-by-node check, which
    // made this quadratic loop the whole cost of building the states of
    // formulas with bounded operators under `<->`.
    let sigs: Vec<u64> = terms.iter().map(|t| signature(ar, t)).collect();
    let dropped = if n <= INDEX_MIN {
        absorbed_pairwise(ar, &terms, &sigs)
    } else {
        absorbed(ar, &terms, &sigs)
    };
    let mut kept: Vec<Vec<P>> = terms
        .into_iter()
        .zip(dropped)
        .filter_map(|(t, d)| (!d).then_some(t))
        .collect();
    kept.sort();
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absorption_and_canonical_form() {
        let ar = Arena::new();
        let ar = &ar;
        let mut r = Residuals::new();
        let a = r.single(10);
        let b = r.single(11);
        let ab = r.and(ar, a, b);
        // a ∨ (a ∧ b) = a
        assert_eq!(r.or(ar, a, ab), a);
        // (a ∨ b) ∧ a = a
        let a_or_b = r.or(ar, a, b);
        assert_eq!(r.and(ar, a_or_b, a), a);
        // commutativity gives the same id
        assert_eq!(r.or(ar, b, a), a_or_b);
        assert_eq!(r.and(ar, RTRUE, a), a);
        assert_eq!(r.or(ar, RFALSE, b), b);
        assert_eq!(r.and(ar, RFALSE, b), RFALSE);
    }

    /// The indexed implication queries drop exactly what the pairwise
    /// tests drop, on random nodes of every bounded family (windows that
    /// nest, overlap and coincide, unbounded members, unrelated nodes).
    #[test]
    fn indexed_absorption_is_pairwise_absorption() {
        use proptest::prelude::*;
        let mut ar = Arena::new();
        let (a, b) = (ar.mk(PK::Lit(0)), ar.mk(PK::Lit(1)));
        let mut pool = vec![a, b];
        for l in 0..6u32 {
            for h in l..8u32 {
                pool.push(ar.mk(PK::FB(a, l, h)));
                pool.push(ar.mk(PK::GB(a, l, h)));
                pool.push(ar.mk(PK::UB(a, b, l, h)));
                pool.push(ar.mk(PK::RB(b, a, l, h)));
                pool.push(ar.mk(PK::FB(b, l, h)));
            }
        }
        for k in [
            PK::F(a),
            PK::G(a),
            PK::U(a, b),
            PK::R(b, a),
            PK::F(b),
            PK::X(a),
        ] {
            pool.push(ar.mk(k));
        }
        pool.sort_unstable();
        pool.dedup();
        let pool_len = pool.len();
        let pick = move |ix: Vec<usize>| -> Vec<P> {
            let mut t: Vec<P> = ix.iter().map(|&i| pool[i % pool_len]).collect();
            t.sort_unstable();
            t.dedup();
            t
        };
        let term = proptest::collection::vec(0..1000usize, 0..4).prop_map(pick.clone());
        let terms = proptest::collection::vec(term, 0..90);
        let one = proptest::collection::vec(0..1000usize, 0..90).prop_map(pick);
        proptest!(ProptestConfig::with_cases(300), |(t in one, mut ts in terms)| {
            prop_assert_eq!(kept_indexed(&ar, &t), kept_pairwise(&ar, &t));
            for t in &mut ts {
                reduce_term(&ar, t);
            }
            ts.sort_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
            ts.dedup();
            let sigs: Vec<u64> = ts.iter().map(|t| signature(&ar, t)).collect();
            prop_assert_eq!(absorbed(&ar, &ts, &sigs), absorbed_pairwise(&ar, &ts, &sigs));
        });
    }
}
