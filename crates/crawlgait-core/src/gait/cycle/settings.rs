//! The settings of the crawl cycle ([`super::build_cycle`]): durations, target speed, rate,
//! clearances, the timing rules and the servo gain the joint targets are made for.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Settings of [`super::build_cycle`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CycleSettings {
    /// Duration of the closed-chain stroke (s). Default: the parameterization's T, shortened
    /// (to at least `min_segment_s`) when the target speed leaves less after the other segments'
    /// `min_segment_s` each; with `cycle_duration_s` given, T.
    pub stroke_duration_s: Option<f64>,
    /// Duration of the whole cycle (s); default `forward distance / target_speed_m_s`.
    pub cycle_duration_s: Option<f64>,
    /// Speed the default cycle duration aims at (m/s): default 0.0435, the seed's 1 ft per 7 s
    /// (the middle of its 1 ft per 6-8 s).
    pub target_speed_m_s: f64,
    /// Sampling rate (Hz): default 50, NAOqi's motion loop.
    pub rate_hz: f64,
    /// How high the forearms are lifted off the floor when they move (m; the toes at least half
    /// of it): default 0.02.
    pub lift_clearance_m: f64,
    /// The shortest segment besides the stroke (s): default 0.3.
    pub min_segment_s: f64,
    /// Whether to slow a segment whose joints would exceed their velocity limits (default true).
    pub respect_velocity_limits: bool,
    /// Whether to slow a segment whose torques with inertia (the checks' model, on the planned
    /// contacts) would exceed the effort limits: default true.
    pub respect_torque_limits: bool,
    /// The height the resting poses' highest point should stay within (m): of the resting
    /// poses, those within it are preferred (the lowest are not sought: the choice among them
    /// is unchanged). Default 0.22, issue #12's profile limit for the Nao; a robot too tall for
    /// it keeps the choice it had.
    pub max_height_m: f64,
    /// The servo stiffness per N m of effort (1/rad) the joint targets are made for: each motor
    /// is sent its planned angle plus its planned torque over `servo_gain_per_effort * effort`,
    /// so that it sags onto the plan ([`crate::gait::servo_targets`]). Default 20, the servo
    /// model of `crawlgait-sim`; 0 sends the planned angles.
    pub servo_gain_per_effort: f64,
}

impl Default for CycleSettings {
    fn default() -> Self {
        Self {
            stroke_duration_s: None,
            cycle_duration_s: None,
            target_speed_m_s: 0.0435,
            rate_hz: 50.0,
            lift_clearance_m: 0.02,
            min_segment_s: 0.3,
            respect_velocity_limits: true,
            respect_torque_limits: true,
            max_height_m: 0.22,
            servo_gain_per_effort: crate::gait::servo_targets::DEFAULT_POSITION_GAIN_PER_EFFORT,
        }
    }
}

fn positive(name: &str, value: f64) -> Result<()> {
    crate::error::ensure_finite(name, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid_parameter(name, value, "must be positive"))
    }
}

impl CycleSettings {
    /// Checks every value: durations, speed, rate and clearance positive and finite.
    pub fn validate(&self) -> Result<()> {
        if let Some(d) = self.stroke_duration_s {
            positive("stroke_duration_s", d)?;
        }
        if let Some(d) = self.cycle_duration_s {
            positive("cycle_duration_s", d)?;
        }
        positive("target_speed_m_s", self.target_speed_m_s)?;
        positive("rate_hz", self.rate_hz)?;
        positive("lift_clearance_m", self.lift_clearance_m)?;
        positive("min_segment_s", self.min_segment_s)?;
        positive("max_height_m", self.max_height_m)?;
        crate::error::ensure_finite("servo_gain_per_effort", self.servo_gain_per_effort)?;
        if self.servo_gain_per_effort < 0.0 {
            return Err(Error::invalid_parameter(
                "servo_gain_per_effort",
                self.servo_gain_per_effort,
                "must be 0 (send the planned angles) or positive",
            ));
        }
        Ok(())
    }
}
