//! `crawlgait feasibility`: where the robot's closed chain can be, and the grid and toe-to-elbow
//! distance it suggests (`crawlgait_core::kinematics::feasibility`).

use std::fmt::Write;

use anyhow::{Context, Result, bail};
use crawlgait_core::kinematics::crawl_model::{CrawlModel, ElbowDistance};
use crawlgait_core::kinematics::feasibility::{Feasibility, FeasibilitySettings, feasibility};
use crawlgait_core::kinematics::profile::RobotProfile;
use crawlgait_core::units::{deg_to_rad, rad_to_deg};
use serde_json::json;

use crate::args::FeasibilityArgs;

/// Runs the command.
pub fn run(args: &FeasibilityArgs) -> Result<()> {
    let settings = FeasibilitySettings {
        step: deg_to_rad(crawlgait_core::error::ensure_finite("--step", args.step)?),
        min_share: crawlgait_core::error::ensure_finite("--min-share", args.min_share)?,
        elbow_distance_m: args.elbow_distance,
    };
    super::validate_elbow_distance(args.elbow_distance)?;
    let model = crawl_model(args)?;
    let map = feasibility(&model, &settings).context("mapping the closed chain's feasibility")?;
    let text = if args.json {
        serde_json::to_string_pretty(&as_json(&model, &map))? + "\n"
    } else {
        as_text(&model, &map)
    };
    super::emit(&text, args.out.as_deref())
}

/// The robot with its profile; the distance is the scan's to choose (any positive one builds).
fn crawl_model(args: &FeasibilityArgs) -> Result<CrawlModel> {
    let robot = super::load_robot(&args.robot)?;
    let embedded = super::is_embedded_robot(&args.robot.robot);
    let profile = match (&args.profile, embedded) {
        (Some(spec), _) => {
            RobotProfile::load(spec).with_context(|| format!("loading profile {spec:?}"))?
        }
        (None, true) => RobotProfile::nao(),
        (None, false) => bail!(
            "--robot {:?} is a URDF file: give its profile with --profile PATH.toml (`crawlgait \
             profile --robot` drafts one)",
            args.robot.robot
        ),
    };
    let (model, _) = CrawlModel::new(robot, profile, ElbowDistance::Given(0.1))
        .with_context(|| format!("setting up robot {:?} for the crawl", args.robot.robot))?;
    Ok(model)
}

fn degrees(values: &[f64]) -> (f64, f64) {
    (
        rad_to_deg(values.first().copied().unwrap_or(f64::NAN)),
        rad_to_deg(values.last().copied().unwrap_or(f64::NAN)),
    )
}

fn as_text(model: &CrawlModel, map: &Feasibility) -> String {
    let mut out = String::new();
    let total: usize = map.axes.iter().map(|a| a.values.len()).product();
    let names = ["theta3 (knee)", "theta4 (hip)", "alpha (humerus)"];
    let _ = writeln!(
        out,
        "robot {} with profile {}",
        model.robot.name(),
        model.profile.name
    );
    let _ = writeln!(out, "scanned {total} poses per toe-to-elbow distance:");
    for (name, axis) in names.iter().zip(&map.axes) {
        let (lo, hi) = degrees(&axis.values);
        let _ = writeln!(
            out,
            "  {name:<16} {lo:8.2} .. {hi:8.2} deg ({} values)",
            axis.values.len()
        );
    }
    let _ = writeln!(
        out,
        "\n elbow_distance_m  feasible  beyond_limits  in_floor  unsolved"
    );
    for (i, s) in map.scans.iter().enumerate() {
        let mark = if Some(i) == map.best {
            "  <- most feasible"
        } else {
            ""
        };
        let _ = writeln!(
            out,
            " {:16.3}  {:8}  {:13}  {:8}  {:8}{mark}",
            s.elbow_distance_m, s.feasible, s.beyond_limits, s.in_floor, s.unsolved
        );
    }
    match (
        map.suggested_ranges(),
        map.suggested_flags(),
        map.suggestion,
    ) {
        (Some(ranges), Some(flags), Some((grid, share))) => {
            let _ = writeln!(
                out,
                "\nsuggested grid ({} poses, {:.1} % feasible):",
                grid.len(),
                100.0 * share
            );
            for (name, (lo, hi, _)) in names.iter().zip(ranges) {
                let _ = writeln!(
                    out,
                    "  {name:<16} {:8.2} .. {:8.2} deg",
                    rad_to_deg(lo),
                    rad_to_deg(hi)
                );
            }
            let _ = writeln!(out, "flags: {flags}");
        }
        _ => {
            let sum =
                |f: fn(&crawlgait_core::kinematics::feasibility::ElbowDistanceScan) -> usize| {
                    map.scans.iter().map(f).sum::<usize>()
                };
            let (limits, floor, unsolved) = (
                sum(|s| s.beyond_limits),
                sum(|s| s.in_floor),
                sum(|s| s.unsolved),
            );
            let why = if limits + floor + unsolved == 0 {
                "the planar chain never closes with its joints above the floor".to_string()
            } else {
                format!(
                    "of the poses whose planar chain closes, {limits} put a joint beyond its \
                     limits, {floor} put the body into the floor and {unsolved} have no \
                     full-body solution (the arms cannot lay the forearms flat at the elbow \
                     points, or the chain does not close with the arm's own humerus length)"
                )
            };
            let _ = writeln!(out, "\nno pose is feasible at any scanned distance: {why}");
            let _ = write!(out, "{}", reasons(map));
        }
    }
    out
}

