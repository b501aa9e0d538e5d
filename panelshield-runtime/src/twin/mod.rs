//! Device twins: simulated panels that behave as the physical panels do.
//!
//! Each twin ([`vfd`], [`pms`], [`hcu`]) is a hand-written state machine
//! with time, written from the manual clauses of its panel spec — *not*
//! generated from the spec's Trans. Where a twin and the spec's model
//! disagree on a step (a READY lamp that lights two seconds after power-up,
//! a reference that changes with the source selector, a ramp), the runtime
//! gate must notice it. A twin exposes its exact state as a
//! [`Snapshot`] ([`Twin::truth`], the ground truth for judging); the
//! executor sees it only through the [`Perception`] model, via
//! [`TwinDevice`], which implements the executor's [`Device`] interface and
//! injects events:
//!
//! - `trip@T` — the panel's fault at device time `T` s (VFD: drive fault,
//!   PMS: shutdown alarm, HCU: thermostat trip); its cause clears after the
//!   twin's cause duration,
//! - `trip-rate=R` — trips at random, `R` per minute of device time,
//! - `stuck:CONTROL` — the indicator or display `CONTROL` keeps showing the
//!   value it showed at the start (a stuck lamp: perception cannot know),
//! - `nolatch:CONTROL` — the selector or toggle `CONTROL` does not latch:
//!   turned, it springs back.
//!
//! The robot's motions take time ([`motion_time`]); a read takes 0.2 s.

pub mod hcu;
pub mod pms;
pub mod vfd;

use std::collections::{BTreeMap, BTreeSet};

use crate::exec::{Device, DeviceError, Hazard};
use panelshield_ir::{Model, Observation, Panel, Snapshot, Step};
use serde::Serialize;

use crate::perception::{Perception, PerceptionParams};

/// The twins' and perception's seeded generator: SplitMix64, reproducible
/// across platforms.
pub type Rng = panelshield_ir::rand::SplitMix64;

/// A simulated panel.
pub trait Twin: Send {
    /// Simulated seconds since the start.
    fn now(&self) -> f64;
    /// Let `dt` seconds pass (small steps; the device wrapper slices).
    fn advance(&mut self, dt: f64);
    /// The instantaneous effect of one robot action on the panel. A step
    /// the panel has no control for is an error.
    fn apply(&mut self, step: &Step) -> Result<(), String>;
    /// The exact state, in the panel's snapshot vocabulary.
    fn truth(&self) -> Snapshot;
    /// The panel's fault ("trip") happens now.
    fn trip(&mut self);
    /// The hazards seen so far and those of the present state (see
    /// [`Device::hazards`]): written from the panel's clauses and the
    /// twin's physics, never from the spec's rules.
    fn hazards(&self) -> Vec<Hazard>;
}

/// The robot's motion time for a step, in seconds.
pub fn motion_time(step: &Step) -> f64 {
    match step {
        Step::ControlTrigger { .. } => 1.0,
        Step::Selector { .. } | Step::ModeSwitch { .. } => 1.5,
        Step::SetPoint { .. } => 2.0,
        Step::Wait { seconds } => *seconds,
        Step::SafetyCheck { .. } | Step::Observe { .. } => 0.0,
    }
}

/// One injected event.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    /// The panel's fault at a time.
    TripAt {
        /// Device time, s.
        t: f64,
    },
    /// Faults at a rate.
    TripRate {
        /// Per minute.
        per_min: f64,
    },
    /// An indicator or display that does not change.
    Stuck {
        /// The control.
        control: String,
    },
    /// A selector or toggle that does not latch.
    NoLatch {
        /// The control.
        control: String,
    },
}

impl Event {
    /// Parse `trip@T`, `trip-rate=R`, `stuck:CONTROL`, `nolatch:CONTROL`,
    /// checking control names and kinds against the panel.
    pub fn parse(panel: &Panel, s: &str) -> Result<Event, String> {
        let bad = |m: String| format!("--fault `{s}`: {m}");
        let control =
            |name: &str, kinds: &[panelshield_ir::ControlKind]| -> Result<String, String> {
                let id = panel.model.control_id(name).ok_or_else(|| {
                    bad(format!("panel `{}` has no control `{name}`", panel.name()))
                })?;
                let c = panel.model.control(id);
                if !kinds.contains(&c.kind) {
                    return Err(bad(format!(
                        "`{name}` is a {}, expected {}",
                        c.kind.name(),
                        kinds
                            .iter()
                            .map(|k| k.name())
                            .collect::<Vec<_>>()
                            .join(" or ")
                    )));
                }
                Ok(name.to_string())
            };
        let num = |t: &str, what: &str| -> Result<f64, String> {
            t.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .ok_or_else(|| bad(format!("{what} `{t}` is not a non-negative number")))
        };
        use panelshield_ir::ControlKind as K;
        if let Some(t) = s.strip_prefix("trip@") {
            Ok(Event::TripAt { t: num(t, "time")? })
        } else if let Some(r) = s.strip_prefix("trip-rate=") {
            Ok(Event::TripRate {
                per_min: num(r, "rate")?,
            })
        } else if let Some(c) = s.strip_prefix("stuck:") {
            Ok(Event::Stuck {
                control: control(c, &[K::Indicator, K::Display])?,
            })
        } else if let Some(c) = s.strip_prefix("nolatch:") {
            Ok(Event::NoLatch {
                control: control(c, &[K::Selector, K::Toggle])?,
            })
        } else {
            Err(bad(
                "expected trip@SECONDS, trip-rate=PER_MINUTE, stuck:CONTROL or nolatch:CONTROL"
                    .into(),
            ))
        }
    }
}

