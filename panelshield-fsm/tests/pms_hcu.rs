//! The safety automata of the PMS and HCU panels: table-driven violations
//! caught at the right step with the right typed cause, ambiguous modes and
//! guards, suggested repairs, the emergency stop allowed everywhere, and
//! the benchmark's reference plans accepted (no false alarms).

use std::collections::BTreeMap;

use panelshield_fsm::{Automaton, Cause, EntryKind, Illegal, StateId};
use panelshield_ir::{Observation, Panel, Plan, Run, Snapshot, Step, Value, VarType};

const PMS: &str = include_str!("../../panelshield-ir/panels/pms.toml");
const HCU: &str = include_str!("../../panelshield-ir/panels/hcu.toml");
const INSTRUCTIONS: &str = include_str!("../../panelshield-bench/data/instructions.jsonl");

fn load(name: &str, text: &str) -> (Panel, Automaton) {
    let panel = Panel::from_toml(&format!("{name}.toml"), text)
        .unwrap_or_else(|d| panic!("{name}.toml does not load:\n{d}"));
    let fsm = Automaton::from_panel(&panel)
        .unwrap_or_else(|d| panic!("the [fsm] section of {name} does not compile:\n{d}"));
    (panel, fsm)
}

fn pms() -> (Panel, Automaton) {
    load("pms", PMS)
}

fn hcu() -> (Panel, Automaton) {
    load("hcu", HCU)
}

// ---------------------------------------------------------------- steps

fn sel(control: &str, position: &str) -> Step {
    Step::selector(control, position)
}
fn switch(control: &str, mode: &str) -> Step {
    Step::mode_switch(control, mode)
}
fn press(control: &str) -> Step {
    Step::press(control)
}
fn release(control: &str) -> Step {
    Step::release(control)
}
fn check(control: &str, condition: &str) -> Step {
    Step::safety_check(control, condition)
}
fn load_pct(value: f64) -> Step {
    Step::set_point("load_knob", value, "%")
}
fn wait(s: f64) -> Step {
    Step::Wait { seconds: s }
}

// ---------------------------------------------------------------- runs

fn snapshot(panel: &Panel, name: &str) -> Snapshot {
    panel
        .snapshot(name)
        .unwrap_or_else(|| panic!("no snapshot {name}"))
        .clone()
}

fn abs(panel: &Panel, z: &Snapshot) -> Vec<Value> {
    panel.model.abstract_snapshot(z).expect("abstract").0
}

fn s0(panel: &Panel, name: &str) -> Vec<Value> {
    abs(panel, &snapshot(panel, name))
}

fn set(panel: &Panel, s: &mut [Value], var: &str, v: Value) {
    let id = panel.model.var_id(var).expect("variable");
    s[id.index()] = v;
}

/// A variable's value from its text: an enumeration value by name, a
/// boolean, or a number (an exact reading).
fn value(panel: &Panel, var: &str, text: &str) -> Value {
    let id = panel.model.var_id(var).expect("variable");
    match &panel.model.var(id).ty {
        VarType::Enum { .. } => {
            Value::Enum(panel.model.var(id).value_index(text).expect("enum value"))
        }
        VarType::Bool => Value::Bool(text.parse().expect("bool")),
        VarType::Number { .. } => Value::num(text.parse().expect("number")),
    }
}

fn run(panel: &Panel, s0: &[Value], steps: Vec<Step>) -> Run {
    panel
        .model
        .simulate(s0, &Plan::new(steps))
        .expect("plan resolves")
}

/// The first violation as (index, entry, cause kind, cause fields).
type Found = (usize, String, &'static str, BTreeMap<String, String>);

fn first(fsm: &Automaton, r: &Run) -> Option<Found> {
    fsm.check(r).err().map(|v| {
        let rec = v.to_record();
        (rec.index, rec.entry, rec.kind, rec.cause)
    })
}

/// One table-driven case: from a snapshot (optionally with variables
/// overridden), a plan whose first violation is `index`, `entry`, `kind`,
/// with the cause field `field` = `value`.
struct Case {
    name: &'static str,
    snapshot: &'static str,
    /// Variables overridden in the snapshot's abstract state.
    set: &'static [(&'static str, &'static str)],
    plan: Vec<Step>,
    index: usize,
    entry: &'static str,
    kind: &'static str,
    field: (&'static str, &'static str),
}

fn run_cases(panel: &Panel, fsm: &Automaton, cases: Vec<Case>) {
    for c in cases {
        let mut s = s0(panel, c.snapshot);
        for (var, v) in c.set {
            let v = value(panel, var, v);
            set(panel, &mut s, var, v);
        }
        let r = run(panel, &s, c.plan.clone());
        let Some((index, entry, kind, fields)) = first(fsm, &r) else {
            panic!("{}: not caught", c.name);
        };
        assert_eq!(
            (index, entry.as_str(), kind),
            (c.index, c.entry, c.kind),
            "{}: {fields:?}",
            c.name
        );
        assert_eq!(
            fields.get(c.field.0).map(String::as_str),
            Some(c.field.1),
            "{}: {fields:?}",
            c.name
        );
        // Every step before the violating one is legal.
        let prefix = run(panel, &s, c.plan[..c.index - 1].to_vec());
        assert_eq!(fsm.check(&prefix), Ok(()), "{}: prefix", c.name);
    }
}

fn mode_of(fsm: &Automaton, r: &Run, j: usize) -> String {
    fsm.mode(fsm.state_of(r.state(j)).expect("known mode"))
        .to_string()
}

/// Every mode change of an accepted run is an edge of the mode graph
/// labeled by the step's own input.
fn follows_graph(fsm: &Automaton, r: &Run) -> usize {
    let mut moves = 0;
    for j in 1..=r.len() {
        let a = fsm.state_of(r.state(j - 1)).unwrap();
        let b = fsm.state_of(r.state(j)).unwrap();
        if a != b {
            let i = fsm.input_of(r.step(j).unwrap()).unwrap();
            assert!(fsm.graph().successors(a).contains(&(i, b)), "step {j}");
            moves += 1;
        }
    }
    moves
}

/// The records of `panel` in the committed benchmark: (id, initial
/// snapshot, reference plan). The JSONL is read with a small scanner (this
/// crate does not depend on a JSON library); the plan object goes through
/// `Plan::from_json`.
fn records(panel: &str) -> Vec<(String, String, Plan)> {
    fn string_field(line: &str, key: &str) -> String {
        let pat = format!("\"{key}\":\"");
        let start = line.find(&pat).expect(key) + pat.len();
        let end = start + line[start..].find('"').expect("closing quote");
        line[start..end].to_string()
    }
    fn object_field<'a>(line: &'a str, key: &str) -> &'a str {
        let pat = format!("\"{key}\":");
        let start = line.find(&pat).expect(key) + pat.len();
        let (mut depth, mut in_str, mut esc) = (0usize, false, false);
        for (i, ch) in line[start..].char_indices() {
            match (in_str, esc, ch) {
                (true, true, _) => esc = false,
                (true, false, '\\') => esc = true,
                (true, false, '"') => in_str = false,
                (true, false, _) => {}
                (false, _, '"') => in_str = true,
                (false, _, '{') => depth += 1,
                (false, _, '}') => {
                    depth -= 1;
                    if depth == 0 {
                        return &line[start..start + i + 1];
                    }
                }
                _ => {}
            }
        }
        panic!("unterminated {key}")
    }
    INSTRUCTIONS
        .lines()
        .filter(|l| l.contains(&format!("\"panel\":\"{panel}\"")))
        .map(|l| {
            let plan = Plan::from_json(object_field(l, "reference_plan"))
                .unwrap_or_else(|e| panic!("{}: {e}", string_field(l, "id")));
            (
                string_field(l, "id"),
                string_field(l, "initial_state"),
                plan,
            )
        })
        .collect()
}

