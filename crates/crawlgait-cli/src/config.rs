//! The settings of `crawlgait run` as one TOML file (`--config FILE.toml`).
//!
//! Precedence: [`RunConfig::default`] < the config file < the flags given on the command line.
//! Every flag of `run` (except `--config` and `--out`, which say where, not what) has a key, and
//! every key a flag: [`FLAG_KEYS`] is the one table of the correspondence, [`RunConfig::apply_flags`]
//! the one place that applies it, and the tests fail when a flag or a key lacks its partner.
//! Angles are degrees in the file (keys end in `_deg`) and are converted once, in
//! [`AxisDeg::to_axis`] and [`CostSection::to_cost_settings`]'s caller; every other key carries its
//! SI unit in its name. The run writes the resolved settings (`settings.toml`): running again with
//! `--config` on that file repeats the run exactly.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use crawlgait_core::export::ExportFormat;
use crawlgait_core::gait::cost::CostSettings;
use crawlgait_core::gait::cycle::CycleSettings;
use crawlgait_core::gait::design::OptimizerKind;
use crawlgait_core::statics::grid::{Grid3, GridAxis};
use crawlgait_core::units::deg_to_rad;
use serde::{Deserialize, Serialize};

use crate::args::RunCommand;

/// The whole settings of `crawlgait run`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// The robot, its profile and the toe-to-elbow distance.
    pub robot: RobotSection,
    /// The torque table's grid (degrees).
    pub grid: GridSection,
    /// The quasi-static torque model.
    pub statics: StaticsSection,
    /// The closed-chain phase and its cost.
    pub cost: CostSection,
    /// The optimizer.
    pub optimizer: OptimizerSection,
    /// The whole crawl cycle: the library's [`CycleSettings`] as they are (timing, rate).
    pub cycle: CycleSettings,
    /// What is written.
    pub export: ExportSection,
}

/// `[robot]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotSection {
    /// An embedded robot name (`nao`) or a path to a URDF file.
    pub robot: String,
    /// `nao` or a path to a profile TOML file; unset: `nao` for the embedded Nao.
    pub profile: Option<String>,
    /// Horizontal toe-to-elbow distance d_e (m); unset: the middle of the interval over which
    /// the whole Table 1 grid is reachable.
    pub elbow_distance_m: Option<f64>,
}

impl Default for RobotSection {
    fn default() -> Self {
        Self {
            robot: "nao".into(),
            profile: None,
            elbow_distance_m: None,
        }
    }
}

/// One grid axis in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisDeg {
    /// First node (deg).
    pub min: f64,
    /// Last node (deg), >= min.
    pub max: f64,
    /// Spacing (deg), > 0, dividing max - min.
    pub step: f64,
}

impl AxisDeg {
    /// The axis in radians (the one conversion).
    pub fn to_axis(self, name: &str) -> crawlgait_core::Result<GridAxis> {
        GridAxis::from_range_named(
            name,
            deg_to_rad(self.min),
            deg_to_rad(self.max),
            deg_to_rad(self.step),
        )
    }

    /// Parses the flag form `MIN:MAX:STEP` (degrees); MIN and MAX may come in either order.
    pub fn parse_flag(flag: &str, spec: &str) -> Result<Self> {
        let parts: Vec<&str> = spec.split(':').collect();
        if parts.len() != 3 {
            bail!("{flag} {spec:?}: expected MIN:MAX:STEP in degrees, e.g. -5:45:2.5");
        }
        let mut v = [0.0; 3];
        for (k, p) in parts.iter().enumerate() {
            v[k] = p
                .trim()
                .parse::<f64>()
                .with_context(|| format!("{flag} {spec:?}: {p:?} is not a number"))?;
            if !v[k].is_finite() {
                bail!("{flag} {spec:?}: {p:?} is not a finite number");
            }
        }
        Ok(Self {
            min: v[0].min(v[1]),
            max: v[0].max(v[1]),
            step: v[2],
        })
    }
}

