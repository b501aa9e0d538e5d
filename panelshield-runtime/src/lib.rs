//! The PanelShield runtime: executing verified plans on a device under a
//! gate that re-observes the panel before every step.
//!
//! # Guarantees
//!
//! - **Only verified plans run.** Every plan the executor actuates is a
//!   [`VerifiedPlan`](panelshield_repair::VerifiedPlan) that the repair
//!   loop's freshly compiled shield passed from the snapshot the gate
//!   *observed*, not the one declared; a given plan is a proposal like any
//!   other.
//! - **Confirmed beliefs, no actuation on doubt.** A step is actuated only
//!   when the confirmed pre-state agrees with the verified run's prediction
//!   and the shield, extended from the observed history, accepts it; an
//!   unknown state is re-observed within a bound, then held.
//! - **Stop and replan on deviation, with the caller's planner.** A
//!   confirmed disagreement stops actuation; the executor replans from the
//!   observed snapshot through the repair loop with the [`Planner`]
//!   the caller gave ([`execute`]), at most a bounded number of times.
//! - **Everything recorded, replayable.** Reads, decisions and actuations
//!   go into an [`ExecRecord`]; [`replay`] reproduces its decisions.
//!
//! [`Planner`]: panelshield_repair::Planner
//!
//! With the feature `twin`: device twins of the built-in panels
//! (hand-written from the clauses, not from the spec's Trans), the
//! perception model (misreads, low confidence, missing readings), and
//! judging a record on a twin's ground truth ([`truth`]) — code for
//! simulations, not for a production path.
//!
//! # Example
//!
//! A device integration implements [`Device`]; this one follows the
//! panel's own model (a dry run), so the gate sees what it predicts.
//!
//! ```
//! use panelshield_ir::{Model, Panel, Snapshot, Step, Value};
//! use panelshield_planner::SymbolicPlanner;
//! use panelshield_repair::Shield;
//! use panelshield_runtime::{Device, DeviceError, ExecTask, GateConfig, execute};
//!
//! struct DryRun { model: Model, state: Vec<Value>, t: f64 }
//!
//! impl Device for DryRun {
//!     fn observe(&mut self) -> Result<Snapshot, DeviceError> {
//!         Ok(self.model.shown_snapshot(&self.state))
//!     }
//!     fn actuate(&mut self, step: &Step) -> Result<(), DeviceError> {
//!         let rs = self.model.resolve_step(step)?;
//!         self.state = self.model.trans(&self.state, &rs);
//!         self.t += 1.0;
//!         Ok(())
//!     }
//!     fn wait(&mut self, seconds: f64) { self.t += seconds; }
//!     fn now(&self) -> f64 { self.t }
//! }
//!
//! let panel = Panel::builtin("vfd").expect("a built-in panel");
//! let start = panel.snapshot("cold_start").expect("snapshot");
//! let (state, _) = panel.model.abstract_snapshot(start)?;
//! let mut device = DryRun { model: panel.model.clone(), state, t: 0.0 };
//! let mut shield = Shield::new(panel).expect("the built-in rules compile");
//! let task = ExecTask { instruction: "turn on main power".into(), goal: None, plan: None };
//! let mut planner = SymbolicPlanner::new();
//! let record = execute(&mut shield, &mut device, &mut planner, &task, &GateConfig::default())?;
//! assert!(record.reached());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(missing_docs)]

pub mod exec;
#[cfg(feature = "twin")]
pub mod perception;
#[cfg(feature = "twin")]
pub mod truth;
#[cfg(feature = "twin")]
pub mod twin;

pub use exec::{
    ActionTaken, Decision, Device, DeviceError, ExecError, ExecOutcome, ExecRecord, ExecTask,
    GateConfig, GateVerdict, Hazard, Read, ReplayDevice, abstract_exact, execute, replay,
    same_decisions,
};
