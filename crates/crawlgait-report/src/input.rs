//! What the report is made from: the run folder's JSON files as typed values, and the data the
//! caller rebuilds from the robot model.
//!
//! The parsers read only the fields the report shows and ignore the rest, so that a file that
//! gains fields keeps working; a missing or mistyped field is an [`Error::BadFile`] naming the
//! file and the field.

use std::collections::BTreeMap;

use crawlgait_core::gait::cost::SampledGait;
use crawlgait_core::gait::cycle::Cycle;
use crawlgait_core::gait::spline::GaitParameterization;
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::statics::table::TorqueTable;
use serde::Deserialize;
use serde::de::DeserializeOwned;

use crate::{Error, Result};

/// A torque cost with its violations apart (`gait.json`'s `nominal` and `optimized`).
#[derive(Debug, Clone, Deserialize)]
pub struct CostEntry {
    /// The torque cost (N^2 m^2 s).
    pub torque_cost_n2m2s: f64,
    /// Seconds during which each indicator is on, by name, with `total_s`.
    pub violations: BTreeMap<String, f64>,
    /// Zero violations.
    pub feasible: bool,
    /// The constant theta3 of a nominal gait (deg).
    pub theta3_deg: Option<f64>,
    /// The constant theta4 of a nominal gait (deg).
    pub theta4_deg: Option<f64>,
}

/// The optimizer's run (`gait.json`'s `optimizer`).
#[derive(Debug, Clone, Deserialize)]
pub struct OptimizerEntry {
    /// ga or cmaes.
    pub name: String,
    /// The seed.
    pub seed: u64,
    /// Generations done.
    pub generations: u64,
    /// Evaluations done.
    pub evaluations: u64,
    /// Why it stopped.
    pub termination: String,
}

/// One generation of the optimizer's history; non-finite numbers are written as null.
#[derive(Debug, Clone, Deserialize)]
pub struct GenerationEntry {
    /// The generation (0 = initial population).
    pub generation: u64,
    /// Evaluations so far.
    pub evaluations: u64,
    /// The best cost so far.
    pub best_cost: Option<f64>,
    /// The mean of the generation's finite costs.
    pub mean_cost: Option<f64>,
    /// The median of the generation's finite costs (absent in files of older versions).
    #[serde(default)]
    pub median_cost: Option<f64>,
    /// Which run of a restarting optimizer the generation belongs to (0 when absent).
    #[serde(default)]
    pub run: u64,
}

/// One evaluated candidate of the elbow distance's search (`gait.json`'s
/// `elbow_distance_search.candidates`).
#[derive(Debug, Clone, Deserialize)]
pub struct ElbowCandidateEntry {
    /// The distance (m).
    pub elbow_distance_m: f64,
    /// The screening gait's torque cost (N^2 m^2 s).
    pub torque_cost_n2m2s: f64,
    /// Zero violations.
    pub feasible: bool,
    /// Unplayable failed checks of its cycle (`u64::MAX` without a cycle).
    pub cycle_failures: u64,
    /// The planned speed of its cycle (m/s), absent without a cycle.
    #[serde(default)]
    pub speed_m_s: Option<f64>,
}

/// The elbow distance's search (`gait.json`'s `elbow_distance_search`).
#[derive(Debug, Clone, Deserialize)]
pub struct ElbowSearchEntry {
    /// The chosen distance (m).
    pub chosen_elbow_distance_m: f64,
    /// The default distance, the reference (m).
    pub default_elbow_distance_m: f64,
    /// Every evaluated candidate, by distance.
    pub candidates: Vec<ElbowCandidateEntry>,
}

/// `gait.json`, as `crawlgait optimize --out` and `crawlgait run` write it.
#[derive(Debug, Clone)]
pub struct GaitFile {
    /// Where the torques came from.
    pub torque_model: String,
    /// The best feasible nominal gait.
    pub nominal: CostEntry,
    /// The optimized gait.
    pub optimized: CostEntry,
    /// The optimizer.
    pub optimizer: OptimizerEntry,
    /// One record per generation.
    pub history: Vec<GenerationEntry>,
    /// The optimized spline parameters.
    pub parameters: Vec<f64>,
    /// The spline parameterization.
    pub parameterization: GaitParameterization,
    /// The optimized closed-chain phase at the cost's sample times.
    pub trajectory: SampledGait,
    /// The toe-to-elbow distance the gait was designed for (m); absent in files written before
    /// it was recorded.
    pub elbow_distance_m: Option<f64>,
    /// The search of that distance, when it was searched.
    pub elbow_distance_search: Option<ElbowSearchEntry>,
}

