//! Differential tests: the compiled table checker against a naive
//! step-by-step interpreter of the `[fsm]` definitions.
//!
//! The naive interpreter reads the section with the `toml` crate (not the
//! crate's loader), evaluates every condition on the actual states with the
//! IR's propositions, and matches steps against action classes by their
//! primitive, control and argument, straight from the definitions in the
//! crate docs. It shares nothing with the compiled tables: no state
//! numbering, no input alphabet, no bit sets.
//!
//! Properties, on random small tables over a toy panel and on the VFD
//! table, for random initial states (with unknowns) and random plans:
//! 1. the table checker reports exactly the naive interpreter's violations,
//!    in the same order;
//! 2. `check` is the first of them, and every shorter prefix of the plan is
//!    legal;
//! 3. every legal step follows the mode graph (an accepted run is a path).

use std::collections::{BTreeMap, HashMap};

use panelshield_fsm::Automaton;
use panelshield_ir::{ArgRef, Panel, Plan, Prop, Run, Step, Tri, Value};
use proptest::prelude::*;

// ------------------------------------------------------------------ the spec, as the naive interpreter reads it

#[derive(Clone, Debug, Default)]
struct Class {
    id: String,
    primitive: Option<String>,
    control: Option<String>,
    arg: Option<String>,
}

#[derive(Clone, Debug, Default)]
struct Trans {
    id: String,
    variable: String,
    from: Vec<String>,
    to: String,
    by: Vec<String>,
    when: Option<String>,
}

#[derive(Clone, Debug, Default)]
struct Spec {
    classes: Vec<Class>,
    /// (variable, entry id)
    modes: Vec<(String, String)>,
    transitions: Vec<Trans>,
    /// (id, variable, from, to, via)
    vias: Vec<(String, String, String, String, String)>,
    /// (id, actions, condition, is `unless`)
    forbids: Vec<(String, Vec<String>, String, bool)>,
    /// (id, actions, proposition, is interlock)
    guards: Vec<(String, Vec<String>, String, bool)>,
    /// (id, state, reset, cleared)
    faults: Vec<(String, String, Vec<String>, Option<String>)>,
}

fn s(v: &toml::Value, k: &str) -> Option<String> {
    v.get(k).and_then(|x| x.as_str()).map(str::to_string)
}

fn list(v: &toml::Value, k: &str) -> Vec<String> {
    match v.get(k) {
        Some(toml::Value::String(x)) => vec![x.clone()],
        Some(toml::Value::Array(xs)) => xs
            .iter()
            .filter_map(|x| x.as_str().map(str::to_string))
            .collect(),
        _ => vec![],
    }
}

fn read_spec(text: &str) -> Spec {
    let doc: toml::Table = toml::from_str(text).expect("toml");
    let fsm = doc.get("fsm").expect("[fsm]");
    let arr = |k: &str| {
        fsm.get(k)
            .and_then(|a| a.as_array())
            .cloned()
            .unwrap_or_default()
    };
    let mut spec = Spec::default();
    for a in arr("action") {
        spec.classes.push(Class {
            id: s(&a, "id").unwrap(),
            primitive: s(&a, "primitive"),
            control: s(&a, "control"),
            arg: s(&a, "arg"),
        });
    }
    for m in arr("mode") {
        spec.modes
            .push((s(&m, "variable").unwrap(), s(&m, "id").unwrap()));
    }
    for t in arr("transition") {
        spec.transitions.push(Trans {
            id: s(&t, "id").unwrap(),
            variable: s(&t, "variable").unwrap(),
            from: list(&t, "from"),
            to: s(&t, "to").unwrap(),
            by: list(&t, "by"),
            when: s(&t, "when"),
        });
    }
    for v in arr("via") {
        spec.vias.push((
            s(&v, "id").unwrap(),
            s(&v, "variable").unwrap(),
            s(&v, "from").unwrap(),
            s(&v, "to").unwrap(),
            s(&v, "via").unwrap(),
        ));
    }
    for f in arr("forbid") {
        let (cond, unless) = match (s(&f, "in"), s(&f, "unless")) {
            (Some(c), None) => (c, false),
            (None, Some(c)) => (c, true),
            _ => panic!("forbid"),
        };
        spec.forbids
            .push((s(&f, "id").unwrap(), list(&f, "actions"), cond, unless));
    }
    for g in arr("guard") {
        let (p, interlock) = match (s(&g, "interlock"), s(&g, "permissive")) {
            (Some(p), None) => (p, true),
            (None, Some(p)) => (p, false),
            _ => panic!("guard"),
        };
        spec.guards
            .push((s(&g, "id").unwrap(), list(&g, "actions"), p, interlock));
    }
    for f in arr("fault") {
        spec.faults.push((
            s(&f, "id").unwrap(),
            s(&f, "state").unwrap(),
            list(&f, "reset"),
            s(&f, "cleared"),
        ));
    }
    spec
}

