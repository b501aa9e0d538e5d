//! What a panel offers, as a user needs it before writing a plan or a goal:
//! its controls (kind, positions, the primitives each accepts, a knob's unit
//! and range, the conditions an indicator can be checked for), variables,
//! snapshots, tasks with their phrases, and every rule — LTL rules and the
//! safety automaton's entries — with the clauses it cites.
//!
//! One document ([`Description`]), printed by `panelshield spec describe`
//! in either form: the CLI's JSON is this type's serialization.

use panelshield_fsm as fsm;
use panelshield_ir::{ControlKind, Diagnostics, Observe, Panel, PrimitiveKind, VarType};
use serde::Serialize;

/// A panel described (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Description {
    /// The panel's name.
    pub panel: String,
    /// Its title.
    pub title: String,
    /// Its description.
    pub description: String,
    /// The spec's hash ([`Panel::source_hash`]).
    pub hash: String,
    /// The controls, in spec order.
    pub controls: Vec<ControlInfo>,
    /// The state variables, in spec order.
    pub variables: Vec<VariableInfo>,
    /// The named snapshots, in spec order.
    pub snapshots: Vec<String>,
    /// The snapshot used when none is named.
    pub default_snapshot: Option<String>,
    /// The task templates.
    pub tasks: Vec<TaskInfo>,
    /// The LTL rules and the automaton's entries.
    pub rules: Vec<RuleInfo>,
    /// The manual clauses the spec quotes.
    pub clauses: Vec<panelshield_ir::Clause>,
}

/// A control.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControlInfo {
    /// The id steps use.
    pub id: String,
    /// `button`, `selector`, `toggle`, `knob`, `indicator` or `display`.
    pub kind: &'static str,
    /// The label on the panel.
    pub label: String,
    /// Named positions (selectors, toggles).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub positions: Vec<String>,
    /// The primitives a step on it may use (`selector`, `mode_switch`,
    /// `control_trigger`, `set_point`, `safety_check`; `observe` for every
    /// indicator and display).
    pub primitives: Vec<String>,
    /// A knob's set-point unit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// A knob's set-point range: the declared range of the variable it sets.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 2]>,
    /// The conditions `safety_check` accepts on this control.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub conditions: Vec<String>,
    /// The variable an indicator or display shows.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shows: Option<String>,
    /// One line for humans.
    pub description: String,
}

/// A state variable.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VariableInfo {
    /// The name goals and rules use.
    pub name: String,
    /// `bool`, `enum` or `number`.
    #[serde(rename = "type")]
    pub ty: &'static str,
    /// An enumeration's values.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub values: Vec<String>,
    /// A number's unit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// A number's declared range.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 2]>,
    /// Where a snapshot gives it: `readings`, `bits`, `states`, `words`, or
    /// `none` (not observable; it starts at its declared initial value).
    pub observed_in: &'static str,
    /// One line for humans.
    pub description: String,
}

/// A task template.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskInfo {
    /// The id.
    pub id: String,
    /// The phrases that name it.
    pub phrases: Vec<String>,
    /// Its goal.
    pub goal: String,
    /// One line for humans.
    pub description: String,
}

/// A rule: an LTL rule or an automaton entry.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RuleInfo {
    /// Its id.
    pub id: String,
    /// `ltl`, or the automaton table it is in (`guard`, `forbid`,
    /// `transition`, `mode`, `via`, `fault`, `unreachable`).
    pub kind: &'static str,
    /// The formula of an LTL rule.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub formula: Option<String>,
    /// The clauses it cites.
    pub clauses: Vec<String>,
    /// One line for humans.
    pub explain: String,
}

fn kind_name(k: ControlKind) -> &'static str {
    match k {
        ControlKind::Button => "button",
        ControlKind::Selector => "selector",
        ControlKind::Toggle => "toggle",
        ControlKind::Knob => "knob",
        ControlKind::Indicator => "indicator",
        ControlKind::Display => "display",
    }
}

