//! Backend (b): a grounder built from the spec alone.
//!
//! What the words mean is the spec's data (`[[phrase]]`,
//! [`panelshield_ir::lexicon::Phrase`]); this module knows only how an
//! operator's English is put together:
//!
//! 1. **Parts.** The instruction splits into parts at punctuation, at a
//!    free-standing dash and at `and`, `then`, `but`. Each part says
//!    something about the state the task should end in; a later part
//!    describes a later state, so where two parts constrain the same
//!    variable differently, the later one wins (`stop the motor, then run
//!    it in reverse` ends running in reverse) — except that two *numbers*
//!    for one variable, or a part that says to keep something as it is
//!    (`keep`, `stay`, `leave`, `remain`), contradict instead, and the
//!    stage abstains.
//! 2. **Precautions and circumstances are not the goal.** A part that
//!    describes the present (`the e-stop is still latched`) is dropped, and
//!    a part is cut at a word that starts a precaution or a condition
//!    (`only`, `never`, `without`, `not`, `must`, `until`, `once`, `so`,
//!    `for`, `while`, `instead`, `make sure`…): the rules of the shield
//!    enforce precautions, and the words after them would otherwise read as
//!    more of the goal. `before`/`after` cut too; what follows them stays a
//!    part of its own when it is a command (`verify READY before START`),
//!    not a clause with a subject (`before we start`). `from X` and
//!    `out of X` name where the state comes from and are dropped
//!    (`from panel to keypad`), and a participle after an article
//!    describes, not commands (`the running motor`).
//! 3. **Phrases.** In each part, every `[[phrase]]` entry all of whose
//!    stems occur (in any order) matches; longer phrases are taken first
//!    and a word is used by one phrase only. An entry with `number` takes a
//!    number of the part, in digits or words (`twenty-five hertz`), with
//!    the variable's unit or none, and means `VAR == N UNIT`. A number
//!    outside its variable's declared range makes the stage abstain, never
//!    a clamp; so does a number in a unit of the panel that no phrase
//!    places, and a part that uses the panel's words but matches no phrase.
//! 4. **One meaning per part.** Two conjuncts of one part that constrain
//!    the same variable differently are an ambiguity: the stage abstains.

use std::collections::HashSet;

use panelshield_ir::lexicon::{Phrase, Token, tokens};
use panelshield_ir::{Panel, Prop, VarId, VarType};

/// One conjunct of a grounded goal and the instruction's words it came
/// from.
#[derive(Clone, Debug, PartialEq)]
pub struct Conjunct {
    /// The conjunct, in the spec's goal syntax.
    pub goal: String,
    /// It, compiled.
    pub prop: Prop,
    /// The instruction's words that produced it, as written.
    pub words: String,
    /// How firmly the words ask for it.
    pub strength: Strength,
}

/// What the spec grounder concluded.
#[derive(Clone, Debug, PartialEq)]
pub enum SpecGrounding {
    /// A goal (not yet validated by search): its conjuncts in order.
    Goal(Vec<Conjunct>),
    /// Why no goal; with the goal it would have given, when it got that
    /// far.
    Abstain {
        /// Why.
        reason: String,
        /// The goal considered, if any.
        candidate: Option<String>,
    },
}

/// The longest instruction the grounder reads, in bytes (an operator's
/// instruction is a few sentences; the bound keeps every step of the
/// grounder's cost small whatever the input).
pub const MAX_INSTRUCTION_BYTES: usize = 4096;

/// Words that separate parts.
const SPLIT: &[&str] = &["and", "then", "but", "plus", "also"];
/// Words that make a part a description of the present.
const DESCRIPTIVE: &[&str] = &[
    "is", "are", "was", "were", "has", "have", "had", "been", "still", "already", "anyway", "isnt",
    "arent", "hasnt", "wasnt", "alone", "will", "would",
];
/// Words that start a precaution or condition: the part ends there.
const CUT: &[&str] = &[
    "only",
    "never",
    "without",
    "not",
    "dont",
    "doesnt",
    "cannot",
    "cant",
    "may",
    "might",
    "unless",
    "until",
    "till",
    "once",
    "so",
    "avoid",
    "avoiding",
    "ensure",
    "ensuring",
    "because",
    "since",
    "while",
    "whilst",
    "for",
    "instead",
    "rather",
    "except",
    "nothing",
    "if",
    "when",
    "whenever",
    "otherwise",
    "shouldnt",
    "wont",
    "lest",
    "during",
    "no",
    "nobody",
    "noone",
];
/// Of [`CUT`], the words whose cut ends at the next `and`/`then`/`but`
/// rather than at the clause's end (`for maintenance and verify zero
/// energy`).
const CUT_PHRASE: &[&str] = &[
    "for", "while", "whilst", "instead", "rather", "except", "during",
];
/// Words that open a check of the state rather than a change of it
/// (`confirm READY`): what they name is a step, matched if it can be.
const CHECK: &[&str] = &[
    "check", "confirm", "verify", "read", "watch", "see", "look", "ensure",
];
/// Words of an obligation: what follows is read, as hedged.
const HEDGE: &[&str] = &["must", "should"];
/// Words that keep what they name as it is.
const KEEP: &[&str] = &["keep", "stay", "leave", "remain", "hold"];
/// Words after `before`/`after` that make what follows a clause with its
/// own subject (dropped), not a command (kept as a part).
const SUBJECT: &[&str] = &[
    "the",
    "a",
    "an",
    "we",
    "you",
    "i",
    "it",
    "they",
    "he",
    "she",
    "anyone",
    "anybody",
    "anything",
    "someone",
    "any",
    "every",
    "each",
    "its",
    "their",
    "our",
    "your",
    "my",
    "this",
    "that",
    "there",
    "that",
    "all",
    "both",
    "maintenance",
    "work",
];
/// Articles: a participle after one describes (`the running motor`).
const ARTICLE: &[&str] = &["the", "a", "an", "this", "that", "your", "our"];

