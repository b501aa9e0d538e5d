//! Reports: terminal tables, the Markdown report, the JSON of every
//! record's outcome, and the SVG charts.
//!
//! The paper's numbers ([`PAPER`]) are quoted next to ours for reference,
//! always in columns headed "paper", never mixed into our numbers.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::BenchResult;
use super::methods::Method;
use super::metrics::{Cell, Mean, Rate};
use super::quality::Quality;
use super::svg::{Chart, Series};

/// One method's numbers as the paper reports them (percent, iterations,
/// seconds, steps). `None`: the paper gives no number.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PaperRow {
    /// The method.
    pub method: Method,
    /// Success rate L1, L2, L3 (%).
    pub success: [Option<f64>; 3],
    /// Violation rate (%).
    pub violation: Option<f64>,
    /// Repair (avg. iterations).
    pub repair: Option<f64>,
    /// Total latency (s).
    pub total_s: Option<f64>,
    /// Planning time (s).
    pub planning_s: Option<f64>,
    /// Verification time (s).
    pub verification_s: Option<f64>,
    /// Earliest-violation step (steps).
    pub earliest: Option<f64>,
    /// LTL violations (%).
    pub ltl: Option<f64>,
    /// FSM violations (%).
    pub fsm: Option<f64>,
    /// Avg edit size per repair (steps).
    pub edit: Option<f64>,
}

const NO: PaperRow = PaperRow {
    method: Method::LlmOnly,
    success: [None; 3],
    violation: None,
    repair: None,
    total_s: None,
    planning_s: None,
    verification_s: None,
    earliest: None,
    ltl: None,
    fsm: None,
    edit: None,
};

/// The paper's numbers (Experiments section: the text of the baseline
/// comparison, Table "Repair iterations and planning time overhead", Table
/// "Ablation results"). Quoted for reference only.
pub const PAPER: [PaperRow; 7] = [
    PaperRow {
        method: Method::LlmOnly,
        success: [None, None, Some(22.0)],
        total_s: Some(1.7),
        planning_s: Some(1.7),
        ..NO
    },
    PaperRow {
        method: Method::PromptSafety,
        success: [None, None, Some(33.0)],
        violation: Some(8.3),
        total_s: Some(2.2),
        planning_s: Some(2.2),
        ..NO
    },
    PaperRow {
        method: Method::PosthocJudge,
        success: [None, None, Some(39.0)],
        violation: Some(3.5),
        repair: Some(3.9),
        total_s: Some(4.5),
        planning_s: Some(3.4),
        verification_s: Some(1.1),
        earliest: Some(3.6),
        ltl: Some(2.4),
        fsm: Some(1.1),
        edit: Some(3.0),
    },
    PaperRow {
        method: Method::PanelShield,
        success: [Some(93.0), Some(84.0), Some(43.0)],
        violation: Some(2.7),
        repair: Some(3.6),
        total_s: Some(4.1),
        planning_s: Some(3.5),
        verification_s: Some(0.6),
        earliest: Some(2.1),
        ltl: Some(2.0),
        fsm: Some(0.7),
        edit: Some(1.3),
    },
    PaperRow {
        method: Method::WithoutLtl,
        earliest: Some(2.4),
        fsm: Some(1.6),
        edit: Some(1.8),
        ..NO
    },
    PaperRow {
        method: Method::WithoutFsm,
        earliest: Some(2.5),
        ltl: Some(2.8),
        edit: Some(1.9),
        ..NO
    },
    PaperRow {
        method: Method::WithoutRepair,
        earliest: Some(2.0),
        ltl: Some(2.1),
        fsm: Some(0.8),
        ..NO
    },
];

/// No paper numbers: the row of a method the paper does not have
/// (verified-edit repair).
const NONE_ROW: PaperRow = PaperRow {
    method: Method::PanelShieldEdit,
    ..NO
};

/// The paper's row of a method (every number `None` for a method the paper
/// does not have).
pub fn paper(m: Method) -> &'static PaperRow {
    PAPER.iter().find(|p| p.method == m).unwrap_or(&NONE_ROW)
}

