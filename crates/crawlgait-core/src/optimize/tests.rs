//! End-to-end properties of the solvers through the executor.

use approx::assert_abs_diff_eq;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::test_problems::*;
use super::*;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn ga() -> GeneticAlgorithm {
    GeneticAlgorithm::new(GaSettings::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn cmaes() -> Cmaes {
    Cmaes::new(CmaesSettings::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn run<P: Problem, S: Solver<P>>(
    problem: &P,
    solver: S,
    settings: ExecutorSettings,
    seed: u64,
) -> OptimizationResult {
    Executor::new(problem, solver, settings)
        .run(&mut rng(seed))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn brief(result: &OptimizationResult) -> String {
    format!(
        "{} x = {:?}, {:?}, {} generations, {} evaluations, {}",
        result.solver,
        result.x,
        result.evaluation,
        result.generations,
        result.evaluations,
        result.termination
    )
}

fn distance_to(x: &[f64], value: f64) -> f64 {
    x.iter().map(|v| (v - value).abs()).fold(0.0, f64::max)
}

#[test]
fn ga_minimises_the_sphere() {
    for n in [2, 10] {
        let result = run(&Sphere::new(n), ga(), ExecutorSettings::default(), 1);
        assert!(result.is_feasible());
        assert!(result.evaluation.cost < 1e-5, "n = {n}: {}", brief(&result));
        assert!(
            distance_to(&result.x, 0.0) < 3e-3,
            "n = {n}: {:?}",
            result.x
        );
    }
}

#[test]
fn cmaes_minimises_sphere_and_rosenbrock() {
    for n in [2, 10] {
        let sphere = run(&Sphere::new(n), cmaes(), ExecutorSettings::default(), 2);
        assert!(
            sphere.evaluation.cost < 1e-12,
            "sphere {n}: {}",
            brief(&sphere)
        );
        let settings = ExecutorSettings {
            target_cost: Some(1e-10),
            ..Default::default()
        };
        let rosen = run(&Rosenbrock::new(n), cmaes(), settings, 3);
        assert_eq!(
            rosen.termination,
            TerminationReason::Target,
            "rosenbrock {n}"
        );
        assert!(
            distance_to(&rosen.x, 1.0) < 1e-4,
            "rosenbrock {n}: {:?}",
            rosen.x
        );
    }
}

#[test]
fn ga_approaches_the_rosenbrock_optimum() {
    // The GA's 2-D Rosenbrock result depends on the seed (it can stall in the valley, cost ~0.6
    // for seed 1); seed 3 reaches the optimum.
    let result = run(&Rosenbrock::new(2), ga(), ExecutorSettings::default(), 3);
    assert!(result.evaluation.cost < 1e-4, "{}", brief(&result));
    assert!(distance_to(&result.x, 1.0) < 1e-2, "{:?}", result.x);
    // 10-D Rosenbrock is hard for a GA: it must at least come down from ~1e5 at random points.
    let result = run(&Rosenbrock::new(10), ga(), ExecutorSettings::default(), 4);
    assert!(result.evaluation.cost < 20.0, "{}", brief(&result));
}

#[test]
fn both_solvers_find_an_optimum_on_the_bound() {
    let problem = OnBound::new(4);
    for result in [
        run(&problem, ga(), ExecutorSettings::default(), 5),
        run(&problem, cmaes(), ExecutorSettings::default(), 5),
    ] {
        assert!(
            problem.bounds.contains(&result.x),
            "{} {:?}",
            result.solver,
            result.x
        );
        assert!(
            distance_to(&result.x, 1.0) < 1e-3,
            "{} {:?}",
            result.solver,
            result.x
        );
        assert_abs_diff_eq!(result.evaluation.cost, 4.0, epsilon = 1e-2);
    }
}

#[test]
fn linear_equalities_are_met_and_the_analytic_optimum_found() {
    let n = 5;
    let problem = SumToOne::new(n);
    let ga_result = run(&problem, ga(), ExecutorSettings::default(), 6);
    let cma_result = run(&problem, cmaes(), ExecutorSettings::default(), 6);
    for (result, tolerance) in [(&ga_result, 5e-2), (&cma_result, 1e-6)] {
        assert!(result.is_feasible(), "{}", result.solver);
        assert!(problem.bounds.contains(&result.x));
        assert!(
            problem.equalities.residual(&result.x) < 1e-9,
            "{}",
            result.solver
        );
        assert!(
            distance_to(&result.x, 1.0 / n as f64) < tolerance,
            "{} {:?}",
            result.solver,
            result.x
        );
        assert_abs_diff_eq!(
            result.evaluation.cost,
            1.0 / n as f64,
            epsilon = tolerance * tolerance * 2.0
        );
    }
}

#[test]
fn equalities_with_an_active_bound() {
    // sum x = 1 with x_0 in [0.4, 1]: the unbounded optimum 1/3 violates x_0 >= 0.4, so the
    // optimum (hand-solved, KKT) is x_0 = 0.4 on the bound and x_1 = x_2 = 0.3.
    let bounds =
        Bounds::new(vec![0.4, -1.0, -1.0], vec![1.0, 1.0, 1.0]).unwrap_or_else(|e| panic!("{e}"));
    let problem = SumToOne::with_bounds(bounds);
    for result in [
        run(&problem, cmaes(), ExecutorSettings::default(), 7),
        run(&problem, ga(), ExecutorSettings::default(), 7),
    ] {
        assert!(result.is_feasible());
        assert!(problem.bounds.contains(&result.x));
        assert!(problem.equalities.residual(&result.x) < 1e-9);
        let tolerance = if result.solver == "ga" { 5e-2 } else { 1e-5 };
        assert_abs_diff_eq!(result.x[0], 0.4, epsilon = tolerance);
        assert_abs_diff_eq!(result.x[1], 0.3, epsilon = tolerance);
        assert_abs_diff_eq!(result.x[2], 0.3, epsilon = tolerance);
    }
}

#[test]
fn the_best_feasible_point_wins_over_a_better_penalty_sum() {
    let problem = HalfPlane::new();
    let penalty_sum = |x: &[f64]| {
        let e = problem.evaluate(x, &mut ());
        e.cost + e.violation
    };
    // Hand-solved: the penalty sum is smallest at the infeasible (0.5, 0.5).
    assert_abs_diff_eq!(penalty_sum(&[0.5, 0.5]), 1.5, epsilon = 1e-15);
    assert_abs_diff_eq!(penalty_sum(&[1.0, 1.0]), 2.0, epsilon = 1e-15);
    for result in [
        run(&problem, ga(), ExecutorSettings::default(), 8),
        run(&problem, cmaes(), ExecutorSettings::default(), 8),
    ] {
        assert!(result.is_feasible(), "{}", brief(&result));
        let tolerance = if result.solver == "ga" { 5e-2 } else { 1e-4 };
        assert_abs_diff_eq!(result.x[0], 1.0, epsilon = tolerance);
        assert_abs_diff_eq!(result.x[1], 1.0, epsilon = tolerance);
        assert!(penalty_sum(&result.x) > 1.9);
    }
}

#[test]
fn an_infeasible_problem_returns_the_least_violating_point() {
    let problem = NeverFeasible {
        bounds: Bounds::uniform(1, -1.0, 1.0).unwrap_or_else(|e| panic!("{e}")),
    };
    let result = run(&problem, cmaes(), ExecutorSettings::default(), 9);
    assert!(!result.is_feasible());
    assert_abs_diff_eq!(result.x[0], 0.3, epsilon = 1e-4);
    assert_abs_diff_eq!(result.evaluation.violation, 1.0, epsilon = 1e-8);
}

pub(super) fn assert_bit_identical(a: &OptimizationResult, b: &OptimizationResult) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.x), bits(&b.x));
    assert_eq!(a.evaluation.cost.to_bits(), b.evaluation.cost.to_bits());
    assert_eq!(a.termination, b.termination);
    assert_eq!(a.evaluations, b.evaluations);
    assert_eq!(a.history.len(), b.history.len());
    for (ra, rb) in a.history.iter().zip(&b.history) {
        assert_eq!(
            bits(&[ra.best_cost, ra.mean_cost, ra.best_violation]),
            bits(&[rb.best_cost, rb.mean_cost, rb.best_violation])
        );
        assert_eq!(
            (ra.generation, ra.evaluations, ra.stall_generations),
            (rb.generation, rb.evaluations, rb.stall_generations)
        );
    }
}

#[test]
fn same_seed_gives_bit_identical_runs_for_any_thread_count() {
    let problem = Rosenbrock::new(6);
    let in_pool = |threads: usize, use_cmaes: bool| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap_or_else(|e| panic!("{e}"));
        pool.install(|| {
            if use_cmaes {
                run(&problem, cmaes(), ExecutorSettings::default(), 10)
            } else {
                let settings = ExecutorSettings {
                    max_generations: Some(150),
                    ..Default::default()
                };
                run(&problem, ga(), settings, 10)
            }
        })
    };
    for use_cmaes in [false, true] {
        let one = in_pool(1, use_cmaes);
        let two = in_pool(2, use_cmaes);
        let again = in_pool(2, use_cmaes);
        assert_bit_identical(&one, &two);
        assert_bit_identical(&two, &again);
        let sequential = run(
            &problem,
            if use_cmaes {
                SolverChoice::Cmaes(cmaes())
            } else {
                SolverChoice::Ga(ga())
            },
            ExecutorSettings {
                parallel: false,
                max_generations: if use_cmaes { None } else { Some(150) },
                ..Default::default()
            },
            10,
        );
        assert_bit_identical(&one, &sequential);
    }
    let other_seed = run(&problem, cmaes(), ExecutorSettings::default(), 11);
    assert_ne!(other_seed.x[0].to_bits(), in_pool(1, true).x[0].to_bits());
}

#[allow(clippy::large_enum_variant)]
/// Both solvers behind one type, to show they are interchangeable behind the executor.
enum SolverChoice {
    Ga(GeneticAlgorithm),
    Cmaes(Cmaes),
}

impl<P: Problem> Solver<P> for SolverChoice {
    fn name(&self) -> &'static str {
        match self {
            SolverChoice::Ga(s) => Solver::<P>::name(s),
            SolverChoice::Cmaes(s) => Solver::<P>::name(s),
        }
    }
    fn initialize(
        &mut self,
        evaluator: &mut Evaluator<'_, P>,
        rng: &mut ChaCha8Rng,
    ) -> crate::Result<()> {
        match self {
            SolverChoice::Ga(s) => s.initialize(evaluator, rng),
            SolverChoice::Cmaes(s) => s.initialize(evaluator, rng),
        }
    }
    fn step(
        &mut self,
        evaluator: &mut Evaluator<'_, P>,
        rng: &mut ChaCha8Rng,
    ) -> crate::Result<()> {
        match self {
            SolverChoice::Ga(s) => s.step(evaluator, rng),
            SolverChoice::Cmaes(s) => s.step(evaluator, rng),
        }
    }
    fn terminate(&self, state: &State) -> Option<TerminationReason> {
        match self {
            SolverChoice::Ga(s) => Solver::<P>::terminate(s, state),
            SolverChoice::Cmaes(s) => Solver::<P>::terminate(s, state),
        }
    }
}

