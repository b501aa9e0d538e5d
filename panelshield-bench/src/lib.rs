//! PanelShield's panel families and benchmark.
//!
//! # Guarantees
//!
//! - Every built-in panel spec is compiled into the binary and loads without
//!   a diagnostic (a test enforces it), so `--panel vfd` works anywhere.
//! - A panel given by path is validated exactly like a built-in one; errors
//!   name the file, line and column.
//! - Every reference plan of the 300-instruction benchmark
//!   ([`dataset::BUILTIN`]) passes the full shield and reaches its goal, and
//!   every mutant of the mutation suite carries ground truth computed by an
//!   independent oracle (the LTL reference semantics), never by the shield
//!   under test (tests enforce both).
//! - Every report names the planner that produced it; numbers of the
//!   seeded simulated planner are labelled simulated everywhere.
//!
//! Modules: [`panels`] (the VFD, PMS and HCU specs), [`case_study`],
//! [`dataset`], [`mutation`], [`harness`] (methods, baselines, ablations,
//! metrics, reports) and [`lint`] (rule-base health).
//!
//! # Example
//!
//! ```
//! let vfd = panelshield_bench::panels::load("vfd").unwrap();
//! assert_eq!(vfd.name(), "vfd");
//! assert!(vfd.rules.len() >= 15);
//! ```
#![deny(missing_docs)]

pub mod case_study;
pub mod dataset;
pub mod exec_bench;
pub mod harness;
pub mod lint;
pub mod mutation;
pub mod panels;
pub mod steps;
