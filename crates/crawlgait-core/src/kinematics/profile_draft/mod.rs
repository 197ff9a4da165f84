//! A robot profile drafted from the robot model alone, for the user to review.
//!
//! Everything is read from the zero pose (every joint at 0, the root at the identity) in the
//! world axes of REP 103 (x forward, y left, z up):
//!
//! - **Legs.** The feet are the lowest leaf bodies of the tree on either side of y = 0; a leg is
//!   the path from the root to its foot. Its pitch joints are the joints whose axis lies within
//!   [`PITCH_TOLERANCE_DEG`] of ±y: the hip is the first from the root, the knee the next, the
//!   ankle the last. When the feet's collision shapes lie behind the ankles, the root frame is
//!   turned half a turn about z (x backward): the draft then reads -x as forward and -y as left,
//!   and says so.
//! - **Arms.** The two longest chains to leaves beside the trunk (|y| > 1 cm) off the legs; an
//!   arm's own joints are those the other arm's chain does not share, the trunk is the body both
//!   branch from. The shoulder pitch is the first of the arm's first three joints whose axis lies
//!   within [`SHOULDER_PITCH_TOLERANCE_DEG`] of ±y (the first joint, with a finding, when none
//!   does); the next three play shoulder roll, elbow yaw and elbow roll: the elbow roll is the
//!   last of them that stands away from the shoulder and turns across the forearm, the elbow yaw
//!   the one of the two others most along the upper arm. The forearm runs from the elbow roll's
//!   origin to the next joint more than [`FOREARM_MIN_LENGTH_M`] away (the wrist), or to the far
//!   end of the forearm's collision shapes; the wrist yaw is a joint between the two, or at the
//!   wrist, that turns about the forearm. The closed-form (Nao) arm method is chosen exactly when
//!   the crawl model's closed form accepts both arms.
//! - **Contacts**, as named points on links (`[frames]`), so that no URDF needs editing: the
//!   toes on the front bottom edge of each foot's collision shapes, the elbow and wrist on the
//!   forearm's axis with the forearm's radius around it, the knees on the front of the shins at
//!   the knee joints, the chest at the front centre of the trunk's shape and the trunk's edge at
//!   its two lower front corners, and the centres of sphere shapes on the hips (between the trunk
//!   and the hip pitch joints) as trunk spheres.
//!
//! Every guess is stated in [`ProfileDraft::findings`]; everything the draft needs and cannot
//! find is an [`Error::ProfileDraft`] naming what was looked at.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;

use nalgebra::{IsometryMatrix3, Point3, Vector3};

use super::crawl_model::{MAX_SHOULDER_TILT_RAD, closed_form_arm_problem};
use super::forward::zero_pose;
use super::profile::{
    ArmJoints, ArmMethod, ArmProfile, ContactProfile, Palm, PlanarJoint, PlanarJoints,
    ProfileFrame, RobotProfile, Sides,
};
use crate::model::{JointKind, RobotModel, Shape, Workspace};
use crate::{Error, Result};

mod arms;
mod legs;

/// How far (degrees) a leg joint's axis may lie from ±y to count as a pitch joint.
pub const PITCH_TOLERANCE_DEG: f64 = 20.0;

/// How far (degrees) a shoulder joint's axis may lie from ±y to be drafted as the shoulder pitch
/// (Romeo's lies 26.5 deg off; the crawl model then refuses it, and the findings say so).
pub const SHOULDER_PITCH_TOLERANCE_DEG: f64 = 45.0;

/// The forearm spacing d_f as a multiple of the shoulder-to-shoulder distance d_s: the Nao
/// profile's 0.26 m over the Nao's 0.196 m (about 1.33).
pub const FOREARM_SPACING_RATIO: f64 = 0.26 / 0.196;

/// The toe points' distance from the middle of the foot's front edge, as a fraction of the
/// foot's half width: the Nao's toe frames (its front bumpers) sit there, and a foot's front is
/// usually rounded, so the corners of its bounding box are off the sole.
pub const TOE_WIDTH_FRACTION: f64 = 0.375;

