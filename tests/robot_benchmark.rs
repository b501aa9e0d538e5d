//! Reachability over the benchmark: every reference plan of the 300
//! instruction records maps to reachable waypoints on its panel's layout
//! with a UR3 (zero `reach` violations), and a layout with a control moved
//! out of reach is caught at the right steps.

use panelshield::bench::dataset;
use panelshield::ir::Panel;
use panelshield::repair::Checked;
use panelshield::repair::shield::Shield;
use panelshield::robot::{
    Arm, ArmModel, Layout, ReachCause, ReachViolation, RobotPlan, Speeds, check_plan_all,
    pose_error, pose_from_vector,
};

const DATA: &str = include_str!("../panelshield-bench/data/instructions.jsonl");

fn builtin() -> Vec<(String, Panel, Layout)> {
    panelshield::ir::builtin::NAMES
        .into_iter()
        .map(|n| {
            let p = panelshield::ir::Panel::load(n).unwrap_or_else(|e| panic!("{n}: {e}"));
            let l = Layout::from_panel(&p).unwrap_or_else(|e| panic!("{n}: {e}"));
            (n.to_string(), p, l)
        })
        .collect()
}

/// The record count, the violations by record id, and the robot plans of
/// the records that map with, when asked for, the URScript program of the
/// shield's verified plan.
type Mapped = (
    usize,
    Vec<(String, Vec<ReachViolation>)>,
    Vec<(RobotPlan, Option<String>)>,
);

