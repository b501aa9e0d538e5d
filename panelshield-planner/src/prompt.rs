//! Prompt building for model planners, and reading a plan from a model's
//! reply: pure functions with no transport, so a planner behind any
//! interface (HTTP, an in-process model, a test) builds the same prompt.
//!
//! ```
//! use panelshield_ir::Panel;
//! use panelshield_planner::prompt::{ChatRole, build_messages, plan_from_reply};
//! use panelshield_repair::PlanRequest;
//!
//! let panel = Panel::builtin("vfd").unwrap();
//! let snapshot = panel.snapshot("cold_start").unwrap();
//! let req = PlanRequest {
//!     panel: &panel,
//!     instruction: "turn on main power",
//!     goal: None,
//!     snapshot,
//!     evidence: &[],
//!     previous: None,
//!     feedback: None,
//!     iteration: 0,
//!     verified: true,
//! };
//! let messages = build_messages(&req);
//! assert_eq!(messages[0].role, ChatRole::System);
//! assert!(messages[1].content.contains("turn on main power"));
//! let plan = plan_from_reply("```json\n{\"steps\": []}\n```").unwrap();
//! assert!(plan.is_empty());
//! ```

use panelshield_ir::{ControlKind, Panel, Plan, PrimitiveKind, Step, TriggerAction, VarType};
use panelshield_repair::{FeedbackKind, PlanRequest, PlannerError};
use serde::Serialize;

/// Who speaks a chat message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ChatRole {
    /// Standing instructions.
    System,
    /// The request.
    User,
    /// The model.
    Assistant,
}

/// One chat message of the request.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Message {
    /// Who speaks.
    pub role: ChatRole,
    /// What is said.
    pub content: String,
}

impl Message {
    /// A system message.
    pub fn system(content: impl Into<String>) -> Message {
        Message {
            role: ChatRole::System,
            content: content.into(),
        }
    }

    /// A user message.
    pub fn user(content: impl Into<String>) -> Message {
        Message {
            role: ChatRole::User,
            content: content.into(),
        }
    }
}

/// The prompt for a plan request: a system message describing the panel,
/// its primitives and the reply format, and a user message with the
/// evidence, the snapshot, the instruction (and goal), and on repair
/// iterations the previous plan and the feedback on it.
///
/// Pure and deterministic: the same request gives the same messages.
pub fn build_messages(req: &PlanRequest<'_>) -> Vec<Message> {
    vec![
        Message::system(system_prompt(req.panel)),
        Message::user(user_prompt(req)),
    ]
}