const UNITS: &[(&str, &str)] = &[
    ("hz", "hz"),
    ("hertz", "hz"),
    ("%", "%"),
    ("percent", "%"),
    ("pct", "%"),
    ("bar", "bar"),
    ("degc", "degc"),
    ("celsius", "degc"),
    ("deg", "deg"),
    ("degree", "deg"),
    ("degrees", "deg"),
    ("v", "v"),
    ("volt", "v"),
    ("volts", "v"),
    ("s", "s"),
    ("sec", "s"),
    ("secs", "s"),
    ("second", "s"),
    ("seconds", "s"),
    ("min", "min"),
    ("mins", "min"),
    ("minute", "min"),
    ("minutes", "min"),
    ("h", "h"),
    ("hour", "h"),
    ("hours", "h"),
];

const ONES: &[(&str, f64)] = &[
    ("zero", 0.0),
    ("one", 1.0),
    ("two", 2.0),
    ("three", 3.0),
    ("four", 4.0),
    ("five", 5.0),
    ("six", 6.0),
    ("seven", 7.0),
    ("eight", 8.0),
    ("nine", 9.0),
    ("ten", 10.0),
    ("eleven", 11.0),
    ("twelve", 12.0),
    ("thirteen", 13.0),
    ("fourteen", 14.0),
    ("fifteen", 15.0),
    ("sixteen", 16.0),
    ("seventeen", 17.0),
    ("eighteen", 18.0),
    ("nineteen", 19.0),
];
const TENS: &[(&str, f64)] = &[
    ("twenty", 20.0),
    ("thirty", 30.0),
    ("forty", 40.0),
    ("fifty", 50.0),
    ("sixty", 60.0),
    ("seventy", 70.0),
    ("eighty", 80.0),
    ("ninety", 90.0),
];

/// The value of one number word (`seven`, `forty`, `twentyfive` from
/// `twenty-five`).
fn number_word(w: &str) -> Option<f64> {
    if let Some(&(_, v)) = ONES.iter().find(|(n, _)| *n == w) {
        return Some(v);
    }
    for &(t, v) in TENS {
        if w == t {
            return Some(v);
        }
        if let Some(rest) = w.strip_prefix(t)
            && let Some(&(_, u)) = ONES.iter().find(|(n, _)| *n == rest)
            && (1.0..10.0).contains(&u)
        {
            return Some(v + u);
        }
    }
    None
}

/// A word of the instruction after numbers and units are read.
#[derive(Clone, Debug)]
struct Word {
    stem: String,
    raw: String,
    /// A number, and its unit when one follows it.
    number: Option<(f64, Option<&'static str>)>,
    /// How the number bounds its variable: `==`, or `<=` / `>=` for
    /// "10 % or less", "at least 20 degC".
    cmp: &'static str,
    /// Part separator.
    split: bool,
    /// Written text (for `words`).
    text: String,
}

fn unit_of(raw: &str) -> Option<&'static str> {
    UNITS.iter().find(|(w, _)| *w == raw).map(|(_, u)| *u)
}

