//! The motors: a position servo per actuated joint, its torque clipped to the effort limit.
//!
//! `tau = clamp(k_p (q_target - q) + k_d (v_target - v), -limit, limit)`, evaluated every
//! engine step from the measured joint state and applied as an explicit joint torque, so the
//! torque each motor applies is known exactly (it is the number we computed). Mimic followers
//! have no motor of their own: the engine's coupling carries them with their leader.

use crawlgait_core::kinematics::forward::forward_kinematics;
use crawlgait_core::model::{RobotModel, Workspace};
use nalgebra::{IsometryMatrix3, Vector3};
use serde::Serialize;

use crate::settings::SimSettings;

/// One joint's servo.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ServoGains {
    /// The joint's name.
    pub joint: String,
    /// Whether the joint has a motor (mimic followers do not).
    pub actuated: bool,
    /// Proportional gain (N m/rad).
    pub kp_nm_per_rad: f64,
    /// Derivative gain (N m s/rad).
    pub kd_nm_s_per_rad: f64,
    /// Torque limit (N m): the URDF effort times the effort scale.
    pub limit_nm: f64,
    /// The subtree inertia about the axis in the neutral pose the gains are derived from
    /// (kg m^2, armature included).
    pub inertia_kg_m2: f64,
    /// Whether `kp` was lowered to keep the servo stable at this time step.
    pub stiffness_capped: bool,
}

/// Inertia (kg m^2) of the subtree moved by joint `j` about its axis, with `ws` after forward
/// kinematics.
fn subtree_axis_inertia(model: &RobotModel, ws: &Workspace, j: usize) -> f64 {
    let axis: Vector3<f64> = ws.joint_axes[j];
    let origin = ws.joint_origins[j];
    model
        .bodies()
        .iter()
        .enumerate()
        .filter(|(b, _)| model.supporting_joints(*b).contains(&j))
        .map(|(b, body)| {
            let r = ws.body_placements[b].rotation;
            let local_axis = r.inverse() * axis;
            let rotational = (local_axis.transpose() * body.inertia * local_axis)[(0, 0)];
            let d = ws.body_centers_of_mass[b] - origin;
            let perpendicular = d - axis * d.dot(&axis);
            rotational + body.mass * perpendicular.norm_squared()
        })
        .sum()
}

/// The servo of every joint (model order), derived as [`crate::ServoSettings`] says.
pub fn servo_gains(model: &RobotModel, settings: &SimSettings) -> Vec<ServoGains> {
    let mut ws = Workspace::new(model);
    let q = model.neutral_configuration();
    forward_kinematics(model, &mut ws, &IsometryMatrix3::identity(), &q);
    let s = &settings.servo;
    let omega_max = s.max_frequency_time_step_product / settings.time_step_s;
    model
        .joints()
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let inertia = subtree_axis_inertia(model, &ws, j) + s.armature_kg_m2;
            let limit = joint.limits.effort * settings.effort_scale;
            let wanted = s.position_gain_per_effort * limit;
            let cap = inertia * omega_max * omega_max;
            let kp = wanted.min(cap);
            ServoGains {
                joint: joint.name.clone(),
                actuated: joint.mimic.is_none(),
                kp_nm_per_rad: kp,
                kd_nm_s_per_rad: 2.0 * s.damping_ratio * (kp * inertia).sqrt(),
                limit_nm: limit,
                inertia_kg_m2: inertia,
                stiffness_capped: cap < wanted,
            }
        })
        .collect()
}

/// The torques of every servo (model order) for the measured state `q`, `v` and the targets.
/// Returns in `saturated[j]` whether joint `j`'s torque was clipped.
pub fn servo_torques(
    gains: &[ServoGains],
    q: &[f64],
    v: &[f64],
    q_target: &[f64],
    v_target: &[f64],
    tau: &mut [f64],
    saturated: &mut [bool],
) {
    for j in 0..gains.len() {
        let g = &gains[j];
        if !g.actuated {
            saturated[j] = false;
            tau[j] = 0.0;
            continue;
        }
        let raw = g.kp_nm_per_rad * (q_target[j] - q[j]) + g.kd_nm_s_per_rad * (v_target[j] - v[j]);
        let clipped = raw.clamp(-g.limit_nm, g.limit_nm);
        saturated[j] = raw.abs() > g.limit_nm;
        tau[j] = clipped;
    }
}
