//! Soundness of the monitor against the reference semantics, on formulas
//! and three-valued traces decoded from random bytes: the same check
//! ([`selfcheck::check_monitor`]) and the same decoder
//! ([`selfcheck::decode`]) as the fuzz target
//! `fuzz/fuzz_targets/ltl_soundness.rs`, which needs a nightly toolchain;
//! this property test runs it on stable.
//!
//! `PROPTEST_CASES` sets the number of cases (CI: 256 in the debug run);
//! with `PANELSHIELD_LTL_FULL=1` (CI runs it in release mode) there are
//! 8 times as many, with deeper formulas (run through
//! `panelshield_test_support::scaled`: proptest's macro would reset the
//! count to `PROPTEST_CASES`).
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
    let (cases, depth) = if full() {
        (scaled::scaled(8, 1, 1), 5)
    } else {
        (scaled::base(), 4)
    };
    scaled::run(
        "proptest-regressions/soundness.txt",
        cases,
        prop::collection::vec(any::<u8>(), 8..96),
        |data| {
            if let Some((f, trace)) = selfcheck::decode(&data, depth) {
                selfcheck::check_monitor(&f, &trace, 3).map_err(TestCaseError::fail)?;
            }
            Ok(())
        },
    );
}

/// Regressions and the shapes of issue 15: bounded windows past the end of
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
