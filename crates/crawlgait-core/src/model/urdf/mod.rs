//! Building a [`RobotModel`] from URDF text.
//!
//! Reading is tolerant of what ROS and the model collections ship and strict about every value
//! crawlgait uses. A pre-pass ([`super::urdf_sanitize`]) keeps only the elements read here and
//! notes what it leaves out (vendor extensions, namespaced elements, a `<mesh>` without a file
//! name); `<visual>` elements, materials, `<dynamics>`, `<calibration>`, `<safety_controller>`,
//! transmissions and Gazebo tags are ignored without a note. What is read: links' `<inertial>`
//! (mass, origin, inertia), `<collision>` boxes, spheres, cylinders and capsules (capsules become
//! cylinders of the same radius and total length) and meshes (STL, OBJ, COLLADA, read when the
//! file is found: `package://` paths are looked up in the URDF's ancestor folders and
//! `ROS_PACKAGE_PATH`, relative paths from the URDF's folder; each mesh becomes the smallest box or
//! cylinder that bounds its vertices, [`super::mesh`]); joints of type revolute, continuous,
//! prismatic and fixed with origin, axis, limit and mimic. Floating, planar and spherical joints
//! are refused.
//!
//! Every value is checked, and every problem of a file is reported at once
//! ([`Error::UrdfProblems`]): a malformed document, an unknown parent or child link, a link with
//! two parents, several roots or a cycle, a negative or non-finite mass, a non-finite number, a
//! zero axis, or `lower > upper`, each naming the element, the field and the value.
//!
//! An inertia tensor that is not physically valid (not positive semi-definite, or principal
//! moments that break the triangle inequality) cannot change kinematics or statics, so it is a
//! note here ([`RobotModel::inertia_problems`]) and an error only where it would change a result
//! ([`RobotModel::require_valid_inertia`]: simulation, inverse dynamics). With
//! [`UrdfOptions::repair_inertia`] each such tensor is replaced by the nearest valid one
//! ([`nearest_valid_inertia`]) and a note says by how much it changed.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Unit, Vector3};

use super::robot::{Body, Collision, Frame, Joint, JointKind, JointLimits, Mimic, RobotModel};
use crate::{Error, Result};
use collision::describe_shape;

mod collision;

pub use super::inertia::{inertia_box, inertia_problem, nearest_valid_inertia};
pub use super::mesh_path::resolve_mesh_path;

/// How a URDF is read.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct UrdfOptions {
    /// Replace every physically invalid inertia tensor by the nearest valid one (with a note
    /// stating the change) instead of recording it as a problem.
    pub repair_inertia: bool,
    /// For a link whose collision meshes cannot be found or read, a box of the link's mass and
    /// inertia (uniform density, principal axes, at the centre of mass) with a note.
    pub shapes_from_inertia: bool,
    /// What a COLLADA mesh's `<up_axis>` does ([`super::mesh::UpAxisHandling`]; by default it is
    /// ignored, as rviz, Pinocchio and Gazebo do).
    pub collada_up_axis: super::mesh::UpAxisHandling,
}

/// Parses URDF text. `source_name` names the file in error messages; mesh files are not looked
/// for (there is no folder to look in).
pub fn from_urdf_str(text: &str, source_name: &str) -> Result<RobotModel> {
    from_urdf_str_with(text, source_name, None, UrdfOptions::default())
}

/// Parses URDF text; relative and `package://` mesh paths are looked up from `folder`.
pub fn from_urdf_str_with(
    text: &str,
    source_name: &str,
    folder: Option<&Path>,
    options: UrdfOptions,
) -> Result<RobotModel> {
    let sanitized = super::urdf_sanitize::sanitize(text, source_name)?;
    let robot = urdf_rs::read_from_string(&sanitized.text).map_err(|e| Error::UrdfSyntax {
        source_name: source_name.to_string(),
        message: e.to_string(),
    })?;
    let builder = Builder {
        source: source_name,
        folder,
        options,
        problems: std::cell::RefCell::new(Vec::new()),
        notes: std::cell::RefCell::new(sanitized.notes),
        meshes_read: std::cell::Cell::new(0),
        meshes_missing: std::cell::RefCell::new(Vec::new()),
    };
    builder.build(&robot)
}

