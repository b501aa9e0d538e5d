//! The PanelShield shield and the closed repair loop.
//!
//! # Guarantees
//!
//! - **Whole rule base, always.** [`shield::Shield`] compiles every LTL rule
//!   of the panel and its safety automaton once, and every verification runs
//!   all of them (task relevance only chooses the evidence for a prompt).
//! - **Exact earliest index.** A report's violations are ordered by index;
//!   the first is the minimum over both checkers, and Ω's `idx` is it.
//! - **Ambiguity fails.** An ambiguous observation in the snapshot is a
//!   violation at index 0; a rule or table entry whose verdict depends on
//!   an unknown value fails. Nothing unknown is approved.
//! - **Checked edits.** Ω's edit is verified by the full shield before it is
//!   proposed: it makes the plan safe, or moves the earliest violation
//!   later — never earlier — or Ω says no edit within the bound helps.
//! - **Safe means re-verified.** [`repair_loop::repair_loop`] calls a plan
//!   safe only after a freshly compiled shield verifies it again from the
//!   snapshot; a spent budget returns the last plan as rejected.
//!
//! The verdicts are sound relative to the device model (see the IR crate):
//! the spec's Trans is trusted to describe the panel.
//!
//! # Ω's JSON schema (stable)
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
//!             "text": string, "candidates_checked": int },
//!   "step": Step | null,             // the violating step
//!   "also": [ "tag:rule" ]           // other rules violated at the same index
//! }
//! Edit = {"op": "insert", "at": int, "steps": [Step]} | {"op": "delete", "at": int}
//!      | {"op": "replace", "at": int, "step": Step} | {"op": "change_parameter", "at": int, "step": Step}
//!      | {"op": "replace_with", "at": int, "steps": [Step]} | {"op": "move", "from": int, "to": int}
//!      // positions 0-based
//! ```
//!
//! # Example
//!
//! ```
//! use panelshield_ir::{Panel, Plan, Step};
//! use panelshield_repair::omega::{Counterexample, EditEffect};
//! use panelshield_repair::shield::Shield;
//!
//! let panel = Panel::from_toml("vfd.toml", include_str!("../../panelshield-bench/panels/vfd.toml")).unwrap();
//! let snapshot = panel.snapshot("ready_local").unwrap().clone();
//! let mut shield = Shield::new(panel).unwrap();
//! // FWD straight to REV: the selector must pass OFF.
//! let plan = Plan::new(vec![
//!     Step::Selector { control: "direction_selector".into(), position: "FWD".into() },
//!     Step::Selector { control: "direction_selector".into(), position: "REV".into() },
//! ]);
//! let report = shield.verify(&plan, &snapshot).unwrap();
//! assert!(!report.safe);
//! assert_eq!(report.earliest().unwrap().idx, 2);
//! let (s0, amb) = shield.panel().model.abstract_snapshot(&snapshot).unwrap();
//! let omega = Counterexample::from_report(&mut shield, &s0, &amb, &plan, &report).unwrap();
//! assert_eq!(omega.edit.effect, EditEffect::Fixes);
//! assert!(omega.to_prompt().contains("Insert `selector(direction_selector, OFF)` before step 2"));
//! ```
#![deny(missing_docs)]

pub mod edit;
pub mod evidence;
pub mod exec;
pub mod omega;
pub mod openai;
pub mod planner;
pub mod repair_loop;
pub mod scripted;
pub mod shield;
pub mod symbolic;
