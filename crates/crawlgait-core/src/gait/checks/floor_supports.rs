//! Every body point touching the floor in a pose: the supports of the fallback torque model,
//! for frames whose planned contacts cannot carry the robot.
//!
//! A collision shape touches where its lowest points are within `height_m` of the floor: a
//! box's corners, a sphere's lowest point, a cylinder's lowest rim point at each end (both ends
//! when it lies on the floor, so a forearm or shin lying flat is a line of support). The points
//! are taken where they are (at most `height_m` up), each with the floor's normal.

use nalgebra::{Point3, Unit, Vector3};

use crate::model::{RobotModel, Shape, Workspace};
use crate::statics::quasi_static::Contact;

/// Appends to `out` the collision shapes' points within `height_m` of the floor (z = 0), after
/// forward kinematics, each named by its link and which point it is.
pub fn floor_points(
    robot: &RobotModel,
    workspace: &Workspace,
    height_m: f64,
    out: &mut Vec<Contact>,
) {
    let up = Unit::new_unchecked(Vector3::z());
    let mut push = |body: usize, point: Point3<f64>, name: String| {
        if point.z <= height_m {
            out.push(Contact {
                name,
                body,
                point,
                normal: up,
            });
        }
    };
    for c in robot.collisions() {
        let placement = workspace.body_placements[c.body] * c.placement;
        let centre = Point3::from(placement.translation.vector);
        let rotation = placement.rotation.matrix();
        match c.shape {
            Shape::Box { half_extents } => {
                for k in 0..8 {
                    let sign = |bit: usize| if k & (1 << bit) == 0 { -1.0 } else { 1.0 };
                    let local = Vector3::new(
                        sign(0) * half_extents[0],
                        sign(1) * half_extents[1],
                        sign(2) * half_extents[2],
                    );
                    push(
                        c.body,
                        centre + rotation * local,
                        format!("{} corner {k}", c.link),
                    );
                }
            }
            Shape::Sphere { radius } => {
                push(c.body, centre - radius * Vector3::z(), c.link.clone());
            }
            Shape::Cylinder { radius, length } => {
                let axis = rotation.column(2).into_owned();
                // Straight down within the end disc's plane.
                let down = -Vector3::z() + axis.z * axis;
                let rim: Vec<Vector3<f64>> = match down.try_normalize(1e-9) {
                    Some(d) => vec![radius * d],
                    // Standing upright: the lower disc's rim, four points.
                    None => {
                        let x = rotation.column(0).into_owned();
                        let y = rotation.column(1).into_owned();
                        vec![radius * x, -radius * x, radius * y, -radius * y]
                    }
                };
                for (end, side) in [(0.5, "top"), (-0.5, "bottom")] {
                    let disc = centre + end * length * axis;
                    for (k, r) in rim.iter().enumerate() {
                        push(c.body, disc + r, format!("{} {side} rim {k}", c.link));
                    }
                }
            }
        }
    }
}
