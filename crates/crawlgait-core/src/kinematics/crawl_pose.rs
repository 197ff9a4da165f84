//! Full-body crawl poses: planar angles -> every joint of the robot, placed in the world.
//!
//! World frame: the floor is z = 0, x is the direction of travel, y the robot's left. In the
//! closed-chain phase the toe points and the forearm contacts (the lowest points of the forearms)
//! are on the floor, the forearms lie flat along +x, and the elbows are `d_f` apart.

use nalgebra::{IsometryMatrix3, Point3, Vector3};

use super::center_of_mass::center_of_mass;
use super::closed_chain::ClosedChainPose;
use super::crawl_model::{CrawlModel, wrap_angle};
use super::forward::{forward_kinematics, forward_kinematics_of, frame_placement};
use super::profile::{ArmMethod, Palm};
use crate::model::{RobotModel, Shape, Workspace};
use crate::{Error, Result};

/// A point of the robot touching the floor.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactPoint {
    /// Contact name (the frame name).
    pub name: String,
    /// The frame (URDF link) it is attached to.
    pub frame: usize,
    /// The body it moves with.
    pub body: usize,
    /// Position in the frame's link frame (m).
    pub local: Point3<f64>,
    /// Position in the world (m).
    pub world: Point3<f64>,
}

/// A full-body closed-chain crawl pose.
#[derive(Debug, Clone)]
pub struct CrawlPose {
    /// (theta3, theta4, alpha) it was made from (rad).
    pub parameters: [f64; 3],
    /// The planar closed-chain solution.
    pub planar: ClosedChainPose,
    /// Every joint (rad), in model order.
    pub q: Vec<f64>,
    /// The root body's placement in the world.
    pub base: IsometryMatrix3<f64>,
    /// Toe and forearm contacts.
    pub contacts: Vec<ContactPoint>,
    /// Whole-body centre of mass (m, world).
    pub center_of_mass: Point3<f64>,
    /// Height of the hip joints above the floor (m).
    pub hip_height: f64,
    /// Highest point of the collision shapes (m): the profile height.
    pub highest_point: f64,
    /// Lowest point of the collision shapes (m); below zero means the body is in the floor.
    pub lowest_point: f64,
    /// The body whose collision shape is lowest (model body index).
    pub lowest_body: usize,
    /// Joints beyond their URDF limits (names).
    pub limit_violations: Vec<String>,
    /// The wrists held at a limit, short of levelling the hand: `(joint, the angle it would
    /// need (rad))` ([`unlevel_wrists`]).
    pub unlevel_wrists: Vec<(usize, f64)>,
}

/// Tolerance (rad) for reporting a joint beyond its limits.
pub const LIMIT_TOLERANCE: f64 = 1e-9;

/// Fills `q` (model order) and returns the root placement for the closed-chain pose
/// `(theta3, theta4, alpha)` with the toe centre at world x = `toe_x`. Allocation-free for the
/// closed-form arm; `workspace` holds the final forward kinematics.
pub fn closed_chain_configuration(
    model: &CrawlModel,
    workspace: &mut Workspace,
    parameters: [f64; 3],
    toe_x: f64,
    q: &mut [f64],
) -> Result<(ClosedChainPose, IsometryMatrix3<f64>)> {
    let [theta3, theta4, alpha] = parameters;
    let planar = model.chain.solve(theta3, theta4, alpha)?;
    match configuration_of_planar(model, workspace, &planar, toe_x, q) {
        Ok(base) => Ok((planar, base)),
        Err(Error::ArmUnreachable { .. }) if model.profile.arm.method == ArmMethod::Numerical => {
            humerus_matched_configuration(model, workspace, parameters, toe_x, q)
        }
        Err(e) => Err(e),
    }
}

/// Fixed-point iterations of [`humerus_matched_configuration`] at most.
const HUMERUS_ITERATIONS: usize = 30;

/// The projected humerus length (m) at which [`humerus_matched_configuration`] stops: the left
/// elbow within this of its target along the humerus line.
const HUMERUS_TOLERANCE: f64 = 1e-11;

