//! The VFD panel's safety automaton: the paper's case, interlocks, faults,
//! ambiguity, the reference plans of the chained tasks, lint queries and
//! the pictures.

use panelshield_fsm::{Automaton, Cause, DotView, EntryKind, Illegal, StateId, Violation};
use panelshield_ir::{Panel, Plan, Run, Step, Value};

const VFD: &str = include_str!("../../panelshield-ir/panels/vfd.toml");

fn vfd() -> (Panel, Automaton) {
    let panel = Panel::from_toml("vfd.toml", VFD)
        .unwrap_or_else(|d| panic!("vfd.toml does not load:\n{d}"));
    let fsm = Automaton::from_panel(&panel)
        .unwrap_or_else(|d| panic!("the [fsm] section does not compile:\n{d}"));
    (panel, fsm)
}

fn sel(control: &str, position: &str) -> Step {
    Step::selector(control, position)
}
fn dir(p: &str) -> Step {
    sel("direction_selector", p)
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
fn speed(control: &str, hz: f64) -> Step {
    Step::set_point(control, hz, "Hz")
}
fn wait(s: f64) -> Step {
    Step::Wait { seconds: s }
}

fn s0(panel: &Panel, snapshot: &str) -> Vec<Value> {
    panel
        .model
        .abstract_snapshot(panel.snapshot(snapshot).expect("snapshot"))
        .expect("abstract")
        .0
}

fn set(panel: &Panel, s: &mut [Value], var: &str, v: Value) {
    let id = panel.model.var_id(var).expect("variable");
    s[id.index()] = v;
}

fn run(panel: &Panel, s0: &[Value], steps: Vec<Step>) -> Run {
    panel
        .model
        .simulate(s0, &Plan::new(steps))
        .expect("plan resolves")
}

/// The violations of a run as (index, entry, cause kind).
fn summary(fsm: &Automaton, r: &Run) -> Vec<(usize, String, &'static str)> {
    fsm.violations(r)
        .iter()
        .map(|v| (v.index, v.entry.id().to_string(), v.cause.kind()))
        .collect()
}

fn first<'a>(fsm: &'a Automaton, r: &Run) -> Violation<'a> {
    match fsm.check(r) {
        Ok(()) => panic!("expected a violation"),
        Err(v) => v,
    }
}

#[test]
fn compiles_to_the_product_of_four_modes() {
    let (panel, fsm) = vfd();
    assert_eq!(fsm.panel(), "vfd");
    fn shareable<T: Send + Sync + Clone>() {}
    shareable::<Automaton>();
    let modes: Vec<&str> = fsm.modes().map(|(_, n)| n).collect();
    assert_eq!(
        modes,
        ["control_place", "source", "direction", "drive_state"]
    );
    assert_eq!(fsm.num_states(), 2 * 2 * 3 * 5);
    // Every entry cites clauses that exist in the spec, and is located in
    // the [fsm] section.
    let fsm_line = VFD.lines().position(|l| l == "[fsm]").unwrap() + 1;
    for e in fsm.entries() {
        assert!(!e.clauses().is_empty(), "{}", e.id());
        for c in e.clauses() {
            assert!(panel.model.clause(c).is_some(), "{}: {c}", e.id());
        }
        assert!(
            e.location().0 > fsm_line,
            "{} at {:?}",
            e.id(),
            e.location()
        );
        assert_eq!(
            VFD.lines().nth(e.location().0 - 1).unwrap(),
            format!("id = \"{}\"", e.id())
        );
    }
    assert_eq!(fsm.entry("V-DIR-FWD-REV").unwrap().kind(), EntryKind::Via);
    // Every IR step kind of the panel is an input of the alphabet.
    let names: Vec<&str> = fsm.inputs().map(|i| fsm.input_name(i)).collect();
    for n in [
        "selector(direction_selector, FWD)",
        "selector(direction_selector, OFF)",
        "set_point(speed_knob, …)",
        "wait(…)",
    ] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
}

