//! The solver interface (one generation at a time) and the state the executor keeps between
//! generations.

use std::time::Duration;

use rand_chacha::ChaCha8Rng;

use super::evaluator::Evaluator;
use super::executor::TerminationReason;
use super::problem::{Evaluation, Problem};
use crate::Result;

/// The run's state after a generation, shown to observers and to [`Solver::terminate`].
#[derive(Debug, Clone)]
pub struct State {
    /// Generations done (0 after initialisation).
    pub generation: u64,
    /// Cost evaluations so far.
    pub evaluations: u64,
    /// The best point seen so far (problem variables).
    pub best_x: Vec<f64>,
    /// Its evaluation (best feasible if any, else least violating).
    pub best: Evaluation,
    /// The mean of the finite costs evaluated in this generation (NaN if none).
    pub mean_cost: f64,
    /// Their median (NaN if none).
    pub median_cost: f64,
    /// Which run of a restarting solver the generation belongs to (0 = the first; CMA-ES's IPOP
    /// restarts count up).
    pub run: u64,
    /// Generations since the best point last improved.
    pub stall_generations: u64,
    /// The best evaluation after each generation, index = generation.
    pub best_history: Vec<Evaluation>,
    /// Wall-clock time since the start (the only non-deterministic field).
    pub elapsed: Duration,
}

/// An optimisation algorithm, driven one generation at a time by the
/// [`Executor`](super::executor::Executor).
///
/// All randomness comes from the `rng` argument and all evaluation goes through the
/// [`Evaluator`], so a solver is deterministic for a seed whatever the thread count.
pub trait Solver<P: Problem> {
    /// A short name for logs ("ga", "cmaes").
    fn name(&self) -> &'static str;

    /// Checks settings against the problem, builds and evaluates the initial population.
    fn initialize(&mut self, evaluator: &mut Evaluator<'_, P>, rng: &mut ChaCha8Rng) -> Result<()>;

    /// Runs one generation: create, evaluate and select new candidates.
    fn step(&mut self, evaluator: &mut Evaluator<'_, P>, rng: &mut ChaCha8Rng) -> Result<()>;

    /// Which run the last generation belonged to, for a solver that restarts (default 0).
    fn run_index(&self) -> u64 {
        0
    }

    /// The solver's own stopping rules, checked after each generation.
    fn terminate(&self, _state: &State) -> Option<TerminationReason> {
        None
    }
}

/// The relative change `|new - old| / max(1, |old|)` between two successive best evaluations,
/// measured on the violation while either is infeasible, else on the cost.
pub fn relative_change(old: &Evaluation, new: &Evaluation) -> f64 {
    let (a, b) = if old.is_feasible() && new.is_feasible() {
        (old.cost, new.cost)
    } else {
        (old.violation, new.violation)
    };
    if a.to_bits() == b.to_bits() {
        // Covers equal infinities, whose difference would be NaN.
        return 0.0;
    }
    let change = (b - a).abs() / a.abs().max(1.0);
    if change.is_nan() {
        f64::INFINITY
    } else {
        change
    }
}
