//! One module per subcommand, and the helpers they share: loading the robot and the crawl model
//! from the command line, and writing output.

mod bench;
mod elbow_search;
mod feasibility;
pub use feasibility::reasons as feasibility_reasons;
pub mod gait;
mod optimize;
mod pose;
mod pose_batch;
mod profile;
pub mod report;
mod robot;
mod run;
pub mod setup;
pub mod simulate;
mod statics;
mod stroke_validation;
mod table;
mod table_compare;
mod table_settle;

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use crawlgait_core::Error;
use crawlgait_core::error::ensure_finite;
use crawlgait_core::kinematics::crawl_model::{BodyClearance, CrawlModel, ElbowDistance};
use crawlgait_core::kinematics::profile::RobotProfile;
use crawlgait_core::model::RobotModel;
use crawlgait_core::model::nao::EMBEDDED_ROBOTS;
use crawlgait_core::units::deg_to_rad;

use crate::args::{Cli, Command, CrawlModelChoice, PoseAnglesDeg, RobotChoice};
use crate::config::ElbowDistanceSetting;

/// Runs the chosen subcommand.
pub fn dispatch(cli: Cli) -> Result<()> {
    crate::progress::set_quiet(cli.quiet);
    match cli.command {
        Command::Robot(args) => robot::run(&args),
        Command::Profile(args) => profile::run(&args),
        Command::Table(args) => table::run(&args),
        Command::Optimize(args) => optimize::run(&args),
        Command::Run(args) => run::run(&args),
        Command::Pose(args) => pose::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Gait(args) => gait::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Statics(args) => statics::run(&args),
        Command::Report(args) => report::run(&args),
        Command::Feasibility(args) => feasibility::run(&args),
    }
}

/// Loads the robot named on the command line, and prints what the user should know about how
/// its file was read (elements left out, meshes not found, repairs) on standard error.
pub fn load_robot(choice: &RobotChoice) -> Result<Arc<RobotModel>> {
    let spec = &choice.robot;
    let options = crawlgait_core::model::urdf::UrdfOptions {
        repair_inertia: choice.repair_inertia,
        shapes_from_inertia: choice.shapes_from_inertia,
        collada_up_axis: choice.collada_up_axis.handling(),
    };
    let model = crawlgait_core::model::load_robot_with(spec, options)
        .with_context(|| format!("loading robot {spec:?}"))?;
    for note in model.notes() {
        eprintln!("note: {}: {note}", model.source());
    }
    for problem in model.inertia_problems() {
        eprintln!(
            "note: {}: {problem} (not used by kinematics and statics; the simulation and the \
             torque check with inertia refuse it: --repair-inertia)",
            model.source()
        );
    }
    Ok(model)
}

/// A crawl model built from the command line, with where it came from.
#[derive(Debug, Clone)]
pub struct LoadedCrawlModel {
    /// The model, with the elbow distance in use.
    pub model: CrawlModel,
    /// The reachable interval of elbow distances (m) the default was the middle of; `None` when
    /// the distance was given with --elbow-distance.
    pub reachable_elbow_distance: Option<(f64, f64)>,
    /// --robot as given.
    pub robot_spec: String,
    /// --profile as used (`nao` when defaulted).
    pub profile_spec: String,
    /// Whether the distance is the one the robot's feasibility map suggested (a profile without
    /// a `[grid]`, no --elbow-distance).
    pub elbow_distance_from_map: bool,
}

impl LoadedCrawlModel {
    /// The body's clearance over the default elbow distance's grid (`None` when the distance was
    /// given), from the on-disk cache or computed (see [`crate::elbow_distance_cache`]).
    pub fn body_clearance(&self) -> Result<Option<BodyClearance>> {
        if self.reachable_elbow_distance.is_none() {
            return Ok(None);
        }
        crate::elbow_distance_cache::body_clearance(&self.model)
    }

