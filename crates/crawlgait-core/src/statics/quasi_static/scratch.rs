//! Preallocated buffers of the quasi-static solver (one per thread).

use nalgebra::{DMatrix, DVector};

use super::reduced::Problem;
use crate::kinematics::jacobian::BASE_DOF;
use crate::model::RobotModel;

/// Buffers for [`super::solve_quasi_static`]: with them the closed-form path allocates nothing.
/// Sized by [`StaticsScratch::new`]; resized (allocating once) if a call brings another number
/// of contacts or another model size.
#[derive(Debug, Clone)]
pub struct StaticsScratch {
    pub(crate) nq: usize,
    pub(crate) n_contacts: usize,
    /// Generalized gravity, 6 + nq.
    pub(crate) gravity: DVector<f64>,
    /// `A = J_base^T`, 6 x 3n: `A f` is the net contact force and moment about the base origin.
    pub(crate) balance: DMatrix<f64>,
    /// `J_q^T`, nq x 3n: joint torques produced by the contact forces.
    pub(crate) joint_map: DMatrix<f64>,
    /// The square roots of the joint weights (nq), refilled by each assembly.
    pub(crate) sqrt_weights: Vec<f64>,
    /// `B = sqrt(W) F J_q^T`, nq x 3n (F folds mimic followers onto leaders).
    pub(crate) weighted_map: DMatrix<f64>,
    /// `c = sqrt(W) F g_q`, nq.
    pub(crate) weighted_gravity: DVector<f64>,
    /// `H = P B^T B P + eps I` (or `B^T B + eps I` for the conic path) and its factor, 3n x 3n.
    pub(crate) hessian: DMatrix<f64>,
    /// `(A A^T)^{-1} A` transposed, 3n x 6.
    pub(crate) h_inv_balance_t: DMatrix<f64>,
    /// Least-norm balanced forces `f_p`, 3n.
    pub(crate) particular: DVector<f64>,
    /// Projector onto the null space of `A`, 3n x 3n.
    pub(crate) projector: DMatrix<f64>,
    /// `B P`, nq x 3n.
    pub(crate) projected_map: DMatrix<f64>,
    /// Workspace vector, 3n.
    pub(crate) work: DVector<f64>,
    /// Contact forces, 3n.
    pub(crate) forces: DVector<f64>,
    /// The absolute Tikhonov weight `eps` of the last Hessian.
    pub(crate) regularization: f64,
    /// Joint torques before folding, nq.
    pub(crate) torques: DVector<f64>,
    /// The certificate's tolerance for this solve ([`super::sliding::CERTIFICATE_TOLERANCE_RELATIVE`]
    /// unless a caller asks for another, see `solve_toward_target`).
    pub(crate) certificate_tolerance: f64,
    /// The working-set method's problem buffers (filled per pose).
    pub(crate) problem: Problem,
    /// The working set of the current run of [`super::sliding`], in buffers kept across poses.
    pub(crate) working_set: super::sliding::WarmStart,
}

impl StaticsScratch {
    /// Buffers for `model` with `n_contacts` contacts.
    pub fn new(model: &RobotModel, n_contacts: usize) -> Self {
        let nq = model.nq();
        let m = 3 * n_contacts;
        Self {
            nq,
            n_contacts,
            gravity: DVector::zeros(BASE_DOF + nq),
            balance: DMatrix::zeros(BASE_DOF, m),
            joint_map: DMatrix::zeros(nq, m),
            weighted_map: DMatrix::zeros(nq, m),
            sqrt_weights: Vec::with_capacity(nq),
            weighted_gravity: DVector::zeros(nq),
            hessian: DMatrix::zeros(m, m),
            h_inv_balance_t: DMatrix::zeros(m, BASE_DOF),
            particular: DVector::zeros(m),
            projector: DMatrix::zeros(m, m),
            projected_map: DMatrix::zeros(nq, m),
            work: DVector::zeros(m),
            forces: DVector::zeros(m),
            regularization: 0.0,
            torques: DVector::zeros(nq),
            certificate_tolerance: super::sliding::CERTIFICATE_TOLERANCE_RELATIVE,
            problem: Problem::default(),
            working_set: super::sliding::WarmStart::new(),
        }
    }

    /// Resizes for `model` and `n_contacts` if needed.
    pub(crate) fn fit(&mut self, model: &RobotModel, n_contacts: usize) {
        if self.nq != model.nq() || self.n_contacts != n_contacts {
            *self = Self::new(model, n_contacts);
        }
    }
}
