//! Plans: sequences of parameterized action primitives η = (u, θ).
//!
//! The JSON form is what a planner (an LLM) writes; [`plan_json_schema`]
//! gives the JSON Schema so a model can be asked for structured output.

use std::fmt;

#[cfg(feature = "schemars")]
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::json::object_only;
use crate::text::escape;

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
///
/// Its JSON form is an object tagged by `primitive`; the positional form
/// serde would also accept (`["selector", "x", "FWD"]`), unknown and
/// duplicate fields are errors. Numbers are checked where the step enters
/// the model ([`Step::check_values`], called by
/// [`Model::resolve_step`](crate::Model::resolve_step)), so a step built in
/// code with a non-finite number is an error too, not only one parsed from
/// JSON.
#[derive(Clone, Debug, PartialEq, Serialize)]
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

/// The derived shape of [`Step`] (variant for variant), read through
/// [`object_only`]; `step_repr_matches_step` in the tests keeps the two in
/// step.
#[derive(Deserialize)]
#[serde(tag = "primitive", rename_all = "snake_case", deny_unknown_fields)]
enum StepRepr {
    ModeSwitch {
        control: String,
        mode: String,
    },
    SafetyCheck {
        control: String,
        condition: String,
    },
    ControlTrigger {
        control: String,
        action: TriggerAction,
    },
    SetPoint {
        control: String,
        value: f64,
        unit: String,
    },
    Selector {
        control: String,
        position: String,
    },
    Wait {
        seconds: f64,
    },
    Observe {
        control: String,
    },
}

impl From<StepRepr> for Step {
    fn from(r: StepRepr) -> Step {
        match r {
            StepRepr::ModeSwitch { control, mode } => Step::ModeSwitch { control, mode },
            StepRepr::SafetyCheck { control, condition } => {
                Step::SafetyCheck { control, condition }
            }
            StepRepr::ControlTrigger { control, action } => {
                Step::ControlTrigger { control, action }
            }
            StepRepr::SetPoint {
                control,
                value,
                unit,
            } => Step::SetPoint {
                control,
                value,
                unit,
            },
            StepRepr::Selector { control, position } => Step::Selector { control, position },
            StepRepr::Wait { seconds } => Step::Wait { seconds },
            StepRepr::Observe { control } => Step::Observe { control },
        }
    }
}

impl<'de> Deserialize<'de> for Step {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Step, D::Error> {
        object_only::<D, StepRepr>(d, "a step object {\"primitive\": ..., ...}").map(Step::from)
    }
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
    /// Names print through [`crate::text::escape`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ArgRef::Name(s) => f.write_str(&escape(s)),
            ArgRef::Number(x) => write!(f, "{x}"),
        }
    }
}

/// The longest `wait` a step may ask for, in seconds (one day): a plan
/// step is an operator's action, and every consumer of a wait (a device
/// twin's clock, a robot's timer) handles this range exactly.
pub const MAX_WAIT_S: f64 = 86_400.0;

/// The most steps a plan may have. Every consumer of a plan refuses a
/// longer one with the same error: parsing it ([`Plan::check_values`]),
/// resolving it against a model (so the shield, the repair loop and the
/// runtime executor), the CLI and the Python package. A panel task is
/// tens of steps; at this limit verifying takes a fraction of a second,
/// and an execution's record (a read, a decision and the device's ground
/// truth per step) stays within a few hundred megabytes.
pub const MAX_PLAN_STEPS: usize = 10_000;

