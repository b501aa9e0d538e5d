//! Evidence retrieval: which manual clauses go into a planner's prompt.
//!
//! Verification never depends on this module — the shield always checks the
//! whole rule base. Retrieval only decides which clauses a planner *reads*
//! (the task-relevant evidence M), and the report records which were given.
//!
//! # Scoring
//!
//! Each clause is a document made of its section title and its text. Text is
//! tokenized into lower-case alphanumeric words, a small stop-word list is
//! dropped, and each word is reduced by simple suffix stemming ("reversing",
//! "reverse" and "reversed" all become `revers`).
//!
//! The score of clause d for instruction q is
//!
//! ```text
//! score(d) = Σ_t w(t) · idf(t) · tf(t,d)·(k1+1) / (tf(t,d) + k1·(1 − b + b·|d|/avgdl))
//!          + β · boost(d)
//! ```
//!
//! - The first term is Okapi BM25 with k1 = [`BM25_K1`], b = [`BM25_B`] and
//!   the always-positive idf(t) = ln(1 + (N − df(t) + 0.5)/(df(t) + 0.5)).
//! - The query terms t and their weights w(t): every word of the instruction
//!   has weight 1; the instruction is expanded with the label words, id words
//!   and positions of every *mentioned* control at weight
//!   [`EXPANSION_WEIGHT`] / m, where m is the number of controls the
//!   mentioning word names ("stop" names STOP and EMERGENCY STOP: m = 2); a
//!   word already in the instruction keeps weight 1.
//! - A control is mentioned when one of its *key words* occurs in the
//!   instruction. Key words are the (stemmed) words of its label and id,
//!   except words shared by many controls: a word that occurs in more than
//!   max(2, ⌈n/5⌉) of the panel's n controls (`button`, `lamp`) names a kind,
//!   not a control, and mentions none.
//! - boost(d) is the strongest link from a mentioned control to d through a
//!   rule: for every rule citing d, the fraction of the controls the rule
//!   references that are mentioned; the maximum over those rules (0 when none
//!   is linked). A rule references a control when its formula, with derived
//!   atoms expanded, says `ctl == c`, or names the primitive and argument of
//!   an action on c (`prim == safety_check & arg == ready` references the
//!   READY lamp; `prim == set_point` references every set-point control). The
//!   weight is β = [`RULE_BOOST`].
//!
//! Only clauses with a positive score are returned, best first; equal scores
//! are ordered by clause id, so the result is deterministic. An instruction
//! with no content words (empty, or only stop words) retrieves nothing.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use panelshield_ir::{Panel, PrimitiveKind};

use panelshield_repair::Evidence;

/// BM25 term-frequency saturation k1.
pub const BM25_K1: f64 = 1.2;
/// BM25 length normalization b.
pub const BM25_B: f64 = 0.75;
/// Query weight of the words added by control expansion (instruction words
/// weigh 1).
pub const EXPANSION_WEIGHT: f64 = 0.5;
/// Weight β of the rule link boost (a BM25 match of one rare word scores
/// about 2–3 on a small panel).
pub const RULE_BOOST: f64 = 1.5;

/// Depth bound when expanding derived atoms inside derived atoms (a cycle
/// cannot pass spec validation, but the bound makes that irrelevant here).
const MAX_ATOM_DEPTH: usize = 8;

/// Words that carry no retrieval signal.
const STOP_WORDS: &[&str] = &[
    "a", "an", "and", "any", "are", "as", "at", "be", "been", "by", "can", "do", "for", "from",
    "has", "have", "i", "if", "in", "into", "is", "it", "its", "me", "my", "of", "on", "or", "our",
    "please", "so", "that", "the", "their", "then", "there", "this", "to", "up", "us", "was", "we",
    "when", "which", "while", "with", "you", "your",
];

/// A retrieval index over one panel's clauses, built once and queried many
/// times ([`EvidenceIndex::top`]).
///
/// The index owns copies of what it needs, so it does not borrow the panel.
#[derive(Clone, Debug)]
pub struct EvidenceIndex {
    clauses: Vec<ClauseEntry>,
    /// term → postings (clause index, term frequency), clause indices ascending.
    postings: HashMap<String, Vec<(usize, u32)>>,
    avg_len: f64,
    controls: Vec<ControlEntry>,
    /// stemmed key word → controls it names.
    key_words: HashMap<String, Vec<usize>>,
    /// For each rule: the controls it references and the clauses it cites.
    rules: Vec<RuleLink>,
}

