//! The one-call path and the typed records: `Shield::check` gives the
//! report and Ω from the same inputs; `Report` and `Counterexample` read
//! back from their JSON; `Display` forms; Ω's 1-based positions.

use panelshield_ir::text::escape;
use panelshield_ir::{Panel, Plan, Step};
use panelshield_repair::omega::{Counterexample, EditEffect};
use panelshield_repair::shield::{Report, Shield};
use proptest::prelude::*;

fn panel() -> Panel {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../panelshield-ir/panels/vfd.toml"
    );
    Panel::from_toml("vfd.toml", &std::fs::read_to_string(path).unwrap()).unwrap()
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

/// The report without the robot stage's mapping (not part of the JSON).
#[cfg(feature = "reach")]
fn json_part(r: &Report) -> Report {
    Report {
        reach: None,
        ..r.clone()
    }
}

#[cfg(not(feature = "reach"))]
fn json_part(r: &Report) -> Report {
    r.clone()
}

proptest! {
    #[test]
    fn reports_and_counterexamples_round_trip_and_check_agrees_with_the_two_calls(
        picks in proptest::collection::vec(any::<u16>(), 0..8),
        k in any::<u8>(),
    ) {
        let p = panel();
        let snap = p.snapshots[k as usize % p.snapshots.len()].1.clone();
        let plan = random_plan(&p, &picks);
        let mut sh = Shield::new(p.clone()).unwrap();
        let checked = sh.check(&plan, &snap).unwrap();
        // The same as verify + from_report on the same inputs.
        let (s0, amb) = p.model.abstract_snapshot(&snap).unwrap();
        let report = sh.verify_from(&s0, &amb, &plan).unwrap();
        prop_assert_eq!(checked.report(), &report);
        let omega = Counterexample::from_report(&mut sh, &s0, &amb, &plan, &report);
        prop_assert_eq!(checked.counterexample(), omega.as_ref());
        prop_assert_eq!(checked.counterexample().is_none(), report.safe);
        prop_assert_eq!(checked.verified().is_some(), report.safe);
        prop_assert_eq!(checked.is_safe(), report.safe);
        // JSON round trips.
        let j = serde_json::to_string(&report).unwrap();
        let back: Report = serde_json::from_str(&j).unwrap();
        prop_assert_eq!(back, json_part(&report));
        if let Some(o) = &omega {
            let back = Counterexample::from_json(&o.to_json().to_string()).unwrap();
            prop_assert_eq!(&back, o);
            // Ω's positions are 1-based step numbers, like idx.
            if let Some(e) = &o.edit.edit {
                let j = serde_json::to_value(e).unwrap();
                for key in ["at", "from", "to"] {
                    if let Some(n) = j.get(key) {
                        prop_assert!(n.as_u64().unwrap() >= 1, "{j}");
                        prop_assert!(n.as_u64().unwrap() as usize <= plan.len() + 1, "{j}");
                    }
                }
                prop_assert!(e.apply(&plan).is_some());
            }
            let shown = o.to_string();
            prop_assert!(shown.starts_with(&format!("Ω[{}:", o.tag)), "{shown}");
        }
        let shown = report.to_string();
        prop_assert_eq!(shown.lines().count(), 1 + report.violations.len());
    }
}

#[test]
fn unknown_fields_in_a_counterexample_are_rejected() {
    let mut sh = Shield::new(panel()).unwrap();
    let snap = sh.panel().snapshot("ready_local").unwrap().clone();
    let plan = Plan::new(vec![Step::press("start_button")]);
    let o = sh
        .check(&plan, &snap)
        .unwrap()
        .counterexample()
        .cloned()
        .unwrap();
    assert_eq!(o.idx, 1);
    assert_eq!(o.edit.effect, EditEffect::Fixes);
    let mut j = o.to_json();
    j["idz"] = serde_json::json!(1);
    assert!(Counterexample::from_json(&j.to_string()).is_err());
}

#[test]
fn names_are_printed_without_control_or_bidi_characters() {
    assert_eq!(escape("R-1"), "R-1");
    assert_eq!(escape("R\n-1\u{202e}"), "R\\n-1\\u{202e}");
    assert!(!escape("a\u{1b}[31m").contains('\u{1b}'));
}
