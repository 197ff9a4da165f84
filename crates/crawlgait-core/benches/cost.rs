//! The gait cost (seed 4.29-4.35): one evaluation of 101 samples, a full GA run with MATLAB's
//! defaults (population 200, to its stopping rule) and a CMA-ES run (20,000 evaluations), on the
//! V-REP reference table when `shared/reference/vrep3_TorqueTable1_5deg.txt` is found (beside the
//! repository or under `CRAWLGAIT_SHARED`), else on a synthetic table with smooth analytic torques.
//! The gait is Seed12 with alpha from -30 to -88 deg (on the V-REP table no such gait is feasible
//! in the cost model: see `tests/cost.rs`), so the runs measure the search, not a feasible optimum.
//!
//! Run: `cargo bench -p crawlgait-core --bench cost` (from a worktree outside the repository's
//! directory, point `CRAWLGAIT_SHARED` at the shared directory). On the shared, loaded machine
//! count instructions instead of timing: `CRAWLGAIT_SHARED=... valgrind --tool=callgrind
//! --collect-atstart=no --toggle-collect='criterion::bencher::Bencher*iter*' <bench binary>
//! --bench cost_evaluation_101_samples --profile-time 1`, then divide the inclusive cost of
//! `CostModel::evaluate` by its calls (about 24.2k instructions per evaluation, V-REP table).

use std::hint::black_box;
use std::path::PathBuf;

use crawlgait_core::gait::cost::{CostModel, CostSettings, GaitProblem};
use crawlgait_core::gait::spline::{GaitParameterization, Parameterization, Seed12};
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::optimize::{
    Cmaes, CmaesSettings, Evaluation, Executor, ExecutorSettings, GaSettings, GeneticAlgorithm,
    Problem, evaluate_population, random,
};
use crawlgait_core::statics::grid::Grid3;
use crawlgait_core::statics::table::{PoseRecord, PoseStatus, TorqueTable};
use crawlgait_core::units::deg_to_rad;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn vrep_path() -> Option<PathBuf> {
    let dir = match std::env::var("CRAWLGAIT_SHARED") {
        Ok(dir) => PathBuf::from(dir),
        Err(_) => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    };
    let path = dir.join("reference/vrep3_TorqueTable1_5deg.txt");
    path.is_file().then_some(path)
}

