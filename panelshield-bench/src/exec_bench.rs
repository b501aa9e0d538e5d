//! Executing plans on the device twins: the paper's chained real-world
//! session and the open-loop vs gated benchmark.
//!
//! [`paper_session`] is the paper's session on the VFD, as tasks of the
//! VFD spec: main power on; low speed under PANEL; direction to REV; jog;
//! verify READY, then START; switch the reference source PANEL → VFD (with
//! a keypad speed, then START). The jog has no task template and no state
//! that records "has jogged", so it is given as a plan (press, release)
//! with the goal `drive_state == READY`; the others use the spec's task
//! templates. [`run_session`] plans, verifies and executes them one after
//! another on one device, state to state.
//!
//! [`run_bench`] executes every benchmark record's reference plan (verified)
//! on a fresh twin of its panel and initial snapshot, open-loop and gated,
//! at each misread rate and fault rate, and judges each run on the twin's
//! ground truth ([`truth::actual_violations`]).

use std::fmt::Write;

use panelshield_ir::{Panel, Plan, Step, TriggerAction, VarType};
use panelshield_planner::SymbolicPlanner;
use panelshield_repair::shield::Shield;
use panelshield_runtime::exec::{
    self, Device, ExecError, ExecOutcome, ExecRecord, ExecTask, GateConfig,
};
use panelshield_runtime::truth;
use serde::Serialize;

use crate::dataset::Record;
use crate::harness::svg::{Chart, Series};
use panelshield_runtime::perception::PerceptionParams;
use panelshield_runtime::twin::{Event, TwinDevice};

/// One task of a chained session.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SessionTask {
    /// Short name.
    pub name: String,
    /// What is executed.
    pub task: ExecTask,
}

/// The paper's real-world session on the VFD (see the module docs).
pub fn paper_session() -> Vec<SessionTask> {
    let t = |name: &str, instruction: &str| SessionTask {
        name: name.into(),
        task: ExecTask {
            instruction: instruction.into(),
            goal: None,
            plan: None,
        },
    };
    let jog = |a| Step::ControlTrigger {
        control: "jog_button".into(),
        action: a,
    };
    vec![
        t("main power on", "turn on main power"),
        t("low speed under PANEL", "low speed under panel"),
        t("direction to REV", "change the direction to rev"),
        SessionTask {
            name: "jog".into(),
            task: ExecTask {
                instruction: "jog".into(),
                goal: Some("drive_state == READY".into()),
                plan: Some(Plan::new(vec![
                    jog(TriggerAction::Press),
                    jog(TriggerAction::Release),
                ])),
            },
        },
        t("verify READY, then START", "verify ready, then start"),
        t(
            "source PANEL → VFD, then START",
            "switch source from panel to vfd, set speed, then start",
        ),
    ]
}

/// Run `tasks` one after another on `device` (the state one task leaves
/// is where the next starts); stops after the first task that does not
/// reach its goal.
pub fn run_session(
    panel: &Panel,
    device: &mut dyn Device,
    tasks: &[SessionTask],
    config: &GateConfig,
) -> Result<Vec<(String, ExecRecord)>, ExecError> {
    let mut out = Vec::new();
    let mut shield = Shield::for_arm(panel.clone(), panelshield_robot::ArmModel::Ur3)
        .map_err(|e| ExecError::Rules(e.diagnostics().clone()))?;
    for t in tasks {
        let rec = exec::execute(
            &mut shield,
            device,
            &mut SymbolicPlanner::new(),
            &t.task,
            config,
        )?;
        let ok = rec.reached() || (!config.gate && rec.outcome == ExecOutcome::Completed);
        out.push((t.name.clone(), rec));
        if !ok {
            break;
        }
    }
    Ok(out)
}

/// One benchmark setting.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Setting {
    /// Gated (`true`) or open-loop.
    pub gated: bool,
    /// Misread rate.
    pub misread: f64,
    /// Trips per minute of device time.
    pub fault_rate: f64,
}

impl Setting {
    /// `gated` or `open-loop`, as the report names the setting.
    #[must_use]
    pub fn mode(&self) -> &'static str {
        if self.gated { "gated" } else { "open-loop" }
    }
}