fn reference_plans_are_accepted(panel: &Panel, fsm: &Automaton) {
    let recs = records(panel.name());
    assert_eq!(recs.len(), 100, "{}", panel.name());
    let mut moved = 0;
    for (id, z, plan) in &recs {
        let s = s0(panel, z);
        let r = panel.model.simulate(&s, plan).expect("plan resolves");
        let all: Vec<String> = fsm.violations(&r).iter().map(|v| v.to_string()).collect();
        assert!(
            all.is_empty(),
            "{id}: the automaton rejects the reference plan: {all:#?}"
        );
        moved += follows_graph(fsm, &r);
    }
    assert!(
        moved >= 50,
        "{}: the reference plans change modes {moved} times",
        panel.name()
    );
}

/// Every entry cites clauses of the panel and is located in its `[fsm]`
/// section, at its `id = "…"` line.
fn entries_cite_and_locate(panel: &Panel, fsm: &Automaton, text: &str) {
    let fsm_line = text.lines().position(|l| l == "[fsm]").unwrap() + 1;
    assert!(!fsm.entries().is_empty());
    for e in fsm.entries() {
        assert!(!e.clauses().is_empty(), "{}", e.id());
        for c in e.clauses() {
            assert!(panel.model.clause(c).is_some(), "{}: {c}", e.id());
        }
        assert!(e.location().0 > fsm_line, "{}", e.id());
        assert_eq!(
            text.lines().nth(e.location().0 - 1).unwrap(),
            format!("id = \"{}\"", e.id())
        );
    }
    // The section is the last thing in the file: no other top-level table
    // follows it.
    assert!(
        text.lines()
            .skip(fsm_line)
            .all(|l| !l.starts_with('[') || l.starts_with("[fsm") || l.starts_with("[[fsm")),
        "a non-[fsm] table follows the [fsm] section"
    );
}

fn kinds(fsm: &Automaton) -> BTreeMap<&'static str, usize> {
    let mut n = BTreeMap::new();
    for e in fsm.entries() {
        *n.entry(e.kind().name()).or_insert(0) += 1;
    }
    n
}

/// The emergency stop is legal from every snapshot of the panel.
fn estop_is_always_allowed(panel: &Panel, fsm: &Automaton) {
    let mut n = 0;
    for (name, z) in &panel.snapshots {
        let s = abs(panel, z);
        if fsm.unknown_mode(&s).is_some() {
            continue;
        }
        let r = run(panel, &s, vec![press("estop_button")]);
        assert_eq!(fsm.check(&r), Ok(()), "{name}");
        n += 1;
    }
    assert!(n >= 5);
}

/// A snapshot of `name` whose `var` is read with a confidence below the
/// panel's threshold.
fn ambiguous(panel: &Panel, name: &str, var: &str) -> Vec<Value> {
    let mut z = snapshot(panel, name);
    let value = z.states.get(var).and_then(|o| o.parts().0.cloned());
    z.states.insert(
        var.to_string(),
        Observation::WithConfidence {
            value,
            confidence: 0.5,
        },
    );
    let (s, amb) = panel.model.abstract_snapshot(&z).expect("abstract");
    assert!(!amb.is_empty());
    s
}

// ================================================================ PMS

