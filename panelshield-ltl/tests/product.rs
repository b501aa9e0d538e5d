//! Conjunctions of independent obligations are monitored as a product of
//! one DFA per group of conjuncts ([`Automaton::group_count`]); these
//! examples pin the cases where the groups interact only through the
//! length of the trace.

use panelshield_ltl::{Automaton, PrefixVerdict, Tri, Verdict, parse};

fn verdicts(src: &str, trace: &[&[Tri]]) -> (usize, Vec<PrefixVerdict>, Verdict, Option<usize>) {
    let f = parse(src).unwrap();
    let aut = Automaton::new(&f).unwrap();
    let mut cache = aut.create_cache();
    let mut m = aut.monitor(&mut cache);
    let v = trace.iter().map(|s| m.step(s)).collect();
    let r = m.finish().unwrap();
    (aut.group_count(), v, r.verdict, r.earliest_violation)
}

use Tri::{False as F, True as T};

#[test]
fn groups_follow_shared_atoms() {
    let count = |s: &str| Automaton::new(&parse(s).unwrap()).unwrap().group_count();
    assert_eq!(count("G (p -> F q)"), 1);
    assert_eq!(count("G (p -> F q) & G (r -> F s)"), 2);
    // Shared through a third conjunct: one group.
    assert_eq!(count("G (p -> F q) & G (r -> F s) & G (q -> r)"), 1);
    let twenty = (0..20)
        .map(|i| format!("G (p{i} -> F q{i})"))
        .collect::<Vec<_>>()
        .join(" & ");
    assert_eq!(count(&twenty), 20);
}

#[test]
fn lengths_the_groups_cannot_agree_on_are_a_violation_at_once() {
    // Each conjunct alone is satisfiable; together they are not: the
    // trace must end within 3 steps and have a 4th step.
    let (groups, v, verdict, idx) = verdicts("F[0,2] last & X X X a", &[&[F]]);
    assert_eq!(groups, 2);
    assert_eq!(v, [PrefixVerdict::ViolatedForGood]);
    assert_eq!((verdict, idx), (Verdict::Violated, Some(0)));
    // With one step fewer they agree on length 3.
    let (_, v, ..) = verdicts("F[0,2] last & X X a", &[&[F]]);
    assert_eq!(v, [PrefixVerdict::PresumablyFalse]);
    let (_, v, verdict, idx) = verdicts("F[0,2] last & X X a", &[&[F], &[F], &[T]]);
    assert_eq!(v.last(), Some(&PrefixVerdict::PresumablyTrue));
    assert_eq!((verdict, idx), (Verdict::Satisfied, None));
}

#[test]
fn parity_of_the_length() {
    // `even` holds on traces of even length; `odd` on odd ones: jointly dead.
    let even = "(G (a <-> X !a) | G (a <-> WX !a)) & a & G (last -> !a)";
    let odd = "(G (b <-> X !b) | G (b <-> WX !b)) & b & G (last -> b)";
    let (groups, v, ..) = verdicts(&format!("({even}) & ({odd})"), &[&[T, T]]);
    assert_eq!(groups, 2);
    assert_eq!(v, [PrefixVerdict::ViolatedForGood]);
    let (_, v, ..) = verdicts(&format!("({even}) & ({even})"), &[&[T]]);
    assert_ne!(v, [PrefixVerdict::ViolatedForGood]);
}

#[test]
fn a_dead_group_kills_the_whole_at_its_step() {
    let src = "G (p -> F q) & G !r";
    let (groups, v, verdict, idx) =
        verdicts(src, &[&[T, F, F], &[F, F, F], &[F, F, T], &[F, T, F]]);
    assert_eq!(groups, 2);
    assert_eq!(
        v[..2],
        [
            PrefixVerdict::PresumablyFalse,
            PrefixVerdict::PresumablyFalse
        ]
    );
    assert_eq!(v[2], PrefixVerdict::ViolatedForGood);
    assert_eq!((verdict, idx), (Verdict::Violated, Some(2)));
}
