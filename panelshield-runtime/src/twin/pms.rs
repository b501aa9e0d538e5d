//! The power management system (generator set) twin, from the clauses of
//! `panels/pms.toml`.
//!
//! - Mode (PMS-M-1.1, 1.2): in OFF nothing runs and the push buttons do
//!   nothing; OFF under a running engine trips the GCB and stops at once;
//!   in AUT the controller ignores the panel buttons and runs its own
//!   sequences (PMS-M-1.3: mains failed → crank, and once up to speed close
//!   the GCB onto the dead bus; mains healthy → hand back and cool down).
//! - Start (PMS-M-2.1): MAN, engine at rest, no alarm, e-stop released;
//!   generator voltage and frequency run up over [`RUN_UP_S`] and the engine
//!   counts as RUNNING once the run-up is over and both are in limits.
//! - GCB (PMS-M-3.1 – 3.3): refused unless MAN, running, in limits and not
//!   blocked; onto a dead bus only with the MCB open and no alarm; onto a
//!   live bus only inside the sync-check windows (slip 0..+0.3 Hz, phase
//!   within ±10°, voltage and frequency in limits).
//! - Synchronizer (PMS-M-3.3): SYNC trims the generator to +0.1 Hz slip and
//!   pulls the phase in over [`SYNC_S`]; until then the synchroscope swings.
//!   (The twin does not rotate the synchroscope of an unsynchronized
//!   generator; neither does the model.)
//! - Load (PMS-M-4.1): follows the set-point at [`LOAD_RATE`] %/s in MAN
//!   while in parallel.
//! - MCB (PMS-M-3.5, 4.3): opening it in parallel lands the plant load on
//!   the generator.
//! - Stop (PMS-M-5.1): with the GCB closed STOP opens it without de-loading;
//!   the cool-down run lasts [`COOLDOWN_S`]; a second STOP stops at once.
//! - Alarms (PMS-M-6.1, 6.2, PMS-S-1): a shutdown alarm (a trip, or the
//!   emergency stop) stops the engine and trips the GCB; it latches
//!   unacknowledged; ALARM ACK, then FAULT RESET with the cause gone (the
//!   cause of a trip lasts [`CAUSE_S`]); a reset in AUT with the mains
//!   failed cranks the engine at once.

use panelshield_ir::{Snapshot, Step, TriggerAction};

use super::{Twin, bit, get_bit, get_reading, get_state, ramp, reading, state, unknown_step};
use crate::exec::Hazard;

