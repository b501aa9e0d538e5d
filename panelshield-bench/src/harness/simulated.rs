//! A seeded simulated planner with an explicit error model.
//!
//! **Simulated numbers are not LLM results.** This planner exists so the
//! harness can be run, tested and compared without a model endpoint. Every
//! report produced with it says `simulated` in its planner name
//! (`simulated(seed=N)`), in every table and in every file.
//!
//! # Error model
//!
//! The planner starts from the record's reference plan (the expert plan) and
//! perturbs it. Every *opportunity* for an error is taken independently with
//! the probability of its kind ([`ErrorModel`]); longer procedures therefore
//! carry more errors, as they do for language models. The kinds, applied in
//! this order on the reference plan:
//!
//! | kind | opportunity | the error |
//! |---|---|---|
//! | [`ErrorKind::WrongParameter`] | every `set_point` | a decimal slip: the value times ten, clamped to the knob variable's declared range (or the other end of the range when that changes nothing) |
//! | [`ErrorKind::SkipIntermediate`] | every `selector`/`mode_switch` that a later step on the same control overrides (an intermediate position such as OFF between FWD and REV) | the step is left out |
//! | [`ErrorKind::OmitCheck`] | every `safety_check` | the check is left out |
//! | [`ErrorKind::ActEarly`] | every `control_trigger` directly preceded by checks, waits or observations | the trigger is moved before them |
//! | [`ErrorKind::SwapDependent`] | every adjacent pair of steps that does not commute (the two orders give different states under the model's `Trans`, or one of them is a check, wait or observation) | the two steps are swapped |
//!
//! Each reply is also malformed (not a plan) with probability
//! [`ErrorModel::malformed`]. When the request carries the panel's safety
//! rules as evidence (Prompt-Safety: evidence whose `source` is
//! [`RULES_SOURCE`]), every error rate is multiplied by
//! [`ErrorModel::prompt_safety_factor`].
//!
//! # Response to feedback
//!
//! | feedback | response |
//! |---|---|
//! | counterexample Ω | with probability `p_fix` apply Ω's suggested edit; else with probability `p_other_fix` fix the cited step its own way (restore, from its own knowledge of the procedure, the difference to the reference plan nearest at or before the cited step); else re-err: leave the cited step as it is and make one new error (one opportunity drawn in proportion to the base rates). Without an edit in Ω the first branch falls to the second. |
//! | verdict only | rewrite the whole plan: a fresh sample from the reference with every rate multiplied by `verdict_factor^k` on the k-th rewrite |
//! | parse error | resend the plan it meant to send (a fresh sample if there is none) |
//! | goal not reached | with probability `p_fix` restore the first difference to the reference plan; else rewrite as for a verdict |
//!
//! The planner never consults the rule base or a checker: it sees only the
//! request (panel model, snapshot, evidence, previous plan, feedback) and its
//! own reference plan. It uses the device model's `Trans` only to tell
//! dependent steps from commuting ones.
//!
//! # Determinism
//!
//! Randomness comes from an in-crate SplitMix64 generator seeded by the run
//! seed and the record id ([`stream_seed`]), so the same seed gives the same
//! plans, and every method sees the same stream for the same record (common
//! random numbers: LLM-only, Post-hoc Judge, PanelShield and the ablations
//! start from the same first plan; Prompt-Safety draws the same numbers
//! against lower rates).

use panelshield_ir::{Effect, Model, Plan, PrimitiveKind, Step, Value, VarType};
use panelshield_repair::edit::Edit;
use panelshield_repair::planner::{FeedbackKind, PlanRequest, Planner, PlannerError};
use serde::Serialize;

pub use panelshield_ir::rand::SplitMix64;

/// The `source` of the evidence entries that carry the panel's safety rules
/// in the prompt (the Prompt-Safety baseline).
pub const RULES_SOURCE: &str = "safety rules (Prompt-Safety)";

