//! `crawlgait bench`: the speed of each stage, measured in this process on this machine.
//! (The criterion benchmarks in `crates/crawlgait-core/benches` give the same figures with
//! statistics; this command needs no extra tooling.)

use std::hint::black_box;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use crawlgait_core::gait::cost::{CostModel, CostSettings, GaitProblem};
use crawlgait_core::gait::design::{
    NoObserver, OptimizerKind, OptimizerTuning, best_nominal_gait, compare_ga_and_cmaes,
    optimize_gait,
};
use crawlgait_core::gait::spline::{Code9, GaitParameterization, Parameterization, Seed12};
use crawlgait_core::kinematics::center_of_mass::center_of_mass;
use crawlgait_core::kinematics::crawl_model::{CrawlModel, ElbowDistance};
use crawlgait_core::kinematics::crawl_pose::closed_chain_configuration;
use crawlgait_core::kinematics::forward::forward_kinematics;
use crawlgait_core::kinematics::profile::RobotProfile;
use crawlgait_core::optimize::{
    CmaesSettings, Evaluation, Problem, evaluate_population, with_team,
};
use crawlgait_core::statics::gravity::{default_gravity, generalized_gravity_fixed};
use crawlgait_core::statics::grid::Grid3;
use crawlgait_core::statics::grid::GridAxis;
use crawlgait_core::statics::quasi_static::StaticsSettings;
use crawlgait_core::statics::table::TorqueTable;
use crawlgait_core::statics::table_builder::{
    build_torque_table, build_torque_table_to_binary, pose_statics,
};
use crawlgait_core::units::deg_to_rad;

use crate::args::BenchCommand;

/// Median over `repeats` runs of the time per call of `f` (called `n` times per run).
fn per_call(repeats: usize, n: usize, mut f: impl FnMut()) -> Duration {
    let mut times: Vec<Duration> = (0..repeats)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..n {
                f();
            }
            start.elapsed() / n as u32
        })
        .collect();
    times.sort();
    times[times.len() / 2]
}

fn show(name: &str, d: Duration) {
    let us = d.as_secs_f64() * 1e6;
    if us < 1e3 {
        println!("{name:<58} {us:>12.3} us");
    } else {
        println!("{name:<58} {:>12.3} s", us / 1e6);
    }
}

/// The elbow distance searched with the gait, as `crawlgait run` does it by default (Table 1,
/// the run's settings and evaluation budget): once, it takes seconds.
fn elbow_search_bench(model: &CrawlModel, grid: &Grid3, statics: &StaticsSettings) -> Result<()> {
    let config = crate::config::RunConfig::default();
    let cost_of = |m: &CrawlModel, t: &crawlgait_core::statics::table::TorqueTable| {
        super::setup::cost_model_from(m, t, &config.cost)
    };
    let design_with = |c: &CostModel, budget: u64| {
        super::optimize::design(
            c,
            &config.optimizer.kind,
            config.optimizer.tuning(),
            config.optimizer.seed,
            Some(budget),
            true,
        )
    };
    let inputs = super::elbow_search::Inputs {
        model,
        interval: super::elbow_search::search_interval(model, grid)?,
        grid,
        statics,
        cycle: &config.cycle,
        max_evaluations: config.optimizer.max_evaluations,
        cost: &cost_of,
        design: &design_with,
        quiet: true,
    };
    let start = Instant::now();
    let searched = super::elbow_search::search(&inputs)?;
    show(
        &format!(
            "elbow distance search as run does it, {} candidates",
            searched.json["evaluated_candidates"]
        ),
        start.elapsed(),
    );
    println!(
        "  chose d_e {:.4} m",
        searched.chosen.model.chain.elbow_distance
    );
    Ok(())
}

/// The table of stop 26's builder (commit d1bca3f) on nine Table 1 rows at d_e 0.4 m (see the
/// test `the_table_matches_the_stop_26_builder_to_1e_9_n_m`).
const STOP_26_ROWS: &[u8] =
    include_bytes!("../../../crawlgait-core/tests/data/table-stop26-d0400-rows.bin");

