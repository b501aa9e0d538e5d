//! One-call verification ([`Shield::check`]) and the verified plan.
//!
//! [`VerifiedPlan`] is the only way to a robot program: its fields are
//! private and only [`Shield::check`] builds one, for a plan whose report
//! is safe, so [`VerifiedPlan::to_urscript`] cannot be called on a plan
//! the shield did not pass. It carries the report, whose robot stage's
//! waypoints are the ones the program moves through (IK is solved once).

#[cfg(feature = "reach")]
use std::fmt::Write;

use panelshield_ir::{Ambiguity, Plan, PlanErrors, Snapshot, Value};

use crate::omega::Counterexample;
use crate::shield::{Report, Shield, VerifyError};

/// The result of [`Shield::check`]: the verified plan, or the report of
/// why not with Ω built from the same inputs.
#[derive(Clone, Debug, PartialEq)]
pub enum Checked {
    /// Both checks (and the robot stage, when configured) passed: the plan
    /// with its report.
    Safe(VerifiedPlan),
    /// Rejected.
    Unsafe {
        /// The verification report (`safe == false`).
        report: Report,
        /// Ω for the earliest violation (boxed: it is large).
        counterexample: Option<Box<Counterexample>>,
    },
}

impl Checked {
    /// `true` when the plan passed.
    pub fn is_safe(&self) -> bool {
        matches!(self, Checked::Safe(_))
    }

    /// The verification report, safe or not.
    pub fn report(&self) -> &Report {
        match self {
            Checked::Safe(v) => &v.report,
            Checked::Unsafe { report, .. } => report,
        }
    }

    /// The verified plan of a safe result.
    pub fn verified(&self) -> Option<&VerifiedPlan> {
        match self {
            Checked::Safe(v) => Some(v),
            Checked::Unsafe { .. } => None,
        }
    }

    /// The verified plan of a safe result, by value.
    pub fn into_verified(self) -> Option<VerifiedPlan> {
        match self {
            Checked::Safe(v) => Some(v),
            Checked::Unsafe { .. } => None,
        }
    }

    /// The report and Ω (`None` for a safe plan), by value.
    pub fn into_parts(self) -> (Report, Option<Counterexample>) {
        match self {
            Checked::Safe(v) => (v.report, None),
            Checked::Unsafe {
                report,
                counterexample,
            } => (report, counterexample.map(|b| *b)),
        }
    }

    /// Ω of a rejected plan.
    pub fn counterexample(&self) -> Option<&Counterexample> {
        match self {
            Checked::Safe(_) => None,
            Checked::Unsafe { counterexample, .. } => counterexample.as_deref(),
        }
    }
}

/// A plan the shield passed, with its report. Only [`Shield::check`] and
/// [`Shield::verify_continuation`] construct it.
#[derive(Clone, Debug, PartialEq)]
pub struct VerifiedPlan {
    plan: Plan,
    report: Report,
    panel: String,
    spec_hash: String,
}

impl VerifiedPlan {
    /// The plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// Its (safe) report.
    pub fn report(&self) -> &Report {
        &self.report
    }

    /// The panel it was verified for.
    pub fn panel(&self) -> &str {
        &self.panel
    }

    /// The hash of the panel spec it was verified against.
    pub fn spec_hash(&self) -> &str {
        &self.spec_hash
    }

    /// The plan, giving up the proof.
    pub fn into_plan(self) -> Plan {
        self.plan
    }

    /// The joint waypoints the robot stage verified, when the shield ran
    /// it ([`Shield::with_reach`]).
    #[cfg(feature = "reach")]
    pub fn robot_plan(&self) -> Option<&panelshield_robot::RobotPlan> {
        self.report.reach.as_ref().map(|m| &m.plan)
    }

    /// The plan as a URScript program with the default
    /// [`Handshake`](panelshield_robot::Handshake):
    /// [`VerifiedPlan::to_urscript_with`].
    #[cfg(feature = "reach")]
    pub fn to_urscript(&self, speeds: &panelshield_robot::Speeds) -> Option<String> {
        self.to_urscript_with(speeds, &panelshield_robot::Handshake::default())
    }

