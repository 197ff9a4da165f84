//! The default elbow distance and the body's clearance over its grid, cached on disk.
//!
//! Choosing the default `d_e` takes the library 20-50 ms (`choose_elbow_distance_fast`: the
//! interval from the grid's extreme poses, checked by a few scans of the 9,975 Table 1 poses), and
//! the clearance figures `crawlgait pose` and `crawlgait run` print (the worst pose, how many grid
//! poses have a shape in the floor, the highest-clearance `d_e`) several more scans: 0.4 s. Both
//! are computed once and kept in `DIR/elbow-distance-KEY.json` and
//! `DIR/body-clearance-KEY.json`, where `DIR` is `$CRAWLGAIT_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/crawlgait`, else `$HOME/.cache/crawlgait` (an empty `CRAWLGAIT_CACHE_DIR`
//! turns the cache off).
//!
//! A stale entry cannot be read: `KEY` is a 128-bit hash of everything the numbers depend on, the
//! parsed robot (every body, joint, frame and collision shape, not the file's name), the profile,
//! the grid, and the program itself (its version and the size and modification time of the
//! running executable, so that a rebuild starts afresh), and each file repeats the key, which is
//! compared before its numbers are used. Numbers are stored as the bits of their `f64`. A
//! missing, unreadable or corrupt entry is recomputed and rewritten (atomically); failing to write
//! one only costs the next start the computation.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use crawlgait_core::kinematics::crawl_model::{
    BodyClearance, CrawlModel, ElbowDistance, ElbowDistanceChoice,
};
use crawlgait_core::kinematics::feasibility::{FeasibilitySettings, feasibility};
use crawlgait_core::kinematics::profile::{ProfileGrid, RobotProfile};
use crawlgait_core::model::RobotModel;
use serde_json::{Value, json};

/// The environment variable naming the cache directory.
pub const CACHE_DIR_VARIABLE: &str = "CRAWLGAIT_CACHE_DIR";

/// Format of the entries; part of the key.
const FORMAT: &str = "crawlgait elbow-distance cache 1";

/// The cache directory, or `None` when the cache is off or no home is known.
pub fn cache_dir() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os(CACHE_DIR_VARIABLE) {
        return (!dir.is_empty()).then(|| PathBuf::from(dir));
    }
    if let Some(dir) = std::env::var_os("XDG_CACHE_HOME").filter(|d| !d.is_empty()) {
        return Some(PathBuf::from(dir).join("crawlgait"));
    }
    std::env::var_os("HOME")
        .filter(|d| !d.is_empty())
        .map(|home| PathBuf::from(home).join(".cache").join("crawlgait"))
}

