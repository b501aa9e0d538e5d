//! Property tests that run a *fraction* of `PROPTEST_CASES`.
//!
//! The `proptest!` macro passes its configuration through proptest's
//! `contextualize_config`, which replaces `cases` by `PROPTEST_CASES`
//! whenever that variable is set. A heavy property that asks for "a
//! sixteenth of the configured count" therefore silently ran the whole
//! count as soon as the variable was set (as CI does), and a "full" run
//! asking for eight times the count ran it once. The properties here run
//! their strategy through a [`TestRunner`] instead, which takes the count
//! as given; the other settings (seed, shrinking) still come from the
//! environment through `Config::default()`.

use proptest::strategy::Strategy;
use proptest::test_runner::{Config, FileFailurePersistence, TestCaseResult, TestRunner};

/// The suite's base count: `PROPTEST_CASES` when set (and a number), else
/// proptest's default of 256.
pub fn base() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(256)
}

/// `base() * num / den`, rounded up, and at least `min`.
pub fn scaled(num: u32, den: u32, min: u32) -> u32 {
    let n = u64::from(base()) * u64::from(num);
    let n = n.div_ceil(u64::from(den.max(1)));
    u32::try_from(n).unwrap_or(u32::MAX).max(min)
}

/// Runs `test` on exactly `cases` values drawn from `strategy` (plus any
/// failures persisted in `regressions`, a path relative to the package,
/// replayed first); panics with the minimal failing input, like the
/// `proptest!` macro.
pub fn run<S: Strategy>(
    regressions: &'static str,
    cases: u32,
    strategy: S,
    test: impl Fn(S::Value) -> TestCaseResult,
) {
    let config = Config {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(regressions))),
        ..Config::default()
    };
    let mut runner = TestRunner::new(config);
    if let Err(e) = runner.run(&strategy, test) {
        panic!("{e}\n{runner}");
    }
}
