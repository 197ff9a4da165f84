//! The optimizers (CMA-ES, GA) on the gait cost against the best nominal gait of a grid search.
//! Needs the V-REP reference table (`shared/reference/vrep3_TorqueTable1_5deg.txt`; set
//! `CRAWLGAIT_SHARED` when the repository is not beside `shared/`), and is skipped with a note
//! otherwise. Run with `-- --nocapture` to see the numbers.

mod common;
mod cost_support;

use approx::assert_relative_eq;
use cost_support::*;
use crawlgait_core::gait::cost::{CostBreakdown, CostModel, CostSettings, GaitProblem};
use crawlgait_core::gait::spline::{GaitParameterization, Parameterization};
use crawlgait_core::optimize::{
    Cmaes, CmaesSettings, Executor, ExecutorSettings, GaSettings, GeneticAlgorithm,
    OptimizationResult,
};
use crawlgait_core::statics::table::TorqueTable;
use crawlgait_core::units::{deg_to_rad, rad_to_deg};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The best nominal gait (theta3, theta4 held at table nodes within the parameterization's
/// bounds, alpha linear): `(theta3, theta4, breakdown)` of the best feasible one if any, and of
/// the least-violating one.
struct NominalSearch {
    best_feasible: Option<(f64, f64, CostBreakdown)>,
    least_violating: (f64, f64, CostBreakdown),
    feasible_count: usize,
    count: usize,
}

fn nominal_grid_search(cost: &CostModel, table: &TorqueTable) -> NominalSearch {
    let GaitParameterization::Seed12(gait) = cost.parameterization else {
        panic!("Seed12 expected");
    };
    let mut scratch = cost.scratch();
    let mut best_feasible: Option<(f64, f64, CostBreakdown)> = None;
    let mut least_violating: Option<(f64, f64, CostBreakdown)> = None;
    let (mut feasible_count, mut count) = (0, 0);
    let inside = |x: f64, [lo, hi]: [f64; 2]| x >= lo - 1e-9 && x <= hi + 1e-9;
    for i3 in 0..table.grid.theta3.count {
        let theta3 = table.grid.theta3.value(i3);
        if !inside(theta3, gait.theta3_range_rad) {
            continue;
        }
        for i4 in 0..table.grid.theta4.count {
            let theta4 = table.grid.theta4.value(i4);
            if !inside(theta4, gait.theta4_range_rad) {
                continue;
            }
            count += 1;
            let b = cost
                .evaluate(&gait.nominal_parameters(theta3, theta4), &mut scratch)
                .unwrap_or_else(|e| panic!("{e}"));
            let key = (b.violation_measure, b.torque_cost);
            if least_violating
                .as_ref()
                .is_none_or(|(_, _, l)| key < (l.violation_measure, l.torque_cost))
            {
                least_violating = Some((theta3, theta4, b));
            }
            if b.violations.total_s() <= 0.0 {
                feasible_count += 1;
                if best_feasible
                    .as_ref()
                    .is_none_or(|(_, _, f)| b.torque_cost < f.torque_cost)
                {
                    best_feasible = Some((theta3, theta4, b));
                }
            }
        }
    }
    NominalSearch {
        best_feasible,
        least_violating: least_violating.unwrap_or_else(|| panic!("no nominal gait in bounds")),
        feasible_count,
        count,
    }
}

fn run_cmaes(cost: &CostModel, start: Vec<f64>, seed: u64) -> OptimizationResult {
    let problem = GaitProblem::new(cost).unwrap_or_else(|e| panic!("{e}"));
    let solver = Cmaes::new(CmaesSettings {
        initial_point: Some(start),
        ..Default::default()
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let settings = ExecutorSettings {
        max_evaluations: Some(20_000),
        ..Default::default()
    };
    Executor::new(&problem, solver, settings)
        .run(&mut ChaCha8Rng::seed_from_u64(seed))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn run_ga(cost: &CostModel, start: Vec<f64>, seed: u64) -> OptimizationResult {
    let problem = GaitProblem::new(cost).unwrap_or_else(|e| panic!("{e}"));
    let solver = GeneticAlgorithm::new(GaSettings {
        initial_points: vec![start],
        ..Default::default()
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let settings = ExecutorSettings {
        max_evaluations: Some(20_000),
        ..Default::default()
    };
    Executor::new(&problem, solver, settings)
        .run(&mut ChaCha8Rng::seed_from_u64(seed))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn describe(b: &CostBreakdown) -> String {
    let v = b.violations;
    format!(
        "torque cost {:.6}, violations (s): theta3 {:.2} theta4 {:.2} alpha {:.2} hip {:.2} \
         rate {:.2} limits {:.2} no-torque {:.2}",
        b.torque_cost,
        v.theta3_range_s,
        v.theta4_range_s,
        v.alpha_range_s,
        v.hip_height_s,
        v.alpha_rate_s,
        v.joint_limits_s,
        v.no_torque_s
    )
}

/// Runs both optimizers from the best nominal gait and checks them against it.
fn optimizers_beat_the_best_nominal(alpha_start_deg: f64, alpha_end_deg: f64) {
    let Some(table) = vrep_table() else {
        return;
    };
    let gait = seed12(alpha_start_deg, alpha_end_deg, 1.0);
    let cost = cost_model(&table, gait, CostSettings::default());
    let search = nominal_grid_search(&cost, &table);
    println!(
        "V-REP table, Seed12 alpha {alpha_start_deg} -> {alpha_end_deg} deg: {} of {} nominal gaits on the \
         table's theta3/theta4 nodes are feasible",
        search.feasible_count, search.count
    );
    let (t3, t4, least) = search.least_violating;
    println!(
        "  least-violating nominal: theta3 {:.1} theta4 {:.1} deg, {}",
        rad_to_deg(t3),
        rad_to_deg(t4),
        describe(&least)
    );
    let start = match search.best_feasible {
        Some((t3, t4, b)) => {
            println!(
                "  best feasible nominal: theta3 {:.1} theta4 {:.1} deg, torque cost {:.6}",
                rad_to_deg(t3),
                rad_to_deg(t4),
                b.torque_cost
            );
            gait.nominal_parameters(t3, t4)
        }
        None => {
            println!("  no nominal gait is feasible: comparing violation times instead");
            gait.nominal_parameters(t3, t4)
        }
    };
    for (name, result) in [
        ("CMA-ES", run_cmaes(&cost, start.clone(), 7)),
        ("GA", run_ga(&cost, start.clone(), 7)),
    ] {
        let b = evaluate(&cost, &result.x);
        let reference = search
            .best_feasible
            .map_or(least.torque_cost, |(_, _, f)| f.torque_cost);
        println!(
            "  {name}: {} evaluations, {} generations ({}), {}; ratio to the {} nominal {:.4}",
            result.evaluations,
            result.generations,
            result.termination,
            describe(&b),
            if search.best_feasible.is_some() {
                "best feasible"
            } else {
                "least-violating"
            },
            b.torque_cost / reference
        );
        assert!(result.evaluations <= 20_000 + 1_000);
        match search.best_feasible {
            Some(_) => {
                assert!(
                    result.is_feasible(),
                    "{name} found no feasible gait from the best feasible nominal: {}",
                    describe(&b)
                );
                assert_relative_eq!(b.violations.total_s(), 0.0);
                assert!(
                    b.torque_cost < reference,
                    "{name}: {} not below the best feasible nominal {reference}",
                    b.torque_cost
                );
            }
            None => {
                // No nominal gait is feasible; the optimizer must at least violate for less time
                // than the least-violating nominal it started from.
                assert!(
                    b.violations.total_s() <= least.violations.total_s() + 1e-12,
                    "{name}: {} s of violation, the least-violating nominal {} s",
                    b.violations.total_s(),
                    least.violations.total_s()
                );
            }
        }
    }
}

// With alpha ending at -88 deg no gait is feasible in the cost model on the V-REP table: the
// table's alpha = -90 deg nodes all violate LElbowRoll (see
// `exact_poses_within_joint_limits_by_alpha`), and the cost interpolates the non-negative limit
// excess trilinearly, so every sample with alpha below the last node (-85 deg on this 5 deg grid)
// gets a positive excess (0.4 x 0.026 rad at -88 deg). These two runs check only that the
// optimizers reduce the violation time; the -85 deg runs check the real claim.

#[test]
fn optimizers_reduce_the_violation_from_alpha_minus_30_to_minus_88() {
    optimizers_beat_the_best_nominal(-30.0, -88.0);
}

#[test]
fn optimizers_reduce_the_violation_from_alpha_minus_45_to_minus_88() {
    optimizers_beat_the_best_nominal(-45.0, -88.0);
}

#[test]
fn optimizers_beat_the_best_nominal_from_alpha_minus_30_to_minus_85() {
    optimizers_beat_the_best_nominal(-30.0, -85.0);
}

#[test]
fn optimizers_beat_the_best_nominal_from_alpha_minus_45_to_minus_85() {
    optimizers_beat_the_best_nominal(-45.0, -85.0);
}

#[test]
fn grid_centre_nominal_on_the_vrep_table() {
    // The lead's figures: torque cost ~1.72 and 0.4 s of joint-limit violation.
    let Some(table) = vrep_table() else {
        return;
    };
    let gait = seed12(-30.0, -88.0, 1.0);
    let cost = cost_model(&table, gait, CostSettings::default());
    let b = evaluate(
        &cost,
        &gait.nominal_parameters(deg_to_rad(20.0), deg_to_rad(-7.5)),
    );
    println!(
        "V-REP grid-centre nominal: {}, hip threshold {:.4} m",
        describe(&b),
        cost.hip_threshold_m
    );
    assert!(b.torque_cost > 1.5 && b.torque_cost < 2.0);
    assert!(b.violations.joint_limits_s > 0.0);
    let (coarse, fine, relative) = quadrature_relative_difference(&table, &curved_params());
    println!(
        "V-REP curved gait: 101 samples {coarse:.8}, 1001 samples {fine:.8}, relative \
         difference {relative:.3e}"
    );
    assert!(relative < 1e-2, "relative difference {relative}");
}

#[test]
fn same_seed_gives_the_same_bits() {
    let Some(table) = vrep_table() else {
        return;
    };
    let gait = seed12(-30.0, -88.0, 1.0);
    let cost = cost_model(&table, gait, CostSettings::default());
    let start = gait.nominal_parameters(deg_to_rad(20.0), deg_to_rad(-7.5));
    let bits = |r: &OptimizationResult| -> (Vec<u64>, u64, u64, u64) {
        (
            r.x.iter().map(|v| v.to_bits()).collect(),
            r.evaluation.cost.to_bits(),
            r.evaluation.violation.to_bits(),
            r.evaluations,
        )
    };
    let first = run_cmaes(&cost, start.clone(), 11);
    let second = run_cmaes(&cost, start.clone(), 11);
    assert_eq!(bits(&first), bits(&second));
    let first = run_ga(&cost, start.clone(), 11);
    let second = run_ga(&cost, start, 11);
    assert_eq!(bits(&first), bits(&second));
}

/// The exact full-body poses (not the table): how many (theta3, theta4) on a 2.5 deg grid over
/// the Table 1 range keep every joint within its URDF limits at each alpha. The Nao has such poses
/// at every alpha from -30 to -88 deg (fewer near -30: the ankle pitch limit) and none at -90 deg
/// (LElbowRoll), which is why a table's alpha = -90 deg nodes all violate the limits.
#[test]
fn exact_poses_within_joint_limits_by_alpha() {
    use crawlgait_core::kinematics::crawl_pose::{closed_chain_configuration, limit_excess};
    let model = nao();
    let mut ws = model.workspace();
    let mut q = vec![0.0; model.robot.nq()];
    for alpha_deg in [-30.0, -35.0, -45.0, -60.0, -85.0, -88.0, -90.0] {
        let (mut within, mut total) = (0, 0);
        let mut binding = std::collections::BTreeSet::new();
        for i3 in 0..=20 {
            for i4 in 0..=18 {
                let p = [
                    deg_to_rad(-5.0 + 2.5 * i3 as f64),
                    deg_to_rad(-30.0 + 2.5 * i4 as f64),
                    deg_to_rad(alpha_deg),
                ];
                if closed_chain_configuration(&model, &mut ws, p, 0.0, &mut q).is_err() {
                    continue;
                }
                total += 1;
                let (joint, excess) = (0..model.robot.nq())
                    .map(|j| (j, limit_excess(&model.robot, j, q[j])))
                    .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
                if excess < 1e-6 {
                    within += 1;
                } else {
                    binding.insert(model.robot.joints()[joint].name.clone());
                }
            }
        }
        println!(
            "exact poses at alpha {alpha_deg} deg: {within} of {total} within the joint limits \
             (binding: {binding:?})"
        );
        assert_eq!(total, 21 * 19, "the Table 1 grid is reachable");
        if alpha_deg > -89.0 {
            assert!(within > 0, "no pose within limits at alpha {alpha_deg}");
        } else {
            assert_eq!(within, 0);
            assert!(binding.contains("LElbowRoll") || binding.contains("RElbowRoll"));
        }
    }
}
