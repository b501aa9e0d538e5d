//! Property tests against the reference semantics, with deeper formulas and
//! longer traces than the exhaustive sweeps. The number of cases comes from
//! `PROPTEST_CASES` (proptest reads it); failures are persisted under
//! `panelshield-ltl/proptest-regressions/`.

mod common;

use common::oracle::{Oracle, Reach};
use common::{THREE, TWO, letters};
use panelshield_ltl::{
    Automaton, Formula, PrefixVerdict, Tri, Verdict, ViolationKind, evaluate, holds, parse,
};
use proptest::prelude::*;

fn bounds() -> impl Strategy<Value = String> {
    (0u32..3, 0u32..3).prop_map(|(a, d)| format!("[{a},{}]", a + d))
}

fn unary_op() -> impl Strategy<Value = String> {
    prop_oneof![
        prop_oneof![
            Just("!"),
            Just("~"),
            Just("X"),
            Just("WX"),
            Just("N"),
            Just("F"),
            Just("<>"),
            Just("G"),
            Just("[]"),
            Just("Y"),
            Just("Z"),
            Just("WY"),
            Just("O"),
            Just("H"),
        ]
        .prop_map(String::from),
        (
            prop_oneof![Just("F"), Just("G"), Just("O"), Just("H")],
            bounds()
        )
            .prop_map(|(o, b)| format!("{o}{b}")),
    ]
}

fn binary_op() -> impl Strategy<Value = String> {
    prop_oneof![
        prop_oneof![
            Just("&"),
            Just("&&"),
            Just("|"),
            Just("||"),
            Just("->"),
            Just("<->"),
            Just("U"),
            Just("R"),
            Just("W"),
            Just("M"),
            Just("S"),
            Just("T"),
        ]
        .prop_map(String::from),
        bounds().prop_map(|b| format!("U{b}")),
    ]
}

/// Fully parenthesised formula text over three atoms (one a comparison).
fn formula(depth: u32) -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        4 => Just("a"),
        4 => Just("b"),
        2 => Just("speed <= 50 Hz"),
        1 => Just("true"),
        1 => Just("false"),
        1 => Just("last"),
        1 => Just("end"),
    ]
    .prop_map(String::from);
    leaf.prop_recursive(depth, 48, 2, |inner| {
        prop_oneof![
            (unary_op(), inner.clone()).prop_map(|(op, x)| format!("{op} ({x})")),
            (binary_op(), inner.clone(), inner).prop_map(|(op, x, y)| format!("({x}) {op} ({y})")),
        ]
    })
}

/// Fully parenthesised formula text whose only atom is `atom` (or none):
/// conjuncts over different atoms are independent, so a conjunction of
/// them is monitored as a product of DFAs.
fn formula_over(atom: &'static str, depth: u32) -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        6 => Just(atom),
        1 => Just("true"),
        1 => Just("false"),
        2 => Just("last"),
        1 => Just("end"),
    ]
    .prop_map(String::from);
    leaf.prop_recursive(depth, 24, 2, |inner| {
        prop_oneof![
            (unary_op(), inner.clone()).prop_map(|(op, x)| format!("{op} ({x})")),
            (binary_op(), inner.clone(), inner).prop_map(|(op, x, y)| format!("({x}) {op} ({y})")),
        ]
    })
}

fn tri(unknown_weight: u32) -> impl Strategy<Value = Tri> {
    prop_oneof![
        10 => Just(Tri::False),
        10 => Just(Tri::True),
        unknown_weight => Just(Tri::Unknown),
    ]
}

fn trace(max_len: usize, unknown_weight: u32) -> impl Strategy<Value = Vec<Vec<Tri>>> {
    prop::collection::vec(prop::collection::vec(tri(unknown_weight), 3), 1..=max_len)
}

fn cut(f: &Formula, t: &[Vec<Tri>]) -> Vec<Vec<Tri>> {
    t.iter().map(|s| s[..f.atoms().len()].to_vec()).collect()
}

/// Most successor guesses the tableau oracle may search per column (about
/// three quarters of the three-valued cases the boundary limit admits stay
/// under it; the slowest then takes tens of milliseconds, optimised).
const ORACLE_GUESSES: usize = 243;

