//! The cost of a closed-chain gait, exactly as the seed defines it (eqs 4.29-4.35), reported as a
//! breakdown: torque cost and constraint violations apart, never one number.
//!
//! * Torque cost `c_tau(t) = sum_i w_i tau_i(t)^2` with `w = [1, 1, 1, 5]` for ankle, knee, hip
//!   and shoulder pitch (4.29), the torques from the pseudo-static table (4.28).
//! * Indicators (4.30-4.33): theta3 or theta4 outside the table range, alpha outside its range,
//!   the hip below the height at which the body touches the floor, `d alpha / dt >= 0`; beyond the
//!   seed, any joint of the full-body pose outside its URDF limits, and a sample whose torque
//!   cannot be interpolated (outside the table, or next to a pose the table could not solve).
//! * `c_s = integral_0^T c_tau + C_v * sum(indicators) dt` (4.34-4.35).
//!
//! Quadrature: the trapezoidal rule on `samples` uniform samples (default 101, dt = 0.01 s for
//! T = 1 s, as the original code). Violations are reported as the time (s) each indicator is on.
//!
//! For the optimizer, [`GaitProblem`] returns the torque cost as the objective and a violation
//! measure (indicator time plus how far each constraint is exceeded, so infeasible candidates are
//! still ranked) that is zero exactly when every indicator is off: feasibility first, then cost.
//!
//! Hip height, the joint-limit margin (signed: the smallest distance of any joint inside its
//! limits, negative beyond one) and the lowest point of the body are interpolated on the table's
//! grid from the full-body poses of the crawl model (cheap in the inner loop). A signed margin
//! interpolates across a limit boundary without flagging the safe side, as a clipped excess would.
//! [`CostModel::exact_violations`] re-checks a gait's samples with the exact poses.
//!
//! Speed: [`CostModel::evaluate`] allocates nothing and runs in passes over the samples
//! (`cost/passes.rs`): the angles at every sample (for [`Seed12`](crate::gait::spline::Seed12)
//! and [`Code9`](crate::gait::spline::Code9) from cubic weights computed once per cost model,
//! bit-identical to [`Parameterization::sample_into`]); one test whether any range or rate
//! indicator is on (if so, the gait is infeasible and every sample's indicators are checked);
//! then locating every sample, the torque cost, and the indicators of the cells that need them, on a
//! specialised trilinear kernel (`cost/kernel.rs`: per-cell blocks of the torques' trilinear
//! polynomial coefficients, pre-scaled by the square roots of their weights; cells whose corners
//! all clear every indicator threshold skip the indicator channels), with the same bits as one
//! sample at a time (unit-tested).
//! [`CostModel::evaluate_reference`] (`cost/reference.rs`) is the straightforward evaluation
//! through [`GridInterpolator::evaluate_clamped`]; the fast path agrees with it to 1e-12 relative
//! in the torque cost and exactly in every indicator time (property-tested in `tests/cost.rs`).
//! Callgrind, Seed12 grid-centre nominal gait: 24.2k instructions per evaluation on the V-REP
//! table, alpha -30 to -88 deg (the `cost` bench; its 5 deg cells put a quarter of the samples in
//! cells whose indicators must be checked), and 19.0k on our own table, alpha -45 to -88 deg
//! (`crawlgait bench`; 19.2k over its population of 200), against 29.5k and 26.3k for one loop
//! doing everything per sample and 80k for the reference. The single loop was latency-bound
//! (the same time at a fifth fewer instructions with AVX2); the passes are not: cutting their
//! instructions by 11% (21.6k to 19.2k over the bench's population) cut the time by 20%
//! (interleaved runs of `crawlgait bench`). They run 2x faster on one thread than the single
//! loop.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::gait::spline::{GaitParameterization, Parameterization};
use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::crawl_pose::{closed_chain_configuration, collision_height_range};
use crate::optimize::problem::{Bounds, Evaluation, LinearEqualities, Problem};
use crate::statics::interpolate::{GridInterpolator, InterpolationMethod};
use crate::statics::table::TorqueTable;
use crate::units::deg_to_rad;
use crate::{Error, Result};

