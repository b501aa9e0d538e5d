//! Bounded operators against a deliberately naive evaluator.
//!
//! `naive` below is written straight from the quantifier definitions in
//! the crate documentation, with signed step arithmetic and explicit
//! "does step `j` exist" tests, and shares nothing with `semantics.rs` or
//! the monitor. Every bounded operator (`F[a,b]`, `G[a,b]`, `O[a,b]`,
//! `H[a,b]`, `U[a,b]`; `G`/`H` are the weak forms, vacuously true on an
//! empty window) is checked with every bound `a <= b <= 6`:
//!
//! * the reference [`holds`] and the linear [`evaluate`] at every step
//!   against `naive` (Kleene three-valued; `holds` at the first and last
//!   step only on traces longer than 6, it is quadratic), on every
//!   three-valued trace of up to 8 steps for the unary operators, and up to
//!   6 steps for `U[a,b]` (two atoms: 9 letters a step), plus random
//!   three-valued traces of up to 8 steps and random nestings of bounded
//!   and unbounded operators, past inside future and future inside past
//!   (property tests);
//! * the monitor's final verdict and earliest violation index against
//!   `naive` and a naive bad-prefix search (see [`naive_bad`]) on every
//!   three-valued trace of up to 7 steps (one atom), 4 (two) or 3 (three).
//!
//! Those are the lengths of the full sweep, `PANELSHIELD_LTL_FULL=1 cargo
//! test --release -p panelshield-ltl --test bounded` (CI runs it); the
//! plain debug run stops two steps earlier (6 / 4 for the reference, 5 / 3
//! / 2 for the monitor) to keep the suite fast.
//!
//! Regression: `p U[3,3] q` on a one-step trace used to panic in
//! `evaluate` (the window's end ran past the trace and read the row of
//! another node for shorter overruns).

mod common;

use common::full;

use panelshield_ltl::{Automaton, Formula, Tri, Verdict, ViolationKind, evaluate, holds, parse};
use proptest::prelude::*;

/// A formula of the naive language.
#[derive(Clone, Debug)]
enum N {
    Atom(usize),
    Not(Box<N>),
    And(Box<N>, Box<N>),
    Implies(Box<N>, Box<N>),
    F(Box<N>),
    G(Box<N>),
    O(Box<N>),
    H(Box<N>),
    FB(i64, i64, Box<N>),
    GB(i64, i64, Box<N>),
    OB(i64, i64, Box<N>),
    HB(i64, i64, Box<N>),
    UB(i64, i64, Box<N>, Box<N>),
}

const NAMES: [&str; 3] = ["p", "q", "r"];

impl N {
    fn text(&self) -> String {
        match self {
            N::Atom(k) => NAMES[*k].to_string(),
            N::Not(a) => format!("!({})", a.text()),
            N::And(a, b) => format!("({}) & ({})", a.text(), b.text()),
            N::Implies(a, b) => format!("({}) -> ({})", a.text(), b.text()),
            N::F(a) => format!("F ({})", a.text()),
            N::G(a) => format!("G ({})", a.text()),
            N::O(a) => format!("O ({})", a.text()),
            N::H(a) => format!("H ({})", a.text()),
            N::FB(lo, hi, a) => format!("F[{lo},{hi}] ({})", a.text()),
            N::GB(lo, hi, a) => format!("G[{lo},{hi}] ({})", a.text()),
            N::OB(lo, hi, a) => format!("O[{lo},{hi}] ({})", a.text()),
            N::HB(lo, hi, a) => format!("H[{lo},{hi}] ({})", a.text()),
            N::UB(lo, hi, a, b) => format!("({}) U[{lo},{hi}] ({})", a.text(), b.text()),
        }
    }

