//! From the `[fsm]` section to dense tables, validated.
//!
//! Compilation runs in two phases. Phase A resolves every name (action
//! classes, mode variables and values, clauses, conditions) and reports all
//! its findings together; a table with name errors is meaningless, so phase
//! B only runs on a clean phase A. Phase B validates the table as a whole:
//! conflicts (determinism), the fault state's exits, dead entries and
//! reachability. Its findings are again reported together.

use std::collections::HashMap;
use std::ops::Range;

use panelshield_ir::{
    ActionId, Atom, Diagnostics, Model, Panel, PrimitiveKind, Prop, Step, StepArg, StepFacts,
    SymbolId, TriggerAction, Value, VarType, compile_prop, parse_prop,
};
use toml::Spanned;

use crate::automaton::{
    ActionClass, Automaton, Cell, Cond, Decl, Entry, EntryKind, Fault, Forbid, Guard, GuardKind,
    Input, MAX_CELLS, MAX_STATES, ModeVar, NO_INPUT, Rows, Slot, Transition, Unreachable, Via,
};
use crate::bitset::BitSet;
use crate::graph::{self, ModeGraph};
use crate::ids::{ActionClassId, EntryId, InputId, ModeId, StateId};
use crate::spec::{self, Diags, Names, RawFsm, items};

/// How many modes a diagnostic lists before it says "and N more".
const LIST: usize = 6;

pub(crate) fn compile(panel: &Panel) -> Result<Automaton, Diagnostics> {
    let mut d = Diags::new(panel.source());
    let Some(raw) = spec::read(&mut d, panel) else {
        return Err(Diagnostics(d.list));
    };
    let mut c = Compiler::new(d, panel);
    c.inputs();
    c.classes(&raw);
    c.modes(&raw);
    let spans = c.tables(&raw);
    if !c.d.list.is_empty() {
        return Err(c.finish_err());
    }
    let mut a = c.automaton();
    let built = graph::build(&a, &panel.model);
    a.graph = built.graph;
    a.legal_succ = graph::successor_rows(&a);
    c.phase_b(&a, &spans, &built.used);
    if !c.d.list.is_empty() {
        return Err(c.finish_err());
    }
    Ok(a)
}

/// Spans phase B reports at.
#[derive(Default)]
struct Spans {
    initial: Range<usize>,
    /// Per transition: the span of `by`, and per `from` value its span.
    transitions: Vec<(Range<usize>, Vec<Range<usize>>)>,
    forbids: Vec<Range<usize>>,
    faults: Vec<(Range<usize>, Range<usize>)>,
    unreachable: Vec<Range<usize>>,
}

struct Compiler<'p> {
    d: Diags<'p>,
    model: &'p Model,
    panel: String,
    entries: Vec<Entry>,
    entry_lines: HashMap<String, usize>,
    inputs: Vec<Input>,
    slots: Vec<Slot>,
    sym_inputs: Vec<u32>,
    n_sym: usize,
    classes: Vec<ActionClass>,
    modes: Vec<ModeVar>,
    /// The modes were dropped because their product is too large; that
    /// one diagnostic says so, and nothing is reported about mentions of
    /// the (now absent) modes.
    modes_dropped: bool,
    n_states: usize,
    state_values: Vec<u16>,
    transitions: Vec<Transition>,
    vias: Vec<Via>,
    forbids: Vec<Forbid>,
    guards: Vec<Guard>,
    faults: Vec<Fault>,
    unreachable: Vec<Unreachable>,
    initial: BitSet,
    initial_text: String,
}