    /// The plan as a URScript program: `def panelshield_plan(): … end`
    /// and the call; `None` when the shield did not run the robot stage
    /// (there are no verified waypoints to move through).
    ///
    /// The program sets the TCP and waits for the host's go (`handshake`,
    /// step 0) before its first motion; moves to the home configuration;
    /// and for each step `k` waits for the host to confirm step `k` — for a
    /// `safety_check` or `observe` step at its camera view, where the host
    /// reads the control, otherwise before the step's first motion — and
    /// halts on a timeout or a refusal. Each step's waypoints: free moves
    /// and wrist turns as `movej` to the exact joint vector (so the IK
    /// branch is the one verified), straight lines as `movel` to the TCP
    /// pose `p[x, y, z, rx, ry, rz]` in the controller's base frame; the
    /// gripper closes on the tool output after each `grip` and opens after
    /// each `turn` and `twist`; a `wait` step is a `sleep`. It ends back at
    /// home with the gripper open. Speeds are `speeds` with invalid
    /// settings replaced by the defaults
    /// ([`Speeds::sanitized`](panelshield_robot::Speeds::sanitized)). The
    /// program's header says what it enforces and what it leaves to the
    /// host.
    #[cfg(feature = "reach")]
    pub fn to_urscript_with(
        &self,
        speeds: &panelshield_robot::Speeds,
        handshake: &panelshield_robot::Handshake,
    ) -> Option<String> {
        self.robot_plan().map(|p| urscript(p, speeds, handshake))
    }
}

impl Shield {
    /// Abs, verify, and Ω from the same inputs: the one call a caller
    /// needs. The snapshot must be well formed and the plan must resolve.
    pub fn check(&mut self, plan: &Plan, snapshot: &Snapshot) -> Result<Checked, VerifyError> {
        let (s0, amb) = self
            .panel()
            .model
            .abstract_snapshot(snapshot)
            .map_err(VerifyError::Snapshot)?;
        self.check_from(&s0, &amb, plan).map_err(VerifyError::Plan)
    }

    /// [`Shield::check`] from an abstract initial state.
    pub fn check_from(
        &mut self,
        s0: &[Value],
        ambiguous: &[Ambiguity],
        plan: &Plan,
    ) -> Result<Checked, PlanErrors> {
        let report = self.verify_from(s0, ambiguous, plan)?;
        if report.safe {
            return Ok(Checked::Safe(VerifiedPlan {
                plan: plan.clone(),
                report,
                panel: self.panel().name().to_string(),
                spec_hash: self.panel().source_hash(),
            }));
        }
        let counterexample =
            Counterexample::from_report(self, s0, ambiguous, plan, &report).map(Box::new);
        Ok(Checked::Unsafe {
            report,
            counterexample,
        })
    }
}

/// Why a plan does not continue an executed history safely
/// ([`Shield::verify_continuation`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ContinuationError {
    /// A step does not resolve against the model.
    #[error("{0}")]
    Plan(PlanErrors),
    /// Step `step` (1-based, of the continuation) is illegal for the
    /// automaton or makes a rule's prefix bad, given the history.
    #[error("step {step} `{text}` breaks a rule given the steps already taken")]
    Breaks {
        /// The step's index in the continuation.
        step: usize,
        /// The step, printed.
        text: String,
    },
    /// Obligations the history opened (a JOG to release) are still open at
    /// the end of the continuation.
    #[error("obligations left open at its end: {}", .rules.join(", "))]
    Pending {
        /// The LTL rules not satisfied at the end.
        rules: Vec<String>,
    },
    /// The plan alone, from the history's last state, does not pass the
    /// whole shield (the robot stage, say).
    #[error("the plan alone does not pass the shield from the present state")]
    Unsafe(Box<Report>),
}

