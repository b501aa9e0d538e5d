//! Shared test helpers: formula and trace enumerators, and an independent
//! bad-prefix oracle.
#![allow(dead_code)]

pub mod oracle;

use panelshield_ltl::{Formula, Tri, parse};

/// Unary operators used by the generators (bounded ones with small bounds).
pub const UNARY: &[&str] = &[
    "!", "X", "WX", "F", "G", "Y", "Z", "O", "H", "F[0,1]", "F[1,2]", "G[0,1]", "G[1,2]", "O[0,1]",
    "O[1,2]", "H[0,1]", "H[1,2]",
];

/// Binary operators used by the generators.
pub const BINARY: &[&str] = &[
    "&", "|", "->", "<->", "U", "R", "W", "M", "S", "T", "U[0,1]", "U[1,2]",
];

pub fn un(op: &str, x: &str) -> String {
    format!("{op} ({x})")
}

pub fn bin(op: &str, x: &str, y: &str) -> String {
    format!("({x}) {op} ({y})")
}

pub fn must_parse(s: &str) -> Formula {
    match parse(s) {
        Ok(f) => f,
        Err(e) => panic!("generated formula {s:?} does not parse: {e}"),
    }
}

/// All traces of exactly `len` steps over `m` atoms with values from `dom`.
pub fn traces(m: usize, len: usize, dom: &[Tri]) -> Vec<Vec<Vec<Tri>>> {
    let letters = letters(m, dom);
    let mut out: Vec<Vec<Vec<Tri>>> = vec![Vec::new()];
    for _ in 0..len {
        let mut next = Vec::with_capacity(out.len() * letters.len());
        for t in &out {
            for l in &letters {
                let mut t2 = t.clone();
                t2.push(l.clone());
                next.push(t2);
            }
        }
        out = next;
    }
    out
}

/// All letters over `m` atoms with values from `dom`.
pub fn letters(m: usize, dom: &[Tri]) -> Vec<Vec<Tri>> {
    let mut out: Vec<Vec<Tri>> = vec![Vec::new()];
    for _ in 0..m {
        let mut next = Vec::new();
        for l in &out {
            for &v in dom {
                let mut l2 = l.clone();
                l2.push(v);
                next.push(l2);
            }
        }
        out = next;
    }
    out
}

pub const TWO: &[Tri] = &[Tri::False, Tri::True];
pub const THREE: &[Tri] = &[Tri::False, Tri::True, Tri::Unknown];

/// Formula on `atoms` so that every atom gets an id even if unused: the
/// generated formulas are conjoined with nothing; the tests index valuations
/// by `formula.atoms()`, so a trace letter is remapped per formula.
pub fn valuation_for(f: &Formula, names: &[&str], letter: &[Tri]) -> Vec<Tri> {
    f.atoms()
        .iter()
        .map(|a| {
            names
                .iter()
                .position(|n| *n == a.name)
                .map_or(Tri::Unknown, |i| letter[i])
        })
        .collect()
}

/// The full sweeps (`PANELSHIELD_LTL_FULL=1`, run by CI in release mode)
/// or the quick ones of the debug test run.
pub fn full() -> bool {
    std::env::var_os("PANELSHIELD_LTL_FULL").is_some_and(|v| v != "0")
}

/// Runs `f` on every item, spread over the machine's cores (items are
/// taken in order by whichever thread is free, so long and short jobs
/// balance). A panic in any job fails the test.
pub fn par_for_each<T: Sync>(items: &[T], f: impl Fn(&T) + Sync) {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads.min(items.len()) {
            s.spawn(|| {
                while let Some(item) = items.get(next.fetch_add(1, Ordering::Relaxed)) {
                    f(item);
                }
            });
        }
    });
}
