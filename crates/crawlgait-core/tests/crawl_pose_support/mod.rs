//! Helpers shared by the crawl-pose integration tests (`crawl_pose*.rs`): the Table 1 grid, the
//! embedded Nao and the contact assertions.
#![allow(dead_code)] // each test file uses a different subset

use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::crawl_pose::CrawlPose;
use crawlgait_core::kinematics::forward::frame_placement;
use crawlgait_core::model::{RobotModel, Workspace};
use crawlgait_core::units::{deg_to_rad, rad_to_deg};
use nalgebra::Point3;

/// Contact points on the floor (m).
pub const CONTACT_TOLERANCE: f64 = 1e-6;
/// Forearm direction against +x (degrees).
pub const FOREARM_ANGLE_TOLERANCE_DEG: f64 = 0.1;
/// Mirror symmetry of joints (rad) and frames (m, and rotation matrix entries).
pub const MIRROR_TOLERANCE: f64 = 1e-9;
/// Elbow spacing (m).
pub const SPACING_TOLERANCE: f64 = 1e-9;
/// Planar chain closure (m).
pub const CLOSURE_TOLERANCE: f64 = 1e-12;
/// Agreement of the 3-D joint origins with the planar points (m).
pub const PLANAR_TOLERANCE: f64 = 1e-9;

/// Toe position along x used throughout (m): not zero, so that offsets are exercised.
pub const TOE_X: f64 = 0.3;

/// The seed's Table 1 grid in degrees: theta3 -5..45, theta4 15..-30, alpha -30..-90, step
/// `2.5 * stride` (stride 1: 21 x 19 x 25 = 9,975 poses).
pub fn table1_grid(stride: usize) -> Vec<[f64; 3]> {
    let mut grid = Vec::new();
    for i in (0..=20).step_by(stride) {
        for j in (0..=18).step_by(stride) {
            for k in (0..=24).step_by(stride) {
                grid.push([
                    -5.0 + 2.5 * i as f64,
                    15.0 - 2.5 * j as f64,
                    -30.0 - 2.5 * k as f64,
                ]);
            }
        }
    }
    grid
}

pub fn radians(degrees: [f64; 3]) -> [f64; 3] {
    degrees.map(deg_to_rad)
}

pub fn nao_model() -> CrawlModel {
    CrawlModel::nao()
        .expect("the embedded Nao sets up for the crawl")
        .0
}

pub fn frame_position(robot: &RobotModel, ws: &Workspace, name: &str) -> Point3<f64> {
    let id = robot.frame_id(name).expect("frame exists");
    Point3::from(frame_placement(robot, ws, id).translation.vector)
}

pub fn joint_value(model: &CrawlModel, pose: &CrawlPose, name: &str) -> f64 {
    pose.q[model.robot.joint_id(name).expect("joint exists")]
}

/// Angle (degrees) between the elbow-to-wrist direction of each forearm and +x.
pub fn forearm_angles_deg(model: &CrawlModel, ws: &Workspace) -> [f64; 2] {
    let forearms = &model.profile.contacts.forearms;
    [&forearms.left, &forearms.right].map(|frames| {
        let elbow = frame_position(&model.robot, ws, &frames[0]);
        let wrist = frame_position(&model.robot, ws, &frames[1]);
        let direction = (wrist - elbow).normalize();
        rad_to_deg(direction.x.clamp(-1.0, 1.0).acos())
    })
}

/// y distance between the two elbow contact frames (m).
pub fn elbow_spacing(model: &CrawlModel, ws: &Workspace) -> f64 {
    let forearms = &model.profile.contacts.forearms;
    frame_position(&model.robot, ws, &forearms.left[0]).y
        - frame_position(&model.robot, ws, &forearms.right[0]).y
}

/// Asserts the floor contacts of a closed-chain pose: every contact point and both toe centres
/// at z = 0, both forearms along +x, the elbows at the profile's spacing.
pub fn assert_contacts(model: &CrawlModel, ws: &Workspace, pose: &CrawlPose, label: &str) {
    let c = &model.profile.contacts;
    let expected =
        c.toes.left.len() + c.toes.right.len() + c.forearms.left.len() + c.forearms.right.len();
    assert_eq!(pose.contacts.len(), expected, "{label}: contact count");
    for contact in &pose.contacts {
        assert!(
            contact.world.z.abs() < CONTACT_TOLERANCE,
            "{label}: contact {} at z = {:e} m",
            contact.name,
            contact.world.z
        );
    }
    for name in [&c.toe_center.left, &c.toe_center.right] {
        let z = frame_position(&model.robot, ws, name).z;
        assert!(
            z.abs() < CONTACT_TOLERANCE,
            "{label}: toe centre {name} at z = {z:e} m"
        );
    }
    for (side, angle) in forearm_angles_deg(model, ws).into_iter().enumerate() {
        assert!(
            angle < FOREARM_ANGLE_TOLERANCE_DEG,
            "{label}: forearm {side} at {angle} deg from +x"
        );
    }
    let spacing = elbow_spacing(model, ws);
    assert!(
        (spacing - model.profile.arm.forearm_spacing_m).abs() < SPACING_TOLERANCE,
        "{label}: elbow spacing {spacing} m, profile {} m",
        model.profile.arm.forearm_spacing_m
    );
    let closure = model.chain.closure_error(&pose.planar);
    assert!(
        closure < CLOSURE_TOLERANCE,
        "{label}: closure error {closure:e} m"
    );
}
