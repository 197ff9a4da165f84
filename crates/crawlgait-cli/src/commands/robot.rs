//! `crawlgait robot`: what the model is.

use std::fmt::Write;

use anyhow::Result;
use crawlgait_core::kinematics::center_of_mass::center_of_mass;
use crawlgait_core::kinematics::crawl_pose::shape_half_extent;
use crawlgait_core::kinematics::forward::frame_placement;
use crawlgait_core::model::{Collision, JointKind, RobotModel, Shape, Workspace};
use serde_json::json;

use crate::args::RobotArgs;

/// Runs the command.
pub fn run(args: &RobotArgs) -> Result<()> {
    let model = super::load_robot(&args.robot)?;
    let text = if args.json {
        serde_json::to_string_pretty(&describe_json(&model))? + "\n"
    } else {
        describe_text(&model)
    };
    super::emit(&text, args.out.as_deref())
}

fn kind_name(kind: JointKind) -> &'static str {
    match kind {
        JointKind::Revolute => "revolute",
        JointKind::Continuous => "continuous",
        JointKind::Prismatic => "prismatic",
    }
}

/// Forward kinematics of the zero pose with the root at the origin.
fn zero_pose(model: &RobotModel) -> (Workspace, nalgebra::Point3<f64>) {
    let mut ws = crawlgait_core::kinematics::forward::zero_pose(model);
    let com = center_of_mass(model, &mut ws);
    (ws, com)
}

fn finite_or_null(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}

/// A collision shape's kind and its sizes (m): a box's full edge lengths, a sphere's radius, a
/// cylinder's radius and length.
fn shape_sizes(shape: Shape) -> (&'static str, Vec<f64>) {
    match shape {
        Shape::Box { half_extents } => ("box", half_extents.iter().map(|h| 2.0 * h).collect()),
        Shape::Sphere { radius } => ("sphere", vec![radius]),
        Shape::Cylinder { radius, length } => ("cylinder", vec![radius, length]),
    }
}

/// The shape's centre in its body's frame and its bounding box in the zero pose (root at the
/// origin): `(centre_in_body, [min, max])` (m).
fn shape_extent(ws: &Workspace, c: &Collision) -> ([f64; 3], [[f64; 3]; 2]) {
    let local = c.placement.translation.vector;
    let placement = ws.body_placements[c.body] * c.placement;
    let centre = placement.translation.vector;
    let mut bounds = [[0.0; 3]; 2];
    for axis in 0..3 {
        let half = shape_half_extent(c.shape, placement.rotation.matrix(), axis);
        bounds[0][axis] = centre[axis] - half;
        bounds[1][axis] = centre[axis] + half;
    }
    ([local.x, local.y, local.z], bounds)
}

fn describe_json(model: &RobotModel) -> serde_json::Value {
    let (ws, com) = zero_pose(model);
    let joints: Vec<_> = model
        .joints()
        .iter()
        .map(|j| {
            json!({
                "name": j.name,
                "type": kind_name(j.kind),
                "lower_rad": finite_or_null(j.limits.lower),
                "upper_rad": finite_or_null(j.limits.upper),
                "effort_nm": j.limits.effort,
                "velocity_rad_s": j.limits.velocity,
                "mimic": j.mimic.map(|m| json!({
                    "leader": model.joints()[m.leader].name,
                    "multiplier": m.multiplier,
                    "offset_rad": m.offset,
                })),
            })
        })
        .collect();
    let frames: Vec<_> = model
        .frames()
        .iter()
        .enumerate()
        .map(|(id, f)| {
            let p = frame_placement(model, &ws, id).translation.vector;
            json!({"name": f.name, "body": model.bodies()[f.body].name, "zero_pose_position_m": [p.x, p.y, p.z]})
        })
        .collect();
    let collisions: Vec<_> = model
        .collisions()
        .iter()
        .map(|c| {
            let (kind, sizes) = shape_sizes(c.shape);
            let (centre, [min, max]) = shape_extent(&ws, c);
            json!({
                "link": c.link,
                "body": model.bodies()[c.body].name,
                "shape": kind,
                "sizes_m": sizes,
                "centre_in_body_m": centre,
                "zero_pose_min_m": min,
                "zero_pose_max_m": max,
            })
        })
        .collect();
    json!({
        "name": model.name(),
        "source": model.source(),
        "degrees_of_freedom": model.degrees_of_freedom(),
        "configuration_size": model.nq(),
        "total_mass_kg": model.total_mass(),
        "zero_pose_center_of_mass_m": [com.x, com.y, com.z],
        "zero_pose_frame": model.bodies()[0].name,
        "joints": joints,
        "frames": frames,
        "collisions": collisions,
    })
}

fn describe_text(model: &RobotModel) -> String {
    let (ws, com) = zero_pose(model);
    let mut s = String::new();
    let _ = writeln!(s, "robot {} ({})", model.name(), model.source());
    let _ = writeln!(
        s,
        "degrees of freedom: {} ({} joints, mimic joints follow their leader)",
        model.degrees_of_freedom(),
        model.nq()
    );
    let _ = writeln!(s, "total mass: {:.4} kg", model.total_mass());
    let _ = writeln!(
        s,
        "centre of mass in the zero pose, in the {} frame: ({:.5}, {:.5}, {:.5}) m",
        model.bodies()[0].name,
        com.x,
        com.y,
        com.z
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "{:<16} {:<10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>14}  mimic",
        "joint",
        "type",
        "lower_deg",
        "upper_deg",
        "lower_rad",
        "upper_rad",
        "effort_nm",
        "velocity_rad_s"
    );
    for j in model.joints() {
        let mimic = j
            .mimic
            .map(|m| format!("= {} x {}", m.multiplier, model.joints()[m.leader].name))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "{:<16} {:<10} {:>10.2} {:>10.2} {:>10.5} {:>10.5} {:>10.4} {:>14.4}  {}",
            j.name,
            kind_name(j.kind),
            j.limits.lower.to_degrees(),
            j.limits.upper.to_degrees(),
            j.limits.lower,
            j.limits.upper,
            j.limits.effort,
            j.limits.velocity,
            mimic
        );
    }
    let _ = writeln!(s);
    let names: Vec<&str> = model.frames().iter().map(|f| f.name.as_str()).collect();
    let _ = writeln!(s, "{} frames: {}", names.len(), names.join(", "));
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "{} collision shapes (sizes: a box's edges, a sphere's radius, a cylinder's radius and \
         length; the centre in the body's frame; the bounding box in the zero pose, in the {} \
         frame; all m):",
        model.collisions().len(),
        model.bodies()[0].name
    );
    let _ = writeln!(
        s,
        "{:<22} {:<9} {:<26} {:<29} {:<29} {:<29}",
        "body", "shape", "sizes_m", "centre_in_body_m", "zero_pose_min_m", "zero_pose_max_m"
    );
    let triple = |v: [f64; 3]| format!("{:>8.4} {:>8.4} {:>8.4}", v[0], v[1], v[2]);
    for c in model.collisions() {
        let (kind, sizes) = shape_sizes(c.shape);
        let (centre, [min, max]) = shape_extent(&ws, c);
        let sizes: Vec<String> = sizes.iter().map(|x| format!("{x:.4}")).collect();
        let _ = writeln!(
            s,
            "{:<22} {:<9} {:<26} {:<29} {:<29} {:<29}",
            model.bodies()[c.body].name,
            kind,
            sizes.join(" "),
            triple(centre),
            triple(min),
            triple(max)
        );
    }
    s
}
