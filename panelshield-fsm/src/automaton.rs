//! The compiled automaton: dense tables and the accessors over them.
//!
//! # Table layout
//!
//! - **Modes** are the points of the product of the mode variables' value
//!   sets, numbered mixed-radix with the first `[[fsm.mode]]` variable most
//!   significant. `state_values[s * n_modes + k]` is the value index of mode
//!   variable `k` in state `s`, so decoding a state is one load.
//! - **Inputs** are the letters of the alphabet: one per IR action, and for
//!   an action without a fixed argument that takes a named one (a selector
//!   moved to "its argument"), one per position or verb. `slots[action]`
//!   maps a resolved step to its input in one or two loads.
//! - **Transitions** are per mode variable: `cells[from * d + to]` says
//!   whether `from → to` is declared (and by which entry), must pass through
//!   an intermediate value, or is undeclared.
//! - **Forbid and guard entries** are listed per input (`forbid_index`,
//!   `guard_index`, compressed rows), each forbid entry with the bit set of
//!   the modes it forbids its inputs in; the dense `first_forbid[s * n + i]`
//!   says where in input `i`'s row the first entry forbidding it in mode `s`
//!   is, so an allowed input costs one load.
//! - **Fault entries** carry the bit set of their modes and of their reset
//!   inputs.
//!
//! Every table is filled and validated by [`crate::compile`]; the check
//! path only reads them, with `get`, so it cannot index out of bounds.

use std::fmt;

use panelshield_ir::{
    ActionId, Atom, ControlId, Diagnostics, Panel, PrimitiveKind, Prop, ResolvedStep, StepArg,
    StepFacts, SymbolId, Tri, Value, VarId,
};
use serde::Serialize;

use crate::bitset::BitSet;
use crate::graph::ModeGraph;
use crate::ids::{ActionClassId, EntryId, InputId, ModeId, StateId};

/// The largest mode product an automaton may have.
pub const MAX_STATES: usize = 4096;

/// The largest number of (mode, input) cells an automaton may have.
pub const MAX_CELLS: usize = 1 << 20;

/// What kind of table an entry belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum EntryKind {
    /// `[[fsm.mode]]`: a mode variable; violated by an undeclared change or
    /// an unknown value.
    Mode,
    /// `[[fsm.transition]]`: an allowed change of one mode variable.
    Transition,
    /// `[[fsm.via]]`: a change that must pass through an intermediate value.
    Via,
    /// `[[fsm.forbid]]`: actions forbidden in some modes.
    Forbid,
    /// `[[fsm.guard]]`: an interlock or permissive on some actions.
    Guard,
    /// `[[fsm.fault]]`: a fault/trip state and how it may be left.
    Fault,
    /// `[[fsm.unreachable]]`: modes marked unreachable by plan steps.
    Unreachable,
    /// Built into the checker (the run is not of this panel's model).
    Builtin,
}

impl EntryKind {
    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            EntryKind::Mode => "mode",
            EntryKind::Transition => "transition",
            EntryKind::Via => "via",
            EntryKind::Forbid => "forbid",
            EntryKind::Guard => "guard",
            EntryKind::Fault => "fault",
            EntryKind::Unreachable => "unreachable",
            EntryKind::Builtin => "builtin",
        }
    }
}

/// A table entry: its id, the clauses it cites, and where it is written.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Entry {
    pub(crate) id: String,
    pub(crate) kind: EntryKind,
    pub(crate) clauses: Vec<String>,
    pub(crate) explain: String,
    pub(crate) line: usize,
    pub(crate) column: usize,
}

impl Entry {
    /// The entry id (`T-DIR-OFF-REV`).
    pub fn id(&self) -> &str {
        &self.id
    }
    /// Its table.
    pub fn kind(&self) -> EntryKind {
        self.kind
    }
    /// The manual clauses it cites (ids; the text is `model.clause(id)`).
    pub fn clauses(&self) -> &[String] {
        &self.clauses
    }
    /// The one-line explanation, possibly empty.
    pub fn explain(&self) -> &str {
        &self.explain
    }
    /// 1-based line and column of the entry in the spec (0, 0 for built-in
    /// entries).
    pub fn location(&self) -> (usize, usize) {
        (self.line, self.column)
    }
}