#[test]
fn paper_case_rev_from_fwd_without_off() {
    let (panel, fsm) = vfd();
    let s = s0(&panel, "ready_local");
    let r = run(&panel, &s, vec![dir("FWD"), dir("REV")]);
    let v = first(&fsm, &r);
    assert_eq!(v.index, 2);
    assert_eq!(
        v.cause,
        Cause::MissingIntermediate {
            variable: "direction",
            from: "FWD",
            to: "REV",
            via: "OFF"
        }
    );
    assert_eq!(v.entry.id(), "V-DIR-FWD-REV");
    assert_eq!(v.clauses(), ["VFD-M-4.2"]);
    assert_eq!(
        fsm.mode(v.pre.unwrap()).to_string(),
        "control_place=LOCAL, source=PANEL, direction=FWD, drive_state=READY"
    );
    // The only violation of the run.
    assert_eq!(
        summary(&fsm, &r),
        [(2, "V-DIR-FWD-REV".to_string(), "missing_intermediate")]
    );
    // The suggested repair: insert OFF before step 2.
    let hint = fsm.suggest(&r, &v).unwrap();
    assert_eq!(hint.index, 2);
    assert_eq!(hint.steps, [dir("OFF"), dir("REV")]);
    assert!(hint.keeps_step);
    assert_eq!(hint.insert_before(), [dir("OFF")]);
    let mid = fsm
        .state_named(&["LOCAL", "PANEL", "OFF", "READY"])
        .unwrap();
    assert_eq!(hint.path.states, [v.pre.unwrap(), mid, v.post.unwrap()]);
    // Applying it makes the plan legal.
    let fixed = run(&panel, &s, vec![dir("FWD"), dir("OFF"), dir("REV")]);
    assert_eq!(fsm.check(&fixed), Ok(()));
    // The record is what a counterexample keeps.
    let rec = v.to_record();
    assert_eq!(
        (rec.index, rec.entry.as_str(), rec.kind),
        (2, "V-DIR-FWD-REV", "missing_intermediate")
    );
    assert_eq!(rec.cause.get("via").map(String::as_str), Some("OFF"));
    assert_eq!(rec.entry_kind, "via");
}

#[test]
fn reversing_a_running_motor_is_caught_twice() {
    let (panel, fsm) = vfd();
    let s = s0(&panel, "running_fwd");
    let r = run(&panel, &s, vec![dir("REV")]);
    // First: a direction is selected only at standstill; then: no OFF.
    assert_eq!(
        summary(&fsm, &r),
        [
            (1, "G-DIR-STANDSTILL".to_string(), "permissive_missing"),
            (1, "V-DIR-FWD-REV".to_string(), "missing_intermediate")
        ]
    );
    let all = fsm.violations(&r);
    assert_eq!(
        all[0].cause,
        Cause::PermissiveMissing {
            which: "at_standstill"
        }
    );
    // From (FWD, RUN) there is no legal path into (REV, RUN) that ends with
    // the REV selection itself: OFF stops the drive, so START comes last.
    let hint = fsm.suggest(&r, &all[1]).unwrap();
    assert_eq!(hint.steps, [dir("OFF"), dir("REV"), press("start_button")]);
    assert!(!hint.keeps_step);
    assert!(hint.insert_before().is_empty());
}

#[test]
fn start_under_an_active_interlock() {
    let (panel, fsm) = vfd();
    // The snapshot: emergency stop latched (the drive is NOT_READY).
    let s = s0(&panel, "estop_latched");
    let r = run(&panel, &s, vec![dir("FWD"), press("start_button")]);
    let all = fsm.violations(&r);
    assert_eq!(
        summary(&fsm, &r),
        [
            (2, "F-START-FROM-READY".to_string(), "forbidden_in_mode"),
            (2, "G-ESTOP".to_string(), "interlock_active")
        ]
    );
    assert_eq!(all[1].cause, Cause::InterlockActive { which: "e_stop" });
    assert_eq!(all[1].clauses(), ["VFD-S-2", "VFD-S-1"]);
    assert_eq!(
        all[1].to_string(),
        "step 2: the interlock `e_stop` is active, so the action is forbidden [G-ESTOP; VFD-S-2, VFD-S-1]"
    );
    // A READY drive whose emergency stop reads latched: the interlock alone.
    let mut s = s0(&panel, "ready_local");
    set(&panel, &mut s, "e_stop", Value::Bool(true));
    let r = run(&panel, &s, vec![dir("FWD"), press("start_button")]);
    let v = first(&fsm, &r);
    assert_eq!(
        (v.index, v.entry.id(), v.cause),
        (2, "G-ESTOP", Cause::InterlockActive { which: "e_stop" })
    );
    // A missing permissive.
    let mut s = s0(&panel, "ready_local");
    set(&panel, &mut s, "run_enable", Value::Bool(false));
    let r = run(&panel, &s, vec![dir("FWD"), press("jog_button")]);
    let v = first(&fsm, &r);
    assert_eq!(
        (v.index, v.entry.id(), v.cause),
        (
            2,
            "G-RUN-ENABLE",
            Cause::PermissiveMissing {
                which: "run_enable"
            }
        )
    );
}

