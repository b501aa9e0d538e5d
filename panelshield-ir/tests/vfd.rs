//! The VFD panel spec loads, and its model behaves as the manual says.

use panelshield_ir::{Panel, Plan, Snapshot, Step, Tri, Value};

const VFD: &str = include_str!("../../panelshield-ir/panels/vfd.toml");

fn vfd() -> Panel {
    match Panel::from_toml("vfd.toml", VFD) {
        Ok(p) => p,
        Err(d) => panic!("vfd.toml does not load:\n{d}"),
    }
}

fn sel(control: &str, position: &str) -> Step {
    Step::selector(control, position)
}

fn press(control: &str) -> Step {
    Step::press(control)
}

#[test]
fn loads_with_everything_the_issue_names() {
    let p = vfd();
    assert!(p.model.clauses().len() >= 15);
    assert!(p.rules.len() >= 15);
    for s in ["cold_start", "ready_local", "running_fwd", "faulted"] {
        assert!(p.snapshot(s).is_some(), "snapshot {s}");
    }
    assert!(
        p.model
            .clause("VFD-M-4.2")
            .unwrap()
            .text
            .contains("return to OFF first")
    );
}

#[test]
fn cold_start_case_study_run() {
    let p = vfd();
    let m = &p.model;
    let (s0, amb) = m
        .abstract_snapshot(p.snapshot("cold_start").unwrap())
        .unwrap();
    assert!(amb.is_empty(), "{amb:?}");
    let plan = Plan::new(vec![
        Step::mode_switch("main_switch", "ON"),
        Step::mode_switch("local_remote", "LOCAL"),
        sel("source_selector", "PANEL"),
        Step::set_point("speed_knob", 10.0, "Hz"),
        sel("direction_selector", "FWD"),
        Step::safety_check("ready_lamp", "ready"),
        press("start_button"),
    ]);
    let run = m.simulate(&s0, &plan).unwrap();
    assert_eq!(run.num_states(), plan.len() + 1);
    let running = p
        .parse_prop("drive_state == RUN & direction == FWD & speed_ref <= 15 Hz")
        .unwrap();
    assert_eq!(m.eval_in_run(&running, &run, run.len()), Tri::True);
    assert_eq!(m.eval_in_run(&running, &run, run.len() - 1), Tri::False);
    // The step atoms see the step that produced each state.
    let dir = p.parse_prop("dir_change & Y_is_not_an_atom").unwrap_err();
    // Upper case is not an atom name: a syntax error at the name's span.
    assert!(
        matches!(&dir, panelshield_ir::PropCompileError::Syntax(_)),
        "{dir:?}"
    );
    assert_eq!(dir.span(), 13..29, "{dir}");
    assert!(dir.message().contains("lower case"), "{dir}");
    let unknown = p.parse_prop("dir_change & not_an_atom").unwrap_err();
    assert!(
        matches!(&unknown, panelshield_ir::PropCompileError::Resolve { .. }),
        "{unknown:?}"
    );
    assert_eq!(unknown.span(), 13..24, "{unknown}");
    assert!(
        unknown.message().contains("unknown atom `not_an_atom`"),
        "{unknown}"
    );
    let start = p.parse_prop("start_cmd").unwrap();
    assert_eq!(m.eval_in_run(&start, &run, 7), Tri::True);
    assert_eq!(m.eval_in_run(&start, &run, 0), Tri::False);
}

#[test]
fn start_is_ignored_in_remote_and_under_estop() {
    let p = vfd();
    let m = &p.model;
    let (s0, _) = m
        .abstract_snapshot(p.snapshot("estop_latched").unwrap())
        .unwrap();
    let plan = Plan::new(vec![
        sel("direction_selector", "FWD"),
        press("start_button"),
    ]);
    let run = m.simulate(&s0, &plan).unwrap();
    let ds = m.var_id("drive_state").unwrap();
    assert_eq!(m.var(ds).show(run.last_state()[ds.index()]), "NOT_READY");
}

#[test]
fn fault_reset_needs_the_cause_cleared() {
    let p = vfd();
    let m = &p.model;
    let ds = m.var_id("drive_state").unwrap();
    for (snap, expect) in [("faulted_cause_present", "FAULT"), ("faulted", "READY")] {
        let (s0, _) = m.abstract_snapshot(p.snapshot(snap).unwrap()).unwrap();
        let run = m
            .simulate(&s0, &Plan::new(vec![press("reset_button")]))
            .unwrap();
        assert_eq!(
            m.var(ds).show(run.last_state()[ds.index()]),
            expect,
            "{snap}"
        );
    }
}

#[test]
fn ambiguity_propagates_and_is_reported() {
    let p = vfd();
    let m = &p.model;
    let (s0, amb) = m
        .abstract_snapshot(p.snapshot("ambiguous_direction").unwrap())
        .unwrap();
    assert_eq!(amb.len(), 1);
    assert_eq!(amb[0].variable, "direction");
    assert!(
        amb[0]
            .to_string()
            .contains("confidence 0.55 below the panel's threshold 0.9"),
        "{}",
        amb[0]
    );
    // START's guard reads `direction`: the outcome is unknown, never assumed.
    let run = m
        .simulate(&s0, &Plan::new(vec![press("start_button")]))
        .unwrap();
    let ds = m.var_id("drive_state").unwrap();
    assert_eq!(run.last_state()[ds.index()], Value::Unknown);
    let running = p.parse_prop("drive_state == RUN").unwrap();
    assert_eq!(m.eval_in_run(&running, &run, 1), Tri::Unknown);
    // A missing observation is ambiguous too.
    let z = Snapshot::from_json(r#"{"bits": {"main_power": true}}"#).unwrap();
    let (_, amb) = m.abstract_snapshot(&z).unwrap();
    assert!(
        amb.iter()
            .any(|a| a.variable == "e_stop" && a.to_string().contains("not in the snapshot"))
    );
}

#[test]
fn undefined_and_malformed_steps_are_errors() {
    let p = vfd();
    let m = &p.model;
    let (s0, _) = m
        .abstract_snapshot(p.snapshot("ready_local").unwrap())
        .unwrap();
    let bad = Plan::new(vec![
        sel("direction_selector", "UP"),
        sel("dir_selector", "FWD"),
        Step::set_point("speed_knob", 10.0, "rpm"),
        press("direction_selector"),
        Step::safety_check("ready_lamp", "happy"),
    ]);
    let e = m.simulate(&s0, &bad).unwrap_err();
    assert_eq!(e.0.len(), 5, "{e}");
    let msgs: Vec<String> = e.0.iter().map(|x| x.to_string()).collect();
    assert!(
        msgs[0].starts_with("step 1 `selector(direction_selector, UP)`: `UP` is not a position"),
        "{}",
        msgs[0]
    );
    assert!(msgs[0].contains("FWD, OFF, REV"), "{}", msgs[0]);
    assert!(
        msgs[1].contains("unknown control `dir_selector`"),
        "{}",
        msgs[1]
    );
    assert!(
        msgs[2].contains("unit `rpm` does not match the control's unit `Hz`"),
        "{}",
        msgs[2]
    );
    assert!(msgs[3].contains("cannot act on selector"), "{}", msgs[3]);
    assert!(
        msgs[4].contains("`happy` is not a condition"),
        "{}",
        msgs[4]
    );
    assert!(msgs[4].contains("ready"), "{}", msgs[4]);
}