/// Read numbers (digits and number words) and the units after them.
fn words(text: &str) -> Vec<Word> {
    let ts: Vec<Token> = tokens(text);
    let mut out: Vec<Word> = Vec::new();
    let mut i = 0;
    let is_end = |k: usize| k >= ts.len() || ts[k].stop || SPLIT.contains(&ts[k].raw.as_str());
    while i < ts.len() {
        let t = &ts[i];
        // A number: digits, or number words ("twenty five", "one hundred",
        // "seventeen point five").
        let mut value: Option<f64> = t.number;
        let mut j = i + 1;
        let mut worded = false;
        if value.is_none() {
            if let Some(mut v) = number_word(&t.raw) {
                worded = true;
                if v >= 20.0
                    && v % 10.0 == 0.0
                    && let Some(u) = ts.get(j).and_then(|x| number_word(&x.raw))
                    && (1.0..10.0).contains(&u)
                {
                    v += u;
                    j += 1;
                }
                if ts.get(j).is_some_and(|x| x.raw == "hundred") && v < 10.0 {
                    v *= 100.0;
                    j += 1;
                }
                if ts.get(j).is_some_and(|x| x.raw == "point")
                    && let Some(d) = ts.get(j + 1).and_then(|x| number_word(&x.raw))
                    && d < 10.0
                {
                    v += d / 10.0;
                    j += 2;
                }
                value = Some(v);
            } else if t.raw == "hundred" && i > 0 && ts[i - 1].raw == "a" {
                value = Some(100.0);
                worded = true;
            }
        }
        if let Some(mut v) = value {
            // "minus five": a negative number.
            if i > 0 && matches!(ts[i - 1].raw.as_str(), "minus" | "negative") {
                v = -v;
            }
            // The unit after it: "per cent" is "%".
            let (unit, next) = match ts.get(j) {
                Some(x) if x.raw == "per" && ts.get(j + 1).is_some_and(|y| y.raw == "cent") => {
                    (Some("%"), j + 2)
                }
                Some(x) if x.raw == "degree" || x.raw == "degrees" => {
                    if ts
                        .get(j + 1)
                        .is_some_and(|y| y.raw == "c" || y.raw == "celsius")
                    {
                        (Some("degc"), j + 2)
                    } else {
                        (Some("deg"), j + 1)
                    }
                }
                Some(x) => match unit_of(&x.raw) {
                    Some(u) => (Some(u), j + 1),
                    None => (None, j),
                },
                None => (None, j),
            };
            // A number word is a number only with a unit or at the end of
            // a part after "to"/"at" ("load it to zero"): "zero speed" and
            // "jog once" are words.
            let prev = i.checked_sub(1).map(|k| ts[k].raw.as_str());
            if !worded || unit.is_some() || (matches!(prev, Some("to" | "at")) && is_end(next)) {
                // A bound: "10 % or less", "at most 10 %", "below 60 degC".
                let raw_at = |k: usize| ts.get(k).map(|x| x.raw.as_str());
                let before2 = (i >= 2).then(|| (raw_at(i - 2), raw_at(i - 1)));
                let mut next = next;
                let mut cmp = "==";
                if raw_at(next) == Some("or") {
                    match raw_at(next + 1) {
                        Some("less" | "lower" | "below" | "under" | "fewer") => {
                            cmp = "<=";
                            next += 2;
                        }
                        Some("more" | "higher" | "above" | "over" | "greater") => {
                            cmp = ">=";
                            next += 2;
                        }
                        _ => {}
                    }
                }
                if cmp == "==" {
                    cmp = match (before2, prev) {
                        (Some((Some("at"), Some("most"))), _)
                        | (Some((Some("less" | "lower"), Some("than"))), _)
                        | (Some((Some("no"), Some("more"))), _)
                        | (_, Some("below" | "under" | "beneath")) => "<=",
                        (Some((Some("at"), Some("least"))), _)
                        | (Some((Some("more" | "higher" | "greater"), Some("than"))), _)
                        | (_, Some("above" | "over" | "exceeding")) => ">=",
                        _ => "==",
                    };
                }
                let end = ts[next - 1].span.end;
                out.push(Word {
                    stem: format!("{v}"),
                    raw: t.raw.clone(),
                    number: Some((v, unit)),
                    cmp,
                    split: false,
                    text: text[t.span.start..end].to_string(),
                });
                i = next;
                continue;
            }
        }
        out.push(Word {
            stem: t.stem.clone(),
            raw: t.raw.clone(),
            number: None,
            cmp: "==",
            split: t.stop || SPLIT.contains(&t.raw.as_str()),
            text: text[t.span.clone()].to_string(),
        });
        i += 1;
    }
    out
}

/// How firmly a part asks for what it says.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Strength {
    /// A step said to come before the others (`stop it first`, `verify
    /// READY before START`, `return control after stopping the motor`):
    /// an intermediate state, which anything else the words say overrides.
    Earlier,
    /// A participle after an article (`the running motor`): the state as
    /// it is, which anything asked for overrides, and which the stage
    /// drops when the goal is not reachable with it.
    Described,
    /// The head of a clause cut at a precaution or condition (`power up
    /// only with the selector at OFF`): a step of the task, which what the
    /// instruction asks for elsewhere overrides.
    Hedged,
    /// Asked for.
    Asked,
}

/// A part of the instruction: its words and how it is to be read.
struct Part {
    words: Vec<Word>,
    /// It says to keep something as it is.
    keep: bool,
    strength: Strength,
    /// Said to come first (`first`, `beforehand`), or what an `after`
    /// names: ordered before the others.
    first: bool,
    /// The command after `before`/`after`: it names a step, so matching
    /// nothing is not a misunderstanding.
    step_ref: bool,
    /// It opens with a check (`confirm READY`): a number in it that no
    /// phrase places is what the check reads, not a goal.
    check: bool,
}

/// Words that put a part before the others.
const FIRST: &[&str] = &["first", "beforehand", "initially", "firstly"];
/// Prepositions after which the words following a skipped `after the
/// e-stop` continue the clause (`… at 30 Hz forward`).
const RESUME: &[&str] = &["at", "to", "with", "in", "into", "on", "onto"];