    /// Where the default elbow distance came from, in words (empty when it was given): the joint
    /// interval, and the body clearance over the grid it was chosen for.
    pub fn elbow_distance_note(&self) -> String {
        if self.elbow_distance_from_map {
            return "the most feasible of the robot's feasibility map, its profile having no \
                    [grid]"
                .to_string();
        }
        let (Some((lo, hi)), Some((choice, _))) = (
            self.reachable_elbow_distance,
            &self.model.elbow_distance_choice,
        ) else {
            return String::new();
        };
        if let Some((a, b)) = choice.body_interval {
            return format!(
                "middle of [{a:.4}, {b:.4}] m, where every collision shape of every grid pose \
                 clears the floor"
            );
        }
        let joints = format!(
            "middle of [{lo:.4}, {hi:.4}] m, where every grid pose closes with its joints above \
             the floor; no d_e keeps every collision shape out of the floor"
        );
        match self.body_clearance() {
            Ok(Some(c)) => {
                let pose = c.lowest_pose.map(crawlgait_core::units::rad_to_deg);
                format!(
                    "{joints}: here {} of the grid poses have one in it, the worst {:.1} mm deep \
                     at ({:.1}, {:.1}, {:.1}) deg; the least deep worst pose, {:.1} mm, is at d_e \
                     {:.4} m",
                    c.poses_in_floor,
                    -c.clearance * 1e3,
                    pose[0],
                    pose[1],
                    pose[2],
                    -c.max_clearance.1 * 1e3,
                    c.max_clearance.0
                )
            }
            Ok(None) => joints,
            Err(e) => format!("{joints} (its clearance: {e:#})"),
        }
    }

    /// The elbow-distance choice as JSON (null when the distance was given), with the body's
    /// clearance when `with_clearance`.
    pub fn elbow_distance_choice_json(&self, with_clearance: bool) -> Result<serde_json::Value> {
        let (Some(_), Some((c, _))) = (
            self.reachable_elbow_distance,
            &self.model.elbow_distance_choice,
        ) else {
            return Ok(serde_json::Value::Null);
        };
        let mut value = serde_json::json!({
            "joint_interval_m": [c.joint_interval.0, c.joint_interval.1],
            "body_interval_m": c.body_interval.map(|(a, b)| [a, b]),
            "elbow_distance_m": c.elbow_distance,
        });
        if let (true, Some(b)) = (with_clearance, self.body_clearance()?) {
            value["lowest_body_point_m"] = b.clearance.into();
            value["lowest_pose_deg"] =
                serde_json::json!(b.lowest_pose.map(crawlgait_core::units::rad_to_deg));
            value["poses_in_floor"] = b.poses_in_floor.into();
            value["max_clearance_elbow_distance_m"] = b.max_clearance.0.into();
            value["max_clearance_lowest_body_point_m"] = b.max_clearance.1.into();
        }
        Ok(value)
    }

    /// The toe-to-elbow distance d_e in use (m).
    pub fn elbow_distance(&self) -> f64 {
        self.model.chain.elbow_distance
    }
}

pub fn is_embedded_robot(spec: &str) -> bool {
    EMBEDDED_ROBOTS
        .iter()
        .any(|name| spec.eq_ignore_ascii_case(name))
}

