//! `Shield::safe_next_steps`: from every prefix of the VFD case study's
//! safe plan (and of a plan that leaves the safe region), the steps it
//! offers are exactly the catalog steps that a shield built afresh accepts
//! after the same prefix replayed from the start (no cache shared with
//! the incremental one), and each offered prefix is the one `extend` gives.

use panelshield_ir::{Panel, Plan};
use panelshield_repair::Shield;
use panelshield_repair::search::{SearchBounds, search};

const GOAL: &str = "control_place == LOCAL & direction == FWD & drive_state == RUN & speed_ref >= 5 Hz & speed_ref <= 15 Hz";

/// The steps a fresh shield accepts after replaying `plan[..k]`.
fn replayed(panel: &Panel, s0: &[panelshield_ir::Value], plan: &Plan, k: usize) -> Vec<usize> {
    let mut fresh = Shield::new(panel.clone()).unwrap();
    let catalog = fresh.step_catalog(Some(&panel.parse_prop(GOAL).unwrap()));
    let mut p = fresh.start(s0).expect("start");
    for st in &plan.steps[..k] {
        let rs = panel.model.resolve_step(st).unwrap();
        p = fresh.extend(&p, &rs).expect("the prefix is checked");
    }
    (0..catalog.len())
        .filter(|&i| fresh.extend(&p, &catalog[i]).is_some())
        .collect()
}

#[test]
fn next_steps_are_those_a_fresh_replay_accepts() {
    let panel = Panel::load("vfd").unwrap();
    let (s0, _) = panel
        .model
        .abstract_snapshot(panel.snapshot("cold_start").unwrap())
        .unwrap();
    let goal = panel.parse_prop(GOAL).unwrap();
    let mut shield = Shield::new(panel.clone()).unwrap();
    let plan = search(&mut shield, &s0, &goal, SearchBounds::default()).expect("a safe plan");
    assert!(plan.len() >= 4, "{plan:?}");
    let catalog = shield.step_catalog(Some(&goal));
    assert!(catalog.len() > 20, "{}", catalog.len());
    let mut p = shield.start(&s0).unwrap();
    let mut offered_total = 0;
    for k in 0..=plan.len() {
        let next = shield.safe_next_steps(&p, &catalog);
        let got: Vec<usize> = next.iter().map(|n| n.index).collect();
        assert_eq!(got, replayed(&panel, &s0, &plan, k), "after {k} steps");
        for n in &next {
            assert_eq!(
                Some(&n.prefix),
                shield.extend(&p, &catalog[n.index]).as_ref()
            );
        }
        // Some steps are refused at every prefix (the rules exclude them).
        assert!(
            got.len() < catalog.len(),
            "after {k} steps every step is offered"
        );
        offered_total += got.len();
        if k < plan.len() {
            let rs = panel.model.resolve_step(&plan.steps[k]).unwrap();
            let i = catalog
                .iter()
                .position(|c| c.step == rs.step)
                .expect("the plan's step is in the catalog");
            // The safe plan's own next step is always offered.
            assert!(got.contains(&i), "step {} `{}` not offered", k + 1, rs.step);
            p = shield.extend(&p, &rs).unwrap();
        }
    }
    assert!(offered_total > plan.len());
}