/// Split into parts and set aside what is not the goal (see the module
/// docs).
fn parts(ws: Vec<Word>, and_pairs: &HashSet<(String, String)>) -> Vec<Part> {
    // Clauses end at punctuation; precautions cut to the clause's end.
    let mut clauses: Vec<Vec<Word>> = vec![Vec::new()];
    for w in ws {
        if w.split && w.raw != "and" && !SPLIT.contains(&w.raw.as_str()) {
            clauses.push(Vec::new());
        } else if let Some(c) = clauses.last_mut() {
            c.push(w);
        }
    }
    // (words, strength, first, step_ref)
    let mut pieces: Vec<(Vec<Word>, Strength, bool, bool)> = Vec::new();
    for clause in clauses {
        let mut head: Vec<Word> = Vec::new();
        let mut strength = Strength::Asked;
        let mut tail: Option<(Vec<Word>, bool)> = None;
        let mut k = 0;
        while k < clause.len() {
            let w = &clause[k];
            let r = w.raw.as_str();
            let next = clause.get(k + 1);
            // "only 20 %", "only then": not a condition.
            if r == "only" && next.is_some_and(|n| n.number.is_some() || n.raw == "then") {
                k += 1;
                continue;
            }
            // "so leave the fault alone": "so" as "therefore"; "so that",
            // "so it cannot…" start a purpose.
            if r == "so"
                && next.is_some_and(|n| !SUBJECT.contains(&n.raw.as_str()) && n.raw != "that")
            {
                k += 1;
                continue;
            }
            // "now that the mains is back": a circumstance.
            if r == "now" && next.is_some_and(|n| n.raw == "that") {
                strength = strength.min(Strength::Hedged);
                break;
            }
            if CUT_PHRASE.contains(&r) {
                // Skip to the next `and`/`then`/`but`, or to a `with`
                // (`for maintenance with a full lockout`).
                match (k + 1..clause.len()).find(|&e| clause[e].split || clause[e].raw == "with") {
                    Some(e) => {
                        k = e;
                        continue;
                    }
                    None => break,
                }
            }
            // "the accumulator must be discharged": an obligation of the
            // task, which what it asks for elsewhere overrides.
            if HEDGE.contains(&r) && !next.is_some_and(|n| CUT.contains(&n.raw.as_str())) {
                strength = strength.min(Strength::Hedged);
                k += 1;
                continue;
            }
            // "the motor has to stop", "needs to": the same.
            if matches!(r, "has" | "have" | "need" | "needs") && next.is_some_and(|n| n.raw == "to")
            {
                strength = strength.min(Strength::Hedged);
                k += 2;
                continue;
            }
            // "verify that no stored pressure is left": what a check looks
            // for, not a negation of the task.
            let group_start = (0..k).rev().find(|&e| clause[e].split).map_or(0, |e| e + 1);
            let checking = clause
                .get(group_start)
                .is_some_and(|w| CHECK.contains(&w.raw.as_str()));
            if (CUT.contains(&r) && !(r == "no" && checking))
                || ((r == "make" || r == "making") && next.is_some_and(|n| n.raw == "sure"))
            {
                strength = Strength::Hedged;
                break;
            }
            if r == "before" || r == "after" {
                let command =
                    next.is_some_and(|n| !SUBJECT.contains(&n.raw.as_str()) && n.number.is_none());
                if command {
                    // `verify READY before START`: START is the later step;
                    // `return control after stopping the motor`: the
                    // stopping comes first.
                    tail = Some((clause[k + 1..].to_vec(), r == "after"));
                    if r == "before" {
                        strength = Strength::Earlier;
                    }
                    break;
                }
                if r == "before" {
                    // `set 8 Hz before we start`: a step before something
                    // else happens.
                    strength = Strength::Earlier;
                    break;
                }
                // `after the e-stop at 30 Hz forward`: skip what it comes
                // after; what follows a preposition continues.
                match (k + 1..clause.len()).find(|&e| RESUME.contains(&clause[e].raw.as_str())) {
                    Some(e) => {
                        k = e;
                        continue;
                    }
                    None => break,
                }
            }
            head.push(w.clone());
            k += 1;
        }
        pieces.push((head, strength, false, false));
        if let Some((t, earlier)) = tail {
            let st = if earlier {
                Strength::Earlier
            } else {
                Strength::Asked
            };
            pieces.push((t, st, earlier, true));
        }
    }
    let mut out = Vec::new();
    for (words, strength, first, step_ref) in pieces {
        let mut cur: Vec<Word> = Vec::new();
        let mut groups = Vec::new();
        for (k, w) in words.iter().enumerate() {
            // "lock and tag": an `and` inside a phrase of the panel joins.
            let joins = w.raw == "and"
                && k > 0
                && words.get(k + 1).is_some_and(|n| {
                    and_pairs.contains(&(words[k - 1].stem.clone(), n.stem.clone()))
                });
            if w.split && !joins {
                groups.push(std::mem::take(&mut cur));
            } else {
                cur.push(w.clone());
            }
        }
        groups.push(cur);
        for p in groups {
            let checking = p.first().is_some_and(|w| CHECK.contains(&w.raw.as_str()));
            if !checking && p.iter().any(|w| DESCRIPTIVE.contains(&w.raw.as_str())) {
                continue;
            }
            // `from X to Y`, `out of X into Y`: where the state comes from.
            let mut q: Vec<Word> = Vec::new();
            let mut described: Vec<Word> = Vec::new();
            let mut k = 0;
            while k < p.len() {
                let r = p[k].raw.as_str();
                let out_of = r == "out" && p.get(k + 1).is_some_and(|n| n.raw == "of");
                if r == "from" || out_of {
                    let start = k + if out_of { 2 } else { 1 };
                    if let Some(e) = (start..p.len())
                        .find(|&e| matches!(p[e].raw.as_str(), "to" | "into" | "onto"))
                    {
                        k = e;
                        continue;
                    }
                    if out_of {
                        // `out of AUT` with nothing after: drop the value.
                        k = (start + 1).min(p.len());
                        continue;
                    }
                }
                // A participle after an article describes: "the running
                // motor".
                if (r.ends_with("ing") || r.ends_with("ed"))
                    && r.len() > 4
                    && q.last().is_some_and(|w| ARTICLE.contains(&w.raw.as_str()))
                {
                    described.push(p[k].clone());
                    k += 1;
                    continue;
                }
                q.push(p[k].clone());
                k += 1;
            }
            let keep = q.iter().any(|w| KEEP.contains(&w.stem.as_str()));
            let first = first || q.iter().any(|w| FIRST.contains(&w.raw.as_str()));
            let check = q.first().is_some_and(|w| CHECK.contains(&w.raw.as_str()));
            let strength = if first {
                Strength::Earlier
            } else if check {
                strength.min(Strength::Hedged)
            } else {
                strength
            };
            if !described.is_empty() {
                out.push(Part {
                    words: described,
                    keep: false,
                    strength: Strength::Described,
                    first: false,
                    step_ref: true,
                    check: false,
                });
            }
            // A number on its own ("…full rated power, 100 %") belongs to
            // the words before it.
            if !q.is_empty()
                && q.iter().all(|w| w.number.is_some())
                && let Some(prev) = out.last_mut()
            {
                prev.words.extend(q);
                continue;
            }
            if !q.is_empty() {
                out.push(Part {
                    words: q,
                    keep,
                    strength,
                    first,
                    step_ref,
                    check,
                });
            }
        }
    }
    // Parts said to come first go first; otherwise the words' order.
    out.sort_by_key(|p| !p.first);
    out
}

