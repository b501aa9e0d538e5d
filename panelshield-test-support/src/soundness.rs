//! Differential soundness testing of the shield.
//!
//! From a byte string (proptest's or libFuzzer's), [`Case::generate`] makes
//! a small random panel — boolean and enumeration variables observed in
//! every way a snapshot can (bit, word bit, state, unobserved with an
//! initial value), buttons, selectors, a toggle, an indicator, `wait`,
//! actions with guarded cases ending in a default case (guards over
//! variables, step fields and derived atoms, `$arg` effects), derived
//! atoms, one or two LTLf rules over its atoms and, optionally, an `[fsm]`
//! table over a mode variable (transitions, a required intermediate,
//! forbid and guard entries) — as TOML text, plus a snapshot (present,
//! missing, unreadable, low- and threshold-confidence observations) and a
//! plan that may contain steps the model cannot resolve.
//!
//! [`Case::check`] loads the text through the real spec loader, runs
//! `Shield::verify`, and compares the outcome with a naive reference
//! written here from the definitions, not from the shield's code:
//!
//! - Abs and Trans are simulated on the generator's own description of the
//!   panel. Trans is the set formulation of the spec's semantics: the
//!   cases that *may* apply are those whose guard is true or unknown while
//!   every earlier guard is false or unknown; the result is the join of
//!   their outcomes (equal values stay, anything else is unknown).
//! - Every atom is evaluated by this file's own Kleene evaluator; each rule
//!   is judged by the LTL crate's reference semantics (`holds` for the
//!   verdict) and its earliest violation is the smallest bad prefix,
//!   found by brute force over every two-valued continuation up to a length
//!   that covers the generated formulas (see [`bad_prefix`]).
//! - The `[fsm]` table is interpreted by direct lookup in the generator's
//!   own table, in the order the FSM crate documents.
//!
//! The expected report is the multiset of `(index, tag, rule)` of every
//! violation (ambiguous observations, rules, table entries), plus the
//! verdict and the earliest index; a plan with unresolvable steps must be
//! refused with exactly those step indices.
//!
//! The code is shared by `tests/soundness.rs` (proptest) and the cargo-fuzz
//! target `fuzz/fuzz_targets/shield_soundness.rs`.

use std::fmt::Write as _;

use panelshield_ir::{ArgRef, Panel, Plan, PrimitiveKind, Snapshot, Step, Value};
use panelshield_ltl as ltl;
use panelshield_ltl::Tri;
use panelshield_repair::shield::{Shield, Tag, VerifyError};

/// Choices read from a byte string; past its end every choice is 0, so a
/// shorter input is a simpler case (which is what shrinking wants).
pub struct Src<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Src<'a> {
    /// Read choices from `data`.
    pub fn new(data: &'a [u8]) -> Src<'a> {
        Src { data, pos: 0 }
    }
    fn byte(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    /// A number in `0..n` (0 when `n <= 1`).
    fn below(&mut self, n: usize) -> usize {
        if n <= 1 {
            0
        } else {
            usize::from(self.byte()) % n
        }
    }
    /// How many choices were read (inputs longer than this are not used).
    pub fn consumed(&self) -> usize {
        self.pos
    }
    /// `true` with probability `k / 8`.
    fn chance(&mut self, k: u8) -> bool {
        self.byte() % 8 < k
    }
    fn pick<'b, T>(&mut self, xs: &'b [T]) -> &'b T {
        &xs[self.below(xs.len())]
    }
}

// ------------------------------------------------------------------ the panel

/// A symbolic value in the reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Val {
    /// Not known.
    Unknown,
    /// A boolean.
    B(bool),
    /// An enumeration value, by index.
    E(u16),
}

impl Val {
    fn join(self, o: Val) -> Val {
        if self == o { self } else { Val::Unknown }
    }
}

#[derive(Clone, Debug)]
enum Ty {
    Bool,
    /// Values `V0 .. V{n-1}`.
    Enum(u16),
}

#[derive(Clone, Debug)]
enum Obs {
    Bit,
    State,
    /// Bit `bit` of the word `w0`.
    Word(u32),
    None(Val),
}

#[derive(Clone, Debug)]
struct Var {
    name: String,
    ty: Ty,
    obs: Obs,
    mode: bool,
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Button,
    /// Positions `V0 .. V{n-1}`.
    Selector(u16),
    Toggle,
    /// The indicator and the check names its actions confirm.
    Indicator,
}

#[derive(Clone, Debug)]
struct Ctl {
    id: String,
    kind: Kind,
}

