//! Task templates match an instruction word by word, and only when their
//! phrases cover it: a phrase inside a longer instruction that asks for
//! more is a partial match, never a goal; tasks of different goals that
//! both fit are ambiguous; every phrase of a built-in task names its task.

use panelshield_ir::{GoalError, Panel, TaskMatch};

#[test]
fn every_phrase_of_a_built_in_task_names_that_task() {
    for name in panelshield_ir::builtin::NAMES {
        let panel = Panel::builtin(name).unwrap();
        for t in &panel.tasks {
            for p in &t.phrases {
                for text in [p.clone(), format!("Please {p}."), p.to_uppercase()] {
                    match panel.match_task(&text) {
                        TaskMatch::Task(found) => assert_eq!(found.id, t.id, "{name}: {text:?}"),
                        other => panic!("{name}: {text:?} -> {other:?}"),
                    }
                }
            }
        }
    }
}

#[test]
fn a_phrase_that_covers_part_of_the_instruction_gives_no_goal() {
    let vfd = Panel::builtin("vfd").unwrap();
    for (text, task, rest) in [
        (
            "Stop the motor and power the drive off.",
            "stop_drive",
            "power drive off",
        ),
        (
            "Stop the drive and hand control to REMOTE.",
            "stop_drive",
            "hand control to remote",
        ),
        (
            "Switch on the main power and put the key switch to LOCAL.",
            "power_on",
            "put key switch to local",
        ),
        (
            "Clear the fault and restart forward at 20 Hz.",
            "recover_fault",
            "restart forward at 20 hz",
        ),
    ] {
        match vfd.match_task(text) {
            TaskMatch::Partial { task: t, rest: r } => {
                assert_eq!((t.id.as_str(), r.as_str()), (task, rest), "{text}");
            }
            other => panic!("{text:?} -> {other:?}"),
        }
        let e = vfd.goal_for(text, None).unwrap_err();
        assert!(matches!(e, GoalError::PartialTask { .. }), "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains(task) && msg.contains("give the goal explicitly"),
            "{msg}"
        );
    }
}

#[test]
fn phrases_match_whole_words_only() {
    let hcu = Panel::builtin("hcu").unwrap();
    // `pressurize the station` is not in `depressurize the station`.
    match hcu.match_task("Depressurize the station and stop the pump.") {
        TaskMatch::Task(t) => assert_eq!(t.id, "depressurize_and_stop"),
        other => panic!("{other:?}"),
    }
    let vfd = Panel::builtin("vfd").unwrap();
    // `power on` is not in `powered only`.
    assert_eq!(vfd.match_task("The drive is powered only"), TaskMatch::None);
    // An instruction inside a phrase is covered by it.
    match vfd.match_task("main power") {
        TaskMatch::Task(t) => assert_eq!(t.id, "power_on"),
        other => panic!("{other:?}"),
    }
    assert_eq!(vfd.match_task(""), TaskMatch::None);
    assert_eq!(vfd.match_task("  ...  "), TaskMatch::None);
}

#[test]
fn tasks_of_different_goals_that_both_fit_are_ambiguous() {
    let text = include_str!("../panels/vfd.toml").replace(
        "phrases = [\"stop the drive\", \"stop the motor\"]",
        "phrases = [\"stop the drive\", \"stop the motor\", \"power on\"]",
    );
    let panel = Panel::from_toml("vfd.toml", &text).unwrap();
    match panel.match_task("power on") {
        TaskMatch::Ambiguous(ts) => {
            let ids: Vec<&str> = ts.iter().map(|t| t.id.as_str()).collect();
            assert_eq!(ids, ["power_on", "stop_drive"]);
        }
        other => panic!("{other:?}"),
    }
    let e = panel.goal_for("power on", None).unwrap_err();
    assert!(matches!(e, GoalError::AmbiguousTask { .. }), "{e}");
    assert!(e.to_string().contains("power_on (main_power"), "{e}");
}
