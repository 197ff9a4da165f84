//! The projected-profile model of a real robot: planar link lengths, joint signs and offsets
//! derived from the robot model's zero pose and its profile, and the closed chain that poses it.
//!
//! Derivation (zero pose, root at the origin, standing: x forward, z up). The planar points are
//! the toe centre frame, the ankle, knee, hip and shoulder joint origins and the elbow (the first
//! forearm contact frame, on the forearm axis), of the left side. Their projections onto the
//! sagittal x-z plane give the link lengths l1..l4 and the zero-pose link angles phi_i^0; the
//! relative angles theta_i^0 = phi_i^0 - phi_{i-1}^0 are the planar angles at which each joint
//! reads zero. A joint rotating by +q about +y turns its distal link clockwise in the x-z plane,
//! so `q = sign * (theta - theta^0)` with `sign = (axis . y) * (+1 if the toe is on the joint's
//! child side, -1 otherwise)`. The humerus is projected under the shoulder roll that puts the
//! elbow at the lateral offset `d = d_f / 2 - y_shoulder`: `l5 = sqrt(L^2 - d^2)`, `L` the 3-D
//! shoulder-to-elbow distance (the Nao's is sqrt(105^2 + 15^2) mm: using 105 mm instead leaves the
//! wrist about a millimetre below the floor).

use std::sync::Arc;

use nalgebra::{IsometryMatrix3, Point3, Vector3};

use super::closed_chain::{
    ClosedChain, common_elbow_distance_interval, common_elbow_distance_interval_from,
};
use super::forward::{frame_placement, zero_pose};
use super::profile::{ArmMethod, RobotProfile};
use crate::model::{RobotModel, Workspace};
use crate::units::deg_to_rad;
use crate::{Error, Result};

#[path = "arm_layout.rs"]
mod arm_layout;
pub use arm_layout::ArmLayout;
pub(crate) use arm_layout::closed_form_arm_problem;
use arm_layout::derive_arm_layout;
#[path = "elbow_distance_choice.rs"]
mod elbow_distance_choice;
pub use elbow_distance_choice::{
    BODY_FLOOR_TOLERANCE, BodyClearance, ElbowDistanceChoice, body_clearance,
    choose_elbow_distance, choose_elbow_distance_fast, grid_lowest_body_points, lowest_body_point,
};

/// Planar geometry of the robot, derived from its model and profile.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarGeometry {
    /// l1..l5 (m): toe to ankle, ankle to knee, knee to hip, hip to shoulder, projected humerus.
    pub lengths: [f64; 5],
    /// Height of the elbow axis above the floor when the forearm lies on it (m): the forearm radius.
    pub elbow_height: f64,
    /// 3-D distance from the shoulder joint to the elbow (m).
    pub humerus_length: f64,
    /// Lateral offset d of the elbow from the shoulder (m), `d_f / 2 - y_shoulder`.
    pub lateral_offset: f64,
    /// Lateral distance of the shoulder joint from the sagittal mid-plane (m): d_s / 2.
    pub shoulder_half_spacing: f64,
    /// How far (m) the right arm's joints (shoulder pitch, shoulder roll, elbow yaw, elbow roll)
    /// and forearm frames lie from the mirror image of the left's in the zero pose, at most: what
    /// the numerical arm lets the right arm miss its target by (the planar chain is the left's).
    pub arm_mirror_gap: f64,
    /// `q = sign * (theta - offset)` for theta2..theta5.
    pub signs: [f64; 4],
    /// Planar angles (rad) at which the theta2..theta5 joints read zero.
    pub offsets: [f64; 4],
    /// Angle of the hip-to-shoulder link in the zero pose (rad; pi/2 for an upright trunk).
    pub zero_trunk_angle: f64,
    /// Mean of the left and right hip joint origins in the root frame (m).
    pub hip_in_root: Vector3<f64>,
}

/// Joint indices the crawl sets, per side (left, right).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CrawlJoints {
    /// theta2..theta5 joints: `[ankle, knee, hip, shoulder][side]`.
    pub planar: [[usize; 2]; 4],
    /// Arm joints after the shoulder pitch: `[side][roll, yaw, elbow roll]`.
    pub arm: [[usize; 3]; 2],
}

