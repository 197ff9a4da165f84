//! Exact active set with *sliding* contacts, certified by a duality-gap bound, before falling
//! back to the conic solver.
//!
//! # Why
//!
//! In most of the Nao's crawl poses (about three quarters of Table 1) friction binds at some toe
//! or forearm point: the optimum puts that contact on the surface of its friction cone. The
//! lift-off active set ([`super::active_set`]) cannot represent that state, and an interior-point
//! solve costs about ten times more than a handful of small dense solves.
//!
//! # The working set
//!
//! With `H = B^T B + eps I` and `q = B^T c` (the same objective as [`super::conic`]), every
//! contact is in one of three states:
//!
//! * *free*: `f_c` unconstrained (3 unknowns), its cone inactive;
//! * *dropped*: `f_c = 0` (the apex: the contact lifts off);
//! * *sliding* with unit slip direction `d` in the tangent plane: `f_c` restricted to the plane
//!   `(mu n - d) . f_c = 0` that touches the cone along the ray `n + mu d` (2 unknowns, along
//!   `u1 = (n + mu d) / |n + mu d|` and `u2 = n x d`).
//!
//! For a fixed working set the problem is an equality-constrained least-squares problem in the
//! `k` remaining unknowns `y` (`f = P y`, `P` orthonormal and block diagonal), solved by the
//! null-space method with a Householder QR of `(A P)^T`, which keeps the balance exact however
//! ill conditioned `P^T H P` is. The constraint `||f_t|| <= mu f_n` is curved, so the slip
//! directions are updated by Newton's method on the Lagrangian: after each solve
//! `d <- f_t / ||f_t||`, and the reduced Hessian carries the constraint's curvature
//! `gamma / ||f_t||` along `u2` (`gamma >= 0` its multiplier), which makes the convergence
//! quadratic. States change as in a primal active-set method: a free or sliding contact that
//! pulls is dropped; a free contact outside its cone starts sliding; when the primal state is
//! settled, a sliding contact with `gamma < 0` is freed and a dropped contact whose multiplier is
//! outside the dual cone is added back. Iterations are capped; an uncertified run falls back to
//! Clarabel, so the heuristic parts can cost time, never correctness.
//!
//! # The certificate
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

use super::conic::tangent_basis;
use super::{Contact, EQUILIBRIUM_TOLERANCE, StaticsScratch};
use crate::kinematics::jacobian::BASE_DOF;

/// Accept the working-set result when the weighted torques (Euclidean norm of `sqrt(W) u`) are
/// provably within this much (N m, times `max(1, sqrt(objective))`) of the exact optimum's: half
/// the 1e-6 relative to which the paths are compared. The bound is loose: it also pays for the
/// squeeze between two contacts on one body, which only the tiny Tikhonov term sees; measured
/// torque differences to Clarabel are about 1e-11 N m.
pub const CERTIFICATE_TOLERANCE_RELATIVE: f64 = 5e-7;

/// Largest number of reduced solves in one working-set run.
pub const MAX_WORKING_SET_SOLVES: usize = 30;

/// Relative tolerance on the dual conditions that trigger a state change (`gamma < 0` of a
/// sliding contact, a dropped contact's multiplier outside the dual cone), against the size of
/// the gradient terms.
const DUAL_TRIGGER_RELATIVE: f64 = 1e-6;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Free,
    Sliding,
    Dropped,
}

/// The problem data of one pose, dense and row major (`m = 3 n`).
struct Problem {
    m: usize,
    mu: f64,
    /// `H = B^T B + eps I`, m x m.
    hessian: Vec<f64>,
    /// `q = B^T c`, m.
    linear: Vec<f64>,
    /// `A`, 6 x m.
    balance: Vec<f64>,
    /// `b`, 6.
    rhs: [f64; BASE_DOF],
    /// `||c||^2`.
    constant: f64,
    normals: Vec<Vector3<f64>>,
    tangents: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Lower Cholesky factor of `H` (row major), computed on the first certificate.
    factor: Option<Vec<f64>>,
}