/// A mode variable of the automaton.
#[derive(Clone, Debug)]
pub(crate) struct ModeVar {
    pub(crate) var: VarId,
    pub(crate) name: String,
    pub(crate) values: Vec<String>,
    pub(crate) stride: usize,
    pub(crate) entry: EntryId,
    /// `cells[from * values.len() + to]`.
    pub(crate) cells: Vec<Cell>,
    /// The declarations `Cell::Declared` points to.
    pub(crate) decls: Vec<Decl>,
}

/// The transition entries that declare one change `from → to` of a
/// variable (their `(mode, input)` coverage is disjoint), and the union of
/// their `by` classes as text.
#[derive(Clone, Debug)]
pub(crate) struct Decl {
    pub(crate) items: Vec<u32>,
    pub(crate) by_text: String,
}

/// What the transition table says about `from → to` of one variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Cell {
    Undeclared,
    /// Index into the variable's `decls`.
    Declared(u32),
    Via(u32),
}

/// How a step maps to an input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Slot {
    /// The action takes no choice of named argument: one input.
    Fixed(InputId),
    /// The input depends on the step's named argument:
    /// `sym_inputs[base + symbol]`.
    BySym(usize),
}

/// A letter of the input alphabet.
#[derive(Clone, Debug)]
pub(crate) struct Input {
    pub(crate) action: ActionId,
    pub(crate) kind: PrimitiveKind,
    pub(crate) control: Option<ControlId>,
    pub(crate) arg: Option<SymbolId>,
    /// The facts the model's case guards see for this input; a numeric
    /// parameter is NaN, which every numeric comparison treats as unknown.
    pub(crate) facts: StepFacts,
    pub(crate) name: String,
    pub(crate) step: Option<panelshield_ir::Step>,
}

#[derive(Clone, Debug)]
pub(crate) struct ActionClass {
    pub(crate) id: String,
    pub(crate) inputs: BitSet,
}

#[derive(Clone, Debug)]
pub(crate) struct Transition {
    pub(crate) entry: EntryId,
    pub(crate) mode: ModeId,
    pub(crate) from: Vec<u16>,
    pub(crate) to: u16,
    pub(crate) by: BitSet,
    pub(crate) by_text: String,
    pub(crate) when: Option<(BitSet, String)>,
}

#[derive(Clone, Debug)]
pub(crate) struct Via {
    pub(crate) entry: EntryId,
    pub(crate) via: u16,
}

#[derive(Clone, Debug)]
pub(crate) struct Forbid {
    pub(crate) entry: EntryId,
    pub(crate) classes: Vec<ActionClassId>,
    pub(crate) states: BitSet,
    /// The condition as written, `in X` or `unless X`.
    pub(crate) text: String,
}

/// Whether a guard blocks while its proposition holds or until it holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GuardKind {
    /// The actions are forbidden while the proposition holds.
    Interlock,
    /// The actions need the proposition to hold.
    Permissive,
}

/// A compiled state proposition with its text and the variables it reads.
#[derive(Clone, Debug)]
pub(crate) struct Cond {
    pub(crate) prop: Prop,
    pub(crate) text: String,
    pub(crate) vars: Vec<VarId>,
    /// The proposition as one literal, when it is one (after expanding
    /// derived atoms): evaluated inline on the hot path.
    pub(crate) literal: Option<Literal>,
}

/// A proposition that is a single (possibly negated) boolean or
/// enumeration literal. Its truth is exactly [`Prop::eval`]'s.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Literal {
    /// `var` is the boolean `value` (a negation flips `value`).
    Bool { var: VarId, value: bool },
    /// `var == value` (`!=` when `negate`).
    Enum {
        var: VarId,
        value: u16,
        negate: bool,
    },
}

impl Cond {
    pub(crate) fn new(prop: Prop, text: String, derived: &[Prop]) -> Cond {
        let mut vars = Vec::new();
        prop.vars(derived, &mut vars);
        let literal = literal_of(&prop, derived, false, 0);
        Cond {
            prop,
            text,
            vars,
            literal,
        }
    }

    /// Kleene truth in `state` (a state proposition reads no step).
    #[inline]
    pub(crate) fn eval(&self, state: &[Value], derived: &[Prop]) -> Tri {
        match self.literal {
            Some(Literal::Bool { var, value }) => match state.get(var.index()) {
                Some(Value::Bool(b)) => Tri::from(*b == value),
                _ => Tri::Unknown,
            },
            Some(Literal::Enum { var, value, negate }) => match state.get(var.index()) {
                Some(Value::Enum(v)) => Tri::from((*v == value) != negate),
                _ => Tri::Unknown,
            },
            None => self.prop.eval(state, None, derived),
        }
    }
}

