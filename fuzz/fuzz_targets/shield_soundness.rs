//! Checker soundness: the input bytes choose a small random panel (TOML
//! through the real loader), LTL rules, an optional `[fsm]` table, a
//! snapshot and a plan; the shield's verdict, violations and earliest index
//! must equal the naive reference checker's. The generator and the
//! reference are `panelshield_test_support::soundness`, shared with
//! `panelshield-repair/tests/soundness.rs`, the
//! proptest that drives the same check on the stable toolchain.
#![no_main]

use libfuzzer_sys::fuzz_target;

use panelshield_test_support::soundness;

fuzz_target!(|data: &[u8]| {
    if let Err(e) = soundness::check_bytes(data) {
        panic!("{e}");
    }
});
