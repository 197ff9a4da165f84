//! Checks of a sampled whole-body motion before it is played on a robot.
//!
//! Every frame of a [`MotionFrame`] sequence is checked for:
//!
//! * joint positions within the URDF limits (`position_tolerance_rad` of slack);
//! * joint velocities, by finite differences (central inside, one-sided at the ends), within
//!   `velocity_limit_fraction` times the URDF velocity limits;
//! * motor torques within `effort_scale` times the URDF effort limits (mimic followers folded
//!   onto their leader's motor): gravity plus the inertia of the motion (inverse dynamics of the
//!   finite-difference velocities and accelerations, `inertia`), carried by the frame's contacts
//!   through the quasi-static solver ([`crate::statics::quasi_static`]: friction cones, the
//!   base's six equations exact). Planned contacts that cannot carry the frame are a violation
//!   of their own (`StaticsInfeasible`, naming the failing cone or equation and by how much), and
//!   the frame's torque figure then comes from every body point on the floor ([`torque`]): every
//!   frame has one, with the model it comes from;
//! * static stability: the signed distance from the centre of mass, projected on the floor, to
//!   the boundary of the support polygon (the convex hull of the contact points' x-y), positive
//!   inside, at least `minimum_stability_margin_m`;
//! * the floor: the lowest point of the collision shapes at least `-floor_tolerance_m`, and each
//!   active contact point within `contact_height_tolerance_m` of the floor.
//!
//! The report also gives the extremes (smallest margin, highest and lowest point, largest torque
//! and velocity ratios) and where they occur. The per-frame work (kinematics, inverse dynamics
//! and two to three statics solves, about 0.2 to 3 ms a frame) runs in parallel; the result does not depend
//! on the number of threads.

pub mod floor_supports;
pub mod frame_check;
pub mod rates;
pub mod support_polygon;
pub mod torque;
mod torque_report;
pub mod velocity;

pub use support_polygon::{FloorPoint, convex_hull, distance_to_segment, signed_distance_to_hull};
pub use torque::{FrameTorque, TorqueModel};
pub use torque_report::{SegmentTorquePeak, TorqueModelCounts, TorquePeak};
pub use velocity::joint_velocity;

use rayon::prelude::*;
use serde::Serialize;

use self::frame_check::{FrameOutcome, FrameScratch, check_frame};
use self::torque::TorqueSettings;
use crate::gait::frames::MotionFrame;
use crate::model::RobotModel;
use crate::statics::quasi_static::StaticsSettings;
use crate::{Error, Result};

/// Frames checked one after the other by one thread in [`check_motion`], each frame's statics
/// starting from the frame before's working set: long enough that most frames start warm, short
/// enough that a cycle's hundred frames keep two threads busy.
const FRAMES_PER_RUN: usize = 8;

/// Settings of [`check_motion`].
#[derive(Debug, Clone, PartialEq)]
pub struct CheckSettings {
    /// Slack beyond the URDF position limits (rad, or m for prismatic joints). Default 1e-9.
    pub position_tolerance_rad: f64,
    /// The velocity limit is this fraction of the URDF limit (> 0). Default 1.
    pub velocity_limit_fraction: f64,
    /// The torque limit is this multiple of the URDF effort limit (> 0). Default 1.
    pub effort_scale: f64,
    /// Smallest accepted static stability margin (m). Default 0: the centre of mass must not be
    /// outside the support polygon.
    pub minimum_stability_margin_m: f64,
    /// How far below the floor (m) the collision shapes may reach. Default 1e-6.
    pub floor_tolerance_m: f64,
    /// How far from the floor (m, either way) an active contact point may be. Default 1e-4.
    pub contact_height_tolerance_m: f64,
    /// The quasi-static model's settings; `None` for [`StaticsSettings::new`] on the robot.
    pub statics: Option<StaticsSettings>,
    /// Whether the torques include the inertia of the motion (inverse dynamics). Default true;
    /// false gives the quasi-static torques alone.
    pub inertia: bool,
    /// How high above the floor (m) a collision shape's point may be and still count as a
    /// support of the fallback torque model. Default 0.005.
    pub support_height_m: f64,
}