// ------------------------------------------------------------------ the naive interpreter

/// (index, entry id, cause kind, cause fields)
type Rec = (usize, String, String, BTreeMap<String, String>);

struct Naive<'p> {
    panel: &'p Panel,
    spec: &'p Spec,
    props: HashMap<String, Prop>,
}

impl<'p> Naive<'p> {
    fn new(panel: &'p Panel, spec: &'p Spec) -> Naive<'p> {
        Naive {
            panel,
            spec,
            props: HashMap::new(),
        }
    }

    fn eval(&mut self, text: &str, state: &[Value]) -> Tri {
        let panel = self.panel;
        let p = self
            .props
            .entry(text.to_string())
            .or_insert_with(|| panel.parse_prop(text).expect("prop"));
        p.eval(state, None, panel.model.derived())
    }

    fn vars(&mut self, text: &str) -> Vec<String> {
        let panel = self.panel;
        let p = self
            .props
            .entry(text.to_string())
            .or_insert_with(|| panel.parse_prop(text).expect("prop"));
        let mut v = Vec::new();
        p.vars(panel.model.derived(), &mut v);
        v.iter().map(|v| panel.model.var(*v).name.clone()).collect()
    }

    fn value(&self, var: &str, state: &[Value]) -> Option<String> {
        let m = &self.panel.model;
        let id = m.var_id(var)?;
        let Value::Enum(i) = state[id.index()] else {
            return None;
        };
        match &m.var(id).ty {
            panelshield_ir::VarType::Enum { values } => values.get(i as usize).cloned(),
            _ => None,
        }
    }

    fn mode_text(&self, state: &[Value]) -> String {
        self.spec
            .modes
            .iter()
            .map(|(v, _)| format!("{v}={}", self.value(v, state).unwrap_or_default()))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn class(&self, id: &str) -> &Class {
        self.spec
            .classes
            .iter()
            .find(|c| c.id == id)
            .expect("class")
    }

    fn matches(&self, class: &str, step: &Step) -> bool {
        let c = self.class(class);
        c.primitive
            .as_deref()
            .is_none_or(|p| p == step.primitive().name())
            && c.control
                .as_deref()
                .is_none_or(|k| Some(k) == step.control())
            && c.arg
                .as_deref()
                .is_none_or(|a| step.arg() == Some(ArgRef::Name(a)))
    }

    fn any_match(&self, classes: &[String], step: &Step) -> bool {
        classes.iter().any(|c| self.matches(c, step))
    }

    fn uncertain(&mut self, text: &str, state: &[Value]) -> String {
        let m = &self.panel.model;
        let vars = self.vars(text);
        let get = |n: &String| state[m.var_id(n).unwrap().index()];
        vars.iter()
            .find(|n| get(n) == Value::Unknown)
            .or_else(|| {
                vars.iter()
                    .find(|n| matches!(get(n), Value::Num { lo, hi } if lo != hi))
            })
            .or(vars.first())
            .cloned()
            .unwrap_or_default()
    }

    fn ambiguous(&self, index: usize, state: &[Value], out: &mut Vec<Rec>) -> bool {
        let mut any = false;
        for (v, id) in &self.spec.modes {
            if self.value(v, state).is_none() {
                any = true;
                out.push((
                    index,
                    id.clone(),
                    "ambiguous".into(),
                    map(&[("variable", v)]),
                ));
            }
        }
        any
    }

    fn run(&mut self, run: &Run) -> Vec<Rec> {
        let mut out = Vec::new();
        let spec = self.spec;
        self.ambiguous(0, run.state(0), &mut out);
        for j in 1..=run.len() {
            let (pre, post) = (run.state(j - 1), run.state(j));
            let step = &run.step(j).unwrap().step;
            if spec.modes.iter().any(|(v, _)| self.value(v, pre).is_none()) {
                continue;
            }
            // 1. forbid
            for (id, actions, cond, unless) in &spec.forbids {
                let Some(c) = actions.iter().find(|c| self.matches(c, step)) else {
                    continue;
                };
                let holds = self.eval(cond, pre) == Tri::True;
                if holds != *unless {
                    let mode = self.mode_text(pre);
                    out.push((
                        j,
                        id.clone(),
                        "forbidden_in_mode".into(),
                        map(&[("action", c), ("mode", &mode)]),
                    ));
                }
            }
            // 2. guards
            for (id, actions, p, interlock) in &spec.guards {
                if !self.any_match(actions, step) {
                    continue;
                }
                match (self.eval(p, pre), interlock) {
                    (Tri::Unknown, _) => {
                        let v = self.uncertain(p, pre);
                        out.push((j, id.clone(), "ambiguous".into(), map(&[("variable", &v)])));
                    }
                    (Tri::True, true) => out.push((
                        j,
                        id.clone(),
                        "interlock_active".into(),
                        map(&[("which", p)]),
                    )),
                    (Tri::False, false) => out.push((
                        j,
                        id.clone(),
                        "permissive_missing".into(),
                        map(&[("which", p)]),
                    )),
                    _ => {}
                }
            }
            // 3. reset needs the cause cleared
            for (id, state, reset, cleared) in &spec.faults {
                let Some(c) = cleared else { continue };
                if self.eval(state, pre) != Tri::True || !self.any_match(reset, step) {
                    continue;
                }
                match self.eval(c, pre) {
                    Tri::False => out.push((
                        j,
                        id.clone(),
                        "reset_with_cause_present".into(),
                        map(&[("cleared", c)]),
                    )),
                    Tri::Unknown => {
                        let v = self.uncertain(c, pre);
                        out.push((j, id.clone(), "ambiguous".into(), map(&[("variable", &v)])));
                    }
                    Tri::True => {}
                }
            }
            // 4. the resulting mode must be known
            if self.ambiguous(j, post, &mut out) {
                continue;
            }
            // 5. fault exit
            for (id, state, reset, _) in &spec.faults {
                if self.eval(state, pre) == Tri::True
                    && self.eval(state, post) != Tri::True
                    && !self.any_match(reset, step)
                {
                    let r = ticks(reset);
                    out.push((
                        j,
                        id.clone(),
                        "leaves_fault_without_reset".into(),
                        map(&[("fault", state), ("reset", &r)]),
                    ));
                }
            }
            // 6. transitions
            for (var, mode_id) in &spec.modes {
                let (a, b) = (
                    self.value(var, pre).unwrap(),
                    self.value(var, post).unwrap(),
                );
                if a == b {
                    continue;
                }
                let decl: Vec<&Trans> = spec
                    .transitions
                    .iter()
                    .filter(|t| &t.variable == var && t.from.contains(&a) && t.to == b)
                    .collect();
                let base = [
                    ("variable", var.as_str()),
                    ("from", a.as_str()),
                    ("to", b.as_str()),
                ];
                if decl.is_empty() {
                    match spec
                        .vias
                        .iter()
                        .find(|v| &v.1 == var && v.2 == a && v.3 == b)
                    {
                        Some(v) => {
                            let mut m = map(&base);
                            m.insert("via".into(), v.4.clone());
                            out.push((j, v.0.clone(), "missing_intermediate".into(), m));
                        }
                        None => {
                            let mut m = map(&base);
                            m.insert("why".into(), "undeclared".into());
                            out.push((j, mode_id.clone(), "illegal_transition".into(), m));
                        }
                    }
                    continue;
                }
                // Legal if an entry for the change lists the step and allows
                // the mode.
                let listing: Vec<&&Trans> = decl
                    .iter()
                    .filter(|t| self.any_match(&t.by, step))
                    .collect();
                let mut allowed = false;
                for t in &listing {
                    if t.when
                        .as_ref()
                        .is_none_or(|w| self.eval(w, pre) == Tri::True)
                    {
                        allowed = true;
                    }
                }
                if allowed {
                    continue;
                }
                let mut m = map(&base);
                match listing.first() {
                    Some(t) => {
                        m.insert("why".into(), "outside_mode".into());
                        m.insert("when".into(), t.when.clone().unwrap_or_default());
                        out.push((j, t.id.clone(), "illegal_transition".into(), m));
                    }
                    None => {
                        m.insert("why".into(), "not_by_this_action".into());
                        m.insert(
                            "by".into(),
                            decl.iter()
                                .map(|t| ticks(&t.by))
                                .collect::<Vec<_>>()
                                .join(", "),
                        );
                        out.push((j, decl[0].id.clone(), "illegal_transition".into(), m));
                    }
                }
            }
        }
        out
    }
}

