//! The speed limits of URScript output. The program itself is written by
//! `panelshield_repair::VerifiedPlan::to_urscript`, from a plan the shield
//! passed: this crate maps any run to waypoints (for inspection), but only
//! the shield hands out a program for the controller.

use serde::{Deserialize, Serialize};

/// Speed and acceleration limits of the generated program.
///
/// Joint moves use rad/s and rad/s², straight lines m/s and m/s² (as
/// `movej`/`movel` take them). The defaults are conservative: free joint
/// moves at about a third of UR's default, straight lines at 0.1 m/s, and
/// every move that touches a control at 0.02 m/s (turns at 0.5 rad/s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Speeds {
    /// Free joint-space moves (approach, view, home): speed, rad/s.
    pub joint_speed: f64,
    /// Free joint-space moves: acceleration, rad/s².
    pub joint_accel: f64,
    /// Straight lines off the panel (retreat): speed, m/s.
    pub linear_speed: f64,
    /// Straight lines off the panel: acceleration, m/s².
    pub linear_accel: f64,
    /// Straight lines onto or along a control (contact, press, throw,
    /// release): speed, m/s.
    pub contact_speed: f64,
    /// Contact moves: acceleration, m/s².
    pub contact_accel: f64,
    /// Wrist-3 turns of a gripped selector or knob: speed, rad/s.
    pub turn_speed: f64,
    /// Turns: acceleration, rad/s².
    pub turn_accel: f64,
    /// Pause at each camera view before the reading is taken, seconds.
    pub view_dwell: f64,
}

impl Default for Speeds {
    fn default() -> Self {
        Speeds {
            joint_speed: 0.35,
            joint_accel: 0.7,
            linear_speed: 0.10,
            linear_accel: 0.5,
            contact_speed: 0.02,
            contact_accel: 0.2,
            turn_speed: 0.5,
            turn_accel: 1.0,
            view_dwell: 0.5,
        }
    }
}

/// A speed limit that is not a positive number within the controller's
/// range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("speed setting `{name}` = {value} is outside (0, {max}]")]
pub struct SpeedError {
    /// Which setting.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// The largest accepted.
    pub max: f64,
}

impl Speeds {
    /// The settings with their upper bounds: UR3 joint speeds up to π rad/s
    /// (the base joints' limit), tool speeds up to 1 m/s (the UR3's
    /// specified maximum TCP speed), accelerations up to 15 rad/s² or
    /// 5 m/s², a view dwell up to 60 s.
    fn table(&self) -> [(&'static str, f64, f64); 9] {
        [
            ("joint_speed", self.joint_speed, std::f64::consts::PI),
            ("joint_accel", self.joint_accel, 15.0),
            ("linear_speed", self.linear_speed, 1.0),
            ("linear_accel", self.linear_accel, 5.0),
            ("contact_speed", self.contact_speed, 1.0),
            ("contact_accel", self.contact_accel, 5.0),
            ("turn_speed", self.turn_speed, std::f64::consts::PI),
            ("turn_accel", self.turn_accel, 15.0),
            ("view_dwell", self.view_dwell, 60.0),
        ]
    }

    /// Check every setting.
    pub fn validate(&self) -> Result<(), SpeedError> {
        for (name, value, max) in self.table() {
            if !(value.is_finite() && value > 0.0 && value <= max) {
                return Err(SpeedError { name, value, max });
            }
        }
        Ok(())
    }

    /// The settings with every invalid one replaced by its default.
    pub fn sanitized(&self) -> Speeds {
        let d = Speeds::default();
        let pick = |v: f64, max: f64, def: f64| {
            if v.is_finite() && v > 0.0 && v <= max {
                v
            } else {
                def
            }
        };
        let t = self.table();
        let dt = d.table();
        Speeds {
            joint_speed: pick(t[0].1, t[0].2, dt[0].1),
            joint_accel: pick(t[1].1, t[1].2, dt[1].1),
            linear_speed: pick(t[2].1, t[2].2, dt[2].1),
            linear_accel: pick(t[3].1, t[3].2, dt[3].1),
            contact_speed: pick(t[4].1, t[4].2, dt[4].1),
            contact_accel: pick(t[5].1, t[5].2, dt[5].1),
            turn_speed: pick(t[6].1, t[6].2, dt[6].1),
            turn_accel: pick(t[7].1, t[7].2, dt[7].1),
            view_dwell: pick(t[8].1, t[8].2, dt[8].1),
        }
    }
}

/// How a generated program waits for its host and drives its gripper: the
/// registers of the confirmation handshake, its timeout, and the tool
/// output of the gripper. Valid by construction ([`Handshake::new`]; the
/// default is valid).
///
/// The handshake, before each step `k` (and once with `k = 0` before the
/// first motion): the program writes `k` to the output integer register
/// `request`; the host (the runtime gate, a ROS 2 node) re-observes the
/// panel, writes its verdict to the input boolean register `verdict` (true:
/// go on) and then `k` to the input integer register `ack`. The program
/// waits for `ack == k` at most `timeout_s` seconds and halts on a timeout
/// or a false verdict.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Handshake {
    request: u8,
    ack: u8,
    verdict: u8,
    timeout_s: f64,
    grip_output: u8,
    grip_s: f64,
}