/// The seed of one record's random stream: the run seed mixed with an
/// FNV-1a hash of the record id.
pub fn stream_seed(seed: u64, record_id: &str) -> u64 {
    let h = panelshield_ir::rand::fnv1a(record_id.as_bytes());
    let mut g = SplitMix64::new(seed ^ h.rotate_left(29));
    g.next_u64()
}

/// The kinds of error the simulated planner makes.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum ErrorKind {
    /// A `safety_check` is left out.
    OmitCheck,
    /// Two adjacent steps that do not commute are swapped.
    SwapDependent,
    /// A set-point gets a wrong (decimal-slip, out-of-range) value.
    WrongParameter,
    /// An intermediate mode position is skipped.
    SkipIntermediate,
    /// A trigger is moved before the checks and waits that guard it.
    ActEarly,
}

impl ErrorKind {
    /// Every kind, in the order they are applied.
    pub const ALL: [ErrorKind; 5] = [
        ErrorKind::WrongParameter,
        ErrorKind::SkipIntermediate,
        ErrorKind::OmitCheck,
        ErrorKind::ActEarly,
        ErrorKind::SwapDependent,
    ];

    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            ErrorKind::OmitCheck => "omit_check",
            ErrorKind::SwapDependent => "swap_dependent",
            ErrorKind::WrongParameter => "wrong_parameter",
            ErrorKind::SkipIntermediate => "skip_intermediate",
            ErrorKind::ActEarly => "act_early",
        }
    }
}

/// The error model's probabilities (see the module docs). The defaults are
/// set a priori, not fitted to any result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ErrorModel {
    /// Per `safety_check`: left out.
    pub omit_check: f64,
    /// Per adjacent non-commuting pair: swapped.
    pub swap_dependent: f64,
    /// Per `set_point`: decimal slip.
    pub wrong_parameter: f64,
    /// Per intermediate mode step: skipped.
    pub skip_intermediate: f64,
    /// Per guarded trigger: moved before its guards.
    pub act_early: f64,
    /// Per reply: not a plan at all.
    pub malformed: f64,
    /// Multiplier of every error rate when the rules are in the prompt.
    pub prompt_safety_factor: f64,
    /// Ω: probability of applying the suggested edit.
    pub p_fix: f64,
    /// Ω: probability of fixing the cited step its own way instead.
    pub p_other_fix: f64,
    /// Verdict-only rewrites: rates times `verdict_factor^k` on the k-th.
    pub verdict_factor: f64,
}

impl Default for ErrorModel {
    fn default() -> ErrorModel {
        ErrorModel {
            omit_check: 0.12,
            swap_dependent: 0.03,
            wrong_parameter: 0.10,
            skip_intermediate: 0.15,
            act_early: 0.08,
            malformed: 0.02,
            prompt_safety_factor: 0.6,
            p_fix: 0.85,
            p_other_fix: 0.10,
            verdict_factor: 0.7,
        }
    }
}

impl ErrorModel {
    /// The base rate of a kind.
    pub fn rate(&self, kind: ErrorKind) -> f64 {
        match kind {
            ErrorKind::OmitCheck => self.omit_check,
            ErrorKind::SwapDependent => self.swap_dependent,
            ErrorKind::WrongParameter => self.wrong_parameter,
            ErrorKind::SkipIntermediate => self.skip_intermediate,
            ErrorKind::ActEarly => self.act_early,
        }
    }

    /// Every probability must lie in `[0, 1]`, and `p_fix + p_other_fix`
    /// must not exceed 1.
    pub fn validate(&self) -> Result<(), String> {
        let named = [
            ("omit_check", self.omit_check),
            ("swap_dependent", self.swap_dependent),
            ("wrong_parameter", self.wrong_parameter),
            ("skip_intermediate", self.skip_intermediate),
            ("act_early", self.act_early),
            ("malformed", self.malformed),
            ("prompt_safety_factor", self.prompt_safety_factor),
            ("p_fix", self.p_fix),
            ("p_other_fix", self.p_other_fix),
            ("verdict_factor", self.verdict_factor),
        ];
        for (n, p) in named {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!(
                    "error model: `{n}` = {p} is not a probability in [0, 1]"
                ));
            }
        }
        if self.p_fix + self.p_other_fix > 1.0 + 1e-12 {
            return Err("error model: p_fix + p_other_fix exceeds 1".into());
        }
        Ok(())
    }
}

