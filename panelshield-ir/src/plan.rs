//! Plans: sequences of parameterized action primitives η = (u, θ).
//!
//! The JSON form is what a planner (an LLM) writes; [`plan_json_schema`]
//! gives the JSON Schema so a model can be asked for structured output.

use std::fmt;

#[cfg(feature = "schemars")]
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The primitive set U.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum PrimitiveKind {
    /// Put a mode control into a target mode.
    ModeSwitch,
    /// Confirm a named condition by reading indicators.
    SafetyCheck,
    /// Press or release a button, flip a toggle.
    ControlTrigger,
    /// Enter a numeric parameter with its unit.
    SetPoint,
    /// Turn a selector to a named position.
    Selector,
    /// Wait for a duration.
    Wait,
    /// Read an indicator or display.
    Observe,
}

impl PrimitiveKind {
    /// Every primitive, in declaration order.
    pub const ALL: [PrimitiveKind; 7] = [
        PrimitiveKind::ModeSwitch,
        PrimitiveKind::SafetyCheck,
        PrimitiveKind::ControlTrigger,
        PrimitiveKind::SetPoint,
        PrimitiveKind::Selector,
        PrimitiveKind::Wait,
        PrimitiveKind::Observe,
    ];

    /// The snake_case name used in JSON, specs and atoms (`prim == selector`).
    pub fn name(self) -> &'static str {
        match self {
            PrimitiveKind::ModeSwitch => "mode_switch",
            PrimitiveKind::SafetyCheck => "safety_check",
            PrimitiveKind::ControlTrigger => "control_trigger",
            PrimitiveKind::SetPoint => "set_point",
            PrimitiveKind::Selector => "selector",
            PrimitiveKind::Wait => "wait",
            PrimitiveKind::Observe => "observe",
        }
    }

    /// Parse a snake_case primitive name.
    pub fn from_name(s: &str) -> Option<PrimitiveKind> {
        PrimitiveKind::ALL.into_iter().find(|p| p.name() == s)
    }
}

impl fmt::Display for PrimitiveKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What a `control_trigger` does to its control.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum TriggerAction {
    /// Press (and hold) a button.
    Press,
    /// Release a held button.
    Release,
    /// Flip a toggle to its other position.
    Toggle,
}

impl TriggerAction {
    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            TriggerAction::Press => "press",
            TriggerAction::Release => "release",
            TriggerAction::Toggle => "toggle",
        }
    }
}

/// One plan step η = (u, θ): a primitive, the control it acts on and its
/// parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(JsonSchema))]
#[serde(tag = "primitive", rename_all = "snake_case", deny_unknown_fields)]
pub enum Step {
    /// Switch a mode control (key switch, mode selector) to a target mode.
    ModeSwitch {
        /// The control id.
        control: String,
        /// The target mode (a position of the control).
        mode: String,
    },
    /// Confirm a named condition by reading the given indicator.
    SafetyCheck {
        /// The indicator or display read.
        control: String,
        /// The condition confirmed (a check name the panel defines).
        condition: String,
    },
    /// Press / release a button or flip a toggle.
    ControlTrigger {
        /// The control id.
        control: String,
        /// What to do with it.
        action: TriggerAction,
    },
    /// Enter a numeric set-point.
    SetPoint {
        /// The knob or keypad control.
        control: String,
        /// The value.
        value: f64,
        /// The unit the value is in; must be the control's unit.
        unit: String,
    },
    /// Turn a selector to a named position.
    Selector {
        /// The control id.
        control: String,
        /// The target position.
        position: String,
    },
    /// Wait for a duration.
    Wait {
        /// Seconds to wait (finite, non-negative).
        seconds: f64,
    },
    /// Read an indicator or display.
    Observe {
        /// The indicator or display read.
        control: String,
    },
}

/// The parameter θ of a step, as one value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArgRef<'a> {
    /// A named parameter: mode, position, trigger verb or check name.
    Name(&'a str),
    /// A numeric parameter: set-point value or wait duration.
    Number(f64),
}

impl fmt::Display for ArgRef<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ArgRef::Name(s) => f.write_str(s),
            ArgRef::Number(x) => write!(f, "{x}"),
        }
    }
}

impl Step {
    /// The primitive u of this step.
    pub fn primitive(&self) -> PrimitiveKind {
        match self {
            Step::ModeSwitch { .. } => PrimitiveKind::ModeSwitch,
            Step::SafetyCheck { .. } => PrimitiveKind::SafetyCheck,
            Step::ControlTrigger { .. } => PrimitiveKind::ControlTrigger,
            Step::SetPoint { .. } => PrimitiveKind::SetPoint,
            Step::Selector { .. } => PrimitiveKind::Selector,
            Step::Wait { .. } => PrimitiveKind::Wait,
            Step::Observe { .. } => PrimitiveKind::Observe,
        }
    }