/// Run the monitor and compare everything the reference can decide.
fn check_against_reference(f: &Formula, t: &[Vec<Tri>]) -> Result<(), TestCaseError> {
    let aut = Automaton::new(f).unwrap();
    let mut cache = aut.create_cache();
    let mut verdicts = Vec::new();
    let mut states = Vec::new();
    {
        let mut m = aut.monitor(&mut cache);
        for (i, s) in t.iter().enumerate() {
            verdicts.push(m.step(s));
            states.push(m.state());
            // Incremental vs batch: the running report equals a fresh run on the prefix.
            let running = m.finish().unwrap();
            let h = holds(f, &t[..=i], 0).unwrap();
            prop_assert_eq!(
                running.verdict,
                Verdict::from_tri(h),
                "verdict on prefix {}",
                i
            );
        }
    }
    let has_unknown = t.iter().flatten().any(|v| *v == Tri::Unknown);
    // Live prefixes must have a witness continuation that the reference accepts.
    for (i, (&v, &s)) in verdicts.iter().zip(&states).enumerate() {
        if v != PrefixVerdict::ViolatedForGood {
            let w = aut.witness(&mut cache, s);
            prop_assert!(w.is_some(), "live state without witness at {}", i);
            let mut ext = t[..=i].to_vec();
            ext.extend(w.unwrap());
            prop_assert_eq!(
                holds(f, &ext, 0).unwrap(),
                Tri::True,
                "witness at {} fails",
                i
            );
        }
        // Once bad, always bad.
        if i > 0 && verdicts[i - 1] == PrefixVerdict::ViolatedForGood {
            prop_assert_eq!(v, PrefixVerdict::ViolatedForGood);
        }
    }
    // Bad prefixes: exact check with the tableau oracle when it is cheap.
    // It is exponential twice over: the prefix columns enumerate |dom| to
    // the boundary size, and every successor column is searched over
    // guesses for all future nodes (|dom| to their number). Without the
    // second bound a case with 9 future nodes took 51 s (optimised), and
    // the test's time varied from run to run with the random formulas.
    let oracle = Oracle::new(f);
    let dom = if has_unknown { THREE } else { TWO };
    let limit = if has_unknown { 5 } else { 7 };
    let guesses = u32::try_from(oracle.future_len())
        .ok()
        .and_then(|n| dom.len().checked_pow(n))
        .unwrap_or(usize::MAX);
    if oracle.boundary_size() <= limit && guesses <= ORACLE_GUESSES {
        let mut reach = Reach::new(&oracle, letters(f.atoms().len(), TWO), dom);
        for (i, &v) in verdicts.iter().enumerate() {
            let cols = oracle.prefix_columns(&t[..=i], &[Tri::True], dom);
            let bad = !reach.any(&cols);
            prop_assert_eq!(
                v == PrefixVerdict::ViolatedForGood,
                bad,
                "bad prefix at {}",
                i
            );
        }
    }
    // Final report shape.
    let r = aut.check(&mut cache, t).unwrap();
    let h = holds(f, t, 0).unwrap();
    let first_bad = verdicts
        .iter()
        .position(|v| *v == PrefixVerdict::ViolatedForGood);
    let last = t.len() - 1;
    match h {
        Tri::True => prop_assert_eq!((r.earliest_violation, r.kind), (None, None)),
        Tri::False => prop_assert_eq!(
            (r.earliest_violation, r.kind),
            match first_bad {
                Some(i) => (Some(i), Some(ViolationKind::Prefix)),
                None => (Some(last), Some(ViolationKind::End)),
            }
        ),
        Tri::Unknown => prop_assert_eq!(
            (r.earliest_violation, r.kind),
            (
                Some(first_bad.unwrap_or(last)),
                Some(ViolationKind::Ambiguous)
            )
        ),
    }
    // The linear-time evaluator agrees with the definitions everywhere.
    let ev = evaluate(f, t).unwrap();
    for p in 0..t.len() {
        prop_assert_eq!(ev.get(f.root(), p), holds(f, t, p).unwrap());
    }
    Ok(())
}

fn report(src: &str, t: &[Vec<Tri>]) -> (Verdict, Option<usize>, Option<ViolationKind>) {
    let f = parse(src).unwrap();
    let aut = Automaton::new(&f).unwrap();
    let mut cache = aut.create_cache();
    // Valuations are by atom name, so reorder the columns a, b, speed.
    let names = ["a", "b", "speed <= 50 Hz"];
    let t: Vec<Vec<Tri>> = t
        .iter()
        .map(|s| {
            f.atoms()
                .iter()
                .map(|a| {
                    s[names
                        .iter()
                        .position(|n| f.lookup_atom(n) == f.lookup_atom(&a.to_string()))
                        .unwrap()]
                })
                .collect()
        })
        .collect();
    let r = aut.check(&mut cache, &t).unwrap();
    (r.verdict, r.earliest_violation, r.kind)
}