/// The shortest forearm (m): joints closer than this to the elbow are at the elbow.
pub const FOREARM_MIN_LENGTH_M: f64 = 0.03;

/// Joint origins closer than this (m) are at the same place (the same "station" of a chain).
const SAME_PLACE_M: f64 = 0.01;

/// Shapes smaller than this fraction of a body's largest shape (sensor pads) are left out of its
/// outline.
const MIN_SHAPE_VOLUME_FRACTION: f64 = 0.05;

/// Drafted positions are rounded to 1 / this (m), 0.1 um: readable numbers, far below any
/// tolerance that matters.
const ROUNDING_STEPS_PER_M: f64 = 1e7;

/// A drafted profile and what the user must review.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileDraft {
    /// The profile, loadable as it is.
    pub profile: RobotProfile,
    /// What was found and every guess, one sentence each.
    pub findings: Vec<String>,
}

impl ProfileDraft {
    /// The profile as TOML, headed by comments: that it is a draft to review, from `source`, and
    /// each finding.
    pub fn to_toml(&self, source: &str) -> Result<String> {
        let body = toml::to_string(&self.profile).map_err(|e| Error::Solver {
            what: format!("writing the drafted profile {} as TOML", self.profile.name),
            message: e.to_string(),
        })?;
        let mut text = String::new();
        let _ = writeln!(
            text,
            "# A DRAFT robot profile for {}, written by `crawlgait profile` from the robot's \
             kinematic tree and collision shapes alone.",
            source.replace('\n', " ")
        );
        let _ = writeln!(
            text,
            "# Review every joint and point before you rely on it (see the README's \"Bring \
             your own robot\"). Findings:"
        );
        for finding in &self.findings {
            for (i, line) in finding.lines().enumerate() {
                let _ = writeln!(text, "#{} {line}", if i == 0 { " -" } else { "  " });
            }
        }
        text.push('\n');
        text.push_str(&body);
        Ok(text)
    }
}

/// Drafts a profile for `robot` (see the module documentation for how each part is found).
pub fn draft_profile(robot: &RobotModel) -> Result<ProfileDraft> {
    Drafter::new(robot).run()
}

/// A collision shape placed in the world (zero pose).
#[derive(Debug, Clone, Copy)]
struct Placed {
    shape: Shape,
    placement: IsometryMatrix3<f64>,
}

impl Placed {
    fn volume(&self) -> f64 {
        match self.shape {
            Shape::Box { half_extents: h } => 8.0 * h[0] * h[1] * h[2],
            Shape::Sphere { radius } => 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
            Shape::Cylinder { radius, length } => std::f64::consts::PI * radius * radius * length,
        }
    }

    /// The largest `p . u` over the shape's points `p` (world), `u` a unit vector.
    fn support(&self, u: &Vector3<f64>) -> f64 {
        let r = self.placement.rotation.matrix();
        let centre = self.placement.translation.vector.dot(u);
        match self.shape {
            Shape::Box { half_extents } => {
                centre
                    + (0..3)
                        .map(|k| half_extents[k] * r.column(k).dot(u).abs())
                        .sum::<f64>()
            }
            Shape::Sphere { radius } => centre + radius,
            Shape::Cylinder { radius, length } => {
                let along = r.column(2).dot(u);
                centre + 0.5 * length * along.abs() + radius * (1.0 - along * along).max(0.0).sqrt()
            }
        }
    }

    /// The shape's longest axis (world, unit): a cylinder's axis, a box's longest edge.
    fn long_axis(&self) -> Option<Vector3<f64>> {
        let r = self.placement.rotation.matrix();
        match self.shape {
            Shape::Box { half_extents: h } => {
                let k = (0..3).fold(0, |best, k| if h[k] > h[best] { k } else { best });
                Some(r.column(k).into_owned())
            }
            Shape::Cylinder { .. } => Some(r.column(2).into_owned()),
            Shape::Sphere { .. } => None,
        }
    }
}

