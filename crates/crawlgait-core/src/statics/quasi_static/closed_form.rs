//! Assembly of the problem and its closed-form (bound-free) solution.
//!
//! Unknowns: the stacked contact forces `f` (3n). Data, all in [`StaticsScratch`]:
//! `A = J_base^T` (6 x 3n) and `b = g_base` (the balance `A f = b`), `J_q^T` (nq x 3n),
//! `B = sqrt(W) F J_q^T` and `c = sqrt(W) F g_q` (so that the weighted motor torques are
//! `c - B f`). The problem
//!
//! ```text
//! minimise 1/2 ||c - B f||^2 + eps/2 ||f||^2   subject to   A f = b
//! ```
//!
//! is solved by the null-space method, which keeps the balance exact however ill-conditioned the
//! objective is (the Tikhonov weight is tiny, so `B^T B + eps I` has a condition number near
//! `1 / force_regularization`, and a Schur-complement solve loses the balance to cancellation):
//! `f = f_p + P z` with `f_p = A^T (A A^T)^{-1} b` (least-norm balanced forces) and
//! `P = I - A^T (A A^T)^{-1} A` (projector onto the forces that leave the balance unchanged);
//! `z` solves `(P B^T B P + eps I) z = P B^T (c - B f_p) - eps P f_p` (Cholesky), which is the
//! stationarity condition restricted to the null space of `A`. `A A^T` is 6 x 6 and well
//! conditioned when the contacts spread (a tiny ridge covers contacts on one line). Everything
//! runs in the scratch buffers: no allocation.

use nalgebra::{DMatrix, Matrix6, Vector6};

use super::{Contact, StaticsScratch};
use crate::kinematics::jacobian::{BASE_DOF, base_rotation_block, for_each_joint_column};
use crate::model::{RobotModel, Workspace};
use crate::statics::gravity::generalized_gravity_fixed;
use nalgebra::Vector3;

/// Fills the gravity, balance and torque maps of `scratch` for `contacts` (after forward
/// kinematics and centre of mass on `workspace`). `load` (6 + nq entries, checked by the
/// caller), when given, is added to the generalized gravity: the inertial force `M a + h` of a
/// moving robot, which the contacts and motors then carry with gravity.
pub(crate) fn assemble(
    model: &RobotModel,
    workspace: &Workspace,
    contacts: &[Contact],
    gravity: &Vector3<f64>,
    weights: &[f64],
    load: Option<&[f64]>,
    scratch: &mut StaticsScratch,
) {
    let nq = model.nq();
    // Floating-base gravity without allocating (same formulas as generalized_gravity_floating).
    let total = workspace.subtree_masses[0];
    let force = -total * gravity;
    let arm_moment = workspace.subtree_first_moments[0]
        - total * workspace.body_placements[0].translation.vector;
    let moment = -arm_moment.cross(gravity);
    scratch.gravity.fixed_rows_mut::<3>(0).copy_from(&force);
    scratch.gravity.fixed_rows_mut::<3>(3).copy_from(&moment);
    generalized_gravity_fixed(
        model,
        workspace,
        gravity,
        &mut scratch.gravity.as_mut_slice()[BASE_DOF..],
    );
    if let Some(load) = load {
        for (g, l) in scratch.gravity.iter_mut().zip(load) {
            *g += l;
        }
    }

    // The contacts' Jacobians written straight into the balance (6 x m) and joint (nq x m)
    // maps, column-major: column 3c + k holds row k of contact c's Jacobian, the same numbers as
    // `point_jacobian_into` (the base block `[I, -[p - p_root]x]`, the moving joints' columns).
    let m = 3 * contacts.len();
    debug_assert_eq!(scratch.balance.ncols(), m);
    scratch.joint_map.fill(0.0);
    for (c, contact) in contacts.iter().enumerate() {
        let rotation = base_rotation_block(workspace, &contact.point);
        let balance = &mut scratch.balance.as_mut_slice()[3 * c * BASE_DOF..(3 * c + 3) * BASE_DOF];
        for (k, column) in balance.chunks_exact_mut(BASE_DOF).enumerate() {
            for i in 0..3 {
                column[i] = if i == k { 1.0 } else { 0.0 };
                column[3 + i] = rotation[(k, i)];
            }
        }
        let joints = &mut scratch.joint_map.as_mut_slice()[3 * c * nq..(3 * c + 3) * nq];
        for_each_joint_column(model, workspace, contact.body, &contact.point, |j, v| {
            for k in 0..3 {
                joints[k * nq + j] = v[k];
            }
        });
    }

    // Weighted, folded maps: columns of a column-major matrix are contiguous slices. The
    // weights' square roots and the mimic followers once, then every column.
    scratch.sqrt_weights.clear();
    scratch
        .sqrt_weights
        .extend(weights.iter().take(nq).map(|w| w.sqrt()));
    let followers: Vec<(usize, usize, f64)> = model
        .joints()
        .iter()
        .enumerate()
        .filter_map(|(j, joint)| joint.mimic.map(|mm| (j, mm.leader, mm.multiplier)))
        .collect();
    let sqrt_weights = &scratch.sqrt_weights;
    let weigh = |torques: &mut [f64]| {
        if torques.len() != nq || sqrt_weights.len() != nq {
            return;
        }
        for &(j, leader, multiplier) in &followers {
            torques[leader] += multiplier * torques[j];
            torques[j] = 0.0;
        }
        for (t, w) in torques.iter_mut().zip(sqrt_weights) {
            *t *= w;
        }
    };
    scratch.weighted_map.copy_from(&scratch.joint_map);
    for column in scratch
        .weighted_map
        .as_mut_slice()
        .chunks_exact_mut(nq.max(1))
    {
        weigh(column);
    }
    scratch
        .weighted_gravity
        .copy_from(&scratch.gravity.rows(BASE_DOF, nq));
    weigh(scratch.weighted_gravity.as_mut_slice());
}