fn literal_of(p: &Prop, derived: &[Prop], neg: bool, depth: usize) -> Option<Literal> {
    if depth > 64 {
        return None;
    }
    match p {
        Prop::Not(q) => literal_of(q, derived, !neg, depth + 1),
        Prop::Atom(Atom::Bool { var, value }) => Some(Literal::Bool {
            var: *var,
            value: *value != neg,
        }),
        Prop::Atom(Atom::EnumIs { var, value, negate }) => Some(Literal::Enum {
            var: *var,
            value: *value,
            negate: *negate != neg,
        }),
        Prop::Atom(Atom::Derived(d)) => {
            literal_of(derived.get(d.index())?, derived, neg, depth + 1)
        }
        Prop::And(ps) | Prop::Or(ps) if ps.len() == 1 => {
            literal_of(ps.first()?, derived, neg, depth + 1)
        }
        _ => None,
    }
}

#[derive(Clone, Debug)]
pub(crate) struct Guard {
    pub(crate) entry: EntryId,
    pub(crate) classes: Vec<ActionClassId>,
    pub(crate) kind: GuardKind,
    pub(crate) cond: Cond,
}

#[derive(Clone, Debug)]
pub(crate) struct Fault {
    pub(crate) entry: EntryId,
    pub(crate) states: BitSet,
    pub(crate) state_text: String,
    pub(crate) reset: BitSet,
    pub(crate) reset_text: String,
    pub(crate) cleared: Option<Cond>,
}

#[derive(Clone, Debug)]
pub(crate) struct Unreachable {
    pub(crate) entry: EntryId,
    pub(crate) states: BitSet,
}

/// Rows of indices, one row per input.
#[derive(Clone, Debug, Default)]
pub(crate) struct Rows {
    pub(crate) start: Vec<usize>,
    pub(crate) items: Vec<u32>,
}

impl Rows {
    pub(crate) fn build(n: usize, mut member: impl FnMut(usize) -> Vec<u32>) -> Rows {
        let mut r = Rows {
            start: Vec::with_capacity(n + 1),
            items: Vec::new(),
        };
        for i in 0..n {
            r.start.push(r.items.len());
            r.items.extend(member(i));
        }
        r.start.push(r.items.len());
        r
    }

    #[inline]
    pub(crate) fn row(&self, i: usize) -> &[u32] {
        match (self.start.get(i), self.start.get(i + 1)) {
            (Some(&a), Some(&b)) => self.items.get(a..b).unwrap_or(&[]),
            _ => &[],
        }
    }
}

/// The safety automaton A of one panel, compiled from its `[fsm]` section.
///
/// Build it once with [`Automaton::from_panel`]; then [`Automaton::check`]
/// runs over dense tables without allocating.
#[derive(Clone, Debug)]
pub struct Automaton {
    pub(crate) panel: String,
    pub(crate) n_vars: usize,
    pub(crate) derived: Vec<Prop>,
    pub(crate) var_names: Vec<String>,
    pub(crate) modes: Vec<ModeVar>,
    /// Per mode variable: (variable index, number of values, stride); the
    /// compact copy of `modes` that decoding a state reads.
    pub(crate) radix: Vec<(usize, u16, usize)>,
    pub(crate) n_states: usize,
    pub(crate) state_values: Vec<u16>,
    pub(crate) inputs: Vec<Input>,
    pub(crate) slots: Vec<Slot>,
    pub(crate) sym_inputs: Vec<u32>,
    pub(crate) n_sym: usize,
    pub(crate) classes: Vec<ActionClass>,
    pub(crate) entries: Vec<Entry>,
    pub(crate) transitions: Vec<Transition>,
    pub(crate) vias: Vec<Via>,
    pub(crate) forbids: Vec<Forbid>,
    pub(crate) guards: Vec<Guard>,
    pub(crate) faults: Vec<Fault>,
    pub(crate) unreachable: Vec<Unreachable>,
    pub(crate) forbid_index: Rows,
    /// `first_forbid[state * n_inputs + input]`: the position in the input's
    /// `forbid_index` row of the first entry forbidding it in that state,
    /// or `NO_INPUT`.
    pub(crate) first_forbid: Vec<u32>,
    /// The union of the fault entries' states.
    pub(crate) fault_states: BitSet,
    /// Row `state * n_inputs + input`: the targets of the mode graph's edges
    /// for that input in that state. A change found here passed the
    /// fault-exit and transition checks when the graph was built, so the
    /// checker skips them (the fast path of a legal step).
    pub(crate) legal_succ: Rows,
    pub(crate) guard_index: Rows,
    pub(crate) initial: BitSet,
    pub(crate) initial_text: String,
    pub(crate) graph: ModeGraph,
    pub(crate) builtin: Entry,
}

