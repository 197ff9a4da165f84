//! What the simulation measures, from the engine's state: the root's heading, roll and pitch,
//! the body's height range, the contact points' positions.

use crawlgait_core::kinematics::crawl_pose::collision_height_range;
use crawlgait_core::model::{RobotModel, Workspace};
use nalgebra::IsometryMatrix3;
use serde::Serialize;

/// The lowest collision-shape point (m) after forward kinematics in `ws`.
pub fn lowest_point(model: &RobotModel, ws: &Workspace) -> f64 {
    collision_height_range(model, ws).0
}

/// The root's attitude for a robot lying face down with its head along +x: the URDF root's z
/// axis (up when standing) points along the direction of travel, its x axis (forward when
/// standing) toward the floor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Attitude {
    /// Heading (rad): the direction of the root's z axis on the floor, from +x toward +y.
    pub heading_rad: f64,
    /// Pitch (rad): the elevation of the root's z axis above the floor (head up positive).
    pub pitch_rad: f64,
    /// Roll (rad): the elevation of the root's y axis (its left) above the floor; 0 when the
    /// shoulders are level, +-pi/2 when lying on a side.
    pub roll_rad: f64,
    /// Whether the root's x axis points up: the robot lies on its back.
    pub on_its_back: bool,
}

impl Attitude {
    /// The attitude of a root placement.
    pub fn of(root: &IsometryMatrix3<f64>) -> Attitude {
        let r = root.rotation.matrix();
        let (x, y, z) = (r.column(0), r.column(1), r.column(2));
        Attitude {
            heading_rad: z.y.atan2(z.x),
            pitch_rad: z.z.clamp(-1.0, 1.0).asin(),
            roll_rad: y.z.clamp(-1.0, 1.0).asin(),
            on_its_back: x.z > 0.5,
        }
    }
}

/// Wraps an angle difference into (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = a.rem_euclid(two_pi);
    if w > std::f64::consts::PI {
        w - two_pi
    } else {
        w
    }
}
