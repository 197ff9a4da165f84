//! `crawlgait pose`: one full-body closed-chain crawl pose from (theta3, theta4, alpha).

use std::fmt::Write;

use anyhow::{Context, Result};
use crawlgait_core::kinematics::closed_chain::CLOSED_CHAIN_POINT_NAMES;
use crawlgait_core::kinematics::crawl_model::{CrawlModel, wrap_angle};
use crawlgait_core::kinematics::crawl_pose::{ContactPoint, CrawlPose, closed_chain_pose};
use crawlgait_core::kinematics::profile::Palm;
use crawlgait_core::units::rad_to_deg;
use serde_json::{Value, json};

use super::LoadedCrawlModel;
use crate::args::PoseArgs;
use crate::svg::{SideView, side_view_svg};

/// World x of the toe centre (m): poses are drawn and reported with the toe at the origin.
const TOE_X: f64 = 0.0;

/// Runs the command.
pub fn run(args: &PoseArgs) -> Result<()> {
    let Some(angles) = args.angles() else {
        return super::pose_batch::run(args);
    };
    let parameters = super::pose_parameters(&angles)?;
    let loaded = super::load_crawl_model(&args.model)?;
    let pose = closed_chain_pose(
        &loaded.model,
        &mut loaded.model.workspace(),
        parameters,
        TOE_X,
    )
    .with_context(|| {
        let hint = super::unreachable_hint(&loaded.model, parameters);
        format!(
            "posing theta3 = {} deg, theta4 = {} deg, alpha = {} deg with d_e = {:.6} m{}",
            angles.theta3_deg,
            angles.theta4_deg,
            angles.alpha_deg,
            loaded.elbow_distance(),
            if hint.is_empty() {
                String::new()
            } else {
                format!(" ({hint})")
            }
        )
    })?;
    if let Some(path) = &args.svg {
        super::write_file(path, side_view_svg(&side_view(&loaded, &pose)).as_bytes())?;
    }
    let text = if args.output.json {
        serde_json::to_string_pretty(&pose_json(&loaded, &pose)?)? + "\n"
    } else {
        pose_text(&loaded, &pose)
    };
    super::emit(&text, args.output.out.as_deref())
}

/// `toe` or `forearm`.
fn contact_kind(model: &CrawlModel, contact: &ContactPoint) -> &'static str {
    if model
        .frames
        .toes
        .iter()
        .any(|side| side.contains(&contact.frame))
    {
        "toe"
    } else {
        "forearm"
    }
}

/// The URDF link whose frame `local` is given in.
fn link_name<'a>(model: &'a CrawlModel, contact: &ContactPoint) -> &'a str {
    &model.robot.frame(contact.frame).name
}

/// The moving body the contact is welded to.
fn body_name<'a>(model: &'a CrawlModel, contact: &ContactPoint) -> &'a str {
    &model.robot.bodies()[contact.body].name
}