impl Ctl {
    fn positions(&self) -> Vec<String> {
        match self.kind {
            Kind::Selector(n) => (0..n).map(|i| format!("V{i}")).collect(),
            Kind::Toggle => vec!["V0".into(), "V1".into()],
            _ => vec![],
        }
    }
    fn takes(&self, p: PrimitiveKind) -> bool {
        use PrimitiveKind::*;
        match self.kind {
            Kind::Button => p == ControlTrigger,
            Kind::Selector(_) => matches!(p, Selector | ModeSwitch),
            Kind::Toggle => matches!(p, ControlTrigger | ModeSwitch),
            Kind::Indicator => matches!(p, SafetyCheck | Observe),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
}

impl Op {
    const ALL: [Op; 6] = [Op::Eq, Op::Ne, Op::Lt, Op::Le, Op::Gt, Op::Ge];
    fn text(self) -> &'static str {
        match self {
            Op::Eq => "==",
            Op::Ne => "!=",
            Op::Lt => "<",
            Op::Le => "<=",
            Op::Gt => ">",
            Op::Ge => ">=",
        }
    }
    fn holds(self, x: f64, c: f64) -> bool {
        match self {
            Op::Eq => x == c,
            Op::Ne => x != c,
            Op::Lt => x < c,
            Op::Le => x <= c,
            Op::Gt => x > c,
            Op::Ge => x >= c,
        }
    }
}

/// An atom, as the generator means it.
#[derive(Clone, Debug, PartialEq)]
enum At {
    /// `b` (value true) or `b == false`, `b != true` (value false).
    Bool {
        var: usize,
        value: bool,
        form: u8,
    },
    Enum {
        var: usize,
        value: u16,
        neg: bool,
    },
    Prim {
        kind: PrimitiveKind,
        neg: bool,
    },
    Ctl {
        ctl: usize,
        neg: bool,
    },
    ArgSym {
        sym: String,
        neg: bool,
    },
    ArgNum {
        op: Op,
        c: f64,
    },
    Stepped,
    Derived(usize),
}

#[derive(Clone, Debug)]
enum Prop {
    Const(bool),
    Atom(At),
    Not(Box<Prop>),
    And(Box<Prop>, Box<Prop>),
    Or(Box<Prop>, Box<Prop>),
    Implies(Box<Prop>, Box<Prop>),
}

#[derive(Clone, Debug)]
enum Eff {
    Const(Val),
    Arg,
}

#[derive(Clone, Debug)]
struct CaseDef {
    when: Option<Prop>,
    set: Vec<(usize, Eff)>,
}

#[derive(Clone, Debug)]
struct ActionDef {
    prim: PrimitiveKind,
    ctl: Option<usize>,
    arg: Option<String>,
    cases: Vec<CaseDef>,
}

/// An `[[fsm.action]]` class: the steps matching every given field.
#[derive(Clone, Debug)]
struct Class {
    id: String,
    prim: Option<PrimitiveKind>,
    ctl: Option<usize>,
    arg: Option<String>,
}

#[derive(Clone, Debug)]
struct Fsm {
    /// The mode variable.
    var: usize,
    classes: Vec<Class>,
    /// `(from, to, by classes)`, one entry per declared change.
    transitions: Vec<(u16, u16, Vec<usize>)>,
    /// `(from, to, via)`.
    via: Option<(u16, u16, u16)>,
    /// `(classes, mode, unless)`: forbidden in `m == mode` (or, with
    /// `unless`, outside it).
    forbids: Vec<(Vec<usize>, u16, bool)>,
    /// `(classes, condition, interlock)`.
    guards: Vec<(Vec<usize>, Prop, bool)>,
}

/// One generated case: the panel, its rules, snapshot and plan.
#[derive(Clone, Debug)]
pub struct Case {
    vars: Vec<Var>,
    ctls: Vec<Ctl>,
    symbols: Vec<String>,
    derived: Vec<Prop>,
    actions: Vec<ActionDef>,
    rules: Vec<String>,
    fsm: Option<Fsm>,
    /// Per variable: how the snapshot reports it (observed ones only).
    snap: Vec<SnapObs>,
    plan: Vec<Step>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum SnapObs {
    /// Not observable (or part of a word reported elsewhere).
    NotObserved,
    Missing,
    Unreadable,
    /// The value, with a confidence (`None` = bare).
    Value(Val, Option<f64>),
}

const THRESHOLD: f64 = 0.9;
const NUMBERS: [f64; 5] = [0.0, 1.0, 2.0, 2.5, 5.0];
const CHECKS: [&str; 2] = ["ok", "clear"];

fn value_name(v: u16) -> String {
    format!("V{v}")
}

impl Case {
    /// Generate a case from the choices in `src`.
    pub fn generate(src: &mut Src<'_>) -> Case {
        let mut vars = Vec::new();
        for i in 0..1 + src.below(3) {
            let obs = match src.below(4) {
                0 | 1 => Obs::Bit,
                2 => Obs::Word(src.below(3) as u32),
                _ => Obs::None(Val::B(src.chance(4))),
            };
            vars.push(Var {
                name: format!("b{i}"),
                ty: Ty::Bool,
                obs,
                mode: false,
            });
        }
        // Word bits must differ between variables of the same word.
        let mut used_bits = Vec::new();
        for v in &mut vars {
            if let Obs::Word(b) = &mut v.obs {
                while used_bits.contains(b) {
                    *b += 1;
                }
                used_bits.push(*b);
            }
        }
        for i in 0..src.below(3) {
            let n = 2 + src.below(2) as u16;
            let obs = if src.chance(5) {
                Obs::State
            } else {
                Obs::None(Val::E(src.below(n as usize) as u16))
            };
            vars.push(Var {
                name: format!("e{i}"),
                ty: Ty::Enum(n),
                obs,
                mode: false,
            });
        }
        let with_fsm = src.chance(4);
        if with_fsm {
            let n = 2 + src.below(2) as u16;
            let obs = if src.chance(6) {
                Obs::State
            } else {
                Obs::None(Val::E(src.below(n as usize) as u16))
            };
            vars.push(Var {
                name: "m".into(),
                ty: Ty::Enum(n),
                obs,
                mode: true,
            });
        }
        let mut ctls = Vec::new();
        for i in 0..src.below(3) {
            ctls.push(Ctl {
                id: format!("btn{i}"),
                kind: Kind::Button,
            });
        }
        for i in 0..src.below(3) {
            ctls.push(Ctl {
                id: format!("sel{i}"),
                kind: Kind::Selector(2 + src.below(2) as u16),
            });
        }
        if src.chance(3) {
            ctls.push(Ctl {
                id: "tog0".into(),
                kind: Kind::Toggle,
            });
        }
        if src.chance(4) {
            ctls.push(Ctl {
                id: "ind0".into(),
                kind: Kind::Indicator,
            });
        }
        if with_fsm {
            let n = match vars.last().map(|v| &v.ty) {
                Some(Ty::Enum(n)) => *n,
                _ => 2,
            };
            ctls.push(Ctl {
                id: "msel".into(),
                kind: Kind::Selector(n),
            });
        }
        let mut case = Case {
            vars,
            ctls,
            symbols: Vec::new(),
            derived: Vec::new(),
            actions: Vec::new(),
            rules: Vec::new(),
            fsm: None,
            snap: Vec::new(),
            plan: Vec::new(),
        };
        case.gen_actions(src);
        case.symbols = case.interned();
        for _ in 0..src.below(3) {
            let p = case.gen_prop(src, 2, true, case.derived.len());
            case.derived.push(p);
        }
        // Guards are generated after the derived atoms so they may use them.
        case.gen_guards(src);
        for _ in 0..1 + src.below(2) {
            let r = case.gen_rule(src);
            case.rules.push(r);
        }
        if with_fsm {
            case.fsm = Some(case.gen_fsm(src));
        }
        case.gen_snapshot(src);
        case.gen_plan(src);
        case
    }

    fn mode_var(&self) -> Option<usize> {
        self.vars.iter().position(|v| v.mode)
    }

    /// The action keys a control can have; the FSM's mode selector gets one
    /// action per position and nothing else.
    fn gen_actions(&mut self, src: &mut Src<'_>) {
        use PrimitiveKind::*;
        let mut keys: Vec<(PrimitiveKind, Option<usize>, Option<String>)> = Vec::new();
        for (c, ctl) in self.ctls.iter().enumerate() {
            let mut mine: Vec<(PrimitiveKind, Option<usize>, Option<String>)> = Vec::new();
            match ctl.kind {
                Kind::Button => {
                    for a in ["press", "release"] {
                        mine.push((ControlTrigger, Some(c), Some(a.into())));
                    }
                    mine.push((ControlTrigger, Some(c), None));
                }
                Kind::Selector(_) if ctl.id == "msel" => {
                    for p in ctl.positions() {
                        keys.push((Selector, Some(c), Some(p)));
                    }
                    continue;
                }
                Kind::Selector(_) => {
                    for prim in [Selector, ModeSwitch] {
                        for p in ctl.positions() {
                            mine.push((prim, Some(c), Some(p)));
                        }
                        mine.push((prim, Some(c), None));
                    }
                }
                Kind::Toggle => {
                    mine.push((ControlTrigger, Some(c), Some("toggle".into())));
                    mine.push((ControlTrigger, Some(c), None));
                    for p in ctl.positions() {
                        mine.push((ModeSwitch, Some(c), Some(p)));
                    }
                    mine.push((ModeSwitch, Some(c), None));
                }
                Kind::Indicator => {
                    for k in CHECKS {
                        mine.push((SafetyCheck, Some(c), Some(k.into())));
                    }
                    mine.push((Observe, Some(c), None));
                }
            }
            for k in mine {
                if src.chance(5) {
                    keys.push(k);
                }
            }
        }
        if src.chance(5) {
            keys.push((Wait, None, None));
        }
        // Guards come later (they may read derived atoms); record the keys.
        for (prim, ctl, arg) in keys {
            self.actions.push(ActionDef {
                prim,
                ctl,
                arg,
                cases: Vec::new(),
            });
        }
    }

    fn gen_guards(&mut self, src: &mut Src<'_>) {
        let mode = self.mode_var();
        let n_derived = self.derived.len();
        for a in 0..self.actions.len() {
            let n_cases = 1 + src.below(3);
            let mut cases = Vec::new();
            for k in 0..n_cases {
                let when = (k + 1 < n_cases).then(|| self.gen_prop(src, 2, true, n_derived));
                let mut set = Vec::new();
                for v in 0..self.vars.len() {
                    if Some(v) == mode {
                        continue;
                    }
                    if src.chance(3) {
                        set.push((v, self.gen_effect(src, a, v)));
                    }
                }
                if let Some(m) = mode {
                    let act = &self.actions[a];
                    if act.ctl.is_some_and(|c| self.ctls[c].id == "msel") {
                        // The mode selector sets the mode in every case, so
                        // each declared transition can be taken.
                        let p = act.arg.as_deref().unwrap_or("V0");
                        let v = p[1..].parse::<u16>().unwrap_or(0);
                        set.push((m, Eff::Const(Val::E(v))));
                    } else if src.chance(1) {
                        set.push((m, self.gen_effect(src, a, m)));
                    }
                }
                cases.push(CaseDef { when, set });
            }
            self.actions[a].cases = cases;
        }
    }