/// Which flag to change, and to what range, when the planar chain of `parameters` (rad) does not
/// close above the floor at the model's `d_e`: the `--elbow-distance` interval that closes it,
/// and the `--alpha` range (1 deg steps) that closes it at this `d_e`; empty when it closes.
pub fn unreachable_hint(model: &CrawlModel, parameters: [f64; 3]) -> String {
    let [theta3, theta4, alpha] = parameters;
    if model.chain.solves(theta3, theta4, alpha) {
        return String::new();
    }
    let g = &model.geometry;
    let mut hints = Vec::new();
    if let Some((a, b)) = crawlgait_core::kinematics::closed_chain::elbow_distance_interval(
        g.lengths,
        g.elbow_height,
        theta3,
        theta4,
        alpha,
    ) {
        hints.push(format!(
            "--elbow-distance in [{a:.4}, {b:.4}] m closes this pose"
        ));
    }
    let alphas: Vec<i32> = (-175..=-5)
        .filter(|&a| {
            model.chain.solves(
                theta3,
                theta4,
                crawlgait_core::units::deg_to_rad(f64::from(a)),
            )
        })
        .collect();
    if let (Some(lo), Some(hi)) = (alphas.first(), alphas.last()) {
        let whole = alphas.len() == usize::try_from(hi - lo + 1).unwrap_or(0);
        hints.push(format!(
            "at this d_e, --alpha {} {lo}..{hi} deg closes it{}",
            if whole { "in" } else { "within" },
            if whole { "" } else { " (with gaps)" }
        ));
    }
    if hints.is_empty() {
        "no toe-to-elbow distance closes it at this alpha, nor any alpha in -175..-5 deg at \
         this d_e: change --theta3 or --theta4"
            .into()
    } else {
        hints.join("; ")
    }
}

/// Says on standard error where a profile without a `[grid]` got its grid, stroke and `d_e`.
fn note_map_grid(
    profile_spec: &str,
    grid: &crawlgait_core::kinematics::profile::ProfileGrid,
    d: f64,
    given: bool,
    mapped: bool,
) {
    let axis = |[lo, hi, step]: [f64; 3]| format!("{lo}:{hi}:{step}");
    eprintln!(
        "note: profile {profile_spec} has no [grid]: the robot's feasibility map at {} deg{} \
         gives --theta3 {} --theta4 {} --alpha {}, the stroke --alpha-start {} --alpha-end {}{} \
         (flags override each; {})",
        crate::elbow_distance_cache::MAP_STEP_DEG,
        if given { " at the given d_e" } else { "" },
        axis(grid.theta3_deg),
        axis(grid.theta4_deg),
        axis(grid.alpha_deg),
        grid.stroke_alpha_deg[0],
        grid.stroke_alpha_deg[1],
        if given {
            String::new()
        } else {
            format!(" and --elbow-distance {d}")
        },
        if mapped {
            "mapped now, cached"
        } else {
            "from the cache"
        }
    );
}

/// Checks --elbow-distance before any work: finite and positive (metres).
pub(crate) fn validate_elbow_distance(elbow_distance: Option<f64>) -> Result<()> {
    if let Some(d) = elbow_distance {
        ensure_finite("--elbow-distance", d)?;
        if d <= 0.0 {
            return Err(Error::invalid_parameter(
                "--elbow-distance",
                d,
                "the toe-to-elbow distance d_e must be a positive number of metres",
            )
            .into());
        }
    }
    Ok(())
}

/// Builds the crawl model from --robot, --profile and --elbow-distance; the default elbow
/// distance comes from the on-disk cache when it holds it ([`crate::elbow_distance_cache`]).
/// A robot given as a URDF path needs an explicit --profile. `--elbow-distance auto` is refused
/// here: only `optimize` and `run` search the distance ([`load_crawl_model_for_search`]).
pub fn load_crawl_model(choice: &CrawlModelChoice) -> Result<LoadedCrawlModel> {
    if choice.elbow_distance == Some(ElbowDistanceSetting::Auto) {
        bail!(
            "--elbow-distance auto: only `crawlgait optimize` and `crawlgait run` search the \
             toe-to-elbow distance with the gait; give it in metres here (or leave it out for the \
             default)"
        );
    }
    load_crawl_model_for_search(choice).map(|(loaded, _)| loaded)
}