mod kernel;
mod passes;
mod reference;
#[cfg(test)]
mod tests;

pub use passes::CostScratch;
use passes::SampleWeights;

/// The largest C_v [`CostSettings`] accepts: far above any torque cost (the seed's 1e5 is
/// already), and low enough that C_v times a violation time stays finite.
pub const MAX_VIOLATION_CONSTANT: f64 = 1e12;

/// Settings of the cost (4.29-4.35).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CostSettings {
    /// Number of uniform samples over [0, T] for the trapezoidal rule (default 101).
    pub samples: usize,
    /// Weights of ankle, knee, hip and shoulder pitch torques (default the seed's 1, 1, 1, 5).
    pub weights: [f64; 4],
    /// C_v: the penalty per second of violation (default 1e5, the original code's per-sample
    /// penalty spread over its 0.01 s samples would be 1e7; we report violations apart anyway).
    pub violation_constant: f64,
    /// Whether every joint of the full-body pose must stay within its URDF limits (default true).
    pub joint_limits: bool,
}

impl Default for CostSettings {
    fn default() -> Self {
        Self {
            samples: 101,
            weights: [1.0, 1.0, 1.0, 5.0],
            violation_constant: 1e5,
            joint_limits: true,
        }
    }
}

impl CostSettings {
    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        if self.samples < 2 || self.samples > 100_000 {
            return Err(Error::invalid_parameter(
                "cost samples",
                self.samples,
                "must be between 2 and 100000",
            ));
        }
        for (i, w) in self.weights.iter().enumerate() {
            if !(w.is_finite() && *w >= 0.0) {
                return Err(Error::invalid_parameter(
                    format!("cost weight {i}"),
                    w,
                    "weights must be finite and >= 0",
                ));
            }
        }
        if !(self.violation_constant >= 0.0 && self.violation_constant <= MAX_VIOLATION_CONSTANT) {
            return Err(Error::invalid_parameter(
                "violation constant C_v",
                self.violation_constant,
                format!("must be between 0 and {MAX_VIOLATION_CONSTANT:e}"),
            ));
        }
        Ok(())
    }
}

/// Time (s) during which each indicator is on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Violations {
    /// theta3 outside the table range (4.30).
    pub theta3_range_s: f64,
    /// theta4 outside the table range (4.30).
    pub theta4_range_s: f64,
    /// alpha outside [alpha_end, alpha_start] (4.31).
    pub alpha_range_s: f64,
    /// Hip below the floor-contact height (4.32).
    pub hip_height_s: f64,
    /// d alpha/dt >= 0 (4.33).
    pub alpha_rate_s: f64,
    /// A joint of the full-body pose beyond its URDF limits (beyond the seed).
    pub joint_limits_s: f64,
    /// A collision shape of the body below the floor (beyond the seed).
    #[serde(default)]
    pub body_in_floor_s: f64,
    /// Torques not available: outside the table or next to an unsolvable pose (beyond the seed).
    pub no_torque_s: f64,
}

impl Violations {
    /// Sum of all indicator times (s).
    pub fn total_s(&self) -> f64 {
        self.theta3_range_s
            + self.theta4_range_s
            + self.alpha_range_s
            + self.hip_height_s
            + self.alpha_rate_s
            + self.joint_limits_s
            + self.body_in_floor_s
            + self.no_torque_s
    }
}

/// The cost of one gait, broken down.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct CostBreakdown {
    /// integral of c_tau over [0, T] (N^2 m^2 s), over the samples where torques exist.
    pub torque_cost: f64,
    /// Indicator times.
    pub violations: Violations,
    /// C_v times the total indicator time.
    pub penalty: f64,
    /// torque_cost + penalty: the seed's c_s (4.35).
    pub seed_total: f64,
    /// The optimizer's violation measure (0 iff feasible).
    pub violation_measure: f64,
}

/// Channels of the cost interpolant.
const HIP: usize = 4;
const LIMIT_MARGIN: usize = 5;
const LOWEST: usize = 6;
const CHANNELS: usize = 7;
const _: () =
    assert!(CHANNELS > kernel::TORQUES && CHANNELS <= kernel::TORQUES + kernel::INDICATORS);
