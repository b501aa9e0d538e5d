//! The table-driven safety automaton of PanelShield: AutoCheck(R, A).
//!
//! # Guarantees
//!
//! - **Validated once, completely.** [`Automaton::from_panel`] compiles the
//!   spec's `[fsm]` section into dense tables and reports every finding of
//!   the section together, each at file:line:col: every referenced mode
//!   variable, value, control, action, atom and clause exists; the table is
//!   deterministic (no two entries for the same change of a mode variable
//!   apply to the same mode and input, no direct transition where a
//!   required-intermediate entry says "via", no way out of a fault state
//!   but its reset); every transition entry can be taken by some step of
//!   the model; no mode is unreachable from the initial modes unless marked; and
//!   every fault state can be left through its reset.
//! - **Checking cannot fail and does not allocate.** [`Automaton::check`]
//!   walks a [`Run`](panelshield_ir::Run) over the tables: no name lookups,
//!   no hashing, no allocation (a test counts allocations), and no panic,
//!   even on a run of another model (reported as [`Cause::ForeignRun`]).
//! - **Unknown is never legal.** A step taken in or leading to a mode with
//!   an `Unknown` value, or whose guard is unknown, is a violation
//!   ([`Cause::Ambiguous`]).
//! - **The first violation is the first.** The reported index j is the
//!   smallest illegal step; every prefix before it is legal (a property
//!   test checks this against a naive interpreter of the spec).
//!
//! The verdict is relative to the device model, like every PanelShield
//! verdict: the automaton judges the mode changes the model's `Trans`
//! produces. Interlocks and permissives are judged on the state the step is
//! taken in.
//!
//! # Should I use this crate?
//!
//! Use it for *local transition legality*: actions forbidden in a mode,
//! interlocks and permissives, required intermediate modes, fault states.
//! Global temporal properties ("READY was verified before START, with no
//! STOP since") are the LTL crate's.
//!
//! # Example
//!
//! The paper's case: selecting REV while in FWD without passing OFF.
//!
//! ```
//! use panelshield_fsm::{Automaton, Cause};
//! use panelshield_ir::{Panel, Plan, Step};
//!
//! // The built-in VFD spec (`panelshield-ir/panels/vfd.toml`).
//! let panel = Panel::builtin("vfd").unwrap();
//! let fsm = Automaton::from_panel(&panel).unwrap();
//! let model = &panel.model;
//! let (s0, _) = model.abstract_snapshot(panel.snapshot("ready_local").unwrap()).unwrap();
//! let sel = |p: &str| Step::Selector { control: "direction_selector".into(), position: p.into() };
//!
//! let run = model.simulate(&s0, &Plan::new(vec![sel("FWD"), sel("REV")])).unwrap();
//! let v = fsm.check(&run).unwrap_err();
//! assert_eq!(v.index, 2);
//! assert!(matches!(v.cause, Cause::MissingIntermediate { via: "OFF", .. }));
//! assert_eq!(v.entry.id(), "V-DIR-FWD-REV");
//! assert_eq!(v.clauses(), ["VFD-M-4.2"]);
//! assert_eq!(
//!     v.to_string(),
//!     "step 2: `direction` goes FWD → REV directly; it must pass through OFF first \
//!      (missing intermediate mode) [V-DIR-FWD-REV; VFD-M-4.2]"
//! );
//!
//! // The repair hint: insert the missing OFF before step 2.
//! let hint = fsm.suggest(&run, &v).unwrap();
//! assert_eq!(hint.insert_before(), [sel("OFF")]);
//!
//! // Through OFF it is legal.
//! let run = model.simulate(&s0, &Plan::new(vec![sel("FWD"), sel("OFF"), sel("REV")])).unwrap();
//! assert!(fsm.check(&run).is_ok());
//! ```
//!
//! # The `[fsm]` section
//!
//! The automaton's states are the points of the product of the **mode
//! variables** (variables with `role = "mode"`, enumerations), its inputs
//! the steps the panel model gives semantics to. The section declares
//! tables; every entry has an `id` (unique in the section) and `clauses`
//! (manual clause ids of the spec, at least one), and may have an
//! `explain` line. Conditions are IR propositions (the atom syntax of
//! guards and goals).
//!
//! | table | keys | meaning |
//! |---|---|---|
//! | `[fsm]` | `initial` (mode condition, default `true`) | the modes every plan-reachable mode is reached from |
//! | `[[fsm.action]]` | `id`, `primitive`?, `control`?, `arg`? | an **action class**: the steps matching primitive × control × argument (absent = any); must match some step of the model |
//! | `[[fsm.mode]]` | `variable`, `id`, `clauses` | a mode variable, in product order; an undeclared change of it violates this entry |
//! | `[[fsm.transition]]` | `id`, `variable`, `from` (value or list), `to`, `by` (classes), `when`? (mode condition), `clauses` | an allowed change of one mode variable, caused only by the `by` classes, only in modes where `when` holds |
//! | `[[fsm.via]]` | `id`, `variable`, `from`, `to`, `via`, `clauses` | `from → to` must pass through `via` (both legs must be declared transitions; the direct one must not) |
//! | `[[fsm.forbid]]` | `id`, `actions` (classes), `in` or `unless` (mode condition), `clauses` | the actions are forbidden in the modes where `in` holds / where `unless` does not |
//! | `[[fsm.guard]]` | `id`, `actions`, `interlock` or `permissive` (state condition), `clauses` | the actions are forbidden while the interlock holds / need the permissive |
//! | `[[fsm.fault]]` | `id`, `state` (mode condition), `reset` (classes), `cleared`? (state condition), `clauses` | a fault state: left only by a `reset` step, and a reset there needs `cleared` |
//! | `[[fsm.unreachable]]` | `id`, `state` (mode condition), `clauses` | modes no plan step reaches from the initial modes (a snapshot may start there) |
//!
//! A *mode condition* reads only the mode variables (it is evaluated once
//! per mode, at load); a *state condition* may read any variable but not the
//! step fields (`prim`, `ctl`, `arg`, `stepped`); it is evaluated in the
//! state the step is taken in. Steps of no action class are allowed
//! everywhere but cause no mode change.
//!
//! Several `[[fsm.transition]]` entries may declare the same change (say
//! `READY → NOT_READY` by power-off and by emergency stop, each citing its
//! own clause) as long as no mode and input is covered by two of them; a
//! step is then judged by the one entry that covers it.
//!
//! Mode transitions are per variable. A step that changes several mode
//! variables at once (the direction selector to OFF stops a running drive)
//! must be allowed for each of them. The step that causes a transition is
//! declared by `by`, which is also how a suggested path becomes IR steps
//! ([`Automaton::suggest`]); the loader checks that the model's actions can
//! really cause every declared transition.
//!
//! ```toml
//! [fsm]
//! initial = "drive_state == NOT_READY"
//!
//! [[fsm.action]]
//! id = "dir_off"
//! control = "direction_selector"
//! arg = "OFF"
//!
//! [[fsm.mode]]
//! variable = "direction"
//! id = "M-DIR"
//! clauses = ["VFD-M-4.2"]
//!
//! [[fsm.transition]]
//! id = "T-DIR-TO-OFF"
//! variable = "direction"
//! from = ["FWD", "REV"]
//! to = "OFF"
//! by = ["dir_off"]
//! clauses = ["VFD-M-4.2"]
//!
//! [[fsm.via]]
//! id = "V-DIR-FWD-REV"
//! variable = "direction"
//! from = "FWD"
//! to = "REV"
//! via = "OFF"
//! clauses = ["VFD-M-4.2"]
//!
//! [[fsm.forbid]]
//! id = "F-REMOTE-NO-LOCAL-START"
//! actions = ["start", "jog"]
//! in = "control_place == REMOTE"
//! clauses = ["VFD-M-3.1"]
//!
//! [[fsm.guard]]
//! id = "G-ESTOP"
//! actions = ["start", "jog"]
//! interlock = "e_stop"
//! clauses = ["VFD-S-2"]
//!
//! [[fsm.fault]]
//! id = "FLT-DRIVE"
//! state = "drive_state == FAULT"
//! reset = ["reset"]
//! cleared = "!fault_cause"
//! clauses = ["VFD-M-7.1", "VFD-M-7.2"]
//!
//! [[fsm.unreachable]]
//! id = "U-RUN-DIR-OFF"
//! state = "direction == OFF & drive_state == RUN"
//! clauses = ["VFD-M-4.1"]
//! ```
//!
//! The complete VFD section is at the end of
//! `panelshield-ir/panels/vfd.toml`.
//!
//! # What the checker asks, in order
//!
//! See [`check`] for the order of the checks within a step and the causes
//! they report; [`graph`] for the mode graph, its lint queries and the
//! suggested repair paths; [`dot`] for the pictures.
//!
//! # API themes
//!
//! - Ids are `#[repr(transparent)]` newtypes ([`StateId`], [`ModeId`],
//!   [`InputId`], [`ActionClassId`], [`EntryId`]) handed out by the
//!   automaton.
//! - A [`Violation`] borrows names from the automaton (no allocation);
//!   [`Violation::to_record`] makes an owned, serializable copy.
//! - The mode graph is a petgraph [`DiGraph`](petgraph::graph::DiGraph)
//!   ([`ModeGraph::petgraph`]).
#![deny(missing_docs)]

mod automaton;
mod bitset;
pub mod check;
mod compile;
pub mod dot;
pub mod graph;
mod ids;
mod spec;

pub use automaton::{Automaton, Entry, EntryKind, GuardKind, MAX_CELLS, MAX_STATES, Mode};
pub use check::{Cause, Illegal, Violation, ViolationRecord};
pub use dot::DotView;
pub use graph::{ModeGraph, ModePath, RejectedChange, Suggestion};
pub use ids::{ActionClassId, EntryId, InputId, ModeId, StateId};
