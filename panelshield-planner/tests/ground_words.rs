//! The spec grounder (backend b) and the stage around it, class by class:
//! numbers and their units, ranges, contradictions, precautions and
//! descriptions set aside, sequences, compounds, what stays as it was, and
//! validation by search. The benchmark-wide figures are in
//! panelshield-bench's `grounding` test.

use panelshield_ir::Panel;
use panelshield_planner::ground::words::{SpecGrounding, ground_words};
use panelshield_planner::ground::{Grounding, Source, ground_snapshot};
use panelshield_repair::Shield;
use panelshield_repair::search::SearchBounds;

fn words(panel: &str, text: &str) -> Result<String, String> {
    let p = Panel::builtin(panel).unwrap();
    match ground_words(&p, text) {
        SpecGrounding::Goal(cs) => Ok(cs
            .iter()
            .map(|c| c.goal.as_str())
            .collect::<Vec<_>>()
            .join(" & ")),
        SpecGrounding::Abstain { reason, .. } => Err(reason),
    }
}

fn stage(panel: &str, state: &str, text: &str) -> Grounding {
    let p = Panel::builtin(panel).unwrap();
    let snap = p.snapshot(state).unwrap().clone();
    let mut shield = Shield::new(p).unwrap();
    ground_snapshot(&mut shield, &snap, text, SearchBounds::default()).unwrap()
}

#[test]
fn numbers_in_digits_and_words_with_their_units() {
    for (text, goal) in [
        ("Set the speed to 20 Hz.", "speed_ref == 20 Hz"),
        ("set the speed to 17.5Hz", "speed_ref == 17.5 Hz"),
        ("Set the speed to twenty-five hertz.", "speed_ref == 25 Hz"),
        ("speed reference to thirty five hertz", "speed_ref == 35 Hz"),
        ("set the reference to twelve", "speed_ref == 12 Hz"),
        (
            "put the reference at seventeen point five Hz",
            "speed_ref == 17.5 Hz",
        ),
    ] {
        assert_eq!(words("vfd", text).as_deref(), Ok(goal), "{text}");
    }
    for (text, goal) in [
        ("Load the generator to 60 percent.", "gen_load_pct == 60 %"),
        (
            "Load the generator to sixty per cent.",
            "gen_load_pct == 60 %",
        ),
        (
            "Bring the load down to 10 % or less.",
            "gen_load_pct <= 10 %",
        ),
        ("Keep the load at most 30 %.", "gen_load_pct <= 30 %"),
    ] {
        assert_eq!(words("pms", text).as_deref(), Ok(goal), "{text}");
    }
    // "zero speed" is a state, not a number.
    assert_eq!(
        words("vfd", "Confirm zero speed.").as_deref(),
        Ok("at_standstill")
    );
}

#[test]
fn a_number_out_of_range_or_unplaced_abstains_never_clamps() {
    for text in [
        "Set the speed to 95 Hz.",
        "Set the speed to -5 Hz.",
        "Set the speed to minus five hertz.",
    ] {
        let e = words("vfd", text).unwrap_err();
        assert!(
            e.contains("outside the range of `speed_ref`"),
            "{text}: {e}"
        );
    }
    // A % number among words the panel does not know: the panel has four
    // variables in %, so it is not taken for the load set-point.
    let e = words("pms", "Adjust the governor droop to 4 percent.").unwrap_err();
    assert!(e.contains("no phrase of panel `pms` says what"), "{e}");
    // A pressure the panel has no phrase for.
    let e = words("hcu", "Bring the station up to 50 bar.").unwrap_err();
    assert!(e.contains("\"50 bar\""), "{e}");
}

#[test]
fn a_long_instruction_is_refused_before_it_is_read() {
    let long = "start the motor and ".repeat(1 << 16);
    let e = words("vfd", &long).unwrap_err();
    assert!(e.contains("at most 4096"), "{e}");
    // At the bound it still reads.
    let at = format!("{:<4096}", "Set the speed to 20 Hz.");
    assert_eq!(words("vfd", &at).as_deref(), Ok("speed_ref == 20 Hz"));
}

#[test]
fn contradictions_abstain_and_list_the_candidate() {
    for (panel, text) in [
        ("vfd", "Set the speed to 20 Hz and to 30 Hz."),
        ("hcu", "Start the pump and keep it stopped."),
        ("vfd", "Run forward in reverse."),
    ] {
        let p = Panel::builtin(panel).unwrap();
        match ground_words(&p, text) {
            SpecGrounding::Abstain { reason, candidate } => {
                assert!(
                    reason.contains("different values of the same state"),
                    "{text}: {reason}"
                );
                assert!(candidate.is_some(), "{text}");
            }
            g => panic!("{text}: {g:?}"),
        }
    }
}

#[test]
fn precautions_and_descriptions_are_not_the_goal() {
    for (panel, text, goal) in [
        // The present, described.
        (
            "vfd",
            "The e-stop is still latched; just preset the speed to 20 Hz.",
            "speed_ref == 20 Hz",
        ),
        // A precaution after the goal.
        (
            "vfd",
            "Select forward, but don't start.",
            "direction == FWD",
        ),
        (
            "vfd",
            "Reverse to 20 Hz, making sure it has stopped and the selector passes OFF.",
            "direction == REV & speed_ref == 20 Hz",
        ),
        // A subordinate clause with its own subject.
        (
            "vfd",
            "Set the speed to 8 Hz before we start.",
            "speed_ref == 8 Hz",
        ),
        // `from X to Y`: X is where it comes from.
        (
            "vfd",
            "Switch the source from panel to keypad.",
            "source == VFD",
        ),
        // A purpose phrase ends at `and`.
        (
            "hcu",
            "Lock out the unit for maintenance and verify zero energy.",
            "isolator == OFF & lockout & zero_energy & zero_energy_verified",
        ),
    ] {
        assert_eq!(words(panel, text).as_deref(), Ok(goal), "{text}");
    }
}

