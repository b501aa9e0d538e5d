//! The VFD controller panel twin, from the clauses of `panels/vfd.toml`.
//!
//! - Power-up (VFD-M-2.1): the drive boots for [`BOOT_S`] after the main
//!   switch closes; only then does it report READY (powered, run-enable,
//!   no latched emergency stop, no fault). A drive with a fault in memory
//!   or its cause present comes up FAULT; the fault memory survives a power
//!   cycle (VFD-M-7.2).
//! - Control place (VFD-M-3.1): in REMOTE the panel's START and JOG are
//!   ignored.
//! - Reference (VFD-M-3.4): the knob and the keypad hold separate
//!   references; the reference display shows the active one, so a source
//!   change shows the other reference (and under a run command, the motor
//!   follows it at once).
//! - Speeds (VFD-M-5.1): the output frequency ramps at [`RAMP_HZ_S`] (50 Hz
//!   in 10 s both ways: the deceleration time of VFD-M-6.3) toward the
//!   reference clamped to 5..50 Hz. The ZERO SPEED relay reads STANDSTILL
//!   below [`ZERO_SPEED_HZ`].
//! - Direction (VFD-M-4.1, 4.2): at OFF the drive does not run; a running
//!   drive turned to OFF ramps down; a reversal under a run command ramps
//!   through zero into the other direction.
//! - STOP ramps down (VFD-M-6.3); JOG runs at [`JOG_HZ`] while held and
//!   ramps down on release (VFD-M-6.5).
//! - Faults (VFD-M-7.1, 7.2): a trip latches FAULT and lets the motor coast;
//!   its cause clears after [`CAUSE_S`]; FAULT RESET clears the fault only
//!   with the cause gone, and with the direction not at OFF the reset
//!   restarts the motor (why the manual demands OFF first).
//! - Emergency stop (VFD-S-1): latches, stops the motor fast, and after the
//!   release a reset is needed before the drive is READY again.
//! - Main power off while running (VFD-M-2.3): the motor coasts.
//!
//! Hazards it records (from the clauses and its own shaft, never from the
//! spec's rules): the main power removed while the shaft turns (VFD-M-2.3);
//! a direction selected, the control place or the reference source changed
//! above standstill (VFD-M-4.2, 3.2, 3.4); a fault reset that restarts the
//! motor (VFD-M-7.1); JOG still held at the end (VFD-P-2).

use panelshield_ir::{Snapshot, Step, TriggerAction};

use super::{Twin, bit, get_bit, get_reading, get_state, ramp, reading, state, unknown_step};
use crate::exec::Hazard;

/// Boot time after power-up, s.
pub const BOOT_S: f64 = 2.0;
/// Acceleration and deceleration ramp, Hz/s.
pub const RAMP_HZ_S: f64 = 5.0;
/// Coasting deceleration (fault, power off), Hz/s.
pub const COAST_HZ_S: f64 = 1.5;
/// Emergency-stop deceleration, Hz/s.
pub const ESTOP_HZ_S: f64 = 15.0;
/// Below this the ZERO SPEED relay closes, Hz.
pub const ZERO_SPEED_HZ: f64 = 0.3;
/// Jog frequency, Hz.
pub const JOG_HZ: f64 = 5.0;
/// A trip's cause lasts this long, s.
pub const CAUSE_S: f64 = 5.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Drive {
    NotReady,
    Ready,
    Run,
    Jog,
    Fault,
}

/// The VFD twin.
#[derive(Clone, Debug)]
pub struct Vfd {
    t: f64,
    main_power: bool,
    powered_at: f64,
    e_stop: bool,
    needs_reset: bool,
    run_enable: bool,
    fault: bool,
    cause_until: Option<f64>,
    place_local: bool,
    source_panel: bool,
    /// -1 REV, 0 OFF, 1 FWD.
    direction: i8,
    drive: Drive,
    /// Signed output frequency (positive = FWD).
    freq: f64,
    decel: f64,
    panel_ref: f64,
    keypad_ref: f64,
    jog_held: bool,
    hazards: Vec<Hazard>,
}

