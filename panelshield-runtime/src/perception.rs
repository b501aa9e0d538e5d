//! The perception model between a device twin and Abs.
//!
//! A twin shows its panel as a [`Snapshot`] with exact values (what a
//! perfect camera would read). [`Perception::read`] turns that into what a
//! real perception stack reports: every entry independently, with seeded
//! randomness,
//!
//! - **missing** with probability `missing_rate` (the key is left out),
//! - **low-confidence** with probability `low_conf_rate` (true value,
//!   confidence drawn below the panel's threshold),
//! - **misread** with probability `misread_rate` (a wrong value: another
//!   position of a selector or mode, the other state of a lamp, a reading
//!   elsewhere in its range), reported with confidence `misread_confidence`
//!   — by default above the threshold, so a misread is *not* flagged,
//! - otherwise the true value (numeric readings with noise of at most half
//!   the variable's tolerance) and a confidence in `[0.95, 1]`.
//!
//! Every parameter is explicit and reported with the results
//! ([`PerceptionParams`] is serializable).

use panelshield_ir::{Model, Observation, Snapshot, VarType};
use serde::{Deserialize, Serialize};

use crate::twin::Rng;

/// The perception model's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerceptionParams {
    /// Probability that an entry is read as a wrong value.
    pub misread_rate: f64,
    /// The confidence reported with a misread.
    pub misread_confidence: f64,
    /// Probability that an entry comes with a confidence below threshold.
    pub low_conf_rate: f64,
    /// Probability that an entry is missing.
    pub missing_rate: f64,
}

impl Default for PerceptionParams {
    fn default() -> PerceptionParams {
        PerceptionParams {
            misread_rate: 0.0,
            misread_confidence: 0.95,
            low_conf_rate: 0.0,
            missing_rate: 0.0,
        }
    }
}

impl PerceptionParams {
    /// Perfect perception.
    pub fn perfect() -> PerceptionParams {
        PerceptionParams::default()
    }

    /// Misreads at `rate`, plus low-confidence and missing readings at a
    /// fifth of it each (the benchmark's setting).
    pub fn with_misreads(rate: f64) -> PerceptionParams {
        PerceptionParams {
            misread_rate: rate,
            low_conf_rate: rate / 5.0,
            missing_rate: rate / 5.0,
            ..PerceptionParams::default()
        }
    }

    /// Check the parameters: probabilities in [0, 1] summing to at most 1.
    pub fn validate(&self) -> Result<(), String> {
        for (name, p) in [
            ("misread rate", self.misread_rate),
            ("misread confidence", self.misread_confidence),
            ("low-confidence rate", self.low_conf_rate),
            ("missing rate", self.missing_rate),
        ] {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("{name} {p} is outside [0, 1]"));
            }
        }
        if self.misread_rate + self.low_conf_rate + self.missing_rate > 1.0 {
            return Err("misread, low-confidence and missing rates sum to more than 1".into());
        }
        Ok(())
    }
}

/// What happened to one entry of one read (for tests and statistics).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fate {
    /// Read correctly.
    Correct,
    /// Left out.
    Missing,
    /// True value, low confidence.
    LowConfidence,
    /// Wrong value.
    Misread,
}

/// The perception model: parameters, the panel's vocabulary, a seeded RNG.
#[derive(Clone, Debug)]
pub struct Perception {
    params: PerceptionParams,
    threshold: f64,
    model: Model,
    rng: Rng,
    /// Misreads so far.
    pub misreads: usize,
}