/// Frame indices of the contacts, per side.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CrawlFrames {
    /// Planar toe points.
    pub toe_center: [usize; 2],
    /// Toe contact frames.
    pub toes: [Vec<usize>; 2],
    /// Forearm axis frames, elbow first.
    pub forearms: [Vec<usize>; 2],
    /// Knee contact frames.
    pub knees: [usize; 2],
    /// Chest contact frame.
    pub chest: usize,
    /// Frames on the trunk's lower front edge (the crawl cycle's resting support).
    pub trunk_edge: Vec<usize>,
    /// Frames at the centres of trunk-rigid spheres that carry a trunk tilted further.
    pub trunk_spheres: Vec<usize>,
    /// The point each arm stands on while the other moves forward in the cycle: the profile's
    /// `hand_tips`, else the forearm's last point.
    pub hand_tips: [usize; 2],
}

/// A robot set up for the projected-profile crawl: immutable and shared by all threads.
#[derive(Debug, Clone)]
pub struct CrawlModel {
    /// The rigid-body model.
    pub robot: Arc<RobotModel>,
    /// The profile it was built with.
    pub profile: RobotProfile,
    /// Derived planar geometry.
    pub geometry: PlanarGeometry,
    /// The closed chain (with the elbow distance in use).
    pub chain: ClosedChain,
    /// Joint indices.
    pub joints: CrawlJoints,
    /// Frame indices.
    pub frames: CrawlFrames,
    /// The configuration with every fixed joint set (planar and arm joints to be filled).
    pub template: Vec<f64>,
    /// Arm geometry for the closed-form arm mapping.
    pub arm_layout: ArmLayout,
    /// How the default elbow distance was chosen (joint and body intervals) and over which grid,
    /// when it was computed from one; kept by [`CrawlModel::with_elbow_distance`]. The body's
    /// clearance over that grid: [`CrawlModel::body_clearance`].
    pub elbow_distance_choice: Option<(ElbowDistanceChoice, ElbowDistance)>,
}

/// A crawl model with its reachable interval, or the message of the error that prevented it.
type CachedCrawlModel = std::result::Result<(CrawlModel, Option<(f64, f64)>), String>;

/// Where the default elbow distance comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ElbowDistance {
    /// A given value (m).
    Given(f64),
    /// Computed for this grid of `(theta3, theta4, alpha)` ranges, (min, max, step) in rad, by
    /// [`choose_elbow_distance`]: the middle of the `d_e` interval over which every grid pose is
    /// reachable with its joints and every collision shape above the floor, or, when no `d_e`
    /// keeps every shape out of the floor, the `d_e` of the joint interval with the highest
    /// clearance. (The name predates the body check.)
    MiddleOfCommonInterval {
        /// theta3 (min, max, step).
        theta3: (f64, f64, f64),
        /// theta4 (min, max, step).
        theta4: (f64, f64, f64),
        /// alpha (min, max, step).
        alpha: (f64, f64, f64),
    },
}

impl ElbowDistance {
    /// The seed's Table 1 grid: theta3 -5..45, theta4 -30..15, alpha -90..-30 deg at 2.5 deg.
    pub fn table1() -> Self {
        let d = deg_to_rad;
        ElbowDistance::MiddleOfCommonInterval {
            theta3: (d(-5.0), d(45.0), d(2.5)),
            theta4: (d(-30.0), d(15.0), d(2.5)),
            alpha: (d(-90.0), d(-30.0), d(2.5)),
        }
    }
}

fn axis_values((min, max, step): (f64, f64, f64)) -> Vec<f64> {
    let n = ((max - min) / step + 1e-9).floor() as usize + 1;
    (0..n).map(|i| min + step * i as f64).collect()
}