/// [`load_crawl_model`], with `--elbow-distance auto` allowed: the model then has the default
/// distance (the search's reference), and the flag says whether to search.
pub fn load_crawl_model_for_search(choice: &CrawlModelChoice) -> Result<(LoadedCrawlModel, bool)> {
    let search = choice.elbow_distance == Some(ElbowDistanceSetting::Auto);
    let given = choice.elbow_distance.and_then(|d| d.metres());
    validate_elbow_distance(given)?;
    let robot_spec = choice.robot.robot.clone();
    let embedded = is_embedded_robot(&robot_spec);
    let profile_spec = match (&choice.profile, embedded) {
        (Some(profile), _) => profile.clone(),
        (None, true) => "nao".to_string(),
        (None, false) => {
            // Load the robot first so that a wrong path or name is reported as such.
            load_robot(&choice.robot)?;
            bail!(
                "--robot {robot_spec:?} is a URDF file: give its profile with --profile PATH.toml \
                 (or --profile nao if it is the Nao's URDF)"
            );
        }
    };
    let robot = load_robot(&choice.robot)?;
    let profile = if embedded && profile_spec.eq_ignore_ascii_case("nao") {
        RobotProfile::nao()
    } else {
        RobotProfile::load(&profile_spec)
            .with_context(|| format!("loading profile {profile_spec:?}"))?
    };
    let context =
        || format!("setting up robot {robot_spec:?} with profile {profile_spec:?} for the crawl");
    // A profile without a [grid] gets one (and its stroke, and the default d_e) from the robot's
    // feasibility map; the model then carries it in its profile for the table and the cost.
    let mut profile = profile;
    let mut map_distance = None;
    if profile.grid.is_none() {
        match crate::elbow_distance_cache::map_grid(robot.clone(), &profile, given)
            .with_context(context)?
        {
            Ok((grid, d, mapped)) => {
                note_map_grid(&profile_spec, &grid, d, given.is_some(), mapped);
                profile.grid = Some(grid);
                map_distance = Some(d);
            }
            // With d_e given, a pose or a motion needs no grid: only the commands that do
            // (table, optimize, run) refuse it, with this reason ([`setup::default_grid`]).
            Err(why) if given.is_some() => eprintln!("note: {why}"),
            Err(why) => return Err(anyhow::anyhow!(why)).with_context(context),
        }
    }
    let result = match (given.or(map_distance), &profile.grid) {
        (Some(d), _) => CrawlModel::new(robot.clone(), profile.clone(), ElbowDistance::Given(d)),
        (None, grid) => crate::elbow_distance_cache::default_model(
            robot.clone(),
            profile.clone(),
            grid.map_or(ElbowDistance::table1(), |g| g.elbow_distance()),
        ),
    };
    let (model, reachable_elbow_distance) = match result {
        Ok(built) => built,
        // The default distance is set by the profile's grid (the Nao's: Table 1): for a robot
        // that cannot reach it, say which flags to give and to what, from its own map.
        Err(e @ crawlgait_core::Error::GridUnreachable { .. }) => {
            let suggestion = CrawlModel::new(robot, profile, ElbowDistance::Given(0.1))
                .and_then(|(m, _)| {
                    // A coarse map: a hint in seconds, not minutes, for numerical arms.
                    let coarse = crawlgait_core::kinematics::feasibility::FeasibilitySettings {
                        step: crawlgait_core::units::deg_to_rad(10.0),
                        ..Default::default()
                    };
                    crawlgait_core::kinematics::feasibility::feasibility(&m, &coarse)
                })
                .ok()
                .and_then(|map| map.suggested_flags());
            let hint = match suggestion {
                Some(flags) => format!(
                    "the default toe-to-elbow distance is set by the profile's [grid] (the \
                     Nao's: the seed's Table 1), which this robot cannot reach with one distance; its own \
                     feasibility map at 10 deg (`crawlgait feasibility` for a finer one) suggests: {flags}"
                ),
                None => "the default toe-to-elbow distance is set by the profile's [grid] (the \
                         Nao's: the seed's Table 1), which this robot cannot reach, and `crawlgait feasibility` finds \
                         no feasible pose at any distance"
                    .to_string(),
            };
            return Err(anyhow::Error::new(e).context(hint)).with_context(context);
        }
        Err(e) => return Err(anyhow::Error::new(e)).with_context(context),
    };
    Ok((
        LoadedCrawlModel {
            model,
            reachable_elbow_distance,
            robot_spec,
            profile_spec,
            elbow_distance_from_map: given.is_none() && map_distance.is_some(),
        },
        search,
    ))
}