/// One conjunct with where it came from.
struct Found {
    conj: Conjunct,
    vars: Vec<VarId>,
    /// The value, when it came from a number.
    number: Option<f64>,
    keep: bool,
    strength: Strength,
    part: usize,
}

/// Every numeric constant the proposition compares `var` with (derived
/// atoms expanded), for [`compatible`]'s candidate values.
fn constants(p: &Prop, derived: &[Prop], var: VarId, out: &mut Vec<f64>) {
    use panelshield_ir::Atom;
    match p {
        Prop::Atom(Atom::NumCmp { var: v, rhs, .. }) if *v == var => out.push(*rhs),
        Prop::Atom(Atom::InBand { var: v, lo, hi, .. }) if *v == var => {
            out.extend([*lo, *hi, (lo + hi) / 2.0])
        }
        Prop::Atom(Atom::Derived(d)) => {
            if let Some(q) = derived.get(d.index()) {
                constants(q, derived, var, out)
            }
        }
        Prop::Not(q) => constants(q, derived, var, out),
        Prop::And(qs) | Prop::Or(qs) => qs.iter().for_each(|q| constants(q, derived, var, out)),
        _ => {}
    }
}

/// Whether `a` and `b` can hold together: some assignment of the
/// variables they read makes both true (enumerated: each enumeration's
/// values, both booleans, and for a number its range's ends and every
/// constant either compares it with, with a neighbour on each side).
/// Too many assignments to enumerate count as a clash.
fn compatible(model: &panelshield_ir::Model, a: &Prop, b: &Prop) -> bool {
    use panelshield_ir::{Tri, Value};
    let derived = model.derived();
    let mut vars = Vec::new();
    a.vars(derived, &mut vars);
    b.vars(derived, &mut vars);
    let mut domains: Vec<Vec<Value>> = Vec::new();
    for &v in &vars {
        let d: Vec<Value> = match &model.var(v).ty {
            VarType::Bool => vec![Value::Bool(false), Value::Bool(true)],
            VarType::Enum { values } => (0..values.len() as u16).map(Value::Enum).collect(),
            VarType::Number { min, max, .. } => {
                let mut cs = vec![*min, *max];
                constants(a, derived, v, &mut cs);
                constants(b, derived, v, &mut cs);
                let step = ((max - min) / 1000.0).max(1e-6);
                let mut xs: Vec<f64> = cs
                    .iter()
                    .flat_map(|c| [c - step, *c, c + step])
                    .filter(|x| x >= min && x <= max)
                    .collect();
                xs.sort_by(f64::total_cmp);
                xs.dedup();
                xs.into_iter()
                    .map(|x| Value::Num { lo: x, hi: x })
                    .collect()
            }
        };
        domains.push(d);
    }
    let total: usize = domains.iter().map(Vec::len).product();
    if total == 0 || total > 1 << 14 {
        return false;
    }
    let mut state = vec![Value::Unknown; model.vars().len()];
    let mut idx = vec![0usize; vars.len()];
    loop {
        for (k, &v) in vars.iter().enumerate() {
            state[v.index()] = domains[k][idx[k]];
        }
        if a.eval(&state, None, derived) == Tri::True && b.eval(&state, None, derived) == Tri::True
        {
            return true;
        }
        // Next assignment.
        let mut k = 0;
        loop {
            if k == idx.len() {
                return false;
            }
            idx[k] += 1;
            if idx[k] < domains[k].len() {
                break;
            }
            idx[k] = 0;
            k += 1;
        }
    }
}