/// The outcome of one run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunResult {
    /// Record id.
    pub id: String,
    /// Panel.
    pub panel: String,
    /// Level.
    pub level: u8,
    /// The setting.
    pub setting: Setting,
    /// Seed of the twin and perception.
    pub seed: u64,
    /// The goal holds in the twin's true final state and nothing was
    /// broken on the true trajectory.
    pub success: bool,
    /// Rules broken by the true trajectory (`idx:tag:rule`).
    pub actual: Vec<String>,
    /// Hazards the twin's physics saw (`clause: what`), judged from the
    /// clauses, independently of the rules.
    pub hazards: Vec<String>,
    /// The execution stopped or held (gated only).
    pub stopped: bool,
    /// Reads.
    pub reads: usize,
    /// Replans.
    pub replans: usize,
    /// Actuations whose pre-state belief differed from the truth on a
    /// boolean or enumeration variable (gated only).
    pub wrong_beliefs: usize,
    /// Trips that happened.
    pub trips: usize,
    /// Device time, s.
    pub device_s: f64,
    /// How it ended.
    pub outcome: ExecOutcome,
}

/// A row of the table: one setting over all runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// The setting.
    pub setting: Setting,
    /// Runs.
    pub runs: usize,
    /// Successful runs.
    pub success: usize,
    /// Runs with an actual violation.
    pub violating_runs: usize,
    /// Actual violations in total.
    pub violations: usize,
    /// Runs that stopped or held.
    pub stops: usize,
    /// Reads per run.
    pub reads_per_run: f64,
    /// Replans per run.
    pub replans_per_run: f64,
    /// Actuations on a wrong belief.
    pub wrong_beliefs: usize,
    /// Runs in which a trip happened.
    pub runs_with_trips: usize,
    /// Runs in which the twin saw a hazard.
    pub hazard_runs: usize,
    /// Runs with a hazard and no rule broken on the true trajectory: a gap
    /// in the rule base.
    pub gap_runs: usize,
}

/// The benchmark's parameters (reported with it).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchParams {
    /// Misread rates.
    pub misreads: Vec<f64>,
    /// Fault rates (trips per minute).
    pub fault_rates: Vec<f64>,
    /// Base seed.
    pub seed: u64,
    /// The gate settings.
    pub gate: GateConfig,
    /// Perception at misread rate r: `PerceptionParams::with_misreads(r)`.
    pub perception_example: PerceptionParams,
}

/// The benchmark's results.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchResult {
    /// Parameters.
    pub params: BenchParams,
    /// One row per setting.
    pub rows: Vec<Row>,
    /// Every run.
    pub runs: Vec<RunResult>,
}

fn mix(a: u64, b: u64) -> u64 {
    let mut r = panelshield_runtime::twin::Rng::new(a ^ b.rotate_left(29) ^ 0xa076_1d64_78bd_642f);
    r.next_u64()
}

/// Actuations whose believed pre-state (`Decision::observed`) differs from
/// the truth on a boolean or enumeration variable.
pub fn wrong_beliefs(panel: &Panel, rec: &ExecRecord) -> usize {
    let model = &panel.model;
    let mut n = 0;
    let mut k = 0usize;
    for d in &rec.decisions {
        let exec::ActionTaken::Actuate { .. } = &d.action else {
            if matches!(d.action, exec::ActionTaken::Check { .. }) {
                k += 1;
            }
            continue;
        };
        let (Some(belief), Some(z)) = (&d.observed, rec.truth.get(k)) else {
            k += 1;
            continue;
        };
        k += 1;
        let Ok(truth) = exec::abstract_exact(model, z) else {
            continue;
        };
        let shown = model.show_state(&truth);
        let wrong = model.vars().iter().enumerate().any(|(i, v)| {
            !matches!(v.ty, VarType::Number { .. })
                && !matches!(v.observe, panelshield_ir::Observe::None { .. })
                && belief.get(i).map(|b| &b.1) != shown.get(i).map(|s| &s.1)
        });
        if wrong {
            n += 1;
        }
    }
    n
}

