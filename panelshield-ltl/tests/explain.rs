//! Explanations and reports on hand-written panel traces, and trace errors.

use panelshield_ltl::{
    Automaton, Formula, TraceError, Tri, Verdict, ViolationKind, check, explain, holds, parse,
};

/// A trace from the set of atoms true at each step (others false), with
/// `?name` for unknown.
fn trace(f: &Formula, steps: &[&[&str]]) -> Vec<Vec<Tri>> {
    steps
        .iter()
        .map(|s| {
            let mut v = vec![Tri::False; f.atoms().len()];
            for name in *s {
                let (name, val) = match name.strip_prefix('?') {
                    Some(n) => (n, Tri::Unknown),
                    None => (*name, Tri::True),
                };
                v[f.lookup_atom(name).unwrap().index()] = val;
            }
            v
        })
        .collect()
}

/// (verdict, earliest index, kind, (subformula, cause, step)).
type Outcome = (
    Verdict,
    Option<usize>,
    Option<ViolationKind>,
    Option<(String, String, usize)>,
);

fn case(src: &str, steps: &[&[&str]]) -> Outcome {
    let f = parse(src).unwrap();
    let t = trace(&f, steps);
    let r = check(&f, &t).unwrap();
    let e = r.explanation.map(|e| {
        // The span covers exactly the responsible subformula in the source.
        assert_eq!(
            parse(&src[e.span.clone()]).unwrap(),
            parse(&e.subformula).unwrap(),
            "span of the subformula in {src}"
        );
        (e.subformula, e.cause, e.step)
    });
    (
        r.report.verdict,
        r.report.earliest_violation,
        r.report.kind,
        e,
    )
}

fn s(x: &str) -> String {
    x.to_string()
}

#[test]
fn precedence_rule() {
    let got = case(
        "G (start -> O ready_checked)",
        &[&[], &["ready_checked"], &["start"], &[], &["start"]],
    );
    assert_eq!(got.0, Verdict::Satisfied);
    let got = case(
        "G (start -> O ready_checked)",
        &[&[], &[], &[], &[], &["start"], &["ready_checked"]],
    );
    assert_eq!(
        got,
        (
            Verdict::Violated,
            Some(4),
            Some(ViolationKind::Prefix),
            Some((
                s("O ready_checked"),
                s("`start` held at step 4 but `ready_checked` never held at or before step 4"),
                4
            ))
        )
    );
}

#[test]
fn unmet_eventuality_is_kind_end() {
    let got = case("F goal", &[&[], &[], &[], &[]]);
    assert_eq!(
        got,
        (
            Verdict::Violated,
            Some(3),
            Some(ViolationKind::End),
            Some((
                s("F goal"),
                s("`goal` never held between step 0 and step 3"),
                0
            ))
        )
    );
}

#[test]
fn invariant_names_both_atoms() {
    let got = case(
        "G !(door_open & moving)",
        &[&["door_open"], &["moving"], &["door_open", "moving"]],
    );
    assert_eq!(
        got,
        (
            Verdict::Violated,
            Some(2),
            Some(ViolationKind::Prefix),
            Some((
                s("door_open & moving"),
                s("`door_open` held at step 2 and `moving` held at step 2"),
                2
            ))
        )
    );
}

#[test]
fn response_with_next_and_bounds() {
    let got = case("G (a -> X b)", &[&[], &["a"], &[], &["b"]]);
    assert_eq!(
        got,
        (
            Verdict::Violated,
            Some(2),
            Some(ViolationKind::Prefix),
            Some((
                s("b"),
                s("`a` held at step 1 but `b` did not hold at step 2"),
                2
            ))
        )
    );
    let got = case("G (req -> F[1,2] ack)", &[&["req"], &[], &[], &["ack"]]);
    assert_eq!(
        got,
        (
            Verdict::Violated,
            Some(2),
            Some(ViolationKind::Prefix),
            Some((
                s("F[1,2] ack"),
                s("`req` held at step 0 but `ack` did not hold between step 1 and step 2"),
                0
            ))
        )
    );
    // Past: the interlock must have been released in the previous step.
    let got = case("G (move -> Y released)", &[&["move"]]);
    assert_eq!(
        got.3,
        Some((
            s("Y released"),
            s(
                "`move` held at step 0 but step 0 has no previous step, so `Y released` is false there"
            ),
            0
        ))
    );
}

#[test]
fn since_and_until_causes() {
    let got = case(
        "G (move -> (!fault S reset))",
        &[&["reset"], &["fault"], &["move"]],
    );
    assert_eq!(got.1, Some(2));
    assert_eq!(
        got.3,
        Some((
            s("fault"),
            s("`move` held at step 2 but after `reset` held at step 0, `fault` held at step 1"),
            1
        ))
    );
    let got = case("hold U done", &[&["hold"], &[], &["done"]]);
    assert_eq!(got.1, Some(1));
    assert_eq!(
        got.3,
        Some((
            s("hold"),
            s("`done` had not held by step 1 and `hold` did not hold at step 1"),
            1
        ))
    );
}

#[test]
fn unknown_atoms() {
    let got = case(
        "G guard_closed",
        &[&["guard_closed"], &["?guard_closed"], &["guard_closed"]],
    );
    assert_eq!(
        got,
        (
            Verdict::Unknown,
            Some(1),
            Some(ViolationKind::Ambiguous),
            Some((
                s("guard_closed"),
                s("`guard_closed` was unknown at step 1"),
                1
            ))
        )
    );
    // Unknown without a bad prefix: the last step is reported.
    let got = case("F done", &[&[], &["?done"]]);
    assert_eq!(
        (got.0, got.1, got.2),
        (Verdict::Unknown, Some(1), Some(ViolationKind::Ambiguous))
    );
}

#[test]
fn monitor_agrees_with_check() {
    let f = parse("G (start -> O ready_checked) & F done").unwrap();
    let t = trace(&f, &[&["ready_checked"], &["start"], &["done"]]);
    let aut = Automaton::new(&f).unwrap();
    let mut cache = aut.create_cache();
    assert_eq!(
        aut.check(&mut cache, &t).unwrap(),
        check(&f, &t).unwrap().report
    );
    assert_eq!(check(&f, &t).unwrap().explanation, None);
}

#[test]
fn trace_errors() {
    let f = parse("G (a -> b)").unwrap();
    let empty: Vec<Vec<Tri>> = Vec::new();
    assert_eq!(holds(&f, &empty, 0), Err(TraceError::Empty));
    assert_eq!(explain(&f, &empty), Err(TraceError::Empty));
    assert!(check(&f, &empty).is_err());
    let aut = Automaton::new(&f).unwrap();
    let mut cache = aut.create_cache();
    assert_eq!(aut.monitor(&mut cache).finish(), Err(TraceError::Empty));
    assert_eq!(
        holds(&f, &[vec![Tri::True]], 0),
        Err(TraceError::ShortStep {
            step: 0,
            found: 1,
            expected: 2
        })
    );
    assert_eq!(
        holds(&f, &[vec![Tri::True, Tri::True]], 1),
        Err(TraceError::Position {
            position: 1,
            len: 1
        })
    );
    assert_eq!(
        TraceError::Empty.to_string(),
        "empty trace: an LTLf trace has at least one step"
    );
}
