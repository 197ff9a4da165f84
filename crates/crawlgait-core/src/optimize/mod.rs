//! Optimizers: problems, solvers (GA, CMA-ES) and the executor that runs them.
//!
//! The pieces are separate, after the design of `argmin` (problem, solver, state, executor,
//! observers):
//!
//! * [`Problem`] ([`problem`]): dimension, [`Bounds`], optional [`LinearEqualities`], and
//!   `evaluate(x) -> Evaluation { cost, violation }`, compared by Deb's feasibility rules;
//! * [`SearchSpace`] ([`search_space`]): the free variables `x = x0 + N z` of the equalities and
//!   the repair onto bounds and equalities;
//! * [`Evaluator`] ([`evaluator`]): parallel, deterministic evaluation that counts and keeps the
//!   best point ever seen, through a hot [`Team`] ([`team`]) of rayon workers for a whole run;
//! * [`Solver`] ([`solver`]): one generation at a time; [`GeneticAlgorithm`] ([`ga`], MATLAB `ga`
//!   defaults) and [`Cmaes`] ([`cmaes`], IPOP-CMA-ES);
//! * [`Executor`] ([`executor`]): the loop, stopping rules ([`TerminationReason`]) and
//!   [`Observer`]s ([`observer`]), returning an [`OptimizationResult`].
//!
//! The module knows nothing of gaits. Randomness comes from one injected, seeded
//! `rand_chacha::ChaCha8Rng`: the same seed gives bit-identical results and histories for any
//! number of rayon threads; only the optional wall-clock time-out is non-deterministic.
//!
//! ```
//! use crawlgait_core::optimize::*;
//! use rand::SeedableRng;
//!
//! struct Sphere(Bounds);
//! impl Problem for Sphere {
//!     type Scratch = ();
//!     fn dimension(&self) -> usize { 3 }
//!     fn bounds(&self) -> &Bounds { &self.0 }
//!     fn scratch(&self) {}
//!     fn evaluate(&self, x: &[f64], _: &mut ()) -> Evaluation {
//!         Evaluation::feasible(x.iter().map(|v| v * v).sum())
//!     }
//! }
//!
//! let problem = Sphere(Bounds::uniform(3, -5.0, 5.0)?);
//! let solver = Cmaes::new(CmaesSettings::default())?;
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! let result = Executor::new(&problem, solver, ExecutorSettings::default()).run(&mut rng)?;
//! assert!(result.evaluation.cost < 1e-10);
//! # Ok::<(), crawlgait_core::Error>(())
//! ```

pub mod cmaes;
pub mod evaluator;
pub mod executor;
pub mod ga;
pub mod observer;
pub mod problem;
pub mod random;
pub mod search_space;
pub mod solver;
pub mod team;
#[cfg(test)]
mod team_tests;
#[cfg(test)]
mod test_problems;
#[cfg(test)]
mod tests;

pub use cmaes::{Cmaes, CmaesSettings};
pub use evaluator::{Evaluator, evaluate_population};
pub use executor::{
    Executor, ExecutorSettings, GenerationRecord, OptimizationResult, TerminationReason,
};
pub use ga::{GaMutation, GaSettings, GeneticAlgorithm};
pub use observer::{HistoryObserver, LogObserver, Observer};
pub use problem::{Bounds, Evaluation, LinearEqualities, Problem};
pub use search_space::{AffineSubspace, SearchSpace};
pub use solver::{Solver, State};
pub use team::{Team, with_team};
