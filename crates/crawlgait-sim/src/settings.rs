//! The simulation's settings: every number the engine and the servos use, with its default and
//! where the default comes from. Nothing here is tuned to make a gait look good.

use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};

/// How the joints are driven: a position servo per motor (a PD law on the interpolated target
/// with velocity feed-forward), its torque clipped to the effort limit.
///
/// The gains are derived per joint from the robot, not tuned per gait:
/// `k_p = position_gain_per_effort * effort` (so the motor saturates at a tracking error of
/// `1 / position_gain_per_effort` rad) and `k_d = 2 * damping_ratio * sqrt(k_p * I)` with `I`
/// the joint's subtree inertia about its axis in the neutral pose (see [`crate::servo`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServoSettings {
    /// Proportional gain per N m of effort limit (1/rad). Default 20: a motor saturates at a
    /// tracking error of 0.05 rad (2.9 deg). The Nao's motor boards run a stiff position loop
    /// whose gains are not published; this is a stated assumption, reported with every result.
    /// The cycle's servo targets are made for the same default
    /// (`crawlgait_core::gait::servo_targets`).
    pub position_gain_per_effort: f64,
    /// Damping ratio of the PD law on the joint's subtree inertia (default 0.7).
    pub damping_ratio: f64,
    /// Reflected rotor inertia added to every joint (kg m^2, default 0: the Nao's rotor
    /// inertias are not in its URDF).
    pub armature_kg_m2: f64,
}

impl Default for ServoSettings {
    fn default() -> Self {
        Self {
            position_gain_per_effort:
                crawlgait_core::gait::servo_targets::DEFAULT_POSITION_GAIN_PER_EFFORT,
            damping_ratio: 0.7,
            armature_kg_m2: 0.0,
        }
    }
}

/// Settings of the physics world and of a simulated run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimSettings {
    /// Engine time step (s). Default 0.001: the servo law is evaluated every step (the Nao's
    /// DCM sends joint commands every 10 ms; its motor boards close the loop faster).
    pub time_step_s: f64,
    /// Coulomb friction coefficient of every robot shape and of the floor (both set to it, so
    /// the combined coefficient is this value). Default 0.7; results are reported over 0.4-1.0.
    pub friction: f64,
    /// Restitution of every contact (default 0: plastic contacts).
    pub restitution: f64,
    /// The engine's velocity solver iterations per step (rapier's default, 4).
    pub solver_iterations: usize,
    /// Whether friction also acts while the engine pushes penetrating contacts apart (rapier's
    /// `friction_in_bias_pass`). Default true. Rapier's own default is false ("no friction
    /// when applying bias", chosen for tall stacks of boxes in games); with it, this robot's
    /// toes and forearms crept 17-24 mm forward through every raise while their friction forces
    /// stayed at a quarter of the cone's (friction 1.0), which Coulomb friction forbids, and the
    /// robot went 18-25 % further than its plan. A test holds the supports of a slow raise in
    /// place with it.
    pub friction_in_position_correction: bool,
    /// The torque limit of every motor is this multiple of its URDF effort (default 1).
    pub effort_scale: f64,
    /// Gravitational acceleration (m/s^2, default 9.81), along -z.
    pub gravity_m_s2: f64,
    /// How long the first frame is held on the floor before the motion starts (s, default 1:
    /// as long as the thesis let V-REP settle each pose).
    pub settle_s: f64,
    /// The servos.
    pub servo: ServoSettings,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            time_step_s: 0.001,
            friction: 0.7,
            restitution: 0.0,
            solver_iterations: 4,
            friction_in_position_correction: true,
            effort_scale: 1.0,
            gravity_m_s2: 9.81,
            settle_s: 1.0,
            servo: ServoSettings::default(),
        }
    }
}

fn check(name: &'static str, value: f64, ok: bool, reason: &str) -> Result<()> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(SimError::Setting {
            name,
            value: value.to_string(),
            reason: reason.to_string(),
        })
    }
}

impl SimSettings {
    /// Checks every value's range.
    pub fn validate(&self) -> Result<()> {
        let s = self;
        check(
            "time_step_s",
            s.time_step_s,
            s.time_step_s >= 1e-5 && s.time_step_s <= 0.02,
            "must be in [1e-5, 0.02] s",
        )?;
        check(
            "friction",
            s.friction,
            (0.0..=10.0).contains(&s.friction),
            "must be in [0, 10]",
        )?;
        check(
            "restitution",
            s.restitution,
            (0.0..=1.0).contains(&s.restitution),
            "must be in [0, 1]",
        )?;
        if !(1..=100).contains(&s.solver_iterations) {
            return Err(SimError::Setting {
                name: "solver_iterations",
                value: s.solver_iterations.to_string(),
                reason: "must be 1 to 100".into(),
            });
        }
        check(
            "effort_scale",
            s.effort_scale,
            s.effort_scale > 0.0 && s.effort_scale <= 100.0,
            "must be in (0, 100]",
        )?;
        check(
            "gravity_m_s2",
            s.gravity_m_s2,
            (0.0..=100.0).contains(&s.gravity_m_s2),
            "must be in [0, 100] m/s^2",
        )?;
        check(
            "settle_s",
            s.settle_s,
            (0.0..=60.0).contains(&s.settle_s),
            "must be in [0, 60] s",
        )?;
        let v = &s.servo;
        check(
            "servo.position_gain_per_effort",
            v.position_gain_per_effort,
            v.position_gain_per_effort > 0.0 && v.position_gain_per_effort <= 1e4,
            "must be in (0, 1e4] 1/rad",
        )?;
        check(
            "servo.damping_ratio",
            v.damping_ratio,
            (0.0..=10.0).contains(&v.damping_ratio),
            "must be in [0, 10]",
        )?;
        check(
            "servo.armature_kg_m2",
            v.armature_kg_m2,
            (0.0..=1.0).contains(&v.armature_kg_m2),
            "must be in [0, 1] kg m^2",
        )?;
        Ok(())
    }
}