impl Default for CheckSettings {
    fn default() -> Self {
        Self {
            position_tolerance_rad: 1e-9,
            velocity_limit_fraction: 1.0,
            effort_scale: 1.0,
            minimum_stability_margin_m: 0.0,
            floor_tolerance_m: 1e-6,
            contact_height_tolerance_m: 1e-4,
            statics: None,
            inertia: true,
            support_height_m: 0.005,
        }
    }
}

impl CheckSettings {
    /// Checks every value: finite tolerances >= 0, finite fraction and scale > 0, a finite
    /// margin, valid statics settings.
    pub fn validate(&self, robot: &RobotModel) -> Result<()> {
        for (name, value) in [
            ("position_tolerance_rad", self.position_tolerance_rad),
            ("floor_tolerance_m", self.floor_tolerance_m),
            ("support_height_m", self.support_height_m),
            (
                "contact_height_tolerance_m",
                self.contact_height_tolerance_m,
            ),
        ] {
            if !value.is_finite() || value < 0.0 {
                return Err(Error::invalid_parameter(
                    name,
                    value,
                    "must be a finite number >= 0",
                ));
            }
        }
        for (name, value) in [
            ("velocity_limit_fraction", self.velocity_limit_fraction),
            ("effort_scale", self.effort_scale),
        ] {
            if !value.is_finite() || value <= 0.0 {
                return Err(Error::invalid_parameter(
                    name,
                    value,
                    "must be a finite number > 0",
                ));
            }
        }
        crate::error::ensure_finite(
            "minimum_stability_margin_m",
            self.minimum_stability_margin_m,
        )?;
        if let Some(statics) = &self.statics {
            statics.validate(robot)?;
        }
        Ok(())
    }
}

/// What a violation is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ViolationKind {
    /// A joint beyond its URDF position limit (value, limit: rad or m).
    JointPosition,
    /// A joint faster than its velocity limit (value, limit: rad/s or m/s, signed alike).
    JointVelocity,
    /// A motor torque beyond its (scaled) effort limit (value, limit: N m or N, signed alike).
    Torque,
    /// The centre of mass closer to the support polygon's boundary than allowed, or outside it
    /// (value: the margin, m; limit: the smallest accepted margin). Also a frame without contacts
    /// (value `-inf`).
    Stability,
    /// A collision shape below the floor (value: its lowest z, m; limit: `-floor_tolerance_m`).
    BelowFloor,
    /// No contact-force distribution within the friction cones exists, or the solver did not
    /// converge (value: the smallest friction-cone slack `mu f_n - |f_t|` of the unbounded
    /// least-squares forces, N, at the contact named; limit 0).
    StaticsInfeasible,
    /// An active contact point not on the floor (value: its z, m; limit: the tolerance, signed
    /// alike).
    ContactOffFloor,
}

/// One failed check in one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameViolation {
    /// Index of the frame in the motion.
    pub frame_index: usize,
    /// The frame's time (s).
    pub time_s: f64,
    /// The frame's segment.
    pub segment: String,
    /// What failed.
    pub kind: ViolationKind,
    /// The joint, collision link, contact frame or quantity concerned.
    pub joint_or_point: String,
    /// The offending value (unit by kind, see [`ViolationKind`]).
    pub value: f64,
    /// The limit it crossed (same unit).
    pub limit: f64,
}

/// Where in the motion an extreme occurs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameInstant {
    /// Index of the frame.
    pub frame_index: usize,
    /// Its time (s).
    pub time_s: f64,
    /// Its segment.
    pub segment: String,
}

/// The largest ratio of a quantity to its limit, and where.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeakRatio {
    /// `|value| / limit` (dimensionless; above 1 is a violation).
    pub ratio: f64,
    /// The joint.
    pub joint: String,
    /// Index of the frame.
    pub frame_index: usize,
    /// Its time (s).
    pub time_s: f64,
    /// Its segment.
    pub segment: String,
}

