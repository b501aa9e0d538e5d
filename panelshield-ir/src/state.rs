//! Symbolic values, raw snapshots and ambiguity records.

use std::collections::BTreeMap;

use std::fmt;
use std::marker::PhantomData;

#[cfg(feature = "schemars")]
use schemars::JsonSchema;
use serde::de::{self, DeserializeSeed, MapAccess, Visitor};
use serde::{Deserialize, Serialize};

use crate::json::{JsonError, object_only};
use sealed::Scalar;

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
///
/// What each form means (the same in snapshot JSON and in a spec's
/// `[snapshot.NAME]` tables):
///
/// - a bare value (`true`, `3.5`, `"LOCAL"`): perception read it and
///   vouches for it — the one way to say "fully trusted";
/// - `null`: perception could not read it; the variable is `Unknown`;
/// - `{"value": V, "confidence": C}`: read with confidence `C`, a number in
///   `[0, 1]`; below the panel's threshold the variable is `Unknown`.
///   Both keys are required and no other key is allowed: an object without
///   `confidence` (or with `confidence: null`, or a misspelled
///   `"confidnce"`) is malformed input, never a trusted reading. `V` may be
///   `null` (unreadable).
///
/// Deserialization rejects every other shape with a message naming the
/// snapshot key (`bits.e_stop`), what was expected and what was found.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[cfg_attr(feature = "schemars", derive(JsonSchema))]
#[serde(untagged)]
pub enum Observation<T> {
    /// A value with its confidence (`value: null` = unreadable).
    WithConfidence {
        /// The observed value, or `null` when unreadable.
        value: Option<T>,
        /// Confidence in `[0, 1]` (checked against the panel's threshold by
        /// Abs; outside `[0, 1]` it is a malformed snapshot).
        confidence: f64,
    },
    /// A bare value (fully trusted), or `null` when unreadable.
    Bare(Option<T>),
}

impl<T> Observation<T> {
    /// The value and confidence (`None` for a bare value).
    pub fn parts(&self) -> (Option<&T>, Option<f64>) {
        match self {
            Observation::WithConfidence { value, confidence } => {
                (value.as_ref(), Some(*confidence))
            }
            Observation::Bare(v) => (v.as_ref(), None),
        }
    }
}

/// The value types a snapshot section holds: numbers (`readings`),
/// booleans (`bits`), names (`states`), unsigned words (`words`).
pub trait ObservedValue: Sized + sealed::Sealed {
    /// What a value of this type looks like, for error messages.
    const KIND: &'static str;
}

mod sealed {
    /// A scalar as a deserializer hands it over.
    #[derive(Clone, Copy, Debug)]
    pub enum Scalar<'a> {
        Bool(bool),
        I64(i64),
        U64(u64),
        F64(f64),
        Str(&'a str),
    }

    impl Scalar<'_> {
        pub fn unexpected(&self) -> serde::de::Unexpected<'_> {
            match *self {
                Scalar::Bool(b) => serde::de::Unexpected::Bool(b),
                Scalar::I64(i) => serde::de::Unexpected::Signed(i),
                Scalar::U64(u) => serde::de::Unexpected::Unsigned(u),
                Scalar::F64(x) => serde::de::Unexpected::Float(x),
                Scalar::Str(s) => serde::de::Unexpected::Str(s),
            }
        }
    }

    /// Keeps [`super::ObservedValue`] to the four section types.
    pub trait Sealed: Sized {
        fn from_scalar(s: Scalar<'_>) -> Option<Self>;
    }

    impl Sealed for f64 {
        fn from_scalar(s: Scalar<'_>) -> Option<f64> {
            match s {
                Scalar::I64(i) => Some(i as f64),
                Scalar::U64(u) => Some(u as f64),
                Scalar::F64(x) => Some(x),
                _ => None,
            }
        }
    }

    impl Sealed for bool {
        fn from_scalar(s: Scalar<'_>) -> Option<bool> {
            match s {
                Scalar::Bool(b) => Some(b),
                _ => None,
            }
        }
    }

    impl Sealed for String {
        fn from_scalar(s: Scalar<'_>) -> Option<String> {
            match s {
                Scalar::Str(s) => Some(s.to_string()),
                _ => None,
            }
        }
    }

    impl Sealed for u64 {
        fn from_scalar(s: Scalar<'_>) -> Option<u64> {
            match s {
                Scalar::U64(u) => Some(u),
                Scalar::I64(i) => u64::try_from(i).ok(),
                _ => None,
            }
        }
    }
}

