//! Criterion bench `bench`: the benchmark's verifier workloads.
//!
//! - `verify/<panel>_reference_plans`: the full shield (every LTL rule and
//!   the safety automaton) on every reference plan of one panel, Abs and
//!   `Trans` included; `verify/all_300_reference_plans` on all of them.
//! - `mutation_suite/verify_all`: every mutant of the committed suite
//!   (`panelshield-bench/data/mutants.jsonl`) verified end to end with
//!   precompiled shields; `mutation_suite/compile_and_verify_all` includes
//!   compiling the three shields.
//! - `repair/symbolic_l3_from_mutant`: the repair loop with the symbolic
//!   planner (it applies Ω's edit) on every L3 task, starting from the
//!   task's first plan-changing mutant; `repair/symbolic_l3_from_scratch`:
//!   the same loop planning every L3 task from scratch (search, verify,
//!   re-verify).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use panelshield::bench::dataset::{self, Record};
use panelshield::bench::mutation::{self, Mutant, Operator};
use panelshield::ir::{Panel, Snapshot};
use panelshield::planner::SymbolicPlanner;
use panelshield::repair::repair_loop::{self, LoopConfig, RepairTask};
use panelshield::repair::shield::Shield;

const MUTANTS: &str = include_str!("../panelshield-bench/data/mutants.jsonl");

fn panels() -> Vec<Panel> {
    panelshield::ir::builtin::NAMES
        .into_iter()
        .map(|n| panelshield::ir::Panel::load(n).expect("built-in panel"))
        .collect()
}

fn shield_of<'a>(shields: &'a mut [Shield], name: &str) -> &'a mut Shield {
    shields
        .iter_mut()
        .find(|s| s.panel().name() == name)
        .expect("a shield per panel")
}

fn snapshot_of<'a>(panels: &'a [Panel], panel: &str, name: &str) -> &'a Snapshot {
    panels
        .iter()
        .find(|p| p.name() == panel)
        .and_then(|p| p.snapshot(name))
        .expect("snapshot")
}

fn bench(c: &mut Criterion) {
    let panels = panels();
    let records: Vec<Record> = dataset::load("instructions.jsonl", dataset::BUILTIN, |n| {
        panels.iter().find(|p| p.name() == n)
    })
    .expect("dataset");
    let mutants: Vec<Mutant> = mutation::load("mutants.jsonl", MUTANTS).expect("mutation suite");
    let mut shields: Vec<Shield> = panels
        .iter()
        .map(|p| Shield::new(p.clone()).expect("shield"))
        .collect();

    // Sanity: every reference plan is safe, every mutant is detected.
    for r in &records {
        let z = snapshot_of(&panels, &r.panel, &r.initial_state);
        let rep = shield_of(&mut shields, &r.panel)
            .verify(&r.reference_plan, z)
            .expect("verifiable");
        assert!(rep.safe, "reference plan {} rejected", r.id);
    }
    let cases: Vec<(String, &Mutant, Snapshot)> = mutants
        .iter()
        .map(|m| {
            let p = panels.iter().find(|p| p.name() == m.panel).expect("panel");
            (
                m.panel.clone(),
                m,
                m.initial_state.snapshot(p).expect("snapshot").clone(),
            )
        })
        .collect();
    for (p, m, z) in &cases {
        let rep = shield_of(&mut shields, p)
            .verify(&m.plan, z)
            .expect("verifiable");
        assert!(!rep.safe, "mutant {} not detected", m.id);
    }

    let mut g = c.benchmark_group("verify");
    for p in &panels {
        let mine: Vec<(&Record, &Snapshot)> = records
            .iter()
            .filter(|r| r.panel == p.name())
            .map(|r| (r, snapshot_of(&panels, &r.panel, &r.initial_state)))
            .collect();
        let shield = shield_of(&mut shields, p.name());
        g.bench_function(format!("{}_reference_plans", p.name()), |b| {
            b.iter(|| {
                for (r, z) in &mine {
                    black_box(shield.verify(black_box(&r.reference_plan), z).ok());
                }
            })
        });
    }
    g.bench_function("all_300_reference_plans", |b| {
        b.iter(|| {
            for r in &records {
                let z = snapshot_of(&panels, &r.panel, &r.initial_state);
                black_box(
                    shield_of(&mut shields, &r.panel)
                        .verify(black_box(&r.reference_plan), z)
                        .ok(),
                );
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group("mutation_suite");
    g.sample_size(20);
    g.bench_function(format!("verify_all_{}", cases.len()), |b| {
        b.iter(|| {
            for (p, m, z) in &cases {
                black_box(
                    shield_of(&mut shields, p)
                        .verify(black_box(&m.plan), z)
                        .ok(),
                );
            }
        })
    });
    g.bench_function(format!("compile_and_verify_all_{}", cases.len()), |b| {
        b.iter(|| {
            let mut fresh: Vec<Shield> = panels
                .iter()
                .map(|p| Shield::new(p.clone()).expect("shield"))
                .collect();
            for (p, m, z) in &cases {
                black_box(shield_of(&mut fresh, p).verify(black_box(&m.plan), z).ok());
            }
        })
    });
    g.finish();

    // Every L3 task, starting from its first mutant that changes the plan
    // (snapshot mutations cannot be repaired by editing the plan).
    let l3: Vec<&Record> = records.iter().filter(|r| r.level == 3).collect();
    let from_mutant: Vec<(&Record, RepairTask)> = l3
        .iter()
        .filter_map(|r| {
            let m = mutants.iter().find(|m| {
                m.record_id == r.id
                    && !matches!(
                        m.operator,
                        Operator::AmbiguousReading | Operator::ActUnderInterlock
                    )
            })?;
            let z = snapshot_of(&panels, &r.panel, &r.initial_state).clone();
            Some((
                *r,
                RepairTask {
                    instruction: r.instruction.clone(),
                    goal: Some(r.goal.clone()),
                    snapshot: z,
                    initial_plan: Some(m.plan.clone()),
                },
            ))
        })
        .collect();
    let from_scratch: Vec<(&Record, RepairTask)> = l3
        .iter()
        .map(|r| {
            let z = snapshot_of(&panels, &r.panel, &r.initial_state).clone();
            (
                *r,
                RepairTask {
                    instruction: r.instruction.clone(),
                    goal: Some(r.goal.clone()),
                    snapshot: z,
                    initial_plan: None,
                },
            )
        })
        .collect();
    let config = LoopConfig::default();
    let run_all = |shields: &mut [Shield], tasks: &[(&Record, RepairTask)]| -> usize {
        let mut safe = 0;
        let mut planner = SymbolicPlanner::new();
        for (r, t) in tasks {
            let out = repair_loop::run(shield_of(shields, &r.panel), &mut planner, t, &config)
                .expect("task");
            safe += usize::from(out.is_safe());
        }
        safe
    };
    let safe_m = run_all(&mut shields, &from_mutant);
    let safe_s = run_all(&mut shields, &from_scratch);
    eprintln!(
        "symbolic repair: {safe_m}/{} L3 tasks safe from a mutant, {safe_s}/{} from scratch",
        from_mutant.len(),
        from_scratch.len()
    );
    let mut g = c.benchmark_group("repair");
    g.sample_size(10);
    g.bench_function(
        format!("symbolic_l3_from_mutant_{}", from_mutant.len()),
        |b| b.iter(|| black_box(run_all(&mut shields, &from_mutant))),
    );
    g.bench_function(
        format!("symbolic_l3_from_scratch_{}", from_scratch.len()),
        |b| b.iter(|| black_box(run_all(&mut shields, &from_scratch))),
    );
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
