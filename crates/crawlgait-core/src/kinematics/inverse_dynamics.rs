//! Inverse dynamics of the floating-base robot: the generalized force that plays a given motion.
//!
//! With the equations of motion `M(q) a + h(q, v) + g(q) = tau + sum_c J_c^T f_c`, in the
//! velocity convention of [`crate::kinematics::jacobian`] (`v = (v_base, omega_base, q_dot)`:
//! the world-frame velocity of the base origin, the base's world angular velocity, the joint
//! rates; `a` its time derivative), [`inverse_dynamics_into`] computes the left-hand side
//! `M a + h + g` (6 + nq entries: the net force (N) and moment about the base origin (N m) the
//! base needs, then the joint torques) by the recursive Newton-Euler algorithm, in world
//! coordinates on the placements [`crate::kinematics::forward::forward_kinematics`] left in the
//! [`Workspace`]:
//!
//! 1. outward, root first: every body's angular velocity `w` and acceleration `dw/dt`, the
//!    velocity and acceleration of its origin, then of its centre of mass `a_c`;
//! 2. every body's wrench `F = m (a_c - gravity)`, `N = I dw/dt + w x I w` (I in world axes,
//!    about the centre of mass), moved to the world origin;
//! 3. inward, leaves first: the subtree wrenches; a revolute joint's entry is the subtree moment
//!    about its origin along its axis, a prismatic joint's the subtree force along its axis, the
//!    base's the whole robot's force and moment about the base origin.
//!
//! This is `sum_b J_b^T (dp_b/dt - m_b gravity, dL_b/dt)` over the bodies (D'Alembert: the
//! generalized forces are the power-conjugates of `v`), so at `v = a = 0` it is the generalized
//! gravity of [`crate::statics::gravity::generalized_gravity_floating`], and its change with `a`
//! is the mass matrix of [`mass_matrix`] (`sum_b J_b^T diag(m_b, I_b) J_b` from the body
//! Jacobians, computed independently). Cost: a few hundred flops a body, no allocation with a
//! [`DynamicsScratch`] (one per thread, like the [`Workspace`]).

use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::kinematics::jacobian::BASE_DOF;
use crate::model::{JointKind, RobotModel, Workspace};

/// Per-thread buffers of [`inverse_dynamics_into`]: one entry per body.
#[derive(Debug, Clone)]
pub struct DynamicsScratch {
    angular_velocity: Vec<Vector3<f64>>,
    angular_acceleration: Vec<Vector3<f64>>,
    origin_velocity: Vec<Vector3<f64>>,
    origin_acceleration: Vec<Vector3<f64>>,
    /// Subtree force (N) and moment about the world origin (N m).
    force: Vec<Vector3<f64>>,
    moment: Vec<Vector3<f64>>,
}

impl DynamicsScratch {
    /// Buffers sized for `model`.
    pub fn new(model: &RobotModel) -> Self {
        let nb = model.bodies().len();
        Self {
            angular_velocity: vec![Vector3::zeros(); nb],
            angular_acceleration: vec![Vector3::zeros(); nb],
            origin_velocity: vec![Vector3::zeros(); nb],
            origin_acceleration: vec![Vector3::zeros(); nb],
            force: vec![Vector3::zeros(); nb],
            moment: vec![Vector3::zeros(); nb],
        }
    }

    fn fit(&mut self, model: &RobotModel) {
        if self.force.len() != model.bodies().len() {
            *self = Self::new(model);
        }
    }
}

fn vec3(s: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(s[i], s[i + 1], s[i + 2])
}