/// 64-bit FNV-1a of `bytes` from `basis`.
fn fnv1a(basis: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(basis, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The running program's identity: version, executable size and modification time.
fn program_identity() -> String {
    let exe = std::env::current_exe().ok();
    let metadata = exe.as_deref().and_then(|p| std::fs::metadata(p).ok());
    let modified = metadata
        .as_ref()
        .and_then(|m| m.modified().ok())
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map(|d| d.as_nanos());
    format!(
        "{} {:?} {:?} {:?}",
        env!("CARGO_PKG_VERSION"),
        exe,
        metadata.map(|m| m.len()),
        modified
    )
}

/// The key text of a default elbow distance: everything it and its clearance depend on.
fn key_material(robot: &RobotModel, profile: &RobotProfile, grid: &ElbowDistance) -> String {
    let profile = serde_json::to_string(profile).unwrap_or_else(|e| format!("{profile:?} {e}"));
    format!(
        "{FORMAT}\n{}\n{:?}\n{:?}\n{:?}\n{:?}\n{profile}\n{grid:?}",
        program_identity(),
        robot.bodies(),
        robot.joints(),
        robot.frames(),
        robot.collisions(),
    )
}

/// The 128-bit key of `material` in hex.
fn key(material: &str) -> String {
    let bytes = material.as_bytes();
    format!(
        "{:016x}{:016x}",
        fnv1a(0xcbf2_9ce4_8422_2325, bytes),
        fnv1a(0x6c62_272e_07bb_0142, bytes)
    )
}

fn bits(v: f64) -> String {
    format!("{:016x}", v.to_bits())
}

fn from_bits(v: &Value) -> Option<f64> {
    u64::from_str_radix(v.as_str()?, 16)
        .ok()
        .map(f64::from_bits)
}

fn pair(v: &Value) -> Option<(f64, f64)> {
    match v.as_array()?.as_slice() {
        [a, b] => Some((from_bits(a)?, from_bits(b)?)),
        _ => None,
    }
}

fn choice_to_json(key: &str, c: &ElbowDistanceChoice) -> Value {
    json!({
        "format": FORMAT,
        "key": key,
        "joint_interval_m_bits": [bits(c.joint_interval.0), bits(c.joint_interval.1)],
        "body_interval_m_bits": c.body_interval.map(|(a, b)| [bits(a), bits(b)]),
        "elbow_distance_m_bits": bits(c.elbow_distance),
    })
}

fn choice_from_json(key: &str, value: &Value) -> Option<ElbowDistanceChoice> {
    if value["format"] != FORMAT || value["key"] != key {
        return None;
    }
    let body = &value["body_interval_m_bits"];
    Some(ElbowDistanceChoice {
        joint_interval: pair(&value["joint_interval_m_bits"])?,
        body_interval: if body.is_null() {
            None
        } else {
            Some(pair(body)?)
        },
        elbow_distance: from_bits(&value["elbow_distance_m_bits"])?,
    })
}

fn to_json(key: &str, c: &BodyClearance) -> Value {
    json!({
        "format": FORMAT,
        "key": key,
        "max_clearance_elbow_distance_m_bits": bits(c.max_clearance.0),
        "max_clearance_lowest_body_point_m_bits": bits(c.max_clearance.1),
        "lowest_body_point_m_bits": bits(c.clearance),
        "lowest_pose_rad_bits": c.lowest_pose.map(bits),
        "poses_in_floor": c.poses_in_floor,
    })
}

fn from_json(key: &str, value: &Value) -> Option<BodyClearance> {
    if value["format"] != FORMAT || value["key"] != key {
        return None;
    }
    let number = from_bits;
    let pose = value["lowest_pose_rad_bits"].as_array()?;
    if pose.len() != 3 {
        return None;
    }
    Some(BodyClearance {
        max_clearance: (
            number(&value["max_clearance_elbow_distance_m_bits"])?,
            number(&value["max_clearance_lowest_body_point_m_bits"])?,
        ),
        clearance: number(&value["lowest_body_point_m_bits"])?,
        lowest_pose: [number(&pose[0])?, number(&pose[1])?, number(&pose[2])?],
        poses_in_floor: usize::try_from(value["poses_in_floor"].as_u64()?).ok()?,
    })
}

/// The cache file `KIND-KEY.json` in `dir`.
pub fn entry_path(dir: &Path, kind: &str, key: &str) -> PathBuf {
    dir.join(format!("{kind}-{key}.json"))
}

/// Reads the entry `kind` of `key` through `parse`, if the cache is on and holds a valid one.
fn read_entry<T>(kind: &str, key: &str, parse: impl Fn(&str, &Value) -> Option<T>) -> Option<T> {
    let path = entry_path(&cache_dir()?, kind, key);
    let bytes = std::fs::read(path).ok()?;
    parse(key, &serde_json::from_slice::<Value>(&bytes).ok()?)
}

/// Writes the entry `kind` of `key`, if the cache is on. The cache only saves time: a failed
/// write costs the next start the computation.
fn write_entry(kind: &str, key: &str, value: &Value) {
    let Some(dir) = cache_dir() else {
        return;
    };
    if std::fs::create_dir_all(&dir).is_ok() {
        let text = value.to_string();
        crawlgait_core::io::write_atomic(&entry_path(&dir, kind, key), text.as_bytes()).ok();
    }
}

/// The crawl model of `robot` and `profile` with the default elbow distance for `grid`, its
/// choice from the cache when it holds it (the model is then set up with that `d_e` given, the
/// same bits), else chosen by the library and stored. Returns the model and the joint interval.
pub fn default_model(
    robot: std::sync::Arc<RobotModel>,
    profile: RobotProfile,
    grid: ElbowDistance,
) -> crawlgait_core::Result<(CrawlModel, Option<(f64, f64)>)> {
    let key = key(&key_material(&robot, &profile, &grid));
    if let Some(choice) = read_entry(CHOICE, &key, choice_from_json) {
        let (mut model, _) =
            CrawlModel::new(robot, profile, ElbowDistance::Given(choice.elbow_distance))?;
        let interval = Some(choice.joint_interval);
        model.elbow_distance_choice = Some((choice, grid));
        return Ok((model, interval));
    }
    let (model, interval) = CrawlModel::new(robot, profile, grid)?;
    if let Some((choice, _)) = &model.elbow_distance_choice {
        write_entry(CHOICE, &key, &choice_to_json(&key, choice));
    }
    Ok((model, interval))
}

/// Kind of the choice entries.
const CHOICE: &str = "elbow-distance";

/// Kind of the clearance entries.
const CLEARANCE: &str = "body-clearance";

/// `model`'s body clearance over its default elbow distance's grid (`None` when the distance was
/// given), from the cache when it holds this model's, else computed and stored.
pub fn body_clearance(model: &CrawlModel) -> Result<Option<BodyClearance>> {
    let Some((choice, grid)) = &model.elbow_distance_choice else {
        return Ok(None);
    };
    let key = key(&key_material(&model.robot, &model.profile, grid));
    let same_choice = |key: &str, value: &Value| {
        from_json(key, value)
            .filter(|_| choice_from_json(key, &value["choice"]).is_some_and(|c| c == *choice))
    };
    if let Some(cached) = read_entry(CLEARANCE, &key, same_choice) {
        return Ok(Some(cached));
    }
    let clearance = model
        .body_clearance()
        .context("computing the body's clearance over the elbow distance's grid")?;
    if let Some(c) = &clearance {
        let mut value = to_json(&key, c);
        value["choice"] = choice_to_json(&key, choice);
        write_entry(CLEARANCE, &key, &value);
    }
    Ok(clearance)
}

/// Kind of the entries of a profile's grid from the feasibility map.
const MAP_GRID: &str = "feasibility-grid";

/// The grid spacing (deg) of the feasibility map that gives a profile without a `[grid]` its
/// grid, stroke and elbow distance.
pub const MAP_STEP_DEG: f64 = 5.0;

/// The grid and stroke of `profile`, which has no `[grid]`, from the robot's feasibility map at
/// [`MAP_STEP_DEG`] (at the `given` elbow distance, else at the most feasible one), with the
/// map's `d_e` (m) (`given` when given); from the cache when it holds them, else mapped (seconds)
/// and stored. Whether it was mapped now is the last value. The inner error says why the map
/// suggests no grid (which joints leave their limits, which bodies enter the floor); the outer
/// one that the robot and profile cannot be set up for the crawl at all.
pub fn map_grid(
    robot: std::sync::Arc<RobotModel>,
    profile: &RobotProfile,
    given: Option<f64>,
) -> Result<std::result::Result<(ProfileGrid, f64, bool), String>> {
    let key = key(&format!(
        "{}\nfeasibility map at {MAP_STEP_DEG} deg, elbow distance {:?}",
        key_material(&robot, profile, &ElbowDistance::Given(f64::NAN)),
        given.map(f64::to_bits)
    ));
    if let Some((grid, d)) = read_entry(MAP_GRID, &key, map_grid_from_json) {
        return Ok(Ok((grid, d, false)));
    }
    let (model, _) = CrawlModel::new(
        robot,
        profile.clone(),
        ElbowDistance::Given(given.unwrap_or(0.1)),
    )?;
    let settings = FeasibilitySettings {
        step: crawlgait_core::units::deg_to_rad(MAP_STEP_DEG),
        elbow_distance_m: given,
        ..Default::default()
    };
    let map = feasibility(&model, &settings)?;
    let Some((grid, d)) = map.suggested_profile_grid() else {
        let at = given.map_or("at any scanned toe-to-elbow distance".to_string(), |d| {
            format!("at the toe-to-elbow distance {d} m")
        });
        let what = match map.suggested_flags() {
            Some(flags) => format!(
                "its feasible poses span a single alpha ({flags}), so there is no stroke to \
                 optimize"
            ),
            None => format!(
                "no pose is feasible {at}:\n{}",
                crate::commands::feasibility_reasons(&map).trim_end()
            ),
        };
        return Ok(Err(format!(
            "profile {:?} has no [grid], and the robot's feasibility map at {MAP_STEP_DEG} deg \
             suggests none: {what} (`crawlgait feasibility` maps it; give --theta3, --theta4, \
             --alpha, --alpha-start and --alpha-end, or a [grid] in the profile)",
            profile.name
        )));
    };
    write_entry(MAP_GRID, &key, &map_grid_to_json(&key, &grid, d));
    Ok(Ok((grid, d, true)))
}

fn map_grid_to_json(key: &str, grid: &ProfileGrid, d: f64) -> Value {
    let all: Vec<String> = grid
        .theta3_deg
        .iter()
        .chain(&grid.theta4_deg)
        .chain(&grid.alpha_deg)
        .chain(&grid.stroke_alpha_deg)
        .map(|&v| bits(v))
        .collect();
    json!({
        "format": FORMAT,
        "key": key,
        "grid_deg_bits": all,
        "elbow_distance_m_bits": bits(d),
    })
}

fn map_grid_from_json(key: &str, value: &Value) -> Option<(ProfileGrid, f64)> {
    if value["format"] != FORMAT || value["key"] != key {
        return None;
    }
    let v: Vec<f64> = value["grid_deg_bits"]
        .as_array()?
        .iter()
        .map(from_bits)
        .collect::<Option<_>>()?;
    if v.len() != 11 {
        return None;
    }
    let grid = ProfileGrid {
        theta3_deg: [v[0], v[1], v[2]],
        theta4_deg: [v[3], v[4], v[5]],
        alpha_deg: [v[6], v[7], v[8]],
        stroke_alpha_deg: [v[9], v[10]],
    };
    grid.validate().ok()?;
    Some((grid, from_bits(&value["elbow_distance_m_bits"])?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_round_trip_bit_for_bit_and_refuse_another_key() {
        let c = BodyClearance {
            max_clearance: (0.423_202_295_926_573_55, -0.017_056_611_163_896_67),
            clearance: -0.019_990_635_640_738_497,
            lowest_pose: [std::f64::consts::FRAC_PI_4, 0.261_799, -0.5],
            poses_in_floor: 310,
        };
        let value = to_json("abc", &c);
        assert_eq!(from_json("abc", &value), Some(c));
        assert_eq!(from_json("abd", &value), None);
        let mut broken = value.clone();
        broken["lowest_body_point_m_bits"] = json!("not hex");
        assert_eq!(from_json("abc", &broken), None);
    }

    #[test]
    fn the_key_changes_with_every_byte() {
        let a = key("robot A");
        assert_eq!(a, key("robot A"));
        assert_ne!(a, key("robot B"));
        assert_ne!(a, key("robot A "));
        assert_eq!(a.len(), 32);
    }

    #[test]
    fn choices_round_trip_bit_for_bit() {
        for body_interval in [None, Some((0.35, 0.470_463_492_782_205_7))] {
            let c = ElbowDistanceChoice {
                joint_interval: (0.364_231_777_620_704_7, 0.435_400_140_449_135_1),
                body_interval,
                elbow_distance: 0.399_815_959_034_919_9,
            };
            let value = choice_to_json("k", &c);
            assert_eq!(choice_from_json("k", &value), Some(c));
            assert_eq!(choice_from_json("j", &value), None);
        }
    }
}