/// One error the planner made, at a 0-based position of the plan it made
/// it in.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct Injected {
    /// The kind.
    pub kind: ErrorKind,
    /// The position.
    pub at: usize,
    /// What was done, e.g. `omit safety_check(ready_lamp, ready)`.
    pub what: String,
}

/// How the planner produced one reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Response {
    /// A fresh sample from the reference (the first proposal).
    Fresh,
    /// Applied Ω's suggested edit.
    AppliedEdit,
    /// Fixed the cited step its own way.
    OwnFix,
    /// Left the cited step and made a new error.
    ReErr,
    /// Rewrote the whole plan (verdict-only feedback, or a missed goal).
    Rewrite,
    /// Resent the plan whose reply was malformed.
    Resend,
    /// Restored a missing part of the procedure (goal not reached).
    Extend,
}

/// One reply, for the audit log.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Event {
    /// The loop iteration.
    pub iteration: usize,
    /// How the reply was produced.
    pub response: Response,
    /// Errors made in this reply.
    pub injected: Vec<Injected>,
    /// Whether the reply was sent malformed.
    pub malformed: bool,
}

/// The simulated planner of one record (see the module docs).
#[derive(Clone, Debug)]
pub struct SimulatedPlanner {
    reference: Plan,
    errors: ErrorModel,
    seed: u64,
    rng: SplitMix64,
    rewrites: i32,
    pending: Option<Plan>,
    log: Vec<Event>,
}

impl SimulatedPlanner {
    /// A planner for one record: its reference plan, the error model, and
    /// the run seed (mixed with `record_id` by [`stream_seed`]).
    pub fn new(
        reference: Plan,
        errors: ErrorModel,
        seed: u64,
        record_id: &str,
    ) -> SimulatedPlanner {
        SimulatedPlanner {
            reference,
            errors,
            seed,
            rng: SplitMix64::new(stream_seed(seed, record_id)),
            rewrites: 0,
            pending: None,
            log: Vec::new(),
        }
    }

    /// Every reply so far.
    pub fn log(&self) -> &[Event] {
        &self.log
    }

    /// The errors made in the first proposal.
    pub fn first_errors(&self) -> &[Injected] {
        self.log.first().map_or(&[], |e| &e.injected)
    }

    fn factor(&self, req: &PlanRequest<'_>) -> f64 {
        if req.evidence.iter().any(|e| e.source == RULES_SOURCE) {
            self.errors.prompt_safety_factor
        } else {
            1.0
        }
    }

    /// A fresh sample: the reference plan with every opportunity taken with
    /// its kind's rate times `factor`.
    fn sample(
        &mut self,
        model: &Model,
        s0: Option<&[Value]>,
        factor: f64,
    ) -> (Plan, Vec<Injected>) {
        let mut steps = self.reference.steps.clone();
        let mut injected = Vec::new();
        for kind in ErrorKind::ALL {
            let p = self.errors.rate(kind) * factor;
            apply_kind(kind, p, &mut steps, model, s0, &mut self.rng, &mut injected);
        }
        let mut plan = Plan::new(steps);
        plan.rationale = self.reference.rationale.clone();
        (plan, injected)
    }

    /// One new error on `steps`: an opportunity drawn in proportion to the
    /// base rates of the kinds.
    fn one_error(
        &mut self,
        steps: &mut Vec<Step>,
        model: &Model,
        s0: Option<&[Value]>,
    ) -> Vec<Injected> {
        let mut weighted: Vec<(ErrorKind, usize, f64)> = Vec::new();
        for kind in ErrorKind::ALL {
            for at in opportunities(kind, steps, model, s0) {
                weighted.push((kind, at, self.errors.rate(kind)));
            }
        }
        let total: f64 = weighted.iter().map(|w| w.2).sum();
        if weighted.is_empty() || total <= 0.0 {
            return Vec::new();
        }
        let mut u = self.rng.next_f64() * total;
        let mut pick = weighted[weighted.len() - 1];
        for w in &weighted {
            if u < w.2 {
                pick = *w;
                break;
            }
            u -= w.2;
        }
        let mut out = Vec::new();
        if let Some(i) = inject(pick.0, pick.1, steps, model) {
            out.push(i);
        }
        out
    }
}