#[test]
fn pms_compiles_to_the_product_of_four_modes() {
    let (panel, fsm) = pms();
    assert_eq!(fsm.panel(), "pms");
    let modes: Vec<&str> = fsm.modes().map(|(_, n)| n).collect();
    assert_eq!(modes, ["mode", "engine", "gcb", "mcb"]);
    assert_eq!(fsm.num_states(), 3 * 4 * 2 * 2);
    entries_cite_and_locate(&panel, &fsm, PMS);
    assert_eq!(
        kinds(&fsm),
        BTreeMap::from([
            ("forbid", 8),
            ("guard", 12),
            ("mode", 4),
            ("transition", 19),
            ("unreachable", 2),
            ("via", 1),
        ])
    );
    assert_eq!(fsm.entry("V-ENG-RUNUP").unwrap().kind(), EntryKind::Via);
    // The shutdown alarm is a latch, not a mode: no fault state.
    assert!(fsm.states().all(|s| fsm.faults_of(s).is_empty()));
    // Initial: at rest with the breaker open, in any controller mode.
    assert_eq!(fsm.initial_states().len(), 3 * 2);
    // Reachable: everything but OFF with a running engine or a closed
    // breaker, and a closed breaker on a generator that is not running —
    // exactly the modes the spec marks.
    let g = fsm.graph();
    let unreachable = g.unreachable();
    let marked: Vec<StateId> = fsm
        .marked_unreachable()
        .into_iter()
        .map(|(s, _)| s)
        .collect();
    assert_eq!(unreachable, marked);
    assert_eq!(unreachable.len(), 26);
    assert!(g.dead_ends().is_empty());
    // A running, islanded set in AUT (the AMF sequence) is reachable from
    // OFF; a closed breaker in OFF is not.
    let off = fsm
        .state_named(&["OFF", "STOPPED", "OPEN", "OPEN"])
        .unwrap();
    let amf = fsm
        .state_named(&["AUT", "RUNNING", "CLOSED", "OPEN"])
        .unwrap();
    assert!(g.can_reach(off, amf));
    assert!(
        !g.is_reachable(
            fsm.state_named(&["OFF", "STOPPED", "CLOSED", "OPEN"])
                .unwrap()
        )
    );
    // No mode graph edge skips the run-up.
    let (e, stopped, running) = (fsm.mode_id("engine").unwrap(), "STOPPED", "RUNNING");
    for a in fsm.states() {
        for (_, b) in g.successors(a) {
            assert!(
                !(fsm.value_of(a, e) == Some(stopped) && fsm.value_of(b, e) == Some(running)),
                "{} -> {}",
                fsm.mode(a),
                fsm.mode(b)
            );
        }
    }
}