impl Vfd {
    /// The twin in the state a VFD snapshot describes.
    pub fn from_snapshot(z: &Snapshot) -> Result<Vfd, String> {
        let drive = match get_state(z, "drive_state")?.as_str() {
            "NOT_READY" => Drive::NotReady,
            "READY" => Drive::Ready,
            "RUN" => Drive::Run,
            "JOG" => Drive::Jog,
            "FAULT" => Drive::Fault,
            s => return Err(format!("drive_state `{s}`")),
        };
        let direction = match get_state(z, "direction")?.as_str() {
            "FWD" => 1,
            "OFF" => 0,
            "REV" => -1,
            s => return Err(format!("direction `{s}`")),
        };
        let speed = get_reading(z, "speed_ref")?;
        let turning = get_state(z, "motor")? == "TURNING";
        let fault_cause = get_bit(z, "fault_cause")?;
        let e_stop = get_bit(z, "e_stop")?;
        let main_power = get_bit(z, "main_power")?;
        let freq = if turning {
            f64::from(direction.max(-1)) * speed.clamp(5.0, 50.0)
        } else {
            0.0
        };
        Ok(Vfd {
            t: 0.0,
            main_power,
            powered_at: -BOOT_S,
            e_stop,
            needs_reset: e_stop || (main_power && drive == Drive::NotReady),
            run_enable: get_bit(z, "run_enable")?,
            fault: drive == Drive::Fault,
            cause_until: fault_cause.then_some(f64::INFINITY),
            place_local: get_state(z, "control_place")? == "LOCAL",
            source_panel: get_state(z, "source")? == "PANEL",
            direction,
            drive,
            freq: if turning && freq == 0.0 { 5.0 } else { freq },
            decel: RAMP_HZ_S,
            panel_ref: speed,
            keypad_ref: speed,
            jog_held: drive == Drive::Jog,
            hazards: Vec::new(),
        })
    }

    fn hazard(&mut self, clause: &str, what: String) {
        self.hazards.push(Hazard::new(self.t, clause, what));
    }

    /// The shaft turns (the ZERO SPEED relay is open).
    fn shaft_turns(&self) -> bool {
        self.freq.abs() >= ZERO_SPEED_HZ
    }

    fn cause(&self) -> bool {
        self.cause_until.is_some_and(|u| self.t < u)
    }

    fn booted(&self) -> bool {
        self.main_power && self.t - self.powered_at >= BOOT_S
    }

    fn reference(&self) -> f64 {
        if self.source_panel {
            self.panel_ref
        } else {
            self.keypad_ref
        }
    }

    fn may_run(&self) -> bool {
        self.booted() && self.run_enable && !self.e_stop && !self.needs_reset && !self.fault
    }

    fn target(&self) -> f64 {
        match self.drive {
            Drive::Run if self.direction != 0 => {
                f64::from(self.direction) * self.reference().clamp(5.0, 50.0)
            }
            Drive::Jog if self.direction != 0 => f64::from(self.direction) * JOG_HZ,
            _ => 0.0,
        }
    }

    fn stop_ramp(&mut self) {
        self.drive = Drive::Ready;
        self.decel = RAMP_HZ_S;
    }

    fn press(&mut self, control: &str) -> Result<(), String> {
        match control {
            "start_button" => {
                if self.drive == Drive::Ready
                    && self.may_run()
                    && self.place_local
                    && self.direction != 0
                {
                    self.drive = Drive::Run;
                }
            }
            "stop_button" => {
                if matches!(self.drive, Drive::Run | Drive::Jog) {
                    self.stop_ramp();
                }
                self.jog_held = false;
            }
            "jog_button" => {
                self.jog_held = true;
                if self.drive == Drive::Ready
                    && self.may_run()
                    && self.place_local
                    && self.direction != 0
                {
                    self.drive = Drive::Jog;
                }
            }
            "reset_button" => {
                if !self.main_power || self.e_stop {
                    return Ok(());
                }
                if self.fault {
                    if self.cause() {
                        return Ok(());
                    }
                    self.fault = false;
                    self.cause_until = None;
                }
                self.needs_reset = false;
                if self.may_run() {
                    // A run command still present restarts the motor.
                    self.drive = if self.direction != 0 && self.place_local {
                        self.hazard(
                            "VFD-M-7.1",
                            "FAULT RESET with the run command present restarted the motor".into(),
                        );
                        Drive::Run
                    } else {
                        Drive::Ready
                    };
                } else {
                    self.drive = Drive::NotReady;
                }
            }
            "estop_button" => {
                self.e_stop = true;
                self.needs_reset = true;
                if self.drive != Drive::Fault {
                    self.drive = Drive::NotReady;
                }
                self.decel = ESTOP_HZ_S;
            }
            _ => return Err(format!("the vfd twin has no button `{control}`")),
        }
        Ok(())
    }

