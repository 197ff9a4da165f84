//! Forward kinematics of every body and frame.

use nalgebra::{IsometryMatrix3, Matrix3, Point3, Rotation3, Translation3, Vector3};

use crate::model::{JointKind, RobotModel, Workspace};

/// Rotation by `angle` about the unit `axis` (Rodrigues' formula, no normalisation).
#[inline]
fn axis_rotation(axis: &Vector3<f64>, angle: f64) -> Rotation3<f64> {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Rotation3::from_matrix_unchecked(Matrix3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    ))
}

/// `r * R(axis, angle)`, with a fast path for the coordinate axes (most robots' joints): only
/// two columns change.
#[inline]
fn rotate_about_local_axis(r: &Matrix3<f64>, axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let mut out = *r;
    // An axis counts as a coordinate axis when its other two components are exactly zero (a
    // unit axis then has +-1 in the third).
    let zero = |v: f64| v.abs() < f64::MIN_POSITIVE;
    let (a, b, sign) = if zero(axis.y) && zero(axis.z) {
        (1, 2, axis.x.signum())
    } else if zero(axis.z) && zero(axis.x) {
        (2, 0, axis.y.signum())
    } else if zero(axis.x) && zero(axis.y) {
        (0, 1, axis.z.signum())
    } else {
        return r * axis_rotation(axis, angle).into_inner();
    };
    // Rotation about axis k by sign*angle mixes the other two columns (a, b) cyclically.
    let s = sign * s;
    let (col_a, col_b) = (r.column(a).into_owned(), r.column(b).into_owned());
    out.set_column(a, &(col_a * c + col_b * s));
    out.set_column(b, &(col_b * c - col_a * s));
    out
}

/// The motion of joint `j` at position `q` (child body in joint frame).
#[inline]
pub fn joint_motion(kind: JointKind, axis: &Vector3<f64>, q: f64) -> IsometryMatrix3<f64> {
    match kind {
        JointKind::Revolute | JointKind::Continuous => {
            IsometryMatrix3::from_parts(Translation3::identity(), axis_rotation(axis, q))
        }
        JointKind::Prismatic => {
            IsometryMatrix3::from_parts(Translation3::from(axis * q), Rotation3::identity())
        }
    }
}

/// Places every body of `model` in the world for configuration `q` (one entry per joint, see
/// [`RobotModel::nq`]) with the root body at `base_to_world`, and fills the joint origins and
/// axes of `workspace`. `q` must have `model.nq()` entries (checked in debug builds); mimic joints
/// are taken as given (use [`RobotModel::enforce_mimic`] first).
pub fn forward_kinematics(
    model: &RobotModel,
    workspace: &mut Workspace,
    base_to_world: &IsometryMatrix3<f64>,
    q: &[f64],
) {
    debug_assert_eq!(q.len(), model.nq());
    workspace.body_placements[0] = *base_to_world;
    for j in 0..model.joints().len() {
        place_joint(model, workspace, j, q);
    }
    for (b, body) in model.bodies().iter().enumerate() {
        workspace.body_centers_of_mass[b] =
            workspace.body_placements[b] * Point3::from(body.center_of_mass);
    }
}

/// Joint `j`'s origin, axis and child body placement from its parent body's placement.
#[inline]
fn place_joint(model: &RobotModel, workspace: &mut Workspace, j: usize, q: &[f64]) {
    let joint = &model.joints()[j];
    let joint_to_world = workspace.body_placements[joint.parent_body] * joint.origin;
    workspace.joint_origins[j] = Point3::from(joint_to_world.translation.vector);
    let axis = joint.axis.into_inner();
    workspace.joint_axes[j] = joint_to_world.rotation * axis;
    workspace.body_placements[joint.child_body] = match joint.kind {
        JointKind::Revolute | JointKind::Continuous => {
            let rotation = rotate_about_local_axis(joint_to_world.rotation.matrix(), &axis, q[j]);
            IsometryMatrix3::from_parts(
                joint_to_world.translation,
                Rotation3::from_matrix_unchecked(rotation),
            )
        }
        JointKind::Prismatic => joint_to_world * joint_motion(joint.kind, &joint.axis, q[j]),
    };
}

/// A workspace holding the zero pose of `model` (every joint at zero, mimic joints at their
/// offsets) with the root body at the world origin: where robot profiles are derived and drafted.
pub fn zero_pose(model: &RobotModel) -> Workspace {
    let mut workspace = Workspace::new(model);
    forward_kinematics(
        model,
        &mut workspace,
        &IsometryMatrix3::identity(),
        &model.neutral_configuration(),
    );
    workspace
}

