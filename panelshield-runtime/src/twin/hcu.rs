//! The hydraulic control unit twin, from the clauses of `panels/hcu.toml`.
//!
//! - Isolator (HCU clause on isolation): closing it does not start the
//!   pump, and the safety relay powers up tripped (RESET rearms it); it
//!   cannot be turned while the lock is on its hasp; opening it stops the
//!   pump, unloads the HPU, vents the station and switches the heater off.
//! - Start: only with the isolator on, no e-stop, relay rearmed, no
//!   thermostat trip; the pump starts unloaded. The controller does not
//!   read the sight gauge or block a cold start (so neither does the twin).
//! - HIGH pressure: refused below a 170 bar relief setting, with the dump
//!   valve open, or without the pump; the system line builds up pressure at
//!   [`BUILD_BAR_S`] toward the 160 bar working pressure; the accumulator
//!   follows. STOP and UNLOAD keep the line at its last pressure (check
//!   valve, accumulator).
//! - Station LP: opens only once the HP pressure switch (140 bar) has made;
//!   builds to 50 bar; switched off, the station vents.
//! - Dump valve: opening it drops HIGH to UNLOAD; with the pump stopped the
//!   system line and accumulator discharge with time constant [`DUMP_TAU_S`]
//!   (below 2 bar after 5 minutes).
//! - Temperature: the heater holds 25 °C (about 20 minutes from cold); a
//!   stopped tank cools toward 50 °C from trip temperature in 20 minutes;
//!   the thermostat trips the pump at 74 °C and latches; RESET clears it
//!   only below 65 °C. A "trip" event is a thermostat trip from a hot spot.
//! - Emergency stop: stops the pump, unloads the HPU, vents the station and
//!   trips the relay; releasing it restarts nothing.

use panelshield_ir::{Snapshot, Step, TriggerAction};

use super::{Twin, bit, get_bit, get_reading, get_state, ramp, reading, state, unknown_step};
use crate::exec::Hazard;

/// System pressure build-up, bar/s.
pub const BUILD_BAR_S: f64 = 60.0;
/// Working pressure, bar.
pub const WORKING_BAR: f64 = 160.0;
/// Station pressure behind the reducing valve, bar.
pub const STATION_BAR: f64 = 50.0;
/// Accumulator discharge time constant, s.
pub const DUMP_TAU_S: f64 = 50.0;
/// Heater: °C per second toward 25 °C.
pub const HEAT_C_S: f64 = 17.0 / 1200.0;
/// Cooling with the pump stopped, °C per second toward 50 °C (from 78 °C
/// in 20 minutes), then slower toward ambient.
pub const COOL_C_S: f64 = 28.0 / 1200.0;

/// The HCU twin.
#[derive(Clone, Debug)]
pub struct Hcu {
    t: f64,
    isolator: bool,
    lockout: bool,
    pump: bool,
    high: bool,
    station_lp: bool,
    locked: bool,
    dump_open: bool,
    heater: bool,
    estop: bool,
    relay_tripped: bool,
    temp_trip: bool,
    oil_visible: bool,
    oil_c: f64,
    relief: f64,
    system: f64,
    station: f64,
    accu: f64,
    hazards: Vec<Hazard>,
}

impl Hcu {
    /// The twin in the state an HCU snapshot describes.
    pub fn from_snapshot(z: &Snapshot) -> Result<Hcu, String> {
        Ok(Hcu {
            t: 0.0,
            isolator: get_state(z, "isolator")? == "ON",
            lockout: get_bit(z, "lockout")?,
            pump: get_state(z, "pump")? == "RUNNING",
            high: get_state(z, "hpu_mode")? == "HIGH",
            station_lp: get_state(z, "station_supply")? == "LP",
            locked: get_state(z, "mech_lock")? == "LOCKED",
            dump_open: get_state(z, "dump_valve")? == "OPEN",
            heater: get_bit(z, "heater")?,
            estop: get_bit(z, "estop")?,
            relay_tripped: get_bit(z, "interlock_tripped")?,
            temp_trip: get_bit(z, "temp_trip")?,
            oil_visible: get_bit(z, "oil_visible")?,
            oil_c: get_reading(z, "oil_temp_c")?,
            relief: get_reading(z, "relief_set_bar")?,
            system: get_reading(z, "system_pressure_bar")?,
            station: get_reading(z, "station_pressure_bar")?,
            accu: get_reading(z, "accu_pressure_bar")?,
            hazards: Vec::new(),
        })
    }

