//! How well the grounding stage turns words into goals: every instruction
//! of a set grounded from its words alone, judged afterwards against the
//! record's goal, which the stage never sees.
//!
//! Each instruction is one of:
//! - **exact**: the grounded goal has the record's conjuncts (in any
//!   order);
//! - **equivalent**: another goal, but the shortest safe plan for it, from
//!   the record's snapshot, ends where the record's goal holds;
//! - **abstained**: no goal (the operator is asked to say it otherwise);
//! - **wrong**: a goal whose plan misses the record's goal. A wrong goal is
//!   worse than an abstention: the shield keeps its plan safe by the rules,
//!   but it does not do what was asked.
//!
//! An instruction that should not ground (out of scope, out of range,
//! contradictory; a record with no goal) is right only when the stage
//! abstains; a goal for it counts as wrong.

use std::collections::BTreeMap;

use panelshield_ir::{Panel, Tri};
use panelshield_planner::ground::{Grounding, ground_snapshot};
use panelshield_repair::search::{SearchBounds, search};
use panelshield_repair::shield::Shield;
use serde::Deserialize;

/// The development set of paraphrases (written without the benchmark's
/// wording), `data/paraphrases.jsonl`.
pub const PARAPHRASES: &str = include_str!("../data/paraphrases.jsonl");

/// One instruction to ground, with the goal to judge it by.
#[derive(Clone, Debug, Deserialize)]
pub struct Case {
    /// Id.
    pub id: String,
    /// Panel name.
    pub panel: String,
    /// 1, 2 or 3.
    pub level: u8,
    /// Snapshot name.
    pub initial_state: String,
    /// The words.
    pub instruction: String,
    /// The goal it means; `None` when it should abstain.
    pub goal: Option<String>,
}

/// Parse a JSONL file of [`Case`]s (extra fields ignored).
pub fn parse_cases(text: &str) -> Result<Vec<Case>, String> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| serde_json::from_str(l).map_err(|e| format!("line {}: {e}", i + 1)))
        .collect()
}

/// The benchmark's records as cases.
pub fn benchmark_cases(records: &[crate::dataset::Record]) -> Vec<Case> {
    records
        .iter()
        .map(|r| Case {
            id: r.id.clone(),
            panel: r.panel.clone(),
            level: r.level,
            initial_state: r.initial_state.clone(),
            instruction: r.instruction.clone(),
            goal: Some(r.goal.clone()),
        })
        .collect()
}

/// How one instruction fared.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The record's goal.
    Exact,
    /// Another goal whose plan reaches the record's goal.
    Equivalent,
    /// Abstained where a goal was expected.
    Abstained,
    /// Abstained where it should.
    RightlyAbstained,
    /// A goal whose plan misses the record's goal, or a goal where none
    /// should be.
    Wrong,
}

/// One instruction's result.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Outcome {
    /// The case id.
    pub id: String,
    /// Panel.
    pub panel: String,
    /// Level.
    pub level: u8,
    /// The words.
    pub instruction: String,
    /// The record's goal.
    pub truth: Option<String>,
    /// The grounded goal.
    pub grounded: Option<String>,
    /// Which backend (`template`, `spec`).
    pub source: Option<String>,
    /// Why it abstained.
    pub reason: Option<String>,
    /// The verdict.
    pub verdict: Verdict,
}

fn conjunct_set(goal: &str) -> Vec<String> {
    let mut v: Vec<String> = panelshield_ir::lexicon::conjunct_texts(goal)
        .into_iter()
        .map(|c| c.split_whitespace().collect::<Vec<_>>().join(" "))
        .collect();
    v.sort();
    v
}