/// Tolerance (rad, m) of the limit and floor indicators.
const INDICATOR_TOLERANCE: f64 = 1e-6;
/// Tolerance (rad) of the theta3, theta4 and alpha range indicators.
const RANGE_TOLERANCE: f64 = 1e-9;

/// The running sums of [`CostModel::evaluate`] over the samples.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    torque_cost: f64,
    violations: Violations,
    measure: f64,
}

/// The cost of gaits for one crawl model and torque table: immutable, shared by threads.
#[derive(Debug, Clone)]
pub struct CostModel {
    interpolant: GridInterpolator,
    fast: kernel::CostGrid,
    /// The gait parameterization.
    pub parameterization: GaitParameterization,
    /// Settings.
    pub settings: CostSettings,
    /// Hip height below which the body touches the floor (m), derived from the model.
    pub hip_threshold_m: f64,
    /// The table's range of theta3 and theta4 (rad).
    pub table_ranges_rad: [[f64; 2]; 2],
    /// Which joints the four torque channels are (names in the table).
    pub torque_joints: [String; 4],
    /// What the torques come from (the table's source).
    pub torque_source: String,
    times: Vec<f64>,
    /// The cubic weights at `times`, one column per term (empty for a piecewise
    /// parameterisation).
    sample_weights: SampleWeights,
    quadrature: Vec<f64>,
    alpha_range: [f64; 2],
}

/// The hip height (m) at which the root body touches the floor with the trunk level: the seed's
/// z_hip_thresh, from the model's collision shapes.
pub fn hip_floor_contact_height(model: &CrawlModel) -> f64 {
    let base = model.root_placement(0.0, [0.0, 0.0]);
    let mut ws = model.workspace();
    crate::kinematics::forward::forward_kinematics(&model.robot, &mut ws, &base, &model.template);
    let (lowest, _) =
        crate::kinematics::crawl_pose::collision_height_range_of(&model.robot, &ws, |body| {
            body == 0
        });
    if lowest.is_finite() { -lowest } else { 0.0 }
}

/// The seed's four torque joints in `table`, from the profile: the left side if present, else the
/// right.
fn seed_torque_joints(model: &CrawlModel, table: &TorqueTable) -> Result<[String; 4]> {
    // The profile's planar joints (ankle, knee, hip, shoulder pitch), the left side first, as
    // the seed's cost weighs one side; the right side when the table lacks the left.
    let robot = &model.robot;
    for side in 0..2 {
        let names = model
            .joints
            .planar
            .map(|sides| robot.joints()[sides[side]].name.clone());
        if names.iter().all(|n| table.torque_names.contains(n)) {
            return Ok(names);
        }
    }
    let wanted: Vec<String> = model
        .joints
        .planar
        .iter()
        .map(|sides| robot.joints()[sides[0]].name.clone())
        .collect();
    Err(Error::FileFormat {
        path: table.source.clone(),
        line: 0,
        message: format!(
            "the table has no torque columns for the profile's ankle, knee, hip and shoulder \
             pitch joints ({}, or the right side's; it has {})",
            wanted.join(", "),
            table.torque_names.join(", ")
        ),
    })
}