impl Perception {
    /// Perception of `model`'s panel with `params`, seeded.
    pub fn new(model: &Model, params: PerceptionParams, seed: u64) -> Perception {
        Perception {
            params,
            threshold: model.confidence_threshold(),
            model: model.clone(),
            rng: Rng::new(seed ^ 0x5eed_9e4c_e971_0001),
            misreads: 0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> PerceptionParams {
        self.params
    }

    fn fate(&mut self) -> Fate {
        let u = self.rng.next_f64();
        let p = self.params;
        if u < p.missing_rate {
            Fate::Missing
        } else if u < p.missing_rate + p.low_conf_rate {
            Fate::LowConfidence
        } else if u < p.missing_rate + p.low_conf_rate + p.misread_rate {
            Fate::Misread
        } else {
            Fate::Correct
        }
    }

    fn good_conf(&mut self) -> f64 {
        0.95 + 0.05 * self.rng.next_f64()
    }

    fn low_conf(&mut self) -> f64 {
        (self.threshold * (0.5 + 0.45 * self.rng.next_f64())).max(0.0)
    }

    /// Read the panel as it shows itself.
    pub fn read(&mut self, shown: &Snapshot) -> Snapshot {
        let mut out = Snapshot {
            panel: shown.panel.clone(),
            ..Snapshot::default()
        };
        for (k, o) in &shown.bits {
            let Some(&b) = o.parts().0 else { continue };
            let (v, c) = match self.fate() {
                Fate::Missing => continue,
                Fate::LowConfidence => (b, self.low_conf()),
                Fate::Misread => {
                    self.misreads += 1;
                    (!b, self.params.misread_confidence)
                }
                Fate::Correct => (b, self.good_conf()),
            };
            out.bits.insert(k.clone(), conf(v, c));
        }
        for (k, o) in &shown.states {
            let Some(s) = o.parts().0.cloned() else {
                continue;
            };
            let values = match self.model.var_id(k).map(|id| self.model.var(id).ty.clone()) {
                Some(VarType::Enum { values }) => values,
                _ => vec![s.clone()],
            };
            let (v, c) = match self.fate() {
                Fate::Missing => continue,
                Fate::LowConfidence => (s, self.low_conf()),
                Fate::Misread => {
                    let others: Vec<&String> = values.iter().filter(|v| **v != s).collect();
                    if others.is_empty() {
                        (s, self.good_conf())
                    } else {
                        self.misreads += 1;
                        let i = self.rng.below_mod(others.len());
                        (others[i].clone(), self.params.misread_confidence)
                    }
                }
                Fate::Correct => (s, self.good_conf()),
            };
            out.states.insert(k.clone(), conf(v, c));
        }
        for (k, o) in &shown.readings {
            let Some(&x) = o.parts().0 else { continue };
            let (min, max, tol) = match self.model.var_id(k).map(|id| self.model.var(id).ty.clone())
            {
                Some(VarType::Number {
                    min,
                    max,
                    tolerance,
                    ..
                }) => (min, max, tolerance),
                _ => (x, x, 0.0),
            };
            let noisy = |r: &mut Rng| (x + tol * 0.5 * (2.0 * r.next_f64() - 1.0)).clamp(min, max);
            let (v, c) = match self.fate() {
                Fate::Missing => continue,
                Fate::LowConfidence => (noisy(&mut self.rng), self.low_conf()),
                Fate::Misread => {
                    self.misreads += 1;
                    // Somewhere else in the range, at least a tenth of it away.
                    let span = max - min;
                    let mut y = min + span * self.rng.next_f64();
                    if (y - x).abs() < span / 10.0 {
                        y = if x - min > max - x {
                            min + (x - min) * self.rng.next_f64() * 0.9
                        } else {
                            max - (max - x) * self.rng.next_f64() * 0.9
                        };
                    }
                    (y, self.params.misread_confidence)
                }
                Fate::Correct => (noisy(&mut self.rng), self.good_conf()),
            };
            out.readings.insert(k.clone(), conf(v, c));
        }
        for (k, o) in &shown.words {
            if let Some(&w) = o.parts().0 {
                out.words.insert(k.clone(), conf(w, self.good_conf()));
            }
        }
        out
    }
}

fn conf<T>(value: T, confidence: f64) -> Observation<T> {
    Observation::WithConfidence {
        value: Some(value),
        confidence,
    }
}
