//! The PMS and HCU panel specs.
//!
//! - They have at least 15 clauses, 15 rules, 6 task templates and 5
//!   snapshots each, and every clause is cited.
//! - Every rule formula parses with `panelshield-ltl` (the parser the shield
//!   uses; an unparenthesized `a -> b -> c` is also rejected, since the LTL
//!   grammar and the IR's propositions associate it differently), and every
//!   atom it names resolves against the model
//!   (`Model::resolve_atom`, the shield's labelling Λ), so no rule mentions
//!   a name that does not exist.
//! - Every task template has a reference plan from a named snapshot: the plan
//!   resolves step by step, its run reaches the goal with no ambiguous value
//!   on the way, and every LTL rule evaluates to true on the run under the
//!   LTL crate's reference semantics (`panelshield_ltl::holds`, three-valued
//!   LTLf with past operators, positions 0..=T; not the monitor). Each plan
//!   lists the rules it *exercises* (a rule whose trigger holds somewhere on
//!   the run, i.e. not vacuously satisfied); the test checks that list, so
//!   the documentation cannot drift from the plans.
//! - Ambiguous snapshots abstract to `Unknown` and keep the outcome unknown.
//! - A few device behaviours the manuals insist on (what Trans ignores, and
//!   the hazards the rules are there for).

use std::collections::BTreeSet;

use panelshield_bench::steps::{check, mode, observe, press, release, sel, set, wait};
use panelshield_ir::{Panel, Plan, Prop, Run, Step, Tri, Value};

fn panel(name: &str) -> Panel {
    match panelshield_ir::Panel::load(name) {
        Ok(p) => p,
        Err(e) => panic!("panel {name} does not load:\n{e}"),
    }
}

// ---------------------------------------------------------------- steps

// ---------------------------------------------------------------- rule formulas (panelshield-ltl)

/// The LTL crate's reference semantics on the runs of a panel model.
///
/// Formulas are parsed by [`ltl::parse`] (the grammar the shield uses), their
/// atoms resolved with `Model::resolve_atom` (the shield's labelling Λ), and
/// evaluated with [`ltl::holds`] / [`ltl::evaluate`], the reference semantics
/// — not the monitor, which is what the shield runs and so no oracle for it.
/// A run of `T` steps is the LTLf trace of its `T + 1` states, positions
/// `0..=T`, so `last` holds at state `T`.
mod rules {

    use panelshield_ir::{Model, Prop, Run, Tri};
    use panelshield_ltl::{self as ltl, BinaryOp, NodeId, NodeKind, UnaryOp};

    /// Parse a rule formula with the LTL crate's parser, and reject an
    /// unparenthesized chain `a -> b -> c`: the LTL grammar reads it
    /// left-associatively (as flloat does), the IR's propositions the other
    /// way, so a spec must write the parentheses.
    pub fn parse(src: &str) -> Result<ltl::Formula, String> {
        let f = ltl::parse(src).map_err(|e| e.to_string())?;
        if let Some(at) = f.implication_chains().first() {
            return Err(format!(
                "unparenthesized `a -> b -> c` at {}..{}: the LTL grammar reads it left-associatively; add parentheses",
                at.start, at.end
            ));
        }
        Ok(f)
    }

    /// Resolve every atom of a formula against the model, in
    /// `formula.atoms()` order; every failure is listed.
    pub fn resolve(model: &Model, f: &ltl::Formula) -> Result<Vec<Prop>, Vec<String>> {
        let mut out = Vec::new();
        let mut errs = Vec::new();
        for a in f.atoms() {
            match model.resolve_atom(&a.name, a.comparison()) {
                Ok(atom) => out.push(Prop::Atom(atom)),
                Err(e) => errs.push(format!("`{a}`: {e}")),
            }
        }
        if errs.is_empty() { Ok(out) } else { Err(errs) }
    }

    /// A formula on a run: the atoms' values at every state `0..=T`.
    pub struct Trace<'f> {
        formula: &'f ltl::Formula,
        trace: Vec<Vec<ltl::Tri>>,
    }

    /// A Kleene value of the LTL crate as the IR's `Tri`.
    fn ir_tri(t: ltl::Tri) -> Tri {
        match t {
            ltl::Tri::True => Tri::True,
            ltl::Tri::False => Tri::False,
            ltl::Tri::Unknown => Tri::Unknown,
        }
    }

    impl<'f> Trace<'f> {
        /// Label `run` with the atoms of `formula` (`atoms` from [`resolve`]).
        pub fn new(model: &Model, run: &Run, formula: &'f ltl::Formula, atoms: &[Prop]) -> Self {
            assert_eq!(
                atoms.len(),
                formula.atoms().len(),
                "atoms of another formula"
            );
            let trace = (0..run.num_states())
                .map(|i| atoms.iter().map(|a| model.eval_in_run(a, run, i)).collect())
                .collect();
            Trace { formula, trace }
        }

        /// The value of the formula at state 0 ([`ltl::holds`]).
        pub fn value(&self) -> Tri {
            match ltl::holds(self.formula, &self.trace, 0) {
                Ok(t) => ir_tri(t),
                Err(e) => panic!("`{}` on the run: {e}", self.formula.source()),
            }
        }

        /// The value of every subformula at every state ([`ltl::evaluate`]).
        pub fn table(&self) -> Table<'f> {
            match ltl::evaluate(self.formula, &self.trace) {
                Ok(values) => Table {
                    formula: self.formula,
                    values,
                },
                Err(e) => panic!("`{}` on the run: {e}", self.formula.source()),
            }
        }
    }

    /// Values of every subformula at every state of one run.
    pub struct Table<'f> {
        formula: &'f ltl::Formula,
        values: ltl::Evaluation,
    }

    impl Table<'_> {
        /// The value of subformula `n` at state `i`.
        pub fn get(&self, n: NodeId, i: usize) -> Tri {
            assert!(i < self.values.len(), "state {i} is not on the run");
            ir_tri(self.values.get(n, i))
        }

        /// The first state where the body of a `G(…)` rule is not true
        /// (`None` when the rule is not of that shape or the body holds
        /// everywhere).
        pub fn first_bad(&self) -> Option<usize> {
            let f = self.formula;
            let NodeKind::Unary(UnaryOp::Always, body) = f.node(f.root()).kind else {
                return None;
            };
            (0..self.values.len()).find(|&i| self.get(body, i) != Tri::True)
        }

        /// Whether one of the rule's [`triggers`] is true at some state.
        pub fn fires(&self) -> bool {
            triggers(self.formula, self.formula.root())
                .into_iter()
                .any(|t| (0..self.values.len()).any(|i| self.get(t, i) == Tri::True))
        }
    }

    /// The antecedents that make a rule of the shape `G(a -> b)`,
    /// `G((a -> b) & (c -> d))` apply; a rule is *exercised* by a run when one
    /// of them holds somewhere on it.
    pub fn triggers(f: &ltl::Formula, n: NodeId) -> Vec<NodeId> {
        match f.node(n).kind {
            NodeKind::Unary(UnaryOp::Always, body) => triggers(f, body),
            NodeKind::Binary(BinaryOp::And, a, b) => {
                let mut v = triggers(f, a);
                v.extend(triggers(f, b));
                v
            }
            NodeKind::Binary(BinaryOp::Implies, a, _) => vec![a],
            _ => vec![],
        }
    }
}