/// `[grid]`: the seed's Table 1 by default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridSection {
    /// Knee planar angle theta3 (deg).
    pub theta3_deg: AxisDeg,
    /// Hip planar angle theta4 (deg).
    pub theta4_deg: AxisDeg,
    /// Humerus angle below the floor alpha (deg).
    pub alpha_deg: AxisDeg,
}

impl Default for GridSection {
    fn default() -> Self {
        let axis = |min, max| AxisDeg {
            min,
            max,
            step: 2.5,
        };
        Self {
            theta3_deg: axis(-5.0, 45.0),
            theta4_deg: axis(-30.0, 15.0),
            alpha_deg: axis(-90.0, -30.0),
        }
    }
}

/// `[statics]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StaticsSection {
    /// Coulomb friction coefficient of every contact (> 0).
    pub friction_coefficient: f64,
    /// Weights of the joints' squared torques, by joint name; joints not listed keep the
    /// default (1 for the legs, 5 for the arms).
    pub joint_weights: BTreeMap<String, f64>,
}

impl Default for StaticsSection {
    fn default() -> Self {
        Self {
            friction_coefficient:
                crawlgait_core::statics::quasi_static::settings::DEFAULT_FRICTION_COEFFICIENT,
            joint_weights: BTreeMap::new(),
        }
    }
}

/// `[cost]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CostSection {
    /// `seed12`, `code9` or `spline`.
    pub parameterization: String,
    /// alpha at the start of the closed-chain phase (deg).
    pub alpha_start_deg: f64,
    /// alpha at its end (deg), below the start.
    pub alpha_end_deg: f64,
    /// Duration T of the closed-chain phase (s).
    pub duration_s: f64,
    /// Samples of the trapezoidal rule over [0, T].
    pub samples: usize,
    /// Weights of ankle, knee, hip and shoulder pitch squared torques.
    pub torque_weights: [f64; 4],
    /// C_v: the penalty per second of violation.
    pub violation_constant: f64,
    /// Whether every joint must stay within its URDF limits.
    pub joint_limits: bool,
}

impl Default for CostSection {
    fn default() -> Self {
        let cost = CostSettings::default();
        Self {
            parameterization: "seed12".into(),
            alpha_start_deg: -45.0,
            alpha_end_deg: -88.0,
            duration_s: 1.0,
            samples: cost.samples,
            torque_weights: cost.weights,
            violation_constant: cost.violation_constant,
            joint_limits: cost.joint_limits,
        }
    }
}

impl CostSection {
    /// The library's cost settings.
    pub fn to_cost_settings(&self) -> CostSettings {
        CostSettings {
            samples: self.samples,
            weights: self.torque_weights,
            violation_constant: self.violation_constant,
            joint_limits: self.joint_limits,
        }
    }
}

/// `[optimizer]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OptimizerSection {
    /// `cmaes` or `ga`.
    pub kind: String,
    /// RNG seed (0 to 2^63 - 1: TOML integers are signed 64-bit).
    pub seed: u64,
    /// Stop after about this many cost evaluations.
    pub max_evaluations: u64,
}

impl Default for OptimizerSection {
    fn default() -> Self {
        Self {
            kind: "cmaes".into(),
            seed: 1,
            max_evaluations: 100_000,
        }
    }
}

/// `[export]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExportSection {
    /// Formats written as `cycle.<ext>`: json, csv, naoqi, ros2, webots.
    pub formats: Vec<String>,
    /// Number of cycles exported (1 to 1000).
    pub cycles: usize,
}

impl Default for ExportSection {
    fn default() -> Self {
        Self {
            formats: ExportFormat::ALL.map(|f| f.name().to_string()).to_vec(),
            cycles: 1,
        }
    }
}