/// Why the poses that close are not feasible, over every scanned distance: the joints beyond
/// their limits and the lowest bodies in the floor (five of each, most first, with their pose
/// counts), and the first pose without a full-body solution with its error.
pub fn reasons(map: &Feasibility) -> String {
    let mut out = String::new();
    let top = |list: &[(String, usize)]| {
        list.iter()
            .take(5)
            .map(|(name, n)| format!("{name} ({n})"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let causes = &map.causes;
    if !causes.joints_beyond_limits.is_empty() {
        let _ = writeln!(
            out,
            "  joints beyond their limits (poses): {}",
            top(&causes.joints_beyond_limits)
        );
    }
    if !causes.bodies_in_floor.is_empty() {
        let _ = writeln!(
            out,
            "  lowest body in the floor (poses within the limits): {}",
            top(&causes.bodies_in_floor)
        );
    }
    if let Some((p, d, message)) = &causes.first_unsolved {
        let _ = writeln!(
            out,
            "  the first unsolved pose (theta3 {:.1}, theta4 {:.1}, alpha {:.1} deg, d_e \
             {d:.3} m): {message}",
            rad_to_deg(p[0]),
            rad_to_deg(p[1]),
            rad_to_deg(p[2])
        );
    }
    out
}

fn as_json(model: &CrawlModel, map: &Feasibility) -> serde_json::Value {
    let axis = |i: usize| {
        let (lo, hi) = degrees(&map.axes[i].values);
        json!({"min_deg": lo, "max_deg": hi, "count": map.axes[i].values.len()})
    };
    json!({
        "robot": model.robot.name(),
        "profile": model.profile.name,
        "axes": {"theta3": axis(0), "theta4": axis(1), "alpha": axis(2)},
        "beyond_limits_by_joint": map.causes.joints_beyond_limits.iter().map(|(n, c)| json!({"joint": n, "poses": c})).collect::<Vec<_>>(),
        "in_floor_by_body": map.causes.bodies_in_floor.iter().map(|(n, c)| json!({"body": n, "poses": c})).collect::<Vec<_>>(),
        "scans": map.scans.iter().map(|s| json!({
            "elbow_distance_m": s.elbow_distance_m,
            "feasible": s.feasible,
            "beyond_limits": s.beyond_limits,
            "in_floor": s.in_floor,
            "unsolved": s.unsolved,
        })).collect::<Vec<_>>(),
        "suggestion": map.suggested_ranges().zip(map.suggestion).map(|(r, (grid, share))| json!({
            "elbow_distance_m": map.best.map(|i| map.scans[i].elbow_distance_m),
            "theta3_deg": {"min": rad_to_deg(r[0].0), "max": rad_to_deg(r[0].1), "step": rad_to_deg(r[0].2)},
            "theta4_deg": {"min": rad_to_deg(r[1].0), "max": rad_to_deg(r[1].1), "step": rad_to_deg(r[1].2)},
            "alpha_deg": {"min": rad_to_deg(r[2].0), "max": rad_to_deg(r[2].1), "step": rad_to_deg(r[2].2)},
            "poses": grid.len(),
            "feasible_share": share,
            "flags": map.suggested_flags(),
        })),
    })
}