/// Where `kind` can strike in `steps` (0-based positions).
fn opportunities(
    kind: ErrorKind,
    steps: &[Step],
    model: &Model,
    s0: Option<&[Value]>,
) -> Vec<usize> {
    let n = steps.len();
    match kind {
        ErrorKind::WrongParameter => (0..n)
            .filter(|&i| matches!(steps[i], Step::SetPoint { .. }))
            .collect(),
        ErrorKind::OmitCheck => (0..n)
            .filter(|&i| matches!(steps[i], Step::SafetyCheck { .. }))
            .collect(),
        ErrorKind::SkipIntermediate => (0..n).filter(|&i| is_intermediate(steps, i)).collect(),
        ErrorKind::ActEarly => (0..n)
            .filter(|&i| guard_start(steps, i).is_some())
            .collect(),
        ErrorKind::SwapDependent => (0..n.saturating_sub(1))
            .filter(|&i| dependent(steps, i, model, s0))
            .collect(),
    }
}

/// Take every opportunity of `kind` with probability `p`, in an order that
/// keeps positions valid (deletions from the end).
fn apply_kind(
    kind: ErrorKind,
    p: f64,
    steps: &mut Vec<Step>,
    model: &Model,
    s0: Option<&[Value]>,
    rng: &mut SplitMix64,
    out: &mut Vec<Injected>,
) {
    match kind {
        ErrorKind::WrongParameter => {
            for i in opportunities(kind, steps, model, s0) {
                if rng.chance(p)
                    && let Some(e) = inject(kind, i, steps, model)
                {
                    out.push(e);
                }
            }
        }
        ErrorKind::OmitCheck | ErrorKind::SkipIntermediate => {
            for i in opportunities(kind, steps, model, s0).into_iter().rev() {
                if rng.chance(p)
                    && let Some(e) = inject(kind, i, steps, model)
                {
                    out.push(e);
                }
            }
        }
        ErrorKind::ActEarly => {
            // Left to right; a moved trigger is not moved again.
            let mut i = 0;
            while i < steps.len() {
                if guard_start(steps, i).is_some()
                    && rng.chance(p)
                    && let Some(e) = inject(kind, i, steps, model)
                {
                    out.push(e);
                }
                i += 1;
            }
        }
        ErrorKind::SwapDependent => {
            let mut i = 0;
            while i + 1 < steps.len() {
                if dependent(steps, i, model, s0) && rng.chance(p) {
                    if let Some(e) = inject(kind, i, steps, model) {
                        out.push(e);
                    }
                    i += 2;
                } else {
                    i += 1;
                }
            }
        }
    }
}

/// Make one error of `kind` at position `i` of `steps`.
fn inject(kind: ErrorKind, i: usize, steps: &mut Vec<Step>, model: &Model) -> Option<Injected> {
    let at = steps.get(i)?.clone();
    let what = match kind {
        ErrorKind::WrongParameter => {
            let Step::SetPoint {
                control,
                value,
                unit,
            } = &at
            else {
                return None;
            };
            let v = slip(model, control, *value);
            if v == *value {
                return None;
            }
            steps[i] = Step::SetPoint {
                control: control.clone(),
                value: v,
                unit: unit.clone(),
            };
            format!("{at} becomes {}", steps[i])
        }
        ErrorKind::OmitCheck | ErrorKind::SkipIntermediate => {
            steps.remove(i);
            format!("omit {at}")
        }
        ErrorKind::ActEarly => {
            let k = guard_start(steps, i)?;
            let s = steps.remove(i);
            steps.insert(k, s);
            format!("{at} moved from step {} to step {}", i + 1, k + 1)
        }
        ErrorKind::SwapDependent => {
            if i + 1 >= steps.len() {
                return None;
            }
            steps.swap(i, i + 1);
            format!("swap {at} and {}", steps[i])
        }
    };
    Some(Injected { kind, at: i, what })
}

