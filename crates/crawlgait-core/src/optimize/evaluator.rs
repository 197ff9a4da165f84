//! Evaluating populations: in parallel (a hot [`Team`] during a run, or one rayon `par_chunks`
//! per call), counted, and keeping the best point ever seen.
//!
//! Every point's [`Evaluation`] depends on that point only (the scratch is workspace), and the
//! results are written to the point's own slot, so the outcome is bit-identical whatever the
//! number of threads. Book-keeping (counting, best point, statistics) runs sequentially in
//! population order after the parallel part.

use rayon::prelude::*;

use super::problem::{Evaluation, Problem};
use super::search_space::SearchSpace;
use super::team::Team;

/// Evaluates the `results.len()` points stored row after row in `points` (each
/// `problem.dimension()` long) in parallel, one scratch per rayon task; `scratches` is grown as
/// needed and reused across calls. Evaluations are [`Evaluation::sanitized`].
///
/// Each call wakes the rayon pool anew; for many populations in a row (an optimizer run) a
/// [`Team`] from [`with_team`](super::team::with_team) dispatches far faster.
pub fn evaluate_population<P: Problem>(
    problem: &P,
    points: &[f64],
    results: &mut [Evaluation],
    scratches: &mut Vec<P::Scratch>,
    parallel: bool,
) {
    let dimension = problem.dimension();
    let count = results.len();
    debug_assert_eq!(points.len(), count * dimension);
    if count == 0 {
        return;
    }
    let threads = if parallel {
        rayon::current_num_threads()
    } else {
        1
    };
    if threads <= 1 || count < 2 {
        if scratches.is_empty() {
            scratches.push(problem.scratch());
        }
        let scratch = &mut scratches[0];
        for (x, result) in points.chunks_exact(dimension).zip(results.iter_mut()) {
            *result = problem.evaluate(x, scratch).sanitized();
        }
        return;
    }
    // A few tasks per thread for load balance; the split never changes the results.
    let rows_per_task = count.div_ceil(threads * 4).max(1);
    let tasks = count.div_ceil(rows_per_task);
    while scratches.len() < tasks {
        scratches.push(problem.scratch());
    }
    points
        .par_chunks(rows_per_task * dimension)
        .zip(results.par_chunks_mut(rows_per_task))
        .zip(scratches.par_iter_mut())
        .for_each(|((chunk, chunk_results), scratch)| {
            for (x, result) in chunk.chunks_exact(dimension).zip(chunk_results.iter_mut()) {
                *result = problem.evaluate(x, scratch).sanitized();
            }
        });
}

/// How an [`Evaluator`] evaluates populations.
enum Backend<'a, P: Problem> {
    /// [`evaluate_population`]: one rayon call per population.
    Rayon {
        scratches: Vec<P::Scratch>,
        parallel: bool,
    },
    /// A hot team for the length of a run.
    Team(Team<'a, P>),
}

/// What solvers evaluate through: the problem, its [`SearchSpace`], the evaluation count and the
/// best point seen so far.
pub struct Evaluator<'a, P: Problem> {
    problem: &'a P,
    space: SearchSpace,
    backend: Backend<'a, P>,
    evaluations: u64,
    best_x: Vec<f64>,
    best: Evaluation,
    generation_cost_sum: f64,
    generation_cost_count: u64,
    /// The finite costs of the generation, for its median.
    generation_costs: Vec<f64>,
}

impl<'a, P: Problem> Evaluator<'a, P> {
    /// An evaluator for `problem` searching `space` through [`evaluate_population`]; `parallel`
    /// enables rayon.
    pub fn new(problem: &'a P, space: SearchSpace, parallel: bool) -> Self {
        Self::with_backend(
            problem,
            space,
            Backend::Rayon {
                scratches: Vec::new(),
                parallel,
            },
        )
    }

    /// An evaluator for the team's problem searching `space` through `team` (what
    /// [`Executor::run`](super::executor::Executor::run) uses). Results are the same bits as with
    /// [`Evaluator::new`].
    pub fn with_team(space: SearchSpace, team: Team<'a, P>) -> Self {
        Self::with_backend(team.problem(), space, Backend::Team(team))
    }

