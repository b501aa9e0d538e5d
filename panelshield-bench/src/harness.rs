//! The evaluation harness of issue 7: the paper's methods and ablations run
//! over the benchmark records, the metrics of its tables, the verifier's
//! quality on the mutation suite, and reports (terminal, Markdown, JSON,
//! SVG).
//!
//! # Using it
//!
//! ```
//! use panelshield_bench::harness::{self, BenchConfig, PlannerChoice};
//! use panelshield_bench::harness::methods::Method;
//! use panelshield_bench::harness::simulated::ErrorModel;
//! use panelshield_bench::{dataset, panels};
//!
//! let vfd = panels::load("vfd").unwrap();
//! let first: String = dataset::BUILTIN.lines().take(2).collect::<Vec<_>>().join("\n");
//! let records = dataset::load("instructions.jsonl", &first, |_| Some(&vfd)).unwrap();
//! let config = BenchConfig { methods: vec![Method::LlmOnly, Method::PanelShield], ..BenchConfig::default() };
//! let mut planner = PlannerChoice::Simulated(ErrorModel::default());
//! let result = harness::run(&config, &records, &[vfd], &mut planner, &mut |_| {}).unwrap();
//! assert!(result.simulated && result.planner.starts_with("simulated"));
//! assert_eq!(result.records.len(), 2 * 2);
//! // PanelShield never executes a plan the full shield rejects.
//! assert!(result.records.iter().all(|r| r.method != Method::PanelShield || !r.violation));
//! let md = harness::report::markdown(&result, None);
//! assert!(md.contains("not LLM results"));
//! ```
//!
//! # Guarantees
//!
//! - Every metric is computed from the runs, nothing is looked up: the
//!   paper's numbers appear only in the report, each quoted next to ours and
//!   marked as the paper's ([`report::PAPER`]).
//! - Safety is always judged by the full shield (every rule, both
//!   checkers), whatever the method's own checker.
//! - A run with the simulated planner is labelled `simulated` in the
//!   planner name, every table heading and every file.
//! - With the simulated or symbolic planner, a run is deterministic except
//!   for the latencies.

pub mod methods;
pub mod metrics;
pub mod quality;
pub mod report;
pub mod simulated;
pub mod svg;

use std::collections::BTreeMap;

use panelshield_ir::Panel;
use panelshield_repair::planner::Planner;
use panelshield_repair::symbolic::SymbolicPlanner;
use serde::Serialize;

use crate::dataset::Record;
use methods::{Job, Method, PanelContext, RunRecord, RunSettings};
use simulated::{ErrorModel, SimulatedPlanner};

/// What to run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchConfig {
    /// Panels to include (names); empty means every panel of the records.
    pub panels: Vec<String>,
    /// Levels to include; empty means all.
    pub levels: Vec<u8>,
    /// Methods to run, in table order.
    pub methods: Vec<Method>,
    /// Most planner calls per run (the paper's "maximum reasoning budget").
    pub max_iters: usize,
    /// The seed of the simulated planner.
    pub seed: u64,
    /// Clauses of retrieved evidence per request.
    pub evidence_k: usize,
}

impl Default for BenchConfig {
    fn default() -> BenchConfig {
        BenchConfig {
            panels: vec![],
            levels: vec![],
            methods: Method::ALL.to_vec(),
            max_iters: 8,
            seed: 1,
            evidence_k: 6,
        }
    }
}

/// The planner the runs use.
pub enum PlannerChoice {
    /// The symbolic planner (shortest safe plan by search; safe by
    /// construction, so it checks the harness rather than the methods).
    Symbolic(Box<SymbolicPlanner>),
    /// The seeded simulated planner with its error model (one instance per
    /// record and method, seeded by [`BenchConfig::seed`]).
    Simulated(ErrorModel),
    /// Any other planner, e.g. the OpenAI-compatible one; shared by every
    /// run.
    Custom(Box<dyn Planner>),
}

impl std::fmt::Debug for PlannerChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlannerChoice::Symbolic(_) => f.write_str("Symbolic"),
            PlannerChoice::Simulated(m) => f.debug_tuple("Simulated").field(m).finish(),
            PlannerChoice::Custom(p) => write!(f, "Custom({})", p.name()),
        }
    }
}

impl PlannerChoice {
    /// The name reports print (`simulated(seed=1)`, `symbolic`, …).
    pub fn name(&self, seed: u64) -> String {
        match self {
            PlannerChoice::Symbolic(p) => p.name(),
            PlannerChoice::Simulated(_) => format!("simulated(seed={seed})"),
            PlannerChoice::Custom(p) => p.name(),
        }
    }
}