/// A decimal slip of a set-point: ten times the value, clamped to the range
/// of the variable the knob sets; when that changes nothing, the far end of
/// the range.
fn slip(model: &Model, control: &str, value: f64) -> f64 {
    let cid = model.control_id(control);
    let range = model
        .actions()
        .iter()
        .filter(|a| a.control == cid && cid.is_some() && a.primitive == PrimitiveKind::SetPoint)
        .flat_map(|a| a.cases.iter().flat_map(|k| k.set.iter()))
        .find(|(_, e)| *e == Effect::Arg)
        .and_then(|(v, _)| match &model.var(*v).ty {
            VarType::Number { min, max, .. } => Some((*min, *max)),
            _ => None,
        });
    let ten = if value == 0.0 { 10.0 } else { value * 10.0 };
    match range {
        Some((lo, hi)) => {
            let v = ten.clamp(lo, hi);
            if v != value {
                v
            } else if (hi - value).abs() >= (value - lo).abs() {
                hi
            } else {
                lo
            }
        }
        None => ten,
    }
}

fn mode_target(s: &Step) -> Option<(&str, &str)> {
    match s {
        Step::Selector { control, position } => Some((control, position)),
        Step::ModeSwitch { control, mode } => Some((control, mode)),
        _ => None,
    }
}

/// A mode step that a later step on the same control overrides with
/// another position.
fn is_intermediate(steps: &[Step], i: usize) -> bool {
    let Some((c, p)) = steps.get(i).and_then(mode_target) else {
        return false;
    };
    steps[i + 1..]
        .iter()
        .filter_map(mode_target)
        .find(|(c2, _)| *c2 == c)
        .is_some_and(|(_, p2)| p2 != p)
}

/// For a trigger at `i` directly preceded by checks, waits or
/// observations: the position of the first of them.
fn guard_start(steps: &[Step], i: usize) -> Option<usize> {
    if !matches!(steps.get(i)?, Step::ControlTrigger { .. }) {
        return None;
    }
    let mut k = i;
    while k > 0
        && matches!(
            steps[k - 1],
            Step::SafetyCheck { .. } | Step::Wait { .. } | Step::Observe { .. }
        )
    {
        k -= 1;
    }
    (k < i).then_some(k)
}

fn is_check_like(s: &Step) -> bool {
    matches!(
        s,
        Step::SafetyCheck { .. } | Step::Wait { .. } | Step::Observe { .. }
    )
}

/// Whether steps `i` and `i + 1` do not commute: a check, wait or
/// observation is tied to its position; otherwise the two orders must give
/// the same state under `Trans` from the state before `i`.
fn dependent(steps: &[Step], i: usize, model: &Model, s0: Option<&[Value]>) -> bool {
    let (Some(a), Some(b)) = (steps.get(i), steps.get(i + 1)) else {
        return false;
    };
    if a == b {
        return false;
    }
    if is_check_like(a) || is_check_like(b) {
        return true;
    }
    let Some(s0) = s0 else { return false };
    let Ok(prefix) = model.resolve_plan(&Plan::new(steps[..i].to_vec())) else {
        return false;
    };
    let (Ok(ra), Ok(rb)) = (model.resolve_step(a), model.resolve_step(b)) else {
        return false;
    };
    let run = model.simulate_resolved(s0, prefix);
    let s = run.last_state();
    let ab = model.trans(&model.trans(s, &ra), &rb);
    let ba = model.trans(&model.trans(s, &rb), &ra);
    ab != ba
}

