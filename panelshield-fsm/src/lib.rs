//! The table-driven safety automaton of PanelShield (in progress: issue 4).
#![deny(missing_docs)]