/// Prints the largest torque difference of today's builder to stop 26's on its rows (target
/// 1e-9 N m, issue #16).
fn same_as_stop_26(model: &CrawlModel, settings: &StaticsSettings) -> Result<()> {
    let reference = TorqueTable::from_binary(STOP_26_ROWS, "<stop 26 rows>")?;
    let at = model.with_elbow_distance(0.4)?;
    let table = build_torque_table(&at, &reference.grid, settings, &|_| {})?;
    let mut largest = 0.0f64;
    for (new, old) in table.poses.iter().zip(&reference.poses) {
        for (a, b) in new.torques_nm.iter().zip(&old.torques_nm) {
            if !(a.is_nan() && b.is_nan()) {
                largest = largest.max((a - b).abs());
            }
        }
    }
    println!(
        "  the same torques as stop 26's builder on its {} poses (9 rows, d_e 0.4 m): largest difference {largest:.1e} N m (target 1e-9)",
        reference.poses.len()
    );
    Ok(())
}

/// Runs the command.
pub fn run(args: &BenchCommand) -> Result<()> {
    if args.repeats == 0 || args.repeats > 1000 {
        bail!("--repeats {}: give 1 to 1000", args.repeats);
    }
    let r = args.repeats;
    println!(
        "crawlgait bench on {} threads (rayon); release build recommended",
        rayon::current_num_threads()
    );
    let (model, _) = CrawlModel::nao()?;
    show(
        "default elbow distance over Table 1 (corners, checks)",
        per_call(r, 1, || {
            let _ = black_box(CrawlModel::new(
                crawlgait_core::model::nao(),
                RobotProfile::nao(),
                ElbowDistance::table1(),
            ));
        }),
    );
    show(
        "its body clearance over the grid (full search)",
        per_call(1, 1, || {
            let _ = black_box(model.body_clearance());
        }),
    );
    let robot = &model.robot;
    let mut ws = model.workspace();
    let mut q = vec![0.0; robot.nq()];
    let pose = [deg_to_rad(20.0), deg_to_rad(-7.5), deg_to_rad(-60.0)];
    let (_, base) = closed_chain_configuration(&model, &mut ws, pose, 0.0, &mut q)?;
    show(
        "forward kinematics, Nao (26 joints)",
        per_call(r, 20_000, || {
            forward_kinematics(robot, &mut ws, black_box(&base), black_box(&q))
        }),
    );
    let g = default_gravity();
    let mut tau = vec![0.0; robot.nq()];
    show(
        "forward kinematics + centre of mass + gravity torques",
        per_call(r, 20_000, || {
            forward_kinematics(robot, &mut ws, &base, &q);
            center_of_mass(robot, &mut ws);
            generalized_gravity_fixed(robot, &ws, &g, &mut tau);
        }),
    );
    show(
        "full-body closed-chain pose (planar solve + arms)",
        per_call(r, 5_000, || {
            let _ = black_box(closed_chain_configuration(
                &model,
                &mut ws,
                black_box(pose),
                0.0,
                &mut q,
            ));
        }),
    );
    let settings = StaticsSettings::new(robot);
    show(
        "quasi-static torques of one crawl pose (pose + contacts + QP)",
        per_call(r, 200, || {
            let _ = black_box(pose_statics(&model, &settings, pose));
        }),
    );
    let grid = Grid3::table1();
    let start = Instant::now();
    let table = build_torque_table(&model, &grid, &settings, &|_| {})?;
    show(
        &format!(
            "torque table, {} poses (target 0.1 s for `crawlgait table`, issue #16)",
            grid.len()
        ),
        start.elapsed(),
    );
    let dir = std::env::temp_dir().join(format!("crawlgait-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {dir:?}"))?;
    let path = dir.join("table.bin");
    let start = Instant::now();
    let written = build_torque_table_to_binary(&model, &grid, &settings, &|_| {}, &path);
    let elapsed = start.elapsed();
    let _ = std::fs::remove_dir_all(&dir);
    written.with_context(|| format!("writing {path:?}"))?;
    show(
        "  the same, written as it is built to a new binary file",
        elapsed,
    );
    same_as_stop_26(&model, &settings)?;
    elbow_search_bench(&model, &grid, &settings)?;
    let seed = Seed12 {
        alpha_start_rad: deg_to_rad(-45.0),
        alpha_end_rad: deg_to_rad(-88.0),
        ..Seed12::default()
    };
    let parameterization = GaitParameterization::Seed12(seed);
    let cost = CostModel::new(&model, &table, parameterization, CostSettings::default())?;
    let x = parameterization.nominal_parameters(deg_to_rad(20.0), deg_to_rad(-7.5));
    let mut scratch = cost.scratch();
    let one = per_call(r, 20_000, || {
        let _ = black_box(cost.evaluate(black_box(&x), &mut scratch));
    });
    show("one gait cost evaluation (101 samples)", one);
    let reference = per_call(r, 20_000, || {
        let _ = black_box(cost.evaluate_reference(black_box(&x), &mut scratch));
    });
    show(
        "  the same, straightforward reference evaluation",
        reference,
    );
    let problem = GaitProblem::new(&cost)?;
    let population = spread_population(&problem, &x, 200);
    let mut results = vec![Evaluation::worst(); 200];
    let mut scratches = Vec::new();
    let one_thread = per_call(r, 50, || {
        evaluate_population(&problem, &population, &mut results, &mut scratches, false);
        black_box(results[0]);
    });
    println!(
        "{:<58} {:>12.0} /s",
        "  cost evaluations per second, population 200, one thread",
        200.0 / one_thread.as_secs_f64()
    );
    // What an optimizer run sees: generations back to back through one hot team (its start
    // included), as `Executor::run` evaluates them.
    const GENERATIONS: u32 = 60;
    let mut threads = 1;
    let per_team = per_call(r, 1, || {
        with_team(&problem, true, |mut team| {
            threads = team.threads();
            for _ in 0..GENERATIONS {
                team.evaluate(&population, &mut results);
            }
        });
        black_box(results[0]);
    });
    println!(
        "{:<58} {:>12.0} /s",
        format!("  the same, {GENERATIONS} generations on a hot team of {threads} threads"),
        200.0 * f64::from(GENERATIONS) / per_team.as_secs_f64()
    );
    for kind in [OptimizerKind::Ga, OptimizerKind::Cmaes] {
        let start = Instant::now();
        let result = optimize_gait(
            &cost,
            kind,
            OptimizerTuning::default(),
            1,
            Some(x.clone()),
            Some(200_000),
            NoObserver,
        )?;
        show(
            &format!(
                "{:?} run, budget 200,000 ({} evaluations, {:?})",
                kind, result.result.evaluations, result.result.termination
            ),
            start.elapsed(),
        );
    }
    simulated_second(&model.robot, &q, &base, r)?;
    optimizers_on_the_gait_problem(&model, &table)?;
    Ok(())
}