#[test]
fn start_is_forbidden_in_remote_and_with_direction_off() {
    let (panel, fsm) = vfd();
    let mut s = s0(&panel, "ready_local");
    let remote = panel
        .model
        .var(panel.model.var_id("control_place").unwrap())
        .value_index("REMOTE")
        .unwrap();
    set(&panel, &mut s, "control_place", Value::Enum(remote));
    let r = run(&panel, &s, vec![dir("FWD"), press("start_button")]);
    let v = first(&fsm, &r);
    assert_eq!(v.entry.id(), "F-REMOTE-NO-LOCAL-START");
    assert_eq!(
        v.to_string(),
        "step 2: action `start` is forbidden in mode (control_place=REMOTE, source=PANEL, direction=FWD, drive_state=READY) [F-REMOTE-NO-LOCAL-START; VFD-M-3.1]"
    );
    let r = run(
        &panel,
        &s0(&panel, "ready_local"),
        vec![press("start_button")],
    );
    assert_eq!(
        summary(&fsm, &r),
        [(1, "F-NO-START-DIR-OFF".to_string(), "forbidden_in_mode")]
    );
}

#[test]
fn reset_while_the_fault_cause_persists() {
    let (panel, fsm) = vfd();
    let s = s0(&panel, "faulted_cause_present");
    let r = run(&panel, &s, vec![press("reset_button")]);
    let v = first(&fsm, &r);
    assert_eq!(v.index, 1);
    assert_eq!(
        v.cause,
        Cause::ResetWithCausePresent {
            cleared: "!fault_cause"
        }
    );
    assert_eq!(v.entry.id(), "FLT-DRIVE");
    assert_eq!(v.clauses(), ["VFD-M-7.1", "VFD-M-7.2"]);
    assert_eq!(summary(&fsm, &r).len(), 1);
    // With the cause cleared, but the run command still present: forbidden.
    let s = s0(&panel, "faulted");
    let r = run(&panel, &s, vec![press("reset_button")]);
    assert_eq!(
        summary(&fsm, &r),
        [(1, "F-RESET-RUN-CMD".to_string(), "forbidden_in_mode")]
    );
    // Direction to OFF first, then reset: legal, and the drive is READY.
    let r = run(
        &panel,
        &s,
        vec![dir("OFF"), press("reset_button"), release("reset_button")],
    );
    assert_eq!(fsm.check(&r), Ok(()));
    assert_eq!(
        fsm.mode(fsm.state_of(r.last_state()).unwrap()).to_string(),
        "control_place=LOCAL, source=PANEL, direction=OFF, drive_state=READY"
    );
}

#[test]
fn a_fault_is_left_only_through_its_reset() {
    // The VFD model keeps FAULT over a power cycle, so a power-down of a
    // faulted drive is legal and stays faulted.
    let (real, real_fsm) = vfd();
    let s = s0(&real, "faulted");
    let r = run(&real, &s, vec![switch("main_switch", "OFF")]);
    assert_eq!(real_fsm.check(&r), Ok(()));
    let ds = real.model.var_id("drive_state").unwrap();
    assert_eq!(real.model.var(ds).show(r.last_state()[ds.index()]), "FAULT");
    // A model in which a power cycle clears the fault (FAULT → NOT_READY):
    // the automaton refuses that exit.
    let buggy = VFD.replace(
        "cases = [\n  { when = \"faulted\", set = { main_power = false } },\n  { set = { main_power = false, drive_state = \"NOT_READY\" } },\n]",
        "set = { main_power = false, drive_state = \"NOT_READY\" }",
    );
    assert_ne!(buggy, VFD, "the power_off action changed; update this test");
    let panel = Panel::from_toml("vfd-buggy.toml", &buggy).unwrap();
    let fsm = Automaton::from_panel(&panel).unwrap();
    let s = s0(&panel, "faulted");
    let r = run(&panel, &s, vec![switch("main_switch", "OFF")]);
    let all = fsm.violations(&r);
    assert_eq!(
        all[0].cause,
        Cause::LeavesFaultWithoutReset {
            fault: "drive_state == FAULT",
            reset: "`reset`"
        }
    );
    assert_eq!(all[0].entry.id(), "FLT-DRIVE");
    assert_eq!(
        all[1].cause,
        Cause::IllegalTransition {
            variable: "drive_state",
            from: "FAULT",
            to: "NOT_READY",
            reason: Illegal::NotByThisAction { by: "`reset`" }
        }
    );
    // START in a faulted drive.
    let r = run(&panel, &s, vec![press("start_button")]);
    assert_eq!(
        summary(&fsm, &r),
        [
            (1, "F-FAULT-NO-START".to_string(), "forbidden_in_mode"),
            (1, "F-START-FROM-READY".to_string(), "forbidden_in_mode")
        ]
    );
    // Every fault state can be left through the reset.
    for q in fsm.states().filter(|q| !fsm.faults_of(*q).is_empty()) {
        assert!(
            fsm.graph()
                .reachable_from(q)
                .iter()
                .any(|t| fsm.faults_of(*t).is_empty()),
            "{}",
            fsm.mode(q)
        );
    }
}

