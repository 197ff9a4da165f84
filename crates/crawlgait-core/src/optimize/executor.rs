//! The executor: runs a [`Solver`] on a [`Problem`] generation by generation, tells the observers,
//! and stops on the first rule that fires.
//!
//! Every stopping rule is deterministic for a given seed except the wall-clock
//! [`ExecutorSettings::timeout`].

use std::fmt;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::evaluator::Evaluator;
use super::observer::Observer;
use super::problem::{Evaluation, Problem};
use super::search_space::SearchSpace;
use super::solver::{Solver, State};
use super::team::with_team;
use crate::{Error, Result};

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TerminationReason {
    /// The generation limit (solver's or executor's) was reached.
    MaxGenerations,
    /// The best point did not improve for the stall window.
    Stall,
    /// The average relative change of the best over the stall window fell to the tolerance.
    FunctionTolerance,
    /// The evaluation budget was used up.
    MaxEvaluations,
    /// The wall-clock limit passed (non-deterministic).
    Timeout,
    /// A feasible point reached the target cost.
    Target,
    /// The solver's own convergence tests fired and it has no restarts left.
    Converged,
    /// An observer asked to stop.
    Interrupted,
}

impl fmt::Display for TerminationReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TerminationReason::MaxGenerations => "maximum generations reached",
            TerminationReason::Stall => "no improvement over the stall generations",
            TerminationReason::FunctionTolerance => {
                "average relative change of the best below the function tolerance"
            }
            TerminationReason::MaxEvaluations => "maximum evaluations reached",
            TerminationReason::Timeout => "time-out",
            TerminationReason::Target => "target cost reached",
            TerminationReason::Converged => "solver converged",
            TerminationReason::Interrupted => "interrupted by an observer",
        })
    }
}

/// Limits that apply to every solver (each solver adds its own rules, e.g. the GA's stall test).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExecutorSettings {
    /// Stop after this many generations (default: none beyond the solver's own).
    pub max_generations: Option<u64>,
    /// Stop once this many evaluations are done, checked after each generation, so a run may
    /// exceed it by less than one generation (default: none).
    pub max_evaluations: Option<u64>,
    /// Stop once a feasible point costs at most this (default: none).
    pub target_cost: Option<f64>,
    /// Wall-clock limit, checked after each generation; the only non-deterministic rule
    /// (default: none).
    pub timeout: Option<Duration>,
    /// Evaluate populations in parallel on the rayon pool (default: true), with a hot
    /// [`Team`](super::team::Team) of `rayon::current_num_threads()` threads kept for the whole
    /// run. Results are identical either way.
    pub parallel: bool,
}

impl Default for ExecutorSettings {
    fn default() -> Self {
        ExecutorSettings {
            max_generations: None,
            max_evaluations: None,
            target_cost: None,
            timeout: None,
            parallel: true,
        }
    }
}

impl ExecutorSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        if let Some(target) = self.target_cost.filter(|t| t.is_nan()) {
            return Err(Error::NonFinite {
                field: "target_cost".to_string(),
                value: target,
            });
        }
        if self.max_evaluations == Some(0) {
            return Err(Error::invalid_parameter(
                "max_evaluations",
                0,
                "must be at least 1",
            ));
        }
        Ok(())
    }
}

/// One line of a run's history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GenerationRecord {
    /// The generation (0 = initial population).
    pub generation: u64,
    /// Evaluations so far.
    pub evaluations: u64,
    /// The best cost so far.
    pub best_cost: f64,
    /// The mean of the finite costs evaluated in this generation (NaN if none).
    pub mean_cost: f64,
    /// Their median (NaN if none).
    pub median_cost: f64,
    /// Which run of a restarting solver (CMA-ES's IPOP restarts) the generation belongs to.
    pub run: u64,
    /// The violation of the best point so far.
    pub best_violation: f64,
    /// Generations since the best last improved.
    pub stall_generations: u64,
}

impl GenerationRecord {
    /// The record of a state.
    pub fn from_state(state: &State) -> Self {
        GenerationRecord {
            generation: state.generation,
            evaluations: state.evaluations,
            best_cost: state.best.cost,
            mean_cost: state.mean_cost,
            median_cost: state.median_cost,
            run: state.run,
            best_violation: state.best.violation,
            stall_generations: state.stall_generations,
        }
    }
}

/// The outcome of a run. Infeasibility is a status here (`evaluation.violation > 0`), not an
/// error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimizationResult {
    /// The solver's name.
    pub solver: String,
    /// The best point (problem variables): the best feasible one if any was ever seen, else the
    /// least violating.
    pub x: Vec<f64>,
    /// Its evaluation.
    pub evaluation: Evaluation,
    /// Generations done.
    pub generations: u64,
    /// Evaluations done.
    pub evaluations: u64,
    /// Why the run stopped.
    pub termination: TerminationReason,
    /// One record per generation, from generation 0.
    pub history: Vec<GenerationRecord>,
    /// Wall-clock duration (non-deterministic; everything else is determined by the seed).
    pub elapsed: Duration,
}

