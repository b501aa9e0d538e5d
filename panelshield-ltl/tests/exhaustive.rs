//! Exhaustive differential tests: the monitor against the reference
//! semantics (`holds`) and the independent tableau oracle, on every trace up
//! to a length, for every formula of a family. Equality of the prefix
//! verdict at every prefix, and of the final verdict, earliest violation
//! index and kind — not inclusion.
//!
//! Formula families (over atoms `a`, `b`; bounded operators with bounds
//! `[0,1]` and `[1,2]`; see `common::UNARY` / `common::BINARY`):
//!
//! * `size2`: every formula with at most two operators (17 unary, 12 binary
//!   operators), plus every operator applied to the constants `true`,
//!   `false`, `last`, `end`;
//! * `unary3`: every chain of three unary operators over `a` (depth 3);
//! * `size1` with three-valued letters on traces up to length 4, `size2`
//!   with three-valued letters up to length 2;
//! * `depth3_binary`: 900 formulas `x op y` of depth 3: the operands range
//!   over a fixed list of 25 depth-≤2 formulas covering every operator kind
//!   (future, past, bounded, Boolean, mixed nesting); on the 25 pairs
//!   `x op x` every binary operator is used, on the other 600 pairs one
//!   operator chosen by a fixed rotation.
//!
//! Depth 3 over all operators has ~10^11 formulas, which no test run can
//! enumerate; the families above are what is enumerated exhaustively. The
//! property tests (`tests/props.rs`) sample deeper formulas.
//!
//! The lengths above are the full sweep, `PANELSHIELD_LTL_FULL=1 cargo test
//! --release -p panelshield-ltl --test exhaustive` (CI runs it); the plain
//! debug run checks every formula on traces one step shorter (a quarter of
//! the two-valued traces) to keep the suite fast.

mod common;

use common::oracle::{Oracle, Reach};
use common::{BINARY, THREE, TWO, UNARY, bin, full, letters, must_parse, un};
use panelshield_ltl::{
    Automaton, FinalReport, Formula, Monitor, PrefixVerdict, Tri, Verdict, ViolationKind, evaluate,
    holds,
};

struct Ctx<'o> {
    f: &'o Formula,
    oracle: &'o Oracle,
    letters: Vec<Vec<Tri>>,
    dom: &'static [Tri],
    reach_true: Reach<'o>,
    reach_not_true: Reach<'o>,
    checked: usize,
}

fn reference_final(h: Tri, first_bad: Option<usize>, last: usize, steps: usize) -> FinalReport {
    let (earliest_violation, kind) = match h {
        Tri::True => (None, None),
        Tri::False => match first_bad {
            Some(i) => (Some(i), Some(ViolationKind::Prefix)),
            None => (Some(last), Some(ViolationKind::End)),
        },
        Tri::Unknown => (
            Some(first_bad.unwrap_or(last)),
            Some(ViolationKind::Ambiguous),
        ),
    };
    FinalReport {
        verdict: Verdict::from_tri(h),
        earliest_violation,
        kind,
        steps,
    }
}

/// What the reference already knows about every extension of the parent.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Inherit {
    Nothing,
    Bad,
    SatisfiedForGood,
}

fn dfs(
    cx: &mut Ctx<'_>,
    mon: &mut Monitor<'_>,
    trace: &mut Vec<Vec<Tri>>,
    first_bad: Option<usize>,
    parent: Inherit,
    max_len: usize,
) {
    if trace.len() == max_len {
        return;
    }
    let snap = mon.snapshot();
    for li in 0..cx.letters.len() {
        let letter = cx.letters[li].clone();
        mon.restore(snap);
        let got = mon.step(&letter);
        trace.push(letter);
        let i = trace.len() - 1;
        let h = holds(cx.f, trace, 0).unwrap();
        // Badness and satisfaction-for-good are inherited by extensions
        // (every continuation of `uσ` is one of `u`), so the oracle is only
        // asked about the other prefixes.
        let bad = parent == Inherit::Bad || {
            let s_true = cx.oracle.prefix_columns(trace, &[Tri::True], cx.dom);
            // The oracle's own acceptance must be the reference's.
            assert_eq!(
                cx.oracle.accepts_now(&s_true),
                h == Tri::True,
                "oracle disagrees with holds: {} on {trace:?}",
                cx.f
            );
            !cx.reach_true.any(&s_true)
        };
        let want = if bad {
            PrefixVerdict::ViolatedForGood
        } else if h == Tri::True {
            let sfg = parent == Inherit::SatisfiedForGood || {
                let s_not = cx
                    .oracle
                    .prefix_columns(trace, &[Tri::False, Tri::Unknown], THREE);
                !cx.reach_not_true.any(&s_not)
            };
            if sfg {
                PrefixVerdict::SatisfiedForGood
            } else {
                PrefixVerdict::PresumablyTrue
            }
        } else {
            assert_ne!(
                parent,
                Inherit::SatisfiedForGood,
                "reference: satisfied for good, then not true"
            );
            PrefixVerdict::PresumablyFalse
        };
        assert_eq!(got, want, "prefix verdict of {} on {trace:?}", cx.f);
        let first_bad = first_bad.or(bad.then_some(i));
        let report = mon.finish().unwrap();
        assert_eq!(
            report,
            reference_final(h, first_bad, i, trace.len()),
            "final report of {} on {trace:?}",
            cx.f
        );
        let ev = evaluate(cx.f, trace).unwrap();
        assert_eq!(
            ev.get(cx.f.root(), 0),
            h,
            "evaluate vs holds: {} on {trace:?}",
            cx.f
        );
        cx.checked += 1;
        let inherit = match want {
            PrefixVerdict::ViolatedForGood => Inherit::Bad,
            PrefixVerdict::SatisfiedForGood => Inherit::SatisfiedForGood,
            _ => Inherit::Nothing,
        };
        dfs(cx, mon, trace, first_bad, inherit, max_len);
        trace.pop();
    }
}

