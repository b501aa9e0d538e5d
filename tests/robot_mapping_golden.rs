//! The robot stage's results, recorded: digests of everything the mapping
//! and the shield's robot-stage paths return on the criterion bench's plans
//! (`shield/verify_with_omega_violating_at_1`), every reference plan of the
//! benchmark from two snapshots of its panel, and seeded random plans.
//!
//! The digests were recorded from the mapping as it was before the memo of
//! solved steps and the early stop of the first-violation paths (commit
//! 3ccf5b2), so these tests say the results are still bit for bit those.
//! A digest is FNV-1a over the `Debug` text of the results (`Debug` prints
//! every `f64` in its shortest round-trip form, so equal text is equal bits
//! but for NaN payloads). The values are of this machine's kind (x86-64,
//! its libm): a platform whose `sin`/`cos` round differently would need them
//! recorded anew with `PANELSHIELD_PRINT_DIGESTS=1`.

use std::fmt::{self, Write};
use std::hash::Hasher;

use panelshield::bench::dataset;
use panelshield::ir::Step;
use panelshield::ir::{Panel, Plan};
use panelshield::repair::VerifiedPlan;
use panelshield::repair::omega::EditProposal;
use panelshield::repair::shield::{Cause, Report, Shield, Support, Tag};
use panelshield::robot::{Arm, ArmModel, Layout, ReachLimits, check_plan, map_run};

const DATA: &str = include_str!("../panelshield-bench/data/instructions.jsonl");

/// The IR's FNV-1a, fed by `write!`, one 0xff byte after each value.
struct Fnv(panelshield::ir::Fnv);

impl Fnv {
    fn new() -> Fnv {
        Fnv(panelshield::ir::Fnv::default())
    }
    fn add(&mut self, x: &impl fmt::Debug) {
        write!(self, "{x:?}").expect("writes to a hash cannot fail");
        self.0.write(&[0xff]);
    }
    fn digest(&self) -> u64 {
        self.0.finish()
    }
}

impl Write for Fnv {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        self.0.write(s.as_bytes());
        Ok(())
    }
}

/// What the digests of the shield's results were recorded over: the
/// `Debug` text of `Shield::check`'s result when it was a struct of three
/// fields and Ω's `also` held `"tag:rule"` strings. The typed forms
/// (`Checked` an enum, `RuleRef`) print differently but carry the same
/// values, so this shim prints them as then and the recorded digests stay
/// a bit-for-bit check of the results.
#[derive(Debug)]
#[allow(dead_code)] // read through Debug
struct Checked {
    report: Report,
    counterexample: Option<Counterexample>,
    verified: Option<VerifiedPlan>,
}

#[derive(Debug)]
#[allow(dead_code)] // read through Debug
struct Counterexample {
    tag: Tag,
    idx: usize,
    rule: String,
    cause: Cause,
    support: Vec<Support>,
    edit: EditProposal,
    step: Option<Step>,
    also: Vec<String>,
}

fn as_recorded(c: panelshield::repair::Checked) -> Checked {
    let report = c.report().clone();
    let verified = c.verified().cloned();
    let (_, omega) = c.into_parts();
    Checked {
        report,
        counterexample: omega.map(|o| Counterexample {
            tag: o.tag,
            idx: o.idx,
            rule: o.rule,
            cause: o.cause,
            support: o.support,
            edit: o.edit,
            step: o.step,
            also: o
                .also
                .iter()
                .map(|r| format!("{}:{}", r.checker, r.id))
                .collect(),
        }),
        verified,
    }
}

fn check_digest(what: &str, got: u64, want: u64) {
    if std::env::var_os("PANELSHIELD_PRINT_DIGESTS").is_some() {
        println!("{what}: {got:#018x}");
        return;
    }
    assert_eq!(
        got, want,
        "{what}: digest {got:#018x}, recorded {want:#018x}: the robot stage's results changed"
    );
}

/// The bench's plan: START pressed at step 1 (a violation), then the
/// 50-step cycle.
fn long_plan(len: usize) -> Plan {
    use panelshield::bench::steps::press;
    let cycle = panelshield::bench::case_study::fifty_step_plan().steps;
    let mut v = vec![press("start_button")];
    v.extend(cycle.iter().cycle().take(len - 1).cloned());
    Plan::new(v)
}

/// The mapping, check_plan and the shield's check (report, Ω with its edit
/// search, whose whole-plan checks run `earliest_index`) on the bench's
/// plans.
#[test]
fn bench_plans_map_as_recorded() {
    let panel = panelshield::ir::Panel::load("vfd").expect("vfd");
    let layout = Layout::from_panel(&panel).expect("layout");
    let arm = Arm::new(ArmModel::Ur3);
    let ready = panel.snapshot("ready_local").expect("snapshot").clone();
    let (s0, _) = panel.model.abstract_snapshot(&ready).expect("abstract");
    let mut shield = Shield::new(panel.clone())
        .expect("shield")
        .with_reach()
        .expect("reach");
    let want: [(usize, u64, u64); 3] = [
        (101, 0x797b_ee3d_1748_cbb4, 0x3718_33d2_986d_c572),
        (1001, 0xeb7e_721b_a9d4_0ee8, 0x8b79_ee34_ac6f_5af8),
        (10_000, 0x6998_217a_1a07_a8e4, 0x8f6b_6266_203e_3fe7),
    ];
    for (len, want_map, want_check) in want {
        let plan = long_plan(len);
        let run = panel.model.simulate(&s0, &plan).expect("run");
        let mut h = Fnv::new();
        let m = map_run(&arm, &layout, &run, &ReachLimits::default());
        h.add(&m);
        h.add(&check_plan(&arm, &layout, &run));
        // The same plan without its violating first step (safe: every
        // step maps).
        let tail = Plan::new(plan.steps[1..].to_vec());
        let run = panel.model.simulate(&s0, &tail).expect("run");
        h.add(&check_plan(&arm, &layout, &run));
        check_digest(&format!("map {len}"), h.digest(), want_map);
        let mut h = Fnv::new();
        h.add(&as_recorded(shield.check(&plan, &ready).expect("checks")));
        check_digest(&format!("check {len}"), h.digest(), want_check);
    }
}