/// Each flag of `crawlgait run` and the key it sets, `section.field`. A new flag needs a row
/// here, a line in [`RunConfig::apply_flags`] and a key (the tests check all three).
pub const FLAG_KEYS: &[(&str, &str)] = &[
    ("robot", "robot.robot"),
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
    ("torque-weights", "cost.torque_weights"),
    ("violation-constant", "cost.violation_constant"),
    ("joint-limits", "cost.joint_limits"),
    ("optimizer", "optimizer.kind"),
    ("seed", "optimizer.seed"),
    ("max-evaluations", "optimizer.max_evaluations"),
    ("stroke-duration", "cycle.stroke_duration_s"),
    ("cycle-duration", "cycle.cycle_duration_s"),
    ("target-speed", "cycle.target_speed_m_s"),
    ("rate", "cycle.rate_hz"),
    ("lift-clearance", "cycle.lift_clearance_m"),
    ("min-segment", "cycle.min_segment_s"),
    ("step-length", "cycle.step_length_m"),
    ("respect-velocity-limits", "cycle.respect_velocity_limits"),
    ("formats", "export.formats"),
    ("cycles", "export.cycles"),
];

/// The flags of `run` that have no key: where the settings come from and where outputs go.
#[cfg(test)]
pub const FLAGS_WITHOUT_KEY: &[&str] = &["config", "out"];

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
fn parse_torque_weights(spec: &str) -> Result<[f64; 4]> {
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
    /// Reads a config file: unknown keys, wrong types and bad TOML are errors naming the file.
    pub fn load(path: &Path) -> Result<(Self, BTreeSet<String>)> {
        let text = crawlgait_core::io::read_text(path)
            .with_context(|| format!("reading the config file {}", path.display()))?;
        Self::parse(&text).with_context(|| format!("in the config file {}", path.display()))
    }

    /// Parses config text; also returns the `section.field` keys it sets.
    pub fn parse(text: &str) -> Result<(Self, BTreeSet<String>)> {
        let config: Self = toml::from_str(text).map_err(|e| anyhow!("{e}"))?;
        let mut keys = BTreeSet::new();
        if let Ok(table) = toml::from_str::<toml::Table>(text) {
            for (section, value) in &table {
                if let toml::Value::Table(fields) = value {
                    keys.extend(fields.keys().map(|field| format!("{section}.{field}")));
                }
            }
        }
        Ok((config, keys))
    }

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
        if let Some(spec) = &f.torque_weights {
            self.cost.torque_weights = parse_torque_weights(spec)?;
            mark("cost.torque_weights");
        }
        take!(
            f.violation_constant,
            "cost.violation_constant",
            self.cost.violation_constant
        );
        take!(f.joint_limits, "cost.joint_limits", self.cost.joint_limits);
        take!(f.optimizer, "optimizer.kind", self.optimizer.kind);
        take!(f.seed, "optimizer.seed", self.optimizer.seed);
        take!(
            f.max_evaluations,
            "optimizer.max_evaluations",
            self.optimizer.max_evaluations
        );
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
        take!(f.step_length, "cycle.step_length_m", some c.step_length_m);
        take!(
            f.respect_velocity_limits,
            "cycle.respect_velocity_limits",
            c.respect_velocity_limits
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

    /// The grid in radians.
    pub fn grid(&self) -> crawlgait_core::Result<Grid3> {
        Ok(Grid3::new(
            self.grid.theta3_deg.to_axis("theta3")?,
            self.grid.theta4_deg.to_axis("theta4")?,
            self.grid.alpha_deg.to_axis("alpha")?,
        ))
    }

    /// The export formats, parsed.
    pub fn formats(&self) -> crawlgait_core::Result<Vec<ExportFormat>> {
        self.export.formats.iter().map(|f| f.parse()).collect()
    }

    /// The optimizer kind, parsed.
    pub fn optimizer_kind(&self) -> crawlgait_core::Result<OptimizerKind> {
        self.optimizer.kind.parse()
    }

    /// The settings written beside the outputs, as TOML with a header.
    pub fn to_settings_toml(&self) -> Result<String> {
        let body = toml::to_string(self).context("writing the settings as TOML")?;
        let written: toml::Table = toml::from_str(&body).context("reading the settings back")?;
        let unset: Vec<&str> = FLAG_KEYS
            .iter()
            .map(|(_, key)| *key)
            .filter(|key| {
                let (section, field) = key.split_once('.').unwrap_or((key, ""));
                written
                    .get(section)
                    .and_then(|s| s.as_table())
                    .is_none_or(|s| !s.contains_key(field))
            })
            .collect();
        let unset = if unset.is_empty() {
            String::new()
        } else {
            format!(
                "# Unset, so their documented defaults apply: {}.\n",
                unset.join(", ")
            )
        };
        Ok(format!(
            "# The settings `crawlgait run` used (defaults < --config file < flags), every key\n\
             # resolved. Repeat the run with: crawlgait run --config settings.toml --out DIR\n\
             {unset}\n{body}"
        ))
    }
}

/// Where a key's value came from, for error messages.
#[derive(Debug, Clone)]
pub struct Origins {
    /// The config file, if any.
    pub file: Option<PathBuf>,
    /// Keys set in the file.
    pub file_keys: BTreeSet<String>,
    /// Keys set by flags.
    pub flag_keys: BTreeSet<String>,
}

impl Origins {
    /// `--flag`, `FILE: K` or `default K`.
    pub fn of(&self, key: &str) -> String {
        if self.flag_keys.contains(key) {
            let flag = FLAG_KEYS
                .iter()
                .find(|(_, k)| *k == key)
                .map_or(key, |(f, _)| f);
            format!("--{flag}")
        } else if let (Some(file), true) = (&self.file, self.file_keys.contains(key)) {
            format!("{}: {key}", file.display())
        } else {
            format!("default {key}")
        }
    }
}

/// The settings of a run: resolved, validated, with where each came from.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The settings.
    pub config: RunConfig,
    /// Their origins.
    pub origins: Origins,
}

