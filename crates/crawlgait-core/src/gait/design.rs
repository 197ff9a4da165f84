//! Designing the closed-chain phase: nominal baselines and optimization of the spline gait.
//!
//! Baselines (seed 4.3): theta3 and theta4 held constant while alpha moves linearly; at the grid
//! centre, at the original code's (16.5, 27.5 deg, outside its own table), and the best feasible
//! constant pair by grid search over the table's nodes. The optimum is the best *feasible* gait
//! (feasibility first, then torque cost), never the smallest penalty sum.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::cost::{CostBreakdown, CostModel, GaitProblem};
use super::spline::Parameterization;
use crate::optimize::{
    Cmaes, CmaesSettings, Executor, ExecutorSettings, GaSettings, GeneticAlgorithm, Observer,
    OptimizationResult,
};
use crate::{Error, Result};

/// The optimizers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OptimizerKind {
    /// The genetic algorithm with MATLAB ga's defaults (the seed's optimizer).
    Ga,
    /// CMA-ES with IPOP restarts.
    Cmaes,
}

impl std::str::FromStr for OptimizerKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "ga" => Ok(Self::Ga),
            "cmaes" | "cma-es" => Ok(Self::Cmaes),
            _ => Err(Error::Unknown {
                kind: "optimizer",
                name: s.to_string(),
                known: "ga, cmaes".into(),
            }),
        }
    }
}

/// The largest population [`OptimizerTuning`] accepts: a population is held in memory twice
/// over (points and children), and a million rows of the gait's 12 parameters is already
/// 200 MB.
pub const MAX_POPULATION: usize = 1_000_000;

/// The largest first-run population [`OptimizerTuning`] accepts for CMA-ES: its 9 IPOP restarts
/// double it, up to 512 times this.
pub const MAX_CMAES_POPULATION: usize = 1000;

/// The smallest CMA-ES initial step size [`OptimizerTuning`] accepts (a smaller one stops the
/// search at once, by its own step-size tolerance).
pub const MIN_INITIAL_STEP_SIZE: f64 = 1e-9;

/// The optimizer settings a user may change; `None` keeps the optimizer's own default.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct OptimizerTuning {
    /// The GA's population size (MATLAB's default: 200 for more than 5 variables; 2 to
    /// [`MAX_POPULATION`]) or CMA-ES's lambda for its first run (default 4 + floor(3 ln n),
    /// doubled at each IPOP restart; 2 to [`MAX_CMAES_POPULATION`]).
    pub population_size: Option<usize>,
    /// CMA-ES's initial step size sigma0, as a fraction of each coordinate's range (default
    /// 0.3): [`MIN_INITIAL_STEP_SIZE`] to 1. The GA has no step size, so setting it with the GA
    /// is an error.
    pub initial_step_size: Option<f64>,
}