/// The result of [`check_motion`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionReport {
    /// Every failed check, by frame, in the order: positions, floor, contacts, stability,
    /// statics, torques, velocities.
    pub violations: Vec<FrameViolation>,
    /// Smallest static stability margin over the frames with contacts (m; negative: the centre
    /// of mass left the support polygon); `None` when no frame has contacts.
    pub min_stability_margin_m: Option<f64>,
    /// Where the smallest margin occurs.
    pub min_stability_margin_at: Option<FrameInstant>,
    /// Highest point of the collision shapes over all frames (m): the profile height.
    pub max_profile_height_m: f64,
    /// Where it occurs.
    pub max_profile_height_at: FrameInstant,
    /// Lowest point of the collision shapes over all frames (m).
    pub lowest_point_m: f64,
    /// Where it occurs.
    pub lowest_point_at: FrameInstant,
    /// Largest `|tau| / (effort_scale * effort)` over every frame and the motors with a positive
    /// effort limit, with inertia when `inertia` is set, and the model it comes from; `None` only
    /// for a robot without effort limits.
    pub max_torque_ratio: Option<TorquePeak>,
    /// The same of the quasi-static torques (no inertia), over the frames whose supports carry
    /// the robot at rest.
    pub max_quasi_static_torque_ratio: Option<TorquePeak>,
    /// Whether the torques include inertia.
    pub inertia_included: bool,
    /// The joints, in the order of every torque vector below (every model joint).
    pub torque_joints: Vec<String>,
    /// How many frames' torque figures come from each model.
    pub torque_models: TorqueModelCounts,
    /// Per segment (in order of appearance) and motor, the largest torque ratio and where.
    pub segment_torque_peaks: Vec<SegmentTorquePeak>,
    /// Every frame's torques, the model and supports they come from.
    pub frame_torques: Vec<FrameTorque>,
    /// Largest `|v| / (velocity_limit_fraction * velocity limit)`; `None` for one frame or no
    /// joint with a velocity limit.
    pub max_velocity_ratio: Option<PeakRatio>,
    /// Number of frames checked (all of them).
    pub frames_checked: usize,
    /// Number of frames with planned contacts (stability checked).
    pub frames_with_contacts: usize,
}

impl MotionReport {
    /// Whether every check passed.
    pub fn is_ok(&self) -> bool {
        self.violations.is_empty()
    }

    /// The violations of `kind`.
    pub fn violations_of(&self, kind: ViolationKind) -> impl Iterator<Item = &FrameViolation> {
        self.violations.iter().filter(move |v| v.kind == kind)
    }
}

fn instant(frames: &[MotionFrame], i: usize) -> FrameInstant {
    FrameInstant {
        frame_index: i,
        time_s: frames[i].time_s,
        segment: frames[i].segment.clone(),
    }
}

/// Refuses frames the checks cannot read: none, wrong lengths, non-finite numbers, unknown
/// contact frames, negative radii, times that do not increase.
fn validate_frames(robot: &RobotModel, frames: &[MotionFrame]) -> Result<()> {
    if frames.is_empty() {
        return Err(Error::invalid_parameter(
            "frames",
            0,
            "a motion to check needs at least one frame",
        ));
    }
    for (i, frame) in frames.iter().enumerate() {
        crate::error::ensure_finite_with(|| format!("time_s of frame {i}"), frame.time_s)?;
        if i > 0 && frame.time_s <= frames[i - 1].time_s {
            return Err(Error::invalid_parameter(
                format!("time_s of frame {i}"),
                frame.time_s,
                format!(
                    "frame times must increase strictly (frame {} is at {} s)",
                    i - 1,
                    frames[i - 1].time_s
                ),
            ));
        }
        robot.check_configuration(&frame.q)?;
        let base = frame.base.to_homogeneous();
        for value in base.iter() {
            crate::error::ensure_finite_with(|| format!("base placement of frame {i}"), *value)?;
        }
        for contact in &frame.contacts {
            if contact.frame >= robot.frames().len() {
                return Err(Error::OutOfRange {
                    field: format!("contact frame of frame {i}"),
                    value: contact.frame as f64,
                    min: 0.0,
                    max: robot.frames().len().saturating_sub(1) as f64,
                    unit: "",
                });
            }
            let radius = contact.radius_m;
            if !radius.is_finite() || radius < 0.0 {
                return Err(Error::invalid_parameter(
                    format!("radius_m of a contact of frame {i}"),
                    radius,
                    "must be a finite number >= 0",
                ));
            }
        }
    }
    Ok(())
}