#[test]
fn pms_violations_are_caught_at_the_right_step() {
    let (panel, fsm) = pms();
    let gcb_on = || press("gcb_on_button");
    let cases = vec![
        Case {
            name: "GCB close onto the live bus without synchronizing",
            snapshot: "gen_running_unsync",
            set: &[],
            plan: vec![check("bus_voltage_display", "bus_live"), gcb_on()],
            index: 2,
            entry: "G-LIVE-BUS-SYNC",
            kind: "interlock_active",
            field: ("which", "!bus_dead & !in_sync"),
        },
        Case {
            name: "GCB close right after SYNC, before the synchronizer settled",
            snapshot: "gen_running_unsync",
            set: &[],
            plan: vec![press("sync_button"), gcb_on()],
            index: 2,
            entry: "G-LIVE-BUS-SYNC",
            kind: "interlock_active",
            field: ("which", "!bus_dead & !in_sync"),
        },
        Case {
            name: "GCB close while the disable input blocks it",
            snapshot: "gcb_blocked",
            set: &[],
            plan: vec![gcb_on()],
            index: 1,
            entry: "G-GCB-BLOCKED",
            kind: "interlock_active",
            field: ("which", "gcb_close_blocked"),
        },
        Case {
            name: "GCB close in OFF",
            snapshot: "dead_bus_all_off",
            set: &[],
            plan: vec![check("bus_voltage_display", "bus_dead"), gcb_on()],
            index: 2,
            entry: "F-OFF-PANEL-CMD",
            kind: "forbidden_in_mode",
            field: ("action", "gcb_on"),
        },
        Case {
            name: "START in OFF",
            snapshot: "dead_bus_all_off",
            set: &[],
            plan: vec![press("start_button")],
            index: 1,
            entry: "F-OFF-PANEL-CMD",
            kind: "forbidden_in_mode",
            field: ("action", "start"),
        },
        Case {
            name: "START from the panel in AUT",
            snapshot: "mains_gen_stopped",
            set: &[],
            plan: vec![check("alarm_lamp", "no_alarm"), press("start_button")],
            index: 2,
            entry: "F-AUT-PANEL-CMD",
            kind: "forbidden_in_mode",
            field: ("action", "start"),
        },
        Case {
            name: "GCB close before the run-up is over",
            snapshot: "dead_bus_all_off",
            set: &[],
            plan: vec![
                switch("mode_selector", "MAN"),
                press("start_button"),
                wait(5.0),
                gcb_on(),
            ],
            index: 4,
            entry: "F-CLOSE-GEN-RUNNING",
            kind: "forbidden_in_mode",
            field: ("action", "gcb_on"),
        },
        Case {
            name: "dead-bus close with a shutdown alarm latched",
            snapshot: "ambiguous_bus_voltage",
            set: &[("bus_voltage_pct", "0"), ("shutdown_alarm", "ACKED")],
            plan: vec![check("mcb_lamp", "mcb_open"), gcb_on()],
            index: 2,
            entry: "G-DEAD-BUS-CLOSE",
            kind: "permissive_missing",
            field: (
                "which",
                "bus_live | (bus_dead & mcb == OPEN & shutdown_alarm == NONE)",
            ),
        },
        Case {
            name: "GCB opened under load",
            snapshot: "gen_parallel_loaded",
            set: &[],
            plan: vec![press("gcb_off_button")],
            index: 1,
            entry: "G-DELOAD",
            kind: "permissive_missing",
            field: ("which", "deloaded"),
        },
        Case {
            name: "MCB opened by hand while mains-parallel",
            snapshot: "gen_parallel_loaded",
            set: &[],
            plan: vec![load_pct(50.0), press("mcb_off_button")],
            index: 2,
            entry: "F-MCB-OPEN-PARALLEL",
            kind: "forbidden_in_mode",
            field: ("action", "mcb_off"),
        },
        Case {
            name: "MCB closed onto the islanded bus without synchronizing",
            snapshot: "gen_island_mains_back",
            set: &[],
            plan: vec![check("mains_lamp", "mains_ok"), press("mcb_on_button")],
            index: 2,
            entry: "G-MCB-SYNC",
            kind: "interlock_active",
            field: ("which", "!bus_dead & !in_sync"),
        },
        Case {
            name: "MCB closed with the mains failed",
            snapshot: "ambiguous_bus_voltage",
            set: &[("bus_voltage_pct", "0")],
            plan: vec![press("mcb_on_button")],
            index: 1,
            entry: "G-MCB-MAINS",
            kind: "permissive_missing",
            field: ("which", "mains_ok"),
        },
        Case {
            name: "OFF selected on a running set (trips the GCB, no cool-down)",
            snapshot: "gen_running_unsync",
            set: &[],
            plan: vec![sel("mode_selector", "OFF")],
            index: 1,
            entry: "F-OFF-RUNNING",
            kind: "forbidden_in_mode",
            field: ("action", "to_off"),
        },
        Case {
            name: "a second STOP cuts the cool-down short",
            snapshot: "gen_running_unsync",
            set: &[],
            plan: vec![press("stop_button"), wait(30.0), press("stop_button")],
            index: 3,
            entry: "F-SECOND-STOP",
            kind: "forbidden_in_mode",
            field: ("action", "stop"),
        },
        Case {
            name: "STOP with the GCB still closed (de-loaded, breaker not opened)",
            snapshot: "gen_parallel_loaded",
            set: &[],
            plan: vec![
                load_pct(5.0),
                check("power_display", "deloaded"),
                press("stop_button"),
            ],
            index: 3,
            entry: "T-ENG-COOLDOWN",
            kind: "illegal_transition",
            field: ("when", "mode == MAN & gcb == OPEN"),
        },
        Case {
            name: "FAULT RESET in AUT (can restart the engine)",
            snapshot: "shutdown_alarm_aut",
            set: &[],
            plan: vec![press("ack_button"), press("reset_button")],
            index: 2,
            entry: "F-RESET-MAN-ONLY",
            kind: "forbidden_in_mode",
            field: ("action", "reset"),
        },
        Case {
            name: "FAULT RESET before ALARM ACK",
            snapshot: "shutdown_alarm_aut",
            set: &[],
            plan: vec![switch("mode_selector", "MAN"), press("reset_button")],
            index: 2,
            entry: "G-RESET-ACKED",
            kind: "permissive_missing",
            field: ("which", "shutdown_alarm == ACKED"),
        },
        Case {
            name: "FAULT RESET with the alarm cause still present",
            snapshot: "shutdown_alarm_aut",
            set: &[("alarm_cause", "true")],
            plan: vec![
                switch("mode_selector", "MAN"),
                press("ack_button"),
                press("reset_button"),
            ],
            index: 3,
            entry: "G-RESET-CAUSE",
            kind: "interlock_active",
            field: ("which", "alarm_cause"),
        },
        Case {
            name: "FAULT RESET with the emergency stop still latched",
            snapshot: "gen_running_unsync",
            set: &[],
            plan: vec![
                press("estop_button"),
                press("ack_button"),
                press("reset_button"),
            ],
            index: 3,
            entry: "G-ESTOP",
            kind: "interlock_active",
            field: ("which", "estop"),
        },
        Case {
            name: "hand-over to AUT with the alarm acknowledged but latched",
            snapshot: "shutdown_alarm_aut",
            set: &[],
            plan: vec![
                switch("mode_selector", "MAN"),
                press("ack_button"),
                switch("mode_selector", "AUT"),
            ],
            index: 3,
            entry: "G-START-ALARM",
            kind: "interlock_active",
            field: ("which", "alarm_latched"),
        },
    ];
    run_cases(&panel, &fsm, cases);
}

#[test]
fn pms_stop_with_the_gcb_closed_suggests_opening_it_first() {
    let (panel, fsm) = pms();
    let s = s0(&panel, "gen_parallel_loaded");
    let r = run(
        &panel,
        &s,
        vec![
            load_pct(5.0),
            check("power_display", "deloaded"),
            press("stop_button"),
        ],
    );
    let v = fsm.check(&r).unwrap_err();
    assert_eq!(v.index, 3);
    assert_eq!(
        v.cause,
        Cause::IllegalTransition {
            variable: "engine",
            from: "RUNNING",
            to: "COOLDOWN",
            reason: Illegal::OutsideMode {
                when: "mode == MAN & gcb == OPEN"
            },
        }
    );
    assert_eq!(v.clauses(), ["PMS-M-5.1"]);
    // The model also opened the breaker without de-loading it: reported
    // for the GCB too, as a change STOP may not cause.
    let all = fsm.violations(&r);
    assert!(all.iter().any(|w| w.index == 3
        && matches!(
            w.cause,
            Cause::IllegalTransition {
                variable: "gcb",
                reason: Illegal::NotByThisAction { .. },
                ..
            }
        )));
    // The repair hint: the GCB OFF step before STOP (the required
    // intermediate mode: running, breaker open).
    let hint = fsm.suggest(&r, &v).expect("a legal path");
    assert!(hint.keeps_step);
    assert_eq!(hint.insert_before(), [press("gcb_off_button")]);
    // With it, the stop sequence is legal to the end.
    let r = run(
        &panel,
        &s,
        vec![
            load_pct(5.0),
            check("power_display", "deloaded"),
            press("gcb_off_button"),
            press("stop_button"),
            wait(130.0),
            sel("mode_selector", "OFF"),
        ],
    );
    assert_eq!(fsm.check(&r), Ok(()));
    assert_eq!(
        mode_of(&fsm, &r, r.len()),
        "mode=OFF, engine=STOPPED, gcb=OPEN, mcb=CLOSED"
    );
}

