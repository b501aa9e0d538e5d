//! Checker soundness: a formula and a three-valued trace decoded from the
//! input bytes; every claim of the monitor (final verdict, prefix verdicts,
//! earliest violation index and kind) is checked against the reference
//! semantics by `panelshield_ltl::selfcheck::check_monitor`. The same check
//! runs on stable as the property test `panelshield-ltl/tests/soundness.rs`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use panelshield_ltl::selfcheck;

fuzz_target!(|data: &[u8]| {
    if let Some((f, trace)) = selfcheck::decode(data, 5) {
        if let Err(e) = selfcheck::check_monitor(&f, &trace, 3) {
            panic!("{e}");
        }
    }
});
