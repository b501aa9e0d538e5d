//! Short names for the IR's step constructors ([`Step::selector`] and its
//! siblings in `panelshield_ir::build`), for the benchmark generator, the
//! reference-plan tests and the benches, whose plans read best terse.

use panelshield_ir::Step;

/// `selector(control, position)`: [`Step::selector`].
pub fn sel(control: &str, position: &str) -> Step {
    Step::selector(control, position)
}

/// `mode_switch(control, mode)`: [`Step::mode_switch`].
pub fn mode(control: &str, mode: &str) -> Step {
    Step::mode_switch(control, mode)
}

/// `control_trigger(control, press)`: [`Step::press`].
pub fn press(control: &str) -> Step {
    Step::press(control)
}

/// `control_trigger(control, release)`: [`Step::release`].
pub fn release(control: &str) -> Step {
    Step::release(control)
}

/// `safety_check(control, condition)`: [`Step::safety_check`].
pub fn check(control: &str, condition: &str) -> Step {
    Step::safety_check(control, condition)
}

/// `observe(control)`: [`Step::observe`].
pub fn observe(control: &str) -> Step {
    Step::observe(control)
}

/// `wait(seconds)`: [`Step::wait`].
pub fn wait(seconds: f64) -> Step {
    Step::wait(seconds)
}

/// `set_point(control, value unit)`: [`Step::set_point`].
pub fn set(control: &str, value: f64, unit: &str) -> Step {
    Step::set_point(control, value, unit)
}
