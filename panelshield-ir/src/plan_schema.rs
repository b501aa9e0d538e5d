//! The plan schema of one panel: a JSON Schema that admits exactly the
//! steps the panel's model gives semantics to.
//!
//! [`crate::plan_json_schema`] (feature `schemars`) describes the plan
//! format: any string is a control, any number a set-point. A decoder
//! constrained by it can still name a control the panel does not have.
//! [`Model::plan_schema`] is built from the model instead, one alternative
//! per primitive and control that an action gives semantics to:
//!
//! | primitive | the alternative fixes |
//! |---|---|
//! | `selector`, `mode_switch` | the control, and its positions as an enum |
//! | `control_trigger` | the control, and the actions (`press`, `release`, `toggle`) as an enum |
//! | `safety_check` | the control, and the conditions as an enum |
//! | `set_point` | the control, the unit as a const, `minimum`/`maximum` from the variables the value sets |
//! | `wait` | `minimum` 0, `maximum` [`MAX_WAIT_S`] (or the waited variable's range) |
//! | `observe` | the control |
//!
//! Every enum member, unit and bound is taken from [`Model::resolve_step`]
//! itself: a name is listed only when the step with it resolves, a range
//! is [`Model::arg_range`]. So a single step matches the schema exactly
//! when `resolve_step` accepts it (the crate's tests check both ways on
//! random steps), and a plan matches when it also has at most
//! [`MAX_PLAN_STEPS`] steps. Matching says nothing about safety: that is
//! the shield's.
//!
//! The schema uses only `type`, `properties`, `required`,
//! `additionalProperties`, `const`, `enum`, `anyOf`, `items`, `maxItems`,
//! `minimum` and `maximum`, the subset grammar-constrained decoders
//! (llama.cpp's JSON-schema-to-grammar) translate.
//!
//! ```
//! use panelshield_ir::Panel;
//!
//! let panel = Panel::load("vfd")?;
//! let schema = panel.model.plan_schema();
//! let steps = &schema["properties"]["steps"]["items"]["anyOf"];
//! let knob = steps
//!     .as_array()
//!     .unwrap()
//!     .iter()
//!     .find(|a| a["properties"]["control"]["const"] == "speed_knob")
//!     .unwrap();
//! assert_eq!(knob["properties"]["unit"]["const"], "Hz");
//! assert_eq!(knob["properties"]["value"]["maximum"], 60.0);
//! # Ok::<(), panelshield_ir::LoadError>(())
//! ```

use serde_json::{Map, Value as Json, json};

use crate::ids::ControlId;
use crate::model::Model;
use crate::plan::{MAX_PLAN_STEPS, MAX_WAIT_S, PrimitiveKind, Step, TriggerAction};

impl Model {
    /// The JSON Schema (draft 2020-12) of the plans whose every step this
    /// model resolves (see the [module docs](crate::plan_schema)). The
    /// alternatives are in the order of the model's actions, one per
    /// primitive and control.
    pub fn plan_schema(&self) -> Json {
        let mut groups: Vec<(PrimitiveKind, Option<ControlId>)> = Vec::new();
        for a in self.actions() {
            let key = (a.primitive, a.control);
            if !groups.contains(&key) {
                groups.push(key);
            }
        }
        let alternatives: Vec<Json> = groups
            .into_iter()
            .filter_map(|(kind, control)| self.step_schema(kind, control))
            .collect();
        json!({
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": "Plan",
            "description": "A plan of steps this panel gives semantics to: every control, position, action, condition, unit and bound is the panel's own. Matching the schema is not safety; the shield decides that.",
            "type": "object",
            "additionalProperties": false,
            "required": ["steps"],
            "properties": {
                "steps": {
                    "type": "array",
                    "maxItems": MAX_PLAN_STEPS,
                    "items": {"anyOf": alternatives},
                },
                "rationale": {"type": "string"},
            },
        })
    }

