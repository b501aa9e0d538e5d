//! A self-check of the monitor against the reference semantics, for
//! fuzzing and long-running property tests (and for an integrator who
//! wants to cross-check a rule on a recorded trace).
//!
//! [`check_monitor`] runs the monitor on a trace and checks every claim it
//! makes against [`holds`], the definition-by-quantifier evaluator that
//! shares no code with it:
//!
//! * the final verdict is the reference value at step 0;
//! * after every prefix the monitor calls *live* (not violated for good),
//!   its witness continuation, appended to the prefix, is `True` by the
//!   reference (so a live claim is never wrong);
//! * a prefix it calls *violated for good* has no continuation of up to
//!   `search` steps over two-valued letters (at most [`SEARCH_BUDGET`]
//!   continuations) that the reference makes `True` (a bounded refutation
//!   search: it cannot prove badness, but it finds a wrong "bad");
//! * a prefix it calls *satisfied for good* stays `True` under up to
//!   `search` all-unknown steps (the weakest continuation, by monotonicity);
//! * "presumably true" holds exactly when the reference value of the
//!   prefix is `True`;
//! * the earliest violation index and kind follow from those verdicts by
//!   the definitions in the crate documentation.
//!
//! [`decode`] turns arbitrary bytes into a formula and a three-valued trace,
//! so the fuzz target (`fuzz/fuzz_targets/ltl_soundness.rs`) and the
//! release-mode property test (`tests/soundness.rs`) run the same check on
//! the same inputs.

use crate::Tri;
use crate::ast::Formula;
use crate::automaton::{Automaton, FinalReport, PrefixVerdict, ViolationKind};
use crate::semantics::holds;
use crate::{Verdict, parse};

/// Most continuations the refutation search of a bad prefix tries.
pub const SEARCH_BUDGET: usize = 4096;

/// The monitor's report on `trace`, or a description of the first claim of
/// the monitor that the reference semantics contradicts (or of a formula
/// or trace the crate rejects).
///
/// # Errors
/// A sentence naming the formula, the prefix and the disagreement.
pub fn check_monitor(
    f: &Formula,
    trace: &[Vec<Tri>],
    search: usize,
) -> Result<FinalReport, String> {
    let aut = Automaton::new(f).map_err(|e| e.to_string())?;
    let mut cache = aut.create_cache();
    let mut verdicts = Vec::with_capacity(trace.len());
    let mut states = Vec::with_capacity(trace.len());
    let report = {
        let mut m = aut.monitor(&mut cache);
        for s in trace {
            verdicts.push(m.try_step(s).map_err(|e| e.to_string())?);
            states.push(m.state());
        }
        m.finish().map_err(|e| e.to_string())?
    };
    let value = |t: &[Vec<Tri>]| holds(f, t, 0).map_err(|e| e.to_string());
    let whole = value(trace)?;
    let ctx = |what: String| format!("`{f}` on {trace:?}: {what}");
    if report.verdict != Verdict::from_tri(whole) {
        return Err(ctx(format!(
            "monitor verdict {:?}, reference value {whole}",
            report.verdict
        )));
    }
    let m = f.atoms().len();
    for (i, (&v, &s)) in verdicts.iter().zip(&states).enumerate() {
        let prefix = &trace[..=i];
        let now = value(prefix)?;
        match v {
            PrefixVerdict::ViolatedForGood => {
                if let Some(w) = refute_bad(f, prefix, m, search)? {
                    return Err(ctx(format!(
                        "prefix 0..={i} called violated for good, but the continuation {w:?} makes it true"
                    )));
                }
            }
            _ => {
                let Some(w) = aut.witness(&mut cache, s) else {
                    return Err(ctx(format!(
                        "prefix 0..={i} called live ({v:?}) but has no witness"
                    )));
                };
                let mut ext = prefix.to_vec();
                ext.extend(w.iter().cloned());
                if value(&ext)? != Tri::True {
                    return Err(ctx(format!(
                        "prefix 0..={i} called live ({v:?}); its witness {w:?} does not make it true"
                    )));
                }
            }
        }
        if matches!(
            v,
            PrefixVerdict::PresumablyTrue | PrefixVerdict::SatisfiedForGood
        ) != (now == Tri::True)
        {
            return Err(ctx(format!(
                "prefix 0..={i} verdict {v:?} but its reference value is {now}"
            )));
        }
        if v == PrefixVerdict::SatisfiedForGood {
            let mut ext = prefix.to_vec();
            for k in 1..=search {
                ext.push(vec![Tri::Unknown; m]);
                if value(&ext)? != Tri::True {
                    return Err(ctx(format!(
                        "prefix 0..={i} called satisfied for good, but {k} unknown steps make it {}",
                        value(&ext)?
                    )));
                }
            }
        }
    }
    let first_bad = verdicts
        .iter()
        .position(|&v| v == PrefixVerdict::ViolatedForGood);
    let last = trace.len() - 1;
    let want = match report.verdict {
        Verdict::Satisfied => (None, None),
        Verdict::Violated => match first_bad {
            Some(i) => (Some(i), Some(ViolationKind::Prefix)),
            None => (Some(last), Some(ViolationKind::End)),
        },
        Verdict::Unknown => (
            Some(first_bad.unwrap_or(last)),
            Some(ViolationKind::Ambiguous),
        ),
    };
    if (report.earliest_violation, report.kind) != want {
        return Err(ctx(format!(
            "report {:?} / {:?}, but the prefix verdicts give {want:?}",
            report.earliest_violation, report.kind
        )));
    }
    Ok(report)
}