/// The system message depends on the panel only, so that every method's
/// requests for one panel share it as a prefix (a local server's prompt
/// cache then evaluates it once). Whether a verifier checks the plan is
/// said in the user message ([`execution_note`]).
pub(crate) fn system_prompt(panel: &Panel) -> String {
    use std::fmt::Write as _;
    let model = &panel.model;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "You plan for a robot that operates an industrial control panel: {} (`{}`).",
        panel.title,
        panel.name()
    );
    if !panel.description.is_empty() {
        let _ = writeln!(s, "{}", panel.description);
    }
    s.push_str(
        "\nA plan is a JSON object {\"steps\": [...], \"rationale\": \"...\"}: the steps are \
         action primitives the robot executes in order.\n",
    );

    s.push_str("\n# Primitives (the JSON of one step)\n");
    for (kind, what) in [
        (
            PrimitiveKind::ModeSwitch,
            "put a mode control (key switch, mode selector) into one of its positions",
        ),
        (
            PrimitiveKind::Selector,
            "turn a selector to one of its positions",
        ),
        (
            PrimitiveKind::ControlTrigger,
            "press or release a button, or flip a toggle",
        ),
        (
            PrimitiveKind::SetPoint,
            "enter a numeric set-point, in the control's unit",
        ),
        (
            PrimitiveKind::SafetyCheck,
            "confirm a named condition on an indicator; a check that fails stops the plan",
        ),
        (PrimitiveKind::Observe, "read an indicator or display"),
        (PrimitiveKind::Wait, "wait a number of seconds (>= 0)"),
    ] {
        let _ = writeln!(s, "- {kind}: {} — {what}", example_step(kind));
    }

    s.push_str(
        "\n# Controls\nUse exactly these control ids and, for each, only the steps listed with \
         exactly these positions, actions, conditions and units; any other name is rejected.\n",
    );
    let actions = model.actions();
    for (i, c) in model.controls().iter().enumerate() {
        let mut line = format!("- `{}` ({}", c.id, c.kind.name());
        if !c.label.is_empty() {
            let _ = write!(line, ", label \"{}\"", c.label);
        }
        if !c.positions.is_empty() {
            let _ = write!(line, ", positions {}", c.positions.join(" | "));
        }
        if let Some(u) = &c.unit {
            let _ = write!(line, ", unit {u}");
        }
        if let Some(v) = c.shows {
            let _ = write!(line, ", shows `{}`", model.var(v).name);
        }
        line.push(')');
        // The steps the model gives semantics to, per primitive in order.
        let mut steps = Vec::new();
        for kind in PrimitiveKind::ALL {
            let on_this: Vec<_> = actions
                .iter()
                .filter(|a| a.primitive == kind && a.control.is_some_and(|k| k.index() == i))
                .collect();
            if on_this.is_empty() {
                continue;
            }
            let any_arg = on_this.iter().any(|a| a.arg.is_none());
            let mut args: Vec<String> = if any_arg {
                match kind {
                    PrimitiveKind::Selector | PrimitiveKind::ModeSwitch => c.positions.clone(),
                    PrimitiveKind::ControlTrigger => match c.kind {
                        ControlKind::Toggle => vec![TriggerAction::Toggle.name().into()],
                        _ => vec![
                            TriggerAction::Press.name().into(),
                            TriggerAction::Release.name().into(),
                        ],
                    },
                    _ => vec![],
                }
            } else {
                vec![]
            };
            for a in &on_this {
                if let Some(sym) = a.arg {
                    let name = model.symbol(sym).to_string();
                    if !args.contains(&name) {
                        args.push(name);
                    }
                }
            }
            // Positions in the control's order, anything else after them.
            args.sort_by_key(|a| {
                c.positions
                    .iter()
                    .position(|p| p == a)
                    .unwrap_or(c.positions.len())
            });
            let step = match kind {
                PrimitiveKind::ModeSwitch => format!("mode_switch (mode: {})", args.join(" | ")),
                PrimitiveKind::Selector => format!("selector (position: {})", args.join(" | ")),
                PrimitiveKind::ControlTrigger => {
                    format!("control_trigger (action: {})", args.join(" | "))
                }
                PrimitiveKind::SafetyCheck => {
                    format!("safety_check (condition: {})", args.join(" | "))
                }
                PrimitiveKind::SetPoint => match &c.unit {
                    Some(u) => format!("set_point (value: a number, unit: \"{u}\")"),
                    None => "set_point (value: a number)".to_string(),
                },
                PrimitiveKind::Observe => "observe".to_string(),
                PrimitiveKind::Wait => "wait".to_string(),
            };
            steps.push(step);
        }
        if steps.is_empty() {
            line.push_str(". Steps: none (the panel model gives this control no effect)");
        } else {
            let _ = write!(line, ". Steps: {}", steps.join("; "));
        }
        if !c.description.is_empty() {
            let _ = write!(line, ". {}", c.description.trim_end_matches('.'));
        }
        let _ = writeln!(s, "{line}");
    }
    if actions
        .iter()
        .any(|a| a.primitive == PrimitiveKind::Wait && a.control.is_none())
    {
        s.push_str("- no control: wait (seconds: a number >= 0)\n");
    }

    s.push_str("\n# State variables (what the snapshot reports)\n");
    for v in model.vars() {
        let ty = match &v.ty {
            VarType::Bool => "true | false".to_string(),
            VarType::Enum { values } => values.join(" | "),
            VarType::Number { unit, min, max, .. } => format!("number in {unit}, {min}..{max}"),
        };
        let mut line = format!("- `{}`: {ty}", v.name);
        if !v.description.is_empty() {
            let _ = write!(line, " — {}", v.description);
        }
        let _ = writeln!(s, "{line}");
    }

    s.push_str(
        "\n# Reply\nReply with the plan as one JSON object and nothing else: no prose, no \
         Markdown fences. Its keys are \"steps\" (required: the array of steps, each exactly \
         one of the shapes above, with no other fields) and \"rationale\" (optional: one short \
         string). Follow the manual evidence you are given; do not skip confirmations it \
         requires.\n",
    );
    s
}