    fn gen_effect(&self, src: &mut Src<'_>, a: usize, v: usize) -> Eff {
        let act = &self.actions[a];
        match self.vars[v].ty {
            Ty::Bool => Eff::Const(Val::B(src.chance(4))),
            Ty::Enum(n) => {
                // `$arg` takes the control's positions: allowed when each is
                // a value of the variable.
                let positions = act
                    .ctl
                    .map(|c| self.ctls[c].positions())
                    .unwrap_or_default();
                let arg_ok = matches!(
                    act.prim,
                    PrimitiveKind::Selector | PrimitiveKind::ModeSwitch
                ) && !positions.is_empty()
                    && positions.len() <= n as usize;
                if arg_ok && src.chance(3) {
                    Eff::Arg
                } else {
                    Eff::Const(Val::E(src.below(n as usize) as u16))
                }
            }
        }
    }

    /// The names a step parameter can be: positions, trigger verbs (when
    /// the panel has a button or toggle), check names of actions.
    fn interned(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        let mut add = |s: &str| {
            if !out.iter().any(|x| x == s) {
                out.push(s.to_string());
            }
        };
        for c in &self.ctls {
            for p in c.positions() {
                add(&p);
            }
            if matches!(c.kind, Kind::Button | Kind::Toggle) {
                for v in ["press", "release", "toggle"] {
                    add(v);
                }
            }
        }
        for a in &self.actions {
            if let Some(s) = &a.arg {
                add(s);
            }
        }
        out
    }

    fn gen_atom(&self, src: &mut Src<'_>, step_fields: bool, derived: usize) -> At {
        loop {
            // Variables half of the time, so that guards read the
            // (possibly unknown) state often.
            match src.below(if step_fields { 12 } else { 2 }) {
                0..=5 => {
                    let var = src.below(self.vars.len());
                    return match self.vars[var].ty {
                        Ty::Bool => At::Bool {
                            var,
                            value: src.chance(5),
                            form: src.below(2) as u8,
                        },
                        Ty::Enum(n) => At::Enum {
                            var,
                            value: src.below(n as usize) as u16,
                            neg: src.chance(2),
                        },
                    };
                }
                6 if derived > 0 => return At::Derived(src.below(derived)),
                6 => continue,
                7 => {
                    return At::Prim {
                        kind: *src.pick(&PrimitiveKind::ALL),
                        neg: src.chance(2),
                    };
                }
                8 if !self.ctls.is_empty() => {
                    return At::Ctl {
                        ctl: src.below(self.ctls.len()),
                        neg: src.chance(2),
                    };
                }
                9 if !self.symbols.is_empty() => {
                    return At::ArgSym {
                        sym: src.pick(&self.symbols).clone(),
                        neg: src.chance(2),
                    };
                }
                10 => {
                    return At::ArgNum {
                        op: *src.pick(&Op::ALL),
                        c: *src.pick(&NUMBERS),
                    };
                }
                11 => return At::Stepped,
                _ => continue,
            }
        }
    }

    fn gen_prop(&self, src: &mut Src<'_>, depth: usize, step_fields: bool, derived: usize) -> Prop {
        if depth == 0 || src.chance(4) {
            if src.below(16) == 0 {
                return Prop::Const(src.chance(4));
            }
            return Prop::Atom(self.gen_atom(src, step_fields, derived));
        }
        let sub = |src: &mut Src<'_>| Box::new(self.gen_prop(src, depth - 1, step_fields, derived));
        match src.below(4) {
            0 => Prop::Not(sub(src)),
            1 => Prop::And(sub(src), sub(src)),
            2 => Prop::Or(sub(src), sub(src)),
            _ => Prop::Implies(sub(src), sub(src)),
        }
    }

    /// An LTLf formula over at most three atoms, of future and past
    /// temporal depth at most 2 and bounds at most 1, so that every bad
    /// prefix is recognised by the continuations [`bad_prefix`] tries.
    fn gen_rule(&self, src: &mut Src<'_>) -> String {
        let pool: Vec<At> = (0..1 + src.below(3))
            .map(|_| self.gen_atom(src, true, self.derived.len()))
            .collect();
        self.gen_formula(src, &pool, 2, 3)
    }

    fn gen_formula(&self, src: &mut Src<'_>, pool: &[At], temporal: usize, size: usize) -> String {
        if size == 0 || src.chance(2) {
            if src.below(16) == 0 {
                return if src.chance(4) {
                    "true".into()
                } else {
                    "false".into()
                };
            }
            return self.ltl_atom(src.pick(pool));
        }
        let unary = [
            "!", "G", "F", "X", "WX", "Y", "Z", "O", "H", "F[0,1]", "G[0,1]", "O[0,1]", "H[0,1]",
            "F[1,1]",
        ];
        let binary = ["&", "|", "->", "U", "R", "W", "S", "M", "T", "U[0,1]"];
        let temporal_op = |op: &str| op != "!" && op != "&" && op != "|" && op != "->";
        if src.chance(4) {
            let mut op = *src.pick(&unary);
            if temporal == 0 && temporal_op(op) {
                op = "!";
            }
            let t = temporal - usize::from(temporal_op(op));
            let inner = self.gen_formula(src, pool, t, size - 1);
            format!("{op} ({inner})")
        } else {
            let mut op = *src.pick(&binary);
            if temporal == 0 && temporal_op(op) {
                op = "&";
            }
            let t = temporal - usize::from(temporal_op(op));
            let l = self.gen_formula(src, pool, t, size - 1);
            let r = self.gen_formula(src, pool, t, size - 1);
            format!("(({l}) {op} ({r}))")
        }
    }

    fn gen_fsm(&self, src: &mut Src<'_>) -> Fsm {
        let var = self.mode_var().expect("the fsm case has a mode variable");
        let values = match self.vars[var].ty {
            Ty::Enum(n) => n,
            Ty::Bool => 2,
        };
        let msel = self.ctls.iter().position(|c| c.id == "msel");
        let mut classes: Vec<Class> = (0..values)
            .map(|v| Class {
                id: format!("to_v{v}"),
                prim: None,
                ctl: msel,
                arg: Some(value_name(v)),
            })
            .collect();
        // Classes of other actions: by control, or the exact key.
        for a in &self.actions {
            if a.ctl == msel || !src.chance(3) {
                continue;
            }
            let exact = src.chance(4);
            let id = format!("k{}", classes.len());
            classes.push(Class {
                id,
                prim: exact.then_some(a.prim),
                ctl: a.ctl,
                arg: if exact { a.arg.clone() } else { None },
            });
        }
        let mut transitions = Vec::new();
        for from in 0..values {
            for to in 0..values {
                if from != to && src.chance(6) {
                    let mut by = vec![to as usize];
                    if classes.len() > values as usize && src.chance(2) {
                        by.push(values as usize + src.below(classes.len() - values as usize));
                    }
                    transitions.push((from, to, by));
                }
            }
        }
        let declared = |t: &[(u16, u16, Vec<usize>)], a: u16, b: u16| {
            t.iter().any(|(x, y, _)| *x == a && *y == b)
        };
        let mut via = None;
        if values == 3 && src.chance(4) {
            let (a, b, c) = (
                src.below(3) as u16,
                src.below(3) as u16,
                src.below(3) as u16,
            );
            if a != b && b != c && a != c {
                // a → c through b: both legs declared, the direct one not.
                for (x, y) in [(a, b), (b, c)] {
                    if !declared(&transitions, x, y) {
                        transitions.push((x, y, vec![y as usize]));
                    }
                }
                transitions.retain(|(x, y, _)| !(*x == a && *y == c));
                via = Some((a, c, b));
            }
        }
        // Forbid and guard entries on the other classes: on the mode
        // selector's they could make a declared transition untakeable,
        // which the loader rejects.
        let others = values as usize..classes.len();
        let mut forbids = Vec::new();
        let mut guards = Vec::new();
        if !others.is_empty() {
            for _ in 0..src.below(3) {
                let k = others.start + src.below(others.len());
                forbids.push((vec![k], src.below(values as usize) as u16, src.chance(3)));
            }
            for _ in 0..src.below(3) {
                let k = others.start + src.below(others.len());
                let cond = self.gen_prop(src, 1, false, 0);
                guards.push((vec![k], cond, src.chance(4)));
            }
        }
        Fsm {
            var,
            classes,
            transitions,
            via,
            forbids,
            guards,
        }
    }