#[test]
fn later_steps_override_earlier_ones_and_first_goes_first() {
    for (panel, text, goal) in [
        (
            "vfd",
            "Stop the motor, confirm zero speed, then run it in reverse at 25 Hz.",
            "drive_state == RUN & motor == TURNING & direction == REV & speed_ref == 25 Hz",
        ),
        (
            "vfd",
            "Run it forward at 12 Hz, resetting first.",
            "drive_state == RUN & motor == TURNING & direction == FWD & speed_ref == 12 Hz",
        ),
        // `A before B(command)`: B is the later step.
        (
            "vfd",
            "Verify READY before START.",
            "drive_state == RUN & motor == TURNING",
        ),
        // A participle after an article describes the state, which what is
        // asked overrides.
        (
            "vfd",
            "Press STOP on the running drive.",
            "!moving & at_standstill",
        ),
    ] {
        assert_eq!(words(panel, text).as_deref(), Ok(goal), "{text}");
    }
}

#[test]
fn a_compound_keeps_its_words() {
    // "emergency stop" is not "stop … the hydraulic unit".
    assert_eq!(
        words("hcu", "Hit the emergency stop on the hydraulic unit!").as_deref(),
        Ok("estop")
    );
    assert_eq!(
        words("pms", "Press the emergency stop on the generator.").as_deref(),
        Ok("estop")
    );
    // "lock and tag" is one phrase; removing it is another.
    assert_eq!(
        words("hcu", "Remove your lock and tag from the isolator.").as_deref(),
        Ok("!lockout")
    );
    assert_eq!(
        words("hcu", "Apply your lock and tag to the isolator.").as_deref(),
        Ok("isolator == OFF & lockout")
    );
}

#[test]
fn the_stage_validates_by_search_and_keeps_a_running_machine_running() {
    // Opening the breaker of a loaded generator leaves its engine running.
    let Grounding::Goal(g) = stage("pms", "gen_parallel_loaded", "Open the generator breaker.")
    else {
        panic!()
    };
    assert_eq!(g.source, Source::Spec);
    assert_eq!(g.goal, "gcb == OPEN & engine == RUNNING");
    assert_eq!(g.conjuncts[1].1, "(not asked to change: kept as it was)");
    // Unreachable: a power-up with the e-stop latched cannot end READY…
    // unless the words also release it. An approximation is never taken.
    let Grounding::Abstain { reason, candidates } = stage(
        "vfd",
        "estop_latched",
        "Start forward at 20 Hz and keep the emergency stop latched.",
    ) else {
        panic!()
    };
    assert!(!reason.is_empty());
    assert!(!candidates.is_empty());
    // A template and the words agree: the template is taken.
    let Grounding::Goal(g) = stage("vfd", "cold_start", "Turn on main power.") else {
        panic!()
    };
    assert_eq!(
        (g.source, g.task.as_deref()),
        (Source::Template, Some("power_on"))
    );
}

/// Any text, built from the panels' own words, numbers, units and the
/// grammar's markers in any order, grounds or abstains: never a panic, and
/// every goal it gives compiles against the panel and keeps its numbers in
/// their variables' ranges.
mod any_words {
    use super::*;
    use proptest::prelude::*;

    const PIECES: &[&str] = &[
        "start",
        "stop",
        "the",
        "motor",
        "and",
        "then",
        ",",
        ";",
        " - ",
        "forward",
        "reverse",
        "20",
        "Hz",
        "%",
        "bar",
        "twenty-five",
        "hertz",
        "per",
        "cent",
        "only",
        "before",
        "after",
        "we",
        "first",
        "keep",
        "it",
        "is",
        "not",
        "no",
        "from",
        "to",
        "out",
        "of",
        "lock",
        "tag",
        "emergency",
        "pump",
        "breaker",
        "open",
        "close",
        "the running",
        "minus",
        "-5",
        "or",
        "less",
        "at",
        "least",
        "most",
        "()",
        "load",
        "speed",
        "e-stop",
        "cool-down",
        "reset",
        "1e308",
        "17.5.3",
        "zero",
        "hundred",
        "point",
        "ready",
        "isolator",
        "on",
        "off",
    ];

    proptest! {
        #[test]
        fn grounds_or_abstains(idx in proptest::collection::vec(0..PIECES.len(), 0..24), p in 0..3usize) {
            let name = ["vfd", "pms", "hcu"][p];
            let panel = Panel::builtin(name).unwrap();
            let text = idx.iter().map(|&i| PIECES[i]).collect::<Vec<_>>().join(" ");
            if let SpecGrounding::Goal(cs) = ground_words(&panel, &text) {
                for c in cs {
                    prop_assert!(panel.parse_prop(&c.goal).is_ok(), "{text}: {}", c.goal);
                }
            }
        }
    }
}