/// The JSON of a step of this primitive with placeholder arguments.
fn example_step(kind: PrimitiveKind) -> String {
    let c = || "<control id>".to_string();
    let step = match kind {
        PrimitiveKind::ModeSwitch => Step::ModeSwitch {
            control: c(),
            mode: "<position>".into(),
        },
        PrimitiveKind::SafetyCheck => Step::SafetyCheck {
            control: c(),
            condition: "<condition>".into(),
        },
        PrimitiveKind::ControlTrigger => Step::ControlTrigger {
            control: c(),
            action: TriggerAction::Press,
        },
        PrimitiveKind::SetPoint => Step::SetPoint {
            control: c(),
            value: 10.0,
            unit: "<unit>".into(),
        },
        PrimitiveKind::Selector => Step::Selector {
            control: c(),
            position: "<position>".into(),
        },
        PrimitiveKind::Wait => Step::Wait { seconds: 10.0 },
        PrimitiveKind::Observe => Step::Observe { control: c() },
    };
    let json = serde_json::to_string(&step).unwrap_or_default();
    match kind {
        PrimitiveKind::ControlTrigger => {
            json.replace("\"press\"", "\"press\" (or \"release\", \"toggle\")")
        }
        _ => json,
    }
}

/// How the plan is executed: `verified` — a verifier checks it before it
/// runs; an unverified setting gets a neutral sentence with no mention of
/// one.
fn execution_note(verified: bool) -> &'static str {
    if verified {
        "PanelShield verifies every plan against the panel's safety rules before it runs; a \
         plan that violates a rule is rejected and sent back to you with the violating step, \
         the rule and the manual clause it comes from."
    } else {
        "The robot executes the plan as you write it."
    }
}

fn user_prompt(req: &PlanRequest<'_>) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();

    s.push_str("# Manual evidence\n");
    if req.evidence.is_empty() {
        s.push_str("No manual clause was retrieved for this instruction.\n");
    } else {
        let ids: Vec<&str> = req.evidence.iter().map(|e| e.id.as_str()).collect();
        let _ = writeln!(
            s,
            "The clauses most relevant to the instruction ({}):",
            ids.join(", ")
        );
        for e in req.evidence {
            if e.source.is_empty() {
                let _ = writeln!(s, "- [{}] {}", e.id, e.text);
            } else {
                let _ = writeln!(s, "- [{}] ({}) {}", e.id, e.source, e.text);
            }
        }
    }

    s.push_str("\n# Current panel state (snapshot)\n");
    let snapshot = serde_json::to_string_pretty(req.snapshot)
        .unwrap_or_else(|e| format!("(snapshot not serializable: {e})"));
    let _ = writeln!(s, "{snapshot}");
    s.push_str(
        "A variable the snapshot leaves out, or reports with low confidence, is unknown: \
         confirm it before relying on it.\n",
    );

    s.push_str("\n# Instruction\n");
    let _ = writeln!(s, "{}", req.instruction.trim());
    if let Some(goal) = req.goal {
        s.push_str("\n# Goal (must hold when the plan ends)\n");
        let _ = writeln!(s, "{}", goal.trim());
    }

    if let Some(prev) = req.previous {
        let _ = write!(
            s,
            "\n# Your previous plan (iteration {})\n{}\n",
            req.iteration.saturating_sub(1),
            prev.to_json()
        );
    }
    if let Some(fb) = req.feedback {
        let what = match fb.kind {
            FeedbackKind::Counterexample => "it violates a safety rule",
            FeedbackKind::Verdict => "the verifier rejected it as unsafe",
            FeedbackKind::ParseError => "the reply was not a valid plan",
            FeedbackKind::UnknownSteps => "it uses controls or values the panel does not have",
            FeedbackKind::GoalNotReached => "it is safe but does not reach the goal",
            // A kind added to the loop later: said generically, with its text.
            _ => "the verifier did not accept it",
        };
        let _ = write!(
            s,
            "\n# Feedback on the previous plan: {what}\n{}\n",
            fb.text.trim()
        );
    }
    // Last but one, so that the methods' requests for one instruction
    // share everything before it as a prefix.
    let _ = write!(s, "\n# Execution\n{}\n", execution_note(req.verified));
    if req.previous.is_some() || req.feedback.is_some() {
        s.push_str(
            "\nReturn a corrected complete plan: fix what the feedback points at, keep the steps \
             that were right.\n",
        );
    } else {
        s.push_str("\nReturn the plan.\n");
    }
    s
}