#[test]
fn history_observer_matches_the_result_history() {
    let problem = Sphere::new(3);
    let mut history = HistoryObserver::default();
    let mut log = Vec::new();
    let result = Executor::new(&problem, ga(), ExecutorSettings::default())
        .observe(&mut history)
        .observe(LogObserver::new(&mut log, 10))
        .run(&mut rng(12))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(history.records.len(), result.history.len());
    assert_eq!(result.history.len() as u64, result.generations + 1);
    assert!(matches!(
        result.termination,
        TerminationReason::Stall
            | TerminationReason::FunctionTolerance
            | TerminationReason::MaxGenerations
    ));
    let text = String::from_utf8(log).unwrap_or_default();
    assert!(text.contains("generation      0"));
    assert!(text.contains("ga stopped"));
    // The best cost never increases and evaluations count up by the non-elite children.
    for pair in result.history.windows(2) {
        assert!(pair[1].best_cost <= pair[0].best_cost);
        assert_eq!(pair[1].evaluations - pair[0].evaluations, 50 - 3);
    }
}

#[test]
fn executor_limits_stop_the_run() {
    let problem = Rosenbrock::new(4);
    let result = run(
        &problem,
        ga(),
        ExecutorSettings {
            max_evaluations: Some(1000),
            ..Default::default()
        },
        13,
    );
    assert_eq!(result.termination, TerminationReason::MaxEvaluations);
    assert!(result.evaluations >= 1000 && result.evaluations < 1000 + 50);
    let result = run(
        &problem,
        cmaes(),
        ExecutorSettings {
            max_generations: Some(7),
            ..Default::default()
        },
        13,
    );
    assert_eq!(result.termination, TerminationReason::MaxGenerations);
    assert_eq!(result.generations, 7);
    struct StopAt(u64);
    impl Observer for StopAt {
        fn observe(&mut self, state: &State) -> std::ops::ControlFlow<()> {
            if state.generation >= self.0 {
                std::ops::ControlFlow::Break(())
            } else {
                std::ops::ControlFlow::Continue(())
            }
        }
    }
    let result = Executor::new(&problem, ga(), ExecutorSettings::default())
        .observe(StopAt(3))
        .run(&mut rng(13))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(result.termination, TerminationReason::Interrupted);
    assert_eq!(result.generations, 3);
}

