//! PanelShield: a plan verifier for robots that operate industrial control
//! panels. This facade re-exports the workspace crates.
#![deny(missing_docs)]

pub use panelshield_bench as bench;
pub use panelshield_fsm as fsm;
pub use panelshield_ir as ir;
pub use panelshield_ltl as ltl;
pub use panelshield_repair as repair;
pub use panelshield_robot as robot;
