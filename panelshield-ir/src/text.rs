//! Printing names that came from input: the one escaping rule, which lives
//! in `panelshield-tri` ([`panelshield_tri::text`]) so that the LTL crate
//! prints a trace's names through it too. Every place that prints a name
//! from a spec, plan, snapshot or trace goes through [`escape`].

pub use panelshield_tri::text::{escape, is_printable, needs_escape};