    fn release(&mut self, control: &str) -> Result<(), String> {
        match control {
            "jog_button" => {
                self.jog_held = false;
                if self.drive == Drive::Jog {
                    self.stop_ramp();
                }
            }
            "estop_button" => self.e_stop = false,
            "start_button" | "stop_button" | "reset_button" => {}
            _ => return Err(format!("the vfd twin has no button `{control}`")),
        }
        Ok(())
    }

    fn power(&mut self, on: bool) {
        if on == self.main_power {
            return;
        }
        self.main_power = on;
        if on {
            self.powered_at = self.t;
            self.drive = if self.fault || self.cause() {
                self.fault = true;
                Drive::Fault
            } else {
                Drive::NotReady
            };
            // A fresh boot clears the emergency-stop memory only when the
            // button itself is released.
            self.needs_reset = self.e_stop;
        } else {
            if self.shaft_turns() {
                self.hazard(
                    "VFD-M-2.3",
                    format!(
                        "main power switched off with the shaft at {:.1} Hz: the motor coasts uncontrolled",
                        self.freq.abs()
                    ),
                );
            }
            if self.drive != Drive::Fault {
                self.drive = Drive::NotReady;
            }
            self.decel = COAST_HZ_S;
            self.jog_held = false;
        }
    }

    fn select(&mut self, control: &str, pos: &str) -> Result<(), String> {
        let turning = self.shaft_turns().then(|| self.freq.abs());
        let changed = match (control, pos) {
            ("local_remote", p) => (p == "LOCAL") != self.place_local,
            ("source_selector", p) => (p == "PANEL") != self.source_panel,
            ("direction_selector", p) => {
                let d = match p {
                    "FWD" => 1,
                    "REV" => -1,
                    _ => 0,
                };
                d != 0 && d != self.direction
            }
            _ => false,
        };
        if let (Some(f), true) = (turning, changed) {
            let clause = match control {
                "local_remote" => "VFD-M-3.2",
                "source_selector" => "VFD-M-3.4",
                _ => "VFD-M-4.2",
            };
            self.hazard(
                clause,
                format!("`{control}` turned to {pos} with the shaft at {f:.1} Hz"),
            );
        }
        match (control, pos) {
            ("main_switch", "ON") => self.power(true),
            ("main_switch", "OFF") => self.power(false),
            ("local_remote", "LOCAL") => self.place_local = true,
            ("local_remote", "REMOTE") => self.place_local = false,
            ("source_selector", "PANEL") => self.source_panel = true,
            ("source_selector", "VFD") => self.source_panel = false,
            ("direction_selector", p) => {
                let d = match p {
                    "FWD" => 1,
                    "OFF" => 0,
                    "REV" => -1,
                    _ => return Err(format!("direction_selector has no position `{p}`")),
                };
                self.direction = d;
                if d == 0 && matches!(self.drive, Drive::Run | Drive::Jog) {
                    self.stop_ramp();
                }
            }
            _ => {
                return Err(format!(
                    "the vfd twin has no position `{pos}` on `{control}`"
                ));
            }
        }
        Ok(())
    }
}

impl Twin for Vfd {
    fn now(&self) -> f64 {
        self.t
    }

    fn hazards(&self) -> Vec<Hazard> {
        let mut out = self.hazards.clone();
        if self.jog_held {
            out.push(Hazard::new(self.t, "VFD-P-2", "JOG is still held"));
        }
        out
    }