    fn gen_snapshot(&mut self, src: &mut Src<'_>) {
        // Mostly trusted observations (bare, or at or above the threshold);
        // one in sixteen has a confidence below it.
        let mut confidences = vec![None; 8];
        confidences.extend([Some(1.0), Some(0.95), Some(THRESHOLD), Some(THRESHOLD)]);
        confidences.extend([Some(1.0), Some(0.99), Some(0.91), Some(0.5)]);
        let mut word_state: Option<SnapObs> = None;
        for v in 0..self.vars.len() {
            let var = &self.vars[v];
            let random_value = |src: &mut Src<'_>| match var.ty {
                Ty::Bool => Val::B(src.chance(4)),
                Ty::Enum(n) => Val::E(src.below(n as usize) as u16),
            };
            let how = match var.obs {
                Obs::None(_) => SnapObs::NotObserved,
                Obs::Word(_) => {
                    // One observation of the whole word, drawn once.
                    if word_state.is_none() {
                        word_state = Some(match src.below(64) {
                            0 => SnapObs::Missing,
                            1 => SnapObs::Unreadable,
                            _ => {
                                SnapObs::Value(Val::E(src.below(8) as u16), *src.pick(&confidences))
                            }
                        });
                    }
                    SnapObs::NotObserved
                }
                Obs::Bit | Obs::State => match src.below(64) {
                    0 => SnapObs::Missing,
                    1 => SnapObs::Unreadable,
                    _ => SnapObs::Value(random_value(src), *src.pick(&confidences)),
                },
            };
            self.snap.push(how);
        }
        // The word's observation is stored on its first variable.
        if let Some(w) = word_state
            && let Some(v) = self.vars.iter().position(|v| matches!(v.obs, Obs::Word(_)))
        {
            self.snap[v] = w;
        }
        // In three cases of eight one observation is deliberately
        // ambiguous, so that guards reading it fork Trans.
        let observed: Vec<usize> = (0..self.vars.len())
            .filter(|&v| matches!(self.snap[v], SnapObs::Value(..)))
            .collect();
        if !observed.is_empty() && src.chance(3) {
            let v = *src.pick(&observed);
            if let SnapObs::Value(x, _) = self.snap[v] {
                self.snap[v] = SnapObs::Value(x, Some(0.5));
            }
        }
    }

    /// The steps a plan is drawn from: those that fit their control (they
    /// resolve when the model has an action for them), and, rarely, steps
    /// that cannot resolve (unknown control, wrong primitive, position or
    /// check name).
    fn gen_plan(&mut self, src: &mut Src<'_>) {
        let mut good = Vec::new();
        for c in &self.ctls {
            let id = c.id.as_str();
            match c.kind {
                Kind::Button => {
                    good.push(Step::press(id));
                    good.push(Step::release(id));
                }
                Kind::Selector(_) => {
                    for p in c.positions() {
                        good.push(Step::selector(id, p.clone()));
                        good.push(Step::mode_switch(id, p));
                    }
                }
                Kind::Toggle => {
                    good.push(Step::toggle(id));
                    for p in c.positions() {
                        good.push(Step::mode_switch(id, p));
                    }
                }
                Kind::Indicator => {
                    good.push(Step::observe(id));
                    for k in CHECKS {
                        good.push(Step::safety_check(id, k));
                    }
                }
            }
        }
        for x in NUMBERS {
            good.push(Step::wait(x));
        }
        let mut bad = vec![Step::press("ghost"), Step::safety_check("ind0", "unheard")];
        for c in &self.ctls {
            bad.push(Step::selector(c.id.as_str(), "V7"));
            bad.push(Step::observe(c.id.as_str()));
            bad.push(Step::toggle(c.id.as_str()));
        }
        // Steps the model cannot resolve (those of no action, and the bad
        // ones) are rare, so that most plans are verified.
        let (resolvable, unresolvable): (Vec<Step>, Vec<Step>) =
            good.into_iter().partition(|s| self.resolve(s).is_some());
        bad.extend(unresolvable);
        for _ in 0..src.below(9) {
            let s = if resolvable.is_empty() || src.below(32) == 0 {
                src.pick(&bad).clone()
            } else {
                src.pick(&resolvable).clone()
            };
            self.plan.push(s);
        }
    }
}

// ------------------------------------------------------------------ rendering

impl Case {
    fn ir_atom(&self, a: &At) -> String {
        match a {
            At::Bool { var, value, form } => {
                let n = &self.vars[*var].name;
                match (value, form) {
                    (true, 0) => n.clone(),
                    (true, _) => format!("{n} == true"),
                    (false, 0) => format!("{n} == false"),
                    (false, _) => format!("{n} != true"),
                }
            }
            _ => self.ltl_atom(a),
        }
    }

    /// The atom in the syntax both the IR and the LTL crate read (booleans
    /// as `b` or `!b`).
    fn ltl_atom(&self, a: &At) -> String {
        let ne = |neg: bool| if neg { "!=" } else { "==" };
        match a {
            At::Bool { var, value, .. } => {
                let n = &self.vars[*var].name;
                if *value { n.clone() } else { format!("!{n}") }
            }
            At::Enum { var, value, neg } => {
                format!(
                    "{} {} {}",
                    self.vars[*var].name,
                    ne(*neg),
                    value_name(*value)
                )
            }
            At::Prim { kind, neg } => format!("prim {} {}", ne(*neg), kind.name()),
            At::Ctl { ctl, neg } => format!("ctl {} {}", ne(*neg), self.ctls[*ctl].id),
            At::ArgSym { sym, neg } => format!("arg {} {sym}", ne(*neg)),
            At::ArgNum { op, c } => format!("arg {} {c}", op.text()),
            At::Stepped => "stepped".into(),
            At::Derived(i) => format!("d{i}"),
        }
    }

    fn prop_text(&self, p: &Prop) -> String {
        match p {
            Prop::Const(b) => b.to_string(),
            Prop::Atom(a) => format!("({})", self.ir_atom(a)),
            Prop::Not(q) => format!("!({})", self.prop_text(q)),
            Prop::And(a, b) => format!("({} & {})", self.prop_text(a), self.prop_text(b)),
            Prop::Or(a, b) => format!("({} | {})", self.prop_text(a), self.prop_text(b)),
            Prop::Implies(a, b) => format!("({} -> {})", self.prop_text(a), self.prop_text(b)),
        }
    }

    fn val_text(&self, var: usize, v: Val) -> String {
        match v {
            Val::B(b) => b.to_string(),
            Val::E(i) => format!("\"{}\"", value_name(i)),
            Val::Unknown => unreachable!("constants are known: {:?}", self.vars[var]),
        }
    }