impl ObservedValue for f64 {
    const KIND: &'static str = "a number";
}
impl ObservedValue for bool {
    const KIND: &'static str = "true or false";
}
impl ObservedValue for String {
    const KIND: &'static str = "a name (string)";
}
impl ObservedValue for u64 {
    const KIND: &'static str = "an unsigned integer (the status word)";
}

/// Where an observation sits in a snapshot (`bits.e_stop`), for messages.
#[derive(Clone, Copy)]
struct At<'a> {
    section: &'a str,
    key: &'a str,
}

impl fmt::Display for At<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.section.is_empty() {
            return f.write_str("the observation");
        }
        write!(f, "`{}.{}`", self.section, crate::text::escape(self.key))
    }
}

/// Deserializes one observation of section `at`.
struct ObsSeed<'a, T> {
    at: At<'a>,
    _t: PhantomData<T>,
}

impl<'a, T> ObsSeed<'a, T> {
    fn new(at: At<'a>) -> Self {
        ObsSeed {
            at,
            _t: PhantomData,
        }
    }
    fn wrong<E: de::Error>(&self, found: de::Unexpected<'_>) -> E
    where
        T: ObservedValue,
    {
        E::custom(format_args!(
            "{}: expected {}, null (unreadable) or {{\"value\": ..., \"confidence\": ...}}; found {found}",
            self.at,
            T::KIND
        ))
    }
}

impl<'de, T: ObservedValue> DeserializeSeed<'de> for ObsSeed<'_, T> {
    type Value = Observation<T>;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Observation<T>, D::Error> {
        d.deserialize_any(self)
    }
}

macro_rules! scalar_visits {
    ($ret:ty, $wrap:expr) => {
        fn visit_bool<E: de::Error>(self, v: bool) -> Result<$ret, E> {
            self.scalar(Scalar::Bool(v)).map($wrap)
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<$ret, E> {
            self.scalar(Scalar::I64(v)).map($wrap)
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<$ret, E> {
            self.scalar(Scalar::U64(v)).map($wrap)
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<$ret, E> {
            self.scalar(Scalar::F64(v)).map($wrap)
        }
        fn visit_str<E: de::Error>(self, v: &str) -> Result<$ret, E> {
            self.scalar(Scalar::Str(v)).map($wrap)
        }
    };
}

impl<T: ObservedValue> ObsSeed<'_, T> {
    fn scalar<E: de::Error>(&self, s: Scalar<'_>) -> Result<Option<T>, E> {
        <T as sealed::Sealed>::from_scalar(s)
            .map(Some)
            .ok_or_else(|| self.wrong(s.unexpected()))
    }
}

impl<'de, T: ObservedValue> Visitor<'de> for ObsSeed<'_, T> {
    type Value = Observation<T>;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} for {}, null or {{\"value\", \"confidence\"}}",
            T::KIND,
            self.at
        )
    }
    scalar_visits!(Observation<T>, Observation::Bare);
    fn visit_unit<E: de::Error>(self) -> Result<Observation<T>, E> {
        Ok(Observation::Bare(None))
    }
    fn visit_none<E: de::Error>(self) -> Result<Observation<T>, E> {
        Ok(Observation::Bare(None))
    }
    fn visit_some<D: de::Deserializer<'de>>(self, d: D) -> Result<Observation<T>, D::Error> {
        d.deserialize_any(self)
    }
    fn visit_seq<A: de::SeqAccess<'de>>(self, _: A) -> Result<Observation<T>, A::Error> {
        Err(self.wrong(de::Unexpected::Seq))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Observation<T>, A::Error> {
        let mut value: Option<Option<T>> = None;
        let mut confidence: Option<Option<f64>> = None;
        while let Some(k) = map.next_key::<String>()? {
            match k.as_str() {
                "value" if value.is_some() => {
                    return Err(de::Error::custom(format_args!(
                        "{}: duplicate key `value`",
                        self.at
                    )));
                }
                "value" => value = Some(map.next_value_seed(ValueSeed::<T>::new(self.at))?),
                "confidence" if confidence.is_some() => {
                    return Err(de::Error::custom(format_args!(
                        "{}: duplicate key `confidence`",
                        self.at
                    )));
                }
                "confidence" => confidence = Some(map.next_value::<Option<f64>>()?),
                other => {
                    return Err(de::Error::custom(format_args!(
                        "{}: unknown key `{}` in an observation; the keys are `value` and `confidence`",
                        self.at,
                        crate::text::escape(other)
                    )));
                }
            }
        }
        let Some(value) = value else {
            return Err(de::Error::custom(format_args!(
                "{}: an observation object needs `value` (null when unreadable)",
                self.at
            )));
        };
        match confidence {
            Some(Some(confidence)) => Ok(Observation::WithConfidence { value, confidence }),
            Some(None) => Err(de::Error::custom(format_args!(
                "{}: `confidence` is null; give a number in [0, 1], or write the bare value for a reading perception trusts fully",
                self.at
            ))),
            None => Err(de::Error::custom(format_args!(
                "{}: an observation object needs `confidence` (a number in [0, 1]); write the bare value for a reading perception trusts fully",
                self.at
            ))),
        }
    }
}

