//! The duality-gap certificate of the working-set method ([`super::sliding`]).
//!
//! The result is accepted only with a bound on its distance to the exact optimum. For any
//! multipliers `lambda` (balance) and `z_c` in the second-order cone (self-dual), weak duality
//! gives, for a primal feasible `f` with stationarity residual
//! `r = H f - q - A^T lambda - sum_c K_c^T z_c` (`K_c f_c = (mu n.f_c, t1.f_c, t2.f_c)`),
//!
//! ```text
//! phi(f) - phi* <= gap := 1/2 r^T H^{-1} r + sum_c z_c . K_c f_c,
//! ```
//!
//! (the Lagrangian is a quadratic with Hessian `H`, minimised at `f - H^{-1} r`), and strong
//! convexity gives `1/2 ||B (f - f*)||^2 + eps/2 ||f - f*||^2 <= phi(f) - phi*`. So the weighted
//! motor torques `sqrt(W) u` lie within `sqrt(2 gap)` (Euclidean norm) of the exact optimum's.
//! The multipliers are read off the solution: `lambda` by least squares over the working set's
//! stationarity rows, `z_c = 0` for a free contact, `K_c^T z_c = gamma (mu n - d)` with
//! `gamma = max(0, g_c . (mu n - d) / (1 + mu^2))` for a sliding one (`g_c` the gradient minus
//! `A_c^T lambda`), and for a dropped one the projection onto the cone of `K_c^{-T} g_c`. The
//! run is accepted when the balance residual is below [`super::EQUILIBRIUM_TOLERANCE`], every
//! contact is inside its cone to the closed form's tolerance, and
//! `sqrt(2 gap) <= CERTIFICATE_TOLERANCE_RELATIVE * max(1, sqrt(phi))`. An infeasible problem can
//! never pass the primal check, so infeasibility is always decided by Clarabel.

use nalgebra::Vector3;

use super::reduced::{Column, Problem, Reduced, dot};
use super::sliding::State;
use crate::kinematics::jacobian::BASE_DOF;

/// Accept the working-set result when the weighted torques (Euclidean norm of `sqrt(W) u`) are
/// provably within this much (N m, times `max(1, sqrt(objective))`) of the exact optimum's: half
/// the 1e-6 relative to which the paths are compared. The bound is loose: it also pays for the
/// squeeze between two contacts on one body, which only the tiny Tikhonov term sees; measured
/// torque differences to Clarabel are about 1e-11 N m.
pub const CERTIFICATE_TOLERANCE_RELATIVE: f64 = 5e-7;

impl Problem {
    /// `H f - q`, the objective's gradient (half of it) at forces `f`, into `out` (m).
    pub(super) fn gradient_into(&self, f: &[f64], out: &mut [f64]) {
        let m = self.m;
        for (i, g) in out.iter_mut().enumerate().take(m) {
            *g = dot(&self.hessian[i * m..(i + 1) * m], f) - self.linear[i];
        }
    }

    /// Contact `c`'s part of `gradient - A^T lambda` (what its cone's multiplier must balance),
    /// and the size of the terms it came from, for relative tolerances.
    pub(super) fn contact_dual_gradient(
        &self,
        gradient: &[f64],
        lambda: &[f64; BASE_DOF],
        c: usize,
    ) -> (Vector3<f64>, f64) {
        let m = self.m;
        let mut g = Vector3::zeros();
        let mut scale = 0.0f64;
        for l in 0..3 {
            let k = 3 * c + l;
            let pushed: f64 = (0..BASE_DOF)
                .map(|i| self.balance[i * m + k] * lambda[i])
                .sum();
            g[l] = gradient[k] - pushed;
            scale = scale.max(gradient[k].abs()).max(pushed.abs());
        }
        (g, scale)
    }

    /// The multiplier `gamma` of sliding contact `c`'s plane `(mu n - d) . f_c = 0` from its
    /// dual gradient `g` ([`Problem::contact_dual_gradient`]); negative: the contact wants
    /// inside its cone.
    pub(super) fn cone_multiplier(&self, g: &Vector3<f64>, c: usize, d: &Vector3<f64>) -> f64 {
        let mu = self.mu;
        g.dot(&(mu * self.normals[c] - d)) / (1.0 + mu * mu)
    }