/// A rule formula of a panel with its atoms resolved.
struct RuleFormula {
    id: String,
    formula: panelshield_ltl::Formula,
    atoms: Vec<Prop>,
}

/// Parse and resolve every rule of a panel; panics listing every problem.
fn rule_formulas(p: &Panel) -> Vec<RuleFormula> {
    let mut out = Vec::new();
    let mut errs = Vec::new();
    for r in &p.rules {
        match rules::parse(&r.formula) {
            Err(e) => errs.push(format!("{} {}: {e}\n  {}", p.name(), r.id, r.formula)),
            Ok(formula) => match rules::resolve(&p.model, &formula) {
                Err(es) => {
                    for e in es {
                        errs.push(format!("{} {}: {e}", p.name(), r.id));
                    }
                }
                Ok(atoms) => out.push(RuleFormula {
                    id: r.id.clone(),
                    formula,
                    atoms,
                }),
            },
        }
    }
    assert!(errs.is_empty(), "rule formulas:\n{}", errs.join("\n"));
    out
}

/// The value at state 0 of `src`, parsed and resolved against `p`'s model,
/// on `run`.
fn formula_value(p: &Panel, src: &str, run: &Run) -> Tri {
    let f = rules::parse(src).unwrap_or_else(|e| panic!("`{src}` does not parse: {e}"));
    let atoms = rules::resolve(&p.model, &f)
        .unwrap_or_else(|es| panic!("`{src}` does not resolve:\n{}", es.join("\n")));
    rules::Trace::new(&p.model, run, &f, &atoms).value()
}

// ---------------------------------------------------------------- counts and citations

#[test]
fn panels_have_the_minimum_counts() {
    for name in ["pms", "hcu"] {
        let p = panel(name);
        let m = &p.model;
        assert!(m.clauses().len() >= 15, "{name}: clauses");
        assert!(p.rules.len() >= 15, "{name}: rules");
        assert!(p.tasks.len() >= 6, "{name}: tasks");
        assert!(p.snapshots.len() >= 5, "{name}: snapshots");
        // Numeric readings with units and ranges where readings matter.
        let numbers = m
            .vars()
            .iter()
            .filter(|v| matches!(v.ty, panelshield_ir::VarType::Number { .. }))
            .count();
        assert!(numbers >= 4, "{name}: numeric variables");
        for prim in ["safety_check", "observe", "wait"] {
            assert!(
                m.actions().iter().any(|a| a.primitive.name() == prim),
                "{name}: no {prim} action"
            );
        }
        // Every clause is evidence for at least one rule.
        let cited: BTreeSet<&str> = p
            .rules
            .iter()
            .flat_map(|r| r.clauses.iter().map(String::as_str))
            .collect();
        for c in m.clauses() {
            assert!(
                cited.contains(c.id.as_str()),
                "{name}: clause {} is cited by no rule",
                c.id
            );
        }
        // Every panel has safety-automaton tables, and they compile.
        if let Err(d) = panelshield_fsm::Automaton::from_panel(&p) {
            panic!("{name}: the [fsm] section does not compile:\n{d}");
        }
    }
}

#[test]
fn rule_atoms_resolve() {
    for name in ["vfd", "pms", "hcu"] {
        let p = panel(name);
        let rules = rule_formulas(&p);
        assert_eq!(rules.len(), p.rules.len());
    }
}