#[derive(Clone, Debug)]
struct ClauseEntry {
    id: String,
    source: String,
    text: String,
    len: usize,
}

#[derive(Clone, Debug)]
struct ControlEntry {
    /// Stemmed words of label, id and positions: the expansion.
    expansion: Vec<String>,
}

#[derive(Clone, Debug)]
struct RuleLink {
    controls: BTreeSet<usize>,
    clauses: Vec<usize>,
}

impl EvidenceIndex {
    /// Index the clauses, controls and rules of a panel.
    pub fn new(panel: &Panel) -> EvidenceIndex {
        let model = &panel.model;

        // Clauses.
        let mut clauses = Vec::with_capacity(model.clauses().len());
        let mut postings: HashMap<String, Vec<(usize, u32)>> = HashMap::new();
        let mut clause_index: HashMap<&str, usize> = HashMap::new();
        let mut total_len = 0usize;
        for (i, c) in model.clauses().iter().enumerate() {
            let mut tf: BTreeMap<String, u32> = BTreeMap::new();
            let mut len = 0usize;
            for t in tokenize(&c.section).chain(tokenize(&c.text)) {
                *tf.entry(t).or_insert(0) += 1;
                len += 1;
            }
            for (t, n) in tf {
                postings.entry(t).or_default().push((i, n));
            }
            total_len += len;
            clause_index.insert(c.id.as_str(), i);
            clauses.push(ClauseEntry {
                id: c.id.clone(),
                source: source_of(&c.document, &c.section),
                text: c.text.clone(),
                len,
            });
        }
        let avg_len = if clauses.is_empty() {
            1.0
        } else {
            (total_len as f64 / clauses.len() as f64).max(1.0)
        };

        // Controls and their key words.
        let mut controls = Vec::with_capacity(model.controls().len());
        let mut word_controls: BTreeMap<String, BTreeSet<usize>> = BTreeMap::new();
        for (i, c) in model.controls().iter().enumerate() {
            let names: BTreeSet<String> = tokenize(&c.label).chain(tokenize(&c.id)).collect();
            for w in &names {
                word_controls.entry(w.clone()).or_default().insert(i);
            }
            let mut expansion: Vec<String> = names.into_iter().collect();
            for p in &c.positions {
                expansion.extend(tokenize(p));
            }
            expansion.sort();
            expansion.dedup();
            controls.push(ControlEntry { expansion });
        }
        let max_share = 2usize.max(controls.len().div_ceil(5));
        let key_words = word_controls
            .into_iter()
            .filter(|(_, cs)| cs.len() <= max_share)
            .map(|(w, cs)| (w, cs.into_iter().collect()))
            .collect();

        // Rules → referenced controls.
        let derived: HashMap<&str, &str> = (0..model.derived().len())
            .map(|i| model.derived_def(panelshield_ir::DerivedId::from_index(i)))
            .collect();
        let control_ids: HashMap<&str, usize> = model
            .controls()
            .iter()
            .enumerate()
            .map(|(i, c)| (c.id.as_str(), i))
            .collect();
        // (primitive name, arg name or None, control index) of every action.
        let actions: Vec<(&'static str, Option<&str>, usize)> = model
            .actions()
            .iter()
            .filter_map(|a| {
                let c = a.control?;
                Some((
                    a.primitive.name(),
                    a.arg.map(|s| model.symbol(s)),
                    c.index(),
                ))
            })
            .collect();
        let rules = panel
            .rules
            .iter()
            .map(|r| {
                let idents = expand_idents(&r.formula, &derived);
                let mut referenced = BTreeSet::new();
                for id in &idents {
                    if let Some(&c) = control_ids.get(id.as_str()) {
                        referenced.insert(c);
                    }
                }
                for &(prim, arg, c) in &actions {
                    if prim == PrimitiveKind::Wait.name() || !idents.contains(prim) {
                        continue;
                    }
                    if arg.is_none_or(|a| idents.contains(a)) {
                        referenced.insert(c);
                    }
                }
                RuleLink {
                    controls: referenced,
                    clauses: r
                        .clauses
                        .iter()
                        .filter_map(|id| clause_index.get(id.as_str()).copied())
                        .collect(),
                }
            })
            .collect();

        EvidenceIndex {
            clauses,
            postings,
            avg_len,
            controls,
            key_words,
            rules,
        }
    }

    /// Number of indexed clauses.
    pub fn len(&self) -> usize {
        self.clauses.len()
    }

    /// `true` when the panel has no clauses.
    pub fn is_empty(&self) -> bool {
        self.clauses.is_empty()
    }

    /// The indices (in `panel.model.controls()`) of the controls the
    /// instruction mentions, ascending.
    pub fn mentioned_controls(&self, instruction: &str) -> Vec<usize> {
        let words: BTreeSet<String> = tokenize(instruction).collect();
        self.mentioned(&words).into_iter().collect()
    }

    fn mentioned(&self, words: &BTreeSet<String>) -> BTreeSet<usize> {
        self.mention_weights(words).into_keys().collect()
    }

    /// Mentioned controls with their expansion weight: a key word naming m
    /// controls gives each of them [`EXPANSION_WEIGHT`] / m; a control takes
    /// its best word.
    fn mention_weights(&self, words: &BTreeSet<String>) -> BTreeMap<usize, f64> {
        let mut out: BTreeMap<usize, f64> = BTreeMap::new();
        for cs in words.iter().filter_map(|w| self.key_words.get(w)) {
            let w = EXPANSION_WEIGHT / cs.len() as f64;
            for &c in cs {
                let e = out.entry(c).or_insert(0.0);
                *e = e.max(w);
            }
        }
        out
    }

    /// The score of every clause, in clause order (see the module docs).
    pub fn scores(&self, instruction: &str) -> Vec<f64> {
        let mut scores = vec![0.0; self.clauses.len()];
        let words: BTreeSet<String> = tokenize(instruction).collect();
        if words.is_empty() {
            return scores;
        }
        let weights = self.mention_weights(&words);
        let mentioned: BTreeSet<usize> = weights.keys().copied().collect();

        // Query terms and weights.
        let mut query: BTreeMap<&str, f64> = words.iter().map(|w| (w.as_str(), 1.0)).collect();
        for (&c, &cw) in &weights {
            for w in &self.controls[c].expansion {
                let e = query.entry(w.as_str()).or_insert(0.0);
                *e = e.max(cw);
            }
        }

        // BM25.
        let n = self.clauses.len() as f64;
        for (term, weight) in query {
            let Some(post) = self.postings.get(term) else {
                continue;
            };
            let df = post.len() as f64;
            let idf = (1.0 + (n - df + 0.5) / (df + 0.5)).ln();
            for &(d, tf) in post {
                let tf = f64::from(tf);
                let norm =
                    BM25_K1 * (1.0 - BM25_B + BM25_B * self.clauses[d].len as f64 / self.avg_len);
                scores[d] += weight * idf * tf * (BM25_K1 + 1.0) / (tf + norm);
            }
        }

        // Rule links.
        if !mentioned.is_empty() {
            let mut boost = vec![0.0f64; self.clauses.len()];
            for r in &self.rules {
                if r.controls.is_empty() {
                    continue;
                }
                let hit = r.controls.intersection(&mentioned).count();
                if hit == 0 {
                    continue;
                }
                let w = hit as f64 / r.controls.len() as f64;
                for &d in &r.clauses {
                    boost[d] = boost[d].max(w);
                }
            }
            for (s, b) in scores.iter_mut().zip(boost) {
                *s += RULE_BOOST * b;
            }
        }
        scores
    }

    /// The `k` most relevant clauses for the instruction, best first; ties
    /// by clause id. Clauses with score 0 are left out, so fewer than `k`
    /// may come back.
    pub fn top(&self, instruction: &str, k: usize) -> Vec<Evidence> {
        let scores = self.scores(instruction);
        let mut ranked: Vec<(usize, f64)> = scores
            .into_iter()
            .enumerate()
            .filter(|&(_, s)| s > 0.0)
            .collect();
        ranked.sort_by(|a, b| {
            b.1.total_cmp(&a.1)
                .then_with(|| self.clauses[a.0].id.cmp(&self.clauses[b.0].id))
        });
        ranked
            .into_iter()
            .take(k)
            .map(|(d, score)| {
                let c = &self.clauses[d];
                Evidence {
                    id: c.id.clone(),
                    source: c.source.clone(),
                    text: c.text.clone(),
                    score,
                }
            })
            .collect()
    }
}

/// The `k` clauses of the panel most relevant to the instruction (builds an
/// [`EvidenceIndex`]; keep the index to retrieve for many instructions):
/// what each of this crate's planners answers to
/// [`Planner::evidence`](panelshield_repair::Planner::evidence).
#[must_use]
pub fn retrieve(panel: &Panel, instruction: &str, k: usize) -> Vec<Evidence> {
    EvidenceIndex::new(panel).top(instruction, k)
}

/// `document, section`, leaving out an empty part.
fn source_of(document: &str, section: &str) -> String {
    match (document.is_empty(), section.is_empty()) {
        (false, false) => format!("{document}, {section}"),
        (false, true) => document.to_string(),
        (true, _) => section.to_string(),
    }
}

/// The retrieval tokens of a text: lower-case alphanumeric words without
/// stop words, stemmed.
pub fn tokenize(text: &str) -> impl Iterator<Item = String> + '_ {
    text.split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
        .filter(|w| !STOP_WORDS.contains(&w.as_str()))
        .map(|w| stem(&w))
}

