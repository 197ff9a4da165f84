//! Quasi-static joint torques of a floating-base robot resting on point contacts (replaces the
//! seed's simulator settle, eq 4.28).
//!
//! # The model
//!
//! With the robot at rest, the equations of motion reduce to
//! `tau = g(q) - sum_c J_c^T f_c`, where `g` is the floating-base generalized gravity
//! ([`crate::statics::gravity::generalized_gravity_floating`]), `J_c` the 3 x (6 + nq) Jacobian
//! of contact point `c` ([`crate::kinematics::jacobian::point_jacobian_into`]) and `f_c` the
//! force the floor exerts on the robot at `c` (world frame). The first six rows (the base) have
//! no actuator, so they must vanish: `g_base = sum_c J_c,base^T f_c` is the whole-body force and
//! moment balance (6 equations).
//!
//! With more than two or three contacts the forces are statically indeterminate. They are chosen
//! as the best a controller could do: minimise `sum_m w_m u_m^2` over the *motor* torques `u`
//! (the joint torques with every mimic follower's torque folded onto its leader's motor, see
//! [`RobotModel::fold_mimic_torques`]), subject to unilateral contact `f_n >= 0` and Coulomb's
//! friction cone `||f_t|| <= mu f_n` at every contact.
//!
//! # Method
//!
//! 1. *Closed form* ([`closed_form`]): the equality-constrained weighted least-squares problem,
//!    without the contact bounds, solved through its KKT system (Cholesky of the Hessian, then a
//!    6 x 6 Schur complement). The objective can be singular in `f` (two contacts on one rigid
//!    forearm can squeeze each other without any joint feeling it), so a Tikhonov term
//!    `eps ||f||^2` is added, with `eps = force_regularization * trace(B^T B) / (3 n)` (B the
//!    weighted map from forces to motor torques): it selects the least-norm force distribution
//!    among the optimal ones, and by convexity it raises the torque objective by at most
//!    `eps ||f*||^2`, so the weighted torques move by at most `sqrt(eps) ||f*||` (about
//!    1e-5 N m for the Nao with the default 1e-10; the tests measure it). If every contact
//!    satisfies its bounds, this is the answer.
//! 2. Otherwise the *working set* ([`sliding`]): every contact is free, dropped (it lifts off,
//!    force zero) or sliding (on its friction-cone surface along a slip direction); the
//!    equality-constrained problem of each working set is solved exactly (range-space method on
//!    the limbs' blocks), the slip directions by Newton's method (one small solve per step, see
//!    [`sliding`]), and the result is accepted only with a duality-gap certificate bounding the weighted torques' distance to the exact optimum of
//!    the cone program (the lift-off-only proof is in [`active_set`]). This covers both cases of
//!    the Nao's crawl: the inner toe corners lift off, and a toe or forearm point slides. The
//!    small solve is in `reduced`, the certificate in `certificate`. Over a grid,
//!    [`solve_quasi_static_warm`] starts each pose from its neighbour's working set
//!    ([`WarmStart`]: its states, slip directions, slip sizes and multipliers) and skips the
//!    closed form: 3.1 small solves per pose over Table 1 instead of about 10 cold, and no pose
//!    left for Clarabel.
//! 3. Otherwise *conic* ([`conic`]): the same objective as a QP with second-order cones (friction)
//!    and a zero cone (balance), solved by Clarabel, then projected back onto the balance
//!    equations so that the residual is at rounding level.
//!
//! A moving robot: [`solve_loaded_into`] adds a generalized force to `g` (the inertial force
//! `M a + h` of [`crate::kinematics::inverse_dynamics`]), so the contacts and motors carry
//! gravity and inertia together by the same method.
//!
//! Units: N, N m, metres, world frame.

// Dense linear algebra on small matrices reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

pub mod active_set;
mod certificate;
pub mod closed_form;
pub mod conic;
mod newton;
mod reduced;
pub mod scratch;
pub mod settings;
pub mod sliding;
pub mod solve;

pub use scratch::StaticsScratch;
pub use settings::{StaticsMethod, StaticsSettings, default_joint_weights};
pub use sliding::WarmStart;
pub use solve::{
    solve_loaded_into, solve_quasi_static, solve_quasi_static_into, solve_quasi_static_warm,
};

use nalgebra::{Point3, Unit, Vector3};

use crate::Result;
use crate::kinematics::forward::frame_point;
use crate::model::{RobotModel, Workspace};

/// A point contact with the floor.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// A name for reports (e.g. the contact frame's name).
    pub name: String,
    /// The body the contact point is rigidly attached to.
    pub body: usize,
    /// The contact point in the world frame (m).
    pub point: Point3<f64>,
    /// The floor's outward normal at the contact, world frame (for a flat floor, +z).
    pub normal: Unit<Vector3<f64>>,
}