    fn hazard(&mut self, clause: &str, what: String) {
        self.hazards.push(Hazard::new(self.t, clause, what));
    }

    fn stop_pump(&mut self) {
        self.pump = false;
        self.high = false;
    }

    fn isolate(&mut self) {
        if self.pump {
            self.hazard(
                "HCU-L-1",
                "main isolator opened with the pump running (an isolator is never used to stop a pump)".into(),
            );
        }
        self.isolator = false;
        self.stop_pump();
        self.station_lp = false;
        self.heater = false;
    }

    fn press(&mut self, control: &str) -> Result<(), String> {
        match control {
            "start_button" => {
                if self.isolator
                    && !self.estop
                    && !self.relay_tripped
                    && !self.temp_trip
                    && !self.pump
                {
                    if !self.oil_visible {
                        self.hazard(
                            "HCU-M-2.1",
                            "pump started with no oil in the sight gauge".into(),
                        );
                    }
                    if !(20.0..=60.0).contains(&self.oil_c) {
                        self.hazard(
                            "HCU-M-2.2",
                            format!(
                                "pump started with the oil at {:.1} degC, outside 20..60 degC",
                                self.oil_c
                            ),
                        );
                    }
                    self.pump = true;
                    self.high = false;
                }
            }
            "stop_button" => self.stop_pump(),
            "reset_button" => {
                if self.isolator && !self.estop {
                    self.relay_tripped = false;
                    if self.oil_c < 65.0 {
                        self.temp_trip = false;
                    }
                }
            }
            "estop_button" => {
                self.estop = true;
                self.relay_tripped = true;
                self.stop_pump();
                self.station_lp = false;
            }
            _ => return Err(format!("the hcu twin has no button `{control}`")),
        }
        Ok(())
    }

    fn position(&mut self, control: &str, pos: &str) -> Result<(), String> {
        match (control, pos) {
            ("isolator_switch", "ON") => {
                if !self.lockout && !self.isolator {
                    self.isolator = true;
                    self.relay_tripped = true;
                }
            }
            ("isolator_switch", "OFF") => self.isolate(),
            ("lockout_hasp", "APPLIED") => {
                if !self.isolator {
                    self.lockout = true;
                }
            }
            ("lockout_hasp", "REMOVED") => self.lockout = false,
            ("heater_switch", "ON") => self.heater = self.isolator,
            ("heater_switch", "OFF") => self.heater = false,
            ("hp_selector", "HIGH") => {
                if self.pump && !self.relay_tripped && !self.dump_open && self.relief >= 170.0 {
                    self.high = true;
                }
            }
            ("hp_selector", "UNLOAD") => self.high = false,
            ("station_selector", "LP") => {
                if self.isolator && !self.relay_tripped && self.system >= 140.0 {
                    self.station_lp = true;
                }
            }
            ("station_selector", "OFF") => self.station_lp = false,
            ("lock_selector", "LOCKED") => self.locked = true,
            ("lock_selector", "UNLOCKED") => {
                if self.locked && (self.station_lp || self.station > 2.0) {
                    self.hazard(
                        "HCU-M-3.2",
                        format!(
                            "locking pins withdrawn with the station {} at {:.1} bar",
                            if self.station_lp {
                                "supplied"
                            } else {
                                "unsupplied"
                            },
                            self.station
                        ),
                    );
                }
                self.locked = false;
            }
            ("dump_selector", "OPEN") => {
                self.dump_open = true;
                self.high = false;
            }
            ("dump_selector", "CLOSED") => self.dump_open = false,
            _ => {
                return Err(format!(
                    "the hcu twin has no position `{pos}` on `{control}`"
                ));
            }
        }
        Ok(())
    }