impl Problem {
    fn new(contacts: &[Contact], mu: f64, scratch: &StaticsScratch) -> Self {
        let m = 3 * contacts.len();
        let nq = scratch.nq;
        let b = &scratch.weighted_map;
        let eps = scratch.regularization;
        let mut hessian = vec![0.0; m * m];
        for i in 0..m {
            let bi = b.column(i);
            for j in 0..=i {
                let v = bi.dot(&b.column(j));
                hessian[i * m + j] = v;
                hessian[j * m + i] = v;
            }
            hessian[i * m + i] += eps;
        }
        let linear = (0..m)
            .map(|k| {
                (0..nq)
                    .map(|j| b[(j, k)] * scratch.weighted_gravity[j])
                    .sum()
            })
            .collect();
        let mut balance = vec![0.0; BASE_DOF * m];
        for i in 0..BASE_DOF {
            for k in 0..m {
                balance[i * m + k] = scratch.balance[(i, k)];
            }
        }
        let mut rhs = [0.0; BASE_DOF];
        for (i, r) in rhs.iter_mut().enumerate() {
            *r = scratch.gravity[i];
        }
        Self {
            m,
            mu,
            hessian,
            linear,
            balance,
            rhs,
            constant: scratch.weighted_gravity.norm_squared(),
            normals: contacts.iter().map(|c| c.normal.into_inner()).collect(),
            tangents: contacts.iter().map(|c| tangent_basis(&c.normal)).collect(),
            factor: None,
        }
    }

    /// `||L^{-1} r||^2 = r^T H^{-1} r`, or infinity if `H` is not positive definite.
    fn inverse_quadratic(&mut self, r: &[f64]) -> f64 {
        let m = self.m;
        if self.factor.is_none() {
            let mut l = self.hessian.clone();
            for j in 0..m {
                let mut d = l[j * m + j];
                for k in 0..j {
                    d -= l[j * m + k] * l[j * m + k];
                }
                if !(d > 0.0 && d.is_finite()) {
                    return f64::INFINITY;
                }
                let d = d.sqrt();
                l[j * m + j] = d;
                for i in (j + 1)..m {
                    let mut s = l[i * m + j];
                    for k in 0..j {
                        s -= l[i * m + k] * l[j * m + k];
                    }
                    l[i * m + j] = s / d;
                }
            }
            self.factor = Some(l);
        }
        let Some(l) = &self.factor else {
            return f64::INFINITY;
        };
        let mut x = r.to_vec();
        let mut total = 0.0;
        for i in 0..m {
            let mut s = x[i];
            for k in 0..i {
                s -= l[i * m + k] * x[k];
            }
            x[i] = s / l[i * m + i];
            total += x[i] * x[i];
        }
        total
    }
}

/// One column of the working-set basis: contact `contact`, world direction `u` (unit).
#[derive(Debug, Clone, Copy)]
struct Column {
    contact: usize,
    u: Vector3<f64>,
    /// Curvature added to the reduced Hessian's diagonal (sliding contacts' `u2`).
    curvature: f64,
}

/// The reduced solve's factorisation, kept to read the balance multiplier off a gradient.
struct Reduced {
    k: usize,
    /// Householder vectors (k each, zero above their index) and their `beta`.
    reflectors: Vec<(Vec<f64>, f64)>,
    /// R (6 x 6 upper, row major) of `(A P)^T = Q R`.
    r: [[f64; BASE_DOF]; BASE_DOF],
}

impl Reduced {
    /// `x <- Q^T x`.
    fn apply_qt(&self, x: &mut [f64]) {
        for (j, (v, beta)) in self.reflectors.iter().enumerate() {
            reflect(v, *beta, j, x);
        }
    }

    /// `x <- Q x`.
    fn apply_q(&self, x: &mut [f64]) {
        for (j, (v, beta)) in self.reflectors.iter().enumerate().rev() {
            reflect(v, *beta, j, x);
        }
    }

