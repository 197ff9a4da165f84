//! Robot profiles: how the planar projected-profile model maps onto a robot, as data.
//!
//! A profile (TOML, people edit it; degrees and metres) names the joints that play the planar
//! angles theta2..theta5, the arm joints and how they are solved, the contact frames, the arm
//! spacing and every other joint's fixed value. The Nao's profile is embedded
//! ([`RobotProfile::nao`]); another humanoid needs only its URDF and a profile.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::model::RobotModel;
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

/// The arm section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmProfile {
    /// Closed form or numerical.
    pub method: ArmMethod,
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
        .chain(c.trunk_spheres.iter());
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
