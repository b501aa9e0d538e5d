//! Properties of the shield, Ω and the loop on random VFD plans.

use panelshield_ir::{Panel, Plan};
use panelshield_planner::scripted::ScriptedPlanner;
use panelshield_repair::omega::{Counterexample, EditEffect};
use panelshield_repair::repair_loop::{self, FeedbackMode, LoopConfig, RepairTask};
use panelshield_repair::shield::{Shield, ShieldConfig};
use proptest::prelude::*;

const VFD: &str = include_str!("../../panelshield-ir/panels/vfd.toml");

fn panel() -> Panel {
    Panel::from_toml("vfd.toml", VFD).expect("vfd loads")
}

use panelshield_test_support::scaled;

const REGRESSIONS: &str = "proptest-regressions/props.txt";

fn config() -> ProptestConfig {
    ProptestConfig {
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct(REGRESSIONS),
        )),
        ..ProptestConfig::default()
    }
}

fn random_plan(p: &Panel, picks: &[u16]) -> Plan {
    let steps = p.model.step_catalog(&[0.0, 5.0, 10.0, 15.0, 50.0, 70.0]);
    Plan::new(
        picks
            .iter()
            .map(|&i| steps[i as usize % steps.len()].clone())
            .collect(),
    )
}

fn snapshot_name(p: &Panel, k: u8) -> String {
    p.snapshots[k as usize % p.snapshots.len()].0.clone()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn applying_the_edit_never_makes_the_earliest_violation_earlier(picks in proptest::collection::vec(any::<u16>(), 1..8), k in any::<u8>()) {
        let p = panel();
        let plan = random_plan(&p, &picks);
        let snap = p.snapshot(&snapshot_name(&p, k)).unwrap().clone();
        let (s0, amb) = p.model.abstract_snapshot(&snap).unwrap();
        let mut sh = Shield::new(p.clone()).unwrap();
        let r = sh.verify_from(&s0, &amb, &plan).unwrap();
        if let Some(o) = Counterexample::from_report(&mut sh, &s0, &amb, &plan, &r) {
            let before = o.idx;
            if let Some(e) = &o.edit.edit {
                let fixed = e.apply(&plan).unwrap();
                let after = sh.verify_from(&s0, &amb, &fixed).unwrap();
                match o.edit.effect {
                    EditEffect::Fixes => prop_assert!(after.safe),
                    EditEffect::MovesLater { to } => {
                        prop_assert_eq!(after.earliest().map(|v| v.idx), Some(to));
                        prop_assert!(to > before);
                    }
                    EditEffect::NoneFound => prop_assert!(false, "an edit with effect none"),
                }
                prop_assert_eq!(o.edit.size, e.size());
            } else {
                prop_assert_eq!(o.edit.effect, EditEffect::NoneFound);
            }
        }
    }

    #[test]
    fn the_loop_never_calls_unsafe_plans_safe_and_respects_its_budget(
        plans in proptest::collection::vec(proptest::collection::vec(any::<u16>(), 0..8), 1..5),
        budget in 1usize..5,
        k in any::<u8>(),
        verdict_only in any::<bool>(),
    ) {
        let p = panel();
        let script: Vec<Plan> = plans.iter().map(|ps| random_plan(&p, ps)).collect();
        let snap = p.snapshot(&snapshot_name(&p, k)).unwrap().clone();
        let mut sh = Shield::new(p.clone()).unwrap();
        let mut planner = ScriptedPlanner::new(script);
        let task = RepairTask { instruction: "test".into(), goal: None, snapshot: snap.clone(), initial_plan: None };
        let cfg = LoopConfig {
            max_iters: budget,
            feedback: if verdict_only { FeedbackMode::Verdict } else { FeedbackMode::Counterexample },
            ..LoopConfig::default()
        };
        let out = repair_loop::run(&mut sh, &mut planner, &task, &cfg).unwrap();
        prop_assert!(out.iterations.len() <= budget);
        if out.is_safe() {
            let mut fresh = Shield::new(p.clone()).unwrap();
            prop_assert!(fresh.verify(out.plan.as_ref().unwrap(), &snap).unwrap().safe);
        }
    }
}

/// Ω's index is the earliest over both checkers, and the fast path agrees
/// with the report (three shields per case: a quarter of `PROPTEST_CASES`).
#[test]
fn omega_idx_is_the_minimum_over_both_checkers() {
    let picks = proptest::collection::vec(any::<u16>(), 0..12);
    scaled::run(
        REGRESSIONS,
        scaled::scaled(1, 4, 4),
        (picks, any::<u8>()),
        |(picks, k)| {
            let p = panel();
            let plan = random_plan(&p, &picks);
            let snap = p.snapshot(&snapshot_name(&p, k)).unwrap().clone();
            let mut full = Shield::new(p.clone()).unwrap();
            let mut ltl = Shield::with_config(
                p.clone(),
                ShieldConfig {
                    ltl: true,
                    fsm: false,
                },
            )
            .unwrap();
            let mut fsm = Shield::with_config(
                p.clone(),
                ShieldConfig {
                    ltl: false,
                    fsm: true,
                },
            )
            .unwrap();
            let r = full.verify(&plan, &snap).unwrap();
            let a = ltl.verify(&plan, &snap).unwrap();
            let b = fsm.verify(&plan, &snap).unwrap();
            let min = [a.earliest().map(|v| v.idx), b.earliest().map(|v| v.idx)]
                .into_iter()
                .flatten()
                .min();
            prop_assert_eq!(r.earliest().map(|v| v.idx), min);
            prop_assert_eq!(r.safe, a.safe && b.safe);
            // The fast path agrees with the report.
            let (s0, amb) = p.model.abstract_snapshot(&snap).unwrap();
            let run = p.model.simulate(&s0, &plan).unwrap();
            prop_assert_eq!(
                full.earliest_index(&run, !amb.is_empty()),
                r.earliest().map(|v| v.idx)
            );
            Ok(())
        },
    );
}

/// With the robot stage, the fast path (which maps only the steps that can
/// come before the other checks' earliest violation) still agrees with the
/// full report, whose robot stage maps every step (IK per step in a debug
/// build: a quarter of `PROPTEST_CASES`).
#[cfg(feature = "reach")]
#[test]
fn the_fast_path_with_reach_agrees_with_the_report() {
    let picks = proptest::collection::vec(any::<u16>(), 0..16);
    scaled::run(
        REGRESSIONS,
        scaled::scaled(1, 4, 4),
        (picks, 1usize..4, any::<u8>()),
        |(picks, repeat, k)| {
            let p = panel();
            let once = random_plan(&p, &picks);
            let n = once.steps.len() * repeat;
            let plan = Plan::new(once.steps.into_iter().cycle().take(n).collect());
            let snap = p.snapshot(&snapshot_name(&p, k)).unwrap().clone();
            let mut sh = Shield::new(p.clone()).unwrap().with_reach().unwrap();
            let r = sh.verify(&plan, &snap).unwrap();
            let (s0, amb) = p.model.abstract_snapshot(&snap).unwrap();
            let run = p.model.simulate(&s0, &plan).unwrap();
            prop_assert_eq!(
                sh.earliest_index(&run, !amb.is_empty()),
                r.earliest().map(|v| v.idx)
            );
            Ok(())
        },
    );
}
