//! Building plans and snapshots in code: step constructors and a validated
//! snapshot builder.
//!
//! ```
//! use panelshield_ir::{Plan, Snapshot, Step};
//!
//! let plan = Plan::new(vec![
//!     Step::selector("direction_selector", "FWD"),
//!     Step::set_point("speed_knob", 10.0, "Hz"),
//!     Step::press("start_button"),
//!     Step::wait(2.0),
//! ]);
//! assert_eq!(plan.steps[0].to_string(), "selector(direction_selector, FWD)");
//!
//! let z = Snapshot::builder()
//!     .panel("vfd")
//!     .bit("e_stop", false)
//!     .state("direction", "OFF")
//!     .confidence(0.97)
//!     .reading("speed_ref", 0.0)
//!     .build()
//!     .unwrap();
//! assert_eq!(z.states["direction"].parts().1, Some(0.97));
//!
//! // A confidence outside [0, 1] is an error naming the observation.
//! let e = Snapshot::builder().bit("e_stop", false).confidence(1.5).build().unwrap_err();
//! assert_eq!(e.to_string(), "bits.e_stop: confidence 1.5 is not in [0, 1]");
//! ```
//!
//! The step constructors build the value only; whether a step is valid for a
//! panel (its control exists and takes the primitive, the position is one of
//! the control's, the numbers are usable) is decided when the step is
//! resolved against a model ([`crate::Model::resolve_step`]).

use std::collections::BTreeMap;
use std::fmt;

use crate::model::{Model, SnapshotErrors};
use crate::plan::{Step, TriggerAction};
use crate::state::{Observation, Snapshot};

impl Step {
    /// `selector(control, position)`: turn a selector to a named position.
    pub fn selector(control: impl Into<String>, position: impl Into<String>) -> Step {
        Step::Selector {
            control: control.into(),
            position: position.into(),
        }
    }

    /// `mode_switch(control, mode)`: put a mode control into a mode.
    pub fn mode_switch(control: impl Into<String>, mode: impl Into<String>) -> Step {
        Step::ModeSwitch {
            control: control.into(),
            mode: mode.into(),
        }
    }

    /// `control_trigger(control, press)`.
    pub fn press(control: impl Into<String>) -> Step {
        Step::trigger(control, TriggerAction::Press)
    }

    /// `control_trigger(control, release)`.
    pub fn release(control: impl Into<String>) -> Step {
        Step::trigger(control, TriggerAction::Release)
    }

    /// `control_trigger(control, toggle)`: flip a toggle.
    pub fn toggle(control: impl Into<String>) -> Step {
        Step::trigger(control, TriggerAction::Toggle)
    }

    /// `control_trigger(control, action)`.
    pub fn trigger(control: impl Into<String>, action: TriggerAction) -> Step {
        Step::ControlTrigger {
            control: control.into(),
            action,
        }
    }

    /// `safety_check(control, condition)`: confirm a named condition on an
    /// indicator or display.
    pub fn safety_check(control: impl Into<String>, condition: impl Into<String>) -> Step {
        Step::SafetyCheck {
            control: control.into(),
            condition: condition.into(),
        }
    }

    /// `observe(control)`: read an indicator or display.
    pub fn observe(control: impl Into<String>) -> Step {
        Step::Observe {
            control: control.into(),
        }
    }

    /// `wait(seconds)`.
    pub fn wait(seconds: f64) -> Step {
        Step::Wait { seconds }
    }

    /// `set_point(control, value unit)`.
    pub fn set_point(control: impl Into<String>, value: f64, unit: impl Into<String>) -> Step {
        Step::SetPoint {
            control: control.into(),
            value,
            unit: unit.into(),
        }
    }
}

/// A section of a raw snapshot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Section {
    /// `readings`: numeric values.
    Readings,
    /// `bits`: booleans.
    Bits,
    /// `states`: named positions and modes.
    States,
    /// `words`: raw status words.
    Words,
}

impl Section {
    /// The section's JSON key.
    pub fn name(self) -> &'static str {
        match self {
            Section::Readings => "readings",
            Section::Bits => "bits",
            Section::States => "states",
            Section::Words => "words",
        }
    }
}

