//! Graphviz pictures of the automaton, for the safety engineer's review.

use std::fmt::Write;

use petgraph::visit::EdgeRef;

use crate::automaton::{Automaton, Cell, GuardKind};
use crate::ids::{InputId, StateId};

/// Which picture [`Automaton::to_dot`] draws.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum DotView {
    /// One cluster per mode variable with its declared transitions (entry
    /// id, causing actions, mode condition), required intermediates as
    /// dashed red edges, the fault state in red, and a note listing the
    /// forbidden actions, guards and unreachable marks with their clauses.
    #[default]
    Tables,
    /// The product: every mode as a node (initial modes bold, fault modes
    /// red, unreachable ones dashed grey) labeled with the actions forbidden
    /// there, and the mode graph's edges labeled by action.
    Product,
}

fn esc(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

impl Automaton {
    /// The automaton as a Graphviz `digraph`.
    pub fn to_dot(&self, view: DotView) -> String {
        match view {
            DotView::Tables => self.dot_tables(),
            DotView::Product => self.dot_product(),
        }
    }

    fn cites(&self, e: crate::ids::EntryId) -> String {
        let e = self.entry_ref(e);
        format!("{} [{}]", e.id(), e.clauses().join(", "))
    }

    /// The name an input is drawn with: its first action class, or its step.
    fn input_label(&self, i: InputId) -> String {
        self.classes
            .iter()
            .find(|c| c.inputs.contains(i.index()))
            .map_or_else(|| self.input_name(i).to_string(), |c| c.id.clone())
    }

    fn dot_tables(&self) -> String {
        let mut o = String::new();
        let _ = writeln!(o, "digraph \"{} fsm\" {{", esc(&self.panel));
        let _ = writeln!(
            o,
            "  graph [rankdir=LR, fontname=\"Helvetica\", labelloc=t, label=\"Safety automaton of panel {}: mode tables\"];",
            esc(&self.panel)
        );
        let _ = writeln!(o, "  node [fontname=\"Helvetica\", shape=ellipse];");
        let _ = writeln!(o, "  edge [fontname=\"Helvetica\", fontsize=10];");
        for (k, m) in self.modes.iter().enumerate() {
            let _ = writeln!(o, "  subgraph cluster_m{k} {{");
            let _ = writeln!(
                o,
                "    label=\"{}  ({})\";",
                esc(&m.name),
                esc(&self.cites(m.entry))
            );
            for (vi, v) in m.values.iter().enumerate() {
                let fault = self.faults.iter().find(|f| {
                    !f.states.is_empty()
                        && (0..self.n_states).all(|s| {
                            f.states.contains(s)
                                == (self.value_index(StateId::from_index(s), k) == Some(vi as u16))
                        })
                });
                match fault {
                    Some(f) => {
                        let cleared = f
                            .cleared
                            .as_ref()
                            .map_or(String::new(), |c| format!("\\nonly when {}", esc(&c.text)));
                        let _ = writeln!(
                            o,
                            "    \"m{k}_{vi}\" [label=\"{}\\n{}\\nleft only by {}{cleared}\", shape=doublecircle, color=red, fontcolor=red];",
                            esc(v),
                            esc(self.entry_ref(f.entry).id()),
                            esc(&f.reset_text)
                        );
                    }
                    None => {
                        let _ = writeln!(o, "    \"m{k}_{vi}\" [label=\"{}\"];", esc(v));
                    }
                }
            }
            let _ = writeln!(o, "  }}");
            let d = m.values.len();
            for (ci, cell) in m.cells.iter().enumerate() {
                let (a, b) = (ci / d.max(1), ci % d.max(1));
                match *cell {
                    Cell::Declared(di) => {
                        let Some(decl) = m.decls.get(di as usize) else {
                            continue;
                        };
                        for t in decl
                            .items
                            .iter()
                            .filter_map(|&t| self.transitions.get(t as usize))
                        {
                            let when = t
                                .when
                                .as_ref()
                                .map_or(String::new(), |(_, w)| format!("\\nwhen {}", esc(w)));
                            let _ = writeln!(
                                o,
                                "  \"m{k}_{a}\" -> \"m{k}_{b}\" [label=\"{}\\nby {}{when}\"];",
                                esc(self.entry_ref(t.entry).id()),
                                esc(&t.by_text)
                            );
                        }
                    }
                    Cell::Via(vi) => {
                        let Some(v) = self.vias.get(vi as usize) else {
                            continue;
                        };
                        let _ = writeln!(
                            o,
                            "  \"m{k}_{a}\" -> \"m{k}_{b}\" [style=dashed, color=red, fontcolor=red, constraint=false, label=\"{}: only via {}\"];",
                            esc(self.entry_ref(v.entry).id()),
                            esc(m.values.get(v.via as usize).map_or("?", String::as_str))
                        );
                    }
                    Cell::Undeclared => {}
                }
            }
        }
        let mut note = String::new();
        if !self.forbids.is_empty() {
            note.push_str("Forbidden actions\\l");
            for f in &self.forbids {
                let classes: Vec<&str> = f
                    .classes
                    .iter()
                    .filter_map(|c| self.classes.get(c.index()))
                    .map(|c| c.id.as_str())
                    .collect();
                let _ = write!(
                    note,
                    "  {}: {} {}\\l",
                    esc(&self.cites(f.entry)),
                    esc(&classes.join(", ")),
                    esc(&f.text)
                );
            }
        }
        if !self.guards.is_empty() {
            note.push_str("Guards\\l");
            for g in &self.guards {
                let classes: Vec<&str> = g
                    .classes
                    .iter()
                    .filter_map(|c| self.classes.get(c.index()))
                    .map(|c| c.id.as_str())
                    .collect();
                let how = match (g.kind, classes.len()) {
                    (GuardKind::Interlock, _) => "blocked while",
                    (GuardKind::Permissive, 1) => "needs",
                    (GuardKind::Permissive, _) => "need",
                };
                let _ = write!(
                    note,
                    "  {}: {} {how} {}\\l",
                    esc(&self.cites(g.entry)),
                    esc(&classes.join(", ")),
                    esc(&g.cond.text)
                );
            }
        }
        if !self.faults.is_empty() {
            note.push_str("Fault states\\l");
            for f in &self.faults {
                let cleared = f
                    .cleared
                    .as_ref()
                    .map_or(String::new(), |c| format!(", only when {}", c.text));
                let _ = write!(
                    note,
                    "  {}: {} is left only by {}{}\\l",
                    esc(&self.cites(f.entry)),
                    esc(&f.state_text),
                    esc(&f.reset_text),
                    esc(&cleared)
                );
            }
        }
        if !self.unreachable.is_empty() {
            note.push_str("Unreachable by plan steps\\l");
            for u in &self.unreachable {
                let e = self.entry_ref(u.entry);
                let _ = write!(
                    note,
                    "  {}: {} mode(s)\\l",
                    esc(&self.cites(u.entry)),
                    u.states.count()
                );
                if !e.explain().is_empty() {
                    let _ = write!(note, "    {}\\l", esc(e.explain()));
                }
            }
        }
        if !note.is_empty() {
            let _ = writeln!(
                o,
                "  \"rules\" [shape=note, fontsize=10, label=\"{note}\"];"
            );
        }
        let _ = writeln!(o, "}}");
        o
    }

    fn dot_product(&self) -> String {
        let g = &self.graph;
        let mut o = String::new();
        let _ = writeln!(o, "digraph \"{} modes\" {{", esc(&self.panel));
        let _ = writeln!(
            o,
            "  graph [fontname=\"Helvetica\", labelloc=t, label=\"Mode graph of panel {} (initial: {})\"];",
            esc(&self.panel),
            esc(&self.initial_text)
        );
        let _ = writeln!(
            o,
            "  node [fontname=\"Helvetica\", shape=box, fontsize=10];"
        );
        let _ = writeln!(o, "  edge [fontname=\"Helvetica\", fontsize=9];");
        for s in self.states() {
            let values: Vec<&str> = self.mode(s).values().map(|(_, v)| v).collect();
            let forbidden = self.forbidden_classes(s);
            let mut label = esc(&values.join(" "));
            if !forbidden.is_empty() {
                let _ = write!(label, "\\nforbidden: {}", esc(&forbidden.join(", ")));
            }
            let mut attrs = Vec::new();
            if self.initial.contains(s.index()) {
                attrs.push("penwidth=2".to_string());
            }
            if self.faults.iter().any(|f| f.states.contains(s.index())) {
                attrs.push("color=red, fontcolor=red".to_string());
            }
            if !g.is_reachable(s) {
                attrs.push("style=dashed, color=grey, fontcolor=grey".to_string());
            }
            let extra = if attrs.is_empty() {
                String::new()
            } else {
                format!(", {}", attrs.join(", "))
            };
            let _ = writeln!(o, "  s{} [label=\"{label}\"{extra}];", s.index());
        }
        for a in self.states() {
            let mut by_target: Vec<(usize, Vec<String>)> = Vec::new();
            for e in g.graph.edges(petgraph::graph::NodeIndex::new(a.index())) {
                let t = e.target().index();
                let l = self.input_label(*e.weight());
                match by_target.iter_mut().find(|(x, _)| *x == t) {
                    Some((_, ls)) => {
                        if !ls.contains(&l) {
                            ls.push(l);
                        }
                    }
                    None => by_target.push((t, vec![l])),
                }
            }
            for (t, ls) in by_target {
                let _ = writeln!(
                    o,
                    "  s{} -> s{t} [label=\"{}\"];",
                    a.index(),
                    esc(&ls.join("\n")).replace('\n', "\\n")
                );
            }
        }
        let _ = writeln!(o, "}}");
        o
    }
}
