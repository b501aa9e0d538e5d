//! The spec grounder never panics on any text, on every built-in panel,
//! and every goal it gives compiles against its panel.
#![no_main]

use libfuzzer_sys::fuzz_target;
use panelshield_ir::Panel;
use panelshield_planner::ground::words::{SpecGrounding, ground_words};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for name in panelshield_ir::builtin::NAMES {
        let panel = Panel::builtin(name).expect("a built-in panel loads");
        if let SpecGrounding::Goal(cs) = ground_words(&panel, text) {
            for c in cs {
                assert!(panel.parse_prop(&c.goal).is_ok(), "{text:?}: {}", c.goal);
            }
        }
    }
});