/// Describe `panel` (a panel that loaded; its automaton, when it has one,
/// is compiled to list its entries).
pub fn describe(panel: &Panel) -> Result<Description, Diagnostics> {
    let model = &panel.model;
    let controls = model
        .controls()
        .iter()
        .map(|c| {
            let cid = model.control_id(&c.id);
            let mine = || {
                model
                    .actions()
                    .iter()
                    .filter(move |a| a.control.is_some() && a.control == cid)
            };
            let mut primitives: Vec<String> = Vec::new();
            for a in mine() {
                let p = a.primitive.to_string();
                if !primitives.contains(&p) {
                    primitives.push(p);
                }
            }
            if matches!(c.kind, ControlKind::Indicator | ControlKind::Display)
                && !primitives.iter().any(|p| p == "observe")
            {
                primitives.push(PrimitiveKind::Observe.to_string());
            }
            const ORDER: [&str; 7] = [
                "selector",
                "mode_switch",
                "control_trigger",
                "set_point",
                "safety_check",
                "observe",
                "wait",
            ];
            primitives.sort_by_key(|p| ORDER.iter().position(|o| o == p));
            let mut conditions: Vec<String> = Vec::new();
            for a in mine().filter(|a| a.primitive == PrimitiveKind::SafetyCheck) {
                if let Some(arg) = a.arg {
                    let s = model.symbol(arg).to_string();
                    if !conditions.contains(&s) {
                        conditions.push(s);
                    }
                }
            }
            let range = (c.kind == ControlKind::Knob)
                .then(|| {
                    mine()
                        .filter(|a| a.primitive == PrimitiveKind::SetPoint)
                        .flat_map(|a| a.cases.iter().flat_map(|k| k.set.iter()))
                        .find(|(_, e)| *e == panelshield_ir::Effect::Arg)
                        .and_then(|(v, _)| match &model.var(*v).ty {
                            VarType::Number { min, max, .. } => Some([*min, *max]),
                            _ => None,
                        })
                })
                .flatten();
            ControlInfo {
                id: c.id.clone(),
                kind: kind_name(c.kind),
                label: c.label.clone(),
                positions: c.positions.clone(),
                primitives,
                unit: c.unit.clone(),
                range,
                conditions,
                shows: c.shows.map(|v| model.var(v).name.clone()),
                description: c.description.clone(),
            }
        })
        .collect();
    let variables = model
        .vars()
        .iter()
        .map(|v| {
            let (ty, values, unit, range) = match &v.ty {
                VarType::Bool => ("bool", vec![], None, None),
                VarType::Enum { values } => ("enum", values.clone(), None, None),
                VarType::Number { unit, min, max, .. } => {
                    ("number", vec![], Some(unit.clone()), Some([*min, *max]))
                }
            };
            VariableInfo {
                name: v.name.clone(),
                ty,
                values,
                unit,
                range,
                observed_in: match v.observe {
                    Observe::Reading => "readings",
                    Observe::Bit => "bits",
                    Observe::State => "states",
                    Observe::WordBit { .. } => "words",
                    Observe::None { .. } => "none",
                },
                description: v.description.clone(),
            }
        })
        .collect();
    let mut rules: Vec<RuleInfo> = panel
        .rules
        .iter()
        .map(|r| RuleInfo {
            id: r.id.clone(),
            kind: "ltl",
            formula: Some(r.formula.clone()),
            clauses: r.clauses.clone(),
            explain: r.explain.clone(),
        })
        .collect();
    if !matches!(panel.reserved_section("fsm"), Ok(None)) {
        let a = fsm::Automaton::from_panel(panel)?;
        rules.extend(
            a.entries()
                .iter()
                .filter(|e| e.kind() != fsm::EntryKind::Builtin)
                .map(|e| RuleInfo {
                    id: e.id().to_string(),
                    kind: e.kind().name(),
                    formula: None,
                    clauses: e.clauses().to_vec(),
                    explain: e.explain().to_string(),
                }),
        );
    }
    Ok(Description {
        panel: panel.name().to_string(),
        title: panel.title.clone(),
        description: panel.description.clone(),
        hash: panel.source_hash(),
        controls,
        variables,
        snapshots: panel.snapshots.iter().map(|(n, _)| n.clone()).collect(),
        default_snapshot: panel.default_snapshot.clone(),
        tasks: panel
            .tasks
            .iter()
            .map(|t| TaskInfo {
                id: t.id.clone(),
                phrases: t.phrases.clone(),
                goal: t.goal_text.clone(),
                description: t.description.clone(),
            })
            .collect(),
        rules,
        clauses: model.clauses().to_vec(),
    })
}