impl CostModel {
    /// The cost of gaits of `parameterization` for `model` with torques from `table`.
    pub fn new(
        model: &CrawlModel,
        table: &TorqueTable,
        parameterization: GaitParameterization,
        settings: CostSettings,
    ) -> Result<Self> {
        settings.validate()?;
        parameterization.validate()?;
        let torque_joints = seed_torque_joints(model, table)?;
        let columns: Vec<usize> = torque_joints
            .iter()
            .map(|n| table.torque_index(n))
            .collect::<Result<_>>()?;
        let grid = table.grid;
        let channels = CHANNELS;
        let mut values = vec![0.0; grid.len() * channels];
        let mut ok = vec![false; grid.len()];
        let moving = model.moving_joints();
        // Each grid point's pose solved again for its hip height, limit margin and lowest point:
        // in parallel (each point on its own, so the same values on any number of threads).
        values
            .par_chunks_mut(channels)
            .zip(ok.par_iter_mut())
            .enumerate()
            .for_each_init(
                || (model.workspace(), vec![0.0; model.robot.nq()]),
                |(ws, q), (index, (row, ok))| {
                    let record = &table.poses[index];
                    let Ok((planar, _)) =
                        closed_chain_configuration(model, ws, grid.point(index), 0.0, q)
                    else {
                        return;
                    };
                    if !record.status.is_ok() {
                        return;
                    }
                    for (k, &c) in columns.iter().enumerate() {
                        row[k] = record.torques_nm[c];
                    }
                    row[HIP] = planar.points[3][1];
                    row[LIMIT_MARGIN] = limit_margin(&model.robot, &moving, q);
                    row[LOWEST] = collision_height_range(&model.robot, ws).0;
                    *ok = row.iter().all(|v| v.is_finite());
                },
            );
        let names = [
            "tau2",
            "tau3",
            "tau4",
            "tau5",
            "hip_height_m",
            "limit_margin_rad",
            "lowest_point_m",
        ]
        .map(String::from)
        .to_vec();
        let hip_threshold_m = hip_floor_contact_height(model);
        let fast = kernel::CostGrid::new(
            &grid,
            channels,
            &values,
            &ok,
            settings.weights,
            kernel::IndicatorThresholds {
                lowest_allowed: [
                    hip_threshold_m,
                    if settings.joint_limits {
                        -INDICATOR_TOLERANCE
                    } else {
                        f64::NEG_INFINITY
                    },
                    -crate::kinematics::feasibility::FLOOR_TOLERANCE_M,
                    f64::NEG_INFINITY,
                ],
            },
        );
        let interpolant =
            GridInterpolator::new(grid, names, values, &ok, InterpolationMethod::Trilinear)?;
        let n = settings.samples;
        let duration = parameterization.duration_s();
        let dt = duration / (n - 1) as f64;
        let times: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let mut quadrature = vec![dt; n];
        quadrature[0] = 0.5 * dt;
        quadrature[n - 1] = 0.5 * dt;
        let (alpha_start, alpha_end) = alpha_ends(&parameterization);
        let sample_weights = SampleWeights::new(&parameterization, &times);
        Ok(Self {
            interpolant,
            fast,
            parameterization,
            hip_threshold_m,
            table_ranges_rad: [
                [grid.theta3.min, grid.theta3.max()],
                [grid.theta4.min, grid.theta4.max()],
            ],
            torque_joints,
            torque_source: table.source.clone(),
            sample_weights,
            times,
            quadrature,
            alpha_range: [alpha_start.min(alpha_end), alpha_start.max(alpha_end)],
            settings,
        })
    }

    /// The breakdown from the sums over the samples.
    fn breakdown(&self, torque_cost: f64, v: Violations, measure: f64) -> CostBreakdown {
        let total = v.total_s();
        let penalty = self.settings.violation_constant * total;
        CostBreakdown {
            torque_cost,
            violations: v,
            penalty,
            seed_total: torque_cost + penalty,
            violation_measure: if total > 0.0 { total + measure } else { 0.0 },
        }
    }

    /// Sample times (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }
}

impl CostModel {
    /// The stroke's alpha at its start and end (deg), as the parameterization has them.
    pub fn stroke_alpha_deg(&self) -> [f64; 2] {
        let (start, end) = alpha_ends(&self.parameterization);
        [
            crate::units::rad_to_deg(start),
            crate::units::rad_to_deg(end),
        ]
    }
}

fn alpha_ends(p: &GaitParameterization) -> (f64, f64) {
    match p {
        GaitParameterization::Seed12(s) => (s.alpha_start_rad, s.alpha_end_rad),
        GaitParameterization::Code9(c) => (c.alpha_start_rad, c.alpha_end_rad),
        GaitParameterization::NaturalSpline(n) => (n.alpha_start_rad, n.alpha_end_rad),
    }
}

/// The cost model as an optimization problem: objective = torque cost, violation = the measure.
pub struct GaitProblem<'a> {
    cost: &'a CostModel,
    bounds: Bounds,
    equalities: Option<LinearEqualities>,
}

