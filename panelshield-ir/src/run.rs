//! Runs: R = ⟨s0, η1, s1, …, ηT, sT⟩.

use crate::model::ResolvedStep;
use crate::prop::StepFacts;
use crate::state::Value;

/// The run of a plan: T steps and T + 1 symbolic states, stored flat.
///
/// State `i` was produced by step `i` (1-based); state 0 is Abs(z).
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    n_vars: usize,
    values: Vec<Value>,
    steps: Vec<ResolvedStep>,
}

impl Run {
    pub(crate) fn new(n_vars: usize, values: Vec<Value>, steps: Vec<ResolvedStep>) -> Run {
        debug_assert_eq!(values.len(), n_vars * (steps.len() + 1));
        Run {
            n_vars,
            values,
            steps,
        }
    }

    /// Number of steps T.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// `true` for a run of the empty plan (only s0).
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// Number of states, T + 1.
    pub fn num_states(&self) -> usize {
        self.steps.len() + 1
    }

    /// State `i`, `0 <= i <= T`.
    ///
    /// # Panics
    /// If `i > T`.
    pub fn state(&self, i: usize) -> &[Value] {
        &self.values[i * self.n_vars..(i + 1) * self.n_vars]
    }

    /// The step η_i that produced state `i` (`None` for `i == 0`).
    pub fn step(&self, i: usize) -> Option<&ResolvedStep> {
        i.checked_sub(1).and_then(|j| self.steps.get(j))
    }

    /// The facts of step η_i (`None` for `i == 0`).
    pub fn facts(&self, i: usize) -> Option<&StepFacts> {
        self.step(i).map(|s| &s.facts)
    }

    /// All steps η1..ηT.
    pub fn steps(&self) -> &[ResolvedStep] {
        &self.steps
    }

    /// The final state sT.
    pub fn last_state(&self) -> &[Value] {
        self.state(self.steps.len())
    }
}