/// The closed-chain configuration of `parameters` for a numerical arm whose projected humerus
/// length is not the chain's constant `l5`: where the shoulder roll axis is offset from the
/// pitch axis (the Unitree G1's by 1.4 cm, 3.8 cm out along it), the pitch axis is tilted, or
/// the elbow point is off the elbow yaw axis (the G1's by 1.6 cm), the shoulder-to-elbow
/// distance in the sagittal projection with the forearm flat along +x at the forearm spacing
/// depends on the humerus angle and the trunk's pitch (0.189-0.208 m on the G1 against its
/// derived 0.190 m). The chain is solved again with the length the left arm reaches at the
/// trunk pose it gives, until the two agree (each step changes the trunk pose only a little, so
/// a few steps); toes, elbows, d_e, alpha, theta3 and theta4 then hold exactly on the 3-D arm.
fn humerus_matched_configuration(
    model: &CrawlModel,
    workspace: &mut Workspace,
    parameters: [f64; 3],
    toe_x: f64,
    q: &mut [f64],
) -> Result<(ClosedChainPose, IsometryMatrix3<f64>)> {
    let [theta3, theta4, alpha] = parameters;
    let mut chain = model.chain;
    let mut warm = None;
    let mut last_step = f64::NAN;
    for _ in 0..HUMERUS_ITERATIONS {
        let planar = chain.solve(theta3, theta4, alpha)?;
        set_planar_joints(model, &planar, q);
        let base = planar_base(model, &planar, toe_x);
        let at = |p: [f64; 2]| [p[0] + toe_x, p[1]];
        let step = super::arm_solver::humerus_mismatch(
            model,
            workspace,
            &base,
            at(planar.points[4]),
            at(planar.points[5]),
            q,
            &mut warm,
        )?;
        if step.abs() < HUMERUS_TOLERANCE {
            let base = configuration_of_planar(model, workspace, &planar, toe_x, q)?;
            return Ok((planar, base));
        }
        let mut lengths = chain.lengths;
        lengths[4] += step;
        chain = super::closed_chain::ClosedChain::new(
            lengths,
            chain.elbow_distance,
            chain.elbow_height,
        )?;
        last_step = step;
    }
    Err(Error::ArmUnreachable {
        side: "left",
        reason: format!(
            "the projected humerus length the arm reaches (from the chain's {:.4} m, last {:.6} \
             m) did not settle in {HUMERUS_ITERATIONS} steps (the last changed it by {:.2e} m)",
            model.geometry.lengths[4], chain.lengths[4], last_step
        ),
    })
}

/// Writes the template and the planar joints of `planar` into `q`.
fn set_planar_joints(model: &CrawlModel, planar: &ClosedChainPose, q: &mut [f64]) {
    let theta = planar.theta;
    q.copy_from_slice(&model.template);
    for i in 0..4 {
        let value = model.planar_to_joint(i, theta[i + 1]);
        q[model.joints.planar[i][0]] = value;
        q[model.joints.planar[i][1]] = value;
    }
}

/// As [`closed_chain_configuration`] for a planar pose already solved (or built from joint
/// angles, whose elbow may then lie at another distance than the model's `d_e`): fills `q` and
/// returns the root placement.
pub fn configuration_of_planar(
    model: &CrawlModel,
    workspace: &mut Workspace,
    planar: &ClosedChainPose,
    toe_x: f64,
    q: &mut [f64],
) -> Result<IsometryMatrix3<f64>> {
    set_planar_joints(model, planar, q);
    let base = planar_base(model, planar, toe_x);
    let elbow = planar.points[5];
    match model.profile.arm.method {
        ArmMethod::Nao => nao_arms(model, workspace, &base, q)?,
        ArmMethod::Numerical => super::arm_solver::numerical_arms(
            model,
            workspace,
            &base,
            [elbow[0] + toe_x, elbow[1]],
            q,
        )?,
    }
    level_hands(model, workspace, &base, q);
    model.robot.enforce_mimic(q);
    forward_kinematics(&model.robot, workspace, &base, q);
    Ok(base)
}

/// The root placement of a planar pose (the trunk's angle and the hip point, toes at `toe_x`),
/// as [`configuration_of_planar`] places it.
pub fn planar_base(
    model: &CrawlModel,
    planar: &ClosedChainPose,
    toe_x: f64,
) -> IsometryMatrix3<f64> {
    let theta = planar.theta;
    let trunk_angle = theta[0] + theta[1] + theta[2] + theta[3];
    let hip = planar.points[3];
    model.root_placement(trunk_angle, [hip[0] + toe_x, hip[1]])
}