    /// The panel spec, as a human would write it.
    pub fn toml(&self) -> String {
        let mut t = String::new();
        let w = &mut t;
        let _ = writeln!(
            w,
            "[panel]\nname = \"gen\"\ntitle = \"generated\"\nconfidence_threshold = {THRESHOLD}\n"
        );
        let _ = writeln!(
            w,
            "[[clause]]\nid = \"C-1\"\ndocument = \"manual\"\nsection = \"1\"\ntext = \"A clause.\"\n"
        );
        for v in &self.vars {
            let _ = writeln!(w, "[[variable]]\nname = \"{}\"", v.name);
            match v.ty {
                Ty::Bool => {
                    let _ = writeln!(w, "type = \"bool\"");
                }
                Ty::Enum(n) => {
                    let vals: Vec<String> =
                        (0..n).map(|i| format!("\"{}\"", value_name(i))).collect();
                    let _ = writeln!(w, "type = \"enum\"\nvalues = [{}]", vals.join(", "));
                }
            }
            let _ = writeln!(w, "role = \"{}\"", if v.mode { "mode" } else { "state" });
            match &v.obs {
                Obs::Bit => {
                    let _ = writeln!(w, "observe = \"bit\"");
                }
                Obs::State => {
                    let _ = writeln!(w, "observe = \"state\"");
                }
                Obs::Word(b) => {
                    let _ = writeln!(w, "observe = \"word\"\nword = \"w0\"\nbit = {b}");
                }
                Obs::None(init) => {
                    let text = match init {
                        Val::B(b) => b.to_string(),
                        Val::E(i) => format!("\"{}\"", value_name(*i)),
                        Val::Unknown => "\"?\"".into(),
                    };
                    let _ = writeln!(w, "observe = \"none\"\ninitial = {text}");
                }
            }
            let _ = writeln!(w);
        }
        for c in &self.ctls {
            let _ = writeln!(w, "[[control]]\nid = \"{}\"", c.id);
            match c.kind {
                Kind::Button => {
                    let _ = writeln!(w, "kind = \"button\"");
                }
                Kind::Selector(_) | Kind::Toggle => {
                    let kind = if c.kind == Kind::Toggle {
                        "toggle"
                    } else {
                        "selector"
                    };
                    let ps: Vec<String> =
                        c.positions().iter().map(|p| format!("\"{p}\"")).collect();
                    let _ = writeln!(w, "kind = \"{kind}\"\npositions = [{}]", ps.join(", "));
                }
                Kind::Indicator => {
                    let _ = writeln!(w, "kind = \"indicator\"\nshows = \"{}\"", self.vars[0].name);
                }
            }
            let _ = writeln!(w);
        }
        for (i, d) in self.derived.iter().enumerate() {
            let _ = writeln!(
                w,
                "[[atom]]\nname = \"d{i}\"\ndef = \"{}\"\n",
                self.prop_text(d)
            );
        }
        for a in &self.actions {
            let _ = writeln!(w, "[[action]]\nprimitive = \"{}\"", a.prim.name());
            if let Some(c) = a.ctl {
                let _ = writeln!(w, "control = \"{}\"", self.ctls[c].id);
            }
            if let Some(s) = &a.arg {
                let _ = writeln!(w, "arg = \"{s}\"");
            }
            let _ = writeln!(w, "cases = [");
            for c in &a.cases {
                let sets: Vec<String> = c
                    .set
                    .iter()
                    .map(|(v, e)| {
                        let val = match e {
                            Eff::Arg => "\"$arg\"".to_string(),
                            Eff::Const(x) => self.val_text(*v, *x),
                        };
                        format!("{} = {val}", self.vars[*v].name)
                    })
                    .collect();
                let set = format!("set = {{ {} }}", sets.join(", "));
                match &c.when {
                    Some(p) => {
                        let _ = writeln!(w, "  {{ when = \"{}\", {set} }},", self.prop_text(p));
                    }
                    None => {
                        let _ = writeln!(w, "  {{ {set} }},");
                    }
                }
            }
            let _ = writeln!(w, "]\n");
        }
        for (i, r) in self.rules.iter().enumerate() {
            let _ = writeln!(
                w,
                "[[rule]]\nid = \"R-{}\"\nformula = \"{r}\"\nclauses = [\"C-1\"]\nexplain = \"rule {}\"\n",
                i + 1,
                i + 1
            );
        }
        if let Some(f) = &self.fsm {
            self.fsm_toml(f, w);
        }
        t
    }

    fn fsm_toml(&self, f: &Fsm, w: &mut String) {
        let m = &self.vars[f.var].name;
        let _ = writeln!(w, "[fsm]\n");
        for c in &f.classes {
            let _ = writeln!(w, "[[fsm.action]]\nid = \"{}\"", c.id);
            // A class without a control is the `wait` step's.
            let prim = c.prim.or(c.ctl.is_none().then_some(PrimitiveKind::Wait));
            if let Some(p) = prim {
                let _ = writeln!(w, "primitive = \"{}\"", p.name());
            }
            if let Some(k) = c.ctl {
                let _ = writeln!(w, "control = \"{}\"", self.ctls[k].id);
            }
            if let Some(a) = &c.arg {
                let _ = writeln!(w, "arg = \"{a}\"");
            }
            let _ = writeln!(w);
        }
        let _ = writeln!(
            w,
            "[[fsm.mode]]\nvariable = \"{m}\"\nid = \"M-MODE\"\nclauses = [\"C-1\"]\n"
        );
        for (from, to, by) in &f.transitions {
            let by: Vec<String> = by
                .iter()
                .map(|&k| format!("\"{}\"", f.classes[k].id))
                .collect();
            let _ = writeln!(
                w,
                "[[fsm.transition]]\nid = \"T-{from}-{to}\"\nvariable = \"{m}\"\nfrom = \"{}\"\nto = \"{}\"\nby = [{}]\nclauses = [\"C-1\"]\n",
                value_name(*from),
                value_name(*to),
                by.join(", ")
            );
        }
        if let Some((a, c, b)) = f.via {
            let _ = writeln!(
                w,
                "[[fsm.via]]\nid = \"V-{a}-{c}\"\nvariable = \"{m}\"\nfrom = \"{}\"\nto = \"{}\"\nvia = \"{}\"\nclauses = [\"C-1\"]\n",
                value_name(a),
                value_name(c),
                value_name(b)
            );
        }
        for (i, (classes, mode, unless)) in f.forbids.iter().enumerate() {
            let cs: Vec<String> = classes
                .iter()
                .map(|&k| format!("\"{}\"", f.classes[k].id))
                .collect();
            let key = if *unless { "unless" } else { "in" };
            let _ = writeln!(
                w,
                "[[fsm.forbid]]\nid = \"F-{i}\"\nactions = [{}]\n{key} = \"{m} == {}\"\nclauses = [\"C-1\"]\n",
                cs.join(", "),
                value_name(*mode)
            );
        }
        for (i, (classes, cond, interlock)) in f.guards.iter().enumerate() {
            let cs: Vec<String> = classes
                .iter()
                .map(|&k| format!("\"{}\"", f.classes[k].id))
                .collect();
            let key = if *interlock {
                "interlock"
            } else {
                "permissive"
            };
            let _ = writeln!(
                w,
                "[[fsm.guard]]\nid = \"G-{i}\"\nactions = [{}]\n{key} = \"{}\"\nclauses = [\"C-1\"]\n",
                cs.join(", "),
                self.prop_text(cond)
            );
        }
    }

