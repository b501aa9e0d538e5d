//! `panelshield robot fk|ik|plan`: UR3/UR3e forward and inverse kinematics,
//! and a verified plan mapped to joint waypoints or a URScript program.
//!
//! Poses are the flange (DH frame 6, `tool0`) in the controller's base
//! frame, as the UR teach pendant reports them: `x,y,z` in metres and the
//! rotation vector `rx,ry,rz` in radians. `--tcp` gives a tool offset in
//! the flange frame (the same six-vector form); the pose is then the TCP's.

use panelshield_ir::text::escape;
use panelshield_robot::{
    Arm, ArmModel, IkError, Joints, Layout, Pose, RobotPlan, Six, SixError, Speeds, Tcp, check_six,
    pose_from_vector, pose_to_vector,
};
use serde_json::json;

use panelshield_repair::shield::{Tag, Violation};

use super::{CliError, Format, FormatArg, Loaded, PlanInput, Status, print_json};

/// UR3/UR3e kinematics commands.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Debug, clap::Subcommand)]
enum Cmd {
    /// Forward kinematics: the flange (or TCP) pose for six joint angles.
    Fk {
        /// Robot model: ur3 or ur3e.
        #[arg(long)]
        model: String,
        /// Joint angles q1,…,q6 in radians, base first.
        #[arg(long, allow_hyphen_values = true)]
        joints: String,
        /// Tool offset x,y,z,rx,ry,rz in the flange frame (metres, radians).
        #[arg(long, allow_hyphen_values = true)]
        tcp: Option<String>,
    },
    /// Inverse kinematics: every joint solution for a flange (or TCP) pose.
    Ik {
        /// Robot model: ur3 or ur3e.
        #[arg(long)]
        model: String,
        /// Target pose x,y,z,rx,ry,rz in the base frame (metres, rotation
        /// vector in radians).
        #[arg(long, allow_hyphen_values = true)]
        pose: String,
        /// Current joints q1,…,q6: the nearest solution is selected, and at
        /// a wrist singularity q6 is kept. Default: all zeros.
        #[arg(long, allow_hyphen_values = true)]
        seed: Option<String>,
        /// Tool offset x,y,z,rx,ry,rz in the flange frame (metres, radians).
        #[arg(long, allow_hyphen_values = true)]
        tcp: Option<String>,
    },
    /// Map a plan to joint waypoints on the panel's `[layout]` and verify
    /// it with the whole rule base and the robot stage: exit 0 only when
    /// every step is reachable and the plan is safe (exit 1 with the
    /// violations otherwise). Prints the waypoints (`--format json` for
    /// JSON), or with `--format urscript` a URScript program for the UR
    /// controller — only ever for a verified plan.
    Plan {
        /// The panel (with a `[layout]` section), the plan, the initial
        /// snapshot; selector and knob turns start from the positions the
        /// symbolic run gives.
        #[command(flatten)]
        input: PlanInput,
        /// Robot model: ur3 or ur3e.
        #[arg(long, default_value = "ur3")]
        model: String,
    },
}

/// Parse exactly six comma-separated numbers and check them
/// ([`check_six`]: finite, within the kind's range); the error names the
/// option and the value.
fn six(option: &str, text: &str, kind: Six) -> Result<[f64; 6], CliError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 6 {
        return Err(CliError::new(format!(
            "--{option} needs 6 comma-separated numbers, got {} (`{}`)",
            parts.len(),
            escape(text)
        )));
    }
    let mut out = [0.0; 6];
    for (i, (slot, part)) in out.iter_mut().zip(&parts).enumerate() {
        let v: f64 = part.parse().map_err(|_| {
            CliError::new(format!(
                "--{option}: value {} (`{}`) is not a number",
                i + 1,
                escape(part)
            ))
        })?;
        *slot = v;
    }
    // The rule is the robot crate's; the message quotes the value as typed.
    check_six(&out, kind).map_err(|e| {
        let typed = |index: usize| parts.get(index - 1).copied().unwrap_or("");
        CliError::new(match e {
            SixError::NotFinite { index, .. } => {
                format!("--{option}: value {index} (`{}`) is not finite", typed(index))
            }
            SixError::OutOfRange {
                index, limit, unit, ..
            } => format!(
                "--{option}: value {index} (`{}`) is out of range: at most {limit} {unit} in magnitude",
                typed(index)
            ),
            other => format!("--{option}: {other}"),
        })
    })?;
    Ok(out)
}

/// `--model`, with the argument named in the error.
pub fn parse_model(model: &str) -> Result<ArmModel, CliError> {
    model
        .parse()
        .map_err(|e| CliError::new(format!("--model: {e}")))
}

fn arm(model: &str, tcp: Option<&String>) -> Result<Arm, CliError> {
    let model = parse_model(model)?;
    let mut arm = Arm::new(model);
    if let Some(t) = tcp {
        arm = arm.with_tcp(Tcp::from_vector(&six("tcp", t, Six::Pose)?)?);
    }
    Ok(arm)
}