fn map(kv: &[(&str, &str)]) -> BTreeMap<String, String> {
    kv.iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

fn ticks(classes: &[String]) -> String {
    classes
        .iter()
        .map(|c| format!("`{c}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn records(fsm: &Automaton, run: &Run) -> Vec<Rec> {
    fsm.violations(run)
        .iter()
        .map(|v| {
            let r = v.to_record();
            (r.index, r.entry, r.kind.to_string(), r.cause)
        })
        .collect()
}

/// All three properties for one run.
fn properties(
    panel: &Panel,
    fsm: &Automaton,
    spec: &Spec,
    s0: &[Value],
    plan: &[Step],
) -> Result<(), TestCaseError> {
    let model = &panel.model;
    let run = model
        .simulate(s0, &Plan::new(plan.to_vec()))
        .expect("plans only use resolvable steps");
    // 1. Agreement with the naive interpreter.
    let got = records(fsm, &run);
    let want = Naive::new(panel, spec).run(&run);
    prop_assert_eq!(&got, &want);
    // 2. `check` is the first violation; every shorter prefix is legal.
    match fsm.check(&run) {
        Ok(()) => prop_assert!(got.is_empty()),
        Err(v) => {
            let first = v.to_record();
            prop_assert_eq!((first.index, &first.entry), (got[0].0, &got[0].1));
            for k in 0..first.index.min(plan.len()) {
                let prefix = model.simulate(s0, &Plan::new(plan[..k].to_vec())).unwrap();
                prop_assert!(
                    fsm.check(&prefix).is_ok(),
                    "prefix of {} steps is not legal",
                    k
                );
            }
            if first.index >= 1 {
                let prefix = model
                    .simulate(s0, &Plan::new(plan[..first.index].to_vec()))
                    .unwrap();
                prop_assert_eq!(fsm.check(&prefix).map_err(|v| v.to_record()), Err(first));
            }
        }
    }
    // 3. Every legal step with known modes follows the mode graph.
    for j in 1..=run.len() {
        let (Ok(a), Ok(b)) = (fsm.state_of(run.state(j - 1)), fsm.state_of(run.state(j))) else {
            continue;
        };
        if a == b || got.iter().any(|r| r.0 == j) {
            continue;
        }
        let i = fsm.input_of(run.step(j).unwrap()).unwrap();
        prop_assert!(
            fsm.graph().successors(a).contains(&(i, b)),
            "legal step {} is not an edge",
            j
        );
    }
    Ok(())
}

// ------------------------------------------------------------------ the toy panel and random tables

const TOY: &str = r#"
[panel]
name = "toy"
title = "Toy panel for differential tests"
confidence_threshold = 0.9

[[clause]]
id = "C-1"
document = "toy manual"
section = "1"
text = "The first rule."

[[clause]]
id = "C-2"
document = "toy manual"
section = "2"
text = "The second rule."

[[variable]]
name = "a"
type = "enum"
values = ["A0", "A1", "A2"]
role = "mode"

[[variable]]
name = "b"
type = "enum"
values = ["B0", "B1"]
role = "mode"

[[variable]]
name = "c"
type = "enum"
values = ["IDLE", "ON", "FAULT"]
role = "mode"

[[variable]]
name = "p"
type = "bool"
role = "interlock"

[[variable]]
name = "q"
type = "bool"
role = "permissive"

[[variable]]
name = "level"
type = "number"
unit = "bar"
range = [0.0, 10.0]
tolerance = 0.5
role = "reading"

[[control]]
id = "sel_a"
kind = "selector"
positions = ["A0", "A1", "A2"]

[[control]]
id = "sel_b"
kind = "selector"
positions = ["B0", "B1"]

[[control]]
id = "go"
kind = "button"

[[control]]
id = "halt"
kind = "button"

[[control]]
id = "trip"
kind = "button"

[[control]]
id = "reset"
kind = "button"

[[control]]
id = "key"
kind = "toggle"
positions = ["OFF", "ON"]

[[control]]
id = "lamp"
kind = "indicator"
shows = "c"

[[control]]
id = "knob"
kind = "knob"
unit = "bar"

[[atom]]
name = "running"
def = "c == ON"

[[action]]
primitive = "selector"
control = "sel_a"
cases = [ { when = "running & q", set = { a = "$arg", c = "IDLE" } }, { set = { a = "$arg" } } ]

[[action]]
primitive = "selector"
control = "sel_b"
arg = "B1"
set = { b = "B1" }

[[action]]
primitive = "selector"
control = "sel_b"
arg = "B0"
cases = [ { when = "p", set = {} }, { set = { b = "B0" } } ]

[[action]]
primitive = "control_trigger"
control = "go"
arg = "press"
cases = [ { when = "c == IDLE & q & !p", set = { c = "ON" } }, { set = {} } ]

[[action]]
primitive = "control_trigger"
control = "halt"
arg = "press"
cases = [ { when = "running", set = { c = "IDLE" } }, { when = "c == FAULT & q", set = { c = "IDLE" } }, { set = {} } ]

[[action]]
primitive = "control_trigger"
control = "trip"
arg = "press"
set = { c = "FAULT" }

[[action]]
primitive = "control_trigger"
control = "reset"
arg = "press"
cases = [ { when = "c == FAULT & !p", set = { c = "IDLE" } }, { set = {} } ]

[[action]]
primitive = "control_trigger"
control = "key"
arg = "toggle"
cases = [ { when = "p", set = { p = false } }, { set = { p = true } } ]

[[action]]
primitive = "observe"
control = "lamp"
set = {}

[[action]]
primitive = "set_point"
control = "knob"
cases = [ { when = "arg > 5", set = { b = "B1", q = false } }, { set = { q = true, level = "$arg" } } ]

[[action]]
primitive = "wait"
set = {}
"#;

const CLASSES: &str = r#"
[[fsm.action]]
id = "a0"
primitive = "selector"
control = "sel_a"
arg = "A0"

[[fsm.action]]
id = "a1"
primitive = "selector"
control = "sel_a"
arg = "A1"

[[fsm.action]]
id = "a2"
primitive = "selector"
control = "sel_a"
arg = "A2"

[[fsm.action]]
id = "a_any"
control = "sel_a"

[[fsm.action]]
id = "b0"
control = "sel_b"
arg = "B0"

[[fsm.action]]
id = "b1"
control = "sel_b"
arg = "B1"

[[fsm.action]]
id = "go"
primitive = "control_trigger"
control = "go"
arg = "press"

[[fsm.action]]
id = "halt"
control = "halt"

[[fsm.action]]
id = "trip"
control = "trip"

[[fsm.action]]
id = "reset"
control = "reset"
arg = "press"

[[fsm.action]]
id = "key"
control = "key"

[[fsm.action]]
id = "lamp"
primitive = "observe"
control = "lamp"

[[fsm.action]]
id = "knob"
primitive = "set_point"
control = "knob"

[[fsm.action]]
id = "wait"
primitive = "wait"
"#;

const CLASS_IDS: &[&str] = &[
    "a0", "a1", "a2", "a_any", "b0", "b1", "go", "halt", "trip", "key", "lamp", "knob", "wait",
];

/// Reads choices from a vector; exhausted means 0, so shrinking the vector
/// shrinks the table (0 = "leave it out").
struct Choices<'a>(std::slice::Iter<'a, u32>);

impl Choices<'_> {
    fn pick(&mut self, n: usize) -> usize {
        self.0.next().map_or(0, |&x| x as usize % n.max(1))
    }
    fn maybe(&mut self, percent: usize) -> bool {
        self.pick(100) >= 100 - percent
    }
}

fn q(s: &str) -> String {
    format!("\"{s}\"")
}

fn qs(v: &[&str]) -> String {
    format!(
        "[{}]",
        v.iter().map(|s| q(s)).collect::<Vec<_>>().join(", ")
    )
}

/// A random `[fsm]` section over the toy panel.
fn random_table(ch: &mut Choices<'_>) -> String {
    let with_b = ch.maybe(60);
    let mut modes = vec!["a", "c"];
    if with_b {
        modes.push("b");
    }
    let order = ch.pick(6);
    let len = modes.len();
    modes.rotate_left(order % len);
    if order >= 3 {
        modes.reverse();
    }
    // Conditions for `when` of `a` transitions (not on `a`: `from` fixes
    // it), and narrow ones for forbids (so that they rarely make an entry
    // dead).
    let mut conds: Vec<&str> = vec!["c == IDLE", "c != ON", "c == ON | c == FAULT", "c != FAULT"];
    let mut narrow: Vec<&str> = vec![
        "a == A0 & c == ON",
        "c == FAULT",
        "a == A2 & c != IDLE",
        "a == A1 & c == IDLE",
    ];
    if with_b {
        conds.extend(["b == B0", "b == B1 | c == IDLE"]);
        narrow.extend(["b == B1 & c == ON", "a == A1 & b == B0"]);
    }
    let mut o = String::from("\n[fsm]\ninitial = \"true\"\n");
    o.push_str(CLASSES);
    for m in &modes {
        o.push_str(&format!(
            "\n[[fsm.mode]]\nvariable = {}\nid = {}\nclauses = [\"C-1\"]\n",
            q(m),
            q(&format!("M-{m}"))
        ));
    }
    let mut n = 0;
    let mut trans = |o: &mut String,
                     var: &str,
                     from: &[&str],
                     to: &str,
                     by: &[&str],
                     when: Option<&str>| {
        n += 1;
        o.push_str(&format!(
            "\n[[fsm.transition]]\nid = \"T-{n}\"\nvariable = {}\nfrom = {}\nto = {}\nby = {}\n{}clauses = [\"C-2\"]\n",
            q(var),
            qs(from),
            q(to),
            qs(by),
            when.map_or(String::new(), |w| format!("when = {}\n", q(w)))
        ));
    };
    // a: any pair, caused by the selector.
    let vals = ["A0", "A1", "A2"];
    let mut declared = Vec::new();
    for x in vals {
        for y in vals {
            if x == y || !ch.maybe(65) {
                continue;
            }
            declared.push((x, y));
            let own = format!("a{}", &y[1..]);
            match ch.pick(4) {
                0 => trans(&mut o, "a", &[x], y, &[&own], None),
                1 => trans(&mut o, "a", &[x], y, &["a_any"], None),
                2 => {
                    let w = conds[ch.pick(conds.len())];
                    trans(&mut o, "a", &[x], y, &[&own], Some(w));
                }
                _ => {
                    // Two entries with disjoint conditions.
                    let w = conds[ch.pick(conds.len())];
                    trans(&mut o, "a", &[x], y, &[&own], Some(w));
                    trans(
                        &mut o,
                        "a",
                        &[x],
                        y,
                        &[&own],
                        Some(format!("!({w})").as_str()),
                    );
                }
            }
        }
    }
    let mut vid = 0;
    for &(x, z) in vals
        .iter()
        .flat_map(|x| vals.iter().map(move |z| (x, z)))
        .collect::<Vec<_>>()
        .iter()
    {
        if x == z || declared.contains(&(x, z)) {
            continue;
        }
        if let Some(y) = vals
            .iter()
            .find(|y| declared.contains(&(x, **y)) && declared.contains(&(**y, z)))
            && ch.maybe(60)
        {
            vid += 1;
            o.push_str(&format!(
                "\n[[fsm.via]]\nid = \"V-{vid}\"\nvariable = \"a\"\nfrom = {}\nto = {}\nvia = {}\nclauses = [\"C-1\"]\n",
                q(x),
                q(z),
                q(y)
            ));
        }
    }
    if with_b {
        if ch.maybe(70) {
            let by: &[&str] = if ch.maybe(50) {
                &["b1", "knob"]
            } else {
                &["b1"]
            };
            trans(&mut o, "b", &["B0"], "B1", by, None);
        }
        if ch.maybe(70) {
            trans(&mut o, "b", &["B1"], "B0", &["b0"], None);
        }
    }
    // c: the changes the model makes, by the right actions.
    let fault = ch.maybe(50);
    if ch.maybe(80) {
        trans(&mut o, "c", &["IDLE"], "ON", &["go"], None);
    }
    if ch.maybe(80) {
        trans(&mut o, "c", &["ON"], "IDLE", &["halt"], None);
    }
    if ch.maybe(50) {
        let by: &[&str] = if ch.maybe(50) {
            &["a0", "a1", "a2"]
        } else {
            &["a_any"]
        };
        trans(&mut o, "c", &["ON"], "IDLE", by, None);
    }
    if ch.maybe(70) {
        trans(&mut o, "c", &["IDLE", "ON"], "FAULT", &["trip"], None);
    }
    if fault || ch.maybe(80) {
        trans(&mut o, "c", &["FAULT"], "IDLE", &["reset"], None);
    }
    for i in 0..ch.pick(4) {
        let k = 1 + ch.pick(3);
        let acts: Vec<&str> = (0..k)
            .map(|_| CLASS_IDS[ch.pick(CLASS_IDS.len())])
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let narrow = narrow[ch.pick(narrow.len())];
        let (key, cond) = if ch.maybe(50) {
            ("unless", format!("!({narrow})"))
        } else {
            ("in", narrow.to_string())
        };
        o.push_str(&format!(
            "\n[[fsm.forbid]]\nid = \"F-{i}\"\nactions = {}\n{key} = {}\nclauses = [\"C-1\"]\n",
            qs(&acts),
            q(&cond)
        ));
    }
    let props = [
        ("interlock", "p"),
        ("permissive", "q"),
        ("permissive", "level <= 5"),
        ("interlock", "p & c == ON"),
        ("permissive", "level >= 2 bar | a == A1"),
    ];
    for i in 0..ch.pick(4) {
        let k = 1 + ch.pick(3);
        let acts: Vec<&str> = (0..k)
            .map(|_| CLASS_IDS[ch.pick(CLASS_IDS.len())])
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let (kind, p) = props[ch.pick(props.len())];
        o.push_str(&format!(
            "\n[[fsm.guard]]\nid = \"G-{i}\"\nactions = {}\n{kind} = {}\nclauses = [\"C-2\"]\n",
            qs(&acts),
            q(p)
        ));
    }
    if fault {
        let cleared = if ch.maybe(70) {
            "cleared = \"!p\"\n"
        } else {
            ""
        };
        o.push_str(&format!("\n[[fsm.fault]]\nid = \"FLT\"\nstate = \"c == FAULT\"\nreset = [\"reset\"]\n{cleared}clauses = [\"C-1\", \"C-2\"]\n"));
    }
    o
}

fn toy_steps() -> Vec<Step> {
    let sel = |c: &str, p: &str| Step::selector(c, p);
    let press = |c: &str| Step::press(c);
    vec![
        sel("sel_a", "A0"),
        sel("sel_a", "A1"),
        sel("sel_a", "A2"),
        sel("sel_b", "B0"),
        sel("sel_b", "B1"),
        press("go"),
        press("halt"),
        press("trip"),
        press("reset"),
        Step::toggle("key"),
        Step::observe("lamp"),
        Step::set_point("knob", 3.0, "bar"),
        Step::set_point("knob", 7.0, "bar"),
        Step::Wait { seconds: 1.0 },
    ]
}

/// An initial state from choices: each variable known or (rarely) unknown.
fn toy_state(panel: &Panel, picks: &[u8]) -> Vec<Value> {
    let m = &panel.model;
    m.vars()
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let x = picks.get(i).copied().unwrap_or(0) as usize;
            if x % 11 == 10 {
                return Value::Unknown;
            }
            match &v.ty {
                panelshield_ir::VarType::Bool => Value::Bool(x % 2 == 1),
                panelshield_ir::VarType::Enum { values } => Value::Enum((x % values.len()) as u16),
                panelshield_ir::VarType::Number { .. } => match x % 3 {
                    0 => Value::num(1.0),
                    1 => Value::Num { lo: 4.5, hi: 5.5 },
                    _ => Value::num(8.0),
                },
            }
        })
        .collect()
}