/// No input for this symbol.
pub(crate) const NO_INPUT: u32 = u32::MAX;

impl Automaton {
    /// Compile the `[fsm]` section of a loaded panel spec.
    ///
    /// Every finding of the section is reported together, each located at
    /// file:line:col of the spec (see the crate docs for what is checked).
    pub fn from_panel(panel: &Panel) -> Result<Automaton, Diagnostics> {
        crate::compile::compile(panel)
    }

    /// The panel's name.
    pub fn panel(&self) -> &str {
        &self.panel
    }

    // ------------------------------------------------------------ modes

    /// Number of mode variables.
    pub fn num_modes(&self) -> usize {
        self.modes.len()
    }

    /// The mode variables, in product order: id and variable name.
    pub fn modes(&self) -> impl Iterator<Item = (ModeId, &str)> + '_ {
        self.modes
            .iter()
            .enumerate()
            .map(|(i, m)| (ModeId::from_index(i), m.name.as_str()))
    }

    /// The mode id of a variable.
    pub fn mode_id(&self, variable: &str) -> Option<ModeId> {
        self.modes
            .iter()
            .position(|m| m.name == variable)
            .map(ModeId::from_index)
    }

    /// The values of a mode variable, in declaration order.
    pub fn mode_values(&self, m: ModeId) -> &[String] {
        self.modes
            .get(m.index())
            .map_or(&[], |m| m.values.as_slice())
    }

    /// The `[[fsm.mode]]` entry of a mode variable.
    pub fn mode_entry(&self, m: ModeId) -> Option<&Entry> {
        self.modes
            .get(m.index())
            .and_then(|m| self.entries.get(m.entry.index()))
    }

    /// Number of states (points of the mode product).
    pub fn num_states(&self) -> usize {
        self.n_states
    }

    /// Every state, ascending.
    pub fn states(&self) -> impl Iterator<Item = StateId> + use<> {
        (0..self.n_states).map(StateId::from_index)
    }

    /// The state with table index `i`.
    pub fn state(&self, i: usize) -> Option<StateId> {
        (i < self.n_states).then(|| StateId::from_index(i))
    }

    /// The value index of mode variable `m` in state `s`.
    #[inline]
    pub(crate) fn value_index(&self, s: StateId, m: usize) -> Option<u16> {
        self.state_values
            .get(s.index() * self.modes.len() + m)
            .copied()
    }

    /// The value indices of every mode variable in state `s` (empty for an
    /// id of another automaton).
    #[inline]
    pub(crate) fn state_row(&self, s: StateId) -> &[u16] {
        let k = self.modes.len();
        self.state_values
            .get(s.index() * k..(s.index() + 1) * k)
            .unwrap_or(&[])
    }

    /// The value name of mode variable `m` in state `s`.
    pub fn value_of(&self, s: StateId, m: ModeId) -> Option<&str> {
        let v = self.value_index(s, m.index())?;
        self.modes
            .get(m.index())?
            .values
            .get(v as usize)
            .map(String::as_str)
    }

    /// The mode of a symbolic state; `Err(m)` names the first mode variable
    /// whose value is not known (the mode is ambiguous).
    #[inline]
    pub fn state_of(&self, values: &[Value]) -> Result<StateId, ModeId> {
        let mut s = 0usize;
        for (k, &(var, len, stride)) in self.radix.iter().enumerate() {
            match values.get(var) {
                Some(Value::Enum(v)) if *v < len => s += *v as usize * stride,
                _ => return Err(ModeId::from_index(k)),
            }
        }
        Ok(StateId::from_index(s))
    }

    /// The state with the given value names, one per mode variable in
    /// product order (`["LOCAL", "PANEL", "FWD", "READY"]`).
    pub fn state_named(&self, values: &[&str]) -> Option<StateId> {
        if values.len() != self.modes.len() {
            return None;
        }
        let mut s = 0;
        for (m, v) in self.modes.iter().zip(values) {
            s += m.values.iter().position(|x| x == v)? * m.stride;
        }
        self.state(s)
    }

    /// A printable view of a state.
    pub fn mode(&self, s: StateId) -> Mode<'_> {
        Mode {
            automaton: self,
            state: s,
        }
    }

    /// The states the `initial` condition admits (every state when the spec
    /// gives none).
    pub fn initial_states(&self) -> Vec<StateId> {
        self.initial.iter().map(StateId::from_index).collect()
    }

    /// The `initial` condition as written (`true` when absent).
    pub fn initial_condition(&self) -> &str {
        &self.initial_text
    }

    /// States marked `[[fsm.unreachable]]`, with the entry that marks them.
    pub fn marked_unreachable(&self) -> Vec<(StateId, &Entry)> {
        let mut out = Vec::new();
        for s in 0..self.n_states {
            if let Some(u) = self.unreachable.iter().find(|u| u.states.contains(s))
                && let Some(e) = self.entries.get(u.entry.index())
            {
                out.push((StateId::from_index(s), e));
            }
        }
        out
    }

    /// The fault entries whose fault state contains `s`.
    pub fn faults_of(&self, s: StateId) -> Vec<&Entry> {
        self.faults
            .iter()
            .filter(|f| f.states.contains(s.index()))
            .filter_map(|f| self.entries.get(f.entry.index()))
            .collect()
    }

    // ------------------------------------------------------------ inputs

    /// Number of inputs (letters).
    pub fn num_inputs(&self) -> usize {
        self.inputs.len()
    }

    /// Every input, ascending.
    pub fn inputs(&self) -> impl Iterator<Item = InputId> + use<> {
        (0..self.inputs.len()).map(InputId::from_index)
    }

    /// The input a resolved step of this panel's model is; `None` for a
    /// step of another model.
    #[inline]
    pub fn input_of(&self, step: &ResolvedStep) -> Option<InputId> {
        match *self.slots.get(step.action.index())? {
            Slot::Fixed(i) => Some(i),
            Slot::BySym(base) => match step.facts.arg {
                StepArg::Sym(s) if s.index() < self.n_sym => {
                    let i = *self.sym_inputs.get(base + s.index())?;
                    (i != NO_INPUT).then_some(InputId(i))
                }
                _ => None,
            },
        }
    }

    /// The input's printed form (`selector(direction_selector, OFF)`;
    /// numeric parameters print as `…`).
    pub fn input_name(&self, i: InputId) -> &str {
        self.inputs.get(i.index()).map_or("?", |x| x.name.as_str())
    }

    /// A concrete IR step that is this input, or `None` when the input
    /// has a numeric parameter (set-point, wait) that the table leaves open.
    pub fn input_step(&self, i: InputId) -> Option<panelshield_ir::Step> {
        self.inputs.get(i.index())?.step.clone()
    }

    /// The id of a declared action class.
    pub fn class_id(&self, name: &str) -> Option<ActionClassId> {
        self.classes
            .iter()
            .position(|c| c.id == name)
            .map(ActionClassId::from_index)
    }

    /// The declared action classes, by id.
    pub fn classes(&self) -> impl Iterator<Item = (ActionClassId, &str)> + '_ {
        self.classes
            .iter()
            .enumerate()
            .map(|(i, c)| (ActionClassId::from_index(i), c.id.as_str()))
    }

    /// The inputs an action class names.
    pub fn class_inputs(&self, c: ActionClassId) -> Vec<InputId> {
        self.classes.get(c.index()).map_or(Vec::new(), |c| {
            c.inputs.iter().map(InputId::from_index).collect()
        })
    }

    /// The forbid entries that forbid input `i` in state `s`, in file order
    /// (empty: the mode table allows it; guards are separate).
    pub fn forbidding(&self, s: StateId, i: InputId) -> Vec<&Entry> {
        self.forbid_index
            .row(i.index())
            .iter()
            .filter_map(|&f| self.forbids.get(f as usize))
            .filter(|f| f.states.contains(s.index()))
            .filter_map(|f| self.entries.get(f.entry.index()))
            .collect()
    }

    /// The action classes forbidden in state `s` by the mode table: every
    /// class one of whose inputs some forbid entry forbids there.
    pub fn forbidden_classes(&self, s: StateId) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for f in self.forbids.iter().filter(|f| f.states.contains(s.index())) {
            for c in &f.classes {
                if let Some(c) = self.classes.get(c.index())
                    && !out.contains(&c.id.as_str())
                {
                    out.push(&c.id);
                }
            }
        }
        out
    }

    // ------------------------------------------------------------ entries

    /// Every table entry, in file order within each table (modes,
    /// transitions, vias, forbids, guards, faults, unreachable marks).
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// An entry by id.
    pub fn entry(&self, id: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.id == id)
    }

    /// The mode graph (reachability, dead ends, shortest legal paths).
    pub fn graph(&self) -> &ModeGraph {
        &self.graph
    }

    pub(crate) fn entry_ref(&self, e: EntryId) -> &Entry {
        self.entries.get(e.index()).unwrap_or(&self.builtin)
    }

    pub(crate) fn class_name_for(&self, classes: &[ActionClassId], input: InputId) -> &str {
        classes
            .iter()
            .filter_map(|c| self.classes.get(c.index()))
            .find(|c| c.inputs.contains(input.index()))
            .map_or("?", |c| c.id.as_str())
    }

    pub(crate) fn var_name(&self, v: VarId) -> &str {
        self.var_names.get(v.index()).map_or("?", String::as_str)
    }
}