    /// The snapshot as JSON (the form perception writes).
    pub fn snapshot_json(&self) -> String {
        let mut bits = Vec::new();
        let mut states = Vec::new();
        let mut words = Vec::new();
        for (v, how) in self.vars.iter().zip(&self.snap) {
            let (section, key) = match v.obs {
                Obs::Bit => (&mut bits, v.name.clone()),
                Obs::State => (&mut states, v.name.clone()),
                Obs::Word(_) => (&mut words, "w0".to_string()),
                Obs::None(_) => continue,
            };
            let value = |x: Val| match (x, &v.obs) {
                (Val::E(i), Obs::Word(_)) => i.to_string(),
                (Val::B(b), _) => b.to_string(),
                (Val::E(i), _) => format!("\"{}\"", value_name(i)),
                (Val::Unknown, _) => "null".into(),
            };
            match how {
                SnapObs::NotObserved | SnapObs::Missing => {}
                SnapObs::Unreadable => section.push(format!("\"{key}\": null")),
                SnapObs::Value(x, None) => section.push(format!("\"{key}\": {}", value(*x))),
                SnapObs::Value(x, Some(c)) => section.push(format!(
                    "\"{key}\": {{\"value\": {}, \"confidence\": {c}}}",
                    value(*x)
                )),
            }
        }
        format!(
            "{{\"panel\": \"gen\", \"bits\": {{{}}}, \"states\": {{{}}}, \"words\": {{{}}}}}",
            bits.join(", "),
            states.join(", "),
            words.join(", ")
        )
    }

    /// The same snapshot made with the IR's builder.
    pub fn snapshot_built(&self) -> Snapshot {
        use panelshield_ir::Section;
        let mut b = Snapshot::builder().panel("gen");
        for (v, how) in self.vars.iter().zip(&self.snap) {
            let (section, key) = match v.obs {
                Obs::Bit => (Section::Bits, v.name.as_str()),
                Obs::State => (Section::States, v.name.as_str()),
                Obs::Word(_) => (Section::Words, "w0"),
                Obs::None(_) => continue,
            };
            let (x, c) = match how {
                SnapObs::NotObserved | SnapObs::Missing => continue,
                SnapObs::Unreadable => {
                    b = b.unreadable(section, key);
                    continue;
                }
                SnapObs::Value(x, c) => (*x, *c),
            };
            b = match (section, x) {
                (Section::Words, Val::E(i)) => b.word(key, u64::from(i)),
                (_, Val::B(bit)) => b.bit(key, bit),
                (_, Val::E(i)) => b.state(key, value_name(i)),
                _ => b,
            };
            if let Some(c) = c {
                b = b.confidence(c);
            }
        }
        b.build().expect("the generated snapshot is well formed")
    }

    /// A readable dump for failure messages.
    pub fn describe(&self) -> String {
        format!(
            "--- spec ---\n{}\n--- snapshot ---\n{}\n--- plan ---\n{}",
            self.toml(),
            self.snapshot_json(),
            self.plan
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join("\n")
        )
    }
}

// ------------------------------------------------------------------ the reference

/// The facts of the step that produced a state, as the reference sees them.
#[derive(Clone, Debug)]
struct Facts {
    prim: PrimitiveKind,
    ctl: Option<usize>,
    arg: StepArg,
}

#[derive(Clone, Debug)]
enum StepArg {
    None,
    Sym(String),
    Num(f64),
}

fn kleene_and(a: Tri, b: Tri) -> Tri {
    match (a, b) {
        (Tri::False, _) | (_, Tri::False) => Tri::False,
        (Tri::True, Tri::True) => Tri::True,
        _ => Tri::Unknown,
    }
}

fn kleene_not(a: Tri) -> Tri {
    match a {
        Tri::True => Tri::False,
        Tri::False => Tri::True,
        Tri::Unknown => Tri::Unknown,
    }
}

fn kleene_or(a: Tri, b: Tri) -> Tri {
    kleene_not(kleene_and(kleene_not(a), kleene_not(b)))
}

fn xor(t: Tri, neg: bool) -> Tri {
    if neg { kleene_not(t) } else { t }
}

impl Case {
    fn eval_atom(&self, a: &At, s: &[Val], f: Option<&Facts>) -> Tri {
        match a {
            At::Bool { var, value, .. } => match s[*var] {
                Val::B(b) => Tri::from(b == *value),
                _ => Tri::Unknown,
            },
            At::Enum { var, value, neg } => match s[*var] {
                Val::E(v) => xor(Tri::from(v == *value), *neg),
                _ => Tri::Unknown,
            },
            // At s0 no step produced the state: `prim == p` is false and
            // `prim != p` true (likewise `ctl`, `arg == NAME`).
            At::Prim { kind, neg } => xor(Tri::from(f.is_some_and(|f| f.prim == *kind)), *neg),
            At::Ctl { ctl, neg } => xor(Tri::from(f.is_some_and(|f| f.ctl == Some(*ctl))), *neg),
            At::ArgSym { sym, neg } => xor(
                Tri::from(f.is_some_and(|f| matches!(&f.arg, StepArg::Sym(x) if x == sym))),
                *neg,
            ),
            // A numeric comparison of the parameter holds only for a step
            // with a numeric parameter.
            At::ArgNum { op, c } => {
                Tri::from(f.is_some_and(|f| matches!(f.arg, StepArg::Num(x) if op.holds(x, *c))))
            }
            At::Stepped => Tri::from(f.is_some()),
            At::Derived(i) => self.eval(&self.derived[*i], s, f),
        }
    }

    fn eval(&self, p: &Prop, s: &[Val], f: Option<&Facts>) -> Tri {
        match p {
            Prop::Const(b) => Tri::from(*b),
            Prop::Atom(a) => self.eval_atom(a, s, f),
            Prop::Not(q) => kleene_not(self.eval(q, s, f)),
            Prop::And(a, b) => kleene_and(self.eval(a, s, f), self.eval(b, s, f)),
            Prop::Or(a, b) => kleene_or(self.eval(a, s, f), self.eval(b, s, f)),
            Prop::Implies(a, b) => kleene_or(kleene_not(self.eval(a, s, f)), self.eval(b, s, f)),
        }
    }

    /// Abs: the initial state and the variables it made unknown.
    fn abs(&self) -> (Vec<Val>, Vec<usize>) {
        let word = self
            .vars
            .iter()
            .position(|v| matches!(v.obs, Obs::Word(_)))
            .map(|i| self.snap[i]);
        let mut s = Vec::new();
        let mut amb = Vec::new();
        for (i, (v, how)) in self.vars.iter().zip(&self.snap).enumerate() {
            let how = match v.obs {
                Obs::None(init) => {
                    s.push(init);
                    continue;
                }
                Obs::Word(_) => word.unwrap_or(SnapObs::Missing),
                _ => *how,
            };
            let val = match how {
                SnapObs::Value(_, Some(c)) if c < THRESHOLD => None,
                SnapObs::Value(x, _) => Some(match (x, &v.obs) {
                    (Val::E(w), Obs::Word(bit)) => Val::B((w >> bit) & 1 == 1),
                    (x, _) => x,
                }),
                _ => None,
            };
            match val {
                Some(x) => s.push(x),
                None => {
                    s.push(Val::Unknown);
                    amb.push(i);
                }
            }
        }
        (s, amb)
    }

    /// The action that gives `step` its semantics, or `None` when the step
    /// cannot be resolved.
    fn resolve(&self, step: &Step) -> Option<(usize, Facts)> {
        let prim = step.primitive();
        let ctl = match step.control() {
            None => None,
            Some(id) => {
                let c = self.ctls.iter().position(|c| c.id == id)?;
                if !self.ctls[c].takes(prim) {
                    return None;
                }
                Some(c)
            }
        };
        let arg = match step.arg() {
            None => StepArg::None,
            Some(ArgRef::Number(x)) => StepArg::Num(x),
            Some(ArgRef::Name(s)) => {
                if !self.symbols.iter().any(|x| x == s) {
                    return None;
                }
                if matches!(prim, PrimitiveKind::Selector | PrimitiveKind::ModeSwitch)
                    && !ctl.is_some_and(|c| self.ctls[c].positions().iter().any(|p| p == s))
                {
                    return None;
                }
                StepArg::Sym(s.to_string())
            }
        };
        let sym = match &arg {
            StepArg::Sym(s) => Some(s.as_str()),
            _ => None,
        };
        let find = |want: Option<&str>| {
            self.actions
                .iter()
                .position(|a| a.prim == prim && a.ctl == ctl && a.arg.as_deref() == want)
        };
        let action = sym.and_then(|s| find(Some(s))).or_else(|| find(None))?;
        Some((action, Facts { prim, ctl, arg }))
    }