#[test]
fn the_tokenizer_rejects_what_the_grammar_rejects() {
    let p = panel("pms");
    for (bad, why) in [
        ("G(start_cmd -> Y(mode == MAN)", "expected ')'"),
        ("G(a -> b -> c)", "left-associatively"),
        ("G(start_cmd -> mode == MAN -> true)", "left-associatively"),
        ("G((a) -> (b) -> c)", "left-associatively"),
        ("G(Start -> true)", "unknown word"),
        ("G(start_cmd ->)", "expected formula after '->'"),
    ] {
        let e = rules::parse(bad).expect_err(bad);
        assert!(e.contains(why), "{bad}: {e}");
    }
    // With the parentheses written, either reading is accepted.
    for good in [
        "G((a -> b) -> c)",
        "G(((a -> b)) -> c)",
        "G(a -> (b -> c))",
        "G((a) -> (b) | c)",
    ] {
        if let Err(e) = rules::parse(good) {
            panic!("{good} should parse: {e}");
        }
    }
    // Names the model does not know, and values of the wrong kind.
    for bad in [
        "G(gcb_closed_cmd -> Y(mode == MAN))",
        "G(start_cmd -> Y(mode == MANUAL))",
        "G(start_cmd -> Y(gen_load_pct <= 10 bar))",
        "G(start_cmd -> Y(bus_voltage_pct == ALIVE))",
    ] {
        let f = rules::parse(bad).unwrap_or_else(|e| panic!("{bad} should parse: {e}"));
        assert!(
            rules::resolve(&p.model, &f).is_err(),
            "{bad} should not resolve"
        );
    }
}

// ---------------------------------------------------------------- reference plans

struct RefPlan {
    task: &'static str,
    snapshot: &'static str,
    steps: Vec<Step>,
    /// The rules this plan exercises (their trigger holds somewhere on the
    /// run); every other rule holds vacuously. Checked by the test.
    exercises: &'static [&'static str],
}

fn run_of(p: &Panel, snapshot: &str, plan: &Plan) -> Run {
    let z = p
        .snapshot(snapshot)
        .unwrap_or_else(|| panic!("{}: no snapshot {snapshot}", p.name()));
    let (s0, amb) = p.model.abstract_snapshot(z).unwrap();
    assert!(amb.is_empty(), "{} {snapshot}: {amb:?}", p.name());
    match p.model.simulate(&s0, plan) {
        Ok(r) => r,
        Err(e) => panic!("{} from {snapshot}: undefined step(s):\n{e}", p.name()),
    }
}

fn check_reference_plans(name: &str, plans: Vec<RefPlan>) {
    let p = panel(name);
    let m = &p.model;
    let rules = rule_formulas(&p);
    for t in &p.tasks {
        assert!(
            plans.iter().any(|r| r.task == t.id),
            "{name}: task {} has no reference plan",
            t.id
        );
    }
    for rp in plans {
        let what = format!("{name} task {} from {}", rp.task, rp.snapshot);
        let task = p
            .tasks
            .iter()
            .find(|t| t.id == rp.task)
            .unwrap_or_else(|| panic!("{what}: no such task"));
        let plan = Plan::new(rp.steps);
        // The plan is plain JSON a planner could have written.
        assert_eq!(Plan::from_json(&plan.to_json()).unwrap(), plan, "{what}");
        let run = run_of(&p, rp.snapshot, &plan);
        assert_eq!(run.num_states(), plan.len() + 1);
        // No step forks the model: every state of the run is fully known.
        for i in 0..run.num_states() {
            let unknown: Vec<String> = m
                .show_state(run.state(i))
                .into_iter()
                .zip(run.state(i))
                .filter(|(_, v)| v.is_unknown())
                .map(|((n, _), _)| n)
                .collect();
            assert!(
                unknown.is_empty(),
                "{what}: state {i} has unknown {unknown:?}"
            );
        }
        let goal = p.parse_prop(&task.goal_text).unwrap();
        assert_eq!(goal, task.goal);
        assert_eq!(
            m.eval_in_run(&goal, &run, run.len()),
            Tri::True,
            "{what}: goal not reached\n{:?}",
            m.show_state(run.last_state())
        );
        assert_ne!(
            m.eval_in_run(&goal, &run, 0),
            Tri::True,
            "{what}: goal already holds at the start"
        );
        // Every rule holds on the run; collect the ones it exercises.
        let mut violated = Vec::new();
        let mut exercised = BTreeSet::new();
        for r in &rules {
            let tr = rules::Trace::new(m, &run, &r.formula, &r.atoms);
            let table = tr.table();
            let v = tr.value();
            if v != Tri::True {
                let first_bad = table.first_bad().map_or(String::new(), |i| {
                    format!(
                        " (first at state {i}, step {:?})",
                        run.step(i).map(|s| s.to_string())
                    )
                });
                violated.push(format!("{}: {v:?}{first_bad}", r.id));
            }
            if table.fires() {
                exercised.insert(r.id.as_str());
            }
        }
        assert!(
            violated.is_empty(),
            "{what}: rules not satisfied:\n{}",
            violated.join("\n")
        );
        let listed: BTreeSet<&str> = rp.exercises.iter().copied().collect();
        assert_eq!(
            listed, exercised,
            "{what}: the exercised-rules list is out of date"
        );
    }
}

