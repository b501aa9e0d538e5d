//! Parse, print, parse again: the two trees are equal and printing is
//! idempotent.
#![no_main]

use libfuzzer_sys::fuzz_target;
use panelshield_ltl::parse;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(f) = parse(src) else {
        return;
    };
    let printed = f.to_string();
    let g = match parse(&printed) {
        Ok(g) => g,
        Err(e) => panic!("printed form of {src:?} does not parse: {printed:?}: {e}"),
    };
    assert!(f == g, "round trip changed {src:?}: {printed:?}");
    assert_eq!(printed, g.to_string(), "printing is not idempotent");
});