    /// Polarity of every atom: bit 0 positive occurrence, bit 1 negative.
    fn polarity(&self, neg: bool, out: &mut [u8; 3]) {
        match self {
            N::Atom(k) => out[*k] |= if neg { 2 } else { 1 },
            N::Not(a) => a.polarity(!neg, out),
            N::Implies(a, b) => {
                a.polarity(!neg, out);
                b.polarity(neg, out);
            }
            N::And(a, b) | N::UB(_, _, a, b) => {
                a.polarity(neg, out);
                b.polarity(neg, out);
            }
            N::F(a)
            | N::G(a)
            | N::O(a)
            | N::H(a)
            | N::FB(_, _, a)
            | N::GB(_, _, a)
            | N::OB(_, _, a)
            | N::HB(_, _, a) => a.polarity(neg, out),
        }
    }

    /// Sum of the upper bounds: the future reach of the formula's windows.
    fn reach(&self) -> i64 {
        match self {
            N::Atom(_) => 0,
            N::Not(a) | N::F(a) | N::G(a) | N::O(a) | N::H(a) | N::OB(_, _, a) | N::HB(_, _, a) => {
                a.reach()
            }
            N::And(a, b) | N::Implies(a, b) => a.reach().max(b.reach()),
            N::FB(_, hi, a) | N::GB(_, hi, a) => hi + a.reach(),
            N::UB(_, hi, a, b) => hi + a.reach().max(b.reach()),
        }
    }
}

fn or_all(it: impl Iterator<Item = Tri>) -> Tri {
    let mut acc = Tri::False;
    for t in it {
        acc = match (acc, t) {
            (Tri::True, _) | (_, Tri::True) => Tri::True,
            (Tri::False, Tri::False) => Tri::False,
            _ => Tri::Unknown,
        };
    }
    acc
}

fn not(t: Tri) -> Tri {
    match t {
        Tri::True => Tri::False,
        Tri::False => Tri::True,
        Tri::Unknown => Tri::Unknown,
    }
}

fn and_all(it: impl Iterator<Item = Tri>) -> Tri {
    not(or_all(it.map(not)))
}

/// The value of `f` at step `i` of `t` (one value per atom `p q r`),
/// from the definitions; steps outside `0..n` do not exist.
fn naive(f: &N, t: &[[Tri; 3]], i: i64) -> Tri {
    let n = t.len() as i64;
    let exists = |j: i64| 0 <= j && j < n;
    match f {
        N::Atom(k) => t[i as usize][*k],
        N::Not(a) => not(naive(a, t, i)),
        N::And(a, b) => and_all([naive(a, t, i), naive(b, t, i)].into_iter()),
        N::Implies(a, b) => or_all([not(naive(a, t, i)), naive(b, t, i)].into_iter()),
        N::F(a) => or_all((i..n).map(|j| naive(a, t, j))),
        N::G(a) => and_all((i..n).map(|j| naive(a, t, j))),
        N::O(a) => or_all((0..=i).map(|j| naive(a, t, j))),
        N::H(a) => and_all((0..=i).map(|j| naive(a, t, j))),
        N::FB(lo, hi, a) => or_all(
            (i + lo..=i + hi)
                .filter(|&j| exists(j))
                .map(|j| naive(a, t, j)),
        ),
        N::GB(lo, hi, a) => and_all(
            (i + lo..=i + hi)
                .filter(|&j| exists(j))
                .map(|j| naive(a, t, j)),
        ),
        N::OB(lo, hi, a) => or_all(
            (i - hi..=i - lo)
                .filter(|&j| exists(j))
                .map(|j| naive(a, t, j)),
        ),
        N::HB(lo, hi, a) => and_all(
            (i - hi..=i - lo)
                .filter(|&j| exists(j))
                .map(|j| naive(a, t, j)),
        ),
        N::UB(lo, hi, a, b) => or_all((i + lo..=i + hi).filter(|&j| exists(j)).map(|j| {
            and_all(std::iter::once(naive(b, t, j)).chain((i..j).map(|k| naive(a, t, k))))
        })),
    }
}