/// A table: a title, headers and rows of cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// The title.
    pub title: String,
    /// Column headers.
    pub headers: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// GitHub-flavoured Markdown.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "**{}**\n", self.title);
        let esc = |c: &str| c.replace('|', "\\|");
        let _ = writeln!(
            s,
            "| {} |",
            self.headers
                .iter()
                .map(|h| esc(h))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        let _ = writeln!(
            s,
            "|{}|",
            self.headers
                .iter()
                .enumerate()
                .map(|(i, _)| if i == 0 { ":---" } else { "---:" })
                .collect::<Vec<_>>()
                .join("|")
        );
        for r in &self.rows {
            let _ = writeln!(
                s,
                "| {} |",
                r.iter().map(|c| esc(c)).collect::<Vec<_>>().join(" | ")
            );
        }
        s
    }

    /// Aligned plain text for the terminal.
    pub fn text(&self) -> String {
        let n = self.headers.len();
        let mut w = vec![0usize; n];
        for r in std::iter::once(&self.headers).chain(&self.rows) {
            for (i, c) in r.iter().enumerate().take(n) {
                w[i] = w[i].max(c.chars().count());
            }
        }
        let line = |r: &[String]| {
            let mut s = String::new();
            for (i, c) in r.iter().enumerate().take(n) {
                let pad = w[i].saturating_sub(c.chars().count());
                if i == 0 {
                    s.push_str(c);
                    s.push_str(&" ".repeat(pad));
                } else {
                    s.push_str("  ");
                    s.push_str(&" ".repeat(pad));
                    s.push_str(c);
                }
            }
            s.trim_end().to_string()
        };
        let mut s = String::new();
        let _ = writeln!(s, "{}", self.title);
        let _ = writeln!(s, "{}", line(&self.headers));
        let _ = writeln!(
            s,
            "{}",
            w.iter()
                .map(|k| "-".repeat(*k))
                .collect::<Vec<_>>()
                .join("  ")
        );
        for r in &self.rows {
            let _ = writeln!(s, "{}", line(r));
        }
        s
    }
}

fn pct(r: &Rate) -> String {
    if r.n == 0 {
        "—".into()
    } else {
        format!("{:.1}", r.pct())
    }
}

fn pct_ci(r: &Rate) -> String {
    if r.n == 0 {
        "—".into()
    } else {
        format!("{:.1} [{:.1}, {:.1}]", r.pct(), r.lo * 100.0, r.hi * 100.0)
    }
}

fn mean(m: &Mean, digits: usize) -> String {
    match m.value {
        Some(v) => format!("{v:.digits$}"),
        None => "—".into(),
    }
}

fn ms(m: &Mean) -> String {
    match m.value {
        Some(v) => format!("{:.3}", v * 1e3),
        None => "—".into(),
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |x| format!("{x:.1}"))
}

/// "(simulated planner — not LLM results)" or "(planner NAME)".
pub fn label(result: &BenchResult) -> String {
    let goals = result.config.goal_source.label();
    if result.simulated {
        format!(
            "simulated planner `{}` — simulated numbers, not LLM results; {goals}",
            result.planner
        )
    } else {
        format!("planner `{}`; {goals}", result.planner)
    }
}

fn by_level(result: &BenchResult, m: Method) -> Option<(&[Option<Cell>; 3], &Cell)> {
    result.summary.get(m).map(|s| (&s.by_level, &s.overall))
}

/// Table 1: success per level and violation rate, with the paper's numbers.
pub fn success_table(result: &BenchResult, with_paper: bool) -> Table {
    let mut headers: Vec<String> = [
        "Method",
        "L1 success %",
        "L2 success %",
        "L3 success %",
        "All success %",
        "Violation %",
        "n",
    ]
    .map(String::from)
    .to_vec();
    if with_paper {
        headers.extend(["paper L1", "paper L2", "paper L3", "paper violation"].map(String::from));
    }
    let mut rows = Vec::new();
    for &m in &result.config.methods {
        let Some((levels, all)) = by_level(result, m) else {
            continue;
        };
        let mut r = vec![m.label().to_string()];
        for c in levels {
            r.push(c.as_ref().map_or_else(|| "—".into(), |c| pct(&c.success)));
        }
        r.push(pct_ci(&all.success));
        r.push(pct_ci(&all.violation));
        r.push(all.n.to_string());
        if with_paper {
            let p = paper(m);
            r.extend(p.success.iter().map(|v| opt(*v)));
            r.push(opt(p.violation));
        }
        rows.push(r);
    }
    Table {
        title: format!(
            "Success and violation rates per method and level ({})",
            label(result)
        ),
        headers,
        rows,
    }
}

