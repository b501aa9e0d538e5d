//! PanelShield: a plan verifier for robots that operate industrial control
//! panels. This facade re-exports the workspace crates, and [`prelude`]
//! has what an integrator uses most in one import.
//!
//! ```
//! use panelshield::prelude::*;
//!
//! let panel = Panel::builtin("vfd").unwrap();
//! let snapshot = panel.snapshot("cold_start").unwrap().clone();
//! let mut shield = Shield::new(panel).unwrap();
//! let checked = shield
//!     .check(&Plan::new(vec![Step::press("start_button")]), &snapshot)
//!     .unwrap();
//! // Starting from a cold start without power is refused, with Ω.
//! assert!(!checked.is_safe());
//! assert!(checked.counterexample().is_some());
//! ```
//!
//! Features: `default-features = false` is the verifier alone; `openai`
//! (the OpenAI-compatible planner), `reach` (the UR3 robot stage,
//! `panelshield::robot`), `runtime` (the gate, `panelshield::runtime`),
//! `twin` (device twins for simulations) and `cli` (the binary and
//! `panelshield::bench`; the default, with all of the others).
#![deny(missing_docs)]

/// The repair crate's prelude (plus the UR arm types with `reach`): `use
/// panelshield::prelude::*;`.
pub mod prelude {
    pub use panelshield_planner::{ScriptedPlanner, SymbolicPlanner};
    pub use panelshield_repair::prelude::*;
    #[cfg(feature = "reach")]
    pub use panelshield_robot::{Arm, ArmModel};
}

#[cfg(feature = "cli")]
pub use panelshield_bench as bench;
pub use panelshield_fsm as fsm;
pub use panelshield_ir as ir;
pub use panelshield_ltl as ltl;
pub use panelshield_planner as planner;
pub use panelshield_repair as repair;
#[cfg(feature = "reach")]
pub use panelshield_robot as robot;
#[cfg(feature = "runtime")]
pub use panelshield_runtime as runtime;