/// Writes `M(q) a + h(q, v) + g(q)` (6 + nq entries, see the module documentation) into `out`
/// for the configuration in `workspace` (after forward kinematics), the generalized velocity `v`
/// and acceleration `a` (6 + nq entries each, world-frame base twist first) and `gravity`
/// (m/s^2). Slices of other lengths panic (a programming error, not user input).
pub fn inverse_dynamics_into(
    model: &RobotModel,
    workspace: &Workspace,
    v: &[f64],
    a: &[f64],
    gravity: &Vector3<f64>,
    scratch: &mut DynamicsScratch,
    out: &mut [f64],
) {
    let n = BASE_DOF + model.nq();
    assert!(
        v.len() == n && a.len() == n && out.len() == n,
        "inverse dynamics needs 6 + nq = {n} entries"
    );
    scratch.fit(model);
    let s = scratch;
    let origin = |b: usize| workspace.body_placements[b].translation.vector;

    // Outward: the root's motion is the base twist and its derivative.
    s.origin_velocity[0] = vec3(v, 0);
    s.angular_velocity[0] = vec3(v, 3);
    s.origin_acceleration[0] = vec3(a, 0);
    s.angular_acceleration[0] = vec3(a, 3);
    for (j, joint) in model.joints().iter().enumerate() {
        let (p, c) = (joint.parent_body, joint.child_body);
        let (w, dw) = (s.angular_velocity[p], s.angular_acceleration[p]);
        let axis = workspace.joint_axes[j];
        let (qd, qdd) = (v[BASE_DOF + j], a[BASE_DOF + j]);
        // The child's origin, as a point carried by the parent.
        let r = origin(c) - origin(p);
        let mut vel = s.origin_velocity[p] + w.cross(&r);
        let mut acc = s.origin_acceleration[p] + dw.cross(&r) + w.cross(&w.cross(&r));
        match joint.kind {
            JointKind::Revolute | JointKind::Continuous => {
                // The axis is fixed in the parent, so it turns with w.
                s.angular_velocity[c] = w + axis * qd;
                s.angular_acceleration[c] = dw + w.cross(&axis) * qd + axis * qdd;
            }
            JointKind::Prismatic => {
                s.angular_velocity[c] = w;
                s.angular_acceleration[c] = dw;
                vel += axis * qd;
                acc += 2.0 * w.cross(&axis) * qd + axis * qdd;
            }
        }
        s.origin_velocity[c] = vel;
        s.origin_acceleration[c] = acc;
    }

    // Each body's wrench about the world origin.
    for (b, body) in model.bodies().iter().enumerate() {
        let (w, dw) = (s.angular_velocity[b], s.angular_acceleration[b]);
        let com = workspace.body_centers_of_mass[b].coords;
        let r = com - origin(b);
        let acc_com = s.origin_acceleration[b] + dw.cross(&r) + w.cross(&w.cross(&r));
        let rotation = workspace.body_placements[b].rotation.matrix();
        let inertia: Matrix3<f64> = rotation * body.inertia * rotation.transpose();
        let force = body.mass * (acc_com - gravity);
        let moment = inertia * dw + w.cross(&(inertia * w));
        s.force[b] = force;
        s.moment[b] = moment + com.cross(&force);
    }

    // Inward: children have larger indices than their parents.
    for joint in model.joints().iter().rev() {
        let (p, c) = (joint.parent_body, joint.child_body);
        let (f, m) = (s.force[c], s.moment[c]);
        s.force[p] += f;
        s.moment[p] += m;
    }
    for (j, joint) in model.joints().iter().enumerate() {
        let c = joint.child_body;
        let axis = workspace.joint_axes[j];
        out[BASE_DOF + j] = match joint.kind {
            JointKind::Revolute | JointKind::Continuous => {
                let o = workspace.joint_origins[j].coords;
                axis.dot(&(s.moment[c] - o.cross(&s.force[c])))
            }
            JointKind::Prismatic => axis.dot(&s.force[c]),
        };
    }
    let base = origin(0);
    let moment = s.moment[0] - base.cross(&s.force[0]);
    out[..3].copy_from_slice(s.force[0].as_slice());
    out[3..6].copy_from_slice(moment.as_slice());
}

/// The joint-space mass matrix `M(q)` ((6 + nq) square, symmetric, positive definite for a
/// model whose bodies all have mass and inertia) of the configuration in `workspace`, from the
/// body Jacobians: `sum_b m_b Jv_b^T Jv_b + Jw_b^T I_b Jw_b`, with `Jv_b` the Jacobian of the
/// body's centre of mass and `Jw_b` of its angular velocity. Independent of
/// [`inverse_dynamics_into`] (its reference in the tests); allocates.
pub fn mass_matrix(model: &RobotModel, workspace: &Workspace) -> DMatrix<f64> {
    let n = BASE_DOF + model.nq();
    let mut m = DMatrix::zeros(n, n);
    let mut linear = DMatrix::zeros(3, n);
    let mut angular = DMatrix::zeros(3, n);
    for (b, body) in model.bodies().iter().enumerate() {
        let com = workspace.body_centers_of_mass[b];
        crate::kinematics::jacobian::point_jacobian_into(
            model,
            workspace,
            b,
            &com,
            true,
            &mut linear,
        );
        angular.fill(0.0);
        angular
            .fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        for &j in model.supporting_joints(b) {
            if matches!(
                model.joints()[j].kind,
                JointKind::Revolute | JointKind::Continuous
            ) {
                angular
                    .fixed_view_mut::<3, 1>(0, BASE_DOF + j)
                    .copy_from(&workspace.joint_axes[j]);
            }
        }
        let rotation = workspace.body_placements[b].rotation.matrix();
        let inertia = rotation * body.inertia * rotation.transpose();
        m += body.mass * linear.transpose() * &linear + angular.transpose() * inertia * &angular;
    }
    m
}
