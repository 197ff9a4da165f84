//! Helpers shared by the gait-cost integration tests (`cost*.rs`): the embedded Nao, synthetic
//! torque tables, Seed12 gaits and their evaluation.
#![allow(dead_code, unused_imports)] // each test file uses a different subset

use approx::assert_relative_eq;
use crawlgait_core::Error;
use crawlgait_core::gait::cost::{CostBreakdown, CostModel, CostSettings, GaitProblem};
use crawlgait_core::gait::spline::{
    Code9, GaitParameterization, NaturalSpline, Parameterization, Seed12, dot4,
};
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::optimize::{
    Cmaes, CmaesSettings, Executor, ExecutorSettings, GaSettings, GeneticAlgorithm,
    OptimizationResult,
};
use crawlgait_core::statics::grid::Grid3;
use crawlgait_core::statics::table::{PoseRecord, PoseStatus, TorqueTable};
use crawlgait_core::units::{deg_to_rad, rad_to_deg};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Torque columns of the synthetic tables, deliberately not in the seed's order and with an extra
/// column, so the cost must pick its four joints by name.
pub const NAMES: [&str; 5] = [
    "LElbowYaw",
    "LShoulderPitch",
    "LAnklePitch",
    "LHipPitch",
    "LKneePitch",
];

pub fn nao() -> CrawlModel {
    CrawlModel::nao().unwrap_or_else(|e| panic!("{e}")).0
}

/// A table on `grid`, every pose Ok, with seed-order torques `[ankle, knee, hip, shoulder]` =
/// `torques([theta3, theta4, alpha])`.
pub fn synthetic_table(grid: Grid3, torques: impl Fn([f64; 3]) -> [f64; 4]) -> TorqueTable {
    let poses = (0..grid.len())
        .map(|index| {
            let [ankle, knee, hip, shoulder] = torques(grid.point(index));
            PoseRecord {
                status: PoseStatus::Ok,
                // In NAMES order; the elbow column is junk the cost must not read.
                torques_nm: vec![1e3, shoulder, ankle, hip, knee],
                angles_rad: Vec::new(),
                contact_forces_n: Vec::new(),
                limit_violations: Vec::new(),
            }
        })
        .collect();
    TorqueTable::new(
        grid,
        "synthetic (analytic torques)",
        NAMES.map(String::from).to_vec(),
        Vec::new(),
        Vec::new(),
        poses,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

pub fn seed12(alpha_start_deg: f64, alpha_end_deg: f64, duration_s: f64) -> Seed12 {
    Seed12 {
        alpha_start_rad: deg_to_rad(alpha_start_deg),
        alpha_end_rad: deg_to_rad(alpha_end_deg),
        duration_s,
        ..Default::default()
    }
}

pub fn cost_model(table: &TorqueTable, gait: Seed12, settings: CostSettings) -> CostModel {
    CostModel::new(&nao(), table, GaitParameterization::Seed12(gait), settings)
        .unwrap_or_else(|e| panic!("{e}"))
}

pub fn evaluate(cost: &CostModel, params: &[f64]) -> CostBreakdown {
    cost.evaluate(params, &mut cost.scratch())
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Seed12 parameters from Bezier control values in degrees (alpha's ends are the fields').
pub fn controls_deg(theta3: [f64; 4], theta4: [f64; 4], alpha: [f64; 4]) -> Vec<f64> {
    theta3
        .iter()
        .chain(&theta4)
        .chain(&alpha)
        .map(|&d| deg_to_rad(d))
        .collect()
}

/// Control values of a straight line from `a` to `b` (equally spaced controls).
pub fn line(a: f64, b: f64) -> [f64; 4] {
    [a, a + (b - a) / 3.0, a + 2.0 * (b - a) / 3.0, b]
}

// ---------------------------------------------------------------------------------------------
// Part 1: synthetic tables.

/// Smooth (non-polynomial) torques of all three angles.
pub fn smooth_torques([theta3, theta4, alpha]: [f64; 3]) -> [f64; 4] {
    [
        1.0 + theta3.sin() + 0.5 * alpha.cos(),
        -0.5 + (2.0 * theta4).cos() * alpha,
        0.8 * (theta3 - theta4).cos() + 0.3 * alpha * alpha,
        0.2 + 0.4 * (alpha + theta3).sin(),
    ]
}

/// A curved gait: every angle is a genuine cubic.
pub fn curved_params() -> Vec<f64> {
    controls_deg(
        [15.0, 30.0, 5.0, 20.0],
        [-5.0, -20.0, 5.0, -10.0],
        [-30.0, -40.0, -75.0, -88.0],
    )
}

/// Relative difference of the torque cost with 101 and with 1001 samples.
pub fn quadrature_relative_difference(table: &TorqueTable, params: &[f64]) -> (f64, f64, f64) {
    let gait = seed12(-30.0, -88.0, 1.0);
    let coarse = cost_model(table, gait, CostSettings::default());
    let fine = cost_model(
        table,
        gait,
        CostSettings {
            samples: 1001,
            ..Default::default()
        },
    );
    let (c, f) = (
        evaluate(&coarse, params).torque_cost,
        evaluate(&fine, params).torque_cost,
    );
    (c, f, ((c - f) / f).abs())
}

pub const VREP_TABLE: &str = "reference/vrep3_TorqueTable1_5deg.txt";

pub fn vrep_table() -> Option<TorqueTable> {
    let path = super::common::shared_file(VREP_TABLE)?;
    Some(TorqueTable::load(&path).unwrap_or_else(|e| panic!("{e}")))
}