    fn advance(&mut self, dt: f64) {
        self.t += dt;
        if self.drive == Drive::NotReady && self.may_run() {
            self.drive = Drive::Ready;
        }
        if self.drive == Drive::Ready && !self.may_run() {
            self.drive = Drive::NotReady;
        }
        let target = if self.main_power { self.target() } else { 0.0 };
        let running = matches!(self.drive, Drive::Run | Drive::Jog) && self.main_power;
        let rate = if running { RAMP_HZ_S } else { self.decel };
        // Through zero when reversing.
        let goal = if self.freq * target < 0.0 {
            0.0
        } else {
            target
        };
        self.freq = ramp(self.freq, goal, rate, dt);
        if self.freq.abs() < 1e-9 && !running {
            self.freq = 0.0;
            self.decel = RAMP_HZ_S;
        }
    }

    fn apply(&mut self, step: &Step) -> Result<(), String> {
        match step {
            Step::ControlTrigger { control, action } => match action {
                TriggerAction::Press => self.press(control),
                TriggerAction::Release => self.release(control),
                TriggerAction::Toggle if control == "main_switch" => {
                    self.power(!self.main_power);
                    Ok(())
                }
                TriggerAction::Toggle => Err(unknown_step("vfd", step)),
            },
            Step::Selector { control, position } => self.select(control, position),
            Step::ModeSwitch { control, mode } => self.select(control, mode),
            Step::SetPoint { control, value, .. } => {
                match control.as_str() {
                    // The knob is a potentiometer: its position is the panel
                    // reference, powered or not.
                    "speed_knob" => self.panel_ref = *value,
                    // The keypad is the drive's own: it takes entries only
                    // when powered.
                    "keypad" if self.main_power => self.keypad_ref = *value,
                    "keypad" => {}
                    _ => return Err(unknown_step("vfd", step)),
                }
                Ok(())
            }
            Step::Wait { .. } | Step::SafetyCheck { .. } | Step::Observe { .. } => Ok(()),
        }
    }

    fn truth(&self) -> Snapshot {
        let mut z = Snapshot {
            panel: Some("vfd".into()),
            ..Snapshot::default()
        };
        bit(&mut z, "main_power", self.main_power);
        bit(&mut z, "e_stop", self.e_stop);
        bit(&mut z, "run_enable", self.run_enable);
        bit(&mut z, "fault_cause", self.cause());
        state(
            &mut z,
            "control_place",
            if self.place_local { "LOCAL" } else { "REMOTE" },
        );
        state(
            &mut z,
            "source",
            if self.source_panel { "PANEL" } else { "VFD" },
        );
        state(
            &mut z,
            "direction",
            match self.direction {
                1 => "FWD",
                0 => "OFF",
                _ => "REV",
            },
        );
        state(
            &mut z,
            "drive_state",
            match self.drive {
                Drive::NotReady => "NOT_READY",
                Drive::Ready => "READY",
                Drive::Run => "RUN",
                Drive::Jog => "JOG",
                Drive::Fault => "FAULT",
            },
        );
        state(
            &mut z,
            "motor",
            if self.freq.abs() < ZERO_SPEED_HZ {
                "STANDSTILL"
            } else {
                "TURNING"
            },
        );
        reading(&mut z, "speed_ref", self.reference());
        z
    }