fn pose_json(p: &Pose) -> serde_json::Value {
    let v = pose_to_vector(p);
    let m = p.to_homogeneous();
    let rows: Vec<Vec<f64>> = (0..4)
        .map(|i| (0..4).map(|j| m[(i, j)]).collect())
        .collect();
    json!({
        "position": [v[0], v[1], v[2]],
        "rotation_vector": [v[3], v[4], v[5]],
        "matrix": rows,
    })
}

fn fmt_joints(q: &Joints) -> String {
    let parts: Vec<String> = q.iter().map(|x| format!("{x:.9}")).collect();
    parts.join(", ")
}

/// Run `robot ...`.
pub fn run(args: &Args, format: FormatArg) -> Result<Status, CliError> {
    match &args.cmd {
        Cmd::Plan { input, model } => robot_plan(input, model, format),
        Cmd::Fk { model, joints, tcp } => {
            let format = format.text()?;
            let arm = arm(model, tcp.as_ref())?;
            let q = six("joints", joints, Six::Joints)?;
            let pose = arm
                .fk_checked(&q)
                .map_err(|e| CliError::new(format!("--joints/--tcp: {e}")))?;
            match format {
                Format::Json => print_json(&pose_json(&pose)),
                Format::Human => {
                    let v = pose_to_vector(&pose);
                    let what = if arm.tcp().is_identity() {
                        "flange"
                    } else {
                        "TCP"
                    };
                    let name = arm.model().map_or("arm", ArmModel::name);
                    outln!("{name} {what} pose in the base frame:");
                    outln!(
                        "  position        [{:.9}, {:.9}, {:.9}] m",
                        v[0],
                        v[1],
                        v[2]
                    );
                    outln!(
                        "  rotation vector [{:.9}, {:.9}, {:.9}] rad",
                        v[3],
                        v[4],
                        v[5]
                    );
                    let m = pose.to_homogeneous();
                    for i in 0..4 {
                        outln!(
                            "  | {:>12.9} {:>12.9} {:>12.9} {:>12.9} |",
                            m[(i, 0)],
                            m[(i, 1)],
                            m[(i, 2)],
                            m[(i, 3)]
                        );
                    }
                }
            }
            Ok(Status::Ok)
        }
        Cmd::Ik {
            model,
            pose,
            seed,
            tcp,
        } => {
            let format = format.text()?;
            let arm = arm(model, tcp.as_ref())?;
            let target = pose_from_vector(&six("pose", pose, Six::Pose)?);
            let seed = match seed {
                Some(s) => six("seed", s, Six::Joints)?,
                None => [0.0; 6],
            };
            match arm.ik(&target, &seed) {
                Ok(sols) => {
                    match format {
                        Format::Json => print_json(&json!({
                            "solutions": sols.iter().map(|s| s.joints).collect::<Vec<_>>(),
                            "selected": sols.selected().joints,
                            "singularities": sols.iter().map(|s| s.singular).collect::<Vec<_>>(),
                            "errors": sols.iter().map(|s| s.error).collect::<Vec<_>>(),
                            "out_of_limits": sols.out_of_limits(),
                        })),
                        Format::Human => {
                            outln!(
                                "{} solution(s), nearest to the seed first (radians):",
                                sols.len()
                            );
                            for (i, s) in sols.iter().enumerate() {
                                let mut notes = Vec::new();
                                if i == 0 {
                                    notes.push("selected".to_owned());
                                }
                                if s.singular.shoulder {
                                    notes.push("shoulder singular".to_owned());
                                }
                                if s.singular.elbow {
                                    notes.push("elbow singular".to_owned());
                                }
                                if s.singular.wrist {
                                    notes.push("wrist singular, q6 from the seed".to_owned());
                                }
                                let notes = if notes.is_empty() {
                                    String::new()
                                } else {
                                    format!("  ({})", notes.join("; "))
                                };
                                outln!("  {}. [{}]{notes}", i + 1, fmt_joints(&s.joints));
                            }
                            if sols.out_of_limits() > 0 {
                                outln!(
                                    "  {} branch(es) outside the joint limits",
                                    sols.out_of_limits()
                                );
                            }
                        }
                    }
                    Ok(Status::Ok)
                }
                Err(IkError::Unreachable { reason }) => {
                    match format {
                        Format::Json => print_json(&json!({
                            "solutions": [],
                            "selected": null,
                            "unreachable": reason.to_string(),
                        })),
                        Format::Human => outln!("unreachable: {reason}"),
                    }
                    Ok(Status::Findings)
                }
                Err(e) => Err(CliError::new(e.to_string())),
            }
        }
    }
}

