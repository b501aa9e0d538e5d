//! The PanelShield shield and repair loop (work in progress: see issue 5).
//! It will combine the LTL and FSM checkers into one verifier, build
//! counterexamples and drive planners through generate, verify, repair.
#![deny(missing_docs)]