/// A state of the automaton, printable as `name=VALUE, …`.
#[derive(Clone, Copy)]
pub struct Mode<'a> {
    automaton: &'a Automaton,
    state: StateId,
}

impl<'a> Mode<'a> {
    /// The state.
    pub fn id(&self) -> StateId {
        self.state
    }

    /// `(variable, value)` pairs in product order.
    pub fn values(&self) -> impl Iterator<Item = (&'a str, &'a str)> + 'a {
        let a = self.automaton;
        let s = self.state;
        a.modes.iter().enumerate().map(move |(k, m)| {
            let v = a
                .value_index(s, k)
                .and_then(|v| m.values.get(v as usize))
                .map_or("?", String::as_str);
            (m.name.as_str(), v)
        })
    }
}

impl fmt::Display for Mode<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, (n, v)) in self.values().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{n}={v}")?;
        }
        Ok(())
    }
}

impl fmt::Debug for Mode<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Mode({self})")
    }
}

impl PartialEq for Mode<'_> {
    fn eq(&self, other: &Self) -> bool {
        std::ptr::eq(self.automaton, other.automaton) && self.state == other.state
    }
}

impl Serialize for Mode<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.automaton.modes.len()))?;
        for (n, v) in self.values() {
            m.serialize_entry(n, v)?;
        }
        m.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inline literal evaluation is exactly the IR's, for every value a
    /// variable can hold, through negations and derived atoms.
    #[test]
    fn literals_evaluate_like_props() {
        let b = VarId(0);
        let e = VarId(1);
        let derived = vec![Prop::Atom(Atom::EnumIs {
            var: e,
            value: 1,
            negate: false,
        })];
        let d = panelshield_ir::DerivedId(0);
        let props = [
            Prop::Atom(Atom::Bool {
                var: b,
                value: true,
            }),
            Prop::Not(Box::new(Prop::Atom(Atom::Bool {
                var: b,
                value: true,
            }))),
            Prop::Not(Box::new(Prop::Not(Box::new(Prop::Atom(Atom::Bool {
                var: b,
                value: false,
            }))))),
            Prop::Atom(Atom::EnumIs {
                var: e,
                value: 2,
                negate: true,
            }),
            Prop::Atom(Atom::Derived(d)),
            Prop::Not(Box::new(Prop::Atom(Atom::Derived(d)))),
        ];
        let values = [
            Value::Unknown,
            Value::Bool(false),
            Value::Bool(true),
            Value::Enum(0),
            Value::Enum(1),
            Value::Enum(2),
            Value::num(1.0),
        ];
        for p in props {
            let c = Cond::new(p.clone(), String::new(), &derived);
            assert!(c.literal.is_some(), "{p:?}");
            for x in values {
                for y in values {
                    let state = [x, y];
                    assert_eq!(
                        c.eval(&state, &derived),
                        p.eval(&state, None, &derived),
                        "{p:?} in {state:?}"
                    );
                }
            }
        }
        let and = Prop::And(vec![
            Prop::Const(true),
            Prop::Atom(Atom::Bool {
                var: b,
                value: true,
            }),
        ]);
        assert!(Cond::new(and, String::new(), &derived).literal.is_none());
    }
}
