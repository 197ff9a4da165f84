//! The data of the crawl animation: for every frame of one cycle, the outline of each collision
//! shape of the robot seen from the side (x-z, from the robot's right) and from above (x-y),
//! the contact points, the centre of mass and the support polygon. The page's script plays the
//! cycle several times, shifting each further cycle by the forward distance, as
//! `Cycle::repeat` does.
//!
//! Outlines are convex polygons: the projection of a box's corners, of a cylinder's two end
//! circles (16 points each) or of a sphere's great circle, hulled. Lengths are written as
//! integers of [`UNIT_M`] to keep the page small.

use std::fmt::Write;

use crawlgait_core::gait::checks::convex_hull;
use crawlgait_core::gait::cycle::Cycle;
use crawlgait_core::kinematics::center_of_mass::center_of_mass;
use crawlgait_core::kinematics::forward::forward_kinematics;
use crawlgait_core::model::robot::Shape;
use crawlgait_core::model::{RobotModel, Workspace};
use nalgebra::{IsometryMatrix3, Point3};

use crate::Result;
use crate::series::contact_points;

/// The length unit of the animation data (m): a tenth of a millimetre.
pub const UNIT_M: f64 = 1e-4;

const CIRCLE_POINTS: usize = 16;

/// Which side of the body a link is on, from its name's first letter (`L`/`R`, the Nao's and
/// most URDFs' convention); the side view draws the far (left) side first.
fn side_rank(link: &str) -> u8 {
    match link.chars().next() {
        Some('L') | Some('l') => 0,
        Some('R') | Some('r') => 2,
        _ => 1,
    }
}

/// Points on the surface of `shape` placed at `placement` whose projections hull its outline
/// in any axis-aligned view.
pub fn outline_points(shape: Shape, placement: &IsometryMatrix3<f64>) -> Vec<Point3<f64>> {
    let circle = |radius: f64, z: f64| -> Vec<Point3<f64>> {
        (0..CIRCLE_POINTS)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / CIRCLE_POINTS as f64;
                Point3::new(radius * a.cos(), radius * a.sin(), z)
            })
            .collect()
    };
    let local: Vec<Point3<f64>> = match shape {
        Shape::Box {
            half_extents: [x, y, z],
        } => (0..8)
            .map(|k| {
                let s = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
                Point3::new(s(1) * x, s(2) * y, s(4) * z)
            })
            .collect(),
        Shape::Cylinder { radius, length } => {
            let mut points = circle(radius, -length / 2.0);
            points.extend(circle(radius, length / 2.0));
            points
        }
        Shape::Sphere { radius } => {
            // A sphere's outline is a circle in every view, whatever its rotation.
            let c = placement.translation.vector;
            return (0..CIRCLE_POINTS)
                .flat_map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / CIRCLE_POINTS as f64;
                    let (s, co) = (radius * a.sin(), radius * a.cos());
                    [
                        Point3::new(c.x + co, c.y + s, c.z),
                        Point3::new(c.x + co, c.y, c.z + s),
                    ]
                })
                .collect();
        }
    };
    local.iter().map(|p| placement * p).collect()
}

fn units(x: f64) -> i64 {
    (x / UNIT_M).round() as i64
}

fn write_polygon(out: &mut String, hull: &[[f64; 2]]) {
    out.push('[');
    for (k, p) in hull.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        let _ = write!(out, "{},{}", units(p[0]), units(p[1]));
    }
    out.push(']');
}

fn write_list<T>(out: &mut String, items: &[T], mut each: impl FnMut(&mut String, &T)) {
    out.push('[');
    for (k, item) in items.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        each(out, item);
    }
    out.push(']');
}