impl OptimizationResult {
    /// Whether the returned point satisfies every constraint.
    pub fn is_feasible(&self) -> bool {
        self.evaluation.is_feasible()
    }
}

/// Runs a solver on a problem: `Executor::new(problem, solver, settings).observe(o).run(rng)`.
pub struct Executor<'a, P: Problem, S: Solver<P>> {
    problem: &'a P,
    solver: S,
    settings: ExecutorSettings,
    observers: Vec<Box<dyn Observer + 'a>>,
}

impl<'a, P: Problem, S: Solver<P>> Executor<'a, P, S> {
    /// An executor for `solver` on `problem`.
    pub fn new(problem: &'a P, solver: S, settings: ExecutorSettings) -> Self {
        Executor {
            problem,
            solver,
            settings,
            observers: Vec::new(),
        }
    }

    /// Adds an observer (pass `&mut observer` to keep it and read it after the run).
    pub fn observe(mut self, observer: impl Observer + 'a) -> Self {
        self.observers.push(Box::new(observer));
        self
    }

    /// Runs to the first stopping rule. Errors only for invalid settings or problem definitions.
    ///
    /// With [`ExecutorSettings::parallel`] and more than one rayon thread, a hot
    /// [`Team`](super::team::Team) evaluates every generation; a panic in the problem's evaluation
    /// propagates from here whichever thread it happened on.
    pub fn run(mut self, rng: &mut ChaCha8Rng) -> Result<OptimizationResult> {
        self.settings.validate()?;
        let start = Instant::now();
        let space = SearchSpace::new(self.problem)?;
        let problem = self.problem;
        with_team(problem, self.settings.parallel, |team| {
            self.run_with(Evaluator::with_team(space, team), rng, start)
        })
    }

    fn run_with(
        &mut self,
        mut evaluator: Evaluator<'_, P>,
        rng: &mut ChaCha8Rng,
        start: Instant,
    ) -> Result<OptimizationResult> {
        self.solver.initialize(&mut evaluator, rng)?;
        let costs = evaluator.take_generation_costs();
        let mut state = State {
            generation: 0,
            evaluations: evaluator.evaluations(),
            best_x: evaluator.best_x().to_vec(),
            best: evaluator.best(),
            mean_cost: costs.mean,
            median_cost: costs.median,
            run: self.solver.run_index(),
            stall_generations: 0,
            best_history: vec![evaluator.best()],
            elapsed: start.elapsed(),
        };
        let mut history = vec![GenerationRecord::from_state(&state)];
        let mut termination = self.notify(&state).or_else(|| self.check(&state));
        while termination.is_none() {
            self.solver.step(&mut evaluator, rng)?;
            let best = evaluator.best();
            state.generation += 1;
            state.evaluations = evaluator.evaluations();
            if best.better_than(&state.best) {
                state.stall_generations = 0;
                state.best_x.copy_from_slice(evaluator.best_x());
            } else {
                state.stall_generations += 1;
            }
            state.best = best;
            let costs = evaluator.take_generation_costs();
            state.mean_cost = costs.mean;
            state.median_cost = costs.median;
            state.run = self.solver.run_index();
            state.best_history.push(best);
            state.elapsed = start.elapsed();
            history.push(GenerationRecord::from_state(&state));
            termination = self.notify(&state).or_else(|| self.check(&state));
        }
        let result = OptimizationResult {
            solver: self.solver.name().to_string(),
            x: state.best_x.clone(),
            evaluation: state.best,
            generations: state.generation,
            evaluations: state.evaluations,
            termination: termination.unwrap_or(TerminationReason::Converged),
            history,
            elapsed: start.elapsed(),
        };
        for observer in &mut self.observers {
            observer.finish(&result);
        }
        Ok(result)
    }

    fn notify(&mut self, state: &State) -> Option<TerminationReason> {
        let mut stop = None;
        for observer in &mut self.observers {
            if observer.observe(state) == ControlFlow::Break(()) {
                stop = Some(TerminationReason::Interrupted);
            }
        }
        stop
    }

    fn check(&self, state: &State) -> Option<TerminationReason> {
        if self
            .settings
            .target_cost
            .is_some_and(|target| state.best.is_feasible() && state.best.cost <= target)
        {
            return Some(TerminationReason::Target);
        }
        if let Some(reason) = self.solver.terminate(state) {
            return Some(reason);
        }
        if self
            .settings
            .max_generations
            .is_some_and(|limit| state.generation >= limit)
        {
            return Some(TerminationReason::MaxGenerations);
        }
        if self
            .settings
            .max_evaluations
            .is_some_and(|limit| state.evaluations >= limit)
        {
            return Some(TerminationReason::MaxEvaluations);
        }
        if self
            .settings
            .timeout
            .is_some_and(|limit| state.elapsed >= limit)
        {
            return Some(TerminationReason::Timeout);
        }
        None
    }
}