/// One failed check of `checks.json`.
#[derive(Debug, Clone, Deserialize)]
pub struct FailedCheck {
    /// Frame index in the checked motion.
    pub frame_index: usize,
    /// Its time (s).
    pub time_s: f64,
    /// Its segment.
    pub segment: String,
    /// Which check.
    pub kind: String,
    /// The joint or point concerned.
    pub joint_or_point: String,
    /// The value (unit of the check; null when not finite).
    pub value: Option<f64>,
    /// The limit it passed.
    pub limit: Option<f64>,
}

/// `checks.json`: the frame-by-frame checks of the exported cycles.
#[derive(Debug, Clone)]
pub struct ChecksFile {
    /// Every failed check.
    pub violations: Vec<FailedCheck>,
    /// The smallest static stability margin (m).
    pub min_stability_margin_m: Option<f64>,
    /// The profile height: the highest body point over the motion (m).
    pub max_profile_height_m: f64,
    /// The lowest body point (m).
    pub lowest_point_m: f64,
    /// Frames checked.
    pub frames_checked: usize,
}

/// A time series of the torso's planar placement.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct TorsoPath {
    /// Times (s).
    #[serde(rename = "time_s")]
    pub times_s: Vec<f64>,
    /// Forward position (m).
    pub x_m: Vec<f64>,
    /// Sideways position (m).
    pub y_m: Vec<f64>,
    /// Heading about the vertical (rad).
    pub heading_rad: Vec<f64>,
}

/// Simulated joint torques over one cycle.
#[derive(Debug, Clone, Default)]
pub struct SimTorques {
    /// Times within the cycle (s).
    pub times_s: Vec<f64>,
    /// Joint names, the order of each row of `torques_nm`.
    pub names: Vec<String>,
    /// One row per time, one torque per name (N m).
    pub torques_nm: Vec<Vec<f64>>,
}

/// One simulated run of `sim.json` (the cycles played at one friction).
#[derive(Debug, Clone, Default)]
pub struct SimRun {
    /// What tells it from the other runs (its friction coefficient).
    pub label: String,
    /// The measured mean forward speed (m/s).
    pub speed_m_s: Option<f64>,
    /// Whether every pass condition of the physics check held.
    pub passed: Option<bool>,
    /// Whether the robot fell.
    pub fell: Option<bool>,
    /// The measured torso (root) path over the cycles.
    pub torso: Option<TorsoPath>,
    /// The motor torques over the last cycle, as times within a cycle.
    pub joint_torques: Option<SimTorques>,
}

/// `sim.json`, the physics simulation of the cycle (`crawlgait simulate`, or `crawlgait run`
/// by default): one run per friction. Only the fields the report shows are read; each part
/// that is absent is shown as not simulated.
#[derive(Debug, Clone, Default)]
pub struct SimFile {
    /// The runs.
    pub runs: Vec<SimRun>,
}

/// The fields of `sim.json` the report reads, as the simulator writes them.
mod raw {
    use serde::Deserialize;

    #[derive(Debug, Default, Deserialize)]
    #[serde(default)]
    pub struct File {
        pub runs: Vec<Run>,
    }

    #[derive(Debug, Default, Deserialize)]
    #[serde(default)]
    pub struct Run {
        pub cycles: Option<usize>,
        pub cycle_duration_s: Option<f64>,
        pub settings: Option<Settings>,
        pub summary: Option<Summary>,
        pub passed: Option<bool>,
        pub root_path: Option<super::TorsoPath>,
        pub last_cycle: Option<Trace>,
    }

    #[derive(Debug, Default, Deserialize)]
    #[serde(default)]
    pub struct Settings {
        pub friction: Option<f64>,
    }

    #[derive(Debug, Default, Deserialize)]
    #[serde(default)]
    pub struct Summary {
        pub mean_speed_m_s: Option<f64>,
        pub fell: Option<bool>,
    }

    #[derive(Debug, Default, Deserialize)]
    pub struct Trace {
        pub time_s: Vec<f64>,
        pub joints: Vec<String>,
        pub torque_nm: Vec<Vec<f64>>,
    }
}

fn parse_json(file: &str, text: &str) -> Result<serde_json::Value> {
    serde_json::from_str(text).map_err(|e| Error::bad_file(file, format!("not JSON: {e}")))
}