    /// The alternative for steps of `kind` on `control`, or `None` when no
    /// such step resolves.
    fn step_schema(&self, kind: PrimitiveKind, control: Option<ControlId>) -> Option<Json> {
        let mut props = Map::new();
        props.insert("primitive".into(), json!({"const": kind.name()}));
        let name = control.map(|c| self.control(c).id.clone());
        if let Some(n) = &name {
            props.insert("control".into(), json!({"const": n}));
        }
        let n = name.clone().unwrap_or_default();
        let names = |field: &str, candidates: Vec<String>, mk: &dyn Fn(String) -> Step| {
            let ok: Vec<String> = candidates
                .into_iter()
                .filter(|c| self.resolve_step(&mk(c.clone())).is_ok())
                .collect();
            (!ok.is_empty()).then(|| (field.to_string(), json!({"type": "string", "enum": ok})))
        };
        let arg = match kind {
            PrimitiveKind::Selector | PrimitiveKind::ModeSwitch => {
                let c = control?;
                let positions = self.control(c).positions.clone();
                let field = if kind == PrimitiveKind::Selector {
                    "position"
                } else {
                    "mode"
                };
                let mk = |p: String| match kind {
                    PrimitiveKind::Selector => Step::Selector {
                        control: n.clone(),
                        position: p,
                    },
                    _ => Step::ModeSwitch {
                        control: n.clone(),
                        mode: p,
                    },
                };
                Some(names(field, positions, &mk)?)
            }
            PrimitiveKind::ControlTrigger => {
                control?;
                let all = [
                    TriggerAction::Press,
                    TriggerAction::Release,
                    TriggerAction::Toggle,
                ];
                let ok: Vec<&str> = all
                    .into_iter()
                    .filter(|&action| {
                        self.resolve_step(&Step::ControlTrigger {
                            control: n.clone(),
                            action,
                        })
                        .is_ok()
                    })
                    .map(TriggerAction::name)
                    .collect();
                if ok.is_empty() {
                    return None;
                }
                Some(("action".into(), json!({"type": "string", "enum": ok})))
            }
            PrimitiveKind::SafetyCheck => {
                control?;
                let mk = |s: String| Step::SafetyCheck {
                    control: n.clone(),
                    condition: s,
                };
                Some(names("condition", self.symbols.clone(), &mk)?)
            }
            PrimitiveKind::SetPoint => {
                let c = control?;
                let unit = self.control(c).unit.clone();
                let probe = Step::SetPoint {
                    control: n.clone(),
                    value: 0.0,
                    unit: unit.clone().unwrap_or_default(),
                };
                let mut value = json!({"type": "number"});
                let mut at = probe.clone();
                if let Some((lo, hi)) = self.arg_range(&probe) {
                    if lo > hi {
                        return None;
                    }
                    value["minimum"] = json!(lo);
                    value["maximum"] = json!(hi);
                    if let Step::SetPoint { value, .. } = &mut at {
                        *value = lo;
                    }
                }
                self.resolve_step(&at).ok()?;
                props.insert(
                    "unit".into(),
                    match unit {
                        Some(u) => json!({"const": u}),
                        None => json!({"type": "string"}),
                    },
                );
                Some(("value".into(), value))
            }
            PrimitiveKind::Wait => {
                let probe = Step::Wait { seconds: 0.0 };
                let (lo, hi) = self
                    .arg_range(&probe)
                    .map_or((0.0, MAX_WAIT_S), |(lo, hi)| {
                        (lo.max(0.0), hi.min(MAX_WAIT_S))
                    });
                if lo > hi {
                    return None;
                }
                self.resolve_step(&Step::Wait { seconds: lo }).ok()?;
                Some((
                    "seconds".into(),
                    json!({"type": "number", "minimum": lo, "maximum": hi}),
                ))
            }
            PrimitiveKind::Observe => {
                self.resolve_step(&Step::Observe { control: n.clone() })
                    .ok()?;
                None
            }
        };
        if let Some((field, schema)) = arg {
            props.insert(field, schema);
        }
        let required: Vec<String> = props.keys().cloned().collect();
        Some(json!({
            "type": "object",
            "additionalProperties": false,
            "required": required,
            "properties": props,
        }))
    }
}