/// A two-valued continuation of at most `search` steps after which the
/// reference value of `prefix` is `True`, if the search finds one within
/// [`SEARCH_BUDGET`] continuations.
fn refute_bad(
    f: &Formula,
    prefix: &[Vec<Tri>],
    m: usize,
    search: usize,
) -> Result<Option<Vec<Vec<Tri>>>, String> {
    if holds(f, prefix, 0).map_err(|e| e.to_string())? == Tri::True {
        return Ok(Some(Vec::new()));
    }
    let letters: Vec<Vec<Tri>> = (0..1usize << m.min(12))
        .map(|mask| (0..m).map(|k| Tri::from(mask >> k & 1 == 1)).collect())
        .collect();
    let mut frontier: Vec<Vec<Vec<Tri>>> = vec![Vec::new()];
    let mut tried = 0usize;
    for _ in 0..search {
        let mut next = Vec::new();
        for w in &frontier {
            for l in &letters {
                tried += 1;
                if tried > SEARCH_BUDGET {
                    return Ok(None);
                }
                let mut w2 = w.clone();
                w2.push(l.clone());
                let mut ext = prefix.to_vec();
                ext.extend(w2.iter().cloned());
                if holds(f, &ext, 0).map_err(|e| e.to_string())? == Tri::True {
                    return Ok(Some(w2));
                }
                next.push(w2);
            }
        }
        frontier = next;
    }
    Ok(None)
}

/// A formula (over at most four atoms `a b c d`, at most `depth` operators
/// deep, every operator of the language with bounds up to 6) and a
/// three-valued trace of 1 to 12 steps, read from `data`; `None` if the
/// bytes run out before the trace has a step.
#[must_use]
pub fn decode(data: &[u8], depth: u32) -> Option<(Formula, Vec<Vec<Tri>>)> {
    let mut r = Bytes { data, pos: 0 };
    let src = gen_formula(&mut r, depth);
    let f = parse(&src).ok()?;
    let m = f.atoms().len();
    let len = 1 + usize::from(r.next()? % 12);
    let mut trace = Vec::with_capacity(len);
    for _ in 0..len {
        let row: Vec<Tri> = (0..m)
            .map(|_| Tri::ALL[usize::from(r.next().unwrap_or(0) % 3)])
            .collect();
        trace.push(row);
    }
    Some((f, trace))
}

struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Bytes<'_> {
    fn next(&mut self) -> Option<u8> {
        let b = self.data.get(self.pos).copied();
        self.pos += 1;
        b
    }
}

fn gen_formula(r: &mut Bytes<'_>, depth: u32) -> String {
    const ATOMS: [&str; 4] = ["a", "b", "c", "d"];
    const UNARY: [&str; 9] = ["!", "X", "WX", "F", "G", "Y", "Z", "O", "H"];
    const BOUNDED_UNARY: [&str; 4] = ["F", "G", "O", "H"];
    const BINARY: [&str; 10] = ["&", "|", "->", "<->", "U", "R", "W", "M", "S", "T"];
    let Some(b) = r.next() else {
        return "a".to_owned();
    };
    if depth == 0 || b % 4 == 0 {
        return match b / 4 % 7 {
            4 => "true".to_owned(),
            5 => "false".to_owned(),
            6 => "last".to_owned(),
            k => ATOMS[usize::from(k)].to_owned(),
        };
    }
    let bounds = |r: &mut Bytes<'_>| {
        let x = r.next().unwrap_or(0);
        let lo = x % 7;
        let hi = lo + (x / 7) % (7 - lo);
        format!("[{lo},{hi}]")
    };
    match b % 4 {
        1 => {
            let op = UNARY[usize::from(b / 4) % UNARY.len()];
            format!("{op} ({})", gen_formula(r, depth - 1))
        }
        2 => {
            let op = BOUNDED_UNARY[usize::from(b / 4) % BOUNDED_UNARY.len()];
            let w = bounds(r);
            format!("{op}{w} ({})", gen_formula(r, depth - 1))
        }
        _ => {
            let x = gen_formula(r, depth - 1);
            let y = gen_formula(r, depth - 1);
            if b / 4 % 11 == 10 {
                let w = bounds(r);
                format!("({x}) U{w} ({y})")
            } else {
                let op = BINARY[usize::from(b / 4) % BINARY.len()];
                format!("({x}) {op} ({y})")
            }
        }
    }
}