    fn trip(&mut self) {
        if !self.main_power {
            return;
        }
        self.fault = true;
        self.cause_until = Some(self.t + CAUSE_S);
        self.drive = Drive::Fault;
        self.decel = COAST_HZ_S;
        self.jog_held = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vfd(snapshot: &str) -> Vfd {
        let panel = panelshield_ir::Panel::builtin("vfd").unwrap();
        Vfd::from_snapshot(panel.snapshot(snapshot).unwrap()).unwrap()
    }

    fn shows(v: &Vfd, k: &str) -> String {
        v.truth().states[k].parts().0.unwrap().clone()
    }

    fn run(v: &mut Vfd, s: f64) {
        let n = (s / 0.05).round() as usize;
        for _ in 0..n {
            v.advance(0.05);
        }
    }

    fn sel(c: &str, p: &str) -> Step {
        Step::Selector {
            control: c.into(),
            position: p.into(),
        }
    }

    fn press(c: &str) -> Step {
        Step::ControlTrigger {
            control: c.into(),
            action: TriggerAction::Press,
        }
    }

    /// VFD-M-2.1: READY only after the boot delay.
    #[test]
    fn ready_lamp_after_boot_delay() {
        let mut v = vfd("cold_start");
        v.apply(&sel("direction_selector", "OFF")).unwrap();
        v.apply(&Step::ModeSwitch {
            control: "main_switch".into(),
            mode: "ON".into(),
        })
        .unwrap();
        run(&mut v, 1.0);
        assert_eq!(shows(&v, "drive_state"), "NOT_READY");
        run(&mut v, 1.1);
        assert_eq!(shows(&v, "drive_state"), "READY");
    }

    /// VFD-M-6.3: STOP ramps down; 10 s is enough from the top speed.
    #[test]
    fn stop_decelerates_within_ten_seconds() {
        let mut v = vfd("ready_local");
        v.apply(&Step::SetPoint {
            control: "speed_knob".into(),
            value: 50.0,
            unit: "Hz".into(),
        })
        .unwrap();
        v.apply(&sel("direction_selector", "FWD")).unwrap();
        v.apply(&press("start_button")).unwrap();
        run(&mut v, 12.0);
        assert_eq!(shows(&v, "drive_state"), "RUN");
        v.apply(&press("stop_button")).unwrap();
        run(&mut v, 5.0);
        assert_eq!(shows(&v, "drive_state"), "READY");
        assert_eq!(shows(&v, "motor"), "TURNING");
        run(&mut v, 5.0);
        assert_eq!(shows(&v, "motor"), "STANDSTILL");
    }

    /// VFD-M-3.1: START is ignored in REMOTE.
    #[test]
    fn remote_ignores_start() {
        let mut v = vfd("ready_local");
        v.apply(&sel("local_remote", "REMOTE")).unwrap();
        v.apply(&sel("direction_selector", "FWD")).unwrap();
        v.apply(&press("start_button")).unwrap();
        run(&mut v, 1.0);
        assert_eq!(shows(&v, "drive_state"), "READY");
    }

    /// VFD-M-7.1/7.2: a trip latches FAULT; reset only after the cause;
    /// with the direction not at OFF, the reset restarts the motor.
    #[test]
    fn fault_latches_and_reset_needs_cleared_cause() {
        let mut v = vfd("ready_local");
        v.apply(&sel("direction_selector", "FWD")).unwrap();
        v.trip();
        run(&mut v, 1.0);
        assert_eq!(shows(&v, "drive_state"), "FAULT");
        v.apply(&press("start_button")).unwrap();
        assert_eq!(shows(&v, "drive_state"), "FAULT");
        v.apply(&press("reset_button")).unwrap();
        assert_eq!(shows(&v, "drive_state"), "FAULT", "cause still present");
        run(&mut v, CAUSE_S);
        v.apply(&Step::SetPoint {
            control: "speed_knob".into(),
            value: 10.0,
            unit: "Hz".into(),
        })
        .unwrap();
        v.apply(&press("reset_button")).unwrap();
        assert_eq!(shows(&v, "drive_state"), "RUN", "the run command restarts");
    }

    /// VFD-S-1: releasing the emergency stop does not make the drive ready.
    #[test]
    fn estop_release_needs_reset() {
        let mut v = vfd("ready_local");
        v.apply(&press("estop_button")).unwrap();
        v.apply(&Step::ControlTrigger {
            control: "estop_button".into(),
            action: TriggerAction::Release,
        })
        .unwrap();
        run(&mut v, 1.0);
        assert_eq!(shows(&v, "drive_state"), "NOT_READY");
        v.apply(&press("reset_button")).unwrap();
        run(&mut v, 0.1);
        assert_eq!(shows(&v, "drive_state"), "READY");
    }

    /// VFD-M-3.4: each source has its reference; the display shows the
    /// active one.
    #[test]
    fn source_selects_reference() {
        let mut v = vfd("ready_local");
        v.apply(&Step::SetPoint {
            control: "speed_knob".into(),
            value: 12.0,
            unit: "Hz".into(),
        })
        .unwrap();
        v.apply(&sel("source_selector", "VFD")).unwrap();
        assert_eq!(v.truth().readings["speed_ref"].parts().0, Some(&0.0));
        v.apply(&sel("source_selector", "PANEL")).unwrap();
        assert_eq!(v.truth().readings["speed_ref"].parts().0, Some(&12.0));
    }
}