/// Build the twin of a built-in panel (`vfd`, `pms`, `hcu`) in the state a
/// snapshot describes.
pub fn twin_for(panel: &Panel, snapshot: &Snapshot) -> Result<Box<dyn Twin>, String> {
    match panel.name() {
        "vfd" => Ok(Box::new(vfd::Vfd::from_snapshot(snapshot)?)),
        "pms" => Ok(Box::new(pms::Pms::from_snapshot(snapshot)?)),
        "hcu" => Ok(Box::new(hcu::Hcu::from_snapshot(snapshot)?)),
        other => Err(format!(
            "no device twin for panel `{other}` (twins exist for vfd, pms, hcu)"
        )),
    }
}

/// Counters of one twin run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct TwinStats {
    /// Trips that happened.
    pub trips: usize,
    /// Reads taken.
    pub reads: usize,
    /// Actuations ignored because the control did not latch.
    pub unlatched: usize,
}

/// A twin behind perception, with injected events: the executor's device.
pub struct TwinDevice {
    twin: Box<dyn Twin>,
    perception: Perception,
    model: Model,
    trips_at: Vec<f64>,
    rate_per_s: f64,
    stuck: BTreeMap<String, Snapshot>,
    nolatch: BTreeSet<String>,
    rng: Rng,
    /// Counters.
    pub stats: TwinStats,
}

impl std::fmt::Debug for TwinDevice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TwinDevice")
            .field("panel", &self.model.name())
            .field("t", &self.twin.now())
            .field("stats", &self.stats)
            .finish()
    }
}

const SLICE: f64 = 0.05;
const READ_TIME: f64 = 0.2;

impl TwinDevice {
    /// A twin of `panel` in `snapshot`'s state, perception `params`, events,
    /// all randomness from `seed`.
    pub fn new(
        panel: &Panel,
        snapshot: &Snapshot,
        params: PerceptionParams,
        events: &[Event],
        seed: u64,
    ) -> Result<TwinDevice, String> {
        params.validate()?;
        let twin = twin_for(panel, snapshot)?;
        let mut d = TwinDevice {
            twin,
            perception: Perception::new(&panel.model, params, seed),
            model: panel.model.clone(),
            trips_at: vec![],
            rate_per_s: 0.0,
            stuck: BTreeMap::new(),
            nolatch: BTreeSet::new(),
            rng: Rng::new(seed ^ 0x7419_7a11_0000_0003),
            stats: TwinStats::default(),
        };
        for e in events {
            match e {
                Event::TripAt { t } => d.trips_at.push(*t),
                Event::TripRate { per_min } => d.rate_per_s += per_min / 60.0,
                Event::Stuck { control } => {
                    let shown = d.shown_var(control)?;
                    let frozen = only(&d.twin.truth(), &shown);
                    d.stuck.insert(shown, frozen);
                }
                Event::NoLatch { control } => {
                    d.nolatch.insert(control.clone());
                }
            }
        }
        d.trips_at.sort_by(f64::total_cmp);
        Ok(d)
    }

    fn shown_var(&self, control: &str) -> Result<String, String> {
        let id = self
            .model
            .control_id(control)
            .ok_or_else(|| format!("no control `{control}`"))?;
        let var = self
            .model
            .control(id)
            .shows
            .ok_or_else(|| format!("`{control}` shows no variable"))?;
        Ok(self.model.var(var).name.clone())
    }

    /// The twin's exact state.
    pub fn truth(&self) -> Snapshot {
        self.twin.truth()
    }