/// Whether the prefix `t` is bad for `f` (no continuation makes `f` true
/// at step 0), for a formula in which every atom occurs with one polarity
/// (`best` gives each atom its favourable value) and no unbounded future
/// operator occurs.
///
/// Kleene connectives are monotone in the truth order, so among the
/// continuations of one length the all-`best` one gives the greatest
/// value; and the value at step 0 reads only steps up to `reach`, so
/// continuations longer than `reach + 1` steps past the prefix cannot
/// change it. So it suffices to try the all-`best` continuation of every
/// length up to that.
fn naive_bad(f: &N, t: &[[Tri; 3]], best: [Tri; 3]) -> bool {
    let mut ext = t.to_vec();
    for _ in 0..=f.reach() + 2 {
        if naive(f, &ext, 0) == Tri::True {
            return false;
        }
        ext.push(best);
    }
    true
}

/// The monitor's expected report on `t`, from `naive` and `naive_bad`.
fn expected(
    f: &N,
    t: &[[Tri; 3]],
    best: [Tri; 3],
) -> (Verdict, Option<usize>, Option<ViolationKind>) {
    let v = Verdict::from_tri(naive(f, t, 0));
    let first_bad = (0..t.len()).find(|&i| naive_bad(f, &t[..=i], best));
    let last = t.len() - 1;
    match v {
        Verdict::Satisfied => (v, None, None),
        Verdict::Violated => match first_bad {
            Some(i) => (v, Some(i), Some(ViolationKind::Prefix)),
            None => (v, Some(last), Some(ViolationKind::End)),
        },
        Verdict::Unknown => (
            v,
            Some(first_bad.unwrap_or(last)),
            Some(ViolationKind::Ambiguous),
        ),
    }
}

/// `t` in the formula's atom order.
fn rows(f: &Formula, t: &[[Tri; 3]]) -> Vec<Vec<Tri>> {
    let ids: Vec<usize> = f
        .atoms()
        .iter()
        .map(|a| NAMES.iter().position(|n| *n == a.name).unwrap())
        .collect();
    t.iter()
        .map(|s| ids.iter().map(|&k| s[k]).collect())
        .collect()
}

/// `holds` at every step and `evaluate` at the root against `naive`.
fn check_reference(n: &N, f: &Formula, t: &[[Tri; 3]]) -> Result<(), String> {
    let r = rows(f, t);
    let ev = evaluate(f, &r).map_err(|e| e.to_string())?;
    let last = t.len() - 1;
    for i in 0..t.len() {
        let want = naive(n, t, i as i64);
        let e = ev.get(f.root(), i);
        // `holds` rebuilds its whole table per call: on the longest traces
        // ask it at the two ends (where windows are clipped) only.
        let h = if t.len() <= 6 || i == 0 || i == last {
            holds(f, &r, i).map_err(|e| e.to_string())?
        } else {
            e
        };
        if h != want || e != want {
            return Err(format!(
                "{} on {t:?} at step {i}: naive {want}, holds {h}, evaluate {e}",
                n.text()
            ));
        }
    }
    Ok(())
}

/// The monitor against `naive` (verdict) and `naive_bad` (index), when the
/// formula's polarity allows the naive bad-prefix search.
fn check_monitor(
    n: &N,
    f: &Formula,
    aut: &Automaton,
    cache: &mut panelshield_ltl::Cache,
    t: &[[Tri; 3]],
) -> Result<(), String> {
    let r = rows(f, t);
    let rep = aut.check(cache, &r).map_err(|e| e.to_string())?;
    let got = (rep.verdict, rep.earliest_violation, rep.kind);
    let mut pol = [0u8; 3];
    n.polarity(false, &mut pol);
    let want = if pol.iter().all(|&p| p != 3) {
        let best = pol.map(|p| if p == 2 { Tri::False } else { Tri::True });
        expected(n, t, best)
    } else {
        let v = Verdict::from_tri(naive(n, t, 0));
        (v, got.1, got.2)
    };
    if got.0 != want.0 || got != want {
        return Err(format!(
            "{} on {t:?}: monitor {got:?}, naive {want:?}",
            n.text()
        ));
    }
    Ok(())
}

