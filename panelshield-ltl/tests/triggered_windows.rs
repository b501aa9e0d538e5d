//! Windows that open later, started by a trigger (`G(p -> F[lo,hi] q)`,
//! `G(p -> G[lo,hi] q)`, `G(p -> q U[lo,hi] r)`, …): the shapes where a
//! state carries one pending window per trigger, none implying another.
//! Two shortcuts decide them without building the states a window's
//! `lo` spans: a constant continuation that proves a state live
//! (`CoreCache::constant_live`), and a window over present-time
//! propositions that proves the all-unknown walk of "satisfied for good"
//! fails (`CoreCache::closes_unknown`). Both only skip work, so the
//! verdicts, earliest violations and kinds must equal the reference's on
//! every prefix of every short trace ([`selfcheck::check_monitor`]):
//! every bound `lo <= hi <= 3`, two-valued traces of up to five steps over
//! `p`, `q` and three-valued ones of up to two; over `p`, `q`, `r`, up to
//! three and one. The debug run stops at `hi <= 2`, three and two steps,
//! two and one.

mod common;

use panelshield_ltl::{Automaton, PrefixVerdict, Tri, holds, parse, selfcheck};

fn shapes(lo: u32, hi: u32) -> Vec<String> {
    let w = format!("[{lo},{hi}]");
    vec![
        format!("G (p -> F{w} q)"),
        format!("G (p -> G{w} q)"),
        format!("G (p -> G{w} !q)"),
        format!("G (p -> F{w} (q & !p))"),
        format!("G (p -> G{w} (q | p))"),
        format!("G (p -> (p U{w} q))"),
        format!("G (p -> !(p U{w} q))"),
        format!("G (p -> F{w} q) & G (q -> F[0,1] p)"),
        format!("G (p -> G{w} q) & F p"),
        format!("F (p & G{w} q)"),
        format!("G (p -> X F{w} q)"),
        format!("G (p -> O[0,1] q) & G (q -> F{w} p)"),
    ]
}

fn three_atom_shapes(lo: u32, hi: u32) -> Vec<String> {
    let w = format!("[{lo},{hi}]");
    vec![
        format!("G (p -> (q U{w} r))"),
        format!("G (p -> F{w} q) & G (q -> G{w} !r)"),
        format!("G (p -> F{w} (q | r)) & G (r -> !q)"),
    ]
}

fn run(formulas: &[String], names: &[&str], len2: usize, len3: usize) -> usize {
    let mut all = Vec::new();
    for len in 1..=len2 {
        all.extend(common::traces(names.len(), len, common::TWO));
    }
    for len in 1..=len3 {
        all.extend(common::traces(names.len(), len, common::THREE));
    }
    common::par_for_each(formulas, |src| {
        let f = parse(src).unwrap();
        for t in &all {
            let rows: Vec<Vec<Tri>> = t
                .iter()
                .map(|l| common::valuation_for(&f, names, l))
                .collect();
            selfcheck::check_monitor(&f, &rows, 3).unwrap_or_else(|e| panic!("{src}: {e}"));
            not_for_good_is_refuted(&f, &rows).unwrap_or_else(|e| panic!("{src}: {e}"));
        }
    });
    formulas.len() * all.len()
}

/// Unknown steps `check_monitor` adds to refute "satisfied for good".
const UNKNOWN_STEPS: usize = 8;

/// The other half of "satisfied for good" (`check_monitor` checks that
/// the verdict is never claimed wrongly): a prefix called presumably true
/// has some number of unknown steps after which the formula is no longer
/// true, so the shortcut that ends the all-unknown walk early never
/// withholds the verdict. Every shape here fails within a few steps
/// (bounds of at most 3).
fn not_for_good_is_refuted(f: &panelshield_ltl::Formula, rows: &[Vec<Tri>]) -> Result<(), String> {
    let aut = Automaton::new(f).map_err(|e| e.to_string())?;
    let mut cache = aut.create_cache();
    let mut mon = aut.monitor(&mut cache);
    let m = f.atoms().len();
    for i in 0..rows.len() {
        if mon.step(&rows[i]) != PrefixVerdict::PresumablyTrue {
            continue;
        }
        let mut ext = rows[..=i].to_vec();
        let refuted = (0..UNKNOWN_STEPS).any(|_| {
            ext.push(vec![Tri::Unknown; m]);
            holds(f, &ext, 0).is_ok_and(|v| v != Tri::True)
        });
        if !refuted {
            return Err(format!(
                "prefix 0..={i} of {rows:?} is presumably true, not for good, yet {UNKNOWN_STEPS} unknown steps keep it true"
            ));
        }
    }
    Ok(())
}

#[test]
fn triggered_windows_agree_with_the_reference() {
    let full = common::full();
    let top = if full { 3 } else { 2 };
    let mut two = Vec::new();
    let mut three = Vec::new();
    for hi in 0..=top {
        for lo in 0..=hi {
            two.extend(shapes(lo, hi));
            three.extend(three_atom_shapes(lo, hi));
        }
    }
    let checks = if full {
        run(&two, &["p", "q"], 5, 2) + run(&three, &["p", "q", "r"], 3, 1)
    } else {
        run(&two, &["p", "q"], 3, 2) + run(&three, &["p", "q", "r"], 2, 1)
    };
    assert!(checks > 10_000, "{checks}");
}