impl ElbowDistance {
    /// The grid's poses `(theta3, theta4, alpha)` (rad), theta3 slowest; empty for `Given`.
    pub fn grid_poses(&self) -> Vec<[f64; 3]> {
        let ElbowDistance::MiddleOfCommonInterval {
            theta3,
            theta4,
            alpha,
        } = self
        else {
            return Vec::new();
        };
        let (t3, t4, al) = (
            axis_values(*theta3),
            axis_values(*theta4),
            axis_values(*alpha),
        );
        let mut poses = Vec::with_capacity(t3.len() * t4.len() * al.len());
        for &a in &t3 {
            for &b in &t4 {
                for &c in &al {
                    poses.push([a, b, c]);
                }
            }
        }
        poses
    }

    /// The grid's eight corners and its centre (the pose at each axis's middle index), the poses
    /// the fast interval and body checks start from; empty for `Given`.
    pub fn extreme_poses(&self) -> Vec<[f64; 3]> {
        let ElbowDistance::MiddleOfCommonInterval {
            theta3,
            theta4,
            alpha,
        } = self
        else {
            return Vec::new();
        };
        let axes = [
            axis_values(*theta3),
            axis_values(*theta4),
            axis_values(*alpha),
        ];
        let pick = |axis: usize, which: usize| -> f64 {
            let values = &axes[axis];
            match which {
                0 => values[0],
                1 => values[values.len() - 1],
                _ => values[(values.len() - 1) / 2],
            }
        };
        let mut poses = Vec::with_capacity(9);
        for corner in 0..8 {
            poses.push([
                pick(0, corner & 1),
                pick(1, (corner >> 1) & 1),
                pick(2, (corner >> 2) & 1),
            ]);
        }
        poses.push([pick(0, 2), pick(1, 2), pick(2, 2)]);
        poses
    }
}

fn as_tuples(poses: &[[f64; 3]]) -> Vec<(f64, f64, f64)> {
    poses.iter().map(|&[a, b, c]| (a, b, c)).collect()
}

/// The joint interval of [`reachable_elbow_distance_interval`], found from the grid's extreme
/// poses ([`common_elbow_distance_interval_from`]): the same interval, in milliseconds.
pub fn reachable_elbow_distance_interval_fast(
    geometry: &PlanarGeometry,
    grid: &ElbowDistance,
) -> Option<(f64, f64)> {
    let poses = grid.grid_poses();
    if poses.is_empty() {
        return None;
    }
    common_elbow_distance_interval_from(
        geometry.lengths,
        geometry.elbow_height,
        &as_tuples(&poses),
        &as_tuples(&grid.extreme_poses()),
    )
}

/// The interval of elbow distances over which every grid pose is reachable with its joints above
/// the floor (the joint interval; the collision shapes are not checked here), by a scan of the
/// whole grid (the reference [`reachable_elbow_distance_interval_fast`] is tested against).
pub fn reachable_elbow_distance_interval(
    geometry: &PlanarGeometry,
    grid: &ElbowDistance,
) -> Option<(f64, f64)> {
    let poses = grid.grid_poses();
    if poses.is_empty() {
        return None;
    }
    common_elbow_distance_interval(
        geometry.lengths,
        geometry.elbow_height,
        poses.into_iter().map(|[a, b, c]| (a, b, c)),
    )
}

fn planar(p: &Point3<f64>) -> [f64; 2] {
    [p.x, p.z]
}

fn angle_of(from: [f64; 2], to: [f64; 2]) -> f64 {
    (to[1] - from[1]).atan2(to[0] - from[0])
}