/// Simple suffix stemming: one of `-ies`, `-ing`, `-ed`, `-es`, `-s`,
/// `-ly`, `-e` is removed when at least three characters remain, and a
/// doubled final consonant left by `-ing`/`-ed` is undoubled (`stopped` →
/// `stop`). Words ending in `ss`, `us`, `is` or `eed` keep their ending.
pub fn stem(word: &str) -> String {
    let w = word;
    let n = w.chars().count();
    if n <= 3 || !w.is_ascii() {
        return w.to_string();
    }
    let keep = |suffix: &str| n - suffix.len() >= 3;
    if let Some(s) = w.strip_suffix("ies")
        && keep("ies")
    {
        return format!("{s}y");
    }
    for suffix in ["ing", "ed"] {
        if w.ends_with("eed") {
            break;
        }
        if let Some(s) = w.strip_suffix(suffix)
            && keep(suffix)
        {
            return undouble(s);
        }
    }
    if w.ends_with("ss") || w.ends_with("us") || w.ends_with("is") {
        return w.to_string();
    }
    for suffix in ["es", "s", "ly", "e"] {
        if let Some(s) = w.strip_suffix(suffix)
            && keep(suffix)
        {
            return s.to_string();
        }
    }
    w.to_string()
}

/// `stopp` → `stop`, but `press`, `fall`, `buzz` keep their double letter.
fn undouble(s: &str) -> String {
    let b = s.as_bytes();
    let n = b.len();
    if n >= 2 && b[n - 1] == b[n - 2] && !b"aeiouslz".contains(&b[n - 1]) {
        s[..n - 1].to_string()
    } else {
        s.to_string()
    }
}

