//! The torque figures of a motion summarised: the peak, the peak of the quasi-static part, the
//! peak per segment and motor, how many frames each model carries.

use serde::Serialize;

use super::torque::{FrameTorque, TorqueModel, peak};
use crate::model::RobotModel;

/// The largest torque ratio over a motion, where it occurs and which model it comes from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TorquePeak {
    /// `|tau| / limit` (dimensionless; above 1 is a violation).
    pub ratio: f64,
    /// The joint.
    pub joint: String,
    /// The torque (N m).
    pub torque_nm: f64,
    /// The limit, `effort_scale` times the URDF effort (N m).
    pub limit_nm: f64,
    /// Index of the frame.
    pub frame_index: usize,
    /// Its time (s).
    pub time_s: f64,
    /// Its segment.
    pub segment: String,
    /// The model the figure comes from.
    pub model: TorqueModel,
    /// The supports that model used in that frame.
    pub supports: Vec<String>,
    /// Whether the figure includes inertia.
    pub inertia_included: bool,
}

/// The largest torque ratio of one motor in one segment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentTorquePeak {
    /// The segment.
    pub segment: String,
    /// The joint (a motor: no mimic follower, a positive effort limit).
    pub joint: String,
    /// Largest `|tau| / limit` over the segment's frames, inertia included when it is.
    pub ratio: f64,
    /// The torque there (N m).
    pub torque_nm: f64,
    /// The limit (N m).
    pub limit_nm: f64,
    /// Where.
    pub frame_index: usize,
    /// Its time (s).
    pub time_s: f64,
    /// The model of that frame's figure.
    pub model: TorqueModel,
    /// Largest ratio of the quasi-static torques over the segment's frames that have one.
    pub quasi_static_ratio: Option<f64>,
    /// Frames of the segment whose figure is not from their planned contacts.
    pub frames_off_plan: usize,
}

/// Number of frames per torque model.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct TorqueModelCounts {
    /// Carried by their planned contacts.
    pub planned_contacts: usize,
    /// By every body point on the floor.
    pub floor_points: usize,
    /// By nothing within the cones (unbounded least squares).
    pub unbounded_least_squares: usize,
    /// Not balanced at all.
    pub unbalanced: usize,
}

pub(super) struct TorqueSummary {
    pub peak: Option<TorquePeak>,
    pub quasi_static_peak: Option<TorquePeak>,
    pub counts: TorqueModelCounts,
    pub segments: Vec<SegmentTorquePeak>,
}

fn limit_of(robot: &RobotModel, j: usize, scale: f64) -> Option<f64> {
    let joint = &robot.joints()[j];
    let limit = scale * joint.limits.effort;
    (joint.mimic.is_none() && limit.is_finite() && limit > 0.0).then_some(limit)
}

fn peak_of(
    robot: &RobotModel,
    t: &FrameTorque,
    torques: &[f64],
    scale: f64,
    inertia: bool,
) -> Option<TorquePeak> {
    let (ratio, j) = peak(robot, torques, scale);
    let limit = limit_of(robot, j, scale)?;
    Some(TorquePeak {
        ratio,
        joint: robot.joints()[j].name.clone(),
        torque_nm: torques[j],
        limit_nm: limit,
        frame_index: t.frame_index,
        time_s: t.time_s,
        segment: t.segment.clone(),
        model: t.model,
        supports: t.supports.clone(),
        inertia_included: inertia,
    })
}

pub(super) fn summarize(
    robot: &RobotModel,
    frames: &[FrameTorque],
    scale: f64,
    inertia: bool,
) -> TorqueSummary {
    let mut counts = TorqueModelCounts::default();
    let mut best: Option<TorquePeak> = None;
    let mut best_quasi: Option<TorquePeak> = None;
    let mut segments: Vec<SegmentTorquePeak> = Vec::new();
    for t in frames {
        match t.model {
            TorqueModel::PlannedContacts => counts.planned_contacts += 1,
            TorqueModel::FloorPoints => counts.floor_points += 1,
            TorqueModel::UnboundedLeastSquares => counts.unbounded_least_squares += 1,
            TorqueModel::Unbalanced => counts.unbalanced += 1,
        }
        if let Some(p) = peak_of(robot, t, &t.torque_nm, scale, inertia)
            && best.as_ref().is_none_or(|b| p.ratio > b.ratio)
        {
            best = Some(p);
        }
        if let Some(quasi) = &t.quasi_static_torque_nm
            && let Some(p) = peak_of(robot, t, quasi, scale, false)
            && best_quasi.as_ref().is_none_or(|b| p.ratio > b.ratio)
        {
            best_quasi = Some(p);
        }
        let off_plan = usize::from(t.model != TorqueModel::PlannedContacts);
        for (j, joint) in robot.joints().iter().enumerate() {
            let Some(limit) = limit_of(robot, j, scale) else {
                continue;
            };
            let ratio = t.torque_nm[j].abs() / limit;
            let quasi = t
                .quasi_static_torque_nm
                .as_ref()
                .map(|q| q[j].abs() / limit);
            let entry = SegmentTorquePeak {
                segment: t.segment.clone(),
                joint: joint.name.clone(),
                ratio,
                torque_nm: t.torque_nm[j],
                limit_nm: limit,
                frame_index: t.frame_index,
                time_s: t.time_s,
                model: t.model,
                quasi_static_ratio: quasi,
                frames_off_plan: off_plan,
            };
            match segments
                .iter_mut()
                .find(|s| s.segment == t.segment && s.joint == joint.name)
            {
                None => segments.push(entry),
                Some(s) => {
                    s.quasi_static_ratio = match (s.quasi_static_ratio, quasi) {
                        (Some(a), Some(b)) => Some(a.max(b)),
                        (a, b) => a.or(b),
                    };
                    s.frames_off_plan += off_plan;
                    if ratio > s.ratio {
                        let (q, off) = (s.quasi_static_ratio, s.frames_off_plan);
                        *s = entry;
                        s.quasi_static_ratio = q;
                        s.frames_off_plan = off;
                    }
                }
            }
        }
    }
    TorqueSummary {
        peak: best,
        quasi_static_peak: best_quasi,
        counts,
        segments,
    }
}