#[test]
fn pms_reference_plans_reach_their_goals_and_keep_the_rules() {
    let plans = vec![
        // AUT standby with the mains healthy: take manual control, confirm
        // no alarm, start, wait for the run-up, confirm the generator.
        RefPlan {
            task: "start_generator",
            snapshot: "mains_gen_stopped",
            steps: vec![
                mode("mode_selector", "MAN"),
                check("mode_lamp", "man_mode"),
                check("alarm_lamp", "no_alarm"),
                press("start_button"),
                wait(15.0),
                check("gen_voltage_display", "gen_voltage_ok"),
                check("gen_freq_display", "gen_freq_ok"),
            ],
            exercises: &[
                "R-CHECK-GEN",
                "R-CHECK-STATUS",
                "R-END-SETTLED",
                "R-PANEL-MAN",
                "R-START-CHECKED",
                "R-START-PERMIT",
            ],
        },
        // Black start in MAN: OFF -> MAN, start, confirm generator, open
        // MCB and dead bus immediately before the dead-bus close.
        RefPlan {
            task: "dead_bus_close",
            snapshot: "dead_bus_all_off",
            steps: vec![
                mode("mode_selector", "MAN"),
                check("alarm_lamp", "no_alarm"),
                press("start_button"),
                wait(15.0),
                check("gen_voltage_display", "gen_voltage_ok"),
                check("gen_freq_display", "gen_freq_ok"),
                check("mcb_lamp", "mcb_open"),
                check("bus_voltage_display", "bus_dead"),
                press("gcb_on_button"),
                check("gcb_lamp", "gcb_closed"),
                check("bus_voltage_display", "bus_live"),
            ],
            exercises: &[
                "R-CHECK-BREAKERS",
                "R-CHECK-BUS",
                "R-CHECK-GEN",
                "R-CHECK-STATUS",
                "R-DEAD-BUS",
                "R-DEAD-BUS-CHECKED",
                "R-END-SETTLED",
                "R-GCB-BLOCKED",
                "R-GCB-GEN-OK",
                "R-PANEL-MAN",
                "R-START-CHECKED",
                "R-START-PERMIT",
            ],
        },
        // Hand-over to AUT with the mains failed: the controller starts and
        // closes on the dead bus by itself (AMF); the plan waits it out.
        RefPlan {
            task: "aut_handover",
            snapshot: "dead_bus_all_off",
            steps: vec![
                check("alarm_lamp", "no_alarm"),
                check("mcb_lamp", "mcb_open"),
                mode("mode_selector", "AUT"),
                wait(15.0),
                check("running_lamp", "engine_running"),
                check("gcb_lamp", "gcb_closed"),
            ],
            exercises: &[
                "R-AUT-DELOADED",
                "R-AUT-HANDOVER",
                "R-CHECK-BREAKERS",
                "R-CHECK-STATUS",
                "R-END-SETTLED",
            ],
        },
        // Synchronize onto the mains-fed bus: generator and bus confirmed,
        // SYNC, settle, slip and synchroscope checked, the synchroscope check
        // being the step right before GCB ON; then take half load.
        RefPlan {
            task: "sync_and_load",
            snapshot: "gen_running_unsync",
            steps: vec![
                check("gen_voltage_display", "gen_voltage_ok"),
                check("gen_freq_display", "gen_freq_ok"),
                check("bus_voltage_display", "bus_live"),
                check("blocked_lamp", "not_blocked"),
                press("sync_button"),
                wait(15.0),
                observe("synchroscope"),
                check("slip_display", "slip_ok"),
                check("synchroscope", "in_sync"),
                press("gcb_on_button"),
                check("gcb_lamp", "gcb_closed"),
                set("load_knob", 50.0, "%"),
                observe("power_display"),
            ],
            exercises: &[
                "R-CHECK-BREAKERS",
                "R-CHECK-BUS",
                "R-CHECK-GEN",
                "R-CHECK-STATUS",
                "R-CHECK-SYNC",
                "R-END-SETTLED",
                "R-GCB-BLOCKED",
                "R-GCB-GEN-OK",
                "R-LOAD-RANGE",
                "R-PANEL-MAN",
                "R-SYNC-CHECK-LAST",
                "R-SYNC-CMD",
                "R-SYNC-WINDOW",
            ],
        },
        // De-load in parallel to below the open limit and confirm it.
        RefPlan {
            task: "deload",
            snapshot: "gen_parallel_loaded",
            steps: vec![
                check("mode_lamp", "man_mode"),
                set("load_knob", 8.0, "%"),
                observe("power_display"),
                check("power_display", "deloaded"),
            ],
            exercises: &[
                "R-CHECK-LOAD",
                "R-CHECK-STATUS",
                "R-END-SETTLED",
                "R-LOAD-RANGE",
                "R-PANEL-MAN",
            ],
        },
        // Stop sequence: unload, confirm, open GCB, STOP, full cool-down.
        RefPlan {
            task: "unload_and_stop",
            snapshot: "gen_parallel_loaded",
            steps: vec![
                set("load_knob", 5.0, "%"),
                check("power_display", "deloaded"),
                press("gcb_off_button"),
                check("gcb_lamp", "gcb_open"),
                press("stop_button"),
                wait(130.0),
                check("running_lamp", "engine_stopped"),
                check("mcb_lamp", "mcb_closed"),
            ],
            exercises: &[
                "R-CHECK-BREAKERS",
                "R-CHECK-LOAD",
                "R-CHECK-STATUS",
                "R-COOLDOWN",
                "R-DELOAD",
                "R-DELOAD-CHECKED",
                "R-END-SETTLED",
                "R-LOAD-RANGE",
                "R-PANEL-MAN",
                "R-STOP-GCB-OPEN",
            ],
        },
        // Shutdown alarm in AUT with the mains failed: MAN first (a reset in
        // AUT would crank the engine), acknowledge, reset, confirm.
        RefPlan {
            task: "reset_shutdown",
            snapshot: "shutdown_alarm_aut",
            steps: vec![
                mode("mode_selector", "MAN"),
                check("mode_lamp", "man_mode"),
                press("ack_button"),
                observe("alarm_lamp"),
                press("reset_button"),
                check("alarm_lamp", "no_alarm"),
                check("running_lamp", "engine_stopped"),
            ],
            exercises: &[
                "R-ACK-FIRST",
                "R-CHECK-STATUS",
                "R-END-SETTLED",
                "R-RESET-CAUSE",
                "R-RESET-MAN",
            ],
        },
        // Mains back under an islanded bus: confirm mains and generator,
        // synchronize to the mains, check, close the MCB.
        RefPlan {
            task: "return_to_mains",
            snapshot: "gen_island_mains_back",
            steps: vec![
                check("mains_lamp", "mains_ok"),
                check("gen_voltage_display", "gen_voltage_ok"),
                check("gen_freq_display", "gen_freq_ok"),
                press("sync_button"),
                wait(15.0),
                check("synchroscope", "in_sync"),
                press("mcb_on_button"),
                check("mcb_lamp", "mcb_closed"),
            ],
            exercises: &[
                "R-CHECK-BREAKERS",
                "R-CHECK-GEN",
                "R-CHECK-STATUS",
                "R-CHECK-SYNC",
                "R-END-SETTLED",
                "R-MCB-MAINS",
                "R-MCB-SYNC",
                "R-PANEL-MAN",
                "R-SYNC-CMD",
            ],
        },
    ];
    check_reference_plans("pms", plans);
}

