//! The PanelShield shield and the closed repair loop.
//!
//! # Guarantees
//!
//! - **Whole rule base, always.** [`shield::Shield`] compiles every LTL rule
//!   of the panel and its safety automaton once, and every verification runs
//!   all of them (task relevance only chooses the evidence for a prompt).
//! - **Exact earliest index.** A report's violations are ordered by index;
//!   the first is the minimum over both checkers, and Ω's `idx` is it.
//! - **No robot program without a verified plan.** A [`VerifiedPlan`] is
//!   built only by [`Shield::check`](shield::Shield::check) for a safe
//!   report, and URScript comes only from it.
//! - **Ambiguity fails.** An ambiguous observation in the snapshot is a
//!   violation at index 0; a rule or table entry whose verdict depends on
//!   an unknown value fails. Nothing unknown is approved.
//! - **Checked edits.** Ω's edit is verified by the full shield before it is
//!   proposed: it makes the plan safe, or moves the earliest violation
//!   later — never earlier — or Ω says no edit within the bound helps. The
//!   search is bounded (moves within [`omega::WINDOW`] steps of the
//!   violation, [`omega::STEP_BUDGET`] incremental step checks) and Ω says
//!   when a bound left candidates out.
//! - **Safe means re-verified.** [`repair_loop::run`] calls a plan
//!   safe only after a freshly compiled shield verifies it again from the
//!   snapshot; a spent budget returns the last plan as rejected.
//!
//! The verdicts are sound relative to the device model (see the IR crate):
//! the spec's Trans is trusted to describe the panel.
//!
//! # Ω's JSON schema (stable)
//!
//! One indexing convention throughout: **1-based step numbers**. `idx` is
//! a state index — state i is produced by step i, 0 is the initial state —
//! and every position in `edit` is the number of a step (`at: 1` is the
//! first step; `len + 1` appends). Human messages use the same numbers.
//!
//! ```text
//! {
//!   "tag": "ltl" | "fsm" | "init" | "reach",
//!   "idx": int,                      // state i, produced by step i; 0 = initial state
//!   "rule": string,                  // rule id or automaton entry id
//!   "cause": { "kind": string, "sentence": string, "fields": { string: string } },
//!   "support": [ { "id": string, "source": string, "text": string } ],
//!   "edit": { "edit": Edit | null, "size": int,
//!             "effect": "fixes" | "moves_later" | "none_found", "to"?: int,
//!             "text": string, "candidates_checked": int,
//!             "search": null | { "window": [int, int],   // steps the moves reach
//!                                "window_hit": bool,     // moves further away left out
//!                                "budget_hit": bool } }, // the step budget ran out
//!   "step": Step | null,             // the violating step
//!   "also": [ "tag:rule" ]           // other rules violated at the same index
//! }
//! Edit = {"op": "insert", "at": int, "steps": [Step]} | {"op": "delete", "at": int}
//!      | {"op": "replace", "at": int, "step": Step} | {"op": "change_parameter", "at": int, "step": Step}
//!      | {"op": "replace_with", "at": int, "steps": [Step]} | {"op": "move", "from": int, "to": int}
//!      // step numbers, 1-based: insert before step `at`, move step `from` before step `to`
//! ```
//!
//! # Example
//!
//! ```
//! use panelshield_repair::prelude::*;
//!
//! let panel = Panel::builtin("vfd").unwrap();
//! let snapshot = panel.snapshot("ready_local").unwrap().clone();
//! let mut shield = Shield::new(panel).unwrap();
//! // FWD straight to REV: the selector must pass OFF.
//! let plan = Plan::new(vec![
//!     Step::selector("direction_selector", "FWD"),
//!     Step::selector("direction_selector", "REV"),
//! ]);
//! // One call: the report and Ω from the same inputs.
//! let checked = shield.check(&plan, &snapshot).unwrap();
//! assert!(!checked.is_safe() && checked.verified().is_none());
//! assert_eq!(checked.report().earliest().unwrap().idx, 2);
//! let omega = checked.counterexample().unwrap();
//! assert_eq!(omega.edit.effect, EditEffect::Fixes);
//! assert!(omega.to_prompt().contains("Insert `selector(direction_selector, OFF)` before step 2"));
//! ```
//!
//! A custom planner in the closed loop, everything imported from the
//! prelude: it proposes the unsafe plan, then applies the edit that comes
//! with the typed feedback.
//!
//! ```
//! use panelshield_repair::prelude::*;
//!
//! struct FollowOmega;
//!
//! impl Planner for FollowOmega {
//!     fn name(&self) -> String {
//!         "follow-omega".into()
//!     }
//!     fn propose(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlannerError> {
//!         match (req.previous, req.feedback.and_then(Feedback::edit)) {
//!             (None, _) => Ok(Plan::new(vec![
//!                 Step::selector("direction_selector", "FWD"),
//!                 Step::selector("direction_selector", "REV"),
//!             ])),
//!             (Some(prev), Some(edit)) => edit
//!                 .apply(prev)
//!                 .ok_or_else(|| PlannerError::Other("the edit does not fit".into())),
//!             (Some(_), None) => Err(PlannerError::Exhausted("no edit to follow".into())),
//!         }
//!     }
//! }
//!
//! let panel = Panel::builtin("vfd").unwrap();
//! let task = RepairTask {
//!     instruction: "reverse the drive".into(),
//!     goal: Some("direction == REV".into()),
//!     snapshot: panel.snapshot("ready_local").unwrap().clone(),
//!     initial_plan: None,
//! };
//! let mut shield = Shield::new(panel).unwrap();
//! let outcome = repair_loop::run(&mut shield, &mut FollowOmega, &task, &LoopConfig::default())
//!     .unwrap();
//! assert_eq!(outcome.verdict, LoopVerdict::Safe);
//! assert_eq!(outcome.planner_calls(), 2);
//! assert_eq!(outcome.plan.unwrap().len(), 3); // FWD, OFF, REV
//! ```
//!
//! # Features
//!
//! `reach` (the robot stage, [`VerifiedPlan::robot_plan`] and URScript) is
//! on by default; `default-features = false` is the verifier alone (see
//! the crate README for what that saves). The planners (symbolic, scripted,
//! the OpenAI-compatible client) are the `panelshield-planner` crate; this
//! one holds the `Planner` trait they implement and the search they use.
#![deny(missing_docs)]