fn xyz(p: &nalgebra::Point3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

fn pose_json(loaded: &LoadedCrawlModel, pose: &CrawlPose) -> Result<Value> {
    let mut value = json!({
        "robot": {
            "spec": loaded.robot_spec,
            "name": loaded.model.robot.name(),
            "source": loaded.model.robot.source(),
        },
        "profile": {"spec": loaded.profile_spec, "name": loaded.model.profile.name},
        "reachable_elbow_distance_m": loaded.reachable_elbow_distance.map(|(lo, hi)| [lo, hi]),
        "elbow_distance_choice": loaded.elbow_distance_choice_json(true)?,
    });
    if let (Value::Object(head), Value::Object(body)) =
        (&mut value, pose_fields(&loaded.model, pose))
    {
        head.extend(body);
    }
    Ok(value)
}

/// The pose's own fields (the elbow distance, planar chain, joints, base, contacts, heights,
/// limit violations) of `crawlgait pose --json`, also one line of `--batch`.
pub fn pose_fields(model: &CrawlModel, pose: &CrawlPose) -> Value {
    let robot = &model.robot;
    let joints: serde_json::Map<String, Value> = robot
        .joints()
        .iter()
        .zip(&pose.q)
        .map(|(j, q)| (j.name.clone(), json!(q)))
        .collect();
    let theta = pose.planar.theta;
    let mut planar = serde_json::Map::new();
    for (i, t) in theta.iter().enumerate() {
        planar.insert(format!("theta{}_rad", i + 1), json!(t));
    }
    planar.insert("alpha_rad".into(), json!(pose.parameters[2]));
    for (i, l) in model.geometry.lengths.iter().enumerate() {
        planar.insert(format!("l{}_m", i + 1), json!(l));
    }
    for (name, p) in CLOSED_CHAIN_POINT_NAMES.iter().zip(pose.planar.points) {
        planar.insert(format!("{name}_m"), json!([p[0] + TOE_X, p[1]]));
    }
    let contacts: Vec<Value> = pose
        .contacts
        .iter()
        .map(|c| {
            json!({
                "name": c.name,
                "kind": contact_kind(model, c),
                "link": link_name(model, c),
                "body": body_name(model, c),
                "local_m": xyz(&c.local),
                "world_m": xyz(&c.world),
            })
        })
        .collect();
    json!({
        "elbow_distance_m": model.chain.elbow_distance,
        "planar": planar,
        "joints": joints,
        "base": {
            "translation_m": pose.base.translation.vector.as_slice(),
            "rotation_row_major": (0..3)
                .map(|r| (0..3).map(|c| pose.base.rotation.matrix()[(r, c)]).collect::<Vec<_>>())
                .collect::<Vec<_>>(),
        },
        "contacts": contacts,
        "center_of_mass_m": xyz(&pose.center_of_mass),
        "hip_height_m": pose.hip_height,
        "highest_point_m": pose.highest_point,
        "lowest_point_m": pose.lowest_point,
        "lowest_body": robot_body_name(model, pose.lowest_body),
        "limit_violations": pose.limit_violations,
        "unlevel_wrists": unlevel_wrists(model, pose)
            .iter()
            .map(|w| json!({
                "joint": w.joint,
                "held_rad": w.held_rad,
                "level_rad": w.level_rad,
                "other_palm": w.other_palm_value(),
                "other_level_rad": w.other_level_rad,
                "other_within_limits": w.other_within_limits,
            }))
            .collect::<Vec<_>>(),
    })
}

fn pose_text(loaded: &LoadedCrawlModel, pose: &CrawlPose) -> String {
    let model = &loaded.model;
    let robot = &model.robot;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "closed-chain crawl pose of robot {} ({}) with profile {}",
        robot.name(),
        robot.source(),
        model.profile.name
    );
    let theta = pose.planar.theta.map(rad_to_deg);
    let _ = writeln!(
        s,
        "planar angles: theta1 {:.3} deg, theta2 {:.3} deg, theta3 {:.3} deg, theta4 {:.3} deg, \
         theta5 {:.3} deg; alpha {:.3} deg",
        theta[0],
        theta[1],
        theta[2],
        theta[3],
        theta[4],
        rad_to_deg(pose.parameters[2])
    );
    let note = loaded.elbow_distance_note();
    if note.is_empty() {
        let _ = writeln!(
            s,
            "elbow distance d_e: {:.6} m (given)",
            loaded.elbow_distance()
        );
    } else {
        let _ = writeln!(
            s,
            "elbow distance d_e: {:.6} m ({note})",
            loaded.elbow_distance()
        );
    }
    let _ = writeln!(s, "planar points (x, z) m:");
    for (name, p) in CLOSED_CHAIN_POINT_NAMES.iter().zip(pose.planar.points) {
        let _ = writeln!(s, "  {name:<9} ({:>9.6}, {:>9.6})", p[0] + TOE_X, p[1]);
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "{:<16} {:>10} {:>10}", "joint", "deg", "rad");
    for (j, q) in robot.joints().iter().zip(&pose.q) {
        let flag = if pose.limit_violations.contains(&j.name) {
            "  beyond limits"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "{:<16} {:>10.3} {:>10.6}{flag}",
            j.name,
            rad_to_deg(*q),
            q
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "{:<18} {:<8} {:<16} {:>30} {:>30}",
        "contact", "kind", "body", "in its frame (x, y, z) m", "world (x, y, z) m"
    );
    let triple = |p: &nalgebra::Point3<f64>| format!("({:.5}, {:.5}, {:.5})", p.x, p.y, p.z);
    for c in &pose.contacts {
        let _ = writeln!(
            s,
            "{:<18} {:<8} {:<16} {:>30} {:>30}",
            c.name,
            contact_kind(model, c),
            body_name(model, c),
            triple(&c.local),
            triple(&c.world)
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "centre of mass: {} m", triple(&pose.center_of_mass));
    let _ = writeln!(s, "hip height:     {:.6} m", pose.hip_height);
    let _ = writeln!(s, "highest point:  {:.6} m", pose.highest_point);
    let _ = writeln!(
        s,
        "lowest point:   {:.6} m ({})",
        pose.lowest_point,
        robot_body_name(model, pose.lowest_body)
    );
    if pose.limit_violations.is_empty() {
        let _ = writeln!(s, "limit violations: none");
    } else {
        let _ = writeln!(s, "limit violations: {}", pose.limit_violations.join(", "));
    }
    for w in unlevel_wrists(model, pose) {
        let _ = writeln!(
            s,
            "hand not level: {} held at {:.1} deg (its limits {:.1}..{:.1}); levelling the hand \
             {} needs {:.1} deg, {} {:.1} deg{}",
            w.joint,
            rad_to_deg(w.held_rad),
            rad_to_deg(w.limits_rad[0]),
            rad_to_deg(w.limits_rad[1]),
            w.palm(),
            rad_to_deg(w.level_rad),
            w.other_palm(),
            rad_to_deg(w.other_level_rad),
            if w.other_within_limits {
                format!(
                    ", within its limits: set `palm = \"{}\"` in the profile's [arm]",
                    w.other_palm_value()
                )
            } else {
                ", beyond them too".into()
            }
        );
    }
    s
}

/// A wrist held at its limit short of levelling its hand, for the pose's text and JSON.
struct UnlevelWrist {
    joint: String,
    held_rad: f64,
    limits_rad: [f64; 2],
    /// The profile's way up.
    palm: Palm,
    level_rad: f64,
    other_level_rad: f64,
    other_within_limits: bool,
}

impl UnlevelWrist {
    /// The profile's way up, in words.
    fn palm(&self) -> &'static str {
        match self.palm {
            Palm::Down => "palm down",
            Palm::Up => "palm up",
        }
    }

    /// The other way up, in words.
    fn other_palm(&self) -> &'static str {
        match self.palm {
            Palm::Down => "palm up",
            Palm::Up => "palm down",
        }
    }

    /// The other way up as the profile's `palm` value.
    fn other_palm_value(&self) -> &'static str {
        match self.palm {
            Palm::Down => "up",
            Palm::Up => "down",
        }
    }
}