impl Shield {
    /// Verify `plan` as the continuation of an executed `history` (the
    /// prefix the runtime gate built from what it observed): every step is
    /// checked from the history's monitor and automaton positions, every
    /// obligation the history opened must be met by the end, and the plan
    /// alone must pass the whole shield (robot stage included) from the
    /// history's last state. A replan made from a fresh snapshot does not
    /// know what is under way (a JOG held, a release deadline running);
    /// this is the check that does.
    pub fn verify_continuation(
        &mut self,
        history: &crate::shield::Prefix,
        plan: &Plan,
    ) -> Result<VerifiedPlan, ContinuationError> {
        let steps = self
            .panel()
            .model
            .resolve_plan(plan)
            .map_err(ContinuationError::Plan)?;
        let mut p = history.clone();
        for (i, s) in steps.iter().enumerate() {
            p = self
                .extend(&p, s)
                .ok_or_else(|| ContinuationError::Breaks {
                    step: i + 1,
                    text: s.step.to_string(),
                })?;
        }
        let rules = self.unsatisfied_at_end(&p);
        if !rules.is_empty() {
            return Err(ContinuationError::Pending { rules });
        }
        let report = self
            .verify_from(&history.state, &[], plan)
            .map_err(ContinuationError::Plan)?;
        if !report.safe {
            return Err(ContinuationError::Unsafe(Box::new(report)));
        }
        Ok(VerifiedPlan {
            plan: plan.clone(),
            report,
            panel: self.panel().name().to_string(),
            spec_hash: self.panel().source_hash(),
        })
    }
}