/// Whether [`configuration_of_planar`] can fail for some planar poses and not for others:
/// false for the Nao method, whose only failure (an elbow lateral offset the shoulder roll
/// cannot reach) depends on the model alone and is returned here; true for the numerical one.
pub fn arm_failure_depends_on_pose(model: &CrawlModel) -> Result<bool> {
    match model.profile.arm.method {
        ArmMethod::Nao => {
            for side in 0..2 {
                nao_roll_sine(model, side)?;
            }
            Ok(false)
        }
        ArmMethod::Numerical => Ok(true),
    }
}

/// The sine of the shoulder roll that puts `side`'s elbow at the lateral offset (seed 4.21), or
/// the error when it cannot.
fn nao_roll_sine(model: &CrawlModel, side: usize) -> Result<f64> {
    let g = &model.geometry;
    let [roll, _, _] = model.joints.arm[side];
    let lateral = if side == 0 {
        g.lateral_offset
    } else {
        -g.lateral_offset
    };
    let e = model.arm_layout.elbow_in_roll_frame[side];
    let planar_length = e.x.hypot(e.y);
    let s = lateral / planar_length;
    if s.abs() > 1.0 {
        return Err(Error::Unreachable {
            what: format!(
                "elbow lateral offset of {}",
                model.robot.joints()[roll].name
            ),
            distance: lateral.abs(),
            reach_min: 0.0,
            reach_max: planar_length,
        });
    }
    Ok(s)
}

/// The closed form for a Nao-like arm: the shoulder roll puts the elbow at the lateral offset
/// (seed 4.21, exact for an elbow offset from the roll axis), then elbow yaw and roll turn the
/// forearm onto +x (seed 4.22-4.27 as a direct solution of `R_x(yaw) R_z(roll) x = v`), with the
/// signs that the joint limits allow (NAOqi mirrors the right arm's roll and yaw).
fn nao_arms(
    model: &CrawlModel,
    ws: &mut Workspace,
    base: &IsometryMatrix3<f64>,
    q: &mut [f64],
) -> Result<()> {
    let robot = &model.robot;
    let layout = &model.arm_layout;
    for side in 0..2 {
        let [roll, yaw, elbow_roll] = model.joints.arm[side];
        let e = layout.elbow_in_roll_frame[side];
        let sigma = layout.roll_axis_sign[side];
        let gamma = e.y.atan2(e.x);
        let s = nao_roll_sine(model, side)?;
        q[roll] = sigma * (s.asin() - gamma);
        q[yaw] = 0.0;
        q[elbow_roll] = 0.0;
    }
    // Only the bodies the yaw joints hang from are read: their chains from the root.
    let yaws = [model.joints.arm[0][1], model.joints.arm[1][1]];
    forward_kinematics_of(robot, ws, base, q, &joints_above(robot, &yaws));
    for side in 0..2 {
        let [_, yaw, elbow_roll] = model.joints.arm[side];
        let yaw_joint = &robot.joints()[yaw];
        let yaw_frame = ws.body_placements[yaw_joint.parent_body] * yaw_joint.origin;
        let v = yaw_frame.rotation.inverse() * Vector3::x();
        let (sy, sr) = (
            layout.yaw_axis_sign[side],
            layout.elbow_roll_axis_sign[side],
        );
        let mut best: Option<(f64, f64, f64)> = None;
        for u in [v.x.clamp(-1.0, 1.0).acos(), -v.x.clamp(-1.0, 1.0).acos()] {
            let su = u.sin();
            let w = if su.abs() < 1e-12 {
                0.0
            } else {
                (v.z / su).atan2(v.y / su)
            };
            let (ey, er) = (wrap_angle(sy * w), sr * u);
            let excess = limit_excess(robot, yaw, ey) + limit_excess(robot, elbow_roll, er);
            if best.is_none_or(|b| excess < b.2 - 1e-12) {
                best = Some((ey, er, excess));
            }
        }
        if let Some((ey, er, _)) = best {
            q[yaw] = ey;
            q[elbow_roll] = er;
        }
    }
    Ok(())
}

/// The joints between the root and the parent bodies of `joints` (not `joints` themselves), in
/// model order (parents before children): what [`forward_kinematics_of`] must place for those
/// bodies.
fn joints_above(robot: &RobotModel, joints: &[usize]) -> Vec<usize> {
    let mut chain = Vec::new();
    for &j in joints {
        let mut body = robot.joints()[j].parent_body;
        while let Some(p) = robot.bodies()[body].parent_joint {
            if !chain.contains(&p) {
                chain.push(p);
            }
            body = robot.joints()[p].parent_body;
        }
    }
    chain.sort_unstable();
    chain
}