fn unlevel_wrists(model: &CrawlModel, pose: &CrawlPose) -> Vec<UnlevelWrist> {
    pose.unlevel_wrists
        .iter()
        .map(|&(j, level)| {
            let l = model.robot.joints()[j].limits;
            let other = wrap_angle(level + std::f64::consts::PI);
            UnlevelWrist {
                joint: model.robot.joints()[j].name.clone(),
                held_rad: pose.q[j],
                limits_rad: [l.lower, l.upper],
                palm: model.profile.arm.palm,
                level_rad: level,
                other_level_rad: other,
                other_within_limits: l.lower <= other && other <= l.upper,
            }
        })
        .collect()
}

fn side_view(loaded: &LoadedCrawlModel, pose: &CrawlPose) -> SideView {
    let model = &loaded.model;
    let points = pose.planar.points.map(|p| [p[0] + TOE_X, p[1]]);
    // The forearm runs from the elbow to the last forearm contact of the left arm, on its axis.
    let radius = model.geometry.elbow_height;
    let forearm_end = model.frames.forearms[0]
        .last()
        .and_then(|&f| pose.contacts.iter().find(|c| c.frame == f))
        .map_or(points[5], |c| [c.world.x, c.world.z + radius]);
    SideView {
        title: format!(
            "{} crawl pose (profile {})",
            model.robot.name(),
            model.profile.name
        ),
        points,
        forearm_end,
        contacts: pose
            .contacts
            .iter()
            .map(|c| [c.world.x, c.world.z])
            .collect(),
        center_of_mass: [pose.center_of_mass.x, pose.center_of_mass.z],
        highest_point: Some(pose.highest_point),
        theta: pose.planar.theta,
        alpha: pose.parameters[2],
        elbow_distance: loaded.elbow_distance(),
    }
}

/// The name of model body `b`.
fn robot_body_name(model: &CrawlModel, b: usize) -> &str {
    model
        .robot
        .bodies()
        .get(b)
        .map_or("", |body| body.name.as_str())
}
