//! The arm geometry the closed-form (Nao) arm mapping needs ([`ArmLayout`]), derived from the
//! robot's zero pose, and why an arm is not built like the Nao's ([`closed_form_arm_problem`]).

use nalgebra::Vector3;

use super::{CrawlFrames, CrawlJoints};
use crate::kinematics::forward::{frame_placement, zero_pose};
use crate::kinematics::profile::{ArmMethod, RobotProfile};
use crate::model::{RobotModel, Workspace};
use crate::{Error, Result};

/// The arm geometry the closed-form (Nao) arm mapping needs, per side (left, right).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmLayout {
    /// The elbow point in the shoulder-roll joint frame (m).
    pub elbow_in_roll_frame: [Vector3<f64>; 2],
    /// Sign of the shoulder roll axis along the roll frame's z.
    pub roll_axis_sign: [f64; 2],
    /// Sign of the elbow yaw axis along its frame's x.
    pub yaw_axis_sign: [f64; 2],
    /// Sign of the elbow roll axis along its frame's z.
    pub elbow_roll_axis_sign: [f64; 2],
    /// Wrist yaw joints, when the profile names them.
    pub wrists: Option<[usize; 2]>,
    /// Sign of the wrist yaw axis along its frame's x.
    pub wrist_axis_sign: [f64; 2],
}

pub(super) fn derive_arm_layout(
    robot: &RobotModel,
    profile: &RobotProfile,
    joints: &CrawlJoints,
    frames: &CrawlFrames,
) -> Result<ArmLayout> {
    let ws = zero_pose(robot);
    let joint_frame =
        |j: usize| ws.body_placements[robot.joints()[j].parent_body] * robot.joints()[j].origin;
    let axis = |j: usize| robot.joints()[j].axis.into_inner();
    let closed_form = profile.arm.method == ArmMethod::Nao;
    let refuse = |j: usize, what: &str| Error::InvalidModel {
        source_name: format!("profile {} on {}", profile.name, robot.source()),
        element: "profile",
        name: profile.name.clone(),
        field: "arm.method".into(),
        value: "nao".into(),
        reason: format!(
            "joint {} {what}: this arm is not built like the Nao's; use method = \"numerical\"",
            robot.joints()[j].name
        ),
    };
    let mut layout = ArmLayout {
        elbow_in_roll_frame: [Vector3::zeros(); 2],
        roll_axis_sign: [1.0; 2],
        yaw_axis_sign: [1.0; 2],
        elbow_roll_axis_sign: [1.0; 2],
        wrists: None,
        wrist_axis_sign: [1.0; 2],
    };
    let arms = [&profile.arm.left, &profile.arm.right];
    let mut wrists = [0usize; 2];
    let mut have_wrists = true;
    for side in 0..2 {
        let [roll, yaw, elbow_roll] = joints.arm[side];
        let roll_frame = joint_frame(roll);
        let elbow = frame_placement(robot, &ws, frames.forearms[side][0])
            .translation
            .vector;
        layout.elbow_in_roll_frame[side] =
            roll_frame.rotation.inverse() * (elbow - roll_frame.translation.vector);
        layout.roll_axis_sign[side] = axis(roll).z.signum();
        layout.yaw_axis_sign[side] = axis(yaw).x.signum();
        layout.elbow_roll_axis_sign[side] = axis(elbow_roll).z.signum();
        match &arms[side].wrist_yaw {
            Some(name) => {
                wrists[side] = robot.joint_id(name)?;
                layout.wrist_axis_sign[side] = axis(wrists[side]).x.signum();
            }
            None => have_wrists = false,
        }
        if closed_form {
            let wrist = frames.forearms[side]
                .get(1)
                .map(|&w| frame_placement(robot, &ws, w).translation.vector);
            if let Some((j, what)) =
                closed_form_arm_problem(robot, &ws, joints.arm[side], elbow, wrist)
            {
                return Err(refuse(j, what));
            }
        }
    }
    if have_wrists {
        layout.wrists = Some(wrists);
    }
    Ok(layout)
}

/// Why the closed-form (Nao) arm mapping cannot pose an arm with shoulder roll, elbow yaw and
/// elbow roll joints `[roll, yaw, elbow_roll]`, its elbow point and (when known) a point further
/// along the forearm axis (world, in the zero pose `ws`): the joint and what is wrong with it, or
/// `None` when the arm is built like the Nao's.
pub(crate) fn closed_form_arm_problem(
    robot: &RobotModel,
    ws: &Workspace,
    [roll, yaw, elbow_roll]: [usize; 3],
    elbow: Vector3<f64>,
    wrist: Option<Vector3<f64>>,
) -> Option<(usize, &'static str)> {
    let joint_frame =
        |j: usize| ws.body_placements[robot.joints()[j].parent_body] * robot.joints()[j].origin;
    let axis = |j: usize| robot.joints()[j].axis.into_inner();
    let is_along = |v: Vector3<f64>, k: usize| (v[k].abs() - 1.0).abs() < 1e-9;
    if !is_along(axis(roll), 2) {
        return Some((roll, "does not turn about its frame's z axis"));
    }
    if !is_along(axis(yaw), 0) {
        return Some((yaw, "does not turn about its frame's x axis"));
    }
    if !is_along(axis(elbow_roll), 2) {
        return Some((elbow_roll, "does not turn about its frame's z axis"));
    }
    let roll_frame = joint_frame(roll);
    let elbow_in_roll_frame =
        roll_frame.rotation.inverse() * (elbow - roll_frame.translation.vector);
    let relative = joint_frame(yaw).inverse() * joint_frame(elbow_roll);
    if relative.rotation.angle() > 1e-9
        || relative.translation.vector.norm() > 1e-9
        || elbow_in_roll_frame.z.abs() > 1e-9
    {
        return Some((
            elbow_roll,
            "is not at the elbow yaw joint with the same axes",
        ));
    }
    if let Some(wrist) = wrist {
        let along = joint_frame(elbow_roll).rotation.inverse() * (wrist - elbow);
        if along.y.abs() > 1e-9 || along.z.abs() > 1e-9 || along.x <= 0.0 {
            return Some((
                elbow_roll,
                "has a forearm that does not run along its x axis",
            ));
        }
    }
    None
}
