//! Symbolic values, raw snapshots and ambiguity records.

use std::collections::BTreeMap;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The symbolic value of one state variable.
///
/// Numeric variables hold an interval `[lo, hi]` (a point for exact values
/// such as entered set-points); comparisons on it are three-valued.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// Ambiguous: missing, low-confidence or out-of-band observation, or the
    /// join of different outcomes.
    Unknown,
    /// A boolean.
    Bool(bool),
    /// An enumeration value (index into the variable's values).
    Enum(u16),
    /// A numeric interval, `lo <= hi`.
    Num {
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
}

impl Value {
    /// A numeric point value.
    pub fn num(x: f64) -> Value {
        Value::Num { lo: x, hi: x }
    }

    /// The least value covering both: equal values stay, numeric intervals
    /// take their hull, anything else becomes `Unknown`.
    pub fn join(self, other: Value) -> Value {
        match (self, other) {
            (a, b) if a == b => a,
            (Value::Num { lo: a, hi: b }, Value::Num { lo: c, hi: d }) => Value::Num {
                lo: a.min(c),
                hi: b.max(d),
            },
            _ => Value::Unknown,
        }
    }

    /// `true` for `Unknown`.
    pub fn is_unknown(self) -> bool {
        matches!(self, Value::Unknown)
    }
}

/// One raw observation: a bare value, `null` (unreadable), or a value with
/// the perception confidence in `[0, 1]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum Observation<T> {
    /// A value with its confidence (`value: null` = unreadable).
    WithConfidence {
        /// The observed value, or `null` when unreadable.
        value: Option<T>,
        /// Confidence in `[0, 1]`; absent means fully trusted.
        #[serde(default)]
        confidence: Option<f64>,
    },
    /// A bare value, or `null` when unreadable.
    Bare(Option<T>),
}

impl<T> Observation<T> {
    /// The value and confidence.
    pub fn parts(&self) -> (Option<&T>, Option<f64>) {
        match self {
            Observation::WithConfidence { value, confidence } => (value.as_ref(), *confidence),
            Observation::Bare(v) => (v.as_ref(), None),
        }
    }
}

/// A raw device snapshot z_t: what perception read off the panel.
///
/// Keys are variable names (for `words`, the word names the spec declares).
/// A variable the spec marks observable but the snapshot leaves out is
/// *missing*, and therefore `Unknown` — never a default.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Snapshot {
    /// The panel this snapshot was taken of; checked when present.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub panel: Option<String>,
    /// Numeric readings (displays, gauges).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub readings: BTreeMap<String, Observation<f64>>,
    /// Boolean signals (lamps, flags, interlock bits).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub bits: BTreeMap<String, Observation<bool>>,
    /// Named positions and modes (selectors, mode words decoded).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub states: BTreeMap<String, Observation<String>>,
    /// Raw status words; bits are mapped to variables by the spec.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub words: BTreeMap<String, Observation<u64>>,
}

impl Snapshot {
    /// Parse a snapshot from JSON; errors carry line and column.
    pub fn from_json(text: &str) -> Result<Snapshot, String> {
        serde_json::from_str(text).map_err(|e| {
            format!(
                "snapshot JSON, line {}, column {}: {e}",
                e.line(),
                e.column()
            )
        })
    }
}

/// Why a variable's initial value is `Unknown`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum AmbiguityReason {
    /// The snapshot does not contain the variable.
    Missing,
    /// The snapshot says it could not be read (`null`).
    Unreadable,
    /// Confidence below the panel's threshold.
    LowConfidence {
        /// The reported confidence.
        confidence: f64,
        /// The panel's threshold.
        threshold: f64,
    },
    /// A numeric reading outside every band of the variable.
    OutsideBands {
        /// The reading.
        value: f64,
    },
}

/// An ambiguous observation of one variable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ambiguity {
    /// The variable's name.
    pub variable: String,
    /// Why it is unknown.
    #[serde(flatten)]
    pub reason: AmbiguityReason,
}

impl std::fmt::Display for Ambiguity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ambiguous observation of `{}`: ", self.variable)?;
        match &self.reason {
            AmbiguityReason::Missing => f.write_str("not in the snapshot"),
            AmbiguityReason::Unreadable => f.write_str("reported unreadable"),
            AmbiguityReason::LowConfidence {
                confidence,
                threshold,
            } => {
                write!(
                    f,
                    "confidence {confidence} below the panel's threshold {threshold}"
                )
            }
            AmbiguityReason::OutsideBands { value } => {
                write!(f, "reading {value} lies outside every band")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn join_is_conservative() {
        assert_eq!(Value::Bool(true).join(Value::Bool(true)), Value::Bool(true));
        assert_eq!(Value::Bool(true).join(Value::Bool(false)), Value::Unknown);
        assert_eq!(
            Value::num(1.0).join(Value::num(3.0)),
            Value::Num { lo: 1.0, hi: 3.0 }
        );
        assert_eq!(Value::Enum(1).join(Value::Unknown), Value::Unknown);
    }

    #[test]
    fn observations_parse_in_all_forms() {
        let s = Snapshot::from_json(
            r#"{"bits": {"a": true, "b": null, "c": {"value": false, "confidence": 0.5}},
                "readings": {"x": 3.5}, "states": {"m": {"value": "LOCAL"}}}"#,
        )
        .unwrap();
        assert_eq!(s.bits["a"].parts(), (Some(&true), None));
        assert_eq!(s.bits["b"].parts(), (None, None));
        assert_eq!(s.bits["c"].parts(), (Some(&false), Some(0.5)));
        assert_eq!(s.states["m"].parts().0.map(String::as_str), Some("LOCAL"));
        assert!(
            Snapshot::from_json(r#"{"bitz": {}}"#)
                .unwrap_err()
                .contains("line 1")
        );
    }
}
