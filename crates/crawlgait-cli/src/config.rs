//! The settings of `crawlgait run` as one TOML file (`--config FILE.toml`).
//!
//! Precedence: [`RunConfig::default`] < the config file < the flags given on the command line.
//! Every flag of `run` (except `--config` and `--out`, which say where, not what) has a key, and
//! every key a flag: [`FLAG_KEYS`] is the one table of the correspondence, [`RunConfig::apply_flags`]
//! the one place that applies it, and the tests fail when a flag or a key lacks its partner.
//! Angles are degrees in the file (keys end in `_deg`) and are converted once, at the edge
//! ([`AxisDeg::to_axis`] for the grid, `commands::setup::cost_model_from` for alpha); every other
//! key carries its SI unit in its name. The run writes the resolved settings (`settings.toml`): running again with
//! `--config` on that file repeats the run exactly.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use crawlgait_core::export::ExportFormat;
use crawlgait_core::gait::cost::CostSettings;
use crawlgait_core::gait::cycle::CycleSettings;
use crawlgait_core::gait::design::{OptimizerKind, OptimizerTuning};
use crawlgait_core::gait::spline::NaturalSpline;
use crawlgait_core::statics::grid::{Grid3, GridAxis};
use crawlgait_core::units::deg_to_rad;
use serde::{Deserialize, Serialize};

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
    /// Replace each physically invalid inertia tensor by the nearest valid one.
    pub repair_inertia: bool,
    /// A link whose collision meshes cannot be found or read gets the box of its inertia.
    pub shapes_from_inertia: bool,
    /// What a COLLADA collision mesh's `<up_axis>` does: `ignore` or `z-up`.
    pub collada_up_axis: ColladaUpAxis,
    /// `nao` or a path to a profile TOML file; unset: `nao` for the embedded Nao.
    pub profile: Option<String>,
    /// Horizontal toe-to-elbow distance d_e (m); `"auto"` (the default of `run`): searched with
    /// the gait, each candidate with its own table (see `commands::elbow_search`); `"middle"`:
    /// the middle of the interval over which the profile's whole grid is reachable (the default of
    /// the other commands). Unset: `auto`.
    pub elbow_distance_m: Option<ElbowDistanceSetting>,
}

/// `--collada-up-axis` and `robot.collada_up_axis`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
pub enum ColladaUpAxis {
    /// Coordinates as written, whatever `<up_axis>` says (rviz, Pinocchio, Gazebo).
    #[default]
    #[serde(rename = "ignore")]
    #[value(name = "ignore")]
    Ignore,
    /// Rotated so that the declared up axis is +z.
    #[serde(rename = "z-up")]
    #[value(name = "z-up")]
    ZUp,
}

impl ColladaUpAxis {
    /// The mesh reader's setting.
    pub fn handling(self) -> crawlgait_core::model::mesh::UpAxisHandling {
        match self {
            Self::Ignore => crawlgait_core::model::mesh::UpAxisHandling::Ignore,
            Self::ZUp => crawlgait_core::model::mesh::UpAxisHandling::ConvertToZUp,
        }
    }
}

/// `--elbow-distance` and `robot.elbow_distance_m`: metres, `auto` or `middle`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ElbowDistanceSetting {
    /// This distance (m).
    Metres(f64),
    /// Searched with the gait by `optimize` and `run`.
    Auto,
    /// The middle of the interval over which every Table 1 pose closes with its joints above
    /// the floor.
    Middle,
}

impl ElbowDistanceSetting {
    /// `auto` or `middle` (any case), the words the flag and the file both take.
    fn keyword(word: &str) -> Option<Self> {
        if word.eq_ignore_ascii_case("auto") {
            Some(Self::Auto)
        } else if word.eq_ignore_ascii_case("middle") {
            Some(Self::Middle)
        } else {
            None
        }
    }

    /// The distance when given in metres.
    pub fn metres(self) -> Option<f64> {
        match self {
            Self::Metres(d) => Some(d),
            Self::Auto | Self::Middle => None,
        }
    }
}

impl std::str::FromStr for ElbowDistanceSetting {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let word = s.trim();
        if let Some(setting) = Self::keyword(word) {
            return Ok(setting);
        }
        word.parse::<f64>()
            .map(Self::Metres)
            .map_err(|_| format!("{s:?} is neither a distance in metres nor auto or middle"))
    }
}

impl std::fmt::Display for ElbowDistanceSetting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Metres(d) => write!(f, "{d}"),
            Self::Auto => f.write_str("auto"),
            Self::Middle => f.write_str("middle"),
        }
    }
}

impl Serialize for ElbowDistanceSetting {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            Self::Metres(d) => s.serialize_f64(*d),
            Self::Auto => s.serialize_str("auto"),
            Self::Middle => s.serialize_str("middle"),
        }
    }
}

impl<'de> Deserialize<'de> for ElbowDistanceSetting {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Number(f64),
            Text(String),
        }
        match Raw::deserialize(d)? {
            Raw::Number(v) => Ok(Self::Metres(v)),
            Raw::Text(t) => Self::keyword(&t).ok_or_else(|| {
                serde::de::Error::custom(format!(
                    "{t:?} is neither a distance in metres nor \"auto\" or \"middle\""
                ))
            }),
        }
    }
}

impl Default for RobotSection {
    fn default() -> Self {
        Self {
            robot: "nao".into(),
            repair_inertia: false,
            shapes_from_inertia: false,
            collada_up_axis: ColladaUpAxis::Ignore,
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
    /// K, the knots per angle of the `spline` parameterization (2 to 64; the others ignore it).
    pub knots: usize,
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
            knots: NaturalSpline::default().knots,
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
    /// The GA's population or CMA-ES's first lambda; unset: the optimizer's default.
    pub population_size: Option<usize>,
    /// CMA-ES's initial step size (a fraction of each parameter's range); unset: 0.3.
    pub initial_step_size: Option<f64>,
}

impl Default for OptimizerSection {
    fn default() -> Self {
        Self {
            kind: "cmaes".into(),
            seed: 1,
            max_evaluations: 100_000,
            population_size: None,
            initial_step_size: None,
        }
    }
}

impl OptimizerSection {
    /// The settings changed from the optimizer's defaults.
    pub fn tuning(&self) -> OptimizerTuning {
        OptimizerTuning {
            population_size: self.population_size,
            initial_step_size: self.initial_step_size,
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

mod flags;
mod resolve;

#[cfg(test)]
pub use flags::FLAGS_WITHOUT_KEY;
pub use flags::{FLAG_KEYS, parse_torque_weights, parse_weights};
pub use resolve::{Origins, Resolved, resolve};

#[cfg(test)]
mod tests;