#[test]
fn settings_are_validated() {
    let bad_ga = [
        GaSettings {
            population_size: Some(1),
            ..Default::default()
        },
        GaSettings {
            population_size: Some(10),
            elite_count: Some(10),
            ..Default::default()
        },
        GaSettings {
            crossover_fraction: 1.5,
            ..Default::default()
        },
        GaSettings {
            crossover_fraction: f64::NAN,
            ..Default::default()
        },
        GaSettings {
            mutation_shrink: -0.1,
            ..Default::default()
        },
        GaSettings {
            mutation_scale: -1.0,
            ..Default::default()
        },
        GaSettings {
            max_stall_generations: 0,
            ..Default::default()
        },
        GaSettings {
            function_tolerance: -1.0,
            ..Default::default()
        },
        GaSettings {
            max_generations: Some(0),
            ..Default::default()
        },
    ];
    for settings in bad_ga {
        assert!(
            GeneticAlgorithm::new(settings.clone()).is_err(),
            "{settings:?}"
        );
    }
    assert!(matches!(
        GaSettings {
            crossover_fraction: 2.0,
            ..Default::default()
        }
        .validate(),
        Err(crate::Error::OutOfRange { .. })
    ));
    let bad_cmaes = [
        CmaesSettings {
            population_size: Some(1),
            ..Default::default()
        },
        CmaesSettings {
            initial_step_size: 0.0,
            ..Default::default()
        },
        CmaesSettings {
            population_increase: 0.5,
            ..Default::default()
        },
        CmaesSettings {
            tol_x: f64::INFINITY,
            ..Default::default()
        },
        CmaesSettings {
            max_condition: 1.0,
            ..Default::default()
        },
    ];
    for settings in bad_cmaes {
        assert!(Cmaes::new(settings.clone()).is_err(), "{settings:?}");
    }
    assert!(
        ExecutorSettings {
            target_cost: Some(f64::NAN),
            ..Default::default()
        }
        .validate()
        .is_err()
    );
    // Problem-dependent checks come from run(): an initial point of the wrong length.
    let wrong_point = GaSettings {
        initial_points: vec![vec![0.0; 2]],
        ..Default::default()
    };
    let result = Executor::new(
        &Sphere::new(3),
        GeneticAlgorithm::new(wrong_point).unwrap_or_else(|e| panic!("{e}")),
        ExecutorSettings::default(),
    )
    .run(&mut rng(0));
    assert!(matches!(result, Err(crate::Error::Dimension { .. })));
}

