//! Full optimizer runs on a cheap 12-D function (Rosenbrock) and on the same function padded to
//! cost about 1 µs per evaluation (the lead's target: a full GA run, 200 per generation, 12
//! variables, to its stopping rule, well under a second).
//!
//! The `population_200_1us` group drives the same GA generations through the three ways of
//! evaluating a population: serially, one rayon `par_chunks` per generation (the old path) and a
//! hot [`Team`](crawlgait_core::optimize::Team) for the whole run (what `Executor::run` uses now),
//! and reports evaluations per second.
//!
//! Run: `cargo bench -p crawlgait-core --bench optimize` (add a filter such as
//! `population_200` to run one group).

use std::hint::black_box;

use crawlgait_core::optimize::{
    Bounds, Cmaes, CmaesSettings, Evaluation, Evaluator, Executor, ExecutorSettings, GaSettings,
    GeneticAlgorithm, Problem, SearchSpace, Solver, evaluate_population, with_team,
};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Dependent multiply-adds per evaluation of the padded problem (about 1 µs on the shared test
/// machine;
/// the `single_evaluation` bench reports the actual figure).
const PADDING_STEPS: usize = 160;

struct Rosenbrock12 {
    bounds: Bounds,
    padding: usize,
}

impl Rosenbrock12 {
    fn new(padding: usize) -> Self {
        Rosenbrock12 {
            bounds: Bounds::uniform(12, -5.0, 10.0).unwrap_or_else(|e| panic!("{e}")),
            padding,
        }
    }
}

impl Problem for Rosenbrock12 {
    type Scratch = ();
    fn dimension(&self) -> usize {
        12
    }
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }
    fn scratch(&self) {}
    fn evaluate(&self, x: &[f64], _scratch: &mut ()) -> Evaluation {
        let cost: f64 = x
            .windows(2)
            .map(|p| 100.0 * (p[1] - p[0] * p[0]).powi(2) + (1.0 - p[0]).powi(2))
            .sum();
        let mut burn = cost;
        for _ in 0..self.padding {
            burn = black_box(burn * 0.999_999_9 + 1e-12);
        }
        Evaluation::feasible(cost + 0.0 * burn.min(0.0))
    }
}

fn ga_run(problem: &Rosenbrock12, parallel: bool) -> u64 {
    let solver = GeneticAlgorithm::new(GaSettings::default()).unwrap_or_else(|e| panic!("{e}"));
    let settings = ExecutorSettings {
        parallel,
        ..Default::default()
    };
    let result = Executor::new(problem, solver, settings)
        .run(&mut ChaCha8Rng::seed_from_u64(1))
        .unwrap_or_else(|e| panic!("{e}"));
    black_box(result.evaluations)
}

fn cmaes_run(problem: &Rosenbrock12) -> u64 {
    let solver = Cmaes::new(CmaesSettings::default()).unwrap_or_else(|e| panic!("{e}"));
    let settings = ExecutorSettings {
        target_cost: Some(1e-8),
        ..Default::default()
    };
    let result = Executor::new(problem, solver, settings)
        .run(&mut ChaCha8Rng::seed_from_u64(1))
        .unwrap_or_else(|e| panic!("{e}"));
    black_box(result.evaluations)
}

/// How [`ga_generations`] evaluates.
#[derive(Clone, Copy)]
enum Evaluation200 {
    Serial,
    RayonPerGeneration,
    HotTeam,
}

/// GA generations on `problem` (population 200), driven without the executor, returning the
/// evaluations done.
fn ga_generations(problem: &Rosenbrock12, generations: usize, how: Evaluation200) -> u64 {
    let drive = |mut evaluator: Evaluator<'_, Rosenbrock12>| {
        let mut solver =
            GeneticAlgorithm::new(GaSettings::default()).unwrap_or_else(|e| panic!("{e}"));
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        solver
            .initialize(&mut evaluator, &mut rng)
            .unwrap_or_else(|e| panic!("{e}"));
        for _ in 0..generations {
            solver
                .step(&mut evaluator, &mut rng)
                .unwrap_or_else(|e| panic!("{e}"));
        }
        black_box(evaluator.evaluations())
    };
    let space = SearchSpace::new(problem).unwrap_or_else(|e| panic!("{e}"));
    match how {
        Evaluation200::Serial => drive(Evaluator::new(problem, space, false)),
        Evaluation200::RayonPerGeneration => drive(Evaluator::new(problem, space, true)),
        Evaluation200::HotTeam => with_team(problem, true, |team| {
            drive(Evaluator::with_team(space, team))
        }),
    }
}