/// Checks the pose angles (degrees) and converts them to radians, `[theta3, theta4, alpha]`:
/// finite, theta3 and theta4 in [-180, 180], alpha (the humerus angle below the floor) in
/// [-180, 0).
pub fn pose_parameters(angles: &PoseAnglesDeg) -> crawlgait_core::Result<[f64; 3]> {
    let theta3 = ensure_finite("--theta3", angles.theta3_deg)?;
    let theta4 = ensure_finite("--theta4", angles.theta4_deg)?;
    let alpha = ensure_finite("--alpha", angles.alpha_deg)?;
    for (field, value) in [("--theta3", theta3), ("--theta4", theta4)] {
        if !(-180.0..=180.0).contains(&value) {
            return Err(Error::OutOfRange {
                field: field.to_string(),
                value,
                min: -180.0,
                max: 180.0,
                unit: "deg",
            });
        }
    }
    if !(-180.0..0.0).contains(&alpha) {
        return Err(Error::invalid_parameter(
            "--alpha",
            format!("{alpha} deg"),
            "alpha is the humerus angle below the floor: it must be in [-180, 0) degrees",
        ));
    }
    Ok([deg_to_rad(theta3), deg_to_rad(theta4), deg_to_rad(alpha)])
}

/// Prints `text` and, when asked, writes it atomically to `out`.
pub fn emit(text: &str, out: Option<&Path>) -> Result<()> {
    print!("{text}");
    if let Some(path) = out {
        write_file(path, text.as_bytes())?;
    }
    Ok(())
}

/// Writes `contents` atomically to `path`.
pub fn write_file(path: &Path, contents: &[u8]) -> Result<()> {
    crawlgait_core::io::write_atomic(path, contents).with_context(|| format!("writing {path:?}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn angles(theta3_deg: f64, theta4_deg: f64, alpha_deg: f64) -> PoseAnglesDeg {
        PoseAnglesDeg {
            theta3_deg,
            theta4_deg,
            alpha_deg,
        }
    }

    #[test]
    fn pose_parameters_convert_once_and_keep_the_closed_ends() {
        let [a, b, c] = pose_parameters(&angles(180.0, -180.0, -180.0)).unwrap();
        assert_relative_eq!(a, std::f64::consts::PI);
        assert_relative_eq!(b, -std::f64::consts::PI);
        assert_relative_eq!(c, -std::f64::consts::PI);
        let [_, _, c] = pose_parameters(&angles(0.0, 0.0, -1e-9)).unwrap();
        assert!(c < 0.0);
    }

    #[test]
    fn pose_parameters_refuse_the_open_end_and_beyond() {
        for bad in [
            angles(0.0, 0.0, 0.0),
            angles(0.0, 0.0, -0.0),
            angles(0.0, 0.0, -180.001),
            angles(180.001, 0.0, -60.0),
            angles(0.0, -180.001, -60.0),
            angles(0.0, f64::NEG_INFINITY, -60.0),
            angles(0.0, 0.0, f64::NAN),
        ] {
            assert!(pose_parameters(&bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn elbow_distance_must_be_positive_and_finite() {
        assert!(validate_elbow_distance(None).is_ok());
        assert!(validate_elbow_distance(Some(0.4)).is_ok());
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(validate_elbow_distance(Some(bad)).is_err(), "{bad}");
        }
    }
}