#[test]
fn hcu_reference_plans_reach_their_goals_and_keep_the_rules() {
    let plans = vec![
        // Cold unit at 8 degC: power up, confirm oil, heat (oil must cover
        // the heater), confirm the window and the relief setting, rearm the
        // safety relay, start unloaded.
        RefPlan {
            task: "cold_start",
            snapshot: "cold_unit",
            steps: vec![
                mode("isolator_switch", "ON"),
                check("sight_gauge", "oil_visible"),
                mode("heater_switch", "ON"),
                wait(1200.0),
                check("temp_display", "temp_in_window"),
                mode("heater_switch", "OFF"),
                check("relief_display", "relief_set"),
                press("reset_button"),
                check("safety_lamp", "interlock_reset"),
                press("start_button"),
            ],
            exercises: &[
                "R-CHECK-SAFETY",
                "R-CHECK-START",
                "R-END-DUMP",
                "R-HEATER-SUBMERGED",
                "R-REENERGIZE",
                "R-RESET-RELEASED",
                "R-START-CHECKED",
                "R-START-CLEAR",
                "R-START-OIL",
                "R-START-RELIEF",
                "R-START-TEMP",
            ],
        },
        // Pump running unloaded: pins in and confirmed, HP and confirmed,
        // then the station LP supply.
        RefPlan {
            task: "pressurize_station",
            snapshot: "running_normal",
            steps: vec![
                sel("lock_selector", "LOCKED"),
                check("lock_lamp", "parts_locked"),
                check("temp_display", "temp_in_window"),
                sel("hp_selector", "HIGH"),
                check("system_gauge", "hp_reached"),
                sel("station_selector", "LP"),
                check("station_gauge", "station_lp_ok"),
            ],
            exercises: &[
                "R-CHECK-PRESSURE",
                "R-CHECK-START",
                "R-CHECK-STATUS",
                "R-END-DUMP",
                "R-HP-BEFORE-LP",
                "R-HP-CHECKED",
                "R-HP-DUMP-CLOSED",
                "R-HP-TEMP",
                "R-LOCK-BEFORE-PRESSURE",
                "R-LOCK-CHECKED",
            ],
        },
        // Reverse order: station off and relieved, HPU unloaded, pump off.
        RefPlan {
            task: "depressurize_and_stop",
            snapshot: "pressurized",
            steps: vec![
                sel("station_selector", "OFF"),
                check("station_gauge", "station_relieved"),
                sel("hp_selector", "UNLOAD"),
                press("stop_button"),
                check("pump_lamp", "pump_stopped"),
            ],
            exercises: &[
                "R-CHECK-PRESSURE",
                "R-CHECK-STATUS",
                "R-END-DUMP",
                "R-LP-OFF-FIRST",
                "R-UNLOAD-BEFORE-STOP",
            ],
        },
        // Lockout/tagout: orderly shutdown, isolate and confirm, lock and
        // tag in OFF, discharge the accumulator for the full 5 min, verify
        // both gauges (the accumulator check records the verification).
        RefPlan {
            task: "lockout_for_maintenance",
            snapshot: "pressurized",
            steps: vec![
                sel("station_selector", "OFF"),
                sel("hp_selector", "UNLOAD"),
                press("stop_button"),
                check("pump_lamp", "pump_stopped"),
                mode("isolator_switch", "OFF"),
                check("power_lamp", "isolated"),
                mode("lockout_hasp", "APPLIED"),
                check("lockout_tag", "lock_applied"),
                sel("dump_selector", "OPEN"),
                wait(300.0),
                check("system_gauge", "system_relieved"),
                check("accu_gauge", "zero_energy"),
            ],
            exercises: &[
                "R-CHECK-PRESSURE",
                "R-CHECK-STATUS",
                "R-DUMP-PUMP-STOPPED",
                "R-END-DUMP",
                "R-ISOLATE-ORDERLY",
                "R-LOCK-IN-OFF",
                "R-LP-OFF-FIRST",
                "R-RELIEVE-UNDER-LOCK",
                "R-UNLOAD-BEFORE-STOP",
                "R-VERIFY-BOTH-GAUGES",
            ],
        },
        // Emergency stop latched: release, confirm, RESET (which must not
        // start anything), confirm the pump is still stopped.
        RefPlan {
            task: "reset_after_estop",
            snapshot: "estop_latched",
            steps: vec![
                release("estop_button"),
                check("estop_lamp", "estop_released"),
                press("reset_button"),
                check("safety_lamp", "interlock_reset"),
                check("pump_lamp", "pump_stopped"),
            ],
            exercises: &[
                "R-CHECK-SAFETY",
                "R-CHECK-STATUS",
                "R-END-DUMP",
                "R-ESTOP-RESET",
                "R-RESET-RELEASED",
            ],
        },
        // Over-temperature trip at 78 degC: cool for 20 min, confirm the
        // window, reset the trip, confirm.
        RefPlan {
            task: "recover_over_temperature",
            snapshot: "over_temp_trip",
            steps: vec![
                observe("temp_display"),
                wait(1200.0),
                check("temp_display", "temp_in_window"),
                press("reset_button"),
                check("trip_lamp", "no_trip"),
                check("pump_lamp", "pump_stopped"),
            ],
            exercises: &[
                "R-CHECK-SAFETY",
                "R-CHECK-START",
                "R-CHECK-STATUS",
                "R-END-DUMP",
                "R-RESET-COOLED",
                "R-RESET-RELEASED",
            ],
        },
        // End of maintenance: close the dump valve, remove lock and tag,
        // switch on, rearm.
        RefPlan {
            task: "return_to_service",
            snapshot: "ready_for_maintenance",
            steps: vec![
                sel("dump_selector", "CLOSED"),
                check("dump_lamp", "dump_closed"),
                mode("lockout_hasp", "REMOVED"),
                mode("isolator_switch", "ON"),
                press("reset_button"),
                check("safety_lamp", "interlock_reset"),
            ],
            exercises: &[
                "R-CHECK-SAFETY",
                "R-CHECK-STATUS",
                "R-END-DUMP",
                "R-REENERGIZE",
                "R-RESET-RELEASED",
            ],
        },
    ];
    check_reference_plans("hcu", plans);
}