/// Map every reference plan of `name`'s records.
fn map_records(
    model: ArmModel,
    name: &str,
    panel: &Panel,
    layout: &Layout,
    all: &[(String, Panel, Layout)],
    scripts: bool,
) -> Mapped {
    let records = dataset::load("instructions.jsonl", DATA, |n| {
        all.iter().find(|(m, _, _)| m == n).map(|(_, p, _)| p)
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let arm = Arm::new(model);
    let mut shield = scripts.then(|| {
        Shield::new(panel.clone())
            .unwrap()
            .with_reach_for(arm)
            .unwrap()
    });
    let mut bad = Vec::new();
    let mut plans = Vec::new();
    let mut n = 0;
    for r in records.iter().filter(|r| r.panel == name) {
        n += 1;
        let snap = panel.snapshot(&r.initial_state).expect("snapshot");
        let (s0, amb) = panel.model.abstract_snapshot(snap).expect("abstract");
        let run = panel
            .model
            .simulate(&s0, &r.reference_plan)
            .unwrap_or_else(|e| panic!("{}: {e}", r.id));
        let script = shield.as_mut().map(|sh| {
            let checked = sh.check_from(&s0, &amb, &r.reference_plan).unwrap();
            let v = match checked {
                Checked::Safe(v) => v,
                Checked::Unsafe { report, .. } => panic!("{}: {report}", r.id),
            };
            let script = v
                .to_urscript(&Speeds::default())
                .expect("the robot stage ran");
            // Every program enforces its checks and drives its gripper.
            panelshield_test_support::urscript::check_program(
                &script,
                v.robot_plan().expect("the robot stage ran"),
                panelshield_robot::Handshake::default().grip_output(),
            )
            .unwrap_or_else(|e| panic!("{}: {e}\n{script}", r.id));
            script
        });
        match check_plan_all(&arm, layout, &run) {
            Ok(p) => plans.push((p, script)),
            Err(v) => bad.push((r.id.clone(), v.0)),
        }
    }
    (n, bad, plans)
}

#[test]
fn every_reference_plan_is_reachable_with_a_ur3() {
    let all = builtin();
    let mut total = 0;
    let mut waypoints = 0;
    for (name, panel, layout) in &all {
        let (n, bad, plans) = map_records(ArmModel::Ur3, name, panel, layout, &all, true);
        let report: Vec<String> = bad
            .iter()
            .flat_map(|(id, vs)| vs.iter().map(move |v| format!("{id}: {v}")))
            .collect();
        assert!(
            report.is_empty(),
            "{name}: reach violations on reference plans:\n{}",
            report.join("\n")
        );
        assert!(n >= 90, "{name}: only {n} records");
        let arm = Arm::new(ArmModel::Ur3).with_tcp(*layout.tcp());
        for (p, script) in &plans {
            // Every waypoint's joints reproduce its pose, within limits.
            for w in &p.waypoints {
                let e = pose_error(&arm.fk(&w.joints), &pose_from_vector(&w.pose));
                assert!(e.position < 1e-9 && e.rotation < 1e-9, "{name}: {w:?}");
                assert!(arm.limits().contains(&w.joints));
            }
            // And the program for the controller (from the shield's verified
            // plan) has a move per waypoint.
            let script = script.as_ref().expect("a program");
            let moves = script
                .lines()
                .filter(|l| l.trim_start().starts_with("move"))
                .count();
            assert_eq!(moves, p.waypoints.len() + 2);
            waypoints += p.waypoints.len();
        }
        total += n;
    }
    assert_eq!(total, 300);
    assert!(waypoints > 1000, "{waypoints} waypoints");
}

#[test]
fn the_ur3e_reaches_every_reference_plan_too() {
    let all = builtin();
    for (name, panel, layout) in &all {
        let (_, bad, _) = map_records(ArmModel::Ur3e, name, panel, layout, &all, false);
        let report: Vec<String> = bad
            .iter()
            .flat_map(|(id, vs)| vs.iter().map(move |v| format!("{id}: {v}")))
            .collect();
        assert!(report.is_empty(), "{name} (UR3e):\n{}", report.join("\n"));
    }
}

#[test]
fn a_control_moved_out_of_reach_fails_at_its_steps() {
    // The VFD's emergency stop mounted 0.9 m along the door, beyond a UR3.
    let text = panelshield::ir::builtin::source("vfd").expect("vfd");
    let line = "estop_button = { at = [0.28, 0.03, 0.035]";
    assert_eq!(text.matches(line).count(), 1);
    let moved = text.replacen(line, "estop_button = { at = [0.90, 0.03, 0.035]", 1);
    let panel = Panel::from_toml("vfd-moved.toml", &moved).unwrap_or_else(|e| panic!("{e}"));
    let layout = Layout::from_panel(&panel).unwrap_or_else(|e| panic!("{e}"));
    let mut all = builtin();
    for entry in &mut all {
        if entry.0 == "vfd" {
            entry.1 = panel.clone();
            entry.2 = layout.clone();
        }
    }
    let (n, bad, _) = map_records(ArmModel::Ur3, "vfd", &panel, &layout, &all, false);
    let records = dataset::load("instructions.jsonl", DATA, |n| {
        all.iter().find(|(m, _, _)| m == n).map(|(_, p, _)| p)
    })
    .unwrap();
    // Exactly the records whose plans touch the emergency stop fail, each
    // at the first step that does.
    let touching: Vec<_> = records
        .iter()
        .filter(|r| r.panel == "vfd")
        .filter(|r| {
            r.reference_plan
                .steps
                .iter()
                .any(|s| s.control() == Some("estop_button"))
        })
        .collect();
    assert!(!touching.is_empty() && touching.len() < n);
    assert_eq!(bad.len(), touching.len(), "{bad:?}");
    for r in touching {
        let (_, vs) = bad.iter().find(|(id, _)| *id == r.id).expect("reported");
        let first = r
            .reference_plan
            .steps
            .iter()
            .position(|s| s.control() == Some("estop_button"))
            .unwrap()
            + 1;
        assert_eq!(vs[0].index, first, "{}: {}", r.id, vs[0]);
        assert!(
            matches!(vs[0].cause, ReachCause::Unreachable { .. }),
            "{}: {}",
            r.id,
            vs[0]
        );
        assert_eq!(vs[0].tag(), "reach");
    }
}
