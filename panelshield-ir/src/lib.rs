//! The PanelShield intermediate representation: what a plan *means*.
//!
//! # Guarantees
//!
//! - A panel spec is validated once, completely, when it is loaded: every
//!   name a rule, action, guard or snapshot mentions exists and has the
//!   right type, and every finding of a file is reported together with file,
//!   line and column ([`Panel::from_toml`]).
//! - `Trans` is total and deterministic on the steps it accepts: a step the
//!   model has no semantics for is an error ([`Model::resolve_step`]), never a
//!   silent no-op, and every action ends in a default case.
//! - Ambiguity is never laundered into certainty: a missing, unreadable,
//!   low-confidence or out-of-band observation makes its variable `Unknown`
//!   ([`Model::abstract_snapshot`]); propositions over it evaluate to
//!   [`Tri::Unknown`] (Kleene logic), and a guard that is unknown makes every
//!   variable the possible outcomes disagree on `Unknown`.
//! - A run of T steps has exactly T + 1 states ([`Run`]).
//!
//! The verdicts built on this are sound *relative to the device model*: the
//! spec's `Trans` is assumed to describe the panel, and `Abs` to describe what
//! perception reports. Continuous dynamics and perception errors beyond the
//! reported confidence are outside what the run certifies.
//!
//! # Example
//!
//! ```
//! use panelshield_ir::{Panel, Plan, Snapshot, Step, Tri};
//!
//! let spec = r#"
//! [panel]
//! name = "lamp"
//! title = "A lamp with a switch"
//! confidence_threshold = 0.9
//!
//! [[clause]]
//! id = "L-1"
//! document = "lamp manual"
//! section = "1"
//! text = "Switch the lamp on only when power is present."
//!
//! [[variable]]
//! name = "power"
//! type = "bool"
//! role = "permissive"
//!
//! [[variable]]
//! name = "lit"
//! type = "bool"
//! role = "lamp"
//!
//! [[control]]
//! id = "on_button"
//! kind = "button"
//!
//! [[action]]
//! primitive = "control_trigger"
//! control = "on_button"
//! arg = "press"
//! cases = [ { when = "power", set = { lit = true } }, { set = {} } ]
//!
//! [[rule]]
//! id = "R-1"
//! formula = "G(lit -> power)"
//! clauses = ["L-1"]
//! explain = "the lamp is lit only with power"
//! "#;
//! let panel = Panel::from_toml("lamp.toml", spec).unwrap();
//! let model = &panel.model;
//! let z = Snapshot::from_json(r#"{"bits": {"power": true, "lit": false}}"#).unwrap();
//! let (s0, ambiguous) = model.abstract_snapshot(&z).unwrap();
//! assert!(ambiguous.is_empty());
//! let plan = Plan::new(vec![Step::ControlTrigger {
//!     control: "on_button".into(),
//!     action: panelshield_ir::TriggerAction::Press,
//! }]);
//! let run = model.simulate(&s0, &plan).unwrap();
//! assert_eq!(run.num_states(), 2);
//! let lit = panel.parse_prop("lit").unwrap();
//! assert_eq!(model.eval_in_run(&lit, &run, 0), Tri::False);
//! assert_eq!(model.eval_in_run(&lit, &run, 1), Tri::True);
//! ```
#![deny(missing_docs)]

pub mod build;
pub mod builtin;
pub mod diag;
pub mod ids;
pub mod json;
pub mod lexicon;
pub mod model;
pub mod plan;
pub mod plan_schema;
pub mod prop;
pub mod rand;
pub mod run;
pub mod spec;
pub mod state;
pub mod text;

pub use build::{Section, SnapshotBuildError, SnapshotBuildErrors, SnapshotBuilder};
pub use builtin::LoadError;
pub use diag::{Diagnostic, Diagnostics, SourceFile};
pub use ids::{ActionId, ControlId, DerivedId, Fnv, FnvMap, SymbolId, VarId};
pub use json::JsonError;
pub use model::{
    Action, AtomError, Band, Case, Clause, Control, ControlKind, Effect, Model, Observe, PlanError,
    PlanErrors, ResolvedStep, Role, SnapshotErrors, StepError, VarType, Variable,
};
/// Kleene three-valued truth (the `panelshield-tri` crate; the IR and the
/// LTL crate share this one type).
pub use panelshield_tri::Tri;
#[cfg(feature = "schemars")]
pub use plan::plan_json_schema;
pub use plan::{
    ArgRef, MAX_PLAN_STEPS, MAX_WAIT_S, Plan, PlanParseError, PrimitiveKind, Step, TriggerAction,
};
pub use prop::{
    Atom, CmpOp, Literal, MAX_PROP_DEPTH, Prop, PropAst, PropError, RawAtom, StepArg, StepFacts,
    parse_prop,
};
pub use run::Run;
pub use spec::{
    Draft, GoalError, Panel, PropCompileError, ReservedSection, RuleSpec, SectionError, Task,
    TaskMatch, compile_prop,
};
pub use state::{Ambiguity, AmbiguityReason, Observation, ObservedValue, Snapshot, Value};