/// One simulated second of the full Nao holding a stroke pose (1,000 engine steps with every
/// servo working), and the real-time factor it gives (target 10x on one core).
fn simulated_second(
    robot: &crawlgait_core::model::RobotModel,
    q0: &[f64],
    base: &nalgebra::IsometryMatrix3<f64>,
    repeats: usize,
) -> Result<()> {
    let settings = crawlgait_sim::SimSettings::default();
    let n = robot.nq();
    let steps = (1.0 / settings.time_step_s).round() as usize;
    let mut failure = None;
    let per = per_call(repeats.min(3), 1, || {
        let mut world = match crawlgait_sim::RobotWorld::new(robot, &settings, q0, base) {
            Ok(w) => w,
            Err(e) => {
                failure = Some(e);
                return;
            }
        };
        let mut servos = crawlgait_sim::servo::Servos::new(robot, &settings);
        let zero = vec![0.0; n];
        for _ in 0..steps {
            if let Err(e) = servos.step(&mut world, q0, &zero) {
                failure = Some(e);
                return;
            }
        }
        black_box(world.body_placement(0));
    });
    if let Some(e) = failure {
        return Err(anyhow::Error::from(e)).context("the simulated second");
    }
    show("one simulated second of the Nao (rapier, 1 ms steps)", per);
    println!(
        "{:<58} {:>12.1} x",
        "  real-time factor, one core (target 10)",
        1.0 / per.as_secs_f64()
    );
    Ok(())
}

/// `count` points (rows) for the throughput measurement: half near `centre` (a tenth of each
/// range), half spread over the bounds, like a GA population in its first generations. A fixed
/// low-discrepancy sequence (golden-ratio steps), so every run measures the same points.
fn spread_population(problem: &GaitProblem<'_>, centre: &[f64], count: usize) -> Vec<f64> {
    let (lower, upper) = (problem.bounds().lower(), problem.bounds().upper());
    let mut points = Vec::with_capacity(count * lower.len());
    let mut u = 0.5_f64;
    for k in 0..count {
        for j in 0..lower.len() {
            u = (u + 0.618_033_988_749_895).fract();
            let range = upper[j] - lower[j];
            points.push(if k % 2 == 0 {
                (centre[j] + 0.1 * range * (u - 0.5)).clamp(lower[j], upper[j])
            } else {
                lower[j] + u * range
            });
        }
    }
    points
}