impl fmt::Display for Section {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One finding of [`SnapshotBuilder::build`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SnapshotBuildError {
    /// An observation's name is empty.
    #[error("{section}: an observation needs a non-empty name")]
    EmptyName {
        /// The section.
        section: Section,
    },
    /// The same name was observed twice in one section.
    #[error("{section}.{name}: observed twice")]
    Duplicate {
        /// The section.
        section: Section,
        /// The name.
        name: String,
    },
    /// A reading is NaN or infinite.
    #[error("readings.{name}: value {value} is not finite")]
    NotFinite {
        /// The reading's name.
        name: String,
        /// The value.
        value: f64,
    },
    /// A confidence outside `[0, 1]` (or NaN).
    #[error("{section}.{name}: confidence {confidence} is not in [0, 1]")]
    Confidence {
        /// The section.
        section: Section,
        /// The observation's name.
        name: String,
        /// The confidence given.
        confidence: f64,
    },
    /// [`SnapshotBuilder::confidence`] before any observation.
    #[error("confidence {confidence} given before any observation")]
    ConfidenceWithoutObservation {
        /// The confidence given.
        confidence: f64,
    },
    /// Two confidences for the same observation.
    #[error("{section}.{name}: confidence given twice")]
    ConfidenceTwice {
        /// The section.
        section: Section,
        /// The observation's name.
        name: String,
    },
    /// The snapshot does not fit the panel model
    /// ([`SnapshotBuilder::build_for`]).
    #[error("snapshot does not fit the panel model:\n{0}")]
    Model(SnapshotErrors),
}

/// Every finding of one [`SnapshotBuilder::build`], in call order.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}", .0.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"))]
pub struct SnapshotBuildErrors(pub Vec<SnapshotBuildError>);

#[derive(Clone, Debug)]
enum Raw {
    Reading(Option<f64>),
    Bit(Option<bool>),
    State(Option<String>),
    Word(Option<u64>),
}

impl Raw {
    fn section(&self) -> Section {
        match self {
            Raw::Reading(_) => Section::Readings,
            Raw::Bit(_) => Section::Bits,
            Raw::State(_) => Section::States,
            Raw::Word(_) => Section::Words,
        }
    }
}

#[derive(Clone, Debug)]
struct Entry {
    name: String,
    value: Raw,
    confidence: Option<f64>,
    confidence_twice: bool,
}

/// Builds a [`Snapshot`] in code: each observation, optionally followed by
/// its perception [`confidence`](SnapshotBuilder::confidence); nothing is
/// checked until [`build`](SnapshotBuilder::build), which reports every
/// finding together. [`build_for`](SnapshotBuilder::build_for) also checks
/// the snapshot against a panel model, as [`Model::abstract_snapshot`] does.
#[derive(Clone, Debug, Default)]
#[must_use = "a builder does nothing until `build` is called"]
pub struct SnapshotBuilder {
    panel: Option<String>,
    entries: Vec<Entry>,
    orphan_confidences: Vec<f64>,
}

impl Snapshot {
    /// A builder for a snapshot made in code.
    pub fn builder() -> SnapshotBuilder {
        SnapshotBuilder::default()
    }
}

impl SnapshotBuilder {
    fn push(mut self, name: impl Into<String>, value: Raw) -> Self {
        self.entries.push(Entry {
            name: name.into(),
            value,
            confidence: None,
            confidence_twice: false,
        });
        self
    }

    /// The panel the snapshot is of (checked against the model when the
    /// snapshot is abstracted).
    pub fn panel(mut self, name: impl Into<String>) -> Self {
        self.panel = Some(name.into());
        self
    }

    /// A boolean signal: `bits.NAME`.
    pub fn bit(self, name: impl Into<String>, value: bool) -> Self {
        self.push(name, Raw::Bit(Some(value)))
    }

    /// A named position or mode: `states.NAME`.
    pub fn state(self, name: impl Into<String>, value: impl Into<String>) -> Self {
        self.push(name, Raw::State(Some(value.into())))
    }

    /// A numeric reading: `readings.NAME` (must be finite).
    pub fn reading(self, name: impl Into<String>, value: f64) -> Self {
        self.push(name, Raw::Reading(Some(value)))
    }

    /// A raw status word: `words.NAME`.
    pub fn word(self, name: impl Into<String>, value: u64) -> Self {
        self.push(name, Raw::Word(Some(value)))
    }

    /// An observation perception reports as unreadable (`null`): the
    /// variable becomes `Unknown` when the snapshot is abstracted.
    pub fn unreadable(self, section: Section, name: impl Into<String>) -> Self {
        let raw = match section {
            Section::Readings => Raw::Reading(None),
            Section::Bits => Raw::Bit(None),
            Section::States => Raw::State(None),
            Section::Words => Raw::Word(None),
        };
        self.push(name, raw)
    }

    /// The perception confidence, in `[0, 1]`, of the observation added just
    /// before. Below the panel's threshold the variable becomes `Unknown`.
    pub fn confidence(mut self, confidence: f64) -> Self {
        match self.entries.last_mut() {
            Some(e) if e.confidence.is_some() => e.confidence_twice = true,
            Some(e) => e.confidence = Some(confidence),
            None => self.orphan_confidences.push(confidence),
        }
        self
    }

    /// Check and assemble the snapshot. Every finding is reported, in the
    /// order the observations were added.
    pub fn build(self) -> Result<Snapshot, SnapshotBuildErrors> {
        let mut errs: Vec<SnapshotBuildError> = self
            .orphan_confidences
            .iter()
            .map(|&confidence| SnapshotBuildError::ConfidenceWithoutObservation { confidence })
            .collect();
        let mut z = Snapshot {
            panel: self.panel,
            ..Snapshot::default()
        };
        for e in self.entries {
            let section = e.value.section();
            if e.name.is_empty() {
                errs.push(SnapshotBuildError::EmptyName { section });
                continue;
            }
            if e.confidence_twice {
                errs.push(SnapshotBuildError::ConfidenceTwice {
                    section,
                    name: e.name.clone(),
                });
            }
            if let Some(c) = e.confidence
                && !(0.0..=1.0).contains(&c)
            {
                errs.push(SnapshotBuildError::Confidence {
                    section,
                    name: e.name.clone(),
                    confidence: c,
                });
            }
            if let Raw::Reading(Some(x)) = e.value
                && !x.is_finite()
            {
                errs.push(SnapshotBuildError::NotFinite {
                    name: e.name.clone(),
                    value: x,
                });
            }
            let duplicate = match e.value {
                Raw::Reading(v) => insert(&mut z.readings, e.name.clone(), v, e.confidence),
                Raw::Bit(v) => insert(&mut z.bits, e.name.clone(), v, e.confidence),
                Raw::State(v) => insert(&mut z.states, e.name.clone(), v, e.confidence),
                Raw::Word(v) => insert(&mut z.words, e.name.clone(), v, e.confidence),
            };
            if duplicate {
                errs.push(SnapshotBuildError::Duplicate {
                    section,
                    name: e.name,
                });
            }
        }
        if errs.is_empty() {
            Ok(z)
        } else {
            Err(SnapshotBuildErrors(errs))
        }
    }

    /// [`build`](SnapshotBuilder::build), then check the snapshot against
    /// `model` the way [`Model::abstract_snapshot`] does (unknown names,
    /// wrong sections, values a variable cannot take, another panel's name).
    /// Ambiguity (missing, unreadable, low-confidence observations) is not
    /// an error here: it is what Abs reports.
    pub fn build_for(self, model: &Model) -> Result<Snapshot, SnapshotBuildErrors> {
        let z = self.build()?;
        match model.abstract_snapshot(&z) {
            Ok(_) => Ok(z),
            Err(e) => Err(SnapshotBuildErrors(vec![SnapshotBuildError::Model(e)])),
        }
    }
}

/// Insert an observation; `true` if the name was already there (the first
/// one is kept).
fn insert<T>(
    map: &mut BTreeMap<String, Observation<T>>,
    name: String,
    value: Option<T>,
    confidence: Option<f64>,
) -> bool {
    if map.contains_key(&name) {
        return true;
    }
    let obs = match confidence {
        Some(confidence) => Observation::WithConfidence { value, confidence },
        None => Observation::Bare(value),
    };
    map.insert(name, obs);
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::PrimitiveKind;

    #[test]
    fn step_constructors_build_each_primitive() {
        let steps = [
            (Step::mode_switch("key", "LOCAL"), PrimitiveKind::ModeSwitch),
            (
                Step::safety_check("lamp", "ready"),
                PrimitiveKind::SafetyCheck,
            ),
            (Step::press("start"), PrimitiveKind::ControlTrigger),
            (Step::release("jog"), PrimitiveKind::ControlTrigger),
            (Step::toggle("main"), PrimitiveKind::ControlTrigger),
            (Step::set_point("knob", 5.0, "Hz"), PrimitiveKind::SetPoint),
            (Step::selector("dir", "FWD"), PrimitiveKind::Selector),
            (Step::wait(1.5), PrimitiveKind::Wait),
            (Step::observe("display"), PrimitiveKind::Observe),
        ];
        for (s, kind) in &steps {
            assert_eq!(s.primitive(), *kind, "{s}");
        }
        let shown: Vec<String> = steps.iter().map(|(s, _)| s.to_string()).collect();
        assert_eq!(
            shown,
            [
                "mode_switch(key, LOCAL)",
                "safety_check(lamp, ready)",
                "control_trigger(start, press)",
                "control_trigger(jog, release)",
                "control_trigger(main, toggle)",
                "set_point(knob, 5 Hz)",
                "selector(dir, FWD)",
                "wait(1.5 s)",
                "observe(display)",
            ]
        );
    }

    #[test]
    fn builder_equals_the_json_form() {
        let built = Snapshot::builder()
            .panel("p")
            .bit("a", true)
            .unreadable(Section::Bits, "b")
            .bit("c", false)
            .confidence(0.5)
            .reading("x", 3.5)
            .state("m", "LOCAL")
            .confidence(1.0)
            .word("w", 6)
            .build()
            .unwrap();
        let parsed = Snapshot::from_json(
            r#"{"panel": "p",
                "bits": {"a": true, "b": null, "c": {"value": false, "confidence": 0.5}},
                "readings": {"x": 3.5},
                "states": {"m": {"value": "LOCAL", "confidence": 1.0}},
                "words": {"w": 6}}"#,
        )
        .unwrap();
        assert_eq!(built, parsed);
        assert_eq!(Snapshot::builder().build().unwrap(), Snapshot::default());
    }

    #[test]
    fn every_finding_is_reported_with_its_name() {
        let e = Snapshot::builder()
            .confidence(0.2)
            .bit("a", true)
            .bit("a", false)
            .reading("x", f64::NAN)
            .reading("y", 1.0)
            .confidence(-0.1)
            .state("m", "A")
            .confidence(0.9)
            .confidence(0.8)
            .state("", "A")
            .reading("z", 2.0)
            .confidence(f64::NAN)
            .build()
            .unwrap_err();
        let shown: Vec<String> = e.0.iter().map(|x| x.to_string()).collect();
        assert_eq!(
            shown,
            [
                "confidence 0.2 given before any observation",
                "bits.a: observed twice",
                "readings.x: value NaN is not finite",
                "readings.y: confidence -0.1 is not in [0, 1]",
                "states.m: confidence given twice",
                "states: an observation needs a non-empty name",
                "readings.z: confidence NaN is not in [0, 1]",
            ]
        );
        // The same name in two sections is not a duplicate here (the model
        // decides which section a variable is observed in).
        assert!(
            Snapshot::builder()
                .bit("a", true)
                .reading("a", 1.0)
                .build()
                .is_ok()
        );
    }

    #[test]
    fn build_for_checks_against_the_model() {
        let spec = r#"
[panel]
name = "lamp"
title = "A lamp"
confidence_threshold = 0.9

[[variable]]
name = "power"
type = "bool"
role = "permissive"
observe = "bit"

[[variable]]
name = "mode"
type = "enum"
values = ["OFF", "ON"]
role = "mode"
observe = "state"
"#;
        let panel = crate::Panel::from_toml("lamp.toml", spec).unwrap();
        let model = &panel.model;
        // Ambiguity is not an error: a low confidence is for Abs to report.
        let z = Snapshot::builder()
            .bit("power", true)
            .state("mode", "ON")
            .confidence(0.5)
            .build_for(model)
            .unwrap();
        let (_, amb) = model.abstract_snapshot(&z).unwrap();
        assert_eq!(amb.len(), 1);
        assert_eq!(amb[0].variable, "mode");
        // Names and values the model does not know are.
        let e = Snapshot::builder()
            .panel("pump")
            .reading("power", 1.0)
            .state("mode", "DIM")
            .build_for(model)
            .unwrap_err();
        let [SnapshotBuildError::Model(m)] = e.0.as_slice() else {
            panic!("{e:?}");
        };
        let text = m.to_string();
        for part in ["`pump`", "readings.power", "`DIM`"] {
            assert!(text.contains(part), "{part} not in {text}");
        }
        // Builder findings come first, without consulting the model.
        let e = Snapshot::builder()
            .bit("power", true)
            .confidence(2.0)
            .build_for(model)
            .unwrap_err();
        assert!(matches!(e.0[0], SnapshotBuildError::Confidence { .. }));
    }
}
