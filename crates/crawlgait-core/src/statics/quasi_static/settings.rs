//! Settings of the quasi-static solver and the default joint weights.

use nalgebra::Vector3;

use crate::model::RobotModel;
use crate::statics::gravity::default_gravity;
use crate::{Error, Result};

/// Which method [`super::solve_quasi_static`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StaticsMethod {
    /// Closed form first; the conic solver only when a contact bound is violated.
    #[default]
    Automatic,
    /// Always the conic solver (for cross-checks and benchmarks).
    Conic,
}

/// Settings of the quasi-static torque model.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticsSettings {
    /// Coulomb friction coefficient `mu` of every contact (> 0, finite). Default 0.5.
    pub friction_coefficient: f64,
    /// Weight `w_j >= 0` of each joint's motor torque in the objective `sum w_j u_j^2`, one per
    /// joint of the model (`nq`). A mimic follower's weight is unused: its torque is folded onto
    /// its leader's motor, whose weight applies. Default [`default_joint_weights`].
    pub joint_weights: Vec<f64>,
    /// Gravity (m/s^2, world frame). Default `(0, 0, -9.80665)`.
    pub gravity: Vector3<f64>,
    /// Relative Tikhonov weight on the contact forces (see the module documentation), in
    /// `(0, 1e-3]`. Default 1e-10.
    pub force_regularization: f64,
    /// Closed form first (default), or always conic.
    pub method: StaticsMethod,
}

/// Default relative Tikhonov weight, see [`StaticsSettings::force_regularization`].
pub const DEFAULT_FORCE_REGULARIZATION: f64 = 1e-10;

/// Default friction coefficient: a moderate value for the Nao's plastic shell on a floor.
pub const DEFAULT_FRICTION_COEFFICIENT: f64 = 0.5;

impl StaticsSettings {
    /// The defaults for `model`: mu 0.5, [`default_joint_weights`], standard gravity, 1e-10.
    pub fn new(model: &RobotModel) -> Self {
        Self {
            friction_coefficient: DEFAULT_FRICTION_COEFFICIENT,
            joint_weights: default_joint_weights(model),
            gravity: default_gravity(),
            force_regularization: DEFAULT_FORCE_REGULARIZATION,
            method: StaticsMethod::Automatic,
        }
    }

    /// Checks every value: `mu > 0` and finite, one finite non-negative weight per joint, finite
    /// gravity, regularisation in `(0, 1e-3]`.
    pub fn validate(&self, model: &RobotModel) -> Result<()> {
        let mu = self.friction_coefficient;
        if !mu.is_finite() || mu <= 0.0 {
            return Err(Error::invalid_parameter(
                "friction_coefficient",
                mu,
                "the friction coefficient must be a finite number > 0",
            ));
        }
        if self.joint_weights.len() != model.nq() {
            return Err(Error::Dimension {
                what: format!("joint weights of {}", model.name()),
                expected: model.nq(),
                actual: self.joint_weights.len(),
            });
        }
        for (joint, &w) in model.joints().iter().zip(&self.joint_weights) {
            if !w.is_finite() || w < 0.0 {
                return Err(Error::invalid_parameter(
                    format!("joint weight of {}", joint.name),
                    w,
                    "joint weights must be finite and >= 0",
                ));
            }
        }
        for (axis, value) in ["x", "y", "z"].iter().zip(self.gravity.iter()) {
            crate::error::ensure_finite_with(|| format!("gravity {axis}"), *value)?;
        }
        let eps = self.force_regularization;
        if !eps.is_finite() || eps <= 0.0 || eps > 1e-3 {
            return Err(Error::invalid_parameter(
                "force_regularization",
                eps,
                "must lie in (0, 1e-3]",
            ));
        }
        Ok(())
    }
}

/// The default motor weights, by NAOqi joint-name suffix:
///
/// * `AnklePitch`, `KneePitch`, `HipPitch`: 1 and `ShoulderPitch`: 5, the seed's weights
///   `w = [1, 1, 1, 5]` (its eq 4.29): the shoulder "can produce about 3 to 4 times less torque"
///   than a leg motor. Note `(3.023 / 1.329)^2 = 5.2`: the seed's 5 is the squared ratio of the
///   URDF effort limits (leg pitch 3.023 N m, shoulder pitch 1.329 N m), so the weighted objective
///   is close to a sum of squared torques *relative to each motor's strength*.
/// * the other leg joints (`HipYawPitch`, `HipRoll`, `AnkleRoll`, effort 3.348 N m): 1, the
///   same leg motors.
/// * the other arm joints (`ShoulderRoll`, `ElbowYaw`, `ElbowRoll`, efforts 1.53-1.78 N m, and
///   `WristYaw`, `Hand`, 0.41 and 0.29 N m): 5, motors at least as weak as the shoulder pitch's.
///   (The wrist and hand only carry the hand's weight, since the crawl's contacts are on the
///   forearm, so their weight hardly changes the force distribution.)
/// * the head (`HeadYaw`, `HeadPitch`): 1. Their torques depend on the contact forces only if the
///   head touches the floor; otherwise the weight only scales their constant share of the
///   objective.
/// * any other joint (another robot): 1.
///
/// A mimic follower (the Nao's `RHipYawPitch`) gets its leader's weight, which is unused: the
/// objective is over motors, and the follower's torque is folded onto the leader's motor.
pub fn default_joint_weights(model: &RobotModel) -> Vec<f64> {
    const ARM_WEIGHT: f64 = 5.0;
    let by_name = |name: &str| -> f64 {
        let arm = [
            "ShoulderPitch",
            "ShoulderRoll",
            "ElbowYaw",
            "ElbowRoll",
            "WristYaw",
            "Hand",
        ];
        if arm.iter().any(|suffix| name.ends_with(suffix)) {
            ARM_WEIGHT
        } else {
            1.0
        }
    };
    let mut weights: Vec<f64> = model.joints().iter().map(|j| by_name(&j.name)).collect();
    for (j, joint) in model.joints().iter().enumerate() {
        if let Some(m) = joint.mimic {
            weights[j] = weights[m.leader];
        }
    }
    weights
}
