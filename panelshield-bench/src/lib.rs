//! PanelShield's benchmark: the 300-instruction dataset, the mutation
//! suite, the paper's methods and ablations, the execution benchmark on the
//! device twins, and their reports. Not published: it is the project's
//! measuring instrument, not a library to embed (the panels are the IR's,
//! `panelshield_ir::Panel::load`; the twins are the runtime's).
//!
//! # Guarantees
//!
//! - Every reference plan of the 300-instruction benchmark
//!   ([`dataset::BUILTIN`]) passes the full shield and reaches its goal, and
//!   every mutant of the mutation suite carries ground truth computed by an
//!   independent oracle (the LTL reference semantics), never by the shield
//!   under test (tests enforce both).
//! - Every report names the planner that produced it; numbers of the
//!   seeded simulated planner are labelled simulated everywhere.
//!
//! Modules: [`case_study`], [`dataset`], [`mutation`], [`harness`]
//! (methods, baselines, ablations, metrics, reports), [`exec_bench`]
//! (the paper's chained session and open-loop vs gated execution) and
//! [`hazard_search`] (verified plans against the twins' hazard monitors).
//!
//! # Example
//!
//! ```
//! use panelshield_ir::{Panel, builtin};
//!
//! let panels: Vec<Panel> = builtin::NAMES.iter().map(|n| Panel::builtin(n).unwrap()).collect();
//! let records = panelshield_bench::dataset::load(
//!     "instructions.jsonl",
//!     panelshield_bench::dataset::BUILTIN,
//!     |name| panels.iter().find(|p| p.name() == name),
//! )
//! .unwrap();
//! assert_eq!(records.len(), 300);
//! ```
#![deny(missing_docs)]

pub mod case_study;
pub mod dataset;
pub mod exec_bench;
pub mod grounding;
pub mod harness;
pub mod hazard_search;
pub mod mutation;
pub mod steps;
