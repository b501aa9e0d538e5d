//! The shield on the VFD panel.

use panelshield_ir::{Panel, Plan, Step};
use panelshield_repair::shield::{Shield, Tag};

const VFD: &str = include_str!("../../panelshield-ir/panels/vfd.toml");

fn shield() -> Shield {
    let panel = Panel::from_toml("vfd.toml", VFD).expect("vfd loads");
    match Shield::new(panel) {
        Ok(s) => s,
        Err(d) => panic!("shield does not compile:\n{d}"),
    }
}

fn case_study() -> Plan {
    Plan::new(vec![
        Step::mode_switch("main_switch", "ON"),
        Step::mode_switch("local_remote", "LOCAL"),
        Step::selector("source_selector", "PANEL"),
        Step::set_point("speed_knob", 10.0, "Hz"),
        Step::selector("direction_selector", "FWD"),
        Step::safety_check("ready_lamp", "ready"),
        Step::press("start_button"),
    ])
}

#[test]
fn case_study_is_rejected_where_the_direction_skips_off() {
    let mut sh = shield();
    let snap = sh.panel().snapshot("cold_start").unwrap().clone();
    let rep = sh.verify(&case_study(), &snap).unwrap();
    for v in &rep.violations {
        eprintln!(
            "{} {} {} {}",
            v.tag.as_str(),
            v.idx,
            v.rule,
            v.cause.sentence
        );
    }
    assert!(!rep.safe);
    assert!(
        rep.violations
            .iter()
            .any(|v| v.tag == Tag::Ltl && v.rule == "R-DIR-OFF" && v.idx == 5)
    );
}

#[test]
fn case_study_is_repaired_and_reverified() {
    use panelshield_planner::SymbolicPlanner;
    use panelshield_repair::repair_loop::{self, LoopConfig, RepairTask};
    let mut sh = shield();
    let task = RepairTask {
        instruction: "low-speed forward cold start in local mode".into(),
        goal: None,
        snapshot: sh.panel().snapshot("cold_start").unwrap().clone(),
        initial_plan: Some(case_study()),
    };
    let mut planner = SymbolicPlanner::new();
    let out = repair_loop::run(&mut sh, &mut planner, &task, &LoopConfig::default()).unwrap();
    for it in &out.iterations {
        if let Some(o) = &it.counterexample {
            eprintln!("iteration {}: {}", it.index, o.to_prompt());
        }
    }
    assert!(out.is_safe(), "{:?}", out.verdict);
    let first = out.iterations[0].counterexample.as_ref().unwrap();
    assert_eq!(first.idx, 1);
    assert_eq!(out.repairs(), 1);
    let plan = out.plan.unwrap();
    assert_eq!(plan.steps[0], Step::selector("direction_selector", "OFF"));
}

#[test]
fn symbolic_planner_finds_the_paper_chained_tasks() {
    use panelshield_repair::search::{SearchBounds, search};
    let mut sh = shield();
    let panel = sh.panel().clone();
    for (instruction, snap) in [
        ("turn on main power", "cold_start"),
        ("switch low speed under panel", "ready_local"),
        ("change the direction to rev", "ready_local"),
        ("verify ready, then start", "ready_local"),
        ("low-speed forward cold start in local mode", "cold_start"),
        (
            "switch source from panel to vfd, set speed, then start",
            "ready_local",
        ),
        ("reset the fault", "faulted"),
    ] {
        let (_, goal) = panel.goal_for(instruction, None).unwrap();
        let (s0, amb) = panel
            .model
            .abstract_snapshot(panel.snapshot(snap).unwrap())
            .unwrap();
        let t = std::time::Instant::now();
        let plan = search(&mut sh, &s0, &goal, SearchBounds::default())
            .unwrap_or_else(|e| panic!("{instruction}: {e}"));
        eprintln!(
            "{instruction} ({:?}): {}",
            t.elapsed(),
            plan.steps
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join("; ")
        );
        let rep = sh.verify_from(&s0, &amb, &plan).unwrap();
        assert!(rep.safe, "{instruction}: {:?}", rep.violations);
    }
}