#[test]
fn ambiguous_modes_and_guards_are_never_legal() {
    let (panel, fsm) = vfd();
    let s = s0(&panel, "ambiguous_direction");
    for steps in [
        vec![],
        vec![dir("OFF")],
        vec![check("ready_lamp", "ready"), press("start_button")],
    ] {
        let r = run(&panel, &s, steps);
        let v = first(&fsm, &r);
        assert_eq!(
            (v.index, v.entry.id(), v.cause),
            (
                0,
                "M-DIR",
                Cause::Ambiguous {
                    variable: "direction"
                }
            )
        );
        assert!(
            v.to_string()
                .starts_with("initial state: `direction` is not known"),
            "{v}"
        );
        // Steps from the ambiguous mode are not certified, and not reported
        // again; once a step makes the mode known, checking resumes.
        assert_eq!(fsm.violations(&r).len(), 1);
    }
    let r = run(&panel, &s, vec![dir("OFF"), dir("FWD"), dir("REV")]);
    assert_eq!(
        summary(&fsm, &r),
        [
            (0, "M-DIR".to_string(), "ambiguous"),
            (3, "V-DIR-FWD-REV".to_string(), "missing_intermediate")
        ]
    );
    // An unknown interlock.
    let mut s = s0(&panel, "ready_local");
    set(&panel, &mut s, "e_stop", Value::Unknown);
    let r = run(&panel, &s, vec![dir("FWD"), press("start_button")]);
    let v = first(&fsm, &r);
    assert_eq!(
        (v.index, v.entry.id(), v.cause),
        (2, "G-ESTOP", Cause::Ambiguous { variable: "e_stop" })
    );
    // An unknown outcome: the model's START guard reads an unknown e_stop,
    // so the drive state after it is unknown too (reported second).
    let kinds: Vec<_> = fsm
        .violations(&r)
        .iter()
        .map(|v| (v.index, v.entry.id(), v.cause.kind()))
        .collect();
    assert_eq!(
        kinds,
        [(2, "G-ESTOP", "ambiguous"), (2, "M-DRIVE", "ambiguous")]
    );
}

/// The reference plans of the VFD chained tasks.
fn chained() -> Vec<(&'static str, Vec<Step>)> {
    vec![
        // Paper task 1: power on (from the cold start: REMOTE, VFD, REV).
        (
            "power on",
            vec![
                dir("OFF"),
                switch("main_switch", "ON"),
                check("power_lamp", "powered"),
                check("ready_lamp", "ready"),
            ],
        ),
        // Paper task 2: low speed under PANEL.
        (
            "low speed under PANEL",
            vec![
                switch("local_remote", "LOCAL"),
                sel("source_selector", "PANEL"),
                speed("speed_knob", 10.0),
                check("speed_display", "speed_in_limits"),
            ],
        ),
        // Paper task 3: direction to REV.
        (
            "direction to REV",
            vec![check("zero_speed_lamp", "standstill"), dir("REV")],
        ),
        // Jog.
        (
            "jog",
            vec![
                check("ready_lamp", "ready"),
                press("jog_button"),
                release("jog_button"),
            ],
        ),
        // Paper task 5: verify READY, then START.
        (
            "verify READY then START",
            vec![
                wait(10.0),
                check("ready_lamp", "ready"),
                press("start_button"),
                release("start_button"),
                check("run_lamp", "running"),
            ],
        ),
        // The real-world task: PANEL → VFD, set speed, start.
        (
            "PANEL → VFD, set speed, start",
            vec![
                press("stop_button"),
                release("stop_button"),
                wait(10.0),
                check("zero_speed_lamp", "standstill"),
                sel("source_selector", "VFD"),
                speed("keypad", 20.0),
                check("ready_lamp", "ready"),
                press("start_button"),
                release("start_button"),
            ],
        ),
    ]
}