fn p() -> Box<N> {
    Box::new(N::Atom(0))
}
fn q() -> Box<N> {
    Box::new(N::Atom(1))
}

/// Every bounded operator form with bounds `lo..=hi`, as the root, negated
/// and under `G`/`F` with a trigger.
fn bounded_forms(lo: i64, hi: i64) -> Vec<N> {
    type Make = fn(i64, i64, Box<N>) -> N;
    let unary: [Make; 4] = [N::FB, N::GB, N::OB, N::HB];
    let mut out = Vec::new();
    for mk in unary {
        out.push(mk(lo, hi, p()));
    }
    out.push(N::UB(lo, hi, p(), q()));
    out
}

/// All three-valued traces of `len` steps over atoms `0..m` (others false).
fn all_traces(m: usize, len: usize) -> Vec<Vec<[Tri; 3]>> {
    let mut out: Vec<Vec<[Tri; 3]>> = vec![Vec::new()];
    for _ in 0..len {
        let mut next = Vec::new();
        for t in &out {
            for code in 0..3usize.pow(m as u32) {
                let mut s = [Tri::False; 3];
                let mut c = code;
                for v in s.iter_mut().take(m) {
                    *v = Tri::ALL[c % 3];
                    c /= 3;
                }
                let mut t2 = t.clone();
                t2.push(s);
                next.push(t2);
            }
        }
        out = next;
    }
    out
}

#[test]
fn until_window_past_the_end_does_not_panic() {
    for src in [
        "p U[3,3] q",
        "p U[4,4] q",
        "p U[6,6] q",
        "p U[1,1] q",
        "p U[2,5] q",
    ] {
        let f = parse(src).unwrap();
        for len in 1..=3 {
            let t = vec![vec![Tri::True, Tri::True]; len];
            let e = evaluate(&f, &t).unwrap();
            let h = holds(&f, &t, 0).unwrap();
            assert_eq!(e.get(f.root(), 0), h, "{src} on {len} steps");
        }
    }
    // A one-step trace: the window [3,3] lies past the end, so the strong
    // bounded until is false (no step in the window exists).
    let f = parse("p U[3,3] q").unwrap();
    let r = panelshield_ltl::check(&f, &[vec![Tri::True, Tri::True]]).unwrap();
    assert_eq!(r.report.verdict, Verdict::Violated);
}

/// Every bounded form with bounds `lo <= hi <= 6`, with its atom count.
fn bounded_jobs() -> Vec<(N, usize)> {
    let mut jobs = Vec::new();
    for hi in 0..=6 {
        for lo in 0..=hi {
            for n in bounded_forms(lo, hi) {
                let m = if matches!(n, N::UB(..)) { 2 } else { 1 };
                jobs.push((n, m));
            }
        }
    }
    jobs
}

#[test]
fn every_bounded_operator_matches_naive_exhaustively() {
    common::par_for_each(&bounded_jobs(), |&(ref n, m)| {
        let max_len = match (m, full()) {
            (2, true) => 6,
            (2, false) => 4,
            (_, true) => 8,
            (_, false) => 6,
        };
        let f = parse(&n.text()).unwrap();
        for len in 1..=max_len {
            for t in all_traces(m, len) {
                check_reference(n, &f, &t).unwrap();
            }
        }
    });
}

