//! Robot profiles: how the planar projected-profile model maps onto a robot, as data.
//!
//! A profile (TOML, people edit it; degrees and metres) names the joints that play the planar
//! angles theta2..theta5, the arm joints and how they are solved, the contact frames, the arm
//! spacing and every other joint's fixed value. The Nao's profile is embedded
//! ([`RobotProfile::nao`]); another humanoid needs only its URDF and a profile.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use nalgebra::{IsometryMatrix3, Rotation3, Translation3};
use serde::{Deserialize, Serialize};

use crate::model::{Collision, Frame, RobotModel, Shape};
use crate::units::deg_to_rad;
use crate::{Error, Result};

/// The embedded Nao profile text.
pub const NAO_PROFILE: &str = include_str!("../../profiles/nao.toml");

/// A value for each side of the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sides<T> {
    /// The robot's left (+y).
    pub left: T,
    /// The robot's right (-y).
    pub right: T,
}

/// One planar joint (theta2..theta5) on both sides, with optional explicit sign and offset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanarJoint {
    /// Left joint name.
    pub left: String,
    /// Right joint name.
    pub right: String,
    /// `joint = sign * (theta - offset)`; derived from the zero pose when omitted (+1 or -1).
    #[serde(default)]
    pub sign: Option<f64>,
    /// Planar angle (degrees) at which the joint reads zero; derived when omitted.
    #[serde(default)]
    pub offset_deg: Option<f64>,
}

/// The four planar joints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanarJoints {
    /// theta2.
    pub ankle: PlanarJoint,
    /// theta3.
    pub knee: PlanarJoint,
    /// theta4.
    pub hip: PlanarJoint,
    /// theta5.
    pub shoulder: PlanarJoint,
}

impl PlanarJoints {
    /// theta2..theta5 in order.
    pub fn in_order(&self) -> [&PlanarJoint; 4] {
        [&self.ankle, &self.knee, &self.hip, &self.shoulder]
    }
}

/// How the arm joints after the shoulder pitch are found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArmMethod {
    /// Closed form for a Nao-like arm (roll about z, yaw about the upper arm's x, roll about z).
    Nao,
    /// Damped least squares on the 3-D model: any arm.
    Numerical,
}

/// One arm's joints after the shoulder pitch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmJoints {
    /// Shoulder roll (splays the arm).
    pub shoulder_roll: String,
    /// Elbow yaw (about the upper arm).
    pub elbow_yaw: String,
    /// Elbow roll (bends the elbow).
    pub elbow_roll: String,
    /// Wrist yaw (about the forearm); when given, it levels the hand on the floor.
    #[serde(default)]
    pub wrist_yaw: Option<String>,
}

/// Which way up the wrist yaw joints level the hands on the floor.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Palm {
    /// The hand's local z up (palm down on the Nao).
    #[default]
    Down,
    /// Half a turn from `down`: for a wrist whose limits cannot level the hand the other way
    /// (Romeo's wrist roll stops 60 deg short of it).
    Up,
}

impl Palm {
    fn is_down(&self) -> bool {
        *self == Palm::Down
    }
}

/// The arm section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmProfile {
    /// Closed form or numerical.
    pub method: ArmMethod,
    /// Which way up the wrist yaw joints level the hands (`down` when omitted). A wrist that
    /// cannot level its hand this way within its limits is held at the limit, and `crawlgait
    /// pose` says so.
    #[serde(default, skip_serializing_if = "Palm::is_down")]
    pub palm: Palm,
    /// Forearm-to-forearm distance d_f (m), elbow axis to elbow axis.
    pub forearm_spacing_m: f64,
    /// Left arm joints.
    pub left: ArmJoints,
    /// Right arm joints.
    pub right: ArmJoints,
}