/// Checks every frame of `frames` on `robot` (see the module documentation). Errors only for
/// unreadable input (see the settings' and frames' requirements); failed checks are violations
/// in the report.
pub fn check_motion(
    robot: &RobotModel,
    frames: &[MotionFrame],
    settings: &CheckSettings,
) -> Result<MotionReport> {
    settings.validate(robot)?;
    validate_frames(robot, frames)?;
    if settings.inertia {
        robot.require_valid_inertia("the torque check with the motion's inertia")?;
    }
    let defaults;
    let statics = match &settings.statics {
        Some(s) => s,
        None => {
            defaults = StaticsSettings::new(robot);
            &defaults
        }
    };
    let torque_settings = TorqueSettings {
        statics,
        effort_scale: settings.effort_scale,
        inertia: settings.inertia,
        support_height_m: settings.support_height_m,
    };
    // Runs of consecutive frames, in parallel; within a run each frame's statics start from
    // the frame before's working set (a fixed partition: the same bits on any thread count).
    let runs: Vec<Vec<FrameOutcome>> = (0..frames.len().div_ceil(FRAMES_PER_RUN))
        .into_par_iter()
        .map_init(
            || FrameScratch::new(robot),
            |scratch, run| {
                scratch.forget_working_sets();
                let end = ((run + 1) * FRAMES_PER_RUN).min(frames.len());
                (run * FRAMES_PER_RUN..end)
                    .map(|i| check_frame(robot, frames, i, settings, &torque_settings, scratch))
                    .collect::<Result<Vec<_>>>()
            },
        )
        .collect::<Result<_>>()?;
    let outcomes = runs.into_iter().flatten();

    let mut violations = Vec::new();
    let mut margin: Option<(f64, usize)> = None;
    let mut highest = (f64::NEG_INFINITY, 0);
    let mut lowest = (f64::INFINITY, 0);
    let mut frame_torques = Vec::with_capacity(frames.len());
    let mut frames_with_contacts = 0;
    for (i, outcome) in outcomes.into_iter().enumerate() {
        violations.extend(outcome.violations);
        if let Some(m) = outcome.stability_margin_m {
            frames_with_contacts += 1;
            if margin.is_none_or(|(best, _)| m < best) {
                margin = Some((m, i));
            }
        }
        if outcome.highest_point_m > highest.0 {
            highest = (outcome.highest_point_m, i);
        }
        if outcome.lowest_point_m < lowest.0 {
            lowest = (outcome.lowest_point_m, i);
        }
        frame_torques.push(outcome.torque);
    }
    let torques = torque_report::summarize(
        robot,
        &frame_torques,
        settings.effort_scale,
        settings.inertia,
    );
    let max_velocity_ratio = velocity::check_velocities(
        robot,
        frames,
        settings.velocity_limit_fraction,
        &mut violations,
    );
    // By frame; within a frame, per-frame checks first, then velocities (stable sort).
    violations.sort_by_key(|v| v.frame_index);
    Ok(MotionReport {
        violations,
        min_stability_margin_m: margin.map(|(m, _)| m),
        min_stability_margin_at: margin.map(|(_, i)| instant(frames, i)),
        max_profile_height_m: highest.0,
        max_profile_height_at: instant(frames, highest.1),
        lowest_point_m: lowest.0,
        lowest_point_at: instant(frames, lowest.1),
        max_torque_ratio: torques.peak,
        max_quasi_static_torque_ratio: torques.quasi_static_peak,
        inertia_included: settings.inertia,
        torque_joints: robot.joints().iter().map(|j| j.name.clone()).collect(),
        torque_models: torques.counts,
        segment_torque_peaks: torques.segments,
        frame_torques,
        max_velocity_ratio,
        frames_checked: frames.len(),
        frames_with_contacts,
    })
}