/// The largest support of a set of shapes along `u`.
fn support(shapes: &[Placed], u: &Vector3<f64>) -> f64 {
    shapes
        .iter()
        .map(|s| s.support(u))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// An axis-aligned box (in the draft frame).
#[derive(Debug, Clone, Copy)]
struct Bounds {
    min: Vector3<f64>,
    max: Vector3<f64>,
}

impl Bounds {
    fn centre(&self) -> Vector3<f64> {
        0.5 * (self.min + self.max)
    }
}

/// Angle (degrees) between the line of `axis` and the y axis.
fn degrees_off_y(axis: &Vector3<f64>) -> f64 {
    (axis.y.abs() / axis.norm()).min(1.0).acos().to_degrees()
}

/// Angle (degrees) between the lines of `a` and `b`.
fn degrees_between_lines(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    (a.dot(b).abs() / (a.norm() * b.norm()))
        .min(1.0)
        .acos()
        .to_degrees()
}

fn round(x: f64) -> f64 {
    (x * ROUNDING_STEPS_PER_M).round() / ROUNDING_STEPS_PER_M
}

fn fmt_vector(v: &Vector3<f64>) -> String {
    format!("({:.3}, {:.3}, {:.3})", v.x, v.y, v.z)
}

/// One leg as found.
struct Leg {
    foot: usize,
    /// Hip, knee, ankle.
    pitch: [usize; 3],
}

/// One arm as found.
struct Arm {
    shoulder_pitch: usize,
    shoulder_roll: usize,
    elbow_yaw: usize,
    elbow_roll: usize,
    wrist_yaw: Option<usize>,
    /// The elbow and wrist points on the forearm axis (draft frame).
    elbow: Vector3<f64>,
    wrist: Vector3<f64>,
    /// The forearm's radius about that axis (m).
    radius: f64,
    /// The body the forearm points are given on.
    forearm_body: usize,
}

/// The drafting state: the robot in its zero pose, the heading, the frames and findings so far.
struct Drafter<'a> {
    robot: &'a RobotModel,
    ws: Workspace,
    /// +1 when x is forward, -1 when the root frame is turned half a turn (x backward).
    heading: f64,
    findings: Vec<String>,
    frames: BTreeMap<String, ProfileFrame>,
}

impl<'a> Drafter<'a> {
    fn new(robot: &'a RobotModel) -> Self {
        Self {
            robot,
            ws: zero_pose(robot),
            heading: 1.0,
            findings: Vec::new(),
            frames: BTreeMap::new(),
        }
    }

    fn missing(&self, what: String) -> Error {
        Error::ProfileDraft {
            source_name: self.robot.source().to_string(),
            robot: self.robot.name().to_string(),
            missing: what,
        }
    }

    /// World to draft frame (and back: the map is its own inverse).
    fn draft(&self, v: Vector3<f64>) -> Vector3<f64> {
        Vector3::new(self.heading * v.x, self.heading * v.y, v.z)
    }

