//! Satisfiability, implication, consistency: against brute force over all
//! two-valued traces up to a length, and on known cases.

mod common;

use common::{BINARY, TWO, UNARY, bin, must_parse, traces, un};
use panelshield_ltl::{
    Formula, Tri, are_disjoint, equivalent, find_model, holds, implies, is_satisfiable,
    jointly_satisfiable, parse,
};

fn brute_force_model(f: &Formula, max_len: usize) -> bool {
    (1..=max_len).any(|len| {
        traces(f.atoms().len(), len, TWO)
            .iter()
            .any(|t| holds(f, t, 0).unwrap() == Tri::True)
    })
}

fn to_tri(m: &[Vec<bool>]) -> Vec<Vec<Tri>> {
    m.iter()
        .map(|s| s.iter().map(|&b| Tri::from(b)).collect())
        .collect()
}

/// Every formula with at most one operator over `a`, `b`, and every unary
/// operator over those: satisfiable iff a model exists; the model returned
/// is checked by the reference and is a shortest one (no model of a
/// shorter length exists).
#[test]
fn satisfiability_against_brute_force() {
    let mut fs = vec!["a".to_string(), "false".into(), "end".into(), "last".into()];
    for x in ["a", "b", "false", "last"] {
        for op in UNARY {
            fs.push(un(op, x));
            for op2 in UNARY {
                fs.push(un(op2, &un(op, x)));
            }
        }
        for op in BINARY {
            fs.push(bin(op, x, "a"));
            fs.push(bin(op, "(a) & (!b)", x));
        }
    }
    fs.extend(
        [
            "(G (a)) & (F (!a))",
            "(a) & (!a)",
            "(F[3,3] (a)) & (G (!b))",
            "(X (X (last))) & (a)",
            "(G (a -> X b)) & (F a) & (G !b)",
            "(O (a)) & (H (!a))",
            "(a U b) & (G !b)",
            "(Y a) & (H (!a))",
        ]
        .map(String::from),
    );
    let mut sat = 0;
    let mut unsat = 0;
    for src in &fs {
        let f = must_parse(src);
        let s = is_satisfiable(&f).unwrap();
        let bf = brute_force_model(&f, 4);
        if bf {
            assert!(s, "{src}: brute force found a model");
        }
        match find_model(&f).unwrap() {
            Some(m) => {
                assert!(s, "{src}: a model but not satisfiable");
                let t = to_tri(&m);
                assert_eq!(
                    holds(&f, &t, 0).unwrap(),
                    Tri::True,
                    "{src}: bad model {m:?}"
                );
                assert!(
                    !brute_force_model(&f, t.len() - 1),
                    "{src}: model not shortest"
                );
                sat += 1;
            }
            None => {
                assert!(!s, "{src}: satisfiable without a model");
                assert!(
                    !brute_force_model(&f, 5),
                    "{src}: brute force found a model"
                );
                unsat += 1;
            }
        }
    }
    assert!(sat > 100 && unsat > 10, "sat {sat} unsat {unsat}");
}

fn p(s: &str) -> Formula {
    parse(s).unwrap()
}

#[test]
fn implication_and_consistency() {
    assert!(implies(&p("G a"), &p("F a")).unwrap());
    assert!(!implies(&p("F a"), &p("G a")).unwrap());
    assert!(implies(&p("G (a -> O b)"), &p("a -> O b")).unwrap());
    assert!(implies(&p("a U b"), &p("F b")).unwrap());
    assert!(implies(&p("X a"), &p("WX a")).unwrap());
    assert!(!implies(&p("WX a"), &p("X a")).unwrap());
    assert!(implies(&p("H a"), &p("a")).unwrap());
    assert!(implies(&p("G[0,3] a"), &p("a & WX a")).unwrap());
    // Atoms are matched by text across formulas, in any order.
    assert!(implies(&p("b & a"), &p("a")).unwrap());
    assert!(equivalent(&p("!(a U b)"), &p("!a R !b")).unwrap());
    assert!(equivalent(&p("a W b"), &p("(a U b) | G a")).unwrap());
    assert!(equivalent(&p("a M b"), &p("(a R b) & F a")).unwrap());
    assert!(equivalent(&p("F[0,1] a"), &p("a | X a")).unwrap());
    assert!(!equivalent(&p("X a"), &p("WX a")).unwrap());
    // Comparisons are independent propositions.
    assert!(!implies(&p("speed <= 50"), &p("speed <= 60")).unwrap());
    assert!(implies(&p("speed <= 50 Hz"), &p("speed<=50Hz")).unwrap());
    // Rule sets.
    let r1 = p("G (door_open -> !moving)");
    let r2 = p("G moving");
    let r3 = p("F door_open");
    assert!(jointly_satisfiable(&[&r1, &r2]).unwrap());
    assert!(!jointly_satisfiable(&[&r1, &r2, &r3]).unwrap());
    assert!(jointly_satisfiable(&[]).unwrap());
    assert!(are_disjoint(&p("G a"), &p("F !a")).unwrap());
    assert!(!are_disjoint(&p("G a"), &p("F a")).unwrap());
    assert!(!is_satisfiable(&p("end")).unwrap());
    assert!(is_satisfiable(&p("last")).unwrap());
}

#[test]
fn too_many_atoms_is_an_error() {
    // 64 atoms compile (and a conjunction of them is decided at once).
    let src = (0..64)
        .map(|i| format!("a{i}"))
        .collect::<Vec<_>>()
        .join(" & ");
    assert!(is_satisfiable(&p(&src)).unwrap());
    let src = (0..66)
        .map(|i| format!("a{i}"))
        .collect::<Vec<_>>()
        .join(" & ");
    let f = p(&src);
    let e = is_satisfiable(&f).unwrap_err();
    let at = src.find("a64").unwrap();
    assert_eq!(
        e.to_string(),
        format!(
            "the formula has 66 distinct atoms; the monitor supports at most 64 per formula \
             (the first one over the limit, `a64`, is at {at}..{}); split the formula into \
             several rules",
            at + 3
        )
    );
}