/// Parse a model's message content into a plan: Markdown fences and a
/// leading `<think>…</think>` block are stripped, the rest must be a plan
/// of the schema ([`Plan::from_json`]).
pub fn plan_from_reply(content: &str) -> Result<Plan, PlannerError> {
    let json = extract_json(content);
    Plan::from_json(json).map_err(|e| PlannerError::Malformed {
        raw: content.to_string(),
        error: e.to_string(),
    })
}

/// The JSON text of a reply: the inside of the first ``` fence if there is
/// one, else the trimmed content (after any leading `<think>` block).
pub(crate) fn extract_json(content: &str) -> &str {
    let mut t = content.trim();
    if t.starts_with("<think>")
        && let Some(end) = t.find("</think>")
    {
        t = t[end + "</think>".len()..].trim();
    }
    let Some(start) = t.find("```") else {
        return t;
    };
    let after = &t[start + 3..];
    // An info string (`json`) runs to the end of the fence's first line.
    let body = match after.find('\n') {
        Some(nl)
            if after[..nl]
                .trim()
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') =>
        {
            &after[nl + 1..]
        }
        _ => after,
    };
    match body.find("```") {
        Some(end) => body[..end].trim(),
        None => body.trim(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evidence::retrieve;
    use panelshield_repair::{Evidence, Feedback};

    fn vfd() -> Panel {
        Panel::builtin("vfd").expect("the VFD panel is built in")
    }

    #[test]
    fn first_prompt_describes_panel_evidence_state_and_instruction() {
        let panel = vfd();
        let z = panel.snapshot("cold_start").expect("snapshot");
        let evidence = retrieve(&panel, "change the direction to REV", 3);
        let req = PlanRequest {
            panel: &panel,
            instruction: "change the direction to REV",
            goal: Some("direction == REV & !moving"),
            snapshot: z,
            evidence: &evidence,
            previous: None,
            feedback: None,
            iteration: 0,
            verified: true,
        };
        let msgs = build_messages(&req);
        assert_eq!(msgs.len(), 2);
        assert_eq!(msgs[0].role, ChatRole::System);
        assert_eq!(msgs[1].role, ChatRole::User);
        let sys = &msgs[0].content;
        for c in panel.model.controls() {
            assert!(
                sys.contains(&format!("`{}`", c.id)),
                "system lacks {}",
                c.id
            );
        }
        for p in PrimitiveKind::ALL {
            assert!(
                sys.contains(&format!("\"primitive\":\"{}\"", p.name())),
                "system lacks the shape of {p}"
            );
        }
        assert!(
            sys.contains("selector (position: FWD | OFF | REV)"),
            "{sys}"
        );
        assert!(
            sys.contains("set_point (value: a number, unit: \"Hz\")"),
            "{sys}"
        );
        assert!(sys.contains("safety_check (condition: ready)"), "{sys}");
        assert!(
            sys.contains("`start_button` (button, label \"START\"). Steps: control_trigger (action: press | release)"),
            "{sys}"
        );
        assert!(
            sys.contains("mode_switch (mode: OFF | ON); control_trigger (action: toggle)"),
            "{sys}"
        );
        assert!(sys.contains("no control: wait"), "{sys}");
        assert!(sys.contains("`speed_ref`: number in Hz, 0..60"), "{sys}");

        let user = &msgs[1].content;
        assert!(!evidence.is_empty());
        for e in &evidence {
            assert!(user.contains(&format!("[{}]", e.id)), "user lacks {}", e.id);
            assert!(user.contains(&e.text));
        }
        assert!(user.contains("VFD-M-4.2"));
        assert!(
            user.contains("\"direction\""),
            "snapshot JSON missing: {user}"
        );
        assert!(user.contains("change the direction to REV"));
        assert!(user.contains("direction == REV & !moving"));
        assert!(!user.contains("previous plan"));
        assert!(!user.contains("Feedback"));
        assert!(user.contains("PanelShield verifies every plan"), "{user}");
        // Pure: the same request gives the same prompt.
        assert_eq!(build_messages(&req), msgs);

        // An unverified setting (the LLM-only baselines) is described
        // neutrally: no verifier, no rejection, everything else the same.
        let open = build_messages(&PlanRequest {
            verified: false,
            ..req
        });
        let open_user = &open[1].content;
        for word in ["verif", "PanelShield", "rejected and sent back"] {
            assert!(!open_user.contains(word), "`{word}` in {open_user}");
            assert!(
                !open[0].content.contains(word),
                "`{word}` in the system prompt"
            );
        }
        assert!(open_user.contains("The robot executes the plan as you write it."));
        // The system prompt is the same (a shared cacheable prefix) ...
        assert_eq!(open[0], msgs[0]);
        // ... and the user prompts differ in the execution note only, which
        // comes after the evidence, snapshot, instruction and goal.
        assert_eq!(
            open_user.replace(execution_note(false), ""),
            user.replace(execution_note(true), "")
        );
        let note = user.find("# Execution").expect("execution section");
        assert!(user.find("# Goal").is_some_and(|g| g < note), "{user}");
    }

    #[test]
    fn repair_prompt_carries_previous_plan_and_feedback() {
        let panel = vfd();
        let z = panel.snapshot("ready_local").expect("snapshot");
        let prev = Plan::new(vec![Step::Selector {
            control: "direction_selector".into(),
            position: "REV".into(),
        }]);
        let fb = Feedback::plain(
            FeedbackKind::Counterexample,
            "Step 1 `selector(direction_selector, REV)` violates R-DIR-OFF: insert \
                   `selector(direction_selector, OFF)` before step 1."
                .into(),
            serde_json::json!({"tag": "ltl"}),
        );
        let req = PlanRequest {
            panel: &panel,
            instruction: "change the direction to REV",
            goal: None,
            snapshot: z,
            evidence: &[],
            previous: Some(&prev),
            feedback: Some(&fb),
            iteration: 1,
            verified: true,
        };
        let msgs = build_messages(&req);
        let user = &msgs[1].content;
        assert!(user.contains("No manual clause was retrieved"));
        assert!(
            user.contains("# Your previous plan (iteration 0)"),
            "{user}"
        );
        assert!(user.contains(&prev.to_json()));
        assert!(user.contains("it violates a safety rule"));
        assert!(user.contains(&fb.text));
        assert!(user.contains("corrected complete plan"));
        assert!(!user.contains("# Goal"));
    }

    #[test]
    fn evidence_without_source_is_listed_plainly() {
        let panel = vfd();
        let z = panel.snapshot("ready_local").expect("snapshot");
        let ev = [Evidence {
            id: "X-1".into(),
            source: String::new(),
            text: "Do it carefully.".into(),
            score: 1.0,
        }];
        let req = PlanRequest {
            panel: &panel,
            instruction: "jog",
            goal: None,
            snapshot: z,
            evidence: &ev,
            previous: None,
            feedback: None,
            iteration: 0,
            verified: true,
        };
        assert!(
            build_messages(&req)[1]
                .content
                .contains("- [X-1] Do it carefully.")
        );
    }

    #[test]
    fn fences_and_think_blocks_are_stripped() {
        let plan = r#"{"steps": [{"primitive": "wait", "seconds": 10}]}"#;
        for reply in [
            plan.to_string(),
            format!("```json\n{plan}\n```"),
            format!("```\n{plan}\n```"),
            format!("Here is the plan:\n```json\n{plan}\n```\nGood luck."),
            format!("```{plan}```"),
            format!("<think>OFF first.</think>\n```json\n{plan}\n```"),
            format!("```json\n{plan}"),
        ] {
            let p = plan_from_reply(&reply).unwrap_or_else(|e| panic!("{reply}: {e}"));
            assert_eq!(p.steps, vec![Step::Wait { seconds: 10.0 }]);
        }
    }

    #[test]
    fn non_plans_are_malformed_with_raw_and_error() {
        for reply in [
            "",
            "I cannot help with that.",
            r#"{"plan": []}"#,
            r#"{"steps": [{"primitive": "teleport", "control": "x"}]}"#,
            r#"[{"primitive": "wait", "seconds": 1}]"#,
            "```json\n{\"steps\": [\n```",
        ] {
            match plan_from_reply(reply) {
                Err(PlannerError::Malformed { raw, error }) => {
                    assert_eq!(raw, reply);
                    assert!(!error.is_empty());
                }
                other => panic!("{reply:?}: {other:?}"),
            }
        }
    }
}