/// The animation data of `cycle` (one cycle) as JSON, to be played `cycles` times.
pub fn animation_json(robot: &RobotModel, cycle: &Cycle, cycles: usize) -> Result<String> {
    let mut order: Vec<usize> = (0..robot.collisions().len()).collect();
    order.sort_by_key(|&k| side_rank(&robot.collisions()[k].link));
    let mut segments: Vec<&str> = Vec::new();
    let mut workspace = Workspace::new(robot);
    let mut out = String::new();
    let _ = write!(
        out,
        "{{\"unit_m\":{UNIT_M},\"cycle_s\":{},\"forward_m\":{},\"cycles\":{cycles},\"robot\":{},",
        cycle.duration_s,
        cycle.forward_distance_m,
        serde_json::to_string(robot.name()).unwrap_or_default()
    );
    out.push_str("\"sides\":");
    write_list(&mut out, &order, |o, &k| {
        let _ = write!(o, "{}", side_rank(&robot.collisions()[k].link));
    });
    out.push_str(",\"frames\":[");
    for (i, frame) in cycle.frames.iter().enumerate() {
        robot.check_configuration(&frame.q)?;
        forward_kinematics(robot, &mut workspace, &frame.base, &frame.q);
        let com = center_of_mass(robot, &mut workspace);
        let segment = match segments.iter().position(|s| *s == frame.segment) {
            Some(k) => k,
            None => {
                segments.push(&frame.segment);
                segments.len() - 1
            }
        };
        if i > 0 {
            out.push(',');
        }
        let _ = write!(out, "{{\"t\":{:.4},\"s\":{segment},\"side\":", frame.time_s);
        let mut side = Vec::with_capacity(order.len());
        let mut top = Vec::with_capacity(order.len());
        for &k in &order {
            let c = &robot.collisions()[k];
            let placement = workspace.body_placements[c.body] * c.placement;
            let points = outline_points(c.shape, &placement);
            side.push(convex_hull(
                &points.iter().map(|p| [p.x, p.z]).collect::<Vec<_>>(),
            ));
            top.push(convex_hull(
                &points.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
            ));
        }
        write_list(&mut out, &side, |o, h| write_polygon(o, h));
        out.push_str(",\"top\":");
        write_list(&mut out, &top, |o, h| write_polygon(o, h));
        let contacts = contact_points(robot, &workspace, frame);
        out.push_str(",\"contacts\":");
        write_list(&mut out, &contacts, |o, p| {
            let _ = write!(o, "[{},{},{}]", units(p.x), units(p.y), units(p.z));
        });
        let support = convex_hull(&contacts.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>());
        out.push_str(",\"support\":");
        write_polygon(&mut out, &support);
        let _ = write!(
            out,
            ",\"com\":[{},{},{}]}}",
            units(com.x),
            units(com.y),
            units(com.z)
        );
    }
    out.push_str("],\"segments\":");
    out.push_str(&serde_json::to_string(&segments).unwrap_or_default());
    out.push('}');
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Translation3, Vector3};

    #[test]
    fn a_rotated_box_outline_spans_its_rotated_extent() {
        // A 0.2 x 0.1 x 0.05 m box turned 90 degrees about z: from above it spans 0.1 in x and
        // 0.2 in y.
        let placement = IsometryMatrix3::from_parts(
            Translation3::new(1.0, 2.0, 0.5),
            Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        let points = outline_points(
            Shape::Box {
                half_extents: [0.1, 0.05, 0.025],
            },
            &placement,
        );
        let span = |f: fn(&Point3<f64>) -> f64| {
            let (lo, hi) = points
                .iter()
                .map(f)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
            hi - lo
        };
        assert!((span(|p| p.x) - 0.1).abs() < 1e-12);
        assert!((span(|p| p.y) - 0.2).abs() < 1e-12);
        assert!((span(|p| p.z) - 0.05).abs() < 1e-12);
    }

    #[test]
    fn a_sphere_outline_is_its_circle_in_both_views() {
        let placement = IsometryMatrix3::translation(0.3, -0.1, 0.2);
        let points = outline_points(Shape::Sphere { radius: 0.04 }, &placement);
        for p in &points {
            let d = (p - Point3::new(0.3, -0.1, 0.2)).norm();
            assert!((d - 0.04).abs() < 1e-12, "{p}");
        }
        let side = convex_hull(&points.iter().map(|p| [p.x, p.z]).collect::<Vec<_>>());
        assert!(side.len() >= CIRCLE_POINTS / 2, "{side:?}");
    }
}
