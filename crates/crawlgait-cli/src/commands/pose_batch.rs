//! `crawlgait pose --batch FILE|-`: many closed-chain poses in one run, one JSON object per line.
//!
//! Input, one pose a line (blank lines and lines starting with `#` are skipped): CSV
//! `theta3, theta4, alpha[, d_e]` (degrees, and metres for the optional elbow distance; an
//! optional header `theta3_deg,theta4_deg,alpha_deg[,elbow_distance_m]` first), or a JSON object
//! `{"theta3_deg": .., "theta4_deg": .., "alpha_deg": .., "elbow_distance_m": ..}` (the last
//! key optional). A line without `d_e` uses the command's (--elbow-distance or the default).
//!
//! Every line is read and checked before any pose is solved: a malformed line stops the run with
//! its file, line and field (exit code 2). Output, in input order: the fields of
//! `crawlgait pose --json` without the robot, profile and elbow-distance choice (which are the
//! same for every line), plus `line` (the input line, from 1); a pose that does not solve (out
//! of reach, a joint below the floor) is a result, not an error: its line holds `line`, the
//! input angles and `error`. Poses are solved in parallel (the library's pose, a few
//! microseconds each) and written in order.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

use anyhow::{Context, Result, bail};
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::crawl_pose::closed_chain_pose;
use rayon::prelude::*;
use serde::Deserialize;
use serde_json::json;

use crate::args::{PoseAnglesDeg, PoseArgs};

/// World x of the toe centre (m), as for a single pose.
const TOE_X: f64 = 0.0;

/// CSV header names, in column order.
const COLUMNS: [&str; 4] = ["theta3_deg", "theta4_deg", "alpha_deg", "elbow_distance_m"];

/// One input line.
#[derive(Debug, Clone, Copy)]
pub struct BatchPose {
    /// Line number in the input, from 1.
    pub line: usize,
    /// The angles (degrees).
    pub angles: PoseAnglesDeg,
    /// The line's elbow distance (m), if it gives one.
    pub elbow_distance_m: Option<f64>,
}

/// A JSON input line.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonLine {
    theta3_deg: f64,
    theta4_deg: f64,
    alpha_deg: f64,
    #[serde(default)]
    elbow_distance_m: Option<f64>,
}

/// Parses and checks the batch `text` read from `source` (named in every error).
pub fn parse_batch(text: &str, source: &str) -> Result<Vec<BatchPose>> {
    let mut poses = Vec::new();
    let mut header_allowed = true;
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let at = || format!("{source} line {line}");
        let pose = if trimmed.starts_with('{') {
            let parsed: JsonLine = serde_json::from_str(trimmed)
                .with_context(|| format!("{}: not a pose object {trimmed:?}", at()))?;
            BatchPose {
                line,
                angles: PoseAnglesDeg {
                    theta3_deg: parsed.theta3_deg,
                    theta4_deg: parsed.theta4_deg,
                    alpha_deg: parsed.alpha_deg,
                },
                elbow_distance_m: parsed.elbow_distance_m,
            }
        } else {
            let fields: Vec<&str> = trimmed.split(',').map(str::trim).collect();
            if header_allowed && fields.first().is_some_and(|f| f.parse::<f64>().is_err()) {
                if !(3..=4).contains(&fields.len()) || fields[..] != COLUMNS[..fields.len()] {
                    bail!(
                        "{}: {trimmed:?} is neither a pose nor the header {}",
                        at(),
                        COLUMNS.join(",")
                    );
                }
                header_allowed = false;
                continue;
            }
            if !(3..=4).contains(&fields.len()) {
                bail!(
                    "{}: {} fields in {trimmed:?}; expected theta3, theta4, alpha[, d_e]",
                    at(),
                    fields.len()
                );
            }
            let mut numbers = [0.0; 4];
            for (i, field) in fields.iter().enumerate() {
                numbers[i] = field.parse::<f64>().map_err(|_| {
                    anyhow::anyhow!("{}: field {} is {field:?}, not a number", at(), COLUMNS[i])
                })?;
            }
            BatchPose {
                line,
                angles: PoseAnglesDeg {
                    theta3_deg: numbers[0],
                    theta4_deg: numbers[1],
                    alpha_deg: numbers[2],
                },
                elbow_distance_m: (fields.len() == 4).then_some(numbers[3]),
            }
        };
        header_allowed = false;
        super::pose_parameters(&pose.angles).with_context(at)?;
        super::validate_elbow_distance(pose.elbow_distance_m).with_context(at)?;
        poses.push(pose);
    }
    Ok(poses)
}

/// Reads the batch input: a file, or standard input for `-`.
fn read_input(path: &Path) -> Result<(String, String)> {
    if path.as_os_str() == "-" {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .context("reading the batch poses from standard input")?;
        return Ok((text, "<stdin>".into()));
    }
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the batch poses from {path:?}"))?;
    Ok((text, format!("{path:?}")))
}