/// How far `value` lies outside joint `j`'s limits (0 inside).
pub fn limit_excess(robot: &RobotModel, j: usize, value: f64) -> f64 {
    let l = robot.joints()[j].limits;
    (l.lower - value).max(value - l.upper).max(0.0)
}

/// `"NAME x deg (limits a..bNOTE)"`: joint `j` at `value` (rad) against its limits, in degrees
/// with one decimal, for messages (`note` e.g. `", beyond"` or `""`).
pub fn joint_against_limits(robot: &RobotModel, j: usize, value: f64, note: &str) -> String {
    let joint = &robot.joints()[j];
    let l = joint.limits;
    format!(
        "{} {:.1} deg (limits {:.1}..{:.1}{note})",
        joint.name,
        value.to_degrees(),
        l.lower.to_degrees(),
        l.upper.to_degrees()
    )
}

/// Turns each wrist so the hand is level, when the profile names wrist joints: its local z up
/// (palm down on the Nao), or down with the profile's `arm.palm = "up"`; clamped at the wrist's
/// limits where they do not allow it ([`unlevel_wrists`] names them).
fn level_hands(model: &CrawlModel, ws: &mut Workspace, base: &IsometryMatrix3<f64>, q: &mut [f64]) {
    let Some(wrists) = model.arm_layout.wrists else {
        return;
    };
    // Only the bodies the wrists hang from are read: their chains from the root.
    forward_kinematics_of(
        &model.robot,
        ws,
        base,
        q,
        &joints_above(&model.robot, &wrists),
    );
    for (side, &w) in wrists.iter().enumerate() {
        let l = model.robot.joints()[w].limits;
        q[w] = level_angle(model, ws, side, w).clamp(l.lower, l.upper);
    }
}

/// The angle (rad) of wrist joint `w` of arm `side` that levels its hand the profile's way up,
/// its parent's placement in `ws`.
fn level_angle(model: &CrawlModel, ws: &Workspace, side: usize, w: usize) -> f64 {
    let joint = &model.robot.joints()[w];
    let frame = ws.body_placements[joint.parent_body] * joint.origin;
    let (c1, c2) = (
        (frame.rotation * Vector3::z()).z,
        (frame.rotation * Vector3::y()).z,
    );
    let (c1, c2) = match model.profile.arm.palm {
        Palm::Down => (c1, c2),
        Palm::Up => (-c1, -c2),
    };
    model.arm_layout.wrist_axis_sign[side] * (-c2).atan2(c1)
}

/// The wrist joints that their limits keep from levelling the hand the profile's way up, with
/// the angle (rad) each would need, `ws` holding the forward kinematics of the configuration:
/// `[]` when every hand is level.
pub fn unlevel_wrists(model: &CrawlModel, ws: &Workspace) -> Vec<(usize, f64)> {
    let Some(wrists) = model.arm_layout.wrists else {
        return Vec::new();
    };
    wrists
        .iter()
        .enumerate()
        .map(|(side, &w)| (w, level_angle(model, ws, side, w)))
        .filter(|&(w, level)| limit_excess(&model.robot, w, level) > 0.0)
        .collect()
}

/// Half the vertical extent of `shape` placed with rotation `rotation` (world z row used).
pub fn shape_half_height(shape: Shape, rotation: &nalgebra::Matrix3<f64>) -> f64 {
    shape_half_extent(shape, rotation, 2)
}

/// Half the extent along world axis `axis` (0 x, 1 y, 2 z) of `shape` placed with rotation
/// `rotation`: the half width of its axis-aligned bounding box there.
pub fn shape_half_extent(shape: Shape, rotation: &nalgebra::Matrix3<f64>, axis: usize) -> f64 {
    let row = [
        rotation[(axis, 0)],
        rotation[(axis, 1)],
        rotation[(axis, 2)],
    ];
    match shape {
        Shape::Box { half_extents } => (0..3).map(|k| row[k].abs() * half_extents[k]).sum::<f64>(),
        Shape::Sphere { radius } => radius,
        Shape::Cylinder { radius, length } => {
            radius * (1.0 - row[2] * row[2]).max(0.0).sqrt() + 0.5 * length * row[2].abs()
        }
    }
}