    /// Trans, in its set form: the join of the outcomes of every case that
    /// may apply.
    fn trans(&self, s: &[Val], action: usize, f: &Facts) -> Vec<Val> {
        let mut result: Option<Vec<Val>> = None;
        let mut earlier_may_fail = true;
        for c in &self.actions[action].cases {
            if !earlier_may_fail {
                break;
            }
            let g = c
                .when
                .as_ref()
                .map_or(Tri::True, |p| self.eval(p, s, Some(f)));
            if g != Tri::False {
                let mut out = s.to_vec();
                for (v, e) in &c.set {
                    out[*v] = match e {
                        Eff::Const(x) => *x,
                        Eff::Arg => match &f.arg {
                            StepArg::Sym(p) => match (p.strip_prefix('V'), &self.vars[*v].ty) {
                                (Some(k), Ty::Enum(n)) => match k.parse::<u16>() {
                                    Ok(k) if k < *n => Val::E(k),
                                    _ => Val::Unknown,
                                },
                                _ => Val::Unknown,
                            },
                            _ => Val::Unknown,
                        },
                    };
                }
                result = Some(match result {
                    None => out,
                    Some(r) => r.iter().zip(&out).map(|(a, b)| a.join(*b)).collect(),
                });
            }
            // The next case is reached only if this guard may be false.
            earlier_may_fail = g != Tri::True;
        }
        result.unwrap_or_else(|| s.to_vec())
    }

    fn class_matches(&self, c: &Class, f: &Facts) -> bool {
        c.prim.is_none_or(|p| p == f.prim)
            && c.ctl == f.ctl
            && c.arg
                .as_ref()
                .is_none_or(|a| matches!(&f.arg, StepArg::Sym(s) if s == a))
    }

    /// AutoCheck by direct lookup in the table, in the documented order.
    fn fsm_violations(
        &self,
        fsm: &Fsm,
        states: &[Vec<Val>],
        facts: &[Facts],
    ) -> Vec<(usize, String)> {
        let mode = |s: &[Val]| match s[fsm.var] {
            Val::E(v) => Some(v),
            _ => None,
        };
        let mut out = Vec::new();
        if mode(&states[0]).is_none() {
            out.push((0, "M-MODE".to_string()));
        }
        for (j, f) in facts.iter().enumerate() {
            let j = j + 1;
            let (pre, post) = (&states[j - 1], &states[j]);
            let Some(a) = mode(pre) else { continue };
            let in_class =
                |ks: &[usize]| ks.iter().any(|&k| self.class_matches(&fsm.classes[k], f));
            for (i, (ks, m, unless)) in fsm.forbids.iter().enumerate() {
                if in_class(ks) && ((a == *m) != *unless) {
                    out.push((j, format!("F-{i}")));
                }
            }
            for (i, (ks, cond, interlock)) in fsm.guards.iter().enumerate() {
                if !in_class(ks) {
                    continue;
                }
                let bad = match self.eval(cond, pre, None) {
                    Tri::Unknown => true,
                    Tri::True => *interlock,
                    Tri::False => !*interlock,
                };
                if bad {
                    out.push((j, format!("G-{i}")));
                }
            }
            let Some(b) = mode(post) else {
                out.push((j, "M-MODE".to_string()));
                continue;
            };
            if a == b {
                continue;
            }
            if let Some((x, y, _)) = fsm.via
                && (x, y) == (a, b)
            {
                out.push((j, format!("V-{a}-{b}")));
                continue;
            }
            match fsm.transitions.iter().find(|(x, y, _)| (*x, *y) == (a, b)) {
                None => out.push((j, "M-MODE".to_string())),
                Some((_, _, by)) if !in_class(by) => out.push((j, format!("T-{a}-{b}"))),
                Some(_) => {}
            }
        }
        out
    }
}

/// The longest continuation [`bad_prefix`] tries, by number of atoms.
fn max_continuation(atoms: usize) -> usize {
    match atoms {
        0 | 1 => 6,
        2 => 5,
        _ => 4,
    }
}

/// Is `prefix` bad for `f`: does no continuation (including the empty one)
/// make the formula true at step 0? Continuations are two-valued (Kleene
/// logic is monotone in information, so unknowns cannot help) and at most
/// [`max_continuation`] steps long; the generated formulas (temporal depth
/// at most 2, bounds at most 1, at most three atoms) need fewer.
fn bad_prefix(f: &ltl::Formula, prefix: &[Vec<Tri>]) -> bool {
    let m = f.atoms().len();
    let letters: Vec<Vec<Tri>> = (0..1usize << m)
        .map(|bits| (0..m).map(|k| Tri::from(bits >> k & 1 == 1)).collect())
        .collect();
    let mut trace = prefix.to_vec();
    fn search(
        f: &ltl::Formula,
        trace: &mut Vec<Vec<Tri>>,
        letters: &[Vec<Tri>],
        left: usize,
    ) -> bool {
        let ev = ltl::evaluate(f, trace).expect("non-empty trace");
        if ev.get(f.root(), 0) == Tri::True {
            return true;
        }
        if left == 0 {
            return false;
        }
        for l in letters {
            trace.push(l.clone());
            let found = search(f, trace, letters, left - 1);
            trace.pop();
            if found {
                return true;
            }
        }
        false
    }
    // Iterative deepening: short witnesses are found first.
    !(0..=max_continuation(m)).any(|k| search(f, &mut trace, &letters, k))
}

/// What the reference expects of `Shield::verify`.
#[derive(Debug, PartialEq)]
pub enum Expected {
    /// The plan is refused: these 1-based steps do not resolve.
    Refused(Vec<usize>),
    /// A report with these violations, sorted.
    Report(Vec<(usize, Tag, String)>),
}

impl Case {
    /// The naive reference's verdict.
    pub fn expected(&self) -> Expected {
        let (states, facts, amb) = match self.reference_run() {
            Ok(r) => r,
            Err(bad) => return Expected::Refused(bad),
        };
        let mut out: Vec<(usize, Tag, String)> = amb
            .iter()
            .map(|_| (0, Tag::Init, "INIT-AMBIGUOUS".to_string()))
            .collect();
        let table: Vec<(ltl::Atom, At)> = self
            .rule_atoms()
            .into_iter()
            .filter_map(|b| {
                let g = ltl::parse(&self.ltl_atom_positive(&b)).expect("atom parses");
                g.atoms().first().cloned().map(|a| (a, b))
            })
            .collect();
        for (r, text) in self.rules.iter().enumerate() {
            let f = ltl::parse(text).expect("generated rules parse");
            // Each formula atom is one of the generator's atoms.
            let atoms: Vec<At> = f
                .atoms()
                .iter()
                .map(|a| {
                    table
                        .iter()
                        .find(|(x, _)| x == a)
                        .map(|(_, b)| b.clone())
                        .unwrap_or_else(|| panic!("atom {a} of {text} is not generated"))
                })
                .collect();
            let trace: Vec<Vec<Tri>> = states
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let fa = i.checked_sub(1).map(|j| &facts[j]);
                    atoms.iter().map(|a| self.eval_atom(a, s, fa)).collect()
                })
                .collect();
            let verdict = ltl::holds(&f, &trace, 0).expect("non-empty trace");
            if verdict == Tri::True {
                continue;
            }
            let idx = (0..trace.len())
                .find(|&i| bad_prefix(&f, &trace[..=i]))
                .unwrap_or(trace.len() - 1);
            out.push((idx, Tag::Ltl, format!("R-{}", r + 1)));
        }
        if let Some(fsm) = &self.fsm {
            for (j, id) in self.fsm_violations(fsm, &states, &facts) {
                out.push((j, Tag::Fsm, id));
            }
        }
        out.sort();
        Expected::Report(out)
    }

    /// The reference run: every state, the facts of every step and the
    /// variables Abs made unknown; or the 1-based steps that do not resolve.
    #[allow(clippy::type_complexity)]
    fn reference_run(&self) -> Result<(Vec<Vec<Val>>, Vec<Facts>, Vec<usize>), Vec<usize>> {
        let mut resolved = Vec::new();
        let mut bad = Vec::new();
        for (i, s) in self.plan.iter().enumerate() {
            match self.resolve(s) {
                Some(r) => resolved.push(r),
                None => bad.push(i + 1),
            }
        }
        if !bad.is_empty() {
            return Err(bad);
        }
        let (s0, amb) = self.abs();
        let mut states = vec![s0];
        let mut facts = Vec::new();
        for (a, f) in resolved {
            let next = self.trans(states.last().expect("s0"), a, &f);
            states.push(next);
            facts.push(f);
        }
        Ok((states, facts, amb))
    }

    /// Every atom the generator may have put in a rule, in the positive form
    /// the LTL crate tables (`!b` is the atom `b` under a negation).
    fn rule_atoms(&self) -> Vec<At> {
        let mut out = Vec::new();
        for (var, v) in self.vars.iter().enumerate() {
            match v.ty {
                Ty::Bool => out.push(At::Bool {
                    var,
                    value: true,
                    form: 0,
                }),
                Ty::Enum(n) => {
                    for value in 0..n {
                        for neg in [false, true] {
                            out.push(At::Enum { var, value, neg });
                        }
                    }
                }
            }
        }
        for neg in [false, true] {
            for kind in PrimitiveKind::ALL {
                out.push(At::Prim { kind, neg });
            }
            for ctl in 0..self.ctls.len() {
                out.push(At::Ctl { ctl, neg });
            }
            for sym in &self.symbols {
                out.push(At::ArgSym {
                    sym: sym.clone(),
                    neg,
                });
            }
        }
        for op in Op::ALL {
            for c in NUMBERS {
                out.push(At::ArgNum { op, c });
            }
        }
        out.push(At::Stepped);
        for i in 0..self.derived.len() {
            out.push(At::Derived(i));
        }
        out
    }

    fn ltl_atom_positive(&self, a: &At) -> String {
        match a {
            At::Bool { var, .. } => self.vars[*var].name.clone(),
            _ => self.ltl_atom(a),
        }
    }

    /// Load the panel, verify, compare with the reference. `Err` describes
    /// the disagreement (with the whole case).
    pub fn check(&self) -> Result<(), String> {
        let text = self.toml();
        let fail = |what: String| Err(format!("{what}\n{}", self.describe()));
        let panel = match Panel::from_toml("gen.toml", &text) {
            Ok(p) => p,
            Err(d) => return fail(format!("the generated spec does not load:\n{d}")),
        };
        let mut shield = match Shield::new(panel) {
            Ok(s) => s,
            Err(d) => return fail(format!("the generated rule base does not compile:\n{d}")),
        };
        let z = match Snapshot::from_json(&self.snapshot_json()) {
            Ok(z) => z,
            Err(e) => return fail(format!("the generated snapshot does not parse: {e}")),
        };
        if z != self.snapshot_built() {
            return fail("the snapshot builder and the JSON form differ".into());
        }
        let plan = Plan::new(self.plan.clone());
        // Abs and Trans themselves: the model's run, state by state.
        if let Ok((states, _, amb)) = self.reference_run() {
            let model = &shield.panel().model;
            let (s0, ambiguous) = match model.abstract_snapshot(&z) {
                Ok(x) => x,
                Err(e) => return fail(format!("the snapshot is refused: {e}")),
            };
            let names: Vec<&str> = amb.iter().map(|&v| self.vars[v].name.as_str()).collect();
            let got: Vec<&str> = ambiguous.iter().map(|a| a.variable.as_str()).collect();
            if names != got {
                return fail(format!("ambiguous: model {got:?}, reference {names:?}"));
            }
            let run = match model.simulate(&s0, &plan) {
                Ok(r) => r,
                Err(e) => return fail(format!("the plan is refused: {e}")),
            };
            for (i, want) in states.iter().enumerate() {
                let have: Vec<Val> = run
                    .state(i)
                    .iter()
                    .map(|v| match *v {
                        Value::Bool(b) => Val::B(b),
                        Value::Enum(k) => Val::E(k),
                        _ => Val::Unknown,
                    })
                    .collect();
                if &have != want {
                    return fail(format!("state {i}: model {have:?}, reference {want:?}"));
                }
            }
        }
        let got = match shield.verify(&plan, &z) {
            Ok(r) => {
                let mut v: Vec<(usize, Tag, String)> = r
                    .violations
                    .iter()
                    .map(|v| (v.idx, v.tag, v.rule.clone()))
                    .collect();
                v.sort();
                if r.safe != v.is_empty() {
                    return fail(format!("safe = {} with violations {v:?}", r.safe));
                }
                let first = r.earliest().map(|e| e.idx);
                if first != v.first().map(|e| e.0) {
                    return fail(format!("earliest {first:?} is not the smallest of {v:?}"));
                }
                Expected::Report(v)
            }
            Err(VerifyError::Plan(e)) => Expected::Refused(e.0.iter().map(|e| e.index).collect()),
            Err(e) => return fail(format!("verify failed: {e}")),
        };
        let want = self.expected();
        if got != want {
            return fail(format!("shield: {got:?}\nreference: {want:?}"));
        }
        Ok(())
    }
}