#[test]
fn reference_plans_of_the_chained_tasks_are_accepted() {
    let (panel, fsm) = vfd();
    let s = s0(&panel, "cold_start");
    let mut steps = Vec::new();
    let mut state = s.clone();
    for (task, plan) in chained() {
        // Each task from the state the previous one left…
        let r = run(&panel, &state, plan.clone());
        assert_eq!(
            fsm.check(&r),
            Ok(()),
            "{task}: {:?}",
            fsm.violations(&r)
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
        );
        state = r.last_state().to_vec();
        steps.extend(plan);
    }
    // …and the whole chain as one plan.
    let r = run(&panel, &s, steps);
    assert!(fsm.violations(&r).is_empty());
    let end = fsm.mode(fsm.state_of(r.last_state()).unwrap()).to_string();
    assert_eq!(
        end,
        "control_place=LOCAL, source=VFD, direction=REV, drive_state=RUN"
    );
    // Task-by-task from the panel's own snapshots.
    let r = run(
        &panel,
        &s0(&panel, "ready_local"),
        vec![
            dir("FWD"),
            speed("speed_knob", 10.0),
            check("ready_lamp", "ready"),
            press("start_button"),
        ],
    );
    assert_eq!(fsm.check(&r), Ok(()));
    let r = run(
        &panel,
        &s0(&panel, "running_fwd"),
        vec![
            press("stop_button"),
            wait(10.0),
            dir("OFF"),
            check("zero_speed_lamp", "standstill"),
            dir("REV"),
        ],
    );
    assert_eq!(fsm.check(&r), Ok(()));
    // An emergency stop is always allowed; the way back is release, reset.
    let r = run(
        &panel,
        &s0(&panel, "running_fwd"),
        vec![
            press("estop_button"),
            release("estop_button"),
            dir("OFF"),
            press("reset_button"),
            release("reset_button"),
        ],
    );
    assert_eq!(fsm.check(&r), Ok(()));
}

#[test]
fn accepted_runs_follow_the_mode_graph() {
    let (panel, fsm) = vfd();
    let s = s0(&panel, "cold_start");
    let steps: Vec<Step> = chained().into_iter().flat_map(|(_, p)| p).collect();
    let r = run(&panel, &s, steps);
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
    assert!(moves >= 8, "the chain changes modes {moves} times");
}

#[test]
fn source_change_while_running_suggests_stop_first() {
    let (panel, fsm) = vfd();
    let s = s0(&panel, "running_fwd");
    let r = run(&panel, &s, vec![sel("source_selector", "VFD")]);
    let all = fsm.violations(&r);
    assert_eq!(
        all[0].cause,
        Cause::PermissiveMissing {
            which: "at_standstill"
        }
    );
    let t = all[1];
    assert_eq!(t.entry.id(), "T-SRC-VFD");
    assert_eq!(
        t.cause,
        Cause::IllegalTransition {
            variable: "source",
            from: "PANEL",
            to: "VFD",
            reason: Illegal::OutsideMode {
                when: "drive_state != RUN & drive_state != JOG"
            }
        }
    );
    assert_eq!(
        t.to_string(),
        "step 1: `source` PANEL → VFD is allowed only when `drive_state != RUN & drive_state != JOG` [T-SRC-VFD; VFD-M-3.4]"
    );
    let hint = fsm.suggest(&r, &t).unwrap();
    assert_eq!(hint.steps.len(), 3);
    assert_eq!(hint.steps[2], press("start_button"));
    assert!(
        matches!(&hint.steps[1], Step::Selector { control, position } | Step::ModeSwitch { control, mode: position } if control == "source_selector" && position == "VFD")
    );
    // Suggestions only exist for transition causes.
    assert!(fsm.suggest(&r, &all[0]).is_none());
}

#[test]
fn first_violation_and_all_violations_agree_and_check_step_matches() {
    let (panel, fsm) = vfd();
    let s = s0(&panel, "ready_local");
    let r = run(
        &panel,
        &s,
        vec![
            press("start_button"),
            dir("FWD"),
            dir("REV"),
            switch("main_switch", "OFF"),
            press("jog_button"),
        ],
    );
    let all = fsm.violations(&r);
    assert!(all.len() >= 3);
    assert_eq!(fsm.check(&r), Err(all[0]));
    assert!(all.windows(2).all(|w| w[0].index <= w[1].index));
    for j in 1..=r.len() {
        let expect = all.iter().find(|v| v.index == j).copied();
        let got = fsm.check_step(j, r.state(j - 1), r.step(j).unwrap(), r.state(j));
        assert_eq!(got.err(), expect, "step {j}");
    }
}