pub mod describe;
pub mod document;
pub mod edit;
pub mod goal;
pub mod lint;
pub mod omega;
pub mod planner;
pub mod repair_loop;
pub mod search;
pub mod shield;
pub mod verified;

pub use document::{Checks, VerifyDocument};
pub use edit::Edit;
pub use goal::GoalCounterexample;
pub use omega::{Counterexample, EditEffect};
pub use planner::{
    CallStats, Evidence, Feedback, FeedbackData, FeedbackKind, PlanRequest, Planner, PlannerError,
};
pub use repair_loop::{
    FeedbackMode, Iteration, LoopConfig, LoopVerdict, Outcome, PlanSource, RepairMode, RepairTask,
};
#[cfg(feature = "reach")]
pub use shield::BuildError;
pub use shield::{
    NextStep, Report, Shield, Tag, VerifyError, Violation, check_spec, check_spec_text,
    load_checked,
};
pub use verified::{Checked, ContinuationError, VerifiedPlan};

/// Everything a verifier user or a custom planner needs, in one import:
/// `use panelshield_repair::prelude::*;` (the IR's plan, step, snapshot
/// and panel types, the shield and its report, Ω, the planner trait and
/// its request and feedback, the loop's task, settings and outcome).
pub mod prelude {
    pub use crate::repair_loop;
    pub use crate::{
        CallStats, Checked, Counterexample, Edit, EditEffect, Evidence, Feedback, FeedbackData,
        FeedbackKind, FeedbackMode, GoalCounterexample, Iteration, LoopConfig, LoopVerdict,
        Outcome, PlanRequest, PlanSource, Planner, PlannerError, RepairMode, RepairTask, Report,
        Shield, Tag, VerifiedPlan, VerifyDocument, VerifyError, Violation,
    };
    pub use panelshield_ir::{Panel, Plan, Snapshot, Step, Tri, Value};
}