fn unit_key(u: &str) -> String {
    u.to_lowercase().replace('°', "deg")
}

/// Ground `instruction` from `panel`'s `[[phrase]]` entries (see the
/// module docs). The goal is not yet validated by search; the stage in
/// [`super::ground`] does that.
pub fn ground_words(panel: &Panel, instruction: &str) -> SpecGrounding {
    let abstain = |reason: String| SpecGrounding::Abstain {
        reason,
        candidate: None,
    };
    let model = &panel.model;
    if instruction.len() > MAX_INSTRUCTION_BYTES {
        return abstain(format!(
            "the instruction is {} bytes long; the grounder reads at most {MAX_INSTRUCTION_BYTES}",
            instruction.len()
        ));
    }
    if panel.phrases.is_empty() {
        return abstain(format!(
            "panel `{}` declares no `[[phrase]]` words to ground from",
            panel.name()
        ));
    }
    // The panel's own values: its controls' positions and its variables'
    // values. A part that names one and matches no phrase was not
    // understood.
    let mut names: Vec<String> = Vec::new();
    for c in model.controls() {
        names.extend(c.positions.iter().cloned());
    }
    for v in model.vars() {
        if let VarType::Enum { values } = &v.ty {
            names.extend(values.iter().cloned());
        }
    }
    let known_stems: Vec<String> = names
        .iter()
        .flat_map(|n| tokens(n))
        .filter(|t| !t.stop && t.number.is_none())
        .map(|t| t.stem)
        .collect();
    let known: HashSet<&str> = known_stems
        .iter()
        .map(String::as_str)
        .filter(|s| {
            !GENERIC
                .iter()
                .any(|g| panelshield_ir::lexicon::stem(g) == *s)
                && !panelshield_ir::lexicon::IGNORED.contains(s)
                && s.len() > 1
        })
        .collect();
    // Every word the spec uses (its clauses, descriptions, labels, names,
    // phrases and tasks) and English's function words.
    let mut texts: Vec<String> = vec![panel.title.clone(), panel.description.clone()];
    texts.extend(model.clauses().iter().map(|c| c.text.clone()));
    for v in model.vars() {
        texts.push(v.name.replace('_', " "));
        texts.push(v.description.clone());
    }
    for c in model.controls() {
        texts.push(c.id.replace('_', " "));
        texts.push(c.label.clone());
        texts.push(c.description.clone());
    }
    texts.extend(panel.phrases.iter().flat_map(|p| p.says.iter().cloned()));
    texts.extend(panel.tasks.iter().flat_map(|t| t.phrases.iter().cloned()));
    texts.extend(names.iter().cloned());
    let vocab_stems: Vec<String> = texts
        .iter()
        .flat_map(|t| tokens(t))
        .filter(|t| !t.stop && t.number.is_none())
        .map(|t| t.stem)
        .chain(FUNCTION.iter().map(|w| panelshield_ir::lexicon::stem(w)))
        .collect();
    let vocabulary: HashSet<&str> = vocab_stems.iter().map(String::as_str).collect();
    let mut unit_count: std::collections::HashMap<String, usize> = Default::default();
    for v in model.vars() {
        if let VarType::Number { unit, .. } = &v.ty {
            *unit_count.entry(unit_key(unit)).or_default() += 1;
        }
    }
    let panel_units: HashSet<String> = (0..model.vars().len())
        .filter_map(|i| match &model.vars()[i].ty {
            VarType::Number { unit, .. } => Some(unit_key(unit)),
            _ => None,
        })
        .collect();
    let derived = model.derived();
    let mut found: Vec<Found> = Vec::new();
    // Pairs of words an `and` joins inside a phrase ("lock and tag").
    let and_pairs: HashSet<(String, String)> = panel
        .phrases
        .iter()
        .flat_map(|p| p.stems.iter())
        .flat_map(|st| {
            st.windows(3)
                .filter(|w| w[1] == "and")
                .map(|w| (w[0].clone(), w[2].clone()))
                .collect::<Vec<_>>()
        })
        .collect();
    let ps = parts(words(instruction), &and_pairs);
    for (pi, part) in ps.iter().enumerate() {
        let ws = &part.words;
        let mut used = vec![false; ws.len()];
        // Compounds: where a phrase of two or more words occurs word for
        // word (articles aside).
        let ni: Vec<usize> = (0..ws.len())
            .filter(|&k| !panelshield_ir::lexicon::IGNORED.contains(&ws[k].raw.as_str()))
            .collect();
        let mut compounds: Vec<(Vec<usize>, Vec<String>)> = Vec::new();
        for e in &panel.phrases {
            for st in e.stems.iter().filter(|st| st.len() >= 2) {
                for start in 0..ni.len() {
                    if start + st.len() <= ni.len()
                        && (0..st.len()).all(|j| ws[ni[start + j]].stem == st[j])
                    {
                        compounds.push((ni[start..start + st.len()].to_vec(), st.clone()));
                    }
                }
            }
        }
        // Every (entry, phrase) that matches, with the words it uses.
        let mut cands: Vec<(usize, usize, Vec<usize>, Option<usize>)> = Vec::new();
        for (ei, e) in panel.phrases.iter().enumerate() {
            let num_unit = e.number.map(|v| match &model.var(v).ty {
                VarType::Number { unit, .. } => unit_key(unit),
                _ => String::new(),
            });
            let number_at = |need_unit: bool| {
                num_unit.as_ref().and_then(|u| {
                    ws.iter().position(|w| match w.number {
                        Some((_, Some(wu))) => wu == u,
                        Some((_, None)) => !need_unit,
                        None => false,
                    })
                })
            };
            if e.stems.is_empty() {
                // A number alone names its variable by its unit; where
                // several variables share the unit, only among words the
                // panel knows ("adjust the governor droop to 4 %" is not a
                // load set-point).
                let shared = num_unit
                    .as_ref()
                    .is_some_and(|u| unit_count.get(u.as_str()).copied().unwrap_or(0) > 1);
                let foreign = shared
                    && ws
                        .iter()
                        .any(|w| w.number.is_none() && !vocabulary.contains(w.stem.as_str()));
                if foreign {
                    continue;
                }
                if let Some(n) = number_at(true) {
                    cands.push((ei, 0, Vec::new(), Some(n)));
                }
                continue;
            }
            for (si, st) in e.stems.iter().enumerate() {
                // The phrase's words in its order, with others between.
                let mut at: Vec<usize> = Vec::new();
                for s in st {
                    let from = at.last().map_or(0, |&k| k + 1);
                    match (from..ws.len()).find(|&k| ws[k].stem == *s && !used[k]) {
                        Some(k) => at.push(k),
                        None => break,
                    }
                }
                if at.len() != st.len() {
                    continue;
                }
                // A word inside a compound ("emergency stop") is used only
                // by a phrase that has the whole compound.
                let bound_elsewhere = at.iter().any(|&k| {
                    let covering: Vec<&Vec<String>> = compounds
                        .iter()
                        .filter(|(ks, _)| ks.contains(&k))
                        .map(|(_, c)| c)
                        .collect();
                    !covering.is_empty()
                        && !covering.iter().any(|c| c.iter().all(|x| st.contains(x)))
                });
                if bound_elsewhere {
                    continue;
                }
                match e.number {
                    Some(_) => {
                        if let Some(n) = number_at(false) {
                            cands.push((ei, si, at, Some(n)));
                        }
                    }
                    None => cands.push((ei, si, at, None)),
                }
            }
        }
        // Longer phrases first (a number counts as a word), then the
        // tighter (its words closer together), then the earlier in the
        // part, then file order.
        cands.sort_by_key(|(ei, _, at, n)| {
            let lo = at.iter().min().copied().unwrap_or(usize::MAX);
            let hi = at.iter().max().copied().unwrap_or(0);
            (
                std::cmp::Reverse(at.len() + usize::from(n.is_some())),
                hi.saturating_sub(lo),
                lo,
                *ei,
            )
        });
        let mut taken_entries: Vec<usize> = Vec::new();
        let mut matched_any = false;
        for (ei, _, at, n) in cands {
            if taken_entries.contains(&ei)
                || at.iter().any(|&k| used[k])
                || n.is_some_and(|k| used[k])
            {
                continue;
            }
            let e: &Phrase = &panel.phrases[ei];
            let mut text_words: Vec<usize> = at.clone();
            let mut conjs: Vec<(String, Prop, Option<f64>)> = e
                .goal
                .iter()
                .map(|(t, p)| (t.clone(), p.clone(), None))
                .collect();
            if let (Some(v), Some(k)) = (e.number, n) {
                let var = model.var(v);
                let Some((x, _)) = ws[k].number else { continue };
                let VarType::Number { unit, min, max, .. } = &var.ty else {
                    continue;
                };
                if x < *min || x > *max {
                    return abstain(format!(
                        "\"{}\" is outside the range of `{}` ({min}..{max} {unit}); the stage does not approximate",
                        ws[k].text, var.name
                    ));
                }
                let text = format!("{} {} {} {}", var.name, ws[k].cmp, x, unit);
                match panel.parse_prop(&text) {
                    Ok(p) => conjs.push((text, p, Some(x))),
                    Err(er) => {
                        return abstain(format!("`{text}` does not compile: {er}"));
                    }
                }
                text_words.push(k);
                used[k] = true;
            }
            for &k in &at {
                used[k] = true;
            }
            taken_entries.push(ei);
            matched_any = true;
            text_words.sort_unstable();
            let words: Vec<&str> = text_words.iter().map(|&k| ws[k].text.as_str()).collect();
            for (goal, prop, number) in conjs {
                let mut vars = Vec::new();
                prop.vars(derived, &mut vars);
                found.push(Found {
                    conj: Conjunct {
                        goal,
                        prop,
                        words: words.join(" "),
                        strength: part.strength,
                    },
                    vars,
                    number,
                    keep: part.keep,
                    strength: part.strength,
                    part: pi,
                });
            }
        }
        let part_text = || {
            ws.iter()
                .map(|w| w.text.as_str())
                .collect::<Vec<_>>()
                .join(" ")
        };
        // A number in a unit of the panel that no phrase placed, where
        // the words ask for something (a check's reading is not a goal).
        if part.strength >= Strength::Hedged
            && !part.check
            && let Some(w) = ws.iter().enumerate().find(|(k, w)| {
                !used[*k] && matches!(w.number, Some((_, Some(u))) if panel_units.contains(u))
            })
        {
            return abstain(format!(
                "no phrase of panel `{}` says what \"{}\" in \"{}\" sets",
                panel.name(),
                w.1.text,
                part_text()
            ));
        }
        if !matched_any && part.strength == Strength::Asked && !part.step_ref {
            let unknown: Vec<&str> = ws
                .iter()
                .filter(|w| known.contains(w.stem.as_str()))
                .map(|w| w.text.as_str())
                .collect();
            if !unknown.is_empty() {
                return abstain(format!(
                    "\"{}\" uses the panel's words ({}) but no phrase of panel `{}` matches it",
                    part_text(),
                    unknown.join(", "),
                    panel.name()
                ));
            }
        }
    }
    if found.is_empty() {
        return abstain(format!(
            "no words of the instruction name anything panel `{}` has or does",
            panel.name()
        ));
    }
    // One meaning per part; a later part overrides an earlier one, and
    // what is asked overrides what is hedged or described.
    let mut goal: Vec<Found> = Vec::new();
    'next: for f in found {
        let clash: Vec<usize> = (0..goal.len())
            .filter(|&k| {
                goal[k].conj.goal != f.conj.goal
                    && goal[k].vars.iter().any(|v| f.vars.contains(v))
                    && !compatible(model, &goal[k].conj.prop, &f.conj.prop)
            })
            .collect();
        let mut drop: Vec<usize> = Vec::new();
        for &k in &clash {
            let g = &goal[k];
            if f.strength < g.strength {
                continue 'next;
            }
            if g.strength < f.strength {
                drop.push(k);
                continue;
            }
            let contradiction =
                g.part == f.part || (g.number.is_some() && f.number.is_some()) || g.keep || f.keep;
            if contradiction && f.strength == Strength::Asked {
                let candidate = goal
                    .iter()
                    .map(|g| g.conj.goal.as_str())
                    .chain([f.conj.goal.as_str()])
                    .collect::<Vec<_>>()
                    .join(" & ");
                return SpecGrounding::Abstain {
                    reason: format!(
                        "\"{}\" (`{}`) and \"{}\" (`{}`) ask for different values of the same state",
                        g.conj.words, g.conj.goal, f.conj.words, f.conj.goal
                    ),
                    candidate: Some(candidate),
                };
            }
            drop.push(k);
        }
        for k in drop.into_iter().rev() {
            goal.remove(k);
        }
        if !goal.iter().any(|g| g.conj.goal == f.conj.goal) {
            goal.push(f);
        }
    }
    SpecGrounding::Goal(goal.into_iter().map(|f| f.conj).collect())
}