/// Progress of a run, reported after every record × method.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Progress<'a> {
    /// Runs done.
    pub done: usize,
    /// Runs in total.
    pub total: usize,
    /// The record just run.
    pub record: &'a str,
    /// The method just run.
    pub method: Method,
}

/// Why the harness could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HarnessError {
    /// Bad configuration (message says what).
    #[error("{0}")]
    Config(String),
    /// A panel's rule base does not compile.
    #[error("panel `{panel}`: {message}")]
    Panel {
        /// The panel.
        panel: String,
        /// The diagnostics.
        message: String,
    },
}

/// Everything one benchmark run produced.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// The planner's name.
    pub planner: String,
    /// `true` when the planner is the simulated one: every number is then
    /// a simulation, not an LLM result.
    pub simulated: bool,
    /// The configuration.
    pub config: BenchConfig,
    /// The simulated planner's error model, when it was used.
    pub error_model: Option<ErrorModel>,
    /// The panels run, with their spec hashes.
    pub panels: Vec<(String, String)>,
    /// Records per panel and level.
    pub counts: BTreeMap<String, [usize; 3]>,
    /// Every record's outcome under every method.
    pub records: Vec<RunRecord>,
    /// The metrics.
    pub summary: metrics::Summary,
}

/// Filter `records` by the config's panels and levels, in file order.
pub fn select<'r>(config: &BenchConfig, records: &'r [Record]) -> Vec<&'r Record> {
    records
        .iter()
        .filter(|r| config.panels.is_empty() || config.panels.contains(&r.panel))
        .filter(|r| config.levels.is_empty() || config.levels.contains(&r.level))
        .collect()
}

