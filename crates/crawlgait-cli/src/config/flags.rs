//! The flags of `crawlgait run` and the keys they set: one table and the one function that
//! applies it.

use std::collections::{BTreeMap, BTreeSet};

use anyhow::{Context, Result, anyhow};

use super::{AxisDeg, RunConfig};
use crate::args::RunCommand;

/// Each flag of `crawlgait run` and the key it sets, `section.field`. A new flag needs a row
/// here, a line in [`RunConfig::apply_flags`] and a key (the tests check all three).
pub const FLAG_KEYS: &[(&str, &str)] = &[
    ("robot", "robot.robot"),
    ("repair-inertia", "robot.repair_inertia"),
    ("shapes-from-inertia", "robot.shapes_from_inertia"),
    ("collada-up-axis", "robot.collada_up_axis"),
    ("profile", "robot.profile"),
    ("elbow-distance", "robot.elbow_distance_m"),
    ("theta3", "grid.theta3_deg"),
    ("theta4", "grid.theta4_deg"),
    ("alpha", "grid.alpha_deg"),
    ("friction", "statics.friction_coefficient"),
    ("weights", "statics.joint_weights"),
    ("parameterization", "cost.parameterization"),
    ("alpha-start", "cost.alpha_start_deg"),
    ("alpha-end", "cost.alpha_end_deg"),
    ("duration", "cost.duration_s"),
    ("samples", "cost.samples"),
    ("knots", "cost.knots"),
    ("torque-weights", "cost.torque_weights"),
    ("violation-constant", "cost.violation_constant"),
    ("joint-limits", "cost.joint_limits"),
    ("optimizer", "optimizer.kind"),
    ("seed", "optimizer.seed"),
    ("max-evaluations", "optimizer.max_evaluations"),
    ("population", "optimizer.population_size"),
    ("sigma0", "optimizer.initial_step_size"),
    ("stroke-duration", "cycle.stroke_duration_s"),
    ("cycle-duration", "cycle.cycle_duration_s"),
    ("target-speed", "cycle.target_speed_m_s"),
    ("rate", "cycle.rate_hz"),
    ("lift-clearance", "cycle.lift_clearance_m"),
    ("min-segment", "cycle.min_segment_s"),
    ("respect-velocity-limits", "cycle.respect_velocity_limits"),
    ("respect-torque-limits", "cycle.respect_torque_limits"),
    ("max-height", "cycle.max_height_m"),
    ("servo-gain", "cycle.servo_gain_per_effort"),
    ("formats", "export.formats"),
    ("cycles", "export.cycles"),
];

/// The flags of `run` that have no key: where the settings come from and where outputs go, and
/// whether the report (a view of the outputs, not a setting of them) is written.
#[cfg(test)]
///
/// The physics check's flags have no key yet: `sim.json` records every physics setting used
/// (`runs[].settings`), but `settings.toml` does not, so a repeated run takes them again from
/// the command line.
pub const FLAGS_WITHOUT_KEY: &[&str] = &[
    "config",
    "out",
    "no-simulate",
    "sim-cycles",
    "sim-friction",
    "effort-scale",
    "time-step",
    "engine-servo-gain",
    "solver-iterations",
    "armature",
    "no-report",
];

/// Parses `JOINT=W,JOINT=W`.
pub fn parse_weights(flag: &str, spec: &str) -> Result<BTreeMap<String, f64>> {
    let mut weights = BTreeMap::new();
    for item in spec.split(',').filter(|s| !s.trim().is_empty()) {
        let (name, value) = item
            .split_once('=')
            .with_context(|| format!("{flag} {item:?}: expected JOINT=WEIGHT"))?;
        let w = value
            .trim()
            .parse::<f64>()
            .with_context(|| format!("{flag} {item:?}: {value:?} is not a number"))?;
        weights.insert(name.trim().to_string(), w);
    }
    Ok(weights)
}

/// Parses `A,K,H,S` (four numbers).
pub fn parse_torque_weights(spec: &str) -> Result<[f64; 4]> {
    let values = spec
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .with_context(|| format!("--torque-weights {spec:?}: {p:?} is not a number"))
        })
        .collect::<Result<Vec<f64>>>()?;
    <[f64; 4]>::try_from(values).map_err(|v| {
        anyhow!(
            "--torque-weights {spec:?}: expected 4 weights (ankle, knee, hip, shoulder pitch), got {}",
            v.len()
        )
    })
}