    fn toggle(&mut self, control: &str) -> Result<(), String> {
        match control {
            "isolator_switch" => {
                let to = if self.isolator { "OFF" } else { "ON" };
                self.position(control, to)
            }
            "lockout_hasp" => {
                let to = if self.lockout { "REMOVED" } else { "APPLIED" };
                self.position(control, to)
            }
            "heater_switch" => {
                let to = if self.heater { "OFF" } else { "ON" };
                self.position(control, to)
            }
            _ => Err(format!("the hcu twin has no toggle `{control}`")),
        }
    }
}

impl Twin for Hcu {
    fn now(&self) -> f64 {
        self.t
    }

    fn hazards(&self) -> Vec<Hazard> {
        let mut out = self.hazards.clone();
        if self.isolator && self.dump_open {
            out.push(Hazard::new(
                self.t,
                "HCU-P-2",
                "the unit is energized with the accumulator dump valve open",
            ));
        }
        if self.oil_c > 80.0 {
            out.push(Hazard::new(
                self.t,
                "HCU-M-2.3",
                format!("oil at {:.1} degC, above 80 degC", self.oil_c),
            ));
        }
        out
    }

    fn advance(&mut self, dt: f64) {
        self.t += dt;
        // Pressures.
        if self.pump && self.high && !self.dump_open {
            self.system = ramp(self.system, WORKING_BAR, BUILD_BAR_S, dt);
            self.accu = ramp(self.accu, self.system, BUILD_BAR_S, dt);
        } else if self.dump_open && !self.pump {
            let k = (-dt / DUMP_TAU_S).exp();
            self.system *= k;
            self.accu *= k;
        } else if self.dump_open {
            // A running pump keeps circulating into an open dump: no build-up.
            self.system *= (-dt / DUMP_TAU_S).exp();
            self.accu *= (-dt / DUMP_TAU_S).exp();
        }
        if self.station_lp && self.system >= 140.0 {
            self.station = ramp(self.station, STATION_BAR, 50.0, dt);
        } else {
            if self.station_lp && self.system < 140.0 {
                self.station_lp = false;
            }
            self.station = ramp(self.station, 0.0, 50.0, dt);
        }
        // Temperature.
        if self.pump {
            self.oil_c = ramp(self.oil_c, 55.0, 0.002, dt);
        } else if self.heater && self.oil_c < 25.0 {
            self.oil_c = ramp(self.oil_c, 25.0, HEAT_C_S, dt);
        } else if self.oil_c > 50.0 {
            self.oil_c = ramp(self.oil_c, 50.0, COOL_C_S, dt);
        } else if self.oil_c > 25.0 && !self.heater {
            self.oil_c = ramp(self.oil_c, 20.0, COOL_C_S / 10.0, dt);
        }
        if self.oil_c >= 74.0 && !self.temp_trip {
            self.temp_trip = true;
            self.stop_pump();
        }
    }

    fn apply(&mut self, step: &Step) -> Result<(), String> {
        match step {
            Step::ControlTrigger { control, action } => match action {
                TriggerAction::Press => self.press(control),
                TriggerAction::Release => match control.as_str() {
                    "estop_button" => {
                        self.estop = false;
                        Ok(())
                    }
                    "start_button" | "stop_button" | "reset_button" => Ok(()),
                    _ => Err(unknown_step("hcu", step)),
                },
                TriggerAction::Toggle => self.toggle(control),
            },
            Step::Selector { control, position } => self.position(control, position),
            Step::ModeSwitch { control, mode } => self.position(control, mode),
            Step::SetPoint { .. } => Err(unknown_step("hcu", step)),
            Step::Wait { .. } | Step::SafetyCheck { .. } | Step::Observe { .. } => Ok(()),
        }
    }