fn distance(from: [f64; 2], to: [f64; 2]) -> f64 {
    (to[0] - from[0]).hypot(to[1] - from[1])
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

impl CrawlModel {
    /// Sets up `robot` for the crawl with `profile` and the elbow distance `elbow_distance`.
    /// Returns the model and, when the distance was computed, the joint interval (every grid pose
    /// reachable with its joints above the floor); the body interval, the clearance and the
    /// chosen distance are in [`CrawlModel::elbow_distance_choice`].
    pub fn new(
        robot: Arc<RobotModel>,
        profile: RobotProfile,
        elbow_distance: ElbowDistance,
    ) -> Result<(Self, Option<(f64, f64)>)> {
        let robot = profile.complete_model(&robot)?;
        if robot.collisions().is_empty() {
            return Err(Error::invalid_parameter(
                "robot",
                robot.source(),
                format!(
                    "robot {} has no collision geometry (its URDF's collisions are missing, or \
                     meshes that were not found: see the notes printed when it loaded), so \
                     nothing can touch or clear the floor; give primitive shapes in the \
                     profile's [[shapes]] (link, xyz_m, box_m | sphere_radius_m | cylinder_m), \
                     or load it with --shapes-from-inertia",
                    robot.name()
                ),
            ));
        }
        profile.validate(&robot)?;
        let joints = resolve_joints(&robot, &profile)?;
        let frames = resolve_frames(&robot, &profile)?;
        let geometry = derive_geometry(&robot, &profile, &joints, &frames)?;
        let (d_e, interval) =
            match &elbow_distance {
                ElbowDistance::Given(d) => (*d, None),
                grid => {
                    let interval = reachable_elbow_distance_interval_fast(&geometry, grid)
                        .ok_or_else(|| Error::GridUnreachable {
                            reach_m: geometry.lengths.iter().sum(),
                        })?;
                    (0.5 * (interval.0 + interval.1), Some(interval))
                }
            };
        let chain = ClosedChain::new(geometry.lengths, d_e, geometry.elbow_height)?;
        let mut template = robot.neutral_configuration();
        for (name, value) in &profile.fixed_joints_deg {
            template[robot.joint_id(name)?] = deg_to_rad(*value);
        }
        robot.enforce_mimic(&mut template);
        let arm_layout = derive_arm_layout(&robot, &profile, &joints, &frames)?;
        let mut model = Self {
            robot,
            profile,
            geometry,
            chain,
            joints,
            frames,
            template,
            arm_layout,
            elbow_distance_choice: None,
        };
        if let Some(joint_interval) = interval {
            let choice = choose_elbow_distance_fast(
                &model,
                &elbow_distance.grid_poses(),
                &elbow_distance.extreme_poses(),
                joint_interval,
            )?;
            model.chain = ClosedChain::new(
                model.geometry.lengths,
                choice.elbow_distance,
                model.geometry.elbow_height,
            )?;
            model.elbow_distance_choice = Some((choice, elbow_distance));
        }
        Ok((model, interval))
    }

    /// The body's clearance over the grid the default elbow distance was chosen for (the worst
    /// pose, how many poses have a shape in the floor, the highest-clearance `d_e`), or `None`
    /// when the distance was given. Several scans of the whole grid (0.4 s for the Nao's
    /// 9,975 poses on two cores).
    pub fn body_clearance(&self) -> Result<Option<BodyClearance>> {
        let Some((choice, grid)) = &self.elbow_distance_choice else {
            return Ok(None);
        };
        body_clearance(self, &grid.grid_poses(), choice).map(Some)
    }

    /// The embedded Nao with its profile and the default elbow distance for the seed's Table 1
    /// grid (see [`ElbowDistance::MiddleOfCommonInterval`]; no `d_e` keeps the Nao's whole body out
    /// of the floor over that grid, so it is the joint interval's middle). Computed once per
    /// process (a few milliseconds: the fast interval and body checks) and shared.
    pub fn nao() -> Result<(Self, Option<(f64, f64)>)> {
        static NAO: std::sync::OnceLock<CachedCrawlModel> = std::sync::OnceLock::new();
        NAO.get_or_init(|| {
            Self::new(
                crate::model::nao(),
                RobotProfile::nao(),
                ElbowDistance::table1(),
            )
            .map_err(|e| e.to_string())
        })
        .clone()
        .map_err(|message| Error::Solver {
            what: "setting up the embedded Nao for the crawl".into(),
            message,
        })
    }

    /// The same model with another elbow distance.
    pub fn with_elbow_distance(&self, elbow_distance: f64) -> Result<Self> {
        let mut copy = self.clone();
        copy.chain = ClosedChain::new(
            self.geometry.lengths,
            elbow_distance,
            self.geometry.elbow_height,
        )?;
        Ok(copy)
    }

    /// The joints the crawl moves (planar, arm and wrist joints, both sides); every other joint
    /// holds its profile value.
    pub fn moving_joints(&self) -> Vec<usize> {
        let mut ids: Vec<usize> = self
            .joints
            .planar
            .iter()
            .flatten()
            .chain(self.joints.arm.iter().flatten())
            .copied()
            .collect();
        if let Some(w) = self.arm_layout.wrists {
            ids.extend(w);
        }
        ids.sort_unstable();
        ids.dedup();
        ids
    }

    /// Joint value of planar joint `i` (0 = ankle .. 3 = shoulder) for planar angle `theta`.
    pub fn planar_to_joint(&self, i: usize, theta: f64) -> f64 {
        self.geometry.signs[i] * wrap_angle(theta - self.geometry.offsets[i])
    }

    /// Planar angle of planar joint `i` for joint value `q`.
    pub fn joint_to_planar(&self, i: usize, q: f64) -> f64 {
        self.geometry.offsets[i] + q / self.geometry.signs[i]
    }

    /// Root placement for trunk angle `trunk_angle` (rad, hip-to-shoulder link against the floor)
    /// with the hip midpoint at planar point `hip` (x, z in m).
    pub fn root_placement(&self, trunk_angle: f64, hip: [f64; 2]) -> IsometryMatrix3<f64> {
        let rotation = nalgebra::Rotation3::from_axis_angle(
            &Vector3::y_axis(),
            -(trunk_angle - self.geometry.zero_trunk_angle),
        );
        let hip_world = Vector3::new(hip[0], 0.0, hip[1]);
        let translation = hip_world - rotation * self.geometry.hip_in_root;
        IsometryMatrix3::from_parts(nalgebra::Translation3::from(translation), rotation)
    }

    /// Scratch space for [`crate::kinematics::crawl_pose`].
    pub fn workspace(&self) -> Workspace {
        Workspace::new(&self.robot)
    }
}

fn resolve_joints(robot: &RobotModel, profile: &RobotProfile) -> Result<CrawlJoints> {
    let mut planar = [[0; 2]; 4];
    for (i, joint) in profile.planar.in_order().into_iter().enumerate() {
        planar[i] = [robot.joint_id(&joint.left)?, robot.joint_id(&joint.right)?];
    }
    let arm_ids = |a: &super::profile::ArmJoints| -> Result<[usize; 3]> {
        Ok([
            robot.joint_id(&a.shoulder_roll)?,
            robot.joint_id(&a.elbow_yaw)?,
            robot.joint_id(&a.elbow_roll)?,
        ])
    };
    Ok(CrawlJoints {
        planar,
        arm: [arm_ids(&profile.arm.left)?, arm_ids(&profile.arm.right)?],
    })
}

fn resolve_frames(robot: &RobotModel, profile: &RobotProfile) -> Result<CrawlFrames> {
    let c = &profile.contacts;
    let ids = |names: &[String]| -> Result<Vec<usize>> {
        names.iter().map(|n| robot.frame_id(n)).collect()
    };
    let forearms = [ids(&c.forearms.left)?, ids(&c.forearms.right)?];
    let hand_tips = match &c.hand_tips {
        Some(h) => [robot.frame_id(&h.left)?, robot.frame_id(&h.right)?],
        None => match (forearms[0].last(), forearms[1].last()) {
            (Some(&l), Some(&r)) => [l, r],
            _ => {
                return Err(Error::invalid_parameter(
                    "contacts.forearms",
                    "[]",
                    "every forearm needs at least one contact frame",
                ));
            }
        },
    };
    Ok(CrawlFrames {
        toe_center: [
            robot.frame_id(&c.toe_center.left)?,
            robot.frame_id(&c.toe_center.right)?,
        ],
        toes: [ids(&c.toes.left)?, ids(&c.toes.right)?],
        forearms,
        knees: [
            robot.frame_id(&c.knees.left)?,
            robot.frame_id(&c.knees.right)?,
        ],
        chest: robot.frame_id(&c.chest)?,
        trunk_edge: ids(&c.trunk_edge)?,
        trunk_spheres: ids(&c.trunk_spheres)?,
        hand_tips,
    })
}

/// How far (m) a right planar joint may be from the mirror image of the left one in the zero
/// pose (0.1 mm).
pub const MIRROR_TOLERANCE_M: f64 = 1e-4;

/// The largest tilt of a shoulder pitch axis out of the sagittal plane's normal that the
/// numerical arm takes (45 deg; Romeo's is 26.5, iCub's 15, Unitree G1's 16).
pub const MAX_SHOULDER_TILT_RAD: f64 = std::f64::consts::FRAC_PI_4;

fn derive_geometry(
    robot: &RobotModel,
    profile: &RobotProfile,
    joints: &CrawlJoints,
    frames: &CrawlFrames,
) -> Result<PlanarGeometry> {
    let ws = zero_pose(robot);
    let bad = |field: &str, value: String, reason: String| Error::InvalidModel {
        source_name: format!("profile {} on {}", profile.name, robot.source()),
        element: "profile",
        name: profile.name.clone(),
        field: field.to_string(),
        value,
        reason,
    };
    let side = 0; // left; the right side is checked to mirror it below
    let toe = Point3::from(
        frame_placement(robot, &ws, frames.toe_center[side])
            .translation
            .vector,
    );
    let joint_point = |i: usize, s: usize| ws.joint_origins[joints.planar[i][s]];
    let elbow = Point3::from(
        frame_placement(robot, &ws, frames.forearms[side][0])
            .translation
            .vector,
    );
    let points3 = [
        toe,
        joint_point(0, side),
        joint_point(1, side),
        joint_point(2, side),
        joint_point(3, side),
        elbow,
    ];
    let p: Vec<[f64; 2]> = points3.iter().map(planar).collect();
    let mut phi = [0.0; 5];
    let mut lengths = [0.0; 5];
    for i in 0..5 {
        phi[i] = angle_of(p[i], p[i + 1]);
        lengths[i] = distance(p[i], p[i + 1]);
    }
    // The right side must mirror the left. The planar geometry is the left side's, so a right
    // side off by up to MIRROR_TOLERANCE_M (real URDFs: iCub's ankles 8 um, the G1's shoulders
    // 10 um) puts its contacts off by as much.
    for i in 0..4 {
        let (l, r) = (joint_point(i, 0), joint_point(i, 1));
        let tol = MIRROR_TOLERANCE_M;
        if (l.x - r.x).abs() > tol || (l.z - r.z).abs() > tol || (l.y + r.y).abs() > tol {
            return Err(bad(
                "planar",
                format!(
                    "{} at {:?}, {} at {:?}",
                    robot.joints()[joints.planar[i][0]].name,
                    l.coords.as_slice(),
                    robot.joints()[joints.planar[i][1]].name,
                    r.coords.as_slice()
                ),
                format!(
                    "the left and right planar joints must mirror each other in the zero pose \
                     (to {MIRROR_TOLERANCE_M} m)"
                ),
            ));
        }
    }
    // The crawl model reads the root frame as x forward, y left (REP 103): the left side must
    // lie at +y, else the arm solver's left elbow target is across the trunk.
    let (left_hip, left_shoulder) = (joint_point(2, 0), joint_point(3, 0));
    if left_hip.y <= 0.0 && left_shoulder.y <= 0.0 {
        let root = robot.bodies()[0].name.clone();
        return Err(bad(
            "planar",
            format!(
                "{} at y = {:.4} m, {} at y = {:.4} m",
                robot.joints()[joints.planar[2][0]].name,
                left_hip.y,
                robot.joints()[joints.planar[3][0]].name,
                left_shoulder.y
            ),
            format!(
                "the left hip and shoulder lie at negative y in the root frame ({root}): the crawl \
                 model reads the root frame as x forward, y left (REP 103), and this one is \
                 turned (x backward, y right, as iCub's), so the left elbow's target (y = {:+.4} \
                 m) would lie across the trunk and the robot would lie on its back; turn the root \
                 frame in the URDF (a new root link joined to {root} by a fixed joint with rpy \
                 = \"0 0 3.14159265\") and draft the profile again",
                0.5 * profile.arm.forearm_spacing_m
            ),
        ));
    }
    let shoulder = points3[4];
    let humerus_length = (elbow - shoulder).norm();
    let shoulder_half_spacing = shoulder.y.abs();
    let lateral_offset = 0.5 * profile.arm.forearm_spacing_m - shoulder_half_spacing;
    if lateral_offset.abs() >= humerus_length {
        return Err(bad(
            "arm.forearm_spacing_m",
            profile.arm.forearm_spacing_m.to_string(),
            format!(
                "the elbows can be at most {:.4} m from the shoulders sideways (upper arm length)",
                humerus_length
            ),
        ));
    }
    lengths[4] = (humerus_length * humerus_length - lateral_offset * lateral_offset).sqrt();
    let toe_body = robot.frame(frames.toe_center[side]).body;
    let mut signs = [0.0; 4];
    let mut offsets = [0.0; 4];
    for (i, planar_joint) in profile.planar.in_order().into_iter().enumerate() {
        let j = joints.planar[i][side];
        let axis_y = ws.joint_axes[j].y;
        // The numerical arm solves the shoulder pitch with the other arm joints on the 3-D
        // model (arm_solver), so its axis may be tilted out of the sagittal plane: the closed
        // chain's poses stay exact on the real axes. The planar sign and offset then only seed
        // that solver and drive the arm in the open-chain segments.
        let tilt = axis_y.abs().clamp(0.0, 1.0).acos();
        let shoulder_solved_in_3d = i == 3 && profile.arm.method == ArmMethod::Numerical;
        let allowed = if shoulder_solved_in_3d {
            MAX_SHOULDER_TILT_RAD
        } else {
            // |axis_y| within 1e-6 of 1, as before.
            (2e-6_f64).sqrt()
        };
        if tilt > allowed {
            let hint = if i == 3 && !shoulder_solved_in_3d {
                "; a shoulder pitch axis tilted up to 45 deg is solved on the 3-D model with arm \
                 method = \"numerical\""
            } else if i == 3 {
                " (at most 45 deg for the shoulder pitch with the numerical arm)"
            } else {
                ""
            };
            return Err(bad(
                "planar",
                robot.joints()[j].name.clone(),
                format!(
                    "a planar joint's axis must be perpendicular to the sagittal plane in the zero \
                     pose (its y component is {axis_y:.6}, {:.1} deg out of it){hint}",
                    tilt.to_degrees()
                ),
            ));
        }
        let toe_on_child_side = robot.supporting_joints(toe_body).contains(&j);
        let derived_sign = axis_y.signum() * if toe_on_child_side { 1.0 } else { -1.0 };
        signs[i] = planar_joint.sign.unwrap_or(derived_sign);
        offsets[i] = planar_joint
            .offset_deg
            .map(deg_to_rad)
            .unwrap_or_else(|| wrap_angle(phi[i + 1] - phi[i]));
    }
    let mirrored = |p: Vector3<f64>| Vector3::new(p.x, -p.y, p.z);
    let mut arm_mirror_gap = 0.0_f64;
    for k in 0..4 {
        let [left, right] = if k == 0 {
            joints.planar[3]
        } else {
            [joints.arm[0][k - 1], joints.arm[1][k - 1]]
        };
        let gap = (ws.joint_origins[left].coords - mirrored(ws.joint_origins[right].coords)).norm();
        arm_mirror_gap = arm_mirror_gap.max(gap);
    }
    for (&left, &right) in frames.forearms[0].iter().zip(&frames.forearms[1]) {
        let l = frame_placement(robot, &ws, left).translation.vector;
        let r = frame_placement(robot, &ws, right).translation.vector;
        arm_mirror_gap = arm_mirror_gap.max((l - mirrored(r)).norm());
    }
    let hips = [joint_point(2, 0), joint_point(2, 1)];
    let hip_in_root = 0.5 * (hips[0].coords + hips[1].coords);
    Ok(PlanarGeometry {
        lengths,
        elbow_height: profile.contacts.forearm_radius_m,
        humerus_length,
        lateral_offset,
        shoulder_half_spacing,
        arm_mirror_gap,
        signs,
        offsets,
        zero_trunk_angle: phi[3],
        hip_in_root,
    })
}
