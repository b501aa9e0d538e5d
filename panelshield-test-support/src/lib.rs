//! Helpers the workspace's test suites share (not published):
//!
//! - [`scaled`]: property tests that run an exact fraction of
//!   `PROPTEST_CASES` (the `proptest!` macro would replace any count by
//!   the variable);
//! - [`cli`]: running a command-line binary with arguments, optional
//!   standard input and working directory, and capturing its output;
//! - [`specs`]: generated panel specs for tests of scale;
//! - [`http`]: a minimal HTTP/1.1 server on 127.0.0.1 for client tests;
//! - [`schema`]: a validator for the JSON Schema subset of the panel plan
//!   schemas;
//! - `soundness` (feature `shield`): the shield's differential soundness
//!   check, a random panel, plan and snapshot from bytes against a naive
//!   reference, shared by the repair crate's property test and the
//!   `shield_soundness` fuzz target;
//! - `urscript` (feature `robot`): the structure every generated URScript
//!   program must have.
//!
//! ```
//! use panelshield_test_support::scaled;
//!
//! assert!(scaled::scaled(1, 4, 3) >= 3);
//! ```

#![deny(missing_docs)]

pub mod cli;
pub mod http;
pub mod scaled;
pub mod schema;
#[cfg(feature = "shield")]
pub mod soundness;
pub mod specs;
#[cfg(feature = "robot")]
pub mod urscript;
