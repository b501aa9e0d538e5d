//! Soundness of the monitor against the reference semantics, on formulas
//! and three-valued traces decoded from random bytes: the same check
//! ([`selfcheck::check_monitor`]) and the same decoder
//! ([`selfcheck::decode`]) as the fuzz target
//! `fuzz/fuzz_targets/ltl_soundness.rs`, which needs a nightly toolchain;
//! this property test runs it on stable.
//!
//! `PROPTEST_CASES` sets the number of cases (CI: 256 in the debug run);
//! with `PANELSHIELD_LTL_FULL=1` (CI runs it in release mode) there are
//! 8 times as many (run through `panelshield_test_support::scaled`:
//! proptest's macro would reset the count to `PROPTEST_CASES`). Formulas
//! are at most 4 operators deep in both runs: at depth 5 about one case in
//! 10⁴ nests bounded windows so that the monitor's residuals grow to
//! thousands of terms, and such a case took from 10 s to over 6 minutes
//! (optimised) to build its states, which made the run's time a lottery.
//! Those cases are a cost, not a soundness, question; the hot-path
//! benchmarks are where they belong.
//! Failures are persisted under
//! `proptest-regressions/`; any found is also kept below as a regression
//! test with its root cause.

mod common;

use common::full;

use panelshield_ltl::{Tri, parse, selfcheck};
use proptest::prelude::*;

use panelshield_test_support::scaled;

#[test]
fn monitor_claims_hold_by_the_reference() {
    let cases = if full() {
        scaled::scaled(8, 1, 1)
    } else {
        scaled::base()
    };
    scaled::run(
        "proptest-regressions/soundness.txt",
        cases,
        prop::collection::vec(any::<u8>(), 8..96),
        |data| {
            if let Some((f, trace)) = selfcheck::decode(&data, 4) {
                selfcheck::check_monitor(&f, &trace, 3).map_err(TestCaseError::fail)?;
            }
            Ok(())
        },
    );
}

/// Regressions and hand-picked shapes: bounded windows past the end of
/// short traces, triggers under `G`, past windows.
#[test]
fn known_shapes() {
    let cases: &[(&str, &[&[u8]])] = &[
        ("a U[3,3] b", &[&[1, 1]]),
        ("a U[4,4] b", &[&[1, 1], &[0, 1]]),
        ("G (a -> F[0,3] b)", &[&[1, 0], &[0, 0], &[0, 2], &[0, 0]]),
        ("G (a -> F[1,3] b)", &[&[1, 1], &[0, 0], &[1, 0], &[0, 1]]),
        ("O[0,5] a", &[&[0]]),
        (
            "G (a -> O[2,4] b)",
            &[&[0, 1], &[0, 0], &[0, 0], &[1, 0], &[1, 2]],
        ),
        ("G (a -> H[1,3] b)", &[&[0, 1], &[0, 1], &[1, 1], &[1, 0]]),
        ("F[0,4] G[0,4] a", &[&[1], &[0], &[1], &[1], &[1]]),
        ("G F[0,2] a", &[&[0], &[0], &[1], &[0], &[0], &[0]]),
    ];
    for (src, rows) in cases {
        let f = parse(src).unwrap();
        let trace: Vec<Vec<Tri>> = rows
            .iter()
            .map(|r| r.iter().map(|&v| Tri::ALL[usize::from(v)]).collect())
            .collect();
        selfcheck::check_monitor(&f, &trace, 4).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// A witness search that built the states within 8 steps of a live state
/// breadth-first: on this decoded case (a depth-5 formula whose bounded
/// operators nest under `R` and `U`) it built 3.6·10⁶ states, 177 s
/// optimised, and the randomized test above took minutes on the seeds that
/// drew shapes like it. The search now gives up on a shortest witness
/// after a budget and walks live states depth-first: the count below is
/// what is built, not a time.
#[test]
fn witness_search_builds_few_states() {
    let data: &[u8] = &[
        23, 19, 19, 181, 62, 12, 210, 151, 230, 113, 111, 69, 5, 151, 78, 150, 201, 28, 112, 182,
        91, 113, 229, 106, 230, 11, 137, 140, 131, 48, 132, 11, 5, 17, 147, 228, 7, 187, 64, 6, 22,
        188, 145, 144, 243, 170, 197, 228, 17, 79, 141, 42, 34, 74, 34, 88, 154, 85, 37, 1, 177,
        176, 147, 240, 119, 53, 25, 69, 125, 61, 243, 156, 43, 201, 184, 177, 54, 148, 177,
    ];
    let (f, trace) = selfcheck::decode(data, 5).unwrap();
    let aut = panelshield_ltl::Automaton::new(&f).unwrap();
    let mut cache = aut.create_cache();
    let mut m = aut.monitor(&mut cache);
    m.step(&trace[0]);
    let s = m.state();
    let w = aut
        .witness(&mut cache, s)
        .expect("the first prefix is live");
    let built = aut.state_count(&cache);
    assert!(
        built < 100_000,
        "{built} states built for a witness of {}",
        w.len()
    );
    let mut ext = trace[..1].to_vec();
    ext.extend(w);
    assert_eq!(panelshield_ltl::holds(&f, &ext, 0).unwrap(), Tri::True);
}