    /// The control acted on (`None` for `wait`).
    pub fn control(&self) -> Option<&str> {
        match self {
            Step::ModeSwitch { control, .. }
            | Step::SafetyCheck { control, .. }
            | Step::ControlTrigger { control, .. }
            | Step::SetPoint { control, .. }
            | Step::Selector { control, .. }
            | Step::Observe { control } => Some(control),
            Step::Wait { .. } => None,
        }
    }

    /// The step's parameter, if it has one (`observe` has none).
    pub fn arg(&self) -> Option<ArgRef<'_>> {
        match self {
            Step::ModeSwitch { mode, .. } => Some(ArgRef::Name(mode)),
            Step::SafetyCheck { condition, .. } => Some(ArgRef::Name(condition)),
            Step::ControlTrigger { action, .. } => Some(ArgRef::Name(action.name())),
            Step::SetPoint { value, .. } => Some(ArgRef::Number(*value)),
            Step::Selector { position, .. } => Some(ArgRef::Name(position)),
            Step::Wait { seconds } => Some(ArgRef::Number(*seconds)),
            Step::Observe { .. } => None,
        }
    }
}

impl fmt::Display for Step {
    /// Compact form used in diagnostics: `selector(direction_selector, REV)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Step::SetPoint {
                control,
                value,
                unit,
            } => write!(f, "set_point({control}, {value} {unit})"),
            Step::Wait { seconds } => write!(f, "wait({seconds} s)"),
            Step::Observe { control } => write!(f, "observe({control})"),
            other => {
                let c = other.control().unwrap_or("");
                match other.arg() {
                    Some(a) => write!(f, "{}({c}, {a})", other.primitive()),
                    None => write!(f, "{}({c})", other.primitive()),
                }
            }
        }
    }
}

/// A plan π = [η1, …, ηT].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// The steps, executed in order.
    pub steps: Vec<Step>,
    /// Optional free-text rationale from the planner; never interpreted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rationale: Option<String>,
}

impl Plan {
    /// A plan of the given steps.
    pub fn new(steps: Vec<Step>) -> Plan {
        Plan {
            steps,
            rationale: None,
        }
    }

    /// Number of steps T.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// `true` for the empty plan.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// Parse a plan from JSON. Syntax and shape errors carry line and column;
    /// non-finite numbers are rejected with the step index.
    pub fn from_json(text: &str) -> Result<Plan, PlanParseError> {
        let plan: Plan = serde_json::from_str(text).map_err(|e| PlanParseError {
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        for (i, step) in plan.steps.iter().enumerate() {
            let bad = match step {
                Step::SetPoint { value, .. } if !value.is_finite() => {
                    Some("set-point value is not finite")
                }
                Step::Wait { seconds } if !seconds.is_finite() || *seconds < 0.0 => {
                    Some("wait duration must be a finite number of seconds >= 0")
                }
                _ => None,
            };
            if let Some(msg) = bad {
                return Err(PlanParseError {
                    line: 0,
                    column: 0,
                    message: format!("step {}: {msg}", i + 1),
                });
            }
        }
        Ok(plan)
    }

    /// Serialize to pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}

/// A malformed plan document.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}", if *.line > 0 { format!("plan JSON, line {}, column {}: {}", .line, .column, .message) } else { format!("plan: {}", .message) })]
pub struct PlanParseError {
    /// 1-based line of the error (0 when the error is about a step's value).
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// What was wrong.
    pub message: String,
}

/// The JSON Schema of the plan format (draft 2020-12), for structured LLM
/// output (feature `schemars`).
#[cfg(feature = "schemars")]
pub fn plan_json_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(Plan)).unwrap_or(serde_json::Value::Null)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_json_shape() {
        let s = Step::Selector {
            control: "direction_selector".into(),
            position: "REV".into(),
        };
        let j = serde_json::to_string(&s).unwrap();
        assert_eq!(
            j,
            r#"{"primitive":"selector","control":"direction_selector","position":"REV"}"#
        );
        assert_eq!(s.to_string(), "selector(direction_selector, REV)");
        let back: Step = serde_json::from_str(&j).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn unknown_fields_and_primitives_are_located_errors() {
        let e = Plan::from_json("{\"steps\": [\n {\"primitive\": \"selector\", \"control\": \"x\", \"positon\": \"REV\"}]}")
            .unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("positon"), "{e}");
        let e = Plan::from_json(r#"{"steps": [{"primitive": "teleport", "control": "x"}]}"#)
            .unwrap_err();
        assert!(e.message.contains("teleport"), "{e}");
        let e =
            Plan::from_json(r#"{"steps": [{"primitive": "wait", "seconds": -1}]}"#).unwrap_err();
        assert!(e.to_string().contains("step 1"), "{e}");
    }

    #[cfg(feature = "schemars")]
    #[test]
    fn schema_names_every_primitive() {
        let schema = plan_json_schema().to_string();
        for p in PrimitiveKind::ALL {
            assert!(schema.contains(p.name()), "schema lacks {p}");
        }
    }
}
