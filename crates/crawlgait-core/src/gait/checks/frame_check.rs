//! The checks of one frame: joint positions, torques (gravity and inertia, see [`super::torque`]),
//! static stability, the floor and the contacts' heights.

use nalgebra::{Point3, Unit, Vector3};

use super::support_polygon::{FloorPoint, convex_hull, signed_distance_to_hull};
use super::torque::{FrameTorque, TorqueScratch, TorqueSettings, frame_torque};
use super::{CheckSettings, FrameViolation, ViolationKind};
use crate::Result;
use crate::gait::frames::MotionFrame;
use crate::kinematics::center_of_mass::center_of_mass;
use crate::kinematics::crawl_pose::shape_half_height;
use crate::kinematics::forward::{forward_kinematics, frame_placement};
use crate::model::{RobotModel, Workspace};
use crate::statics::quasi_static::Contact;

/// Per-thread buffers for [`check_frame`].
pub(super) struct FrameScratch {
    workspace: Workspace,
    torque: TorqueScratch,
    contacts: Vec<Contact>,
    floor_points: Vec<FloorPoint>,
}

impl FrameScratch {
    pub(super) fn new(robot: &RobotModel) -> Self {
        Self {
            workspace: Workspace::new(robot),
            torque: TorqueScratch::new(robot),
            contacts: Vec::new(),
            floor_points: Vec::new(),
        }
    }

    /// The next frame's statics start cold (see [`TorqueScratch::forget_working_sets`]).
    pub(super) fn forget_working_sets(&mut self) {
        self.torque.forget_working_sets();
    }
}

/// What one frame contributes to the report.
#[derive(Debug, Clone)]
pub(super) struct FrameOutcome {
    pub violations: Vec<FrameViolation>,
    /// Signed distance of the projected centre of mass to the support polygon (m); `None`
    /// without contacts.
    pub stability_margin_m: Option<f64>,
    /// Highest and lowest points of the collision shapes (m) and the link of the lowest.
    pub highest_point_m: f64,
    pub lowest_point_m: f64,
    /// The frame's torque figure and the model it comes from.
    pub torque: FrameTorque,
}

/// Runs the per-frame checks on frame `index` of `frames`.
pub(super) fn check_frame(
    robot: &RobotModel,
    frames: &[MotionFrame],
    index: usize,
    settings: &CheckSettings,
    torque_settings: &TorqueSettings,
    s: &mut FrameScratch,
) -> Result<FrameOutcome> {
    let frame = &frames[index];
    let mut violations = Vec::new();
    let violation = |kind, joint_or_point: String, value, limit| FrameViolation {
        frame_index: index,
        time_s: frame.time_s,
        segment: frame.segment.clone(),
        kind,
        joint_or_point,
        value,
        limit,
    };

    // Joint positions against the URDF limits.
    for (joint, &value) in robot.joints().iter().zip(&frame.q) {
        let tolerance = settings.position_tolerance_rad;
        let l = joint.limits;
        if value < l.lower - tolerance {
            violations.push(violation(
                ViolationKind::JointPosition,
                joint.name.clone(),
                value,
                l.lower,
            ));
        } else if value > l.upper + tolerance {
            violations.push(violation(
                ViolationKind::JointPosition,
                joint.name.clone(),
                value,
                l.upper,
            ));
        }
    }

    forward_kinematics(robot, &mut s.workspace, &frame.base, &frame.q);
    let com = center_of_mass(robot, &mut s.workspace);

    // The floor: the collision shapes' extent.
    let mut lowest = (f64::INFINITY, usize::MAX);
    let mut highest_point_m = f64::NEG_INFINITY;
    for (k, c) in robot.collisions().iter().enumerate() {
        let placement = s.workspace.body_placements[c.body] * c.placement;
        let half = shape_half_height(c.shape, placement.rotation.matrix());
        let z = placement.translation.vector.z;
        if z - half < lowest.0 {
            lowest = (z - half, k);
        }
        highest_point_m = highest_point_m.max(z + half);
    }
    if lowest.0 < -settings.floor_tolerance_m {
        violations.push(violation(
            ViolationKind::BelowFloor,
            robot.collisions()[lowest.1].link.clone(),
            lowest.0,
            -settings.floor_tolerance_m,
        ));
    }

    // The contacts: points on the floor, support polygon, statics.
    let up = Unit::new_unchecked(Vector3::z());
    s.contacts.clear();
    s.floor_points.clear();
    for active in &frame.contacts {
        let placement = frame_placement(robot, &s.workspace, active.frame);
        let point: Point3<f64> =
            Point3::from(placement.translation.vector - active.radius_m * Vector3::z());
        let name = &robot.frame(active.frame).name;
        if point.z.abs() > settings.contact_height_tolerance_m {
            violations.push(violation(
                ViolationKind::ContactOffFloor,
                name.clone(),
                point.z,
                settings.contact_height_tolerance_m.copysign(point.z),
            ));
        }
        s.floor_points.push([point.x, point.y]);
        s.contacts.push(Contact {
            name: name.clone(),
            body: robot.frame(active.frame).body,
            point,
            normal: up,
        });
    }

    let mut stability_margin_m = None;
    if s.contacts.is_empty() {
        violations.push(violation(
            ViolationKind::Stability,
            "no contacts".into(),
            f64::NEG_INFINITY,
            settings.minimum_stability_margin_m,
        ));
    } else {
        let hull = convex_hull(&s.floor_points);
        let margin = signed_distance_to_hull([com.x, com.y], &hull);
        stability_margin_m = Some(margin);
        if margin < settings.minimum_stability_margin_m {
            violations.push(violation(
                ViolationKind::Stability,
                "center of mass".into(),
                margin,
                settings.minimum_stability_margin_m,
            ));
        }
    }

    // Torques: gravity and inertia on the planned contacts, or on what touches the floor.
    let (torque, failure) = frame_torque(
        robot,
        frames,
        index,
        &s.workspace,
        &s.contacts,
        torque_settings,
        &mut s.torque,
    )?;
    if let Some(failure) = failure {
        violations.push(violation(
            ViolationKind::StaticsInfeasible,
            failure.reason,
            failure.value,
            0.0,
        ));
    }
    for (j, joint) in robot.joints().iter().enumerate() {
        let limit = settings.effort_scale * joint.limits.effort;
        if joint.mimic.is_some() || !(limit.is_finite() && limit > 0.0) {
            continue;
        }
        let tau = torque.torque_nm[j];
        if tau.abs() > limit {
            violations.push(violation(
                ViolationKind::Torque,
                joint.name.clone(),
                tau,
                limit.copysign(tau),
            ));
        }
    }

    Ok(FrameOutcome {
        violations,
        stability_margin_m,
        highest_point_m,
        lowest_point_m: lowest.0,
        torque,
    })
}
