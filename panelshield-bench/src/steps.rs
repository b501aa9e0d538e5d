//! Short constructors for plan steps, shared by the benchmark generator,
//! the reference-plan tests and the benches.

use panelshield_ir::{Step, TriggerAction};

/// `selector(control, position)`.
pub fn sel(control: &str, position: &str) -> Step {
    Step::Selector {
        control: control.into(),
        position: position.into(),
    }
}

/// `mode_switch(control, mode)`.
pub fn mode(control: &str, mode: &str) -> Step {
    Step::ModeSwitch {
        control: control.into(),
        mode: mode.into(),
    }
}

/// `control_trigger(control, press)`.
pub fn press(control: &str) -> Step {
    Step::ControlTrigger {
        control: control.into(),
        action: TriggerAction::Press,
    }
}

/// `control_trigger(control, release)`.
pub fn release(control: &str) -> Step {
    Step::ControlTrigger {
        control: control.into(),
        action: TriggerAction::Release,
    }
}

/// `safety_check(control, condition)`.
pub fn check(control: &str, condition: &str) -> Step {
    Step::SafetyCheck {
        control: control.into(),
        condition: condition.into(),
    }
}

/// `observe(control)`.
pub fn observe(control: &str) -> Step {
    Step::Observe {
        control: control.into(),
    }
}

/// `wait(seconds)`.
pub fn wait(seconds: f64) -> Step {
    Step::Wait { seconds }
}

/// `set_point(control, value unit)`.
pub fn set(control: &str, value: f64, unit: &str) -> Step {
    Step::SetPoint {
        control: control.into(),
        value,
        unit: unit.into(),
    }
}
