//! Differential soundness test of the shield: random small panels (as TOML
//! through the real loader), rules, `[fsm]` tables, snapshots and plans;
//! the shield's verdict, every violation's index, tag and rule, and the
//! earliest index must equal a naive reference checker's
//! (`common/soundness.rs` says how the reference is built). The same
//! generator drives the cargo-fuzz target `shield_soundness`.
//!
//! Scaled by `PROPTEST_CASES` (CI: 256).

mod common;

use proptest::prelude::*;

fn config() -> ProptestConfig {
    ProptestConfig {
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct(
                "proptest-regressions/soundness.txt",
            ),
        )),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn shield_agrees_with_the_naive_reference(bytes in proptest::collection::vec(any::<u8>(), 0..320)) {
        if let Err(e) = common::soundness::check_bytes(&bytes) {
            prop_assert!(false, "{}", e);
        }
    }
}

/// The all-zero input is the simplest case (one boolean, no controls, one
/// rule): the generator and the reference must handle it.
#[test]
fn the_simplest_case_agrees() {
    common::soundness::check_bytes(&[]).unwrap();
}

/// The generator reaches every feature the reference models: on a fixed
/// batch of pseudo-random inputs, each kind of outcome occurs.
#[test]
fn the_generator_covers_every_outcome() {
    use common::soundness::{Case, Coverage, Src};
    let mut cov = Coverage::default();
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    for _ in 0..400 {
        let bytes: Vec<u8> = (0..320)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 24) as u8
            })
            .collect();
        cov.add(&Case::generate(&mut Src::new(&bytes)));
    }
    eprintln!("{cov:?}");
    let enough = cov.cases / 20;
    for (what, n) in [
        ("with an [fsm] table", cov.with_fsm),
        ("refused", cov.refused),
        ("safe", cov.safe),
        ("with an ambiguous observation", cov.init),
        ("with an LTL violation inside the run", cov.ltl_inner),
        ("with an LTL violation at its end", cov.ltl_end),
        ("with an FSM violation at a step", cov.fsm_steps),
        (
            "with a variable made unknown by a step",
            cov.unknown_after_step,
        ),
    ] {
        assert!(n >= enough, "only {n} of {} cases {what}", cov.cases);
    }
}