/// The message for a plan of `steps > MAX_PLAN_STEPS` steps.
pub(crate) fn too_long(steps: usize) -> String {
    format!(
        "the plan has {steps} steps, more than MAX_PLAN_STEPS = {MAX_PLAN_STEPS}; a longer task is several plans, each verified from the state the last one left"
    )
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

    /// The step's numbers are ones the model can take: a set-point is
    /// finite, a wait is finite, `>= 0` and at most [`MAX_WAIT_S`] seconds.
    /// `Err` says what is wrong.
    pub fn check_values(&self) -> Result<(), &'static str> {
        match self {
            Step::SetPoint { value, .. } if !value.is_finite() => {
                Err("set-point value is not finite")
            }
            Step::Wait { seconds } if !seconds.is_finite() || *seconds < 0.0 => {
                Err("wait duration must be a finite number of seconds >= 0")
            }
            Step::Wait { seconds } if *seconds > MAX_WAIT_S => Err(
                "wait duration must be at most 86400 s (one day); a longer pause is several observed steps",
            ),
            _ => Ok(()),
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
    /// Names are escaped ([`crate::text::escape`]): a step's strings are
    /// input and may hold control characters.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Step::SetPoint {
                control,
                value,
                unit,
            } => write!(
                f,
                "set_point({}, {value} {})",
                escape(control),
                escape(unit)
            ),
            Step::Wait { seconds } => write!(f, "wait({seconds} s)"),
            Step::Observe { control } => write!(f, "observe({})", escape(control)),
            other => {
                let c = escape(other.control().unwrap_or(""));
                match other.arg() {
                    Some(a) => write!(f, "{}({c}, {a})", other.primitive()),
                    None => write!(f, "{}({c})", other.primitive()),
                }
            }
        }
    }
}

/// A plan π = [η1, …, ηT].
///
/// Its JSON form is an object `{"steps": [...], "rationale": "..."}`; the
/// positional form (`[[...]]`) and unknown fields are errors.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
#[cfg_attr(feature = "schemars", derive(JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// The steps, executed in order.
    pub steps: Vec<Step>,
    /// Optional free-text rationale from the planner; never interpreted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rationale: Option<String>,
}

/// The derived shape of [`Plan`], read through [`object_only`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanRepr {
    steps: Vec<Step>,
    #[serde(default)]
    rationale: Option<String>,
}

impl<'de> Deserialize<'de> for Plan {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Plan, D::Error> {
        let r: PlanRepr = object_only(d, "a plan object {\"steps\": [...]}")?;
        Ok(Plan {
            steps: r.steps,
            rationale: r.rationale,
        })
    }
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

    /// Parse a plan from JSON under the input rule of [`crate::json`]
    /// (duplicate keys, unknown fields and positional forms are errors; a
    /// leading byte order mark is ignored). Syntax and shape errors carry
    /// line and column; non-finite numbers are rejected with the step index
    /// ([`Step::check_values`]).
    pub fn from_json(text: &str) -> Result<Plan, PlanParseError> {
        let plan: Plan = crate::json::from_str(text).map_err(|e| PlanParseError {
            line: e.line(),
            column: e.column(),
            message: e.message(),
        })?;
        plan.check_values()?;
        Ok(plan)
    }

    /// A plan from an already parsed JSON value (a binding's dicts and
    /// lists), with the checks of [`Plan::from_json`]; errors have line 0.
    pub fn from_value(value: serde_json::Value) -> Result<Plan, PlanParseError> {
        let plan: Plan = serde_json::from_value(value).map_err(|e| PlanParseError {
            line: 0,
            column: 0,
            message: e.to_string(),
        })?;
        plan.check_values()?;
        Ok(plan)
    }