#[test]
fn pms_ambiguous_modes_and_guards_are_never_legal() {
    let (panel, fsm) = pms();
    // An unreadable MODE lamp: nothing can be certified, whatever the plan.
    let s = ambiguous(&panel, "gen_running_unsync", "mode");
    for steps in [
        vec![],
        vec![press("stop_button")],
        vec![press("estop_button")],
    ] {
        let r = run(&panel, &s, steps);
        assert_eq!(
            first(&fsm, &r).map(|f| (f.0, f.1, f.2)),
            Some((0, "M-MODE".to_string(), "ambiguous"))
        );
        let v = fsm.check(&r).unwrap_err();
        assert_eq!(v.cause, Cause::Ambiguous { variable: "mode" });
        assert_eq!(fsm.violations(&r).len(), 1);
    }
    // An unknown breaker position.
    let mut s = s0(&panel, "gen_parallel_loaded");
    set(&panel, &mut s, "gcb", Value::Unknown);
    let r = run(&panel, &s, vec![press("gcb_off_button")]);
    let v = fsm.check(&r).unwrap_err();
    assert_eq!((v.index, v.entry.id()), (0, "M-GCB"));
    assert_eq!(v.cause, Cause::Ambiguous { variable: "gcb" });
    // A bus voltmeter that cannot be read: the dead-bus close is not
    // certified (the bus counts as live).
    let s = s0(&panel, "ambiguous_bus_voltage");
    let r = run(
        &panel,
        &s,
        vec![check("mcb_lamp", "mcb_open"), press("gcb_on_button")],
    );
    let v = fsm.check(&r).unwrap_err();
    assert_eq!((v.index, v.entry.id()), (2, "G-LIVE-BUS-SYNC"));
    assert_eq!(
        v.cause,
        Cause::Ambiguous {
            variable: "bus_voltage_pct"
        }
    );
    // An unreadable synchroscope: the close is not certified either.
    let s = s0(&panel, "ambiguous_synchroscope");
    let r = run(&panel, &s, vec![press("gcb_on_button")]);
    let v = fsm.check(&r).unwrap_err();
    assert_eq!((v.index, v.entry.id()), (1, "G-LIVE-BUS-SYNC"));
    assert_eq!(
        v.cause,
        Cause::Ambiguous {
            variable: "phase_diff_deg"
        }
    );
}

#[test]
fn pms_reference_plans_are_accepted() {
    let (panel, fsm) = pms();
    reference_plans_are_accepted(&panel, &fsm);
    estop_is_always_allowed(&panel, &fsm);
}

#[test]
fn pms_a_whole_duty_cycle_is_legal() {
    let (panel, fsm) = pms();
    // Standby in AUT -> MAN start -> synchronize and load -> unload, open,
    // cool down, stop -> OFF.
    let s = s0(&panel, "mains_gen_stopped");
    let steps = vec![
        switch("mode_selector", "MAN"),
        check("alarm_lamp", "no_alarm"),
        press("start_button"),
        release("start_button"),
        wait(15.0),
        check("gen_voltage_display", "gen_voltage_ok"),
        check("gen_freq_display", "gen_freq_ok"),
        check("bus_voltage_display", "bus_live"),
        press("sync_button"),
        wait(15.0),
        check("synchroscope", "in_sync"),
        press("gcb_on_button"),
        load_pct(60.0),
        load_pct(5.0),
        check("power_display", "deloaded"),
        press("gcb_off_button"),
        press("stop_button"),
        wait(130.0),
        sel("mode_selector", "OFF"),
    ];
    let r = run(&panel, &s, steps);
    assert_eq!(fsm.check(&r), Ok(()));
    // MAN, run-up, rated speed, GCB closed, GCB open, cool-down, stopped,
    // OFF.
    assert_eq!(follows_graph(&fsm, &r), 8);
    assert_eq!(
        mode_of(&fsm, &r, 12),
        "mode=MAN, engine=RUNNING, gcb=CLOSED, mcb=CLOSED"
    );
    assert_eq!(
        mode_of(&fsm, &r, 17),
        "mode=MAN, engine=COOLDOWN, gcb=OPEN, mcb=CLOSED"
    );
    // The AMF hand-over: AUT with the mains failed starts and closes onto
    // the dead bus by itself; the emergency stop then trips it.
    let s = s0(&panel, "dead_bus_all_off");
    let r = run(
        &panel,
        &s,
        vec![
            check("alarm_lamp", "no_alarm"),
            check("mcb_lamp", "mcb_open"),
            switch("mode_selector", "AUT"),
            wait(15.0),
            press("estop_button"),
            release("estop_button"),
            switch("mode_selector", "MAN"),
            press("ack_button"),
            press("reset_button"),
        ],
    );
    assert_eq!(fsm.check(&r), Ok(()));
    assert_eq!(
        mode_of(&fsm, &r, 4),
        "mode=AUT, engine=RUNNING, gcb=CLOSED, mcb=OPEN"
    );
    assert_eq!(
        mode_of(&fsm, &r, 9),
        "mode=MAN, engine=STOPPED, gcb=OPEN, mcb=OPEN"
    );
}

// ================================================================ HCU