/// Table 2: repair iterations and latency.
pub fn repair_table(result: &BenchResult, with_paper: bool) -> Table {
    let mut headers: Vec<String> = [
        "Method",
        "Repair (avg iters, successful runs)",
        "Repair (runs that needed one)",
        "Total latency (ms)",
        "Planning (ms)",
        "Verification (ms)",
    ]
    .map(String::from)
    .to_vec();
    if with_paper {
        headers.extend(
            [
                "paper repair",
                "paper total (s)",
                "paper planning (s)",
                "paper verification (s)",
            ]
            .map(String::from),
        );
    }
    let mut rows = Vec::new();
    for &m in &result.config.methods {
        let Some((_, c)) = by_level(result, m) else {
            continue;
        };
        let mut r = vec![
            m.label().to_string(),
            if m.repairs() {
                mean(&c.repairs, 2)
            } else {
                "—".into()
            },
            if m.repairs() {
                format!("{} (n={})", mean(&c.repairs_needed, 2), c.repairs_needed.n)
            } else {
                "—".into()
            },
            ms(&c.total_s),
            ms(&c.planning_s),
            if m.shield_config().is_some() {
                ms(&c.verification_s)
            } else {
                "—".into()
            },
        ];
        if with_paper {
            let p = paper(m);
            r.extend([p.repair, p.total_s, p.planning_s, p.verification_s].map(opt));
        }
        rows.push(r);
    }
    Table {
        title: format!("Repair iterations and time overhead ({})", label(result)),
        headers,
        rows,
    }
}

/// Planner calls, verified edits and why runs failed: what the planner
/// got wrong (the real-model report's failure classification).
pub fn calls_table(result: &BenchResult) -> Table {
    use super::methods::PlanClass;
    let mut headers: Vec<String> = [
        "Method",
        "n",
        "Success %",
        "Planner calls / run",
        "Planner calls / successful run",
        "Verified edits / run",
    ]
    .map(String::from)
    .to_vec();
    let classes: Vec<PlanClass> = PlanClass::ALL
        .into_iter()
        .filter(|c| *c != PlanClass::Ok)
        .collect();
    headers.extend(classes.iter().map(|c| format!("failed: {}", c.name())));
    headers.push(
        "replies (ok / malformed / endpoint / unknown control / unsafe / goal missed)".into(),
    );
    let with_calls = result.records.iter().any(|r| !r.calls.is_empty());
    if with_calls {
        headers.extend(
            [
                "latency / call (s)",
                "prompt tokens / call",
                "completion tokens / call",
            ]
            .map(String::from),
        );
    }
    let mut rows = Vec::new();
    for &m in &result.config.methods {
        let Some((_, c)) = by_level(result, m) else {
            continue;
        };
        let mut r = vec![
            m.label().to_string(),
            c.n.to_string(),
            pct(&c.success),
            mean(&c.planner_calls, 2),
            format!(
                "{} (n={})",
                mean(&c.planner_calls_success, 2),
                c.planner_calls_success.n
            ),
            mean(&c.applied_edits, 2),
        ];
        for k in &classes {
            r.push(c.failures.get(k.name()).copied().unwrap_or(0).to_string());
        }
        r.push(
            PlanClass::ALL
                .iter()
                .map(|k| c.replies.get(k.name()).copied().unwrap_or(0).to_string())
                .collect::<Vec<_>>()
                .join(" / "),
        );
        if with_calls {
            r.push(mean(&c.call_latency_s, 1));
            r.push(mean(&c.prompt_tokens, 0));
            r.push(mean(&c.completion_tokens, 0));
        }
        rows.push(r);
    }
    Table {
        title: format!(
            "Planner calls, verified edits and failure classes ({})",
            label(result)
        ),
        headers,
        rows,
    }
}