/// Run every selected record under every configured method.
///
/// `panels` must hold every panel the selected records name. `progress` is
/// called after each run.
pub fn run(
    config: &BenchConfig,
    records: &[Record],
    panels: &[Panel],
    planner: &mut PlannerChoice,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<BenchResult, HarnessError> {
    if config.max_iters == 0 {
        return Err(HarnessError::Config(
            "the iteration budget must be at least 1".into(),
        ));
    }
    if config.methods.is_empty() {
        return Err(HarnessError::Config("no method to run".into()));
    }
    if let Some(l) = config.levels.iter().find(|l| !(1..=3).contains(*l)) {
        return Err(HarnessError::Config(format!("level {l} is not 1, 2 or 3")));
    }
    if let PlannerChoice::Simulated(m) = planner {
        m.validate().map_err(HarnessError::Config)?;
    }
    for p in &config.panels {
        if !panels.iter().any(|q| q.name() == p) {
            return Err(HarnessError::Config(format!(
                "panel `{p}` is not loaded (loaded: {})",
                panels
                    .iter()
                    .map(|q| q.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    }
    let chosen = select(config, records);
    if chosen.is_empty() {
        return Err(HarnessError::Config(
            "no record matches the chosen panels and levels".into(),
        ));
    }
    // Compile each panel once.
    let mut contexts: Vec<PanelContext> = Vec::new();
    let mut counts: BTreeMap<String, [usize; 3]> = BTreeMap::new();
    for r in &chosen {
        if !contexts.iter().any(|c| c.panel.name() == r.panel) {
            let p = panels.iter().find(|p| p.name() == r.panel).ok_or_else(|| {
                HarnessError::Config(format!(
                    "record `{}` names panel `{}`, which is not loaded",
                    r.id, r.panel
                ))
            })?;
            contexts.push(
                PanelContext::new(p.clone()).map_err(|message| HarnessError::Panel {
                    panel: r.panel.clone(),
                    message,
                })?,
            );
        }
        let c = counts.entry(r.panel.clone()).or_insert([0; 3]);
        c[usize::from(r.level.clamp(1, 3) - 1)] += 1;
    }
    let settings = RunSettings {
        max_iters: config.max_iters,
        evidence_k: config.evidence_k,
    };
    let total = chosen.len() * config.methods.len();
    let mut out = Vec::with_capacity(total);
    let mut done = 0;
    for r in &chosen {
        let Some(ctx) = contexts.iter_mut().find(|c| c.panel.name() == r.panel) else {
            continue;
        };
        let snapshot = match ctx.panel.snapshot(&r.initial_state) {
            Some(s) => s.clone(),
            None => {
                return Err(HarnessError::Config(format!(
                    "record `{}`: panel `{}` has no snapshot `{}`",
                    r.id, r.panel, r.initial_state
                )));
            }
        };
        let job = Job {
            id: &r.id,
            level: r.level,
            instruction: &r.instruction,
            goal: &r.goal,
            snapshot: &snapshot,
        };
        for &m in &config.methods {
            let rec = match planner {
                PlannerChoice::Simulated(model) => {
                    let mut sim = SimulatedPlanner::new(
                        r.reference_plan.clone(),
                        model.clone(),
                        config.seed,
                        &r.id,
                    );
                    let mut rec = methods::run_one(m, &job, ctx, &mut sim, settings);
                    rec.injected = sim.first_errors().to_vec();
                    rec.responses = sim.log().iter().map(|e| e.response).collect();
                    rec
                }
                PlannerChoice::Symbolic(p) => methods::run_one(m, &job, ctx, p.as_mut(), settings),
                PlannerChoice::Custom(p) => methods::run_one(m, &job, ctx, p.as_mut(), settings),
            };
            out.push(rec);
            done += 1;
            progress(Progress {
                done,
                total,
                record: &r.id,
                method: m,
            });
        }
    }
    let summary = metrics::summarize(&out, &config.methods);
    Ok(BenchResult {
        planner: planner.name(config.seed),
        simulated: matches!(planner, PlannerChoice::Simulated(_)),
        config: config.clone(),
        error_model: match planner {
            PlannerChoice::Simulated(m) => Some(m.clone()),
            _ => None,
        },
        panels: contexts
            .iter()
            .map(|c| (c.panel.name().to_string(), c.panel.source_hash()))
            .collect(),
        counts,
        records: out,
        summary,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset;
    use methods::Method;
    use panelshield_repair::planner::{Feedback, FeedbackKind, PlanRequest, Planner};
    use simulated::{ErrorKind, Response, SimulatedPlanner};

    fn panels() -> Vec<Panel> {
        crate::panels::names()
            .map(|n| crate::panels::load(n).unwrap())
            .collect()
    }

    fn records(panels: &[Panel]) -> Vec<Record> {
        dataset::load("builtin", dataset::BUILTIN, |n| {
            panels.iter().find(|p| p.name() == n)
        })
        .unwrap()
    }

    /// A few records of every panel and level (debug builds are slow).
    fn sample(all: &[Record], per: usize) -> Vec<Record> {
        let mut out: Vec<Record> = Vec::new();
        for r in all {
            if out
                .iter()
                .filter(|q| q.panel == r.panel && q.level == r.level)
                .count()
                < per
            {
                out.push(r.clone());
            }
        }
        out
    }

    fn strip_times(mut rs: Vec<RunRecord>) -> Vec<RunRecord> {
        for r in &mut rs {
            r.planning_s = 0.0;
            r.verification_s = 0.0;
        }
        rs
    }

    #[test]
    fn simulated_runs_are_deterministic_and_coupled() {
        let ps = panels();
        let recs = sample(&records(&ps), 2);
        let config = BenchConfig {
            seed: 11,
            ..BenchConfig::default()
        };
        let mut calls = 0;
        let a = run(
            &config,
            &recs,
            &ps,
            &mut PlannerChoice::Simulated(ErrorModel::default()),
            &mut |_| calls += 1,
        )
        .unwrap();
        assert_eq!(calls, recs.len() * Method::ALL.len());
        let b = run(
            &config,
            &recs,
            &ps,
            &mut PlannerChoice::Simulated(ErrorModel::default()),
            &mut |_| {},
        )
        .unwrap();
        assert_eq!(strip_times(a.records.clone()), strip_times(b.records));
        assert!(a.simulated && a.planner == "simulated(seed=11)");
        for r in &a.records {
            assert!(r.planner.starts_with("simulated"), "{}", r.planner);
            // Methods whose checker is the full shield never execute a
            // plan the full shield rejects.
            if matches!(
                r.method,
                Method::PanelShield | Method::PosthocJudge | Method::WithoutRepair
            ) {
                assert!(!r.violation, "{r:?}");
            }
            assert!(
                !r.success || (r.executed && r.goal_reached && !r.violation),
                "{r:?}"
            );
        }
        // Common random numbers: the same first plan for LLM-only and w/o
        // Repair, so w/o Repair succeeds exactly where LLM-only does (when
        // no reply was malformed).
        for id in recs.iter().map(|r| &r.id) {
            let get = |m: Method| {
                a.records
                    .iter()
                    .find(|r| &r.record == id && r.method == m)
                    .unwrap()
            };
            let (llm, wr) = (get(Method::LlmOnly), get(Method::WithoutRepair));
            assert_eq!(llm.injected, wr.injected, "{id}");
            if llm.responses.len() == 1 && wr.responses.len() == 1 {
                assert_eq!(llm.success, wr.success, "{id}");
                assert_eq!(
                    llm.violation,
                    !wr.success && wr.rejected_earliest.len() == 1,
                    "{id}: {wr:?}"
                );
            }
        }
        // A different seed gives different errors somewhere.
        let c = run(
            &BenchConfig { seed: 12, ..config },
            &recs,
            &ps,
            &mut PlannerChoice::Simulated(ErrorModel::default()),
            &mut |_| {},
        )
        .unwrap();
        assert_ne!(strip_times(a.records), strip_times(c.records));
    }

    #[test]
    fn the_error_model_makes_the_errors_it_states() {
        let ps = panels();
        let all = records(&ps);
        let zero = ErrorModel {
            omit_check: 0.0,
            swap_dependent: 0.0,
            wrong_parameter: 0.0,
            skip_intermediate: 0.0,
            act_early: 0.0,
            malformed: 0.0,
            ..ErrorModel::default()
        };
        let mut seen: Vec<ErrorKind> = Vec::new();
        for kind in ErrorKind::ALL {
            let mut m = zero.clone();
            match kind {
                ErrorKind::OmitCheck => m.omit_check = 1.0,
                ErrorKind::SwapDependent => m.swap_dependent = 1.0,
                ErrorKind::WrongParameter => m.wrong_parameter = 1.0,
                ErrorKind::SkipIntermediate => m.skip_intermediate = 1.0,
                ErrorKind::ActEarly => m.act_early = 1.0,
            }
            for r in all.iter().filter(|r| r.level == 3) {
                let p = ps.iter().find(|p| p.name() == r.panel).unwrap();
                let z = p.snapshot(&r.initial_state).unwrap();
                let mut sim = SimulatedPlanner::new(r.reference_plan.clone(), m.clone(), 1, &r.id);
                let req = PlanRequest {
                    panel: p,
                    instruction: &r.instruction,
                    goal: Some(&r.goal),
                    snapshot: z,
                    evidence: &[],
                    previous: None,
                    feedback: None,
                    iteration: 0,
                    verified: true,
                };
                let plan = sim.propose(&req).unwrap();
                let inj = sim.first_errors();
                assert!(inj.iter().all(|e| e.kind == kind), "{kind:?}: {inj:?}");
                if inj.is_empty() {
                    assert_eq!(plan.steps, r.reference_plan.steps);
                } else {
                    assert_ne!(plan.steps, r.reference_plan.steps, "{kind:?} {inj:?}");
                    seen.push(kind);
                }
            }
        }
        for k in ErrorKind::ALL {
            assert!(
                seen.contains(&k),
                "no L3 reference plan gives {k:?} an opportunity"
            );
        }
        // Without errors the simulated planner reproduces the reference.
        let r = &all[0];
        let p = ps.iter().find(|p| p.name() == r.panel).unwrap();
        let mut sim = SimulatedPlanner::new(r.reference_plan.clone(), zero, 5, &r.id);
        let z = p.snapshot(&r.initial_state).unwrap();
        let req = PlanRequest {
            panel: p,
            instruction: "",
            goal: None,
            snapshot: z,
            evidence: &[],
            previous: None,
            feedback: None,
            iteration: 0,
            verified: true,
        };
        assert_eq!(sim.propose(&req).unwrap().steps, r.reference_plan.steps);
    }

    #[test]
    fn omega_feedback_is_applied_and_verdicts_rewrite() {
        let ps = panels();
        let vfd = ps.iter().find(|p| p.name() == "vfd").unwrap();
        let z = vfd.snapshot(crate::case_study::SNAPSHOT).unwrap();
        let bad = crate::case_study::initial_plan();
        let mut shield = panelshield_repair::shield::Shield::new(vfd.clone()).unwrap();
        let (s0, amb) = vfd.model.abstract_snapshot(z).unwrap();
        let rep = shield.verify_from(&s0, &amb, &bad).unwrap();
        let omega = panelshield_repair::omega::Counterexample::from_report(
            &mut shield,
            &s0,
            &amb,
            &bad,
            &rep,
        )
        .unwrap();
        let fb = Feedback {
            kind: FeedbackKind::Counterexample,
            text: omega.to_prompt(),
            detail: omega.to_json(),
        };
        let always = ErrorModel {
            p_fix: 1.0,
            p_other_fix: 0.0,
            malformed: 0.0,
            ..ErrorModel::default()
        };
        let mut sim = SimulatedPlanner::new(bad.clone(), always, 1, "case");
        let req = PlanRequest {
            panel: vfd,
            instruction: crate::case_study::INSTRUCTION,
            goal: Some(crate::case_study::GOAL),
            snapshot: z,
            evidence: &[],
            previous: Some(&bad),
            feedback: Some(&fb),
            iteration: 1,
            verified: true,
        };
        let fixed = sim.propose(&req).unwrap();
        let expected = omega.edit.edit.as_ref().unwrap().apply(&bad).unwrap();
        assert_eq!(fixed.steps, expected.steps);
        assert_eq!(sim.log()[0].response, Response::AppliedEdit);
        // A verdict makes it rewrite from its reference (here: the bad plan
        // itself, with every error rate reduced).
        let verdict = Feedback {
            kind: FeedbackKind::Verdict,
            text: "unsafe".into(),
            detail: serde_json::json!({"safe": false}),
        };
        let req = PlanRequest {
            feedback: Some(&verdict),
            ..req
        };
        let _ = sim.propose(&req).unwrap();
        assert_eq!(sim.log()[1].response, Response::Rewrite);
    }

    #[test]
    fn reports_are_labelled_and_complete() {
        let ps = panels();
        let recs = sample(&records(&ps), 1);
        let config = BenchConfig {
            methods: vec![Method::LlmOnly, Method::PanelShield, Method::WithoutLtl],
            ..BenchConfig::default()
        };
        let res = run(
            &config,
            &recs,
            &ps,
            &mut PlannerChoice::Simulated(ErrorModel::default()),
            &mut |_| {},
        )
        .unwrap();
        let md = report::markdown(&res, None);
        assert!(md.contains("**Simulated.**") && md.contains("not LLM results"));
        assert!(md.contains("| PanelShield |") && md.contains("paper L3"));
        // The paper's numbers are quoted, not computed: PanelShield's L3 43.0.
        assert!(md.contains("43.0"));
        let txt = report::text(&res, None);
        assert!(txt.contains("simulated numbers, not LLM results"));
        for chart in [report::success_chart(&res), report::violation_chart(&res)] {
            let svg = chart.render();
            svg::tests::well_formed(&svg).unwrap();
            assert!(svg.contains("simulated"));
        }
        let j = report::records_json(&res);
        assert_eq!(j["records"].as_array().unwrap().len(), recs.len());
        assert!(j["records"][0]["methods"]["wo-ltl"].is_object());
        // Bad configurations are errors, not panics.
        let bad = BenchConfig {
            levels: vec![4],
            ..config.clone()
        };
        assert!(
            run(
                &bad,
                &recs,
                &ps,
                &mut PlannerChoice::Simulated(ErrorModel::default()),
                &mut |_| {}
            )
            .is_err()
        );
        let none = BenchConfig {
            panels: vec!["vfd".into()],
            levels: vec![1],
            ..config
        };
        assert!(
            run(
                &none,
                &[],
                &ps,
                &mut PlannerChoice::Simulated(ErrorModel::default()),
                &mut |_| {}
            )
            .is_err()
        );
    }

    #[test]
    fn the_mutation_suite_is_detected_without_false_alarms() {
        let ps = panels();
        let all = records(&ps);
        let recs = sample(&all, 3);
        let ms: Vec<crate::mutation::Mutant> = crate::mutation::mutants(&recs, &ps);
        assert!(!ms.is_empty());
        let q = quality::evaluate_suite(&ms, &recs, &ps).unwrap();
        assert_eq!(q.false_alarms, 0, "{:?}", q.false_alarm_ids);
        assert_eq!(q.mutants, ms.len());
        assert_eq!(q.errors, 0);
        assert!(q.detected.value > 0.9, "{q:?}");
        assert!(q.flagged_ltl.k + q.flagged_fsm.k >= q.detected.k - q.init_share.k);
        let rows: usize = q.per_operator.iter().map(|o| o.n).sum();
        assert_eq!(rows, ms.len());
    }
}
