//! The memo of solved steps and the early stop of the first-violation
//! paths change no result: on random plans over every built-in panel and
//! the test fixture (repeated steps, ambiguous positions, held buttons,
//! unreachable controls), [`map_run`], [`check_plan`] and
//! [`first_violation`] agree bit for bit with the reference
//! [`map_run_unmemoized`], which solves every step anew as the mapping did
//! before the memo. `PROPTEST_CASES` scales the number of plans (a quarter
//! of it; CI also runs this test optimised at a larger count).
//!
//! Bit for bit: the results are compared by their `Debug` text, which
//! prints every `f64` in its shortest round-trip form (so `-0.0` differs
//! from `0.0`, unlike `==`).

use panelshield_ir::{Panel, Plan, Run, Step, TriggerAction};
use panelshield_robot::{
    Arm, ArmModel, Layout, Mapping, ReachLimits, check_plan, first_violation, map_run,
    map_run_unmemoized,
};
use proptest::prelude::*;

const MINI: &str = include_str!("fixtures/mini.toml");

/// The panels, their layouts and step catalogs.
fn panels() -> Vec<(Panel, Layout, Vec<Step>)> {
    let mut v: Vec<Panel> = panelshield_ir::builtin::NAMES
        .iter()
        .map(|n| Panel::builtin(n).unwrap_or_else(|| panic!("{n}")))
        .collect();
    v.push(Panel::from_toml("mini.toml", MINI).unwrap_or_else(|e| panic!("{e}")));
    v.into_iter()
        .map(|p| {
            let l = Layout::from_panel(&p).unwrap_or_else(|e| panic!("{e}"));
            let c = p
                .model
                .step_catalog(&[0.0, 5.0, 10.0, 15.0, 20.0, 40.0, 50.0, 70.0, 1e3]);
            (p, l, c)
        })
        .collect()
}

/// The plan the picks make, repeated (so that most steps recur from the
/// same joints), with the maintained `jog_button` pressed at `hold.0` and,
/// if `hold.1`, released at `hold.2` when the panel has one, simulated from
/// a snapshot; `None` when it does not simulate.
fn run_of(
    panels: &[(Panel, Layout, Vec<Step>)],
    panel: usize,
    snapshot: usize,
    picks: &[u16],
    repeat: usize,
    hold: Option<(usize, bool, usize)>,
) -> Option<(usize, Run)> {
    let k = panel % panels.len();
    let (p, layout, catalog) = &panels[k];
    let mut steps: Vec<Step> = picks
        .iter()
        .map(|&i| catalog[i as usize % catalog.len()].clone())
        .collect();
    let n = steps.len() * repeat;
    steps = steps.into_iter().cycle().take(n).collect();
    if let Some((at, release, to)) = hold
        && layout.control_by_name("jog_button").is_some()
    {
        let jog = |action| Step::trigger("jog_button", action);
        steps.insert(at.min(steps.len()), jog(TriggerAction::Press));
        if release {
            steps.insert(to.min(steps.len()), jog(TriggerAction::Release));
        }
    }
    let plan = Plan::new(steps);
    let (_, snap) = &p.snapshots[snapshot % p.snapshots.len()];
    let (s0, _) = p.model.abstract_snapshot(snap).ok()?;
    Some((k, p.model.simulate(&s0, &plan).ok()?))
}

use panelshield_test_support::scaled;

fn text(m: &Mapping) -> String {
    format!("{:?} {:?}", m.plan, m.violations)
}

fn check(
    panels: &[(Panel, Layout, Vec<Step>)],
    k: usize,
    run: &Run,
    model: ArmModel,
    before: usize,
) -> Result<(), TestCaseError> {
    let layout = &panels[k].1;
    let arm = Arm::new(model);
    let limits = ReachLimits::default();
    let reference = map_run_unmemoized(&arm, layout, run, &limits);
    prop_assert_eq!(text(&map_run(&arm, layout, run, &limits)), text(&reference));
    // check_plan: the reference's first violation, else its plan.
    let first = reference.violations.first();
    let want = match first {
        Some(v) => format!("Err({v:?})"),
        None => format!("Ok({:?})", reference.plan),
    };
    prop_assert_eq!(format!("{:?}", check_plan(&arm, layout, run)), want);
    // first_violation: that violation if it comes before `before`.
    for b in [before, usize::MAX, 0, 1] {
        let want = first.filter(|v| v.index < b);
        prop_assert_eq!(
            format!("{:?}", first_violation(&arm, layout, run, &limits, b)),
            format!("{want:?}"),
            "before {}",
            b
        );
    }
    Ok(())
}

/// Random plans, repeated through a few cycles, some holding the jog
/// button (released or not). The reference solves every step anew (IK for
/// every 5 mm of every move in a debug build): a quarter of
/// `PROPTEST_CASES`, at least 16.
#[test]
fn memoised_mapping_is_the_reference() {
    let hold = proptest::option::of((0usize..20, any::<bool>(), 0usize..40));
    let strategy = (
        any::<usize>(),
        any::<usize>(),
        proptest::collection::vec(any::<u16>(), 0..14),
        1usize..4,
        hold,
        any::<bool>(),
        0usize..60,
    );
    let panels = panels();
    scaled::run(
        "proptest-regressions/memo.txt",
        scaled::scaled(1, 4, 16),
        strategy,
        |(panel, snapshot, picks, repeat, hold, ur3e, before)| {
            if let Some((k, run)) = run_of(&panels, panel, snapshot, &picks, repeat, hold) {
                let model = if ur3e { ArmModel::Ur3e } else { ArmModel::Ur3 };
                check(&panels, k, &run, model, before)?;
            }
            Ok(())
        },
    );
}

/// Every catalog step twice, on each panel's layout and on the layout moved
/// away (most targets out of reach): the violation paths agree too.
#[test]
fn failing_layouts_agree_with_the_reference() {
    let panels = panels();
    let mut compared = 0;
    for (p, layout, catalog) in &panels {
        let (_, snap) = &p.snapshots[0];
        let Ok((s0, _)) = p.model.abstract_snapshot(snap) else {
            continue;
        };
        let plan = Plan::new(catalog.iter().chain(catalog).cloned().collect());
        let Ok(run) = p.model.simulate(&s0, &plan) else {
            continue;
        };
        let far = layout
            .clone()
            .with_panel_pose(panelshield_robot::pose_from_vector(&[
                0.9, 0.0, 0.1, 0.0, 1.2, 0.0,
            ]));
        let limits = ReachLimits::default();
        for l in [layout, &far] {
            for model in [ArmModel::Ur3, ArmModel::Ur3e] {
                let arm = Arm::new(model);
                let reference = map_run_unmemoized(&arm, l, &run, &limits);
                assert_eq!(text(&map_run(&arm, l, &run, &limits)), text(&reference));
                assert_eq!(
                    format!("{:?}", first_violation(&arm, l, &run, &limits, usize::MAX)),
                    format!("{:?}", reference.violations.first())
                );
                compared += 1;
            }
        }
    }
    assert!(compared >= 8, "{compared}");
}