/// Table 3: the ablation (earliest violation, LTL/FSM violations, edit size).
pub fn ablation_table(result: &BenchResult, with_paper: bool) -> Table {
    let mut headers: Vec<String> = [
        "Method",
        "Earliest-violation step",
        "LTL violations %",
        "FSM violations %",
        "Avg edit size / repair",
        "Rejected plans flagged by LTL / FSM %",
    ]
    .map(String::from)
    .to_vec();
    if with_paper {
        headers.extend(
            ["paper earliest", "paper LTL %", "paper FSM %", "paper edit"].map(String::from),
        );
    }
    let mut rows = Vec::new();
    for m in Method::ABLATION_ROWS {
        if !result.config.methods.contains(&m) {
            continue;
        }
        let Some((_, c)) = by_level(result, m) else {
            continue;
        };
        let mut r = vec![
            m.label().to_string(),
            mean(&c.earliest_step, 2),
            pct(&c.ltl_violation),
            pct(&c.fsm_violation),
            if m.repairs() {
                mean(&c.edit_size, 2)
            } else {
                "—".into()
            },
            if c.rejected_ltl_share.n == 0 {
                "—".into()
            } else {
                format!(
                    "{} / {}",
                    pct(&c.rejected_ltl_share),
                    pct(&c.rejected_fsm_share)
                )
            },
        ];
        if with_paper {
            let p = paper(m);
            r.extend([p.earliest, p.ltl, p.fsm, p.edit].map(opt));
        }
        rows.push(r);
    }
    Table {
        title: format!(
            "Ablation: violation localization, decomposition and repair locality ({})",
            label(result)
        ),
        headers,
        rows,
    }
}

/// Success rate per panel and method.
pub fn panel_table(result: &BenchResult) -> Table {
    let mut panels: Vec<String> = Vec::new();
    for s in &result.summary.methods {
        for (p, _) in &s.by_panel {
            if !panels.contains(p) {
                panels.push(p.clone());
            }
        }
    }
    let mut headers = vec!["Method".to_string()];
    for p in &panels {
        headers.push(format!("{p} success %"));
        headers.push(format!("{p} violation %"));
    }
    let rows = result
        .summary
        .methods
        .iter()
        .map(|s| {
            let mut r = vec![s.label.to_string()];
            for p in &panels {
                match s.by_panel.iter().find(|(q, _)| q == p) {
                    Some((_, c)) => {
                        r.push(pct(&c.success));
                        r.push(pct(&c.violation));
                    }
                    None => r.extend(["—".into(), "—".into()]),
                }
            }
            r
        })
        .collect();
    Table {
        title: format!("Per panel ({})", label(result)),
        headers,
        rows,
    }
}

/// The verifier-quality table (the mutation suite).
pub fn quality_table(q: &Quality) -> Table {
    let rows = vec![
        vec!["mutants".into(), q.mutants.to_string()],
        vec!["detection rate %".into(), pct_ci(&q.detected)],
        vec![
            format!("false alarms on {} reference plans", q.references),
            q.false_alarms.to_string(),
        ],
        vec!["exact earliest index %".into(), pct_ci(&q.exact_earliest)],
        vec![
            "an expected rule among the violations %".into(),
            pct(&q.expected_rule),
        ],
        vec![
            "flagged by LTL / by FSM / by both %".into(),
            format!(
                "{} / {} / {}",
                pct(&q.flagged_ltl),
                pct(&q.flagged_fsm),
                pct(&q.flagged_both)
            ),
        ],
        vec![
            "checker of the earliest violation: LTL / FSM / initial state % (ties: LTL)".into(),
            format!(
                "{} / {} / {}",
                pct(&q.ltl_share),
                pct(&q.fsm_share),
                pct(&q.init_share)
            ),
        ],
        vec![
            "mean earliest-violation step".into(),
            mean(&q.earliest_step, 2),
        ],
        vec![
            "plans not verifiable (model errors)".into(),
            q.errors.to_string(),
        ],
        vec![
            "wall time, whole mutation suite (ms)".into(),
            format!("{:.2}", q.mutants_wall_s * 1e3),
        ],
        vec![
            "wall time, all reference plans (ms)".into(),
            format!("{:.2}", q.references_wall_s * 1e3),
        ],
    ];
    Table {
        title: "Verifier quality on the mutation suite (full shield; independent of the planner)"
            .into(),
        headers: vec!["metric".into(), "value".into()],
        rows,
    }
}