/// The `value` of an observation object: a scalar of the section's type,
/// or `null`.
struct ValueSeed<'a, T>(ObsSeed<'a, T>);

impl<'a, T> ValueSeed<'a, T> {
    fn new(at: At<'a>) -> Self {
        ValueSeed(ObsSeed::new(at))
    }
    fn scalar<E: de::Error>(&self, s: Scalar<'_>) -> Result<Option<T>, E>
    where
        T: ObservedValue,
    {
        self.0.scalar(s)
    }
}

impl<'de, T: ObservedValue> DeserializeSeed<'de> for ValueSeed<'_, T> {
    type Value = Option<T>;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Option<T>, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de, T: ObservedValue> Visitor<'de> for ValueSeed<'_, T> {
    type Value = Option<T>;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} or null for the value of {}", T::KIND, self.0.at)
    }
    scalar_visits!(Option<T>, |x| x);
    fn visit_unit<E: de::Error>(self) -> Result<Option<T>, E> {
        Ok(None)
    }
    fn visit_none<E: de::Error>(self) -> Result<Option<T>, E> {
        Ok(None)
    }
    fn visit_some<D: de::Deserializer<'de>>(self, d: D) -> Result<Option<T>, D::Error> {
        d.deserialize_any(self)
    }
    fn visit_seq<A: de::SeqAccess<'de>>(self, _: A) -> Result<Option<T>, A::Error> {
        Err(self.0.wrong(de::Unexpected::Seq))
    }
    fn visit_map<A: MapAccess<'de>>(self, _: A) -> Result<Option<T>, A::Error> {
        Err(de::Error::custom(format_args!(
            "{}: `value` is {} or null, not an object",
            self.0.at,
            T::KIND
        )))
    }
}

impl<'de, T: ObservedValue> Deserialize<'de> for Observation<T> {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        ObsSeed::new(At {
            section: "",
            key: "",
        })
        .deserialize(d)
    }
}

/// One section of a snapshot (`bits`, …): an object of observations whose
/// keys appear once each.
struct Section<T> {
    name: &'static str,
    _t: PhantomData<T>,
}

impl<'de, T: ObservedValue> Visitor<'de> for Section<T> {
    type Value = BTreeMap<String, Observation<T>>;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "an object of observations for `{}`", self.name)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut out = BTreeMap::new();
        while let Some(k) = map.next_key::<String>()? {
            if out.contains_key(&k) {
                return Err(de::Error::custom(format_args!(
                    "duplicate key `{}.{}` (every key may appear once per object)",
                    self.name,
                    crate::text::escape(&k)
                )));
            }
            let o = map.next_value_seed(ObsSeed::<T>::new(At {
                section: self.name,
                key: &k,
            }))?;
            out.insert(k, o);
        }
        Ok(out)
    }
}