    /// At most [`MAX_PLAN_STEPS`] steps, and [`Step::check_values`] of
    /// every step; the first error names the 1-based step index.
    pub fn check_values(&self) -> Result<(), PlanParseError> {
        if self.steps.len() > MAX_PLAN_STEPS {
            return Err(PlanParseError {
                line: 0,
                column: 0,
                message: too_long(self.steps.len()),
            });
        }
        for (i, step) in self.steps.iter().enumerate() {
            if let Err(msg) = step.check_values() {
                return Err(PlanParseError {
                    line: 0,
                    column: 0,
                    message: format!("step {}: {msg}", i + 1),
                });
            }
        }
        Ok(())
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

    #[test]
    fn positional_forms_are_errors() {
        // A whole plan, a step, and the steps array of a plan in sequence form.
        for text in [
            r#"[[["set_point","speed_knob",10,"Hz"]]]"#,
            r#"{"steps": [["selector","direction_selector","FWD"]]}"#,
            r#"{"steps": [["wait", 5]]}"#,
        ] {
            let e = Plan::from_json(text).unwrap_err();
            assert_eq!(e.line, 1, "{e}");
            assert!(e.message.contains("invalid type: sequence"), "{text}: {e}");
        }
        let e = serde_json::from_str::<Step>(r#"["wait", 5]"#).unwrap_err();
        assert!(e.to_string().contains("expected a step object"), "{e}");
    }

    #[test]
    fn duplicate_keys_are_errors_in_plans() {
        for text in [
            r#"{"steps": [], "steps": []}"#,
            r#"{"steps": [{"primitive": "wait", "primitive": "observe", "seconds": 1}]}"#,
            r#"{"steps": [{"primitive": "wait", "seconds": 1, "seconds": 2}]}"#,
        ] {
            let e = Plan::from_json(text).unwrap_err();
            assert!(e.message.contains("duplicate key"), "{text}: {e}");
        }
        // Without the first pass, serde still refuses repeated fields.
        let e = serde_json::from_str::<Plan>(
            r#"{"steps": [{"primitive": "wait", "seconds": 1, "seconds": 2}]}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("duplicate field"), "{e}");
    }

    #[test]
    fn errors_print_one_location() {
        let e = Plan::from_json(r#"{"steps": [{"primitive": "wait", "secs": 1}]}"#).unwrap_err();
        let s = e.to_string();
        assert_eq!(s.matches("line").count(), 1, "{s}");
        assert!(s.starts_with("plan JSON, line 1, column "), "{s}");
        // A leading byte order mark is ignored.
        assert!(Plan::from_json("\u{feff}{\"steps\": []}").is_ok());
    }

    #[test]
    fn step_repr_matches_step() {
        // Every variant survives JSON both ways through the mirror.
        let steps = vec![
            Step::ModeSwitch {
                control: "k".into(),
                mode: "LOCAL".into(),
            },
            Step::SafetyCheck {
                control: "l".into(),
                condition: "c".into(),
            },
            Step::ControlTrigger {
                control: "b".into(),
                action: TriggerAction::Release,
            },
            Step::SetPoint {
                control: "n".into(),
                value: -2.5,
                unit: "Hz".into(),
            },
            Step::Selector {
                control: "s".into(),
                position: "FWD".into(),
            },
            Step::Wait { seconds: 3.0 },
            Step::Observe {
                control: "d".into(),
            },
        ];
        let plan = Plan {
            steps,
            rationale: Some("r".into()),
        };
        assert_eq!(Plan::from_json(&plan.to_json()).unwrap(), plan);
        assert_eq!(PrimitiveKind::ALL.len(), plan.steps.len());
    }

    #[test]
    fn step_names_print_escaped() {
        let s = Step::Selector {
            control: "a\nerror[x]".into(),
            position: "\u{202e}X".into(),
        };
        assert_eq!(s.to_string(), "selector(a\\nerror[x], \\u{202e}X)");
    }

    #[test]
    fn from_value_checks_like_from_json() {
        let v = serde_json::json!({"steps": [{"primitive": "wait", "seconds": 2.0}]});
        assert_eq!(
            Plan::from_value(v).unwrap(),
            Plan::from_json(r#"{"steps": [{"primitive": "wait", "seconds": 2.0}]}"#).unwrap()
        );
        let e = Plan::from_value(
            serde_json::json!({"steps": [{"primitive": "wait", "seconds": -1.0}]}),
        )
        .unwrap_err();
        assert!(e.to_string().contains("step 1"), "{e}");
        let e = Plan::from_value(serde_json::json!({"steps": [{"primitive": "teleport"}]}))
            .unwrap_err();
        assert!(e.message.contains("teleport"), "{e}");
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