    /// What the panel shows (the truth, with stuck indicators frozen).
    pub fn shown(&self) -> Snapshot {
        let mut z = self.twin.truth();
        for (var, frozen) in &self.stuck {
            z.bits.remove(var);
            z.states.remove(var);
            z.readings.remove(var);
            z.bits.extend(frozen.bits.clone());
            z.states.extend(frozen.states.clone());
            z.readings.extend(frozen.readings.clone());
        }
        z
    }

    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.twin.now()
    }

    /// The perception parameters.
    pub fn perception(&self) -> PerceptionParams {
        self.perception.params()
    }

    /// Let `seconds` pass in slices of [`SLICE`]. The number of slices is
    /// counted, not read off a shrinking float (at 1e15 s, `left - 0.05`
    /// is `left`), and a step's wait is at most
    /// [`panelshield_ir::MAX_WAIT_S`], so this ends after at most
    /// `MAX_WAIT_S / SLICE + 1` slices whatever it is given.
    fn pass(&mut self, seconds: f64) {
        let seconds = seconds.clamp(0.0, panelshield_ir::MAX_WAIT_S);
        let max_slices = (seconds / SLICE).ceil() as u64 + 1;
        let mut left = seconds;
        for _ in 0..max_slices {
            if left <= 1e-12 {
                break;
            }
            let dt = left.min(SLICE);
            let t = self.twin.now();
            let mut trip = false;
            while let Some(&at) = self.trips_at.first() {
                if at <= t + dt {
                    self.trips_at.remove(0);
                    trip = true;
                } else {
                    break;
                }
            }
            if self.rate_per_s > 0.0 && self.rng.next_f64() < self.rate_per_s * dt {
                trip = true;
            }
            if trip {
                self.twin.trip();
                self.stats.trips += 1;
            }
            self.twin.advance(dt);
            left -= dt;
        }
    }
}

/// The part of a snapshot about one variable.
fn only(z: &Snapshot, var: &str) -> Snapshot {
    let mut out = Snapshot::default();
    if let Some(o) = z.bits.get(var) {
        out.bits.insert(var.to_string(), o.clone());
    }
    if let Some(o) = z.states.get(var) {
        out.states.insert(var.to_string(), o.clone());
    }
    if let Some(o) = z.readings.get(var) {
        out.readings.insert(var.to_string(), o.clone());
    }
    out
}

impl Device for TwinDevice {
    fn observe(&mut self) -> Result<Snapshot, DeviceError> {
        self.pass(READ_TIME);
        self.stats.reads += 1;
        let shown = self.shown();
        Ok(self.perception.read(&shown))
    }

    fn actuate(&mut self, step: &Step) -> Result<(), DeviceError> {
        let positional = matches!(
            step,
            Step::Selector { .. }
                | Step::ModeSwitch { .. }
                | Step::ControlTrigger {
                    action: panelshield_ir::TriggerAction::Toggle,
                    ..
                }
        );
        let unlatched = positional && step.control().is_some_and(|c| self.nolatch.contains(c));
        if unlatched {
            self.stats.unlatched += 1;
        } else {
            self.twin
                .apply(step)
                .map_err(|reason| DeviceError::Refused {
                    step: step.to_string(),
                    reason,
                })?;
        }
        self.pass(motion_time(step));
        Ok(())
    }

    fn wait(&mut self, seconds: f64) {
        self.pass(seconds);
    }

    fn now(&self) -> f64 {
        self.twin.now()
    }

    fn ground_truth(&self) -> Option<Snapshot> {
        Some(self.twin.truth())
    }

    fn hazards(&self) -> Vec<Hazard> {
        self.twin.hazards()
    }
}

// ------------------------------------------------------------ helpers for twins

/// A bit entry.
pub(crate) fn bit(z: &mut Snapshot, k: &str, v: bool) {
    z.bits.insert(k.to_string(), Observation::Bare(Some(v)));
}

/// A state entry.
pub(crate) fn state(z: &mut Snapshot, k: &str, v: &str) {
    z.states
        .insert(k.to_string(), Observation::Bare(Some(v.to_string())));
}

/// A reading entry.
pub(crate) fn reading(z: &mut Snapshot, k: &str, v: f64) {
    z.readings.insert(k.to_string(), Observation::Bare(Some(v)));
}

/// Read a bit from a snapshot a twin starts from.
pub(crate) fn get_bit(z: &Snapshot, k: &str) -> Result<bool, String> {
    z.bits
        .get(k)
        .and_then(|o| o.parts().0.copied())
        .ok_or_else(|| format!("the twin's start snapshot has no bit `{k}`"))
}

/// Read a state from a snapshot a twin starts from.
pub(crate) fn get_state(z: &Snapshot, k: &str) -> Result<String, String> {
    z.states
        .get(k)
        .and_then(|o| o.parts().0.cloned())
        .ok_or_else(|| format!("the twin's start snapshot has no state `{k}`"))
}

/// Read a reading from a snapshot a twin starts from.
pub(crate) fn get_reading(z: &Snapshot, k: &str) -> Result<f64, String> {
    z.readings
        .get(k)
        .and_then(|o| o.parts().0.copied())
        .ok_or_else(|| format!("the twin's start snapshot has no reading `{k}`"))
}

/// Move `x` toward `target` by at most `rate * dt`.
pub(crate) fn ramp(x: f64, target: f64, rate: f64, dt: f64) -> f64 {
    let d = target - x;
    let m = rate * dt;
    if d.abs() <= m {
        target
    } else {
        x + m * d.signum()
    }
}

/// A step the twin has no control for.
pub(crate) fn unknown_step(panel: &str, step: &Step) -> String {
    format!("the {panel} twin has no control for `{step}`")
}