fn section<'de, D: de::Deserializer<'de>, T: ObservedValue>(
    d: D,
    name: &'static str,
) -> Result<BTreeMap<String, Observation<T>>, D::Error> {
    d.deserialize_map(Section {
        name,
        _t: PhantomData,
    })
}

fn readings<'de, D: de::Deserializer<'de>>(
    d: D,
) -> Result<BTreeMap<String, Observation<f64>>, D::Error> {
    section(d, "readings")
}
fn bits<'de, D: de::Deserializer<'de>>(
    d: D,
) -> Result<BTreeMap<String, Observation<bool>>, D::Error> {
    section(d, "bits")
}
fn states<'de, D: de::Deserializer<'de>>(
    d: D,
) -> Result<BTreeMap<String, Observation<String>>, D::Error> {
    section(d, "states")
}
fn words<'de, D: de::Deserializer<'de>>(
    d: D,
) -> Result<BTreeMap<String, Observation<u64>>, D::Error> {
    section(d, "words")
}

/// A raw device snapshot z_t: what perception read off the panel.
///
/// Keys are variable names (for `words`, the word names the spec declares).
/// A variable the spec marks observable but the snapshot leaves out is
/// *missing*, and therefore `Unknown` — never a default. Each section is an
/// object whose keys appear once; the snapshot itself is an object with no
/// other keys (see [`Observation`] for the value forms).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
#[cfg_attr(feature = "schemars", derive(JsonSchema))]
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

/// The derived shape of [`Snapshot`], read through [`object_only`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SnapshotRepr {
    #[serde(default)]
    panel: Option<String>,
    #[serde(default, deserialize_with = "readings")]
    readings: BTreeMap<String, Observation<f64>>,
    #[serde(default, deserialize_with = "bits")]
    bits: BTreeMap<String, Observation<bool>>,
    #[serde(default, deserialize_with = "states")]
    states: BTreeMap<String, Observation<String>>,
    #[serde(default, deserialize_with = "words")]
    words: BTreeMap<String, Observation<u64>>,
}

impl<'de> Deserialize<'de> for Snapshot {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Snapshot, D::Error> {
        let r: SnapshotRepr = object_only(
            d,
            "a snapshot object {\"readings\", \"bits\", \"states\", \"words\"}",
        )?;
        Ok(Snapshot {
            panel: r.panel,
            readings: r.readings,
            bits: r.bits,
            states: r.states,
            words: r.words,
        })
    }
}