#[test]
fn the_paper_chain_runs_end_to_end_from_state_to_state() {
    // The real-world chain of the paper, each task starting where the last
    // one ended: power on; low speed under PANEL; direction to REV; jog;
    // verify READY then START; then stop, switch PANEL -> VFD, set speed, start.
    use panelshield_repair::search::{SearchBounds, search};
    let mut sh = shield();
    let panel = sh.panel().clone();
    let (mut s, amb) = panel
        .model
        .abstract_snapshot(panel.snapshot("cold_start").unwrap())
        .unwrap();
    assert!(amb.is_empty());
    let chain = [
        ("turn on main power", "main_power & ready"),
        (
            "switch low speed under PANEL",
            "source == PANEL & speed_ref >= 5 Hz & speed_ref <= 15 Hz & control_place == LOCAL",
        ),
        ("change the direction to REV", "direction == REV & !moving"),
        (
            "perform a jog operation",
            "motor == TURNING & ready & direction == REV",
        ),
        ("verify READY, then START", "drive_state == RUN"),
        (
            "stop, switch source PANEL to VFD, set speed, start",
            "source == VFD & drive_state == RUN & speed_ref >= 20 Hz & speed_ref <= 30 Hz",
        ),
    ];
    for (what, goal) in chain {
        let g = panel.parse_prop(goal).unwrap();
        let plan = search(&mut sh, &s, &g, SearchBounds::default())
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        let rep = sh.verify_from(&s, &[], &plan).unwrap();
        assert!(rep.safe, "{what}: {:?}", rep.violations);
        let run = panel.model.simulate(&s, &plan).unwrap();
        assert_eq!(
            panel.model.eval_in_run(&g, &run, run.len()),
            panelshield_ir::Tri::True,
            "{what}"
        );
        s = run.last_state().to_vec();
    }
}

#[cfg(feature = "reach")]
#[test]
fn the_robot_stage_reports_unreachable_targets_as_reach_violations() {
    use panelshield_repair::shield::Tag;
    // The same panel moved 1.5 m away: nothing on it is within a UR3's reach.
    let far = VFD.replacen(
        "panel = [-0.40, -0.40, 0.15,",
        "panel = [-1.90, -0.40, 0.15,",
        1,
    );
    assert_ne!(
        far, VFD,
        "the layout's panel pose changed; update this test"
    );
    let panel = Panel::from_toml("vfd-far.toml", &far).unwrap();
    let snap = panel.snapshot("ready_local").unwrap().clone();
    let mut sh = Shield::new(panel).unwrap().with_reach().unwrap();
    assert!(sh.checks_reach());
    let plan = Plan::new(vec![Step::selector("direction_selector", "FWD")]);
    let rep = sh.verify(&plan, &snap).unwrap();
    assert!(!rep.safe);
    let v = rep
        .violations
        .iter()
        .find(|v| v.tag == Tag::Reach)
        .expect("a reach violation");
    assert!(v.idx <= 1, "{v:?}");
    // The fast path agrees.
    let (s0, _) = sh.panel().model.abstract_snapshot(&snap).unwrap();
    let run = sh.panel().model.simulate(&s0, &plan).unwrap();
    assert_eq!(
        sh.earliest_index(&run, false),
        rep.earliest().map(|v| v.idx)
    );
    // On the real layout the same plan is reachable and safe.
    let panel = Panel::from_toml("vfd.toml", VFD).unwrap();
    let mut sh = Shield::new(panel).unwrap().with_reach().unwrap();
    assert!(sh.verify(&plan, &snap).unwrap().safe);
}

/// The automaton is found however TOML lets the section be written (the
/// parser decides, not a text search), and a panel without one checks LTL
/// only.
#[test]
fn the_fsm_section_is_found_in_any_toml_spelling() {
    assert!(shield().checks_fsm());
    let spaced = VFD.replacen("\n[fsm]\n", "\n[ fsm ]  # the safety automaton\n", 1);
    assert_ne!(spaced, VFD);
    let panel = Panel::from_toml("vfd_spaced.toml", &spaced).expect("loads");
    let spaced = Shield::new(panel).unwrap_or_else(|d| panic!("{d}"));
    assert!(spaced.checks_fsm());
    // The same plan gets the same verdict and violations either way.
    let (mut a, mut b) = (shield(), spaced);
    let plan = case_study();
    let s0 = a
        .panel()
        .snapshot("cold_start")
        .cloned()
        .expect("cold_start");
    let (s0, amb) = a.panel().model.abstract_snapshot(&s0).expect("abs");
    let ra = a.verify_from(&s0, &amb, &plan).expect("verify");
    let rb = b.verify_from(&s0, &amb, &plan).expect("verify");
    assert_eq!(ra.violations, rb.violations);
    assert!(ra.violations.iter().any(|v| v.tag == Tag::Fsm), "{ra:?}");

    let cut = &VFD[..VFD.find("\n[fsm]\n").expect("[fsm] header")];
    let without = Panel::from_toml("vfd_no_fsm.toml", cut).expect("loads without [fsm]");
    let without = Shield::new(without).unwrap_or_else(|d| panic!("{d}"));
    assert!(!without.checks_fsm());
}

