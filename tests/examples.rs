//! Every example in `examples/` runs, and says what it is meant to show.
//! Each example's work is a `run(out)` function; this test calls it (no
//! `cargo run --example`, which would build each binary separately).

#[allow(dead_code)]
#[path = "../examples/custom_planner.rs"]
mod custom_planner;
#[allow(dead_code)]
#[path = "../examples/gated_execution.rs"]
mod gated_execution;
#[allow(dead_code)]
#[path = "../examples/stream_monitor.rs"]
mod stream_monitor;
#[allow(dead_code)]
#[path = "../examples/ur3_urscript.rs"]
mod ur3_urscript;
#[allow(dead_code)]
#[path = "../examples/verify_plan.rs"]
mod verify_plan;

/// An example's `run`.
type Run = fn(&mut dyn std::io::Write) -> Result<(), Box<dyn std::error::Error>>;

fn output(run: Run) -> String {
    let mut buf = Vec::new();
    if let Err(e) = run(&mut buf) {
        panic!(
            "example failed: {e}\noutput so far:\n{}",
            String::from_utf8_lossy(&buf)
        );
    }
    String::from_utf8(buf).expect("examples print UTF-8")
}

#[test]
fn verify_plan_prints_omega_and_its_edit_fixes_the_plan() {
    let out = output(verify_plan::run);
    assert!(out.starts_with("safe: false"), "{out}");
    // Powering up with the selector at REV, then reversing without OFF.
    assert!(out.contains("step 1: ltl R-POWER-ON-DIR-OFF"), "{out}");
    assert!(out.contains("step 5: fsm V-DIR-REV-FWD"), "{out}");
    assert!(
        out.contains("Ω:\nStep 1 `mode_switch(main_switch, ON)`"),
        "{out}"
    );
    assert!(out.contains("Suggested edit:"), "{out}");
    assert!(out.contains("with the edit applied, safe: true"), "{out}");
}

#[test]
fn custom_planner_reaches_a_safe_plan() {
    let out = output(custom_planner::run);
    assert!(out.contains("iteration 0: unsafe at step"), "{out}");
    assert!(out.contains("verdict: Safe"), "{out}");
}

#[test]
fn stream_monitor_stops_at_the_direct_reversal() {
    let out = output(stream_monitor::run);
    assert!(out.contains("violated for good at state 4"), "{out}");
    assert!(out.contains("earliest violation Some(4)"), "{out}");
}

#[test]
fn ur3_urscript_prints_a_program_for_the_verified_plan() {
    let out = output(ur3_urscript::run);
    assert!(out.contains("9 steps,"), "{out}");
    assert!(out.contains("movej("), "{out}");
}

#[test]
fn gated_execution_replans_with_the_callers_planner() {
    let out = output(gated_execution::run);
    assert!(out.contains("Deviation"), "{out}");
    assert!(out.contains("Replan"), "{out}");
    assert!(out.contains("2 plan(s), 1 replan(s)"), "{out}");
    assert!(out.contains("outcome: GoalReached"), "{out}");
}