/// The field `name` of the object `value`, read as a `T`; the error names the field.
fn field<T: DeserializeOwned>(file: &str, value: &serde_json::Value, name: &str) -> Result<T> {
    let v = value
        .get(name)
        .ok_or_else(|| Error::bad_file(file, format!("field '{name}' is missing")))?;
    serde_json::from_value(v.clone())
        .map_err(|e| Error::bad_file(file, format!("field '{name}' is malformed: {e}")))
}

/// A field that may be absent or null (files written before it existed); malformed is an error.
fn optional_field<T: DeserializeOwned>(
    file: &str,
    value: &serde_json::Value,
    name: &str,
) -> Result<Option<T>> {
    match value.get(name) {
        None | Some(serde_json::Value::Null) => Ok(None),
        Some(_) => field(file, value, name).map(Some),
    }
}

fn check_lengths(
    file: &str,
    field: &str,
    expected: usize,
    lengths: &[(&str, usize)],
) -> Result<()> {
    for (name, len) in lengths {
        if *len != expected {
            return Err(Error::bad_file(
                file,
                format!("{field}.{name} has {len} values, {field}.times_s {expected}"),
            ));
        }
    }
    Ok(())
}

impl GaitFile {
    /// Parses `gait.json`'s text.
    pub fn parse(text: &str) -> Result<Self> {
        const FILE: &str = "gait.json";
        let v = parse_json(FILE, text)?;
        let gait = GaitFile {
            torque_model: field(FILE, &v, "torque_model")?,
            nominal: field(FILE, &v, "nominal")?,
            optimized: field(FILE, &v, "optimized")?,
            optimizer: field(FILE, &v, "optimizer")?,
            history: field(FILE, &v, "history")?,
            parameters: field(FILE, &v, "parameters")?,
            parameterization: field(FILE, &v, "parameterization")?,
            trajectory: field(FILE, &v, "trajectory")?,
            elbow_distance_m: optional_field(FILE, &v, "elbow_distance_m")?,
            elbow_distance_search: optional_field(FILE, &v, "elbow_distance_search")?,
        };
        let t = &gait.trajectory;
        check_lengths(
            "gait.json",
            "trajectory",
            t.times_s.len(),
            &[
                ("theta3_rad", t.theta3_rad.len()),
                ("theta4_rad", t.theta4_rad.len()),
                ("alpha_rad", t.alpha_rad.len()),
                ("poses", t.poses.len()),
            ],
        )?;
        if t.times_s.is_empty() {
            return Err(Error::bad_file("gait.json", "trajectory.times_s is empty"));
        }
        Ok(gait)
    }
}

impl ChecksFile {
    /// Parses `checks.json`'s text.
    pub fn parse(text: &str) -> Result<Self> {
        const FILE: &str = "checks.json";
        let v = parse_json(FILE, text)?;
        Ok(ChecksFile {
            violations: field(FILE, &v, "violations")?,
            min_stability_margin_m: field(FILE, &v, "min_stability_margin_m")?,
            max_profile_height_m: field(FILE, &v, "max_profile_height_m")?,
            lowest_point_m: field(FILE, &v, "lowest_point_m")?,
            frames_checked: field(FILE, &v, "frames_checked")?,
        })
    }
}

