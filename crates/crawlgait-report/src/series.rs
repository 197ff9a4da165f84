//! Per-frame series of a crawl cycle, for the plots: joint positions and speeds, quasi-static
//! motor torques on the frame's contacts, the static stability margin and the torso's planar
//! placement.
//!
//! The torques and the margin are those the frame checks of `crawlgait_core::gait::checks`
//! compare with their limits, computed the same way (the contact points, their convex hull, the
//! quasi-static solve with the robot's default statics settings); the checks keep only the
//! extremes and the failures, the plots need every frame.

use crawlgait_core::gait::checks::{convex_hull, joint_velocity, signed_distance_to_hull};
use crawlgait_core::gait::frames::MotionFrame;
use crawlgait_core::kinematics::center_of_mass::center_of_mass;
use crawlgait_core::kinematics::forward::{forward_kinematics, frame_placement};
use crawlgait_core::model::{RobotModel, Workspace};
use crawlgait_core::statics::quasi_static::{
    Contact, StaticsScratch, StaticsSettings, StaticsSolution, StaticsStatus,
    solve_quasi_static_into,
};
use nalgebra::{IsometryMatrix3, Point3, Unit, Vector3};

use crate::Result;

/// The series of one motion, one entry per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSeries {
    /// Frame times (s).
    pub times_s: Vec<f64>,
    /// Joint positions (rad), `[frame][joint]`, model order.
    pub positions_rad: Vec<Vec<f64>>,
    /// Joint speeds by finite differences (rad/s), `[frame][joint]`.
    pub velocities_rad_s: Vec<Vec<f64>>,
    /// Quasi-static motor torques (N m), `[frame][joint]`; `None` where no contact force
    /// distribution exists (or the frame has no contacts).
    pub torques_nm: Vec<Option<Vec<f64>>>,
    /// Signed distance of the centre of mass, projected on the floor, to the support polygon
    /// (m, positive inside); `None` without contacts.
    pub stability_margin_m: Vec<Option<f64>>,
    /// The root body's planar placement: x (m), y (m), heading ([`heading_rad`], rad).
    pub torso_xy_heading: Vec<[f64; 3]>,
}

/// The heading (rad) of a root placement: the direction of its z axis on the floor, from +x
/// toward +y (the simulator's definition; on a prone humanoid the torso's z axis points where
/// the head does, while its x axis points at the floor and its projection flips).
pub fn heading_rad(placement: &IsometryMatrix3<f64>) -> f64 {
    let r = placement.rotation.matrix();
    r[(1, 2)].atan2(r[(0, 2)])
}

/// The contact points of a frame on the floor, world coordinates (m).
pub fn contact_points(
    robot: &RobotModel,
    workspace: &Workspace,
    frame: &MotionFrame,
) -> Vec<Point3<f64>> {
    frame
        .contacts
        .iter()
        .map(|c| {
            let placement = frame_placement(robot, workspace, c.frame);
            Point3::from(placement.translation.vector - c.radius_m * Vector3::z())
        })
        .collect()
}

/// Computes the series of `frames` on `robot`.
pub fn frame_series(robot: &RobotModel, frames: &[MotionFrame]) -> Result<FrameSeries> {
    let statics = StaticsSettings::new(robot);
    let mut workspace = Workspace::new(robot);
    let mut scratch = StaticsScratch::new(robot, 0);
    let mut solution = StaticsSolution::empty(robot, 0);
    let nq = robot.nq();
    let mut out = FrameSeries {
        times_s: Vec::with_capacity(frames.len()),
        positions_rad: Vec::with_capacity(frames.len()),
        velocities_rad_s: Vec::with_capacity(frames.len()),
        torques_nm: Vec::with_capacity(frames.len()),
        stability_margin_m: Vec::with_capacity(frames.len()),
        torso_xy_heading: Vec::with_capacity(frames.len()),
    };
    let up = Unit::new_unchecked(Vector3::z());
    for (i, frame) in frames.iter().enumerate() {
        robot.check_configuration(&frame.q)?;
        out.times_s.push(frame.time_s);
        out.positions_rad.push(frame.q.clone());
        out.velocities_rad_s
            .push((0..nq).map(|j| joint_velocity(frames, i, j)).collect());
        let t = frame.base.translation.vector;
        out.torso_xy_heading
            .push([t.x, t.y, heading_rad(&frame.base)]);

        forward_kinematics(robot, &mut workspace, &frame.base, &frame.q);
        let com = center_of_mass(robot, &mut workspace);
        let points = contact_points(robot, &workspace, frame);
        if points.is_empty() {
            out.stability_margin_m.push(None);
            out.torques_nm.push(None);
            continue;
        }
        let floor: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
        out.stability_margin_m.push(Some(signed_distance_to_hull(
            [com.x, com.y],
            &convex_hull(&floor),
        )));
        let contacts: Vec<Contact> = points
            .iter()
            .zip(&frame.contacts)
            .map(|(point, active)| Contact {
                name: String::new(),
                body: robot.frame(active.frame).body,
                point: *point,
                normal: up,
            })
            .collect();
        solve_quasi_static_into(
            robot,
            &workspace,
            &contacts,
            &statics,
            &mut scratch,
            &mut solution,
        )?;
        out.torques_nm.push(
            (solution.status == StaticsStatus::Optimal).then(|| solution.joint_torques_nm.clone()),
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Translation3, Vector3};

    #[test]
    fn the_heading_of_a_prone_root_is_where_its_head_points() {
        // Prone: the torso's z axis (the head) along +x, its x axis (the chest) at the floor;
        // then turned 30 degrees to the left.
        let prone = Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
        let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), 30f64.to_radians());
        let placement =
            IsometryMatrix3::from_parts(Translation3::new(0.3, 0.1, 0.05), turn * prone);
        assert!(
            (placement.rotation.matrix()[(2, 0)] + 1.0).abs() < 1e-12,
            "chest down"
        );
        assert!((heading_rad(&placement) - 30f64.to_radians()).abs() < 1e-12);
    }
}