/// Defaults, then `--config`, then the flags given; validated.
pub fn resolve(flags: &RunCommand) -> Result<Resolved> {
    let (mut config, file_keys) = match &flags.config {
        Some(path) => RunConfig::load(path)?,
        None => (RunConfig::default(), BTreeSet::new()),
    };
    let flag_keys = config.apply_flags(flags)?;
    let resolved = Resolved {
        config,
        origins: Origins {
            file: flags.config.clone(),
            file_keys,
            flag_keys,
        },
    };
    resolved.validate()?;
    Ok(resolved)
}

impl Resolved {
    fn bad(&self, key: &str, value: impl std::fmt::Display, why: &str) -> anyhow::Error {
        anyhow!("{} = {value}: {why}", self.origins.of(key))
    }

    /// Checks every value that can be checked without the robot (joint names are checked when
    /// the statics settings are built).
    pub fn validate(&self) -> Result<()> {
        let c = &self.config;
        let positive = |key: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(self.bad(key, v, "must be a positive finite number"))
            }
        };
        let non_negative = |key: &str, v: f64| -> Result<()> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(self.bad(key, v, "must be a finite number >= 0"))
            }
        };
        if c.robot.robot.trim().is_empty() {
            return Err(self.bad("robot.robot", "\"\"", "name a robot (nao) or a URDF file"));
        }
        if let Some(d) = c.robot.elbow_distance_m {
            positive("robot.elbow_distance_m", d)?;
        }
        for (key, name, axis) in [
            ("grid.theta3_deg", "theta3", &c.grid.theta3_deg),
            ("grid.theta4_deg", "theta4", &c.grid.theta4_deg),
            ("grid.alpha_deg", "alpha", &c.grid.alpha_deg),
        ] {
            let shown = format!(
                "{{ min = {}, max = {}, step = {} }}",
                axis.min, axis.max, axis.step
            );
            if !(axis.step.is_finite() && axis.step > 0.0) {
                return Err(self.bad(key, shown, "the step must be a positive number of degrees"));
            }
            if !(axis.min.is_finite() && axis.max.is_finite() && axis.min <= axis.max) {
                return Err(self.bad(key, shown, "min and max must be finite with min <= max"));
            }
            axis.to_axis(name)
                .map_err(|e| self.bad(key, shown, &e.to_string()))?;
        }
        positive(
            "statics.friction_coefficient",
            c.statics.friction_coefficient,
        )?;
        for (joint, w) in &c.statics.joint_weights {
            non_negative("statics.joint_weights", *w)
                .with_context(|| format!("the weight of joint {joint}"))?;
        }
        let cost = &c.cost;
        if !["seed12", "code9", "spline"].contains(&cost.parameterization.as_str()) {
            return Err(self.bad(
                "cost.parameterization",
                format!("{:?}", cost.parameterization),
                "choose seed12, code9 or spline",
            ));
        }
        let (start, end) = (cost.alpha_start_deg, cost.alpha_end_deg);
        if !(start.is_finite() && (-180.0..=0.0).contains(&start)) {
            return Err(self.bad(
                "cost.alpha_start_deg",
                start,
                "must be in [-180, 0] degrees",
            ));
        }
        if !(end.is_finite() && (-180.0..=0.0).contains(&end) && end < start) {
            return Err(self.bad(
                "cost.alpha_end_deg",
                end,
                &format!(
                    "alpha must decrease from start ({start} deg, {}) to end within [-180, 0] degrees",
                    self.origins.of("cost.alpha_start_deg")
                ),
            ));
        }
        positive("cost.duration_s", cost.duration_s)?;
        if !(2..=100_000).contains(&cost.samples) {
            return Err(self.bad("cost.samples", cost.samples, "must be between 2 and 100000"));
        }
        for w in cost.torque_weights {
            non_negative("cost.torque_weights", w)?;
        }
        non_negative("cost.violation_constant", cost.violation_constant)?;
        self.optimizer_kind()?;
        const TOML_MAX: u64 = i64::MAX as u64;
        if c.optimizer.seed > TOML_MAX {
            return Err(self.bad(
                "optimizer.seed",
                c.optimizer.seed,
                "must be at most 2^63 - 1 (it is written to settings.toml, whose integers are signed 64-bit)",
            ));
        }
        if !(1..=TOML_MAX).contains(&c.optimizer.max_evaluations) {
            return Err(self.bad(
                "optimizer.max_evaluations",
                c.optimizer.max_evaluations,
                "must be between 1 and 2^63 - 1",
            ));
        }
        c.cycle.validate().map_err(|e| {
            let sources: BTreeSet<String> = FLAG_KEYS
                .iter()
                .filter(|(_, k)| k.starts_with("cycle."))
                .map(|(_, k)| self.origins.of(k))
                .filter(|o| !o.starts_with("default"))
                .collect();
            let sources: Vec<String> = sources.into_iter().collect();
            anyhow!(
                "[cycle] settings (set by: {}): {e}",
                if sources.is_empty() {
                    "defaults".to_string()
                } else {
                    sources.join(", ")
                }
            )
        })?;
        if c.export.formats.is_empty() {
            return Err(self.bad("export.formats", "[]", "name at least one format"));
        }
        let mut seen = BTreeSet::new();
        for name in &c.export.formats {
            let format: ExportFormat = name.parse().map_err(|e: crawlgait_core::Error| {
                self.bad("export.formats", format!("{name:?}"), &e.to_string())
            })?;
            if !seen.insert(format.name()) {
                return Err(self.bad("export.formats", format!("{name:?}"), "listed twice"));
            }
        }
        if !(1..=1000).contains(&c.export.cycles) {
            return Err(self.bad("export.cycles", c.export.cycles, "give 1 to 1000"));
        }
        Ok(())
    }

    /// The optimizer kind, with the key in the error.
    pub fn optimizer_kind(&self) -> Result<OptimizerKind> {
        self.config.optimizer_kind().map_err(|e| {
            self.bad(
                "optimizer.kind",
                format!("{:?}", self.config.optimizer.kind),
                &e.to_string(),
            )
        })
    }
}

#[cfg(test)]
#[path = "config_tests.rs"]
mod tests;