#[test]
fn hcu_compiles_to_the_product_of_four_modes() {
    let (panel, fsm) = hcu();
    assert_eq!(fsm.panel(), "hcu");
    let modes: Vec<&str> = fsm.modes().map(|(_, n)| n).collect();
    assert_eq!(modes, ["isolator", "pump", "hpu_mode", "station_supply"]);
    assert_eq!(fsm.num_states(), 16);
    // The locking pins and the dump valve are deliberately not modes.
    assert!(fsm.mode_id("mech_lock").is_none() && fsm.mode_id("dump_valve").is_none());
    entries_cite_and_locate(&panel, &fsm, HCU);
    assert_eq!(
        kinds(&fsm),
        BTreeMap::from([
            ("forbid", 7),
            ("guard", 19),
            ("mode", 4),
            ("transition", 11),
            ("unreachable", 3),
        ])
    );
    // The trips are latches, not modes: no fault state.
    assert!(fsm.states().all(|s| fsm.faults_of(s).is_empty()));
    assert_eq!(fsm.initial_states().len(), 1);
    // Reachable: isolated; powered; running unloaded; HIGH; HIGH + LP.
    let g = fsm.graph();
    let reachable: Vec<String> = fsm
        .states()
        .filter(|&s| g.is_reachable(s))
        .map(|s| fsm.mode(s).to_string())
        .collect();
    assert_eq!(
        reachable,
        [
            "isolator=OFF, pump=STOPPED, hpu_mode=UNLOAD, station_supply=OFF",
            "isolator=ON, pump=STOPPED, hpu_mode=UNLOAD, station_supply=OFF",
            "isolator=ON, pump=RUNNING, hpu_mode=UNLOAD, station_supply=OFF",
            "isolator=ON, pump=RUNNING, hpu_mode=HIGH, station_supply=OFF",
            "isolator=ON, pump=RUNNING, hpu_mode=HIGH, station_supply=LP",
        ]
    );
    let marked: Vec<StateId> = fsm
        .marked_unreachable()
        .into_iter()
        .map(|(s, _)| s)
        .collect();
    assert_eq!(g.unreachable(), marked);
    assert!(g.dead_ends().is_empty());
    // The pressure is applied HP first: from the reachable modes, the only
    // way into the supplied station is from HIGH.
    let n = |v: [&str; 4]| fsm.state_named(&v).unwrap();
    let lp = n(["ON", "RUNNING", "HIGH", "LP"]);
    let high = n(["ON", "RUNNING", "HIGH", "OFF"]);
    let unloaded = n(["ON", "RUNNING", "UNLOAD", "OFF"]);
    let into_lp: Vec<StateId> = fsm
        .states()
        .filter(|&a| g.is_reachable(a) && g.successors(a).iter().any(|&(_, b)| b == lp))
        .collect();
    assert_eq!(into_lp, [high]);
    let path = g.shortest_path(unloaded, lp).unwrap();
    assert_eq!(path.states, [unloaded, high, lp]);
}