    fn joint_name(&self, j: usize) -> &'a str {
        &self.robot.joints()[j].name
    }

    fn body_name(&self, b: usize) -> &'a str {
        &self.robot.bodies()[b].name
    }

    fn joint_names(&self, joints: &[usize]) -> String {
        joints
            .iter()
            .map(|&j| self.joint_name(j))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// A joint's origin (draft frame).
    fn origin(&self, j: usize) -> Vector3<f64> {
        self.draft(self.ws.joint_origins[j].coords)
    }

    /// A joint's axis (draft frame).
    fn axis(&self, j: usize) -> Vector3<f64> {
        self.draft(self.ws.joint_axes[j])
    }

    fn body_origin(&self, b: usize) -> Vector3<f64> {
        self.draft(self.ws.body_placements[b].translation.vector)
    }

    fn turns(&self, j: usize) -> bool {
        self.robot.joints()[j].kind != JointKind::Prismatic
    }

    fn is_leaf(&self, b: usize) -> bool {
        b != 0 && !self.robot.joints().iter().any(|j| j.parent_body == b)
    }

    /// The collision shapes of `bodies`, placed in the world; with `main_only`, without those
    /// much smaller than the largest.
    fn shapes(&self, bodies: &[usize], main_only: bool) -> Vec<Placed> {
        let all: Vec<Placed> = self
            .robot
            .collisions()
            .iter()
            .filter(|c| bodies.contains(&c.body))
            .map(|c| Placed {
                shape: c.shape,
                placement: self.ws.body_placements[c.body] * c.placement,
            })
            .collect();
        if !main_only {
            return all;
        }
        let largest = all.iter().map(Placed::volume).fold(0.0, f64::max);
        all.into_iter()
            .filter(|s| s.volume() >= MIN_SHAPE_VOLUME_FRACTION * largest)
            .collect()
    }

    /// The bounds (draft frame) of shapes.
    fn bounds(&self, shapes: &[Placed]) -> Bounds {
        let mut min = Vector3::zeros();
        let mut max = Vector3::zeros();
        for k in 0..3 {
            let mut e = Vector3::zeros();
            e[k] = 1.0;
            let u = self.draft(e);
            max[k] = support(shapes, &u);
            min[k] = -support(shapes, &-u);
        }
        Bounds { min, max }
    }

    /// The main shapes of `body`, or an error naming it as `role`.
    fn main_shapes_of(&self, body: usize, role: &str) -> Result<Vec<Placed>> {
        let shapes = self.shapes(&[body], true);
        if shapes.is_empty() {
            return Err(self.missing(format!(
                "the {role} (link {}) has no collision shape to place its contact points on \
                 (its meshes were not found? load the robot with --shapes-from-inertia, or add \
                 primitive <collision> shapes)",
                self.body_name(body)
            )));
        }
        Ok(shapes)
    }

    /// The lowest world z of a body: of its shapes, else of its origin.
    fn lowest_z(&self, b: usize) -> f64 {
        let shapes = self.shapes(&[b], false);
        if shapes.is_empty() {
            self.ws.body_placements[b].translation.vector.z
        } else {
            -support(&shapes, &-Vector3::z())
        }
    }

    /// Adds a named point on body `body` at `point` (draft frame), under a name the robot does
    /// not use; returns the name.
    fn add_frame(&mut self, name: &str, body: usize, point: Vector3<f64>) -> String {
        let local = self.ws.body_placements[body].inverse() * Point3::from(self.draft(point));
        self.add_local_frame(name, body, local.coords.map(round))
    }

    fn add_local_frame(&mut self, name: &str, body: usize, local: Vector3<f64>) -> String {
        let mut unique = name.to_string();
        while self.robot.frame_id(&unique).is_ok() || self.frames.contains_key(&unique) {
            unique.push_str("_draft");
        }
        self.frames.insert(
            unique.clone(),
            ProfileFrame {
                link: self.body_name(body).to_string(),
                xyz_m: [local.x, local.y, local.z],
                radius_m: None,
            },
        );
        unique
    }

    /// The world position of a drafted frame.
    fn frame_world(&self, name: &str) -> Vector3<f64> {
        let f = &self.frames[name];
        let body = self
            .robot
            .bodies()
            .iter()
            .position(|b| b.name == f.link)
            .unwrap_or(0);
        (self.ws.body_placements[body] * Point3::new(f.xyz_m[0], f.xyz_m[1], f.xyz_m[2])).coords
    }

    fn run(mut self) -> Result<ProfileDraft> {
        let legs = self.legs()?;
        let leg_joints: BTreeSet<usize> = legs
            .iter()
            .flat_map(|l| self.robot.supporting_joints(l.foot).iter().copied())
            .collect();
        let (arms, trunk) = self.arms(&legs, &leg_joints)?;
        let mut profile = self.profile(&legs, &arms, trunk)?;
        profile.frames = std::mem::take(&mut self.frames);
        Ok(ProfileDraft {
            profile,
            findings: self.findings,
        })
    }

    /// The profile from the legs and arms; adds the contact frames.
    fn profile(&mut self, legs: &[Leg; 2], arms: &[Arm; 2], trunk: usize) -> Result<RobotProfile> {
        let robot = self.robot;
        let prefix = ["l", "r"];
        let side_name = ["left", "right"];
        // Toes: the front bottom edge of each foot.
        let mut toe_center = Vec::new();
        let mut toes = Vec::new();
        for side in 0..2 {
            let foot = legs[side].foot;
            let b = self.bounds(&self.main_shapes_of(foot, &format!("{} foot", side_name[side]))?);
            let (front, bottom, middle) = (b.max.x, b.min.z, b.centre().y);
            let half = TOE_WIDTH_FRACTION * 0.5 * (b.max.y - b.min.y);
            let p = prefix[side];
            toe_center.push(self.add_frame(
                &format!("{p}_toe"),
                foot,
                Vector3::new(front, middle, bottom),
            ));
            toes.push(vec![
                self.add_frame(
                    &format!("{p}_toe_left"),
                    foot,
                    Vector3::new(front, middle + half, bottom),
                ),
                self.add_frame(
                    &format!("{p}_toe_right"),
                    foot,
                    Vector3::new(front, middle - half, bottom),
                ),
            ]);
        }
        self.findings.push(format!(
            "toes: on the front bottom edge of each foot's collision shapes, the middle and \
             {TOE_WIDTH_FRACTION} of the half width to either side"
        ));
        // Forearms.
        let mut forearms = Vec::new();
        for (side, arm) in arms.iter().enumerate() {
            let p = prefix[side];
            forearms.push(vec![
                self.add_frame(&format!("{p}_elbow_contact"), arm.forearm_body, arm.elbow),
                self.add_frame(&format!("{p}_wrist_contact"), arm.forearm_body, arm.wrist),
            ]);
        }
        let radius = arms[0].radius.min(arms[1].radius);
        // Knees: the front of the shin at the knee.
        let mut knees = Vec::new();
        for side in 0..2 {
            let knee = legs[side].pitch[1];
            let shin = robot.joints()[knee].child_body;
            let b = self.bounds(&self.main_shapes_of(shin, &format!("{} shin", side_name[side]))?);
            let o = self.origin(knee);
            knees.push(self.add_frame(
                &format!("{}_knee_contact", prefix[side]),
                shin,
                Vector3::new(b.max.x, o.y, o.z),
            ));
        }
        // The trunk: the front centre and lower front corners of its shapes.
        let b = self.bounds(&self.main_shapes_of(trunk, "trunk")?);
        let chest = self.add_frame(
            "chest_contact",
            trunk,
            Vector3::new(b.max.x, b.centre().y, b.centre().z),
        );
        let trunk_edge = vec![
            self.add_frame(
                "chest_bottom_left",
                trunk,
                Vector3::new(b.max.x, b.max.y, b.min.z),
            ),
            self.add_frame(
                "chest_bottom_right",
                trunk,
                Vector3::new(b.max.x, b.min.y, b.min.z),
            ),
        ];
        self.findings.push(format!(
            "knees on the front of the shins at the knee joints; chest at the front centre of \
             the trunk's ({}) collision shapes, trunk edge at their lower front corners",
            self.body_name(trunk)
        ));
        let trunk_spheres = self.trunk_spheres(legs);
        let spacing = self.forearm_spacing(arms);
        let method = self.arm_method(arms, &forearms);
        let planar_joint = |i: usize| PlanarJoint {
            left: self.joint_name(legs[0].pitch[i]).to_string(),
            right: self.joint_name(legs[1].pitch[i]).to_string(),
            sign: None,
            offset_deg: None,
        };
        let arm_joints = |a: &Arm| ArmJoints {
            shoulder_roll: self.joint_name(a.shoulder_roll).to_string(),
            elbow_yaw: self.joint_name(a.elbow_yaw).to_string(),
            elbow_roll: self.joint_name(a.elbow_roll).to_string(),
            wrist_yaw: a.wrist_yaw.map(|j| self.joint_name(j).to_string()),
        };
        let planar = PlanarJoints {
            ankle: planar_joint(2),
            knee: planar_joint(1),
            hip: planar_joint(0),
            shoulder: PlanarJoint {
                left: self.joint_name(arms[0].shoulder_pitch).to_string(),
                right: self.joint_name(arms[1].shoulder_pitch).to_string(),
                sign: None,
                offset_deg: None,
            },
        };
        let arm = ArmProfile {
            method,
            palm: Palm::Down,
            forearm_spacing_m: spacing,
            left: arm_joints(&arms[0]),
            right: arm_joints(&arms[1]),
        };
        let fixed_joints_deg = self.fixed_joints(&planar, &arm);
        let [toes_left, toes_right]: [Vec<String>; 2] =
            toes.try_into().map_err(|_| self.missing("toes".into()))?;
        let [forearms_left, forearms_right]: [Vec<String>; 2] = forearms
            .try_into()
            .map_err(|_| self.missing("forearms".into()))?;
        let name = if robot.name().trim().is_empty() {
            "robot (draft)".to_string()
        } else {
            format!("{} (draft)", robot.name())
        };
        Ok(RobotProfile {
            name,
            planar,
            arm,
            contacts: ContactProfile {
                toe_center: sides(toe_center),
                toes: Sides {
                    left: toes_left,
                    right: toes_right,
                },
                forearms: Sides {
                    left: forearms_left,
                    right: forearms_right,
                },
                forearm_radius_m: radius,
                knees: sides(knees),
                chest,
                trunk_edge,
                trunk_spheres,
                hand_tips: None,
            },
            fixed_joints_deg,
            frames: BTreeMap::new(),
            shapes: Vec::new(),
            grid: None,
        })
    }

    /// The centres of the largest sphere on each hip (the bodies between the trunk and the hip
    /// pitch joint), when both hips have one.
    fn trunk_spheres(&mut self, legs: &[Leg; 2]) -> Vec<String> {
        let robot = self.robot;
        let mut found = Vec::new();
        for (side, leg) in legs.iter().enumerate() {
            let path = robot.supporting_joints(leg.foot);
            let hip_bodies: Vec<usize> = path
                .iter()
                .take_while(|&&j| j != leg.pitch[0])
                .map(|&j| robot.joints()[j].child_body)
                .collect();
            let sphere = robot
                .collisions()
                .iter()
                .filter(|c| hip_bodies.contains(&c.body))
                .filter_map(|c| match c.shape {
                    Shape::Sphere { radius } => Some((c, radius)),
                    _ => None,
                })
                .max_by(|a, b| a.1.total_cmp(&b.1));
            match sphere {
                Some((c, _)) => found.push((side, c.body, c.placement.translation.vector)),
                None => {
                    self.findings.push(
                        "trunk spheres: none (no sphere shape on the hips between the trunk and \
                         the hip pitch joints)"
                            .into(),
                    );
                    return Vec::new();
                }
            }
        }
        let names: Vec<String> = found
            .into_iter()
            .map(|(side, body, centre)| {
                self.add_local_frame(&format!("{}_hip_contact", ["l", "r"][side]), body, centre)
            })
            .collect();
        self.findings.push(format!(
            "trunk spheres: the centres of the hips' sphere shapes ({})",
            names.join(", ")
        ));
        names
    }

    /// Every joint the crawl does not move (and that follows no other), at 0 degrees.
    fn fixed_joints(&mut self, planar: &PlanarJoints, arm: &ArmProfile) -> BTreeMap<String, f64> {
        let mut used: BTreeSet<&str> = BTreeSet::new();
        for j in planar.in_order() {
            used.insert(&j.left);
            used.insert(&j.right);
        }
        for a in [&arm.left, &arm.right] {
            used.extend([&a.shoulder_roll, &a.elbow_yaw, &a.elbow_roll].map(String::as_str));
            used.extend(a.wrist_yaw.as_deref());
        }
        let fixed: BTreeMap<String, f64> = self
            .robot
            .joints()
            .iter()
            .filter(|j| j.mimic.is_none() && !used.contains(j.name.as_str()))
            .map(|j| (j.name.clone(), 0.0))
            .collect();
        let names: Vec<&str> = fixed.keys().map(String::as_str).collect();
        self.findings.push(format!(
            "held at 0 deg (fixed_joints_deg; mimic joints follow their leader): {}",
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        ));
        fixed
    }
}

/// The first two of `v` as left and right.
fn sides(v: Vec<String>) -> Sides<String> {
    let mut it = v.into_iter();
    Sides {
        left: it.next().unwrap_or_default(),
        right: it.next().unwrap_or_default(),
    }
}
