//! PanelShield's panel families and benchmark.
//!
//! # Guarantees
//!
//! - Every built-in panel spec is compiled into the binary and loads without
//!   a diagnostic (a test enforces it), so `--panel vfd` works anywhere.
//! - A panel given by path is validated exactly like a built-in one; errors
//!   name the file, line and column.
//!
//! This crate will also hold the 300-instruction benchmark, baselines,
//! metrics and reports (issue 7); today it holds the panel registry.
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
pub mod mutation;
pub mod panels;
