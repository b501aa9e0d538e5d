//! The PanelShield shield and repair loop (in progress: issue 5).
//!
//! Today this crate holds the planner interface ([`planner`]); the shield,
//! counterexamples, edit synthesis and the loop land with issue 5.
#![deny(missing_docs)]

pub mod edit;
pub mod evidence;
pub mod openai;
pub mod planner;
pub mod scripted;