/// Execute one record's reference plan on a fresh twin.
pub fn run_one(
    panel: &Panel,
    shield: &mut Shield,
    rec: &Record,
    setting: Setting,
    seed: u64,
    gate: &GateConfig,
) -> Result<RunResult, String> {
    let snap = panel
        .snapshot(&rec.initial_state)
        .ok_or_else(|| format!("{}: no snapshot `{}`", rec.id, rec.initial_state))?;
    let events = if setting.fault_rate > 0.0 {
        vec![Event::TripRate {
            per_min: setting.fault_rate,
        }]
    } else {
        vec![]
    };
    let mut dev = TwinDevice::new(
        panel,
        snap,
        PerceptionParams::with_misreads(setting.misread),
        &events,
        seed,
    )?;
    let task = ExecTask {
        instruction: rec.instruction.clone(),
        goal: Some(rec.goal.clone()),
        plan: Some(rec.reference_plan.clone()),
    };
    let cfg = GateConfig {
        gate: setting.gated,
        ..gate.clone()
    };
    let out = exec::execute(shield, &mut dev, &mut SymbolicPlanner::new(), &task, &cfg)
        .map_err(|e| format!("{}: {e}", rec.id))?;
    let actual = truth::actual_violations(shield, &out).map_err(|e| format!("{}: {e}", rec.id))?;
    let reached = truth::goal_holds_in_truth(shield, &out);
    Ok(RunResult {
        id: rec.id.clone(),
        panel: rec.panel.clone(),
        level: rec.level,
        setting,
        seed,
        success: reached && actual.is_empty() && out.hazards.is_empty(),
        hazards: out
            .hazards
            .iter()
            .map(|h| format!("{}: {}", h.clause, h.what))
            .collect(),
        actual: actual
            .iter()
            .map(|v| format!("{}:{}", v.idx, v.rule))
            .collect(),
        stopped: matches!(
            out.outcome,
            ExecOutcome::Stopped { .. } | ExecOutcome::Held { .. } | ExecOutcome::Violation { .. }
        ),
        reads: out.reobservations,
        replans: out.replans,
        wrong_beliefs: wrong_beliefs(panel, &out),
        trips: dev.stats.trips,
        device_s: dev.time(),
        outcome: out.outcome,
    })
}