    /// `r^T H^{-1} r`, or infinity if `H` is not positive definite: `H` is block diagonal over
    /// the contact groups, so each group's block is factored (once per pose) and solved alone.
    pub(super) fn inverse_quadratic(&mut self, r: &[f64]) -> f64 {
        let m = self.m;
        if self.factored.is_none() {
            let mut ok = true;
            let mut offset = 0;
            for g in 0..self.group_count {
                let rows = &self.group_rows[self.group_offsets[g]..self.group_offsets[g + 1]];
                let size = rows.len();
                let block = &mut self.factor[offset..offset + size * size];
                for (a, &i) in rows.iter().enumerate() {
                    for (b, &j) in rows.iter().enumerate().take(a + 1) {
                        block[a * size + b] = self.hessian[i * m + j];
                    }
                }
                ok &= cholesky_rows(block, size);
                offset += size * size;
            }
            self.factored = Some(ok);
        }
        if self.factored != Some(true) {
            return f64::INFINITY;
        }
        let x = &mut self.work.p[..m];
        let mut total = 0.0;
        let mut offset = 0;
        for g in 0..self.group_count {
            let rows = &self.group_rows[self.group_offsets[g]..self.group_offsets[g + 1]];
            let size = rows.len();
            for (xa, &i) in x.iter_mut().zip(rows) {
                *xa = r[i];
            }
            let l = &self.factor[offset..offset + size * size];
            for i in 0..size {
                let s = x[i] - dot(&l[i * size..i * size + i], &x[..i]);
                x[i] = s / l[i * size + i];
                total += x[i] * x[i];
            }
            offset += size * size;
        }
        total
    }
}

/// In-place lower Cholesky factor of the row-major `m x m` matrix `l` (its lower triangle);
/// false if a pivot is not positive and finite.
fn cholesky_rows(l: &mut [f64], m: usize) -> bool {
    for j in 0..m {
        let row_j = &mut l[j * m..(j + 1) * m];
        let d = row_j[j] - dot(&row_j[..j], &row_j[..j]);
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        row_j[j] = d;
        for i in (j + 1)..m {
            let (upper, lower) = l.split_at_mut(i * m);
            let s = lower[j] - dot(&lower[..j], &upper[j * m..j * m + j]);
            lower[j] = s / d;
        }
    }
    true
}

/// What one contact's multiplier says, from the certificate pass.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct DualReading {
    /// Sliding: the multiplier `gamma` of the cone (negative: the contact wants inside).
    pub(super) gamma: f64,
    /// Dropped: `mu ||g_t|| - g_n`, positive when the multiplier is outside the dual cone.
    pub(super) violation: f64,
    /// Size of the gradient terms, for relative tolerances.
    pub(super) scale: f64,
    /// Dropped: the slip direction of the cone ray along which the objective falls fastest,
    /// `-g_t / ||g_t||` (zero when `g_t = 0`).
    pub(super) descent: Vector3<f64>,
}

/// The duality-gap bound of `f` (see the module documentation) and each contact's reading.
pub(super) fn certificate(
    problem: &mut Problem,
    columns: &[Column],
    reduced: &Reduced,
    states: &[State],
    directions: &[Vector3<f64>],
    f: &[f64],
) -> (f64, Vec<DualReading>) {
    let m = problem.m;
    let mu = problem.mu;
    // Gradient H f - q.
    let mut gradient = std::mem::take(&mut problem.work.gradient);
    gradient.clear();
    gradient.resize(m, 0.0);
    problem.gradient_into(f, &mut gradient);
    // The balance multiplier of the working set's own optimality conditions (the least-squares
    // multiplier of the reduced gradient, which those conditions make exact).
    debug_assert_eq!(columns.len(), reduced.k);
    let lambda = reduced.lambda;
    let mut residual = std::mem::take(&mut problem.work.residual);
    residual.clear();
    residual.resize(m, 0.0);
    let mut complementarity = 0.0;
    let mut readings = vec![DualReading::default(); states.len()];
    for (c, state) in states.iter().enumerate() {
        let (g, scale) = problem.contact_dual_gradient(&gradient, &lambda, c);
        readings[c].scale = scale;
        let n = problem.normals[c];
        let dual_force = match state {
            State::Free => Vector3::zeros(),
            State::Sliding => {
                let gamma = problem.cone_multiplier(&g, c, &directions[c]);
                readings[c].gamma = gamma;
                gamma.max(0.0) * (mu * n - directions[c])
            }
            State::Dropped => {
                let (t1, t2) = problem.tangents[c];
                let (z0, z1, z2) = (g.dot(&n) / mu, g.dot(&t1), g.dot(&t2));
                let zt = z1.hypot(z2);
                readings[c].violation = mu * zt - mu * z0;
                let gt = g - g.dot(&n) * n;
                let size = gt.norm();
                if size > 0.0 {
                    readings[c].descent = -gt / size;
                }
                // Projection of z onto the second-order cone.
                let (p0, p1, p2) = if zt <= z0 {
                    (z0, z1, z2)
                } else if zt <= -z0 {
                    (0.0, 0.0, 0.0)
                } else {
                    let a = 0.5 * (z0 + zt);
                    (a, a * z1 / zt, a * z2 / zt)
                };
                mu * p0 * n + p1 * t1 + p2 * t2
            }
        };
        let fc = Vector3::new(f[3 * c], f[3 * c + 1], f[3 * c + 2]);
        complementarity += dual_force.dot(&fc).abs();
        for l in 0..3 {
            residual[3 * c + l] = g[l] - dual_force[l];
        }
    }
    let gap = 0.5 * problem.inverse_quadratic(&residual) + complementarity;
    problem.work.gradient = gradient;
    problem.work.residual = residual;
    (gap, readings)
}