/// Contact frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactProfile {
    /// The planar toe point of each foot.
    pub toe_center: Sides<String>,
    /// Toe points that touch the floor.
    pub toes: Sides<Vec<String>>,
    /// Points on each forearm's axis, the elbow first; the contact is `forearm_radius_m` below.
    pub forearms: Sides<Vec<String>>,
    /// Radius of the forearm around those points (m).
    pub forearm_radius_m: f64,
    /// Knee contact frames (open-chain phase).
    pub knees: Sides<String>,
    /// Chest contact frame (open-chain phase).
    pub chest: String,
    /// The points the prone trunk rests on in the crawl cycle when tilted head up: frames on the
    /// lower front edge of the torso (e.g. its two corners). Empty: the robot cannot run the
    /// cycle (`gait::cycle` says so).
    #[serde(default)]
    pub trunk_edge: Vec<String>,
    /// Frames at the centres of spheres rigid with the trunk (the hips of the Nao) that carry it
    /// when tilted further; the contact is the sphere's radius below. Optional.
    #[serde(default)]
    pub trunk_spheres: Vec<String>,
    /// A point at the far end of each hand (or forearm) on its axis, the contact
    /// `forearm_radius_m` below it: what an arm stands on in the crawl cycle while the trunk
    /// turns above it and the other arm moves forward (the elbow lifts, the forearm pivots about
    /// it). Optional: without it the forearm's last point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hand_tips: Option<Sides<String>>,
}

/// A named point (a frame) on a link, in the link's frame: what a contact, a trunk support or a
/// resting sphere's centre can be when the URDF has no frame there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileFrame {
    /// The URDF link it is fixed to.
    pub link: String,
    /// Its position in the link's frame (m).
    pub xyz_m: [f64; 3],
    /// For a resting sphere's centre (`contacts.trunk_spheres`): the sphere's radius (m), used
    /// when no sphere collision shape is centred there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
}

/// A primitive collision shape on a link, for links the URDF gives no usable collision
/// geometry (meshes that are not shipped). Exactly one of `box_m`, `sphere_radius_m` or
/// `cylinder_m` (radius, length; along the shape's z axis).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileShape {
    /// The URDF link.
    pub link: String,
    /// The shape's centre in the link's frame (m).
    #[serde(default)]
    pub xyz_m: [f64; 3],
    /// Its orientation, URDF roll-pitch-yaw (degrees).
    #[serde(default)]
    pub rpy_deg: [f64; 3],
    /// A box's full edge lengths (m).
    #[serde(default)]
    pub box_m: Option<[f64; 3]>,
    /// A sphere's radius (m).
    #[serde(default)]
    pub sphere_radius_m: Option<f64>,
    /// A cylinder's radius and length (m).
    #[serde(default)]
    pub cylinder_m: Option<[f64; 2]>,
}

impl ProfileShape {
    /// The shape, checked: exactly one kind, positive finite sizes.
    fn shape(&self, index: usize) -> Result<Shape> {
        let field = |name: &str| format!("shapes[{index}].{name} (link {})", self.link);
        let positive = |name: &str, v: f64| -> Result<f64> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(Error::invalid_parameter(
                    field(name),
                    v,
                    "must be a positive number of metres",
                ))
            }
        };
        let shape = match (self.box_m, self.sphere_radius_m, self.cylinder_m) {
            (Some(b), None, None) => Shape::Box {
                half_extents: [
                    positive("box_m", b[0])? / 2.0,
                    positive("box_m", b[1])? / 2.0,
                    positive("box_m", b[2])? / 2.0,
                ],
            },
            (None, Some(r), None) => Shape::Sphere {
                radius: positive("sphere_radius_m", r)?,
            },
            (None, None, Some([r, l])) => Shape::Cylinder {
                radius: positive("cylinder_m", r)?,
                length: positive("cylinder_m", l)?,
            },
            _ => {
                return Err(Error::invalid_parameter(
                    field("box_m|sphere_radius_m|cylinder_m"),
                    "",
                    "give exactly one of box_m, sphere_radius_m or cylinder_m",
                ));
            }
        };
        for (name, v) in [("xyz_m", self.xyz_m), ("rpy_deg", self.rpy_deg)] {
            for x in v {
                crate::error::ensure_finite(&field(name), x)?;
            }
        }
        Ok(shape)
    }
}

/// The robot's own (theta3, theta4, alpha) grid and stroke, in degrees as a profile writes them:
/// the defaults of the table, the cost and the elbow distance where no flag sets them. A
/// profile without one gets them from the robot's feasibility map
/// ([`crate::kinematics::feasibility`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileGrid {
    /// theta3 (knee): `[min, max, step]` (deg).
    pub theta3_deg: [f64; 3],
    /// theta4 (hip): `[min, max, step]` (deg).
    pub theta4_deg: [f64; 3],
    /// alpha (humerus below the floor): `[min, max, step]` (deg).
    pub alpha_deg: [f64; 3],
    /// The stroke's alpha at its start and end (deg), the start above the end.
    pub stroke_alpha_deg: [f64; 2],
}

