//! The motors: a position servo per actuated joint, its torque clipped to the effort limit.
//!
//! `tau = k_p (q_target - q) + k_d (v_target - v)`, within `[-limit, limit]`.
//!
//! Each step the law is evaluated on the measured state. While it stays within the limit, the
//! motor is the engine's implicit joint spring and damper (stiffness `k_p` at rest position
//! `q_target`, damping `k_d`, and the feed-forward `k_d v_target` as an explicit torque): the
//! engine solves the step with the end-of-step velocity `v+`, so a stiff servo on a light link
//! or in a closed chain stays stable, and the torque it applied is exactly
//! `k_p (q_target - q) - (k_p dt + k_d) v+ + k_d v_target` ([`applied_torque`]). Where the law
//! asks for more than the limit, the motor applies the limit as an explicit torque that step
//! (a saturated motor is a torque source). The implicit torque can exceed the limit by
//! `(k_p dt + k_d) |v+ - v|` within a step; [`crate::SimReport`] says by how much at most.
//! Mimic followers have no motor of their own: the engine's coupling carries them with their
//! leader.

use crawlgait_core::kinematics::forward::forward_kinematics;
use crawlgait_core::model::{RobotModel, Workspace};
use nalgebra::{IsometryMatrix3, Vector3};
use serde::Serialize;

use crate::settings::SimSettings;
use crate::world::RobotWorld;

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
}

/// What a motor does in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ServoCommand {
    /// No motor (a mimic follower).
    Off,
    /// Within its limit: the engine's implicit spring-damper toward `target_rad`, plus an
    /// explicit feed-forward torque.
    Implicit {
        /// Stiffness (N m/rad).
        kp: f64,
        /// Damping (N m s/rad).
        kd: f64,
        /// Rest position (rad).
        target_rad: f64,
        /// Explicit torque added (N m): `kd * v_target`.
        feed_forward_nm: f64,
    },
    /// At its limit: this explicit torque (N m).
    Saturated {
        /// The torque.
        torque_nm: f64,
    },
}

/// The torque (N m) a command applied over a step that started at position `q` (rad) and ended
/// with velocity `v_next` (rad/s), for a time step `dt` (s).
pub fn applied_torque(command: &ServoCommand, q: f64, v_next: f64, dt: f64) -> f64 {
    match *command {
        ServoCommand::Off => 0.0,
        ServoCommand::Implicit {
            kp,
            kd,
            target_rad,
            feed_forward_nm,
        } => kp * (target_rad - q) - (kp * dt + kd) * v_next + feed_forward_nm,
        ServoCommand::Saturated { torque_nm } => torque_nm,
    }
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
    model
        .joints()
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let inertia = subtree_axis_inertia(model, &ws, j) + s.armature_kg_m2;
            let limit = joint.limits.effort * settings.effort_scale;
            let kp = s.position_gain_per_effort * limit;
            ServoGains {
                joint: joint.name.clone(),
                actuated: joint.mimic.is_none(),
                kp_nm_per_rad: kp,
                kd_nm_s_per_rad: 2.0 * s.damping_ratio * (kp * inertia).sqrt(),
                limit_nm: limit,
                inertia_kg_m2: inertia,
            }
        })
        .collect()
}

/// Every motor's command (model order) for the measured state `q`, `v` and the targets;
/// `saturated[j]` tells whether joint `j`'s law asked for more than its limit.
pub fn servo_commands(
    gains: &[ServoGains],
    q: &[f64],
    v: &[f64],
    q_target: &[f64],
    v_target: &[f64],
    commands: &mut [ServoCommand],
    saturated: &mut [bool],
) {
    for j in 0..gains.len() {
        let g = &gains[j];
        if !g.actuated {
            commands[j] = ServoCommand::Off;
            saturated[j] = false;
            continue;
        }
        let (kp, kd) = (g.kp_nm_per_rad, g.kd_nm_s_per_rad);
        let wanted = kp * (q_target[j] - q[j]) + kd * (v_target[j] - v[j]);
        saturated[j] = wanted.abs() > g.limit_nm;
        commands[j] = if saturated[j] {
            ServoCommand::Saturated {
                torque_nm: wanted.clamp(-g.limit_nm, g.limit_nm),
            }
        } else {
            ServoCommand::Implicit {
                kp,
                kd,
                target_rad: q_target[j],
                feed_forward_nm: kd * v_target[j],
            }
        };
    }
}

/// Every servo of a robot with its per-step scratch: one engine step toward a target, and what
/// the motors did in it. The loop every caller of the engine needs (hold a pose, play a motion).
#[derive(Debug, Clone)]
pub struct Servos {
    /// The gains of every joint (model order).
    pub gains: Vec<ServoGains>,
    /// Joint positions measured before the last step (rad).
    pub q: Vec<f64>,
    /// Joint velocities measured before the last step (rad/s).
    pub v: Vec<f64>,
    /// Joint velocities at the end of the last step (rad/s).
    pub v_next: Vec<f64>,
    /// The commands of the last step.
    pub commands: Vec<ServoCommand>,
    /// Whether each motor's law asked for more than its limit in the last step.
    pub saturated: Vec<bool>,
    /// The torque each motor applied in the last step, exactly (N m).
    pub torques_nm: Vec<f64>,
}

impl Servos {
    /// The servos of `model` under `settings`.
    pub fn new(model: &RobotModel, settings: &SimSettings) -> Servos {
        let n = model.nq();
        Servos {
            gains: servo_gains(model, settings),
            q: vec![0.0; n],
            v: vec![0.0; n],
            v_next: vec![0.0; n],
            commands: vec![ServoCommand::Off; n],
            saturated: vec![false; n],
            torques_nm: vec![0.0; n],
        }
    }

    /// Measures the joints, commands every motor toward `q_target` at `v_target`, steps the
    /// engine once and records the torques the motors applied.
    pub fn step(
        &mut self,
        world: &mut RobotWorld,
        q_target: &[f64],
        v_target: &[f64],
    ) -> crate::Result<()> {
        world.joint_positions(&mut self.q);
        world.joint_velocities(&mut self.v);
        servo_commands(
            &self.gains,
            &self.q,
            &self.v,
            q_target,
            v_target,
            &mut self.commands,
            &mut self.saturated,
        );
        world.set_servo_commands(&self.commands);
        world.step()?;
        world.joint_velocities(&mut self.v_next);
        let dt = world.time_step_s();
        for j in 0..self.torques_nm.len() {
            self.torques_nm[j] = applied_torque(&self.commands[j], self.q[j], self.v_next[j], dt);
        }
        Ok(())
    }
}