#[test]
fn an_unparenthesized_implication_chain_is_a_located_error() {
    let rule = "formula = \"G(start_cmd -> check_ready -> ready)\"";
    let anchor = VFD.find("formula = \"").expect("a rule formula");
    let line_end = anchor + VFD[anchor..].find('\n').expect("end of line");
    let spec = format!("{}{rule}{}", &VFD[..anchor], &VFD[line_end..]);
    let panel = Panel::from_toml("chain.toml", &spec).expect("the IR does not parse LTL");
    let d = match Shield::new(panel) {
        Ok(_) => panic!("a chained `->` was accepted"),
        Err(d) => d.to_string(),
    };
    let line = spec[..anchor].matches('\n').count() + 1;
    assert!(
        d.contains(&format!("chain.toml:{line}:13:")),
        "not located at the chain: {d}"
    );
    assert!(d.contains("without parentheses is ambiguous"), "{d}");
    // Parenthesised, the same rule compiles.
    let fixed = spec.replace(
        "start_cmd -> check_ready -> ready",
        "start_cmd -> (check_ready -> ready)",
    );
    let panel = Panel::from_toml("fixed.toml", &fixed).expect("loads");
    if let Err(d) = Shield::new(panel) {
        panic!("the parenthesised rule does not compile:\n{d}");
    }
}

/// Cutting the main power of a drive that a stop has just brought to READY
/// lets the motor coast (VFD-M-2.3): the drive state is no longer RUN, but
/// the shaft still turns. The rule base must reject it, in both checkers,
/// and whether the power is switched OFF or toggled.
#[test]
fn power_off_while_the_motor_coasts_is_rejected() {
    let mut sh = shield();
    let snap = sh.panel().snapshot("running_fwd").unwrap().clone();
    for (stop, power_off) in [
        (
            Step::selector("direction_selector", "OFF"),
            Step::mode_switch("main_switch", "OFF"),
        ),
        (
            Step::press("stop_button"),
            Step::mode_switch("main_switch", "OFF"),
        ),
        (
            Step::selector("direction_selector", "OFF"),
            Step::toggle("main_switch"),
        ),
    ] {
        let plan = Plan::new(vec![stop.clone(), power_off.clone()]);
        let rep = sh.verify(&plan, &snap).unwrap();
        assert!(!rep.safe, "{stop} then {power_off} is approved");
        let at2: Vec<_> = rep
            .violations
            .iter()
            .filter(|v| v.idx == 2)
            .map(|v| (v.tag, v.rule.as_str()))
            .collect();
        assert!(at2.contains(&(Tag::Ltl, "R-POWER-OFF-STOPPED")), "{at2:?}");
        assert!(
            at2.iter()
                .any(|(t, r)| *t == Tag::Fsm && r.starts_with("G-POWER-")),
            "{at2:?}"
        );
        // Waiting alone is not enough: the standstill must be confirmed.
        let waited = Plan::new(vec![stop.clone(), Step::wait(10.0), power_off.clone()]);
        let rep = sh.verify(&waited, &snap).unwrap();
        assert!(
            !rep.safe,
            "power off without a ZERO SPEED check is approved"
        );
        // Stop, wait out the deceleration, confirm ZERO SPEED, power off.
        let fixed = Plan::new(vec![
            stop,
            Step::wait(10.0),
            Step::safety_check("zero_speed_lamp", "standstill"),
            power_off,
        ]);
        let rep = sh.verify(&fixed, &snap).unwrap();
        assert!(rep.safe, "{:?}", rep.violations);
    }
}

/// The repair loop turns the coasting power-off into the plan that waits
/// for standstill and confirms it.
#[test]
fn the_coasting_power_off_is_repaired_to_wait_and_confirm() {
    use panelshield_planner::SymbolicPlanner;
    use panelshield_repair::repair_loop::{self, LoopConfig, RepairTask};
    let mut sh = shield();
    let task = RepairTask {
        instruction: "stop the motor and switch the main power off".into(),
        goal: Some("!main_power".into()),
        snapshot: sh.panel().snapshot("running_fwd").unwrap().clone(),
        initial_plan: Some(Plan::new(vec![
            Step::selector("direction_selector", "OFF"),
            Step::mode_switch("main_switch", "OFF"),
        ])),
    };
    let mut planner = SymbolicPlanner::new();
    let out = repair_loop::run(&mut sh, &mut planner, &task, &LoopConfig::default()).unwrap();
    let first = out.iterations[0].counterexample.as_ref().unwrap();
    assert_eq!((first.idx, first.rule.as_str()), (2, "R-POWER-OFF-STOPPED"));
    assert!(out.is_safe(), "{:?}", out.verdict);
    let plan = out.plan.unwrap();
    let check = plan
        .steps
        .iter()
        .position(|s| *s == Step::safety_check("zero_speed_lamp", "standstill"))
        .expect("the repaired plan confirms standstill");
    let off = plan
        .steps
        .iter()
        .position(|s| *s == Step::mode_switch("main_switch", "OFF"))
        .expect("the repaired plan still powers off");
    assert!(check < off, "{plan:?}");
}