/// The JSON lines of `poses` on `base` (whose elbow distance a line without one uses).
pub fn pose_lines(base: &CrawlModel, poses: &[BatchPose]) -> Result<String> {
    let mut models: BTreeMap<u64, CrawlModel> = BTreeMap::new();
    for pose in poses {
        if let Some(d) = pose.elbow_distance_m
            && !models.contains_key(&d.to_bits())
        {
            let model = base
                .with_elbow_distance(d)
                .with_context(|| format!("line {}: elbow distance {d} m", pose.line))?;
            models.insert(d.to_bits(), model);
        }
    }
    let lines: Vec<String> = poses
        .par_iter()
        .map_init(
            || base.workspace(),
            |ws, pose| {
                let model = pose
                    .elbow_distance_m
                    .and_then(|d| models.get(&d.to_bits()))
                    .unwrap_or(base);
                let value = match super::pose_parameters(&pose.angles)
                    .map_err(anyhow::Error::from)
                    .and_then(|p| Ok(closed_chain_pose(model, ws, p, TOE_X)?))
                {
                    Ok(solved) => {
                        let mut value = super::pose::pose_fields(model, &solved);
                        value["line"] = pose.line.into();
                        value
                    }
                    Err(e) => json!({
                        "line": pose.line,
                        "theta3_deg": pose.angles.theta3_deg,
                        "theta4_deg": pose.angles.theta4_deg,
                        "alpha_deg": pose.angles.alpha_deg,
                        "elbow_distance_m": model.chain.elbow_distance,
                        "error": format!("{e:#}"),
                    }),
                };
                value.to_string() + "\n"
            },
        )
        .collect();
    Ok(lines.concat())
}

/// Runs `crawlgait pose --batch`.
pub fn run(args: &PoseArgs) -> Result<()> {
    let Some(path) = &args.batch else {
        bail!("give the pose with --theta3, --theta4 and --alpha, or many with --batch FILE|-");
    };
    let (text, source) = read_input(path)?;
    let poses = parse_batch(&text, &source)?;
    let loaded = super::load_crawl_model(&args.model)?;
    let out = pose_lines(&loaded.model, &poses)?;
    super::emit(&out, args.output.out.as_deref())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_json_header_and_comments_parse_to_the_same_poses() {
        let text = "theta3_deg,theta4_deg,alpha_deg,elbow_distance_m\n\
                    # a comment\n\
                    20, -7.5, -60\n\
                    \n\
                    20,-7.5,-60,0.4\n\
                    {\"theta3_deg\": 20, \"theta4_deg\": -7.5, \"alpha_deg\": -60}\n\
                    {\"theta3_deg\": 20, \"theta4_deg\": -7.5, \"alpha_deg\": -60, \"elbow_distance_m\": 0.4}\n";
        let poses = parse_batch(text, "t").unwrap();
        let lines: Vec<usize> = poses.iter().map(|p| p.line).collect();
        assert_eq!(lines, [3, 5, 6, 7]);
        assert_eq!(poses[0].angles.alpha_deg.to_bits(), (-60.0f64).to_bits());
        assert_eq!(poses[0].elbow_distance_m, None);
        assert_eq!(poses[1].elbow_distance_m, Some(0.4));
        assert_eq!(
            poses[0].angles.theta4_deg.to_bits(),
            poses[2].angles.theta4_deg.to_bits()
        );
        assert_eq!(poses[1].elbow_distance_m, poses[3].elbow_distance_m);
    }

    #[test]
    fn bad_lines_are_refused_with_their_line_and_field() {
        for (text, needle) in [
            ("20,-7.5\n", "line 1: 2 fields"),
            ("20,x,-60\n", "line 1: field theta4_deg is \"x\""),
            ("20,0,-60\n20,0,0\n", "line 2"),
            ("20,0,-60,-0.1\n", "line 1"),
            ("20,0,-60,nan\n", "line 1"),
            ("theta3,theta4,alpha\n", "neither a pose nor the header"),
            (
                "20,0,-60\ntheta3_deg,theta4_deg,alpha_deg\n",
                "line 2: field theta3_deg",
            ),
            (
                "{\"theta3_deg\": 1, \"theta4_deg\": 2}\n",
                "line 1: not a pose object",
            ),
            (
                "{\"theta3_deg\": 1, \"theta4_deg\": 2, \"alpha_deg\": -9, \"x\": 1}\n",
                "line 1",
            ),
        ] {
            let error = format!("{:#}", parse_batch(text, "in.csv").unwrap_err());
            assert!(error.contains(needle), "{text:?}: {error}");
            assert!(error.contains("in.csv"), "{text:?}: {error}");
        }
    }
}
