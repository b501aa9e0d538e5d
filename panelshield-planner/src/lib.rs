//! PanelShield's planners: what proposes plans for the shield to verify.
//!
//! # Guarantees
//!
//! - **A planner is a proposer, never a verifier.** Everything here
//!   implements [`panelshield_repair::Planner`]; a plan from any of them is
//!   approved only by the repair loop's shield, so a planner's mistake can
//!   cost a repair iteration, never safety.
//! - **The symbolic planner plans safely by construction** within its
//!   bounds: [`SymbolicPlanner`] returns a shortest plan whose every prefix
//!   the shield accepted, or says the search budget ran out.
//! - **Prompts without transport.** [`prompt`] builds a model's messages
//!   and reads a plan from its reply as pure functions; only the
//!   OpenAI-compatible client (feature `openai`) does HTTP, blocking, with
//!   no async runtime.
//! - **No crash from a reply.** A reply that is not a plan of the schema is
//!   [`PlannerError::Malformed`](panelshield_repair::PlannerError::Malformed)
//!   with the raw text; a transport failure is
//!   [`PlannerError::Backend`](panelshield_repair::PlannerError::Backend).
//!
//! # Example
//!
//! ```
//! use panelshield_ir::Panel;
//! use panelshield_planner::SymbolicPlanner;
//! use panelshield_repair::repair_loop::{self, LoopConfig, RepairTask};
//! use panelshield_repair::Shield;
//!
//! let panel = Panel::builtin("vfd").unwrap();
//! let task = RepairTask {
//!     instruction: "turn on main power".into(),
//!     goal: None,
//!     snapshot: panel.snapshot("cold_start").unwrap().clone(),
//!     initial_plan: None,
//! };
//! let mut shield = Shield::new(panel).unwrap();
//! let mut planner = SymbolicPlanner::new();
//! let out = repair_loop::run(&mut shield, &mut planner, &task, &LoopConfig::default()).unwrap();
//! assert!(out.is_safe());
//! assert!(out.verified.is_some());
//! ```

#![deny(missing_docs)]

pub mod evidence;
pub mod ground;
#[cfg(feature = "openai")]
pub mod openai;
pub mod prompt;
pub mod scripted;
pub mod stepwise;
pub mod symbolic;

pub use scripted::{ScriptError, ScriptedPlanner};
pub use symbolic::SymbolicPlanner;

/// The shield in `slot`, compiled again when `panel`'s spec is not the one
/// it was built for (the symbolic and the step-wise planner keep one).
pub(crate) fn shield_for<'a>(
    slot: &'a mut Option<panelshield_repair::Shield>,
    panel: &panelshield_ir::Panel,
) -> Result<&'a mut panelshield_repair::Shield, panelshield_repair::PlannerError> {
    let stale = slot
        .as_ref()
        .is_none_or(|s| s.panel().source_hash() != panel.source_hash());
    if stale {
        *slot = Some(
            panelshield_repair::Shield::new(panel.clone())
                .map_err(|d| panelshield_repair::PlannerError::Config(d.to_string()))?,
        );
    }
    slot.as_mut()
        .ok_or_else(|| panelshield_repair::PlannerError::Config("no shield".into()))
}