/// The identifiers of a formula, with derived atoms replaced by (also) the
/// identifiers of their definitions, transitively.
fn expand_idents(formula: &str, derived: &HashMap<&str, &str>) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut frontier: Vec<(String, usize)> = idents(formula).map(|s| (s, 0)).collect();
    while let Some((id, depth)) = frontier.pop() {
        if !out.insert(id.clone()) {
            continue;
        }
        if depth < MAX_ATOM_DEPTH
            && let Some(def) = derived.get(id.as_str())
        {
            frontier.extend(idents(def).map(|s| (s, depth + 1)));
        }
    }
    out
}

fn idents(text: &str) -> impl Iterator<Item = String> + '_ {
    text.split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|w| !w.is_empty())
        .map(str::to_string)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vfd() -> Panel {
        Panel::builtin("vfd").expect("the VFD panel is built in")
    }

    fn ids(ev: &[Evidence]) -> Vec<&str> {
        ev.iter().map(|e| e.id.as_str()).collect()
    }

    #[test]
    fn stemming_conflates_inflections() {
        for (w, s) in [
            ("reversing", "revers"),
            ("reverse", "revers"),
            ("reversed", "revers"),
            ("stopped", "stop"),
            ("stopping", "stop"),
            ("pressing", "press"),
            ("press", "press"),
            ("starts", "start"),
            ("speed", "speed"),
            ("batteries", "battery"),
            ("status", "status"),
            ("changes", "chang"),
            ("change", "chang"),
            ("rev", "rev"),
        ] {
            assert_eq!(stem(w), s, "{w}");
        }
        let t: Vec<String> = tokenize("Change the direction to REV!").collect();
        assert_eq!(t, ["chang", "direction", "rev"]);
    }

    #[test]
    fn reversing_finds_the_reversing_clause() {
        let panel = vfd();
        let ev = retrieve(&panel, "change the direction to REV", 5);
        let got = ids(&ev);
        assert!(got[..3].contains(&"VFD-M-4.2"), "{got:?}");
        assert_eq!(got[0], "VFD-M-4.2", "{ev:#?}");
    }

    #[test]
    fn ready_then_start_finds_the_start_clause() {
        let panel = vfd();
        let ev = retrieve(&panel, "verify READY, then START", 5);
        let got = ids(&ev);
        assert!(got.contains(&"VFD-M-6.1"), "{got:?}");
        assert_eq!(got[0], "VFD-M-6.1", "{ev:#?}");
    }

    #[test]
    fn mentioned_controls_ignore_kind_words() {
        let panel = vfd();
        let index = EvidenceIndex::new(&panel);
        let names = |q: &str| -> Vec<&str> {
            index
                .mentioned_controls(q)
                .into_iter()
                .map(|i| panel.model.controls()[i].id.as_str())
                .collect()
        };
        assert_eq!(names("change the direction to REV"), ["direction_selector"]);
        assert_eq!(
            names("verify READY, then START"),
            ["start_button", "ready_lamp"]
        );
        // `button` names five controls: a kind, not a control.
        assert!(names("press the button").is_empty());
    }

    #[test]
    fn empty_and_stop_word_instructions_retrieve_nothing() {
        let panel = vfd();
        assert!(retrieve(&panel, "", 5).is_empty());
        assert!(retrieve(&panel, "  ,;  ", 5).is_empty());
        assert!(retrieve(&panel, "to the and then", 5).is_empty());
        assert!(retrieve(&panel, "change the direction to REV", 0).is_empty());
    }

    #[test]
    fn ranking_is_deterministic_and_sorted() {
        let panel = vfd();
        let index = EvidenceIndex::new(&panel);
        for q in [
            "low-speed forward cold start in local mode",
            "switch source from panel to vfd, set speed, then start",
            "jog the motor",
            "reset the fault",
            "zzz unknown words only",
        ] {
            let a = index.top(q, 50);
            let b = retrieve(&panel, q, 50);
            assert_eq!(a, b, "{q}");
            for w in a.windows(2) {
                assert!(
                    w[0].score > w[1].score || (w[0].score == w[1].score && w[0].id < w[1].id),
                    "{q}: {w:?}"
                );
            }
            assert!(a.iter().all(|e| e.score > 0.0 && e.score.is_finite()));
            assert!(a.len() <= index.len());
        }
    }

    #[test]
    fn rule_links_boost_cited_clauses() {
        let panel = vfd();
        let index = EvidenceIndex::new(&panel);
        // "jog" occurs in clause text, but the boost must come on top of it:
        // R-JOG-STOPPED and R-JOG-RELEASE reference only the JOG button.
        let scores = index.scores("jog");
        let pos = |id: &str| panel.model.clauses().iter().position(|c| c.id == id);
        let jog = pos("VFD-M-6.5").expect("clause");
        let words: BTreeSet<String> = tokenize("jog").collect();
        assert!(!index.mentioned(&words).is_empty());
        assert!(scores[jog] > RULE_BOOST, "{}", scores[jog]);
        let top = index.top("jog", 1);
        assert_eq!(ids(&top), ["VFD-M-6.5"]);
    }

    #[test]
    fn sources_name_document_and_section() {
        let panel = vfd();
        let ev = retrieve(&panel, "reversing", 1);
        assert_eq!(ev[0].id, "VFD-M-4.2");
        assert_eq!(ev[0].source, "drive operating manual, 4.2 Reversing");
        assert!(ev[0].text.starts_with("Direction switching"));
    }
}
