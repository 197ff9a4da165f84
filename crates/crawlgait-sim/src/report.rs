//! The measured outcome of a simulated run (what `sim.json` holds), every number with its unit
//! in its name.

use serde::Serialize;

use crate::servo::ServoGains;
use crate::settings::SimSettings;

/// The format tag of `sim.json`.
pub const SIM_FORMAT_TAG: &str = "crawlgait-simulation";

/// One joint over one segment (all cycles together) or over the whole run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointStats {
    /// The joint's name.
    pub joint: String,
    /// Largest |torque| the motor applied (N m).
    pub peak_torque_nm: f64,
    /// That torque over the motor's limit.
    pub peak_torque_fraction: f64,
    /// Share of the steps in which the servo's torque was clipped at the limit.
    pub at_limit_fraction: f64,
    /// Root mean square of target minus measured position (rad).
    pub tracking_rms_rad: f64,
    /// Largest |target - measured| (rad).
    pub tracking_max_rad: f64,
    /// Integral of torque^2 over time (N^2 m^2 s), summed over the cycles and divided by their
    /// number: per cycle.
    pub torque_squared_integral_per_cycle_n2m2s: f64,
}

/// A body's time on the floor within a segment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyContact {
    /// The body (its URDF link).
    pub body: String,
    /// Whether the plan has one of its frames as a support in this segment.
    pub planned: bool,
    /// Share of the segment's steps in which the floor pushed on it (normal force above 0.01 N).
    pub touching_fraction: f64,
    /// Mean normal force (N) while touching.
    pub mean_normal_force_n: f64,
}

/// How far a contact that should hold slid over the floor within a segment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactSlip {
    /// The supporting frame.
    pub frame: String,
    /// Mean over the cycles of the net horizontal travel of its floor point from the segment's
    /// start to its end (m).
    pub mean_slip_m: f64,
    /// The largest horizontal distance from its position at the segment's start reached in
    /// any cycle (m).
    pub max_slip_m: f64,
}

/// One segment of the cycle, over all simulated cycles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentReport {
    /// Its name.
    pub name: String,
    /// Start and end within a cycle (s).
    pub start_s: f64,
    /// End within a cycle (s).
    pub end_s: f64,
    /// Per joint.
    pub joints: Vec<JointStats>,
    /// Which bodies touched the floor, planned or not.
    pub contacts: Vec<BodyContact>,
    /// The planned supports' slip.
    pub slip: Vec<ContactSlip>,
}

/// One of the pass conditions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Criterion {
    /// What is measured.
    pub name: String,
    /// The measured value (in the unit the name gives).
    pub value: f64,
    /// The limit it is held to.
    pub limit: f64,
    /// Whether it holds.
    pub passed: bool,
}

/// The root's path, sampled at the motion's frame times of every cycle.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct RootPath {
    /// Time from the start of the motion (s).
    pub time_s: Vec<f64>,
    /// Root x, y, z (m).
    pub x_m: Vec<f64>,
    /// Root y (m).
    pub y_m: Vec<f64>,
    /// Root z (m).
    pub z_m: Vec<f64>,
    /// Heading (rad), see [`crate::measure::Attitude`].
    pub heading_rad: Vec<f64>,
    /// Pitch (rad).
    pub pitch_rad: Vec<f64>,
    /// Roll (rad).
    pub roll_rad: Vec<f64>,
}

/// Joint positions and torques over the last simulated cycle, at the motion's frame times.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct JointTrace {
    /// Time from the start of the motion (s).
    pub time_s: Vec<f64>,
    /// Joint names, the order of the rows' entries.
    pub joints: Vec<String>,
    /// Measured positions (rad), one row per time.
    pub position_rad: Vec<Vec<f64>>,
    /// Applied motor torques (N m), one row per time.
    pub torque_nm: Vec<Vec<f64>>,
}