/// The CMA-ES settings compared with the GA: the defaults, and variants justified by the
/// problem rather than tuned to a seed.
fn cmaes_variants() -> Vec<(String, CmaesSettings)> {
    let base = CmaesSettings::default();
    vec![
        (
            "defaults (sigma0 0.3, lambda 4 + 3 ln n, IPOP)".to_string(),
            base.clone(),
        ),
        (
            "sigma0 0.1 (the start is the best nominal gait)".to_string(),
            CmaesSettings {
                initial_step_size: 0.1,
                ..base.clone()
            },
        ),
        (
            "lambda 32 (rugged cost: trilinear table, indicators)".to_string(),
            CmaesSettings {
                population_size: Some(32),
                ..base
            },
        ),
    ]
}

/// Median of a non-empty list (mean of the middle two for an even count).
fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Seeds of the optimizer comparison.
const COMPARISON_SEEDS: u64 = 5;
/// CMA-ES gets at most this many times the GA's evaluations.
const BUDGET_FACTOR: u64 = 10;

/// Issue #5 item 7 (c): the GA (MATLAB defaults, population 200, to its stopping rule) against
/// CMA-ES with restarts on the gait problem, both from the best nominal gait: how many
/// evaluations CMA-ES needs to first reach the GA's final best (Deb's rules), per seed, and the
/// median ratio.
fn optimizers_on_the_gait_problem(
    model: &CrawlModel,
    table: &crawlgait_core::statics::table::TorqueTable,
) -> Result<()> {
    println!();
    println!(
        "optimizers on the gait problem (this table, alpha -45 -> -88 deg, T = 1 s, seeds 1..={COMPARISON_SEEDS})"
    );
    println!(
        "  CMA-ES evaluations to first reach the GA's best (Deb's rules) / GA evaluations; target <= 0.2"
    );
    let (start_rad, end_rad) = (deg_to_rad(-45.0), deg_to_rad(-88.0));
    let range = |a: &GridAxis| [a.min, a.max()];
    let gaits = [
        (
            "seed12",
            GaitParameterization::Seed12(Seed12 {
                alpha_start_rad: start_rad,
                alpha_end_rad: end_rad,
                duration_s: 1.0,
                theta3_range_rad: range(&table.grid.theta3),
                theta4_range_rad: range(&table.grid.theta4),
            }),
        ),
        (
            "code9",
            GaitParameterization::Code9(Code9 {
                alpha_start_rad: start_rad,
                alpha_end_rad: end_rad,
                ..Code9::default()
            }),
        ),
    ];
    let nodes = |axis: &GridAxis| -> Vec<f64> { (0..axis.count).map(|i| axis.value(i)).collect() };
    let variants = cmaes_variants();
    for (name, parameterization) in gaits {
        let cost = CostModel::new(model, table, parameterization, CostSettings::default())?;
        let start = best_nominal_gait(
            &cost,
            &nodes(&table.grid.theta3),
            &nodes(&table.grid.theta4),
        )?
        .parameters;
        println!("  {name}:");
        let mut ratios: Vec<Vec<f64>> = vec![Vec::new(); variants.len()];
        for seed in 1..=COMPARISON_SEEDS {
            let c = compare_ga_and_cmaes(&cost, &start, seed, &variants, BUDGET_FACTOR)?;
            println!(
                "    seed {seed}: GA best cost {:.6} violation {:.3e}, {} evaluations, {:.1} ms ({})",
                c.ga_best.cost,
                c.ga_best.violation,
                c.ga_evaluations,
                c.ga_elapsed.as_secs_f64() * 1e3,
                c.ga_termination
            );
            for (k, reach) in c.cmaes.iter().enumerate() {
                let ratio = reach.ratio(c.ga_evaluations);
                ratios[k].push(ratio);
                let outcome = match reach.reached_at {
                    Some(e) => format!("reached after {e} evaluations, ratio {ratio:.3}"),
                    None => format!(
                        "not reached in {} evaluations (best cost {:.6} violation {:.3e})",
                        reach.evaluations, reach.best.cost, reach.best.violation
                    ),
                };
                println!("      CMA-ES {}: {outcome}", reach.label);
            }
        }
        for ((label, _), mut r) in variants.iter().zip(ratios) {
            let m = median(&mut r);
            let shown = if m.is_finite() {
                format!("{m:.3}")
            } else {
                format!("not reached (> {BUDGET_FACTOR})")
            };
            let verdict = if m <= 0.2 { "meets 1/5" } else { "misses 1/5" };
            println!("    median ratio, CMA-ES {label}: {shown} ({verdict})");
        }
    }
    Ok(())
}