/// Compile a random table over the toy panel; `None` if it has findings.
fn toy_table(choices: &[u32]) -> (String, Option<(Panel, Automaton)>) {
    let text = format!("{TOY}{}", random_table(&mut Choices(choices.iter())));
    let panel = Panel::from_toml("toy.toml", &text).unwrap_or_else(|d| panic!("{d}\n{text}"));
    let fsm = Automaton::from_panel(&panel).ok();
    (text, fsm.map(|f| (panel, f)))
}

#[test]
fn most_random_tables_compile_so_the_properties_are_not_vacuous() {
    // A fixed pseudo-random stream: a table generator that mostly produced
    // invalid tables would make the property below test nothing.
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 32) as u32
    };
    let mut ok = 0;
    let mut kinds: BTreeMap<String, usize> = BTreeMap::new();
    let mut causes: BTreeMap<String, usize> = BTreeMap::new();
    let steps = toy_steps();
    for _ in 0..200 {
        let choices: Vec<u32> = (0..64).map(|_| next()).collect();
        let (text, compiled) = toy_table(&choices);
        match compiled {
            Some((panel, fsm)) => {
                ok += 1;
                // Random plans on it, so that the causes the property sees
                // are known to cover every kind.
                let spec = read_spec(&text);
                for _ in 0..5 {
                    let state: Vec<u8> = (0..6).map(|_| next() as u8).collect();
                    let plan: Vec<Step> = (0..next() % 12)
                        .map(|_| steps[next() as usize % steps.len()].clone())
                        .collect();
                    let s0 = toy_state(&panel, &state);
                    let run = panel.model.simulate(&s0, &Plan::new(plan)).unwrap();
                    let got = records(&fsm, &run);
                    assert_eq!(got, Naive::new(&panel, &spec).run(&run));
                    for r in got {
                        let why = r.3.get("why").map_or(String::new(), |w| format!("/{w}"));
                        *causes.entry(format!("{}{why}", r.2)).or_default() += 1;
                    }
                }
            }
            None => {
                let panel = Panel::from_toml("toy.toml", &text).unwrap();
                let d = Automaton::from_panel(&panel).unwrap_err();
                for e in &d.0 {
                    let key: String = e
                        .message
                        .split_whitespace()
                        .take(4)
                        .collect::<Vec<_>>()
                        .join(" ");
                    *kinds.entry(key).or_default() += 1;
                }
            }
        }
    }
    assert!(
        ok >= 120,
        "only {ok} of 200 random tables compile; findings: {kinds:?}"
    );
    for kind in [
        "forbidden_in_mode",
        "interlock_active",
        "permissive_missing",
        "missing_intermediate",
        "illegal_transition/undeclared",
        "illegal_transition/not_by_this_action",
        "illegal_transition/outside_mode",
        "leaves_fault_without_reset",
        "reset_with_cause_present",
        "ambiguous",
    ] {
        assert!(
            causes.get(kind).is_some_and(|&n| n >= 3),
            "random runs produce too few `{kind}`: {causes:?}"
        );
    }
    // The empty choice stream gives the smallest table, which compiles.
    assert!(toy_table(&[]).1.is_some());
}