/// Headline numbers of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimSummary {
    /// Predicted forward distance per cycle (m), from the motion's metadata.
    pub predicted_forward_per_cycle_m: Option<f64>,
    /// Predicted speed (m/s).
    pub predicted_speed_m_s: Option<f64>,
    /// Measured root advance per cycle (m), mean over the cycles.
    pub forward_per_cycle_m: f64,
    /// Each cycle's advance (m).
    pub forward_each_cycle_m: Vec<f64>,
    /// Mean speed (m/s) over the played cycles.
    pub mean_speed_m_s: f64,
    /// Mean sideways drift per cycle (m, +y is left).
    pub lateral_drift_per_cycle_m: f64,
    /// Mean heading change per cycle (rad, counter-clockwise positive).
    pub yaw_drift_per_cycle_rad: f64,
    /// Roll extremes (rad) while playing.
    pub roll_min_rad: f64,
    /// Roll maximum (rad).
    pub roll_max_rad: f64,
    /// Pitch extremes (rad) while playing.
    pub pitch_min_rad: f64,
    /// Pitch maximum (rad).
    pub pitch_max_rad: f64,
    /// Whether the robot fell (|roll| above 45 deg) or turned onto its back.
    pub fell: bool,
    /// When it first did (s from the start of the motion).
    pub fall_time_s: Option<f64>,
    /// Highest point of the body (m above the floor) while playing.
    pub highest_point_m: f64,
    /// Lowest point of the body (m) while playing (below 0: the shapes sank into the floor).
    pub lowest_point_m: f64,
    /// Largest excess of a measured joint position over its limits (rad; 0 when within).
    pub max_position_limit_excess_rad: f64,
    /// The joint with that excess, if any.
    pub max_position_limit_excess_joint: Option<String>,
    /// Largest share of steps any motor spent at its torque limit.
    pub max_at_limit_fraction: f64,
    /// The joint with that share.
    pub max_at_limit_joint: String,
    /// Largest torque any unsaturated motor applied beyond its limit within a step, as a
    /// fraction of the limit (the implicit servo's end-of-step damping; see
    /// [`crate::servo`]).
    pub max_limit_overshoot_fraction: f64,
    /// The root's displacement (m) during the settle, a sign of a start that does not rest.
    pub settle_drift_m: f64,
    /// Simulated seconds per wall-clock second (settle included). Not written to `sim.json`,
    /// so that the same inputs give the same file.
    #[serde(skip)]
    pub real_time_factor: f64,
    /// Wall-clock time (s) of the run (not written either).
    #[serde(skip)]
    pub wall_time_s: f64,
    /// Engine steps taken (settle included).
    pub steps: usize,
}

/// What `sim.json` holds: one or more runs of the same motion (e.g. over friction).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimFile {
    /// [`SIM_FORMAT_TAG`].
    pub format: &'static str,
    /// 1.
    pub version: u32,
    /// Whether every run passed every criterion.
    pub passed: bool,
    /// The runs.
    pub runs: Vec<SimReport>,
}

impl SimFile {
    /// The file of `runs`.
    pub fn new(runs: Vec<SimReport>) -> SimFile {
        SimFile {
            format: SIM_FORMAT_TAG,
            version: 1,
            passed: runs.iter().all(|r| r.passed),
            runs,
        }
    }
}

/// Everything a simulated run measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimReport {
    /// The robot.
    pub robot: String,
    /// The motion file.
    pub motion: String,
    /// Cycles played.
    pub cycles: usize,
    /// Duration of one cycle (s).
    pub cycle_duration_s: f64,
    /// The settings.
    pub settings: SimSettings,
    /// The servos (gains and limits) the settings gave.
    pub servos: Vec<ServoGains>,
    /// Body pairs (URDF links) that may not collide with each other.
    pub excluded_self_collision_pairs: Vec<(String, String)>,
    /// Headline numbers.
    pub summary: SimSummary,
    /// The pass conditions.
    pub criteria: Vec<Criterion>,
    /// Whether every criterion holds.
    pub passed: bool,
    /// Per segment.
    pub segments: Vec<SegmentReport>,
    /// Per joint over the whole run.
    pub joints: Vec<JointStats>,
    /// The root's measured path.
    pub root_path: RootPath,
    /// The plan's root path over the same cycles, when the motion has a plan.
    pub planned_root_path: Option<RootPath>,
    /// Joints over the last cycle.
    pub last_cycle: JointTrace,
}