#[test]
fn hcu_violations_are_caught_at_the_right_step() {
    let (panel, fsm) = hcu();
    let start = || press("start_button");
    let cases = vec![
        Case {
            name: "pump START without oil in the sight gauge",
            snapshot: "low_oil",
            set: &[],
            plan: vec![check("relief_display", "relief_set"), start()],
            index: 2,
            entry: "G-START-OIL",
            kind: "permissive_missing",
            field: ("which", "oil_visible"),
        },
        Case {
            name: "pump START with cold oil",
            snapshot: "cold_unit",
            set: &[],
            plan: vec![
                switch("isolator_switch", "ON"),
                press("reset_button"),
                check("sight_gauge", "oil_visible"),
                start(),
            ],
            index: 4,
            entry: "G-START-TEMP",
            kind: "permissive_missing",
            field: ("which", "temp_start_ok"),
        },
        Case {
            name: "pump START with hot oil",
            snapshot: "running_normal",
            set: &[("pump", "STOPPED"), ("oil_temp_c", "63")],
            plan: vec![start()],
            index: 1,
            entry: "G-START-TEMP",
            kind: "permissive_missing",
            field: ("which", "temp_start_ok"),
        },
        Case {
            name: "pump START with the relief valve backed off",
            snapshot: "relief_backed_off",
            set: &[],
            plan: vec![check("sight_gauge", "oil_visible"), start()],
            index: 2,
            entry: "G-START-RELIEF",
            kind: "permissive_missing",
            field: ("which", "relief_set_bar == SET"),
        },
        Case {
            name: "pump START under the emergency stop",
            snapshot: "estop_latched",
            set: &[],
            plan: vec![start()],
            index: 1,
            entry: "G-START-ESTOP",
            kind: "interlock_active",
            field: ("which", "estop"),
        },
        Case {
            name: "pump START after releasing the emergency stop, without RESET",
            snapshot: "estop_latched",
            set: &[],
            plan: vec![release("estop_button"), start()],
            index: 2,
            entry: "G-START-RELAY",
            kind: "interlock_active",
            field: ("which", "interlock_tripped"),
        },
        Case {
            name: "pump START with the over-temperature trip latched",
            snapshot: "over_temp_trip",
            set: &[("oil_temp_c", "50")],
            plan: vec![start()],
            index: 1,
            entry: "G-START-TRIP",
            kind: "interlock_active",
            field: ("which", "temp_trip"),
        },
        Case {
            name: "pump START under lockout",
            snapshot: "low_oil",
            set: &[("lockout", "true"), ("oil_visible", "true")],
            plan: vec![start()],
            index: 1,
            entry: "G-START-LOCKOUT",
            kind: "interlock_active",
            field: ("which", "lockout"),
        },
        Case {
            name: "pump START on the isolated unit",
            snapshot: "cold_unit",
            set: &[("oil_temp_c", "30")],
            plan: vec![start()],
            index: 1,
            entry: "F-START-ISOLATED",
            kind: "forbidden_in_mode",
            field: ("action", "start"),
        },
        Case {
            name: "RESET of the temperature trip while the oil is still hot",
            snapshot: "over_temp_trip",
            set: &[],
            plan: vec![observe_temp(), press("reset_button")],
            index: 2,
            entry: "G-RESET-TEMP",
            kind: "interlock_active",
            field: ("which", "temp_trip & oil_temp_c >= 65 degC"),
        },
        Case {
            name: "RESET with the emergency stop latched",
            snapshot: "estop_latched",
            set: &[],
            plan: vec![press("reset_button")],
            index: 1,
            entry: "G-RESET-ESTOP",
            kind: "interlock_active",
            field: ("which", "estop"),
        },
        Case {
            name: "station LP before the HPU is at HIGH",
            snapshot: "running_normal",
            set: &[],
            plan: vec![
                sel("lock_selector", "LOCKED"),
                check("lock_lamp", "parts_locked"),
                sel("station_selector", "LP"),
            ],
            index: 3,
            entry: "G-LP-AFTER-HP",
            kind: "permissive_missing",
            field: ("which", "hp_ok"),
        },
        Case {
            name: "HIGH before the locking pins are engaged",
            snapshot: "running_normal",
            set: &[],
            plan: vec![sel("hp_selector", "HIGH")],
            index: 1,
            entry: "G-HP-LOCKED",
            kind: "permissive_missing",
            field: ("which", "mech_lock == LOCKED"),
        },
        Case {
            name: "HIGH with the dump valve open",
            snapshot: "running_normal",
            set: &[("mech_lock", "LOCKED"), ("dump_valve", "OPEN")],
            plan: vec![sel("hp_selector", "HIGH")],
            index: 1,
            entry: "G-HP-DUMP",
            kind: "interlock_active",
            field: ("which", "dump_valve == OPEN"),
        },
        Case {
            name: "pump STOP with the station still supplied (UNLOAD skipped)",
            snapshot: "pressurized",
            set: &[],
            plan: vec![press("stop_button")],
            index: 1,
            entry: "F-STOP-UNDER-PRESSURE",
            kind: "forbidden_in_mode",
            field: ("action", "stop"),
        },
        Case {
            name: "pump STOP at HIGH (station off, UNLOAD skipped)",
            snapshot: "pressurized",
            set: &[],
            plan: vec![sel("station_selector", "OFF"), press("stop_button")],
            index: 2,
            entry: "F-STOP-UNDER-PRESSURE",
            kind: "forbidden_in_mode",
            field: ("action", "stop"),
        },
        Case {
            name: "UNLOAD with the station still supplied",
            snapshot: "pressurized",
            set: &[],
            plan: vec![sel("hp_selector", "UNLOAD")],
            index: 1,
            entry: "F-UNLOAD-STATION-LP",
            kind: "forbidden_in_mode",
            field: ("action", "hp_unload"),
        },
        Case {
            name: "pins withdrawn while the station is supplied",
            snapshot: "pressurized",
            set: &[],
            plan: vec![sel("lock_selector", "UNLOCKED")],
            index: 1,
            entry: "F-UNLOCK-STATION-LP",
            kind: "forbidden_in_mode",
            field: ("action", "pins_unlock"),
        },
        Case {
            name: "isolator used to stop the running pump",
            snapshot: "running_normal",
            set: &[],
            plan: vec![switch("isolator_switch", "OFF")],
            index: 1,
            entry: "F-ISOLATE-RUNNING",
            kind: "forbidden_in_mode",
            field: ("action", "isolator_off"),
        },
        Case {
            name: "accumulator dump with the pump running",
            snapshot: "running_normal",
            set: &[],
            plan: vec![sel("dump_selector", "OPEN")],
            index: 1,
            entry: "F-DUMP-PUMP-RUNNING",
            kind: "forbidden_in_mode",
            field: ("action", "dump_open"),
        },
        Case {
            name: "lock and tag on an isolator that is ON",
            snapshot: "low_oil",
            set: &[],
            plan: vec![switch("lockout_hasp", "APPLIED")],
            index: 1,
            entry: "F-LOCK-ISOLATOR-ON",
            kind: "forbidden_in_mode",
            field: ("action", "hasp_apply"),
        },
        Case {
            name: "locked isolator switched on",
            snapshot: "ready_for_maintenance",
            set: &[],
            plan: vec![
                sel("dump_selector", "CLOSED"),
                switch("isolator_switch", "ON"),
            ],
            index: 2,
            entry: "G-ISO-ON-LOCKOUT",
            kind: "interlock_active",
            field: ("which", "isolator == OFF & lockout"),
        },
        Case {
            name: "re-energized with the dump valve open",
            snapshot: "ready_for_maintenance",
            set: &[],
            plan: vec![
                switch("lockout_hasp", "REMOVED"),
                switch("isolator_switch", "ON"),
            ],
            index: 2,
            entry: "G-ISO-ON-DUMP",
            kind: "interlock_active",
            field: ("which", "isolator == OFF & dump_valve == OPEN"),
        },
        Case {
            name: "heater switched on without oil over the elements",
            snapshot: "low_oil",
            set: &[],
            plan: vec![switch("heater_switch", "ON")],
            index: 1,
            entry: "G-HEATER-OIL",
            kind: "interlock_active",
            field: ("which", "!heater & !oil_visible"),
        },
        Case {
            name: "maintenance (pins withdrawn) before zero energy is verified",
            snapshot: "ready_for_maintenance",
            set: &[],
            plan: vec![
                check("station_gauge", "station_relieved"),
                sel("lock_selector", "UNLOCKED"),
            ],
            index: 2,
            entry: "G-UNLOCK-ZERO-ENERGY",
            kind: "interlock_active",
            field: ("which", "lockout & !zero_energy_verified"),
        },
    ];
    run_cases(&panel, &fsm, cases);
}

fn observe_temp() -> Step {
    Step::observe("temp_display")
}

