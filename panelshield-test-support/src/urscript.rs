//! The structure a generated URScript program must have (feature `robot`):
//! checked line by line against the robot plan it was written from, so a
//! test can hold every program to it.

use panelshield_ir::PrimitiveKind;
use panelshield_robot::RobotPlan;

/// Check `script` against `plan` (written with tool output `grip`): the
/// header states what is enforced and what is left to the host; the
/// handshake function is defined and halts on a timeout and on a refusal;
/// the host's go (`panelshield_await(0)`) comes before the first motion;
/// each step `k` waits for `panelshield_await(k)` exactly once, in order,
/// before any motion of the step other than its camera view, and a check
/// or observe step waits at its view; there is one move per waypoint plus
/// home at both ends; the gripper closes after every `grip` and opens
/// after every `turn` and `twist`, turns only when closed, and is open at
/// the end. The first broken rule, with its line.
pub fn check_program(script: &str, plan: &RobotPlan, grip: u8) -> Result<(), String> {
    if !script.starts_with("def panelshield_plan():\n") {
        return Err("does not start with `def panelshield_plan():`".into());
    }
    if !script.ends_with("end\npanelshield_plan()\n") {
        return Err("does not end with `end` and the call".into());
    }
    for needle in [
        "  # Enforced here:",
        "  # Left to the host:",
        "  def panelshield_await(k):",
        "    write_output_integer_register(",
        "    while read_input_integer_register(",
        "    if not read_input_boolean_register(",
    ] {
        if !script.lines().any(|l| l.starts_with(needle)) {
            return Err(format!("no line `{needle}`"));
        }
    }
    if script.lines().filter(|l| l.trim() == "halt").count() != 2 {
        return Err("the handshake must halt on a timeout and on a refusal".into());
    }
    if script.contains("the camera reads the control") {
        return Err("a check that only sleeps".into());
    }
    let close = format!("set_tool_digital_out({grip}, True)");
    let open = format!("set_tool_digital_out({grip}, False)");
    // The body: the lines after the handshake function's `  end`.
    let lines: Vec<&str> = script.lines().collect();
    let body_start = lines
        .iter()
        .position(|l| *l == "  end")
        .ok_or("the handshake function has no end")?
        + 1;
    let by_step = plan.by_step();
    let mut step: Option<usize> = None;
    let mut awaited: Vec<usize> = Vec::new();
    let mut moves = 0usize;
    let mut closed = false;
    let mut moved_before_go = false;
    let mut prev_move: Option<&str> = None;
    for (n, raw) in lines.iter().enumerate().skip(body_start) {
        let at = |what: &str| format!("line {}: {what}: `{raw}`", n + 1);
        let l = raw.trim();
        if let Some(rest) = l.strip_prefix("# step ") {
            let k: usize = rest
                .split(':')
                .next()
                .and_then(|x| x.parse().ok())
                .ok_or_else(|| at("a step comment without a number"))?;
            if k != step.map_or(1, |s| s + 1) {
                return Err(at("steps out of order"));
            }
            if let Some(s) = step
                && awaited.last() != Some(&s)
            {
                return Err(at(&format!("step {s} was never confirmed")));
            }
            step = Some(k);
            prev_move = None;
            continue;
        }
        if let Some(rest) = l.strip_prefix("panelshield_await(") {
            let k: usize = rest
                .split(')')
                .next()
                .and_then(|x| x.parse().ok())
                .ok_or_else(|| at("an await without a number"))?;
            if k != step.unwrap_or(0) || awaited.contains(&k) {
                return Err(at("an await of the wrong step, or twice"));
            }
            if let Some(s) = step {
                let (info, wps) = &by_step[s - 1];
                let viewed = wps.iter().any(|w| w.target_name == "view");
                let needs_view = matches!(
                    info.primitive,
                    PrimitiveKind::SafetyCheck | PrimitiveKind::Observe
                );
                if needs_view && !viewed {
                    return Err(at("a check with no camera view"));
                }
                if viewed != (prev_move == Some("view")) {
                    return Err(at(
                        "a step with a view must await at the view, others first",
                    ));
                }
            }
            awaited.push(k);
            continue;
        }
        if l.starts_with("movej(") || l.starts_with("movel(") {
            moves += 1;
            let name = if l.contains("# ") {
                l.rsplit("# ").next().unwrap_or("")
            } else {
                ""
            };
            if awaited.is_empty() {
                moved_before_go = true;
            }
            if let Some(s) = step
                && awaited.last() != Some(&s)
                && name != "view"
            {
                return Err(at(&format!("step {s} moves before it is confirmed")));
            }
            if matches!(name, "turn" | "twist") && !closed {
                return Err(at("a turn with the gripper open"));
            }
            let next = lines.get(n + 1).map_or("", |x| x.trim());
            match name {
                "grip" if !next.starts_with(&close) => {
                    return Err(at("a grip not followed by closing the gripper"));
                }
                "turn" | "twist" if !next.starts_with(&open) => {
                    return Err(at("a turn not followed by opening the gripper"));
                }
                _ => {}
            }
            prev_move = Some(if name.is_empty() { "?" } else { name });
            continue;
        }
        if l.starts_with(&close) {
            closed = true;
        } else if l.starts_with(&open) {
            closed = false;
        }
    }
    if moved_before_go || awaited.first() != Some(&0) {
        return Err("the host's go (step 0) must come before any motion".into());
    }
    if awaited.len() != plan.steps.len() + 1 {
        return Err(format!(
            "{} confirmations for {} steps (and the go)",
            awaited.len(),
            plan.steps.len()
        ));
    }
    if moves != plan.waypoints.len() + 2 {
        return Err(format!(
            "{moves} moves for {} waypoints and home twice",
            plan.waypoints.len()
        ));
    }
    if closed {
        return Err("the gripper is closed at the end".into());
    }
    Ok(())
}
