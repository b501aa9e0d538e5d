//! The windowed, incremental edit search against the exhaustive search it
//! replaced (kept here as the reference): on plans shorter than the window
//! both look at the same candidates in the same order, so Ω's edit must be
//! the same; on long plans the window is reported and the edit still
//! checked on the whole plan.
//!
//! The reference checks every candidate on the whole plan, so these
//! properties run a fraction of `PROPTEST_CASES` (a quarter on the VFD, a
//! sixteenth on the larger catalogs and with the robot stage); CI runs them
//! optimised at a larger count as well.

use panelshield_ir::{Ambiguity, Panel, Plan, PrimitiveKind, Step, Value};
use panelshield_repair::edit::Edit;
use panelshield_repair::omega::{EditEffect, WINDOW, synthesize};
use panelshield_repair::shield::{Shield, Violation};
use proptest::prelude::*;

fn panel(name: &str) -> Panel {
    let path = format!(
        "{}/../panelshield-ir/panels/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).expect("panel file");
    Panel::from_toml(&format!("{name}.toml"), &text).expect("panel loads")
}

use panelshield_test_support::scaled;

const REGRESSIONS: &str = "proptest-regressions/omega_window.txt";

fn numbers(shield: &Shield) -> Vec<f64> {
    let mut out = shield.panel().model.arg_constants();
    out.extend(shield.constants());
    out.sort_by(f64::total_cmp);
    out.dedup();
    out
}

fn priority(s: &Step) -> u8 {
    match s.primitive() {
        PrimitiveKind::SafetyCheck => 0,
        PrimitiveKind::Wait => 1,
        PrimitiveKind::Selector | PrimitiveKind::ModeSwitch => 2,
        PrimitiveKind::SetPoint => 3,
        PrimitiveKind::ControlTrigger => 4,
        PrimitiveKind::Observe => 5,
    }
}

/// The exhaustive search as it was before the window: every candidate
/// applied to a clone of the plan, simulated and checked over the whole
/// plan. Returns (edit, effect).
fn reference(
    shield: &mut Shield,
    s0: &[Value],
    ambiguous: &[Ambiguity],
    plan: &Plan,
    v: &Violation,
) -> (Option<Edit>, EditEffect) {
    if v.idx == 0 {
        return (None, EditEffect::NoneFound);
    }
    let n = plan.steps.len();
    let at = v.idx.min(n);
    let mut catalog = shield.panel().model.step_catalog(&numbers(shield));
    catalog.sort_by_key(priority);
    let mut tier1: Vec<Edit> = Vec::new();
    let mut tier2: Vec<Edit> = Vec::new();
    if let Some((path, keeps)) = &v.suggestion {
        let e = match (keeps, path.split_last()) {
            (true, Some((_, before))) if !before.is_empty() => Some(Edit::Insert {
                at,
                steps: before.to_vec(),
            }),
            (false, Some(_)) => Some(Edit::ReplaceWith {
                at,
                steps: path.clone(),
            }),
            _ => None,
        };
        if let Some(e) = e {
            if e.size() == 1 {
                tier1.insert(0, e)
            } else {
                tier2.insert(0, e)
            }
        }
    }
    if let Some(Step::SetPoint {
        control,
        value,
        unit,
    }) = plan.steps.get(at - 1)
    {
        let mut vals = numbers(shield);
        vals.sort_by(|a, b| (a - value).abs().total_cmp(&(b - value).abs()));
        for x in vals {
            if x != *value {
                tier1.push(Edit::ChangeParameter {
                    at,
                    step: Step::set_point(control.clone(), x, unit.clone()),
                });
            }
        }
    }
    if v.idx >= n {
        for c in &catalog {
            tier1.push(Edit::Insert {
                at: n + 1,
                steps: vec![c.clone()],
            });
        }
    }
    for k in (at.saturating_sub(3).max(1)..=at).rev() {
        for c in &catalog {
            tier1.push(Edit::Insert {
                at: k,
                steps: vec![c.clone()],
            });
        }
    }
    for to in at + 2..=n + 1 {
        tier1.push(Edit::Move { from: at, to });
    }
    for from in (1..at).rev() {
        tier1.push(Edit::Move { from, to: at + 1 });
    }
    let here = &plan.steps[at - 1];
    let same: Vec<&Step> = catalog
        .iter()
        .filter(|c| c.control() == here.control())
        .collect();
    for c in same.iter().copied().chain(catalog.iter()) {
        if c != here {
            tier1.push(Edit::Replace {
                at,
                step: c.clone(),
            });
        }
    }
    tier1.push(Edit::Delete { at });
    let guided: Vec<&Step> = catalog.iter().filter(|c| priority(c) <= 2).collect();
    for a in &guided {
        for b in &guided {
            tier2.push(Edit::Insert {
                at,
                steps: vec![(*a).clone(), (*b).clone()],
            });
        }
    }
    for tier in [tier1, tier2] {
        let mut best: Option<(usize, Edit)> = None;
        for e in tier {
            let Some(p) = e.apply(plan) else { continue };
            let Ok(run) = shield.panel().model.simulate(s0, &p) else {
                continue;
            };
            match shield.earliest_index(&run, !ambiguous.is_empty()) {
                None => return (Some(e), EditEffect::Fixes),
                Some(j) if j > v.idx && best.as_ref().is_none_or(|(b, _)| j > *b) => {
                    best = Some((j, e))
                }
                _ => {}
            }
        }
        if let Some((to, e)) = best {
            return (Some(e), EditEffect::MovesLater { to });
        }
    }
    (None, EditEffect::NoneFound)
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

/// Compare the two searches on one plan; the windowed edit is checked on
/// the whole plan with the full report.
fn compare(name: &str, reach: bool, k: u8, picks: &[u16]) -> Result<(), TestCaseError> {
    let p = panel(name);
    let snap = p.snapshots[k as usize % p.snapshots.len()].1.clone();
    let (s0, amb) = p.model.abstract_snapshot(&snap).unwrap();
    let plan = random_plan(&p, picks);
    let mut sh = Shield::new(p).unwrap();
    #[cfg(feature = "reach")]
    if reach {
        sh = sh.with_reach().unwrap();
    }
    #[cfg(not(feature = "reach"))]
    let _ = reach;
    let r = sh.verify_from(&s0, &amb, &plan).unwrap();
    let Some(v) = r.earliest() else {
        return Ok(());
    };
    let got = synthesize(&mut sh, &s0, &amb, &plan, v);
    let (want_edit, want_effect) = reference(&mut sh, &s0, &amb, &plan, v);
    prop_assert!(plan.len() <= WINDOW);
    prop_assert!(got.search.is_none_or(|b| !b.hit()), "{:?}", got.search);
    prop_assert_eq!(&got.edit, &want_edit);
    prop_assert_eq!(got.effect, want_effect);
    if let Some(e) = &got.edit {
        let after = sh.verify_from(&s0, &amb, &e.apply(&plan).unwrap()).unwrap();
        match got.effect {
            EditEffect::Fixes => prop_assert!(after.safe, "{:?}", after.violations),
            EditEffect::MovesLater { to } => {
                prop_assert_eq!(after.earliest().map(|w| w.idx), Some(to))
            }
            EditEffect::NoneFound => prop_assert!(false, "an edit with effect none_found"),
        }
    }
    Ok(())
}

#[test]
fn windowed_search_matches_the_exhaustive_one_vfd() {
    let picks = proptest::collection::vec(any::<u16>(), 1..10);
    scaled::run(
        REGRESSIONS,
        scaled::scaled(1, 4, 4),
        (picks, any::<u8>()),
        |(picks, k)| compare("vfd", false, k, &picks),
    );
}

/// Larger step catalogs (the reference's size-2 tier is the catalog's
/// guided part squared): fewer cases.
#[test]
fn windowed_search_matches_the_exhaustive_one_pms_hcu() {
    let picks = proptest::collection::vec(any::<u16>(), 1..8);
    scaled::run(
        REGRESSIONS,
        scaled::scaled(1, 16, 4),
        (picks, any::<u8>(), any::<bool>()),
        |(picks, k, hcu)| compare(if hcu { "hcu" } else { "pms" }, false, k, &picks),
    );
}

/// The robot stage solves IK for every candidate the reference checks:
/// fewer cases.
#[cfg(feature = "reach")]
#[test]
fn windowed_search_matches_the_exhaustive_one_with_reach() {
    let picks = proptest::collection::vec(any::<u16>(), 1..7);
    scaled::run(
        REGRESSIONS,
        scaled::scaled(1, 16, 4),
        (picks, any::<u8>()),
        |(picks, k)| compare("vfd", true, k, &picks),
    );
}

fn steps() -> Vec<Step> {
    let sel = |c: &str, p: &str| Step::selector(c, p);
    let check = |c: &str, k: &str| Step::safety_check(c, k);
    let press = |c: &str| Step::press(c);
    let mut out = Vec::new();
    for dir in ["FWD", "REV"] {
        out.extend([
            Step::set_point("speed_knob", 10.0, "Hz"),
            sel("direction_selector", dir),
            check("ready_lamp", "ready"),
            press("start_button"),
            check("run_lamp", "running"),
            press("stop_button"),
            Step::Wait { seconds: 15.0 },
            check("zero_speed_lamp", "standstill"),
            sel("direction_selector", "OFF"),
            Step::observe("speed_display"),
        ]);
    }
    out
}

/// A long plan violating at step 1 (START pressed from READY with the
/// direction selector at OFF), then safe run cycles.
fn long_plan(len: usize) -> Plan {
    let cycle = steps();
    let mut v = vec![Step::press("start_button")];
    v.extend(cycle.iter().cycle().take(len - 1).cloned());
    Plan::new(v)
}

#[test]
fn a_long_plan_is_fixed_within_the_window_and_says_the_window_was_hit() {
    let p = panel("vfd");
    let snap = p.snapshot("ready_local").unwrap().clone();
    let (s0, amb) = p.model.abstract_snapshot(&snap).unwrap();
    let plan = long_plan(2001);
    let mut sh = Shield::new(p).unwrap();
    let r = sh.verify_from(&s0, &amb, &plan).unwrap();
    let v = r.earliest().expect("the plan violates");
    assert_eq!(v.idx, 1, "{:?}", r.violations);
    let got = synthesize(&mut sh, &s0, &amb, &plan, v);
    assert_eq!(got.effect, EditEffect::Fixes, "{}", got.text);
    let b = got.search.unwrap();
    assert!(b.window_hit && !b.budget_hit, "{b:?}");
    assert_eq!(b.window, [1, 1 + WINDOW]);
    let fixed = got.edit.unwrap().apply(&plan).unwrap();
    assert!(sh.verify_from(&s0, &amb, &fixed).unwrap().safe);
}

#[test]
fn a_violation_past_the_window_says_the_window_bounded_the_search() {
    // Two independent violations: step 1, and one at the end the window
    // of moves cannot reach; whatever Ω proposes, it says it was bounded.
    let p = panel("vfd");
    let snap = p.snapshot("ready_local").unwrap().clone();
    let (s0, amb) = p.model.abstract_snapshot(&snap).unwrap();
    let mut plan = long_plan(301);
    plan.steps.push(Step::press("start_button"));
    let mut sh = Shield::new(p).unwrap();
    let r = sh.verify_from(&s0, &amb, &plan).unwrap();
    let v = r.earliest().unwrap();
    let got = synthesize(&mut sh, &s0, &amb, &plan, v);
    assert!(got.search.unwrap().window_hit);
    if got.effect != EditEffect::Fixes {
        assert!(
            got.text.contains("bounded") || got.text.contains("within steps"),
            "{}",
            got.text
        );
    }
    if let (Some(e), EditEffect::MovesLater { to }) = (&got.edit, got.effect) {
        let after = sh.verify_from(&s0, &amb, &e.apply(&plan).unwrap()).unwrap();
        assert_eq!(after.earliest().map(|w| w.idx), Some(to));
    }
}