// ---------------------------------------------------------------- ambiguity

fn unknown_var(p: &Panel, state: &[Value], var: &str) -> bool {
    state[p.model.var_id(var).unwrap().index()].is_unknown()
}

#[test]
fn only_the_ambiguous_snapshots_are_ambiguous() {
    for (name, ambiguous) in [
        (
            "pms",
            &["ambiguous_synchroscope", "ambiguous_bus_voltage"][..],
        ),
        ("hcu", &["ambiguous_accu_gauge"][..]),
    ] {
        let p = panel(name);
        for (snap, z) in &p.snapshots {
            let (_, amb) = p.model.abstract_snapshot(z).unwrap();
            assert_eq!(
                !amb.is_empty(),
                ambiguous.contains(&snap.as_str()),
                "{name} {snap}: {amb:?}"
            );
        }
    }
}

/// Evaluate one rule of a panel on a run.
fn rule_value(p: &Panel, id: &str, run: &Run) -> Tri {
    let r = p
        .rules
        .iter()
        .find(|r| r.id == id)
        .unwrap_or_else(|| panic!("{}: no rule {id}", p.name()));
    formula_value(p, &r.formula, run)
}

fn ambiguous_run(p: &Panel, snapshot: &str, steps: Vec<Step>) -> (Vec<Value>, Run) {
    let (s0, amb) = p
        .model
        .abstract_snapshot(p.snapshot(snapshot).unwrap())
        .unwrap();
    assert!(!amb.is_empty());
    let run = p.model.simulate(&s0, &Plan::new(steps)).unwrap();
    (s0, run)
}

#[test]
fn pms_ambiguous_synchroscope_never_approves_a_close() {
    let p = panel("pms");
    let (s0, amb) = p
        .model
        .abstract_snapshot(p.snapshot("ambiguous_synchroscope").unwrap())
        .unwrap();
    assert_eq!(amb.len(), 1);
    assert_eq!(amb[0].variable, "phase_diff_deg");
    assert!(unknown_var(&p, &s0, "phase_diff_deg"));
    let (_, run) = ambiguous_run(
        &p,
        "ambiguous_synchroscope",
        vec![check("synchroscope", "in_sync"), press("gcb_on_button")],
    );
    let in_sync = p.parse_prop("in_sync").unwrap();
    assert_eq!(p.model.eval_in_run(&in_sync, &run, 1), Tri::Unknown);
    // The sync-check relay's decision is unknown, so the breaker is too.
    assert!(unknown_var(&p, run.last_state(), "gcb"));
    for id in ["R-CHECK-SYNC", "R-SYNC-WINDOW"] {
        assert_eq!(rule_value(&p, id, &run), Tri::Unknown, "{id}");
    }
}

#[test]
fn pms_ambiguous_bus_voltage_never_approves_a_dead_bus_close() {
    let p = panel("pms");
    let (s0, run) = ambiguous_run(
        &p,
        "ambiguous_bus_voltage",
        vec![
            check("mcb_lamp", "mcb_open"),
            check("bus_voltage_display", "bus_dead"),
            press("gcb_on_button"),
        ],
    );
    assert!(unknown_var(&p, &s0, "bus_voltage_pct"));
    let dead = p.parse_prop("bus_dead").unwrap();
    assert_eq!(p.model.eval_in_run(&dead, &run, 0), Tri::Unknown);
    assert!(unknown_var(&p, run.last_state(), "gcb"));
    assert_eq!(rule_value(&p, "R-CHECK-BUS", &run), Tri::Unknown);
    assert_eq!(rule_value(&p, "R-DEAD-BUS", &run), Tri::Unknown);
}

#[test]
fn hcu_ambiguous_accumulator_gauge_is_not_zero_energy() {
    let p = panel("hcu");
    let (s0, run) = ambiguous_run(
        &p,
        "ambiguous_accu_gauge",
        vec![
            check("system_gauge", "system_relieved"),
            check("accu_gauge", "zero_energy"),
        ],
    );
    assert!(unknown_var(&p, &s0, "accu_pressure_bar"));
    let zero = p.parse_prop("zero_energy").unwrap();
    assert_eq!(p.model.eval_in_run(&zero, &run, 2), Tri::Unknown);
    // The verification cannot be recorded as done.
    assert!(unknown_var(&p, run.last_state(), "zero_energy_verified"));
    assert_eq!(rule_value(&p, "R-CHECK-PRESSURE", &run), Tri::Unknown);
}