impl ProfileGrid {
    /// Checks every value: finite, min <= max, a positive step, the stroke decreasing within
    /// [-180, 0] deg.
    pub fn validate(&self) -> Result<()> {
        for (name, [min, max, step]) in [
            ("grid.theta3_deg", self.theta3_deg),
            ("grid.theta4_deg", self.theta4_deg),
            ("grid.alpha_deg", self.alpha_deg),
        ] {
            if !(min.is_finite() && max.is_finite() && step.is_finite()) || min > max || step <= 0.0
            {
                return Err(Error::invalid_parameter(
                    name,
                    format!("[{min}, {max}, {step}]"),
                    "give [min, max, step] in degrees, finite, min <= max, step > 0",
                ));
            }
        }
        let [start, end] = self.stroke_alpha_deg;
        if !(start.is_finite() && end.is_finite() && end < start && start <= 0.0 && end >= -180.0) {
            return Err(Error::invalid_parameter(
                "grid.stroke_alpha_deg",
                format!("[{start}, {end}]"),
                "give [start, end] in degrees with -180 <= end < start <= 0",
            ));
        }
        Ok(())
    }

    /// The grid in radians.
    pub fn grid3(&self) -> Result<crate::statics::grid::Grid3> {
        let axis = |name: &str, [min, max, step]: [f64; 3]| {
            crate::statics::grid::GridAxis::from_range_named(
                name,
                deg_to_rad(min),
                deg_to_rad(max),
                deg_to_rad(step),
            )
        };
        Ok(crate::statics::grid::Grid3::new(
            axis("theta3", self.theta3_deg)?,
            axis("theta4", self.theta4_deg)?,
            axis("alpha", self.alpha_deg)?,
        ))
    }

    /// The grid as the default elbow distance's: the middle of the interval over which its
    /// every pose closes.
    pub fn elbow_distance(&self) -> super::crawl_model::ElbowDistance {
        let r = |[min, max, step]: [f64; 3]| (deg_to_rad(min), deg_to_rad(max), deg_to_rad(step));
        super::crawl_model::ElbowDistance::MiddleOfCommonInterval {
            theta3: r(self.theta3_deg),
            theta4: r(self.theta4_deg),
            alpha: r(self.alpha_deg),
        }
    }
}

/// A robot profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotProfile {
    /// Profile name.
    pub name: String,
    /// The planar joints.
    pub planar: PlanarJoints,
    /// The arms.
    pub arm: ArmProfile,
    /// The contact frames.
    pub contacts: ContactProfile,
    /// Fixed values (degrees) of joints the planar model does not set; others stay at zero.
    #[serde(default)]
    pub fixed_joints_deg: BTreeMap<String, f64>,
    /// Named points on links that the contacts may name: added to the robot's frames where it
    /// has no frame of that name; where it has one, it must lie there (to 1 um).
    #[serde(default)]
    pub frames: BTreeMap<String, ProfileFrame>,
    /// Collision shapes for links that have none in the robot's model (a URDF whose meshes are
    /// not shipped); a link that has shapes of its own keeps them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub shapes: Vec<ProfileShape>,
    /// The robot's own grid and stroke; without it they come from its feasibility map.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<ProfileGrid>,
}

impl RobotProfile {
    /// The embedded Nao profile.
    pub fn nao() -> Self {
        // The embedded profile is tested; failing to parse it is a build bug.
        #[allow(clippy::expect_used)]
        Self::from_toml_str(NAO_PROFILE, "<embedded nao profile>")
            .expect("embedded Nao profile parses (tested)")
    }