impl<'a> GaitProblem<'a> {
    /// Wraps `cost`.
    pub fn new(cost: &'a CostModel) -> Result<Self> {
        let (lower, upper) = cost.parameterization.bounds();
        let bounds = Bounds::new(lower, upper)?;
        let equalities = match cost.parameterization.linear_equalities() {
            Some((a, b)) => Some(LinearEqualities::new(a, b)?),
            None => None,
        };
        Ok(Self {
            cost,
            bounds,
            equalities,
        })
    }
}

impl Problem for GaitProblem<'_> {
    type Scratch = CostScratch;
    fn dimension(&self) -> usize {
        self.bounds.dimension()
    }
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }
    fn linear_equalities(&self) -> Option<&LinearEqualities> {
        self.equalities.as_ref()
    }
    fn scratch(&self) -> Self::Scratch {
        self.cost.scratch()
    }
    fn evaluate(&self, x: &[f64], scratch: &mut Self::Scratch) -> Evaluation {
        match self.cost.evaluate(x, scratch) {
            Ok(b) => Evaluation {
                cost: b.torque_cost,
                violation: b.violation_measure,
            },
            Err(_) => Evaluation::worst(),
        }
    }
}

/// The smallest distance (rad) of any of `joints` inside its limits; negative when one is beyond.
///
/// Only the joints the crawl moves belong here: a joint held at a limit (the Nao's closed hands,
/// LHand = 0) would pin the margin at zero and make the interpolated margin useless.
pub fn limit_margin(robot: &crate::model::RobotModel, joints: &[usize], q: &[f64]) -> f64 {
    joints
        .iter()
        .map(|&j| {
            let l = robot.joints()[j].limits;
            (q[j] - l.lower).min(l.upper - q[j])
        })
        .fold(f64::INFINITY, f64::min)
}

impl CostModel {
    /// The indicators of the gait `params` re-checked on the exact full-body poses at every
    /// sample (hip height, joint limits, body in the floor; the range and rate indicators are
    /// exact already). Returns the violation times (s).
    pub fn exact_violations(&self, model: &CrawlModel, params: &[f64]) -> Result<Violations> {
        self.exact_violations_on(&self.sampled_gait(model, params)?, params)
    }

    /// [`CostModel::exact_violations`] on poses already sampled: `gait` is
    /// [`CostModel::sampled_gait`] of the same `params`.
    pub fn exact_violations_on(&self, gait: &SampledGait, params: &[f64]) -> Result<Violations> {
        let interpolated = self.evaluate(params, &mut self.scratch())?.violations;
        let mut v = Violations {
            hip_height_s: 0.0,
            joint_limits_s: 0.0,
            body_in_floor_s: 0.0,
            no_torque_s: 0.0,
            ..interpolated
        };
        for (pose, weight) in gait.poses.iter().zip(&self.quadrature) {
            let Some(pose) = pose else {
                v.no_torque_s += weight;
                continue;
            };
            if pose.hip_height_m < self.hip_threshold_m {
                v.hip_height_s += weight;
            }
            // (No finite margin or body point: nothing to violate, as with the infinities
            // they stand for.)
            if self.settings.joint_limits
                && pose
                    .joint_limit_margin_rad
                    .is_some_and(|m| m < -INDICATOR_TOLERANCE)
            {
                v.joint_limits_s += weight;
            }
            if pose
                .lowest_body_point_m
                .is_some_and(|h| h < -crate::kinematics::feasibility::FLOOR_TOLERANCE_M)
            {
                v.body_in_floor_s += weight;
            }
        }
        Ok(v)
    }
}