/// `generations` populations of 200 fixed points evaluated back to back (no solver work in
/// between), through one rayon call per population or a hot team.
fn back_to_back(problem: &Rosenbrock12, points: &[f64], generations: usize, team: bool) {
    let mut results = vec![Evaluation::worst(); 200];
    if team {
        with_team(problem, true, |mut team| {
            for _ in 0..generations {
                team.evaluate(points, &mut results);
            }
        });
    } else {
        let mut scratches = Vec::new();
        for _ in 0..generations {
            evaluate_population(problem, points, &mut results, &mut scratches, true);
        }
    }
    black_box(results[0]);
}

fn population_200(c: &mut Criterion) {
    let padded = Rosenbrock12::new(PADDING_STEPS);
    const GENERATIONS: usize = 60;
    let evaluations = ga_generations(&padded, GENERATIONS, Evaluation200::Serial);
    let mut group = c.benchmark_group("population_200_1us");
    group.sample_size(20);
    group.throughput(Throughput::Elements(evaluations));
    for (name, how) in [
        ("ga_60_generations_serial", Evaluation200::Serial),
        (
            "ga_60_generations_rayon_per_generation",
            Evaluation200::RayonPerGeneration,
        ),
        ("ga_60_generations_hot_team", Evaluation200::HotTeam),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| ga_generations(&padded, GENERATIONS, how))
        });
    }
    let points: Vec<f64> = (0..200 * 12)
        .map(|i| -5.0 + 15.0 * ((i as f64 * 0.618_033_988_75) % 1.0))
        .collect();
    group.throughput(Throughput::Elements(200 * GENERATIONS as u64));
    group.bench_function("back_to_back_rayon_per_generation", |b| {
        b.iter(|| back_to_back(&padded, &points, GENERATIONS, false))
    });
    group.bench_function("back_to_back_hot_team", |b| {
        b.iter(|| back_to_back(&padded, &points, GENERATIONS, true))
    });
    // The ceiling for two threads on this machine: two serial loops sharing nothing (twice the
    // evaluations).
    group.throughput(Throughput::Elements(2 * 200 * GENERATIONS as u64));
    group.bench_function("back_to_back_two_independent_serial_threads", |b| {
        let serial = || {
            let mut results = vec![Evaluation::worst(); 200];
            let mut scratches = Vec::new();
            for _ in 0..GENERATIONS {
                evaluate_population(&padded, &points, &mut results, &mut scratches, false);
            }
            black_box(results[0]);
        };
        b.iter(|| {
            std::thread::scope(|s| {
                s.spawn(serial);
                s.spawn(serial);
            })
        })
    });
    group.finish();
}

fn benches(c: &mut Criterion) {
    let cheap = Rosenbrock12::new(0);
    let padded = Rosenbrock12::new(PADDING_STEPS);
    let x = [0.5; 12];
    c.bench_function("single_evaluation_padded", |b| {
        b.iter(|| padded.evaluate(black_box(&x), &mut ()))
    });
    let mut group = c.benchmark_group("full_run_12d");
    group.sample_size(10);
    group.bench_function("ga_cheap_sequential", |b| b.iter(|| ga_run(&cheap, false)));
    group.bench_function("ga_cheap_parallel", |b| b.iter(|| ga_run(&cheap, true)));
    group.bench_function("ga_1us_sequential", |b| b.iter(|| ga_run(&padded, false)));
    group.bench_function("ga_1us_parallel", |b| b.iter(|| ga_run(&padded, true)));
    group.bench_function("cmaes_cheap_to_1e-8", |b| b.iter(|| cmaes_run(&cheap)));
    group.bench_function("cmaes_1us_to_1e-8", |b| b.iter(|| cmaes_run(&padded)));
    group.finish();
    println!(
        "evaluations per run: GA {}, CMA-ES {}",
        ga_run(&cheap, false),
        cmaes_run(&cheap)
    );
}

criterion_group!(optimize, population_200, benches);
criterion_main!(optimize);