/// Generate a case from `data` and check it.
pub fn check_bytes(data: &[u8]) -> Result<(), String> {
    Case::generate(&mut Src::new(data)).check()
}

/// What a batch of generated cases exercised (so that a change to the
/// generator cannot quietly stop covering a feature).
#[derive(Debug, Default)]
pub struct Coverage {
    /// Cases.
    pub cases: usize,
    /// Cases with an `[fsm]` table.
    pub with_fsm: usize,
    /// Plans refused for unresolvable steps.
    pub refused: usize,
    /// Reports with no violation.
    pub safe: usize,
    /// Reports with an ambiguous observation.
    pub init: usize,
    /// Reports with an LTL violation before the last state.
    pub ltl_inner: usize,
    /// Reports with an LTL violation at the last state.
    pub ltl_end: usize,
    /// Reports with an FSM violation after s0.
    pub fsm_steps: usize,
    /// Runs with a state that has an unknown variable after a step.
    pub unknown_after_step: usize,
}

impl Coverage {
    /// Add one case.
    pub fn add(&mut self, case: &Case) {
        self.cases += 1;
        self.with_fsm += usize::from(case.fsm.is_some());
        let steps = case.plan.len();
        match case.expected() {
            Expected::Refused(_) => self.refused += 1,
            Expected::Report(v) => {
                self.safe += usize::from(v.is_empty());
                self.init += usize::from(v.iter().any(|x| x.1 == Tag::Init));
                self.ltl_inner += usize::from(v.iter().any(|x| x.1 == Tag::Ltl && x.0 < steps));
                self.ltl_end += usize::from(v.iter().any(|x| x.1 == Tag::Ltl && x.0 == steps));
                self.fsm_steps += usize::from(v.iter().any(|x| x.1 == Tag::Fsm && x.0 > 0));
                let resolved: Vec<(usize, Facts)> =
                    case.plan.iter().filter_map(|s| case.resolve(s)).collect();
                let (mut s, amb) = case.abs();
                let mut unknown = false;
                for (a, f) in &resolved {
                    s = case.trans(&s, *a, f);
                    unknown |= s
                        .iter()
                        .enumerate()
                        .any(|(i, v)| *v == Val::Unknown && !amb.contains(&i));
                }
                self.unknown_after_step += usize::from(unknown);
            }
        }
    }
}