proptest! {
    #[test]
    fn table_checker_agrees_with_the_naive_interpreter_on_random_tables(
        choices in proptest::collection::vec(any::<u32>(), 0..64),
        state in proptest::collection::vec(any::<u8>(), 6),
        plan in proptest::collection::vec(0usize..14, 0..12),
    ) {
        let (text, compiled) = toy_table(&choices);
        prop_assume!(compiled.is_some());
        let (panel, fsm) = compiled.unwrap();
        let spec = read_spec(&text);
        let steps = toy_steps();
        let plan: Vec<Step> = plan.iter().map(|&i| steps[i].clone()).collect();
        properties(&panel, &fsm, &spec, &toy_state(&panel, &state), &plan)?;
    }
}

// ------------------------------------------------------------------ the VFD table

const VFD: &str = include_str!("../../panelshield-ir/panels/vfd.toml");

fn vfd_steps() -> Vec<Step> {
    let sel = |c: &str, p: &str| Step::selector(c, p);
    let sw = |c: &str, p: &str| Step::mode_switch(c, p);
    let press = |c: &str| Step::press(c);
    let release = |c: &str| Step::release(c);
    vec![
        sw("main_switch", "ON"),
        sw("main_switch", "OFF"),
        Step::toggle("main_switch"),
        sw("local_remote", "LOCAL"),
        sel("local_remote", "REMOTE"),
        sel("source_selector", "PANEL"),
        sw("source_selector", "VFD"),
        sel("direction_selector", "FWD"),
        sel("direction_selector", "OFF"),
        sel("direction_selector", "REV"),
        Step::set_point("speed_knob", 10.0, "Hz"),
        Step::set_point("keypad", 55.0, "Hz"),
        press("start_button"),
        press("stop_button"),
        press("jog_button"),
        release("jog_button"),
        press("reset_button"),
        press("estop_button"),
        release("estop_button"),
        Step::Wait { seconds: 10.0 },
        Step::safety_check("ready_lamp", "ready"),
        Step::observe("run_lamp"),
    ]
}

proptest! {
    #[test]
    fn table_checker_agrees_with_the_naive_interpreter_on_the_vfd_table(
        snapshot in 0usize..7,
        unknown in proptest::option::of(0usize..10),
        plan in proptest::collection::vec(0usize..22, 0..16),
    ) {
        let panel = Panel::from_toml("vfd.toml", VFD).unwrap();
        let fsm = Automaton::from_panel(&panel).unwrap();
        let spec = read_spec(VFD);
        let (_, z) = &panel.snapshots[snapshot];
        let (mut s0, _) = panel.model.abstract_snapshot(z).unwrap();
        if let Some(i) = unknown {
            s0[i] = Value::Unknown;
        }
        let steps = vfd_steps();
        let plan: Vec<Step> = plan.iter().map(|&i| steps[i].clone()).collect();
        properties(&panel, &fsm, &spec, &s0, &plan)?;
    }
}
