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
use std::path::{Path, PathBuf};

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, SymmetricEigen, Translation3, Unit, Vector3};

use super::robot::{
    Body, Collision, Frame, Joint, JointKind, JointLimits, Mimic, RobotModel, Shape,
};
use crate::{Error, Result};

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

/// The physically valid inertia tensor nearest to `inertia` in the Frobenius norm: the same
/// principal axes, with the principal moments projected onto the set that a body of non-negative
/// density can have (`I_a <= I_b + I_c` for every ordering, which implies `I >= 0`). That set is
/// the cone `M s, s >= 0` with `M = [[0,1,1],[1,0,1],[1,1,0]]` (`s` the second moments of the mass
/// along the principal axes), so the projection is the nearest of the seven face projections
/// with non-negative coefficients.
pub fn nearest_valid_inertia(inertia: &Matrix3<f64>) -> Matrix3<f64> {
    let symmetric = (inertia + inertia.transpose()) * 0.5;
    let eigen = SymmetricEigen::new(symmetric);
    let lambda = eigen.eigenvalues;
    let generators = [
        Vector3::new(0.0, 1.0, 1.0),
        Vector3::new(1.0, 0.0, 1.0),
        Vector3::new(1.0, 1.0, 0.0),
    ];
    let mut best = Vector3::zeros();
    let mut best_distance = lambda.norm_squared();
    for subset in 1u32..8 {
        let columns: Vec<Vector3<f64>> = (0..3)
            .filter(|i| subset & (1 << i) != 0)
            .map(|i| generators[i])
            .collect();
        let a = nalgebra::DMatrix::from_fn(3, columns.len(), |r, c| columns[c][r]);
        let normal = a.transpose() * &a;
        let rhs = a.transpose() * nalgebra::DVector::from_column_slice(lambda.as_slice());
        let Some(coefficients) = normal.lu().solve(&rhs) else {
            continue;
        };
        if coefficients.iter().any(|&c| c < 0.0) {
            continue;
        }
        let point = &a * coefficients;
        let candidate = Vector3::new(point[0], point[1], point[2]);
        let distance = (candidate - lambda).norm_squared();
        if distance < best_distance {
            best_distance = distance;
            best = candidate;
        }
    }
    let v = eigen.eigenvectors;
    let repaired = v * Matrix3::from_diagonal(&best) * v.transpose();
    (repaired + repaired.transpose()) * 0.5
}

/// Why an inertia tensor is not physically valid, or `None` when it is. Rounding is forgiven:
/// an eigenvalue or triangle gap is an error only beyond `max(1e-9 x the largest entry, 1e-12
/// kg m^2)` (1e-12 kg m^2 is a gram at 30 um; files written with 20 digits carry "zero" tensors
/// with entries of 1e-20).
pub fn inertia_problem(inertia: &Matrix3<f64>) -> Option<String> {
    let tolerance = (1e-9 * inertia.abs().max()).max(1e-12);
    let eigen = SymmetricEigen::new(*inertia).eigenvalues;
    let mut principal: Vec<f64> = eigen.iter().copied().collect();
    principal.sort_by(f64::total_cmp);
    if principal[0] < -tolerance {
        return Some(format!(
            "not positive semi-definite (smallest eigenvalue {:e} kg m^2)",
            principal[0]
        ));
    }
    if principal[0] + principal[1] < principal[2] - tolerance {
        return Some(format!(
            "principal moments {:e} {:e} {:e} kg m^2 break the triangle inequality (no physical \
             body has them)",
            principal[0], principal[1], principal[2]
        ));
    }
    None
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

    /// The primitive shapes of one `<collision>`, each with its placement in the collision
    /// frame: the primitive itself, or the bounding shape of a mesh that was found and read
    /// (none, with a note, when it was not).
    fn shape(
        &self,
        link: &str,
        geometry: &urdf_rs::Geometry,
    ) -> Result<Vec<(IsometryMatrix3<f64>, Shape)>> {
        use urdf_rs::Geometry as G;
        let positive = |field: &str, v: f64| -> Result<f64> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(self.invalid(
                    "link",
                    link,
                    field,
                    v,
                    "collision dimensions must be positive and finite",
                ))
            }
        };
        let at_origin = |shape| Ok(vec![(IsometryMatrix3::identity(), shape)]);
        match geometry {
            G::Box { size } => at_origin(Shape::Box {
                half_extents: [
                    positive("collision/box/size", size.0[0])? / 2.0,
                    positive("collision/box/size", size.0[1])? / 2.0,
                    positive("collision/box/size", size.0[2])? / 2.0,
                ],
            }),
            G::Sphere { radius } => at_origin(Shape::Sphere {
                radius: positive("collision/sphere/radius", *radius)?,
            }),
            G::Cylinder { radius, length } | G::Capsule { radius, length } => {
                at_origin(Shape::Cylinder {
                    radius: positive("collision/cylinder/radius", *radius)?,
                    length: positive("collision/cylinder/length", *length)?,
                })
            }
            G::Mesh { filename, scale } => {
                let scale = match scale {
                    Some(s) => self.finite3("link", link, "collision/mesh/scale", &s.0)?,
                    None => Vector3::new(1.0, 1.0, 1.0),
                };
                Ok(self.mesh_shape(link, filename, scale).into_iter().collect())
            }
        }
    }

    /// The bounding primitive of a collision mesh, or `None` with a note saying why not.
    fn mesh_shape(
        &self,
        link: &str,
        filename: &str,
        scale: Vector3<f64>,
    ) -> Option<(IsometryMatrix3<f64>, Shape)> {
        let note = |what: String| {
            self.notes.borrow_mut().push(format!(
                "link '{link}': collision mesh '{filename}' {what}; the link has no collision \
                 shape from it (give shapes in the profile's [[shapes]], or --shapes-from-inertia)"
            ));
            None
        };
        let path = match resolve_mesh_path(filename, self.folder) {
            Ok(path) => path,
            Err(looked) => {
                self.meshes_missing
                    .borrow_mut()
                    .push((link.to_string(), format!("'{filename}': {looked}")));
                return None;
            }
        };
        let vertices =
            match super::mesh::read_mesh_vertices_with(&path, self.options.collada_up_axis) {
                Ok(v) => v,
                Err(e) => return note(format!("could not be read: {e}")),
            };
        let scaled: Vec<Vector3<f64>> = vertices.iter().map(|v| v.component_mul(&scale)).collect();
        let Some(fitted) = super::mesh::fit_bounding_shape(&scaled) else {
            return note("has no finite vertices".to_string());
        };
        self.meshes_read.set(self.meshes_read.get() + 1);
        // A flat or thin mesh gives a degenerate shape: at least a millimetre thick.
        const THINNEST_M: f64 = 1e-3;
        Some(match fitted {
            super::mesh::FittedShape::Box {
                center,
                rotation,
                size,
            } => (
                IsometryMatrix3::from_parts(Translation3::from(center), rotation),
                Shape::Box {
                    half_extents: [
                        size.x.max(THINNEST_M) / 2.0,
                        size.y.max(THINNEST_M) / 2.0,
                        size.z.max(THINNEST_M) / 2.0,
                    ],
                },
            ),
            super::mesh::FittedShape::Cylinder {
                center,
                rotation,
                radius,
                length,
            } => (
                IsometryMatrix3::from_parts(Translation3::from(center), rotation),
                Shape::Cylinder {
                    radius: radius.max(THINNEST_M / 2.0),
                    length: length.max(THINNEST_M),
                },
            ),
        })
    }
}