/// [`forward_kinematics`] for the bodies below `joints` only (joint indices in increasing order,
/// each one's parent body the root or the child of an earlier one): the same arithmetic, so the
/// placements of those bodies are the same bits as after the full pass. Every other body, joint
/// origin and the centres of mass are left as they were.
pub fn forward_kinematics_of(
    model: &RobotModel,
    workspace: &mut Workspace,
    base_to_world: &IsometryMatrix3<f64>,
    q: &[f64],
    joints: &[usize],
) {
    debug_assert_eq!(q.len(), model.nq());
    workspace.body_placements[0] = *base_to_world;
    for &j in joints {
        place_joint(model, workspace, j, q);
    }
}

/// The world placement of frame `frame_id`, after [`forward_kinematics`].
pub fn frame_placement(
    model: &RobotModel,
    workspace: &Workspace,
    frame_id: usize,
) -> IsometryMatrix3<f64> {
    let frame = model.frame(frame_id);
    workspace.body_placements[frame.body] * frame.placement
}

/// The world position of a point given in frame `frame_id`, after [`forward_kinematics`].
pub fn frame_point(
    model: &RobotModel,
    workspace: &Workspace,
    frame_id: usize,
    local: &Point3<f64>,
) -> Point3<f64> {
    frame_placement(model, workspace, frame_id) * local
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    /// The pass over some joints places their bodies exactly as the full pass does.
    #[test]
    fn a_pass_over_some_joints_places_their_bodies_as_the_full_pass() {
        let model = crate::model::nao();
        let mut q = model.neutral_configuration();
        for (j, v) in q.iter_mut().enumerate() {
            *v = 0.1 * (j as f64 + 1.0).sin();
        }
        let base = IsometryMatrix3::from_parts(
            Translation3::new(0.1, -0.2, 0.3),
            Rotation3::from_euler_angles(0.2, -0.4, 1.1),
        );
        let mut full = Workspace::new(&model);
        forward_kinematics(&model, &mut full, &base, &q);
        // The head's chain: its joints' parents are the root or earlier children.
        let head: Vec<usize> = ["HeadYaw", "HeadPitch"]
            .iter()
            .map(|n| model.joint_id(n).unwrap())
            .collect();
        let mut some = Workspace::new(&model);
        forward_kinematics_of(&model, &mut some, &base, &q, &head);
        let mut bodies = vec![0];
        bodies.extend(head.iter().map(|&j| model.joints()[j].child_body));
        for b in bodies {
            let (a, c) = (full.body_placements[b], some.body_placements[b]);
            assert_eq!(a.translation.vector, c.translation.vector, "body {b}");
            assert_eq!(a.rotation.matrix(), c.rotation.matrix(), "body {b}");
        }
    }

    #[test]
    fn rodrigues_matches_nalgebra() {
        let axis = Vector3::new(0.3, 1.0, -1.0).normalize();
        for angle in [-2.0, -0.3, 0.0, 0.7, 3.0] {
            let ours = axis_rotation(&axis, angle);
            let reference = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
            assert_relative_eq!(ours.matrix(), reference.matrix(), epsilon = 1e-15);
        }
    }

    #[test]
    fn fast_axis_rotation_matches_rodrigues() {
        let r = Rotation3::from_euler_angles(0.3, -1.1, 2.0).into_inner();
        for axis in [
            Vector3::x(),
            -Vector3::x(),
            Vector3::y(),
            -Vector3::y(),
            Vector3::z(),
            -Vector3::z(),
            Vector3::new(0.3, 1.0, -1.0).normalize(),
        ] {
            for angle in [-2.5, -0.4, 0.0, 1.3] {
                let fast = rotate_about_local_axis(&r, &axis, angle);
                let reference = r * axis_rotation(&axis, angle).into_inner();
                assert_relative_eq!(fast, reference, epsilon = 1e-15);
            }
        }
    }

    proptest! {
        #[test]
        fn rodrigues_is_a_rotation(x in -1.0..1.0f64, y in -1.0..1.0f64, z in -1.0..1.0f64, angle in -7.0..7.0f64) {
            let v = Vector3::new(x, y, z);
            prop_assume!(v.norm() > 1e-3);
            let r = axis_rotation(&v.normalize(), angle);
            let should_be_identity = r.matrix() * r.matrix().transpose();
            prop_assert!((should_be_identity - Matrix3::identity()).norm() < 1e-14);
            prop_assert!((r.matrix().determinant() - 1.0).abs() < 1e-14);
        }
    }
}
