//! The serializable result of one verification: [`VerifyDocument`].
//!
//! `panelshield verify --format json` prints it and the Python package's
//! `Report.to_dict()` is it, so the two are one type and cannot drift.
//!
//! ```text
//! {
//!   "safe": bool,
//!   "panel": string,                 // the panel's name
//!   "spec_hash": string,             // Panel::source_hash
//!   "state": string | null,          // the snapshot's name or file; null for an unnamed one
//!   "state_note"?: string,           // why this snapshot, when the caller chose it (else absent)
//!   "steps": int,
//!   "checked": { "ltl_rules": int | null, "fsm": bool, "reach": bool },
//!   "violations": [ Violation ],     // ordered by index
//!   "ambiguous": [ Ambiguity ],      // the initial state's ambiguous observations
//!   "counterexample": Ω | null       // the crate's Ω schema; null when safe
//! }
//! ```

use panelshield_ir::Ambiguity;
use serde::Serialize;

use crate::omega::Counterexample;
use crate::shield::{Shield, Violation};
use crate::verified::Checked;

/// What a verification checked (`checked` in the document).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Checks {
    /// The number of LTL rules checked (`None`: TempCheck off).
    pub ltl_rules: Option<usize>,
    /// The safety automaton ran (the spec has an `[fsm]` and AutoCheck is
    /// on).
    pub fsm: bool,
    /// The robot reach stage ran (an arm was given and the spec has a
    /// `[layout]`).
    pub reach: bool,
}

impl Checks {
    /// The checks `shield` runs.
    pub fn of(shield: &Shield) -> Checks {
        Checks {
            ltl_rules: shield.config().ltl.then(|| shield.num_rules()),
            fsm: shield.config().fsm && shield.checks_fsm(),
            reach: shield.checks_reach(),
        }
    }
}

/// The document of one verification (the schema is in the
/// [module documentation](self)).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VerifyDocument {
    /// `true` only when every check passes with nothing ambiguous.
    pub safe: bool,
    /// The panel's name.
    pub panel: String,
    /// The panel's spec hash ([`Panel::source_hash`](panelshield_ir::Panel::source_hash)).
    pub spec_hash: String,
    /// The name (or file) of the snapshot the plan starts from; `None`
    /// (`null`) for a snapshot given as a value.
    pub state: Option<String>,
    /// Why this snapshot, when the caller chose it rather than the user;
    /// left out of the JSON when `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub state_note: Option<String>,
    /// Steps in the plan.
    pub steps: usize,
    /// What was checked.
    pub checked: Checks,
    /// Every violation, ordered by index (then tag, then rule).
    pub violations: Vec<Violation>,
    /// The initial state's ambiguous observations.
    pub ambiguous: Vec<Ambiguity>,
    /// Ω for the earliest violation; `None` (`null`) when safe.
    pub counterexample: Option<Counterexample>,
}

impl VerifyDocument {
    /// The document of `checked`, the result of `shield`'s
    /// [`check`](Shield::check) (or `check_from`); `state` and
    /// `state_note` are `None`, for the caller to fill in.
    pub fn new(shield: &Shield, checked: Checked) -> VerifyDocument {
        let (report, counterexample) = checked.into_parts();
        VerifyDocument {
            safe: report.safe,
            panel: shield.panel().name().to_string(),
            spec_hash: shield.panel().source_hash(),
            state: None,
            state_note: None,
            steps: report.steps,
            checked: Checks::of(shield),
            violations: report.violations,
            ambiguous: report.ambiguous,
            counterexample,
        }
    }

    /// The document with the snapshot's name and, when the caller chose
    /// it, why.
    #[must_use]
    pub fn with_state(mut self, name: Option<String>, note: Option<String>) -> VerifyDocument {
        self.state = name;
        self.state_note = note;
        self
    }

    /// The earliest violation (the counterexample to repair), or `None`.
    pub fn earliest(&self) -> Option<&Violation> {
        self.violations.first()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use panelshield_ir::{Panel, Plan, Step};

    fn vfd() -> (Shield, panelshield_ir::Snapshot) {
        let panel = Panel::builtin("vfd").expect("built-in vfd");
        let snap = panel.snapshot("ready_local").expect("snapshot").clone();
        (Shield::new(panel).expect("compiles"), snap)
    }

    #[test]
    fn unsafe_plan_has_the_report_and_omega() {
        let (mut shield, snap) = vfd();
        let plan = Plan::new(vec![
            Step::selector("direction_selector", "FWD"),
            Step::selector("direction_selector", "REV"),
        ]);
        let checked = shield.check(&plan, &snap).expect("checks");
        let report = checked.report().clone();
        let omega = checked.counterexample().cloned();
        let doc = VerifyDocument::new(&shield, checked);
        assert!(!doc.safe);
        assert_eq!(doc.steps, 2);
        assert_eq!(doc.violations, report.violations);
        assert_eq!(doc.earliest().map(|v| v.idx), Some(2));
        assert_eq!(doc.counterexample, omega);
        assert!(doc.counterexample.is_some());
        assert_eq!(doc.panel, "vfd");
        assert_eq!(doc.spec_hash, shield.panel().source_hash());
        assert_eq!(
            doc.checked,
            Checks {
                ltl_rules: Some(shield.num_rules()),
                fsm: true,
                reach: false
            }
        );
    }

    #[test]
    fn json_keys_and_the_left_out_note() {
        let (mut shield, snap) = vfd();
        let plan = Plan::new(vec![Step::selector("direction_selector", "FWD")]);
        let checked = shield.check(&plan, &snap).expect("checks");
        let doc = VerifyDocument::new(&shield, checked);
        let v = serde_json::to_value(&doc).expect("serializes");
        let mut keys: Vec<&str> = v
            .as_object()
            .expect("an object")
            .keys()
            .map(String::as_str)
            .collect();
        keys.sort_unstable();
        // No `state_note` when there is none; `state` and `counterexample`
        // are present as null.
        assert_eq!(
            keys,
            [
                "ambiguous",
                "checked",
                "counterexample",
                "panel",
                "safe",
                "spec_hash",
                "state",
                "steps",
                "violations"
            ]
        );
        assert!(v["safe"].as_bool().expect("bool"));
        assert!(v["state"].is_null() && v["counterexample"].is_null());
        assert_eq!(
            v["checked"],
            serde_json::json!({"ltl_rules": shield.num_rules(), "fsm": true, "reach": false})
        );
        let named = doc.with_state(Some("ready_local".into()), Some("the default".into()));
        let v = serde_json::to_value(&named).expect("serializes");
        assert_eq!(v["state"], "ready_local");
        assert_eq!(v["state_note"], "the default");
    }
}