/// `PROPTEST_CASES` if set, else `default` (chosen so the suite stays fast
/// in debug builds; CI can raise it).
fn cases(default: u32) -> ProptestConfig {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default);
    ProptestConfig::with_cases(n)
}

proptest! {
    #![proptest_config(cases(64))]

    #[test]
    fn monitor_matches_reference_two_valued(src in formula(6), t in trace(10, 0)) {
        let f = parse(&src).unwrap();
        check_against_reference(&f, &cut(&f, &t))?;
    }

    #[test]
    fn monitor_matches_reference_three_valued(src in formula(5), t in trace(8, 3)) {
        let f = parse(&src).unwrap();
        check_against_reference(&f, &cut(&f, &t))?;
    }

    #[test]
    fn long_traces(src in formula(4), t in trace(40, 1)) {
        let f = parse(&src).unwrap();
        let t = cut(&f, &t);
        let aut = Automaton::new(&f).unwrap();
        let mut cache = aut.create_cache();
        let r = aut.check(&mut cache, &t).unwrap();
        prop_assert_eq!(r.verdict, Verdict::from_tri(holds(&f, &t, 0).unwrap()));
    }

    /// Semantically equal formulas get identical reports (verdict, index,
    /// kind): the language, and so every bad prefix, is the same.
    #[test]
    fn metamorphic_equivalences(x in formula(3), y in formula(3), t in trace(8, 2)) {
        let pairs = [
            (x.clone(), format!("!!({x})")),
            (format!("F ({x})"), format!("!G !({x})")),
            (format!("G ({x})"), format!("!F !({x})")),
            (format!("({x}) -> ({y})"), format!("!({x}) | ({y})")),
            (format!("({x}) W ({y})"), format!("({y}) R (({x}) | ({y}))")),
            (format!("({x}) M ({y})"), format!("({y}) U (({x}) & ({y}))")),
            (format!("!(({x}) U ({y}))"), format!("!({x}) R !({y})")),
            (format!("!(({x}) S ({y}))"), format!("!({x}) T !({y})")),
            (format!("WX ({x})"), format!("!X !({x})")),
            (format!("Z ({x})"), format!("!Y !({x})")),
            (format!("O ({x})"), format!("true S ({x})")),
            (format!("F[0,2] ({x})"), format!("({x}) | X ({x}) | X X ({x})")),
            (format!("G[1,2] ({x})"), format!("WX ({x}) & WX WX ({x})")),
            (format!("O[1,2] ({x})"), format!("Y ({x}) | Y Y ({x})")),
        ];
        for (p, q) in pairs {
            prop_assert_eq!(report(&p, &t), report(&q, &t), "{} vs {}", p, q);
        }
    }

}

proptest! {
    #![proptest_config(cases(128))]

    /// Conjunctions of subformulas over disjoint atoms (split into groups,
    /// one DFA each, combined on the fly) against the reference: the
    /// verdict on every prefix, witnesses for every live prefix, and the
    /// exact bad prefixes (tableau oracle) where it is cheap. The
    /// subformulas include `last` and `end`, so the groups can constrain
    /// the trace length in ways that contradict each other.
    #[test]
    fn independent_conjunctions_match_reference(
        x in formula_over("a", 2),
        y in formula_over("b", 2),
        z in formula_over("speed <= 50 Hz", 1),
        three in any::<bool>(),
        t in trace(8, 2),
    ) {
        let src = if three {
            format!("({x}) & ({y}) & ({z})")
        } else {
            format!("({x}) & ({y})")
        };
        let f = parse(&src).unwrap();
        check_against_reference(&f, &cut(&f, &t))?;
    }
}

proptest! {
    #![proptest_config(cases(256))]

    #[test]
    fn printer_round_trip(src in formula(7)) {
        let f = parse(&src).unwrap();
        let printed = f.to_string();
        let g = parse(&printed).unwrap();
        prop_assert_eq!(&f, &g, "{}", printed);
        prop_assert_eq!(printed, g.to_string());
    }

    #[test]
    fn parser_never_panics(s in "[ a-zXFGUWRMYZOHSTN!~&|<>=()\\[\\],0-9.%/-]{0,40}") {
        if let Ok(f) = parse(&s) {
            prop_assert_eq!(parse(&f.to_string()).unwrap(), f);
        }
    }
}
