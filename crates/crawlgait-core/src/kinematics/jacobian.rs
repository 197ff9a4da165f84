//! Point and frame Jacobians.
//!
//! Floating-base convention used throughout the crate: the generalized velocity is
//! `(v, omega, q_dot)`, where `v` is the world-frame linear velocity of the base origin, `omega`
//! the world-frame angular velocity of the base, and `q_dot` the joint velocities. A Jacobian of a
//! point therefore has `6 + nq` columns; [`point_jacobian`] with `floating_base = false` drops
//! the first six.

use nalgebra::{DMatrix, Point3, Vector3};

use crate::model::{JointKind, RobotModel, Workspace};

/// Number of base columns for a floating base.
pub const BASE_DOF: usize = 6;

/// Writes the 3 x (6 + nq) (or 3 x nq) Jacobian of a point rigidly attached to `body`, at world
/// position `point`, into `out` (which must have that shape; other entries are zeroed). Valid
/// after [`crate::kinematics::forward::forward_kinematics`].
pub fn point_jacobian_into(
    model: &RobotModel,
    workspace: &Workspace,
    body: usize,
    point: &Point3<f64>,
    floating_base: bool,
    out: &mut DMatrix<f64>,
) {
    let offset = if floating_base { BASE_DOF } else { 0 };
    debug_assert_eq!(out.nrows(), 3);
    debug_assert_eq!(out.ncols(), offset + model.nq());
    out.fill(0.0);
    if floating_base {
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&nalgebra::Matrix3::identity());
        out.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&base_rotation_block(workspace, point));
    }
    for_each_joint_column(model, workspace, body, point, |j, column| {
        out.fixed_view_mut::<3, 1>(0, offset + j).copy_from(&column);
    });
}

/// The rotational base block of a point's Jacobian, `-[p - p_root]x` (3 x 3): the point's
/// velocity per unit of the base's angular velocity.
pub fn base_rotation_block(workspace: &Workspace, point: &Point3<f64>) -> nalgebra::Matrix3<f64> {
    let arm = point.coords - workspace.body_placements[0].translation.vector;
    -arm.cross_matrix()
}

/// Calls `column(j, J_j)` for every joint `j` that moves `body`, with the point's Jacobian
/// column (its velocity per unit of joint `j`'s rate; the other joints' columns are zero), in
/// the order of [`RobotModel::supporting_joints`].
pub fn for_each_joint_column(
    model: &RobotModel,
    workspace: &Workspace,
    body: usize,
    point: &Point3<f64>,
    mut column: impl FnMut(usize, Vector3<f64>),
) {
    for &j in model.supporting_joints(body) {
        let axis = workspace.joint_axes[j];
        column(
            j,
            match model.joints()[j].kind {
                JointKind::Revolute | JointKind::Continuous => {
                    axis.cross(&(point - workspace.joint_origins[j]))
                }
                JointKind::Prismatic => axis,
            },
        );
    }
}

/// The Jacobian of a point attached to `body` at world position `point` (see
/// [`point_jacobian_into`]).
pub fn point_jacobian(
    model: &RobotModel,
    workspace: &Workspace,
    body: usize,
    point: &Point3<f64>,
    floating_base: bool,
) -> DMatrix<f64> {
    let offset = if floating_base { BASE_DOF } else { 0 };
    let mut out = DMatrix::zeros(3, offset + model.nq());
    point_jacobian_into(model, workspace, body, point, floating_base, &mut out);
    out
}

/// The 6 x (6 + nq) (or 6 x nq) Jacobian of frame `frame_id`: rows 0-2 the linear velocity of
/// the frame origin, rows 3-5 the angular velocity, both in the world frame.
pub fn frame_jacobian(
    model: &RobotModel,
    workspace: &Workspace,
    frame_id: usize,
    floating_base: bool,
) -> DMatrix<f64> {
    let frame = model.frame(frame_id);
    let origin = Point3::from(
        (workspace.body_placements[frame.body] * frame.placement)
            .translation
            .vector,
    );
    let offset = if floating_base { BASE_DOF } else { 0 };
    let mut out = DMatrix::zeros(6, offset + model.nq());
    let mut linear = DMatrix::zeros(3, offset + model.nq());
    point_jacobian_into(
        model,
        workspace,
        frame.body,
        &origin,
        floating_base,
        &mut linear,
    );
    out.rows_mut(0, 3).copy_from(&linear);
    if floating_base {
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&nalgebra::Matrix3::identity());
    }
    for &j in model.supporting_joints(frame.body) {
        if matches!(
            model.joints()[j].kind,
            JointKind::Revolute | JointKind::Continuous
        ) {
            out.fixed_view_mut::<3, 1>(3, offset + j)
                .copy_from(&workspace.joint_axes[j]);
        }
    }
    out
}