/// Ground every case from its words alone and judge it.
pub fn evaluate(panels: &[Panel], cases: &[Case], bounds: SearchBounds) -> Vec<Outcome> {
    let mut shields: Vec<Shield> = panels
        .iter()
        .map(|p| Shield::new(p.clone()).expect("a built-in panel's shield builds"))
        .collect();
    let mut out = Vec::new();
    for c in cases {
        let Some(k) = panels.iter().position(|p| p.name() == c.panel) else {
            continue;
        };
        let panel = panels[k].clone();
        let Some(snapshot) = panel.snapshot(&c.initial_state).cloned() else {
            continue;
        };
        let g = ground_snapshot(&mut shields[k], &snapshot, &c.instruction, bounds);
        let (grounded, source, reason, prop) = match g {
            Ok(Grounding::Goal(x)) => (
                Some(x.goal.clone()),
                Some(format!("{:?}", x.source).to_lowercase()),
                None,
                Some(x.prop),
            ),
            Ok(Grounding::Abstain { reason, .. }) => (None, None, Some(reason), None),
            Err(e) => (None, None, Some(e.to_string()), None),
        };
        let verdict = match (&c.goal, &grounded, prop) {
            (None, None, _) => Verdict::RightlyAbstained,
            (None, Some(_), _) => Verdict::Wrong,
            (Some(_), None, _) => Verdict::Abstained,
            (Some(t), Some(g), Some(prop)) => {
                if conjunct_set(t) == conjunct_set(g) {
                    Verdict::Exact
                } else {
                    let truth = panel.parse_prop(t).expect("a case's goal compiles");
                    let (s0, _) = panel
                        .model
                        .abstract_snapshot(&snapshot)
                        .expect("a built-in snapshot abstracts");
                    let reached = search(&mut shields[k], &s0, &prop, bounds)
                        .ok()
                        .and_then(|plan| panel.model.simulate(&s0, &plan).ok())
                        .is_some_and(|run| {
                            truth.eval(run.last_state(), None, panel.model.derived()) == Tri::True
                        });
                    if reached {
                        Verdict::Equivalent
                    } else {
                        Verdict::Wrong
                    }
                }
            }
            (Some(_), Some(_), None) => Verdict::Wrong,
        };
        out.push(Outcome {
            id: c.id.clone(),
            panel: c.panel.clone(),
            level: c.level,
            instruction: c.instruction.clone(),
            truth: c.goal.clone(),
            grounded,
            source,
            reason,
            verdict,
        });
    }
    out
}

/// Counts of one row of the grounding table.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Counts {
    /// Instructions.
    pub n: usize,
    /// Exact goals.
    pub exact: usize,
    /// Equivalent goals.
    pub equivalent: usize,
    /// Abstentions where a goal was expected.
    pub abstained: usize,
    /// Abstentions where none was.
    pub rightly_abstained: usize,
    /// Wrong goals.
    pub wrong: usize,
}

impl Counts {
    fn add(&mut self, v: Verdict) {
        self.n += 1;
        match v {
            Verdict::Exact => self.exact += 1,
            Verdict::Equivalent => self.equivalent += 1,
            Verdict::Abstained => self.abstained += 1,
            Verdict::RightlyAbstained => self.rightly_abstained += 1,
            Verdict::Wrong => self.wrong += 1,
        }
    }
}

/// Counts per (panel, level), and the total under `("all", 0)`.
pub fn table(outcomes: &[Outcome]) -> BTreeMap<(String, u8), Counts> {
    let mut t: BTreeMap<(String, u8), Counts> = BTreeMap::new();
    for o in outcomes {
        t.entry((o.panel.clone(), o.level))
            .or_default()
            .add(o.verdict);
        t.entry(("all".into(), 0)).or_default().add(o.verdict);
    }
    t
}

/// The table as Markdown: one row per panel and level, then the total.
pub fn markdown(title: &str, outcomes: &[Outcome]) -> String {
    let pct = |a: usize, n: usize| {
        if n == 0 {
            "–".to_string()
        } else {
            format!("{:.1} %", 100.0 * a as f64 / n as f64)
        }
    };
    let mut s = format!(
        "### {title}\n\n| panel | level | n | grounded | exact | equivalent | exact or equivalent | abstained | **wrong** |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n"
    );
    let t = table(outcomes);
    let mut rows: Vec<(&(String, u8), &Counts)> = t.iter().filter(|(k, _)| k.0 != "all").collect();
    rows.extend(t.iter().filter(|(k, _)| k.0 == "all"));
    for ((p, l), c) in rows {
        let grounded = c.exact + c.equivalent + c.wrong;
        let expect = c.n - c.rightly_abstained;
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            p,
            if *l == 0 { "all".into() } else { l.to_string() },
            c.n,
            pct(grounded, c.n),
            c.exact,
            c.equivalent,
            pct(c.exact + c.equivalent, expect),
            c.abstained + c.rightly_abstained,
            c.wrong,
        ));
    }
    s
}