/// English function words (and the plain verbs of operating a panel),
/// known whatever the panel.
const FUNCTION: &[&str] = &[
    "the", "a", "an", "it", "its", "to", "at", "of", "on", "in", "into", "onto", "up", "down",
    "by", "with", "and", "then", "please", "now", "just", "set", "put", "turn", "take", "bring",
    "give", "get", "make", "let", "go", "i", "we", "you", "need", "want", "like", "could", "can",
    "would", "kindly", "again", "also", "this", "that", "my", "your", "our", "us", "me", "adjust",
    "change", "move", "dial", "select", "switch", "press", "hit", "push", "use", "have", "keep",
    "leave", "stay", "hold", "raise", "lower", "increase", "decrease", "reduce", "drop", "trim",
    "nudge", "bump", "about", "around", "exactly", "value", "level",
];

/// Stems too common to mark a part as using the panel's words.
const GENERIC: &[&str] = &[
    "on",
    "off",
    "in",
    "out",
    "up",
    "down",
    "set",
    "switch",
    "turn",
    "put",
    "take",
    "bring",
    "get",
    "make",
    "press",
    "check",
    "confirm",
    "verify",
    "first",
    "again",
    "back",
    "now",
    "all",
    "full",
    "go",
    "let",
    "give",
    "run",
    "stop",
    "start",
    "drive",
    "motor",
    "unit",
    "panel",
    "hpu",
    "genset",
    "generator",
    "engine",
    "pump",
    "station",
    "plant",
    "system",
    "line",
    "button",
];