/// Reads and parses a URDF file.
pub fn from_urdf_file(path: &Path) -> Result<RobotModel> {
    from_urdf_file_with(path, UrdfOptions::default())
}

/// Reads and parses a URDF file with `options`.
pub fn from_urdf_file_with(path: &Path, options: UrdfOptions) -> Result<RobotModel> {
    let text = crate::io::read_text(path)?;
    from_urdf_str_with(&text, &path.display().to_string(), path.parent(), options)
}

struct Builder<'a> {
    source: &'a str,
    /// Where relative and `package://` mesh paths are looked up from.
    folder: Option<&'a Path>,
    options: UrdfOptions,
    /// Every problem found so far; the build fails with all of them.
    problems: std::cell::RefCell<Vec<Error>>,
    /// What the user should know about the file (things left out, meshes not found, repairs).
    notes: std::cell::RefCell<Vec<String>>,
    /// How many collision meshes were read and bounded.
    meshes_read: std::cell::Cell<usize>,
    /// Per collision mesh that was not found: its link, and where it was looked for.
    meshes_missing: std::cell::RefCell<Vec<(String, String)>>,
}

/// A link's checked inertial: mass, centre of mass in the link frame and central inertia in
/// link axes.
type LinkMass = (f64, Vector3<f64>, Matrix3<f64>);

/// A link's mass properties about the body origin, in body axes, ready to be summed.
#[derive(Clone, Copy)]
struct MassAccumulator {
    mass: f64,
    first_moment: Vector3<f64>,
    inertia_about_origin: Matrix3<f64>,
}

impl MassAccumulator {
    fn zero() -> Self {
        Self {
            mass: 0.0,
            first_moment: Vector3::zeros(),
            inertia_about_origin: Matrix3::zeros(),
        }
    }

    /// Adds a mass `m` with centre `c` and central inertia `inertia` (both already in body axes).
    fn add(&mut self, m: f64, c: Vector3<f64>, inertia: Matrix3<f64>) {
        self.mass += m;
        self.first_moment += m * c;
        self.inertia_about_origin +=
            inertia + m * (c.norm_squared() * Matrix3::identity() - c * c.transpose());
    }

    fn into_body(self, name: String, parent_joint: Option<usize>) -> Body {
        let (center_of_mass, inertia) = if self.mass > 0.0 {
            let c = self.first_moment / self.mass;
            let shift = self.mass * (c.norm_squared() * Matrix3::identity() - c * c.transpose());
            (c, self.inertia_about_origin - shift)
        } else {
            (Vector3::zeros(), Matrix3::zeros())
        };
        Body {
            name,
            parent_joint,
            mass: self.mass,
            center_of_mass,
            inertia,
        }
    }
}