fn synthetic_table() -> TorqueTable {
    let grid = Grid3::table1();
    let poses = (0..grid.len())
        .map(|index| {
            let [theta3, theta4, alpha] = grid.point(index);
            PoseRecord {
                status: PoseStatus::Ok,
                torques_nm: vec![
                    1.0 + theta3.sin() + 0.5 * alpha.cos(),
                    -0.5 + (2.0 * theta4).cos() * alpha,
                    0.8 * (theta3 - theta4).cos() + 0.3 * alpha * alpha,
                    0.2 + 0.4 * (alpha + theta3).sin(),
                ],
                angles_rad: Vec::new(),
                contact_forces_n: Vec::new(),
                limit_violations: Vec::new(),
            }
        })
        .collect();
    TorqueTable::new(
        grid,
        "synthetic (analytic torques)",
        ["LAnklePitch", "LKneePitch", "LHipPitch", "LShoulderPitch"]
            .map(String::from)
            .to_vec(),
        Vec::new(),
        Vec::new(),
        poses,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Population size of the throughput bench (MATLAB ga's default for up to 5 variables is 50, 200
/// above: the gait has 9 or 12).
const POPULATION: usize = 200;

fn setup() -> (CostModel, Vec<f64>) {
    let table = match vrep_path() {
        Some(path) => {
            eprintln!("cost bench on the V-REP table {}", path.display());
            TorqueTable::load(&path).unwrap_or_else(|e| panic!("{e}"))
        }
        None => {
            eprintln!("cost bench on a synthetic table (V-REP table not found)");
            synthetic_table()
        }
    };
    let model = CrawlModel::nao().unwrap_or_else(|e| panic!("{e}")).0;
    let gait = Seed12 {
        alpha_end_rad: deg_to_rad(-88.0),
        ..Default::default()
    };
    let cost = CostModel::new(
        &model,
        &table,
        GaitParameterization::Seed12(gait),
        CostSettings::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let nominal = gait.nominal_parameters(deg_to_rad(20.0), deg_to_rad(-7.5));
    (cost, nominal)
}

fn benches(c: &mut Criterion) {
    let (cost, nominal) = setup();
    let mut scratch = cost.scratch();
    c.bench_function("cost_evaluation_101_samples", |b| {
        b.iter(|| {
            black_box(
                cost.evaluate(black_box(&nominal), &mut scratch)
                    .unwrap_or_else(|e| panic!("{e}")),
            )
        })
    });

    c.bench_function("cost_evaluation_reference_101_samples", |b| {
        b.iter(|| {
            black_box(
                cost.evaluate_reference(black_box(&nominal), &mut scratch)
                    .unwrap_or_else(|e| panic!("{e}")),
            )
        })
    });

    let problem = GaitProblem::new(&cost).unwrap_or_else(|e| panic!("{e}"));
    // A population of 200 as the GA scores it: half perturbations of the nominal gait, half
    // uniform in the bounds (mostly infeasible, the same work per sample).
    let population = POPULATION;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (lower, upper) = (problem.bounds().lower(), problem.bounds().upper());
    let points: Vec<f64> = (0..population)
        .flat_map(|k| {
            let point: Vec<f64> = (0..lower.len())
                .map(|j| {
                    let u = random::uniform(&mut rng);
                    if k % 2 == 0 {
                        (nominal[j] + 0.1 * (upper[j] - lower[j]) * (u - 0.5))
                            .clamp(lower[j], upper[j])
                    } else {
                        lower[j] + u * (upper[j] - lower[j])
                    }
                })
                .collect();
            point
        })
        .collect();
    let mut results = vec![Evaluation::worst(); population];
    let mut scratches = Vec::new();
    let mut group = c.benchmark_group("cost_population_200");
    group.throughput(Throughput::Elements(population as u64));
    for (name, parallel) in [("sequential", false), ("parallel_rayon", true)] {
        group.bench_function(name, |b| {
            b.iter(|| {
                evaluate_population(&problem, &points, &mut results, &mut scratches, parallel);
                black_box(results[0])
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("cost_optimizer_runs");
    group.sample_size(10);
    group.bench_function("ga_matlab_defaults_to_stopping_rule", |b| {
        b.iter(|| {
            let solver =
                GeneticAlgorithm::new(GaSettings::default()).unwrap_or_else(|e| panic!("{e}"));
            let result = Executor::new(&problem, solver, ExecutorSettings::default())
                .run(&mut ChaCha8Rng::seed_from_u64(1))
                .unwrap_or_else(|e| panic!("{e}"));
            black_box(result.evaluations)
        })
    });
    group.bench_function("cmaes_20000_evaluations", |b| {
        b.iter(|| {
            let solver = Cmaes::new(CmaesSettings {
                initial_point: Some(nominal.clone()),
                ..Default::default()
            })
            .unwrap_or_else(|e| panic!("{e}"));
            let settings = ExecutorSettings {
                max_evaluations: Some(20_000),
                ..Default::default()
            };
            let result = Executor::new(&problem, solver, settings)
                .run(&mut ChaCha8Rng::seed_from_u64(1))
                .unwrap_or_else(|e| panic!("{e}"));
            black_box(result.evaluations)
        })
    });
    group.finish();

    // One reference run of each, so the report can quote evaluations and outcome.
    for name in ["ga", "cmaes"] {
        let result = if name == "ga" {
            let solver =
                GeneticAlgorithm::new(GaSettings::default()).unwrap_or_else(|e| panic!("{e}"));
            Executor::new(&problem, solver, ExecutorSettings::default())
                .run(&mut ChaCha8Rng::seed_from_u64(1))
        } else {
            let solver = Cmaes::new(CmaesSettings {
                initial_point: Some(nominal.clone()),
                ..Default::default()
            })
            .unwrap_or_else(|e| panic!("{e}"));
            let settings = ExecutorSettings {
                max_evaluations: Some(20_000),
                ..Default::default()
            };
            Executor::new(&problem, solver, settings).run(&mut ChaCha8Rng::seed_from_u64(1))
        }
        .unwrap_or_else(|e| panic!("{e}"));
        eprintln!(
            "{name}: {} evaluations, {} generations, {}, cost {:.6}, violation {:.3e}",
            result.evaluations,
            result.generations,
            result.termination,
            result.evaluation.cost,
            result.evaluation.violation
        );
    }
}

criterion_group!(cost_benches, benches);
criterion_main!(cost_benches);