/// `robot plan`.
fn robot_plan(input: &PlanInput, model: &str, format: FormatArg) -> Result<Status, CliError> {
    let model = parse_model(model)?;
    let Loaded {
        panel,
        plan,
        state_name,
        s0,
        ambiguous,
    } = input.load()?;
    let plan_arg = &input.plan;
    // The layout must load: without it there is nothing to map.
    Layout::from_panel(&panel).map_err(|d| CliError::new(d.to_string()))?;
    // The whole rule base and the reach stage in one call: the report
    // carries the robot stage's mapping (IK solved once), and a program
    // for the controller only ever comes from the verified plan it hands
    // out; waypoints of an unsafe plan are shown for inspection.
    let mut shield = super::verify::shield_of(panel.clone(), model)?;
    let checked = shield
        .check_from(&s0, &ambiguous, &plan)
        .map_err(|e| CliError::new(format!("{plan_arg}: {e}")))?;
    let report = checked.report();
    let mapping = report
        .reach
        .as_ref()
        .ok_or_else(|| CliError::new("the shield did not run the robot stage"))?;
    let reachable = mapping.violations.is_empty();
    // The reach violations are the mapping's (printed with their targets).
    let rules: Vec<&Violation> = report
        .violations
        .iter()
        .filter(|v| v.tag != Tag::Reach)
        .collect();
    let status = if report.safe {
        Status::Ok
    } else {
        Status::Findings
    };
    if format == FormatArg::Urscript
        && let Some(script) = checked
            .verified()
            .and_then(|v| v.to_urscript(&Speeds::default()))
    {
        out!("{script}");
        return Ok(status);
    }
    if format == FormatArg::Json {
        let violations: Vec<serde_json::Value> = mapping
            .violations
            .iter()
            .map(|v| {
                json!({
                    "tag": v.tag(),
                    "index": v.index,
                    "step": v.step,
                    "target": v.target,
                    "along": v.along,
                    "cause": v.cause,
                    "message": v.to_string(),
                })
            })
            .collect();
        print_json(&json!({
            "panel": panel.name(),
            "model": model.name(),
            "state": state_name, "state_note": state_name.note,
            "ambiguous": ambiguous,
            "safe": report.safe,
            "reachable": reachable,
            "violations": violations,
            "rule_violations": rules,
            "plan": mapping.plan,
        }));
        return Ok(status);
    }
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "panel {} on a {} — initial state from {state_name}",
        panel.name(),
        model.name()
    );
    for a in &ambiguous {
        let _ = writeln!(out, "  ! {a}");
    }
    if reachable {
        out.push_str(&plan_text(&mapping.plan));
        let _ = writeln!(
            out,
            "reachable: {} step(s), {} waypoint(s)",
            mapping.plan.steps.len(),
            mapping.plan.waypoints.len()
        );
    } else {
        for v in &mapping.violations {
            let _ = writeln!(out, "{v}");
        }
        let _ = writeln!(
            out,
            "unreachable: {} violation(s) tagged `reach`",
            mapping.violations.len()
        );
    }
    for v in &rules {
        let at = if v.idx == 0 {
            "initial state".to_string()
        } else {
            format!("step {}", v.idx)
        };
        let _ = writeln!(
            out,
            "[{}:{}] {at}: {}",
            v.tag.as_str(),
            v.rule,
            v.cause.sentence
        );
    }
    if report.safe {
        let _ = writeln!(
            out,
            "verified: every LTL rule holds{}, every target is reachable",
            if shield.checks_fsm() {
                ", every transition is legal for the safety automaton"
            } else {
                " (the panel has no safety automaton)"
            }
        );
    } else if !rules.is_empty() {
        let _ = writeln!(
            out,
            "not safe: {} rule violation(s); `panelshield verify` gives the counterexample and its edit",
            rules.len()
        );
    }
    if format == FormatArg::Urscript {
        // Standard output is the program or nothing, so that
        // `robot plan --format urscript > prog.script` never leaves a file
        // that is not a program; the report goes to standard error.
        let _ = writeln!(out, "no URScript program: the plan is not verified safe");
        eprint!("{out}");
    } else {
        out!("{out}");
    }
    Ok(status)
}

/// The waypoints as text, by step.
fn plan_text(plan: &RobotPlan) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let deg = |q: &Joints| -> String {
        q.iter()
            .map(|x| format!("{:8.2}", x.to_degrees()))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(out, "home       joints (deg) [{}]", deg(&plan.home));
    for (s, waypoints) in plan.by_step() {
        let _ = writeln!(out, "η{}  {}", s.index, s.step);
        if let Some(t) = s.dwell {
            let _ = writeln!(out, "    wait {t} s, no motion");
        }
        if let Some(n) = &s.note {
            let _ = writeln!(out, "    no motion: {n}");
        }
        for w in waypoints {
            let p = w.pose;
            let _ = writeln!(
                out,
                "    {:<8} {} joints (deg) [{}]  TCP [{:.4}, {:.4}, {:.4}] m{}",
                w.target_name,
                w.motion.name(),
                deg(&w.joints),
                p[0],
                p[1],
                p[2],
                if w.contact { "  (contact)" } else { "" }
            );
        }
    }
    out
}