impl Contact {
    /// The contact at frame `frame_name` of `model`, moved `radius` metres against `normal`
    /// (for the Nao's forearm frames, which lie on the forearm axis, the radius is 0.025 m; for
    /// the toe frames, which lie on the sole, 0). `workspace` must hold forward kinematics.
    pub fn at_frame(
        model: &RobotModel,
        workspace: &Workspace,
        frame_name: &str,
        radius: f64,
        normal: Unit<Vector3<f64>>,
    ) -> Result<Self> {
        crate::error::ensure_finite("contact radius", radius)?;
        let frame = model.frame_id(frame_name)?;
        let center = frame_point(model, workspace, frame, &Point3::origin());
        Ok(Self {
            name: frame_name.to_string(),
            body: model.frame(frame).body,
            point: center - radius * normal.into_inner(),
            normal,
        })
    }
}

/// Whether a force distribution within the bounds exists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StaticsStatus {
    /// Balanced within the friction cones; the torques are the weighted-least-squares optimum.
    Optimal,
    /// No force distribution balances the robot within the friction cones (it would tip over,
    /// need a pulling contact, or slide). The solution holds the unbounded least-squares forces (as
    /// if the contacts could pull and friction were unlimited) for diagnosis; do not use its
    /// torques as a cost.
    Infeasible,
    /// The conic solver stopped without an answer (iteration limit, numerical trouble); the
    /// solution holds the unbounded least-squares forces as for `Infeasible`.
    NotConverged,
}

/// The result of [`solve_quasi_static`].
#[derive(Debug, Clone, PartialEq)]
pub struct StaticsSolution {
    /// Optimal, infeasible or not converged.
    pub status: StaticsStatus,
    /// Motor torques per joint (N m, or N for prismatic joints), `nq` entries in joint order:
    /// a mimic follower's torque is folded (times its multiplier) onto its leader, and the
    /// follower's entry is zero. For the Nao, `LHipYawPitch` carries both hip yaw-pitch joints.
    pub joint_torques_nm: Vec<f64>,
    /// Joint torques before folding, `tau = g - J^T f` restricted to the joints (`nq` entries).
    pub joint_torques_unfolded_nm: Vec<f64>,
    /// The force the floor exerts on the robot at each contact, world frame (N).
    pub contact_forces_n: Vec<Vector3<f64>>,
    /// Euclidean norm of the six base rows of `g - J^T f` (N and N m mixed, as a number);
    /// below 1e-9 whenever the status is `Optimal`.
    pub equilibrium_residual: f64,
    /// `sum_j w_j joint_torques_nm[j]^2` (N^2 m^2), without the regularisation term.
    pub objective: f64,
    /// Whether some contact bound is active in the solution: a contact lifts off or sits on its
    /// friction cone (slack below [`ACTIVE_BOUND_RELATIVE`] times the weight). Always false on the
    /// closed-form path; true on the active-set path whenever a contact was dropped or slides.
    pub bounds_active: bool,
    /// `"closed-form"` (no bound active), `"active-set"` (the working set of lifting and
    /// sliding contacts of [`sliding`], certified optimal) or `"clarabel"`.
    pub solver: &'static str,
    /// Reduced solves the working-set method ([`sliding`]) spent on this pose (0 when it did not
    /// run), whether or not it certified the answer: a measure of the work, for benchmarks.
    pub working_set_solves: usize,
}

impl StaticsSolution {
    /// An empty solution sized for `model` and `n_contacts`, for [`solve_quasi_static_into`].
    pub fn empty(model: &RobotModel, n_contacts: usize) -> Self {
        Self {
            status: StaticsStatus::NotConverged,
            joint_torques_nm: vec![0.0; model.nq()],
            joint_torques_unfolded_nm: vec![0.0; model.nq()],
            contact_forces_n: vec![Vector3::zeros(); n_contacts],
            equilibrium_residual: f64::INFINITY,
            objective: f64::INFINITY,
            bounds_active: false,
            solver: "closed-form",
            working_set_solves: 0,
        }
    }
}

/// Largest equilibrium residual accepted as `Optimal` (N, N m).
pub const EQUILIBRIUM_TOLERANCE: f64 = 1e-9;

/// Contact-bound tolerance relative to the robot's weight: a contact whose `f_n` is above
/// `-tol` and whose `||f_t||` is below `mu f_n + tol`, with `tol = CONE_TOLERANCE_RELATIVE * m |g|`,
/// counts as within bounds for the closed form (about 5e-7 N for the Nao; rounding is far
/// smaller).
pub const CONE_TOLERANCE_RELATIVE: f64 = 1e-8;

/// The same tolerance for the conic solution (about 5e-6 N for the Nao), whose interior-point
/// accuracy is about 1e-10 relative before the projection onto the balance equations.
pub const CONIC_CONE_TOLERANCE_RELATIVE: f64 = 1e-7;

/// A contact whose cone slack `mu f_n - ||f_t||` is below this fraction of the weight counts as
/// an active bound (lifting off, or sliding) in [`StaticsSolution::bounds_active`].
pub const ACTIVE_BOUND_RELATIVE: f64 = 1e-6;
