//! Differential soundness test of the shield: random small panels (as TOML
//! through the real loader), rules, `[fsm]` tables, snapshots and plans;
//! the shield's verdict, every violation's index, tag and rule, and the
//! earliest index must equal a naive reference checker's
//! (`panelshield_test_support::soundness` says how the reference is built). The same
//! generator drives the cargo-fuzz target `shield_soundness`.
//!
//! Scaled by `PROPTEST_CASES` (CI: 256).

use panelshield_test_support::soundness;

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
    fn shield_agrees_with_the_naive_reference(bytes in proptest::collection::vec(any::<u8>(), 0..1024)) {
        if let Err(e) = soundness::check_bytes(&bytes) {
            prop_assert!(false, "{}", e);
        }
    }
}

/// The all-zero input is the simplest case (one boolean, no controls, one
/// rule): the generator and the reference must handle it.
#[test]
fn the_simplest_case_agrees() {
    soundness::check_bytes(&[]).unwrap();
}

/// SplitMix64's output function: a well-mixed byte stream from a seed.
fn splitmix(x: &mut u64) -> u8 {
    *x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) as u8
}

/// The generator reaches every feature the reference models: on a fixed
/// batch of pseudo-random inputs, each kind of outcome occurs.
#[test]
fn the_generator_covers_every_outcome() {
    use panelshield_test_support::soundness::{Case, Coverage, Src};
    let mut cov = Coverage::default();
    let mut used = Vec::new();
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    for _ in 0..400 {
        let bytes: Vec<u8> = (0..4096).map(|_| splitmix(&mut x)).collect();
        let mut src = Src::new(&bytes);
        cov.add(&Case::generate(&mut src));
        used.push(src.consumed());
    }
    used.sort_unstable();
    eprintln!(
        "{cov:?}\nbytes used: median {}, max {}",
        used[used.len() / 2],
        used[used.len() - 1]
    );
    let (often, some) = (cov.cases / 20, cov.cases / 50);
    for (what, n, enough) in [
        ("with an [fsm] table", cov.with_fsm, often),
        ("refused", cov.refused, often),
        ("safe", cov.safe, often),
        ("with an ambiguous observation", cov.init, often),
        ("with an LTL violation inside the run", cov.ltl_inner, often),
        ("with an LTL violation at its end", cov.ltl_end, often),
        ("with an FSM violation at a step", cov.fsm_steps, often),
        (
            "with a variable made unknown by a step",
            cov.unknown_after_step,
            some,
        ),
    ] {
        assert!(n >= enough, "only {n} of {} cases {what}", cov.cases);
    }
}
