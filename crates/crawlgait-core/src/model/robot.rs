//! The robot model: bodies, joints and frames of a kinematic tree.
//!
//! Built once (by [`crate::model::urdf`]) and never changed by algorithms. Fixed URDF joints are
//! merged into their parent body, so a *body* is a rigid group of URDF links moved by one joint;
//! every URDF link stays addressable as a [`Frame`].
//!
//! Indexing: body 0 is the root; joint `j` moves body `j + 1` (its `child_body`), and joints are
//! stored so that every joint's parent body has a smaller index than its child. A configuration
//! `q` has one entry per joint, in radians (revolute, continuous) or metres (prismatic).

use std::collections::HashMap;

use nalgebra::{IsometryMatrix3, Matrix3, Unit, Vector3};

use crate::{Error, Result};

/// What a joint allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis without limits.
    Continuous,
    /// Translation along the axis, within limits.
    Prismatic,
}

/// Joint limits as the URDF gives them.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointLimits {
    /// Lower position limit (rad or m); `-inf` for continuous joints.
    pub lower: f64,
    /// Upper position limit (rad or m); `+inf` for continuous joints.
    pub upper: f64,
    /// Effort limit (N m or N).
    pub effort: f64,
    /// Velocity limit (rad/s or m/s).
    pub velocity: f64,
}

impl JointLimits {
    /// Whether `position` lies within `[lower - tolerance, upper + tolerance]`.
    pub fn contains(&self, position: f64, tolerance: f64) -> bool {
        position >= self.lower - tolerance && position <= self.upper + tolerance
    }
}

/// A joint whose position follows another's: `q = multiplier * q_leader + offset`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mimic {
    /// Index of the joint that is followed.
    pub leader: usize,
    /// Gain.
    pub multiplier: f64,
    /// Offset (rad or m).
    pub offset: f64,
}

/// A moving joint of the tree.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Joint {
    /// Joint name (for the Nao, the NAOqi name).
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// The body this joint is attached to.
    pub parent_body: usize,
    /// The body this joint moves (always `index + 1`).
    pub child_body: usize,
    /// The joint frame in the parent body's frame (fixed URDF joints folded in).
    pub origin: IsometryMatrix3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Limits.
    pub limits: JointLimits,
    /// Set when the joint follows another one (one motor drives both).
    pub mimic: Option<Mimic>,
}

/// A rigid body: one or more URDF links welded by fixed joints.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Body {
    /// Name of the URDF link whose frame is the body frame.
    pub name: String,
    /// The joint that moves this body (`None` for the root).
    pub parent_joint: Option<usize>,
    /// Mass in kg (may be zero).
    pub mass: f64,
    /// Centre of mass in the body frame (m); zero when the mass is zero.
    pub center_of_mass: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in body axes (kg m^2).
    pub inertia: Matrix3<f64>,
}

/// A named frame attached to a body: every URDF link, and every sensor or contact frame.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Frame {
    /// The URDF link name.
    pub name: String,
    /// The body it is welded to.
    pub body: usize,
    /// The frame's placement in the body frame.
    pub placement: IsometryMatrix3<f64>,
}

/// A primitive collision or visual shape.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Shape {
    /// An axis-aligned box with the given half extents (m).
    Box {
        /// Half extents along x, y, z.
        half_extents: [f64; 3],
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A cylinder along the local z axis, centred on the origin.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Full length (m).
        length: f64,
    },
}

/// A collision shape attached to a body.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Collision {
    /// The URDF link the shape was declared in.
    pub link: String,
    /// The body it moves with.
    pub body: usize,
    /// Placement of the shape in the body frame.
    pub placement: IsometryMatrix3<f64>,
    /// The shape.
    pub shape: Shape,
}

/// A name index serialised in name order, so that a model's serialised form is reproducible
/// (the embedded Nao's `robots/nao.model.json`).
fn sorted<S: serde::Serializer>(
    map: &HashMap<String, usize>,
    serializer: S,
) -> std::result::Result<S::Ok, S::Error> {
    serde::Serialize::serialize(
        &map.iter().collect::<std::collections::BTreeMap<_, _>>(),
        serializer,
    )
}