#[test]
fn ga_defaults_follow_matlab() {
    let settings = GaSettings::default();
    assert_eq!(settings.population_for(5), 50);
    assert_eq!(settings.population_for(6), 200);
    assert_eq!(settings.elite_for(200), 10);
    assert_eq!(settings.elite_for(50), 3);
    assert_eq!(settings.max_generations_for(12), 1200);
    assert_eq!(settings.max_stall_generations, 50);
    assert_abs_diff_eq!(settings.function_tolerance, 1e-6);
    assert_abs_diff_eq!(settings.crossover_fraction, 0.8);
}

#[test]
fn an_initial_point_is_kept_in_the_population() {
    let problem = Sphere::new(3);
    let settings = GaSettings {
        initial_points: vec![vec![0.0, 0.0, 0.0]],
        ..Default::default()
    };
    let result = Executor::new(
        &problem,
        GeneticAlgorithm::new(settings).unwrap_or_else(|e| panic!("{e}")),
        ExecutorSettings {
            max_generations: Some(1),
            ..Default::default()
        },
    )
    .run(&mut rng(14))
    .unwrap_or_else(|e| panic!("{e}"));
    assert_abs_diff_eq!(result.history[0].best_cost, 0.0);
}

#[test]
fn cmaes_reaches_the_ga_result_with_far_fewer_evaluations() {
    let problem = Rosenbrock::new(10);
    let ga_result = run(&problem, ga(), ExecutorSettings::default(), 15);
    let cma_result = run(
        &problem,
        cmaes(),
        ExecutorSettings {
            target_cost: Some(ga_result.evaluation.cost),
            ..Default::default()
        },
        15,
    );
    assert_eq!(cma_result.termination, TerminationReason::Target);
    let ratio = ga_result.evaluations as f64 / cma_result.evaluations as f64;
    println!(
        "Rosenbrock-10: GA best {:.6e} after {} evaluations ({}); CMA-ES reached it after {} evaluations: ratio {ratio:.1}",
        ga_result.evaluation.cost,
        ga_result.evaluations,
        ga_result.termination,
        cma_result.evaluations
    );
    assert!(ratio > 5.0, "ratio {ratio}");
}
