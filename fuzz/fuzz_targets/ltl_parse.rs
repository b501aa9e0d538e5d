//! The parser never panics on any input; on formulas small enough, neither
//! does compiling and monitoring them on a trace made from the input bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;
use panelshield_ltl::{Automaton, Tri, evaluate, parse};

fuzz_target!(|data: &[u8]| {
    // Split: formula text, then trace bytes.
    let cut = data.iter().position(|&b| b == 0).unwrap_or(data.len());
    let Ok(src) = std::str::from_utf8(&data[..cut]) else {
        return;
    };
    let Ok(f) = parse(src) else {
        return;
    };
    // Bound the work per input: small formulas only go through the monitor.
    if f.nodes().len() > 40 || f.atoms().len() > 4 {
        return;
    }
    let bytes = data.get(cut + 1..).unwrap_or(&[]);
    let m = f.atoms().len();
    let trace: Vec<Vec<Tri>> = bytes
        .chunks(m.max(1))
        .take(32)
        .map(|c| {
            (0..m)
                .map(|k| Tri::ALL[usize::from(c.get(k).copied().unwrap_or(0)) % 3])
                .collect()
        })
        .collect();
    let Ok(aut) = Automaton::new(&f) else {
        return;
    };
    let mut cache = aut.create_cache();
    if let Ok(report) = aut.check(&mut cache, &trace) {
        // The monitor's verdict is the reference value.
        let ev = evaluate(&f, &trace).expect("non-empty trace evaluates");
        assert_eq!(
            report.verdict,
            panelshield_ltl::Verdict::from_tri(ev.get(f.root(), 0)),
            "{src}"
        );
    }
});