impl Description {
    /// The description as text for a terminal, names escaped
    /// ([`panelshield_ir::text::escape`]).
    #[must_use]
    pub fn to_text(&self) -> String {
        use std::fmt::Write as _;
        let e = |x: &str| panelshield_ir::text::escape(x).into_owned();
        let mut s = String::new();
        let _ = writeln!(s, "{} — {}", e(&self.panel), e(&self.title));
        if !self.description.is_empty() {
            let _ = writeln!(s, "{}", e(&self.description));
        }
        let _ = writeln!(s, "\ncontrols ({}):", self.controls.len());
        for c in &self.controls {
            let mut line = format!("  {} [{}] \"{}\"", e(&c.id), c.kind, e(&c.label));
            if !c.positions.is_empty() {
                let ps: Vec<String> = c.positions.iter().map(|p| e(p)).collect();
                let _ = write!(line, " positions {}", ps.join(" | "));
            }
            if let Some([lo, hi]) = c.range {
                let _ = write!(
                    line,
                    " range {lo}..{hi} {}",
                    e(c.unit.as_deref().unwrap_or(""))
                );
            }
            if let Some(v) = &c.shows {
                let _ = write!(line, " shows {}", e(v));
            }
            let _ = write!(line, "; steps: {}", c.primitives.join(", "));
            if !c.conditions.is_empty() {
                let cs: Vec<String> = c.conditions.iter().map(|p| e(p)).collect();
                let _ = write!(line, "; checks: {}", cs.join(", "));
            }
            let _ = writeln!(s, "{line}");
        }
        let _ = writeln!(s, "\nvariables ({}):", self.variables.len());
        for v in &self.variables {
            let ty = match (v.ty, &v.range) {
                ("enum", _) => {
                    let vs: Vec<String> = v.values.iter().map(|x| e(x)).collect();
                    format!("enum {}", vs.join(" | "))
                }
                ("number", Some([lo, hi])) => {
                    format!("number {lo}..{hi} {}", e(v.unit.as_deref().unwrap_or("")))
                }
                (t, _) => t.to_string(),
            };
            let _ = writeln!(s, "  {}: {ty} (from {})", e(&v.name), v.observed_in);
        }
        let snaps: Vec<String> = self.snapshots.iter().map(|x| e(x)).collect();
        let _ = writeln!(s, "\nsnapshots: {}", snaps.join(", "));
        if let Some(d) = &self.default_snapshot {
            let _ = writeln!(s, "default snapshot: {}", e(d));
        }
        let _ = writeln!(s, "\ntasks ({}):", self.tasks.len());
        for t in &self.tasks {
            let ps: Vec<String> = t.phrases.iter().map(|p| format!("\"{}\"", e(p))).collect();
            let _ = writeln!(s, "  {}: {} — goal {}", e(&t.id), ps.join(", "), e(&t.goal));
        }
        let _ = writeln!(s, "\nrules ({}):", self.rules.len());
        for r in &self.rules {
            let cs: Vec<String> = r.clauses.iter().map(|c| e(c)).collect();
            let _ = writeln!(
                s,
                "  {} [{}] {}{} ({})",
                e(&r.id),
                r.kind,
                e(&r.explain),
                r.formula
                    .as_ref()
                    .map_or(String::new(), |f| format!(": {}", e(f))),
                cs.join(", ")
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use panelshield_ir::{Step, TriggerAction};

    /// Every step the description offers resolves against the model: each
    /// listed primitive with each position, a knob's range ends, each
    /// check condition; and every rule of the spec is listed.
    #[test]
    fn what_is_described_is_what_resolves() {
        for name in panelshield_ir::builtin::NAMES {
            let panel = Panel::load(name).unwrap();
            let d = describe(&panel).unwrap();
            let model = &panel.model;
            assert_eq!(d.controls.len(), model.controls().len());
            for c in &d.controls {
                assert!(!c.primitives.is_empty(), "{name}: {c:?}");
                for p in &c.primitives {
                    let steps: Vec<Step> = match p.as_str() {
                        "selector" => c
                            .positions
                            .iter()
                            .map(|x| Step::selector(&c.id, x))
                            .collect(),
                        "mode_switch" => c
                            .positions
                            .iter()
                            .map(|x| Step::mode_switch(&c.id, x))
                            .collect(),
                        "control_trigger" => {
                            if c.kind == "button" {
                                vec![Step::press(&c.id), Step::release(&c.id)]
                            } else {
                                vec![Step::ControlTrigger {
                                    control: c.id.clone(),
                                    action: TriggerAction::Toggle,
                                }]
                            }
                        }
                        "set_point" => {
                            let [lo, hi] = c.range.expect("a knob has a range");
                            let unit = c.unit.clone().unwrap_or_default();
                            vec![
                                Step::set_point(&c.id, lo, &unit),
                                Step::set_point(&c.id, hi, &unit),
                            ]
                        }
                        "safety_check" => c
                            .conditions
                            .iter()
                            .map(|x| Step::safety_check(&c.id, x))
                            .collect(),
                        "observe" => vec![Step::observe(&c.id)],
                        other => panic!("{name}: unexpected primitive {other}"),
                    };
                    assert!(!steps.is_empty(), "{name}: {c:?} {p}");
                    // A selector's positions may be split between
                    // primitives (the main switch turns by mode_switch
                    // only): at least one step of each primitive resolves.
                    assert!(
                        steps.iter().any(|s| model.resolve_step(s).is_ok()),
                        "{name}: {c:?} {p}"
                    );
                }
            }
            let ltl = d.rules.iter().filter(|r| r.kind == "ltl").count();
            assert_eq!(ltl, panel.rules.len());
            assert!(
                d.rules.len() > ltl,
                "{name}: the automaton's entries are listed"
            );
            assert_eq!(d.tasks.len(), panel.tasks.len());
            assert!(!d.to_text().is_empty());
        }
    }
}
