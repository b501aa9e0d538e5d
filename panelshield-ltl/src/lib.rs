//! LTL on finite traces for PanelShield (in progress: issue 3).
#![deny(missing_docs)]