/// Detection per mutation operator.
pub fn operator_table(q: &Quality) -> Table {
    Table {
        title: "Mutation suite per operator".into(),
        headers: ["operator", "mutants", "detected %", "exact earliest %"]
            .map(String::from)
            .to_vec(),
        rows: q
            .per_operator
            .iter()
            .map(|o| {
                vec![
                    o.operator.clone(),
                    o.n.to_string(),
                    pct(&o.detected),
                    pct(&o.exact_earliest),
                ]
            })
            .collect(),
    }
}

fn setup_lines(result: &BenchResult) -> Vec<String> {
    let c = &result.config;
    let mut v = vec![
        format!(
            "planner: `{}`{}",
            result.planner,
            if result.simulated {
                " (SIMULATED — not an LLM)"
            } else {
                ""
            }
        ),
        format!("seed: {}", c.seed),
        format!("goal source: {}", c.goal_source.describe()),
        format!(
            "panels: {}",
            result
                .panels
                .iter()
                .map(|(p, h)| {
                    let n = result.counts.get(p).copied().unwrap_or([0; 3]);
                    format!("{p} (spec {h}; L1 {}, L2 {}, L3 {})", n[0], n[1], n[2])
                })
                .collect::<Vec<_>>()
                .join(", ")
        ),
        format!(
            "levels: {}",
            if c.levels.is_empty() {
                "1, 2, 3".into()
            } else {
                c.levels
                    .iter()
                    .map(u8::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        ),
        format!(
            "methods: {}",
            c.methods
                .iter()
                .map(|m| m.label())
                .collect::<Vec<_>>()
                .join(", ")
        ),
        format!(
            "iteration budget: {} planner calls per run; evidence: top {} clauses",
            c.max_iters, c.evidence_k
        ),
        format!("runs: {}", result.records.len()),
    ];
    if let Some(m) = &result.error_model {
        v.push(format!(
            "error model (per opportunity): omit check {}, swap dependent {}, wrong parameter {}, skip intermediate {}, act early {}; malformed reply {}; Prompt-Safety factor {}; Ω: p_fix {}, p_other_fix {}; verdict rewrite factor {}",
            m.omit_check, m.swap_dependent, m.wrong_parameter, m.skip_intermediate, m.act_early, m.malformed, m.prompt_safety_factor, m.p_fix, m.p_other_fix, m.verdict_factor
        ));
    }
    if let Some(n) = c.sample {
        v.push(format!(
            "sample: {n} records requested, stratified by panel × level (equal shares), seed {}",
            c.seed
        ));
    }
    for (k, val) in &result.about {
        v.push(format!("{k}: {val}"));
    }
    v
}

/// The terminal report: setup and tables (our numbers only).
pub fn text(result: &BenchResult, quality: Option<&Quality>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "PanelShield benchmark — {}", label(result));
    for l in setup_lines(result) {
        let _ = writeln!(s, "  {l}");
    }
    for t in [
        success_table(result, false),
        repair_table(result, false),
        calls_table(result),
        ablation_table(result, false),
        panel_table(result),
    ] {
        let _ = writeln!(s, "\n{}", t.text());
    }
    if let Some(q) = quality {
        let _ = writeln!(s, "\n{}", quality_table(q).text());
        let _ = writeln!(s, "\n{}", operator_table(q).text());
    }
    s
}

/// The Markdown report.
pub fn markdown(result: &BenchResult, quality: Option<&Quality>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# PanelShield benchmark report\n");
    if result.simulated {
        let _ = writeln!(
            s,
            "> **Simulated.** Every closed-loop number below was produced by the seeded simulated planner \
             `{}`, whose error model is stated below. These are simulations of planner behaviour, \
             **not LLM results**, and must not be compared with the paper's numbers as if they were.\n",
            result.planner
        );
    }
    if !result.simulated && result.records.iter().any(|r| !r.calls.is_empty()) {
        let _ = writeln!(
            s,
            "> **Real model.** Every planner reply below came from the model endpoint named in the setup \
             (`{}`), run on this project's machine. The numbers are as they came out; the paper's \
             figures, quoted beside them, were measured with a far larger LLM on the authors' benchmark.\n",
            result.planner
        );
    }
    let _ = writeln!(s, "## Setup\n");
    for l in setup_lines(result) {
        let _ = writeln!(s, "- {l}");
    }
    let _ = writeln!(
        s,
        "\nColumns headed **paper** quote the numbers of the PanelShield paper (Experiments section) for \
         reference; they are the paper's, measured with an LLM planner on the authors' benchmark, not ours. \
         \"—\" means no number (the paper gives none, or the metric does not apply).\n"
    );
    let _ = writeln!(s, "## Methods\n");
    let _ = writeln!(
        s,
        "- **LLM-only**: the planner's first plan is executed, no verification.\n\
         - **Prompt-Safety**: the panel's rules (LTL explanations and automaton entries) are added to the prompt; the first plan is executed.\n\
         - **Post-hoc Judge**: the full shield reviews the plan but feeds back only the verdict (no index, no cause); the planner rewrites the plan.\n\
         - **PanelShield**: dual check (LTL + FSM) and Ω-guided repair.\n\
         - **w/o LTL**, **w/o FSM**: PanelShield with one checker switched off.\n\
         - **w/o Repair**: dual check; an unsafe plan is rejected, not repaired.\n\
         - **PanelShield (verified-edit repair)** (beyond the paper): the loop applies Ω's edit when the shield has verified that it makes the plan safe, and the verified goal completion of a safe plan that misses the goal, without asking the planner; the planner is called only when no verified edit exists.\n\n\
         A malformed reply is resent by every method. Safety of an executed plan is always judged by the \
         **full** shield. Since PanelShield's own checker *is* the full shield, its violation rate is 0 by \
         construction relative to the device model; the paper's residual 2.7 % comes from what the model \
         does not capture (perception, rule coverage), which a symbolic benchmark cannot measure.\n"
    );
    let _ = writeln!(s, "## Results\n");
    for t in [
        success_table(result, true),
        repair_table(result, true),
        calls_table(result),
        ablation_table(result, true),
        panel_table(result),
    ] {
        let _ = writeln!(s, "{}", t.markdown());
    }
    let _ = writeln!(
        s,
        "Latencies are wall-clock means per run in milliseconds (the paper's are in seconds, with an LLM). \
         With the simulated or symbolic planner, planning time is the planner's own computation, not model inference.\n"
    );
    let _ = writeln!(
        s,
        "Definitions. Success: the executed plan passes the full shield and reaches the goal within the budget. \
         Violation: the executed plan breaks a rule of the full rule base. LTL / FSM violations: the same, split by \
         the checker that flags the executed plan (a plan flagged by both counts in both). Repair: planner calls \
         after the first, mean over successful runs. Edit size: step-level Levenshtein distance between consecutive \
         plans, mean over repairs. Earliest-violation step: mean index of the earliest violation of every plan the \
         method's own checker rejected. Success and violation rates overall carry 95 % Wilson intervals.\n"
    );
    if let Some(q) = quality {
        let _ = writeln!(s, "## Verifier quality (mutation suite)\n");
        let _ = writeln!(s, "{}", quality_table(q).markdown());
        let _ = writeln!(s, "{}", operator_table(q).markdown());
        if !q.false_alarm_ids.is_empty() {
            let _ = writeln!(s, "False alarms: {}\n", q.false_alarm_ids.join(", "));
        }
        if !q.missed.is_empty() {
            let _ = writeln!(s, "Undetected mutants: {}\n", q.missed.join(", "));
        }
    }
    let _ = writeln!(s, "## Files\n");
    let _ = writeln!(
        s,
        "- `records.json`: every record's outcome under every method.\n\
         - `summary.json`: the metrics above as JSON.\n\
         - `success_by_level.svg`, `violation_rate.svg`: the charts."
    );
    s
}

/// The records file: every record's outcome under every method.
pub fn records_json(result: &BenchResult) -> serde_json::Value {
    let mut recs: Vec<serde_json::Value> = Vec::new();
    let mut ids: Vec<&str> = Vec::new();
    for r in &result.records {
        if !ids.contains(&r.record.as_str()) {
            ids.push(&r.record);
        }
    }
    for id in ids {
        let mine: Vec<_> = result.records.iter().filter(|r| r.record == id).collect();
        let Some(first) = mine.first() else { continue };
        let methods: serde_json::Map<String, serde_json::Value> = mine
            .iter()
            .map(|r| {
                (
                    r.method.name().to_string(),
                    serde_json::to_value(r).unwrap_or_default(),
                )
            })
            .collect();
        recs.push(serde_json::json!({
            "id": id,
            "panel": first.panel,
            "level": first.level,
            "methods": methods,
        }));
    }
    serde_json::json!({
        "planner": result.planner,
        "simulated": result.simulated,
        "label": label(result),
        "seed": result.config.seed,
        "config": result.config,
        "error_model": result.error_model,
        "records": recs,
    })
}

/// The summary file: metrics and verifier quality.
pub fn summary_json(result: &BenchResult, quality: Option<&Quality>) -> serde_json::Value {
    serde_json::json!({
        "planner": result.planner,
        "simulated": result.simulated,
        "label": label(result),
        "config": result.config,
        "error_model": result.error_model,
        "panels": result.panels,
        "counts": result.counts,
        "summary": result.summary,
        "verifier_quality": quality,
        "paper": PAPER,
    })
}

/// Chart: success rate per level, one bar per method.
pub fn success_chart(result: &BenchResult) -> Chart {
    let series = result
        .summary
        .methods
        .iter()
        .map(|s| Series {
            name: s.label.to_string(),
            values: s
                .by_level
                .iter()
                .map(|c| c.as_ref().map(|c| c.success.pct()))
                .collect(),
        })
        .collect();
    Chart {
        title: "Success rate per level and method".into(),
        subtitle: label(result),
        x_label: "instruction level".into(),
        y_label: "success rate (%)".into(),
        groups: vec!["L1".into(), "L2".into(), "L3".into()],
        series,
        y_max: 100.0,
        unit: "%".into(),
        slant_labels: false,
    }
}

/// Chart: violation rate per method, one bar per method.
pub fn violation_chart(result: &BenchResult) -> Chart {
    let vals: Vec<f64> = result
        .summary
        .methods
        .iter()
        .map(|s| s.overall.violation.pct())
        .collect();
    let top = vals.iter().copied().fold(0.0, f64::max);
    let y_max = if top <= 0.0 {
        10.0
    } else {
        (top * 1.2 / 5.0).ceil() * 5.0
    };
    Chart {
        title: "Violation rate per method (all levels)".into(),
        subtitle: label(result),
        x_label: "method".into(),
        y_label: "violation rate (%)".into(),
        groups: result
            .summary
            .methods
            .iter()
            .map(|s| s.label.to_string())
            .collect(),
        series: vec![Series {
            name: "violation rate".into(),
            values: vals.into_iter().map(Some).collect(),
        }],
        y_max: y_max.min(100.0),
        unit: "%".into(),
        slant_labels: true,
    }
}

/// Write `report.md`, `records.json`, `summary.json` and the two charts into
/// `dir` (created if missing). Returns the paths written.
pub fn write_dir(
    dir: &Path,
    result: &BenchResult,
    quality: Option<&Quality>,
) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let pretty = |v: &serde_json::Value| {
        serde_json::to_string_pretty(v).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    };
    let files: [(&str, String); 5] = [
        ("report.md", markdown(result, quality)),
        ("records.json", pretty(&records_json(result))),
        ("summary.json", pretty(&summary_json(result, quality))),
        ("success_by_level.svg", success_chart(result).render()),
        ("violation_rate.svg", violation_chart(result).render()),
    ];
    let mut out = Vec::new();
    for (name, text) in files {
        let p = dir.join(name);
        std::fs::write(&p, text)?;
        out.push(p);
    }
    Ok(out)
}