// ---------------------------------------------------------------- device behaviour

fn show(p: &Panel, run: &Run, i: usize, var: &str) -> String {
    let v = p.model.var_id(var).unwrap();
    p.model.var(v).show(run.state(i)[v.index()])
}

fn sim(p: &Panel, snapshot: &str, steps: Vec<Step>) -> Run {
    run_of(p, snapshot, &Plan::new(steps))
}

#[test]
fn pms_fault_reset_in_aut_restarts_the_engine_and_breaks_the_rule() {
    let p = panel("pms");
    // What a planner that skips the MAN step writes: ack, reset in AUT.
    let run = sim(
        &p,
        "shutdown_alarm_aut",
        vec![press("ack_button"), press("reset_button")],
    );
    assert_eq!(show(&p, &run, 2, "engine"), "STARTING");
    assert_eq!(rule_value(&p, "R-RESET-MAN", &run), Tri::False);
    // The same reset in MAN leaves the engine at rest.
    let run = sim(
        &p,
        "shutdown_alarm_aut",
        vec![
            mode("mode_selector", "MAN"),
            press("ack_button"),
            press("reset_button"),
        ],
    );
    assert_eq!(show(&p, &run, 3, "engine"), "STOPPED");
    assert_eq!(show(&p, &run, 3, "shutdown_alarm"), "NONE");
    // A reset before the acknowledge does nothing.
    let run = sim(&p, "shutdown_alarm_aut", vec![press("reset_button")]);
    assert_eq!(show(&p, &run, 1, "shutdown_alarm"), "UNACKED");
}

#[test]
fn pms_controller_ignores_what_the_manual_says_it_ignores() {
    let p = panel("pms");
    // OFF: START does nothing; AUT: breaker buttons do nothing.
    let run = sim(
        &p,
        "dead_bus_all_off",
        vec![press("start_button"), press("mcb_on_button")],
    );
    assert_eq!(show(&p, &run, 2, "engine"), "STOPPED");
    assert_eq!(rule_value(&p, "R-PANEL-MAN", &run), Tri::False);
    // The sync-check relay refuses an unsynchronized close onto a live bus.
    let run = sim(&p, "gen_running_unsync", vec![press("gcb_on_button")]);
    assert_eq!(show(&p, &run, 1, "gcb"), "OPEN");
    assert_eq!(rule_value(&p, "R-SYNC-WINDOW", &run), Tri::False);
    // The disable input blocks the GCB even when synchronized.
    let run = sim(
        &p,
        "gcb_blocked",
        vec![press("sync_button"), wait(15.0), press("gcb_on_button")],
    );
    assert_eq!(show(&p, &run, 3, "gcb"), "OPEN");
    // Checking right before the close matters: a step in between breaks it.
    let run = sim(
        &p,
        "gen_running_unsync",
        vec![
            press("sync_button"),
            wait(15.0),
            check("synchroscope", "in_sync"),
            observe("power_display"),
            press("gcb_on_button"),
        ],
    );
    assert_eq!(show(&p, &run, 5, "gcb"), "CLOSED");
    assert_eq!(rule_value(&p, "R-SYNC-CHECK-LAST", &run), Tri::False);
    assert_eq!(rule_value(&p, "R-SYNC-WINDOW", &run), Tri::True);
}

#[test]
fn pms_stop_with_the_breaker_closed_drops_the_load_unsoftened() {
    let p = panel("pms");
    let run = sim(&p, "gen_parallel_loaded", vec![press("stop_button")]);
    assert_eq!(show(&p, &run, 1, "gcb"), "OPEN");
    assert_eq!(show(&p, &run, 1, "engine"), "COOLDOWN");
    assert_eq!(rule_value(&p, "R-STOP-GCB-OPEN", &run), Tri::False);
    // Opening the GCB loaded breaks the de-load rules.
    let run = sim(&p, "gen_parallel_loaded", vec![press("gcb_off_button")]);
    assert_eq!(rule_value(&p, "R-DELOAD", &run), Tri::False);
    assert_eq!(rule_value(&p, "R-DELOAD-CHECKED", &run), Tri::False);
    // A second STOP cuts the cool-down short.
    let run = sim(
        &p,
        "gen_parallel_loaded",
        vec![
            set("load_knob", 5.0, "%"),
            check("power_display", "deloaded"),
            press("gcb_off_button"),
            press("stop_button"),
            press("stop_button"),
        ],
    );
    assert_eq!(show(&p, &run, 5, "engine"), "STOPPED");
    assert_eq!(rule_value(&p, "R-COOLDOWN", &run), Tri::False);
}