impl SimFile {
    /// Parses `sim.json`'s text.
    pub fn parse(text: &str) -> Result<Self> {
        const FILE: &str = "sim.json";
        let file: raw::File = serde_json::from_value(parse_json(FILE, text)?)
            .map_err(|e| Error::bad_file(FILE, format!("a field is malformed: {e}")))?;
        let mut runs = Vec::with_capacity(file.runs.len());
        for (k, run) in file.runs.into_iter().enumerate() {
            let field = format!("runs[{k}]");
            if let Some(p) = &run.root_path {
                check_lengths(
                    FILE,
                    &format!("{field}.root_path"),
                    p.times_s.len(),
                    &[
                        ("x_m", p.x_m.len()),
                        ("y_m", p.y_m.len()),
                        ("heading_rad", p.heading_rad.len()),
                    ],
                )?;
            }
            let joint_torques = match run.last_cycle {
                Some(trace) => {
                    check_lengths(
                        FILE,
                        &format!("{field}.last_cycle"),
                        trace.time_s.len(),
                        &[("torque_nm", trace.torque_nm.len())],
                    )?;
                    if let Some(row) = trace
                        .torque_nm
                        .iter()
                        .find(|r| r.len() != trace.joints.len())
                    {
                        return Err(Error::bad_file(
                            FILE,
                            format!(
                                "a row of {field}.last_cycle.torque_nm has {} values for {} joints",
                                row.len(),
                                trace.joints.len()
                            ),
                        ));
                    }
                    // The last cycle's times from the motion's start, as times within a cycle.
                    let start = match (run.cycles, run.cycle_duration_s) {
                        (Some(n), Some(d)) if n > 0 => (n - 1) as f64 * d,
                        _ => trace.time_s.first().copied().unwrap_or(0.0),
                    };
                    Some(SimTorques {
                        times_s: trace.time_s.iter().map(|t| t - start).collect(),
                        names: trace.joints,
                        torques_nm: trace.torque_nm,
                    })
                }
                None => None,
            };
            let friction = run.settings.and_then(|s| s.friction);
            let summary = run.summary.unwrap_or_default();
            runs.push(SimRun {
                label: friction.map_or(format!("run {}", k + 1), |mu| format!("friction {mu}")),
                speed_m_s: summary.mean_speed_m_s,
                passed: run.passed,
                fell: summary.fell,
                torso: run.root_path,
                joint_torques,
            });
        }
        Ok(SimFile { runs })
    }
}

/// Everything a report is drawn from.
pub struct ReportInput<'a> {
    /// The run folder's name, for the title.
    pub run_name: String,
    /// Where the page links `settings.toml` (relative to the page).
    pub settings_href: String,
    /// The settings file's text, shown in the page too.
    pub settings_toml: String,
    /// The crawl model the run used.
    pub model: &'a CrawlModel,
    /// `gait.json`.
    pub gait: GaitFile,
    /// The best nominal gait's closed-chain phase at the cost's sample times.
    pub nominal: SampledGait,
    /// `checks.json`.
    pub checks: ChecksFile,
    /// One crawl cycle, rebuilt from the gait and the settings.
    pub cycle: &'a Cycle,
    /// How many cycles the animation and the torso path show one after another.
    pub cycles_shown: usize,
    /// The torque table (`torque-table.bin`).
    pub table: &'a TorqueTable,
    /// The cost's four torque joints (ankle, knee, hip, shoulder pitch) and their weights.
    pub torque_weights: Vec<(String, f64)>,
    /// `sim.json`, when the run was simulated.
    pub sim: Option<SimFile>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_json_as_the_simulator_writes_it() {
        let text = r#"{"format": "crawlgait-simulation", "version": 1, "passed": false, "runs": [
            {"cycles": 3, "cycle_duration_s": 2.0, "settings": {"friction": 0.8},
             "summary": {"mean_speed_m_s": 0.03, "fell": false}, "passed": false,
             "root_path": {"time_s": [0, 1], "x_m": [0, 0.1], "y_m": [0, 0], "z_m": [0.1, 0.1],
                           "heading_rad": [0, 0.01]},
             "last_cycle": {"time_s": [4.0, 5.0], "joints": ["A", "B"],
                            "torque_nm": [[1, 2], [3, 4]], "position_rad": [[0, 0], [0, 0]]}},
            {"settings": {"friction": 0.5}}]}"#;
        let sim = SimFile::parse(text).unwrap();
        assert_eq!(sim.runs.len(), 2);
        let r = &sim.runs[0];
        assert_eq!(r.label, "friction 0.8");
        assert_eq!(r.speed_m_s, Some(0.03));
        assert_eq!(r.torso.as_ref().unwrap().x_m, vec![0.0, 0.1]);
        let t = r.joint_torques.as_ref().unwrap();
        // The third cycle starts at 4 s.
        assert_eq!(t.times_s, vec![0.0, 1.0]);
        assert_eq!(t.torques_nm[1], vec![3.0, 4.0]);
        assert!(sim.runs[1].torso.is_none() && sim.runs[1].speed_m_s.is_none());
    }

    #[test]
    fn a_sim_json_with_rows_of_the_wrong_length_is_refused_naming_the_field() {
        let text = r#"{"runs": [{"last_cycle": {"time_s": [0], "joints": ["A", "B"], "torque_nm": [[1]]}}]}"#;
        let e = SimFile::parse(text).unwrap_err().to_string();
        assert!(
            e.contains("sim.json") && e.contains("runs[0].last_cycle.torque_nm"),
            "{e}"
        );
    }
}