    /// Parses a profile; `source` names it in errors.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| Error::FileFormat {
            path: source.to_string(),
            line: e
                .span()
                .map(|s| text[..s.start.min(text.len())].lines().count().max(1))
                .unwrap_or(0),
            message: e.message().to_string(),
        })
    }

    /// Reads a profile file.
    pub fn from_file(path: &Path) -> Result<Self> {
        Self::from_toml_str(&crate::io::read_text(path)?, &path.display().to_string())
    }

    /// `nao` for the embedded profile, else a path.
    pub fn load(spec: &str) -> Result<Self> {
        if spec.eq_ignore_ascii_case("nao") {
            Ok(Self::nao())
        } else {
            Self::from_file(Path::new(spec))
        }
    }

    /// `robot` with this profile's frames and shapes added where it lacks them (the same model
    /// when nothing is missing). A profile frame that disagrees with the robot's frame of the
    /// same name is an error.
    pub fn complete_model(&self, robot: &Arc<RobotModel>) -> Result<Arc<RobotModel>> {
        let source = || format!("profile {}", self.name);
        let mut frames = Vec::new();
        for (name, f) in &self.frames {
            let field = format!("frames.{name}");
            for x in f.xyz_m {
                crate::error::ensure_finite(&format!("{field}.xyz_m"), x)?;
            }
            if let Some(r) = f.radius_m {
                if !(r.is_finite() && r > 0.0) {
                    return Err(Error::invalid_parameter(
                        format!("{field}.radius_m"),
                        r,
                        "must be a positive number of metres",
                    ));
                }
            }
            let link = robot.frame(robot.frame_id(&f.link).map_err(|_| {
                Error::invalid_parameter(
                    format!("{field}.link"),
                    &f.link,
                    format!(
                        "robot {} has no link of this name ({})",
                        robot.name(),
                        source()
                    ),
                )
            })?);
            let placement = link.placement
                * IsometryMatrix3::from_parts(
                    Translation3::new(f.xyz_m[0], f.xyz_m[1], f.xyz_m[2]),
                    Rotation3::identity(),
                );
            match robot.frame_id(name) {
                Ok(existing) => {
                    let e = robot.frame(existing);
                    let gap =
                        (e.placement.translation.vector - placement.translation.vector).norm();
                    if e.body != link.body || gap > 1e-6 {
                        return Err(Error::invalid_parameter(
                            field,
                            format!("{:?} on link {}", f.xyz_m, f.link),
                            format!(
                                "robot {} has a frame '{name}' elsewhere ({:.6} m away, or on \
                                 another body)",
                                robot.name(),
                                gap
                            ),
                        ));
                    }
                }
                Err(_) => frames.push(Frame {
                    name: name.clone(),
                    body: link.body,
                    placement,
                }),
            }
        }
        let mut collisions = Vec::new();
        let mut used_for: Vec<&str> = Vec::new();
        for (index, s) in self.shapes.iter().enumerate() {
            let shape = s.shape(index)?;
            let link = robot.frame(robot.frame_id(&s.link).map_err(|_| {
                Error::invalid_parameter(
                    format!("shapes[{index}].link"),
                    &s.link,
                    format!(
                        "robot {} has no link of this name ({})",
                        robot.name(),
                        source()
                    ),
                )
            })?);
            if robot.collisions().iter().any(|c| c.link == s.link) {
                continue;
            }
            let [r, p, y] = s.rpy_deg.map(deg_to_rad);
            let local = IsometryMatrix3::from_parts(
                Translation3::new(s.xyz_m[0], s.xyz_m[1], s.xyz_m[2]),
                Rotation3::from_euler_angles(r, p, y),
            );
            used_for.push(&s.link);
            collisions.push(Collision {
                link: s.link.clone(),
                body: link.body,
                placement: link.placement * local,
                shape,
            });
        }
        if frames.is_empty() && collisions.is_empty() {
            return Ok(Arc::clone(robot));
        }
        used_for.dedup();
        let note = (!used_for.is_empty()).then(|| {
            format!(
                "{} collision shapes from profile {} for links without collision geometry: {}",
                collisions.len(),
                self.name,
                used_for.join(", ")
            )
        });
        Ok(Arc::new(robot.with_additions(frames, collisions, note)?))
    }

    /// Checks every name against `model` and every number's range.
    pub fn validate(&self, model: &RobotModel) -> Result<()> {
        let bad = |field: &str, value: String, reason: &str| Error::InvalidModel {
            source_name: format!("profile {}", self.name),
            element: "profile",
            name: self.name.clone(),
            field: field.to_string(),
            value,
            reason: reason.to_string(),
        };
        if let Some(grid) = &self.grid {
            grid.validate()?;
        }
        for joint in self.planar.in_order() {
            model.joint_id(&joint.left)?;
            model.joint_id(&joint.right)?;
            if let Some(sign) = joint.sign {
                if !(sign.abs() - 1.0).abs().lt(&1e-12) {
                    return Err(bad("planar.*.sign", sign.to_string(), "a sign is +1 or -1"));
                }
            }
            if let Some(offset) = joint.offset_deg {
                crate::error::ensure_finite("planar.*.offset_deg", offset)?;
            }
        }
        for arm in [&self.arm.left, &self.arm.right] {
            for name in [&arm.shoulder_roll, &arm.elbow_yaw, &arm.elbow_roll]
                .into_iter()
                .chain(arm.wrist_yaw.as_ref())
            {
                model.joint_id(name)?;
            }
        }
        let spacing = self.arm.forearm_spacing_m;
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(bad(
                "arm.forearm_spacing_m",
                spacing.to_string(),
                "must be a positive number of metres",
            ));
        }
        let radius = self.contacts.forearm_radius_m;
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(bad(
                "contacts.forearm_radius_m",
                radius.to_string(),
                "must be a non-negative number of metres",
            ));
        }
        let c = &self.contacts;
        for side in [
            &c.forearms.left,
            &c.forearms.right,
            &c.toes.left,
            &c.toes.right,
        ] {
            if side.is_empty() {
                return Err(bad(
                    "contacts",
                    "[]".into(),
                    "every foot and forearm needs at least one contact frame",
                ));
            }
        }
        let frames = [
            &c.toe_center.left,
            &c.toe_center.right,
            &c.knees.left,
            &c.knees.right,
            &c.chest,
        ]
        .into_iter()
        .chain(c.toes.left.iter())
        .chain(c.toes.right.iter())
        .chain(c.forearms.left.iter())
        .chain(c.forearms.right.iter())
        .chain(c.trunk_edge.iter())
        .chain(c.trunk_spheres.iter())
        .chain(c.hand_tips.iter().flat_map(|h| [&h.left, &h.right]));
        for frame in frames {
            model.frame_id(frame)?;
        }
        for (name, value) in &self.fixed_joints_deg {
            model.joint_id(name)?;
            crate::error::ensure_finite(&format!("fixed_joints_deg.{name}"), *value)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nao_profile_parses_and_fits_the_nao() {
        let profile = RobotProfile::nao();
        profile.validate(&crate::model::nao()).unwrap();
        assert_eq!(profile.arm.method, ArmMethod::Nao);
    }

    /// The Nao's `[grid]` is the seed's Table 1 to the bit, as a grid and as the default
    /// elbow distance's, with the stroke -45 -> -88 deg.
    #[test]
    fn the_nao_profiles_grid_is_table_1() {
        let grid = RobotProfile::nao().grid.unwrap();
        let ours = grid.grid3().unwrap();
        let table1 = crate::statics::grid::Grid3::table1();
        for (a, b) in ours.axes().into_iter().zip(table1.axes()) {
            assert_eq!(
                (a.min.to_bits(), a.step.to_bits(), a.count),
                (b.min.to_bits(), b.step.to_bits(), b.count)
            );
        }
        assert_eq!(
            grid.elbow_distance(),
            super::super::crawl_model::ElbowDistance::table1()
        );
        assert_eq!(
            grid.stroke_alpha_deg.map(f64::to_bits),
            [-45.0f64, -88.0].map(f64::to_bits)
        );
    }

    /// A grid whose axis is reversed, whose step is not positive or whose stroke rises is refused
    /// naming the field.
    #[test]
    fn a_bad_profile_grid_is_refused_naming_the_field() {
        let good = RobotProfile::nao().grid.unwrap();
        assert!(good.validate().is_ok());
        let mut reversed = good;
        reversed.theta4_deg = [15.0, -30.0, 2.5];
        let mut zero_step = good;
        zero_step.alpha_deg[2] = 0.0;
        let mut nan = good;
        nan.theta3_deg[0] = f64::NAN;
        let mut rising = good;
        rising.stroke_alpha_deg = [-88.0, -45.0];
        for (grid, field) in [
            (reversed, "grid.theta4_deg"),
            (zero_step, "grid.alpha_deg"),
            (nan, "grid.theta3_deg"),
            (rising, "grid.stroke_alpha_deg"),
        ] {
            let message = grid.validate().unwrap_err().to_string();
            assert!(message.contains(field), "{message}");
        }
    }

    #[test]
    fn unknown_fields_and_joints_are_refused() {
        let text = NAO_PROFILE.replace("name = \"nao\"", "name = \"nao\"\ncolour = 3");
        let e = RobotProfile::from_toml_str(&text, "p.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.toml") && e.contains("colour"), "{e}");
        let text = NAO_PROFILE.replace("\"LKneePitch\"", "\"LKnee\"");
        let profile = RobotProfile::from_toml_str(&text, "p.toml").unwrap();
        let e = profile
            .validate(&crate::model::nao())
            .unwrap_err()
            .to_string();
        assert!(e.contains("LKnee"), "{e}");
    }
}