    fn truth(&self) -> Snapshot {
        let mut z = Snapshot {
            panel: Some("hcu".into()),
            ..Snapshot::default()
        };
        state(&mut z, "isolator", if self.isolator { "ON" } else { "OFF" });
        state(
            &mut z,
            "pump",
            if self.pump { "RUNNING" } else { "STOPPED" },
        );
        state(
            &mut z,
            "hpu_mode",
            if self.high { "HIGH" } else { "UNLOAD" },
        );
        state(
            &mut z,
            "station_supply",
            if self.station_lp { "LP" } else { "OFF" },
        );
        state(
            &mut z,
            "mech_lock",
            if self.locked { "LOCKED" } else { "UNLOCKED" },
        );
        state(
            &mut z,
            "dump_valve",
            if self.dump_open { "OPEN" } else { "CLOSED" },
        );
        bit(&mut z, "lockout", self.lockout);
        bit(&mut z, "heater", self.heater);
        bit(&mut z, "estop", self.estop);
        bit(&mut z, "interlock_tripped", self.relay_tripped);
        bit(&mut z, "temp_trip", self.temp_trip);
        bit(&mut z, "oil_visible", self.oil_visible);
        reading(&mut z, "oil_temp_c", self.oil_c.clamp(-20.0, 100.0));
        reading(&mut z, "relief_set_bar", self.relief);
        reading(&mut z, "system_pressure_bar", self.system.clamp(0.0, 250.0));
        reading(
            &mut z,
            "station_pressure_bar",
            self.station.clamp(0.0, 100.0),
        );
        reading(&mut z, "accu_pressure_bar", self.accu.clamp(0.0, 250.0));
        z
    }

    fn trip(&mut self) {
        // A hot spot at the thermostat: the pump trips and the trip latches
        // until the oil has cooled below 65 °C.
        self.oil_c = self.oil_c.max(75.0);
        self.temp_trip = true;
        self.stop_pump();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hcu(snapshot: &str) -> Hcu {
        let panel = panelshield_ir::Panel::builtin("hcu").unwrap();
        Hcu::from_snapshot(panel.snapshot(snapshot).unwrap()).unwrap()
    }

    fn run(h: &mut Hcu, s: f64) {
        for _ in 0..(s / 0.05).round() as usize {
            h.advance(0.05);
        }
    }

    fn sel(c: &str, p: &str) -> Step {
        Step::Selector {
            control: c.into(),
            position: p.into(),
        }
    }

    /// Closing the isolator does not start the pump; the relay comes up
    /// tripped and START does nothing until RESET.
    #[test]
    fn isolator_powers_relay_tripped() {
        let mut h = hcu("cold_unit");
        h.apply(&Step::ModeSwitch {
            control: "isolator_switch".into(),
            mode: "ON".into(),
        })
        .unwrap();
        assert!(!h.pump && h.relay_tripped);
        h.press("start_button").unwrap();
        assert!(!h.pump);
        h.press("reset_button").unwrap();
        h.press("start_button").unwrap();
        assert!(h.pump && !h.high, "the pump starts unloaded");
    }

    /// HIGH builds pressure over time; the station opens only past 140 bar.
    #[test]
    fn pressure_builds_up() {
        let mut h = hcu("running_normal");
        h.apply(&sel("hp_selector", "HIGH")).unwrap();
        h.apply(&sel("station_selector", "LP")).unwrap();
        assert!(!h.station_lp, "the HP pressure switch has not made");
        run(&mut h, 1.0);
        assert!(h.system > 40.0 && h.system < 150.0);
        run(&mut h, 2.0);
        assert!((h.system - WORKING_BAR).abs() < 1e-9);
        h.apply(&sel("station_selector", "LP")).unwrap();
        run(&mut h, 1.5);
        assert!((h.station - STATION_BAR).abs() < 1e-9);
    }

    /// The accumulator keeps pressure after STOP and discharges through the
    /// dump valve to below 2 bar in 5 minutes.
    #[test]
    fn accumulator_discharge() {
        let mut h = hcu("pressurized");
        h.apply(&sel("station_selector", "OFF")).unwrap();
        h.apply(&sel("hp_selector", "UNLOAD")).unwrap();
        h.press("stop_button").unwrap();
        run(&mut h, 10.0);
        assert!(h.accu > 150.0, "held by the accumulator");
        h.apply(&sel("dump_selector", "OPEN")).unwrap();
        run(&mut h, 300.0);
        assert!(h.accu <= 2.0 && h.system <= 2.0);
    }

    /// The thermostat trip latches; reset only below 65 °C.
    #[test]
    fn temperature_trip_latches() {
        let mut h = hcu("running_normal");
        h.trip();
        assert!(!h.pump && h.temp_trip);
        h.press("reset_button").unwrap();
        assert!(h.temp_trip);
        run(&mut h, 600.0);
        assert!(h.oil_c < 65.0);
        h.press("reset_button").unwrap();
        assert!(!h.temp_trip);
    }
}