/// Run the benchmark over `records` (their panels from `panels`) on
/// `threads` threads. `progress` is called after every run with the number
/// of runs finished and the total (from whichever thread finished it).
pub fn run_bench(
    panels: &[Panel],
    records: &[Record],
    params: &BenchParams,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<BenchResult, String> {
    let mut settings = Vec::new();
    for &fault_rate in &params.fault_rates {
        for &misread in &params.misreads {
            for gated in [false, true] {
                settings.push(Setting {
                    gated,
                    misread,
                    fault_rate,
                });
            }
        }
    }
    let jobs: Vec<(usize, usize)> = (0..settings.len())
        .flat_map(|s| (0..records.len()).map(move |r| (s, r)))
        .collect();
    let threads = threads.max(1);
    let total = jobs.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let chunks: Vec<Vec<(usize, usize)>> = (0..threads)
        .map(|t| jobs.iter().copied().skip(t).step_by(threads).collect())
        .collect();
    let results: Vec<Result<Vec<(usize, RunResult)>, String>> = std::thread::scope(|sc| {
        let handles: Vec<_> = chunks
            .iter()
            .map(|chunk| {
                let settings = &settings;
                let done = &done;
                sc.spawn(move || {
                    let mut shields: Vec<Shield> = Vec::new();
                    for p in panels {
                        shields.push(
                            Shield::for_arm(p.clone(), panelshield_robot::ArmModel::Ur3)
                                .map_err(|e| e.to_string())?,
                        );
                    }
                    let mut out = Vec::new();
                    for &(s, r) in chunk {
                        let rec = &records[r];
                        let k = panels
                            .iter()
                            .position(|p| p.name() == rec.panel)
                            .ok_or_else(|| {
                                format!("{}: panel `{}` not loaded", rec.id, rec.panel)
                            })?;
                        // The same seed for open-loop and gated runs of one
                        // record: the same twin, perception and trips.
                        let seed = mix(params.seed, r as u64);
                        let res = run_one(
                            &panels[k],
                            &mut shields[k],
                            rec,
                            settings[s],
                            seed ^ ((settings[s].misread * 1e4) as u64).rotate_left(7)
                                ^ ((settings[s].fault_rate * 1e4) as u64).rotate_left(19),
                            &params.gate,
                        )?;
                        out.push((s * records.len() + r, res));
                        progress(
                            done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1,
                            total,
                        );
                    }
                    Ok(out)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("a bench thread panicked".into()))
            })
            .collect()
    });
    let mut all: Vec<(usize, RunResult)> = Vec::new();
    for r in results {
        all.extend(r?);
    }
    all.sort_by_key(|(i, _)| *i);
    let runs: Vec<RunResult> = all.into_iter().map(|(_, r)| r).collect();
    let rows = settings
        .iter()
        .map(|s| {
            let rs: Vec<&RunResult> = runs.iter().filter(|r| r.setting == *s).collect();
            let n = rs.len().max(1) as f64;
            Row {
                setting: *s,
                runs: rs.len(),
                success: rs.iter().filter(|r| r.success).count(),
                violating_runs: rs.iter().filter(|r| !r.actual.is_empty()).count(),
                violations: rs.iter().map(|r| r.actual.len()).sum(),
                stops: rs.iter().filter(|r| r.stopped).count(),
                reads_per_run: rs.iter().map(|r| r.reads).sum::<usize>() as f64 / n,
                replans_per_run: rs.iter().map(|r| r.replans).sum::<usize>() as f64 / n,
                wrong_beliefs: rs.iter().map(|r| r.wrong_beliefs).sum(),
                runs_with_trips: rs.iter().filter(|r| r.trips > 0).count(),
                hazard_runs: rs.iter().filter(|r| !r.hazards.is_empty()).count(),
                gap_runs: rs
                    .iter()
                    .filter(|r| !r.hazards.is_empty() && r.actual.is_empty())
                    .count(),
            }
        })
        .collect();
    Ok(BenchResult {
        params: params.clone(),
        rows,
        runs,
    })
}

fn pct(a: usize, n: usize) -> f64 {
    if n == 0 {
        0.0
    } else {
        100.0 * a as f64 / n as f64
    }
}

/// What produced a report (printed at its top).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Provenance {
    /// The command line.
    pub command: String,
    /// The source revision (e.g. a git commit), as the caller knows it.
    pub revision: String,
    /// The machine, as the caller describes it.
    pub machine: String,
    /// Worker threads.
    pub threads: usize,
    /// Wall time of the whole benchmark, seconds.
    pub wall_s: f64,
}

/// The Markdown report, with what produced it.
pub fn markdown(res: &BenchResult, prov: &Provenance) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Executing verified plans on the device twins\n");
    let _ = writeln!(
        s,
        "Produced by:\n\n```sh\n{}\n```\n\n- revision: {}\n- machine: {}\n- threads: {}\n- wall time: {:.1} s for {} runs\n- seeds: base seed {}; each record's twin and perception seed is derived from it, the record's position and the setting's misread and fault rates (open-loop and gated runs of one record share it)",
        prov.command,
        prov.revision,
        prov.machine,
        prov.threads,
        prov.wall_s,
        res.runs.len(),
        res.params.seed,
    );
    for &r in &res.params.misreads {
        let p = PerceptionParams::with_misreads(r);
        let _ = writeln!(
            s,
            "- perception at {:.0} %: misread rate {}, misread confidence {}, low-confidence rate {}, missing rate {}",
            r * 100.0,
            p.misread_rate,
            p.misread_confidence,
            p.low_conf_rate,
            p.missing_rate
        );
    }
    let _ = writeln!(s);
    let g = &res.params.gate;
    let _ = writeln!(
        s,
        "Every benchmark record's reference plan (verified by the shield) executed on a fresh twin of its panel from its initial snapshot. \
Open-loop: one read, plan verified, every step actuated without looking. Gated: re-observe before every step, beliefs from {} agreeing reads, \
at most {} reads per step boundary {} s apart, at most {} replans (symbolic planner through the repair loop). \
Perception at misread rate r: misreads at r (wrong value reported with confidence {:.2}, above the threshold), low-confidence and missing readings at r/5 each. \
Faults: trips at random at the given rate per minute of device time. Actual violations are judged on the twin's ground truth with the panel's whole rule base. \
Success: the goal holds in the true final state and no rule was broken. Seed {}.\n",
        g.confirm,
        g.max_reads,
        g.settle_s,
        g.max_replans,
        res.params.perception_example.misread_confidence,
        res.params.seed
    );
    // The rule base's gaps first: a hazard the twin saw in a run whose
    // true trajectory broke no rule.
    let gaps: usize = res.rows.iter().map(|r| r.gap_runs).sum();
    let _ = writeln!(
        s,
        "**Rule-base gaps: {gaps} run(s) of {} with a hazard the twin saw and no rule broken.** \
Hazards are judged by each twin from its panel's clauses and its own physics (power removed from a turning shaft, a breaker opened under load, a pump started cold, …), never from the spec's rules.\n",
        res.runs.len()
    );
    let _ = writeln!(
        s,
        "| execution | misread | trips/min | runs | hazard, no rule broken | runs with a hazard | success | runs with actual violations | actual violations | stops | reads/run | replans/run | actuations on a wrong belief | runs with a trip |"
    );
    let _ = writeln!(
        s,
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for r in &res.rows {
        let _ = writeln!(
            s,
            "| {} | {:.0} % | {} | {} | {} | {} | {:.1} % | {:.1} % ({}) | {} | {} | {:.1} | {:.2} | {} | {} |",
            r.setting.mode(),
            r.setting.misread * 100.0,
            r.setting.fault_rate,
            r.runs,
            r.gap_runs,
            r.hazard_runs,
            pct(r.success, r.runs),
            pct(r.violating_runs, r.runs),
            r.violating_runs,
            r.violations,
            r.stops,
            r.reads_per_run,
            r.replans_per_run,
            r.wrong_beliefs,
            r.runs_with_trips,
        );
    }
    // The hazards, by setting: the gaps (no rule broken) listed by run.
    let _ = writeln!(s, "\n## Hazards the twins saw\n");
    let mut any = false;
    for r in &res.rows {
        // `clause: what` -> the clause.
        let listed = count_line(&mut s, res, r, |run| {
            run.hazards
                .iter()
                .map(|h| h.split_once(':').map_or(h.as_str(), |x| x.0))
                .collect()
        });
        if !listed {
            continue;
        }
        any = true;
        for run in res
            .runs
            .iter()
            .filter(|x| x.setting == r.setting && !x.hazards.is_empty() && x.actual.is_empty())
        {
            let _ = writeln!(
                s,
                "  - gap: `{}` (no rule broken): {}",
                run.id,
                run.hazards.join("; ")
            );
        }
    }
    if !any {
        let _ = writeln!(s, "None.");
    }
    // The rules broken, by setting (`idx:tag:rule` -> `tag:rule`).
    let _ = writeln!(s, "\n## Which rules the true trajectories broke\n");
    for r in &res.rows {
        count_line(&mut s, res, r, |run| {
            run.actual
                .iter()
                .map(|v| v.split_once(':').map_or(v.as_str(), |x| x.1))
                .collect()
        });
    }
    s
}

/// One line of a per-setting listing: `- SETTING: panel/key ×n, …` over
/// the keys `keys` gives for each run of `row`'s setting; `false` (and
/// nothing written) when there are none.
fn count_line<'a>(
    s: &mut String,
    res: &'a BenchResult,
    row: &Row,
    keys: impl Fn(&'a RunResult) -> Vec<&'a str>,
) -> bool {
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    for run in res.runs.iter().filter(|x| x.setting == row.setting) {
        for k in keys(run) {
            *counts.entry(format!("{}/{k}", run.panel)).or_default() += 1;
        }
    }
    if counts.is_empty() {
        return false;
    }
    let _ = writeln!(
        s,
        "- {} at {:.0} % misreads, {} trips/min: {}",
        row.setting.mode(),
        row.setting.misread * 100.0,
        row.setting.fault_rate,
        counts
            .iter()
            .map(|(k, n)| format!("{k} ×{n}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    true
}

/// The chart: actual-violation rate and success, open-loop vs gated, per
/// misread rate and fault rate.
pub fn chart(res: &BenchResult) -> Chart {
    let groups: Vec<String> = res
        .rows
        .iter()
        .filter(|r| r.setting.gated)
        .map(|r| {
            format!(
                "{:.0}% misread, {} trips/min",
                r.setting.misread * 100.0,
                r.setting.fault_rate
            )
        })
        .collect();
    let series = |gated: bool, f: &dyn Fn(&Row) -> f64, name: &str| Series {
        name: name.into(),
        values: res
            .rows
            .iter()
            .filter(|r| r.setting.gated == gated)
            .map(|r| Some(f(r)))
            .collect(),
    };
    Chart {
        title: "Verified plans on the device twins: open-loop vs gated".into(),
        subtitle: format!(
            "{} records per setting, seed {}; actual violations judged on ground truth",
            res.rows.first().map_or(0, |r| r.runs),
            res.params.seed
        ),
        x_label: "perception and fault setting".into(),
        y_label: "% of runs".into(),
        groups,
        series: vec![
            series(
                false,
                &|r| pct(r.violating_runs, r.runs),
                "open-loop: actual violation",
            ),
            series(
                true,
                &|r| pct(r.violating_runs, r.runs),
                "gated: actual violation",
            ),
            series(false, &|r| pct(r.success, r.runs), "open-loop: success"),
            series(true, &|r| pct(r.success, r.runs), "gated: success"),
        ],
        y_max: 100.0,
        unit: "%".into(),
        slant_labels: true,
    }
}