/// Writes `H = B^T B + eps I` into `scratch.hessian` and returns `eps`
/// (`relative * trace(B^T B) / 3n`, or `relative` when `B` is zero).
pub(crate) fn build_hessian(scratch: &mut StaticsScratch, relative: f64) -> f64 {
    scratch
        .weighted_map
        .tr_mul_to(&scratch.weighted_map, &mut scratch.hessian);
    let m = scratch.hessian.nrows();
    let trace = scratch.hessian.trace();
    let eps = if trace > 0.0 && m > 0 {
        relative * trace / m as f64
    } else {
        relative
    };
    for i in 0..m {
        scratch.hessian[(i, i)] += eps;
    }
    eps
}

/// In-place Cholesky `H = L L^T` of a symmetric positive definite matrix (lower triangle
/// written; the upper one is left as it was). False if a pivot is not positive and finite.
pub(crate) fn cholesky_in_place(h: &mut DMatrix<f64>) -> bool {
    let n = h.nrows();
    for j in 0..n {
        let mut d = h[(j, j)];
        for k in 0..j {
            d -= h[(j, k)] * h[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        h[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = h[(i, j)];
            for k in 0..j {
                s -= h[(i, k)] * h[(j, k)];
            }
            h[(i, j)] = s / d;
        }
    }
    true
}

/// Solves `L L^T x = x` in place with the factor from [`cholesky_in_place`].
pub(crate) fn cholesky_solve_in_place(l: &DMatrix<f64>, x: &mut [f64]) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = x[i];
        for k in 0..i {
            s -= l[(i, k)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
}

/// The net contact wrench `A f` minus the base gravity `b`, as `b - A f`.
pub(crate) fn balance_residual(scratch: &StaticsScratch, forces: &[f64]) -> Vector6<f64> {
    let mut r = Vector6::zeros();
    for i in 0..BASE_DOF {
        let mut s = scratch.gravity[i];
        for (k, f) in forces.iter().enumerate() {
            s -= scratch.balance[(i, k)] * f;
        }
        r[i] = s;
    }
    r
}

/// Solves the bound-free problem into `scratch.forces`. False when a factorisation fails; the
/// caller checks the balance residual (large when the balance equations are inconsistent).
pub(crate) fn solve_closed_form(
    scratch: &mut StaticsScratch,
    relative_regularization: f64,
) -> bool {
    let m = scratch.forces.len();
    if m == 0 {
        return false;
    }
    // G = A A^T (6 x 6, well conditioned when the contacts spread), with a tiny ridge for
    // contacts on one line (rank-deficient A).
    let mut gram = Matrix6::zeros();
    for i in 0..BASE_DOF {
        for j in 0..=i {
            let mut s = 0.0;
            for k in 0..m {
                s += scratch.balance[(i, k)] * scratch.balance[(j, k)];
            }
            gram[(i, j)] = s;
            gram[(j, i)] = s;
        }
    }
    let ridge = 1e-13 * gram.trace() / BASE_DOF as f64;
    for i in 0..BASE_DOF {
        gram[(i, i)] += ridge;
    }
    let Some(gram) = gram.cholesky() else {
        return false;
    };
    // W^T = (G^{-1} A)^T (3n x 6); particular solution f_p = A^T G^{-1} b.
    for k in 0..m {
        let column = Vector6::from_fn(|i, _| scratch.balance[(i, k)]);
        let w = gram.solve(&column);
        for i in 0..BASE_DOF {
            scratch.h_inv_balance_t[(k, i)] = w[i];
        }
    }
    let b = scratch.gravity.fixed_rows::<6>(0).into_owned();
    let g_inv_b = gram.solve(&b);
    for k in 0..m {
        scratch.particular[k] = (0..BASE_DOF)
            .map(|i| scratch.balance[(i, k)] * g_inv_b[i])
            .sum();
    }
    // P = I - A^T W, the orthogonal projector onto the null space of A.
    for j in 0..m {
        for i in 0..m {
            let mut s = if i == j { 1.0 } else { 0.0 };
            for l in 0..BASE_DOF {
                s -= scratch.balance[(l, i)] * scratch.h_inv_balance_t[(j, l)];
            }
            scratch.projector[(i, j)] = s;
        }
    }
    // f = f_p + P z minimises ||c - B f||^2 + eps ||f||^2 over z with
    // (P B^T B P + eps I) z = P B^T (c - B f_p) - eps P f_p (z stays in the range of P).
    scratch
        .weighted_map
        .mul_to(&scratch.projector, &mut scratch.projected_map);
    let eps = build_hessian_of(
        &scratch.projected_map,
        &mut scratch.hessian,
        relative_regularization,
        &scratch.weighted_map,
    );
    scratch.regularization = eps;
    if !cholesky_in_place(&mut scratch.hessian) {
        return false;
    }
    // rhs = (BP)^T (c - B f_p) - eps P f_p.
    scratch.torques.copy_from(&scratch.weighted_gravity);
    scratch
        .torques
        .gemv(-1.0, &scratch.weighted_map, &scratch.particular, 1.0);
    scratch
        .forces
        .gemv_tr(1.0, &scratch.projected_map, &scratch.torques, 0.0);
    scratch
        .forces
        .gemv(-eps, &scratch.projector, &scratch.particular, 1.0);
    cholesky_solve_in_place(&scratch.hessian, scratch.forces.as_mut_slice());
    // f = f_p + P z.
    scratch.work.copy_from(&scratch.particular);
    scratch
        .work
        .gemv(1.0, &scratch.projector, &scratch.forces, 1.0);
    std::mem::swap(&mut scratch.forces, &mut scratch.work);
    scratch.forces.iter().all(|f| f.is_finite())
}

/// `H = M^T M + eps I` with `eps = relative * trace(B^T B) / 3n` (`relative` when B is zero).
fn build_hessian_of(
    map: &DMatrix<f64>,
    hessian: &mut DMatrix<f64>,
    relative: f64,
    unprojected: &DMatrix<f64>,
) -> f64 {
    map.tr_mul_to(map, hessian);
    let m = hessian.nrows();
    let eps = regularization_of(unprojected, relative);
    for i in 0..m {
        hessian[(i, i)] += eps;
    }
    eps
}

/// The absolute Tikhonov weight `eps = relative * ||B||_F^2 / 3n` of the closed form (`relative`
/// when `B` is zero), as [`solve_closed_form`] stores it in `scratch.regularization`.
pub(crate) fn regularization_weight(scratch: &StaticsScratch, relative: f64) -> f64 {
    regularization_of(&scratch.weighted_map, relative)
}

fn regularization_of(weighted_map: &DMatrix<f64>, relative: f64) -> f64 {
    let m = weighted_map.ncols();
    let trace = weighted_map.norm_squared();
    if trace > 0.0 && m > 0 {
        relative * trace / m as f64
    } else {
        relative
    }
}