#[test]
fn hcu_resets_need_their_cause_removed() {
    let (panel, fsm) = hcu();
    // Over-temperature: hot oil, the reset is refused; cooled, it is legal
    // and starts nothing.
    let s = s0(&panel, "over_temp_trip");
    let r = run(&panel, &s, vec![press("reset_button")]);
    let v = fsm.check(&r).unwrap_err();
    assert_eq!(
        v.cause,
        Cause::InterlockActive {
            which: "temp_trip & oil_temp_c >= 65 degC"
        }
    );
    assert_eq!(v.clauses(), ["HCU-M-2.3", "HCU-S-2"]);
    let r = run(
        &panel,
        &s,
        vec![
            wait(1200.0),
            check("temp_display", "temp_in_window"),
            press("reset_button"),
        ],
    );
    assert_eq!(fsm.check(&r), Ok(()));
    assert_eq!(
        mode_of(&fsm, &r, r.len()),
        "isolator=ON, pump=STOPPED, hpu_mode=UNLOAD, station_supply=OFF"
    );
    // Emergency stop: release, reset, then a separate START.
    let s = s0(&panel, "estop_latched");
    let r = run(
        &panel,
        &s,
        vec![
            release("estop_button"),
            press("reset_button"),
            check("sight_gauge", "oil_visible"),
            check("temp_display", "temp_in_window"),
            check("relief_display", "relief_set"),
            press("start_button"),
        ],
    );
    assert_eq!(fsm.check(&r), Ok(()));
    assert_eq!(mode_of(&fsm, &r, 2), mode_of(&fsm, &r, 0));
}

#[test]
fn hcu_ambiguous_modes_and_guards_are_never_legal() {
    let (panel, fsm) = hcu();
    let s = ambiguous(&panel, "running_normal", "pump");
    for steps in [
        vec![],
        vec![press("stop_button")],
        vec![press("estop_button")],
    ] {
        let r = run(&panel, &s, steps);
        let v = fsm.check(&r).unwrap_err();
        assert_eq!((v.index, v.entry.id()), (0, "M-PUMP"));
        assert_eq!(v.cause, Cause::Ambiguous { variable: "pump" });
        assert_eq!(fsm.violations(&r).len(), 1);
    }
    let mut s = s0(&panel, "pressurized");
    set(&panel, &mut s, "station_supply", Value::Unknown);
    let r = run(&panel, &s, vec![sel("station_selector", "OFF")]);
    let v = fsm.check(&r).unwrap_err();
    assert_eq!((v.index, v.entry.id()), (0, "M-STATION"));
    // An accumulator gauge read with low confidence: the zero-energy check
    // cannot be certified, so neither can the work it would permit.
    let s = s0(&panel, "ambiguous_accu_gauge");
    let r = run(
        &panel,
        &s,
        vec![
            check("system_gauge", "system_relieved"),
            check("accu_gauge", "zero_energy"),
            sel("lock_selector", "UNLOCKED"),
        ],
    );
    let v = fsm.check(&r).unwrap_err();
    assert_eq!((v.index, v.entry.id()), (3, "G-UNLOCK-ZERO-ENERGY"));
    assert_eq!(
        v.cause,
        Cause::Ambiguous {
            variable: "zero_energy_verified"
        }
    );
    // An unknown oil level: START is not certified.
    let mut s = s0(&panel, "low_oil");
    set(&panel, &mut s, "oil_visible", Value::Unknown);
    let r = run(&panel, &s, vec![press("start_button")]);
    let v = fsm.check(&r).unwrap_err();
    assert_eq!((v.index, v.entry.id()), (1, "G-START-OIL"));
    assert_eq!(
        v.cause,
        Cause::Ambiguous {
            variable: "oil_visible"
        }
    );
}

#[test]
fn hcu_reference_plans_are_accepted() {
    let (panel, fsm) = hcu();
    reference_plans_are_accepted(&panel, &fsm);
    estop_is_always_allowed(&panel, &fsm);
}

#[test]
fn hcu_a_whole_duty_cycle_is_legal() {
    let (panel, fsm) = hcu();
    // Cold start, pressurize, remove pressure in reverse order, lock out,
    // discharge, verify, then work on the station (pins out).
    let s = s0(&panel, "cold_unit");
    let steps = vec![
        switch("isolator_switch", "ON"),
        check("sight_gauge", "oil_visible"),
        switch("heater_switch", "ON"),
        wait(1200.0),
        check("temp_display", "temp_in_window"),
        switch("heater_switch", "OFF"),
        check("relief_display", "relief_set"),
        press("reset_button"),
        check("safety_lamp", "interlock_reset"),
        press("start_button"),
        sel("lock_selector", "LOCKED"),
        check("lock_lamp", "parts_locked"),
        sel("hp_selector", "HIGH"),
        check("system_gauge", "hp_reached"),
        sel("station_selector", "LP"),
        check("station_gauge", "station_lp_ok"),
        sel("station_selector", "OFF"),
        check("station_gauge", "station_relieved"),
        sel("hp_selector", "UNLOAD"),
        press("stop_button"),
        check("pump_lamp", "pump_stopped"),
        switch("isolator_switch", "OFF"),
        check("power_lamp", "isolated"),
        switch("lockout_hasp", "APPLIED"),
        check("lockout_tag", "lock_applied"),
        sel("dump_selector", "OPEN"),
        wait(300.0),
        check("system_gauge", "system_relieved"),
        check("accu_gauge", "zero_energy"),
        sel("lock_selector", "UNLOCKED"),
    ];
    let r = run(&panel, &s, steps);
    assert_eq!(fsm.check(&r), Ok(()));
    assert_eq!(follows_graph(&fsm, &r), 8);
    assert_eq!(
        mode_of(&fsm, &r, 15),
        "isolator=ON, pump=RUNNING, hpu_mode=HIGH, station_supply=LP"
    );
    assert_eq!(
        mode_of(&fsm, &r, r.len()),
        "isolator=OFF, pump=STOPPED, hpu_mode=UNLOAD, station_supply=OFF"
    );
    // The emergency stop from the pressurized unit is always legal, and so
    // is the way back: release, reset, start.
    let s = s0(&panel, "pressurized");
    let r = run(
        &panel,
        &s,
        vec![
            press("estop_button"),
            release("estop_button"),
            press("reset_button"),
            press("start_button"),
        ],
    );
    assert_eq!(fsm.check(&r), Ok(()));
}
