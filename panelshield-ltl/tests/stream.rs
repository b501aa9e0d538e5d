//! The owned monitor and the one rule for short rows.

use std::sync::Arc;

use panelshield_ltl::{
    Automaton, PrefixVerdict, StreamMonitor, TraceError, Tri, Verdict, check, holds, parse,
};

/// A struct that keeps monitors across calls, as a streaming integrator's
/// controller does.
struct Session {
    rules: Vec<StreamMonitor>,
}

impl Session {
    fn feed(&mut self, row: &[Tri]) -> Result<Vec<PrefixVerdict>, TraceError> {
        self.rules.iter_mut().map(|m| m.step(row)).collect()
    }
}

#[test]
fn stream_monitor_lives_in_a_struct_and_matches_the_borrowing_monitor() {
    let srcs = ["G (a -> F[0,3] b)", "G (b -> O a)", "a U[1,4] b"];
    let auts: Vec<Arc<Automaton>> = srcs
        .iter()
        .map(|s| Arc::new(Automaton::new(&parse(s).unwrap()).unwrap()))
        .collect();
    let mut s = Session {
        rules: auts
            .iter()
            .map(|a| StreamMonitor::new(Arc::clone(a)))
            .collect(),
    };
    let trace = [
        [Tri::True, Tri::False],
        [Tri::False, Tri::False],
        [Tri::False, Tri::True],
        [Tri::True, Tri::Unknown],
    ];
    for row in &trace {
        s.feed(row).unwrap();
    }
    for (m, a) in s.rules.iter().zip(&auts) {
        let mut cache = a.create_cache();
        assert_eq!(m.finish().unwrap(), a.check(&mut cache, &trace).unwrap());
        assert_eq!(m.steps(), 4);
    }
    // Reset keeps the cache and starts a new trace.
    let m = &mut s.rules[0];
    m.reset();
    assert_eq!(m.finish(), Err(TraceError::Empty));
    let cache = s.rules.pop().unwrap().into_cache();
    let again = StreamMonitor::with_cache(Arc::clone(&auts[2]), cache);
    assert_eq!(again.steps(), 0);
}

#[test]
fn a_short_row_is_an_error_on_every_path() {
    let f = parse("G (a | b)").unwrap();
    let aut = Automaton::new(&f).unwrap();
    let mut cache = aut.create_cache();
    let short: Vec<Vec<Tri>> = vec![vec![Tri::True, Tri::True], vec![Tri::True]];
    let want = TraceError::ShortStep {
        step: 1,
        found: 1,
        expected: 2,
    };
    // The batch paths reject the trace.
    assert_eq!(aut.check(&mut cache, &short), Err(want.clone()));
    assert!(check(&f, &short).is_err());
    assert_eq!(holds(&f, &short, 0), Err(want.clone()));
    // `step` reads the row (missing values unknown, so it cannot approve)
    // and `finish` reports the error; `try_step` refuses at once.
    let mut m = aut.monitor(&mut cache);
    m.step(&short[0]);
    m.step(&short[1]);
    assert_eq!(m.finish(), Err(want.clone()));
    let mut m = aut.monitor(&mut cache);
    m.try_step(&short[0]).unwrap();
    assert_eq!(m.try_step(&short[1]), Err(want.clone()));
    assert_eq!(m.steps(), 1);
    assert_eq!(m.finish().unwrap().verdict, Verdict::Satisfied);
    // A map that points past the global valuation is a short row too.
    let mut m = aut.monitor(&mut cache);
    m.step_mapped(&[Tri::True, Tri::True], &[0, 1]);
    m.step_mapped(&[Tri::True], &[0, 1]);
    assert_eq!(m.finish(), Err(want.clone()));
    // The owned monitor: an error at once.
    let mut s = StreamMonitor::new(Arc::new(aut.clone()));
    s.step(&short[0]).unwrap();
    assert_eq!(s.step(&short[1]), Err(want));
}