impl Builder<'_> {
    /// Records a problem; the build goes on to find the others.
    fn report(&self, error: Error) {
        self.problems.borrow_mut().push(error);
    }

    /// `result`'s value, or `fallback` with its error recorded.
    fn or_report<T>(&self, result: Result<T>, fallback: T) -> T {
        result.unwrap_or_else(|e| {
            self.report(e);
            fallback
        })
    }

    /// Fails with every recorded problem (one as itself, several as [`Error::UrdfProblems`]).
    fn fail_if_problems(&self) -> Result<()> {
        let mut problems = std::mem::take(&mut *self.problems.borrow_mut());
        match problems.len() {
            0 => Ok(()),
            1 => Err(problems.remove(0)),
            _ => Err(Error::UrdfProblems {
                source_name: self.source.to_string(),
                problems: problems
                    .iter()
                    .map(|p| {
                        let text = p.to_string();
                        text.strip_prefix(&format!("{}: ", self.source))
                            .map(str::to_string)
                            .unwrap_or(text)
                    })
                    .collect(),
            }),
        }
    }

    fn invalid(
        &self,
        element: &'static str,
        name: &str,
        field: &str,
        value: impl ToString,
        reason: &str,
    ) -> Error {
        Error::InvalidModel {
            source_name: self.source.to_string(),
            element,
            name: name.to_string(),
            field: field.to_string(),
            value: value.to_string(),
            reason: reason.to_string(),
        }
    }

    fn finite3(
        &self,
        element: &'static str,
        name: &str,
        field: &str,
        v: &[f64; 3],
    ) -> Result<Vector3<f64>> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(Vector3::new(v[0], v[1], v[2]))
        } else {
            Err(self.invalid(
                element,
                name,
                field,
                format!("{} {} {}", v[0], v[1], v[2]),
                "not a finite number",
            ))
        }
    }

    fn pose(
        &self,
        element: &'static str,
        name: &str,
        field: &str,
        pose: &urdf_rs::Pose,
    ) -> Result<IsometryMatrix3<f64>> {
        let xyz = self.finite3(element, name, &format!("{field}/xyz"), &pose.xyz.0)?;
        let rpy = self.finite3(element, name, &format!("{field}/rpy"), &pose.rpy.0)?;
        // URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z: Rz * Ry * Rx.
        let rotation = Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z);
        Ok(IsometryMatrix3::from_parts(
            Translation3::from(xyz),
            rotation,
        ))
    }

    fn check_link(
        &self,
        link: &urdf_rs::Link,
        invalid_inertia: &mut Vec<String>,
    ) -> Result<LinkMass> {
        let name = link.name.as_str();
        let mass = link.inertial.mass.value;
        if !mass.is_finite() {
            return Err(self.invalid("link", name, "inertial/mass", mass, "not a finite number"));
        }
        if mass < 0.0 {
            return Err(self.invalid(
                "link",
                name,
                "inertial/mass",
                mass,
                "mass must not be negative",
            ));
        }
        let origin = self.pose("link", name, "inertial/origin", &link.inertial.origin)?;
        let i = &link.inertial.inertia;
        let values = [
            ("ixx", i.ixx),
            ("ixy", i.ixy),
            ("ixz", i.ixz),
            ("iyy", i.iyy),
            ("iyz", i.iyz),
            ("izz", i.izz),
        ];
        let mut non_finite = None;
        for (field, value) in values {
            if !value.is_finite() {
                non_finite = Some(self.invalid(
                    "link",
                    name,
                    &format!("inertial/inertia/{field}"),
                    value,
                    "not a finite number",
                ));
            }
        }
        if let Some(e) = non_finite {
            return Err(e);
        }

        let mut inertia = Matrix3::new(
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        );
        if let Some(problem) = inertia_problem(&inertia) {
            let written = format!(
                "ixx={:e} ixy={:e} ixz={:e} iyy={:e} iyz={:e} izz={:e}",
                i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz
            );
            if self.options.repair_inertia {
                let repaired = nearest_valid_inertia(&inertia);
                let change = (repaired - inertia).norm();
                self.notes.borrow_mut().push(format!(
                    "link '{name}': inertial/inertia {written} is {problem}; repaired to the \
                     nearest valid tensor (Frobenius change {change:.3e} kg m^2, {:.2} % of its \
                     norm)",
                    100.0 * change / inertia.norm().max(1e-300)
                ));
                inertia = repaired;
            } else {
                invalid_inertia.push(format!(
                    "link '{name}': inertial/inertia {written} is {problem}"
                ));
            }
        }
        // Central inertia in the link frame axes: rotate from the inertial frame.
        let r = origin.rotation.matrix();
        Ok((mass, origin.translation.vector, r * inertia * r.transpose()))
    }

    fn joint_kind(&self, joint: &urdf_rs::Joint) -> Result<Option<JointKind>> {
        use urdf_rs::JointType as T;
        Ok(match joint.joint_type {
            T::Fixed => None,
            T::Revolute => Some(JointKind::Revolute),
            T::Continuous => Some(JointKind::Continuous),
            T::Prismatic => Some(JointKind::Prismatic),
            T::Floating | T::Planar | T::Spherical => {
                return Err(self.invalid(
                    "joint",
                    &joint.name,
                    "type",
                    format!("{:?}", joint.joint_type).to_lowercase(),
                    "only revolute, continuous, prismatic and fixed joints are supported",
                ));
            }
        })
    }

    fn limits(&self, joint: &urdf_rs::Joint, kind: JointKind) -> Result<JointLimits> {
        let l = &joint.limit;
        let name = joint.name.as_str();
        for (field, value) in [
            ("limit/lower", l.lower),
            ("limit/upper", l.upper),
            ("limit/effort", l.effort),
            ("limit/velocity", l.velocity),
        ] {
            if value.is_nan() {
                return Err(self.invalid("joint", name, field, value, "not a number"));
            }
        }
        if l.effort < 0.0 || l.velocity < 0.0 {
            return Err(self.invalid(
                "joint",
                name,
                "limit/effort,velocity",
                format!("{} {}", l.effort, l.velocity),
                "effort and velocity limits must not be negative",
            ));
        }
        if kind == JointKind::Continuous {
            return Ok(JointLimits {
                lower: f64::NEG_INFINITY,
                upper: f64::INFINITY,
                effort: l.effort,
                velocity: l.velocity,
            });
        }
        if l.lower > l.upper {
            return Err(self.invalid(
                "joint",
                name,
                "limit/lower",
                l.lower,
                &format!("lower limit is above the upper limit {}", l.upper),
            ));
        }
        Ok(JointLimits {
            lower: l.lower,
            upper: l.upper,
            effort: l.effort,
            velocity: l.velocity,
        })
    }

    fn build(&self, robot: &urdf_rs::Robot) -> Result<RobotModel> {
        // Links: unique names, valid inertials.
        let mut link_index: HashMap<&str, usize> = HashMap::new();
        for (i, link) in robot.links.iter().enumerate() {
            if link_index.insert(link.name.as_str(), i).is_some() {
                self.report(self.invalid(
                    "link",
                    &link.name,
                    "name",
                    &link.name,
                    "two links have this name",
                ));
            }
        }
        if robot.links.is_empty() {
            return Err(self.invalid("robot", &robot.name, "link", 0, "the robot has no links"));
        }
        let mut invalid_inertia = Vec::new();
        let link_mass: Vec<LinkMass> = robot
            .links
            .iter()
            .map(|l| {
                let checked = self.check_link(l, &mut invalid_inertia);
                self.or_report(checked, (0.0, Vector3::zeros(), Matrix3::zeros()))
            })
            .collect();

        // Joints: unique names, existing links, one parent per link.
        let mut joint_names: HashMap<&str, usize> = HashMap::new();
        let mut parent_of: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        for (j, joint) in robot.joints.iter().enumerate() {
            if joint_names.insert(joint.name.as_str(), j).is_some() {
                self.report(self.invalid(
                    "joint",
                    &joint.name,
                    "name",
                    &joint.name,
                    "two joints have this name",
                ));
            }
            let parent = link_index.get(joint.parent.link.as_str()).copied();
            if parent.is_none() {
                self.report(self.invalid(
                    "joint",
                    &joint.name,
                    "parent/link",
                    &joint.parent.link,
                    "no link has this name",
                ));
            }
            let child = link_index.get(joint.child.link.as_str()).copied();
            if child.is_none() {
                self.report(self.invalid(
                    "joint",
                    &joint.name,
                    "child/link",
                    &joint.child.link,
                    "no link has this name",
                ));
            }
            let (Some(parent), Some(child)) = (parent, child) else {
                continue;
            };
            if let Some(other) = parent_of[child] {
                self.report(self.invalid(
                    "joint",
                    &joint.name,
                    "child/link",
                    &joint.child.link,
                    &format!(
                        "this link is already the child of joint '{}'",
                        robot.joints[other].name
                    ),
                ));
                continue;
            }
            parent_of[child] = Some(j);
            children[parent].push(j);
        }
        // The tree cannot be walked with missing or doubled links: stop here with every problem.
        self.fail_if_problems()?;
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&l| parent_of[l].is_none())
            .collect();
        let root = match roots.as_slice() {
            [root] => *root,
            [] => {
                return Err(self.invalid(
                    "robot",
                    &robot.name,
                    "joints",
                    "",
                    "every link has a parent: the joints form a cycle",
                ));
            }
            many => {
                let names: Vec<&str> = many.iter().map(|&l| robot.links[l].name.as_str()).collect();
                return Err(self.invalid(
                    "robot",
                    &robot.name,
                    "root links",
                    names.join(", "),
                    "a robot must have exactly one root link (several links have no parent)",
                ));
            }
        };

        // Depth-first walk from the root in document order: bodies and joints in preorder, so
        // every parent body precedes its children.
        enum Item {
            Link {
                link: usize,
                body: usize,
                placement: IsometryMatrix3<f64>,
            },
            Moving {
                urdf_joint: usize,
                kind: JointKind,
                parent_body: usize,
                joint_frame: IsometryMatrix3<f64>,
            },
        }
        let mut bodies_acc: Vec<(String, Option<usize>, MassAccumulator)> = vec![(
            robot.links[root].name.clone(),
            None,
            MassAccumulator::zero(),
        )];
        let mut joints: Vec<Joint> = Vec::new();
        let mut moving_of_urdf: HashMap<usize, usize> = HashMap::new();
        let mut frames: Vec<Frame> = Vec::new();
        let mut collisions: Vec<Collision> = Vec::new();
        let mut visited = vec![false; robot.links.len()];
        let mut stack = vec![Item::Link {
            link: root,
            body: 0,
            placement: IsometryMatrix3::identity(),
        }];
        while let Some(item) = stack.pop() {
            match item {
                Item::Link {
                    link,
                    body,
                    placement,
                } => {
                    visited[link] = true;
                    let l = &robot.links[link];
                    frames.push(Frame {
                        name: l.name.clone(),
                        body,
                        placement,
                    });
                    let (mass, com, inertia) = link_mass[link];
                    let r = placement.rotation.matrix();
                    let com_in_body = placement.rotation * com + placement.translation.vector;
                    bodies_acc[body]
                        .2
                        .add(mass, com_in_body, r * inertia * r.transpose());
                    let mut mesh_missing = false;
                    for collision in &l.collision {
                        let local =
                            self.pose("link", &l.name, "collision/origin", &collision.origin);
                        let local = self.or_report(local, IsometryMatrix3::identity());
                        let shape = self.shape(&l.name, &collision.geometry);
                        let shapes = self.or_report(shape, Vec::new());
                        mesh_missing |= shapes.is_empty()
                            && matches!(collision.geometry, urdf_rs::Geometry::Mesh { .. });
                        for (shape_placement, shape) in shapes {
                            collisions.push(Collision {
                                link: l.name.clone(),
                                body,
                                placement: placement * local * shape_placement,
                                shape,
                            });
                        }
                    }
                    if mesh_missing && self.options.shapes_from_inertia {
                        if let Some((box_placement, shape)) = inertia_box(mass, com, &inertia) {
                            self.notes.borrow_mut().push(format!(
                                "link '{}': its collision box is the one of its mass and inertia \
                                 (--shapes-from-inertia): {}",
                                l.name,
                                describe_shape(&shape)
                            ));
                            collisions.push(Collision {
                                link: l.name.clone(),
                                body,
                                placement: placement * box_placement,
                                shape,
                            });
                        }
                    }
                    // Push children in reverse so that they pop in document order.
                    for &j in children[link].iter().rev() {
                        let joint = &robot.joints[j];
                        let origin = self.pose("joint", &joint.name, "origin", &joint.origin);
                        let origin = self.or_report(origin, IsometryMatrix3::identity());
                        let child = link_index[joint.child.link.as_str()];
                        let kind = self.joint_kind(joint);
                        stack.push(match self.or_report(kind, Some(JointKind::Revolute)) {
                            None => Item::Link {
                                link: child,
                                body,
                                placement: placement * origin,
                            },
                            Some(kind) => Item::Moving {
                                urdf_joint: j,
                                kind,
                                parent_body: body,
                                joint_frame: placement * origin,
                            },
                        });
                    }
                }
                Item::Moving {
                    urdf_joint,
                    kind,
                    parent_body,
                    joint_frame,
                } => {
                    let joint = &robot.joints[urdf_joint];
                    let axis_vector =
                        self.finite3("joint", &joint.name, "axis/xyz", &joint.axis.xyz.0);
                    let axis_vector = self.or_report(axis_vector, Vector3::x());
                    let axis = Unit::try_new(axis_vector, 1e-12).unwrap_or_else(|| {
                        self.report(self.invalid(
                            "joint",
                            &joint.name,
                            "axis/xyz",
                            format!("{} {} {}", axis_vector.x, axis_vector.y, axis_vector.z),
                            "the axis has zero length",
                        ));
                        Vector3::x_axis()
                    });
                    let limits = self.limits(joint, kind);
                    let limits = self.or_report(
                        limits,
                        JointLimits {
                            lower: 0.0,
                            upper: 0.0,
                            effort: 0.0,
                            velocity: 0.0,
                        },
                    );
                    let index = joints.len();
                    let child_body = bodies_acc.len();
                    let child = link_index[joint.child.link.as_str()];
                    moving_of_urdf.insert(urdf_joint, index);
                    joints.push(Joint {
                        name: joint.name.clone(),
                        kind,
                        parent_body,
                        child_body,
                        origin: joint_frame,
                        axis,
                        limits,
                        mimic: None,
                    });
                    bodies_acc.push((
                        robot.links[child].name.clone(),
                        Some(index),
                        MassAccumulator::zero(),
                    ));
                    stack.push(Item::Link {
                        link: child,
                        body: child_body,
                        placement: IsometryMatrix3::identity(),
                    });
                }
            }
        }
        if let Some(lost) = visited.iter().position(|v| !v) {
            return Err(self.invalid(
                "link",
                &robot.links[lost].name,
                "parent",
                "",
                "this link cannot be reached from the root: the joints form a cycle",
            ));
        }

        // Mimic joints.
        for (j, joint) in robot.joints.iter().enumerate() {
            let (Some(mimic), Some(&index)) = (&joint.mimic, moving_of_urdf.get(&j)) else {
                continue;
            };
            let refuse = |reason: &str| {
                self.report(self.invalid(
                    "joint",
                    &joint.name,
                    "mimic/joint",
                    &mimic.joint,
                    reason,
                ));
            };
            let Some(&leader_urdf) = joint_names.get(mimic.joint.as_str()) else {
                refuse("no joint has this name");
                continue;
            };
            let Some(&leader) = moving_of_urdf.get(&leader_urdf) else {
                refuse("the mimicked joint is fixed");
                continue;
            };
            if robot.joints[leader_urdf].mimic.is_some() || leader == index {
                refuse("a joint may only mimic a joint that is not itself a mimic");
                continue;
            }
            let multiplier = mimic.multiplier.unwrap_or(1.0);
            let offset = mimic.offset.unwrap_or(0.0);
            if !multiplier.is_finite() || !offset.is_finite() {
                self.report(self.invalid(
                    "joint",
                    &joint.name,
                    "mimic",
                    format!("multiplier={multiplier} offset={offset}"),
                    "not a finite number",
                ));
                continue;
            }
            joints[index].mimic = Some(Mimic {
                leader,
                multiplier,
                offset,
            });
        }

        let bodies: Vec<Body> = bodies_acc
            .into_iter()
            .map(|(name, parent, acc)| acc.into_body(name, parent))
            .collect();
        let total_mass: f64 = bodies.iter().map(|b| b.mass).sum();
        if total_mass <= 0.0 {
            self.report(self.invalid(
                "robot",
                &robot.name,
                "inertial/mass",
                total_mass,
                "the robot has no mass: statics need at least one massive link",
            ));
        }
        self.fail_if_problems()?;
        let missing = self.meshes_missing.take();
        if let Some((_, first)) = missing.first() {
            let mut links: Vec<&str> = missing.iter().map(|(l, _)| l.as_str()).collect();
            links.dedup();
            self.notes.borrow_mut().push(format!(
                "{} collision meshes were not found (the first, {first}), so these links have \
                 no collision shape from them: {}; give shapes in the profile's [[shapes]], or \
                 --shapes-from-inertia",
                missing.len(),
                links.join(", ")
            ));
        }
        if self.meshes_read.get() > 0 {
            self.notes.borrow_mut().push(format!(
                "{} collision meshes read, each replaced by the smallest box or cylinder (of \
                 those tried) that bounds its vertices",
                self.meshes_read.get()
            ));
        }
        let mut supporting_joints: Vec<Vec<usize>> = vec![Vec::new(); bodies.len()];
        for (j, joint) in joints.iter().enumerate() {
            let mut path = supporting_joints[joint.parent_body].clone();
            path.push(j);
            supporting_joints[joint.child_body] = path;
        }
        let joint_index = joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.clone(), i))
            .collect();
        let frame_index = frames
            .iter()
            .enumerate()
            .map(|(i, f)| (f.name.clone(), i))
            .collect();
        Ok(RobotModel {
            name: robot.name.clone(),
            source: self.source.to_string(),
            bodies,
            joints,
            frames,
            collisions,
            joint_index,
            frame_index,
            supporting_joints,
            total_mass,
            notes: self.notes.take(),
            inertia_problems: invalid_inertia,
        })
    }
}