#[cfg(feature = "reach")]
fn urscript(
    plan: &panelshield_robot::RobotPlan,
    speeds: &panelshield_robot::Speeds,
    hs: &panelshield_robot::Handshake,
) -> String {
    let sp = speeds.sanitized();
    let mut out = String::new();
    let model = plan.model.map_or("custom arm", |m| m.name());
    let (req, ack, ok, g) = (hs.request(), hs.ack(), hs.verdict(), hs.grip_output());
    let _ = writeln!(out, "def panelshield_plan():");
    let _ = writeln!(
        out,
        "  # PanelShield plan for panel `{}` on a {model}: {} step(s), {} waypoint(s).",
        comment(&plan.panel),
        plan.steps.len(),
        plan.waypoints.len()
    );
    let _ = writeln!(
        out,
        "  # Poses: TCP in the controller's base frame (m, rotation vector in rad); joints in rad."
    );
    let _ = writeln!(
        out,
        "  # Enforced here: the arm moves only through the waypoints the shield verified, at the speeds below; before its first motion and before each step k it writes k to output integer register {req} and waits at most {:.1} s for the host to write k to input integer register {ack}, then goes on only if input boolean register {ok} is True (else it halts); a check or observe step waits at its camera view; the gripper closes and opens on tool digital output {g}.",
        hs.timeout_s()
    );
    let _ = writeln!(
        out,
        "  # Left to the host: reading the panel and judging each step before confirming it (the runtime gate: re-observe, compare with the verified prediction, check the rules on what it observed), writing register {ok} before register {ack}, stopping and replanning on a deviation; the gripper's wiring; the controller's own safety configuration."
    );
    let _ = writeln!(out, "  def panelshield_await(k):");
    let _ = writeln!(out, "    write_output_integer_register({req}, k)");
    let _ = writeln!(out, "    waited = 0.0");
    let _ = writeln!(out, "    while read_input_integer_register({ack}) != k:");
    let _ = writeln!(out, "      if waited >= {:.3}:", hs.timeout_s());
    let _ = writeln!(
        out,
        "        popup(\"PanelShield: the host did not confirm the next step in time\", title=\"PanelShield\", error=True)"
    );
    let _ = writeln!(out, "        halt");
    let _ = writeln!(out, "      end");
    let _ = writeln!(out, "      sleep(0.020)");
    let _ = writeln!(out, "      waited = waited + 0.020");
    let _ = writeln!(out, "    end");
    let _ = writeln!(out, "    if not read_input_boolean_register({ok}):");
    let _ = writeln!(
        out,
        "      popup(\"PanelShield: the host refused the next step\", title=\"PanelShield\", error=True)"
    );
    let _ = writeln!(out, "      halt");
    let _ = writeln!(out, "    end");
    let _ = writeln!(out, "  end");
    let _ = writeln!(out, "  set_tcp(p[{}])", list(&plan.tcp));
    let _ = writeln!(out, "  set_tool_digital_out({g}, False)");
    let _ = writeln!(out, "  panelshield_await(0)");
    let _ = writeln!(out, "  # home");
    let _ = writeln!(
        out,
        "  movej([{}], a={:.3}, v={:.3})",
        list(&plan.home),
        sp.joint_accel,
        sp.joint_speed
    );
    for (s, waypoints) in plan.by_step() {
        let _ = writeln!(out, "  # step {}: {}", s.index, comment(&s.step));
        if let Some(note) = &s.note {
            let _ = writeln!(out, "  # no motion: {}", comment(note));
        }
        let view = waypoints.iter().position(|w| w.target_name == "view");
        if view.is_none() {
            let _ = writeln!(out, "  panelshield_await({})", s.index);
        }
        if let Some(t) = s.dwell {
            let _ = writeln!(out, "  sleep({t:.3})");
        }
        for (j, w) in waypoints.iter().enumerate() {
            move_line(&mut out, w, &sp);
            match w.target_name.as_str() {
                "view" if view == Some(j) => {
                    let _ = writeln!(
                        out,
                        "  sleep({:.3})  # the arm settles for the camera",
                        sp.view_dwell
                    );
                    let _ = writeln!(
                        out,
                        "  panelshield_await({})  # the host reads the control here",
                        s.index
                    );
                }
                "grip" => {
                    let _ = writeln!(
                        out,
                        "  set_tool_digital_out({g}, True)  # close the gripper"
                    );
                    let _ = writeln!(out, "  sleep({:.3})", hs.grip_s());
                }
                "turn" | "twist" => {
                    let _ = writeln!(
                        out,
                        "  set_tool_digital_out({g}, False)  # open the gripper"
                    );
                    let _ = writeln!(out, "  sleep({:.3})", hs.grip_s());
                }
                _ => {}
            }
        }
    }
    let _ = writeln!(out, "  # back home");
    let _ = writeln!(
        out,
        "  movej([{}], a={:.3}, v={:.3})",
        list(&plan.home),
        sp.joint_accel,
        sp.joint_speed
    );
    let _ = writeln!(out, "end");
    let _ = writeln!(out, "panelshield_plan()");
    out
}

#[cfg(feature = "reach")]
fn list(xs: &[f64]) -> String {
    xs.iter()
        .map(|x| format!("{:.6}", if *x == 0.0 { 0.0 } else { *x }))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Escape text for a URScript comment (one line).
#[cfg(feature = "reach")]
fn comment(s: &str) -> String {
    s.replace(['\n', '\r'], " ")
}

#[cfg(feature = "reach")]
fn move_line(out: &mut String, w: &panelshield_robot::Waypoint, sp: &panelshield_robot::Speeds) {
    use panelshield_robot::Motion;
    let line = match w.motion {
        Motion::MoveJ => {
            let (a, v) = if w.contact {
                (sp.turn_accel, sp.turn_speed)
            } else {
                (sp.joint_accel, sp.joint_speed)
            };
            format!("movej([{}], a={a:.3}, v={v:.3})", list(&w.joints))
        }
        Motion::MoveL => {
            let (a, v) = if w.contact {
                (sp.contact_accel, sp.contact_speed)
            } else {
                (sp.linear_accel, sp.linear_speed)
            };
            format!("movel(p[{}], a={a:.3}, v={v:.3})", list(&w.pose))
        }
    };
    let _ = writeln!(out, "  {line}  # {}", w.target_name);
}