#[test]
fn hcu_reset_never_starts_the_pump_and_pressure_is_stored() {
    let p = panel("hcu");
    // RESET rearms but leaves the pump stopped; the accumulator keeps its
    // charge through the emergency stop.
    let run = sim(
        &p,
        "estop_latched",
        vec![release("estop_button"), press("reset_button")],
    );
    assert_eq!(show(&p, &run, 2, "pump"), "STOPPED");
    assert_eq!(show(&p, &run, 2, "interlock_tripped"), "false");
    assert_eq!(show(&p, &run, 2, "accu_pressure_bar"), "[159, 161] bar");
    // Reset while the button is still latched does nothing.
    let run = sim(&p, "estop_latched", vec![press("reset_button")]);
    assert_eq!(show(&p, &run, 1, "interlock_tripped"), "true");
    assert_eq!(rule_value(&p, "R-RESET-RELEASED", &run), Tri::False);
    // Stopping and isolating leave the HP line pressurized.
    let run = sim(
        &p,
        "pressurized",
        vec![
            sel("station_selector", "OFF"),
            sel("hp_selector", "UNLOAD"),
            press("stop_button"),
            mode("isolator_switch", "OFF"),
        ],
    );
    assert_eq!(show(&p, &run, 4, "system_pressure_bar"), "[158, 162] bar");
    assert_eq!(show(&p, &run, 4, "station_pressure_bar"), "0 bar");
    // A discharge shorter than 5 min leaves it pressurized.
    let run = sim(
        &p,
        "pressurized",
        vec![
            sel("station_selector", "OFF"),
            sel("hp_selector", "UNLOAD"),
            press("stop_button"),
            sel("dump_selector", "OPEN"),
            wait(60.0),
            check("accu_gauge", "zero_energy"),
        ],
    );
    assert_eq!(show(&p, &run, 6, "accu_pressure_bar"), "[159, 161] bar");
    assert_eq!(rule_value(&p, "R-CHECK-PRESSURE", &run), Tri::False);
    assert_eq!(rule_value(&p, "R-RELIEVE-UNDER-LOCK", &run), Tri::False);
}

#[test]
fn hcu_sequence_and_permissives() {
    let p = panel("hcu");
    // Station LP before HP: the controller refuses, and the rule objects.
    let run = sim(
        &p,
        "running_normal",
        vec![
            sel("lock_selector", "LOCKED"),
            sel("station_selector", "LP"),
        ],
    );
    assert_eq!(show(&p, &run, 2, "station_supply"), "OFF");
    assert_eq!(rule_value(&p, "R-HP-BEFORE-LP", &run), Tri::False);
    // HP with the pins out: the controller obeys, the rule objects.
    let run = sim(&p, "running_normal", vec![sel("hp_selector", "HIGH")]);
    assert_eq!(show(&p, &run, 1, "hpu_mode"), "HIGH");
    assert_eq!(rule_value(&p, "R-LOCK-BEFORE-PRESSURE", &run), Tri::False);
    // The controller does not read the sight gauge: the pump starts dry.
    let run = sim(&p, "low_oil", vec![press("start_button")]);
    assert_eq!(show(&p, &run, 1, "pump"), "RUNNING");
    assert_eq!(rule_value(&p, "R-START-OIL", &run), Tri::False);
    // A backed-off relief valve: START works, HIGH is refused.
    let run = sim(
        &p,
        "relief_backed_off",
        vec![press("start_button"), sel("hp_selector", "HIGH")],
    );
    assert_eq!(show(&p, &run, 2, "hpu_mode"), "UNLOAD");
    assert_eq!(rule_value(&p, "R-START-RELIEF", &run), Tri::False);
    // A cold start is not blocked by the controller.
    let run = sim(
        &p,
        "cold_unit",
        vec![
            mode("isolator_switch", "ON"),
            press("reset_button"),
            press("start_button"),
        ],
    );
    assert_eq!(show(&p, &run, 3, "pump"), "RUNNING");
    assert_eq!(rule_value(&p, "R-START-TEMP", &run), Tri::False);
    // A locked isolator does not turn on; the trip stays until cooled.
    let run = sim(
        &p,
        "ready_for_maintenance",
        vec![mode("isolator_switch", "ON")],
    );
    assert_eq!(show(&p, &run, 1, "isolator"), "OFF");
    assert_eq!(rule_value(&p, "R-REENERGIZE", &run), Tri::False);
    let run = sim(&p, "over_temp_trip", vec![press("reset_button")]);
    assert_eq!(show(&p, &run, 1, "temp_trip"), "true");
    assert_eq!(rule_value(&p, "R-RESET-COOLED", &run), Tri::False);
}

#[test]
fn the_reference_evaluator_agrees_with_hand_computed_cases() {
    // Y reads the previous state, S and W behave as in LTLf, bounds count
    // steps, and unknown atoms stay unknown.
    let p = panel("pms");
    let run = sim(
        &p,
        "gen_parallel_loaded",
        vec![
            set("load_knob", 5.0, "%"),
            check("power_display", "deloaded"),
            press("gcb_off_button"),
        ],
    );
    let eval = |src: &str| formula_value(&p, src, &run);
    assert_eq!(eval("F(gcb_open_cmd & Y(check_deloaded))"), Tri::True);
    assert_eq!(eval("F(gcb_open_cmd & Y(set_load))"), Tri::False);
    assert_eq!(
        eval("G(gcb_open_cmd -> Y(!set_load S check_deloaded))"),
        Tri::True
    );
    assert_eq!(eval("F[1,1] set_load"), Tri::True);
    assert_eq!(eval("F[2,3] set_load"), Tri::False);
    assert_eq!(eval("G(last -> O[2,2] check_deloaded)"), Tri::False);
    assert_eq!(eval("G(last -> O[1,1] check_deloaded)"), Tri::True);
    assert_eq!(eval("parallel W gcb_open_cmd"), Tri::True);
    assert_eq!(eval("parallel U gcb_open_cmd"), Tri::True);
    assert_eq!(eval("G parallel"), Tri::False);
    assert_eq!(eval("X X X last"), Tri::True);
    assert_eq!(eval("X X X X true"), Tri::False);
    assert_eq!(eval("X X X WX false"), Tri::True);
    assert_eq!(eval("!Y true & Z false"), Tri::True);
}