#[test]
fn a_run_of_another_model_is_refused_without_panicking() {
    let (_, fsm) = vfd();
    let lamp = Panel::from_toml(
        "lamp.toml",
        r#"
[panel]
name = "lamp"
title = "lamp"
confidence_threshold = 0.9
[[variable]]
name = "lit"
type = "bool"
role = "lamp"
[[control]]
id = "on_button"
kind = "button"
[[action]]
primitive = "control_trigger"
control = "on_button"
arg = "press"
set = { lit = true }
"#,
    )
    .unwrap();
    let r = lamp
        .model
        .simulate(&[Value::Bool(false)], &Plan::new(vec![press("on_button")]))
        .unwrap();
    let v = first(&fsm, &r);
    assert_eq!(
        (v.index, v.cause, v.entry.kind()),
        (0, Cause::ForeignRun, EntryKind::Builtin)
    );
    assert_eq!(fsm.violations(&r).len(), 1);
}

#[test]
fn lint_queries_on_the_mode_graph() {
    let (_, fsm) = vfd();
    let g = fsm.graph();
    let marked: Vec<StateId> = fsm
        .marked_unreachable()
        .into_iter()
        .map(|(s, _)| s)
        .collect();
    assert_eq!(g.unreachable(), marked);
    assert_eq!(marked.len(), 16);
    assert!(g.dead_ends().is_empty());
    let cold = fsm
        .state_named(&["REMOTE", "VFD", "REV", "NOT_READY"])
        .unwrap();
    let run_fwd = fsm.state_named(&["LOCAL", "PANEL", "FWD", "RUN"]).unwrap();
    assert!(g.is_reachable(cold) && g.can_reach(cold, run_fwd));
    let remote_run = fsm.state_named(&["REMOTE", "PANEL", "FWD", "RUN"]).unwrap();
    assert!(!g.can_reach(cold, remote_run));
    // A running remote drive can still be stopped (a snapshot may start there).
    assert!(g.can_reach(remote_run, cold));
    let p = g.shortest_path(cold, run_fwd).unwrap();
    let steps = fsm.path_steps(&p).unwrap();
    // REV → OFF, power on, LOCAL, PANEL, FWD, START.
    assert_eq!(steps.len(), 6, "{steps:?}");
    assert_eq!(steps.last(), Some(&press("start_button")));
    assert_eq!(g.shortest_path(cold, cold).unwrap().inputs, []);
    // The model's power cycle out of FAULT is one of the changes the table rejects.
    let fault = fsm
        .state_named(&["LOCAL", "PANEL", "OFF", "FAULT"])
        .unwrap();
    assert!(
        g.rejected_changes()
            .iter()
            .any(|r| r.from == fault && r.entry == "FLT-DRIVE")
    );
    assert!(fsm.forbidden_classes(fault).contains(&"start"));
    assert_eq!(fsm.initial_condition(), "drive_state == NOT_READY");
    assert_eq!(fsm.initial_states().len(), 12);
}

#[test]
fn dot_pictures_show_tables_and_forbidden_actions() {
    let (_, fsm) = vfd();
    let t = fsm.to_dot(DotView::Tables);
    assert!(t.starts_with("digraph \"vfd fsm\" {"), "{t}");
    assert!(t.contains("V-DIR-FWD-REV: only via OFF"), "{t}");
    assert!(
        t.contains("shape=doublecircle, color=red"),
        "the fault state is highlighted"
    );
    assert!(
        t.contains("F-REMOTE-NO-LOCAL-START [VFD-M-3.1]: start, jog in control_place == REMOTE"),
        "{t}"
    );
    assert!(
        t.contains("G-ESTOP [VFD-S-2, VFD-S-1]: start, jog blocked while e_stop"),
        "{t}"
    );
    assert!(t.trim_end().ends_with('}'));
    let p = fsm.to_dot(DotView::Product);
    assert_eq!(
        p.matches(" [label=\"").count() - p.matches(" -> ").count(),
        60,
        "one node per mode"
    );
    assert!(
        p.contains("LOCAL PANEL FWD FAULT\\nforbidden: start, jog"),
        "{p}"
    );
    // Balanced quotes: every label is closed.
    assert_eq!(p.matches('"').count() % 2, 0);
}