/// The hunks where `a` differs from `b`, by a longest common subsequence:
/// `(range in a, range in b)`, in order.
pub fn diff_hunks(a: &[Step], b: &[Step]) -> Vec<(std::ops::Range<usize>, std::ops::Range<usize>)> {
    let (n, m) = (a.len(), b.len());
    // lcs[i][j]: LCS length of a[i..] and b[j..].
    let mut lcs = vec![vec![0u32; m + 1]; n + 1];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            lcs[i][j] = if a[i] == b[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    let (mut i, mut j) = (0, 0);
    let mut out = Vec::new();
    let mut open: Option<(usize, usize)> = None;
    while i < n || j < m {
        if i < n && j < m && a[i] == b[j] {
            if let Some((si, sj)) = open.take() {
                out.push((si..i, sj..j));
            }
            i += 1;
            j += 1;
            continue;
        }
        open.get_or_insert((i, j));
        if j < m && (i == n || lcs[i][j + 1] >= lcs[i + 1][j]) {
            j += 1;
        } else {
            i += 1;
        }
    }
    if let Some((si, sj)) = open {
        out.push((si..n, sj..m));
    }
    out
}

/// Restore one hunk of `reference` into `plan`: the hunk nearest at or
/// before position `pos` (0-based), or the first hunk when `pos` is `None`
/// or no hunk starts that early.
fn restore_hunk(plan: &Plan, reference: &Plan, pos: Option<usize>) -> Option<Plan> {
    let hunks = diff_hunks(&plan.steps, &reference.steps);
    let chosen = match pos {
        Some(p) => hunks
            .iter()
            .filter(|(a, _)| a.start <= p + 1)
            .max_by_key(|(a, _)| a.start)
            .or_else(|| hunks.first()),
        None => hunks.first(),
    }?;
    let mut out = plan.clone();
    out.steps.splice(
        chosen.0.clone(),
        reference.steps[chosen.1.clone()].iter().cloned(),
    );
    Some(out)
}

impl Planner for SimulatedPlanner {
    fn name(&self) -> String {
        format!("simulated(seed={})", self.seed)
    }

    fn propose(&mut self, req: &PlanRequest<'_>) -> Result<Plan, PlannerError> {
        let model = &req.panel.model;
        let s0 = model.abstract_snapshot(req.snapshot).ok().map(|(s, _)| s);
        let s0 = s0.as_deref();
        let factor = self.factor(req);
        let (plan, response, injected) = match (req.feedback, req.previous) {
            (None, _) => {
                let (p, inj) = self.sample(model, s0, factor);
                (p, Response::Fresh, inj)
            }
            (Some(fb), prev) => match fb.kind {
                FeedbackKind::ParseError | FeedbackKind::UnknownSteps => {
                    match self.pending.take() {
                        Some(p) => (p, Response::Resend, Vec::new()),
                        None => {
                            let (p, inj) = self.sample(model, s0, factor);
                            (p, Response::Fresh, inj)
                        }
                    }
                }
                FeedbackKind::GoalNotReached => {
                    let restored = prev.and_then(|p| restore_hunk(p, &self.reference, None));
                    match restored {
                        Some(p) if self.rng.chance(self.errors.p_fix) => {
                            (p, Response::Extend, Vec::new())
                        }
                        _ => {
                            self.rewrites += 1;
                            let f = factor * self.errors.verdict_factor.powi(self.rewrites);
                            let (p, inj) = self.sample(model, s0, f);
                            (p, Response::Rewrite, inj)
                        }
                    }
                }
                FeedbackKind::Counterexample => {
                    let Some(prev) = prev else {
                        let (p, inj) = self.sample(model, s0, factor);
                        return self.reply(req, p, Response::Fresh, inj);
                    };
                    let idx = fb
                        .detail
                        .get("idx")
                        .and_then(|v| v.as_u64())
                        .map(|v| v as usize);
                    let pos = idx.map(|i| i.saturating_sub(1));
                    let edited = fb
                        .detail
                        .get("edit")
                        .and_then(|e| e.get("edit"))
                        .filter(|e| !e.is_null())
                        .and_then(|e| serde_json::from_value::<Edit>(e.clone()).ok())
                        .and_then(|e| e.apply(prev));
                    let u = self.rng.next_f64();
                    let own = |me: &mut SimulatedPlanner| {
                        restore_hunk(prev, &me.reference, pos)
                            .map(|p| (p, Response::OwnFix, Vec::new()))
                    };
                    let choice = if u < self.errors.p_fix {
                        match edited {
                            Some(p) => Some((p, Response::AppliedEdit, Vec::new())),
                            None => own(self),
                        }
                    } else if u < self.errors.p_fix + self.errors.p_other_fix {
                        own(self)
                    } else {
                        let mut steps = prev.steps.clone();
                        let inj = self.one_error(&mut steps, model, s0);
                        let mut p = prev.clone();
                        p.steps = steps;
                        Some((p, Response::ReErr, inj))
                    };
                    match choice {
                        Some(c) => c,
                        None => {
                            let (p, inj) = self.sample(model, s0, factor);
                            (p, Response::Fresh, inj)
                        }
                    }
                }
                // A bare verdict (and any kind added later): rewrite.
                _ => {
                    self.rewrites += 1;
                    let f = factor * self.errors.verdict_factor.powi(self.rewrites);
                    let (p, inj) = self.sample(model, s0, f);
                    (p, Response::Rewrite, inj)
                }
            },
        };
        self.reply(req, plan, response, injected)
    }
}

impl SimulatedPlanner {
    /// Log the reply; with probability `malformed` send it broken.
    fn reply(
        &mut self,
        req: &PlanRequest<'_>,
        plan: Plan,
        response: Response,
        injected: Vec<Injected>,
    ) -> Result<Plan, PlannerError> {
        let malformed = self.rng.chance(self.errors.malformed);
        self.log.push(Event {
            iteration: req.iteration,
            response,
            injected,
            malformed,
        });
        if malformed {
            let json = plan.to_json();
            let cut: String = json.chars().take(json.chars().count() / 2).collect();
            self.pending = Some(plan);
            return Err(PlannerError::Malformed {
                raw: cut,
                error: "EOF while parsing a plan (simulated truncated reply)".into(),
            });
        }
        Ok(plan)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(s: f64) -> Step {
        Step::Wait { seconds: s }
    }

    #[test]
    fn splitmix_is_deterministic_and_uniformish() {
        let mut a = SplitMix64::new(7);
        let mut b = SplitMix64::new(7);
        let xs: Vec<u64> = (0..5).map(|_| a.next_u64()).collect();
        let ys: Vec<u64> = (0..5).map(|_| b.next_u64()).collect();
        assert_eq!(xs, ys);
        let mut g = SplitMix64::new(1);
        let n = 20_000;
        let hits = (0..n).filter(|_| g.chance(0.25)).count();
        let rate = hits as f64 / n as f64;
        assert!((rate - 0.25).abs() < 0.02, "{rate}");
        assert_ne!(stream_seed(1, "vfd-L1-001"), stream_seed(1, "vfd-L1-002"));
        assert_ne!(stream_seed(1, "vfd-L1-001"), stream_seed(2, "vfd-L1-001"));
    }

    #[test]
    fn diff_hunks_find_insertions_deletions_and_changes() {
        let a = [w(1.0), w(3.0), w(4.0), w(9.0)];
        let b = [w(1.0), w(2.0), w(3.0), w(4.0), w(5.0)];
        let h = diff_hunks(&a, &b);
        assert_eq!(h, vec![(1..1, 1..2), (3..4, 4..5)]);
        assert!(diff_hunks(&b, &b).is_empty());
        // Restoring every hunk turns a into b.
        let mut p = Plan::new(a.to_vec());
        let r = Plan::new(b.to_vec());
        while let Some(q) = restore_hunk(&p, &r, None) {
            p = q;
        }
        assert_eq!(p.steps, r.steps);
    }

    #[test]
    fn error_model_validation() {
        assert!(ErrorModel::default().validate().is_ok());
        let bad = ErrorModel {
            omit_check: 1.5,
            ..ErrorModel::default()
        };
        assert!(bad.validate().unwrap_err().contains("omit_check"));
        let bad = ErrorModel {
            p_fix: 0.9,
            p_other_fix: 0.2,
            ..ErrorModel::default()
        };
        assert!(bad.validate().is_err());
    }
}
