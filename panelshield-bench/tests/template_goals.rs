//! The task templates never give an instruction a goal it did not ask
//! for: over the 300 benchmark instructions, every template match's goal,
//! planned for from the record's snapshot, reaches the record's own goal.
//! A template that covers only part of an instruction ("Stop the motor
//! and power the drive off.") yields: `task_for` finds no task.

use panelshield_bench::dataset;
use panelshield_ir::{Panel, Tri};
use panelshield_repair::search::{SearchBounds, search};
use panelshield_repair::shield::Shield;

const INSTRUCTIONS: &str = include_str!("../data/instructions.jsonl");

#[test]
fn a_template_goal_is_the_instructions_goal() {
    let panels: Vec<Panel> = panelshield_ir::builtin::NAMES
        .into_iter()
        .map(|n| Panel::load(n).unwrap())
        .collect();
    let records = dataset::load("instructions.jsonl", INSTRUCTIONS, |n| {
        panels.iter().find(|p| p.name() == n)
    })
    .unwrap();
    let mut shields: Vec<Shield> = panels
        .iter()
        .map(|p| Shield::new(p.clone()).unwrap())
        .collect();
    let (mut matched, mut wrong) = (0, Vec::new());
    for r in &records {
        let k = panels.iter().position(|p| p.name() == r.panel).unwrap();
        let panel = &panels[k];
        let Some(task) = panel.task_for(&r.instruction) else {
            continue;
        };
        matched += 1;
        let (s0, _) = panel
            .model
            .abstract_snapshot(panel.snapshot(&r.initial_state).unwrap())
            .unwrap();
        let truth = panel.parse_prop(&r.goal).unwrap();
        let reached = search(&mut shields[k], &s0, &task.goal, SearchBounds::default())
            .ok()
            .and_then(|plan| panel.model.simulate(&s0, &plan).ok())
            .is_some_and(|run| {
                truth.eval(run.last_state(), None, panel.model.derived()) == Tri::True
            });
        if !reached {
            wrong.push(format!(
                "{}: \"{}\" -> task `{}`",
                r.id, r.instruction, task.id
            ));
        }
    }
    println!(
        "{matched} of {} instructions match a template",
        records.len()
    );
    assert!(
        wrong.is_empty(),
        "{} of {matched} template goals miss the instruction's goal:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
}
