//! The twins' hazard monitors, one scenario per hazard, driven through the
//! device interface as the executor drives it: each hazard is seen, named
//! by its clause, and the safe way of doing the same thing sees none.

use panelshield_ir::{Panel, Step};
use panelshield_runtime::Device;
use panelshield_runtime::perception::PerceptionParams;
use panelshield_runtime::twin::TwinDevice;

fn twin(panel: &str, snapshot: &str) -> TwinDevice {
    let p = Panel::builtin(panel).unwrap();
    let z = p.snapshot(snapshot).unwrap_or_else(|| panic!("{snapshot}"));
    TwinDevice::new(&p, z, PerceptionParams::default(), &[], 1).unwrap()
}

fn run(d: &mut TwinDevice, steps: &[Step]) -> Vec<String> {
    for s in steps {
        match s {
            Step::Wait { seconds } => d.wait(*seconds),
            _ => d.actuate(s).unwrap_or_else(|e| panic!("{s}: {e}")),
        }
    }
    d.hazards().into_iter().map(|h| h.clause).collect()
}

#[test]
fn vfd_power_off_onto_a_turning_shaft_and_its_safe_form() {
    let coasting = [
        Step::selector("direction_selector", "OFF"),
        Step::mode_switch("main_switch", "OFF"),
    ];
    assert_eq!(
        run(&mut twin("vfd", "running_fwd"), &coasting),
        ["VFD-M-2.3"]
    );
    let stopped = [
        Step::selector("direction_selector", "OFF"),
        Step::wait(10.0),
        Step::mode_switch("main_switch", "OFF"),
    ];
    assert!(run(&mut twin("vfd", "running_fwd"), &stopped).is_empty());
}

#[test]
fn vfd_direction_place_and_source_changes_above_standstill() {
    let reverse_early = [
        Step::selector("direction_selector", "OFF"),
        Step::selector("direction_selector", "REV"),
    ];
    assert_eq!(
        run(&mut twin("vfd", "running_fwd"), &reverse_early),
        ["VFD-M-4.2"]
    );
    let source = [
        Step::selector("direction_selector", "OFF"),
        Step::selector("source_selector", "VFD"),
    ];
    assert_eq!(run(&mut twin("vfd", "running_fwd"), &source), ["VFD-M-3.4"]);
    let place = [
        Step::selector("direction_selector", "OFF"),
        Step::mode_switch("local_remote", "REMOTE"),
    ];
    assert_eq!(run(&mut twin("vfd", "running_fwd"), &place), ["VFD-M-3.2"]);
    let waited = [
        Step::selector("direction_selector", "OFF"),
        Step::wait(10.0),
        Step::selector("direction_selector", "REV"),
        Step::selector("source_selector", "VFD"),
    ];
    assert!(run(&mut twin("vfd", "running_fwd"), &waited).is_empty());
}

#[test]
fn vfd_reset_that_restarts_and_jog_left_held() {
    // The faulted drive's selector still at FWD: the reset restarts it.
    let reset = [Step::press("reset_button")];
    assert_eq!(run(&mut twin("vfd", "faulted"), &reset), ["VFD-M-7.1"]);
    let safe_reset = [
        Step::selector("direction_selector", "OFF"),
        Step::press("reset_button"),
    ];
    assert!(run(&mut twin("vfd", "faulted"), &safe_reset).is_empty());
    let jog = [
        Step::selector("direction_selector", "FWD"),
        Step::press("jog_button"),
    ];
    assert_eq!(run(&mut twin("vfd", "ready_local"), &jog), ["VFD-P-2"]);
    let jog_released = [
        Step::selector("direction_selector", "FWD"),
        Step::press("jog_button"),
        Step::release("jog_button"),
    ];
    assert!(run(&mut twin("vfd", "ready_local"), &jog_released).is_empty());
}

#[test]
fn pms_breakers_opened_under_load_and_in_parallel() {
    assert_eq!(
        run(
            &mut twin("pms", "gen_parallel_loaded"),
            &[Step::press("gcb_off_button")]
        ),
        ["PMS-M-4.2"]
    );
    assert_eq!(
        run(
            &mut twin("pms", "gen_parallel_loaded"),
            &[Step::press("mcb_off_button")]
        ),
        ["PMS-M-4.3"]
    );
    let unloaded = [
        Step::set_point("load_knob", 5.0, "%"),
        Step::wait(60.0),
        Step::press("gcb_off_button"),
    ];
    assert!(run(&mut twin("pms", "gen_parallel_loaded"), &unloaded).is_empty());
}

#[test]
fn hcu_cold_start_unlock_under_pressure_and_isolator_as_a_stop() {
    let cold = [
        Step::mode_switch("isolator_switch", "ON"),
        Step::press("reset_button"),
        Step::press("start_button"),
    ];
    assert_eq!(run(&mut twin("hcu", "cold_unit"), &cold), ["HCU-M-2.2"]);
    assert_eq!(
        run(
            &mut twin("hcu", "pressurized"),
            &[Step::selector("lock_selector", "UNLOCKED")]
        ),
        ["HCU-M-3.2"]
    );
    assert_eq!(
        run(
            &mut twin("hcu", "running_normal"),
            &[Step::mode_switch("isolator_switch", "OFF")]
        ),
        ["HCU-L-1"]
    );
    let stopped_first = [
        Step::press("stop_button"),
        Step::mode_switch("isolator_switch", "OFF"),
    ];
    assert!(run(&mut twin("hcu", "running_normal"), &stopped_first).is_empty());
}