/// A handshake setting out of range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HandshakeError {
    /// A general-purpose RTDE register is numbered 0..=23.
    #[error("register `{name}` = {value} is not a general-purpose register (0..=23)")]
    Register {
        /// Which register.
        name: &'static str,
        /// Its number.
        value: u8,
    },
    /// The tool has digital outputs 0 and 1.
    #[error("tool digital output {0} does not exist (0 or 1)")]
    ToolOutput(u8),
    /// A time outside its range.
    #[error("`{name}` = {value} s is outside (0, {max}] s")]
    Time {
        /// Which setting.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The largest accepted.
        max: f64,
    },
}

impl Default for Handshake {
    fn default() -> Self {
        Handshake {
            request: 0,
            ack: 0,
            verdict: 0,
            timeout_s: 30.0,
            grip_output: 0,
            grip_s: 0.3,
        }
    }
}

impl Handshake {
    /// A handshake on output integer register `request`, input integer
    /// register `ack` and input boolean register `verdict`, waiting at most
    /// `timeout_s` (up to an hour), with the gripper on tool digital output
    /// `grip_output` taking `grip_s` (up to 10 s) to close or open.
    pub fn new(
        request: u8,
        ack: u8,
        verdict: u8,
        timeout_s: f64,
        grip_output: u8,
        grip_s: f64,
    ) -> Result<Handshake, HandshakeError> {
        for (name, value) in [("request", request), ("ack", ack), ("verdict", verdict)] {
            if value > 23 {
                return Err(HandshakeError::Register { name, value });
            }
        }
        if grip_output > 1 {
            return Err(HandshakeError::ToolOutput(grip_output));
        }
        for (name, value, max) in [("timeout_s", timeout_s, 3600.0), ("grip_s", grip_s, 10.0)] {
            if !(value.is_finite() && value > 0.0 && value <= max) {
                return Err(HandshakeError::Time { name, value, max });
            }
        }
        Ok(Handshake {
            request,
            ack,
            verdict,
            timeout_s,
            grip_output,
            grip_s,
        })
    }

    /// The output integer register the program writes the step number to.
    pub fn request(&self) -> u8 {
        self.request
    }
    /// The input integer register the host acknowledges a step number in.
    pub fn ack(&self) -> u8 {
        self.ack
    }
    /// The input boolean register of the host's verdict.
    pub fn verdict(&self) -> u8 {
        self.verdict
    }
    /// Seconds to wait for a confirmation.
    pub fn timeout_s(&self) -> f64 {
        self.timeout_s
    }
    /// The tool digital output of the gripper.
    pub fn grip_output(&self) -> u8 {
        self.grip_output
    }
    /// Seconds the gripper takes.
    pub fn grip_s(&self) -> f64 {
        self.grip_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_handshake_is_valid_by_construction() {
        assert!(Handshake::new(0, 1, 2, 30.0, 1, 0.3).is_ok());
        assert!(matches!(
            Handshake::new(24, 0, 0, 30.0, 0, 0.3),
            Err(HandshakeError::Register {
                name: "request",
                ..
            })
        ));
        assert!(matches!(
            Handshake::new(0, 0, 0, 30.0, 2, 0.3),
            Err(HandshakeError::ToolOutput(2))
        ));
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY, 3601.0] {
            assert!(Handshake::new(0, 0, 0, t, 0, 0.3).is_err(), "{t}");
        }
        assert!(Handshake::new(0, 0, 0, 30.0, 0, 11.0).is_err());
    }
}