#[test]
fn monitor_on_bounded_operators_matches_naive_exhaustively() {
    common::par_for_each(&bounded_jobs(), |&(ref base, m)| {
        // As the root, negated, and under a trigger (`G(q -> φ)`, with `φ`
        // over `p` only, or `r` triggering an until).
        let trig = if m == 2 { N::Atom(2) } else { N::Atom(1) };
        let forms = [
            base.clone(),
            N::Not(Box::new(base.clone())),
            N::GB(
                0,
                2,
                Box::new(N::Implies(Box::new(trig), Box::new(base.clone()))),
            ),
        ];
        for n in forms {
            let f = parse(&n.text()).unwrap();
            let aut = Automaton::new(&f).unwrap();
            let mut cache = aut.create_cache();
            let atoms = f.atoms().len();
            let max_len = match (atoms, full()) {
                (1, true) => 7,
                (1, false) => 5,
                (2, true) => 4,
                (2, false) => 3,
                (_, true) => 3,
                (_, false) => 2,
            };
            for len in 1..=max_len {
                for t in all_traces(atoms.max(m), len) {
                    check_monitor(&n, &f, &aut, &mut cache, &t).unwrap();
                }
            }
        }
    });
}

fn bound() -> impl Strategy<Value = (i64, i64)> {
    (0i64..=6, 0i64..=6).prop_map(|(a, b)| (a.min(b), a.max(b)))
}

/// Random formulas mixing bounded and unbounded, past and future operators.
fn formula(depth: u32) -> BoxedStrategy<N> {
    let leaf = (0usize..3).prop_map(N::Atom).boxed();
    leaf.prop_recursive(depth, 24, 2, |inner| {
        prop_oneof![
            inner.clone().prop_map(|a| N::Not(Box::new(a))),
            (inner.clone(), inner.clone()).prop_map(|(a, c)| N::And(Box::new(a), Box::new(c))),
            (inner.clone(), inner.clone()).prop_map(|(a, c)| N::Implies(Box::new(a), Box::new(c))),
            inner.clone().prop_map(|a| N::F(Box::new(a))),
            inner.clone().prop_map(|a| N::G(Box::new(a))),
            inner.clone().prop_map(|a| N::O(Box::new(a))),
            inner.clone().prop_map(|a| N::H(Box::new(a))),
            (bound(), inner.clone()).prop_map(|((l, h), a)| N::FB(l, h, Box::new(a))),
            (bound(), inner.clone()).prop_map(|((l, h), a)| N::GB(l, h, Box::new(a))),
            (bound(), inner.clone()).prop_map(|((l, h), a)| N::OB(l, h, Box::new(a))),
            (bound(), inner.clone()).prop_map(|((l, h), a)| N::HB(l, h, Box::new(a))),
            (bound(), inner.clone(), inner).prop_map(|((l, h), a, c)| N::UB(
                l,
                h,
                Box::new(a),
                Box::new(c)
            )),
        ]
    })
    .boxed()
}

fn trace(max: usize) -> impl Strategy<Value = Vec<[Tri; 3]>> {
    let tri = prop_oneof![Just(Tri::False), Just(Tri::True), Just(Tri::Unknown)];
    prop::collection::vec([tri.clone(), tri.clone(), tri], 1..=max)
}

fn cases(default: u32) -> ProptestConfig {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default);
    ProptestConfig::with_cases(n)
}

proptest! {
    #![proptest_config(cases(256))]

    #[test]
    fn until_in_matches_naive_on_random_traces((lo, hi) in bound(), t in trace(8)) {
        let n = N::UB(lo, hi, p(), q());
        let f = parse(&n.text()).unwrap();
        check_reference(&n, &f, &t).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn nested_formulas_match_naive(n in formula(4), t in trace(8)) {
        let f = parse(&n.text()).unwrap();
        check_reference(&n, &f, &t).map_err(TestCaseError::fail)?;
        let aut = Automaton::new(&f).unwrap();
        let mut cache = aut.create_cache();
        let has_unbounded_future = n.text().contains("F (") || n.text().contains("G (");
        if has_unbounded_future {
            // The naive bad-prefix search needs a bounded future; check the
            // verdict only.
            let r = aut.check(&mut cache, &rows(&f, &t)).unwrap();
            prop_assert_eq!(r.verdict, Verdict::from_tri(naive(&n, &t, 0)), "{}", n.text());
        } else {
            check_monitor(&n, &f, &aut, &mut cache, &t).map_err(TestCaseError::fail)?;
        }
    }
}