/// The box of uniform density with mass `mass` and central inertia `inertia` (link axes) at
/// `com`, along the tensor's principal axes: edge `a_i = sqrt(6 (I_j + I_k - I_i) / m)`. `None`
/// for a massless link or a tensor no box has.
pub fn inertia_box(
    mass: f64,
    com: Vector3<f64>,
    inertia: &Matrix3<f64>,
) -> Option<(IsometryMatrix3<f64>, Shape)> {
    if mass.is_nan() || mass <= 0.0 || inertia_problem(inertia).is_some() {
        return None;
    }
    let eigen = SymmetricEigen::new(*inertia);
    let mut axes = eigen.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.set_column(2, &(-axes.column(2)));
    }
    let i = eigen.eigenvalues;
    let edge = |a: usize, b: usize, c: usize| (6.0 * (i[b] + i[c] - i[a]).max(0.0) / mass).sqrt();
    let half_extents = [
        edge(0, 1, 2) / 2.0,
        edge(1, 0, 2) / 2.0,
        edge(2, 0, 1) / 2.0,
    ];
    if half_extents.iter().all(|h| *h <= 0.0) {
        return None;
    }
    let rotation = Rotation3::from_matrix_unchecked(axes);
    Some((
        IsometryMatrix3::from_parts(Translation3::from(com), rotation),
        Shape::Box { half_extents },
    ))
}

/// A shape's size in words, for notes.
fn describe_shape(shape: &Shape) -> String {
    match shape {
        Shape::Box { half_extents: h } => format!(
            "box {:.4} x {:.4} x {:.4} m",
            2.0 * h[0],
            2.0 * h[1],
            2.0 * h[2]
        ),
        Shape::Sphere { radius } => format!("sphere of radius {radius:.4} m"),
        Shape::Cylinder { radius, length } => {
            format!("cylinder of radius {radius:.4} m, length {length:.4} m")
        }
    }
}

/// Where a URDF mesh reference points: `package://NAME/rest` (also Gazebo's `model://`) in a
/// folder called NAME among the URDF folder's ancestors, a folder NAME inside one of them, or
/// NAME inside a `ROS_PACKAGE_PATH` entry; `file://` absolute; anything else relative to the URDF
/// folder. The error says where it looked.
pub fn resolve_mesh_path(
    filename: &str,
    folder: Option<&Path>,
) -> std::result::Result<PathBuf, String> {
    let package = filename
        .strip_prefix("package://")
        .or_else(|| filename.strip_prefix("model://"));
    if let Some(rest) = package {
        let (name, inner) = rest.split_once('/').unwrap_or((rest, ""));
        let mut candidates: Vec<PathBuf> = Vec::new();
        if let Some(folder) = folder {
            let absolute = std::fs::canonicalize(folder).unwrap_or_else(|_| folder.to_path_buf());
            for ancestor in absolute.ancestors() {
                if ancestor.file_name().is_some_and(|n| n == name) {
                    candidates.push(ancestor.join(inner));
                }
                candidates.push(ancestor.join(name).join(inner));
            }
        }
        if let Some(paths) = std::env::var_os("ROS_PACKAGE_PATH") {
            for entry in std::env::split_paths(&paths) {
                candidates.push(entry.join(name).join(inner));
            }
        }
        return candidates.into_iter().find(|c| c.is_file()).ok_or_else(|| {
            format!(
                "no folder '{name}' among the URDF folder's ancestors, inside them, or in \
                     ROS_PACKAGE_PATH has it"
            )
        });
    }
    let path = match filename.strip_prefix("file://") {
        Some(absolute) => PathBuf::from(absolute),
        None => match folder {
            Some(folder) => folder.join(filename),
            None => PathBuf::from(filename),
        },
    };
    if path.is_file() {
        Ok(path)
    } else {
        Err(format!("looked for {}", path.display()))
    }
}