/// Every reference plan of the benchmark, from its own snapshot and one
/// other of its panel (from another, a few plans violate: ambiguous
/// positions, holds), on a UR3 (`panelshield-robot/tests/memo.rs` compares the UR3e with the
/// reference path).
#[test]
fn reference_plans_map_as_recorded() {
    let all: Vec<(String, Panel, Layout)> = panelshield::ir::builtin::NAMES
        .into_iter()
        .map(|n| {
            let p = panelshield::ir::Panel::load(n).unwrap_or_else(|e| panic!("{n}: {e}"));
            let l = Layout::from_panel(&p).unwrap_or_else(|e| panic!("{n}: {e}"));
            (n.to_string(), p, l)
        })
        .collect();
    let records = dataset::load("instructions.jsonl", DATA, |n| {
        all.iter().find(|(m, _, _)| m == n).map(|(_, p, _)| p)
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let mut h = Fnv::new();
    let (mut runs, mut violating) = (0usize, 0usize);
    for model in [ArmModel::Ur3] {
        let arm = Arm::new(model);
        for (name, panel, layout) in &all {
            for (k, r) in records.iter().filter(|r| &r.panel == name).enumerate() {
                // Its own snapshot and one other, in turn.
                let (other, _) = &panel.snapshots[k % panel.snapshots.len()];
                let mut names = vec![&r.initial_state, other];
                names.dedup();
                for snap in names.into_iter().filter_map(|n| panel.snapshot(n)) {
                    let Ok((s0, _)) = panel.model.abstract_snapshot(snap) else {
                        continue;
                    };
                    let Ok(run) = panel.model.simulate(&s0, &r.reference_plan) else {
                        continue;
                    };
                    runs += 1;
                    let m = map_run(&arm, layout, &run, &ReachLimits::default());
                    violating += usize::from(!m.violations.is_empty());
                    h.add(&m);
                    h.add(&check_plan(&arm, layout, &run));
                }
            }
        }
    }
    assert!(
        runs > 500 && violating > 0,
        "{runs} runs, {violating} violating"
    );
    // Recorded anew when the benchmark's reference plan for `pms-L2-017`
    // gained its de-loading steps (R-AUT-DELOADED): the set of plans
    // changed; the bench-plan and random-plan mapping digests did not.
    check_digest("reference plans", h.digest(), 0xeb7f_ad3d_f4b6_b00d);
}

/// Seeded random plans over each panel's step catalog (repeated steps,
/// ambiguous positions, held buttons never released), through the
/// mapping and the shield's check with the robot stage.
#[test]
fn random_plans_map_as_recorded() {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let mut h = Fnv::new();
    let mut checks = Fnv::new();
    let (mut mapped, mut violating) = (0usize, 0usize);
    for name in panelshield::ir::builtin::NAMES.into_iter() {
        let panel = panelshield::ir::Panel::load(name).expect("panel");
        let layout = Layout::from_panel(&panel).expect("layout");
        let arm = Arm::new(ArmModel::Ur3);
        let mut shield = Shield::new(panel.clone())
            .expect("shield")
            .with_reach()
            .expect("reach");
        let catalog = panel
            .model
            .step_catalog(&[0.0, 5.0, 10.0, 15.0, 20.0, 50.0, 70.0]);
        for k in 0..80 {
            let len = (next() % 40) as usize;
            let plan = Plan::new(
                (0..len)
                    .map(|_| catalog[(next() % catalog.len() as u64) as usize].clone())
                    .collect(),
            );
            let (sname, snap) = &panel.snapshots[(next() % panel.snapshots.len() as u64) as usize];
            let Ok((s0, _)) = panel.model.abstract_snapshot(snap) else {
                continue;
            };
            let Ok(run) = panel.model.simulate(&s0, &plan) else {
                continue;
            };
            h.add(&(name, k, sname));
            let m = map_run(&arm, &layout, &run, &ReachLimits::default());
            mapped += 1;
            violating += usize::from(!m.violations.is_empty());
            h.add(&m);
            h.add(&check_plan(&arm, &layout, &run));
            if k % 4 == 0 {
                checks.add(&as_recorded(shield.check(&plan, snap).expect("checks")));
            }
        }
    }
    assert!(
        mapped >= 200 && violating >= 25,
        "{mapped} runs, {violating} violating"
    );
    check_digest("random plans", h.digest(), 0x67f0_76ef_d211_8607);
    // The shield's checks depend on the rule base as well as the robot
    // stage, and on the spec's text through the verified plan's spec hash:
    // recorded anew when the VFD's power-off rule was strengthened to need
    // standstill and the PMS gained R-AUT-DELOADED, and when the specs
    // gained their `[[phrase]]` words and `[grounding]` (no rule, action or
    // layout changed; the mapping digests above did not change).
    check_digest(
        "random plans, shield checks",
        checks.digest(),
        0x1dd6_109f_e3cd_4cc3,
    );
}
