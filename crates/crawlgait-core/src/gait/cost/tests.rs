//! The passes of [`CostModel::evaluate`] against a per-sample evaluation in the reference's
//! order: the same bits, with or without a range or rate indicator on. (The fast kernel against the straightforward reference,
//! to rounding, is tested in `tests/cost.rs`.)

use std::sync::OnceLock;

use proptest::prelude::*;

use super::kernel::CellState;
use super::{CostBreakdown, CostModel, CostSettings, GaitProblem};
use crate::gait::spline::{Code9, GaitParameterization, NaturalSpline, Parameterization, Seed12};
use crate::kinematics::crawl_model::CrawlModel;
use crate::optimize::Problem;
use crate::statics::grid::Grid3;
use crate::statics::table::{PoseRecord, PoseStatus, TorqueTable};
use crate::units::deg_to_rad;

/// The nominal gait's (theta3, theta4) (deg): on grid nodes, so its samples sit on cell edges.
const NOMINAL_DEG: (f64, f64) = (20.0, -7.5);

/// A table on the seed's Table 1 grid with smooth torques, where the poses next to the nominal
/// gait at alpha -60..-55 deg are infeasible, so that gait crosses cells that are not Ok.
fn table_with_a_hole() -> TorqueTable {
    let grid = Grid3::table1();
    let near = |a: f64, b_deg: f64| (a - deg_to_rad(b_deg)).abs() < deg_to_rad(1.0);
    let poses = (0..grid.len())
        .map(|index| {
            let [theta3, theta4, alpha] = grid.point(index);
            let hole = near(theta3, NOMINAL_DEG.0)
                && near(theta4, NOMINAL_DEG.1)
                && (deg_to_rad(-60.5)..deg_to_rad(-54.5)).contains(&alpha);
            PoseRecord {
                status: if hole {
                    PoseStatus::Infeasible
                } else {
                    PoseStatus::Ok
                },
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
    let names = ["LAnklePitch", "LKneePitch", "LHipPitch", "LShoulderPitch"];
    TorqueTable::new(
        grid,
        "synthetic, with a hole",
        names.map(String::from).to_vec(),
        Vec::new(),
        Vec::new(),
        poses,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// The cost models of the three parameterisations on the table with a hole, built once.
fn costs() -> &'static [CostModel; 3] {
    static COSTS: OnceLock<[CostModel; 3]> = OnceLock::new();
    COSTS.get_or_init(|| {
        let (model, _) = CrawlModel::nao().unwrap_or_else(|e| panic!("{e}"));
        let table = table_with_a_hole();
        let seed = Seed12 {
            alpha_start_rad: deg_to_rad(-30.0),
            alpha_end_rad: deg_to_rad(-88.0),
            ..Seed12::default()
        };
        // The original code's own start (16.5, 27.5 deg) lies outside the table, so every
        // such gait would take the general path: start at the nominal instead.
        let code = Code9 {
            alpha_start_rad: deg_to_rad(-30.0),
            alpha_end_rad: deg_to_rad(-88.0),
            theta3_start_rad: deg_to_rad(NOMINAL_DEG.0),
            theta4_start_rad: deg_to_rad(NOMINAL_DEG.1),
            ..Code9::default()
        };
        let spline = NaturalSpline {
            alpha_start_rad: deg_to_rad(-30.0),
            alpha_end_rad: deg_to_rad(-88.0),
            ..NaturalSpline::with_knots(5)
        };
        [
            GaitParameterization::Seed12(seed),
            GaitParameterization::Code9(code),
            GaitParameterization::NaturalSpline(spline),
        ]
        .map(|p| {
            CostModel::new(&model, &table, p, CostSettings::default())
                .unwrap_or_else(|e| panic!("{e}"))
        })
    })
}

/// Every number of a breakdown, as bits.
fn bits(b: &CostBreakdown) -> Vec<u64> {
    let v = b.violations;
    [
        b.torque_cost,
        b.penalty,
        b.seed_total,
        b.violation_measure,
        v.theta3_range_s,
        v.theta4_range_s,
        v.alpha_range_s,
        v.hip_height_s,
        v.alpha_rate_s,
        v.joint_limits_s,
        v.body_in_floor_s,
        v.no_torque_s,
    ]
    .map(f64::to_bits)
    .to_vec()
}

/// Evaluates `params` both ways, asserts the same bits, and says whether the fast passes ran
/// (no range or rate indicator on) and which cell states the samples met.
fn assert_paths_agree(cost: &CostModel, params: &[f64]) -> (bool, [bool; 3]) {
    let mut scratch = cost.scratch();
    let fast = cost
        .evaluate(params, &mut scratch)
        .unwrap_or_else(|e| panic!("{e}"));
    cost.sample_angles(params, &mut scratch)
        .unwrap_or_else(|e| panic!("{e}"));
    let [theta3, theta4, alpha] = &scratch.angles;
    let angles = [theta3.as_slice(), theta4.as_slice(), alpha.as_slice()];
    let general = cost.evaluate_per_sample(angles, &scratch.alpha_rate);
    assert_eq!(
        bits(&fast),
        bits(&general),
        "fast {fast:?} vs general {general:?}"
    );
    let fast_path = !cost.any_range_indicator(angles, &scratch.alpha_rate);
    let mut states = [false; 3];
    for ((&t3, &t4), &a) in theta3.iter().zip(theta4).zip(alpha) {
        let (state, _, _, _) = cost.fast.locate(t3, t4, a);
        states[match state {
            CellState::NotOk => 0,
            CellState::Safe => 1,
            CellState::Check => 2,
        }] = true;
    }
    (fast_path, states)
}

#[test]
fn the_nominal_gait_takes_the_fast_passes_through_every_cell_state_with_the_same_bits() {
    let (theta3, theta4) = (deg_to_rad(NOMINAL_DEG.0), deg_to_rad(NOMINAL_DEG.1));
    for cost in costs() {
        let params = cost.parameterization.nominal_parameters(theta3, theta4);
        let (fast_path, [not_ok, safe, check]) = assert_paths_agree(cost, &params);
        assert!(
            fast_path,
            "the nominal gait has no range or rate indicator on"
        );
        assert!(not_ok && safe && check, "{not_ok} {safe} {check}");
        let b = cost
            .evaluate(&params, &mut cost.scratch())
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(b.violations.no_torque_s > 0.0 && b.torque_cost > 0.0);
    }
}

#[test]
fn a_gait_beyond_the_table_checks_every_sample_with_the_same_bits() {
    let cost = &costs()[0];
    let params = cost
        .parameterization
        .nominal_parameters(deg_to_rad(50.0), deg_to_rad(-7.5));
    let (fast_path, _) = assert_paths_agree(cost, &params);
    assert!(!fast_path);
    // Through the hole with alpha rising at first (a rate indicator on): every sample checked,
    // cells that are not Ok among them.
    let mut params = cost
        .parameterization
        .nominal_parameters(deg_to_rad(NOMINAL_DEG.0), deg_to_rad(NOMINAL_DEG.1));
    params[9] = deg_to_rad(-20.0);
    let (fast_path, [not_ok, _, _]) = assert_paths_agree(cost, &params);
    assert!(!fast_path && not_ok);
    let b = cost
        .evaluate(&params, &mut cost.scratch())
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(b.violations.alpha_rate_s > 0.0 && b.violations.no_torque_s > 0.0);
}

#[test]
fn one_scratch_reused_across_gaits_gives_the_bits_of_a_fresh_one() {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut uniform =
        |low: f64, high: f64| low + (high - low) * crate::optimize::random::uniform(&mut rng);
    for cost in costs() {
        let problem = GaitProblem::new(cost).unwrap_or_else(|e| panic!("{e}"));
        let (lower, upper) = (problem.bounds().lower(), problem.bounds().upper());
        let mut reused = cost.scratch();
        let mut fast_paths = 0;
        for k in 0..400 {
            // Nominal gaits anywhere on the table (no range indicator: the listed samples only,
            // as many as their cells need) alternate with points anywhere in the bounds.
            let params: Vec<f64> = if k % 2 == 0 {
                let theta3 = deg_to_rad(uniform(-5.0, 45.0));
                let theta4 = deg_to_rad(uniform(-30.0, 15.0));
                cost.parameterization.nominal_parameters(theta3, theta4)
            } else {
                lower
                    .iter()
                    .zip(upper)
                    .map(|(&l, &u)| uniform(l, u))
                    .collect()
            };
            let again = cost
                .evaluate(&params, &mut reused)
                .unwrap_or_else(|e| panic!("{e}"));
            let fresh = cost
                .evaluate(&params, &mut cost.scratch())
                .unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(bits(&again), bits(&fresh), "gait {k}: {params:?}");
            fast_paths += usize::from(
                again.violations.theta3_range_s == 0.0
                    && again.violations.theta4_range_s == 0.0
                    && again.violations.alpha_range_s == 0.0
                    && again.violations.alpha_rate_s == 0.0,
            );
        }
        assert!(
            fast_paths >= 100,
            "{fast_paths} gaits took the listed samples only"
        );
    }
}

#[test]
fn a_non_finite_parameter_is_an_error_not_a_feasible_gait() {
    let cost = &costs()[0];
    let nominal = cost
        .parameterization
        .nominal_parameters(deg_to_rad(NOMINAL_DEG.0), deg_to_rad(NOMINAL_DEG.1));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for k in [0, 5, 11] {
            let mut params = nominal.clone();
            params[k] = bad;
            let mut scratch = cost.scratch();
            for result in [
                cost.evaluate(&params, &mut scratch),
                cost.evaluate_reference(&params, &mut scratch),
            ] {
                match result {
                    Err(crate::Error::NonFinite { field, .. }) => {
                        assert_eq!(field, format!("gait parameter {k}"));
                    }
                    other => panic!("parameter {k} = {bad}: {other:?}"),
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Seed12 gaits inside and around the table, with alpha falling (mostly the fast passes)
    /// or not (the general path): the two paths agree bit for bit.
    #[test]
    fn both_paths_give_the_same_bits(
        theta3 in prop::array::uniform4(-8.0f64..48.0),
        theta4 in prop::array::uniform4(-33.0f64..18.0),
        alpha_inner in prop::array::uniform2(-92.0f64..-26.0),
        parameterization in 0usize..3,
    ) {
        let cost = &costs()[parameterization];
        let seed12: Vec<f64> = theta3
            .iter()
            .chain(&theta4)
            .chain(&[-30.0, alpha_inner[0].max(alpha_inner[1]), alpha_inner[0].min(alpha_inner[1]), -88.0])
            .map(|&d| deg_to_rad(d))
            .collect();
        let params = match parameterization {
            // Code9 takes 9 polynomial coefficients: reuse the draws, scaled to a few degrees.
            1 => seed12[..9].iter().map(|x| 0.1 * x).collect(),
            2 => {
                let n = cost.parameterization.dimension();
                seed12.iter().cycle().take(n).copied().collect()
            }
            _ => seed12,
        };
        assert_paths_agree(cost, &params);
    }
}

/// The cost's torque joints come from the profile's planar joints (the left side, else the
/// right); a table without either side's columns is refused, naming the joints the profile wants.
#[test]
fn the_torque_joints_are_the_profiles() {
    let (model, _) = CrawlModel::nao().unwrap();
    let parameterization = GaitParameterization::Seed12(Seed12::default());
    let cost = &costs()[0];
    assert_eq!(
        cost.torque_joints,
        ["LAnklePitch", "LKneePitch", "LHipPitch", "LShoulderPitch"].map(String::from)
    );
    let mut right = table_with_a_hole();
    right.torque_names = ["RAnklePitch", "RKneePitch", "RHipPitch", "RShoulderPitch"]
        .map(String::from)
        .to_vec();
    let on_right = CostModel::new(&model, &right, parameterization, CostSettings::default());
    assert_eq!(on_right.unwrap().torque_joints[3], "RShoulderPitch");
    let mut neither = table_with_a_hole();
    neither.torque_names = ["A", "B", "C", "D"].map(String::from).to_vec();
    let err = CostModel::new(&model, &neither, parameterization, CostSettings::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("LAnklePitch, LKneePitch, LHipPitch, LShoulderPitch") && err.contains("A, B"),
        "{err}"
    );
}