    fn with_backend(problem: &'a P, space: SearchSpace, backend: Backend<'a, P>) -> Self {
        let dimension = space.dimension();
        Evaluator {
            problem,
            space,
            backend,
            evaluations: 0,
            best_x: vec![f64::NAN; dimension],
            best: Evaluation::worst(),
            generation_cost_sum: 0.0,
            generation_cost_count: 0,
            generation_costs: Vec::new(),
        }
    }

    /// The problem.
    pub fn problem(&self) -> &P {
        self.problem
    }

    /// The search space (bounds, equalities, free variables, repair).
    pub fn space(&self) -> &SearchSpace {
        &self.space
    }

    /// Evaluates the points stored row after row in `points` (problem variables), adding the
    /// [`SearchSpace::structural_violation`] to each problem violation, and updates the count and
    /// the best point (the first of equals wins).
    pub fn evaluate(&mut self, points: &[f64], results: &mut [Evaluation]) {
        match &mut self.backend {
            Backend::Rayon {
                scratches,
                parallel,
            } => evaluate_population(self.problem, points, results, scratches, *parallel),
            Backend::Team(team) => team.evaluate(points, results),
        }
        let dimension = self.space.dimension();
        for (x, result) in points.chunks_exact(dimension).zip(results.iter_mut()) {
            let structural = self.space.structural_violation(x);
            if structural > 0.0 {
                result.violation += structural;
            }
            if result.cost.is_finite() {
                self.generation_cost_sum += result.cost;
                self.generation_cost_count += 1;
                self.generation_costs.push(result.cost);
            }
            if result.better_than(&self.best) {
                self.best = *result;
                self.best_x.copy_from_slice(x);
            }
        }
        self.evaluations += results.len() as u64;
    }

    /// Evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// The best point seen so far (NaN before any evaluation).
    pub fn best_x(&self) -> &[f64] {
        &self.best_x
    }

    /// The best evaluation seen so far by Deb's rules: the best feasible one if any point was
    /// ever feasible, else the least violating.
    pub fn best(&self) -> Evaluation {
        self.best
    }

    /// The mean and the median of the finite costs evaluated since the last call (NaN if
    /// none), and resets them.
    pub(crate) fn take_generation_costs(&mut self) -> GenerationCosts {
        let mean = if self.generation_cost_count == 0 {
            f64::NAN
        } else {
            self.generation_cost_sum / self.generation_cost_count as f64
        };
        let median = median(&mut self.generation_costs);
        self.generation_cost_sum = 0.0;
        self.generation_cost_count = 0;
        self.generation_costs.clear();
        GenerationCosts { mean, median }
    }
}

/// The mean and median of a generation's finite costs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GenerationCosts {
    pub mean: f64,
    pub median: f64,
}

/// The median of `values` (reordered; NaN when empty): the middle one, or the mean of the two
/// middle ones.
pub(crate) fn median(values: &mut [f64]) -> f64 {
    let n = values.len();
    if n == 0 {
        return f64::NAN;
    }
    let (_, upper, _) = values.select_nth_unstable_by(n / 2, f64::total_cmp);
    let upper = *upper;
    if n % 2 == 1 {
        return upper;
    }
    let lower = values[..n / 2]
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    0.5 * (lower + upper)
}

#[cfg(test)]
mod median_tests {
    use super::median;

    #[test]
    fn the_median_of_odd_and_even_counts() {
        assert!(median(&mut []).is_nan());
        assert_eq!(median(&mut [3.0]).to_bits(), 3.0f64.to_bits());
        assert_eq!(median(&mut [5.0, 1.0, 4.0]).to_bits(), 4.0f64.to_bits());
        assert_eq!(
            median(&mut [5.0, 1.0, 4.0, 2.0]).to_bits(),
            3.0f64.to_bits()
        );
        // Against sorting, on many lengths.
        for n in 1..40usize {
            let mut v: Vec<f64> = (0..n).map(|k| ((k * 7919) % 101) as f64 - 50.0).collect();
            let mut sorted = v.clone();
            sorted.sort_by(f64::total_cmp);
            let expected = if n % 2 == 1 {
                sorted[n / 2]
            } else {
                0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
            };
            assert_eq!(median(&mut v).to_bits(), expected.to_bits(), "{n}");
        }
    }
}