    /// Least-squares balance multiplier of a reduced gradient `g` (`(A P)^T lambda ~ g`).
    fn multiplier(&self, g: &[f64]) -> [f64; BASE_DOF] {
        let mut x = g.to_vec();
        self.apply_qt(&mut x);
        let mut lambda = [0.0; BASE_DOF];
        for i in (0..BASE_DOF).rev() {
            let mut s = x[i];
            for j in (i + 1)..BASE_DOF {
                s -= self.r[i][j] * lambda[j];
            }
            lambda[i] = s / self.r[i][i];
        }
        lambda
    }
}

/// `x <- (I - beta v v^T) x`, `v` zero above `start`.
fn reflect(v: &[f64], beta: f64, start: usize, x: &mut [f64]) {
    let mut s = 0.0;
    for i in start..v.len() {
        s += v[i] * x[i];
    }
    s *= beta;
    for i in start..v.len() {
        x[i] -= s * v[i];
    }
}

/// Minimises `1/2 y^T (P^T H P + C) y - (P^T q)^T y` subject to `A P y = b`; returns `f = P y`
/// and the factorisation, or `None` when `A P` is rank deficient or the reduced Hessian is not
/// positive definite.
fn solve_reduced(problem: &Problem, columns: &[Column]) -> Option<(Vec<f64>, Reduced)> {
    let k = columns.len();
    let m = problem.m;
    if k < BASE_DOF {
        return None;
    }
    // T = H P (m x k, row major), then Hr = P^T T + C (k x k).
    let mut t = vec![0.0; m * k];
    for (j, col) in columns.iter().enumerate() {
        let c3 = 3 * col.contact;
        for i in 0..m {
            let row = &problem.hessian[i * m + c3..i * m + c3 + 3];
            t[i * k + j] = row[0] * col.u.x + row[1] * col.u.y + row[2] * col.u.z;
        }
    }
    let mut hr = vec![0.0; k * k];
    for (a, ca) in columns.iter().enumerate() {
        let c3 = 3 * ca.contact;
        for b in 0..=a {
            let v = ca.u.x * t[c3 * k + b]
                + ca.u.y * t[(c3 + 1) * k + b]
                + ca.u.z * t[(c3 + 2) * k + b];
            hr[a * k + b] = v;
            hr[b * k + a] = v;
        }
        hr[a * k + a] += ca.curvature;
    }
    let mut qr: Vec<f64> = columns
        .iter()
        .map(|col| {
            let c3 = 3 * col.contact;
            col.u.x * problem.linear[c3]
                + col.u.y * problem.linear[c3 + 1]
                + col.u.z * problem.linear[c3 + 2]
        })
        .collect();
    // X = (A P)^T, k x 6, column major: x[j] is column j.
    let mut x: Vec<Vec<f64>> = (0..BASE_DOF)
        .map(|i| {
            columns
                .iter()
                .map(|col| {
                    let row =
                        &problem.balance[i * m + 3 * col.contact..i * m + 3 * col.contact + 3];
                    row[0] * col.u.x + row[1] * col.u.y + row[2] * col.u.z
                })
                .collect()
        })
        .collect();
    // Householder QR of X.
    let mut reflectors = Vec::with_capacity(BASE_DOF);
    let mut r = [[0.0; BASE_DOF]; BASE_DOF];
    let scale = x
        .iter()
        .flat_map(|c| c.iter())
        .fold(0.0f64, |s, v| s.max(v.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for j in 0..BASE_DOF {
        let norm = (j..k).map(|i| x[j][i] * x[j][i]).sum::<f64>().sqrt();
        if norm <= 1e-12 * scale {
            return None;
        }
        let alpha = if x[j][j] > 0.0 { -norm } else { norm };
        let mut v = vec![0.0; k];
        v[j] = x[j][j] - alpha;
        v[(j + 1)..k].copy_from_slice(&x[j][(j + 1)..k]);
        let vv: f64 = v.iter().map(|e| e * e).sum();
        let beta = if vv > 0.0 { 2.0 / vv } else { 0.0 };
        for col in x.iter_mut().skip(j) {
            reflect(&v, beta, j, col);
        }
        for (i, row) in r.iter_mut().enumerate().take(j + 1) {
            row[j] = x[j][i];
        }
        reflectors.push((v, beta));
    }
    let reduced = Reduced { k, reflectors, r };
    // M = Q^T Hr Q, two-sided, one reflector at a time.
    for (j, (v, beta)) in reduced.reflectors.iter().enumerate() {
        // p = beta M v; w = p - (beta/2)(v.p) v; M -= v w^T + w v^T.
        let mut p = vec![0.0; k];
        for (i, pi) in p.iter_mut().enumerate() {
            let mut s = 0.0;
            for l in j..k {
                s += hr[i * k + l] * v[l];
            }
            *pi = beta * s;
        }
        let vp: f64 = (j..k).map(|l| v[l] * p[l]).sum();
        let half = 0.5 * beta * vp;
        for l in j..k {
            p[l] -= half * v[l];
        }
        for i in 0..k {
            for l in 0..k {
                hr[i * k + l] -= v[i] * p[l] + p[i] * v[l];
            }
        }
    }
    reduced.apply_qt(&mut qr);
    // u = R^{-T} b (R^T lower triangular).
    let mut y = vec![0.0; k];
    for i in 0..BASE_DOF {
        let mut s = problem.rhs[i];
        for l in 0..i {
            s -= reduced.r[l][i] * y[l];
        }
        y[i] = s / reduced.r[i][i];
    }
    // M22 w = qt2 - M21 u, Cholesky in place on the trailing block.
    let n2 = k - BASE_DOF;
    let mut rhs2: Vec<f64> = (0..n2)
        .map(|i| {
            let row = BASE_DOF + i;
            qr[row] - (0..BASE_DOF).map(|l| hr[row * k + l] * y[l]).sum::<f64>()
        })
        .collect();
    let mut l2 = vec![0.0; n2 * n2];
    for i in 0..n2 {
        for j in 0..n2 {
            l2[i * n2 + j] = hr[(BASE_DOF + i) * k + BASE_DOF + j];
        }
    }
    for j in 0..n2 {
        let mut d = l2[j * n2 + j];
        for l in 0..j {
            d -= l2[j * n2 + l] * l2[j * n2 + l];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let d = d.sqrt();
        l2[j * n2 + j] = d;
        for i in (j + 1)..n2 {
            let mut s = l2[i * n2 + j];
            for l in 0..j {
                s -= l2[i * n2 + l] * l2[j * n2 + l];
            }
            l2[i * n2 + j] = s / d;
        }
    }
    for i in 0..n2 {
        let mut s = rhs2[i];
        for l in 0..i {
            s -= l2[i * n2 + l] * rhs2[l];
        }
        rhs2[i] = s / l2[i * n2 + i];
    }
    for i in (0..n2).rev() {
        let mut s = rhs2[i];
        for l in (i + 1)..n2 {
            s -= l2[l * n2 + i] * rhs2[l];
        }
        rhs2[i] = s / l2[i * n2 + i];
    }
    y[BASE_DOF..].copy_from_slice(&rhs2);
    reduced.apply_q(&mut y);
    let mut f = vec![0.0; m];
    for (col, yj) in columns.iter().zip(&y) {
        for l in 0..3 {
            f[3 * col.contact + l] += yj * col.u[l];
        }
    }
    f.iter().all(|v| v.is_finite()).then_some((f, reduced))
}

/// What one contact's multiplier says, from the certificate pass.
#[derive(Debug, Clone, Copy, Default)]
struct DualReading {
    /// Sliding: the multiplier `gamma` of the cone (negative: the contact wants inside).
    gamma: f64,
    /// Dropped: `mu ||g_t|| - g_n`, positive when the multiplier is outside the dual cone.
    violation: f64,
    /// Size of the gradient terms, for relative tolerances.
    scale: f64,
    /// Dropped: the slip direction of the cone ray along which the objective falls fastest,
    /// `-g_t / ||g_t||` (zero when `g_t = 0`).
    descent: Vector3<f64>,
}

/// The duality-gap bound of `f` (see the module documentation) and each contact's reading.
fn certificate(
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
    let mut gradient = vec![0.0; m];
    for i in 0..m {
        let row = &problem.hessian[i * m..(i + 1) * m];
        gradient[i] = row.iter().zip(f).map(|(h, x)| h * x).sum::<f64>() - problem.linear[i];
    }
    let reduced_gradient: Vec<f64> = columns
        .iter()
        .map(|col| {
            let c3 = 3 * col.contact;
            col.u.x * gradient[c3] + col.u.y * gradient[c3 + 1] + col.u.z * gradient[c3 + 2]
        })
        .collect();
    debug_assert_eq!(reduced_gradient.len(), reduced.k);
    let lambda = reduced.multiplier(&reduced_gradient);
    let mut residual = vec![0.0; m];
    let mut complementarity = 0.0;
    let mut readings = vec![DualReading::default(); states.len()];
    for (c, state) in states.iter().enumerate() {
        let mut g = Vector3::zeros();
        let mut scale = 0.0f64;
        for l in 0..3 {
            let k = 3 * c + l;
            let pushed: f64 = (0..BASE_DOF)
                .map(|i| problem.balance[i * m + k] * lambda[i])
                .sum();
            g[l] = gradient[k] - pushed;
            scale = scale.max(gradient[k].abs()).max(pushed.abs());
        }
        readings[c].scale = scale;
        let n = problem.normals[c];
        let dual_force = match state {
            State::Free => Vector3::zeros(),
            State::Sliding => {
                let ray = mu * n - directions[c];
                let gamma = g.dot(&ray) / (1.0 + mu * mu);
                readings[c].gamma = gamma;
                gamma.max(0.0) * ray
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
    (gap, readings)
}

fn force(f: &[f64], c: usize) -> Vector3<f64> {
    Vector3::new(f[3 * c], f[3 * c + 1], f[3 * c + 2])
}

/// Runs the working-set method from the closed-form forces in `scratch.forces` (assembled
/// problem, unmasked maps). On success writes the certified forces into `scratch.forces` and
/// returns the number of reduced solves; `None` (and `scratch.forces` untouched) otherwise.
/// `tolerance` is the cone tolerance in N.
///
/// Each iterate is feasible for its working set: sliding contacts sit exactly on their cone
/// (the ray `n + mu d`). A Newton step on the slip directions (the tangent-plane problem with
/// the cone's curvature) proposes new directions; a backtracking search on the rotation keeps
/// the objective decreasing.
pub(crate) fn solve_working_set(
    contacts: &[Contact],
    mu: f64,
    tolerance: f64,
    scratch: &mut StaticsScratch,
) -> Option<usize> {
    let n = contacts.len();
    if n == 0 {
        return None;
    }
    let mut problem = Problem::new(contacts, mu, scratch);
    let mut states = vec![State::Free; n];
    let mut directions = vec![Vector3::zeros(); n];
    let mut slip = vec![1.0f64; n];
    let f0: Vec<f64> = scratch.forces.as_slice().to_vec();
    for c in 0..n {
        classify(
            &problem,
            c,
            &force(&f0, c),
            tolerance,
            &mut states,
            &mut directions,
            &mut slip,
        );
    }
    let hessian_scale = (0..problem.m)
        .map(|i| problem.hessian[i * problem.m + i])
        .fold(0.0f64, f64::max);
    let mut solves = 0;
    let mut current: Option<(Vec<f64>, Reduced, Vec<Column>, f64)> = None;
    while solves < MAX_WORKING_SET_SOLVES {
        let (f, reduced, columns, objective) = match current.take() {
            Some(iterate) => iterate,
            None => {
                let columns = basis(&problem, &states, &directions, None, &slip, hessian_scale);
                solves += 1;
                let (f, reduced) = solve_reduced(&problem, &columns)?;
                let objective = objective_of(&problem, &f);
                (f, reduced, columns, objective)
            }
        };
        // Primal step: drop pulling contacts, start sliding those outside their cone.
        let mut changed = false;
        for c in 0..n {
            if states[c] == State::Dropped {
                continue;
            }
            let fc = force(&f, c);
            let normal = fc.dot(&problem.normals[c]);
            if normal < -tolerance || (states[c] == State::Sliding && fc.norm() <= tolerance) {
                states[c] = State::Dropped;
                changed = true;
            } else if states[c] == State::Free {
                let tangential = (fc - normal * problem.normals[c]).norm();
                if tangential > mu * normal + tolerance {
                    classify(
                        &problem,
                        c,
                        &fc,
                        tolerance,
                        &mut states,
                        &mut directions,
                        &mut slip,
                    );
                    changed = true;
                }
            }
        }
        if changed {
            continue;
        }
        let (gap, readings) =
            certificate(&mut problem, &columns, &reduced, &states, &directions, &f);
        let certified = gap.is_finite()
            && (2.0 * gap.max(0.0)).sqrt()
                <= CERTIFICATE_TOLERANCE_RELATIVE * objective.max(1.0).sqrt();
        if certified && primal_feasible(&problem, contacts, &f, tolerance, scratch) {
            scratch.forces.as_mut_slice().copy_from_slice(&f);
            return Some(solves);
        }
        // Dual step: free the sliding contact whose cone pushes outward most, or add back the
        // dropped contact whose multiplier is most outside the dual cone.
        let mut worst: Option<(usize, f64)> = None;
        for (c, reading) in readings.iter().enumerate() {
            let violation = match states[c] {
                State::Sliding => -reading.gamma,
                State::Dropped => reading.violation,
                State::Free => continue,
            };
            if violation > DUAL_TRIGGER_RELATIVE * reading.scale.max(f64::MIN_POSITIVE)
                && worst.is_none_or(|(_, v)| violation > v)
            {
                worst = Some((c, violation));
            }
        }
        if let Some((c, _)) = worst {
            // A dropped contact comes back sliding along its steepest-descent ray when its
            // tangential multiplier is what violates the dual cone, free otherwise.
            let descent = readings[c].descent;
            if states[c] == State::Dropped && descent.norm() > 0.5 {
                states[c] = State::Sliding;
                directions[c] = descent;
                slip[c] = f64::MIN_POSITIVE;
            } else {
                states[c] = State::Free;
            }
            continue;
        }
        if !states.contains(&State::Sliding) {
            return None;
        }
        // Newton proposal for the slip directions: the tangent-plane problem with the cone's
        // curvature gamma / ||f_t||.
        let gammas: Vec<f64> = readings.iter().map(|r| r.gamma.max(0.0)).collect();
        let plane = basis(
            &problem,
            &states,
            &directions,
            Some(&gammas),
            &slip,
            hessian_scale,
        );
        solves += 1;
        let (proposal, _) = solve_reduced(&problem, &plane)?;
        let proposed: Vec<Vector3<f64>> = (0..n)
            .map(|c| {
                if states[c] != State::Sliding {
                    return directions[c];
                }
                let fc = force(&proposal, c);
                let nn = problem.normals[c];
                let tangential = fc - fc.dot(&nn) * nn;
                let size = tangential.norm();
                if size > 0.0 && size.is_finite() {
                    tangential / size
                } else {
                    directions[c]
                }
            })
            .collect();
        // Backtracking on the rotation: accept the first step that lowers the objective.
        let mut step = 1.0;
        let mut accepted = false;
        while step > 1e-3 && solves < MAX_WORKING_SET_SOLVES {
            let trial: Vec<Vector3<f64>> = (0..n)
                .map(|c| {
                    if states[c] != State::Sliding {
                        return directions[c];
                    }
                    let d = directions[c] + step * (proposed[c] - directions[c]);
                    let size = d.norm();
                    if size > 1e-12 {
                        d / size
                    } else {
                        directions[c]
                    }
                })
                .collect();
            let columns = basis(&problem, &states, &trial, None, &slip, hessian_scale);
            solves += 1;
            if let Some((f_trial, reduced_trial)) = solve_reduced(&problem, &columns) {
                let objective_trial = objective_of(&problem, &f_trial);
                if objective_trial <= objective + 1e-15 * objective.abs().max(1.0) {
                    directions = trial;
                    for c in 0..n {
                        if states[c] == State::Sliding {
                            let fc = force(&f_trial, c);
                            let nn = problem.normals[c];
                            slip[c] = (fc - fc.dot(&nn) * nn).norm().max(f64::MIN_POSITIVE);
                        }
                    }
                    current = Some((f_trial, reduced_trial, columns, objective_trial));
                    accepted = true;
                    break;
                }
            }
            step *= 0.5;
        }
        if !accepted {
            return None;
        }
    }
    None
}

/// Sets contact `c`'s state from a force: dropped if it pulls, sliding (with the force's slip
/// direction) if it lies outside the cone, free otherwise.
fn classify(
    problem: &Problem,
    c: usize,
    fc: &Vector3<f64>,
    tolerance: f64,
    states: &mut [State],
    directions: &mut [Vector3<f64>],
    slip: &mut [f64],
) {
    let n = problem.normals[c];
    let normal = fc.dot(&n);
    let tangential = fc - normal * n;
    let size = tangential.norm();
    states[c] = if normal < -tolerance {
        State::Dropped
    } else if size > problem.mu * normal + tolerance {
        directions[c] = tangential / size;
        slip[c] = size;
        State::Sliding
    } else {
        State::Free
    };
}

/// The working-set basis: three world axes per free contact; per sliding one the ray `u1`,
/// and with `gammas` (the tangent-plane problem) also `u2` with the cone's curvature.
fn basis(
    problem: &Problem,
    states: &[State],
    directions: &[Vector3<f64>],
    gammas: Option<&[f64]>,
    slip: &[f64],
    hessian_scale: f64,
) -> Vec<Column> {
    let mut columns = Vec::with_capacity(problem.m);
    for (c, state) in states.iter().enumerate() {
        match state {
            State::Free => {
                for u in [Vector3::x(), Vector3::y(), Vector3::z()] {
                    columns.push(Column {
                        contact: c,
                        u,
                        curvature: 0.0,
                    });
                }
            }
            State::Sliding => {
                let n = problem.normals[c];
                let d = directions[c];
                columns.push(Column {
                    contact: c,
                    u: (n + problem.mu * d).normalize(),
                    curvature: 0.0,
                });
                if let Some(gammas) = gammas {
                    let curvature =
                        (gammas[c] / slip[c].max(f64::MIN_POSITIVE)).min(1e6 * hessian_scale);
                    columns.push(Column {
                        contact: c,
                        u: n.cross(&d),
                        curvature,
                    });
                }
            }
            State::Dropped => {}
        }
    }
    columns
}

/// The objective being minimised, `||c - B f||^2 + eps ||f||^2 = ||c||^2 - 2 q.f + f^T H f`
/// (weighted squared motor torques plus the tiny Tikhonov term, N^2 m^2), for the certificate's
/// scale.
fn objective_of(problem: &Problem, f: &[f64]) -> f64 {
    let m = problem.m;
    let mut quadratic = 0.0;
    for i in 0..m {
        let row = &problem.hessian[i * m..(i + 1) * m];
        quadratic += f[i] * row.iter().zip(f).map(|(h, x)| h * x).sum::<f64>();
    }
    let linear: f64 = problem.linear.iter().zip(f).map(|(q, x)| q * x).sum();
    (problem.constant - 2.0 * linear + quadratic).max(0.0)
}

/// Balance below [`EQUILIBRIUM_TOLERANCE`] and every contact inside its cone to `tolerance`.
fn primal_feasible(
    problem: &Problem,
    contacts: &[Contact],
    f: &[f64],
    tolerance: f64,
    scratch: &StaticsScratch,
) -> bool {
    if super::closed_form::balance_residual(scratch, f).norm() >= EQUILIBRIUM_TOLERANCE {
        return false;
    }
    (0..contacts.len()).all(|c| {
        let fc = force(f, c);
        let n = problem.normals[c];
        let normal = fc.dot(&n);
        let tangential = (fc - normal * n).norm();
        normal >= -tolerance && tangential <= problem.mu * normal + tolerance
    })
}