/// An immutable rigid-body model of a robot (serialisable: the embedded Nao ships its parsed
/// form, [`crate::model::nao`]; a deserialised model is refused unless its indices are
/// consistent, so no index from a file can panic an algorithm).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(remote = "Self")]
pub struct RobotModel {
    pub(crate) name: String,
    pub(crate) source: String,
    pub(crate) bodies: Vec<Body>,
    pub(crate) joints: Vec<Joint>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) collisions: Vec<Collision>,
    #[serde(serialize_with = "sorted")]
    pub(crate) joint_index: HashMap<String, usize>,
    #[serde(serialize_with = "sorted")]
    pub(crate) frame_index: HashMap<String, usize>,
    /// For each body, the joints on the path from the root to it, root first.
    pub(crate) supporting_joints: Vec<Vec<usize>>,
    pub(crate) total_mass: f64,
    /// What the user should know about how the file was read (elements left out, meshes not
    /// found, tensors repaired).
    pub(crate) notes: Vec<String>,
    /// Per link whose inertia tensor is not physically valid, what is wrong with it.
    pub(crate) inertia_problems: Vec<String>,
}

impl serde::Serialize for RobotModel {
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        RobotModel::serialize(self, serializer)
    }
}

impl<'de> serde::Deserialize<'de> for RobotModel {
    fn deserialize<D: serde::Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        let model = RobotModel::deserialize(deserializer)?;
        model
            .check_indices()
            .map_err(|why| serde::de::Error::custom(format!("robot model: {why}")))?;
        Ok(model)
    }
}

impl RobotModel {
    /// The structure every algorithm relies on, as the URDF reader builds it: joint `j` moves
    /// body `j + 1` from a body of smaller index, every body, frame, collision, mimic leader and
    /// supporting joint index in range, and the name indices answering each name's own entry.
    fn check_indices(&self) -> std::result::Result<(), String> {
        let (nb, nj) = (self.bodies.len(), self.joints.len());
        if nb != nj + 1 {
            return Err(format!(
                "{nb} bodies for {nj} joints (needs one more body than joints)"
            ));
        }
        for (j, joint) in self.joints.iter().enumerate() {
            if joint.child_body != j + 1 || joint.parent_body > j {
                return Err(format!(
                    "joint {j} ({}) does not move body {} from a lower one",
                    joint.name,
                    j + 1
                ));
            }
            if joint.mimic.is_some_and(|m| m.leader >= nj) {
                return Err(format!(
                    "joint {j} ({}) mimics a joint out of range",
                    joint.name
                ));
            }
        }
        for (b, body) in self.bodies.iter().enumerate() {
            if body.parent_joint != b.checked_sub(1) {
                return Err(format!(
                    "body {b} ({}) has the wrong parent joint",
                    body.name
                ));
            }
        }
        if let Some(f) = self.frames.iter().find(|f| f.body >= nb) {
            return Err(format!("frame {} on body {} out of range", f.name, f.body));
        }
        if let Some(c) = self.collisions.iter().find(|c| c.body >= nb) {
            return Err(format!(
                "collision of {} on body {} out of range",
                c.link, c.body
            ));
        }
        if self.supporting_joints.len() != nb
            || self.supporting_joints.iter().flatten().any(|&j| j >= nj)
        {
            return Err("supporting joints out of range".to_string());
        }
        let names_match = |index: &HashMap<String, usize>, names: Vec<&str>| {
            index.len() == names.len()
                && index
                    .iter()
                    .all(|(name, &i)| names.get(i) == Some(&name.as_str()))
        };
        if !names_match(
            &self.joint_index,
            self.joints.iter().map(|j| j.name.as_str()).collect(),
        ) {
            return Err("the joint name index does not match the joints".to_string());
        }
        if !names_match(
            &self.frame_index,
            self.frames.iter().map(|f| f.name.as_str()).collect(),
        ) {
            return Err("the frame name index does not match the frames".to_string());
        }
        Ok(())
    }
}

impl RobotModel {
    /// The robot's name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Where the model came from (a path, or `<embedded nao>`).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The bodies; body 0 is the root.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// The moving joints, in configuration order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// All named frames.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// What the user should know about how the robot's file was read: elements left out,
    /// collision meshes not found, inertia tensors repaired. Empty for the embedded Nao.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// Per link whose inertia tensor is not physically valid (and was not repaired), what is
    /// wrong with it. Kinematics and statics do not use inertia tensors.
    pub fn inertia_problems(&self) -> &[String] {
        &self.inertia_problems
    }