/// The closed-chain phase of a gait at the cost's sample times: the planar angles and the
/// full-body joint vector of each pose, what a person or a robot program reads of the gait.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampledGait {
    /// Sample times over [0, T] (s).
    pub times_s: Vec<f64>,
    /// Knee planar angle theta3 at each time (rad).
    pub theta3_rad: Vec<f64>,
    /// Hip planar angle theta4 (rad).
    pub theta4_rad: Vec<f64>,
    /// Humerus angle below the floor alpha (rad).
    pub alpha_rad: Vec<f64>,
    /// d alpha / dt (rad/s).
    pub alpha_rate_rad_s: Vec<f64>,
    /// The robot's joint names (NAOqi names for the Nao), the order of each pose's
    /// `joints_rad`.
    pub joint_names: Vec<String>,
    /// The full-body pose at each time, or `None` where the closed chain does not close (a
    /// sample the cost counts as `no_torque_s`).
    pub poses: Vec<Option<SampledPose>>,
}

/// One full-body closed-chain pose of a [`SampledGait`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampledPose {
    /// Every joint of the robot (rad), in the order of [`SampledGait::joint_names`].
    pub joints_rad: Vec<f64>,
    /// Hip height above the floor (m).
    pub hip_height_m: f64,
    /// The smallest distance of a moving joint to its nearer URDF limit (rad; negative: beyond
    /// it). `None` when no moving joint has finite limits. (The Nao's joints are all revolute;
    /// a prismatic joint's margin would count in m.)
    pub joint_limit_margin_rad: Option<f64>,
    /// Height of the lowest point of the robot's collision shapes (m; negative: in the floor).
    /// `None` for a robot without collision shapes.
    pub lowest_body_point_m: Option<f64>,
}

impl CostModel {
    /// The gait `params` sampled at the cost's times, with the exact full-body pose of each
    /// sample (the poses [`CostModel::exact_violations`] checks).
    pub fn sampled_gait(&self, model: &CrawlModel, params: &[f64]) -> Result<SampledGait> {
        let mut samples = vec![([0.0; 3], [0.0; 3]); self.times.len()];
        self.parameterization
            .sample_into(params, &self.times, &mut samples)?;
        let mut ws = model.workspace();
        let mut q = vec![0.0; model.robot.nq()];
        let n = samples.len();
        let mut gait = SampledGait {
            times_s: self.times.clone(),
            theta3_rad: Vec::with_capacity(n),
            theta4_rad: Vec::with_capacity(n),
            alpha_rad: Vec::with_capacity(n),
            alpha_rate_rad_s: Vec::with_capacity(n),
            joint_names: model
                .robot
                .joints()
                .iter()
                .map(|j| j.name.clone())
                .collect(),
            poses: Vec::with_capacity(n),
        };
        let moving = model.moving_joints();
        for (angles, rates) in &samples {
            let [theta3, theta4, alpha] = *angles;
            gait.theta3_rad.push(theta3);
            gait.theta4_rad.push(theta4);
            gait.alpha_rad.push(alpha);
            gait.alpha_rate_rad_s.push(rates[2]);
            let pose = closed_chain_configuration(model, &mut ws, *angles, 0.0, &mut q)
                .ok()
                .map(|(planar, _)| SampledPose {
                    joints_rad: q.clone(),
                    hip_height_m: planar.points[3][1],
                    joint_limit_margin_rad: Some(limit_margin(&model.robot, &moving, &q))
                        .filter(|m| m.is_finite()),
                    lowest_body_point_m: Some(collision_height_range(&model.robot, &ws).0)
                        .filter(|h| h.is_finite()),
                });
            gait.poses.push(pose);
        }
        Ok(gait)
    }
}

/// Degrees helper for the default nominal gait at the grid centre.
pub fn grid_centre_nominal_deg() -> (f64, f64) {
    (20.0, -7.5)
}

/// Converts a (theta3, theta4) pair in degrees to radians.
pub fn nominal_rad((theta3, theta4): (f64, f64)) -> (f64, f64) {
    (deg_to_rad(theta3), deg_to_rad(theta4))
}

/// Exact re-check helper: the lowest and highest body points of a closed-chain pose.
pub fn pose_heights(model: &CrawlModel, parameters: [f64; 3]) -> Result<(f64, f64)> {
    let mut ws = model.workspace();
    let mut q = vec![0.0; model.robot.nq()];
    closed_chain_configuration(model, &mut ws, parameters, 0.0, &mut q)?;
    Ok(collision_height_range(&model.robot, &ws))
}
