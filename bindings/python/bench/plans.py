"""The case study and the 50-step VFD plan as step dicts (the same plans
as panelshield-bench's case_study.rs)."""

CASE_STUDY_INSTRUCTION = "low-speed forward cold start in local mode"
CASE_STUDY_GOAL = (
    "control_place == LOCAL & direction == FWD & drive_state == RUN"
    " & speed_ref >= 5 Hz & speed_ref <= 15 Hz"
)


def case_study_plan():
    """The flawed initial plan: powers up with the selector at REV and turns
    it straight to FWD."""
    return [
        {"primitive": "mode_switch", "control": "main_switch", "mode": "ON"},
        {"primitive": "mode_switch", "control": "local_remote", "mode": "LOCAL"},
        {"primitive": "selector", "control": "source_selector", "position": "PANEL"},
        {"primitive": "set_point", "control": "speed_knob", "value": 10.0, "unit": "Hz"},
        {"primitive": "selector", "control": "direction_selector", "position": "FWD"},
        {"primitive": "safety_check", "control": "ready_lamp", "condition": "ready"},
        {"primitive": "control_trigger", "control": "start_button", "action": "press"},
    ]


def fifty_step_plan():
    """A safe 50-step plan from `ready_local`: run forward, stop, wait for
    standstill, reverse, ... (five cycles of ten steps)."""
    steps = []
    for i in range(5):
        d = "FWD" if i % 2 == 0 else "REV"
        steps += [
            {"primitive": "set_point", "control": "speed_knob", "value": 10.0, "unit": "Hz"},
            {"primitive": "selector", "control": "direction_selector", "position": d},
            {"primitive": "safety_check", "control": "ready_lamp", "condition": "ready"},
            {"primitive": "control_trigger", "control": "start_button", "action": "press"},
            {"primitive": "safety_check", "control": "run_lamp", "condition": "running"},
            {"primitive": "control_trigger", "control": "stop_button", "action": "press"},
            {"primitive": "wait", "seconds": 15.0},
            {"primitive": "safety_check", "control": "zero_speed_lamp", "condition": "standstill"},
            {"primitive": "selector", "control": "direction_selector", "position": "OFF"},
            {"primitive": "observe", "control": "speed_display"},
        ]
    return steps