impl OptimizerTuning {
    /// Checks the settings for `optimizer`; the errors name the field and its value.
    pub fn validate(&self, optimizer: OptimizerKind) -> Result<()> {
        if let Some(size) = self.population_size {
            let max = match optimizer {
                OptimizerKind::Ga => MAX_POPULATION,
                OptimizerKind::Cmaes => MAX_CMAES_POPULATION,
            };
            if !(2..=max).contains(&size) {
                return Err(Error::invalid_parameter(
                    "population_size",
                    size,
                    format!("must be between 2 and {max} for {optimizer:?}"),
                ));
            }
        }
        if let Some(step) = self.initial_step_size {
            if optimizer == OptimizerKind::Ga {
                return Err(Error::invalid_parameter(
                    "initial_step_size",
                    step,
                    "applies to cmaes only: the GA has no step size",
                ));
            }
            // (`contains` is false for NaN.)
            if !(MIN_INITIAL_STEP_SIZE..=1.0).contains(&step) {
                return Err(Error::invalid_parameter(
                    "initial_step_size",
                    step,
                    format!(
                        "must be between {MIN_INITIAL_STEP_SIZE:e} and 1 (a fraction of each coordinate's range)"
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// A constant-(theta3, theta4) gait with alpha linear.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NominalGait {
    /// theta3 (rad).
    pub theta3_rad: f64,
    /// theta4 (rad).
    pub theta4_rad: f64,
    /// Its spline parameters.
    pub parameters: Vec<f64>,
    /// Its cost.
    pub cost: CostBreakdown,
}

/// The nominal gait at (theta3, theta4).
pub fn nominal_gait(cost: &CostModel, theta3: f64, theta4: f64) -> Result<NominalGait> {
    let parameters = cost.parameterization.nominal_parameters(theta3, theta4);
    let breakdown = cost.evaluate(&parameters, &mut cost.scratch())?;
    Ok(NominalGait {
        theta3_rad: theta3,
        theta4_rad: theta4,
        parameters,
        cost: breakdown,
    })
}

/// The best constant (theta3, theta4) over `theta3s` x `theta4s`: feasible first (zero
/// violations), then torque cost; when none is feasible, the least violating.
pub fn best_nominal_gait(
    cost: &CostModel,
    theta3s: &[f64],
    theta4s: &[f64],
) -> Result<NominalGait> {
    let mut best: Option<NominalGait> = None;
    for &t3 in theta3s {
        for &t4 in theta4s {
            let candidate = nominal_gait(cost, t3, t4)?;
            let better = match &best {
                None => true,
                Some(b) => {
                    let (cv, bv) = (candidate.cost.violation_measure, b.cost.violation_measure);
                    cv.total_cmp(&bv)
                        .then(candidate.cost.torque_cost.total_cmp(&b.cost.torque_cost))
                        .is_lt()
                }
            };
            if better {
                best = Some(candidate);
            }
        }
    }
    best.ok_or_else(|| {
        Error::invalid_parameter(
            "nominal grid",
            "empty",
            "give at least one theta3 and theta4",
        )
    })
}

/// The outcome of an optimization run.
#[derive(Debug, Clone)]
pub struct DesignResult {
    /// Which optimizer.
    pub optimizer: OptimizerKind,
    /// The RNG seed.
    pub seed: u64,
    /// The executor's result (best x, history, termination).
    pub result: OptimizationResult,
    /// The cost breakdown of the best gait.
    pub cost: CostBreakdown,
}

/// An observer that does nothing.
pub struct NoObserver;

impl Observer for NoObserver {
    fn observe(&mut self, _state: &crate::optimize::State) -> std::ops::ControlFlow<()> {
        std::ops::ControlFlow::Continue(())
    }
}

/// Optimizes the gait from `start` (a point of the parameter space, e.g. the best nominal) with
/// `optimizer` and its defaults changed by `tuning`, reporting each generation to `observer`.
pub fn optimize_gait<O: Observer>(
    cost: &CostModel,
    optimizer: OptimizerKind,
    tuning: OptimizerTuning,
    seed: u64,
    start: Option<Vec<f64>>,
    max_evaluations: Option<u64>,
    observer: O,
) -> Result<DesignResult> {
    tuning.validate(optimizer)?;
    let problem = GaitProblem::new(cost)?;
    let settings = ExecutorSettings {
        max_evaluations,
        ..ExecutorSettings::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let result = match optimizer {
        OptimizerKind::Ga => {
            let ga = GeneticAlgorithm::new(GaSettings {
                population_size: tuning.population_size,
                initial_points: start.into_iter().collect(),
                ..GaSettings::default()
            })?;
            Executor::new(&problem, ga, settings)
                .observe(observer)
                .run(&mut rng)?
        }
        OptimizerKind::Cmaes => {
            let defaults = CmaesSettings::default();
            let cmaes = Cmaes::new(CmaesSettings {
                population_size: tuning.population_size,
                initial_step_size: tuning
                    .initial_step_size
                    .unwrap_or(defaults.initial_step_size),
                initial_point: start,
                ..defaults
            })?;
            Executor::new(&problem, cmaes, settings)
                .observe(observer)
                .run(&mut rng)?
        }
    };
    let breakdown = cost.evaluate(&result.x, &mut cost.scratch())?;
    Ok(DesignResult {
        optimizer,
        seed,
        result,
        cost: breakdown,
    })
}

/// Stops a run at the first generation whose best point is at least as good (Deb's rules) as a
/// target, and remembers the evaluations it took.
struct ReachTarget {
    target: crate::optimize::Evaluation,
    reached_at: Option<u64>,
}

impl Observer for ReachTarget {
    fn observe(&mut self, state: &crate::optimize::State) -> std::ops::ControlFlow<()> {
        if state.best.compare(&self.target).is_le() {
            self.reached_at = Some(state.evaluations);
            return std::ops::ControlFlow::Break(());
        }
        std::ops::ControlFlow::Continue(())
    }
}

/// How one CMA-ES configuration fared against the GA's best in [`compare_ga_and_cmaes`].
#[derive(Debug, Clone, PartialEq)]
pub struct CmaesReach {
    /// The configuration's label.
    pub label: String,
    /// Evaluations after which CMA-ES first held a point at least as good as the GA's best
    /// (Deb's rules: feasibility first, then torque cost); `None` if not within the budget.
    pub reached_at: Option<u64>,
    /// Evaluations done (the budget when not reached).
    pub evaluations: u64,
    /// The best evaluation CMA-ES found (torque cost and violation measure).
    pub best: crate::optimize::Evaluation,
}

impl CmaesReach {
    /// `reached_at` over the GA's evaluations; infinite when not reached.
    pub fn ratio(&self, ga_evaluations: u64) -> f64 {
        match self.reached_at {
            Some(e) => e as f64 / ga_evaluations.max(1) as f64,
            None => f64::INFINITY,
        }
    }
}

/// One seed of the GA vs CMA-ES comparison on the gait problem.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizerComparison {
    /// The RNG seed of both runs.
    pub seed: u64,
    /// The GA's best (MATLAB defaults, run to its stopping rule).
    pub ga_best: crate::optimize::Evaluation,
    /// The GA's evaluations.
    pub ga_evaluations: u64,
    /// The GA's stopping rule.
    pub ga_termination: crate::optimize::TerminationReason,
    /// The GA run's wall-clock time (non-deterministic).
    pub ga_elapsed: std::time::Duration,
    /// Each CMA-ES configuration, in the order given.
    pub cmaes: Vec<CmaesReach>,
}

/// Runs the GA (MATLAB defaults, population 200 for the gait's 9 or 12 variables, to its
/// stopping rule) from `start`, then each CMA-ES configuration of `cmaes` (with IPOP restarts)
/// with the same seed, stopped as soon as its best is at least as good as the GA's final best or
/// after `budget_factor` times the GA's evaluations. Both start from `start` (the GA has it in
/// its initial population, CMA-ES uses it as its first mean unless the settings give another).
pub fn compare_ga_and_cmaes(
    cost: &CostModel,
    start: &[f64],
    seed: u64,
    cmaes: &[(String, CmaesSettings)],
    budget_factor: u64,
) -> Result<OptimizerComparison> {
    let problem = GaitProblem::new(cost)?;
    let ga = GeneticAlgorithm::new(GaSettings {
        initial_points: vec![start.to_vec()],
        ..GaSettings::default()
    })?;
    let ga_result = Executor::new(&problem, ga, ExecutorSettings::default())
        .run(&mut ChaCha8Rng::seed_from_u64(seed))?;
    let budget = budget_factor.max(1) * ga_result.evaluations;
    let mut reaches = Vec::with_capacity(cmaes.len());
    for (label, settings) in cmaes {
        let mut observer = ReachTarget {
            target: ga_result.evaluation,
            reached_at: None,
        };
        let solver = Cmaes::new(CmaesSettings {
            initial_point: settings
                .initial_point
                .clone()
                .or_else(|| Some(start.to_vec())),
            ..settings.clone()
        })?;
        let settings = ExecutorSettings {
            max_evaluations: Some(budget),
            ..ExecutorSettings::default()
        };
        let result = Executor::new(&problem, solver, settings)
            .observe(&mut observer)
            .run(&mut ChaCha8Rng::seed_from_u64(seed))?;
        reaches.push(CmaesReach {
            label: label.clone(),
            reached_at: observer.reached_at,
            evaluations: result.evaluations,
            best: result.evaluation,
        });
    }
    Ok(OptimizerComparison {
        seed,
        ga_best: ga_result.evaluation,
        ga_evaluations: ga_result.evaluations,
        ga_termination: ga_result.termination,
        ga_elapsed: ga_result.elapsed,
        cmaes: reaches,
    })
}

#[cfg(test)]
mod tests {
    use super::{
        MAX_CMAES_POPULATION, MAX_POPULATION, MIN_INITIAL_STEP_SIZE, OptimizerKind, OptimizerTuning,
    };
    use crate::Error;

    fn refused(tuning: OptimizerTuning, kind: OptimizerKind) -> String {
        match tuning.validate(kind) {
            Err(Error::InvalidParameter { name, value, .. }) => format!("{name}={value}"),
            other => panic!("{tuning:?} with {kind:?}: {other:?}"),
        }
    }

    #[test]
    fn tuning_is_checked_for_its_optimizer() {
        for (kind, max) in [
            (OptimizerKind::Ga, MAX_POPULATION),
            (OptimizerKind::Cmaes, MAX_CMAES_POPULATION),
        ] {
            assert!(OptimizerTuning::default().validate(kind).is_ok());
            let population = |n| OptimizerTuning {
                population_size: Some(n),
                ..OptimizerTuning::default()
            };
            assert!(population(2).validate(kind).is_ok());
            assert!(population(max).validate(kind).is_ok());
            assert_eq!(refused(population(1), kind), "population_size=1");
            assert_eq!(
                refused(population(max + 1), kind),
                format!("population_size={}", max + 1)
            );
        }
        let step = |s| OptimizerTuning {
            initial_step_size: Some(s),
            ..OptimizerTuning::default()
        };
        assert!(step(1.0).validate(OptimizerKind::Cmaes).is_ok());
        assert!(
            step(MIN_INITIAL_STEP_SIZE)
                .validate(OptimizerKind::Cmaes)
                .is_ok()
        );
        for bad in [0.0, 5e-324, 1e-10, -0.1, 1.5, f64::NAN, f64::INFINITY] {
            assert!(
                refused(step(bad), OptimizerKind::Cmaes).starts_with("initial_step_size="),
                "{bad}"
            );
        }
        // The GA has no step size: any value is refused rather than ignored.
        assert_eq!(
            refused(step(0.3), OptimizerKind::Ga),
            "initial_step_size=0.3"
        );
    }
}