/// Run-up to rated voltage and frequency, s.
pub const RUN_UP_S: f64 = 10.0;
/// Synchronizer settling time, s.
pub const SYNC_S: f64 = 10.0;
/// Unloaded cool-down run, s.
pub const COOLDOWN_S: f64 = 120.0;
/// Load ramp, % of rated per second.
pub const LOAD_RATE: f64 = 20.0;
/// A trip's cause lasts this long, s.
pub const CAUSE_S: f64 = 5.0;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Engine {
    Stopped,
    Starting(f64),
    Running,
    Cooldown(f64),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Alarm {
    None,
    Unacked,
    Acked,
}

/// The PMS twin.
#[derive(Clone, Debug)]
pub struct Pms {
    t: f64,
    /// 0 OFF, 1 MAN, 2 AUT.
    mode: u8,
    engine: Engine,
    gcb: bool,
    mcb: bool,
    mains_ok: bool,
    blocked: bool,
    estop: bool,
    alarm: Alarm,
    cause_until: Option<f64>,
    sync_since: Option<f64>,
    gen_v: f64,
    gen_f: f64,
    load: f64,
    load_target: f64,
    plant_load: f64,
    phase: f64,
    slip_offset: f64,
    hazards: Vec<Hazard>,
}

impl Pms {
    /// The twin in the state a PMS snapshot describes.
    pub fn from_snapshot(z: &Snapshot) -> Result<Pms, String> {
        let mode = match get_state(z, "mode")?.as_str() {
            "OFF" => 0,
            "MAN" => 1,
            "AUT" => 2,
            s => return Err(format!("mode `{s}`")),
        };
        let engine = match get_state(z, "engine")?.as_str() {
            "STOPPED" => Engine::Stopped,
            "STARTING" => Engine::Starting(0.0),
            "RUNNING" => Engine::Running,
            "COOLDOWN" => Engine::Cooldown(0.0),
            s => return Err(format!("engine `{s}`")),
        };
        let alarm = match get_state(z, "shutdown_alarm")?.as_str() {
            "NONE" => Alarm::None,
            "UNACKED" => Alarm::Unacked,
            "ACKED" => Alarm::Acked,
            s => return Err(format!("shutdown_alarm `{s}`")),
        };
        let gen_f = get_reading(z, "gen_freq_pct")?;
        let mut p = Pms {
            t: 0.0,
            mode,
            engine,
            gcb: get_state(z, "gcb")? == "CLOSED",
            mcb: get_state(z, "mcb")? == "CLOSED",
            mains_ok: get_bit(z, "mains_ok")?,
            blocked: get_bit(z, "gcb_close_blocked")?,
            estop: get_bit(z, "estop")?,
            alarm,
            cause_until: get_bit(z, "alarm_cause")?.then_some(f64::INFINITY),
            sync_since: get_bit(z, "synchronizing")?.then_some(-SYNC_S),
            gen_v: get_reading(z, "gen_voltage_pct")?,
            gen_f,
            load: get_reading(z, "gen_load_pct")?,
            load_target: get_reading(z, "gen_load_pct")?,
            plant_load: get_reading(z, "gen_load_pct")?.max(40.0),
            phase: get_reading(z, "phase_diff_deg")?,
            slip_offset: 0.0,
            hazards: Vec::new(),
        };
        // Keep the snapshot's slip while nothing trims it.
        p.slip_offset = get_reading(z, "slip_hz")? - p.natural_slip();
        Ok(p)
    }

    fn running(&self) -> bool {
        self.engine == Engine::Running
    }

    fn turning(&self) -> bool {
        !matches!(self.engine, Engine::Stopped)
    }

    fn in_limits(&self) -> bool {
        (85.0..=112.0).contains(&self.gen_v) && (90.0..=110.0).contains(&self.gen_f)
    }

    fn bus_voltage(&self) -> f64 {
        if self.mcb && self.mains_ok {
            100.0
        } else if self.gcb && self.turning() {
            self.gen_v
        } else {
            0.0
        }
    }

    fn bus_dead(&self) -> bool {
        self.bus_voltage() < 10.0
    }

    /// Slip across the breaker being synchronized, before trimming.
    fn natural_slip(&self) -> f64 {
        let f_gen = self.gen_f * 0.5;
        if self.gcb && self.mcb {
            0.0
        } else if self.gcb {
            // Islanded: across the open MCB, against the mains if healthy.
            if self.mains_ok { f_gen - 50.0 } else { 0.0 }
        } else if self.bus_dead() {
            f_gen
        } else {
            f_gen - 50.0
        }
    }

    fn slip(&self) -> f64 {
        self.natural_slip() + self.slip_offset
    }

    fn sync_locked(&self) -> bool {
        self.sync_since.is_some_and(|s| self.t - s >= SYNC_S)
    }

    fn in_sync(&self) -> bool {
        let slip = self.slip();
        self.in_limits() && (0.0..=0.3).contains(&slip) && self.phase.abs() <= 10.0
    }

    fn stop_now(&mut self) {
        self.engine = Engine::Stopped;
        self.gcb = false;
        self.sync_since = None;
        self.load = 0.0;
        self.load_target = 0.0;
        self.phase = 180.0;
        self.slip_offset = 0.0;
    }

    fn hazard(&mut self, clause: &str, what: String) {
        self.hazards.push(Hazard::new(self.t, clause, what));
    }

    fn open_gcb(&mut self) {
        // The open limit is 10 % of rated power (PMS-M-4.2); a breaker
        // opened on more dumps that load onto the remaining supply.
        if self.load > 10.0 && self.mcb {
            self.hazard(
                "PMS-M-4.2",
                format!("GCB opened with the generator at {:.0} % load", self.load),
            );
        }
        self.gcb = false;
        self.load = 0.0;
        self.load_target = 0.0;
        self.phase = 180.0;
        self.slip_offset = 0.0;
    }

    fn close_gcb(&mut self) {
        self.gcb = true;
        self.sync_since = None;
        self.phase = 0.0;
        self.slip_offset = 0.0;
        if self.mcb {
            self.load = 5.0;
            self.load_target = 5.0;
            self.gen_f = 100.0;
        } else {
            self.load = 0.0;
            self.load_target = 0.0;
        }
    }

    fn press(&mut self, control: &str) -> Result<(), String> {
        let man = self.mode == 1;
        match control {
            "start_button" => {
                if man && self.engine == Engine::Stopped && self.alarm == Alarm::None && !self.estop
                {
                    self.engine = Engine::Starting(self.t);
                }
            }
            "stop_button" if man => match self.engine {
                Engine::Starting(_) => self.stop_now(),
                Engine::Running => {
                    if self.gcb {
                        self.open_gcb();
                    }
                    self.sync_since = None;
                    self.engine = Engine::Cooldown(self.t);
                }
                Engine::Cooldown(_) => self.stop_now(),
                Engine::Stopped => {}
            },
            "sync_button" if man => {
                let live = !self.bus_dead();
                if self.running()
                    && self.in_limits()
                    && ((!self.gcb && self.mcb && live && !self.blocked)
                        || (self.gcb && !self.mcb && self.mains_ok))
                {
                    self.sync_since = Some(self.t);
                }
            }
            "gcb_on_button" if man => {
                if self.gcb || self.blocked || !self.running() || !self.in_limits() {
                    return Ok(());
                }
                // Onto a dead bus (no alarm), or in sync with the mains.
                let dead_bus = self.bus_dead() && !self.mcb && self.alarm == Alarm::None;
                if dead_bus || (self.mcb && self.in_sync()) {
                    self.close_gcb();
                }
            }
            "gcb_off_button" if man => {
                if self.gcb {
                    self.open_gcb();
                }
            }
            "mcb_on_button" if man => {
                if self.mcb || !self.mains_ok {
                    return Ok(());
                }
                if self.bus_dead() {
                    self.mcb = true;
                    self.phase = 180.0;
                } else if self.gcb && self.in_sync() {
                    self.mcb = true;
                    self.sync_since = None;
                    self.phase = 0.0;
                    self.slip_offset = 0.0;
                    self.gen_f = 100.0;
                    self.load_target = self.load;
                }
            }
            "mcb_off_button" if man => {
                if self.mcb {
                    let parallel = self.gcb && self.turning();
                    if parallel {
                        self.hazard(
                            "PMS-M-4.3",
                            "MCB opened by hand in parallel: the plant load lands on the generator in one step".into(),
                        );
                    }
                    self.mcb = false;
                    self.sync_since = None;
                    if parallel {
                        self.load = self.plant_load.max(100.0);
                        self.load_target = self.load;
                    } else {
                        self.phase = 180.0;
                    }
                }
            }
            "stop_button" | "sync_button" | "gcb_on_button" | "gcb_off_button"
            | "mcb_on_button" | "mcb_off_button" => {}
            "ack_button" => {
                if self.alarm == Alarm::Unacked {
                    self.alarm = Alarm::Acked;
                }
            }
            "reset_button" => {
                let cause = self.cause_until.is_some_and(|u| self.t < u);
                if self.alarm == Alarm::Acked && !self.estop && !cause {
                    self.alarm = Alarm::None;
                    self.cause_until = None;
                    if self.mode == 2 && !self.mains_ok && self.engine == Engine::Stopped {
                        self.engine = Engine::Starting(self.t);
                    }
                }
            }
            "estop_button" => {
                if !self.estop {
                    self.estop = true;
                    self.alarm = Alarm::Unacked;
                    self.stop_now();
                }
            }
            _ => return Err(format!("the pms twin has no button `{control}`")),
        }
        Ok(())
    }

    fn select(&mut self, control: &str, pos: &str) -> Result<(), String> {
        if control != "mode_selector" {
            return Err(format!("the pms twin has no selector `{control}`"));
        }
        self.mode = match pos {
            "OFF" => 0,
            "MAN" => 1,
            "AUT" => 2,
            _ => return Err(format!("mode_selector has no position `{pos}`")),
        };
        self.sync_since = None;
        if self.mode == 0 && (self.turning() || self.gcb) {
            self.hazard(
                "PMS-M-5.2",
                "mode selector turned to OFF with the engine turning or the GCB closed".into(),
            );
        }
        if self.mode == 0 && self.turning() {
            self.stop_now();
        }
        if self.mode == 2 {
            self.automatic();
        }
        Ok(())
    }

    /// The controller's AUT sequences (PMS-M-1.3).
    fn automatic(&mut self) {
        if self.mode != 2 {
            return;
        }
        match self.engine {
            Engine::Stopped if !self.mains_ok && self.alarm == Alarm::None && !self.estop => {
                self.engine = Engine::Starting(self.t);
            }
            Engine::Running if self.mains_ok => {
                if self.gcb {
                    self.open_gcb();
                }
                self.engine = Engine::Cooldown(self.t);
            }
            Engine::Running
                if !self.gcb
                    && !self.mcb
                    && self.bus_dead()
                    && !self.blocked
                    && self.in_limits() =>
            {
                self.close_gcb();
            }
            _ => {}
        }
    }
}

impl Twin for Pms {
    fn hazards(&self) -> Vec<Hazard> {
        self.hazards.clone()
    }

    fn now(&self) -> f64 {
        self.t
    }

    fn advance(&mut self, dt: f64) {
        self.t += dt;
        match self.engine {
            Engine::Starting(since) => {
                self.gen_v = ramp(self.gen_v, 100.0, 100.0 / (0.8 * RUN_UP_S), dt);
                self.gen_f = ramp(self.gen_f, 100.0, 100.0 / (0.8 * RUN_UP_S), dt);
                if self.t - since >= RUN_UP_S && self.in_limits() {
                    self.engine = Engine::Running;
                    self.automatic();
                }
            }
            Engine::Cooldown(since) => {
                if self.t - since >= COOLDOWN_S {
                    self.stop_now();
                }
            }
            Engine::Stopped => {
                self.gen_v = ramp(self.gen_v, 0.0, 25.0, dt);
                self.gen_f = ramp(self.gen_f, 0.0, 25.0, dt);
            }
            Engine::Running => {}
        }
        if let Some(since) = self.sync_since {
            // Trim toward +0.1 Hz and pull the phase in.
            let target = 0.1 - self.natural_slip();
            self.slip_offset = ramp(self.slip_offset, target, 0.1, dt);
            let left = (SYNC_S - (self.t - since)).max(0.0);
            if left > 0.0 {
                let swing = self.phase.abs().min(180.0);
                self.phase = ramp(self.phase, 0.0, swing / left.max(dt), dt);
            } else {
                // Locked: the phase wanders inside ±3°.
                self.phase = 3.0 * (self.t * 0.7).sin();
            }
            if self.mode != 1 || !self.running() {
                self.sync_since = None;
            }
        }
        if self.gcb && self.mcb && self.mode == 1 && self.running() {
            self.load = ramp(self.load, self.load_target, LOAD_RATE, dt);
        }
        if self.sync_locked() && self.gcb && self.mcb {
            self.sync_since = None;
        }
    }

    fn apply(&mut self, step: &Step) -> Result<(), String> {
        match step {
            Step::ControlTrigger { control, action } => match action {
                TriggerAction::Press => self.press(control),
                TriggerAction::Release => Ok(()),
                TriggerAction::Toggle => Err(unknown_step("pms", step)),
            },
            Step::Selector { control, position } => self.select(control, position),
            Step::ModeSwitch { control, mode } => self.select(control, mode),
            Step::SetPoint { control, value, .. } if control == "load_knob" => {
                if self.mode == 1 && self.running() && self.gcb && self.mcb {
                    self.load_target = value.clamp(0.0, 120.0);
                }
                Ok(())
            }
            Step::SetPoint { .. } => Err(unknown_step("pms", step)),
            Step::Wait { .. } | Step::SafetyCheck { .. } | Step::Observe { .. } => Ok(()),
        }
    }

    fn truth(&self) -> Snapshot {
        let mut z = Snapshot {
            panel: Some("pms".into()),
            ..Snapshot::default()
        };
        state(
            &mut z,
            "mode",
            ["OFF", "MAN", "AUT"][usize::from(self.mode.min(2))],
        );
        state(
            &mut z,
            "engine",
            match self.engine {
                Engine::Stopped => "STOPPED",
                Engine::Starting(_) => "STARTING",
                Engine::Running => "RUNNING",
                Engine::Cooldown(_) => "COOLDOWN",
            },
        );
        state(&mut z, "gcb", if self.gcb { "CLOSED" } else { "OPEN" });
        state(&mut z, "mcb", if self.mcb { "CLOSED" } else { "OPEN" });
        state(
            &mut z,
            "shutdown_alarm",
            match self.alarm {
                Alarm::None => "NONE",
                Alarm::Unacked => "UNACKED",
                Alarm::Acked => "ACKED",
            },
        );
        bit(&mut z, "mains_ok", self.mains_ok);
        bit(&mut z, "gcb_close_blocked", self.blocked);
        bit(&mut z, "estop", self.estop);
        bit(
            &mut z,
            "alarm_cause",
            self.cause_until.is_some_and(|u| self.t < u),
        );
        bit(&mut z, "synchronizing", self.sync_since.is_some());
        reading(&mut z, "gen_voltage_pct", self.gen_v);
        reading(&mut z, "gen_freq_pct", self.gen_f + 2.0 * self.slip_offset);
        reading(&mut z, "bus_voltage_pct", self.bus_voltage());
        reading(&mut z, "slip_hz", self.slip().clamp(-60.0, 60.0));
        reading(&mut z, "phase_diff_deg", self.phase.clamp(-180.0, 180.0));
        reading(&mut z, "gen_load_pct", self.load.clamp(0.0, 120.0));
        z
    }

    fn trip(&mut self) {
        if self.alarm == Alarm::None || self.turning() {
            self.alarm = Alarm::Unacked;
            self.cause_until = Some(self.t + CAUSE_S);
            self.stop_now();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pms(snapshot: &str) -> Pms {
        let panel = panelshield_ir::Panel::builtin("pms").unwrap();
        Pms::from_snapshot(panel.snapshot(snapshot).unwrap()).unwrap()
    }

    fn run(p: &mut Pms, s: f64) {
        for _ in 0..(s / 0.05).round() as usize {
            p.advance(0.05);
        }
    }

    fn st(p: &Pms, k: &str) -> String {
        p.truth().states[k].parts().0.unwrap().clone()
    }

    fn rd(p: &Pms, k: &str) -> f64 {
        *p.truth().readings[k].parts().0.unwrap()
    }

    fn press(c: &str) -> Step {
        Step::ControlTrigger {
            control: c.into(),
            action: TriggerAction::Press,
        }
    }

    /// PMS-M-2.1: the run-up takes about 10 s.
    #[test]
    fn run_up_takes_ten_seconds() {
        let mut p = pms("dead_bus_all_off");
        p.apply(&Step::Selector {
            control: "mode_selector".into(),
            position: "MAN".into(),
        })
        .unwrap();
        p.apply(&press("start_button")).unwrap();
        run(&mut p, 5.0);
        assert_eq!(st(&p, "engine"), "STARTING");
        run(&mut p, 5.1);
        assert_eq!(st(&p, "engine"), "RUNNING");
        assert!((rd(&p, "gen_voltage_pct") - 100.0).abs() < 1e-9);
    }

    /// PMS-M-3.3: the GCB closes onto a live bus only in the sync windows.
    #[test]
    fn gcb_needs_synchronism() {
        let mut p = pms("gen_running_unsync");
        p.apply(&press("gcb_on_button")).unwrap();
        assert_eq!(st(&p, "gcb"), "OPEN");
        p.apply(&press("sync_button")).unwrap();
        run(&mut p, 4.0);
        p.apply(&press("gcb_on_button")).unwrap();
        assert_eq!(st(&p, "gcb"), "OPEN", "not yet in the windows");
        run(&mut p, 7.0);
        assert!(rd(&p, "phase_diff_deg").abs() <= 10.0);
        assert!((0.0..=0.3).contains(&rd(&p, "slip_hz")));
        p.apply(&press("gcb_on_button")).unwrap();
        assert_eq!(st(&p, "gcb"), "CLOSED");
    }

    /// PMS-M-6.1: a trip latches; reset needs ack and the cause gone.
    #[test]
    fn shutdown_alarm_latches() {
        let mut p = pms("gen_parallel_loaded");
        p.trip();
        assert_eq!(st(&p, "engine"), "STOPPED");
        assert_eq!(st(&p, "gcb"), "OPEN");
        p.apply(&press("reset_button")).unwrap();
        assert_eq!(st(&p, "shutdown_alarm"), "UNACKED");
        p.apply(&press("ack_button")).unwrap();
        p.apply(&press("reset_button")).unwrap();
        assert_eq!(st(&p, "shutdown_alarm"), "ACKED", "cause present");
        // One slice past the cause duration (the slices' sum is not
        // exactly 5.0 in floating point).
        run(&mut p, CAUSE_S + 0.05);
        p.apply(&press("reset_button")).unwrap();
        assert_eq!(st(&p, "shutdown_alarm"), "NONE");
    }

    /// PMS-M-5.1: STOP in parallel opens the GCB and cools down for 120 s.
    #[test]
    fn stop_cools_down() {
        let mut p = pms("gen_parallel_loaded");
        p.apply(&press("stop_button")).unwrap();
        assert_eq!(st(&p, "gcb"), "OPEN");
        assert_eq!(st(&p, "engine"), "COOLDOWN");
        run(&mut p, 119.0);
        assert_eq!(st(&p, "engine"), "COOLDOWN");
        run(&mut p, 1.1);
        assert_eq!(st(&p, "engine"), "STOPPED");
    }
}