/// Lowest and highest world z of the collision shapes of the bodies `keep` accepts, after
/// forward kinematics.
pub fn collision_height_range_of(
    robot: &RobotModel,
    ws: &Workspace,
    keep: impl Fn(usize) -> bool,
) -> (f64, f64) {
    let mut low = f64::INFINITY;
    let mut high = f64::NEG_INFINITY;
    for c in robot.collisions().iter().filter(|c| keep(c.body)) {
        let placement = ws.body_placements[c.body] * c.placement;
        let half = shape_half_height(c.shape, placement.rotation.matrix());
        let center_z = placement.translation.vector.z;
        low = low.min(center_z - half);
        high = high.max(center_z + half);
    }
    (low, high)
}

/// The body whose collision shape reaches lowest, after forward kinematics (the first of equals;
/// body 0 when the robot has no shape).
pub fn lowest_collision_body(robot: &RobotModel, ws: &Workspace) -> usize {
    lowest_collision_body_of(robot, ws, |_| true)
}

/// The body, of those `keep` accepts, whose collision shape reaches lowest after forward
/// kinematics (the first of equals; body 0 when none has a shape).
pub fn lowest_collision_body_of(
    robot: &RobotModel,
    ws: &Workspace,
    keep: impl Fn(usize) -> bool,
) -> usize {
    let mut low = f64::INFINITY;
    let mut body = 0;
    for c in robot.collisions().iter().filter(|c| keep(c.body)) {
        let placement = ws.body_placements[c.body] * c.placement;
        let bottom = placement.translation.vector.z
            - shape_half_height(c.shape, placement.rotation.matrix());
        if bottom < low {
            low = bottom;
            body = c.body;
        }
    }
    body
}

/// Lowest and highest world z of all collision shapes, after forward kinematics.
pub fn collision_height_range(robot: &RobotModel, ws: &Workspace) -> (f64, f64) {
    collision_height_range_of(robot, ws, |_| true)
}

/// The contact points of the closed-chain phase after forward kinematics: the toe frames, and
/// the lowest points of the forearms under each forearm axis frame.
pub fn closed_chain_contacts(model: &CrawlModel, ws: &Workspace, out: &mut Vec<ContactPoint>) {
    out.clear();
    let robot = &model.robot;
    let radius = model.geometry.elbow_height;
    for side in 0..2 {
        for &f in &model.frames.toes[side] {
            let placement = frame_placement(robot, ws, f);
            out.push(contact(
                robot,
                f,
                Point3::origin(),
                Point3::from(placement.translation.vector),
            ));
        }
        for &f in &model.frames.forearms[side] {
            let placement = frame_placement(robot, ws, f);
            let world = Point3::from(placement.translation.vector - radius * Vector3::z());
            out.push(contact(robot, f, placement.inverse() * world, world));
        }
    }
}

fn contact(
    robot: &RobotModel,
    frame: usize,
    local: Point3<f64>,
    world: Point3<f64>,
) -> ContactPoint {
    let f = robot.frame(frame);
    ContactPoint {
        name: f.name.clone(),
        frame,
        body: f.body,
        local,
        world,
    }
}

/// The full closed-chain pose with its contacts, centre of mass, heights and limit violations.
pub fn closed_chain_pose(
    model: &CrawlModel,
    ws: &mut Workspace,
    parameters: [f64; 3],
    toe_x: f64,
) -> Result<CrawlPose> {
    for (name, value) in ["theta3", "theta4", "alpha"].iter().zip(parameters) {
        crate::error::ensure_finite(name, value)?;
    }
    let mut q = vec![0.0; model.robot.nq()];
    let (planar, base) = closed_chain_configuration(model, ws, parameters, toe_x, &mut q)?;
    let com = center_of_mass(&model.robot, ws);
    let mut contacts = Vec::new();
    closed_chain_contacts(model, ws, &mut contacts);
    let (lowest_point, highest_point) = collision_height_range(&model.robot, ws);
    let hip_height = 0.5
        * (ws.joint_origins[model.joints.planar[2][0]].z
            + ws.joint_origins[model.joints.planar[2][1]].z);
    Ok(CrawlPose {
        parameters,
        planar,
        limit_violations: model.robot.limit_violations(&q, LIMIT_TOLERANCE),
        q,
        base,
        contacts,
        center_of_mass: com,
        hip_height,
        highest_point,
        lowest_point,
        lowest_body: lowest_collision_body(&model.robot, ws),
        unlevel_wrists: unlevel_wrists(model, ws),
    })
}