/// Check one formula on every trace up to `max_len` with letters from
/// `dom`; returns the number of prefixes checked.
fn check_formula(src: &str, max_len: usize, dom: &'static [Tri]) -> usize {
    let f = must_parse(src);
    let aut = Automaton::new(&f).unwrap();
    let mut cache = aut.create_cache();
    let mut mon = aut.monitor(&mut cache);
    let oracle = Oracle::new(&f);
    let m = f.atoms().len();
    // Values inside the tableau can only be unknown if some letter is.
    let sdom: &'static [Tri] = if dom.contains(&Tri::Unknown) {
        THREE
    } else {
        TWO
    };
    let mut cx = Ctx {
        f: &f,
        oracle: &oracle,
        letters: letters(m, dom),
        dom: sdom,
        reach_true: Reach::new(&oracle, letters(m, TWO), sdom),
        reach_not_true: Reach::new(&oracle, vec![vec![Tri::Unknown; m]], THREE),
        checked: 0,
    };
    dfs(
        &mut cx,
        &mut mon,
        &mut Vec::new(),
        None,
        Inherit::Nothing,
        max_len,
    );
    cx.checked
}

/// Run `check_formula` over `formulas` on every core, on every trace of
/// up to `max_len` steps (one step fewer in the quick run); panics with
/// the formula on the first mismatch, and if nothing was checked.
fn sweep(formulas: &[String], max_len: usize, dom: &'static [Tri]) {
    let max_len = if full() {
        max_len
    } else {
        max_len.saturating_sub(1).max(1)
    };
    let total = std::sync::atomic::AtomicUsize::new(0);
    common::par_for_each(formulas, |src| {
        let n = check_formula(src, max_len, dom);
        total.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
    });
    let total = total.into_inner();
    assert!(total > 0, "nothing was tested");
    eprintln!(
        "checked {} formulas, {total} (formula, prefix) pairs",
        formulas.len()
    );
}

fn leaves() -> Vec<String> {
    vec!["a".into(), "b".into()]
}

/// Every formula over `a`, `b` with exactly one operator.
fn size1() -> Vec<String> {
    let mut out = Vec::new();
    for x in leaves() {
        for op in UNARY {
            out.push(un(op, &x));
        }
    }
    for x in leaves() {
        for y in leaves() {
            for op in BINARY {
                out.push(bin(op, &x, &y));
            }
        }
    }
    out
}

/// Every formula over `a`, `b` with at most two operators, and every
/// operator over the constants.
fn size2() -> Vec<String> {
    let one = size1();
    let mut out = leaves();
    out.extend(one.iter().cloned());
    for x in &one {
        for op in UNARY {
            out.push(un(op, x));
        }
        for y in leaves() {
            for op in BINARY {
                out.push(bin(op, x, &y));
                out.push(bin(op, &y, x));
            }
        }
    }
    for c in ["true", "false", "last", "end"] {
        out.push(c.into());
        for op in UNARY {
            out.push(un(op, c));
        }
        for op in BINARY {
            out.push(bin(op, c, "a"));
            out.push(bin(op, "a", c));
        }
    }
    out
}

#[test]
fn size2_two_valued_len5() {
    sweep(&size2(), 5, TWO);
}

#[test]
fn unary3_two_valued_len5() {
    let mut out = Vec::new();
    for o1 in UNARY {
        for o2 in UNARY {
            for o3 in UNARY {
                out.push(un(o1, &un(o2, &un(o3, "a"))));
            }
        }
    }
    sweep(&out, 5, TWO);
}

/// Depth-3 formulas with a binary root: operands from a deterministic
/// subset of depth-≤2 formulas covering every operator kind (future, past,
/// bounded, Boolean).
#[test]
fn depth3_binary_two_valued_len5() {
    let operands = [
        "X (a)",
        "WX (b)",
        "F (a)",
        "G (b)",
        "Y (a)",
        "Z (b)",
        "O (a)",
        "H (b)",
        "F[1,2] (a)",
        "G[0,1] (b)",
        "O[1,2] (a)",
        "H[0,1] (b)",
        "(a) U (b)",
        "(a) R (b)",
        "(a) S (b)",
        "(a) T (b)",
        "(a) U[1,2] (b)",
        "(a) W (b)",
        "(a) M (b)",
        "! (a)",
        "(a) -> (b)",
        "G ((a) -> (O (b)))",
        "F ((a) & (X (b)))",
        "(Y (a)) U (b)",
        "O (F (b))",
    ];
    let mut out = Vec::new();
    for (i, x) in operands.iter().enumerate() {
        for (j, y) in operands.iter().enumerate() {
            // Every binary operator on the diagonal and one rotating
            // operator elsewhere keeps the family at a CI-friendly size.
            if i == j {
                for op in BINARY {
                    out.push(bin(op, x, y));
                }
            } else {
                out.push(bin(BINARY[(i * 7 + j) % BINARY.len()], x, y));
            }
        }
    }
    sweep(&out, 5, TWO);
}

#[test]
fn size1_three_valued_len4() {
    let mut fs = leaves();
    fs.extend(size1());
    sweep(&fs, 4, THREE);
}

#[test]
fn size2_three_valued_len2() {
    sweep(&size2(), 2, THREE);
}