impl RunConfig {
    /// Overwrites the keys whose flags were given; returns those keys.
    pub fn apply_flags(&mut self, f: &RunCommand) -> Result<BTreeSet<String>> {
        let mut set = BTreeSet::new();
        let mut mark = |key: &str| set.insert(key.to_string());
        macro_rules! take {
            ($flag:expr, $key:literal, $target:expr) => {
                if let Some(v) = &$flag {
                    $target = v.clone();
                    mark($key);
                }
            };
            ($flag:expr, $key:literal, some $target:expr) => {
                if let Some(v) = &$flag {
                    $target = Some(v.clone());
                    mark($key);
                }
            };
        }
        take!(f.robot, "robot.robot", self.robot.robot);
        take!(
            f.repair_inertia,
            "robot.repair_inertia",
            self.robot.repair_inertia
        );
        take!(
            f.shapes_from_inertia,
            "robot.shapes_from_inertia",
            self.robot.shapes_from_inertia
        );
        take!(
            f.collada_up_axis,
            "robot.collada_up_axis",
            self.robot.collada_up_axis
        );
        take!(f.profile, "robot.profile", some self.robot.profile);
        take!(f.elbow_distance, "robot.elbow_distance_m", some self.robot.elbow_distance_m);
        for (flag, key, spec, target) in [
            (
                "--theta3",
                "grid.theta3_deg",
                &f.table.theta3,
                &mut self.grid.theta3_deg,
            ),
            (
                "--theta4",
                "grid.theta4_deg",
                &f.table.theta4,
                &mut self.grid.theta4_deg,
            ),
            (
                "--alpha",
                "grid.alpha_deg",
                &f.table.alpha,
                &mut self.grid.alpha_deg,
            ),
        ] {
            if let Some(spec) = spec {
                *target = AxisDeg::parse_flag(flag, spec)?;
                mark(key);
            }
        }
        take!(
            f.table.friction,
            "statics.friction_coefficient",
            self.statics.friction_coefficient
        );
        if let Some(spec) = &f.table.weights {
            self.statics.joint_weights = parse_weights("--weights", spec)?;
            mark("statics.joint_weights");
        }
        take!(
            f.parameterization,
            "cost.parameterization",
            self.cost.parameterization
        );
        take!(
            f.alpha_start,
            "cost.alpha_start_deg",
            self.cost.alpha_start_deg
        );
        take!(f.alpha_end, "cost.alpha_end_deg", self.cost.alpha_end_deg);
        take!(f.duration, "cost.duration_s", self.cost.duration_s);
        take!(f.samples, "cost.samples", self.cost.samples);
        take!(f.knots, "cost.knots", self.cost.knots);
        if let Some(spec) = &f.cost.torque_weights {
            self.cost.torque_weights = parse_torque_weights(spec)?;
            mark("cost.torque_weights");
        }
        take!(
            f.cost.violation_constant,
            "cost.violation_constant",
            self.cost.violation_constant
        );
        take!(
            f.cost.joint_limits,
            "cost.joint_limits",
            self.cost.joint_limits
        );
        take!(f.optimizer, "optimizer.kind", self.optimizer.kind);
        take!(f.seed, "optimizer.seed", self.optimizer.seed);
        take!(
            f.max_evaluations,
            "optimizer.max_evaluations",
            self.optimizer.max_evaluations
        );
        take!(f.population, "optimizer.population_size", some self.optimizer.population_size);
        take!(f.sigma0, "optimizer.initial_step_size", some self.optimizer.initial_step_size);
        let c = &mut self.cycle;
        take!(f.stroke_duration, "cycle.stroke_duration_s", some c.stroke_duration_s);
        take!(f.cycle_duration, "cycle.cycle_duration_s", some c.cycle_duration_s);
        take!(f.target_speed, "cycle.target_speed_m_s", c.target_speed_m_s);
        take!(f.rate, "cycle.rate_hz", c.rate_hz);
        take!(
            f.lift_clearance,
            "cycle.lift_clearance_m",
            c.lift_clearance_m
        );
        take!(f.min_segment, "cycle.min_segment_s", c.min_segment_s);
        take!(
            f.respect_velocity_limits,
            "cycle.respect_velocity_limits",
            c.respect_velocity_limits
        );
        take!(
            f.respect_torque_limits,
            "cycle.respect_torque_limits",
            c.respect_torque_limits
        );
        take!(f.max_height, "cycle.max_height_m", c.max_height_m);
        take!(
            f.servo_gain,
            "cycle.servo_gain_per_effort",
            c.servo_gain_per_effort
        );
        if let Some(spec) = &f.formats {
            self.export.formats = spec
                .split(',')
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty())
                .collect();
            mark("export.formats");
        }
        take!(f.cycles, "export.cycles", self.export.cycles);
        Ok(set)
    }
}