impl Snapshot {
    /// Parse a snapshot from JSON under the input rule of [`crate::json`]
    /// (duplicate keys, unknown keys and positional forms are errors; a
    /// leading byte order mark is ignored); errors carry line and column.
    pub fn from_json(text: &str) -> Result<Snapshot, JsonError> {
        crate::json::from_str(text)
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
                "readings": {"x": 3.5, "y": 2, "z": {"value": null, "confidence": 1}},
                "states": {"m": {"value": "LOCAL", "confidence": 0.99}}, "words": {"w": 5}}"#,
        )
        .unwrap();
        assert_eq!(s.bits["a"].parts(), (Some(&true), None));
        assert_eq!(s.bits["b"].parts(), (None, None));
        assert_eq!(s.bits["c"].parts(), (Some(&false), Some(0.5)));
        assert_eq!(s.readings["y"].parts(), (Some(&2.0), None));
        assert_eq!(s.readings["z"].parts(), (None, Some(1.0)));
        assert_eq!(s.states["m"].parts().0.map(String::as_str), Some("LOCAL"));
        assert_eq!(s.words["w"].parts(), (Some(&5), None));
        // Serialization round-trips.
        let back = Snapshot::from_json(&serde_json::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
    }

    fn err(text: &str) -> JsonError {
        Snapshot::from_json(text).unwrap_err()
    }

    #[test]
    fn unknown_and_missing_observation_keys_are_errors() {
        for key in ["confidnce", "Confidence", "conf", "value2"] {
            let e = err(&format!(
                r#"{{"states": {{"direction": {{"value": "OFF", "{key}": 0.3}}}}}}"#
            ));
            assert!(matches!(e, JsonError::Shape { line: 1, .. }), "{e:?}");
            let m = e.to_string();
            assert!(m.contains(&format!("unknown key `{key}`")), "{m}");
            assert!(m.contains("`states.direction`"), "{m}");
        }
        let m = err(r#"{"states": {"direction": {"value": "OFF"}}}"#).to_string();
        assert!(m.contains("needs `confidence`"), "{m}");
        let m =
            err(r#"{"states": {"direction": {"value": "OFF", "confidence": null}}}"#).to_string();
        assert!(m.contains("`confidence` is null"), "{m}");
        let m = err(r#"{"bits": {"e_stop": {"confidence": 1}}}"#).to_string();
        assert!(m.contains("needs `value`"), "{m}");
        let m = err(r#"{"bitz": {}}"#).to_string();
        assert!(m.starts_with("line 1, column "), "{m}");
        assert!(m.contains("unknown field `bitz`"), "{m}");
    }

    #[test]
    fn duplicate_keys_are_errors_at_every_level() {
        let e = err(r#"{"bits": {"e_stop": true, "main_power": true, "e_stop": false}}"#);
        assert!(
            matches!(&e, JsonError::DuplicateKey { key, .. } if key == "e_stop"),
            "{e:?}"
        );
        let e = err(r#"{"bits": {}, "bits": {"e_stop": false}}"#);
        assert!(
            matches!(&e, JsonError::DuplicateKey { key, .. } if key == "bits"),
            "{e:?}"
        );
        let e = err(r#"{"bits": {"e": {"value": true, "value": false, "confidence": 1}}}"#);
        assert!(
            matches!(&e, JsonError::DuplicateKey { key, .. } if key == "value"),
            "{e:?}"
        );
        // Through serde_json::from_str directly (no first pass), the
        // snapshot's own sections still refuse a repeated key.
        let e = serde_json::from_str::<Snapshot>(r#"{"bits": {"e": true, "e": false}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("duplicate key `bits.e`"), "{e}");
    }

    #[test]
    fn positional_forms_are_errors() {
        let m = err(r#"[null, {"e_stop": true}]"#).to_string();
        assert!(
            m.contains("invalid type: sequence, expected a snapshot object"),
            "{m}"
        );
        let m = err(r#"{"bits": [true]}"#).to_string();
        assert!(m.contains("invalid type: sequence"), "{m}");
        let m = err(r#"{"bits": {"e_stop": [true, 0.9]}}"#).to_string();
        assert!(m.contains("`bits.e_stop`: expected true or false"), "{m}");
    }

    #[test]
    fn wrong_kinds_name_the_key_and_what_was_expected() {
        let m = err(r#"{"bits": {"e_stop": "yes"}}"#).to_string();
        assert!(
            m.contains("`bits.e_stop`: expected true or false")
                && m.contains(r#"found string "yes""#),
            "{m}"
        );
        let m = err(r#"{"readings": {"speed_ref": true}}"#).to_string();
        assert!(
            m.contains("`readings.speed_ref`: expected a number")
                && m.contains("found boolean `true`"),
            "{m}"
        );
        let m = err(r#"{"states": {"direction": 3}}"#).to_string();
        assert!(m.contains("`states.direction`: expected a name"), "{m}");
        let m = err(r#"{"words": {"status": -1}}"#).to_string();
        assert!(
            m.contains("`words.status`: expected an unsigned integer"),
            "{m}"
        );
        let m = err(r#"{"bits": {"e_stop": {"value": 1, "confidence": 1}}}"#).to_string();
        assert!(m.contains("`bits.e_stop`: expected true or false"), "{m}");
        assert!(!m.contains("untagged"), "{m}");
        assert!(!m.contains(" at line "), "{m}");
    }
}