impl<'p> Compiler<'p> {
    fn new(d: Diags<'p>, panel: &'p Panel) -> Compiler<'p> {
        Compiler {
            d,
            model: &panel.model,
            panel: panel.name().to_string(),
            entries: Vec::new(),
            entry_lines: HashMap::new(),
            inputs: Vec::new(),
            slots: Vec::new(),
            sym_inputs: Vec::new(),
            n_sym: 0,
            classes: Vec::new(),
            modes: Vec::new(),
            modes_dropped: false,
            n_states: 1,
            state_values: Vec::new(),
            transitions: Vec::new(),
            vias: Vec::new(),
            forbids: Vec::new(),
            guards: Vec::new(),
            faults: Vec::new(),
            unreachable: Vec::new(),
            initial: BitSet::new(0),
            initial_text: "true".into(),
        }
    }

    fn finish_err(mut self) -> Diagnostics {
        self.d.list.sort_by_key(|d| (d.span.start, d.span.end));
        self.d.list.dedup();
        Diagnostics(self.d.list)
    }

    // ------------------------------------------------------------ inputs

    /// The alphabet: one input per IR action, split by named argument where
    /// the action takes "its argument" (a selector's position).
    fn inputs(&mut self) {
        let m = self.model;
        // Symbols are interned densely from control positions, trigger verbs
        // and action arguments; the table is as wide as the largest of them.
        let mut n_sym = 0usize;
        let mut see = |name: &str| {
            if let Some(s) = m.symbol_id(name) {
                n_sym = n_sym.max(s.index() + 1);
            }
        };
        for c in m.controls() {
            c.positions.iter().for_each(|p| see(p));
        }
        for v in ["press", "release", "toggle"] {
            see(v);
        }
        for a in m.actions() {
            if let Some(s) = a.arg {
                n_sym = n_sym.max(s.index() + 1);
            }
        }
        self.n_sym = n_sym;
        for (ai, a) in m.actions().iter().enumerate() {
            let aid = ActionId::from_index(ai);
            let control = a.control;
            let cname = control.map(|c| m.control(c).id.clone()).unwrap_or_default();
            let specific = |sym: SymbolId| {
                m.actions().iter().any(|b| {
                    b.primitive == a.primitive && b.control == control && b.arg == Some(sym)
                })
            };
            let named: Option<Vec<SymbolId>> = match (a.arg, a.primitive) {
                (Some(_), _) => None,
                (None, PrimitiveKind::Selector | PrimitiveKind::ModeSwitch) => Some(
                    control
                        .map(|c| m.control(c).positions.clone())
                        .unwrap_or_default()
                        .iter()
                        .filter_map(|p| m.symbol_id(p))
                        .filter(|&s| !specific(s))
                        .collect(),
                ),
                (None, PrimitiveKind::ControlTrigger) => Some(
                    ["press", "release", "toggle"]
                        .iter()
                        .filter_map(|v| m.symbol_id(v))
                        .filter(|&s| !specific(s))
                        .collect(),
                ),
                // The IR requires a safety check's condition, so no step can
                // reach an action without one: it gets no input.
                (None, PrimitiveKind::SafetyCheck) => Some(Vec::new()),
                (None, _) => None,
            };
            match named {
                None => {
                    let id = InputId::from_index(self.inputs.len());
                    let numeric =
                        matches!(a.primitive, PrimitiveKind::SetPoint | PrimitiveKind::Wait);
                    self.inputs.push(make_input(
                        m,
                        aid,
                        a.primitive,
                        control,
                        &cname,
                        a.arg,
                        numeric,
                    ));
                    self.slots.push(Slot::Fixed(id));
                }
                Some(syms) => {
                    let base = self.sym_inputs.len();
                    self.sym_inputs.resize(base + n_sym, NO_INPUT);
                    for s in syms {
                        let id = self.inputs.len() as u32;
                        if let Some(slot) = self.sym_inputs.get_mut(base + s.index()) {
                            *slot = id;
                        }
                        self.inputs.push(make_input(
                            m,
                            aid,
                            a.primitive,
                            control,
                            &cname,
                            Some(s),
                            false,
                        ));
                    }
                    self.slots.push(Slot::BySym(base));
                }
            }
        }
    }

    // ------------------------------------------------------------ classes

    fn classes(&mut self, raw: &RawFsm) {
        let m = self.model;
        let mut seen: HashMap<String, usize> = HashMap::new();
        for (span, a) in &raw.actions {
            let id = a.id.get_ref();
            if !is_ident(id) {
                self.d.err(
                    a.id.span(),
                    format!("action class id `{id}` must match [a-z_][a-z0-9_]*"),
                );
            }
            if let Some(line) = seen.get(id) {
                self.d.err(
                    a.id.span(),
                    format!("duplicate action class `{id}` (first declared at line {line})"),
                );
            }
            seen.entry(id.clone()).or_insert(self.d.line(&a.id.span()));
            let prim = match &a.primitive {
                None => None,
                Some(p) => match PrimitiveKind::from_name(p.get_ref()) {
                    Some(k) => Some(k),
                    None => {
                        self.d.err(
                            p.span(),
                            format!(
                                "unknown primitive `{}`; expected one of {}",
                                p.get_ref(),
                                PrimitiveKind::ALL.map(|p| p.name()).join(", ")
                            ),
                        );
                        self.classes.push(ActionClass {
                            id: id.clone(),
                            inputs: BitSet::new(self.inputs.len()),
                        });
                        continue;
                    }
                },
            };
            let control = match &a.control {
                None => None,
                Some(c) => match m.control_id(c.get_ref()) {
                    Some(id) => Some(id),
                    None => {
                        self.d.err(
                            c.span(),
                            format!(
                                "unknown control `{}`; the panel has {}",
                                c.get_ref(),
                                m.controls()
                                    .iter()
                                    .map(|c| c.id.as_str())
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ),
                        );
                        self.classes.push(ActionClass {
                            id: id.clone(),
                            inputs: BitSet::new(self.inputs.len()),
                        });
                        continue;
                    }
                },
            };
            if control.is_none() && prim != Some(PrimitiveKind::Wait) {
                self.d.err(a.id.span(), format!("action class `{id}` names no `control` (only `primitive = \"wait\"` acts on none)"));
            }
            if let (Some(PrimitiveKind::Wait), Some(c)) = (prim, &a.control) {
                self.d.err(c.span(), "`wait` acts on no control");
            }
            let arg = match &a.arg {
                None => None,
                Some(s) => match m.symbol_id(s.get_ref()) {
                    Some(sym) => Some(sym),
                    None => {
                        self.d.err(
                            s.span(),
                            format!("`{}` is not a parameter any step of this panel can take (no position, mode, verb or check of that name)", s.get_ref()),
                        );
                        self.classes.push(ActionClass {
                            id: id.clone(),
                            inputs: BitSet::new(self.inputs.len()),
                        });
                        continue;
                    }
                },
            };
            let mut inputs = BitSet::new(self.inputs.len());
            for (i, x) in self.inputs.iter().enumerate() {
                if prim.is_none_or(|p| p == x.kind)
                    && (control.is_none() || control == x.control)
                    && (arg.is_none() || arg == x.arg)
                {
                    inputs.insert(i);
                }
            }
            if inputs.is_empty() {
                let on: Vec<&str> = self
                    .inputs
                    .iter()
                    .filter(|x| control.is_none() || control == x.control)
                    .map(|x| x.name.as_str())
                    .collect();
                self.d.err(
                    span.clone(),
                    format!(
                        "action class `{id}` matches no step the panel model gives semantics to; {}",
                        if on.is_empty() { "the model has no action on this control".to_string() } else { format!("steps here are: {}", on.join(", ")) }
                    ),
                );
            }
            self.classes.push(ActionClass {
                id: id.clone(),
                inputs,
            });
        }
    }

    /// Resolve a list of class names into ids and the union of their inputs.
    fn class_list(&mut self, names: &Names, key: &str) -> (Vec<ActionClassId>, BitSet) {
        let mut ids = Vec::new();
        let mut set = BitSet::new(self.inputs.len());
        if names.get_ref().is_empty() {
            self.d.err(
                names.span(),
                format!("`{key}` names at least one action class (`[[fsm.action]]`)"),
            );
        }
        for n in names.get_ref() {
            match self.classes.iter().position(|c| &c.id == n.get_ref()) {
                Some(i) => {
                    ids.push(ActionClassId::from_index(i));
                    if let Some(c) = self.classes.get(i) {
                        set.union_with(&c.inputs);
                    }
                }
                None => {
                    let known: Vec<&str> = self.classes.iter().map(|c| c.id.as_str()).collect();
                    self.d.err(
                        n.span(),
                        format!(
                            "unknown action class `{}`; declared classes: {}",
                            n.get_ref(),
                            if known.is_empty() {
                                "none".to_string()
                            } else {
                                known.join(", ")
                            }
                        ),
                    );
                }
            }
        }
        (ids, set)
    }

    // ------------------------------------------------------------ entries

    fn entry(
        &mut self,
        id: &Spanned<String>,
        kind: EntryKind,
        clauses: &Names,
        explain: &str,
    ) -> EntryId {
        let s = id.get_ref();
        if s.is_empty() || s.chars().any(char::is_whitespace) {
            self.d.err(
                id.span(),
                format!("entry id `{s}` must be non-empty and without spaces"),
            );
        }
        if let Some(line) = self.entry_lines.get(s) {
            self.d.err(
                id.span(),
                format!("duplicate entry id `{s}` (first used at line {line})"),
            );
        }
        let (line, column) = self.d.src.line_col(id.span().start);
        self.entry_lines.entry(s.clone()).or_insert(line);
        if clauses.get_ref().is_empty() {
            self.d
                .err(clauses.span(), "an entry cites at least one manual clause");
        }
        for c in clauses.get_ref() {
            if self.model.clause(c.get_ref()).is_none() {
                self.d
                    .err(c.span(), format!("unknown clause id `{}`", c.get_ref()));
            }
        }
        let e = EntryId::from_index(self.entries.len());
        self.entries.push(Entry {
            id: s.clone(),
            kind,
            clauses: clauses
                .get_ref()
                .iter()
                .map(|c| c.get_ref().clone())
                .collect(),
            explain: explain.to_string(),
            line,
            column,
        });
        e
    }

    // ------------------------------------------------------------ modes

    fn modes(&mut self, raw: &RawFsm) {
        let m = self.model;
        if raw.modes.is_empty() {
            self.d.err(
                raw.span.clone(),
                "the automaton needs at least one `[[fsm.mode]]` (a variable with role = \"mode\")",
            );
        }
        for (_, r) in &raw.modes {
            let entry = self.entry(&r.id, EntryKind::Mode, &r.clauses, &r.explain);
            let name = r.variable.get_ref();
            let Some(var) = m.var_id(name) else {
                self.d
                    .err(r.variable.span(), format!("unknown variable `{name}`"));
                continue;
            };
            let v = m.var(var);
            if v.role != panelshield_ir::Role::Mode {
                self.d.err(
                    r.variable.span(),
                    format!("`{name}` is not a mode variable (its role is `{}`); the automaton's modes are variables with role = \"mode\"", role_name(v.role)),
                );
                continue;
            }
            let VarType::Enum { values } = &v.ty else {
                self.d.err(
                    r.variable.span(),
                    format!("mode variable `{name}` must be an enumeration"),
                );
                continue;
            };
            if self.modes.iter().any(|x| x.var == var) {
                self.d.err(
                    r.variable.span(),
                    format!("`{name}` is already a mode of the automaton"),
                );
                continue;
            }
            let n = values.len();
            self.modes.push(ModeVar {
                var,
                name: name.clone(),
                values: values.clone(),
                stride: 0,
                entry,
                cells: vec![Cell::Undeclared; n * n],
                decls: Vec::new(),
            });
        }
        let mut product: usize = 1;
        for mv in &self.modes {
            product = product.saturating_mul(mv.values.len());
        }
        if product > MAX_STATES || product.saturating_mul(self.inputs.len().max(1)) > MAX_CELLS {
            let span = raw
                .modes
                .first()
                .map_or(raw.span.clone(), |(s, _)| s.clone());
            self.d.err(
                span,
                format!(
                    "the mode product has {product} states × {} inputs; at most {MAX_STATES} states and {MAX_CELLS} cells are supported",
                    self.inputs.len()
                ),
            );
            self.modes.clear();
            self.modes_dropped = true;
            product = 1;
        }
        let mut stride = product;
        for mv in &mut self.modes {
            stride /= mv.values.len().max(1);
            mv.stride = stride;
        }
        self.n_states = product;
        let k = self.modes.len();
        self.state_values = vec![0; product * k];
        for s in 0..product {
            for (j, mv) in self.modes.iter().enumerate() {
                if let Some(slot) = self.state_values.get_mut(s * k + j) {
                    *slot = ((s / mv.stride.max(1)) % mv.values.len().max(1)) as u16;
                }
            }
        }
        self.initial = BitSet::full(product);
    }

    fn mode_of(&mut self, var: &Spanned<String>) -> Option<usize> {
        let name = var.get_ref();
        match self.modes.iter().position(|m| &m.name == name) {
            Some(k) => Some(k),
            None if self.modes_dropped => None,
            None => {
                let modes: Vec<&str> = self.modes.iter().map(|m| m.name.as_str()).collect();
                self.d.err(
                    var.span(),
                    format!("`{name}` is not a mode of the automaton; its modes are {} (declare it in `[[fsm.mode]]`)", modes.join(", ")),
                );
                None
            }
        }
    }

    fn value_of(&mut self, k: usize, span: Range<usize>, v: &str) -> Option<u16> {
        let mv = self.modes.get(k)?;
        match mv.values.iter().position(|x| x == v) {
            Some(i) => Some(i as u16),
            None => {
                let msg = format!(
                    "`{v}` is not a value of `{}`; expected one of {}",
                    mv.name,
                    mv.values.join(", ")
                );
                self.d.err(span, msg);
                None
            }
        }
    }

    /// A scratch state vector with state `s`'s mode values and every other
    /// variable unknown.
    fn fill(&self, scratch: &mut [Value], s: usize) {
        let k = self.modes.len();
        for (j, mv) in self.modes.iter().enumerate() {
            if let (Some(slot), Some(&v)) = (
                scratch.get_mut(mv.var.index()),
                self.state_values.get(s * k + j),
            ) {
                *slot = Value::Enum(v);
            }
        }
    }

    // ------------------------------------------------------------ conditions

    fn prop(&mut self, text: &Spanned<String>) -> Option<Prop> {
        let base = self.d.src.string_content_start(&text.span());
        match parse_prop(text.get_ref()) {
            Err(e) => {
                self.d
                    .err(base + e.span.start..base + e.span.end, e.message);
                None
            }
            Ok(ast) => match compile_prop(self.model, &ast) {
                Ok(p) => Some(p),
                Err((sp, m)) => {
                    self.d.err(base + sp.start..base + sp.end, m);
                    None
                }
            },
        }
    }

    /// A proposition about the state alone (no step fields).
    fn state_cond(&mut self, text: &Spanned<String>, key: &str) -> Option<Cond> {
        let prop = self.prop(text)?;
        if reads_step(&prop, self.model.derived(), 0) {
            self.d.err(
                text.span(),
                format!("`{key}` is a condition on the state the step is taken in; it may not read the step fields prim, ctl, arg or stepped (directly or through a derived atom)"),
            );
            return None;
        }
        Some(Cond::new(
            prop,
            text.get_ref().clone(),
            self.model.derived(),
        ))
    }

    /// A condition on the mode alone, as the set of states where it holds.
    fn mode_cond(&mut self, text: &Spanned<String>, key: &str) -> Option<BitSet> {
        let cond = self.state_cond(text, key)?;
        if self.modes_dropped {
            return None;
        }
        if let Some(v) = cond
            .vars
            .iter()
            .find(|v| !self.modes.iter().any(|m| m.var == **v))
        {
            let name = self.model.var(*v).name.clone();
            let modes: Vec<&str> = self.modes.iter().map(|m| m.name.as_str()).collect();
            self.d.err(
                text.span(),
                format!("`{key}` may only read the automaton's modes ({}); `{name}` is not one (interlocks and permissives belong in `[[fsm.guard]]`)", modes.join(", ")),
            );
            return None;
        }
        let mut scratch = vec![Value::Unknown; self.model.vars().len()];
        let mut set = BitSet::new(self.n_states);
        for s in 0..self.n_states {
            self.fill(&mut scratch, s);
            if cond
                .prop
                .eval(&scratch, None, self.model.derived())
                .is_true()
            {
                set.insert(s);
            }
        }
        Some(set)
    }

    // ------------------------------------------------------------ tables

    fn tables(&mut self, raw: &RawFsm) -> Spans {
        let mut spans = Spans {
            initial: raw.span.clone(),
            ..Spans::default()
        };
        if let Some(init) = &raw.initial {
            spans.initial = init.span();
            if let Some(set) = self.mode_cond(init, "initial") {
                self.initial = set;
                self.initial_text = init.get_ref().clone();
            }
        }
        // Transitions.
        for (_, t) in &raw.transitions {
            let entry = self.entry(&t.id, EntryKind::Transition, &t.clauses, &t.explain);
            let (classes, by) = self.class_list(&t.by, "by");
            let when = t
                .when
                .as_ref()
                .and_then(|w| self.mode_cond(w, "when").map(|s| (s, w.get_ref().clone())));
            let by_text = class_names(&self.classes, &classes);
            let from_items = items(&t.from);
            let Some(k) = self.mode_of(&t.variable) else {
                continue;
            };
            let to = self.value_of(k, t.to.span(), t.to.get_ref());
            let mut from: Vec<(u16, Range<usize>)> = Vec::new();
            if from_items.is_empty() {
                self.d.err(t.from.span(), "`from` names at least one value");
            }
            for (s, v) in &from_items {
                let Some(f) = self.value_of(k, s.clone(), v) else {
                    continue;
                };
                if from.iter().any(|(x, _)| *x == f) {
                    self.d.err(s.clone(), format!("`{v}` is listed twice"));
                    continue;
                }
                if Some(f) == to {
                    self.d.err(
                        s.clone(),
                        format!("a transition changes the value; `from` and `to` are both `{v}`"),
                    );
                    continue;
                }
                from.push((f, s.clone()));
            }
            let Some(to) = to else { continue };
            let ti = self.transitions.len() as u32;
            for (f, s) in &from {
                let (f, s) = (*f, s.clone());
                if let Some(msg) = self.overlap(k, f, to, &by, when.as_ref().map(|w| &w.0)) {
                    self.d.err(s, msg);
                    continue;
                }
                let mv = &mut self.modes[k];
                let d = mv.values.len();
                let ci = f as usize * d + to as usize;
                match mv.cells.get(ci).copied() {
                    Some(Cell::Declared(di)) => {
                        if let Some(decl) = mv.decls.get_mut(di as usize) {
                            decl.items.push(ti);
                            decl.by_text = format!("{}, {}", decl.by_text, by_text);
                        }
                    }
                    Some(_) => {
                        let di = mv.decls.len() as u32;
                        mv.decls.push(Decl {
                            items: vec![ti],
                            by_text: by_text.clone(),
                        });
                        if let Some(cell) = mv.cells.get_mut(ci) {
                            *cell = Cell::Declared(di);
                        }
                    }
                    None => {}
                }
            }
            spans
                .transitions
                .push((t.by.span(), from.iter().map(|(_, s)| s.clone()).collect()));
            let from = from.into_iter().map(|(f, _)| f).collect();
            self.transitions.push(Transition {
                entry,
                mode: ModeId::from_index(k),
                from,
                to,
                by,
                by_text,
                when,
            });
        }
        // Required intermediates.
        for (_, v) in &raw.vias {
            let entry = self.entry(&v.id, EntryKind::Via, &v.clauses, &v.explain);
            let Some(k) = self.mode_of(&v.variable) else {
                continue;
            };
            let from = self.value_of(k, v.from.span(), v.from.get_ref());
            let to = self.value_of(k, v.to.span(), v.to.get_ref());
            let via = self.value_of(k, v.via.span(), v.via.get_ref());
            let (Some(from), Some(to), Some(via)) = (from, to, via) else {
                continue;
            };
            if from == to || via == from || via == to {
                self.d.err(
                    v.via.span(),
                    "`from`, `to` and `via` must be three different values",
                );
                continue;
            }
            let d = self.modes[k].values.len();
            let name = self.modes[k].name.clone();
            let vals = self.modes[k].values.clone();
            let cell = self.modes[k]
                .cells
                .get(from as usize * d + to as usize)
                .copied();
            match cell {
                Some(Cell::Declared(di)) => {
                    let ti = self.modes[k]
                        .decls
                        .get(di as usize)
                        .and_then(|d| d.items.first().copied())
                        .unwrap_or(u32::MAX);
                    let other = self
                        .transitions
                        .get(ti as usize)
                        .map(|t| self.entries[t.entry.index()].clone());
                    let (id, line) = other.map_or((String::new(), 0), |e| (e.id, e.line));
                    self.d.err(
                        v.id.span(),
                        format!(
                            "`{}` conflicts with transition `{id}` (line {line}), which allows `{name}` {} → {} directly",
                            v.id.get_ref(),
                            vals[from as usize],
                            vals[to as usize]
                        ),
                    );
                    continue;
                }
                Some(Cell::Via(vi)) => {
                    let e = self
                        .vias
                        .get(vi as usize)
                        .map(|x| self.entries[x.entry.index()].clone());
                    let (id, line) = e.map_or((String::new(), 0), |e| (e.id, e.line));
                    self.d.err(
                        v.id.span(),
                        format!(
                            "`{name}` {} → {} already has an intermediate, `{id}` (line {line})",
                            vals[from as usize], vals[to as usize]
                        ),
                    );
                    continue;
                }
                _ => {}
            }
            for (a, b) in [(from, via), (via, to)] {
                if !matches!(
                    self.modes[k].cells.get(a as usize * d + b as usize),
                    Some(Cell::Declared(_))
                ) {
                    self.d.err(
                        v.via.span(),
                        format!("`{name}` has no declared transition {} → {}, so the path through {} does not exist", vals[a as usize], vals[b as usize], vals[via as usize]),
                    );
                }
            }
            let vi = self.vias.len() as u32;
            if let Some(cell) = self.modes[k].cells.get_mut(from as usize * d + to as usize) {
                *cell = Cell::Via(vi);
            }
            self.vias.push(Via { entry, via });
        }
        // Forbidden actions per mode.
        for (_, f) in &raw.forbids {
            let entry = self.entry(&f.id, EntryKind::Forbid, &f.clauses, &f.explain);
            let (classes, _) = self.class_list(&f.actions, "actions");
            let (states, text, span) = match (&f.in_, &f.unless) {
                (Some(c), None) => (
                    self.mode_cond(c, "in"),
                    format!("in {}", c.get_ref()),
                    c.span(),
                ),
                (None, Some(c)) => {
                    let s = self.mode_cond(c, "unless").map(|s| {
                        let mut out = BitSet::new(self.n_states);
                        for i in 0..self.n_states {
                            if !s.contains(i) {
                                out.insert(i);
                            }
                        }
                        out
                    });
                    (s, format!("unless {}", c.get_ref()), c.span())
                }
                (Some(_), Some(c)) => {
                    self.d.err(c.span(), "give either `in` (forbidden in these modes) or `unless` (forbidden outside them), not both");
                    (None, String::new(), c.span())
                }
                (None, None) => {
                    self.d.err(f.id.span(), "a forbid entry needs `in = \"MODE CONDITION\"` or `unless = \"MODE CONDITION\"`");
                    (None, String::new(), f.id.span())
                }
            };
            spans.forbids.push(span);
            self.forbids.push(Forbid {
                entry,
                classes,
                states: states.unwrap_or_else(|| BitSet::new(self.n_states)),
                text,
            });
        }
        // Guards.
        for (_, g) in &raw.guards {
            let entry = self.entry(&g.id, EntryKind::Guard, &g.clauses, &g.explain);
            let (classes, _) = self.class_list(&g.actions, "actions");
            let (kind, text) = match (&g.interlock, &g.permissive) {
                (Some(t), None) => (GuardKind::Interlock, t),
                (None, Some(t)) => (GuardKind::Permissive, t),
                (Some(_), Some(t)) => {
                    self.d.err(
                        t.span(),
                        "give either `interlock` or `permissive`, not both (use two guards)",
                    );
                    continue;
                }
                (None, None) => {
                    self.d.err(g.id.span(), "a guard needs `interlock = \"PROP\"` (forbidden while it holds) or `permissive = \"PROP\"` (required)");
                    continue;
                }
            };
            let key = if kind == GuardKind::Interlock {
                "interlock"
            } else {
                "permissive"
            };
            let Some(cond) = self.state_cond(text, key) else {
                continue;
            };
            self.guards.push(Guard {
                entry,
                classes,
                kind,
                cond,
            });
        }
        // Fault states.
        for (_, f) in &raw.faults {
            let entry = self.entry(&f.id, EntryKind::Fault, &f.clauses, &f.explain);
            let states = self.mode_cond(&f.state, "state");
            let (classes, reset) = self.class_list(&f.reset, "reset");
            let cleared = f
                .cleared
                .as_ref()
                .and_then(|c| self.state_cond(c, "cleared"));
            spans.faults.push((f.state.span(), f.reset.span()));
            let reset_text = class_names(&self.classes, &classes);
            self.faults.push(Fault {
                entry,
                states: states.unwrap_or_else(|| BitSet::new(self.n_states)),
                state_text: f.state.get_ref().clone(),
                reset,
                reset_text,
                cleared,
            });
        }
        // Modes marked unreachable.
        for (_, u) in &raw.unreachable {
            let entry = self.entry(&u.id, EntryKind::Unreachable, &u.clauses, &u.explain);
            let states = self.mode_cond(&u.state, "state");
            spans.unreachable.push(u.state.span());
            self.unreachable.push(Unreachable {
                entry,
                states: states.unwrap_or_else(|| BitSet::new(self.n_states)),
            });
        }
        spans
    }

    /// Determinism: two entries for the same change of one variable must not
    /// both apply to the same (mode, input). The message for the first
    /// overlap of a new entry with the earlier ones, if any.
    fn overlap(
        &self,
        k: usize,
        f: u16,
        to: u16,
        by: &BitSet,
        when: Option<&BitSet>,
    ) -> Option<String> {
        let mv = self.modes.get(k)?;
        let d = mv.values.len();
        let Some(Cell::Declared(di)) = mv.cells.get(f as usize * d + to as usize) else {
            return None;
        };
        for &tj in &mv.decls.get(*di as usize)?.items {
            let other = self.transitions.get(tj as usize)?;
            let Some(i) = by.iter().find(|&i| other.by.contains(i)) else {
                continue;
            };
            let k_states = (0..self.n_states)
                .filter(|&q| self.state_values.get(q * self.modes.len() + k) == Some(&f));
            let mut both = k_states.filter(|&q| {
                when.is_none_or(|w| w.contains(q))
                    && other.when.as_ref().is_none_or(|(w, _)| w.contains(q))
            });
            if let Some(q) = both.next() {
                let e = &self.entries[other.entry.index()];
                return Some(format!(
                    "`{}` {} → {} by `{}` is already declared by `{}` (line {}), e.g. in mode ({}); entries for the same change must not overlap, so that each step has one entry",
                    mv.name,
                    mv.values[f as usize],
                    mv.values[to as usize],
                    self.inputs.get(i).map_or("?", |x| x.name.as_str()),
                    e.id,
                    e.line,
                    self.mode_text(q)
                ));
            }
        }
        None
    }

    fn mode_text(&self, q: usize) -> String {
        let k = self.modes.len();
        self.modes
            .iter()
            .enumerate()
            .map(|(j, m)| {
                let v = self
                    .state_values
                    .get(q * k + j)
                    .and_then(|&v| m.values.get(v as usize));
                format!("{}={}", m.name, v.map_or("?", String::as_str))
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn automaton(&self) -> Automaton {
        let n = self.inputs.len();
        let forbid_index = Rows::build(n, |i| {
            (0..self.forbids.len() as u32)
                .filter(|&f| {
                    self.forbids[f as usize]
                        .classes
                        .iter()
                        .any(|c| self.classes[c.index()].inputs.contains(i))
                })
                .collect()
        });
        let guard_index = Rows::build(n, |i| {
            (0..self.guards.len() as u32)
                .filter(|&g| {
                    self.guards[g as usize]
                        .classes
                        .iter()
                        .any(|c| self.classes[c.index()].inputs.contains(i))
                })
                .collect()
        });
        // The position of the first forbidding entry in each (mode, input)
        // cell's row, so that an allowed input costs one load.
        let mut first_forbid = vec![NO_INPUT; self.n_states * n];
        for i in 0..n {
            for (k, &f) in forbid_index.row(i).iter().enumerate() {
                for q in self.forbids[f as usize].states.iter() {
                    if let Some(slot) = first_forbid.get_mut(q * n + i)
                        && *slot == NO_INPUT
                    {
                        *slot = k as u32;
                    }
                }
            }
        }
        let mut fault_states = BitSet::new(self.n_states);
        for f in &self.faults {
            fault_states.union_with(&f.states);
        }
        Automaton {
            panel: self.panel.clone(),
            n_vars: self.model.vars().len(),
            derived: self.model.derived().to_vec(),
            var_names: self.model.vars().iter().map(|v| v.name.clone()).collect(),
            modes: self.modes.clone(),
            radix: self.modes.iter().map(|m| (m.var.index(), m.values.len() as u16, m.stride)).collect(),
            n_states: self.n_states,
            state_values: self.state_values.clone(),
            inputs: self.inputs.clone(),
            slots: self.slots.clone(),
            sym_inputs: self.sym_inputs.clone(),
            n_sym: self.n_sym,
            classes: self.classes.clone(),
            entries: self.entries.clone(),
            transitions: self.transitions.clone(),
            vias: self.vias.clone(),
            forbids: self.forbids.clone(),
            guards: self.guards.clone(),
            faults: self.faults.clone(),
            unreachable: self.unreachable.clone(),
            forbid_index,
            first_forbid,
            fault_states,
            legal_succ: Rows::default(),
            guard_index,
            initial: self.initial.clone(),
            initial_text: self.initial_text.clone(),
            graph: ModeGraph::empty(self.n_states),
            builtin: Entry {
                id: "FSM-RUN".into(),
                kind: EntryKind::Builtin,
                clauses: Vec::new(),
                explain: "the run must be built by the model of the panel the automaton was compiled from".into(),
                line: 0,
                column: 0,
            },
        }
    }

    // ------------------------------------------------------------ phase B

    fn phase_b(&mut self, a: &Automaton, spans: &Spans, used: &[Vec<bool>]) {
        self.fault_conflicts(a, spans);
        self.fault_exits(a, spans);
        // Transition entries no step can use.
        for (ti, t) in a.transitions.iter().enumerate() {
            let mv = &a.modes[t.mode.index()];
            for (fi, &f) in t.from.iter().enumerate() {
                if used
                    .get(ti)
                    .and_then(|u| u.get(fi))
                    .copied()
                    .unwrap_or(false)
                {
                    continue;
                }
                let span = spans
                    .transitions
                    .get(ti)
                    .and_then(|(_, s)| s.get(fi))
                    .cloned()
                    .unwrap_or(0..0);
                self.d.err(
                    span,
                    format!(
                        "transition `{}` can never be taken: no step of the panel model changes `{}` {} → {} by {} in a mode where the entry allows it",
                        a.entries[t.entry.index()].id,
                        mv.name,
                        mv.values[f as usize],
                        mv.values[t.to as usize],
                        t.by_text
                    ),
                );
            }
        }
        // Entries that apply nowhere.
        for (i, f) in a.forbids.iter().enumerate() {
            if f.states.is_empty() {
                let span = spans.forbids.get(i).cloned().unwrap_or(0..0);
                self.d.err(
                    span,
                    format!(
                        "forbid entry `{}` never applies: its condition selects no mode",
                        a.entries[f.entry.index()].id
                    ),
                );
            }
        }
        for (i, f) in a.faults.iter().enumerate() {
            if f.states.is_empty() {
                let span = spans.faults.get(i).map_or(0..0, |s| s.0.clone());
                self.d.err(
                    span,
                    format!("fault `{}` selects no mode", a.entries[f.entry.index()].id),
                );
            }
        }
        if a.initial.is_empty() {
            self.d
                .err(spans.initial.clone(), "no mode satisfies `initial`");
        }
        // Reachability.
        let g = &a.graph;
        let mut marked = BitSet::new(a.n_states);
        for (i, u) in a.unreachable.iter().enumerate() {
            let span = spans.unreachable.get(i).cloned().unwrap_or(0..0);
            if u.states.is_empty() {
                self.d.err(
                    span.clone(),
                    format!("`{}` selects no mode", a.entries[u.entry.index()].id),
                );
            }
            let wrongly: Vec<usize> = u
                .states
                .iter()
                .filter(|&s| g.reachable.contains(s))
                .collect();
            if !wrongly.is_empty() {
                self.d.err(
                    span,
                    format!(
                        "`{}` marks modes unreachable that the initial modes reach: {}",
                        a.entries[u.entry.index()].id,
                        list_states(a, &wrongly)
                    ),
                );
            }
            marked.union_with(&u.states);
        }
        let lost: Vec<usize> = (0..a.n_states)
            .filter(|&s| !g.reachable.contains(s) && !marked.contains(s))
            .collect();
        if !lost.is_empty() {
            self.d.err(
                spans.initial.clone(),
                format!(
                    "{} mode{} cannot be reached from the initial modes (`{}`) and {} not marked in `[[fsm.unreachable]]`: {}",
                    lost.len(),
                    if lost.len() == 1 { "" } else { "s" },
                    a.initial_text,
                    if lost.len() == 1 { "is" } else { "are" },
                    list_states(a, &lost)
                ),
            );
        }
    }

    /// A transition that takes a fault state out of it by an input that is
    /// not the fault's reset contradicts the fault entry.
    fn fault_conflicts(&mut self, a: &Automaton, spans: &Spans) {
        for fa in &a.faults {
            for (ti, t) in a.transitions.iter().enumerate() {
                let k = t.mode.index();
                let mv = &a.modes[k];
                let mut witness = None;
                'states: for q in fa.states.iter() {
                    let Some(v) = a.value_index(StateId::from_index(q), k) else {
                        continue;
                    };
                    if !t.from.contains(&v) || t.when.as_ref().is_some_and(|(w, _)| !w.contains(q))
                    {
                        continue;
                    }
                    let q2 = q - v as usize * mv.stride + t.to as usize * mv.stride;
                    if fa.states.contains(q2) {
                        continue;
                    }
                    for i in t.by.iter() {
                        if !fa.reset.contains(i) {
                            witness = Some((q, i));
                            break 'states;
                        }
                    }
                }
                if let Some((q, i)) = witness {
                    let span = spans.transitions.get(ti).map_or(0..0, |s| s.0.clone());
                    self.d.err(
                        span,
                        format!(
                            "`{}` lets `{}` take mode ({}) out of fault `{}` (`{}`), which only its reset ({}) may leave",
                            a.entries[t.entry.index()].id,
                            a.input_name(InputId::from_index(i)),
                            a.mode(StateId::from_index(q)),
                            a.entries[fa.entry.index()].id,
                            fa.state_text,
                            fa.reset_text
                        ),
                    );
                }
            }
        }
    }

    /// From every fault state, a reset must lead out (possibly after legal
    /// steps inside the fault state).
    fn fault_exits(&mut self, a: &Automaton, spans: &Spans) {
        let g = &a.graph.graph;
        for (i, fa) in a.faults.iter().enumerate() {
            let mut can = BitSet::new(a.n_states);
            for q in fa.states.iter() {
                let exits = g.edges(petgraph::graph::NodeIndex::new(q)).any(|e| {
                    use petgraph::visit::EdgeRef;
                    fa.reset.contains(e.weight().index()) && !fa.states.contains(e.target().index())
                });
                if exits {
                    can.insert(q);
                }
            }
            // Backward closure inside the fault state.
            loop {
                let mut grew = false;
                for q in fa.states.iter() {
                    if can.contains(q) {
                        continue;
                    }
                    let n = g
                        .neighbors(petgraph::graph::NodeIndex::new(q))
                        .any(|t| can.contains(t.index()) && fa.states.contains(t.index()));
                    if n {
                        can.insert(q);
                        grew = true;
                    }
                }
                if !grew {
                    break;
                }
            }
            let stuck: Vec<usize> = fa.states.iter().filter(|&q| !can.contains(q)).collect();
            if !stuck.is_empty() {
                let span = spans.faults.get(i).map_or(0..0, |s| s.1.clone());
                self.d.err(
                    span,
                    format!(
                        "fault `{}` cannot be left through its reset ({}) from {}: no legal step of the model leads out",
                        a.entries[fa.entry.index()].id,
                        fa.reset_text,
                        list_states(a, &stuck)
                    ),
                );
            }
        }
    }
}

fn list_states(a: &Automaton, states: &[usize]) -> String {
    let mut parts: Vec<String> = states
        .iter()
        .take(LIST)
        .map(|&s| format!("({})", a.mode(StateId::from_index(s))))
        .collect();
    if states.len() > LIST {
        parts.push(format!("and {} more", states.len() - LIST));
    }
    parts.join(", ")
}

fn class_names(classes: &[ActionClass], ids: &[ActionClassId]) -> String {
    ids.iter()
        .filter_map(|c| classes.get(c.index()))
        .map(|c| format!("`{}`", c.id))
        .collect::<Vec<_>>()
        .join(", ")
}

fn is_ident(s: &str) -> bool {
    let mut cs = s.chars();
    matches!(cs.next(), Some(c) if c.is_ascii_lowercase() || c == '_')
        && cs.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

fn role_name(r: panelshield_ir::Role) -> &'static str {
    use panelshield_ir::Role::*;
    match r {
        Mode => "mode",
        Interlock => "interlock",
        Permissive => "permissive",
        Alarm => "alarm",
        Lamp => "lamp",
        Reading => "reading",
        Setpoint => "setpoint",
        Memory => "memory",
        State => "state",
    }
}

/// Does the proposition read a step field (directly or via derived atoms)?
pub(crate) fn reads_step(p: &Prop, derived: &[Prop], depth: usize) -> bool {
    if depth > 512 {
        return true;
    }
    match p {
        Prop::Const(_) => false,
        Prop::Atom(a) => match a {
            Atom::Prim { .. }
            | Atom::Ctl { .. }
            | Atom::ArgSym { .. }
            | Atom::ArgNum { .. }
            | Atom::Stepped => true,
            Atom::Derived(d) => derived
                .get(d.index())
                .is_none_or(|q| reads_step(q, derived, depth + 1)),
            _ => false,
        },
        Prop::Not(q) => reads_step(q, derived, depth + 1),
        Prop::And(qs) | Prop::Or(qs) => qs.iter().any(|q| reads_step(q, derived, depth + 1)),
    }
}

fn make_input(
    m: &Model,
    action: ActionId,
    kind: PrimitiveKind,
    control: Option<panelshield_ir::ControlId>,
    cname: &str,
    arg: Option<SymbolId>,
    numeric: bool,
) -> Input {
    let a = arg.map(|s| m.symbol(s).to_string());
    let name = match (kind, &a) {
        (PrimitiveKind::Wait, _) => "wait(…)".to_string(),
        (PrimitiveKind::SetPoint, _) => format!("set_point({cname}, …)"),
        (PrimitiveKind::Observe, _) => format!("observe({cname})"),
        (_, Some(a)) => format!("{kind}({cname}, {a})"),
        (_, None) => format!("{kind}({cname})"),
    };
    let c = cname.to_string();
    let step = match (kind, a) {
        (PrimitiveKind::ModeSwitch, Some(mode)) => Some(Step::ModeSwitch { control: c, mode }),
        (PrimitiveKind::Selector, Some(position)) => Some(Step::Selector {
            control: c,
            position,
        }),
        (PrimitiveKind::SafetyCheck, Some(condition)) => Some(Step::SafetyCheck {
            control: c,
            condition,
        }),
        (PrimitiveKind::ControlTrigger, Some(v)) => {
            let action = match v.as_str() {
                "press" => Some(TriggerAction::Press),
                "release" => Some(TriggerAction::Release),
                "toggle" => Some(TriggerAction::Toggle),
                _ => None,
            };
            action.map(|action| Step::ControlTrigger { control: c, action })
        }
        (PrimitiveKind::Observe, _) => Some(Step::Observe { control: c }),
        _ => None,
    };
    let facts = StepFacts {
        kind,
        control,
        arg: match (arg, numeric) {
            (Some(s), _) => StepArg::Sym(s),
            (None, true) => StepArg::Num(f64::NAN),
            (None, false) => StepArg::None,
        },
    };
    Input {
        action,
        kind,
        control,
        arg,
        facts,
        name,
        step,
    }
}
