//! Nested `F` and `G` collapse on finite traces (`F F x = F x`,
//! `G G x = G x`, `F G x = G F x`: each says `x` holds at the last step),
//! and the monitor builds them so. Checked against the reference semantics
//! on every chain of up to four operators of `F`, `G`, `!`, `X` and of up
//! to six of `F`, `G`, over `a`, `a U b` and `a & O b`, on every trace of
//! up to four two-valued steps and two three-valued ones: verdicts,
//! earliest violations and kinds equal, prefix by prefix
//! ([`selfcheck::check_monitor`]). The debug run takes chains one operator
//! shorter and traces one step shorter; `PANELSHIELD_LTL_FULL=1` (CI, in
//! release) the full sweep.

mod common;

use panelshield_ltl::{Tri, parse, selfcheck};

fn traces(len: usize, values: &[Tri]) -> Vec<Vec<Vec<Tri>>> {
    let mut out: Vec<Vec<Vec<Tri>>> = vec![vec![]];
    for _ in 0..len {
        out = out
            .into_iter()
            .flat_map(|t| {
                values.iter().flat_map(move |&x| {
                    let t = t.clone();
                    values.iter().map(move |&y| {
                        let mut t = t.clone();
                        t.push(vec![x, y]);
                        t
                    })
                })
            })
            .collect();
    }
    out
}

/// Every chain of `1..=max` operators from `ops`.
fn chains(ops: &[&str], max: usize) -> Vec<String> {
    let mut out = Vec::new();
    let mut level = vec![String::new()];
    for _ in 0..max {
        level = level
            .iter()
            .flat_map(|c| ops.iter().map(move |o| format!("{c}{o}")))
            .collect();
        out.extend(level.iter().cloned());
    }
    out
}

#[test]
fn nested_eventually_and_always_agree_with_the_reference() {
    let short = usize::from(!common::full());
    let two = [Tri::False, Tri::True];
    let three = [Tri::False, Tri::True, Tri::Unknown];
    let mut all = Vec::new();
    for len in 1..=4 - short {
        all.extend(traces(len, &two));
    }
    for len in 1..=2 - short {
        all.extend(traces(len, &three));
    }
    let mut formulas = Vec::new();
    let mixed = chains(&["F ", "G ", "! ", "X "], 4 - short);
    let pure = chains(&["F ", "G "], 6 - short);
    for chain in mixed
        .iter()
        .chain(pure.iter().filter(|c| c.len() > 2 * (4 - short)))
    {
        for base in ["a", "(a U b)", "(a & O b)"] {
            // `b` in every formula, so a trace's columns are `a`, `b`.
            formulas.push(format!("{chain}{base} | (b & !b)"));
        }
    }
    common::par_for_each(&formulas, |src| {
        let f = parse(src).unwrap();
        for t in &all {
            selfcheck::check_monitor(&f, t, 3).unwrap_or_else(|e| panic!("{src}: {e}"));
        }
    });
    assert!(
        formulas.len() * all.len() > 30_000,
        "{}",
        formulas.len() * all.len()
    );
}

/// `F` and `G` over a window that starts later, over a next, and over a
/// window nested in its own kind fold at the last step too (`G F[2,3] a`
/// is false, `G G[1,3] a` is `G[1,1] G a`, `F N a` is true, …): chains of
/// up to three of `F`, `G`, `!` over those bases, against the reference
/// on every trace of up to four two-valued steps and two three-valued ones
/// (one operator and one step fewer in the debug run).
#[test]
fn windows_under_eventually_and_always_agree_with_the_reference() {
    let short = usize::from(!common::full());
    let two = [Tri::False, Tri::True];
    let three = [Tri::False, Tri::True, Tri::Unknown];
    let mut all = Vec::new();
    for len in 1..=4 - short {
        all.extend(traces(len, &two));
    }
    for len in 1..=2 - short {
        all.extend(traces(len, &three));
    }
    let bases = [
        "F[2,3] a",
        "F[1,1] a",
        "F[0,2] a",
        "G[1,3] a",
        "G[2,2] a",
        "G[0,1] a",
        "a U[1,2] b",
        "a U[0,1] b",
        "!(a U[1,3] b)",
        "X a",
        "N a",
        "F[1,2] G[2,3] a",
        "G[1,2] F[1,1] b",
    ];
    let mut formulas = Vec::new();
    for chain in chains(&["F ", "G ", "! "], 3 - short) {
        for base in bases {
            formulas.push(format!("{chain}({base}) | (b & !b)"));
        }
    }
    common::par_for_each(&formulas, |src| {
        let f = parse(src).unwrap();
        for t in &all {
            selfcheck::check_monitor(&f, t, 3).unwrap_or_else(|e| panic!("{src}: {e}"));
        }
    });
    assert!(
        formulas.len() * all.len() > 10_000,
        "{}",
        formulas.len() * all.len()
    );
}