    /// Fails unless every inertia tensor is physically valid: for `purpose`s whose results
    /// depend on them (simulation, inverse dynamics).
    pub fn require_valid_inertia(&self, purpose: &str) -> Result<()> {
        if self.inertia_problems.is_empty() {
            Ok(())
        } else {
            Err(Error::InvalidInertia {
                source_name: self.source.clone(),
                purpose: purpose.to_string(),
                problems: self.inertia_problems.clone(),
            })
        }
    }

    /// This model with more named frames and collision shapes (a robot profile's contact
    /// points and the shapes of links the URDF gave none); `note` is added to [`Self::notes`].
    /// A frame whose name exists already is an error.
    pub fn with_additions(
        &self,
        frames: Vec<Frame>,
        collisions: Vec<Collision>,
        note: Option<String>,
    ) -> Result<RobotModel> {
        let mut model = self.clone();
        for frame in frames {
            if model.frame_index.contains_key(&frame.name) || frame.body >= model.bodies.len() {
                return Err(Error::invalid_parameter(
                    "frame",
                    &frame.name,
                    "a frame of this name exists already (or its body does not)",
                ));
            }
            model
                .frame_index
                .insert(frame.name.clone(), model.frames.len());
            model.frames.push(frame);
        }
        model.collisions.extend(collisions);
        model.notes.extend(note);
        Ok(model)
    }

    /// The collision shapes.
    pub fn collisions(&self) -> &[Collision] {
        &self.collisions
    }

    /// Number of configuration variables (one per moving joint, mimic joints included).
    pub fn nq(&self) -> usize {
        self.joints.len()
    }

    /// Degrees of freedom: moving joints that do not mimic another joint.
    pub fn degrees_of_freedom(&self) -> usize {
        self.joints.iter().filter(|j| j.mimic.is_none()).count()
    }

    /// Sum of all masses (kg).
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// The joints on the path from the root to `body`, root first.
    pub fn supporting_joints(&self, body: usize) -> &[usize] {
        &self.supporting_joints[body]
    }

    /// Index of the joint called `name`.
    pub fn joint_id(&self, name: &str) -> Result<usize> {
        self.joint_index
            .get(name)
            .copied()
            .ok_or_else(|| Error::Unknown {
                kind: "joint",
                name: name.to_string(),
                known: self
                    .joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Index of the frame (URDF link) called `name`.
    pub fn frame_id(&self, name: &str) -> Result<usize> {
        self.frame_index
            .get(name)
            .copied()
            .ok_or_else(|| Error::Unknown {
                kind: "frame",
                name: name.to_string(),
                known: String::new(),
            })
    }

    /// The frame with index `id`.
    pub fn frame(&self, id: usize) -> &Frame {
        &self.frames[id]
    }

    /// The zero configuration, with mimic joints at their offsets.
    pub fn neutral_configuration(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq()];
        self.enforce_mimic(&mut q);
        q
    }

    /// Sets every mimic joint from its leader.
    pub fn enforce_mimic(&self, q: &mut [f64]) {
        for (j, joint) in self.joints.iter().enumerate() {
            if let Some(m) = joint.mimic {
                q[j] = m.multiplier * q[m.leader] + m.offset;
            }
        }
    }

    /// Checks a configuration's length and that every entry is finite.
    pub fn check_configuration(&self, q: &[f64]) -> Result<()> {
        if q.len() != self.nq() {
            return Err(Error::Dimension {
                what: format!("configuration of {}", self.name),
                expected: self.nq(),
                actual: q.len(),
            });
        }
        for (joint, &value) in self.joints.iter().zip(q) {
            crate::error::ensure_finite(&joint.name, value)?;
        }
        Ok(())
    }

    /// Names of the joints whose position in `q` lies outside their limits by more than
    /// `tolerance`.
    pub fn limit_violations(&self, q: &[f64], tolerance: f64) -> Vec<String> {
        self.joints
            .iter()
            .zip(q)
            .filter(|(joint, value)| !joint.limits.contains(**value, tolerance))
            .map(|(joint, _)| joint.name.clone())
            .collect()
    }

    /// Per-joint torques folded onto the motors that produce them: a mimic joint's torque is
    /// added (times its multiplier) to its leader's, and the follower's entry becomes zero.
    pub fn fold_mimic_torques(&self, tau: &mut [f64]) {
        for (j, joint) in self.joints.iter().enumerate() {
            if let Some(m) = joint.mimic {
                tau[m.leader] += m.multiplier * tau[j];
                tau[j] = 0.0;
            }
        }
    }
}
